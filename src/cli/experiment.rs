//! `prrt experiment NAME [--config FILE] --out DIR [--shard K/N]` and
//! `prrt experiment merge DIR...`.

use crate::experiments::atrv::{self, AtrvConfig};
use crate::experiments::calibration::{self, CalibrationConfig};
use crate::experiments::campaign::{self, Shard};
use crate::experiments::fig2::{self, Fig2Config};
use crate::scenario::parse_ron;
use crate::terrain::io::write_atomic;
use clap::Subcommand;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

#[derive(Subcommand, Debug)]
pub enum ExperimentCommand {
    /// Paper Fig. 2: RRT vs pRRT, open loop vs pure pursuit, error vs true friction.
    Fig2 {
        /// Experiment config (default: scenarios/experiments/fig2.ron).
        #[arg(long, default_value = "scenarios/experiments/fig2.ron")]
        config: PathBuf,
        /// Output folder (trials/, results.csv, summary.md, fig2.svg).
        #[arg(long)]
        out: PathBuf,
        /// Run one slice, K/N (merge the slices with `prrt experiment merge`).
        #[arg(long)]
        shard: Option<String>,
        /// Worker threads (default: all cores); results do not depend on it.
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Calibration: pRRT's predicted P_succ against the observed success rate.
    Calibration {
        /// Experiment config (default: scenarios/experiments/calibration.ron).
        #[arg(long, default_value = "scenarios/experiments/calibration.ron")]
        config: PathBuf,
        /// Output folder (trials/, results.csv, summary.md, calibration.svg).
        #[arg(long)]
        out: PathBuf,
        /// Run one slice, K/N.
        #[arg(long)]
        shard: Option<String>,
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Paper §V: the ATRV-Jr tests next to the paper's table.
    Atrv {
        /// Experiment config (default: scenarios/experiments/atrv.ron).
        #[arg(long, default_value = "scenarios/experiments/atrv.ron")]
        config: PathBuf,
        /// Output folder (trials/, results.csv, summary.md).
        #[arg(long)]
        out: PathBuf,
        #[arg(long)]
        shard: Option<String>,
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Combine slices: copies the others' trials into the first folder and writes the results.
    Merge {
        #[arg(required = true, num_args = 2..)]
        dirs: Vec<PathBuf>,
    },
}

/// What a campaign folder holds, so `merge` can finish it.
#[derive(Debug, Serialize, Deserialize)]
#[serde(rename = "Campaign")]
struct Manifest {
    experiment: String,
    config: String,
    trials: usize,
}

/// Parse the shard, the config and its scenario, and prepare the output folder.
fn prepare<C: serde::de::DeserializeOwned>(
    name: &str,
    config: &Path,
    out: &Path,
    shard: Option<&str>,
    scenario_of: impl Fn(&C) -> (&str, usize),
) -> Result<(Shard, C, crate::scenario::Loaded), i32> {
    let shard = shard
        .map(Shard::parse)
        .transpose()
        .map_err(|e| super::bad_arg("--shard", e))?
        .unwrap_or(Shard::ALL);
    let (cfg, _, _) = parse_ron::<C>(config).map_err(|d| super::report(&d))?;
    let (rel, trials) = scenario_of(&cfg);
    if trials == 0 {
        return Err(super::bad_arg(
            "--config",
            format!("{}: the campaign has no trials", config.display()),
        ));
    }
    let (_, loaded) = super::load_or_report(Some(crate::source::resolve(config, rel)))?;
    let manifest = Manifest {
        experiment: name.into(),
        config: config.display().to_string(),
        trials,
    };
    std::fs::create_dir_all(out)
        .and_then(|_| {
            write_atomic(
                &out.join("campaign.ron"),
                ron::ser::to_string(&manifest).unwrap_or_default().as_bytes(),
            )
        })
        .map_err(|e| super::bad_arg("--out", format!("cannot write {}: {e}", out.display())))?;
    Ok((shard, cfg, loaded))
}

pub fn run(cmd: ExperimentCommand) -> i32 {
    match cmd {
        ExperimentCommand::Fig2 {
            config,
            out,
            shard,
            threads,
        } => {
            let (shard, cfg, loaded) = match prepare::<Fig2Config>("fig2", &config, &out, shard.as_deref(), |c| {
                (&c.scenario, if c.frictions.2 == 0 { 0 } else { 2 * c.repetitions })
            }) {
                Ok(x) => x,
                Err(code) => return code,
            };
            let pool = match super::worker_pool(threads) {
                Ok(p) => p,
                Err(code) => return code,
            };
            finish(pool.install(|| fig2::run(&cfg, &loaded, &out, shard)), &out)
        }
        ExperimentCommand::Calibration {
            config,
            out,
            shard,
            threads,
        } => {
            let (shard, cfg, loaded) =
                match prepare::<CalibrationConfig>("calibration", &config, &out, shard.as_deref(), |c| {
                    (&c.scenario, if c.executions == 0 { 0 } else { c.plans })
                }) {
                    Ok(x) => x,
                    Err(code) => return code,
                };
            let pool = match super::worker_pool(threads) {
                Ok(p) => p,
                Err(code) => return code,
            };
            finish(pool.install(|| calibration::run(&cfg, &loaded, &out, shard)), &out)
        }
        ExperimentCommand::Atrv {
            config,
            out,
            shard,
            threads,
        } => {
            let (shard, cfg, _) = match prepare::<AtrvConfig>("atrv", &config, &out, shard.as_deref(), |c| {
                (
                    c.tests.first().map_or("", String::as_str),
                    c.tests.len() * c.repetitions,
                )
            }) {
                Ok(x) => x,
                Err(code) => return code,
            };
            let tests = match atrv::load_tests(&cfg, &config) {
                Ok(t) => t,
                Err(d) => return super::report(&d),
            };
            let pool = match super::worker_pool(threads) {
                Ok(p) => p,
                Err(code) => return code,
            };
            finish(pool.install(|| atrv::run(&cfg, &tests, &out, shard)), &out)
        }
        ExperimentCommand::Merge { dirs } => {
            let manifest: Manifest = match std::fs::read_to_string(dirs[0].join("campaign.ron"))
                .map_err(|e| e.to_string())
                .and_then(|t| ron::from_str(&t).map_err(|e| e.to_string()))
            {
                Ok(m) => m,
                Err(e) => return super::bad_arg("DIR", format!("{}: not a campaign folder ({e})", dirs[0].display())),
            };
            if let Err(e) = campaign::merge_into(&dirs[0], &dirs[1..]) {
                return super::bad_arg("DIR", format!("cannot merge: {e}"));
            }
            let r = match manifest.experiment.as_str() {
                "calibration" => match parse_ron::<CalibrationConfig>(Path::new(&manifest.config)) {
                    Ok((c, _, _)) => calibration::finish(&dirs[0], manifest.trials, c.bins),
                    Err(d) => return super::report(&d),
                },
                "atrv" => atrv::finish(&dirs[0], manifest.trials),
                _ => fig2::finish(&dirs[0], manifest.trials),
            };
            finish(r, &dirs[0])
        }
    }
}

fn finish(r: std::io::Result<Option<String>>, dir: &Path) -> i32 {
    match r {
        Ok(Some(summary)) => {
            print!("{summary}");
            println!("results in {}", dir.display());
            0
        }
        Ok(None) => {
            println!(
                "slice done; merge the slices with `prrt experiment merge {} OTHER...`",
                dir.display()
            );
            0
        }
        Err(e) => {
            eprintln!("error: {}: {e}", dir.display());
            1
        }
    }
}
