//! Steering (ALGORITHM.md §2.3) and the probability bias (§4), as pure functions.

use super::index::Target;
use crate::geom::Pose2;

/// A drive action: speed, curvature and a whole number of simulator steps.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Action {
    pub v: f64,
    pub curvature: f64,
    pub steps: u64,
}

/// The constant-curvature arc tangent to the heading at `from` through `to`, clipped to
/// `max_curvature`; arc length up to `extend_length` or to the target. Returns (curvature, arc
/// length of the reference point).
///
/// `offset` is how far the planned point (the body centre) sits ahead of the point the
/// curvature command applies to (the rear-axle midpoint, on whose line the instantaneous
/// centre of rotation lies, PAPER.md §2). The centre then moves on a circle about
/// `(-offset, 1/kappa)` in the body frame, which passes through the target (x_l, y_l) for
/// `kappa = 2 y_l / (x_l^2 + y_l^2 + 2 offset x_l)`: ALGORITHM.md's `2 y_l / (x_l^2 + y_l^2)`
/// at `offset = 0`.
pub fn arc_to(from: Pose2, to: &Target, max_curvature: f64, extend_length: f64, offset: f64) -> (f64, f64) {
    let (dx, dy) = (to.x - from.x, to.y - from.y);
    let (s, c) = from.yaw.sin_cos();
    let (xl, yl) = (c * dx + s * dy, -s * dx + c * dy);
    let d2 = xl * xl + yl * yl;
    if d2 < 1e-18 {
        return (0.0, 0.0);
    }
    let denom = d2 + 2.0 * offset * xl;
    let k_exact = if denom.abs() < 1e-12 {
        f64::INFINITY.copysign(yl)
    } else {
        2.0 * yl / denom
    };
    let k = k_exact.clamp(-max_curvature, max_curvature);
    // Reference-point arc length to the target: swept angle about the centre of rotation
    // times the reference point's radius 1/|k|.
    let to_target = if k_exact.abs() < 1e-9 {
        xl.max(0.0)
    } else if k != k_exact {
        f64::INFINITY
    } else {
        let r = 1.0 / k_exact;
        let (ax, ay) = (offset, -r);
        let (bx, by) = (xl + offset, yl - r);
        let swept = (ax * by - ay * bx).atan2(ax * bx + ay * by) * r.signum();
        let swept = if swept < 0.0 {
            swept + std::f64::consts::TAU
        } else {
            swept
        };
        swept * r.abs()
    };
    (k, to_target.min(extend_length))
}

/// Node cost `C = -ln P_reach + lambda * trace(Sigma_xy)`.
pub fn cost(ln_p: f64, cov: &[[f64; 3]; 3], lambda: f64) -> f64 {
    -ln_p + lambda * (cov[0][0] + cov[1][1])
}

/// Urmson quality `q = 1 - (C - C_opt) / (C_max - C_opt)` with `C_opt = 0` (the root); 1 while
/// every node costs nothing.
pub fn quality(c: f64, c_max: f64) -> f64 {
    if c_max <= 0.0 {
        1.0
    } else {
        (1.0 - c / c_max).clamp(0.0, 1.0)
    }
}

/// Accept a node for extension when the draw `r ~ U(0, 1)` falls below `max(q, q_floor)`.
pub fn accept(q: f64, q_floor: f64, r: f64) -> bool {
    r < q.max(q_floor)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arcs() {
        let t = |x: f64, y: f64| Target { x, y, yaw: None };
        // Straight ahead.
        assert_eq!(
            arc_to(Pose2::new(0.0, 0.0, 0.0), &t(0.6, 0.0), 0.2, 1.0, 0.0),
            (0.0, 0.6)
        );
        // A point on the left circle of radius 10 (k = 0.1): (10 sin a, 10 (1 - cos a)).
        let a: f64 = 0.05;
        let (k, l) = arc_to(
            Pose2::new(0.0, 0.0, 0.0),
            &t(10.0 * a.sin(), 10.0 * (1.0 - a.cos())),
            0.2,
            5.0,
            0.0,
        );
        assert!((k - 0.1).abs() < 1e-9 && (l - 0.5).abs() < 1e-9, "{k} {l}");
        // With the body centre h ahead of the rear axle: the centre of rotation is (-h, 10);
        // the centre after the rear axle turns by a lies at (-h, 10) + R(a) (h, -10).
        let h = 0.285;
        let (x, y) = (-h + h * a.cos() + 10.0 * a.sin(), 10.0 + h * a.sin() - 10.0 * a.cos());
        let (k, l) = arc_to(Pose2::new(0.0, 0.0, 0.0), &t(x, y), 0.2, 5.0, h);
        assert!((k - 0.1).abs() < 1e-9 && (l - 0.5).abs() < 1e-9, "{k} {l}");
        // Clipped to the vehicle's limit, full extension length.
        assert_eq!(
            arc_to(Pose2::new(1.0, 1.0, 1.0), &t(0.0, 5.0), 0.2, 1.0, 0.0),
            (0.2, 1.0)
        );
        // Mirror.
        let (k2, _) = arc_to(Pose2::new(0.0, 0.0, 0.0), &t(1.0, -0.3), 0.2, 1.0, h);
        let (k3, _) = arc_to(Pose2::new(0.0, 0.0, 0.0), &t(1.0, 0.3), 0.2, 1.0, h);
        assert_eq!(k2, -k3);
    }

    #[test]
    fn bias() {
        assert_eq!(quality(0.0, 0.0), 1.0);
        assert_eq!(quality(1.0, 2.0), 0.5);
        assert_eq!(quality(2.0, 2.0), 0.0);
        assert!(accept(0.0, 0.1, 0.05));
        assert!(!accept(0.0, 0.1, 0.2));
        assert!(accept(0.5, 0.1, 0.4));
        let cov = [[0.1, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 9.0]];
        assert!((cost((0.5f64).ln(), &cov, 2.0) - (0.5f64.ln().abs() + 0.6)).abs() < 1e-12);
    }
}
