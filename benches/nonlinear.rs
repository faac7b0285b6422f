//! Criterion benchmarks of the nonlinear Whipple bicycle (benchmark parameters):
//!
//! * `nonlinear_whipple/evaluate_held` — one evaluation of the equations of motion
//!   with the speed held, at a leaned, steered, turning state at 4 m/s (pitch by
//!   Newton from the previous pitch, as an integrator calls it);
//! * `nonlinear_whipple/linearised` — the linearisation at 5 m/s (24 evaluations).
//!
//! Run with `cargo bench --bench nonlinear`. An RK4 step costs four evaluations.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};

use bikerider::models::nonlinear::NonlinearWhipple;

fn nonlinear(c: &mut Criterion) {
    let bike = NonlinearWhipple::benchmark();
    let mut state = bike.upright_state(4.0);
    state[3] = 0.3;
    state[5] = 0.1;
    state[8] = 0.2;
    state[9] = -0.1;
    // Start the pitch solve where an integrator would: at the solved pitch.
    state[4] = bike
        .evaluate(&state, &[0.0; 4])
        .expect("the benchmark state evaluates")
        .pitch;
    let mut group = c.benchmark_group("nonlinear_whipple");
    group.bench_function("evaluate_held", |b| {
        b.iter(|| bike.evaluate(black_box(&state), black_box(&[0.0, 1.0, 0.0, 0.0])))
    });
    group.bench_function("linearised", |b| b.iter(|| bike.linearised(black_box(5.0))));
    group.finish();
}

criterion_group!(benches, nonlinear);
criterion_main!(benches);
