//! The paper's Table III and Figs. 6-7: plan each case with the 4WB, 6WB and 6WRB internal
//! models, execute every plan on the physics plant with a FIDO-class rover, and compare the
//! endpoint errors (raw, and scaled by the start-goal distance) with the paper's.

use super::campaign;
use super::experiment::Experiment;
use super::svg::{Series, bar_chart};
use crate::exec::Executor;
use crate::physics::PhysicsPlant;
use crate::rng;
use crate::scenario::{Algorithm, ExecMode, Loaded, load_scenario, load_vehicle};
use crate::source::write_atomic;
use crate::vehicle::VehicleSpec;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// `scenarios/experiments/table3.ron`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "Table3")]
pub struct Table3Config {
    /// The goal cases, scenario files relative to the config.
    pub cases: Vec<String>,
    /// Planning vehicle models, in the table's column order.
    pub models: Vec<String>,
    /// The vehicle every plan executes on (physics plant).
    pub executor: String,
    /// Plans per case and model (the paper's 20 iterations).
    pub iterations: usize,
    pub seed: u64,
    #[serde(default = "open_loop")]
    pub mode: ExecMode,
    /// pRRT batch size (default: the scenario's).
    #[serde(default)]
    pub particles: Option<usize>,
}

fn open_loop() -> ExecMode {
    ExecMode::OpenLoop
}

/// Scaled error (raw / distance) of Table III: rows per case, columns 4WB, 6WB, 6WRB.
pub const PAPER: [[f64; 3]; 4] = [
    [0.1793, 0.1338, 0.1250],
    [0.1193, 0.1197, 0.1014],
    [0.1493, 0.1501, 0.1299],
    [0.1542, 0.1849, 0.1300],
];
/// Table III's distances, m.
pub const DISTANCES: [f64; 4] = [2.2597, 4.4463, 6.3354, 6.6298];

pub const HEADER: &str = "trial,case,model,iteration,friction,distance,build_s,path_m,planned_x,planned_y,\
reached_x,reached_y,raw_error_m,scaled_error,success,failure,sim_s,wall_s\n";

/// What the trials share: every (case, model) scenario, and the executing vehicle.
pub struct Setup {
    /// `cases[c][m]`: case c with planning model m swapped in.
    pub cases: Vec<Vec<Loaded>>,
    pub labels: Vec<String>,
    pub executor: VehicleSpec,
    /// How case c is executed (its `execution` section on the executing vehicle).
    pub executors: Vec<Executor>,
    /// The model and executor vehicle files, for the campaign's fingerprint.
    pub vehicle_files: Vec<PathBuf>,
}

pub fn load(cfg: &Table3Config, config: &Path) -> Result<Setup, crate::diag::Diagnostics> {
    let models: Vec<VehicleSpec> = cfg
        .models
        .iter()
        .map(|m| load_vehicle(&crate::source::resolve(config, m)))
        .collect::<Result<_, _>>()?;
    let executor = load_vehicle(&crate::source::resolve(config, &cfg.executor))?;
    let mut cases = Vec::new();
    let mut executors = Vec::new();
    for rel in &cfg.cases {
        let path = crate::source::resolve(config, rel);
        let l = load_scenario(&path)?;
        let e = Executor::resolve(&l.scenario.execution, &executor, Default::default())
            .map_err(|(field, why)| crate::diag::Diagnostics::single(&path, None, Some(&field), why))?;
        executors.push(e);
        cases.push(
            models
                .iter()
                .map(|v| Loaded {
                    vehicle: v.clone(),
                    vehicle_path: None,
                    ..l.clone()
                })
                .collect(),
        );
    }
    Ok(Setup {
        cases,
        labels: models.iter().map(|v| v.control.label().to_owned()).collect(),
        executor,
        executors,
        vehicle_files: cfg
            .models
            .iter()
            .chain(std::iter::once(&cfg.executor))
            .map(|m| crate::source::resolve(config, m))
            .collect(),
    })
}

pub fn trials(cfg: &Table3Config) -> usize {
    cfg.cases.len() * cfg.models.len() * cfg.iterations
}

/// Trial `t`: model `t % M`, case `(t / M) % C`, iteration `t / (M C)`. The three models of one
/// (case, iteration) meet the same true friction, so their errors compare pairwise.
pub fn trial(cfg: &Table3Config, s: &Setup, t: usize, sinks: &super::Sinks) -> String {
    let (nm, nc) = (cfg.models.len(), cfg.cases.len());
    let (m, c, it) = (t % nm, (t / nm) % nc, t / (nm * nc));
    let l = &s.cases[c][m];
    let pair = rng::derive(cfg.seed, &[rng::purpose::EXPERIMENT, 0x7ab1e3, c as u64, it as u64]);
    let mu = l
        .scenario
        .friction
        .prior
        .sample(&mut rng::stream(pair, &[rng::purpose::EXECUTE]));
    let seed = rng::derive(pair, &[rng::purpose::PLANNER, m as u64]);
    let out = super::plan_for(l, Algorithm::Prrt, seed, cfg.particles, sinks.rec);
    let sc = &l.scenario;
    let dist = ((sc.goal.x - sc.start.x).powi(2) + (sc.goal.y - sc.start.y).powi(2)).sqrt();
    let label = &s.labels[m];
    let Some(p) = out.plan else {
        return format!(
            "{t},{},{label},{it},{mu:.4},{dist:.4},{:.4},,,,,,,,false,unsolved,,\n",
            c + 1,
            out.timing.build_seconds
        );
    };
    let plant = PhysicsPlant::new(&s.executor, l);
    let t0 = std::time::Instant::now();
    let (_, e) = s.executors[c].with_mode(cfg.mode).run_simulated(plant, &p, mu);
    sinks.run(super::Executed {
        k: 0,
        execution: &e,
        vehicle: &s.executor,
        label: format!(
            "{} on {label}'s plan, mu {mu:.3}, error {:.3} m",
            s.executor.name, e.endpoint_error
        ),
        scenario: l,
        friction: mu,
        plant: crate::scenario::PlantKind::Physics,
    });
    let end = p.end();
    format!(
        "{t},{},{label},{it},{mu:.4},{dist:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.5},{:.5},{},{},{:.2},{:.3}\n",
        c + 1,
        out.timing.build_seconds,
        p.path_length,
        end.x,
        end.y,
        e.end.x,
        e.end.y,
        e.endpoint_error,
        e.endpoint_error / dist,
        e.success,
        e.failure.map_or("none", |f| f.label()),
        e.sim_seconds,
        t0.elapsed().as_secs_f64()
    )
}

/// The campaign: its config and what the trials share.
pub struct Table3 {
    cfg: Table3Config,
    setup: Setup,
}

impl Experiment for Table3 {
    const NAME: &'static str = "table3";
    const COLUMNS: &'static str = HEADER;
    type Config = Table3Config;

    fn check(cfg: &Table3Config, c: &mut crate::diag::Checker) {
        use super::experiment::{MAX_TRIALS, count};
        count(c, "cases", cfg.cases.len(), 100);
        count(c, "models", cfg.models.len(), 100);
        count(c, "iterations", cfg.iterations, MAX_TRIALS);
        super::experiment::particles(c, cfg.particles);
    }

    fn prepare(cfg: Table3Config, config: &Path) -> Result<Table3, crate::diag::Diagnostics> {
        let setup = load(&cfg, config)?;
        Ok(Table3 { cfg, setup })
    }

    fn inputs(&self) -> Vec<(String, String)> {
        let mut out: Vec<_> = self
            .setup
            .cases
            .iter()
            .map(|c| super::experiment::scenario_input(&c[0]))
            .collect();
        out.extend(
            self.setup
                .vehicle_files
                .iter()
                .map(|p| super::experiment::file_input(p)),
        );
        out
    }

    fn config(&self) -> &Table3Config {
        &self.cfg
    }

    fn trials(&self) -> usize {
        trials(&self.cfg)
    }

    fn run_one(&self, t: usize, sinks: &super::Sinks) -> String {
        trial(&self.cfg, &self.setup, t, sinks)
    }

    fn describe(&self) -> String {
        let choices: Vec<String> = self
            .setup
            .cases
            .iter()
            .filter_map(|c| c.first())
            .map(super::plan_choice)
            .collect();
        choices.join(" ")
    }

    fn finish(_: &Table3Config, dir: &Path, trials: usize) -> std::io::Result<Option<String>> {
        finish(dir, trials)
    }
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (
        m,
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt(),
    )
}

/// results.csv, summary.md (Table III layout, ours next to the paper's) and the Fig. 6/7 bar
/// charts, once every trial exists.
pub fn finish(dir: &Path, trials: usize) -> std::io::Result<Option<String>> {
    let Some(rows) = campaign::collect(dir, trials)? else {
        return Ok(None);
    };
    write_atomic(&dir.join("results.csv"), format!("{HEADER}{rows}").as_bytes())?;
    // (case, model) -> (raw errors, scaled errors); unsolved plans counted apart.
    let mut cells: BTreeMap<(usize, String), (Vec<f64>, Vec<f64>)> = BTreeMap::new();
    let mut models: Vec<String> = Vec::new();
    let mut unsolved = 0;
    for line in rows.lines() {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() < 16 {
            continue;
        }
        if !models.iter().any(|m| m == f[2]) {
            models.push(f[2].to_owned());
        }
        let (Ok(case), Ok(raw), Ok(scaled)) = (f[1].parse::<usize>(), f[12].parse::<f64>(), f[13].parse::<f64>())
        else {
            unsolved += 1;
            continue;
        };
        let e = cells.entry((case, f[2].to_owned())).or_default();
        e.0.push(raw);
        e.1.push(scaled);
    }
    let cases: Vec<usize> = cells
        .keys()
        .map(|k| k.0)
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    let paper_col = |m: &str| ["4WB", "6WB", "6WRB"].iter().position(|x| *x == m);
    let mut md = String::from(
        "# Table III: scaled endpoint error (raw / start-goal distance), ours (paper)\n\n\
         Plans by pRRT with each internal model; every plan executed on the physics plant \
         (rapier3d) with the FIDO-like rover.\n\n",
    );
    md.push_str(&super::experiment::setup_of(dir));
    let _ = writeln!(md, "| case | distance | {} |", models.join(" | "));
    let _ = writeln!(md, "|---|---|{}", "---|".repeat(models.len()));
    let mut case_means: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    for &c in &cases {
        let d = DISTANCES.get(c - 1).map_or(String::from("?"), |d| format!("{d} m"));
        let mut line = format!("| {c} | {d} |");
        for m in &models {
            let (mean, _) = mean_sd(cells.get(&(c, m.clone())).map_or(&[][..], |v| &v.1));
            case_means.entry(m).or_default().push(mean);
            let paper = paper_col(m).and_then(|j| PAPER.get(c - 1).map(|r| r[j]));
            let _ = write!(
                line,
                " {mean:.4} ({}) |",
                paper.map_or("-".into(), |p| format!("{p:.4}"))
            );
        }
        md.push_str(&line);
        md.push('\n');
    }
    let paper_stat = |j: usize, f: &dyn Fn(&[f64]) -> f64| f(&PAPER.iter().map(|r| r[j]).collect::<Vec<_>>());
    let avg = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let scope = |v: &[f64]| v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min);
    for (name, f) in [("Average", &avg as &dyn Fn(&[f64]) -> f64), ("Error scope", &scope)] {
        let mut line = format!("| {name} | |");
        for m in &models {
            let ours = f(case_means.get(m.as_str()).map_or(&[][..], |v| v));
            let paper = paper_col(m).map(|j| paper_stat(j, f));
            let _ = write!(
                line,
                " {ours:.4} ({}) |",
                paper.map_or("-".into(), |p| format!("{p:.4}"))
            );
        }
        md.push_str(&line);
        md.push('\n');
    }
    md.push_str("\nRaw endpoint error, m (mean +- sd over the iterations):\n\n");
    let _ = writeln!(md, "| case | {} |", models.join(" | "));
    let _ = writeln!(md, "|---|{}", "---|".repeat(models.len()));
    for &c in &cases {
        let mut line = format!("| {c} |");
        for m in &models {
            let v = cells.get(&(c, m.clone()));
            let (mean, sd) = mean_sd(v.map_or(&[][..], |v| &v.0));
            let _ = write!(line, " {mean:.4} +- {sd:.4} (n={}) |", v.map_or(0, |v| v.0.len()));
        }
        md.push_str(&line);
        md.push('\n');
    }
    if unsolved > 0 {
        let _ = writeln!(
            md,
            "\n{unsolved} plan(s) found no solution within budget and are left out."
        );
    }
    write_atomic(&dir.join("summary.md"), md.as_bytes())?;

    let colours = ["#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd"];
    let groups: Vec<String> = cases.iter().map(|c| format!("case {c}")).collect();
    for (file, title, y_label, raw) in [
        (
            "fig6_raw_error.svg",
            "Raw endpoint error by planning model (paper Fig. 6)",
            "raw error, m",
            true,
        ),
        (
            "fig7_scaled_error.svg",
            "Scaled endpoint error by planning model (paper Fig. 7)",
            "raw error / distance",
            false,
        ),
    ] {
        let series: Vec<Series> = models
            .iter()
            .enumerate()
            .map(|(i, m)| Series {
                label: format!("{m} (± 1 sd)"),
                colour: colours[i % colours.len()],
                points: cases
                    .iter()
                    .enumerate()
                    .filter_map(|(g, &c)| {
                        let v = cells.get(&(c, m.clone()))?;
                        let (mean, sd) = mean_sd(if raw { &v.0 } else { &v.1 });
                        Some(super::svg::sym(g as f64, mean, sd))
                    })
                    .collect(),
            })
            .collect();
        write_atomic(&dir.join(file), bar_chart(title, &groups, y_label, &series).as_bytes())?;
    }
    Ok(Some(md))
}
