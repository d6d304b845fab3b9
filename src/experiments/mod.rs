//! The paper's experiments as campaigns (`prrt experiment NAME`): `fig2`, `calibration` and
//! `atrv` execute on the internal plant; `table3` on the physics plant, as the paper's Table III
//! executes on a different simulator than the one that planned. Each is an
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

/// Where a trial's executions go besides its CSV rows: its Rerun recording and its execution
/// logs (`--logs DIR`: `trial-NNNNN-KK.csv`, docs/EXECUTION_LOG.md). Errors are kept for the
/// campaign to report: a trial's rows stand even when its log could not be written.
pub struct Sinks<'a> {
    pub trial: usize,
    pub rec: Option<&'a Recorder>,
    pub logs: Option<&'a std::path::Path>,
    errors: std::cell::RefCell<Vec<String>>,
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

    /// Execution `k` of the trial on `l` at friction `mu`: into the recording, and its log.
    pub fn run(&self, k: usize, e: &Execution, v: &VehicleSpec, label: &str, l: &Loaded, mu: f64, plant: PlantKind) {
        if let Some(r) = self.rec {
            let _ = record::log_execution(r, k, &e.poses, v, label);
        }
        if let Some(dir) = self.logs {
            let meta = vec![
                ("vehicle".to_owned(), v.name.clone()),
                ("plant".to_owned(), format!("{plant:?}")),
                ("friction".to_owned(), format!("{mu}")),
                ("scenario".to_owned(), l.path.display().to_string()),
                ("trial".to_owned(), format!("{} execution {k}: {label}", self.trial)),
            ];
            let path = dir.join(format!("trial-{:05}-{k:02}.csv", self.trial));
            if let Err(err) = crate::source::write_atomic(&path, crate::exec::log::Log::of(e, meta).to_csv().as_bytes())
            {
                self.errors.borrow_mut().push(format!("{}: {err}", path.display()));
            }
        }
    }

    /// The logs that could not be written.
    pub fn errors(&self) -> Vec<String> {
        self.errors.borrow().clone()
    }
}
