//! What the HRV reference tests share: a metric by its `HrvMetrics` name, a reference script
//! run on every window in the tests' venv, and the statistics their tables print.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::io::Write;
use std::process::Stdio;

use serde_json::{json, Value};
use sh_cardio::hrv::{HrvMetrics, Metric};

use crate::windows::Window;

/// Below this a value is zero for the comparison (relative differences of two roundings of
/// zero mean nothing): regular-regime RR varies by less than a microsecond.
pub const ABS_FLOOR: f64 = 1e-9;

/// Every metric of the panel, by name (the one table the CSV, the message and the docs use).
pub fn metrics() -> impl Iterator<Item = &'static str> {
    sh_cardio::hrv::metrics::FIELDS.iter().map(|f| f.name)
}

/// The metric called `name` (an `HrvMetrics` field name).
pub fn metric(m: &HrvMetrics, name: &str) -> Metric {
    match name {
        "mean_rr_ms" => m.mean_rr_ms,
        "sdnn_ms" => m.sdnn_ms,
        "rmssd_ms" => m.rmssd_ms,
        "sdsd_ms" => m.sdsd_ms,
        "pnn50_percent" => m.pnn50_percent,
        "pnn20_percent" => m.pnn20_percent,
        "mean_hr_bpm" => m.mean_hr_bpm,
        "sd_hr_bpm" => m.sd_hr_bpm,
        "vlf_power_ms2" => m.vlf_power_ms2,
        "lf_power_ms2" => m.lf_power_ms2,
        "hf_power_ms2" => m.hf_power_ms2,
        "total_power_ms2" => m.total_power_ms2,
        "lf_hf_ratio" => m.lf_hf_ratio,
        "lf_nu" => m.lf_nu,
        "hf_nu" => m.hf_nu,
        "lf_peak_hz" => m.lf_peak_hz,
        "hf_peak_hz" => m.hf_peak_hz,
        "sd1_ms" => m.sd1_ms,
        "sd2_ms" => m.sd2_ms,
        "sd1_sd2_ratio" => m.sd1_sd2_ratio,
        "dfa_alpha1" => m.dfa_alpha1,
        "dfa_alpha2" => m.dfa_alpha2,
        "sample_entropy" => m.sample_entropy,
        other => panic!("no metric {other}"),
    }
}

/// One reference window's values by name (`None`: the tool gave NaN or ±inf).
pub type Reference = BTreeMap<String, Option<f64>>;

/// Runs `script` (a path under the repository) in the tests' venv on every window, one run:
/// `{"windows": [{"rri_ms": […], "time_s": […]}, …]}` on stdin, a JSON list of objects back.
pub fn reference(script: &str, windows: &[Window]) -> Vec<Reference> {
    let request = json!({
        "windows": windows.iter().map(|w| json!({
            "rri_ms": w.series.rr_ms, "time_s": w.series.time_s
        })).collect::<Vec<_>>()
    });
    let mut child = crate::sandbox::python_env()
        .command()
        .arg(crate::sandbox::repo().join(script))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(request.to_string().as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{script} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let values: Vec<BTreeMap<String, Value>> = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        values.len(),
        windows.len(),
        "{script}: one object per window"
    );
    values
        .into_iter()
        .map(|w| w.into_iter().map(|(k, v)| (k, v.as_f64())).collect())
        .collect()
}

/// |ours − theirs| / |theirs|, 0 when both are below [`ABS_FLOOR`].
pub fn relative(ours: f64, theirs: f64) -> f64 {
    if ours.abs() < ABS_FLOOR && theirs.abs() < ABS_FLOOR {
        0.0
    } else {
        (ours - theirs).abs() / theirs.abs().max(ABS_FLOOR)
    }
}

/// Median (NaN for none).
pub fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        f64::NAN
    } else if v.len() % 2 == 1 {
        v[v.len() / 2]
    } else {
        (v[v.len() / 2 - 1] + v[v.len() / 2]) / 2.0
    }
}

/// Largest value (0 for none).
pub fn max(values: &[f64]) -> f64 {
    values.iter().copied().fold(0.0, f64::max)
}
