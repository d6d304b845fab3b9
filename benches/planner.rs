//! Planner benchmarks (criterion): build time on the paper's ATRV-Jr scenarios (pRRT with
//! N = 32 and RRT), six_discs time to first solution, and nearest-node lookups. `prrt bench`
//! reports the same figures as medians over seeds.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use prrt::planner::index::NodeIndex;
use prrt::planner::{Overrides, plan};
use prrt::scenario::{Algorithm, load_scenario};
use std::path::Path;

fn scenario(rel: &str) -> prrt::scenario::Loaded {
    load_scenario(&Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)).unwrap()
}

fn build_times(c: &mut Criterion) {
    let mut g = c.benchmark_group("plan");
    g.sample_size(20);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    for name in ["atrv_test1", "atrv_test2", "atrv_test3"] {
        let l = scenario(&format!("scenarios/{name}.ron"));
        for (alg, label) in [(Algorithm::Prrt, "pRRT N=32"), (Algorithm::Rrt, "RRT")] {
            let o = Overrides {
                algorithm: Some(alg),
                particles: Some(32),
                ..Default::default()
            };
            g.bench_function(BenchmarkId::new(name, label), |b| {
                b.iter(|| pool.install(|| plan(&l, &o)))
            });
        }
    }
    let l = scenario("scenarios/bench/six_discs.ron");
    let single = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    g.bench_function("six_discs first solution", |b| {
        b.iter(|| single.install(|| plan(&l, &Overrides::default())))
    });
    g.finish();
}

/// Tree growth at equal work (a fixed number of iterations, goal test off): compares planner
/// versions whose random streams differ, where time to a first solution would compare trees.
fn growth(c: &mut Criterion) {
    let mut g = c.benchmark_group("growth");
    g.sample_size(20);
    let runs = [
        (
            "scenarios/bench/six_discs.ron",
            "six_discs RRT 3000 iterations",
            3000,
            1,
        ),
        ("scenarios/atrv_test3.ron", "atrv_test3 pRRT N=32 60 iterations", 60, 2),
    ];
    for (rel, label, iterations, threads) in runs {
        let mut l = scenario(rel);
        l.scenario.planner.mode = prrt::scenario::Mode::Anytime;
        l.scenario.planner.budget = prrt::scenario::Budget {
            iterations: Some(iterations),
            nodes: None,
            seconds: None,
        };
        let o = Overrides {
            particles: Some(32),
            disable_goal: true,
            ..Default::default()
        };
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        g.bench_function(label, |b| b.iter(|| pool.install(|| plan(&l, &o))));
    }
    g.finish();
}

fn nearest(c: &mut Criterion) {
    let mut g = c.benchmark_group("nearest");
    for n in [10_000usize, 100_000] {
        let (idx, qs) = NodeIndex::random(n, 100.0, 1000, 1);
        g.bench_function(BenchmarkId::new("1000 queries", n), |b| {
            b.iter(|| qs.iter().map(|q| idx.nearest(q).map_or(0, |r| r.0)).sum::<u32>())
        });
    }
    g.finish();
}

criterion_group!(benches, build_times, growth, nearest);
criterion_main!(benches);
