//! Fixed actions on a batch of bodies (`prrt simulate`): the bodies start together at rest,
//! each on its own friction, and drive the same sequence of commands. A library call, so a
//! tool or a test runs the same thing the command does.

use super::{BatchRunner, BodyState, SimModel};
use crate::control::DriveCommand;
use crate::rng;
use crate::scenario::Loaded;
use std::sync::Arc;

/// One scripted action: a drive command held for `seconds`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScriptStep {
    pub cmd: DriveCommand,
    pub seconds: f64,
}

/// What a script produced.
#[derive(Clone, Debug, PartialEq)]
pub struct ScriptRun {
    /// Every body's state at the end.
    pub states: Vec<BodyState>,
    /// Per body, when tracks were asked for: (x, y, z, yaw, pitch, roll) after every step.
    pub tracks: Vec<Vec<[f64; 6]>>,
    /// Simulator steps run.
    pub steps: u64,
}

/// The frictions of a batch: `mu` for every body (one body unless `bodies` says more), else
/// `bodies` draws from the scenario's prior (stream (seed, simulate)), else the nominal value.
pub fn batch_frictions(l: &Loaded, mu: Option<f64>, bodies: Option<usize>) -> Vec<f64> {
    let sc = &l.scenario;
    match (mu, bodies) {
        (Some(mu), n) => vec![mu; n.unwrap_or(1)],
        (None, Some(n)) => {
            let mut r = rng::stream(sc.seed, &[rng::purpose::SIMULATE]);
            (0..n).map(|_| sc.friction.prior.sample(&mut r)).collect()
        }
        (None, None) => vec![sc.friction.nominal],
    }
}

/// Run `script` from `start` for every friction, in the current rayon pool (results do not
/// depend on its size).
pub fn run_script(
    model: &Arc<SimModel>,
    start: BodyState,
    frictions: &[f64],
    script: &[ScriptStep],
    tracks: bool,
) -> ScriptRun {
    let mut runner = BatchRunner::new(model.clone());
    let mut states = vec![start; frictions.len()];
    let mut out = vec![Vec::new(); if tracks { frictions.len() } else { 0 }];
    let mut steps = 0;
    for step in script {
        // A failed body does not move again: once every body has failed, nothing is left to run.
        if states.iter().all(|s| s.health.failure.is_some()) {
            break;
        }
        let n = model.steps_for(step.seconds);
        let r = runner.run(&states, frictions, step.cmd, n, tracks.then_some(1));
        for (track, path) in out.iter_mut().zip(&r.paths) {
            track.extend_from_slice(path);
        }
        states = r.states;
        steps += n;
    }
    // A track ends where its body failed (the runner repeats the final pose after that).
    for (track, s) in out.iter_mut().zip(&states) {
        if s.health.failure.is_some() {
            track.truncate(s.health.steps as usize);
        }
    }
    ScriptRun {
        states,
        tracks: out,
        steps,
    }
}

/// How a vehicle fares driving on flat ground: straight at `speed` for 3 s, then a turn at
/// the tightest curvature for 2 s. A vehicle that fails here fails every plan; `check` runs it.
/// Returns the failure and when it happened (s), if any.
pub fn flat_ground_trial(vehicle: &crate::vehicle::VehicleSpec, speed: f64) -> Option<(super::Failure, f64)> {
    let map = crate::terrain::Heightmap::flat(401, 401, (-10.0, -10.0), 0.05);
    let terrain = Arc::new(crate::terrain::Terrain::new(map));
    let model = Arc::new(SimModel::new(vehicle, terrain, Vec::new(), Default::default()));
    let start = BodyState::at_rest(&model, 0.0, 0.0, 0.0);
    let script = [
        ScriptStep {
            cmd: DriveCommand {
                v: speed,
                curvature: 0.0,
            },
            seconds: 3.0,
        },
        ScriptStep {
            cmd: DriveCommand {
                v: speed,
                curvature: vehicle.limits.max_curvature,
            },
            seconds: 2.0,
        },
    ];
    let run = run_script(&model, start, &[TRIAL_FRICTION], &script, false);
    let s = &run.states[0];
    s.health.failure.map(|f| (f, s.health.steps as f64 * model.config.step))
}

/// The trial's ground: a firm, ordinary friction (the question is the vehicle, not the soil).
const TRIAL_FRICTION: f64 = 0.8;
