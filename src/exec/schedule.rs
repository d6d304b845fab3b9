//! Execution as a staged schedule, as the planner is: one control tick is one run of
//! Sense -> Control -> Actuate -> Observe over the plant as a (non-send) resource. Sense and
//! Actuate are the I/O systems (for a robot: reading odometry, sending drive messages); Control
//! is pure (open-loop replay or pure pursuit); observers (the trace, a recorder) run after the
//! tick and read what it sensed.

use super::pursuit::Pursuit;
use crate::control::DriveCommand;
use crate::planner::{Action, Plan};
use crate::plant::{Plant, PlantError, PlantState};
use bevy_ecs::prelude::*;
use bevy_ecs::schedule::{ScheduleLabel, SingleThreadedExecutor};
use bevy_ecs::system::ScheduleSystem;

/// The stages of one control tick, in order.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ExecSet {
    Sense,
    Control,
    Actuate,
    /// Observers: after the tick, never inside it.
    Observe,
}

#[derive(ScheduleLabel, Debug, Clone, PartialEq, Eq, Hash)]
struct Tick;

/// The plant, as the schedule's resource (non-send: a robot's link need not be `Sync`).
pub struct PlantSlot<P>(pub P);

/// Sense's output: the plant's state at the start of the tick.
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct Sensed(pub PlantState);

/// Control's output: the command to send, if it changes, and how long to advance; `done` ends
/// the run before this tick acts.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct Command {
    pub send: Option<DriveCommand>,
    pub seconds: f64,
    pub done: bool,
}

/// Actuate's output: the plant's error, which ends the run.
#[derive(Resource, Default)]
pub struct Fault(pub Option<PlantError>);

/// The control law of a run: its own state, advanced by [`control_step`].
#[derive(Resource, Clone, Debug)]
pub enum Law {
    /// Replay the plan's actions, one plant step per tick: `at` is (action, step within it).
    OpenLoop {
        actions: Vec<Action>,
        step_seconds: f64,
        at: (usize, u64),
    },
    /// Track the mean path at `speed`, one control period per tick, up to `limit` s.
    PurePursuit {
        pursuit: Pursuit,
        speed: f64,
        period: f64,
        limit: f64,
        max_curvature: f64,
    },
}

impl Law {
    pub fn open_loop(plan: &Plan) -> Law {
        Law::OpenLoop {
            actions: plan.actions.clone(),
            step_seconds: plan.step_seconds,
            at: (0, 0),
        }
    }

    pub fn pure_pursuit(plan: &Plan, lookahead: f64, rate_hz: f64, max_curvature: f64) -> Law {
        Law::PurePursuit {
            pursuit: Pursuit::new(&plan.mean_path, lookahead),
            speed: plan.actions.first().map_or(0.0, |a| a.v),
            period: 1.0 / rate_hz,
            limit: 2.0 * plan.duration() + 5.0,
            max_curvature,
        }
    }
}

/// The pure control step: from the law's state and what was sensed, the tick's command.
pub fn control_step(law: &mut Law, s: &PlantState) -> Command {
    match law {
        Law::OpenLoop {
            actions,
            step_seconds,
            at,
        } => {
            // Skip finished (and empty) actions; the first step of an action sends its command.
            while at.0 < actions.len() && at.1 >= actions[at.0].steps {
                *at = (at.0 + 1, 0);
            }
            let Some(a) = actions.get(at.0) else {
                return Command {
                    done: true,
                    ..Default::default()
                };
            };
            let send = (at.1 == 0).then_some(DriveCommand {
                v: a.v,
                curvature: a.curvature,
            });
            at.1 += 1;
            Command {
                send,
                seconds: *step_seconds,
                done: false,
            }
        }
        Law::PurePursuit {
            pursuit,
            speed,
            period,
            limit,
            max_curvature,
        } => {
            let k = (s.t < *limit && s.failure.is_none())
                .then(|| pursuit.curvature(s.pose, *max_curvature))
                .flatten();
            match k {
                Some(k) => Command {
                    send: Some(DriveCommand {
                        v: *speed,
                        curvature: k,
                    }),
                    seconds: *period,
                    done: false,
                },
                None => Command {
                    done: true,
                    ..Default::default()
                },
            }
        }
    }
}

fn sense<P: Plant + 'static>(plant: NonSend<PlantSlot<P>>, mut out: ResMut<Sensed>) {
    out.0 = plant.0.state();
}

fn control(mut law: ResMut<Law>, sensed: Res<Sensed>, mut out: ResMut<Command>) {
    *out = control_step(&mut law, &sensed.0);
}

fn actuate<P: Plant + 'static>(mut plant: NonSendMut<PlantSlot<P>>, cmd: Res<Command>, mut fault: ResMut<Fault>) {
    if cmd.done || fault.0.is_some() {
        return;
    }
    let p = &mut plant.0;
    let r = match cmd.send {
        Some(c) => p.command(c).and_then(|_| p.advance(cmd.seconds)),
        None => p.advance(cmd.seconds),
    };
    if let Err(e) = r {
        fault.0 = Some(e);
    }
}

/// One run of a control law on a plant: build, attach observers, run.
pub struct Session<P: Plant + 'static> {
    world: World,
    schedule: Schedule,
    _plant: std::marker::PhantomData<P>,
}

impl<P: Plant + 'static> Session<P> {
    /// A session on `plant`, already started at the plan's start.
    pub fn new(plant: P, law: Law) -> Session<P> {
        let mut world = World::new();
        let first = plant.state();
        world.insert_non_send(PlantSlot(plant));
        world.insert_resource(Sensed(first));
        world.insert_resource(law);
        world.init_resource::<Command>();
        world.init_resource::<Fault>();
        let mut schedule = Schedule::new(Tick);
        schedule.set_executor(SingleThreadedExecutor::new());
        schedule.configure_sets((ExecSet::Sense, ExecSet::Control, ExecSet::Actuate, ExecSet::Observe).chain());
        schedule.add_systems((
            sense::<P>.in_set(ExecSet::Sense),
            control.in_set(ExecSet::Control),
            actuate::<P>.in_set(ExecSet::Actuate),
        ));
        Session {
            world,
            schedule,
            _plant: std::marker::PhantomData,
        }
    }

    /// The session's world, for observers to add their resources.
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }

    /// Add observer systems: they run after every tick and read [`Sensed`] and [`Command`].
    pub fn observe<M>(&mut self, systems: impl IntoScheduleConfigs<ScheduleSystem, M>) {
        self.schedule.add_systems(systems.in_set(ExecSet::Observe));
    }

    /// Tick until the law is done or the plant fails; the plant back, with its error if any.
    pub fn run(mut self) -> (P, Option<PlantError>) {
        let fault = self.tick_until_done();
        (self.into_plant(), fault)
    }

    /// [`Session::run`], also taking an observer's resource `R` out of the world.
    pub fn run_with<R: Resource + Default>(mut self) -> (P, Option<PlantError>, R) {
        let fault = self.tick_until_done();
        let observed = self.world.remove_resource::<R>().unwrap_or_default();
        (self.into_plant(), fault, observed)
    }

    fn tick_until_done(&mut self) -> Option<PlantError> {
        loop {
            self.schedule.run(&mut self.world);
            if self.world.resource::<Command>().done || self.world.resource::<Fault>().0.is_some() {
                break;
            }
        }
        self.world.resource_mut::<Fault>().0.take()
    }

    fn into_plant(mut self) -> P {
        self.world
            .remove_non_send::<PlantSlot<P>>()
            .expect("the session holds its plant until the end")
            .0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Pose2;

    fn state(t: f64) -> PlantState {
        PlantState {
            t,
            pose: Pose2::default(),
            speed: 0.0,
            failure: None,
            body: ([0.0; 3], [0.0, 0.0, 0.0, 1.0]),
        }
    }

    #[test]
    fn open_loop_replays_each_action_for_its_steps_and_sends_each_command_once() {
        let a = |v, steps| Action {
            v,
            curvature: 0.0,
            steps,
        };
        let mut law = Law::OpenLoop {
            actions: vec![a(1.0, 2), a(9.0, 0), a(0.5, 1)],
            step_seconds: 0.01,
            at: (0, 0),
        };
        let ticks: Vec<Command> = (0..4).map(|_| control_step(&mut law, &state(0.0))).collect();
        assert_eq!(ticks[0].send.map(|c| c.v), Some(1.0));
        assert_eq!(ticks[1].send, None);
        assert_eq!(ticks[2].send.map(|c| c.v), Some(0.5), "the empty action is skipped");
        assert!(ticks[..3].iter().all(|c| !c.done && c.seconds == 0.01));
        assert!(ticks[3].done);
    }

    #[test]
    fn pure_pursuit_stops_at_its_time_limit() {
        let path: Vec<Pose2> = (0..=50).map(|i| Pose2::new(i as f64 * 0.1, 0.0, 0.0)).collect();
        let mut law = Law::PurePursuit {
            pursuit: Pursuit::new(&path, 0.5),
            speed: 0.4,
            period: 0.1,
            limit: 3.0,
            max_curvature: 0.5,
        };
        let c = control_step(&mut law, &state(0.0));
        assert!(!c.done && c.send.is_some_and(|c| c.v == 0.4 && c.curvature.abs() < 1e-9));
        assert!(control_step(&mut law, &state(3.0)).done);
    }
}
