//! Probability histograms of RR intervals (the paper's Figs. histrr, hista, histd), and the
//! reader for real RR series in the one-value-per-line format of PhysioNet's nsr2db as
//! redistributed by RHRV (first line: time of the first beat, an offset, not an interval).

use std::path::Path;

use super::BatchError;

/// Real RR intervals outside this range (s) are artefacts or ectopic beats and are dropped,
/// as the data's README recommends.
pub const REAL_RR_RANGE_S: (f64, f64) = (0.3, 2.0);

/// Most bins of one histogram: ten times the pixels across a figure's panel, so every bin a
/// figure can show fits, and a count array is never sized by a typo (`--bins 4000000000`).
pub const MAX_BINS: usize = 10_000;

/// A histogram normalised to probabilities (bin counts / total), over equal-width bins.
#[derive(Debug, Clone, PartialEq)]
pub struct Histogram {
    /// `bins + 1` edges, s.
    pub bin_edges: Vec<f64>,
    /// Probability of each bin; sums to 1.
    pub probability: Vec<f64>,
    /// Values counted.
    pub count: usize,
}

impl Histogram {
    /// The histogram of `values` in `bins` equal bins over `range` (default: the values' own
    /// min..max, widened by half a millisecond when all values are equal). Values outside the
    /// range are not counted.
    pub fn of(
        values: &[f64],
        bins: usize,
        range: Option<(f64, f64)>,
    ) -> Result<Histogram, BatchError> {
        if bins == 0 {
            return Err(BatchError::Invalid(
                "a histogram needs at least one bin".into(),
            ));
        }
        BatchError::check_range("bins", bins as f64, (1.0, MAX_BINS as f64), false)?;
        let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        if finite.is_empty() {
            return Err(BatchError::Invalid(
                "no finite values to make a histogram of".into(),
            ));
        }
        let (mut lo, mut hi) = range.unwrap_or_else(|| {
            finite
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                })
        });
        if hi - lo < 1e-3 {
            let mid = 0.5 * (lo + hi);
            (lo, hi) = (mid - 5e-4, mid + 5e-4);
        }
        let width = (hi - lo) / bins as f64;
        let mut counts = vec![0usize; bins];
        let mut total = 0;
        for v in finite {
            if v < lo || v > hi {
                continue;
            }
            let i = (((v - lo) / width) as usize).min(bins - 1);
            counts[i] += 1;
            total += 1;
        }
        if total == 0 {
            return Err(BatchError::Invalid(format!(
                "no values inside {lo} ..= {hi}"
            )));
        }
        Ok(Histogram {
            bin_edges: (0..=bins).map(|i| lo + i as f64 * width).collect(),
            probability: counts.iter().map(|&c| c as f64 / total as f64).collect(),
            count: total,
        })
    }
}

/// Real RR intervals read from `path`, and how many lines were dropped as outside
/// [`REAL_RR_RANGE_S`].
#[derive(Debug, Clone, PartialEq)]
pub struct RealRr {
    /// Kept intervals, s.
    pub rr_s: Vec<f64>,
    /// Intervals outside the plausible range.
    pub dropped: usize,
}

/// Reads a one-value-per-line RR file (first line an offset, dropped), keeping intervals inside
/// [`REAL_RR_RANGE_S`]. The parsing is [`crate::hrv_files::rr_text::intervals`], the reader of
/// `sh_cardio hrv --input`.
pub fn read_real_rr(path: &Path) -> Result<RealRr, BatchError> {
    use crate::hrv_files::{rr_text, HrvFileError};
    let text = std::fs::read_to_string(path).map_err(BatchError::io(path))?;
    let parsed = rr_text::intervals(path, &text).map_err(|e| match e {
        HrvFileError::Malformed {
            line, text, reason, ..
        } => BatchError::Parse {
            path: path.into(),
            line,
            reason: format!("`{text}`: {reason}"),
        },
        other => BatchError::Parse {
            path: path.into(),
            line: 1,
            reason: other.to_string(),
        },
    })?;
    let (rr_s, dropped): (Vec<f64>, Vec<f64>) = parsed
        .rr_s
        .iter()
        .map(|&(_, rr)| rr)
        .partition(|rr| (REAL_RR_RANGE_S.0..=REAL_RR_RANGE_S.1).contains(rr));
    if rr_s.is_empty() {
        return Err(BatchError::Parse {
            path: path.into(),
            line: 1,
            reason: "no RR intervals between 0.3 and 2 s".into(),
        });
    }
    Ok(RealRr {
        rr_s,
        dropped: dropped.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn probabilities_sum_to_one_and_land_in_the_right_bins() {
        let h = Histogram::of(&[0.1, 0.2, 0.2, 0.9, 1.0], 9, Some((0.1, 1.0))).unwrap();
        assert_eq!(h.bin_edges.len(), 10);
        assert!((h.probability.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert_eq!(h.probability[0], 0.2);
        assert_eq!(h.probability[1], 0.4); // 0.2 falls on the edge between bins 0 and 1
        assert_eq!(h.probability[8], 0.4); // 0.9 and the range end 1.0
        assert_eq!(h.count, 5);
    }

    #[test]
    fn a_single_valued_series_gets_a_narrow_range() {
        let h = Histogram::of(&[0.8; 10], 4, None).unwrap();
        assert!((h.bin_edges[0] - 0.7995).abs() < 1e-12);
        assert_eq!(h.probability.iter().filter(|&&p| p > 0.0).count(), 1);
        assert!(Histogram::of(&[], 4, None).is_err());
        assert!(Histogram::of(&[1.0], 0, None).is_err());
        assert!(matches!(
            Histogram::of(&[1.0], usize::MAX, None),
            Err(BatchError::OutOfRange { name: "bins", .. })
        ));
    }

    #[test]
    fn real_rr_drops_the_offset_line_and_artefacts() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("rr.txt");
        std::fs::write(&path, "225.797\n0.695\n0.711\n3.5\n0.1\n0.703\n").unwrap();
        let real = read_real_rr(&path).unwrap();
        assert_eq!(real.rr_s, vec![0.695, 0.711, 0.703]);
        assert_eq!(real.dropped, 2);
        std::fs::write(&path, "225.797\n0.695\nx\n").unwrap();
        let err = read_real_rr(&path).unwrap_err().to_string();
        assert!(err.contains("rr.txt:3:"), "{err}");
    }
}
