//! What `prrt plan` and `prrt bench` say about speed: stage times that add up, and benchmark
//! runs written one per row at the stated setting.

mod common;
use common::prrt;

/// (build seconds, stage seconds summed, how they were timed) from `prrt plan`'s report.
fn stage_report(stdout: &str) -> (f64, f64, String) {
    let field = |after: &str| {
        stdout
            .split(after)
            .nth(1)
            .unwrap_or_else(|| panic!("no `{after}`: {stdout}"))
    };
    let build: f64 = field("build time ").split(' ').next().unwrap().parse().unwrap();
    let line = field("time per stage (s, ").lines().next().unwrap();
    let (how, stages) = line.split_once("): ").unwrap();
    let sum = stages
        .split(", ")
        .map(|s| s.rsplit(' ').next().unwrap().parse::<f64>().unwrap())
        .sum();
    (build, sum, how.to_owned())
}

#[test]
fn stage_times_are_exact_or_labelled_and_never_exceed_the_build() {
    // pRRT iterations are particle batches: every one is timed. The kinematic car samples.
    for (scenario, how) in [
        ("scenarios/atrv_test1.ron", "measured on every iteration"),
        ("scenarios/bench/six_discs.ron", "timed on 1 iteration in 16"),
    ] {
        let (code, stdout, err) = prrt(&["plan", scenario]);
        assert_eq!(code, 0, "{err}");
        let (build, sum, said) = stage_report(&stdout);
        assert!(said.starts_with(how), "{scenario}: {said}");
        // Printed to 4 decimals: seven roundings of at most 0.00005 each.
        assert!(
            sum <= build + 7.0 * 5e-5 + 1e-9,
            "{scenario}: stages {sum} s > build {build} s"
        );
    }
}

#[test]
fn bench_writes_every_run_and_takes_the_paper_setting() {
    let tmp = tempfile::tempdir().unwrap();
    let mut iterations = Vec::new();
    for setting in ["scenario", "paper"] {
        let csv = tmp.path().join(format!("{setting}.csv"));
        let (code, out, err) = prrt(&[
            "bench",
            "--only",
            "atrv",
            "--seeds",
            "2",
            "--setting",
            setting,
            "--runs-csv",
            csv.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(
            out.contains("prrt bench on ") && out.contains(&format!("at the {setting}")),
            "{out}"
        );
        assert!(
            !out.contains("six_discs") && !out.contains("nearest"),
            "--only atrv: {out}"
        );
        let text = std::fs::read_to_string(&csv).unwrap();
        let mut lines = text.lines();
        assert_eq!(
            lines.next(),
            Some("figure,scenario,planner,seed,wall_seconds,cpu_seconds,states,iterations,solved")
        );
        let rows: Vec<Vec<String>> = lines.map(|l| l.split(',').map(String::from).collect()).collect();
        // Three tests x two planners x two seeds, every one solved.
        assert_eq!(rows.len(), 12, "{text}");
        assert!(rows.iter().all(|r| r[0] == "atrv" && r[8] == "1"), "{text}");
        let test3: u64 = rows
            .iter()
            .filter(|r| r[1] == "atrv_test3" && r[2] == "pRRT")
            .map(|r| r[7].parse::<u64>().unwrap())
            .sum();
        iterations.push(test3);
    }
    // The paper setting (goal bias 0.05, 1 m extensions) grows far larger trees than the
    // scenario's (goal bias 0.7, 2 m).
    assert!(iterations[1] > 5 * iterations[0], "{iterations:?}");
    let (code, _, err) = prrt(&["bench", "--only", "nearest", "--runs-csv", "/nonexistent/dir/x.csv"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--runs-csv"), "{err}");
}

#[test]
fn six_discs_growth_is_also_given_at_equal_work() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("runs.csv");
    let (code, out, err) = prrt(&[
        "bench",
        "--only",
        "six-discs",
        "--seeds",
        "1",
        "--runs-csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("the same to 50000 iterations (equal work across builds), CPU ms: median"),
        "{out}"
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<Vec<&str>> = text.lines().skip(1).map(|l| l.split(',').collect()).collect();
    let figures: Vec<&str> = rows.iter().map(|r| r[0]).collect();
    assert_eq!(figures, ["first", "growth", "growth_fixed"], "{text}");
    // The equal-work run stops on its iteration count, unsolved (the goal test is off), with at
    // most one node per iteration besides the root.
    let fixed = &rows[2];
    assert_eq!((fixed[7], fixed[8]), ("50000", "0"), "{text}");
    let nodes: u64 = fixed[6].parse().unwrap();
    assert!(nodes > 10_000 && nodes <= 50_001, "{text}");
}

#[test]
fn the_threads_figure_takes_apart_what_two_threads_gave() {
    let (code, out, err) = prrt(&["bench", "--only", "threads", "--rounds", "5", "--threads", "2"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        !out.contains("six_discs") && !out.contains("ATRV"),
        "--only threads: {out}"
    );
    for vehicle in ["4WB", "6WRB"] {
        let row = |what: &str| -> &str {
            out.lines()
                .find(|l| l.starts_with(&format!("threads {vehicle:<5} {what}")))
                .unwrap_or_else(|| panic!("no `{what}` for {vehicle}: {out}"))
        };
        let median = |what: &str| -> f64 {
            let line = row(what);
            assert!(line.ends_with("n = 5)"), "{line}");
            median_of(line)
        };
        assert!(median("one thread, M wheel-steps per second") > 0.1);
        // Timing ratios: tests run side by side in CI, so only their sign is certain.
        let bound = median("the most the workers could give");
        assert!(bound > 0.0 && bound.is_finite(), "{vehicle}: bound {bound}");
        // Where each worker holds a CPU of its own, the same shard is timed on each of them,
        // and the pinned pool's slowest shard against itself alone on its CPU.
        if prrt::pool::allowed_cpus().len() >= 2 {
            let spread = median("the same shard alone on each worker's CPU, the slowest CPU's time over");
            assert!(spread >= 1.0 && spread.is_finite(), "{vehicle}: spread {spread}");
            let own = median("pinned pool, the slowest shard's time side by side over its own alone");
            assert!(own > 0.0 && own.is_finite(), "{vehicle}: {own}");
        }
        for pool in ["plain", "pinned"] {
            let speedup = median(&format!("{pool} pool, speed-up"));
            assert!(
                speedup > 0.0 && speedup.is_finite(),
                "{vehicle} {pool}: speed-up {speedup}"
            );
            // A thread is on a CPU at most as long as the wall clock runs.
            let cpu = median(&format!(
                "{pool} pool, the shards' thread CPU time over their wall time"
            ));
            assert!(cpu > 0.0 && cpu <= 1.01, "{vehicle} {pool}: CPU over wall {cpu}");
            assert!(median(&format!("{pool} pool, the slowest shard's time side by side")) > 0.0);
            assert!(median(&format!("{pool} pool, the pool's start and join")) >= 0.0);
            let shares = row(&format!("{pool} pool, runs whose shards"));
            for part in shares.split(": ").skip(1) {
                let pct: f64 = part.split(' ').next().unwrap().parse().unwrap();
                assert!((0.0..=100.0).contains(&pct), "{shares}");
            }
        }
    }
}

#[test]
fn bench_runs_the_lane_loops_asked_for_and_times_them_against_the_next_narrower() {
    let header = |out: &str| -> String {
        let first = out.lines().next().unwrap_or_default();
        first
            .split("simulator lane loops ")
            .nth(1)
            .unwrap_or_else(|| panic!("{out}"))
            .to_owned()
    };
    let (code, out, err) = prrt(&["bench", "--only", "threads", "--rounds", "2", "--simd", "baseline"]);
    assert_eq!(code, 0, "{err}");
    assert!(header(&out).starts_with("baseline (scalar)"), "{out}");
    assert!(
        !out.contains("lane loops' speed-up"),
        "nothing is narrower than the baseline: {out}"
    );
    // Uncapped: the CPU's widest, timed against the level below it where there is one.
    let (code, out, err) = prrt(&["bench", "--only", "threads", "--rounds", "2"]);
    assert_eq!(code, 0, "{err}");
    let widest = header(&out);
    assert!(!widest.contains("capped"), "{out}");
    if !widest.starts_with("baseline") {
        let level = widest.split(' ').next().unwrap();
        for vehicle in ["4WB", "6WRB"] {
            let row = out
                .lines()
                .find(|l| {
                    l.starts_with(&format!(
                        "threads {vehicle:<5} one thread, {level} lane loops' speed-up over "
                    ))
                })
                .unwrap_or_else(|| panic!("{vehicle}: {out}"));
            let median = median_of(row);
            assert!(median > 0.0 && median.is_finite(), "{row}");
        }
    }
}

/// The median a `prrt bench` spread line gives ("... median 1.234 (interquartile ...").
fn median_of(line: &str) -> f64 {
    let value = line.split("median ").nth(1).and_then(|r| r.split(' ').next());
    value
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no median in {line}"))
}
