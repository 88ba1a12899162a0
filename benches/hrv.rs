//! Criterion benchmarks of one HRV window update: `hrv::analyse` on a 300-s window of a real NSR
//! subject (nsr001, about 460 beats) and of stochastic model output (about 330 beats), with
//! each preset. The live node runs one per update period (5 s); a 24-h offline run at 5-s
//! steps is 17,280 of them, so its cost is 17,280 × the time per window (docs/HRV.md).

use criterion::{criterion_group, criterion_main, Criterion};
use sh_cardio::batch::run::{run, RunSpec};
use sh_cardio::hrv::{analyse, Method, RrSeries};
use sh_cardio::model::Params;

const WINDOW_S: f64 = 300.0;

/// The first 300 s of nsr001 (0.3-2 s intervals kept, onsets accumulate every interval).
fn nsr_window() -> RrSeries {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/nsr2db/nsr001_rr_secs.txt"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let mut values = text.split_whitespace().map(|v| v.parse::<f64>().unwrap());
    let start = values.next().unwrap();
    let (mut t, mut time_s, mut rr_ms) = (start, Vec::new(), Vec::new());
    for rr in values {
        t += rr;
        if t - start >= WINDOW_S {
            break;
        }
        if (0.3..=2.0).contains(&rr) {
            time_s.push(t);
            rr_ms.push(rr * 1000.0);
        }
    }
    RrSeries::from_beats(time_s, rr_ms).unwrap()
}

/// 300 s of the model with stochastic delays, after its 500-s transient.
fn model_window() -> RrSeries {
    let spec = RunSpec {
        params: Params {
            xi_cna_s: 1.0,
            xi_vna_s: 1.0,
            ..Params::default()
        },
        seed: 1,
        duration_s: 500.0 + WINDOW_S,
        transient_s: 500.0,
        sample_rate_hz: None,
    };
    let beats = run(&spec, &mut |_| {}).unwrap().beats;
    RrSeries::from_beats(
        beats.iter().map(|b| b.t_s).collect(),
        beats.iter().map(|b| b.rr_interval_s * 1000.0).collect(),
    )
    .unwrap()
}

fn window_update(c: &mut Criterion) {
    let mut group = c.benchmark_group("hrv_300_s_window");
    for (data, series) in [
        ("nsr001", nsr_window()),
        ("model_stochastic", model_window()),
    ] {
        for method in [Method::neurokit2(), Method::task_force()] {
            let id = format!("{data}_{}_beats/{}", series.len(), method.name);
            group.bench_function(id, |b| {
                b.iter(|| std::hint::black_box(analyse(&series, &method)))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, window_update);
criterion_main!(benches);
