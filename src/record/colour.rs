//! Colour ramps: one for probabilities and frictions (viridis-like, readable when printed in grey),
//! one for terrain height (sand to rock, so a tree drawn on it stands out).

/// Piecewise-linear ramp through `stops` at `t` in [0, 1].
fn lerp(stops: &[[u8; 3]], t: f64) -> [u8; 4] {
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let x = t * (stops.len() - 1) as f64;
    let i = (x.floor() as usize).min(stops.len() - 2);
    let f = x - i as f64;
    let c = |k: usize| (stops[i][k] as f64 + (stops[i + 1][k] as f64 - stops[i][k] as f64) * f).round() as u8;
    [c(0), c(1), c(2), 255]
}

/// Viridis-like: dark purple (0) to yellow (1).
pub fn ramp(t: f64) -> [u8; 4] {
    lerp(
        &[
            [68, 1, 84],
            [59, 82, 139],
            [33, 145, 140],
            [94, 201, 98],
            [253, 231, 37],
        ],
        t,
    )
}

/// Low ground dark sand, high ground pale rock.
pub fn terrain(t: f64) -> [u8; 4] {
    lerp(&[[120, 92, 64], [168, 134, 96], [200, 180, 150], [232, 226, 214]], t)
}

/// Red, for failures.
pub const FAILED: [u8; 4] = [220, 30, 30, 255];
/// Orange, for selections the probability bias turned down.
pub const REJECTED: [u8; 4] = [255, 140, 0, 255];
/// Bright blue, for plans.
pub const PLAN: [u8; 4] = [30, 120, 255, 255];
/// Green, for executed trajectories.
pub const EXECUTED: [u8; 4] = [20, 200, 80, 255];

#[cfg(test)]
mod tests {
    #[test]
    fn ramps_hit_their_end_stops_and_clamp() {
        assert_eq!(super::ramp(0.0), [68, 1, 84, 255]);
        assert_eq!(super::ramp(1.0), [253, 231, 37, 255]);
        assert_eq!(super::ramp(7.0), super::ramp(1.0));
        assert_eq!(super::ramp(f64::NAN), super::ramp(0.0));
    }
}
