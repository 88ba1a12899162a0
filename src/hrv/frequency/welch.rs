//! Welch's averaged periodogram, as `scipy.signal.welch(x, fs, window="hann", nperseg,
//! noverlap=nperseg//2, nfft, detrend=False, scaling="density")` computes it: periodic Hann
//! window, segments starting every `nperseg − noverlap` samples while they fit, one-sided
//! density (×2 except at 0 and Nyquist), mean over segments.
//!
//! Only the bins up to the highest frequency asked for are computed, by a chirp-z transform
//! ([`super::czt`]). When the FFT length is even, one segment's even and odd samples are
//! packed as the real and imaginary parts of half as many complex samples and the spectra
//! split again afterwards, which halves the transform.

use rustfft::num_complex::Complex;

use super::czt::{Czt, Roots};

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

/// The buffers a Welch estimate works in, kept from one estimate to the next: a 300-s window
/// at 100 Hz needs about half a megabyte, which the allocator would otherwise map and fault in
/// afresh for every window update.
#[derive(Default)]
pub struct Workspace {
    /// The Hann window of the last segment length.
    window: Vec<f64>,
    /// Its segment length (0: none yet).
    window_len: usize,
    dft: RealDft,
}

/// The Welch PSD of `signal` sampled at `fs_hz`, keeping bins up to `max_hz`. `None` when
/// the series holds no whole segment.
pub fn welch(signal: &[f64], fs_hz: f64, cut: Segments, max_hz: f64) -> Option<Psd> {
    welch_in(&mut Workspace::default(), signal, fs_hz, cut, max_hz)
}

/// [`welch`], working in `work`.
pub fn welch_in(
    work: &mut Workspace,
    signal: &[f64],
    fs_hz: f64,
    cut: Segments,
    max_hz: f64,
) -> Option<Psd> {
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
    if work.window_len != nperseg {
        hann(nperseg, &mut work.window);
        work.window_len = nperseg;
    }
    let window = &work.window;
    let scale = 1.0 / (fs_hz * window.iter().map(|w| w * w).sum::<f64>());
    // rfftfreq: k · 1 / (nfft · (1 / fs))
    let step_hz = 1.0 / (nfft as f64 * (1.0 / fs_hz));
    let bins = (0..=nfft / 2)
        .take_while(|&k| k as f64 * step_hz <= max_hz)
        .count();
    work.dft.prepare(nperseg, bins, nfft);
    let mut density = vec![0.0; bins];
    for s in 0..count {
        work.dft
            .add_power(&signal[s * hop..s * hop + nperseg], window, &mut density);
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

/// SciPy's periodic Hann window of `n` points, `0.5 − 0.5 cos(2π i / n)`, into `out`.
fn hann(n: usize, out: &mut Vec<f64>) {
    let roots = Roots::new(n);
    out.clear();
    out.extend((0..n).map(|i| 0.5 - 0.5 * roots.cos(i)));
}

/// The first `bins` bins of the `nfft`-point DFT of `n ≤ nfft` real samples (zero-padded).
///
/// With an even `nfft`, `z_q = x_(2q) + i x_(2q+1)` has the DFT `Z` of period `nfft / 2`, and
/// with `E_k = (Z_k + conj(Z_−k)) / 2`, `O_k = (Z_k − conj(Z_−k)) / 2i` (the DFTs of the even
/// and odd samples) `X_k = E_k + exp(−2πi k / nfft) O_k`: one transform of `n / 2` samples to
/// the bins `−(bins − 1) … bins − 1`. With an odd `nfft` the real samples go in as complex ones.
#[derive(Default)]
struct RealDft {
    czt: Czt,
    /// `exp(−2πi k / nfft)`, `k < bins`, when packed; empty otherwise.
    twiddle: Vec<Complex<f64>>,
    /// Even and odd samples packed (even `nfft`).
    packed: bool,
}

impl RealDft {
    /// Makes this the DFT of `n` samples to `bins ≥ 1` bins of an `nfft`-point transform.
    fn prepare(&mut self, n: usize, bins: usize, nfft: usize) {
        self.packed = nfft.is_multiple_of(2);
        self.twiddle.clear();
        if self.packed {
            let roots = Roots::new(nfft);
            self.twiddle.extend((0..bins).map(|k| roots.at(k)));
            self.czt
                .prepare(n.div_ceil(2), 1 - bins as i64, 2 * bins - 1, nfft / 2);
        } else {
            self.czt.prepare(n, 0, bins, nfft);
        }
    }

    /// Adds `|X_k|²` of `segment · window` to `power[k]`.
    fn add_power(&mut self, segment: &[f64], window: &[f64], power: &mut [f64]) {
        if !self.packed {
            let z = self.czt.transform(|input| {
                for ((slot, x), w) in input.iter_mut().zip(segment).zip(window) {
                    *slot = Complex::new(x * w, 0.0);
                }
            });
            for (p, v) in power.iter_mut().zip(z) {
                *p += v.norm_sqr();
            }
            return;
        }
        let z = self.czt.transform(|input| {
            let pairs = segment.chunks_exact(2).zip(window.chunks_exact(2));
            for (slot, (x, w)) in input.iter_mut().zip(pairs) {
                *slot = Complex::new(x[0] * w[0], x[1] * w[1]);
            }
            if segment.len() % 2 == 1 {
                let last = segment.len() - 1;
                input[input.len() - 1] = Complex::new(segment[last] * window[last], 0.0);
            }
        });
        let zero = self.twiddle.len() - 1;
        for (k, (p, t)) in power.iter_mut().zip(&self.twiddle).enumerate() {
            let (plus, minus) = (z[zero + k], z[zero - k].conj());
            let even = (plus + minus) * 0.5;
            // (plus − minus) / 2i
            let d = (plus - minus) * 0.5;
            let odd = Complex::new(d.im, -d.re);
            *p += (even + t * odd).norm_sqr();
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

    /// `scipy.signal.welch`'s sum written out: each bin a direct DFT sum, angles reduced exactly.
    fn direct_welch(signal: &[f64], fs_hz: f64, cut: Segments, bins: usize) -> Vec<f64> {
        let Segments {
            nperseg,
            noverlap,
            nfft,
        } = cut;
        let hop = nperseg - noverlap;
        let count = (signal.len() - noverlap) / hop;
        let window: Vec<f64> = (0..nperseg)
            .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / nperseg as f64).cos())
            .collect();
        let scale = 1.0 / (fs_hz * window.iter().map(|w| w * w).sum::<f64>());
        (0..bins)
            .map(|k| {
                let power: f64 = (0..count)
                    .map(|s| {
                        let x: Complex<f64> = (0..nperseg)
                            .map(|j| {
                                let r = (j * k % nfft) as f64;
                                let (sin, cos) =
                                    (-2.0 * std::f64::consts::PI * r / nfft as f64).sin_cos();
                                Complex::new(cos, sin) * (signal[s * hop + j] * window[j])
                            })
                            .sum();
                        x.norm_sqr()
                    })
                    .sum();
                let one_sided = if k == 0 || (nfft % 2 == 0 && k == nfft / 2) {
                    1.0
                } else {
                    2.0
                };
                power * scale * one_sided / count as f64
            })
            .collect()
    }

    #[test]
    fn every_bin_is_the_direct_dft_sum_for_even_and_odd_segments_and_fft_lengths() {
        let fs = 10.0;
        let signal: Vec<f64> = (0..701)
            .map(|i| (i as f64 * 0.173).sin() * 40.0 + (i as f64 * 0.031).cos() * 25.0)
            .collect();
        for (nperseg, nfft) in [(350, 700), (351, 702), (233, 233), (200, 401)] {
            let cut = Segments {
                nperseg,
                noverlap: nperseg / 2,
                nfft,
            };
            let psd = welch(&signal, fs, cut, 1.0).unwrap();
            let want = direct_welch(&signal, fs, cut, psd.density.len());
            let top = want.iter().copied().fold(0.0, f64::max);
            for (k, (got, want)) in psd.density.iter().zip(&want).enumerate() {
                assert!(
                    (got - want).abs() <= 1e-12 * top,
                    "nperseg {nperseg} nfft {nfft} bin {k}: {got} vs {want}"
                );
            }
        }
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
