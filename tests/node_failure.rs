//! When the model leaves its physiological range (here `original-cvna` with the `figure-fit`
//! gain, which MODEL.md says diverges), the node says so on `/rosout`, stops publishing
//! samples, keeps `status` going, and `reset` starts it again. Domain 20.

#[path = "sandbox/mod.rs"]
mod sandbox;
#[path = "node_support/support.rs"]
mod support;

use std::time::Duration;

use ros2_client::ServiceMapping;
use sh_cardio::interfaces::{BloodPressure, Reset, ResetRequest, SimulationStatus};
use sh_cardio::model::{Params, Preset};
use support::{call, collect_for, first_message, setup, wait_for, Peer, TestNode};

#[test]
fn a_diverging_model_is_reported_and_reset_restarts_it() {
    let mut s = setup(20);
    s.params = Params {
        k_vna: Params::preset(Preset::FigureFit).k_vna,
        ..Params::preset(Preset::OriginalCvna)
    };
    s.node.time_scale = 50.0;
    let node = TestNode::start(s);
    let mut peer = Peer::reading_rosout(&node.runtime, 20, "failure_watcher");
    let status = peer.subscribe::<SimulationStatus>("/status", 10);
    let pressure = peer.subscribe::<BloodPressure>("/blood_pressure", 100);
    let reset = peer.client::<Reset>("/reset", ServiceMapping::Enhanced);

    let log = wait_for(
        &node.runtime,
        peer.rosout(),
        Duration::from_secs(60),
        "the model failure on /rosout",
        |log| log.msg.contains("left its physiological range"),
    );
    assert_eq!(log.level, 40, "a model failure is an error: {log:?}");
    // Sensor samples stop; status goes on with a frozen simulated time.
    collect_for(&node.runtime, &pressure, Duration::from_millis(300));
    let after_failure = collect_for(&node.runtime, &pressure, Duration::from_secs(1));
    assert!(
        after_failure.is_empty(),
        "{} stale samples",
        after_failure.len()
    );
    let frozen = first_message(&node.runtime, &status, "status after the failure");
    let later = wait_for(
        &node.runtime,
        &status,
        Duration::from_secs(5),
        "a later status",
        |s| s.wall_time_s > frozen.wall_time_s + 0.5,
    );
    assert_eq!(
        later.sim_time_s, frozen.sim_time_s,
        "the failed model does not advance"
    );

    let reply = call(&node.runtime, &peer, &reset, ResetRequest::default());
    assert!(reply.success, "{}", reply.message);
    first_message(&node.runtime, &pressure, "blood_pressure after reset");
    node.stop();
}
