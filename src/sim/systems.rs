//! Thin systems over the stages, one per stage, piped in step order (control, contact,
//! conformity, traction, integration, detection) into one system of the [`SimSet::Step`] set,
//! run every step over every batch entity of the world. Piped, the executor runs one system a
//! step, not six: at a few microseconds a step, about 950 instructions of a 16-body step's
//! 23.7 k were the five systems more (docs/BENCHMARKS.md).

use super::components::{Clock, Model};
use super::lanes::{BodyRecords, BodyTerms, ChassisLanes, WheelLanes};
use super::stages::{self, COLLISION_EVERY};
use bevy_ecs::prelude::*;

/// The simulator's schedule sets.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SimSet {
    /// One step, the stages piped: [`apply_control`] (body command -> wheel speed and
    /// steering), [`wheel_contact`] (hardpoints against the heightmap), [`rocker_bogie`] (the
    /// 6WRB's joints share the load), [`wheel_traction`] (suspension and friction-limited tyre
    /// forces), [`integrate_bodies`] (the chassis), [`detect_failures`] (failures, the clock).
    Step,
}

/// Control law, only for bodies whose command changed.
pub fn apply_control(mut batches: Query<(&Model, &mut BodyTerms, &mut WheelLanes)>) {
    for (model, mut terms, mut wheels) in &mut batches {
        stages::control(&model.0, &mut terms, &mut wheels);
    }
}

/// Raw suspension compression of every wheel of a live body.
pub fn wheel_contact(mut batches: Query<(&Model, &ChassisLanes, &mut WheelLanes)>) {
    for (model, chassis, mut wheels) in &mut batches {
        stages::contact(&model.0, chassis, &mut wheels);
    }
}

/// Rocker-bogie conformity: lift wheels so the six springs share the load.
pub fn rocker_bogie(mut batches: Query<(&Model, &ChassisLanes, &mut BodyRecords, &mut WheelLanes)>) {
    for (model, chassis, mut records, mut wheels) in &mut batches {
        stages::conform(&model.0, chassis, &mut records, &mut wheels);
    }
}

/// Suspension load and friction-limited tyre force of every wheel of a live body.
pub fn wheel_traction(mut batches: Query<(&Model, &ChassisLanes, &BodyTerms, &mut WheelLanes)>) {
    for (model, chassis, terms, mut wheels) in &mut batches {
        stages::traction(&model.0, chassis, terms, &mut wheels);
    }
}

/// Integrate every live chassis under its wheels' forces; non-finite results fail the body.
pub fn integrate_bodies(mut batches: Query<(&Model, &mut ChassisLanes, &WheelLanes, &mut BodyRecords)>) {
    for (model, mut chassis, wheels, mut records) in &mut batches {
        stages::integrate(&model.0, &mut chassis, wheels, &mut records);
    }
}

/// Tip-over, leaving the map, collisions and lack of progress; then the clock runs on by the
/// step (one system, not two: at a few microseconds a step, each system's own cost shows).
pub fn detect_failures(mut batches: Query<(&Model, &mut Clock, &mut ChassisLanes, &BodyTerms, &mut BodyRecords)>) {
    for (model, mut clock, mut chassis, terms, mut records) in &mut batches {
        let step = model.0.config.step;
        let t = clock.t + step;
        let collide = clock.steps.is_multiple_of(COLLISION_EVERY);
        stages::detect(&model.0, &mut chassis, terms, &mut records, t, collide);
        clock.steps += 1;
        clock.t = clock.steps as f64 * step;
    }
}
