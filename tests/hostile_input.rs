//! Hostile and unlucky input to `sh_cardio node`, refused at start-up with the file, key and
//! reason, before anything runs and within bounded memory: endless config and params files
//! (`/dev/zero`), absurdly deep nesting, absurd sizes, and a recording path that already holds
//! a file or a symlink. Domain 34 (a node that wrongly started would publish there, inside the
//! test's private network namespace).

#[path = "sandbox/mod.rs"]
mod sandbox;

use std::process::{Command, Stdio};
use std::time::Duration;

const DOMAIN: &str = "34";

/// How a refused start-up ended.
struct Refusal {
    exit_code: Option<i32>,
    stderr: String,
    max_rss_kib: i64,
}

/// Runs `sh_cardio node ARGS` to its end (killed after 60 s: a refusal is immediate) and
/// measures its peak memory with `wait4`.
fn run_node(args: &[&str]) -> Refusal {
    sandbox::confine();
    let stderr_file = tempfile::NamedTempFile::new().unwrap();
    #[allow(clippy::zombie_processes)]
    let child = Command::new(env!("CARGO_BIN_EXE_sh_cardio"))
        .arg("node")
        .args(args)
        .env("ROS_DOMAIN_ID", DOMAIN)
        .env("ROS_LOCALHOST_ONLY", "1")
        .stdout(Stdio::null())
        .stderr(stderr_file.reopen().unwrap())
        .spawn()
        .expect("start sh_cardio node");
    // Reaped below with wait4 (for its rusage), not with Child::wait.
    let pid = child.id() as libc::pid_t;
    std::mem::forget(child);
    let deadline = std::time::Instant::now() + Duration::from_secs(300);
    let mut status = 0;
    // SAFETY: wait4 on our own, not yet reaped child (so its pid cannot be reused meanwhile)
    // with valid out-pointers; kill on that same child.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    loop {
        let rc = unsafe { libc::wait4(pid, &mut status, libc::WNOHANG, &mut usage) };
        if rc == pid {
            break;
        }
        assert_eq!(rc, 0, "wait4: {}", std::io::Error::last_os_error());
        if std::time::Instant::now() > deadline {
            unsafe { libc::kill(pid, libc::SIGKILL) };
            let rc = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
            assert_eq!(rc, pid, "wait4 after kill");
            panic!("sh_cardio node {args:?} was still running after 300 s");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let exit_code = libc::WIFEXITED(status).then(|| libc::WEXITSTATUS(status));
    Refusal {
        exit_code,
        stderr: std::fs::read_to_string(stderr_file.path()).unwrap(),
        max_rss_kib: usage.ru_maxrss,
    }
}

/// Peak memory a refused start may take: the binary itself and a megabyte of input.
const MAX_RSS_KIB: i64 = 100 * 1024;

fn assert_refused(refusal: &Refusal, mentions: &[&str]) {
    assert_eq!(
        refusal.exit_code,
        Some(1),
        "a clean refusal (exit 1), not a crash or a kill: {}",
        refusal.stderr
    );
    for text in mentions {
        assert!(
            refusal.stderr.contains(text),
            "the error names `{text}`: {}",
            refusal.stderr
        );
    }
    assert!(
        refusal.max_rss_kib < MAX_RSS_KIB,
        "peak memory {} KiB",
        refusal.max_rss_kib
    );
}

#[test]
fn an_endless_config_file_is_refused_in_bounded_memory() {
    let refusal = run_node(&["--config", "/dev/zero"]);
    assert_refused(&refusal, &["/dev/zero", "larger than 1048576 bytes"]);
}

#[test]
fn an_endless_params_file_is_refused_in_bounded_memory() {
    let refusal = run_node(&["--ros-args", "--params-file", "/dev/zero"]);
    assert_refused(&refusal, &["/dev/zero", "larger than 1048576 bytes"]);
}

#[test]
fn a_deeply_nested_config_is_refused_naming_the_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("deep.yaml");
    let depth = 100_000;
    std::fs::write(
        &path,
        format!("model: {}{}\n", "[".repeat(depth), "]".repeat(depth)),
    )
    .unwrap();
    let refusal = run_node(&["--config", path.to_str().unwrap()]);
    assert_refused(
        &refusal,
        &[
            path.to_str().unwrap(),
            "nested more than 32 levels deep (at line 1)",
        ],
    );
    assert_eq!(
        refusal.stderr.matches("nested more than").count(),
        1,
        "the cause is said once: {}",
        refusal.stderr
    );
}

#[test]
fn an_absurd_queue_depth_is_refused_not_allocated() {
    let refusal = run_node(&["--set", "record.queue_depth=100000000000"]);
    assert_refused(&refusal, &["record.queue_depth", "1 ..= 1048576"]);
}

#[test]
fn recording_onto_an_existing_file_or_symlink_is_refused_and_leaves_it_whole() {
    let dir = tempfile::tempdir().unwrap();
    let existing = dir.path().join("existing.mcap");
    std::fs::write(&existing, b"an earlier recording").unwrap();
    let precious = dir.path().join("notes.txt");
    std::fs::write(&precious, b"not a recording").unwrap();
    let link = dir.path().join("link.mcap");
    std::os::unix::fs::symlink(&precious, &link).unwrap();
    for path in [&existing, &link] {
        let refusal = run_node(&["--record", path.to_str().unwrap(), "--duration-s", "5"]);
        assert_refused(&refusal, &[path.to_str().unwrap(), "already exists"]);
    }
    assert_eq!(std::fs::read(&existing).unwrap(), b"an earlier recording");
    assert_eq!(std::fs::read(&precious).unwrap(), b"not a recording");
}

#[test]
fn overwrite_replaces_an_existing_recording_with_a_complete_one() {
    let dir = tempfile::tempdir().unwrap();
    let existing = dir.path().join("existing.mcap");
    std::fs::write(&existing, b"an earlier recording").unwrap();
    let refusal = run_node(&[
        "--record",
        existing.to_str().unwrap(),
        "--set",
        "record.overwrite=true",
        "--duration-s",
        "1",
    ]);
    assert_eq!(refusal.exit_code, Some(0), "{}", refusal.stderr);
    let bytes = std::fs::read(&existing).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .expect("an MCAP file")
        .expect("finished");
    assert!(summary.stats.unwrap().message_count > 0);
    // The temporary file was renamed onto the recording: nothing else is in the directory.
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .filter(|n| n.as_os_str() != "existing.mcap")
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

#[test]
fn an_empty_node_name_from_set_is_refused_like_the_flag() {
    let refusal = run_node(&["--set", "node.name="]);
    assert_refused(&refusal, &["node.name", "not a valid ROS 2 name"]);
}

#[test]
fn remapping_two_topics_or_two_services_onto_one_name_is_refused() {
    let topics = run_node(&["--ros-args", "-r", "blood_pressure:=heartbeat", "--"]);
    assert_refused(&topics, &["topics `blood_pressure` and `heartbeat`"]);
    let services = run_node(&["--ros-args", "-r", "set_delays:=reset", "--"]);
    assert_refused(&services, &["services `set_delays` and `reset`"]);
}
