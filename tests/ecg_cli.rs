//! `sh_cardio simulate --ecg/--wfdb/--edf` from the command line: bad settings refused with
//! name, value and range before anything is written; a WFDB record or EDF+ file never written
//! over an existing one (the old bytes stay, nothing else is left); the same seed giving the
//! same bytes; and the ECG a function of the model's beats alone, whatever the step its
//! synthesiser is driven at.

use std::path::Path;
use std::process::{Command, Output};

use sh_cardio::ecg::{EcgBeat, EcgConfig, EcgSynthesiser, Respiration};

fn simulate(dir: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sh_cardio"))
        .current_dir(dir)
        .args(["simulate", "--duration-s", "130", "--transient-s", "100"])
        .args(["--beats", "beats.csv"])
        .args(extra)
        .output()
        .unwrap()
}

fn names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    names
}

#[test]
fn bad_ecg_settings_are_refused_with_name_value_and_range_and_nothing_is_written() {
    let cases: [(&[&str], &str); 4] = [
        // Refused by the argument parser, which names the flag, the value and the range (the
        // synthesiser's own check says the same of a config that bypasses the flags).
        (
            &["--ecg-rate-hz", "100"],
            "'--ecg-rate-hz <R>': 100 Hz is outside the allowed range [125, 1000] Hz",
        ),
        (
            &["--ecg-rate-hz", "1500"],
            "'--ecg-rate-hz <R>': 1500 Hz is outside the allowed range [125, 1000] Hz",
        ),
        (
            &["--ecg-noise-mv=-0.2"],
            "'--ecg-noise-mv <MV>': -0.2 mV is outside the allowed range [0, 5] mV",
        ),
        (&["--ecg-noise-mv", "NaN"], "'--ecg-noise-mv <MV>'"),
    ];
    for (args, message) in cases {
        let dir = tempfile::tempdir().unwrap();
        let mut all = vec!["--ecg", "ecg.csv", "--wfdb", "rec"];
        all.extend_from_slice(args);
        let out = simulate(dir.path(), &all);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} was accepted");
        assert!(stderr.contains(message), "{args:?}: {stderr}");
        assert!(
            names(dir.path()).is_empty(),
            "{args:?}: {:?}",
            names(dir.path())
        );
    }
    // the ECG rate must suit the record's frame rate
    let dir = tempfile::tempdir().unwrap();
    let out = simulate(dir.path(), &["--wfdb", "rec", "--ecg-rate-hz", "300"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("ECG at 300 Hz is not a whole multiple of the frame rate 125 Hz"),
        "{stderr}"
    );
}

#[test]
fn a_wfdb_record_that_exists_is_refused_by_name_and_its_bytes_are_untouched() {
    for existing in ["rec.hea", "rec.dat", "rec.atr", "run.edf"] {
        let dir = tempfile::tempdir().unwrap();
        let old = b"an earlier record's file\n";
        std::fs::write(dir.path().join(existing), old).unwrap();
        let out = simulate(dir.path(), &["--wfdb", "rec", "--edf", "run.edf"]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success());
        assert!(
            stderr.contains(&format!("{existing} exists")) && stderr.contains("never overwritten"),
            "{stderr}"
        );
        assert_eq!(std::fs::read(dir.path().join(existing)).unwrap(), old);
        assert_eq!(names(dir.path()), [existing], "nothing else was left");
    }
}

#[test]
fn the_same_seed_gives_the_same_bytes_and_another_seed_other_noise() {
    let run = |seed: &str| {
        let dir = tempfile::tempdir().unwrap();
        let out = simulate(
            dir.path(),
            &[
                "--ecg",
                "ecg.csv",
                "--wfdb",
                "rec",
                "--edf",
                "run.edf",
                "--ecg-noise-mv",
                "0.05",
                "--ecg-wander-mv",
                "0.05",
                "--ecg-mains-mv",
                "0.01",
                "--ecg-seed",
                seed,
                "--set",
                "xi_cna_s=1",
                "--set",
                "xi_vna_s=1",
            ],
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        ["ecg.csv", "rec.hea", "rec.dat", "rec.atr", "run.edf"]
            .map(|f| std::fs::read(dir.path().join(f)).unwrap())
    };
    let (a, b, c) = (run("5"), run("5"), run("6"));
    assert_eq!(a, b);
    assert_ne!(a[4], c[4], "the EDF+ file's ECG follows the ECG seed too");
    assert_eq!(
        a[4][..256 * 3],
        c[4][..256 * 3],
        "its header does not (the run seed names the patient)"
    );
    assert!(a[0].len() > 14_000 * 20);
    assert_ne!(a[0], c[0], "the noise follows the ECG seed");
    assert_eq!(
        a[3], c[3],
        "and only the noise: the annotations are the model's"
    );
}

/// `(t_s, ecg_mv, r_peak_beat)` rows of an ECG CSV.
fn ecg_rows(path: &Path) -> Vec<(f64, f64, Option<u64>)> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            (
                c[0].parse().unwrap(),
                c[1].parse().unwrap(),
                c[2].parse().ok(),
            )
        })
        .collect()
}

#[test]
fn the_ecg_is_a_function_of_the_beats_whatever_step_drives_the_synthesiser() {
    let dir = tempfile::tempdir().unwrap();
    let out = simulate(
        dir.path(),
        &[
            "--ecg",
            "ecg.csv",
            "--ecg-rate-hz",
            "360",
            "--set",
            "theta_cna_s=3",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows = ecg_rows(&dir.path().join("ecg.csv"));
    // beats.csv: index,t_s,rr_interval_s,... (shortest round-trip numbers: the same f64s)
    let beats: Vec<EcgBeat> = std::fs::read_to_string(dir.path().join("beats.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            EcgBeat {
                index: c[0].parse().unwrap(),
                t_s: c[1].parse().unwrap(),
                rr_interval_s: c[2].parse().unwrap(),
            }
        })
        .collect();
    let config = EcgConfig {
        sample_rate_hz: 360.0,
        ..EcgConfig::default()
    };
    let mut synth = EcgSynthesiser::new(config, 1, Respiration::off()).unwrap();
    let step_s = 0.000_37;
    let mut next = beats.iter().peekable();
    let mut mine = Vec::new();
    for k in 1..=(130.0 / step_s) as u64 {
        let now = k as f64 * step_s;
        while let Some(b) = next.next_if(|b| b.t_s <= now) {
            synth.push_beat(*b).unwrap();
        }
        mine.extend(synth.ready(now).filter(|s| s.t_s >= 100.0));
    }
    mine.extend(synth.ready(130.0).filter(|s| s.t_s >= 100.0));
    // beats before the transient are not in beats.csv: compare from 2 s on, where none of
    // their waves reach
    let from = rows.iter().position(|r| r.0 >= 102.0).unwrap();
    assert!(rows.len() - from > 9_000);
    for (row, sample) in rows[from..].iter().zip(&mine[from..]) {
        assert_eq!(
            (row.0, row.1, row.2),
            (sample.t_s, sample.ecg_mv, sample.r_peak_beat)
        );
    }
    assert_eq!(mine.len(), rows.len());
}
