//! When a stream of beats is analysed: the one update grid the live `hrv` node and the offline
//! `sh_cardio hrv --input` command share, so that a recording analysed offline gives exactly
//! the windows the node publishes when the same recording is replayed to it.
//!
//! Time is the source's own (each beat's onset), never a wall clock: the first accepted beat of
//! a stretch starts the grid at `t₀`, and an update is due at the first accepted beat at or
//! after `t₀ + k · period_s` (k = 1, 2, …). The window analysed then includes that beat. A gap
//! spanning several grid points gives one update, at the first beat after it, and the grid runs
//! on (the next point after that beat). A source restart starts a new stretch with a new `t₀`.
//! A new period takes effect from the next update.

/// The update grid of one stream.
#[derive(Debug, Clone, PartialEq)]
pub struct UpdateSchedule {
    period_s: f64,
    /// Onset of the current stretch's first beat [s] and the next due time [s]; `None` until a
    /// stretch begins.
    stretch: Option<Stretch>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Stretch {
    start_s: f64,
    next_due_s: f64,
}

/// An update that is due at the beat just offered.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Due {
    /// Beat time since the stretch began [s]: at least `window_s` means the window has filled.
    pub since_start_s: f64,
}

impl UpdateSchedule {
    /// A grid of `period_s` (positive and finite: checked by the caller's settings).
    pub fn new(period_s: f64) -> UpdateSchedule {
        UpdateSchedule {
            period_s,
            stretch: None,
        }
    }

    /// The period in force [s].
    pub fn period_s(&self) -> f64 {
        self.period_s
    }

    /// Changes the period; the next due time already set stands.
    pub fn set_period_s(&mut self, period_s: f64) {
        self.period_s = period_s;
    }

    /// Onset of the current stretch's first beat [s].
    pub fn stretch_start_s(&self) -> Option<f64> {
        self.stretch.map(|s| s.start_s)
    }

    /// Takes one accepted beat at onset `time_s` [s]; `restarted` when the window restarted at
    /// it (a new stretch). Returns the update it makes due.
    pub fn on_beat(&mut self, time_s: f64, restarted: bool) -> Option<Due> {
        let period_s = self.period_s;
        match &mut self.stretch {
            Some(s) if !restarted => {
                if time_s < s.next_due_s {
                    return None;
                }
                // The next grid point after this beat (several may have passed in a gap).
                let periods = ((time_s - s.next_due_s) / period_s).floor() + 1.0;
                s.next_due_s += periods * period_s;
                Some(Due {
                    since_start_s: time_s - s.start_s,
                })
            }
            _ => {
                self.stretch = Some(Stretch {
                    start_s: time_s,
                    next_due_s: time_s + period_s,
                });
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dues(schedule: &mut UpdateSchedule, times_s: &[f64]) -> Vec<f64> {
        times_s
            .iter()
            .filter_map(|&t| schedule.on_beat(t, false).map(|_| t))
            .collect()
    }

    #[test]
    fn an_update_is_due_at_the_first_beat_at_or_after_each_grid_point() {
        let mut s = UpdateSchedule::new(5.0);
        let beats: Vec<f64> = (0..=40).map(|i| 3.0 + i as f64 * 0.75).collect();
        // Grid from 3 s: 8, 13, 18, 23, 28, 33 s; beats every 0.75 s from 3 s.
        assert_eq!(dues(&mut s, &beats), [8.25, 13.5, 18.0, 23.25, 28.5, 33.0]);
        assert_eq!(s.stretch_start_s(), Some(3.0));
    }

    #[test]
    fn a_gap_gives_one_update_and_the_grid_runs_on() {
        let mut s = UpdateSchedule::new(5.0);
        assert_eq!(dues(&mut s, &[0.0, 1.0, 23.0, 24.0, 25.0]), [23.0, 25.0]);
    }

    #[test]
    fn a_restart_starts_a_new_grid_and_reports_time_since_it() {
        let mut s = UpdateSchedule::new(5.0);
        dues(&mut s, &[0.0, 4.0, 9.0]);
        assert_eq!(s.on_beat(2.0, true), None, "the restart's first beat");
        assert_eq!(s.on_beat(6.0, false), None);
        assert_eq!(s.on_beat(7.5, false), Some(Due { since_start_s: 5.5 }));
    }

    #[test]
    fn a_new_period_applies_after_the_next_update() {
        let mut s = UpdateSchedule::new(5.0);
        dues(&mut s, &[0.0]);
        s.set_period_s(2.0);
        assert_eq!(dues(&mut s, &[1.0, 4.0, 5.0, 6.0, 7.0, 8.0]), [5.0, 7.0]);
        assert_eq!(s.period_s(), 2.0);
    }
}
