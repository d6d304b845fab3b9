//! Nearest-node lookup over node means with the weighted heading term of ALGORITHM.md §2:
//! `d = |mean_xy - t_xy| + w_yaw * |wrap(mean_yaw - t_yaw)|`.
//!
//! Two k-d trees (kiddo): one over (x, y) for targets without heading, one over
//! (x, y, w yaw) with the heading in [-pi, pi) for targets with one. There the Euclidean
//! distance `e` never exceeds `d` (`sqrt(a^2 + b^2) <= a + b`) once the heading gap is measured
//! the short way round; that is the plain coordinate difference either to the target or to its
//! image a full turn away on the other side of the seam. So the nearest node in `e` gives a
//! bound `B` (the k-th best exact `d` among the k nearest in `e`), and radius-`B` queries about
//! the target, and about its image when the seam is within `B`, collect every node that could
//! beat it. Without heading, `d` is the planar distance itself.

use crate::geom::{Pose2, wrap_angle};
use kiddo::{Eytzinger, KdTree, SquaredEuclidean, VecOfArrays};
use std::f64::consts::TAU;

/// Bucket size measured on `six_discs` (64 beat 8, 16, 32, 128 and 256 on tree growth, and 16,
/// 32 and 128 on time to first solution).
type Tree<const K: usize> = KdTree<f64, u32, Eytzinger, VecOfArrays<f64, u32, K, BUCKET>, K, BUCKET>;
const BUCKET: usize = 64;
use std::num::NonZero;

/// A target for nearest-node lookup: position, and heading when it matters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    pub x: f64,
    pub y: f64,
    pub yaw: Option<f64>,
}

/// The distance of ALGORITHM.md §2 between a node mean and a target.
#[inline]
pub fn distance(mean: Pose2, t: &Target, w_yaw: f64) -> f64 {
    let dxy = mean.distance_to(t.x, t.y);
    match t.yaw {
        Some(yaw) if w_yaw > 0.0 => dxy + w_yaw * heading_gap(mean.yaw, yaw),
        _ => dxy,
    }
}

/// |wrap(a - b)|: branches for the usual case of two angles within [-pi, pi] (the lookup's
/// hot path), the general wrap otherwise.
#[inline]
fn heading_gap(a: f64, b: f64) -> f64 {
    let pi = std::f64::consts::PI;
    let d = (a - b).abs();
    if d <= pi {
        d
    } else if d <= 3.0 * pi {
        (d - 2.0 * pi).abs()
    } else {
        wrap_angle(a - b).abs()
    }
}

/// A target with a heading in the heading tree's coordinates.
struct HeadingQuery {
    point: [f64; 3],
    /// The same target a full turn away, across the seam at +-pi.
    image: [f64; 3],
    /// Embedded distance from the target to the seam.
    seam: f64,
}

impl HeadingQuery {
    /// The points to search about for nodes within exact distance `bound`: the target, and its
    /// image when the seam lies within `bound` (a node across the seam is nearer the image).
    fn points_within(&self, bound: f64) -> impl Iterator<Item = [f64; 3]> {
        let image = (self.seam <= bound * (1.0 + 1e-9) + 1e-12).then_some(self.image);
        std::iter::once(self.point).chain(image)
    }
}

/// The squared embedded radius that holds every node within exact distance `bound`, with a
/// margin for rounding (the embedded distance is computed, not exact).
#[inline]
fn radius_squared(bound: f64) -> f64 {
    let r = bound * (1.0 + 1e-9) + 1e-12;
    r * r
}

/// The best (id, distance) offered so far: smaller distance, then lower id.
struct Best(Option<(u32, f64)>);

impl Best {
    #[inline]
    fn offer(&mut self, id: u32, d: f64) {
        if self.0.is_none_or(|(bi, bd)| d < bd || (d == bd && id < bi)) {
            self.0 = Some((id, d));
        }
    }
}

/// Sort candidates by distance (ties: lower id) and keep the first of each node (a node can
/// turn up twice: about the target and about its image).
fn dedup_sorted(c: &mut Vec<(u32, f64)>) {
    c.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    c.dedup_by_key(|x| x.0);
}

/// Node means indexed for nearest queries; items are node ids (insertion order).
pub struct NodeIndex {
    tree: Tree<2>,
    /// (x, y, w yaw), the heading wrapped into [-pi, pi).
    tree3: Tree<3>,
    /// Nodes the k-d tree cannot take (more than a bucket of equal coordinates), scanned
    /// linearly; stays tiny in practice.
    overflow: Vec<u32>,
    overflow3: Vec<u32>,
    means: Vec<Pose2>,
    w_yaw: f64,
}

impl NodeIndex {
    pub fn new(w_yaw: f64) -> NodeIndex {
        NodeIndex {
            tree: Tree::default(),
            tree3: Tree::default(),
            overflow3: Vec::new(),
            overflow: Vec::new(),
            means: Vec::new(),
            w_yaw,
        }
    }

    pub fn len(&self) -> usize {
        self.means.len()
    }

    pub fn is_empty(&self) -> bool {
        self.means.is_empty()
    }

    /// Add a node mean; returns its id.
    pub fn add(&mut self, mean: Pose2) -> u32 {
        let id = self.means.len() as u32;
        if self.tree.add(&[mean.x, mean.y], id).is_err() {
            self.overflow.push(id);
        }
        if self
            .tree3
            .add(&[mean.x, mean.y, self.w_yaw * wrap_angle(mean.yaw)], id)
            .is_err()
        {
            self.overflow3.push(id);
        }
        self.means.push(mean);
        id
    }

    pub fn mean(&self, id: u32) -> Pose2 {
        self.means[id as usize]
    }

    fn exact(&self, id: u32, t: &Target) -> f64 {
        distance(self.means[id as usize], t, self.w_yaw)
    }

    /// The node nearest to `t` under the weighted distance (ties: lower id). The planner's
    /// hot path: no sorting and no result vectors.
    pub fn nearest(&self, t: &Target) -> Option<(u32, f64)> {
        let mut best = Best(None);
        match t.yaw {
            Some(yaw) if self.w_yaw > 0.0 => {
                let q = self.heading_query(t, yaw);
                self.overflow3.iter().for_each(|&i| best.offer(i, self.exact(i, t)));
                if self.tree3.size() > 0 {
                    let r = self
                        .tree3
                        .query(&q.point)
                        .nearest_one::<SquaredEuclidean<f64>>()
                        .execute();
                    best.offer(r.item, self.exact(r.item, t));
                }
                let (_, bound) = best.0?;
                self.visit_within(t, &q, bound, |i| best.offer(i, self.exact(i, t)));
            }
            _ => {
                self.overflow.iter().for_each(|&i| best.offer(i, self.exact(i, t)));
                if self.tree.size() > 0 {
                    let r = self
                        .tree
                        .query(&[t.x, t.y])
                        .nearest_one::<SquaredEuclidean<f64>>()
                        .execute();
                    best.offer(r.item, self.exact(r.item, t));
                }
            }
        }
        best.0
    }

    fn heading_query(&self, t: &Target, yaw: f64) -> HeadingQuery {
        let q = wrap_angle(yaw);
        let image = if q >= 0.0 { q - TAU } else { q + TAU };
        HeadingQuery {
            point: [t.x, t.y, self.w_yaw * q],
            image: [t.x, t.y, self.w_yaw * image],
            seam: self.w_yaw * (std::f64::consts::PI - q.abs()),
        }
    }

    /// The `k` nearest nodes to `t` under the weighted distance, nearest first (ties: lower id).
    pub fn k_nearest(&self, t: &Target, k: usize) -> Vec<(u32, f64)> {
        if self.means.is_empty() || k == 0 {
            return Vec::new();
        }
        if k == 1 {
            return self.nearest(t).into_iter().collect();
        }
        let k = k.min(self.means.len());
        let mut cands: Vec<(u32, f64)> = match t.yaw {
            Some(yaw) if self.w_yaw > 0.0 => self.heading_candidates(t, yaw, k),
            _ => self.planar_candidates(t, k),
        };
        cands.truncate(k);
        cands
    }

    /// Candidates holding the `k` nearest under the weighted distance for a target with a
    /// heading: the k nearest in the heading tree give a bound `B` (the k-th best exact
    /// distance among them), and radius queries with `B` collect every node that could beat
    /// it (the embedded distance never exceeds the exact one).
    fn heading_candidates(&self, t: &Target, yaw: f64, k: usize) -> Vec<(u32, f64)> {
        let q = self.heading_query(t, yaw);
        let mut seeds: Vec<(u32, f64)> = self.overflow3.iter().map(|&i| (i, self.exact(i, t))).collect();
        let size = self.tree3.size();
        if size > 0 {
            let n = NonZero::new(k.min(size)).expect("k > 0");
            let res = self
                .tree3
                .query(&q.point)
                .nearest_n::<SquaredEuclidean<f64>>(n)
                .execute();
            seeds.extend(res.iter().map(|r| (r.item, self.exact(r.item, t))));
        }
        dedup_sorted(&mut seeds);
        let Some(&(_, bound)) = seeds.get(k - 1) else {
            // Fewer nodes than k: all of them.
            return seeds;
        };
        let mut all: Vec<(u32, f64)> = self.overflow3.iter().map(|&i| (i, self.exact(i, t))).collect();
        self.visit_within(t, &q, bound, |i| all.push((i, self.exact(i, t))));
        dedup_sorted(&mut all);
        all
    }

    /// Visit every node (in the trees) whose exact distance to `t` may be `bound` or less.
    /// When `bound` spans the whole heading range (the target far from the tree), the heading
    /// prunes nothing and one planar query does it; otherwise the heading tree is searched
    /// about the target and, when the seam is within reach, about its image.
    fn visit_within(&self, t: &Target, q: &HeadingQuery, bound: f64, mut visit: impl FnMut(u32)) {
        let r2 = radius_squared(bound);
        if bound >= self.w_yaw * std::f64::consts::PI {
            self.tree
                .query(&[t.x, t.y])
                .within::<SquaredEuclidean<f64>>(r2)
                .unsorted()
                .visit(|r| visit(r.item));
            self.overflow.iter().for_each(|&i| visit(i));
            return;
        }
        for p in q.points_within(bound) {
            self.tree3
                .query(&p)
                .within::<SquaredEuclidean<f64>>(r2)
                .unsorted()
                .visit(|r| visit(r.item));
        }
    }

    /// The k nearest in the planar tree, plus the overflow, with exact distances, sorted
    /// (without heading the planar distance is the exact one).
    fn planar_candidates(&self, t: &Target, k: usize) -> Vec<(u32, f64)> {
        let mut out: Vec<(u32, f64)> = self.overflow.iter().map(|&i| (i, self.exact(i, t))).collect();
        if let Some(n) = NonZero::new(k.min(self.tree.size())) {
            let res = self
                .tree
                .query(&[t.x, t.y])
                .nearest_n::<SquaredEuclidean<f64>>(n)
                .execute();
            out.extend(res.into_iter().map(|r| (r.item, self.exact(r.item, t))));
        }
        dedup_sorted(&mut out);
        out
    }

    /// A random index of `n` nodes over a square of side `extent`, and `queries` random targets
    /// (every other one with a heading): for benchmarks and tests.
    pub fn random(n: usize, extent: f64, queries: usize, seed: u64) -> (NodeIndex, Vec<Target>) {
        use rand::{RngExt, SeedableRng};
        let pi = std::f64::consts::PI;
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut idx = NodeIndex::new(0.5);
        for _ in 0..n {
            idx.add(Pose2::new(
                rng.random_range(0.0..extent),
                rng.random_range(0.0..extent),
                rng.random_range(-pi..pi),
            ));
        }
        let targets = (0..queries)
            .map(|k| Target {
                x: rng.random_range(-0.05 * extent..1.05 * extent),
                y: rng.random_range(-0.05 * extent..1.05 * extent),
                yaw: (k % 2 == 0).then(|| rng.random_range(-pi..pi)),
            })
            .collect();
        (idx, targets)
    }

    /// Reference answer by linear scan (tests and small trees).
    pub fn linear_k_nearest(&self, t: &Target, k: usize) -> Vec<(u32, f64)> {
        let mut all: Vec<(u32, f64)> = (0..self.means.len() as u32).map(|i| (i, self.exact(i, t))).collect();
        dedup_sorted(&mut all);
        all.truncate(k);
        all
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn matches_a_linear_scan_on_10k_random_nodes() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let mut idx = NodeIndex::new(0.5);
        for _ in 0..10_000 {
            idx.add(Pose2::new(
                rng.random_range(0.0..50.0),
                rng.random_range(0.0..50.0),
                rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
            ));
        }
        for q in 0..500 {
            let yaw = if q % 2 == 0 {
                Some(rng.random_range(-std::f64::consts::PI..std::f64::consts::PI))
            } else {
                None
            };
            let t = Target {
                x: rng.random_range(-5.0..55.0),
                y: rng.random_range(-5.0..55.0),
                yaw,
            };
            let k = 1 + q % 7;
            let fast = idx.k_nearest(&t, k);
            let slow = idx.linear_k_nearest(&t, k);
            assert_eq!(fast.len(), slow.len());
            for (a, b) in fast.iter().zip(&slow) {
                assert!((a.1 - b.1).abs() < 1e-12, "query {q}: {fast:?} vs {slow:?}");
            }
            assert_eq!(fast[0].0, slow[0].0, "query {q}");
        }
    }

    #[test]
    fn seam_and_far_targets_match_a_linear_scan() {
        let pi = std::f64::consts::PI;
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
        // Headings crowd the seam at +-pi, and some lie outside [-pi, pi) altogether.
        let mut idx = NodeIndex::new(0.5);
        for i in 0..3000 {
            let yaw = if i % 3 == 0 {
                rng.random_range(-4.0 * pi..4.0 * pi)
            } else {
                (pi - rng.random_range(0.0..0.3)) * if i % 2 == 0 { 1.0 } else { -1.0 }
            };
            idx.add(Pose2::new(
                rng.random_range(0.0..10.0),
                rng.random_range(0.0..10.0),
                yaw,
            ));
        }
        // A sparse tree, so that most targets are far from every node.
        let mut sparse = NodeIndex::new(0.5);
        for _ in 0..20 {
            sparse.add(Pose2::new(
                rng.random_range(0.0..10.0),
                rng.random_range(0.0..10.0),
                rng.random_range(-pi..pi),
            ));
        }
        for q in 0..2000 {
            let near_seam = (pi - rng.random_range(0.0..0.5)) * if q % 2 == 0 { 1.0 } else { -1.0 };
            let t = Target {
                x: rng.random_range(-3.0..13.0),
                y: rng.random_range(-3.0..13.0),
                yaw: Some(if q % 5 == 0 {
                    rng.random_range(-7.0..7.0)
                } else {
                    near_seam
                }),
            };
            for index in [&idx, &sparse] {
                let k = 1 + q % 5;
                let fast = index.k_nearest(&t, k);
                let slow = index.linear_k_nearest(&t, k);
                assert_eq!(fast.len(), slow.len(), "query {q}");
                for (a, b) in fast.iter().zip(&slow) {
                    assert!((a.1 - b.1).abs() < 1e-12, "query {q}: {fast:?} vs {slow:?}");
                }
                assert_eq!(index.nearest(&t).map(|r| r.0), slow.first().map(|r| r.0), "query {q}");
            }
        }
    }

    #[test]
    fn many_equal_points_still_index() {
        let mut idx = NodeIndex::new(0.5);
        for i in 0..200 {
            idx.add(Pose2::new(1.0, 1.0, i as f64 * 0.01));
        }
        idx.add(Pose2::new(5.0, 5.0, 0.0));
        let t = Target {
            x: 4.0,
            y: 4.0,
            yaw: Some(0.0),
        };
        assert_eq!(idx.nearest(&t).unwrap().0, 200);
        assert_eq!(idx.k_nearest(&t, 3), idx.linear_k_nearest(&t, 3));
        let t = Target {
            x: 1.0,
            y: 1.0,
            yaw: Some(1.0),
        };
        assert_eq!(idx.nearest(&t).unwrap().0, 100);
    }

    #[test]
    fn heading_gap_matches_the_wrap() {
        for k in -200..200 {
            let (a, b) = (k as f64 * 0.173, (k * 7 % 13) as f64 * 0.41 - 2.0);
            assert!((heading_gap(a, b) - wrap_angle(a - b).abs()).abs() < 1e-9, "{a} {b}");
        }
    }

    #[test]
    fn heading_term_changes_the_answer() {
        let mut idx = NodeIndex::new(0.5);
        idx.add(Pose2::new(0.0, 0.0, 0.0));
        idx.add(Pose2::new(0.3, 0.0, 3.0));
        let t = Target {
            x: 0.3,
            y: 0.0,
            yaw: Some(0.0),
        };
        assert_eq!(idx.nearest(&t).unwrap().0, 0);
        assert_eq!(idx.nearest(&Target { yaw: None, ..t }).unwrap().0, 1);
    }
}
