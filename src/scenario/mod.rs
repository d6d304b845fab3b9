//! The scenario language users script in: terrain, friction belief, obstacles, vehicle, start,
//! goal and the planner / simulator / execution sections. `docs/SCENARIO.md` is its reference.

mod config;
mod load;
mod validate;

pub use config::*;
pub use load::{Loaded, digest, load_scenario, load_vehicle, parse_ron, ron_options};
pub use validate::{
    MAX_CANDIDATES, MAX_FRICTION, candidates_problem, check_placement,
    validate_generated as validate_generated_terrain, validate_scenario, validate_uncertainty,
};

use crate::geom::Shape;
use crate::prior::Prior;
use crate::terrain::{FrictionPatch, GeneratedTerrain, Layer, Rock};
use crate::vehicle::VehicleSpec;
use serde::{Deserialize, Serialize};

/// Where the heightmap comes from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum TerrainSource {
    /// Made by the generators (see [`GeneratedTerrain`] for the fields).
    Generated {
        size: (f64, f64),
        resolution: f64,
        #[serde(default)]
        origin: (f64, f64),
        #[serde(default)]
        seed: Option<u64>,
        #[serde(default)]
        layers: Vec<Layer>,
    },
    /// A heightmap file (`.asc`, `.png`, `.tif`), relative to the scenario file.
    File {
        path: String,
        /// Metres per pixel: required for PNG, used by GeoTIFF without georeference tags
        /// (ASC carries its own).
        #[serde(default)]
        resolution: Option<f64>,
        /// World position of the south-west sample (PNG, untagged GeoTIFF); default (0, 0).
        #[serde(default)]
        origin: Option<(f64, f64)>,
        /// Heights that black and white map to (PNG only), m.
        #[serde(default)]
        height_range: Option<(f64, f64)>,
    },
}

impl TerrainSource {
    /// The generator parameters, for a generated terrain.
    pub fn generated(&self) -> Option<GeneratedTerrain> {
        match self {
            TerrainSource::Generated {
                size,
                resolution,
                origin,
                seed,
                layers,
            } => Some(GeneratedTerrain {
                size: *size,
                resolution: *resolution,
                origin: *origin,
                seed: *seed,
                layers: layers.clone(),
            }),
            TerrainSource::File { .. } => None,
        }
    }
}

/// What the planner believes about friction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Friction {
    /// The "typical" value RRT plans with and execution uses by default.
    pub nominal: f64,
    pub prior: Prior,
    /// Regions whose friction is scaled.
    #[serde(default)]
    pub patches: Vec<FrictionPatch>,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacles {
    /// Rocks stamped into the terrain; the vehicle body must not hit them.
    #[serde(default)]
    pub rocks: Vec<Rock>,
    /// Regions the vehicle must never enter.
    #[serde(default)]
    pub keep_out: Vec<Shape>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum VehicleSource {
    /// A vehicle RON file, relative to the scenario file.
    File(String),
    Inline(Box<VehicleSpec>),
}

/// A planar pose: position (m) and heading (rad, counter-clockwise from +x).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pose2 {
    pub x: f64,
    pub y: f64,
    #[serde(default)]
    pub yaw: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Goal {
    pub x: f64,
    pub y: f64,
    /// Radius around (x, y) that counts as arrived, m.
    pub tolerance: f64,
    /// Required final heading, rad; `None` = any.
    #[serde(default)]
    pub heading: Option<f64>,
    /// Allowed heading error when `heading` is set, rad.
    #[serde(default)]
    pub heading_tolerance: Option<f64>,
}

/// One uncertain model term and the prior each particle draws it from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Uncertain {
    pub term: Term,
    pub prior: Prior,
}

/// A vehicle response term a particle may draw (the fields of [`crate::vehicle::Response`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Term {
    FrictionScale,
    SlipStiffness,
    RollingResistance,
    SpeedGain,
    CurvatureGain,
    LateralHold,
}

impl Term {
    /// The values `check` accepts for the vehicle field (`vehicle::RESPONSE_RANGES`).
    pub fn range(self) -> (f64, f64) {
        let r = crate::vehicle::RESPONSE_RANGES[self as usize];
        (r.2, r.3)
    }

    pub fn get(self, response: &crate::vehicle::Response) -> f64 {
        crate::vehicle::RESPONSE_RANGES[self as usize].1(response)
    }

    /// `response` with this term set to `x`.
    pub fn set(self, response: &mut crate::vehicle::Response, x: f64) {
        let slot = match self {
            Term::FrictionScale => &mut response.friction_scale,
            Term::SlipStiffness => &mut response.slip_stiffness,
            Term::RollingResistance => &mut response.rolling_resistance,
            Term::SpeedGain => &mut response.speed_gain,
            Term::CurvatureGain => &mut response.curvature_gain,
            Term::LateralHold => &mut response.lateral_hold,
        };
        *slot = x;
    }
}

/// A scenario file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    #[serde(default)]
    pub seed: u64,
    pub terrain: TerrainSource,
    pub friction: Friction,
    /// Model terms besides friction that each particle draws (fitted spreads, docs/FITTING.md).
    #[serde(default)]
    pub uncertainty: Vec<Uncertain>,
    #[serde(default)]
    pub obstacles: Obstacles,
    pub vehicle: VehicleSource,
    pub start: Pose2,
    pub goal: Goal,
    #[serde(default)]
    pub planner: PlannerConfig,
    #[serde(default)]
    pub simulator: SimulatorConfig,
    #[serde(default)]
    pub execution: ExecutionConfig,
}
