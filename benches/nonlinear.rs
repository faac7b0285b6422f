//! Criterion benchmarks of the nonlinear Whipple bicycle (benchmark parameters):
//!
//! * `nonlinear_whipple/evaluate_held` — one evaluation of the equations of motion
//!   with the speed held, at a leaned, steered, turning state at 4 m/s (pitch by
//!   Newton from the previous pitch, as an integrator calls it);
//! * `nonlinear_whipple/linearised` — the linearisation at 5 m/s (24 evaluations);
//! * `nonlinear_extended/evaluate_held` — the same evaluation of the nonlinear
//!   extended plant (the benchmark bicycle with the default torso split off its rear
//!   body), at the same state with the torso leaned 0.05 rad; printed beside the
//!   Whipple's, with their ratio, from one run.
//!
//! Run with `cargo bench --bench nonlinear`. An RK4 step costs four evaluations.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};

use bikerider::models::nonlinear::{NonlinearExtended, NonlinearWhipple, SpeedMode};
use bikerider::models::torso::{split_torso, TorsoParameters};
use bikerider::params::WhippleParameters;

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

    let torso = TorsoParameters::default_rider();
    let rear = split_torso(&WhippleParameters::benchmark(), &torso).expect("the default split");
    let extended = NonlinearExtended::new(rear, torso, SpeedMode::Held).expect("valid");
    let mut leaned = extended.upright_state(4.0);
    // The Whipple state's coordinates and rates, with the lean and its rate added.
    leaned[..6].copy_from_slice(&state[..6]);
    leaned[6] = 0.05;
    leaned[7..9].copy_from_slice(&state[6..8]);
    leaned[9] = state[8];
    leaned[10] = state[9];
    leaned[11] = 0.1;
    leaned[12] = state[10];
    let inputs = [0.0, 1.0, 0.5, 0.0, 0.0];
    let mut group = c.benchmark_group("nonlinear_extended");
    group.bench_function("evaluate_held", |b| {
        b.iter(|| extended.evaluate(black_box(&leaned), black_box(&inputs)))
    });
    group.finish();

    // Both figures from this run, and their ratio.
    let time = |f: &dyn Fn()| {
        let n = 20_000;
        let start = std::time::Instant::now();
        for _ in 0..n {
            f();
        }
        start.elapsed().as_secs_f64() / n as f64
    };
    let whipple = time(&|| {
        black_box(bike.evaluate(black_box(&state), black_box(&[0.0, 1.0, 0.0, 0.0]))).ok();
    });
    let with_torso = time(&|| {
        black_box(extended.evaluate(black_box(&leaned), black_box(&inputs))).ok();
    });
    println!(
        "one held evaluation: nonlinear_whipple {:.2} us, nonlinear_extended {:.2} us, ratio {:.2}",
        whipple * 1e6,
        with_torso * 1e6,
        with_torso / whipple
    );
}

criterion_group!(benches, nonlinear);
criterion_main!(benches);
