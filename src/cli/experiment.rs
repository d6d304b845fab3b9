//! `prrt experiment NAME [--config FILE] --out DIR [--shard K/N]` and
//! `prrt experiment merge DIR...`.

use crate::experiments::atrv::{self, AtrvConfig};
use crate::experiments::calibration::{self, CalibrationConfig};
use crate::experiments::campaign::{self, Shard};
use crate::experiments::fig2::{self, Fig2Config};
use crate::experiments::table3::{self, Table3Config};
use crate::scenario::parse_ron;
use crate::terrain::io::write_atomic;
use clap::Subcommand;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What every campaign command takes.
#[derive(clap::Args, Debug)]
pub struct CampaignArgs {
    /// Experiment config (default: scenarios/experiments/NAME.ron).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output folder: trials/, results.csv, summary.md and the experiment's SVG.
    #[arg(long)]
    pub out: PathBuf,
    /// Run one slice, K/N (merge the slices with `prrt experiment merge`).
    #[arg(long)]
    pub shard: Option<String>,
    /// Worker threads (default: all cores); results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Also save one Rerun recording per trial here (trial-NNNNN.rrd: its tree, plan and
    /// executions).
    #[arg(long, value_name = "DIR", conflicts_with = "rerun_connect")]
    pub rerun_trials: Option<PathBuf>,
    /// Stream every trial, as its own recording, to a running Rerun viewer.
    #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = "")]
    pub rerun_connect: Option<String>,
}

impl CampaignArgs {
    fn recordings(&self) -> Option<campaign::TrialRecordings> {
        if let Some(d) = &self.rerun_trials {
            return Some(campaign::TrialRecordings::Files(d.clone()));
        }
        self.rerun_connect
            .as_ref()
            .map(|u| campaign::TrialRecordings::Viewer((!u.is_empty()).then(|| u.clone())))
    }
}

#[derive(Subcommand, Debug)]
pub enum ExperimentCommand {
    /// Paper Fig. 2: RRT vs pRRT, open loop vs pure pursuit, error vs true friction.
    Fig2(CampaignArgs),
    /// Calibration: pRRT's predicted P_succ against the observed success rate.
    Calibration(CampaignArgs),
    /// Paper §V: the ATRV-Jr tests next to the paper's table.
    Atrv(CampaignArgs),
    /// Paper Table III and Figs. 6-7: 4WB, 6WB and 6WRB plans executed on the physics plant.
    Table3(CampaignArgs),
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

/// Outcome of a campaign run, or the error that stopped it before it ran.
type Ran = super::CliResult<std::io::Result<Option<String>>>;

/// Parse the shard, the config and its scenario, prepare the output folder, and run `go` in a
/// worker pool.
fn campaign<C: serde::de::DeserializeOwned + Sync>(
    name: &str,
    a: &CampaignArgs,
    scenario_of: impl Fn(&C) -> (&str, usize),
    go: impl Fn(&C, &Path, &crate::scenario::Loaded, Shard) -> Ran + Send + Sync,
) -> super::CliResult {
    let config = a
        .config
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("scenarios/experiments/{name}.ron")));
    let shard = a
        .shard
        .as_deref()
        .map(Shard::parse)
        .transpose()
        .map_err(|e| super::bad_arg("--shard", e))?
        .unwrap_or(Shard::ALL);
    let (cfg, _, _) = parse_ron::<C>(&config)?;
    let (rel, trials) = scenario_of(&cfg);
    if trials == 0 {
        return Err(super::bad_arg(
            "--config",
            format!("{}: the campaign has no trials", config.display()),
        ));
    }
    let (_, loaded) = super::load_or_report(Some(crate::source::resolve(&config, rel)))?;
    let manifest = Manifest {
        experiment: name.into(),
        config: config.display().to_string(),
        trials,
    };
    if let Err(e) = std::fs::create_dir_all(&a.out).and_then(|_| {
        write_atomic(
            &a.out.join("campaign.ron"),
            ron::ser::to_string(&manifest).unwrap_or_default().as_bytes(),
        )
    }) {
        return Err(super::bad_arg(
            "--out",
            format!("cannot write {}: {e}", a.out.display()),
        ));
    }
    let pool = super::worker_pool(a.threads)?;
    let r = pool.install(|| go(&cfg, &config, &loaded, shard))?;
    finish(r, &a.out)
}

pub fn run(cmd: ExperimentCommand) -> super::CliResult {
    match cmd {
        ExperimentCommand::Fig2(a) => campaign::<Fig2Config>(
            "fig2",
            &a,
            |c| (&c.scenario, if c.frictions.2 == 0 { 0 } else { 2 * c.repetitions }),
            |c, config, l, shard| {
                let executor = fig2::executor(c, l)
                    .map_err(|(field, why)| super::bad_arg(&field, format!("{}: {why}", config.display())))?;
                Ok(fig2::run(c, l, &executor, &a.out, shard, a.recordings().as_ref()))
            },
        ),
        ExperimentCommand::Calibration(a) => campaign::<CalibrationConfig>(
            "calibration",
            &a,
            |c| (&c.scenario, if c.executions == 0 { 0 } else { c.plans }),
            |c, _, l, shard| Ok(calibration::run(c, l, &a.out, shard, a.recordings().as_ref())),
        ),
        ExperimentCommand::Atrv(a) => campaign::<AtrvConfig>(
            "atrv",
            &a,
            |c| {
                (
                    c.tests.first().map_or("", String::as_str),
                    c.tests.len() * c.repetitions,
                )
            },
            |c, config, _, shard| {
                let tests = atrv::load_tests(c, config)?;
                Ok(atrv::run(c, &tests, &a.out, shard, a.recordings().as_ref()))
            },
        ),
        ExperimentCommand::Table3(a) => campaign::<Table3Config>(
            "table3",
            &a,
            |c| (c.cases.first().map_or("", String::as_str), table3::trials(c)),
            |c, config, _, shard| {
                let setup = table3::load(c, config)?;
                Ok(table3::run(c, &setup, &a.out, shard, a.recordings().as_ref()))
            },
        ),
        ExperimentCommand::Merge { dirs } => {
            let manifest: Manifest = match std::fs::read_to_string(dirs[0].join("campaign.ron"))
                .map_err(|e| e.to_string())
                .and_then(|t| ron::from_str(&t).map_err(|e| e.to_string()))
            {
                Ok(m) => m,
                Err(e) => {
                    return Err(super::bad_arg(
                        "DIR",
                        format!("{}: not a campaign folder ({e})", dirs[0].display()),
                    ));
                }
            };
            const KNOWN: [&str; 4] = ["fig2", "calibration", "atrv", "table3"];
            if !KNOWN.contains(&manifest.experiment.as_str()) {
                return Err(super::bad_arg(
                    "DIR",
                    format!(
                        "{}: campaign.ron names experiment `{}`; expected one of {}",
                        dirs[0].display(),
                        manifest.experiment,
                        KNOWN.join(", ")
                    ),
                ));
            }
            if let Err(e) = campaign::merge_into(&dirs[0], &dirs[1..]) {
                return Err(super::bad_arg("DIR", format!("cannot merge: {e}")));
            }
            let r = match manifest.experiment.as_str() {
                "calibration" => {
                    let (c, _, _) = parse_ron::<CalibrationConfig>(Path::new(&manifest.config))?;
                    calibration::finish(&dirs[0], manifest.trials, c.bins)
                }
                "atrv" => atrv::finish(&dirs[0], manifest.trials),
                "table3" => table3::finish(&dirs[0], manifest.trials),
                // fig2: the name was checked against KNOWN above.
                _ => fig2::finish(&dirs[0], manifest.trials),
            };
            finish(r, &dirs[0])
        }
    }
}

fn finish(r: std::io::Result<Option<String>>, dir: &Path) -> super::CliResult {
    match r {
        Ok(Some(summary)) => {
            print!("{summary}");
            println!("results in {}", dir.display());
            Ok(())
        }
        Ok(None) => {
            println!(
                "slice done; merge the slices with `prrt experiment merge {} OTHER...`",
                dir.display()
            );
            Ok(())
        }
        Err(e) => Err(super::CliError::unsuccessful(format!("error: {}: {e}", dir.display()))),
    }
}
