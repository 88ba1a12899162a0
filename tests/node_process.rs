//! `sh_cardio node` as its own process: it publishes under `--namespace`, names its services
//! there, and finishes cleanly on SIGTERM and SIGINT with its run report; `--ros-args` renames,
//! remaps and sets parameters the way `ros2 run`/`ros2 launch` users write them, and a bad ROS
//! argument stops start-up with the argument named; at steady state it logs nothing per tick, whatever the libraries' log level.
//! Every wait is for something the node shows (a message, a log line, its exit) with a
//! generous deadline. Domains 15-17, 21, 22 and 151.

#[path = "node_support/process.rs"]
mod process;
#[path = "sandbox/mod.rs"]
mod sandbox;
#[path = "node_support/support.rs"]
mod support;

use std::time::Duration;

use ros2_client::ServiceMapping;
use sh_cardio::interfaces::{BloodPressure, SetDelays, SetDelaysRequest, SimulationStatus};
use support::{call, first_message, wait_for, Peer, DATA_TIMEOUT};

/// Longest wait for the node's process to exit after a signal or a refused start.
const EXIT_TIMEOUT: Duration = Duration::from_secs(60);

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
    // Some simulated time after the change, so the report has something to count.
    let ran = wait_for(
        &runtime,
        &status,
        DATA_TIMEOUT,
        "θ = 2.2 and a second simulated",
        |s| s.theta_cna_s == 2.2 && s.sim_time_s >= 1.0,
    );

    process::signal(&node, "TERM");
    let exit = process::wait_with_timeout(&mut node, EXIT_TIMEOUT, "the node after SIGTERM");
    let stderr = process::stderr_of(&mut node);
    assert!(exit.success(), "exit {exit:?}: {stderr}");
    assert!(stderr.contains("SIGTERM received"), "{stderr}");
    assert!(stderr.contains("shutting down"), "{stderr}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).expect("report written")).unwrap();
    // The report covers the whole run: at least what the last status showed.
    assert!(json["steps"].as_u64().unwrap() >= ran.steps, "{json}");
    assert!(
        json["wall_s"].as_f64().unwrap() >= ran.wall_time_s,
        "{json}"
    );
    assert!(
        json["sim_s"].as_f64().unwrap() <= json["wall_s"].as_f64().unwrap(),
        "simulated time ahead of the wall clock at time_scale 1: {json}"
    );
    let _ = std::fs::remove_file(&report);
}

#[test]
fn sigint_stops_the_node_cleanly() {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let mut node = process::spawn_node(16, &["--time-scale", "10"]);
    // Its first status comes a status period after the node started serving (and listening
    // for signals).
    let mut peer = Peer::new(&runtime, 16, "sigint_sender");
    let status = peer.subscribe::<SimulationStatus>("/status", 10);
    first_message(&runtime, &status, "the node's first status");
    assert!(
        node.try_wait().unwrap().is_none(),
        "the node runs until told to stop"
    );
    process::signal(&node, "INT");
    let exit = process::wait_with_timeout(&mut node, EXIT_TIMEOUT, "the node after SIGINT");
    let stderr = process::stderr_of(&mut node);
    assert!(exit.success(), "exit {exit:?}: {stderr}");
    assert!(stderr.contains("SIGINT received"), "{stderr}");
    assert!(stderr.contains("time_scale 10"), "{stderr}");
}

#[test]
fn a_bad_flag_value_stops_with_a_clear_error() {
    let mut node = process::spawn_node(17, &["--publish-rate-hz", "5000"]);
    let exit = process::wait_with_timeout(&mut node, EXIT_TIMEOUT, "the node with a bad rate");
    let stderr = process::stderr_of(&mut node);
    assert!(!exit.success());
    assert!(
        stderr.contains("node.publish_rate_hz = 5000 is out of range: allowed 1 ..= 1000"),
        "{stderr}"
    );
}

#[test]
fn ros_arguments_rename_remap_and_set_parameters() {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let params = dir.path().join("params.yaml");
    std::fs::write(
        &params,
        "/**:\n  ros__parameters:\n    theta_cna_s: 2.5\n    use_sim_time: false\n\
         /ward/patient:\n  ros__parameters:\n    xi_cna_s: 0.4\n\
         /elsewhere/other:\n  ros__parameters:\n    not_ours: 1\n",
    )
    .unwrap();
    let mut node = process::spawn_node(
        21,
        &[
            "--publish-rate-hz",
            "50",
            "--ros-args",
            "-r",
            "__node:=patient",
            "-r",
            "__ns:=/ward",
            "-r",
            "blood_pressure:=abp",
            "--params-file",
            params.to_str().unwrap(),
            "-p",
            "publish_rate_hz:=20.0",
            "--",
            "--time-scale",
            "2",
        ],
    );
    let mut peer = Peer::new(&runtime, 21, "ros_args_checker");
    let bp = peer.subscribe::<BloodPressure>("/ward/abp", 100);
    let status = peer.subscribe::<SimulationStatus>("/ward/status", 10);
    first_message(&runtime, &bp, "/ward/abp (remapped blood_pressure)");
    let s = first_message(&runtime, &status, "/ward/status");
    assert_eq!(s.theta_cna_s, 2.5, "the /** section of the params file");
    assert_eq!(s.xi_cna_s, 0.4, "the section naming /ward/patient");
    assert_eq!(s.publish_rate_hz, 20.0, "-p wins over --publish-rate-hz");
    assert_eq!(s.time_scale, 2.0, "flags after `--` are ordinary flags");
    process::signal(&node, "TERM");
    let exit = process::wait_with_timeout(&mut node, EXIT_TIMEOUT, "the node after SIGTERM");
    let stderr = process::stderr_of(&mut node);
    assert!(exit.success(), "exit {exit:?}: {stderr}");
    assert!(stderr.contains("/ward/patient on domain 21"), "{stderr}");
    assert!(
        stderr.contains("remapped: blood_pressure → /ward/abp"),
        "{stderr}"
    );
    assert!(
        stderr.contains("use_sim_time"),
        "the ignored parameter is noted: {stderr}"
    );
}

#[test]
fn a_bad_ros_argument_stops_start_up_naming_it() {
    for (args, expected) in [
        (
            vec!["--ros-args", "-p", "theta_cna_s:=-1.0"],
            "-p theta_cna_s:=-1.0",
        ),
        (
            vec!["--ros-args", "-p", "theta_cNa:=3.0"],
            "unknown parameter `theta_cNa`",
        ),
        (
            vec!["--ros-args", "-r", "__ns:=ward"],
            "a namespace must be absolute",
        ),
        (
            vec!["--ros-args", "--enclave", "/x"],
            "--enclave is not supported",
        ),
    ] {
        let mut node = process::spawn_node(22, &args);
        let exit = process::wait_with_timeout(&mut node, EXIT_TIMEOUT, "the refused node");
        let stderr = process::stderr_of(&mut node);
        assert!(!exit.success(), "{args:?} was accepted: {stderr}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
        assert!(
            !stderr.contains("on domain"),
            "nothing started for {args:?}: {stderr}"
        );
    }
}

/// With nobody subscribed and every library logging at `info`, the running node writes nothing
/// per tick: asking ros2-client for the subscription count of a publisher no reader had
/// matched yet used to log an error each time, about 200 lines a second.
#[test]
fn an_idle_node_logs_nothing_per_tick_at_info_level() {
    use std::io::BufRead;
    use std::time::Instant;
    /// Start-up (the participant discovering itself) is over well within this after the
    /// node's start-up line.
    const SETTLE: Duration = Duration::from_secs(1);
    const QUIET: Duration = Duration::from_secs(3);
    /// A rare discovery event may log a line or two; the per-tick logging produced about 600
    /// lines in these 3 s.
    const MAX_LINES: usize = 10;
    let mut node = process::spawn_node_logging(151, &[], "info");
    // Read as it comes, with arrival instants (a flood would also fill the pipe and block
    // the node); the start-up line is announced when it arrives.
    let pipe = node.stderr.take().expect("stderr piped");
    let (started_tx, started_rx) = std::sync::mpsc::channel::<Instant>();
    let reader = std::thread::spawn(move || {
        let mut lines = Vec::new();
        for line in std::io::BufReader::new(pipe).lines().map_while(Result::ok) {
            let at = Instant::now();
            if line.contains(" on domain 151") {
                let _ = started_tx.send(at);
            }
            lines.push((at, line));
        }
        lines
    });
    let started = started_rx.recv_timeout(DATA_TIMEOUT);
    if started.is_ok() {
        std::thread::sleep(SETTLE + QUIET);
    }
    let signalled = Instant::now();
    process::signal(&node, "TERM");
    let exit = process::wait_with_timeout(&mut node, EXIT_TIMEOUT, "the node after SIGTERM");
    let lines = reader.join().expect("stderr reader");
    let text = || {
        lines
            .iter()
            .map(|(_, l)| l.as_str())
            .collect::<Vec<_>>()
            .join("\n")
    };
    let started = started.unwrap_or_else(|_| panic!("no start-up line: {}", text()));
    assert!(exit.success(), "exit {exit:?}: {}", text());
    // The lines logged in the QUIET window that follows SETTLE after the start-up line.
    let idle: Vec<&str> = lines
        .iter()
        .filter(|(at, _)| *at > started + SETTLE && *at < signalled)
        .map(|(_, line)| line.as_str())
        .collect();
    assert!(
        idle.len() < MAX_LINES,
        "{} lines logged while idle, e.g.:\n{}",
        idle.len(),
        idle[..idle.len().min(5)].join("\n")
    );
}
