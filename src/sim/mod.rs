//! The internal simulator: a fast, exactly reproducible wheel-terrain model on bevy_ecs. A body
//! is an entity, each wheel an entity related to it; one schedule run is one fixed step through
//! the ordered sets of [`SimSet`]. Many bodies (a Monte Carlo batch, each with its own friction)
//! step in lockstep. See `docs/SIMULATOR.md` for the model and its assumptions.

pub mod components;
pub mod model;
pub mod physics;
pub mod script;
pub mod stuck;
mod systems;
mod world;

pub use components::Failure;
pub use model::{SimModel, VehicleModel};
pub use physics::SLIP_STIFFNESS;
pub use systems::SimSet;
pub use world::{BatchResult, BatchRunner, BodyState, MAX_WHEELS, SimWorld, WheelState};
