//! Criterion benchmarks of the simulation core: one model instance stepping 10 simulated seconds
//! (10,000 RK4 steps) deterministic, with per-beat and with per-step stochastic delays. Report
//! the time per 10 s; simulated seconds per CPU second = 10 / that time. `sh_cardio bench` prints
//! the same figures directly, plus the full sweep's wall time.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use sh_cardio::model::{NoiseMode, Params, Simulation};

const SIMULATED_S: f64 = 10.0;

fn cases() -> Vec<(&'static str, Params)> {
    let noisy = |mode| Params {
        xi_cna_s: 1.0,
        xi_vna_s: 1.0,
        noise_mode: mode,
        ..Params::default()
    };
    vec![
        ("deterministic", Params::default()),
        ("per_beat_noise", noisy(NoiseMode::PerBeat)),
        ("per_step_noise", noisy(NoiseMode::PerStep)),
    ]
}

fn step_throughput(c: &mut Criterion) {
    let mut group = c.benchmark_group("simulate_10_s");
    let steps = (SIMULATED_S / 0.001) as u64;
    group.throughput(Throughput::Elements(steps));
    for (name, params) in cases() {
        // start from a state past the transient so the measured steps are typical ones
        let mut warmed = Simulation::new(params, 1).unwrap();
        for _ in 0..100_000 {
            warmed.step().unwrap();
        }
        group.bench_function(name, |b| {
            b.iter_batched(
                || warmed.clone(),
                |mut sim| {
                    for _ in 0..steps {
                        std::hint::black_box(sim.step().unwrap());
                    }
                    sim
                },
                criterion::BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, step_throughput);
criterion_main!(benches);
