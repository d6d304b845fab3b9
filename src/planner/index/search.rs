//! The search's two pieces: a target prepared for the branch and bound (its lower bound over a
//! cell's box, its exact distance to an entry), and the k best candidates found so far.

use super::{Cell, Entry, Target, distance, heading_gap};
use crate::geom::wrap_angle;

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

    /// A lower bound of the distance from the target to any point in the cell's box, shaded
    /// down by a relative 1e-12 so that rounding never prunes a point the exact distance keeps.
    #[inline]
    pub(super) fn bound(&self, c: &Cell) -> f64 {
        let dx = (c.lo[0] - self.t.x).max(self.t.x - c.hi[0]).max(0.0);
        let dy = (c.lo[1] - self.t.y).max(self.t.y - c.hi[1]).max(0.0);
        let mut b = (dx * dx + dy * dy).sqrt();
        if let Some(yaw) = self.yaw
            && (yaw < c.lo[2] || yaw > c.hi[2])
        {
            // Outside the box's heading interval: the nearest heading in it is an end.
            b += self.w_yaw * heading_gap(yaw, c.lo[2]).min(heading_gap(yaw, c.hi[2]));
        }
        b * (1.0 - 1e-12) - 1e-12
    }

    #[inline]
    pub(super) fn exact(&self, e: &Entry) -> f64 {
        distance(e.mean, self.t, self.w_yaw)
    }
}

/// The `k` best (id, distance) offered so far, sorted: smaller distance, then lower id.
pub(super) struct Best {
    k: usize,
    pub(super) items: Vec<(u32, f64)>,
    /// The one-best case without a vector (the planner's hot path).
    pub(super) one: Option<(u32, f64)>,
}

impl Best {
    pub(super) fn new(k: usize) -> Best {
        Best {
            k,
            items: Vec::with_capacity(if k > 1 { k + 1 } else { 0 }),
            one: None,
        }
    }

    /// The distance a cell must not exceed to hold a better candidate.
    #[inline]
    pub(super) fn worst(&self) -> f64 {
        if self.k == 1 {
            self.one.map_or(f64::INFINITY, |b| b.1)
        } else if self.items.len() < self.k {
            f64::INFINITY
        } else {
            self.items[self.k - 1].1
        }
    }

    #[inline]
    pub(super) fn offer(&mut self, id: u32, d: f64) {
        let better = |a: (u32, f64), b: (u32, f64)| a.1 < b.1 || (a.1 == b.1 && a.0 < b.0);
        if self.k == 1 {
            if self.one.is_none_or(|b| better((id, d), b)) {
                self.one = Some((id, d));
            }
            return;
        }
        if self.items.len() == self.k && !better((id, d), self.items[self.k - 1]) {
            return;
        }
        let at = self.items.partition_point(|&b| better(b, (id, d)));
        self.items.insert(at, (id, d));
        self.items.truncate(self.k);
    }
}
