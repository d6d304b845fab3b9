//! A plan on disk: what execution needs (actions, mean path) and what it is worth (node
//! probabilities, P_succ, statistics). Written as RON; deterministic for a scenario and seed
//! (timings are kept out unless asked for).

use super::components::{Stats, Stop};
use super::steer::Action;
use crate::diag::Diagnostics;
use crate::geom::Pose2;
use crate::scenario::{Algorithm, parse_ron};
use serde::{Deserialize, Serialize};
use std::path::Path;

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
    /// The scenario file the plan was made from, as it was given when loaded (empty when
    /// unknown).
    #[serde(default)]
    pub source: String,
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
}

impl Plan {
    pub fn to_ron(&self) -> String {
        let cfg = ron::ser::PrettyConfig::new().depth_limit(2).struct_names(true);
        ron::ser::to_string_pretty(self, cfg).expect("a plan always serialises")
    }

    /// Read a plan file back.
    pub fn load(path: &Path) -> Result<Plan, Diagnostics> {
        parse_ron::<Plan>(path).map(|(p, _, _)| p)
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
