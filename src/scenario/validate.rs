//! Field checks of a scenario (before anything is built) and placement checks (after the map
//! exists): goal on the map, start clear of obstacles.

use super::{Budget, Scenario, Selection, TerrainSource, Uncertain};
use crate::diag::Checker;
use crate::geom::Shape;
use crate::prior::Prior;
use crate::terrain::generate::{MAX_SAMPLES, samples};
use crate::terrain::{GeneratedTerrain, Layer, Terrain};
use crate::vehicle::VehicleSpec;

pub fn validate_scenario(sc: &Scenario, c: &mut Checker) {
    if sc.name.trim().is_empty() {
        c.error("name", "expected a non-empty name");
    }
    match &sc.terrain {
        TerrainSource::Generated { .. } => validate_generated(&sc.terrain.generated().expect("generated variant"), c),
        TerrainSource::File {
            path,
            resolution,
            origin,
            height_range,
        } => {
            if path.trim().is_empty() {
                c.error("terrain.path", "expected a file path");
            }
            if let Some(r) = *resolution {
                c.positive("terrain.resolution", r);
            }
            if let Some((a, b)) = *origin {
                c.finite("terrain.origin", a);
                c.finite("terrain.origin", b);
            }
            if let Some((lo, hi)) = *height_range
                && !(lo.is_finite() && hi.is_finite() && lo < hi)
            {
                c.error(
                    "terrain.height_range",
                    format!("expected (low, high) with low < high, got ({lo}, {hi})"),
                );
            }
        }
    }
    validate_friction(sc, c);
    validate_uncertainty(&sc.uncertainty, c);
    for (i, r) in sc.obstacles.rocks.iter().enumerate() {
        let f = format!("obstacles.rocks[{i}]");
        c.finite(&format!("{f}.x"), r.x);
        c.finite(&format!("{f}.y"), r.y);
        c.positive(&format!("{f}.diameter"), r.diameter);
        c.non_negative(&format!("{f}.height"), r.height);
    }
    for (i, s) in sc.obstacles.keep_out.iter().enumerate() {
        validate_shape(s, &format!("obstacles.keep_out[{i}]"), c);
    }
    c.finite("start.x", sc.start.x);
    c.finite("start.y", sc.start.y);
    c.angle("start.yaw", sc.start.yaw);
    c.finite("goal.x", sc.goal.x);
    c.finite("goal.y", sc.goal.y);
    c.positive("goal.tolerance", sc.goal.tolerance);
    if let Some(h) = sc.goal.heading {
        c.angle("goal.heading", h);
    }
    if let Some(t) = sc.goal.heading_tolerance {
        c.in_range("goal.heading_tolerance", t, 1e-6, std::f64::consts::PI);
    }
    validate_planner(sc, c);
    let s = &sc.simulator;
    if !(s.step.is_finite() && s.step > 0.0 && s.step <= 0.1) {
        c.error(
            "simulator.step",
            format!("expected a step in (0, 0.1] s, got {}", s.step),
        );
    }
    c.positive("simulator.stuck_window", s.stuck_window);
    c.in_range("simulator.stuck_fraction", s.stuck_fraction, 0.0, 1.0);
    let e = &sc.execution;
    use crate::exec::{MAX_LOOKAHEAD, MAX_RATE_HZ, MIN_RATE_HZ};
    c.in_range("execution.control_rate_hz", e.control_rate_hz, MIN_RATE_HZ, MAX_RATE_HZ);
    if let Some(l) = e.lookahead {
        c.positive("execution.lookahead", l);
        if l > MAX_LOOKAHEAD {
            c.error(
                "execution.lookahead",
                format!("expected a lookahead in (0, {MAX_LOOKAHEAD}] m, got {l}"),
            );
        }
    }
    if let Some(mu) = e.friction {
        c.non_negative("execution.friction", mu);
    }
}

fn validate_shape(s: &Shape, f: &str, c: &mut Checker) {
    match s {
        Shape::Disc { center, radius } => {
            c.finite(&format!("{f}.center"), center.0);
            c.finite(&format!("{f}.center"), center.1);
            c.positive(&format!("{f}.radius"), *radius);
        }
        Shape::Polygon { points } => {
            if points.len() < 3 {
                c.error(
                    &format!("{f}.points"),
                    format!("a polygon needs at least 3 points, got {}", points.len()),
                );
            }
            for (i, p) in points.iter().enumerate() {
                c.finite(&format!("{f}.points[{i}]"), p.0);
                c.finite(&format!("{f}.points[{i}]"), p.1);
            }
        }
    }
}

pub fn validate_generated(g: &GeneratedTerrain, c: &mut Checker) {
    c.positive("terrain.size", g.size.0);
    c.positive("terrain.size", g.size.1);
    c.positive("terrain.resolution", g.resolution);
    c.finite("terrain.origin", g.origin.0);
    c.finite("terrain.origin", g.origin.1);
    let ok = g.size.0 > 0.0 && g.size.1 > 0.0 && g.resolution > 0.0 && g.size.0.is_finite() && g.size.1.is_finite();
    if ok {
        let n = (samples(g.size.0, g.resolution) as f64) * (samples(g.size.1, g.resolution) as f64);
        if n > MAX_SAMPLES as f64 {
            c.error(
                "terrain.resolution",
                format!("{n:.0} samples is more than the limit of {MAX_SAMPLES}; use a coarser resolution"),
            );
        } else if samples(g.size.0, g.resolution) < 2 || samples(g.size.1, g.resolution) < 2 {
            c.error(
                "terrain.resolution",
                "the map must have at least 2 x 2 samples; use a finer resolution",
            );
        }
    }
    for (i, l) in g.layers.iter().enumerate() {
        let f = format!("terrain.layers[{i}]");
        match *l {
            Layer::Incline {
                angle_deg,
                direction_deg,
            } => {
                c.in_range(&format!("{f}.angle_deg"), angle_deg, -80.0, 80.0);
                c.finite(&format!("{f}.direction_deg"), direction_deg);
            }
            Layer::Hills {
                amplitude,
                wavelength,
                octaves,
                persistence,
            } => {
                c.non_negative(&format!("{f}.amplitude"), amplitude);
                c.positive(&format!("{f}.wavelength"), wavelength);
                if !(1..=16).contains(&octaves) {
                    c.error(&format!("{f}.octaves"), format!("expected 1..=16, got {octaves}"));
                }
                c.in_range(&format!("{f}.persistence"), persistence, 0.0, 1.0);
            }
            Layer::Craters {
                density,
                min_radius,
                max_radius,
                depth_ratio,
                rim_ratio,
            } => {
                c.in_range(&format!("{f}.density"), density, 0.0, 1000.0);
                c.positive(&format!("{f}.min_radius"), min_radius);
                c.positive(&format!("{f}.max_radius"), max_radius);
                if min_radius > max_radius {
                    c.error(
                        &format!("{f}.min_radius"),
                        format!("min_radius {min_radius} is larger than max_radius {max_radius}"),
                    );
                }
                c.in_range(&format!("{f}.depth_ratio"), depth_ratio, 0.0, 1.0);
                c.in_range(&format!("{f}.rim_ratio"), rim_ratio, 0.0, 1.0);
            }
            Layer::RockField {
                coverage,
                min_diameter,
                max_diameter,
                height_ratio,
            } => {
                if !(coverage > 0.0 && coverage <= 1.0) {
                    c.error(
                        &format!("{f}.coverage"),
                        format!("expected a fraction in (0, 1], got {coverage}"),
                    );
                }
                c.positive(&format!("{f}.min_diameter"), min_diameter);
                c.positive(&format!("{f}.max_diameter"), max_diameter);
                // A rock wider than the map would take the generator ever longer to place.
                let span = g.size.0.max(g.size.1);
                if max_diameter.is_finite() && span.is_finite() && max_diameter > span {
                    c.error(
                        &format!("{f}.max_diameter"),
                        format!("expected at most the terrain's size ({span} m), got {max_diameter}"),
                    );
                }
                if min_diameter > max_diameter {
                    c.error(
                        &format!("{f}.min_diameter"),
                        format!("min_diameter {min_diameter} is larger than max_diameter {max_diameter}"),
                    );
                }
                c.in_range(&format!("{f}.height_ratio"), height_ratio, 0.0, 2.0);
            }
            Layer::VeryRough => {}
            Layer::Mound { x, y, height, radius } => {
                c.finite(&format!("{f}.x"), x);
                c.finite(&format!("{f}.y"), y);
                c.finite(&format!("{f}.height"), height);
                c.positive(&format!("{f}.radius"), radius);
            }
        }
    }
}

/// Friction coefficients above this are no soil (rubber on dry concrete is about 1).
pub const MAX_FRICTION: f64 = 10.0;

fn validate_friction(sc: &Scenario, c: &mut Checker) {
    let fr = &sc.friction;
    c.in_range("friction.nominal", fr.nominal, 0.0, MAX_FRICTION);
    validate_prior(&fr.prior, "friction.prior", (0.0, MAX_FRICTION), c);
    for (i, p) in fr.patches.iter().enumerate() {
        validate_shape(&p.shape, &format!("friction.patches[{i}].shape"), c);
        c.non_negative(&format!("friction.patches[{i}].scale"), p.scale);
    }
}

/// A prior's shape, with every value it can produce inside `range` (`at` names its field).
fn validate_prior(prior: &Prior, at: &str, (min, max): (f64, f64), c: &mut Checker) {
    let f = |name: &str| format!("{at}.{name}");
    match prior {
        Prior::Uniform { lo, hi } => {
            c.in_range(&f("lo"), *lo, min, max);
            c.in_range(&f("hi"), *hi, min, max);
            if lo > hi {
                c.error(&f("lo"), format!("lo ({lo}) must not exceed hi ({hi})"));
            }
        }
        Prior::TruncatedNormal { mean, std, lo, hi } => {
            c.in_range(&f("mean"), *mean, min, max);
            c.in_range(&f("std"), *std, 1e-9, max - min);
            c.in_range(&f("lo"), *lo, min, max);
            c.in_range(&f("hi"), *hi, min, max);
            if lo >= hi {
                c.error(&f("lo"), format!("lo ({lo}) must be below hi ({hi})"));
            } else if *std > 0.0 && prior.truncated_mass() < 1e-4 {
                c.error(
                    at,
                    "[lo, hi] holds almost none of the normal's mass; move mean or widen the interval",
                );
            }
        }
        Prior::Discrete { values, weights } => {
            if values.is_empty() {
                c.error(&f("values"), "expected at least one value");
            }
            if values.len() != weights.len() {
                c.error(
                    &f("weights"),
                    format!("{} weights for {} values", weights.len(), values.len()),
                );
            }
            for (i, v) in values.iter().enumerate() {
                c.in_range(&format!("{at}.values[{i}]"), *v, min, max);
            }
            for (i, w) in weights.iter().enumerate() {
                c.non_negative(&format!("{at}.weights[{i}]"), *w);
            }
            if weights.iter().sum::<f64>() <= 0.0 {
                c.error(&f("weights"), "weights must sum to more than 0");
            }
        }
    }
}

/// Model uncertainty: each term at most once, its prior inside the range `check` accepts for
/// the vehicle field it stands for.
pub fn validate_uncertainty(list: &[Uncertain], c: &mut Checker) {
    for (i, u) in list.iter().enumerate() {
        let at = format!("uncertainty[{i}]");
        if list[..i].iter().any(|v| v.term == u.term) {
            c.error(
                &format!("{at}.term"),
                format!("{:?} is already uncertain earlier in the list", u.term),
            );
        }
        validate_prior(&u.prior, &format!("{at}.prior"), u.term.range(), c);
    }
}

/// Each candidate is one more evaluation of `evaluate` particles; past a few dozen, the tree's
/// order carries no information the evaluations would not repeat.
pub const MAX_CANDIDATES: usize = 64;

/// What is wrong with choosing among `k` candidate plans, if anything: `k` out of range, or a
/// choice with no evaluation to compare the candidates by (`remedy` says how to ask for one).
pub fn candidates_problem(k: usize, evaluated: bool, remedy: &str) -> Option<String> {
    if !(1..=MAX_CANDIDATES).contains(&k) {
        Some(format!("expected 1..={MAX_CANDIDATES} candidate plans, got {k}"))
    } else if k > 1 && !evaluated {
        Some(format!(
            "choosing among {k} candidate plans compares their evaluations: {remedy}"
        ))
    } else {
        None
    }
}

fn validate_planner(sc: &Scenario, c: &mut Checker) {
    let p = &sc.planner;
    if p.particles == 0 || p.particles > crate::budget::MAX_PARTICLES {
        c.error(
            "planner.particles",
            format!("expected 1..=1000000 particles, got {}", p.particles),
        );
    }
    if let Some(n) = p.evaluate
        && (n == 0 || n > crate::budget::MAX_PARTICLES)
    {
        c.error(
            "planner.evaluate",
            format!("expected 1..=1000000 evaluation particles, got {n}"),
        );
    }
    if let Some(problem) = candidates_problem(p.candidates, p.evaluate.is_some(), "set `evaluate` too") {
        c.error("planner.candidates", problem);
    }
    c.in_range("planner.goal_bias", p.goal_bias, 0.0, 1.0);
    c.non_negative("planner.w_yaw", p.w_yaw);
    // Slower than 1 cm/s, one extension is millions of simulator steps; faster than 100 m/s
    // or longer than 1 km, it leaves any map prrt plans on.
    c.in_range("planner.speed", p.speed, 0.01, 100.0);
    c.in_range("planner.extend_length", p.extend_length, 1e-3, 1000.0);
    if let Some(e) = p.cluster_eps {
        c.positive("planner.cluster_eps", e);
    }
    if p.min_cluster == Some(0) {
        c.error("planner.min_cluster", "expected at least 1");
    }
    if !(p.p_prune >= 0.0 && p.p_prune < 1.0) {
        c.error(
            "planner.p_prune",
            format!("expected a probability in [0, 1), got {}", p.p_prune),
        );
    }
    if !(p.goal_fraction > 0.0 && p.goal_fraction <= 1.0) {
        c.error(
            "planner.goal_fraction",
            format!("expected a fraction in (0, 1], got {}", p.goal_fraction),
        );
    }
    if let Selection::KNearest { k } = p.selection
        && k == 0
    {
        c.error("planner.selection.k", "expected k >= 1");
    }
    c.in_range("planner.q_floor", p.q_floor, 0.0, 1.0);
    c.non_negative("planner.lambda", p.lambda);
    let Budget {
        iterations,
        nodes,
        seconds,
    } = p.budget;
    if iterations.is_none() && nodes.is_none() && seconds.is_none() {
        c.error("planner.budget", "give at least one of iterations, nodes or seconds");
    }
    if iterations == Some(0) {
        c.error("planner.budget.iterations", "expected at least 1");
    }
    if nodes == Some(0) {
        c.error("planner.budget.nodes", "expected at least 1");
    }
    if let Some(s) = seconds {
        c.positive("planner.budget.seconds", s);
    }
    if let super::PropagatorKind::KinematicCar(k) = p.propagator {
        c.positive("planner.propagator.step", k.step);
        use crate::planner::{MAX_CURVATURE, MAX_SPEED};
        if !(k.speed.0 > 0.0 && k.speed.0 <= k.speed.1 && k.speed.1 <= MAX_SPEED) {
            c.error(
                "planner.propagator.speed",
                format!(
                    "expected (low, high) with 0 < low <= high <= {MAX_SPEED} m/s, got {:?}",
                    k.speed
                ),
            );
        }
        if !(k.curvature.0 <= k.curvature.1 && k.curvature.0 >= -MAX_CURVATURE && k.curvature.1 <= MAX_CURVATURE) {
            c.error(
                "planner.propagator.curvature",
                format!(
                    "expected (low, high) with -{MAX_CURVATURE} <= low <= high <= {MAX_CURVATURE} 1/m, got {:?}",
                    k.curvature
                ),
            );
        }
        if !(k.steps.0 >= 1 && k.steps.0 <= k.steps.1 && k.steps.1 <= 10_000) {
            c.error(
                "planner.propagator.steps",
                format!("expected (low, high) with 1 <= low <= high <= 10000, got {:?}", k.steps),
            );
        }
        if sc
            .obstacles
            .keep_out
            .iter()
            .any(|z| !matches!(z, crate::geom::Shape::Disc { .. }))
        {
            c.error("obstacles.keep_out", "the kinematic car knows disc obstacles only");
        }
    }
}

/// Checks that need the built map and the vehicle.
pub fn check_placement(sc: &Scenario, v: &VehicleSpec, t: &Terrain, c: &mut Checker) {
    let map = &t.map;
    let (x0, y0, x1, y1) = map.bounds();
    let bounds = format!("[{x0:.3}, {x1:.3}] x [{y0:.3}, {y1:.3}]");
    if !map.contains(sc.start.x, sc.start.y) {
        c.error(
            "start",
            format!("({}, {}) is off the map {bounds}", sc.start.x, sc.start.y),
        );
    }
    if !map.contains(sc.goal.x, sc.goal.y) {
        c.error(
            "goal",
            format!("({}, {}) is off the map {bounds}", sc.goal.x, sc.goal.y),
        );
    }
    // The start footprint: a disc of the vehicle's half track around the start point.
    let r = v.geometry().s;
    for (i, s) in sc.obstacles.keep_out.iter().enumerate() {
        if s.overlaps_disc(sc.start.x, sc.start.y, r) {
            c.error(
                "start",
                format!("the vehicle at the start overlaps keep-out zone obstacles.keep_out[{i}]"),
            );
        }
        if s.contains(sc.goal.x, sc.goal.y) {
            c.error(
                "goal",
                format!("the goal lies inside keep-out zone obstacles.keep_out[{i}]"),
            );
        }
    }
    for (i, rock) in sc.obstacles.rocks.iter().enumerate() {
        let d = ((rock.x - sc.start.x).powi(2) + (rock.y - sc.start.y).powi(2)).sqrt();
        if d < rock.diameter / 2.0 + r {
            c.error(
                "start",
                format!("the vehicle at the start overlaps rock obstacles.rocks[{i}]"),
            );
        }
    }
}
