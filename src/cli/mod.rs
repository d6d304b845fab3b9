//! The `prrt` command line. Each subcommand lives in its own file; this one parses arguments
//! and maps outcomes to exit codes: 0 success, 1 a run that did not succeed, 2 bad input.

mod bench;
mod check;
mod plan;
mod simulate;
mod terrain;

use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(
    name = "prrt",
    version,
    about = "Particle RRT path planning for rovers on uncertain, very rough terrain"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Validate a scenario or vehicle file and print what it derives.
    Check {
        /// Scenario or vehicle RON file (default: the embedded default scenario).
        file: Option<PathBuf>,
    },
    /// Plan a path with pRRT (or RRT) and write it.
    Plan {
        /// Scenario RON file (default: the embedded default scenario).
        scenario: Option<PathBuf>,
        /// Planner: prrt or rrt (default: the scenario's).
        #[arg(long = "planner", value_enum)]
        algorithm: Option<AlgorithmArg>,
        /// Seed (default: the scenario's).
        #[arg(long)]
        seed: Option<u64>,
        /// Monte Carlo batch size N (pRRT).
        #[arg(long)]
        particles: Option<usize>,
        /// Write the plan (RON) here.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: all cores); the plan does not depend on it.
        #[arg(long)]
        threads: Option<usize>,
        /// Add wall-clock timings to the plan file (which then differs run to run).
        #[arg(long)]
        timing: bool,
        /// Add a time budget, s (the plan then depends on machine speed).
        #[arg(long)]
        seconds: Option<f64>,
    },
    /// Drive the scenario's vehicle with fixed actions on the internal simulator.
    Simulate {
        /// Scenario RON file (default: the embedded default scenario).
        scenario: Option<PathBuf>,
        /// Action `v,curvature,seconds` (m/s, 1/m, s); repeat for a sequence.
        #[arg(long = "action", required = true, allow_hyphen_values = true, value_parser = simulate::parse_action)]
        actions: Vec<simulate::Action>,
        /// Simulate one body with this friction (default: the scenario's nominal value).
        #[arg(long, conflicts_with = "particles")]
        friction: Option<f64>,
        /// Simulate a Monte Carlo batch with frictions drawn from the scenario's prior.
        #[arg(long)]
        particles: Option<usize>,
        /// Write the trajectory of every body, every step, to this CSV.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Worker threads (default: all cores); results do not depend on it.
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Planner benchmarks as medians over seeds (run from the repository root).
    Bench {
        /// Seeds per figure.
        #[arg(long, default_value_t = 9)]
        seeds: u64,
        /// Worker threads for pRRT's Monte Carlo batches.
        #[arg(long, default_value_t = 2)]
        threads: usize,
        /// Repository root holding scenarios/.
        #[arg(long, default_value = ".")]
        root: PathBuf,
    },
    /// Terrain tools.
    Terrain {
        #[command(subcommand)]
        command: terrain::TerrainCommand,
    },
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum AlgorithmArg {
    Prrt,
    Rrt,
}

impl From<AlgorithmArg> for crate::scenario::Algorithm {
    fn from(a: AlgorithmArg) -> Self {
        match a {
            AlgorithmArg::Prrt => crate::scenario::Algorithm::Prrt,
            AlgorithmArg::Rrt => crate::scenario::Algorithm::Rrt,
        }
    }
}

/// Exit code for input the user must fix.
pub const EXIT_BAD_INPUT: i32 = 2;

/// Parse `std::env::args` and run; returns the process exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { EXIT_BAD_INPUT } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    run(cli)
}

pub fn run(cli: Cli) -> i32 {
    match cli.command {
        Command::Check { file } => check::run(file),
        Command::Plan {
            scenario,
            algorithm,
            seed,
            particles,
            out,
            threads,
            timing,
            seconds,
        } => plan::run(plan::Args {
            scenario,
            algorithm: algorithm.map(Into::into),
            seed,
            particles,
            out,
            threads,
            timing,
            seconds,
        }),
        Command::Terrain { command } => terrain::run(command),
        Command::Bench { seeds, threads, root } => bench::run(bench::Args { seeds, threads, root }),
        Command::Simulate {
            scenario,
            actions,
            friction,
            particles,
            csv,
            threads,
        } => simulate::run(simulate::Args {
            scenario,
            actions,
            friction,
            particles,
            csv,
            threads,
        }),
    }
}

/// Print diagnostics the way every command does, and return the bad-input exit code.
pub(crate) fn report(d: &crate::diag::Diagnostics) -> i32 {
    eprintln!("{d}");
    eprintln!("{} problem{} found", d.len(), if d.len() == 1 { "" } else { "s" });
    EXIT_BAD_INPUT
}
