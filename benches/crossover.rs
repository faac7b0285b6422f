//! Criterion benchmarks of the crossover rider (Hess, Moore & Hubbard 2012) on
//! the Whipple benchmark bicycle (Meijaard et al. 2007) at 5 m/s:
//!
//! * `crossover/design_gains` — the five gains by successive loop closure (the
//!   loop plant, its responses on the locating grid, the δ and φ̇ gain scans and
//!   their Brent refinements, the three crossovers, the stability checks);
//! * `crossover/handling_quality` — the design and the handling-quality metric
//!   with its peak (HumanControl's 200-point grid, refined).
//!
//! The target is under 5 ms for one design. The NumPy reference's time for the
//! same design is printed by `benches/crossover.py`. Run with
//! `cargo bench --bench crossover`; see `benches/README.md`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};

use bikerider::crossover::{
    design_gains, design_on, handling_quality, CrossoverProperties, LoopPlant,
};
use bikerider::WhippleModel;

fn crossover(c: &mut Criterion) {
    let model = WhippleModel::benchmark();
    let p = CrossoverProperties::default();
    // Checked outside the timed loops: HumanControl's kδ at 5 m/s within 1 %.
    let gains = design_gains(&model, 5.0, &p).expect("design at 5 m/s");
    assert!((gains.delta / 46.5457 - 1.0).abs() < 0.01, "{gains:?}");

    let mut group = c.benchmark_group("crossover");
    group
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4))
        .sample_size(30);
    group.bench_function("design_gains", |b| {
        b.iter(|| design_gains(&model, black_box(5.0), &p).unwrap())
    });
    group.bench_function("handling_quality", |b| {
        b.iter(|| {
            let plant = LoopPlant::new(&model, black_box(5.0), &p).unwrap();
            let gains = design_on(&plant, &p).unwrap();
            handling_quality(&plant, &gains, &[1.0]).unwrap()
        })
    });
    group.finish();
}

criterion_group!(benches, crossover);
criterion_main!(benches);
