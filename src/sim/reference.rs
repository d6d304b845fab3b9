//! The reference batch the simulator's throughput is measured on, by `benches/sim.rs` and by
//! `prrt bench --only threads`: one place, so the two measure the same work. 32 bodies on
//! generated `very_rough` terrain with frictions spread evenly over 0.3..0.9, driven from a
//! start every body survives, so that every step counted is a step simulated.

use super::model::SimModel;
use super::runner::BatchRunner;
use super::world::BodyState;
use crate::control::DriveCommand;
use crate::scenario::SimulatorConfig;
use crate::terrain::Terrain;
use crate::terrain::generate::{GeneratedTerrain, Layer, generate};
use crate::vehicle::VehicleSpec;
use std::sync::Arc;

/// Bodies in the reference batch: pRRT's N = 32.
pub const BODIES: usize = 32;
/// Steps a run: about one pRRT extension (atrv_test3 averages 272 steps a particle).
pub const STEPS: u64 = 200;

pub struct ReferenceBatch {
    pub model: Arc<SimModel>,
    pub starts: Vec<BodyState>,
    pub frictions: Vec<f64>,
}

impl ReferenceBatch {
    /// The batch for `vehicle`, or None when no start on the terrain lets every body survive
    /// [`STEPS`] steps.
    pub fn new(vehicle: &VehicleSpec) -> Option<ReferenceBatch> {
        let terrain = Arc::new(Terrain::new(generate(&terrain(), 1)));
        let model = Arc::new(SimModel::new(vehicle, terrain, vec![], SimulatorConfig::default()));
        let frictions: Vec<f64> = (0..BODIES)
            .map(|i| 0.3 + 0.6 * i as f64 / (BODIES - 1) as f64)
            .collect();
        let mut runner = BatchRunner::new(model.clone());
        (0..400).find_map(|k| {
            let (x, y) = (2.0 + (k % 20) as f64 * 0.8, 2.0 + (k / 20) as f64 * 0.8);
            let starts = vec![BodyState::at_rest(&model, x, y, 0.0); BODIES];
            let end = runner.run(&starts, &frictions, command(), STEPS, None).states;
            end.iter()
                .all(|s| s.health.failure.is_none() && s.health.steps == STEPS)
                .then(|| ReferenceBatch {
                    model: model.clone(),
                    starts,
                    frictions: frictions.clone(),
                })
        })
    }

    /// Wheel-steps in one run of `bodies` bodies.
    pub fn wheel_steps(&self, bodies: usize) -> u64 {
        (bodies * self.model.vehicle.wheels.len()) as u64 * STEPS
    }
}

/// The reference terrain: 20 m x 20 m of `very_rough` at 5 cm (also what `benches/terrain.rs`
/// queries).
pub fn terrain() -> GeneratedTerrain {
    GeneratedTerrain {
        size: (20.0, 20.0),
        resolution: 0.05,
        origin: (0.0, 0.0),
        seed: Some(1),
        layers: vec![Layer::VeryRough],
    }
}

/// The drive of the reference run: a gentle left arc at 0.7 m/s.
pub fn command() -> DriveCommand {
    DriveCommand {
        v: 0.7,
        curvature: 0.05,
    }
}
