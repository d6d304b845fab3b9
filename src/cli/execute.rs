//! `prrt execute`: run a plan on a plant, open loop or with pure pursuit, and report the
//! endpoint error.

use crate::exec::{ExecOverrides, Execution, Executor};
use crate::planner::Plan;
use crate::rng;
use crate::scenario::{ExecMode, Loaded, PlantKind, load_vehicle};
use crate::sim::SimModel;
use crate::source::write_atomic;
use std::fmt::Write;
use std::path::PathBuf;
use std::sync::Arc;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Plan file written by `prrt plan --out`.
    pub plan: PathBuf,
    /// Scenario the plan was made for (default: the one recorded in the plan).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Execute on a scenario other than the one the plan was made for.
    #[arg(long)]
    pub any_scenario: bool,
    /// What to execute on.
    #[arg(long, value_enum, default_value = "internal")]
    pub plant: PlantKind,
    /// Vehicle file to execute with (default: the scenario's), e.g. a FIDO-like rover on the
    /// physics plant for plans made with a simpler model.
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// How to execute.
    #[arg(long, value_enum, default_value = "open-loop")]
    pub mode: ExecMode,
    /// True friction (default: the scenario's nominal value).
    #[arg(long, allow_hyphen_values = true)]
    pub friction: Option<f64>,
    /// Number of runs; with --friction-prior each draws its friction from the scenario's prior.
    #[arg(long, default_value_t = 1)]
    pub runs: usize,
    /// Draw each run's true friction from the scenario's friction prior (seeded by the
    /// scenario's seed) instead of using --friction or the nominal value.
    #[arg(long)]
    pub friction_prior: bool,
    /// Pure-pursuit lookahead, m (default: the scenario's, else 1.5 x vehicle length).
    #[arg(long, allow_hyphen_values = true)]
    pub lookahead: Option<f64>,
    /// Control rate, Hz (default: the scenario's).
    #[arg(long, allow_hyphen_values = true)]
    pub rate: Option<f64>,
    /// Write every run's metrics as CSV.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Write each run's execution log (commands and measured poses, docs/EXECUTION_LOG.md)
    /// into this folder as run-NNN.csv.
    #[arg(long, value_name = "DIR")]
    pub log: Option<PathBuf>,
    #[command(flatten)]
    pub record: crate::record::RecordArgs,
}

pub fn run(a: Args) -> super::CliResult {
    super::count_in("--runs", a.runs, 1, crate::experiments::experiment::MAX_TRIALS)?;
    if let Some(mu) = a.friction {
        super::friction_flag("--friction", mu)?;
    }
    super::writable("--csv", a.csv.as_deref())?;
    if let Some(dir) = &a.log {
        std::fs::create_dir_all(dir)
            .map_err(|e| super::bad_arg("--log", format!("cannot create {}: {e}", dir.display())))?;
        super::writable("--log", Some(&crate::exec::log::run_path(dir, 0)))?;
    }
    let (plan, loaded) = super::load_plan(&a.plan, &a.scenario, a.any_scenario)?;
    let sc = &loaded.scenario;
    let ex = &sc.execution;
    let vehicle = match &a.vehicle {
        Some(path) => load_vehicle(path)?,
        None => loaded.vehicle.clone(),
    };
    let on_vehicle = Loaded {
        vehicle: vehicle.clone(),
        ..loaded.clone()
    };
    let overrides = ExecOverrides {
        mode: Some(a.mode),
        lookahead: a.lookahead,
        rate_hz: a.rate,
    };
    let executor = match Executor::resolve(ex, &vehicle, overrides) {
        Ok(e) => e,
        Err((field, why)) => return Err(super::bad_arg(&field, why)),
    };
    let model = Arc::new(SimModel::from_loaded(&on_vehicle));
    let mut r = rng::stream(sc.seed, &[rng::purpose::EXECUTE]);
    let nominal = a.friction.or(ex.friction).unwrap_or(sc.friction.nominal);
    let rec = super::open_recording(&a.record, &sc.name, &loaded.terrain)?;
    if let Some(r) = &rec
        && let Err(e) = crate::record::log_plan(r, &plan, &loaded.terrain)
    {
        return Err(super::bad_arg("--rerun", e));
    }
    let mut rows = Vec::new();
    for i in 0..a.runs {
        let mu = if a.friction_prior {
            sc.friction.prior.sample(&mut r)
        } else {
            nominal
        };
        let plant = crate::plant::build(a.plant, &loaded, &vehicle, &model);
        let t0 = std::time::Instant::now();
        // A recording watches the run live, as an observer of its control ticks.
        let mut attached = Ok(());
        let (_, e) = executor.run_simulated_observed(plant, &plan, mu, |session| {
            if let Some(r) = &rec {
                attached = crate::record::observe_execution(session, r, i, &vehicle);
            }
        });
        if let Some(r) = &rec {
            let label = format!("run {i}, mu {mu:.3}, error {:.3} m", e.endpoint_error);
            if let Err(err) = attached.and_then(|_| crate::record::log_execution_path(r, i, &e.poses, &vehicle, &label))
            {
                return Err(super::bad_arg("--rerun", err));
            }
        }
        if let Some(dir) = &a.log {
            let meta = vec![
                ("vehicle".to_owned(), vehicle.name.clone()),
                ("plant".to_owned(), format!("{:?}", a.plant)),
                ("friction".to_owned(), format!("{mu}")),
                ("scenario".to_owned(), loaded.path.display().to_string()),
                ("run".to_owned(), i.to_string()),
            ];
            let path = crate::exec::log::run_path(dir, i);
            write_atomic(&path, crate::exec::log::Log::of(&e, meta).to_csv().as_bytes()).map_err(|err| {
                super::CliError::unsuccessful(format!("error: cannot write {}: {err}", path.display()))
            })?;
        }
        rows.push((i, mu, e, t0.elapsed().as_secs_f64()));
    }
    super::close_recording(rec)?;
    print!("{}", report(&a, &plan, &vehicle.name, &rows));
    if let Some(csv) = &a.csv {
        let mut text = String::from(
            "run,friction,end_x,end_y,end_yaw,endpoint_error,scaled_error,success,failure,sim_seconds,wall_seconds\n",
        );
        for (i, mu, e, wall) in &rows {
            let _ = writeln!(
                text,
                "{i},{mu:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{},{},{:.3},{wall:.6}",
                e.end.x,
                e.end.y,
                e.end.yaw,
                e.endpoint_error,
                e.scaled_error,
                e.success,
                e.failure.map_or("none", |f| f.label()),
                e.sim_seconds
            );
        }
        if let Err(err) = write_atomic(csv, text.as_bytes()) {
            return Err(super::bad_arg(
                "--csv",
                format!("cannot write {}: {err}", csv.display()),
            ));
        }
    }
    let missed = rows.iter().filter(|r| !r.2.success).count();
    if missed > 0 {
        return Err(super::CliError::unsuccessful(format!(
            "{missed} of {} runs did not end inside the goal",
            rows.len()
        )));
    }
    Ok(())
}

fn report(a: &Args, plan: &Plan, vehicle: &str, rows: &[(usize, f64, Execution, f64)]) -> String {
    let mut s = String::new();
    let end = plan.end();
    let _ = writeln!(
        s,
        "execute {} ({:?}, {:?} plant, {vehicle}): planned end ({:.4}, {:.4})",
        a.plan.display(),
        a.mode,
        a.plant,
        end.x,
        end.y
    );
    let _ = writeln!(
        s,
        "{:>4} {:>8} {:>9} {:>9} {:>9} {:>8} {:>7} {:>13} {:>7} {:>8}",
        "run", "friction", "end x", "end y", "error (m)", "scaled", "success", "failure", "sim s", "wall s"
    );
    for (i, mu, e, wall) in rows {
        let _ = writeln!(
            s,
            "{i:>4} {mu:>8.4} {:>9.4} {:>9.4} {:>9.4} {:>8.4} {:>7} {:>13} {:>7.2} {wall:>8.4}",
            e.end.x,
            e.end.y,
            e.endpoint_error,
            e.scaled_error,
            e.success,
            e.failure.map_or("none", |f| f.label()),
            e.sim_seconds
        );
    }
    let n = rows.len() as f64;
    let mean = rows.iter().map(|r| r.2.endpoint_error).sum::<f64>() / n;
    let ok = rows.iter().filter(|r| r.2.success).count();
    let _ = writeln!(
        s,
        "mean endpoint error {mean:.4} m, {ok} of {} within the goal tolerance",
        rows.len()
    );
    s
}
