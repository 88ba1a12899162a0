//! The input of an analysis: a series of beats, each its onset time and the RR interval that
//! ended at it.

/// Beats in time order: `time_s[i]` is the onset of beat i, `rr_ms[i]` the interval that ended at it.
///
/// A beat whose onset is not `rr_ms[i]` after the previous onset follows a gap (a removed or
/// lost beat): its successive difference is left out of RMSSD, SDSD, pNNx and Poincaré, as
/// NeuroKit2 does. Build one with [`RrSeries::from_rr_ms`] or [`RrSeries::from_beats`], which
/// check it; [`crate::hrv::analyse`] reports every metric as undefined for a series that fails
/// [`RrSeries::check`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RrSeries {
    /// Beat onset times [s].
    pub time_s: Vec<f64>,
    /// RR intervals ending at each beat [ms].
    pub rr_ms: Vec<f64>,
}

/// Why a series is unusable. Indices are beat positions in the series.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SeriesError {
    /// The two columns have different lengths.
    #[error("{times} onset times but {intervals} RR intervals")]
    LengthMismatch {
        /// Onset times given.
        times: usize,
        /// RR intervals given.
        intervals: usize,
    },
    /// An RR interval is NaN, infinite, zero or negative.
    #[error("RR interval {index} is {rr_ms} ms; it must be a positive finite number")]
    BadInterval {
        /// Beat position.
        index: usize,
        /// The value [ms].
        rr_ms: f64,
    },
    /// An onset time is NaN or infinite.
    #[error("onset time {index} is {time_s} s; it must be finite")]
    BadTime {
        /// Beat position.
        index: usize,
        /// The value [s].
        time_s: f64,
    },
    /// An onset is not after the one before it.
    #[error("beat {index} at {time_s} s is not after beat {} at {previous_s} s", index - 1)]
    NotIncreasing {
        /// Beat position.
        index: usize,
        /// Its onset [s].
        time_s: f64,
        /// The previous onset [s].
        previous_s: f64,
    },
}

impl RrSeries {
    /// A series of consecutive beats (no gaps): onset i is the sum of the intervals up to and
    /// including i [s], so the first beat is at `rr_ms[0]` / 1000.
    pub fn from_rr_ms(rr_ms: Vec<f64>) -> Result<RrSeries, SeriesError> {
        let mut t_s = 0.0;
        let time_s = rr_ms
            .iter()
            .map(|rr| {
                t_s += rr / 1000.0;
                t_s
            })
            .collect();
        RrSeries::from_beats(time_s, rr_ms)
    }

    /// A series of beats with their own onset times (gaps allowed), checked.
    pub fn from_beats(time_s: Vec<f64>, rr_ms: Vec<f64>) -> Result<RrSeries, SeriesError> {
        let series = RrSeries { time_s, rr_ms };
        series.check()?;
        Ok(series)
    }

    /// Whether every interval is positive and finite and the onsets strictly increase.
    pub fn check(&self) -> Result<(), SeriesError> {
        if self.time_s.len() != self.rr_ms.len() {
            return Err(SeriesError::LengthMismatch {
                times: self.time_s.len(),
                intervals: self.rr_ms.len(),
            });
        }
        check_intervals(&self.rr_ms)?;
        for (index, &time_s) in self.time_s.iter().enumerate() {
            if !time_s.is_finite() {
                return Err(SeriesError::BadTime { index, time_s });
            }
            if index > 0 && time_s <= self.time_s[index - 1] {
                return Err(SeriesError::NotIncreasing {
                    index,
                    time_s,
                    previous_s: self.time_s[index - 1],
                });
            }
        }
        Ok(())
    }

    /// Beats in the series.
    pub fn len(&self) -> usize {
        self.rr_ms.len()
    }

    /// Whether there are no beats.
    pub fn is_empty(&self) -> bool {
        self.rr_ms.is_empty()
    }

    /// From the first onset to the last [s] (0 for fewer than two beats).
    pub fn duration_s(&self) -> f64 {
        match (self.time_s.first(), self.time_s.last()) {
            (Some(first), Some(last)) => last - first,
            _ => 0.0,
        }
    }

    /// The time the intervals span [s]: from the start of the first interval (its onset minus
    /// its RR) to the last onset. A window of `window_s` holding the beats whose onsets fall in
    /// it spans about `window_s`, where [`RrSeries::duration_s`] is one interval short; the
    /// band minima are judged on this, so a 60-s window can report HF.
    pub fn covered_s(&self) -> f64 {
        match (self.time_s.first(), self.rr_ms.first(), self.time_s.last()) {
            (Some(first), Some(rr_ms), Some(last)) => last - (first - rr_ms / 1000.0),
            _ => 0.0,
        }
    }

    /// Whether beat `i` (≥ 1) directly follows beat `i − 1`: its onset is its RR after the
    /// previous onset, within `tolerance_ms`.
    pub fn is_successive(&self, i: usize, tolerance_ms: f64) -> bool {
        let gap_ms = (self.time_s[i] - self.time_s[i - 1]) * 1000.0;
        (gap_ms - self.rr_ms[i]).abs() <= tolerance_ms
    }
}

/// Every interval a positive finite number [ms] (the part of [`RrSeries::check`] a bare
/// interval list, without onsets, can fail).
pub fn check_intervals(rr_ms: &[f64]) -> Result<(), SeriesError> {
    match rr_ms.iter().position(|&rr| !(rr.is_finite() && rr > 0.0)) {
        Some(index) => Err(SeriesError::BadInterval {
            index,
            rr_ms: rr_ms[index],
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn consecutive_intervals_get_cumulative_onsets() {
        let s = RrSeries::from_rr_ms(vec![800.0, 1000.0, 900.0]).unwrap();
        assert_eq!(s.time_s, vec![0.8, 1.8, 2.7]);
        assert!((s.duration_s() - 1.9).abs() < 1e-12);
        assert!((s.covered_s() - (1.9 + s.rr_ms[0] / 1000.0)).abs() < 1e-12);
        assert!(s.is_successive(1, 10.0) && s.is_successive(2, 10.0));
    }

    #[test]
    fn a_removed_beat_breaks_succession() {
        let s = RrSeries::from_beats(vec![1.0, 1.8, 3.4], vec![800.0, 800.0, 800.0]).unwrap();
        assert!(s.is_successive(1, 10.0));
        assert!(!s.is_successive(2, 10.0));
    }

    #[test]
    fn bad_series_are_refused_with_the_beat_and_the_value() {
        assert!(matches!(
            RrSeries::from_rr_ms(vec![800.0, f64::NAN]),
            Err(SeriesError::BadInterval { index: 1, rr_ms }) if rr_ms.is_nan()
        ));
        assert!(matches!(
            RrSeries::from_rr_ms(vec![800.0, -1.0]),
            Err(SeriesError::BadInterval { index: 1, .. })
        ));
        assert!(matches!(
            RrSeries::from_rr_ms(vec![0.0]),
            Err(SeriesError::BadInterval { index: 0, .. })
        ));
        assert_eq!(
            RrSeries::from_beats(vec![1.0, 1.0], vec![800.0, 800.0]),
            Err(SeriesError::NotIncreasing {
                index: 1,
                time_s: 1.0,
                previous_s: 1.0
            })
        );
        assert_eq!(
            RrSeries::from_beats(vec![1.0], vec![800.0, 800.0]),
            Err(SeriesError::LengthMismatch {
                times: 1,
                intervals: 2
            })
        );
        assert!(matches!(
            RrSeries::from_beats(vec![f64::INFINITY], vec![800.0]),
            Err(SeriesError::BadTime { index: 0, .. })
        ));
    }
}
