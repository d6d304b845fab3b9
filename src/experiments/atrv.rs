//! Paper §V: the three ATRV-Jr tests. Plan with pRRT (4WB model, Table IV sizes), execute open
//! loop with a friction drawn from the prior, and report build time, path length, planned and
//! reached end and endpoint error next to the paper's table.

use super::campaign;
use super::experiment::Experiment;
use crate::exec::run_open_loop;
use crate::record::Recorder;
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

pub const HEADER: &str =
    "trial,test,repetition,friction,build_s,path_m,planned_x,planned_y,reached_x,reached_y,error_m,failure,plant\n";

pub fn trial(cfg: &AtrvConfig, tests: &[(Loaded, Arc<SimModel>)], t: usize, rec: Option<&Recorder>) -> String {
    let (test, rep) = (t % tests.len(), t / tests.len());
    let (l, model) = &tests[test];
    let seed = rng::derive(cfg.seed, &[rng::purpose::EXPERIMENT, 0xa7, rep as u64]);
    let out = super::plan_for(l, Algorithm::Prrt, seed, None, rec);
    let Some(p) = out.plan else {
        return format!(
            "{t},{},{rep},,{:.6},,,,,,,unsolved,{:?}\n",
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
    super::record_run(
        rec,
        0,
        &e,
        &l.vehicle,
        &format!("mu {mu:.3}, error {:.3} m", e.endpoint_error),
    );
    let end = p.end();
    format!(
        "{t},{},{rep},{mu:.4},{:.6},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{},{:?}\n",
        test + 1,
        out.timing.build_seconds,
        p.path_length,
        end.x,
        end.y,
        e.end.x,
        e.end.y,
        e.endpoint_error,
        e.failure.map_or("none", |f| f.label()),
        cfg.plant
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

    fn run_one(&self, t: usize, rec: Option<&Recorder>) -> String {
        trial(&self.cfg, &self.tests, t, rec)
    }

    fn finish(_: &AtrvConfig, dir: &Path, trials: usize) -> std::io::Result<Option<String>> {
        finish(dir, trials)
    }
}

/// results.csv and summary.md (medians per test next to the paper), once all trials exist.
pub fn finish(dir: &Path, trials: usize) -> std::io::Result<Option<String>> {
    let Some(rows) = campaign::collect(dir, trials)? else {
        return Ok(None);
    };
    write_atomic(&dir.join("results.csv"), format!("{HEADER}{rows}").as_bytes())?;
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        if v.is_empty() { f64::NAN } else { v[v.len() / 2] }
    };
    let plant = rows.lines().next().and_then(|l| l.rsplit(',').next()).unwrap_or("?");
    let mut md = format!(
        "# Paper §V: ATRV-Jr tests (pRRT, 4WB model with Table IV sizes; executed open loop on the {} plant)\n\n",
        plant.to_lowercase()
    );
    md.push_str("| test | | build time (s) | path length (m) | planned end | reached end | endpoint error (m) |\n|---|---|---|---|---|---|---|\n");
    for (i, paper) in PAPER.iter().enumerate() {
        let mine: Vec<Vec<f64>> = rows
            .lines()
            .map(|l| l.split(',').collect::<Vec<_>>())
            .filter(|f| f.len() >= 12 && f[1] == (i + 1).to_string() && f[11] != "unsolved")
            .map(|f| f[4..11].iter().map(|v| v.parse().unwrap_or(f64::NAN)).collect())
            .collect();
        let col = |k: usize| median(mine.iter().map(|r| r[k]).collect());
        let _ = writeln!(
            md,
            "| {} | ours (median of {}) | {:.4} | {:.4} | ({:.3}, {:.3}) | ({:.3}, {:.3}) | {:.4} |",
            i + 1,
            mine.len(),
            col(0),
            col(1),
            col(2),
            col(3),
            col(4),
            col(5),
            col(6)
        );
        let _ = writeln!(
            md,
            "| {} | paper | {} | {} | ({}, {}) | ({}, {}) | {} |",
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
    write_atomic(&dir.join("summary.md"), md.as_bytes())?;
    Ok(Some(md))
}
