//! The closed loop allocates nothing per plant step or rider sample: a run
//! allocates its buffers once when it starts, so a run 17 times longer makes
//! exactly as many allocations. A counting global allocator watches one thread.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use bikerider::closed_loop::{ClosedLoop, SimulationConfig};
use bikerider::integrate::Integrator;
use bikerider::models::DetailedModel;
use bikerider::path::Path;
use bikerider::rider::{design, RiderProperties};
use bikerider::{LinearModel, WhippleModel};

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_of(run: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(|n| n.get());
    run();
    ALLOCATIONS.with(|n| n.get()) - before
}

fn allocations_per_run(plant: &dyn LinearModel, integrator: Integrator, duration: f64) -> usize {
    let speed = 4.0;
    let rider = RiderProperties {
        sensory_noise: 1e-3,
        motor_noise: 0.05,
        ..Default::default()
    };
    let internal = WhippleModel::new(plant.whipple_reduction()).expect("internal model");
    let path = Path::curve_entry(20.0, 10.0, 15.0, false, speed * 16.0).expect("path");
    let config = SimulationConfig {
        speed,
        duration,
        integrator,
        ..Default::default()
    };
    let d = design(&internal, &rider, speed).expect("design");
    let run = ClosedLoop::new(plant, &d, &rider, &path, &config).expect("loop");
    let mut metrics = None;
    let count = allocations_of(|| metrics = Some(run.run_metrics().expect("run")));
    assert!(!metrics.expect("metrics").fell);
    count
}

#[test]
fn the_loop_allocates_nothing_per_step() {
    let plants: [Box<dyn LinearModel>; 2] = [
        Box::new(WhippleModel::benchmark()),
        Box::new(DetailedModel::benchmark_with_rider()),
    ];
    for plant in &plants {
        for integrator in [Integrator::Rk4, Integrator::Trapezoidal, Integrator::Exact] {
            // 1,000 and 17,500 plant steps; 100 and 1,750 rider samples.
            let short = allocations_per_run(plant.as_ref(), integrator, 1.0);
            let long = allocations_per_run(plant.as_ref(), integrator, 17.5);
            assert_eq!(short, long, "{} / {}", plant.name(), integrator.name());
            // The counter sees the buffers a run allocates when it starts.
            assert!(long > 0 && long < 40, "{long} set-up allocations");
        }
    }
}
