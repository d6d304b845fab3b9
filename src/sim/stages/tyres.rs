//! The tyre stage for every wheel of a block, one slot after another, each slot one loop over
//! the lanes that the compiler vectorises: the columns it writes come in as separate `&mut`
//! slices, so the compiler knows no store can change what the loop reads, and every column is
//! cut to exactly the block's length (a constant), so the loop has no bounds checks
//! ([`super::dispatch`]).

use super::{cut, pick};
use crate::sim::lanes::{FrameView, View3, cut3, matrix_at};
use crate::sim::physics;
use glam::DVec3;

/// What every wheel of the vehicle shares.
pub struct Constants {
    pub stiffness: f64,
    pub damping: f64,
    pub lower: f64,
    pub upper: f64,
    /// Motor torque cap at the tyre, N.
    pub max_force: f64,
    pub inv_dt: f64,
}

/// The columns the stage reads: the bodies' (`frame`, `slip`, `rolling`), and the wheels', slot
/// after slot, as many lanes each as `frame` has.
pub struct Inputs<'a> {
    pub frame: FrameView<'a>,
    pub slip: &'a [f64],
    pub hold: &'a [f64],
    pub rolling: &'a [f64],
    pub rim_cmd: &'a [f64],
    pub steer_sin: &'a [f64],
    pub steer_cos: &'a [f64],
    pub implicit_long: &'a [f64],
    pub implicit_lat: &'a [f64],
    pub raw: &'a [f64],
    pub compression: &'a [f64],
    pub normal: View3<'a>,
    pub point: View3<'a>,
    /// Per wheel, or per body when it is only a lane per body (uniform terrain).
    pub mu: &'a [f64],
}

super::kernel! {
    /// Suspension load and friction-limited tyre force of every live body's wheels, and each
    /// body's sums of its wheels' forces and of their torques about its CoM, for the
    /// integration (summed here, as each force is made, rather than in a loop of their own
    /// that read the forces back: docs/BENCHMARKS.md, "Fewer loops"); a failed body's wheels
    /// keep what they hold, and its sums are of what they hold.
    pub fn run(
        k: &Constants,
        input: &Inputs,
        previous: &mut [f64],
        fx: &mut [f64],
        fy: &mut [f64],
        fz: &mut [f64],
        load_out: &mut [f64],
        rim_speed: &mut [f64],
        ground_speed: &mut [f64],
        slipping: &mut [bool],
        sum_fx: &mut [f64],
        sum_fy: &mut [f64],
        sum_fz: &mut [f64],
        sum_tx: &mut [f64],
        sum_ty: &mut [f64],
        sum_tz: &mut [f64],
    ) {
        let n = input.frame.alive.len();
        cut!(n; sum_fx, sum_fy, sum_fz, sum_tx, sum_ty, sum_tz);
        let f = &input.frame;
        let (px, py, pz) = (&f.p.x[..n], &f.p.y[..n], &f.p.z[..n]);
        let (vx, vy, vz) = (&f.v.x[..n], &f.v.y[..n], &f.v.z[..n]);
        let (wx, wy, wz) = (&f.w.x[..n], &f.w.y[..n], &f.w.z[..n]);
        let rotation = cut3(&f.rotation, n);
        let alive = &f.alive[..n];
        let (slip, hold, rolling) = (&input.slip[..n], &input.hold[..n], &input.rolling[..n]);
        let slots = previous.len() / n.max(1);
        if slots == 0 {
            for c in [sum_fx, sum_fy, sum_fz, sum_tx, sum_ty, sum_tz] {
                c.fill(0.0);
            }
            return;
        }
        for slot in 0..slots {
            // The sums start from zero at the first slot, as the one-body step's do, not from
            // columns filled with zeros first (six fills a step); `0.0 + x` is kept as written,
            // so -0.0 still becomes +0.0.
            let first = slot == 0;
            cut!(n, slot slot; previous);
            cut!(n, slot slot; fx, fy, fz);
            cut!(n, slot slot; load_out, rim_speed);
            cut!(n, slot slot; ground_speed, slipping);
            let o = slot * n;
            let rim_cmd = &input.rim_cmd[o..][..n];
            let (steer_sin, steer_cos) = (&input.steer_sin[o..][..n], &input.steer_cos[o..][..n]);
            let (implicit_long, implicit_lat) = (&input.implicit_long[o..][..n], &input.implicit_lat[o..][..n]);
            let (raw, compression) = (&input.raw[o..][..n], &input.compression[o..][..n]);
            let mu = if input.mu.len() == n { &input.mu[..n] } else { &input.mu[o..][..n] };
            let (normal, point) = (input.normal.slot(slot, n), input.point.slot(slot, n));
            let (nx, ny, nz) = (normal.x, normal.y, normal.z);
            let (cx, cy, cz) = (point.x, point.y, point.z);
            for i in 0..n {
                let p = DVec3::new(px[i], py[i], pz[i]);
                let vel = DVec3::new(vx[i], vy[i], vz[i]);
                let spin = DVec3::new(wx[i], wy[i], wz[i]);
                let rotation = matrix_at(&rotation, i);
                // The damper acts on the ground-relative motion of the hardpoint (the raw
                // compression): the massless linkage re-solves every step and must not feed it.
                let c_dot = (raw[i] - previous[i]) * k.inv_dt;
                let spring = physics::suspension_force(compression[i], c_dot, k.stiffness, k.damping, k.lower, k.upper);
                let n = DVec3::new(nx[i], ny[i], nz[i]);
                // The ground pushes along its normal; its component along the suspension axis is
                // the spring force (the spring force along the tilted body axis instead would push
                // the chassis sideways on slopes).
                let load = spring / n.dot(rotation.z_axis).max(0.2);
                let (fwd, lat) = physics::wheel_axes(&rotation, (steer_sin[i], steer_cos[i]), n);
                let point = DVec3::new(cx[i], cy[i], cz[i]);
                let ground = vel + spin.cross(point - p);
                let (v_long, v_lat) = (ground.dot(fwd), ground.dot(lat));
                let stiffness = physics::implicit_stiffness_pair(slip[i] * load, (implicit_long[i], implicit_lat[i]));
                // The slope's pull across the wheel on the wheel's share of the weight.
                let pull = load * lat.z / n.z.max(0.2);
                let t = physics::traction(rim_cmd[i], (v_long, v_lat), load, mu[i], k.max_force, stiffness, hold[i] * pull);
                let along = if rolling[i] != 0.0 {
                    t.longitudinal + physics::rolling_drag(rolling[i], load, v_long)
                } else {
                    t.longitudinal
                };
                let force = n * load + fwd * along + lat * t.lateral;
                // A failed body is frozen: its lanes keep what they hold.
                let keep = |new: f64, old: f64| if alive[i] { new } else { old };
                previous[i] = keep(raw[i], previous[i]);
                fx[i] = keep(force.x, fx[i]);
                fy[i] = keep(force.y, fy[i]);
                fz[i] = keep(force.z, fz[i]);
                load_out[i] = keep(load, load_out[i]);
                rim_speed[i] = keep(t.rim_speed, rim_speed[i]);
                ground_speed[i] = keep(v_long, ground_speed[i]);
                // Bitwise, not a select: a select on bools keeps LLVM from vectorising the loop.
                slipping[i] = (alive[i] & t.slipping) | (!alive[i] & slipping[i]);
                // The body's sums over its wheels, slot after slot (the one-body step's order).
                let f = DVec3::new(fx[i], fy[i], fz[i]);
                let total = DVec3::new(pick(first, 0.0, sum_fx[i]), pick(first, 0.0, sum_fy[i]), pick(first, 0.0, sum_fz[i])) + f;
                let torque = DVec3::new(pick(first, 0.0, sum_tx[i]), pick(first, 0.0, sum_ty[i]), pick(first, 0.0, sum_tz[i])) + (point - p).cross(f);
                (sum_fx[i], sum_fy[i], sum_fz[i]) = (total.x, total.y, total.z);
                (sum_tx[i], sum_ty[i], sum_tz[i]) = (torque.x, torque.y, torque.z);
            }
        }
    }
}
