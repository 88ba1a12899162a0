//! The live HRV node end to end: `sh_cardio node` (the source) → DDS → `sh_cardio hrv` → an
//! independent subscriber, Cyclone DDS from Python (`tests/interop/hrv_peer.py`, which also
//! records the heartbeats it saw, or is itself the source of a crafted stream) and rclpy on
//! Fast DDS with `sh_cardio_msgs` built by colcon (`tests/interop/rclpy_hrv_peer.py`).
//!
//! Every process runs in the sandbox's private network namespace on its own domain (200-219).
//! The source runs at time_scale 20-100 so that minutes of heartbeats take seconds; the hrv
//! node updates every `update_period_s` of the source's time. A peer that counts `hrv`
//! messages is ready (matched to the hrv node) before the source starts, and listens until the
//! counts the test asserts have arrived; every wait is bounded and generous, and the checks are
//! counts and values, never durations.

#[path = "node_support/process.rs"]
mod process;
#[path = "sandbox/mod.rs"]
mod sandbox;
#[path = "node_support/support.rs"]
mod support;

use std::process::{Child, Command, Stdio};
use std::time::Duration;

use process::{
    on_domain, peer_on_domain, signal, spawn_node, spawn_sh_cardio, stderr_of, wait_with_timeout,
    VARYING_SOURCE,
};
use serde_json::Value;

const CYCLONE_PEER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/interop/hrv_peer.py");
const RCLPY_PEER: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/interop/rclpy_hrv_peer.py"
);
/// Both nodes stop by themselves after this long, whatever happens to the test.
const NODE_DURATION_S: &str = "3600";
/// Longest a peer may take (its own waits are bounded by [`LISTEN_AT_MOST_S`]).
const PEER_TIMEOUT: Duration = Duration::from_secs(900);
/// The Cyclone peer's bound on listening for the counts it is asked for.
const LISTEN_AT_MOST_S: &str = "600";
/// Longest wait for a node to exit after SIGTERM.
const EXIT_TIMEOUT: Duration = Duration::from_secs(60);

/// Every metric of the panel, by name (the one table the CSV, the message and the docs use).
fn metrics() -> impl Iterator<Item = &'static str> {
    sh_cardio::hrv::metrics::FIELDS.iter().map(|f| f.name)
}

/// `sh_cardio hrv ARGS` on `domain_id`, stopping by itself after [`NODE_DURATION_S`].
fn spawn_hrv(domain_id: u16, args: &[&str]) -> Child {
    let mut all = vec!["--duration-s", NODE_DURATION_S];
    all.extend_from_slice(args);
    spawn_sh_cardio(domain_id, "hrv", &all)
}

/// `sh_cardio node` as the source ([`VARYING_SOURCE`]) at `time_scale`, with `extra` arguments.
fn spawn_source(domain_id: u16, time_scale: &str, extra: &[&str]) -> Child {
    let mut args: Vec<&str> = VARYING_SOURCE.to_vec();
    args.extend(["--duration-s", NODE_DURATION_S, "--time-scale", time_scale]);
    args.extend_from_slice(extra);
    spawn_node(domain_id, &args)
}

/// Stops `child` with SIGTERM and returns its stderr; fails when it did not exit cleanly.
fn stop(mut child: Child, what: &str) -> String {
    signal(&child, "TERM");
    let status = wait_with_timeout(&mut child, EXIT_TIMEOUT, what);
    let stderr = stderr_of(&mut child);
    assert!(status.success(), "{what} exit {status}: {stderr}");
    stderr
}

/// Runs `command` (a peer) to its end; returns its JSON.
fn run_peer(mut command: Command, domain_id: u16) -> Value {
    let child = peer_on_domain(&mut command, domain_id)
        .spawn()
        .expect("start the peer");
    peer_json(child)
}

/// The Cyclone peer in `listen` mode with `args`, once it has matched every hrv writer it
/// listens to (so that a source started afterwards can send nothing it misses).
fn ready_listener(domain_id: u16, args: &[&str]) -> Child {
    use std::io::BufRead;
    let mut command = cyclone(&["listen", &domain_id.to_string(), LISTEN_AT_MOST_S]);
    command.args(args).arg("--ready");
    let mut child = peer_on_domain(&mut command, domain_id)
        .spawn()
        .expect("start the peer");
    let mut line = String::new();
    let mut out = std::io::BufReader::new(child.stdout.as_mut().expect("piped stdout"));
    out.read_line(&mut line).expect("the peer's first line");
    assert_eq!(line.trim(), "ready", "peer: {}", stderr_of(&mut child));
    child
}

/// Waits for the peer `child` to end; returns its JSON (the last line of its stdout).
fn peer_json(child: Child) -> Value {
    let output = {
        let pid = child.id();
        let waiter = std::thread::spawn(move || child.wait_with_output());
        let deadline = std::time::Instant::now() + PEER_TIMEOUT;
        while !waiter.is_finished() {
            if std::time::Instant::now() > deadline {
                let _ = Command::new("kill").arg(pid.to_string()).status();
                panic!("the peer did not finish within {PEER_TIMEOUT:?}");
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        waiter.join().unwrap().expect("peer output")
    };
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "peer failed: {stderr}");
    let stdout = String::from_utf8_lossy(&output.stdout);
    let json = stdout.lines().last().unwrap_or_default();
    serde_json::from_str(json).unwrap_or_else(|e| panic!("peer JSON: {e}\n{stdout}"))
}

fn cyclone(args: &[&str]) -> Command {
    let mut command = Command::new(process::python());
    command.arg(CYCLONE_PEER).args(args);
    command
}

fn f64_of(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn u64_of(v: &Value) -> u64 {
    v.as_u64().unwrap_or_else(|| panic!("not a count: {v}"))
}

fn array_of(v: &Value) -> &Vec<Value> {
    v.as_array().unwrap_or_else(|| panic!("not an array: {v}"))
}

/// Updates the hrv node could not send, from its run summary ("… N updates (M not sent) …").
fn not_sent(hrv_log: &str) -> u64 {
    hrv_log
        .split(" not sent)")
        .next()
        .and_then(|head| head.rsplit('(').next())
        .and_then(|n| n.trim().parse().ok())
        .unwrap_or_else(|| panic!("no update count in the hrv node's summary: {hrv_log}"))
}

/// The names `not_computed` lists.
fn listed(message: &Value) -> Vec<String> {
    array_of(&message["not_computed"])
        .iter()
        .map(|e| {
            let entry = e.as_str().expect("a string");
            let (name, code) = entry.split_once(':').expect("field:reason_code");
            assert!(
                [
                    "too_few_beats",
                    "window_too_short",
                    "undefined",
                    "not_requested"
                ]
                .contains(&code),
                "{entry}"
            );
            name.to_string()
        })
        .collect()
}

/// Every metric is finite unless listed in `not_computed`, and NaN (null) when listed.
fn assert_values_or_listed(message: &Value) {
    let listed = listed(message);
    for name in metrics() {
        let value = &message[name];
        if listed.iter().any(|l| l == name) {
            assert!(value.is_null(), "{name} listed but {value}");
        } else {
            assert!(
                value.as_f64().is_some_and(f64::is_finite),
                "{name} = {value} not listed in {:?}",
                message["not_computed"]
            );
        }
    }
}

/// Values of a full window of the model at rest (about 60-75 beats/min).
fn assert_physiological(message: &Value) {
    let mean_rr = f64_of(&message["mean_rr_ms"]);
    assert!((400.0..=1500.0).contains(&mean_rr), "mean RR {mean_rr} ms");
    let hr = f64_of(&message["mean_hr_bpm"]);
    assert!((40.0..=150.0).contains(&hr), "mean HR {hr}/min");
    assert!(
        (60_000.0 / mean_rr - hr).abs() < 0.1 * hr,
        "HR {hr} vs RR {mean_rr}"
    );
    for name in ["sdnn_ms", "rmssd_ms", "sd1_ms", "sd2_ms"] {
        let v = f64_of(&message[name]);
        assert!((0.0..500.0).contains(&v), "{name} = {v}");
    }
    let (lf, hf) = (f64_of(&message["lf_nu"]), f64_of(&message["hf_nu"]));
    assert!((lf + hf - 100.0).abs() < 1e-6, "LF {lf} + HF {hf} n.u.");
}

/// Stamp (ns) → beat index of the heartbeats a peer saw.
fn beats_by_stamp(beats: &[Value]) -> Vec<(i64, u64)> {
    beats
        .iter()
        .map(|b| (b[3].as_i64().unwrap(), u64_of(&b[0])))
        .collect()
}

/// The beats a peer saw whose stamp lies in the window of `message`.
fn beats_in_window(beats: &[(i64, u64)], message: &Value) -> usize {
    let (start, end) = (
        message["window_start"].as_i64().unwrap(),
        message["window_end"].as_i64().unwrap(),
    );
    beats
        .iter()
        .filter(|(s, _)| (start..=end).contains(s))
        .count()
}

#[test]
fn cyclone_sees_hrv_that_agrees_with_the_heartbeats_it_saw() {
    let domain = 200;
    let _net = sandbox::confine();
    let hrv = spawn_hrv(domain, &[]);
    // 450 beats (six minutes of the source's time or more): the windows of the last minute
    // and more lie wholly inside what the peer saw.
    let peer = ready_listener(
        domain,
        &[
            "--heartbeat",
            "/heartbeat",
            "--hrv",
            "/hrv",
            "--count",
            "20",
            "--heartbeats",
            "450",
        ],
    );
    let sim = spawn_source(domain, "25", &[]);
    let r = peer_json(peer);
    stop(sim, "the sim node");
    let hrv_log = stop(hrv, "the hrv node");
    let messages = array_of(&r["hrv"]["/hrv"]);
    let beats = beats_by_stamp(array_of(&r["heartbeats"]["/heartbeat"]));
    assert!(
        messages.len() >= 20,
        "{} hrv messages\n{hrv_log}",
        messages.len()
    );
    assert!(beats.len() >= 450, "{} heartbeats", beats.len());
    let first_seen = beats[0].0;
    let mut checked = 0;
    let mut short_windows = 0;
    for m in messages {
        assert_values_or_listed(m);
        assert_eq!(
            m["header"], m["window_end"],
            "header.stamp is the window end"
        );
        assert_eq!(f64_of(&m["window_s"]), 300.0);
        assert_eq!(m["method"], "neurokit2");
        assert!(!m["method_summary"].as_str().unwrap().is_empty());
        assert_eq!(u64_of(&m["beats_missing"]), 0);
        assert_eq!(u64_of(&m["beats_refused"]), 0);
        assert!(f64_of(&m["window_covered_s"]) <= 300.0);
        let end = m["window_end"].as_i64().unwrap();
        if end >= first_seen {
            // The window ends at a beat the peer saw too.
            assert!(
                beats.iter().any(|(s, _)| *s == end),
                "window end {end} is no heartbeat's stamp"
            );
        }
        if m["window_start"].as_i64().unwrap() >= first_seen {
            assert_eq!(
                u64_of(&m["beats_used"]) as usize,
                beats_in_window(&beats, m),
                "beats used vs heartbeats seen in the window"
            );
            checked += 1;
        }
        if f64_of(&m["window_covered_s"]) < 60.0 {
            short_windows += 1;
            let listed = listed(m);
            assert!(
                listed.iter().any(|l| l == "lf_power_ms2")
                    && listed.iter().any(|l| l == "vlf_power_ms2"),
                "a window under a minute cannot give LF or VLF: {:?}",
                m["not_computed"]
            );
        }
    }
    assert!(
        checked >= 10,
        "only {checked} windows inside what the peer saw"
    );
    assert!(short_windows >= 1, "the first windows are short");
    let last = messages.last().unwrap();
    assert!(f64_of(&last["window_covered_s"]) > 240.0, "{last}");
    assert_physiological(last);
    // Updates every 5 s of the source's time: window ends about 5 s apart (an update the hrv
    // node could not send, which it counts, leaves a longer gap).
    let ends: Vec<i64> = messages
        .iter()
        .map(|m| m["window_end"].as_i64().unwrap())
        .collect();
    let unsent = not_sent(&hrv_log);
    for pair in ends.windows(2) {
        let gap_s = (pair[1] - pair[0]) as f64 * 1e-9;
        assert!(
            gap_s >= 4.0 && (gap_s <= 7.5 || unsent > 0),
            "updates {gap_s} s apart\n{hrv_log}"
        );
    }
}

#[test]
fn bad_heartbeats_are_counted_and_never_become_numbers() {
    let domain = 201;
    let _net = sandbox::confine();
    let hrv = spawn_hrv(domain, &[]);
    // The stream is written at once; the peer listens until 40 updates arrived.
    let r = run_peer(
        cyclone(&[
            "inject",
            &domain.to_string(),
            LISTEN_AT_MOST_S,
            "--heartbeat-out",
            "/heartbeat",
            "--hrv",
            "/hrv",
            "--ready",
            "--count",
            "40",
        ]),
        domain,
    );
    let hrv_log = stop(hrv, "the hrv node");
    let injected = &r["injected"];
    let messages = array_of(&r["hrv"]["/hrv"]);
    assert!(
        messages.len() >= 40,
        "{} hrv messages\n{hrv_log}",
        messages.len()
    );
    for m in messages {
        assert_values_or_listed(m);
    }
    let last = messages.last().unwrap();
    assert_eq!(
        u64_of(&last["beats_refused"]),
        u64_of(&injected["refused"]),
        "{injected}"
    );
    assert_eq!(u64_of(&last["beats_missing"]), u64_of(&injected["missing"]));
    assert!(u64_of(&last["beats_received"]) <= u64_of(&injected["sent"]));
    assert_physiological(last);
    assert!(hrv_log.contains("heartbeats received"), "{hrv_log}");
}

#[test]
fn a_burst_at_time_scale_100_loses_no_beat() {
    let domain = 202;
    let _net = sandbox::confine();
    let hrv = spawn_hrv(domain, &["--report", "/dev/stderr"]);
    let peer = ready_listener(
        domain,
        &[
            "--heartbeat",
            "/heartbeat",
            "--hrv",
            "/hrv",
            "--count",
            "50",
            "--heartbeats",
            "500",
        ],
    );
    let sim = spawn_source(domain, "100", &[]);
    let r = peer_json(peer);
    stop(sim, "the sim node");
    stop(hrv, "the hrv node");
    let messages = array_of(&r["hrv"]["/hrv"]);
    let beats = beats_by_stamp(array_of(&r["heartbeats"]["/heartbeat"]));
    assert!(beats.len() >= 500, "{} heartbeats", beats.len());
    assert!(messages.len() >= 50, "{} hrv messages", messages.len());
    for m in messages {
        assert_eq!(u64_of(&m["beats_missing"]), 0, "{m}");
        assert_eq!(u64_of(&m["beats_refused"]), 0);
        assert_values_or_listed(m);
    }
    // Between two updates the hrv node received exactly the beats the peer saw between them
    // (the first and last updates whose window ends the peer saw: its heartbeat reader may
    // have matched the source after the hrv node's).
    let index_at = |m: &Value| {
        let end = m["window_end"].as_i64().unwrap();
        beats.iter().find(|(s, _)| *s == end).map(|(_, i)| *i)
    };
    let seen: Vec<(&Value, u64)> = messages
        .iter()
        .filter_map(|m| index_at(m).map(|i| (m, i)))
        .collect();
    assert!(
        seen.len() >= 2,
        "window ends are not heartbeats the peer saw"
    );
    let ((first, i0), (last, i1)) = (seen[0], seen[seen.len() - 1]);
    assert_eq!(
        u64_of(&last["beats_received"]) - u64_of(&first["beats_received"]),
        i1 - i0
    );
}

#[test]
fn the_namespace_selects_the_patient() {
    let domain = 203;
    let _net = sandbox::confine();
    let hrv_b = spawn_hrv(domain, &["--namespace", "patient_b"]);
    // In the root namespace, reading patient_a's heartbeats by a remap.
    let hrv_a = spawn_hrv(
        domain,
        &[
            "--ros-args",
            "-r",
            "heartbeat:=/patient_a/heartbeat",
            "-p",
            "update_period_s:=10",
        ],
    );
    let peer = ready_listener(
        domain,
        &[
            "--heartbeat",
            "/patient_a/heartbeat",
            "/patient_b/heartbeat",
            "--hrv",
            "/patient_b/hrv",
            "/hrv",
            "--count",
            "5",
            "--heartbeats",
            "10",
        ],
    );
    let sim_a = spawn_source(domain, "25", &["--namespace", "patient_a"]);
    let sim_b = spawn_source(
        domain,
        "25",
        &[
            "--set",
            "seed=2",
            "--ros-args",
            "-r",
            "__ns:=/patient_b",
            "-p",
            "theta_cna_s:=2.5",
        ],
    );
    let r = peer_json(peer);
    for (child, what) in [
        (sim_a, "sim a"),
        (sim_b, "sim b"),
        (hrv_a, "hrv a"),
        (hrv_b, "hrv b"),
    ] {
        stop(child, what);
    }
    let stamps = |topic: &str| -> Vec<i64> {
        beats_by_stamp(array_of(&r["heartbeats"][topic]))
            .iter()
            .map(|b| b.0)
            .collect()
    };
    let (a, b) = (
        stamps("/patient_a/heartbeat"),
        stamps("/patient_b/heartbeat"),
    );
    for (topic, own, other, period_s) in [("/patient_b/hrv", &b, &a, 5.0), ("/hrv", &a, &b, 10.0)] {
        let messages = array_of(&r["hrv"][topic]);
        assert!(messages.len() >= 5, "{topic}: {} messages", messages.len());
        for m in messages {
            let end = m["window_end"].as_i64().unwrap();
            // From the first beat of its patient the peer saw (its heartbeat reader may have
            // matched that source after the hrv node's).
            if end >= own[0] {
                assert!(
                    own.contains(&end),
                    "{topic} window end {end} is not its patient's beat"
                );
            }
            assert!(!other.contains(&end));
        }
        let ends: Vec<i64> = messages
            .iter()
            .map(|m| m["window_end"].as_i64().unwrap())
            .collect();
        let gap_s = (ends[ends.len() - 1] - ends[ends.len() - 2]) as f64 * 1e-9;
        assert!(
            (period_s - 1.5..=period_s + 2.5).contains(&gap_s),
            "{topic}: {gap_s} s"
        );
    }
}

#[test]
fn rclpy_reads_hrv_sets_and_refuses_parameters_computes_on_request_and_follows_a_reset() {
    let domain = 204;
    let _net = sandbox::confine();
    let ros = sandbox::ros2_env();
    let hrv = spawn_hrv(domain, &["--ros-args", "-p", "update_period_s:=5"]);
    let sim = spawn_source(domain, "20", &[]);
    let mut command = ros.python();
    command.arg(RCLPY_PEER);
    let r = run_peer(command, domain);
    stop(sim, "the sim node");
    let hrv_log = stop(hrv, "the hrv node");
    assert!(r["first"].is_object(), "no hrv sample: {r}\n{hrv_log}");
    assert_values_or_listed(&r["first"]);
    assert_eq!(r["parameter_services"], true);
    assert_eq!(r["get_before"]["window_s"][0], 300.0);
    assert_eq!(r["get_before"]["method"][1], "neurokit2");
    assert_eq!(
        r["set_window"][0]["successful"], true,
        "{}",
        r["set_window"]
    );
    let after = &r["after_set"];
    assert!(after.is_object(), "no sample with window_s 60: {r}");
    assert!(f64_of(&after["window_covered_s"]) <= 60.0);
    for refused in array_of(&r["refused"]) {
        assert_eq!(refused[0]["successful"], false, "{refused}");
        assert!(!refused[0]["reason"].as_str().unwrap().is_empty());
    }
    assert_eq!(
        r["get_after"]["window_s"][0], 60.0,
        "a refusal changes nothing"
    );
    assert_eq!(r["get_after"]["update_period_s"][0], 5.0);
    assert_eq!(r["get_after"]["method"][1], "neurokit2");
    assert_eq!(f64_of(&r["after_refusals"]["window_s"]), 60.0);
    let compute = &r["compute"];
    assert_eq!(compute["success"], true, "{compute}");
    assert_values_or_listed(&compute["metrics"]);
    assert!(u64_of(&compute["metrics"]["beats_used"]) > 0);
    assert_eq!(r["reset"]["success"], true, "{}", r["reset"]);
    let (before, after) = (&r["before_reset"], &r["after_reset"]);
    assert!(after.is_object(), "no sample after the reset: {r}");
    assert_eq!(
        u64_of(&after["source_restarts"]),
        u64_of(&before["source_restarts"]) + 1
    );
    assert!(
        u64_of(&after["beats_used"]) < u64_of(&before["beats_used"]),
        "the window restarted: {} beats after, {} before",
        after["beats_used"],
        before["beats_used"]
    );
    assert!(f64_of(&after["window_covered_s"]) <= 10.0, "{after}");
    assert_eq!(
        u64_of(&after["beats_missing"]),
        0,
        "a restart is not a loss"
    );
    // The node's log reaches ROS 2 tools on /rosout: start-up, the accepted change, the reset.
    let rosout: Vec<(u64, &str)> = array_of(&r["rosout"])
        .iter()
        .map(|l| (u64_of(&l["level"]), l["msg"].as_str().unwrap()))
        .collect();
    let logged = |text: &str| rosout.iter().find(|(_, m)| m.contains(text));
    let info = 20; // rcl_interfaces/msg/Log INFO
    assert_eq!(
        logged("update every 5 s").map(|l| l.0),
        Some(info),
        "{rosout:?}"
    );
    assert_eq!(
        logged("parameter change: window_s = 60 s").map(|l| l.0),
        Some(info),
        "{rosout:?}"
    );
    assert!(logged("the source restarted").is_some(), "{rosout:?}");
}

#[test]
fn the_launch_file_starts_the_hrv_node_beside_the_simulator_when_asked() {
    let domain = 205;
    let _net = sandbox::confine();
    let launch = |args: &[&str]| -> Vec<Vec<String>> {
        let output = Command::new(process::python())
            .arg(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/tests/interop/check_launch_file.py"
            ))
            .arg(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/launch_scripts/sh_cardio.launch.py"
            ))
            .args(["--function", "launch_hrv"])
            .arg(format!("binary:={}", env!("CARGO_BIN_EXE_sh_cardio")))
            .args(args)
            .output()
            .expect("run the launch-file checker");
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
        serde_json::from_slice(&output.stdout).expect("commands JSON")
    };
    assert!(launch(&[]).is_empty(), "no hrv node unless hrv:=true");
    let commands = launch(&["hrv:=true", "namespace:=lf", "hrv_window_s:=60"]);
    assert_eq!(commands.len(), 1);
    let command = &commands[0];
    let mut child = on_domain(
        Command::new(&command[0])
            .args(&command[1..])
            .args(["--duration-s", "2"]),
        domain,
    )
    .stdout(Stdio::null())
    .stderr(Stdio::piped())
    .spawn()
    .expect("start the launch file's hrv command");
    let status = wait_with_timeout(&mut child, EXIT_TIMEOUT, "launch hrv command");
    let stderr = stderr_of(&mut child);
    assert!(status.success(), "{command:?}: {stderr}");
    assert!(stderr.contains("/lf/hrv on domain 205"), "{stderr}");
    assert!(
        stderr.contains("/lf/heartbeat → /lf/hrv, window 60 s"),
        "{stderr}"
    );
}

#[test]
fn with_hrv_sh_runs_both_nodes_and_the_hrv_node_reads_the_beats() {
    /// Beats the hrv node must have received before the simulator is stopped.
    const BEATS: u64 = 20;
    let domain = 206;
    let _net = sandbox::confine();
    let mut child = Command::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/launch_scripts/with_hrv.sh"
    ))
    .args(["--time-scale", "20", "--duration-s", NODE_DURATION_S])
    .env("SH_CARDIO", env!("CARGO_BIN_EXE_sh_cardio"))
    .env("NAMESPACE", "ward")
    .env("HRV_ARGS", "--ros-args -p update_period_s:=2 --")
    .env("ROS_DOMAIN_ID", domain.to_string())
    .env("ROS_LOCALHOST_ONLY", "1")
    .env_remove("ROS_AUTOMATIC_DISCOVERY_RANGE")
    .env("RUST_LOG", "sh_cardio=info")
    .stdout(Stdio::null())
    .stderr(Stdio::piped())
    .spawn()
    .expect("start with_hrv.sh");
    // Until the hrv node says it has the beats, then the simulator ends (as when its
    // --duration-s runs out): the script stops the hrv node too and exits with the
    // simulator's status.
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let mut peer = support::Peer::new(&runtime, domain, "with_hrv_checker");
    let hrv = peer.subscribe::<sh_cardio::interfaces::HrvMetrics>("/ward/hrv", 100);
    support::wait_for(
        &runtime,
        &hrv,
        support::DATA_TIMEOUT,
        "an hrv update of 20 beats",
        |m| m.beats_received >= BEATS,
    );
    let sim = child_running(child.id(), "node")
        .unwrap_or_else(|| panic!("no `sh_cardio node` under with_hrv.sh"));
    let _ = Command::new("kill")
        .args(["-TERM", &sim.to_string()])
        .status();
    let status = wait_with_timeout(&mut child, EXIT_TIMEOUT, "with_hrv.sh");
    let stderr = stderr_of(&mut child);
    assert!(status.success(), "{stderr}");
    assert!(stderr.contains("/ward/heartbeat → /ward/hrv"), "{stderr}");
    let summary = stderr
        .lines()
        .find(|l| l.starts_with("sh_cardio hrv: "))
        .unwrap_or_else(|| panic!("no hrv summary: {stderr}"));
    let received: u64 = summary["sh_cardio hrv: ".len()..]
        .split_whitespace()
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{summary}"));
    assert!(received >= BEATS, "{summary}");
    assert!(!summary.contains(" 0 updates"), "{summary}");
}

/// The pid of a child of `parent` running `sh_cardio SUBCOMMAND` (from /proc).
fn child_running(parent: u32, subcommand: &str) -> Option<u32> {
    let children =
        std::fs::read_to_string(format!("/proc/{parent}/task/{parent}/children")).ok()?;
    children
        .split_whitespace()
        .filter_map(|pid| pid.parse::<u32>().ok())
        .find(|pid| {
            std::fs::read(format!("/proc/{pid}/cmdline")).is_ok_and(|cmdline| {
                cmdline
                    .split(|b| *b == 0)
                    .nth(1)
                    .is_some_and(|arg| arg == subcommand.as_bytes())
            })
        })
}
