//! The planner end to end: reference kinematics, determinism, the paper's scenarios, and the
//! claims pRRT rests on (probabilities that match the prior, plans that execute better).

use prrt::exec::open_loop;
use prrt::planner::kinematic::step;
use prrt::planner::{Overrides, Plan, plan};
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

#[test]
fn kinematic_car_reproduces_the_ompl_reference_path_bit_for_bit() {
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
    for w in rows.windows(2) {
        let (from, to) = (&w[0], &w[1]);
        let steps = (from[5] / 0.1).round() as u64;
        let mut s = (from[0], from[1], from[2]);
        for _ in 0..steps {
            s = step(s, from[3], from[4], 0.1);
        }
        assert_eq!(s.0.to_bits(), to[0].to_bits(), "x after {from:?}");
        assert_eq!(s.1.to_bits(), to[1].to_bits(), "y after {from:?}");
        assert_eq!(s.2.to_bits(), to[2].to_bits(), "yaw after {from:?}");
    }
    let last = rows.last().unwrap();
    assert!(((last[0] - 18.0).powi(2) + (last[1] - 18.0).powi(2)).sqrt() < 0.5);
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
                ((end.0 - g.x).powi(2) + (end.1 - g.y).powi(2)).sqrt() < g.tolerance,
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
    assert!(((end.0 - 18.0).powi(2) + (end.1 - 18.0).powi(2)).sqrt() < 0.5);
    // Every state on the path is valid: inside the square, outside every disc.
    let discs = [
        (6.0, 4.0, 2.0),
        (4.0, 10.0, 2.0),
        (10.0, 8.0, 2.5),
        (15.0, 5.0, 2.0),
        (9.0, 15.0, 2.0),
        (14.0, 12.0, 2.0),
    ];
    for &(x, y, _) in &p.mean_path {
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
