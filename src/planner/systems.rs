//! One planner iteration as thin systems, one per stage of ALGORITHM.md §2, in [`PlanSet`]
//! order. Every random draw of an iteration comes from that iteration's own stream.

use super::cluster::{covariance, mean_pose, single_linkage};
use super::components::*;
use super::index::Target;
use super::propagate::Propagator;
use super::steer::{accept, cost, quality};
use crate::rng;
use crate::scenario::{FrictionMode, Mode, Selection};
use bevy_ecs::prelude::*;
use bevy_ecs::relationship::RelationshipTarget;
use bevy_ecs::spawn::{SpawnIter, SpawnRelated};
use rand::RngExt;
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
    Record,
}

/// Stream tags inside the planner's purpose.
const SAMPLE: u64 = 1;
pub(crate) const ROOT: u64 = 2;

/// Stage times are measured on one iteration in this many and scaled up: reading the clock
/// twice per stage on every iteration cost 5 % of a kinematic-car iteration.
const TIMING_STRIDE: u64 = 16;

fn clock<S: Send + Sync + 'static>(work: &Work<S>) -> Option<Instant> {
    work.timed.then(Instant::now)
}

fn timed(times: &mut StageTimes, stage: usize, t0: Option<Instant>) {
    if let Some(t0) = t0 {
        times.seconds[stage] += TIMING_STRIDE as f64 * t0.elapsed().as_secs_f64();
    }
}

/// Sample a target: the goal with probability `goal_bias`, else uniform over the bounds.
pub fn sample<P: Propagator>(
    params: Res<Params>,
    seeds: Res<Seeds>,
    stats: Res<Stats>,
    mut work: ResMut<Work<P::State>>,
) {
    work.timed = stats.iterations.is_multiple_of(TIMING_STRIDE);
    let t0 = clock(&work);
    let w = &mut *work;
    w.rng = rng::stream(seeds.seed, &[rng::purpose::PLANNER, SAMPLE, stats.iterations]);
    w.selected = None;
    w.rejected.clear();
    w.action = None;
    w.outcome = None;
    w.clusters.clear();
    w.new_nodes.clear();
    let g = &params.goal;
    let (x0, y0, x1, y1) = params.bounds;
    let heading = g.heading.is_some() || params.sample_heading;
    w.target = Some(if w.rng.random::<f64>() < params.goal_bias {
        Target {
            x: g.x,
            y: g.y,
            yaw: g.heading,
        }
    } else {
        let x = x0 + (x1 - x0) * w.rng.random::<f64>();
        let y = y0 + (y1 - y0) * w.rng.random::<f64>();
        let yaw = heading.then(|| std::f64::consts::PI * (2.0 * w.rng.random::<f64>() - 1.0));
        Target { x, y, yaw }
    });
    timed(&mut w.times, 0, t0);
}

/// Nodes tried, nearest first, when the selected node's action would repeat.
const FALLBACKS: usize = 4;

/// Whether node `id` passes the probability bias (always, for RRT).
fn passes(params: &Params, tree: &Tree, id: u32, rng: &mut rand_xoshiro::Xoshiro256PlusPlus) -> bool {
    params.is_rrt()
        || accept(
            quality(tree.costs[id as usize], tree.c_max),
            params.q_floor,
            rng.random::<f64>(),
        )
}

/// Nearest node, then the probability bias (Urmson quality with a floor; RRT has no bias):
/// the Nearest variant tests the nearest node and draws a new target when it fails; KNearest
/// tests the k nearest best quality first, each with its own draw.
pub fn select<P: Propagator>(
    params: Res<Params>,
    tree: Res<Tree>,
    mut stats: ResMut<Stats>,
    mut work: ResMut<Work<P::State>>,
) {
    let t0 = clock(&work);
    let w = &mut *work;
    let Some(target) = w.target else { return };
    w.candidates.clear();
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
            if !params.is_rrt() {
                // Best quality first (ties: nearer, then older).
                let q = |id: u32| quality(tree.costs[id as usize], tree.c_max);
                k_nearest.sort_by(|a, b| q(b.0).total_cmp(&q(a.0)).then(a.1.total_cmp(&b.1)).then(a.0.cmp(&b.0)));
            }
            &k_nearest
        }
    };
    for &(id, _) in cands {
        if passes(&params, &tree, id, &mut w.rng) {
            w.candidates.push(id);
            break;
        }
        w.rejected.push(id);
    }
    if w.candidates.is_empty() {
        stats.rejected_selections += 1;
    }
    w.selected = w.candidates.first().copied();
    timed(&mut w.times, 1, t0);
}

/// The action from the selected node towards the target. When that node already had this
/// action (simulation is deterministic: it would only copy an existing child), the next
/// nearest nodes that pass the bias are tried instead.
pub fn steer<P: Propagator>(
    params: Res<Params>,
    prop: Res<Prop<P>>,
    mut tree: ResMut<Tree>,
    mut stats: ResMut<Stats>,
    mut work: ResMut<Work<P::State>>,
) {
    let t0 = clock(&work);
    let w = &mut *work;
    let (Some(first), Some(target)) = (w.selected.take(), w.target) else {
        return;
    };
    let mut try_node = |id: u32, w: &mut Work<P::State>, tree: &mut Tree| -> bool {
        let Some(a) = prop.0.choose(tree.index.mean(id), &target, &mut w.rng) else {
            return false;
        };
        if tree.tried.insert((id, [a.v.to_bits(), a.curvature.to_bits(), a.steps])) {
            w.selected = Some(id);
            w.action = Some(a);
            return true;
        }
        stats.repeated_actions += 1;
        false
    };
    if !try_node(first, w, &mut tree) {
        for (id, _) in tree.index.k_nearest(&target, 1 + FALLBACKS) {
            if id != first && passes(&params, &tree, id, &mut w.rng) && try_node(id, w, &mut tree) {
                break;
            }
        }
    }
    timed(&mut w.times, 2, t0);
}

/// Monte Carlo propagation: N start particles by systematic resampling of the node's
/// particles, each with its friction (inherited per lineage, or redrawn per extension).
#[allow(clippy::too_many_arguments)]
pub fn propagate<P: Propagator>(
    params: Res<Params>,
    mut prop: ResMut<Prop<P>>,
    tree: Res<Tree>,
    nodes: Query<&NodeParticles>,
    particles: Query<&Particle<P::State>>,
    mut stats: ResMut<Stats>,
    mut work: ResMut<Work<P::State>>,
) {
    let t0 = clock(&work);
    let w = &mut *work;
    let (Some(id), Some(action)) = (w.selected, w.action) else {
        return;
    };
    let Ok(list) = nodes.get(tree.entities[id as usize]) else {
        return;
    };
    let pool: Vec<&Particle<P::State>> = list.iter().filter_map(|e| particles.get(e).ok()).collect();
    if pool.is_empty() {
        return;
    }
    let n = params.particles;
    let total: f64 = pool.iter().map(|p| p.weight).sum();
    let u0 = w.rng.random::<f64>() / n as f64;
    let (mut acc, mut j) = (pool[0].weight / total, 0);
    let mut starts = Vec::with_capacity(n);
    w.frictions.clear();
    for i in 0..n {
        let u = u0 + i as f64 / n as f64;
        while u > acc && j + 1 < pool.len() {
            j += 1;
            acc += pool[j].weight / total;
        }
        starts.push(pool[j].state);
        let mu = match (params.is_rrt(), params.friction_mode) {
            (true, _) => params.nominal_friction,
            (false, FrictionMode::PerLineage) => pool[j].friction,
            (false, FrictionMode::PerExtension) => params.prior.sample(&mut w.rng),
        };
        w.frictions.push(mu);
    }
    let out = prop.0.propagate(&starts, &w.frictions, &action);
    stats.particles_simulated += n as u64;
    stats.simulator_steps += out.sim_steps;
    stats.failed_particles += out.failed.iter().filter(|f| **f).count() as u64;
    w.outcome = Some(out);
    timed(&mut w.times, 3, t0);
}

/// Cluster the surviving end states (RRT: its single particle, if it survived).
pub fn cluster<P: Propagator>(params: Res<Params>, prop: Res<Prop<P>>, mut work: ResMut<Work<P::State>>) {
    let t0 = clock(&work);
    let w = &mut *work;
    let Some(out) = &w.outcome else { return };
    let alive: Vec<usize> = (0..out.ends.len()).filter(|&i| !out.failed[i]).collect();
    w.clusters = if params.is_rrt() {
        if alive.is_empty() { vec![] } else { vec![alive] }
    } else {
        let pts: Vec<(f64, f64, f64)> = alive.iter().map(|&i| prop.0.pose(&out.ends[i])).collect();
        single_linkage(&pts, params.cluster_eps, params.w_yaw, params.min_cluster)
            .into_iter()
            .map(|c| c.into_iter().map(|k| alive[k]).collect())
            .collect()
    };
    timed(&mut w.times, 4, t0);
}

/// Turn each cluster into a child node: P_reach in log space, pruning, mean and covariance,
/// the mean path, and the share of its mass inside the goal.
#[allow(clippy::too_many_arguments)]
pub fn insert<P: Propagator>(
    mut commands: Commands,
    params: Res<Params>,
    prop: Res<Prop<P>>,
    mut tree: ResMut<Tree>,
    nodes: Query<&TreeNode>,
    mut stats: ResMut<Stats>,
    mut work: ResMut<Work<P::State>>,
) {
    let t0 = clock(&work);
    let w = &mut *work;
    let (Some(id), Some(out)) = (w.selected, &w.outcome) else {
        return;
    };
    let parent_entity = tree.entities[id as usize];
    let Ok(parent) = nodes.get(parent_entity) else { return };
    let n = out.ends.len() as f64;
    if w.clusters.is_empty() {
        stats.dead_extensions += 1;
    }
    if w.clusters.len() > 1 {
        stats.cluster_splits += 1;
    }
    for members in &w.clusters {
        let weights = vec![1.0; members.len()];
        let ln_p = parent.ln_p + (members.len() as f64 / n).ln();
        if ln_p.exp() < params.p_prune {
            stats.pruned += 1;
            continue;
        }
        let poses: Vec<(f64, f64, f64)> = members.iter().map(|&i| prop.0.pose(&out.ends[i])).collect();
        let mean = mean_pose(&poses, &weights);
        let cov = covariance(&poses, &weights, mean);
        let segment = mean_segment(members.iter().map(|&i| &out.paths[i]));
        let mut prev = (parent.mean.0, parent.mean.1);
        let mut length = 0.0;
        for p in &segment {
            length += ((p.0 - prev.0).powi(2) + (p.1 - prev.1).powi(2)).sqrt();
            prev = (p.0, p.1);
        }
        let inside = poses.iter().filter(|p| params.goal.contains(**p)).count();
        let node = TreeNode {
            id: tree.index.len() as u32,
            mean,
            cov,
            ln_p,
            depth: parent.depth + 1,
            path_length: parent.path_length + length,
            action: Some(out.action),
            goal_fraction: inside as f64 / members.len() as f64,
        };
        let c = cost(ln_p, &cov, params.lambda);
        let new = NewNode {
            id: node.id,
            ln_p,
            goal_fraction: node.goal_fraction,
            path_length: node.path_length,
            mean,
        };
        let particles: Vec<Particle<P::State>> = members
            .iter()
            .map(|&i| Particle {
                state: out.ends[i],
                friction: w.frictions[i],
                weight: 1.0,
            })
            .collect();
        // The node is spawned with its particles in one bundle, so it never changes archetype
        // when they are linked to it.
        let entity = commands
            .spawn((
                node,
                NodeParent(parent_entity),
                Segment(segment),
                NodeParticles::spawn(SpawnIter(particles.into_iter())),
            ))
            .id();
        tree.index.add(mean);
        tree.entities.push(entity);
        tree.costs.push(c);
        tree.c_max = tree.c_max.max(c);
        stats.nodes += 1;
        w.new_nodes.push(new);
    }
    timed(&mut w.times, 5, t0);
}

/// Point-wise mean of particle tracks (circular mean of the heading).
fn mean_segment<'a>(paths: impl Iterator<Item = &'a Vec<(f64, f64, f64)>>) -> Vec<(f64, f64, f64)> {
    let paths: Vec<&Vec<(f64, f64, f64)>> = paths.collect();
    if let [one] = paths.as_slice() {
        return one.iter().map(|&p| mean_pose(&[p], &[1.0])).collect();
    }
    let len = paths.iter().map(|p| p.len()).min().unwrap_or(0);
    let weights = vec![1.0; paths.len()];
    let mut pts = Vec::with_capacity(paths.len());
    (0..len)
        .map(|k| {
            pts.clear();
            pts.extend(paths.iter().map(|p| p[k]));
            mean_pose(&pts, &weights)
        })
        .collect()
}

/// Goal test of the new nodes, best solution bookkeeping and the budgets.
pub fn goal_check<P: Propagator>(
    params: Res<Params>,
    tree: Res<Tree>,
    mut stats: ResMut<Stats>,
    mut outcome: ResMut<Outcome>,
    mut work: ResMut<Work<P::State>>,
) {
    let t0 = clock(&work);
    let g = &params.goal;
    for node in &work.new_nodes {
        let d = ((node.mean.0 - g.x).powi(2) + (node.mean.1 - g.y).powi(2)).sqrt();
        if d < stats.closest_distance {
            stats.closest_distance = d;
            stats.closest_p_reach = node.ln_p.exp();
        }
        if params.goal_disabled || node.goal_fraction < params.goal_fraction {
            continue;
        }
        let p_succ = node.ln_p.exp() * node.goal_fraction;
        let better = match outcome.best {
            None => true,
            Some((_, p, len)) => p_succ > p || (p_succ == p && node.path_length < len),
        };
        if better {
            outcome.best = Some((node.id, p_succ, node.path_length));
        }
    }
    stats.iterations += 1;
    let b = &params.budget;
    outcome.stop = if params.mode == Mode::FirstSolution && outcome.best.is_some() {
        Some(Stop::Solved)
    } else if b.iterations.is_some_and(|n| stats.iterations >= n) {
        Some(Stop::IterationBudget)
    } else if b.nodes.is_some_and(|n| tree.index.len() as u64 >= n) {
        Some(Stop::NodeBudget)
    } else if let (Some(s), Some(start)) = (b.seconds, work.times.started) {
        (start.elapsed().as_secs_f64() >= s).then_some(Stop::TimeBudget)
    } else {
        None
    };
    timed(&mut work.times, 6, t0);
}
