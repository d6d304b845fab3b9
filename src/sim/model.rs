//! What the simulator needs to know, derived once from the scenario: vehicle constants, the
//! terrain, the obstacles and the step. Shared read-only by every world in a batch.

use super::physics::Linkage;
use crate::geom::Shape;
use crate::scenario::{Loaded, SimulatorConfig};
use crate::terrain::Terrain;
use crate::vehicle::{ControlLaw, Geometry, Limits, Response, VehicleSpec, WheelRole};
use glam::DVec3;
use std::sync::Arc;

/// Per-wheel constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelSpec {
    pub role: WheelRole,
    /// Hardpoint relative to the CoM in the body frame (the wheel centre at zero travel).
    pub hardpoint: DVec3,
}

/// Vehicle constants in the form the systems use.
#[derive(Clone, Debug, PartialEq)]
pub struct VehicleModel {
    pub name: String,
    pub law: ControlLaw,
    pub geometry: Geometry,
    pub limits: Limits,
    pub mass: f64,
    pub inertia: DVec3,
    pub wheel_radius: f64,
    pub stiffness: f64,
    pub damping: f64,
    pub upper: f64,
    pub lower: f64,
    pub wheels: Vec<WheelSpec>,
    /// Rocker-bogie levers per side (left, right), for 6WRB vehicles.
    pub linkage: Option<Linkage>,
    /// Index in `wheels` of [front, middle, rear] for (left, right), when there is a linkage.
    pub linkage_slots: Option<[[usize; 3]; 2]>,
    /// tan of the roll limit and sin of the pitch limit (see `physics::tipped`).
    pub tan_max_roll: f64,
    pub sin_max_pitch: f64,
    /// Chassis box: half length, half width, and the underside below the CoM (m).
    pub half_length: f64,
    pub half_width: f64,
    pub underside: f64,
    /// Compression of every spring at rest on flat ground, m*g/(k*n).
    pub static_compression: f64,
    /// The vehicle's traction and actuation terms: every body's unless a particle drew its own.
    pub response: Response,
}

impl VehicleModel {
    pub fn from_spec(v: &VehicleSpec) -> VehicleModel {
        let n = v.wheels.len() as f64;
        let wheels: Vec<WheelSpec> = v
            .wheels
            .iter()
            .map(|w| WheelSpec {
                role: w.role,
                hardpoint: DVec3::new(w.x, w.y, -v.body.com_height),
            })
            .collect();
        let linkage = v.rocker_bogie.as_ref().map(|rb| {
            let x = |role| v.mount(role).map_or(0.0, |m| m.x);
            Linkage {
                front: x(WheelRole::LeftFront) - rb.rocker_pivot.0,
                bogie: rb.bogie_pivot.0 - rb.rocker_pivot.0,
                middle: x(WheelRole::LeftMiddle) - rb.bogie_pivot.0,
                rear: x(WheelRole::LeftRear) - rb.bogie_pivot.0,
                front_bar: rb.front_bar_length,
                rear_bar: rb.rear_bar_length,
                max_angle: rb.max_joint_angle_deg.to_radians(),
            }
        });
        let slots = linkage.and(linkage_slots(&wheels));
        // The wheels' mass rides with the chassis; the softness is a compliance in series
        // with the spring. Both are exact no-ops at their defaults (0).
        let mass = v.body.mass + n * v.wheel.mass;
        let k = v.suspension.stiffness;
        let stiffness = k / (1.0 + k * v.suspension.softness);
        VehicleModel {
            name: v.name.clone(),
            law: v.control,
            geometry: v.geometry(),
            limits: v.limits,
            mass,
            inertia: DVec3::new(v.body.inertia.0, v.body.inertia.1, v.body.inertia.2),
            wheel_radius: v.wheel.radius,
            stiffness,
            damping: v.suspension.damping,
            upper: v.suspension.upper_limit,
            lower: v.suspension.lower_limit,
            wheels,
            linkage_slots: slots,
            linkage,
            tan_max_roll: v.tip_over.max_roll_deg.to_radians().tan(),
            sin_max_pitch: v.tip_over.max_pitch_deg.to_radians().sin(),
            half_length: v.body.length / 2.0,
            half_width: v.body.width / 2.0,
            underside: -v.body.height / 2.0,
            static_compression: mass * super::physics::GRAVITY / (stiffness * n),
            response: v.response,
        }
    }

    /// `wheels * dt / m_eff` of wheel `slot` steered by `steer`, along and across the wheel: the
    /// chassis' effective mass at the wheel's contact point (body frame, at rest) per direction.
    pub fn implicit_factors(&self, slot: usize, steer: f64, dt: f64) -> (f64, f64) {
        let r = self.wheels[slot].hardpoint - DVec3::new(0.0, 0.0, self.wheel_radius);
        let inv_i = glam::DMat3::from_diagonal(self.inertia.recip());
        let (s, c) = steer.sin_cos();
        let n = self.wheels.len() as f64;
        let k = |d: DVec3| n * dt / super::physics::effective_mass(self.mass, &inv_i, r, d);
        (k(DVec3::new(c, s, 0.0)), k(DVec3::new(-s, c, 0.0)))
    }
}

/// Everything shared by the bodies of a batch.
#[derive(Clone, Debug)]
pub struct SimModel {
    pub vehicle: VehicleModel,
    pub terrain: Arc<Terrain>,
    pub keep_out: Arc<Vec<Shape>>,
    pub config: SimulatorConfig,
}

impl SimModel {
    pub fn new(
        vehicle: &VehicleSpec,
        terrain: Arc<Terrain>,
        keep_out: Vec<Shape>,
        config: SimulatorConfig,
    ) -> SimModel {
        SimModel {
            vehicle: VehicleModel::from_spec(vehicle),
            terrain,
            keep_out: Arc::new(keep_out),
            config,
        }
    }

    pub fn from_loaded(l: &Loaded) -> SimModel {
        SimModel::new(
            &l.vehicle,
            Arc::new(l.terrain.clone()),
            l.scenario.obstacles.keep_out.clone(),
            l.scenario.simulator.clone(),
        )
    }

    /// Whole simulator steps in `seconds` (actions are whole steps so replays are exact).
    pub fn steps_for(&self, seconds: f64) -> u64 {
        (seconds / self.config.step).round().max(0.0) as u64
    }
}

/// Index of each role in `wheels` as [front, middle, rear] for (left, right).
fn linkage_slots(wheels: &[WheelSpec]) -> Option<[[usize; 3]; 2]> {
    let f = |r| wheels.iter().position(|w| w.role == r);
    Some([
        [
            f(WheelRole::LeftFront)?,
            f(WheelRole::LeftMiddle)?,
            f(WheelRole::LeftRear)?,
        ],
        [
            f(WheelRole::RightFront)?,
            f(WheelRole::RightMiddle)?,
            f(WheelRole::RightRear)?,
        ],
    ])
}
