//! The node's topics over real DDS (loopback): every topic arrives, at its rate, with
//! physiological values; every beat arrives, in order. Domains 10 and 11.

#[path = "sandbox/mod.rs"]
mod sandbox;
#[path = "node_support/support.rs"]
mod support;

use std::time::Duration;

use sh_cardio::interfaces::{BloodPressure, Heartbeat, NeuralActivity, SimulationStatus};
use sh_cardio::ros::Outgoing;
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
