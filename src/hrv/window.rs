//! The sliding window a beat stream fills, for the live `hrv` node and the offline command:
//! which beats are usable, which were lost, when the source restarted, and the [`RrSeries`] of
//! the last `window_s` for analysis.
//!
//! Each beat is checked as it arrives ([`BeatWindow::push`]) and refused with a reason (and a
//! count per reason) if unusable; gaps in `beat_index` are lost messages; an index that falls
//! back to 0 (or far below the last one) is the source's `reset` and starts a new window. A
//! push is amortised O(1) and allocates nothing once the window has reached its size, so a
//! burst of thousands of beats (a replay at `time_scale` 100) is cheap.
//!
//! ## Gaps in the series
//! Across a lost or refused beat, the difference of two consecutive intervals is not a
//! successive difference. The window knows its gaps from `beat_index` ([`BeatWindow::segments`]);
//! the [`RrSeries`] it hands out carries them too, in NeuroKit2's own way: the step
//! `time_s[i] - time_s[i-1]` differs from `rr_ms[i]` by more than [`SUCCESSIVE_TOLERANCE_MS`]
//! (`_intervals_successive` in NeuroKit2), which [`segments`] reads back. For a source whose
//! `time_s` and `rr_s` agree (the node's do: `rr = t_i - t_(i-1)`), the two agree.

use std::collections::VecDeque;
use std::ops::Range;

use thiserror::Error;

use super::series::RrSeries;

/// NeuroKit2's tolerance between a time step and the interval for two intervals to count as
/// successive (`thresh_unequal=10` in `_intervals_successive`) [ms].
pub const SUCCESSIVE_TOLERANCE_MS: f64 = 10.0;

/// Gap-free runs of a series: a new run starts at beat `i` when `time_s[i] - time_s[i-1]`
/// differs from `rr_ms[i]` by more than [`SUCCESSIVE_TOLERANCE_MS`] (NeuroKit2's rule). Empty
/// for an empty series.
pub fn segments(series: &RrSeries) -> Vec<Range<usize>> {
    let (t, rr) = (&series.time_s, &series.rr_ms);
    let n = t.len().min(rr.len());
    let mut out = Vec::new();
    let mut start = 0;
    for i in 1..n {
        let step_ms = (t[i] - t[i - 1]) * 1000.0;
        let successive = (step_ms - rr[i]).abs() <= SUCCESSIVE_TOLERANCE_MS;
        // A NaN step or interval is not successive either.
        if !successive {
            out.push(start..i);
            start = i;
        }
    }
    if n > 0 {
        out.push(start..n);
    }
    out
}

/// One beat as a stream delivers it (the `heartbeat` message's fields).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Beat {
    /// Beat number since the source started or was reset, one more per beat.
    pub beat_index: u64,
    /// Beat onset [s].
    pub time_s: f64,
    /// The RR interval that ended at this beat [s].
    pub rr_s: f64,
}

/// The window's parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowConfig {
    /// The window keeps the beats whose onset lies in the last `window_s` (the newest onset
    /// minus `window_s`, exclusive, up to the newest) [s]. Default 300 s, the Task Force
    /// short-term length.
    pub window_s: f64,
    /// Shortest usable RR interval [s] (default 0.2 s, 300/min).
    pub rr_min_s: f64,
    /// Longest usable RR interval [s] (default 3 s, 20/min).
    pub rr_max_s: f64,
    /// An index more than this many beats below the last one is a restart of the source
    /// (index 0 always is); a smaller step back is an out-of-order message.
    pub restart_drop_beats: u64,
}

impl Default for WindowConfig {
    fn default() -> Self {
        WindowConfig {
            window_s: 300.0,
            rr_min_s: 0.2,
            rr_max_s: 3.0,
            restart_drop_beats: 16,
        }
    }
}

/// A window parameter that cannot be used.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("window parameter {name} = {value}: {reason}")]
pub struct WindowConfigError {
    pub name: &'static str,
    pub value: f64,
    pub reason: &'static str,
}

impl WindowConfig {
    /// Checks the parameters: a positive finite window, `0 < rr_min_s < rr_max_s`, finite.
    pub fn validate(&self) -> Result<(), WindowConfigError> {
        let bad = |name, value, reason| {
            Err(WindowConfigError {
                name,
                value,
                reason,
            })
        };
        if !(self.window_s.is_finite() && self.window_s > 0.0) {
            return bad(
                "window_s",
                self.window_s,
                "must be a positive number of seconds",
            );
        }
        if !(self.rr_min_s.is_finite() && self.rr_min_s > 0.0) {
            return bad(
                "rr_min_s",
                self.rr_min_s,
                "must be a positive number of seconds",
            );
        }
        if !(self.rr_max_s.is_finite() && self.rr_max_s > self.rr_min_s) {
            return bad(
                "rr_max_s",
                self.rr_max_s,
                "must be finite and above rr_min_s",
            );
        }
        Ok(())
    }
}

/// Why a beat was not taken into the window.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum Refusal {
    /// `time_s` or `rr_s` is NaN or infinite.
    #[error("{field} is {value}: not a finite number")]
    NonFinite { field: &'static str, value: f64 },
    /// A zero or negative interval.
    #[error("RR interval {rr_s} s is not positive")]
    NonPositiveRr { rr_s: f64 },
    /// An interval outside the usable range.
    #[error("RR interval {rr_s} s is outside {min_s} ..= {max_s} s")]
    RrOutOfRange { rr_s: f64, min_s: f64, max_s: f64 },
    /// The same `beat_index` as the last beat.
    #[error("beat_index {beat_index} repeats the last one")]
    DuplicateIndex { beat_index: u64 },
    /// A `beat_index` a little below the last one (a late message; far below is a restart).
    #[error("beat_index {beat_index} arrives after {last_index}")]
    OutOfOrderIndex { beat_index: u64, last_index: u64 },
    /// A beat whose onset is not after the last accepted one.
    #[error("beat time {time_s} s is not after the last beat's {last_time_s} s")]
    TimeNotIncreasing { time_s: f64, last_time_s: f64 },
}

impl Refusal {
    /// A short stable code for messages, logs and CSV.
    pub fn code(&self) -> &'static str {
        match self {
            Refusal::NonFinite { .. } => "non_finite",
            Refusal::NonPositiveRr { .. } => "non_positive_rr",
            Refusal::RrOutOfRange { .. } => "rr_out_of_range",
            Refusal::DuplicateIndex { .. } => "duplicate_index",
            Refusal::OutOfOrderIndex { .. } => "out_of_order_index",
            Refusal::TimeNotIncreasing { .. } => "time_not_increasing",
        }
    }
}

/// What [`BeatWindow::push`] did with a beat.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Push {
    /// Taken into the window.
    Accepted {
        /// Beats lost (index gap) just before this one.
        missing_before: u64,
        /// This beat started a new window because the source restarted.
        restarted: bool,
    },
    /// Not taken; the window is unchanged except for the counts.
    Refused(Refusal),
}

/// Refused beats per reason, since the window was made.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RefusalCounts {
    pub non_finite: u64,
    pub non_positive_rr: u64,
    pub rr_out_of_range: u64,
    pub duplicate_index: u64,
    pub out_of_order_index: u64,
    pub time_not_increasing: u64,
}

impl RefusalCounts {
    /// All refused beats.
    pub fn total(&self) -> u64 {
        self.non_finite
            + self.non_positive_rr
            + self.rr_out_of_range
            + self.duplicate_index
            + self.out_of_order_index
            + self.time_not_increasing
    }

    fn count(&mut self, r: &Refusal) {
        let slot = match r {
            Refusal::NonFinite { .. } => &mut self.non_finite,
            Refusal::NonPositiveRr { .. } => &mut self.non_positive_rr,
            Refusal::RrOutOfRange { .. } => &mut self.rr_out_of_range,
            Refusal::DuplicateIndex { .. } => &mut self.duplicate_index,
            Refusal::OutOfOrderIndex { .. } => &mut self.out_of_order_index,
            Refusal::TimeNotIncreasing { .. } => &mut self.time_not_increasing,
        };
        *slot += 1;
    }
}

/// What the stream delivered since the window was made (not reset by a restart).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StreamCounts {
    /// Beats taken into the window.
    pub accepted: u64,
    /// Beats refused, per reason.
    pub refused: RefusalCounts,
    /// Beats lost: the sum of the gaps in `beat_index` (lost messages).
    pub missing: u64,
    /// Restarts of the source (index back to 0 or far down).
    pub restarts: u64,
}

/// The window's extent and content.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowSummary {
    /// Onset of the oldest beat in the window [s].
    pub start_s: f64,
    /// Onset of the newest beat [s].
    pub end_s: f64,
    /// Beats in the window.
    pub beats: usize,
    /// Beats lost between beats of the window (gaps in `beat_index` whose both ends are in the
    /// window; a gap just before the oldest beat is counted in [`StreamCounts::missing`] only).
    pub missing: u64,
    /// Gap-free runs in the window (1 without gaps).
    pub segments: usize,
}

/// A stored beat: the beat and how it joins the one before it in the window.
#[derive(Debug, Clone, Copy)]
struct Stored {
    beat: Beat,
    /// Beats lost since the previous stored beat.
    missing_before: u64,
    /// The previous stored beat is the stream's previous beat (nothing lost or refused between).
    contiguous: bool,
}

/// The most beats reserved up front (300 s at 0.2 s is 1500); longer windows grow once.
const MAX_RESERVE: usize = 4096;

/// The sliding window of a beat stream.
#[derive(Debug, Clone)]
pub struct BeatWindow {
    cfg: WindowConfig,
    beats: VecDeque<Stored>,
    /// The last index that passed the index checks (accepted or refused for its values).
    last_index: Option<u64>,
    /// Beats lost since the last stored beat.
    lost_since_stored: u64,
    /// Sum of `missing_before` over the stored beats.
    missing_stored: u64,
    /// Index of the last stored beat.
    last_stored: Option<u64>,
    /// Gap-free runs' starts among stored beats after the first (kept to report segments in
    /// O(1)).
    breaks: usize,
    counts: StreamCounts,
}

impl BeatWindow {
    /// An empty window; the parameters are checked.
    pub fn new(cfg: WindowConfig) -> Result<BeatWindow, WindowConfigError> {
        cfg.validate()?;
        let reserve = ((cfg.window_s / cfg.rr_min_s).ceil() as usize + 1).min(MAX_RESERVE);
        Ok(BeatWindow {
            cfg,
            beats: VecDeque::with_capacity(reserve),
            last_index: None,
            lost_since_stored: 0,
            missing_stored: 0,
            last_stored: None,
            breaks: 0,
            counts: StreamCounts::default(),
        })
    }

    /// The parameters in use.
    pub fn config(&self) -> &WindowConfig {
        &self.cfg
    }

    /// Beats in the window.
    pub fn len(&self) -> usize {
        self.beats.len()
    }

    /// No beat in the window.
    pub fn is_empty(&self) -> bool {
        self.beats.is_empty()
    }

    /// Counts since the window was made.
    pub fn counts(&self) -> &StreamCounts {
        &self.counts
    }

    /// Empties the window (as a restart of the source does); the counts are kept.
    pub fn clear(&mut self) {
        self.beats.clear();
        self.last_index = None;
        self.lost_since_stored = 0;
        self.missing_stored = 0;
        self.last_stored = None;
        self.breaks = 0;
    }

    /// Offers one beat: checks its index (restart, duplicate, out of order, gap), then its
    /// values, stores it and evicts the beats older than `window_s` before it.
    pub fn push(&mut self, beat: Beat) -> Push {
        let mut restarted = false;
        if let Some(last) = self.last_index {
            let idx = beat.beat_index;
            if idx < last && (idx == 0 || last - idx > self.cfg.restart_drop_beats) {
                self.clear();
                self.counts.restarts += 1;
                restarted = true;
            } else if idx < last {
                return self.refuse(Refusal::OutOfOrderIndex {
                    beat_index: idx,
                    last_index: last,
                });
            } else if idx == last {
                return self.refuse(Refusal::DuplicateIndex { beat_index: idx });
            } else {
                let gap = idx - last - 1;
                self.counts.missing += gap;
                self.lost_since_stored += gap;
            }
        }
        // The message arrived: whatever its values, its index is not lost.
        self.last_index = Some(beat.beat_index);
        if let Err(r) = self.check_values(&beat) {
            return self.refuse(r);
        }
        self.store(beat);
        Push::Accepted {
            missing_before: self.beats.back().map_or(0, |s| s.missing_before),
            restarted,
        }
    }

    fn refuse(&mut self, r: Refusal) -> Push {
        self.counts.refused.count(&r);
        Push::Refused(r)
    }

    fn check_values(&self, beat: &Beat) -> Result<(), Refusal> {
        for (field, value) in [("time_s", beat.time_s), ("rr_s", beat.rr_s)] {
            if !value.is_finite() {
                return Err(Refusal::NonFinite { field, value });
            }
        }
        let rr_s = beat.rr_s;
        if rr_s <= 0.0 {
            return Err(Refusal::NonPositiveRr { rr_s });
        }
        let (min_s, max_s) = (self.cfg.rr_min_s, self.cfg.rr_max_s);
        if !(min_s..=max_s).contains(&rr_s) {
            return Err(Refusal::RrOutOfRange { rr_s, min_s, max_s });
        }
        if let Some(last) = self.beats.back() {
            if beat.time_s <= last.beat.time_s {
                let last_time_s = last.beat.time_s;
                return Err(Refusal::TimeNotIncreasing {
                    time_s: beat.time_s,
                    last_time_s,
                });
            }
        }
        Ok(())
    }

    fn store(&mut self, beat: Beat) {
        let contiguous = self.last_stored == Some(beat.beat_index.wrapping_sub(1));
        if !self.beats.is_empty() && !contiguous {
            self.breaks += 1;
        }
        let missing_before = std::mem::take(&mut self.lost_since_stored);
        self.missing_stored += missing_before;
        self.beats.push_back(Stored {
            beat,
            missing_before,
            contiguous,
        });
        self.last_stored = Some(beat.beat_index);
        self.counts.accepted += 1;
        let oldest_s = beat.time_s - self.cfg.window_s;
        while self
            .beats
            .front()
            .is_some_and(|s| s.beat.time_s <= oldest_s)
        {
            let gone = self.beats.pop_front().expect("front exists");
            self.missing_stored -= gone.missing_before;
            // The new front starts a run: its link to the evicted beat no longer counts.
            if let Some(front) = self.beats.front() {
                if !front.contiguous {
                    self.breaks -= 1;
                }
            }
        }
    }

    /// The window's extent, beat count, lost beats and gap-free runs; `None` when empty.
    pub fn summary(&self) -> Option<WindowSummary> {
        let (first, last) = (self.beats.front()?, self.beats.back()?);
        Some(WindowSummary {
            start_s: first.beat.time_s,
            end_s: last.beat.time_s,
            beats: self.beats.len(),
            missing: self.missing_stored - first.missing_before,
            segments: self.breaks + 1,
        })
    }

    /// Gap-free runs of the window's beats (indices into [`BeatWindow::series`]): a run ends
    /// where a beat was lost or refused.
    pub fn segments(&self) -> Vec<Range<usize>> {
        let mut out = Vec::with_capacity(self.breaks + 1);
        let mut start = 0;
        for (i, s) in self.beats.iter().enumerate().skip(1) {
            if !s.contiguous {
                out.push(start..i);
                start = i;
            }
        }
        if !self.beats.is_empty() {
            out.push(start..self.beats.len());
        }
        out
    }

    /// The window as a series for analysis (`rr_ms = 1000 rr_s`).
    pub fn series(&self) -> RrSeries {
        let mut s = RrSeries::default();
        self.fill_series(&mut s);
        s
    }

    /// Writes the window into `series`, reusing its buffers (no allocation once they are large
    /// enough).
    pub fn fill_series(&self, series: &mut RrSeries) {
        series.time_s.clear();
        series.rr_ms.clear();
        series
            .time_s
            .extend(self.beats.iter().map(|s| s.beat.time_s));
        series
            .rr_ms
            .extend(self.beats.iter().map(|s| s.beat.rr_s * 1000.0));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn beat(beat_index: u64, time_s: f64, rr_s: f64) -> Beat {
        Beat {
            beat_index,
            time_s,
            rr_s,
        }
    }

    fn window() -> BeatWindow {
        BeatWindow::new(WindowConfig::default()).unwrap()
    }

    /// Beats 0..n at 0.8 s: onset (i + 1) × 0.8 s.
    fn fill(w: &mut BeatWindow, from: u64, n: u64) {
        for i in from..from + n {
            let pushed = w.push(beat(i, (i + 1) as f64 * 0.8, 0.8));
            assert!(matches!(pushed, Push::Accepted { .. }), "{i}: {pushed:?}");
        }
    }

    fn refused(p: Push) -> &'static str {
        match p {
            Push::Refused(r) => r.code(),
            Push::Accepted { .. } => "accepted",
        }
    }

    #[test]
    fn every_unusable_value_is_refused_and_counted_per_reason() {
        let mut w = window();
        fill(&mut w, 0, 3); // last onset 2.4 s
        assert_eq!(refused(w.push(beat(3, f64::NAN, 0.8))), "non_finite");
        assert_eq!(refused(w.push(beat(4, 4.0, f64::INFINITY))), "non_finite");
        assert_eq!(refused(w.push(beat(5, 4.8, 0.0))), "non_positive_rr");
        assert_eq!(refused(w.push(beat(6, 5.6, -0.8))), "non_positive_rr");
        assert_eq!(refused(w.push(beat(7, 6.4, 0.19))), "rr_out_of_range");
        assert_eq!(refused(w.push(beat(8, 7.2, 3.01))), "rr_out_of_range");
        assert_eq!(refused(w.push(beat(9, 2.4, 0.8))), "time_not_increasing");
        assert_eq!(refused(w.push(beat(9, 8.0, 0.8))), "duplicate_index");
        assert_eq!(refused(w.push(beat(5, 8.8, 0.8))), "out_of_order_index");
        let r = w.counts().refused;
        assert_eq!(
            r,
            RefusalCounts {
                non_finite: 2,
                non_positive_rr: 2,
                rr_out_of_range: 2,
                duplicate_index: 1,
                out_of_order_index: 1,
                time_not_increasing: 1,
            }
        );
        assert_eq!(r.total(), 9);
        // Refused beats were delivered, not lost; the window still holds the first three.
        assert_eq!(w.counts().missing, 0);
        assert_eq!(w.len(), 3);
        // The limits are inclusive.
        assert_eq!(refused(w.push(beat(10, 8.0, 0.2))), "accepted");
        assert_eq!(refused(w.push(beat(11, 11.0, 3.0))), "accepted");
    }

    #[test]
    fn refusals_carry_the_numbers() {
        let mut w = window();
        fill(&mut w, 0, 1);
        assert_eq!(
            w.push(beat(1, 2.0, 5.0)),
            Push::Refused(Refusal::RrOutOfRange {
                rr_s: 5.0,
                min_s: 0.2,
                max_s: 3.0
            })
        );
        // Beat 1 was delivered (refused for its value): sending it again is a duplicate.
        assert_eq!(
            w.push(beat(1, 2.0, 0.8)),
            Push::Refused(Refusal::DuplicateIndex { beat_index: 1 })
        );
        let text = Refusal::OutOfOrderIndex {
            beat_index: 3,
            last_index: 5,
        }
        .to_string();
        assert_eq!(text, "beat_index 3 arrives after 5");
    }

    #[test]
    fn gaps_in_the_index_are_missing_beats_and_split_the_series() {
        let mut w = window();
        fill(&mut w, 0, 10);
        // Beats 10 and 11 lost; 12 arrives at its own time with its own interval.
        assert_eq!(
            w.push(beat(12, 13.0 * 0.8, 0.8)),
            Push::Accepted {
                missing_before: 2,
                restarted: false
            }
        );
        fill(&mut w, 13, 5);
        assert_eq!(w.counts().missing, 2);
        let sum = w.summary().unwrap();
        assert_eq!((sum.beats, sum.missing, sum.segments), (16, 2, 2));
        assert_eq!(w.segments(), vec![0..10, 10..16]);
        // The series carries the gap the NeuroKit2 way: the time step is not the interval.
        assert_eq!(segments(&w.series()), w.segments());
    }

    #[test]
    fn a_refused_beat_splits_the_series_but_is_not_missing() {
        let mut w = window();
        fill(&mut w, 0, 5);
        assert_eq!(refused(w.push(beat(5, 4.8, 0.1))), "rr_out_of_range");
        fill(&mut w, 6, 5);
        assert_eq!(w.counts().missing, 0);
        assert_eq!(w.segments(), vec![0..5, 5..10]);
        assert_eq!(w.summary().unwrap().missing, 0);
    }

    #[test]
    fn a_restart_starts_a_new_window_and_is_counted() {
        let mut w = window();
        fill(&mut w, 0, 50);
        // The source's reset: index 0 again, time from 0 again.
        assert_eq!(
            w.push(beat(0, 0.8, 0.8)),
            Push::Accepted {
                missing_before: 0,
                restarted: true
            }
        );
        assert_eq!(w.len(), 1);
        fill(&mut w, 1, 39);
        assert_eq!(w.len(), 40);
        // A large drop (beat 0 of the new run lost) is a restart too; a small one is not.
        assert_eq!(
            w.push(beat(1, 1.6, 0.8)),
            Push::Accepted {
                missing_before: 0,
                restarted: true
            }
        );
        let c = w.counts();
        assert_eq!((c.restarts, c.accepted, c.missing), (2, 91, 0));
        assert_eq!(w.summary().unwrap().beats, 1);
        fill(&mut w, 2, 30);
        assert_eq!(refused(w.push(beat(20, 100.0, 0.8))), "out_of_order_index");
    }

    #[test]
    fn the_window_keeps_the_last_window_s_of_onsets() {
        let cfg = WindowConfig {
            window_s: 8.0,
            ..WindowConfig::default()
        };
        let mut w = BeatWindow::new(cfg).unwrap();
        fill(&mut w, 0, 100); // onsets 0.8 .. 80 s
        let s = w.summary().unwrap();
        // (72, 80]: onsets 72.8 .. 80 are 10 beats; 72.0 is exactly window_s old and gone.
        assert_eq!(s.beats, 10);
        assert!((s.end_s - 80.0).abs() < 1e-9 && (s.start_s - 72.8).abs() < 1e-9);
        let series = w.series();
        assert_eq!(series.rr_ms, vec![800.0; 10]);
        assert_eq!(series.time_s.len(), 10);
        // A gap evicted with its beats leaves no missing count in the window.
        w.push(beat(101, 81.6, 0.8)); // beat 100 lost
        assert_eq!(w.summary().unwrap().missing, 1);
        fill(&mut w, 102, 20);
        let s = w.summary().unwrap();
        assert_eq!((s.missing, s.segments), (0, 1));
        assert_eq!(w.counts().missing, 1);
    }

    #[test]
    fn a_burst_of_beats_does_not_grow_the_window_beyond_its_span() {
        let mut w = window();
        fill(&mut w, 0, 20_000);
        // 300 s at 0.8 s: 375 beats, whatever came before.
        assert_eq!(w.len(), 375);
        let mut series = RrSeries::default();
        w.fill_series(&mut series);
        assert_eq!(series.rr_ms.len(), 375);
    }

    #[test]
    fn bad_parameters_are_refused() {
        for cfg in [
            WindowConfig {
                window_s: 0.0,
                ..WindowConfig::default()
            },
            WindowConfig {
                window_s: f64::NAN,
                ..WindowConfig::default()
            },
            WindowConfig {
                rr_min_s: -0.1,
                ..WindowConfig::default()
            },
            WindowConfig {
                rr_max_s: 0.1,
                ..WindowConfig::default()
            },
        ] {
            assert!(BeatWindow::new(cfg).is_err());
        }
    }

    #[test]
    fn series_segments_follow_neurokit2s_ten_ms_rule() {
        let s = RrSeries {
            time_s: vec![1.0, 1.8, 2.609, 3.5],
            rr_ms: vec![800.0; 4],
        };
        // 809 ms step for an 800 ms interval: successive; 891 ms: a gap.
        assert_eq!(segments(&s), vec![0..3, 3..4]);
        assert!(segments(&RrSeries::default()).is_empty());
    }
}
