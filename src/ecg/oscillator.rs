//! A sinusoid sampled at consecutive sample indices for the cost of a complex multiplication:
//! `(cos θₙ, sin θₙ)` with `θₙ = 2π·frac(n·cycles_per_sample) + phase`, rotated from one index
//! to the next and recomputed exactly (`libm` sin and cos) every [`ANCHOR_EVERY`] indices; an
//! index reached by a jump is rotated to from the anchor before it. Each value depends only on
//! its index and the settings, so the samples stay bit-identical however a stream is cut into
//! blocks or skips; between anchors the rotation drifts by less than 10⁻¹³.

/// Indices between exact recomputations.
pub const ANCHOR_EVERY: u64 = 1024;

/// One sinusoid at a fixed number of cycles per sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Oscillator {
    cycles_per_sample: f64,
    phase_rad: f64,
    step: (f64, f64),
    state: (f64, f64),
    /// The index `state` belongs to.
    index: Option<u64>,
}

impl Oscillator {
    /// `cycles_per_sample` = frequency / sample rate; `phase_rad` at index 0.
    pub fn new(cycles_per_sample: f64, phase_rad: f64) -> Oscillator {
        let delta = 2.0 * std::f64::consts::PI * cycles_per_sample;
        Oscillator {
            cycles_per_sample,
            phase_rad,
            step: (libm::cos(delta), libm::sin(delta)),
            state: (1.0, 0.0),
            index: None,
        }
    }

    /// The exact value at `index`.
    pub fn exact(&self, index: u64) -> (f64, f64) {
        let cycles = index as f64 * self.cycles_per_sample;
        let theta = 2.0 * std::f64::consts::PI * (cycles - cycles.floor()) + self.phase_rad;
        (libm::cos(theta), libm::sin(theta))
    }

    /// `(cos θ, sin θ)` at `index`: the exact value at the last anchor at or before it, rotated
    /// forward to it, so the value depends on the index alone, not on the indices asked for
    /// before (a stream that skips samples gets the values an unbroken one gets).
    #[inline]
    pub fn at(&mut self, index: u64) -> (f64, f64) {
        let (mut state, from) = match self.index {
            Some(previous)
                if previous < index && previous / ANCHOR_EVERY == index / ANCHOR_EVERY =>
            {
                (self.state, previous)
            }
            _ => {
                let anchor = index - index % ANCHOR_EVERY;
                (self.exact(anchor), anchor)
            }
        };
        let (dc, ds) = self.step;
        for _ in from..index {
            let (c, s) = state;
            state = (c * dc - s * ds, s * dc + c * ds);
        }
        self.state = state;
        self.index = Some(index);
        state
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rotation_stays_on_the_exact_sinusoid_and_skips_reanchor() {
        let mut osc = Oscillator::new(0.2 / 500.0, 0.4);
        let mut worst = 0.0f64;
        for n in (0..5000).chain(7000..9000) {
            let (c, s) = osc.at(n);
            let (ce, se) = osc.exact(n);
            worst = worst.max((c - ce).abs()).max((s - se).abs());
        }
        assert!(worst < 1e-13, "{worst}");
        let mut a = Oscillator::new(0.1, 0.0);
        let mut b = Oscillator::new(0.1, 0.0);
        let from_zero: Vec<_> = (0..3000).map(|n| a.at(n)).collect();
        let from_late: Vec<_> = (2000..3000).map(|n| b.at(n)).collect();
        // a stream that starts late, or jumps, gets the values of one that did not
        assert_eq!(from_zero[2000..], from_late[..]);
        let mut c = Oscillator::new(0.1, 0.0);
        let jumping: Vec<_> = [5, 6, 900, 1500, 1023, 1024, 2999]
            .iter()
            .map(|&n| (n, c.at(n)))
            .collect();
        for (n, value) in jumping {
            assert_eq!(value, from_zero[n as usize], "index {n}");
        }
    }
}
