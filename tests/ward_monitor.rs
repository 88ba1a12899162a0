//! The ward monitor over real DDS: `sh_cardio hrv --patients` follows a cohort in one process,
//! one HRV node per patient's namespace and `/hrv_summary` for all of them. An Eclipse Cyclone
//! DDS peer (tests/interop/ward_monitor_peer.py) reads the summary and every patient's `hrv`;
//! in the first test it is the ward itself, publishing crafted heartbeats whose regimes are
//! known exactly, in the second a real `sh_cardio cohort` is.
//!
//! Every wait is for a condition with a generous deadline; what is asserted is counts, labels
//! and exact values. Everything in the test process's private network namespace, domains 45-46.

#[path = "node_support/process.rs"]
mod process;
#[path = "sandbox/mod.rs"]
mod sandbox;

use std::process::{Child, Command};
use std::time::Duration;

use process::{peer_on_domain, python, signal, spawn_sh_cardio, stderr_of, wait_with_timeout};
use serde_json::Value;

const PEER: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/interop/ward_monitor_peer.py"
);

/// Runs the monitor peer with `args` to its end; returns its JSON.
fn run_peer(domain: u16, args: &[&str]) -> Value {
    let mut peer = peer_on_domain(Command::new(python()).arg(PEER), domain)
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("start the monitor peer");
    let status = wait_with_timeout(&mut peer, Duration::from_secs(300), "the monitor peer");
    let mut out = String::new();
    std::io::Read::read_to_string(&mut peer.stdout.take().unwrap(), &mut out).unwrap();
    let err = stderr_of(&mut peer);
    assert!(status.success(), "peer failed: {err}");
    serde_json::from_str(out.trim()).unwrap_or_else(|e| panic!("peer JSON ({e}): {out}\n{err}"))
}

/// Stops `child` with SIGINT; returns its stderr. It must exit 0.
fn stop(mut child: Child, what: &str) -> String {
    signal(&child, "INT");
    let status = wait_with_timeout(&mut child, Duration::from_secs(30), what);
    let err = stderr_of(&mut child);
    assert!(status.success(), "{what} exit {status:?}: {err}");
    err
}

fn strings(v: &Value) -> Vec<String> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|s| s.as_str().unwrap().to_string())
        .collect()
}

fn counts(v: &Value) -> Vec<u64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|s| s.as_u64().unwrap())
        .collect()
}

#[test]
fn the_monitor_names_each_patients_regime_and_who_refuses_beats() {
    let domain = 45;
    let report = std::env::temp_dir().join(format!("ward_monitor_{}.json", std::process::id()));
    let monitor = spawn_sh_cardio(
        domain,
        "hrv",
        &[
            "--patients",
            "3",
            "--summary-period-s",
            "0.2",
            "--duration-s",
            "300",
            "--report",
            report.to_str().unwrap(),
        ],
    );
    let json = run_peer(domain, &["inject", &domain.to_string()]);
    let stderr = stop(monitor, "the ward monitor");
    assert_eq!(json["complete"], true, "{json}\nmonitor: {stderr}");
    let summary = &json["summary"];
    let namespaces = ["/patient_000", "/patient_001", "/patient_002"];
    assert_eq!(strings(&summary["patient_namespace"]), namespaces);
    assert_eq!(
        strings(&summary["patient_regime"]),
        ["regular", "periodic-2", "regular"],
        "{summary}"
    );
    assert_eq!(counts(&summary["patient_rr_distinct"]), [1, 2, 1]);
    assert_eq!(summary["patients"], 3);
    assert_eq!(summary["regular"], 2);
    assert_eq!(summary["periodic"], 1);
    assert_eq!(summary["irregular"], 0);
    assert_eq!(summary["awaiting"], 0);
    assert_eq!(summary["refusing"], 1);
    assert_eq!(counts(&summary["patient_beats_refused"]), [0, 0, 3]);
    assert_eq!(counts(&summary["patient_beats_missing"]), [0, 0, 0]);
    assert_eq!(counts(&summary["patient_source_restarts"]), [0, 0, 0]);
    for (k, ns) in namespaces.iter().enumerate() {
        let injected = &json["injected"][ns];
        assert_eq!(summary["patient_beats_received"][k], injected["sent"]);
        // Each patient's own `hrv`, in its namespace: exactly the updates its stream makes,
        // and the summary's figures are those of the last one.
        assert_eq!(
            json["hrv_count"][ns], injected["updates_due"],
            "{ns}: one hrv per update period"
        );
        let last = &json["hrv"][ns];
        assert_eq!(summary["patient_beats_used"][k], last["beats_used"], "{ns}");
        for (ours, theirs) in [
            ("patient_mean_hr_bpm", "mean_hr_bpm"),
            ("patient_sdnn_ms", "sdnn_ms"),
            ("patient_rmssd_ms", "rmssd_ms"),
        ] {
            assert_eq!(summary[ours][k], last[theirs], "{ns}: {ours}");
        }
        assert_eq!(last["beats_refused"], injected["refused"], "{ns}");
    }
    assert!(
        stderr.contains("ward: 3 patients: 2 regular, 1 periodic, 0 irregular, 0 awaiting; periodic-2: /patient_001; refusing beats: /patient_002 (3)"),
        "the headline in the log: {stderr}"
    );
    // The report at shutdown, per patient.
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(&report).expect("the report")).unwrap();
    let patients = report["patients"].as_array().expect("patients");
    assert_eq!(patients.len(), 3);
    for (k, entry) in patients.iter().enumerate() {
        assert_eq!(entry[0], namespaces[k]);
        assert_eq!(
            entry[1]["received"],
            json["injected"][namespaces[k]]["sent"]
        );
    }
    assert_eq!(patients[2][1]["refused"], 3);
    assert!(report["summaries_published"].as_u64().unwrap() >= 1);
}

#[test]
fn the_monitor_follows_a_real_cohort_and_finds_the_oscillating_patient() {
    let domain = 46;
    let cohort_file = concat!(env!("CARGO_MANIFEST_DIR"), "/config/ward.yaml");
    // Patients 0-3 of the default ward: 3 has θ_cNa = 3 s (the paper's oscillation); the others
    // settle into a constant heart period within 150 s of source time (patient 1, the slowest,
    // rings down until then: a 60-s window ending at 250 s is past it).
    let ward = spawn_sh_cardio(
        domain,
        "cohort",
        &[
            "--cohort",
            cohort_file,
            "--patients",
            "4",
            "--time-scale",
            "20",
            "--duration-s",
            "300",
        ],
    );
    let monitor = spawn_sh_cardio(
        domain,
        "hrv",
        &[
            "--cohort",
            cohort_file,
            "--patients",
            "4",
            "--summary-period-s",
            "0.2",
            "--duration-s",
            "300",
            "--ros-args",
            "-p",
            "window_s:=60.0",
        ],
    );
    let namespaces = [
        "/patient_000",
        "/patient_001",
        "/patient_002",
        "/patient_003",
    ];
    let mut args = vec!["listen".to_string(), domain.to_string(), "250".to_string()];
    args.extend(namespaces.iter().map(|s| s.to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let json = run_peer(domain, &args);
    let monitor_err = stop(monitor, "the ward monitor");
    let ward_err = stop(ward, "the ward");
    assert_eq!(
        json["complete"], true,
        "{json}\nmonitor: {monitor_err}\nward: {ward_err}"
    );
    let summary = &json["summary"];
    assert_eq!(strings(&summary["patient_namespace"]), namespaces);
    assert_eq!(
        strings(&summary["patient_regime"]),
        ["regular", "regular", "regular", "irregular"],
        "{summary}"
    );
    assert_eq!(
        (
            &summary["regular"],
            &summary["irregular"],
            &summary["refusing"]
        ),
        (&Value::from(3), &Value::from(1), &Value::from(0))
    );
    let sdnn: Vec<f64> = summary["patient_sdnn_ms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(
        sdnn[..3].iter().all(|&s| s < 5.0) && sdnn[3] > 50.0,
        "SDNN of the regular patients and of the oscillating one: {sdnn:?}"
    );
    for ns in namespaces {
        assert!(json["hrv_count"][ns].as_u64().unwrap() >= 1, "{ns}: no hrv");
    }
}
