//! Welch's averaged periodogram, as `scipy.signal.welch(x, fs, window="hann", nperseg,
//! noverlap=nperseg//2, nfft, detrend=False, scaling="density")` computes it: periodic Hann
//! window, segments starting every `nperseg − noverlap` samples while they fit, one-sided
//! density (×2 except at 0 and Nyquist), mean over segments.
//!
//! Only the bins up to the highest frequency asked for are computed, by a chirp-z transform
//! (Bluestein): the FFT length NeuroKit2 implies changes with every window and is often twice
//! a large prime (29,966 = 2 · 14,983), which a direct FFT plans and runs slowly; the
//! transform uses power-of-two FFTs whose plans are made once per process and shared.

use std::sync::{Arc, Mutex, OnceLock};

use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};

/// A one-sided power spectral density, up to a maximum frequency.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Psd {
    /// Bin frequencies, increasing [Hz].
    pub frequency_hz: Vec<f64>,
    /// Density at each bin [ms²/Hz for RR in ms].
    pub density: Vec<f64>,
}

/// How one Welch estimate is cut.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Segments {
    /// Samples per segment.
    pub nperseg: usize,
    /// Samples shared by consecutive segments.
    pub noverlap: usize,
    /// FFT length (≥ `nperseg`, zero-padded).
    pub nfft: usize,
}

/// The Welch PSD of `signal` sampled at `fs_hz`, keeping bins up to `max_hz`. `None` when
/// the series holds no whole segment.
pub fn welch(signal: &[f64], fs_hz: f64, cut: Segments, max_hz: f64) -> Option<Psd> {
    let Segments {
        nperseg,
        noverlap,
        nfft,
    } = cut;
    if nperseg < 2 || noverlap >= nperseg || nfft < nperseg || signal.len() < nperseg {
        return None;
    }
    let hop = nperseg - noverlap;
    let count = (signal.len() - noverlap) / hop;
    let window: Vec<f64> = (0..nperseg)
        .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / nperseg as f64).cos())
        .collect();
    let scale = 1.0 / (fs_hz * window.iter().map(|w| w * w).sum::<f64>());
    // rfftfreq: k · 1 / (nfft · (1 / fs))
    let step_hz = 1.0 / (nfft as f64 * (1.0 / fs_hz));
    let bins = (0..=nfft / 2)
        .take_while(|&k| k as f64 * step_hz <= max_hz)
        .count();
    let czt = Czt::new(nperseg, bins, nfft);
    let mut density = vec![0.0; bins];
    let mut input = vec![0.0; nperseg];
    let mut out = vec![Complex::new(0.0, 0.0); bins];
    for s in 0..count {
        let segment = &signal[s * hop..s * hop + nperseg];
        for ((slot, x), w) in input.iter_mut().zip(segment).zip(&window) {
            *slot = x * w;
        }
        czt.transform(&input, &mut out);
        for (d, c) in density.iter_mut().zip(&out) {
            *d += c.norm_sqr();
        }
    }
    let nyquist = nfft / 2;
    for (k, d) in density.iter_mut().enumerate() {
        let one_sided = if k == 0 || (nfft % 2 == 0 && k == nyquist) {
            1.0
        } else {
            2.0
        };
        *d *= scale * one_sided / count as f64;
    }
    Some(Psd {
        frequency_hz: (0..bins).map(|k| k as f64 * step_hz).collect(),
        density,
    })
}

/// Power-of-two FFT plans, made once and shared by every analysis.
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

/// The first `bins` bins of the `nfft`-point DFT of `n` real samples (zero-padded), as
/// `X_k = c_k Σ_j (x_j c_j) conj(c_(k−j))` with the chirp `c_j = exp(−iπ j² / nfft)`: one
/// circular convolution of length `len ≥ n + bins − 1`, a power of two.
struct Czt {
    /// The chirp `c_j`, j < max(n, bins).
    chirp: Vec<Complex<f64>>,
    /// FFT of the convolution kernel `conj(c_j)`, j from −(n−1) to bins−1, wrapped.
    kernel: Vec<Complex<f64>>,
    forward: Arc<dyn Fft<f64>>,
    inverse: Arc<dyn Fft<f64>>,
    bins: usize,
}

impl Czt {
    fn new(n: usize, bins: usize, nfft: usize) -> Czt {
        let len = (n + bins - 1).next_power_of_two();
        let period = 2 * nfft as u128;
        // the angle from j² mod 2·nfft, exact in integers: no precision lost for large j
        let chirp: Vec<Complex<f64>> = (0..n.max(bins))
            .map(|j| {
                let r = (j as u128 * j as u128 % period) as f64;
                let (sin, cos) = (-std::f64::consts::PI * r / nfft as f64).sin_cos();
                Complex::new(cos, sin)
            })
            .collect();
        let (forward, inverse) = (plan(len, false), plan(len, true));
        let mut kernel = vec![Complex::new(0.0, 0.0); len];
        for (j, c) in chirp.iter().enumerate().take(bins) {
            kernel[j] = c.conj();
        }
        for (j, c) in chirp.iter().enumerate().take(n).skip(1) {
            kernel[len - j] = c.conj();
        }
        forward.process(&mut kernel);
        Czt {
            chirp,
            kernel,
            forward,
            inverse,
            bins,
        }
    }

    fn transform(&self, x: &[f64], out: &mut [Complex<f64>]) {
        let len = self.kernel.len();
        let mut buf = vec![Complex::new(0.0, 0.0); len];
        for ((slot, &v), c) in buf.iter_mut().zip(x).zip(&self.chirp) {
            *slot = c * v;
        }
        self.forward.process(&mut buf);
        for (b, k) in buf.iter_mut().zip(&self.kernel) {
            *b *= k;
        }
        self.inverse.process(&mut buf);
        let norm = 1.0 / len as f64;
        for (k, o) in out.iter_mut().enumerate().take(self.bins) {
            *o = self.chirp[k] * buf[k] * norm;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sine_puts_its_power_at_its_frequency_and_parseval_holds() {
        let fs = 4.0;
        let amplitude = 30.0;
        let signal: Vec<f64> = (0..1200)
            .map(|i| amplitude * (2.0 * std::f64::consts::PI * 0.25 * i as f64 / fs).sin())
            .collect();
        let cut = Segments {
            nperseg: 512,
            noverlap: 256,
            nfft: 1024,
        };
        let psd = welch(&signal, fs, cut, 2.0).unwrap();
        let peak = psd
            .density
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .unwrap()
            .0;
        assert!((psd.frequency_hz[peak] - 0.25).abs() < 1e-9);
        // the integral of the density is the signal's variance, A²/2
        let df = psd.frequency_hz[1];
        let power: f64 = psd.density.iter().sum::<f64>() * df;
        assert!(
            (power / (amplitude * amplitude / 2.0) - 1.0).abs() < 0.01,
            "{power}"
        );
    }

    #[test]
    fn a_series_shorter_than_a_segment_has_no_estimate() {
        let cut = Segments {
            nperseg: 16,
            noverlap: 8,
            nfft: 32,
        };
        assert!(welch(&[1.0; 10], 4.0, cut, 2.0).is_none());
    }
}
