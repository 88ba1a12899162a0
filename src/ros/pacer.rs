//! Real-time pacing: how many integration steps the model should have made by a given wall
//! instant, so that simulated time tracks wall time × `time_scale` without cumulative drift.
//!
//! The target is computed from an anchor (wall instant, step count) — never by adding a `dt`
//! per tick — so rounding errors cannot accumulate: after every tick the simulated time is
//! within one step of `anchor + elapsed × time_scale`. Changing the time scale (or pausing with
//! 0) moves the anchor to the current point.

use std::time::{Duration, Instant};

/// The anchor and scale of the real-time mapping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pacer {
    step_ns: u64,
    time_scale: f64,
    anchor_wall: Instant,
    anchor_steps: u64,
}

impl Pacer {
    /// Starts pacing at `now` with `steps_now` steps done. `step_s` is the model's h (> 0).
    pub fn new(step_s: f64, time_scale: f64, now: Instant, steps_now: u64) -> Pacer {
        Pacer {
            step_ns: (step_s * 1e9).round().max(1.0) as u64,
            time_scale,
            anchor_wall: now,
            anchor_steps: steps_now,
        }
    }

    /// The integration step, ns.
    pub fn step_ns(&self) -> u64 {
        self.step_ns
    }

    /// The current ratio of simulated to wall time.
    pub fn time_scale(&self) -> f64 {
        self.time_scale
    }

    /// Steps the model should have completed by `now`.
    pub fn target_steps(&self, now: Instant) -> u64 {
        let elapsed_ns = now.saturating_duration_since(self.anchor_wall).as_nanos() as f64;
        let steps = (elapsed_ns * self.time_scale / self.step_ns as f64).floor();
        self.anchor_steps + steps as u64
    }

    /// How far simulated time lags the ideal mapping at `now` with `steps_done`, s (positive:
    /// behind). Within `[0, h)` after a tick that caught up.
    pub fn lag_s(&self, now: Instant, steps_done: u64) -> f64 {
        let elapsed_s = now
            .saturating_duration_since(self.anchor_wall)
            .as_secs_f64();
        let ideal_s = elapsed_s * self.time_scale;
        let done_s =
            (steps_done.saturating_sub(self.anchor_steps)) as f64 * self.step_ns as f64 * 1e-9;
        ideal_s - done_s
    }

    /// Re-anchors at (`now`, `steps_now`) with a new scale: used for a time-scale change, and
    /// when the model stopped stepping (failure) so no backlog builds up.
    pub fn reanchor(&mut self, time_scale: f64, now: Instant, steps_now: u64) {
        self.time_scale = time_scale;
        self.anchor_wall = now;
        self.anchor_steps = steps_now;
    }

    /// Wall time since the anchor.
    pub fn since_anchor(&self, now: Instant) -> Duration {
        now.saturating_duration_since(self.anchor_wall)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_target_follows_wall_time_without_accumulating_rounding() {
        let t0 = Instant::now();
        let pacer = Pacer::new(0.001, 1.0, t0, 0);
        // 10 minutes of 100 Hz ticks: the target at the last tick is exact, not a sum of dts.
        let ten_minutes = Duration::from_secs(600);
        assert_eq!(pacer.target_steps(t0 + ten_minutes), 600_000);
        assert_eq!(pacer.target_steps(t0 + Duration::from_micros(10_999)), 10);
        assert!(pacer.lag_s(t0 + ten_minutes, 600_000).abs() < 1e-9);
    }

    #[test]
    fn accelerated_and_paused_runs() {
        let t0 = Instant::now();
        let mut pacer = Pacer::new(0.001, 100.0, t0, 5);
        assert_eq!(pacer.target_steps(t0 + Duration::from_millis(10)), 5 + 1000);
        pacer.reanchor(0.0, t0 + Duration::from_millis(10), 1005);
        assert_eq!(pacer.target_steps(t0 + Duration::from_secs(60)), 1005);
    }

    #[test]
    fn a_time_scale_change_keeps_the_simulated_time_continuous() {
        let t0 = Instant::now();
        let mut pacer = Pacer::new(0.001, 1.0, t0, 0);
        let t1 = t0 + Duration::from_secs(2);
        let done = pacer.target_steps(t1);
        pacer.reanchor(10.0, t1, done);
        assert_eq!(pacer.target_steps(t1), 2000);
        assert_eq!(pacer.target_steps(t1 + Duration::from_secs(1)), 12_000);
    }
}
