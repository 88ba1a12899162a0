//! `sh_cardio::hrv` against pyHRV 0.5.0 (tests/interop/pyhrv_reference.py, run in the tests'
//! pinned venv) on the windows tests/hrv_neurokit.rs uses. pyHRV takes NN intervals only, so
//! each window is analysed here as pyHRV sees it, `RrSeries::from_rr_ms` of its intervals (a
//! removed NSR beat is no gap for either side).
//!
//! pyHRV's definitions were read from its source; each comparison pairs a pyHRV value with
//! the quantity that is the same by definition (naming the method or correction), or with our
//! `task_force` preset where pyHRV's method is its own. docs/HRV.md, "Against pyHRV", has the
//! table this test prints (`cargo test --release --test hrv_pyhrv -- --nocapture`) and what
//! the differences come from.

#[path = "hrv_support/compare.rs"]
mod compare;
#[path = "sandbox/mod.rs"]
mod sandbox;
#[path = "hrv_support/windows.rs"]
mod windows;

use std::collections::BTreeMap;
use std::sync::OnceLock;

use compare::{max, median, metric, reference, relative, Reference};
use sh_cardio::hrv::method::Scales;
use sh_cardio::hrv::{analyse, HrvMetrics, Method, RrSeries};
use windows::{all_windows, MODEL_REGIMES, NSR_SUBJECTS, WINDOWS_PER_SERIES};
use Ours::{Neurokit2, PopulationSd, PyhrvParameters, SdOfAbsoluteDifferences, TaskForce};

/// Issue 10: what agrees by definition agrees within 0.1 %.
const SAME_DEFINITION_REL: f64 = 1e-3;
/// The same algorithm with the same parameters (sample entropy at pyHRV's tolerance, the
/// least-squares DFA slope through pyHRV's own fluctuations): rounding only, as against
/// NeuroKit2; one template match more or less moves SampEn by ~1e-3.
const SAME_ALGORITHM_REL: f64 = 1e-6;
/// DFA α1 on NSR windows: the least-squares slope through pyHRV's own F(n) against ours.
/// The NSR intervals are multiples of 1/128 s, so some 4- and 5-beat boxes hold equal
/// intervals, a straight profile and zero residual; we drop such boxes as NeuroKit2 does
/// (`var > 1e-8·max`), nolds averages them in, which lowers its F(4), F(5) and steepens α1.
/// Measured at most 2.9 %; model RR never repeats and agrees to rounding.
const DFA_ZERO_BOX_REL: f64 = 0.05;
/// DFA α1 as pyHRV reports it (nolds' RANSAC line fit, seeded) against our least-squares
/// slope: the zero-box difference above plus RANSAC's dropping of points farther than the
/// median absolute deviation from its line; measured at most 2.9 % on NSR and the stochastic
/// model.
const DFA_ALPHA1_RANSAC_REL: f64 = 0.05;
/// α2 likewise: 48 box sizes over a curving F(n) whose long end has 4-5 boxes per window, so
/// RANSAC discards more; measured at most 10 % on NSR and the stochastic model.
const DFA_ALPHA2_RANSAC_REL: f64 = 0.2;
/// pyHRV's Welch (one Hamming-windowed periodogram of the whole window, mean removed, 4096 FFT
/// points) against our `task_force` (one 256-s Hann segment after smoothness-priors
/// detrending), LF, HF, LF/HF and n.u., every window: the largest difference, measured 87 %
/// (HF n.u. of an NSR window where HF is a small share) and 59 % (LF/HF). The bound
/// says the two estimate the same band powers (ms², one-sided, the same bands): a factor of
/// 10⁶ or a band shifted by its width breaks it.
const WELCH_MAX_REL: f64 = 1.0;
/// The median of those differences over all windows, measured 2-17 %: the typical spread of
/// two standard Welch set-ups; a systematic error (a window's power not normalised, a factor
/// of 2) moves every window and breaks it.
const WELCH_MEDIAN_REL: f64 = 0.3;

/// The data sets the DFA RANSAC bounds hold on: NSR and the stochastic model, whose RR
/// fluctuates broadband. The oscillating regime is periodic, its F(n) is no power law and
/// RANSAC and least squares put different lines through it (α2 99 % apart); the regular
/// regime's RR varies by microseconds. Both are printed.
fn broadband(set: &str) -> bool {
    set.starts_with("nsr") || set == "model stochastic"
}

/// How a pyHRV value is paired with one of ours.
#[derive(Clone, Copy)]
enum Ours {
    /// The same metric from our analysis with `Method::task_force()`.
    TaskForce(&'static str),
    /// The same metric with `Method::neurokit2()` (the NeuroKit2-exact preset), for the record.
    Neurokit2(&'static str),
    /// The metric with [`pyhrv_method`] (pyHRV's DFA box sizes and sample-entropy tolerance).
    PyhrvParameters(&'static str),
    /// A Poincaré SD rescaled to pyHRV's population SD: × √((m − 1)/m), m pairs.
    PopulationSd(&'static str),
    /// pyHRV's SDSD definition: the sample SD of |ΔRR|, computed from the window here.
    SdOfAbsoluteDifferences,
}

/// One row of the table: a pyHRV key, what it is compared with, and its tolerance.
struct Pairing {
    /// pyHRV's value (a key of pyhrv_reference.py's output).
    theirs: &'static str,
    ours: Ours,
    /// Which check bounds it: `None` for a row that is printed only.
    tolerance: Option<f64>,
}

const fn pair(theirs: &'static str, ours: Ours, tolerance: Option<f64>) -> Pairing {
    Pairing {
        theirs,
        ours,
        tolerance,
    }
}

/// Tolerances of the rows, by kind.
const DEFINITION: Option<f64> = Some(SAME_DEFINITION_REL);
const ALGORITHM: Option<f64> = Some(SAME_ALGORITHM_REL);
const WELCH: Option<f64> = Some(WELCH_MAX_REL);
/// A row that is printed for the record and bounds nothing.
const PRINTED: Option<f64> = None;

/// Every comparison, in table order.
const PAIRINGS: &[Pairing] = &[
    pair("mean_rr_ms", TaskForce("mean_rr_ms"), DEFINITION),
    pair("sdnn_ms", TaskForce("sdnn_ms"), DEFINITION),
    pair("rmssd_ms", TaskForce("rmssd_ms"), DEFINITION),
    pair("sdsd_ms", SdOfAbsoluteDifferences, DEFINITION),
    pair("sdsd_ms", TaskForce("sdsd_ms"), PRINTED),
    pair("pnn50_percent", TaskForce("pnn50_percent"), DEFINITION),
    pair("pnn20_percent", TaskForce("pnn20_percent"), DEFINITION),
    pair("pnn50_percent", Neurokit2("pnn50_percent"), PRINTED),
    pair("mean_hr_bpm", TaskForce("mean_hr_bpm"), DEFINITION),
    pair("sd_hr_bpm", TaskForce("sd_hr_bpm"), DEFINITION),
    pair("sd1_ms", PopulationSd("sd1_ms"), DEFINITION),
    pair("sd2_ms", PopulationSd("sd2_ms"), DEFINITION),
    pair("sd1_ms", TaskForce("sd1_ms"), PRINTED),
    pair("sd1_sd2_ratio", TaskForce("sd1_sd2_ratio"), DEFINITION),
    pair(
        "sample_entropy",
        PyhrvParameters("sample_entropy"),
        ALGORITHM,
    ),
    pair("sample_entropy", TaskForce("sample_entropy"), PRINTED),
    pair(
        "pyhrv_dfa_alpha1_lstsq",
        PyhrvParameters("dfa_alpha1"),
        ALGORITHM,
    ),
    pair(
        "pyhrv_dfa_alpha2_lstsq",
        PyhrvParameters("dfa_alpha2"),
        ALGORITHM,
    ),
    pair(
        "dfa_alpha1",
        PyhrvParameters("dfa_alpha1"),
        Some(DFA_ALPHA1_RANSAC_REL),
    ),
    pair(
        "dfa_alpha2",
        PyhrvParameters("dfa_alpha2"),
        Some(DFA_ALPHA2_RANSAC_REL),
    ),
    pair("vlf_power_ms2", TaskForce("vlf_power_ms2"), PRINTED),
    pair("lf_power_ms2", TaskForce("lf_power_ms2"), WELCH),
    pair("hf_power_ms2", TaskForce("hf_power_ms2"), WELCH),
    pair("total_power_ms2", TaskForce("total_power_ms2"), PRINTED),
    pair("lf_hf_ratio", TaskForce("lf_hf_ratio"), WELCH),
    pair("lf_nu", TaskForce("lf_nu"), WELCH),
    pair("hf_nu", TaskForce("hf_nu"), WELCH),
    pair("lf_peak_hz", TaskForce("lf_peak_hz"), PRINTED),
    pair("hf_peak_hz", TaskForce("hf_peak_hz"), PRINTED),
    pair("lf_power_ms2", Neurokit2("lf_power_ms2"), PRINTED),
    pair("hf_power_ms2", Neurokit2("hf_power_ms2"), PRINTED),
    pair("lf_hf_ratio", Neurokit2("lf_hf_ratio"), PRINTED),
    pair("pyhrv_lomb_lf_hf_ratio", TaskForce("lf_hf_ratio"), PRINTED),
    pair("pyhrv_lomb_lf_peak_hz", TaskForce("lf_peak_hz"), PRINTED),
    pair("pyhrv_lomb_hf_peak_hz", TaskForce("hf_peak_hz"), PRINTED),
];

impl Pairing {
    /// The row's name in the table.
    fn label(&self) -> String {
        let ours = match self.ours {
            Ours::TaskForce(m) => format!("{m} (task_force)"),
            Ours::Neurokit2(m) => format!("{m} (neurokit2)"),
            Ours::PyhrvParameters(m) => format!("{m} (task_force, pyHRV's parameters)"),
            Ours::PopulationSd(m) => format!("{m} × √((m−1)/m)"),
            Ours::SdOfAbsoluteDifferences => "SD of |ΔRR| of the intervals".to_string(),
        };
        format!("{} vs {ours}", self.theirs)
    }
}

/// `task_force` with pyHRV's DFA box sizes (α1 4-16, α2 17-64, tiling, as task_force except
/// α2's start) and its sample-entropy tolerance for `n` beats: r = 0.2 · std(nn, ddof = −1)
/// = 0.2 · √((n − 1)/(n + 1)) · SD(n − 1).
fn pyhrv_method(n: usize) -> Method {
    let mut m = Method::task_force();
    m.dfa.alpha1 = Scales::Range { min: 4, max: 16 };
    m.dfa.alpha2 = Scales::Range { min: 17, max: 64 };
    m.sample_entropy.tolerance_sd = 0.2 * ((n as f64 - 1.0) / (n as f64 + 1.0)).sqrt();
    m
}

/// Our three analyses of one window, as pyHRV sees it.
struct Ours3 {
    series: RrSeries,
    task_force: HrvMetrics,
    neurokit2: HrvMetrics,
    pyhrv_parameters: HrvMetrics,
}

impl Ours3 {
    fn new(rr_ms: &[f64]) -> Ours3 {
        let series = RrSeries::from_rr_ms(rr_ms.to_vec()).unwrap();
        Ours3 {
            task_force: analyse(&series, &Method::task_force()),
            neurokit2: analyse(&series, &Method::neurokit2()),
            pyhrv_parameters: analyse(&series, &pyhrv_method(series.len())),
            series,
        }
    }

    /// Our side of a pairing (`None`: not computed).
    fn value(&self, ours: Ours) -> Option<f64> {
        match ours {
            Ours::TaskForce(m) => metric(&self.task_force, m).ok(),
            Ours::Neurokit2(m) => metric(&self.neurokit2, m).ok(),
            Ours::PyhrvParameters(m) => metric(&self.pyhrv_parameters, m).ok(),
            Ours::PopulationSd(m) => {
                let pairs = (self.series.len() - 1) as f64;
                let sd = metric(&self.task_force, m).ok()?;
                Some(sd * ((pairs - 1.0) / pairs).sqrt())
            }
            Ours::SdOfAbsoluteDifferences => {
                let d: Vec<f64> = self
                    .series
                    .rr_ms
                    .windows(2)
                    .map(|w| (w[1] - w[0]).abs())
                    .collect();
                let mean = d.iter().sum::<f64>() / d.len() as f64;
                let ss: f64 = d.iter().map(|x| (x - mean).powi(2)).sum();
                Some((ss / (d.len() - 1) as f64).sqrt())
            }
        }
    }
}

/// One pairing on one data set.
#[derive(Default)]
struct Agreement {
    /// Relative differences |ours − pyHRV| / |pyHRV| of the windows both computed.
    relative: Vec<f64>,
    /// Windows where one side has a value and the other not.
    mismatched: Vec<String>,
}

/// Everything the tests look at, computed once.
struct Comparison {
    /// (pairing index, data set) → agreement.
    by_set: BTreeMap<(usize, String), Agreement>,
    /// (pyHRV SDSD, our SDSD) per window.
    sdsd: Vec<(f64, f64)>,
}

fn comparison() -> &'static Comparison {
    static C: OnceLock<Comparison> = OnceLock::new();
    C.get_or_init(|| {
        let windows = all_windows();
        let theirs: Vec<Reference> = reference("tests/interop/pyhrv_reference.py", &windows);
        let mut by_set: BTreeMap<(usize, String), Agreement> = BTreeMap::new();
        let mut sdsd = Vec::new();
        for (i, (w, theirs)) in windows.iter().zip(&theirs).enumerate() {
            let ours = Ours3::new(&w.series.rr_ms);
            for (p, pairing) in PAIRINGS.iter().enumerate() {
                let entry = by_set.entry((p, w.set.clone())).or_default();
                let their = theirs
                    .get(pairing.theirs)
                    .unwrap_or_else(|| panic!("pyhrv_reference.py gives no {}", pairing.theirs));
                match (ours.value(pairing.ours), *their) {
                    (Some(a), Some(b)) => entry.relative.push(relative(a, b)),
                    (None, None) => {}
                    (a, b) => entry.mismatched.push(format!(
                        "window {i} ({}): {}: ours {a:?}, pyHRV {b:?}",
                        w.set,
                        pairing.label()
                    )),
                }
            }
            if let (Some(b), Ok(a)) = (theirs["sdsd_ms"], ours.task_force.sdsd_ms) {
                sdsd.push((b, a));
            }
        }
        let c = Comparison { by_set, sdsd };
        print_table(&c);
        c
    })
}

/// The relative differences of pairing `p` on the data sets `only` picks.
fn differences(c: &Comparison, p: usize, only: SetFilter) -> Vec<f64> {
    c.by_set
        .iter()
        .filter(|((q, set), _)| *q == p && only(set))
        .flat_map(|(_, a)| a.relative.clone())
        .collect()
}

/// Picks the data sets a check or a table column covers.
type SetFilter = fn(&str) -> bool;

fn every_set(_: &str) -> bool {
    true
}

fn is_nsr(set: &str) -> bool {
    set.starts_with("nsr")
}

fn is_model(set: &str) -> bool {
    set.starts_with("model")
}

/// The docs/HRV.md table (markdown): per pairing, the windows compared, the median and the
/// largest relative difference over all windows, and the largest on NSR and on each model
/// regime.
fn print_table(c: &Comparison) {
    let columns: [(&str, SetFilter); 4] = [
        ("NSR", is_nsr),
        ("stochastic", |s| s == "model stochastic"),
        ("oscillating", |s| s == "model oscillating"),
        ("regular", |s| s == "model regular"),
    ];
    let names: Vec<String> = columns.iter().map(|(n, _)| format!("max {n}")).collect();
    println!(
        "| pyHRV vs ours | windows | median | max | {} |",
        names.join(" | ")
    );
    println!("|---|---|---|---|{}", "---|".repeat(columns.len()));
    for (p, pairing) in PAIRINGS.iter().enumerate() {
        let all = differences(c, p, every_set);
        let per_set: Vec<String> = columns
            .iter()
            .map(|(_, only)| format!("{:.1e}", max(&differences(c, p, *only))))
            .collect();
        println!(
            "| {} | {} | {:.1e} | {:.1e} | {} |",
            pairing.label().replace('|', "\\|"),
            all.len(),
            median(&all),
            max(&all),
            per_set.join(" | ")
        );
    }
}

/// Fails with every data set where a pairing of `theirs` keys exceeds its tolerance; `only`
/// picks the data sets held to it.
fn assert_within(theirs: &[&str], only: SetFilter) {
    let c = comparison();
    let mut failures = Vec::new();
    let mut checked = 0;
    for ((p, set), a) in &c.by_set {
        let pairing = &PAIRINGS[*p];
        let Some(tol) = pairing.tolerance else {
            continue;
        };
        if !theirs.contains(&pairing.theirs) || !only(set) {
            continue;
        }
        checked += a.relative.len();
        let worst = max(&a.relative);
        if worst > tol {
            failures.push(format!(
                "{} on {set}: {worst:.3e} > {tol:.0e}",
                pairing.label()
            ));
        }
    }
    assert!(checked > 0, "no window compared for {theirs:?}");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_nsr_subject_and_model_regime_gives_windows() {
    let c = comparison();
    let sets: std::collections::BTreeSet<&str> =
        c.by_set.keys().map(|(_, set)| set.as_str()).collect();
    assert_eq!(sets.len(), NSR_SUBJECTS + MODEL_REGIMES, "{sets:?}");
    for ((p, set), a) in &c.by_set {
        let label = PAIRINGS[*p].label();
        assert_eq!(a.relative.len(), WINDOWS_PER_SERIES, "{label} on {set}");
    }
}

#[test]
fn a_measure_pyhrv_cannot_compute_is_not_computed_here_either() {
    let c = comparison();
    let mismatched: Vec<&String> = c.by_set.values().flat_map(|a| &a.mismatched).collect();
    assert!(mismatched.is_empty(), "{mismatched:#?}");
}

#[test]
fn time_domain_measures_with_the_same_definition_agree_within_0_1_percent() {
    assert_within(
        &[
            "mean_rr_ms",
            "sdnn_ms",
            "rmssd_ms",
            "sdsd_ms",
            "pnn50_percent",
            "pnn20_percent",
            "mean_hr_bpm",
            "sd_hr_bpm",
        ],
        every_set,
    );
}

#[test]
fn pyhrvs_sdsd_of_absolute_differences_is_never_above_ours() {
    // SD(|d|)² = SD(d)² − m/(m−1) · (mean(|d|)² − mean(d)²) and |mean d| ≤ mean |d|
    let c = comparison();
    assert!(c.sdsd.len() >= 20, "{} windows", c.sdsd.len());
    for &(theirs, ours) in &c.sdsd {
        assert!(
            theirs <= ours * (1.0 + 1e-12),
            "pyHRV {theirs} > ours {ours}"
        );
    }
}

#[test]
fn poincare_agrees_within_0_1_percent_with_pyhrvs_population_sd() {
    assert_within(&["sd1_ms", "sd2_ms", "sd1_sd2_ratio"], every_set);
}

#[test]
fn sample_entropy_at_pyhrvs_tolerance_is_nolds_sample_entropy() {
    assert_within(&["sample_entropy"], every_set);
}

#[test]
fn dfa_fluctuations_are_nolds_where_no_box_is_straight() {
    assert_within(&["pyhrv_dfa_alpha2_lstsq"], every_set);
    assert_within(&["pyhrv_dfa_alpha1_lstsq"], is_model);
}

#[test]
fn dfa_alpha1_on_nsr_differs_only_by_the_straight_boxes_we_drop() {
    let c = comparison();
    let p = PAIRINGS
        .iter()
        .position(|q| q.theirs == "pyhrv_dfa_alpha1_lstsq")
        .unwrap();
    let nsr = differences(c, p, is_nsr);
    assert_eq!(nsr.len(), NSR_SUBJECTS * WINDOWS_PER_SERIES);
    assert!(max(&nsr) <= DFA_ZERO_BOX_REL, "{:.3e}", max(&nsr));
}

#[test]
fn pyhrvs_ransac_dfa_alphas_stay_within_the_measured_bound() {
    assert_within(&["dfa_alpha1", "dfa_alpha2"], broadband);
}

#[test]
fn welch_band_powers_differ_from_task_force_within_the_measured_bounds() {
    let keys = [
        "lf_power_ms2",
        "hf_power_ms2",
        "lf_hf_ratio",
        "lf_nu",
        "hf_nu",
    ];
    assert_within(&keys, every_set);
    let c = comparison();
    for (p, pairing) in PAIRINGS.iter().enumerate() {
        if keys.contains(&pairing.theirs) && matches!(pairing.ours, TaskForce(_)) {
            let d = differences(c, p, every_set);
            assert!(d.len() >= 20, "{}: {} windows", pairing.label(), d.len());
            let m = median(&d);
            assert!(m <= WELCH_MEDIAN_REL, "{}: median {m:.3e}", pairing.label());
        }
    }
}
