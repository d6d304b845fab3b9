//! Rerun recordings, read back from the `.rrd` file as a user's tool would: the entity paths of
//! docs/RERUN.md, one logged node per tree node, the `iteration` range of the plan, the same
//! plan with and without recording, and clear errors instead of panics.
#![cfg(feature = "rerun")]

use prrt::planner::Plan;
use std::collections::BTreeSet;
use std::path::Path;

mod common;
use common::prrt;

/// The recording store of an `.rrd` file.
fn load(path: &Path) -> rerun::ChunkStore {
    let mut f = std::fs::File::open(path).unwrap();
    let stores = rerun::ChunkStore::from_rrd_reader(&rerun::ChunkStoreConfig::DEFAULT, &mut f).unwrap();
    stores
        .into_iter()
        .find(|(id, _)| id.kind() == rerun::StoreKind::Recording)
        .map(|(_, s)| s)
        .expect("a recording store")
}

fn entities(store: &rerun::ChunkStore) -> BTreeSet<String> {
    store.all_entities().iter().map(|e| e.to_string()).collect()
}

#[test]
fn a_recorded_plan_holds_its_tree_and_is_the_same_plan() {
    let tmp = tempfile::tempdir().unwrap();
    let rrd = tmp.path().join("plan.rrd");
    let (with, without) = (tmp.path().join("a.ron"), tmp.path().join("b.ron"));
    let (code, _, err) = prrt(&[
        "plan",
        "scenarios/atrv_test1.ron",
        "--out",
        with.to_str().unwrap(),
        "--rerun",
        rrd.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = prrt(&["plan", "scenarios/atrv_test1.ron", "--out", without.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        std::fs::read(&with).unwrap(),
        std::fs::read(&without).unwrap(),
        "recording changed the plan"
    );
    assert!(!tmp.path().join("plan.rrd.partial").exists());

    let plan = Plan::load(&with).unwrap();
    let store = load(&rrd);
    let names = entities(&store);
    for e in [
        "/terrain/height",
        "/tree/nodes/0",
        "/tree/edges/1",
        "/tree/particles/1",
        "/tree/iteration/rejected",
        "/tree/iteration/failed",
        "/plan/path",
        "/plan/nodes",
        "/plan/summary",
        "/stats/nodes",
        "/stats/best_p_succ",
        "/stats/iterations_per_second",
    ] {
        assert!(names.contains(e), "{e} missing from {names:?}");
    }
    assert!(
        !names.contains("/terrain/friction"),
        "uniform friction drawn: {names:?}"
    );
    for e in ["plan/path", "plan/nodes", "plan/summary"] {
        // Drawn at every time, so the viewer shows the finished plan however far it has loaded.
        assert!(store.entity_has_physical_static_data(&e.into()), "{e} is not static");
    }
    let nodes = names.iter().filter(|n| n.starts_with("/tree/nodes/")).count();
    assert_eq!(nodes as u64, plan.stats.nodes, "one logged node per tree node");
    let range = store
        .time_range(&rerun::TimelineName::from_static_str("iteration"))
        .expect("an iteration timeline");
    assert_eq!(range.min().as_i64(), 1);
    assert_eq!(range.max().as_i64(), plan.stats.iterations as i64);
}

#[test]
fn executions_and_simulations_move_a_vehicle_on_sim_time() {
    let tmp = tempfile::tempdir().unwrap();
    let plan = tmp.path().join("p.ron");
    let (code, _, err) = prrt(&[
        "plan",
        "scenarios/atrv_test1.ron",
        "--planner",
        "rrt",
        "--out",
        plan.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let rrd = tmp.path().join("exec.rrd");
    let (code, _, err) = prrt(&[
        "execute",
        plan.to_str().unwrap(),
        "--runs",
        "2",
        "--friction-prior",
        "--rerun",
        rrd.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let store = load(&rrd);
    let names = entities(&store);
    for e in [
        "/plan/path",
        "/execution/run0/path",
        "/execution/run0/vehicle",
        "/execution/run0/vehicle/chassis",
        "/execution/run1/vehicle/wheels",
    ] {
        assert!(names.contains(e), "{e} missing from {names:?}");
    }
    let t = store
        .time_range(&rerun::TimelineName::from_static_str("sim_time"))
        .expect("sim_time");
    assert!(t.max().as_i64() > t.min().as_i64());

    let rrd = tmp.path().join("sim.rrd");
    let (code, _, err) = prrt(&[
        "simulate",
        "scenarios/default.ron",
        "--action",
        "1,0.1,2",
        "--particles",
        "3",
        "--rerun",
        rrd.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let names = entities(&load(&rrd));
    assert!(names.contains("/simulate/body2/vehicle"), "{names:?}");
}

#[test]
fn friction_is_drawn_only_where_it_varies() {
    // craters_png has friction patches; the recording marks them, and only them.
    let tmp = tempfile::tempdir().unwrap();
    let rrd = tmp.path().join("sim.rrd");
    let (code, _, err) = prrt(&[
        "simulate",
        "scenarios/terrains/craters_png.ron",
        "--action",
        "1,0,1",
        "--rerun",
        rrd.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let store = load(&rrd);
    assert!(
        store.entity_has_physical_static_data(&"terrain/friction".into()),
        "no friction drawn on a map with patches: {:?}",
        entities(&store)
    );
}

#[test]
fn unwritable_recordings_and_absent_viewers_are_reported_not_panics() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("p.ron");
    let (code, _, err) = prrt(&[
        "plan",
        "scenarios/atrv_test1.ron",
        "--out",
        out.to_str().unwrap(),
        "--rerun",
        "/nonexistent/dir/plan.rrd",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--rerun") && err.contains("/nonexistent/dir/plan.rrd"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.exists(), "nothing written after bad input");
    // Nobody listens on port 1: a warning, and the plan is still made.
    let (code, _, err) = prrt(&[
        "plan",
        "scenarios/atrv_test1.ron",
        "--rerun-connect",
        "rerun+http://127.0.0.1:1/proxy",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("warning: no Rerun viewer"), "{err}");
}

#[test]
fn campaigns_record_each_trial_on_request() {
    let tmp = tempfile::tempdir().unwrap();
    let (out, rrd) = (tmp.path().join("atrv"), tmp.path().join("rrd"));
    let (code, _, err) = prrt(&[
        "experiment",
        "atrv",
        "--config",
        "tests/data/atrv_small.ron",
        "--out",
        out.to_str().unwrap(),
        "--rerun-trials",
        rrd.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    for t in 0..3 {
        let names = entities(&load(&rrd.join(format!("trial-{t:05}.rrd"))));
        for e in [
            "/terrain/height",
            "/tree/nodes/0",
            "/plan/path",
            "/execution/run0/vehicle",
        ] {
            assert!(names.contains(e), "trial {t}: {e} missing");
        }
    }
}
