//! `prrt experiment NAME [--config FILE] --out DIR [--shard K/N]` and
//! `prrt experiment merge DIR...`: arguments in, [`experiment::run`] or [`experiment::merge`]
//! out.

use crate::experiments::atrv::Atrv;
use crate::experiments::calibration::Calibration;
use crate::experiments::campaign::{self, Shard};
use crate::experiments::experiment::{self, CampaignError, Experiment};
use crate::experiments::fig2::Fig2;
use crate::experiments::table3::Table3;
use clap::Subcommand;
use std::path::PathBuf;

/// What every campaign command takes.
#[derive(clap::Args, Debug)]
pub struct CampaignArgs {
    /// Experiment config (default: the shipped scenarios/experiments/NAME.ron, built into prrt).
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
    /// Also write every execution's log here (trial-NNNNN-KK.csv, docs/EXECUTION_LOG.md), for
    /// the trials this run executes (a resumed campaign does not rerun finished ones).
    #[arg(long, value_name = "DIR")]
    pub logs: Option<PathBuf>,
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
        /// Campaign output folders (`--out` of each shard): the first receives the merged results.
        #[arg(required = true, num_args = 2.., value_name = "DIRS")]
        dirs: Vec<PathBuf>,
    },
}

impl From<CampaignError> for super::CliError {
    fn from(e: CampaignError) -> super::CliError {
        match e {
            CampaignError::BadInput(d) => super::CliError::BadInput(d),
            CampaignError::Output { .. } => super::bad_arg("--out", e.to_string()),
            CampaignError::Trials { .. } => super::CliError::unsuccessful(format!("error: {e}")),
        }
    }
}

/// Run experiment `E` as the arguments ask.
fn campaign<E: Experiment>(a: &CampaignArgs) -> super::CliResult {
    let config = a.config.clone().unwrap_or_else(|| experiment::default_config(E::NAME));
    let shard = a
        .shard
        .as_deref()
        .map(Shard::parse)
        .transpose()
        .map_err(|e| super::bad_arg("--shard", e))?
        .unwrap_or(Shard::ALL);
    let pool = super::worker_pool(a.threads)?;
    let recordings = a.recordings();
    if let Some(d) = &a.logs {
        std::fs::create_dir_all(d)
            .map_err(|e| super::bad_arg("--logs", format!("cannot create {}: {e}", d.display())))?;
        super::writable("--logs", Some(&d.join("trial-00000-00.csv")))?;
    }
    let summary =
        pool.install(|| experiment::run::<E>(&config, &a.out, shard, recordings.as_ref(), a.logs.as_deref()))?;
    report(summary, &a.out);
    Ok(())
}

pub fn run(cmd: ExperimentCommand) -> super::CliResult {
    match cmd {
        ExperimentCommand::Fig2(a) => campaign::<Fig2>(&a),
        ExperimentCommand::Calibration(a) => campaign::<Calibration>(&a),
        ExperimentCommand::Atrv(a) => campaign::<Atrv>(&a),
        ExperimentCommand::Table3(a) => campaign::<Table3>(&a),
        ExperimentCommand::Merge { dirs } => {
            let summary = experiment::merge(&dirs)?;
            report(summary, &dirs[0]);
            Ok(())
        }
    }
}

fn report(summary: Option<String>, dir: &std::path::Path) {
    match summary {
        Some(summary) => {
            print!("{summary}");
            println!("results in {}", dir.display());
        }
        None => println!(
            "slice done; merge the slices with `prrt experiment merge {} OTHER...`",
            dir.display()
        ),
    }
}
