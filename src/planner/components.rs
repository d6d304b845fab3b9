//! The tree world. Nodes and particles are entities. Each stage of an iteration hands its
//! result to the next through a resource of its own (the target, the chosen node, the
//! extension, the propagated batch, the clusters, the new nodes), carrying on what a later
//! stage needs of an earlier one, so a system takes exactly what it reads and writes, and an
//! observer reads the same resources after the iteration.

use super::index::{NodeIndex, Target};
use super::propagate::Propagation;
use super::steer::Action;
use crate::geom::Pose2;
use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};
use smallvec::SmallVec;

/// A node of the tree: an empirical distribution of rover states (its particles).
#[derive(Component, Clone, Debug, PartialEq)]
pub struct TreeNode {
    /// Index in the nearest-node index (insertion order; the root is 0).
    pub id: u32,
    /// Mean pose, circular mean for the heading.
    pub mean: Pose2,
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
///
/// The tree's links are plain components written by the insert stage, not bevy
/// relationships: the tree only grows (no node or particle is ever re-parented or despawned
/// alone), so the relationship hooks, which queue a command per link to keep both ends in
/// step, bought nothing and cost about 1.7 k instructions per new node, 7 % of a kinematic
/// iteration (docs/BENCHMARKS.md). The insert stage writes both ends in the same step.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct NodeParent(pub Entity);

/// The node's children (cluster splits of one extension are siblings), in insertion order.
/// Inline up to two: most nodes have none or one or two, and a heap block per node was a
/// `malloc` when the node was made and a cache-missing `free` when the tree was dropped.
#[derive(Component, Debug, Default, PartialEq, Eq)]
pub struct NodeChildren(pub SmallVec<[Entity; 2]>);

/// Where the mean path from the parent to this node (for pure pursuit) sits in
/// [`Tree::paths`]: every node's path in one vector, not a vector per node, for the reason
/// [`NodeChildren`] gives. Read it with [`Tree::segment`].
#[derive(Component, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Segment {
    pub start: u32,
    pub len: u32,
}

/// One simulated rover outcome of a node: where it is, the friction that produced it, its
/// weight. Kept apart from the propagator's full state ([`ParticleState`]) so that observers
/// and tools read particles without knowing the propagator.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Particle {
    pub pose: Pose2,
    pub friction: f64,
    /// The model terms it drove on (the vehicle's unless the scenario makes them uncertain).
    pub response: crate::vehicle::Response,
    pub weight: f64,
}

/// The propagator's state of a particle (a full body state for the simulator).
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct ParticleState<S: Send + Sync + 'static>(pub S);

/// The particle's node (a plain link, as [`NodeParent`]).
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct ParticleOf(pub Entity);

/// A node's particles, in the order they were simulated (inline when one, as in RRT).
#[derive(Component, Debug, Default, PartialEq, Eq)]
pub struct NodeParticles(pub SmallVec<[Entity; 1]>);

impl NodeParticles {
    pub fn iter(&self) -> impl ExactSizeIterator<Item = Entity> + '_ {
        self.0.iter().copied()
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
    /// Empty for a propagator whose actions never repeat (`Propagator::repeats_actions`).
    /// FxHash: one insert per iteration, and nothing here needs a DoS-resistant hash.
    pub tried: rustc_hash::FxHashSet<(u32, [u64; 3])>,
    /// Every node's mean path from its parent, one after another ([`Segment`]).
    pub paths: Vec<Pose2>,
}

impl Tree {
    /// A node's mean path from its parent.
    pub fn segment(&self, s: Segment) -> &[Pose2] {
        &self.paths[s.start as usize..(s.start + s.len) as usize]
    }

    /// Append a mean path (`write` appends it to the vector it is given); returns where it sits.
    pub fn push_segment(&mut self, write: impl FnOnce(&mut Vec<Pose2>)) -> Segment {
        let start = self.paths.len();
        write(&mut self.paths);
        Segment {
            start: start as u32,
            len: (self.paths.len() - start) as u32,
        }
    }
}

/// Why planning stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Stop {
    /// A goal node was found (first-solution mode).
    Solved,
    IterationBudget,
    NodeBudget,
    TimeBudget,
    /// A caller's own termination condition ([`super::Termination::Condition`]).
    Condition,
}

impl Stop {
    pub fn label(self) -> &'static str {
        match self {
            Stop::Solved => "solved",
            Stop::IterationBudget => "iteration budget",
            Stop::NodeBudget => "node budget",
            Stop::TimeBudget => "time budget",
            Stop::Condition => "termination condition",
        }
    }
}

/// "3 stuck, 1 keep-out" from (count, label) pairs: most frequent first, then by label.
pub fn counted(mut v: Vec<(u64, &str)>) -> String {
    v.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(b.1)));
    v.iter().map(|(n, l)| format!("{n} {l}")).collect::<Vec<_>>().join(", ")
}

/// Failed particles by kind over a planning run, indexed as [`crate::sim::Failure::ALL`]; kept
/// out of [`Stats`] so plan files stay as they were.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct FailureKinds(pub [u64; 6]);

impl FailureKinds {
    /// Add the counts of `other`, kind by kind.
    pub fn add(&mut self, other: &FailureKinds) {
        for (total, n) in self.0.iter_mut().zip(other.0) {
            *total += n;
        }
    }

    /// The kinds of `failures` counted.
    pub fn of(failures: impl IntoIterator<Item = crate::sim::Failure>) -> Self {
        let mut k = FailureKinds::default();
        for f in failures {
            k.0[f.index()] += 1;
        }
        k
    }

    /// (count, label) of every kind that occurred.
    pub fn counts(&self) -> Vec<(u64, &'static str)> {
        crate::sim::Failure::ALL
            .iter()
            .map(|f| (self.0[f.index()], f.label()))
            .filter(|(n, _)| *n > 0)
            .collect()
    }

    /// "3 stuck, 1 keep-out", most frequent first; empty when nothing failed.
    pub fn summary(&self) -> String {
        counted(self.counts())
    }

    /// The most frequent kind, if any failed.
    pub fn dominant(&self) -> Option<crate::sim::Failure> {
        crate::sim::Failure::ALL
            .iter()
            .copied()
            .filter(|f| self.0[f.index()] > 0)
            .max_by_key(|f| (self.0[f.index()], std::cmp::Reverse(f.index())))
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

/// What this iteration's stages counted. The extension carries it from steer on, and the goal
/// check, the iteration's last stage, adds it into [`Stats`] and [`FailureKinds`]: the
/// counters have one writer (stages hand off data, not a blackboard), and the stages before
/// it look nothing up to count.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Tally {
    pub rejected_selections: u64,
    pub repeated_actions: u64,
    pub particles: u64,
    pub steps: u64,
    pub failed_particles: u64,
    pub failures: FailureKinds,
    pub dead_extensions: u64,
    pub cluster_splits: u64,
    pub pruned: u64,
    pub nodes: u64,
}

impl Stats {
    /// Add an iteration's counts.
    pub fn add(&mut self, t: &Tally) {
        self.rejected_selections += t.rejected_selections;
        self.repeated_actions += t.repeated_actions;
        self.particles_simulated += t.particles;
        self.simulator_steps += t.steps;
        self.failed_particles += t.failed_particles;
        self.dead_extensions += t.dead_extensions;
        self.cluster_splits += t.cluster_splits;
        self.pruned += t.pruned;
        self.nodes += t.nodes;
    }
}

/// Sample's output, piped into select: where the tree grows towards this iteration, and which
/// iteration it is (the later stages' streams are named by it). Each hand-off is the value one
/// stage's system returns and the next one's takes (`In`), carrying on what a later stage or
/// an observer needs of the ones before: a resource would be a world lookup per system and
/// iteration (docs/BENCHMARKS.md).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sampled {
    pub target: Option<Target>,
    pub iteration: u64,
}

/// Select's output, piped into steer: the node that passed the probability bias, and those it
/// turned down; the target and the iteration, carried on.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Selected {
    pub node: Option<u32>,
    pub rejected: Vec<u32>,
    pub target: Option<Target>,
    pub iteration: u64,
}

/// Steer's output, which propagate and cluster pass on to insertion: the node to extend (the
/// selected node, or a near neighbour when the selected node already had that action) with
/// its entity, and the action; the iteration and the counts so far; and, for the record, the
/// target, the node select chose and those the bias turned down.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Extension {
    pub node: Option<u32>,
    pub entity: Option<Entity>,
    pub action: Option<Action>,
    pub iteration: u64,
    pub tally: Tally,
    pub target: Option<Target>,
    pub selected: Option<u32>,
    pub rejected: Vec<u32>,
}

/// Propagate's output beside the extension it passes on: every particle's outcome, its end
/// pose, and the friction and model terms it drove on (its counts of particles, steps and
/// failures are made at insertion). A resource, not a piped value: its vectors are kept from
/// one iteration to the next, so that the loop allocates nothing.
#[derive(Resource)]
pub struct Batch<S: Send + Sync + 'static> {
    pub node: Option<u32>,
    pub frictions: Vec<f64>,
    pub responses: Vec<crate::vehicle::Response>,
    pub poses: Vec<Pose2>,
    pub out: Option<Propagation<S>>,
}

impl<S: Send + Sync + 'static> Default for Batch<S> {
    fn default() -> Self {
        Batch {
            node: None,
            frictions: Vec::new(),
            responses: Vec::new(),
            poses: Vec::new(),
            out: None,
        }
    }
}

/// Cluster's output beside the extension it passes on: the pose of every particle of the
/// batch, which failed, and the clusters of survivors as index lists into the batch (a
/// resource, as [`Batch`] is).
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct Clusters {
    pub poses: Vec<Pose2>,
    pub failed: Vec<bool>,
    pub members: Vec<Vec<usize>>,
}

/// A node created this iteration, for the goal test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewNode {
    pub id: u32,
    pub ln_p: f64,
    pub goal_fraction: f64,
    pub path_length: f64,
    pub mean: Pose2,
}

/// Insert's output, piped into the goal check: the nodes this iteration added, and the
/// extension they grew from with the iteration's counts. The goal check then keeps it as a
/// resource, the record of the last iteration that observers read.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct NewNodes {
    pub nodes: SmallVec<[NewNode; 2]>,
    pub extension: Extension,
}

/// The best goal node so far.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solution {
    pub node: u32,
    pub p_succ: f64,
    pub path_length: f64,
}

impl Solution {
    /// Higher P_succ wins; at equal P_succ the shorter mean path.
    pub fn beats(&self, other: Option<&Solution>) -> bool {
        other.is_none_or(|o| self.p_succ > o.p_succ || (self.p_succ == o.p_succ && self.path_length < o.path_length))
    }
}

/// GoalCheck's output: the best solutions so far, best first. It keeps one unless the plan is
/// chosen by evaluation among several (`planner.candidates`, docs/PLANNER.md): then the runners-up
/// are kept too, since the tree's P_succ ranks them only roughly.
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct Best {
    top: Vec<Solution>,
    keep: usize,
}

impl Default for Best {
    fn default() -> Best {
        Best::new(1)
    }
}

impl Best {
    /// Keep the `keep` best (at least one); the room is reserved here, not during the search.
    pub fn new(keep: usize) -> Best {
        let keep = keep.max(1);
        Best {
            top: Vec::with_capacity(keep + 1),
            keep,
        }
    }

    /// The best solution so far.
    pub fn best(&self) -> Option<&Solution> {
        self.top.first()
    }

    /// The kept solutions, best first.
    pub fn candidates(&self) -> &[Solution] {
        &self.top
    }

    /// Keep `s` if it beats one of the kept (`Solution::beats`; a tie keeps the older).
    pub fn offer(&mut self, s: Solution) {
        let at = self.top.iter().position(|o| s.beats(Some(o))).unwrap_or(self.top.len());
        if at < self.keep {
            self.top.insert(at, s);
            self.top.truncate(self.keep);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_solution_beats_by_probability_then_by_length() {
        let s = |p_succ, path_length| Solution {
            node: 1,
            p_succ,
            path_length,
        };
        assert!(s(0.1, 9.0).beats(None));
        assert!(s(0.6, 9.0).beats(Some(&s(0.5, 1.0))));
        assert!(!s(0.5, 9.0).beats(Some(&s(0.6, 1.0))));
        assert!(s(0.5, 2.0).beats(Some(&s(0.5, 3.0))));
        assert!(!s(0.5, 3.0).beats(Some(&s(0.5, 3.0))), "a tie keeps the older node");
    }

    #[test]
    fn best_keeps_the_top_solutions_in_order() {
        let s = |node, p_succ| Solution {
            node,
            p_succ,
            path_length: 1.0,
        };
        let mut one = Best::new(1);
        let mut three = Best::new(3);
        for x in [s(1, 0.2), s(2, 0.5), s(3, 0.5), s(4, 0.1), s(5, 0.7), s(6, 0.3)] {
            one.offer(x);
            three.offer(x);
        }
        assert_eq!(one.candidates(), &[s(5, 0.7)]);
        let nodes: Vec<u32> = three.candidates().iter().map(|c| c.node).collect();
        assert_eq!(nodes, [5, 2, 3], "best first, a tie after the older");
        assert_eq!(three.best(), Some(&s(5, 0.7)));
        assert_eq!(Best::new(0).best(), None);
    }

    proptest::proptest! {
        /// Against a stable sort of everything offered (better first, the older first at a
        /// tie): the kept list is its first `keep`, whatever the order of arrival.
        #[test]
        fn best_keeps_what_a_stable_sort_puts_first(
            keep in 1usize..6,
            offers in proptest::collection::vec((0u8..5, 0u8..4), 0..40),
        ) {
            let all: Vec<Solution> = offers
                .iter()
                .enumerate()
                .map(|(i, &(p, l))| Solution { node: i as u32, p_succ: p as f64 / 4.0, path_length: l as f64 })
                .collect();
            let mut best = Best::new(keep);
            for s in &all {
                best.offer(*s);
            }
            let mut sorted = all.clone();
            sorted.sort_by(|a, b| {
                b.p_succ.total_cmp(&a.p_succ).then(a.path_length.total_cmp(&b.path_length))
            });
            sorted.truncate(keep);
            proptest::prop_assert_eq!(best.candidates(), &sorted[..]);
        }
    }
}
