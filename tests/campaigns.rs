//! The paper's experiments as campaigns, run as a user runs them on small configs: results,
//! summaries and figures, slices merged into the same result as one run, resumption, and the
//! folders and configs a campaign refuses.

use std::path::Path;

mod common;
use common::prrt;

#[test]
fn table3_campaign_runs_on_the_physics_plant() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("t3");
    let (code, stdout, err) = prrt(&[
        "experiment",
        "table3",
        "--config",
        "tests/data/table3_small.ron",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    for needle in [
        "| 1 | 2.2597 m |",
        "(0.1793)",
        "| Average |",
        "| Error scope |",
        "| 4WB | 6WB | 6WRB |",
    ] {
        assert!(stdout.contains(needle), "{needle}: {stdout}");
    }
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 6, "{csv}");
    assert!(!csv.contains("unsolved"), "{csv}");
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let scaled: f64 = f[13].parse().unwrap();
        // The FIDO-like rover ends near every plan made with an exact-speed model; the paper's
        // half-speed 6WB law overshoots (docs/REPRODUCING.md).
        if f[2] != "6WB" {
            assert!(scaled < 0.25, "{line}");
        } else {
            assert!(scaled > 0.25, "{line}");
        }
    }
    for svg in ["fig6_raw_error.svg", "fig7_scaled_error.svg"] {
        let text = std::fs::read_to_string(out.join(svg)).unwrap();
        // Two cases x three models, plus three legend swatches (and the background).
        assert_eq!(text.matches("<rect").count(), 1 + 6 + 3, "{svg}");
    }
}

#[test]
fn fig2_campaign_sharded_and_merged_equals_one_run_and_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = |n: &str| tmp.path().join(n).to_str().unwrap().to_owned();
    let cfg = "tests/data/fig2_small.ron";
    let (code, out, err) = prrt(&["experiment", "fig2", "--config", cfg, "--out", &dir("whole")]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("| pRRT | open-loop |"), "{out}");
    assert!(out.contains("Plan choice ("), "{out}");
    for (k, name) in [("0/2", "a"), ("1/2", "b")] {
        let (code, out, err) = prrt(&[
            "experiment",
            "fig2",
            "--config",
            cfg,
            "--out",
            &dir(name),
            "--shard",
            k,
            "--threads",
            "1",
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains("slice done"), "{out}");
    }
    let (code, _, err) = prrt(&["experiment", "merge", &dir("a"), &dir("b")]);
    assert_eq!(code, 0, "{err}");
    let whole = std::fs::read(tmp.path().join("whole/results.csv")).unwrap();
    assert_eq!(whole, std::fs::read(tmp.path().join("a/results.csv")).unwrap());
    assert!(String::from_utf8_lossy(&whole).starts_with("trial,planner,repetition,friction,mode,error_pct"));
    let svg = std::fs::read_to_string(tmp.path().join("whole/fig2.svg")).unwrap();
    assert_eq!(svg.matches("<polyline").count(), 4, "four curves");
    // Resuming a finished campaign runs nothing and gives the same result.
    let trial = tmp.path().join("whole/trials/trial-00000.csv");
    let before = std::fs::metadata(&trial).unwrap().modified().unwrap();
    let (code, _, _) = prrt(&["experiment", "fig2", "--config", cfg, "--out", &dir("whole")]);
    assert_eq!(code, 0);
    assert_eq!(std::fs::metadata(&trial).unwrap().modified().unwrap(), before);
    assert_eq!(whole, std::fs::read(tmp.path().join("whole/results.csv")).unwrap());
    let (code, _, err) = prrt(&[
        "experiment",
        "fig2",
        "--config",
        cfg,
        "--out",
        &dir("x"),
        "--shard",
        "2/2",
    ]);
    assert_eq!(code, 2, "{err}");
    // A folder whose manifest names an experiment prrt does not have is refused, not read as
    // fig2.
    let forged = tmp.path().join("forged");
    std::fs::create_dir_all(&forged).unwrap();
    let manifest = std::fs::read_to_string(tmp.path().join("whole/campaign.ron"))
        .unwrap()
        .replace("\"fig2\"", "\"fig3\"");
    std::fs::write(forged.join("campaign.ron"), manifest).unwrap();
    let (code, _, err) = prrt(&["experiment", "merge", forged.to_str().unwrap(), &dir("whole")]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("`fig3`"), "{err}");
}

#[test]
fn calibration_campaign_runs_end_to_end() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("cal");
    let (code, stdout, err) = prrt(&[
        "experiment",
        "calibration",
        "--config",
        "tests/data/calibration_small.ron",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("| predicted bin |"), "{stdout}");
    assert!(stdout.contains("ECE ") && stdout.contains("Brier "), "{stdout}");
    // The summary says what ran: plant, planning model, how a plan was chosen.
    assert!(
        stdout.contains("Plant: Internal. Planning model: the scenario's vehicle.") && stdout.contains("Plan choice ("),
        "{stdout}"
    );
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 4);
    assert!(
        csv.starts_with("trial,p_succ,executions,successes,mean_error_m,brier\n"),
        "{csv}"
    );
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let (p, n, k): (f64, usize, usize) = (f[1].parse().unwrap(), f[2].parse().unwrap(), f[3].parse().unwrap());
        assert!(k <= n && n == 6, "{line}");
        // The trial's Brier score from its own columns.
        let brier = (k as f64 * (1.0 - p).powi(2) + (n - k) as f64 * p * p) / n as f64;
        assert!((f[5].parse::<f64>().unwrap() - brier).abs() < 1e-5, "{line}");
        assert!(f[4].parse::<f64>().unwrap() >= 0.0, "{line}");
    }
    let bins = std::fs::read_to_string(out.join("reliability.csv")).unwrap();
    assert!(bins.lines().last().unwrap().starts_with("all,,4,24,"), "{bins}");
    assert!(bins.lines().last().unwrap().contains(",plan_sd="), "{bins}");
    // Each bin's interval with the plan spread holds its Wilson interval.
    for line in bins.lines().skip(1).filter(|l| !l.starts_with("all")) {
        let f: Vec<f64> = line.split(',').filter_map(|x| x.parse().ok()).collect();
        let (wilson, spread) = ((f[7], f[8]), (f[9], f[10]));
        assert!(spread.0 <= wilson.0 && wilson.1 <= spread.1, "{line}");
    }
    assert!(stdout.contains("with the plan spread"), "{stdout}");
    assert!(
        std::fs::read_to_string(out.join("calibration.svg"))
            .unwrap()
            .contains("<svg")
    );
}

#[test]
fn atrv_campaign_reports_next_to_the_paper() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("atrv");
    let (code, stdout, err) = prrt(&[
        "experiment",
        "atrv",
        "--config",
        "tests/data/atrv_small.ron",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    for needle in [
        "| 1 | paper | 0.407684 |",
        "| 3 | paper | 9.10327 |",
        "ours: trial 0, the median of 1",
        "Every trial:",
    ] {
        assert!(stdout.contains(needle), "{stdout}");
    }
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4);
    assert!(!csv.contains("unsolved"), "{csv}");
    // Each trial's outcome is named, in the table and the summary; the median trial's ends are
    // its own (the row's planned end is that trial's).
    let known = [
        "goal",
        "missed",
        "plan-ends-in-keep-out",
        "tip-over",
        "keep-out",
        "rock-collision",
        "stuck",
    ];
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        assert!(known.contains(&f[13]) || f[13].contains('-'), "{line}");
        assert!(
            stdout.contains(&format!("| {} | {} | {} |", f[0], f[1], f[3])),
            "{stdout}"
        );
        let planned = format!(
            "({:.3}, {:.3})",
            f[6].parse::<f64>().unwrap(),
            f[7].parse::<f64>().unwrap()
        );
        assert!(stdout.contains(&planned), "{planned} not in\n{stdout}");
    }
}

#[test]
fn campaigns_refuse_an_empty_config_and_a_folder_of_an_unknown_experiment() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("empty.ron");
    let small =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fig2_small.ron")).unwrap();
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let text = small
        .replace("repetitions: ", "repetitions: 0, // was ")
        .replace("scenario: \"", &format!("scenario: \"{}/", scenario.display()));
    std::fs::write(&cfg, text).unwrap();
    let out = tmp.path().join("out");
    let (code, _, err) = prrt(&[
        "experiment",
        "fig2",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("empty.ron") && err.contains("field `repetitions`"),
        "{err}"
    );
    let dir = tmp.path().join("other");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("campaign.ron"),
        "Campaign(experiment: \"fig3\", config: \"x.ron\", trials: 1)",
    )
    .unwrap();
    let (code, _, err) = prrt(&["experiment", "merge", dir.to_str().unwrap(), out.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("campaign.ron") && err.contains("`fig3`") && err.contains("fig2, calibration"),
        "{err}"
    );
}
