//! Planar shapes used for keep-out zones and friction patches.

use serde::{Deserialize, Serialize};

/// A planar region in world coordinates (m).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Shape {
    /// Closed disc: a point at distance <= radius is inside.
    Disc { center: (f64, f64), radius: f64 },
    /// Simple polygon, vertices in order (either orientation), implicitly closed.
    Polygon { points: Vec<(f64, f64)> },
}

impl Shape {
    pub fn contains(&self, x: f64, y: f64) -> bool {
        match self {
            Shape::Disc { center, radius } => {
                let (dx, dy) = (x - center.0, y - center.1);
                dx * dx + dy * dy <= radius * radius
            }
            Shape::Polygon { points } => point_in_polygon(points, x, y),
        }
    }

    /// True when a disc of radius `r` at (x, y) overlaps the shape.
    pub fn overlaps_disc(&self, x: f64, y: f64, r: f64) -> bool {
        match self {
            Shape::Disc { center, radius } => {
                let (dx, dy) = (x - center.0, y - center.1);
                (dx * dx + dy * dy).sqrt() <= radius + r
            }
            Shape::Polygon { points } => point_in_polygon(points, x, y) || polygon_edge_distance(points, x, y) <= r,
        }
    }

    /// Axis-aligned bounds (min_x, min_y, max_x, max_y).
    pub fn bounds(&self) -> (f64, f64, f64, f64) {
        match self {
            Shape::Disc { center, radius } => (
                center.0 - radius,
                center.1 - radius,
                center.0 + radius,
                center.1 + radius,
            ),
            Shape::Polygon { points } => points.iter().fold(
                (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY),
                |(a, b, c, d), &(x, y)| (a.min(x), b.min(y), c.max(x), d.max(y)),
            ),
        }
    }
}

/// Even-odd rule.
fn point_in_polygon(points: &[(f64, f64)], x: f64, y: f64) -> bool {
    let mut inside = false;
    let n = points.len();
    for i in 0..n {
        let (xi, yi) = points[i];
        let (xj, yj) = points[(i + n - 1) % n];
        if (yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi {
            inside = !inside;
        }
    }
    inside
}

fn polygon_edge_distance(points: &[(f64, f64)], x: f64, y: f64) -> f64 {
    let n = points.len();
    (0..n)
        .map(|i| segment_distance(points[i], points[(i + 1) % n], (x, y)))
        .fold(f64::INFINITY, f64::min)
}

fn segment_distance(a: (f64, f64), b: (f64, f64), p: (f64, f64)) -> f64 {
    let (abx, aby) = (b.0 - a.0, b.1 - a.1);
    let len2 = abx * abx + aby * aby;
    let t = if len2 > 0.0 {
        (((p.0 - a.0) * abx + (p.1 - a.1) * aby) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (cx, cy) = (a.0 + t * abx - p.0, a.1 + t * aby - p.1);
    (cx * cx + cy * cy).sqrt()
}

/// A planar pose: position (m) and heading (rad, counter-clockwise from +x). Files store it as
/// the tuple `(x, y, yaw)`, as they did before the type existed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(from = "(f64, f64, f64)", into = "(f64, f64, f64)")]
pub struct Pose2 {
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
}

impl Pose2 {
    pub const fn new(x: f64, y: f64, yaw: f64) -> Pose2 {
        Pose2 { x, y, yaw }
    }

    /// Planar distance to another pose, m (headings ignored).
    pub fn distance(&self, o: &Pose2) -> f64 {
        self.distance_to(o.x, o.y)
    }

    /// Planar distance to a point, m.
    pub fn distance_to(&self, x: f64, y: f64) -> f64 {
        ((self.x - x).powi(2) + (self.y - y).powi(2)).sqrt()
    }
}

impl From<(f64, f64, f64)> for Pose2 {
    fn from((x, y, yaw): (f64, f64, f64)) -> Pose2 {
        Pose2 { x, y, yaw }
    }
}

impl From<Pose2> for (f64, f64, f64) {
    fn from(p: Pose2) -> (f64, f64, f64) {
        (p.x, p.y, p.yaw)
    }
}

/// Wrap an angle into [-pi, pi).
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let r = (a + std::f64::consts::PI).rem_euclid(two_pi) - std::f64::consts::PI;
    if r >= std::f64::consts::PI { r - two_pi } else { r }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disc_and_polygon() {
        let d = Shape::Disc {
            center: (1.0, 1.0),
            radius: 1.0,
        };
        assert!(d.contains(2.0, 1.0));
        assert!(!d.contains(2.01, 1.0));
        assert!(d.overlaps_disc(2.5, 1.0, 0.5));
        let sq = Shape::Polygon {
            points: vec![(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)],
        };
        assert!(sq.contains(1.0, 1.0));
        assert!(!sq.contains(3.0, 1.0));
        assert!(sq.overlaps_disc(2.4, 1.0, 0.5));
        assert!(!sq.overlaps_disc(2.6, 1.0, 0.5));
        assert_eq!(sq.bounds(), (0.0, 0.0, 2.0, 2.0));
    }

    #[test]
    fn pose_is_stored_as_a_tuple() {
        let p = Pose2::new(1.0, -2.5, 0.25);
        let text = ron::to_string(&p).unwrap();
        assert_eq!(text, "(1.0,-2.5,0.25)");
        assert_eq!(ron::from_str::<Pose2>(&text).unwrap(), p);
        assert_eq!(Pose2::new(0.0, 0.0, 1.0).distance(&Pose2::new(3.0, 4.0, -1.0)), 5.0);
    }

    #[test]
    fn wrap() {
        assert!((wrap_angle(3.0 * std::f64::consts::PI) + std::f64::consts::PI).abs() < 1e-12);
        assert_eq!(wrap_angle(0.5), 0.5);
        assert!((wrap_angle(-4.0) - (-4.0 + std::f64::consts::TAU)).abs() < 1e-12);
    }
}
