//! `prrt simulate`: drive a scenario's vehicle with fixed actions on the internal simulator.

use crate::control::DriveCommand;
use crate::planner::{MAX_CURVATURE, MAX_PLAN_SECONDS, MAX_SPEED};
use crate::sim::script::{ScriptRun, ScriptStep, batch_frictions, run_script};
use crate::sim::{BodyState, SimModel};
use crate::source::write_atomic;
use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// One `--action v,curvature,seconds`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Action {
    pub v: f64,
    pub curvature: f64,
    pub seconds: f64,
}

pub fn parse_action(s: &str) -> Result<Action, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let nums: Option<Vec<f64>> = parts
        .iter()
        .map(|p| p.parse::<f64>().ok().filter(|x| x.is_finite()))
        .collect();
    match nums.as_deref() {
        Some(&[v, curvature, seconds])
            if v.abs() <= MAX_SPEED
                && curvature.abs() <= MAX_CURVATURE
                && (0.0..=MAX_PLAN_SECONDS).contains(&seconds) =>
        {
            Ok(Action { v, curvature, seconds })
        }
        _ => Err(format!(
            "expected v,curvature,seconds with |v| <= {MAX_SPEED} m/s, |curvature| <= {MAX_CURVATURE} 1/m, \
             0 <= seconds <= {MAX_PLAN_SECONDS}, got `{s}`"
        )),
    }
}

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario RON file (default: the embedded default scenario).
    pub scenario: Option<PathBuf>,
    /// Action `v,curvature,seconds` (m/s, 1/m, s); repeat for a sequence.
    #[arg(long = "action", required = true, allow_hyphen_values = true, value_parser = parse_action)]
    pub actions: Vec<Action>,
    /// Simulate one body with this friction (default: the scenario's nominal value).
    #[arg(long, conflicts_with = "particles", allow_hyphen_values = true)]
    pub friction: Option<f64>,
    /// Simulate a Monte Carlo batch with frictions drawn from the scenario's prior.
    #[arg(long)]
    pub particles: Option<usize>,
    /// Write the trajectory of every body, every step, to this CSV.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Worker threads (default: all cores); results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    #[command(flatten)]
    pub record: crate::record::RecordArgs,
}

pub fn run(a: Args) -> super::CliResult {
    let bad = super::bad_arg;
    super::writable("--csv", a.csv.as_deref())?;
    if a.actions.is_empty() {
        return Err(bad("--action", "give at least one --action v,curvature,seconds".into()));
    }
    let total: f64 = a.actions.iter().map(|act| act.seconds).sum();
    super::flag_in("--action", total, 0.0, MAX_PLAN_SECONDS, "a total time, s,")?;
    if let Some(mu) = a.friction {
        super::friction_flag("--friction", mu)?;
    }
    if let Some(n) = a.particles {
        super::count_in("--particles", n, 1, crate::budget::MAX_PARTICLES)?;
    }
    let (path, loaded) = super::load_or_report(a.scenario)?;
    let sc = &loaded.scenario;
    let frictions = batch_frictions(&loaded, a.friction, a.particles);
    let model = Arc::new(SimModel::from_loaded(&loaded));
    let start = BodyState::at_rest(&model, sc.start.x, sc.start.y, sc.start.yaw);
    let pool = super::worker_pool(a.threads)?;
    let rec = super::open_recording(&a.record, &sc.name, &loaded.terrain)?;
    let script: Vec<ScriptStep> = a
        .actions
        .iter()
        .map(|act| ScriptStep {
            cmd: DriveCommand {
                v: act.v,
                curvature: act.curvature,
            },
            seconds: act.seconds,
        })
        .collect();
    let tracked = a.csv.is_some() || rec.is_some();
    let ScriptRun { states, tracks, steps } = pool.install(|| run_script(&model, start, &frictions, &script, tracked));
    print!(
        "{}",
        report(
            &loaded.vehicle.name,
            &path,
            &states,
            &frictions,
            steps,
            model.config.step
        )
    );
    if let Some(r) = &rec {
        let dt = model.config.step;
        let bodies: Vec<(Vec<crate::record::Pose3>, f64)> = tracks
            .iter()
            .zip(&frictions)
            .map(|(track, &mu)| {
                let mut poses = vec![(0.0, start.rigid.p.to_array(), start.rigid.q.to_array())];
                poses.extend(track.iter().enumerate().map(|(k, p)| {
                    let q = glam::DQuat::from_euler(glam::EulerRot::ZYX, p[3], p[4], p[5]);
                    ((k + 1) as f64 * dt, [p[0], p[1], p[2]], q.to_array())
                }));
                (poses, mu)
            })
            .collect();
        if let Err(e) = crate::record::log_trajectories(r, &bodies, &loaded.vehicle) {
            return Err(bad("--rerun", e));
        }
    }
    super::close_recording(rec)?;
    if let Some(csv) = &a.csv {
        let mut text = String::from("t,body,x,y,z,yaw,pitch,roll\n");
        for k in 0..steps as usize {
            for (i, track) in tracks.iter().enumerate() {
                if let Some(p) = track.get(k) {
                    let t = (k + 1) as f64 * model.config.step;
                    let _ = writeln!(
                        text,
                        "{t:.3},{i},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}",
                        p[0], p[1], p[2], p[3], p[4], p[5]
                    );
                }
            }
        }
        if let Err(e) = write_atomic(csv, text.as_bytes()) {
            return Err(bad("--csv", format!("cannot write {}: {e}", csv.display())));
        }
        println!("trajectory written to {}", csv.display());
    }
    Ok(())
}

fn report(vehicle: &str, path: &Path, states: &[BodyState], frictions: &[f64], steps: u64, dt: f64) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "simulate {}: {vehicle}, {} bod{}, {:.3} s ({steps} steps of {} ms)",
        path.display(),
        states.len(),
        if states.len() == 1 { "y" } else { "ies" },
        steps as f64 * dt,
        dt * 1000.0
    );
    let _ = writeln!(
        s,
        "{:>4} {:>8} {:>9} {:>9} {:>8} {:>8} {:>8} {:>8} {:>7}  failure",
        "body", "friction", "x", "y", "z", "yaw", "pitch", "roll", "slip"
    );
    for (i, (st, mu)) in states.iter().zip(frictions).enumerate() {
        let p = st.pose();
        let _ = writeln!(
            s,
            "{i:>4} {mu:>8.4} {:>9.4} {:>9.4} {:>8.4} {:>8.2} {:>8.2} {:>8.2} {:>7.4}  {}",
            p[0],
            p[1],
            p[2],
            p[3].to_degrees(),
            p[4].to_degrees(),
            p[5].to_degrees(),
            st.slip(),
            // A failed body stopped there: say when, not the commanded time.
            st.health.failure.map_or("none".to_owned(), |f| format!(
                "{} at {:.3} s",
                f.label(),
                st.health.steps as f64 * dt
            ))
        );
    }
    let failed = states.iter().filter(|s| s.health.failure.is_some()).count();
    let _ = writeln!(
        s,
        "{} of {} failed (angles in degrees; slip = 1 - travelled / commanded distance)",
        failed,
        states.len()
    );
    s
}
