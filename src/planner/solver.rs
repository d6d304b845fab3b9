//! The planner as a library object: built once from a loaded scenario and overrides, observed
//! through systems the caller attaches, run against a termination condition, returning a
//! complete plan. After rapier's `PhysicsPipeline` and OMPL's `solve(ptc)`: the tree stays in
//! the planner, so `solve` may be called again to grow it further (anytime use).

use super::components::*;
use super::config::{Overrides, Params};
use super::kinematic::Kinematic;
use super::plan::{Plan, PlanGoal, PlanNode, Timing};
use super::propagate::{Dynamic, Propagator};
use super::systems::{self, stage_stream, stream};
use super::termination::{Progress, Termination};
use super::timing::{PlanSet, StageClock};
use crate::geom::Shape;
use crate::scenario::{Loaded, PropagatorKind};
use crate::sim::SimModel;
use bevy_ecs::prelude::*;
use bevy_ecs::schedule::{ApplyDeferred, ScheduleBuildSettings, ScheduleLabel, SingleThreadedExecutor};
use bevy_ecs::system::ScheduleSystem;
use std::sync::Arc;
use std::time::Instant;

/// The result of a planning run.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The plan to the best goal node, if any.
    pub plan: Option<Plan>,
    pub stop: Stop,
    pub stats: Stats,
    /// Failed particles by kind (why a search that found nothing found nothing).
    pub failures: FailureKinds,
    pub timing: Timing,
}

#[derive(ScheduleLabel, Debug, Clone, PartialEq, Eq, Hash)]
struct Iteration;

/// What a plan says about where it came from, fixed when the planner is built.
#[derive(Clone, Debug)]
struct Origin {
    scenario: String,
    source: String,
    digest: String,
    start: crate::geom::Pose2,
    goal: PlanGoal,
    step_seconds: f64,
    termination: Termination,
}

/// A pRRT (or RRT) planner over one scenario.
pub struct Planner {
    world: World,
    /// One iteration.
    schedule: Schedule,
    /// Whether an observer is attached (then the schedule has a sync point before them).
    observed: bool,
    origin: Origin,
    build_seconds: f64,
    /// The choice among the kept plans and its evaluation, on the propagator the planner was
    /// built with.
    evaluate: fn(&mut World, Vec<Plan>) -> Plan,
}

impl Planner {
    /// Build the planner on a loaded scenario: the propagator it names, the root node with its
    /// particles, the stage schedule.
    pub fn new(l: &Loaded, o: &Overrides) -> Planner {
        let params = Params::resolve(l, o);
        match l.scenario.planner.propagator {
            PropagatorKind::Simulator => {
                let model = Arc::new(SimModel::from_loaded(l));
                let prop = Dynamic::new(model, params.speed, params.extend_length);
                Planner::with_propagator(l, params, prop)
            }
            PropagatorKind::KinematicCar(car) => {
                let discs = l
                    .scenario
                    .obstacles
                    .keep_out
                    .iter()
                    .filter_map(|s| match s {
                        Shape::Disc { center, radius } => Some((center.0, center.1, *radius)),
                        _ => None,
                    })
                    .collect();
                let prop = Kinematic {
                    car,
                    bounds: l.terrain.map.bounds(),
                    discs,
                };
                Planner::with_propagator(l, params, prop)
            }
        }
    }

    /// Build the planner on any propagator (a new vehicle model, a learned one).
    pub fn with_propagator<P: Propagator>(l: &Loaded, params: Params, prop: P) -> Planner {
        let started = Instant::now();
        let sc = &l.scenario;
        let mut world = World::new();
        let start = crate::geom::Pose2::new(sc.start.x, sc.start.y, sc.start.yaw);
        let root_state = prop.root(start);
        let root_pose = prop.pose(&root_state);
        let mut rng = stage_stream(params.seed, stream::ROOT, 0);
        let goal_fraction = if params.goal.contains(root_pose) { 1.0 } else { 0.0 };
        let particles: Vec<(Particle, ParticleState<P::State>)> = (0..params.particles)
            .map(|_| {
                let p = Particle {
                    pose: root_pose,
                    friction: params.friction.at_root(&mut rng),
                    response: params.response.at_root(&mut rng),
                    weight: 1.0,
                };
                (p, ParticleState(root_state))
            })
            .collect();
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
                NodeChildren::default(),
                Segment { start: 0, len: 1 },
            ))
            .id();
        let list = particles
            .into_iter()
            .map(|p| world.spawn((p, ParticleOf(root))).id())
            .collect();
        world.entity_mut(root).insert(NodeParticles(list));
        let mut index = super::index::NodeIndex::new(params.w_yaw);
        index.add(root_pose);
        world.insert_resource(Tree {
            index,
            entities: vec![root],
            costs: vec![0.0],
            c_max: 0.0,
            tried: Default::default(),
            paths: vec![root_pose],
        });
        world.init_resource::<FailureKinds>();
        world.insert_resource(Stats {
            nodes: 1,
            closest_distance: params.goal.distance(root_pose),
            closest_p_reach: 1.0,
            ..Default::default()
        });
        // A plan that starts inside the goal needs no iteration.
        let at_goal = goal_fraction >= params.goal_fraction && !params.goal_disabled;
        // Room for the routes a choice among K compares: more goal nodes than K are kept,
        // since many of them lie on one route (a goal node's child that also arrives).
        let keep = params.evaluation.as_ref().map_or(1, |e| e.candidates);
        let mut best = Best::new(if keep > 1 { ROUTE_ROOM * keep } else { 1 });
        if at_goal {
            best.offer(Solution {
                node: 0,
                p_succ: 1.0,
                path_length: 0.0,
            });
        }
        world.insert_resource(best);
        world.init_resource::<Batch<P::State>>();
        world.init_resource::<Clusters>();
        world.init_resource::<NewNodes>();
        world.insert_resource(StageClock::with_stride(prop.timing_stride()));
        let origin = Origin {
            scenario: sc.name.clone(),
            source: l.path.display().to_string(),
            digest: l.digest.clone(),
            start,
            goal: PlanGoal {
                x: sc.goal.x,
                y: sc.goal.y,
                tolerance: sc.goal.tolerance,
            },
            step_seconds: prop.step_seconds(),
            termination: Termination::from_budget(params.mode, &params.budget),
        };
        world.insert_resource(params);
        world.insert_resource(Prop(prop));
        Planner {
            world,
            schedule: iteration_schedule::<P>(),
            observed: false,
            origin,
            build_seconds: started.elapsed().as_secs_f64(),
            evaluate: super::evaluate::apply::<P>,
        }
    }

    /// The resolved configuration.
    pub fn params(&self) -> &Params {
        self.world.resource::<Params>()
    }

    /// The scenario's mode and budget (with the overrides) as a termination condition.
    pub fn default_termination(&self) -> Termination {
        self.origin.termination.clone()
    }

    /// The tree world, for observers to add their resources and for tools to inspect.
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }

    pub fn world(&self) -> &World {
        &self.world
    }

    /// Add observer systems: they run after every iteration ([`PlanSet::Observe`]) and read
    /// the iteration's record (`NewNodes`, with the extension it grew from), the batch, its
    /// clusters and the tree, never inside a stage, so the plan does not depend on them.
    pub fn observe<M>(&mut self, systems: impl IntoScheduleConfigs<ScheduleSystem, M>) {
        if !self.observed {
            // The observers see this iteration's new entities: the insertion's commands are
            // applied before them. Without an observer they are applied when the iteration
            // ends, which saves the executor a sync point per iteration.
            self.schedule
                .add_systems(ApplyDeferred.after(PlanSet::Stages).before(PlanSet::Observe));
            self.observed = true;
        }
        self.schedule.add_systems(systems.in_set(PlanSet::Observe));
    }

    /// Grow the tree until `until` holds (checked before every iteration) and return the best
    /// plan so far.
    pub fn solve(&mut self, until: &Termination) -> Outcome {
        let started = Instant::now();
        let clocked = until.timed();
        let stop = loop {
            // Two resource lookups per iteration, not three: the node count is in the stats.
            let stats = self.world.resource::<Stats>();
            let progress = Progress {
                iterations: stats.iterations,
                nodes: stats.nodes,
                solved: self.world.resource::<Best>().best().is_some(),
                elapsed: if clocked { started.elapsed().as_secs_f64() } else { 0.0 },
            };
            if let Some(stop) = until.check(&progress) {
                break stop;
            }
            self.schedule.run(&mut self.world);
        };
        let best = self.routes();
        let stats = self.world.resource::<Stats>().clone();
        let plan = (!best.is_empty()).then(|| {
            let plans = best.iter().map(|s| self.extract(*s, &stats, stop)).collect();
            (self.evaluate)(&mut self.world, plans)
        });
        // The evaluation is part of the plan's cost.
        self.build_seconds += started.elapsed().as_secs_f64();
        let stages = self.world.resource::<StageClock>().times(self.build_seconds);
        let timing = Timing {
            build_seconds: self.build_seconds,
            stages: stages.named(),
            stage_stride: stages.stride,
        };
        Outcome {
            plan,
            stop,
            failures: *self.world.resource::<FailureKinds>(),
            stats,
            timing,
        }
    }

    /// The goal nodes a choice by evaluation compares, best first: at most `candidates` of
    /// them, none on the route of a better one (an ancestor or a descendant of it: the same
    /// route stopped sooner or driven on), so the choice is among different routes. Without a
    /// choice, the best solution alone.
    pub fn routes(&self) -> Vec<Solution> {
        let kept = self.world.resource::<Best>().candidates();
        let want = self.params().evaluation.as_ref().map_or(1, |e| e.candidates);
        if want <= 1 {
            return kept.iter().take(1).copied().collect();
        }
        let entity = |node: u32| self.world.resource::<Tree>().entities[node as usize];
        let mut chosen: Vec<(Solution, Vec<Entity>)> = Vec::new();
        for s in kept {
            let r = self.route(s.node);
            let shared = chosen
                .iter()
                .any(|(c, cr)| cr.contains(&entity(s.node)) || r.contains(&entity(c.node)));
            if !shared {
                chosen.push((*s, r));
            }
            if chosen.len() == want {
                break;
            }
        }
        chosen.into_iter().map(|(s, _)| s).collect()
    }

    /// The entities from tree node `node` up to the root, `node` first.
    fn route(&self, node: u32) -> Vec<Entity> {
        let mut chain = Vec::new();
        let mut e = Some(self.world.resource::<Tree>().entities[node as usize]);
        while let Some(entity) = e {
            chain.push(entity);
            e = self.world.get::<NodeParent>(entity).map(|p| p.0);
        }
        chain
    }

    /// The plan along the tree from the root to the solution's node.
    fn extract(&mut self, s: Solution, stats: &Stats, stop: Stop) -> Plan {
        let mut chain = self.route(s.node);
        chain.reverse();
        let (mut actions, mut nodes, mut mean_path) = (Vec::new(), Vec::new(), Vec::new());
        for entity in chain {
            let node = self.world.get::<TreeNode>(entity).expect("a tree node");
            actions.extend(node.action);
            nodes.push(PlanNode {
                mean: node.mean,
                p_reach: node.ln_p.exp(),
                goal_fraction: node.goal_fraction,
            });
            if let Some(&seg) = self.world.get::<Segment>(entity) {
                mean_path.extend_from_slice(self.world.resource::<Tree>().segment(seg));
            }
        }
        let p = self.params();
        let o = &self.origin;
        Plan {
            scenario: o.scenario.clone(),
            source: o.source.clone(),
            scenario_digest: o.digest.clone(),
            algorithm: p.algorithm,
            seed: p.seed,
            particles: p.particles,
            stop,
            p_succ: s.p_succ,
            path_length: s.path_length,
            step_seconds: o.step_seconds,
            start: o.start,
            goal: o.goal,
            actions,
            nodes,
            mean_path,
            stats: stats.clone(),
            timing: None,
            evaluation: None,
        }
    }
}

/// Goal nodes kept per candidate route a choice by evaluation asks for.
const ROUTE_ROOM: usize = 4;

/// One iteration: the stage systems piped, then the observers.
fn iteration_schedule<P: Propagator>() -> Schedule {
    let mut schedule = Schedule::new(Iteration);
    schedule.set_executor(SingleThreadedExecutor::new());
    // No stage reads the entities the insertion spawns in the same iteration (the goal check
    // takes `NewNodes`), so its commands wait for the iteration's end (or for the observers'
    // sync point, [`Planner::observe`]).
    schedule.set_build_settings(ScheduleBuildSettings {
        auto_insert_apply_deferred: false,
        ..Default::default()
    });
    schedule.configure_sets(PlanSet::Observe.after(PlanSet::Stages));
    // One system per stage, each handing its output to the next: piped, the executor runs the
    // seven as one system and no hand-off is a resource to look up, which halves the schedule's
    // cost per iteration (docs/BENCHMARKS.md).
    schedule.add_systems(
        systems::sample
            .pipe(systems::select)
            .pipe(systems::steer::<P>)
            .pipe(systems::propagate::<P>)
            .pipe(systems::cluster::<P>)
            .pipe(systems::insert::<P>)
            .pipe(systems::goal_check)
            .in_set(PlanSet::Stages),
    );
    schedule
}

/// Plan on a loaded scenario until its own budget, in the current rayon pool (the plan does
/// not depend on the pool's size).
pub fn plan(l: &Loaded, o: &Overrides) -> Outcome {
    let mut planner = Planner::new(l, o);
    let until = planner.default_termination();
    planner.solve(&until)
}
