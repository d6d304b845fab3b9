//! Driving across a side slope, judged by the rapier3d physics plant (an engine the internal
//! simulator shares no code with). A slip law makes force from slip velocity, so under the
//! ideal model the rover creeps downhill at whatever speed carries the slope's pull; a Coulomb
//! contact holds until the friction cap. `response.lateral_hold` is the term that says so, and
//! it must not grip beyond the friction circle.

use prrt::control::DriveCommand;
use prrt::geom::Pose2;
use prrt::physics::PhysicsPlant;
use prrt::plant::{InternalPlant, Simulated};
use prrt::scenario::{SimulatorConfig, load_vehicle};
use prrt::sim::SimModel;
use prrt::terrain::Terrain;
use prrt::terrain::generate::{GeneratedTerrain, Layer, generate};
use prrt::vehicle::VehicleSpec;
use std::path::Path;
use std::sync::Arc;

/// A 12 degree incline rising along +x; the rover drives along +y across it.
fn slope() -> Arc<Terrain> {
    let map = generate(
        &GeneratedTerrain {
            size: (10.0, 14.0),
            resolution: 0.05,
            origin: (-5.0, -2.0),
            seed: Some(5),
            layers: vec![Layer::Incline {
                angle_deg: 12.0,
                direction_deg: 0.0,
            }],
        },
        1,
    );
    Arc::new(Terrain::new(map))
}

fn rover(hold: f64) -> VehicleSpec {
    let mut v = load_vehicle(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/vehicles/4wb.ron")).unwrap();
    v.response.lateral_hold = hold;
    v
}

/// Downhill drift (m, positive downhill) after 6 s across the slope at 1 m/s, and the distance
/// driven across it.
fn drift(p: &mut dyn Simulated, mu: f64) -> (f64, f64) {
    p.set_friction(mu);
    p.start(Pose2::new(0.0, 0.0, std::f64::consts::FRAC_PI_2)).unwrap();
    p.command(DriveCommand { v: 1.0, curvature: 0.0 }).unwrap();
    let s = p.advance(6.0).unwrap();
    (-s.pose.x, s.pose.y)
}

fn internal(hold: f64, mu: f64) -> f64 {
    let model = SimModel::new(&rover(hold), slope(), vec![], SimulatorConfig::default());
    let (down, across) = drift(&mut InternalPlant::new(Arc::new(model)), mu);
    if mu > 0.3 {
        assert!(across > 5.0, "hold {hold}, mu {mu}: drove {across} m across");
    }
    down
}

#[test]
fn the_lateral_hold_brings_side_slope_creep_to_the_physics_plants() {
    for mu in [0.4, 0.8] {
        let (physics, across) = drift(
            &mut PhysicsPlant::on(&rover(0.0), slope(), Arc::new(vec![]), SimulatorConfig::default()),
            mu,
        );
        assert!(across > 5.0, "the physics plant drove {across} m across");
        let (ideal, half, full) = (internal(0.0, mu), internal(0.5, mu), internal(1.0, mu));
        eprintln!("mu {mu}: physics {physics:.3} m, internal hold 0 {ideal:.3}, 0.5 {half:.3}, 1 {full:.3}");
        // Measured: the physics plant about 0.05 m, the ideal slip law about 0.83 m.
        assert!(physics.abs() < 0.15, "physics plant drift {physics}");
        assert!(ideal > 0.5, "the ideal slip law creeps ({ideal})");
        assert!(
            ideal > half && half > full,
            "more hold, less creep: {ideal} {half} {full}"
        );
        assert!(
            (full - physics).abs() < 0.2 * (ideal - physics),
            "hold 1: {full} against {physics}"
        );
    }
}

#[test]
fn the_hold_grips_no_harder_than_the_friction_circle() {
    // Below tan(12 deg) = 0.21 no contact can hold the rover on the slope: it slides away
    // with or without the hold.
    let (ideal, full) = (internal(0.0, 0.15), internal(1.0, 0.15));
    eprintln!("mu 0.15: internal hold 0 {ideal:.3} m, hold 1 {full:.3} m");
    assert!(full > 1.0 && ideal > 1.0, "slides at mu 0.15: {ideal} {full}");
}
