//! The simulator's one system: it advances every block of the world's batch by its clock's
//! burst of steps, each step through the six stages in order ([`stages::steps`]: control,
//! contact, conformity, traction, integration, detection). A block runs its whole burst before
//! the next one starts: bodies never interact, and its columns stay in the first-level cache
//! through the burst.
//!
//! One system running a burst of steps, not one system per stage run once per step: a step of
//! a 16-body shard is a few microseconds, and bevy_ecs' schedule run, its executor and the
//! systems' query fetches cost about 1.3 k instructions of the 4.1 k a step paid whatever the
//! shard's size. A burst pays them once (docs/BENCHMARKS.md, "Bursts"). The stages stay pure
//! functions over the batch's columns, in one fixed order written once.

use super::components::{Clock, Model};
use super::lanes::{BodyRecords, BodyTerms, ChassisLanes, WheelLanes};
use super::stages;
use bevy_ecs::prelude::*;

/// The simulator's schedule sets.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SimSet {
    /// [`advance_batches`]: each step the stages in order, control (body command -> wheel
    /// speed and steering), contact (hardpoints against the heightmap), conformity (the 6WRB's
    /// joints share the load), traction (suspension and friction-limited tyre forces),
    /// integration (the chassis), detection (failures, the clock).
    Step,
}

/// A block's query: its model, its clock and every column a stage reads or writes.
type Columns<'a> = (
    &'a Model,
    &'a mut Clock,
    &'a mut ChassisLanes,
    &'a mut BodyTerms,
    &'a mut BodyRecords,
    &'a mut WheelLanes,
);

/// [`Clock::burst`] steps of every block.
pub fn advance_batches(mut batches: Query<Columns>) {
    for (model, mut clock, mut chassis, mut terms, mut records, mut wheels) in &mut batches {
        let clock = &mut *clock;
        let burst = clock.burst;
        stages::steps(
            &model.0,
            clock,
            &mut chassis,
            &mut terms,
            &mut records,
            &mut wheels,
            burst,
        );
    }
}
