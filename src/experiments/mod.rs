//! The paper's experiments as campaigns (`prrt experiment NAME`). So far: `fig2` and
//! `calibration`, executed on
//! the internal plant (the physics plant and the other experiments are the execution issue's).

pub mod atrv;
pub mod calibration;
pub mod campaign;
pub mod fig2;
mod svg;

use crate::planner::{Outcome, Overrides, plan};
use crate::scenario::{Algorithm, Loaded};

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
