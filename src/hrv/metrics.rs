//! What an analysis returns: every metric of the panel, each either a number or the reason it
//! was not computed. A window that cannot support a metric (too few beats, a band longer than
//! the window) says so; it never gets a made-up number.

/// Why a metric has no value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NotComputed {
    /// The window holds fewer usable beats than the metric needs.
    TooFewBeats { have: usize, need: usize },
    /// The window is shorter than the metric's minimum (Task Force: about 1 min for HF,
    /// 2 min for LF) [s].
    WindowTooShort { have_s: f64, need_s: f64 },
    /// The metric is undefined for this data (a ratio with a zero denominator, a zero-variance
    /// series, no template matches in sample entropy).
    Undefined,
    /// The method in use does not compute it (e.g. DFA α2 when the window is too short for its scales).
    NotRequested,
}

impl NotComputed {
    /// A short stable code for messages and CSV (`too_few_beats`, `window_too_short`,
    /// `undefined`, `not_requested`).
    pub fn code(&self) -> &'static str {
        match self {
            NotComputed::TooFewBeats { .. } => "too_few_beats",
            NotComputed::WindowTooShort { .. } => "window_too_short",
            NotComputed::Undefined => "undefined",
            NotComputed::NotRequested => "not_requested",
        }
    }
}

/// One metric: its value, or why there is none. A value is always finite.
pub type Metric = Result<f64, NotComputed>;

/// The full HRV panel of one window.
#[derive(Debug, Clone, PartialEq)]
pub struct HrvMetrics {
    // --- time domain ---
    /// Mean of the normal-to-normal intervals [ms].
    pub mean_rr_ms: Metric,
    /// Standard deviation of the NN intervals (sample, n − 1) [ms].
    pub sdnn_ms: Metric,
    /// Root mean square of successive differences [ms].
    pub rmssd_ms: Metric,
    /// Standard deviation of successive differences [ms].
    pub sdsd_ms: Metric,
    /// Percentage of successive differences over 50 ms [%].
    pub pnn50_percent: Metric,
    /// Percentage of successive differences over 20 ms [%].
    pub pnn20_percent: Metric,
    /// Mean instantaneous heart rate 60 000 / RR [1/min].
    pub mean_hr_bpm: Metric,
    /// Standard deviation of the instantaneous heart rate [1/min].
    pub sd_hr_bpm: Metric,
    // --- frequency domain (Task Force bands) ---
    /// Power below 0.04 Hz [ms²].
    pub vlf_power_ms2: Metric,
    /// Power in 0.04-0.15 Hz [ms²].
    pub lf_power_ms2: Metric,
    /// Power in 0.15-0.4 Hz [ms²].
    pub hf_power_ms2: Metric,
    /// Power up to 0.4 Hz [ms²].
    pub total_power_ms2: Metric,
    /// LF / HF (dimensionless).
    pub lf_hf_ratio: Metric,
    /// LF / (LF + HF) × 100 [n.u.].
    pub lf_nu: Metric,
    /// HF / (LF + HF) × 100 [n.u.].
    pub hf_nu: Metric,
    /// Frequency of the PSD maximum in LF [Hz].
    pub lf_peak_hz: Metric,
    /// Frequency of the PSD maximum in HF [Hz].
    pub hf_peak_hz: Metric,
    // --- nonlinear ---
    /// Poincaré SD1 (short-term) [ms].
    pub sd1_ms: Metric,
    /// Poincaré SD2 (long-term) [ms].
    pub sd2_ms: Metric,
    /// SD1 / SD2 (dimensionless).
    pub sd1_sd2_ratio: Metric,
    /// DFA short-term scaling exponent α1 (dimensionless).
    pub dfa_alpha1: Metric,
    /// DFA long-term scaling exponent α2 (dimensionless).
    pub dfa_alpha2: Metric,
    /// Sample entropy (dimensionless).
    pub sample_entropy: Metric,
}
