//! The paper's Fig. 2: endpoint error (% of the start-goal distance) against the true friction
//! for RRT and pRRT plans, executed open loop and with pure pursuit.

use super::campaign;
use super::experiment::Experiment;
use super::svg::{Series, line_chart};
use crate::diag::Diagnostics;
use crate::exec::{ExecOverrides, Executor};
use crate::rng;
use crate::scenario::{Algorithm, ExecMode, Loaded, PlantKind, load_scenario};
use crate::sim::SimModel;
use crate::source::write_atomic;
use serde::{Deserialize, Serialize};
use std::fmt::Write;
use std::path::Path;
use std::sync::Arc;

/// `scenarios/experiments/fig2.ron`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "Fig2")]
pub struct Fig2Config {
    /// Scenario file, relative to the config.
    pub scenario: String,
    /// True frictions: `points` values evenly spaced over [lo, hi].
    pub frictions: (f64, f64, usize),
    /// Plans per planner (each with its own seed).
    pub repetitions: usize,
    pub seed: u64,
    /// Plant the plans execute on (default: the internal simulator).
    #[serde(default = "super::internal")]
    pub plant: PlantKind,
    /// pRRT batch size (default: the scenario's).
    #[serde(default)]
    pub particles: Option<usize>,
    /// Pure-pursuit lookahead, m (default: 1.5 x vehicle length).
    #[serde(default)]
    pub lookahead: Option<f64>,
}

pub const HEADER: &str = "trial,planner,repetition,friction,mode,error_pct,success,failure\n";

/// Trial `t`: planner `t % 2` (RRT, pRRT), repetition `t / 2`; one plan, executed at every
/// friction in both modes.
/// The executor of the campaign: the scenario's, with the config's lookahead.
pub fn executor(cfg: &Fig2Config, l: &Loaded) -> Result<Executor, (String, String)> {
    let overrides = ExecOverrides {
        lookahead: cfg.lookahead,
        ..Default::default()
    };
    Executor::resolve(&l.scenario.execution, &l.vehicle, overrides).map_err(|(f, why)| {
        let f = if f == "execution.lookahead" && cfg.lookahead.is_some() {
            "lookahead".into()
        } else {
            f
        };
        (f, why)
    })
}

pub fn trial(
    cfg: &Fig2Config,
    l: &Loaded,
    executor: &Executor,
    model: &Arc<SimModel>,
    t: usize,
    sinks: &super::Sinks,
) -> String {
    let (alg, name) = if t.is_multiple_of(2) {
        (Algorithm::Rrt, "RRT")
    } else {
        (Algorithm::Prrt, "pRRT")
    };
    let rep = t / 2;
    let seed = rng::derive(cfg.seed, &[rng::purpose::EXPERIMENT, rep as u64]);
    let out = super::plan_for(l, alg, seed, cfg.particles, sinks.rec);
    let mut rows = String::new();
    let Some(p) = out.plan else {
        let _ = writeln!(rows, "{t},{name},{rep},,none,,false,unsolved");
        return rows;
    };
    let (lo, hi, n) = cfg.frictions;
    let dist = p.start.distance_to(p.goal.x, p.goal.y);
    // One plant for all executions: `start` resets it, and a physics plant's heightfield is
    // built once.
    let mut plant = crate::plant::build(cfg.plant, l, &l.vehicle, model);
    for j in 0..n {
        let mu = if n > 1 {
            lo + (hi - lo) * j as f64 / (n - 1) as f64
        } else {
            lo
        };
        for mode in [ExecMode::OpenLoop, ExecMode::PurePursuit] {
            let (back, e) = executor.with_mode(mode).run_simulated(plant, &p, mu);
            plant = back;
            let mode = if mode == ExecMode::OpenLoop {
                "open-loop"
            } else {
                "pure-pursuit"
            };
            sinks.run(super::Executed {
                k: 2 * j + (mode == "pure-pursuit") as usize,
                execution: &e,
                vehicle: &l.vehicle,
                label: format!("{name} {mode}, mu {mu:.3}, error {:.3} m", e.endpoint_error),
                scenario: l,
                friction: mu,
                plant: cfg.plant,
            });
            let _ = writeln!(
                rows,
                "{t},{name},{rep},{mu:.4},{mode},{:.4},{},{}",
                100.0 * e.endpoint_error / dist,
                e.success,
                e.failure.map_or("none", |f| f.label())
            );
        }
    }
    rows
}

/// The campaign: the config's scenario, its executor and the planner's model.
pub struct Fig2 {
    cfg: Fig2Config,
    l: Loaded,
    executor: Executor,
    model: Arc<SimModel>,
}

impl Experiment for Fig2 {
    const NAME: &'static str = "fig2";
    const COLUMNS: &'static str = HEADER;
    type Config = Fig2Config;

    fn check(cfg: &Fig2Config, c: &mut crate::diag::Checker) {
        let (lo, hi, n) = cfg.frictions;
        if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo <= hi && hi <= 10.0) {
            c.error("frictions", format!("expected 0 <= lo <= hi <= 10, got ({lo}, {hi})"));
        }
        super::experiment::count(c, "frictions", n, 1000);
        super::experiment::count(c, "repetitions", cfg.repetitions, super::experiment::MAX_TRIALS);
        super::experiment::particles(c, cfg.particles);
        if let Some(l) = cfg.lookahead
            && !(l.is_finite() && l > 0.0 && l <= crate::exec::MAX_LOOKAHEAD)
        {
            c.error(
                "lookahead",
                format!("expected a lookahead in (0, {}] m, got {l}", crate::exec::MAX_LOOKAHEAD),
            );
        }
    }

    fn prepare(cfg: Fig2Config, config: &Path) -> Result<Fig2, Diagnostics> {
        let l = load_scenario(&crate::source::resolve(config, &cfg.scenario))?;
        let executor = executor(&cfg, &l).map_err(|(f, why)| Diagnostics::single(config, None, Some(&f), why))?;
        let model = Arc::new(SimModel::from_loaded(&l));
        Ok(Fig2 {
            cfg,
            l,
            executor,
            model,
        })
    }

    fn inputs(&self) -> Vec<(String, String)> {
        vec![super::experiment::scenario_input(&self.l)]
    }

    fn describe(&self) -> String {
        format!(
            "Plant: {:?}. pRRT and RRT plan with the scenario's vehicle (RRT on the nominal friction {}). {}",
            self.cfg.plant,
            self.l.scenario.friction.nominal,
            super::plan_choice(&self.l)
        )
    }

    fn config(&self) -> &Fig2Config {
        &self.cfg
    }

    fn trials(&self) -> usize {
        if self.cfg.frictions.2 == 0 {
            0
        } else {
            2 * self.cfg.repetitions
        }
    }

    fn run_one(&self, t: usize, sinks: &super::Sinks) -> String {
        trial(&self.cfg, &self.l, &self.executor, &self.model, t, sinks)
    }

    fn finish(_: &Fig2Config, dir: &Path, trials: usize) -> std::io::Result<Option<String>> {
        finish(dir, trials)
    }
}

/// Write results.csv, summary.md and fig2.svg from the trial files, if all are there.
pub fn finish(dir: &Path, trials: usize) -> std::io::Result<Option<String>> {
    let Some(rows) = campaign::collect(dir, trials)? else {
        return Ok(None);
    };
    write_atomic(&dir.join("results.csv"), format!("{HEADER}{rows}").as_bytes())?;
    // (planner, mode) -> friction -> errors
    let mut curves: std::collections::BTreeMap<(String, String), std::collections::BTreeMap<String, Vec<f64>>> =
        Default::default();
    for line in rows.lines() {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() < 8 || f[4] == "none" {
            continue;
        }
        if let Ok(err) = f[5].parse::<f64>() {
            curves
                .entry((f[1].to_owned(), f[4].to_owned()))
                .or_default()
                .entry(f[3].to_owned())
                .or_default()
                .push(err);
        }
    }
    let stats = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt();
        (m, sd)
    };
    let mut md = String::from("# Fig. 2: endpoint error (% of start-goal distance) vs true friction\n\n");
    md.push_str(&super::experiment::setup_of(dir));
    md.push_str("| planner | execution | friction | mean error % | std % | runs |\n|---|---|---|---|---|---|\n");
    let colours = ["#d62728", "#ff9896", "#1f77b4", "#aec7e8"];
    let mut series = Vec::new();
    for (i, ((planner, mode), by_mu)) in curves.iter().enumerate() {
        let mut points = Vec::new();
        for (mu, errs) in by_mu {
            let (m, sd) = stats(errs);
            let _ = writeln!(md, "| {planner} | {mode} | {mu} | {m:.2} | {sd:.2} | {} |", errs.len());
            points.push(super::svg::sym(mu.parse::<f64>().unwrap_or(0.0), m, sd));
        }
        series.push(Series {
            label: format!("{planner} {mode} (± 1 sd)"),
            colour: colours[i % 4],
            points,
        });
    }
    md.push_str("\nMean over all frictions:\n\n");
    for ((planner, mode), by_mu) in &curves {
        let all: Vec<f64> = by_mu.values().flatten().copied().collect();
        let _ = writeln!(md, "- {planner} {mode}: {:.2} %", stats(&all).0);
    }
    write_atomic(&dir.join("summary.md"), md.as_bytes())?;
    let svg = line_chart(
        "Execution error vs true friction (paper Fig. 2)",
        "true friction",
        "endpoint error, % of distance",
        &series,
    );
    write_atomic(&dir.join("fig2.svg"), svg.as_bytes())?;
    Ok(Some(md))
}
