//! The rocker-bogie stage (6WRB) over a block's columns: [`physics::conform`] cut into loops
//! over the lanes that vectorise ([`super::dispatch`]). The first also takes the sine and
//! cosine of each body's rocker angle by the series of [`physics::sin_cos`]; a plain loop
//! hands the rare large angle to libm.

use super::cut;
use crate::sim::lanes::{BodyRecords, ChassisLanes, WheelLanes};
use crate::sim::model::SimModel;
use crate::sim::physics::{self, Linkage};

super::kernel! {
    /// Rocker-bogie conformity (6WRB): lift the wheels so the six springs share the load.
    pub fn conform(m: &SimModel, c: &ChassisLanes, records: &mut BodyRecords, w: &mut WheelLanes) {
        let v = &m.vehicle;
        let (Some(linkage), Some(slots)) = (v.linkage.as_ref(), v.linkage_slots) else {
            return;
        };
        let n = c.len();
        let alive = &c.alive[..n];
        let lanes = |slot: usize| slot * n..(slot + 1) * n;
        // [left front, middle, rear, right front, middle, rear] as wheel slots.
        let [[lf, lm, lr], [rf, rm, rr]] = slots;
        let order = [lf, lm, lr, rf, rm, rr];
        let scratch = &mut records.rocker;
        let raw = order.map(|slot| &w.raw[lanes(slot)]);
        rocker_angles(
            linkage,
            &raw,
            &mut scratch.angle[..n],
            &mut scratch.sin[..n],
            &mut scratch.cos[..n],
        );
        large_angles_by_libm(&scratch.angle[..n], &mut scratch.sin[..n], &mut scratch.cos[..n]);
        let [lb, rb] = &mut scratch.bogie;
        let (lifted, a) = (&mut scratch.lifted[..6 * n], &scratch.angle);
        {
            let mut six = lifted.chunks_exact_mut(n.max(1));
            let mut next = || six.next().unwrap_or_default();
            let (l0, l1, l2, l3, l4, l5) = (next(), next(), next(), next(), next(), next());
            let sin_cos = (&scratch.sin[..n], &scratch.cos[..n]);
            lifts(
                linkage,
                &raw,
                sin_cos,
                alive,
                l0,
                l1,
                l2,
                l3,
                l4,
                l5,
                &mut lb[..n],
                &mut rb[..n],
            );
        }
        for (k, &slot) in order.iter().enumerate() {
            super::blend(&mut w.compression[lanes(slot)], &lifted[k * n..(k + 1) * n], alive);
        }
        for (i, _) in alive.iter().enumerate().filter(|(_, alive)| **alive) {
            records.linkage[i].rocker = a[i];
            records.linkage[i].bogie = [lb[i], rb[i]];
        }
    }
}

super::kernel! {
    /// The left rocker angle of every lane, from the raw compressions of its six wheels, with
    /// its sine and cosine by the small-angle series (the caller redoes the rare lane beyond
    /// [`physics::SMALL_ANGLE`]).
    fn rocker_angles(l: &Linkage, raw: &[&[f64]; 6], angle: &mut [f64], sin: &mut [f64], cos: &mut [f64]) {
        let n = angle.len();
        cut!(n; sin, cos);
        let raw = [&raw[0][..n], &raw[1][..n], &raw[2][..n], &raw[3][..n], &raw[4][..n], &raw[5][..n]];
        for i in 0..n {
            let side = |s: usize| [raw[3 * s][i], raw[3 * s + 1][i], raw[3 * s + 2][i]];
            angle[i] = physics::rocker_angle(l, [side(0), side(1)]);
            (sin[i], cos[i]) = physics::small_sin_cos(angle[i]);
        }
    }
}

super::kernel! {
    /// The six compressions after the lift, [left front, middle, rear, right front, middle,
    /// rear], and both bogie angles of every lane, for the rocker angle's sine and cosine; a
    /// failed body's bogie angles are kept (its compressions are kept by the caller).
    fn lifts(
        l: &Linkage,
        raw: &[&[f64]; 6],
        sin_cos: (&[f64], &[f64]),
        alive: &[bool],
        l0: &mut [f64],
        l1: &mut [f64],
        l2: &mut [f64],
        l3: &mut [f64],
        l4: &mut [f64],
        l5: &mut [f64],
        left_bogie: &mut [f64],
        right_bogie: &mut [f64],
    ) {
        let n = alive.len();
        let raw = [&raw[0][..n], &raw[1][..n], &raw[2][..n], &raw[3][..n], &raw[4][..n], &raw[5][..n]];
        let (sin, cos, left_bogie, right_bogie) = (&sin_cos.0[..n], &sin_cos.1[..n], &mut left_bogie[..n], &mut right_bogie[..n]);
        cut!(n; l0, l1, l2, l3, l4, l5);
        for i in 0..n {
            let side = |s: usize| [raw[3 * s][i], raw[3 * s + 1][i], raw[3 * s + 2][i]];
            let ([[a, b, c], [d, e, f]], phis) = physics::linkage_lifts(l, [side(0), side(1)], (sin[i], cos[i]));
            // Column by column: an array of the six columns keeps LLVM from vectorising.
            (l0[i], l1[i], l2[i]) = (raw[0][i] - a, raw[1][i] - b, raw[2][i] - c);
            (l3[i], l4[i], l5[i]) = (raw[3][i] - d, raw[4][i] - e, raw[5][i] - f);
            let keep = |new: f64, old: f64| if alive[i] { new } else { old };
            left_bogie[i] = keep(phis[0], left_bogie[i]);
            right_bogie[i] = keep(phis[1], right_bogie[i]);
        }
    }
}

/// After the rocker loop gave every lane the small-angle series' sine and cosine of its angle,
/// the rare lane beyond the series' range gets libm's, as [`physics::sin_cos`] would have
/// given it.
fn large_angles_by_libm(angle: &[f64], sin: &mut [f64], cos: &mut [f64]) {
    let n = angle.len();
    cut!(n; sin, cos);
    for (i, &a) in angle.iter().enumerate() {
        if !physics::is_small_angle(a) {
            (sin[i], cos[i]) = a.sin_cos();
        }
    }
}
