//! Welch's averaged periodogram, as `scipy.signal.welch(x, fs, window="hann", nperseg,
//! noverlap=nperseg//2, nfft, detrend=False, scaling="density")` computes it: periodic Hann
//! window, segments starting every `nperseg − noverlap` samples while they fit, one-sided
//! density (×2 except at 0 and Nyquist), mean over segments.

use realfft::RealFftPlanner;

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
    let fft = RealFftPlanner::<f64>::new().plan_fft_forward(nfft);
    let mut input = fft.make_input_vec();
    let mut spectrum = fft.make_output_vec();
    let mut scratch = fft.make_scratch_vec();
    let mut density = vec![0.0; bins];
    for s in 0..count {
        let segment = &signal[s * hop..s * hop + nperseg];
        for ((slot, x), w) in input.iter_mut().zip(segment).zip(&window) {
            *slot = x * w;
        }
        input[nperseg..].iter_mut().for_each(|v| *v = 0.0);
        fft.process_with_scratch(&mut input, &mut spectrum, &mut scratch)
            .expect("buffers come from the plan");
        for (d, c) in density.iter_mut().zip(&spectrum) {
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
