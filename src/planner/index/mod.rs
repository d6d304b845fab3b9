//! Nearest-node lookup over node means with the weighted heading term of ALGORITHM.md §2:
//! `d = |mean_xy - t_xy| + w_yaw * |wrap(mean_yaw - t_yaw)|`.
//!
//! One exact branch-and-bound pass under that metric, in a bucketed k-d tree over (x, y, yaw)
//! with the heading wrapped into [-pi, pi). Each cell keeps the bounding box of its points, and
//! the search prunes a cell when the metric's own lower bound over the box (the planar distance
//! to the box plus `w_yaw` times the heading gap to the box's heading interval, measured the
//! short way round the circle) exceeds the best distance found. Targets far from every node
//! (inside an obstacle, say) cost about as much as near ones: the bound prunes every cell the
//! best candidate's ball misses. k-d tree crates (kiddo among them) prune with a per-axis sum,
//! which this metric (planar Euclidean plus an angle on a circle) is not; the earlier
//! kiddo-based index needed a nearest query in an embedding followed by radius queries about
//! the target and its image across the seam, 54-80 us per query for targets inside obstacles
//! at 300 k nodes.
//!
//! Insertion descends to a leaf and splits it at the median of its widest axis when it
//! overflows; when a leaf ends up deeper than twice the balanced depth plus a margin (nodes
//! inserted in order along an axis), the whole tree is rebuilt balanced, so the search stack
//! stays small and fixed.

use crate::geom::{Pose2, wrap_angle};
use search::{Best, Query};

mod search;

/// Points per leaf: 16 ran the fewest instructions on six_discs seed 1 (callgrind, inside
/// `Planner::solve`: 8, 16, 24 and 32 gave 219.0, 216.5, 226.4 and 222.9 M).
const BUCKET: usize = 16;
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

/// Move the entries that satisfy `keep` to the front (in no particular order); returns how many.
fn partition(entries: &mut [Entry], keep: impl Fn(&Entry) -> bool) -> usize {
    let mut k = 0;
    for i in 0..entries.len() {
        if keep(&entries[i]) {
            entries.swap(k, i);
            k += 1;
        }
    }
    k
}

/// A node in a leaf: its mean as given (the exact distance uses it as the linear scan does,
/// so both give the same bits) and its id.
#[derive(Clone, Copy, Debug)]
struct Entry {
    mean: Pose2,
    id: u32,
}

impl Entry {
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
}

/// A cell of the tree: its points' bounding box over (x, y, wrapped yaw) and either two
/// children (split at `value` on `dim`: below to the left) or a leaf.
#[derive(Clone, Debug)]
struct Cell {
    lo: [f64; 3],
    hi: [f64; 3],
    dim: u8,
    value: f64,
    left: u32,
    right: u32,
    /// Index into `leaves` when this cell is a leaf.
    leaf: u32,
    /// Points below this cell.
    count: u32,
}

impl Cell {
    fn leaf(leaf: u32) -> Cell {
        Cell {
            lo: [f64::INFINITY; 3],
            hi: [f64::NEG_INFINITY; 3],
            dim: 0,
            value: 0.0,
            left: NO_CHILD,
            right: NO_CHILD,
            leaf,
            count: 0,
        }
    }

    fn is_leaf(&self) -> bool {
        self.left == NO_CHILD
    }

    /// Turn this cell into a split on `dim` at `value` (below to `left`), keeping its box.
    fn become_split(&mut self, dim: usize, value: f64, left: u32, right: u32) {
        self.dim = dim as u8;
        self.value = value;
        self.left = left;
        self.right = right;
        self.leaf = NO_CHILD;
    }

    #[inline]
    fn extend(&mut self, p: [f64; 3]) {
        for (d, v) in p.into_iter().enumerate() {
            self.lo[d] = self.lo[d].min(v);
            self.hi[d] = self.hi[d].max(v);
        }
        self.count += 1;
    }
}

/// Node means indexed for nearest queries; items are node ids (insertion order).
pub struct NodeIndex {
    cells: Vec<Cell>,
    leaves: Vec<Vec<Entry>>,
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
            cells: vec![Cell::leaf(0)],
            leaves: vec![Vec::with_capacity(BUCKET + 1)],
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
        let p = [e.coord(0), e.coord(1), e.coord(2)];
        self.path.clear();
        let mut c = 0usize;
        loop {
            self.path.push(c as u32);
            let cell = &mut self.cells[c];
            cell.extend(p);
            if cell.is_leaf() {
                break;
            }
            c = if p[cell.dim as usize] < cell.value {
                cell.left
            } else {
                cell.right
            } as usize;
        }
        let leaf = self.cells[c].leaf as usize;
        self.leaves[leaf].push(e);
        if self.leaves[leaf].len() > BUCKET {
            self.split(c);
        }
        if self.path.len() > Self::max_depth(self.means.len()) {
            self.rebalance();
        }
        id
    }

    /// After an insertion that went too deep: rebuild the subtree of the highest cell on the
    /// path whose child on the path holds more than 70 % of its points (a scapegoat; without
    /// one, the depth is within log base 1/0.7 of the size). Subtree rebuilds cost O(log^2 n)
    /// per insertion amortised; the cells they leave behind are reclaimed by a whole rebuild
    /// once they are half of all cells.
    fn rebalance(&mut self) {
        let scapegoat = self.path.windows(2).find(|w| {
            let (parent, child) = (&self.cells[w[0] as usize], &self.cells[w[1] as usize]);
            10 * child.count as u64 > 7 * parent.count as u64
        });
        let Some(&[at, _]) = scapegoat else { return };
        if self.garbage > self.cells.len() / 2 {
            self.rebuild(0);
        } else {
            self.rebuild(at);
        }
    }

    /// Rebuild the subtree of cell `at` balanced (median splits all the way down), in place.
    fn rebuild(&mut self, at: u32) {
        let mut entries = Vec::with_capacity(self.cells[at as usize].count as usize);
        let mut stack = vec![at];
        let mut freed = 0;
        while let Some(c) = stack.pop() {
            freed += 1;
            let cell = &self.cells[c as usize];
            if cell.is_leaf() {
                let leaf = cell.leaf as usize;
                entries.append(&mut std::mem::take(&mut self.leaves[leaf]));
            } else {
                stack.extend([cell.left, cell.right]);
            }
        }
        if at == 0 {
            self.cells.clear();
            self.leaves.clear();
            self.garbage = 0;
            self.build(&mut entries);
        } else {
            let root = self.build(&mut entries) as usize;
            self.cells[at as usize] = self.cells[root].clone();
            // The subtree's old cells but the slot reused, and the new root's first copy.
            self.garbage += freed;
        }
    }

    /// The axis to split a set of entries on: the widest, the heading scaled by `w_yaw` (a
    /// heading gap counts that much against a metre); `None` when every entry sits at one point.
    fn widest(&self, lo: &[f64; 3], hi: &[f64; 3]) -> Option<usize> {
        let spread = [hi[0] - lo[0], hi[1] - lo[1], self.w_yaw * (hi[2] - lo[2])];
        let (dim, s) = (0..3)
            .map(|d| (d, spread[d]))
            .fold((0, -1.0), |a, b| if b.1 > a.1 { b } else { a });
        (s > 0.0).then_some(dim)
    }

    /// Reorder `entries` about a split index near the middle on `dim`, with every entry before
    /// it strictly below the entry at it and none after it below (so "below the value: left"
    /// holds both ways); none when all share one value. A selection, not a sort: O(n) per
    /// split, which keeps the subtree rebuilds at O(n log n).
    fn split_point(entries: &mut [Entry], dim: usize) -> Option<usize> {
        let n = entries.len();
        if n < 2 {
            return None;
        }
        let mid = n / 2;
        entries.select_nth_unstable_by(mid, |a, b| a.coord(dim).total_cmp(&b.coord(dim)));
        let v = entries[mid].coord(dim);
        // Left of `mid` all are at most `v`, right of it at least `v`: gather the ties next to
        // `mid` on both sides and cut at whichever end of the run of ties is nearer the middle.
        let below = partition(&mut entries[..mid], |e| e.coord(dim) < v);
        let ties_right = partition(&mut entries[mid + 1..], |e| e.coord(dim) == v);
        let above = mid + 1 + ties_right;
        let cut = match (below > 0, above < n) {
            (true, true) if mid - below <= above - mid => below,
            (true, false) => below,
            (_, true) => above,
            (false, false) => return None,
        };
        if cut == above {
            // The entry at the cut gives the split value: the least of those above the ties.
            let least = (above..n)
                .min_by(|&a, &b| entries[a].coord(dim).total_cmp(&entries[b].coord(dim)))
                .unwrap_or(above);
            entries.swap(above, least);
        }
        Some(cut)
    }

    /// Split leaf cell `c` in two at the median of its widest axis (a leaf of identical points
    /// stays one leaf and grows).
    fn split(&mut self, c: usize) {
        let (lo, hi) = (self.cells[c].lo, self.cells[c].hi);
        let Some(dim) = self.widest(&lo, &hi) else { return };
        let leaf = self.cells[c].leaf as usize;
        let mut entries = std::mem::take(&mut self.leaves[leaf]);
        let Some(i) = Self::split_point(&mut entries, dim) else {
            self.leaves[leaf] = entries;
            return;
        };
        let value = entries[i].coord(dim);
        let right_entries = entries.split_off(i);
        let mut right_vec = Vec::with_capacity(BUCKET + 1);
        right_vec.extend(right_entries);
        self.leaves[leaf] = entries;
        let right_leaf = self.leaves.len() as u32;
        self.leaves.push(right_vec);
        let left = self.new_leaf_cell(leaf as u32);
        let right = self.new_leaf_cell(right_leaf);
        self.cells[c].become_split(dim, value, left, right);
    }

    /// A leaf cell over `leaves[leaf]`, its box fitted to its entries.
    fn new_leaf_cell(&mut self, leaf: u32) -> u32 {
        let mut cell = Cell::leaf(leaf);
        for e in &self.leaves[leaf as usize] {
            cell.extend([e.coord(0), e.coord(1), e.coord(2)]);
        }
        self.cells.push(cell);
        (self.cells.len() - 1) as u32
    }

    /// Build a subtree over `entries`; returns its cell.
    fn build(&mut self, entries: &mut [Entry]) -> u32 {
        let mut cell = Cell::leaf(NO_CHILD);
        for e in entries.iter() {
            cell.extend([e.coord(0), e.coord(1), e.coord(2)]);
        }
        let at = self.cells.len();
        self.cells.push(cell);
        let split = (entries.len() > BUCKET)
            .then(|| self.widest(&self.cells[at].lo, &self.cells[at].hi))
            .flatten()
            .and_then(|dim| Self::split_point(entries, dim).map(|i| (dim, i)));
        match split {
            None => {
                let mut v = Vec::with_capacity(entries.len().max(BUCKET) + 1);
                v.extend_from_slice(entries);
                self.cells[at].leaf = self.leaves.len() as u32;
                self.leaves.push(v);
            }
            Some((dim, i)) => {
                let value = entries[i].coord(dim);
                let (l, r) = entries.split_at_mut(i);
                let left = self.build(l);
                let right = self.build(r);
                self.cells[at].become_split(dim, value, left, right);
            }
        }
        at as u32
    }

    /// Branch and bound from cell `from`: nearer child first, a cell skipped when its bound is
    /// beyond the k-th best so far (equal bounds are searched: a tie may have a lower id). The
    /// stack is fixed; a subtree deeper than it (between rebuilds) is searched by a nested call.
    fn search(&self, from: u32, q: &Query, best: &mut Best) {
        let mut stack = [(from, 0.0f64); STACK];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let (c, bound) = stack[top];
            if bound > best.worst() {
                continue;
            }
            let cell = &self.cells[c as usize];
            if cell.is_leaf() {
                for e in &self.leaves[cell.leaf as usize] {
                    // Either coordinate gap alone beyond the k-th best rules a node out (the
                    // distance is at least each); that skips most square roots.
                    let worst = best.worst();
                    if (e.mean.x - q.t.x).abs() > worst || (e.mean.y - q.t.y).abs() > worst {
                        continue;
                    }
                    best.offer(e.id, q.exact(e));
                }
                continue;
            }
            let (l, r) = (cell.left, cell.right);
            let (bl, br) = (q.bound(&self.cells[l as usize]), q.bound(&self.cells[r as usize]));
            // The farther child goes on the stack first, so the nearer is searched first.
            let (near, far) = if bl <= br {
                ((l, bl), (r, br))
            } else {
                ((r, br), (l, bl))
            };
            let worst = best.worst();
            for child in [far, near] {
                if child.1 > worst {
                    continue;
                }
                if top < STACK {
                    stack[top] = child;
                    top += 1;
                } else {
                    self.search(child.0, q, best);
                }
            }
        }
    }

    /// The node nearest to `t` under the weighted distance (ties: lower id). The planner's
    /// hot path: one pass, no sorting and no allocation.
    pub fn nearest(&self, t: &Target) -> Option<(u32, f64)> {
        if self.means.is_empty() {
            return None;
        }
        let mut best = Best::new(1);
        self.search(0, &Query::new(t, self.w_yaw), &mut best);
        best.one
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
        best.items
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
