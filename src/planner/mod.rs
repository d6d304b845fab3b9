//! The planner: pRRT and RRT as one bevy_ecs schedule (ALGORITHM.md, docs/PLANNER.md). Tree
//! nodes and particles are entities; one iteration is one run of a schedule whose ordered
//! sets are Sample -> Select -> Steer -> Propagate -> Cluster -> Insert -> GoalCheck, each
//! handing its result to the next through a resource of its own. RRT is the same schedule
//! configured with one particle, the nominal friction, no clustering and no bias.
//!
//! [`Planner`] is the object to build on: `Planner::new(scenario, overrides)`, attach
//! observers with [`Planner::observe`], then [`Planner::solve`] against a [`Termination`].

pub mod cluster;
pub mod components;
pub mod config;
pub mod evaluate;
pub mod export;
pub mod index;
pub mod kinematic;
mod plan;
pub mod propagate;
pub mod solver;
pub mod stages;
pub mod steer;
mod systems;
pub mod termination;
pub mod timing;

pub use components::{Best, FailureKinds, Solution, Stats, Stop};
pub use config::{Bias, Clustering, Evaluation, FrictionSource, GoalRegion, Overrides, Params};
pub use plan::{MAX_CURVATURE, MAX_PLAN_SECONDS, MAX_SPEED, Plan, PlanEvaluation, PlanGoal, PlanNode, Timing};
pub use propagate::{Dynamic, Propagation, Propagator};
pub use solver::{Outcome, Planner, plan};
pub use steer::Action;
pub use termination::{Progress, Termination};
pub use timing::{PlanSet, StageClock, StageTimes};
