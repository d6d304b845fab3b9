//! One planner iteration as thin systems, one per stage of ALGORITHM.md §2, piped in
//! [`PlanSet::STAGES`] order: each takes the previous stage's output (`In`) and returns its own
//! (the Monte Carlo batch and its clusters, whose vectors are kept between iterations, are
//! resources beside it). Each that draws random numbers draws from its own stream `(seed,
//! stage, iteration)`, so an extra draw in one stage never moves another's.

use super::cluster::{covariance, mean_pose, single_linkage};
use super::components::*;
use super::config::{Bias, Clustering, Config};
use super::propagate::{Propagation, Propagator};
use super::stages::{mean_segment, sample_target, segment_length, systematic_resample};
use super::steer::{accept, cost, quality};
use crate::geom::Pose2;
use crate::rng;
use crate::scenario::Selection;
use bevy_ecs::entity::EntityAllocator;
use bevy_ecs::prelude::*;
use rand::RngExt;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::timing::{ClockHandle, Lap, PlanSet};

/// Stream tags inside the planner's purpose, one per stage that draws.
pub(crate) mod stream {
    pub const SAMPLE: u64 = 1;
    pub const ROOT: u64 = 2;
    pub const SELECT: u64 = 3;
    pub const STEER: u64 = 4;
    pub const PROPAGATE: u64 = 5;
    /// The chosen plan's evaluation (`super::evaluate`), after the search.
    pub const EVALUATE: u64 = 6;
    /// The comparison of candidate plans by evaluation (`super::evaluate::choose`): a stream
    /// apart from `EVALUATE`, so the chosen plan's odds come from particles that did not choose it.
    pub const CHOOSE: u64 = 7;
}

/// The stream of `stage` in iteration `iteration` of the planner seeded `seed`.
pub fn stage_stream(seed: u64, stage: u64, iteration: u64) -> Xoshiro256PlusPlus {
    rng::stream(seed, &[rng::purpose::PLANNER, stage, iteration])
}

/// Sample a target: the goal with probability `goal_bias`, else uniform over the bounds.
pub fn sample(params: Local<Config>, stats: Res<Stats>, clock: Local<ClockHandle>) -> Sampled {
    clock.0.begin(stats.iterations);
    let _lap = Lap::new(&clock.0, PlanSet::Sample);
    let mut rng = stage_stream(params.seed, stream::SAMPLE, stats.iterations);
    let heading = params.goal.heading.is_some() || params.sample_heading;
    Sampled {
        target: Some(sample_target(
            &mut rng,
            &params.goal,
            params.goal_bias,
            params.goal_sampling,
            params.bounds,
            heading,
        )),
        iteration: stats.iterations,
    }
}

/// Nodes tried, nearest first, when the selected node's action would repeat.
const FALLBACKS: usize = 4;

/// Whether node `id` passes the probability bias; `draw` gives the uniform draw, called only
/// when the bias needs one.
fn passes(bias: Bias, tree: &Tree, id: u32, draw: &mut impl FnMut() -> f64) -> bool {
    match bias {
        Bias::None => true,
        Bias::Quality { q_floor, .. } => accept(quality(tree.costs[id as usize], tree.c_max), q_floor, draw()),
    }
}

/// Nearest node, then the probability bias (Urmson quality with a floor): the Nearest variant
/// tests the nearest node only; KNearest tests the k nearest best quality first, each with its
/// own draw. A target whose every candidate is turned down is counted by the steer stage.
pub fn select(In(sampled): In<Sampled>, params: Local<Config>, tree: Res<Tree>, clock: Local<ClockHandle>) -> Selected {
    let _lap = Lap::new(&clock.0, PlanSet::Select);
    let mut out = Selected {
        node: None,
        rejected: Vec::new(),
        target: sampled.target,
        iteration: sampled.iteration,
    };
    let Some(target) = sampled.target else { return out };
    // The stream is seeded on its first draw: without a bias (RRT) the stage draws nothing.
    let mut rng = None;
    let iteration = sampled.iteration;
    let mut draw = || {
        rng.get_or_insert_with(|| stage_stream(params.seed, stream::SELECT, iteration))
            .random::<f64>()
    };
    // The nearest alone needs no vector (the planner's usual case).
    let nearest;
    let mut k_nearest;
    let cands: &[(u32, f64)] = match params.selection {
        Selection::Nearest => {
            nearest = tree.index.nearest(&target);
            nearest.as_slice()
        }
        Selection::KNearest { k } => {
            k_nearest = tree.index.k_nearest(&target, k);
            if params.bias != Bias::None {
                // Best quality first (ties: nearer, then older).
                let q = |id: u32| quality(tree.costs[id as usize], tree.c_max);
                k_nearest.sort_by(|a, b| q(b.0).total_cmp(&q(a.0)).then(a.1.total_cmp(&b.1)).then(a.0.cmp(&b.0)));
            }
            &k_nearest
        }
    };
    for &(id, _) in cands {
        if passes(params.bias, &tree, id, &mut draw) {
            out.node = Some(id);
            break;
        }
        out.rejected.push(id);
    }
    out
}

/// The action from the selected node towards the target. When that node already had this
/// action (simulation is deterministic: it would only copy an existing child), the next
/// nearest nodes that pass the bias are tried instead. Counts the selections turned down.
pub fn steer<P: Propagator>(
    In(selected): In<Selected>,
    params: Local<Config>,
    prop: Res<Prop<P>>,
    mut tree: ResMut<Tree>,
    clock: Local<ClockHandle>,
) -> Extension {
    let _lap = Lap::new(&clock.0, PlanSet::Steer);
    let mut out = Extension {
        iteration: selected.iteration,
        target: selected.target,
        selected: selected.node,
        rejected: selected.rejected,
        ..Default::default()
    };
    let Some(target) = selected.target else { return out };
    let Some(first) = selected.node else {
        out.tally.rejected_selections = 1;
        return out;
    };
    let mut rng = stage_stream(params.seed, stream::STEER, selected.iteration);
    let try_node = |id: u32, rng: &mut Xoshiro256PlusPlus, tree: &mut Tree, out: &mut Extension| -> bool {
        let Some(a) = prop.0.choose(tree.index.mean(id), &target, rng) else {
            return false;
        };
        if !prop.0.repeats_actions() || tree.tried.insert((id, [a.v.to_bits(), a.curvature.to_bits(), a.steps])) {
            out.node = Some(id);
            out.entity = Some(tree.entities[id as usize]);
            out.action = Some(a);
            return true;
        }
        out.tally.repeated_actions += 1;
        false
    };
    if !try_node(first, &mut rng, &mut tree, &mut out) {
        for (id, _) in tree.index.k_nearest(&target, 1 + FALLBACKS) {
            if id != first
                && passes(params.bias, &tree, id, &mut || rng.random::<f64>())
                && try_node(id, &mut rng, &mut tree, &mut out)
            {
                break;
            }
        }
    }
    out
}

/// What propagation keeps between iterations so that it allocates nothing in the usual case:
/// the node's particles (each looked up once: in a large tree every lookup is a few cache
/// misses) and their weights, the start states, and the vectors of the last batch.
pub struct PropagateScratch<S> {
    pool: Vec<Pooled<S>>,
    weights: Vec<f64>,
    starts: Vec<S>,
    spare: Propagation<S>,
}

/// A pooled particle: what a child drawn from it inherits.
struct Pooled<S> {
    state: S,
    friction: f64,
    response: crate::vehicle::Response,
}

impl<S> Default for PropagateScratch<S> {
    fn default() -> Self {
        PropagateScratch {
            pool: Vec::new(),
            weights: Vec::new(),
            starts: Vec::new(),
            spare: Propagation::default(),
        }
    }
}

/// Monte Carlo propagation: N start particles by systematic resampling of the node's
/// particles, each with its friction from the friction source; the end poses. Passes the
/// extension on.
#[allow(clippy::too_many_arguments)]
pub fn propagate<P: Propagator>(
    In(ext): In<Extension>,
    params: Local<Config>,
    mut prop: ResMut<Prop<P>>,
    nodes: Query<&NodeParticles>,
    particles: Query<(&Particle, &ParticleState<P::State>)>,
    mut out: ResMut<Batch<P::State>>,
    mut scratch: Local<PropagateScratch<P::State>>,
    clock: Local<ClockHandle>,
) -> Extension {
    let _lap = Lap::new(&clock.0, PlanSet::Propagate);
    let PropagateScratch {
        pool,
        weights,
        starts,
        spare,
    } = &mut *scratch;
    out.node = None;
    // The last batch's vectors are kept for this one (the planner's loop allocates little).
    if let Some(last) = out.out.take() {
        *spare = last;
    }
    out.frictions.clear();
    out.responses.clear();
    out.poses.clear();
    let (Some(id), Some(entity), Some(action)) = (ext.node, ext.entity, ext.action) else {
        return ext;
    };
    let Ok(list) = nodes.get(entity) else {
        return ext;
    };
    pool.clear();
    weights.clear();
    for e in list.iter() {
        if let Ok((p, s)) = particles.get(e) {
            pool.push(Pooled {
                state: s.0,
                friction: p.friction,
                response: p.response,
            });
            weights.push(p.weight);
        }
    }
    if pool.is_empty() {
        return ext;
    }
    let n = params.particles;
    let mut rng = stage_stream(params.seed, stream::PROPAGATE, ext.iteration);
    let u0 = rng.random::<f64>() / n as f64;
    starts.clear();
    for j in systematic_resample(weights, n, u0) {
        let p = &pool[j];
        starts.push(p.state);
        let mu = params.friction.for_child(p.friction, &mut rng);
        out.frictions.push(mu);
        let r = params.response.for_child(p.response, &mut rng);
        out.responses.push(r);
    }
    let mut res = std::mem::take(spare);
    prop.0
        .propagate(starts, &out.frictions, &out.responses, &action, &mut res);
    out.poses.extend(res.ends.iter().map(|s| prop.0.pose(s)));
    out.node = Some(id);
    out.out = Some(res);
    ext
}

/// Cluster the surviving end states (without clustering: all survivors in one). Passes the
/// extension on.
pub fn cluster<P: Propagator>(
    In(ext): In<Extension>,
    params: Local<Config>,
    batch: Res<Batch<P::State>>,
    mut out: ResMut<Clusters>,
    (mut alive, mut spare): (Local<Vec<usize>>, Local<Vec<usize>>),
    clock: Local<ClockHandle>,
) -> Extension {
    let _lap = Lap::new(&clock.0, PlanSet::Cluster);
    out.poses.clear();
    out.failed.clear();
    let Some(res) = &batch.out else {
        out.members.clear();
        return ext;
    };
    out.poses.extend_from_slice(&batch.poses);
    out.failed.extend_from_slice(&res.failed);
    alive.clear();
    alive.extend((0..res.ends.len()).filter(|&i| !res.failed[i]));
    out.members = match params.clustering {
        Clustering::None => {
            // One cluster of every survivor (none without one), in the last iteration's vector;
            // an iteration without one keeps it aside, so that the next allocates nothing.
            let mut members = std::mem::take(&mut out.members);
            if members.is_empty() {
                members.push(std::mem::take(&mut *spare));
            }
            members[0].clear();
            members[0].extend_from_slice(&alive);
            if alive.is_empty() {
                *spare = members.pop().unwrap_or_default();
            }
            members
        }
        Clustering::SingleLinkage { eps, min_size } => {
            let pts: Vec<Pose2> = alive.iter().map(|&i| out.poses[i]).collect();
            single_linkage(&pts, eps, params.w_yaw, min_size)
                .into_iter()
                .map(|c| c.into_iter().map(|k| alive[k]).collect())
                .collect()
        }
    };
    ext
}

/// Insertion's working vectors, kept between iterations: a cluster's weights and end poses,
/// and room for the mean path's points.
#[derive(Default)]
pub struct Scratch {
    weights: Vec<f64>,
    poses: Vec<Pose2>,
    track: Vec<Pose2>,
}

/// Turn each cluster into a child node: P_reach in log space, pruning, mean and covariance,
/// the mean path, and the share of its mass inside the goal. Counts the batch's particles,
/// steps and failures, and the nodes, into the extension's tally.
#[allow(clippy::too_many_arguments)]
pub fn insert<P: Propagator>(
    In(extension): In<Extension>,
    mut commands: Commands,
    entities: &EntityAllocator,
    params: Local<Config>,
    batch: Res<Batch<P::State>>,
    clusters: Res<Clusters>,
    mut tree: ResMut<Tree>,
    mut nodes: Query<(&TreeNode, &mut NodeChildren)>,
    mut scratch: Local<Scratch>,
    clock: Local<ClockHandle>,
) -> NewNodes {
    let _lap = Lap::new(&clock.0, PlanSet::Insert);
    let mut out = NewNodes {
        nodes: Default::default(),
        extension,
    };
    let (Some(id), Some(res)) = (batch.node, &batch.out) else {
        return out;
    };
    let NewNodes { nodes: new, extension } = &mut out;
    let tally = &mut extension.tally;
    tally.particles = res.ends.len() as u64;
    tally.steps = res.sim_steps;
    tally.failed_particles = res.failed.iter().filter(|f| **f).count() as u64;
    tally.failures = FailureKinds(res.failures);
    let parent_entity = tree.entities[id as usize];
    let Ok((parent, mut siblings)) = nodes.get_mut(parent_entity) else {
        return out;
    };
    let n = res.ends.len() as f64;
    tally.dead_extensions = clusters.members.is_empty() as u64;
    tally.cluster_splits = (clusters.members.len() > 1) as u64;
    let lambda = match params.bias {
        Bias::Quality { lambda, .. } => lambda,
        Bias::None => 0.0,
    };
    let Scratch { weights, poses, track } = &mut *scratch;
    for members in &clusters.members {
        weights.clear();
        weights.resize(members.len(), 1.0);
        let ln_p = parent.ln_p + (members.len() as f64 / n).ln();
        if ln_p.exp() < params.p_prune {
            tally.pruned += 1;
            continue;
        }
        poses.clear();
        poses.extend(members.iter().map(|&i| clusters.poses[i]));
        let mean = mean_pose(poses, weights);
        let cov = covariance(poses, weights, mean);
        let segment = tree.push_segment(|out| mean_segment(&res.paths, members, weights, track, out));
        let length = segment_length(parent.mean, tree.segment(segment));
        let inside = poses.iter().filter(|p| params.goal.contains(**p)).count();
        let node = TreeNode {
            id: tree.index.len() as u32,
            mean,
            cov,
            ln_p,
            depth: parent.depth + 1,
            path_length: parent.path_length + length,
            action: Some(res.action),
            goal_fraction: inside as f64 / members.len() as f64,
        };
        let c = cost(ln_p, &cov, lambda);
        new.push(NewNode {
            id: node.id,
            ln_p,
            goal_fraction: node.goal_fraction,
            path_length: node.path_length,
            mean,
        });
        // The node's entity is taken first so that its particles can name it, and the node is
        // spawned with its particles' list and its (empty) list of children in one bundle: it
        // never changes archetype.
        let entity = entities.alloc();
        let particles = members
            .iter()
            .map(|&i| {
                let p = Particle {
                    pose: clusters.poses[i],
                    friction: batch.frictions[i],
                    response: batch.responses[i],
                    weight: 1.0,
                };
                commands.spawn((p, ParticleState(res.ends[i]), ParticleOf(entity))).id()
            })
            .collect();
        let bundle = (
            node,
            NodeParent(parent_entity),
            NodeChildren::default(),
            segment,
            NodeParticles(particles),
        );
        commands.queue(move |world: &mut World| world.spawn_at(entity, bundle).map(|_| ()));
        siblings.0.push(entity);
        tree.index.add(mean);
        tree.entities.push(entity);
        tree.costs.push(c);
        tree.c_max = tree.c_max.max(c);
        tally.nodes += 1;
    }
    out
}

/// Goal test of the new nodes and the best solution so far; adds the iteration's counts, and
/// keeps the insertion's output as the record of the iteration for observers.
pub fn goal_check(
    In(new): In<NewNodes>,
    params: Local<Config>,
    mut stats: ResMut<Stats>,
    mut kinds: ResMut<FailureKinds>,
    mut best: ResMut<Best>,
    mut record: ResMut<NewNodes>,
    clock: Local<ClockHandle>,
) {
    let _lap = Lap::new(&clock.0, PlanSet::GoalCheck);
    let g = &params.goal;
    for node in &new.nodes {
        let d = g.distance(node.mean);
        if d < stats.closest_distance {
            stats.closest_distance = d;
            stats.closest_p_reach = node.ln_p.exp();
        }
        if params.goal_disabled || node.goal_fraction < params.goal_fraction {
            continue;
        }
        let s = Solution {
            node: node.id,
            p_succ: node.ln_p.exp() * node.goal_fraction,
            path_length: node.path_length,
        };
        best.offer(s);
    }
    let tally = &new.extension.tally;
    stats.add(tally);
    kinds.add(&tally.failures);
    stats.iterations += 1;
    *record = new;
}
