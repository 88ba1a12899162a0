//! What the ECG tests share: the three regimes, a model run with its ECG written as a WFDB
//! record (in process, through the library's batch recorder), the model's beats in it, and the
//! reference scripts run in the tests' venv.
#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Stdio;

use serde_json::Value;
use sh_cardio::batch::ecg::{EcgRecorder, EcgSpec};
use sh_cardio::batch::run::{run_observed, RunOutput, RunSpec};
use sh_cardio::ecg::EcgConfig;
use sh_cardio::edf::writer::EdfIdentity;
use sh_cardio::edf::WrittenEdf;
use sh_cardio::model::{Beat, Params};

/// Kept after the paper's 500-s transient: 10 minutes.
pub const RECORD_S: f64 = 600.0;
pub const TRANSIENT_S: f64 = 500.0;
/// Arterial pressure's rate in the records (the frame rate), Hz.
pub const ABP_RATE_HZ: f64 = 125.0;

/// The three regimes of the issue: regular (the printed defaults), oscillating (θ_cNa = 3 s),
/// stochastic delays (ξ̂ = 1 s on both, per beat).
pub fn regimes() -> Vec<(&'static str, Params)> {
    let base = Params::default();
    vec![
        ("regular", base.clone()),
        (
            "oscillating",
            Params {
                theta_cna_s: 3.0,
                ..base.clone()
            },
        ),
        (
            "stochastic",
            Params {
                xi_cna_s: 1.0,
                xi_vna_s: 1.0,
                ..base
            },
        ),
    ]
}

/// A written record and the model's truth about it.
pub struct Case {
    pub regime: &'static str,
    pub rate_hz: f64,
    pub noise_mv: f64,
    /// `DIR/NAME` of the record.
    pub record: PathBuf,
    /// The EDF+ file beside it, if one was asked for, and what the writer said of it.
    pub edf: Option<(PathBuf, WrittenEdf)>,
    /// The ECG as CSV, beside it.
    pub csv: PathBuf,
    /// Beats with an annotation in the record (after the transient, before the ECG's end).
    pub beats: Vec<Beat>,
    /// Beats after the record's end (its last 0.5 s of model time): a QRS cut by the end of
    /// the record may still be seen by a detector.
    pub beats_after_end: Vec<Beat>,
    /// Model time of the record's sample 0, s.
    pub start_s: f64,
    /// The run's samples at the ABP rate (after the transient).
    pub run: RunOutput,
    /// ECG samples in the record.
    pub ecg_samples: u64,
}

impl Case {
    /// ECG samples in the record.
    pub fn record_samples(&self) -> u64 {
        self.ecg_samples
    }

    /// The beat's R peak as a sample number of the record.
    pub fn r_sample(&self, beat: &Beat) -> i64 {
        (beat.t_s * self.rate_hz).round() as i64 - (self.start_s * self.rate_hz).round() as i64
    }
}

/// Runs `params` for the transient and [`RECORD_S`], writing `dir/NAME.{hea,dat,atr,csv}`.
pub fn make_case(
    dir: &Path,
    regime: &'static str,
    params: &Params,
    rate_hz: f64,
    noise_mv: f64,
) -> Case {
    make_case_with(dir, regime, params, rate_hz, noise_mv, false)
}

/// [`make_case`], and `dir/NAME.edf` as well if `edf`.
pub fn make_case_with(
    dir: &Path,
    regime: &'static str,
    params: &Params,
    rate_hz: f64,
    noise_mv: f64,
    edf: bool,
) -> Case {
    let name = format!("{regime}_{}hz_{}uv", rate_hz, (noise_mv * 1000.0).round());
    let record_path = dir.join(&name);
    let csv = dir.join(format!("{name}.csv"));
    let edf = edf.then(|| dir.join(format!("{name}.edf")));
    let run = RunSpec {
        params: params.clone(),
        seed: 1,
        duration_s: TRANSIENT_S + RECORD_S,
        transient_s: TRANSIENT_S,
        sample_rate_hz: Some(ABP_RATE_HZ),
    };
    let spec = EcgSpec {
        config: EcgConfig {
            sample_rate_hz: rate_hz,
            noise_mv,
            ..EcgConfig::default()
        },
        seed: 1,
        csv: Some(csv.clone()),
        wfdb: Some(record_path.clone()),
        edf: edf.clone(),
        abp_rate_hz: ABP_RATE_HZ,
        comments: vec![format!("test case {name}")],
        edf_identity: EdfIdentity {
            patient: format!("test case {name}"),
            equipment: "sh_cardio_tests".to_string(),
            transducers: vec!["synthetic ECG".to_string(), "model ABP".to_string()],
        },
    };
    let mut recorder = EcgRecorder::new(&spec, &run).unwrap();
    let out = run_observed(&run, &mut |_| {}, &mut |sim, beat| {
        recorder.observe(sim, beat)
    })
    .unwrap();
    let report = recorder.finish().unwrap();
    let end_s = report.last_sample_s;
    let record = report.record.as_ref().unwrap();
    let ecg_samples = record.frames * (rate_hz / ABP_RATE_HZ).round() as u64;
    let beats: Vec<Beat> = out
        .beats
        .iter()
        .filter(|b| b.t_s <= end_s + 0.5 / rate_hz)
        .copied()
        .collect();
    assert_eq!(record.annotations, beats.len() as u64);
    let beats_after_end = out.beats[beats.len()..].to_vec();
    Case {
        regime,
        rate_hz,
        noise_mv,
        record: record_path,
        edf: edf.map(|path| (path, report.edf.clone().unwrap())),
        csv,
        beats,
        beats_after_end,
        start_s: TRANSIENT_S,
        run: out,
        ecg_samples,
    }
}

/// Runs `script` (under the repository) in the tests' venv with `request` on stdin; its JSON.
pub fn python(script: &str, request: &Value) -> Vec<Value> {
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
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Median (NaN for none).
pub fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => (v[n / 2 - 1] + v[n / 2]) / 2.0,
    }
}
