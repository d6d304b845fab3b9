//! The friction prior: what the planner believes about the ground it cannot see.

use rand::RngExt;
use serde::{Deserialize, Serialize};

/// Distribution of the terrain friction coefficient.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Prior {
    /// Every value in [lo, hi] equally likely (the paper's pRRT prior).
    Uniform { lo: f64, hi: f64 },
    /// Normal(mean, std) restricted to [lo, hi].
    TruncatedNormal { mean: f64, std: f64, lo: f64, hi: f64 },
    /// A finite set of values with relative weights (normalised on use).
    Discrete { values: Vec<f64>, weights: Vec<f64> },
}

impl Prior {
    /// Smallest and largest value the prior can produce.
    pub fn support(&self) -> (f64, f64) {
        match self {
            Prior::Uniform { lo, hi } | Prior::TruncatedNormal { lo, hi, .. } => (*lo, *hi),
            Prior::Discrete { values, .. } => values
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v))),
        }
    }

    /// Draw one friction value.
    pub fn sample(&self, rng: &mut impl rand::Rng) -> f64 {
        match self {
            Prior::Uniform { lo, hi } => lo + (hi - lo) * rng.random::<f64>(),
            Prior::TruncatedNormal { mean, std, lo, hi } => {
                // Rejection from the normal; validation guarantees the interval holds enough
                // mass that this ends quickly, the cap only guards against pathological input.
                for _ in 0..10_000 {
                    let z = standard_normal(rng);
                    let x = mean + std * z;
                    if x >= *lo && x <= *hi {
                        return x;
                    }
                }
                mean.clamp(*lo, *hi)
            }
            Prior::Discrete { values, weights } => {
                let total: f64 = weights.iter().sum();
                let mut u = rng.random::<f64>() * total;
                for (v, w) in values.iter().zip(weights) {
                    if u < *w {
                        return *v;
                    }
                    u -= w;
                }
                *values.last().expect("validated: at least one value")
            }
        }
    }

    /// Probability that the friction exceeds `mu` (used to check planner probabilities).
    pub fn prob_above(&self, mu: f64) -> f64 {
        match self {
            Prior::Uniform { lo, hi } => ((hi - mu) / (hi - lo)).clamp(0.0, 1.0),
            Prior::TruncatedNormal { mean, std, lo, hi } => {
                let cdf = |x: f64| normal_cdf((x - mean) / std);
                let (a, b) = (cdf(*lo), cdf(*hi));
                ((b - cdf(mu.clamp(*lo, *hi))) / (b - a)).clamp(0.0, 1.0)
            }
            Prior::Discrete { values, weights } => {
                let total: f64 = weights.iter().sum();
                values
                    .iter()
                    .zip(weights)
                    .filter(|(v, _)| **v > mu)
                    .map(|(_, w)| w)
                    .sum::<f64>()
                    / total
            }
        }
    }

    /// Mass of the untruncated normal inside [lo, hi] (validation rejects tiny values).
    pub fn truncated_mass(&self) -> f64 {
        match self {
            Prior::TruncatedNormal { mean, std, lo, hi } => {
                normal_cdf((hi - mean) / std) - normal_cdf((lo - mean) / std)
            }
            _ => 1.0,
        }
    }
}

/// Box-Muller, one value per call (determinism matters more than speed here).
fn standard_normal(rng: &mut impl rand::Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Standard normal CDF via the Abramowitz-Stegun 7.1.26 erf approximation (|error| < 1.5e-7).
pub fn normal_cdf(z: f64) -> f64 {
    let x = z / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * x.abs());
    let poly =
        t * (0.254_829_592 + t * (-0.284_496_736 + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let erf = 1.0 - poly * (-x * x).exp();
    0.5 * (1.0 + if x >= 0.0 { erf } else { -erf })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn mean_of(p: &Prior, n: usize) -> (f64, f64, f64) {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
        let xs: Vec<f64> = (0..n).map(|_| p.sample(&mut rng)).collect();
        let m = xs.iter().sum::<f64>() / n as f64;
        let lo = xs.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        (m, lo, hi)
    }

    #[test]
    fn samples_stay_in_support_with_the_right_mean() {
        let u = Prior::Uniform { lo: 0.2, hi: 0.8 };
        let (m, lo, hi) = mean_of(&u, 20000);
        assert!((m - 0.5).abs() < 0.01 && lo >= 0.2 && hi <= 0.8);
        let t = Prior::TruncatedNormal {
            mean: 0.5,
            std: 0.2,
            lo: 0.4,
            hi: 1.0,
        };
        let (_, lo, hi) = mean_of(&t, 5000);
        assert!(lo >= 0.4 && hi <= 1.0);
        let d = Prior::Discrete {
            values: vec![0.3, 0.9],
            weights: vec![3.0, 1.0],
        };
        let (m, _, _) = mean_of(&d, 20000);
        assert!((m - 0.45).abs() < 0.01, "{m}");
        assert!((d.prob_above(0.5) - 0.25).abs() < 1e-12);
        assert!((u.prob_above(0.35) - 0.75).abs() < 1e-12);
    }

    #[test]
    fn normal_cdf_values() {
        assert!((normal_cdf(0.0) - 0.5).abs() < 1e-7);
        assert!((normal_cdf(1.96) - 0.975).abs() < 1e-4);
        assert!((normal_cdf(-1.0) - 0.158_655).abs() < 1e-5);
    }
}
