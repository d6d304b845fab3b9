//! Paper §V: the three ATRV-Jr tests. Plan with pRRT (4WB model, Table IV sizes), execute open
//! loop with a friction drawn from the prior, and report build time, path length, planned and
//! reached end and endpoint error next to the paper's table.

use super::campaign;
use super::experiment::Experiment;
use crate::exec::run_open_loop;
use crate::rng;
use crate::scenario::{Algorithm, Loaded, PlantKind, load_scenario};
use crate::sim::SimModel;
use crate::source::write_atomic;
use serde::{Deserialize, Serialize};
use std::fmt::Write;
use std::path::Path;
use std::sync::Arc;

/// `scenarios/experiments/atrv.ron`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "Atrv")]
pub struct AtrvConfig {
    /// The three test scenarios, relative to the config.
    pub tests: Vec<String>,
    /// Plans per test (each with its own seed).
    pub repetitions: usize,
    pub seed: u64,
    /// Plant the plans execute on (default: the internal simulator).
    #[serde(default = "super::internal")]
    pub plant: PlantKind,
}

/// One row of the paper's §V table.
pub struct PaperRow {
    pub build_s: f64,
    pub path_m: f64,
    pub planned: (f64, f64),
    pub reached: (f64, f64),
    pub error_m: f64,
}

/// The paper's §V table.
pub const PAPER: [PaperRow; 3] = [
    PaperRow {
        build_s: 0.407684,
        path_m: 4.59887,
        planned: (4.59809, 0.0780552),
        reached: (4.60993, -0.0397487),
        error_m: 0.118398,
    },
    PaperRow {
        build_s: 3.93594,
        path_m: 4.54368,
        planned: (4.26976, -1.56048),
        reached: (4.15812, -1.69545),
        error_m: 0.175158,
    },
    PaperRow {
        build_s: 9.10327,
        path_m: 8.74798,
        planned: (7.0689, -5.15592),
        reached: (7.07212, -5.26122),
        error_m: 0.105347,
    },
];

pub const HEADER: &str = "trial,test,repetition,friction,build_s,path_m,planned_x,planned_y,reached_x,reached_y,error_m,failure,plant,outcome\n";

/// A trial's outcome in words: `goal` (ended inside the goal), `unsolved` (no plan), a vehicle
/// failure (`tip-over`, `keep-out`, ...), `plan-ends-in-keep-out` (the plan itself was unsafe)
/// or `missed` (ended outside the goal, no failure).
fn outcome(l: &Loaded, plan_end: (f64, f64), e: &crate::exec::Execution) -> String {
    if l.scenario
        .obstacles
        .keep_out
        .iter()
        .any(|z| z.contains(plan_end.0, plan_end.1))
    {
        "plan-ends-in-keep-out".into()
    } else if let Some(f) = e.failure {
        f.label().into()
    } else if e.success {
        "goal".into()
    } else {
        "missed".into()
    }
}

pub fn trial(cfg: &AtrvConfig, tests: &[(Loaded, Arc<SimModel>)], t: usize, sinks: &super::Sinks) -> String {
    let (test, rep) = (t % tests.len(), t / tests.len());
    let (l, model) = &tests[test];
    let seed = rng::derive(cfg.seed, &[rng::purpose::EXPERIMENT, 0xa7, rep as u64]);
    let out = super::plan_for(l, Algorithm::Prrt, seed, None, sinks.rec);
    let Some(p) = out.plan else {
        return format!(
            "{t},{},{rep},,{:.6},,,,,,,unsolved,{:?},unsolved\n",
            test + 1,
            out.timing.build_seconds,
            cfg.plant
        );
    };
    let mu = l
        .scenario
        .friction
        .prior
        .sample(&mut rng::stream(seed, &[rng::purpose::EXECUTE]));
    let mut plant = crate::plant::build(cfg.plant, l, &l.vehicle, model);
    plant.set_friction(mu);
    let e = run_open_loop(plant, &p).1.unwrap_or_else(|a| a.partial);
    sinks.run(super::Executed {
        k: 0,
        execution: &e,
        vehicle: &l.vehicle,
        label: format!("mu {mu:.3}, error {:.3} m", e.endpoint_error),
        scenario: l,
        friction: mu,
        plant: cfg.plant,
    });
    let end = p.end();
    format!(
        "{t},{},{rep},{mu:.4},{:.6},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{},{:?},{}\n",
        test + 1,
        out.timing.build_seconds,
        p.path_length,
        end.x,
        end.y,
        e.end.x,
        e.end.y,
        e.endpoint_error,
        e.failure.map_or("none", |f| f.label()),
        cfg.plant,
        outcome(l, (end.x, end.y), &e)
    )
}

pub fn load_tests(cfg: &AtrvConfig, config: &Path) -> Result<Vec<(Loaded, Arc<SimModel>)>, crate::diag::Diagnostics> {
    cfg.tests
        .iter()
        .map(|rel| {
            let l = load_scenario(&crate::source::resolve(config, rel))?;
            let m = Arc::new(SimModel::from_loaded(&l));
            Ok((l, m))
        })
        .collect()
}

/// The campaign: the test scenarios with their models.
pub struct Atrv {
    cfg: AtrvConfig,
    tests: Vec<(Loaded, Arc<SimModel>)>,
}

impl Experiment for Atrv {
    const NAME: &'static str = "atrv";
    const COLUMNS: &'static str = HEADER;
    type Config = AtrvConfig;

    fn check(cfg: &AtrvConfig, c: &mut crate::diag::Checker) {
        super::experiment::count(c, "tests", cfg.tests.len(), 100);
        super::experiment::count(c, "repetitions", cfg.repetitions, super::experiment::MAX_TRIALS);
    }

    fn prepare(cfg: AtrvConfig, config: &Path) -> Result<Atrv, crate::diag::Diagnostics> {
        let tests = load_tests(&cfg, config)?;
        Ok(Atrv { cfg, tests })
    }

    fn inputs(&self) -> Vec<(String, String)> {
        self.tests
            .iter()
            .map(|(l, _)| super::experiment::scenario_input(l))
            .collect()
    }

    fn config(&self) -> &AtrvConfig {
        &self.cfg
    }

    fn trials(&self) -> usize {
        self.tests.len() * self.cfg.repetitions
    }

    fn run_one(&self, t: usize, sinks: &super::Sinks) -> String {
        trial(&self.cfg, &self.tests, t, sinks)
    }

    fn describe(&self) -> String {
        let choices: Vec<String> = self.tests.iter().map(|(l, _)| super::plan_choice(l)).collect();
        choices.join(" ")
    }

    fn finish(_: &AtrvConfig, dir: &Path, trials: usize) -> std::io::Result<Option<String>> {
        finish(dir, trials)
    }
}

/// results.csv and summary.md, once all trials exist: per test, every trial's outcome counted
/// and named, and the median trial (by endpoint error, among those with a plan) with its own
/// planned and reached ends next to the paper's, then every trial.
pub fn finish(dir: &Path, trials: usize) -> std::io::Result<Option<String>> {
    let Some(rows) = campaign::collect(dir, trials)? else {
        return Ok(None);
    };
    write_atomic(&dir.join("results.csv"), format!("{HEADER}{rows}").as_bytes())?;
    let rows: Vec<Vec<&str>> = rows
        .lines()
        .map(|l| l.split(',').collect())
        .filter(|f: &Vec<&str>| f.len() >= 14)
        .collect();
    let plant = rows.first().map_or("?", |f| f[12]);
    let mut md = format!(
        "# Paper §V: ATRV-Jr tests (pRRT, 4WB model with Table IV sizes; executed open loop on the {} plant)\n\n",
        plant.to_lowercase()
    );
    md.push_str(&super::experiment::setup_of(dir));
    md.push_str("| test | | build time (s) | path length (m) | planned end | reached end | endpoint error (m) | outcomes |\n|---|---|---|---|---|---|---|---|\n");
    let num = |v: &str| v.parse::<f64>().unwrap_or(f64::NAN);
    for (i, paper) in PAPER.iter().enumerate() {
        let test: Vec<&Vec<&str>> = rows.iter().filter(|f| f[1] == (i + 1).to_string()).collect();
        let mut counts: Vec<(&str, usize)> = Vec::new();
        for f in &test {
            match counts.iter_mut().find(|(k, _)| *k == f[13]) {
                Some(c) => c.1 += 1,
                None => counts.push((f[13], 1)),
            }
        }
        counts.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(b.0)));
        let outcomes = counts
            .iter()
            .map(|(k, n)| format!("{n} {k}"))
            .collect::<Vec<_>>()
            .join(", ");
        let mut solved: Vec<&&Vec<&str>> = test.iter().filter(|f| f[13] != "unsolved").collect();
        solved.sort_by(|a, b| num(a[10]).total_cmp(&num(b[10])));
        match solved.get(solved.len().saturating_sub(1) / 2) {
            Some(f) => {
                let _ = writeln!(
                    md,
                    "| {} | ours: trial {}, the median of {} | {:.4} | {:.4} | ({:.3}, {:.3}) | ({:.3}, {:.3}) | {:.4} | {outcomes} |",
                    i + 1,
                    f[0],
                    test.len(),
                    num(f[4]),
                    num(f[5]),
                    num(f[6]),
                    num(f[7]),
                    num(f[8]),
                    num(f[9]),
                    num(f[10])
                );
            }
            None => {
                let _ = writeln!(
                    md,
                    "| {} | ours: no plan in {} trials | | | | | | {outcomes} |",
                    i + 1,
                    test.len()
                );
            }
        }
        let _ = writeln!(
            md,
            "| {} | paper | {} | {} | ({}, {}) | ({}, {}) | {} | one run |",
            i + 1,
            paper.build_s,
            paper.path_m,
            paper.planned.0,
            paper.planned.1,
            paper.reached.0,
            paper.reached.1,
            paper.error_m
        );
    }
    md.push_str("\nEvery trial:\n\n| trial | test | friction | build time (s) | endpoint error (m) | outcome |\n|---|---|---|---|---|---|\n");
    for f in &rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} |",
            f[0], f[1], f[3], f[4], f[10], f[13]
        );
    }
    write_atomic(&dir.join("summary.md"), md.as_bytes())?;
    Ok(Some(md))
}
