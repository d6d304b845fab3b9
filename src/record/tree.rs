//! The planner's recording system: runs after GoalCheck (never inside a planning stage), looks
//! only at what changed this iteration (`Added<TreeNode>` and the iteration's work record), and
//! logs it on the `iteration` timeline.

use super::{colour, scene::on_ground};
use crate::planner::Propagator;
use crate::planner::components::{
    NodeParticles, Outcome, Params, Particle, Prop, Segment, Stats, Tree, TreeNode, Work,
};
use crate::terrain::Terrain;
use bevy_ecs::prelude::*;
use std::sync::Arc;

/// The recording as a planner resource.
#[derive(Resource)]
pub struct TreeRecording {
    pub rec: rerun::RecordingStream,
    pub terrain: Arc<Terrain>,
}

/// Height of the tree above the ground, m.
const LIFT: f32 = 0.06;

/// Log the nodes, edges and particle clouds added this iteration, the iteration's rejected
/// selections, failed particles and cluster split, and the running statistics.
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
pub fn record_iteration<P: Propagator>(
    out: Res<TreeRecording>,
    stats: Res<Stats>,
    work: Res<Work<P::State>>,
    prop: Res<Prop<P>>,
    params: Res<Params>,
    tree: Res<Tree>,
    outcome: Res<Outcome>,
    added: Query<(&TreeNode, Option<&Segment>, Option<&NodeParticles>), Added<TreeNode>>,
    nodes: Query<&TreeNode>,
    particles: Query<&Particle<P::State>>,
) {
    let rec = &out.rec;
    let t = &out.terrain;
    // The current time is per thread: set it here, in the system that logs.
    rec.set_time_sequence("iteration", stats.iterations as i64);
    let (lo, hi) = params.prior.support();
    let friction_t = |mu: f64| if hi > lo { (mu - lo) / (hi - lo) } else { 0.5 };
    for (node, segment, members) in &added {
        let id = node.id;
        let p_reach = node.ln_p.exp();
        let _ = rec.log(
            format!("tree/nodes/{id}"),
            &rerun::Points3D::new([on_ground(t, node.mean.0, node.mean.1, LIFT)])
                .with_colors([colour::ramp(p_reach)])
                .with_radii([0.05f32])
                .with_labels([format!("node {id}: P_reach {p_reach:.3}, depth {}", node.depth)])
                .with_show_labels(false),
        );
        if let Some(seg) = segment
            && seg.0.len() > 1
        {
            let line: Vec<[f32; 3]> = seg.0.iter().map(|p| on_ground(t, p.0, p.1, LIFT)).collect();
            let _ = rec.log(
                format!("tree/edges/{id}"),
                &rerun::LineStrips3D::new([line])
                    .with_colors([colour::ramp(p_reach)])
                    .with_radii([0.01f32]),
            );
        }
        if let Some(members) = members {
            let (mut pts, mut cols) = (Vec::new(), Vec::new());
            for e in members.iter() {
                if let Ok(p) = particles.get(e) {
                    let (x, y, _) = prop.0.pose(&p.state);
                    pts.push(on_ground(t, x, y, LIFT));
                    cols.push(colour::ramp(friction_t(p.friction)));
                }
            }
            if !pts.is_empty() {
                let _ = rec.log(
                    format!("tree/particles/{id}"),
                    &rerun::Points3D::new(pts).with_colors(cols).with_radii([0.015f32]),
                );
            }
        }
    }
    // This iteration only: what was turned down, what failed, how the batch split.
    let mean_of = |id: u32| {
        tree.entities
            .get(id as usize)
            .and_then(|e| nodes.get(*e).ok())
            .map(|n| on_ground(t, n.mean.0, n.mean.1, LIFT))
    };
    let rejected: Vec<[f32; 3]> = work.rejected.iter().filter_map(|&id| mean_of(id)).collect();
    let _ = rec.log(
        "tree/iteration/rejected",
        &rerun::Points3D::new(rejected)
            .with_colors([colour::REJECTED])
            .with_radii([0.07f32]),
    );
    let failed: Vec<[f32; 3]> = work.outcome.as_ref().map_or_else(Vec::new, |o| {
        o.ends
            .iter()
            .zip(&o.failed)
            .filter(|(_, f)| **f)
            .map(|(s, _)| {
                let (x, y, _) = prop.0.pose(s);
                on_ground(t, x, y, LIFT)
            })
            .collect()
    });
    let _ = rec.log(
        "tree/iteration/failed",
        &rerun::Points3D::new(failed)
            .with_colors([colour::FAILED])
            .with_radii([0.03f32]),
    );
    if work.clusters.len() > 1
        && let Some(sel) = work.selected
    {
        let children: Vec<String> = work.new_nodes.iter().map(|n| n.id.to_string()).collect();
        let _ = rec.log(
            "tree/splits",
            &rerun::TextLog::new(format!(
                "iteration {}: the particles from node {sel} split into {} clusters: nodes {}",
                stats.iterations,
                work.clusters.len(),
                children.join(", ")
            )),
        );
    }
    let _ = rec.log("stats/nodes", &rerun::Scalars::single(stats.nodes as f64));
    let best = outcome.best.map_or(0.0, |b| b.1);
    let _ = rec.log("stats/best_p_succ", &rerun::Scalars::single(best));
    if let Some(started) = work.times.started {
        let s = started.elapsed().as_secs_f64();
        if s > 0.0 {
            let _ = rec.log(
                "stats/iterations_per_second",
                &rerun::Scalars::single(stats.iterations as f64 / s),
            );
        }
    }
}
