//! Growing the tree: a leaf's room in the arena, leaf splits, and balanced (sub)tree rebuilds.
//! Split decisions use the entries' exact `f64` coordinates (only the search's boxes are
//! `f32`), so the tree's shape is what an all-`f64` tree would be.

use super::{Aabb, BUCKET, Cell, Entry, Meta, NodeIndex, ROOM, extent};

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

/// The axis to split entries of exact extent `(lo, hi)` on: the widest, the heading scaled by
/// `w_yaw` (a heading gap counts that much against a metre); `None` when every entry sits at one
/// point.
fn widest(w_yaw: f64, (lo, hi): ([f64; 3], [f64; 3])) -> Option<usize> {
    let spread = [hi[0] - lo[0], hi[1] - lo[1], w_yaw * (hi[2] - lo[2])];
    let (dim, s) = (0..3)
        .map(|d| (d, spread[d]))
        .fold((0, -1.0), |a, b| if b.1 > a.1 { b } else { a });
    (s > 0.0).then_some(dim)
}

impl NodeIndex {
    /// Append `e` to leaf `c`; a leaf that cannot split (all its points at one place) and has
    /// filled its room moves to the arena's end with twice the room.
    pub(super) fn push_entry(&mut self, c: usize, e: Entry) {
        let (start, len, room) = (
            self.cells[c].start as usize,
            self.cells[c].count as usize,
            self.meta[c].room as usize,
        );
        let at = if len < room {
            start + len
        } else {
            let moved = self.arena.len();
            self.arena.extend_from_within(start..start + len);
            self.arena.resize(moved + 2 * room, Entry::VACANT);
            self.cells[c].start = moved as u32;
            self.meta[c].room = 2 * room as u32;
            moved + len
        };
        self.arena[at] = e;
        self.cells[c].count += 1;
    }

    /// A new leaf cell over `entries`, copied to fresh room at the arena's end.
    fn new_leaf(&mut self, entries: &[Entry]) -> u32 {
        let start = self.arena.len();
        self.arena.extend_from_slice(entries);
        self.leaf_cell(start, entries.len())
    }

    /// A leaf cell over the `len` entries at the arena's end from `start`, given its room.
    fn leaf_cell(&mut self, start: usize, len: usize) -> u32 {
        let room = (len as u32 + 1).max(ROOM);
        self.arena.resize(start + room as usize, Entry::VACANT);
        self.push_cell(Cell::leaf(start as u32, len as u32), Meta::leaf(room))
    }

    /// Append a cell with its insertion record; returns its index.
    fn push_cell(&mut self, cell: Cell, meta: Meta) -> u32 {
        self.cells.push(cell);
        self.meta.push(meta);
        (self.cells.len() - 1) as u32
    }

    /// After an insertion that went too deep: rebuild the subtree of the highest cell on the
    /// path whose child on the path holds more than 70 % of its points (a scapegoat; without
    /// one, the depth is within log base 1/0.7 of the size). Subtree rebuilds cost O(log^2 n)
    /// per insertion amortised; the cells (and arena room) they leave behind are reclaimed by a
    /// whole rebuild once they are half of all cells.
    pub(super) fn rebalance(&mut self) {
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
                entries.extend_from_slice(self.entries(c as usize));
            } else {
                stack.extend(cell.child);
            }
        }
        let ext = extent(&entries);
        if at == 0 {
            self.cells.clear();
            self.meta.clear();
            self.arena.clear();
            self.garbage = 0;
            self.build(&mut entries, ext);
        } else {
            let root = self.build(&mut entries, ext) as usize;
            self.cells[at as usize] = self.cells[root];
            self.meta[at as usize] = self.meta[root];
            // The subtree's old cells but the slot reused, and the new root's first copy.
            self.garbage += freed;
        }
    }

    /// Reorder `entries` about a split index near the middle on `dim`, with every entry before
    /// it strictly below the entry at it and none after it below (so "below the value: left"
    /// holds both ways); none when all share one value. A selection, not a sort: O(n) per
    /// split, which keeps the subtree rebuilds at O(n log n).
    pub(super) fn split_point(entries: &mut [Entry], dim: usize) -> Option<usize> {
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
    /// stays one leaf and grows). The left half keeps the leaf's room; the right gets new room.
    pub(super) fn split(&mut self, c: usize) {
        let (start, len) = (self.cells[c].start as usize, self.cells[c].count as usize);
        let entries = &mut self.arena[start..start + len];
        let Some(dim) = widest(self.w_yaw, extent(entries)) else {
            return;
        };
        let Some(i) = Self::split_point(entries, dim) else {
            return;
        };
        let value = entries[i].coord(dim);
        let (l, r) = entries.split_at(i);
        let boxes = [l, r].map(|half| {
            let (lo, hi) = extent(half);
            Aabb::outward(lo, hi)
        });
        let left = self.push_cell(Cell::leaf(start as u32, i as u32), Meta::leaf(self.meta[c].room));
        let moved = self.arena.len();
        self.arena.extend_from_within(start + i..start + len);
        let right = self.leaf_cell(moved, len - i);
        self.become_split(c, dim, value, [left, right]);
        self.cells[c].set_boxes(boxes);
    }

    /// Turn cell `c` into a split on `dim` at `value` (below to `child[0]`), keeping its count.
    fn become_split(&mut self, c: usize, dim: usize, value: f64, child: [u32; 2]) {
        self.cells[c] = Cell {
            child,
            ..Cell::leaf(0, self.cells[c].count)
        };
        self.meta[c] = Meta {
            value,
            room: 0,
            dim: dim as u8,
        };
    }

    /// Build a subtree over `entries`, whose exact extent is `ext`; returns its cell.
    pub(super) fn build(&mut self, entries: &mut [Entry], ext: ([f64; 3], [f64; 3])) -> u32 {
        let split = (entries.len() > BUCKET)
            .then(|| widest(self.w_yaw, ext))
            .flatten()
            .and_then(|dim| Self::split_point(entries, dim).map(|i| (dim, i)));
        let Some((dim, i)) = split else {
            return self.new_leaf(entries);
        };
        let at = self.push_cell(Cell::leaf(0, entries.len() as u32), Meta::leaf(0)) as usize;
        let value = entries[i].coord(dim);
        let (l, r) = entries.split_at_mut(i);
        let (el, er) = (extent(l), extent(r));
        let left = self.build(l, el);
        let right = self.build(r, er);
        self.become_split(at, dim, value, [left, right]);
        self.cells[at].set_boxes([Aabb::outward(el.0, el.1), Aabb::outward(er.0, er.1)]);
        at as u32
    }
}
