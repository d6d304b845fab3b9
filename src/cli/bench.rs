//! `prrt bench`: planner figures as medians over seeds (build time of the paper's ATRV-Jr
//! scenarios, tree growth and first solution on `six_discs`, nearest-node lookups).

use crate::clock::process_cpu_seconds;
use crate::planner::index::NodeIndex;
use crate::planner::{Outcome, Overrides, Planner, Termination, plan};
use crate::scenario::{Algorithm, Loaded, load_scenario};
use crate::sim::stages::simd;
use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Seeds per figure (with --ompl-log: runs per planner).
    #[arg(long, default_value_t = 9)]
    pub seeds: u64,
    /// The first seed: the figures use seeds FIRST..FIRST+SEEDS-1.
    #[arg(long, value_name = "FIRST", default_value_t = 1)]
    pub first_seed: u64,
    /// Worker threads for pRRT's Monte Carlo batches.
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
    /// Folder holding scenarios/ (default: the scenarios built into prrt).
    #[arg(long)]
    pub root: Option<PathBuf>,
    /// Instead of the figures: run pRRT and RRT on --scenario, seeds 1..=--seeds, and write
    /// the runs in OMPL's benchmark log format (`ompl_benchmark_statistics.py FILE` loads it
    /// into Planner Arena's database).
    #[arg(long, value_name = "FILE")]
    pub ompl_log: Option<PathBuf>,
    /// The scenario --ompl-log benchmarks (default: the embedded default scenario).
    #[arg(long, requires = "ompl_log")]
    pub scenario: Option<PathBuf>,
    /// Run one group of figures only (default: all).
    #[arg(long, value_enum, conflicts_with = "ompl_log")]
    pub only: Option<Figure>,
    /// The planner setting of the ATRV-Jr figures: the scenarios' own, or the paper setting
    /// (ALGORITHM.md's defaults where the paper is silent; docs/BENCHMARKS.md).
    #[arg(long, value_enum, default_value_t = Setting::Scenario)]
    pub setting: Setting,
    /// Also write every run behind the figures to this CSV (figure, scenario, planner, seed,
    /// wall and CPU seconds, tree states, iterations, solved).
    #[arg(long, value_name = "FILE", conflicts_with = "ompl_log")]
    pub runs_csv: Option<PathBuf>,
    /// Rounds of the threads figure: each runs the batch on one thread, on --threads, and
    /// each of their shards alone.
    #[arg(long, default_value_t = 200)]
    pub rounds: usize,
}

impl Args {
    pub(super) fn last_seed(&self) -> u64 {
        self.first_seed.saturating_add(self.seeds - 1)
    }
}

/// The groups of figures `prrt bench` prints.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Figure {
    /// Build times of the paper's three ATRV-Jr tests, pRRT N = 32 and RRT.
    Atrv,
    /// The kinematic car of the OMPL comparison: first solution and tree growth.
    SixDiscs,
    /// Nearest-node lookups on random trees.
    Nearest,
    /// The simulator's reference batch on one thread and on --threads, interleaved, with
    /// what the host took (each shard side by side against alone, on its own CPU too; the same
    /// shard on each CPU; CPU time against wall).
    Threads,
}

/// The planner setting the ATRV-Jr figures are taken at.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Setting {
    /// The scenario files' own (goal bias 0.7, 2 m extensions: tuned for quick plans).
    Scenario,
    /// As close to the paper's setup as its text allows: first solution, 5 km/h, and where
    /// the paper is silent ALGORITHM.md's defaults (goal bias 0.05, 1 m extensions, N = 32).
    Paper,
}

impl Setting {
    fn describe(self) -> &'static str {
        match self {
            Setting::Scenario => "scenario files' own",
            Setting::Paper => "paper (goal bias 0.05, 1 m extensions, 5 km/h, N = 32, first solution)",
        }
    }

    fn apply(self, l: &mut Loaded) {
        if self == Setting::Paper {
            let p = &mut l.scenario.planner;
            p.goal_bias = PAPER_GOAL_BIAS;
            p.extend_length = PAPER_EXTEND_LENGTH;
            p.speed = crate::scenario::PAPER_SPEED;
            p.mode = crate::scenario::Mode::FirstSolution;
        }
    }
}

/// The paper setting's values (docs/BENCHMARKS.md gives the reasons).
pub const PAPER_GOAL_BIAS: f64 = 0.05;
pub const PAPER_EXTEND_LENGTH: f64 = 1.0;

/// The spread of `v` scaled by `scale`, as the docs quote figures: median, interquartile range
/// (linear interpolation), full range and count, to `decimals`.
pub(super) fn spread(v: &[f64], scale: f64, decimals: usize) -> String {
    let mut s: Vec<f64> = v.iter().map(|x| x * scale).collect();
    s.sort_by(f64::total_cmp);
    let q = |p: f64| {
        let k = p * (s.len().max(1) - 1) as f64;
        let (i, f) = (k.floor() as usize, k.fract());
        s.get(i).map_or(f64::NAN, |a| a + f * (s.get(i + 1).unwrap_or(a) - a))
    };
    let (lo, hi) = (
        s.first().copied().unwrap_or(f64::NAN),
        s.last().copied().unwrap_or(f64::NAN),
    );
    format!(
        "median {:.d$} (interquartile {:.d$}..{:.d$}, range {lo:.d$}..{hi:.d$}, n = {})",
        q(0.5),
        q(0.25),
        q(0.75),
        s.len(),
        d = decimals
    )
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Which copy of the simulator's lane loops the figures ran, and whether `--simd` held it below
/// the CPU's widest.
fn lane_loops() -> String {
    let (now, cpu) = (simd::current(), simd::available());
    let capped = if now < cpu {
        format!(", capped by --simd (the CPU has {})", cpu.name())
    } else {
        String::new()
    };
    let width = match now.lanes() {
        1 => "scalar".to_owned(),
        n => format!("{n} bodies an instruction"),
    };
    format!("simulator lane loops {} ({width}){capped}", now.name())
}

fn load(root: &Path, rel: &str) -> super::CliResult<Loaded> {
    Ok(load_scenario(&root.join(rel))?)
}

pub fn run(a: Args) -> super::CliResult {
    super::count_in("--seeds", usize::try_from(a.seeds).unwrap_or(usize::MAX), 1, 1000)?;
    super::count_in(
        "--first-seed",
        usize::try_from(a.first_seed).unwrap_or(usize::MAX),
        0,
        1 << 40,
    )?;
    super::count_in("--rounds", a.rounds, 1, 100_000)?;
    let pool = super::worker_pool(Some(a.threads))?;
    if let Some(file) = &a.ompl_log {
        return super::ompl_log::benchmark(&a, file, &pool);
    }
    super::writable("--runs-csv", a.runs_csv.as_deref())?;
    let root = a.root.clone().unwrap_or_else(|| PathBuf::from(crate::source::EMBEDDED));
    let mut out = String::new();
    let mut runs = Vec::new();
    let _ = writeln!(
        out,
        "prrt bench on {} ({}): seeds {}..={}, {} worker threads for pRRT; {}",
        crate::ipc::client::hostname(),
        super::ompl_log::cpu_info(),
        a.first_seed,
        a.last_seed(),
        a.threads,
        lane_loops()
    );
    let wanted = |f: Figure| a.only.is_none_or(|o| o == f);
    if wanted(Figure::Atrv) {
        atrv(&a, &root, &pool, &mut out, &mut runs)?;
    }
    if wanted(Figure::SixDiscs) {
        six_discs(&a, &root, &mut out, &mut runs)?;
    }
    if wanted(Figure::Nearest) {
        nearest(&mut out);
    }
    if wanted(Figure::Threads) {
        super::bench_threads::threads(&a, &root, &mut out)?;
    }
    print!("{out}");
    if let Some(file) = &a.runs_csv {
        let mut csv = String::from(RUNS_HEADER);
        csv.push('\n');
        for r in &runs {
            let _ = writeln!(
                csv,
                "{},{},{},{},{:.9},{:.9},{},{},{}",
                r.figure, r.scenario, r.planner, r.seed, r.wall, r.cpu, r.states, r.iterations, r.solved as u8
            );
        }
        crate::source::write_atomic(file, csv.as_bytes())
            .map_err(|err| super::bad_arg("--runs-csv", format!("cannot write {}: {err}", file.display())))?;
        println!("{} runs written to {}", runs.len(), file.display());
    }
    Ok(())
}

/// The header of `--runs-csv`: one row per planner run behind the figures.
const RUNS_HEADER: &str = "figure,scenario,planner,seed,wall_seconds,cpu_seconds,states,iterations,solved";

/// One planner run behind a figure.
struct RunRow {
    figure: &'static str,
    scenario: String,
    planner: &'static str,
    seed: u64,
    wall: f64,
    cpu: f64,
    states: u64,
    iterations: u64,
    solved: bool,
}

impl RunRow {
    fn of(
        figure: &'static str,
        scenario: &str,
        planner: &'static str,
        seed: u64,
        r: &crate::planner::Outcome,
        cpu: f64,
    ) -> RunRow {
        RunRow {
            figure,
            scenario: scenario.into(),
            planner,
            seed,
            wall: r.timing.build_seconds,
            cpu,
            states: r.stats.nodes,
            iterations: r.stats.iterations,
            solved: r.plan.is_some(),
        }
    }
}

/// Plan `l` once, timing wall and process CPU (the idle workers of other pools sleep, so
/// process CPU is the planner's).
fn timed_run(pool: &rayon::ThreadPool, l: &Loaded, o: &Overrides) -> (crate::planner::Outcome, f64) {
    timed(pool, || plan(l, o))
}

/// A planning run in `pool` with the CPU seconds it took.
fn timed(pool: &rayon::ThreadPool, run: impl FnOnce() -> Outcome + Send) -> (Outcome, f64) {
    let c0 = process_cpu_seconds();
    let r = pool.install(run);
    (r, process_cpu_seconds() - c0)
}

/// Iterations of the equal-work growth figure: about the tree the build before issue #17 grew
/// in the 1 s budget. In a fixed time a faster build grows a larger tree, whose every query
/// costs more, so the states-per-second figure alone understates a speed-up between builds.
const GROWTH_ITERATIONS: u64 = 50_000;

/// The paper's three §V tests, pRRT at N = 32 and RRT, at the scenarios' own setting or at
/// the paper setting (docs/BENCHMARKS.md).
fn atrv(a: &Args, root: &Path, pool: &rayon::ThreadPool, out: &mut String, runs: &mut Vec<RunRow>) -> super::CliResult {
    let _ = writeln!(out, "ATRV-Jr tests at the {} setting", a.setting.describe());
    let _ = writeln!(
        out,
        "{:<12} {:<6} {:>12} {:>12} {:>12} {:>8} {:>10} {:>10}",
        "scenario", "planner", "median (s)", "min (s)", "max (s)", "solved", "iterations", "nodes"
    );
    for name in ["atrv_test1", "atrv_test2", "atrv_test3"] {
        let mut l = load(root, &format!("scenarios/{name}.ron"))?;
        a.setting.apply(&mut l);
        for alg in [Algorithm::Prrt, Algorithm::Rrt] {
            let label = if alg == Algorithm::Prrt { "pRRT" } else { "RRT" };
            let (mut times, mut iterations, mut nodes, mut solved) = (Vec::new(), Vec::new(), Vec::new(), 0);
            for seed in a.first_seed..=a.last_seed() {
                let o = Overrides {
                    algorithm: Some(alg),
                    seed: Some(seed),
                    particles: Some(32),
                    ..Default::default()
                };
                let (r, cpu) = timed_run(pool, &l, &o);
                times.push(r.timing.build_seconds);
                iterations.push(r.stats.iterations as f64);
                nodes.push(r.stats.nodes as f64);
                solved += r.plan.is_some() as u64;
                runs.push(RunRow::of("atrv", name, label, seed, &r, cpu));
            }
            let (lo, hi) = (
                times.iter().cloned().fold(f64::INFINITY, f64::min),
                times.iter().cloned().fold(0.0, f64::max),
            );
            let _ = writeln!(
                out,
                "{name:<12} {label:<6} {:>12.4} {lo:>12.4} {hi:>12.4} {:>5}/{} {:>10} {:>10}",
                median(times),
                solved,
                a.seeds,
                median(iterations),
                median(nodes)
            );
        }
    }
    Ok(())
}

/// six_discs (kinematic car, one thread): time to first solution with the tree size then, and
/// growth with the goal disabled at a 1 s budget and to a fixed number of iterations.
fn six_discs(a: &Args, root: &Path, out: &mut String, runs: &mut Vec<RunRow>) -> super::CliResult {
    let single = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("one-thread pool");
    let l = load(root, "scenarios/bench/six_discs.ron")?;
    let (mut first, mut first_cpu, mut states) = (Vec::new(), Vec::new(), Vec::new());
    let (mut growth, mut fixed) = (Vec::new(), Vec::new());
    for seed in a.first_seed..=a.last_seed() {
        let o = Overrides {
            seed: Some(seed),
            ..Default::default()
        };
        let (r, cpu) = timed_run(&single, &l, &o);
        first.push(r.timing.build_seconds);
        first_cpu.push(cpu);
        states.push(r.stats.nodes as f64);
        runs.push(RunRow::of("first", "six_discs", "RRT", seed, &r, cpu));
        let o = Overrides {
            seed: Some(seed),
            disable_goal: true,
            budget_seconds: Some(1.0),
            ..Default::default()
        };
        let (r, cpu) = timed_run(&single, &l, &o);
        growth.push(r.stats.nodes as f64 / cpu);
        runs.push(RunRow::of("growth", "six_discs", "RRT", seed, &r, cpu));
        let o = Overrides {
            seed: Some(seed),
            disable_goal: true,
            ..Default::default()
        };
        let until = Termination::Iterations(GROWTH_ITERATIONS);
        let (r, cpu) = timed(&single, || Planner::new(&l, &o).solve(&until));
        fixed.push(cpu);
        runs.push(RunRow::of("growth_fixed", "six_discs", "RRT", seed, &r, cpu));
    }
    let _ = writeln!(
        out,
        "six_discs    RRT    time to first solution, ms: {}",
        spread(&first, 1e3, 2)
    );
    let _ = writeln!(
        out,
        "six_discs    RRT    the same, CPU ms: {}",
        spread(&first_cpu, 1e3, 2)
    );
    let _ = writeln!(
        out,
        "six_discs    RRT    tree states at first solution: {}",
        spread(&states, 1.0, 0)
    );
    let _ = writeln!(
        out,
        "six_discs    RRT    tree growth, goal disabled, 1 s budget, states per CPU-second: {}",
        spread(&growth, 1.0, 0)
    );
    let _ = writeln!(
        out,
        "six_discs    RRT    the same to {GROWTH_ITERATIONS} iterations (equal work across builds), CPU ms: {}",
        spread(&fixed, 1e3, 1)
    );
    Ok(())
}

/// Nearest-node lookups on random trees of 10 k and 100 k nodes.
fn nearest(out: &mut String) {
    for n in [10_000usize, 100_000] {
        let (idx, queries) = NodeIndex::random(n, 100.0, 20_000, n as u64);
        let mut per = Vec::new();
        for _ in 0..5 {
            let t0 = Instant::now();
            let mut acc = 0u64;
            for q in &queries {
                acc += idx.nearest(q).map_or(0, |r| r.0 as u64);
            }
            std::hint::black_box(acc);
            per.push(t0.elapsed().as_secs_f64() / queries.len() as f64);
        }
        let _ = writeln!(
            out,
            "nearest lookup, {n} nodes (half with the heading term), ns per query: {}",
            spread(&per, 1e9, 0)
        );
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_spread_names_median_quartiles_range_and_count() {
        let v = [4.0, 1.0, 3.0, 2.0, 5.0];
        assert_eq!(
            super::spread(&v, 1.0, 1),
            "median 3.0 (interquartile 2.0..4.0, range 1.0..5.0, n = 5)"
        );
        assert_eq!(
            super::spread(&[0.001, 0.002], 1e3, 2),
            "median 1.50 (interquartile 1.25..1.75, range 1.00..2.00, n = 2)"
        );
    }
}
