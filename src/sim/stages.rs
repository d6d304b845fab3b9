//! One simulator step, stage by stage, over a batch's columns ([`super::lanes`]): plain
//! functions on plain data, so the ECS systems only hand them their components. Each stage runs
//! the per-wheel and per-body physics of [`super::physics`] lane after lane, in the same
//! floating-point order as the single-body functions, so a body's path does not depend on the
//! batch it rides in.

use super::components::{Failure, Health};
use super::lanes::{BodyRecords, BodyTerms, ChassisLanes, WheelLanes};
use super::model::SimModel;
use super::physics::{self, RigidState};
use crate::control::{clamp_command, wheel_command};
use glam::{DMat3, DVec3};

/// Chassis-terrain collisions are tested every this many steps (100 Hz at the default 5 ms:
/// the chassis moves about 1.4 cm between tests at the paper's 5 km/h).
pub const COLLISION_EVERY: u64 = 2;

/// Control law for every body whose command changed: wheel rim speed, steering and the implicit
/// tyre factors (they depend on the steering).
pub fn control(m: &SimModel, terms: &mut BodyTerms, wheels: &mut WheelLanes) {
    let v = &m.vehicle;
    let dt = m.config.step;
    for i in 0..terms.command.len() {
        if !std::mem::take(&mut terms.command_new[i]) {
            continue;
        }
        let r = &terms.response[i];
        let mut cmd = clamp_command(terms.command[i], &v.limits);
        // What the drive makes of the command (exact no-ops at the neutral gains of 1).
        cmd.v *= r.speed_gain;
        cmd.curvature *= r.curvature_gain;
        for slot in 0..wheels.slots {
            let c = wheel_command(&v.law, &v.geometry, v.wheels[slot].role, cmd);
            let k = wheels.at(slot, i);
            let (s, co) = c.steer.sin_cos();
            let (long, lat) = v.implicit_factors(slot, c.steer, dt);
            wheels.rim_cmd[k] = c.speed;
            wheels.steer_sin[k] = s;
            wheels.steer_cos[k] = co;
            wheels.implicit_long[k] = long;
            wheels.implicit_lat[k] = lat;
        }
    }
}

/// Raw suspension compression, ground normal and contact point of every wheel of a live body.
pub fn contact(m: &SimModel, c: &ChassisLanes, w: &mut WheelLanes) {
    let (map, v) = (&m.terrain.map, &m.vehicle);
    let n = c.len();
    let frame = c.frame();
    let WheelLanes {
        raw,
        compression,
        normal,
        point,
        ..
    } = w;
    for (slot, wheel) in v.wheels.iter().enumerate() {
        let base = slot * n;
        let (raw, compression) = (&mut raw[base..][..n], &mut compression[base..][..n]);
        let (nx, ny, nz) = (
            &mut normal.x[base..][..n],
            &mut normal.y[base..][..n],
            &mut normal.z[base..][..n],
        );
        let (px, py, pz) = (
            &mut point.x[base..][..n],
            &mut point.y[base..][..n],
            &mut point.z[base..][..n],
        );
        for i in 0..n {
            if !frame.alive[i] {
                continue;
            }
            let rotation = frame.rotation(i);
            let hp = frame.p.get(i) + rotation * wheel.hardpoint;
            let (h, gx, gy) = map.height_and_gradient(hp.x, hp.y);
            let r = physics::raw_compression(hp, rotation.z_axis.z, h, v.wheel_radius);
            let normal = DVec3::new(-gx, -gy, 1.0).normalize();
            (raw[i], compression[i]) = (r, r);
            (nx[i], ny[i], nz[i]) = (normal.x, normal.y, normal.z);
            (px[i], py[i], pz[i]) = (hp.x, hp.y, h);
        }
    }
}

/// Rocker-bogie conformity (6WRB): lift the wheels so the six springs share the load.
pub fn conform(m: &SimModel, c: &ChassisLanes, records: &mut BodyRecords, w: &mut WheelLanes) {
    let v = &m.vehicle;
    let (Some(linkage), Some(slots)) = (v.linkage.as_ref(), v.linkage_slots) else {
        return;
    };
    for i in 0..c.len() {
        if !c.alive[i] {
            continue;
        }
        let k = slots.map(|side| side.map(|slot| w.at(slot, i)));
        let raw = k.map(|side| side.map(|k| w.raw[k]));
        let (lifts, rocker, bogie) = physics::conform(linkage, raw);
        records.linkage[i].rocker = rocker;
        records.linkage[i].bogie = bogie;
        for (side, lift) in k.iter().zip(lifts) {
            for (&k, lift) in side.iter().zip(lift) {
                w.compression[k] = w.raw[k] - lift;
            }
        }
    }
}

/// Suspension load and friction-limited tyre force of every wheel of a live body: one pass per
/// wheel slot over exactly `lanes` entries of every column (no bounds checks in the loop), a
/// failed body's lanes kept by a blend rather than a skip. (Measured on rustc 1.95: LLVM still
/// keeps this loop scalar; docs/BENCHMARKS.md has the figures.)
pub fn traction(m: &SimModel, c: &ChassisLanes, terms: &BodyTerms, w: &mut WheelLanes) {
    let v = &m.vehicle;
    let dt = m.config.step;
    let max_force = v.limits.max_torque / v.wheel_radius;
    let inv_dt = 1.0 / dt;
    let n = c.len();
    let friction = &m.terrain.friction;
    for slot in 0..w.slots {
        let r = slot * n..(slot + 1) * n;
        // The terrain's friction patches (a search over shapes) stay out of the lane loop.
        let mu = &mut w.mu[r.clone()];
        if friction.is_uniform() {
            mu.copy_from_slice(&terms.mu[..n]);
        } else {
            let (x, y) = (&w.point.x[r.clone()], &w.point.y[r.clone()]);
            for (i, mu) in mu.iter_mut().enumerate() {
                *mu = terms.mu[i] * friction.scale_at(x[i], y[i]);
            }
        }
        traction_lanes(v, (max_force, inv_dt), c, terms, w, r);
    }
}

#[inline(always)]
fn traction_lanes(
    v: &super::model::VehicleModel,
    (max_force, inv_dt): (f64, f64),
    c: &ChassisLanes,
    terms: &BodyTerms,
    w: &mut WheelLanes,
    r: std::ops::Range<usize>,
) {
    let n = c.len();
    let frame = c.frame();
    let alive = &c.alive[..n];
    let (slip, rolling) = (&terms.slip[..n], &terms.rolling[..n]);
    let WheelLanes {
        rim_cmd,
        steer_sin,
        steer_cos,
        implicit_long,
        implicit_lat,
        raw,
        compression,
        previous,
        normal,
        point,
        force,
        load: load_out,
        rim_speed,
        ground_speed,
        slipping,
        mu,
        ..
    } = w;
    // Every column cut to exactly `n` entries, so the loop indexes them unchecked.
    let base = r.start;
    fn run(x: &[f64], base: usize, n: usize) -> &[f64] {
        &x[base..][..n]
    }
    let cut = |x| run(x, base, n);
    let (rim_cmd, steer_sin, steer_cos) = (cut(rim_cmd), cut(steer_sin), cut(steer_cos));
    let (implicit_long, implicit_lat) = (cut(implicit_long), cut(implicit_lat));
    let (raw, compression, mu) = (cut(raw), cut(compression), cut(mu));
    let (nx, ny, nz) = (cut(&normal.x), cut(&normal.y), cut(&normal.z));
    let (px, py, pz) = (cut(&point.x), cut(&point.y), cut(&point.z));
    let previous = &mut previous[base..][..n];
    let (fx, fy, fz) = (
        &mut force.x[base..][..n],
        &mut force.y[base..][..n],
        &mut force.z[base..][..n],
    );
    let (load_out, rim_speed) = (&mut load_out[base..][..n], &mut rim_speed[base..][..n]);
    let (ground_speed, slipping) = (&mut ground_speed[base..][..n], &mut slipping[base..][..n]);
    for i in 0..n {
        let (p, vel, spin) = (frame.p.get(i), frame.v.get(i), frame.w.get(i));
        let rotation = frame.rotation(i);
        // The damper acts on the ground-relative motion of the hardpoint (the raw
        // compression): the massless linkage re-solves every step and must not feed it.
        let c_dot = (raw[i] - previous[i]) * inv_dt;
        let spring = physics::suspension_force(compression[i], c_dot, v.stiffness, v.damping, v.lower, v.upper);
        let n = DVec3::new(nx[i], ny[i], nz[i]);
        // The ground pushes along its normal; its component along the suspension axis is
        // the spring force (the spring force along the tilted body axis instead would push
        // the chassis sideways on slopes).
        let load = spring / n.dot(rotation.z_axis).max(0.2);
        let (fwd, lat) = physics::wheel_axes(&rotation, (steer_sin[i], steer_cos[i]), n);
        let point = DVec3::new(px[i], py[i], pz[i]);
        let ground = vel + spin.cross(point - p);
        let (v_long, v_lat) = (ground.dot(fwd), ground.dot(lat));
        let stiffness = physics::implicit_stiffness_pair(slip[i] * load, (implicit_long[i], implicit_lat[i]));
        let t = physics::traction(rim_cmd[i], v_long, v_lat, load, mu[i], max_force, stiffness);
        let along = if rolling[i] != 0.0 {
            t.longitudinal + physics::rolling_drag(rolling[i], load, v_long)
        } else {
            t.longitudinal
        };
        let f = n * load + fwd * along + lat * t.lateral;
        // A failed body is frozen: its lanes keep what they hold.
        let keep = |new: f64, old: f64| if alive[i] { new } else { old };
        previous[i] = keep(raw[i], previous[i]);
        fx[i] = keep(f.x, fx[i]);
        fy[i] = keep(f.y, fy[i]);
        fz[i] = keep(f.z, fz[i]);
        load_out[i] = keep(load, load_out[i]);
        rim_speed[i] = keep(t.rim_speed, rim_speed[i]);
        ground_speed[i] = keep(v_long, ground_speed[i]);
        slipping[i] = if alive[i] { t.slipping } else { slipping[i] };
    }
}

/// Integrate every live chassis under its wheels' forces; a non-finite result fails the body
/// and leaves its state as it was.
pub fn integrate(m: &SimModel, c: &mut ChassisLanes, w: &WheelLanes, records: &mut BodyRecords) {
    let v = &m.vehicle;
    let dt = m.config.step;
    let n = c.len();
    let (force, point) = (w.force.view(w.force.x.len()), w.point.view(w.point.x.len()));
    for i in 0..n {
        if !c.alive[i] {
            continue;
        }
        let s = c.rigid(i);
        let (mut total, mut torque) = (DVec3::ZERO, DVec3::ZERO);
        for k in (i..).step_by(n.max(1)).take(w.slots) {
            let f = force.get(k);
            total += f;
            torque += (point.get(k) - s.p).cross(f);
        }
        let next: RigidState = physics::integrate(
            &s,
            &c.rotation.get(i),
            &c.inv_inertia.get(i),
            (total, torque),
            (v.mass, v.inertia),
            dt,
        );
        let health = &mut records.health[i];
        if !next.is_finite() {
            health.failure = Some(Failure::NonFinite);
            c.alive[i] = false;
            continue;
        }
        health.odometer += (next.p.truncate() - s.p.truncate()).length();
        c.set_rigid(i, &next, v.inertia);
    }
}

/// Tip-over, leaving the map, collisions and lack of progress of every live body, at simulated
/// time `t` (the end of this step); `collide` asks for the chassis-terrain test this step.
pub fn detect(m: &SimModel, c: &mut ChassisLanes, terms: &BodyTerms, records: &mut BodyRecords, t: f64, collide: bool) {
    let v = &m.vehicle;
    let dt = m.config.step;
    for i in 0..c.len() {
        if !c.alive[i] {
            continue;
        }
        let cmd = terms.command[i];
        let health = &mut records.health[i];
        let capped = cmd.v.signum() * cmd.v.abs().min(v.limits.max_velocity);
        health.commanded += capped.abs() * dt;
        health.window.command(capped, dt);
        health.steps += 1;
        health.failure = check(m, c.p.get(i), &c.rotation.get(i), health, t, collide);
        c.alive[i] = health.failure.is_none();
    }
}

fn check(m: &SimModel, p: DVec3, rotation: &DMat3, health: &mut Health, t: f64, collide: bool) -> Option<Failure> {
    let v = &m.vehicle;
    let map = &m.terrain.map;
    if !map.contains(p.x, p.y) {
        return Some(Failure::OutOfMap);
    }
    if physics::tipped(rotation, v.tan_max_roll, v.sin_max_pitch) {
        return Some(Failure::TipOver);
    }
    // The chassis underside at its four corners.
    let corners: &[(f64, f64)] = if collide {
        &[(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
    } else {
        &[]
    };
    for &(sx, sy) in corners {
        let corner = p + *rotation * DVec3::new(sx * v.half_length, sy * v.half_width, v.underside);
        if corner.z < map.height(corner.x, corner.y) {
            return Some(Failure::RockCollision);
        }
        if m.keep_out.iter().any(|z| z.contains(corner.x, corner.y)) {
            return Some(Failure::KeepOut);
        }
    }
    let cfg = &m.config;
    let heading = rotation.x_axis.truncate().normalize_or_zero();
    if health
        .window
        .check(t, p.truncate(), heading, cfg.stuck_window, cfg.stuck_fraction)
    {
        return Some(Failure::Stuck);
    }
    None
}
