//! `sh_cardio reproduce`: every figure of the seed paper that the model can produce, for each
//! preset, and `REPRODUCTION.md`, a table of the paper's claims (as `MODEL.md` lists them) with
//! the value this implementation gives and whether the claim holds. A claim that does not hold
//! is reported as not holding; the thresholds used to decide are printed with the table.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::model::{Beat, NoiseMode, Params, Preset, Sample};
use crate::plot::{self, HistogramPanel, HistogramSeries, Scatter, TracePanel};

use super::histogram::{read_real_rr, Histogram};
use super::run::{run, RunSpec};
use super::stats::{dominant_period_s, Summary};
use super::sweep::{sweep, Points, SweepPoint, SweepSpec};
use super::BatchError;

/// What to reproduce.
#[derive(Debug, Clone)]
pub struct ReproduceSpec {
    /// Output folder (one subfolder per preset, `REPRODUCTION.md` at the top).
    pub out_dir: PathBuf,
    /// Presets to run.
    pub presets: Vec<Preset>,
    /// θ_cNa increment of the bifurcation diagrams, s.
    pub sweep_step_s: f64,
    /// Simulated time of each bifurcation run and time-series run, s (paper: 500 s transient).
    pub duration_s: f64,
    /// Discarded start, s.
    pub transient_s: f64,
    /// Simulated time of each histogram run, s (more beats, smoother histograms).
    pub histogram_duration_s: f64,
    /// Delay-noise seed.
    pub seed: u64,
    /// Real RR files (nsr2db format) for the healthy-subject figure.
    pub real_rr: Vec<PathBuf>,
}

/// Noise levels ξ̂ (s, on both delays) of the regular-case histogram panels: unperturbed, then
/// growing up to the paper's "0.65 < θ < 2.65" (±1 s).
pub const REGULAR_NOISE_S: [f64; 4] = [0.0, 0.25, 0.5, 1.0];
/// Noise levels of the oscillating-case panels (θ = 3 s): up to the paper's ±1.5 s.
pub const OSCILLATING_NOISE_S: [f64; 4] = [0.0, 0.5, 1.0, 1.5];
/// Seconds of signal shown in the time-series figures.
pub const WINDOW_S: f64 = 60.0;
/// A histogram is "near normal" when its kurtosis is within this of 3 and its skewness within
/// this of 0.
pub const NORMAL_TOLERANCE: f64 = 0.5;
/// Bimodality coefficient `(skew² + 1)/kurtosis` above 5/9 (a uniform distribution's) marks a
/// double-peaked histogram.
pub const BIMODAL_BC: f64 = 5.0 / 9.0;

/// One claim's verdict under one preset.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// The measured value(s), as text.
    pub value: String,
    /// Whether the claim holds.
    pub holds: bool,
}

/// A paper claim and what each preset gives.
#[derive(Debug, Clone, PartialEq)]
pub struct ClaimRow {
    /// The claim as the paper (or MODEL.md) states it.
    pub claim: String,
    /// How "holds" is decided.
    pub criterion: String,
    /// One verdict per preset, in `ReproduceSpec::presets` order.
    pub verdicts: Vec<Verdict>,
}

/// What one preset's runs measured.
#[derive(Debug, Clone)]
struct PresetResults {
    regular: Measured,
    respiration: Measured,
    original_cvna_variant: Measured,
    sweep_165: Vec<SweepPoint>,
    sweep_3: Vec<SweepPoint>,
    regular_noise: Vec<Measured>,
    oscillating_noise: Vec<Measured>,
    per_step: Measured,
    /// θ_cNa = 3 s, θ_vNa = 1.65 s: the oscillating case of the first bifurcation diagram.
    mayer: Measured,
}

#[derive(Debug, Clone, Default)]
struct Measured {
    beats: Vec<Beat>,
    samples: Vec<Sample>,
    failure: Option<String>,
}

impl Measured {
    fn rr(&self) -> Vec<f64> {
        self.beats.iter().map(|b| b.rr_interval_s).collect()
    }
    fn summary(&self) -> Option<Summary> {
        Summary::of(&self.rr())
    }
}

fn noisy(base: &Params, theta_s: f64, xi_s: f64, mode: NoiseMode) -> Params {
    Params {
        theta_cna_s: theta_s,
        theta_vna_s: theta_s,
        xi_cna_s: xi_s,
        xi_vna_s: xi_s,
        noise_mode: mode,
        ..base.clone()
    }
}

fn measure(spec: RunSpec) -> Measured {
    match run(&spec, &mut |_| {}) {
        Ok(out) => Measured {
            beats: out.beats,
            samples: out.samples,
            failure: None,
        },
        Err(e) => Measured {
            failure: Some(e.to_string()),
            ..Measured::default()
        },
    }
}

fn run_preset(
    spec: &ReproduceSpec,
    preset: Preset,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<PresetResults, BatchError> {
    let base = Params::preset(preset);
    let short = |params: Params, samples: bool| RunSpec {
        params,
        seed: spec.seed,
        duration_s: spec.duration_s,
        transient_s: spec.transient_s,
        sample_rate_hz: samples.then_some(100.0),
    };
    let long = |params: Params| RunSpec {
        params,
        seed: spec.seed,
        duration_s: spec.histogram_duration_s,
        transient_s: spec.transient_s,
        sample_rate_hz: None,
    };
    // Time-series runs keep samples only for the plotted window.
    let windowed = |params: Params| RunSpec {
        params,
        seed: spec.seed,
        duration_s: spec.transient_s + WINDOW_S,
        transient_s: spec.transient_s,
        sample_rate_hz: Some(100.0),
    };
    let mut jobs: Vec<RunSpec> = vec![
        windowed(base.clone()),
        windowed(Params {
            respiration: true,
            ..base.clone()
        }),
        short(
            Params {
                c_hat_vna: 10.0,
                ..base.clone()
            },
            false,
        ),
        long(noisy(&base, 1.65, 1.0, NoiseMode::PerStep)),
    ];
    jobs.extend(
        REGULAR_NOISE_S
            .iter()
            .map(|&xi| long(noisy(&base, 1.65, xi, NoiseMode::PerBeat))),
    );
    jobs.extend(
        OSCILLATING_NOISE_S
            .iter()
            .map(|&xi| long(noisy(&base, 3.0, xi, NoiseMode::PerBeat))),
    );
    // the windows of the stochastic and oscillating time-series figures
    jobs.push(windowed(noisy(&base, 1.65, 1.0, NoiseMode::PerBeat)));
    jobs.push(windowed(noisy(&base, 3.0, 0.0, NoiseMode::PerBeat)));
    jobs.push(windowed(noisy(&base, 3.0, 1.0, NoiseMode::PerBeat)));
    // full-length respiration run for the RSA period
    jobs.push(short(
        Params {
            respiration: true,
            ..base.clone()
        },
        false,
    ));
    jobs.push(short(base.clone(), false));
    jobs.push(short(
        Params {
            theta_cna_s: 3.0,
            ..base.clone()
        },
        false,
    ));

    progress(&format!("{preset}: {} runs", jobs.len()));
    let mut done: Vec<Measured> = jobs.into_par_iter().map(measure).collect();

    let sweep_at = |theta_vna_s: f64| -> Result<Vec<SweepPoint>, BatchError> {
        progress(&format!(
            "{preset}: bifurcation diagram at θ_vNa = {theta_vna_s} s"
        ));
        sweep(
            &SweepSpec {
                base: Params {
                    theta_vna_s,
                    ..base.clone()
                },
                seed: spec.seed,
                param: "theta_cna_s".into(),
                from: 0.0,
                to: 4.0,
                step: spec.sweep_step_s,
                duration_s: spec.duration_s,
                transient_s: spec.transient_s,
                points: Points::All,
            },
            &|_, _| {},
        )
    };
    let sweep_165 = sweep_at(1.65)?;
    let sweep_3 = sweep_at(3.0)?;

    let mayer = done.pop().unwrap_or_default();
    let regular_full = done.pop().unwrap_or_default();
    let respiration_full = done.pop().unwrap_or_default();
    let osc_noisy_window = done.pop().unwrap_or_default();
    let osc_window = done.pop().unwrap_or_default();
    let stochastic_window = done.pop().unwrap_or_default();
    let oscillating_noise: Vec<Measured> = done.split_off(8);
    let regular_noise: Vec<Measured> = done.split_off(4);
    let mut it = done.into_iter();
    let regular_window = it.next().unwrap_or_default();
    let respiration_window = it.next().unwrap_or_default();
    let original_cvna_variant = it.next().unwrap_or_default();
    let per_step = it.next().unwrap_or_default();

    let dir = spec.out_dir.join(preset.name());
    figures(
        &dir,
        preset,
        &[
            (
                "ts_respiration.png",
                "θ_cNa = θ_vNa = 1.65 s, respiration on (RSA)",
                &respiration_window,
            ),
            (
                "ts_no_respiration.png",
                "θ_cNa = θ_vNa = 1.65 s, respiration replaced by its mean",
                &regular_window,
            ),
            (
                "ts_stochastic_regular.png",
                "stochastic delays 1.65 ± 1 s (per beat), regular case",
                &stochastic_window,
            ),
            (
                "ts_oscillating.png",
                "θ_cNa = θ_vNa = 3 s, deterministic (oscillating case)",
                &osc_window,
            ),
            (
                "ts_oscillating_stochastic.png",
                "stochastic delays 3 ± 1 s (per beat), oscillating case",
                &osc_noisy_window,
            ),
        ],
    )?;
    bifurcation_png(
        &dir.join("bifurcation_vna_1.65.png"),
        preset,
        1.65,
        &sweep_165,
    )?;
    bifurcation_png(&dir.join("bifurcation_vna_3.png"), preset, 3.0, &sweep_3)?;
    noise_histograms_png(
        &dir.join("hist_regular.png"),
        preset,
        1.65,
        &REGULAR_NOISE_S,
        &regular_noise,
    )?;
    noise_histograms_png(
        &dir.join("hist_oscillating.png"),
        preset,
        3.0,
        &OSCILLATING_NOISE_S,
        &oscillating_noise,
    )?;

    Ok(PresetResults {
        regular: regular_full,
        respiration: respiration_full,
        original_cvna_variant,
        sweep_165,
        sweep_3,
        regular_noise,
        oscillating_noise,
        per_step,
        mayer,
    })
}

fn figures(dir: &Path, preset: Preset, figs: &[(&str, &str, &Measured)]) -> Result<(), BatchError> {
    for (file, what, m) in figs {
        if m.samples.is_empty() {
            continue; // the run failed; the claims table says why
        }
        let t: Vec<f64> = m.samples.iter().map(|s| s.t_s).collect();
        let col = |f: fn(&Sample) -> f64| m.samples.iter().map(f).collect::<Vec<f64>>();
        let (p, nu_b, nu_p, nu_s_d, c_c, c_v, phi) = (
            col(|s| s.pressure_mmhg),
            col(|s| s.nu_b),
            col(|s| s.nu_p),
            col(|s| s.nu_s_delayed_cna),
            col(|s| s.c_cna),
            col(|s| s.c_vna),
            col(|s| s.phi),
        );
        let beat_t: Vec<f64> = m.beats.iter().map(|b| b.t_s).collect();
        let rr = m.rr();
        let panels = [
            TracePanel {
                y_label: "p (mmHg)",
                t_s: &t,
                values: &p,
                points: false,
            },
            TracePanel {
                y_label: "ν_b",
                t_s: &t,
                values: &nu_b,
                points: false,
            },
            TracePanel {
                y_label: "ν_p",
                t_s: &t,
                values: &nu_p,
                points: false,
            },
            TracePanel {
                y_label: "ν_s(t − θ_cNa)",
                t_s: &t,
                values: &nu_s_d,
                points: false,
            },
            TracePanel {
                y_label: "c_cNa",
                t_s: &t,
                values: &c_c,
                points: false,
            },
            TracePanel {
                y_label: "c_vNa",
                t_s: &t,
                values: &c_v,
                points: false,
            },
            TracePanel {
                y_label: "φ",
                t_s: &t,
                values: &phi,
                points: false,
            },
            TracePanel {
                y_label: "T (s)",
                t_s: &beat_t,
                values: &rr,
                points: true,
            },
        ];
        plot::time_series_png(
            &dir.join(file),
            &format!("SH model ({preset}): {what}"),
            "time t (s)",
            &panels,
        )?;
    }
    Ok(())
}

fn bifurcation_png(
    path: &Path,
    preset: Preset,
    theta_vna_s: f64,
    points: &[SweepPoint],
) -> Result<(), BatchError> {
    let rows: Vec<(f64, f64)> = points
        .iter()
        .flat_map(|p| p.rr_s.iter().map(move |&rr| (p.value, rr)))
        .collect();
    if rows.is_empty() {
        return Ok(());
    }
    plot::scatter_png(
        path,
        &Scatter {
            title: &format!("RR intervals vs θ_cNa at θ_vNa = {theta_vna_s} s ({preset}; all beats after the transient)"),
            x_label: "θ_cNa (s)",
            y_label: "RR interval T (s)",
            points: &rows,
        },
    )?;
    Ok(())
}

fn noise_histograms_png(
    path: &Path,
    preset: Preset,
    theta_s: f64,
    levels: &[f64],
    runs: &[Measured],
) -> Result<(), BatchError> {
    // one x range for all panels, as in the paper, so the unperturbed case shows as the single
    // line it is rather than blown up to the panel's width
    let all: Vec<f64> = runs.iter().flat_map(|m| m.rr()).collect();
    let Some(extent) = Summary::of(&all) else {
        return Ok(());
    };
    let mut hists = Vec::new();
    let mut titles = Vec::new();
    for (xi, m) in levels.iter().zip(runs) {
        let rr = m.rr();
        if rr.is_empty() {
            continue;
        }
        hists.push(Histogram::of(&rr, 80, Some((extent.min, extent.max)))?);
        titles.push(if *xi == 0.0 {
            format!("θ = {theta_s} s, unperturbed")
        } else {
            format!("θ = {theta_s} ± {xi} s")
        });
    }
    if hists.is_empty() {
        return Ok(());
    }
    let panels: Vec<HistogramPanel> = hists
        .iter()
        .zip(&titles)
        .map(|(h, title)| HistogramPanel {
            title,
            x_label: "RR interval T (s)",
            bin_edges: &h.bin_edges,
            probability: &h.probability,
            series_label: None,
        })
        .collect();
    plot::histograms_png(
        path,
        &format!("Histograms of the heart period T ({preset}), growing delay noise"),
        &panels,
        2,
    )?;
    Ok(())
}

fn fmt_range(s: &Summary) -> String {
    format!("{:.3}–{:.3} s", s.min, s.max)
}

/// First and last swept value whose RR series is not regular, s.
fn oscillating_span(points: &[SweepPoint]) -> Option<(f64, f64)> {
    let irregular: Vec<f64> = points
        .iter()
        .filter(|p| Summary::of(&p.rr_s).is_some_and(|s| !s.is_regular()))
        .map(|p| p.value)
        .collect();
    Some((*irregular.first()?, *irregular.last()?))
}

fn at_value(points: &[SweepPoint], value: f64) -> Option<Summary> {
    points
        .iter()
        .min_by(|a, b| (a.value - value).abs().total_cmp(&(b.value - value).abs()))
        .and_then(|p| Summary::of(&p.rr_s))
}

fn bimodality(s: &Summary) -> f64 {
    (s.skewness * s.skewness + 1.0) / s.kurtosis
}

fn near_normal(s: &Summary) -> bool {
    (s.kurtosis - 3.0).abs() < NORMAL_TOLERANCE && s.skewness.abs() < NORMAL_TOLERANCE
}

fn verdict(value: String, holds: bool) -> Verdict {
    Verdict { value, holds }
}

fn missing(why: &Option<String>) -> Verdict {
    verdict(
        format!("no data ({})", why.as_deref().unwrap_or("model failed")),
        false,
    )
}

fn claims(results: &[PresetResults]) -> Vec<ClaimRow> {
    let mut rows = Vec::new();
    let mut row = |claim: &str, criterion: &str, f: &dyn Fn(&PresetResults) -> Verdict| {
        rows.push(ClaimRow {
            claim: claim.into(),
            criterion: criterion.into(),
            verdicts: results.iter().map(f).collect(),
        });
    };
    row(
        "Respiration on (1.65/1.65 s): RSA visible in all waveforms",
        "RR not regular and its dominant period within 20 % of the respiratory 5 s",
        &|r| match r.respiration.summary() {
            None => missing(&r.respiration.failure),
            Some(s) => {
                let t: Vec<f64> = r.respiration.beats.iter().map(|b| b.t_s).collect();
                let period = dominant_period_s(&t, &r.respiration.rr(), 30.0);
                verdict(
                    format!(
                        "RR spread {:.0} ms, period {}",
                        s.spread() * 1e3,
                        period.map_or("none".into(), |p| format!("{p:.2} s"))
                    ),
                    !s.is_regular() && period.is_some_and(|p| (p - 5.0).abs() < 1.0),
                )
            }
        },
    );
    row(
        "Respiration off, 1.65/1.65 s: regular heart rate",
        "RR spread (max − min) < 5 ms",
        &|r| match r.regular.summary() {
            None => missing(&r.regular.failure),
            Some(s) => verdict(format!("spread {:.2} ms", s.spread() * 1e3), s.is_regular()),
        },
    );
    row(
        "… period \"about 0.8 s\"",
        "mean RR within 0.75–0.85 s",
        &|r| match r.regular.summary() {
            None => missing(&r.regular.failure),
            Some(s) => verdict(format!("{:.3} s", s.mean), (0.75..=0.85).contains(&s.mean)),
        },
    );
    row(
        "… diastolic ≈ 80 mmHg, systolic ≈ 140 mmHg",
        "both within 5 mmHg",
        &|r| {
            let sys = Summary::of(
                &r.regular
                    .beats
                    .iter()
                    .map(|b| b.systolic_mmhg)
                    .collect::<Vec<_>>(),
            );
            let dia = Summary::of(
                &r.regular
                    .beats
                    .iter()
                    .map(|b| b.diastolic_mmhg)
                    .collect::<Vec<_>>(),
            );
            match (sys, dia) {
                (Some(s), Some(d)) => verdict(
                    format!("{:.1}/{:.1} mmHg", s.mean, d.mean),
                    (s.mean - 140.0).abs() <= 5.0 && (d.mean - 80.0).abs() <= 5.0,
                ),
                _ => missing(&r.regular.failure),
            }
        },
    );
    row(
        "θ_vNa = 1.65 s: regular for θ_cNa < ~2 s, oscillating for ~2 < θ_cNa < 3.5 s",
        "first non-regular θ_cNa in 1.8–2.2 s (MODEL.md: independent re-implementations find 2.1–2.5 s)",
        &|r| match oscillating_span(&r.sweep_165) {
            None => verdict("regular everywhere in 0–4 s".into(), false),
            Some((lo, hi)) => verdict(
                format!("non-regular from {lo:.2} s to {hi:.2} s"),
                (1.8..=2.2).contains(&lo),
            ),
        },
    );
    row(
        "… onset as MODEL.md measured for the printed equations",
        "first non-regular θ_cNa in 2.0–2.6 s",
        &|r| match oscillating_span(&r.sweep_165) {
            None => verdict("no onset in 0–4 s".into(), false),
            Some((lo, _)) => verdict(format!("{lo:.2} s"), (2.0..=2.6).contains(&lo)),
        },
    );
    row(
        "θ_vNa = 3 s: regular for θ_cNa < ~0.6 s, oscillating above",
        "first non-regular θ_cNa in 0.4–0.8 s",
        &|r| match oscillating_span(&r.sweep_3) {
            None => verdict("regular everywhere in 0–4 s".into(), false),
            Some((lo, hi)) => verdict(
                format!("non-regular from {lo:.2} s to {hi:.2} s"),
                (0.4..=0.8).contains(&lo),
            ),
        },
    );
    row(
        "(θ_vNa 1.65, θ_cNa 3.0): 0.45 < T < 1.1 s",
        "min and max each within 0.05 s",
        &|r| match at_value(&r.sweep_165, 3.0) {
            None => verdict("no data".into(), false),
            Some(s) => verdict(
                fmt_range(&s),
                (s.min - 0.45).abs() <= 0.05 && (s.max - 1.1).abs() <= 0.05,
            ),
        },
    );
    row(
        "(θ_vNa 3.0, θ_cNa 1.65): 0.55 < T < 0.9 s",
        "min and max each within 0.05 s",
        &|r| match at_value(&r.sweep_3, 1.65) {
            None => verdict("no data".into(), false),
            Some(s) => verdict(
                fmt_range(&s),
                (s.min - 0.55).abs() <= 0.05 && (s.max - 0.9).abs() <= 0.05,
            ),
        },
    );
    row(
        "Oscillating regime: ≈ 10 s Mayer-like waves",
        "dominant RR period 7–13 s at θ_cNa = 3 s, θ_vNa = 1.65 s (also shown: θ = 3/3 s)",
        &|r| {
            let period = |m: &Measured| {
                let t: Vec<f64> = m.beats.iter().map(|b| b.t_s).collect();
                dominant_period_s(&t, &m.rr(), 40.0)
            };
            let show = |p: Option<f64>| p.map_or("none".to_string(), |p| format!("{p:.1} s"));
            let (a, b) = (period(&r.mayer), period(&r.oscillating_noise[0]));
            verdict(
                format!("{} (3/1.65), {} (3/3)", show(a), show(b)),
                a.is_some_and(|p| (7.0..=13.0).contains(&p)),
            )
        },
    );
    row(
        "Stochastic 1.65 ± 1 s: the single-valued histogram broadens to a near-normal shape",
        "sd ≥ 10× the unperturbed sd and ≥ 5 ms; |kurtosis − 3| < 0.5, |skewness| < 0.5",
        &|r| match (r.regular_noise[0].summary(), r.regular_noise[3].summary()) {
            (Some(s0), Some(s)) => verdict(
                format!(
                    "sd {:.1} ms (from {:.2}), kurtosis {:.2}, skewness {:.2}",
                    s.sd * 1e3,
                    s0.sd * 1e3,
                    s.kurtosis,
                    s.skewness
                ),
                s.sd >= 10.0 * s0.sd && s.sd >= 0.005 && near_normal(&s),
            ),
            _ => missing(&r.regular_noise[3].failure),
        },
    );
    row(
        "3/3 s unperturbed: double-peaked histogram",
        "bimodality coefficient (skew² + 1)/kurtosis > 5/9",
        &|r| match r.oscillating_noise[0].summary() {
            None => missing(&r.oscillating_noise[0].failure),
            Some(s) => verdict(
                format!("BC {:.2}", bimodality(&s)),
                !s.is_regular() && bimodality(&s) > BIMODAL_BC,
            ),
        },
    );
    row(
        "3 ± 1 s: the distribution widens, the peaks become less probable",
        "bimodality coefficient lower than unperturbed",
        &|r| match (
            r.oscillating_noise[0].summary(),
            r.oscillating_noise[2].summary(),
        ) {
            (Some(s0), Some(s)) => verdict(
                format!(
                    "BC {:.2} (from {:.2}), sd {:.0} ms (from {:.1})",
                    bimodality(&s),
                    bimodality(&s0),
                    s.sd * 1e3,
                    s0.sd * 1e3
                ),
                bimodality(&s) < bimodality(&s0),
            ),
            _ => missing(&r.oscillating_noise[2].failure),
        },
    );
    row(
        "3 ± 1.5 s: nearly normal",
        "|kurtosis − 3| < 0.5, |skewness| < 0.5",
        &|r| match r.oscillating_noise[3].summary() {
            None => missing(&r.oscillating_noise[3].failure),
            Some(s) => verdict(
                format!("kurtosis {:.2}, skewness {:.2}", s.kurtosis, s.skewness),
                near_normal(&s),
            ),
        },
    );
    row(
        "Per-step noise \"does not cause significant change in solutions\" (1.65 ± 1 s)",
        "read as: per-step and per-beat noise give similar solutions — mean RR within 2 % and sd within a factor 2 (the unperturbed sd is shown for the other reading)",
        &|r| match (r.regular_noise[3].summary(), r.per_step.summary(), r.regular_noise[0].summary()) {
            (Some(b), Some(s), Some(d)) => verdict(
                format!(
                    "mean {:.3} vs {:.3} s; sd {:.1} ms per step, {:.1} ms per beat, {:.2} ms unperturbed",
                    s.mean, b.mean, s.sd * 1e3, b.sd * 1e3, d.sd * 1e3
                ),
                ((s.mean - b.mean) / b.mean).abs() < 0.02 && s.sd < 2.0 * b.sd && b.sd < 2.0 * s.sd,
            ),
            _ => missing(&r.per_step.failure),
        },
    );
    row(
        "ĉ_vNa = 1.0 instead of 10 \"does not influence the solution in the regular regime\"",
        "1.65/1.65 s with ĉ_vNa = 10: mean RR within 2 %, regular",
        &|r| match (r.regular.summary(), r.original_cvna_variant.summary()) {
            (Some(a), Some(b)) => verdict(
                format!("{:.3} s vs {:.3} s with ĉ_vNa = 10", a.mean, b.mean),
                ((a.mean - b.mean) / a.mean).abs() < 0.02 && b.is_regular(),
            ),
            _ => verdict(
                format!(
                    "with ĉ_vNa = 10 the model diverges: {}",
                    r.original_cvna_variant
                        .failure
                        .as_deref()
                        .unwrap_or("no beats")
                ),
                false,
            ),
        },
    );
    row(
        "The solution stays physiological over the swept delays",
        "no run of either sweep (θ_cNa 0–4 s at θ_vNa = 1.65 and 3 s) diverges",
        &|r| {
            let failed: Vec<f64> = r
                .sweep_165
                .iter()
                .chain(&r.sweep_3)
                .filter(|p| p.failure.is_some())
                .map(|p| p.value)
                .collect();
            verdict(
                if failed.is_empty() {
                    "no divergence".into()
                } else {
                    format!(
                        "{} runs diverged (θ_cNa from {:.2} s)",
                        failed.len(),
                        failed[0]
                    )
                },
                failed.is_empty(),
            )
        },
    );
    rows
}

/// Runs everything, writes the figures and `REPRODUCTION.md`, returns the claims.
pub fn reproduce(
    spec: &ReproduceSpec,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<Vec<ClaimRow>, BatchError> {
    std::fs::create_dir_all(&spec.out_dir).map_err(BatchError::io(&spec.out_dir))?;
    let mut results = Vec::new();
    for &preset in &spec.presets {
        results.push(run_preset(spec, preset, progress)?);
    }
    let mut healthy = Vec::new();
    if !spec.real_rr.is_empty() {
        progress("healthy-subject histograms");
        let mut series_data = Vec::new();
        for path in &spec.real_rr {
            let real = read_real_rr(path)?;
            let name = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let h = Histogram::of(&real.rr_s, 80, Some((0.3, 1.4)))?;
            healthy.push((name.clone(), Summary::of(&real.rr_s), real.dropped));
            series_data.push((name, h));
        }
        let series: Vec<HistogramSeries> = series_data
            .iter()
            .map(|(name, h)| HistogramSeries {
                label: name,
                bin_edges: &h.bin_edges,
                probability: &h.probability,
            })
            .collect();
        plot::overlaid_histograms_png(
            &spec.out_dir.join("healthy_rr_histograms.png"),
            "RR-interval histograms of healthy subjects (PhysioNet nsr2db)",
            "RR interval T (s)",
            &series,
        )?;
    }
    let rows = claims(&results);
    let report = report_markdown(spec, &rows, &healthy);
    let path = spec.out_dir.join("REPRODUCTION.md");
    std::fs::write(&path, report).map_err(BatchError::io(&path))?;
    Ok(rows)
}

/// Text for a Markdown table cell: `|` (as in |kurtosis − 3|) would end the cell.
fn cell(text: &str) -> String {
    text.replace('|', "\\|")
}

fn report_markdown(
    spec: &ReproduceSpec,
    rows: &[ClaimRow],
    healthy: &[(String, Option<Summary>, usize)],
) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Reproduction of Dudkowska & Makowiec, \"Influence of stochastic delays in Seidel-Herzel model\"\n");
    let _ = writeln!(
        md,
        "Generated by `sh_cardio reproduce` (version {}). Every run: RK4, h = 1 ms, the first {} s discarded, \
         seed {}. Bifurcation diagrams: θ_cNa from 0 to 4 s in steps of {} s, {} s per value. Histograms: {} s per run. \
         Respiration off unless stated. \"Regular\" means RR spread < 5 ms.\n",
        env!("CARGO_PKG_VERSION"),
        spec.transient_s,
        spec.seed,
        spec.sweep_step_s,
        spec.duration_s,
        spec.histogram_duration_s
    );
    let _ = writeln!(md, "Presets: **printed** = every value as printed (with the paper's ĉ_vNa = 1.0); **original-cvna** = ĉ_vNa = 10; \
        **figure-fit** = k_vNa = 2.2 — a fit that brings the printed equations close to the paper's figures, not a correction.\n");
    let _ = writeln!(md, "## Claims\n");
    let mut header = "| claim | criterion |".to_string();
    let mut sep = "|---|---|".to_string();
    for p in &spec.presets {
        let _ = write!(header, " {p} |");
        sep.push_str("---|");
    }
    let _ = writeln!(md, "{header}\n{sep}");
    for row in rows {
        let mut line = format!("| {} | {} |", cell(&row.claim), cell(&row.criterion));
        for v in &row.verdicts {
            let _ = write!(
                line,
                " {} — **{}** |",
                cell(&v.value),
                if v.holds { "holds" } else { "does not hold" }
            );
        }
        let _ = writeln!(md, "{line}");
    }
    let _ = writeln!(md);
    for (i, p) in spec.presets.iter().enumerate() {
        let held = rows.iter().filter(|r| r.verdicts[i].holds).count();
        let _ = writeln!(md, "- **{p}**: {held} of {} claims hold.", rows.len());
    }
    let _ = writeln!(md, "\n## Reading the table\n");
    let _ = writeln!(
        md,
        "- Thresholds are stated in the criterion column; where the paper gives no number (\"≈\", \"about\"), the \
         tolerance chosen is printed there, and a value outside it is reported as not holding.\n\
         - `figure-fit` changes one parameter (k_vNa = 2.2) to approach the paper's figures: a fit, not a correction.\n\
         - \"Regular\" means an RR spread below 5 ms after the transient; histogram shapes are judged by skewness, \
         kurtosis (3 for a normal distribution) and the bimodality coefficient (skew² + 1)/kurtosis (above 5/9: \
         double-peaked)."
    );
    let _ = writeln!(md, "\n## Figures\n");
    for p in &spec.presets {
        let _ = writeln!(md, "### {p}\n");
        for (file, caption) in [
            (
                "ts_respiration.png",
                "Time series, θ = 1.65/1.65 s, respiration on (paper Fig. 3a)",
            ),
            (
                "ts_no_respiration.png",
                "Time series, respiration replaced by its mean (Fig. 3b)",
            ),
            (
                "bifurcation_vna_1.65.png",
                "RR against θ_cNa at θ_vNa = 1.65 s (Fig. 4)",
            ),
            (
                "bifurcation_vna_3.png",
                "RR against θ_cNa at θ_vNa = 3 s (Fig. 5)",
            ),
            (
                "ts_stochastic_regular.png",
                "Stochastic delays 1.65 ± 1 s, regular case (Fig. 7)",
            ),
            (
                "hist_regular.png",
                "Histograms of T, 1.65 s with growing noise (Fig. 8)",
            ),
            ("ts_oscillating.png", "3/3 s without noise (Fig. 9a)"),
            ("ts_oscillating_stochastic.png", "3 ± 1 s (Fig. 9b)"),
            (
                "hist_oscillating.png",
                "Histograms of T, 3 s with growing noise (Fig. 10)",
            ),
        ] {
            if spec.out_dir.join(p.name()).join(file).exists() {
                let _ = writeln!(
                    md,
                    "- {caption}: [`{}/{file}`]({}/{file})",
                    p.name(),
                    p.name()
                );
            } else {
                let _ = writeln!(
                    md,
                    "- {caption}: not produced (the run failed; see the claims)."
                );
            }
        }
        let _ = writeln!(md);
    }
    if !healthy.is_empty() {
        let _ = writeln!(md, "### Healthy subjects (Fig. 6)\n");
        let _ = writeln!(
            md,
            "[`healthy_rr_histograms.png`](healthy_rr_histograms.png). Data: PhysioNet NSR2DB \
            (Goldberger et al., Circulation 101(23):e215-e220, 2000), ODC Attribution License. \
            Intervals outside 0.3–2 s dropped.\n"
        );
        let _ = writeln!(md, "| subject | intervals | dropped | mean (s) | sd (s) | skewness | kurtosis |\n|---|---|---|---|---|---|---|");
        for (name, s, dropped) in healthy {
            if let Some(s) = s {
                let _ = writeln!(
                    md,
                    "| {name} | {} | {dropped} | {:.3} | {:.3} | {:.2} | {:.2} |",
                    s.count, s.mean, s.sd, s.skewness, s.kurtosis
                );
            }
        }
        let _ = writeln!(md, "\nThe paper reads the real histograms as parabola-like on the log scale, i.e. roughly Gaussian \
            \"as a first approximation\"; the kurtosis column says how far each one is from a normal's 3.");
    }
    md
}
