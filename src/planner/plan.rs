//! A plan on disk: what execution needs (actions, mean path) and what it is worth (node
//! probabilities, P_succ, statistics). Written as RON; deterministic for a scenario and seed
//! (timings are kept out unless asked for).

use super::components::{Stats, Stop};
use super::steer::Action;
use crate::diag::{Checker, Diagnostics};
use crate::geom::Pose2;
use crate::scenario::{Algorithm, parse_ron};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Largest |speed| a plan may command, m/s.
pub const MAX_SPEED: f64 = 100.0;
/// Largest |curvature| a plan may command, 1/m.
pub const MAX_CURVATURE: f64 = 100.0;
/// Longest a plan's actions may last, s (a day).
pub const MAX_PLAN_SECONDS: f64 = 86_400.0;

/// A pose the planner wrote: coordinates in the common range, the heading unwrapped (a long
/// path may turn many times) but bounded.
fn pose_in_range(c: &mut Checker, field: &str, p: Pose2) {
    c.finite(&format!("{field}.x"), p.x);
    c.finite(&format!("{field}.y"), p.y);
    c.in_range(&format!("{field}.yaw"), p.yaw, -MAX_HEADING, MAX_HEADING);
}

/// Largest unwrapped heading in a plan, rad (about 160 turns).
pub const MAX_HEADING: f64 = 1000.0;

/// A node along the plan.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanNode {
    pub mean: Pose2,
    pub p_reach: f64,
    pub goal_fraction: f64,
}

/// Wall-clock figures (vary run to run).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Timing {
    pub build_seconds: f64,
    /// (stage, seconds) in schedule order.
    pub stages: Vec<(String, f64)>,
    /// 1: stages timed on every iteration; n: on one in n, scaled and capped at the build time.
    #[serde(default = "every_iteration")]
    pub stage_stride: u64,
}

fn every_iteration() -> u64 {
    1
}

/// The goal region a plan was made for; stored as the tuple `(x, y, tolerance)`, as plan
/// files did before the type existed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "(f64, f64, f64)", into = "(f64, f64, f64)")]
pub struct PlanGoal {
    pub x: f64,
    pub y: f64,
    /// Radius of the goal disc, m.
    pub tolerance: f64,
}

impl From<(f64, f64, f64)> for PlanGoal {
    fn from((x, y, tolerance): (f64, f64, f64)) -> PlanGoal {
        PlanGoal { x, y, tolerance }
    }
}

impl From<PlanGoal> for (f64, f64, f64) {
    fn from(g: PlanGoal) -> (f64, f64, f64) {
        (g.x, g.y, g.tolerance)
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "Plan")]
pub struct Plan {
    pub scenario: String,
    /// The scenario file the plan was made from: relative to the plan file's folder once
    /// written by `prrt plan --out`, as it was given when loaded before (empty when unknown).
    #[serde(default)]
    pub source: String,
    /// Digest of the scenario (and vehicle) files the plan was made from (empty in plans made
    /// before it was recorded); execution refuses another scenario unless told to.
    #[serde(default)]
    pub scenario_digest: String,
    pub algorithm: Algorithm,
    pub seed: u64,
    pub particles: usize,
    pub stop: Stop,
    /// Probability of reaching the goal along this plan (pRRT's estimate).
    pub p_succ: f64,
    /// Length of the mean path, m.
    pub path_length: f64,
    /// Seconds per action step.
    pub step_seconds: f64,
    pub start: Pose2,
    pub goal: PlanGoal,
    /// From the root to the goal node, for open-loop replay.
    pub actions: Vec<Action>,
    /// Root first, goal node last.
    pub nodes: Vec<PlanNode>,
    /// Densified mean path from the start, for pure pursuit.
    pub mean_path: Vec<Pose2>,
    pub stats: Stats,
    #[serde(default)]
    pub timing: Option<Timing>,
    /// The independent evaluation `p_succ` comes from, when the planner made one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub evaluation: Option<PlanEvaluation>,
}

/// A plan's P_succ measured on fresh particles replayed open loop (`planner::evaluate`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanEvaluation {
    /// Fresh particles replayed.
    pub particles: usize,
    /// Of them, those that ended inside the goal without failing.
    pub successes: usize,
    /// The tree's own estimate, which the evaluation replaced.
    pub tree_p_succ: f64,
    /// How many of the tree's most probable routes to the goal were compared by evaluation to
    /// choose the plan (`planner.candidates`, `Planner::routes`); 1 when the tree's best was
    /// taken as it is.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub candidates: usize,
    /// The chosen plan's place in the tree's order (1 = the tree's best).
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub tree_rank: usize,
}

fn one() -> usize {
    1
}

fn is_one(n: &usize) -> bool {
    *n == 1
}

impl PlanEvaluation {
    pub fn p_succ(&self) -> f64 {
        self.successes as f64 / self.particles.max(1) as f64
    }
}

impl Plan {
    pub fn to_ron(&self) -> String {
        let cfg = ron::ser::PrettyConfig::new().depth_limit(2).struct_names(true);
        ron::ser::to_string_pretty(self, cfg).expect("a plan always serialises")
    }

    /// Read a plan file back and check every number in it (file, line:column, field).
    pub fn load(path: &Path) -> Result<Plan, Diagnostics> {
        let (plan, _, fields) = parse_ron::<Plan>(path)?;
        let mut c = Checker::new(path, &fields);
        plan.check(&mut c);
        c.finish().into_result(plan)
    }

    /// The plan's valid ranges: what an executor can replay without a NaN, a zero step or an
    /// unbounded run reaching the plant.
    pub fn check(&self, c: &mut Checker) {
        c.in_range("p_succ", self.p_succ, 0.0, 1.0);
        if let Some(e) = &self.evaluation {
            if e.particles == 0 || e.successes > e.particles {
                c.error(
                    "evaluation.successes",
                    format!(
                        "expected 0..={} successes of {} particles (and at least one particle), got {}",
                        e.particles, e.particles, e.successes
                    ),
                );
            }
            c.in_range("evaluation.tree_p_succ", e.tree_p_succ, 0.0, 1.0);
        }
        c.non_negative("path_length", self.path_length);
        c.in_range("step_seconds", self.step_seconds, 1e-6, 1.0);
        if self.step_seconds.is_nan() || self.step_seconds <= 0.0 {
            // Reported above; a zero step makes every duration below meaningless.
            return;
        }
        pose_in_range(c, "start", self.start);
        c.finite("goal.x", self.goal.x);
        c.finite("goal.y", self.goal.y);
        c.positive("goal", self.goal.tolerance);
        for (i, a) in self.actions.iter().enumerate() {
            c.in_range(&format!("actions[{i}].v"), a.v, -MAX_SPEED, MAX_SPEED);
            c.in_range(
                &format!("actions[{i}].curvature"),
                a.curvature,
                -MAX_CURVATURE,
                MAX_CURVATURE,
            );
        }
        let steps: u64 = self.actions.iter().map(|a| a.steps).fold(0, u64::saturating_add);
        if steps as f64 * self.step_seconds > MAX_PLAN_SECONDS {
            c.error(
                "actions",
                format!(
                    "the actions last {:.0} s; a plan may last at most {MAX_PLAN_SECONDS} s",
                    steps as f64 * self.step_seconds
                ),
            );
        }
        if self.nodes.is_empty() {
            c.error("nodes", "expected the root node at least");
        }
        for (i, n) in self.nodes.iter().enumerate() {
            pose_in_range(c, &format!("nodes[{i}].mean"), n.mean);
            c.in_range(&format!("nodes[{i}].p_reach"), n.p_reach, 0.0, 1.0);
            c.in_range(&format!("nodes[{i}].goal_fraction"), n.goal_fraction, 0.0, 1.0);
        }
        if self.mean_path.is_empty() {
            c.error(
                "mean_path",
                "expected the path from the start (pure pursuit follows it)",
            );
        }
        for (i, p) in self.mean_path.iter().enumerate() {
            pose_in_range(c, &format!("mean_path[{i}]"), *p);
        }
    }

    /// Where the plan ends: the goal node's mean.
    pub fn end(&self) -> Pose2 {
        self.nodes.last().map_or(self.start, |n| n.mean)
    }

    /// Total planned duration, s.
    pub fn duration(&self) -> f64 {
        self.actions.iter().map(|a| a.steps as f64).sum::<f64>() * self.step_seconds
    }
}
