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

/// Add execution `k` of a trial to its recording.
pub fn record_run(rec: Option<&Recorder>, k: usize, e: &Execution, v: &VehicleSpec, label: &str) {
    if let Some(r) = rec {
        let _ = record::log_execution(r, k, &e.poses, v, label);
    }
}
