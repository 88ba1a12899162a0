//! The batch subcommands end to end, through the built binary: files appear with the documented
//! columns, figures are real PNGs, bad input stops with a message naming what is wrong.

use std::path::Path;
use std::process::{Command, Output};

use sh_cardio::batch::reproduce::{CLAIMS, FIGURES, HEALTHY_FIGURE};

fn sh_cardio(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sh_cardio"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn ok(args: &[&str]) -> String {
    let out = sh_cardio(args);
    assert!(
        out.status.success(),
        "sh_cardio {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn refused(args: &[&str]) -> String {
    let out = sh_cardio(args);
    assert!(!out.status.success(), "sh_cardio {args:?} should fail");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn is_png(path: &Path) -> bool {
    std::fs::read(path).is_ok_and(|b| b.len() > 1000 && b.starts_with(b"\x89PNG\r\n\x1a\n"))
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

#[test]
fn simulate_writes_beats_after_the_transient_and_samples_at_the_rate() {
    let dir = tempfile::tempdir().unwrap();
    let (beats, samples) = (dir.path().join("b.csv"), dir.path().join("s.csv"));
    let stdout = ok(&[
        "simulate",
        "--duration-s",
        "80",
        "--transient-s",
        "30",
        "--xi-cna",
        "0.5",
        "--seed",
        "4",
        "--beats",
        p(&beats),
        "--samples",
        p(&samples),
        "--sample-rate-hz",
        "20",
    ]);
    assert!(
        stdout.contains("beats after the 30 s transient"),
        "{stdout}"
    );
    let text = std::fs::read_to_string(&beats).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "index,t_s,rr_interval_s,systolic_mmhg,diastolic_mmhg,contractility_mmhg,theta_cna_s,theta_vna_s,xi_cna_s,xi_vna_s,theta_cna_nominal_s,theta_vna_nominal_s"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|f| f.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() > 40 && rows.len() < 70, "{} beats", rows.len());
    assert!(rows.iter().all(|r| r[1] >= 30.0 && r.len() == 12));
    // Each row is one RR interval: effective θ = nominal θ + that interval's ξ, to the bit
    // (the columns are written in shortest round-trip form).
    assert!(
        rows.iter()
            .all(|r| r[6] == r[10] + r[8] && r[7] == r[11] + r[9]),
        "theta = nominal + xi"
    );
    assert!(
        rows.iter().all(|r| (1.15..=2.15).contains(&r[6])),
        "θ_cNa ± 0.5"
    );
    let samples_text = std::fs::read_to_string(&samples).unwrap();
    // 50 s at 20 Hz, both ends, plus the header
    assert_eq!(samples_text.lines().count(), 1 + 1001);
    assert!(samples_text.starts_with("t_s,pressure_mmhg,dp_dt_mmhg_per_s,nu_b,"));
}

#[test]
fn simulate_with_the_same_seed_is_reproducible_file_for_file() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, seed: &str| {
        let path = dir.path().join(name);
        ok(&[
            "simulate",
            "--duration-s",
            "60",
            "--transient-s",
            "10",
            "--xi-cna",
            "1",
            "--xi-vna",
            "1",
            "--noise-mode",
            "per-step",
            "--seed",
            seed,
            "--beats",
            p(&path),
        ]);
        std::fs::read(path).unwrap()
    };
    assert_eq!(run("a.csv", "11"), run("b.csv", "11"));
    assert_ne!(run("a.csv", "11"), run("c.csv", "12"));
}

#[test]
fn sweep_writes_rows_for_every_value_and_a_png() {
    let dir = tempfile::tempdir().unwrap();
    let (csv, png) = (dir.path().join("sw.csv"), dir.path().join("sw.png"));
    let stdout = ok(&[
        "sweep",
        "--param",
        "theta_cna_s",
        "--from",
        "1.0",
        "--to",
        "3.0",
        "--step",
        "1.0",
        "--duration-s",
        "60",
        "--transient-s",
        "20",
        "--points",
        "extrema",
        "--out",
        p(&csv),
        "--plot",
        p(&png),
    ]);
    assert!(stdout.contains("3 values"), "{stdout}");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("param_value,rr_interval_s\n"));
    let values: std::collections::BTreeSet<String> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().to_owned())
        .collect();
    assert_eq!(values.into_iter().collect::<Vec<_>>(), vec!["1", "2", "3"]);
    assert!(is_png(&png));
}

#[test]
fn histogram_reads_model_and_real_rr_files() {
    let dir = tempfile::tempdir().unwrap();
    let beats = dir.path().join("b.csv");
    ok(&[
        "simulate",
        "--duration-s",
        "200",
        "--transient-s",
        "20",
        "--xi-cna",
        "1",
        "--xi-vna",
        "1",
        "--beats",
        p(&beats),
    ]);
    let real = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/nsr2db/nsr001_rr_secs.txt");
    let png = dir.path().join("h.png");
    let stdout = ok(&[
        "histogram",
        "--beats",
        p(&beats),
        "--real-rr",
        p(&real),
        "--plot",
        p(&png),
        "--bins",
        "30",
    ]);
    assert!(
        stdout.contains("nsr001_rr_secs: 2") || stdout.contains("nsr001_rr_secs: 1"),
        "{stdout}"
    );
    assert!(is_png(&png));
    let err = refused(&["histogram", "--plot", p(&png)]);
    assert!(err.contains("nothing to plot"), "{err}");
}

#[test]
fn reproduce_writes_the_report_and_every_figure_even_at_toy_sizes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rep");
    let real = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/nsr2db/nsr002_rr_secs.txt");
    ok(&[
        "reproduce",
        "--out",
        p(&out),
        "--preset",
        "figure-fit",
        "--preset",
        "printed",
        "--sweep-step-s",
        "2",
        "--duration-s",
        "60",
        "--transient-s",
        "20",
        "--histogram-duration-s",
        "80",
        "--real-rr",
        p(&real),
    ]);
    let report = std::fs::read_to_string(out.join("REPRODUCTION.md")).unwrap();
    assert!(
        report.contains("| claim | criterion | figure-fit |"),
        "{report}"
    );
    let verdicts =
        report.matches("**holds**").count() + report.matches("**does not hold**").count();
    assert!(verdicts >= 15);
    assert_eq!(
        verdicts,
        2 * CLAIMS.len(),
        "one verdict per claim and preset"
    );
    for preset in ["figure-fit", "printed"] {
        for fig in &FIGURES {
            assert!(
                is_png(&out.join(preset).join(fig.file)),
                "{preset}/{}",
                fig.file
            );
        }
    }
    assert!(is_png(&out.join(HEALTHY_FIGURE)));
}

#[test]
fn bench_prints_speed_figures() {
    let stdout = ok(&["bench", "--skip-sweep", "--duration-s", "20"]);
    assert_eq!(
        stdout.matches("simulated s per CPU s").count(),
        4,
        "{stdout}"
    );
}

#[test]
fn bad_configuration_stops_with_file_key_and_reason() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("bad.yaml");
    std::fs::write(&cfg, "model:\n  theta_cna_s: 3.0\n  tau_v0: 2.0\n").unwrap();
    let beats = dir.path().join("b.csv");
    let err = refused(&["simulate", "--config", p(&cfg), "--beats", p(&beats)]);
    assert!(
        err.contains("bad.yaml: key `model.tau_v0`: unknown key") && err.contains("model.tau_v0_s"),
        "{err}"
    );
    assert!(!beats.exists(), "nothing written on refusal");
    let err = refused(&["simulate", "--beats", p(&beats), "--theta-cna", "-1"]);
    assert!(
        err.contains("invalid value '-1' for '--theta-cna <S>'") && err.contains("[0, 30] s"),
        "{err}"
    );
    let err = refused(&["simulate", "--beats", p(&beats), "--set", "theta_cna_s=-1"]);
    assert!(err.contains("theta_cna_s = -1 is out of range"), "{err}");
    let err = refused(&["simulate", "--beats", p(&beats), "--xi-cna", "2"]);
    assert!(
        err.contains("--xi-cna: key `model.xi_cna_s`: xi_cna_s = 2 s exceeds"),
        "blamed on the flag typed: {err}"
    );
    let err = refused(&[
        "simulate",
        "--beats",
        p(&beats),
        "--noise-mode",
        "sometimes",
    ]);
    assert!(err.contains("unknown noise mode `sometimes`"), "{err}");
}
