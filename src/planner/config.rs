//! The planner's configuration, resolved once from a scenario and overrides. RRT is not a
//! branch in the stages but a configuration of them: one particle, the nominal friction, no
//! probability bias, no clustering (ALGORITHM.md §1).

use crate::geom::Pose2;
use crate::prior::Prior;
use crate::scenario::{Algorithm, Budget, FrictionMode, GoalSampling, Loaded, Mode, Selection, Term};
use crate::vehicle::Response;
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
    /// Evaluate the chosen plan on this many fresh particles (the scenario's `evaluate`).
    pub evaluate: Option<usize>,
    /// Choose among this many candidate plans by evaluation (the scenario's `candidates`).
    pub candidates: Option<usize>,
}

/// Where each particle's response terms come from: the vehicle's, with the scenario's
/// uncertain terms drawn per particle, at the root and then as friction is (per lineage or
/// per extension). With no uncertain term no random number is drawn, so friction-only
/// scenarios plan exactly as before the terms existed.
#[derive(Clone, Debug, PartialEq)]
pub struct ResponseSource {
    pub base: Response,
    pub terms: Vec<(Term, Prior)>,
    pub per_extension: bool,
}

impl ResponseSource {
    /// The vehicle's terms for every particle.
    pub fn fixed(base: Response) -> ResponseSource {
        ResponseSource {
            base,
            terms: Vec::new(),
            per_extension: false,
        }
    }

    pub fn at_root(&self, rng: &mut impl Rng) -> Response {
        let mut r = self.base;
        for (term, prior) in &self.terms {
            term.set(&mut r, prior.sample(rng));
        }
        r
    }

    pub fn for_child(&self, parent: Response, rng: &mut impl Rng) -> Response {
        if self.per_extension && !self.terms.is_empty() {
            self.at_root(rng)
        } else {
            parent
        }
    }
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
    pub goal_sampling: GoalSampling,
    pub w_yaw: f64,
    pub friction: FrictionSource,
    /// The particles' response terms (model uncertainty besides friction).
    pub response: ResponseSource,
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
    /// The chosen plan's independent evaluation, if asked for.
    pub evaluation: Option<Evaluation>,
}

/// A stage's copy of its planner's [`Params`], for `Local`. The configuration is fixed once the
/// planner is built, so each stage takes its copy on its first run, as the stages' clock handle
/// does, instead of fetching the resource on every iteration: in bevy_ecs 0.20 a resource
/// parameter is a world lookup per system per run, about 80 instructions, and all seven stages
/// read the configuration. The resource stays the configuration observers and tools read.
pub struct Config(Params);

impl FromWorld for Config {
    fn from_world(world: &mut World) -> Self {
        Config(world.resource::<Params>().clone())
    }
}

impl std::ops::Deref for Config {
    type Target = Params;

    fn deref(&self) -> &Params {
        &self.0
    }
}

/// How the chosen plan is evaluated (`super::evaluate`): on this many fresh particles, drawn
/// from the scenario's priors as pRRT's are.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    pub particles: usize,
    /// The plan is chosen among this many of the tree's best routes by evaluation (1: the
    /// tree's best is the plan).
    pub candidates: usize,
    pub friction: FrictionSource,
    pub response: ResponseSource,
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
        // What pRRT's particles draw; RRT plans on the nominal friction and the vehicle's own
        // terms, and an evaluation draws as pRRT does whichever algorithm planned.
        let drawn = match p.friction_mode {
            FrictionMode::PerLineage => FrictionSource::PerLineage(prior),
            FrictionMode::PerExtension => FrictionSource::PerExtension(prior),
        };
        let per_extension = p.friction_mode == FrictionMode::PerExtension;
        let drawn_response = ResponseSource {
            base: l.vehicle.response,
            terms: sc.uncertainty.iter().map(|u| (u.term, u.prior.clone())).collect(),
            per_extension,
        };
        let (friction, response) = if rrt {
            let fixed = ResponseSource {
                terms: Vec::new(),
                ..drawn_response.clone()
            };
            (FrictionSource::Fixed(sc.friction.nominal), fixed)
        } else {
            (drawn.clone(), drawn_response.clone())
        };
        let evaluation = o.evaluate.or(p.evaluate).map(|particles| Evaluation {
            particles,
            candidates: o.candidates.unwrap_or(p.candidates),
            friction: drawn,
            response: drawn_response,
        });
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
            goal_sampling: p.goal_sampling,
            w_yaw: p.w_yaw,
            friction,
            response,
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
            evaluation,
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

    #[test]
    fn each_particle_draws_every_uncertain_term_and_nothing_else() {
        let base = Response::NEUTRAL;
        let src = ResponseSource {
            base,
            terms: vec![
                (Term::CurvatureGain, Prior::Uniform { lo: 0.8, hi: 1.2 }),
                (Term::SpeedGain, Prior::Uniform { lo: 0.9, hi: 0.95 }),
            ],
            per_extension: false,
        };
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let a = src.at_root(&mut rng);
        let b = src.at_root(&mut rng);
        assert!(a != b, "two particles, two draws");
        for r in [a, b] {
            assert!((0.8..=1.2).contains(&r.curvature_gain) && (0.9..=0.95).contains(&r.speed_gain));
            assert_eq!(
                (r.friction_scale, r.slip_stiffness, r.rolling_resistance),
                (1.0, 5.0, 0.0)
            );
        }
        // Per lineage: a child keeps its parent's draw; per extension: drawn again.
        assert_eq!(src.for_child(a, &mut rng), a);
        let again = ResponseSource {
            per_extension: true,
            ..src.clone()
        };
        assert_ne!(again.for_child(a, &mut rng), a);
        // No uncertain term: the vehicle's terms and not one random number used.
        let fixed = ResponseSource::fixed(base);
        let mut r1 = Xoshiro256PlusPlus::seed_from_u64(3);
        let r2 = r1.clone();
        assert_eq!(fixed.at_root(&mut r1), base);
        assert_eq!(r1, r2);
    }
}
