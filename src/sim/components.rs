//! Components and resources of the simulator world: a body is an entity, each wheel an entity
//! related to its body through [`WheelOf`] / [`Wheels`].

use super::model::SimModel;
use super::physics::RigidState;
use crate::control::DriveCommand;
use bevy_ecs::prelude::*;
use glam::{DMat3, DVec2, DVec3};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Why a body stopped being simulated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Failure {
    /// Roll or pitch beyond the vehicle's limit.
    TipOver,
    /// Too little progress for the command over the stuck window.
    Stuck,
    /// The chassis centre left the heightmap.
    OutOfMap,
    /// The chassis underside hit the ground or a rock.
    RockCollision,
    /// The chassis entered a keep-out zone.
    KeepOut,
    /// The state became non-finite (never leaves a step).
    NonFinite,
}

impl Failure {
    pub const ALL: [Failure; 6] = [
        Failure::TipOver,
        Failure::Stuck,
        Failure::OutOfMap,
        Failure::RockCollision,
        Failure::KeepOut,
        Failure::NonFinite,
    ];
    /// Position in [`Failure::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }
    pub fn label(self) -> &'static str {
        match self {
            Failure::TipOver => "tip-over",
            Failure::Stuck => "stuck",
            Failure::OutOfMap => "out-of-map",
            Failure::RockCollision => "rock-collision",
            Failure::KeepOut => "keep-out",
            Failure::NonFinite => "non-finite",
        }
    }
}

/// Marks a chassis; `index` is its position in the batch.
#[derive(Component, Clone, Copy, Debug)]
pub struct Body {
    pub index: usize,
}

/// Chassis rigid-body state, with what every wheel needs of its orientation computed once per
/// body per step, and whether it is still simulated (so wheel systems fetch one component).
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Chassis {
    pub state: RigidState,
    pub rotation: DMat3,
    pub inv_inertia: DMat3,
    pub alive: bool,
}

impl Chassis {
    pub fn new(state: RigidState, inertia: DVec3, alive: bool) -> Chassis {
        let rotation = DMat3::from_quat(state.q);
        let inv_inertia = super::physics::inv_inertia_from_rotation(&rotation, inertia);
        Chassis {
            state,
            rotation,
            inv_inertia,
            alive,
        }
    }
    pub fn up(&self) -> DVec3 {
        self.rotation.z_axis
    }
}

/// The friction coefficient this body is simulated with (a particle's draw).
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Friction(pub f64);

/// The traction and actuation terms this body is simulated with: the vehicle's, or a
/// particle's draw when the scenario makes them uncertain.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct BodyResponse(pub crate::vehicle::Response);

/// The body-level command; systems react when it changes.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct BodyCommand(pub DriveCommand);

/// Progress and failure bookkeeping.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Health {
    pub failure: Option<Failure>,
    /// Distance the chassis centre travelled in the plane, m.
    pub odometer: f64,
    /// Distance the commands asked for, m.
    pub commanded: f64,
    /// The current window of the stuck rule.
    pub window: super::stuck::StuckWindow,
    /// Steps simulated while alive.
    pub steps: u64,
}

impl Health {
    pub fn new(at: DVec2, t: f64) -> Health {
        Health {
            failure: None,
            odometer: 0.0,
            commanded: 0.0,
            window: super::stuck::StuckWindow::new(at, t),
            steps: 0,
        }
    }
    pub fn alive(&self) -> bool {
        self.failure.is_none()
    }
}

/// Rocker-bogie joint angles (left side rocker; bogies per side), 6WRB only.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct LinkageAngles {
    pub rocker: f64,
    pub bogie: [f64; 2],
}

/// The wheel's body.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
#[relationship(relationship_target = Wheels)]
pub struct WheelOf(pub Entity);

/// A body's wheels, in vehicle-file order.
#[derive(Component, Debug, Default, PartialEq, Eq)]
#[relationship_target(relationship = WheelOf, linked_spawn)]
pub struct Wheels(Vec<Entity>);

/// Which wheel of the vehicle this is (index into `VehicleModel::wheels`).
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct WheelSlot(pub usize);

/// What the control law asks of the wheel.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelDrive {
    pub rim_speed: f64,
    pub steer: f64,
    /// sin and cos of `steer`, computed when the command changes.
    pub steer_sin_cos: (f64, f64),
    /// `wheels * dt / m_eff` along and across the wheel, for the implicit tyre stiffness
    /// (depends on the steering, so it is computed when the command changes).
    pub implicit: (f64, f64),
}

/// Where the wheel meets the ground this step.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelContact {
    /// Compression for the wheel to touch the ground with the linkage at rest.
    pub raw: f64,
    /// Compression after the rocker-bogie lift (equals `raw` without a linkage).
    pub compression: f64,
    /// Raw compression of the previous step (for the damper).
    pub previous: f64,
    /// Upward ground normal at the wheel.
    pub normal: DVec3,
    /// Ground contact point, world frame.
    pub point: DVec3,
}

/// Forces the wheel puts on the chassis this step, and its slip.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelForce {
    pub force: DVec3,
    pub point: DVec3,
    pub load: f64,
    pub rim_speed: f64,
    pub ground_speed: f64,
    pub slipping: bool,
}

/// Shared, read-only simulation constants.
#[derive(Resource, Clone)]
pub struct Model(pub Arc<SimModel>);

/// Simulated time.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct Clock {
    pub t: f64,
    pub steps: u64,
}
