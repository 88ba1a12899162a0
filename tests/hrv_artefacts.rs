//! Artefact detection and correction against NeuroKit2 0.3.0 (`signal_fixpeaks(method="kubios")`,
//! run by tests/interop/nk2_fixpeaks.py): on every committed NSR subject, as recorded and with
//! ectopic, missed and extra beats injected at known positions, the same beats are flagged per
//! class, every intermediate series is bit-identical, and the corrected series is NeuroKit2's.

#[path = "alloc_support/mod.rs"]
mod alloc_support;
#[path = "sandbox/mod.rs"]
mod sandbox;

use std::path::PathBuf;

use alloc_support::allocations_of;
use serde_json::{json, Value};
use sh_cardio::hrv::artefacts::{self, ArtefactConfig, BeatClass};
use sh_cardio::hrv::window::{Beat, BeatWindow, Push, WindowConfig};
use sh_cardio::hrv::RrSeries;

/// Corrected intervals may differ from NeuroKit2's by the rounding of an untouched beat onto
/// NeuroKit2's 1-ms grid at each end (≤ 0.5 ms each; our untouched beats keep their exact
/// times), plus float noise.
const RR_TOLERANCE_MS: f64 = 1.0 + 1e-9;

/// Every this many beats an artefact is injected, cycling ectopic, missed, extra.
const INJECT_EVERY: usize = 500;

/// Short windows checked besides whole files: the live node's default span [s], starting
/// this far apart in each injected subject [s].
const WINDOW_S: f64 = 300.0;
const WINDOW_STARTS_S: [f64; 3] = [1000.0, 6000.0, 12000.0];

/// The beats of `s` whose onset lies in `[from_s, from_s + WINDOW_S)`.
fn window_of(s: &RrSeries, from_s: f64) -> RrSeries {
    let keep = |t: &f64| (from_s..from_s + WINDOW_S).contains(t);
    let idx: Vec<usize> = (0..s.time_s.len())
        .filter(|&i| keep(&s.time_s[i]))
        .collect();
    RrSeries {
        time_s: idx.iter().map(|&i| s.time_s[i]).collect(),
        rr_ms: idx.iter().map(|&i| s.rr_ms[i]).collect(),
    }
}

/// A committed NSR subject: beat onsets (the offset plus the running sum) and intervals.
fn subject(path: &PathBuf) -> RrSeries {
    let text = std::fs::read_to_string(path).unwrap();
    let mut values = text.lines().map(|l| l.trim().parse::<f64>().unwrap());
    let mut t_s = values.next().unwrap();
    let mut s = RrSeries::default();
    for rr_s in values {
        t_s += rr_s;
        s.time_s.push(t_s);
        s.rr_ms.push(rr_s * 1000.0);
    }
    s
}

fn subjects() -> Vec<(String, RrSeries)> {
    let dir = sandbox::repo().join("data/nsr2db");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "txt"))
        .collect();
    paths.sort();
    assert_eq!(paths.len(), 5, "the committed NSR subjects");
    let name = |p: &PathBuf| p.file_stem().unwrap().to_string_lossy().into_owned();
    paths.iter().map(|p| (name(p), subject(p))).collect()
}

/// What was injected where (index of the affected beat in the injected series).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Injected {
    /// Beat k early by 30 % of its interval, the next interval longer by as much.
    Ectopic,
    /// Beat k removed: its interval merged into the next.
    Missed,
    /// An extra beat inserted 40 % into interval k.
    Extra,
}

/// The series with artefacts every [`INJECT_EVERY`] beats; times stay the running sum, so the
/// series stays gap-free. Returns the positions (beat index in the new series).
fn inject(s: &RrSeries) -> (RrSeries, Vec<(usize, Injected)>) {
    let kinds = [Injected::Ectopic, Injected::Missed, Injected::Extra];
    let mut rr = Vec::with_capacity(s.rr_ms.len() + 64);
    let mut at = Vec::new();
    let mut i = 0;
    let mut next_kind = 0;
    while i < s.rr_ms.len() {
        let due = i > 0 && i % INJECT_EVERY == 0 && i + 2 < s.rr_ms.len();
        if !due {
            rr.push(s.rr_ms[i]);
            i += 1;
            continue;
        }
        let kind = kinds[next_kind % 3];
        next_kind += 1;
        at.push((rr.len(), kind));
        match kind {
            Injected::Ectopic => {
                let d = 0.3 * s.rr_ms[i];
                rr.extend([s.rr_ms[i] - d, s.rr_ms[i + 1] + d]);
                i += 2;
            }
            Injected::Missed => {
                rr.push(s.rr_ms[i] + s.rr_ms[i + 1]);
                i += 2;
            }
            Injected::Extra => {
                rr.extend([0.4 * s.rr_ms[i], 0.6 * s.rr_ms[i]]);
                i += 1;
            }
        }
    }
    let mut t_s = s.time_s[0] - s.rr_ms[0] / 1000.0;
    let time_s = rr
        .iter()
        .map(|r| {
            t_s += r / 1000.0;
            t_s
        })
        .collect();
    (RrSeries { time_s, rr_ms: rr }, at)
}

/// NeuroKit2's index lists (peak index = beat + 1, 0 = leading peak) of one pass.
fn nk2_lists(a: &artefacts::Artefacts) -> Value {
    let mut lists = json!({"ectopic": [], "missed": [], "extra": [], "longshort": []});
    let mut push = |class: BeatClass, k: usize| {
        let key = match class {
            BeatClass::Normal => return,
            BeatClass::Ectopic => "ectopic",
            BeatClass::Missed => "missed",
            BeatClass::Extra => "extra",
            BeatClass::Long | BeatClass::Short => "longshort",
        };
        lists[key].as_array_mut().unwrap().push(k.into());
    };
    for &(_, class) in &a.leading {
        push(class, 0);
    }
    for (i, &class) in a.classes.iter().enumerate() {
        push(class, i + 1);
    }
    lists
}

fn run_reference(cases: &[(String, RrSeries)]) -> Vec<Value> {
    let dir = tempfile::tempdir().unwrap();
    let spec = json!({
        "sampling_rate": 1000,
        "cases": cases.iter().map(|(name, s)| json!({
            "name": name, "rr_ms": s.rr_ms, "time_s": s.time_s,
        })).collect::<Vec<_>>(),
    });
    let (input, output) = (dir.path().join("cases.json"), dir.path().join("out.json"));
    std::fs::write(&input, spec.to_string()).unwrap();
    let script = sandbox::repo().join("tests/interop/nk2_fixpeaks.py");
    let out = sandbox::python_env()
        .command()
        .arg(&script)
        .arg(&input)
        .arg(&output)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "nk2_fixpeaks.py failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let result: Value = serde_json::from_str(&std::fs::read_to_string(&output).unwrap()).unwrap();
    assert_eq!(result["neurokit2"], "0.3.0");
    result["cases"].as_array().unwrap().clone()
}

/// Compares one subspace series bit for bit (the script sends IEEE bit patterns; any NaN
/// matches any NaN).
fn assert_same_series(case: &str, what: &str, ours: &[f64], theirs: &Value) {
    let theirs = theirs.as_array().unwrap();
    assert_eq!(ours.len(), theirs.len(), "{case}: {what} length");
    for (i, (a, b)) in ours.iter().zip(theirs).enumerate() {
        let b = f64::from_bits(b.as_u64().unwrap());
        let same = a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
        assert!(same, "{case}: {what}[{i}] = {a:e}, NeuroKit2 {b:e}");
    }
}

/// The corrected series against NeuroKit2's corrected peaks: the same beats at the same
/// samples, intervals within [`RR_TOLERANCE_MS`]. Returns the largest interval difference.
fn assert_same_correction(case: &str, ours: &RrSeries, clean: &Value) -> f64 {
    let clean: Vec<i64> = clean
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_i64().unwrap())
        .collect();
    assert_eq!(
        ours.time_s.len(),
        clean.len() - 1,
        "{case}: corrected beats"
    );
    let mut worst: f64 = 0.0;
    for (i, (&t, &rr)) in ours.time_s.iter().zip(&ours.rr_ms).enumerate() {
        let sample = (t * 1000.0).round_ties_even() as i64;
        assert_eq!(sample, clean[i + 1], "{case}: corrected beat {i} at {t} s");
        let theirs_ms = (clean[i + 1] - clean[i]) as f64;
        worst = worst.max((rr - theirs_ms).abs());
    }
    assert!(worst <= RR_TOLERANCE_MS, "{case}: RR differs by {worst} ms");
    worst
}

#[test]
fn nsr_subjects_raw_and_with_injected_artefacts_match_neurokit2() {
    let mut cases = Vec::new();
    let mut injections = Vec::new();
    let mut windows = Vec::new();
    for (name, s) in subjects() {
        let (bad, at) = inject(&s);
        for from_s in WINDOW_STARTS_S {
            windows.push((
                format!("{name}/injected/{from_s}s+300s"),
                window_of(&bad, from_s),
            ));
        }
        cases.push((format!("{name}/raw"), s));
        cases.push((format!("{name}/injected"), bad));
        injections.push(at);
    }
    let whole_files = cases.len();
    cases.extend(windows);
    let reference = run_reference(&cases);
    let mut worst_rr_ms: f64 = 0.0;
    let mut flagged_total = 0;
    for ((name, series), nk2) in cases.iter().zip(&reference) {
        let (worst, flagged) = assert_case_matches(name, series, nk2);
        worst_rr_ms = worst_rr_ms.max(worst);
        flagged_total += flagged;
    }
    // The injected artefacts are found (the comparison above would also pass if neither
    // toolbox flagged anything).
    let injected = cases[..whole_files].iter().skip(1).step_by(2);
    for ((name, series), at) in injected.zip(&injections) {
        assert_injections_found(name, series, at);
    }
    assert!(flagged_total > 0);
    eprintln!("largest corrected-RR difference to NeuroKit2: {worst_rr_ms:.6} ms");
}

/// One series against NeuroKit2's results: the first pass bit for bit and flag for flag, the
/// iterated correction peak for peak. Returns the largest RR difference and the flag count.
fn assert_case_matches(name: &str, series: &RrSeries, nk2: &Value) -> (f64, usize) {
    assert_eq!(nk2["name"], name);
    let sub = artefacts::subspaces(&series.rr_ms, &ArtefactConfig::default()).unwrap();
    for (what, ours) in [
        ("rr", &sub.rr_s),
        ("drrs", &sub.drrs),
        ("mrrs", &sub.mrrs),
        ("s12", &sub.s12),
        ("s22", &sub.s22),
    ] {
        assert_same_series(name, what, ours, &nk2["subspaces"][what]);
    }
    let first = artefacts::detect(&series.rr_ms).unwrap();
    assert_eq!(nk2_lists(&first), nk2["first"], "{name}: first-pass flags");
    // Iterated correction: NeuroKit2's peaks, and its last pass's flags (counts).
    let fixed = artefacts::correct(series).unwrap();
    let worst = assert_same_correction(name, &fixed.series, &nk2["clean"]);
    let c = first.counts();
    eprintln!(
        "{name}: {} beats; first pass ectopic {} long {} short {} missed {} extra {}; \
         {} passes, {} corrections, {} beats out",
        series.rr_ms.len(),
        c.ectopic,
        c.long,
        c.short,
        c.missed,
        c.extra,
        fixed.passes.len(),
        fixed.corrected,
        fixed.series.rr_ms.len()
    );
    let last = fixed.passes.last().unwrap();
    let len = |k: &str| nk2["last"][k].as_array().unwrap().len();
    assert_eq!(last.ectopic, len("ectopic"), "{name}: last pass ectopic");
    assert_eq!(last.missed, len("missed"), "{name}: last pass missed");
    assert_eq!(last.extra, len("extra"), "{name}: last pass extra");
    let long_short = last.long + last.short;
    assert_eq!(long_short, len("longshort"), "{name}: last pass long/short");
    (worst, c.total())
}

/// At least 90 % of the injected artefacts carry the injected class; the others are listed.
fn assert_injections_found(name: &str, series: &RrSeries, at: &[(usize, Injected)]) {
    let first = artefacts::detect(&series.rr_ms).unwrap();
    let (found, missed): (Vec<_>, Vec<_>) = at
        .iter()
        .partition(|(k, kind)| expected_flag(&first.classes, *k, *kind));
    eprintln!(
        "{name}: {} of {} injected artefacts flagged as injected",
        found.len(),
        at.len()
    );
    for (k, kind) in missed {
        eprintln!("  {kind:?} at {k}: {:?}", &first.classes[k - 2..k + 3]);
    }
    assert!(
        found.len() * 10 >= at.len() * 9,
        "{name}: only {} of {} injected artefacts flagged as injected",
        found.len(),
        at.len()
    );
}

/// An injected artefact is found if its beat (or, for an ectopic beat, the compensating next
/// one) carries the class the injection makes.
fn expected_flag(classes: &[BeatClass], k: usize, kind: Injected) -> bool {
    match kind {
        Injected::Ectopic => classes[k..=k + 1].contains(&BeatClass::Ectopic),
        Injected::Missed => classes[k] == BeatClass::Missed,
        Injected::Extra => classes[k] == BeatClass::Extra,
    }
}

/// A burst like a replay at time_scale 100: tens of thousands of beats, some lost, some
/// refused, pushed into a warm window: no allocation at all, the series buffers reused.
#[test]
fn a_warm_beat_window_allocates_nothing_per_beat() {
    let mut w = BeatWindow::new(WindowConfig::default()).unwrap();
    let beat = |i: u64| Beat {
        beat_index: i,
        time_s: (i + 1) as f64 * 0.5,
        rr_s: 0.5,
    };
    for i in 0..2000 {
        w.push(beat(i));
    }
    let mut series = RrSeries::default();
    w.fill_series(&mut series);
    assert_eq!(w.len(), 600);
    let mut accepted = 0;
    let n = allocations_of(|| {
        for i in 2000..60_000u64 {
            if i % 1000 == 7 {
                continue; // lost
            }
            let b = if i % 997 == 0 {
                Beat {
                    rr_s: f64::NAN,
                    ..beat(i)
                }
            } else {
                beat(i)
            };
            if matches!(w.push(b), Push::Accepted { .. }) {
                accepted += 1;
            }
            if i % 10 == 0 {
                w.fill_series(&mut series);
            }
        }
    });
    assert_eq!(n, 0, "allocations during 58,000 pushes");
    assert_eq!(accepted, 58_000 - 58 - 58);
    assert_eq!(w.counts().missing, 58);
    assert!(w.summary().unwrap().segments > 1);
}
