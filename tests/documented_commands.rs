//! Every command README.md and docs/ write runs and does what its text says (issue #16).
//!
//! The test reads the `sh` blocks of README.md and docs/*.md. A concrete command runs in a
//! scratch folder per document, in the document's order (a later command may use what an earlier
//! one wrote), with `scenarios/` and `assets/` linked in so relative paths mean what they mean from the
//! repository root; it must exit 0 and write every file its output flags name. A synopsis line
//! (one with placeholders such as `[--seed S]` or `FILE`) is checked against
//! `prrt SUBCOMMAND --help` instead: the subcommand exists and takes every flag the line shows.
//!
//! The only changes made to a command are the smaller budgets in [`shrink`] (fewer trials,
//! executions, seeds and fit evaluations; the IPC central on a free port), and a program other
//! than prrt must be listed in [`OTHER_PROGRAMS`] with what the test does with it, so a new
//! command in the docs is either run or explicitly accounted for.

#[path = "common/process.rs"]
mod process;
use process::{Proc, ROOT, central_with};
use prrt::ipc::client::Client;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Programs other than prrt that the docs show, and why the test does not run them (None: it
/// runs them when they are installed, as CI installs them).
const OTHER_PROGRAMS: &[(&str, Option<&str>)] = &[
    ("ompl_benchmark_statistics", None),
    ("cargo test", Some("the test suite itself")),
    (
        "cargo bench",
        Some("criterion benchmarks: minutes each, measured, not tested"),
    ),
    (
        "tools/view.sh",
        Some("opens the Rerun viewer (a Python install); tests/record.rs reads recordings"),
    ),
    (
        "tools/fit_physics.sh",
        Some("the full fitting study, about 20 minutes; its steps are the fit and calibration commands run here"),
    ),
    ("tools/make_assets.sh", Some("rewrites assets/ in the repository")),
    (
        "tools/particle_sweep.sh",
        Some("the particle-count study, tens of minutes"),
    ),
    ("valgrind", Some("a profiling recipe")),
    ("perf", Some("a profiling recipe (perf needs the kernel's permission)")),
    (
        "tools/ompl_compare.sh",
        Some("the interleaved OMPL comparison, minutes; tests/ompl_interop.rs builds and runs its harness"),
    ),
];

/// prrt commands that need something CI does not have.
const NEEDS: &[(&str, &str)] = &[("--rerun-connect", "a running Rerun viewer")];

/// One command as the docs write it.
#[derive(Clone, Debug)]
struct Written {
    doc: String,
    line: usize,
    words: Vec<String>,
}

impl Written {
    fn at(&self) -> String {
        format!("{}:{}: {}", self.doc, self.line, self.words.join(" "))
    }
}

/// The commands in `text`'s `sh` blocks, comments stripped, continued lines joined (a trailing
/// backslash, or an indented line under a synopsis).
fn written_commands(doc: &str, text: &str) -> Vec<Written> {
    let (mut out, mut in_block, mut is_sh) = (Vec::<Written>::new(), false, false);
    // `open`: the last line ended in a backslash; `after_command`: it was a command's line.
    let (mut open, mut after_command) = (false, false);
    for (i, raw) in text.lines().enumerate() {
        if raw.starts_with("```") {
            is_sh = !in_block && raw.trim() == "```sh";
            in_block = !in_block;
            (open, after_command) = (false, false);
            continue;
        }
        if !is_sh {
            continue;
        }
        let body = match raw.find(" #") {
            Some(k) => &raw[..k],
            None if raw.trim_start().starts_with('#') => "",
            None => raw,
        };
        let trimmed = body.trim();
        let continues = open || (after_command && raw.starts_with(char::is_whitespace) && !trimmed.is_empty());
        open = trimmed.ends_with('\\');
        after_command = !trimmed.is_empty();
        let words = trimmed.trim_end_matches('\\').split_whitespace().map(str::to_owned);
        if continues && let Some(last) = out.last_mut() {
            last.words.extend(words);
        } else if !trimmed.is_empty() {
            out.push(Written {
                doc: doc.to_owned(),
                line: i + 1,
                words: words.collect(),
            });
        }
    }
    out
}

/// `cargo run --release -- ARGS` and `time X` are the same command as `prrt ARGS` and `X`.
fn normalised(words: &[String]) -> Vec<String> {
    let mut w: Vec<String> = words.to_vec();
    if w.first().is_some_and(|s| s == "time") {
        w.remove(0);
    }
    if w.len() >= 4 && w[..4] == ["cargo", "run", "--release", "--"] {
        w.splice(..4, ["prrt".to_owned()]);
    }
    w
}

/// A synopsis, not a command: a placeholder (`[...]`, `a|b`, an upper-case word like `FILE`).
fn is_synopsis(words: &[String]) -> bool {
    words.iter().any(|w| {
        w.contains('[')
            || w.contains('|')
            || w.trim_end_matches("...")
                .chars()
                .all(|c| c.is_ascii_uppercase() || c == '_' || c == ':')
    })
}

/// The prrt binary (run from the repository root unless told otherwise).
fn prrt_bin() -> Command {
    process::prrt(&[])
}

/// The subcommand paths a synopsis names (`experiment fig2|atrv` is two) and its flags.
fn synopsis_parts(words: &[String]) -> (Vec<Vec<String>>, Vec<String>) {
    let mut paths = vec![Vec::<String>::new()];
    for w in &words[1..] {
        let is_name = |s: &str| {
            !s.is_empty()
                && s.chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-')
        };
        if w.starts_with('-') || !w.split('|').all(is_name) {
            break;
        }
        paths = paths
            .iter()
            .flat_map(|p| w.split('|').map(move |alt| [p.clone(), vec![alt.to_owned()]].concat()))
            .collect();
    }
    let flags = words
        .iter()
        .flat_map(|w| w.split(['[', ']', '|']))
        .filter(|s| s.starts_with("--"))
        .map(|s| s.trim_end_matches(|c: char| !c.is_ascii_alphanumeric()).to_owned())
        .collect();
    (paths, flags)
}

fn takes_flag(help: &str, flag: &str) -> bool {
    help.match_indices(flag).any(|(k, _)| {
        !help[k + flag.len()..]
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphanumeric() || c == '-')
    })
}

/// The documents, README first.
fn documents() -> Vec<(String, String)> {
    let mut docs: Vec<PathBuf> = std::fs::read_dir(Path::new(ROOT).join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    docs.insert(0, Path::new(ROOT).join("README.md"));
    docs.into_iter()
        .map(|p| {
            let name = p.strip_prefix(ROOT).unwrap().display().to_string();
            (name, std::fs::read_to_string(&p).unwrap())
        })
        .collect()
}

fn all_written() -> Vec<Written> {
    documents().iter().flat_map(|(n, t)| written_commands(n, t)).collect()
}

#[test]
fn synopsis_lines_name_real_subcommands_and_flags() {
    let mut checked = 0;
    for c in all_written() {
        let w = normalised(&c.words);
        if w[0] != "prrt" || !is_synopsis(&w) {
            continue;
        }
        let (paths, flags) = synopsis_parts(&w);
        for path in paths {
            let out = prrt_bin().args(&path).arg("--help").output().unwrap();
            let help = String::from_utf8_lossy(&out.stdout);
            assert!(
                out.status.success(),
                "{}: `prrt {} --help` failed",
                c.at(),
                path.join(" ")
            );
            for f in &flags {
                assert!(
                    takes_flag(&help, f),
                    "{}: `prrt {}` takes no {f}",
                    c.at(),
                    path.join(" ")
                );
            }
            checked += 1;
        }
    }
    assert!(checked >= 15, "only {checked} synopsis lines found");
}

/// Where `words` puts its value for `flag`, if it does.
fn value_of<'a>(words: &'a [String], flag: &str) -> Option<&'a str> {
    words
        .iter()
        .position(|w| w == flag)
        .and_then(|k| words.get(k + 1))
        .map(|s| s.as_str())
}

fn set_value(words: &mut Vec<String>, flag: &str, value: String) {
    match words.iter().position(|w| w == flag) {
        Some(k) => words[k + 1] = value,
        None => words.extend([flag.to_owned(), value]),
    }
}

/// The smaller budgets the test runs documented commands with, and nothing else.
fn shrink(words: &mut Vec<String>) {
    let cap = |words: &mut Vec<String>, flag: &str, most: u32, default: Option<u32>| {
        let v = value_of(words, flag).map(|v| v.parse::<u32>().unwrap()).or(default);
        if let Some(v) = v {
            set_value(words, flag, v.min(most).to_string());
        }
    };
    let sub = words.get(1).cloned().unwrap_or_default();
    match sub.as_str() {
        // One or two trials: shard K/N becomes K/(1000 N), so a pair of shards still merges.
        "experiment" if words.get(2).is_some_and(|w| w != "merge") => {
            let (k, n) = value_of(words, "--shard")
                .map(|s| {
                    s.split_once('/')
                        .map(|(k, n)| (k.to_owned(), n.parse::<u32>().unwrap()))
                        .unwrap()
                })
                .unwrap_or(("0".into(), 1));
            set_value(words, "--shard", format!("{k}/{}", n * 1000));
        }
        "execute" | "compare" => cap(words, "--runs", 3, None),
        "bench" => {
            cap(words, "--seeds", 2, Some(9));
            cap(words, "--rounds", 20, Some(200));
        }
        "fit" => cap(words, "--evals", 40, Some(400)),
        _ => {}
    }
}

/// Commands that exit 1 after printing their report when a run missed the goal
/// (docs/EXIT_CODES.md): that is the documented outcome of, say, an RRT plan under the prior.
const EXECUTORS: &[&str] = &["execute", "drive"];

/// The flags whose value is a file or folder the command writes.
const OUTPUTS: &[&str] = &[
    "--out",
    "--rerun",
    "--csv",
    "--log",
    "--logs",
    "--ompl-log",
    "--runs-csv",
    "--rerun-trials",
    "--export",
    "-d",
];

/// One document's scratch folder and the IPC processes its commands started.
struct Session {
    dir: tempfile::TempDir,
    central: Option<String>,
    background: Vec<Proc>,
    last_scenario: Option<String>,
}

impl Session {
    fn new() -> Self {
        let dir = tempfile::tempdir().unwrap();
        for d in ["scenarios", "assets"] {
            std::os::unix::fs::symlink(Path::new(ROOT).join(d), dir.path().join(d)).unwrap();
        }
        Session {
            dir,
            central: None,
            background: Vec::new(),
            last_scenario: None,
        }
    }

    fn command(&self, words: &[String]) -> Command {
        let mut c = if words[0] == "prrt" {
            let mut c = prrt_bin();
            c.args(&words[1..]);
            c
        } else {
            let mut c = Command::new(&words[0]);
            c.args(&words[1..]);
            c
        };
        c.current_dir(self.dir.path());
        if let Some(a) = &self.central {
            c.env("CENTRALHOST", a);
        }
        c
    }

    /// `prrt ipc central`, on a free port of loopback; later commands are pointed at it.
    fn start_central(&mut self) {
        let (central, addr) = central_with(&[]);
        self.central = Some(addr);
        self.background.push(central);
    }

    /// `prrt robot-sim ...`, in the background, waited for until it publishes odometry.
    fn start_robot(&mut self, words: &[String]) {
        let child = self
            .command(words)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        self.background.push(Proc(child));
        let addr = self.central.clone().unwrap();
        let deadline = Instant::now() + Duration::from_secs(30);
        loop {
            if let Ok(mut c) = Client::connect(&addr, "doc_test_watch", Duration::from_secs(2)) {
                let up = c.lookup("carmen_base_odometry").ok().flatten().is_some();
                let _ = c.close();
                if up {
                    return;
                }
            }
            assert!(Instant::now() < deadline, "{words:?}: the robot never came up");
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    /// Run one documented command (budgets shrunk) and check it did what it says.
    fn run(&mut self, c: &Written) {
        let mut w = normalised(&c.words);
        if w[0] == "prrt" {
            shrink(&mut w);
            if let Some(central) = &self.central {
                for x in w.iter_mut().filter(|x| x.starts_with("localhost:")) {
                    *x = central.clone();
                }
            }
            match (w[1].as_str(), w.get(2).map(String::as_str)) {
                ("ipc", Some("central")) => return self.start_central(),
                ("robot-sim", _) => return self.start_robot(&w),
                ("drive", _) if self.central.is_none() => {
                    // "a robot over IPC": the document assumes one is running; give it ours.
                    self.start_central();
                    let scenario = self.last_scenario.clone().expect("drive before any plan");
                    self.start_robot(
                        &["prrt", "robot-sim", "--scenario", &scenario, "--speedup", "8"].map(String::from),
                    );
                }
                ("plan", _) => self.last_scenario = w.get(2).filter(|s| s.ends_with(".ron")).cloned(),
                _ => {}
            }
        }
        let t = Instant::now();
        let out = self.command(&w).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        let missed = w[0] == "prrt"
            && EXECUTORS.contains(&w[1].as_str())
            && out.status.code() == Some(1)
            && !out.stdout.is_empty()
            && err.contains("did not end inside the goal");
        assert!(
            out.status.success() || missed,
            "{} (run as {w:?}) failed:\n{err}",
            c.at()
        );
        for f in OUTPUTS {
            if let Some(p) = value_of(&w, f) {
                let p = self.dir.path().join(p);
                assert!(p.exists(), "{}: wrote no {}", c.at(), p.display());
                if p.is_dir() {
                    assert!(
                        std::fs::read_dir(&p).unwrap().next().is_some(),
                        "{}: {} is empty",
                        c.at(),
                        p.display()
                    );
                }
            }
        }
        let said = String::from_utf8_lossy(&out.stdout);
        let said = said
            .lines()
            .chain(err.lines())
            .rfind(|l| !l.trim().is_empty())
            .unwrap_or("");
        eprintln!("{:6.1} s  {}\n          -> {said}", t.elapsed().as_secs_f64(), c.at());
    }
}

/// What the test does with `words`: run it, or the reason it does not.
fn plan_for(words: &[String]) -> Result<(), String> {
    if words[0] == "prrt" {
        if is_synopsis(words) {
            return Err("synopsis (checked against --help)".into());
        }
        return match NEEDS.iter().find(|(flag, _)| words.iter().any(|w| w == flag)) {
            Some((_, why)) => Err(format!("needs {why}")),
            None => Ok(()),
        };
    }
    let line = words.join(" ");
    let (program, why) = OTHER_PROGRAMS
        .iter()
        .find(|(p, _)| line.starts_with(p))
        .unwrap_or_else(|| panic!("`{line}`: a program the test does not know; list it in OTHER_PROGRAMS"));
    match why {
        Some(why) => Err(why.to_string()),
        None if Command::new(program).arg("--help").output().is_ok() => Ok(()),
        None => Err(format!("{program} is not installed")),
    }
}

#[test]
fn every_documented_command_runs_and_writes_what_it_names() {
    let (mut ran, mut skipped) = (0, Vec::new());
    for (doc, text) in documents() {
        let mut session = Session::new();
        for c in written_commands(&doc, &text) {
            let w = normalised(&c.words);
            match plan_for(&w) {
                Ok(()) => {
                    session.run(&c);
                    ran += 1;
                }
                Err(why) => skipped.push(format!("{}  ({why})", c.at())),
            }
        }
    }
    eprintln!("not run:\n  {}", skipped.join("\n  "));
    assert!(ran >= 30, "only {ran} documented commands ran");
}

#[test]
fn the_extraction_joins_continued_lines_and_drops_comments() {
    let text = "```sh\nprrt a --x 1 \\\n    --y 2   # note\n# only a comment\nprrt b [--z Z]\n      [--w W]\n```\n```\nprrt not-sh\n```\n";
    let got: Vec<String> = written_commands("T", text).iter().map(|c| c.words.join(" ")).collect();
    assert_eq!(got, ["prrt a --x 1 --y 2", "prrt b [--z Z] [--w W]"]);
    assert!(is_synopsis(&normalised(
        &got[1].split(' ').map(String::from).collect::<Vec<_>>()
    )));
    let mut w: Vec<String> = "prrt experiment fig2 --out o --shard 1/2"
        .split(' ')
        .map(String::from)
        .collect();
    shrink(&mut w);
    assert_eq!(value_of(&w, "--shard"), Some("1/2000"));
}
