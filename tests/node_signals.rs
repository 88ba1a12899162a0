//! Signals a user's shell, debugger or hypervisor sends: a SIGSTOP/SIGCONT pause (Ctrl-Z then
//! `fg`, a debugger break, a VM or container freeze) leaves the node and `replay` on DDS, so a
//! peer that starts afterwards still discovers them and receives their messages; SIGHUP (a
//! closing terminal) finishes a recording as SIGTERM does. Every wait is for something the
//! node shows (a message, messages in its recording, its exit) with a generous deadline.
//! Domains 30-33.

#[path = "node_support/process.rs"]
mod process;
#[path = "sandbox/mod.rs"]
mod sandbox;
#[path = "node_support/support.rs"]
mod support;

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use sh_cardio::interfaces::{BloodPressure, Heartbeat, SimulationStatus};
use support::{first_message, wait_for, Peer, DATA_TIMEOUT};

/// Longest wait for a process to exit after a signal.
const EXIT_TIMEOUT: Duration = Duration::from_secs(60);
/// A self-stop far beyond any test's length: the tests stop the node themselves.
const LONG_RUN_S: &str = "3600";

/// How long the process stays stopped: long enough for every DDS thread to sit in a wait the
/// stop interrupts.
const STOPPED_FOR: Duration = Duration::from_millis(1500);

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap()
}

/// Stops `child` for [`STOPPED_FOR`], then lets it go on.
fn pause(child: &Child) {
    process::signal(child, "STOP");
    std::thread::sleep(STOPPED_FOR);
    process::signal(child, "CONT");
}

/// Fails the test with `child`'s stderr if it has exited.
fn assert_still_running(child: &mut Child, what: &str) {
    if let Some(status) = child.try_wait().expect("try_wait") {
        panic!(
            "{what} exited ({status}) after SIGSTOP/SIGCONT: {}",
            process::stderr_of(child)
        );
    }
}

#[test]
fn after_a_stop_and_continue_a_new_peer_discovers_the_node_and_receives_beats() {
    sandbox::confine();
    let runtime = runtime();
    let mut node = process::spawn_node(30, &["--duration-s", LONG_RUN_S, "--time-scale", "4"]);
    // A first peer proves the node is up before the pause.
    {
        let mut before = Peer::new(&runtime, 30, "before_the_pause");
        let beats = before.subscribe::<Heartbeat>("/heartbeat", 100);
        first_message(&runtime, &beats, "a beat before the pause");
    }
    pause(&node);
    std::thread::sleep(Duration::from_millis(500));
    assert_still_running(&mut node, "the node");

    let mut after = Peer::new(&runtime, 30, "after_the_pause");
    let beats = after.subscribe::<Heartbeat>("/heartbeat", 100);
    let first = first_message(&runtime, &beats, "a beat from the node after SIGCONT");
    let next = first_message(&runtime, &beats, "a second beat after SIGCONT");
    assert!(next.beat_index > first.beat_index, "beats go on");
    // The pause is counted in ticks: 1.5 s stopped at 100 Hz overran at least 150 of them
    // (the catch-up used to count as one).
    let status = after.subscribe::<SimulationStatus>("/status", 10);
    wait_for(
        &runtime,
        &status,
        support::MATCH_TIMEOUT,
        "a status that counts the 1.5 s stop as at least 100 late ticks",
        |s| s.late_ticks >= 100,
    );

    process::signal(&node, "TERM");
    let status = process::wait_with_timeout(&mut node, EXIT_TIMEOUT, "the node");
    let stderr = process::stderr_of(&mut node);
    assert!(status.success(), "node exit {status:?}: {stderr}");
    assert!(
        !stderr.contains("poll failed") && !stderr.contains("RustDDS threads ended"),
        "the DDS threads survived the pause: {stderr}"
    );
}

/// Waits until the recording at `path`, read as it is being written, holds `n` messages on
/// `topic` (`None`: on any topic).
fn wait_for_recorded(path: &Path, topic: Option<&str>, n: u64) {
    let deadline = std::time::Instant::now() + DATA_TIMEOUT;
    let readable = || {
        sh_cardio::record::info::info_file(path)
            .map(|info| {
                info.topics
                    .values()
                    .filter(|t| topic.is_none_or(|name| t.topic == name))
                    .map(|t| t.messages)
                    .sum::<u64>()
            })
            .unwrap_or(0)
    };
    while readable() < n {
        assert!(
            std::time::Instant::now() < deadline,
            "{} holds {} readable messages on {topic:?} after {DATA_TIMEOUT:?}, not {n}",
            path.display(),
            readable()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Records the node's output at time_scale 10 into `path`, until it holds 100 blood_pressure
/// samples.
fn make_recording(path: &Path, domain: u16) {
    let mut node = process::spawn_node(
        domain,
        &[
            "--time-scale",
            "10",
            "--duration-s",
            LONG_RUN_S,
            "--record",
            path.to_str().unwrap(),
        ],
    );
    wait_for_recorded(path, Some("/blood_pressure"), 100);
    process::signal(&node, "TERM");
    let status = process::wait_with_timeout(&mut node, EXIT_TIMEOUT, "recording node");
    assert!(status.success(), "{}", process::stderr_of(&mut node));
}

#[test]
fn after_a_stop_and_continue_a_new_peer_receives_a_looping_replay() {
    sandbox::confine();
    let dir = tempfile::tempdir().unwrap();
    let recording = dir.path().join("run.mcap");
    make_recording(&recording, 31);

    let runtime = runtime();
    let mut replay = Command::new(env!("CARGO_BIN_EXE_sh_cardio"))
        .arg("replay")
        .arg(&recording)
        .arg("--loop")
        .env("ROS_DOMAIN_ID", "32")
        .env("ROS_LOCALHOST_ONLY", "1")
        .env("RUST_LOG", "warn")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start sh_cardio replay");
    {
        let mut before = Peer::new(&runtime, 32, "replay_before_the_pause");
        let bp = before.subscribe::<BloodPressure>("/blood_pressure", 100);
        first_message(&runtime, &bp, "replayed blood pressure before the pause");
    }
    pause(&replay);
    std::thread::sleep(Duration::from_millis(500));
    assert_still_running(&mut replay, "replay --loop");

    let mut after = Peer::new(&runtime, 32, "replay_after_the_pause");
    let bp = after.subscribe::<BloodPressure>("/blood_pressure", 100);
    first_message(&runtime, &bp, "replayed blood pressure after SIGCONT");

    process::signal(&replay, "TERM");
    let status = process::wait_with_timeout(&mut replay, EXIT_TIMEOUT, "replay");
    let stderr = process::stderr_of(&mut replay);
    assert!(status.success(), "replay exit {status:?}: {stderr}");
}

#[test]
fn sighup_finishes_the_recording_like_sigterm() {
    sandbox::confine();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("hangup.mcap");
    let mut node = process::spawn_node(
        33,
        &[
            "--duration-s",
            LONG_RUN_S,
            "--record",
            path.to_str().unwrap(),
        ],
    );
    // Let it record a little: wait until the file holds messages.
    wait_for_recorded(&path, None, 1);
    process::signal(&node, "HUP");
    let status = process::wait_with_timeout(&mut node, EXIT_TIMEOUT, "the node");
    let stderr = process::stderr_of(&mut node);
    assert!(status.success(), "node exit {status:?} on SIGHUP: {stderr}");
    assert!(stderr.contains("SIGHUP received"), "{stderr}");
    let bytes = std::fs::read(&path).expect("the recording");
    let summary = mcap::Summary::read(&bytes)
        .expect("a readable summary")
        .expect("the recording was finished: it has a summary section");
    let messages: u64 = summary.stats.as_ref().map(|s| s.message_count).unwrap_or(0);
    assert!(messages > 0, "the finished recording holds messages");
}
