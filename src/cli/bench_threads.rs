//! `prrt bench --only threads`: how much faster the simulator's reference batch runs on
//! `--threads` workers than on one, plain and pinned (`crate::pool`), and where the rest went.
//! Each round runs the batch on one thread (also at the next narrower copy of the simulator's
//! lane loops, `crate::sim::stages::simd`), then on each pool, then each shard alone on one
//! thread, so every ratio is taken within a round and the host's swings between rounds cancel.
//! Side by side, a shard slower than alone while its thread's CPU time equals its wall time was
//! not kept waiting by prrt: its CPU ran slower. Each round also times the pinned pool's shards
//! alone on their own CPUs, and one shard on every CPU: the first tells whether side by side
//! slows a CPU down (shared caches, memory, a shared core), the second whether the CPUs simply
//! run at different speeds at the time, which a batch cut in equal shards waits out. Shards run
//! on one worker, one after the other, mean the second worker did not get a CPU in time
//! (docs/BENCHMARKS.md, "Two threads" and "Whole vectors").

use super::bench::{Args, spread};
use crate::scenario::load_vehicle;
use crate::sim::reference::{BODIES, ReferenceBatch, STEPS, command};
use crate::sim::stages::simd::{self, Simd};
use crate::sim::{BatchRunner, ShardTime};
use std::fmt::Write;
use std::path::Path;
use std::time::Instant;

/// What one round measured on one pool, as ratios and times.
#[derive(Default)]
struct Pooled {
    speedup: f64,
    side_over_alone: f64,
    cpu_over_wall: f64,
    dispatch: f64,
    cold_dispatch: f64,
    /// 1 when every shard of the timed run ran on one worker, one after the other.
    one_worker: f64,
    /// 1 when every shard of the timed run started on one CPU.
    one_cpu: f64,
    /// Pinned pool only: the slowest shard's time side by side over its own time alone on the
    /// same CPU.
    side_over_own: Option<f64>,
}

struct Round {
    bound: f64,
    /// The same shard alone on each of the pinned workers' CPUs: the slowest time over the
    /// fastest.
    cpu_spread: f64,
    one_thread_rate: f64,
    /// One thread's time at the next narrower copy of the lane loops over its time at the
    /// current one, where there is a narrower one.
    over_narrower: Option<f64>,
    pools: [Pooled; 2],
}

/// The two pools, plain and pinned, with the runner each uses; and a pool of one on each of the
/// pinned workers' CPUs.
struct Pools {
    one: rayon::ThreadPool,
    many: [(rayon::ThreadPool, BatchRunner); 2],
    single: BatchRunner,
    on_cpu: Vec<(rayon::ThreadPool, BatchRunner)>,
}

const POOL_NAMES: [&str; 2] = ["plain", "pinned"];

pub(super) fn threads(a: &Args, root: &Path, out: &mut String) -> super::CliResult {
    let refused = |e: rayon::ThreadPoolBuildError| super::bad_arg("--threads", e.to_string());
    let pool = |threads, pinned| crate::pool::build(threads, pinned).map_err(refused);
    let _ = writeln!(
        out,
        "threads: the reference batch ({BODIES} bodies x {STEPS} steps, very_rough) on 1 thread and on {} (plain and pinned pools), {} rounds",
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
        let runner = || BatchRunner::new(b.model.clone());
        let pinned = pool(a.threads, true)?;
        // The CPU each pinned worker holds (in worker order), as the pool's start handler chose it.
        let mut on_cpu = Vec::new();
        for allowed in pinned.broadcast(|_| crate::pool::allowed_cpus()) {
            let [cpu] = allowed[..] else { continue };
            let one = crate::pool::build_on(cpu).map_err(refused)?;
            on_cpu.push((one, runner()));
        }
        let mut pools = Pools {
            one: pool(1, false)?,
            many: [(pool(a.threads, false)?, runner()), (pinned, runner())],
            single: runner(),
            on_cpu,
        };
        let rounds: Vec<Round> = (0..a.rounds).map(|_| round(&b, &mut pools)).collect();
        report(out, &name.to_uppercase(), &rounds);
    }
    Ok(())
}

/// The copy of the lane loops one below the current one, if any.
fn narrower() -> Option<Simd> {
    Simd::ALL.into_iter().rev().find(|&l| l < simd::current())
}

fn report(out: &mut String, label: &str, rounds: &[Round]) {
    let line = |out: &mut String, what: &str, v: Vec<f64>, scale: f64, decimals: usize| {
        let _ = writeln!(out, "threads {label:<5} {what}: {}", spread(&v, scale, decimals));
    };
    line(
        out,
        "one thread, M wheel-steps per second",
        rounds.iter().map(|r| r.one_thread_rate).collect(),
        1e-6,
        2,
    );
    let over: Vec<f64> = rounds.iter().filter_map(|r| r.over_narrower).collect();
    if let Some(narrower) = narrower() {
        line(
            out,
            &format!(
                "one thread, {} lane loops' speed-up over {}'s",
                simd::current().name(),
                narrower.name()
            ),
            over,
            1.0,
            3,
        );
    }
    let bound = rounds.iter().map(|r| r.bound).collect();
    line(
        out,
        "the most the workers could give: one thread's time over the slowest shard's alone",
        bound,
        1.0,
        3,
    );
    if rounds.iter().all(|r| r.cpu_spread > 0.0) {
        line(
            out,
            "the same shard alone on each worker's CPU, the slowest CPU's time over the fastest's",
            rounds.iter().map(|r| r.cpu_spread).collect(),
            1.0,
            3,
        );
    }
    for (k, kind) in POOL_NAMES.iter().enumerate() {
        let col = |f: fn(&Pooled) -> f64| rounds.iter().map(|r| f(&r.pools[k])).collect::<Vec<f64>>();
        let rows: [(&str, Vec<f64>, f64, usize); 5] = [
            ("speed-up, one thread's time over theirs", col(|p| p.speedup), 1.0, 3),
            (
                "the slowest shard's time side by side over the slowest one's alone",
                col(|p| p.side_over_alone),
                1.0,
                3,
            ),
            (
                "the shards' thread CPU time over their wall time",
                col(|p| p.cpu_over_wall),
                1.0,
                3,
            ),
            (
                "the pool's start and join (their time less the slowest shard's), us",
                col(|p| p.dispatch),
                1e6,
                1,
            ),
            (
                "the same after the pool slept (the round's first run on it), us",
                col(|p| p.cold_dispatch),
                1e6,
                1,
            ),
        ];
        for (what, v, scale, decimals) in rows {
            line(out, &format!("{kind} pool, {what}"), v, scale, decimals);
        }
        let own: Vec<f64> = rounds.iter().filter_map(|r| r.pools[k].side_over_own).collect();
        if own.len() == rounds.len() {
            line(
                out,
                &format!("{kind} pool, the slowest shard's time side by side over its own alone on its CPU"),
                own,
                1.0,
                3,
            );
        }
        let share =
            |f: fn(&Pooled) -> f64| 100.0 * rounds.iter().map(|r| f(&r.pools[k])).sum::<f64>() / rounds.len() as f64;
        let _ = writeln!(
            out,
            "threads {label:<5} {kind} pool, runs whose shards all ran on one worker, one after the other: {:.1} %; all started on one CPU: {:.1} %",
            share(|p| p.one_worker),
            share(|p| p.one_cpu)
        );
    }
}

/// One round: the whole batch on one thread, the whole batch on each pool, then each of the
/// shards alone on one thread. Each is run twice and timed the second time, when the pool's
/// workers are awake as they are in a plan's back-to-back batches; a pool's first run shows
/// what waking them costs. A pool's speed-up is exactly the bound, over its slow-down side by
/// side, over one plus the dispatch's share of its slowest shard.
fn round(b: &ReferenceBatch, p: &mut Pools) -> Round {
    // Timed on a worker of the pool, as the planner, which runs on one, calls the runner: the
    // worker takes a shard itself and the time holds no hand-over from outside the pool.
    let run = |pool: &rayon::ThreadPool, runner: &mut BatchRunner, from: usize, n: usize| {
        let (starts, frictions) = (&b.starts[from..from + n], &b.frictions[from..from + n]);
        let wall = pool.install(|| {
            let t = Instant::now();
            std::hint::black_box(runner.run(starts, frictions, command(), STEPS, None));
            t.elapsed().as_secs_f64()
        });
        (
            wall,
            wall - runner.last_shards().iter().map(|s| s.wall_seconds).fold(0.0, f64::max),
        )
    };
    // A shard alone on a pool of one: run twice, timed the second time by the shard's own clock.
    let alone = |pool: &rayon::ThreadPool, runner: &mut BatchRunner, from: usize, n: usize| {
        run(pool, runner, from, n);
        run(pool, runner, from, n);
        runner.last_shards()[0].wall_seconds
    };
    run(&p.one, &mut p.single, 0, BODIES);
    let (whole, _) = run(&p.one, &mut p.single, 0, BODIES);
    let over_narrower = narrower().map(|level| {
        let now = simd::current();
        simd::limit(level);
        run(&p.one, &mut p.single, 0, BODIES);
        let (narrow, _) = run(&p.one, &mut p.single, 0, BODIES);
        simd::limit(now);
        narrow / whole
    });
    let mut pooled: [(Pooled, Vec<ShardTime>); 2] = Default::default();
    for ((pool, runner), (out, shards)) in p.many.iter_mut().zip(pooled.iter_mut()) {
        let (_, cold_dispatch) = run(pool, runner, 0, BODIES);
        let (together, dispatch) = run(pool, runner, 0, BODIES);
        *shards = runner.last_shards().to_vec();
        let all_one = |f: fn(&ShardTime) -> Option<usize>| {
            let first = shards.first().and_then(f);
            (first.is_some() && shards.iter().all(|s| f(s) == first)) as u8 as f64
        };
        let (cpu, wall) = shards
            .iter()
            .fold((0.0, 0.0), |(c, w), s| (c + s.cpu_seconds, w + s.wall_seconds));
        *out = Pooled {
            speedup: whole / together,
            cpu_over_wall: cpu / wall,
            dispatch,
            cold_dispatch,
            one_worker: all_one(|s| s.worker),
            one_cpu: all_one(|s| s.cpu),
            ..Pooled::default()
        };
    }
    // Both pools cut the batch the same way (one shard per worker, in order).
    let (mut from, mut slowest_alone) = (0, 0.0f64);
    for s in &pooled[0].1 {
        slowest_alone = slowest_alone.max(alone(&p.one, &mut p.single, from, s.bodies));
        from += s.bodies;
    }
    // The pinned pool's shard k alone on worker k's CPU, and the first shard on every CPU.
    let (mut from, mut own) = (0, Vec::new());
    let (mut fastest, mut slowest) = (f64::INFINITY, 0.0f64);
    let first = pooled[1].1.first().map_or(0, |s| s.bodies);
    for (s, (one, runner)) in pooled[1].1.iter().zip(p.on_cpu.iter_mut()) {
        own.push((s.wall_seconds, alone(one, runner, from, s.bodies)));
        let t = alone(one, runner, 0, first);
        (fastest, slowest) = (fastest.min(t), slowest.max(t));
        from += s.bodies;
    }
    // The shard the batch waited for, against itself alone on its CPU (where every shard had one).
    let side_over_own = match own.iter().copied().max_by(|a, b| a.0.total_cmp(&b.0)) {
        Some((side, alone)) if own.len() == pooled[1].1.len() => Some(side / alone),
        _ => None,
    };
    let cpu_spread = if own.len() > 1 { slowest / fastest } else { 0.0 };
    let mut pools = pooled.map(|(mut out, shards)| {
        let slowest_side = shards.iter().map(|s| s.wall_seconds).fold(0.0, f64::max);
        out.side_over_alone = slowest_side / slowest_alone;
        out
    });
    pools[1].side_over_own = side_over_own;
    Round {
        bound: whole / slowest_alone,
        cpu_spread,
        one_thread_rate: b.wheel_steps(BODIES) as f64 / whole,
        over_narrower,
        pools,
    }
}
