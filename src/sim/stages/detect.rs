//! The failure checks of every live body, in the order of precedence ALGORITHM.md §3 gives them:
//! leaving the map, tip-over, then the chassis underside corner by corner (terrain, then
//! keep-out zones), then the stuck rule. The terrain-side checks of every lane run as one
//! vectorised loop ([`super::dispatch`]) that writes a verdict per lane; the rest (keep-out
//! shapes, the stuck window, the records) is a plain loop over the lanes that reads it.

use crate::sim::components::{Failure, Health};
use crate::sim::lanes::{BodyRecords, BodyTerms, ChassisLanes, View3, cut3, matrix_at};
use crate::sim::model::SimModel;
use crate::sim::physics;
use crate::terrain::Grid;
use glam::{DMat3, DVec3};

/// Verdicts of [`verdicts`] besides `k` in 0..4, the underside's first corner under the terrain,
/// and 4, none under it.
const OUT_OF_MAP: u8 = 5;
const TIPPED: u8 = 6;

/// What the terrain-side checks need of the vehicle and the map.
struct Checks<'a> {
    grid: Grid<'a>,
    /// The map's extent: min x, min y, max x, max y.
    bounds: (f64, f64, f64, f64),
    tan_max_roll: f64,
    sin_max_pitch: f64,
    /// The chassis underside's corners in the body frame, and whether to test them this step.
    corners: [DVec3; 4],
    collide: bool,
}

/// Tip-over, leaving the map, collisions and lack of progress of every live body, at simulated
/// time `t` (the end of this step); `collide` asks for the chassis-terrain test this step.
pub fn detect(m: &SimModel, c: &mut ChassisLanes, terms: &BodyTerms, records: &mut BodyRecords, t: f64, collide: bool) {
    let v = &m.vehicle;
    let dt = m.config.step;
    let n = c.len();
    let checks = Checks {
        grid: m.terrain.map.grid(),
        bounds: m.terrain.map.bounds(),
        tan_max_roll: v.tan_max_roll,
        sin_max_pitch: v.sin_max_pitch,
        corners: [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
            .map(|(sx, sy)| DVec3::new(sx * v.half_length, sy * v.half_width, v.underside)),
        collide,
    };
    verdicts(&checks, c.p.view(n), &c.rotation.view(n), &mut records.verdict[..n]);
    // Where a chassis centre must be for a corner to reach a keep-out zone: the zones' bounds
    // grown by the corners' reach (with a margin for rounding), so that most bodies skip the
    // corner-by-corner test.
    let reach = checks.corners[0].length() * (1.0 + 1e-9) + 1e-9;
    let near = m.keep_out.iter().map(|z| z.bounds()).fold(
        (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY),
        |a, b| {
            (
                a.0.min(b.0 - reach),
                a.1.min(b.1 - reach),
                a.2.max(b.2 + reach),
                a.3.max(b.3 + reach),
            )
        },
    );
    for i in 0..n {
        if !c.alive[i] {
            continue;
        }
        let cmd = terms.command[i];
        let health = &mut records.health[i];
        let capped = cmd.v.signum() * cmd.v.abs().min(v.limits.max_velocity);
        health.commanded += capped.abs() * dt;
        health.window.command(capped, dt);
        health.steps += 1;
        health.failure = match records.verdict[i] {
            OUT_OF_MAP => Some(Failure::OutOfMap),
            TIPPED => Some(Failure::TipOver),
            verdict => {
                // Keep-out zones are shapes, not terrain: tested here, on the corners before the
                // first one under the terrain (at that corner the terrain comes first).
                let rock = verdict as usize;
                let (x, y) = (c.p.x[i], c.p.y[i]);
                let kept_out = collide
                    && (near.0..=near.2).contains(&x)
                    && (near.1..=near.3).contains(&y)
                    && checks.corners[..rock].iter().any(|&corner| {
                        let corner = c.p.get(i) + c.rotation.get(i) * corner;
                        m.keep_out.iter().any(|z| z.contains(corner.x, corner.y))
                    });
                if kept_out {
                    Some(Failure::KeepOut)
                } else if rock < 4 {
                    Some(Failure::RockCollision)
                } else if health.window.due(t, m.config.stuck_window) {
                    stuck(m, c.p.get(i), &c.rotation.get(i), health, t)
                } else {
                    None
                }
            }
        };
        c.alive[i] = health.failure.is_none();
    }
}

/// The stuck rule, for a window that is over.
fn stuck(m: &SimModel, p: DVec3, rotation: &DMat3, health: &mut Health, t: f64) -> Option<Failure> {
    let cfg = &m.config;
    let heading = rotation.x_axis.truncate().normalize_or_zero();
    let stuck = health
        .window
        .check(t, p.truncate(), heading, cfg.stuck_window, cfg.stuck_fraction);
    stuck.then_some(Failure::Stuck)
}

super::dispatch! {
    /// The verdict of the terrain-side checks for every lane, live or not (a failed body's
    /// verdict is never read).
    fn verdicts(checks: &Checks, p: View3, rotation: &[View3; 3], verdict: &mut [u8]) {
        let n = verdict.len();
        let p = p.cut(n);
        let rotation = cut3(rotation, n);
        let (x0, y0, x1, y1) = checks.bounds;
        for (i, verdict) in verdict.iter_mut().enumerate() {
            let (p, r) = (p.get(i), matrix_at(&rotation, i));
            let inside = (p.x >= x0) & (p.x <= x1) & (p.y >= y0) & (p.y <= y1);
            let tipped = physics::tipped(&r, checks.tan_max_roll, checks.sin_max_pitch);
            // The first corner under the terrain, found from the last corner back. Selects on
            // 32-bit lanes, narrowed to the byte at the end: picked as bytes, or through an
            // `if`-chain, the loop stayed scalar (BENCHMARKS.md, "Eight lanes").
            let mut rock = 4u32;
            if checks.collide {
                for k in (0..4).rev() {
                    let corner = p + r * checks.corners[k];
                    let under = corner.z < checks.grid.height(corner.x, corner.y);
                    rock = if under { k as u32 } else { rock };
                }
            }
            let v = if tipped { TIPPED as u32 } else { rock };
            *verdict = if inside { v } else { OUT_OF_MAP as u32 } as u8;
        }
    }
}
