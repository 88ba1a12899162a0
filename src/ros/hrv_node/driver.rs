//! The HRV driver: beats in, an `hrv` message out when one is due. Pure: no DDS, no threads,
//! no clocks. Time is the source's own (each beat's onset): updates follow the
//! [`UpdateSchedule`] the offline command uses too, a grid of `update_period_s` from the first
//! beat of a run. The same stream therefore gives the same windows live, replayed, or offline,
//! whatever the wall clock did.
//!
//! The driver decides when; the window ([`BeatStore`], [`crate::hrv::window::BeatWindow`] in
//! the node) holds beats and counts refusals, gaps and restarts; the analyser ([`Analyser`],
//! [`crate::hrv::analyse`] in the node) computes the numbers. Both are traits so the timing
//! and message logic is tested here with simple stand-ins.

use crate::hrv::regime::distinct_values;
use crate::hrv::schedule::UpdateSchedule;
use crate::hrv::{HrvMetrics, RrSeries};
use crate::interfaces::{Heartbeat, HrvMetrics as HrvMetricsMessage, Time};

use super::message;
use super::settings::{HrvSettings, SettingChange};

/// What the window did with a beat.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Admission {
    /// Added.
    Accepted,
    /// The source restarted (its `beat_index` went back): the window was emptied and this
    /// beat starts the new one.
    Restarted,
    /// Refused (bad RR, duplicate or out-of-order index); counted by the window.
    Refused,
}

/// The window's counters since it was made.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StoreCounts {
    /// Beats missing: gaps in `beat_index`.
    pub missing: u64,
    /// Beats refused.
    pub refused: u64,
    /// Restarts seen.
    pub restarts: u32,
}

/// A sliding window of beats.
pub trait BeatStore {
    /// Offers one beat: its index, onset [s] and the RR interval that ended at it [s].
    fn push(&mut self, beat_index: u64, time_s: f64, rr_s: f64) -> Admission;
    /// The beats of the last `window_s`, oldest first.
    fn series(&self) -> RrSeries;
    /// Counters.
    fn counts(&self) -> StoreCounts;
    /// Changes the window length, keeping the beats that still fit.
    fn set_window_s(&mut self, window_s: f64);
}

/// The result of analysing one window.
#[derive(Debug, Clone, PartialEq)]
pub struct Analysis {
    /// The panel.
    pub metrics: HrvMetrics,
    /// Beats the metrics were computed from (after correction, when it ran).
    pub beats_used: usize,
    /// Beats changed by artefact correction.
    pub beats_corrected: usize,
    /// One line saying how the numbers were computed.
    pub method_summary: String,
    /// Resampling rate of the spectrum [Hz].
    pub interpolation_rate_hz: f64,
}

/// Computes the panel of a window.
pub trait Analyser {
    /// Analyses `series` with `settings`' method (and artefact correction when it is on).
    fn analyse(&self, series: &RrSeries, settings: &HrvSettings) -> Analysis;
}

/// Beats the driver has seen, whatever the window did with them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DriverCounts {
    /// Heartbeat messages received.
    pub received: u64,
    /// Of those, accepted by the window (restarts included).
    pub accepted: u64,
    /// Updates computed (periodic and on request).
    pub updates: u64,
}

/// What the latest computed window looked like, beyond its message: what a ward's summary
/// needs to say which regime the patient is in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowFacts {
    /// Source time of the window's last beat [s].
    pub end_s: f64,
    /// Distinct RR values in the window ([`crate::hrv::regime`]'s rule, the regime maps' own).
    pub rr_distinct: u64,
}

/// The driver. `S` holds the beats, `A` computes.
#[derive(Debug)]
pub struct HrvDriver<S, A> {
    settings: HrvSettings,
    store: S,
    analyser: A,
    /// When the periodic updates are due (source time).
    schedule: UpdateSchedule,
    /// ROS time of source time 0 in the current run [ns]: a beat's stamp minus its onset.
    stamp_origin_ns: i64,
    counts: DriverCounts,
    /// The latest computed window, `None` before the first.
    latest: Option<WindowFacts>,
}

/// Why no message could be made on request.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum ComputeError {
    /// No beat has been accepted since the start or the last restart.
    #[error("the window holds no beat yet")]
    EmptyWindow,
}

impl<S: BeatStore, A: Analyser> HrvDriver<S, A> {
    /// A driver with `settings` (already checked), an empty `store` sized to them, and `analyser`.
    pub fn new(settings: HrvSettings, mut store: S, analyser: A) -> Self {
        store.set_window_s(settings.window_s);
        HrvDriver {
            schedule: UpdateSchedule::new(settings.update_period_s),
            settings,
            store,
            analyser,
            stamp_origin_ns: 0,
            counts: DriverCounts::default(),
            latest: None,
        }
    }

    /// The settings in force.
    pub fn settings(&self) -> &HrvSettings {
        &self.settings
    }

    /// What the driver has seen.
    pub fn counts(&self) -> DriverCounts {
        self.counts
    }

    /// The latest computed window (periodic or on request), `None` before the first.
    pub fn latest_window(&self) -> Option<WindowFacts> {
        self.latest
    }

    /// The window's counters.
    pub fn store_counts(&self) -> StoreCounts {
        self.store.counts()
    }

    /// Takes one heartbeat; returns the update when this beat makes one due.
    pub fn on_heartbeat(&mut self, beat: &Heartbeat) -> Option<HrvMetricsMessage> {
        self.counts.received += 1;
        let time_s = beat.beat_time_s;
        let restarted = match self.store.push(beat.beat_index, time_s, beat.rr_interval_s) {
            Admission::Refused => return None,
            Admission::Restarted => true,
            Admission::Accepted => false,
        };
        self.counts.accepted += 1;
        // Accepted beats have a finite onset (the window refuses the rest).
        self.stamp_origin_ns = beat.header.stamp.to_nanos() - (time_s * 1e9).round() as i64;
        self.schedule.on_beat(time_s, restarted)?;
        self.compute().ok()
    }

    /// The current window's message now (the on-demand update).
    pub fn compute(&mut self) -> Result<HrvMetricsMessage, ComputeError> {
        let series = self.store.series();
        let (Some(&first_s), Some(&last_s)) = (series.time_s.first(), series.time_s.last()) else {
            return Err(ComputeError::EmptyWindow);
        };
        let analysis = self.analyser.analyse(&series, &self.settings);
        self.counts.updates += 1;
        let rr_s: Vec<f64> = series.rr_ms.iter().map(|ms| ms / 1000.0).collect();
        self.latest = Some(WindowFacts {
            end_s: last_s,
            rr_distinct: distinct_values(&rr_s),
        });
        Ok(self.message(&analysis, first_s, last_s))
    }

    fn stamp(&self, time_s: f64) -> Time {
        Time::from_nanos(self.stamp_origin_ns + (time_s * 1e9).round() as i64)
    }

    fn message(&self, analysis: &Analysis, first_s: f64, last_s: f64) -> HrvMetricsMessage {
        let counts = self.store.counts();
        let mut out = HrvMetricsMessage {
            window_start: self.stamp(first_s),
            window_end: self.stamp(last_s),
            window_s: self.settings.window_s,
            window_covered_s: last_s - first_s,
            beats_used: saturate(analysis.beats_used),
            beats_corrected: saturate(analysis.beats_corrected),
            beats_missing: counts.missing,
            beats_refused: counts.refused,
            beats_received: self.counts.received,
            source_restarts: counts.restarts,
            method: self.settings.method.clone(),
            method_summary: analysis.method_summary.clone(),
            interpolation_rate_hz: analysis.interpolation_rate_hz,
            artefact_correction: self.settings.artefact_correction,
            ..HrvMetricsMessage::default()
        };
        out.header.stamp = out.window_end;
        message::fill_metrics(&analysis.metrics, &mut out);
        out
    }

    /// Applies a checked setting change. A new update period takes effect from the next
    /// update; a new window length at once (the window keeps the beats that fit).
    pub fn apply(&mut self, change: &SettingChange) {
        self.settings.apply(change);
        match change {
            SettingChange::WindowS(window_s) => self.store.set_window_s(*window_s),
            SettingChange::UpdatePeriodS(period_s) => self.schedule.set_period_s(*period_s),
            _ => {}
        }
    }
}

fn saturate(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hrv::NotComputed;
    use crate::interfaces::messages::header_at;

    /// A window that keeps every beat of the last `window_s`, refuses non-finite or
    /// non-positive RR and repeated indices, counts gaps, and restarts when the index goes back.
    #[derive(Debug, Default)]
    struct Plain {
        beats: Vec<(u64, f64, f64)>,
        window_s: f64,
        counts: StoreCounts,
    }

    impl BeatStore for Plain {
        fn push(&mut self, index: u64, time_s: f64, rr_s: f64) -> Admission {
            if !(rr_s.is_finite() && rr_s > 0.0 && time_s.is_finite()) {
                self.counts.refused += 1;
                return Admission::Refused;
            }
            let mut admission = Admission::Accepted;
            if let Some(&(last, _, _)) = self.beats.last() {
                if index == last {
                    self.counts.refused += 1;
                    return Admission::Refused;
                }
                if index < last {
                    self.beats.clear();
                    self.counts.restarts += 1;
                    admission = Admission::Restarted;
                } else {
                    self.counts.missing += index - last - 1;
                }
            }
            self.beats.push((index, time_s, rr_s));
            let window_s = self.window_s;
            self.beats.retain(|&(_, t, _)| t > time_s - window_s);
            admission
        }
        fn series(&self) -> RrSeries {
            RrSeries {
                time_s: self.beats.iter().map(|b| b.1).collect(),
                rr_ms: self.beats.iter().map(|b| b.2 * 1000.0).collect(),
            }
        }
        fn counts(&self) -> StoreCounts {
            self.counts
        }
        fn set_window_s(&mut self, window_s: f64) {
            self.window_s = window_s;
        }
    }

    /// Reports the mean RR only, and the number of beats it was given.
    struct MeanOnly;

    impl Analyser for MeanOnly {
        fn analyse(&self, series: &RrSeries, settings: &HrvSettings) -> Analysis {
            let mut metrics = message::none_computed(NotComputed::NotRequested);
            let n = series.rr_ms.len() as f64;
            metrics.mean_rr_ms = Ok(series.rr_ms.iter().sum::<f64>() / n);
            Analysis {
                metrics,
                beats_used: series.rr_ms.len(),
                beats_corrected: 0,
                method_summary: format!("mean of {}", settings.method),
                interpolation_rate_hz: 4.0,
            }
        }
    }

    fn beat(index: u64, time_s: f64, rr_s: f64) -> Heartbeat {
        Heartbeat {
            header: header_at(1_000_000_000_000 + (time_s * 1e9) as i64),
            beat_index: index,
            beat_time_s: time_s,
            rr_interval_s: rr_s,
            ..Heartbeat::default()
        }
    }

    fn driver(window_s: f64, period_s: f64) -> HrvDriver<Plain, MeanOnly> {
        let settings = HrvSettings {
            window_s,
            update_period_s: period_s,
            ..HrvSettings::default()
        };
        HrvDriver::new(settings, Plain::default(), MeanOnly)
    }

    /// Feeds beats 1 s apart from index `from`, returning the updates.
    fn feed(d: &mut HrvDriver<Plain, MeanOnly>, from: u64, count: u64) -> Vec<HrvMetricsMessage> {
        (from..from + count)
            .filter_map(|i| d.on_heartbeat(&beat(i, i as f64, 1.0)))
            .collect()
    }

    #[test]
    fn an_update_is_due_every_period_of_source_time() {
        let mut d = driver(300.0, 5.0);
        let updates = feed(&mut d, 0, 21);
        // Beats at 0..=20 s: due at 5, 10, 15, 20 s.
        assert_eq!(updates.len(), 4);
        let ends: Vec<i64> = updates.iter().map(|u| u.window_end.to_nanos()).collect();
        assert_eq!(
            ends,
            [5, 10, 15, 20].map(|s| 1_000_000_000_000 + s * 1_000_000_000)
        );
        let last = updates.last().unwrap();
        assert_eq!(last.header.stamp, last.window_end);
        assert_eq!(last.beats_used, 21);
        assert_eq!(last.window_covered_s, 20.0);
        assert_eq!(last.beats_received, 21);
        assert_eq!(last.mean_rr_ms, 1000.0);
        assert_eq!(last.method_summary, "mean of neurokit2");
        assert_eq!(last.not_computed.len(), 22);
    }

    #[test]
    fn the_window_holds_the_last_window_s_only() {
        let mut d = driver(60.0, 5.0);
        let updates = feed(&mut d, 0, 200);
        let last = updates.last().unwrap();
        assert_eq!(last.beats_used, 60);
        assert_eq!(last.window_s, 60.0);
        assert_eq!(
            last.window_end.to_nanos() - last.window_start.to_nanos(),
            59_000_000_000
        );
    }

    #[test]
    fn bad_beats_are_counted_and_never_reach_the_numbers() {
        let mut d = driver(300.0, 5.0);
        feed(&mut d, 0, 3);
        assert!(d.on_heartbeat(&beat(3, 3.0, f64::NAN)).is_none());
        assert!(d.on_heartbeat(&beat(3, 3.0, -1.0)).is_none());
        assert!(
            d.on_heartbeat(&beat(2, 2.0, 1.0)).is_none(),
            "a duplicate index"
        );
        let updates = feed(&mut d, 5, 10); // index 3, 4 never arrived
        let last = updates.last().unwrap();
        assert_eq!(last.beats_refused, 3);
        assert_eq!(last.beats_missing, 2);
        assert!(last.mean_rr_ms.is_finite());
        assert_eq!(d.counts().received, 3 + 3 + 10);
    }

    #[test]
    fn a_source_restart_empties_the_window_and_restarts_the_schedule() {
        let mut d = driver(300.0, 5.0);
        feed(&mut d, 0, 50);
        // The source resets: index and onset start over.
        let updates = feed(&mut d, 0, 6);
        assert_eq!(updates.len(), 1, "due 5 s after the new run's first beat");
        let first = &updates[0];
        assert_eq!(first.source_restarts, 1);
        assert_eq!(first.beats_used, 6);
        assert_eq!(first.beats_missing, 0, "a restart is not a gap");
    }

    #[test]
    fn a_gap_longer_than_several_periods_gives_one_update_and_keeps_the_grid() {
        let mut d = driver(300.0, 5.0);
        feed(&mut d, 0, 4);
        // Next beat at 23 s: one update (due 5 s), next due 25 s.
        assert!(d.on_heartbeat(&beat(23, 23.0, 1.0)).is_some());
        assert!(d.on_heartbeat(&beat(24, 24.0, 1.0)).is_none());
        assert!(d.on_heartbeat(&beat(25, 25.0, 1.0)).is_some());
    }

    #[test]
    fn each_computed_window_says_how_many_distinct_rr_values_it_holds() {
        let mut d = driver(300.0, 5.0);
        assert_eq!(d.latest_window(), None);
        feed(&mut d, 0, 6); // RR 1 s throughout: one value
        assert_eq!(
            d.latest_window(),
            Some(WindowFacts {
                end_s: 5.0,
                rr_distinct: 1
            })
        );
        // Alternating 0.8 / 1.2 s: two values, a period-2 rhythm.
        let mut t = 5.0;
        for i in 6..20 {
            let rr = if i % 2 == 0 { 0.8 } else { 1.2 };
            t += rr;
            d.on_heartbeat(&beat(i, t, rr));
        }
        let facts = d.compute().map(|_| d.latest_window().unwrap()).unwrap();
        assert_eq!(facts.rr_distinct, 3, "1.0, 0.8 and 1.2 s");
        assert_eq!(facts.end_s, t);
    }

    #[test]
    fn on_request_the_current_window_is_computed_and_an_empty_one_refused() {
        let mut d = driver(300.0, 5.0);
        assert_eq!(d.compute().unwrap_err(), ComputeError::EmptyWindow);
        feed(&mut d, 0, 3);
        let now = d.compute().unwrap();
        assert_eq!(now.beats_used, 3);
        assert_eq!(d.counts().updates, 1);
    }

    #[test]
    fn a_burst_of_thousands_of_beats_is_taken_whole() {
        let mut d = driver(300.0, 5.0);
        let updates = feed(&mut d, 0, 5000);
        assert_eq!(d.counts().received, 5000);
        assert_eq!(d.counts().accepted, 5000);
        assert_eq!(updates.len(), 999, "due at 5, 10, ..., 4995 s");
        assert!(updates.iter().all(|u| u.beats_used <= 300));
    }

    #[test]
    fn settings_changes_apply_to_the_next_update() {
        let mut d = driver(300.0, 5.0);
        feed(&mut d, 0, 100);
        d.apply(&SettingChange::WindowS(60.0));
        d.apply(&SettingChange::Method("task_force".into()));
        let next = feed(&mut d, 100, 5).pop().unwrap();
        assert_eq!(next.window_s, 60.0);
        assert_eq!(next.beats_used, 60);
        assert_eq!(next.method, "task_force");
    }
}
