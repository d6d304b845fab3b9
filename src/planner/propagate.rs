//! The seam between the planner and the world it plans in (after OMPL's control planners): a
//! propagator picks an action from a node towards a target and simulates a batch of particle
//! states under it. The dynamic propagator runs the internal simulator; the kinematic car is
//! the point robot of the OMPL comparison (`scenarios/bench/six_discs.ron`).

use super::index::Target;
use super::steer::{Action, arc_to};
use crate::control::DriveCommand;
use crate::geom::Pose2;
use crate::sim::{BatchRunner, BodyState, SimModel};
use crate::vehicle::Response;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::sync::Arc;

/// What one propagation produced.
#[derive(Clone, Debug, PartialEq)]
pub struct Propagation<S> {
    pub ends: Vec<S>,
    /// Per particle: failed (tip-over, stuck, out of map, collision, invalid).
    pub failed: Vec<bool>,
    /// Per particle: poses along the way, ending at the end state.
    pub paths: Vec<Vec<Pose2>>,
    /// The action actually applied (a kinematic edge may be cut short).
    pub action: Action,
    /// Simulator steps run, summed over particles.
    pub sim_steps: u64,
    /// Failed particles by kind, indexed as [`crate::sim::Failure::ALL`].
    pub failures: [u64; 6],
}

impl<S> Default for Propagation<S> {
    fn default() -> Self {
        Propagation {
            ends: Vec::new(),
            failed: Vec::new(),
            paths: Vec::new(),
            action: Action {
                v: 0.0,
                curvature: 0.0,
                steps: 0,
            },
            sim_steps: 0,
            failures: [0; 6],
        }
    }
}

/// A model the planner can grow a tree in.
pub trait Propagator: Send + Sync + 'static {
    type State: Copy + Send + Sync + std::fmt::Debug + PartialEq + 'static;

    /// A state at rest at the given pose.
    fn root(&self, at: Pose2) -> Self::State;
    /// The planar pose of a state.
    fn pose(&self, s: &Self::State) -> Pose2;
    /// The action to try from `from` towards `target`; `None` when there is nothing to do.
    fn choose(&self, from: Pose2, target: &Target, rng: &mut Xoshiro256PlusPlus) -> Option<Action>;
    /// Simulate every start with its friction and response terms under `action`, into `out`
    /// (whose vectors are reused: the planner hands back the previous iteration's).
    fn propagate(
        &mut self,
        starts: &[Self::State],
        frictions: &[f64],
        responses: &[Response],
        action: &Action,
        out: &mut Propagation<Self::State>,
    );
    /// Seconds per action step.
    fn step_seconds(&self) -> f64;
    /// Whether [`choose`](Self::choose) can give a node an action it gave it before (a steer
    /// towards a target, which the goal bias repeats): the planner then keeps every (node,
    /// action) pair it tried and skips a repeat, since the simulation would only copy an
    /// existing child. A propagator whose controls are drawn at random never repeats one in
    /// practice, and spares the planner that set (a lookup per iteration, and a cache miss
    /// once the tree is large).
    fn repeats_actions(&self) -> bool {
        true
    }
    /// Time the planner's stages on one iteration in this many: 1 (every iteration) unless an
    /// iteration is so cheap that reading the clock shows in it.
    fn timing_stride(&self) -> u64 {
        1
    }
}

/// The internal simulator as a propagator: arc steering at a fixed speed.
pub struct Dynamic {
    runner: BatchRunner,
    speed: f64,
    extend_length: f64,
    max_curvature: f64,
    /// Body centre ahead of the rear-axle reference point, m.
    offset: f64,
    /// Record the mean path every this many steps.
    record_every: u64,
}

impl Dynamic {
    pub fn new(model: Arc<SimModel>, speed: f64, extend_length: f64) -> Dynamic {
        let max_curvature = model.vehicle.limits.max_curvature;
        let offset = model.vehicle.geometry.h;
        Dynamic {
            runner: BatchRunner::new(model),
            speed,
            extend_length,
            max_curvature,
            offset,
            record_every: 5,
        }
    }
}

/// Shortest extension worth simulating, m.
const MIN_EXTENSION: f64 = 0.05;

impl Propagator for Dynamic {
    type State = BodyState;

    fn root(&self, at: Pose2) -> BodyState {
        BodyState::at_rest(self.runner.model(), at.x, at.y, at.yaw)
    }

    fn pose(&self, s: &BodyState) -> Pose2 {
        let p = s.pose();
        Pose2::new(p[0], p[1], p[3])
    }

    fn choose(&self, from: Pose2, target: &Target, _rng: &mut Xoshiro256PlusPlus) -> Option<Action> {
        let (k, len) = arc_to(from, target, self.max_curvature, self.extend_length, self.offset);
        if len < MIN_EXTENSION {
            return None;
        }
        let dt = self.runner.model().config.step;
        let steps = (len / (self.speed * dt)).round().max(1.0) as u64;
        Some(Action {
            v: self.speed,
            curvature: k,
            steps,
        })
    }

    fn propagate(
        &mut self,
        starts: &[BodyState],
        frictions: &[f64],
        responses: &[Response],
        action: &Action,
        out: &mut Propagation<BodyState>,
    ) {
        let cmd = DriveCommand {
            v: action.v,
            curvature: action.curvature,
        };
        let run = self
            .runner
            .run_drawn(starts, frictions, responses, cmd, action.steps, Some(self.record_every));
        out.failed.clear();
        out.failed.extend(run.states.iter().map(|s| s.health.failure.is_some()));
        out.failures = [0; 6];
        for f in run.states.iter().filter_map(|s| s.health.failure) {
            out.failures[f.index()] += 1;
        }
        out.paths.resize_with(run.paths.len(), Vec::new);
        for (to, from) in out.paths.iter_mut().zip(&run.paths) {
            to.clear();
            to.extend(from.iter().map(|q| Pose2::new(q[0], q[1], q[3])));
        }
        out.sim_steps = action.steps * starts.len() as u64;
        out.ends = run.states;
        out.action = *action;
    }

    fn step_seconds(&self) -> f64 {
        self.runner.model().config.step
    }
}
