//! When the model leaves its physiological range (here `original-cvna` with the `figure-fit`
//! gain, which MODEL.md says diverges), the node says so on `/rosout`, stops publishing
//! samples, keeps `status` going, and `reset` starts it again. Every wait is for a condition
//! with a generous deadline; "stops publishing" is read from what the node published, not
//! from a quiet second on the wire. Domain 20.

#[path = "sandbox/mod.rs"]
mod sandbox;
#[path = "node_support/support.rs"]
mod support;

use ros2_client::ServiceMapping;
use sh_cardio::interfaces::{BloodPressure, Reset, ResetRequest, SimulationStatus};
use sh_cardio::model::{Params, Preset};
use sh_cardio::ports::Outgoing;
use support::{
    call, collect_until, run_origin_ns, setup, wait_for, Peer, TestNode, DATA_TIMEOUT, DEEP,
};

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
    let pressure = peer.subscribe::<BloodPressure>("/blood_pressure", DEEP);
    let reset = peer.client::<Reset>("/reset", ServiceMapping::Enhanced);

    let log = wait_for(
        &node.runtime,
        peer.rosout(),
        DATA_TIMEOUT,
        "the model failure on /rosout",
        |log| log.msg.contains("left its physiological range"),
    );
    assert_eq!(log.level, 40, "a model failure is an error: {log:?}");
    // Status goes on with a frozen simulated time: two statuses half a second or more apart
    // with the same simulated time (a running model advances at every tick between them).
    let frozen_pair = |pair: &[SimulationStatus]| {
        pair[1].wall_time_s > pair[0].wall_time_s + 0.5 && pair[1].sim_time_s == pair[0].sim_time_s
    };
    let statuses = collect_until(
        &node.runtime,
        &status,
        "two statuses with the same simulated time",
        |got| got.windows(2).any(frozen_pair),
    );
    let pair = statuses.windows(2).find(|w| frozen_pair(w)).unwrap();
    let (frozen, later) = (pair[0].clone(), pair[1].clone());
    // Sensor samples stop: the node published none between the two statuses (nor a stale
    // repeat of the last state before), and none received is from after the failure.
    let sent = node.sink.snapshot().messages;
    let index_of = |wanted: &sh_cardio::interfaces::SimulationStatus| {
        sent.iter()
            .position(|m| matches!(&m.payload, Outgoing::Status(s) if s == wanted))
            .expect("a received status was published")
    };
    let (from, to) = (index_of(&frozen), index_of(&later));
    let stale = sent[from..to]
        .iter()
        .filter(|m| matches!(m.payload, Outgoing::BloodPressure(_)))
        .count();
    assert_eq!(stale, 0, "blood_pressure published by the failed model");
    let sample_times: Vec<f64> = sent[..to]
        .iter()
        .filter_map(|m| match &m.payload {
            Outgoing::BloodPressure(b) => Some(b.sim_time_s),
            _ => None,
        })
        .collect();
    assert!(
        sample_times.windows(2).all(|w| w[1] > w[0]),
        "a sample repeated a simulated instant"
    );
    let received: Vec<BloodPressure> =
        std::iter::from_fn(|| pressure.take().ok().flatten().map(|(m, _)| m)).collect();
    assert!(
        received.iter().all(|m| m.sim_time_s <= frozen.sim_time_s),
        "a sample from after the failure"
    );
    let failed_run = run_origin_ns(&frozen.header.stamp, frozen.sim_time_s);

    let reply = call(&node.runtime, &peer, &reset, ResetRequest::default());
    assert!(reply.success, "{}", reply.message);
    wait_for(
        &node.runtime,
        &pressure,
        DATA_TIMEOUT,
        "blood_pressure of the run after reset",
        |m| run_origin_ns(&m.header.stamp, m.sim_time_s) != failed_run,
    );
    node.stop();
}
