//! The planner: pRRT and RRT as one bevy_ecs schedule (ALGORITHM.md). Tree nodes and particles
//! are entities; one iteration is one run of a schedule whose ordered sets are
//! Sample -> Select -> Steer -> Propagate -> Cluster -> Insert -> GoalCheck. RRT is the same
//! schedule configured with one particle, the nominal friction, no clustering and no bias.

pub mod cluster;
pub mod components;
pub mod index;
pub mod kinematic;
mod plan;
pub mod propagate;
pub mod steer;
mod systems;

pub use components::{Stats, Stop};
pub use plan::{Plan, PlanNode, Timing};
pub use propagate::{Dynamic, Propagation, Propagator};
pub use steer::Action;
pub use systems::PlanSet;

use crate::rng;
use crate::scenario::{Algorithm, Loaded, PropagatorKind};
use crate::sim::SimModel;
use bevy_ecs::prelude::*;
use bevy_ecs::schedule::{ScheduleLabel, SingleThreadedExecutor};
use components::*;
use std::sync::Arc;
use std::time::Instant;

/// Command-line overrides of the scenario's planner section.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    pub algorithm: Option<Algorithm>,
    pub seed: Option<u64>,
    pub particles: Option<usize>,
    /// Skip the goal test (tree-growth benchmarks).
    pub disable_goal: bool,
    pub budget_seconds: Option<f64>,
}

/// The result of a planning run.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The plan to the best goal node, if any.
    pub plan: Option<Plan>,
    pub stop: Stop,
    pub stats: Stats,
    pub timing: Timing,
}

#[derive(ScheduleLabel, Debug, Clone, PartialEq, Eq, Hash)]
struct Iteration;

/// Resolve the scenario's planner section (defaults filled in) with the overrides.
pub fn params(l: &Loaded, o: &Overrides) -> Params {
    let sc = &l.scenario;
    let p = &sc.planner;
    let algorithm = o.algorithm.unwrap_or(p.algorithm);
    let particles = if algorithm == Algorithm::Rrt {
        1
    } else {
        o.particles.unwrap_or(p.particles)
    };
    let mut budget = p.budget;
    if let Some(s) = o.budget_seconds {
        budget.seconds = Some(s);
    }
    Params {
        algorithm,
        particles,
        goal_bias: p.goal_bias,
        w_yaw: p.w_yaw,
        friction_mode: p.friction_mode,
        nominal_friction: sc.friction.nominal,
        prior: sc.friction.prior.clone(),
        cluster_eps: p.cluster_eps.unwrap_or(0.5 * l.vehicle.body.length),
        min_cluster: p
            .min_cluster
            .unwrap_or(((particles as f64 * 0.05).ceil() as usize).max(2)),
        p_prune: p.p_prune,
        goal_fraction: p.goal_fraction,
        selection: p.selection,
        q_floor: p.q_floor,
        lambda: p.lambda,
        mode: p.mode,
        budget,
        sample_heading: p.sample_heading,
        bounds: l.terrain.map.bounds(),
        goal: GoalRegion {
            x: sc.goal.x,
            y: sc.goal.y,
            tolerance: sc.goal.tolerance,
            heading: sc.goal.heading,
            heading_tolerance: sc.goal.heading_tolerance.unwrap_or(std::f64::consts::PI),
        },
        goal_disabled: o.disable_goal,
    }
}

/// Plan on a loaded scenario in the current rayon pool (results do not depend on its size).
pub fn plan(l: &Loaded, o: &Overrides) -> Outcome {
    plan_recorded(l, o, None)
}

/// [`plan`], logging the tree's growth to `recorder` when given (the plan is the same).
pub fn plan_recorded(l: &Loaded, o: &Overrides, recorder: Option<&crate::record::Recorder>) -> Outcome {
    let params = params(l, o);
    let seed = o.seed.unwrap_or(l.scenario.seed);
    match l.scenario.planner.propagator {
        PropagatorKind::Simulator => {
            let model = Arc::new(SimModel::from_loaded(l));
            let prop = Dynamic::new(model, l.scenario.planner.speed, l.scenario.planner.extend_length);
            run(l, params, seed, prop, recorder)
        }
        PropagatorKind::KinematicCar(car) => {
            let discs = l
                .scenario
                .obstacles
                .keep_out
                .iter()
                .filter_map(|s| match s {
                    crate::geom::Shape::Disc { center, radius } => Some((center.0, center.1, *radius)),
                    _ => None,
                })
                .collect();
            let prop = kinematic::Kinematic {
                car,
                bounds: l.terrain.map.bounds(),
                discs,
            };
            run(l, params, seed, prop, recorder)
        }
    }
}

fn run<P: Propagator>(
    l: &Loaded,
    params: Params,
    seed: u64,
    prop: P,
    recorder: Option<&crate::record::Recorder>,
) -> Outcome {
    let started = Instant::now();
    let mut world = World::new();
    let start = l.scenario.start;
    let root_state = prop.root(start.x, start.y, start.yaw);
    let root_pose = prop.pose(&root_state);
    let n = params.particles;
    let mut r = rng::stream(seed, &[rng::purpose::PLANNER, systems::ROOT]);
    let frictions: Vec<f64> = (0..n)
        .map(|_| {
            if params.is_rrt() {
                params.nominal_friction
            } else {
                params.prior.sample(&mut r)
            }
        })
        .collect();
    let goal_fraction = if params.goal.contains(root_pose) { 1.0 } else { 0.0 };
    let root = world
        .spawn((
            TreeNode {
                id: 0,
                mean: root_pose,
                cov: [[0.0; 3]; 3],
                ln_p: 0.0,
                depth: 0,
                path_length: 0.0,
                action: None,
                goal_fraction,
            },
            Segment(vec![root_pose]),
        ))
        .id();
    for mu in frictions {
        world.spawn((
            Particle {
                state: root_state,
                friction: mu,
                weight: 1.0,
            },
            ParticleOf(root),
        ));
    }
    let mut index = index::NodeIndex::new(params.w_yaw);
    index.add(root_pose);
    let goal = params.goal;
    let step_seconds = prop.step_seconds();
    world.insert_resource(Tree {
        index,
        entities: vec![root],
        costs: vec![0.0],
        c_max: 0.0,
        tried: Default::default(),
    });
    world.insert_resource(params.clone());
    world.insert_resource(Prop(prop));
    world.insert_resource(Seeds { seed });
    let d0 = ((root_pose.0 - goal.x).powi(2) + (root_pose.1 - goal.y).powi(2)).sqrt();
    world.insert_resource(Stats {
        nodes: 1,
        closest_distance: d0,
        closest_p_reach: 1.0,
        ..Default::default()
    });
    world.insert_resource(Work::<P::State> {
        times: StageTimes {
            started: Some(started),
            ..Default::default()
        },
        ..Default::default()
    });
    world.insert_resource(components::Outcome::default());

    let mut schedule = Schedule::new(Iteration);
    schedule.set_executor(SingleThreadedExecutor::new());
    schedule.configure_sets(
        (
            PlanSet::Sample,
            PlanSet::Select,
            PlanSet::Steer,
            PlanSet::Propagate,
            PlanSet::Cluster,
            PlanSet::Insert,
            PlanSet::GoalCheck,
            PlanSet::Record,
        )
            .chain(),
    );
    schedule.add_systems((
        systems::sample::<P>.in_set(PlanSet::Sample),
        systems::select::<P>.in_set(PlanSet::Select),
        systems::steer::<P>.in_set(PlanSet::Steer),
        systems::propagate::<P>.in_set(PlanSet::Propagate),
        systems::cluster::<P>.in_set(PlanSet::Cluster),
        systems::insert::<P>.in_set(PlanSet::Insert),
        systems::goal_check::<P>.in_set(PlanSet::GoalCheck),
    ));
    // Recording observes the iteration after its last stage; without a recorder the system is
    // not even added.
    #[cfg(feature = "rerun")]
    if let Some(r) = recorder {
        world.insert_resource(crate::record::tree::TreeRecording {
            rec: r.rec.clone(),
            terrain: Arc::new(l.terrain.clone()),
        });
        schedule.add_systems(crate::record::tree::record_iteration::<P>.in_set(PlanSet::Record));
    }
    #[cfg(not(feature = "rerun"))]
    let _ = recorder;
    // A plan that starts inside the goal needs no iteration.
    if goal_fraction >= params.goal_fraction && !params.goal_disabled {
        world.resource_mut::<components::Outcome>().best = Some((0, 1.0, 0.0));
        world.resource_mut::<components::Outcome>().stop = Some(Stop::Solved);
    }
    while world.resource::<components::Outcome>().stop.is_none() {
        schedule.run(&mut world);
    }
    let build = started.elapsed().as_secs_f64();
    let times = world.resource::<Work<P::State>>().times.clone();
    let timing = Timing {
        build_seconds: build,
        stages: STAGES
            .iter()
            .zip(times.seconds)
            .map(|(s, t)| (s.to_string(), t))
            .collect(),
    };
    let out = world.resource::<components::Outcome>().clone();
    let stats = world.resource::<Stats>().clone();
    let stop = out.stop.expect("loop ends with a stop");
    let plan = out.best.map(|(id, p_succ, path_length)| {
        extract(
            &mut world,
            id,
            p_succ,
            path_length,
            l,
            &params,
            seed,
            step_seconds,
            &stats,
            stop,
        )
    });
    Outcome {
        plan,
        stop,
        stats,
        timing,
    }
}

#[allow(clippy::too_many_arguments)]
fn extract(
    world: &mut World,
    id: u32,
    p_succ: f64,
    path_length: f64,
    l: &Loaded,
    params: &Params,
    seed: u64,
    step_seconds: f64,
    stats: &Stats,
    stop: Stop,
) -> Plan {
    let mut chain = Vec::new();
    let mut e = Some(world.resource::<Tree>().entities[id as usize]);
    while let Some(entity) = e {
        chain.push(entity);
        e = world.get::<NodeParent>(entity).map(|p| p.0);
    }
    chain.reverse();
    let (mut actions, mut nodes, mut mean_path) = (Vec::new(), Vec::new(), Vec::new());
    for entity in chain {
        let node = world.get::<TreeNode>(entity).expect("node").clone();
        if let Some(a) = node.action {
            actions.push(a);
        }
        nodes.push(PlanNode {
            mean: node.mean,
            p_reach: node.ln_p.exp(),
            goal_fraction: node.goal_fraction,
        });
        if let Some(seg) = world.get::<Segment>(entity) {
            mean_path.extend_from_slice(&seg.0);
        }
    }
    let sc = &l.scenario;
    Plan {
        scenario: sc.name.clone(),
        source: String::new(),
        algorithm: params.algorithm,
        seed,
        particles: params.particles,
        stop,
        p_succ,
        path_length,
        step_seconds,
        start: (sc.start.x, sc.start.y, sc.start.yaw),
        goal: (sc.goal.x, sc.goal.y, sc.goal.tolerance),
        actions,
        nodes,
        mean_path,
        stats: stats.clone(),
        timing: None,
    }
}
