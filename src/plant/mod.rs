//! The seam to the world (ARCHITECTURE.md): anything a plan can be executed on. Executors and
//! experiments drive a [`Plant`] and never know which one: the internal simulator here, the
//! rapier3d physics plant in `crate::physics`, and a robot over IPC in `crate::robot`.

use crate::control::DriveCommand;
use crate::geom::Pose2;
use crate::scenario::{Loaded, PlantKind};
use crate::sim::{BodyState, Failure, SimModel, SimWorld};
use crate::vehicle::VehicleSpec;
use std::sync::Arc;

/// Build the plant of `kind`: the internal simulator runs `model` (the planner's own model, or
/// one made for another vehicle); the physics plant builds `vehicle` on `l`'s terrain. The one
/// place a plant kind becomes a plant.
pub fn build(kind: PlantKind, l: &Loaded, vehicle: &VehicleSpec, model: &Arc<SimModel>) -> Box<dyn Plant> {
    match kind {
        PlantKind::Internal => Box::new(InternalPlant::new(model.clone())),
        PlantKind::Physics => Box::new(crate::physics::PhysicsPlant::new(vehicle, l)),
    }
}

/// What a plant reports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantState {
    /// Plant time since start, s.
    pub t: f64,
    /// Pose of the body centre.
    pub pose: Pose2,
    /// Ground speed, m/s.
    pub speed: f64,
    pub failure: Option<Failure>,
    /// The chassis in 3D: CoM position and orientation quaternion (x, y, z, w), for drawing.
    pub body: ([f64; 3], [f64; 4]),
}

/// A vehicle that takes drive commands.
pub trait Plant {
    /// Put the vehicle at rest at `pose` on ground of friction `friction`.
    fn start(&mut self, pose: Pose2, friction: f64);
    /// Set the drive command (held until the next one).
    fn command(&mut self, cmd: DriveCommand);
    /// Advance by `seconds` (rounded to the plant's own step) and report.
    fn advance(&mut self, seconds: f64) -> PlantState;
    /// The plant's step, s (0 for a plant that runs in real time).
    fn step_seconds(&self) -> f64;
    fn state(&self) -> PlantState;
}

/// The internal simulator as a plant (one body).
pub struct InternalPlant {
    world: SimWorld,
    t: f64,
}

impl InternalPlant {
    pub fn new(model: Arc<SimModel>) -> InternalPlant {
        InternalPlant {
            world: SimWorld::new(model),
            t: 0.0,
        }
    }
}

impl Plant for InternalPlant {
    fn start(&mut self, pose: Pose2, friction: f64) {
        let s = BodyState::at_rest(self.world.model(), pose.x, pose.y, pose.yaw);
        self.world
            .load(&[s], &[friction], DriveCommand { v: 0.0, curvature: 0.0 });
        self.t = 0.0;
    }

    fn command(&mut self, cmd: DriveCommand) {
        self.world.command(cmd);
    }

    fn advance(&mut self, seconds: f64) -> PlantState {
        let dt = self.world.model().config.step;
        let steps = (seconds / dt).round() as u64;
        for _ in 0..steps {
            self.world.step();
        }
        self.t += steps as f64 * dt;
        self.state()
    }

    fn step_seconds(&self) -> f64 {
        self.world.model().config.step
    }

    fn state(&self) -> PlantState {
        let s = self.world.state(0);
        let p = s.pose();
        PlantState {
            t: self.t,
            pose: Pose2::new(p[0], p[1], p[3]),
            speed: s.rigid.v.truncate().length(),
            failure: s.health.failure,
            body: (s.rigid.p.to_array(), s.rigid.q.to_array()),
        }
    }
}
