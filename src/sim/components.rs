//! Per-body records, and each block's model and clock; the columns are in
//! [`super::lanes`].

use super::model::SimModel;
use bevy_ecs::prelude::*;
use glam::DVec2;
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

/// Progress and failure bookkeeping.
#[derive(Clone, Copy, Debug, PartialEq)]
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
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LinkageAngles {
    pub rocker: f64,
    pub bogie: [f64; 2],
}

/// The read-only simulation constants a batch is stepped under. A component of the batch
/// entity, not a resource: the system reads it with the columns in the query fetch it makes
/// anyway, where a resource costs a lookup per run (docs/BENCHMARKS.md).
#[derive(Component, Clone)]
pub struct Model(pub Arc<SimModel>);

/// The batch's simulated time and the steps the schedule's next run takes: a component beside
/// its columns, read in the same query fetch as they are.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct Clock {
    pub t: f64,
    pub steps: u64,
    /// Steps the next run of the schedule advances the batch, set by
    /// [`SimWorld::advance`](crate::sim::SimWorld::advance) before it runs the schedule.
    pub burst: u64,
}
