//! Executing a plan on a [`Plant`]: open-loop replay of the action sequence, or pure pursuit
//! (Coulter 1992) on the plan's mean path, both at a control rate, as a staged schedule
//! ([`schedule`]: Sense -> Control -> Actuate -> Observe). Metrics follow ALGORITHM.md §6.

pub mod log;
mod pursuit;
pub mod schedule;

pub use pursuit::{Pursuit, pursuit_curvature};
pub use schedule::{ExecSet, Law, Sensed, Session};

use crate::control::DriveCommand;
use crate::geom::Pose2;
use crate::planner::Plan;
use crate::plant::{InternalPlant, Plant, PlantError, Simulated};
use crate::scenario::{ExecMode, ExecutionConfig};
use crate::sim::{Failure, SimModel};
use crate::vehicle::VehicleSpec;
use bevy_ecs::prelude::*;
use std::sync::Arc;

/// How an execution ended.
#[derive(Clone, Debug, PartialEq)]
pub struct Execution {
    /// Final pose.
    pub end: Pose2,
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
    /// The command (v, curvature) in force from each `trajectory` instant to the next: with
    /// the trajectory, the data a model is fitted to (`log`).
    pub commands: Vec<(f64, f64)>,
    /// Plant time, s.
    pub sim_seconds: f64,
}

/// A run the plant broke off (a robot's link lost, an interrupt): why, and the execution up
/// to that moment (never a success).
#[derive(Debug)]
pub struct Aborted {
    pub error: PlantError,
    pub partial: Execution,
}

/// An execution, or the plant's error and the execution up to it (boxed: an error carries a
/// whole trace).
pub type ExecResult = Result<Execution, Box<Aborted>>;

/// What a run records after each step or control cycle: the observer every session has.
#[derive(Resource, Default)]
struct Trace {
    trajectory: Vec<(f64, f64, f64, f64)>,
    poses: Vec<(f64, [f64; 3], [f64; 4])>,
    commands: Vec<(f64, f64)>,
    /// The last command sent (a plant keeps it until the next).
    current: (f64, f64),
}

fn record_trace(sensed: Res<Sensed>, cmd: Res<schedule::Command>, mut trace: ResMut<Trace>) {
    let s = &sensed.0;
    if let Some(c) = cmd.send {
        trace.current = (c.v, c.curvature);
    }
    // A plant whose vehicle failed stops its clock; the schedule runs on to the plan's end,
    // but the trace (and so a log) ends where the vehicle did.
    if trace.trajectory.last().is_some_and(|l| l.0 >= s.t) {
        return;
    }
    trace.trajectory.push((s.t, s.pose.x, s.pose.y, s.pose.yaw));
    trace.poses.push((s.t, s.body.0, s.body.1));
    let current = trace.current;
    trace.commands.push(current);
}

fn finish(plan: &Plan, plant: &dyn Plant, trace: Trace, broke: Option<&PlantError>) -> Execution {
    let s = plant.state();
    let planned = plan.end();
    let endpoint_error = s.pose.distance(&planned);
    let distance = plan.start.distance_to(plan.goal.x, plan.goal.y);
    let success = s.pose.distance_to(plan.goal.x, plan.goal.y) < plan.goal.tolerance;
    Execution {
        end: s.pose,
        endpoint_error,
        scaled_error: endpoint_error / distance.max(1e-9),
        success: success && s.failure.is_none() && broke.is_none(),
        failure: s.failure,
        trajectory: trace.trajectory,
        poses: trace.poses,
        commands: trace.commands,
        sim_seconds: s.t,
    }
}

/// Run `law` on `plant` (set up by the caller) from the plan's start as a [`Session`], with
/// the trace as its observer; the vehicle is stopped at the end whatever happened. The plant
/// comes back for the next run.
pub fn execute<P: Plant + 'static>(plant: P, plan: &Plan, law: Law) -> (P, ExecResult) {
    execute_observed(plant, plan, law, |_| {})
}

/// [`execute`], with more observers attached to the session by `attach` (a recorder).
pub fn execute_observed<P: Plant + 'static>(
    mut plant: P,
    plan: &Plan,
    law: Law,
    attach: impl FnOnce(&mut Session<P>),
) -> (P, ExecResult) {
    let (mut plant, trace, fault) = match plant.start(plan.start) {
        Err(e) => (plant, Trace::default(), Some(e)),
        Ok(()) => {
            let mut session = Session::new(plant, law);
            session.world_mut().init_resource::<Trace>();
            session.observe(record_trace);
            attach(&mut session);
            let (plant, fault, trace) = session.run_with::<Trace>();
            (plant, trace, fault)
        }
    };
    // A second error changes nothing about the first.
    let stopped = plant.command(DriveCommand { v: 0.0, curvature: 0.0 });
    let r = match fault.map_or(stopped, Err) {
        Ok(()) => Ok(finish(plan, &plant, trace, None)),
        Err(error) => {
            let partial = finish(plan, &plant, trace, Some(&error));
            Err(Box::new(Aborted { error, partial }))
        }
    };
    (plant, r)
}

/// Replay `plan`'s actions on `plant` (set up by the caller) from the plan's start.
pub fn run_open_loop<P: Plant + 'static>(plant: P, plan: &Plan) -> (P, ExecResult) {
    execute(plant, plan, Law::open_loop(plan))
}

/// Track `plan`'s mean path with pure pursuit at `rate_hz`, lookahead `lookahead` (m), the
/// planned speed; stops at the path end (or after twice the planned duration).
pub fn run_pure_pursuit<P: Plant + 'static>(
    plant: P,
    plan: &Plan,
    lookahead: f64,
    rate_hz: f64,
    max_curvature: f64,
) -> (P, ExecResult) {
    execute(plant, plan, Law::pure_pursuit(plan, lookahead, rate_hz, max_curvature))
}

/// Open-loop replay on the internal simulator (the planner's own model) at friction `mu`.
pub fn open_loop(model: &Arc<SimModel>, plan: &Plan, mu: f64) -> Execution {
    // The internal simulator cannot lose a link: an abort would still be a failed run.
    run_open_loop(InternalPlant::on(model.clone(), mu), plan)
        .1
        .unwrap_or_else(|a| a.partial)
}

/// How a plan is executed, resolved once from the scenario's `execution` section, the vehicle
/// that executes and any command-line overrides: the one place the defaults live.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Executor {
    pub mode: ExecMode,
    /// Pure-pursuit lookahead, m.
    pub lookahead: f64,
    /// Control rate, Hz.
    pub rate_hz: f64,
    /// The executing vehicle's largest curvature, 1/m (pure pursuit clamps to it).
    pub max_curvature: f64,
}

/// Command-line overrides of the `execution` section.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ExecOverrides {
    pub mode: Option<ExecMode>,
    pub lookahead: Option<f64>,
    pub rate_hz: Option<f64>,
}

/// Control rates an executor accepts, Hz: below, one cycle outlasts any plan; above, the
/// cycles outnumber any plant's steps (and a run's trace would grow without bound).
pub const MIN_RATE_HZ: f64 = 0.1;
pub const MAX_RATE_HZ: f64 = 1000.0;
/// Largest pure-pursuit lookahead, m (longer than any map prrt plans on).
pub const MAX_LOOKAHEAD: f64 = 1000.0;

/// The lookahead when neither the scenario nor the user gives one: 1.5 vehicle lengths.
pub fn default_lookahead(vehicle: &VehicleSpec) -> f64 {
    1.5 * vehicle.body.length
}

impl Executor {
    /// Resolve; an invalid value is returned as (the flag or field that set it, why).
    pub fn resolve(
        ex: &ExecutionConfig,
        vehicle: &VehicleSpec,
        o: ExecOverrides,
    ) -> Result<Executor, (String, String)> {
        let (lookahead, from_flag) = match o.lookahead {
            Some(l) => (l, true),
            None => (ex.lookahead.unwrap_or_else(|| default_lookahead(vehicle)), false),
        };
        if !(lookahead.is_finite() && lookahead > 0.0 && lookahead <= MAX_LOOKAHEAD) {
            let field = if from_flag {
                "--lookahead"
            } else {
                "execution.lookahead"
            };
            return Err((
                field.into(),
                format!("expected a lookahead in (0, {MAX_LOOKAHEAD}] m, got {lookahead}"),
            ));
        }
        let (rate_hz, from_flag) = match o.rate_hz {
            Some(r) => (r, true),
            None => (ex.control_rate_hz, false),
        };
        if !(rate_hz.is_finite() && (MIN_RATE_HZ..=MAX_RATE_HZ).contains(&rate_hz)) {
            let field = if from_flag {
                "--rate"
            } else {
                "execution.control_rate_hz"
            };
            return Err((
                field.into(),
                format!("expected a rate in [{MIN_RATE_HZ}, {MAX_RATE_HZ}] Hz, got {rate_hz}"),
            ));
        }
        Ok(Executor {
            mode: o.mode.unwrap_or(ex.mode),
            lookahead,
            rate_hz,
            max_curvature: vehicle.limits.max_curvature,
        })
    }

    /// The same executor in another mode.
    pub fn with_mode(self, mode: ExecMode) -> Executor {
        Executor { mode, ..self }
    }

    /// The control law of this executor for `plan`.
    pub fn law(&self, plan: &Plan) -> Law {
        match self.mode {
            ExecMode::OpenLoop => Law::open_loop(plan),
            ExecMode::PurePursuit => Law::pure_pursuit(plan, self.lookahead, self.rate_hz, self.max_curvature),
        }
    }

    /// Execute `plan` on `plant`, set up by the caller; the plant comes back.
    pub fn run<P: Plant + 'static>(&self, plant: P, plan: &Plan) -> (P, ExecResult) {
        execute(plant, plan, self.law(plan))
    }

    /// Execute `plan` on a simulated plant at friction `mu`; a run the plant broke off counts
    /// as a failed one.
    pub fn run_simulated<P: Simulated + 'static>(&self, plant: P, plan: &Plan, mu: f64) -> (P, Execution) {
        self.run_simulated_observed(plant, plan, mu, |_| {})
    }

    /// [`Executor::run_simulated`] with observers attached to the run's session.
    pub fn run_simulated_observed<P: Simulated + 'static>(
        &self,
        mut plant: P,
        plan: &Plan,
        mu: f64,
        attach: impl FnOnce(&mut Session<P>),
    ) -> (P, Execution) {
        plant.set_friction(mu);
        let (plant, r) = execute_observed(plant, plan, self.law(plan), attach);
        (plant, r.unwrap_or_else(|a| a.partial))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn atrv() -> VehicleSpec {
        crate::scenario::load_vehicle(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenarios/vehicles/atrv_jr.ron"
        )))
        .unwrap()
    }

    #[test]
    fn executor_defaults_overrides_and_blame() {
        let v = atrv();
        let ex = ExecutionConfig::default();
        let e = Executor::resolve(&ex, &v, ExecOverrides::default()).unwrap();
        assert_eq!(e.mode, ex.mode);
        assert_eq!(e.lookahead, 1.5 * v.body.length);
        assert_eq!(
            (e.rate_hz, e.max_curvature),
            (ex.control_rate_hz, v.limits.max_curvature)
        );
        let scenario = ExecutionConfig {
            lookahead: Some(0.7),
            ..ex.clone()
        };
        assert_eq!(
            Executor::resolve(&scenario, &v, ExecOverrides::default())
                .unwrap()
                .lookahead,
            0.7
        );
        let o = ExecOverrides {
            mode: Some(ExecMode::PurePursuit),
            lookahead: Some(1.1),
            rate_hz: Some(5.0),
        };
        let e = Executor::resolve(&scenario, &v, o).unwrap();
        assert_eq!((e.mode, e.lookahead, e.rate_hz), (ExecMode::PurePursuit, 1.1, 5.0));
        let bad = |o: ExecOverrides, ex: &ExecutionConfig| Executor::resolve(ex, &v, o).unwrap_err().0;
        for r in [0.0, 1e12, f64::INFINITY] {
            let o = ExecOverrides {
                rate_hz: Some(r),
                ..Default::default()
            };
            assert_eq!(bad(o, &ex), "--rate");
        }
        let nan = ExecOverrides {
            lookahead: Some(f64::NAN),
            ..Default::default()
        };
        assert_eq!(bad(nan, &ex), "--lookahead");
        let neg = ExecutionConfig {
            lookahead: Some(-1.0),
            ..ex.clone()
        };
        assert_eq!(bad(ExecOverrides::default(), &neg), "execution.lookahead");
    }
}
