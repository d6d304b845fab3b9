//! Exactness of the index against a linear scan.

use super::*;
use rand::{RngExt, SeedableRng};

#[test]
fn matches_a_linear_scan_on_10k_random_nodes() {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
    let mut idx = NodeIndex::new(0.5);
    for _ in 0..10_000 {
        idx.add(Pose2::new(
            rng.random_range(0.0..50.0),
            rng.random_range(0.0..50.0),
            rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
        ));
    }
    for q in 0..500 {
        let yaw = if q % 2 == 0 {
            Some(rng.random_range(-std::f64::consts::PI..std::f64::consts::PI))
        } else {
            None
        };
        let t = Target {
            x: rng.random_range(-5.0..55.0),
            y: rng.random_range(-5.0..55.0),
            yaw,
        };
        let k = 1 + q % 7;
        let fast = idx.k_nearest(&t, k);
        let slow = idx.linear_k_nearest(&t, k);
        assert_eq!(fast.len(), slow.len());
        for (a, b) in fast.iter().zip(&slow) {
            assert!((a.1 - b.1).abs() < 1e-12, "query {q}: {fast:?} vs {slow:?}");
        }
        assert_eq!(fast[0].0, slow[0].0, "query {q}");
    }
}

#[test]
fn seam_and_far_targets_match_a_linear_scan() {
    let pi = std::f64::consts::PI;
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
    // Headings crowd the seam at +-pi, and some lie outside [-pi, pi) altogether.
    let mut idx = NodeIndex::new(0.5);
    for i in 0..3000 {
        let yaw = if i % 3 == 0 {
            rng.random_range(-4.0 * pi..4.0 * pi)
        } else {
            (pi - rng.random_range(0.0..0.3)) * if i % 2 == 0 { 1.0 } else { -1.0 }
        };
        idx.add(Pose2::new(
            rng.random_range(0.0..10.0),
            rng.random_range(0.0..10.0),
            yaw,
        ));
    }
    // A sparse tree, so that most targets are far from every node.
    let mut sparse = NodeIndex::new(0.5);
    for _ in 0..20 {
        sparse.add(Pose2::new(
            rng.random_range(0.0..10.0),
            rng.random_range(0.0..10.0),
            rng.random_range(-pi..pi),
        ));
    }
    for q in 0..2000 {
        let near_seam = (pi - rng.random_range(0.0..0.5)) * if q % 2 == 0 { 1.0 } else { -1.0 };
        let t = Target {
            x: rng.random_range(-3.0..13.0),
            y: rng.random_range(-3.0..13.0),
            yaw: Some(if q % 5 == 0 {
                rng.random_range(-7.0..7.0)
            } else {
                near_seam
            }),
        };
        for index in [&idx, &sparse] {
            let k = 1 + q % 5;
            let fast = index.k_nearest(&t, k);
            let slow = index.linear_k_nearest(&t, k);
            assert_eq!(fast.len(), slow.len(), "query {q}");
            for (a, b) in fast.iter().zip(&slow) {
                assert!((a.1 - b.1).abs() < 1e-12, "query {q}: {fast:?} vs {slow:?}");
            }
            // The one-nearest scan (no reach test, with its fallback for headings more than
            // three half-turns apart) gives the linear scan's bits.
            assert_eq!(index.nearest(&t), slow.first().copied(), "query {q}");
        }
    }
}

#[test]
fn many_equal_points_still_index() {
    let mut idx = NodeIndex::new(0.5);
    for i in 0..200 {
        idx.add(Pose2::new(1.0, 1.0, i as f64 * 0.01));
    }
    idx.add(Pose2::new(5.0, 5.0, 0.0));
    let t = Target {
        x: 4.0,
        y: 4.0,
        yaw: Some(0.0),
    };
    assert_eq!(idx.nearest(&t).unwrap().0, 200);
    assert_eq!(idx.k_nearest(&t, 3), idx.linear_k_nearest(&t, 3));
    let t = Target {
        x: 1.0,
        y: 1.0,
        yaw: Some(1.0),
    };
    assert_eq!(idx.nearest(&t).unwrap().0, 100);
}

#[test]
fn heading_gap_matches_the_wrap() {
    for k in -200..200 {
        let (a, b) = (k as f64 * 0.173, (k * 7 % 13) as f64 * 0.41 - 2.0);
        assert!((heading_gap(a, b) - wrap_angle(a - b).abs()).abs() < 1e-9, "{a} {b}");
    }
}

#[test]
fn heading_term_changes_the_answer() {
    let mut idx = NodeIndex::new(0.5);
    idx.add(Pose2::new(0.0, 0.0, 0.0));
    idx.add(Pose2::new(0.3, 0.0, 3.0));
    let t = Target {
        x: 0.3,
        y: 0.0,
        yaw: Some(0.0),
    };
    assert_eq!(idx.nearest(&t).unwrap().0, 0);
    assert_eq!(idx.nearest(&Target { yaw: None, ..t }).unwrap().0, 1);
}

/// The depth of the deepest leaf.
fn depth(idx: &NodeIndex) -> usize {
    fn walk(idx: &NodeIndex, c: u32) -> usize {
        let cell = &idx.cells[c as usize];
        if cell.is_leaf() {
            0
        } else {
            1 + walk(idx, cell.child[0]).max(walk(idx, cell.child[1]))
        }
    }
    walk(idx, 0)
}

fn assert_matches_linear(idx: &NodeIndex, t: &Target, k: usize, what: &str) {
    let slow = idx.linear_k_nearest(t, k);
    assert_eq!(idx.k_nearest(t, k), slow, "{what}: {t:?}");
    assert_eq!(idx.nearest(t), slow.first().copied(), "{what}: {t:?}");
}

#[test]
fn nodes_inserted_in_order_stay_exact_and_shallow() {
    // A tree grown along a line (the worst insertion order for a bucketed k-d tree): rebuilds
    // keep it shallow, and every answer stays the linear scan's.
    let mut idx = NodeIndex::new(0.5);
    let n = 20_000;
    for i in 0..n {
        idx.add(Pose2::new(
            i as f64 * 0.01,
            (i % 7) as f64 * 0.1,
            (i % 13) as f64 * 0.5 - 3.0,
        ));
    }
    let d = depth(&idx);
    eprintln!(
        "depth {d}, limit {}, cells {}, garbage {}",
        NodeIndex::max_depth(n),
        idx.cells.len(),
        idx.garbage
    );
    assert!(d <= NodeIndex::max_depth(n) + 1, "depth {d}");
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
    for q in 0..300 {
        let t = Target {
            x: rng.random_range(-10.0..210.0),
            y: rng.random_range(-5.0..5.0),
            yaw: (q % 2 == 0).then(|| rng.random_range(-4.0..4.0)),
        };
        assert_matches_linear(&idx, &t, 1 + q % 6, "in-order");
    }
}

#[test]
fn targets_inside_an_empty_disc_match_a_linear_scan() {
    // Nodes everywhere but inside a disc (an obstacle): targets in it are far from every node.
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(9);
    let mut idx = NodeIndex::new(0.5);
    while idx.len() < 30_000 {
        let (x, y) = (rng.random_range(0.0..40.0), rng.random_range(0.0..40.0));
        if (x - 20.0f64).hypot(y - 20.0) > 8.0 {
            idx.add(Pose2::new(x, y, rng.random_range(-3.2..3.2)));
        }
    }
    for q in 0..400 {
        let (r, a) = (rng.random_range(0.0..8.0), rng.random_range(0.0..std::f64::consts::TAU));
        let t = Target {
            x: 20.0 + r * a.cos(),
            y: 20.0 + r * a.sin(),
            yaw: (q % 3 != 0).then(|| rng.random_range(-3.2..3.2)),
        };
        assert_matches_linear(&idx, &t, 1 + q % 5, "inside the disc");
    }
}

#[test]
fn equal_distances_go_to_the_lower_id() {
    // Four nodes at the same distance from the centre, headings alike: the first added wins.
    let mut idx = NodeIndex::new(0.5);
    for (x, y) in [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)] {
        idx.add(Pose2::new(x, y, 0.0));
    }
    for _ in 0..100 {
        idx.add(Pose2::new(5.0, 5.0, 1.0));
    }
    let t = Target {
        x: 0.0,
        y: 0.0,
        yaw: Some(0.0),
    };
    assert_eq!(idx.nearest(&t).unwrap().0, 0);
    assert_matches_linear(&idx, &t, 3, "ties");
}

#[test]
fn split_points_cut_between_distinct_values() {
    // Coordinates from a few values, so that most cuts land inside a run of ties.
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(13);
    for n in 2..80 {
        for levels in [1, 2, 3, 7] {
            let mut entries: Vec<Entry> = (0..n)
                .map(|id| Entry {
                    mean: Pose2::new(rng.random_range(0..levels) as f64, 0.0, 0.0),
                    id,
                })
                .collect();
            let mut sorted: Vec<f64> = entries.iter().map(|e| e.coord(0)).collect();
            sorted.sort_by(f64::total_cmp);
            match NodeIndex::split_point(&mut entries, 0) {
                None => assert_eq!(sorted[0], sorted[n as usize - 1], "n {n}: a split exists"),
                Some(i) => {
                    let v = entries[i].coord(0);
                    assert!(i > 0, "n {n}: an empty left side");
                    assert!(entries[..i].iter().all(|e| e.coord(0) < v), "n {n}: left not below");
                    assert!(entries[i..].iter().all(|e| e.coord(0) >= v), "n {n}: right below");
                }
            }
        }
    }
}

#[test]
fn a_coarse_grid_of_repeated_nodes_matches_a_linear_scan() {
    // Nodes on a 6 x 6 grid with 8 headings, each added several times: the splits fall in runs
    // of equal coordinates on every axis.
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(12);
    let mut idx = NodeIndex::new(0.7);
    for _ in 0..3000 {
        let x = rng.random_range(0..6) as f64;
        let y = rng.random_range(0..6) as f64;
        let yaw = -std::f64::consts::PI + rng.random_range(0..8) as f64 * std::f64::consts::FRAC_PI_4;
        idx.add(Pose2::new(x, y, yaw));
    }
    for q in 0..400 {
        let t = Target {
            x: rng.random_range(-1.0..7.0),
            y: rng.random_range(-1.0..7.0),
            yaw: (q % 2 == 0).then(|| rng.random_range(-4.0..4.0)),
        };
        assert_matches_linear(&idx, &t, 1, "grid");
        assert_matches_linear(&idx, &t, 5, "grid");
    }
}

#[test]
fn f32_boxes_hold_their_points() {
    // Each bound is rounded outward: the box holds the exact coordinates, whatever the value's
    // magnitude or sign, and a value f32 holds exactly stays as it is.
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(21);
    for _ in 0..20_000 {
        let scale = 10f64.powi(rng.random_range(-3..8));
        let p = [
            rng.random_range(-1.0..1.0) * scale,
            rng.random_range(-1.0..1.0) * scale,
            rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
        ];
        let b = Aabb::outward(p, p);
        for d in 0..3 {
            assert!(f64::from(b.lo[d]) <= p[d] && p[d] <= f64::from(b.hi[d]), "{p:?} {b:?}");
            assert!(b.hi[d] <= b.lo[d].next_up(), "wider than one ulp: {p:?} {b:?}");
        }
    }
    let exact = Aabb::outward([0.5, -2.0, 0.0], [0.5, -2.0, 0.0]);
    assert_eq!((exact.lo, exact.hi), ([0.5, -2.0, 0.0], [0.5, -2.0, 0.0]));
}

#[test]
fn nodes_far_from_the_origin_match_a_linear_scan() {
    // At 1e6 m an f32 step is 6 cm, so a cell's f32 box is much looser than its points: the
    // search prunes less but must still answer exactly.
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(17);
    let mut idx = NodeIndex::new(0.5);
    for _ in 0..5000 {
        idx.add(Pose2::new(
            1e6 + rng.random_range(0.0..5.0),
            -3e6 + rng.random_range(0.0..5.0),
            rng.random_range(-3.2..3.2),
        ));
    }
    for q in 0..400 {
        let t = Target {
            x: 1e6 + rng.random_range(-1.0..6.0),
            y: -3e6 + rng.random_range(-1.0..6.0),
            yaw: (q % 2 == 0).then(|| rng.random_range(-3.2..3.2)),
        };
        assert_matches_linear(&idx, &t, 1 + q % 4, "far from the origin");
    }
}
