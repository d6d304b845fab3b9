//! Replaying logs on the internal simulator: each log's commands from its first measured pose,
//! on its friction, and the planar error against the measured poses. Logs of one terrain are
//! bodies of one batched world (bodies never interact), and batches run in parallel.

use crate::control::DriveCommand;
use crate::exec::log::Log;
use crate::sim::{BodyState, SimModel, SimWorld};
use rayon::prelude::*;
use std::sync::Arc;

/// How often the replay is compared with the log, s: 10 Hz, the rate odometry usually has.
pub const CHECK_EVERY: f64 = 0.1;
/// Bodies per batched world: enough to amortise a step's scheduling, small enough to spread
/// over the cores.
const BATCH: usize = 8;

/// A log in the simulator's time: the command in force at each step, and where the vehicle
/// was measured at the check instants.
#[derive(Clone, Debug)]
pub struct Track {
    pub start: (f64, f64, f64),
    pub friction: f64,
    pub commands: Vec<DriveCommand>,
    /// (step after which to compare, measured x, y); the last is the log's last row.
    pub checks: Vec<(usize, f64, f64)>,
}

impl Track {
    /// `log` resampled at the simulator step `dt`, on `friction`.
    pub fn of(log: &Log, friction: f64, dt: f64) -> Track {
        let rows = &log.rows;
        let t0 = rows[0].t;
        let last = rows[rows.len() - 1].t - t0;
        let steps = (last / dt).round() as usize;
        let mut commands = Vec::with_capacity(steps);
        let mut k = 0;
        for s in 0..steps {
            let t = s as f64 * dt + 1e-9;
            while k + 1 < rows.len() && rows[k + 1].t - t0 <= t {
                k += 1;
            }
            commands.push(DriveCommand {
                v: rows[k].v,
                curvature: rows[k].curvature,
            });
        }
        let mut checks = Vec::new();
        let mut next = CHECK_EVERY;
        for r in &rows[1..] {
            let t = r.t - t0;
            if t + 1e-9 >= next || std::ptr::eq(r, &rows[rows.len() - 1]) {
                checks.push((((t / dt).round() as usize).min(steps), r.x, r.y));
                next = (t / CHECK_EVERY).floor() * CHECK_EVERY + CHECK_EVERY;
            }
        }
        Track {
            start: (rows[0].x, rows[0].y, rows[0].yaw),
            friction,
            commands,
            checks,
        }
    }
}

/// How far a replay strayed from its log.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Residual {
    /// RMS planar error over the check instants, m (the along-track error).
    pub along: f64,
    /// Planar error at the log's last sample, m.
    pub endpoint: f64,
}

/// Replay `tracks` on `model`, one residual per track in order.
pub fn replay(model: &Arc<SimModel>, tracks: &[Track]) -> Vec<Residual> {
    let batches: Vec<&[Track]> = tracks.chunks(BATCH).collect();
    batches
        .par_iter()
        .map(|b| replay_batch(model, b))
        .collect::<Vec<_>>()
        .concat()
}

fn replay_batch(model: &Arc<SimModel>, tracks: &[Track]) -> Vec<Residual> {
    let mut world = SimWorld::new(model.clone());
    let states: Vec<BodyState> = tracks
        .iter()
        .map(|t| BodyState::at_rest(model, t.start.0, t.start.1, t.start.2))
        .collect();
    let frictions: Vec<f64> = tracks.iter().map(|t| t.friction).collect();
    let stop = DriveCommand { v: 0.0, curvature: 0.0 };
    world.load(&states, &frictions, stop);
    let steps = tracks.iter().map(|t| t.commands.len()).max().unwrap_or(0);
    let mut current = vec![stop; tracks.len()];
    let mut next_check = vec![0usize; tracks.len()];
    let mut sums = vec![0.0f64; tracks.len()];
    let mut ends = vec![0.0f64; tracks.len()];
    // Checks at step 0 (none are made: the replay starts on the first row).
    for s in 0..=steps {
        for (i, t) in tracks.iter().enumerate() {
            while next_check[i] < t.checks.len() && t.checks[next_check[i]].0 == s {
                let (_, x, y) = t.checks[next_check[i]];
                let p = world.pose(i);
                let e = ((p[0] - x).powi(2) + (p[1] - y).powi(2)).sqrt();
                sums[i] += e * e;
                ends[i] = e;
                next_check[i] += 1;
            }
        }
        if s == steps {
            break;
        }
        for (i, t) in tracks.iter().enumerate() {
            let cmd = t.commands.get(s).copied().unwrap_or(stop);
            if cmd != current[i] {
                world.command_body(i, cmd);
                current[i] = cmd;
            }
        }
        world.step();
    }
    tracks
        .iter()
        .enumerate()
        .map(|(i, t)| Residual {
            along: (sums[i] / t.checks.len().max(1) as f64).sqrt(),
            endpoint: ends[i],
        })
        .collect()
}

/// Mean of each residual term over `rs`.
pub fn mean(rs: &[Residual]) -> Residual {
    let n = rs.len().max(1) as f64;
    Residual {
        along: rs.iter().map(|r| r.along).sum::<f64>() / n,
        endpoint: rs.iter().map(|r| r.endpoint).sum::<f64>() / n,
    }
}
