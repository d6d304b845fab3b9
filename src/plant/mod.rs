//! The seam to the world (ARCHITECTURE.md): anything a plan can be executed on. Executors and
//! experiments drive a [`Plant`] and never know which one: the internal simulator here, the
//! rapier3d physics plant in `crate::physics`, and a robot over IPC in `crate::robot`.
//!
//! A plant sets itself up: a simulated one ([`Simulated`]) is told the true friction of its
//! world before a run; a robot has no world to set and anchors its odometry at the start pose.
//! Talking to a plant can fail ([`PlantError`]); a simulated vehicle that tips over or sticks
//! is not an error but the run's outcome ([`PlantState::failure`]).

use crate::control::DriveCommand;
use crate::geom::Pose2;
use crate::scenario::{Loaded, PlantKind};
use crate::sim::{BodyState, Failure, SimModel, SimWorld};
use crate::vehicle::VehicleSpec;
use std::sync::Arc;

/// Why a plant could not be driven.
#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    /// The robot's central could not be reached.
    #[error("connect to central {central}: {source}")]
    Connect {
        central: String,
        source: crate::ipc::IpcError,
    },
    /// The link to a robot failed (protocol, a peer's formats, a message that does not decode).
    #[error("robot link: {0}")]
    Link(#[from] crate::ipc::IpcError),
    /// The robot sent no odometry for this long, ms.
    #[error("no odometry from the robot for {0} ms")]
    Silent(u128),
    #[error("malformed odometry message")]
    MalformedOdometry,
    /// The user interrupted the run (SIGINT).
    #[error("interrupted")]
    Interrupted,
    /// `start` before the plant was set up (a simulated plant needs its friction).
    #[error("the plant was started before its {0} was set")]
    NotSetUp(&'static str),
}

/// Build the simulated plant of `kind` (its friction set per run): the internal simulator
/// runs `model` (the planner's own model, or one made for another vehicle); the physics plant
/// builds `vehicle` on `l`'s terrain. The one place a plant kind becomes a plant.
pub fn build(kind: PlantKind, l: &Loaded, vehicle: &VehicleSpec, model: &Arc<SimModel>) -> Box<dyn Simulated> {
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
    /// Begin a run with the vehicle at rest at `pose`: a simulated vehicle is put there; a
    /// robot's odometry at this moment is taken to stand for it.
    fn start(&mut self, pose: Pose2) -> Result<(), PlantError>;
    /// Set the drive command (held until the next one).
    fn command(&mut self, cmd: DriveCommand) -> Result<(), PlantError>;
    /// Advance by `seconds` (rounded to the plant's own step) and report.
    fn advance(&mut self, seconds: f64) -> Result<PlantState, PlantError>;
    /// The plant's step, s (0 for a plant that runs in real time).
    fn step_seconds(&self) -> f64;
    fn state(&self) -> PlantState;
}

/// A boxed plant is a plant (`plant::build` returns one).
impl<T: Plant + ?Sized> Plant for Box<T> {
    fn start(&mut self, pose: Pose2) -> Result<(), PlantError> {
        (**self).start(pose)
    }
    fn command(&mut self, cmd: DriveCommand) -> Result<(), PlantError> {
        (**self).command(cmd)
    }
    fn advance(&mut self, seconds: f64) -> Result<PlantState, PlantError> {
        (**self).advance(seconds)
    }
    fn step_seconds(&self) -> f64 {
        (**self).step_seconds()
    }
    fn state(&self) -> PlantState {
        (**self).state()
    }
}

impl<T: Simulated + ?Sized> Simulated for Box<T> {
    fn set_friction(&mut self, mu: f64) {
        (**self).set_friction(mu)
    }
}

/// A plant whose world the caller sets up: the simulators.
pub trait Simulated: Plant {
    /// The true friction of the next runs.
    fn set_friction(&mut self, mu: f64);
}

/// The internal simulator as a plant (one body).
pub struct InternalPlant {
    world: SimWorld,
    friction: Option<f64>,
    t: f64,
}

impl InternalPlant {
    pub fn new(model: Arc<SimModel>) -> InternalPlant {
        InternalPlant {
            world: SimWorld::new(model),
            friction: None,
            t: 0.0,
        }
    }

    /// The plant on friction `mu`.
    pub fn on(model: Arc<SimModel>, mu: f64) -> InternalPlant {
        let mut p = InternalPlant::new(model);
        p.set_friction(mu);
        p
    }
}

impl Simulated for InternalPlant {
    fn set_friction(&mut self, mu: f64) {
        self.friction = Some(mu);
    }
}

impl Plant for InternalPlant {
    fn start(&mut self, pose: Pose2) -> Result<(), PlantError> {
        let friction = self.friction.ok_or(PlantError::NotSetUp("friction"))?;
        let s = BodyState::at_rest(self.world.model(), pose.x, pose.y, pose.yaw);
        self.world
            .load(&[s], &[friction], DriveCommand { v: 0.0, curvature: 0.0 });
        self.t = 0.0;
        Ok(())
    }

    fn command(&mut self, cmd: DriveCommand) -> Result<(), PlantError> {
        self.world.command(cmd);
        Ok(())
    }

    fn advance(&mut self, seconds: f64) -> Result<PlantState, PlantError> {
        let dt = self.world.model().config.step;
        let steps = (seconds / dt).round() as u64;
        self.world.advance(steps);
        self.t += steps as f64 * dt;
        Ok(self.state())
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
