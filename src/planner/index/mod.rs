//! Nearest-node lookup over node means with the weighted heading term of ALGORITHM.md §2:
//! `d = |mean_xy - t_xy| + w_yaw * |wrap(mean_yaw - t_yaw)|`.
//!
//! One exact branch-and-bound pass under that metric, in a bucketed k-d tree over (x, y, yaw)
//! with the heading wrapped into [-pi, pi). Each split keeps the bounding boxes of its two
//! children's points, and the search prunes a child when the metric's own lower bound over its
//! box (the planar distance to the box plus `w_yaw` times the heading gap to the box's heading
//! interval, measured the short way round the circle) exceeds the best distance found. Targets
//! far from every node (inside an obstacle, say) cost about as much as near ones: the bound
//! prunes every cell the best candidate's ball misses. k-d tree crates (kiddo among them)
//! prune with a per-axis sum, which this metric (planar Euclidean plus an angle on a circle)
//! is not; the earlier kiddo-based index needed a nearest query in an embedding followed by
//! radius queries about the target and its image across the seam, 54-80 us per query for
//! targets inside obstacles at 300 k nodes.
//!
//! Insertion descends to a leaf and splits it at the median of its widest axis when it
//! overflows; when a leaf ends up deeper than twice the balanced depth plus a margin (nodes
//! inserted in order along an axis), the whole tree is rebuilt balanced, so the search stack
//! stays small and fixed.
//!
//! The layout is for the search, which waits on memory once the tree outgrows the caches (a
//! 150 k-node growth tree): the two children's boxes are stored in `f32`, rounded outward, so
//! they sit with the children's indices in one 64-byte line and both bounds are computed in the
//! same vector lanes; every leaf's entries sit in one arena, one load from the cell rather than
//! two. What only insertion needs (split axis and value, a leaf's room) lives apart, off the
//! search's lines. Splits are decided on the entries' exact `f64` coordinates, so the tree's
//! shape is what it was with `f64` boxes.

use crate::geom::{Pose2, wrap_angle};
use search::{Best, Query};
use std::cmp::Ordering;

mod build;
mod search;

/// Points per leaf: 16 ran the fewest instructions on six_discs seed 1 (callgrind, inside
/// `Planner::solve`: 8, 16, 24 and 32 gave 219.0, 216.5, 226.4 and 222.9 M). Re-checked with
/// the one-line cells (2026-12-20): 16 against 12 on seeds 2, 5 and 9 and a growth run of
/// seed 7, 16 ran fewer on each (a single growth run swings with the tree's shape).
const BUCKET: usize = 16;
/// A leaf's room in the arena: a leaf splits when it holds more than `BUCKET`.
const ROOM: u32 = BUCKET as u32 + 1;
/// The search's fixed stack: trees are rebuilt before they grow deeper than half of it (see
/// `max_depth`), and a deeper subtree between rebuilds is searched by a nested call.
const STACK: usize = 96;
const NO_CHILD: u32 = u32::MAX;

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

/// |wrap(a - b)|: the usual case of two headings less than three half-turns apart without the
/// wrap ([`heading_gap_near`]), the general wrap otherwise.
#[inline]
fn heading_gap(a: f64, b: f64) -> f64 {
    match heading_gap_near(a, b) {
        (gap, true) => gap,
        _ => wrap_angle(a - b).abs(),
    }
}

/// |wrap(a - b)| for two headings less than three half-turns apart (any two in [-pi, pi]):
/// d = |a - b| or |d - 2 pi|, a select rather than a branch (the search's leaf scan relies on
/// that); `false` further apart, where the general wrap is needed.
#[inline(always)]
fn heading_gap_near(a: f64, b: f64) -> (f64, bool) {
    let pi = std::f64::consts::PI;
    let d = (a - b).abs();
    let gap = if d <= pi { d } else { (d - 2.0 * pi).abs() };
    (gap, d <= 3.0 * pi)
}

/// A node in a leaf: its mean as given (the exact distance uses it as the linear scan does,
/// so both give the same bits) and its id.
#[derive(Clone, Copy, Debug)]
struct Entry {
    mean: Pose2,
    id: u32,
}

impl Entry {
    /// The arena's filler past a leaf's entries; never read as a node.
    const VACANT: Entry = Entry {
        mean: Pose2::new(0.0, 0.0, 0.0),
        id: u32::MAX,
    };

    /// (x, y, wrapped yaw): the coordinates the boxes and splits use. A heading already in
    /// [-pi, pi) is taken as it is (the wrap's remainder would move it by an ulp at most, which
    /// the search's bound already allows for, and it costs a division).
    #[inline]
    fn coord(&self, dim: usize) -> f64 {
        let pi = std::f64::consts::PI;
        match dim {
            0 => self.mean.x,
            1 => self.mean.y,
            _ if (-pi..pi).contains(&self.mean.yaw) => self.mean.yaw,
            _ => wrap_angle(self.mean.yaw),
        }
    }

    #[inline]
    fn coords(&self) -> [f64; 3] {
        [self.coord(0), self.coord(1), self.coord(2)]
    }
}

/// A box over (x, y, wrapped yaw) in `f32`, each bound rounded outward, so it holds every point
/// it was made from and a bound over it stays a lower bound (looser by an `f32` ulp, which
/// only prunes a little less).
#[derive(Clone, Copy, Debug)]
struct Aabb {
    lo: [f32; 3],
    hi: [f32; 3],
}

impl Aabb {
    /// The smallest `f32` box holding the exact extent `lo..=hi`: each bound rounded outward.
    #[inline]
    fn outward(lo: [f64; 3], hi: [f64; 3]) -> Aabb {
        let down = |v: f64| {
            let f = v as f32;
            if f as f64 > v { f.next_down() } else { f }
        };
        let up = |v: f64| {
            let f = v as f32;
            if (f as f64) < v { f.next_up() } else { f }
        };
        Aabb {
            lo: lo.map(down),
            hi: hi.map(up),
        }
    }
}

/// The exact extent of a set of entries over (x, y, wrapped yaw): (lo, hi).
fn extent(entries: &[Entry]) -> ([f64; 3], [f64; 3]) {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for e in entries {
        for (d, v) in e.coords().into_iter().enumerate() {
            lo[d] = lo[d].min(v);
            hi[d] = hi[d].max(v);
        }
    }
    (lo, hi)
}

/// What the search reads of a cell, one cache line: a split's children and their two boxes,
/// axis by axis with the children side by side (`lo[axis][child]`, so the search bounds both
/// children in the same vector lanes), or a leaf's place in the arena (`child[0] == NO_CHILD`).
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Cell {
    lo: [[f32; 2]; 3],
    hi: [[f32; 2]; 3],
    child: [u32; 2],
    /// A leaf's first entry in the arena.
    start: u32,
    /// The points below this cell: a leaf's entries from `start`, a split's in both children
    /// (the scapegoat rule's counts, kept on the line insertion writes anyway).
    count: u32,
}

impl Cell {
    fn leaf(start: u32, count: u32) -> Cell {
        Cell {
            lo: [[f32::INFINITY; 2]; 3],
            hi: [[f32::NEG_INFINITY; 2]; 3],
            child: [NO_CHILD; 2],
            start,
            count,
        }
    }

    #[inline]
    fn is_leaf(&self) -> bool {
        self.child[0] == NO_CHILD
    }

    fn set_boxes(&mut self, boxes: [Aabb; 2]) {
        for (side, b) in boxes.iter().enumerate() {
            for d in 0..3 {
                self.lo[d][side] = b.lo[d];
                self.hi[d][side] = b.hi[d];
            }
        }
    }

    /// Grow child `side`'s box over `p` (a point's box).
    #[inline]
    fn extend(&mut self, side: usize, p: &Aabb) {
        // Plain compares (one `minss` each) rather than `f32::min`'s NaN handling: a box's
        // bounds are never NaN, and the insertion path runs this on every level.
        for d in 0..3 {
            let (lo, hi) = (&mut self.lo[d][side], &mut self.hi[d][side]);
            if p.lo[d] < *lo {
                *lo = p.lo[d];
            }
            if p.hi[d] > *hi {
                *hi = p.hi[d];
            }
        }
    }
}

/// What only insertion reads of a cell (16 bytes, four to a line): a split's axis and value
/// (below to `child[0]`), and a leaf's room in the arena.
#[derive(Clone, Copy, Debug)]
struct Meta {
    value: f64,
    room: u32,
    dim: u8,
}

impl Meta {
    fn leaf(room: u32) -> Meta {
        Meta {
            value: 0.0,
            room,
            dim: 0,
        }
    }
}

/// Node means indexed for nearest queries; items are node ids (insertion order).
pub struct NodeIndex {
    cells: Vec<Cell>,
    meta: Vec<Meta>,
    /// Every leaf's entries, each leaf a run of `Meta::room` slots from its `Cell::start`.
    arena: Vec<Entry>,
    means: Vec<Pose2>,
    w_yaw: f64,
    /// The cells an insertion passed (reused, so adding allocates only when the tree grows).
    path: Vec<u32>,
    /// Cells left behind by subtree rebuilds; past half the cells the tree is rebuilt whole.
    garbage: usize,
}

impl NodeIndex {
    pub fn new(w_yaw: f64) -> NodeIndex {
        NodeIndex {
            cells: vec![Cell::leaf(0, 0)],
            meta: vec![Meta::leaf(ROOM)],
            arena: vec![Entry::VACANT; ROOM as usize],
            means: Vec::new(),
            w_yaw,
            path: Vec::new(),
            garbage: 0,
        }
    }

    pub fn len(&self) -> usize {
        self.means.len()
    }

    pub fn is_empty(&self) -> bool {
        self.means.is_empty()
    }

    pub fn mean(&self, id: u32) -> Pose2 {
        self.means[id as usize]
    }

    /// The deepest a leaf may sit before the tree is rebuilt: twice the depth of a balanced
    /// tree of `n` points plus a margin, well inside the search stack.
    fn max_depth(n: usize) -> usize {
        let leaves = n / BUCKET + 1;
        (2 * (usize::BITS - leaves.leading_zeros()) as usize + 8).min(STACK / 2)
    }

    /// Add a node mean; returns its id.
    pub fn add(&mut self, mean: Pose2) -> u32 {
        let id = self.means.len() as u32;
        self.means.push(mean);
        let e = Entry { mean, id };
        let p = e.coords();
        let pb = Aabb::outward(p, p);
        self.path.clear();
        let mut c = 0usize;
        loop {
            self.path.push(c as u32);
            let cell = &mut self.cells[c];
            if cell.is_leaf() {
                break;
            }
            cell.count += 1;
            let m = &self.meta[c];
            // Below the value to the left, anything else (a NaN too) to the right.
            let side = usize::from(p[m.dim as usize].partial_cmp(&m.value) != Some(Ordering::Less));
            cell.extend(side, &pb);
            c = cell.child[side] as usize;
        }
        self.push_entry(c, e);
        if self.cells[c].count > BUCKET as u32 {
            self.split(c);
        }
        if self.path.len() > Self::max_depth(self.means.len()) {
            self.rebalance();
        }
        id
    }

    /// A leaf's entries.
    fn entries(&self, c: usize) -> &[Entry] {
        let cell = &self.cells[c];
        &self.arena[cell.start as usize..(cell.start + cell.count) as usize]
    }

    /// The node nearest to `t` under the weighted distance (ties: lower id). The planner's
    /// hot path: one pass, no sorting and no allocation.
    pub fn nearest(&self, t: &Target) -> Option<(u32, f64)> {
        if self.means.is_empty() {
            return None;
        }
        let mut best = Best::new(1);
        self.search(0, &Query::new(t, self.w_yaw), &mut best);
        best.one()
    }

    /// The `k` nearest nodes to `t` under the weighted distance, nearest first (ties: lower id).
    pub fn k_nearest(&self, t: &Target, k: usize) -> Vec<(u32, f64)> {
        if self.means.is_empty() || k == 0 {
            return Vec::new();
        }
        if k == 1 {
            return self.nearest(t).into_iter().collect();
        }
        let mut best = Best::new(k.min(self.means.len()));
        self.search(0, &Query::new(t, self.w_yaw), &mut best);
        best.into_items()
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
        let mut all: Vec<(u32, f64)> = (0..self.means.len() as u32)
            .map(|i| (i, distance(self.means[i as usize], t, self.w_yaw)))
            .collect();
        all.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        all.truncate(k);
        all
    }
}

#[cfg(test)]
mod tests;
