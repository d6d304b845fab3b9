//! The internal simulator: a fast, exactly reproducible wheel-terrain model on bevy_ecs. A batch
//! of bodies (a Monte Carlo batch, each with its own friction) is stored in blocks of eight, each
//! block an entity whose components are fixed-size columns over its bodies and their wheels
//! ([`lanes`]); one schedule run advances it by a burst of fixed steps, each through the stages in order ([`SimSet::Step`]), every body in
//! lockstep. See `docs/SIMULATOR.md` for the model and its assumptions.

pub mod components;
pub mod lanes;
pub mod model;
pub mod physics;
pub mod reference;
mod runner;
pub mod script;
pub mod stages;
pub mod stuck;
mod systems;
mod world;

pub use components::Failure;
pub use model::{SimModel, VehicleModel};
pub use physics::SLIP_STIFFNESS;
pub use runner::{BatchResult, BatchRunner, ShardTime};
pub use systems::SimSet;
pub use world::{BodyState, MAX_WHEELS, SimWorld, WheelState};
