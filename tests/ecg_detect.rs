//! The ECG against tools this project did not write (tests/interop/ecg_detect.py, one Python
//! run for every case): NeuroKit2 0.3.0's `ecg_clean` + `ecg_peaks` (four of its detectors) and
//! wfdb's XQRS find the model's beats in 10-minute records at 250 and 500 Hz in the three
//! regimes, noise off and with white noise at a stated SNR; NeuroKit2's SDNN and RMSSD of the
//! detected peaks equal the model's; NeuroKit2's `ecg_delineate` finds P, QRS and T with PR,
//! QRS and QT in physiological ranges and a QTc that stays put when the rate changes.
//!
//! The validation table in docs/ECG.md is what this prints
//! (`cargo test --release --test ecg_detect -- --nocapture`).

#[path = "ecg_support/mod.rs"]
mod ecg_support;
#[path = "sandbox/mod.rs"]
mod sandbox;

use std::sync::OnceLock;

use ecg_support::{make_case, median, python, regimes, Case};
use serde_json::{json, Value};

/// Detectors held to the criteria in every case: every beat found, none extra, and
/// timing error median ≤ 1 sample, max ≤ 2 samples noise off (≤ [`NOISY_MAX_ERROR_SAMPLES`]
/// with noise).
const EXACT_DETECTORS: [&str; 2] = ["neurokit", "xqrs"];
/// Held to the same criteria with the noise off only: with 13 dB of white noise at 250 Hz it
/// misses beats of the oscillating and stochastic regimes (docs/ECG.md has the counts).
const EXACT_NOISE_OFF_DETECTORS: [&str; 1] = ["martinez2004"];
/// Reported, not held: `rodrigues2021` times every beat exactly but adds 2-4 beats per record;
/// `pantompkins1985` misses and adds beats and its timing scatters by up to 35 samples.
const REPORTED_DETECTORS: [&str; 2] = ["rodrigues2021", "pantompkins1985"];
/// White measurement noise of the noisy cases, mV (the SNR is printed with the table).
const NOISE_MV: f64 = 0.05;
/// With noise, the timing error stays within this many samples.
const NOISY_MAX_ERROR_SAMPLES: f64 = 4.0;
/// A detection further than this from every beat is extra, s (a third of the shortest RR).
const MATCH_WINDOW_S: f64 = 0.15;
/// The record ends 0.5 s before the run (the stream's latency), often inside the next beat's
/// P wave or QRS: what a detector finds there has no R peak in the record to match.
const CUT_END_S: f64 = 0.25;
/// SDNN and RMSSD of the detected peaks against the model's RR intervals, relative.
const HRV_REL: f64 = 0.01;
/// Delineation of the first stretch of each 500-Hz noise-free record, s.
const DELINEATE_S: f64 = 300.0;
/// Physiological ranges the medians must fall in, ms (adult normal values: PR 120-200, QRS up
/// to 120; QT for heart rates 55-100 bpm).
const PR_RANGE_MS: (f64, f64) = (120.0, 200.0);
const QRS_RANGE_MS: (f64, f64) = (70.0, 120.0);
const QT_RANGE_MS: (f64, f64) = (320.0, 460.0);
/// The median Fridericia QTc of every regime in this band, ms, and within this spread of each
/// other.
const QTC_BAND_MS: (f64, f64) = (390.0, 450.0);
const QTC_SPREAD_MS: f64 = 15.0;
/// Share of beats on which P, QRS and T must all be found.
const DELINEATED_SHARE: f64 = 0.95;

struct Detection {
    beats: usize,
    missed: usize,
    extra: usize,
    at_cut_end: usize,
    /// Detected − true sample, of every matched beat.
    errors: Vec<f64>,
}

/// Matches detections to the model's beats (nearest within [`MATCH_WINDOW_S`], one each). An
/// unmatched detection in the last [`CUT_END_S`] of the record, before a model beat whose R
/// peak the record no longer holds (its P wave or QRS cut by the record's end), is counted as
/// `at_cut_end`, not as extra.
fn detection(case: &Case, peaks: &[i64]) -> Detection {
    let window = (MATCH_WINDOW_S * case.rate_hz) as i64;
    let truth: Vec<i64> = case.beats.iter().map(|b| case.r_sample(b)).collect();
    let cut_from = case
        .beats
        .last()
        .map_or(0, |b| case.r_sample(b) + window)
        .max((case.record_samples() as f64 - CUT_END_S * case.rate_hz) as i64);
    let cut_next = !case.beats_after_end.is_empty();
    let mut used = vec![false; peaks.len()];
    let mut errors = Vec::new();
    let mut missed = 0;
    for &t in &truth {
        let best = peaks
            .iter()
            .enumerate()
            .filter(|(i, &p)| !used[*i] && (p - t).abs() <= window)
            .min_by_key(|(_, &p)| (p - t).abs());
        match best {
            Some((i, &p)) => {
                used[i] = true;
                errors.push((p - t) as f64);
            }
            None => missed += 1,
        }
    }
    let unmatched: Vec<i64> = peaks
        .iter()
        .zip(&used)
        .filter(|(_, used)| !**used)
        .map(|(p, _)| *p)
        .collect();
    let at_cut_end = unmatched
        .iter()
        .filter(|&&p| cut_next && p >= cut_from)
        .count();
    Detection {
        beats: truth.len(),
        missed,
        extra: unmatched.len() - at_cut_end,
        at_cut_end,
        errors,
    }
}

struct Run {
    cases: Vec<Case>,
    results: Vec<Value>,
    _dir: tempfile::TempDir,
}

fn run() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    RUN.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let mut cases = Vec::new();
        for (regime, params) in regimes() {
            for rate in [250.0, 500.0] {
                for noise in [0.0, NOISE_MV] {
                    cases.push(make_case(dir.path(), regime, &params, rate, noise));
                }
            }
        }
        let request: Vec<Value> = cases
            .iter()
            .map(|c| {
                let delineate = c.rate_hz == 500.0 && c.noise_mv == 0.0;
                json!({
                    "record": c.record.display().to_string(),
                    "delineate_s": if delineate { Some(DELINEATE_S) } else { None },
                    "edge_s": MATCH_WINDOW_S,
                })
            })
            .collect();
        let results = python("tests/interop/ecg_detect.py", &json!({ "cases": request }));
        assert_eq!(results.len(), cases.len());
        let run = Run {
            cases,
            results,
            _dir: dir,
        };
        print_table(&run);
        run
    })
}

fn peaks(result: &Value, detector: &str) -> Vec<i64> {
    serde_json::from_value(result["peaks"][detector].clone()).unwrap()
}

fn abs_median_max(errors: &[f64]) -> (f64, f64) {
    let abs: Vec<f64> = errors.iter().map(|e| e.abs()).collect();
    (median(&abs), abs.iter().copied().fold(0.0, f64::max))
}

/// Signal-to-noise ratio of white noise `noise_mv` on `clean`'s ECG, dB.
fn snr_db(clean: &Case, noise_mv: f64) -> f64 {
    let values: Vec<f64> = std::fs::read_to_string(&clean.csv)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    let mean = values.iter().sum::<f64>() / values.len() as f64;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / values.len() as f64;
    10.0 * (var / (noise_mv * noise_mv)).log10()
}

fn print_table(run: &Run) {
    println!("| detector | regime | rate | noise (SNR) | beats | found | missed | extra | at the cut end | |error| median / max (samples) | median offset (samples) |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    let all = EXACT_DETECTORS
        .iter()
        .chain(&EXACT_NOISE_OFF_DETECTORS)
        .chain(&REPORTED_DETECTORS);
    for detector in all {
        for (i, (case, result)) in run.cases.iter().zip(&run.results).enumerate() {
            let d = detection(case, &peaks(result, detector));
            let (med, max) = abs_median_max(&d.errors);
            let noise = if case.noise_mv == 0.0 {
                "off".to_string()
            } else {
                format!(
                    "{} mV ({:.1} dB)",
                    case.noise_mv,
                    snr_db(&run.cases[i - 1], case.noise_mv)
                )
            };
            println!(
                "| {detector} | {} | {} Hz | {noise} | {} | {} | {} | {} | {} | {med} / {max} | {} |",
                case.regime,
                case.rate_hz,
                d.beats,
                d.beats - d.missed,
                d.missed,
                d.extra,
                d.at_cut_end,
                median(&d.errors)
            );
        }
    }
}

#[test]
fn every_model_beat_is_found_once_within_a_sample_or_two() {
    let run = run();
    for detector in EXACT_DETECTORS.iter().chain(&EXACT_NOISE_OFF_DETECTORS) {
        for (case, result) in run.cases.iter().zip(&run.results) {
            if EXACT_NOISE_OFF_DETECTORS.contains(detector) && case.noise_mv > 0.0 {
                continue;
            }
            let what = format!(
                "{detector}, {} at {} Hz, noise {} mV",
                case.regime, case.rate_hz, case.noise_mv
            );
            let d = detection(case, &peaks(result, detector));
            assert!(d.beats > 500, "{what}: {} beats", d.beats);
            assert_eq!((d.missed, d.extra), (0, 0), "{what}: missed, extra");
            let (med, max) = abs_median_max(&d.errors);
            let max_allowed = if case.noise_mv == 0.0 {
                2.0
            } else {
                NOISY_MAX_ERROR_SAMPLES
            };
            assert!(
                med <= 1.0 && max <= max_allowed,
                "{what}: median {med}, max {max}"
            );
        }
    }
}

/// SDNN (ddof 1) and RMSSD of consecutive intervals, ms, as NeuroKit2 defines them.
fn sdnn_rmssd_ms(rr_ms: &[f64]) -> (f64, f64) {
    let n = rr_ms.len() as f64;
    let mean = rr_ms.iter().sum::<f64>() / n;
    let sdnn = (rr_ms.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let diffs: Vec<f64> = rr_ms.windows(2).map(|w| w[1] - w[0]).collect();
    let rmssd = (diffs.iter().map(|d| d * d).sum::<f64>() / diffs.len() as f64).sqrt();
    (sdnn, rmssd)
}

#[test]
fn hrv_of_the_detected_peaks_is_the_hrv_of_the_models_beats() {
    let run = run();
    for (case, result) in run.cases.iter().zip(&run.results) {
        if case.rate_hz != 500.0 || case.noise_mv != 0.0 {
            continue;
        }
        let rr_ms: Vec<f64> = case
            .beats
            .windows(2)
            .map(|w| (w[1].t_s - w[0].t_s) * 1000.0)
            .collect();
        let (sdnn, rmssd) = sdnn_rmssd_ms(&rr_ms);
        let nk_sdnn = result["hrv"]["sdnn_ms"].as_f64().unwrap();
        let nk_rmssd = result["hrv"]["rmssd_ms"].as_f64().unwrap();
        println!(
            "HRV {}: SDNN model {sdnn:.3} ms, NeuroKit2 {nk_sdnn:.3} ms; RMSSD model {rmssd:.3} ms, NeuroKit2 {nk_rmssd:.3} ms",
            case.regime
        );
        if case.regime == "regular" {
            // RR constant to a fraction of a millisecond: NeuroKit2 sees the detector's 2-ms
            // grid (±1 sample on each peak)
            let sample_ms = 1000.0 / case.rate_hz;
            assert!(
                nk_sdnn < sample_ms && nk_rmssd < 2.0 * sample_ms,
                "{nk_sdnn} {nk_rmssd}"
            );
            continue;
        }
        for (name, ours, theirs) in [("SDNN", sdnn, nk_sdnn), ("RMSSD", rmssd, nk_rmssd)] {
            let rel = (theirs - ours).abs() / ours;
            assert!(
                rel <= HRV_REL,
                "{} {name}: model {ours}, NeuroKit2 {theirs}",
                case.regime
            );
        }
    }
}

/// One interval per delineated beat, ms, where both ends were found.
fn interval_ms(waves: &Value, from: &str, to: &str, fs: f64) -> Vec<Option<f64>> {
    let a = waves[from].as_array().unwrap();
    let b = waves[to].as_array().unwrap();
    a.iter()
        .zip(b)
        .map(|(x, y)| match (x.as_f64(), y.as_f64()) {
            (Some(x), Some(y)) => Some((y - x) / fs * 1000.0),
            _ => None,
        })
        .collect()
}

#[test]
fn delineation_finds_p_qrs_and_t_with_physiological_intervals_and_a_steady_qtc() {
    let run = run();
    let mut qtc_medians = Vec::new();
    for (case, result) in run.cases.iter().zip(&run.results) {
        let Some(waves) = result.get("waves").filter(|w| !w.is_null()) else {
            continue;
        };
        let fs = case.rate_hz;
        let pr = interval_ms(waves, "ECG_P_Onsets", "ECG_R_Onsets", fs);
        let qrs = interval_ms(waves, "ECG_R_Onsets", "ECG_R_Offsets", fs);
        let qt = interval_ms(waves, "ECG_R_Onsets", "ECG_T_Offsets", fs);
        let rpeaks: Vec<i64> = serde_json::from_value(waves["ECG_R_Peaks"].clone()).unwrap();
        let found = (0..rpeaks.len())
            .filter(|&i| pr[i].is_some() && qrs[i].is_some() && qt[i].is_some())
            .count();
        let share = found as f64 / rpeaks.len() as f64;
        // QTc with the RR interval that ends at the beat (the model's, nearest beat)
        let mut qtc_f = Vec::new();
        let mut qtc_b = Vec::new();
        for (i, &r) in rpeaks.iter().enumerate() {
            let beat = case
                .beats
                .iter()
                .min_by_key(|b| (case.r_sample(b) - r).abs());
            if let (Some(qt), Some(beat)) = (qt[i], beat) {
                qtc_f.push(qt / beat.rr_interval_s.cbrt());
                qtc_b.push(qt / beat.rr_interval_s.sqrt());
            }
        }
        let med = |v: &[Option<f64>]| median(&v.iter().flatten().copied().collect::<Vec<_>>());
        let (pr, qrs, qt) = (med(&pr), med(&qrs), med(&qt));
        let (qf, qb) = (median(&qtc_f), median(&qtc_b));
        println!(
            "delineation {}: {found}/{} beats with P, QRS, T; PR {pr} ms, QRS {qrs} ms, QT {qt} ms, QTc Fridericia {qf:.1} ms, Bazett {qb:.1} ms",
            case.regime,
            rpeaks.len()
        );
        assert!(share >= DELINEATED_SHARE, "{}: {share}", case.regime);
        for (name, value, (lo, hi)) in [
            ("PR", pr, PR_RANGE_MS),
            ("QRS", qrs, QRS_RANGE_MS),
            ("QT", qt, QT_RANGE_MS),
            ("QTc", qf, QTC_BAND_MS),
        ] {
            assert!(
                (lo..=hi).contains(&value),
                "{} {name} {value} ms",
                case.regime
            );
        }
        qtc_medians.push(qf);
    }
    assert_eq!(qtc_medians.len(), 3);
    let spread = qtc_medians.iter().copied().fold(f64::MIN, f64::max)
        - qtc_medians.iter().copied().fold(f64::MAX, f64::min);
    assert!(spread <= QTC_SPREAD_MS, "QTc medians {qtc_medians:?}");
}
