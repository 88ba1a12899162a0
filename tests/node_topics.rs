//! The node's topics over real DDS (loopback): every topic arrives, at its rate, with
//! physiological values; every beat arrives, in order; `/clock` has one type in the graph.
//! Domains 10, 11 and 152.

#[path = "sandbox/mod.rs"]
mod sandbox;
#[path = "node_support/support.rs"]
mod support;

use std::time::Duration;

use sh_cardio::interfaces::{BloodPressure, Heartbeat, NeuralActivity, SimulationStatus};
use sh_cardio::ports::Outgoing;
use support::{collect_for, first_message, setup, wait_for, Peer, TestNode};

/// Sensor rate may differ from the configured one by this fraction over the window (DDS
/// start-up, scheduling on a loaded 2-core machine).
const RATE_TOLERANCE: f64 = 0.2;

#[test]
fn every_topic_arrives_at_its_rate_with_physiological_values() {
    let mut node = TestNode::start(setup(10));
    std::thread::sleep(Duration::from_secs(1));
    node.assert_running();
    let mut peer = Peer::new(&node.runtime, 10, "topic_checker");
    let bp = peer.subscribe::<BloodPressure>("/blood_pressure", 100);
    let na = peer.subscribe::<NeuralActivity>("/neural_activity", 100);
    let hb = peer.subscribe::<Heartbeat>("/heartbeat", 100);
    let status = peer.subscribe::<SimulationStatus>("/status", 10);

    first_message(&node.runtime, &bp, "blood_pressure");
    first_message(&node.runtime, &na, "neural_activity");
    let first_status = first_message(&node.runtime, &status, "status");
    assert_eq!(first_status.time_scale, 1.0);
    assert_eq!(first_status.preset, "printed");
    assert_eq!(first_status.noise_mode, "per-beat");

    let window = Duration::from_secs(4);
    let pressures = collect_for(&node.runtime, &bp, window);
    let rate = pressures.len() as f64 / window.as_secs_f64();
    assert!(
        (rate - 100.0).abs() <= 100.0 * RATE_TOLERANCE,
        "blood_pressure at {rate:.1} Hz, expected 100 Hz"
    );
    for (sample, _) in &pressures {
        assert!(
            (30.0..=220.0).contains(&sample.pressure_mmhg),
            "pressure {} mmHg is not physiological",
            sample.pressure_mmhg
        );
        assert!(sample.tau_v_s > 0.0);
    }
    let stamps: Vec<i64> = pressures
        .iter()
        .map(|(m, _)| {
            i64::from(m.header.stamp.sec) * 1_000_000_000 + i64::from(m.header.stamp.nanosec)
        })
        .collect();
    assert!(
        stamps.windows(2).all(|w| w[1] > w[0]),
        "stamps must increase"
    );
    let systoles = pressures.iter().filter(|(m, _)| m.in_systole).count();
    assert!(systoles > 0, "4 s of pressure contain a systole");

    let activities = collect_for(&node.runtime, &na, Duration::from_secs(1));
    assert!(
        activities.len() >= 60,
        "neural_activity: {} in 1 s",
        activities.len()
    );
    for (a, _) in &activities {
        assert!(
            (0.0..1.0).contains(&a.sinus_phase),
            "phase {}",
            a.sinus_phase
        );
        assert!(a.sympathetic_activity >= 0.0 && a.parasympathetic_activity >= 0.0);
        assert!(a.c_cna.is_finite() && a.c_vna.is_finite() && a.c_cna > 0.0);
    }

    let beat = wait_for(
        &node.runtime,
        &hb,
        Duration::from_secs(10),
        "a heartbeat",
        |_| true,
    );
    assert!(
        (0.4..=1.6).contains(&beat.rr_interval_s),
        "RR {} s is not physiological",
        beat.rr_interval_s
    );
    assert!(beat.systolic_mmhg > beat.diastolic_mmhg);
    assert!((beat.heart_rate_bpm - 60.0 / beat.rr_interval_s).abs() < 1e-9);
    // The beat reports the delay averaged over its RR interval: 1.65 s up to rounding.
    assert!(
        (beat.theta_cna_s - 1.65).abs() < 1e-9,
        "theta_cna_s {}",
        beat.theta_cna_s
    );

    let later = wait_for(
        &node.runtime,
        &status,
        Duration::from_secs(5),
        "a later status",
        |s| s.sim_time_s > first_status.sim_time_s + 1.5,
    );
    assert!(
        (later.real_time_factor - 1.0).abs() < 0.1,
        "real-time factor {}",
        later.real_time_factor
    );
    assert!(later.beats >= 1);
    assert!(!later.recording);

    let report = node.stop();
    assert_eq!(report.dropped_publications, 0);
    assert!(
        report.drift_at_last_tick_s.abs() < 0.01,
        "drift {} s",
        report.drift_at_last_tick_s
    );
}

#[test]
fn every_beat_arrives_in_order_at_an_accelerated_time_scale() {
    let mut s = setup(11);
    s.node.time_scale = 20.0;
    let node = TestNode::start(s);
    let mut peer = Peer::new(&node.runtime, 11, "beat_counter");
    let hb = peer.subscribe::<Heartbeat>("/heartbeat", 1000);
    let clock = peer.subscribe_best_effort::<sh_cardio::interfaces::Clock>("/clock");

    let first = first_message(&node.runtime, &hb, "the first heartbeat");
    let rest = collect_for(&node.runtime, &hb, Duration::from_secs(3));
    let ticks = first_message(&node.runtime, &clock, "/clock at time_scale 20");
    assert!(ticks.clock.sec > 0, "/clock carries ROS time");
    let node_sink = node.sink.clone();
    node.stop();

    let received: Vec<u64> = std::iter::once(first.beat_index)
        .chain(rest.iter().map(|(b, _)| b.beat_index))
        .collect();
    // 3 s at 20x is 60 simulated seconds: roughly 60 beats.
    assert!(
        received.len() >= 40,
        "only {} beats in 3 s at 20x",
        received.len()
    );
    for pair in received.windows(2) {
        assert_eq!(
            pair[1],
            pair[0] + 1,
            "beats must arrive one by one: {received:?}"
        );
    }
    // Every beat the node published from the first one we saw to the last one we saw arrived.
    let published: Vec<u64> = node_sink
        .snapshot()
        .messages
        .iter()
        .filter_map(|m| match &m.payload {
            Outgoing::Heartbeat(b) => Some(b.beat_index),
            _ => None,
        })
        .filter(|i| (received[0]..=*received.last().unwrap()).contains(i))
        .collect();
    assert_eq!(published, received);
}

/// The ROS 2 type of `/clock` (rclcpp's and rclpy's), as DDS names it.
const CLOCK_DDS_TYPE: &str = "rosgraph_msgs::msg::dds_::Clock_";

/// ROS tools (`ros2 topic list -t`, rqt_graph) see `/clock` with one type: what the node
/// publishes and what its ros2-client spinner subscribes to (for `use_sim_time`). ros2-client
/// 0.12.1's spinner subscribed as `builtin_interfaces/msg/Time`, so the topic showed two.
/// Read from DDS discovery by a bare second participant, as any DDS tool would.
#[test]
fn clock_has_exactly_one_type_in_dds_discovery() {
    const DOMAIN: u16 = 152;
    let node = TestNode::start(setup(DOMAIN));
    sandbox::confine();
    let observer = sh_cardio::ros::network::loopback_context(DOMAIN)
        .expect("observer participant")
        .domain_participant();
    // Every reader and writer DDS has announced on `rt/clock`, with its type.
    let clock_endpoints = || -> Vec<(&'static str, String)> {
        let readers = observer
            .discovered_readers()
            .into_iter()
            .filter(|r| r.subscription_topic_data.topic_name() == "rt/clock")
            .map(|r| ("reader", r.subscription_topic_data.type_name().clone()));
        let writers = observer
            .discovered_writers()
            .into_iter()
            .filter(|w| w.publication_topic_data.topic_name == "rt/clock")
            .map(|w| ("writer", w.publication_topic_data.type_name.clone()));
        readers.chain(writers).collect()
    };
    // Discovery on loopback takes a few seconds: wait for the node's /clock writer and its
    // spinner's /clock reader.
    let deadline = std::time::Instant::now() + support::MATCH_TIMEOUT;
    let endpoints = loop {
        let endpoints = clock_endpoints();
        let has = |kind: &str| endpoints.iter().any(|(k, _)| *k == kind);
        if has("reader") && has("writer") {
            // One more discovery round for a late announcement.
            std::thread::sleep(Duration::from_secs(1));
            break clock_endpoints();
        }
        assert!(
            std::time::Instant::now() < deadline,
            "the node's /clock reader and writer were not discovered: {endpoints:?}"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    for (kind, type_name) in &endpoints {
        assert_eq!(type_name, CLOCK_DDS_TYPE, "a /clock {kind}: {endpoints:?}");
    }
    let topic_types: Vec<String> = observer
        .discovered_topics()
        .into_iter()
        .filter(|t| t.topic_name() == "rt/clock")
        .map(|t| t.type_name().clone())
        .collect();
    assert!(
        topic_types.iter().all(|t| t == CLOCK_DDS_TYPE),
        "{topic_types:?}"
    );
    node.stop();
}
