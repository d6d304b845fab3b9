//! Wall time per stage, measured on one iteration in [`STRIDE`] and scaled up: reading the
//! clock on every stage of every iteration cost 5 % of a kinematic-car iteration. Each stage
//! holds a [`Lap`] guard, so a stage that returns early is still charged; one clock read per
//! stage of a sampled iteration, none otherwise.
//!
//! The stages reach the clock through a `Local` holding a shared handle ([`ClockHandle`]), not
//! through a resource: every resource parameter is a world lookup per system per iteration, and
//! seven of them cost 5 % more instructions on a kinematic-car iteration (callgrind).

use bevy_ecs::prelude::*;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// The stages of one iteration, in order.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PlanSet {
    Sample,
    Select,
    Steer,
    Propagate,
    Cluster,
    Insert,
    GoalCheck,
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
            PlanSet::Observe => "observe",
        }
    }
}

/// One iteration in this many is timed.
pub const STRIDE: u64 = 16;

/// Seconds per stage (estimated from the sampled iterations), keyed by stage set.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StageTimes {
    seconds: [f64; PlanSet::STAGES.len()],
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
    /// Nanoseconds per stage, summed over the sampled iterations.
    nanos: [AtomicU64; PlanSet::STAGES.len()],
    /// When the last stage of a sampled iteration ended, ns after `base`; [`UNTIMED`] otherwise.
    lap: AtomicU64,
}

/// The planner's stage clock, shared by its stages (one planner: one clock).
#[derive(Resource, Clone)]
pub struct StageClock(Arc<Clock>);

impl Default for StageClock {
    fn default() -> Self {
        StageClock(Arc::new(Clock {
            base: Instant::now(),
            nanos: Default::default(),
            lap: AtomicU64::new(UNTIMED),
        }))
    }
}

impl StageClock {
    fn now(&self) -> u64 {
        self.0.base.elapsed().as_nanos() as u64
    }

    /// Start iteration `iteration` (the first stage calls this): sampled or not.
    pub fn begin(&self, iteration: u64) {
        let lap = if iteration.is_multiple_of(STRIDE) {
            self.now()
        } else {
            UNTIMED
        };
        self.0.lap.store(lap, Ordering::Relaxed);
    }

    /// The estimate so far.
    pub fn times(&self) -> StageTimes {
        let mut t = StageTimes::default();
        for (s, n) in t.seconds.iter_mut().zip(&self.0.nanos) {
            *s = STRIDE as f64 * n.load(Ordering::Relaxed) as f64 * 1e-9;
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
        let c = StageClock::default();
        c.begin(1);
        drop(Lap::new(&c, PlanSet::Sample));
        assert_eq!(c.times().get(PlanSet::Sample), 0.0, "iteration 1 is not sampled");
        c.begin(STRIDE);
        std::thread::sleep(std::time::Duration::from_millis(2));
        drop(Lap::new(&c, PlanSet::Propagate));
        drop(Lap::new(&c, PlanSet::Cluster));
        let t = c.times();
        let p = t.get(PlanSet::Propagate);
        assert!(p >= STRIDE as f64 * 0.002, "{p}");
        assert!(t.get(PlanSet::Cluster) < p / 10.0);
        assert_eq!(t.named()[3].0, "propagate");
    }
}
