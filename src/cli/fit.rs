//! `prrt fit`: fit the planning model's parameters to execution logs and write the fitted
//! vehicle (docs/FITTING.md).

use crate::fit::{self, Comparison, FitSpec, Fitted, Group, Param, Residual};
use crate::scenario::load_vehicle;
use crate::source::write_atomic;
use crate::vehicle::VehicleSpec;
use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The most cost evaluations a fit may be given (each replays every training log).
pub const MAX_EVALS: usize = 100_000;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Training logs: files or folders of `*.csv` execution logs (docs/EXECUTION_LOG.md).
    #[arg(required = true, value_name = "LOGS")]
    pub logs: Vec<PathBuf>,
    /// Held-out logs to judge the fit on (default: every fifth training log, set aside).
    #[arg(long, value_name = "LOGS", num_args = 1..)]
    pub held_out: Vec<PathBuf>,
    /// Where to write the fitted vehicle (RON; `prrt check` reads it).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// The vehicle to start from (default: the vehicle of the logs' scenario).
    #[arg(long, value_name = "FILE")]
    pub vehicle: Option<PathBuf>,
    /// The scenario every log was driven on (default: each log's `# scenario:` line).
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Parameters to fit, comma-separated (default: all).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub params: Vec<Param>,
    /// Cost evaluations to spend (each replays every training log).
    #[arg(long, default_value_t = 400)]
    pub evals: usize,
    /// Write each held-out log's residuals before and after as CSV.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Worker threads for the replays (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

pub fn run(a: Args) -> super::CliResult {
    super::count_in("--evals", a.evals, 1, MAX_EVALS)?;
    super::writable("--out", Some(&a.out))?;
    super::writable("--csv", a.csv.as_deref())?;
    let pool = super::worker_pool(a.threads)?;
    let start_vehicle = a.vehicle.as_deref().map(load_vehicle).transpose()?;
    let mut train_files = fit::expand(&a.logs)?;
    let mut held_files = fit::expand(&a.held_out)?;
    if held_files.is_empty() {
        if train_files.len() < 2 {
            return Err(super::bad_arg(
                "LOGS",
                "expected at least two logs when no --held-out logs are given",
            ));
        }
        let (keep, held): (Vec<_>, Vec<_>) = train_files.into_iter().enumerate().partition(|(i, _)| i % 5 != 4);
        train_files = keep.into_iter().map(|(_, f)| f).collect();
        held_files = held.into_iter().map(|(_, f)| f).collect();
    }
    let name = start_vehicle.as_ref().map(|v| v.name.as_str());
    let train = fit::load(&train_files, a.scenario.as_deref(), name)?;
    let base = match start_vehicle {
        Some(v) => v,
        None => train[0].loaded.vehicle.clone(),
    };
    let held = fit::load(&held_files, a.scenario.as_deref(), Some(&base.name))?;
    let spec = FitSpec {
        params: if a.params.is_empty() {
            fit::DEFAULT_PARAMS.to_vec()
        } else {
            dedup(a.params.clone())
        },
        max_evals: a.evals,
    };
    let clock = Instant::now();
    let fitted = pool
        .install(|| fit::fit(&base, &train, &held, &spec))
        .map_err(|e| super::CliError::unsuccessful(e.to_string()))?;
    let seconds = clock.elapsed().as_secs_f64();
    let report = report(&fitted, seconds, pool.current_num_threads());
    print!("{report}");
    let text = vehicle_file(&fitted, &base, &train, &held, &a, &report);
    write_atomic(&a.out, text.as_bytes())
        .map_err(|e| super::CliError::unsuccessful(format!("cannot write {}: {e}", a.out.display())))?;
    if let Some(csv) = &a.csv {
        write_atomic(csv, residual_csv(&held, &fitted.held_out).as_bytes())
            .map_err(|e| super::CliError::unsuccessful(format!("cannot write {}: {e}", csv.display())))?;
    }
    println!("wrote {}", a.out.display());
    Ok(())
}

fn dedup(mut ps: Vec<Param>) -> Vec<Param> {
    let mut seen = Vec::new();
    ps.retain(|p| {
        let new = !seen.contains(p);
        seen.push(*p);
        new
    });
    ps
}

fn mean_line(c: &Comparison) -> (Residual, Residual) {
    (fit::rollout::mean(&c.before), fit::rollout::mean(&c.after))
}

/// The fit in a few lines: residuals before and after, the values, the spreads.
fn report(f: &Fitted, seconds: f64, threads: usize) -> String {
    let mut s = String::new();
    let line = |s: &mut String, what: &str, c: &Comparison| {
        let (b, a) = mean_line(c);
        let _ = writeln!(
            s,
            "{what:<10} {:>4} logs   along-track RMS {:.3} -> {:.3} m   endpoint {:.3} -> {:.3} m",
            c.before.len(),
            b.along,
            a.along,
            b.endpoint,
            a.endpoint
        );
    };
    let _ = writeln!(
        s,
        "fit: Nelder-Mead (argmin), {} evaluations in {seconds:.1} s on {threads} threads",
        f.evals
    );
    line(&mut s, "training", &f.train);
    line(&mut s, "held out", &f.held_out);
    for (p, before, after) in &f.values {
        let _ = writeln!(s, "  {:<28} {:>12.6} -> {:<12.6}", p.field(), before, after);
    }
    if !f.spreads.is_empty() {
        let _ = writeln!(s, "per-log spread of the response terms (a scenario's `uncertainty`):");
        for sp in &f.spreads {
            let _ = writeln!(
                s,
                "  {:<28} {:.4} ± {:.4} in [{:.4}, {:.4}], explains {:.3} m{}",
                sp.param.field(),
                sp.mean,
                sp.std,
                sp.lo,
                sp.hi,
                sp.explained,
                if sp.recommended { "  (recommended)" } else { "" }
            );
        }
    }
    s
}

fn files_line(groups: &[Group]) -> String {
    let files: Vec<&Path> = groups
        .iter()
        .flat_map(|g| g.files.iter().map(PathBuf::as_path))
        .collect();
    let folders: std::collections::BTreeSet<String> = files
        .iter()
        .map(|f| f.parent().map_or(String::new(), |p| p.display().to_string()))
        .collect();
    let scenarios: Vec<String> = groups.iter().map(|g| g.loaded.path.display().to_string()).collect();
    format!(
        "{} logs in {} on {}",
        files.len(),
        folders.into_iter().collect::<Vec<_>>().join(", "),
        scenarios.join(", ")
    )
}

/// The fitted vehicle as RON, after a comment block that says where it came from.
fn vehicle_file(f: &Fitted, base: &VehicleSpec, train: &[Group], held: &[Group], a: &Args, report: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "// Fitted by `prrt fit` (prrt {}) from `{}`:",
        env!("CARGO_PKG_VERSION"),
        base.name
    );
    let _ = writeln!(
        s,
        "//   start: {}",
        a.vehicle
            .as_ref()
            .map_or("the scenario's vehicle".into(), |p| p.display().to_string())
    );
    let _ = writeln!(s, "//   training: {}", files_line(train));
    let _ = writeln!(s, "//   held out: {}", files_line(held));
    for l in report.lines() {
        let _ = writeln!(s, "// {l}");
    }
    if !f.spreads.is_empty() {
        let _ = writeln!(
            s,
            "// As model uncertainty in a scenario or calibration config (docs/SCENARIO.md), the term"
        );
        let _ = writeln!(s, "// that explains the most:");
        let _ = writeln!(s, "//   uncertainty: [");
        for (sp, term) in f
            .spreads
            .iter()
            .filter(|sp| sp.recommended)
            .filter_map(|sp| Some((sp, sp.param.term()?)))
        {
            let _ = writeln!(
                s,
                "//     (term: {term:?}, prior: TruncatedNormal(mean: {:.4}, std: {:.4}, lo: {:.4}, hi: {:.4})),",
                sp.mean,
                sp.std.max(1e-4),
                sp.lo,
                sp.hi
            );
        }
        let _ = writeln!(s, "//   ],");
    }
    let pretty = ron::ser::PrettyConfig::new().struct_names(true);
    match ron::ser::to_string_pretty(&f.vehicle, pretty) {
        Ok(body) => s.push_str(&body),
        Err(e) => {
            let _ = write!(s, "// cannot serialise: {e}");
        }
    }
    s.push('\n');
    s
}

fn residual_csv(held: &[Group], c: &Comparison) -> String {
    let mut s = String::from("log,along_before_m,endpoint_before_m,along_after_m,endpoint_after_m\n");
    let files = held.iter().flat_map(|g| g.files.iter());
    for ((f, b), a) in files.zip(&c.before).zip(&c.after) {
        let _ = writeln!(
            s,
            "{},{:.6},{:.6},{:.6},{:.6}",
            f.display(),
            b.along,
            b.endpoint,
            a.along,
            a.endpoint
        );
    }
    s
}
