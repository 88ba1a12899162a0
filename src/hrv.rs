//! Heart-rate-variability (HRV) analysis of an RR-interval series: the standard short-term panel
//! (time domain, frequency domain, nonlinear) and Lipponen & Tarvainen (2019) artefact
//! detection and correction.
//!
//! Like [`crate::model`], this module is pure: no ROS, no files, no clocks. The live `hrv` node
//! ([`crate::ros`]) and the offline `sh_cardio hrv --input` command both feed it beats and
//! publish or write what it returns.
//!
//! ## Layout
//! | module | owns |
//! |---|---|
//! | [`series`] | the input: beats (onset time, RR interval) and what makes one unusable |
//! | [`method`] | how the numbers are computed (interpolation, detrending, PSD estimator, DFA scales, entropy), with the NeuroKit2-compatible and Task Force presets |
//! | [`metrics`] | the result: every metric as a value or the reason it was not computed |
//! | [`time_domain`] | mean RR, SDNN, RMSSD, SDSD, pNN50, pNN20, heart rate |
//! | [`frequency`] | resampling, detrending, the PSD and the band powers |
//! | [`nonlinear`] | Poincaré SD1/SD2, DFA α1/α2, sample entropy |
//! | [`artefacts`] | Lipponen & Tarvainen detection and correction |
//! | [`regime`] | what an RR series does, read as a bifurcation diagram reads it: regular, periodic-k, irregular (the regime maps and the ward monitor share it) |
//! | [`schedule`] | when a stream is analysed: the update grid in the source's time, shared by the live node and the offline command |
//! | [`window`] | the sliding window a live stream fills: gaps, restarts, refused beats, counts |
//!
//! Units: RR-derived quantities are in milliseconds (`_ms`, `_ms2`) as every HRV toolbox reports
//! them; times and frequencies in seconds and hertz (`_s`, `_hz`).

pub mod artefacts;
pub mod frequency;
pub mod method;
pub mod metrics;
pub mod nonlinear;
pub mod regime;
pub mod schedule;
pub mod series;
pub mod time_domain;
pub mod window;

pub use method::Method;
pub use metrics::{HrvMetrics, Metric, NotComputed};
pub use series::{RrSeries, SeriesError};

/// The full panel of `series` computed by `method`. Never fails: a metric the series cannot
/// support is `Err(NotComputed::…)` with the reason, and a series that fails
/// [`RrSeries::check`] (non-finite or non-positive RR, onsets not increasing) gets every metric
/// `Err(NotComputed::Undefined)`; check it first to report why.
pub fn analyse(series: &RrSeries, method: &Method) -> HrvMetrics {
    if series.check().is_err() {
        return none(NotComputed::Undefined);
    }
    let t = time_domain::time_domain(series, method);
    let f = frequency::frequency_domain(series, method);
    let n = nonlinear::nonlinear(series, method);
    HrvMetrics {
        mean_rr_ms: t.mean_rr_ms,
        sdnn_ms: t.sdnn_ms,
        rmssd_ms: t.rmssd_ms,
        sdsd_ms: t.sdsd_ms,
        pnn50_percent: t.pnn50_percent,
        pnn20_percent: t.pnn20_percent,
        mean_hr_bpm: t.mean_hr_bpm,
        sd_hr_bpm: t.sd_hr_bpm,
        vlf_power_ms2: f.vlf_power_ms2,
        lf_power_ms2: f.lf_power_ms2,
        hf_power_ms2: f.hf_power_ms2,
        total_power_ms2: f.total_power_ms2,
        lf_hf_ratio: f.lf_hf_ratio,
        lf_nu: f.lf_nu,
        hf_nu: f.hf_nu,
        lf_peak_hz: f.lf_peak_hz,
        hf_peak_hz: f.hf_peak_hz,
        sd1_ms: n.sd1_ms,
        sd2_ms: n.sd2_ms,
        sd1_sd2_ratio: n.sd1_sd2_ratio,
        dfa_alpha1: n.dfa_alpha1,
        dfa_alpha2: n.dfa_alpha2,
        sample_entropy: n.sample_entropy,
    }
}

/// Every metric not computed for the same reason.
fn none(reason: NotComputed) -> HrvMetrics {
    HrvMetrics {
        mean_rr_ms: Err(reason),
        sdnn_ms: Err(reason),
        rmssd_ms: Err(reason),
        sdsd_ms: Err(reason),
        pnn50_percent: Err(reason),
        pnn20_percent: Err(reason),
        mean_hr_bpm: Err(reason),
        sd_hr_bpm: Err(reason),
        vlf_power_ms2: Err(reason),
        lf_power_ms2: Err(reason),
        hf_power_ms2: Err(reason),
        total_power_ms2: Err(reason),
        lf_hf_ratio: Err(reason),
        lf_nu: Err(reason),
        hf_nu: Err(reason),
        lf_peak_hz: Err(reason),
        hf_peak_hz: Err(reason),
        sd1_ms: Err(reason),
        sd2_ms: Err(reason),
        sd1_sd2_ratio: Err(reason),
        dfa_alpha1: Err(reason),
        dfa_alpha2: Err(reason),
        sample_entropy: Err(reason),
    }
}
