//! The paper's experiments as campaigns (`prrt experiment NAME`). Each config names the plant
//! its plans execute on: the shipped `fig2`, `atrv` and `table3` use the physics plant, as the
//! paper executed on a different simulator than the one that planned; `calibration` the
//! internal one (its training-log variant the physics plant). Each is an
//! [`experiment::Experiment`]; [`experiment::run`] and [`experiment::merge`] drive any of them.

pub mod atrv;
pub mod calibration;
pub mod campaign;
pub mod experiment;
pub mod fig2;
pub mod reliability;
mod svg;
pub mod table3;

use crate::exec::Execution;
use crate::planner::{Outcome, Overrides, Planner};
use crate::record::{self, Recorder};
use crate::scenario::{Algorithm, Loaded, PlantKind};
use crate::vehicle::VehicleSpec;

fn internal() -> PlantKind {
    PlantKind::Internal
}

/// Plan on `l` with `algorithm` and `seed` (and `particles` for pRRT when given): the one way
/// every experiment makes its plans. With a trial recording, the terrain, the tree and the
/// plan go into it.
pub fn plan_for(
    l: &Loaded,
    algorithm: Algorithm,
    seed: u64,
    particles: Option<usize>,
    rec: Option<&Recorder>,
) -> Outcome {
    let o = Overrides {
        algorithm: Some(algorithm),
        seed: Some(seed),
        particles,
        ..Default::default()
    };
    let mut planner = Planner::new(l, &o);
    if let Some(r) = rec {
        let _ = record::log_terrain(r, &l.terrain);
        record::observe_planner(&mut planner, r, &l.terrain);
    }
    let out = planner.solve(&planner.default_termination());
    if let (Some(r), Some(p)) = (rec, &out.plan) {
        let _ = record::log_plan(r, p, &l.terrain);
    }
    out
}

/// How a plan is chosen on `l`, for a summary: the scenario's planner mode and budget.
pub fn plan_choice(l: &Loaded) -> String {
    let p = &l.scenario.planner;
    let b = &p.budget;
    let mut budget: Vec<String> = Vec::new();
    if let Some(i) = b.iterations {
        budget.push(format!("{i} iterations"));
    }
    if let Some(n) = b.nodes {
        budget.push(format!("{n} nodes"));
    }
    if let Some(s) = b.seconds {
        budget.push(format!("{s} s"));
    }
    let budget = if budget.is_empty() {
        "no budget".to_owned()
    } else {
        budget.join(", ")
    };
    match p.mode {
        crate::scenario::Mode::Anytime if p.candidates > 1 && p.evaluate.is_some() => format!(
            "Plan choice ({}): anytime, of the {} most probable routes found within {budget}, the one that reaches the goal most often on fresh particles.",
            l.scenario.name, p.candidates
        ),
        crate::scenario::Mode::Anytime => {
            format!(
                "Plan choice ({}): anytime, the most probable plan found within {budget}.",
                l.scenario.name
            )
        }
        crate::scenario::Mode::FirstSolution => format!(
            "Plan choice ({}): first solution, the first plan that reaches the goal (within {budget}).",
            l.scenario.name
        ),
    }
}

/// Where a trial's executions go besides its CSV rows: its Rerun recording and its execution
/// logs (`--logs DIR`: `trial-NNNNN-KK.csv`, docs/EXECUTION_LOG.md). Errors are kept for the
/// campaign to report: a trial's rows stand even when its log could not be written.
pub struct Sinks<'a> {
    pub trial: usize,
    pub rec: Option<&'a Recorder>,
    pub logs: Option<&'a std::path::Path>,
    errors: std::cell::RefCell<Vec<String>>,
}

/// One execution of a trial, as [`Sinks::run`] takes it: the `k`-th of the trial, by
/// `vehicle` on `scenario` at true `friction` on `plant`, with a label for the viewer.
pub struct Executed<'a> {
    pub k: usize,
    pub execution: &'a Execution,
    pub vehicle: &'a VehicleSpec,
    pub label: String,
    pub scenario: &'a Loaded,
    pub friction: f64,
    pub plant: PlantKind,
}

impl<'a> Sinks<'a> {
    pub fn new(trial: usize, rec: Option<&'a Recorder>, logs: Option<&'a std::path::Path>) -> Sinks<'a> {
        Sinks {
            trial,
            rec,
            logs,
            errors: Default::default(),
        }
    }

    /// One execution of the trial: into the recording, and its log.
    pub fn run(&self, x: Executed) {
        if let Some(r) = self.rec {
            let _ = record::log_execution(r, x.k, &x.execution.poses, x.vehicle, &x.label);
        }
        if let Some(dir) = self.logs {
            let meta = vec![
                ("vehicle".to_owned(), x.vehicle.name.clone()),
                ("plant".to_owned(), format!("{:?}", x.plant)),
                ("friction".to_owned(), format!("{}", x.friction)),
                ("scenario".to_owned(), x.scenario.path.display().to_string()),
                (
                    "trial".to_owned(),
                    format!("{} execution {}: {}", self.trial, x.k, x.label),
                ),
            ];
            let path = dir.join(format!("trial-{:05}-{:02}.csv", self.trial, x.k));
            let text = crate::exec::log::Log::of(x.execution, meta).to_csv();
            if let Err(err) = crate::source::write_atomic(&path, text.as_bytes()) {
                self.errors.borrow_mut().push(format!("{}: {err}", path.display()));
            }
        }
    }

    /// The logs that could not be written.
    pub fn errors(&self) -> Vec<String> {
        self.errors.borrow().clone()
    }
}
