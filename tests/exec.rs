//! Execution on the internal plant: open loop replays a plan exactly at its planning friction;
//! pure pursuit tracks straight and curved paths closely on good ground.

use prrt::exec::{open_loop, run_pure_pursuit};
use prrt::geom::Pose2;
use prrt::planner::{Action, Overrides, Plan, PlanGoal, PlanNode, Stats, Stop, plan};
use prrt::plant::InternalPlant;
use prrt::scenario::{Algorithm, SimulatorConfig, load_scenario, load_vehicle};
use prrt::sim::SimModel;
use prrt::terrain::Terrain;
use prrt::terrain::generate::{GeneratedTerrain, generate};
use std::path::Path;
use std::sync::Arc;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn flat_model() -> Arc<SimModel> {
    let map = generate(
        &GeneratedTerrain {
            size: (20.0, 20.0),
            resolution: 0.05,
            origin: (-2.0, -10.0),
            seed: None,
            layers: vec![],
        },
        1,
    );
    let v = load_vehicle(&root().join("scenarios/vehicles/4wb.ron")).unwrap();
    Arc::new(SimModel::new(
        &v,
        Arc::new(Terrain::new(map)),
        vec![],
        SimulatorConfig::default(),
    ))
}

fn path_plan(path: Vec<(f64, f64, f64)>) -> Plan {
    let path: Vec<Pose2> = path.into_iter().map(Pose2::from).collect();
    let end = *path.last().unwrap();
    Plan {
        scenario: "test".into(),
        source: String::new(),
        scenario_digest: String::new(),
        algorithm: Algorithm::Rrt,
        seed: 0,
        particles: 1,
        stop: Stop::Solved,
        p_succ: 1.0,
        path_length: 0.0,
        step_seconds: 0.005,
        start: path[0],
        goal: PlanGoal {
            x: end.x,
            y: end.y,
            tolerance: 0.3,
        },
        actions: vec![Action {
            v: 1.0,
            curvature: 0.0,
            steps: 1400,
        }],
        nodes: vec![
            PlanNode {
                mean: path[0],
                p_reach: 1.0,
                goal_fraction: 0.0,
            },
            PlanNode {
                mean: end,
                p_reach: 1.0,
                goal_fraction: 1.0,
            },
        ],
        mean_path: path,
        stats: Stats::default(),
        timing: None,
        evaluation: None,
    }
}

fn max_cross_track(traj: &[(f64, f64, f64, f64)], path: &[(f64, f64, f64)], after: f64) -> f64 {
    traj.iter()
        .filter(|p| p.0 > after)
        .map(|p| {
            path.windows(2)
                .map(|w| segment_distance((w[0].0, w[0].1), (w[1].0, w[1].1), (p.1, p.2)))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

fn segment_distance(a: (f64, f64), b: (f64, f64), p: (f64, f64)) -> f64 {
    let (abx, aby) = (b.0 - a.0, b.1 - a.1);
    let t = (((p.0 - a.0) * abx + (p.1 - a.1) * aby) / (abx * abx + aby * aby)).clamp(0.0, 1.0);
    ((a.0 + t * abx - p.0).powi(2) + (a.1 + t * aby - p.1).powi(2)).sqrt()
}

#[test]
fn pure_pursuit_tracks_straight_and_arc_paths_within_5_cm() {
    let model = flat_model();
    let straight: Vec<(f64, f64, f64)> = (0..=140).map(|i| (i as f64 * 0.05, 0.0, 0.0)).collect();
    let r = 6.0;
    let arc: Vec<(f64, f64, f64)> = (0..=120)
        .map(|i| {
            let a = i as f64 * 0.05 / r;
            (r * a.sin(), r * (1.0 - a.cos()), a)
        })
        .collect();
    for (name, path) in [("straight", straight), ("arc", arc)] {
        let p = path_plan(path.clone());
        let plant = InternalPlant::on(model.clone(), 1.0);
        let e = run_pure_pursuit(plant, &p, 0.855, 20.0, 0.2)
            .1
            .expect("a simulated plant does not break off");
        let xt = max_cross_track(&e.trajectory, &path, 0.5);
        eprintln!(
            "{name}: max cross-track {xt:.4} m, end {:.4} m from the planned end",
            e.endpoint_error
        );
        assert!(xt < 0.05, "{name}: max cross-track error {xt:.4} m");
        assert!(
            e.endpoint_error < 0.05,
            "{name}: stopped {:.3} m from the end",
            e.endpoint_error
        );
        assert!(e.success, "{name}");
    }
}

#[test]
fn open_loop_replay_of_an_rrt_plan_at_the_planning_friction_ends_on_the_plan() {
    let l = load_scenario(&root().join("scenarios/atrv_test2.ron")).unwrap();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let p = pool
        .install(|| {
            plan(
                &l,
                &Overrides {
                    algorithm: Some(Algorithm::Rrt),
                    ..Default::default()
                },
            )
        })
        .plan
        .unwrap();
    let model = Arc::new(SimModel::from_loaded(&l));
    let e = open_loop(&model, &p, l.scenario.friction.nominal);
    assert!(e.endpoint_error < 0.01, "{}", e.endpoint_error);
    assert!(e.success);
    // A different true friction moves the end (the replay really simulates).
    let other = open_loop(&model, &p, 0.3);
    assert!(other.endpoint_error > 1e-4);
}

/// Ticks an observer saw.
#[derive(bevy_ecs::prelude::Resource, Default)]
struct Ticks(Vec<f64>);

fn count_ticks(sensed: bevy_ecs::prelude::Res<prrt::exec::Sensed>, mut ticks: bevy_ecs::prelude::ResMut<Ticks>) {
    ticks.0.push(sensed.0.t);
}

#[test]
fn an_observer_attached_to_an_execution_sees_every_control_tick() {
    use prrt::exec::{Law, Session};
    use prrt::plant::Plant;
    let model = flat_model();
    let path: Vec<(f64, f64, f64)> = (0..=20).map(|i| (i as f64 * 0.05, 0.0, 0.0)).collect();
    let mut p = path_plan(path);
    p.actions[0].steps = 40;
    let mut plant = InternalPlant::on(model, 1.0);
    plant.start(p.start).unwrap();
    let mut session = Session::new(plant, Law::open_loop(&p));
    session.world_mut().init_resource::<Ticks>();
    session.observe(count_ticks);
    let (plant, fault, ticks) = session.run_with::<Ticks>();
    assert!(fault.is_none());
    // The start and after each of the 40 steps of 5 ms.
    assert_eq!(ticks.0.len(), 41);
    assert!((ticks.0[40] - 0.2).abs() < 1e-9 && (plant.state().t - 0.2).abs() < 1e-9);
}
