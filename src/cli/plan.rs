//! `prrt plan`: grow a pRRT (or RRT) tree on a scenario and write the plan.

use crate::planner::{self, Overrides, Stop};
use crate::terrain::io::write_atomic;
use std::fmt::Write;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario RON file (default: the embedded default scenario).
    pub scenario: Option<PathBuf>,
    /// Planner: prrt or rrt (default: the scenario's).
    #[arg(long = "planner", value_enum)]
    pub algorithm: Option<super::AlgorithmArg>,
    /// Seed (default: the scenario's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Monte Carlo batch size N (pRRT).
    #[arg(long)]
    pub particles: Option<usize>,
    /// Write the plan (RON) here.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (default: all cores); the plan does not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Add wall-clock timings to the plan file (which then differs run to run).
    #[arg(long)]
    pub timing: bool,
    /// Add a time budget, s (the plan then depends on machine speed).
    #[arg(long)]
    pub seconds: Option<f64>,
    #[command(flatten)]
    pub record: crate::record::RecordArgs,
}

pub fn run(a: Args) -> i32 {
    let (path, loaded) = match super::load_or_report(a.scenario) {
        Ok(x) => x,
        Err(code) => return code,
    };
    let bad = super::bad_arg;
    if let Some(n) = a.particles
        && !(1..=1_000_000).contains(&n)
    {
        return bad(
            "--particles",
            format!("expected 1..=1000000 particles (as the scenario field), got {n}"),
        );
    }
    if let Some(s) = a.seconds
        && !(s.is_finite() && s > 0.0)
    {
        return bad("--seconds", format!("expected a time budget > 0 s, got {s}"));
    }
    let pool = match super::worker_pool(a.threads) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let o = Overrides {
        algorithm: a.algorithm.map(Into::into),
        seed: a.seed,
        particles: a.particles,
        disable_goal: false,
        budget_seconds: a.seconds,
    };
    let rec = match super::open_recording(&a.record, &loaded.scenario.name, &loaded.terrain) {
        Ok(r) => r,
        Err(code) => return code,
    };
    let out = pool.install(|| planner::plan_recorded(&loaded, &o, rec.as_ref()));
    if let (Some(r), Some(p)) = (&rec, &out.plan)
        && let Err(e) = crate::record::log_plan(r, p, &loaded.terrain)
    {
        return bad("--rerun", e);
    }
    if let Err(code) = super::close_recording(rec) {
        return code;
    }
    print!("{}", summary(&path, &out));
    let Some(mut plan) = out.plan else {
        let s = &out.stats;
        eprintln!(
            "no solution: the {} ran out after {} iterations and {} nodes; the closest node came within {:.3} m of the goal (P_reach {:.3})",
            out.stop.label(),
            s.iterations,
            s.nodes,
            s.closest_distance,
            s.closest_p_reach
        );
        return 1;
    };
    if a.timing {
        plan.timing = Some(out.timing.clone());
    }
    plan.source = path.display().to_string();
    if let Some(file) = &a.out {
        if let Err(e) = write_atomic(file, plan.to_ron().as_bytes()) {
            return bad("--out", format!("cannot write {}: {e}", file.display()));
        }
        println!("plan written to {}", file.display());
    }
    0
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
            let e = p.end();
            let _ = writeln!(
                s,
                "  planned end ({:.4}, {:.4}), goal ({}, {}) +- {}",
                e.0, e.1, p.goal.0, p.goal.1, p.goal.2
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
    let _ = writeln!(s, "  time per stage (s): {}", stages.join(", "));
    if out.stop != Stop::Solved && out.plan.is_some() {
        let _ = writeln!(
            s,
            "  (anytime: best goal node kept when the {} ran out)",
            out.stop.label()
        );
    }
    s
}
