//! A ward across "hosts": two network namespaces of the test's own, joined by a veth pair with
//! addresses from 198.18.0.0/15 (the benchmarking range, RFC 2544), stand for two machines on
//! one subnet. The cohort runs in the first with `network: subnet`; in the second, the
//! subscribers: an Eclipse Cyclone DDS peer bound to the veth address (every patient's beats),
//! and the ward monitor (`sh_cardio hrv --patients`, the product's own HRV node) whose
//! `/hrv_summary` a second Cyclone peer reads there, and rclpy on Fast DDS (the graph, every
//! topic and service, parameters, a `set_delays` call across). Nothing crosses but the veth: both ends
//! live in namespaces the test made inside its own private namespace (tests/sandbox), which
//! has no interface but loopback, so no packet can reach the machine's network.
//!
//! Domain 48. Every wait is for a condition with a generous deadline.

#[path = "node_support/process.rs"]
mod process;
#[path = "ward_support/rclpy.rs"]
mod rclpy;
#[path = "sandbox/mod.rs"]
mod sandbox;

use std::process::{Child, Command, Stdio};
use std::time::Duration;

use process::{python, signal, stderr_of, wait_with_timeout};

const DOMAIN: u16 = 48;
const HOST_A: &str = "198.18.0.1";
const HOST_B: &str = "198.18.0.2";

/// A network namespace held open by a `sleep` started with `unshare -n`; killed on drop.
struct Namespace {
    holder: Child,
}

impl Namespace {
    fn new() -> Namespace {
        let holder = Command::new("unshare")
            .args(["-n", "sleep", "900"])
            .stdin(Stdio::null())
            .spawn()
            .expect("unshare -n sleep");
        // The namespace exists once `unshare` has exec'd `sleep`.
        let deadline = std::time::Instant::now() + Duration::from_secs(30);
        let own = std::fs::read_link("/proc/self/ns/net").unwrap();
        loop {
            let theirs = std::fs::read_link(format!("/proc/{}/ns/net", holder.id()));
            let comm = std::fs::read_to_string(format!("/proc/{}/comm", holder.id()));
            if matches!((&theirs, &comm), (Ok(ns), Ok(c)) if *ns != own && c.trim() == "sleep") {
                break;
            }
            assert!(
                std::time::Instant::now() < deadline,
                "the namespace holder never started"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        Namespace { holder }
    }

    fn pid(&self) -> String {
        self.holder.id().to_string()
    }

    /// `program args` inside this namespace.
    fn command(&self, program: &str) -> Command {
        let mut command = Command::new("nsenter");
        command.args(["-t", &self.pid(), "-n", "--", program]);
        command
    }

    fn run(&self, script: &str) {
        let out = self.command("sh").args(["-c", script]).output().unwrap();
        assert!(
            out.status.success(),
            "{script}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

impl Drop for Namespace {
    fn drop(&mut self) {
        let _ = self.holder.kill();
        let _ = self.holder.wait();
    }
}

fn ip(args: &[&str]) {
    let out = Command::new("ip").args(args).output().expect("ip");
    assert!(
        out.status.success(),
        "ip {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Two namespaces joined by a veth pair, `HOST_A` and `HOST_B` on a /24, multicast routed
/// through the link (DDS discovery), loopback up in each.
fn two_hosts() -> (Namespace, Namespace) {
    assert_eq!(
        sandbox::confine(),
        sandbox::Confinement::PrivateNamespace,
        "this test builds its own namespaces inside the test's private one; without that it \
         would touch the machine's network, so it refuses to run (run the tests as root)"
    );
    let (a, b) = (Namespace::new(), Namespace::new());
    let suffix = std::process::id() % 100_000;
    let (end_a, end_b) = (format!("wa{suffix}"), format!("wb{suffix}"));
    ip(&[
        "link", "add", &end_a, "type", "veth", "peer", "name", &end_b,
    ]);
    ip(&["link", "set", &end_a, "netns", &a.pid()]);
    ip(&["link", "set", &end_b, "netns", &b.pid()]);
    for (ns, end, address) in [(&a, &end_a, HOST_A), (&b, &end_b, HOST_B)] {
        ns.run(&format!(
            "ip link set lo up && ip addr add {address}/24 dev {end} && ip link set {end} up \
             && ip link set {end} multicast on && ip route add 224.0.0.0/4 dev {end}"
        ));
    }
    (a, b)
}

/// Cyclone DDS bound to host B's address, multicast on (SPDP), host A as a unicast peer too.
fn cyclone_uri_b() -> String {
    format!(
        r#"<CycloneDDS><Domain Id="any"><General><Interfaces><NetworkInterface address="{HOST_B}" multicast="true"/></Interfaces><AllowMulticast>true</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>32</MaxAutoParticipantIndex><Peers><Peer address="{HOST_A}"/></Peers></Discovery></Domain></CycloneDDS>"#
    )
}

/// `sh_cardio ARGS` in `ns` on the test's domain, open to the subnet (no loopback-only
/// variables), logs at info on stderr.
fn sh_cardio(ns: &Namespace, args: &[&str]) -> Child {
    ns.command(env!("CARGO_BIN_EXE_sh_cardio"))
        .args(args)
        .env("ROS_DOMAIN_ID", DOMAIN.to_string())
        .env_remove("ROS_LOCALHOST_ONLY")
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")
        .env("RUST_LOG", "sh_cardio=info")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start sh_cardio")
}

/// A Python peer in `ns`, Cyclone on host B's address; returns its JSON.
fn peer(ns: &Namespace, script: &str, args: &[String]) -> serde_json::Value {
    let path = format!("{}/tests/interop/{script}", env!("CARGO_MANIFEST_DIR"));
    let mut child = ns
        .command(python().to_str().unwrap())
        .arg(path)
        .args(args)
        .env("ROS_DOMAIN_ID", DOMAIN.to_string())
        .env("CYCLONEDDS_URI", cyclone_uri_b())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start the peer");
    let status = wait_with_timeout(&mut child, Duration::from_secs(300), script);
    let mut out = String::new();
    std::io::Read::read_to_string(&mut child.stdout.take().unwrap(), &mut out).unwrap();
    let err = stderr_of(&mut child);
    assert!(status.success(), "{script} failed: {err}");
    serde_json::from_str(out.trim()).unwrap_or_else(|e| panic!("{script} JSON ({e}): {out}\n{err}"))
}

fn stop(mut child: Child, what: &str) -> String {
    signal(&child, "INT");
    let status = wait_with_timeout(&mut child, Duration::from_secs(60), what);
    let err = stderr_of(&mut child);
    assert!(status.success(), "{what} exit {status:?}: {err}");
    err
}

#[test]
fn a_ward_on_one_host_is_heard_whole_on_another() {
    let (a, b) = two_hosts();
    let namespaces = ["/patient_000", "/patient_001", "/patient_002"];
    let ward = sh_cardio(
        &a,
        &[
            "cohort",
            "--patients",
            "3",
            "--time-scale",
            "10",
            "--set",
            "node.network=subnet",
            "--duration-s",
            "600",
        ],
    );
    let monitor = sh_cardio(
        &b,
        &[
            "hrv",
            "--patients",
            "3",
            "--summary-period-s",
            "0.2",
            "--duration-s",
            "600",
        ],
    );
    // Every patient's heartbeats, straight from host A.
    let mut args = vec![DOMAIN.to_string(), "40".to_string()];
    args.extend(namespaces.iter().map(|s| s.to_string()));
    let beats = peer(&b, "ward_peer.py", &args);
    // The monitor on host B followed every patient of host A.
    let mut args = vec!["listen".to_string(), DOMAIN.to_string(), "30".to_string()];
    args.extend(namespaces.iter().map(|s| s.to_string()));
    let summary = peer(&b, "ward_monitor_peer.py", &args);
    // rclpy on Fast DDS on host B: the graph, every topic and service, parameters, and a
    // service call that crosses to host A and changes that patient alone.
    let ros = sandbox::ros2_env();
    let mut command = b.command(ros.python_path().to_str().unwrap());
    command
        .envs(&ros.vars)
        .env("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")
        .env_remove("ROS_LOCALHOST_ONLY")
        .env("PYTHONUNBUFFERED", "1");
    let mut args = vec!["20".to_string(), "2.5".to_string()];
    args.extend(namespaces.iter().map(|s| s.to_string()));
    let rclpy_view = rclpy::run_rclpy_ward_peer(command, DOMAIN, &args);
    let monitor_err = stop(monitor, "the monitor on host B");
    let ward_err = stop(ward, "the ward on host A");
    let context = format!("ward: {ward_err}\nmonitor: {monitor_err}");
    assert_eq!(beats["complete"], true, "{beats}\n{context}");
    for ns in namespaces {
        let got = beats["patients"][ns].as_array().unwrap();
        assert!(got.len() >= 40, "{ns}: {} beats\n{context}", got.len());
        let indices: Vec<u64> = got.iter().map(|b| b[0].as_u64().unwrap()).collect();
        let first = indices[0];
        assert_eq!(
            indices,
            (first..first + indices.len() as u64).collect::<Vec<_>>(),
            "{ns}: every beat, in order, none lost"
        );
    }
    // /cohort crossed too: the plan of host A's three patients.
    let plans = beats["cohort"].as_array().unwrap();
    assert_eq!(plans.len(), 1, "{beats}");
    assert_eq!(
        plans[0]["patient_namespace"],
        serde_json::json!(namespaces),
        "{beats}"
    );
    assert_eq!(summary["complete"], true, "{summary}\n{context}");
    let s = &summary["summary"];
    assert_eq!(s["patient_namespace"], serde_json::json!(namespaces));
    assert_eq!(s["awaiting"], 0, "{s}");
    assert_eq!(s["refusing"], 0, "{s}");
    for ns in namespaces {
        assert!(summary["hrv_count"][ns].as_u64().unwrap() >= 1, "{ns}");
    }
    rclpy::check_rclpy_view(&rclpy_view, &namespaces, 2.5, 10.0);
    // Host A really was open to the subnet, host B's monitor too.
    assert!(ward_err.contains("discovery range Subnet"), "{ward_err}");
    assert!(
        monitor_err.contains("discovery range Subnet"),
        "{monitor_err}"
    );
}
