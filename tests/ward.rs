//! The ward over real DDS: `sh_cardio cohort` runs several patients in one process, each a
//! ROS node in its own namespace; an Eclipse Cyclone DDS peer (tests/interop/ward_peer.py)
//! subscribes to every patient's `heartbeat` and calls one patient's `set_delays`. Every wait is
//! for a condition with a generous deadline; what is asserted is counts, order and exact values.
//! Everything in the test process's private network namespace, domains 222-225.

#[path = "node_support/process.rs"]
mod process;
#[path = "sandbox/mod.rs"]
mod sandbox;

use std::collections::BTreeMap;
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
            .args(["--duration-s", "300"]),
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
    let status = wait_with_timeout(&mut peer, Duration::from_secs(240), "the ward peer");
    let mut out = String::new();
    std::io::Read::read_to_string(&mut peer.stdout.take().unwrap(), &mut out).unwrap();
    let peer_err = stderr_of(&mut peer);
    signal(&ward, "INT");
    let ward_status =
        wait_with_timeout(&mut ward, Duration::from_secs(30), "the ward after SIGINT");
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
}

#[test]
fn a_patient_is_the_same_run_whatever_the_size_of_its_cohort() {
    let config = concat!(env!("CARGO_MANIFEST_DIR"), "/config/ward.yaml");
    let peer = ["30", "/patient_001"];
    let ward = |n: &'static str| {
        ward_and_peer(
            if n == "2" { 223 } else { 224 },
            &["--patients", n, "--cohort", config, "--time-scale", "20"],
            &peer,
        )
        .0
    };
    let small = ward("2");
    let large = ward("4");
    let (a, b) = (beats(&small, "/patient_001"), beats(&large, "/patient_001"));
    let common: BTreeMap<u64, u64> = a.iter().map(|b| (b.0, b.1)).collect();
    let mut compared = 0;
    for (index, rr_bits, _) in &b {
        if let Some(other) = common.get(index) {
            assert_eq!(
                other, rr_bits,
                "beat {index}: different RR in a cohort of 2 and of 4"
            );
            compared += 1;
        }
    }
    assert!(compared >= 25, "only {compared} beats in common");
}
