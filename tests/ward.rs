//! The ward over real DDS: `sh_cardio cohort` runs several patients in one process, each a
//! ROS node in its own namespace; an Eclipse Cyclone DDS peer (tests/interop/ward_peer.py)
//! subscribes to every patient's `heartbeat` and calls one patient's `set_delays`; a patient's
//! bit-identity across cohort sizes is read from the wards' recordings. Every wait is for a
//! condition with a generous deadline; what is asserted is counts, order and exact values.
//! Everything in the test process's private network namespace, domains 222-225, 47, 49, 50 and 92.

#[path = "node_support/process.rs"]
mod process;
#[path = "ward_support/rclpy.rs"]
mod rclpy;
#[path = "sandbox/mod.rs"]
mod sandbox;

use std::process::Command;
use std::time::Duration;

use process::{on_domain, peer_on_domain, python, signal, stderr_of, wait_with_timeout};

/// Starts `sh_cardio cohort ARGS` on `domain`, runs the ward peer with `peer_args`, stops the
/// ward with SIGINT; returns the peer's JSON and the ward's stderr. Both must exit 0.
fn ward_and_peer(
    domain: u16,
    ward_args: &[&str],
    peer_args: &[&str],
) -> (serde_json::Value, String) {
    sandbox::confine();
    let mut ward = on_domain(
        Command::new(env!("CARGO_BIN_EXE_sh_cardio"))
            .arg("cohort")
            .args(ward_args)
            .args(["--duration-s", "3600"]),
        domain,
    )
    .stdout(std::process::Stdio::null())
    .stderr(std::process::Stdio::piped())
    .spawn()
    .expect("start sh_cardio cohort");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/interop/ward_peer.py");
    let mut peer = peer_on_domain(Command::new(python()).arg(script), domain)
        .arg(domain.to_string())
        .args(peer_args)
        .spawn()
        .expect("start the ward peer");
    let status = wait_with_timeout(&mut peer, Duration::from_secs(900), "the ward peer");
    let mut out = String::new();
    std::io::Read::read_to_string(&mut peer.stdout.take().unwrap(), &mut out).unwrap();
    let peer_err = stderr_of(&mut peer);
    signal(&ward, "INT");
    let ward_status =
        wait_with_timeout(&mut ward, Duration::from_secs(60), "the ward after SIGINT");
    let ward_err = stderr_of(&mut ward);
    assert!(
        status.success(),
        "peer failed: {peer_err}\nward: {ward_err}"
    );
    assert!(
        ward_status.success(),
        "ward exit {ward_status:?}: {ward_err}"
    );
    let json =
        serde_json::from_str(out.trim()).unwrap_or_else(|e| panic!("peer JSON ({e}): {out}"));
    (json, ward_err)
}

/// `(beat_index, rr_interval_s bits, theta_cna_s)` of one patient, as the peer received them.
fn beats(json: &serde_json::Value, namespace: &str) -> Vec<(u64, u64, f64)> {
    json["patients"][namespace]
        .as_array()
        .unwrap_or_else(|| panic!("no beats of {namespace}: {json}"))
        .iter()
        .map(|b| {
            (
                b[0].as_u64().unwrap(),
                b[1].as_f64().unwrap().to_bits(),
                b[2].as_f64().unwrap(),
            )
        })
        .collect()
}

#[test]
fn every_patient_of_a_ward_publishes_its_own_beats_and_serves_its_own_services() {
    let (json, ward_err) = ward_and_peer(
        222,
        &[
            "--patients",
            "3",
            "--time-scale",
            "20",
            "--set",
            "node.service_mapping=cyclonedds",
        ],
        &[
            "20",
            "/patient_000",
            "/patient_001",
            "/patient_002",
            "--set-delays",
            "/patient_001",
            "2.5",
            "1.5",
        ],
    );
    assert_eq!(json["complete"], true, "{json}");
    let reply = &json["set_delays"];
    assert_eq!(reply["success"], true, "{reply}\n{ward_err}");
    for ns in ["/patient_000", "/patient_001", "/patient_002"] {
        let beats = beats(&json, ns);
        assert!(beats.len() >= 20, "{ns}: {} beats", beats.len());
        // In order, no gaps: a reliable reader with a deep history loses none.
        for pair in beats.windows(2) {
            assert_eq!(pair[1].0, pair[0].0 + 1, "{ns}: beat indices {pair:?}");
        }
        let changed = beats.iter().any(|b| (b.2 - 2.5).abs() < 1e-9);
        assert_eq!(
            changed,
            ns == "/patient_001",
            "{ns}: only patient 1 got set_delays"
        );
    }
    // One process, one participant: three nodes announced their start on the one domain.
    assert_eq!(ward_err.matches("on domain 222").count(), 3, "{ward_err}");
    // The plan, latched on /cohort: the three patients, their namespaces and distinct seeds.
    let cohort = &json["cohort"][0];
    assert_eq!(
        cohort["patient_index"],
        serde_json::json!([0, 1, 2]),
        "{json}"
    );
    assert_eq!(
        cohort["patient_namespace"],
        serde_json::json!(["/patient_000", "/patient_001", "/patient_002"])
    );
    let seeds = cohort["patient_seed"].as_array().unwrap();
    assert_eq!(seeds.len(), 3);
    assert!(seeds[0] != seeds[1] && seeds[1] != seeds[2], "{seeds:?}");
    assert_eq!(
        cohort["patient_values"],
        serde_json::json!(["{}", "{}", "{}"])
    );
}

/// Beats of patient 1 compared between a cohort of 2 and one of 4.
const COMPARED_BEATS: u64 = 30;

/// Runs `sh_cardio cohort ARGS --record PATH` on `domain` until the recording holds
/// `beats` beats of `topic` (read from the file as it is written), stops it with SIGINT and
/// returns `(beat_index, rr_interval_s bits)` of that topic's recorded beats.
fn recorded_beats(domain: u16, args: &[&str], topic: &str, beats: u64) -> Vec<(u64, u64)> {
    sandbox::confine();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ward.mcap");
    let mut ward = on_domain(
        Command::new(env!("CARGO_BIN_EXE_sh_cardio"))
            .arg("cohort")
            .args(args)
            .args(["--duration-s", "3600", "--record", path.to_str().unwrap()]),
        domain,
    )
    .stdout(std::process::Stdio::null())
    .stderr(std::process::Stdio::piped())
    .spawn()
    .expect("start sh_cardio cohort");
    let in_file = || {
        sh_cardio::record::info::info_file(&path)
            .map(|info| {
                info.topics
                    .values()
                    .filter(|t| t.topic == topic)
                    .map(|t| t.messages)
                    .sum::<u64>()
            })
            .unwrap_or(0)
    };
    let deadline = std::time::Instant::now() + Duration::from_secs(600);
    while in_file() < beats {
        assert!(
            std::time::Instant::now() < deadline && ward.try_wait().unwrap().is_none(),
            "{} beats of {topic} recorded: {}",
            in_file(),
            stderr_of(&mut ward)
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    signal(&ward, "INT");
    let status = wait_with_timeout(&mut ward, Duration::from_secs(60), "the ward after SIGINT");
    assert!(
        status.success(),
        "ward exit {status:?}: {}",
        stderr_of(&mut ward)
    );
    let recording = sh_cardio::replay::load(&path, &[]).expect("a readable recording");
    recording
        .messages
        .iter()
        .filter(|m| recording.channels[m.channel].topic == topic)
        .map(|m| {
            let b: sh_cardio::interfaces::Heartbeat =
                sh_cardio::interfaces::from_cdr(&m.payload).expect("a heartbeat");
            (b.beat_index, b.rr_interval_s.to_bits())
        })
        .collect()
}

/// Patient 1 of a cohort of 2 and of a cohort of 4 (each patient's seed derived from the
/// cohort seed and its index): the same beats, bit for bit, from the first. Read from each
/// ward's recording, which holds every beat from index 0 whenever a subscriber matches.
#[test]
fn a_patient_is_the_same_run_whatever_the_size_of_its_cohort() {
    let config = concat!(env!("CARGO_MANIFEST_DIR"), "/config/ward.yaml");
    let topic = "/patient_001/heartbeat";
    let ward = |n: &'static str| {
        recorded_beats(
            if n == "2" { 223 } else { 224 },
            &["--patients", n, "--cohort", config, "--time-scale", "20"],
            topic,
            COMPARED_BEATS,
        )
    };
    let (small, large) = (ward("2"), ward("4"));
    let indices: Vec<u64> = (0..COMPARED_BEATS).collect();
    for run in [&small, &large] {
        let first: Vec<u64> = run.iter().map(|b| b.0).take(indices.len()).collect();
        assert_eq!(
            first, indices,
            "the recording holds the beats from the first"
        );
    }
    for k in 0..COMPARED_BEATS as usize {
        assert_eq!(
            small[k], large[k],
            "beat {k}: different RR in a cohort of 2 and of 4"
        );
    }
}

/// A ward process whose stderr lines arrive on a channel as they are written.
struct Running {
    child: std::process::Child,
    lines: std::sync::mpsc::Receiver<String>,
    seen: Vec<String>,
}

impl Running {
    fn start(domain: u16, args: &[&str]) -> Running {
        Running::start_with_file_limit(domain, args, None)
    }

    /// [`Running::start`] with the child's RLIMIT_NOFILE set to `(soft, hard)`.
    fn start_with_file_limit(domain: u16, args: &[&str], nofile: Option<(u64, u64)>) -> Running {
        sandbox::confine();
        let mut command = Command::new(env!("CARGO_BIN_EXE_sh_cardio"));
        command
            .arg("cohort")
            .args(args)
            .args(["--duration-s", "300"]);
        if let Some((soft, hard)) = nofile {
            use std::os::unix::process::CommandExt;
            // SAFETY: only setrlimit, async-signal-safe, between fork and exec.
            unsafe {
                command.pre_exec(move || {
                    let limit = libc::rlimit {
                        rlim_cur: soft,
                        rlim_max: hard,
                    };
                    if libc::setrlimit(libc::RLIMIT_NOFILE, &limit) != 0 {
                        return Err(std::io::Error::last_os_error());
                    }
                    Ok(())
                });
            }
        }
        let mut child = on_domain(&mut command, domain)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("start sh_cardio cohort");
        let stderr = child.stderr.take().unwrap();
        let (tx, lines) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            use std::io::BufRead;
            for line in std::io::BufReader::new(stderr)
                .lines()
                .map_while(Result::ok)
            {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Running {
            child,
            lines,
            seen: Vec::new(),
        }
    }

    /// Waits (up to 120 s) for a stderr line containing `text`; false when the process ended
    /// or the deadline passed first.
    fn wait_for(&mut self, text: &str) -> bool {
        self.wait_for_within(text, Duration::from_secs(120))
    }

    /// [`Running::wait_for`] with another deadline.
    fn wait_for_within(&mut self, text: &str, within: Duration) -> bool {
        let deadline = std::time::Instant::now() + within;
        while let Some(left) = deadline.checked_duration_since(std::time::Instant::now()) {
            match self.lines.recv_timeout(left) {
                Ok(line) => {
                    let found = line.contains(text);
                    self.seen.push(line);
                    if found {
                        return true;
                    }
                }
                Err(_) => return false,
            }
        }
        false
    }

    /// Stops it with SIGINT (unless it ended) and returns its exit status and whole stderr.
    fn finish(mut self) -> (std::process::ExitStatus, String) {
        if self.child.try_wait().unwrap().is_none() {
            signal(&self.child, "INT");
        }
        let status = wait_with_timeout(&mut self.child, Duration::from_secs(60), "the ward");
        self.seen.extend(self.lines.iter());
        (status, self.seen.join("\n"))
    }
}

#[test]
fn a_second_process_with_an_overlapping_range_sees_the_first_and_refuses() {
    let domain = 47;
    let mut first = Running::start(domain, &["--patients", "0..3", "--time-scale", "5"]);
    assert!(
        first.wait_for("[/patient_002] "),
        "the first ward's last patient never started: {:?}",
        first.seen
    );
    // Listens long enough for discovery on a starved machine; the first ward is up already.
    let mut second = Running::start(domain, &["--patients", "2..5", "--graph-wait-s", "20"]);
    let (status, err) = {
        let ended = wait_with_timeout(&mut second.child, Duration::from_secs(120), "the second");
        second.seen.extend(second.lines.iter());
        (ended, second.seen.join("\n"))
    };
    assert_eq!(status.code(), Some(1), "the overlapping ward: {err}");
    assert!(
        err.contains(
            "1 of these patients already run elsewhere on domain 47: /patient_002/sh_cardio"
        ),
        "the refusal names the patient: {err}"
    );
    assert!(
        !err.contains("/patient_003]"),
        "nothing of the second ward started: {err}"
    );
    // A disjoint range joins the same graph and starts.
    let mut third = Running::start(domain, &["--patients", "3..5", "--graph-wait-s", "5"]);
    assert!(
        third.wait_for("none of this ward's"),
        "the disjoint ward: {:?}",
        third.seen
    );
    let (status, err) = third.finish();
    assert!(status.success(), "the disjoint ward: {err}");
    let (status, err) = first.finish();
    assert!(status.success(), "the first ward: {err}");
}

/// A ward needs about 90 file descriptors per patient (RustDDS's socket pairs). With the common
/// soft limit of 1024 a 30-patient ward used to die in start-up with `Too many open files`; it
/// now raises its soft limit to what it needs, and refuses at once, with the figures, when
/// the hard limit is too low. Domain 92.
#[test]
fn a_ward_raises_a_low_soft_file_limit_and_refuses_a_low_hard_one() {
    let domain = 92;
    let args = ["--patients", "30", "--graph-wait-s", "0"];
    let mut refused = Running::start_with_file_limit(domain, &args, Some((1024, 1024)));
    let status = wait_with_timeout(&mut refused.child, Duration::from_secs(120), "the ward");
    refused.seen.extend(refused.lines.iter());
    let err = refused.seen.join("\n");
    assert_eq!(status.code(), Some(1), "a hard limit of 1024: {err}");
    assert!(
        err.contains("30 patients need about 3136 open files (96 per patient")
            && err.contains("this process may open at most 1024"),
        "the refusal gives the figures: {err}"
    );
    assert!(!err.contains("[/patient_000]"), "nothing started: {err}");

    let hard = 4096;
    let mut ward = Running::start_with_file_limit(domain, &args, Some((1024, hard)));
    assert!(
        ward.wait_for("open-file limit raised from 1024 to 3136 for 30 patients"),
        "the soft limit is raised: {:?}",
        ward.seen
    );
    assert!(
        ward.wait_for_within("[/patient_029] ", Duration::from_secs(300)),
        "the last patient starts: {:?}",
        ward.seen
    );
    let (status, err) = ward.finish();
    assert!(status.success(), "the ward: {err}");
    assert!(!err.contains("Too many open files"), "{err}");
}

#[test]
fn rclpy_sees_every_patient_its_topics_services_and_parameters() {
    let domain = 49;
    let ros = sandbox::ros2_env();
    // A cohort file that varies one parameter and leaves the delays alone.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("cohort.yaml");
    std::fs::write(
        &file,
        "seed: 5\nparameters:\n  k_vna: {uniform: [2.0, 2.4]}\n",
    )
    .unwrap();
    let mut ward = Running::start(
        domain,
        &[
            "--patients",
            "3",
            "--time-scale",
            "5",
            "--cohort",
            file.to_str().unwrap(),
        ],
    );
    let namespaces = ["/patient_000", "/patient_001", "/patient_002"];
    let mut args = vec!["20".to_string(), "2.5".to_string()];
    args.extend(namespaces.iter().map(|s| s.to_string()));
    let json = rclpy::run_rclpy_ward_peer(ros.python(), domain, &args);
    assert!(
        ward.child.try_wait().unwrap().is_none(),
        "the ward still runs"
    );
    let (status, err) = ward.finish();
    assert!(status.success(), "the ward: {err}");
    rclpy::check_rclpy_view(&json, &namespaces, 2.5, 5.0);
    let values = json["status_cohort_values"]["/patient_001"]
        .as_str()
        .unwrap();
    assert!(values.starts_with("{k_vna: 2."), "{values}");
}

#[test]
fn a_stalled_subscriber_of_one_patient_holds_up_no_other_patient() {
    let domain = 50;
    let report = std::env::temp_dir().join(format!("ward_stall_{}.json", std::process::id()));
    // RustDDS's reliable send window holds 8192 unacknowledged samples; at time_scale 200 a
    // patient beats about 240 times a second, so a stalled reader fills it within a minute.
    let mut ward = Running::start(
        domain,
        &[
            "--patients",
            "3",
            "--time-scale",
            "200",
            "--report",
            report.to_str().unwrap(),
        ],
    );
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/interop/ward_peer.py");
    let mut stalled = peer_on_domain(Command::new(python()).arg(script), domain)
        .args([&domain.to_string(), "5", "/patient_000", "--stall"])
        .spawn()
        .expect("start the stalling peer");
    let mut line = String::new();
    std::io::BufRead::read_line(
        &mut std::io::BufReader::new(stalled.stdout.as_mut().unwrap()),
        &mut line,
    )
    .unwrap();
    assert_eq!(line.trim(), "stalled", "{}", stderr_of(&mut stalled));
    // Once the window is full, /patient_000's beats are deferred, never waited for.
    assert!(
        ward.wait_for_within(
            "/patient_000/sh_cardio: heartbeat",
            Duration::from_secs(400)
        ),
        "patient 0's beats were never deferred: {:?}",
        ward.seen
    );
    // Meanwhile a healthy subscriber gets every beat of the other two patients.
    let mut healthy = peer_on_domain(Command::new(python()).arg(script), domain)
        .args([&domain.to_string(), "150", "/patient_001", "/patient_002"])
        .spawn()
        .expect("start the healthy peer");
    let status = wait_with_timeout(&mut healthy, Duration::from_secs(240), "the healthy peer");
    let mut out = String::new();
    std::io::Read::read_to_string(&mut healthy.stdout.take().unwrap(), &mut out).unwrap();
    let err = stderr_of(&mut healthy);
    let _ = stalled.kill();
    let _ = stalled.wait();
    let (ward_status, ward_err) = ward.finish();
    assert!(status.success(), "healthy peer: {err}");
    assert!(ward_status.success(), "the ward: {ward_err}");
    let json: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(json["complete"], true, "{json}");
    for ns in ["/patient_001", "/patient_002"] {
        let got = beats(&json, ns);
        assert!(got.len() >= 150, "{ns}: {}", got.len());
        assert!(
            got.windows(2).all(|w| w[1].0 == w[0].0 + 1),
            "{ns}: every beat in order"
        );
    }
    assert!(
        ward_err.contains("/patient_000/sh_cardio: heartbeat")
            && ward_err.contains("deferred: the reliable send window is full"),
        "{ward_err}"
    );
    assert!(
        !ward_err.contains("/patient_001/sh_cardio: heartbeat")
            && !ward_err.contains("/patient_002/sh_cardio: heartbeat"),
        "only the stalled patient's beats were held: {ward_err}"
    );
    // Only patient 0 can have lost beats (its deferred queue holds heartbeat_depth, 1000).
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    let patients = report["patients"].as_array().unwrap();
    for entry in &patients[1..] {
        assert_eq!(entry[1]["dropped_publications"], 0, "{entry}");
    }
}
