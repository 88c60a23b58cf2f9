//! The per-sample step is real-time code: it must not touch the heap. A counting global
//! allocator proves it for both distance modes, in and out of contact.

mod common;

use common::{scenario_a, Rng, DEG};
use dual_arm_guard::guard::{self, Data, DistanceMode, GuardConfig, Model};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // Per thread: the test harness's own threads (and tests running in parallel) allocate
    // whenever they like, which says nothing about the step under test.
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    if ARMED.try_with(Cell::get).unwrap_or(false) {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
    }
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn step_and_distance_never_allocate() {
    for mode in [DistanceMode::Hierarchical, DistanceMode::AllPairs] {
        let model = Model::new(GuardConfig {
            mode,
            ..GuardConfig::default()
        })
        .unwrap();
        let mut data = Data::new(&model);
        let mut rng = Rng(1);
        let configs: Vec<_> = (0..2000)
            .map(|k| {
                if k % 2 == 0 {
                    scenario_a(k as f64 * 0.08 * DEG)
                } else {
                    (rng.config(), rng.config())
                }
            })
            .collect();
        let dq = [0.26, 0.1, -0.1, 0.2, 0.0, 0.3];
        let mut contacts = 0;
        let before = allocations();
        ARMED.with(|a| a.set(true));
        for (q1, q2) in &configs {
            let out = guard::step(&model, &mut data, 1e-3, q1, &dq, q2, &dq).unwrap();
            contacts += out.collision as u32;
            let _ = guard::distance_only(&model, &mut data, q1, q2, mode).unwrap();
            // Errors are reported without allocating too.
            let _ = guard::step(&model, &mut data, -1.0, q1, &dq, q2, &dq).unwrap_err();
        }
        ARMED.with(|a| a.set(false));
        let after = allocations();
        assert_eq!(
            after - before,
            0,
            "{mode:?}: {} allocations in the step",
            after - before
        );
        assert!(contacts > 0, "the sample must include contacts");
    }
}

#[test]
fn the_counter_sees_allocations_on_the_armed_thread() {
    let before = allocations();
    ARMED.with(|a| a.set(true));
    let v: Vec<u64> = std::hint::black_box(vec![1, 2, 3]);
    ARMED.with(|a| a.set(false));
    assert_eq!(v.len(), 3);
    assert!(allocations() > before);
}
