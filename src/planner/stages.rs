//! The pure parts of the stages (ALGORITHM.md §2): what the systems in `systems.rs` call, kept
//! free of the ECS so each can be tested on its own.

use super::config::GoalRegion;
use super::index::Target;
use crate::geom::Pose2;
use crate::scenario::GoalSampling;
use rand::{Rng, RngExt};

/// Sample a target: the goal with probability `goal_bias` (its centre, or a random state in
/// the region, as `sampling` says), else uniform over `bounds` (min_x, min_y, max_x, max_y),
/// with a uniform heading when `heading` is asked for. `Centre` draws nothing beyond the bias
/// test, so plans made before `Region` existed keep their bytes.
pub fn sample_target(
    rng: &mut impl Rng,
    goal: &GoalRegion,
    goal_bias: f64,
    sampling: GoalSampling,
    bounds: (f64, f64, f64, f64),
    heading: bool,
) -> Target {
    let pi = std::f64::consts::PI;
    if rng.random::<f64>() < goal_bias {
        return match sampling {
            GoalSampling::Centre => Target {
                x: goal.x,
                y: goal.y,
                yaw: goal.heading,
            },
            GoalSampling::Region => {
                // Uniform over the disc: the radius goes as the square root of a uniform draw.
                let r = goal.tolerance * rng.random::<f64>().sqrt();
                let a = 2.0 * pi * rng.random::<f64>();
                let u = 2.0 * rng.random::<f64>() - 1.0;
                let yaw = match goal.heading {
                    Some(h) => Some(h + goal.heading_tolerance.min(pi) * u),
                    None => heading.then_some(pi * u),
                };
                Target {
                    x: goal.x + r * a.cos(),
                    y: goal.y + r * a.sin(),
                    yaw,
                }
            }
        };
    }
    let (x0, y0, x1, y1) = bounds;
    let x = x0 + (x1 - x0) * rng.random::<f64>();
    let y = y0 + (y1 - y0) * rng.random::<f64>();
    let yaw = heading.then(|| pi * (2.0 * rng.random::<f64>() - 1.0));
    Target { x, y, yaw }
}

/// Systematic resampling: `n` picks from `weights` (not necessarily normalised) at the evenly
/// spaced positions `u0 + i / n`, with `u0` in `[0, 1 / n)`. Yields the picked indices in
/// order (lazily: the planner's hot loop allocates nothing); each index appears about
/// `n * w_i / sum(w)` times, never off by more than one.
pub fn systematic_resample(weights: &[f64], n: usize, u0: f64) -> impl Iterator<Item = usize> + '_ {
    let total: f64 = weights.iter().sum();
    let mut acc = weights.first().map_or(0.0, |w| w / total);
    let mut j = 0;
    let picks = if weights.is_empty() { 0 } else { n };
    (0..picks).map(move |i| {
        let u = u0 + i as f64 / n as f64;
        while u > acc && j + 1 < weights.len() {
            j += 1;
            acc += weights[j] / total;
        }
        j
    })
}

/// Planar length of a segment that starts at `from`, m.
pub fn segment_length(from: Pose2, segment: &[Pose2]) -> f64 {
    let mut prev = from;
    let mut length = 0.0;
    for p in segment {
        length += p.distance(&prev);
        prev = *p;
    }
    length
}

/// Append to `out` the point-wise mean of the tracks `paths[i]` of the `members`, weighted by
/// `weights` (one per member; circular mean of the heading), as long as the shortest track.
/// `pts` is working room, so that a caller that keeps it allocates nothing.
pub fn mean_segment(
    paths: &[Vec<Pose2>],
    members: &[usize],
    weights: &[f64],
    pts: &mut Vec<Pose2>,
    out: &mut Vec<Pose2>,
) {
    use super::cluster::mean_pose;
    let len = members.iter().map(|&i| paths[i].len()).min().unwrap_or(0);
    out.extend((0..len).map(|k| {
        pts.clear();
        pts.extend(members.iter().map(|&i| paths[i][k]));
        mean_pose(pts, weights)
    }));
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn goal() -> GoalRegion {
        GoalRegion {
            x: 5.0,
            y: 6.0,
            tolerance: 0.5,
            heading: None,
            heading_tolerance: std::f64::consts::PI,
        }
    }

    #[test]
    fn targets_are_the_goal_at_the_bias_rate_and_uniform_otherwise() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let bounds = (-1.0, 2.0, 3.0, 4.0);
        let n = 20_000;
        let (mut at_goal, mut sx, mut sy) = (0, 0.0, 0.0);
        for _ in 0..n {
            let t = sample_target(&mut rng, &goal(), 0.3, GoalSampling::Centre, bounds, true);
            if (t.x, t.y) == (5.0, 6.0) {
                at_goal += 1;
                assert_eq!(t.yaw, None, "the goal has no heading");
                continue;
            }
            assert!((-1.0..3.0).contains(&t.x) && (2.0..4.0).contains(&t.y), "{t:?}");
            let yaw = t.yaw.expect("a heading was asked for");
            assert!((-std::f64::consts::PI..std::f64::consts::PI).contains(&yaw));
            sx += t.x;
            sy += t.y;
        }
        let rate = at_goal as f64 / n as f64;
        assert!((rate - 0.3).abs() < 0.015, "goal rate {rate}");
        let others = (n - at_goal) as f64;
        assert!((sx / others - 1.0).abs() < 0.05 && (sy / others - 3.0).abs() < 0.03);
        let t = sample_target(&mut rng, &goal(), 0.0, GoalSampling::Centre, bounds, false);
        assert_eq!(t.yaw, None);
    }

    #[test]
    fn region_samples_cover_the_goal_disc_uniformly() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let bounds = (-1.0, 2.0, 3.0, 4.0);
        let g = goal();
        let (n, mut inner, mut sx, mut sy, mut syaw) = (20_000, 0, 0.0, 0.0, 0.0);
        for _ in 0..n {
            let t = sample_target(&mut rng, &g, 1.0, GoalSampling::Region, bounds, true);
            let r = ((t.x - g.x).powi(2) + (t.y - g.y).powi(2)).sqrt();
            assert!(r < g.tolerance, "{t:?} outside the goal disc");
            let yaw = t.yaw.expect("targets carry a heading");
            assert!(yaw.abs() <= std::f64::consts::PI);
            inner += (r < g.tolerance / 2.0) as usize;
            (sx, sy, syaw) = (sx + t.x, sy + t.y, syaw + yaw);
        }
        // Uniform over the area: a quarter of the samples inside half the radius.
        let share = inner as f64 / n as f64;
        assert!((share - 0.25).abs() < 0.015, "inner share {share}");
        let n = n as f64;
        assert!((sx / n - g.x).abs() < 0.01 && (sy / n - g.y).abs() < 0.01 && (syaw / n).abs() < 0.05);
        // A goal with a heading window keeps the sampled heading inside it.
        let g = GoalRegion {
            heading: Some(1.0),
            heading_tolerance: 0.2,
            ..goal()
        };
        for _ in 0..1000 {
            let t = sample_target(&mut rng, &g, 1.0, GoalSampling::Region, bounds, false);
            assert!(g.contains(Pose2::new(t.x, t.y, t.yaw.unwrap())), "{t:?}");
        }
    }

    #[test]
    fn systematic_resampling_keeps_the_proportions() {
        // Weights 1 : 2 : 1 over 8 picks: exactly 2, 4 and 2 copies, in order.
        let picks: Vec<usize> = systematic_resample(&[1.0, 2.0, 1.0], 8, 0.06).collect();
        assert_eq!(picks, vec![0, 0, 1, 1, 1, 1, 2, 2]);
        // Equal weights and n equal to the pool: each particle once.
        assert_eq!(
            systematic_resample(&[0.5; 5], 5, 0.1).collect::<Vec<_>>(),
            vec![0, 1, 2, 3, 4]
        );
        // Every u0 in [0, 1/n): counts within one of n w_i / sum(w).
        let w = [0.1, 0.0, 0.7, 0.2];
        for k in 0..10 {
            let picks: Vec<usize> = systematic_resample(&w, 7, k as f64 / 70.0).collect();
            assert_eq!(picks.len(), 7);
            assert!(picks.windows(2).all(|p| p[0] <= p[1]));
            for (i, wi) in w.iter().enumerate() {
                let count = picks.iter().filter(|&&p| p == i).count() as f64;
                assert!((count - 7.0 * wi).abs() <= 1.0, "index {i}: {count} of {picks:?}");
            }
        }
        assert_eq!(systematic_resample(&[], 4, 0.0).count(), 0);
    }

    #[test]
    fn segment_length_starts_from_the_parent() {
        let s = [Pose2::new(3.0, 4.0, 0.0), Pose2::new(3.0, 6.0, 1.0)];
        assert_eq!(segment_length(Pose2::default(), &s), 7.0);
        assert_eq!(segment_length(Pose2::default(), &[]), 0.0);
    }

    #[test]
    fn mean_segment_averages_point_wise_up_to_the_shortest_track() {
        let a = [
            Pose2::new(0.0, 0.0, 3.0),
            Pose2::new(1.0, 0.0, 0.0),
            Pose2::new(2.0, 0.0, 0.0),
        ];
        let b = [Pose2::new(0.0, 2.0, -3.0), Pose2::new(1.0, 2.0, 0.0)];
        let tracks = [a.to_vec(), b.to_vec()];
        let mean = |members: &[usize]| {
            let mut m = Vec::new();
            mean_segment(&tracks, members, &vec![1.0; members.len()], &mut Vec::new(), &mut m);
            m
        };
        let m = mean(&[0, 1]);
        assert_eq!(m.len(), 2);
        assert_eq!((m[1].x, m[1].y), (1.0, 1.0));
        // Headings 3 and -3 average across the seam, to pi, not to 0.
        assert!((m[0].yaw.abs() - std::f64::consts::PI).abs() < 1e-12, "{:?}", m[0]);
        assert_eq!(mean(&[0]), a.to_vec());
    }
}
