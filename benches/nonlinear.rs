//! Criterion benchmarks of the nonlinear Whipple bicycle (benchmark parameters):
//!
//! * `nonlinear_whipple/evaluate_held` — one evaluation of the equations of motion
//!   with the speed held, at a leaned, steered, turning state at 4 m/s (pitch by
//!   Newton from the solved pitch, as after the integrator's projection);
//! * `nonlinear_whipple/evaluate_held_stage` — the same with the state's pitch
//!   1e-6 rad off the contact, as an RK4 stage gives it;
//! * `nonlinear_whipple/linearised` — the linearisation at 5 m/s (24 evaluations);
//! * `nonlinear_extended/evaluate_held` — the same evaluation of the nonlinear
//!   extended plant (the benchmark bicycle with the default torso split off its rear
//!   body), at the same state with the torso leaned 0.05 rad; printed beside the
//!   Whipple's, with their ratio, from one run.
//!
//! Run with `cargo bench --bench nonlinear`. An RK4 step costs four evaluations.
//!
//! One run (2026-12-18, the shared 2-core machine under a load average of 2.5–3,
//! so the absolute times are high), criterion's mean, before the speed-up (commit
//! febe062, saved as a baseline) and after it, minutes apart:
//!
//! | benchmark | before | after | change |
//! |---|---|---|---|
//! | `evaluate_held` | 2.51 µs | 1.64 µs | −27 % |
//! | `evaluate_held_stage` | 3.00 µs | 1.94 µs | −37 % |
//! | `linearised` | 58.7 µs | 38.3 µs | −35 % |
//!
//! Criterion's means move with the other processes; the two evaluations of one
//! process, interleaved (best of 300 batches of 500 calls, three rounds, with the
//! old code compiled beside the new), give old/new 1.70–1.95 at the solved pitch
//! (about 2.4–2.6 µs against 1.29–1.45 µs) and 1.70–2.24 with the pitch 1e-6 rad off.
//! Where an evaluation goes now (the same harness, ns): the three sines and
//! cosines 36, Newton from the solved pitch 15 (one height evaluation), the
//! constraints 46 and their block factors 42, C's columns 34, the bias 69, the mass
//! matrix 327, the forcing 386, the projection 55. Before: two height and two
//! constraint evaluations, two 5 × 5 LUs (142 ns each), the dense projection
//! (330 ns) and each generated function taking its own sines, cosines and
//! parameter products.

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
    let mut stage = state;
    stage[4] += 1e-6;
    let inputs = [0.0, 1.0, 0.0, 0.0];
    let mut group = c.benchmark_group("nonlinear_whipple");
    group.bench_function("evaluate_held", |b| {
        b.iter(|| bike.evaluate(black_box(&state), black_box(&inputs)))
    });
    group.bench_function("evaluate_held_stage", |b| {
        b.iter(|| bike.evaluate(black_box(&stage), black_box(&inputs)))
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
