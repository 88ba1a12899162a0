//! The chirp-z transform (Bluestein): a run of DFT bins of any period from power-of-two FFTs,
//! and the roots of unity it is built from.
//!
//! Welch's FFT length changes with every window and is often twice a large prime (29,966 =
//! 2 · 14,983), which a direct FFT plans and runs slowly; only the few bins below the PSD's
//! top frequency are needed anyway. The chirp-z transform gets them from one circular
//! convolution whose length is a power of two; its plans are made once per process and shared.

use std::sync::{Arc, Mutex, OnceLock};

use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};

/// `exp(−2πi r / m)` for any `r < m`, as the product of two table entries: every angle is an
/// exact fraction of the circle (no `r · 2π/m` rounding that grows with `r`), for the cost of
/// about `2√m` `sin_cos` calls instead of `m`.
pub(super) struct Roots {
    m: usize,
    /// log₂ of the fine table's length (a power of two ≥ √m, so an index splits by shifting).
    shift: u32,
    /// `exp(−2πi (i << shift) / m)`.
    coarse: Vec<Complex<f64>>,
    /// `exp(−2πi j / m)`, `j < 1 << shift`.
    fine: Vec<Complex<f64>>,
}

impl Roots {
    /// The `m`-th roots of unity (`m ≥ 1`).
    pub(super) fn new(m: usize) -> Roots {
        let fine_len = (m as f64).sqrt().ceil().max(1.0) as usize;
        let shift = fine_len.next_power_of_two().trailing_zeros();
        let root = |r: usize| {
            let (sin, cos) = (-2.0 * std::f64::consts::PI * r as f64 / m as f64).sin_cos();
            Complex::new(cos, sin)
        };
        Roots {
            m,
            shift,
            coarse: (0..=(m >> shift)).map(|i| root(i << shift)).collect(),
            fine: (0..1 << shift).map(root).collect(),
        }
    }

    /// `cos(2π r / m)`, `r < m`: the real part of [`Roots::at`] alone.
    pub(super) fn cos(&self, r: usize) -> f64 {
        debug_assert!(r < self.m);
        let (c, f) = (
            self.coarse[r >> self.shift],
            self.fine[r & ((1 << self.shift) - 1)],
        );
        c.re * f.re - c.im * f.im
    }

    /// `exp(−2πi r / m)`, `r < m`.
    pub(super) fn at(&self, r: usize) -> Complex<f64> {
        debug_assert!(r < self.m);
        self.coarse[r >> self.shift] * self.fine[r & ((1 << self.shift) - 1)]
    }
}

/// `j² mod m` for `j = 0, 1, 2, …`, by exact integer steps (`(j+1)² = j² + 2j + 1`): no
/// products that overflow and no divisions.
fn squares_mod(m: usize) -> impl Iterator<Item = usize> {
    let (mut square, mut step) = (0usize, 1 % m);
    std::iter::from_fn(move || {
        let now = square;
        square += step;
        if square >= m {
            square -= m;
        }
        step += 2;
        while step >= m {
            step -= m;
        }
        Some(now)
    })
}

/// `a mod m` for `a < 2m`.
fn wrap(a: usize, m: usize) -> usize {
    if a >= m {
        a - m
    } else {
        a
    }
}

/// Forward or inverse FFT plans, made once per length and shared by every analysis.
fn plan(len: usize, inverse: bool) -> Arc<dyn Fft<f64>> {
    static PLANNER: OnceLock<Mutex<FftPlanner<f64>>> = OnceLock::new();
    let mut planner = PLANNER
        .get_or_init(|| Mutex::new(FftPlanner::new()))
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    if inverse {
        planner.plan_fft_inverse(len)
    } else {
        planner.plan_fft_forward(len)
    }
}

/// A forward and an inverse FFT plan of one length.
type Plans = (Arc<dyn Fft<f64>>, Arc<dyn Fft<f64>>);

/// The bins `k = first, first + 1, …, first + bins − 1` of `Σ_q z_q exp(−2πi q k / period)`
/// for `len_in` complex samples `z_q`, by Bluestein's `qk = (q² + k² − (k−q)²) / 2`: with the
/// chirp `c_j = exp(−iπ j² / period)`, `Z_(first+m) = c_m Σ_q (z_q W^(q·first) c_q) conj(c_(m−q))`,
/// one circular convolution of a power-of-two length `≥ len_in + bins − 1`.
///
/// A transform is prepared for its sizes and then run on any number of inputs; preparing it
/// again for other sizes reuses its buffers, so that a stream of window updates allocates
/// nothing once the buffers have grown.
#[derive(Default)]
pub(super) struct Czt {
    /// `W^(q·first) c_q`, the input's factor, `q < len_in`.
    pre: Vec<Complex<f64>>,
    /// `c_m / len`, the output's factor (with the inverse FFT's normalisation), `m < bins`.
    post: Vec<Complex<f64>>,
    /// FFT of the convolution kernel `conj(c_j)`, `j` from `−(len_in − 1)` to `bins − 1`, wrapped.
    kernel: Vec<Complex<f64>>,
    /// The plans, `None` before the first preparation.
    plans: Option<Plans>,
    /// The convolution, in place.
    buf: Vec<Complex<f64>>,
    /// The FFTs' scratch.
    scratch: Vec<Complex<f64>>,
    /// The bins of the last transform.
    out: Vec<Complex<f64>>,
}

impl Czt {
    /// A transform of `len_in ≥ 1` samples to `bins ≥ 1` bins from `first`, of period `period`.
    #[cfg(test)]
    fn new(len_in: usize, first: i64, bins: usize, period: usize) -> Czt {
        let mut czt = Czt::default();
        czt.prepare(len_in, first, bins, period);
        czt
    }

    /// Makes this the transform of `len_in ≥ 1` samples to `bins ≥ 1` bins from `first`, of
    /// period `period`.
    pub(super) fn prepare(&mut self, len_in: usize, first: i64, bins: usize, period: usize) {
        let len = (len_in + bins - 1).next_power_of_two();
        // every factor is exp(−2πi r / 2·period) for an integer r: c_j at r = j², W^(q·first) at 2q·first
        let circle = 2 * period;
        let roots = Roots::new(circle);
        let shift = (2 * first).rem_euclid(circle as i64) as usize;
        let zero = Complex::new(0.0, 0.0);
        let mut offset = 0;
        self.pre.resize(len_in, zero);
        for (p, square) in self.pre.iter_mut().zip(squares_mod(circle)) {
            *p = roots.at(wrap(square + offset, circle));
            offset = wrap(offset + shift, circle);
        }
        // the chirp, c_j for j < max(len_in, bins), goes into `buf` and from there into `kernel`
        self.buf.resize(len_in.max(bins), zero);
        for (c, square) in self.buf.iter_mut().zip(squares_mod(circle)) {
            *c = roots.at(square);
        }
        let norm = 1.0 / len as f64;
        self.post.clear();
        self.post.extend(self.buf[..bins].iter().map(|c| c * norm));
        self.kernel.clear();
        self.kernel.resize(len, zero);
        for (j, c) in self.buf.iter().enumerate().take(bins) {
            self.kernel[j] = c.conj();
        }
        for (j, c) in self.buf.iter().enumerate().take(len_in).skip(1) {
            self.kernel[len - j] = c.conj();
        }
        let (forward, inverse) = (plan(len, false), plan(len, true));
        let scratch_len = forward
            .get_inplace_scratch_len()
            .max(inverse.get_inplace_scratch_len());
        self.scratch.resize(scratch_len, zero);
        forward.process_with_scratch(&mut self.kernel, &mut self.scratch);
        self.buf.resize(len, zero);
        self.out.resize(bins, zero);
        self.plans = Some((forward, inverse));
    }

    /// The bins of the `len_in` samples `fill` writes into the slice it is given.
    pub(super) fn transform(&mut self, fill: impl FnOnce(&mut [Complex<f64>])) -> &[Complex<f64>] {
        let (forward, inverse) = self.plans.as_ref().expect("a prepared transform");
        let (input, padding) = self.buf.split_at_mut(self.pre.len());
        fill(input);
        for (z, p) in input.iter_mut().zip(&self.pre) {
            *z *= p;
        }
        padding.fill(Complex::new(0.0, 0.0));
        forward.process_with_scratch(&mut self.buf, &mut self.scratch);
        for (b, k) in self.buf.iter_mut().zip(&self.kernel) {
            *b *= k;
        }
        inverse.process_with_scratch(&mut self.buf, &mut self.scratch);
        for ((o, b), p) in self.out.iter_mut().zip(&self.buf).zip(&self.post) {
            *o = b * p;
        }
        &self.out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The same bins summed directly, angles reduced exactly.
    fn direct(z: &[Complex<f64>], first: i64, bins: usize, period: usize) -> Vec<Complex<f64>> {
        (0..bins as i64)
            .map(|m| {
                z.iter()
                    .enumerate()
                    .map(|(q, v)| {
                        let r = (q as i64 * (first + m)).rem_euclid(period as i64);
                        let (s, c) =
                            (-2.0 * std::f64::consts::PI * r as f64 / period as f64).sin_cos();
                        v * Complex::new(c, s)
                    })
                    .sum()
            })
            .collect()
    }

    #[test]
    fn the_roots_are_those_of_sin_cos_to_rounding() {
        for m in [1, 2, 7, 1000, 29_966, 30_000] {
            let roots = Roots::new(m);
            for r in (0..m).step_by((m / 97).max(1)) {
                let (s, c) = (-2.0 * std::f64::consts::PI * r as f64 / m as f64).sin_cos();
                // sin_cos's own argument carries up to half an ulp of 2π (4.4e-16)
                let error = (roots.at(r) - Complex::new(c, s)).norm();
                assert!(error < 3e-15, "{m} {r}: {error:e}");
            }
        }
    }

    #[test]
    fn squares_mod_m_are_the_squares_reduced() {
        for m in [1, 2, 5, 64, 997] {
            let got: Vec<usize> = squares_mod(m).take(3 * m + 5).collect();
            let want: Vec<usize> = (0..3 * m + 5).map(|j| j * j % m).collect();
            assert_eq!(got, want, "m = {m}");
        }
    }

    #[test]
    fn the_transform_equals_the_direct_sum_for_any_first_bin_and_period() {
        let z: Vec<Complex<f64>> = (0..300)
            .map(|i| Complex::new((i as f64 * 0.37).sin(), (i as f64 * 0.11).cos() - 0.5))
            .collect();
        for (first, bins, period) in [(0, 40, 1000), (-20, 41, 997), (5, 3, 300), (-3, 7, 601)] {
            let want = direct(&z, first, bins, period);
            let mut czt = Czt::new(z.len(), first, bins, period);
            let got = czt.transform(|input| input.copy_from_slice(&z)).to_vec();
            for (g, w) in got.iter().zip(&want) {
                assert!((g - w).norm() < 1e-11 * (1.0 + w.norm()), "{g} vs {w}");
            }
            // a second transform of other data reuses the buffers
            let doubled = |input: &mut [Complex<f64>]| {
                for (slot, v) in input.iter_mut().zip(&z) {
                    *slot = v * 2.0;
                }
            };
            let got = czt.transform(doubled).to_vec();
            assert!((got[0] - want[0] * 2.0).norm() < 1e-10);
        }
        // one transform prepared for shrinking and growing sizes in turn
        let mut czt = Czt::default();
        for (len_in, first, bins, period) in
            [(300, -20, 41, 997), (120, 0, 10, 400), (300, 2, 60, 1200)]
        {
            czt.prepare(len_in, first, bins, period);
            let want = direct(&z[..len_in], first, bins, period);
            let got = czt.transform(|input| input.copy_from_slice(&z[..len_in]));
            assert_eq!(got.len(), bins);
            for (g, w) in got.iter().zip(&want) {
                assert!((g - w).norm() < 1e-11 * (1.0 + w.norm()), "{g} vs {w}");
            }
        }
    }
}
