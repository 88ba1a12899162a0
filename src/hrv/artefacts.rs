//! Artefact detection and correction of an RR series: Lipponen & Tarvainen (2019), "A robust
//! algorithm for heart rate variability time series artefact correction using novel beat
//! classification" (J Med Eng Technol 43(3):173-181), the method behind Kubios and NeuroKit2's
//! `signal_fixpeaks(method="kubios")`, reproduced as NeuroKit2 0.3.0 implements it so that the
//! same beats are flagged and moved.
//!
//! ## How an RR series maps onto NeuroKit2's peaks
//! NeuroKit2 works on peak sample indices at a sampling rate. A series is mapped the way
//! `nk.intervals_to_peaks(rr_ms, intervals_time=time_s, sampling_rate)` maps it: one peak per
//! beat onset plus a leading peak at `time_s[0] - rr_ms[0] / 1000` (where the first interval
//! began), each `round_half_even(t * sampling_rate)` (default 1000 Hz, i.e. whole
//! milliseconds). NeuroKit2's peak index `k ≥ 1` is beat `k - 1` of the series; index 0 is the
//! leading peak ([`Artefacts::leading`]). [`detect`] on bare intervals takes the onsets as the
//! cumulative sum of the intervals in seconds, as `intervals_to_peaks(rr_ms)` does.
//!
//! Decisions (classes, corrections, the iteration) are made on those integer peaks exactly as
//! NeuroKit2 makes them. The corrected series then gives untouched beats their exact input
//! times and intervals back; only inserted or moved beats sit on the sample grid (where
//! NeuroKit2 truncates them). A series without artefacts comes back unchanged.
//!
//! A series with gaps (lost beats: `time_s` steps that differ from `rr_ms` by more than 10 ms,
//! NeuroKit2's own rule, see [`crate::hrv::window::segments`]) is corrected segment by segment:
//! a gap is not an artefact. Segments shorter than [`MIN_INTERVALS`] are passed through.

mod classify;
mod fix;
mod rolling;

pub use classify::Subspaces;

use std::ops::Range;

use thiserror::Error;

use super::series::{self, RrSeries, SeriesError};
use super::window::segments;
use classify::{Found, Scratch};
use fix::Peak;

/// The fewest intervals a segment needs: NeuroKit2's classification stops two peaks before
/// the end and its reflect padding needs three; with four intervals (five peaks) every pass is
/// defined.
pub const MIN_INTERVALS: usize = 4;

/// The method's parameters; [`Default`] is NeuroKit2 0.3.0's `signal_fixpeaks` (and the
/// paper's).
#[derive(Debug, Clone, PartialEq)]
pub struct ArtefactConfig {
    /// Slope of the ectopic decision lines in subspace S11/S12 (paper: c1 = 0.13).
    pub c1: f64,
    /// Offset of the ectopic decision lines (paper: c2 = 0.17).
    pub c2: f64,
    /// Threshold factor on the quartile deviation (paper: α = 5.2).
    pub alpha: f64,
    /// Width of the centred window of the time-varying thresholds [beats] (paper: 91).
    pub threshold_window_beats: usize,
    /// Width of the centred median filter of the mRR series [beats] (paper: 11).
    pub median_window_beats: usize,
    /// The sample grid peaks are put on [Hz] (NeuroKit2's default 1000, i.e. 1 ms).
    pub sampling_rate_hz: f64,
    /// Repeat detection and correction while the number of artefacts decreases (NeuroKit2's
    /// `iterative=True`, its default).
    pub iterative: bool,
}

impl Default for ArtefactConfig {
    fn default() -> Self {
        ArtefactConfig {
            c1: 0.13,
            c2: 0.17,
            alpha: 5.2,
            threshold_window_beats: 91,
            median_window_beats: 11,
            sampling_rate_hz: 1000.0,
            iterative: true,
        }
    }
}

impl ArtefactConfig {
    /// Checks the parameters: finite constants, positive rate, odd window widths (pandas'
    /// centred windows are only symmetric for odd widths).
    pub fn validate(&self) -> Result<(), ArtefactError> {
        let finite = [("c1", self.c1), ("c2", self.c2), ("alpha", self.alpha)];
        for (name, value) in finite {
            if !value.is_finite() {
                return Err(ArtefactError::InvalidConfig {
                    name,
                    value,
                    reason: "not finite",
                });
            }
        }
        if !(self.sampling_rate_hz.is_finite() && self.sampling_rate_hz > 0.0) {
            return Err(ArtefactError::InvalidConfig {
                name: "sampling_rate_hz",
                value: self.sampling_rate_hz,
                reason: "must be a positive number",
            });
        }
        let widths = [
            ("threshold_window_beats", self.threshold_window_beats),
            ("median_window_beats", self.median_window_beats),
        ];
        for (name, width) in widths {
            if width % 2 == 0 {
                return Err(ArtefactError::InvalidConfig {
                    name,
                    value: width as f64,
                    reason: "must be odd",
                });
            }
        }
        Ok(())
    }
}

/// Why a series cannot be checked. Nothing is changed when one is returned.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ArtefactError {
    /// Fewer intervals (`beats`) than the method needs (`min`).
    #[error("{beats} intervals: artefact detection needs at least {min}")]
    TooFewBeats { beats: usize, min: usize },
    /// The series itself is unusable: unequal lengths, an interval not a positive finite
    /// number, an onset not finite or not after the one before.
    #[error(transparent)]
    Series(#[from] SeriesError),
    /// A parameter is unusable.
    #[error("artefact parameter {name} = {value}: {reason}")]
    InvalidConfig {
        name: &'static str,
        value: f64,
        reason: &'static str,
    },
}

/// The class of one beat (of the interval ending at it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BeatClass {
    /// Not an artefact.
    Normal,
    /// An ectopic beat: a short-long (or long-short) pair around it (subspace S11/S12).
    Ectopic,
    /// A long interval that is not a missed beat (NeuroKit2's `longshort`).
    Long,
    /// A short interval that is not an extra beat (NeuroKit2's `longshort`).
    Short,
    /// A missed beat: the interval is about two normal ones; correction splits it.
    Missed,
    /// An extra beat: this and the next interval add up to one normal one; correction merges
    /// them.
    Extra,
}

impl BeatClass {
    /// A short stable code for messages and CSV.
    pub fn code(&self) -> &'static str {
        match self {
            BeatClass::Normal => "normal",
            BeatClass::Ectopic => "ectopic",
            BeatClass::Long => "long",
            BeatClass::Short => "short",
            BeatClass::Missed => "missed",
            BeatClass::Extra => "extra",
        }
    }
}

/// How many beats of each artefact class one detection pass found.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ArtefactCounts {
    /// Ectopic beats.
    pub ectopic: usize,
    /// Long intervals (not missed beats).
    pub long: usize,
    /// Short intervals (not extra beats).
    pub short: usize,
    /// Missed beats (an interval to split).
    pub missed: usize,
    /// Extra beats (two intervals to merge).
    pub extra: usize,
}

impl ArtefactCounts {
    /// All artefacts.
    pub fn total(&self) -> usize {
        self.ectopic + self.long + self.short + self.missed + self.extra
    }

    fn add(&mut self, class: BeatClass) {
        match class {
            BeatClass::Normal => {}
            BeatClass::Ectopic => self.ectopic += 1,
            BeatClass::Long => self.long += 1,
            BeatClass::Short => self.short += 1,
            BeatClass::Missed => self.missed += 1,
            BeatClass::Extra => self.extra += 1,
        }
    }
}

/// Corrections applied, summed over passes. Fewer than detected when NeuroKit2's index
/// filters skip an artefact (peaks 0 and 1 are never moved, the last peak neither).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Corrections {
    /// Extra peaks deleted (two intervals merged).
    pub extra_deleted: usize,
    /// Peaks inserted into missed intervals (one interval split).
    pub missed_inserted: usize,
    /// Ectopic peaks moved to the middle of their neighbours.
    pub ectopic_moved: usize,
    /// Long or short peaks moved to the middle of their neighbours.
    pub long_short_moved: usize,
}

impl Corrections {
    /// All corrections.
    pub fn total(&self) -> usize {
        self.extra_deleted + self.missed_inserted + self.ectopic_moved + self.long_short_moved
    }

    fn add(&mut self, other: Corrections) {
        self.extra_deleted += other.extra_deleted;
        self.missed_inserted += other.missed_inserted;
        self.ectopic_moved += other.ectopic_moved;
        self.long_short_moved += other.long_short_moved;
    }
}

/// One detection pass over the input: a class per beat.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Artefacts {
    /// The class of each input beat (of `rr_ms[i]`).
    pub classes: Vec<BeatClass>,
    /// Flags on a segment's leading peak (NeuroKit2's index 0, where the segment's first
    /// interval began, which is no beat of the series): (first beat of the segment, class).
    /// Rare: it needs the mean dRR of the segment to exceed its threshold.
    pub leading: Vec<(usize, BeatClass)>,
}

impl Artefacts {
    /// Artefacts per class, leading peaks included.
    pub fn counts(&self) -> ArtefactCounts {
        let mut c = ArtefactCounts::default();
        for &class in self.classes.iter().chain(self.leading.iter().map(|l| &l.1)) {
            c.add(class);
        }
        c
    }

    /// The beats of one class, ascending.
    pub fn indices(&self, class: BeatClass) -> Vec<usize> {
        let found = self
            .classes
            .iter()
            .enumerate()
            .filter(|(_, c)| **c == class);
        found.map(|(i, _)| i).collect()
    }
}

/// A corrected series and what was done to it.
#[derive(Debug, Clone, PartialEq)]
pub struct Corrected {
    /// The series after correction (beats may be inserted or deleted).
    pub series: RrSeries,
    /// Beats corrected: all corrections applied, over all passes (what a message reports as
    /// "beats corrected").
    pub corrected: usize,
    /// The corrections by kind.
    pub corrections: Corrections,
    /// The first pass's classes of the input beats.
    pub classes: Artefacts,
    /// Detections per applied pass, segment after segment (for a gap-free series the last one
    /// is what NeuroKit2 returns as its `info`).
    pub passes: Vec<ArtefactCounts>,
    /// Beats in segments too short to check ([`MIN_INTERVALS`]), passed through unchanged.
    pub unchecked_beats: usize,
}

/// Classifies every interval with NeuroKit2's defaults. See [`detect_with`].
pub fn detect(rr_ms: &[f64]) -> Result<Artefacts, ArtefactError> {
    detect_with(rr_ms, &ArtefactConfig::default())
}

/// One detection pass over contiguous intervals `rr_ms` [ms]: NeuroKit2's
/// `_find_artifacts(intervals_to_peaks(rr_ms), sampling_rate)`.
pub fn detect_with(rr_ms: &[f64], cfg: &ArtefactConfig) -> Result<Artefacts, ArtefactError> {
    let peaks = peaks_of_intervals(rr_ms, cfg)?;
    let mut work = Work::default();
    work.detect(&peaks, cfg);
    Ok(to_beats(&work.found, 0, rr_ms.len()))
}

/// The subspaces NeuroKit2 computes on contiguous intervals `rr_ms` [ms], indexed by peak
/// (index `k ≥ 1` is interval `k - 1`): for plots and for checking the arithmetic.
pub fn subspaces(rr_ms: &[f64], cfg: &ArtefactConfig) -> Result<Subspaces, ArtefactError> {
    let peaks = peaks_of_intervals(rr_ms, cfg)?;
    let mut work = Work::default();
    work.detect(&peaks, cfg);
    Ok(work.sub)
}

/// Detects and corrects artefacts with NeuroKit2's defaults. See [`correct_with`].
pub fn correct(series: &RrSeries) -> Result<Corrected, ArtefactError> {
    correct_with(series, &ArtefactConfig::default())
}

/// Detects and corrects artefacts segment by segment: NeuroKit2's
/// `signal_fixpeaks(intervals_to_peaks(rr_ms, time_s), sampling_rate, iterative, method="kubios")`
/// on each gap-free segment.
pub fn correct_with(series: &RrSeries, cfg: &ArtefactConfig) -> Result<Corrected, ArtefactError> {
    cfg.validate()?;
    check_series(series)?;
    let n = series.rr_ms.len();
    let mut out = Corrected {
        series: RrSeries::default(),
        corrected: 0,
        corrections: Corrections::default(),
        classes: Artefacts {
            classes: vec![BeatClass::Normal; n],
            leading: Vec::new(),
        },
        passes: Vec::new(),
        unchecked_beats: 0,
    };
    let mut work = Work::default();
    for seg in segments(series) {
        if seg.len() < MIN_INTERVALS {
            out.unchecked_beats += seg.len();
            out.series
                .time_s
                .extend_from_slice(&series.time_s[seg.clone()]);
            out.series.rr_ms.extend_from_slice(&series.rr_ms[seg]);
            continue;
        }
        work.correct_segment(series, seg, cfg, &mut out);
    }
    out.corrected = out.corrections.total();
    Ok(out)
}

/// Buffers reused across passes and segments.
#[derive(Debug, Default)]
struct Work {
    scratch: Scratch,
    sub: Subspaces,
    found: Found,
    samples: Vec<i64>,
}

impl Work {
    fn detect(&mut self, samples: &[i64], cfg: &ArtefactConfig) {
        classify::subspaces(samples, cfg, &mut self.scratch, &mut self.sub);
        classify::classify(&self.sub, cfg, &mut self.found);
    }

    /// NeuroKit2's `_signal_fixpeaks_kubios` on one segment, written into `out`.
    fn correct_segment(
        &mut self,
        series: &RrSeries,
        seg: Range<usize>,
        cfg: &ArtefactConfig,
        out: &mut Corrected,
    ) {
        let times = peak_times(series, seg.clone());
        let mut peaks: Vec<Peak> = times
            .iter()
            .enumerate()
            .map(|(i, &t)| Peak {
                sample: to_sample(t, cfg),
                origin: Some(i),
            })
            .collect();
        self.samples.clear();
        self.samples.extend(peaks.iter().map(|p| p.sample));
        let samples = std::mem::take(&mut self.samples);
        self.detect(&samples, cfg);
        self.samples = samples;
        let first = to_beats(&self.found, seg.start, seg.len());
        for (i, class) in first.classes.iter().enumerate() {
            out.classes.classes[seg.start + i] = *class;
        }
        out.classes.leading.extend(first.leading);
        let mut n_current = self.found.len();
        out.passes.push(counts_of(&self.found));
        out.corrections
            .add(fix::correct_pass(&self.found, &mut peaks));
        // Nothing found means nothing changed: another pass would find nothing again.
        while cfg.iterative && n_current > 0 && peaks.len() > MIN_INTERVALS {
            self.samples.clear();
            self.samples.extend(peaks.iter().map(|p| p.sample));
            let samples = std::mem::take(&mut self.samples);
            self.detect(&samples, cfg);
            self.samples = samples;
            let n_previous = n_current;
            n_current = self.found.len();
            if n_current >= n_previous {
                break;
            }
            out.passes.push(counts_of(&self.found));
            out.corrections
                .add(fix::correct_pass(&self.found, &mut peaks));
        }
        write_segment(series, seg, &times, &peaks, cfg, &mut out.series);
    }
}

fn counts_of(found: &Found) -> ArtefactCounts {
    let mut c = ArtefactCounts::default();
    for &(_, class) in found {
        c.add(class);
    }
    c
}

/// Peak-space findings (index 0 = leading peak) as classes of `len` beats starting at `first`.
fn to_beats(found: &Found, first: usize, len: usize) -> Artefacts {
    let mut a = Artefacts {
        classes: vec![BeatClass::Normal; len],
        leading: Vec::new(),
    };
    for &(k, class) in found {
        match k {
            0 => a.leading.push((first, class)),
            k => a.classes[k - 1] = class,
        }
    }
    a
}

/// `int(np.round(t * sampling_rate))`: numpy rounds half to even.
fn to_sample(t_s: f64, cfg: &ArtefactConfig) -> i64 {
    (t_s * cfg.sampling_rate_hz).round_ties_even() as i64
}

/// Exact peak times [s] of a segment: the leading peak, then every beat onset.
fn peak_times(series: &RrSeries, seg: Range<usize>) -> Vec<f64> {
    let first = series.time_s[seg.start] - series.rr_ms[seg.start] / 1000.0;
    let mut t = Vec::with_capacity(seg.len() + 1);
    t.push(first);
    t.extend_from_slice(&series.time_s[seg]);
    t
}

/// Appends the corrected beats of one segment: untouched peaks keep their exact times (and
/// an interval between two originally adjacent ones its exact value); new or moved peaks sit
/// on the sample grid.
fn write_segment(
    series: &RrSeries,
    seg: Range<usize>,
    times: &[f64],
    peaks: &[Peak],
    cfg: &ArtefactConfig,
    out: &mut RrSeries,
) {
    let time_of = |p: &Peak| match p.origin {
        Some(o) => times[o],
        None => p.sample as f64 / cfg.sampling_rate_hz,
    };
    for w in peaks.windows(2) {
        let (prev, cur) = (&w[0], &w[1]);
        let rr_ms = match (prev.origin, cur.origin) {
            (Some(a), Some(b)) if b == a + 1 => series.rr_ms[seg.start + b - 1],
            _ => (time_of(cur) - time_of(prev)) * 1000.0,
        };
        out.time_s.push(time_of(cur));
        out.rr_ms.push(rr_ms);
    }
}

/// Peaks of bare intervals as `intervals_to_peaks(rr_ms)`: onsets are the running sum of
/// `rr_ms / 1000` [s], the leading peak is the first onset minus the first interval.
fn peaks_of_intervals(rr_ms: &[f64], cfg: &ArtefactConfig) -> Result<Vec<i64>, ArtefactError> {
    cfg.validate()?;
    check_intervals(rr_ms)?;
    let mut onset_s = 0.0;
    let mut times = Vec::with_capacity(rr_ms.len() + 1);
    times.push(0.0);
    for rr in rr_ms {
        onset_s += rr / 1000.0;
        times.push(onset_s);
    }
    times[0] = times[1] - rr_ms[0] / 1000.0;
    Ok(times.iter().map(|&t| to_sample(t, cfg)).collect())
}

/// Enough intervals for the detector's windows.
fn check_count(intervals: usize) -> Result<(), ArtefactError> {
    if intervals < MIN_INTERVALS {
        return Err(ArtefactError::TooFewBeats {
            beats: intervals,
            min: MIN_INTERVALS,
        });
    }
    Ok(())
}

fn check_intervals(rr_ms: &[f64]) -> Result<(), ArtefactError> {
    check_count(rr_ms.len())?;
    series::check_intervals(rr_ms)?;
    Ok(())
}

fn check_series(series: &RrSeries) -> Result<(), ArtefactError> {
    series.check()?;
    check_count(series.rr_ms.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sinus-like series: 800 ms, a 10-beat respiratory swing of ±30 ms and ±8 ms of
    /// deterministic noise, so the quartile thresholds are not zero.
    fn clean_rr(n: usize) -> Vec<f64> {
        let mut state: u64 = 0x2545_f491_4f6c_dd1d;
        (0..n)
            .map(|i| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let noise = ((state >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 16.0;
                let phase = i as f64 * std::f64::consts::TAU / 10.0;
                800.0 + 30.0 * phase.sin() + noise
            })
            .collect()
    }

    fn series_of(rr_ms: &[f64]) -> RrSeries {
        let mut t_s = 10.0;
        let time_s = rr_ms
            .iter()
            .map(|r| {
                t_s += r / 1000.0;
                t_s
            })
            .collect();
        RrSeries {
            time_s,
            rr_ms: rr_ms.to_vec(),
        }
    }

    /// The beats flagged, with their classes.
    fn flagged(a: &Artefacts) -> Vec<(usize, BeatClass)> {
        let found = a
            .classes
            .iter()
            .enumerate()
            .filter(|(_, c)| **c != BeatClass::Normal);
        found.map(|(i, c)| (i, *c)).collect()
    }

    const K: usize = 150;

    #[test]
    fn a_clean_series_has_no_artefacts_and_comes_back_unchanged() {
        let s = series_of(&clean_rr(300));
        assert!(flagged(&detect(&s.rr_ms).unwrap()).is_empty());
        let c = correct(&s).unwrap();
        assert_eq!(c.corrected, 0);
        assert_eq!(c.series, s, "untouched beats keep their exact values");
        assert_eq!(c.passes, vec![ArtefactCounts::default()]);
    }

    #[test]
    fn an_ectopic_beat_is_flagged_and_smoothed_out() {
        let clean = clean_rr(300);
        let mut rr = clean.clone();
        rr[K] -= 240.0;
        rr[K + 1] += 240.0;
        // NeuroKit2's flow: the premature (short) interval is a short beat (eq5: S22 high),
        // the compensatory pause the ectopic one (eq1: both neighbouring dRRs negative).
        let a = detect(&rr).unwrap();
        assert_eq!(
            flagged(&a),
            vec![(K, BeatClass::Short), (K + 1, BeatClass::Ectopic)]
        );
        let c = correct(&series_of(&rr)).unwrap();
        assert_eq!(c.series.rr_ms.len(), rr.len());
        assert_eq!(c.corrections.ectopic_moved, 1);
        // The 240 ms excursions are gone (NeuroKit2 moves the ectopic beat using its premature
        // neighbour, and a second pass evens out what that leaves: within ±70 ms now).
        for (got, want) in c.series.rr_ms[K - 1..K + 4]
            .iter()
            .zip(&clean[K - 1..K + 4])
        {
            assert!((got - want).abs() < 70.0, "{got} vs {want}");
        }
        // Iteration stops when the count stops falling, so a milder leftover may stay.
        let left = detect(&c.series.rr_ms).unwrap().counts().total();
        assert!(left < a.counts().total(), "{left} artefacts left");
        // Beats away from the artefact are untouched; the total time is kept.
        assert_eq!(c.series.rr_ms[..K - 1], rr[..K - 1]);
        assert_eq!(c.series.rr_ms[K + 4..], rr[K + 4..]);
        let span = |x: &[f64]| x[K - 1..K + 4].iter().sum::<f64>();
        assert!((span(&c.series.rr_ms) - span(&rr)).abs() < 1e-6);
    }

    #[test]
    fn a_missed_beat_is_split_in_two() {
        let clean = clean_rr(300);
        let mut rr = clean.clone();
        let merged = rr[K] + rr[K + 1];
        rr.splice(K..K + 2, [merged]);
        let a = detect(&rr).unwrap();
        assert_eq!(flagged(&a), vec![(K, BeatClass::Missed)]);
        let c = correct(&series_of(&rr)).unwrap();
        assert_eq!(c.corrections.missed_inserted, 1);
        assert_eq!(c.series.rr_ms.len(), rr.len() + 1);
        for rr_ms in &c.series.rr_ms[K..=K + 1] {
            assert!(
                (rr_ms - merged / 2.0).abs() <= 1.0,
                "{rr_ms} vs {}",
                merged / 2.0
            );
        }
        assert_eq!(c.series.rr_ms[K + 2..], rr[K + 1..]);
    }

    #[test]
    fn an_extra_beat_is_merged_away() {
        let clean = clean_rr(300);
        let mut rr = clean.clone();
        rr.splice(K..K + 1, [0.4 * clean[K], 0.6 * clean[K]]);
        let a = detect(&rr).unwrap();
        // The second part is also far below the median: NeuroKit2 flags it short as well.
        assert_eq!(
            flagged(&a),
            vec![(K, BeatClass::Extra), (K + 1, BeatClass::Short)]
        );
        let c = correct(&series_of(&rr)).unwrap();
        assert_eq!(c.corrections.extra_deleted, 1);
        assert_eq!(c.series.rr_ms.len(), clean.len());
        // The extra peak is gone and the short flag (re-indexed) evens the merged interval
        // with the next one; their outer beats are untouched.
        let pair = c.series.rr_ms[K] + c.series.rr_ms[K + 1];
        assert!((pair - (clean[K] + clean[K + 1])).abs() < 1e-6);
        for got in &c.series.rr_ms[K..=K + 1] {
            assert!((got - pair / 2.0).abs() <= 1.0, "{got} vs {}", pair / 2.0);
        }
        assert_eq!(c.series.rr_ms[K + 2..], clean[K + 2..]);
        assert!(flagged(&detect(&c.series.rr_ms).unwrap()).is_empty());
    }

    #[test]
    fn a_long_and_a_short_interval_are_told_apart_from_missed_and_extra() {
        let mut rr = clean_rr(300);
        rr[K] *= 1.5;
        rr[K + 60] *= 0.6;
        let a = detect(&rr).unwrap();
        assert_eq!(a.classes[K], BeatClass::Long);
        assert_eq!(a.classes[K + 60], BeatClass::Short);
        let counts = a.counts();
        assert_eq!((counts.missed, counts.extra), (0, 0));
        let c = correct(&series_of(&rr)).unwrap();
        assert!(c.corrections.long_short_moved >= 2);
        assert_eq!(c.series.rr_ms.len(), rr.len());
    }

    #[test]
    fn a_gap_is_not_an_artefact_segments_are_corrected_apart() {
        let mut s = series_of(&clean_rr(300));
        // Two lost beats: the onsets jump, the intervals stay those of their own beats.
        s.time_s.drain(K..K + 2);
        s.rr_ms.drain(K..K + 2);
        assert_eq!(segments(&s).len(), 2);
        let c = correct(&s).unwrap();
        assert_eq!(c.corrected, 0);
        assert_eq!(c.series, s);
        // An artefact in the second segment is still found there.
        s.rr_ms[K + 50] *= 1.5;
        for t in &mut s.time_s[K + 50..] {
            *t += s.rr_ms[K + 50] / 3000.0;
        }
        let c = correct(&s).unwrap();
        assert_eq!(c.classes.classes[K + 50], BeatClass::Long);
    }

    #[test]
    fn short_segments_pass_through_unchecked() {
        let mut s = series_of(&clean_rr(40));
        // Lose beat 3: the first segment has 3 beats, fewer than MIN_INTERVALS.
        s.time_s.remove(3);
        s.rr_ms.remove(3);
        let c = correct(&s).unwrap();
        assert_eq!(c.unchecked_beats, 3);
        assert_eq!(c.series, s);
    }

    #[test]
    fn unusable_input_is_refused_with_the_numbers() {
        assert_eq!(
            detect(&[800.0, 810.0, 790.0]),
            Err(ArtefactError::TooFewBeats {
                beats: 3,
                min: MIN_INTERVALS
            })
        );
        let mut rr = clean_rr(20);
        rr[4] = f64::NAN;
        assert!(matches!(
            detect(&rr),
            Err(ArtefactError::Series(SeriesError::BadInterval {
                index: 4,
                ..
            }))
        ));
        rr[4] = 0.0;
        assert_eq!(
            detect(&rr),
            Err(ArtefactError::Series(SeriesError::BadInterval {
                index: 4,
                rr_ms: 0.0
            }))
        );
        let mut s = series_of(&clean_rr(20));
        s.time_s.pop();
        assert_eq!(
            correct(&s).unwrap_err(),
            ArtefactError::Series(SeriesError::LengthMismatch {
                times: 19,
                intervals: 20
            })
        );
        let mut s = series_of(&clean_rr(20));
        s.time_s[7] = s.time_s[6];
        assert!(matches!(
            correct(&s),
            Err(ArtefactError::Series(SeriesError::NotIncreasing {
                index: 7,
                ..
            }))
        ));
        s.time_s[7] = f64::INFINITY;
        assert!(matches!(
            correct(&s),
            Err(ArtefactError::Series(SeriesError::BadTime { index: 7, .. }))
        ));
        let cfg = ArtefactConfig {
            median_window_beats: 10,
            ..ArtefactConfig::default()
        };
        assert!(matches!(
            detect_with(&clean_rr(20), &cfg),
            Err(ArtefactError::InvalidConfig {
                name: "median_window_beats",
                ..
            })
        ));
    }

    #[test]
    fn without_iteration_there_is_one_pass() {
        let mut rr = clean_rr(300);
        rr[K] -= 240.0;
        rr[K + 1] += 240.0;
        let cfg = ArtefactConfig {
            iterative: false,
            ..ArtefactConfig::default()
        };
        let c = correct_with(&series_of(&rr), &cfg).unwrap();
        assert_eq!(c.passes.len(), 1);
        assert_eq!(c.passes[0], c.classes.counts());
    }
}
