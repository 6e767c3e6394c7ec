//! No heap allocation inside the simulation loop.
//!
//! This test binary has its own global allocator, which counts the allocations
//! made by the current thread. A run streams its samples into a
//! [`MetricsSink`] built beforehand, so whatever the run allocates, it
//! allocates itself:
//!
//! * with no jump in any signal (cases 1-3, the arm, any constant or smooth
//!   signal) a run allocates nothing at all, with either integrator;
//! * a signal with jumps costs the few allocations that list the jump times,
//!   once, before the loop: the count does not grow with the duration;
//! * the same holds for sampled-data mode.

use esosmc::scenario::Scenario;
use esosmc::sim::record::{MetricsSink, TrackingSink};
use esosmc::sim::runner::run;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: the slot may be gone while a thread is torn down.
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: every call is forwarded unchanged to the system allocator; the
// counter is a const-initialised thread-local that itself never allocates.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: the caller upholds `GlobalAlloc`'s contract, forwarded as is.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: the caller upholds `GlobalAlloc`'s contract, forwarded as is.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: the caller upholds `GlobalAlloc`'s contract, forwarded as is.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller upholds `GlobalAlloc`'s contract, forwarded as is.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(|c| c.get())
}

/// A scenario from the repository, with its duration replaced and, unless
/// `integrator` is `rk4`, integrated by that adaptive method.
fn scenario(file: &str, duration: f64, integrator: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let mut text = std::fs::read_to_string(&path).unwrap();
    text = text.replace("duration_s = 10.0", &format!("duration_s = {duration:?}"));
    if integrator != "rk4" {
        text = text.replace(
            "[simulation]",
            &format!("[simulation]\nintegrator = \"{integrator}\"\nrtol = 1e-8\natol = 1e-11"),
        );
    }
    Scenario::from_toml(&text, file).unwrap()
}

/// Every integrator of continuous mode.
const INTEGRATORS: [&str; 5] = ["rk4", "dopri5", "dop853", "rodas4", "auto"];

/// Heap allocations made by `run` for every controller of the scenario, with
/// every metric and with the tracking-error metrics only (the two counts must
/// agree).
fn run_allocations(s: &Scenario) -> Vec<u64> {
    (0..s.controllers.len())
        .map(|i| {
            let mut sink = MetricsSink::new(s, i);
            let before = allocations();
            run(s, i, &mut sink).unwrap();
            let full = allocations() - before;
            let mut tracking = TrackingSink::new(s);
            let before = allocations();
            run(s, i, &mut tracking).unwrap();
            assert_eq!(
                allocations() - before,
                full,
                "tracking-only run, controller {i}"
            );
            full
        })
        .collect()
}

#[test]
fn runs_without_jumps_allocate_nothing() {
    for file in [
        "scenarios/paper/case1.toml",
        "scenarios/paper/manipulator.toml",
    ] {
        for integrator in INTEGRATORS {
            let s = scenario(file, 2.0, integrator);
            assert!(s.step >= 1e-5);
            for (i, n) in run_allocations(&s).into_iter().enumerate() {
                assert_eq!(n, 0, "{file}, {integrator}, controller {i}");
            }
        }
    }
}

#[test]
fn allocations_do_not_grow_with_the_duration() {
    // Case 4 (a piecewise disturbance with one switch) in every integrator,
    // and the sampled-data arm.
    let cases = INTEGRATORS
        .map(|i| ("scenarios/paper/case4.toml", i))
        .into_iter()
        .chain([("scenarios/hardware/arm.toml", "rk4")]);
    for (file, integrator) in cases {
        // The switch of case 4 is at 5 s: both durations cross it.
        let short = run_allocations(&scenario(file, 6.0, integrator));
        let long = run_allocations(&scenario(file, 10.0, integrator));
        assert_eq!(short, long, "{file}, {integrator}");
        assert!(
            long.iter().all(|&n| n <= 4),
            "{file}, {integrator}: {long:?}"
        );
    }
}

#[test]
fn the_counter_sees_allocations() {
    let before = allocations();
    let v: Vec<u64> = std::hint::black_box(vec![1, 2, 3]);
    assert_eq!(allocations() - before, 1);
    drop(v);
}
