//! Thin systems over the physics functions, one stage each, run in [`SimSet`] order every step.

use super::components::*;
use super::physics::{self, RigidState};
use crate::control::{clamp_command, wheel_command};
use bevy_ecs::prelude::*;
use bevy_ecs::relationship::RelationshipTarget;
use glam::DVec3;

/// The stages of one simulator step, in order.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SimSet {
    /// Body command -> wheel speed and steering (control laws).
    Control,
    /// Wheel hardpoints against the heightmap.
    Contact,
    /// Rocker-bogie joints share the load (6WRB).
    Conform,
    /// Suspension and friction-limited tyre forces.
    Traction,
    /// Chassis integration.
    Integrate,
    /// Failure detection and the clock.
    Detect,
}

/// Control law, only for bodies whose command changed.
pub fn apply_control(
    model: Res<Model>,
    // A body's response is only ever set together with its command (`SimWorld::load`).
    bodies: Query<(&BodyCommand, &BodyResponse, &Wheels), Changed<BodyCommand>>,
    mut wheels: Query<(&WheelSlot, &mut WheelDrive)>,
) {
    let v = &model.0.vehicle;
    for (cmd, response, body_wheels) in &bodies {
        let mut cmd = clamp_command(cmd.0, &v.limits);
        // What the drive makes of the command (exact no-ops at the neutral gains of 1).
        cmd.v *= response.0.speed_gain;
        cmd.curvature *= response.0.curvature_gain;
        for w in body_wheels.iter() {
            if let Ok((slot, mut drive)) = wheels.get_mut(w) {
                let c = wheel_command(&v.law, &v.geometry, v.wheels[slot.0].role, cmd);
                *drive = WheelDrive {
                    rim_speed: c.speed,
                    steer: c.steer,
                    steer_sin_cos: c.steer.sin_cos(),
                    implicit: v.implicit_factors(slot.0, c.steer, model.0.config.step),
                };
            }
        }
    }
}

/// The last body a wheel system fetched: a body's wheels are spawned together and so sit next
/// to each other in the wheel table, and one entity lookup serves all of them.
struct BodyCache<T> {
    entity: Option<Entity>,
    value: Option<T>,
}

impl<T> Default for BodyCache<T> {
    fn default() -> Self {
        BodyCache {
            entity: None,
            value: None,
        }
    }
}

impl<T: Copy> BodyCache<T> {
    #[inline]
    fn get(&mut self, e: Entity, fetch: impl FnOnce(Entity) -> Option<T>) -> Option<T> {
        if self.entity != Some(e) {
            self.entity = Some(e);
            self.value = fetch(e);
        }
        self.value
    }
}

/// Raw suspension compression of every wheel of a live body.
pub fn wheel_contact(
    model: Res<Model>,
    bodies: Query<&Chassis>,
    mut wheels: Query<(&WheelOf, &WheelSlot, &mut WheelContact)>,
) {
    let m = &model.0;
    let (map, v) = (&m.terrain.map, &m.vehicle);
    let mut body = BodyCache::default();
    for (of, slot, mut contact) in &mut wheels {
        let Some(frame) = body.get(of.0, |e| bodies.get(e).ok()) else {
            continue;
        };
        if !frame.alive {
            continue;
        }
        let up = frame.up();
        let hp = frame.state.p + frame.rotation * v.wheels[slot.0].hardpoint;
        let (h, gx, gy) = map.height_and_gradient(hp.x, hp.y);
        let raw = physics::raw_compression(hp, up.z, h, v.wheel_radius);
        let normal = DVec3::new(-gx, -gy, 1.0).normalize();
        contact.raw = raw;
        contact.compression = raw;
        contact.normal = normal;
        contact.point = DVec3::new(hp.x, hp.y, h);
    }
}

/// Rocker-bogie conformity: lift wheels so the six springs share the load.
pub fn rocker_bogie(
    model: Res<Model>,
    mut bodies: Query<(&Wheels, &Health, &mut LinkageAngles)>,
    mut wheels: Query<&mut WheelContact>,
) {
    let v = &model.0.vehicle;
    let (Some(linkage), Some(slots)) = (v.linkage.as_ref(), v.linkage_slots) else {
        return;
    };
    for (body_wheels, health, mut angles) in &mut bodies {
        if !health.alive() {
            continue;
        }
        let ids = body_wheels.collection();
        let order = [
            slots[0][0],
            slots[0][1],
            slots[0][2],
            slots[1][0],
            slots[1][1],
            slots[1][2],
        ];
        let Ok(mut contacts) = wheels.get_many_mut(order.map(|k| ids[k])) else {
            continue;
        };
        let raw = [
            [contacts[0].raw, contacts[1].raw, contacts[2].raw],
            [contacts[3].raw, contacts[4].raw, contacts[5].raw],
        ];
        let (lifts, rocker, bogie) = physics::conform(linkage, raw);
        angles.rocker = rocker;
        angles.bogie = bogie;
        for (i, c) in contacts.iter_mut().enumerate() {
            c.compression = c.raw - lifts[i / 3][i % 3];
        }
    }
}

/// Suspension load and friction-limited tyre force of every wheel of a live body.
pub fn wheel_traction(
    model: Res<Model>,
    bodies: Query<(&Chassis, &Friction, &BodyResponse)>,
    mut wheels: Query<(&WheelOf, &WheelDrive, &mut WheelContact, &mut WheelForce)>,
) {
    let m = &model.0;
    let v = &m.vehicle;
    let dt = m.config.step;
    let max_force = v.limits.max_torque / v.wheel_radius;
    let inv_dt = 1.0 / dt;
    let patches = !m.terrain.friction.is_uniform();
    let mut body = BodyCache::default();
    for (of, drive, mut contact, mut out) in &mut wheels {
        let Some((frame, friction, response)) = body.get(of.0, |e| bodies.get(e).ok()) else {
            continue;
        };
        if !frame.alive {
            continue;
        }
        let s = &frame.state;
        // The damper acts on the ground-relative motion of the hardpoint (the raw compression):
        // the massless linkage re-solves every step and must not feed the damper.
        let c = contact.compression;
        let c_dot = (contact.raw - contact.previous) * inv_dt;
        contact.previous = contact.raw;
        let spring = physics::suspension_force(c, c_dot, v.stiffness, v.damping, v.lower, v.upper);
        let n = contact.normal;
        // The ground pushes along its normal; its component along the suspension axis is the
        // spring force (applying the spring force along the tilted body axis instead would push
        // the chassis sideways on slopes).
        let load = spring / n.dot(frame.up()).max(0.2);
        let (fwd, lat) = physics::wheel_axes(&frame.rotation, drive.steer_sin_cos, n);
        let vel = s.v + s.w.cross(contact.point - s.p);
        let (v_long, v_lat) = (vel.dot(fwd), vel.dot(lat));
        let r = &response.0;
        let body_mu = friction.0 * r.friction_scale;
        let mu = if patches {
            body_mu * m.terrain.friction.scale_at(contact.point.x, contact.point.y)
        } else {
            body_mu
        };
        let stiffness = physics::implicit_stiffness_pair(r.slip_stiffness * load, drive.implicit);
        let t = physics::traction(drive.rim_speed, v_long, v_lat, load, mu, max_force, stiffness);
        let mut along = t.longitudinal;
        if r.rolling_resistance != 0.0 {
            along += physics::rolling_drag(r.rolling_resistance, load, v_long);
        }
        *out = WheelForce {
            force: n * load + fwd * along + lat * t.lateral,
            point: contact.point,
            load,
            rim_speed: t.rim_speed,
            ground_speed: v_long,
            slipping: t.slipping,
        };
    }
}

/// Integrate every live chassis under its wheels' forces; non-finite results fail the body.
pub fn integrate_bodies(
    model: Res<Model>,
    mut bodies: Query<(&mut Chassis, &Wheels, &mut Health)>,
    wheels: Query<&WheelForce>,
) {
    let m = &model.0;
    let v = &m.vehicle;
    let dt = m.config.step;
    for (mut chassis, body_wheels, mut health) in &mut bodies {
        if !chassis.alive {
            continue;
        }
        let s = chassis.state;
        let (mut force, mut torque) = (DVec3::ZERO, DVec3::ZERO);
        for w in body_wheels.iter() {
            if let Ok(f) = wheels.get(w) {
                force += f.force;
                torque += (f.point - s.p).cross(f.force);
            }
        }
        let next: RigidState = physics::integrate(
            &s,
            &chassis.rotation,
            &chassis.inv_inertia,
            (force, torque),
            (v.mass, v.inertia),
            dt,
        );
        if !next.is_finite() {
            health.failure = Some(Failure::NonFinite);
            chassis.alive = false;
            continue;
        }
        health.odometer += (next.p.truncate() - s.p.truncate()).length();
        *chassis = Chassis::new(next, v.inertia, true);
    }
}

/// Tip-over, leaving the map, collisions and lack of progress.
pub fn detect_failures(
    model: Res<Model>,
    clock: Res<Clock>,
    mut bodies: Query<(&mut Chassis, &BodyCommand, &mut Health)>,
) {
    let m = &model.0;
    let v = &m.vehicle;
    let dt = m.config.step;
    let t = clock.t + dt;
    for (mut chassis, cmd, mut health) in &mut bodies {
        if !chassis.alive {
            continue;
        }
        let capped = cmd.0.v.signum() * cmd.0.v.abs().min(v.limits.max_velocity);
        health.commanded += capped.abs() * dt;
        health.window.command(capped, dt);
        health.steps += 1;
        health.failure = check(m, &chassis, &mut health, t, clock.steps.is_multiple_of(COLLISION_EVERY));
        chassis.alive = health.failure.is_none();
    }
}

/// Chassis-terrain collisions are tested every this many steps (100 Hz at the default 5 ms:
/// the chassis moves about 1.4 cm between tests at the paper's 5 km/h).
pub const COLLISION_EVERY: u64 = 2;

fn check(m: &super::model::SimModel, frame: &Chassis, health: &mut Health, t: f64, collide: bool) -> Option<Failure> {
    let s = &frame.state;
    let v = &m.vehicle;
    let map = &m.terrain.map;
    if !map.contains(s.p.x, s.p.y) {
        return Some(Failure::OutOfMap);
    }
    if physics::tipped(&frame.rotation, v.tan_max_roll, v.sin_max_pitch) {
        return Some(Failure::TipOver);
    }
    // The chassis underside at its four corners.
    let corners: &[(f64, f64)] = if collide {
        &[(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
    } else {
        &[]
    };
    for &(sx, sy) in corners {
        let corner = s.p + frame.rotation * DVec3::new(sx * v.half_length, sy * v.half_width, v.underside);
        if corner.z < map.height(corner.x, corner.y) {
            return Some(Failure::RockCollision);
        }
        if m.keep_out.iter().any(|z| z.contains(corner.x, corner.y)) {
            return Some(Failure::KeepOut);
        }
    }
    let cfg = &m.config;
    let heading = frame.rotation.x_axis.truncate().normalize_or_zero();
    if health
        .window
        .check(t, s.p.truncate(), heading, cfg.stuck_window, cfg.stuck_fraction)
    {
        return Some(Failure::Stuck);
    }
    None
}

pub fn advance_clock(model: Res<Model>, mut clock: ResMut<Clock>) {
    clock.steps += 1;
    clock.t = clock.steps as f64 * model.0.config.step;
}
