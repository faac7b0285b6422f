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
//! * `design/<plant>` — the rider's LQ preview design alone;
//! * `metrics/nonlinear_whipple/rk4_10ms` — the nonlinear Whipple bicycle at its
//!   default step (the rider's 10 ms), RK4 with the pitch solved at every stage;
//!   after the Criterion groups the run prints it beside the nonlinear extended
//!   plant and the linear Whipple plant (rk4 at 1 ms and exact at 10 ms), timed
//!   back to back in one run, and their ratios.
//!
//! * `crossover/<plant>/<rider>` — the cosine lane change (2 m over 20 m) at
//!   5 m/s, metrics only, rk4 at 1 ms, on the Whipple and detailed plants,
//!   ridden by the crossover rider of Hess, Moore & Hubbard (2012) (HumanControl's
//!   benchmark gains at 5 m/s) and by the paper's rider; after the group the
//!   run prints both timed back to back and the crossover / paper ratio
//!   (`cargo bench --bench simulate -- crossover`).
//!
//! Run with `cargo bench --bench simulate`; `benches/README.md` has the figures.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};

use std::sync::Arc;
use std::time::Instant;

use bikerider::closed_loop::config::NONLINEAR_PLANT_STEP;
use bikerider::closed_loop::{self, ClosedLoop, InternalModel, Plant, SimulationConfig};
use bikerider::crossover::{CrossoverGains, CrossoverProperties};
use bikerider::integrate::Integrator;
use bikerider::models::nonlinear::{
    NonlinearExtended, NonlinearPlant, NonlinearWhipple, SpeedMode,
};
use bikerider::models::torso::{split_torso, TorsoParameters};
use bikerider::models::{DetailedModel, ExtendedModel};
use bikerider::montecarlo::manoeuvre::{build_named, Kind};
use bikerider::params::WhippleParameters;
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

/// The nonlinear Whipple bicycle's curve entry at its default step, and the
/// ratios to the linear Whipple plant's timed in the same run.
fn nonlinear(c: &mut Criterion) {
    let internal = WhippleModel::benchmark();
    let path = Path::curve_entry(20.0, 10.0, 15.0, false, SPEED * 16.0).expect("path");
    let rider = RiderProperties::default();
    let rider_design = design(&internal, &rider, SPEED).expect("design");
    let bike: Arc<dyn NonlinearPlant> = Arc::new(NonlinearWhipple::benchmark());
    let torso = TorsoParameters::default_rider();
    let with_torso: Arc<dyn NonlinearPlant> = Arc::new(
        NonlinearExtended::new(
            split_torso(&WhippleParameters::benchmark(), &torso).expect("split"),
            torso,
            SpeedMode::Held,
        )
        .expect("plant"),
    );
    let prepared = |plant: Plant<'_>, integrator: Integrator, step: f64| {
        ClosedLoop::build(
            plant,
            Some((&rider_design, &rider)),
            &path,
            &config(integrator, step),
        )
        .expect("prepared loop")
    };
    let runs = [
        (
            "nonlinear_whipple/rk4_10ms",
            prepared(
                Plant::Nonlinear(&bike),
                Integrator::Rk4,
                NONLINEAR_PLANT_STEP,
            ),
        ),
        (
            "nonlinear_extended/rk4_10ms",
            prepared(
                Plant::Nonlinear(&with_torso),
                Integrator::Rk4,
                NONLINEAR_PLANT_STEP,
            ),
        ),
        (
            "whipple/rk4",
            prepared(Plant::Linear(&internal), Integrator::Rk4, 0.001),
        ),
        (
            "whipple/exact_10ms",
            prepared(Plant::Linear(&internal), Integrator::Exact, 0.01),
        ),
    ];
    let mut group = c.benchmark_group("metrics");
    group
        .measurement_time(Duration::from_secs(4))
        .sample_size(30);
    group.bench_function(runs[0].0, |b| {
        b.iter(|| black_box(&runs[0].1).run_metrics().expect("run"))
    });
    group.finish();

    // Back to back, interleaved, the best of several rounds of each.
    let mut best = [f64::INFINITY; 4];
    for _ in 0..7 {
        for (k, (_, run)) in runs.iter().enumerate() {
            let start = Instant::now();
            for _ in 0..5 {
                black_box(run.run_metrics().expect("run"));
            }
            best[k] = best[k].min(start.elapsed().as_secs_f64() / 5.0);
        }
    }
    println!("\ncurve entry, 17.5 s, metrics only, one core (best of 7 rounds of 5):");
    for ((name, _), time) in runs.iter().zip(best) {
        println!(
            "  {name:<28} {:8.3} ms   nonlinear / this = {:6.2}",
            1e3 * time,
            best[0] / time
        );
    }
}

/// The lane change ridden by the crossover rider and by the paper's rider on
/// the same plant and path, and their ratio timed in the same run.
fn crossover(c: &mut Criterion) {
    const V: f64 = 5.0;
    let built = build_named(Kind::LaneChange, V, &[]).expect("lane change");
    let config = SimulationConfig {
        speed: V,
        duration: built.duration,
        ..Default::default()
    };
    let crossover = CrossoverProperties {
        // HumanControl's gains for the benchmark at 5 m/s.
        gains: Some(CrossoverGains {
            delta: 46.5457,
            roll_rate: -0.0522,
            roll: 12.6611,
            heading: 0.1849,
            lateral: 0.0959,
        }),
        ..CrossoverProperties::default()
    };
    let paper = RiderProperties::default();
    let internal = WhippleModel::benchmark();
    let paper_design = design(&internal, &paper, V).expect("design");
    let whipple = WhippleModel::benchmark();
    let detailed = DetailedModel::benchmark_with_rider();
    let mut runs = Vec::new();
    for (name, plant) in [
        ("whipple", &whipple as &dyn LinearModel),
        ("detailed", &detailed),
    ] {
        let gains = crossover.gains.expect("given");
        let by_crossover = ClosedLoop::build_crossover(
            Plant::Linear(plant),
            &crossover,
            gains,
            &built.path,
            &config,
        )
        .expect("crossover loop");
        let by_paper = ClosedLoop::build(
            Plant::Linear(plant),
            Some((&paper_design, &paper)),
            &built.path,
            &config,
        )
        .expect("paper loop");
        runs.push((format!("crossover/{name}/crossover"), by_crossover));
        runs.push((format!("crossover/{name}/lq_preview"), by_paper));
    }
    let mut group = c.benchmark_group("metrics");
    group
        .measurement_time(Duration::from_secs(3))
        .sample_size(20);
    for (name, run) in &runs {
        group.bench_function(name.as_str(), |b| {
            b.iter(|| black_box(run).run_metrics().expect("run"))
        });
    }
    group.finish();

    let mut best = vec![f64::INFINITY; runs.len()];
    for _ in 0..7 {
        for (k, (_, run)) in runs.iter().enumerate() {
            let start = Instant::now();
            for _ in 0..5 {
                black_box(run.run_metrics().expect("run"));
            }
            best[k] = best[k].min(start.elapsed().as_secs_f64() / 5.0);
        }
    }
    println!(
        "\nlane change, 2 m over 20 m at {V} m/s, {:.1} s, rk4 at 1 ms, metrics only, one core \
         (best of 7 rounds of 5):",
        built.duration
    );
    for pair in 0..runs.len() / 2 {
        let (crossover_time, paper_time) = (best[2 * pair], best[2 * pair + 1]);
        for k in [2 * pair, 2 * pair + 1] {
            println!("  {:<34} {:8.3} ms", runs[k].0, 1e3 * best[k]);
        }
        println!(
            "  {:<34} {:8.2}",
            "  crossover / lq_preview",
            crossover_time / paper_time
        );
    }
}

criterion_group!(benches, curve_entry, nonlinear, crossover);
criterion_main!(benches);
