//! What an experiment is to the campaign machinery: a config file, a number of trials, one
//! trial's CSV rows, and the results from all of them. [`run`] and [`merge`] drive any
//! [`Experiment`]; the command line only picks one by name.

use super::campaign::{self, Shard, TrialRecordings};
use crate::diag::{Checker, Diagnostics};
use crate::record::Recorder;
use crate::scenario::parse_ron;
use crate::terrain::io::write_atomic;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A paper experiment as a campaign.
pub trait Experiment: Sized + Sync {
    /// The name on the command line and in `campaign.ron`.
    const NAME: &'static str;
    /// The experiment's config file (RON).
    type Config: DeserializeOwned + Sync;

    /// Check the config's numbers against their ranges (before any work or allocation).
    fn check(cfg: &Self::Config, c: &mut Checker);
    /// Load what every trial shares (scenarios, models, executors) from the config at
    /// `config`; relative paths resolve against the config's folder.
    fn prepare(cfg: Self::Config, config: &Path) -> Result<Self, Diagnostics>;
    fn config(&self) -> &Self::Config;
    /// How many trials the campaign has.
    fn trials(&self) -> usize;
    /// Trial `t`'s CSV rows (no header); with a recording, its tree, plan and executions.
    fn run_one(&self, t: usize, rec: Option<&Recorder>) -> String;
    /// Write the results from the trial files in `dir` when all `trials` are there; returns
    /// the summary, or `None` while some are missing.
    fn finish(cfg: &Self::Config, dir: &Path, trials: usize) -> std::io::Result<Option<String>>;
}

/// What a campaign folder holds, so `merge` can finish it.
#[derive(Debug, Serialize, Deserialize)]
#[serde(rename = "Campaign")]
pub struct Manifest {
    pub experiment: String,
    pub config: String,
    pub trials: usize,
}

/// Why a campaign did not produce results.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// The config, a file it names, or the folders given are not usable.
    #[error("{0}")]
    BadInput(Diagnostics),
    /// The output folder cannot be written.
    #[error("cannot write {}: {error}", path.display())]
    Output { path: PathBuf, error: std::io::Error },
    /// Running or finishing the trials failed.
    #[error("{}: {error}", path.display())]
    Trials { path: PathBuf, error: std::io::Error },
}

impl From<Diagnostics> for CampaignError {
    fn from(d: Diagnostics) -> CampaignError {
        CampaignError::BadInput(d)
    }
}

/// Most trials, repetitions or friction points a campaign may ask for.
pub const MAX_TRIALS: usize = 100_000;

/// `n` must be a count in `1..=max`.
pub fn count(c: &mut Checker, field: &str, n: usize, max: usize) {
    if !(1..=max).contains(&n) {
        c.error(field, format!("expected 1..={max}, got {n}"));
    }
}

/// An optional pRRT batch size must be in the scenario field's range.
pub fn particles(c: &mut Checker, n: Option<usize>) {
    if let Some(n) = n {
        count(c, "particles", n, 1_000_000);
    }
}

/// The shipped config of experiment `name`, relative to the repository root.
pub fn default_config(name: &str) -> PathBuf {
    PathBuf::from(format!("scenarios/experiments/{name}.ron"))
}

/// Read and check the config at `config` and load what it names, without running anything
/// (`prrt check`); returns the number of trials.
pub fn check<E: Experiment>(config: &Path) -> Result<usize, Diagnostics> {
    Ok(load::<E>(config)?.trials())
}

/// Parse, range-check and prepare the config at `config`.
fn load<E: Experiment>(config: &Path) -> Result<E, Diagnostics> {
    let (cfg, _, fields) = parse_ron::<E::Config>(config)?;
    let mut c = Checker::new(config, &fields);
    E::check(&cfg, &mut c);
    c.finish().into_result(())?;
    E::prepare(cfg, config)
}

/// Run (a shard of) experiment `E` from the config at `config` into `out`, in the current
/// rayon pool; the results once every trial exists.
pub fn run<E: Experiment>(
    config: &Path,
    out: &Path,
    shard: Shard,
    recordings: Option<&TrialRecordings>,
) -> Result<Option<String>, CampaignError> {
    let e = load::<E>(config)?;
    let trials = e.trials();
    if trials == 0 {
        return Err(Diagnostics::single(config, None, None, "the campaign has no trials".into()).into());
    }
    let manifest = Manifest {
        experiment: E::NAME.into(),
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
        .map_err(|error| CampaignError::Output {
            path: out.to_path_buf(),
            error,
        })?;
    let trials_failed = |error| CampaignError::Trials {
        path: out.to_path_buf(),
        error,
    };
    campaign::run_trials(out, trials, shard, recordings, |t, rec| e.run_one(t, rec)).map_err(trials_failed)?;
    E::finish(e.config(), out, trials).map_err(trials_failed)
}

/// Finish merged slices of `E` in `dir` (the config is read again for what finishing needs).
fn finish_merged<E: Experiment>(m: &Manifest, dir: &Path) -> Result<Option<String>, CampaignError> {
    let (cfg, _, _) = parse_ron::<E::Config>(Path::new(&m.config))?;
    E::finish(&cfg, dir, m.trials).map_err(|error| CampaignError::Trials {
        path: dir.to_path_buf(),
        error,
    })
}

/// Copy the other folders' trials into the first and finish it: its results, or `None` while
/// some trials are still missing. The first folder's `campaign.ron` says which experiment.
pub fn merge(dirs: &[PathBuf]) -> Result<Option<String>, CampaignError> {
    use super::{atrv::Atrv, calibration::Calibration, fig2::Fig2, table3::Table3};
    let bad = |path: &Path, message: String| CampaignError::BadInput(Diagnostics::single(path, None, None, message));
    let Some(first) = dirs.first() else {
        return Err(bad(Path::new("<command line>"), "expected campaign folders".into()));
    };
    let m: Manifest = std::fs::read_to_string(first.join("campaign.ron"))
        .map_err(|e| e.to_string())
        .and_then(|t| ron::from_str(&t).map_err(|e| e.to_string()))
        .map_err(|e| bad(first, format!("not a campaign folder ({e})")))?;
    let known = [Fig2::NAME, Calibration::NAME, Atrv::NAME, Table3::NAME];
    if !known.contains(&m.experiment.as_str()) {
        return Err(bad(
            &first.join("campaign.ron"),
            format!(
                "names experiment `{}`; expected one of {}",
                m.experiment,
                known.join(", ")
            ),
        ));
    }
    campaign::merge_into(first, &dirs[1..]).map_err(|e| bad(first, format!("cannot merge: {e}")))?;
    match m.experiment.as_str() {
        Fig2::NAME => finish_merged::<Fig2>(&m, first),
        Calibration::NAME => finish_merged::<Calibration>(&m, first),
        Atrv::NAME => finish_merged::<Atrv>(&m, first),
        _ => finish_merged::<Table3>(&m, first),
    }
}
