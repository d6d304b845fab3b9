//! Internal simulator throughput: wheel-steps per second for a Monte Carlo batch of 32 bodies
//! on `very_rough` terrain, 4WB and 6WRB, on 1 and 2 threads; and half the batch on one thread,
//! which is one thread's shard of the two-thread run without the host's share: the whole batch
//! over the half batch on one thread is the most two threads can give (docs/BENCHMARKS.md).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use prrt::control::DriveCommand;
use prrt::scenario::{SimulatorConfig, load_vehicle};
use prrt::sim::{BatchRunner, BodyState, SimModel};
use prrt::terrain::Terrain;
use prrt::terrain::generate::{GeneratedTerrain, Layer, generate};
use std::path::Path;
use std::sync::Arc;

const BODIES: usize = 32;
const STEPS: u64 = 200;

fn setup(name: &str) -> (Arc<SimModel>, Vec<BodyState>, Vec<f64>) {
    let spec = GeneratedTerrain {
        size: (20.0, 20.0),
        resolution: 0.05,
        origin: (0.0, 0.0),
        seed: Some(1),
        layers: vec![Layer::VeryRough],
    };
    let terrain = Arc::new(Terrain::new(generate(&spec, 1)));
    let vehicle =
        load_vehicle(&Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/vehicles/{name}.ron"))).unwrap();
    let model = Arc::new(SimModel::new(&vehicle, terrain, vec![], SimulatorConfig::default()));
    let frictions: Vec<f64> = (0..BODIES)
        .map(|i| 0.3 + 0.6 * i as f64 / (BODIES - 1) as f64)
        .collect();
    // Find a start from which every body survives the run, so every counted step is simulated.
    for k in 0..400 {
        let (x, y) = (2.0 + (k % 20) as f64 * 0.8, 2.0 + (k / 20) as f64 * 0.8);
        let starts = vec![BodyState::at_rest(&model, x, y, 0.0); BODIES];
        let end = BatchRunner::new(model.clone())
            .run(&starts, &frictions, command(), STEPS, None)
            .states;
        if end
            .iter()
            .all(|s| s.health.failure.is_none() && s.health.steps == STEPS)
        {
            return (model, starts, frictions);
        }
    }
    panic!("no start on the terrain survives {STEPS} steps");
}

fn command() -> DriveCommand {
    DriveCommand {
        v: 0.7,
        curvature: 0.05,
    }
}

fn throughput(c: &mut Criterion) {
    let mut group = c.benchmark_group("internal simulator");
    for name in ["4wb", "6wrb"] {
        let (model, starts, frictions) = setup(name);
        let wheels = model.vehicle.wheels.len() as u64;
        group.throughput(Throughput::Elements(BODIES as u64 * wheels * STEPS));
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let mut runner = BatchRunner::new(model.clone());
            group.bench_function(
                format!("{name} batch {BODIES} x {STEPS} steps, {threads} thread(s)"),
                |b| b.iter(|| pool.install(|| runner.run(&starts, &frictions, command(), STEPS, None))),
            );
        }
        let half = BODIES / 2;
        group.throughput(Throughput::Elements(half as u64 * wheels * STEPS));
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let mut runner = BatchRunner::new(model.clone());
        group.bench_function(format!("{name} half batch {half} x {STEPS} steps, 1 thread"), |b| {
            b.iter(|| pool.install(|| runner.run(&starts[..half], &frictions[..half], command(), STEPS, None)))
        });
    }
    group.finish();
}

criterion_group!(benches, throughput);
criterion_main!(benches);
