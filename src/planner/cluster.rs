//! Single-linkage clustering of particle end states (ALGORITHM.md §2.5): connected components
//! of the graph whose edges join states closer than `eps` under the planner's weighted
//! (x, y, yaw) distance. What separates "climbed the rock" from "slid off it".

use super::index::{Target, distance};
use crate::geom::Pose2;

/// Cluster `points` (x, y, yaw); returns the clusters as lists of indices, each sorted, in
/// order of their smallest index. Clusters smaller than `min_size` are dropped.
pub fn single_linkage(points: &[Pose2], eps: f64, w_yaw: f64, min_size: usize) -> Vec<Vec<usize>> {
    let n = points.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for i in 0..n {
        let t = Target {
            x: points[i].x,
            y: points[i].y,
            yaw: Some(points[i].yaw),
        };
        for (j, pj) in points.iter().enumerate().skip(i + 1) {
            if distance(*pj, &t, w_yaw) < eps {
                let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                if a != b {
                    parent[a.max(b)] = a.min(b);
                }
            }
        }
    }
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut slot = vec![usize::MAX; n];
    for i in 0..n {
        let r = find(&mut parent, i);
        if slot[r] == usize::MAX {
            slot[r] = groups.len();
            groups.push(Vec::new());
        }
        groups[slot[r]].push(i);
    }
    groups.retain(|g| g.len() >= min_size);
    groups
}

/// Weighted mean of poses with a circular mean of the heading.
pub fn mean_pose(points: &[Pose2], weights: &[f64]) -> Pose2 {
    if let ([p], [wt]) = (points, weights)
        && *wt > 0.0
    {
        // One pose is its own mean (RRT's single particle, a lone survivor): no trigonometry.
        return Pose2::new(p.x, p.y, principal_angle(p.yaw));
    }
    let (mut x, mut y, mut s, mut c, mut w) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (p, &wt) in points.iter().zip(weights) {
        x += wt * p.x;
        y += wt * p.y;
        s += wt * p.yaw.sin();
        c += wt * p.yaw.cos();
        w += wt;
    }
    if w <= 0.0 {
        return Pose2::new(f64::NAN, f64::NAN, f64::NAN);
    }
    Pose2::new(x / w, y / w, s.atan2(c))
}

/// The angle in [-pi, pi], as the circular mean's atan2 would give it.
#[inline]
fn principal_angle(a: f64) -> f64 {
    if a.abs() <= std::f64::consts::PI {
        a
    } else {
        crate::geom::wrap_angle(a)
    }
}

/// Weighted covariance of (x, y, yaw) about `mean` (heading deviations wrapped).
pub fn covariance(points: &[Pose2], weights: &[f64], mean: Pose2) -> [[f64; 3]; 3] {
    let mut m = [[0.0; 3]; 3];
    let w: f64 = weights.iter().sum();
    if w <= 0.0 {
        return m;
    }
    for (p, &wt) in points.iter().zip(weights) {
        let d = [p.x - mean.x, p.y - mean.y, crate::geom::wrap_angle(p.yaw - mean.yaw)];
        for (i, row) in m.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v += wt * d[i] * d[j];
            }
        }
    }
    for row in m.iter_mut() {
        for v in row.iter_mut() {
            *v /= w;
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn blob(rng: &mut impl rand::Rng, c: (f64, f64), n: usize) -> Vec<Pose2> {
        (0..n)
            .map(|_| {
                Pose2::new(
                    c.0 + rng.random_range(-0.1..0.1),
                    c.1 + rng.random_range(-0.1..0.1),
                    rng.random_range(-0.05..0.05),
                )
            })
            .collect()
    }

    #[test]
    fn two_separated_blobs_make_two_clusters() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
        let mut pts = blob(&mut rng, (0.0, 0.0), 16);
        pts.extend(blob(&mut rng, (2.0, 0.5), 16));
        let c = single_linkage(&pts, 0.285, 0.5, 2);
        assert_eq!(c.len(), 2);
        assert_eq!(c[0], (0..16).collect::<Vec<_>>());
        assert_eq!(c[1], (16..32).collect::<Vec<_>>());
    }

    #[test]
    fn one_blob_makes_one_cluster_and_stragglers_drop() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(2);
        let mut pts = blob(&mut rng, (1.0, 1.0), 31);
        pts.push(Pose2::new(5.0, 5.0, 0.0));
        let c = single_linkage(&pts, 0.285, 0.5, 2);
        assert_eq!(c.len(), 1);
        assert_eq!(c[0].len(), 31);
        // Heading alone separates states too.
        let turned: Vec<Pose2> = [(0.0, 0.0, 0.0), (0.0, 0.0, 0.02), (0.0, 0.0, 2.0), (0.0, 0.0, 2.01)]
            .map(Pose2::from)
            .to_vec();
        assert_eq!(single_linkage(&turned, 0.285, 0.5, 1).len(), 2);
    }

    #[test]
    fn circular_mean_and_covariance() {
        let pts = [Pose2::new(0.0, 0.0, 3.1), Pose2::new(2.0, 0.0, -3.1)];
        let m = mean_pose(&pts, &[1.0, 1.0]);
        assert!((m.x - 1.0).abs() < 1e-12 && (m.yaw.abs() - std::f64::consts::PI).abs() < 1e-9);
        let c = covariance(&pts, &[1.0, 1.0], m);
        assert!((c[0][0] - 1.0).abs() < 1e-12 && c[1][1].abs() < 1e-12);
        assert!(c[2][2] < 0.01, "wrapped heading spread {}", c[2][2]);
    }
}
