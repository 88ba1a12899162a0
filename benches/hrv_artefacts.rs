//! Criterion benchmarks of artefact handling and the live beat window:
//! - `artefacts/detect_300s`, `artefacts/correct_300s`: one detection pass, and the iterated
//!   NeuroKit2-compatible correction, on a 300-s window (≈ 400 beats) of a committed NSR
//!   subject as recorded (it has natural ectopic beats) and with ectopic beats injected;
//! - `window/push`: beats pushed into a warm 300-s `BeatWindow` (throughput, beats/s);
//! - `window/fill_series`: copying a full window out for analysis.
//!
//! Figures go into docs/HRV.md ("Artefacts", "Live window").

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use sh_cardio::hrv::artefacts;
use sh_cardio::hrv::window::{Beat, BeatWindow, WindowConfig};
use sh_cardio::hrv::RrSeries;

/// The 300 s of nsr001 starting 1000 s into the file.
fn nsr_window() -> RrSeries {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/nsr2db/nsr001_rr_secs.txt"
    );
    let text = std::fs::read_to_string(path).expect("committed NSR data");
    let mut values = text
        .lines()
        .map(|l| l.trim().parse::<f64>().expect("a number"));
    let mut t_s = values.next().expect("offset");
    let mut s = RrSeries::default();
    for rr_s in values {
        t_s += rr_s;
        if (1000.0..1300.0).contains(&t_s) {
            s.time_s.push(t_s);
            s.rr_ms.push(rr_s * 1000.0);
        }
    }
    s
}

/// The same window with an ectopic beat (30 % early, compensatory pause) every 100 beats.
fn with_artefacts(s: &RrSeries) -> RrSeries {
    let mut rr = s.rr_ms.clone();
    for k in (50..rr.len() - 2).step_by(100) {
        rr[k] -= 0.3 * rr[k];
        rr[k + 1] += 0.3 * s.rr_ms[k];
    }
    let t0 = s.time_s[0] - rr[0] / 1000.0;
    let mut t = t0;
    let time_s = rr
        .iter()
        .map(|r| {
            t += r / 1000.0;
            t
        })
        .collect();
    RrSeries { time_s, rr_ms: rr }
}

fn bench_artefacts(c: &mut Criterion) {
    let raw = nsr_window();
    let injected = with_artefacts(&raw);
    let mut g = c.benchmark_group("artefacts");
    g.bench_function("detect_300s", |b| {
        b.iter(|| artefacts::detect(std::hint::black_box(&raw.rr_ms)).expect("usable"))
    });
    g.bench_function("correct_300s", |b| {
        b.iter(|| artefacts::correct(std::hint::black_box(&raw)).expect("usable"))
    });
    g.bench_function("correct_300s_injected", |b| {
        b.iter(|| artefacts::correct(std::hint::black_box(&injected)).expect("usable"))
    });
    g.finish();
}

fn bench_window(c: &mut Criterion) {
    const BEATS: u64 = 100_000;
    let mut g = c.benchmark_group("window");
    g.throughput(Throughput::Elements(BEATS));
    let mut w = BeatWindow::new(WindowConfig::default()).expect("defaults");
    let mut next = 0u64;
    g.bench_function("push", |b| {
        b.iter(|| {
            for _ in 0..BEATS {
                let beat = Beat {
                    beat_index: next,
                    time_s: (next + 1) as f64 * 0.8,
                    rr_s: 0.8,
                };
                std::hint::black_box(w.push(beat));
                next += 1;
            }
        })
    });
    g.throughput(Throughput::Elements(w.len() as u64));
    let mut series = RrSeries::default();
    g.bench_function("fill_series", |b| b.iter(|| w.fill_series(&mut series)));
    g.finish();
}

criterion_group!(benches, bench_artefacts, bench_window);
criterion_main!(benches);
