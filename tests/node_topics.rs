//! The node's topics over real DDS (loopback): every topic arrives with physiological values;
//! every sample DDS accepted arrives, in order; stamps are simulated time on ROS time and never
//! run ahead of the wall clock; every beat arrives, in order; `/clock` has one type in the
//! graph. Nothing here depends on how fast the machine is: each check waits (generously) for a
//! number of messages and then asserts counts, order and exact values. The rate, real-time
//! factor and drift a machine achieves are what `cargo bench --bench node_timing` prints; the
//! tick arithmetic behind them is tested with synthetic instants in `src/ros/driver.rs`.
//! Domains 10, 11 and 152.

#[path = "sandbox/mod.rs"]
mod sandbox;
#[path = "node_support/support.rs"]
mod support;

use std::time::Duration;

use sh_cardio::interfaces::{BloodPressure, Heartbeat, NeuralActivity, SimulationStatus};
use sh_cardio::ports::Outgoing;
use support::{
    assert_in_order_with_at_most, collect_n, collect_until, first_message, published,
    run_origin_ns, setup, wait_for, Peer, TestNode, DATA_TIMEOUT, DEEP,
};

/// Samples of each sensor topic the check takes: 4 s at the default 100 Hz.
const SAMPLES: usize = 400;
/// The model's integration step h, s (the default), and the default publication rate, Hz.
const STEP_S: f64 = 0.001;
const RATE_HZ: f64 = 100.0;
/// `sim_time_s` is `steps × h` in floating point: within this of a whole number of steps.
const ON_STEP_GRID_S: f64 = 1e-9;

#[test]
fn every_topic_arrives_in_order_with_physiological_values_and_stamps_on_simulated_time() {
    let mut node = TestNode::start(setup(10));
    let mut peer = Peer::new(&node.runtime, 10, "topic_checker");
    let bp = peer.subscribe::<BloodPressure>("/blood_pressure", DEEP);
    let na = peer.subscribe::<NeuralActivity>("/neural_activity", DEEP);
    let hb = peer.subscribe::<Heartbeat>("/heartbeat", 100);
    let status = peer.subscribe::<SimulationStatus>("/status", 10);

    let first_status = first_message(&node.runtime, &status, "status");
    assert_eq!(first_status.time_scale, 1.0);
    assert_eq!(first_status.preset, "printed");
    assert_eq!(first_status.noise_mode, "per-beat");
    assert_eq!(first_status.publish_rate_hz, RATE_HZ);

    // SAMPLES samples, and on through a systole and a diastole if they have not shown yet.
    let pressures = collect_until(
        &node.runtime,
        &bp,
        "blood_pressure samples through a systole and a diastole",
        |got| {
            got.len() >= SAMPLES
                && got.iter().any(|m| m.in_systole)
                && got.iter().any(|m| !m.in_systole)
        },
    );
    for sample in &pressures {
        assert!(
            (30.0..=220.0).contains(&sample.pressure_mmhg),
            "pressure {} mmHg is not physiological",
            sample.pressure_mmhg
        );
        assert!(sample.tau_v_s > 0.0);
    }
    // The stamp is the sample's simulated instant on ROS time: stamp − simulated time is one
    // constant (the ROS time of t = 0); simulated time is a whole number of steps and grows.
    let origins: Vec<i64> = pressures
        .iter()
        .map(|m| run_origin_ns(&m.header.stamp, m.sim_time_s))
        .collect();
    assert!(
        origins.iter().all(|o| *o == origins[0]),
        "stamp − sim_time_s varies: {:?}",
        &origins[..origins.len().min(20)]
    );
    for m in &pressures {
        let steps = m.sim_time_s / STEP_S;
        assert!(
            (steps - steps.round()).abs() * STEP_S < ON_STEP_GRID_S,
            "sim_time_s {} is not on the {STEP_S} s step grid",
            m.sim_time_s
        );
    }
    assert!(
        pressures
            .windows(2)
            .all(|w| w[1].sim_time_s > w[0].sim_time_s),
        "simulated time (and so the stamps) must increase sample by sample"
    );

    let activities = collect_n(&node.runtime, &na, SAMPLES / 4, "neural_activity samples");
    for a in &activities {
        assert!(
            (0.0..1.0).contains(&a.sinus_phase),
            "phase {}",
            a.sinus_phase
        );
        assert!(a.sympathetic_activity >= 0.0 && a.parasympathetic_activity >= 0.0);
        assert!(a.c_cna.is_finite() && a.c_vna.is_finite() && a.c_cna > 0.0);
    }
    assert!(
        activities
            .windows(2)
            .all(|w| w[1].sim_time_s > w[0].sim_time_s),
        "neural_activity in order"
    );

    let beat = wait_for(&node.runtime, &hb, DATA_TIMEOUT, "a heartbeat", |_| true);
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
        DATA_TIMEOUT,
        "a later status",
        |s| s.sim_time_s > first_status.sim_time_s + 1.5,
    );
    // At time_scale 1 simulated time is the wall clock's, never ahead of it: the model is
    // stepped to the wall-clock target and no further.
    assert!(
        later.sim_time_s <= later.wall_time_s,
        "simulated {} s ahead of the wall clock's {} s",
        later.sim_time_s,
        later.wall_time_s
    );
    assert_eq!(later.sim_time_s, later.steps as f64 * STEP_S);
    assert!(later.stamp_lag_s >= 0.0, "stamps ahead of the wall clock");
    assert!(later.beats >= 1);
    assert!(!later.recording);

    node.assert_running();
    let sink = node.sink.clone();
    let report = node.stop();
    // Every tick published one sample of each sensor topic; the ones DDS accepted all reached
    // this subscriber, in order and equal (reliable QoS).
    let sent_bp = published(&sink, |m| match m {
        Outgoing::BloodPressure(b) => Some(b.clone()),
        _ => None,
    });
    let sent_na = published(&sink, |m| match m {
        Outgoing::NeuralActivity(a) => Some(a.clone()),
        _ => None,
    });
    assert_eq!(sent_bp.len(), report.ticks, "one blood_pressure per tick");
    assert_eq!(sent_na.len(), report.ticks, "one neural_activity per tick");
    let dropped = report.dropped_publications;
    assert_in_order_with_at_most(&pressures, &sent_bp, dropped, "blood_pressure");
    assert_in_order_with_at_most(&activities, &sent_na, dropped, "neural_activity");
    // A tick runs only on its grid point, and one that overran counts each period it missed:
    // never more ticks than periods, and simulated time never beyond the wall clock.
    assert!(
        (report.ticks as u64 + report.late_ticks) as f64 <= report.wall_s * RATE_HZ,
        "{} ticks + {} late in {} s at {RATE_HZ} Hz",
        report.ticks,
        report.late_ticks,
        report.wall_s
    );
    assert!(report.sim_s <= report.wall_s, "{}", report.summary());
    assert!(
        (report.sim_s - report.steps as f64 * STEP_S).abs() < ON_STEP_GRID_S,
        "{}",
        report.summary()
    );
    assert!(
        report.drift_at_last_tick_s >= 0.0 && report.drift_at_last_tick_s <= report.max_lag_s,
        "{}",
        report.summary()
    );
}

#[test]
fn every_beat_arrives_in_order_at_an_accelerated_time_scale() {
    /// About 40 s of simulated time at time_scale 20: 2 s of wall time when idle.
    const BEATS: usize = 40;
    let mut s = setup(11);
    s.node.time_scale = 20.0;
    let node = TestNode::start(s);
    let mut peer = Peer::new(&node.runtime, 11, "beat_counter");
    let hb = peer.subscribe::<Heartbeat>("/heartbeat", 1000);
    let clock = peer.subscribe_best_effort::<sh_cardio::interfaces::Clock>("/clock");

    let received = collect_n(&node.runtime, &hb, BEATS, "40 heartbeats at time_scale 20");
    let ticks = first_message(&node.runtime, &clock, "/clock at time_scale 20");
    assert!(ticks.clock.sec > 0, "/clock carries ROS time");
    let node_sink = node.sink.clone();
    node.stop();

    let indices: Vec<u64> = received.iter().map(|b| b.beat_index).collect();
    for pair in indices.windows(2) {
        assert_eq!(
            pair[1],
            pair[0] + 1,
            "beats must arrive one by one: {indices:?}"
        );
    }
    // Every beat the node published from the first one we saw to the last one we saw
    // arrived, equal.
    let sent: Vec<Heartbeat> = published(&node_sink, |m| match m {
        Outgoing::Heartbeat(b) => Some(b.clone()),
        _ => None,
    });
    assert_in_order_with_at_most(&received, &sent, 0, "heartbeat");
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
