//! `sh_cardio cohort` refuses bad input before anything starts, naming the cause, and its
//! `--dry-run` plan is the same patient whatever the cohort's size. The refusals come before
//! any DDS participant exists; the test process is in a private network namespace all the same
//! (tests/sandbox), so a refusal that failed to happen could not reach the network.

#[path = "sandbox/mod.rs"]
mod sandbox;

use std::path::PathBuf;
use std::process::{Command, Output};

fn cohort(args: &[&str]) -> Output {
    sandbox::confine();
    Command::new(env!("CARGO_BIN_EXE_sh_cardio"))
        .arg("cohort")
        .args(args)
        .env("ROS_DOMAIN_ID", "225")
        .env("ROS_LOCALHOST_ONLY", "1")
        .output()
        .expect("run sh_cardio cohort")
}

fn ward_file() -> &'static str {
    concat!(env!("CARGO_MANIFEST_DIR"), "/config/ward.yaml")
}

fn file_with(dir: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
    let path = dir.path().join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn bad_cohorts_are_refused_with_the_cause_and_nothing_starts() {
    let dir = tempfile::tempdir().unwrap();
    let not_yaml = file_with(&dir, "not_yaml.yaml", "patients: [1, 2");
    let outside = file_with(
        &dir,
        "outside.yaml",
        "parameters:\n  theta_cna_s: {uniform: [-1, 2]}\n",
    );
    let unknown = file_with(&dir, "unknown.yaml", "parameters:\n  theta_cna: 1.0\n");
    let cross = file_with(&dir, "cross.yaml", "overrides:\n  2: {xi_cna_s: 5.0}\n");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["--patients".into(), "0".into()], "no patients"),
        (vec!["--patients".into(), "4..4".into()], "no patients"),
        (
            vec!["--patients".into(), "0..501".into()],
            "more than the 500",
        ),
        (
            vec!["--patients".into(), "ten".into()],
            "expected a count N",
        ),
        (
            vec!["--threads".into(), "0".into()],
            "'--threads <K>': 0 is outside the allowed range [1, 64]",
        ),
        (
            vec!["--prefix".into(), "9bad".into()],
            "namespace prefix `9bad`",
        ),
        (
            vec!["--cohort".into(), not_yaml.display().to_string()],
            "not YAML",
        ),
        (
            vec!["--cohort".into(), outside.display().to_string()],
            "theta_cna_s: uniform(-1, 2) lies outside the valid range 0 ..= 30",
        ),
        (
            vec!["--cohort".into(), unknown.display().to_string()],
            "parameters.theta_cna`: unknown model parameter",
        ),
        (
            vec![
                "--cohort".into(),
                cross.display().to_string(),
                "--patients".into(),
                "3".into(),
            ],
            "patient 2",
        ),
        (
            vec!["--cohort".into(), "/nonexistent/ward.yaml".into()],
            "/nonexistent/ward.yaml",
        ),
    ];
    for (args, expected) in cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = cohort(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        // 1: refused by the cohort's checks; 2: by the argument parser (a range it states).
        assert!(
            matches!(out.status.code(), Some(1 | 2)),
            "{args:?}: {:?} {stderr}",
            out.status
        );
        assert!(
            stderr.contains(expected),
            "{args:?}: expected `{expected}` in: {stderr}"
        );
        assert!(
            !stderr.contains("on domain"),
            "{args:?} started a node: {stderr}"
        );
    }
}

/// The plan's line for patient 7 (`/patient_007 (patient 7): seed ...; values`).
fn patient_7_line(args: &[&str]) -> String {
    let out = cohort(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .find(|l| l.starts_with("/patient_007 "))
        .unwrap_or_else(|| panic!("no patient 7 in {}", String::from_utf8_lossy(&out.stdout)))
        .to_string()
}

#[test]
fn the_dry_run_plans_patient_7_the_same_in_a_cohort_of_10_100_and_in_the_range_5_to_20() {
    let ten = patient_7_line(&["--cohort", ward_file(), "--patients", "10", "--dry-run"]);
    let hundred = patient_7_line(&["--cohort", ward_file(), "--patients", "100", "--dry-run"]);
    let part = patient_7_line(&["--cohort", ward_file(), "--patients", "5..20", "--dry-run"]);
    assert_eq!(ten, hundred);
    assert_eq!(ten, part);
    // Patient 7's override and its drawn values are listed with their sources.
    assert!(ten.contains("xi_cna_s = 1.0 (override)"), "{ten}");
    assert!(
        ten.contains("k_vna = ") && ten.contains("(uniform(1.8, 2.6))"),
        "{ten}"
    );
    let reseeded = patient_7_line(&[
        "--cohort",
        ward_file(),
        "--patients",
        "10",
        "--cohort-seed",
        "7",
        "--dry-run",
    ]);
    assert_ne!(ten, reseeded, "another cohort seed, other draws");
}
