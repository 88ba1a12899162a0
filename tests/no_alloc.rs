//! The step loop allocates nothing: a counting global allocator watches 100 simulated seconds
//! of stepping (deterministic, per-beat and per-step noise) after construction.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use sh_cardio::model::{NoiseMode, Params, Simulation};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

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
        let before = ALLOCATIONS.load(Ordering::SeqCst);
        let mut beats = 0u32;
        for _ in 0..100_000 {
            if sim.step().unwrap().is_some() {
                beats += 1;
            }
            let _ = sim.sample();
        }
        let after = ALLOCATIONS.load(Ordering::SeqCst);
        assert!(beats > 80, "the run did beat ({beats})");
        assert_eq!(
            after - before,
            0,
            "{xi} s {mode}: {} allocations",
            after - before
        );
    }
}
