//! The planner: pRRT and RRT as one bevy_ecs schedule (ALGORITHM.md).

pub mod index;
