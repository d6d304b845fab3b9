//! The branch and bound, and its two pieces: a target prepared for it (its lower bound over a
//! box, its exact distance to an entry), and the k best candidates found so far.

use super::{Cell, Entry, NodeIndex, STACK, Target, distance, heading_gap_near};
use crate::geom::wrap_angle;
use std::mem::MaybeUninit;

impl NodeIndex {
    /// Branch and bound from cell `from`: nearer child first, a cell skipped when its bound is
    /// beyond the k-th best so far (equal bounds are searched: a tie may have a lower id). The
    /// stack is fixed; a subtree deeper than it (between rebuilds) is searched by a nested call.
    pub(super) fn search(&self, from: u32, q: &Query, best: &mut Best) {
        // Left uninitialised: zeroing 1.5 kB on every query was a twentieth of the search.
        let mut stack = [MaybeUninit::<(u32, f64)>::uninit(); STACK];
        stack[0].write((from, 0.0));
        let mut top = 1;
        while top > 0 {
            top -= 1;
            // SAFETY: every slot below `top` has been written: the first above, each later one
            // by the push that raised `top` over it.
            let (c, bound) = unsafe { stack[top].assume_init() };
            if bound > best.worst() {
                continue;
            }
            let cell = &self.cells[c as usize];
            if cell.is_leaf() {
                let start = cell.start as usize;
                let entries = &self.arena[start..start + cell.count as usize];
                if best.k == 1 {
                    best.scan_one(entries, q);
                } else {
                    best.scan(entries, q);
                }
                continue;
            }
            // Both children's lines are asked for before the bounds are worked out, so that
            // neither load waits on them.
            prefetch(&self.cells, cell.child[0]);
            prefetch(&self.cells, cell.child[1]);
            let [bl, br] = q.bounds(cell);
            // The farther child goes on the stack first, so the nearer is searched first. The
            // choice and the pushes are branches. As selects they made every pop wait for the
            // bounds (a square root's latency) to know which slot to read; a branch lets the
            // core run on with its guess, right more often than not. A first solution's tree
            // sits in the caches, where that wait was what the search waited on: first
            // solutions ran 1.16x faster with branches, growth 1.02x (docs/BENCHMARKS.md).
            let children = [(cell.child[0], bl), (cell.child[1], br)];
            let (near, far) = if bl > br { (1, 0) } else { (0, 1) };
            let worst = best.worst();
            if top + 2 <= STACK {
                if children[far].1 <= worst {
                    stack[top].write(children[far]);
                    top += 1;
                }
                if children[near].1 <= worst {
                    stack[top].write(children[near]);
                    top += 1;
                }
            } else {
                // No room left (a subtree deeper than the stack): nested searches, nearer first.
                for child in [children[near], children[far]] {
                    if child.1 <= best.worst() {
                        self.search(child.0, q, best);
                    }
                }
            }
        }
    }
}

/// Ask for cell `c`'s line without waiting for it (a hint: no fault, no effect on results).
#[inline(always)]
fn prefetch(cells: &[Cell], c: u32) {
    #[cfg(target_arch = "x86_64")]
    if let Some(cell) = cells.get(c as usize) {
        // SAFETY: a prefetch reads nothing into the program and cannot fault; `cell` is a valid
        // reference besides.
        unsafe { std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>((cell as *const Cell).cast()) };
    }
}

/// A target prepared for the search: its heading wrapped, or none when the heading term is
/// off (no heading, or `w_yaw` 0).
pub(super) struct Query<'a> {
    pub(super) t: &'a Target,
    yaw: Option<f64>,
    w_yaw: f64,
}

impl<'a> Query<'a> {
    pub(super) fn new(t: &'a Target, w_yaw: f64) -> Query<'a> {
        let yaw = t.yaw.filter(|_| w_yaw > 0.0).map(wrap_angle);
        Query { t, yaw, w_yaw }
    }

    /// Lower bounds of the distance from the target to any point in each of a split cell's two
    /// boxes, shaded down by a relative 1e-12 so that rounding never prunes a point the exact
    /// distance keeps. Written lane by lane without branches, so both children are bounded in
    /// the same vector instructions.
    #[inline(always)]
    pub(super) fn bounds(&self, c: &Cell) -> [f64; 2] {
        let pi = std::f64::consts::PI;
        let max = |a: f64, b: f64| if a > b { a } else { b };
        let min = |a: f64, b: f64| if a < b { a } else { b };
        let mut d = [0.0; 2];
        for (k, d) in d.iter_mut().enumerate() {
            let gap = |axis: usize, t: f64| {
                let (lo, hi) = (f64::from(c.lo[axis][k]), f64::from(c.hi[axis][k]));
                max(max(lo - t, t - hi), 0.0)
            };
            let (dx, dy) = (gap(0, self.t.x), gap(1, self.t.y));
            *d = (dx * dx + dy * dy).sqrt();
        }
        if let Some(yaw) = self.yaw {
            for (k, d) in d.iter_mut().enumerate() {
                // The box's heading interval, widened outward by `f32` rounding, clipped back
                // to the circle's [-pi, pi] so that it never wraps past itself. Outside it, the
                // nearest heading in it is an end, the short way round: both angles lie in
                // [-pi, pi], so their gap g is at most 2 pi and the short way is min(g, 2 pi - g).
                let lo = max(f64::from(c.lo[2][k]), -pi);
                let hi = min(f64::from(c.hi[2][k]), pi);
                let short = |g: f64| min(g, 2.0 * pi - g);
                let end = min(short((yaw - lo).abs()), short((yaw - hi).abs()));
                let outside = yaw < lo || yaw > hi;
                *d += if outside { self.w_yaw * end } else { 0.0 };
            }
        }
        d.map(|b| b * (1.0 - 1e-12) - 1e-12)
    }

    #[inline]
    pub(super) fn exact(&self, e: &Entry) -> f64 {
        distance(e.mean, self.t, self.w_yaw)
    }

    /// [`distance`] without branches, and whether it applies: `false` for headings more than
    /// three half-turns apart ([`heading_gap_near`]), where the general wrap is needed.
    #[inline(always)]
    fn exact_in_turn(&self, e: &Entry) -> (f64, bool) {
        let dxy = e.mean.distance_to(self.t.x, self.t.y);
        match self.t.yaw {
            Some(yaw) if self.w_yaw > 0.0 => {
                let (gap, near) = heading_gap_near(e.mean.yaw, yaw);
                (dxy + self.w_yaw * gap, near)
            }
            _ => (dxy, true),
        }
    }
}

/// The `k` best (id, distance) offered so far, sorted: smaller distance, then lower id.
pub(super) struct Best {
    k: usize,
    items: Vec<(u32, f64)>,
    /// The one-best case without a vector (the planner's hot path); id `u32::MAX` until the
    /// first offer.
    one: (u32, f64),
    /// The k-th best distance, infinite until there are k: kept as a field, since the search
    /// reads it before every cell and every entry.
    worst: f64,
}

impl Best {
    pub(super) fn new(k: usize) -> Best {
        Best {
            k,
            items: Vec::with_capacity(if k > 1 { k + 1 } else { 0 }),
            one: (u32::MAX, f64::INFINITY),
            worst: f64::INFINITY,
        }
    }

    /// The distance a cell must not exceed to hold a better candidate.
    #[inline(always)]
    pub(super) fn worst(&self) -> f64 {
        self.worst
    }

    #[inline]
    pub(super) fn offer(&mut self, id: u32, d: f64) {
        let better = |a: (u32, f64), b: (u32, f64)| a.1 < b.1 || (a.1 == b.1 && a.0 < b.0);
        if self.k == 1 {
            if better((id, d), self.one) {
                self.one = (id, d);
                self.worst = d;
            }
            return;
        }
        if self.items.len() == self.k && !better((id, d), self.items[self.k - 1]) {
            return;
        }
        let at = self.items.partition_point(|&b| better(b, (id, d)));
        self.items.insert(at, (id, d));
        self.items.truncate(self.k);
        if self.items.len() == self.k {
            self.worst = self.items[self.k - 1].1;
        }
    }

    /// Offer a leaf's entries one by one. Either coordinate gap alone beyond the k-th best rules
    /// a node out (the distance is at least each); that skips most square roots.
    fn scan(&mut self, entries: &[Entry], q: &Query) {
        for e in entries {
            let worst = self.worst;
            if (e.mean.x - q.t.x).abs() > worst || (e.mean.y - q.t.y).abs() > worst {
                continue;
            }
            self.offer(e.id, q.exact(e));
        }
    }

    /// The one-best scan of a leaf: every entry's exact distance, with no test of whether it is
    /// in reach first. That test is a coin flip to the branch predictor, and a mispredicted
    /// branch costs more than the square roots it saves. Keeping the best is a branch too, but
    /// a predictable one: past the first leaves an entry rarely improves on the best. (Selects
    /// on the bits with `cmov` instead ran 6 % more instructions in the search, and no faster.)
    /// The same answer as offering each entry: the least distance, ties to the lower id. A
    /// heading more than three half-turns from the target's (a mean given unwrapped) sends the
    /// leaf to [`Best::scan`], whose distance takes the general wrap.
    fn scan_one(&mut self, entries: &[Entry], q: &Query) {
        let (mut id, mut d) = self.one;
        let mut general = false;
        for e in entries {
            let (de, wrapped) = q.exact_in_turn(e);
            general |= !wrapped;
            if de < d || (de == d && e.id < id) {
                (id, d) = (e.id, de);
            }
        }
        if general {
            self.scan(entries, q);
        } else {
            self.one = (id, d);
            self.worst = d;
        }
    }

    /// The best, nearest first.
    pub(super) fn into_items(self) -> Vec<(u32, f64)> {
        if self.k == 1 {
            self.one().into_iter().collect()
        } else {
            self.items
        }
    }

    /// The best one, if any was offered.
    pub(super) fn one(&self) -> Option<(u32, f64)> {
        (self.one.0 != u32::MAX).then_some(self.one)
    }
}
