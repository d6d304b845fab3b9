//! Every numeric field of every file kind prrt reads has a finite valid range: replacing any
//! number in a shipped file (scenarios, vehicles, experiment configs, the robot config, a plan)
//! by NaN, ±inf or ±1e300 makes `prrt check` refuse it as bad input (exit 2), naming a field,
//! without a panic and before any long work. The values are generated from the files
//! themselves, so a field added later is covered without editing this test.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
const BAD: [&str; 5] = ["NaN", "inf", "-inf", "1e300", "-1e300"];

/// Byte ranges of the number literals of a RON text (outside comments and strings).
fn numbers(src: &str) -> Vec<(usize, usize)> {
    let b = src.as_bytes();
    let (mut out, mut i) = (Vec::new(), 0);
    while i < b.len() {
        match b[i] {
            b'/' if b.get(i + 1) == Some(&b'/') => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
            }
            b'"' => {
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
                i += 1;
            }
            c if c.is_ascii_alphabetic() || c == b'_' => {
                while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                    i += 1;
                }
            }
            c if c.is_ascii_digit() || (c == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit)) => {
                let start = i;
                i += 1;
                while i < b.len()
                    && (b[i].is_ascii_digit()
                        || b[i] == b'.'
                        || b[i] == b'_'
                        || b[i] == b'e'
                        || b[i] == b'E'
                        || ((b[i] == b'-' || b[i] == b'+') && matches!(b[i - 1], b'e' | b'E')))
                {
                    i += 1;
                }
                out.push((start, i));
            }
            _ => i += 1,
        }
    }
    out
}

/// A scratch copy of the repository's inputs, so relative paths inside the files resolve.
fn scratch() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for sub in ["scenarios", "assets"] {
        copy_tree(&Path::new(ROOT).join(sub), &dir.path().join(sub));
    }
    dir
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let dest = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_tree(&e.path(), &dest);
        } else {
            std::fs::copy(e.path(), dest).unwrap();
        }
    }
}

/// `prrt` under a 1 GiB address-space limit: an input that makes it allocate past the budget
/// fails the test instead of the machine.
fn bounded_prrt() -> Command {
    let mut c = Command::new("sh");
    c.args([
        "-c",
        "ulimit -v 1048576 && exec \"$0\" \"$@\"",
        env!("CARGO_BIN_EXE_prrt"),
    ]);
    c
}

fn check(dir: &Path, rel: &str) -> std::process::Output {
    bounded_prrt().args(["check", rel]).current_dir(dir).output().unwrap()
}

/// Replace each number of `rel` (inside `dir`) in turn by every value of `BAD`; `stride`
/// thins out long arrays (plans) to every stride-th number after the first 60.
fn every_number_refused(dir: &Path, rel: &str, stride: usize) {
    let path = dir.join(rel);
    let original = std::fs::read_to_string(&path).unwrap();
    let ok = check(dir, rel);
    assert_eq!(
        ok.status.code(),
        Some(0),
        "{rel} itself: {}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let spans = numbers(&original);
    assert!(!spans.is_empty(), "{rel} has no numbers");
    let mut failures = Vec::new();
    for (k, &(a, b)) in spans.iter().enumerate() {
        if k >= 60 && k % stride != 0 {
            continue;
        }
        for bad in BAD {
            let text = format!("{}{bad}{}", &original[..a], &original[b..]);
            std::fs::write(&path, &text).unwrap();
            let t = Instant::now();
            let out = check(dir, rel);
            let stderr = String::from_utf8_lossy(&out.stderr);
            let line = original[..a].matches('\n').count() + 1;
            let what = format!("{rel}:{line}: `{}` -> {bad}", &original[a..b]);
            if stderr.contains("panicked") {
                failures.push(format!("{what}: panicked\n{stderr}"));
            } else if out.status.code() != Some(2) {
                failures.push(format!("{what}: exit {:?}", out.status.code()));
            } else if !stderr.contains("error: ") {
                failures.push(format!("{what}: no located error\n{stderr}"));
            } else if t.elapsed() > Duration::from_secs(20) {
                failures.push(format!("{what}: took {:?}", t.elapsed()));
            }
        }
    }
    std::fs::write(&path, &original).unwrap();
    assert!(
        failures.is_empty(),
        "{} of the bad values were not refused:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

fn shipped(kind: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut stack = vec![PathBuf::from(ROOT).join("scenarios")];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e == "ron") {
                let text = std::fs::read_to_string(&p).unwrap();
                let first = text
                    .lines()
                    .map(str::trim)
                    .find(|l| !l.is_empty() && !l.starts_with("//"))
                    .unwrap_or_default();
                if first.starts_with(kind) {
                    out.push(p.strip_prefix(ROOT).unwrap().to_string_lossy().into_owned());
                }
            }
        }
    }
    out.sort();
    assert!(!out.is_empty(), "no shipped {kind} file");
    out
}

#[test]
fn the_number_scanner_finds_literals_only() {
    let src = "A(x: -1.5e-3, n: 4, // 7\n s: \"9\", v4: (2, 3.0))";
    let found: Vec<&str> = numbers(src).into_iter().map(|(a, b)| &src[a..b]).collect();
    assert_eq!(found, vec!["-1.5e-3", "4", "2", "3.0"]);
}

#[test]
fn every_number_of_the_default_scenario_and_vehicles_has_a_range() {
    let dir = scratch();
    every_number_refused(dir.path(), "scenarios/default.ron", 1);
    for v in shipped("Vehicle") {
        every_number_refused(dir.path(), &v, 1);
    }
}

#[test]
fn every_number_of_the_other_shipped_scenarios_has_a_range() {
    let dir = scratch();
    for s in shipped("Scenario") {
        if s != "scenarios/default.ron" {
            every_number_refused(dir.path(), &s, 1);
        }
    }
}

#[test]
fn every_number_of_the_experiment_and_robot_configs_has_a_range() {
    let dir = scratch();
    for kind in ["Fig2", "Table3", "Calibration", "Atrv", "Robot"] {
        for f in shipped(kind) {
            every_number_refused(dir.path(), &f, 1);
        }
    }
}

#[test]
fn every_number_of_a_plan_has_a_range() {
    let dir = scratch();
    let out = Command::new(env!("CARGO_BIN_EXE_prrt"))
        .args(["plan", "scenarios/default.ron", "--out", "scenarios/plan.ron"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    every_number_refused(dir.path(), "scenarios/plan.ron", 25);
}

/// Run `prrt args` from `dir`, killed after 20 s (a hang is a failure, not a stuck CI).
fn run_bounded(dir: &Path, args: &[&str]) -> (Option<i32>, String, Duration) {
    let t = Instant::now();
    let mut child = bounded_prrt()
        .args(args)
        .current_dir(dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let code = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status.code();
        }
        if t.elapsed() > Duration::from_secs(20) {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr).unwrap();
    (code, stderr, t.elapsed())
}

#[test]
fn every_numeric_flag_has_a_range_checked_before_work() {
    let dir = scratch();
    let d = dir.path();
    let (code, err, _) = run_bounded(d, &["plan", "scenarios/default.ron", "--out", "p.ron"]);
    assert_eq!(code, Some(0), "{err}");
    // (command line before the flag, the flag, its bad values). The ranges are in docs/SCENARIO.md.
    let float = ["NaN", "inf", "-inf", "1e300", "-1e300"];
    let count = ["-1", "1e300", "NaN", "99999999999999999999999"];
    let cases: Vec<(Vec<&str>, &str, &[&str])> = vec![
        (vec!["plan"], "--particles", &["0", "10000000", "-1", "NaN"]),
        (vec!["plan"], "--evaluate", &["0", "10000000", "-1", "NaN"]),
        // 3 is in range but compares evaluations the default scenario does not ask for.
        (vec!["plan"], "--candidates", &["0", "65", "-1", "NaN", "3"]),
        (vec!["plan"], "--threads", &["0", "100000", "NaN"]),
        (vec!["plan"], "--seconds", &float),
        (vec!["plan"], "--seed", &["-1", "1e300", "NaN"]),
        (vec!["simulate"], "--friction", &["-0.5", "NaN", "inf", "1e300"]),
        (vec!["simulate"], "--particles", &["0", "10000000"]),
        (vec!["simulate"], "--threads", &["0", "100000"]),
        (
            vec!["simulate"],
            "--action",
            &["1,0,1e6", "NaN,0,1", "1,inf,1", "1,0,-1", "1,0"],
        ),
        (vec!["execute", "p.ron"], "--friction", &["-0.5", "NaN", "inf", "1e300"]),
        (vec!["execute", "p.ron"], "--runs", &["0", "1e300", "100000000"]),
        (vec!["execute", "p.ron"], "--lookahead", &float),
        (
            vec!["execute", "p.ron", "--mode", "pure-pursuit"],
            "--rate",
            &["0", "1e12", "1e-9", "NaN"],
        ),
        (vec!["compare"], "--runs", &["0", "1e300", "100000000"]),
        (vec!["compare"], "--particles", &["0", "10000000"]),
        (vec!["compare"], "--threads", &["0", "100000"]),
        (vec!["compare"], "--seed", &["-1", "1e300", "NaN"]),
        (vec!["bench"], "--seeds", &["0", "1e300", "100000000"]),
        (vec!["bench"], "--threads", &["0", "100000"]),
        (vec!["bench"], "--first-seed", &["-1", "1e300", "2000000000000"]),
        (vec!["bench"], "--rounds", &["0", "1e300", "100000000"]),
        (vec!["robot-sim"], "--friction", &["-0.5", "NaN", "1e300"]),
        (vec!["robot-sim"], "--speedup", &["1e-300", "NaN", "1e300", "0"]),
        (vec!["robot-sim"], "--duration", &["NaN", "-1", "1e300"]),
        (vec!["experiment", "fig2"], "--threads", &["0", "100000"]),
        (vec!["experiment", "fig2"], "--shard", &["0/2", "3/2", "1/0", "NaN"]),
        (
            vec!["terrain", "generate", "--out", "t.asc"],
            "--size",
            &["NaNx1", "1e300x1", "-1x2", "15001x15001"],
        ),
        (
            vec!["terrain", "generate", "--out", "t.asc"],
            "--resolution",
            &["0", "NaN", "1e-300"],
        ),
        (
            vec!["terrain", "generate", "--out", "t.asc"],
            "--origin",
            &["NaN,0", "1e300,0"],
        ),
        (vec!["terrain", "generate", "--out", "t.asc"], "--seed", &count),
        (
            vec!["terrain", "generate", "--out", "t.asc", "--preset", "incline"],
            "--angle",
            &float,
        ),
        (vec!["ipc", "central"], "--port", &["70000", "-1", "NaN"]),
        (vec!["ipc", "central"], "--max-frame", &["0", "1e300", "99999999999999"]),
        (vec!["ipc", "central"], "--max-connections", &["0", "1e300", "10000000"]),
        (
            vec!["ipc", "central"],
            "--handshake-timeout",
            &["NaN", "-1", "0", "1e300"],
        ),
    ];
    let mut failures = Vec::new();
    for (prefix, flag, values) in &cases {
        for v in *values {
            let args = [prefix.as_slice(), &[flag, v]].concat();
            let (code, stderr, took) = run_bounded(d, &args);
            let what = format!("prrt {}", args.join(" "));
            if code != Some(2) {
                failures.push(format!("{what}: exit {code:?} after {took:?}\n{stderr}"));
            } else if stderr.contains("panicked") || !stderr.contains(flag) || stderr.contains("unexpected argument") {
                failures.push(format!("{what}: the message does not name {flag}:\n{stderr}"));
            }
        }
    }
    assert!(
        !std::path::Path::new(d).join("t.asc").exists(),
        "a refused terrain left a file"
    );
    assert!(
        failures.is_empty(),
        "{} flag values not refused:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
