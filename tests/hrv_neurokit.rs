//! The `neurokit2` method against NeuroKit2 0.3.0 itself (tests/interop/nk2_reference.py, run in
//! the tests' pinned venv), window by window: consecutive 300-s windows of every committed NSR
//! subject (data/nsr2db) and of model output in its regular, oscillating and stochastic regimes.
//! The tolerances are named constants; docs/HRV.md "Validation" lists the measured differences,
//! which this test prints (`cargo test --release --test hrv_neurokit -- --nocapture`).

#[path = "sandbox/mod.rs"]
mod sandbox;

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;
use std::process::Stdio;
use std::sync::OnceLock;

use serde_json::{json, Value};
use sh_cardio::batch::run::{run, RunSpec};
use sh_cardio::hrv::{analyse, HrvMetrics, Method, Metric, RrSeries};
use sh_cardio::model::{Params, Preset};

/// Issue 10: time-domain and Poincaré measures within 0.1 %.
const TIME_DOMAIN_REL: f64 = 1e-3;
/// Issue 10: DFA α1 within 1 %.
const DFA_ALPHA1_REL: f64 = 1e-2;
/// Issue 10: LF, HF and LF/HF within 2 %.
const LF_HF_REL: f64 = 2e-2;
/// The other spectral measures (VLF, total, n.u., peaks): the same spline, PSD and bins as
/// NeuroKit2, so the differences are rounding (measured at most 4e-13, docs/HRV.md); 1e-6
/// leaves room for another FFT's or LAPACK's rounding and still catches any change of method
/// (one Welch bin more or less moves these by percents).
const OTHER_SPECTRAL_REL: f64 = 1e-6;
/// Sample entropy and DFA α2: the same template counts and fits as NeuroKit2 (measured at
/// most 5e-15); a single template match more or less moves SampEn by ~1e-3.
const SAMPEN_ALPHA2_REL: f64 = 1e-6;
/// Below this a value is zero for the comparison (relative differences of two roundings of
/// zero mean nothing): regular-regime RR varies by less than a microsecond.
const ABS_FLOOR: f64 = 1e-9;

/// Window length [s] (the Task Force short-term length, the node's default).
const WINDOW_S: f64 = 300.0;
/// Windows taken from each NSR subject and each model regime (runtime stays modest).
const WINDOWS_PER_SERIES: usize = 3;
/// NSR intervals kept, as src/batch/histogram's reader keeps them [s].
const NSR_RR_RANGE_S: std::ops::RangeInclusive<f64> = 0.3..=2.0;
/// The model's transient before beats are used [s].
const TRANSIENT_S: f64 = 500.0;

/// Every metric of the panel, by name (the one table the CSV, the message and the docs use).
fn metrics() -> impl Iterator<Item = &'static str> {
    sh_cardio::hrv::metrics::FIELDS.iter().map(|f| f.name)
}

fn metric(m: &HrvMetrics, name: &str) -> Metric {
    match name {
        "mean_rr_ms" => m.mean_rr_ms,
        "sdnn_ms" => m.sdnn_ms,
        "rmssd_ms" => m.rmssd_ms,
        "sdsd_ms" => m.sdsd_ms,
        "pnn50_percent" => m.pnn50_percent,
        "pnn20_percent" => m.pnn20_percent,
        "mean_hr_bpm" => m.mean_hr_bpm,
        "sd_hr_bpm" => m.sd_hr_bpm,
        "vlf_power_ms2" => m.vlf_power_ms2,
        "lf_power_ms2" => m.lf_power_ms2,
        "hf_power_ms2" => m.hf_power_ms2,
        "total_power_ms2" => m.total_power_ms2,
        "lf_hf_ratio" => m.lf_hf_ratio,
        "lf_nu" => m.lf_nu,
        "hf_nu" => m.hf_nu,
        "lf_peak_hz" => m.lf_peak_hz,
        "hf_peak_hz" => m.hf_peak_hz,
        "sd1_ms" => m.sd1_ms,
        "sd2_ms" => m.sd2_ms,
        "sd1_sd2_ratio" => m.sd1_sd2_ratio,
        "dfa_alpha1" => m.dfa_alpha1,
        "dfa_alpha2" => m.dfa_alpha2,
        "sample_entropy" => m.sample_entropy,
        other => panic!("no metric {other}"),
    }
}

/// The tolerance each measure is held to.
fn tolerance(name: &str) -> f64 {
    match name {
        "lf_power_ms2" | "hf_power_ms2" | "lf_hf_ratio" => LF_HF_REL,
        "dfa_alpha1" => DFA_ALPHA1_REL,
        "dfa_alpha2" | "sample_entropy" => SAMPEN_ALPHA2_REL,
        "vlf_power_ms2" | "total_power_ms2" | "lf_nu" | "hf_nu" | "lf_peak_hz" | "hf_peak_hz" => {
            OTHER_SPECTRAL_REL
        }
        _ => TIME_DOMAIN_REL,
    }
}

/// One analysed window.
struct Window {
    set: String,
    series: RrSeries,
}

/// An NSR file as beats: onsets accumulate every interval (dropped ones too, so a dropped beat
/// leaves a gap), intervals outside [`NSR_RR_RANGE_S`] are dropped.
fn nsr_beats(path: &Path) -> RrSeries {
    let text = std::fs::read_to_string(path).unwrap();
    let mut values = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| l.parse::<f64>().unwrap());
    let mut t_s = values.next().unwrap();
    let (mut time_s, mut rr_ms) = (Vec::new(), Vec::new());
    for rr_s in values {
        t_s += rr_s;
        if NSR_RR_RANGE_S.contains(&rr_s) {
            time_s.push(t_s);
            rr_ms.push(rr_s * 1000.0);
        }
    }
    RrSeries::from_beats(time_s, rr_ms).unwrap()
}

/// Model beats after the transient, enough for [`WINDOWS_PER_SERIES`] windows.
fn model_beats(params: Params, seed: u64) -> RrSeries {
    let spec = RunSpec {
        params,
        seed,
        duration_s: TRANSIENT_S + WINDOW_S * WINDOWS_PER_SERIES as f64 + 10.0,
        transient_s: TRANSIENT_S,
        sample_rate_hz: None,
    };
    let out = run(&spec, &mut |_| {}).unwrap();
    RrSeries::from_beats(
        out.beats.iter().map(|b| b.t_s).collect(),
        out.beats.iter().map(|b| b.rr_interval_s * 1000.0).collect(),
    )
    .unwrap()
}

/// Consecutive [`WINDOW_S`] windows `[t₀ + k·W, t₀ + (k+1)·W)`.
fn windows(set: &str, beats: &RrSeries) -> Vec<Window> {
    let t0 = beats.time_s[0];
    (0..WINDOWS_PER_SERIES)
        .map(|k| {
            let (lo, hi) = (t0 + k as f64 * WINDOW_S, t0 + (k + 1) as f64 * WINDOW_S);
            let keep: Vec<usize> = (0..beats.len())
                .filter(|&i| beats.time_s[i] >= lo && beats.time_s[i] < hi)
                .collect();
            Window {
                set: set.to_string(),
                series: RrSeries::from_beats(
                    keep.iter().map(|&i| beats.time_s[i]).collect(),
                    keep.iter().map(|&i| beats.rr_ms[i]).collect(),
                )
                .unwrap(),
            }
        })
        .collect()
}

fn all_windows() -> Vec<Window> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/nsr2db");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "txt"))
        .collect();
    files.sort();
    assert!(files.len() >= 5, "NSR subjects: {files:?}");
    let mut out = Vec::new();
    for f in &files {
        let name = f.file_name().unwrap().to_string_lossy();
        out.extend(windows(&name[..6], &nsr_beats(f)));
    }
    let regimes = [
        ("model regular", Params::preset(Preset::Printed)),
        (
            "model oscillating",
            Params {
                theta_cna_s: 3.0,
                ..Params::default()
            },
        ),
        (
            "model stochastic",
            Params {
                xi_cna_s: 1.0,
                xi_vna_s: 1.0,
                ..Params::default()
            },
        ),
    ];
    for (set, params) in regimes {
        out.extend(windows(set, &model_beats(params, 1)));
    }
    out
}

/// NeuroKit2's values for every window, one reference-script run.
fn neurokit2(windows: &[Window]) -> Vec<BTreeMap<String, Option<f64>>> {
    let request = json!({
        "windows": windows.iter().map(|w| json!({
            "rri_ms": w.series.rr_ms, "time_s": w.series.time_s
        })).collect::<Vec<_>>()
    });
    let script = sandbox::repo().join("tests/interop/nk2_reference.py");
    let mut child = sandbox::python_env()
        .command()
        .arg(&script)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(request.to_string().as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "nk2_reference.py failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let values: Vec<BTreeMap<String, Value>> = serde_json::from_slice(&out.stdout).unwrap();
    values
        .into_iter()
        .map(|w| w.into_iter().map(|(k, v)| (k, v.as_f64())).collect())
        .collect()
}

/// How one measure compares on one data set.
#[derive(Default)]
struct Agreement {
    /// Relative differences of the windows both computed.
    relative: Vec<f64>,
    /// Windows where one side has a value and the other not: (window, ours, theirs).
    mismatched: Vec<String>,
}

/// Everything the tests look at, computed once.
struct Comparison {
    /// (measure, data set) → agreement.
    by_set: BTreeMap<(String, String), Agreement>,
    /// NeuroKit2's default (normalised) LF/HF against its ms² LF/HF, relative, every window.
    normalised_ratio_rel: Vec<f64>,
    /// task_force against neurokit2 presets, relative, for LF, HF, LF/HF.
    preset_spread: BTreeMap<&'static str, Vec<f64>>,
}

fn relative(ours: f64, theirs: f64) -> f64 {
    if ours.abs() < ABS_FLOOR && theirs.abs() < ABS_FLOOR {
        0.0
    } else {
        (ours - theirs).abs() / theirs.abs().max(ABS_FLOOR)
    }
}

fn comparison() -> &'static Comparison {
    static C: OnceLock<Comparison> = OnceLock::new();
    C.get_or_init(|| {
        let windows = all_windows();
        let reference = neurokit2(&windows);
        let (nk, tf) = (Method::neurokit2(), Method::task_force());
        let mut by_set: BTreeMap<(String, String), Agreement> = BTreeMap::new();
        let mut normalised_ratio_rel = Vec::new();
        let mut preset_spread: BTreeMap<&'static str, Vec<f64>> = BTreeMap::new();
        for (i, (w, theirs)) in windows.iter().zip(&reference).enumerate() {
            let ours = analyse(&w.series, &nk);
            for name in metrics() {
                let entry = by_set.entry((name.to_string(), w.set.clone())).or_default();
                match (metric(&ours, name), theirs[name]) {
                    (Ok(a), Some(b)) => entry.relative.push(relative(a, b)),
                    (Err(_), None) => {}
                    (a, b) => entry.mismatched.push(format!(
                        "window {i} ({}): ours {a:?}, NeuroKit2 {b:?}",
                        w.set
                    )),
                }
            }
            if let (Some(a), Some(b)) = (theirs["nk_default_lf_hf_ratio"], theirs["lf_hf_ratio"]) {
                normalised_ratio_rel.push(relative(a, b));
            }
            let other = analyse(&w.series, &tf);
            for (name, a, b) in [
                ("lf_power_ms2", other.lf_power_ms2, ours.lf_power_ms2),
                ("hf_power_ms2", other.hf_power_ms2, ours.hf_power_ms2),
                ("lf_hf_ratio", other.lf_hf_ratio, ours.lf_hf_ratio),
            ] {
                if let (Ok(a), Ok(b)) = (a, b) {
                    preset_spread.entry(name).or_default().push(relative(a, b));
                }
            }
        }
        let c = Comparison {
            by_set,
            normalised_ratio_rel,
            preset_spread,
        };
        print_table(&c);
        c
    })
}

fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        f64::NAN
    } else if v.len() % 2 == 1 {
        v[v.len() / 2]
    } else {
        (v[v.len() / 2 - 1] + v[v.len() / 2]) / 2.0
    }
}

fn max(values: &[f64]) -> f64 {
    values.iter().copied().fold(0.0, f64::max)
}

/// The docs/HRV.md validation table (markdown): per measure, the windows compared, the largest
/// and the median relative difference over all of them, and the largest per data set.
fn print_table(c: &Comparison) {
    let sets: Vec<&str> = {
        let mut v: Vec<&str> = c.by_set.keys().map(|(_, set)| set.as_str()).collect();
        v.dedup();
        v.sort();
        v.dedup();
        v
    };
    println!(
        "| measure | windows | max | median | {} |",
        sets.iter()
            .map(|s| format!("max {s}"))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    println!("|---|---|---|---|{}", "---|".repeat(sets.len()));
    for name in metrics() {
        let all: Vec<f64> = sets
            .iter()
            .flat_map(|set| {
                c.by_set[&(name.to_string(), set.to_string())]
                    .relative
                    .clone()
            })
            .collect();
        let per_set: Vec<String> = sets
            .iter()
            .map(|set| {
                let a = &c.by_set[&(name.to_string(), set.to_string())];
                format!("{:.1e} ({})", max(&a.relative), a.relative.len())
            })
            .collect();
        println!(
            "| {name} | {} | {:.1e} | {:.1e} | {} |",
            all.len(),
            max(&all),
            median(&all),
            per_set.join(" | ")
        );
    }
    for (name, v) in &c.preset_spread {
        println!(
            "task_force vs neurokit2 {name}: windows {}, median {:.1} %, max {:.1} %",
            v.len(),
            100.0 * median(v),
            100.0 * max(v)
        );
    }
}

/// Fails with every window of `names` outside its tolerance.
fn assert_within(names: &[&str]) {
    let c = comparison();
    let mut failures = Vec::new();
    for ((name, set), a) in &c.by_set {
        if !names.contains(&name.as_str()) {
            continue;
        }
        let (worst, tol) = (max(&a.relative), tolerance(name));
        if worst > tol {
            failures.push(format!("{name} on {set}: {worst:.3e} > {tol:.0e}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_nsr_subject_and_model_regime_gives_windows_for_every_measure() {
    let c = comparison();
    let sets: std::collections::BTreeSet<&str> =
        c.by_set.keys().map(|(_, set)| set.as_str()).collect();
    assert_eq!(sets.len(), 5 + 3, "{sets:?}");
    // the NSR and stochastic windows support every measure
    for ((name, set), a) in &c.by_set {
        if !set.starts_with("model regular") {
            assert_eq!(a.relative.len(), WINDOWS_PER_SERIES, "{name} on {set}");
        }
    }
}

#[test]
fn a_measure_neurokit2_cannot_compute_is_not_computed_here_either() {
    let c = comparison();
    let mismatched: Vec<&String> = c.by_set.values().flat_map(|a| &a.mismatched).collect();
    assert!(mismatched.is_empty(), "{mismatched:#?}");
}

#[test]
fn time_domain_and_poincare_measures_agree_within_0_1_percent() {
    assert_within(&[
        "mean_rr_ms",
        "sdnn_ms",
        "rmssd_ms",
        "sdsd_ms",
        "pnn50_percent",
        "pnn20_percent",
        "mean_hr_bpm",
        "sd_hr_bpm",
        "sd1_ms",
        "sd2_ms",
        "sd1_sd2_ratio",
    ]);
}

#[test]
fn dfa_alpha1_agrees_within_1_percent() {
    assert_within(&["dfa_alpha1"]);
}

#[test]
fn lf_hf_and_their_ratio_agree_within_2_percent() {
    assert_within(&["lf_power_ms2", "hf_power_ms2", "lf_hf_ratio"]);
}

#[test]
fn vlf_total_normalised_units_and_peaks_agree_within_their_tolerance() {
    assert_within(&[
        "vlf_power_ms2",
        "total_power_ms2",
        "lf_nu",
        "hf_nu",
        "lf_peak_hz",
        "hf_peak_hz",
    ]);
}

#[test]
fn sample_entropy_and_dfa_alpha2_agree_within_their_tolerance() {
    assert_within(&["sample_entropy", "dfa_alpha2"]);
}

#[test]
fn neurokit2s_normalised_default_leaves_lf_hf_unchanged() {
    let c = comparison();
    assert!(!c.normalised_ratio_rel.is_empty());
    assert!(max(&c.normalised_ratio_rel) < 1e-9);
}

#[test]
fn the_task_force_preset_gives_different_lf_and_hf_on_the_same_windows() {
    // the toolboxes differ by method, not by bug: a spread of several percent is expected
    // (docs/HRV.md); identical numbers would mean the preset is not applied
    let c = comparison();
    for name in ["lf_power_ms2", "hf_power_ms2", "lf_hf_ratio"] {
        let v = &c.preset_spread[name];
        assert!(v.len() >= 15, "{name}: {} windows", v.len());
        assert!(median(v) > 0.01, "{name}: median spread {}", median(v));
    }
}
