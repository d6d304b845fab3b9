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
