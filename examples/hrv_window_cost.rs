//! CPU and wall time of one HRV window update, averaged over 120 sliding 300-s windows (5-s
//! steps) of nsr001, for each preset, and the CPU time of each stage of it (time domain,
//! spline resampling, PSD, band powers, nonlinear): `cargo run --release --example
//! hrv_window_cost`. CPU time (this thread's) is what one core spends; on a loaded machine the
//! wall time is larger. A 24-h offline run at 5-s steps is 17,280 such windows. docs/HRV.md
//! quotes the figures.

use sh_cardio::hrv::{analyse, frequency, nonlinear, time_domain, Method, RrSeries};

/// This thread's CPU time [s].
fn cpu_s() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// 120 windows of 300 s, 5 s apart, from the first 900 s of nsr001 (0.3-2 s intervals kept).
fn windows() -> Vec<RrSeries> {
    let text = std::fs::read_to_string("data/nsr2db/nsr001_rr_secs.txt").unwrap();
    let mut values = text.split_whitespace().map(|v| v.parse::<f64>().unwrap());
    let start = values.next().unwrap();
    let (mut t, mut time_s, mut rr_ms) = (start, Vec::new(), Vec::new());
    for rr in values {
        t += rr;
        if t - start >= 900.0 {
            break;
        }
        if (0.3..=2.0).contains(&rr) {
            time_s.push(t);
            rr_ms.push(rr * 1000.0);
        }
    }
    (0..120)
        .map(|k| {
            let lo = start + 5.0 * k as f64;
            let hi = lo + 300.0;
            let idx: Vec<usize> = (0..time_s.len())
                .filter(|&i| time_s[i] >= lo && time_s[i] < hi)
                .collect();
            RrSeries::from_beats(
                idx.iter().map(|&i| time_s[i]).collect(),
                idx.iter().map(|&i| rr_ms[i]).collect(),
            )
            .unwrap()
        })
        .collect()
}

/// Mean CPU time per window [ms] of `stage` over `windows` (after one warm-up call).
fn per_window_ms<T>(windows: &[RrSeries], mut stage: impl FnMut(&RrSeries) -> T) -> f64 {
    std::hint::black_box(stage(&windows[0]));
    let c0 = cpu_s();
    for w in windows {
        std::hint::black_box(stage(w));
    }
    (cpu_s() - c0) / windows.len() as f64 * 1e3
}

fn main() {
    let windows = windows();
    let mean_beats = windows.iter().map(|w| w.len()).sum::<usize>() / windows.len();
    for m in [Method::neurokit2(), Method::task_force()] {
        analyse(&windows[0], &m);
        let c0 = cpu_s();
        let w0 = std::time::Instant::now();
        for w in &windows {
            std::hint::black_box(analyse(w, &m));
        }
        let (cpu, wall) = (
            (cpu_s() - c0) / windows.len() as f64,
            w0.elapsed().as_secs_f64() / windows.len() as f64,
        );
        println!(
            "{}: {} sliding 300-s windows (5-s steps), mean beats {mean_beats}: \
             CPU {:.3} ms/window, wall {:.3} ms/window",
            m.name,
            windows.len(),
            cpu * 1e3,
            wall * 1e3
        );
        let resample = per_window_ms(&windows, |w| frequency::resample(w, &m));
        let psd = per_window_ms(&windows, |w| frequency::psd(w, &m));
        let bands = per_window_ms(&windows, |w| frequency::frequency_domain(w, &m));
        println!(
            "  stages, CPU ms/window: time domain {:.3}, resampling {resample:.3}, \
             PSD after resampling {:.3}, band powers {:.3}, nonlinear {:.3}",
            per_window_ms(&windows, |w| time_domain::time_domain(w, &m)),
            psd - resample,
            bands - psd,
            per_window_ms(&windows, |w| nonlinear::nonlinear(w, &m)),
        );
    }
}
