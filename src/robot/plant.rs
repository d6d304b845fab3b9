//! A robot over IPC as a [`Plant`]: commands go out as drive messages (clamped to the
//! vehicle's limits), the state comes from odometry, and plant time is the robot's odometry
//! time, so the same executors drive a real robot, a simulated one, or a faster-than-real-time
//! simulation. A lost link is a [`PlantError`] that ends the run; the caller then sends the
//! stop command ([`RobotPlant::stop`]).

use super::{Odometry, RobotConfig, drive_value, interrupted};
use crate::control::{DriveCommand, clamp_command};
use crate::geom::Pose2;
use crate::ipc::client::{Client, Event};
use crate::plant::{Plant, PlantError, PlantState};
use crate::vehicle::Limits;
use std::time::{Duration, Instant};

pub struct RobotPlant {
    client: Client,
    cfg: RobotConfig,
    limits: Limits,
    latest: Option<Odometry>,
    /// Odometry pose at start and the plan pose it stands for.
    origin: (Pose2, Pose2),
    t0: f64,
    /// Plant time asked for so far, s.
    t: f64,
    cmd: DriveCommand,
    /// Last command sent and the robot time it was sent at.
    sent: Option<(DriveCommand, f64)>,
}

impl RobotPlant {
    /// Connect as a driver: define both messages (refusing formats that differ from a peer's)
    /// and subscribe to odometry.
    pub fn connect(central: &str, cfg: &RobotConfig, limits: Limits) -> Result<RobotPlant, PlantError> {
        let module = format!("{}_drive", cfg.module);
        let mut client =
            Client::connect(central, &module, Duration::from_millis(cfg.connect_timeout_ms)).map_err(|source| {
                PlantError::Connect {
                    central: central.into(),
                    source,
                }
            })?;
        for m in [&cfg.drive, &cfg.odometry] {
            client.define(&m.name, &m.format)?;
        }
        client.subscribe(&cfg.odometry.name)?;
        Ok(RobotPlant {
            client,
            cfg: cfg.clone(),
            limits,
            latest: None,
            origin: (Pose2::default(), Pose2::default()),
            t0: 0.0,
            t: 0.0,
            cmd: DriveCommand { v: 0.0, curvature: 0.0 },
            sent: None,
        })
    }

    fn robot_time(&self) -> f64 {
        self.latest.map_or(0.0, |o| o.timestamp - self.t0)
    }

    /// Wait up to `timeout` for the next odometry message.
    fn wait_odometry(&mut self, timeout: Duration) -> Result<Odometry, PlantError> {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.client.next_event(left)? {
                Some(Event::Message { name, value }) if name == self.cfg.odometry.name => {
                    let o = Odometry::from_value(&value).ok_or(PlantError::MalformedOdometry)?;
                    self.latest = Some(o);
                    return Ok(o);
                }
                Some(_) => {}
                None => return Err(PlantError::Silent(timeout.as_millis())),
            }
        }
    }

    fn publish(&mut self, cmd: DriveCommand) -> Result<(), PlantError> {
        let c = clamp_command(cmd, &self.limits);
        let t = self.robot_time();
        let v = drive_value(
            c.v,
            c.v * c.curvature,
            self.latest.map_or(0.0, |o| o.timestamp),
            &self.client.module,
        );
        self.client.publish(&self.cfg.drive.name, &v)?;
        self.sent = Some((cmd, t));
        Ok(())
    }

    /// Send the stop command (tv = rv = 0) and close the connection.
    pub fn stop(mut self) -> Result<(), PlantError> {
        let r = self.publish(DriveCommand { v: 0.0, curvature: 0.0 });
        let _ = self.client.close();
        r
    }
}

impl Plant for RobotPlant {
    fn start(&mut self, pose: Pose2) -> Result<(), PlantError> {
        let o = self.wait_odometry(Duration::from_millis(self.cfg.connect_timeout_ms))?;
        self.origin = (Pose2::new(o.x, o.y, o.theta), pose);
        self.t0 = o.timestamp;
        self.t = 0.0;
        Ok(())
    }

    /// Every control tick sends its command, changed or not: that is what feeds the robot's
    /// watchdog at the command rate.
    fn command(&mut self, cmd: DriveCommand) -> Result<(), PlantError> {
        self.cmd = cmd;
        self.publish(cmd)
    }

    fn advance(&mut self, seconds: f64) -> Result<PlantState, PlantError> {
        self.t += seconds;
        let half = 0.5 / self.cfg.odometry_rate_hz;
        let silent = Duration::from_millis(self.cfg.odometry_timeout_ms);
        let keepalive = self.cfg.keepalive_ms as f64 / 1000.0;
        while self.robot_time() < self.t - half {
            if interrupted() {
                return Err(PlantError::Interrupted);
            }
            if self.sent.is_some_and(|(_, at)| self.robot_time() - at >= keepalive) {
                self.publish(self.cmd)?;
            }
            self.wait_odometry(silent)?;
        }
        Ok(self.state())
    }

    fn step_seconds(&self) -> f64 {
        0.0
    }

    fn state(&self) -> PlantState {
        let (odo0, start) = self.origin;
        let (x0, y0, th0) = (odo0.x, odo0.y, odo0.yaw);
        let (px, py, pyaw) = (start.x, start.y, start.yaw);
        let o = self.latest.unwrap_or(Odometry {
            x: x0,
            y: y0,
            theta: th0,
            tv: 0.0,
            rv: 0.0,
            acceleration: 0.0,
            timestamp: self.t0,
        });
        // Odometry relative to its start, placed at the plan's start.
        let (dx, dy) = (o.x - x0, o.y - y0);
        let (s0, c0) = (-th0).sin_cos();
        let (lx, ly) = (c0 * dx - s0 * dy, s0 * dx + c0 * dy);
        let (s, c) = pyaw.sin_cos();
        let (x, y) = (px + c * lx - s * ly, py + s * lx + c * ly);
        let yaw = crate::geom::wrap_angle(pyaw + o.theta - th0);
        let q = glam::DQuat::from_rotation_z(yaw);
        PlantState {
            t: self.robot_time(),
            pose: Pose2::new(x, y, yaw),
            speed: o.tv.abs(),
            failure: None,
            body: ([x, y, 0.0], q.to_array()),
        }
    }
}
