//! Criterion benchmarks of the Rust core on the Whipple benchmark bicycle
//! (Meijaard et al. 2007):
//!
//! * `whipple/state_space` — building A(v) and B(v) at one speed (5 m/s);
//! * `whipple/critical_speeds` — weave, capsize, crossings, merges and stable
//!   ranges with the default search (0–20 m/s, 0.01 m/s grid, refined to
//!   1e-12 m/s);
//! * `whipple/eigenvalue_sweep_1000` — sorted eigenvalues of A(v) at 1,000
//!   evenly spaced speeds from 0 to 10 m/s (also reported per speed).
//!
//! Run with `cargo bench --bench models`; see `benches/README.md`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};

use bikerider::stability::{critical_speeds, eigenvalue_sweep, SpeedSearch};
use bikerider::{LinearModel, WhippleModel};

/// Number of speeds in the eigenvalue sweep.
const SWEEP_POINTS: usize = 1_000;
/// Highest speed of the eigenvalue sweep [m/s].
const SWEEP_MAX_SPEED: f64 = 10.0;

/// `SWEEP_POINTS` evenly spaced speeds from 0 to `SWEEP_MAX_SPEED`, both ends
/// included.
fn sweep_speeds() -> Vec<f64> {
    let last = (SWEEP_POINTS - 1) as f64;
    (0..SWEEP_POINTS)
        .map(|i| SWEEP_MAX_SPEED * i as f64 / last)
        .collect()
}

fn whipple(c: &mut Criterion) {
    let model = WhippleModel::benchmark();
    let speeds = sweep_speeds();
    let search = SpeedSearch::default();

    // Sanity checks outside the timed loops, so a broken model fails loudly
    // instead of being benchmarked.
    let ss = model.state_space(5.0).expect("state space at 5 m/s");
    assert_eq!((ss.a.shape(), ss.b.shape()), ((4, 4), (4, 2)));
    let sweep = eigenvalue_sweep(&model, &speeds).expect("eigenvalue sweep");
    assert_eq!(sweep.len(), SWEEP_POINTS);
    let critical = critical_speeds(&model, &search).expect("critical speeds");
    assert!(critical.weave.is_some() && critical.capsize.is_some());

    let mut group = c.benchmark_group("whipple");
    group
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .sample_size(50);

    group.bench_function("state_space", |b| {
        b.iter(|| model.state_space(black_box(5.0)).unwrap())
    });

    // The remaining benchmarks take milliseconds per iteration; fewer samples
    // keep them within the measurement time.
    group.sample_size(20);
    group.bench_function("critical_speeds", |b| {
        b.iter(|| critical_speeds(black_box(&model), black_box(&search)).unwrap())
    });

    // Reported per speed as well (throughput persists in a group, so this
    // benchmark comes last).
    group.throughput(Throughput::Elements(SWEEP_POINTS as u64));
    group.bench_function("eigenvalue_sweep_1000", |b| {
        b.iter(|| eigenvalue_sweep(black_box(&model), black_box(&speeds)).unwrap())
    });

    group.finish();
}

criterion_group!(benches, whipple);
criterion_main!(benches);
