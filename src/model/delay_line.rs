//! A signal's history on the integration grid, read back at any earlier time by linear
//! interpolation: the ring buffers behind `ν_s(t - θ)` and `ν_p(t - θ_p)`.
//!
//! Samples are pushed once per step at grid times `t_k = k·h`. Reads take a position in grid
//! units (`k + fraction`) so that no floating-point time is rebuilt from a sum. Before the first
//! sample (negative positions) the history is the stated initial value. The capacity is a power
//! of two so that wrapping is a mask; it is sized from the largest delay the parameters allow and
//! grown (outside the step loop) when a command asks for more. A read older than the capacity is
//! clamped to the oldest sample held, never an out-of-bounds access; with the capacity rule this
//! cannot happen for a delay the parameters accepted.

/// Grid points kept beyond the largest delay: one for interpolation, one for the half-step RK4
/// stages, and slack against rounding of `θ/h`.
const SPARE_POINTS: usize = 4;

/// The history of one scalar signal on a uniform grid.
#[derive(Debug, Clone)]
pub struct DelayLine {
    buf: Vec<f64>,
    mask: usize,
    /// Grid index of the newest sample, or -1 before the first push.
    newest: i64,
    /// Value of the signal at every grid time before the first sample.
    initial: f64,
}

impl DelayLine {
    /// A history able to serve delays up to `max_delay_steps` grid steps, constant at
    /// `initial` before the first sample.
    pub fn new(max_delay_steps: f64, initial: f64) -> DelayLine {
        let cap = Self::capacity_for(max_delay_steps);
        DelayLine {
            buf: vec![initial; cap],
            mask: cap - 1,
            newest: -1,
            initial,
        }
    }

    fn capacity_for(max_delay_steps: f64) -> usize {
        let needed = max_delay_steps.max(0.0).ceil() as usize + SPARE_POINTS;
        needed.next_power_of_two()
    }

    /// How many grid steps back a read can reach without clamping.
    pub fn reach_steps(&self) -> usize {
        self.buf.len() - SPARE_POINTS
    }

    /// Makes room for delays up to `max_delay_steps`, keeping the history. Allocates only
    /// when the current capacity is too small; call it from commands, not from the step loop.
    pub fn ensure_reach(&mut self, max_delay_steps: f64) {
        let cap = Self::capacity_for(max_delay_steps);
        if cap <= self.buf.len() {
            return;
        }
        let mut grown = vec![self.initial; cap];
        let held = (self.newest + 1).min(self.buf.len() as i64);
        for back in 0..held {
            let k = self.newest - back;
            grown[(k as usize) & (cap - 1)] = self.buf[(k as usize) & self.mask];
        }
        self.buf = grown;
        self.mask = cap - 1;
    }

    /// Appends the sample for the next grid index.
    #[inline]
    pub fn push(&mut self, value: f64) {
        self.newest += 1;
        self.buf[(self.newest as usize) & self.mask] = value;
    }

    /// Grid index of the newest sample (-1 when empty).
    pub fn newest_index(&self) -> i64 {
        self.newest
    }

    #[inline]
    fn at_index(&self, k: i64) -> f64 {
        if k < 0 {
            self.initial
        } else {
            self.buf[(k as usize) & self.mask]
        }
    }

    /// The signal at grid position `pos` (in steps; `k + f` lies between samples k and k+1),
    /// linearly interpolated. Positions at or after the newest sample return the newest value
    /// (a zero-order hold, which only delays shorter than one step can ask for).
    #[inline(always)]
    pub fn at(&self, pos: f64) -> f64 {
        let newest = self.newest as f64;
        if pos >= newest {
            return self.at_index(self.newest);
        }
        let oldest = (self.newest - self.reach_steps() as i64) as f64;
        let pos = pos.max(oldest);
        // floor without a libm call: truncate, then step down for negative non-integers
        let mut k = pos as i64;
        if (k as f64) > pos {
            k -= 1;
        }
        let frac = pos - k as f64;
        let a = self.at_index(k);
        let b = self.at_index(k + 1);
        a + (b - a) * frac
    }
}

impl DelayLine {
    /// The signal at `pos`, `pos + ½` and `pos + 1` (grid units): the three distinct times at
    /// which the four RK4 stages of one step read a delayed input. One bounds check and at most
    /// three loads instead of three full [`DelayLine::at`] calls; the same values up to
    /// rounding in the last bits.
    #[inline(always)]
    pub fn at_stages(&self, pos: f64) -> [f64; 3] {
        let oldest = (self.newest - self.reach_steps() as i64) as f64;
        if pos + 1.0 >= self.newest as f64 || pos < oldest {
            return [self.at(pos), self.at(pos + 0.5), self.at(pos + 1.0)];
        }
        let mut k = pos as i64;
        if (k as f64) > pos {
            k -= 1;
        }
        let frac = pos - k as f64;
        let v0 = self.at_index(k);
        let v1 = self.at_index(k + 1);
        let v2 = self.at_index(k + 2);
        let lerp = |a: f64, b: f64, f: f64| a + (b - a) * f;
        // pos + ½ lies between samples k and k+1 when frac < ½, between k+1 and k+2 otherwise;
        // the piecewise-linear form covers both without a branch (with noise drawn per step,
        // frac is random and a branch here would mispredict half the time).
        let f_half = frac + 0.5;
        let half_value = v0 + (v1 - v0) * f_half.min(1.0) + (v2 - v1) * (f_half - 1.0).max(0.0);
        [lerp(v0, v1, frac), half_value, lerp(v1, v2, frac)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_linearly_between_grid_points() {
        let mut line = DelayLine::new(10.0, 0.0);
        for k in 0..20 {
            line.push(2.0 * k as f64 + 1.0); // v(k) = 2k + 1
        }
        assert_eq!(line.at(15.0), 31.0);
        assert!((line.at(12.25) - 25.5).abs() < 1e-12);
        assert!((line.at(18.5) - 38.0).abs() < 1e-12);
    }

    #[test]
    fn before_the_first_sample_the_history_is_the_initial_value() {
        let mut line = DelayLine::new(10.0, 7.0);
        line.push(9.0);
        line.push(11.0);
        assert_eq!(line.at(-3.0), 7.0);
        // between the initial history (k = -1) and the first sample (k = 0)
        assert!((line.at(-0.5) - 8.0).abs() < 1e-12);
        assert!((line.at(0.5) - 10.0).abs() < 1e-12);
    }

    #[test]
    fn reads_at_or_after_the_newest_sample_hold_it() {
        let mut line = DelayLine::new(4.0, 0.0);
        line.push(1.0);
        line.push(2.0);
        assert_eq!(line.at(1.0), 2.0);
        assert_eq!(line.at(1.5), 2.0);
    }

    #[test]
    fn wrapping_keeps_the_last_reach_samples() {
        let mut line = DelayLine::new(5.0, 0.0);
        let reach = line.reach_steps() as f64;
        for k in 0..1000 {
            line.push(k as f64);
        }
        assert_eq!(line.at(999.0 - reach), 999.0 - reach);
        assert!((line.at(999.0 - reach + 0.5) - (999.5 - reach)).abs() < 1e-12);
        // older than the capacity: clamped to the oldest held sample, not garbage
        assert_eq!(line.at(0.0), 999.0 - reach);
    }

    #[test]
    fn stage_reads_equal_single_reads() {
        let mut line = DelayLine::new(300.0, 0.3);
        for k in 0..500 {
            line.push((k as f64 * 0.37).sin());
        }
        let mut pos = 150.0;
        while pos < 499.0 {
            let single = [line.at(pos), line.at(pos + 0.5), line.at(pos + 1.0)];
            let staged = line.at_stages(pos);
            for i in 0..3 {
                assert!(
                    (staged[i] - single[i]).abs() < 1e-15,
                    "at {pos}: {staged:?} vs {single:?}"
                );
            }
            pos += 0.173;
        }
        // the slow path near the newest sample and before t = 0
        assert_eq!(
            line.at_stages(498.7),
            [line.at(498.7), line.at(499.2), line.at(499.7)]
        );
    }

    #[test]
    fn growing_keeps_history() {
        let mut line = DelayLine::new(3.0, -1.0);
        for k in 0..50 {
            line.push(k as f64);
        }
        let before = line.reach_steps();
        line.ensure_reach(100.0);
        assert!(line.reach_steps() >= 100 && line.reach_steps() > before);
        for back in 0..=before as i64 {
            let k = 49 - back;
            assert_eq!(
                line.at(k as f64),
                k as f64,
                "sample {k} survives the resize"
            );
        }
        line.push(50.0);
        assert_eq!(line.at(50.0), 50.0);
        assert!((line.at(49.5) - 49.5).abs() < 1e-12);
    }
}
