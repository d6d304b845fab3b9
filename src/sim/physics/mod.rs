//! The internal simulator's physics as pure functions on plain values, so each piece is tested
//! on its own and the ECS systems only gather and scatter components.
//!
//! Model (a "raycast" wheeled vehicle, the usual fast rough-terrain model):
//! - each wheel hangs from a hardpoint on the rigid chassis on a spring-damper along the body's
//!   up axis (Table I stiffness, damping and travel limits, bump stop beyond the upper limit);
//! - the wheel is a massless disc on a speed servo: it turns at the commanded rim speed unless
//!   the motor torque cap is reached; the tyre force grows with the slip velocity (rim speed
//!   minus ground speed, and the lateral ground speed) and is capped by the friction circle
//!   `mu * N`, so wheels slip when the terrain cannot carry the command;
//! - the chassis integrates gravity, suspension and tyre forces and their moments (semi-implicit
//!   Euler), which is where pitch and roll come from.

mod turn;
pub use turn::{SMALL_ANGLE, is_small_angle, sin_cos, small_sin_cos, turned};

use glam::{DMat3, DQuat, DVec3, EulerRot};

/// Tyre force per unit load per m/s of slip velocity (1/(m/s)): full friction at 0.2 m/s slip.
/// Chosen so the tyre stays explicit-stable at a 5 ms step (assumption, see docs/SIMULATOR.md).
pub const SLIP_STIFFNESS: f64 = 5.0;
/// Bump-stop stiffness as a multiple of the suspension stiffness.
pub const BUMP_STOP_FACTOR: f64 = 50.0;
pub const GRAVITY: f64 = 9.81;

/// Rigid-body state of the chassis (CoM position, orientation, world-frame velocities).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidState {
    pub p: DVec3,
    pub q: DQuat,
    pub v: DVec3,
    pub w: DVec3,
}

impl RigidState {
    pub fn is_finite(&self) -> bool {
        self.p.is_finite() && self.q.is_finite() && self.v.is_finite() && self.w.is_finite()
    }
    /// (yaw, pitch, roll), ZYX order.
    pub fn euler(&self) -> (f64, f64, f64) {
        self.q.to_euler(EulerRot::ZYX)
    }
    pub fn up(&self) -> DVec3 {
        self.q * DVec3::Z
    }
}

/// True when the chassis with rotation `r` is rolled or pitched beyond the limits (ZYX Euler
/// angles), tested on the rotation matrix without trigonometry.
#[inline]
pub fn tipped(r: &DMat3, tan_max_roll: f64, sin_max_pitch: f64) -> bool {
    // pitch = asin(-r20), roll = atan2(r21, r22) with r_ij = row i, column j.
    let (r20, r21, r22) = (r.x_axis.z, r.y_axis.z, r.z_axis.z);
    let pitch_out = r20.abs() > sin_max_pitch;
    // `|`, not `||`: no branch, so that a lane loop over bodies vectorises.
    let roll_out = (r22 <= 0.0) | (r21.abs() > tan_max_roll * r22);
    pitch_out | roll_out
}

/// Suspension compression at which a wheel just touches the ground, measured from the unloaded
/// position along the body's up axis (positive = compressed).
#[inline]
pub fn raw_compression(hardpoint: DVec3, up_z: f64, ground: f64, wheel_radius: f64) -> f64 {
    (ground + wheel_radius - hardpoint.z) / up_z.max(0.2)
}

/// Spring-damper force (N, >= 0) for compression `c` moving at `c_dot`, with a stiff bump stop
/// past `upper`. Returns 0 when the wheel hangs below `lower` (off the ground).
#[inline]
pub fn suspension_force(c: f64, c_dot: f64, k: f64, d: f64, lower: f64, upper: f64) -> f64 {
    if c <= 0.0 || c < lower {
        return 0.0;
    }
    let mut f = k * c + d * c_dot;
    if c > upper {
        f += BUMP_STOP_FACTOR * k * (c - upper);
    }
    f.max(0.0)
}

/// Tyre forces in the ground plane for one wheel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Traction {
    /// Along the wheel's rolling direction, N.
    pub longitudinal: f64,
    /// Along the wheel's axle direction, N.
    pub lateral: f64,
    /// Actual rim speed, m/s (differs from the command when torque-limited).
    pub rim_speed: f64,
    /// True when the friction circle capped the force.
    pub slipping: bool,
}

/// Friction-limited tyre force: `rim_cmd` commanded rim speed, `v_long`/`v_lat` ground speed of
/// the contact point along/across the wheel, `load` the normal force, `mu` the friction
/// coefficient, `max_force` the motor torque cap divided by the wheel radius.
/// `stiffness` gives the slip stiffness (N per m/s) along and across the wheel, usually
/// [`slip_stiffness`]; `hold` is a lateral force the tyre carries without slipping (the
/// response's lateral hold of a side slope's pull), inside the same friction circle.
#[inline]
pub fn traction(
    rim_cmd: f64,
    (v_long, v_lat): (f64, f64),
    load: f64,
    mu: f64,
    max_force: f64,
    stiffness: (f64, f64),
    hold: f64,
) -> Traction {
    if load <= 0.0 {
        return Traction {
            longitudinal: 0.0,
            lateral: 0.0,
            rim_speed: rim_cmd,
            slipping: false,
        };
    }
    let (cx, cy) = stiffness;
    let mut fx = cx * (rim_cmd - v_long);
    let mut rim = rim_cmd;
    if fx.abs() > max_force {
        // The motor cannot hold the commanded speed: the wheel runs where the tyre takes the cap.
        fx = max_force.copysign(fx);
        rim = v_long + fx / cx;
    }
    let mut fy = -cy * v_lat;
    if hold != 0.0 {
        fy += hold;
    }
    let cap = mu.max(0.0) * load;
    let mag = (fx * fx + fy * fy).sqrt();
    let slipping = mag > cap;
    if slipping {
        let s = cap / mag;
        fx *= s;
        fy *= s;
    }
    Traction {
        longitudinal: fx,
        lateral: fy,
        rim_speed: rim,
        slipping,
    }
}

/// Slip stiffness of one of `wheels` tyres with normal `load`, along a direction in which the
/// chassis has effective mass `m_eff` at the contact point: `SLIP_STIFFNESS * load`, made
/// implicit (backward Euler) for the step `dt` so that all wheels together can never reverse a
/// slip velocity within one step, however light the chassis is about that direction.
#[inline]
pub fn slip_stiffness(load: f64, m_eff: f64, wheels: f64, dt: f64) -> f64 {
    implicit_stiffness(SLIP_STIFFNESS * load, wheels * dt / m_eff)
}

/// [`slip_stiffness`] of a tyre whose explicit slip stiffness is `c` (N per m/s), with
/// `wheels * dt / m_eff` precomputed as `k`.
#[inline]
pub fn implicit_stiffness(c: f64, k: f64) -> f64 {
    c / (1.0 + c * k)
}

/// [`implicit_stiffness`] along and across the wheel with one division; `c` is the explicit
/// slip stiffness (the vehicle's slip law times the load).
#[inline]
pub fn implicit_stiffness_pair(c: f64, (k_long, k_lat): (f64, f64)) -> (f64, f64) {
    let (a, b) = (1.0 + c * k_long, 1.0 + c * k_lat);
    let inv = c / (a * b);
    (inv * b, inv * a)
}

/// Rolling resistance of a wheel with `load` rolling at `v_long`: a drag of `coefficient *
/// load` against the motion, ramped linearly below 5 cm/s so a wheel at rest feels none.
#[inline]
pub fn rolling_drag(coefficient: f64, load: f64, v_long: f64) -> f64 {
    -coefficient * load.max(0.0) * (v_long / 0.05).clamp(-1.0, 1.0)
}

/// Effective mass of a rigid body at offset `r` from its CoM along unit direction `d`.
#[inline]
pub fn effective_mass(mass: f64, inv_inertia_world: &DMat3, r: DVec3, d: DVec3) -> f64 {
    let rd = r.cross(d);
    1.0 / (1.0 / mass + rd.dot(*inv_inertia_world * rd))
}

/// Inverse inertia in the world frame for orientation `q` and body-frame principal moments.
#[inline]
pub fn inv_inertia_world(q: DQuat, inertia_body: DVec3) -> DMat3 {
    inv_inertia_from_rotation(&DMat3::from_quat(q), inertia_body)
}

/// R diag(1/I) R^T as a sum of three scaled outer products of R's columns.
#[inline]
pub fn inv_inertia_from_rotation(r: &DMat3, inertia_body: DVec3) -> DMat3 {
    let inv = inertia_body.recip();
    let outer = |c: DVec3, k: f64| DMat3::from_cols(c * (c.x * k), c * (c.y * k), c * (c.z * k));
    outer(r.x_axis, inv.x) + outer(r.y_axis, inv.y) + outer(r.z_axis, inv.z)
}

/// Rolling (forward) and axle (lateral) unit vectors of a wheel steered by `steer` on a surface
/// with upward normal `n`.
#[inline]
pub fn wheel_axes(rotation: &DMat3, steer_sin_cos: (f64, f64), n: DVec3) -> (DVec3, DVec3) {
    let (s, c) = steer_sin_cos;
    let t = rotation.x_axis * c + rotation.y_axis * s;
    let f = (t - n * t.dot(n)).normalize_or(DVec3::X);
    (f, n.cross(f))
}

/// One semi-implicit Euler step of the chassis under `force` and `torque` (world frame, about
/// the CoM); gravity is added here. `rotation` and `inv_inertia_world` belong to `s.q`;
/// `mass` is (kg, principal moments in the body frame).
pub fn integrate(
    s: &RigidState,
    rotation: &DMat3,
    inv_inertia_world: &DMat3,
    (force, torque): (DVec3, DVec3),
    (mass, inertia_body): (f64, DVec3),
    dt: f64,
) -> RigidState {
    let (p, v, w) = integrate_motion(
        (s.p, s.v, s.w),
        rotation,
        inv_inertia_world,
        (force, torque),
        (mass, inertia_body),
        dt,
    );
    let turn = w * dt;
    let angle = turn.length();
    let q = turned(s.q, turn, angle, sin_cos(angle * 0.5));
    RigidState { p, q, v, w }
}

/// The new position and velocities of [`integrate`] (its orientation is [`turned`]'s).
#[inline(always)]
pub fn integrate_motion(
    (p, v, w): (DVec3, DVec3, DVec3),
    rotation: &DMat3,
    inv_inertia_world: &DMat3,
    (force, torque): (DVec3, DVec3),
    (mass, inertia_body): (f64, DVec3),
    dt: f64,
) -> (DVec3, DVec3, DVec3) {
    let v = v + (force / mass + DVec3::new(0.0, 0.0, -GRAVITY)) * dt;
    // Gyroscopic term w x (I w), with I w = R (I_body (R^T w)).
    let iw = *rotation * (inertia_body * (rotation.transpose() * w));
    let w = w + *inv_inertia_world * (torque - w.cross(iw)) * dt;
    let p = p + v * dt;
    (p, v, w)
}

/// Rocker-bogie geometry of one side, as horizontal lever arms (m) in the body frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Linkage {
    /// Front wheel ahead of the rocker pivot (> 0).
    pub front: f64,
    /// Bogie pivot relative to the rocker pivot (< 0, behind).
    pub bogie: f64,
    /// Middle wheel relative to the bogie pivot (> 0).
    pub middle: f64,
    /// Rear wheel relative to the bogie pivot (< 0).
    pub rear: f64,
    /// Table II bar lengths, the radii of the front wheel's and the bogie pivot's arcs.
    pub front_bar: f64,
    pub rear_bar: f64,
    pub max_angle: f64,
}

/// Joint angles of a differential rocker-bogie (both sides) so the six springs share the load:
/// each bogie pivot carries no torque, and the differential makes the left and right rocker
/// torques equal with opposite angles. `raw` holds the raw compressions of
/// [front, middle, rear] for the left side then the right side. Returns the wheel lift offsets
/// (m, + = up relative to the body) in the same order, and the rocker angle (left side).
pub fn conform(l: &Linkage, raw: [[f64; 3]; 2]) -> ([[f64; 3]; 2], f64, [f64; 2]) {
    let t = rocker_angle(l, raw);
    let (lifts, phis) = linkage_lifts(l, raw, sin_cos(t));
    (lifts, t, phis)
}

/// The bogie angle of one side ([front, middle, rear] raw compressions) whose pivot carries no
/// torque, with the bogie pivot lifted by `lift_bogie`.
#[inline(always)]
fn bogie_angle(l: &Linkage, side: &[f64; 3], lift_bogie: f64) -> f64 {
    let (m, n) = (l.middle, l.rear);
    ((side[1] - lift_bogie) * m + (side[2] - lift_bogie) * n) / (m * m + n * n)
}

/// The left rocker angle of [`conform`] (the right one is its negative).
#[inline(always)]
pub fn rocker_angle(l: &Linkage, raw: [[f64; 3]; 2]) -> f64 {
    // Rocker torque about the pivot (springs equal, so stiffness cancels) for rocker angle t.
    let torque = |side: &[f64; 3], t: f64| -> f64 {
        let lift_f = l.front * t;
        let lift_b = l.bogie * t;
        let phi = bogie_angle(l, side, lift_b).clamp(-l.max_angle, l.max_angle);
        let c_f = side[0] - lift_f;
        let c_m = side[1] - lift_b - l.middle * phi;
        let c_r = side[2] - lift_b - l.rear * phi;
        c_f * l.front + (c_m + c_r) * l.bogie
    };
    // Left rocker at +t, right at -t; solve torque_L(t) = torque_R(-t). Both torques are
    // linear in t with the same slope while the bogies are within their limits:
    // d tau / dt = -front^2 + bogie * (-2 bogie - (m + n) d phi / dt), d phi / dt =
    // -bogie (m + n) / (m^2 + n^2); the difference therefore has twice that slope.
    let (m, n) = (l.middle, l.rear);
    let dphi = -l.bogie * (m + n) / (m * m + n * n);
    let slope = 2.0 * (-l.front * l.front + l.bogie * (-2.0 * l.bogie - (m + n) * dphi));
    let g0 = torque(&raw[0], 0.0) - torque(&raw[1], 0.0);
    if slope.abs() > 1e-12 {
        (-g0 / slope).clamp(-l.max_angle, l.max_angle)
    } else {
        0.0
    }
}

/// The wheel lifts and bogie angles of [`conform`] for the rocker angle whose sine and cosine
/// are given.
#[inline(always)]
pub fn linkage_lifts(l: &Linkage, raw: [[f64; 3]; 2], (sin_t, cos_t): (f64, f64)) -> ([[f64; 3]; 2], [f64; 2]) {
    let mut lifts = [[0.0; 3]; 2];
    let mut phis = [0.0; 2];
    for (side, sign) in [(0usize, 1.0), (1, -1.0)] {
        let (sin_th, cos_th) = (sign * sin_t, cos_t);
        let lift_f = arc_lift(l.front, bar_drop(l.front, l.front_bar), sin_th, cos_th);
        let lift_b = arc_lift(l.bogie, bar_drop(l.bogie, l.rear_bar), sin_th, cos_th);
        let phi = bogie_angle(l, &raw[side], lift_b).clamp(-l.max_angle, l.max_angle);
        phis[side] = phi;
        // The bogie's bar length is not in Table II: its wheels move on the lever model the
        // balance above was solved with (exactly balanced, no transcendental per step).
        lifts[side] = [lift_f, lift_b + l.middle * phi, lift_b + l.rear * phi];
    }
    (lifts, phis)
}

/// How far a bar end at horizontal lever `a` hangs below its pivot when the bar of length `len`
/// is at rest.
#[inline]
pub fn bar_drop(a: f64, len: f64) -> f64 {
    let len = len.max(a.abs());
    (len * len - a * a).max(0.0).sqrt()
}

/// Upward displacement of a bar end at (a, -drop) from the pivot when the bar turns by an angle
/// with the given sine and cosine (positive lifts points ahead of the pivot): the exact arc, so
/// the bar keeps its Table II length; small angles give `a * theta`.
#[inline]
pub fn arc_lift(a: f64, drop: f64, sin: f64, cos: f64) -> f64 {
    a * sin + drop * (1.0 - cos)
}

/// [`arc_lift`] for a bar of length `len` turned by `theta`.
pub fn arc_offset_up(a: f64, len: f64, theta: f64) -> f64 {
    let (s, c) = theta.sin_cos();
    arc_lift(a, bar_drop(a, len), s, c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suspension_spring_damper_limits() {
        assert_eq!(suspension_force(-0.01, 0.0, 800.0, 200.0, -0.3, 0.3), 0.0);
        assert!((suspension_force(0.1, 0.0, 800.0, 200.0, -0.3, 0.3) - 80.0).abs() < 1e-12);
        assert!((suspension_force(0.1, 0.2, 800.0, 200.0, -0.3, 0.3) - 120.0).abs() < 1e-12);
        // Past the upper limit the bump stop adds 50 k per metre.
        assert!((suspension_force(0.31, 0.0, 800.0, 200.0, -0.3, 0.3) - (248.0 + 400.0)).abs() < 1e-9);
        // A fast extension cannot pull the wheel down.
        assert_eq!(suspension_force(0.05, -10.0, 800.0, 200.0, -0.3, 0.3), 0.0);
    }

    #[test]
    fn traction_is_friction_limited() {
        // Rolling without slip: no force.
        let t = traction(1.0, (1.0, 0.0), 100.0, 0.5, 1e6, (500.0, 500.0), 0.0);
        assert_eq!((t.longitudinal, t.lateral, t.slipping), (0.0, 0.0, false));
        // Small slip: linear, 5 * N * slip.
        let t = traction(1.0, (0.95, 0.0), 100.0, 0.5, 1e6, (500.0, 500.0), 0.0);
        assert!((t.longitudinal - 25.0).abs() < 1e-9 && !t.slipping);
        // Large slip saturates at mu N, direction kept.
        let t = traction(1.0, (0.0, 1.0), 100.0, 0.5, 1e6, (500.0, 500.0), 0.0);
        assert!(t.slipping);
        assert!(((t.longitudinal.powi(2) + t.lateral.powi(2)).sqrt() - 50.0).abs() < 1e-9);
        assert!(t.longitudinal > 0.0 && t.lateral < 0.0);
        // Torque cap: the wheel cannot hold its commanded speed.
        let t = traction(1.0, (0.0, 0.0), 100.0, 10.0, 200.0, (500.0, 500.0), 0.0);
        assert_eq!(t.longitudinal, 200.0);
        assert!((t.rim_speed - 0.4).abs() < 1e-12);
        let (a, b) = implicit_stiffness_pair(100.0, (0.001, 0.01));
        assert!(
            (a - implicit_stiffness(100.0, 0.001)).abs() < 1e-9 && (b - implicit_stiffness(100.0, 0.01)).abs() < 1e-9
        );
        // The implicit stiffness never exceeds the explicit one and falls for light bodies.
        assert!((slip_stiffness(100.0, 1e12, 4.0, 0.005) - 500.0).abs() < 1e-6);
        assert!(slip_stiffness(100.0, 1.0, 4.0, 0.005) < 500.0 / 10.0);
        // No load, no force.
        assert_eq!(
            traction(1.0, (0.0, 0.0), 0.0, 1.0, 1e6, (0.0, 0.0), 0.0).longitudinal,
            0.0
        );
    }

    #[test]
    fn free_fall_and_spin() {
        let s = RigidState {
            p: DVec3::ZERO,
            q: DQuat::IDENTITY,
            v: DVec3::ZERO,
            w: DVec3::new(0.0, 0.0, 1.0),
        };
        let mut x = s;
        for _ in 0..200 {
            let r = DMat3::from_quat(x.q);
            let i = inv_inertia_world(x.q, DVec3::splat(1.0));
            x = integrate(&x, &r, &i, (DVec3::ZERO, DVec3::ZERO), (10.0, DVec3::splat(1.0)), 0.005);
        }
        assert!((x.v.z + GRAVITY).abs() < 1e-9);
        let (yaw, _, _) = x.euler();
        assert!((yaw - 1.0).abs() < 1e-9, "{yaw}");
    }

    #[test]
    fn tip_over_test_matches_euler_angles() {
        for (roll, pitch) in [
            (0.1, 0.2),
            (0.7, 0.1),
            (-0.72, 0.0),
            (0.0, -0.71),
            (0.3, 0.69),
            (2.0, 0.0),
        ] {
            let q = DQuat::from_euler(EulerRot::ZYX, 0.4, pitch, roll);
            let r = DMat3::from_quat(q);
            let limit = 0.7f64;
            let want = roll.abs() > limit || pitch.abs() > limit;
            assert_eq!(tipped(&r, limit.tan(), limit.sin()), want, "roll {roll} pitch {pitch}");
        }
    }

    #[test]
    fn arc_offsets() {
        // A horizontal bar end (d = 0) rises by a*sin(theta).
        assert!((arc_offset_up(0.2, 0.2, 0.1) - 0.2 * 0.1f64.sin()).abs() < 1e-12);
        // Small angles: lever * theta whatever the bar length.
        assert!((arc_offset_up(0.228, 0.2736, 1e-4) - 0.228e-4).abs() < 1e-8);
        assert!((arc_offset_up(-0.114, 0.4104, 1e-4) + 0.114e-4).abs() < 1e-8);
        assert_eq!(arc_offset_up(0.3, 0.4, 0.0), 0.0);
    }

    #[test]
    fn rocker_bogie_conforms_to_a_bump() {
        let l = Linkage {
            front: 0.228,
            bogie: -0.114,
            middle: 0.114,
            rear: -0.114,
            front_bar: 0.2736,
            rear_bar: 0.4104,
            max_angle: 0.5,
        };
        // Left front wheel on a 5 cm bump, every wheel otherwise pressed 3 cm.
        let raw = [[0.08, 0.03, 0.03], [0.03, 0.03, 0.03]];
        let (lifts, t, _) = conform(&l, raw);
        assert!(t > 0.0, "the left rocker turns front-up");
        let c: Vec<f64> = (0..2)
            .flat_map(|s| (0..3).map(move |w| (s, w)))
            .map(|(s, w)| raw[s][w] - lifts[s][w])
            .collect();
        // Every wheel keeps contact and the bump is shared instead of carried by one wheel.
        assert!(c.iter().all(|&x| x > 0.0), "{c:?}");
        assert!(c[0] < 0.08 - 0.01, "{c:?}");
        // Flat ground: no motion.
        let (lifts, t, _) = conform(&l, [[0.03; 3], [0.03; 3]]);
        assert!(t.abs() < 1e-12 && lifts.iter().flatten().all(|x| x.abs() < 1e-12));
    }
}
