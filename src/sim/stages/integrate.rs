//! The integration stage over a batch's columns: the chassis step of [`physics::integrate`]
//! cut into four loops over the lanes that vectorise ([`super::dispatch`]):
//!
//! 1. the wheels' forces and torques summed per body, slot after slot (as the one-body step
//!    does);
//! 2. new position and velocities ([`physics::integrate_motion`]), the turn of the step, and the
//!    sine and cosine of half of it by [`physics::small_sin_cos`] (a plain loop after it hands
//!    the rare large turn to libm, as [`physics::sin_cos`] does);
//! 3. the turned orientation ([`physics::turned`]), the distance moved and finiteness, and the
//!    step committed in place to every live body whose new state is finite;
//! 4. after the bookkeeping (a non-finite step fails the body, else the odometer runs on), the
//!    rotation and world inverse inertia of every live body.

use super::{cut, pick};
use crate::sim::components::Failure;
use crate::sim::lanes::WheelLanes;
use crate::sim::lanes::{BodyRecords, ChassisLanes, LanesQuat, View3, cut3, matrix_at};
use crate::sim::model::SimModel;
use crate::sim::physics;
use glam::{DMat3, DQuat, DVec2, DVec3};

super::dispatch! {
    /// One step of every live chassis under its wheels' forces; a non-finite result fails the body
    /// and leaves its state as it was.
    pub fn integrate(m: &SimModel, c: &mut ChassisLanes, wheels: &WheelLanes, records: &mut BodyRecords) {
        let vehicle = &m.vehicle;
        let dt = m.config.step;
        let n = c.len();
        let ChassisLanes {
            p,
            q,
            v,
            w,
            rotation,
            inv_inertia,
            alive,
            next,
        } = c;
        {
            let [fx, fy, fz] = next.force.range_mut(0..n);
            let [tx, ty, tz] = next.torque.range_mut(0..n);
            let r = 0..wheels.slots * n;
            sum_wheels(
                p.view(n),
                wheels.force.range(r.clone()),
                wheels.point.range(r),
                fx,
                fy,
                fz,
                tx,
                ty,
                tz,
            );
        }
        let body = Body {
            p: p.view(n),
            v: v.view(n),
            w: w.view(n),
            rotation: rotation.view(n),
            inv_inertia: inv_inertia.view(n),
            force: next.force.view(n),
            torque: next.torque.view(n),
            mass: vehicle.mass,
            inertia: vehicle.inertia,
            dt,
        };
        let [npx, npy, npz] = next.p.range_mut(0..n);
        let [nvx, nvy, nvz] = next.v.range_mut(0..n);
        let [nwx, nwy, nwz] = next.w.range_mut(0..n);
        let [ux, uy, uz] = next.turn.range_mut(0..n);
        let (angle, sin, cos) = (&mut next.angle[..n], &mut next.sin[..n], &mut next.cos[..n]);
        motion(
            &body, npx, npy, npz, nvx, nvy, nvz, nwx, nwy, nwz, ux, uy, uz, angle, sin, cos,
        );
        super::large_angles_by_libm(&next.angle[..n], 0.5, &mut next.sin[..n], &mut next.cos[..n]);
        let turn = Turn {
            alive: &alive[..n],
            next_p: next.p.view(n),
            next_v: next.v.view(n),
            next_w: next.w.view(n),
            turn: next.turn.view(n),
            angle: &next.angle[..n],
            sin: &next.sin[..n],
            cos: &next.cos[..n],
        };
        let [px, py, pz] = p.range_mut(0..n);
        let [vx, vy, vz] = v.range_mut(0..n);
        let [wx, wy, wz] = w.range_mut(0..n);
        let LanesQuat { x, y, z, w: qw } = &mut *q;
        let (qx, qy, qz, qw) = (&mut x[..n], &mut y[..n], &mut z[..n], &mut qw[..n]);
        commit(
            &turn,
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
            &mut next.moved[..n],
            &mut next.finite[..n],
        );
        for (i, alive) in alive[..n].iter_mut().enumerate().filter(|(_, alive)| **alive) {
            let health = &mut records.health[i];
            if next.finite[i] {
                health.odometer += next.moved[i];
            } else {
                health.failure = Some(Failure::NonFinite);
                *alive = false;
            }
        }
        let [[r0x, r0y, r0z], [r1x, r1y, r1z], [r2x, r2y, r2z]] = rotation.cut_mut(n);
        let [[i0x, i0y, i0z], [i1x, i1y, i1z], [i2x, i2y, i2z]] = inv_inertia.cut_mut(n);
        frames(
            q,
            vehicle.inertia,
            &alive[..n],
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
        );
    }
}

super::dispatch! {
    /// The sum of every wheel slot's force, and of its torque about the CoM at `p`, per lane,
    /// slot after slot from zero (the order of the one-body step). `force` and `point` hold
    /// the slots one after another, `n` lanes each.
    fn sum_wheels(
        p: View3,
        force: View3,
        point: View3,
        fx: &mut [f64],
        fy: &mut [f64],
        fz: &mut [f64],
        tx: &mut [f64],
        ty: &mut [f64],
        tz: &mut [f64],
    ) {
        let n = fx.len();
        cut!(n; fy, fz, tx, ty, tz);
        let p = p.cut(n);
        let slots = force.x.len() / n.max(1);
        if slots == 0 {
            for c in [fx, fy, fz, tx, ty, tz] {
                c.fill(0.0);
            }
            return;
        }
        // The first slot is added onto zero as it comes, not onto sums filled with zeros first
        // (six fills a step): `0.0 + x` is kept as written, so -0.0 still becomes +0.0.
        let (force0, point0) = (force.slot(0, n), point.slot(0, n));
        for i in 0..n {
            let f = force0.get(i);
            let total = DVec3::ZERO + f;
            let torque = DVec3::ZERO + (point0.get(i) - p.get(i)).cross(f);
            (fx[i], fy[i], fz[i]) = (total.x, total.y, total.z);
            (tx[i], ty[i], tz[i]) = (torque.x, torque.y, torque.z);
        }
        for slot in 1..slots {
            let (force, point) = (force.slot(slot, n), point.slot(slot, n));
            for i in 0..n {
                let f = force.get(i);
                let total = DVec3::new(fx[i], fy[i], fz[i]) + f;
                let torque = DVec3::new(tx[i], ty[i], tz[i]) + (point.get(i) - p.get(i)).cross(f);
                (fx[i], fy[i], fz[i]) = (total.x, total.y, total.z);
                (tx[i], ty[i], tz[i]) = (torque.x, torque.y, torque.z);
            }
        }
    }
}

/// What the motion step reads.
struct Body<'a> {
    p: View3<'a>,
    v: View3<'a>,
    w: View3<'a>,
    rotation: [View3<'a>; 3],
    inv_inertia: [View3<'a>; 3],
    force: View3<'a>,
    torque: View3<'a>,
    mass: f64,
    inertia: DVec3,
    dt: f64,
}

super::kernel! {
    /// New position and velocities of every lane, the rotation vector of its step with that
    /// vector's length, and the sine and cosine of half of it by the small-turn series (the
    /// caller redoes the rare lane beyond [`physics::SMALL_ANGLE`]).
    fn motion(
        b: &Body,
        px: &mut [f64],
        py: &mut [f64],
        pz: &mut [f64],
        vx: &mut [f64],
        vy: &mut [f64],
        vz: &mut [f64],
        wx: &mut [f64],
        wy: &mut [f64],
        wz: &mut [f64],
        ux: &mut [f64],
        uy: &mut [f64],
        uz: &mut [f64],
        angle: &mut [f64],
        sin: &mut [f64],
        cos: &mut [f64],
    ) {
        let n = angle.len();
        cut!(n; px, py, pz);
        cut!(n; vx, vy, vz);
        cut!(n; wx, wy, wz);
        cut!(n; ux, uy, uz);
        cut!(n; sin, cos);
        let (p, v, w) = (b.p.cut(n), b.v.cut(n), b.w.cut(n));
        let rotation = cut3(&b.rotation, n);
        let inv_inertia = cut3(&b.inv_inertia, n);
        let (force, torque) = (b.force.cut(n), b.torque.cut(n));
        for i in 0..n {
            let (np, nv, nw) = physics::integrate_motion(
                (p.get(i), v.get(i), w.get(i)),
                &matrix_at(&rotation, i),
                &matrix_at(&inv_inertia, i),
                (force.get(i), torque.get(i)),
                (b.mass, b.inertia),
                b.dt,
            );
            let turn = nw * b.dt;
            (px[i], py[i], pz[i]) = (np.x, np.y, np.z);
            (vx[i], vy[i], vz[i]) = (nv.x, nv.y, nv.z);
            (wx[i], wy[i], wz[i]) = (nw.x, nw.y, nw.z);
            (ux[i], uy[i], uz[i]) = (turn.x, turn.y, turn.z);
            angle[i] = turn.length();
            (sin[i], cos[i]) = physics::small_sin_cos(angle[i] * 0.5);
        }
    }
}

/// What the commit step reads besides the state it updates.
struct Turn<'a> {
    alive: &'a [bool],
    next_p: View3<'a>,
    next_v: View3<'a>,
    next_w: View3<'a>,
    turn: View3<'a>,
    angle: &'a [f64],
    sin: &'a [f64],
    cos: &'a [f64],
}

super::kernel! {
    /// The step of every live lane whose new state is finite, committed in place: position,
    /// velocities and the turned orientation ([`physics::turned`]); with the plane distance
    /// the centre moved and whether the new state is finite, for the bookkeeping.
    fn commit(
        t: &Turn,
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
        moved: &mut [f64],
        finite: &mut [bool],
    ) {
        let n = moved.len();
        cut!(n; px, py, pz);
        cut!(n; vx, vy, vz);
        cut!(n; wx, wy, wz);
        cut!(n; qx, qy, qz, qw, finite);
        let alive = &t.alive[..n];
        let (np, nv, nw, turn) = (t.next_p.cut(n), t.next_v.cut(n), t.next_w.cut(n), t.turn.cut(n));
        let (angle, sin, cos) = (&t.angle[..n], &t.sin[..n], &t.cos[..n]);
        for i in 0..n {
            let q = physics::turned(
                DQuat::from_xyzw(qx[i], qy[i], qz[i], qw[i]),
                turn.get(i),
                angle[i],
                (sin[i], cos[i]),
            );
            let (to, v, w) = (np.get(i), nv.get(i), nw.get(i));
            moved[i] = (DVec2::new(to.x, to.y) - DVec2::new(px[i], py[i])).length();
            // Bitwise, not short-circuit: a branch here keeps LLVM from vectorising the loop.
            finite[i] = to.is_finite() & q.is_finite() & v.is_finite() & w.is_finite();
            let ok = alive[i] & finite[i];
            (px[i], py[i], pz[i]) = (pick(ok, to.x, px[i]), pick(ok, to.y, py[i]), pick(ok, to.z, pz[i]));
            (vx[i], vy[i], vz[i]) = (pick(ok, v.x, vx[i]), pick(ok, v.y, vy[i]), pick(ok, v.z, vz[i]));
            (wx[i], wy[i], wz[i]) = (pick(ok, w.x, wx[i]), pick(ok, w.y, wy[i]), pick(ok, w.z, wz[i]));
            (qx[i], qy[i], qz[i], qw[i]) = (
                pick(ok, q.x, qx[i]),
                pick(ok, q.y, qy[i]),
                pick(ok, q.z, qz[i]),
                pick(ok, q.w, qw[i]),
            );
        }
    }
}

super::kernel! {
    /// The rotation matrix and world-frame inverse inertia of every lane where `ok`, from its
    /// orientation.
    fn frames(
        q: &LanesQuat,
        inertia: DVec3,
        ok: &[bool],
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
    ) {
        let n = ok.len();
        cut!(n; r0x, r0y, r0z);
        cut!(n; r1x, r1y, r1z);
        cut!(n; r2x, r2y, r2z);
        cut!(n; i0x, i0y, i0z);
        cut!(n; i1x, i1y, i1z);
        cut!(n; i2x, i2y, i2z);
        let (qx, qy, qz, qw) = (&q.x[..n], &q.y[..n], &q.z[..n], &q.w[..n]);
        for i in 0..n {
            let m = DMat3::from_quat(DQuat::from_xyzw(qx[i], qy[i], qz[i], qw[i]));
            let inv = physics::inv_inertia_from_rotation(&m, inertia);
            // Column by column: an array of the columns keeps LLVM from vectorising.
            let ok = ok[i];
            (r0x[i], r0y[i], r0z[i]) = (pick(ok, m.x_axis.x, r0x[i]), pick(ok, m.x_axis.y, r0y[i]), pick(ok, m.x_axis.z, r0z[i]));
            (r1x[i], r1y[i], r1z[i]) = (pick(ok, m.y_axis.x, r1x[i]), pick(ok, m.y_axis.y, r1y[i]), pick(ok, m.y_axis.z, r1z[i]));
            (r2x[i], r2y[i], r2z[i]) = (pick(ok, m.z_axis.x, r2x[i]), pick(ok, m.z_axis.y, r2y[i]), pick(ok, m.z_axis.z, r2z[i]));
            (i0x[i], i0y[i], i0z[i]) = (pick(ok, inv.x_axis.x, i0x[i]), pick(ok, inv.x_axis.y, i0y[i]), pick(ok, inv.x_axis.z, i0z[i]));
            (i1x[i], i1y[i], i1z[i]) = (pick(ok, inv.y_axis.x, i1x[i]), pick(ok, inv.y_axis.y, i1y[i]), pick(ok, inv.y_axis.z, i1z[i]));
            (i2x[i], i2y[i], i2z[i]) = (pick(ok, inv.z_axis.x, i2x[i]), pick(ok, inv.z_axis.y, i2y[i]), pick(ok, inv.z_axis.z, i2z[i]));
        }
    }
}
