//! Geometry a vehicle file may leave out, derived from the sizes it gives, and what a
//! newcomer scripting a variant needs to see before planning: the static sag, the ground
//! clearance, the torque margin on a slope, and warnings where explicit mounts contradict
//! the body. A copy of a shipped vehicle with a wider body and the old wheel mounts passes
//! every range check and still plans with wheels inside the chassis; these checks say so.

use super::{ControlLaw, RockerBogie, VehicleSpec, WheelMount, WheelRole};
use crate::sim::physics::GRAVITY;

/// Serde default of a field prrt derives when the file leaves it out.
pub(super) fn unset() -> f64 {
    f64::NAN
}
pub(super) fn unset2() -> (f64, f64) {
    (f64::NAN, f64::NAN)
}
pub(super) fn unset3() -> (f64, f64, f64) {
    (f64::NAN, f64::NAN, f64::NAN)
}

/// Bogie pivot height above the axles when derived: half a wheel radius.
const BOGIE_PIVOT_RADII: f64 = 0.5;
/// Mounts within this of where the body puts them agree with it, m.
const MOUNT_TOLERANCE: f64 = 0.01;
/// The slope `check` quotes the torque margin on, degrees (planetary rovers are specified to
/// climb 20-30 degrees; MER's rating is 30).
pub const DESIGN_SLOPE_DEG: f64 = 30.0;

/// The wheel mounts the body implies: axles at +-length/2 (and the middle axle midway),
/// wheels at +-s = +-(width/2 + wheel width), as the control laws assume (PAPER.md §2).
pub fn derived_mounts(spec: &VehicleSpec) -> Vec<WheelMount> {
    let g = spec.geometry();
    let roles: &[WheelRole] = match spec.control.wheel_count() {
        4 => &[
            WheelRole::LeftFront,
            WheelRole::RightFront,
            WheelRole::LeftRear,
            WheelRole::RightRear,
        ],
        _ => &WheelRole::ALL,
    };
    roles
        .iter()
        .map(|&role| WheelMount {
            role,
            x: expected_x(role, g.h),
            y: if role.is_left() { g.s } else { -g.s },
        })
        .collect()
}

fn expected_x(role: WheelRole, h: f64) -> f64 {
    match role {
        WheelRole::LeftFront | WheelRole::RightFront => h,
        WheelRole::LeftMiddle | WheelRole::RightMiddle => 0.0,
        WheelRole::LeftRear | WheelRole::RightRear => -h,
    }
}

/// Fill every field the file left out (`written(path)` says whether the file writes it: an
/// explicit NaN stays, for validation to refuse); returns the fields derived, each with its
/// value, for `check` to print.
pub fn derive_missing(spec: &mut VehicleSpec, written: impl Fn(&str) -> bool) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let b = spec.body;
    if !written("body.com_height") {
        // The chassis box centred on the CoM, its underside one wheel radius above the axles.
        spec.body.com_height = spec.wheel.radius + b.height / 2.0;
        out.push((
            "body.com_height".into(),
            format!("{:.4} m (wheel radius + height/2)", spec.body.com_height),
        ));
    }
    if !written("body.inertia") {
        let m = b.mass / 12.0;
        let (w, l, h) = (b.width, b.length, b.height);
        spec.body.inertia = (m * (w * w + h * h), m * (l * l + h * h), m * (w * w + l * l));
        let i = spec.body.inertia;
        out.push((
            "body.inertia".into(),
            format!("({:.4}, {:.4}, {:.4}) kg*m^2 (solid box)", i.0, i.1, i.2),
        ));
    }
    if !written("wheels") {
        spec.wheels = derived_mounts(spec);
        let g = spec.geometry();
        out.push((
            "wheels".into(),
            format!(
                "axles at x = +-{:.4} m (length/2), wheels at y = +-{:.4} m (s)",
                g.h, g.s
            ),
        ));
    }
    let front_x = spec.mount(WheelRole::LeftFront).map_or(0.0, |m| m.x);
    let middle_x = spec.mount(WheelRole::LeftMiddle).map_or(0.0, |m| m.x);
    let rear_x = spec.mount(WheelRole::LeftRear).map_or(0.0, |m| m.x);
    let radius = spec.wheel.radius;
    if let Some(rb) = spec.rocker_bogie.as_mut() {
        let unwritten = (
            !written("rocker_bogie.rocker_pivot"),
            !written("rocker_bogie.bogie_pivot"),
        );
        derive_linkage(rb, unwritten, (front_x, middle_x, rear_x), radius, &mut out);
    }
    out
}

/// The rocker pivot above the middle axle, where the front bar from it reaches the front
/// axle; the bogie pivot midway between the middle and rear axles, half a wheel radius up.
fn derive_linkage(
    rb: &mut RockerBogie,
    (rocker, bogie): (bool, bool),
    (front, middle, rear): (f64, f64, f64),
    radius: f64,
    out: &mut Vec<(String, String)>,
) {
    if rocker {
        let dx = front - middle;
        let z = (rb.front_bar_length.powi(2) - dx * dx).max(0.0).sqrt();
        rb.rocker_pivot = (middle, z);
        out.push((
            "rocker_bogie.rocker_pivot".into(),
            format!(
                "({:.4}, {:.4}) m (above the middle axle, front_bar_length from the front axle)",
                middle, z
            ),
        ));
    }
    if bogie {
        rb.bogie_pivot = (0.5 * (middle + rear), BOGIE_PIVOT_RADII * radius);
        out.push((
            "rocker_bogie.bogie_pivot".into(),
            format!(
                "({:.4}, {:.4}) m (midway between the middle and rear axles)",
                rb.bogie_pivot.0, rb.bogie_pivot.1
            ),
        ));
    }
}

/// What the vehicle does standing and climbing, for `check`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stance {
    /// Spring compression at rest on flat ground, m.
    pub sag: f64,
    /// Chassis underside above flat ground at rest, m (negative: it rests on the ground).
    pub clearance: f64,
    /// Wheel torque the steepest design slope needs, per wheel, N*m.
    pub torque_needed: f64,
    /// max_torque / torque_needed on the design slope.
    pub torque_margin: f64,
    /// The slope the margin is quoted on, degrees (the design slope, or the tip-over pitch
    /// if lower).
    pub slope_deg: f64,
}

/// Sag, clearance and torque margin of a vehicle whose geometry is complete.
pub fn stance(spec: &VehicleSpec) -> Stance {
    let n = spec.wheels.len().max(1) as f64;
    let mass = spec.body.mass + n * spec.wheel.mass;
    let k = spec.suspension.stiffness / (1.0 + spec.suspension.stiffness * spec.suspension.softness);
    let sag = (mass * GRAVITY / (n * k)).min(spec.suspension.upper_limit);
    let clearance = spec.wheel.radius + spec.body.com_height - spec.body.height / 2.0 - sag;
    let slope_deg = DESIGN_SLOPE_DEG.min(spec.tip_over.max_pitch_deg);
    let torque_needed = mass * GRAVITY * slope_deg.to_radians().sin() * spec.wheel.radius / n;
    Stance {
        sag,
        clearance,
        torque_needed,
        torque_margin: spec.limits.max_torque / torque_needed,
        slope_deg,
    }
}

/// What [`consistency`] found, as (field, message) pairs.
#[derive(Debug, Default)]
pub struct Consistency {
    pub errors: Vec<(String, String)>,
    pub warnings: Vec<(String, String)>,
}

/// Problems that pass every range check but make a vehicle that cannot work as scripted:
/// (field, message). A chassis resting on flat ground is an error (every particle of every
/// plan would fail); mounts that contradict the body are warnings.
pub fn consistency(spec: &VehicleSpec, derived: &[(String, String)]) -> Consistency {
    let (mut errors, mut warnings) = (Vec::new(), Vec::new());
    let st = stance(spec);
    let n = spec.wheels.len().max(1) as f64;
    let mass_springs = spec.body.mass + n * spec.wheel.mass;
    let uncompressed = spec.wheel.radius + spec.body.com_height - spec.body.height / 2.0;
    if st.clearance <= 0.0 {
        let needed_k = mass_springs * GRAVITY / (n * uncompressed.max(1e-6));
        errors.push((
            "body.mass".into(),
            format!(
                "the chassis rests on flat ground: {} kg on {} springs of {} N/m sag {:.3} m, more than the {:.3} m between \
its underside and the ground (wheel radius + com_height - height/2); raise suspension.stiffness above {:.0} N/m, \
lower the mass or raise body.com_height",
                mass_springs, n, spec.suspension.stiffness, st.sag, uncompressed, needed_k
            ),
        ));
    } else if st.sag >= spec.suspension.upper_limit {
        errors.push((
            "suspension.stiffness".into(),
            format!(
                "the springs bottom out at rest: the static sag reaches suspension.upper_limit {} m",
                spec.suspension.upper_limit
            ),
        ));
    }
    if derived.iter().any(|(f, _)| f == "wheels") {
        return Consistency { errors, warnings };
    }
    let g = spec.geometry();
    for (i, m) in spec.wheels.iter().enumerate() {
        let (ex, ey) = (expected_x(m.role, g.h), if m.role.is_left() { g.s } else { -g.s });
        if (m.x - ex).abs() > MOUNT_TOLERANCE && !matches!(spec.control, ControlLaw::SixWheelAllSteer) {
            warnings.push((
                format!("wheels[{i}].x"),
                format!(
                    "{:.4} m, but body.length/2 puts the {:?} axle at {:.4} m (the control laws use h = {:.4} m); \
delete `wheels` to derive the mounts from the body",
                    m.x, m.role, ex, g.h
                ),
            ));
        }
        if (m.y - ey).abs() > MOUNT_TOLERANCE {
            warnings.push((
                format!("wheels[{i}].y"),
                format!(
                    "{:.4} m, but body.width/2 + wheel.width puts the wheel at {:.4} m (the control laws use s = {:.4} m); \
delete `wheels` to derive the mounts from the body",
                    m.y, ey, g.s
                ),
            ));
        }
    }
    Consistency { errors, warnings }
}
