//! `prrt plan`: grow a pRRT (or RRT) tree on a scenario and write the plan.

use crate::planner::{self, Overrides, Planner, Stop, export};
use crate::source::write_atomic;
use std::fmt::Write;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario RON file (default: the embedded default scenario).
    pub scenario: Option<PathBuf>,
    /// Planner: prrt or rrt (default: the scenario's).
    #[arg(long = "planner", value_enum)]
    pub algorithm: Option<crate::scenario::Algorithm>,
    /// Seed (default: the scenario's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Monte Carlo batch size N (pRRT).
    #[arg(long)]
    pub particles: Option<usize>,
    /// Write the plan (RON, what `execute` reads) here.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write the plan for other tools: path.csv (one row per node: pose, the action that
    /// led to it, P_reach) or path.json (the same, with the query and the mean path).
    #[arg(long, value_name = "FILE.csv|FILE.json")]
    pub export: Option<PathBuf>,
    #[command(flatten)]
    pub query: super::query::QueryArgs,
    /// Worker threads (default: all cores); the plan does not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Add wall-clock timings to the plan file (which then differs run to run).
    #[arg(long)]
    pub timing: bool,
    /// Add a time budget, s (the plan then depends on machine speed).
    #[arg(long, allow_hyphen_values = true)]
    pub seconds: Option<f64>,
    /// Re-estimate the chosen plan's P_succ on N fresh particles replayed open loop (the
    /// scenario's `planner.evaluate`; docs/PLANNER.md).
    #[arg(long, value_name = "N")]
    pub evaluate: Option<usize>,
    /// Choose the plan among the K most probable routes to the goal by their evaluation (the scenario's
    /// `planner.candidates`; needs an evaluation; docs/PLANNER.md).
    #[arg(long, value_name = "K")]
    pub candidates: Option<usize>,
    #[command(flatten)]
    pub record: crate::record::RecordArgs,
}

pub fn run(a: Args) -> super::CliResult {
    super::writable("--out", a.out.as_deref())?;
    let export = match &a.export {
        Some(p) => Some((
            p.clone(),
            export::Format::of(p).ok_or_else(|| {
                super::bad_arg(
                    "--export",
                    format!("expected a .csv or .json file, got {}", p.display()),
                )
            })?,
        )),
        None => None,
    };
    super::writable("--export", a.export.as_deref())?;
    let (path, loaded) = super::load_or_report(a.scenario)?;
    let loaded = a.query.apply(&loaded)?;
    let bad = super::bad_arg;
    if let Some(n) = a.particles
        && !(1..=crate::budget::MAX_PARTICLES).contains(&n)
    {
        return Err(bad(
            "--particles",
            format!("expected 1..=1000000 particles (as the scenario field), got {n}"),
        ));
    }
    if let Some(n) = a.evaluate
        && !(1..=crate::budget::MAX_PARTICLES).contains(&n)
    {
        return Err(bad(
            "--evaluate",
            format!("expected 1..=1000000 evaluation particles (as the scenario field), got {n}"),
        ));
    }
    if let Some(k) = a.candidates {
        let evaluated = a.evaluate.or(loaded.scenario.planner.evaluate).is_some();
        if let Some(problem) = crate::scenario::candidates_problem(k, evaluated, "add --evaluate N") {
            return Err(bad("--candidates", problem));
        }
    }
    if let Some(s) = a.seconds {
        super::flag_in(
            "--seconds",
            s,
            1e-3,
            crate::planner::MAX_PLAN_SECONDS,
            "a time budget, s,",
        )?;
    }
    let pool = super::worker_pool(a.threads)?;
    let o = Overrides {
        algorithm: a.algorithm,
        seed: a.seed,
        particles: a.particles,
        budget_seconds: a.seconds,
        evaluate: a.evaluate,
        candidates: a.candidates,
        ..Default::default()
    };
    let rec = super::open_recording(&a.record, &loaded.scenario.name, &loaded.terrain)?;
    let mut planner = Planner::new(&loaded, &o);
    if let Some(r) = &rec {
        crate::record::observe_planner(&mut planner, r, &loaded.terrain);
    }
    let until = planner.default_termination();
    // A time budget can be long: show how much of it has passed.
    let budget = match (loaded.scenario.planner.budget.seconds, a.seconds) {
        (Some(x), Some(y)) => Some(x.min(y)),
        (x, y) => x.or(y),
    };
    let progress = budget.map(|s| {
        std::sync::Arc::new(crate::progress::Progress::new(
            "planning",
            "s of the time budget",
            s.ceil() as u64,
        ))
    });
    let until = match &progress {
        Some(p) => {
            let p = p.clone();
            planner::Termination::Any(vec![
                until,
                planner::Termination::Condition(std::sync::Arc::new(move |pr| {
                    p.set(pr.elapsed as u64);
                    false
                })),
            ])
        }
        None => until,
    };
    let out = pool.install(|| planner.solve(&until));
    if let Some(p) = &progress {
        p.finish();
    }
    if let (Some(r), Some(p)) = (&rec, &out.plan)
        && let Err(e) = crate::record::log_plan(r, p, &loaded.terrain)
    {
        return Err(bad("--rerun", e));
    }
    super::close_recording(rec)?;
    print!("{}", summary(&path, &out));
    let Some(mut plan) = out.plan else {
        return Err(super::CliError::unsuccessful(no_solution(&out, &loaded)));
    };
    if a.timing {
        plan.timing = Some(out.timing.clone());
    }
    if let Some(file) = &a.out {
        // Found again from the plan file's folder, wherever the command runs.
        let folder = file
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        plan.source = crate::source::relative_to(&path, folder).display().to_string();
        if let Err(e) = write_atomic(file, plan.to_ron().as_bytes()) {
            return Err(bad("--out", format!("cannot write {}: {e}", file.display())));
        }
        println!("plan written to {}", file.display());
    }
    if let Some((file, format)) = &export {
        if let Err(e) = write_atomic(file, export::export(&plan, *format).as_bytes()) {
            return Err(bad("--export", format!("cannot write {}: {e}", file.display())));
        }
        println!("plan exported to {}", file.display());
    }
    Ok(())
}

fn summary(path: &Path, out: &planner::Outcome) -> String {
    let mut s = String::new();
    let st = &out.stats;
    let t = &out.timing;
    let _ = writeln!(s, "plan {}:", path.display());
    match &out.plan {
        Some(p) => {
            let _ = writeln!(
                s,
                "  solved ({:?}, N = {}): P_succ {:.4}, path length {:.4} m, {} actions, {:.2} s to drive",
                p.algorithm,
                p.particles,
                p.p_succ,
                p.path_length,
                p.actions.len(),
                p.duration()
            );
            if let Some(v) = &p.evaluation {
                let (lo, hi) = crate::experiments::reliability::wilson(v.successes, v.particles);
                let _ = writeln!(
                    s,
                    "  P_succ evaluated open loop on {} fresh particles: {} reached the goal, 95 % interval [{lo:.4}, {hi:.4}]; the tree's estimate was {:.4}",
                    v.particles, v.successes, v.tree_p_succ
                );
                if v.candidates > 1 {
                    let _ = writeln!(
                        s,
                        "  chosen by evaluation among the tree's {} most probable routes to the goal: its number {} in the tree's order",
                        v.candidates, v.tree_rank
                    );
                }
            }
            let e = p.end();
            let _ = writeln!(
                s,
                "  planned end ({:.4}, {:.4}), goal ({}, {}) +- {}",
                e.x, e.y, p.goal.x, p.goal.y, p.goal.tolerance
            );
        }
        None => {
            let _ = writeln!(s, "  not solved ({})", out.stop.label());
        }
    }
    let _ = writeln!(
        s,
        "  build time {:.4} s, {} iterations, {} nodes, {} particles simulated, {} simulator steps",
        t.build_seconds, st.iterations, st.nodes, st.particles_simulated, st.simulator_steps
    );
    let _ = writeln!(
        s,
        "  {} rejected selections, {} repeated actions, {} cluster splits, {} dead extensions, {} pruned, {} failed particles",
        st.rejected_selections,
        st.repeated_actions,
        st.cluster_splits,
        st.dead_extensions,
        st.pruned,
        st.failed_particles
    );
    let stages: Vec<String> = t.stages.iter().map(|(n, v)| format!("{n} {:.4}", v)).collect();
    let how = match t.stage_stride {
        1 => "measured on every iteration".to_owned(),
        n => format!("timed on 1 iteration in {n}, scaled to all, at most the build time"),
    };
    let _ = writeln!(s, "  time per stage (s, {how}): {}", stages.join(", "));
    if out.stop != Stop::Solved && out.plan.is_some() {
        let _ = writeln!(
            s,
            "  (anytime: best goal node kept when the {} ran out)",
            out.stop.label()
        );
    }
    s
}

/// Why a search found nothing: the budget, how close it came, the particles' failures by kind
/// and the likeliest cause of the commonest one.
pub(super) fn no_solution(out: &planner::Outcome, l: &crate::scenario::Loaded) -> String {
    use crate::sim::Failure;
    let s = &out.stats;
    let mut text = format!(
        "no solution: the {} ran out after {} iterations and {} nodes; the closest node came within {:.3} m of the goal (P_reach {:.3})",
        out.stop.label(),
        s.iterations,
        s.nodes,
        s.closest_distance,
        s.closest_p_reach
    );
    let simulated = s.particles_simulated.max(1);
    if s.failed_particles > 0 {
        let _ = write!(
            text,
            "\n  failed particles: {} of {} ({})",
            s.failed_particles,
            s.particles_simulated,
            out.failures.summary()
        );
    }
    let sc = &l.scenario;
    let mostly_failed = s.failed_particles * 2 > simulated;
    let cause = match out.failures.dominant() {
        Some(Failure::RockCollision) if mostly_failed => {
            let st = crate::vehicle::stance(&l.vehicle);
            match crate::sim::script::flat_ground_trial(&l.vehicle, sc.planner.speed) {
                Some((f, t)) => format!(
                    "the vehicle cannot drive even on flat ground ({} after {t:.2} s; at rest its underside is {:.3} m above the \
ground, static sag {:.3} m): `prrt check` says why",
                    f.label(),
                    st.clearance,
                    st.sag
                ),
                None => format!(
                    "the chassis ({:.3} m of ground clearance at rest) hits rocks, crater rims or steep ground on the way: a route \
round them, a larger goal tolerance, or more clearance (body.com_height, wheel radius)",
                    st.clearance
                ),
            }
        }
        Some(Failure::Stuck) if mostly_failed => {
            "the wheels cannot climb: slopes too steep for the friction prior's low end or the torque limit; a lower goal or a gentler route".into()
        }
        Some(Failure::TipOver) if mostly_failed => "slopes beyond the vehicle's tip_over limits".into(),
        Some(Failure::KeepOut) if mostly_failed => "keep-out zones block the way: the goal may be enclosed".into(),
        Some(Failure::OutOfMap) if mostly_failed => "paths leave the map: start or goal too close to its edge".into(),
        _ => "the budget is too small for this query: raise planner.budget (or --anytime SECONDS), or the goal tolerance".into(),
    };
    let _ = write!(text, "\n  likely cause: {cause}");
    text
}
