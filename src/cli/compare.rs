//! `prrt compare`: what pRRT is for, in one table. Plans the scenario with pRRT and with the
//! RRT baseline, executes each plan open loop on a plant the planner did not build (the
//! rapier3d physics plant), at the same true frictions drawn from the scenario's prior for
//! both, and prints predicted against observed success. The README's main command.

use crate::exec::{ExecOverrides, Execution, Executor};
use crate::planner::components::counted;
use crate::planner::{FailureKinds, Outcome, Overrides, Planner};
use crate::rng;
use crate::scenario::{Algorithm, ExecMode, Loaded, PlantKind};
use crate::sim::SimModel;
use rayon::prelude::*;
use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario RON file (default: the embedded default scenario).
    pub scenario: Option<PathBuf>,
    /// Executions of each plan, each at a friction drawn from the scenario's prior (the
    /// same frictions for both planners).
    #[arg(long, default_value_t = 16)]
    pub runs: usize,
    /// What the plans are executed on.
    #[arg(long, value_enum, default_value = "physics")]
    pub plant: PlantKind,
    /// How the plans are executed (open loop shows what each plan predicts by itself).
    #[arg(long, value_enum, default_value = "open-loop")]
    pub mode: ExecMode,
    /// Seed of both planners and of the frictions (default: the scenario's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// pRRT's Monte Carlo batch size N (default: the scenario's).
    #[arg(long)]
    pub particles: Option<usize>,
    /// Worker threads (default: all cores); the results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    #[command(flatten)]
    pub query: super::query::QueryArgs,
}

/// One planner's row.
struct Row {
    algorithm: Algorithm,
    outcome: Outcome,
    runs: Vec<Execution>,
}

pub fn run(a: Args) -> super::CliResult {
    super::count_in("--runs", a.runs, 1, crate::experiments::experiment::MAX_TRIALS)?;
    if let Some(n) = a.particles {
        super::count_in("--particles", n, 1, crate::budget::MAX_PARTICLES)?;
    }
    let pool = super::worker_pool(a.threads)?;
    let (path, loaded) = super::load_or_report(a.scenario.clone())?;
    let loaded = a.query.apply(&loaded)?;
    let sc = &loaded.scenario;
    let seed = a.seed.unwrap_or(sc.seed);
    let executor = Executor::resolve(
        &sc.execution,
        &loaded.vehicle,
        ExecOverrides {
            mode: Some(a.mode),
            ..Default::default()
        },
    )
    .map_err(|(field, why)| super::bad_arg(&field, why))?;
    let mut r = rng::stream(seed, &[rng::purpose::EXECUTE]);
    let frictions: Vec<f64> = (0..a.runs).map(|_| sc.friction.prior.sample(&mut r)).collect();
    let model = Arc::new(SimModel::from_loaded(&loaded));
    let mut rows = Vec::new();
    for algorithm in [Algorithm::Prrt, Algorithm::Rrt] {
        let o = Overrides {
            algorithm: Some(algorithm),
            seed: Some(seed),
            particles: a.particles,
            ..Default::default()
        };
        let mut planner = Planner::new(&loaded, &o);
        let until = planner.default_termination();
        let outcome = pool.install(|| planner.solve(&until));
        let runs = match &outcome.plan {
            Some(p) => pool.install(|| {
                frictions
                    .par_iter()
                    .map(|&mu| {
                        let plant = crate::plant::build(a.plant, &loaded, &loaded.vehicle, &model);
                        executor.run_simulated(plant, p, mu).1
                    })
                    .collect()
            }),
            None => Vec::new(),
        };
        rows.push(Row {
            algorithm,
            outcome,
            runs,
        });
    }
    print!("{}", table(&path, &loaded, &a, &rows));
    if rows.iter().all(|r| r.outcome.plan.is_none()) {
        return Err(super::CliError::unsuccessful(
            "neither planner found a plan; `prrt plan` on the scenario says why",
        ));
    }
    Ok(())
}

fn mean_sd(v: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let n = v.clone().count().max(1) as f64;
    let m = v.clone().sum::<f64>() / n;
    let var = v.map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (m, var.sqrt())
}

/// Failure kinds with counts, most frequent first: "3 stuck, 1 keep-out"; a run that ended
/// without a failure outside the goal "missed goal".
fn failures(runs: &[Execution]) -> String {
    let mut kinds = FailureKinds::of(runs.iter().filter(|e| !e.success).filter_map(|e| e.failure)).counts();
    let missed = runs.iter().filter(|e| !e.success && e.failure.is_none()).count() as u64;
    if missed > 0 {
        kinds.push((missed, "missed goal"));
    }
    if kinds.is_empty() {
        "none".into()
    } else {
        counted(kinds)
    }
}

fn table(path: &Path, l: &Loaded, a: &Args, rows: &[Row]) -> String {
    let sc = &l.scenario;
    let (lo, hi) = sc.friction.prior.support();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "prrt compare {}: {} from ({:.1}, {:.1}) to ({:.1}, {:.1}) +- {} m; the true friction lies somewhere in [{lo}, {hi}].",
        path.display(),
        l.vehicle.name,
        sc.start.x,
        sc.start.y,
        sc.goal.x,
        sc.goal.y,
        sc.goal.tolerance
    );
    let _ = writeln!(
        s,
        "Each plan is executed {} times ({}) on the {} plant at the same {} frictions drawn from that range.\n",
        a.runs,
        match a.mode {
            ExecMode::OpenLoop => "open loop",
            ExecMode::PurePursuit => "pure pursuit",
        },
        match a.plant {
            PlantKind::Physics => "rapier3d physics",
            PlantKind::Internal => "internal (the planner's own model)",
        },
        a.runs
    );
    let _ = writeln!(
        s,
        "{:<8} {:>9} {:>10} {:>17} {:>20}  failures",
        "planner", "build (s)", "predicted", "observed success", "endpoint error (m)"
    );
    for r in rows {
        let name = match r.algorithm {
            Algorithm::Prrt => format!("pRRT/{}", r.outcome.plan.as_ref().map_or(0, |p| p.particles)),
            Algorithm::Rrt => "RRT".to_owned(),
        };
        let build = r.outcome.timing.build_seconds;
        let Some(p) = &r.outcome.plan else {
            let _ = writeln!(
                s,
                "{name:<8} {build:>9.2} {:>10} {:>17} {:>20}  no plan ({})",
                "-",
                "-",
                "-",
                r.outcome.stop.label()
            );
            continue;
        };
        let predicted = match r.algorithm {
            Algorithm::Prrt => format!("{:.2}", p.p_succ),
            // RRT simulates one friction: it has no odds to give.
            Algorithm::Rrt => "none".to_owned(),
        };
        let ok = r.runs.iter().filter(|e| e.success).count();
        let (m, sd) = mean_sd(r.runs.iter().map(|e| e.endpoint_error));
        let _ = writeln!(
            s,
            "{name:<8} {build:>9.2} {predicted:>10} {:>17} {:>20}  {}",
            format!("{ok}/{} ({:.2})", r.runs.len(), ok as f64 / r.runs.len().max(1) as f64),
            format!("{m:.2} +- {sd:.2}"),
            failures(&r.runs)
        );
    }
    let _ = writeln!(
        s,
        "\npredicted: pRRT's P_succ, the share of its particles (frictions) that reach the goal; RRT plans for the nominal \
friction {} alone and gives no probability. endpoint error: distance from the plan's end, mean +- 1 sd over the runs.",
        sc.friction.nominal
    );
    let _ = writeln!(
        s,
        "next: `prrt plan --rerun plan.rrd` records the tree and particle clouds for the Rerun viewer (docs/RERUN.md); \
`prrt experiment fig2` and `calibration` measure this over many plans (docs/REPRODUCING.md)."
    );
    s
}
