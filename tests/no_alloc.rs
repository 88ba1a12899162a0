//! The step loop allocates nothing: a counting global allocator watches 100 simulated seconds
//! of stepping (deterministic, per-beat and per-step noise) after construction.
//!
//! Only the measuring thread's allocations are counted (a thread-local flag and counter): the
//! test harness's other threads (output capture, other tests) allocate whenever they like, and
//! counting them made this test fail now and then on a loaded machine.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use sh_cardio::model::{NoiseMode, Params, Simulation};

struct Counting;

thread_local! {
    /// Whether this thread's allocations are being counted.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    /// Allocations (and reallocations) this thread made while `COUNTING` was set.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

/// Counts one allocation if the calling thread is being measured. `try_with`: a thread that is
/// being torn down (its thread-locals gone) still allocates and frees, uncounted.
fn count() {
    if COUNTING.try_with(Cell::get).unwrap_or(false) {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Runs `f` on the calling thread and returns how many allocations it made there.
fn allocations_of(f: impl FnOnce()) -> usize {
    ALLOCATIONS.with(|n| n.set(0));
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.with(Cell::get)
}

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
