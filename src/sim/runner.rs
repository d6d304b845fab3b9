//! A runner that splits a batch over worker threads, one [`SimWorld`] each, with results
//! independent of the split, since bodies never interact.

use super::lanes::BLOCK;
use super::model::SimModel;
use super::world::{BodyState, SimWorld};
use crate::control::DriveCommand;
use crate::vehicle::Response;
use rayon::prelude::*;
use std::sync::Arc;
use std::time::Instant;

/// An unrecorded batch run stops early when every body has failed; it looks this often, steps.
const LOOK_FOR_SURVIVORS_EVERY: u64 = 32;

/// What a batch run returns: end states and, when asked, each body's pose track.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BatchResult {
    pub states: Vec<BodyState>,
    /// Per body: (x, y, z, yaw, pitch, roll) after every `record_every` steps and after the last.
    pub paths: Vec<Vec<[f64; 6]>>,
}

/// Runs batches over worker threads: the batch is cut into one contiguous shard per thread of
/// the current rayon pool (fewer where whole blocks need fewer), each shard in its own world.
pub struct BatchRunner {
    model: Arc<SimModel>,
    worlds: Vec<SimWorld>,
    shards: Vec<ShardTime>,
}

/// How long one shard of the last run took on its worker: the wall time, and the time the
/// worker thread was on a CPU. Side by side with the other shards, a shard that takes longer
/// than it does alone while its CPU time stays equal to its wall time was not kept waiting by
/// us but ran on a slower CPU (`prrt bench --only threads`, docs/BENCHMARKS.md). Reading the
/// clocks costs about 2 us a shard, a few thousandths of a pRRT extension's batch.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShardTime {
    pub bodies: usize,
    pub wall_seconds: f64,
    pub cpu_seconds: f64,
    /// The pool worker that ran it: two shards on one worker ran one after the other.
    pub worker: Option<usize>,
    /// The CPU it started on.
    pub cpu: Option<usize>,
}

impl BatchRunner {
    pub fn new(model: Arc<SimModel>) -> BatchRunner {
        BatchRunner {
            model,
            worlds: Vec::new(),
            shards: Vec::new(),
        }
    }

    pub fn model(&self) -> &Arc<SimModel> {
        &self.model
    }

    /// Each shard's times in the last run, in shard order.
    pub fn last_shards(&self) -> &[ShardTime] {
        &self.shards
    }

    /// Simulate every state with its friction under `cmd` for `steps` steps, recording poses
    /// every `record_every` steps when given.
    pub fn run(
        &mut self,
        states: &[BodyState],
        frictions: &[f64],
        cmd: DriveCommand,
        steps: u64,
        record_every: Option<u64>,
    ) -> BatchResult {
        self.run_drawn(states, frictions, &[], cmd, steps, record_every)
    }

    /// [`run`](Self::run) with each body's own response terms; bodies past the end of
    /// `responses` (all of them when it is empty) get the vehicle's, as in
    /// [`SimWorld::load_drawn`].
    ///
    /// # Panics
    /// If `frictions` does not hold one friction per state: a shorter list would silently
    /// drop bodies from the batch.
    pub fn run_drawn(
        &mut self,
        states: &[BodyState],
        frictions: &[f64],
        responses: &[Response],
        cmd: DriveCommand,
        steps: u64,
        record_every: Option<u64>,
    ) -> BatchResult {
        assert_eq!(
            frictions.len(),
            states.len(),
            "BatchRunner::run_drawn: one friction per state"
        );
        let threads = rayon::current_num_threads().max(1).min(states.len().max(1));
        while self.worlds.len() < threads {
            self.worlds.push(SimWorld::new(self.model.clone()));
        }
        // Shards of whole blocks where an equal cut would leave a padded block in each
        // (`lanes::BLOCK`): the slowest shard is the same size either way, and fewer lanes run.
        // 32 bodies on three workers: 16 + 16, not 11 + 11 + 10 padded to 16 each.
        let chunk = states.len().div_ceil(threads).next_multiple_of(BLOCK).max(1);
        let shards: Vec<(&[BodyState], &[f64], &[Response])> = states
            .chunks(chunk)
            .zip(frictions.chunks(chunk))
            .enumerate()
            .map(|(k, (s, f))| {
                (
                    s,
                    f,
                    // The shard's part of `responses`: short or empty past its end.
                    responses
                        .get(k * chunk..)
                        .map_or(&[][..], |r| &r[..r.len().min(s.len())]),
                )
            })
            .collect();
        let results: Vec<(BatchResult, ShardTime)> = self.worlds[..shards.len()]
            .par_iter_mut()
            .zip(shards.par_iter())
            .map(|(world, &(s, f, r))| {
                let (wall, cpu, on) = (
                    Instant::now(),
                    crate::clock::thread_cpu_seconds(),
                    crate::clock::current_cpu(),
                );
                world.load_drawn(s, f, r, cmd);
                let mut paths = vec![Vec::new(); if record_every.is_some() { world.len() } else { 0 }];
                // In bursts up to the next pose to record or, unrecorded, to the next look for a
                // batch with no body left: failed bodies cost little, but none need run on.
                let stride = record_every.map_or(LOOK_FOR_SURVIVORS_EVERY, |every| every.max(1));
                let mut done = 0;
                while done < steps {
                    let burst = stride.min(steps - done);
                    world.advance(burst);
                    done += burst;
                    if record_every.is_some() {
                        for (i, p) in paths.iter_mut().enumerate() {
                            p.push(world.pose(i));
                        }
                    } else if world.all_failed() {
                        break;
                    }
                }
                let result = BatchResult {
                    states: world.states(),
                    paths,
                };
                let time = ShardTime {
                    bodies: s.len(),
                    wall_seconds: wall.elapsed().as_secs_f64(),
                    cpu_seconds: crate::clock::thread_cpu_seconds() - cpu,
                    worker: rayon::current_thread_index(),
                    cpu: on,
                };
                (result, time)
            })
            .collect();
        let mut out = BatchResult::default();
        self.shards.clear();
        for (r, time) in results {
            out.states.extend(r.states);
            out.paths.extend(r.paths);
            self.shards.push(time);
        }
        out
    }
}
