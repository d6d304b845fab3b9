//! The rapier3d physics plant: settles on its springs, drives straight at v*t, turns on the
//! commanded circle, slips back on a slope it cannot hold, keeps a rocker-bogie's six wheels
//! on rough ground, and repeats itself exactly.

use prrt::control::DriveCommand;
use prrt::geom::Pose2;
use prrt::physics::PhysicsPlant;
use prrt::plant::{Plant, Simulated};
use prrt::scenario::{SimulatorConfig, load_vehicle};
use prrt::sim::Failure;
use prrt::terrain::Terrain;
use prrt::terrain::generate::{GeneratedTerrain, Layer, generate};
use prrt::vehicle::VehicleSpec;
use std::path::Path;
use std::sync::Arc;

fn vehicle(name: &str) -> VehicleSpec {
    load_vehicle(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios/vehicles")
            .join(name),
    )
    .unwrap()
}

fn terrain(layers: Vec<Layer>, size: (f64, f64), origin: (f64, f64)) -> Arc<Terrain> {
    let map = generate(
        &GeneratedTerrain {
            size,
            resolution: 0.05,
            origin,
            seed: Some(3),
            layers,
        },
        1,
    );
    Arc::new(Terrain::new(map))
}

fn flat() -> Arc<Terrain> {
    terrain(vec![], (20.0, 20.0), (-5.0, -10.0))
}

fn plant(v: &VehicleSpec, t: Arc<Terrain>) -> PhysicsPlant {
    PhysicsPlant::on(v, t, Arc::new(vec![]), SimulatorConfig::default())
}

const ALL: [&str; 4] = ["4wb.ron", "6wrb.ron", "fido_like.ron", "atrv_jr.ron"];

#[test]
fn settles_statically_on_its_springs() {
    for name in ALL {
        let v = vehicle(name);
        let mut p = plant(&v, flat());
        p.set_friction(0.8);
        p.start(Pose2::new(0.0, 0.0, 0.0)).unwrap();
        let before = p.chassis_position().unwrap();
        p.command(DriveCommand { v: 0.0, curvature: 0.0 }).unwrap();
        let s = p.advance(2.0).unwrap();
        let after = p.chassis_position().unwrap();
        assert!(s.speed < 1e-3, "{name}: still moving at {} m/s", s.speed);
        let drift = (0..3).map(|i| (after[i] - before[i]).abs()).fold(0.0, f64::max);
        assert!(drift < 2e-3, "{name}: drifted {drift} m at rest");
        // Mean travel = the sprung weight shared by n springs of stiffness k.
        let travel = p.suspension_travel();
        let n = travel.len() as f64;
        let mean = travel.iter().sum::<f64>() / n;
        let want = p.sprung_mass() * 9.81 / (v.suspension.stiffness * n);
        assert!(
            (mean - want).abs() / want < 0.05,
            "{name}: travel {mean:.4} m, want {want:.4} m ({travel:?})"
        );
        assert!(
            p.wheels_in_contact().iter().all(|&c| c),
            "{name}: a wheel is in the air"
        );
    }
}

#[test]
fn drives_straight_at_v_times_t() {
    // 6WRB's paper law runs four wheels at half speed, so only vehicles whose wheels agree.
    for name in ["4wb.ron", "fido_like.ron", "atrv_jr.ron"] {
        let v = vehicle(name);
        let mut p = plant(&v, flat());
        p.set_friction(0.8);
        p.start(Pose2::new(0.0, 0.0, 0.0)).unwrap();
        let Pose2 { x: x0, y: y0, .. } = p.state().pose;
        p.command(DriveCommand { v: 1.0, curvature: 0.0 }).unwrap();
        let s = p.advance(6.0).unwrap();
        assert_eq!(s.failure, None, "{name}");
        let d = s.pose.x - x0;
        assert!((d - 6.0).abs() / 6.0 < 0.05, "{name}: covered {d:.4} m of 6 m");
        assert!((s.pose.y - y0).abs() < 0.05, "{name}: drifted sideways to {}", s.pose.y);
        assert!(s.pose.yaw.abs() < 0.02, "{name}: yawed {}", s.pose.yaw);
    }
}

#[test]
fn turns_on_the_commanded_circle() {
    let k = 0.2;
    // FIDO-like turns about its middle axle: the body centre is on the 5 m circle around (0, 5).
    let v = vehicle("fido_like.ron");
    let mut p = plant(&v, flat());
    p.set_friction(0.8);
    p.start(Pose2::new(0.0, 0.0, 0.0)).unwrap();
    p.command(DriveCommand { v: 1.0, curvature: k }).unwrap();
    let mut radii = Vec::new();
    for _ in 0..40 {
        let s = p.advance(0.25).unwrap();
        radii.push((s.pose.x.powi(2) + (s.pose.y - 5.0).powi(2)).sqrt());
    }
    let worst = radii.iter().map(|r| (r - 5.0).abs() / 5.0).fold(0.0, f64::max);
    assert!(worst < 0.05, "radius off by {:.1} % ({radii:?})", 100.0 * worst);
    let yaw = p.state().pose.yaw;
    assert!(
        yaw > 1.5 && yaw < 2.3,
        "turned {yaw} rad in 10 s at 1 m/s on R = 5 m (2 rad)"
    );
}

#[test]
fn slides_back_on_a_slope_it_cannot_hold() {
    let slope = 15.0f64;
    let t = terrain(
        vec![Layer::Incline {
            angle_deg: slope,
            direction_deg: 0.0,
        }],
        (20.0, 8.0),
        (-10.0, -4.0),
    );
    let v = vehicle("4wb.ron");
    let tan = slope.to_radians().tan();
    let mut last = f64::INFINITY;
    for mu in [1.0, 0.5, 0.2, 0.1] {
        let mut p = plant(&v, t.clone());
        p.set_friction(mu);
        p.start(Pose2::new(0.0, 0.0, 0.0)).unwrap();
        let x0 = p.state().pose.x;
        p.command(DriveCommand { v: 1.0, curvature: 0.0 }).unwrap();
        let progress = p.advance(4.0).unwrap().pose.x - x0;
        assert!(progress < last, "mu {mu}: progress {progress} not below {last}");
        if mu < tan {
            assert!(
                progress < -0.05,
                "mu {mu} < tan(slope): must slide back, got {progress}"
            );
        } else {
            assert!(progress > 2.0, "mu {mu}: must climb, got {progress}");
        }
        last = progress;
    }
}

#[test]
fn rocker_bogie_keeps_six_wheels_down_over_rough_ground() {
    let t = terrain(
        vec![Layer::Hills {
            amplitude: 0.08,
            wavelength: 1.5,
            octaves: 2,
            persistence: 0.5,
        }],
        (12.0, 8.0),
        (-2.0, -4.0),
    );
    let v = vehicle("fido_like.ron");
    let mut p = plant(&v, t);
    p.set_friction(0.8);
    p.start(Pose2::new(0.0, 0.0, 0.0)).unwrap();
    p.command(DriveCommand { v: 0.8, curvature: 0.0 }).unwrap();
    let (mut all_down, mut samples, mut max_rocker) = (0, 0, 0.0f64);
    for _ in 0..100 {
        let s = p.advance(0.08).unwrap();
        assert_eq!(s.failure, None);
        samples += 1;
        all_down += p.wheels_in_contact().iter().all(|&c| c) as usize;
        let [l, r] = p.rocker_angles().unwrap();
        // The differential: the right rocker mirrors the left.
        assert!((l + r).abs() < 2e-3, "rockers {l} and {r} are not opposite");
        max_rocker = max_rocker.max(l.abs());
    }
    assert!(max_rocker > 0.01, "the rockers never moved ({max_rocker} rad)");
    assert!(
        all_down as f64 >= 0.9 * samples as f64,
        "all six wheels down in only {all_down} of {samples} samples"
    );
}

#[test]
fn same_start_same_run() {
    let run = || {
        let mut p = plant(&vehicle("fido_like.ron"), flat());
        p.set_friction(0.6);
        p.start(Pose2::new(1.0, 0.5, 0.3)).unwrap();
        p.command(DriveCommand {
            v: 1.2,
            curvature: -0.1,
        })
        .unwrap();
        p.advance(3.0).unwrap()
    };
    assert_eq!(run(), run());
}

#[test]
fn leaving_the_map_is_a_failure() {
    let mut p = plant(&vehicle("4wb.ron"), terrain(vec![], (4.0, 4.0), (-2.0, -2.0)));
    p.set_friction(0.8);
    p.start(Pose2::new(0.0, 0.0, 0.0)).unwrap();
    p.command(DriveCommand { v: 1.5, curvature: 0.0 }).unwrap();
    assert_eq!(p.advance(3.0).unwrap().failure, Some(Failure::OutOfMap));
}
