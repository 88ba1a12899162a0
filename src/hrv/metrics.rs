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

/// One metric of [`HrvMetrics`] as a table row: its field name (also its CSV column and its
/// name in a `not_computed` list), its unit, and how to read it. [`FIELDS`] lists them all in
/// struct order, so every writer of metrics (the offline CSV, the live node's `not_computed`
/// names) draws the names from one place.
#[derive(Debug, Clone, Copy)]
pub struct MetricField {
    /// The struct field name, e.g. `"rmssd_ms"`.
    pub name: &'static str,
    /// Unit as printed in docs and summaries (`"ms"`, `"ms²"`, `"Hz"`, `"%"`, `"n.u."`,
    /// `"1/min"`, `""` for dimensionless).
    pub unit: &'static str,
    /// Reads this metric from a result.
    pub get: fn(&HrvMetrics) -> Metric,
}

macro_rules! metric_fields {
    ($($name:ident : $unit:expr),* $(,)?) => {
        /// Every metric of [`HrvMetrics`], in struct order.
        pub const FIELDS: &[MetricField] = &[
            $(MetricField { name: stringify!($name), unit: $unit, get: |m| m.$name },)*
        ];
        // Fails to compile when a field is added to `HrvMetrics` but not to the table above.
        const _: fn(&HrvMetrics) = |m| {
            let HrvMetrics { $($name: _,)* } = m;
        };
    };
}

metric_fields! {
    mean_rr_ms: "ms",
    sdnn_ms: "ms",
    rmssd_ms: "ms",
    sdsd_ms: "ms",
    pnn50_percent: "%",
    pnn20_percent: "%",
    mean_hr_bpm: "1/min",
    sd_hr_bpm: "1/min",
    vlf_power_ms2: "ms²",
    lf_power_ms2: "ms²",
    hf_power_ms2: "ms²",
    total_power_ms2: "ms²",
    lf_hf_ratio: "",
    lf_nu: "n.u.",
    hf_nu: "n.u.",
    lf_peak_hz: "Hz",
    hf_peak_hz: "Hz",
    sd1_ms: "ms",
    sd2_ms: "ms",
    sd1_sd2_ratio: "",
    dfa_alpha1: "",
    dfa_alpha2: "",
    sample_entropy: "",
}

/// The metrics of `metrics` that have no value, as `(field name, reason)` in [`FIELDS`] order.
pub fn not_computed(metrics: &HrvMetrics) -> Vec<(&'static str, NotComputed)> {
    FIELDS
        .iter()
        .filter_map(|f| (f.get)(metrics).err().map(|why| (f.name, why)))
        .collect()
}

#[cfg(test)]
mod field_table_tests {
    use super::*;

    #[test]
    fn the_table_names_every_field_once_and_reads_the_named_field() {
        let mut names: Vec<&str> = FIELDS.iter().map(|f| f.name).collect();
        assert_eq!(names.len(), 23);
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), 23);
        let all_missing = NotComputed::TooFewBeats { have: 0, need: 2 };
        let mut m = HrvMetrics {
            mean_rr_ms: Err(all_missing),
            sdnn_ms: Err(all_missing),
            rmssd_ms: Err(all_missing),
            sdsd_ms: Err(all_missing),
            pnn50_percent: Err(all_missing),
            pnn20_percent: Err(all_missing),
            mean_hr_bpm: Err(all_missing),
            sd_hr_bpm: Err(all_missing),
            vlf_power_ms2: Err(all_missing),
            lf_power_ms2: Err(all_missing),
            hf_power_ms2: Err(all_missing),
            total_power_ms2: Err(all_missing),
            lf_hf_ratio: Err(all_missing),
            lf_nu: Err(all_missing),
            hf_nu: Err(all_missing),
            lf_peak_hz: Err(all_missing),
            hf_peak_hz: Err(all_missing),
            sd1_ms: Err(all_missing),
            sd2_ms: Err(all_missing),
            sd1_sd2_ratio: Err(all_missing),
            dfa_alpha1: Err(all_missing),
            dfa_alpha2: Err(all_missing),
            sample_entropy: Err(all_missing),
        };
        m.rmssd_ms = Ok(42.0);
        let rmssd = FIELDS.iter().find(|f| f.name == "rmssd_ms").unwrap();
        assert_eq!((rmssd.get)(&m), Ok(42.0));
        let missing = not_computed(&m);
        assert_eq!(missing.len(), 22);
        assert!(missing.iter().all(|(name, _)| *name != "rmssd_ms"));
    }
}
