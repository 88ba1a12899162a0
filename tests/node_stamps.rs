//! Header stamps stay on the wall clock through commands that restart or re-time the model
//! (`reset`, `time_scale` set to its current value, `preset` changes). Each such command used to
//! re-anchor the pacer at "now" with the step count of the last tick, losing up to a tick every
//! time (about 100 ms after twenty).
//!
//! What is checked holds however late the machine runs the node, because it rests on
//! causality rather than on measured delays: a stamp is the sample's simulated instant on ROS
//! time, so `stamp − sim_time_s` is the ROS time at which that run's t = 0 lies. A restart
//! places the new run's t = 0 on the wall-clock mapping at the instant the command is applied,
//! which lies after the moment the test sent the request and before the reply (`reset`, which
//! the simulation answers once applied) or before the new run's first sample arrived (a
//! `preset` parameter, answered once accepted): the new run's t = 0 must lie in that interval
//! (less one integration step, since the mapping counts whole steps). A lost tick puts it before the request was sent, and twenty commands
//! add their losses up. Every heartbeat lies on the same time line, and no stamp is ever ahead
//! of the wall clock. How far behind the wall clock a subscriber finds the stamps on a given
//! machine is what `cargo bench --bench node_timing` prints. Domain 150.

#[path = "sandbox/mod.rs"]
mod sandbox;
#[path = "node_support/support.rs"]
mod support;

use std::collections::BTreeSet;
use std::time::Duration;

use ros2_client::rcl_interfaces::{SetParametersRequest, SetParametersResponse};
use ros2_client::{Name, Parameter, ParameterValue, ServiceMapping, ServiceTypeName, Subscription};
use sh_cardio::interfaces::{BloodPressure, Heartbeat, Reset, ResetRequest, SimulationStatus};
use support::{
    call, collect_n, first_message, run_origin_ns, setup, stamp_ns, wait_for, wall_now_ns, Peer,
    TestNode, CLOCKS_TOLERANCE_NS, DATA_TIMEOUT, DEEP, STEP_NS,
};

const DOMAIN: u16 = 150;
/// Between two commands: not a multiple of the 10 ms tick, so the commands land at varying
/// points between ticks.
const COMMAND_SPACING: Duration = Duration::from_millis(53);

fn origin_of(sample: &BloodPressure) -> i64 {
    run_origin_ns(&sample.header.stamp, sample.sim_time_s)
}

/// The run origin of the first blood_pressure sample of a run other than `previous`.
fn next_run_origin(
    node: &TestNode,
    pressure: &Subscription<BloodPressure>,
    previous: i64,
    what: &str,
) -> i64 {
    let sample = wait_for(&node.runtime, pressure, DATA_TIMEOUT, what, |m| {
        origin_of(m) != previous
    });
    origin_of(&sample)
}

/// Takes `n` samples and asserts that none is stamped ahead of the wall clock at its take.
fn assert_not_ahead(node: &TestNode, pressure: &Subscription<BloodPressure>, n: usize) {
    for sample in collect_n(&node.runtime, pressure, n, "blood_pressure samples") {
        let taken_ns = wall_now_ns();
        let ahead_ns = stamp_ns(&sample.header.stamp) - taken_ns;
        assert!(
            ahead_ns <= CLOCKS_TOLERANCE_NS,
            "a blood_pressure stamp {:.3} ms ahead of the wall clock",
            ahead_ns as f64 * 1e-6
        );
    }
}

/// A command that the test sends.
#[derive(Clone, Copy)]
enum Command {
    Reset,
    /// `time_scale` set to the 1.0 it is: no change, so it must leave the mapping alone.
    TimeScaleOne,
    /// `preset` set to a preset other than the one in force: a restart.
    Preset(&'static str),
}

#[test]
fn stamps_stay_on_the_wall_clock_through_twenty_resets_time_scale_and_preset_sets() {
    let node = TestNode::start(setup(DOMAIN));
    let mut peer = Peer::new(&node.runtime, DOMAIN, "stamp_checker");
    let pressure = peer.subscribe::<BloodPressure>("/blood_pressure", DEEP);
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
    let first = first_message(&node.runtime, &pressure, "blood_pressure");
    first_message(&node.runtime, &status, "status");
    // A sample is stamped with the model's state at its tick and published after it: never
    // in the wall clock's future.
    assert_not_ahead(&node, &pressure, 10);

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
    // Ten resets, five time-scale sets, five preset changes, and a last reset that shows where
    // the mapping stands after the ones that do not restart.
    let presets = ["figure-fit", "printed"].into_iter().cycle().take(5);
    let commands = std::iter::repeat_n(Command::Reset, 10)
        .chain(std::iter::repeat_n(Command::TimeScaleOne, 5))
        .chain(presets.map(Command::Preset))
        .chain(std::iter::once(Command::Reset));
    let mut runs = vec![origin_of(&first)];
    for (k, command) in commands.enumerate() {
        let sent_ns = wall_now_ns();
        // Whether the command restarts the run, and whether it is applied before its reply:
        // `reset` is answered by the simulation once applied; a parameter is answered once
        // accepted, and applied by the simulation after.
        let (restarts, applied_before_reply) = match command {
            Command::Reset => {
                let response = call(&node.runtime, &peer, &reset, ResetRequest::default());
                assert!(response.success, "{}", response.message);
                (true, true)
            }
            Command::TimeScaleOne => {
                set("time_scale", ParameterValue::Double(1.0));
                (false, false)
            }
            Command::Preset(name) => {
                set("preset", ParameterValue::String(name.into()));
                (true, false)
            }
        };
        let replied_ns = wall_now_ns();
        if restarts {
            let previous = *runs.last().unwrap();
            let origin = next_run_origin(
                &node,
                &pressure,
                previous,
                &format!("the first sample after restart {k}"),
            );
            // Applied at the latest before the reply (reset), or before the new run's first
            // sample was published, so before it was taken here (preset).
            let applied_by_ns = if applied_before_reply {
                replied_ns
            } else {
                wall_now_ns()
            };
            // The command was applied after the request and by then, and the new run starts
            // on the mapping at that instant (rounded down to a whole step).
            let early_ms = (sent_ns - STEP_NS - CLOCKS_TOLERANCE_NS - origin) as f64 * 1e-6;
            assert!(
                early_ms < 0.0,
                "command {k}: the new run starts {early_ms:.3} ms before its request was sent \
                 (less a step and the clock tolerance): simulated time fell behind the wall \
                 clock"
            );
            assert!(
                origin <= applied_by_ns + CLOCKS_TOLERANCE_NS,
                "command {k}: the new run starts {:.3} ms after the command was applied at the \
                 latest",
                (origin - applied_by_ns) as f64 * 1e-6
            );
            runs.push(origin);
        }
        // Commands spread over the tick grid (as from separate `ros2 service call`s), not in
        // one burst: a burst inside one tick interval would lose at most that one interval.
        std::thread::sleep(COMMAND_SPACING);
    }
    assert_eq!(runs.len(), 17, "the first run and sixteen restarts");
    assert_not_ahead(&node, &pressure, 50);

    // Heartbeats are stamped on the same time line: each belongs to one of the runs, and a
    // beat of the last run arrives.
    let last_run = *runs.last().unwrap();
    let beat_run = |b: &Heartbeat| run_origin_ns(&b.header.stamp, b.beat_time_s);
    let mut beats_seen: Vec<Heartbeat> =
        std::iter::from_fn(|| beats.take().ok().flatten().map(|(m, _)| m)).collect();
    if !beats_seen.iter().any(|b| beat_run(b) == last_run) {
        beats_seen.push(wait_for(
            &node.runtime,
            &beats,
            DATA_TIMEOUT,
            "a beat of the last run",
            |b| beat_run(b) == last_run,
        ));
    }
    let known: BTreeSet<i64> = runs.iter().copied().collect();
    for b in &beats_seen {
        assert!(
            known.contains(&beat_run(b)),
            "beat {} at {} s is on no run's time line: {b:?}",
            b.beat_index,
            b.beat_time_s
        );
    }

    // The node's own figure of the same quantity: the stamps lag the mapping, never lead it.
    let reported = wait_for(
        &node.runtime,
        &status,
        DATA_TIMEOUT,
        "a status of the last run",
        |s| run_origin_ns(&s.header.stamp, s.sim_time_s) == last_run,
    );
    assert!(
        reported.stamp_lag_s >= 0.0,
        "status reports stamps {} s ahead",
        -reported.stamp_lag_s
    );
    let report = node.stop();
    assert!(
        report.drift_at_last_tick_s >= 0.0 && report.drift_at_last_tick_s <= report.max_lag_s,
        "{}",
        report.summary()
    );
}
