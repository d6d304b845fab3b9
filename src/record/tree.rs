//! The planner's recording observer: attached to a [`Planner`] from here (the planner knows
//! nothing of recording), it runs after the stages, never inside one, looks only at what
//! changed this iteration (`Added<TreeNode>`, the iteration's record and its clusters) and
//! logs it on the `iteration` timeline.

use super::{Recorder, colour, scene::on_ground};
use crate::planner::components::{Best, Clusters, NewNodes, NodeParticles, Particle, Segment, Stats, Tree, TreeNode};
use crate::planner::{Params, Planner};
use crate::terrain::Terrain;
use bevy_ecs::prelude::*;
use std::sync::Arc;
use std::time::Instant;

/// The recording as a planner resource.
#[derive(Resource)]
pub struct TreeRecording {
    pub rec: rerun::RecordingStream,
    pub terrain: Arc<Terrain>,
    /// When recording began, for the iteration rate.
    pub started: Instant,
}

/// Log the planner's growth into `recorder` (the plan is the same with or without).
pub fn attach(planner: &mut Planner, recorder: &Recorder, terrain: &Terrain) {
    planner.world_mut().insert_resource(TreeRecording {
        rec: recorder.rec.clone(),
        terrain: Arc::new(terrain.clone()),
        started: Instant::now(),
    });
    planner.observe(record_iteration);
}

/// Height of the tree above the ground, m.
const LIFT: f32 = 0.06;

/// Particle radius on screen, UI points.
const PARTICLE_UI_RADIUS: f32 = 2.5;

/// Log the nodes, edges and particle clouds added this iteration, the iteration's rejected
/// selections, failed particles and cluster split, and the running statistics.
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn record_iteration(
    out: Res<TreeRecording>,
    stats: Res<Stats>,
    params: Res<Params>,
    tree: Res<Tree>,
    clusters: Res<Clusters>,
    new: Res<NewNodes>,
    best: Res<Best>,
    added: Query<(&TreeNode, Option<&Segment>, Option<&NodeParticles>), Added<TreeNode>>,
    nodes: Query<&TreeNode>,
    particles: Query<&Particle>,
) {
    let rec = &out.rec;
    let t = &out.terrain;
    // The current time is per thread: set it here, in the system that logs.
    rec.set_time_sequence("iteration", stats.iterations as i64);
    let (lo, hi) = params.friction.support();
    let friction_t = |mu: f64| if hi > lo { (mu - lo) / (hi - lo) } else { 0.5 };
    for (node, segment, members) in &added {
        let id = node.id;
        let p_reach = node.ln_p.exp();
        let _ = rec.log(
            format!("tree/nodes/{id}"),
            &rerun::Points3D::new([on_ground(t, node.mean.x, node.mean.y, LIFT)])
                .with_colors([colour::ramp(p_reach)])
                .with_radii([0.05f32])
                .with_labels([format!("node {id}: P_reach {p_reach:.3}, depth {}", node.depth)])
                .with_show_labels(false),
        );
        if let Some(&seg) = segment
            && seg.len > 1
        {
            let line: Vec<[f32; 3]> = tree.segment(seg).iter().map(|p| on_ground(t, p.x, p.y, LIFT)).collect();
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
                    pts.push(on_ground(t, p.pose.x, p.pose.y, LIFT));
                    cols.push(colour::ramp(friction_t(p.friction)));
                }
            }
            if !pts.is_empty() {
                let _ = rec.log(
                    format!("tree/particles/{id}"),
                    // In screen points: a cloud a few centimetres across stays visible at the
                    // default camera on a map tens of metres wide.
                    &rerun::Points3D::new(pts)
                        .with_colors(cols)
                        .with_radii([rerun::components::Radius::new_ui_points(PARTICLE_UI_RADIUS)]),
                );
            }
        }
    }
    // This iteration only: what was turned down, what failed, how the batch split.
    let mean_of = |id: u32| {
        tree.entities
            .get(id as usize)
            .and_then(|e| nodes.get(*e).ok())
            .map(|n| on_ground(t, n.mean.x, n.mean.y, LIFT))
    };
    let rejected: Vec<[f32; 3]> = new.extension.rejected.iter().filter_map(|&id| mean_of(id)).collect();
    let _ = rec.log(
        "tree/iteration/rejected",
        &rerun::Points3D::new(rejected)
            .with_colors([colour::REJECTED])
            .with_radii([0.07f32]),
    );
    let failed: Vec<[f32; 3]> = clusters
        .poses
        .iter()
        .zip(&clusters.failed)
        .filter(|(_, f)| **f)
        .map(|(p, _)| on_ground(t, p.x, p.y, LIFT))
        .collect();
    let _ = rec.log(
        "tree/iteration/failed",
        &rerun::Points3D::new(failed)
            .with_colors([colour::FAILED])
            .with_radii([0.03f32]),
    );
    if clusters.members.len() > 1
        && let Some(sel) = new.extension.node
    {
        let children: Vec<String> = new.nodes.iter().map(|n| n.id.to_string()).collect();
        let _ = rec.log(
            "tree/splits",
            &rerun::TextLog::new(format!(
                "iteration {}: the particles from node {sel} split into {} clusters: nodes {}",
                stats.iterations,
                clusters.members.len(),
                children.join(", ")
            )),
        );
    }
    let _ = rec.log("stats/nodes", &rerun::Scalars::single(stats.nodes as f64));
    let best = best.best().map_or(0.0, |b| b.p_succ);
    let _ = rec.log("stats/best_p_succ", &rerun::Scalars::single(best));
    let s = out.started.elapsed().as_secs_f64();
    if s > 0.0 {
        let _ = rec.log(
            "stats/iterations_per_second",
            &rerun::Scalars::single(stats.iterations as f64 / s),
        );
    }
}
