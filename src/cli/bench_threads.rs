//! `prrt bench --only threads`: how much faster the simulator's reference batch runs on
//! `--threads` workers than on one, and where the rest went. Each round runs the batch on one
//! thread, then on the workers, then each of their shards alone on one thread, so every ratio
//! is taken within a round and the host's swings between rounds cancel. Side by side, a shard
//! that is slower than alone while its thread's CPU time equals its wall time was not kept
//! waiting by prrt: its CPU ran slower (docs/BENCHMARKS.md, "Two threads").

use super::bench::{Args, spread};
use crate::scenario::load_vehicle;
use crate::sim::BatchRunner;
use crate::sim::reference::{BODIES, ReferenceBatch, STEPS, command};
use std::fmt::Write;
use std::path::Path;
use std::time::Instant;

/// What one round measured, as ratios and times.
struct Round {
    speedup: f64,
    bound: f64,
    side_over_alone: f64,
    cpu_over_wall: f64,
    dispatch: f64,
    cold_dispatch: f64,
    one_thread_rate: f64,
    /// 1 when every shard of the timed pooled run ran on one worker, one after the other.
    one_worker: f64,
    /// 1 when every shard of the timed pooled run started on one CPU.
    one_cpu: f64,
}

pub(super) fn threads(a: &Args, root: &Path, out: &mut String) -> super::CliResult {
    let one = super::worker_pool(Some(1))?;
    let many = super::worker_pool(Some(a.threads))?;
    let _ = writeln!(
        out,
        "threads: the reference batch ({BODIES} bodies x {STEPS} steps, very_rough) on 1 and {} threads, {} rounds",
        a.threads, a.rounds
    );
    for name in ["4wb", "6wrb"] {
        let vehicle = load_vehicle(&root.join(format!("scenarios/vehicles/{name}.ron")))?;
        let Some(b) = ReferenceBatch::new(&vehicle) else {
            return Err(super::bad_arg(
                "--only",
                format!("{name}: no start survives the reference run"),
            ));
        };
        // Made once: a runner builds its worlds on its first run, which no round should time.
        let mut runners = [BatchRunner::new(b.model.clone()), BatchRunner::new(b.model.clone())];
        let rounds: Vec<Round> = (0..a.rounds).map(|_| round(&b, &one, &many, &mut runners)).collect();
        let label = name.to_uppercase();
        let col = |f: fn(&Round) -> f64| rounds.iter().map(f).collect::<Vec<f64>>();
        let rows: [(&str, Vec<f64>, f64, usize); 7] = [
            ("speed-up, one thread's time over theirs", col(|r| r.speedup), 1.0, 3),
            (
                "the most they could give: one thread's time over the slowest shard's alone",
                col(|r| r.bound),
                1.0,
                3,
            ),
            (
                "side by side, the slowest shard's time over the slowest one's alone",
                col(|r| r.side_over_alone),
                1.0,
                3,
            ),
            (
                "side by side, the shards' thread CPU time over their wall time",
                col(|r| r.cpu_over_wall),
                1.0,
                3,
            ),
            (
                "the pool's start and join (their time less the slowest shard's), us",
                col(|r| r.dispatch),
                1e6,
                1,
            ),
            (
                "the same after the pool slept (the round's first run on it), us",
                col(|r| r.cold_dispatch),
                1e6,
                1,
            ),
            (
                "one thread, M wheel-steps per second",
                col(|r| r.one_thread_rate),
                1e-6,
                2,
            ),
        ];
        for (what, v, scale, decimals) in rows {
            let _ = writeln!(out, "threads {label:<5} {what}: {}", spread(&v, scale, decimals));
        }
        let share = |f: fn(&Round) -> f64| 100.0 * rounds.iter().map(f).sum::<f64>() / rounds.len() as f64;
        let _ = writeln!(
            out,
            "threads {label:<5} runs whose shards all ran on one worker, one after the other: {:.1} %; all started on one CPU: {:.1} %",
            share(|r| r.one_worker),
            share(|r| r.one_cpu)
        );
    }
    Ok(())
}

/// One round: the whole batch on one thread, the whole batch on the pool, then each of the
/// pool's shards alone on one thread. Each is run twice and timed the second time, when the
/// pool's workers are awake as they are in a plan's back-to-back batches; the pool's first run
/// shows what waking them costs. The speed-up is exactly the bound, over the slow-down side by
/// side, over one plus the dispatch's share of the slowest shard.
fn round(
    b: &ReferenceBatch,
    one: &rayon::ThreadPool,
    many: &rayon::ThreadPool,
    runners: &mut [BatchRunner; 2],
) -> Round {
    let [single, pooled] = runners;
    let run = |pool: &rayon::ThreadPool, runner: &mut BatchRunner, from: usize, n: usize| {
        let t = Instant::now();
        let r = pool.install(|| {
            runner.run(
                &b.starts[from..from + n],
                &b.frictions[from..from + n],
                command(),
                STEPS,
                None,
            )
        });
        std::hint::black_box(r);
        let wall = t.elapsed().as_secs_f64();
        (
            wall,
            wall - runner.last_shards().iter().map(|s| s.wall_seconds).fold(0.0, f64::max),
        )
    };
    run(one, single, 0, BODIES);
    let (whole, _) = run(one, single, 0, BODIES);
    let (_, cold_dispatch) = run(many, pooled, 0, BODIES);
    let (together, dispatch) = run(many, pooled, 0, BODIES);
    let all_one = |f: fn(&crate::sim::ShardTime) -> Option<usize>| {
        let mut it = pooled.last_shards().iter().map(f);
        let first = it.next().flatten();
        (first.is_some() && it.all(|x| x == first)) as u8 as f64
    };
    let (one_worker, one_cpu) = (all_one(|s| s.worker), all_one(|s| s.cpu));
    let (mut from, mut slowest_alone, mut slowest_side, mut cpu, mut wall) = (0, 0.0f64, 0.0f64, 0.0, 0.0);
    for s in pooled.last_shards() {
        run(one, single, from, s.bodies);
        run(one, single, from, s.bodies);
        slowest_alone = slowest_alone.max(single.last_shards()[0].wall_seconds);
        slowest_side = slowest_side.max(s.wall_seconds);
        (cpu, wall, from) = (cpu + s.cpu_seconds, wall + s.wall_seconds, from + s.bodies);
    }
    Round {
        speedup: whole / together,
        bound: whole / slowest_alone,
        side_over_alone: slowest_side / slowest_alone,
        cpu_over_wall: cpu / wall,
        dispatch,
        cold_dispatch,
        one_thread_rate: b.wheel_steps(BODIES) as f64 / whole,
        one_worker,
        one_cpu,
    }
}
