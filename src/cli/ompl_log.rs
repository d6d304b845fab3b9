//! OMPL's benchmark log format (`ompl::tools::Benchmark::saveResultsToStream`), so pRRT and RRT
//! runs load with OMPL's own `ompl_benchmark_statistics.py` into the SQLite database Planner
//! Arena plots, beside OMPL planners' runs. The layout (line by line, as that script reads
//! it) is in docs/BENCHMARKS.md. `prrt bench --ompl-log` runs the planners for it ([`benchmark`]).

use crate::planner::{Overrides, plan};
use crate::scenario::Algorithm;
use std::fmt::Write;
use std::path::Path;
use std::time::Instant;

/// OMPL's status enum, in its order (`ompl::base::PlannerStatus`).
pub const STATUS: [&str; 10] = [
    "Unknown status",
    "Invalid start",
    "Invalid goal",
    "Unrecognized goal type",
    "Timeout",
    "Approximate solution",
    "Exact solution",
    "Crash",
    "Abort",
    "Infeasible",
];
pub const EXACT: u8 = 6;
pub const TIMEOUT: u8 = 4;

/// One planning run's measurements.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    /// Wall-clock planning time, s.
    pub time: f64,
    pub solved: bool,
    /// Index into [`STATUS`].
    pub status: u8,
    /// Mean-path length, m (NaN when not solved).
    pub length: f64,
    /// Distance of the plan's end from the goal centre, m (OMPL's "solution difference").
    pub difference: f64,
    /// Tree nodes.
    pub states: u64,
    pub iterations: u64,
    /// pRRT's predicted probability of success (RRT: 1 when solved, for its one friction).
    pub p_succ: f64,
    /// Particles simulated (RRT: one per extension).
    pub particles_simulated: u64,
}

/// The per-run properties, as `name TYPE` (OMPL's names where OMPL has the quantity).
const PROPERTIES: [&str; 9] = [
    "time REAL",
    "solved BOOLEAN",
    "status ENUM",
    "solution length REAL",
    "solution difference REAL",
    "graph states INTEGER",
    "iterations INTEGER",
    "p_succ REAL",
    "particles simulated INTEGER",
];

fn real(v: f64) -> String {
    if v.is_finite() { format!("{v}") } else { "nan".into() }
}

impl Run {
    fn line(&self) -> String {
        let vals = [
            real(self.time),
            (self.solved as u8).to_string(),
            self.status.to_string(),
            real(self.length),
            real(self.difference),
            self.states.to_string(),
            self.iterations.to_string(),
            real(self.p_succ),
            self.particles_simulated.to_string(),
        ];
        // Every value is followed by "; ", the last one too (the reader drops what follows it).
        vals.iter().map(|v| format!("{v}; ")).collect()
    }
}

/// One planner configuration and its runs.
#[derive(Clone, Debug, PartialEq)]
pub struct Planner {
    /// As OMPL names them: `control_pRRT`, `control_RRT`.
    pub name: String,
    /// `name = value` settings (OMPL's "common properties").
    pub settings: Vec<(String, String)>,
    pub runs: Vec<Run>,
}

/// One experiment: a problem, its planners and the machine they ran on.
#[derive(Clone, Debug, PartialEq)]
pub struct Experiment {
    pub name: String,
    pub version: String,
    pub host: String,
    pub cpu: String,
    pub date: String,
    /// The problem, free text (scenario, start, goal, digest).
    pub setup: String,
    pub seed: u64,
    pub time_limit: f64,
    pub total_time: f64,
    pub planners: Vec<Planner>,
}

/// Text never holds a line the reader would take for a section end.
fn block(text: &str) -> String {
    text.lines()
        .filter(|l| !l.starts_with("|>>>") && !l.starts_with("<<<|"))
        .map(|l| format!("{l}\n"))
        .collect()
}

/// Names and values are one line each, and names hold no " = ".
fn one_line(s: &str) -> String {
    s.replace(['\n', '\r'], " ").replace(" = ", "=")
}

pub fn write(e: &Experiment) -> String {
    let mut s = String::new();
    let runs = e.planners.iter().map(|p| p.runs.len()).max().unwrap_or(0);
    let _ = writeln!(s, "prrt version {}", one_line(&e.version));
    let _ = writeln!(s, "Experiment {}", one_line(&e.name));
    let _ = writeln!(s, "Running on {}", one_line(&e.host));
    let _ = writeln!(s, "Starting at {}", one_line(&e.date));
    let _ = write!(s, "<<<|\n{}|>>>\n", block(&e.setup));
    let _ = write!(s, "<<<|\n{}|>>>\n", block(&e.cpu));
    let _ = writeln!(s, "{} is the random seed", e.seed);
    let _ = writeln!(s, "{} seconds per run", real(e.time_limit));
    let _ = writeln!(s, "0 MB per run");
    let _ = writeln!(s, "{runs} runs per planner");
    let _ = writeln!(s, "{} seconds spent to collect the data", real(e.total_time));
    let _ = writeln!(s, "1 enum types");
    let _ = writeln!(s, "status|{}", STATUS.join("|"));
    let _ = writeln!(s, "{} planners", e.planners.len());
    for p in &e.planners {
        let _ = writeln!(s, "{}", one_line(&p.name));
        let _ = writeln!(s, "{} common properties", p.settings.len());
        for (k, v) in &p.settings {
            let _ = writeln!(s, "{} = {}", one_line(k), one_line(v));
        }
        let _ = writeln!(s, "{} properties for each run", PROPERTIES.len());
        for prop in PROPERTIES {
            let _ = writeln!(s, "{prop}");
        }
        let _ = writeln!(s, "{} runs", p.runs.len());
        for r in &p.runs {
            let _ = writeln!(s, "{}", r.line());
        }
        let _ = writeln!(s, ".");
    }
    s
}

/// The civil date and time (UTC) of a Unix time, `YYYY-MM-DD HH:MM:SS` (Howard Hinnant's
/// days-to-civil algorithm; no time-zone data needed).
pub fn utc(unix: u64) -> String {
    let days = (unix / 86_400) as i64;
    let secs = unix % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + (m <= 2) as i64;
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02}",
        secs / 3600,
        secs / 60 % 60,
        secs % 60
    )
}

/// The CPU's model name, from /proc/cpuinfo where there is one.
pub fn cpu_info() -> String {
    let text = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let model = text
        .lines()
        .find_map(|l| {
            l.strip_prefix("model name")
                .and_then(|r| r.split_once(':'))
                .map(|(_, v)| v.trim().to_owned())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{model}, {cores} cores available")
}

/// `--ompl-log`: pRRT and RRT on one scenario, one run per seed, as OMPL's benchmark log.
pub fn benchmark(a: &super::bench::Args, file: &Path, pool: &rayon::ThreadPool) -> super::CliResult {
    super::writable("--ompl-log", Some(file))?;
    let (path, l) = super::load_or_report(a.scenario.clone())?;
    let started = Instant::now();
    let unix = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let p = &l.scenario.planner;
    let mut planners = Vec::new();
    for alg in [Algorithm::Prrt, Algorithm::Rrt] {
        let mut runs = Vec::new();
        for seed in a.first_seed..=a.last_seed() {
            let o = Overrides {
                algorithm: Some(alg),
                seed: Some(seed),
                ..Default::default()
            };
            let r = pool.install(|| plan(&l, &o));
            let goal = &l.scenario.goal;
            let (length, difference, p_succ) = match &r.plan {
                Some(pl) => {
                    let e = pl.end();
                    (
                        pl.path_length,
                        ((e.x - goal.x).powi(2) + (e.y - goal.y).powi(2)).sqrt(),
                        pl.p_succ,
                    )
                }
                None => (f64::NAN, r.stats.closest_distance, 0.0),
            };
            runs.push(Run {
                time: r.timing.build_seconds,
                solved: r.plan.is_some(),
                status: if r.plan.is_some() { EXACT } else { TIMEOUT },
                length,
                difference,
                states: r.stats.nodes,
                iterations: r.stats.iterations,
                p_succ,
                particles_simulated: r.stats.particles_simulated,
            });
        }
        let particles = if alg == Algorithm::Prrt { p.particles } else { 1 };
        planners.push(Planner {
            name: format!("control_{}", if alg == Algorithm::Prrt { "pRRT" } else { "RRT" }),
            settings: vec![
                ("goal_bias".into(), p.goal_bias.to_string()),
                ("extend_length".into(), p.extend_length.to_string()),
                ("particles".into(), particles.to_string()),
                ("mode".into(), format!("{:?}", p.mode)),
                ("budget".into(), format!("{:?}", p.budget)),
                ("threads".into(), a.threads.to_string()),
            ],
            runs,
        });
    }
    let longest = planners
        .iter()
        .flat_map(|p| p.runs.iter().map(|r| r.time))
        .fold(0.0, f64::max);
    let sc = &l.scenario;
    let e = Experiment {
        name: sc.name.clone(),
        version: env!("CARGO_PKG_VERSION").into(),
        host: crate::ipc::client::hostname(),
        cpu: cpu_info(),
        date: utc(unix),
        setup: format!(
            "scenario {} ({}), digest {}\nvehicle {}\nstart ({}, {}, {}), goal ({}, {}) +- {} m\nfriction prior {:?}, nominal {}\n",
            path.display(),
            sc.name,
            l.digest,
            l.vehicle.name,
            sc.start.x,
            sc.start.y,
            sc.start.yaw,
            sc.goal.x,
            sc.goal.y,
            sc.goal.tolerance,
            sc.friction.prior,
            sc.friction.nominal
        ),
        seed: 1,
        // OMPL runs against a time limit; prrt's budget is the scenario's (iterations unless
        // it sets seconds), so the limit written is its seconds or else the longest run.
        time_limit: p.budget.seconds.unwrap_or(longest),
        total_time: started.elapsed().as_secs_f64(),
        planners,
    };
    crate::source::write_atomic(file, write(&e).as_bytes())
        .map_err(|err| super::bad_arg("--ompl-log", format!("cannot write {}: {err}", file.display())))?;
    println!(
        "OMPL benchmark log of {} runs per planner written to {}",
        a.seeds,
        file.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_dates() {
        assert_eq!(utc(0), "1970-01-01 00:00:00");
        assert_eq!(utc(951_782_400), "2000-02-29 00:00:00");
        assert_eq!(utc(1_797_500_000), "2026-12-17 09:33:20");
    }

    #[test]
    fn a_run_line_ends_every_value_with_a_separator() {
        let r = Run {
            time: 0.5,
            solved: false,
            status: TIMEOUT,
            length: f64::NAN,
            difference: 1.25,
            states: 10,
            iterations: 20,
            p_succ: 0.0,
            particles_simulated: 640,
        };
        assert_eq!(r.line(), "0.5; 0; 4; nan; 1.25; 10; 20; 0; 640; ");
        assert_eq!(r.line().split("; ").count() - 1, PROPERTIES.len());
    }
}
