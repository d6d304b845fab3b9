//! `prrt fit` cost: one evaluation replays every training log, so a fit's time is its
//! evaluations (400 by default) times this. 100 logs of 10 s on `fig2_slope` (each a drive
//! with a steering change every 2 s, the rhythm of pRRT's extensions), on 1 and 2 threads.

use criterion::{Criterion, criterion_group, criterion_main};
use prrt::control::DriveCommand;
use prrt::fit::{Group, Track, residuals};
use prrt::scenario::load_scenario;
use prrt::sim::{BodyState, SimModel, SimWorld};
use std::path::Path;

const LOGS: usize = 100;
const SECONDS: f64 = 10.0;

/// Start lanes 2 to 4.5 m either side of the mound's axis.
fn lane(i: usize) -> f64 {
    let y = 2.0 + 2.5 * (i / 2) as f64 / (LOGS / 2) as f64;
    if i.is_multiple_of(2) { y } else { -y }
}

/// Every body must drive all its steps, or the figure would count steps that cost nothing.
fn all_survive(g: &Group) -> bool {
    let model = std::sync::Arc::new(SimModel::from_loaded(&g.loaded));
    let mut world = SimWorld::new(model.clone());
    let states: Vec<BodyState> = g
        .tracks
        .iter()
        .map(|t| BodyState::at_rest(&model, t.start.0, t.start.1, t.start.2))
        .collect();
    let frictions: Vec<f64> = g.tracks.iter().map(|t| t.friction).collect();
    world.load(&states, &frictions, g.tracks[0].commands[0]);
    for s in 0..g.tracks[0].commands.len() {
        for (i, t) in g.tracks.iter().enumerate() {
            world.command_body(i, t.commands[s]);
        }
        world.step();
    }
    (0..g.tracks.len()).all(|i| world.state(i).health.failure.is_none())
}

fn group() -> Group {
    let loaded = load_scenario(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/fig2_slope.ron")).unwrap();
    let dt = loaded.scenario.simulator.step;
    let steps = (SECONDS / dt).round() as usize;
    let tracks = (0..LOGS)
        .map(|i| {
            // S-curves: +-0.1 1/m alternating every 2 s, 8 m at 0.8 m/s, clear of the mound.
            let commands = (0..steps)
                .map(|s| DriveCommand {
                    v: 0.8,
                    curvature: if ((s as f64 * dt / 2.0) as usize + i).is_multiple_of(2) {
                        0.1
                    } else {
                        -0.1
                    },
                })
                .collect();
            let checks = (1..=(SECONDS * 10.0) as usize)
                .map(|k| (k * steps / 100, k as f64 * 0.1, 0.0))
                .collect();
            Track {
                start: (1.0, lane(i), 0.0),
                friction: 0.2 + 0.6 * i as f64 / LOGS as f64,
                commands,
                checks,
            }
        })
        .collect();
    Group {
        loaded,
        files: Vec::new(),
        tracks,
    }
}

fn bench(c: &mut Criterion) {
    let groups = [group()];
    assert!(all_survive(&groups[0]), "a benchmark body failed");
    let vehicle = groups[0].loaded.vehicle.clone();
    let mut g = c.benchmark_group("fit_evaluation_100_logs_of_10s");
    g.sample_size(10);
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        g.bench_function(format!("{threads}_threads"), |b| {
            b.iter(|| pool.install(|| residuals(&vehicle, &groups)))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
