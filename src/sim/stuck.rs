//! The stuck rule every plant applies (ALGORITHM.md §3): over each window of `stuck_window`
//! seconds a body must make at least `stuck_fraction` of the distance its commands asked for,
//! measured along its heading in the commanded direction (sliding back is no progress). One
//! implementation, so the internal simulator and the physics plant cannot drift apart.

use glam::DVec2;

/// The current window of one body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StuckWindow {
    /// Start time, s, and position of the window.
    pub start: f64,
    pub origin: DVec2,
    /// Distance the commands asked for since the start, m.
    pub commanded: f64,
    /// +1 driving forwards, -1 in reverse: the last non-zero command's sign.
    pub direction: f64,
}

impl StuckWindow {
    pub fn new(at: DVec2, t: f64) -> StuckWindow {
        StuckWindow {
            start: t,
            origin: at,
            commanded: 0.0,
            direction: 1.0,
        }
    }

    /// One step of command `v` (m/s, already capped at the vehicle's speed) for `dt` seconds.
    pub fn command(&mut self, v: f64, dt: f64) {
        if v != 0.0 {
            self.direction = v.signum();
        }
        self.commanded += v.abs() * dt;
    }

    /// True when the window is over at time `t` (the next [`check`](Self::check) judges it).
    #[inline]
    pub fn due(&self, t: f64, window: f64) -> bool {
        t - self.start >= window - 1e-9
    }

    /// At time `t`, position `at`, heading `heading` (a unit vector in the plane): when the
    /// window is over, start the next one and say whether the body was stuck in it.
    pub fn check(&mut self, t: f64, at: DVec2, heading: DVec2, window: f64, fraction: f64) -> bool {
        if !self.due(t, window) {
            return false;
        }
        let progress = (at - self.origin).dot(heading) * self.direction;
        let stuck = self.commanded > 1e-6 && progress < fraction * self.commanded;
        *self = StuckWindow {
            start: t,
            origin: at,
            commanded: 0.0,
            direction: self.direction,
        };
        stuck
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stuck_when_progress_falls_short_of_the_fraction() {
        let x = DVec2::X;
        // 1 m/s for 1 s asked; 0.2 m made: stuck at a fraction of 0.25, not at 0.1.
        for (fraction, want) in [(0.25, true), (0.1, false)] {
            let mut w = StuckWindow::new(DVec2::ZERO, 0.0);
            for _ in 0..100 {
                w.command(1.0, 0.01);
            }
            assert!(!w.check(0.5, DVec2::new(0.1, 0.0), x, 1.0, fraction), "window not over");
            assert_eq!(w.check(1.0, DVec2::new(0.2, 0.0), x, 1.0, fraction), want);
            // The next window starts where this one ended, with nothing asked yet.
            assert_eq!((w.start, w.origin, w.commanded), (1.0, DVec2::new(0.2, 0.0), 0.0));
        }
    }

    #[test]
    fn sliding_back_is_no_progress_and_standing_still_is_not_stuck() {
        let mut w = StuckWindow::new(DVec2::ZERO, 0.0);
        w.command(-0.5, 1.0);
        // Reversing: moving -x is progress, +x is not.
        assert!(!w.check(1.0, DVec2::new(-0.5, 0.0), DVec2::X, 1.0, 0.25));
        w.command(-0.5, 1.0);
        assert!(w.check(2.0, DVec2::new(0.0, 0.0), DVec2::X, 1.0, 0.25));
        // No command: never stuck, and a stop keeps the last direction.
        w.command(0.0, 1.0);
        assert_eq!(w.direction, -1.0);
        assert!(!w.check(3.0, DVec2::ZERO, DVec2::X, 1.0, 0.25));
    }
}
