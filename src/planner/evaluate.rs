//! An independent check of the chosen plan's odds (docs/PLANNER.md, "Evaluation").
//!
//! The tree's P_succ is the product of cluster fractions along one branch, each from a batch of
//! N particles, and anytime planning keeps the best of many such estimates: the plan it keeps
//! is partly the one whose particles were luckiest, so its P_succ reads high (measured on the
//! physics plant: plans the tree put above 0.8 scored 0.52 to 0.84 on fresh particles).
//! Evaluation replays the plan's actions open loop, as an executor will, on fresh particles
//! drawn from the scenario's priors with a stream of their own, and counts those that end in
//! the goal region without failing: an unbiased estimate of what the user will see, if the
//! model is right.

use super::components::Prop;
use super::config::{Evaluation, GoalRegion, Params};
use super::plan::{Plan, PlanEvaluation};
use super::propagate::{Propagation, Propagator};
use super::steer::Action;
use super::systems::{stage_stream, stream};
use crate::geom::Pose2;
use bevy_ecs::prelude::*;

/// Replay `actions` from rest at `start` on `how.particles` fresh particles (frictions and
/// response terms drawn as pRRT draws them, from `seed`'s stream `lane`); returns how many
/// ended strictly inside `goal` without failing on the way.
pub fn replay<P: Propagator>(
    prop: &mut P,
    how: &Evaluation,
    (seed, lane): (u64, u64),
    start: Pose2,
    actions: &[Action],
    goal: &GoalRegion,
) -> usize {
    let mut rng = stage_stream(seed, lane, 0);
    let root = prop.root(start);
    let mut states = vec![root; how.particles];
    let (mut frictions, mut responses): (Vec<f64>, Vec<_>) = (0..how.particles)
        .map(|_| (how.friction.at_root(&mut rng), how.response.at_root(&mut rng)))
        .unzip();
    let mut out = Propagation::default();
    for action in actions {
        for (mu, r) in frictions.iter_mut().zip(responses.iter_mut()) {
            *mu = how.friction.for_child(*mu, &mut rng);
            *r = how.response.for_child(*r, &mut rng);
        }
        prop.propagate(&states, &frictions, &responses, action, &mut out);
        // Only the survivors drive on.
        let mut k = 0;
        for (i, &failed) in out.failed.iter().enumerate() {
            if !failed {
                (states[k], frictions[k], responses[k]) = (out.ends[i], frictions[i], responses[i]);
                k += 1;
            }
        }
        states.truncate(k);
        frictions.truncate(k);
        responses.truncate(k);
        if k == 0 {
            break;
        }
    }
    states.iter().filter(|s| goal.contains(prop.pose(s))).count()
}

/// Of `plans` (the tree's best first), the one to keep, and its evaluation when the planner's
/// parameters ask for one: `p_succ` becomes the evaluation's, and the tree's estimate is kept
/// beside it. With several candidates, each is replayed on the same particles of the `CHOOSE`
/// stream (common random numbers, so the comparison is not noise against noise) and the one
/// reaching the goal most often wins, the tree's order breaking ties; the winner is then
/// evaluated on the `EVALUATE` stream, since its score on the particles that chose it reads
/// high for the same reason the tree's does.
pub(crate) fn apply<P: Propagator>(world: &mut World, mut plans: Vec<Plan>) -> Plan {
    let params = world.resource::<Params>();
    let Some(how) = params.evaluation.clone() else {
        return plans.swap_remove(0);
    };
    let (seed, goal) = (params.seed, params.goal);
    let mut prop = world.resource_mut::<Prop<P>>();
    let mut score = |p: &Plan, lane| replay(&mut prop.0, &how, (seed, lane), p.start, &p.actions, &goal);
    let mut rank = 0;
    if plans.len() > 1 {
        let mut top = None;
        for (i, p) in plans.iter().enumerate() {
            let s = score(p, stream::CHOOSE);
            if top.is_none_or(|t| s > t) {
                (rank, top) = (i, Some(s));
            }
        }
    }
    let candidates = plans.len();
    let mut plan = plans.swap_remove(rank);
    let e = PlanEvaluation {
        particles: how.particles,
        successes: score(&plan, stream::EVALUATE),
        tree_p_succ: plan.p_succ,
        candidates,
        tree_rank: rank + 1,
    };
    plan.p_succ = e.p_succ();
    plan.evaluation = Some(e);
    plan
}
