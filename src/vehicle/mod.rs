//! Vehicle descriptions (PAPER.md Tables I, II, IV) as users script them in RON.
//!
//! The file carries the paper's values verbatim and our assumptions (mass, inertia, wheel
//! placement, rocker-bogie pivots, tip-over limits) next to them; [`Geometry`] derives what the
//! control laws need (half track `s`, half length `h`).

mod derive;
mod validate;

pub use derive::{DESIGN_SLOPE_DEG, Stance, consistency, derive_missing, derived_mounts, stance};
pub use validate::{RESPONSE_RANGES, complete_and_check, validate_vehicle};

use serde::{Deserialize, Serialize};

/// Which of the paper's control laws drives the wheels (PAPER.md §3).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ControlLaw {
    /// 4-wheeled basic: front wheels steer (Ackermann), all four driven.
    FourWheelBasic,
    /// 6-wheeled basic: as 4WB plus middle and rear wheels at `middle_rear_speed_factor`
    /// (the paper's 0.5) times the 4WB rear-wheel speed.
    SixWheelBasic { middle_rear_speed_factor: f64 },
    /// 6-wheeled rocker-bogie: as 6WB plus middle wheels steered at `middle_steer_factor`
    /// (the paper's 0.5) times the front angle on the same side.
    SixWheelRockerBogie {
        middle_rear_speed_factor: f64,
        middle_steer_factor: f64,
    },
    /// Six wheels, all steered (a FIDO-class rover, the executing vehicle of Table III): the
    /// corner wheels steer symmetrically about the middle axle line, where the instantaneous
    /// centre of rotation lies, and every wheel runs at its exact speed on its circle. Not one
    /// of the paper's planning models; it is what the planning models approximate.
    SixWheelAllSteer,
}

impl ControlLaw {
    pub fn label(&self) -> &'static str {
        match self {
            ControlLaw::FourWheelBasic => "4WB",
            ControlLaw::SixWheelBasic { .. } => "6WB",
            ControlLaw::SixWheelRockerBogie { .. } => "6WRB",
            ControlLaw::SixWheelAllSteer => "6WAS",
        }
    }
    pub fn wheel_count(&self) -> usize {
        match self {
            ControlLaw::FourWheelBasic => 4,
            _ => 6,
        }
    }
}

/// Command limits (Table I).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// m/s.
    pub max_velocity: f64,
    /// 1/m, the paper's theta_body,max.
    pub max_curvature: f64,
    /// N*m at each wheel (the paper gives no unit).
    pub max_torque: f64,
}

/// Chassis box and mass properties.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Body {
    /// dim_width, m.
    pub width: f64,
    /// dim_height, m.
    pub height: f64,
    /// dim_length, m.
    pub length: f64,
    /// kg (assumption: the paper gives none).
    pub mass: f64,
    /// Principal moments about body x (roll), y (pitch), z (yaw), kg*m^2 (assumption); left
    /// out, a solid box of the body's size and mass.
    #[serde(default = "derive::unset3")]
    pub inertia: (f64, f64, f64),
    /// Height of the centre of mass above the wheel axles at zero suspension travel, m
    /// (assumption); drives load transfer and tip-over. Left out, the box centred on the CoM
    /// with its underside one wheel radius above the axles.
    #[serde(default = "derive::unset")]
    pub com_height: f64,
}

/// Wheel size (Tables I, II, IV) and rotational inertia.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wheel {
    pub width: f64,
    pub radius: f64,
    /// kg*m^2 about the axle (assumption).
    pub inertia: f64,
    /// kg per wheel. The internal simulator's wheels are massless discs; this mass rides with
    /// the chassis (0 by default: the paper's vehicles give none). `prrt fit` finds it.
    #[serde(default)]
    pub mass: f64,
}

/// Suspension per wheel (Table I). Travel is measured from the unloaded position:
/// positive = compression.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Suspension {
    /// Maximum compression, m (Table I: +0.3).
    pub upper_limit: f64,
    /// Maximum extension (droop), m, negative (Table I: -0.3).
    pub lower_limit: f64,
    /// N/m.
    pub stiffness: f64,
    /// N*s/m.
    pub damping: f64,
    /// Constraint softness as in Vortex (Table I: 0), m/N: a compliance in series with the
    /// spring, so the internal simulator's spring rate is `k / (1 + k * softness)`.
    pub softness: f64,
}

/// Where a wheel sits; the control law addresses wheels by role.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum WheelRole {
    LeftFront,
    RightFront,
    LeftMiddle,
    RightMiddle,
    LeftRear,
    RightRear,
}

impl WheelRole {
    pub const ALL: [WheelRole; 6] = [
        WheelRole::LeftFront,
        WheelRole::RightFront,
        WheelRole::LeftMiddle,
        WheelRole::RightMiddle,
        WheelRole::LeftRear,
        WheelRole::RightRear,
    ];
    pub fn is_left(self) -> bool {
        matches!(self, WheelRole::LeftFront | WheelRole::LeftMiddle | WheelRole::LeftRear)
    }
    /// The same position on the other side.
    pub fn mirrored(self) -> WheelRole {
        match self {
            WheelRole::LeftFront => WheelRole::RightFront,
            WheelRole::RightFront => WheelRole::LeftFront,
            WheelRole::LeftMiddle => WheelRole::RightMiddle,
            WheelRole::RightMiddle => WheelRole::LeftMiddle,
            WheelRole::LeftRear => WheelRole::RightRear,
            WheelRole::RightRear => WheelRole::LeftRear,
        }
    }
    pub fn short(self) -> &'static str {
        match self {
            WheelRole::LeftFront => "lf",
            WheelRole::RightFront => "rf",
            WheelRole::LeftMiddle => "lm",
            WheelRole::RightMiddle => "rm",
            WheelRole::LeftRear => "lr",
            WheelRole::RightRear => "rr",
        }
    }
}

/// One wheel's mounting point in the body frame (x forward, y left, origin midway between the
/// front and rear axles at axle height).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelMount {
    pub role: WheelRole,
    pub x: f64,
    pub y: f64,
}

/// Rocker-bogie linkage (Table II bars plus our pivot assumptions), one per side.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RockerBogie {
    pub bar_width: f64,
    pub bar_height: f64,
    /// Rocker bar from the rocker pivot to the front wheel axle, m (Table II front).
    pub front_bar_length: f64,
    /// Rocker bar from the rocker pivot to the bogie pivot, m (Table II rear).
    pub rear_bar_length: f64,
    /// Rocker pivot on the body, (x, z) in the body frame, m (assumption); left out, above
    /// the middle axle where the front bar reaches the front axle.
    #[serde(default = "derive::unset2")]
    pub rocker_pivot: (f64, f64),
    /// Bogie pivot, (x, z) in the body frame at zero rocker angle, m (assumption); the bogie
    /// carries the middle and rear wheels. Left out, midway between the middle and rear
    /// axles, half a wheel radius above them.
    #[serde(default = "derive::unset2")]
    pub bogie_pivot: (f64, f64),
    /// Rocker and bogie angle limits, degrees (assumption).
    pub max_joint_angle_deg: f64,
}

/// When a vehicle counts as tipped over (assumption: the paper gives no limits).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TipOver {
    pub max_roll_deg: f64,
    pub max_pitch_deg: f64,
}

/// A vehicle file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "Vehicle")]
pub struct VehicleSpec {
    pub name: String,
    pub control: ControlLaw,
    pub limits: Limits,
    pub body: Body,
    pub wheel: Wheel,
    pub suspension: Suspension,
    /// Left out (or empty), derived from the body: axles at +-length/2, wheels at +-s.
    #[serde(default)]
    pub wheels: Vec<WheelMount>,
    #[serde(default)]
    pub rocker_bogie: Option<RockerBogie>,
    pub tip_over: TipOver,
    /// How ground and drive answer a command beyond the ideal model: the terms `prrt fit` finds
    /// from executions (neutral when absent).
    #[serde(default)]
    pub response: Response,
    /// The fields the file left out and prrt derived, with their values (for `check`).
    #[serde(skip)]
    pub derived: Vec<(String, String)>,
}

/// Traction and actuation terms of the internal simulator that the paper's ideal model leaves
/// out. The neutral values reproduce it exactly; fitted values (`prrt fit`) say how a real
/// plant's soil and drive differ. A scenario may make any of them uncertain per particle.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Response {
    /// Multiplies the terrain's friction coefficient (soil weaker or stronger than mapped).
    pub friction_scale: f64,
    /// Tyre force per unit load per m/s of slip velocity, 1/(m/s): the slope of the slip law
    /// below the friction cap.
    pub slip_stiffness: f64,
    /// Rolling-resistance coefficient: a drag of `c * load` against each wheel's rolling
    /// (sinkage, bulldozing, bearing losses).
    pub rolling_resistance: f64,
    /// Rim speed reached per commanded speed (wheel-speed calibration, tyre radius).
    pub speed_gain: f64,
    /// Path curvature steered per commanded curvature (steering compliance, scrub).
    pub curvature_gain: f64,
    /// Share (0 to 1) of the slope's sideways pull on each wheel that its tyre holds
    /// statically. A slip law makes a force from a slip velocity, so on a side slope the ideal
    /// model creeps downhill at the speed whose slip force carries the pull (the step's
    /// implicit stiffness caps how small that speed gets: about 0.14 m/s on 12 degrees for
    /// the 4WB); a Coulomb contact (the physics plant's, a real tyre's) holds until the
    /// friction cap and creeps a few cm in 6 m. A hold of 1 cancels the pull before the cap.
    pub lateral_hold: f64,
}

impl Response {
    /// The ideal model: every term neutral.
    pub const NEUTRAL: Response = Response {
        friction_scale: 1.0,
        slip_stiffness: crate::sim::SLIP_STIFFNESS,
        rolling_resistance: 0.0,
        speed_gain: 1.0,
        curvature_gain: 1.0,
        lateral_hold: 0.0,
    };
}

impl Default for Response {
    fn default() -> Self {
        Response::NEUTRAL
    }
}

/// Quantities the control laws use, derived from the spec as PAPER.md §2 defines them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geometry {
    /// Half track as printed: dim_width/2 + wheel_width.
    pub s: f64,
    /// Half length: dim_length/2 (front-to-rear wheelbase is 2h).
    pub h: f64,
}

impl Geometry {
    pub fn of(spec: &VehicleSpec) -> Geometry {
        Geometry {
            s: spec.body.width / 2.0 + spec.wheel.width,
            h: spec.body.length / 2.0,
        }
    }
    pub fn wheelbase(&self) -> f64 {
        2.0 * self.h
    }
}

impl VehicleSpec {
    pub fn geometry(&self) -> Geometry {
        Geometry::of(self)
    }
    /// Radius of the tightest turn the limits allow, m (of the body reference point on the
    /// rear axle line).
    pub fn min_turn_radius(&self) -> f64 {
        1.0 / self.limits.max_curvature
    }
    pub fn mount(&self, role: WheelRole) -> Option<&WheelMount> {
        self.wheels.iter().find(|w| w.role == role)
    }
}
