//! The live view over the Foxglove WebSocket protocol, checked with a client this project did
//! not write: Python `websockets` offering `foxglove.sdk.v1`, each frame decoded from the
//! schema the server advertised by `mcap-ros2-support` (tests/interop/live_view_peer.py).
//!
//! A node and a two-patient ward each advertise exactly their topics, as `cdr` with the
//! `ros2msg` schema the MCAP recorder embeds; the ECG and pressure messages a Cyclone DDS
//! subscriber receives are, stamp for stamp, the ones the WebSocket delivers (decoded fields
//! and CDR bytes alike), and every ECG sample is the batch synthesiser's for the same seed.
//! A replay serves the recorded bytes and schemas at the recorded stamps. The live view is off
//! by default (the node listens on no TCP port), binds loopback, names the subprotocols it
//! accepts, and a taken port or an address off this machine stops start-up before anything
//! runs; the layout plots fields that exist.
//!
//! Every process runs in the test binary's private network namespace (`tests/sandbox`), each
//! test on its own domain (226-232) and port. Waits are for a condition with a generous
//! deadline; the assertions are on counts, order and exact values, never on wall time.

#[path = "node_support/process.rs"]
mod process;
#[path = "sandbox/mod.rs"]
mod sandbox;

use std::collections::{BTreeMap, BTreeSet};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use process::{
    drain, peer_on_domain, python, run_sh_cardio_ok, signal, spawn_node, spawn_sh_cardio,
    stderr_of, wait_with_timeout, VARYING_SOURCE,
};
use serde_json::Value;
use sh_cardio::interfaces::{published_schemas, HrvMetrics, SchemaInfo};
use sh_cardio::live_view::trace;

/// Messages each watched topic must deliver (and, compared, on both transports).
const MIN_MESSAGES: &str = "100";
/// Longest a peer waits for its messages (a few wall seconds at 100 Hz, plus discovery and
/// environment start-up on a loaded machine).
const DEADLINE_S: &str = "150";
/// A node or ward stops by itself after this long, whatever happens to the test.
const RUN_S: &str = "300";
/// The ECG's default sample rate, Hz.
const RATE_HZ: f64 = 500.0;

/// Waits for `peer` (at most a few minutes), then returns its JSON; fails with its stderr.
fn peer_result(mut peer: Child, what: &str) -> Value {
    let pipes = drain(&mut peer);
    let status = wait_with_timeout(&mut peer, Duration::from_secs(280), what);
    let stdout = pipes.stdout.join().unwrap();
    let stderr = pipes.stderr.join().unwrap();
    assert!(status.success(), "{what} failed: {stderr}");
    serde_json::from_str(stdout.trim())
        .unwrap_or_else(|e| panic!("{what} printed no JSON ({e}): {stdout}\n{stderr}"))
}

fn url(port: u16) -> String {
    format!("ws://127.0.0.1:{port}")
}

/// The WebSocket peer (and, with `compare`, its Cyclone DDS side on `domain`).
fn watch_peer(
    domain: u16,
    port: u16,
    expect: &[String],
    watch: &[&str],
    compare: &[&str],
) -> Child {
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/interop/live_view_peer.py"
    );
    let mut command = Command::new(python());
    peer_on_domain(command.arg(script), domain).args([
        "watch",
        &url(port),
        "--expect",
        &expect.join(","),
        "--watch",
        &watch.join(","),
        "--min",
        MIN_MESSAGES,
        "--deadline-s",
        DEADLINE_S,
    ]);
    if !compare.is_empty() {
        command.args([
            "--dds",
            &domain.to_string(),
            "--compare",
            &compare.join(","),
        ]);
    }
    command.spawn().expect("start the live-view peer")
}

/// The handshake offering `offered`: whether the server accepted, and what it chose.
fn probe(port: u16, offered: &str) -> Value {
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/interop/live_view_peer.py"
    );
    let peer = Command::new(python())
        .args([script, "probe", &url(port), offered])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start the probe");
    peer_result(peer, "the subprotocol probe")
}

fn stop(mut child: Child, what: &str) -> String {
    signal(&child, "TERM");
    let status = wait_with_timeout(&mut child, Duration::from_secs(30), what);
    let err = stderr_of(&mut child);
    assert!(status.success(), "{what} exit {status}: {err}");
    err
}

/// The node's topics under `namespace` (`""` or `/patient_000`), `/clock` left out, the
/// live view's ECG trace, and the HRV node's `hrv` that the live view forwards.
fn node_topics(namespace: &str) -> Vec<String> {
    [
        "blood_pressure",
        "neural_activity",
        "heartbeat",
        "status",
        "ecg",
        "ecg/trace",
        "hrv",
    ]
    .iter()
    .map(|t| format!("{namespace}/{t}"))
    .collect()
}

/// The type each node topic carries.
fn type_of(topic: &str) -> &'static str {
    match topic.rsplit('/').next().unwrap() {
        "blood_pressure" => "sh_cardio_msgs/msg/BloodPressure",
        "neural_activity" => "sh_cardio_msgs/msg/NeuralActivity",
        "heartbeat" => "sh_cardio_msgs/msg/Heartbeat",
        "status" => "sh_cardio_msgs/msg/SimulationStatus",
        "ecg" => "sh_cardio_msgs/msg/Ecg",
        "clock" => "rosgraph_msgs/msg/Clock",
        "hrv" => "sh_cardio_msgs/msg/HrvMetrics",
        "trace" => trace::SCHEMA_NAME,
        other => panic!("unknown topic {other}"),
    }
}

/// Exactly `topics` are advertised, each as CDR with the `ros2msg` schema the recorder
/// writes into an MCAP file, under the type's ROS name; an ECG trace as JSON with its JSON
/// Schema.
fn assert_channels(result: &Value, topics: &[String]) {
    let mut schemas: BTreeMap<String, String> = published_schemas()
        .into_iter()
        .map(|s| (s.ros_name, s.ros2msg))
        .collect();
    let hrv = SchemaInfo::of::<HrvMetrics>();
    schemas.insert(hrv.ros_name, hrv.ros2msg);
    let channels = result["channels"].as_array().expect("channels");
    let advertised: BTreeSet<&str> = channels
        .iter()
        .map(|c| c["topic"].as_str().unwrap())
        .collect();
    let wanted: BTreeSet<&str> = topics.iter().map(String::as_str).collect();
    assert_eq!(advertised, wanted, "the advertised topics");
    assert_eq!(channels.len(), topics.len(), "one channel per topic");
    for channel in channels {
        let topic = channel["topic"].as_str().unwrap();
        let type_name = type_of(topic);
        if topic.ends_with("/ecg/trace") {
            assert_eq!(channel["encoding"], "json", "{topic}");
            assert_eq!(channel["schemaEncoding"], "jsonschema", "{topic}");
            assert_eq!(channel["schemaName"], trace::SCHEMA_NAME, "{topic}");
            assert_eq!(
                channel["schema"].as_str(),
                Some(trace::JSON_SCHEMA),
                "{topic}"
            );
            continue;
        }
        assert_eq!(channel["encoding"], "cdr", "{topic}");
        assert_eq!(channel["schemaEncoding"], "ros2msg", "{topic}");
        assert_eq!(channel["schemaName"], type_name, "{topic}");
        assert_eq!(
            channel["schema"].as_str(),
            Some(schemas[type_name].as_str()),
            "{topic}: the schema text is the recorder's"
        );
    }
}

/// The messages of `topic` received over the WebSocket: each decoded, its log time its stamp,
/// in order of stamps.
fn websocket_messages<'a>(result: &'a Value, topic: &str) -> &'a [Value] {
    let messages = result["websocket"][topic].as_array().expect(topic);
    assert!(
        messages.len() >= MIN_MESSAGES.parse().unwrap(),
        "{topic}: {} messages over the WebSocket",
        messages.len()
    );
    for pair in messages.windows(2) {
        let (a, b) = (pair[0]["stamp_ns"].as_u64(), pair[1]["stamp_ns"].as_u64());
        assert!(b > a, "{topic}: stamps out of order: {a:?} then {b:?}");
    }
    for m in messages {
        assert_eq!(
            m["log_time_ns"], m["stamp_ns"],
            "{topic}: the log time is the message's stamp"
        );
    }
    messages
}

/// Every message DDS and the WebSocket both delivered (at least [`MIN_MESSAGES`] stamps) is
/// the same on both: the same decoded fields, value for value, and the same CDR bytes
/// (Cyclone's serialization of the sample it received, and the WebSocket payload). Returns the
/// number compared.
fn assert_same_as_dds(result: &Value, topic: &str) -> usize {
    let over_ws: BTreeMap<u64, &Value> = websocket_messages(result, topic)
        .iter()
        .map(|m| (m["stamp_ns"].as_u64().unwrap(), m))
        .collect();
    let over_dds = result["dds"][topic].as_array().expect(topic);
    let mut compared = 0;
    for d in over_dds {
        let header = &d["fields"]["header"]["stamp"];
        let stamp =
            header["sec"].as_u64().unwrap() * 1_000_000_000 + header["nanosec"].as_u64().unwrap();
        let Some(w) = over_ws.get(&stamp) else {
            continue;
        };
        assert_eq!(
            w["fields"], d["fields"],
            "{topic} at {stamp}: the decoded messages differ"
        );
        assert_eq!(
            w["cdr_hex"], d["cdr_hex"],
            "{topic} at {stamp}: the CDR bytes differ"
        );
        compared += 1;
    }
    assert!(
        compared >= MIN_MESSAGES.parse().unwrap(),
        "{topic}: only {compared} stamps arrived on both transports"
    );
    compared
}

/// `sh_cardio simulate --ecg` of the node's model (default ECG settings) from t = 0: sample
/// `i` at position `i`, as (t_s, ecg_mv, whether it carries an R peak).
fn batch_ecg(duration_s: f64) -> Vec<(f64, f64, bool)> {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("ecg.csv");
    let beats = dir.path().join("beats.csv");
    let duration = duration_s.ceil().to_string();
    let mut args: Vec<&str> = vec![
        "simulate",
        "--beats",
        beats.to_str().unwrap(),
        "--ecg",
        csv.to_str().unwrap(),
        "--transient-s",
        "0",
        "--duration-s",
        &duration,
    ];
    args.extend(VARYING_SOURCE);
    run_sh_cardio_ok(&args, "simulate");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t_s,ecg_mv,r_peak_beat"));
    lines
        .map(|line| {
            let cells: Vec<&str> = line.split(',').collect();
            (
                cells[0].parse().unwrap(),
                cells[1].parse().unwrap(),
                !cells[2].is_empty(),
            )
        })
        .collect()
}

/// Every ECG sample the WebSocket delivered is the batch run's, bit for bit. Returns the
/// number of samples checked.
fn assert_ecg_is_the_batch(messages: &[Value]) -> usize {
    let last = messages.last().unwrap()["fields"]["first_sample_index"]
        .as_u64()
        .unwrap()
        + messages.last().unwrap()["fields"]["samples_mv"]
            .as_array()
            .unwrap()
            .len() as u64;
    let batch = batch_ecg(last as f64 / RATE_HZ + 2.0);
    let mut checked = 0;
    for m in messages {
        let first = m["fields"]["first_sample_index"].as_u64().unwrap() as usize;
        assert_eq!(
            m["fields"]["sim_time_s"].as_f64().unwrap().to_bits(),
            batch[first].0.to_bits()
        );
        for (k, mv) in m["fields"]["samples_mv"]
            .as_array()
            .unwrap()
            .iter()
            .enumerate()
        {
            let (t_s, want, _) = batch[first + k];
            let got = mv.as_f64().unwrap();
            assert_eq!(
                got.to_bits(),
                want.to_bits(),
                "sample {} at {t_s} s: {got} live, {want} batch",
                first + k
            );
            checked += 1;
        }
    }
    checked
}

/// Every ECG trace message the WebSocket delivered is one sample of the batch run, bit for
/// bit, with its R-peak mark and its own time: consecutive samples 2 ms apart on the stamps
/// (a viewer's queue may drop messages under load, so a gap is allowed, never a repeat).
/// Returns the number of samples checked.
fn assert_trace_is_the_batch(messages: &[Value]) -> usize {
    let index = |m: &Value| m["fields"]["sample_index"].as_u64().unwrap();
    let last = index(messages.last().unwrap());
    let batch = batch_ecg(last as f64 / RATE_HZ + 2.0);
    for m in messages {
        let i = index(m) as usize;
        let (t_s, mv, r_peak) = batch[i];
        let f = &m["fields"];
        assert_eq!(
            f["mv"].as_f64().unwrap().to_bits(),
            mv.to_bits(),
            "sample {i}"
        );
        assert_eq!(f["sim_time_s"].as_f64().unwrap().to_bits(), t_s.to_bits());
        assert_eq!(f["r_peak"].as_bool(), Some(r_peak), "sample {i}");
    }
    let mut consecutive = 0;
    for pair in messages.windows(2) {
        let (a, b) = (index(&pair[0]), index(&pair[1]));
        assert!(b > a, "trace samples {a} then {b}");
        if b == a + 1 {
            let step =
                pair[1]["stamp_ns"].as_u64().unwrap() - pair[0]["stamp_ns"].as_u64().unwrap();
            assert!(
                (1_999_999..=2_000_001).contains(&step),
                "{a} → {b}: {step} ns"
            );
            consecutive += 1;
        }
    }
    assert!(consecutive > 0, "no two consecutive trace samples arrived");
    let peaks = messages
        .iter()
        .filter(|m| m["fields"]["r_peak"] == true)
        .count();
    assert!(
        peaks > 0 || messages.len() < 500,
        "no R peak in {} samples",
        messages.len()
    );
    messages.len()
}

#[test]
fn a_node_serves_its_topics_to_a_foxglove_client_as_the_cdr_dds_delivers() {
    let (domain, port) = (226, 18_765);
    let mut args = vec![
        "--duration-s",
        RUN_S,
        "--time-scale",
        "10",
        "--foxglove-port",
        "18765",
    ];
    args.extend(VARYING_SOURCE);
    let node = spawn_node(domain, &args);
    // The HRV node beside it: its `hrv` reaches the viewer through the node's live view.
    let hrv = spawn_sh_cardio(domain, "hrv", &["--duration-s", RUN_S]);
    let mut expect = node_topics("");
    expect.push("/clock".into());
    let watched = [
        "/ecg",
        "/ecg/trace=2000",
        "/blood_pressure",
        "/heartbeat",
        "/hrv=3",
    ];
    let compared = ["/ecg", "/blood_pressure"];
    let result = peer_result(
        watch_peer(domain, port, &expect, &watched, &compared),
        "the live-view peer",
    );
    stop(hrv, "the HRV node");
    let node_err = stop(node, "the node");
    assert_eq!(result["subprotocol"], "foxglove.sdk.v1");
    assert_eq!(result["complete"], true, "the peer's conditions were met");
    assert_channels(&result, &expect);
    let ecg = assert_same_as_dds(&result, "/ecg");
    let pressure = assert_same_as_dds(&result, "/blood_pressure");
    let samples = assert_ecg_is_the_batch(websocket_messages(&result, "/ecg"));
    let traced = assert_trace_is_the_batch(websocket_messages(&result, "/ecg/trace"));
    let beats = websocket_messages(&result, "/heartbeat");
    for pair in beats.windows(2) {
        assert!(
            pair[1]["fields"]["beat_index"].as_u64() > pair[0]["fields"]["beat_index"].as_u64()
        );
    }
    let updates = result["websocket"]["/hrv"].as_array().expect("/hrv");
    assert!(updates.len() >= 3, "{} hrv updates", updates.len());
    for pair in updates.windows(2) {
        assert!(pair[1]["stamp_ns"].as_u64() > pair[0]["stamp_ns"].as_u64());
    }
    for update in updates {
        assert_eq!(update["log_time_ns"], update["stamp_ns"]);
    }
    // The third update covers at least two update periods (10 s of the source's time) of beats.
    let last = &updates.last().unwrap()["fields"];
    assert!(last["beats_used"].as_u64().unwrap() > 2, "{last}");
    assert!(
        last["mean_rr_ms"].as_f64().is_some_and(|ms| ms > 0.0),
        "{last}"
    );
    eprintln!(
        "live view: {ecg} ecg and {pressure} blood_pressure messages equal to DDS's, {samples} \
         ECG samples and {traced} trace samples equal to the batch run's, {} beats, {} hrv \
         updates",
        beats.len(),
        updates.len()
    );
    assert!(
        node_err.contains("live view: Foxglove WebSocket server on ws://127.0.0.1:18765"),
        "{node_err}"
    );
}

#[test]
fn a_two_patient_ward_serves_every_patients_topics_under_its_namespace() {
    let (domain, port) = (227, 18_766);
    let ward = spawn_sh_cardio(
        domain,
        "cohort",
        &[
            "--patients",
            "2",
            "--graph-wait-s",
            "0",
            "--time-scale",
            "10",
            "--duration-s",
            RUN_S,
            "--foxglove-port",
            "18766",
        ],
    );
    let mut expect = node_topics("/patient_000");
    expect.extend(node_topics("/patient_001"));
    expect.push("/clock".into());
    let watched = [
        "/patient_000/ecg",
        "/patient_001/ecg",
        "/patient_001/blood_pressure",
    ];
    let compared = ["/patient_001/ecg", "/patient_001/blood_pressure"];
    let result = peer_result(
        watch_peer(domain, port, &expect, &watched, &compared),
        "the live-view peer of the ward",
    );
    stop(ward, "the ward");
    assert_eq!(result["complete"], true, "the peer's conditions were met");
    assert_channels(&result, &expect);
    assert_same_as_dds(&result, "/patient_001/ecg");
    assert_same_as_dds(&result, "/patient_001/blood_pressure");
    websocket_messages(&result, "/patient_000/ecg");
}

/// The TCP sockets `pid` listens on, as `address:port` (from its descriptors and the
/// namespace's socket tables), and whether it holds a UDP socket (its DDS participant exists).
fn sockets_of(pid: u32) -> (Vec<String>, bool) {
    let mut inodes = BTreeSet::new();
    for entry in std::fs::read_dir(format!("/proc/{pid}/fd"))
        .into_iter()
        .flatten()
        .flatten()
    {
        if let Ok(target) = std::fs::read_link(entry.path()) {
            let target = target.to_string_lossy().to_string();
            if let Some(inode) = target
                .strip_prefix("socket:[")
                .and_then(|t| t.strip_suffix(']'))
            {
                inodes.insert(inode.to_string());
            }
        }
    }
    let table = |name: &str| -> Vec<Vec<String>> {
        std::fs::read_to_string(format!("/proc/{pid}/net/{name}"))
            .unwrap_or_default()
            .lines()
            .skip(1)
            .map(|l| l.split_whitespace().map(str::to_string).collect())
            .filter(|cells: &Vec<String>| cells.len() > 9 && inodes.contains(&cells[9]))
            .collect()
    };
    let mut listening = Vec::new();
    for name in ["tcp", "tcp6"] {
        for cells in table(name) {
            if cells[3] == "0A" {
                listening.push(hex_address(&cells[1]));
            }
        }
    }
    let udp = !table("udp").is_empty() || !table("udp6").is_empty();
    (listening, udp)
}

/// `/proc/net/tcp`'s `0100007F:4A3D` as `127.0.0.1:19005` (IPv4; IPv6 left in hex).
fn hex_address(text: &str) -> String {
    let (address, port) = text.split_once(':').unwrap();
    let port = u16::from_str_radix(port, 16).unwrap();
    if address.len() == 8 {
        let n = u32::from_str_radix(address, 16).unwrap();
        let ip = std::net::Ipv4Addr::from(n.to_le_bytes());
        format!("{ip}:{port}")
    } else {
        format!("{address}:{port}")
    }
}

/// The node's sockets once its DDS participant exists (the live view is bound before it).
fn sockets_once_running(node: &Child) -> Vec<String> {
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        let (listening, udp) = sockets_of(node.id());
        if udp {
            return listening;
        }
        assert!(Instant::now() < deadline, "the node opened no DDS socket");
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn the_live_view_is_off_by_default_and_listens_on_loopback_when_asked() {
    let off = spawn_node(228, &["--duration-s", RUN_S]);
    let listening = sockets_once_running(&off);
    stop(off, "the node without a live view");
    assert!(
        listening.is_empty(),
        "the node listens without being asked to: {listening:?}"
    );

    let on = spawn_node(229, &["--duration-s", RUN_S, "--foxglove-port", "18767"]);
    let listening = sockets_once_running(&on);
    stop(on, "the node with a live view");
    assert_eq!(listening, ["127.0.0.1:18767"]);
}

#[test]
fn the_server_accepts_the_sdk_subprotocols_and_refuses_the_old_one() {
    let node = spawn_node(230, &["--duration-s", RUN_S, "--foxglove-port", "18768"]);
    let offers = [
        // what this project's peer offers
        ("foxglove.sdk.v1", Some("foxglove.sdk.v1")),
        // the newest first: the server picks the newest it knows
        (
            "foxglove.sdk.v1.1,foxglove.sdk.v1",
            Some("foxglove.sdk.v1.1"),
        ),
        // what Lichtblick offers since 1.22.1 (FoxgloveWebSocketPlayer)
        (
            "foxglove.websocket.v1,foxglove.sdk.v1",
            Some("foxglove.sdk.v1"),
        ),
        // what Lichtblick before 1.22.1 and ws-protocol clients offer
        ("foxglove.websocket.v1", None),
    ];
    let answers: Vec<Value> = offers
        .iter()
        .map(|(offer, _)| probe(18_768, offer))
        .collect();
    stop(node, "the node");
    for ((offer, chosen), answer) in offers.iter().zip(&answers) {
        match chosen {
            Some(subprotocol) => {
                assert_eq!(answer["accepted"], true, "{offer}: {answer}");
                assert_eq!(answer["subprotocol"], *subprotocol, "{offer}");
            }
            None => {
                assert_eq!(answer["accepted"], false, "{offer}: {answer}");
                assert_eq!(answer["status"], 400, "{offer}");
            }
        }
    }
}

/// Runs `sh_cardio ARGS` to its end (it must stop by itself: a refusal), in the sandbox.
fn refused(domain: u16, args: &[&str]) -> (i32, String) {
    let mut child = spawn_sh_cardio(domain, args[0], &args[1..]);
    let status = wait_with_timeout(&mut child, Duration::from_secs(120), args[0]);
    (status.code().unwrap_or(-1), stderr_of(&mut child))
}

#[test]
fn a_taken_port_or_an_address_off_this_machine_stops_start_up_before_anything_runs() {
    let _net = sandbox::confine();
    let domain = 231;
    let taken = std::net::TcpListener::bind("127.0.0.1:18769").expect("take the port");
    for command in ["node", "cohort"] {
        let (code, err) = refused(
            domain,
            &[command, "--duration-s", "60", "--foxglove-port", "18769"],
        );
        assert_eq!(code, 1, "{command}: {err}");
        assert!(
            err.contains("cannot serve the live view on 127.0.0.1:18769") && err.contains("in use"),
            "{command}: {err}"
        );
        assert!(
            !err.contains("on domain"),
            "{command}: the node started: {err}"
        );
    }
    drop(taken);
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("live.yaml");
    std::fs::write(&file, "node:\n  foxglove_port: 70000\n").unwrap();
    let file_arg = file.to_str().unwrap();
    for (args, wanted) in [
        (
            vec![
                "node",
                "--set",
                "node.foxglove_address=0.0.0.0",
                "--foxglove-port",
                "18770",
            ],
            "--set node.foxglove_address=0.0.0.0: key `node.foxglove_address`: \
             node.foxglove_address = 0.0.0.0 is not a loopback address"
                .to_string(),
        ),
        (
            vec![
                "cohort",
                "--patients",
                "2",
                "--set",
                "node.foxglove_address=192.0.2.1",
            ],
            "node.foxglove_address = 192.0.2.1 is not a loopback address".to_string(),
        ),
        (
            vec!["node", "--set", "node.foxglove_address=localhost"],
            "node.foxglove_address = `localhost` is not an IP address".to_string(),
        ),
        (
            vec!["node", "--config", file_arg],
            format!(
                "{file_arg}: key `node.foxglove_port`: node.foxglove_port = 70000 is out of \
                 range: allowed 0 ..= 65535"
            ),
        ),
    ] {
        let (code, err) = refused(domain, &args);
        assert_eq!(code, 1, "{args:?}: {err}");
        assert!(err.contains(&wanted), "{args:?}: `{err}` lacks `{wanted}`");
        assert!(
            !err.contains("on domain"),
            "{args:?}: the node started: {err}"
        );
    }
    let (code, err) = refused(domain, &["node", "--foxglove-port", "65536"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--foxglove-port") && err.contains("[0, 65535]"),
        "{err}"
    );
}

/// The fields a message path `/topic.field[index]` (or `/topic.field`) names, by topic.
fn layout_paths() -> Vec<(String, String)> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/config/foxglove/sh_cardio_layout.json"
    );
    let layout: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let mut paths = Vec::new();
    for (panel, config) in layout["configById"].as_object().unwrap() {
        for series in config["paths"].as_array().unwrap() {
            let value = series["value"].as_str().unwrap();
            let (topic, field) = value
                .split_once('.')
                .unwrap_or_else(|| panic!("{panel}: `{value}` is not /topic.field"));
            let field = field.split('[').next().unwrap();
            paths.push((topic.to_string(), field.to_string()));
        }
    }
    paths
}

#[test]
fn every_series_of_the_foxglove_layout_names_a_numeric_field_of_its_topics_message() {
    use sh_cardio::interfaces::RosInterface;
    let mut definitions: BTreeMap<&str, &str> = BTreeMap::new();
    definitions.insert("/hrv", HrvMetrics::DEFINITION);
    let schemas = published_schemas();
    for topic in ["/blood_pressure", "/heartbeat", "/ecg"] {
        let schema = schemas
            .iter()
            .find(|s| s.ros_name == type_of(topic))
            .unwrap();
        // the type's own definition: the text before the first dependency
        definitions.insert(topic, schema.ros2msg.split("\n====").next().unwrap());
    }
    let paths = layout_paths();
    assert!(paths.len() >= 7, "{paths:?}");
    // the live view's own ECG trace channel: a JSON Schema, not a .msg
    let trace: Value = serde_json::from_str(sh_cardio::live_view::trace::JSON_SCHEMA).unwrap();
    for (topic, field) in &paths {
        if topic == "/ecg/trace" {
            assert_eq!(
                trace["properties"][field.as_str()]["type"],
                "number",
                "{topic}.{field} is not a number in the trace's schema"
            );
            continue;
        }
        let definition = definitions
            .get(topic.as_str())
            .unwrap_or_else(|| panic!("the layout plots {topic}, which nothing here publishes"));
        let declared = definition.lines().find_map(|line| {
            let mut words = line.split_whitespace();
            let (kind, name) = (words.next()?, words.next()?);
            (name == field).then_some(kind)
        });
        let kind = declared.unwrap_or_else(|| panic!("{topic} has no field `{field}`"));
        assert!(
            kind.starts_with("float64") || kind.starts_with("uint") || kind.starts_with("int"),
            "{topic}.{field} is a {kind}, not a number to plot"
        );
    }
    for wanted in ["/ecg/trace", "/blood_pressure", "/heartbeat", "/hrv"] {
        assert!(
            paths.iter().any(|(t, _)| t == wanted),
            "no panel plots {wanted}"
        );
    }
}

/// Every message of `mcap` on `topic`, as (stamp, payload hex).
fn recorded(mcap: &std::path::Path, topic: &str) -> BTreeMap<u64, String> {
    let bytes = std::fs::read(mcap).unwrap();
    let mut out = BTreeMap::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        if message.channel.topic == topic {
            let hex: String = message.data.iter().map(|b| format!("{b:02x}")).collect();
            out.insert(message.publish_time, hex);
        }
    }
    out
}

#[test]
fn a_replay_serves_the_recorded_cdr_and_schemas_at_the_recorded_stamps() {
    let dir = tempfile::tempdir().unwrap();
    let mcap = dir.path().join("run.mcap");
    let domain = 232;
    let mut args = vec!["--duration-s", "4", "--time-scale", "10", "--record"];
    args.push(mcap.to_str().unwrap());
    args.extend(VARYING_SOURCE);
    let mut node = spawn_node(domain, &args);
    let status = wait_with_timeout(&mut node, Duration::from_secs(120), "the recording node");
    assert!(status.success(), "{}", stderr_of(&mut node));
    // Looped, so that a viewer that subscribes late still gets its messages.
    let replay = spawn_sh_cardio(
        domain,
        "replay",
        &[
            mcap.to_str().unwrap(),
            "--topics",
            "ecg",
            "blood_pressure",
            "--loop",
            "--foxglove-port",
            "18771",
        ],
    );
    let expect = [
        "/ecg".to_string(),
        "/ecg/trace".to_string(),
        "/blood_pressure".to_string(),
    ];
    let watched = ["/ecg", "/ecg/trace=500", "/blood_pressure"];
    let result = peer_result(
        watch_peer(domain, 18_771, &expect, &watched, &[]),
        "the live-view peer of the replay",
    );
    stop(replay, "the replay");
    assert_eq!(result["complete"], true, "the peer's conditions were met");
    assert_channels(&result, &expect);
    for topic in ["/ecg", "/blood_pressure"] {
        let recording = recorded(&mcap, topic);
        let messages = result["websocket"][topic].as_array().unwrap();
        assert!(messages.len() >= MIN_MESSAGES.parse().unwrap(), "{topic}");
        for m in messages {
            let stamp = m["stamp_ns"].as_u64().unwrap();
            assert_eq!(m["log_time_ns"].as_u64(), Some(stamp), "{topic}: log time");
            assert_eq!(
                recording.get(&stamp),
                m["cdr_hex"].as_str().map(str::to_string).as_ref(),
                "{topic} at {stamp}: not the recorded bytes"
            );
        }
    }
    // The trace of the replayed ECG: every sample the recorded blocks hold, at its stamp.
    let mut recorded_samples: BTreeMap<u64, (u64, f64)> = BTreeMap::new();
    for (stamp, hex) in recorded(&mcap, "/ecg") {
        let bytes: Vec<u8> = (0..hex.len())
            .step_by(2)
            .map(|i| u8::from_str_radix(&hex[i..i + 2], 16).unwrap())
            .collect();
        let block: sh_cardio::interfaces::Ecg = sh_cardio::interfaces::from_cdr(&bytes).unwrap();
        for (k, mv) in block.samples_mv.iter().enumerate() {
            let at = stamp + (k as f64 * 1e9 / block.sample_rate_hz).round() as u64;
            recorded_samples.insert(block.first_sample_index + k as u64, (at, *mv));
        }
    }
    // (a loop starts the stamps again: no order across the whole run)
    let traced = result["websocket"]["/ecg/trace"].as_array().unwrap();
    assert!(traced.len() >= 500, "{} trace samples", traced.len());
    for m in traced {
        let index = m["fields"]["sample_index"].as_u64().unwrap();
        let (at, mv) = recorded_samples[&index];
        assert_eq!(
            m["stamp_ns"].as_u64(),
            Some(at),
            "trace sample {index}: stamp"
        );
        assert_eq!(m["fields"]["mv"].as_f64().unwrap().to_bits(), mv.to_bits());
    }
}
