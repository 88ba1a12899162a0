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

/// `sh_cardio node ARGS` on `domain_id`, stdout/stderr captured, the node's own logs at info.
pub fn spawn_node(domain_id: u16, args: &[&str]) -> Child {
    spawn_node_logging(domain_id, args, "sh_cardio=info")
}

/// [`spawn_node`] with `RUST_LOG` set to `rust_log` (`info`: every library's logs too).
pub fn spawn_node_logging(domain_id: u16, args: &[&str], rust_log: &str) -> Child {
    crate::sandbox::confine();
    Command::new(env!("CARGO_BIN_EXE_sh_cardio"))
        .arg("node")
        .args(args)
        .env("ROS_DOMAIN_ID", domain_id.to_string())
        .env("ROS_LOCALHOST_ONLY", "1")
        .env_remove("ROS_AUTOMATIC_DISCOVERY_RANGE")
        .env("RUST_LOG", rust_log)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start sh_cardio node")
}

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
