//! `prrt experiment NAME [--config FILE] --out DIR [--shard K/N]` and
//! `prrt experiment merge DIR...`.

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

pub fn run(cmd: ExperimentCommand) -> i32 {
    match cmd {
        ExperimentCommand::Fig2 {
            config,
            out,
            shard,
            threads,
        } => {
            let shard = match shard.as_deref().map(Shard::parse).transpose() {
                Ok(s) => s.unwrap_or(Shard::ALL),
                Err(e) => return super::bad_arg("--shard", e),
            };
            let (cfg, _, _) = match parse_ron::<Fig2Config>(&config) {
                Ok(c) => c,
                Err(d) => return super::report(&d),
            };
            if cfg.repetitions == 0 || cfg.frictions.2 == 0 {
                return super::bad_arg(
                    "--config",
                    format!("{}: repetitions and friction points must be >= 1", config.display()),
                );
            }
            let scenario = crate::source::resolve(&config, &cfg.scenario);
            let (_, loaded) = match super::load_or_report(Some(scenario)) {
                Ok(x) => x,
                Err(code) => return code,
            };
            let pool = match super::worker_pool(threads) {
                Ok(p) => p,
                Err(code) => return code,
            };
            let manifest = Manifest {
                experiment: "fig2".into(),
                config: config.display().to_string(),
                trials: 2 * cfg.repetitions,
            };
            if let Err(e) = std::fs::create_dir_all(&out).and_then(|_| {
                write_atomic(
                    &out.join("campaign.ron"),
                    ron::ser::to_string(&manifest).unwrap_or_default().as_bytes(),
                )
            }) {
                return super::bad_arg("--out", format!("cannot write {}: {e}", out.display()));
            }
            finish(pool.install(|| fig2::run(&cfg, &loaded, &out, shard)), &out)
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
            finish(fig2::finish(&dirs[0], manifest.trials), &dirs[0])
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
