//! prrt: Particle RRT path planning for rovers on very rough terrain whose friction is uncertain
//! (Melchior, Kwak & Simmons). See `docs/ARCHITECTURE.md` for how the parts fit.

pub mod budget;
pub mod cli;
pub mod clock;
pub mod control;
pub mod diag;
pub mod exec;
pub mod experiments;
pub mod fit;
pub mod geom;
pub mod ipc;
pub mod physics;
pub mod planner;
pub mod plant;
pub mod pool;
pub mod prior;
pub mod progress;
pub mod record;
pub mod rng;
pub mod robot;
pub mod scenario;
pub mod sim;
pub mod source;
pub mod terrain;
pub mod vehicle;
