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

/// The command before a log's first row and after its last.
const STOP: DriveCommand = DriveCommand { v: 0.0, curvature: 0.0 };

/// A world holding one body per track, at rest on its start and friction, stopped.
fn start(model: &Arc<SimModel>, tracks: &[Track]) -> SimWorld {
    let mut world = SimWorld::new(model.clone());
    let states: Vec<BodyState> = tracks
        .iter()
        .map(|t| BodyState::at_rest(model, t.start.0, t.start.1, t.start.2))
        .collect();
    let frictions: Vec<f64> = tracks.iter().map(|t| t.friction).collect();
    world.load(&states, &frictions, STOP);
    world
}

fn replay_batch(model: &Arc<SimModel>, tracks: &[Track]) -> Vec<Residual> {
    let mut world = start(model, tracks);
    let steps = tracks.iter().map(|t| t.commands.len()).max().unwrap_or(0);
    let mut current = vec![STOP; tracks.len()];
    let mut next_check = vec![0usize; tracks.len()];
    let mut sums = vec![0.0f64; tracks.len()];
    let mut ends = vec![0.0f64; tracks.len()];
    // Between the steps where some track is checked or changes its command nothing is read or
    // set, so the world runs there in one burst: the same states as step by step, without the
    // schedule's own cost every step.
    let command_at = |t: &Track, s: usize| t.commands.get(s).copied().unwrap_or(STOP);
    let mut events: Vec<usize> = tracks
        .iter()
        .flat_map(|t| {
            let changes = (0..steps).filter(|&s| command_at(t, s) != if s == 0 { STOP } else { command_at(t, s - 1) });
            t.checks.iter().map(|c| c.0).chain(changes)
        })
        .filter(|&s| s < steps)
        .chain([steps])
        .collect();
    events.sort_unstable();
    events.dedup();
    // Checks at step 0 (none are made: the replay starts on the first row).
    let mut at = 0;
    for s in events {
        world.advance((s - at) as u64);
        at = s;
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
            let cmd = command_at(t, s);
            if cmd != current[i] {
                world.command_body(i, cmd);
                current[i] = cmd;
            }
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::load_scenario;

    /// The replay step by step, checks and commands looked at every step (the loop the bursts
    /// replaced), as the reference the bursts must match to the bit; and whether every body
    /// drove to the end (a failed body no longer obeys its commands).
    fn replay_step_by_step(model: &Arc<SimModel>, tracks: &[Track]) -> (Vec<Residual>, bool) {
        let mut world = start(model, tracks);
        let steps = tracks.iter().map(|t| t.commands.len()).max().unwrap_or(0);
        let mut errors = vec![Vec::new(); tracks.len()];
        for s in 0..=steps {
            for (i, t) in tracks.iter().enumerate() {
                for &(_, x, y) in t.checks.iter().filter(|c| c.0 == s) {
                    let p = world.pose(i);
                    errors[i].push(((p[0] - x).powi(2) + (p[1] - y).powi(2)).sqrt());
                }
            }
            if s == steps {
                break;
            }
            for (i, t) in tracks.iter().enumerate() {
                world.command_body(i, t.commands.get(s).copied().unwrap_or(STOP));
            }
            world.step();
        }
        let residuals = errors
            .iter()
            .map(|e| Residual {
                along: (e.iter().map(|e| e * e).sum::<f64>() / e.len().max(1) as f64).sqrt(),
                endpoint: e.last().copied().unwrap_or(0.0),
            })
            .collect();
        (residuals, world.states().iter().all(|s| s.health.failure.is_none()))
    }

    #[test]
    fn bursts_between_checks_and_command_changes_replay_the_same_bits() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let loaded = load_scenario(&root.join("scenarios/fig2_slope.ron")).unwrap();
        let model = Arc::new(SimModel::from_loaded(&loaded));
        // Tracks of different lengths, commands changing at different steps (one never does,
        // one starts stopped), and checks at step 0, off the 10 Hz grid and at the end.
        let tracks: Vec<Track> = (0..5)
            .map(|i| {
                let steps = 300 + 37 * i;
                let commands = (0..steps)
                    .map(|s| DriveCommand {
                        v: if i == 4 && s < 50 { 0.0 } else { 0.6 },
                        curvature: if i == 3 {
                            0.0
                        } else if (s / (41 + 13 * i)) % 2 == 0 {
                            0.2
                        } else {
                            -0.15
                        },
                    })
                    .collect();
                let checks = [0, 7 + i, 20, 133, steps - 1, steps]
                    .into_iter()
                    .map(|s| (s, 0.01 * s as f64, 0.5))
                    .collect();
                Track {
                    // The benchmark's lanes beside the mound (benches/fit.rs).
                    start: (
                        1.0,
                        if i % 2 == 0 { 2.0 } else { -2.0 } - 0.5 * i as f64,
                        0.05 * i as f64,
                    ),
                    friction: 0.5 + 0.1 * i as f64,
                    commands,
                    checks,
                }
            })
            .collect();
        let bursts = replay_batch(&model, &tracks);
        let (single, survived) = replay_step_by_step(&model, &tracks);
        assert!(survived, "every body drives its whole log");
        assert_eq!(format!("{bursts:?}"), format!("{single:?}"));
        assert!(bursts.iter().all(|r| r.along > 0.0 && r.endpoint > 0.0));
    }
}
