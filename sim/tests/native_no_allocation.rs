//! Native backend, allocation: a control step allocates nothing. A counting
//! global allocator counts heap allocations while each task takes 200 control steps of random
//! actions (after 50 to reach contact-rich states); the count must be 0.

use rand::{Rng, SeedableRng};
use sim::model::Model;
use sim::physics::{Physics, World};
use sim::TaskId;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    /// Counting is on, and the allocations counted, on this thread only (the test harness's
    /// other threads may allocate).
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    if COUNTING.with(Cell::get) {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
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

#[test]
fn a_native_control_step_does_not_allocate() {
    for task in TaskId::ALL {
        let model = Model::builtin(task).unwrap();
        let ranges: Vec<[f64; 2]> = model.companion.actuator.iter().map(|a| a.ctrlrange).collect();
        let mut world = World::new(model, Physics::Native).unwrap();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        let actions: Vec<Vec<f64>> = (0..250).map(|_| ranges.iter().map(|r| rng.random_range(r[0]..r[1])).collect()).collect();
        for a in &actions[..50] {
            world.set_ctrl(a).unwrap();
            world.control_step().unwrap();
        }
        ALLOCATIONS.with(|n| n.set(0));
        COUNTING.with(|c| c.set(true));
        for a in &actions[50..] {
            world.set_ctrl(a).unwrap();
            world.control_step().unwrap();
        }
        COUNTING.with(|c| c.set(false));
        let n = ALLOCATIONS.with(Cell::get);
        println!("{}: {n} allocations in 200 control steps", task.name());
        assert_eq!(n, 0, "{}: {n} heap allocations in 200 control steps", task.name());
    }
}
