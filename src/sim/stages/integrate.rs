//! The integration stage over a batch's columns: the chassis step of [`physics::integrate`]
//! cut into loops over the lanes that vectorise ([`super::dispatch`]) around the one thing that
//! does not, the sine and cosine of each body's turn.
//!
//! 1. the wheels' forces and torques summed per body, slot after slot (as the scalar step does);
//! 2. new position and velocities ([`physics::integrate_motion`]) and the turn of the step;
//! 3. sine and cosine of half the turn, lane by lane;
//! 4. the turned orientation ([`physics::turned`]), the distance moved, finiteness;
//! 5. the bookkeeping: a non-finite step fails the body, else the odometer runs on;
//! 6. the step committed to every live body, with its rotation and inverse inertia.

use super::blend;
use crate::sim::components::Failure;
use crate::sim::lanes::WheelLanes;
use crate::sim::lanes::{BodyRecords, ChassisLanes, LanesQuat, View3, cut3, matrix_at};
use crate::sim::model::SimModel;
use crate::sim::physics;
use glam::{DMat3, DQuat, DVec2, DVec3};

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
    for col in [&mut next.force, &mut next.torque] {
        for x in [&mut col.x, &mut col.y, &mut col.z] {
            x[..n].fill(0.0);
        }
    }
    for slot in 0..wheels.slots {
        let r = slot * n..(slot + 1) * n;
        let [fx, fy, fz] = next.force.range_mut(0..n);
        let [tx, ty, tz] = next.torque.range_mut(0..n);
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
    motion(
        &body,
        npx,
        npy,
        npz,
        nvx,
        nvy,
        nvz,
        nwx,
        nwy,
        nwz,
        ux,
        uy,
        uz,
        &mut next.angle[..n],
    );
    for (i, _) in alive[..n].iter().enumerate().filter(|(_, alive)| **alive) {
        (next.sin[i], next.cos[i]) = (next.angle[i] * 0.5).sin_cos();
    }
    let turn = Turn {
        q,
        p: p.view(n),
        next_p: next.p.view(n),
        next_v: next.v.view(n),
        next_w: next.w.view(n),
        turn: next.turn.view(n),
        angle: &next.angle[..n],
        sin: &next.sin[..n],
        cos: &next.cos[..n],
    };
    let LanesQuat { x, y, z, w: qw } = &mut next.q;
    orientation(&turn, x, y, z, qw, &mut next.moved[..n], &mut next.finite[..n]);
    for (i, alive) in alive[..n].iter_mut().enumerate().filter(|(_, alive)| **alive) {
        let health = &mut records.health[i];
        if next.finite[i] {
            health.odometer += next.moved[i];
        } else {
            health.failure = Some(Failure::NonFinite);
            *alive = false;
        }
    }
    let alive = &alive[..n];
    for (to, from) in [(&mut *p, &next.p), (&mut *v, &next.v), (&mut *w, &next.w)] {
        for (to, from) in [(&mut to.x, &from.x), (&mut to.y, &from.y), (&mut to.z, &from.z)] {
            blend(&mut to[..n], &from[..n], alive);
        }
    }
    for (to, from) in [
        (&mut q.x, &next.q.x),
        (&mut q.y, &next.q.y),
        (&mut q.z, &next.q.z),
        (&mut q.w, &next.q.w),
    ] {
        blend(&mut to[..n], &from[..n], alive);
    }
    let [[r0x, r0y, r0z], [r1x, r1y, r1z], [r2x, r2y, r2z]] = rotation.cols.each_mut().map(|c| c.range_mut(0..n));
    rotations(q, alive, r0x, r0y, r0z, r1x, r1y, r1z, r2x, r2y, r2z);
    let [[i0x, i0y, i0z], [i1x, i1y, i1z], [i2x, i2y, i2z]] = inv_inertia.cols.each_mut().map(|c| c.range_mut(0..n));
    let rotation = rotation.view(n);
    inv_inertias(
        &rotation,
        vehicle.inertia,
        alive,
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

super::dispatch! {
    /// Add one wheel slot's force, and its torque about the CoM at `p`, to every lane's sums.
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
        let (fy, fz, tx, ty, tz) = (&mut fy[..n], &mut fz[..n], &mut tx[..n], &mut ty[..n], &mut tz[..n]);
        let (p, force, point) = (p.cut(n), force.cut(n), point.cut(n));
        for i in 0..n {
            let f = force.get(i);
            let total = DVec3::new(fx[i], fy[i], fz[i]) + f;
            let torque = DVec3::new(tx[i], ty[i], tz[i]) + (point.get(i) - p.get(i)).cross(f);
            (fx[i], fy[i], fz[i]) = (total.x, total.y, total.z);
            (tx[i], ty[i], tz[i]) = (torque.x, torque.y, torque.z);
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

super::dispatch! {
    /// New position and velocities of every lane, and the rotation vector of its step with
    /// that vector's length.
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
    ) {
        let n = angle.len();
        let (px, py, pz) = (&mut px[..n], &mut py[..n], &mut pz[..n]);
        let (vx, vy, vz) = (&mut vx[..n], &mut vy[..n], &mut vz[..n]);
        let (wx, wy, wz) = (&mut wx[..n], &mut wy[..n], &mut wz[..n]);
        let (ux, uy, uz) = (&mut ux[..n], &mut uy[..n], &mut uz[..n]);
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
        }
    }
}

/// What the orientation step reads.
struct Turn<'a> {
    q: &'a LanesQuat,
    p: View3<'a>,
    next_p: View3<'a>,
    next_v: View3<'a>,
    next_w: View3<'a>,
    turn: View3<'a>,
    angle: &'a [f64],
    sin: &'a [f64],
    cos: &'a [f64],
}

super::dispatch! {
    /// The turned orientation of every lane, the plane distance its centre moved, and whether
    /// its new state is finite.
    fn orientation(
        t: &Turn,
        qx: &mut [f64],
        qy: &mut [f64],
        qz: &mut [f64],
        qw: &mut [f64],
        moved: &mut [f64],
        finite: &mut [bool],
    ) {
        let n = moved.len();
        let (qx, qy, qz, qw, finite) = (&mut qx[..n], &mut qy[..n], &mut qz[..n], &mut qw[..n], &mut finite[..n]);
        let (ox, oy, oz, ow) = (&t.q.x[..n], &t.q.y[..n], &t.q.z[..n], &t.q.w[..n]);
        let (p, np) = (t.p.cut(n), t.next_p.cut(n));
        let (nv, nw, turn) = (t.next_v.cut(n), t.next_w.cut(n), t.turn.cut(n));
        let (angle, sin, cos) = (&t.angle[..n], &t.sin[..n], &t.cos[..n]);
        for i in 0..n {
            let q = physics::turned(
                DQuat::from_xyzw(ox[i], oy[i], oz[i], ow[i]),
                turn.get(i),
                angle[i],
                (sin[i], cos[i]),
            );
            let (to, from) = (np.get(i), p.get(i));
            moved[i] = (DVec2::new(to.x, to.y) - DVec2::new(from.x, from.y)).length();
            // Bitwise, not short-circuit: a branch here keeps LLVM from vectorising the loop.
            finite[i] = to.is_finite() & q.is_finite() & nv.get(i).is_finite() & nw.get(i).is_finite();
            (qx[i], qy[i], qz[i], qw[i]) = (q.x, q.y, q.z, q.w);
        }
    }
}

super::dispatch! {
    /// The rotation matrix of every lane where `ok`, from its orientation.
    fn rotations(
        q: &LanesQuat,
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
    ) {
        let n = ok.len();
        let (r0x, r0y, r0z) = (&mut r0x[..n], &mut r0y[..n], &mut r0z[..n]);
        let (r1x, r1y, r1z) = (&mut r1x[..n], &mut r1y[..n], &mut r1z[..n]);
        let (r2x, r2y, r2z) = (&mut r2x[..n], &mut r2y[..n], &mut r2z[..n]);
        let (qx, qy, qz, qw) = (&q.x[..n], &q.y[..n], &q.z[..n], &q.w[..n]);
        for i in 0..n {
            let m = DMat3::from_quat(DQuat::from_xyzw(qx[i], qy[i], qz[i], qw[i]));
            // Column by column: an array of the nine columns keeps LLVM from vectorising.
            let keep = |new: f64, old: f64| if ok[i] { new } else { old };
            (r0x[i], r0y[i], r0z[i]) = (keep(m.x_axis.x, r0x[i]), keep(m.x_axis.y, r0y[i]), keep(m.x_axis.z, r0z[i]));
            (r1x[i], r1y[i], r1z[i]) = (keep(m.y_axis.x, r1x[i]), keep(m.y_axis.y, r1y[i]), keep(m.y_axis.z, r1z[i]));
            (r2x[i], r2y[i], r2z[i]) = (keep(m.z_axis.x, r2x[i]), keep(m.z_axis.y, r2y[i]), keep(m.z_axis.z, r2z[i]));
        }
    }
}

super::dispatch! {
    /// The world-frame inverse inertia of every lane where `ok`, from its rotation.
    fn inv_inertias(
        rotation: &[View3; 3],
        inertia: DVec3,
        ok: &[bool],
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
        let (i0x, i0y, i0z) = (&mut i0x[..n], &mut i0y[..n], &mut i0z[..n]);
        let (i1x, i1y, i1z) = (&mut i1x[..n], &mut i1y[..n], &mut i1z[..n]);
        let (i2x, i2y, i2z) = (&mut i2x[..n], &mut i2y[..n], &mut i2z[..n]);
        let r = cut3(rotation, n);
        for i in 0..n {
            let m = physics::inv_inertia_from_rotation(&matrix_at(&r, i), inertia);
            let keep = |new: f64, old: f64| if ok[i] { new } else { old };
            (i0x[i], i0y[i], i0z[i]) = (keep(m.x_axis.x, i0x[i]), keep(m.x_axis.y, i0y[i]), keep(m.x_axis.z, i0z[i]));
            (i1x[i], i1y[i], i1z[i]) = (keep(m.y_axis.x, i1x[i]), keep(m.y_axis.y, i1y[i]), keep(m.y_axis.z, i1z[i]));
            (i2x[i], i2y[i], i2z[i]) = (keep(m.z_axis.x, i2x[i]), keep(m.z_axis.y, i2y[i]), keep(m.z_axis.z, i2z[i]));
        }
    }
}
