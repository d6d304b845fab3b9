//! The planning query as OMPL users give it on the command line: `--start x,y,yaw`,
//! `--goal x,y[,tolerance]`, `--goal-bias P`, `--anytime SECONDS`. Each overrides the
//! scenario's field of the same meaning and is checked by the scenario's own rules (on the
//! map, clear of obstacles, in range), reported against the flag.

use crate::diag::{Checker, Diagnostics, FieldMap};
use crate::scenario::Pose2;
use crate::scenario::{GoalSampling, Loaded, Mode, check_placement, validate_scenario};
use std::path::Path;

/// `x,y,yaw` (metres, metres, radians).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StartArg(pub Pose2);

/// `x,y` or `x,y,tolerance` (metres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GoalArg {
    pub x: f64,
    pub y: f64,
    pub tolerance: Option<f64>,
}

fn numbers(s: &str, counts: &[usize], shape: &str) -> Result<Vec<f64>, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if !counts.contains(&parts.len()) {
        return Err(format!("expected {shape}, got {} numbers", parts.len()));
    }
    parts
        .iter()
        .map(|p| {
            p.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("expected {shape}: {p:?} is not a finite number"))
        })
        .collect()
}

impl std::str::FromStr for StartArg {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let v = numbers(s, &[3], "x,y,yaw (m, m, rad)")?;
        Ok(StartArg(Pose2 {
            x: v[0],
            y: v[1],
            yaw: v[2],
        }))
    }
}

impl std::str::FromStr for GoalArg {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let v = numbers(s, &[2, 3], "x,y or x,y,tolerance (m)")?;
        Ok(GoalArg {
            x: v[0],
            y: v[1],
            tolerance: v.get(2).copied(),
        })
    }
}

/// The query flags of `plan` (and of the commands that plan).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct QueryArgs {
    /// Start pose x,y,yaw (m, m, rad) instead of the scenario's `start`.
    #[arg(long, value_name = "X,Y,YAW", allow_hyphen_values = true)]
    pub start: Option<StartArg>,
    /// Goal x,y[,tolerance] (m) instead of the scenario's `goal` (the tolerance stays the
    /// scenario's when not given; a goal heading, if any, is dropped).
    #[arg(long, value_name = "X,Y[,TOL]", allow_hyphen_values = true)]
    pub goal: Option<GoalArg>,
    /// Probability of sampling the goal instead of a random target, in [0, 1] (OMPL's
    /// goal_bias; default: the scenario's `planner.goal_bias`).
    #[arg(long, value_name = "P", allow_hyphen_values = true)]
    pub goal_bias: Option<f64>,
    /// What a goal-biased sample is: the goal centre, or a random state in the goal region
    /// (OMPL's sampleGoal); default: the scenario's `planner.goal_sampling`.
    #[arg(long, value_enum, value_name = "MODE")]
    pub goal_sampling: Option<GoalSampling>,
    /// Anytime planning: grow the tree for this many seconds and keep the best plan found
    /// (most probable, then shortest); replaces the scenario's budget and mode, and makes the
    /// plan depend on machine speed.
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    pub anytime: Option<f64>,
}

/// Which flag reports a problem with a scenario field.
fn flag_of(field: &str) -> &'static str {
    if field.starts_with("start") {
        "--start"
    } else if field.starts_with("goal") {
        "--goal"
    } else if field.starts_with("planner.goal_bias") {
        "--goal-bias"
    } else {
        "--anytime"
    }
}

impl QueryArgs {
    pub fn is_empty(&self) -> bool {
        self.start.is_none()
            && self.goal.is_none()
            && self.goal_bias.is_none()
            && self.goal_sampling.is_none()
            && self.anytime.is_none()
    }

    /// The scenario with the query's fields replaced, checked as a scenario file is.
    pub fn apply(&self, loaded: &Loaded) -> super::CliResult<Loaded> {
        let mut l = loaded.clone();
        if self.is_empty() {
            return Ok(l);
        }
        let sc = &mut l.scenario;
        if let Some(StartArg(p)) = self.start {
            sc.start = p;
        }
        if let Some(g) = self.goal {
            sc.goal.x = g.x;
            sc.goal.y = g.y;
            if let Some(t) = g.tolerance {
                sc.goal.tolerance = t;
            }
            sc.goal.heading = None;
            sc.goal.heading_tolerance = None;
        }
        if let Some(b) = self.goal_bias {
            sc.planner.goal_bias = b;
        }
        if let Some(g) = self.goal_sampling {
            sc.planner.goal_sampling = g;
        }
        if let Some(s) = self.anytime {
            super::flag_in("--anytime", s, 1e-3, crate::planner::MAX_PLAN_SECONDS, "seconds")?;
            sc.planner.mode = Mode::Anytime;
            sc.planner.budget.seconds = Some(s);
            sc.planner.budget.iterations = None;
        }
        let fields = FieldMap::default();
        let mut c = Checker::new(Path::new("<command line>"), &fields);
        validate_scenario(sc, &mut c);
        check_placement(sc, &l.vehicle, &l.terrain, &mut c);
        let mut ours = Diagnostics::default();
        for mut d in c.finish().0 {
            let Some(field) = d.field.as_deref() else { continue };
            let touched = (field.starts_with("start") && self.start.is_some())
                || (field.starts_with("goal") && self.goal.is_some())
                || (field.starts_with("planner.goal_bias") && self.goal_bias.is_some())
                || (field.starts_with("planner.budget") && self.anytime.is_some());
            if touched {
                // The scenario field the flag set, for the part of a flag the rule is about.
                d.message = format!("{field}: {}", d.message);
                d.field = Some(flag_of(field).to_owned());
                ours.push(d);
            }
        }
        if ours.is_empty() {
            Ok(l)
        } else {
            Err(super::CliError::BadInput(ours))
        }
    }
}
