//! The integration stage over a block's columns: the chassis step of [`physics::integrate`] as
//! one loop over the lanes that vectorises ([`super::dispatch`]), on the wheels' summed force
//! and torque (the traction stage adds them up as it computes them):
//!
//! 1. new position and velocities ([`physics::integrate_motion`]), the turn of the step, the
//!    turned orientation ([`physics::turned`]) with the sine and cosine of half the turn by
//!    [`physics::small_sin_cos`], the distance moved and finiteness, the step committed in
//!    place to every live lane whose new state is finite, and the new rotation and world
//!    inverse inertia of those lanes;
//! 2. one plain pass over the live lanes: the rare one whose half-turn is beyond the series'
//!    range is redone by the one-body step, whose trigonometry takes libm's there
//!    ([`physics::sin_cos`]); then the bookkeeping: a non-finite step fails the body, else
//!    the odometer runs on.
//!
//! One loop, not one per part: the parts' own columns between them (new state, turn, angle,
//! sine and cosine) were written and read back, and each loop paid a setup a step before the
//! columns became a block's fixed-size arrays (docs/BENCHMARKS.md, "Fewer loops", "Blocks").

use super::{cut, pick};
use crate::sim::components::Failure;
use crate::sim::lanes::{BodyRecords, ChassisLanes, LanesQuat, View3};
use crate::sim::model::SimModel;
use crate::sim::physics;
use glam::{DMat3, DQuat, DVec2, DVec3};

super::kernel! {
    /// One step of every live chassis under its wheels' forces; a non-finite result fails the body
    /// and leaves its state as it was.
    pub fn integrate(m: &SimModel, c: &mut ChassisLanes, records: &mut BodyRecords) {
        let vehicle = &m.vehicle;
        let n = c.len();
        {
            let ChassisLanes {
                p,
                q,
                v,
                w,
                rotation,
                inv_inertia,
                alive,
                next,
            } = &mut *c;
            let input = Inputs {
                force: next.force.view(n),
                torque: next.torque.view(n),
                alive: &alive[..n],
                mass: vehicle.mass,
                inertia: vehicle.inertia,
                dt: m.config.step,
            };
            let [px, py, pz] = p.range_mut(0..n);
            let [vx, vy, vz] = v.range_mut(0..n);
            let [wx, wy, wz] = w.range_mut(0..n);
            let LanesQuat { x, y, z, w: qw } = q;
            let (qx, qy, qz, qw) = (&mut x[..n], &mut y[..n], &mut z[..n], &mut qw[..n]);
            let [[r0x, r0y, r0z], [r1x, r1y, r1z], [r2x, r2y, r2z]] = rotation.cut_mut(n);
            let [[i0x, i0y, i0z], [i1x, i1y, i1z], [i2x, i2y, i2z]] = inv_inertia.cut_mut(n);
            lanes(
                &input,
                px,
                py,
                pz,
                vx,
                vy,
                vz,
                wx,
                wy,
                wz,
                qx,
                qy,
                qz,
                qw,
                r0x,
                r0y,
                r0z,
                r1x,
                r1y,
                r1z,
                r2x,
                r2y,
                r2z,
                i0x,
                i0y,
                i0z,
                i1x,
                i1y,
                i1z,
                i2x,
                i2y,
                i2z,
                &mut next.moved[..n],
                &mut next.finite[..n],
                &mut next.large[..n],
            );
        }
        for i in 0..n {
            if !c.alive[i] {
                continue;
            }
            if c.next.large[i] {
                by_libm(m, c, i);
            }
            let health = &mut records.health[i];
            if c.next.finite[i] {
                health.odometer += c.next.moved[i];
            } else {
                health.failure = Some(Failure::NonFinite);
                c.alive[i] = false;
            }
        }
    }
}

/// The step of live lane `i`, whose half-turn the series do not cover, by the one-body step
/// ([`physics::integrate`], libm's sine and cosine): committed with its rotation and inverse
/// inertia if finite, with the distance moved and finiteness for the bookkeeping.
#[cold]
fn by_libm(m: &SimModel, c: &mut ChassisLanes, i: usize) {
    let v = &m.vehicle;
    let s = c.rigid(i);
    let (force, torque) = (c.next.force.get(i), c.next.torque.get(i));
    let new = physics::integrate(
        &s,
        &c.rotation.get(i),
        &c.inv_inertia.get(i),
        (force, torque),
        (v.mass, v.inertia),
        m.config.step,
    );
    let finite = new.p.is_finite() & new.q.is_finite() & new.v.is_finite() & new.w.is_finite();
    c.next.moved[i] = (new.p.truncate() - s.p.truncate()).length();
    c.next.finite[i] = finite;
    if finite {
        c.set_rigid(i, &new, v.inertia);
    }
}

/// What the lane loop reads besides the state it updates.
struct Inputs<'a> {
    /// The wheels' summed force and torque about the CoM.
    force: View3<'a>,
    torque: View3<'a>,
    alive: &'a [bool],
    mass: f64,
    inertia: DVec3,
    dt: f64,
}

super::kernel! {
    /// The step of every live lane whose new state is finite and whose half-turn the series
    /// cover, committed in place with its new rotation and world inverse inertia; the plane
    /// distance the centre moved, whether the new state is finite, and which live lanes the
    /// series do not cover (`large`: the caller steps them).
    fn lanes(
        b: &Inputs,
        px: &mut [f64],
        py: &mut [f64],
        pz: &mut [f64],
        vx: &mut [f64],
        vy: &mut [f64],
        vz: &mut [f64],
        wx: &mut [f64],
        wy: &mut [f64],
        wz: &mut [f64],
        qx: &mut [f64],
        qy: &mut [f64],
        qz: &mut [f64],
        qw: &mut [f64],
        r0x: &mut [f64],
        r0y: &mut [f64],
        r0z: &mut [f64],
        r1x: &mut [f64],
        r1y: &mut [f64],
        r1z: &mut [f64],
        r2x: &mut [f64],
        r2y: &mut [f64],
        r2z: &mut [f64],
        i0x: &mut [f64],
        i0y: &mut [f64],
        i0z: &mut [f64],
        i1x: &mut [f64],
        i1y: &mut [f64],
        i1z: &mut [f64],
        i2x: &mut [f64],
        i2y: &mut [f64],
        i2z: &mut [f64],
        moved: &mut [f64],
        finite: &mut [bool],
        large: &mut [bool],
    ) {
        let n = moved.len();
        cut!(n; px, py, pz);
        cut!(n; vx, vy, vz);
        cut!(n; wx, wy, wz);
        cut!(n; qx, qy, qz, qw);
        cut!(n; r0x, r0y, r0z);
        cut!(n; r1x, r1y, r1z);
        cut!(n; r2x, r2y, r2z);
        cut!(n; i0x, i0y, i0z);
        cut!(n; i1x, i1y, i1z);
        cut!(n; i2x, i2y, i2z);
        cut!(n; finite, large);
        let alive = &b.alive[..n];
        let (force, torque) = (b.force.cut(n), b.torque.cut(n));
        for i in 0..n {
            let rotation = DMat3::from_cols(
                DVec3::new(r0x[i], r0y[i], r0z[i]),
                DVec3::new(r1x[i], r1y[i], r1z[i]),
                DVec3::new(r2x[i], r2y[i], r2z[i]),
            );
            let inv_inertia = DMat3::from_cols(
                DVec3::new(i0x[i], i0y[i], i0z[i]),
                DVec3::new(i1x[i], i1y[i], i1z[i]),
                DVec3::new(i2x[i], i2y[i], i2z[i]),
            );
            let from = DVec3::new(px[i], py[i], pz[i]);
            let (to, v, w) = physics::integrate_motion(
                (from, DVec3::new(vx[i], vy[i], vz[i]), DVec3::new(wx[i], wy[i], wz[i])),
                &rotation,
                &inv_inertia,
                (force.get(i), torque.get(i)),
                (b.mass, b.inertia),
                b.dt,
            );
            let turn = w * b.dt;
            let angle = turn.length();
            let half = angle * 0.5;
            let q = physics::turned(
                DQuat::from_xyzw(qx[i], qy[i], qz[i], qw[i]),
                turn,
                angle,
                physics::small_sin_cos(half),
            );
            moved[i] = (DVec2::new(to.x, to.y) - DVec2::new(from.x, from.y)).length();
            // Bitwise, not short-circuit: a branch here keeps LLVM from vectorising the loop.
            finite[i] = to.is_finite() & q.is_finite() & v.is_finite() & w.is_finite();
            let small = physics::is_small_angle(half);
            large[i] = alive[i] & !small;
            let ok = alive[i] & finite[i] & small;
            (px[i], py[i], pz[i]) = (pick(ok, to.x, px[i]), pick(ok, to.y, py[i]), pick(ok, to.z, pz[i]));
            (vx[i], vy[i], vz[i]) = (pick(ok, v.x, vx[i]), pick(ok, v.y, vy[i]), pick(ok, v.z, vz[i]));
            (wx[i], wy[i], wz[i]) = (pick(ok, w.x, wx[i]), pick(ok, w.y, wy[i]), pick(ok, w.z, wz[i]));
            (qx[i], qy[i], qz[i], qw[i]) = (
                pick(ok, q.x, qx[i]),
                pick(ok, q.y, qy[i]),
                pick(ok, q.z, qz[i]),
                pick(ok, q.w, qw[i]),
            );
            let m = DMat3::from_quat(q);
            let inv = physics::inv_inertia_from_rotation(&m, b.inertia);
            // Column by column: an array of the columns keeps LLVM from vectorising.
            (r0x[i], r0y[i], r0z[i]) = (pick(ok, m.x_axis.x, r0x[i]), pick(ok, m.x_axis.y, r0y[i]), pick(ok, m.x_axis.z, r0z[i]));
            (r1x[i], r1y[i], r1z[i]) = (pick(ok, m.y_axis.x, r1x[i]), pick(ok, m.y_axis.y, r1y[i]), pick(ok, m.y_axis.z, r1z[i]));
            (r2x[i], r2y[i], r2z[i]) = (pick(ok, m.z_axis.x, r2x[i]), pick(ok, m.z_axis.y, r2y[i]), pick(ok, m.z_axis.z, r2z[i]));
            (i0x[i], i0y[i], i0z[i]) = (pick(ok, inv.x_axis.x, i0x[i]), pick(ok, inv.x_axis.y, i0y[i]), pick(ok, inv.x_axis.z, i0z[i]));
            (i1x[i], i1y[i], i1z[i]) = (pick(ok, inv.y_axis.x, i1x[i]), pick(ok, inv.y_axis.y, i1y[i]), pick(ok, inv.y_axis.z, i1z[i]));
            (i2x[i], i2y[i], i2z[i]) = (pick(ok, inv.z_axis.x, i2x[i]), pick(ok, inv.z_axis.y, i2y[i]), pick(ok, inv.z_axis.z, i2z[i]));
        }
    }
}
