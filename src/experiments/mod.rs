//! The paper's experiments as campaigns (`prrt experiment NAME`): `fig2`, `calibration` and
//! `atrv` execute on the internal plant; `table3` on the physics plant, as the paper's Table III
//! executes on a different simulator than the one that planned.

pub mod atrv;
pub mod calibration;
pub mod campaign;
pub mod fig2;
mod svg;
pub mod table3;

use crate::physics::PhysicsPlant;
use crate::planner::{Outcome, Overrides, plan};
use crate::plant::{InternalPlant, Plant};
use crate::scenario::{Algorithm, Loaded, PlantKind};
use crate::sim::SimModel;
use std::sync::Arc;

/// The plant an experiment executes on: the planner's own model (`model`), or the physics plant
/// with the scenario's vehicle.
pub fn plant_for(kind: PlantKind, l: &Loaded, model: &Arc<SimModel>) -> Box<dyn Plant> {
    match kind {
        PlantKind::Internal => Box::new(InternalPlant::new(model.clone())),
        PlantKind::Physics => Box::new(PhysicsPlant::new(&l.vehicle, l)),
    }
}

fn internal() -> PlantKind {
    PlantKind::Internal
}

/// Plan on `l` with `algorithm` and `seed` (and `particles` for pRRT when given): the one way
/// every experiment makes its plans.
pub fn plan_for(l: &Loaded, algorithm: Algorithm, seed: u64, particles: Option<usize>) -> Outcome {
    plan(
        l,
        &Overrides {
            algorithm: Some(algorithm),
            seed: Some(seed),
            particles,
            ..Default::default()
        },
    )
}
