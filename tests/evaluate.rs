//! The plan evaluation (docs/PLANNER.md, "Evaluation"): an independent open-loop estimate of a
//! plan's P_succ. Checked against the executor and plant it predicts (not its own replay), and
//! for leaving the search alone.

use prrt::exec::open_loop;
use prrt::planner::components::{NodeParent, Tree, TreeNode};
use prrt::planner::{Overrides, Plan, Planner, plan};
use prrt::scenario::{Loaded, load_scenario};
use prrt::sim::SimModel;
use rand::SeedableRng;
use std::path::Path;
use std::sync::Arc;

fn load(rel: &str) -> Loaded {
    load_scenario(&Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)).unwrap()
}

fn planned(l: &Loaded, evaluate: Option<usize>, threads: usize) -> Plan {
    chosen(l, evaluate, None, threads)
}

fn chosen(l: &Loaded, evaluate: Option<usize>, candidates: Option<usize>, threads: usize) -> Plan {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        plan(
            l,
            &Overrides {
                evaluate,
                candidates,
                ..Default::default()
            },
        )
    })
    .plan
    .expect("solved")
}

/// The rate at which `p` reaches the goal when the executor drives it open loop on the
/// internal plant, over `n` frictions of a stream the planner never used.
fn executed(l: &Loaded, p: &Plan, n: usize) -> f64 {
    let model = Arc::new(SimModel::from_loaded(l));
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(99);
    let ok = (0..n)
        .filter(|_| open_loop(&model, p, l.scenario.friction.prior.sample(&mut rng)).success)
        .count();
    ok as f64 / n as f64
}

/// The binomial standard error of the difference of two rates, each over `n`.
fn se(p: f64, n: usize) -> f64 {
    (2.0 * p * (1.0 - p) / n as f64).sqrt().max(1e-3)
}

#[test]
fn the_evaluation_predicts_what_the_executor_sees_on_the_internal_plant() {
    // The held-out slope: the best plan climbs the mound's flank and about a quarter of the
    // frictions stall there, so the rate is not 0 or 1 and a wrong count of failures or of
    // the goal test shows.
    let l = load("scenarios/fig2_slope_heldout.ron");
    let n = 300;
    let p = planned(&l, Some(n), 2);
    let e = p.evaluation.expect("evaluated");
    assert_eq!((e.particles, p.p_succ), (n, e.p_succ()));
    // The executor's runs on the internal plant, on frictions of another stream.
    let seen = executed(&l, &p, n);
    eprintln!(
        "evaluated {:.3}, executed {seen:.3} of {n}, the tree said {:.3}",
        p.p_succ, e.tree_p_succ
    );
    assert!(
        (p.p_succ - seen).abs() < 4.0 * se(seen, n),
        "evaluated {} against {seen} executed",
        p.p_succ
    );
    assert!(seen > 0.05 && seen < 0.95, "a rate that can tell ({seen})");
}

#[test]
fn the_evaluation_leaves_the_search_alone_and_is_deterministic() {
    let l = load("scenarios/atrv_test3.ron");
    let bare = planned(&l, None, 1);
    assert!(bare.evaluation.is_none());
    assert!(
        !bare.to_ron().contains("evaluation"),
        "no field in plans that did not ask"
    );
    let one = planned(&l, Some(200), 1);
    let two = planned(&l, Some(200), 2);
    assert_eq!(one.to_ron(), two.to_ron(), "the same bytes on one and two threads");
    let e = one.evaluation.expect("evaluated");
    assert_eq!(e.tree_p_succ, bare.p_succ, "the tree's estimate is kept");
    let mut undone = one.clone();
    (undone.p_succ, undone.evaluation) = (e.tree_p_succ, None);
    assert_eq!(undone, bare, "only P_succ and the evaluation differ");
}

#[test]
fn an_evaluated_plan_reads_back_and_a_broken_one_is_refused() {
    let l = load("scenarios/atrv_test1.ron");
    let p = planned(&l, Some(64), 2);
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("p.ron");
    std::fs::write(&file, p.to_ron()).unwrap();
    assert_eq!(Plan::load(&file).unwrap(), p);
    let broken = p.to_ron().replace("successes: ", "successes: 1000");
    std::fs::write(&file, broken).unwrap();
    let err = Plan::load(&file).unwrap_err().to_string();
    assert!(err.contains("evaluation.successes"), "{err}");
}

#[test]
fn a_plan_chosen_among_candidates_reports_odds_the_executor_sees() {
    // The held-out slope at seed 7 ends its search with six goal nodes, and the evaluations
    // rank them differently from the tree.
    let mut l = load("scenarios/fig2_slope_heldout.ron");
    l.scenario.seed = 7;
    let n = 300;
    let best = planned(&l, Some(n), 2);
    let p = chosen(&l, Some(n), Some(8), 2);
    let e = p.evaluation.expect("evaluated");
    assert!(e.candidates > 1, "a choice to make ({} candidates)", e.candidates);
    assert!(
        (2..=e.candidates).contains(&e.tree_rank),
        "not the tree's best ({})",
        e.tree_rank
    );
    assert_eq!(
        chosen(&l, Some(n), Some(8), 1).to_ron(),
        p.to_ron(),
        "one thread or two"
    );
    // The odds reported are the winner's on particles that did not choose it: the executor,
    // on frictions of its own, sees them.
    let seen = executed(&l, &p, n);
    eprintln!(
        "chose number {} of {}: evaluated {:.3}, executed {seen:.3}; the tree's best executed {:.3}",
        e.tree_rank,
        e.candidates,
        p.p_succ,
        executed(&l, &best, n)
    );
    assert!(
        (p.p_succ - seen).abs() < 4.0 * se(seen, n),
        "evaluated {} against {seen}",
        p.p_succ
    );
    // One candidate is the tree's best, as before the choice existed, to the byte.
    assert_eq!(chosen(&l, Some(n), Some(1), 2).to_ron(), best.to_ron());
    assert!(
        !best.to_ron().contains("candidates"),
        "no new field where nothing was chosen"
    );
}

#[test]
fn the_candidates_are_different_routes() {
    let mut l = load("scenarios/fig2_slope_heldout.ron");
    l.scenario.seed = 7;
    let o = Overrides {
        evaluate: Some(100),
        candidates: Some(8),
        ..Default::default()
    };
    let mut planner = Planner::new(&l, &o);
    let until = planner.default_termination();
    planner.solve(&until);
    let routes = planner.routes();
    assert!(routes.len() > 2, "{} routes", routes.len());
    let w = planner.world();
    let up = |node: u32| {
        let mut ids = Vec::new();
        let mut e = Some(w.resource::<Tree>().entities[node as usize]);
        while let Some(entity) = e {
            ids.push(w.get::<TreeNode>(entity).unwrap().id);
            e = w.get::<NodeParent>(entity).map(|p| p.0);
        }
        ids
    };
    for (i, a) in routes.iter().enumerate() {
        assert_eq!(*up(a.node).last().unwrap(), 0, "a route starts at the root");
        for b in &routes[i + 1..] {
            assert!(a.p_succ >= b.p_succ, "best first");
            assert!(
                !up(a.node).contains(&b.node) && !up(b.node).contains(&a.node),
                "{} and {} share a route",
                a.node,
                b.node
            );
        }
    }
    // The raw list the search kept holds goal nodes on one route too: the filter has work.
    let kept = w.resource::<prrt::planner::Best>().candidates().to_vec();
    assert!(
        kept.len() > routes.len(),
        "{} kept, {} routes",
        kept.len(),
        routes.len()
    );
}
