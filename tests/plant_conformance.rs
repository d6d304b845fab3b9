//! One contract every [`Plant`] keeps, checked on each: the internal simulator, the rapier3d
//! physics plant, and a robot over IPC (`prrt robot-sim` behind a loopback `prrt ipc central`,
//! driven through `RobotPlant` as `prrt drive` does).
//!
//! The contract: `start(pose)` puts the vehicle at rest at `pose` with plant time 0; `advance`
//! moves plant time on by what was asked (to the plant's step) and reports what `state` then
//! says; a straight command moves the body along its heading at about the commanded speed with
//! no failure; stopping brings it to rest; a plant that cannot be driven says so as a
//! `PlantError`, never as a vehicle failure and never by panicking.

use prrt::control::DriveCommand;
use prrt::geom::Pose2;
use prrt::plant::{InternalPlant, Plant, PlantError, Simulated};
use prrt::robot::{RobotConfig, RobotPlant};
use prrt::scenario::{Loaded, load_scenario, parse_ron};
use prrt::sim::SimModel;
use std::path::Path;
use std::process::Stdio;
use std::sync::Arc;

#[path = "common/process.rs"]
mod process;
use process::{Proc, ROOT, central_with, prrt};

fn scenario() -> Loaded {
    load_scenario(&Path::new(ROOT).join("scenarios/atrv_test1.ron")).unwrap()
}

/// Drive `plant` through the contract from `start`; `exact_clock` for plants whose time is
/// their own step count (simulators), not a robot's odometry stamps.
fn conforms(name: &str, plant: &mut dyn Plant, start: Pose2, exact_clock: bool) {
    plant.start(start).unwrap_or_else(|e| panic!("{name}: start: {e}"));
    let s0 = plant.state();
    assert!(s0.t.abs() < 0.06, "{name}: plant time at start {}", s0.t);
    assert!(
        s0.pose.distance(&start) < 0.02,
        "{name}: starts at {:?}, not {start:?}",
        s0.pose
    );
    assert!(s0.speed < 0.05 && s0.failure.is_none(), "{name}: not at rest: {s0:?}");
    let v = 0.4;
    plant.command(DriveCommand { v, curvature: 0.0 }).unwrap();
    let mut last = s0;
    for _ in 0..20 {
        let s = plant.advance(0.1).unwrap_or_else(|e| panic!("{name}: advance: {e}"));
        assert_eq!(s, plant.state(), "{name}: advance reports what state says");
        assert!(s.t > last.t, "{name}: time went from {} to {}", last.t, s.t);
        last = s;
    }
    if exact_clock {
        assert!((last.t - 2.0).abs() < 1e-6, "{name}: 20 x 0.1 s took {} s", last.t);
    } else {
        assert!((last.t - 2.0).abs() < 0.1, "{name}: 20 x 0.1 s took {} s", last.t);
    }
    assert!(last.failure.is_none(), "{name}: {:?}", last.failure);
    let (dx, dy) = (last.pose.x - start.x, last.pose.y - start.y);
    let along = dx * start.yaw.cos() + dy * start.yaw.sin();
    let across = -dx * start.yaw.sin() + dy * start.yaw.cos();
    // About v x 2 s, less the spin-up from rest.
    assert!(
        (0.55..0.85).contains(&along),
        "{name}: drove {along:.3} m along the heading"
    );
    assert!(across.abs() < 0.05, "{name}: drifted {across:.3} m sideways");
    plant.command(DriveCommand { v: 0.0, curvature: 0.0 }).unwrap();
    let stopped = plant.advance(1.5).unwrap();
    assert!(stopped.speed < 0.05, "{name}: still moving at {} m/s", stopped.speed);
    assert!(
        stopped.pose.distance(&last.pose) < 0.4,
        "{name}: coasted from {:?} to {:?}",
        last.pose,
        stopped.pose
    );
    // start resets a run.
    plant.start(start).unwrap();
    assert!(plant.state().pose.distance(&start) < 0.02, "{name}: a second start");
}

#[test]
fn the_internal_plant_conforms() {
    let l = scenario();
    let model = Arc::new(SimModel::from_loaded(&l));
    let mut p = InternalPlant::new(model);
    assert!(matches!(
        p.start(Pose2::default()),
        Err(PlantError::NotSetUp("friction"))
    ));
    p.set_friction(0.7);
    conforms("internal", &mut p, Pose2::new(0.5, 0.2, 0.3), true);
}

#[test]
fn the_physics_plant_conforms() {
    let l = scenario();
    let mut p = prrt::physics::PhysicsPlant::new(&l.vehicle, &l);
    assert!(matches!(
        p.start(Pose2::default()),
        Err(PlantError::NotSetUp("friction"))
    ));
    p.set_friction(0.7);
    conforms("physics", &mut p, Pose2::new(0.5, 0.2, 0.3), true);
}

#[test]
fn a_robot_over_a_loopback_central_conforms_and_reports_a_lost_link_as_an_error() {
    let (mut central, addr) = central_with(&[]);
    let _robot = Proc(
        prrt(&["robot-sim", "--central", &addr, "--speedup", "2"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let (cfg, _, _) = parse_ron::<RobotConfig>(&Path::new(ROOT).join("scenarios/robots/atrv_jr_ipc.ron")).unwrap();
    let limits = scenario().vehicle.limits;
    // robot-sim needs a moment to connect and define its messages.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(10);
    let mut plant = loop {
        match RobotPlant::connect(&addr, &cfg, limits) {
            Ok(p) => break p,
            Err(e) if std::time::Instant::now() > deadline => panic!("no robot: {e}"),
            Err(_) => std::thread::sleep(std::time::Duration::from_millis(100)),
        }
    };
    // The robot's odometry starts wherever it is; the plant places it at the plan's start.
    conforms("robot", &mut plant, Pose2::new(0.5, 0.2, 0.3), false);
    // The link goes: an error from the plant, not a vehicle failure, and no panic.
    let _ = central.0.kill();
    let _ = central.0.wait();
    plant.command(DriveCommand { v: 0.3, curvature: 0.0 }).ok();
    let r = plant.advance(0.5);
    assert!(r.is_err(), "advance after the central died: {r:?}");
    assert!(plant.state().failure.is_none());
}
