//! Interoperability with an independent DDS implementation: Eclipse Cyclone DDS (the
//! `cyclonedds` Python binding, which bundles the C library) subscribes to `rt/blood_pressure`
//! and `rt/heartbeat` with the type names rmw_cyclonedds uses, decodes the values, and calls
//! `set_delays` in rmw_cyclonedds' request format against the node started with
//! `--service-mapping cyclonedds`; and sets, gets and lists the node's ROS 2 parameters through
//! the rcl_interfaces services in that format, as `ros2 param` on rmw_cyclonedds does.
//! Everything on loopback (a loopback-only `CYCLONEDDS_URI`, `ROS_LOCALHOST_ONLY=1` for the
//! node). The peer listens until the counts the test asserts have arrived, every wait bounded
//! generously; latency is printed, not asserted. Domains 90 and 91.

#[path = "node_support/process.rs"]
mod process;
#[path = "sandbox/mod.rs"]
mod sandbox;

use std::process::{Command, Stdio};
use std::time::Duration;

use process::{python, signal, spawn_node, stderr_of, wait_with_timeout, CYCLONEDDS_URI};

const DOMAIN: u16 = 90;
const LISTEN_S: f64 = 4.0;
/// blood_pressure samples and beats the peer waits for (4 s of them at real time).
const MIN_PRESSURE: usize = 20;
const MIN_BEATS: usize = 3;
/// How long the peer waits for discovery, for those counts and for a service reply.
const PATIENCE_S: &str = "120";
/// Longest wait for the peer process (its waits and Python's start-up together).
const PEER_TIMEOUT: Duration = Duration::from_secs(600);

/// Starts the node (Cyclone service mapping) on `domain`, runs the Cyclone peer against it for
/// `listen_s` with `peer_args`, stops the node with SIGTERM, and returns the peer's JSON and
/// the node's stderr. Both processes must exit successfully.
fn run_against_node(domain: u16, listen_s: f64, peer_args: &[&str]) -> (serde_json::Value, String) {
    let python = python();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/interop/cyclone_peer.py");
    let check = Command::new(&python)
        .args(["-c", "import cyclonedds"])
        .output()
        .expect("run python");
    assert!(
        check.status.success(),
        "the venv lacks cyclonedds: `{} -m pip install -r tests/requirements.txt` ({})",
        python.display(),
        String::from_utf8_lossy(&check.stderr)
    );
    let mut node = spawn_node(
        domain,
        &["--service-mapping", "cyclonedds", "--duration-s", "3600"],
    );
    let mut peer = Command::new(&python)
        .arg(script)
        .arg(domain.to_string())
        .arg(listen_s.to_string())
        .args(peer_args)
        .args(["--min-pressure", &MIN_PRESSURE.to_string()])
        .args(["--min-beats", &MIN_BEATS.to_string()])
        .args(["--patience-s", PATIENCE_S])
        .env("CYCLONEDDS_URI", CYCLONEDDS_URI)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start the Cyclone DDS peer");
    let status = wait_with_timeout(&mut peer, PEER_TIMEOUT, "the Cyclone DDS peer");
    let output = {
        use std::io::Read;
        let mut out = String::new();
        peer.stdout
            .take()
            .unwrap()
            .read_to_string(&mut out)
            .unwrap();
        out
    };
    let peer_err = stderr_of(&mut peer);
    signal(&node, "TERM");
    let node_status =
        wait_with_timeout(&mut node, Duration::from_secs(60), "the node after SIGTERM");
    let node_err = stderr_of(&mut node);
    assert!(
        status.success(),
        "peer failed: {peer_err}\nnode: {node_err}"
    );
    assert!(
        node_status.success(),
        "node exit {node_status:?}: {node_err}"
    );
    let result = serde_json::from_str(output.trim()).expect("peer JSON");
    (result, node_err)
}

#[test]
fn a_cyclone_dds_peer_decodes_the_topics_and_calls_set_delays() {
    let (result, node_err) = run_against_node(DOMAIN, LISTEN_S, &[]);
    let pressures = result["blood_pressure"].as_array().expect("blood_pressure");
    // The peer waited for that many: the check is that samples flow and decode.
    assert!(
        pressures.len() >= MIN_PRESSURE,
        "Cyclone received {} blood_pressure samples",
        pressures.len()
    );
    for p in pressures {
        let mmhg = p["pressure_mmhg"].as_f64().unwrap();
        assert!((30.0..=220.0).contains(&mmhg), "decoded pressure {mmhg}");
    }
    let sim_times: Vec<f64> = pressures
        .iter()
        .map(|p| p["sim_time_s"].as_f64().unwrap())
        .collect();
    assert!(
        sim_times.windows(2).all(|w| w[1] > w[0]),
        "sim time increases"
    );

    let beats = result["heartbeat"].as_array().expect("heartbeat");
    assert!(beats.len() >= MIN_BEATS, "{} beats", beats.len());
    let indices: Vec<u64> = beats
        .iter()
        .map(|b| b["beat_index"].as_u64().unwrap())
        .collect();
    assert!(
        indices.windows(2).all(|w| w[1] == w[0] + 1),
        "beat indices {indices:?}"
    );
    for b in beats {
        let rr = b["rr_interval_s"].as_f64().unwrap();
        assert!((0.3..=2.0).contains(&rr), "RR {rr}");
        assert!(b["systolic_mmhg"].as_f64() > b["diastolic_mmhg"].as_f64());
        // One interval per message: effective = nominal + noise (to JSON's last digit).
        for (effective, nominal, xi) in [
            ("theta_cna_s", "theta_cna_nominal_s", "xi_cna_s"),
            ("theta_vna_s", "theta_vna_nominal_s", "xi_vna_s"),
        ] {
            let [e, n, x] = [effective, nominal, xi].map(|k| b[k].as_f64().expect(k));
            assert!((e - (n + x)).abs() < 1e-12, "{effective}: {b}");
        }
    }

    let reply = &result["set_delays"];
    assert_eq!(reply["success"], serde_json::Value::Bool(true), "{reply}");
    let message = reply["message"].as_str().unwrap();
    assert!(message.contains("theta_cna_s = 2.5"), "{message}");
    assert!(
        beats
            .iter()
            .any(|b| (b["theta_cna_s"].as_f64().unwrap() - 2.5).abs() < 1e-9),
        "a beat under the new delay reached Cyclone"
    );
    assert!(node_err.contains("shutting down"), "{node_err}");
    eprintln!(
        "Cyclone latency p50/p99/max: {} / {} / {} µs",
        result["latency_us_p50"], result["latency_us_p99"], result["latency_us_max"]
    );
}

#[test]
fn a_cyclone_dds_peer_sets_gets_and_lists_parameters() {
    let (result, node_err) = run_against_node(91, 1.0, &["--no-service", "--parameters"]);
    let p = &result["parameters"];
    assert!(p["error"].is_null(), "{p}\nnode: {node_err}");
    assert_eq!(p["set"][0]["successful"], true, "{p}");
    let refused = p["refused"].as_array().expect("two results");
    assert_eq!(refused.len(), 2, "{p}");
    for r in refused {
        assert_eq!(r["successful"], false, "{p}");
    }
    assert!(
        refused[0]["reason"]
            .as_str()
            .unwrap()
            .contains("theta_cna_s"),
        "the refusal names the parameter: {p}"
    );
    assert_eq!(p["get"][0]["type"], 3, "theta_cna_s is a double: {p}");
    assert_eq!(p["get"][0]["double_value"], 2.5, "{p}");
    assert_eq!(p["get"][1]["type"], 0, "an unknown name is NOT_SET: {p}");
    let listed: Vec<&str> = p["list"]
        .as_array()
        .expect("names")
        .iter()
        .filter_map(|v| v.as_str())
        .collect();
    for name in [
        "theta_cna_s",
        "theta_vna_s",
        "xi_cna_s",
        "noise_mode",
        "time_scale",
        "preset",
    ] {
        assert!(listed.contains(&name), "{name} not listed: {listed:?}");
    }
    let beats = result["heartbeat"].as_array().expect("heartbeat");
    assert!(
        beats.iter().any(|b| b["theta_cna_s"] == 2.5),
        "no beat after the parameter change carries θ_cNa = 2.5 s: {beats:?}"
    );
    assert!(
        node_err.contains("parameter set: theta_cna_s = 2.5 s"),
        "{node_err}"
    );
}
