//! Synthetic terrains: layers added on a flat grid, each deterministic from (seed, layer index).

mod craters;
mod noise;
mod rocks;

pub use rocks::{Rock, golombek_rapp_cumulative_area, rock_field, stamp_rocks};

use super::Heightmap;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

fn default_octaves() -> u32 {
    4
}
fn default_persistence() -> f64 {
    0.5
}
fn default_depth_ratio() -> f64 {
    0.2
}
fn default_rim_ratio() -> f64 {
    0.04
}
fn default_height_ratio() -> f64 {
    0.5
}

/// One additive ingredient of a generated terrain.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Layer {
    /// A plane rising by `angle_deg` towards `direction_deg` (0 = +x, 90 = +y).
    Incline {
        angle_deg: f64,
        #[serde(default)]
        direction_deg: f64,
    },
    /// Fractal value noise: `amplitude` (m, peak) at base `wavelength` (m); each further
    /// octave halves the wavelength and multiplies the amplitude by `persistence`.
    Hills {
        amplitude: f64,
        wavelength: f64,
        #[serde(default = "default_octaves")]
        octaves: u32,
        #[serde(default = "default_persistence")]
        persistence: f64,
    },
    /// Bowl craters with raised rims; radii from a power-law size-frequency distribution
    /// (cumulative N(>r) ~ r^-2) between `min_radius` and `max_radius` (m); `density` is craters
    /// per 100 m^2; depth = `depth_ratio` x diameter, rim = `rim_ratio` x diameter.
    Craters {
        density: f64,
        min_radius: f64,
        max_radius: f64,
        #[serde(default = "default_depth_ratio")]
        depth_ratio: f64,
        #[serde(default = "default_rim_ratio")]
        rim_ratio: f64,
    },
    /// Rocks with diameters from the Golombek & Rapp (1997) Mars rock-abundance model: the area
    /// fraction covered by rocks wider than D is `coverage * exp(-q D)`, q = 1.79 + 0.152 /
    /// coverage. Rocks between `min_diameter` and `max_diameter` (m) are placed uniformly, as
    /// half-ellipsoids `height_ratio` x diameter tall.
    RockField {
        coverage: f64,
        min_diameter: f64,
        max_diameter: f64,
        #[serde(default = "default_height_ratio")]
        height_ratio: f64,
    },
    /// The `very_rough` preset: rolling hills, fine roughness, craters and a dense rock field.
    VeryRough,
    /// One Gaussian mound (or pit, with a negative height) at (x, y): height * exp(-r^2 / 2 radius^2).
    Mound { x: f64, y: f64, height: f64, radius: f64 },
}

impl Layer {
    /// The layers the `very_rough` preset stands for.
    pub fn very_rough() -> Vec<Layer> {
        vec![
            Layer::Hills {
                amplitude: 0.25,
                wavelength: 6.0,
                octaves: 4,
                persistence: 0.5,
            },
            Layer::Hills {
                amplitude: 0.02,
                wavelength: 0.5,
                octaves: 2,
                persistence: 0.5,
            },
            Layer::Craters {
                density: 0.8,
                min_radius: 0.4,
                max_radius: 1.5,
                depth_ratio: 0.15,
                rim_ratio: 0.04,
            },
            Layer::RockField {
                coverage: 0.07,
                min_diameter: 0.1,
                max_diameter: 0.45,
                height_ratio: 0.5,
            },
        ]
    }

    pub fn kind(&self) -> &'static str {
        match self {
            Layer::Incline { .. } => "Incline",
            Layer::Hills { .. } => "Hills",
            Layer::Craters { .. } => "Craters",
            Layer::RockField { .. } => "RockField",
            Layer::VeryRough => "VeryRough",
            Layer::Mound { .. } => "Mound",
        }
    }
}

/// A terrain made by the generators.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeneratedTerrain {
    /// Extent (x, y), m.
    pub size: (f64, f64),
    /// Sample spacing, m.
    pub resolution: f64,
    /// World position of the south-west corner, m.
    #[serde(default)]
    pub origin: (f64, f64),
    /// Generator seed; `None` = the scenario seed.
    #[serde(default)]
    pub seed: Option<u64>,
    /// Added in order on a flat plane at height 0; none = flat.
    #[serde(default)]
    pub layers: Vec<Layer>,
}

/// Upper bound on heightmap samples, generated or read, so a typo in `size` or a forged file
/// header cannot exhaust memory: 2^26 (8192 x 8192, 256 MB of f32 heights, about 1 GB with
/// the physics plant's copy and the decoders' buffers).
pub const MAX_SAMPLES: usize = 1 << 26;

/// Number of samples along an extent.
pub fn samples(extent: f64, resolution: f64) -> usize {
    (extent / resolution).round() as usize + 1
}

/// Build the heightmap of `spec` (already validated) with `seed` when the spec names none.
pub fn generate(spec: &GeneratedTerrain, seed: u64) -> Heightmap {
    generate_observed(spec, seed, |_, _| {})
}

/// [`generate`], calling `layer_done(k, layers)` after each layer (a large grid takes
/// seconds per layer: progress for the user).
pub fn generate_observed(spec: &GeneratedTerrain, seed: u64, mut layer_done: impl FnMut(usize, usize)) -> Heightmap {
    let (nx, ny) = (
        samples(spec.size.0, spec.resolution),
        samples(spec.size.1, spec.resolution),
    );
    let mut map = Heightmap::flat(nx.max(2), ny.max(2), spec.origin, spec.resolution);
    let seed = spec.seed.unwrap_or(seed);
    let mut layers = Vec::new();
    for l in &spec.layers {
        match l {
            Layer::VeryRough => layers.extend(Layer::very_rough()),
            other => layers.push(other.clone()),
        }
    }
    for (k, layer) in layers.iter().enumerate() {
        let layer_seed = crate::rng::derive(seed, &[crate::rng::purpose::TERRAIN, k as u64]);
        apply(&mut map, layer, layer_seed);
        layer_done(k + 1, layers.len());
    }
    map
}

fn apply(map: &mut Heightmap, layer: &Layer, seed: u64) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    match *layer {
        Layer::Incline {
            angle_deg,
            direction_deg,
        } => {
            let t = angle_deg.to_radians().tan();
            let (c, s) = (direction_deg.to_radians().cos(), direction_deg.to_radians().sin());
            add_field(map, |x, y| t * (x * c + y * s));
        }
        Layer::Hills {
            amplitude,
            wavelength,
            octaves,
            persistence,
        } => {
            let n = noise::Fractal {
                seed,
                wavelength,
                octaves,
                persistence,
            };
            add_field(map, |x, y| amplitude * n.sample(x, y));
        }
        Layer::Craters {
            density,
            min_radius,
            max_radius,
            depth_ratio,
            rim_ratio,
        } => {
            craters::add_craters(map, &mut rng, density, (min_radius, max_radius), depth_ratio, rim_ratio);
        }
        Layer::RockField {
            coverage,
            min_diameter,
            max_diameter,
            height_ratio,
        } => {
            let rocks = rock_field(
                map.bounds(),
                &mut rng,
                coverage,
                (min_diameter, max_diameter),
                height_ratio,
            );
            stamp_rocks(map, &rocks);
        }
        Layer::Mound { x, y, height, radius } => {
            add_field(map, |px, py| {
                height * (-((px - x).powi(2) + (py - y).powi(2)) / (2.0 * radius * radius)).exp()
            });
        }
        Layer::VeryRough => unreachable!("presets are expanded before apply"),
    }
}

fn add_field(map: &mut Heightmap, f: impl Fn(f64, f64) -> f64) {
    for j in 0..map.ny {
        for i in 0..map.nx {
            let (x, y) = map.position(i, j);
            let h = map.at(i, j) + f(x, y);
            map.set(i, j, h);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(layers: Vec<Layer>) -> GeneratedTerrain {
        GeneratedTerrain {
            size: (10.0, 8.0),
            resolution: 0.1,
            origin: (-5.0, -4.0),
            seed: None,
            layers,
        }
    }

    #[test]
    fn flat_and_incline() {
        let m = generate(&spec(vec![]), 1);
        assert_eq!((m.nx, m.ny), (101, 81));
        assert_eq!(m.height_range(), (0.0, 0.0));
        let m = generate(
            &spec(vec![Layer::Incline {
                angle_deg: 10.0,
                direction_deg: 0.0,
            }]),
            1,
        );
        assert!((m.slope(0.3, 0.2) - 10f64.to_radians()).abs() < 1e-5);
        assert!((m.height(2.0, 1.0) - 2.0 * 10f64.to_radians().tan()).abs() < 1e-5);
    }

    #[test]
    fn generators_are_deterministic_and_rough() {
        let s = spec(vec![Layer::VeryRough]);
        let a = generate(&s, 7);
        let b = generate(&s, 7);
        let c = generate(&s, 8);
        assert_eq!(a, b);
        assert_ne!(a, c);
        let (lo, hi) = a.height_range();
        assert!(hi - lo > 0.2, "very rough terrain spans {lo}..{hi}");
        assert!(a.heights.iter().all(|h| h.is_finite()));
    }
}
