//! Real-time pacing: how many integration steps the model should have made by a given wall
//! instant, so that simulated time tracks wall time × `time_scale` without cumulative drift.
//!
//! The mapping is continuous and piecewise linear: from its anchor (a wall instant and the
//! simulated time the mapping had reached then, in ns, across all runs) it advances at
//! `time_scale`. The target step count is computed from the anchor — never by adding a `dt`
//! per tick — so rounding errors cannot accumulate. A time-scale change moves the anchor to the
//! mapping's own value at that instant, not to the steps the model has done, and a restart
//! (`reset`, `preset`) places the new run at the mapping's value too: no command can make
//! simulated time (and so the stamps) fall behind the mapping. An earlier version re-anchored
//! at the step count of the last tick and lost up to one tick per command.

use std::time::Instant;

/// The anchor and scale of the real-time mapping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pacer {
    step_ns: u64,
    time_scale: f64,
    anchor_wall: Instant,
    /// Simulated time the mapping had reached at `anchor_wall`, ns (all runs together).
    anchor_sim_ns: u64,
}

impl Pacer {
    /// Starts pacing at `now` with `steps_now` steps done. `step_s` is the model's h (> 0).
    pub fn new(step_s: f64, time_scale: f64, now: Instant, steps_now: u64) -> Pacer {
        let step_ns = (step_s * 1e9).round().max(1.0) as u64;
        Pacer {
            step_ns,
            time_scale,
            anchor_wall: now,
            anchor_sim_ns: steps_now.saturating_mul(step_ns),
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

    /// Simulated time the mapping has reached at `now`, ns: where the model should be.
    pub fn ideal_sim_ns(&self, now: Instant) -> u64 {
        let elapsed_ns = now.saturating_duration_since(self.anchor_wall).as_nanos();
        let advanced_ns = if self.time_scale == 1.0 {
            // Exact at real time, however long the run.
            elapsed_ns.min(u128::from(u64::MAX)) as u64
        } else {
            (elapsed_ns as f64 * self.time_scale).round() as u64
        };
        self.anchor_sim_ns.saturating_add(advanced_ns)
    }

    /// Steps the model should have completed by `now`.
    pub fn target_steps(&self, now: Instant) -> u64 {
        self.ideal_sim_ns(now) / self.step_ns
    }

    /// How far simulated time lags the mapping at `now` with `steps_done`, s (positive:
    /// behind). Within `[0, h)` after a tick that caught up.
    pub fn lag_s(&self, now: Instant, steps_done: u64) -> f64 {
        let done_ns = i128::from(steps_done) * i128::from(self.step_ns);
        (i128::from(self.ideal_sim_ns(now)) - done_ns) as f64 * 1e-9
    }

    /// Continues the mapping from `now` at `time_scale`: simulated time up to `now` is what
    /// the old scale gave, so setting the current scale again changes nothing.
    pub fn set_time_scale(&mut self, time_scale: f64, now: Instant) {
        self.anchor_sim_ns = self.ideal_sim_ns(now);
        self.anchor_wall = now;
        self.time_scale = time_scale;
    }

    /// Where a run that starts over at `now` (reset, preset) begins in the step count of all
    /// runs, after `steps_done` steps of the runs before it: at the mapping's current step, so
    /// the part of a tick since the last one is not lost, and a stretch the model could not
    /// step (it had failed) is skipped rather than caught up in a burst.
    pub fn steps_at_restart(&self, now: Instant, steps_done: u64) -> u64 {
        steps_done.max(self.target_steps(now))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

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
        pacer.set_time_scale(0.0, t0 + Duration::from_millis(10));
        assert_eq!(pacer.target_steps(t0 + Duration::from_secs(60)), 1005);
    }

    #[test]
    fn a_time_scale_change_keeps_the_simulated_time_continuous() {
        let t0 = Instant::now();
        let mut pacer = Pacer::new(0.001, 1.0, t0, 0);
        let t1 = t0 + Duration::from_secs(2);
        pacer.set_time_scale(10.0, t1);
        assert_eq!(pacer.target_steps(t1), 2000);
        assert_eq!(pacer.target_steps(t1 + Duration::from_secs(1)), 12_000);
    }

    /// What a subscriber sees at time_scale 1: the stamp of the model's state at a tick against
    /// the wall time of that tick. Twenty commands, each landing part-way between two 100 Hz
    /// ticks (10 × `time_scale` 1.0, 10 restarts), and the stamps stay within one step.
    #[test]
    fn stamps_stay_within_one_step_of_wall_time_through_twenty_re_anchors() {
        const STEP_S: f64 = 0.001;
        const TICK: Duration = Duration::from_millis(10);
        const MAX_STAMP_ERROR_S: f64 = 0.001;
        let t0 = Instant::now();
        let mut pacer = Pacer::new(STEP_S, 1.0, t0, 0);
        // Steps of all runs (what the stamps are made of) after each tick.
        let mut steps = 0u64;
        let mut worst_s: f64 = 0.0;
        for k in 1..=400u32 {
            let tick = t0 + TICK * k;
            steps = steps.max(pacer.target_steps(tick));
            let stamp_error_s = (tick - t0).as_secs_f64() - steps as f64 * STEP_S;
            worst_s = worst_s.max(stamp_error_s.abs());
            assert!(
                (pacer.lag_s(tick, steps) - stamp_error_s).abs() < 1e-9,
                "tick {k}: lag {} s, stamp error {stamp_error_s} s",
                pacer.lag_s(tick, steps)
            );
            if k % 20 == 0 {
                // A command between this tick and the next, at a different point each time
                // (and at a different point of a step).
                let command = tick + Duration::from_micros(1_300 + (397 * u64::from(k)) % 8_000);
                if k % 40 == 0 {
                    pacer.set_time_scale(1.0, command);
                } else {
                    steps = pacer.steps_at_restart(command, steps);
                }
            }
        }
        assert!(
            worst_s < MAX_STAMP_ERROR_S,
            "stamps {:.3} ms off wall time after 20 commands",
            worst_s * 1e3
        );
    }

    #[test]
    fn a_restart_after_a_stall_skips_the_stalled_stretch() {
        let t0 = Instant::now();
        let pacer = Pacer::new(0.001, 1.0, t0, 0);
        // The model stopped at 1 s (failed); restarted at 5 s, its new run starts at 5 s.
        assert_eq!(
            pacer.steps_at_restart(t0 + Duration::from_secs(5), 1000),
            5000
        );
        // Never backwards.
        assert_eq!(pacer.steps_at_restart(t0, 1000), 1000);
    }
}
