//! Rocks as terrain features: the Mars rock-abundance size-frequency model and half-ellipsoid
//! stamping.

use super::craters::stochastic_round;
use crate::terrain::Heightmap;
use rand::RngExt;
use serde::{Deserialize, Serialize};

/// A rock on the ground: centre (m), diameter (m) and height above the ground (m).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rock {
    pub x: f64,
    pub y: f64,
    pub diameter: f64,
    pub height: f64,
}

/// Golombek & Rapp (1997): fraction of area covered by rocks of diameter >= `d` (m) at total
/// rock coverage `k`.
pub fn golombek_rapp_cumulative_area(k: f64, d: f64) -> f64 {
    let q = 1.79 + 0.152 / k;
    k * (-q * d).exp()
}

/// Draw a rock field over `bounds` following the model between `diameters`.
pub fn rock_field(
    bounds: (f64, f64, f64, f64),
    rng: &mut impl rand::Rng,
    coverage: f64,
    diameters: (f64, f64),
    height_ratio: f64,
) -> Vec<Rock> {
    let (x0, y0, x1, y1) = bounds;
    let area = (x1 - x0) * (y1 - y0);
    let (dmin, dmax) = diameters;
    let bins = (((dmax - dmin) / 0.01).ceil() as usize).max(1);
    let width = (dmax - dmin) / bins as f64;
    let mut rocks = Vec::new();
    for b in 0..bins {
        let (lo, hi) = (dmin + b as f64 * width, dmin + (b + 1) as f64 * width);
        let frac = golombek_rapp_cumulative_area(coverage, lo) - golombek_rapp_cumulative_area(coverage, hi);
        let mid = 0.5 * (lo + hi);
        let expected = frac * area / (std::f64::consts::PI * mid * mid / 4.0);
        for _ in 0..stochastic_round(rng, expected) {
            let d = rng.random_range(lo..hi);
            rocks.push(Rock {
                x: rng.random_range(x0..=x1),
                y: rng.random_range(y0..=y1),
                diameter: d,
                height: height_ratio * d,
            });
        }
    }
    rocks
}

/// Height of a rock above the ground at (x, y), 0 outside it.
pub fn rock_profile(rock: &Rock, x: f64, y: f64) -> f64 {
    let r = rock.diameter / 2.0;
    let rho2 = ((x - rock.x).powi(2) + (y - rock.y).powi(2)) / (r * r);
    if rho2 < 1.0 {
        rock.height * (1.0 - rho2).sqrt()
    } else {
        0.0
    }
}

/// Raise the terrain by the rocks (overlapping rocks: the taller profile wins).
pub fn stamp_rocks(map: &mut Heightmap, rocks: &[Rock]) {
    let mut extra = vec![0.0f64; map.nx * map.ny];
    let res = map.resolution;
    for rock in rocks {
        let r = rock.diameter / 2.0;
        let i0 = (((rock.x - r - map.origin.0) / res).floor().max(0.0)) as usize;
        let j0 = (((rock.y - r - map.origin.1) / res).floor().max(0.0)) as usize;
        let i1 = ((((rock.x + r - map.origin.0) / res).ceil().max(0.0)) as usize).min(map.nx - 1);
        let j1 = ((((rock.y + r - map.origin.1) / res).ceil().max(0.0)) as usize).min(map.ny - 1);
        for j in j0..=j1 {
            for i in i0..=i1 {
                let (x, y) = map.position(i, j);
                let e = &mut extra[j * map.nx + i];
                *e = e.max(rock_profile(rock, x, y));
            }
        }
    }
    for (h, e) in map.heights.iter_mut().zip(extra) {
        *h += e as f32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn model_values() {
        // k = 0.07: q = 1.79 + 0.152 / 0.07 = 3.961428..., F(0) = k.
        assert!((golombek_rapp_cumulative_area(0.07, 0.0) - 0.07).abs() < 1e-15);
        let q = 1.79 + 0.152 / 0.07;
        assert!((golombek_rapp_cumulative_area(0.07, 0.5) - 0.07 * (-q * 0.5f64).exp()).abs() < 1e-15);
    }

    #[test]
    fn field_covers_about_the_model_area() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        let (k, dmin, dmax) = (0.1, 0.1, 1.0);
        let rocks = rock_field((0.0, 0.0, 100.0, 100.0), &mut rng, k, (dmin, dmax), 0.5);
        let covered: f64 = rocks
            .iter()
            .map(|r| std::f64::consts::PI * r.diameter.powi(2) / 4.0)
            .sum();
        let want = (golombek_rapp_cumulative_area(k, dmin) - golombek_rapp_cumulative_area(k, dmax)) * 1e4;
        assert!((covered / want - 1.0).abs() < 0.1, "covered {covered} want {want}");
        assert!(rocks.iter().all(|r| r.diameter >= dmin && r.diameter <= dmax));
    }

    #[test]
    fn stamping_raises_the_ground() {
        let mut m = Heightmap::flat(21, 21, (0.0, 0.0), 0.1);
        stamp_rocks(
            &mut m,
            &[Rock {
                x: 1.0,
                y: 1.0,
                diameter: 0.4,
                height: 0.2,
            }],
        );
        assert!((m.height(1.0, 1.0) - 0.2).abs() < 1e-6);
        assert_eq!(m.height(1.5, 1.0), 0.0);
    }
}
