//! Execution logs as data: `execute --log` writes one per run in the documented format, the
//! reader takes it back, and the logged commands replayed through another path of the tool
//! (`prrt simulate`, which shares no code with the executor's schedule) reach the logged end.

use prrt::exec::log::Log;
use std::path::Path;

mod common;
use common::prrt;

#[test]
fn an_executed_plan_s_log_replays_to_its_logged_end() {
    let tmp = tempfile::tempdir().unwrap();
    let (plan, logs) = (tmp.path().join("p.ron"), tmp.path().join("logs"));
    let s = |p: &Path| p.to_str().unwrap().to_owned();
    let (code, _, err) = prrt(&["plan", "scenarios/atrv_test1.ron", "--out", &s(&plan)]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = prrt(&[
        "execute",
        &s(&plan),
        "--runs",
        "2",
        "--friction-prior",
        "--log",
        &s(&logs),
    ]);
    assert_eq!(code, 0, "{err}");
    let log = Log::read(&logs.join("run-001.csv")).unwrap();
    assert_eq!(log.meta("vehicle"), Some("ATRV-Jr"));
    assert_eq!(log.meta("plant"), Some("Internal"));
    let mu: f64 = log.meta("friction").unwrap().parse().unwrap();
    // The commands as simulate actions: one per run of equal commands.
    let mut actions: Vec<(f64, f64, f64)> = Vec::new();
    for w in log.rows.windows(2) {
        let (a, b) = (w[0], w[1]);
        match actions.last_mut() {
            Some(last) if last.0 == a.v && last.1 == a.curvature => last.2 += b.t - a.t,
            _ => actions.push((a.v, a.curvature, b.t - a.t)),
        }
    }
    let mut args = vec!["simulate".to_owned(), "scenarios/atrv_test1.ron".to_owned()];
    for (v, c, t) in &actions {
        args.extend(["--action".to_owned(), format!("{v},{c},{t}")]);
    }
    args.extend(["--friction".to_owned(), format!("{mu}")]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (code, out, err) = prrt(&args);
    assert_eq!(code, 0, "{err}");
    // body friction x y ...
    let row: Vec<f64> = out
        .lines()
        .find(|l| l.trim_start().starts_with("0 "))
        .unwrap_or_else(|| panic!("{out}"))
        .split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect();
    let end = log.rows.last().unwrap();
    // Logged values carry 6 decimals; the replay integrates the same commands.
    assert!(
        (row[2] - end.x).abs() < 2e-3 && (row[3] - end.y).abs() < 2e-3,
        "replay ends at ({}, {}), the log at ({}, {})",
        row[2],
        row[3],
        end.x,
        end.y
    );
}

#[test]
fn a_broken_log_is_refused_with_its_line_and_column() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("bad.csv");
    std::fs::write(
        &path,
        "# prrt execution log v1\n# vehicle: mine\nt,x,y,yaw,v_cmd,curvature_cmd\n0,0,0,0,0.5,0\n0.1,0.05,zero,0,0.5,0\n",
    )
    .unwrap();
    let e = Log::read(&path).unwrap_err().to_string();
    assert!(e.contains("bad.csv:5:10: field `y`"), "{e}");
    // `prrt check` knows the kind from the first line.
    let (code, _, err) = prrt(&["check", path.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(":5:10: field `y`"), "{err}");
}

#[test]
fn campaign_trials_write_one_log_per_execution() {
    let tmp = tempfile::tempdir().unwrap();
    let (out, logs) = (tmp.path().join("cal"), tmp.path().join("logs"));
    let (code, _, err) = prrt(&[
        "experiment",
        "calibration",
        "--config",
        "tests/data/calibration_small.ron",
        "--out",
        out.to_str().unwrap(),
        "--logs",
        logs.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let mut files: Vec<_> = std::fs::read_dir(&logs).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    // 4 plans x 6 executions (a trial without a plan would log nothing).
    let results = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let executions: usize = results
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(2).unwrap().parse::<usize>().unwrap())
        .sum();
    assert_eq!(files.len(), executions, "{files:?}");
    for f in &files {
        let log = Log::read(f).unwrap();
        let mu: f64 = log.meta("friction").unwrap().parse().unwrap();
        assert!((0.0..=2.0).contains(&mu) && log.meta("plant").is_some() && log.rows.len() > 10);
    }
}
