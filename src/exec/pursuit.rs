//! Pure pursuit (Coulter 1992) as pure functions: the goal point one lookahead ahead of the
//! closest path point, and the curvature of the arc through it.

use crate::geom::Pose2;

/// `kappa = 2 y / (x^2 + y^2)` for a goal point (x, y) in the vehicle frame, clipped.
pub fn pursuit_curvature(pose: Pose2, goal: (f64, f64), max_curvature: f64) -> f64 {
    let (s, c) = pose.yaw.sin_cos();
    let (dx, dy) = (goal.0 - pose.x, goal.1 - pose.y);
    let (x, y) = (c * dx + s * dy, -s * dx + c * dy);
    let d2 = x * x + y * y;
    if d2 < 1e-12 {
        0.0
    } else {
        (2.0 * y / d2).clamp(-max_curvature, max_curvature)
    }
}

/// Tracking state along a path: the closest point only moves forward.
#[derive(Clone, Debug)]
pub struct Pursuit {
    path: Vec<(f64, f64)>,
    /// Cumulative arc length at each point.
    s: Vec<f64>,
    closest: usize,
    lookahead: f64,
}

impl Pursuit {
    pub fn new(path: &[Pose2], lookahead: f64) -> Pursuit {
        let pts: Vec<(f64, f64)> = path.iter().map(|p| (p.x, p.y)).collect();
        let mut s = vec![0.0; pts.len()];
        for i in 1..pts.len() {
            s[i] = s[i - 1] + ((pts[i].0 - pts[i - 1].0).powi(2) + (pts[i].1 - pts[i - 1].1).powi(2)).sqrt();
        }
        Pursuit {
            path: pts,
            s,
            closest: 0,
            lookahead,
        }
    }

    /// The curvature to command at `pose`, or `None` once the path end is reached.
    pub fn curvature(&mut self, pose: Pose2, max_curvature: f64) -> Option<f64> {
        let n = self.path.len();
        if n == 0 {
            return None;
        }
        let d = |i: usize| (self.path[i].0 - pose.x).powi(2) + (self.path[i].1 - pose.y).powi(2);
        // Search forward within a window of one lookahead past the current closest point.
        let mut best = self.closest;
        let mut i = self.closest;
        while i + 1 < n && self.s[i + 1] - self.s[self.closest] <= 2.0 * self.lookahead {
            i += 1;
            if d(i) < d(best) {
                best = i;
            }
        }
        self.closest = best;
        let (end_x, end_y) = self.path[n - 1];
        // Done when the end lies behind the vehicle and within reach of the lookahead.
        let (s, c) = pose.yaw.sin_cos();
        let ahead = c * (end_x - pose.x) + s * (end_y - pose.y);
        if best == n - 1 || (self.s[n - 1] - self.s[best] < self.lookahead && ahead <= 0.0) {
            return None;
        }
        let target_s = self.s[best] + self.lookahead;
        let j = (best..n).find(|&j| self.s[j] >= target_s).unwrap_or(n - 1);
        Some(pursuit_curvature(pose, self.path[j], max_curvature))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curvature_of_the_arc_through_the_goal_point() {
        // Goal 1 m ahead and 1 m left: the arc of radius 1 (k = 1).
        assert!((pursuit_curvature(Pose2::new(0.0, 0.0, 0.0), (1.0, 1.0), 5.0) - 1.0).abs() < 1e-12);
        assert_eq!(pursuit_curvature(Pose2::new(0.0, 0.0, 0.0), (1.0, 1.0), 0.2), 0.2);
        assert_eq!(pursuit_curvature(Pose2::new(2.0, 0.0, 0.0), (3.0, 0.0), 0.2), 0.0);
        let path: Vec<Pose2> = (0..=100).map(|i| Pose2::new(i as f64 * 0.1, 0.5, 0.0)).collect();
        let mut p = Pursuit::new(&path, 1.0);
        assert!(p.curvature(Pose2::new(0.0, 0.0, 0.0), 1.0).unwrap() > 0.0);
        // Driving along, it keeps steering until the end of the path is passed.
        let stop = (0..120)
            .map(|i| i as f64 * 0.1)
            .find(|&x| p.curvature(Pose2::new(x, 0.5, 0.0), 1.0).is_none());
        assert!(stop.is_some_and(|x| (10.0..10.3).contains(&x)), "{stop:?}");
    }
}
