//! A plan in the formats other tools read (`prrt plan --export`): CSV for spreadsheets and
//! plotting scripts, JSON for everything else. The RON plan file stays the one prrt executes;
//! these are views of it, one row (or object) per plan node: its mean pose, the action that
//! led to it and its P_reach, as an OMPL user reads a `PathControl` (states, controls,
//! durations).

use super::plan::Plan;
use std::fmt::Write;
use std::path::Path;

/// The export formats, chosen by the file's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Csv,
    Json,
}

impl Format {
    /// `path.csv` or `path.json` (any case); anything else is not an export format.
    pub fn of(path: &Path) -> Option<Format> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "csv" => Some(Format::Csv),
            "json" => Some(Format::Json),
            _ => None,
        }
    }
}

/// The CSV header; documented in docs/PLANNER.md.
pub const CSV_HEADER: &str = "node,x,y,yaw,p_reach,goal_fraction,v,curvature,steps,seconds,t";

/// One row per node, root first. The root's action columns are empty (nothing led to it);
/// `t` is the planned time at which the node is reached.
pub fn to_csv(plan: &Plan) -> String {
    let mut s = format!("{CSV_HEADER}\n");
    let mut t = 0.0;
    for (i, n) in plan.nodes.iter().enumerate() {
        let _ = write!(
            s,
            "{i},{},{},{},{},{}",
            n.mean.x, n.mean.y, n.mean.yaw, n.p_reach, n.goal_fraction
        );
        match i.checked_sub(1).and_then(|k| plan.actions.get(k)) {
            Some(a) => {
                let secs = a.steps as f64 * plan.step_seconds;
                t += secs;
                let _ = writeln!(s, ",{},{},{},{secs},{t}", a.v, a.curvature, a.steps);
            }
            None => {
                let _ = writeln!(s, ",,,,,{t}");
            }
        }
    }
    s
}

#[derive(serde::Serialize)]
struct JsonNode {
    x: f64,
    y: f64,
    yaw: f64,
    p_reach: f64,
    goal_fraction: f64,
    /// The action from the previous node; `null` at the root.
    action: Option<JsonAction>,
    t: f64,
}

#[derive(serde::Serialize)]
struct JsonAction {
    v: f64,
    curvature: f64,
    steps: u64,
    seconds: f64,
}

#[derive(serde::Serialize)]
struct JsonPlan<'a> {
    scenario: &'a str,
    algorithm: String,
    seed: u64,
    particles: usize,
    p_succ: f64,
    path_length: f64,
    duration: f64,
    step_seconds: f64,
    start: [f64; 3],
    goal: [f64; 3],
    nodes: Vec<JsonNode>,
    /// The densified mean path pure pursuit tracks, as `[x, y, yaw]`.
    mean_path: Vec<[f64; 3]>,
}

/// The plan as one JSON object: the query, the figures, the nodes and the mean path.
pub fn to_json(plan: &Plan) -> String {
    let mut t = 0.0;
    let nodes = plan
        .nodes
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let action = i.checked_sub(1).and_then(|k| plan.actions.get(k)).map(|a| {
                let seconds = a.steps as f64 * plan.step_seconds;
                t += seconds;
                JsonAction {
                    v: a.v,
                    curvature: a.curvature,
                    steps: a.steps,
                    seconds,
                }
            });
            JsonNode {
                x: n.mean.x,
                y: n.mean.y,
                yaw: n.mean.yaw,
                p_reach: n.p_reach,
                goal_fraction: n.goal_fraction,
                action,
                t,
            }
        })
        .collect();
    let doc = JsonPlan {
        scenario: &plan.scenario,
        algorithm: format!("{:?}", plan.algorithm),
        seed: plan.seed,
        particles: plan.particles,
        p_succ: plan.p_succ,
        path_length: plan.path_length,
        duration: plan.duration(),
        step_seconds: plan.step_seconds,
        start: [plan.start.x, plan.start.y, plan.start.yaw],
        goal: [plan.goal.x, plan.goal.y, plan.goal.tolerance],
        nodes,
        mean_path: plan.mean_path.iter().map(|p| [p.x, p.y, p.yaw]).collect(),
    };
    let mut s = serde_json::to_string_pretty(&doc).expect("a plan's numbers are finite");
    s.push('\n');
    s
}

/// The plan in the format `path`'s extension names.
pub fn export(plan: &Plan, format: Format) -> String {
    match format {
        Format::Csv => to_csv(plan),
        Format::Json => to_json(plan),
    }
}
