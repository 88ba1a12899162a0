//! The `neurokit2` method against NeuroKit2 0.3.0 itself (tests/interop/nk2_reference.py, run in
//! the tests' pinned venv), window by window: consecutive 300-s windows of every committed NSR
//! subject (data/nsr2db) and of model output in its regular, oscillating and stochastic regimes.
//! The tolerances are named constants; docs/HRV.md "Validation" lists the measured differences,
//! which this test prints (`cargo test --release --test hrv_neurokit -- --nocapture`).

#[path = "hrv_support/compare.rs"]
mod compare;
#[path = "sandbox/mod.rs"]
mod sandbox;
#[path = "hrv_support/windows.rs"]
mod windows;

use std::collections::BTreeMap;
use std::sync::OnceLock;

use compare::{max, median, metric, metrics, reference, relative, Reference};
use sh_cardio::hrv::{analyse, Method};
use windows::{all_windows, Window, MODEL_REGIMES, NSR_SUBJECTS, WINDOWS_PER_SERIES};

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

/// NeuroKit2's values for every window, one reference-script run.
fn neurokit2(windows: &[Window]) -> Vec<Reference> {
    reference("tests/interop/nk2_reference.py", windows)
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
    assert_eq!(sets.len(), NSR_SUBJECTS + MODEL_REGIMES, "{sets:?}");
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
