//! Semantic checks of a vehicle spec: every problem at once, each naming its field.

use super::{ControlLaw, VehicleSpec, WheelRole};
use crate::diag::Checker;

/// The ranges of the response terms (`prrt fit` searches inside them): a gain outside [0.2,
/// 2] or a friction scale beyond 10 is a different vehicle, not a calibration.
/// (field, how to read it, lowest, highest).
pub type ResponseRange = (&'static str, fn(&super::Response) -> f64, f64, f64);

pub const RESPONSE_RANGES: [ResponseRange; 6] = [
    ("response.friction_scale", |r| r.friction_scale, 0.05, 10.0),
    ("response.slip_stiffness", |r| r.slip_stiffness, 0.1, 100.0),
    ("response.rolling_resistance", |r| r.rolling_resistance, 0.0, 1.0),
    ("response.speed_gain", |r| r.speed_gain, 0.2, 2.0),
    ("response.curvature_gain", |r| r.curvature_gain, 0.2, 2.0),
    ("response.lateral_hold", |r| r.lateral_hold, 0.0, 1.0),
];

fn n_wheels(spec: &VehicleSpec) -> f64 {
    spec.wheels.len().max(1) as f64
}

/// Check `spec`; `c` resolves field paths (prefix `vehicle` when inline in a scenario).
pub fn validate_vehicle(spec: &VehicleSpec, c: &mut Checker) {
    if spec.name.trim().is_empty() {
        c.error("name", "expected a non-empty name");
    }
    match spec.control {
        ControlLaw::FourWheelBasic | ControlLaw::SixWheelAllSteer => {}
        ControlLaw::SixWheelBasic {
            middle_rear_speed_factor,
        } => {
            c.in_range("control.middle_rear_speed_factor", middle_rear_speed_factor, 0.0, 2.0);
        }
        ControlLaw::SixWheelRockerBogie {
            middle_rear_speed_factor,
            middle_steer_factor,
        } => {
            c.in_range("control.middle_rear_speed_factor", middle_rear_speed_factor, 0.0, 2.0);
            c.in_range("control.middle_steer_factor", middle_steer_factor, 0.0, 1.0);
        }
    }
    let l = &spec.limits;
    c.positive("limits.max_velocity", l.max_velocity);
    c.positive("limits.max_curvature", l.max_curvature);
    c.positive("limits.max_torque", l.max_torque);

    let b = &spec.body;
    c.positive("body.width", b.width);
    c.positive("body.height", b.height);
    c.positive("body.length", b.length);
    c.positive("body.mass", b.mass);
    c.positive("body.inertia", b.inertia.0);
    c.positive("body.inertia", b.inertia.1);
    c.positive("body.inertia", b.inertia.2);
    c.non_negative("body.com_height", b.com_height);

    c.positive("wheel.width", spec.wheel.width);
    c.positive("wheel.radius", spec.wheel.radius);
    c.positive("wheel.inertia", spec.wheel.inertia);
    c.non_negative("wheel.mass", spec.wheel.mass);
    if spec.wheel.mass * n_wheels(spec) > 10.0 * b.mass {
        c.error(
            "wheel.mass",
            "expected the wheels to weigh less than ten times the body",
        );
    }

    let r = &spec.response;
    for (field, value, lo, hi) in RESPONSE_RANGES.iter().map(|&(f, get, lo, hi)| (f, get(r), lo, hi)) {
        c.in_range(field, value, lo, hi);
    }

    let s = &spec.suspension;
    c.non_negative("suspension.upper_limit", s.upper_limit);
    c.in_range(
        "suspension.lower_limit",
        s.lower_limit,
        -crate::diag::MAX_MAGNITUDE,
        0.0,
    );
    c.positive("suspension.stiffness", s.stiffness);
    c.non_negative("suspension.damping", s.damping);
    c.non_negative("suspension.softness", s.softness);

    // The control law must find a wheel for every role it commands, and only those.
    let n = spec.control.wheel_count();
    let expected: &[WheelRole] = if n == 4 {
        &[
            WheelRole::LeftFront,
            WheelRole::RightFront,
            WheelRole::LeftRear,
            WheelRole::RightRear,
        ]
    } else {
        &WheelRole::ALL
    };
    if spec.wheels.len() != n {
        c.error(
            "wheels",
            format!(
                "control law {} needs {} wheels, the file lists {}",
                spec.control.label(),
                n,
                spec.wheels.len()
            ),
        );
    }
    for role in expected {
        let count = spec.wheels.iter().filter(|w| w.role == *role).count();
        if count != 1 {
            c.error("wheels", format!("expected exactly one {role:?} wheel, found {count}"));
        }
    }
    for (i, w) in spec.wheels.iter().enumerate() {
        c.finite(&format!("wheels[{i}].x"), w.x);
        c.finite(&format!("wheels[{i}].y"), w.y);
        // A mount further out than a body length is no part of this vehicle: the physics
        // plant would build joints the chassis cannot carry.
        let reach = spec.body.length.max(spec.body.width);
        for (axis, v) in [("x", w.x), ("y", w.y)] {
            if v.is_finite() && v.abs() > reach {
                c.error(
                    &format!("wheels[{i}].{axis}"),
                    format!("{v} m lies more than a body length or width ({reach} m) from the body centre"),
                );
            }
        }
        if !expected.contains(&w.role) {
            c.error(
                &format!("wheels[{i}].role"),
                format!("{:?} is not driven by the {} control law", w.role, spec.control.label()),
            );
        }
        if w.y.is_finite() && (w.y > 0.0) != w.role.is_left() {
            c.error(
                &format!("wheels[{i}].y"),
                format!(
                    "{:?} must be on the {} side (y {} 0), got {}",
                    w.role,
                    if w.role.is_left() { "left" } else { "right" },
                    if w.role.is_left() { ">" } else { "<" },
                    w.y
                ),
            );
        }
    }

    let t = &spec.tip_over;
    c.in_range("tip_over.max_roll_deg", t.max_roll_deg, 1.0, 89.0);
    c.in_range("tip_over.max_pitch_deg", t.max_pitch_deg, 1.0, 89.0);

    match (&spec.rocker_bogie, spec.control) {
        (None, ControlLaw::SixWheelRockerBogie { .. }) => {
            c.error(
                "rocker_bogie",
                "the 6WRB control law needs a rocker_bogie section (Table II)",
            );
        }
        (Some(rb), _) => {
            c.positive("rocker_bogie.bar_width", rb.bar_width);
            c.positive("rocker_bogie.bar_height", rb.bar_height);
            c.positive("rocker_bogie.front_bar_length", rb.front_bar_length);
            c.positive("rocker_bogie.rear_bar_length", rb.rear_bar_length);
            c.in_range("rocker_bogie.max_joint_angle_deg", rb.max_joint_angle_deg, 0.0, 89.0);
            // The pivots place the physics plant's joints: a NaN or infinite one passes no
            // geometry test and would only surface inside the physics engine.
            for (field, (x, z)) in [
                ("rocker_bogie.rocker_pivot", rb.rocker_pivot),
                ("rocker_bogie.bogie_pivot", rb.bogie_pivot),
            ] {
                if !(x.is_finite() && z.is_finite()) {
                    c.error(field, format!("expected finite (x, z) in metres, got ({x}, {z})"));
                } else if x.abs() > spec.body.length || z.abs() > spec.body.length {
                    c.error(
                        field,
                        format!(
                            "({x}, {z}) lies more than a body length ({} m) from the body centre",
                            spec.body.length
                        ),
                    );
                }
            }
            // The bars must be able to reach the wheels they carry.
            if let Some(front) = spec.mount(WheelRole::LeftFront) {
                let dx = front.x - rb.rocker_pivot.0;
                if rb.front_bar_length.is_finite() && dx.abs() > rb.front_bar_length {
                    c.error(
                        "rocker_bogie.front_bar_length",
                        format!(
                            "{} m cannot reach the front wheel {:.4} m ahead of the rocker pivot",
                            rb.front_bar_length,
                            dx.abs()
                        ),
                    );
                }
            }
            let dx = (rb.bogie_pivot.0 - rb.rocker_pivot.0).abs();
            if rb.rear_bar_length.is_finite() && dx > rb.rear_bar_length {
                c.error(
                    "rocker_bogie.rear_bar_length",
                    format!(
                        "{} m cannot reach the bogie pivot {dx:.4} m behind the rocker pivot",
                        rb.rear_bar_length
                    ),
                );
            }
        }
        _ => {}
    }
}

/// Fill what the file left out (`fields` says what it writes, under `prefix`: `vehicle.` when
/// inline in a scenario), then check the result: the ranges, and once they hold, that the
/// vehicle can stand on its wheels ([`super::consistency`]).
pub fn complete_and_check(spec: &mut VehicleSpec, fields: &crate::diag::FieldMap, prefix: &str, c: &mut Checker) {
    spec.derived = super::derive_missing(spec, |f| fields.has(&format!("{prefix}{f}")));
    validate_vehicle(spec, c);
    if !c.has_errors() {
        for (field, message) in super::consistency(spec, &spec.derived).errors {
            c.error(&field, message);
        }
    }
}
