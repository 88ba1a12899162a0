//! Running `sh_cardio node` as a separate process for the integration tests: inside the test
//! process's private network namespace (see `tests/sandbox`), loopback only as well
//! (`ROS_LOCALHOST_ONLY=1`, no `ROS_AUTOMATIC_DISCOVERY_RANGE`), its own domain, stopped by a
//! signal, every wait bounded.

#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// The Cyclone DDS configuration of the tests: loopback only, no multicast, unicast peer 127.0.0.1.
pub const CYCLONEDDS_URI: &str = r#"<CycloneDDS><Domain Id="any"><General><Interfaces><NetworkInterface address="127.0.0.1" multicast="false"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>32</MaxAutoParticipantIndex><Peers><Peer address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>"#;

/// The environment of every DDS process a test starts: its domain, loopback only, the
/// project's logs at info.
pub fn on_domain(command: &mut Command, domain_id: u16) -> &mut Command {
    command
        .env("ROS_DOMAIN_ID", domain_id.to_string())
        .env("ROS_LOCALHOST_ONLY", "1")
        .env_remove("ROS_AUTOMATIC_DISCOVERY_RANGE")
        .env("RUST_LOG", "sh_cardio=info")
}

/// A Python peer's environment and pipes: its domain, Cyclone DDS on loopback
/// ([`CYCLONEDDS_URI`]), stdin closed, stdout and stderr captured.
pub fn peer_on_domain(command: &mut Command, domain_id: u16) -> &mut Command {
    command
        .env("ROS_DOMAIN_ID", domain_id.to_string())
        .env("CYCLONEDDS_URI", CYCLONEDDS_URI)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
}

/// `sh_cardio node ARGS` on `domain_id`, stdout/stderr captured, the node's own logs at info.
pub fn spawn_node(domain_id: u16, args: &[&str]) -> Child {
    spawn_node_logging(domain_id, args, "sh_cardio=info")
}

/// [`spawn_node`] with `RUST_LOG` set to `rust_log` (`info`: every library's logs too).
pub fn spawn_node_logging(domain_id: u16, args: &[&str], rust_log: &str) -> Child {
    crate::sandbox::confine();
    on_domain(
        Command::new(env!("CARGO_BIN_EXE_sh_cardio"))
            .arg("node")
            .args(args),
        domain_id,
    )
    .env("RUST_LOG", rust_log)
    .stdout(Stdio::piped())
    .stderr(Stdio::piped())
    .spawn()
    .expect("start sh_cardio node")
}

/// `sh_cardio SUBCOMMAND ARGS` (`hrv`, `replay`, …) on `domain_id`, like [`spawn_node`] but
/// with stdout discarded (these commands print their figures on stderr).
pub fn spawn_sh_cardio(domain_id: u16, subcommand: &str, args: &[&str]) -> Child {
    crate::sandbox::confine();
    on_domain(
        Command::new(env!("CARGO_BIN_EXE_sh_cardio"))
            .arg(subcommand)
            .args(args),
        domain_id,
    )
    .stdout(Stdio::null())
    .stderr(Stdio::piped())
    .spawn()
    .unwrap_or_else(|e| panic!("start sh_cardio {subcommand}: {e}"))
}

/// The model settings of a source whose heart rate varies as a patient's does: stochastic
/// delays (θ = 3 ± 1 s, the paper's experiment) with respiration.
pub const VARYING_SOURCE: [&str; 10] = [
    "--set",
    "model.theta_cna_s=3.0",
    "--set",
    "model.theta_vna_s=3.0",
    "--set",
    "model.xi_cna_s=1.0",
    "--set",
    "model.xi_vna_s=1.0",
    "--set",
    "model.respiration=true",
];

/// Sends `signal` (e.g. "TERM", "INT") to `child`.
pub fn signal(child: &Child, signal: &str) {
    let status = Command::new("kill")
        .arg(format!("-{signal}"))
        .arg(child.id().to_string())
        .status()
        .expect("run kill");
    assert!(status.success(), "kill -{signal} failed");
}

/// Waits for `child` to exit, at most `timeout`; kills it and fails the test otherwise.
pub fn wait_with_timeout(child: &mut Child, timeout: Duration, what: &str) -> ExitStatus {
    let deadline = Instant::now() + timeout;
    loop {
        if let Some(status) = child.try_wait().expect("try_wait") {
            return status;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what} did not exit within {timeout:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Everything `child` wrote to stderr (after it exited).
pub fn stderr_of(child: &mut Child) -> String {
    use std::io::Read;
    let mut text = String::new();
    if let Some(mut err) = child.stderr.take() {
        let _ = err.read_to_string(&mut text);
    }
    text
}

/// The interpreter of the Cyclone DDS / MCAP test venv, created on first use.
pub fn python() -> PathBuf {
    crate::sandbox::python_env().python.clone()
}

/// A child's stdout and stderr, drained on threads so a large JSON line cannot fill the pipe.
pub struct Drained {
    /// Everything the child wrote to stdout, once it closed it.
    pub stdout: std::thread::JoinHandle<String>,
    /// Everything the child wrote to stderr, once it closed it.
    pub stderr: std::thread::JoinHandle<String>,
}

/// Starts draining `child`'s piped stdout and stderr.
pub fn drain(child: &mut Child) -> Drained {
    fn reader(mut pipe: impl std::io::Read + Send + 'static) -> std::thread::JoinHandle<String> {
        std::thread::spawn(move || {
            let mut text = String::new();
            let _ = pipe.read_to_string(&mut text);
            text
        })
    }
    Drained {
        stdout: reader(child.stdout.take().expect("piped stdout")),
        stderr: reader(child.stderr.take().expect("piped stderr")),
    }
}

/// Runs `sh_cardio ARGS` to the end (a batch command: nothing on DDS) and returns its output,
/// failing the test with `what` and its stderr unless it exited 0.
pub fn run_sh_cardio_ok<S: AsRef<std::ffi::OsStr>>(args: &[S], what: &str) -> std::process::Output {
    let out = Command::new(env!("CARGO_BIN_EXE_sh_cardio"))
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("run sh_cardio ({what}): {e}"));
    assert!(
        out.status.success(),
        "{what}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}
