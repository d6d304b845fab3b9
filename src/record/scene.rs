//! What a recording shows besides the tree: the terrain, the chosen plan, and vehicles moving
//! along simulated or executed trajectories.

use super::{Recorder, colour};
use crate::planner::Plan;
use crate::terrain::Terrain;
use crate::vehicle::VehicleSpec;

/// Most vertices the terrain mesh gets; larger maps are subsampled so the viewer stays fluid.
const MAX_VERTICES: usize = 250_000;
/// Spacing of the friction-layer samples, m.
const FRICTION_SPACING: f64 = 0.25;
/// Height of drawn paths above the ground, m (so they are not hidden in the mesh).
const LIFT: f32 = 0.05;

fn ok(r: rerun::RecordingStreamResult<()>) -> Result<(), String> {
    r.map_err(|e| format!("recording: {e}"))
}

/// A point on the ground at (x, y), lifted by `lift`.
pub(super) fn on_ground(t: &Terrain, x: f64, y: f64, lift: f32) -> [f32; 3] {
    [x as f32, y as f32, t.map.height(x, y) as f32 + lift]
}

/// The terrain as a mesh coloured by height, and the friction layer as points on it coloured
/// by the friction scale (both static: they do not change over time).
pub fn log_terrain(r: &Recorder, t: &Terrain) -> Result<(), String> {
    let m = &t.map;
    let stride = ((m.nx * m.ny) as f64 / MAX_VERTICES as f64).sqrt().ceil().max(1.0) as usize;
    let (cols, rows) = ((m.nx - 1) / stride + 1, (m.ny - 1) / stride + 1);
    let (lo, hi) = m.height_range();
    let span = (hi - lo).max(1e-9);
    let mut positions = Vec::with_capacity(cols * rows);
    let mut colours = Vec::with_capacity(cols * rows);
    for j in 0..rows {
        for i in 0..cols {
            let (x, y) = m.position(i * stride, j * stride);
            let h = m.at(i * stride, j * stride);
            positions.push([x as f32, y as f32, h as f32]);
            colours.push(colour::terrain((h - lo) / span));
        }
    }
    let mut triangles = Vec::with_capacity(2 * (cols - 1) * (rows - 1));
    for j in 0..rows - 1 {
        for i in 0..cols - 1 {
            let a = (j * cols + i) as u32;
            let (b, c, d) = (a + 1, a + cols as u32, a + cols as u32 + 1);
            triangles.push([a, b, d]);
            triangles.push([a, d, c]);
        }
    }
    ok(r.rec.log_static(
        "terrain/height",
        &rerun::Mesh3D::new(positions)
            .with_triangle_indices(triangles)
            .with_vertex_colors(colours),
    ))?;
    let (x0, y0, x1, y1) = m.bounds();
    let (mut pts, mut scales) = (Vec::new(), Vec::new());
    let mut y = y0;
    while y <= y1 {
        let mut x = x0;
        while x <= x1 {
            pts.push(on_ground(t, x, y, 0.01));
            scales.push(t.friction.scale_at(x, y));
            x += FRICTION_SPACING;
        }
        y += FRICTION_SPACING;
    }
    let (smin, smax) = scales
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &s| (a.min(s), b.max(s)));
    // Uniform friction has nothing to show (its dots would only hide the terrain); otherwise
    // only the samples that differ from the commonest scale (the patches) are drawn.
    if smax - smin < 1e-9 {
        return Ok(());
    }
    let base = commonest(&scales);
    let (pts, colours): (Vec<[f32; 3]>, Vec<[u8; 4]>) = pts
        .into_iter()
        .zip(&scales)
        .filter(|(_, s)| (**s - base).abs() > 1e-9)
        .map(|(p, s)| (p, colour::ramp((s - smin) / (smax - smin))))
        .unzip();
    ok(r.rec.log_static(
        "terrain/friction",
        &rerun::Points3D::new(pts).with_colors(colours).with_radii([0.04f32]),
    ))
}

/// The chosen plan: its mean path and nodes, labelled with P_succ. Static, so the finished plan
/// is drawn wherever the time cursor is: a viewer that opens (or screenshots) a recording before
/// it has loaded the last iteration still shows what the planner chose.
pub fn log_plan(r: &Recorder, plan: &Plan, t: &Terrain) -> Result<(), String> {
    r.rec.set_time_sequence("iteration", plan.stats.iterations as i64);
    let path: Vec<[f32; 3]> = plan
        .mean_path
        .iter()
        .map(|p| on_ground(t, p.x, p.y, 2.0 * LIFT))
        .collect();
    let label = format!("{:?} plan, P_succ {:.3}", plan.algorithm, plan.p_succ);
    ok(r.rec.log_static(
        "plan/path",
        &rerun::LineStrips3D::new([path])
            .with_colors([colour::PLAN])
            .with_radii([0.03f32])
            .with_labels([label.clone()]),
    ))?;
    let nodes: Vec<[f32; 3]> = plan
        .nodes
        .iter()
        .map(|n| on_ground(t, n.mean.x, n.mean.y, 2.0 * LIFT))
        .collect();
    let colours: Vec<[u8; 4]> = plan.nodes.iter().map(|n| colour::ramp(n.p_reach)).collect();
    ok(r.rec.log_static(
        "plan/nodes",
        &rerun::Points3D::new(nodes).with_colors(colours).with_radii([0.06f32]),
    ))?;
    ok(r.rec.log_static(
        "plan/summary",
        &rerun::TextDocument::new(format!(
            "{label}\npath length {:.3} m, {} actions, {} iterations, {} nodes",
            plan.path_length,
            plan.actions.len(),
            plan.stats.iterations,
            plan.stats.nodes
        )),
    ))
}

/// A body pose over time: (t, CoM position, orientation quaternion x, y, z, w).
pub type Pose3 = (f64, [f64; 3], [f64; 4]);

/// The chassis box and the wheel cylinders of `v`, as children of `root` (static: they move
/// with the root's transform).
fn log_vehicle(r: &Recorder, root: &str, v: &VehicleSpec) -> Result<(), String> {
    let b = &v.body;
    ok(r.rec.log_static(
        format!("{root}/chassis"),
        &rerun::Boxes3D::from_half_sizes([[(b.length / 2.0) as f32, (b.width / 2.0) as f32, (b.height / 2.0) as f32]])
            .with_colors([[180, 180, 190, 255]]),
    ))?;
    let centres: Vec<[f32; 3]> = v
        .wheels
        .iter()
        .map(|w| [w.x as f32, w.y as f32, -b.com_height as f32])
        .collect();
    // Cylinders run along z; turn them about x so the axle points along y.
    let axle = glam::Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
    ok(r.rec.log_static(
        format!("{root}/wheels"),
        &rerun::Cylinders3D::from_lengths_and_radii([v.wheel.width as f32], [v.wheel.radius as f32])
            .with_centers(centres)
            .with_quaternions([axle])
            .with_colors([[40, 40, 40, 255]]),
    ))
}

/// One vehicle moving along `poses` on the `sim_time` timeline under `root`, with its whole
/// path drawn as a line (static, so it shows beside the plan at every time).
pub fn log_trajectory(
    r: &Recorder,
    root: &str,
    poses: &[Pose3],
    v: &VehicleSpec,
    colour: [u8; 4],
    label: &str,
) -> Result<(), String> {
    log_vehicle(r, &format!("{root}/vehicle"), v)?;
    log_path(r, root, poses, v, colour, label)?;
    for (t, p, q) in poses {
        log_pose(&r.rec, root, *t, p, q)?;
    }
    Ok(())
}

/// The vehicle's pose at plant time `t` on the `sim_time` timeline.
fn log_pose(rec: &rerun::RecordingStream, root: &str, t: f64, p: &[f64; 3], q: &[f64; 4]) -> Result<(), String> {
    rec.set_duration_secs("sim_time", t);
    let q = glam::Quat::from_xyzw(q[0] as f32, q[1] as f32, q[2] as f32, q[3] as f32);
    ok(rec.log(
        format!("{root}/vehicle"),
        &rerun::Transform3D::from_translation_rotation([p[0] as f32, p[1] as f32, p[2] as f32], q),
    ))
}

/// The whole path of a run as one static line with its label.
fn log_path(
    r: &Recorder,
    root: &str,
    poses: &[Pose3],
    v: &VehicleSpec,
    colour: [u8; 4],
    label: &str,
) -> Result<(), String> {
    let line: Vec<[f32; 3]> = poses
        .iter()
        .map(|(_, p, _)| [p[0] as f32, p[1] as f32, (p[2] - v.body.com_height) as f32 + LIFT])
        .collect();
    ok(r.rec.log_static(
        format!("{root}/path"),
        &rerun::LineStrips3D::new([line])
            .with_colors([colour])
            .with_radii([0.02f32])
            .with_labels([label.to_owned()]),
    ))
}

/// The recording of one execution, as a resource of its session.
#[derive(bevy_ecs::prelude::Resource)]
struct ExecutionRecording {
    rec: rerun::RecordingStream,
    root: String,
}

/// Log execution `run` live: an observer of the session's ticks logs the vehicle's pose on
/// `sim_time` as the run goes ([`log_execution_path`] adds the whole path at the end).
pub fn observe_execution<P: crate::plant::Plant + 'static>(
    session: &mut crate::exec::Session<P>,
    r: &Recorder,
    run: usize,
    v: &VehicleSpec,
) -> Result<(), String> {
    let root = format!("execution/run{run}");
    log_vehicle(r, &format!("{root}/vehicle"), v)?;
    session.world_mut().insert_resource(ExecutionRecording {
        rec: r.rec.clone(),
        root,
    });
    session.observe(record_tick);
    Ok(())
}

fn record_tick(out: bevy_ecs::prelude::Res<ExecutionRecording>, sensed: bevy_ecs::prelude::Res<crate::exec::Sensed>) {
    let s = &sensed.0;
    let _ = log_pose(&out.rec, &out.root, s.t, &s.body.0, &s.body.1);
}

/// The path of execution `run`, labelled, once it is over.
pub fn log_execution_path(
    r: &Recorder,
    run: usize,
    poses: &[Pose3],
    v: &VehicleSpec,
    label: &str,
) -> Result<(), String> {
    log_path(r, &format!("execution/run{run}"), poses, v, colour::EXECUTED, label)
}

/// Simulated bodies (`prrt simulate`), one entity per body.
pub fn log_trajectories(r: &Recorder, bodies: &[(Vec<Pose3>, f64)], v: &VehicleSpec) -> Result<(), String> {
    for (i, (poses, mu)) in bodies.iter().enumerate() {
        let c = colour::ramp(i as f64 / bodies.len().max(2) as f64);
        log_trajectory(
            r,
            &format!("simulate/body{i}"),
            poses,
            v,
            c,
            &format!("body {i}, mu {mu:.3}"),
        )?;
    }
    Ok(())
}

/// One execution of a plan (`prrt execute`, experiments).
pub fn log_execution(r: &Recorder, run: usize, poses: &[Pose3], v: &VehicleSpec, label: &str) -> Result<(), String> {
    log_trajectory(r, &format!("execution/run{run}"), poses, v, colour::EXECUTED, label)
}

/// The value most samples share (to 1e-6).
fn commonest(values: &[f64]) -> f64 {
    let mut counts: std::collections::HashMap<i64, (usize, f64)> = std::collections::HashMap::new();
    for &v in values {
        let e = counts.entry((v * 1e6).round() as i64).or_insert((0, v));
        e.0 += 1;
    }
    counts
        .into_iter()
        .max_by_key(|(k, (n, _))| (*n, std::cmp::Reverse(*k)))
        .map_or(1.0, |(_, (_, v))| v)
}
