//! `prrt fit` against plants: it recovers response terms a perturbed internal vehicle was
//! driven with, it lowers the held-out error of logs from the rapier3d physics plant (an engine
//! it shares no code with), its output passes `prrt check`, and bad logs are located errors.

use std::path::{Path, PathBuf};

mod common;
use common::prrt;

fn s(p: &Path) -> String {
    p.to_str().unwrap().to_owned()
}

/// Plan `scenario` and execute the plan `runs` times with frictions from the prior, logging
/// into `dir`; `extra` adds execute flags (plant, vehicle).
fn logs(tmp: &Path, scenario: &str, runs: usize, extra: &[&str], dir: &str) -> PathBuf {
    let plan = tmp.join(format!("{dir}.plan.ron"));
    let (code, _, err) = prrt(&["plan", scenario, "--out", &s(&plan)]);
    assert_eq!(code, 0, "{err}");
    let out = tmp.join(dir);
    let runs = runs.to_string();
    let mut args = vec!["execute", plan.to_str().unwrap(), "--runs", &runs, "--friction-prior"];
    args.extend_from_slice(extra);
    let log = s(&out);
    args.extend_from_slice(&["--log", &log]);
    let (code, _, err) = prrt(&args);
    assert!(code == 0 || code == 1, "{err}");
    out
}

/// `key: value` of the fitted vehicle's RON.
fn field(text: &str, key: &str) -> f64 {
    let line = text
        .lines()
        .find(|l| !l.trim_start().starts_with("//") && l.trim_start().starts_with(&format!("{key}:")))
        .unwrap_or_else(|| panic!("no {key} in\n{text}"));
    line.split(':')
        .nth(1)
        .unwrap()
        .trim()
        .trim_end_matches(',')
        .parse()
        .unwrap()
}

/// "held out N logs along-track RMS B -> A m endpoint B -> A m": (along B, A, endpoint B, A).
fn held_out(report: &str) -> (f64, f64, f64, f64) {
    let line = report
        .lines()
        .find(|l| l.starts_with("held out"))
        .expect("held-out line");
    let nums: Vec<f64> = line.split_whitespace().filter_map(|w| w.parse().ok()).collect();
    (nums[1], nums[2], nums[3], nums[4])
}

/// A fit to logs of a known truth: `vehicle` with `response` driven `runs` times on the plan
/// of `scenario`, fitted on `params` with `evals` evaluations. Returns the truth's file, the
/// fitted file, its text and the report.
fn fit_truth(
    tmp: &Path,
    (vehicle, response): (&str, &str),
    (scenario, runs): (&str, usize),
    (params, evals): (&str, &str),
) -> (PathBuf, PathBuf, String, String) {
    let text = std::fs::read_to_string(vehicle).unwrap();
    let truth = tmp.join("truth.ron");
    let body = text.trim_end().strip_suffix(')').unwrap();
    std::fs::write(&truth, format!("{body}\n    response: {response},\n)\n")).unwrap();
    let dir = logs(tmp, scenario, runs, &["--vehicle", &s(&truth)], "logs");
    let fitted = tmp.join("fitted.ron");
    let (code, report, err) = prrt(&[
        "fit",
        &s(&dir),
        "--params",
        params,
        "--evals",
        evals,
        "--out",
        &s(&fitted),
    ]);
    assert_eq!(code, 0, "{report}{err}");
    let got = std::fs::read_to_string(&fitted).unwrap();
    (truth, fitted, got, report)
}

#[test]
fn fit_recovers_the_response_a_vehicle_was_driven_with() {
    let tmp = tempfile::tempdir().unwrap();
    // The truth: the ATRV-Jr with a slow drive and strong steering.
    let (truth, fitted, got, report) = fit_truth(
        tmp.path(),
        (
            "scenarios/vehicles/atrv_jr.ron",
            "(speed_gain: 0.8, curvature_gain: 1.25)",
        ),
        ("scenarios/atrv_test1.ron", 10),
        ("speed-gain,curvature-gain", "80"),
    );
    let (code, out, err) = prrt(&["check", &s(&truth)]);
    assert_eq!(code, 0, "{out}{err}");
    let (speed, steer) = (field(&got, "speed_gain"), field(&got, "curvature_gain"));
    assert!((speed - 0.8).abs() < 0.03, "speed_gain {speed}\n{report}");
    assert!((steer - 1.25).abs() < 0.06, "curvature_gain {steer}\n{report}");
    let (before, after, _, _) = held_out(&report);
    assert!(after < 0.2 * before, "{report}");
    // The fitted file is a vehicle `check` accepts, and it says where it came from.
    let (code, out, err) = prrt(&["check", &s(&fitted)]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(got.starts_with("// Fitted by `prrt fit`"), "{got}");
    assert!(got.contains("training: 8 logs"), "{got}");
}

#[test]
fn fit_recovers_the_lateral_hold_from_side_slope_logs() {
    // Only a side slope shows the hold: across `side_slope.ron` the ideal slip law creeps
    // downhill about 0.14 m/s, a hold of 0.6 less than half of that.
    let tmp = tempfile::tempdir().unwrap();
    let (_, _, got, report) = fit_truth(
        tmp.path(),
        ("scenarios/vehicles/4wb.ron", "(lateral_hold: 0.6)"),
        ("tests/data/side_slope.ron", 6),
        ("lateral-hold", "40"),
    );
    let hold = field(&got, "lateral_hold");
    assert!((hold - 0.6).abs() < 0.05, "lateral_hold {hold}\n{report}");
}

#[test]
fn fit_lowers_the_held_out_error_of_physics_plant_logs() {
    let tmp = tempfile::tempdir().unwrap();
    let train = logs(
        tmp.path(),
        "scenarios/fig2_slope.ron",
        8,
        &["--plant", "physics"],
        "train",
    );
    let held = logs(
        tmp.path(),
        "scenarios/fig2_slope.ron",
        4,
        &["--plant", "physics"],
        "held",
    );
    let fitted = tmp.path().join("fitted.ron");
    let (code, report, err) = prrt(&[
        "fit",
        &s(&train),
        "--held-out",
        &s(&held),
        "--evals",
        "60",
        "--out",
        &s(&fitted),
    ]);
    assert_eq!(code, 0, "{report}{err}");
    // Deterministic, so the margins are not for noise: the held-out error must fall clearly.
    let (along, along_after, end, end_after) = held_out(&report);
    assert!(along_after < 0.9 * along && end_after < 0.8 * end, "{report}");
    let (code, out, err) = prrt(&["check", &s(&fitted)]);
    assert_eq!(code, 0, "{out}{err}");
}

#[test]
fn bad_and_inconsistent_logs_are_located() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = logs(tmp.path(), "scenarios/atrv_test1.ron", 2, &[], "logs");
    let good = std::fs::read_to_string(dir.join("run-000.csv")).unwrap();
    let case = |name: &str, text: String, flags: &[&str], want: &str| {
        let d = tmp.path().join(name);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::copy(dir.join("run-001.csv"), d.join("a.csv")).unwrap();
        std::fs::write(d.join("b.csv"), text).unwrap();
        let out = tmp.path().join(format!("{name}.ron"));
        let mut args = vec![
            "fit".to_owned(),
            s(&d),
            "--out".into(),
            s(&out),
            "--evals".into(),
            "5".into(),
        ];
        args.extend(flags.iter().map(|f| f.to_string()));
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (code, _, err) = prrt(&args);
        assert_eq!(code, 2, "{name}: {err}");
        assert!(err.contains(want), "{name}: want `{want}` in\n{err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(!out.exists(), "{name}: nothing is written on bad input");
    };
    let line = |key: &str| good.lines().position(|l| l.starts_with(&format!("# {key}:"))).unwrap() + 1;
    let vehicle_line = line("vehicle");
    case(
        "other_vehicle",
        good.replace("# vehicle: ATRV-Jr", "# vehicle: 6WRB"),
        &[],
        &format!("b.csv:{vehicle_line}:1: field `vehicle`: expected vehicle `ATRV-Jr`"),
    );
    let friction_line = line("friction");
    let mu = good.lines().nth(friction_line - 1).unwrap().to_owned();
    case(
        "bad_friction",
        good.replace(&mu, "# friction: lots"),
        &[],
        &format!("b.csv:{friction_line}:1: field `friction`"),
    );
    let scenario_line = line("scenario");
    case(
        "missing_scenario",
        good.replace("scenarios/atrv_test1.ron", "scenarios/nowhere.ron"),
        &[],
        &format!("b.csv:{scenario_line}:1: field `scenario`"),
    );
    let rows: Vec<&str> = good.lines().collect();
    let header = rows.iter().position(|l| l.starts_with("t,")).unwrap();
    let mut broken = rows.clone();
    broken[header + 3] = "0.010000,NaN,0,0,1,0";
    case(
        "nan_row",
        broken.join("\n"),
        &[],
        &format!("b.csv:{}:10: field `x`", header + 4),
    );
    let empty = tmp.path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let (code, _, err) = prrt(&["fit", &s(&empty), "--out", &s(&tmp.path().join("e.ron"))]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("found none"), "{err}");
    let (code, _, err) = prrt(&["fit", &s(&dir), "--out", &s(&tmp.path().join("e.ron")), "--evals", "0"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--evals"), "{err}");
}

/// Plan files of friction-only scenarios, pinned from the build before model uncertainty
/// existed (f81a696), each written one folder below the repository root (a plan records its
/// scenario's path relative to itself: `../scenarios/...`). Declaring no uncertain term draws
/// no random number.
/// (The default scenario was pinned too until #16 made it another scenario.)
///
/// Re-pinned once, on 2026-12-17 (#17): the simulator's half-turn sine and cosine became a
/// series within an ulp of libm's (`physics::small_sin_cos`), which moves every rover plan by
/// a few ulps. The f81a696 digests (atrv_test1 c2474966..., atrv_test3 0ba5482a...,
/// fig2_slope 2058682b...) still came out of that build with `SMALL_HALF_TURN` (now `SMALL_ANGLE`) set to -1
/// (libm for every turn), so nothing else about these plans changed since f81a696.
const PLANS_BEFORE_MODEL_UNCERTAINTY: [(&str, &str); 3] = [
    (
        "scenarios/atrv_test1.ron",
        "984bf1110c0123d5060a7009f64aa55ead9656ffc415b25bf27cc5fbc8149c91",
    ),
    (
        "scenarios/atrv_test3.ron",
        "4c1b5ebd928bf0dd951d725862a4137676ef63ea25c27ad9d4a140347d3c0c78",
    ),
    (
        "scenarios/fig2_slope.ron",
        "ec5d14372261b5b24b52a9e3cd590a1898145f27c7ffd0384786a33061a74b17",
    ),
];

fn plan_digest(scenario: &str, out: &Path) -> String {
    use sha2::Digest;
    let (code, _, err) = prrt(&["plan", scenario, "--out", &s(out)]);
    assert_eq!(code, 0, "{err}");
    let bytes = std::fs::read(out).unwrap();
    sha2::Sha256::digest(&bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

#[test]
fn friction_only_scenarios_plan_the_same_bytes_as_before_model_uncertainty() {
    let tmp = tempfile::Builder::new()
        .prefix(".plan-pin")
        .tempdir_in(env!("CARGO_MANIFEST_DIR"))
        .unwrap();
    for (scenario, want) in PLANS_BEFORE_MODEL_UNCERTAINTY {
        assert_eq!(plan_digest(scenario, &tmp.path().join("p.ron")), want, "{scenario}");
    }
    // And an uncertain term does change the plan: the particles drive on their draws.
    let text = std::fs::read_to_string("scenarios/default.ron").unwrap();
    let vehicles = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/vehicles");
    let uncertain = text.replacen(
        "    vehicle: File(\"vehicles/",
        &format!(
            "    uncertainty: [(term: CurvatureGain, prior: Uniform(lo: 0.8, hi: 1.2))],\n    vehicle: File(\"{}/",
            vehicles.display()
        ),
        1,
    );
    assert_ne!(uncertain, text);
    let path = tmp.path().join("uncertain.ron");
    std::fs::write(&path, uncertain).unwrap();
    let got = plan_digest(path.to_str().unwrap(), &tmp.path().join("u.ron"));
    assert_ne!(got, PLANS_BEFORE_MODEL_UNCERTAINTY[0].1);
}
