//! The RR windows the HRV reference tests (tests/hrv_neurokit.rs, tests/hrv_pyhrv.rs) compare
//! on: consecutive 300-s windows of every committed NSR subject (data/nsr2db) and of model
//! output in its regular, oscillating and stochastic regimes. Both tests take the same windows,
//! so their tables in docs/HRV.md are over the same data.
#![allow(dead_code)]

use std::path::Path;

use sh_cardio::batch::run::{run, RunSpec};
use sh_cardio::hrv::RrSeries;
use sh_cardio::model::{Params, Preset};

/// Window length [s] (the Task Force short-term length, the node's default).
pub const WINDOW_S: f64 = 300.0;
/// Windows taken from each NSR subject and each model regime (runtime stays modest).
pub const WINDOWS_PER_SERIES: usize = 3;
/// NSR intervals kept, as src/batch/histogram's reader keeps them [s].
pub const NSR_RR_RANGE_S: std::ops::RangeInclusive<f64> = 0.3..=2.0;
/// The model's transient before beats are used [s].
pub const TRANSIENT_S: f64 = 500.0;
/// NSR subjects committed under data/nsr2db.
pub const NSR_SUBJECTS: usize = 5;
/// Model regimes the windows come from.
pub const MODEL_REGIMES: usize = 3;

/// One analysed window.
pub struct Window {
    /// The data set it comes from (`nsr001`, `model stochastic`, …).
    pub set: String,
    /// Its beats.
    pub series: RrSeries,
}

/// An NSR file as beats: onsets accumulate every interval (dropped ones too, so a dropped beat
/// leaves a gap), intervals outside [`NSR_RR_RANGE_S`] are dropped.
pub fn nsr_beats(path: &Path) -> RrSeries {
    let text = std::fs::read_to_string(path).unwrap();
    let mut values = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| l.parse::<f64>().unwrap());
    let mut t_s = values.next().unwrap();
    let (mut time_s, mut rr_ms) = (Vec::new(), Vec::new());
    for rr_s in values {
        t_s += rr_s;
        if NSR_RR_RANGE_S.contains(&rr_s) {
            time_s.push(t_s);
            rr_ms.push(rr_s * 1000.0);
        }
    }
    RrSeries::from_beats(time_s, rr_ms).unwrap()
}

/// Model beats after the transient, enough for [`WINDOWS_PER_SERIES`] windows.
pub fn model_beats(params: Params, seed: u64) -> RrSeries {
    let spec = RunSpec {
        params,
        seed,
        duration_s: TRANSIENT_S + WINDOW_S * WINDOWS_PER_SERIES as f64 + 10.0,
        transient_s: TRANSIENT_S,
        sample_rate_hz: None,
    };
    let out = run(&spec, &mut |_| {}).unwrap();
    RrSeries::from_beats(
        out.beats.iter().map(|b| b.t_s).collect(),
        out.beats.iter().map(|b| b.rr_interval_s * 1000.0).collect(),
    )
    .unwrap()
}

/// Consecutive [`WINDOW_S`] windows `[t₀ + k·W, t₀ + (k+1)·W)`.
pub fn windows(set: &str, beats: &RrSeries) -> Vec<Window> {
    let t0 = beats.time_s[0];
    (0..WINDOWS_PER_SERIES)
        .map(|k| {
            let (lo, hi) = (t0 + k as f64 * WINDOW_S, t0 + (k + 1) as f64 * WINDOW_S);
            let keep: Vec<usize> = (0..beats.len())
                .filter(|&i| beats.time_s[i] >= lo && beats.time_s[i] < hi)
                .collect();
            Window {
                set: set.to_string(),
                series: RrSeries::from_beats(
                    keep.iter().map(|&i| beats.time_s[i]).collect(),
                    keep.iter().map(|&i| beats.rr_ms[i]).collect(),
                )
                .unwrap(),
            }
        })
        .collect()
}

/// Every window: [`WINDOWS_PER_SERIES`] of each NSR subject, then of each model regime.
pub fn all_windows() -> Vec<Window> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/nsr2db");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "txt"))
        .collect();
    files.sort();
    assert!(files.len() >= NSR_SUBJECTS, "NSR subjects: {files:?}");
    let mut out = Vec::new();
    for f in &files {
        let name = f.file_name().unwrap().to_string_lossy();
        out.extend(windows(&name[..6], &nsr_beats(f)));
    }
    let regimes = [
        ("model regular", Params::preset(Preset::Printed)),
        (
            "model oscillating",
            Params {
                theta_cna_s: 3.0,
                ..Params::default()
            },
        ),
        (
            "model stochastic",
            Params {
                xi_cna_s: 1.0,
                xi_vna_s: 1.0,
                ..Params::default()
            },
        ),
    ];
    for (set, params) in regimes {
        out.extend(windows(set, &model_beats(params, 1)));
    }
    out
}
