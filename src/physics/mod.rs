//! The physics plant: a rover built from a vehicle file as a rapier3d multibody on a
//! heightfield, the "external simulator" of PAPER.md §5. It shares nothing with the internal
//! simulator but the vehicle file, the terrain and the control law, so a plan judged here is
//! judged by a different model than the one that made it.

mod ground;
mod rover;

pub use rover::steers;

use crate::control::{DriveCommand, wheel_commands};
use crate::geom::{Pose2, Shape};
use crate::plant::{Plant, PlantError, PlantState, Simulated};
use crate::scenario::{Loaded, SimulatorConfig};
use crate::sim::Failure;
use crate::sim::stuck::StuckWindow;
use crate::terrain::Terrain;
use crate::vehicle::{Geometry, VehicleSpec};
use glam::{DMat3, DQuat, DVec2};
use rapier3d::prelude::*;
use rover::Rover;
use std::sync::Arc;

/// Physics step, s: 200 Hz keeps the stiff steering servos and tyre contacts stable.
pub const STEP: f64 = 0.005;
/// Time the rover gets at the start pose, wheels braked, to settle on its springs (s); the
/// plant clock starts after it. The slowest suspension mode of the paper's vehicles decays
/// with a time constant near 0.2 s.
pub const SETTLE_SECONDS: f64 = 1.0;
/// Solver iterations per step: 2 instead of rapier's 4 costs under 1 % of path length on the
/// turn test and halves the cost of a run.
const SOLVER_ITERATIONS: usize = 2;
/// Gap left under the lowest wheel when the rover is placed, m.
const DROP_GAP: f64 = 0.005;

/// What a run needs that does not change between runs.
pub struct PhysicsPlant {
    spec: VehicleSpec,
    geometry: Geometry,
    terrain: Arc<Terrain>,
    keep_out: Arc<Vec<Shape>>,
    stuck: SimulatorConfig,
    ground: (SharedShape, Pose),
    /// tan of the roll limit and sin of the pitch limit (checked every step).
    tip: (f64, f64),
    /// The true friction of the next runs ([`Simulated::set_friction`]).
    friction: Option<f64>,
    run: Option<Run>,
}

struct Run {
    world: PhysicsWorld,
    rover: Rover,
    ground: ColliderHandle,
    hook: ground::FrictionHook,
    t: f64,
    failure: Option<Failure>,
    /// The stuck rule's current window (the internal simulator's rule).
    window: StuckWindow,
    cmd: DriveCommand,
}

impl PhysicsPlant {
    /// `vehicle` executes on the terrain and obstacles of `scenario`.
    pub fn new(vehicle: &VehicleSpec, scenario: &Loaded) -> PhysicsPlant {
        PhysicsPlant::on(
            vehicle,
            Arc::new(scenario.terrain.clone()),
            Arc::new(scenario.scenario.obstacles.keep_out.clone()),
            scenario.scenario.simulator.clone(),
        )
    }

    pub fn on(
        vehicle: &VehicleSpec,
        terrain: Arc<Terrain>,
        keep_out: Arc<Vec<Shape>>,
        stuck: SimulatorConfig,
    ) -> PhysicsPlant {
        let ground = ground::heightfield(&terrain.map);
        PhysicsPlant {
            spec: vehicle.clone(),
            geometry: vehicle.geometry(),
            terrain,
            keep_out,
            stuck,
            ground,
            tip: (
                vehicle.tip_over.max_roll_deg.to_radians().tan(),
                vehicle.tip_over.max_pitch_deg.to_radians().sin(),
            ),
            friction: None,
            run: None,
        }
    }

    /// Suspension travel of every wheel (m, + = wheel up towards the body), in vehicle-file order.
    pub fn suspension_travel(&self) -> Vec<f64> {
        let Some(run) = &self.run else { return Vec::new() };
        run.rover
            .wheels
            .iter()
            .filter_map(|w| {
                let (mb, link) = run.world.multibody_joints.get(w.knuckle)?;
                Some(mb.link(link)?.joint.coords()[2] as f64)
            })
            .collect()
    }

    /// Which wheels touch the ground, in vehicle-file order.
    pub fn wheels_in_contact(&self) -> Vec<bool> {
        let Some(run) = &self.run else { return Vec::new() };
        run.rover
            .wheels
            .iter()
            .map(|w| {
                run.world
                    .narrow_phase
                    .contact_pair(w.collider, run.ground)
                    .is_some_and(|p| p.has_any_active_contact())
            })
            .collect()
    }

    /// Mean rim speed of the wheels, m/s: what wheel encoders (a robot's odometry) report.
    pub fn wheel_speed(&self) -> f64 {
        let Some(run) = &self.run else { return 0.0 };
        let speeds: Vec<f64> = run
            .rover
            .wheels
            .iter()
            .filter_map(|w| {
                let (mb, link) = run.world.multibody_joints.get(w.wheel)?;
                let v = mb.joint_velocity(mb.link(link)?);
                Some(v[0] as f64 * run.rover.wheel_radius as f64)
            })
            .collect();
        speeds.iter().sum::<f64>() / speeds.len().max(1) as f64
    }

    /// Left and right rocker angles (rad) of a rocker-bogie vehicle.
    pub fn rocker_angles(&self) -> Option<[f64; 2]> {
        let run = self.run.as_ref()?;
        let angle = |j| {
            let (mb, link) = run.world.multibody_joints.get(j)?;
            Some(mb.link(link)?.joint.coords()[3] as f64)
        };
        let [l, r] = run.rover.rockers?;
        Some([angle(l)?, angle(r)?])
    }

    /// Chassis centre of mass in the world, m.
    pub fn chassis_position(&self) -> Option<[f64; 3]> {
        let run = self.run.as_ref()?;
        let p = run.world.bodies[run.rover.chassis].translation();
        Some([p.x as f64, p.y as f64, p.z as f64])
    }

    /// Mass carried by the springs: the chassis and the linkage, kg.
    pub fn sprung_mass(&self) -> f64 {
        let bars = if self.spec.rocker_bogie.is_some() { 4.0 } else { 0.0 };
        self.spec.body.mass + bars * rover::BAR_MASS as f64
    }

    fn apply(run: &mut Run, spec: &VehicleSpec, g: &Geometry) {
        let cmds = wheel_commands(&spec.control, g, &spec.limits, run.cmd);
        let r = run.rover.wheel_radius;
        for w in &run.rover.wheels {
            let Some(&(_, c)) = cmds.iter().find(|(role, _)| *role == w.role) else {
                continue;
            };
            if let Some((mb, link)) = run.world.multibody_joints.get_mut(w.wheel)
                && let Some(l) = mb.link_mut(link)
            {
                l.joint
                    .data
                    .set_motor_velocity(JointAxis::AngX, c.speed as f32 / r, rover::DRIVE_GAIN);
            }
            if w.steers
                && let Some((mb, link)) = run.world.multibody_joints.get_mut(w.knuckle)
                && let Some(l) = mb.link_mut(link)
            {
                l.joint.data.set_motor_position(
                    JointAxis::AngZ,
                    c.steer as f32,
                    rover::STEER_STIFFNESS,
                    rover::STEER_DAMPING,
                );
            }
        }
    }

    fn pose_of(run: &Run) -> (DVec2, f64, DMat3) {
        let b = &run.world.bodies[run.rover.chassis];
        let p = b.translation();
        let q = b.rotation();
        let q = DQuat::from_xyzw(q.x as f64, q.y as f64, q.z as f64, q.w as f64).normalize();
        let m = DMat3::from_quat(q);
        let yaw = m.x_axis.y.atan2(m.x_axis.x);
        (DVec2::new(p.x as f64, p.y as f64), yaw, m)
    }

    /// Failures after a step (the same kinds, and the same stuck rule, as the internal simulator).
    fn detect(&self, run: &mut Run) -> Option<Failure> {
        let b = &run.world.bodies[run.rover.chassis];
        let p = b.translation();
        if !(p.is_finite() && b.linvel().is_finite() && b.angvel().is_finite()) {
            return Some(Failure::NonFinite);
        }
        let (xy, _, m) = Self::pose_of(run);
        if !self.terrain.map.contains(xy.x, xy.y) {
            return Some(Failure::OutOfMap);
        }
        if crate::sim::physics::tipped(&m, self.tip.0, self.tip.1) {
            return Some(Failure::TipOver);
        }
        if let Some(pair) = run
            .world
            .narrow_phase
            .contact_pair(run.rover.chassis_collider, run.ground)
            && pair.has_any_active_contact()
        {
            return Some(Failure::RockCollision);
        }
        let (hl, hw) = (self.spec.body.length / 2.0, self.spec.body.width / 2.0);
        for (sx, sy) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
            let c = xy + (m * glam::DVec3::new(sx * hl, sy * hw, 0.0)).truncate();
            if self.keep_out.iter().any(|z| z.contains(c.x, c.y)) {
                return Some(Failure::KeepOut);
            }
        }
        let cfg = &self.stuck;
        let v = run.cmd.v;
        run.window
            .command(v.signum() * v.abs().min(self.spec.limits.max_velocity), STEP);
        let heading = m.x_axis.truncate().normalize_or_zero();
        if run
            .window
            .check(run.t, xy, heading, cfg.stuck_window, cfg.stuck_fraction)
        {
            return Some(Failure::Stuck);
        }
        None
    }

    fn step_once(&mut self) {
        let Some(mut run) = self.run.take() else { return };
        if run.failure.is_none() {
            Self::apply(&mut run, &self.spec, &self.geometry);
            let Run { world, hook, .. } = &mut run;
            world.step_with_events(hook, &());
            run.t += STEP;
            run.failure = self.detect(&mut run);
        }
        self.run = Some(run);
    }
}

impl Simulated for PhysicsPlant {
    fn set_friction(&mut self, mu: f64) {
        self.friction = Some(mu);
    }
}

impl Plant for PhysicsPlant {
    fn start(&mut self, pose: Pose2) -> Result<(), PlantError> {
        let friction = self.friction.ok_or(PlantError::NotSetUp("friction"))?;
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -crate::sim::physics::GRAVITY as f32);
        world.integration_parameters.dt = STEP as f32;
        world.integration_parameters.num_solver_iterations = SOLVER_ITERATIONS;
        let mu = friction as f32;
        let patched = !self.terrain.friction.is_uniform();
        let ground = ground::insert(&mut world, &self.ground.0, self.ground.1, mu, patched);
        // Level, at the yaw asked for, the lowest wheel just clear of the ground.
        let (s, c) = pose.yaw.sin_cos();
        let r = self.spec.wheel.radius;
        let top = self
            .spec
            .wheels
            .iter()
            .map(|w| {
                let (x, y) = (pose.x + c * w.x - s * w.y, pose.y + s * w.x + c * w.y);
                self.terrain.map.height(x, y)
            })
            .fold(f64::NEG_INFINITY, f64::max);
        let origin = Vector::new(pose.x as f32, pose.y as f32, (top + r + DROP_GAP) as f32);
        let rotation = Rotation::from_rotation_z(pose.yaw as f32);
        let rover = rover::build(&mut world, &self.spec, origin, rotation, mu);
        let hook = ground::FrictionHook {
            field: Arc::new(self.terrain.friction.clone()),
            mu,
        };
        self.run = Some(Run {
            world,
            rover,
            ground,
            hook,
            t: -SETTLE_SECONDS,
            failure: None,
            window: StuckWindow::new(DVec2::new(pose.x, pose.y), 0.0),
            cmd: DriveCommand { v: 0.0, curvature: 0.0 },
        });
        let settle = (SETTLE_SECONDS / STEP).round() as u64;
        for _ in 0..settle {
            self.step_once();
        }
        if let Some(run) = &mut self.run {
            run.t = 0.0;
            let (xy, _, _) = Self::pose_of(run);
            run.window = StuckWindow::new(xy, 0.0);
        }
        Ok(())
    }

    fn command(&mut self, cmd: DriveCommand) -> Result<(), PlantError> {
        if let Some(run) = &mut self.run {
            run.cmd = cmd;
        }
        Ok(())
    }

    fn advance(&mut self, seconds: f64) -> Result<PlantState, PlantError> {
        let steps = (seconds / STEP).round() as u64;
        for _ in 0..steps {
            self.step_once();
        }
        Ok(self.state())
    }

    fn step_seconds(&self) -> f64 {
        STEP
    }

    fn state(&self) -> PlantState {
        let Some(run) = &self.run else {
            return PlantState {
                t: 0.0,
                pose: Pose2::default(),
                speed: 0.0,
                failure: None,
                body: ([0.0; 3], [0.0, 0.0, 0.0, 1.0]),
            };
        };
        let (xy, yaw, _) = Self::pose_of(run);
        let b = &run.world.bodies[run.rover.chassis];
        let (v, p, q) = (b.linvel(), b.translation(), b.rotation());
        PlantState {
            t: run.t,
            pose: Pose2::new(xy.x, xy.y, yaw),
            speed: ((v.x * v.x + v.y * v.y) as f64).sqrt(),
            failure: run.failure,
            body: (
                [p.x as f64, p.y as f64, p.z as f64],
                [q.x as f64, q.y as f64, q.z as f64, q.w as f64],
            ),
        }
    }
}
