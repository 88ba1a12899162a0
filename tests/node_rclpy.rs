//! A real ROS 2 peer against the node: rclpy on Fast DDS (ROS 2 Kilted from PyPI wheels), with
//! `sh_cardio_msgs` built from `msg/` by colcon, exactly as a ROS user builds it
//! (`scripts/setup-ros2-env.sh`, made on first use by the sandbox harness). The peer
//! (`tests/interop/rclpy_peer.py`) runs one mode per test and prints what it saw as JSON; the
//! assertions are here. The node uses its default service mapping (`fastdds`).
//!
//! Every test runs in the sandbox's private network namespace (loopback only) on its own
//! domain (120-127). The peer waits for conditions (counts, a status showing a change) with
//! generous deadlines, and what is checked holds however slowly a loaded machine runs either
//! side: counts, order, exact values, and causal bounds (a reset's new run starts between its
//! request and its reply on ROS time). Latency is printed, not asserted; the wall-clock figures
//! are what `cargo bench --bench node_timing` and `tests/interop/bench_node.sh` print.
//!
//! Checks of defects known to be in the node and being fixed are collected per test and
//! reported together at its end (`Defects`), after everything else has passed, so that one run
//! lists all of them.

#[path = "node_support/process.rs"]
mod process;
#[path = "sandbox/mod.rs"]
mod sandbox;

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::Duration;

use process::{drain, signal, spawn_node, stderr_of, wait_with_timeout};
use serde_json::Value;

/// The peer script.
const PEER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/interop/rclpy_peer.py");
/// The user tool exercised by `rr_to_csv_records_contiguous_beats_under_a_namespace`.
const RR_TO_CSV: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tools/rclpy/rr_to_csv.py");
/// The node stops by itself after this long, whatever happens to the test.
const NODE_DURATION_S: &str = "3600";
/// Longest a peer mode may take (the slowest, `services` and `parameters`, take about a minute
/// on an idle machine; each of their waits is bounded in the peer).
const PEER_TIMEOUT: Duration = Duration::from_secs(1200);
/// The node's integration step h, ns: the mapping from wall time to steps rounds down to it.
const STEP_NS: i64 = 1_000_000;
/// How far this host's wall clock (which the peer reads) and the monotonic clock the node paces
/// with may come apart during a test: NTP slews them alike; this covers a small step.
const CLOCKS_TOLERANCE_NS: i64 = 3_000_000;

/// What one run of the node with a Python peer gave.
struct Run {
    /// The peer's JSON (stdout), `Value::Null` when it printed none.
    result: Value,
    peer_stdout: String,
    peer_stderr: String,
    node_stderr: String,
}

/// Starts the node on `domain` with `node_args`, runs `script` (the peer or a tool) with
/// `args` in the ROS 2 environment, stops the node with SIGTERM, and checks that both exited
/// successfully.
fn run_with_node(domain: u16, node_args: &[&str], script: &str, args: &[&str]) -> Run {
    let _net = sandbox::confine();
    let ros = sandbox::ros2_env();
    let mut all_node_args = vec!["--duration-s", NODE_DURATION_S];
    all_node_args.extend_from_slice(node_args);
    let mut node = spawn_node(domain, &all_node_args);
    let mut command: Command = ros.python();
    let mut peer = command
        .arg(script)
        .args(args)
        .env("ROS_DOMAIN_ID", domain.to_string())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start the rclpy peer");
    let pipes = drain(&mut peer);
    let peer_status = wait_with_timeout(&mut peer, PEER_TIMEOUT, "the rclpy peer");
    let peer_stdout = pipes.stdout.join().expect("stdout reader");
    let peer_stderr = pipes.stderr.join().expect("stderr reader");
    signal(&node, "TERM");
    let node_status =
        wait_with_timeout(&mut node, Duration::from_secs(60), "the node after SIGTERM");
    let node_stderr = stderr_of(&mut node);
    assert!(
        peer_status.success(),
        "{script} {args:?} failed ({peer_status}):\n{peer_stderr}\nnode:\n{node_stderr}"
    );
    assert!(
        node_status.success(),
        "node exit {node_status}: {node_stderr}"
    );
    let result = serde_json::from_str(peer_stdout.trim()).unwrap_or(Value::Null);
    Run {
        result,
        peer_stdout,
        peer_stderr,
        node_stderr,
    }
}

/// Runs one mode of the peer; returns its JSON and the node's stderr.
fn run_peer(domain: u16, node_args: &[&str], mode_args: &[&str]) -> (Value, String) {
    let run = run_with_node(domain, node_args, PEER, mode_args);
    assert!(
        run.result.is_object(),
        "the peer printed no JSON object: {}\nstderr: {}",
        run.peer_stdout,
        run.peer_stderr
    );
    assert_eq!(
        run.result["rmw"], "rmw_fastrtps_cpp",
        "the peer runs on Fast DDS"
    );
    (run.result, run.node_stderr)
}

/// Failed checks of known node defects, reported together at the end of a test.
#[derive(Default)]
struct Defects(Vec<String>);

impl Defects {
    fn check(&mut self, ok: bool, what: impl Into<String>) {
        if !ok {
            self.0.push(what.into());
        }
    }

    fn assert_none(self) {
        assert!(
            self.0.is_empty(),
            "known node defects still show:\n  - {}",
            self.0.join("\n  - ")
        );
    }
}

fn f64_of(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn u64_of(v: &Value) -> u64 {
    v.as_u64()
        .unwrap_or_else(|| panic!("not an unsigned integer: {v}"))
}

fn str_of(v: &Value) -> &str {
    v.as_str().unwrap_or_else(|| panic!("not a string: {v}"))
}

fn array_of(v: &Value) -> &Vec<Value> {
    v.as_array().unwrap_or_else(|| panic!("not an array: {v}"))
}

/// A service call's reply; fails the test when there was none.
fn reply(call: &Value) -> &Value {
    assert!(call["reply"].is_object(), "no reply: {call}");
    &call["reply"]
}

fn assert_success(call: &Value) {
    let r = reply(call);
    assert_eq!(r["success"], true, "{r}");
}

/// The node's `rr_interval_s` range in every regime the tests use (40-200 beats/min).
const RR_RANGE_S: std::ops::RangeInclusive<f64> = 0.3..=2.0;
/// Arterial pressure range of the model in the tests' regimes.
const PRESSURE_RANGE_MMHG: std::ops::RangeInclusive<f64> = 30.0..=220.0;

#[test]
fn rclpy_sees_the_node_its_topics_and_services_with_their_types() {
    let (r, _) = run_peer(120, &[], &["graph"]);
    assert_eq!(r["complete"], true, "the node's graph never completed: {r}");
    let nodes = array_of(&r["nodes"]);
    assert!(
        nodes
            .iter()
            .any(|n| n["name"] == "sh_cardio" && n["namespace"] == "/"),
        "{nodes:?}"
    );
    let topics = &r["topics"];
    for (topic, ty) in [
        ("/blood_pressure", "sh_cardio_msgs/msg/BloodPressure"),
        ("/neural_activity", "sh_cardio_msgs/msg/NeuralActivity"),
        ("/heartbeat", "sh_cardio_msgs/msg/Heartbeat"),
        ("/status", "sh_cardio_msgs/msg/SimulationStatus"),
        ("/rosout", "rcl_interfaces/msg/Log"),
        ("/parameter_events", "rcl_interfaces/msg/ParameterEvent"),
    ] {
        assert_eq!(topics[topic], serde_json::json!([ty]), "{topic}: {topics}");
    }
    let services = &r["services"];
    for (service, ty) in [
        ("/set_delays", "sh_cardio_msgs/srv/SetDelays"),
        ("/set_noise", "sh_cardio_msgs/srv/SetNoise"),
        ("/reset", "sh_cardio_msgs/srv/Reset"),
        ("/start_recording", "sh_cardio_msgs/srv/StartRecording"),
        ("/stop_recording", "sh_cardio_msgs/srv/StopRecording"),
        (
            "/sh_cardio/describe_parameters",
            "rcl_interfaces/srv/DescribeParameters",
        ),
        (
            "/sh_cardio/get_parameter_types",
            "rcl_interfaces/srv/GetParameterTypes",
        ),
        (
            "/sh_cardio/get_parameters",
            "rcl_interfaces/srv/GetParameters",
        ),
        (
            "/sh_cardio/list_parameters",
            "rcl_interfaces/srv/ListParameters",
        ),
        (
            "/sh_cardio/set_parameters",
            "rcl_interfaces/srv/SetParameters",
        ),
        (
            "/sh_cardio/set_parameters_atomically",
            "rcl_interfaces/srv/SetParametersAtomically",
        ),
    ] {
        assert_eq!(
            services[service],
            serde_json::json!([ty]),
            "{service}: {services}"
        );
    }
    // The node's publishers offer the QoS the README promises.
    let offered = |topic: &str| -> Value {
        let endpoints = array_of(&r["publishers"][topic]);
        let ours: Vec<&Value> = endpoints
            .iter()
            .filter(|e| e["node_name"] == "sh_cardio")
            .collect();
        assert_eq!(
            ours.len(),
            1,
            "one publisher of {topic} by the node: {endpoints:?}"
        );
        ours[0]["qos"].clone()
    };
    for topic in ["/blood_pressure", "/neural_activity", "/heartbeat"] {
        let qos = offered(topic);
        assert_eq!(qos["reliability"], "RELIABLE", "{topic}: {qos}");
        assert_eq!(qos["durability"], "VOLATILE", "{topic}: {qos}");
    }
    let status = offered("/status");
    assert_eq!(status["reliability"], "RELIABLE", "{status}");
    assert_eq!(status["durability"], "TRANSIENT_LOCAL", "{status}");

    let mut defects = Defects::default();
    defects.check(
        r["clock_types"] == serde_json::json!(["rosgraph_msgs/msg/Clock"]),
        format!(
            "/clock has the types {} (publishers {}, subscribers {})",
            r["clock_types"], r["publishers"]["/clock"], r["subscribers"]["/clock"]
        ),
    );
    defects.assert_none();
}

/// Samples of each 100 Hz topic (and of /clock) the peer waits for: enough to prove the stream
/// flows and to check its stamps.
const MIN_SAMPLES: u64 = 20;
/// Beats and statuses the peer waits for.
const MIN_BEATS: u64 = 3;
const MIN_STATUSES: u64 = 3;

/// Checks that a restart the peer asked for (`sent_ns` before the request, `replied_ns` after
/// the reply, on the wall clock) started its run, `origin_ns` on ROS time, in between: the node
/// applies the command between the two and starts the new run on the wall-clock mapping at
/// that instant, rounded down to a whole step. A run that starts before its request was sent
/// is simulated time fallen behind the wall clock.
fn assert_restart_between_request_and_reply(restart: &Value, what: &str) {
    assert_success(&restart["call"]);
    let at = |key: &str| {
        restart[key]
            .as_i64()
            .unwrap_or_else(|| panic!("{what}: no {key}: {restart}"))
    };
    let (sent, replied, origin) = (at("sent_ns"), at("replied_ns"), at("origin_ns"));
    assert!(
        origin > sent - STEP_NS - CLOCKS_TOLERANCE_NS,
        "{what}: the new run starts {:.3} ms before its request was sent",
        (sent - origin) as f64 * 1e-6
    );
    assert!(
        origin <= replied + CLOCKS_TOLERANCE_NS,
        "{what}: the new run starts {:.3} ms after the reply",
        (origin - replied) as f64 * 1e-6
    );
}

#[test]
fn rclpy_receives_every_topic_with_default_qos_a_late_joiner_clock_and_rosout() {
    let (r, _) = run_peer(
        121,
        &["--set", "node.clock=always"],
        &[
            "topics",
            "--seconds",
            "6",
            "--min-samples",
            &MIN_SAMPLES.to_string(),
            "--min-beats",
            &MIN_BEATS.to_string(),
            "--min-statuses",
            &MIN_STATUSES.to_string(),
        ],
    );
    let listen_s = f64_of(&r["listen_s"]);
    // The peer waited for that many (keep-last and best-effort QoS drop what it is too slow
    // for): the check is that samples flow, not a delivery rate.
    for topic in [
        "blood_pressure",
        "neural_activity",
        "blood_pressure_best_effort",
    ] {
        let t = &r[topic];
        let count = u64_of(&t["count"]);
        assert!(
            count >= MIN_SAMPLES,
            "{topic}: {count} samples in {listen_s} s"
        );
        assert_eq!(t["stamps_increasing"], true, "{topic}");
        assert_eq!(t["sim_time_increasing"], true, "{topic}");
    }
    let p = &r["blood_pressure"]["fields"]["pressure_mmhg"];
    assert!(PRESSURE_RANGE_MMHG.contains(&f64_of(&p["min"])), "{p}");
    assert!(PRESSURE_RANGE_MMHG.contains(&f64_of(&p["max"])), "{p}");
    let phase = &r["neural_activity"]["fields"]["sinus_phase"];
    assert!(
        f64_of(&phase["min"]) >= 0.0 && f64_of(&phase["max"]) <= 1.0,
        "{phase}"
    );

    let hb = &r["heartbeat"];
    let beats = array_of(&hb["beats"]);
    assert!(
        beats.len() as u64 >= MIN_BEATS,
        "{} beats in {listen_s} s",
        beats.len()
    );
    let indices: Vec<u64> = beats.iter().map(|b| u64_of(&b["beat_index"])).collect();
    assert!(indices.windows(2).all(|w| w[1] == w[0] + 1), "{indices:?}");
    for b in beats {
        assert!(RR_RANGE_S.contains(&f64_of(&b["rr_interval_s"])), "{b}");
        assert!(
            f64_of(&b["systolic_mmhg"]) > f64_of(&b["diastolic_mmhg"]),
            "{b}"
        );
    }
    assert_eq!(hb["stamps_increasing"], true);

    let statuses = array_of(&r["status"]["all"]);
    assert!(
        statuses.len() as u64 >= MIN_STATUSES,
        "{} status samples",
        statuses.len()
    );
    let last = statuses.last().unwrap();
    assert_eq!(last["time_scale"], 1.0, "{last}");
    assert_eq!(last["preset"], "printed", "{last}");
    assert_eq!(last["theta_cna_s"], 1.65, "{last}");

    // The transient-local late joiner gets the newest status, published before it existed. The
    // peer creates it just after a status arrives, and makes another attempt only when the
    // next status overtook the history (discovery slower than the 1-s period: a starved
    // machine). A volatile writer would not match this reader at all.
    let late = &r["status_late_joiner"];
    eprintln!("late joiner on status: {} attempt(s)", late["attempts"]);
    assert!(u64_of(&late["count"]) >= 1, "{late}");
    assert_eq!(late["first_is_history"], true, "{late}");
    assert_eq!(late["first_stamp_before_match"], true, "{late}");

    let clock = &r["clock"];
    assert!(
        u64_of(&clock["count"]) >= MIN_SAMPLES,
        "/clock (best effort) samples: {clock}"
    );
    assert_eq!(clock["increasing"], true, "{clock}");

    let rosout = array_of(&r["rosout"]);
    assert!(
        rosout
            .iter()
            .any(|l| str_of(&l["msg"]).contains("/sh_cardio on domain 121")),
        "the start-up record reaches a transient-local /rosout reader: {rosout:?}"
    );
}

#[test]
fn rclpy_calls_every_service_and_every_refusal_leaves_the_model_alone() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("rclpy-services-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("record dir");
    let dir_arg = dir.to_string_lossy().into_owned();
    // start_recording paths are confined to record.directory: point it at the test's directory.
    let directory = format!("record.directory={dir_arg}");
    let (r, node_err) = run_peer(
        122,
        &["--set", &directory],
        &["services", "--record-dir", &dir_arg],
    );
    assert_eq!(r["ready"], true, "{r}");
    let mut defects = Defects::default();

    // set_delays: accepted, status and beats follow
    let sd = &r["set_delays"];
    assert_success(&sd["call"]);
    assert!(
        str_of(&reply(&sd["call"])["message"]).contains("theta_cna_s = 2.5"),
        "{sd}"
    );
    assert!(
        sd["status_after"].is_object(),
        "status never showed 2.5/1.5 s: {sd}"
    );
    assert!(
        sd["first_beat_with_new_delays"].is_object(),
        "no beat with 2.5/1.5 s: {sd}"
    );

    // every refusal: success false, the message names the field, nothing changes, publishing goes on
    for (block, fields) in [
        ("set_delays_refused", &["theta_cna_s", "theta_vna_s"][..]),
        (
            "set_noise_refused",
            &["xi_cna_s", "xi_vna_s", "noise_mode"][..],
        ),
        ("set_delays_below_noise_refused", &["xi_cna_s"][..]),
    ] {
        let b = &r[block];
        for call in array_of(&b["replies"]) {
            let rep = reply(call);
            assert_eq!(rep["success"], false, "{block} {}: {rep}", call["label"]);
            let message = str_of(&rep["message"]);
            assert!(message.starts_with("refused"), "{block}: {message}");
            assert!(
                fields.iter().any(|f| message.contains(f)),
                "{block}: {message} names no field"
            );
        }
        assert_eq!(
            b["state_before"], b["state_after"],
            "{block} changed the model: {b}"
        );
        assert_eq!(
            array_of(&b["states_seen"]).len(),
            1,
            "{block}: status showed {}",
            b["states_seen"]
        );
        assert_eq!(
            b["bp_after_refusals"], true,
            "{block}: no sample simulated after the refusals: {b}"
        );
    }

    // set_noise: status shows it, every beat's ξ within ±ξ̂, θ = nominal + ξ in the same message
    let sn = &r["set_noise"];
    assert_success(&sn["call"]);
    assert!(
        sn["status_after"].is_object(),
        "status never showed the noise: {sn}"
    );
    let noisy = array_of(&sn["beats"]);
    assert!(noisy.len() >= 3, "{} beats after set_noise", noisy.len());
    for b in noisy {
        assert!(f64_of(&b["xi_cna_s"]).abs() <= 0.5 + 1e-12, "{b}");
        assert!(f64_of(&b["xi_vna_s"]).abs() <= 0.25 + 1e-12, "{b}");
        defects.check(
            (f64_of(&b["theta_cna_minus_nominal_s"]) - f64_of(&b["xi_cna_s"])).abs() < 1e-9
                && (f64_of(&b["theta_vna_minus_nominal_s"]) - f64_of(&b["xi_vna_s"])).abs() < 1e-9,
            format!("Heartbeat theta - nominal != xi in the same message: {b}"),
        );
    }
    let ps = &r["set_noise_per_step"];
    assert_success(&ps["call"]);
    assert_eq!(ps["status_after"]["noise_mode"], "per-step", "{ps}");
    assert_success(&ps["keep_call"]);
    assert_eq!(
        ps["keep_status_after"]["noise_mode"], "per-step",
        "an empty mode keeps it: {ps}"
    );
    assert_success(&r["set_noise_off"]);

    // reset: simulated time and beat index restart; reseed sets the seed
    let reset = &r["reset"];
    assert_success(&reset["call"]);
    assert!(
        f64_of(&reset["status_after"]["sim_time_s"])
            < f64_of(&reset["status_before"]["sim_time_s"]),
        "{reset}"
    );
    assert!(
        array_of(&reset["beat_indices_after"]).contains(&Value::from(0)),
        "beat 0 after reset: {reset}"
    );
    assert_success(&r["reset_reseed"]["call"]);
    assert_eq!(
        r["reset_reseed"]["status_after"]["seed"], 7,
        "{}",
        r["reset_reseed"]
    );

    // recording: start, refused second start, stop with messages, a file; refusals
    let rec = &r["recording"];
    assert_eq!(reply(&rec["stop_when_idle"])["success"], false, "{rec}");
    assert_success(&rec["start"]);
    assert_eq!(
        rec["status_recording"]["recording_path"], rec["path"],
        "{rec}"
    );
    assert!(
        rec["status_recorded"].is_object(),
        "status never showed recorded messages: {rec}"
    );
    assert_eq!(reply(&rec["start_again"])["success"], false, "{rec}");
    assert_success(&rec["stop"]);
    assert!(u64_of(&reply(&rec["stop"])["message_count"]) > 0, "{rec}");
    assert_eq!(rec["status_after_stop"]["recording"], false, "{rec}");
    assert!(u64_of(&rec["file_size_bytes"]) > 0, "{rec}");
    assert_eq!(reply(&rec["start_unwritable"])["success"], false, "{rec}");
    assert_eq!(rec["status_after_unwritable"]["recording"], false, "{rec}");
    let _ = std::fs::remove_dir_all(&dir);

    // every command and refusal is on /rosout
    let rosout = array_of(&r["rosout"]);
    assert!(
        rosout
            .iter()
            .any(|l| str_of(&l["msg"]).contains("set_delays: refused: theta_cna_s = -1")),
        "{rosout:?}"
    );
    assert!(node_err.contains("shutting down"), "{node_err}");

    // stamps stay on the wall clock over 20 resets (at time_scale 1): each new run starts
    // between its request and its reply
    let restarts = array_of(&r["resets"]["restarts"]);
    assert_eq!(restarts.len() as u64, u64_of(&r["resets"]["count"]));
    for (k, restart) in restarts.iter().enumerate() {
        assert_restart_between_request_and_reply(restart, &format!("reset {k}"));
    }
    defects.assert_none();
}

#[test]
fn rclpy_parameter_client_lists_gets_describes_and_sets_parameters() {
    let (r, node_err) = run_peer(123, &[], &["parameters"]);
    assert_eq!(r["ready"], true, "{r}");
    assert_eq!(r["services_ready"], true, "{r}");
    let mut defects = Defects::default();
    let names: Vec<&str> = array_of(&r["list"]["names"]).iter().map(str_of).collect();
    let doubles = [
        "theta_cna_s",
        "theta_vna_s",
        "xi_cna_s",
        "xi_vna_s",
        "time_scale",
        "publish_rate_hz",
    ];
    for name in doubles {
        assert!(names.contains(&name), "{name} not listed: {names:?}");
        assert_eq!(r["get_types"][name], 3, "{name} is a double");
    }
    for name in ["noise_mode", "preset"] {
        assert_eq!(r["get_types"][name], 4, "{name} is a string");
    }
    assert_eq!(r["get_types"]["respiration"], 1, "respiration is a bool");
    assert_eq!(r["get"]["theta_cna_s"]["value"], 1.65);
    assert_eq!(r["get"]["noise_mode"]["value"], "per-beat");
    assert_eq!(r["get_unknown"]["no_such_parameter"]["type"], 0, "NOT_SET");

    let described = array_of(&r["describe"]);
    assert_eq!(described.len(), names.len(), "one descriptor per name");
    for d in described {
        let name = str_of(&d["name"]);
        if name == "use_sim_time" {
            continue; // ros2-client's built-in, not one of the node's table
        }
        let description = str_of(&d["description"]);
        defects.check(
            !description.is_empty() && !description.contains("description missing"),
            format!("describe_parameters({name}): description {description:?}"),
        );
        if name == "theta_cna_s" {
            let range = array_of(&d["floating_point_range"]);
            defects.check(
                range.len() == 1 && range[0]["from_value"] == 0.0 && range[0]["to_value"] == 30.0,
                format!("describe_parameters(theta_cna_s): floating_point_range {range:?}"),
            );
        }
    }

    // set: accepted, the model follows, get reads it back, /parameter_events reports it
    assert_eq!(r["set"][0]["successful"], true, "{}", r["set"]);
    assert!(
        r["set_status_after"].is_object(),
        "status never showed theta_cna_s 2.5"
    );
    assert!(
        r["set_beat_after"].is_object(),
        "no beat under theta_cna_s 2.5"
    );
    assert_eq!(r["set_get_after"]["theta_cna_s"]["value"], 2.5);
    let events = array_of(&r["parameter_events"]);
    assert!(
        events
            .iter()
            .any(|e| e["changed"]["theta_cna_s"]["value"] == 2.5),
        "/parameter_events: {events:?}"
    );

    // refusals: each refused with a reason, nothing changed
    for refusal in array_of(&r["refused"]) {
        let result = &refusal["results"][0];
        assert_eq!(result["successful"], false, "{refusal}");
        assert!(!str_of(&result["reason"]).is_empty(), "{refusal}");
    }
    assert_eq!(
        r["refused_changed_values"],
        serde_json::json!({}),
        "{}",
        r["refused_changed_values"]
    );
    assert_eq!(r["refused_state_before"], r["refused_state_after"]);

    // set_parameters_atomically: all, or nothing
    assert_eq!(r["atomic"]["successful"], true, "{}", r["atomic"]);
    assert_eq!(
        r["atomic_refused"]["successful"], false,
        "{}",
        r["atomic_refused"]
    );
    assert_eq!(
        r["atomic_refused_get_after"]["xi_cna_s"]["value"], 0.0,
        "nothing of a refused atomic set is applied"
    );
    defects.check(
        r["atomic_get_after"]["theta_cna_s"]["value"] == 3.0
            && r["atomic_get_after"]["theta_vna_s"]["value"] == 2.0,
        format!(
            "set_parameters_atomically(theta_cna_s 3.0, theta_vna_s 2.0) left {}",
            r["atomic_get_after"]
        ),
    );
    defects.check(
        r["set_two_get_after"]["theta_cna_s"]["value"] == 2.8
            && r["set_two_get_after"]["theta_vna_s"]["value"] == 1.9,
        format!(
            "set_parameters(theta_cna_s 2.8, theta_vna_s 1.9) left {} (status {})",
            r["set_two_get_after"], r["set_two_state_after"]
        ),
    );

    // a service call is mirrored into the parameters
    assert_success(&r["service_set_delays"]);
    assert_eq!(r["service_mirrored_get"]["theta_cna_s"]["value"], 2.2);
    assert_eq!(r["service_mirrored_get"]["theta_vna_s"]["value"], 1.8);

    // publish_rate_hz 50 applies at once: status reports it and samples go on (the rate a
    // machine achieves is a bench figure)
    assert_eq!(r["publish_rate_set"][0]["successful"], true);
    assert_eq!(
        r["publish_rate_status"]["publish_rate_hz"], 50.0,
        "status never showed 50 Hz: {}",
        r["publish_rate_status"]
    );
    assert_eq!(r["publish_rate_samples_after"], true, "no sample at 50 Hz");

    // time_scale 10: simulated time got a second ahead of the node's wall time (impossible at
    // time_scale 1); stamps stay simulated time on ROS time, so they moved ahead of wall time
    // by exactly the extra simulated time: t = 0 of the run (stamp - sim_time_s) is unchanged
    assert_eq!(r["time_scale_set"][0]["successful"], true);
    assert!(
        r["time_scale_status"].is_object(),
        "simulated time never ran a second ahead at time_scale 10"
    );
    let t10 = &r["time_scale_10"];
    let origin = &t10["run_origin_before_ns"];
    assert!(origin.is_i64(), "{t10}");
    assert_eq!(&t10["run_origin_after_ns"], origin, "{t10}");
    assert_eq!(&t10["run_origin_last_sample_ns"], origin, "{t10}");
    assert!(
        f64_of(&t10["status_sim_minus_wall_after_s"])
            > f64_of(&t10["status_sim_minus_wall_before_s"]) + 1.0,
        "{t10}"
    );
    // twenty sets of time_scale 1.0 (no change) left the mapping alone: a reset after them
    // starts its run between request and reply
    let re = &r["time_scale_reanchors"];
    assert_eq!(re["all_succeeded"], true, "{re}");
    assert_restart_between_request_and_reply(
        &r["reset_after_reanchors"],
        "the reset after the time_scale sets",
    );
    assert!(
        node_err.contains("parameter set: theta_cna_s = 2.5 s"),
        "{node_err}"
    );
    defects.assert_none();
}

#[test]
fn an_rclpy_node_with_use_sim_time_follows_the_clock_at_time_scale_10() {
    /// The peer waits until ROS time is this far ahead of its wall clock and its 1 s ROS
    /// timer fired this often.
    const AHEAD_S: &str = "5";
    const TIMER_FIRES: u64 = 10;
    let (r, _) = run_peer(
        124,
        &["--time-scale", "10"],
        &[
            "simtime",
            "--ahead-s",
            AHEAD_S,
            "--timer-fires",
            &TIMER_FIRES.to_string(),
        ],
    );
    assert_eq!(r["use_sim_time"], true);
    assert_eq!(r["clock_type"], "ROS_TIME", "{r}");
    assert_eq!(
        r["clock_active"], true,
        "no /clock reached the sim-time node: {r}"
    );
    assert!(u64_of(&r["clock_messages"]) > 0, "{r}");
    // ROS time ran ahead of the wall clock: it follows the node's /clock at time_scale 10.
    assert_eq!(
        r["ros_ahead_of_wall"], true,
        "ROS time never got {AHEAD_S} s ahead of wall time: {r}"
    );
    // A 1 s timer on ROS time fires at most once per second of ROS time.
    let fired = u64_of(&r["timer_fired"]);
    let ros_s = f64_of(&r["ros_time_advance_s"]);
    assert!(
        fired >= TIMER_FIRES && fired as f64 <= ros_s + 2.0,
        "timer fired {fired} times in {ros_s} s of ROS time: {r}"
    );
    // /clock is the node's simulated time on ROS time: its run's t = 0 plus whole steps.
    assert_eq!(r["clock_increasing"], true, "{r}");
    assert_eq!(r["clock_values_off_the_step_grid"], 0, "{r}");
}

#[test]
fn rclpy_receives_every_beat_in_order_at_time_scale_100() {
    let (r, node_err) = run_peer(
        125,
        &["--time-scale", "100"],
        &["beats", "--seconds", "10", "--min-beats", "300"],
    );
    assert_eq!(r["received_any"], true, "{r}\nnode: {node_err}");
    // About 100 beats per wall second at this scale; the peer waited for 300.
    assert!(u64_of(&r["count"]) >= 300, "{} beats: {r}", r["count"]);
    assert_eq!(r["contiguous"], true, "gaps {}", r["gaps"]);
    assert_eq!(r["missing"], 0, "{r}");
    assert_eq!(r["out_of_order"], 0, "{r}");
    assert_eq!(r["duplicates"], 0, "{r}");
    assert_eq!(r["stamps_increasing"], true, "{r}");
    assert!(
        RR_RANGE_S.contains(&f64_of(&r["rr_interval_s"]["min"])),
        "{r}"
    );
    assert!(
        RR_RANGE_S.contains(&f64_of(&r["rr_interval_s"]["max"])),
        "{r}"
    );
}

#[test]
fn rclpy_latency_on_blood_pressure_is_reported() {
    let (r, _) = run_peer(
        126,
        &[],
        &["latency", "--seconds", "10", "--min-samples", "500"],
    );
    assert!(u64_of(&r["count"]) >= 500, "{r}");
    let lat = &r["receive_minus_stamp_us"];
    assert!(
        u64_of(&lat["count"]) >= 500,
        "Fast DDS gave no reception timestamps: {r}"
    );
    eprintln!(
        "rclpy (Fast DDS) latency on blood_pressure over {:.0} s: receive - stamp p50 {} / p99 {} / max {} µs; \
         receive - source p50 {} / p99 {} µs; callback - stamp p50 {} / p99 {} µs",
        f64_of(&r["seconds"]),
        lat["p50"],
        lat["p99"],
        lat["max"],
        r["receive_minus_source_us"]["p50"],
        r["receive_minus_source_us"]["p99"],
        r["callback_minus_stamp_us"]["p50"],
        r["callback_minus_stamp_us"]["p99"],
    );
}

#[test]
fn rr_to_csv_records_contiguous_beats_under_a_namespace() {
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("rr_to_csv-{}.csv", std::process::id()));
    let out_arg = out.to_string_lossy().into_owned();
    let run = run_with_node(
        127,
        &["--namespace", "ward2", "--time-scale", "20"],
        RR_TO_CSV,
        &[
            "--namespace",
            "ward2",
            "--beats",
            "20",
            "--timeout-s",
            "300",
            "--output",
            &out_arg,
        ],
    );
    let csv = std::fs::read_to_string(&out).expect("the CSV file");
    let _ = std::fs::remove_file(&out);
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("beat_index,stamp_s,beat_time_s,rr_interval_s,heart_rate_bpm,systolic_mmhg,diastolic_mmhg")
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 20, "{csv}\n{}", run.peer_stderr);
    let indices: Vec<u64> = rows
        .iter()
        .map(|r| r[0].parse().expect("beat_index"))
        .collect();
    assert!(indices.windows(2).all(|w| w[1] == w[0] + 1), "{indices:?}");
    for row in &rows {
        let rr: f64 = row[3].parse().expect("rr_interval_s");
        assert!(RR_RANGE_S.contains(&rr), "{row:?}");
    }
    assert!(
        run.peer_stderr.contains("20 beats, 0 gaps"),
        "{}",
        run.peer_stderr
    );
}
