//! The node's services over real DDS (loopback, Fast DDS mapping): valid requests change the
//! running model (seen in `status` and in the beats), bad requests are refused with a message
//! naming field, value and range while publishing goes on untouched. Each check waits for a
//! condition (a status, a number of beats) with a generous deadline. Domains 12 and 13.

#[path = "sandbox/mod.rs"]
mod sandbox;
#[path = "node_support/support.rs"]
mod support;

use ros2_client::ServiceMapping;
use sh_cardio::interfaces::{
    BloodPressure, Heartbeat, Reset, ResetRequest, SetDelays, SetDelaysRequest, SetNoise,
    SetNoiseRequest, SimulationStatus, StartRecording, StartRecordingRequest,
};
use sh_cardio::ports::Outgoing;
use support::{
    assert_in_order_with_at_most, call, collect_until, first_message, published, run_origin_ns,
    setup, wait_for, wall_now_ns, Peer, TestNode, CLOCKS_TOLERANCE_NS, DATA_TIMEOUT, DEEP, STEP_NS,
};

/// Beats with drawn noise the check of `set_noise` looks at.
const NOISY_BEATS: usize = 5;

#[test]
fn set_delays_and_set_noise_change_status_and_beats() {
    let mut s = setup(12);
    s.node.time_scale = 10.0; // beats come faster, so changes show up in seconds
    let node = TestNode::start(s);
    let mut peer = Peer::new(&node.runtime, 12, "service_caller");
    let status = peer.subscribe::<SimulationStatus>("/status", 10);
    let beats = peer.subscribe::<Heartbeat>("/heartbeat", 1000);
    let set_delays = peer.client::<SetDelays>("/set_delays", ServiceMapping::Enhanced);
    let set_noise = peer.client::<SetNoise>("/set_noise", ServiceMapping::Enhanced);
    first_message(&node.runtime, &status, "status");

    let response = call(
        &node.runtime,
        &peer,
        &set_delays,
        SetDelaysRequest {
            theta_cna_s: 3.0,
            theta_vna_s: 1.5,
        },
    );
    assert!(response.success, "{}", response.message);
    assert!(
        response.message.contains("theta_cna_s = 3"),
        "{}",
        response.message
    );
    wait_for(
        &node.runtime,
        &status,
        DATA_TIMEOUT,
        "status with θ = 3/1.5",
        |s| s.theta_cna_s == 3.0 && s.theta_vna_s == 1.5,
    );
    // A beat whose whole RR interval ran under the new delays reports them.
    wait_for(
        &node.runtime,
        &beats,
        DATA_TIMEOUT,
        "a beat under θ = 3/1.5",
        |b| (b.theta_cna_s - 3.0).abs() < 1e-9 && (b.theta_vna_s - 1.5).abs() < 1e-9,
    );

    let response = call(
        &node.runtime,
        &peer,
        &set_noise,
        SetNoiseRequest {
            xi_cna_s: 1.0,
            xi_vna_s: 0.5,
            noise_mode: "per-beat".into(),
            reseed: true,
            seed: 42,
        },
    );
    assert!(response.success, "{}", response.message);
    let noisy = wait_for(
        &node.runtime,
        &status,
        DATA_TIMEOUT,
        "status with noise",
        |s| s.xi_cna_s == 1.0 && s.xi_vna_s == 0.5,
    );
    assert_eq!(noisy.seed, 42);
    assert_eq!(noisy.noise_mode, "per-beat");
    // Beats now carry drawn noise within ±ξ̂, not all equal.
    let noisy_beats: Vec<Heartbeat> =
        collect_until(&node.runtime, &beats, "beats with drawn noise", |got| {
            got.iter().filter(|b| b.xi_cna_s != 0.0).count() >= NOISY_BEATS
        })
        .into_iter()
        .filter(|b| b.xi_cna_s != 0.0)
        .collect();
    for b in &noisy_beats {
        assert!(b.xi_cna_s.abs() <= 1.0 && b.xi_vna_s.abs() <= 0.5, "{b:?}");
        // One message, one RR interval: effective = nominal + that interval's noise, exactly.
        assert_eq!((b.theta_cna_nominal_s, b.theta_vna_nominal_s), (3.0, 1.5));
        assert_eq!(b.theta_cna_s, b.theta_cna_nominal_s + b.xi_cna_s, "{b:?}");
        assert_eq!(b.theta_vna_s, b.theta_vna_nominal_s + b.xi_vna_s, "{b:?}");
    }
    let first = noisy_beats[0].xi_cna_s;
    assert!(
        noisy_beats.iter().any(|b| b.xi_cna_s != first),
        "ξ is redrawn per beat"
    );
    node.stop();
}

#[test]
fn bad_requests_are_refused_clearly_and_the_model_runs_on_untouched() {
    let node = TestNode::start(setup(13));
    let mut peer = Peer::reading_rosout(&node.runtime, 13, "bad_caller");
    let status = peer.subscribe::<SimulationStatus>("/status", 10);
    let pressure = peer.subscribe::<BloodPressure>("/blood_pressure", DEEP);
    let set_delays = peer.client::<SetDelays>("/set_delays", ServiceMapping::Enhanced);
    let set_noise = peer.client::<SetNoise>("/set_noise", ServiceMapping::Enhanced);
    let reset = peer.client::<Reset>("/reset", ServiceMapping::Enhanced);
    let start_recording =
        peer.client::<StartRecording>("/start_recording", ServiceMapping::Enhanced);
    let before = first_message(&node.runtime, &status, "status");
    let first_pressure = first_message(&node.runtime, &pressure, "blood_pressure");

    let refused_delays = [
        (-1.0, 1.65, ["theta_cna_s", "-1", "0 ..= 30"]),
        (1.65, f64::NAN, ["theta_vna_s", "NaN", "finite"]),
        (1.65, 45.0, ["theta_vna_s", "45", "0 ..= 30"]),
    ];
    for (theta_cna_s, theta_vna_s, words) in refused_delays {
        let response = call(
            &node.runtime,
            &peer,
            &set_delays,
            SetDelaysRequest {
                theta_cna_s,
                theta_vna_s,
            },
        );
        assert!(
            !response.success,
            "θ = {theta_cna_s}/{theta_vna_s} must be refused"
        );
        for word in words {
            assert!(
                response.message.contains(word),
                "`{}` should mention `{word}`",
                response.message
            );
        }
    }
    let response = call(
        &node.runtime,
        &peer,
        &set_noise,
        SetNoiseRequest {
            xi_cna_s: 2.0,
            xi_vna_s: 0.0,
            noise_mode: String::new(),
            reseed: false,
            seed: 0,
        },
    );
    assert!(!response.success);
    for word in ["xi_cna_s", "2", "theta_cna_s", "1.65"] {
        assert!(
            response.message.contains(word),
            "`{}` lacks `{word}`",
            response.message
        );
    }
    let response = call(
        &node.runtime,
        &peer,
        &set_noise,
        SetNoiseRequest {
            xi_cna_s: 0.1,
            xi_vna_s: 0.1,
            noise_mode: "continuous".into(),
            reseed: false,
            seed: 0,
        },
    );
    assert!(!response.success);
    for word in ["noise_mode", "continuous", "per-beat", "per-step"] {
        assert!(
            response.message.contains(word),
            "`{}` lacks `{word}`",
            response.message
        );
    }
    let response = call(
        &node.runtime,
        &peer,
        &start_recording,
        StartRecordingRequest {
            path: "/proc/sh_cardio_cannot_write_here.mcap".into(),
        },
    );
    assert!(!response.success, "{}", response.message);

    // Publishing went on throughout (checked against what the node published when it has
    // stopped), and the model is as it was.
    let after = wait_for(
        &node.runtime,
        &status,
        DATA_TIMEOUT,
        "a fresh status",
        |s| s.sim_time_s > before.sim_time_s,
    );
    let throughout: Vec<BloodPressure> = std::iter::once(first_pressure)
        .chain(collect_until(
            &node.runtime,
            &pressure,
            "a sample simulated after the fresh status",
            |got| got.last().is_some_and(|m| m.sim_time_s > after.sim_time_s),
        ))
        .collect();
    assert_eq!(
        (
            after.theta_cna_s,
            after.theta_vna_s,
            after.xi_cna_s,
            after.xi_vna_s
        ),
        (
            before.theta_cna_s,
            before.theta_vna_s,
            before.xi_cna_s,
            before.xi_vna_s
        )
    );
    assert_eq!(after.noise_mode, before.noise_mode);
    assert_eq!(after.seed, before.seed);

    // Refusals are logged on /rosout as warnings by the node.
    let log = wait_for(
        &node.runtime,
        peer.rosout(),
        DATA_TIMEOUT,
        "a refusal on /rosout",
        |log| {
            log.name == "sh_cardio"
                && log.msg.contains("refused")
                && log.msg.contains("theta_cna_s")
        },
    );
    assert_eq!(log.level, 30, "a refusal is a warning: {log:?}");

    // reset takes the model back to t = 0, at the instant it is applied: the new run's t = 0
    // lies between the request and the reply on ROS time (less a step: the mapping counts
    // whole steps), so its simulated time is no more than the time since the request.
    let old_run = run_origin_ns(&after.header.stamp, after.sim_time_s);
    let sent_ns = wall_now_ns();
    let response = call(&node.runtime, &peer, &reset, ResetRequest::default());
    let replied_ns = wall_now_ns();
    assert!(response.success, "{}", response.message);
    let restarted = wait_for(
        &node.runtime,
        &status,
        DATA_TIMEOUT,
        "status after reset",
        |s| run_origin_ns(&s.header.stamp, s.sim_time_s) != old_run,
    );
    let seen_ns = wall_now_ns();
    let new_run = run_origin_ns(&restarted.header.stamp, restarted.sim_time_s);
    assert!(
        new_run > sent_ns - STEP_NS - CLOCKS_TOLERANCE_NS
            && new_run <= replied_ns + CLOCKS_TOLERANCE_NS,
        "the new run starts {:.3} ms after the request, {:.3} ms after the reply",
        (new_run - sent_ns) as f64 * 1e-6,
        (new_run - replied_ns) as f64 * 1e-6
    );
    assert!(
        restarted.sim_time_s * 1e9 <= (seen_ns - sent_ns + STEP_NS + CLOCKS_TOLERANCE_NS) as f64,
        "sim time {} s after a reset {:.3} s ago",
        restarted.sim_time_s,
        (seen_ns - sent_ns) as f64 * 1e-9
    );
    let sink = node.sink.clone();
    let report = node.stop();
    let sent_pressure = published(&sink, |m| match m {
        Outgoing::BloodPressure(b) => Some(b.clone()),
        _ => None,
    });
    assert_in_order_with_at_most(
        &throughout,
        &sent_pressure,
        report.dropped_publications,
        "blood_pressure through the refusals",
    );
}
