//! Planner, simulator and execution sections of a scenario, with the defaults of
//! ALGORITHM.md (ours where the paper is silent; docs/SCENARIO.md lists each).

use serde::{Deserialize, Serialize};

/// 5 km/h, the paper's speed between nodes (§IV-D).
pub const PAPER_SPEED: f64 = 5.0 / 3.6;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
pub enum Algorithm {
    /// Particle RRT.
    Prrt,
    /// Conventional RRT: one particle, nominal friction, no clustering, no bias.
    Rrt,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FrictionMode {
    /// Drawn once at the root and inherited (friction is a property of the terrain).
    PerLineage,
    /// Re-drawn at each extension.
    PerExtension,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Selection {
    /// Nearest node only, accepted with probability max(q, q_floor).
    Nearest,
    /// Of the k nearest nodes, test them best quality first.
    KNearest { k: usize },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Mode {
    /// Stop at the first goal node.
    FirstSolution,
    /// Run the whole budget, keep the best P_succ (ties: shorter path).
    Anytime,
}

/// What a goal-biased sample is (ALGORITHM.md §2, step 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
pub enum GoalSampling {
    /// The goal centre, with the goal's heading if it has one: steering aims at the middle
    /// of the region (the rover planners' default).
    Centre,
    /// A random state in the goal region, as OMPL's `GoalSampleableRegion::sampleGoal` gives:
    /// uniform over the tolerance disc, with a uniform heading inside the goal's heading window
    /// (or over the whole turn when the goal has none and targets carry one).
    Region,
}

/// The point robot of the OMPL comparison (`scenarios/bench/six_discs.ron`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KinematicCar {
    /// Integration step, s.
    pub step: f64,
    /// Speed range (uniform), m/s.
    pub speed: (f64, f64),
    /// Curvature range (uniform), 1/m.
    pub curvature: (f64, f64),
    /// Duration range in steps (uniform, inclusive).
    pub steps: (u64, u64),
}

/// What the planner grows its tree with.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum PropagatorKind {
    /// The internal simulator with the scenario's vehicle and terrain (arc steering).
    Simulator,
    /// A kinematic point robot with random controls; obstacles are the keep-out discs and the
    /// bounds the terrain's extent. The vehicle is not used.
    KinematicCar(KinematicCar),
}

/// Stop conditions; whichever is reached first ends planning.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Budget {
    #[serde(default)]
    pub iterations: Option<u64>,
    #[serde(default)]
    pub nodes: Option<u64>,
    #[serde(default)]
    pub seconds: Option<f64>,
}

impl Default for Budget {
    fn default() -> Self {
        Budget {
            iterations: Some(20_000),
            nodes: None,
            seconds: None,
        }
    }
}

fn d_particles() -> usize {
    32
}
fn d_goal_bias() -> f64 {
    0.05
}
fn d_w_yaw() -> f64 {
    0.5
}
fn d_speed() -> f64 {
    PAPER_SPEED
}
fn d_extend() -> f64 {
    1.0
}
fn d_prune() -> f64 {
    1e-3
}
fn d_goal_fraction() -> f64 {
    0.9
}
fn d_q_floor() -> f64 {
    0.1
}
fn d_algorithm() -> Algorithm {
    Algorithm::Prrt
}
fn d_friction_mode() -> FrictionMode {
    FrictionMode::PerLineage
}
fn d_selection() -> Selection {
    Selection::Nearest
}
fn d_mode() -> Mode {
    Mode::FirstSolution
}
fn d_goal_sampling() -> GoalSampling {
    GoalSampling::Centre
}
fn d_propagator() -> PropagatorKind {
    PropagatorKind::Simulator
}
fn d_candidates() -> usize {
    1
}

/// The `planner` section (ALGORITHM.md §2-4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlannerConfig {
    #[serde(default = "d_algorithm")]
    pub algorithm: Algorithm,
    /// Monte Carlo batch size N (forced to 1 for RRT).
    #[serde(default = "d_particles")]
    pub particles: usize,
    #[serde(default = "d_goal_bias")]
    pub goal_bias: f64,
    /// What a goal-biased sample is: the goal centre or a random state in the region.
    #[serde(default = "d_goal_sampling")]
    pub goal_sampling: GoalSampling,
    /// Weight of the heading term in the nearest-node distance, m/rad.
    #[serde(default = "d_w_yaw")]
    pub w_yaw: f64,
    /// Commanded speed, m/s.
    #[serde(default = "d_speed")]
    pub speed: f64,
    /// Arc length of one extension, m.
    #[serde(default = "d_extend")]
    pub extend_length: f64,
    #[serde(default = "d_friction_mode")]
    pub friction_mode: FrictionMode,
    /// Single-linkage distance, m; `None` = 0.5 x vehicle length.
    #[serde(default)]
    pub cluster_eps: Option<f64>,
    /// Smallest cluster kept; `None` = max(2, 5% of N).
    #[serde(default)]
    pub min_cluster: Option<usize>,
    #[serde(default = "d_prune")]
    pub p_prune: f64,
    #[serde(default = "d_goal_fraction")]
    pub goal_fraction: f64,
    #[serde(default = "d_selection")]
    pub selection: Selection,
    #[serde(default = "d_q_floor")]
    pub q_floor: f64,
    /// Weight of the covariance trace in the node cost (0 = probability only).
    #[serde(default)]
    pub lambda: f64,
    #[serde(default = "d_mode")]
    pub mode: Mode,
    #[serde(default)]
    pub budget: Budget,
    #[serde(default = "d_propagator")]
    pub propagator: PropagatorKind,
    /// Sample a uniform heading with every target (OMPL samples full SE(2) states); otherwise
    /// targets carry a heading only when the goal has one.
    #[serde(default)]
    pub sample_heading: bool,
    /// Re-estimate the chosen plan's P_succ on this many fresh particles replayed open loop
    /// (docs/PLANNER.md, "Evaluation"); `None` keeps the tree's own estimate.
    #[serde(default)]
    pub evaluate: Option<usize>,
    /// With `evaluate`, choose the plan among this many of the most probable routes to the goal
    /// by their evaluation (docs/PLANNER.md, "Evaluation"); 1 takes the tree's best.
    #[serde(default = "d_candidates")]
    pub candidates: usize,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        ron::from_str("()").expect("every planner field has a default")
    }
}

fn d_step() -> f64 {
    0.005
}
fn d_stuck_window() -> f64 {
    1.0
}
fn d_stuck_fraction() -> f64 {
    0.1
}

/// The `simulator` section (internal simulator).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulatorConfig {
    /// Fixed step, s.
    #[serde(default = "d_step")]
    pub step: f64,
    /// A body is stuck when over this many seconds it covers less than `stuck_fraction` of the
    /// distance its command asks for.
    #[serde(default = "d_stuck_window")]
    pub stuck_window: f64,
    #[serde(default = "d_stuck_fraction")]
    pub stuck_fraction: f64,
}

impl Default for SimulatorConfig {
    fn default() -> Self {
        ron::from_str("()").expect("every simulator field has a default")
    }
}

/// What a plan is executed on (the same names in RON and on the command line).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
pub enum PlantKind {
    /// The internal simulator (the planner's own model).
    Internal,
    /// The rapier3d multibody rover on a heightfield (a different, higher-fidelity engine).
    Physics,
}

/// How a plan is executed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
pub enum ExecMode {
    /// Replay the plan's actions, no feedback.
    OpenLoop,
    /// Track the plan's mean path with pure pursuit (Coulter) at the control rate.
    PurePursuit,
}

fn d_plant() -> PlantKind {
    PlantKind::Internal
}
fn d_exec_mode() -> ExecMode {
    ExecMode::OpenLoop
}
fn d_rate() -> f64 {
    20.0
}

/// The `execution` section (ALGORITHM.md §6).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExecutionConfig {
    #[serde(default = "d_plant")]
    pub plant: PlantKind,
    #[serde(default = "d_exec_mode")]
    pub mode: ExecMode,
    /// Control rate, Hz.
    #[serde(default = "d_rate")]
    pub control_rate_hz: f64,
    /// Pure-pursuit lookahead, m; `None` = 1.5 x vehicle length.
    #[serde(default)]
    pub lookahead: Option<f64>,
    /// True friction for execution; `None` = the nominal value.
    #[serde(default)]
    pub friction: Option<f64>,
}

impl Default for ExecutionConfig {
    fn default() -> Self {
        ron::from_str("()").expect("every execution field has a default")
    }
}
