//! A robot over IPC as a [`Plant`]: commands go out as drive messages (clamped to the
//! vehicle's limits), the state comes from odometry, and plant time is the robot's odometry
//! time, so the same executors drive a real robot, a simulated one, or a faster-than-real-time
//! simulation. Any loss of the link fails the run with `LinkLost`; the caller then sends the
//! stop command ([`RobotPlant::stop`]).

use super::{Odometry, RobotConfig, drive_value, interrupted};
use crate::control::{DriveCommand, clamp_command};
use crate::geom::Pose2;
use crate::ipc::client::{Client, Event};
use crate::plant::{Plant, PlantState};
use crate::sim::Failure;
use crate::vehicle::Limits;
use std::time::{Duration, Instant};

pub struct RobotPlant {
    client: Client,
    cfg: RobotConfig,
    limits: Limits,
    latest: Option<Odometry>,
    /// Odometry pose at start and the plan pose it stands for.
    origin: ((f64, f64, f64), Pose2),
    t0: f64,
    /// Plant time asked for so far, s.
    t: f64,
    cmd: DriveCommand,
    /// Last command sent and the robot time it was sent at.
    sent: Option<(DriveCommand, f64)>,
    /// Why the run failed, if it did.
    pub error: Option<String>,
}

impl RobotPlant {
    /// Connect as a driver: define both messages (refusing formats that differ from a peer's)
    /// and subscribe to odometry.
    pub fn connect(central: &str, cfg: &RobotConfig, limits: Limits) -> Result<RobotPlant, String> {
        let module = format!("{}_drive", cfg.module);
        let mut client = Client::connect(central, &module, Duration::from_millis(cfg.connect_timeout_ms))
            .map_err(|e| format!("connect to central {central}: {e}"))?;
        for m in [&cfg.drive, &cfg.odometry] {
            client.define(&m.name, &m.format).map_err(|e| e.to_string())?;
        }
        client.subscribe(&cfg.odometry.name).map_err(|e| e.to_string())?;
        Ok(RobotPlant {
            client,
            cfg: cfg.clone(),
            limits,
            latest: None,
            origin: ((0.0, 0.0, 0.0), Pose2::default()),
            t0: 0.0,
            t: 0.0,
            cmd: DriveCommand { v: 0.0, curvature: 0.0 },
            sent: None,
            error: None,
        })
    }

    fn robot_time(&self) -> f64 {
        self.latest.map_or(0.0, |o| o.timestamp - self.t0)
    }

    /// Wait up to `timeout` for the next odometry message.
    fn wait_odometry(&mut self, timeout: Duration) -> Result<Odometry, String> {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.client.next_event(left).map_err(|e| e.to_string())? {
                Some(Event::Message { name, value }) if name == self.cfg.odometry.name => {
                    let o = Odometry::from_value(&value).ok_or("malformed odometry")?;
                    self.latest = Some(o);
                    return Ok(o);
                }
                Some(_) => {}
                None => return Err(format!("odometry silent for {} ms", timeout.as_millis())),
            }
        }
    }

    fn publish(&mut self, cmd: DriveCommand) -> Result<(), String> {
        let c = clamp_command(cmd, &self.limits);
        let t = self.robot_time();
        let v = drive_value(
            c.v,
            c.v * c.curvature,
            self.latest.map_or(0.0, |o| o.timestamp),
            &self.client.module,
        );
        self.client
            .publish(&self.cfg.drive.name, &v)
            .map_err(|e| e.to_string())?;
        self.sent = Some((cmd, t));
        Ok(())
    }

    fn fail(&mut self, why: String) {
        if self.error.is_none() {
            eprintln!("drive: {why}");
            self.error = Some(why);
        }
    }

    /// Send the stop command (tv = rv = 0) and close the connection.
    pub fn stop(mut self) -> Result<(), String> {
        let r = self.publish(DriveCommand { v: 0.0, curvature: 0.0 });
        let _ = self.client.close();
        r
    }
}

impl Plant for RobotPlant {
    fn start(&mut self, pose: Pose2, _friction: f64) {
        match self.wait_odometry(Duration::from_millis(self.cfg.connect_timeout_ms)) {
            Ok(o) => {
                self.origin = ((o.x, o.y, o.theta), pose);
                self.t0 = o.timestamp;
            }
            Err(e) => self.fail(format!("no odometry from the robot: {e}")),
        }
        self.t = 0.0;
    }

    /// Every control tick sends its command, changed or not: that is what feeds the robot's
    /// watchdog at the command rate.
    fn command(&mut self, cmd: DriveCommand) {
        self.cmd = cmd;
        if self.error.is_none()
            && let Err(e) = self.publish(cmd)
        {
            self.fail(e);
        }
    }

    fn advance(&mut self, seconds: f64) -> PlantState {
        self.t += seconds;
        let half = 0.5 / self.cfg.odometry_rate_hz;
        let silent = Duration::from_millis(self.cfg.odometry_timeout_ms);
        while self.error.is_none() && self.robot_time() < self.t - half {
            if interrupted() {
                self.fail("interrupted".into());
                break;
            }
            let keepalive = self.cfg.keepalive_ms as f64 / 1000.0;
            if self.sent.is_some_and(|(_, at)| self.robot_time() - at >= keepalive)
                && let Err(e) = self.publish(self.cmd)
            {
                self.fail(e);
                break;
            }
            if let Err(e) = self.wait_odometry(silent) {
                self.fail(e);
            }
        }
        self.state()
    }

    fn step_seconds(&self) -> f64 {
        0.0
    }

    fn state(&self) -> PlantState {
        let (
            (x0, y0, th0),
            Pose2 {
                x: px,
                y: py,
                yaw: pyaw,
            },
        ) = self.origin;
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
            failure: self.error.as_ref().map(|_| Failure::LinkLost),
            body: ([x, y, 0.0], q.to_array()),
        }
    }
}
