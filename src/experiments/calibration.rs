//! Calibration: is pRRT's predicted P_succ the success rate a user will see? Each trial plans
//! with its own seed and executes the plan open loop with frictions drawn from the prior;
//! trials are binned by predicted P_succ into a reliability diagram.

use super::campaign;
use super::experiment::Experiment;
use super::reliability::{Outcome, brier, reliability};
use super::svg::{Series, line_chart};
use crate::exec::run_open_loop;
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
    /// pRRT batch size N (default: the scenario's): the particle-count sweep varies it.
    #[serde(default)]
    pub particles: Option<usize>,
    /// A vehicle file to plan with instead of the scenario's (a `prrt fit` result), relative
    /// to the config. The plant still builds the scenario's vehicle: it is the truth.
    #[serde(default)]
    pub model: Option<String>,
    /// Model terms each planning particle draws besides friction, added to the scenario's
    /// (the spreads `prrt fit` prints).
    #[serde(default)]
    pub uncertainty: Vec<crate::scenario::Uncertain>,
    /// Evaluate each chosen plan on this many fresh particles (the scenario's
    /// `planner.evaluate`; docs/PLANNER.md): the P_succ that is binned is then the evaluation's.
    #[serde(default)]
    pub evaluate: Option<usize>,
    /// Choose each plan among this many of the tree's most probable routes by their
    /// evaluation (the scenario's `planner.candidates`; needs `evaluate` here).
    #[serde(default)]
    pub candidates: Option<usize>,
}

/// results.csv: what a trial writes (trial, p_succ, executions, successes, the mean endpoint
/// error of its executions in m), then the trial's own Brier score.
pub const RESULTS_HEADER: &str = "trial,p_succ,executions,successes,mean_error_m,brier\n";

/// One trial: plan on `planning` (the scenario, or the fitted model on its terrain), execute
/// on the plant built from `l`, the scenario as it is.
pub fn trial(
    cfg: &CalibrationConfig,
    (l, planning): (&Loaded, &Loaded),
    model: &Arc<SimModel>,
    t: usize,
    sinks: &super::Sinks,
) -> String {
    let seed = rng::derive(cfg.seed, &[rng::purpose::EXPERIMENT, 0xca1, t as u64]);
    let out = super::plan_for(planning, Algorithm::Prrt, seed, cfg.particles, sinks.rec);
    let Some(p) = out.plan else {
        return format!("{t},,0,0,\n");
    };
    let mut r = rng::stream(seed, &[rng::purpose::EXECUTE]);
    let (mut ok, mut error) = (0, 0.0);
    // One plant for all executions (`start` resets it).
    let mut plant = crate::plant::build(cfg.plant, l, &l.vehicle, model);
    for k in 0..cfg.executions {
        let mu = l.scenario.friction.prior.sample(&mut r);
        plant.set_friction(mu);
        let (back, r) = run_open_loop(plant, &p);
        plant = back;
        let e = r.unwrap_or_else(|a| a.partial);
        sinks.run(super::Executed {
            k,
            execution: &e,
            vehicle: &l.vehicle,
            label: format!("mu {mu:.3}, success {}", e.success),
            scenario: l,
            friction: mu,
            plant: cfg.plant,
        });
        ok += e.success as usize;
        error += e.endpoint_error;
    }
    format!(
        "{t},{:.6},{},{ok},{:.6}\n",
        p.p_succ,
        cfg.executions,
        error / cfg.executions.max(1) as f64
    )
}

/// The campaign: the config's scenario and the planner's model.
pub struct Calibration {
    cfg: CalibrationConfig,
    l: Loaded,
    /// What the planner plans with: `l`, or `l` with the config's model and uncertainty.
    planning: Loaded,
    /// The config's model file, resolved.
    model_path: Option<std::path::PathBuf>,
    model: Arc<SimModel>,
}

impl Experiment for Calibration {
    const NAME: &'static str = "calibration";
    const COLUMNS: &'static str = RESULTS_HEADER;
    type Config = CalibrationConfig;

    fn check(cfg: &CalibrationConfig, c: &mut crate::diag::Checker) {
        use super::experiment::{MAX_TRIALS, count};
        count(c, "plans", cfg.plans, MAX_TRIALS);
        count(c, "executions", cfg.executions, 10_000);
        count(c, "bins", cfg.bins, 100);
        super::experiment::particles(c, cfg.particles);
        if let Some(n) = cfg.evaluate {
            count(c, "evaluate", n, crate::budget::MAX_PARTICLES);
        }
        if let Some(problem) = cfg
            .candidates
            .and_then(|k| crate::scenario::candidates_problem(k, cfg.evaluate.is_some(), "set `evaluate` too"))
        {
            c.error("candidates", problem);
        }
        crate::scenario::validate_uncertainty(&cfg.uncertainty, c);
    }

    fn prepare(cfg: CalibrationConfig, config: &Path) -> Result<Calibration, crate::diag::Diagnostics> {
        let l = crate::scenario::load_scenario(&crate::source::resolve(config, &cfg.scenario))?;
        let model = Arc::new(SimModel::from_loaded(&l));
        let mut planning = l.clone();
        let model_path = cfg.model.as_ref().map(|rel| crate::source::resolve(config, rel));
        if let Some(path) = &model_path {
            planning.vehicle = crate::scenario::load_vehicle(path)?;
        }
        planning.scenario.uncertainty.extend(cfg.uncertainty.iter().cloned());
        let planner = &mut planning.scenario.planner;
        planner.evaluate = cfg.evaluate.or(planner.evaluate);
        planner.candidates = cfg.candidates.unwrap_or(planner.candidates);
        Ok(Calibration {
            cfg,
            l,
            planning,
            model_path,
            model,
        })
    }

    fn inputs(&self) -> Vec<(String, String)> {
        let mut out = vec![super::experiment::scenario_input(&self.l)];
        if let Some(path) = &self.model_path {
            out.push(super::experiment::file_input(path));
        }
        out
    }

    fn config(&self) -> &CalibrationConfig {
        &self.cfg
    }

    fn trials(&self) -> usize {
        if self.cfg.executions == 0 { 0 } else { self.cfg.plans }
    }

    fn run_one(&self, t: usize, sinks: &super::Sinks) -> String {
        trial(&self.cfg, (&self.l, &self.planning), &self.model, t, sinks)
    }

    fn finish(cfg: &CalibrationConfig, dir: &Path, trials: usize) -> std::io::Result<Option<String>> {
        finish(dir, trials, cfg.bins, &super::experiment::setup_of(dir))
    }

    fn describe(&self) -> String {
        let cfg = &self.cfg;
        let terms: Vec<String> = self
            .planning
            .scenario
            .uncertainty
            .iter()
            .map(|u| format!("{:?}", u.term))
            .collect();
        let evaluation = match self.planning.scenario.planner.evaluate {
            Some(n) => format!("P_succ evaluated open loop on {n} fresh particles per plan."),
            None => "P_succ: the tree's estimate.".to_owned(),
        };
        format!(
            "Plant: {:?}. Planning model: {}. Uncertain besides friction: {}. Particles: {}. {} {evaluation}",
            cfg.plant,
            cfg.model.as_deref().unwrap_or("the scenario's vehicle"),
            if terms.is_empty() {
                "none".to_owned()
            } else {
                terms.join(", ")
            },
            cfg.particles.unwrap_or(self.planning.scenario.planner.particles),
            super::plan_choice(&self.planning)
        )
    }
}

/// results.csv, summary.md, reliability.csv and calibration.svg (reliability diagram), once
/// all trials exist.
pub fn finish(dir: &Path, trials: usize, bins: usize, setup: &str) -> std::io::Result<Option<String>> {
    let Some(rows) = campaign::collect(dir, trials)? else {
        return Ok(None);
    };
    // Each row parsed once: (the row, its outcome when it found a plan).
    let parsed: Vec<(&str, Option<Outcome>)> = rows
        .lines()
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            let outcome = (|| {
                Some((
                    f.get(1)?.parse().ok()?,
                    f.get(2)?.parse().ok()?,
                    f.get(3)?.parse().ok()?,
                ))
            })();
            (line, outcome)
        })
        .collect();
    let outcomes: Vec<Outcome> = parsed.iter().filter_map(|(_, o)| *o).collect();
    // Every plan has the same number of executions: the mean of the plans' means.
    let errors: Vec<f64> = parsed
        .iter()
        .filter_map(|(line, _)| line.split(',').nth(4)?.parse().ok())
        .collect();
    let mean_error = errors.iter().sum::<f64>() / errors.len().max(1) as f64;
    let (table, s) = reliability(&outcomes, bins);
    let mut csv = String::from(RESULTS_HEADER);
    for (line, outcome) in &parsed {
        // A trial's own Brier score, over its executions (empty when it found no plan).
        let brier = match outcome {
            Some(o) if o.1 > 0 => format!("{:.6}", brier(o)),
            _ => String::new(),
        };
        let _ = writeln!(csv, "{line},{brier}");
    }
    write_atomic(&dir.join("results.csv"), csv.as_bytes())?;
    let mut bins_csv = String::from(
        "bin_lo,bin_hi,plans,executions,successes,predicted,observed,ci_lo,ci_hi,consistent,spread_lo,spread_hi,consistent_with_spread\n",
    );
    for b in &table {
        let _ = writeln!(
            bins_csv,
            "{},{},{},{},{},{:.6},{:.6},{:.6},{:.6},{},{:.6},{:.6},{}",
            b.lo,
            b.hi,
            b.plans,
            b.executions,
            b.successes,
            b.predicted,
            b.observed,
            b.interval.0,
            b.interval.1,
            b.consistent(),
            b.plan_interval.0,
            b.plan_interval.1,
            b.consistent_with_spread()
        );
    }
    let _ = writeln!(
        bins_csv,
        "all,,{},{},,{:.6},{:.6},ece={:.6},brier={:.6},brier_constant={:.6},error={:.6},plan_sd={:.6},all_inside_chance={:.4}",
        outcomes.len(),
        s.executions,
        s.predicted,
        s.observed,
        s.ece,
        s.brier,
        s.brier_constant,
        mean_error,
        s.plan_sd,
        s.all_inside_chance
    );
    write_atomic(&dir.join("reliability.csv"), bins_csv.as_bytes())?;
    let mut md = String::from(
        "# Calibration: predicted P_succ against observed success (open loop, friction from the prior)\n\n",
    );
    md.push_str(setup);
    md.push_str(
        "| predicted bin | plans | mean predicted | observed | 95 % interval (Wilson) | inside | with the plan spread | inside | executions |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    let yes = |b: bool| if b { "yes" } else { "no" };
    for b in &table {
        let _ = writeln!(
            md,
            "| [{:.1}, {:.1}) | {} | {:.3} | {:.3} | [{:.3}, {:.3}] | {} | [{:.3}, {:.3}] | {} | {} |",
            b.lo,
            b.hi,
            b.plans,
            b.predicted,
            b.observed,
            b.interval.0,
            b.interval.1,
            yes(b.consistent()),
            b.plan_interval.0,
            b.plan_interval.1,
            yes(b.consistent_with_spread()),
            b.executions
        );
    }
    let _ = writeln!(
        md,
        "\nOver {} executions of {} plans: mean predicted {:.3}, observed {:.3}; \
         ECE {:.4}; Brier {:.4} against {:.4} for always predicting the observed rate \
         (skill {:.3}; above 0 means better than that); {} of {} bins inside their interval; \
         mean endpoint error {:.3} m.",
        s.executions,
        outcomes.len(),
        s.predicted,
        s.observed,
        s.ece,
        s.brier,
        s.brier_constant,
        if s.brier_constant > 0.0 {
            1.0 - s.brier / s.brier_constant
        } else {
            0.0
        },
        table.iter().filter(|b| b.consistent()).count(),
        table.len(),
        mean_error
    );
    let _ = writeln!(
        md,
        "\nThe plans' true success rates spread about their predictions with sd {:.3} beyond \
         their executions' binomial noise; with that spread, {} of {} bins hold their prediction. \
         A forecaster calibrated on average, with these plans and that spread, keeps every bin \
         inside its Wilson interval in {:.0} % of campaigns (docs/REPRODUCING.md, \"Reading the \
         bins\").",
        s.plan_sd,
        table.iter().filter(|b| b.consistent_with_spread()).count(),
        table.len(),
        100.0 * s.all_inside_chance
    );
    write_atomic(&dir.join("summary.md"), md.as_bytes())?;
    let series = [
        Series {
            label: "observed (95% Wilson interval)".into(),
            colour: "#1f77b4",
            points: table
                .iter()
                .map(|b| (b.predicted, b.observed, b.interval.0, b.interval.1))
                .collect(),
        },
        Series {
            label: "perfect".into(),
            colour: "#999999",
            points: vec![(0.0, 0.0, 0.0, 0.0), (1.0, 1.0, 1.0, 1.0)],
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
