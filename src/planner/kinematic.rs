//! The kinematic car of the OMPL control-RRT comparison: a point robot with unicycle
//! kinematics integrated exactly per step, random controls, disc obstacles, square bounds.
//! Operation order follows `tests/data/README.md` so a reference OMPL path is reproduced bit
//! for bit.

use super::index::Target;
use super::propagate::{Propagation, Propagator};
use super::steer::Action;
use crate::geom::Pose2;
use crate::scenario::KinematicCar;
use rand::RngExt;
use rand_xoshiro::Xoshiro256PlusPlus;

/// (x, y, yaw) of the point robot.
pub type CarState = (f64, f64, f64);

/// One exact unicycle step of `dt` seconds at speed `v` and curvature `k`.
#[inline]
pub fn step(s: CarState, v: f64, k: f64, dt: f64) -> CarState {
    step_reusing(s, &mut HeadingTrig::default(), v, k, dt)
}

/// The sine and cosine of the heading they were last taken of. A turning step takes them of
/// the turned heading, which is the next step's heading whenever the wrap left it as it was
/// (nearly always): the next step then reads them instead of calling libm again, the same
/// argument and so the same bits. That halves a car step's sines and cosines, which were 6 %
/// of a kinematic-car first solution's instructions and of its time (docs/BENCHMARKS.md).
#[derive(Clone, Copy, Debug, Default)]
pub struct HeadingTrig {
    /// The heading's bits (`-0.0` is not `0.0` to the sine); none before the first.
    heading: Option<u64>,
    sin: f64,
    cos: f64,
}

impl HeadingTrig {
    /// (sin, cos) of `yaw`, taken anew unless they are of this very heading.
    #[inline]
    fn of(&mut self, yaw: f64) -> (f64, f64) {
        if self.heading != Some(yaw.to_bits()) {
            self.keep(yaw, yaw.sin(), yaw.cos());
        }
        (self.sin, self.cos)
    }

    #[inline]
    fn keep(&mut self, yaw: f64, sin: f64, cos: f64) {
        *self = HeadingTrig {
            heading: Some(yaw.to_bits()),
            sin,
            cos,
        };
    }
}

/// [`step`], reading the current heading's sine and cosine from `trig` when it has them and
/// leaving there those of the turned heading.
#[inline]
pub fn step_reusing((x, y, yaw): CarState, trig: &mut HeadingTrig, v: f64, k: f64, dt: f64) -> CarState {
    let ds = v * dt;
    let dth = k * ds;
    let (s0, c0) = trig.of(yaw);
    let (nx, ny) = if k.abs() > 1e-9 {
        let turned = yaw + dth;
        let (s1, c1) = (turned.sin(), turned.cos());
        trig.keep(turned, s1, c1);
        (x + (s1 - s0) / k, y - (c1 - c0) / k)
    } else {
        (x + ds * c0, y + ds * s0)
    };
    (nx, ny, wrap_so2(yaw + dth))
}

/// `remainder(a, 2 pi)` mapped into [-pi, pi), as OMPL's SO(2) space does. An angle already in
/// [-pi, pi) is its own remainder (the quotient rounds to 0, ties to even at -pi), so it is
/// returned as it is: the usual case of a step's turn, and libm's `remainder` costs about 45
/// instructions.
pub fn wrap_so2(a: f64) -> f64 {
    let pi = std::f64::consts::PI;
    if (-pi..pi).contains(&a) {
        return a;
    }
    wrap_by_remainder(a)
}

/// OMPL's SO(2) wrap as written: libm's `remainder`, then the [-pi, pi) convention.
fn wrap_by_remainder(a: f64) -> f64 {
    let pi = std::f64::consts::PI;
    let mut v = libm::remainder(a, 2.0 * pi);
    if v < -pi {
        v += 2.0 * pi;
    } else if v >= pi {
        v -= 2.0 * pi;
    }
    v
}

/// The car with its world: bounds (min_x, min_y, max_x, max_y) and disc obstacles (cx, cy, r).
pub struct Kinematic {
    pub car: KinematicCar,
    pub bounds: (f64, f64, f64, f64),
    pub discs: Vec<(f64, f64, f64)>,
}

impl Kinematic {
    /// Valid: inside the bounds and strictly outside every disc (a point at distance <= r is
    /// in collision).
    pub fn valid(&self, (x, y, _): CarState) -> bool {
        let (x0, y0, x1, y1) = self.bounds;
        if !(x >= x0 && x <= x1 && y >= y0 && y <= y1) {
            return false;
        }
        self.discs
            .iter()
            .all(|&(cx, cy, r)| (x - cx).powi(2) + (y - cy).powi(2) > r * r)
    }
}

impl Propagator for Kinematic {
    type State = CarState;

    fn root(&self, at: Pose2) -> CarState {
        at.into()
    }

    fn pose(&self, s: &CarState) -> Pose2 {
        Pose2::from(*s)
    }

    /// A random control (not steered): v, curvature and duration uniform in their ranges.
    fn choose(&self, _from: Pose2, _target: &Target, rng: &mut Xoshiro256PlusPlus) -> Option<Action> {
        let c = &self.car;
        let v = rng.random_range(c.speed.0..=c.speed.1);
        let k = rng.random_range(c.curvature.0..=c.curvature.1);
        let steps = rng.random_range(c.steps.0..=c.steps.1);
        Some(Action { v, curvature: k, steps })
    }

    /// Its controls are drawn uniformly in continuous ranges: two draws alike are as unlikely as
    /// two equal random `f64`s (and would cost one duplicate node). OMPL's control RRT keeps no
    /// such set either.
    fn repeats_actions(&self) -> bool {
        false
    }

    /// Integrate step by step, cutting the edge at the first invalid state; an edge with no
    /// valid step fails.
    fn propagate(
        &mut self,
        starts: &[CarState],
        _frictions: &[f64],
        _responses: &[crate::vehicle::Response],
        action: &Action,
        out: &mut Propagation<CarState>,
    ) {
        out.ends.clear();
        out.failed.clear();
        out.paths.resize_with(starts.len(), Vec::new);
        let mut applied = action.steps;
        let mut sim_steps = 0;
        for (&s, path) in starts.iter().zip(out.paths.iter_mut()) {
            let mut cur = s;
            path.clear();
            let mut valid = 0;
            let mut trig = HeadingTrig::default();
            for _ in 0..action.steps {
                let next = step_reusing(cur, &mut trig, action.v, action.curvature, self.car.step);
                sim_steps += 1;
                if !self.valid(next) {
                    break;
                }
                cur = next;
                path.push(Pose2::from(cur));
                valid += 1;
            }
            applied = applied.min(valid);
            out.failed.push(valid == 0);
            out.ends.push(cur);
        }
        // The car's only obstacles are the keep-out discs (and the map's edge).
        out.failures = [0; 6];
        out.failures[crate::sim::Failure::KeepOut.index()] = out.failed.iter().filter(|f| **f).count() as u64;
        out.action = Action {
            steps: applied,
            ..*action
        };
        out.sim_steps = sim_steps;
    }

    fn step_seconds(&self) -> f64 {
        self.car.step
    }

    /// A kinematic-car iteration is a few microseconds: timing each one cost 5 % of it.
    fn timing_stride(&self) -> u64 {
        super::timing::STRIDE
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps_like_ompl() {
        let pi = std::f64::consts::PI;
        assert_eq!(wrap_so2(pi), -pi);
        assert_eq!(wrap_so2(0.5), 0.5);
        assert!((wrap_so2(3.0 * pi + 0.1) - (-pi + 0.1)).abs() < 1e-12);
    }

    #[test]
    fn the_in_range_shortcut_gives_libm_bits() {
        // Angles in [-pi, pi), the ends, the zeros and their neighbours: the shortcut must give
        // the bits `remainder` gives, which the OMPL comparison's bit-exact test relies on.
        let pi = std::f64::consts::PI;
        let mut angles = vec![-pi, pi.next_down(), (-pi).next_up(), 0.0, -0.0, 1e-300, -1e-300];
        let mut a = -pi;
        while a < pi {
            angles.push(a);
            a += 0.000_731;
        }
        for a in angles {
            assert_eq!(wrap_so2(a).to_bits(), wrap_by_remainder(a).to_bits(), "{a}");
        }
    }

    #[test]
    fn straight_and_turning_steps() {
        let s = step((0.0, 0.0, 0.0), 1.0, 0.0, 0.1);
        assert!((s.0 - 0.1).abs() < 1e-15 && s.1 == 0.0);
        // A quarter turn on a circle of radius 1 ends at (1, 1) facing +y.
        let mut s = (0.0, 0.0, 0.0);
        let n = 1000;
        for _ in 0..n {
            s = step(s, std::f64::consts::FRAC_PI_2 / (n as f64 * 0.1), 1.0, 0.1);
        }
        assert!(
            (s.0 - 1.0).abs() < 1e-9 && (s.1 - 1.0).abs() < 1e-9 && (s.2 - std::f64::consts::FRAC_PI_2).abs() < 1e-9
        );
    }

    #[test]
    fn reused_sines_give_the_bits_of_fresh_ones() {
        // Runs that turn through the seam at pi (where the wrap moves the heading, so the kept
        // sine is of another angle), go straight, reverse and change curvature between steps,
        // as a tree's extensions do: every state must have the bits of the plain step's.
        let legs = [
            (1.0, 2.0, 400),
            (0.7, 0.0, 30),
            (-0.5, -3.0, 300),
            (1.0, 1e-12, 20),
            (0.9, -0.4, 200),
        ];
        let (mut plain, mut reused) = ((0.3, -0.2, 2.9), (0.3, -0.2, 2.9));
        let mut trig = HeadingTrig::default();
        let mut seams = 0;
        for (v, k, steps) in legs {
            for _ in 0..steps {
                let next = step(plain, v, k, 0.05);
                seams += usize::from(next.2 != plain.2 + k * v * 0.05);
                plain = next;
                reused = step_reusing(reused, &mut trig, v, k, 0.05);
                assert_eq!(
                    [reused.0, reused.1, reused.2].map(f64::to_bits),
                    [plain.0, plain.1, plain.2].map(f64::to_bits)
                );
            }
        }
        assert!(seams >= 2, "the runs must cross the seam ({seams} times)");
    }
}
