//! The tree world: nodes and particles are entities; configuration, the nearest-node index,
//! seeds, the per-iteration scratch and the statistics are resources.

use super::index::{NodeIndex, Target};
use super::propagate::Propagation;
use super::steer::Action;
use crate::prior::Prior;
use crate::scenario::{Algorithm, Budget, FrictionMode, Mode, Selection};
use bevy_ecs::prelude::*;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

/// A node of the tree: an empirical distribution of rover states (its particles).
#[derive(Component, Clone, Debug, PartialEq)]
pub struct TreeNode {
    /// Index in the nearest-node index (insertion order; the root is 0).
    pub id: u32,
    /// Mean (x, y, yaw), circular mean for the heading.
    pub mean: (f64, f64, f64),
    /// Covariance of (x, y, yaw).
    pub cov: [[f64; 3]; 3],
    /// ln P_reach.
    pub ln_p: f64,
    pub depth: u32,
    /// Length of the mean path from the root, m.
    pub path_length: f64,
    /// Action from the parent (none for the root).
    pub action: Option<Action>,
    /// Share of the node's mass inside the goal region.
    pub goal_fraction: f64,
}

/// The node's parent.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
#[relationship(relationship_target = NodeChildren)]
pub struct NodeParent(pub Entity);

/// The node's children (cluster splits of one extension are siblings).
#[derive(Component, Debug, Default, PartialEq, Eq)]
#[relationship_target(relationship = NodeParent)]
pub struct NodeChildren(Vec<Entity>);

/// Mean path from the parent to this node, (x, y, yaw), for pure pursuit.
#[derive(Component, Clone, Debug, Default, PartialEq)]
pub struct Segment(pub Vec<(f64, f64, f64)>);

/// One simulated rover state of a node, with the friction that produced it.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Particle<S: Send + Sync + 'static> {
    pub state: S,
    pub friction: f64,
    pub weight: f64,
}

/// The particle's node.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
#[relationship(relationship_target = NodeParticles)]
pub struct ParticleOf(pub Entity);

/// A node's particles.
#[derive(Component, Debug, Default, PartialEq, Eq)]
#[relationship_target(relationship = ParticleOf, linked_spawn)]
pub struct NodeParticles(Vec<Entity>);

/// The goal region.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GoalRegion {
    pub x: f64,
    pub y: f64,
    pub tolerance: f64,
    pub heading: Option<f64>,
    pub heading_tolerance: f64,
}

impl GoalRegion {
    /// Strictly inside the tolerance disc (and the heading window when there is one).
    pub fn contains(&self, (x, y, yaw): (f64, f64, f64)) -> bool {
        let inside = (x - self.x).powi(2) + (y - self.y).powi(2) < self.tolerance * self.tolerance;
        inside
            && self
                .heading
                .is_none_or(|h| crate::geom::wrap_angle(yaw - h).abs() <= self.heading_tolerance)
    }
}

/// The planner's configuration, resolved from the scenario (defaults filled in).
#[derive(Resource, Clone, Debug)]
pub struct Params {
    pub algorithm: Algorithm,
    pub particles: usize,
    pub goal_bias: f64,
    pub w_yaw: f64,
    pub friction_mode: FrictionMode,
    pub nominal_friction: f64,
    pub prior: Prior,
    pub cluster_eps: f64,
    pub min_cluster: usize,
    pub p_prune: f64,
    pub goal_fraction: f64,
    pub selection: Selection,
    pub q_floor: f64,
    pub lambda: f64,
    pub mode: Mode,
    pub budget: Budget,
    pub sample_heading: bool,
    /// Sampling area (min_x, min_y, max_x, max_y).
    pub bounds: (f64, f64, f64, f64),
    pub goal: GoalRegion,
    /// Skip the goal test (tree-growth benchmarks).
    pub goal_disabled: bool,
}

impl Params {
    pub fn is_rrt(&self) -> bool {
        self.algorithm == Algorithm::Rrt
    }
}

/// The propagator, as a resource.
#[derive(Resource)]
pub struct Prop<P>(pub P);

/// Node lookup: the k-d index, entity and cost of every node, the largest cost.
#[derive(Resource)]
pub struct Tree {
    pub index: NodeIndex,
    pub entities: Vec<Entity>,
    pub costs: Vec<f64>,
    pub c_max: f64,
    /// (node, action) pairs already extended: simulation is deterministic, so repeating one
    /// would only add a copy of an existing node.
    /// FxHash: one insert per iteration, and nothing here needs a DoS-resistant hash.
    pub tried: rustc_hash::FxHashSet<(u32, [u64; 3])>,
}

/// Master seed of every planner stream.
#[derive(Resource, Clone, Copy, Debug)]
pub struct Seeds {
    pub seed: u64,
}

/// Why planning stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Stop {
    /// A goal node was found (first-solution mode).
    Solved,
    IterationBudget,
    NodeBudget,
    TimeBudget,
}

impl Stop {
    pub fn label(self) -> &'static str {
        match self {
            Stop::Solved => "solved",
            Stop::IterationBudget => "iteration budget",
            Stop::NodeBudget => "node budget",
            Stop::TimeBudget => "time budget",
        }
    }
}

/// Counters of a planning run (all deterministic).
#[derive(Resource, Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    pub iterations: u64,
    pub nodes: u64,
    pub particles_simulated: u64,
    pub simulator_steps: u64,
    /// Selections the probability bias turned down.
    pub rejected_selections: u64,
    /// Extensions whose particles split into more than one child.
    pub cluster_splits: u64,
    /// Extensions whose every particle failed or was dropped.
    pub dead_extensions: u64,
    /// Extensions skipped because that node already had that action.
    pub repeated_actions: u64,
    /// Children below p_prune.
    pub pruned: u64,
    /// Particles that failed (tip-over, stuck, out of map, collision).
    pub failed_particles: u64,
    /// Closest any node mean came to the goal, m, and that node's P_reach.
    pub closest_distance: f64,
    pub closest_p_reach: f64,
}

/// Wall time per stage (not deterministic, so kept apart from [`Stats`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StageTimes {
    pub seconds: [f64; 7],
    pub started: Option<std::time::Instant>,
}

/// Names of the stages, in schedule order.
pub const STAGES: [&str; 7] = ["sample", "select", "steer", "propagate", "cluster", "insert", "goal"];

/// A node created this iteration, for the goal test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewNode {
    pub id: u32,
    pub ln_p: f64,
    pub goal_fraction: f64,
    pub path_length: f64,
    pub mean: (f64, f64, f64),
}

/// What one iteration passes from stage to stage.
#[derive(Resource)]
pub struct Work<S: Send + Sync + 'static> {
    pub rng: Xoshiro256PlusPlus,
    pub target: Option<Target>,
    pub selected: Option<u32>,
    /// Nodes that passed selection, in order (the first is tried first).
    pub candidates: Vec<u32>,
    /// Nodes the bias turned down this iteration.
    pub rejected: Vec<u32>,
    pub action: Option<Action>,
    pub frictions: Vec<f64>,
    pub outcome: Option<Propagation<S>>,
    pub clusters: Vec<Vec<usize>>,
    pub new_nodes: Vec<NewNode>,
    /// Stage times, kept here rather than in a resource of their own: every system already
    /// holds `Work`, and each further system parameter costs a lookup per iteration.
    pub times: StageTimes,
    /// Whether this iteration's stages are timed (one in a few: reading the clock costs).
    pub timed: bool,
}

impl<S: Send + Sync + 'static> Default for Work<S> {
    fn default() -> Self {
        Work {
            rng: Xoshiro256PlusPlus::seed_from_u64(0),
            target: None,
            selected: None,
            candidates: Vec::new(),
            rejected: Vec::new(),
            action: None,
            frictions: Vec::new(),
            outcome: None,
            clusters: Vec::new(),
            new_nodes: Vec::new(),
            times: StageTimes::default(),
            timed: false,
        }
    }
}

/// The best goal node so far and whether planning is over.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct Outcome {
    /// (node id, P_succ, path length).
    pub best: Option<(u32, f64, f64)>,
    pub stop: Option<Stop>,
}
