//! Paths that work from anywhere: a plan finds the scenario it was made for from any working
//! directory (and refuses another), and the shipped defaults (experiment, robot and benchmark
//! configs) are the copies built into prrt.

use std::path::Path;

mod common;
use common::{prrt, prrt_in};

#[test]
fn a_plan_finds_its_scenario_from_any_directory_and_refuses_another() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("plans");
    std::fs::create_dir_all(&dir).unwrap();
    let plan = dir.join("p.ron");
    let (code, _, err) = prrt(&[
        "plan",
        "scenarios/atrv_test1.ron",
        "--planner",
        "rrt",
        "--out",
        plan.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&plan).unwrap();
    assert!(text.contains("scenario_digest: \""), "{text}");
    // Run from a directory where `scenarios/` means nothing: the source is found from the plan.
    let run = |args: &[&str]| {
        let (code, _, err) = prrt_in(tmp.path(), args);
        (Some(code), err)
    };
    let (code, err) = run(&["execute", "plans/p.ron"]);
    assert_eq!(code, Some(0), "{err}");
    let other = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/atrv_test2.ron");
    let (code, err) = run(&["execute", "plans/p.ron", "--scenario", other.to_str().unwrap()]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("another scenario") && err.contains("--any-scenario"),
        "{err}"
    );
    let (code, err) = run(&[
        "execute",
        "plans/p.ron",
        "--scenario",
        other.to_str().unwrap(),
        "--any-scenario",
    ]);
    assert_ne!(code, Some(2), "{err}");
}

#[test]
fn shipped_defaults_work_from_any_directory() {
    let tmp = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        let (code, out, err) = prrt_in(tmp.path(), args);
        (Some(code), out, err)
    };
    // The experiment's shipped config: a slice with no trials of its own still starts.
    let (code, _, err) = run(&["experiment", "fig2", "--shard", "5/1000", "--out", "fx"]);
    assert_eq!(code, Some(0), "{err}");
    let manifest = std::fs::read_to_string(tmp.path().join("fx/campaign.ron")).unwrap();
    assert!(
        manifest.contains("<embedded>/scenarios/experiments/fig2.ron"),
        "{manifest}"
    );
    // The robot's shipped config loads; only the missing central stops it (exit 1, not 2).
    for args in [
        ["robot-sim", "--central", "127.0.0.1:1", "--duration", "0.1"].as_slice(),
        ["ipc", "probe", "--central", "127.0.0.1:1"].as_slice(),
    ] {
        let (code, _, err) = run(args);
        assert_eq!(code, Some(1), "{args:?}: {err}");
        assert!(err.contains("127.0.0.1:1"), "{args:?}: {err}");
    }
    // The benchmark's scenarios.
    let (code, out, err) = run(&["bench", "--seeds", "1"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.contains("six_discs"), "{out}");
}
