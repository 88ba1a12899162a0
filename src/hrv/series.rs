//! The input of an analysis: a series of beats, each its onset time and the RR interval that
//! ended at it.

/// Beats in time order: `time_s[i]` is the onset of beat i, `rr_ms[i]` the interval that ended at it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RrSeries {
    /// Beat onset times [s].
    pub time_s: Vec<f64>,
    /// RR intervals ending at each beat [ms].
    pub rr_ms: Vec<f64>,
}
