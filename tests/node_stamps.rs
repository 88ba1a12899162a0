//! Header stamps stay on the wall clock through commands that restart or re-time the model
//! (`reset`, `time_scale` set to its current value, `preset`): at `time_scale` 1 a subscriber
//! sees the same stamp-to-arrival offset before and after twenty of them. Each such command
//! used to re-anchor the pacer at "now" with the step count of the last tick, losing up to a
//! tick every time (about 100 ms after twenty). Domain 150.

#[path = "sandbox/mod.rs"]
mod sandbox;
#[path = "node_support/support.rs"]
mod support;

use std::time::{Duration, SystemTime, UNIX_EPOCH};

use ros2_client::rcl_interfaces::{SetParametersRequest, SetParametersResponse};
use ros2_client::{Name, Parameter, ParameterValue, ServiceMapping, ServiceTypeName, Subscription};
use sh_cardio::interfaces::{
    BloodPressure, Heartbeat, Reset, ResetRequest, SimulationStatus, Time,
};
use support::{call, collect_for, first_message, setup, Peer, TestNode};

const DOMAIN: u16 = 150;
/// How much the stamp-to-arrival offset may grow over the twenty commands. The defect grew it
/// by about 100 ms; a loaded machine delays single samples by a few ms, and medians hardly move.
const OFFSET_GROWTH_TOLERANCE_S: f64 = 0.020;
/// How far in the future a stamp may seem: the wall clock may be slewed against the monotonic
/// clock the node paces with (by well under 1 ms over a test here).
const FUTURE_STAMP_TOLERANCE_S: f64 = 0.003;
/// Between two commands: not a multiple of the 10 ms tick, so the commands land at varying
/// points between ticks.
const COMMAND_SPACING: Duration = Duration::from_millis(53);

fn ns_of(stamp: &Time) -> i128 {
    i128::from(stamp.sec) * 1_000_000_000 + i128::from(stamp.nanosec)
}

fn median(mut values: Vec<f64>) -> f64 {
    assert!(!values.is_empty(), "no samples");
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

/// Arrival (wall clock) minus header stamp of every message received during `duration`, s.
fn offsets_s<T: 'static + serde::de::DeserializeOwned>(
    node: &TestNode,
    subscription: &Subscription<T>,
    duration: Duration,
    stamp: impl Fn(&T) -> &Time,
) -> Vec<f64> {
    collect_for(&node.runtime, subscription, duration)
        .into_iter()
        .map(|(message, arrived)| {
            // `collect_for` gives a monotonic arrival instant; turn it into wall time.
            let now_wall = SystemTime::now().duration_since(UNIX_EPOCH).unwrap();
            let arrived_wall = now_wall.saturating_sub(arrived.elapsed()).as_nanos() as i128;
            (arrived_wall - ns_of(stamp(&message))) as f64 * 1e-9
        })
        .collect()
}

/// Median arrival − stamp of each topic, s.
struct Offsets {
    blood_pressure_s: f64,
    heartbeat_s: f64,
}

impl Offsets {
    /// Over 2 s of `blood_pressure`, then 4 s of `heartbeat` (≈ 4 beats; a beat is stamped at
    /// its onset and published at the next tick, so its offset is up to a tick larger).
    fn measure(
        node: &TestNode,
        pressure: &Subscription<BloodPressure>,
        beats: &Subscription<Heartbeat>,
    ) -> Offsets {
        // Drop what queued up before: its arrival instant would be the take, not the arrival.
        collect_for(&node.runtime, pressure, Duration::ZERO);
        let blood_pressure_s = median(offsets_s(node, pressure, Duration::from_secs(2), |m| {
            &m.header.stamp
        }));
        collect_for(&node.runtime, beats, Duration::ZERO);
        let heartbeat_s = median(offsets_s(node, beats, Duration::from_secs(4), |m| {
            &m.header.stamp
        }));
        Offsets {
            blood_pressure_s,
            heartbeat_s,
        }
    }
}

#[test]
fn stamps_stay_on_the_wall_clock_through_twenty_resets_time_scale_and_preset_sets() {
    let node = TestNode::start(setup(DOMAIN));
    let mut peer = Peer::new(&node.runtime, DOMAIN, "stamp_checker");
    let pressure = peer.subscribe::<BloodPressure>("/blood_pressure", 1000);
    let beats = peer.subscribe::<Heartbeat>("/heartbeat", 1000);
    let status = peer.subscribe::<SimulationStatus>("/status", 10);
    let reset = peer.client::<Reset>("/reset", ServiceMapping::Enhanced);
    let qos = sh_cardio::ros::qos::service();
    let set_parameters = peer
        .node
        .create_client::<SetParametersRequest, SetParametersResponse>(
            ServiceMapping::Enhanced,
            &Name::new("/sh_cardio", "set_parameters").unwrap(),
            &ServiceTypeName::new("rcl_interfaces", "SetParameters"),
            qos.clone(),
            qos,
        )
        .expect("set_parameters client");
    first_message(&node.runtime, &pressure, "blood_pressure");
    first_message(&node.runtime, &status, "status");

    let before = Offsets::measure(&node, &pressure, &beats);
    // A sample is stamped with the model's state at its tick and published after it: its stamp
    // is never in the wall clock's future (beyond the drift between the wall and the monotonic
    // clock over the run, well below a millisecond here).
    assert!(
        before.blood_pressure_s > -FUTURE_STAMP_TOLERANCE_S,
        "blood_pressure stamps {:.3} ms ahead of the wall clock",
        -before.blood_pressure_s * 1e3
    );

    let set = |name: &str, value: ParameterValue| {
        let response = call(
            &node.runtime,
            &peer,
            &set_parameters,
            SetParametersRequest {
                parameter: vec![Parameter {
                    name: name.into(),
                    value,
                }
                .into()],
            },
        );
        assert!(response.results.iter().all(|r| r.successful), "{name}");
    };
    // Commands spread over the tick grid (as from separate `ros2 service call`s), not in one
    // burst: a burst inside one tick interval would lose at most that one interval.
    let pause = || std::thread::sleep(COMMAND_SPACING);
    for _ in 0..10 {
        let response = call(&node.runtime, &peer, &reset, ResetRequest::default());
        assert!(response.success, "{}", response.message);
        pause();
    }
    for _ in 0..5 {
        set("time_scale", ParameterValue::Double(1.0));
        pause();
    }
    for _ in 0..5 {
        set("preset", ParameterValue::String("printed".into()));
        pause();
    }
    let after = Offsets::measure(&node, &pressure, &beats);
    for (topic, before_s, after_s) in [
        (
            "blood_pressure",
            before.blood_pressure_s,
            after.blood_pressure_s,
        ),
        ("heartbeat", before.heartbeat_s, after.heartbeat_s),
    ] {
        let growth_s = after_s - before_s;
        eprintln!(
            "{topic}: median arrival − stamp {:.3} ms before, {:.3} ms after 20 commands \
             (growth {:.3} ms)",
            before_s * 1e3,
            after_s * 1e3,
            growth_s * 1e3
        );
        assert!(
            growth_s.abs() < OFFSET_GROWTH_TOLERANCE_S,
            "{topic} stamps moved {:.1} ms against the wall clock over 20 commands",
            growth_s * 1e3
        );
    }
    // The node's own figure is the same quantity: small in `status` and in the run report.
    collect_for(&node.runtime, &status, Duration::ZERO);
    let reported = support::wait_for(
        &node.runtime,
        &status,
        Duration::from_secs(5),
        "a fresh status",
        |_| true,
    );
    assert!(
        (0.0..OFFSET_GROWTH_TOLERANCE_S).contains(&reported.stamp_lag_s),
        "status reports a stamp lag of {} s",
        reported.stamp_lag_s
    );
    let report = node.stop();
    assert!(
        (0.0..OFFSET_GROWTH_TOLERANCE_S).contains(&report.drift_at_last_tick_s),
        "{}",
        report.summary()
    );
}
