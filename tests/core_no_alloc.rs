//! `Estimator::step` performs no heap allocation: a counting global allocator watches
//! 2·10⁴ steps through every branch (AUKF, blend, rack, held on hostile input, recovery,
//! a step-size change that re-derives the observer design).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use test_kit::bench::paper_car_tire;
use test_kit::rack::core_table;
use test_kit::scenario::Scenario;
use RoadAdhesionEstimator::estimator::{Estimator, Params};

struct Counting;

thread_local! {
    /// Counts only on the test's own thread: the harness allocates on others.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    /// Per thread too: the two tests may run at the same time.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count_one() {
    let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
}

fn counting() -> bool {
    COUNTING.try_with(|c| c.get()).unwrap_or(false)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if counting() {
            count_one();
        }
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if counting() {
            count_one();
        }
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn step_never_allocates() {
    let p = Params {
        smooth_blend: true,
        ..Params::default()
    };
    count_step_allocations(p, Estimator::new(p, core_table()).unwrap());
}

#[test]
fn magic_formula_step_never_allocates() {
    let p = Params {
        tire_model: 1,
        ..Params::default()
    };
    let mf = paper_car_tire();
    count_step_allocations(p, Estimator::with_tire(p, core_table(), Some(mf)).unwrap());
}

/// Steps `e` 20,000 times through three steering levels, a burst of NaN input and a change
/// of step size, and checks that no step allocated.
fn count_step_allocations(p: Params, mut e: Estimator) {
    ALLOCATIONS.with(|n| n.set(0));
    let angles = [0.04, 0.052, 0.09];
    // Inputs are prepared before counting so that only `step` is measured.
    let inputs: Vec<_> = angles
        .iter()
        .map(|&delta| {
            Scenario {
                delta,
                ..Scenario::cornering(0.6)
            }
            .steady(&p)
            .inputs(&p, 0.0)
        })
        .collect();
    let mut hostile = inputs[0];
    hostile.lateral_acceleration = f64::NAN;
    COUNTING.with(|c| c.set(true));
    for k in 0..20_000usize {
        let u = if (5_000..5_500).contains(&k) {
            &hostile
        } else {
            &inputs[(k / 2_000) % 3]
        };
        let dt = if k < 15_000 { 1.0e-3 } else { 2.0e-3 };
        std::hint::black_box(e.step(u, dt));
    }
    COUNTING.with(|c| c.set(false));
    let n = ALLOCATIONS.with(Cell::get);
    assert_eq!(n, 0, "step allocated {n} times");
    // The counter itself works: one Vec is one allocation.
    COUNTING.with(|c| c.set(true));
    std::hint::black_box(vec![0u8; 16]);
    COUNTING.with(|c| c.set(false));
    assert_eq!(ALLOCATIONS.with(Cell::get), 1);
}
