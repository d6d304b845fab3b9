//! Executing a plan on a [`Plant`]: open-loop replay of the action sequence, or pure pursuit
//! (Coulter 1992) on the plan's mean path, both at a control rate. Metrics follow
//! ALGORITHM.md §6.

mod pursuit;

pub use pursuit::{Pursuit, pursuit_curvature};

use crate::control::DriveCommand;
use crate::planner::Plan;
use crate::plant::{InternalPlant, Plant};
use crate::sim::{Failure, SimModel};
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
    /// Ended strictly within the goal tolerance.
    pub success: bool,
    pub failure: Option<Failure>,
    /// (t, x, y, yaw) at the start and after every control cycle (open loop: every simulator step).
    pub trajectory: Vec<(f64, f64, f64, f64)>,
    /// The chassis in 3D at the same instants: (t, CoM position, orientation x, y, z, w).
    pub poses: Vec<(f64, [f64; 3], [f64; 4])>,
    /// Plant time, s.
    pub sim_seconds: f64,
}

/// What a run records after each step or control cycle.
#[derive(Default)]
struct Trace {
    trajectory: Vec<(f64, f64, f64, f64)>,
    poses: Vec<(f64, [f64; 3], [f64; 4])>,
}

impl Trace {
    fn push(&mut self, s: &crate::plant::PlantState) {
        self.trajectory.push((s.t, s.pose.0, s.pose.1, s.pose.2));
        self.poses.push((s.t, s.body.0, s.body.1));
    }
}

fn finish(plan: &Plan, plant: &dyn Plant, trace: Trace) -> Execution {
    let s = plant.state();
    let planned = plan.end();
    let endpoint_error = ((s.pose.0 - planned.0).powi(2) + (s.pose.1 - planned.1).powi(2)).sqrt();
    let distance = ((plan.goal.0 - plan.start.0).powi(2) + (plan.goal.1 - plan.start.1).powi(2)).sqrt();
    let success = ((s.pose.0 - plan.goal.0).powi(2) + (s.pose.1 - plan.goal.1).powi(2)).sqrt() < plan.goal.2;
    Execution {
        end: s.pose,
        endpoint_error,
        scaled_error: endpoint_error / distance.max(1e-9),
        success: success && s.failure.is_none(),
        failure: s.failure,
        trajectory: trace.trajectory,
        poses: trace.poses,
        sim_seconds: s.t,
    }
}

/// Replay `plan`'s actions on `plant` from the plan's start with true friction `mu`.
pub fn run_open_loop(plant: &mut dyn Plant, plan: &Plan, mu: f64) -> Execution {
    plant.start(plan.start, mu);
    let mut trace = Trace::default();
    trace.push(&plant.state());
    for a in &plan.actions {
        plant.command(DriveCommand {
            v: a.v,
            curvature: a.curvature,
        });
        for _ in 0..a.steps {
            let s = plant.advance(plan.step_seconds);
            trace.push(&s);
        }
    }
    plant.command(DriveCommand { v: 0.0, curvature: 0.0 });
    finish(plan, plant, trace)
}

/// Track `plan`'s mean path with pure pursuit at `rate_hz`, lookahead `lookahead` (m), the
/// planned speed; stops at the path end (or after twice the planned duration).
pub fn run_pure_pursuit(
    plant: &mut dyn Plant,
    plan: &Plan,
    mu: f64,
    lookahead: f64,
    rate_hz: f64,
    max_curvature: f64,
) -> Execution {
    plant.start(plan.start, mu);
    let speed = plan.actions.first().map_or(0.0, |a| a.v);
    let mut pursuit = Pursuit::new(&plan.mean_path, lookahead);
    let period = 1.0 / rate_hz;
    let limit = 2.0 * plan.duration() + 5.0;
    let mut trace = Trace::default();
    let mut s = plant.state();
    trace.push(&s);
    while s.t < limit && s.failure.is_none() {
        let Some(k) = pursuit.curvature(s.pose, max_curvature) else {
            break;
        };
        plant.command(DriveCommand { v: speed, curvature: k });
        s = plant.advance(period);
        trace.push(&s);
    }
    plant.command(DriveCommand { v: 0.0, curvature: 0.0 });
    finish(plan, plant, trace)
}

/// Open-loop replay on the internal simulator (the planner's own model).
pub fn open_loop(model: &Arc<SimModel>, plan: &Plan, mu: f64) -> Execution {
    run_open_loop(&mut InternalPlant::new(model.clone()), plan, mu)
}
