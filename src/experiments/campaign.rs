//! Campaigns: numbered trials run in parallel (rayon), each written atomically to its own file
//! under `DIR/trials/`, so a campaign resumes by skipping finished trials, runs in slices
//! (`--shard K/N` takes the trials with index % N == K), and slices merge into the same result
//! as one run. Per-trial seeds derive from (campaign seed, trial index).

use super::Sinks;
use crate::record::{Recorder, Sink};
use crate::source::write_atomic;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// One slice of a campaign: `index` of `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parse `K/N` with 0 <= K < N.
    pub fn parse(s: &str) -> Result<Shard, String> {
        let (k, n) = s.split_once('/').ok_or_else(|| format!("expected K/N, got `{s}`"))?;
        let (k, n): (usize, usize) = (
            k.trim().parse().map_err(|_| format!("bad K in `{s}`"))?,
            n.trim().parse().map_err(|_| format!("bad N in `{s}`"))?,
        );
        if n == 0 || k >= n {
            return Err(format!("expected 0 <= K < N, got {k}/{n}"));
        }
        Ok(Shard { index: k, count: n })
    }

    pub fn takes(&self, trial: usize) -> bool {
        trial % self.count == self.index
    }
}

pub fn trial_path(dir: &Path, trial: usize) -> PathBuf {
    dir.join("trials").join(format!("trial-{trial:05}.csv"))
}

/// Where per-trial recordings go, when asked for.
#[derive(Clone, Debug, PartialEq)]
pub enum TrialRecordings {
    /// One file per trial in this folder: `trial-00007.rrd`.
    Files(PathBuf),
    /// Each trial as its own recording, streamed to the viewer at this URL.
    Viewer(Option<String>),
}

impl TrialRecordings {
    fn sink(&self, t: usize) -> Sink {
        match self {
            TrialRecordings::Files(d) => Sink::Save(d.join(format!("trial-{t:05}.rrd"))),
            TrialRecordings::Viewer(url) => Sink::Connect(url.clone()),
        }
    }
}

/// Run the trials of `shard` that have no file yet; `run` returns a trial's CSV rows (no
/// header). With `recordings`, each trial also gets a Rerun recording, passed to `run`.
/// Returns how many trials ran now.
pub fn run_trials(
    dir: &Path,
    trials: usize,
    shard: Shard,
    recordings: Option<&TrialRecordings>,
    logs: Option<&Path>,
    run: impl Fn(usize, &Sinks) -> String + Sync,
) -> std::io::Result<usize> {
    if let Some(TrialRecordings::Files(d)) = recordings {
        std::fs::create_dir_all(d)?;
    }
    if let Some(d) = logs {
        std::fs::create_dir_all(d)?;
    }
    std::fs::create_dir_all(dir.join("trials"))?;
    let todo: Vec<usize> = (0..trials)
        .filter(|&t| shard.takes(t) && !trial_path(dir, t).exists())
        .collect();
    let bar = crate::progress::Progress::new(&format!("campaign {}", dir.display()), "trials", todo.len() as u64);
    // (the trial file written, the recording's error if it could not be made or finished)
    let results: Vec<(std::io::Result<()>, Option<String>)> = todo
        .par_iter()
        .map(|&t| {
            let (rec, mut rec_error) = match recordings.map(|r| Recorder::open(&format!("trial {t}"), &r.sink(t))) {
                Some(Ok(r)) => (r, None),
                Some(Err(e)) => (None, Some(e)),
                None => (None, None),
            };
            let sinks = Sinks::new(t, rec.as_ref(), logs);
            let rows = run(t, &sinks);
            let mut errors = sinks.errors();
            if let Some(r) = rec
                && let Err(e) = r.finish()
            {
                rec_error = Some(e);
            }
            if let Some(e) = rec_error.take() {
                errors.push(e);
            }
            let rec_error = errors.first().cloned();
            let r = write_atomic(&trial_path(dir, t), rows.as_bytes());
            bar.inc(1);
            (r, rec_error.map(|e| format!("trial {t}: {e}")))
        })
        .collect();
    bar.finish();
    let mut failed_recordings = Vec::new();
    for (r, rec_error) in results {
        r?;
        failed_recordings.extend(rec_error);
    }
    // The trials stand (a rerun resumes past them); missing recordings or logs fail the command.
    if let Some(first) = failed_recordings.first() {
        return Err(std::io::Error::other(format!(
            "the recordings or logs of {} trial(s) could not be written, first: {first}",
            failed_recordings.len()
        )));
    }
    Ok(todo.len())
}

/// Whether `dir` holds any trial file.
pub fn has_trials(dir: &Path) -> bool {
    std::fs::read_dir(dir.join("trials"))
        .is_ok_and(|mut it| it.any(|e| e.is_ok_and(|e| e.file_name().to_string_lossy().ends_with(".csv"))))
}

/// All trial rows in trial order, when every trial of the campaign is present.
pub fn collect(dir: &Path, trials: usize) -> std::io::Result<Option<String>> {
    let mut out = String::new();
    for t in 0..trials {
        match std::fs::read_to_string(trial_path(dir, t)) {
            Ok(s) => out.push_str(&s),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(e),
        }
    }
    Ok(Some(out))
}

/// Copy the trial files of `others` that `into` lacks.
pub fn merge_into(into: &Path, others: &[PathBuf]) -> std::io::Result<usize> {
    std::fs::create_dir_all(into.join("trials"))?;
    let mut copied = 0;
    for dir in others {
        for e in std::fs::read_dir(dir.join("trials"))? {
            let e = e?;
            let name = e.file_name();
            if !name.to_string_lossy().ends_with(".csv") {
                continue;
            }
            let dest = into.join("trials").join(&name);
            if !dest.exists() {
                write_atomic(&dest, &std::fs::read(e.path())?)?;
                copied += 1;
            }
        }
    }
    Ok(copied)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_and_parse() {
        let s = Shard::parse("1/3").unwrap();
        assert!(s.takes(4) && !s.takes(3));
        assert!(Shard::parse("3/3").is_err() && Shard::parse("x").is_err() && Shard::parse("0/0").is_err());
        let all: Vec<usize> = (0..10)
            .filter(|&t| (0..3).any(|k| Shard { index: k, count: 3 }.takes(t)))
            .collect();
        assert_eq!(all, (0..10).collect::<Vec<_>>());
    }

    #[test]
    fn resume_shard_and_merge() {
        let a = tempfile::tempdir().unwrap();
        let b = tempfile::tempdir().unwrap();
        let run = |t: usize, _: &Sinks| format!("{t},x\n");
        assert_eq!(
            run_trials(a.path(), 5, Shard { index: 0, count: 2 }, None, None, run).unwrap(),
            3
        );
        assert_eq!(
            run_trials(a.path(), 5, Shard { index: 0, count: 2 }, None, None, run).unwrap(),
            0,
            "resumes"
        );
        assert!(collect(a.path(), 5).unwrap().is_none());
        run_trials(b.path(), 5, Shard { index: 1, count: 2 }, None, None, run).unwrap();
        assert_eq!(merge_into(a.path(), &[b.path().to_path_buf()]).unwrap(), 2);
        assert_eq!(collect(a.path(), 5).unwrap().unwrap(), "0,x\n1,x\n2,x\n3,x\n4,x\n");
    }
}
