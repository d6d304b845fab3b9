//! The planner end to end: reference kinematics, determinism, the paper's scenarios, and the
//! claims pRRT rests on (probabilities that match the prior, plans that execute better).

use prrt::exec::open_loop;
use prrt::planner::kinematic::{HeadingTrig, step, step_reusing};
use prrt::planner::{Overrides, Plan, Planner, Progress, Stop, Termination, plan};
use prrt::scenario::{Algorithm, Loaded, load_scenario};
use prrt::sim::SimModel;
use rand::SeedableRng;
use std::path::Path;
use std::sync::Arc;

fn load(rel: &str) -> Loaded {
    load_scenario(&Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)).unwrap()
}

fn plan_with(l: &Loaded, algorithm: Option<Algorithm>, threads: usize) -> prrt::planner::Outcome {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        plan(
            l,
            &Overrides {
                algorithm,
                ..Default::default()
            },
        )
    })
}

/// OMPL 1.5.2's recorded path on six_discs: per row x, y, yaw, the control (v, k) and its
/// duration that lead to the next row.
fn ompl_reference_rows() -> Vec<Vec<f64>> {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/six_discs_reference_path.csv"))
            .unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            l.split(',')
                .filter(|f| !f.is_empty())
                .map(|f| f.trim().parse().unwrap())
                .collect()
        })
        .collect();
    assert!(rows.len() > 50);
    rows
}

/// Each control of the reference path stepped from its row with `advance`, checked bit for bit
/// against the next row.
fn reproduce_reference(advance: impl Fn((f64, f64, f64), f64, f64, u64) -> (f64, f64, f64)) {
    let rows = ompl_reference_rows();
    for w in rows.windows(2) {
        let (from, to) = (&w[0], &w[1]);
        let steps = (from[5] / 0.1).round() as u64;
        let s = advance((from[0], from[1], from[2]), from[3], from[4], steps);
        assert_eq!(s.0.to_bits(), to[0].to_bits(), "x after {from:?}");
        assert_eq!(s.1.to_bits(), to[1].to_bits(), "y after {from:?}");
        assert_eq!(s.2.to_bits(), to[2].to_bits(), "yaw after {from:?}");
    }
    let last = rows.last().unwrap();
    assert!(((last[0] - 18.0).powi(2) + (last[1] - 18.0).powi(2)).sqrt() < 0.5);
}

#[test]
fn kinematic_car_reproduces_the_ompl_reference_path_bit_for_bit() {
    reproduce_reference(|mut s, v, k, steps| {
        for _ in 0..steps {
            s = step(s, v, k, 0.1);
        }
        s
    });
}

#[test]
fn the_propagators_reused_sines_reproduce_the_ompl_reference_path_bit_for_bit() {
    // As `Kinematic::propagate` steps an edge: one `HeadingTrig` for the whole control, so
    // every step after the first reads the sine and cosine the step before took.
    reproduce_reference(|mut s, v, k, steps| {
        let mut trig = HeadingTrig::default();
        for _ in 0..steps {
            s = step_reusing(s, &mut trig, v, k, 0.1);
        }
        s
    });
}

#[test]
fn plans_are_byte_identical_on_one_and_two_threads() {
    for rel in [
        "scenarios/atrv_test3.ron",
        "scenarios/default.ron",
        "scenarios/bench/six_discs.ron",
    ] {
        let l = load(rel);
        let one = plan_with(&l, None, 1).plan.expect("solved").to_ron();
        let two = plan_with(&l, None, 2).plan.expect("solved").to_ron();
        assert_eq!(one, two, "{rel}");
    }
}

#[test]
fn the_paper_scenarios_and_six_discs_are_solved() {
    for rel in [
        "scenarios/atrv_test1.ron",
        "scenarios/atrv_test2.ron",
        "scenarios/atrv_test3.ron",
    ] {
        let l = load(rel);
        for alg in [Algorithm::Prrt, Algorithm::Rrt] {
            let out = plan_with(&l, Some(alg), 2);
            let p = out
                .plan
                .unwrap_or_else(|| panic!("{rel} {alg:?} unsolved: {:?}", out.stats));
            let end = p.end();
            let g = &l.scenario.goal;
            assert!(
                ((end.x - g.x).powi(2) + (end.y - g.y).powi(2)).sqrt() < g.tolerance,
                "{rel}: ends at {end:?}"
            );
            assert!(p.p_succ > 0.0 && p.p_succ <= 1.0);
            assert!(p.path_length > 4.0 && !p.actions.is_empty());
            // The file reads back to the same plan.
            let tmp = tempfile::NamedTempFile::new().unwrap();
            std::fs::write(tmp.path(), p.to_ron()).unwrap();
            assert_eq!(Plan::load(tmp.path()).unwrap(), p);
        }
    }
    let l = load("scenarios/bench/six_discs.ron");
    let p = plan_with(&l, None, 1).plan.expect("six_discs solved");
    let end = p.end();
    assert!(((end.x - 18.0).powi(2) + (end.y - 18.0).powi(2)).sqrt() < 0.5);
    // Every state on the path is valid: inside the square, outside every disc.
    let discs = [
        (6.0, 4.0, 2.0),
        (4.0, 10.0, 2.0),
        (10.0, 8.0, 2.5),
        (15.0, 5.0, 2.0),
        (9.0, 15.0, 2.0),
        (14.0, 12.0, 2.0),
    ];
    for &prrt::geom::Pose2 { x, y, .. } in &p.mean_path {
        assert!((0.0..=20.0).contains(&x) && (0.0..=20.0).contains(&y));
        for (cx, cy, r) in discs {
            assert!(
                (x - cx).powi(2) + (y - cy).powi(2) > r * r,
                "({x}, {y}) inside disc ({cx}, {cy}, {r})"
            );
        }
    }
}

#[test]
fn climbed_node_probability_matches_the_prior() {
    // One extension straight up a 15 degree slope with friction uniform in [0.1, 0.6]: the
    // climb needs mu > tan(15 deg) = 0.268, the rest stall or slide back (failed).
    let l = load("tests/data/slope_climb.ron");
    let out = plan_with(&l, None, 2);
    let p = out.plan.expect("the climbed node reaches the goal region");
    let climbed = p.nodes[1].p_reach;
    let want = l.scenario.friction.prior.prob_above(15f64.to_radians().tan());
    eprintln!("P(climbed) = {climbed:.3}, prior P(mu > mu*) = {want:.3}");
    assert!(
        (climbed - want).abs() < 0.1,
        "P(climbed) = {climbed}, prior P(mu > mu*) = {want}"
    );
    assert!(out.stats.failed_particles > 0);
}

#[test]
fn prrt_plans_execute_open_loop_better_than_rrt_on_fig2_slope() {
    let l = load("scenarios/fig2_slope.ron");
    let model = Arc::new(SimModel::from_loaded(&l));
    let prrt_plan = plan_with(&l, Some(Algorithm::Prrt), 2)
        .plan
        .expect("pRRT solves fig2_slope");
    let rrt_plan = plan_with(&l, Some(Algorithm::Rrt), 2)
        .plan
        .expect("RRT solves fig2_slope");
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(2026);
    let draws: Vec<f64> = (0..60).map(|_| l.scenario.friction.prior.sample(&mut rng)).collect();
    let mean_error = |p: &Plan| {
        draws
            .iter()
            .map(|&mu| open_loop(&model, p, mu).endpoint_error)
            .sum::<f64>()
            / draws.len() as f64
    };
    let (e_prrt, e_rrt) = (mean_error(&prrt_plan), mean_error(&rrt_plan));
    eprintln!(
        "mean open-loop endpoint error over {} friction draws: pRRT {e_prrt:.3} m, RRT {e_rrt:.3} m",
        draws.len()
    );
    assert!(e_prrt < e_rrt, "pRRT {e_prrt} vs RRT {e_rrt}");
}

/// The targets the planner sampled, per iteration, seen by an observer.
#[derive(bevy_ecs::prelude::Resource, Default)]
struct SeenTargets(Vec<(u64, f64, f64)>);

fn watch_targets(
    stats: bevy_ecs::prelude::Res<prrt::planner::Stats>,
    record: bevy_ecs::prelude::Res<prrt::planner::components::NewNodes>,
    mut seen: bevy_ecs::prelude::ResMut<SeenTargets>,
) {
    if let Some(t) = record.extension.target {
        seen.0.push((stats.iterations, t.x, t.y));
    }
}

fn observed_targets(l: &Loaded, algorithm: Algorithm) -> Vec<(u64, f64, f64)> {
    let mut planner = Planner::new(
        l,
        &Overrides {
            algorithm: Some(algorithm),
            ..Default::default()
        },
    );
    planner.world_mut().init_resource::<SeenTargets>();
    planner.observe(watch_targets);
    planner.solve(&Termination::Iterations(40));
    std::mem::take(&mut planner.world_mut().resource_mut::<SeenTargets>().0)
}

/// The counters an observer sees in the stage outputs, iteration by iteration.
#[derive(bevy_ecs::prelude::Resource, Default, Debug, PartialEq)]
struct SeenCounts {
    rejected: u64,
    splits: u64,
    dead: u64,
    failed: u64,
    nodes: u64,
}

fn count_outputs(
    clusters: bevy_ecs::prelude::Res<prrt::planner::components::Clusters>,
    new: bevy_ecs::prelude::Res<prrt::planner::components::NewNodes>,
    mut seen: bevy_ecs::prelude::ResMut<SeenCounts>,
) {
    let ext = &new.extension;
    seen.rejected += (ext.target.is_some() && ext.selected.is_none()) as u64;
    // A batch was simulated when the clusters hold its poses.
    let simulated = !clusters.poses.is_empty();
    seen.splits += (clusters.members.len() > 1) as u64;
    seen.dead += (simulated && clusters.members.is_empty()) as u64;
    seen.failed += clusters.failed.iter().filter(|f| **f).count() as u64;
    seen.nodes += new.nodes.len() as u64;
}

#[test]
fn the_counters_add_up_what_the_stages_handed_on() {
    // Each stage counts into the extension's tally and only the goal check writes the
    // statistics; an observer that counts from the iteration's record and clusters must
    // arrive at the same figures.
    let l = load("scenarios/default.ron");
    let mut planner = Planner::new(&l, &Overrides::default());
    planner.world_mut().init_resource::<SeenCounts>();
    planner.observe(count_outputs);
    let out = planner.solve(&Termination::Iterations(300));
    let seen = std::mem::take(&mut *planner.world_mut().resource_mut::<SeenCounts>());
    let s = &out.stats;
    let from_stats = SeenCounts {
        rejected: s.rejected_selections,
        splits: s.cluster_splits,
        dead: s.dead_extensions,
        failed: s.failed_particles,
        nodes: s.nodes - 1,
    };
    assert_eq!(seen, from_stats, "{s:?}");
    assert!(
        seen.rejected > 0 && seen.splits > 0 && seen.dead > 0 && seen.failed > 0,
        "{seen:?}"
    );
    assert!(s.repeated_actions > 0, "{s:?}");
    assert_eq!(out.failures.0.iter().sum::<u64>(), s.failed_particles);
}

#[test]
fn an_observer_sees_every_iteration_and_the_targets_depend_on_seed_and_iteration_only() {
    // pRRT and RRT select, steer and propagate differently, drawing different numbers of
    // values; with one stream per stage the targets still agree iteration by iteration.
    let l = load("scenarios/atrv_test3.ron");
    let prrt_targets = observed_targets(&l, Algorithm::Prrt);
    let rrt_targets = observed_targets(&l, Algorithm::Rrt);
    assert_eq!(prrt_targets.len(), 40);
    assert_eq!(
        prrt_targets.iter().map(|t| t.0).collect::<Vec<_>>(),
        (1..=40).collect::<Vec<_>>()
    );
    assert_eq!(prrt_targets, rrt_targets);
}

#[test]
fn solving_in_two_calls_grows_the_same_tree_as_one() {
    let mut l = load("scenarios/atrv_test1.ron");
    l.scenario.planner.mode = prrt::scenario::Mode::Anytime;
    let o = Overrides {
        particles: Some(16),
        ..Default::default()
    };
    let mut once = Planner::new(&l, &o);
    let a = once.solve(&Termination::Iterations(30));
    let mut twice = Planner::new(&l, &o);
    let first = twice.solve(&Termination::Iterations(12));
    assert_eq!(first.stats.iterations, 12);
    assert_eq!(first.stop, Stop::IterationBudget);
    let b = twice.solve(&Termination::Iterations(30));
    assert_eq!(a.stats, b.stats);
    assert_eq!(a.plan.map(|p| p.to_ron()), b.plan.map(|p| p.to_ron()));
}

#[test]
fn a_callers_condition_ends_the_run_and_the_plan_is_complete() {
    let l = load("scenarios/atrv_test1.ron");
    let mut planner = Planner::new(&l, &Overrides::default());
    let until = Termination::Any(vec![
        Termination::FirstSolution,
        Termination::Condition(std::sync::Arc::new(|p: &Progress| p.iterations >= 1_000_000)),
    ]);
    let out = planner.solve(&until);
    let p = out.plan.expect("atrv_test1 is solved before the condition holds");
    assert_eq!(out.stop, Stop::Solved);
    assert!(p.source.ends_with("scenarios/atrv_test1.ron"), "{}", p.source);
    assert_eq!(p.seed, l.scenario.seed);
    let mut planner = Planner::new(&l, &Overrides::default());
    let stop_at_3 = Termination::Condition(std::sync::Arc::new(|p: &Progress| p.iterations >= 3));
    let out = planner.solve(&stop_at_3);
    assert_eq!((out.stop, out.stats.iterations), (Stop::Condition, 3));
}

#[test]
fn golden_plans_of_the_per_stage_streams() {
    // Pinned on 2026-12-15 when each stage got its own random stream (docs/PLANNER.md): a
    // change here means every plan changed, which must be deliberate and documented.
    let cases = [
        ("scenarios/atrv_test3.ron", Algorithm::Prrt, GOLDEN_ATRV3_PRRT),
        // The default scenario of the day, kept as test data since #16 changed the default.
        (
            "tests/data/very_rough_keep_out.ron",
            Algorithm::Prrt,
            GOLDEN_DEFAULT_PRRT,
        ),
        ("tests/data/very_rough_keep_out.ron", Algorithm::Rrt, GOLDEN_DEFAULT_RRT),
        ("scenarios/bench/six_discs.ron", Algorithm::Rrt, GOLDEN_SIX_DISCS),
        // The goal centre, as six_discs sampled its goal until #17: that path is unchanged.
        ("six_discs, goal centre", Algorithm::Rrt, GOLDEN_SIX_DISCS_CENTRE),
    ];
    for (rel, alg, want) in cases {
        let l = match rel.strip_suffix(", goal centre") {
            Some(name) => {
                let mut l = load(&format!("scenarios/bench/{name}.ron"));
                l.scenario.planner.goal_sampling = prrt::scenario::GoalSampling::Centre;
                l
            }
            None => load(rel),
        };
        let p = plan_with(&l, Some(alg), 2).plan.expect("solved");
        let got = format!(
            "iterations {} nodes {} p_succ {:.6} length {:.6}",
            p.stats.iterations, p.stats.nodes, p.p_succ, p.path_length
        );
        assert_eq!(got, want, "{rel} {alg:?}");
    }
}

const GOLDEN_ATRV3_PRRT: &str = "iterations 5 nodes 6 p_succ 1.000000 length 9.460678";
const GOLDEN_DEFAULT_PRRT: &str = "iterations 360 nodes 120 p_succ 0.073700 length 9.928833";
const GOLDEN_DEFAULT_RRT: &str = "iterations 161 nodes 83 p_succ 1.000000 length 9.278516";
const GOLDEN_SIX_DISCS_CENTRE: &str = "iterations 9166 nodes 7860 p_succ 1.000000 length 29.637636";
/// Pinned on 2026-12-17 when six_discs began sampling random states in the goal region (#17).
const GOLDEN_SIX_DISCS: &str = "iterations 2626 nodes 1891 p_succ 1.000000 length 43.292112";

#[test]
fn repeated_actions_are_skipped_where_the_steer_can_repeat_them() {
    use prrt::planner::components::{NodeParent, Tree, TreeNode};
    // The rover's arc steer towards the goal (goal bias 0.7) gives a node the same action again;
    // the set of tried pairs turns those away. RRT's one particle makes no cluster splits, so
    // every node is an extension of its own: no (parent, action) pair twice.
    let mut l = load("scenarios/atrv_test1.ron");
    l.scenario.planner.mode = prrt::scenario::Mode::Anytime;
    let o = Overrides {
        algorithm: Some(Algorithm::Rrt),
        ..Default::default()
    };
    let mut planner = Planner::new(&l, &o);
    let out = planner.solve(&Termination::Iterations(200));
    assert!(out.stats.repeated_actions > 0, "{:?}", out.stats);
    let world = planner.world_mut();
    assert!(!world.resource::<Tree>().tried.is_empty());
    let mut nodes = world.query::<(&TreeNode, &NodeParent)>();
    let mut pairs: Vec<_> = nodes
        .iter(world)
        .map(|(n, p)| {
            let a = n.action.expect("a child node has its action");
            (p.0, a.v.to_bits(), a.curvature.to_bits(), a.steps)
        })
        .collect();
    let children = pairs.len();
    assert!(children > 10, "{children} nodes");
    pairs.sort();
    pairs.dedup();
    assert_eq!(pairs.len(), children, "a (parent, action) pair twice");
    // The kinematic car draws its controls at random: no repeats, and no set kept.
    let l = load("scenarios/bench/six_discs.ron");
    let mut planner = Planner::new(&l, &Overrides::default());
    let out = planner.solve(&Termination::Iterations(2_000));
    assert_eq!(out.stats.repeated_actions, 0);
    assert!(planner.world().resource::<Tree>().tried.is_empty());
}
