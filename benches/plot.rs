//! Criterion benchmark of the figure that takes longest to draw: a bifurcation diagram of
//! 10⁶ points (`plot/scatter_1e6`: rasterised into a pixel mask, then written as a PNG). The
//! tests (tests/plot_figures.rs) check what is drawn; how long it takes is this figure.
//!
//! Run: `cargo bench --bench plot`.

use criterion::{criterion_group, criterion_main, Criterion};
use sh_cardio::plot::{scatter_png, Scatter};

/// 10⁶ deterministic points filling [0, 1] × [0.5, 1.5] (a golden-ratio low-discrepancy
/// sequence, as in tests/plot_figures.rs).
fn square_cloud(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let x = (i as f64 * 0.618_033_988_749_895).fract();
            let y = (i as f64 * 0.754_877_666_246_693).fract();
            (x, 0.5 + y)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let path = dir.path().join("million.png");
    let points = square_cloud(1_000_000);
    let figure = Scatter {
        title: "RR intervals against θ_cNa",
        x_label: "θ_cNa [s]",
        y_label: "RR interval [s]",
        points: &points,
    };
    let mut group = c.benchmark_group("plot");
    group.sample_size(10);
    group.bench_function("scatter_1e6", |b| {
        b.iter(|| scatter_png(&path, &figure).expect("drawn"))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
