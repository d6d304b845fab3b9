//! Wall time per stage. The stages carry no timing code: a sampled iteration (one in
//! [`STRIDE`]) runs a copy of the schedule with a lap system after each stage set, and its
//! times are scaled up. Reading the clock on every iteration cost 5 % of a kinematic-car
//! iteration; untimed iterations read it not at all.

use bevy_ecs::prelude::*;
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
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct StageTimes {
    seconds: [f64; PlanSet::STAGES.len()],
    lap: Option<Instant>,
}

impl StageTimes {
    pub fn get(&self, set: PlanSet) -> f64 {
        PlanSet::STAGES
            .iter()
            .position(|s| *s == set)
            .map_or(0.0, |i| self.seconds[i])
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

/// Start the clock of a sampled iteration.
fn start(mut t: ResMut<StageTimes>) {
    t.lap = Some(Instant::now());
}

/// Charge the time since the last lap to stage `I`.
fn lap<const I: usize>(mut t: ResMut<StageTimes>) {
    let now = Instant::now();
    if let Some(last) = t.lap.replace(now) {
        t.seconds[I] += STRIDE as f64 * (now - last).as_secs_f64();
    }
}

/// Add the lap systems to a schedule whose stage sets are chained.
pub fn add_laps(schedule: &mut Schedule) {
    use PlanSet::*;
    schedule.add_systems((
        start.before(Sample),
        lap::<0>.after(Sample).before(Select),
        lap::<1>.after(Select).before(Steer),
        lap::<2>.after(Steer).before(Propagate),
        lap::<3>.after(Propagate).before(Cluster),
        lap::<4>.after(Cluster).before(Insert),
        lap::<5>.after(Insert).before(GoalCheck),
        lap::<6>.after(GoalCheck).before(Observe),
    ));
}
