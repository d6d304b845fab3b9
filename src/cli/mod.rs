//! The `prrt` command line. Each subcommand lives in its own file and returns a [`CliResult`];
//! this one parses arguments, and `main` maps the result to an exit code ([`error`]).

mod bench;
mod bench_threads;
mod check;
mod compare;
pub mod error;
mod execute;
mod experiment;
mod fit;
mod ompl_log;
mod plan;
mod query;
mod robot;
mod simulate;
mod terrain;

pub use error::{CliError, CliResult, EXIT_BAD_INPUT, EXIT_UNSUCCESSFUL};

use crate::sim::stages::simd::{self, Simd};
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "prrt",
    version,
    about = "Particle RRT path planning for rovers on uncertain, very rough terrain"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    /// Hold each worker thread to a CPU of its own. For hosts that pack threads onto few CPUs
    /// (some virtual machines) and for dedicated robot computers; on a machine busy with other
    /// work it can be slower (docs/BENCHMARKS.md, "Two threads").
    #[arg(long, global = true)]
    pub pin_threads: bool,
    /// The widest copy of the simulator's lane loops to run (default: the widest the CPU has).
    /// Every copy gives the same bits; this compares their speed, or checks that they agree.
    #[arg(long, global = true, value_enum, value_name = "LEVEL")]
    pub simd: Option<Simd>,
}

/// `--pin-threads`, for [`worker_pool`]: set once per run, before any pool is built.
static PIN_THREADS: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Validate a scenario or vehicle file and print what it derives.
    Check {
        /// Scenario or vehicle RON file (default: the embedded default scenario).
        file: Option<PathBuf>,
    },
    /// Plan with pRRT and with RRT, execute both plans on the physics plant under the
    /// friction prior, and print predicted against observed success (the main job).
    Compare(compare::Args),
    /// Plan a path with pRRT (or RRT) and write it.
    Plan(plan::Args),
    /// Drive the scenario's vehicle with fixed actions on the internal simulator.
    Simulate(simulate::Args),
    /// Execute a plan on a plant, open loop or with pure pursuit.
    Execute(execute::Args),
    /// The paper's experiments as campaigns.
    Experiment {
        #[command(subcommand)]
        command: experiment::ExperimentCommand,
    },
    /// Fit the planning model's parameters to execution logs and write the fitted vehicle.
    Fit(fit::Args),
    /// Planner benchmarks as medians over seeds, or runs in OMPL's benchmark log format.
    Bench(bench::Args),
    /// Terrain tools.
    Terrain {
        #[command(subcommand)]
        command: terrain::TerrainCommand,
    },
    /// CMU IPC tools.
    Ipc {
        #[command(subcommand)]
        command: robot::IpcCommand,
    },
    /// A simulated ATRV-Jr module: drives on IPC drive commands, publishes odometry.
    RobotSim(robot::SimArgs),
    /// Execute a plan on a robot over IPC and print the §V report.
    Drive(robot::DriveArgs),
}

/// Parse `std::env::args`, run, print any error once and return its exit code.
pub fn main() -> ExitCode {
    let parsed = command()
        .try_get_matches()
        .and_then(|m| <Cli as clap::FromArgMatches>::from_arg_matches(&m));
    let cli = match parsed {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { EXIT_BAD_INPUT } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => e.report(),
    }
}

/// The parser, with negative numbers taken as values everywhere (`--friction -0.5`,
/// `--start -1,2,0`), as every numeric flag of a planner expects.
pub fn command() -> clap::Command {
    fn negatives(c: clap::Command) -> clap::Command {
        c.allow_negative_numbers(true).mut_subcommands(negatives)
    }
    negatives(<Cli as clap::CommandFactory>::command())
}

pub fn run(cli: Cli) -> CliResult {
    PIN_THREADS.store(cli.pin_threads, std::sync::atomic::Ordering::Relaxed);
    simd::limit(cli.simd.unwrap_or(Simd::Avx512));
    match cli.command {
        Command::Check { file } => check::run(file),
        Command::Plan(a) => plan::run(a),
        Command::Compare(a) => compare::run(a),
        Command::Terrain { command } => terrain::run(command),
        Command::Bench(a) => bench::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Fit(a) => fit::run(a),
        Command::Execute(a) => execute::run(a),
        Command::Experiment { command } => experiment::run(command),
        Command::Ipc { command } => robot::run_ipc(command),
        Command::RobotSim(a) => robot::run_sim(a),
        Command::Drive(a) => robot::run_drive(a),
    }
}

/// A bad command-line argument (exit code 2).
pub(crate) fn bad_arg(field: &str, message: impl Into<String>) -> CliError {
    CliError::flag(field, message)
}

/// A numeric flag must lie in `[lo, hi]` (the ranges are listed in docs/BUDGETS.md); `what`
/// names the quantity for the message ("a friction", "seconds").
pub(crate) fn flag_in(flag: &str, v: f64, lo: f64, hi: f64, what: &str) -> CliResult {
    use crate::diag::num;
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(bad_arg(
            flag,
            format!("expected {what} in [{}, {}], got {}", num(lo), num(hi), num(v)),
        ))
    }
}

/// A count flag must lie in `lo..=hi`.
pub(crate) fn count_in(flag: &str, n: usize, lo: usize, hi: usize) -> CliResult {
    if (lo..=hi).contains(&n) {
        Ok(())
    } else {
        Err(bad_arg(flag, format!("expected {lo}..={hi}, got {n}")))
    }
}

/// The output file a flag names must be writable: checked before the work it would hold.
pub(crate) fn writable(flag: &str, path: Option<&std::path::Path>) -> CliResult {
    match path {
        Some(p) => {
            crate::source::probe_writable(p).map_err(|e| bad_arg(flag, format!("cannot write {}: {e}", p.display())))
        }
        None => Ok(()),
    }
}

/// Friction coefficients a flag may give, as the scenario field.
pub(crate) fn friction_flag(flag: &str, mu: f64) -> CliResult {
    flag_in(flag, mu, 0.0, crate::scenario::MAX_FRICTION, "a friction coefficient")
}

/// Load a scenario (`None` = the embedded default), or report why not.
pub(crate) fn load_or_report(path: Option<PathBuf>) -> CliResult<(PathBuf, crate::scenario::Loaded)> {
    let path = path.unwrap_or_else(crate::source::default_scenario);
    let l = crate::scenario::load_scenario(&path)?;
    Ok((path, l))
}

/// Most worker threads a command accepts.
pub const MAX_THREADS: usize = 1024;

/// A worker pool of `threads` threads (`None` = one per core), pinned under `--pin-threads`,
/// or report why not.
pub(crate) fn worker_pool(threads: Option<usize>) -> CliResult<rayon::ThreadPool> {
    if let Some(n) = threads
        && !(1..=MAX_THREADS).contains(&n)
    {
        return Err(bad_arg(
            "--threads",
            format!("expected 1..={MAX_THREADS} threads, got {n}"),
        ));
    }
    let pinned = PIN_THREADS.load(std::sync::atomic::Ordering::Relaxed);
    crate::pool::build(threads.unwrap_or(0), pinned).map_err(|e| bad_arg("--threads", e.to_string()))
}

/// Open the recording a command asked for and log the terrain into it; a recording that cannot
/// be written is bad input (exit 2).
fn open_recording(
    args: &crate::record::RecordArgs,
    name: &str,
    terrain: &crate::terrain::Terrain,
) -> CliResult<Option<crate::record::Recorder>> {
    let Some(sink) = args.sink() else { return Ok(None) };
    let r = crate::record::Recorder::open(name, &sink).map_err(|e| bad_arg("--rerun", e))?;
    if let Some(r) = &r {
        crate::record::log_terrain(r, terrain).map_err(|e| bad_arg("--rerun", e))?;
    }
    Ok(r)
}

/// Finish a recording (writes the file's footer and gives it its final name).
fn close_recording(r: Option<crate::record::Recorder>) -> CliResult {
    match r {
        // The path was checked before the work: failing now is the disk, not the input.
        Some(r) => r.finish().map_err(|e| CliError::unsuccessful(format!("error: {e}"))),
        None => Ok(()),
    }
}

/// A plan file and the scenario it was made for: `scenario`, else the one the plan records
/// (relative to the plan file's folder; a plan from before that rule, relative to the working
/// directory). Another scenario than the plan's is refused unless `any_scenario`.
fn load_plan(
    plan: &std::path::Path,
    scenario: &Option<PathBuf>,
    any_scenario: bool,
) -> CliResult<(crate::planner::Plan, crate::scenario::Loaded)> {
    let p = crate::planner::Plan::load(plan)?;
    let recorded = (!p.source.is_empty()).then(|| {
        let beside = crate::source::resolve(plan, &p.source);
        if beside.exists() || beside.starts_with(crate::source::EMBEDDED) {
            beside
        } else {
            PathBuf::from(&p.source)
        }
    });
    let scenario = scenario
        .clone()
        .or(recorded)
        .ok_or_else(|| bad_arg("--scenario", "the plan records no scenario file; give --scenario"))?;
    let (_, loaded) = load_or_report(Some(scenario))?;
    if !any_scenario && !p.scenario_digest.is_empty() && p.scenario_digest != loaded.digest {
        return Err(bad_arg(
            "--scenario",
            format!(
                "{} was made for another scenario than {} (digest {} of its scenario and vehicle, this one has {}); pass --any-scenario to execute it anyway",
                plan.display(),
                loaded.path.display(),
                &p.scenario_digest[..12.min(p.scenario_digest.len())],
                &loaded.digest[..12]
            ),
        ));
    }
    Ok((p, loaded))
}
