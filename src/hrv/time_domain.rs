//! Time-domain measures: mean RR, SDNN, RMSSD, SDSD, pNN50, pNN20, heart rate; and the
//! successive differences that RMSSD, SDSD, pNNx and Poincaré share.
//!
//! Definitions are NeuroKit2's `hrv_time` (sample standard deviations, n − 1); the pNNx
//! denominator is the method's ([`PnnDenominator`]).

use super::method::{Method, PnnDenominator};
use super::metrics::{Metric, NotComputed};
use super::series::RrSeries;

/// Fewest beats for a mean (mean RR, mean HR).
pub const MIN_BEATS_MEAN: usize = 1;
/// Fewest beats for a standard deviation (SDNN, SD HR).
pub const MIN_BEATS_SD: usize = 2;
/// Fewest successive differences for RMSSD and pNNx.
pub const MIN_DIFFS_RMS: usize = 1;
/// Fewest successive differences for SDSD (a sample standard deviation).
pub const MIN_DIFFS_SD: usize = 2;

/// The time-domain part of the panel.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeDomain {
    /// Mean RR [ms].
    pub mean_rr_ms: Metric,
    /// SDNN [ms].
    pub sdnn_ms: Metric,
    /// RMSSD [ms].
    pub rmssd_ms: Metric,
    /// SDSD [ms].
    pub sdsd_ms: Metric,
    /// pNN50 [%].
    pub pnn50_percent: Metric,
    /// pNN20 [%].
    pub pnn20_percent: Metric,
    /// Mean of 60 000 / RR [1/min].
    pub mean_hr_bpm: Metric,
    /// Sample SD of 60 000 / RR [1/min].
    pub sd_hr_bpm: Metric,
}

/// Pairs (RR[i−1], RR[i]) of beats that directly follow each other [ms]. When no pair is
/// successive (every beat after a gap) all pairs are used, as NeuroKit2 then does.
pub fn successive_pairs(series: &RrSeries, method: &Method) -> Vec<(f64, f64)> {
    let all = || (1..series.len()).map(|i| (series.rr_ms[i - 1], series.rr_ms[i]));
    let kept: Vec<(f64, f64)> = (1..series.len())
        .filter(|&i| series.is_successive(i, method.successive_tolerance_ms))
        .map(|i| (series.rr_ms[i - 1], series.rr_ms[i]))
        .collect();
    if kept.is_empty() {
        all().collect()
    } else {
        kept
    }
}

/// Mean of `values` (caller guarantees at least one).
pub(crate) fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

/// Sample standard deviation (n − 1), two-pass (caller guarantees at least two).
pub(crate) fn sample_sd(values: &[f64]) -> f64 {
    let m = mean(values);
    let ss: f64 = values.iter().map(|v| (v - m) * (v - m)).sum();
    (ss / (values.len() - 1) as f64).sqrt()
}

fn need(have: usize, need: usize) -> Result<(), NotComputed> {
    if have < need {
        Err(NotComputed::TooFewBeats { have, need })
    } else {
        Ok(())
    }
}

/// The time-domain measures of `series`.
pub fn time_domain(series: &RrSeries, method: &Method) -> TimeDomain {
    let rr = &series.rr_ms;
    let n = rr.len();
    let hr: Vec<f64> = rr.iter().map(|r| 60_000.0 / r).collect();
    let diffs: Vec<f64> = successive_pairs(series, method)
        .iter()
        .map(|(a, b)| b - a)
        .collect();
    // a pair needs two beats: report shortfalls in beats
    let diff_need = |k: usize| need(diffs.len(), k).map_err(|_| too_few(n, k + 1));
    let pnn = |threshold_ms: f64| -> Metric {
        diff_need(MIN_DIFFS_RMS)?;
        let over = diffs.iter().filter(|d| d.abs() > threshold_ms).count();
        let denominator = match method.pnn_denominator {
            PnnDenominator::Differences => diffs.len(),
            PnnDenominator::DifferencesPlusOne => diffs.len() + 1,
        };
        Ok(over as f64 / denominator as f64 * 100.0)
    };
    TimeDomain {
        mean_rr_ms: need(n, MIN_BEATS_MEAN).map(|_| mean(rr)),
        sdnn_ms: need(n, MIN_BEATS_SD).map(|_| sample_sd(rr)),
        rmssd_ms: diff_need(MIN_DIFFS_RMS)
            .map(|_| (diffs.iter().map(|d| d * d).sum::<f64>() / diffs.len() as f64).sqrt()),
        sdsd_ms: diff_need(MIN_DIFFS_SD).map(|_| sample_sd(&diffs)),
        pnn50_percent: pnn(50.0),
        pnn20_percent: pnn(20.0),
        mean_hr_bpm: need(n, MIN_BEATS_MEAN).map(|_| mean(&hr)),
        sd_hr_bpm: need(n, MIN_BEATS_SD).map(|_| sample_sd(&hr)),
    }
}

fn too_few(have: usize, need: usize) -> NotComputed {
    NotComputed::TooFewBeats { have, need }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(rr: &[f64]) -> RrSeries {
        RrSeries::from_rr_ms(rr.to_vec()).unwrap()
    }

    #[test]
    fn alternating_intervals_give_known_values() {
        // 800, 900, 800, 900: differences ±100 ms, all over 50 ms
        let s = series(&[800.0, 900.0, 800.0, 900.0]);
        let td = time_domain(&s, &Method::task_force());
        assert_eq!(td.mean_rr_ms, Ok(850.0));
        assert!((td.sdnn_ms.unwrap() - (10_000.0_f64 / 3.0).sqrt()).abs() < 1e-9);
        assert!((td.rmssd_ms.unwrap() - 100.0).abs() < 1e-9);
        assert!((td.sdsd_ms.unwrap() - (40_000.0_f64 / 3.0).sqrt()).abs() < 1e-9);
        assert_eq!(td.pnn50_percent, Ok(100.0));
        // NeuroKit2 divides by the differences plus one
        let nk = time_domain(&s, &Method::neurokit2());
        assert_eq!(nk.pnn50_percent, Ok(75.0));
    }

    #[test]
    fn constant_intervals_have_zero_variability() {
        let td = time_domain(&series(&[1000.0; 10]), &Method::neurokit2());
        assert_eq!(td.sdnn_ms, Ok(0.0));
        assert_eq!(td.rmssd_ms, Ok(0.0));
        assert_eq!(td.mean_hr_bpm, Ok(60.0));
        assert_eq!(td.sd_hr_bpm, Ok(0.0));
        assert_eq!(td.pnn20_percent, Ok(0.0));
    }

    #[test]
    fn one_beat_has_a_mean_but_no_spread() {
        let td = time_domain(&series(&[1000.0]), &Method::neurokit2());
        assert_eq!(td.mean_rr_ms, Ok(1000.0));
        assert_eq!(
            td.sdnn_ms,
            Err(NotComputed::TooFewBeats { have: 1, need: 2 })
        );
        assert_eq!(
            td.sdsd_ms,
            Err(NotComputed::TooFewBeats { have: 1, need: 3 })
        );
        let empty = time_domain(&RrSeries::default(), &Method::neurokit2());
        assert!(empty.mean_rr_ms.is_err());
    }

    #[test]
    fn a_difference_across_a_gap_is_left_out() {
        // beat 2 follows a removed beat: its onset is 1550 ms after beat 1, its RR 700 ms
        let s = RrSeries::from_beats(vec![1.0, 1.85, 3.4, 4.2], vec![800.0, 850.0, 700.0, 800.0])
            .unwrap();
        let td = time_domain(&s, &Method::task_force());
        // kept: 800→850 (+50) and 700→800 (+100); 850→700 spans the gap
        assert!((td.rmssd_ms.unwrap() - (12_500.0_f64 / 2.0).sqrt()).abs() < 1e-9);
    }
}
