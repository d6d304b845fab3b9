//! One simulator step, stage by stage, over a block's columns ([`super::lanes`]): plain
//! functions on plain data, so the ECS systems only hand them their components. Each stage runs
//! the per-wheel and per-body physics of [`super::physics`] lane after lane, in the same
//! floating-point order as the single-body functions, so a body's path does not depend on the
//! batch it rides in.

use super::components::Clock;
use super::lanes::{BodyRecords, BodyTerms, ChassisLanes, WheelLanes};
use super::model::SimModel;
use crate::control::{clamp_command, wheel_command};

mod contact;
mod detect;
mod integrate;
mod linkage;
mod tyres;

pub mod simd;
pub(crate) use simd::dispatch;

/// A lane loop, always inlined into the stage that calls it, which [`dispatch`] compiles
/// once per SIMD level: the loop's columns and their lengths do not cross a call.
macro_rules! kernel {
    ($(#[$m:meta])* $vis:vis fn $name:ident ( $($arg:ident : $ty:ty),* $(,)? ) $body:block) => {
        $(#[$m])*
        #[inline(always)]
        #[allow(clippy::too_many_arguments)]
        $vis fn $name($($arg: $ty),*) $body
    };
}
pub(crate) use kernel;

/// Re-borrows each named `&mut` column as exactly `n` lanes (`cut!(n; a, b)`), or as the `n`
/// lanes of wheel slot `s` in a slot-major column (`cut!(n, slot s; a, b)`). The compiler then
/// sees every length, so a loop over `0..n` has no bounds checks and no scalar tail.
macro_rules! cut {
    ($n:expr; $($c:ident),+ $(,)?) => { $(let $c = &mut $c[..$n];)+ };
    ($n:expr, slot $s:expr; $($c:ident),+ $(,)?) => { $(let $c = &mut $c[$s * $n..][..$n];)+ };
}
pub(crate) use cut;

/// `new` where `ok`, else `old`. On the bits, not a select on the bool: in some loops the
/// select keeps LLVM from vectorising.
#[inline(always)]
pub(crate) fn pick(ok: bool, new: f64, old: f64) -> f64 {
    let mask = 0u64.wrapping_sub(ok as u64);
    f64::from_bits((new.to_bits() & mask) | (old.to_bits() & !mask))
}

kernel! {
    /// `to = from` in the lanes where `ok`.
    pub(crate) fn blend(to: &mut [f64], from: &[f64], ok: &[bool]) {
        let n = to.len();
        let (from, ok) = (&from[..n], &ok[..n]);
        for i in 0..n {
            to[i] = pick(ok[i], from[i], to[i]);
        }
    }
}

/// Chassis-terrain collisions are tested every this many steps (100 Hz at the default 5 ms:
/// the chassis moves about 1.4 cm between tests at the paper's 5 km/h).
pub const COLLISION_EVERY: u64 = 2;

dispatch! {
    /// `count` steps of a batch, each the stages in their order, then the clock runs on by the
    /// step. One copy per SIMD level for the whole burst, the stages inlined into it: a step
    /// picks no copy and crosses no call per stage, which cost about 270 of the 2,070
    /// instructions a step paid whatever the batch's size (docs/BENCHMARKS.md, "Fewer loops").
    pub fn steps(
        m: &SimModel,
        clock: &mut Clock,
        c: &mut ChassisLanes,
        terms: &mut BodyTerms,
        records: &mut BodyRecords,
        w: &mut WheelLanes,
        count: u64,
    ) {
        for _ in 0..count {
            control(m, terms, w);
            contact(m, c, w);
            conform(m, c, records, w);
            traction(m, c, terms, w);
            integrate(m, c, records);
            let dt = m.config.step;
            let collide = clock.steps.is_multiple_of(COLLISION_EVERY);
            detect(m, c, terms, records, clock.t + dt, collide);
            clock.steps += 1;
            clock.t = clock.steps as f64 * dt;
        }
    }
}

/// Control law for every body whose command changed: wheel rim speed, steering and the implicit
/// tyre factors (they depend on the steering).
pub fn control(m: &SimModel, terms: &mut BodyTerms, wheels: &mut WheelLanes) {
    if !std::mem::take(&mut terms.any_new) {
        return;
    }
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

kernel! {
    /// Raw suspension compression, ground normal and contact point of every wheel of a live body,
    /// in one vectorised loop per wheel slot ([`contact`]).
    pub fn contact(m: &SimModel, c: &ChassisLanes, w: &mut WheelLanes) {
        let v = &m.vehicle;
        let mut hardpoints = [glam::DVec3::ZERO; crate::sim::MAX_WHEELS];
        for (to, spec) in hardpoints.iter_mut().zip(&v.wheels) {
            *to = spec.hardpoint;
        }
        let wheels = contact::Wheels {
            grid: m.terrain.map.grid(),
            hardpoints: &hardpoints[..v.wheels.len()],
            radius: v.wheel_radius,
        };
        let r = 0..v.wheels.len() * c.len();
        let [nx, ny, nz] = w.normal.range_mut(r.clone());
        let [px, py, pz] = w.point.range_mut(r.clone());
        contact::wheels(
            &c.frame(),
            &wheels,
            &mut w.raw[r.clone()],
            &mut w.compression[r],
            nx,
            ny,
            nz,
            px,
            py,
            pz,
        );
    }
}

pub use linkage::conform;

kernel! {
    /// Suspension load and friction-limited tyre force of every wheel of a live body, and
    /// each body's sum of its wheels' forces and torques, in one vectorised loop per wheel slot
    /// ([`tyres`]).
    pub fn traction(m: &SimModel, c: &mut ChassisLanes, terms: &BodyTerms, w: &mut WheelLanes) {
        let v = &m.vehicle;
        let consts = tyres::Constants {
            stiffness: v.stiffness,
            damping: v.damping,
            lower: v.lower,
            upper: v.upper,
            max_force: v.limits.max_torque / v.wheel_radius,
            inv_dt: 1.0 / m.config.step,
        };
        let n = c.len();
        let r = 0..w.slots * n;
        let friction = &m.terrain.friction;
        // The terrain's friction patches (a search over shapes) stay out of the lane loop; on
        // uniform terrain the bodies' own coefficients are read as they are.
        if !friction.is_uniform() {
            let (x, y) = (&w.point.x[r.clone()], &w.point.y[r.clone()]);
            for (k, mu) in w.mu[r.clone()].iter_mut().enumerate() {
                *mu = terms.mu[k % n] * friction.scale_at(x[k], y[k]);
            }
        }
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
            load,
            rim_speed,
            ground_speed,
            slipping,
            mu,
            ..
        } = &mut *w;
        let (frame, sums) = c.frame_and_sums();
        let input = tyres::Inputs {
            frame,
            slip: &terms.slip[..n],
            hold: &terms.hold[..n],
            rolling: &terms.rolling[..n],
            rim_cmd: &rim_cmd[r.clone()],
            steer_sin: &steer_sin[r.clone()],
            steer_cos: &steer_cos[r.clone()],
            implicit_long: &implicit_long[r.clone()],
            implicit_lat: &implicit_lat[r.clone()],
            raw: &raw[r.clone()],
            compression: &compression[r.clone()],
            normal: normal.range(r.clone()),
            point: point.range(r.clone()),
            mu: if friction.is_uniform() {
                &terms.mu[..n]
            } else {
                &mu[r.clone()]
            },
        };
        let [fx, fy, fz] = force.range_mut(r.clone());
        let [sum_fx, sum_fy, sum_fz] = sums.force.range_mut(0..n);
        let [sum_tx, sum_ty, sum_tz] = sums.torque.range_mut(0..n);
        tyres::run(
            &consts,
            &input,
            &mut previous[r.clone()],
            fx,
            fy,
            fz,
            &mut load[r.clone()],
            &mut rim_speed[r.clone()],
            &mut ground_speed[r.clone()],
            &mut slipping[r],
            sum_fx,
            sum_fy,
            sum_fz,
            sum_tx,
            sum_ty,
            sum_tz,
        );
    }
}

pub use integrate::integrate;

pub use detect::detect;
