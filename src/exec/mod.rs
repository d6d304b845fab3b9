//! Executing a plan on a plant. For now: open-loop replay of the action sequence on the
//! internal simulator (the execution issue adds the physics plant and pure pursuit).

use crate::control::DriveCommand;
use crate::planner::Plan;
use crate::sim::{BodyState, Failure, SimModel, SimWorld};
use std::sync::Arc;

/// How an execution ended.
#[derive(Clone, Debug, PartialEq)]
pub struct Execution {
    /// Final (x, y, yaw).
    pub end: (f64, f64, f64),
    /// Distance from the plan's final mean position, m.
    pub endpoint_error: f64,
    /// `endpoint_error` / start-goal distance.
    pub scaled_error: f64,
    /// Ended within the goal tolerance.
    pub success: bool,
    pub failure: Option<Failure>,
    /// (t, x, y, yaw) after every action step.
    pub trajectory: Vec<(f64, f64, f64, f64)>,
}

/// Replay `plan`'s actions open loop from its start with the true friction `mu`.
pub fn open_loop(model: &Arc<SimModel>, plan: &Plan, mu: f64) -> Execution {
    let mut world = SimWorld::new(model.clone());
    let start = BodyState::at_rest(model, plan.start.0, plan.start.1, plan.start.2);
    world.load(&[start], &[mu], DriveCommand { v: 0.0, curvature: 0.0 });
    let mut trajectory = Vec::new();
    let dt = model.config.step;
    let mut t = 0.0;
    for a in &plan.actions {
        world.command(DriveCommand {
            v: a.v,
            curvature: a.curvature,
        });
        for _ in 0..a.steps {
            world.step();
            t += dt;
            let p = world.pose(0);
            trajectory.push((t, p[0], p[1], p[3]));
        }
    }
    let s = world.state(0);
    let p = s.pose();
    let end = (p[0], p[1], p[3]);
    let planned = plan.end();
    let endpoint_error = ((end.0 - planned.0).powi(2) + (end.1 - planned.1).powi(2)).sqrt();
    let distance = ((plan.goal.0 - plan.start.0).powi(2) + (plan.goal.1 - plan.start.1).powi(2)).sqrt();
    let success = ((end.0 - plan.goal.0).powi(2) + (end.1 - plan.goal.1).powi(2)).sqrt() < plan.goal.2;
    Execution {
        end,
        endpoint_error,
        scaled_error: endpoint_error / distance.max(1e-9),
        success,
        failure: s.health.failure,
        trajectory,
    }
}
