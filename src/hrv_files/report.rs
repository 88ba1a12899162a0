//! The data of the PNG report ([`crate::plot::hrv_report_png`]) from a run: the tachogram of
//! every usable beat of the file, and for the kept window its PSD (from
//! [`crate::hrv::frequency::psd`], the spectrum the band powers were taken from), its
//! Poincaré pairs with SD1/SD2, and its DFA (from [`crate::hrv::nonlinear::dfa_curve`], the
//! fluctuations α1 and α2 are the slopes of).

use std::path::Path;

use crate::hrv::window::WindowConfig;
use crate::hrv::Method;
use crate::hrv::{frequency, nonlinear};
use crate::plot::{
    hrv_report_png, Band, Dfa, DfaFit, HrvReport, PlotError, Poincare, Spectrum, Tachogram,
};

use super::run::RunResult;
use super::FileBeat;

/// Writes the report of `result` (its kept window) to `path`.
pub fn write_report(
    path: &Path,
    title: &str,
    beats: &[FileBeat],
    window: &WindowConfig,
    result: &RunResult,
    method: &Method,
) -> Result<(), PlotError> {
    let usable = beats
        .iter()
        .filter(|b| b.time_s.is_finite() && (window.rr_min_s..=window.rr_max_s).contains(&b.rr_s));
    let (time_s, rr_ms): (Vec<f64>, Vec<f64>) = usable.map(|b| (b.time_s, b.rr_s * 1e3)).unzip();
    let kept = result.kept.as_ref();
    let corrected: Vec<usize> = kept
        .map(|k| {
            k.corrected_times_s
                .iter()
                .filter_map(|t| time_s.binary_search_by(|x| x.total_cmp(t)).ok())
                .collect()
        })
        .unwrap_or_default();
    let window_s = kept.map(|k| {
        let t = &k.raw.time_s;
        (
            t.first().copied().unwrap_or(0.0),
            t.last().copied().unwrap_or(0.0),
        )
    });
    let tachogram = Tachogram {
        time_s: &time_s,
        rr_ms: &rr_ms,
        corrected: &corrected,
        window_s,
    };
    let metrics = kept
        .and_then(|k| result.windows.get(k.index))
        .map(|w| &w.metrics);
    let psd = kept.and_then(|k| frequency::psd(&k.analysed, method));
    let power =
        |get: fn(&crate::hrv::HrvMetrics) -> crate::hrv::Metric| metrics.and_then(|m| get(m).ok());
    let bands = [
        ("VLF", method.bands.vlf, power(|m| m.vlf_power_ms2)),
        ("LF", method.bands.lf, power(|m| m.lf_power_ms2)),
        ("HF", method.bands.hf, power(|m| m.hf_power_ms2)),
    ]
    .map(|(name, b, power_ms2)| Band {
        name,
        lo_hz: b.lo_hz,
        hi_hz: b.hi_hz,
        power_ms2,
    });
    let note = method.summary();
    let spectrum = match (&psd, kept) {
        (Some(p), _) => Ok(Spectrum {
            freq_hz: &p.frequency_hz,
            power_ms2_per_hz: &p.density,
            bands: &bands,
            note: &note,
        }),
        (None, Some(_)) => Err("the window is too short for a PSD"),
        (None, None) => Err("no window was analysed"),
    };
    let poincare = match kept {
        Some(k) => Ok(Poincare {
            rr_ms: &k.analysed.rr_ms,
            sd1_ms: metrics.and_then(|m| m.sd1_ms.ok()),
            sd2_ms: metrics.and_then(|m| m.sd2_ms.ok()),
        }),
        None => Err("no window was analysed"),
    };
    // α1 and α2 over their own box sizes, drawn as one set of points with two fits.
    let curves: Vec<(&str, nonlinear::DfaCurve)> = kept
        .map(|k| {
            [("α1", method.dfa.alpha1), ("α2", method.dfa.alpha2)]
                .into_iter()
                .filter_map(|(name, which)| {
                    nonlinear::dfa_curve(&k.analysed.rr_ms, &method.dfa, which)
                        .ok()
                        .map(|c| (name, c))
                })
                .collect()
        })
        .unwrap_or_default();
    let mut points: Vec<(f64, f64)> = curves
        .iter()
        .flat_map(|(_, c)| {
            c.scales
                .iter()
                .map(|&s| s as f64)
                .zip(c.fluctuation_ms.iter().copied())
        })
        .collect();
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    points.dedup_by(|a, b| a.0 == b.0);
    let (dfa_scales, dfa_fluctuation): (Vec<f64>, Vec<f64>) = points.into_iter().unzip();
    let fits: Vec<DfaFit> = curves
        .iter()
        .map(|(name, c)| DfaFit {
            name,
            alpha: c.alpha,
            intercept: c.intercept_log10,
            scales: (
                c.scales.first().copied().unwrap_or(1) as f64,
                c.scales.last().copied().unwrap_or(1) as f64,
            ),
        })
        .collect();
    let dfa = match kept {
        _ if !fits.is_empty() => Ok(Dfa {
            scales: &dfa_scales,
            fluctuation: &dfa_fluctuation,
            fits: &fits,
        }),
        Some(_) => Err("the window is too short for DFA α1"),
        None => Err("no window was analysed"),
    };
    hrv_report_png(
        path,
        &HrvReport {
            title,
            tachogram,
            spectrum,
            poincare,
            dfa,
        },
    )
}
