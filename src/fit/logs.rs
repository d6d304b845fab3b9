//! A fit's data: log files read, checked against each other and against the scenarios they
//! name, and grouped by terrain. A log that cannot be replayed is an input error at the line
//! that makes it so (its `# vehicle:`, `# scenario:` or `# friction:` line, or its last row).

use super::rollout::Track;
use crate::diag::{Diagnostic, Diagnostics, Pos};
use crate::exec::log::Log;
use crate::scenario::{Loaded, load_scenario};
use std::path::{Path, PathBuf};

/// The longest log a fit replays, s: an hour of driving is 720 000 steps per replay.
pub const MAX_LOG_SECONDS: f64 = 3600.0;

/// Logs that share a scenario: its terrain and obstacles, and one track per log.
pub struct Group {
    pub loaded: Loaded,
    pub files: Vec<PathBuf>,
    pub tracks: Vec<Track>,
}

/// Every `.csv` under each of `paths` (a folder's in name order) or the file itself.
pub fn expand(paths: &[PathBuf]) -> Result<Vec<PathBuf>, Diagnostics> {
    let mut out = Vec::new();
    let mut bad = Diagnostics::default();
    for p in paths {
        if p.is_dir() {
            let mut files: Vec<PathBuf> = match std::fs::read_dir(p) {
                Ok(rd) => rd
                    .filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|f| f.extension().is_some_and(|x| x == "csv"))
                    .collect(),
                Err(e) => {
                    bad.push(problem(p, None, None, format!("cannot read folder: {e}")));
                    continue;
                }
            };
            files.sort();
            if files.is_empty() {
                bad.push(problem(
                    p,
                    None,
                    None,
                    "expected execution logs (*.csv) in this folder, found none".into(),
                ));
            }
            out.extend(files);
        } else {
            out.push(p.clone());
        }
    }
    bad.into_result(out)
}

fn problem(file: &Path, line: Option<usize>, field: Option<&str>, message: String) -> Diagnostic {
    Diagnostic {
        file: file.to_path_buf(),
        pos: line.map(|line| Pos { line, col: 1 }),
        field: field.map(str::to_owned),
        message,
    }
}

/// The line of `# key:` in `file` (1-based), for locating a problem with a header value.
fn meta_line(file: &Path, key: &str) -> Option<usize> {
    let text = crate::source::read_text(file).ok()?;
    text.lines()
        .position(|l| {
            l.strip_prefix('#')
                .and_then(|r| r.split_once(':'))
                .is_some_and(|(k, _)| k.trim() == key)
        })
        .map(|i| i + 1)
}

/// Read `files`, check them and group them by scenario. `scenario` overrides every log's
/// `# scenario:`; `vehicle` is the name the logs must be of.
pub fn load(files: &[PathBuf], scenario: Option<&Path>, vehicle: Option<&str>) -> Result<Vec<Group>, Diagnostics> {
    let mut bad = Diagnostics::default();
    let mut groups: Vec<Group> = Vec::new();
    let mut first_vehicle: Option<(String, PathBuf)> = None;
    for f in files {
        let log = match Log::read(f) {
            Ok(l) => l,
            Err(d) => {
                bad.extend(d);
                continue;
            }
        };
        let at = |key: &str| meta_line(f, key);
        // One vehicle across the set: a fit of two vehicles fits neither.
        let name = log.meta("vehicle").unwrap_or("").to_owned();
        match (&first_vehicle, vehicle) {
            (_, Some(want)) if name != want => bad.push(problem(
                f,
                at("vehicle"),
                Some("vehicle"),
                format!("expected a log of vehicle `{want}` (the fit's starting vehicle), got `{name}`"),
            )),
            (Some((other, of)), None) if *other != name => bad.push(problem(
                f,
                at("vehicle"),
                Some("vehicle"),
                format!("expected vehicle `{other}` as in {}, got `{name}`", of.display()),
            )),
            (None, _) => first_vehicle = Some((name.clone(), f.clone())),
            _ => {}
        }
        let last = log.rows[log.rows.len() - 1].t - log.rows[0].t;
        if last > MAX_LOG_SECONDS {
            bad.push(problem(
                f,
                None,
                Some("t"),
                format!("expected a log of at most {MAX_LOG_SECONDS} s, this one spans {last:.0} s"),
            ));
            continue;
        }
        let path = match (scenario, log.meta("scenario")) {
            (Some(s), _) => s.to_path_buf(),
            (None, Some(s)) => PathBuf::from(s),
            (None, None) => {
                bad.push(problem(
                    f,
                    None,
                    Some("scenario"),
                    "expected a `# scenario:` line naming the terrain the log was driven on (or give --scenario)"
                        .into(),
                ));
                continue;
            }
        };
        let g = match groups.iter().position(|g| g.loaded.path == path) {
            Some(g) => g,
            None => match load_scenario(&path) {
                Ok(loaded) => {
                    groups.push(Group {
                        loaded,
                        files: Vec::new(),
                        tracks: Vec::new(),
                    });
                    groups.len() - 1
                }
                Err(d) => {
                    let why = d.0.first().map_or(String::new(), |x| x.to_string());
                    bad.push(problem(
                        f,
                        if scenario.is_some() { None } else { at("scenario") },
                        Some("scenario"),
                        format!("the log's scenario does not load (give --scenario to name another): {why}"),
                    ));
                    continue;
                }
            },
        };
        let group = &mut groups[g];
        let friction = match log.meta("friction") {
            None | Some("unknown") => group.loaded.scenario.friction.nominal,
            Some(s) => match s.parse::<f64>() {
                Ok(mu) if (0.0..=crate::scenario::MAX_FRICTION).contains(&mu) => mu,
                _ => {
                    bad.push(problem(
                        f,
                        at("friction"),
                        Some("friction"),
                        format!(
                            "expected a friction coefficient in [0, {}] or `unknown`, got `{s}`",
                            crate::scenario::MAX_FRICTION
                        ),
                    ));
                    continue;
                }
            },
        };
        let dt = group.loaded.scenario.simulator.step;
        group.tracks.push(Track::of(&log, friction, dt));
        group.files.push(f.clone());
    }
    if groups.iter().all(|g| g.tracks.is_empty()) && bad.is_empty() {
        bad.push(problem(
            Path::new("<command line>"),
            None,
            Some("LOGS"),
            "expected at least one log".into(),
        ));
    }
    bad.into_result(groups)
}
