//! The batch's integration stage, one lane loop over every body, must give each live body the
//! one-body chassis step (`physics::integrate`, the definition the batch was cut from) to the
//! bit: slow and fast turns (a half-turn past the sine series' range takes libm's, apart from
//! the loop), a non-finite step (the body fails and keeps its state), and failed bodies (left
//! as they are). The stage is called as a plain function here, so this is the baseline copy;
//! tests/sim_physics.rs compares the AVX2 and AVX-512 copies with it, body by body.

use glam::{DMat3, DQuat, DVec2, DVec3};
use prrt::scenario::{SimulatorConfig, load_vehicle};
use prrt::sim::components::Health;
use prrt::sim::lanes::{BLOCK, BodyRecords, ChassisLanes, blocks};
use prrt::sim::physics::{self, RigidState};
use prrt::sim::{Failure, SimModel};
use prrt::terrain::{Heightmap, Terrain};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::path::Path;
use std::sync::Arc;

fn model() -> SimModel {
    let vehicle = load_vehicle(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/vehicles/4wb.ron")).unwrap();
    let map = Heightmap::flat(41, 41, (0.0, 0.0), 0.25);
    SimModel::new(
        &vehicle,
        Arc::new(Terrain::new(map)),
        Vec::new(),
        SimulatorConfig::default(),
    )
}

#[test]
fn every_live_body_takes_the_one_body_step_to_the_bit() {
    let m = model();
    let (mass, inertia, dt) = (m.vehicle.mass, m.vehicle.inertia, m.config.step);
    let n = 61;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    // A batch of whole blocks, the last one part full; body i is lane i % BLOCK of block i / BLOCK.
    let mut c = vec![ChassisLanes::default(); blocks(n)];
    let mut records = vec![BodyRecords::default(); blocks(n)];
    let mut sums = Vec::new();
    for i in 0..n {
        let (block, lane) = (i / BLOCK, i % BLOCK);
        let r = |rng: &mut Xoshiro256PlusPlus, a: f64| {
            DVec3::new(
                rng.random_range(-a..a),
                rng.random_range(-a..a),
                rng.random_range(-a..a),
            )
        };
        // One body in three turns fast: up to 60 rad/s, past the series' 25 rad/s at 5 ms.
        let spin = if i % 3 == 0 { 60.0 } else { 2.0 };
        let rigid = RigidState {
            p: DVec3::new(rng.random_range(0.0..10.0), rng.random_range(0.0..10.0), 0.3),
            q: DQuat::from_euler(
                glam::EulerRot::ZYX,
                rng.random_range(-3.0..3.0),
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
            ),
            v: r(&mut rng, 2.0),
            w: r(&mut rng, spin),
        };
        c[block].set_rigid(lane, &rigid, inertia);
        c[block].alive[lane] = i % 10 != 4;
        let mut force = r(&mut rng, 400.0);
        // A force that makes the step non-finite, on a live body and a failed one.
        if i == 7 || i == 14 {
            force.x = f64::INFINITY;
        }
        let torque = r(&mut rng, 40.0);
        c[block].next.force.set(lane, force);
        c[block].next.torque.set(lane, torque);
        let mut health = Health::new(DVec2::ZERO, 0.0);
        health.odometer = 0.5 * i as f64;
        records[block].health[lane] = health;
        sums.push((force, torque));
    }
    let before = c.clone();
    let (before_records, mut r) = (records.clone(), records);
    for (c, r) in c.iter_mut().zip(r.iter_mut()) {
        prrt::sim::stages::integrate(&m, c, r);
    }
    let mut large = 0;
    for (g, &sum) in sums.iter().enumerate() {
        let (b, i) = (g / BLOCK, g % BLOCK);
        let (before, before_records, c, r) = (&before[b], &before_records[b], &c[b], &r[b]);
        let (was, health) = (before.rigid(i), before_records.health[i]);
        if !before.alive[i] {
            assert_eq!(
                (c.rigid(i), c.alive[i], r.health[i]),
                (was, false, health),
                "failed body {g}"
            );
            continue;
        }
        let want = physics::integrate(
            &was,
            &before.rotation.get(i),
            &before.inv_inertia.get(i),
            sum,
            (mass, inertia),
            dt,
        );
        large += usize::from(!physics::is_small_angle((want.w * dt).length() * 0.5));
        let finite = want.p.is_finite() && want.q.is_finite() && want.v.is_finite() && want.w.is_finite();
        if !finite {
            assert_eq!(g, 7, "only body 7's step is non-finite");
            assert_eq!((c.rigid(i), c.alive[i]), (was, false), "body {g}");
            assert_eq!(r.health[i].failure, Some(Failure::NonFinite), "body {g}");
            continue;
        }
        assert_eq!(c.rigid(i), want, "body {g}");
        let rotation = DMat3::from_quat(want.q);
        assert_eq!(c.rotation.get(i), rotation, "body {g}'s rotation");
        assert_eq!(
            c.inv_inertia.get(i),
            physics::inv_inertia_from_rotation(&rotation, inertia),
            "body {g}"
        );
        let moved = (want.p.truncate() - was.p.truncate()).length();
        assert_eq!(r.health[i].odometer, health.odometer + moved, "body {g}'s odometer");
        assert!(c.alive[i] && r.health[i].failure.is_none(), "body {g}");
    }
    assert!(large >= 5, "only {large} live bodies turned past the series' range");
}
