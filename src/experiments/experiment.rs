//! What an experiment is to the campaign machinery: a config file, a number of trials, one
//! trial's CSV rows, and the results from all of them. [`run`] and [`merge`] drive any
//! [`Experiment`]; the command line only picks one by name.

use super::campaign::{self, Shard, TrialRecordings};
use crate::diag::{Checker, Diagnostics};
use crate::scenario::parse_ron;
use crate::source::write_atomic;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A paper experiment as a campaign.
pub trait Experiment: Sized + Sync {
    /// The name on the command line and in `campaign.ron`.
    const NAME: &'static str;
    /// The columns of a trial file: part of the fingerprint, so a folder of trials written in
    /// an older format is not resumed or merged as if it were this one.
    const COLUMNS: &'static str;
    /// The experiment's config file (RON).
    type Config: DeserializeOwned + Sync;

    /// Check the config's numbers against their ranges (before any work or allocation).
    fn check(cfg: &Self::Config, c: &mut Checker);
    /// Load what every trial shares (scenarios, models, executors) from the config at
    /// `config`; relative paths resolve against the config's folder.
    fn prepare(cfg: Self::Config, config: &Path) -> Result<Self, Diagnostics>;
    fn config(&self) -> &Self::Config;
    /// What the results depend on besides the config text, as (name, SHA-256): the scenarios
    /// with their vehicles and heightmaps, and any other vehicle file the config names.
    fn inputs(&self) -> Vec<(String, String)>;
    /// How many trials the campaign has.
    fn trials(&self) -> usize;
    /// Trial `t`'s CSV rows (no header); its tree, plan and executions also go to `sinks`
    /// (a recording, execution logs) when asked for.
    fn run_one(&self, t: usize, sinks: &super::Sinks) -> String;
    /// Write the results from the trial files in `dir` when all `trials` are there; returns
    /// the summary, or `None` while some are missing.
    fn finish(cfg: &Self::Config, dir: &Path, trials: usize) -> std::io::Result<Option<String>>;
    /// What the campaign runs, in a sentence or two for its summary: the plant, the planning
    /// model, how a plan is chosen. Stored in `campaign.ron`, so a merge can print it too.
    fn describe(&self) -> String {
        String::new()
    }
}

/// The campaign in `dir` as its `describe` put it, as a summary paragraph (empty if none).
pub fn setup_of(dir: &Path) -> String {
    match Manifest::read(dir) {
        Ok(Some(m)) if !m.setup.is_empty() => format!("{}\n\n", m.setup),
        _ => String::new(),
    }
}

/// What a campaign folder holds, so `merge` can finish it and nobody resumes or merges a
/// folder of another campaign into it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename = "Campaign")]
pub struct Manifest {
    pub experiment: String,
    /// The config, relative to the campaign folder (or `<embedded>/...`).
    pub config: String,
    pub trials: usize,
    /// The fingerprint: (name, SHA-256) of the prrt version, the config text and every input.
    #[serde(default)]
    pub inputs: Vec<(String, String)>,
    /// The experiment's own description of what it runs (`Experiment::describe`).
    #[serde(default)]
    pub setup: String,
}

impl Manifest {
    /// What differs between the campaign that made a folder (`self`) and `other`, in words.
    pub fn differences(&self, other: &Manifest) -> Vec<String> {
        let mut out = Vec::new();
        if self.experiment != other.experiment {
            out.push(format!("experiment `{}`, not `{}`", self.experiment, other.experiment));
        }
        if self.trials != other.trials {
            out.push(format!("{} trials, not {}", self.trials, other.trials));
        }
        if self.inputs.is_empty() {
            out.push("no fingerprint (made by an older prrt)".into());
        }
        for (name, hash) in &other.inputs {
            match self.inputs.iter().find(|(n, _)| n == name) {
                Some((_, h)) if h == hash => {}
                Some(_) => out.push(format!("{name} differs")),
                None if !self.inputs.is_empty() => out.push(format!("{name} is not among its inputs")),
                None => {}
            }
        }
        out
    }

    fn read(dir: &Path) -> Result<Option<Manifest>, String> {
        match std::fs::read_to_string(dir.join("campaign.ron")) {
            Ok(t) => ron::from_str(&t).map(Some).map_err(|e| e.to_string()),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(e.to_string()),
        }
    }
}

/// (path, SHA-256) of a file an experiment reads, for its fingerprint.
pub fn file_input(path: &Path) -> (String, String) {
    let bytes = crate::source::read_bytes(path).unwrap_or_default();
    (path.display().to_string(), crate::scenario::digest(&[&bytes]))
}

/// (path, digest) of a loaded scenario: its text, vehicle and heightmap.
pub fn scenario_input(l: &crate::scenario::Loaded) -> (String, String) {
    (l.path.display().to_string(), l.digest.clone())
}

fn fingerprint(config: &Path, columns: &str, inputs: Vec<(String, String)>) -> Vec<(String, String)> {
    let mut out = vec![
        ("prrt version".to_owned(), env!("CARGO_PKG_VERSION").to_owned()),
        (
            "trial columns".to_owned(),
            crate::scenario::digest(&[columns.as_bytes()]),
        ),
        ("config".to_owned(), file_input(config).1),
    ];
    // Named by position and file name, not path: the same campaign started from another
    // working directory (or with an absolute --config) has the same fingerprint.
    out.extend(inputs.into_iter().enumerate().map(|(i, (name, hash))| {
        let file = Path::new(&name)
            .file_name()
            .map_or(name.clone(), |f| f.to_string_lossy().into_owned());
        (format!("input {}: {file}", i + 1), hash)
    }));
    out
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
        count(c, "particles", n, crate::budget::MAX_PARTICLES);
    }
}

/// The shipped config of experiment `name`, as the binary holds it (works from any folder).
pub fn default_config(name: &str) -> PathBuf {
    crate::source::shipped(&format!("scenarios/experiments/{name}.ron"))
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
    logs: Option<&Path>,
) -> Result<Option<String>, CampaignError> {
    let e = load::<E>(config)?;
    let trials = e.trials();
    if trials == 0 {
        return Err(Diagnostics::single(config, None, None, "the campaign has no trials".into()).into());
    }
    let output = |error| CampaignError::Output {
        path: out.to_path_buf(),
        error,
    };
    std::fs::create_dir_all(out).map_err(output)?;
    let manifest = Manifest {
        experiment: E::NAME.into(),
        config: crate::source::relative_to(config, out).display().to_string(),
        trials,
        inputs: fingerprint(config, E::COLUMNS, e.inputs()),
        setup: e.describe(),
    };
    refuse_other_campaign(out, &manifest)?;
    write_atomic(
        &out.join("campaign.ron"),
        ron::ser::to_string_pretty(&manifest, Default::default())
            .unwrap_or_default()
            .as_bytes(),
    )
    .map_err(output)?;
    let trials_failed = |error| CampaignError::Trials {
        path: out.to_path_buf(),
        error,
    };
    campaign::run_trials(out, trials, shard, recordings, logs, |t, sinks| e.run_one(t, sinks))
        .map_err(trials_failed)?;
    E::finish(e.config(), out, trials).map_err(trials_failed)
}

/// A folder that holds trials of another campaign is refused, naming what differs: resuming
/// it would mix two campaigns' trials under one config's name.
fn refuse_other_campaign(out: &Path, manifest: &Manifest) -> Result<(), CampaignError> {
    let refuse = |why: String| {
        CampaignError::BadInput(Diagnostics::single(
            &out.join("campaign.ron"),
            None,
            None,
            format!("{why}; give another --out, or delete the folder to start again"),
        ))
    };
    match Manifest::read(out) {
        Ok(Some(old)) => {
            let d = old.differences(manifest);
            if d.is_empty() {
                Ok(())
            } else {
                Err(refuse(format!("holds trials of another campaign: {}", d.join("; "))))
            }
        }
        Ok(None) if campaign::has_trials(out) => Err(refuse("holds trials but no campaign.ron".into())),
        Ok(None) => Ok(()),
        Err(e) => Err(refuse(format!("is not a campaign.ron prrt can read ({e})"))),
    }
}

/// Finish merged slices of `E` in `dir` (the config is read again for what finishing needs).
fn finish_merged<E: Experiment>(m: &Manifest, dir: &Path) -> Result<Option<String>, CampaignError> {
    let config = crate::source::resolve(&dir.join("campaign.ron"), &m.config);
    let now = file_input(&config).1;
    if m.inputs.iter().any(|(n, h)| n == "config" && *h != now) {
        return Err(CampaignError::BadInput(Diagnostics::single(
            &config,
            None,
            None,
            format!(
                "changed since the campaign in {} ran; its results would not match",
                dir.display()
            ),
        )));
    }
    let (cfg, _, _) = parse_ron::<E::Config>(&config)?;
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
    let manifest = |dir: &Path| {
        Manifest::read(dir)
            .and_then(|m| m.ok_or_else(|| "no campaign.ron".to_owned()))
            .map_err(|e| bad(dir, format!("not a campaign folder ({e})")))
    };
    let m = manifest(first)?;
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
    for other in &dirs[1..] {
        let d = manifest(other)?.differences(&m);
        if !d.is_empty() {
            return Err(bad(
                &other.join("campaign.ron"),
                format!(
                    "is a slice of another campaign than {}: {}",
                    first.display(),
                    d.join("; ")
                ),
            ));
        }
    }
    campaign::merge_into(first, &dirs[1..]).map_err(|e| bad(first, format!("cannot merge: {e}")))?;
    match m.experiment.as_str() {
        Fig2::NAME => finish_merged::<Fig2>(&m, first),
        Calibration::NAME => finish_merged::<Calibration>(&m, first),
        Atrv::NAME => finish_merged::<Atrv>(&m, first),
        _ => finish_merged::<Table3>(&m, first),
    }
}
