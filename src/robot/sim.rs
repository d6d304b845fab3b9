//! `prrt robot-sim`: a simulated ATRV-Jr module. The physics plant drives on the commands it
//! receives and publishes odometry at the configured rate, in real time (or `speedup` times
//! faster). It stops when commanded tv = rv = 0, when no command came for the watchdog time,
//! and at once when a module disconnects while it moves (a dead driver cannot send the stop).

use super::{Odometry, RobotConfig, interrupted, parse_drive};
use crate::control::DriveCommand;
use crate::geom::{Pose2, Shape};
use crate::ipc::DISCONNECT_NOTIFY;
use crate::ipc::client::{Client, Event};
use crate::physics::PhysicsPlant;
use crate::plant::{Plant, Simulated};
use crate::scenario::SimulatorConfig;
use crate::terrain::Terrain;
use crate::vehicle::VehicleSpec;
use std::sync::Arc;
use std::time::{Duration, Instant};

pub struct SimOptions {
    pub central: String,
    pub config: RobotConfig,
    pub vehicle: VehicleSpec,
    pub terrain: Arc<Terrain>,
    pub keep_out: Arc<Vec<Shape>>,
    pub start: Pose2,
    pub friction: f64,
    pub speedup: f64,
    /// Stop after this much robot time, s (tests); `None` = until interrupted.
    pub duration: Option<f64>,
}

/// Robot time between polls of the link, s: a stop takes effect within this.
const POLL: f64 = 0.01;

const STOP: DriveCommand = DriveCommand { v: 0.0, curvature: 0.0 };

pub fn run_robot_sim(o: SimOptions) -> Result<(), String> {
    let cfg = &o.config;
    let module = format!("{}_robot_sim", cfg.module);
    let mut c = Client::connect(&o.central, &module, Duration::from_millis(cfg.connect_timeout_ms))
        .map_err(|e| format!("connect to central {}: {e}", o.central))?;
    for m in [&cfg.drive, &cfg.odometry] {
        c.define(&m.name, &m.format).map_err(|e| e.to_string())?;
    }
    c.subscribe(&cfg.drive.name).map_err(|e| e.to_string())?;
    c.subscribe(DISCONNECT_NOTIFY).map_err(|e| e.to_string())?;
    let mut plant = PhysicsPlant::on(
        &o.vehicle,
        o.terrain.clone(),
        o.keep_out.clone(),
        SimulatorConfig::default(),
    );
    plant.set_friction(o.friction);
    plant.start(o.start).map_err(|e| e.to_string())?;
    let period = 1.0 / cfg.odometry_rate_hz;
    let watchdog = cfg.watchdog_ms as f64 / 1000.0;
    let (mut t, mut next_odometry, mut last_cmd) = (0.0f64, 0.0f64, f64::NEG_INFINITY);
    let mut cmd = STOP;
    let mut prev: Option<Odometry> = None;
    let mut wall0 = Instant::now();
    eprintln!(
        "robot-sim: {} on {}, {}x real time",
        o.vehicle.name, o.central, o.speedup
    );
    loop {
        if interrupted() || o.duration.is_some_and(|d| t >= d) {
            break;
        }
        if t >= next_odometry - 1e-9 {
            let s = plant.state();
            // Like a real base: speed from the wheel encoders, pose from (perfect) localisation.
            let tv = plant.wheel_speed();
            let (rv, acc) = prev.map_or((0.0, 0.0), |p| {
                let dt = (t - p.timestamp).max(1e-9);
                (crate::geom::wrap_angle(s.pose.yaw - p.theta) / dt, (tv - p.tv) / dt)
            });
            let odo = Odometry {
                x: s.pose.x,
                y: s.pose.y,
                theta: s.pose.yaw,
                tv,
                rv,
                acceleration: acc,
                timestamp: t,
            };
            c.publish(&cfg.odometry.name, &odo.to_value(&module))
                .map_err(|e| e.to_string())?;
            prev = Some(odo);
            next_odometry += period;
        }
        // Listen until the wall time of the next step. A robot that fell behind (a loaded
        // machine) slows down instead of racing to catch up: robot time never outruns what
        // it can hear.
        let mut due = wall0 + Duration::from_secs_f64((t + POLL) / o.speedup);
        let now = Instant::now();
        if now > due + Duration::from_secs_f64(2.0 * POLL / o.speedup) {
            wall0 += now - due;
            due = now;
        }
        loop {
            let left = due.saturating_duration_since(Instant::now());
            let event = match c.next_event(left) {
                Ok(e) => e,
                Err(e) => {
                    // No central, no driver: stop where we are and say why.
                    plant.command(STOP).map_err(|e| e.to_string())?;
                    plant.advance(POLL).map_err(|e| e.to_string())?;
                    return Err(format!("lost central ({e}); the robot is stopped"));
                }
            };
            match event {
                Some(Event::Message { name, value }) if name == cfg.drive.name => {
                    if let Some((tv, rv)) = parse_drive(&value) {
                        cmd = if tv.abs() > 1e-6 {
                            DriveCommand {
                                v: tv,
                                curvature: rv / tv,
                            }
                        } else {
                            STOP
                        };
                        last_cmd = t;
                    }
                }
                Some(Event::Message { name, value }) if name == DISCONNECT_NOTIFY => {
                    if cmd != STOP {
                        eprintln!("robot-sim: {value:?} disconnected while driving: stopping");
                        cmd = STOP;
                    }
                }
                Some(_) => {}
                None => break,
            }
        }
        if t - last_cmd > watchdog && cmd != STOP {
            eprintln!(
                "robot-sim: no command for {} ms (last at t = {last_cmd:.3} s): stopping at t = {t:.3} s",
                cfg.watchdog_ms
            );
            cmd = STOP;
        }
        plant.command(cmd).map_err(|e| e.to_string())?;
        plant.advance(POLL).map_err(|e| e.to_string())?;
        t += POLL;
    }
    let _ = c.close();
    Ok(())
}
