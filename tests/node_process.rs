//! `sh_cardio node` as its own process: it publishes under `--namespace`, names its services
//! there, and finishes cleanly on SIGTERM and SIGINT with its run report. Domains 15 and 16.

#[path = "node_support/process.rs"]
mod process;
#[path = "node_support/support.rs"]
mod support;

use std::time::Duration;

use ros2_client::ServiceMapping;
use sh_cardio::interfaces::{BloodPressure, SetDelays, SetDelaysRequest, SimulationStatus};
use support::{call, first_message, wait_for, Peer};

#[test]
fn the_node_publishes_under_its_namespace_and_stops_on_sigterm() {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let report =
        std::env::temp_dir().join(format!("sh_cardio_node_report_{}.json", std::process::id()));
    let mut node = process::spawn_node(
        15,
        &[
            "--namespace",
            "/patient1",
            "--publish-rate-hz",
            "50",
            "--set",
            "model.theta_cna_s=2.0",
            "--report",
            report.to_str().unwrap(),
        ],
    );
    let mut peer = Peer::new(&runtime, 15, "namespace_checker");
    let bp = peer.subscribe::<BloodPressure>("/patient1/blood_pressure", 100);
    let status = peer.subscribe::<SimulationStatus>("/patient1/status", 10);
    let set_delays = peer.client::<SetDelays>("/patient1/set_delays", ServiceMapping::Enhanced);
    first_message(&runtime, &bp, "/patient1/blood_pressure");
    let s = first_message(&runtime, &status, "/patient1/status");
    assert_eq!(s.theta_cna_s, 2.0, "--set reaches the model");
    assert_eq!(
        s.publish_rate_hz, 50.0,
        "--publish-rate-hz overrides the file"
    );
    let reply = call(
        &runtime,
        &peer,
        &set_delays,
        SetDelaysRequest {
            theta_cna_s: 2.2,
            theta_vna_s: 1.65,
        },
    );
    assert!(reply.success, "{}", reply.message);
    wait_for(&runtime, &status, Duration::from_secs(5), "θ = 2.2", |s| {
        s.theta_cna_s == 2.2
    });

    process::signal(&node, "TERM");
    let exit =
        process::wait_with_timeout(&mut node, Duration::from_secs(15), "the node after SIGTERM");
    let stderr = process::stderr_of(&mut node);
    assert!(exit.success(), "exit {exit:?}: {stderr}");
    assert!(stderr.contains("SIGTERM received"), "{stderr}");
    assert!(stderr.contains("shutting down"), "{stderr}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).expect("report written")).unwrap();
    assert!(json["steps"].as_u64().unwrap() > 500, "{json}");
    assert!(json["wall_s"].as_f64().unwrap() > 0.5, "{json}");
    let _ = std::fs::remove_file(&report);
}

#[test]
fn sigint_stops_the_node_cleanly() {
    let mut node = process::spawn_node(16, &["--time-scale", "10"]);
    std::thread::sleep(Duration::from_secs(2));
    assert!(
        node.try_wait().unwrap().is_none(),
        "the node runs until told to stop"
    );
    process::signal(&node, "INT");
    let exit =
        process::wait_with_timeout(&mut node, Duration::from_secs(15), "the node after SIGINT");
    let stderr = process::stderr_of(&mut node);
    assert!(exit.success(), "exit {exit:?}: {stderr}");
    assert!(stderr.contains("SIGINT received"), "{stderr}");
    assert!(stderr.contains("time_scale 10"), "{stderr}");
}

#[test]
fn a_bad_flag_value_stops_with_a_clear_error() {
    let mut node = process::spawn_node(17, &["--publish-rate-hz", "5000"]);
    let exit = process::wait_with_timeout(
        &mut node,
        Duration::from_secs(15),
        "the node with a bad rate",
    );
    let stderr = process::stderr_of(&mut node);
    assert!(!exit.success());
    assert!(
        stderr.contains("node.publish_rate_hz = 5000 is out of range: allowed 1 ..= 1000"),
        "{stderr}"
    );
}
