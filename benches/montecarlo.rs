//! Criterion benchmarks of the Monte Carlo batch runner on the default study
//! (curve entry at 4 m/s, 17.5 s, 1 ms RK4 on the Whipple plant; perception
//! delay uniform on 0.05–0.4 s, neuromuscular frequency uniform on 15–40 rad/s,
//! bicycle masses ±10 %): one sample (draw, models, design, run) on one thread,
//! and a batch of 64 samples on all cores.
//!
//! Run with `cargo bench --bench montecarlo`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};

use bikerider::montecarlo::{run_batch, Study};

fn montecarlo(c: &mut Criterion) {
    let study = Study::parse(&Study::default_value()).expect("the default study parses");
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut group = c.benchmark_group("montecarlo");
    group
        .measurement_time(Duration::from_secs(10))
        .sample_size(10);
    let mut index = 0u64;
    group.throughput(Throughput::Elements(1));
    group.bench_function("one_sample", |b| {
        b.iter(|| {
            index += 1;
            run_batch(black_box(&study), 0, index, index + 1, Some(1), &[], 1)
        })
    });
    let batch = 64;
    group.throughput(Throughput::Elements(batch));
    group.bench_function(format!("batch_{batch}_threads_{threads}"), |b| {
        b.iter(|| run_batch(black_box(&study), 0, 0, batch, Some(threads), &[], 1))
    });
    group.finish();
}

criterion_group!(benches, montecarlo);
criterion_main!(benches);
