//! HRV through the waveform, live: the project's own `hrv` node fed beats detected in the
//! ECG agrees with the HRV of the model's own RR intervals.
//!
//! For each regime (oscillating θ_cNa = 3 s, stochastic ξ̂ = 1 s; regular reported only), 10
//! minutes of 500-Hz noise-free ECG after the 500-s transient are written as a WFDB record by
//! the batch recorder (`simulate --wfdb`'s code); NeuroKit2 0.3.0 finds the R peaks
//! (`ecg_clean` + `ecg_peaks`, its default detector, `tests/interop/ecg_detect.py`); a Cyclone
//! DDS peer (`tests/interop/ecg_hrv_peer.py`) publishes one `heartbeat` per detected peak
//! (onset = the peak's time, RR = the time since the previous peak) to `sh_cardio hrv`, and
//! records its `hrv` output. Each update's window is mapped back to the model beats the
//! detected peaks are, and the node's SDNN and RMSSD are compared with those of the model's
//! RR intervals of the same beats: within 1 % on every full (5-minute) window.
//! `cargo test --release --test ecg_hrv_node -- --nocapture` prints the figures docs/ECG.md
//! quotes.
//!
//! Every DDS process runs in the test binary's private network namespace, each regime on its
//! own domain (81-83). The waits are for counts with generous deadlines; nothing is timed.

#[path = "ecg_support/mod.rs"]
mod ecg_support;
#[path = "node_support/process.rs"]
mod process;
#[path = "sandbox/mod.rs"]
mod sandbox;

use std::io::Write;
use std::process::Stdio;
use std::time::Duration;

use ecg_support::{make_case, python, regimes, Case};
use serde_json::{json, Value};
use sh_cardio::hrv::schedule::UpdateSchedule;
use sh_cardio::model::Beat;

/// The ECG's rate, Hz.
const RATE_HZ: f64 = 500.0;
/// The hrv node's defaults: a 300-s window updated every 5 s of the source's time.
const WINDOW_S: f64 = 300.0;
const UPDATE_PERIOD_S: f64 = 5.0;
/// A window counts as full (the standard 5-minute short-term HRV) from this coverage, s: the
/// beats' onsets span the window less at most one RR.
const FULL_WINDOW_S: f64 = WINDOW_S - 2.0;
/// SDNN and RMSSD of the node against the model's, relative, on full windows.
const HRV_REL: f64 = 0.01;
/// The node's values against the same measures of the intervals it was sent, relative: the
/// transport and the window changed nothing.
const SENT_REL: f64 = 1e-9;
/// A detection further than this from every model beat is extra, s.
const MATCH_WINDOW_S: f64 = 0.15;
/// Detections in the record's last stretch are not sent: a QRS cut by the record's end (0.5 s
/// before the run) can show a peak that is not its R, s.
const CUT_END_S: f64 = 0.25;
/// Longest the peer listens for the updates, s (it ends as soon as they are in).
const LISTEN_AT_MOST_S: &str = "600";
/// The hrv node stops by itself after this long, whatever happens to the test.
const NODE_DURATION_S: &str = "1800";

/// One detected peak: the beat sent, and the model beat it is.
struct Sent {
    index: u64,
    time_s: f64,
    rr_s: f64,
    stamp_ns: i64,
    model: Beat,
}

/// SDNN (n − 1) and RMSSD, ms, of consecutive intervals (the definitions of NeuroKit2 and the
/// Task Force; the node validates its own against NeuroKit2 in tests/hrv_neurokit.rs).
fn sdnn_rmssd_ms(rr_ms: &[f64]) -> (f64, f64) {
    let n = rr_ms.len() as f64;
    let mean = rr_ms.iter().sum::<f64>() / n;
    let sdnn = (rr_ms.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let diffs: Vec<f64> = rr_ms.windows(2).map(|w| w[1] - w[0]).collect();
    let rmssd = (diffs.iter().map(|d| d * d).sum::<f64>() / diffs.len() as f64).sqrt();
    (sdnn, rmssd)
}

/// NeuroKit2's peaks (sample numbers of the record) of each case.
fn detect(cases: &[Case]) -> Vec<Vec<i64>> {
    let request: Vec<Value> = cases
        .iter()
        .map(|c| {
            json!({
                "record": c.record.display().to_string(),
                "delineate_s": null,
                "edge_s": CUT_END_S,
                "detectors": ["neurokit"],
            })
        })
        .collect();
    let results = python("tests/interop/ecg_detect.py", &json!({ "cases": request }));
    results
        .iter()
        .map(|r| serde_json::from_value(r["peaks"]["neurokit"].clone()).unwrap())
        .collect()
}

/// The detected peaks as heartbeats, each matched to its model beat: every peak before the
/// record's cut end is one model beat (nearest, within [`MATCH_WINDOW_S`]), consecutive, none
/// twice. The first peak only starts the intervals.
fn beats_to_send(case: &Case, peaks: &[i64], origin_ns: i64) -> Vec<Sent> {
    let last = case.record_samples() as f64 - CUT_END_S * RATE_HZ;
    let window = (MATCH_WINDOW_S * RATE_HZ) as i64;
    let kept: Vec<i64> = peaks
        .iter()
        .copied()
        .filter(|&p| (p as f64) < last)
        .collect();
    let matched: Vec<Beat> = kept
        .iter()
        .map(|&p| {
            *case
                .beats
                .iter()
                .filter(|b| (case.r_sample(b) - p).abs() <= window)
                .min_by_key(|b| (case.r_sample(b) - p).abs())
                .unwrap_or_else(|| panic!("{}: peak {p} is no model beat", case.regime))
        })
        .collect();
    for pair in matched.windows(2) {
        assert_eq!(
            pair[1].index,
            pair[0].index + 1,
            "{}: a beat missed or found twice",
            case.regime
        );
    }
    assert!(
        matched.len() + 2 >= case.beats.len(),
        "{}: {} of {} beats detected",
        case.regime,
        matched.len(),
        case.beats.len()
    );
    let time_s = |p: i64| case.start_s + p as f64 / RATE_HZ;
    kept.windows(2)
        .zip(&matched[1..])
        .enumerate()
        .map(|(k, (pair, model))| {
            let t = time_s(pair[1]);
            Sent {
                index: k as u64 + 1,
                time_s: t,
                rr_s: (pair[1] - pair[0]) as f64 / RATE_HZ,
                stamp_ns: origin_ns + (t * 1e9).round() as i64,
                model: *model,
            }
        })
        .collect()
}

/// How many updates the node's schedule makes of these beats (its own `UpdateSchedule`).
fn expected_updates(sent: &[Sent]) -> usize {
    let mut schedule = UpdateSchedule::new(UPDATE_PERIOD_S);
    sent.iter()
        .filter(|b| schedule.on_beat(b.time_s, false).is_some())
        .count()
}

/// Runs the hrv node on `domain` and the peer that sends `sent`; the node's `hrv` messages.
fn run_node(domain: u16, sent: &[Sent], updates: usize) -> (Vec<Value>, i64) {
    let mut hrv = process::spawn_sh_cardio(domain, "hrv", &["--duration-s", NODE_DURATION_S]);
    let beats: Vec<Value> = sent
        .iter()
        .map(|b| json!([b.index, b.time_s, b.rr_s]))
        .collect();
    let mut peer = process::peer_on_domain(
        std::process::Command::new(process::python())
            .arg(sandbox::repo().join("tests/interop/ecg_hrv_peer.py"))
            .arg(domain.to_string())
            .arg(LISTEN_AT_MOST_S)
            .arg(updates.to_string()),
        domain,
    )
    .stdin(Stdio::piped())
    .spawn()
    .expect("start the ECG hrv peer");
    let mut stdin = peer.stdin.take().unwrap();
    stdin
        .write_all(json!({ "beats": beats }).to_string().as_bytes())
        .unwrap();
    drop(stdin);
    let waiter = std::thread::spawn(move || peer.wait_with_output());
    let deadline = std::time::Instant::now() + Duration::from_secs(900);
    while !waiter.is_finished() {
        assert!(
            std::time::Instant::now() < deadline,
            "the peer did not finish"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = waiter.join().unwrap().unwrap();
    process::signal(&hrv, "TERM");
    let status = process::wait_with_timeout(&mut hrv, Duration::from_secs(60), "the hrv node");
    let hrv_log = process::stderr_of(&mut hrv);
    assert!(status.success(), "hrv node: {hrv_log}");
    assert!(
        out.status.success(),
        "peer: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let result: Value = serde_json::from_slice(&out.stdout).unwrap();
    let messages = result["hrv"].as_array().unwrap().clone();
    assert_eq!(
        messages.len(),
        updates,
        "one update per grid point of the beats\n{hrv_log}"
    );
    (messages, result["origin_ns"].as_i64().unwrap())
}

/// Relative difference.
fn rel(ours: f64, reference: f64) -> f64 {
    (ours - reference).abs() / reference.abs()
}

/// Largest relative differences of one regime's windows: (full windows: SDNN, RMSSD), all
/// windows of ≥ 3 beats likewise, and the last full window's values.
struct Agreement {
    full_windows: usize,
    full: (f64, f64),
    all: (f64, f64),
    last: [f64; 4],
}

/// Checks every update against what was sent and against the model; returns the agreement.
fn compare(case: &Case, sent: &[Sent], messages: &[Value]) -> Agreement {
    let mut agreement = Agreement {
        full_windows: 0,
        full: (0.0, 0.0),
        all: (0.0, 0.0),
        last: [f64::NAN; 4],
    };
    for m in messages {
        let num = |k: &str| m[k].as_f64().unwrap_or_else(|| panic!("{k}: {}", m[k]));
        assert_eq!(m["beats_missing"], 0, "{}", case.regime);
        assert_eq!(m["beats_refused"], 0);
        let (start, end) = (
            m["window_start"].as_i64().unwrap(),
            m["window_end"].as_i64().unwrap(),
        );
        let window: Vec<&Sent> = sent
            .iter()
            .filter(|b| (start..=end).contains(&b.stamp_ns))
            .collect();
        assert_eq!(m["beats_used"].as_u64(), Some(window.len() as u64));
        if window.len() < 3 {
            continue;
        }
        let sent_ms: Vec<f64> = window.iter().map(|b| b.rr_s * 1000.0).collect();
        let model_ms: Vec<f64> = window
            .iter()
            .map(|b| b.model.rr_interval_s * 1000.0)
            .collect();
        let (node_sdnn, node_rmssd) = (num("sdnn_ms"), num("rmssd_ms"));
        let (sent_sdnn, sent_rmssd) = sdnn_rmssd_ms(&sent_ms);
        assert!(
            rel(node_sdnn, sent_sdnn) <= SENT_REL,
            "{node_sdnn} vs {sent_sdnn}"
        );
        assert!(
            rel(node_rmssd, sent_rmssd) <= SENT_REL,
            "{node_rmssd} vs {sent_rmssd}"
        );
        let (model_sdnn, model_rmssd) = sdnn_rmssd_ms(&model_ms);
        let (d_sdnn, d_rmssd) = (rel(node_sdnn, model_sdnn), rel(node_rmssd, model_rmssd));
        agreement.all = (agreement.all.0.max(d_sdnn), agreement.all.1.max(d_rmssd));
        if num("window_covered_s") >= FULL_WINDOW_S {
            agreement.full_windows += 1;
            agreement.full = (agreement.full.0.max(d_sdnn), agreement.full.1.max(d_rmssd));
            agreement.last = [model_sdnn, node_sdnn, model_rmssd, node_rmssd];
        }
    }
    agreement
}

#[test]
fn the_hrv_node_fed_beats_detected_in_the_ecg_agrees_with_the_models_hrv() {
    let _net = sandbox::confine();
    let dir = tempfile::tempdir().unwrap();
    let cases: Vec<Case> = regimes()
        .into_iter()
        .map(|(regime, params)| make_case(dir.path(), regime, &params, RATE_HZ, 0.0))
        .collect();
    let peaks = detect(&cases);
    let origin_ns = 1_767_225_600 * 1_000_000_000; // the peer's stamp origin
    let mut rows = Vec::new();
    for ((case, peaks), domain) in cases.iter().zip(&peaks).zip(81u16..) {
        let sent = beats_to_send(case, peaks, origin_ns);
        let updates = expected_updates(&sent);
        assert!(updates > 100, "{}: {updates} updates", case.regime);
        let (messages, peer_origin) = run_node(domain, &sent, updates);
        assert_eq!(peer_origin, origin_ns);
        let a = compare(case, &sent, &messages);
        assert!(
            a.full_windows >= 50,
            "{}: {} full windows",
            case.regime,
            a.full_windows
        );
        println!(
            "{}: {} beats sent, {} updates, {} full windows; largest |node - model| / model on \
             full windows: SDNN {:.3} %, RMSSD {:.3} % (all windows of 3+ beats: {:.3} %, \
             {:.3} %); last full window SDNN model {:.3} / node {:.3} ms, RMSSD model {:.3} / \
             node {:.3} ms",
            case.regime,
            sent.len(),
            messages.len(),
            a.full_windows,
            a.full.0 * 100.0,
            a.full.1 * 100.0,
            a.all.0 * 100.0,
            a.all.1 * 100.0,
            a.last[0],
            a.last[1],
            a.last[2],
            a.last[3]
        );
        rows.push((case.regime, a));
    }
    for (regime, a) in &rows {
        if *regime == "regular" {
            // RR constant to a fraction of a millisecond: the node sees the detector's 2-ms
            // sample grid, not the model's variability (as NeuroKit2 does, tests/ecg_detect.rs)
            let sample_ms = 1000.0 / RATE_HZ;
            assert!(
                a.last[1] < sample_ms && a.last[3] < 2.0 * sample_ms,
                "regular"
            );
            continue;
        }
        assert!(
            a.full.0 <= HRV_REL && a.full.1 <= HRV_REL,
            "{regime}: SDNN {} RMSSD {} relative",
            a.full.0,
            a.full.1
        );
    }
}
