//! `prrt check FILE`: validate and show what the file derives.

use crate::control::{DriveCommand, wheel_commands};
use crate::diag::top_level_name;
use crate::scenario::{Loaded, PAPER_SPEED, load_scenario, load_vehicle};
use crate::source;
use crate::terrain::Terrain;
use crate::vehicle::VehicleSpec;
use std::fmt::Write;
use std::path::{Path, PathBuf};

pub fn run(file: Option<PathBuf>) -> super::CliResult {
    let path = file.unwrap_or_else(source::default_scenario);
    if source::read_text(&path).is_ok_and(|t| t.starts_with(crate::exec::log::MAGIC)) {
        let log = crate::exec::log::Log::read(&path)?;
        let (first, last) = (log.rows[0], log.rows[log.rows.len() - 1]);
        println!(
            "execution log {}: ok\n  {} samples over {:.3} s, from ({:.3}, {:.3}) to ({:.3}, {:.3}); {}",
            path.display(),
            log.rows.len(),
            last.t - first.t,
            first.x,
            first.y,
            last.x,
            last.y,
            log.meta
                .iter()
                .map(|(k, v)| format!("{k}: {v}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
        return Ok(());
    }
    if source::read_text(&path).is_ok_and(|t| top_level_name(&t).as_deref() == Some("Robot")) {
        let (_, c) = super::robot::load_config(&Some(path.clone()))?;
        println!(
            "robot {}: ok
  drive {} `{}`, odometry {} `{}` at {} Hz; watchdog {} ms",
            path.display(),
            c.drive.name,
            c.drive.format,
            c.odometry.name,
            c.odometry.format,
            c.odometry_rate_hz,
            c.watchdog_ms
        );
        return Ok(());
    }
    let kind = source::read_text(&path).ok().and_then(|t| top_level_name(&t));
    if let Some(trials) = check_experiment(kind.as_deref(), &path) {
        println!(
            "{} campaign {}: ok, {} trials",
            kind.unwrap_or_default(),
            path.display(),
            trials?
        );
        return Ok(());
    }
    if source::read_text(&path).is_ok_and(|t| top_level_name(&t).as_deref() == Some("Plan")) {
        let p = crate::planner::Plan::load(&path)?;
        println!(
            "plan {}: ok\n  {:?} on {}, {} actions, {:.2} s to drive, P_succ {:.4}",
            path.display(),
            p.algorithm,
            p.scenario,
            p.actions.len(),
            p.duration(),
            p.p_succ
        );
        return Ok(());
    }
    if is_vehicle_file(&path) {
        let v = load_vehicle(&path)?;
        flat_ground(&v, &path, "", PAPER_SPEED)?;
        print!("vehicle {}: ok\n{}", path.display(), describe_vehicle(&v, PAPER_SPEED));
    } else {
        let l = load_scenario(&path)?;
        match &l.vehicle_path {
            Some(p) => flat_ground(&l.vehicle, p, "", l.scenario.planner.speed)?,
            None => flat_ground(&l.vehicle, &path, "vehicle.", l.scenario.planner.speed)?,
        }
        print!("{}", describe_scenario(&l));
    }
    Ok(())
}

/// Drive the vehicle on flat ground ([`crate::sim::script::flat_ground_trial`]): one that fails
/// there fails every particle of every plan, so `check` refuses it, saying why.
fn flat_ground(v: &VehicleSpec, file: &Path, prefix: &str, speed: f64) -> super::CliResult {
    let Some((failure, t)) = crate::sim::script::flat_ground_trial(v, speed) else {
        return Ok(());
    };
    let st = crate::vehicle::stance(v);
    let mounts_off = !crate::vehicle::consistency(v, &v.derived).warnings.is_empty();
    let field = if mounts_off { "wheels" } else { "body.mass" };
    let reach = v.wheels.iter().map(|m| m.x.abs()).fold(0.0, f64::max);
    let why = if mounts_off {
        format!(
            "the explicit wheels reach x = +-{reach:.3} m but the body is {:.3} m long, so it overhangs them by {:.3} m and \
pitches into the ground; delete `wheels` to derive the mounts from the body",
            v.body.length,
            v.body.length / 2.0 - reach
        )
    } else {
        "the chassis sits too low for the pitch and roll of driving: stiffer springs, less mass or a higher body"
            .to_owned()
    };
    let text = source::read_text(file).unwrap_or_default();
    let fields = crate::diag::locate_fields(&text);
    let mut c = crate::diag::Checker::new(file, &fields);
    c.error(
        &format!("{prefix}{field}"),
        format!(
            "the vehicle cannot drive on flat ground: {} after {t:.2} s of a {speed:.2} m/s drive (3 s straight, then the tightest turn); \
at rest the underside is {:.3} m above the ground (static sag {:.3} m); {why}",
            failure.label(),
            st.clearance,
            st.sag
        ),
    );
    Err(super::CliError::BadInput(c.finish()))
}

/// An experiment config, checked as its campaign would check it (`None`: not one).
fn check_experiment(kind: Option<&str>, path: &Path) -> Option<Result<usize, crate::diag::Diagnostics>> {
    use crate::experiments::experiment::check;
    use crate::experiments::{atrv::Atrv, calibration::Calibration, fig2::Fig2, table3::Table3};
    Some(match kind? {
        "Fig2" => check::<Fig2>(path),
        "Calibration" => check::<Calibration>(path),
        "Atrv" => check::<Atrv>(path),
        "Table3" => check::<Table3>(path),
        _ => return None,
    })
}

/// Human summary of a loaded scenario.
pub fn describe_scenario(l: &Loaded) -> String {
    let sc = &l.scenario;
    let mut s = String::new();
    let _ = writeln!(s, "scenario {}: ok", l.path.display());
    let _ = writeln!(s, "  name: {}, seed {}", sc.name, sc.seed);
    s.push_str(&describe_terrain(&l.terrain));
    let _ = writeln!(
        s,
        "  friction: nominal {}, prior {:?}, {} patch(es)",
        sc.friction.nominal,
        sc.friction.prior,
        sc.friction.patches.len()
    );
    let _ = writeln!(
        s,
        "  obstacles: {} rock(s), {} keep-out zone(s)",
        sc.obstacles.rocks.len(),
        sc.obstacles.keep_out.len()
    );
    let _ = writeln!(s, "  start: ({}, {}, yaw {} rad)", sc.start.x, sc.start.y, sc.start.yaw);
    let d = ((sc.goal.x - sc.start.x).powi(2) + (sc.goal.y - sc.start.y).powi(2)).sqrt();
    let _ = writeln!(
        s,
        "  goal: ({}, {}) +- {} m, {:.4} m from the start",
        sc.goal.x, sc.goal.y, sc.goal.tolerance, d
    );
    let _ = writeln!(
        s,
        "  planner: {:?}, N = {}, speed {:.4} m/s",
        sc.planner.algorithm, sc.planner.particles, sc.planner.speed
    );
    match &l.vehicle_path {
        Some(p) => {
            let _ = writeln!(s, "vehicle {} ({})", l.vehicle.name, p.display());
        }
        None => {
            let _ = writeln!(s, "vehicle {} (inline)", l.vehicle.name);
        }
    }
    s.push_str(&describe_vehicle(&l.vehicle, sc.planner.speed));
    s
}

fn describe_terrain(t: &Terrain) -> String {
    let m = &t.map;
    let (x0, y0, x1, y1) = m.bounds();
    let (lo, hi) = m.height_range();
    format!(
        "  terrain: {} x {} samples at {} m, x [{x0:.3}, {x1:.3}] y [{y0:.3}, {y1:.3}], height {lo:.3}..{hi:.3} m\n",
        m.nx, m.ny, m.resolution
    )
}

/// Derived geometry and the wheel-command table at curvature 0, +max and -max.
pub fn describe_vehicle(v: &VehicleSpec, speed: f64) -> String {
    let g = v.geometry();
    let mut s = String::new();
    let _ = writeln!(s, "  control law: {} ({:?})", v.control.label(), v.control);
    let _ = writeln!(s, "  s = {:.4} m (half track: width/2 + wheel width)", g.s);
    let _ = writeln!(
        s,
        "  h = {:.4} m (half length), wheelbase 2h = {:.4} m",
        g.h,
        g.wheelbase()
    );
    let _ = writeln!(
        s,
        "  max curvature {:.4} 1/m, minimum turn radius {:.4} m",
        v.limits.max_curvature,
        v.min_turn_radius()
    );
    for (field, value) in &v.derived {
        let _ = writeln!(s, "  derived {field}: {value}");
    }
    let st = crate::vehicle::stance(v);
    let _ = writeln!(
        s,
        "  at rest on flat ground: static sag {:.4} m, chassis underside {:.4} m above the ground",
        st.sag, st.clearance
    );
    let _ = writeln!(
        s,
        "  torque margin on a {:.0} degree slope: {:.1}x ({:.1} N*m needed per wheel, limits.max_torque {} N*m)",
        st.slope_deg, st.torque_margin, st.torque_needed, v.limits.max_torque
    );
    for (field, message) in crate::vehicle::consistency(v, &v.derived).warnings {
        let _ = writeln!(s, "  warning: {field}: {message}");
    }
    let _ = writeln!(s, "  wheel commands at v = {speed:.4} m/s:");
    let _ = writeln!(
        s,
        "    {:>10}  {:>5}  {:>12}  {:>11}",
        "curvature", "wheel", "speed (m/s)", "steer (deg)"
    );
    for k in [0.0, v.limits.max_curvature, -v.limits.max_curvature] {
        for (role, c) in wheel_commands(&v.control, &g, &v.limits, DriveCommand { v: speed, curvature: k }) {
            let _ = writeln!(
                s,
                "    {:>10.4}  {:>5}  {:>12.4}  {:>11.3}",
                k,
                role.short(),
                c.speed,
                c.steer.to_degrees()
            );
        }
    }
    s
}

/// Whether `path` holds a vehicle (top-level `Vehicle(...)`) rather than a scenario.
pub fn is_vehicle_file(path: &Path) -> bool {
    source::read_text(path)
        .ok()
        .and_then(|t| top_level_name(&t))
        .is_some_and(|n| n == "Vehicle")
}
