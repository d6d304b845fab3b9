//! The planner's configuration, resolved once from a scenario and overrides. RRT is not a
//! branch in the stages but a configuration of them: one particle, the nominal friction, no
//! probability bias, no clustering (ALGORITHM.md §1).

use crate::geom::Pose2;
use crate::prior::Prior;
use crate::scenario::{Algorithm, Budget, FrictionMode, Loaded, Mode, Selection};
use bevy_ecs::prelude::*;
use rand::Rng;

/// Overrides of the scenario's planner section (command-line flags, experiments, benches).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    pub algorithm: Option<Algorithm>,
    pub seed: Option<u64>,
    pub particles: Option<usize>,
    /// Commanded speed, m/s.
    pub speed: Option<f64>,
    /// Arc length of one extension, m.
    pub extend_length: Option<f64>,
    /// Skip the goal test (tree-growth benchmarks).
    pub disable_goal: bool,
    pub budget_seconds: Option<f64>,
}

/// Where each particle's friction comes from when it is propagated.
#[derive(Clone, Debug, PartialEq)]
pub enum FrictionSource {
    /// Every particle drives on this friction (RRT's nominal value).
    Fixed(f64),
    /// Drawn from the prior at the root and inherited along the lineage.
    PerLineage(Prior),
    /// Drawn from the prior again at every extension.
    PerExtension(Prior),
}

impl FrictionSource {
    /// Friction for the root's particles.
    pub fn at_root(&self, rng: &mut impl Rng) -> f64 {
        match self {
            FrictionSource::Fixed(mu) => *mu,
            FrictionSource::PerLineage(p) | FrictionSource::PerExtension(p) => p.sample(rng),
        }
    }

    /// Friction for a particle resampled from a parent particle that drove on `parent`.
    pub fn for_child(&self, parent: f64, rng: &mut impl Rng) -> f64 {
        match self {
            FrictionSource::Fixed(mu) => *mu,
            FrictionSource::PerLineage(_) => parent,
            FrictionSource::PerExtension(p) => p.sample(rng),
        }
    }

    /// The range frictions fall in (for colour scales).
    pub fn support(&self) -> (f64, f64) {
        match self {
            FrictionSource::Fixed(mu) => (*mu, *mu),
            FrictionSource::PerLineage(p) | FrictionSource::PerExtension(p) => p.support(),
        }
    }
}

/// The probability bias on node selection (ALGORITHM.md §4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bias {
    /// Every node is accepted (RRT).
    None,
    /// Accept with probability max(Urmson quality, `q_floor`); cost weights covariance by
    /// `lambda`.
    Quality { q_floor: f64, lambda: f64 },
}

/// How the surviving particles of an extension become child nodes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Clustering {
    /// All survivors form one child (RRT's single particle).
    None,
    /// Single linkage at distance `eps`; clusters smaller than `min_size` are dropped.
    SingleLinkage { eps: f64, min_size: usize },
}

/// The goal region.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GoalRegion {
    pub x: f64,
    pub y: f64,
    pub tolerance: f64,
    pub heading: Option<f64>,
    pub heading_tolerance: f64,
}

impl GoalRegion {
    /// Strictly inside the tolerance disc (and the heading window when there is one).
    pub fn contains(&self, p: Pose2) -> bool {
        let inside = (p.x - self.x).powi(2) + (p.y - self.y).powi(2) < self.tolerance * self.tolerance;
        inside
            && self
                .heading
                .is_none_or(|h| crate::geom::wrap_angle(p.yaw - h).abs() <= self.heading_tolerance)
    }

    /// Planar distance from a pose to the goal centre, m.
    pub fn distance(&self, p: Pose2) -> f64 {
        p.distance_to(self.x, self.y)
    }
}

/// The resolved configuration of one planner (defaults filled in, overrides applied).
#[derive(Resource, Clone, Debug)]
pub struct Params {
    pub algorithm: Algorithm,
    pub seed: u64,
    pub particles: usize,
    pub speed: f64,
    pub extend_length: f64,
    pub goal_bias: f64,
    pub w_yaw: f64,
    pub friction: FrictionSource,
    pub bias: Bias,
    pub clustering: Clustering,
    pub p_prune: f64,
    pub goal_fraction: f64,
    pub selection: Selection,
    pub sample_heading: bool,
    /// First solution or anytime, and the budget (with the overrides): the planner's default
    /// termination condition.
    pub mode: Mode,
    pub budget: Budget,
    /// Sampling area (min_x, min_y, max_x, max_y).
    pub bounds: (f64, f64, f64, f64),
    pub goal: GoalRegion,
    /// Skip the goal test (tree-growth benchmarks).
    pub goal_disabled: bool,
}

impl Params {
    /// Resolve the scenario's planner section with the overrides.
    pub fn resolve(l: &Loaded, o: &Overrides) -> Params {
        let sc = &l.scenario;
        let p = &sc.planner;
        let algorithm = o.algorithm.unwrap_or(p.algorithm);
        let rrt = algorithm == Algorithm::Rrt;
        let particles = if rrt { 1 } else { o.particles.unwrap_or(p.particles) };
        let prior = sc.friction.prior.clone();
        let friction = match (rrt, p.friction_mode) {
            (true, _) => FrictionSource::Fixed(sc.friction.nominal),
            (false, FrictionMode::PerLineage) => FrictionSource::PerLineage(prior),
            (false, FrictionMode::PerExtension) => FrictionSource::PerExtension(prior),
        };
        let (bias, clustering) = if rrt {
            (Bias::None, Clustering::None)
        } else {
            let min_size = p
                .min_cluster
                .unwrap_or(((particles as f64 * 0.05).ceil() as usize).max(2));
            (
                Bias::Quality {
                    q_floor: p.q_floor,
                    lambda: p.lambda,
                },
                Clustering::SingleLinkage {
                    eps: p.cluster_eps.unwrap_or(0.5 * l.vehicle.body.length),
                    min_size,
                },
            )
        };
        let mut budget = p.budget;
        if let Some(s) = o.budget_seconds {
            budget.seconds = Some(s);
        }
        Params {
            algorithm,
            seed: o.seed.unwrap_or(sc.seed),
            particles,
            speed: o.speed.unwrap_or(p.speed),
            extend_length: o.extend_length.unwrap_or(p.extend_length),
            goal_bias: p.goal_bias,
            w_yaw: p.w_yaw,
            friction,
            bias,
            clustering,
            p_prune: p.p_prune,
            goal_fraction: p.goal_fraction,
            selection: p.selection,
            sample_heading: p.sample_heading,
            mode: p.mode,
            budget,
            bounds: l.terrain.map.bounds(),
            goal: GoalRegion {
                x: sc.goal.x,
                y: sc.goal.y,
                tolerance: sc.goal.tolerance,
                heading: sc.goal.heading,
                heading_tolerance: sc.goal.heading_tolerance.unwrap_or(std::f64::consts::PI),
            },
            goal_disabled: o.disable_goal,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn each_friction_source_follows_its_rule() {
        let prior = Prior::Uniform { lo: 0.2, hi: 0.4 };
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let fixed = FrictionSource::Fixed(0.7);
        assert_eq!((fixed.at_root(&mut rng), fixed.for_child(0.3, &mut rng)), (0.7, 0.7));
        assert_eq!(fixed.support(), (0.7, 0.7));
        let lineage = FrictionSource::PerLineage(prior.clone());
        let root = lineage.at_root(&mut rng);
        assert!((0.2..=0.4).contains(&root));
        assert_eq!(lineage.for_child(root, &mut rng), root, "inherited along the lineage");
        let redrawn = FrictionSource::PerExtension(prior);
        let draws: Vec<f64> = (0..50).map(|_| redrawn.for_child(0.3, &mut rng)).collect();
        assert!(draws.iter().all(|mu| (0.2..=0.4).contains(mu)));
        assert!(draws.iter().any(|&mu| mu != 0.3), "drawn again, not inherited");
        assert_eq!(redrawn.support(), (0.2, 0.4));
    }
}
