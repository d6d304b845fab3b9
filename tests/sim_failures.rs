//! The simulator's failure checks as one vectorised pass over a batch must give, body by body,
//! the verdict of the plain reading of ALGORITHM.md §3: leaving the map, then tip-over, then
//! the chassis underside corner by corner (terrain before keep-out zones at each corner), then
//! the stuck rule. The reference below is that reading, one body at a time.

use glam::{DQuat, DVec2, DVec3};
use prrt::control::DriveCommand;
use prrt::geom::Shape;
use prrt::scenario::{SimulatorConfig, load_vehicle};
use prrt::sim::components::Health;
use prrt::sim::lanes::{BLOCK, BodyRecords, BodyTerms, ChassisLanes, blocks};
use prrt::sim::physics::{self, RigidState};
use prrt::sim::stages::simd::{self, Simd};
use prrt::sim::{Failure, SimModel};
use prrt::terrain::generate::stamp_rocks;
use prrt::terrain::{Heightmap, Rock, Terrain};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::path::Path;
use std::sync::Arc;

fn model() -> SimModel {
    let vehicle = load_vehicle(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/vehicles/4wb.ron")).unwrap();
    let mut map = Heightmap::flat(161, 161, (0.0, 0.0), 0.05);
    let rocks: Vec<Rock> = (0..12)
        .map(|k| Rock {
            x: 0.6 + 0.65 * k as f64,
            y: 0.5 + (k * 37 % 70) as f64 * 0.1,
            diameter: 0.6,
            height: 0.1 + 0.05 * (k % 6) as f64,
        })
        .collect();
    stamp_rocks(&mut map, &rocks);
    let zones = vec![
        Shape::Disc {
            center: (2.0, 2.0),
            radius: 0.8,
        },
        Shape::Polygon {
            points: vec![(5.0, 4.5), (7.0, 5.0), (5.5, 6.5)],
        },
    ];
    SimModel::new(&vehicle, Arc::new(Terrain::new(map)), zones, SimulatorConfig::default())
}

/// ALGORITHM.md §3 for one body, as the simulator read it before its checks were batched.
fn reference(m: &SimModel, p: DVec3, q: DQuat, health: &mut Health, cmd: DriveCommand, t: f64, collide: bool) {
    let v = &m.vehicle;
    let dt = m.config.step;
    let capped = cmd.v.signum() * cmd.v.abs().min(v.limits.max_velocity);
    health.commanded += capped.abs() * dt;
    health.window.command(capped, dt);
    health.steps += 1;
    let rotation = glam::DMat3::from_quat(q);
    let map = &m.terrain.map;
    health.failure = (|| {
        if !map.contains(p.x, p.y) {
            return Some(Failure::OutOfMap);
        }
        if physics::tipped(&rotation, v.tan_max_roll, v.sin_max_pitch) {
            return Some(Failure::TipOver);
        }
        let corners: &[(f64, f64)] = if collide {
            &[(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
        } else {
            &[]
        };
        for &(sx, sy) in corners {
            let corner = p + rotation * DVec3::new(sx * v.half_length, sy * v.half_width, v.underside);
            if corner.z < map.height(corner.x, corner.y) {
                return Some(Failure::RockCollision);
            }
            if m.keep_out.iter().any(|z| z.contains(corner.x, corner.y)) {
                return Some(Failure::KeepOut);
            }
        }
        let cfg = &m.config;
        let heading = rotation.x_axis.truncate().normalize_or_zero();
        health
            .window
            .check(t, p.truncate(), heading, cfg.stuck_window, cfg.stuck_fraction)
            .then_some(Failure::Stuck)
    })();
}

/// Whether some corner of the body is under the terrain and some corner in a keep-out zone.
fn both_hit(m: &SimModel, p: DVec3, q: DQuat) -> bool {
    let v = &m.vehicle;
    let corners = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
        .map(|(sx, sy)| p + q * DVec3::new(sx * v.half_length, sy * v.half_width, v.underside));
    corners.iter().any(|c| c.z < m.terrain.map.height(c.x, c.y))
        && corners.iter().any(|c| m.keep_out.iter().any(|z| z.contains(c.x, c.y)))
}

#[test]
fn the_batched_checks_give_every_body_the_plain_verdict_in_either_copy() {
    let m = model();
    let n = 1500;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let inertia = m.vehicle.inertia;
    // Whole blocks; body i is lane i % BLOCK of block i / BLOCK.
    let mut chassis = vec![ChassisLanes::default(); blocks(n)];
    let mut terms = vec![BodyTerms::default(); blocks(n)];
    let mut records = vec![BodyRecords::default(); blocks(n)];
    let t = m.config.stuck_window;
    let mut poses = Vec::new();
    for i in 0..n {
        // Centres over the map and a little beyond it, heights around the chassis' ride height,
        // any heading, and a third of the bodies rolled and pitched up to 50 degrees.
        let (x, y) = (rng.random_range(-0.4..8.4), rng.random_range(-0.4..8.4));
        let ride = -m.vehicle.underside + m.terrain.map.height(x, y);
        let z = ride + rng.random_range(-0.15..0.35);
        let tilt = if i % 3 == 0 { 50f64.to_radians() } else { 0.0 };
        let q = DQuat::from_euler(
            glam::EulerRot::ZYX,
            rng.random_range(-3.2..3.2),
            rng.random_range(-tilt..=tilt),
            rng.random_range(-tilt..=tilt),
        );
        let p = DVec3::new(x, y, z);
        let rigid = RigidState {
            p,
            q,
            v: DVec3::ZERO,
            w: DVec3::ZERO,
        };
        let (b, l) = (i / BLOCK, i % BLOCK);
        chassis[b].set_rigid(l, &rigid, inertia);
        chassis[b].alive[l] = i % 50 != 7;
        terms[b].command[l] = DriveCommand {
            v: if i % 4 == 0 { 0.0 } else { 0.5 },
            curvature: 0.0,
        };
        // Half the windows are judged now, some with progress made, some without.
        let mut health = Health::new(p.truncate() - DVec2::new(0.3 * (i % 2) as f64, 0.0), 0.0);
        health.window.commanded = 0.2 * (i % 3) as f64;
        if i % 2 == 1 {
            health.window.start = 0.5 * t;
        }
        records[b].health[l] = health;
        poses.push((p, q));
    }
    assert!(
        poses.iter().filter(|(p, q)| both_hit(&m, *p, *q)).count() >= 5,
        "too few bodies meet the terrain and a keep-out zone at once to test their order"
    );
    for collide in [true, false] {
        let mut seen = std::collections::BTreeMap::new();
        for level in Simd::ALL.into_iter().filter(|&l| l <= simd::available()) {
            let (mut c, mut r) = (chassis.clone(), records.clone());
            simd::limit(level);
            for ((c, terms), r) in c.iter_mut().zip(&terms).zip(r.iter_mut()) {
                prrt::sim::stages::detect(&m, c, terms, r, t, collide);
            }
            simd::limit(Simd::Avx512);
            for (g, &(p, q)) in poses.iter().enumerate() {
                let (b, i) = (g / BLOCK, g % BLOCK);
                let (c, r, chassis, terms) = (&c[b], &r[b], &chassis[b], &terms[b]);
                let mut want = records[b].health[i];
                if chassis.alive[i] {
                    reference(&m, p, q, &mut want, terms.command[i], t, collide);
                }
                assert_eq!(r.health[i], want, "body {g}, collide {collide}, {}", level.name());
                assert_eq!(c.alive[i], chassis.alive[i] && want.failure.is_none(), "body {g}");
                if chassis.alive[i] {
                    *seen.entry(format!("{:?}", want.failure)).or_insert(0) += 1;
                }
            }
        }
        // Every verdict occurs, so each comparison above could have failed.
        let kinds: &[&str] = if collide {
            &[
                "None",
                "Some(OutOfMap)",
                "Some(TipOver)",
                "Some(RockCollision)",
                "Some(KeepOut)",
                "Some(Stuck)",
            ]
        } else {
            &["None", "Some(OutOfMap)", "Some(TipOver)", "Some(Stuck)"]
        };
        for kind in kinds {
            assert!(
                seen.get(*kind).copied().unwrap_or(0) >= 4,
                "collide {collide}: {kind} in {seen:?}"
            );
        }
    }
}
