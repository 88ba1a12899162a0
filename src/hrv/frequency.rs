//! Frequency-domain measures: the RR series resampled on an even grid, detrended, its Welch
//! PSD, and the power, ratios and peaks of the Task Force bands.
//!
//! The pipeline is NeuroKit2's `hrv_frequency` step by step (`intervals_process` →
//! `signal_psd` → `signal_power`) with the method's choices at each step: grid `t₀, t₀ + 1/fs,
//! …` up to the last beat plus one sample (`np.arange`), end values held outside the beats,
//! mean removed, band power the trapezoid over the PSD bins `lo ≤ f < hi` above the PSD floor.
//! Powers are in ms² (RR in ms); NeuroKit2's default `normalize=True` would divide the PSD by
//! its maximum first.

mod czt;
pub mod detrend;
pub mod spline;
pub mod welch;

use std::cell::RefCell;

use super::method::{Band, Detrending, Method, PsdFloor, Segmenting};
use super::metrics::{Metric, NotComputed};
use super::series::RrSeries;
pub use welch::Psd;
use welch::Segments;

/// Highest PSD frequency kept [Hz] (NeuroKit2's `max_frequency`, the top of its VHF band).
pub const PSD_MAX_HZ: f64 = 0.5;

/// The frequency-domain part of the panel.
#[derive(Debug, Clone, PartialEq)]
pub struct FrequencyDomain {
    /// VLF power [ms²].
    pub vlf_power_ms2: Metric,
    /// LF power [ms²].
    pub lf_power_ms2: Metric,
    /// HF power [ms²].
    pub hf_power_ms2: Metric,
    /// VLF + LF + HF [ms²].
    pub total_power_ms2: Metric,
    /// LF / HF.
    pub lf_hf_ratio: Metric,
    /// LF / (LF + HF) × 100 [n.u.].
    pub lf_nu: Metric,
    /// HF / (LF + HF) × 100 [n.u.].
    pub hf_nu: Metric,
    /// LF peak [Hz].
    pub lf_peak_hz: Metric,
    /// HF peak [Hz].
    pub hf_peak_hz: Metric,
}

impl FrequencyDomain {
    fn all(reason: NotComputed) -> FrequencyDomain {
        FrequencyDomain {
            vlf_power_ms2: Err(reason),
            lf_power_ms2: Err(reason),
            hf_power_ms2: Err(reason),
            total_power_ms2: Err(reason),
            lf_hf_ratio: Err(reason),
            lf_nu: Err(reason),
            hf_nu: Err(reason),
            lf_peak_hz: Err(reason),
            hf_peak_hz: Err(reason),
        }
    }
}

/// The evenly resampled RR series [ms] at `method.interpolation_rate_hz`, or `None` with
/// fewer beats than the spline needs.
pub fn resample(series: &RrSeries, method: &Method) -> Option<Vec<f64>> {
    let mut out = Vec::new();
    resample_into(series, method, &mut out)?;
    Some(out)
}

/// [`resample`] into `out` (cleared first).
fn resample_into(series: &RrSeries, method: &Method, out: &mut Vec<f64>) -> Option<()> {
    let degree = method.interpolation.degree();
    let spline = spline::Spline::through(&series.time_s, &series.rr_ms, degree)?;
    let step_s = 1.0 / method.interpolation_rate_hz;
    let t0 = *series.time_s.first()?;
    let stop = series.time_s.last()? + step_s;
    // np.arange(start, stop, step): ceil((stop − start) / step) points at start + i·δ,
    // δ = (start + step) − start
    let count = ((stop - t0) / step_s).ceil() as usize;
    let delta = (t0 + step_s) - t0;
    spline.eval_grid(t0, delta, count, out);
    Some(())
}

/// Welch segmenting of `n` samples at `fs_hz`, and the PSD floor [Hz].
fn segments(n: usize, fs_hz: f64, method: &Method) -> (Segments, f64) {
    let half = n as f64 / 2.0;
    // NeuroKit2: min_frequency = 2·fs / (N/2); nperseg = int(2 / min_frequency · fs) ≤ N/2
    let nk_min_hz = 2.0 * fs_hz / half;
    let nperseg = match method.welch.segmenting {
        Segmenting::NeuroKit2 => {
            let nperseg = (2.0 / nk_min_hz * fs_hz) as usize;
            if nperseg as f64 > half {
                half as usize
            } else {
                nperseg
            }
        }
        Segmenting::Fixed { segment_s } => ((segment_s * fs_hz).round() as usize).min(n),
    };
    let noverlap = (nperseg as f64 * method.welch.overlap) as usize;
    let floor_hz = match method.welch.floor {
        PsdFloor::NeuroKit2 => nk_min_hz,
        PsdFloor::Zero => 0.0,
    };
    let nfft = nperseg * method.welch.nfft_factor.max(1);
    (
        Segments {
            nperseg,
            noverlap,
            nfft,
        },
        floor_hz,
    )
}

/// The PSD the band powers are taken from: resampled, detrended, mean removed, Welch, bins
/// from the floor up to [`PSD_MAX_HZ`]. `None` with too few beats for the spline or a
/// segment. The offline report plots this.
pub fn psd(series: &RrSeries, method: &Method) -> Option<Psd> {
    thread_local! {
        /// The resampled series and the Welch buffers, kept between this thread's window
        /// updates (about 0.7 MB for a 300-s window at 100 Hz, mapped and faulted in afresh
        /// when allocated every time). What carries over is capacity and the Hann window of
        /// the last segment length, a function of that length alone: no result depends on
        /// what was analysed before.
        static WORK: RefCell<(Vec<f64>, welch::Workspace)> = RefCell::default();
    }
    WORK.with_borrow_mut(|(signal, work)| {
        resample_into(series, method, signal)?;
        if let Detrending::SmoothnessPriors { lambda } = method.detrending {
            *signal = detrend::smoothness_priors(signal, lambda)?;
        }
        let mean = signal.iter().sum::<f64>() / signal.len() as f64;
        signal.iter_mut().for_each(|v| *v -= mean);
        let fs = method.interpolation_rate_hz;
        let (cut, floor_hz) = segments(signal.len(), fs, method);
        let mut psd = welch::welch_in(work, signal, fs, cut, PSD_MAX_HZ)?;
        let first = psd
            .frequency_hz
            .iter()
            .take_while(|&&f| f < floor_hz)
            .count();
        psd.frequency_hz.drain(..first);
        psd.density.drain(..first);
        Some(psd)
    })
}

/// Power in `band` (trapezoid over its bins) and the frequency of its largest bin.
fn band_power(psd: &Psd, band: Band) -> Option<(f64, f64)> {
    let idx: Vec<usize> = (0..psd.frequency_hz.len())
        .filter(|&k| psd.frequency_hz[k] >= band.lo_hz && psd.frequency_hz[k] < band.hi_hz)
        .collect();
    if idx.len() < 2 {
        return None;
    }
    let f = |k: usize| psd.frequency_hz[idx[k]];
    let p = |k: usize| psd.density[idx[k]];
    let power = (1..idx.len())
        .map(|k| (f(k) - f(k - 1)) * (p(k) + p(k - 1)) / 2.0)
        .sum();
    let mut peak = 0;
    for k in 1..idx.len() {
        if p(k) > p(peak) {
            peak = k;
        }
    }
    Some((power, f(peak)))
}

/// Fewest beats for any frequency-domain measure (a cubic spline needs four).
pub const MIN_BEATS: usize = 4;

/// The frequency-domain measures of `series`.
pub fn frequency_domain(series: &RrSeries, method: &Method) -> FrequencyDomain {
    let n = series.len();
    if n < MIN_BEATS.max(method.interpolation.degree() + 1) {
        return FrequencyDomain::all(NotComputed::TooFewBeats {
            have: n,
            need: MIN_BEATS,
        });
    }
    let duration_s = series.covered_s();
    let constant = series.rr_ms.iter().all(|&r| r == series.rr_ms[0]);
    let psd = if constant { None } else { psd(series, method) };
    let band = |band: Band, need_s: f64| -> Result<(f64, f64), NotComputed> {
        if duration_s < need_s {
            return Err(NotComputed::WindowTooShort {
                have_s: duration_s,
                need_s,
            });
        }
        if constant {
            // no variability: zero power, no peak
            return Ok((0.0, f64::NAN));
        }
        let psd = psd.as_ref().ok_or(NotComputed::Undefined)?;
        band_power(psd, band).ok_or(NotComputed::Undefined)
    };
    let minima = method.band_minima;
    let vlf = band(method.bands.vlf, minima.vlf_s);
    let lf = band(method.bands.lf, minima.lf_s);
    let hf = band(method.bands.hf, minima.hf_s);
    let power = |b: &Result<(f64, f64), NotComputed>| b.map(|(p, _)| p);
    let peak = |b: &Result<(f64, f64), NotComputed>| -> Metric {
        let (p, f) = (*b)?;
        if p > 0.0 && f.is_finite() {
            Ok(f)
        } else {
            Err(NotComputed::Undefined)
        }
    };
    let (lf_p, hf_p) = (power(&lf), power(&hf));
    let ratio = |num: f64, den: f64| {
        if den > 0.0 {
            Ok(num / den)
        } else {
            Err(NotComputed::Undefined)
        }
    };
    FrequencyDomain {
        vlf_power_ms2: power(&vlf),
        lf_power_ms2: lf_p,
        hf_power_ms2: hf_p,
        total_power_ms2: power(&vlf).and_then(|v| Ok(v + lf_p? + hf_p?)),
        lf_hf_ratio: lf_p.and_then(|l| ratio(l, hf_p?)),
        lf_nu: lf_p.and_then(|l| ratio(100.0 * l, l + hf_p?)),
        hf_nu: hf_p.and_then(|h| ratio(100.0 * h, lf_p? + h)),
        lf_peak_hz: peak(&lf),
        hf_peak_hz: peak(&hf),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Beats whose RR is `mean + amplitude · sin(2π f t)` [ms], for `duration_s`.
    fn modulated(f_hz: f64, amplitude_ms: f64, duration_s: f64) -> RrSeries {
        let mut t = 0.0;
        let mut rr = Vec::new();
        let mut time = Vec::new();
        while t < duration_s {
            let r = 900.0 + amplitude_ms * (2.0 * std::f64::consts::PI * f_hz * t).sin();
            t += r / 1000.0;
            rr.push(r);
            time.push(t);
        }
        RrSeries::from_beats(time, rr).unwrap()
    }

    #[test]
    fn a_sine_modulated_rr_puts_its_power_in_its_band() {
        for method in [Method::neurokit2(), Method::task_force()] {
            let hf = frequency_domain(&modulated(0.25, 40.0, 300.0), &method);
            let (lf_p, hf_p) = (hf.lf_power_ms2.unwrap(), hf.hf_power_ms2.unwrap());
            assert!(hf_p > 20.0 * lf_p, "{}: LF {lf_p} HF {hf_p}", method.name);
            // a sine of amplitude A carries A²/2
            assert!(
                (hf_p / 800.0 - 1.0).abs() < 0.15,
                "{}: HF {hf_p}",
                method.name
            );
            assert!((hf.hf_peak_hz.unwrap() - 0.25).abs() < 0.01);
            assert!(hf.hf_nu.unwrap() > 95.0);
            let lf = frequency_domain(&modulated(0.1, 40.0, 300.0), &method);
            assert!(lf.lf_hf_ratio.unwrap() > 20.0, "{}", method.name);
            assert!((lf.lf_peak_hz.unwrap() - 0.1).abs() < 0.01);
        }
    }

    #[test]
    fn constant_rr_has_zero_power_and_undefined_ratios_and_peaks() {
        let s = RrSeries::from_rr_ms(vec![1000.0; 300]).unwrap();
        let fd = frequency_domain(&s, &Method::neurokit2());
        assert_eq!(fd.lf_power_ms2, Ok(0.0));
        assert_eq!(fd.total_power_ms2, Ok(0.0));
        assert_eq!(fd.lf_hf_ratio, Err(NotComputed::Undefined));
        assert_eq!(fd.lf_nu, Err(NotComputed::Undefined));
        assert_eq!(fd.hf_peak_hz, Err(NotComputed::Undefined));
    }

    #[test]
    fn a_window_shorter_than_a_band_minimum_reports_it() {
        // 90 s: long enough for HF (60 s), not for LF (120 s)
        let fd = frequency_domain(&modulated(0.25, 40.0, 90.0), &Method::neurokit2());
        assert!(fd.hf_power_ms2.is_ok());
        assert!(matches!(
            fd.lf_power_ms2,
            Err(NotComputed::WindowTooShort { need_s, .. }) if need_s == 120.0
        ));
        assert!(fd.lf_hf_ratio.is_err() && fd.total_power_ms2.is_err());
        let few = RrSeries::from_rr_ms(vec![900.0, 950.0, 900.0]).unwrap();
        assert_eq!(
            frequency_domain(&few, &Method::neurokit2()).hf_power_ms2,
            Err(NotComputed::TooFewBeats { have: 3, need: 4 })
        );
    }

    #[test]
    fn the_neurokit2_grid_is_100_hz_and_its_segment_is_half_the_series() {
        let s = modulated(0.25, 40.0, 300.0);
        let m = Method::neurokit2();
        let resampled = resample(&s, &m).unwrap();
        let expected = ((s.duration_s() + 0.01) / 0.01).ceil() as usize;
        assert_eq!(resampled.len(), expected);
        let (cut, floor) = segments(30_000, 100.0, &m);
        assert_eq!(
            (cut.nperseg, cut.noverlap, cut.nfft),
            (15_000, 7_500, 30_000)
        );
        assert!((floor - 4.0 / 300.0).abs() < 1e-12);
    }
}
