//! Scripting a vehicle variant as docs/SCENARIO.md walks through it: what `check` derives and
//! warns about, and the variant that used to pass `check` and then fail every particle.

use std::path::Path;

mod common;
use common::prrt;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// `scenarios/vehicles/6wrb.ron` with the first line of each `set` field replaced and of each
/// `drop` field dropped (matched on the field name at the start of the line; the body's
/// `width` and `inertia` come before the wheel's).
fn variant(dir: &Path, name: &str, set: &[(&str, &str)], drop: &[&str]) -> std::path::PathBuf {
    let text = std::fs::read_to_string(Path::new(ROOT).join("scenarios/vehicles/6wrb.ron")).unwrap();
    let mut out = String::new();
    let mut skipping = false;
    let mut dropped: Vec<&str> = Vec::new();
    for line in text.lines() {
        let t = line.trim_start();
        if skipping {
            skipping = !t.starts_with("],");
            continue;
        }
        if let Some(d) = drop
            .iter()
            .find(|d| t.starts_with(&format!("{d}:")) && !dropped.contains(d))
        {
            dropped.push(d);
            // A list spans lines up to its closing `],`.
            skipping = t.ends_with('[');
            continue;
        }
        match set
            .iter()
            .find(|(f, _)| t.starts_with(&format!("{f}:")) && !dropped.contains(f))
        {
            Some((f, v)) => {
                dropped.push(f);
                out.push_str(&format!("        {f}: {v},\n"));
            }
            None => {
                out.push_str(line);
                out.push('\n');
            }
        }
    }
    let p = dir.join(format!("{name}.ron"));
    std::fs::write(&p, out).unwrap();
    p
}

fn scenario_with(dir: &Path, vehicle: &Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(Path::new(ROOT).join("scenarios/table3_case1.ron")).unwrap();
    let i = text.find("vehicle:").expect("a vehicle line");
    let end = i + text[i..].find('\n').unwrap();
    let text = format!(
        "{}vehicle: File({:?}),{}",
        &text[..i],
        vehicle.display().to_string(),
        &text[end..]
    );
    let p = dir.join("scenario.ron");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn the_80_kg_wide_variant_plans_or_check_says_why_not() {
    let tmp = tempfile::tempdir().unwrap();
    let v = variant(
        tmp.path(),
        "heavy",
        &[("width", "0.6"), ("length", "0.9"), ("mass", "80.0")],
        &[],
    );
    let (code, out, err) = prrt(&["check", v.to_str().unwrap()]);
    if code == 0 {
        // Had check passed it, it would have to plan.
        let sc = scenario_with(tmp.path(), &v);
        let (code, out, err) = prrt(&["plan", sc.to_str().unwrap()]);
        assert_eq!(code, 0, "check passed the variant but it does not plan:\n{out}\n{err}");
        return;
    }
    // The copied mounts stay at the old 0.456 m body: the 0.9 m body overhangs them by 0.222 m,
    // and the first metres of a drive on flat ground put its corner into the ground.
    assert_eq!(code, 2, "{out}{err}");
    assert!(err.contains("heavy.ron:") && err.contains("field `wheels`"), "{err}");
    assert!(
        err.contains("cannot drive on flat ground: rock-collision") && err.contains("overhangs them by 0.222 m"),
        "{err}"
    );
    assert!(err.contains("delete `wheels`"), "{err}");
    // The scenario the issue tried says the same before any planning.
    let sc = scenario_with(tmp.path(), &v);
    let (code, _, err) = prrt(&["check", sc.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("cannot drive on flat ground"), "{err}");
    // With the mounts, pivots, inertia and centre of mass derived (and the rocker bars
    // lengthened with the body, as Table II's are in proportion to it), it plans.
    let v = variant(
        tmp.path(),
        "heavy_derived",
        &[
            ("width", "0.6"),
            ("length", "0.9"),
            ("mass", "80.0"),
            ("front_bar_length", "0.54"),
            ("rear_bar_length", "0.81"),
        ],
        &["wheels", "inertia", "com_height", "rocker_pivot", "bogie_pivot"],
    );
    let (code, out, err) = prrt(&["check", v.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("static sag 0.1635 m"), "{out}");
    let sc = scenario_with(tmp.path(), &v);
    let (code, out, err) = prrt(&["plan", sc.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}{err}");
}

#[test]
fn a_variant_that_leaves_the_geometry_out_gets_it_derived_from_the_body() {
    let tmp = tempfile::tempdir().unwrap();
    let v = variant(
        tmp.path(),
        "derived",
        &[
            ("width", "0.6"),
            ("length", "0.9"),
            ("front_bar_length", "0.54"),
            ("rear_bar_length", "0.81"),
        ],
        &["wheels", "inertia", "com_height", "rocker_pivot", "bogie_pivot"],
    );
    let (code, out, err) = prrt(&["check", v.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}{err}");
    // s = 0.6/2 + 0.1232, h = 0.9/2.
    assert!(out.contains("s = 0.4232 m"), "{out}");
    assert!(
        out.contains("derived wheels: axles at x = +-0.4500 m (length/2), wheels at y = +-0.4232 m"),
        "{out}"
    );
    assert!(out.contains("derived body.com_height: 0.2005 m"), "{out}");
    assert!(out.contains("derived rocker_bogie.rocker_pivot"), "{out}");
    assert!(!out.contains("warning"), "{out}");
    let sc = scenario_with(tmp.path(), &v);
    let (code, out, err) = prrt(&["plan", sc.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}{err}");
}

#[test]
fn a_chassis_that_rests_on_the_ground_is_refused_with_the_fix() {
    let tmp = tempfile::tempdir().unwrap();
    let v = variant(tmp.path(), "sagging", &[("mass", "150.0")], &[]);
    let (code, out, err) = prrt(&["check", v.to_str().unwrap()]);
    assert_eq!(code, 2, "{out}{err}");
    assert!(err.contains("body.mass"), "{err}");
    assert!(
        err.contains("rests on flat ground") && err.contains("suspension.stiffness above"),
        "{err}"
    );
    assert!(err.contains(":"), "a located error: {err}");
}

#[test]
fn shipped_vehicles_raise_no_warning() {
    for v in ["4wb", "6wb", "6wrb", "atrv_jr", "fido_like"] {
        let (code, out, err) = prrt(&["check", &format!("scenarios/vehicles/{v}.ron")]);
        assert_eq!(code, 0, "{v}: {err}");
        assert!(!out.contains("warning"), "{v}: {out}");
        assert!(out.contains("torque margin on a"), "{v}: {out}");
    }
}
