//! CPU and wall time of one HRV window update, averaged over 120 sliding 300-s windows (5-s
//! steps) of nsr001, for each preset: `cargo run --release --example hrv_window_cost`. CPU time
//! (this thread's) is what one core spends; on a loaded machine the wall time is larger. A 24-h
//! offline run at 5-s steps is 17,280 such windows. docs/HRV.md quotes the figures.

use sh_cardio::hrv::{analyse, Method, RrSeries};
fn cpu_s() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}
fn main() {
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
    let windows: Vec<RrSeries> = (0..120)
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
        .collect();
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
        println!("{}: {} sliding 300-s windows (5-s steps), mean beats {}: CPU {:.3} ms/window, wall {:.3} ms/window", m.name, windows.len(), windows.iter().map(|w| w.len()).sum::<usize>() / windows.len(), cpu * 1e3, wall * 1e3);
    }
}
