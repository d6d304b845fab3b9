//! The ATRV-Jr bridge: the locomotor messages (names and formats from
//! `scenarios/robots/atrv_jr_ipc.ron`), a simulated robot module for `prrt robot-sim`, and the
//! IPC robot as a [`crate::plant::Plant`] for `prrt drive`.

mod plant;
mod sim;

pub use plant::RobotPlant;

/// Where robot-sim drives without a scenario: 60 m x 60 m of flat ground centred on the origin.
pub fn flat_ground() -> crate::terrain::Terrain {
    let g = crate::terrain::generate::GeneratedTerrain {
        size: (60.0, 60.0),
        resolution: 0.1,
        origin: (-30.0, -30.0),
        seed: None,
        layers: vec![],
    };
    crate::terrain::Terrain::new(crate::terrain::generate::generate(&g, 1))
}
pub use sim::{SimOptions, run_robot_sim};

use crate::ipc::{Format, Value};
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};

/// One message: its name and user format.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MessageConfig {
    pub name: String,
    pub format: String,
}

/// `scenarios/robots/*.ron`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename = "Robot")]
pub struct RobotConfig {
    pub module: String,
    pub drive: MessageConfig,
    pub odometry: MessageConfig,
    pub odometry_rate_hz: f64,
    pub watchdog_ms: u64,
    pub odometry_timeout_ms: u64,
    pub keepalive_ms: u64,
    pub connect_timeout_ms: u64,
    /// Vehicle file of the simulated robot, relative to the config.
    pub vehicle: String,
}

/// The shipped robot config, relative to the repository root.
pub const DEFAULT_CONFIG: &str = "scenarios/robots/atrv_jr_ipc.ron";

impl RobotConfig {
    /// Read and validate a robot config: every problem with its line:column and field.
    pub fn load(path: &std::path::Path) -> Result<RobotConfig, crate::diag::Diagnostics> {
        let (cfg, _, fields) = crate::scenario::parse_ron::<RobotConfig>(path)?;
        let mut c = crate::diag::Checker::new(path, &fields);
        for (field, why) in cfg.check() {
            c.error(&field, why);
        }
        c.finish().into_result(cfg)
    }

    /// Problems with the config, each naming its field.
    pub fn check(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        for (field, m, n) in [("drive", &self.drive, 4), ("odometry", &self.odometry, 8)] {
            match Format::parse(&m.format) {
                Ok(Format::Struct(f)) if f.len() == n => {}
                Ok(_) => out.push((
                    format!("{field}.format"),
                    format!("expected a struct of {n} fields, got `{}`", m.format),
                )),
                Err(e) => out.push((format!("{field}.format"), e.to_string())),
            }
            if m.name.is_empty() {
                out.push((format!("{field}.name"), "expected a message name".into()));
            }
        }
        if !(self.odometry_rate_hz.is_finite() && self.odometry_rate_hz > 0.0 && self.odometry_rate_hz <= 1000.0) {
            out.push((
                "odometry_rate_hz".into(),
                format!(
                    "expected a rate in (0, 1000] Hz, got {}",
                    crate::diag::num(self.odometry_rate_hz)
                ),
            ));
        }
        for (f, v) in [
            ("watchdog_ms", self.watchdog_ms),
            ("odometry_timeout_ms", self.odometry_timeout_ms),
            ("keepalive_ms", self.keepalive_ms),
            ("connect_timeout_ms", self.connect_timeout_ms),
        ] {
            if v == 0 {
                out.push((f.into(), "expected a time > 0 ms".into()));
            }
        }
        // The driver resends on odometry receipt, so its longest silence is the keepalive plus
        // one odometry period; the robot's watchdog must wait longer than that.
        let period_ms = 1000.0 / self.odometry_rate_hz;
        if period_ms.is_finite() && self.keepalive_ms as f64 + period_ms >= self.watchdog_ms as f64 {
            out.push((
                "keepalive_ms".into(),
                format!(
                    "expected keepalive_ms + one odometry period ({period_ms:.0} ms) below watchdog_ms ({}), got {}",
                    self.watchdog_ms, self.keepalive_ms
                ),
            ));
        }
        out
    }
}

/// A drive command: (tv m/s, rv rad/s, timestamp s, host).
pub fn drive_value(tv: f64, rv: f64, t: f64, host: &str) -> Value {
    Value::Struct(vec![
        Value::Double(tv),
        Value::Double(rv),
        Value::Double(t),
        Value::Str(host.into()),
    ])
}

/// (tv, rv) of a drive command value.
pub fn parse_drive(v: &Value) -> Option<(f64, f64)> {
    match v {
        Value::Struct(f) => match (f.first(), f.get(1)) {
            (Some(Value::Double(tv)), Some(Value::Double(rv))) => Some((*tv, *rv)),
            _ => None,
        },
        _ => None,
    }
}

/// Odometry: (x, y, theta, tv, rv, acceleration, timestamp).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Odometry {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
    pub tv: f64,
    pub rv: f64,
    pub acceleration: f64,
    pub timestamp: f64,
}

impl Odometry {
    pub fn to_value(self, host: &str) -> Value {
        Value::Struct(
            [
                self.x,
                self.y,
                self.theta,
                self.tv,
                self.rv,
                self.acceleration,
                self.timestamp,
            ]
            .iter()
            .map(|&d| Value::Double(d))
            .chain([Value::Str(host.into())])
            .collect(),
        )
    }
    pub fn from_value(v: &Value) -> Option<Odometry> {
        let Value::Struct(f) = v else { return None };
        let d = |i: usize| match f.get(i) {
            Some(Value::Double(x)) => Some(*x),
            _ => None,
        };
        Some(Odometry {
            x: d(0)?,
            y: d(1)?,
            theta: d(2)?,
            tv: d(3)?,
            rv: d(4)?,
            acceleration: d(5)?,
            timestamp: d(6)?,
        })
    }
}

/// Set by SIGINT / SIGTERM: every loop that drives a robot checks it and stops the robot.
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    INTERRUPTED.store(true, Ordering::SeqCst);
}

/// Route Ctrl-C and SIGTERM to [`INTERRUPTED`] instead of killing the process, so the robot
/// gets its stop command.
pub fn catch_interrupts() {
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, on_signal as *const () as libc::sighandler_t);
        libc::signal(libc::SIGTERM, on_signal as *const () as libc::sighandler_t);
    }
}

pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}
