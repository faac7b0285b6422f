//! Criterion benchmarks of the closed loop on the default curve entry (20 m
//! straight, 10 m clothoid, R = 15 m left, 4 m/s, until 10 s after the arc
//! begins = 17.5 s; rider 10 ms, delay 0.1 s with prediction, preview 2 s):
//!
//! * `metrics/<plant>/<integrator>` — a prepared loop (design, step map and
//!   curvature profile built once) run keeping only the metrics, at 1 ms; and
//!   `metrics/<plant>/exact_10ms` with the exact integrator at a 10 ms step:
//!   what a Monte Carlo study pays per sample;
//! * `full/<plant>/rk4` — `closed_loop::simulate`: the rider designed inside
//!   the run and every step recorded, what `bikerider.simulate` pays;
//! * `design/<plant>` — the rider's LQ preview design alone.
//!
//! Run with `cargo bench --bench simulate`; `benches/README.md` has the figures.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};

use bikerider::closed_loop::{self, ClosedLoop, InternalModel, SimulationConfig};
use bikerider::integrate::Integrator;
use bikerider::models::{DetailedModel, ExtendedModel};
use bikerider::path::Path;
use bikerider::rider::{design, RiderProperties};
use bikerider::{LinearModel, WhippleModel};

const SPEED: f64 = 4.0;

fn plants() -> Vec<Box<dyn LinearModel>> {
    vec![
        Box::new(WhippleModel::benchmark()),
        Box::new(ExtendedModel::benchmark_with_rider()),
        Box::new(DetailedModel::benchmark_with_rider()),
    ]
}

fn config(integrator: Integrator, plant_step: f64) -> SimulationConfig {
    SimulationConfig {
        speed: SPEED,
        duration: 30.0 / SPEED + 10.0,
        integrator,
        plant_step,
        ..Default::default()
    }
}

fn curve_entry(c: &mut Criterion) {
    let internal = WhippleModel::benchmark();
    let path = Path::curve_entry(20.0, 10.0, 15.0, false, SPEED * 16.0).expect("path");
    let rider = RiderProperties::default();
    let rider_design = design(&internal, &rider, SPEED).expect("design");
    let mut group = c.benchmark_group("metrics");
    group
        .measurement_time(Duration::from_secs(4))
        .sample_size(30);
    for plant in plants() {
        let cases = [
            (Integrator::Rk4, 0.001, "rk4"),
            (Integrator::Trapezoidal, 0.001, "trapezoidal"),
            (Integrator::Exact, 0.001, "exact"),
            (Integrator::Exact, 0.01, "exact_10ms"),
        ];
        for (integrator, step, label) in cases {
            let run = ClosedLoop::new(
                plant.as_ref(),
                &rider_design,
                &rider,
                &path,
                &config(integrator, step),
            )
            .expect("prepared loop");
            group.bench_function(format!("{}/{label}", plant.name()), |b| {
                b.iter(|| black_box(&run).run_metrics().expect("run"))
            });
        }
    }
    group.finish();

    let mut group = c.benchmark_group("full");
    group
        .measurement_time(Duration::from_secs(4))
        .sample_size(20);
    for plant in plants() {
        let config = config(Integrator::Rk4, 0.001);
        group.bench_function(format!("{}/rk4", plant.name()), |b| {
            b.iter(|| {
                closed_loop::simulate(
                    black_box(plant.as_ref()),
                    InternalModel::Given(&internal),
                    &rider,
                    &path,
                    &config,
                    1,
                    &mut || false,
                )
                .expect("run")
            })
        });
    }
    group.finish();

    let mut group = c.benchmark_group("design");
    group
        .measurement_time(Duration::from_secs(3))
        .sample_size(20);
    for plant in plants() {
        let own = WhippleModel::new(plant.whipple_reduction()).expect("reduction");
        group.bench_function(plant.name(), |b| {
            b.iter(|| design(black_box(&own), &rider, SPEED).expect("design"))
        });
    }
    group.finish();
}

criterion_group!(benches, curve_entry);
criterion_main!(benches);
