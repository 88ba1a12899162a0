//! The paper's claims as a table ([`CLAIMS`]): the claim as MODEL.md lists it, how "holds" is
//! decided, and the function that decides it over one preset's named results. A verdict
//! function reads only the runs it names; each is tested holding and failing on constructed
//! results.

use std::ops::RangeInclusive;

use crate::batch::stats::{dominant_period_s, Summary};
use crate::batch::sweep::SweepPoint;

use super::runs::{Measured, PresetResults, RunName, Sweep};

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

/// One row of the claims table.
#[derive(Debug, Clone, Copy)]
pub struct Claim {
    /// The claim as the paper (or MODEL.md) states it.
    pub claim: &'static str,
    /// How "holds" is decided, with every threshold.
    pub criterion: &'static str,
    /// Decides it for one preset.
    pub verdict: fn(&PresetResults) -> Verdict,
}

/// Every claim, in the report's order.
pub const CLAIMS: [Claim; 17] = [
    Claim {
        claim: "Respiration on (1.65/1.65 s): RSA visible in all waveforms",
        criterion: "RR not regular and its dominant period within 20 % of the respiratory 5 s",
        verdict: rsa_is_visible,
    },
    Claim {
        claim: "Respiration off, 1.65/1.65 s: regular heart rate",
        criterion: "RR spread (max − min) < 5 ms",
        verdict: heart_rate_is_regular,
    },
    Claim {
        claim: "… period \"about 0.8 s\"",
        criterion: "mean RR within 0.75–0.85 s",
        verdict: period_is_about_0_8_s,
    },
    Claim {
        claim: "… diastolic ≈ 80 mmHg, systolic ≈ 140 mmHg",
        criterion: "both within 5 mmHg",
        verdict: pressures_are_80_over_140,
    },
    Claim {
        claim: "θ_vNa = 1.65 s: regular for θ_cNa < ~2 s, oscillating for ~2 < θ_cNa < 3.5 s",
        criterion: "first non-regular θ_cNa in 1.8–2.2 s (MODEL.md: independent re-implementations find 2.1–2.5 s)",
        verdict: onset_at_vna_1_65_is_the_papers,
    },
    Claim {
        claim: "… onset as MODEL.md measured for the printed equations",
        criterion: "first non-regular θ_cNa in 2.0–2.6 s",
        verdict: onset_at_vna_1_65_is_model_mds,
    },
    Claim {
        claim: "θ_vNa = 3 s: regular for θ_cNa < ~0.6 s, oscillating above",
        criterion: "first non-regular θ_cNa in 0.4–0.8 s",
        verdict: onset_at_vna_3_is_the_papers,
    },
    Claim {
        claim: "(θ_vNa 1.65, θ_cNa 3.0): 0.45 < T < 1.1 s",
        criterion: "min and max each within 0.05 s",
        verdict: rr_range_at_cna_3_vna_1_65,
    },
    Claim {
        claim: "(θ_vNa 3.0, θ_cNa 1.65): 0.55 < T < 0.9 s",
        criterion: "min and max each within 0.05 s",
        verdict: rr_range_at_cna_1_65_vna_3,
    },
    Claim {
        claim: "Oscillating regime: ≈ 10 s Mayer-like waves",
        criterion: "dominant RR period 7–13 s at θ_cNa = 3 s, θ_vNa = 1.65 s (also shown: θ = 3/3 s)",
        verdict: mayer_waves_last_about_10_s,
    },
    Claim {
        claim: "Stochastic 1.65 ± 1 s: the single-valued histogram broadens to a near-normal shape",
        criterion: "sd ≥ 10× the unperturbed sd and ≥ 5 ms; |kurtosis − 3| < 0.5, |skewness| < 0.5",
        verdict: regular_noise_broadens_to_normal,
    },
    Claim {
        claim: "3/3 s unperturbed: double-peaked histogram",
        criterion: "bimodality coefficient (skew² + 1)/kurtosis > 5/9",
        verdict: oscillating_histogram_is_double_peaked,
    },
    Claim {
        claim: "3 ± 1 s: the distribution widens, the peaks become less probable",
        criterion: "bimodality coefficient lower than unperturbed",
        verdict: oscillating_noise_flattens_the_peaks,
    },
    Claim {
        claim: "3 ± 1.5 s: nearly normal",
        criterion: "|kurtosis − 3| < 0.5, |skewness| < 0.5",
        verdict: large_oscillating_noise_is_normal,
    },
    Claim {
        claim: "Per-step noise \"does not cause significant change in solutions\" (1.65 ± 1 s)",
        criterion: "read as: per-step and per-beat noise give similar solutions — mean RR within 2 % and sd within a factor 2 (the unperturbed sd is shown for the other reading)",
        verdict: per_step_noise_is_like_per_beat,
    },
    Claim {
        claim: "ĉ_vNa = 1.0 instead of 10 \"does not influence the solution in the regular regime\"",
        criterion: "1.65/1.65 s with ĉ_vNa = 10: mean RR within 2 %, regular",
        verdict: c_hat_vna_does_not_matter,
    },
    Claim {
        claim: "The solution stays physiological over the swept delays",
        criterion: "no run of either sweep (θ_cNa 0–4 s at θ_vNa = 1.65 and 3 s) diverges",
        verdict: sweeps_do_not_diverge,
    },
];

/// Every claim of [`CLAIMS`] judged under each preset's results.
pub fn judge(results: &[PresetResults]) -> Vec<ClaimRow> {
    CLAIMS
        .iter()
        .map(|c| ClaimRow {
            claim: c.claim.into(),
            criterion: c.criterion.into(),
            verdicts: results.iter().map(c.verdict).collect(),
        })
        .collect()
}

fn verdict(value: String, holds: bool) -> Verdict {
    Verdict { value, holds }
}

/// A claim that cannot be judged because `run` gave no beats: it does not hold, and says why.
fn missing(run: &Measured) -> Verdict {
    verdict(
        format!(
            "no data ({})",
            run.failure.as_deref().unwrap_or("model failed")
        ),
        false,
    )
}

fn fmt_range(s: &Summary) -> String {
    format!("{:.3}–{:.3} s", s.min, s.max)
}

fn fmt_period(p: Option<f64>, decimals: usize) -> String {
    p.map_or("none".into(), |p| format!("{p:.decimals$} s"))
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

/// Statistics of the swept point nearest `value`.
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

/// Means within `fraction` of `reference`'s.
fn means_agree(reference: &Summary, other: &Summary, fraction: f64) -> bool {
    ((other.mean - reference.mean) / reference.mean).abs() < fraction
}

fn rsa_is_visible(r: &PresetResults) -> Verdict {
    let m = r.run(RunName::Respiration);
    let Some(s) = m.summary() else {
        return missing(m);
    };
    let period = dominant_period_s(&m.beat_times_s(), &m.rr(), 30.0);
    verdict(
        format!(
            "RR spread {:.0} ms, period {}",
            s.spread() * 1e3,
            fmt_period(period, 2)
        ),
        !s.is_regular() && period.is_some_and(|p| (p - 5.0).abs() < 1.0),
    )
}

fn heart_rate_is_regular(r: &PresetResults) -> Verdict {
    let m = r.run(RunName::Regular);
    match m.summary() {
        None => missing(m),
        Some(s) => verdict(format!("spread {:.2} ms", s.spread() * 1e3), s.is_regular()),
    }
}

fn period_is_about_0_8_s(r: &PresetResults) -> Verdict {
    let m = r.run(RunName::Regular);
    match m.summary() {
        None => missing(m),
        Some(s) => verdict(format!("{:.3} s", s.mean), (0.75..=0.85).contains(&s.mean)),
    }
}

fn pressures_are_80_over_140(r: &PresetResults) -> Verdict {
    let m = r.run(RunName::Regular);
    let sys = Summary::of(&m.beats.iter().map(|b| b.systolic_mmhg).collect::<Vec<_>>());
    let dia = Summary::of(&m.beats.iter().map(|b| b.diastolic_mmhg).collect::<Vec<_>>());
    match (sys, dia) {
        (Some(s), Some(d)) => verdict(
            format!("{:.1}/{:.1} mmHg", s.mean, d.mean),
            (s.mean - 140.0).abs() <= 5.0 && (d.mean - 80.0).abs() <= 5.0,
        ),
        _ => missing(m),
    }
}

/// The first non-regular swept θ_cNa lies in `onset_s`; the verdict shows the whole span.
fn onset_within(points: &[SweepPoint], onset_s: RangeInclusive<f64>) -> Verdict {
    match oscillating_span(points) {
        None => verdict("regular everywhere in 0–4 s".into(), false),
        Some((lo, hi)) => verdict(
            format!("non-regular from {lo:.2} s to {hi:.2} s"),
            onset_s.contains(&lo),
        ),
    }
}

fn onset_at_vna_1_65_is_the_papers(r: &PresetResults) -> Verdict {
    onset_within(r.sweep(Sweep::ThetaVna1_65s), 1.8..=2.2)
}

fn onset_at_vna_1_65_is_model_mds(r: &PresetResults) -> Verdict {
    match oscillating_span(r.sweep(Sweep::ThetaVna1_65s)) {
        None => verdict("no onset in 0–4 s".into(), false),
        Some((lo, _)) => verdict(format!("{lo:.2} s"), (2.0..=2.6).contains(&lo)),
    }
}

fn onset_at_vna_3_is_the_papers(r: &PresetResults) -> Verdict {
    onset_within(r.sweep(Sweep::ThetaVna3s), 0.4..=0.8)
}

/// At the swept θ_cNa nearest `theta_cna_s`, RR spans `min_s`–`max_s`, each within 0.05 s.
fn rr_range_near(points: &[SweepPoint], theta_cna_s: f64, min_s: f64, max_s: f64) -> Verdict {
    match at_value(points, theta_cna_s) {
        None => verdict("no data".into(), false),
        Some(s) => verdict(
            fmt_range(&s),
            (s.min - min_s).abs() <= 0.05 && (s.max - max_s).abs() <= 0.05,
        ),
    }
}

fn rr_range_at_cna_3_vna_1_65(r: &PresetResults) -> Verdict {
    rr_range_near(r.sweep(Sweep::ThetaVna1_65s), 3.0, 0.45, 1.1)
}

fn rr_range_at_cna_1_65_vna_3(r: &PresetResults) -> Verdict {
    rr_range_near(r.sweep(Sweep::ThetaVna3s), 1.65, 0.55, 0.9)
}

fn mayer_waves_last_about_10_s(r: &PresetResults) -> Verdict {
    let period = |m: &Measured| dominant_period_s(&m.beat_times_s(), &m.rr(), 40.0);
    let mayer = period(r.run(RunName::Mayer));
    let symmetric = period(r.run(RunName::OscillatingXi0s));
    verdict(
        format!(
            "{} (3/1.65), {} (3/3)",
            fmt_period(mayer, 1),
            fmt_period(symmetric, 1)
        ),
        mayer.is_some_and(|p| (7.0..=13.0).contains(&p)),
    )
}

fn regular_noise_broadens_to_normal(r: &PresetResults) -> Verdict {
    let noisy = r.run(RunName::RegularXi1s);
    let (Some(s0), Some(s)) = (r.run(RunName::RegularXi0s).summary(), noisy.summary()) else {
        return missing(noisy);
    };
    verdict(
        format!(
            "sd {:.1} ms (from {:.2}), kurtosis {:.2}, skewness {:.2}",
            s.sd * 1e3,
            s0.sd * 1e3,
            s.kurtosis,
            s.skewness
        ),
        s.sd >= 10.0 * s0.sd && s.sd >= 0.005 && near_normal(&s),
    )
}

fn oscillating_histogram_is_double_peaked(r: &PresetResults) -> Verdict {
    let m = r.run(RunName::OscillatingXi0s);
    match m.summary() {
        None => missing(m),
        Some(s) => verdict(
            format!("BC {:.2}", bimodality(&s)),
            !s.is_regular() && bimodality(&s) > BIMODAL_BC,
        ),
    }
}

fn oscillating_noise_flattens_the_peaks(r: &PresetResults) -> Verdict {
    let noisy = r.run(RunName::OscillatingXi1s);
    let (Some(s0), Some(s)) = (r.run(RunName::OscillatingXi0s).summary(), noisy.summary()) else {
        return missing(noisy);
    };
    verdict(
        format!(
            "BC {:.2} (from {:.2}), sd {:.0} ms (from {:.1})",
            bimodality(&s),
            bimodality(&s0),
            s.sd * 1e3,
            s0.sd * 1e3
        ),
        bimodality(&s) < bimodality(&s0),
    )
}

fn large_oscillating_noise_is_normal(r: &PresetResults) -> Verdict {
    let m = r.run(RunName::OscillatingXi1_5s);
    match m.summary() {
        None => missing(m),
        Some(s) => verdict(
            format!("kurtosis {:.2}, skewness {:.2}", s.kurtosis, s.skewness),
            near_normal(&s),
        ),
    }
}

fn per_step_noise_is_like_per_beat(r: &PresetResults) -> Verdict {
    let per_step = r.run(RunName::PerStep);
    let (Some(b), Some(s), Some(d)) = (
        r.run(RunName::RegularXi1s).summary(),
        per_step.summary(),
        r.run(RunName::RegularXi0s).summary(),
    ) else {
        return missing(per_step);
    };
    verdict(
        format!(
            "mean {:.3} vs {:.3} s; sd {:.1} ms per step, {:.1} ms per beat, {:.2} ms unperturbed",
            s.mean,
            b.mean,
            s.sd * 1e3,
            b.sd * 1e3,
            d.sd * 1e3
        ),
        means_agree(&b, &s, 0.02) && s.sd < 2.0 * b.sd && b.sd < 2.0 * s.sd,
    )
}

fn c_hat_vna_does_not_matter(r: &PresetResults) -> Verdict {
    let variant = r.run(RunName::OriginalCvna);
    match (r.run(RunName::Regular).summary(), variant.summary()) {
        (Some(a), Some(b)) => verdict(
            format!("{:.3} s vs {:.3} s with ĉ_vNa = 10", a.mean, b.mean),
            means_agree(&a, &b, 0.02) && b.is_regular(),
        ),
        _ => verdict(
            format!(
                "with ĉ_vNa = 10 the model diverges: {}",
                variant.failure.as_deref().unwrap_or("no beats")
            ),
            false,
        ),
    }
}

fn sweeps_do_not_diverge(r: &PresetResults) -> Verdict {
    let failed: Vec<f64> = Sweep::ALL
        .iter()
        .flat_map(|&which| r.sweep(which))
        .filter(|p| p.failure.is_some())
        .map(|p| p.value)
        .collect();
    match failed.first() {
        None => verdict("no divergence".into(), true),
        Some(first) => verdict(
            format!("{} runs diverged (θ_cNa from {first:.2} s)", failed.len()),
            false,
        ),
    }
}

#[cfg(test)]
mod tests;
