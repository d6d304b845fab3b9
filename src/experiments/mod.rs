//! The paper's experiments as campaigns (`prrt experiment NAME`): `fig2`, `calibration` and
//! `atrv` execute on the internal plant; `table3` on the physics plant, as the paper's Table III
//! executes on a different simulator than the one that planned.

pub mod atrv;
pub mod calibration;
pub mod campaign;
pub mod fig2;
mod svg;
pub mod table3;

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
