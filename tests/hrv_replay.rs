//! Issue 10's end-to-end promise: replaying a recording through the live `hrv` node gives the
//! same metrics as the offline `sh_cardio hrv --input` on the same recording.
//!
//! `sh_cardio node` records a run (stochastic delays with respiration, time_scale 100) to
//! MCAP; `sh_cardio hrv --input rec.mcap --partial-windows` writes its windows; then
//! `sh_cardio replay rec.mcap --topics heartbeat` plays the heartbeats to a running
//! `sh_cardio hrv` and an independent Cyclone DDS subscriber (`tests/interop/hrv_peer.py`)
//! collects every `hrv` message. Each message must equal its CSV row value for value (the
//! same f64), and the set of not-computed metrics must be the same.
//!
//! Every process runs in the sandbox's private network namespace on this binary's domains
//! (220-229). Every wait is for a count (heartbeats in the recording, hrv messages at the
//! peer) or an exit, bounded generously; the checks are counts and values, never durations.

#[path = "node_support/process.rs"]
mod process;
#[path = "sandbox/mod.rs"]
mod sandbox;

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Read};
use std::path::Path;
use std::process::{Child, Command};
use std::time::Duration;

use process::{
    peer_on_domain, signal, spawn_node, spawn_sh_cardio, stderr_of, wait_with_timeout,
    VARYING_SOURCE,
};
use serde_json::Value;
use sh_cardio::hrv::metrics::FIELDS;

const CYCLONE_PEER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/interop/hrv_peer.py");

/// Waits for `child` to end by itself and fails unless it succeeded; returns its stderr.
fn finish(mut child: Child, timeout: Duration, what: &str) -> String {
    let status = wait_with_timeout(&mut child, timeout, what);
    let stderr = stderr_of(&mut child);
    assert!(status.success(), "{what}: exit {status}\n{stderr}");
    stderr
}

/// Longest wait for a count to arrive or a process to end.
const PATIENCE: Duration = Duration::from_secs(600);

/// Records at time_scale 100 into `path` until it holds `beats` heartbeats (read from the file
/// as it is written), then stops the node with SIGTERM.
fn record(domain_id: u16, path: &Path, beats: u64) {
    let mut args = VARYING_SOURCE.to_vec();
    args.extend(["--time-scale", "100", "--duration-s", "3600"]);
    args.extend(["--record", path.to_str().unwrap()]);
    let mut node = spawn_node(domain_id, &args);
    // Read stdout on the side so that the node never blocks on a full pipe.
    let mut out = node.stdout.take().unwrap();
    let drain = std::thread::spawn(move || std::io::copy(&mut out, &mut std::io::sink()));
    let recorded = || {
        sh_cardio::record::info::info_file(path)
            .map(|info| {
                info.topics
                    .values()
                    .filter(|t| t.topic == "/heartbeat")
                    .map(|t| t.messages)
                    .sum::<u64>()
            })
            .unwrap_or(0)
    };
    let deadline = std::time::Instant::now() + PATIENCE;
    while recorded() < beats {
        assert!(
            std::time::Instant::now() < deadline,
            "{} heartbeats recorded after {PATIENCE:?}",
            recorded()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    signal(&node, "TERM");
    finish(node, PATIENCE, "the recording node");
    drain.join().unwrap().unwrap();
}

/// One CSV row: column name → cell (`None` when empty).
type Row = BTreeMap<String, Option<String>>;

/// The offline command's windows of `recording`, every update the node would make.
fn offline_rows(recording: &Path, csv: &Path) -> Vec<Row> {
    let output = Command::new(env!("CARGO_BIN_EXE_sh_cardio"))
        .args(["hrv", "--input", recording.to_str().unwrap()])
        .args(["--partial-windows", "--csv", csv.to_str().unwrap()])
        .output()
        .expect("run sh_cardio hrv --input");
    assert!(
        output.status.success(),
        "offline hrv: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines
        .map(|line| {
            let cells = line.split(',');
            header
                .iter()
                .zip(cells)
                .map(|(name, cell)| {
                    (
                        name.to_string(),
                        Some(cell.to_string()).filter(|c| !c.is_empty()),
                    )
                })
                .collect()
        })
        .collect()
}

/// The Cyclone peer listening on `/hrv`, once it has matched the hrv node's writer; it ends
/// 1 s after the `expected`-th message (or 120 s after the last one, when some never come).
/// Returns the child and a reader of the rest of its stdout.
fn start_peer(domain_id: u16, expected: usize) -> (Child, BufReader<std::process::ChildStdout>) {
    let mut command = Command::new(process::python());
    let mut peer = peer_on_domain(&mut command, domain_id)
        .arg(CYCLONE_PEER)
        .args(["listen", &domain_id.to_string(), "600", "--hrv", "/hrv"])
        .args([
            "--ready",
            "--until-idle",
            "120",
            "--count",
            &expected.to_string(),
        ])
        .spawn()
        .expect("start the Cyclone peer");
    let mut out = BufReader::new(peer.stdout.take().unwrap());
    let mut line = String::new();
    out.read_line(&mut line).expect("the peer's first line");
    assert_eq!(line.trim(), "ready", "peer: {}", stderr_of(&mut peer));
    (peer, out)
}

/// The peer's JSON, once it ended.
fn peer_result(peer: Child, mut out: BufReader<std::process::ChildStdout>) -> Value {
    let mut text = String::new();
    let reader = std::thread::spawn(move || out.read_to_string(&mut text).map(|_| text));
    let stderr = finish(peer, PATIENCE, "the Cyclone peer");
    let text = reader.join().unwrap().expect("peer stdout");
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("peer JSON: {e}\n{text}\n{stderr}"))
}

/// Checks one message against its offline row: every metric the same f64 or absent in both.
fn assert_same(k: usize, message: &Value, row: &Row) {
    let listed: Vec<&str> = message["not_computed"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().split(':').next().unwrap())
        .collect();
    for field in FIELDS {
        let cell = row[field.name].as_deref();
        match cell {
            Some(text) => {
                let offline: f64 = text.parse().unwrap();
                let live = message[field.name].as_f64();
                assert_eq!(
                    live.map(f64::to_bits),
                    Some(offline.to_bits()),
                    "window {k} {}: live {live:?}, offline {offline}",
                    field.name
                );
            }
            None => {
                assert!(message[field.name].is_null(), "window {k} {}", field.name);
                assert!(listed.contains(&field.name), "window {k}: {listed:?}");
            }
        }
    }
    let number = |name: &str| row[name].as_deref().unwrap().parse::<f64>().unwrap();
    assert_eq!(message["beats_used"].as_f64().unwrap(), number("beats"));
    assert_eq!(
        message["window_covered_s"].as_f64().unwrap().to_bits(),
        (number("end_s") - number("start_s")).to_bits(),
        "window {k}"
    );
    assert_eq!(
        message["beats_missing"].as_f64().unwrap(),
        number("beats_missing")
    );
}

#[test]
fn replaying_a_recording_through_the_hrv_node_gives_the_offline_commands_windows() {
    let domain = 220;
    let _net = sandbox::confine();
    let dir = tempfile::tempdir().unwrap();
    let recording = dir.path().join("run.mcap");
    // 1100 beats, over 15 min of model time (about 9 s of wall time at 100×): more than 120
    // full 5-min windows at 5-s steps.
    record(domain, &recording, 1100);
    let rows = offline_rows(&recording, &dir.path().join("hrv_windows.csv"));
    assert!(rows.len() >= 150, "{} offline windows", rows.len());

    let live_domain = domain + 1;
    let hrv = spawn_sh_cardio(live_domain, "hrv", &["--duration-s", "3600"]);
    let (peer, peer_out) = start_peer(live_domain, rows.len());
    let replay = spawn_sh_cardio(
        live_domain,
        "replay",
        &[
            recording.to_str().unwrap(),
            "--topics",
            "heartbeat",
            "--no-clock",
            "--rate",
            "50",
            "--wait-for-subscribers",
            "300",
            // Once matched, a moment for the hrv node's reader to know the replay's writer too.
            "--delay",
            "1",
        ],
    );
    let replay_log = finish(replay, PATIENCE, "the replay");
    let result = peer_result(peer, peer_out);
    signal(&hrv, "TERM");
    let hrv_log = finish(hrv, Duration::from_secs(60), "the hrv node");

    let messages = result["hrv"]["/hrv"].as_array().unwrap();
    assert_eq!(
        messages.len(),
        rows.len(),
        "live updates vs offline windows\nreplay: {replay_log}\nhrv: {hrv_log}"
    );
    eprintln!("{} windows, live and offline", rows.len());
    for (k, (message, row)) in messages.iter().zip(&rows).enumerate() {
        assert_same(k, message, row);
    }
    // The run is long enough for every measure in its later, full windows.
    let last = messages.last().unwrap();
    assert!(
        last["not_computed"].as_array().unwrap().is_empty(),
        "{last}"
    );
}
