//! The step loop allocates nothing: a counting global allocator watches 100 simulated seconds
//! of stepping (deterministic, per-beat and per-step noise) after construction, and as much of
//! the ECG synthesiser fed by it, sample by sample.
//!
//! The counter (`tests/alloc_support`) counts the measuring thread's allocations only.

#[path = "alloc_support/mod.rs"]
mod alloc_support;

use alloc_support::allocations_of;
use sh_cardio::ecg::{EcgConfig, EcgSynthesiser, Respiration};
use sh_cardio::model::{NoiseMode, Params, Simulation};

#[test]
fn the_counter_sees_the_measured_threads_allocations_only() {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    assert_eq!(
        allocations_of(|| drop(std::hint::black_box(vec![1u8; 16]))),
        1
    );
    // Another thread allocating all the time, as the harness's threads may.
    let stop = Arc::new(AtomicBool::new(false));
    let busy = {
        let stop = Arc::clone(&stop);
        std::thread::spawn(move || {
            while !stop.load(Ordering::Relaxed) {
                drop(std::hint::black_box(vec![0u8; 64]));
            }
        })
    };
    let mine = allocations_of(|| std::thread::sleep(std::time::Duration::from_millis(20)));
    stop.store(true, Ordering::Relaxed);
    busy.join().unwrap();
    assert_eq!(mine, 0);
}

#[test]
fn stepping_allocates_nothing() {
    for (xi, mode) in [
        (0.0, NoiseMode::PerBeat),
        (1.0, NoiseMode::PerBeat),
        (1.0, NoiseMode::PerStep),
    ] {
        let params = Params {
            xi_cna_s: xi,
            xi_vna_s: xi,
            noise_mode: mode,
            respiration: true,
            ..Params::default()
        };
        let mut sim = Simulation::new(params, 1).unwrap();
        let mut beats = 0u32;
        let allocations = allocations_of(|| {
            for _ in 0..100_000 {
                if sim.step().unwrap().is_some() {
                    beats += 1;
                }
                let _ = sim.sample();
            }
        });
        assert!(beats > 80, "the run did beat ({beats})");
        assert_eq!(allocations, 0, "{xi} s {mode}: {allocations} allocations");
    }
}

#[test]
fn synthesising_the_ecg_allocates_nothing() {
    let params = Params {
        xi_cna_s: 1.0,
        xi_vna_s: 1.0,
        respiration: true,
        ..Params::default()
    };
    let config = EcgConfig {
        sample_rate_hz: 1000.0,
        noise_mv: 0.05,
        wander_mv: 0.05,
        mains_mv: 0.01,
        ..EcgConfig::default()
    };
    let mut sim = Simulation::new(params.clone(), 1).unwrap();
    let mut ecg = EcgSynthesiser::new(config, 1, Respiration::of(&params)).unwrap();
    let (mut samples, mut peaks) = (0u64, 0u64);
    let allocations = allocations_of(|| {
        for _ in 0..100_000 {
            if let Some(beat) = sim.step().unwrap() {
                ecg.push_beat((&beat).into()).unwrap();
            }
            for sample in ecg.ready(sim.time_s()) {
                samples += 1;
                peaks += u64::from(sample.r_peak_beat.is_some());
            }
        }
    });
    assert!(
        samples > 99_000 && peaks > 80,
        "{samples} samples, {peaks} peaks"
    );
    assert_eq!(allocations, 0, "{allocations} allocations");
}
