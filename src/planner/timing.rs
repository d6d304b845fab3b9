//! Wall time per stage. Measured on every iteration where an iteration is a Monte Carlo batch or
//! a simulator step (the clock reads are lost in it); on one iteration in [`STRIDE`] for the
//! kinematic car, where reading the clock on every stage cost 5 % of an iteration. Sampled times
//! are scaled by the share of iterations timed and capped at the build time, and say so
//! ([`StageTimes::stride`]). Each stage holds a [`Lap`] guard, so a stage that returns early is
//! still charged; one clock read per stage of a timed iteration, none otherwise.
//!
//! The stages reach the clock through a `Local` holding a shared handle ([`ClockHandle`]), not
//! through a resource: every resource parameter is a world lookup per system per iteration, and
//! seven of them cost 5 % more instructions on a kinematic-car iteration (callgrind).

use bevy_ecs::prelude::*;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// The stages of one iteration, in order (the names the stage clock keeps their times under),
/// and the two sets of the iteration's schedule.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PlanSet {
    Sample,
    Select,
    Steer,
    Propagate,
    Cluster,
    Insert,
    GoalCheck,
    /// The stage systems, piped in [`PlanSet::STAGES`] order into one system of the schedule.
    Stages,
    /// Observers (recording): after the iteration, never inside it.
    Observe,
}

impl PlanSet {
    /// The timed stages, in schedule order.
    pub const STAGES: [PlanSet; 7] = [
        PlanSet::Sample,
        PlanSet::Select,
        PlanSet::Steer,
        PlanSet::Propagate,
        PlanSet::Cluster,
        PlanSet::Insert,
        PlanSet::GoalCheck,
    ];

    pub fn name(self) -> &'static str {
        match self {
            PlanSet::Sample => "sample",
            PlanSet::Select => "select",
            PlanSet::Steer => "steer",
            PlanSet::Propagate => "propagate",
            PlanSet::Cluster => "cluster",
            PlanSet::Insert => "insert",
            PlanSet::GoalCheck => "goal",
            PlanSet::Stages => "stages",
            PlanSet::Observe => "observe",
        }
    }
}

/// One iteration in this many is timed where iterations are cheap (the kinematic car).
pub const STRIDE: u64 = 16;

/// Seconds per stage, keyed by stage set.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StageTimes {
    seconds: [f64; PlanSet::STAGES.len()],
    /// 1: measured on every iteration; n: one iteration in n timed, scaled, capped at the total.
    pub stride: u64,
}

impl StageTimes {
    pub fn get(&self, set: PlanSet) -> f64 {
        index(set).map_or(0.0, |i| self.seconds[i])
    }

    /// (stage name, seconds) in schedule order.
    pub fn named(&self) -> Vec<(String, f64)> {
        PlanSet::STAGES
            .iter()
            .zip(self.seconds)
            .map(|(s, t)| (s.name().to_string(), t))
            .collect()
    }
}

fn index(set: PlanSet) -> Option<usize> {
    PlanSet::STAGES.iter().position(|s| *s == set)
}

/// Nothing timed: the lap value of an unsampled iteration.
const UNTIMED: u64 = u64::MAX;

struct Clock {
    base: Instant,
    /// One iteration in this many is timed.
    stride: u64,
    /// Nanoseconds per stage, summed over the timed iterations.
    nanos: [AtomicU64; PlanSet::STAGES.len()],
    /// When the last stage of a timed iteration ended, ns after `base`; [`UNTIMED`] otherwise.
    lap: AtomicU64,
    /// Iterations begun, and of them timed.
    begun: AtomicU64,
    timed: AtomicU64,
}

/// The planner's stage clock, shared by its stages (one planner: one clock).
#[derive(Resource, Clone)]
pub struct StageClock(Arc<Clock>);

impl Default for StageClock {
    fn default() -> Self {
        StageClock::with_stride(1)
    }
}

impl StageClock {
    /// A clock that times one iteration in `stride` (at least 1).
    pub fn with_stride(stride: u64) -> Self {
        StageClock(Arc::new(Clock {
            base: Instant::now(),
            stride: stride.max(1),
            nanos: Default::default(),
            lap: AtomicU64::new(UNTIMED),
            begun: AtomicU64::new(0),
            timed: AtomicU64::new(0),
        }))
    }

    fn now(&self) -> u64 {
        self.0.base.elapsed().as_nanos() as u64
    }

    /// Start iteration `iteration` (the first stage calls this): timed or not.
    pub fn begin(&self, iteration: u64) {
        let c = &self.0;
        c.begun.fetch_add(1, Ordering::Relaxed);
        let lap = if iteration.is_multiple_of(c.stride) {
            c.timed.fetch_add(1, Ordering::Relaxed);
            self.now()
        } else {
            UNTIMED
        };
        c.lap.store(lap, Ordering::Relaxed);
    }

    /// The times so far, for a build that took `total` seconds: exact when every iteration was
    /// timed; otherwise scaled by iterations begun over timed and, should the timed iterations
    /// have been slower than the rest, capped so that they sum to no more than `total`.
    pub fn times(&self, total: f64) -> StageTimes {
        let c = &self.0;
        let (begun, timed) = (c.begun.load(Ordering::Relaxed), c.timed.load(Ordering::Relaxed));
        let mut t = StageTimes {
            stride: if begun == timed { 1 } else { c.stride },
            ..Default::default()
        };
        let scale = if timed == 0 { 0.0 } else { begun as f64 / timed as f64 };
        for (s, n) in t.seconds.iter_mut().zip(&c.nanos) {
            *s = scale * n.load(Ordering::Relaxed) as f64 * 1e-9;
        }
        let sum: f64 = t.seconds.iter().sum();
        if t.stride > 1 && sum > total {
            t.seconds.iter_mut().for_each(|s| *s *= total / sum);
        }
        t
    }
}

/// A stage's handle on its planner's [`StageClock`], for `Local`.
pub struct ClockHandle(pub StageClock);

impl FromWorld for ClockHandle {
    fn from_world(world: &mut World) -> Self {
        ClockHandle(world.get_resource_or_init::<StageClock>().clone())
    }
}

/// Charges the time since the previous stage ended to `set` when dropped (sampled
/// iterations only).
pub struct Lap<'a> {
    clock: &'a StageClock,
    set: PlanSet,
}

impl<'a> Lap<'a> {
    pub fn new(clock: &'a StageClock, set: PlanSet) -> Lap<'a> {
        Lap { clock, set }
    }
}

impl Drop for Lap<'_> {
    fn drop(&mut self) {
        let c = &self.clock.0;
        let last = c.lap.load(Ordering::Relaxed);
        if last == UNTIMED {
            return;
        }
        if let Some(i) = index(self.set) {
            let now = self.clock.now();
            c.nanos[i].fetch_add(now.saturating_sub(last), Ordering::Relaxed);
            c.lap.store(now, Ordering::Relaxed);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampled_iterations_are_charged_per_stage_and_scaled() {
        let c = StageClock::with_stride(STRIDE);
        c.begin(1);
        drop(Lap::new(&c, PlanSet::Sample));
        assert_eq!(c.times(1.0).get(PlanSet::Sample), 0.0, "iteration 1 is not timed");
        c.begin(STRIDE);
        std::thread::sleep(std::time::Duration::from_millis(2));
        drop(Lap::new(&c, PlanSet::Propagate));
        drop(Lap::new(&c, PlanSet::Cluster));
        let t = c.times(1.0);
        let p = t.get(PlanSet::Propagate);
        // Two iterations begun, one timed.
        assert!(p >= 2.0 * 0.002, "{p}");
        assert!(t.get(PlanSet::Cluster) < p / 10.0);
        assert_eq!((t.named()[3].0.as_str(), t.stride), ("propagate", STRIDE));
        // A slow timed iteration never makes the stages add up to more than the build.
        let capped = c.times(0.001);
        let sum: f64 = capped.named().iter().map(|(_, s)| s).sum();
        assert!(sum <= 0.001 * (1.0 + 1e-12), "{sum}");
    }

    #[test]
    fn every_iteration_is_timed_by_default_and_sums_to_at_most_the_elapsed_time() {
        let c = StageClock::default();
        let started = Instant::now();
        for i in 0..5 {
            c.begin(i);
            std::thread::sleep(std::time::Duration::from_millis(1));
            drop(Lap::new(&c, PlanSet::Propagate));
        }
        let total = started.elapsed().as_secs_f64();
        let t = c.times(total);
        assert_eq!(t.stride, 1);
        let p = t.get(PlanSet::Propagate);
        assert!((0.005..=total).contains(&p), "{p} of {total}");
    }
}
