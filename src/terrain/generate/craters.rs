//! Impact craters: parabolic bowl with a raised rim that decays outside.

use crate::terrain::Heightmap;
use rand::RngExt;

/// Add craters at `density` per 100 m^2 with radii from a power law between `radii`.
pub fn add_craters(
    map: &mut Heightmap,
    rng: &mut impl rand::Rng,
    density: f64,
    radii: (f64, f64),
    depth_ratio: f64,
    rim_ratio: f64,
) {
    let (x0, y0, x1, y1) = map.bounds();
    let area = (x1 - x0) * (y1 - y0);
    let count = stochastic_round(rng, density * area / 100.0);
    let (rmin, rmax) = radii;
    for _ in 0..count {
        let (cx, cy) = (rng.random_range(x0..=x1), rng.random_range(y0..=y1));
        // Inverse CDF of N(>r) ~ r^-2 truncated to [rmin, rmax].
        let u: f64 = rng.random();
        let r = rmin / (1.0 - u * (1.0 - (rmin / rmax).powi(2))).sqrt();
        stamp_crater(map, cx, cy, r, depth_ratio * 2.0 * r, rim_ratio * 2.0 * r);
    }
}

/// Crater profile relative to the ground, at normalised radius `rho` = distance / radius.
pub fn crater_profile(rho: f64, depth: f64, rim: f64) -> f64 {
    if rho <= 1.0 {
        (depth + rim) * rho * rho - depth
    } else {
        rim * rho.powi(-3)
    }
}

fn stamp_crater(map: &mut Heightmap, cx: f64, cy: f64, r: f64, depth: f64, rim: f64) {
    let reach = 3.0 * r;
    let res = map.resolution;
    let i0 = (((cx - reach - map.origin.0) / res).floor().max(0.0)) as usize;
    let j0 = (((cy - reach - map.origin.1) / res).floor().max(0.0)) as usize;
    let i1 = ((((cx + reach - map.origin.0) / res).ceil()) as usize).min(map.nx - 1);
    let j1 = ((((cy + reach - map.origin.1) / res).ceil()) as usize).min(map.ny - 1);
    for j in j0..=j1 {
        for i in i0..=i1 {
            let (x, y) = map.position(i, j);
            let rho = ((x - cx).powi(2) + (y - cy).powi(2)).sqrt() / r;
            if rho <= 3.0 {
                let h = map.at(i, j) + crater_profile(rho, depth, rim);
                map.set(i, j, h);
            }
        }
    }
}

/// floor(x) plus one with probability frac(x): an unbiased integer count.
pub fn stochastic_round(rng: &mut impl rand::Rng, x: f64) -> usize {
    let base = x.floor();
    let extra = if rng.random::<f64>() < x - base { 1 } else { 0 };
    base as usize + extra
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profile_shape() {
        assert_eq!(crater_profile(0.0, 0.3, 0.06), -0.3);
        assert!((crater_profile(1.0, 0.3, 0.06) - 0.06).abs() < 1e-12);
        assert!((crater_profile(2.0, 0.3, 0.06) - 0.06 / 8.0).abs() < 1e-12);
    }
}
