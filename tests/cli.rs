//! The command line as a user runs it: check on the shipped files, terrain generation round trips.

use std::path::Path;
use std::process::Command;

mod common;
use common::prrt;

#[test]
fn check_prints_the_derived_geometry_and_command_table() {
    let (code, out, err) = prrt(&["check", "scenarios/vehicles/6wrb.ron"]);
    assert_eq!(code, 0, "{err}");
    // Table II: s = 0.37/2 + 0.1232 = 0.3082, h = 0.456/2 = 0.228, R_min = 1/0.2 = 5.
    assert!(out.contains("s = 0.3082 m"), "{out}");
    assert!(out.contains("h = 0.2280 m"), "{out}");
    assert!(out.contains("wheelbase 2h = 0.4560 m"), "{out}");
    assert!(out.contains("minimum turn radius 5.0000 m"), "{out}");
    // Three curvatures x six wheels.
    let rows = out
        .lines()
        .filter(|l| l.trim_start().starts_with(['0', '-']) && l.split_whitespace().count() == 4)
        .count();
    assert_eq!(rows, 18, "{out}");
}

#[test]
fn every_shipped_scenario_and_vehicle_checks() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut checked = 0;
    for dir in [
        "scenarios",
        "scenarios/vehicles",
        "scenarios/vehicles/variants",
        "scenarios/terrains",
    ] {
        for e in std::fs::read_dir(root.join(dir)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "ron") {
                let rel = p.strip_prefix(root).unwrap().to_str().unwrap().to_owned();
                let (code, out, err) = prrt(&["check", &rel]);
                assert_eq!(code, 0, "{rel}: {err}");
                assert!(out.contains(": ok"), "{rel}: {out}");
                checked += 1;
            }
        }
    }
    assert!(checked >= 8);
}

#[test]
fn default_scenario_is_embedded() {
    let tmp = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_prrt"))
        .arg("check")
        .current_dir(tmp.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stdout).contains("<embedded>/scenarios/default.ron: ok"));
}

#[test]
fn terrain_generate_writes_every_format_and_reads_back() {
    let tmp = tempfile::tempdir().unwrap();
    for (ext, preset) in [("asc", "hills"), ("png", "craters"), ("tif", "very-rough")] {
        let out = tmp.path().join(format!("t.{ext}"));
        let (code, stdout, err) = prrt(&[
            "terrain",
            "generate",
            "--preset",
            preset,
            "--size",
            "4x3",
            "--resolution",
            "0.1",
            "--origin",
            "-2,-1.5",
            "--seed",
            "9",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(stdout.contains("41 x 31 samples"), "{stdout}");
        let bytes = std::fs::read(&out).unwrap();
        let map = match ext {
            "asc" => prrt::terrain::io::read_asc(std::str::from_utf8(&bytes).unwrap()).unwrap(),
            "png" => prrt::terrain::io::read_png16(&bytes, 0.1, (0.0, 1.0), (-2.0, -1.5)).unwrap(),
            _ => prrt::terrain::io::read_geotiff(&bytes, None).unwrap(),
        };
        assert_eq!((map.nx, map.ny), (41, 31));
        assert!(
            (map.origin.0 + 2.0).abs() < 1e-9 && (map.origin.1 + 1.5).abs() < 1e-9,
            "{ext}: {:?}",
            map.origin
        );
        // No temporary file is left beside the output.
        let leftovers = std::fs::read_dir(tmp.path())
            .unwrap()
            .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().contains(".tmp"))
            .count();
        assert_eq!(leftovers, 0);
    }
}

#[test]
fn terrain_generate_rejects_bad_arguments() {
    let (code, _, err) = prrt(&["terrain", "generate", "--size", "abc", "--out", "/tmp/x.asc"]);
    assert_eq!(code, 2);
    assert!(err.contains("--size"), "{err}");
    let (code, _, err) = prrt(&["terrain", "generate", "--out", "/tmp/prrt-x.jpg"]);
    assert_eq!(code, 2);
    assert!(err.contains("--out"), "{err}");
}

#[test]
fn simulate_prints_bodies_and_writes_the_trajectory_csv() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("traj.csv");
    let args = |threads: &str, out: &str| {
        prrt(&[
            "simulate",
            "scenarios/terrains/hills_asc.ron",
            "--action",
            "1.0,0.1,1.5",
            "--action",
            "0.5,-0.2,0.5",
            "--particles",
            "6",
            "--threads",
            threads,
            "--csv",
            out,
        ])
    };
    let (code, out, err) = args("1", csv.to_str().unwrap());
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("6 bodies, 2.000 s (400 steps of 5 ms)"), "{out}");
    assert_eq!(
        out.lines().filter(|l| l.split_whitespace().count() == 10).count(),
        1 + 6,
        "{out}"
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let header = text.lines().next().unwrap();
    assert_eq!(header, "t,body,x,y,z,yaw,pitch,roll");
    assert_eq!(text.lines().count(), 1 + 6 * 400);
    // The same run on two threads writes the same bytes.
    let csv2 = tmp.path().join("traj2.csv");
    let (code, out2, _) = args("2", csv2.to_str().unwrap());
    assert_eq!(code, 0);
    assert_eq!(std::fs::read(&csv).unwrap(), std::fs::read(&csv2).unwrap());
    assert_eq!(out.replace("traj.csv", ""), out2.replace("traj2.csv", ""));
}

#[test]
fn every_copy_of_the_lane_loops_writes_the_same_trajectories() {
    // A user in doubt caps the simulator's lane loops with --simd and compares the bytes. On a
    // CPU without a level, that run takes its widest, and the check still holds.
    let tmp = tempfile::tempdir().unwrap();
    let run = |level: &str| {
        let csv = tmp.path().join(format!("{level}.csv"));
        let (code, out, err) = prrt(&[
            "simulate",
            "scenarios/atrv_test3.ron",
            "--particles",
            "24",
            "--action",
            "0.6,0.1,2",
            "--action",
            "0.4,-0.2,2",
            "--simd",
            level,
            "--csv",
            csv.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "--simd {level}: {err}");
        (std::fs::read(&csv).unwrap(), out.replace(&format!("{level}.csv"), ""))
    };
    let baseline = run("baseline");
    assert!(baseline.0.len() > 24 * 100, "a trajectory of every body");
    for level in ["avx2", "avx512"] {
        assert!(run(level) == baseline, "--simd {level} differs from the baseline");
    }
}

#[test]
fn a_failed_body_s_trajectory_ends_where_it_failed() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("fail.csv");
    // The default scenario's rock stops the body within seconds; 300 s were commanded.
    let (code, out, err) = prrt(&["simulate", "--action", "1,0,300", "--csv", csv.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("1 of 1 failed"), "{out}");
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count() - 1;
    assert!(
        rows > 0 && rows < 300 * 200 / 10,
        "{rows} rows: the track ran on after the failure"
    );
}

#[test]
fn simulate_rejects_a_bad_action() {
    let (code, _, err) = prrt(&["simulate", "--action", "1.0,abc,2"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("v,curvature,seconds"), "{err}");
}

#[test]
fn an_unknown_simd_level_is_refused_with_the_levels_there_are() {
    for args in [
        &["simulate", "--simd", "avx1024"][..],
        &["bench", "--simd", "AVX-512"][..],
    ] {
        let (code, out, err) = prrt(args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(out.is_empty(), "{args:?}: nothing runs: {out}");
        assert!(
            err.contains("--simd <LEVEL>") && err.contains("baseline, avx2, avx512"),
            "{args:?}: {err}"
        );
    }
}

#[test]
fn plan_writes_a_plan_that_reads_back_and_is_thread_independent() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b, c) = (
        tmp.path().join("a.ron"),
        tmp.path().join("b.ron"),
        tmp.path().join("c.ron"),
    );
    // The third run holds its workers to a CPU each (`--pin-threads`, a global flag).
    for (threads, out, pin) in [("1", &a, false), ("2", &b, false), ("2", &c, true)] {
        let mut args = vec![
            "plan",
            "scenarios/atrv_test2.ron",
            "--threads",
            threads,
            "--out",
            out.to_str().unwrap(),
        ];
        if pin {
            args.push("--pin-threads");
        }
        let (code, stdout, err) = prrt(&args);
        assert_eq!(code, 0, "{err}");
        for needle in [
            "solved",
            "P_succ",
            "path length",
            "build time",
            "iterations",
            "nodes",
            "particles simulated",
            "time per stage",
        ] {
            assert!(stdout.contains(needle), "summary lacks `{needle}`:\n{stdout}");
        }
    }
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&c).unwrap());
    let plan = prrt::planner::Plan::load(&a).unwrap();
    assert!(!plan.actions.is_empty() && plan.mean_path.len() > plan.actions.len());
    assert_eq!(plan.nodes.len(), plan.actions.len() + 1);
    // RRT through the same command.
    let (code, stdout, _) = prrt(&["plan", "scenarios/atrv_test2.ron", "--planner", "rrt", "--seed", "4"]);
    assert_eq!(code, 0);
    assert!(stdout.contains("Rrt, N = 1"), "{stdout}");
}

#[test]
fn plan_without_solution_exits_1_and_says_why() {
    let (code, _, err) = prrt(&["plan", "tests/data/unsolvable.ron"]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("iteration budget") && err.contains("closest node came within"),
        "{err}"
    );
}

#[test]
fn plan_runs_the_embedded_default_scenario() {
    let tmp = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_prrt"))
        .arg("plan")
        .current_dir(tmp.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("solved"));
}

#[test]
fn execute_replays_a_plan_and_writes_metrics() {
    let tmp = tempfile::tempdir().unwrap();
    let plan = tmp.path().join("p.ron");
    let csv = tmp.path().join("runs.csv");
    let (code, _, err) = prrt(&[
        "plan",
        "scenarios/atrv_test1.ron",
        "--planner",
        "rrt",
        "--out",
        plan.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, out, err) = prrt(&["execute", plan.to_str().unwrap(), "--mode", "open-loop"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("mean endpoint error 0.0000 m, 1 of 1"), "{out}");
    let (code, out, err) = prrt(&[
        "execute",
        plan.to_str().unwrap(),
        "--mode",
        "pure-pursuit",
        "--runs",
        "3",
        "--friction-prior",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("of 3 within the goal tolerance"), "{out}");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("run,friction,end_x,end_y,end_yaw,endpoint_error,scaled_error,success,failure"));
    assert_eq!(text.lines().count(), 4);
    let (code, _, err) = prrt(&["execute", "no/such/plan.ron"]);
    assert_eq!(code, 2, "{err}");
    // On ice the rover cannot follow the plan: the report is printed and the exit code says so.
    let (code, out, err) = prrt(&["execute", plan.to_str().unwrap(), "--friction", "0.02"]);
    assert_eq!(code, 1, "{out}{err}");
    assert!(out.contains("0 of 1 within the goal tolerance"), "{out}");
    assert!(err.contains("1 of 1 runs did not end inside the goal"), "{err}");
    // The same plan on the physics plant, tracked by pure pursuit, still arrives.
    let (code, out, err) = prrt(&[
        "execute",
        plan.to_str().unwrap(),
        "--plant",
        "physics",
        "--mode",
        "pure-pursuit",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("Physics plant, ATRV-Jr"), "{out}");
    assert!(out.contains("1 of 1 within the goal tolerance"), "{out}");
    let (code, _, err) = prrt(&[
        "execute",
        plan.to_str().unwrap(),
        "--plant",
        "physics",
        "--vehicle",
        "no/such/vehicle.ron",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no/such/vehicle.ron"), "{err}");
    // A bad control setting is blamed on the flag that set it.
    let (code, _, err) = prrt(&["execute", plan.to_str().unwrap(), "--rate", "0"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--rate") && !err.contains("--lookahead"), "{err}");
    let (code, _, err) = prrt(&["execute", plan.to_str().unwrap(), "--lookahead=-1"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--lookahead"), "{err}");
}

#[test]
fn out_of_range_flags_are_refused_before_any_work() {
    // Each of these used to panic, hang or allocate without bound.
    for (args, flag) in [
        (&["robot-sim", "--speedup", "1e-300"][..], "--speedup"),
        (&["robot-sim", "--duration", "NaN"][..], "--duration"),
        (&["plan", "--particles", "10000000"][..], "--particles"),
        (&["plan", "--threads", "100000"][..], "--threads"),
        (&["ipc", "central", "--max-connections", "0"][..], "--max-connections"),
        (
            &["ipc", "central", "--handshake-timeout", "inf"][..],
            "--handshake-timeout",
        ),
    ] {
        let (code, _, err) = prrt(args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(&format!("field `{flag}`")), "{args:?}: {err}");
    }
}

/// Every flag, argument and value of every subcommand says what it is for in `--help`.
#[test]
fn every_argument_has_help_text() {
    fn walk(cmd: &clap::Command, path: &str, missing: &mut Vec<String>) {
        for arg in cmd.get_arguments() {
            let id = arg.get_id().as_str();
            if id == "help" || id == "version" {
                continue;
            }
            let has = |s: Option<&clap::builder::StyledStr>| s.is_some_and(|s| !s.to_string().trim().is_empty());
            if !has(arg.get_help()) && !has(arg.get_long_help()) {
                missing.push(format!("{path} {id}"));
            }
            for v in arg.get_possible_values() {
                if v.get_help().is_none() {
                    missing.push(format!("{path} {id}={}", v.get_name()));
                }
            }
        }
        for sub in cmd.get_subcommands() {
            if sub.get_about().is_none() {
                missing.push(format!("{path} {} (no about)", sub.get_name()));
            }
            walk(sub, &format!("{path} {}", sub.get_name()), missing);
        }
    }
    let mut missing = Vec::new();
    let mut cmd = prrt::cli::command();
    cmd.build();
    walk(&cmd, "prrt", &mut missing);
    assert!(missing.is_empty(), "no help text:\n{}", missing.join("\n"));
}

/// Long work shows progress; with stderr not a terminal (here a pipe) as a plain line.
#[test]
fn a_campaign_prints_plain_progress_lines_when_stderr_is_not_a_terminal() {
    let tmp = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_prrt"))
        .args([
            "experiment",
            "calibration",
            "--config",
            "tests/data/calibration_small.ron",
            "--out",
        ])
        .arg(tmp.path().join("cal"))
        .env("PRRT_PROGRESS_SECONDS", "0")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let err = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("campaign ")).collect();
    assert_eq!(lines.len(), 4, "one line per trial: {err}");
    assert!(
        lines[1].contains(": 2/4 trials (50 %), ") && lines[1].contains("ETA"),
        "{err}"
    );
    // stdout stays the result.
    assert!(!String::from_utf8_lossy(&out.stdout).contains("trials (50 %)"));
}

/// The main job: pRRT against RRT, both executed on the physics plant at the same frictions.
/// Its pRRT row must agree with `plan` and with `execute`, which draw the same frictions.
#[test]
fn compare_agrees_with_plan_and_execute() {
    let (code, out, err) = prrt(&["compare", "--runs", "4"]);
    assert_eq!(code, 0, "{err}");
    let row = |name: &str| -> Vec<String> {
        out.lines()
            .find(|l| l.starts_with(name))
            .unwrap_or_else(|| panic!("no {name} row: {out}"))
            .split_whitespace()
            .map(str::to_owned)
            .collect()
    };
    let (p, r) = (row("pRRT/32"), row("RRT "));
    assert_eq!(r[2], "none", "RRT has no odds: {out}");
    assert!(out.contains("next: "), "{out}");
    let tmp = tempfile::Builder::new()
        .prefix(".compare")
        .tempdir_in(env!("CARGO_MANIFEST_DIR"))
        .unwrap();
    let plan = tmp.path().join("p.ron");
    let (code, pout, err) = prrt(&["plan", "--out", plan.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let planned: f64 = pout
        .split("P_succ ")
        .nth(1)
        .and_then(|r| r.split(',').next())
        .and_then(|v| v.parse().ok())
        .expect("plan prints P_succ");
    let predicted: f64 = p[2].parse().unwrap();
    assert!((planned - predicted).abs() <= 0.005, "compare {p:?}, plan {pout}");
    let (_, eout, err) = prrt(&[
        "execute",
        plan.to_str().unwrap(),
        "--plant",
        "physics",
        "--runs",
        "4",
        "--friction-prior",
    ]);
    let ok = eout
        .lines()
        .find_map(|l| {
            l.split(", ")
                .nth(1)?
                .strip_suffix(" of 4 within the goal tolerance")
                .map(str::to_owned)
        })
        .unwrap_or_else(|| panic!("{eout}{err}"));
    assert_eq!(p[3], format!("{ok}/4"), "compare {p:?}, execute {eout}");
}
