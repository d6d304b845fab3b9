//! Calibration: is pRRT's predicted P_succ the success rate a user will see? Each trial plans
//! with its own seed and executes the plan open loop with frictions drawn from the prior;
//! trials are binned by predicted P_succ into a reliability diagram.

use super::campaign;
use super::experiment::Experiment;
use super::svg::{Series, line_chart};
use crate::exec::run_open_loop;
use crate::record::Recorder;
use crate::rng;
use crate::scenario::{Algorithm, Loaded, PlantKind};
use crate::sim::SimModel;
use crate::source::write_atomic;
use serde::{Deserialize, Serialize};
use std::fmt::Write;
use std::path::Path;
use std::sync::Arc;

/// `scenarios/experiments/calibration.ron`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "Calibration")]
pub struct CalibrationConfig {
    /// Scenario file, relative to the config.
    pub scenario: String,
    /// Plans (trials), each with its own seed.
    pub plans: usize,
    /// Executions per plan, frictions drawn from the prior.
    pub executions: usize,
    /// Bins of predicted P_succ over [0, 1].
    pub bins: usize,
    pub seed: u64,
    /// Plant the plans execute on (default: the internal simulator).
    #[serde(default = "super::internal")]
    pub plant: PlantKind,
}

pub const HEADER: &str = "trial,p_succ,executions,successes\n";

pub fn trial(cfg: &CalibrationConfig, l: &Loaded, model: &Arc<SimModel>, t: usize, rec: Option<&Recorder>) -> String {
    let seed = rng::derive(cfg.seed, &[rng::purpose::EXPERIMENT, 0xca1, t as u64]);
    let out = super::plan_for(l, Algorithm::Prrt, seed, None, rec);
    let Some(p) = out.plan else {
        return format!("{t},,0,0\n");
    };
    let mut r = rng::stream(seed, &[rng::purpose::EXECUTE]);
    let mut ok = 0;
    // One plant for all executions (`start` resets it).
    let mut plant = crate::plant::build(cfg.plant, l, &l.vehicle, model);
    for k in 0..cfg.executions {
        let mu = l.scenario.friction.prior.sample(&mut r);
        plant.set_friction(mu);
        let (back, r) = run_open_loop(plant, &p);
        plant = back;
        let e = r.unwrap_or_else(|a| a.partial);
        super::record_run(rec, k, &e, &l.vehicle, &format!("mu {mu:.3}, success {}", e.success));
        ok += e.success as usize;
    }
    format!("{t},{:.6},{},{ok}\n", p.p_succ, cfg.executions)
}

/// The campaign: the config's scenario and the planner's model.
pub struct Calibration {
    cfg: CalibrationConfig,
    l: Loaded,
    model: Arc<SimModel>,
}

impl Experiment for Calibration {
    const NAME: &'static str = "calibration";
    type Config = CalibrationConfig;

    fn check(cfg: &CalibrationConfig, c: &mut crate::diag::Checker) {
        use super::experiment::{MAX_TRIALS, count};
        count(c, "plans", cfg.plans, MAX_TRIALS);
        count(c, "executions", cfg.executions, 10_000);
        count(c, "bins", cfg.bins, 100);
    }

    fn prepare(cfg: CalibrationConfig, config: &Path) -> Result<Calibration, crate::diag::Diagnostics> {
        let l = crate::scenario::load_scenario(&crate::source::resolve(config, &cfg.scenario))?;
        let model = Arc::new(SimModel::from_loaded(&l));
        Ok(Calibration { cfg, l, model })
    }

    fn inputs(&self) -> Vec<(String, String)> {
        vec![super::experiment::scenario_input(&self.l)]
    }

    fn config(&self) -> &CalibrationConfig {
        &self.cfg
    }

    fn trials(&self) -> usize {
        if self.cfg.executions == 0 { 0 } else { self.cfg.plans }
    }

    fn run_one(&self, t: usize, rec: Option<&Recorder>) -> String {
        trial(&self.cfg, &self.l, &self.model, t, rec)
    }

    fn finish(cfg: &CalibrationConfig, dir: &Path, trials: usize) -> std::io::Result<Option<String>> {
        finish(dir, trials, cfg.bins)
    }
}

/// results.csv, summary.md and calibration.svg (reliability diagram), once all trials exist.
pub fn finish(dir: &Path, trials: usize, bins: usize) -> std::io::Result<Option<String>> {
    let Some(rows) = campaign::collect(dir, trials)? else {
        return Ok(None);
    };
    write_atomic(&dir.join("results.csv"), format!("{HEADER}{rows}").as_bytes())?;
    let bins = bins.max(1);
    let mut acc = vec![(0.0f64, 0usize, 0usize, 0usize); bins]; // (sum p, plans, executions, successes)
    for line in rows.lines() {
        let f: Vec<&str> = line.split(',').collect();
        let (Some(p), Some(n), Some(k)) = (
            f.get(1).and_then(|v| v.parse::<f64>().ok()),
            f.get(2).and_then(|v| v.parse::<usize>().ok()),
            f.get(3).and_then(|v| v.parse::<usize>().ok()),
        ) else {
            continue;
        };
        let b = ((p * bins as f64) as usize).min(bins - 1);
        acc[b].0 += p;
        acc[b].1 += 1;
        acc[b].2 += n;
        acc[b].3 += k;
    }
    let mut md = String::from(
        "# Calibration: predicted P_succ against observed success (open loop, friction from the prior)\n\n",
    );
    md.push_str("| predicted bin | plans | mean predicted | observed | executions |\n|---|---|---|---|---|\n");
    let mut points = Vec::new();
    for (i, &(sp, plans, n, k)) in acc.iter().enumerate() {
        if plans == 0 || n == 0 {
            continue;
        }
        let (pred, obs) = (sp / plans as f64, k as f64 / n as f64);
        let half = 1.96 * (obs * (1.0 - obs) / n as f64).sqrt();
        let _ = writeln!(
            md,
            "| [{:.1}, {:.1}) | {plans} | {pred:.3} | {obs:.3} | {n} |",
            i as f64 / bins as f64,
            (i + 1) as f64 / bins as f64
        );
        points.push((pred, obs, half));
    }
    write_atomic(&dir.join("summary.md"), md.as_bytes())?;
    let series = [
        Series {
            label: "observed (95% CI)".into(),
            colour: "#1f77b4",
            points,
        },
        Series {
            label: "perfect".into(),
            colour: "#999999",
            points: vec![(0.0, 0.0, 0.0), (1.0, 1.0, 0.0)],
        },
    ];
    let svg = line_chart(
        "pRRT reliability diagram",
        "predicted P_succ",
        "observed success rate",
        &series,
    );
    write_atomic(&dir.join("calibration.svg"), svg.as_bytes())?;
    Ok(Some(md))
}
