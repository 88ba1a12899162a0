//! The node's [`BeatStore`]: a [`BeatWindow`] (which checks, counts and evicts) held at the
//! longest window the `window_s` parameter allows, cut to the `window_s` in force when the
//! series is handed out. So a change of `window_s` at run time takes effect at the next update
//! with the beats already received (a longer window has them at once, up to what arrived), and
//! the window's counters run on, uninterrupted.

use crate::hrv::window::{Beat, BeatWindow, Push, WindowConfig};
use crate::hrv::RrSeries;

use super::driver::{Admission, BeatStore, StoreCounts};
use super::settings::WINDOW_RANGE_S;

/// A [`BeatWindow`] seen through a shorter `window_s`.
#[derive(Debug, Clone)]
pub struct LiveWindow {
    window: BeatWindow,
    window_s: f64,
}

impl Default for LiveWindow {
    fn default() -> Self {
        LiveWindow::new()
    }
}

impl LiveWindow {
    /// An empty window (RR limits and restart rule: [`WindowConfig`]'s defaults).
    pub fn new() -> LiveWindow {
        let config = WindowConfig {
            window_s: WINDOW_RANGE_S.1,
            ..WindowConfig::default()
        };
        LiveWindow {
            window: BeatWindow::new(config).expect("the longest window is a valid window"),
            window_s: WindowConfig::default().window_s,
        }
    }
}

impl BeatStore for LiveWindow {
    fn push(&mut self, beat_index: u64, time_s: f64, rr_s: f64) -> Admission {
        match self.window.push(Beat {
            beat_index,
            time_s,
            rr_s,
        }) {
            Push::Accepted {
                restarted: true, ..
            } => Admission::Restarted,
            Push::Accepted { .. } => Admission::Accepted,
            Push::Refused(_) => Admission::Refused,
        }
    }

    fn series(&self) -> RrSeries {
        let mut series = self.window.series();
        if let Some(&newest_s) = series.time_s.last() {
            // BeatWindow's rule: onsets after newest − window_s, up to the newest.
            let oldest_s = newest_s - self.window_s;
            let keep_from = series.time_s.partition_point(|&t| t <= oldest_s);
            series.time_s.drain(..keep_from);
            series.rr_ms.drain(..keep_from);
        }
        series
    }

    fn counts(&self) -> StoreCounts {
        let counts = self.window.counts();
        StoreCounts {
            missing: counts.missing,
            refused: counts.refused.total(),
            restarts: u32::try_from(counts.restarts).unwrap_or(u32::MAX),
        }
    }

    fn set_window_s(&mut self, window_s: f64) {
        self.window_s = window_s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn filled(window_s: f64, beats: u64) -> LiveWindow {
        let mut w = LiveWindow::new();
        w.set_window_s(window_s);
        for i in 0..beats {
            assert_eq!(w.push(i, i as f64 * 0.8, 0.8), Admission::Accepted);
        }
        w
    }

    #[test]
    fn the_series_is_cut_to_the_window_in_force() {
        let mut w = filled(60.0, 1000);
        // Onsets 0.8 s apart; the newest at 799.2 s: those after 739.2 s, 75 beats.
        assert_eq!(w.series().rr_ms.len(), 75);
        w.set_window_s(300.0);
        assert_eq!(
            w.series().rr_ms.len(),
            375,
            "a longer window has the beats at once"
        );
        assert_eq!(w.series().rr_ms[0], 800.0);
    }

    #[test]
    fn bad_beats_gaps_and_restarts_are_counted() {
        let mut w = filled(300.0, 10);
        assert_eq!(w.push(10, 8.0, f64::NAN), Admission::Refused);
        assert_eq!(w.push(10, 8.0, 0.8), Admission::Refused, "duplicate index");
        assert_eq!(w.push(13, 10.4, 0.8), Admission::Accepted);
        assert_eq!(w.push(0, 0.0, 0.8), Admission::Restarted);
        let counts = w.counts();
        assert_eq!(counts.refused, 2);
        assert_eq!(counts.missing, 2);
        assert_eq!(counts.restarts, 1);
        assert_eq!(w.series().rr_ms.len(), 1, "a restart empties the window");
    }
}
