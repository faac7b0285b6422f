//! Criterion benchmarks of the closed loop: one curve entry with the defaults
//! (docs/rider.rst, "Paths and manoeuvres": 20 m straight, 10 m clothoid, R = 15 m left, 4 m/s, until 10 s
//! after the arc begins = 17.5 s; plant step 1 ms, rider 10 ms, delay 0.1 s,
//! preview 2 s) per plant and integrator, the rider designed inside the run.
//!
//! Run with `cargo bench --bench simulate`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};

use bikerider::integrate::Integrator;
use bikerider::models::{DetailedModel, ExtendedModel};
use bikerider::path::Path;
use bikerider::rider::RiderProperties;
use bikerider::simulate::{simulate, SimulationConfig};
use bikerider::{LinearModel, WhippleModel};

const SPEED: f64 = 4.0;

fn curve_entry(c: &mut Criterion) {
    let internal = WhippleModel::benchmark();
    let plants: Vec<Box<dyn LinearModel>> = vec![
        Box::new(WhippleModel::benchmark()),
        Box::new(ExtendedModel::benchmark_with_rider()),
        Box::new(DetailedModel::benchmark_with_rider()),
    ];
    let path = Path::curve_entry(20.0, 10.0, 15.0, false, SPEED * 16.0).expect("path");
    let rider = RiderProperties::default();
    let mut group = c.benchmark_group("curve_entry");
    group
        .measurement_time(Duration::from_secs(5))
        .sample_size(20);
    for plant in &plants {
        for integrator in [Integrator::Rk4, Integrator::Trapezoidal, Integrator::Exact] {
            let config = SimulationConfig {
                speed: SPEED,
                duration: 30.0 / SPEED + 10.0,
                integrator,
                ..Default::default()
            };
            // A plant the rider cannot measure (e.g. without a yaw-rate row yet)
            // is skipped rather than benchmarked as an error.
            if simulate(plant.as_ref(), &internal, &rider, &path, &config).is_err() {
                eprintln!(
                    "skipping {} / {}: not simulable",
                    plant.name(),
                    integrator.name()
                );
                continue;
            }
            group.bench_function(format!("{}/{}", plant.name(), integrator.name()), |b| {
                b.iter(|| {
                    simulate(
                        black_box(plant.as_ref()),
                        &internal,
                        &rider,
                        &path,
                        black_box(&config),
                    )
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, curve_entry);
criterion_main!(benches);
