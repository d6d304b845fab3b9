//! Nearest-node lookup over node means with the weighted heading term of ALGORITHM.md §2:
//! `d = |mean_xy - t_xy| + w_yaw * |wrap(mean_yaw - t_yaw)|`.
//!
//! Two k-d trees (kiddo): one over (x, y) for targets without heading, one over
//! (x, y, w cos yaw, w sin yaw) for targets with one. In the second, the Euclidean distance `e`
//! never exceeds `d` (the chord `2 w sin(|dyaw| / 2)` is at most the arc `w |dyaw|`, and
//! `sqrt(a^2 + b^2) <= a + b`), so every node with `d <= B` lies within `B` of the target there:
//! a radius query with `B` = the k-th best `d` among the k nearest in `e`, re-ranked by the
//! exact `d`, is exact. Without heading, `d` is the planar distance itself.

use crate::geom::wrap_angle;
use kiddo::{Eytzinger, KdTree, SquaredEuclidean, VecOfArrays};

/// Bucket size measured on `six_discs` tree growth (64 beat 8, 16, 32, 128 and 256 there).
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
pub fn distance(mean: (f64, f64, f64), t: &Target, w_yaw: f64) -> f64 {
    let dxy = ((mean.0 - t.x).powi(2) + (mean.1 - t.y).powi(2)).sqrt();
    match t.yaw {
        Some(yaw) if w_yaw > 0.0 => dxy + w_yaw * heading_gap(mean.2, yaw),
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

/// Node means indexed for nearest queries; items are node ids (insertion order).
pub struct NodeIndex {
    tree: Tree<2>,
    tree4: Tree<4>,
    /// Nodes the k-d tree cannot take (more than a bucket of equal coordinates), scanned
    /// linearly; stays tiny in practice.
    overflow: Vec<u32>,
    overflow4: Vec<u32>,
    means: Vec<(f64, f64, f64)>,
    w_yaw: f64,
}

impl NodeIndex {
    pub fn new(w_yaw: f64) -> NodeIndex {
        NodeIndex {
            tree: Tree::default(),
            tree4: Tree::default(),
            overflow4: Vec::new(),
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
    pub fn add(&mut self, mean: (f64, f64, f64)) -> u32 {
        let id = self.means.len() as u32;
        if self.tree.add(&[mean.0, mean.1], id).is_err() {
            self.overflow.push(id);
        }
        if self.tree4.add(&self.embed(mean.0, mean.1, mean.2), id).is_err() {
            self.overflow4.push(id);
        }
        self.means.push(mean);
        id
    }

    pub fn mean(&self, id: u32) -> (f64, f64, f64) {
        self.means[id as usize]
    }

    fn exact(&self, id: u32, t: &Target) -> f64 {
        distance(self.means[id as usize], t, self.w_yaw)
    }

    /// The node nearest to `t` under the weighted distance (ties: lower id).
    pub fn nearest(&self, t: &Target) -> Option<(u32, f64)> {
        self.k_nearest(t, 1).into_iter().next()
    }

    fn embed(&self, x: f64, y: f64, yaw: f64) -> [f64; 4] {
        [x, y, self.w_yaw * yaw.cos(), self.w_yaw * yaw.sin()]
    }

    /// The `k` nearest nodes to `t` under the weighted distance, nearest first (ties: lower id).
    pub fn k_nearest(&self, t: &Target, k: usize) -> Vec<(u32, f64)> {
        if self.means.is_empty() || k == 0 {
            return Vec::new();
        }
        let k = k.min(self.means.len());
        let mut cands: Vec<(u32, f64)> = match t.yaw {
            Some(yaw) if self.w_yaw > 0.0 => {
                let p = self.embed(t.x, t.y, yaw);
                let mut seeds = self.nearest_in(&self.tree4, &p, k, &self.overflow4, t);
                seeds.sort_by(|a, b| a.1.total_cmp(&b.1));
                let bound = seeds[k - 1].1;
                self.tree4
                    .query(&p)
                    .within::<SquaredEuclidean<f64>>(bound * bound * (1.0 + 1e-12) + 1e-18)
                    .unsorted()
                    .execute()
                    .into_iter()
                    .map(|r| r.item)
                    .chain(self.overflow4.iter().copied())
                    .map(|i| (i, self.exact(i, t)))
                    .collect()
            }
            _ => self.nearest_in(&self.tree, &[t.x, t.y], k, &self.overflow, t),
        };
        cands.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        cands.truncate(k);
        cands
    }

    /// The k nearest in one tree's own metric, plus the overflow, with exact distances.
    fn nearest_in<const K: usize>(
        &self,
        tree: &Tree<K>,
        p: &[f64; K],
        k: usize,
        overflow: &[u32],
        t: &Target,
    ) -> Vec<(u32, f64)> {
        let mut out: Vec<(u32, f64)> = Vec::with_capacity(k + overflow.len());
        if tree.size() > 0 && k == 1 {
            let r = tree.query(p).nearest_one::<SquaredEuclidean<f64>>().execute();
            out.push((r.item, self.exact(r.item, t)));
        } else if tree.size() > 0 {
            let kt = NonZero::new(k.min(tree.size())).expect("k > 0");
            let res = tree.query(p).nearest_n::<SquaredEuclidean<f64>>(kt).execute();
            out.extend(res.into_iter().map(|r| (r.item, self.exact(r.item, t))));
        }
        out.extend(overflow.iter().map(|&i| (i, self.exact(i, t))));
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
            idx.add((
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
        all.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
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
            idx.add((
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
    fn many_equal_points_still_index() {
        let mut idx = NodeIndex::new(0.5);
        for i in 0..200 {
            idx.add((1.0, 1.0, i as f64 * 0.01));
        }
        idx.add((5.0, 5.0, 0.0));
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
        idx.add((0.0, 0.0, 0.0));
        idx.add((0.3, 0.0, 3.0));
        let t = Target {
            x: 0.3,
            y: 0.0,
            yaw: Some(0.0),
        };
        assert_eq!(idx.nearest(&t).unwrap().0, 0);
        assert_eq!(idx.nearest(&Target { yaw: None, ..t }).unwrap().0, 1);
    }
}
