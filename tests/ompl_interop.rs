//! What an OMPL user expects: the query as flags (`--start`, `--goal`, `--goal-bias`,
//! `--anytime`), the path exported for other tools, and benchmark runs in OMPL's log format,
//! loaded by OMPL's own `ompl_benchmark_statistics.py` (Debian's ompl-demos, which CI
//! installs) into the SQLite database Planner Arena reads.

use std::path::Path;
use std::process::Command;

mod common;
use common::prrt;

const ATRV: &str = "scenarios/atrv_test1.ron";

fn plan_ron(path: &Path) -> prrt::planner::Plan {
    prrt::planner::Plan::load(path).expect("plan reads back")
}

#[test]
fn export_writes_every_node_with_its_action_and_p_reach() {
    let tmp = tempfile::tempdir().unwrap();
    let ron = tmp.path().join("p.ron");
    let csv = tmp.path().join("p.csv");
    let json = tmp.path().join("p.json");
    for export in [&csv, &json] {
        let (code, out, err) = prrt(&[
            "plan",
            ATRV,
            "--out",
            ron.to_str().unwrap(),
            "--export",
            export.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains("plan exported to"), "{out}");
    }
    let plan = plan_ron(&ron);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(prrt::planner::export::CSV_HEADER));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), plan.nodes.len());
    assert!(rows.len() >= 2, "a plan of one node proves little");
    for (i, (row, node)) in rows.iter().zip(&plan.nodes).enumerate() {
        assert_eq!(row[0], i.to_string());
        let num = |k: usize| row[k].parse::<f64>().unwrap();
        assert_eq!(num(1), node.mean.x);
        assert_eq!(num(4), node.p_reach);
        if i == 0 {
            assert_eq!(row[6], "", "the root has no action");
        } else {
            assert_eq!(num(7), plan.actions[i - 1].curvature);
            assert_eq!(row[8], plan.actions[i - 1].steps.to_string());
        }
    }
    let last_t: f64 = rows.last().unwrap()[10].parse().unwrap();
    assert!((last_t - plan.duration()).abs() < 1e-9);

    // The JSON, read by another parser than the one that wrote it.
    let check = Command::new("python3")
        .arg("-c")
        .arg(
            "import json,sys; d=json.load(open(sys.argv[1])); \
             print(len(d['nodes']), d['nodes'][0]['action'], d['nodes'][-1]['p_reach'], d['p_succ'], len(d['mean_path']))",
        )
        .arg(&json)
        .output()
        .expect("python3");
    assert!(check.status.success(), "{}", String::from_utf8_lossy(&check.stderr));
    let got = String::from_utf8_lossy(&check.stdout);
    let f: Vec<&str> = got.split_whitespace().collect();
    assert_eq!(f[0], plan.nodes.len().to_string(), "{got}");
    assert_eq!(f[1], "None", "{got}");
    assert_eq!(
        f[2].parse::<f64>().unwrap(),
        plan.nodes.last().unwrap().p_reach,
        "{got}"
    );
    assert_eq!(f[3].parse::<f64>().unwrap(), plan.p_succ, "{got}");
    assert_eq!(f[4], plan.mean_path.len().to_string(), "{got}");
}

#[test]
fn start_and_goal_flags_replace_the_query_and_are_checked_like_the_scenario() {
    let tmp = tempfile::tempdir().unwrap();
    let ron = tmp.path().join("p.ron");
    let (code, _, err) = prrt(&[
        "plan",
        "--start",
        "0.2,-0.8,0.1",
        "--goal",
        "8.5,1.0,0.6",
        "--goal-bias",
        "0.2",
        "--out",
        ron.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let p = plan_ron(&ron);
    assert_eq!((p.start.x, p.start.y, p.start.yaw), (0.2, -0.8, 0.1));
    assert_eq!((p.goal.x, p.goal.y, p.goal.tolerance), (8.5, 1.0, 0.6));
    let e = p.end();
    assert!(((e.x - 8.5).powi(2) + (e.y - 1.0).powi(2)).sqrt() < 0.6);

    for (args, flag, why) in [
        (vec!["--goal", "80,0"], "--goal", "off the map"),
        (
            vec!["scenarios/atrv_test3.ron", "--start", "3.6,-2.2,0"],
            "--start",
            "keep-out",
        ),
        (vec!["--start", "1,2"], "--start", "x,y,yaw"),
        (vec!["--goal", "1,nan"], "--goal", "finite"),
        (vec!["--goal", "5,0,-1"], "--goal", "tolerance"),
        (vec!["--goal-bias", "1.5"], "--goal-bias", "[0, 1]"),
        (vec!["--anytime", "0"], "--anytime", "seconds"),
    ] {
        let mut a = vec!["plan"];
        a.extend(&args);
        let (code, out, err) = prrt(&a);
        assert_eq!(code, 2, "{args:?}: {out}{err}");
        assert!(err.contains(flag) && err.contains(why), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn anytime_runs_the_time_given_and_keeps_the_best_plan() {
    let (code, out, err) = prrt(&["plan", ATRV, "--anytime", "0.5", "--threads", "1"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("solved"), "{out}");
    let build: f64 = out
        .split("build time ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .expect("build time");
    // A correctness check, not a timing target: anytime does not stop at the first solution.
    assert!(build >= 0.5, "{out}");
}

fn sqlite(db: &Path, query: &str) -> String {
    let out = Command::new("python3")
        .arg("-c")
        .arg("import sqlite3,sys; c=sqlite3.connect(sys.argv[1]); [print('|'.join(str(v) for v in r)) for r in c.execute(sys.argv[2])]")
        .arg(db)
        .arg(query)
        .output()
        .expect("python3");
    assert!(
        out.status.success(),
        "{query}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).trim().to_owned()
}

#[test]
fn ompl_benchmark_statistics_loads_the_log() {
    let script = [
        "/usr/bin/ompl_benchmark_statistics",
        "/usr/bin/ompl_benchmark_statistics.py",
    ]
    .into_iter()
    .find(|p| Path::new(p).exists())
    .expect("OMPL's ompl_benchmark_statistics.py: install Debian's ompl-demos (.ci/run does)");
    let tmp = tempfile::tempdir().unwrap();
    let log = tmp.path().join("prrt.log");
    let (code, out, err) = prrt(&[
        "bench",
        "--ompl-log",
        log.to_str().unwrap(),
        "--scenario",
        ATRV,
        "--seeds",
        "3",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("written"), "{out}");
    let db = tmp.path().join("bench.db");
    let run = Command::new("python3")
        .arg(script)
        .arg(&log)
        .arg("-d")
        .arg(&db)
        .output()
        .expect("run ompl_benchmark_statistics");
    assert!(
        run.status.success(),
        "{}{}",
        String::from_utf8_lossy(&run.stdout),
        String::from_utf8_lossy(&run.stderr)
    );
    assert_eq!(sqlite(&db, "SELECT name, runcount FROM experiments"), "atrv_test1|3");
    assert_eq!(
        sqlite(
            &db,
            "SELECT p.name, COUNT(*), SUM(r.solved) FROM runs r JOIN plannerConfigs p ON r.plannerid = p.id GROUP BY p.name ORDER BY p.name"
        ),
        "control_RRT|3|3\ncontrol_pRRT|3|3"
    );
    // P_succ is an extra property: a probability for pRRT, 1 for RRT's single friction.
    let ps = sqlite(
        &db,
        "SELECT MIN(r.p_succ), MAX(r.p_succ) FROM runs r JOIN plannerConfigs p ON r.plannerid = p.id WHERE p.name = 'control_pRRT'",
    );
    let v: Vec<f64> = ps.split('|').map(|x| x.parse().unwrap()).collect();
    assert!(v[0] > 0.0 && v[1] <= 1.0, "{ps}");
    let states = sqlite(
        &db,
        "SELECT MIN(graph_states), MIN(time), MIN(solution_length) FROM runs",
    );
    let v: Vec<f64> = states.split('|').map(|x| x.parse().unwrap()).collect();
    assert!(v[0] >= 2.0 && v[1] > 0.0 && v[2] > 0.0, "{states}");
    assert_eq!(
        sqlite(&db, "SELECT description FROM enums WHERE name = 'status' AND value = 6"),
        "Exact solution"
    );
}

/// Two-sample Kolmogorov-Smirnov statistic: the largest gap between the empirical CDFs.
fn ks_statistic(a: &[f64], b: &[f64]) -> f64 {
    let (mut a, mut b) = (a.to_vec(), b.to_vec());
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let (mut i, mut j, mut d) = (0, 0, 0.0f64);
    while i < a.len() && j < b.len() {
        let x = a[i].min(b[j]);
        while i < a.len() && a[i] <= x {
            i += 1;
        }
        while j < b.len() && b[j] <= x {
            j += 1;
        }
        d = d.max((i as f64 / a.len() as f64 - j as f64 / b.len() as f64).abs());
    }
    d
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    0.5 * (s[(s.len() - 1) / 2] + s[s.len() / 2])
}

/// prrt's tree at first solution on six_discs, seeds 1..=runs, with the goal sampled as `g`.
fn prrt_states(runs: u64, g: prrt::scenario::GoalSampling) -> Vec<f64> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut l = prrt::scenario::load_scenario(&root.join("scenarios/bench/six_discs.ron")).expect("six_discs loads");
    l.scenario.planner.goal_sampling = g;
    (1..=runs)
        .map(|seed| {
            let o = prrt::planner::Overrides {
                seed: Some(seed),
                ..Default::default()
            };
            let r = prrt::planner::plan(&l, &o);
            assert!(r.plan.is_some(), "seed {seed} unsolved");
            r.stats.nodes as f64
        })
        .collect()
}

/// The peer is OMPL 1.5's own control::RRT (Debian's libompl), built from
/// tools/ompl/six_discs.cpp on the same map; its goal is a region it samples random states
/// from. Both runs are seeded, so the comparison is the same on every run of the test.
#[test]
fn six_discs_tree_at_first_solution_has_ompls_distribution() {
    let tmp = tempfile::tempdir().unwrap();
    let exe = tmp.path().join("ompl_six_discs");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let build = Command::new(root.join("tools/ompl/build.sh"))
        .arg(&exe)
        .output()
        .expect("tools/ompl/build.sh");
    assert!(
        build.status.success(),
        "building the OMPL harness needs g++ and libompl-dev (.ci/run installs them): {}",
        String::from_utf8_lossy(&build.stderr)
    );
    const RUNS: u64 = 1000;
    // OMPL runs in its own process while prrt plans here, on the other core.
    let ompl_run = Command::new(&exe)
        .args(["first", &RUNS.to_string(), "7"])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .expect("run the OMPL harness");
    let region = prrt_states(RUNS, prrt::scenario::GoalSampling::Region);
    let centre = prrt_states(RUNS, prrt::scenario::GoalSampling::Centre);
    let run = ompl_run.wait_with_output().expect("the OMPL harness ends");
    assert!(run.status.success(), "OMPL harness failed");
    let text = String::from_utf8_lossy(&run.stdout);
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("mode,run,cpu_seconds,wall_seconds,states,solved"));
    let ompl: Vec<f64> = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f[5], "1", "OMPL run unsolved: {l}");
            f[4].parse().unwrap()
        })
        .collect();
    assert_eq!(ompl.len(), RUNS as usize);

    // KS at the 0.1 % level for two samples of 1000: D < 1.949 * sqrt(2 / 1000) = 0.087; and
    // the means within 10 % (the distribution has a long tail, which the mean weighs).
    let critical = 1.949 * (2.0 / RUNS as f64).sqrt();
    let d = ks_statistic(&region, &ompl);
    let ratio = mean(&region) / mean(&ompl);
    eprintln!(
        "goal region: KS D {d:.3} (critical {critical:.3}), states median {} / {}, mean {:.0} / {:.0} (prrt / OMPL)",
        median(&region),
        median(&ompl),
        mean(&region),
        mean(&ompl)
    );
    assert!(
        d < critical && (0.9..1.1).contains(&ratio),
        "goal region: KS D = {d:.3} (critical {critical:.3}), mean states ratio prrt / OMPL {ratio:.3}"
    );
    // The test tells the two samplings apart: aiming at the goal centre grows larger trees
    // (a long tail of runs that keep missing the disc).
    let d_centre = ks_statistic(&centre, &ompl);
    let ratio_centre = mean(&centre) / mean(&ompl);
    eprintln!(
        "goal centre: KS D {d_centre:.3}, states median {}, mean {:.0}",
        median(&centre),
        mean(&centre)
    );
    assert!(
        d_centre >= critical && ratio_centre >= 1.1,
        "goal centre should differ from OMPL: KS D = {d_centre:.3}, mean ratio {ratio_centre:.3}"
    );
}
