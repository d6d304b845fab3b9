//! `prrt ipc central`, `prrt robot-sim` and `prrt drive`: the ATRV-Jr bridge over CMU IPC.

use crate::exec::{ExecOverrides, Executor};
use crate::geom::Pose2;
use crate::ipc::central::{Central, CentralConfig};
use crate::planner::Plan;
use crate::plant::Plant;
use crate::robot::{RobotConfig, RobotPlant, SimOptions, catch_interrupts, run_robot_sim};
use crate::scenario::load_vehicle;
use crate::source::write_atomic;
use clap::Subcommand;
use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

#[derive(Subcommand, Debug)]
pub enum IpcCommand {
    /// Run a central (the IPC server every module connects to).
    Central {
        /// TCP port to listen on (1381 is IPC's own default, as CENTRALHOST assumes).
        #[arg(long, default_value_t = 1381)]
        port: u16,
        /// Address to listen on.
        #[arg(long, default_value = "0.0.0.0")]
        bind: String,
        /// Largest frame (class plus message data) accepted, bytes.
        #[arg(long, default_value_t = crate::ipc::DEFAULT_MAX_FRAME)]
        max_frame: usize,
        /// Log module connects and disconnects too.
        #[arg(long)]
        verbose: bool,
        /// Most connections at once; when full, a newcomer replaces the oldest connection that
        /// never sent its connect request, else it is refused.
        #[arg(long, default_value_t = 256)]
        max_connections: usize,
        /// Seconds a new connection has to send its connect request, and a begun frame to
        /// arrive whole; slower peers are dropped and logged.
        #[arg(long, default_value_t = 10.0, allow_hyphen_values = true)]
        handshake_timeout: f64,
    },
    /// Check a central (the stock CMU one or ours): its version, the built-ins stock C modules
    /// need, the broadcast list, the robot's messages and their formats, and one message sent
    /// through it and back. Exits 1 when prrt's traffic cannot run through it as configured.
    Probe {
        /// Central as HOST[:PORT] (default: $CENTRALHOST, else localhost:1381).
        #[arg(long)]
        central: Option<String>,
        /// Robot config whose messages to check (default: the shipped scenarios/robots/atrv_jr_ipc.ron, built into prrt).
        #[arg(long)]
        config: Option<PathBuf>,
    },
}

/// Where central is: `--central`, else `CENTRALHOST`, else localhost (port 1381 by default).
fn central_of(arg: &Option<String>) -> String {
    arg.clone()
        .or_else(|| std::env::var("CENTRALHOST").ok())
        .unwrap_or_else(|| "localhost".into())
}

pub(super) fn load_config(path: &Option<PathBuf>) -> super::CliResult<(PathBuf, RobotConfig)> {
    let path = path
        .clone()
        .unwrap_or_else(|| crate::source::shipped(crate::robot::DEFAULT_CONFIG));
    let cfg = RobotConfig::load(&path)?;
    Ok((path, cfg))
}

pub fn run_ipc(cmd: IpcCommand) -> super::CliResult {
    match cmd {
        IpcCommand::Probe { central, config } => {
            let (_, cfg) = load_config(&config)?;
            let central = central_of(&central);
            let messages = [
                (cfg.drive.name.as_str(), cfg.drive.format.as_str()),
                (cfg.odometry.name.as_str(), cfg.odometry.format.as_str()),
            ];
            let timeout = std::time::Duration::from_millis(cfg.connect_timeout_ms);
            match crate::ipc::probe::probe(&central, &format!("{}_probe", cfg.module), &messages, timeout) {
                Ok(p) => {
                    print!("{}", p.text);
                    if p.ok {
                        Ok(())
                    } else {
                        Err(super::CliError::unsuccessful(""))
                    }
                }
                Err(e) => Err(super::CliError::unsuccessful(format!(
                    "error: probe of central {central}: {e}"
                ))),
            }
        }
        IpcCommand::Central {
            port,
            bind,
            max_frame,
            verbose,
            max_connections,
            handshake_timeout,
        } => {
            super::count_in("--max-connections", max_connections, 1, 65_536)?;
            super::count_in("--max-frame", max_frame, 64, 1 << 30)?;
            if !(handshake_timeout.is_finite() && handshake_timeout > 0.0 && handshake_timeout <= 3600.0) {
                return Err(super::bad_arg(
                    "--handshake-timeout",
                    format!("expected seconds in (0, 3600], got {handshake_timeout}"),
                ));
            }
            let listener = match std::net::TcpListener::bind((bind.as_str(), port)) {
                Ok(l) => l,
                Err(e) => return Err(super::bad_arg("--port", format!("cannot listen on {bind}:{port}: {e}"))),
            };
            let addr = listener
                .local_addr()
                .map_or(format!("{bind}:{port}"), |a| a.to_string());
            println!("central listening on {addr}");
            let _ = std::io::Write::flush(&mut std::io::stdout());
            let config = CentralConfig {
                max_frame,
                verbose,
                max_connections,
                handshake_timeout: std::time::Duration::from_secs_f64(handshake_timeout),
            };
            Central::new(config)
                .serve(listener)
                .map_err(|e| super::CliError::unsuccessful(format!("error: central: {e}")))
        }
    }
}

#[derive(clap::Args, Debug)]
pub struct SimArgs {
    /// Central as HOST[:PORT] (default: $CENTRALHOST, else localhost:1381).
    #[arg(long)]
    pub central: Option<String>,
    /// Robot config (default: the shipped scenarios/robots/atrv_jr_ipc.ron, built into prrt).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Vehicle file (default: the config's, the ATRV-Jr).
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Scenario whose terrain, obstacles and start the robot uses (default: flat ground, at the
    /// origin).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// True friction of the ground.
    #[arg(long, default_value_t = 0.8, allow_hyphen_values = true)]
    pub friction: f64,
    /// Run this many times faster than real time (0.001 to 1000).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub speedup: f64,
    /// Stop after this much robot time, s (default: until Ctrl-C).
    #[arg(long, allow_hyphen_values = true)]
    pub duration: Option<f64>,
}

pub fn run_sim(a: SimArgs) -> super::CliResult {
    catch_interrupts();
    if let Some(d) = a.duration {
        super::flag_in("--duration", d, 1e-3, 1e6, "a robot time, s,")?;
    }
    // The robot polls its link every 10 ms of robot time: slower than 1/1000 of real time or
    // faster than 1000x, the wall-clock step leaves the range a machine can keep.
    if !(a.speedup.is_finite() && (1e-3..=1e3).contains(&a.speedup)) {
        return Err(super::bad_arg(
            "--speedup",
            format!("expected a factor in [0.001, 1000], got {:?}", a.speedup),
        ));
    }
    super::friction_flag("--friction", a.friction)?;
    let (cfg_path, cfg) = load_config(&a.config)?;
    let vpath = a
        .vehicle
        .clone()
        .unwrap_or_else(|| crate::source::resolve(&cfg_path, &cfg.vehicle));
    let vehicle = load_vehicle(&vpath)?;
    let (terrain, keep_out, start) = match &a.scenario {
        Some(p) => {
            let l = crate::scenario::load_scenario(p)?;
            let s = l.scenario.start;
            (l.terrain, l.scenario.obstacles.keep_out, Pose2::new(s.x, s.y, s.yaw))
        }
        None => (crate::robot::flat_ground(), vec![], Pose2::default()),
    };
    let opts = SimOptions {
        central: central_of(&a.central),
        config: cfg,
        vehicle,
        terrain: Arc::new(terrain),
        keep_out: Arc::new(keep_out),
        start,
        friction: a.friction,
        speedup: a.speedup,
        duration: a.duration,
    };
    run_robot_sim(opts).map_err(|e| super::CliError::unsuccessful(format!("error: robot-sim: {e}")))
}

#[derive(clap::Args, Debug)]
pub struct DriveArgs {
    /// Plan file written by `prrt plan --out`.
    pub plan: PathBuf,
    /// Central as HOST[:PORT] (default: $CENTRALHOST, else localhost:1381).
    #[arg(long)]
    pub central: Option<String>,
    /// How to execute the plan on the robot.
    #[arg(long, value_enum, default_value = "open-loop")]
    pub mode: crate::scenario::ExecMode,
    /// Robot config (default: the shipped scenarios/robots/atrv_jr_ipc.ron, built into prrt).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Scenario the plan was made for (default: the one recorded in the plan): the vehicle
    /// limits commands are clamped to, and the pure-pursuit settings.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Drive a plan made for another scenario than `--scenario`.
    #[arg(long)]
    pub any_scenario: bool,
    /// Write the §V report (Markdown) here.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the execution log (commands and odometry, docs/EXECUTION_LOG.md) here.
    #[arg(long)]
    pub log: Option<PathBuf>,
}

pub fn run_drive(a: DriveArgs) -> super::CliResult {
    catch_interrupts();
    super::writable("--out", a.out.as_deref())?;
    super::writable("--log", a.log.as_deref())?;
    let (plan, loaded) = super::load_plan(&a.plan, &a.scenario, a.any_scenario)?;
    let (_, cfg) = load_config(&a.config)?;
    let overrides = ExecOverrides {
        mode: Some(a.mode),
        ..Default::default()
    };
    let executor = Executor::resolve(&loaded.scenario.execution, &loaded.vehicle, overrides)
        .map_err(|(field, why)| super::bad_arg(&field, why))?;
    let central = central_of(&a.central);
    let plant = RobotPlant::connect(&central, &cfg, loaded.vehicle.limits)
        .map_err(|e| super::CliError::unsuccessful(format!("error: drive: {e}")))?;
    let (plant, r) = executor.run(plant, &plan);
    let (e, failed) = match r {
        Ok(e) => (e, None),
        Err(a) => (a.partial, Some(a.error.to_string())),
    };
    let stopped = plant.state().pose;
    if let Err(err) = plant.stop() {
        eprintln!("error: drive: could not send the stop command: {err}");
    }
    let text = report(&a.plan, &plan, stopped, e.endpoint_error, failed.as_deref());
    print!("{text}");
    if let Some(path) = &a.log {
        // Even a drive cut short is data: the log holds what was measured up to the cut.
        let meta = vec![
            ("vehicle".to_owned(), loaded.vehicle.name.clone()),
            ("plant".to_owned(), format!("robot over IPC at {central}")),
            ("friction".to_owned(), "unknown".to_owned()),
            ("scenario".to_owned(), loaded.path.display().to_string()),
        ];
        write_atomic(path, crate::exec::log::Log::of(&e, meta).to_csv().as_bytes())
            .map_err(|err| super::CliError::unsuccessful(format!("error: cannot write {}: {err}", path.display())))?;
    }
    if let Some(out) = &a.out
        && let Err(err) = write_atomic(out, text.as_bytes())
    {
        return Err(super::bad_arg(
            "--out",
            format!("cannot write {}: {err}", out.display()),
        ));
    }
    match failed {
        Some(why) => Err(super::CliError::unsuccessful(format!("error: drive: {why}"))),
        None => Ok(()),
    }
}

/// The paper's §V table row for one drive.
fn report(path: &Path, plan: &Plan, reached: Pose2, error: f64, failed: Option<&str>) -> String {
    let end = plan.end();
    let build = plan
        .timing
        .as_ref()
        .map_or("n/a (plan made without --timing)".into(), |t| {
            format!("{:.6} s", t.build_seconds)
        });
    let mut s = String::new();
    let _ = writeln!(s, "# Drive over IPC: {}\n", path.display());
    let _ = writeln!(
        s,
        "| path build time | path length | planned end (x, y) | reached (x, y) | endpoint error |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    let _ = writeln!(
        s,
        "| {build} | {:.5} m | ({:.5}, {:.5}) | ({:.5}, {:.5}) | {error:.6} m |",
        plan.path_length, end.x, end.y, reached.x, reached.y
    );
    if let Some(why) = failed {
        let _ = writeln!(s, "\nThe run did not finish: {why}. The stop command was sent.");
    }
    s
}
