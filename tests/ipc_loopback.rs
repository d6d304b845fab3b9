//! The ATRV-Jr bridge end to end, as separate processes on loopback: our central, the
//! simulated robot and the driver, and what each does when another dies, hangs or falls
//! silent. How the central itself stands bad and silent clients is `ipc_central.rs`.

use prrt::ipc::Value;
use prrt::ipc::client::{Client, Event};
use std::io::{BufRead, BufReader, Read};
use std::process::Stdio;
use std::time::{Duration, Instant};

#[path = "common/process.rs"]
mod process;
use process::{Proc, central_with, prrt};

/// Start a central on a free port; returns it and "127.0.0.1:PORT".
fn central() -> (Proc, String) {
    central_with(&[])
}

fn robot_sim(addr: &str, scenario: &str, speedup: &str) -> Proc {
    Proc(
        prrt(&[
            "robot-sim",
            "--central",
            addr,
            "--scenario",
            scenario,
            "--speedup",
            speedup,
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap(),
    )
}

/// Wait for a child to exit (at most `secs`); its code and stderr.
fn exit_of(p: &mut Proc, secs: u64) -> (Option<i32>, String) {
    let deadline = Instant::now() + Duration::from_secs(secs);
    while Instant::now() < deadline {
        if let Some(status) = p.0.try_wait().unwrap() {
            let mut err = String::new();
            if let Some(mut e) = p.0.stderr.take() {
                let _ = e.read_to_string(&mut err);
            }
            return (status.code(), err);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("process still running after {secs} s");
}

#[test]
fn killing_central_stops_both_sides_and_they_report() {
    let mut rig = rig("tests/data/ipc_slow.ron", "1");
    let (p, addr) = (rig.plan.clone(), rig.addr.clone());
    let mut w = watcher(&addr, "test_watch_d");
    let mut drive = Proc(
        prrt(&["drive", p.to_str().unwrap(), "--central", &addr])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut moving = false;
    while !moving && Instant::now() < deadline {
        if let Some(Event::Message { value, .. }) = w.next_event(Duration::from_millis(500)).unwrap()
            && let Value::Struct(f) = &value
            && let Some(Value::Double(tv)) = f.get(3)
        {
            moving = *tv > 0.3;
        }
    }
    assert!(moving, "the robot never drove");
    rig.central.0.kill().unwrap();
    let (code, err) = exit_of(&mut drive, 10);
    assert_eq!(code, Some(1), "drive: {err}");
    assert!(err.contains("drive:"), "{err}");
    let (code, err) = exit_of(&mut rig.robot, 10);
    assert_eq!(code, Some(1), "robot-sim: {err}");
    assert!(err.contains("lost central") && err.contains("stopped"), "{err}");
}

/// A plan of `scenario` in a temporary folder, a central and a robot-sim on it.
struct Rig {
    tmp: tempfile::TempDir,
    plan: std::path::PathBuf,
    central: Proc,
    addr: String,
    robot: Proc,
}

fn rig(scenario: &str, speedup: &str) -> Rig {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("plan.ron");
    plan(scenario, &p);
    let (central, addr) = central();
    let robot = robot_sim(&addr, scenario, speedup);
    Rig {
        tmp,
        plan: p,
        central,
        addr,
        robot,
    }
}

fn plan(scenario: &str, out: &std::path::Path) {
    let s = prrt(&["plan", scenario, "--planner", "rrt", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(s.status.success(), "{}", String::from_utf8_lossy(&s.stderr));
}

/// A client subscribed to the robot's odometry, returned once the first odometry message has
/// arrived. The robot defines its messages before it subscribes to drive commands, so the
/// odometry message being defined does not mean a command would reach it; the first odometry
/// comes from its loop, after it has subscribed (a command published earlier was lost on a
/// loaded machine, and the robot "never moved").
fn watcher(addr: &str, name: &str) -> Client {
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut c = loop {
        if let Ok(mut c) = Client::connect(addr, name, Duration::from_secs(2)) {
            if c.lookup("carmen_base_odometry").ok().flatten().is_some() {
                c.subscribe("carmen_base_odometry").unwrap();
                break c;
            }
            let _ = c.close();
        }
        assert!(Instant::now() < deadline, "the robot never came up");
        std::thread::sleep(Duration::from_millis(100));
    };
    loop {
        let event = c.next_event(Duration::from_millis(200)).unwrap();
        if matches!(&event, Some(Event::Message { name, .. }) if name == "carmen_base_odometry") {
            return c;
        }
        assert!(Instant::now() < deadline, "the robot never published odometry");
    }
}

/// The endpoint error a drive report's table row gives, m.
fn endpoint_error(report: &str) -> f64 {
    let row = report.lines().rfind(|l| l.starts_with("| ")).unwrap();
    row.rsplit('|')
        .nth(1)
        .unwrap()
        .trim()
        .trim_end_matches(" m")
        .parse()
        .unwrap()
}

#[test]
fn three_processes_drive_a_plan_and_report_the_endpoint_error() {
    let mut rig = rig("scenarios/atrv_test1.ron", "4");
    let (p, addr) = (rig.plan.clone(), rig.addr.clone());
    let w = watcher(&addr, "test_watch_a");
    drop(w);
    let report = rig.tmp.path().join("report.md");
    let out = prrt(&[
        "drive",
        p.to_str().unwrap(),
        "--central",
        &addr,
        "--mode",
        "pure-pursuit",
        "--out",
        report.to_str().unwrap(),
    ])
    .output()
    .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}{}", String::from_utf8_lossy(&out.stderr));
    assert!(text.contains("| path build time | path length | planned end (x, y) | reached (x, y) | endpoint error |"));
    // A 4.6 m straight drive of the physics plant ATRV-Jr: within a few centimetres.
    assert!(endpoint_error(&text) < 0.2, "{text}");
    assert_eq!(std::fs::read_to_string(report).unwrap(), text);
    // Open loop too, on a fresh robot at the start (this one stands at the end of the plan):
    // the commands of the plan's actions keep the robot's watchdog fed all the way.
    rig.robot.0.kill().unwrap();
    rig.robot.0.wait().unwrap();
    rig.robot = robot_sim(&addr, "scenarios/atrv_test1.ron", "4");
    drop(watcher(&addr, "test_watch_a2"));
    let out = prrt(&["drive", p.to_str().unwrap(), "--central", &addr, "--mode", "open-loop"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}{}", String::from_utf8_lossy(&out.stderr));
    assert!(endpoint_error(&text) < 0.2, "{text}");
}

#[test]
fn killing_the_driver_stops_the_robot_within_200_ms_of_its_last_command() {
    let rig = rig("tests/data/ipc_slow.ron", "1");
    let (p, addr) = (rig.plan.clone(), rig.addr.clone());
    let mut w = watcher(&addr, "test_watch_b");
    w.subscribe("carmen_base_velocity").ok();
    let mut drive = Proc(
        prrt(&["drive", p.to_str().unwrap(), "--central", &addr])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    // Let it drive, then kill it right after a command.
    let (mut last_cmd, mut moving) = (None, false);
    let deadline = Instant::now() + Duration::from_secs(30);
    while Instant::now() < deadline {
        match w.next_event(Duration::from_millis(500)).unwrap() {
            Some(Event::Message { name, value }) if name == "carmen_base_odometry" => {
                if let Value::Struct(f) = &value
                    && let Some(Value::Double(tv)) = f.get(3)
                {
                    moving |= *tv > 0.4;
                }
            }
            Some(Event::Message { name, value }) if name == "carmen_base_velocity" && moving => {
                if let Value::Struct(f) = &value
                    && let Some(Value::Double(t)) = f.get(2)
                {
                    last_cmd = Some(*t);
                    drive.0.kill().unwrap();
                    break;
                }
            }
            _ => {}
        }
    }
    let t_cmd = last_cmd.expect("the robot never drove");
    // The first odometry at rest after the kill.
    let mut stopped = None;
    while stopped.is_none() && Instant::now() < deadline {
        if let Some(Event::Message { name, value }) = w.next_event(Duration::from_millis(500)).unwrap()
            && name == "carmen_base_odometry"
            && let Value::Struct(f) = &value
            && let (Some(Value::Double(tv)), Some(Value::Double(t))) = (f.get(3), f.get(6))
            && tv.abs() < 0.02
        {
            stopped = Some(*t);
        }
    }
    let t_stop = stopped.expect("the robot never stopped");
    eprintln!("stopped {:.3} s after the last command", t_stop - t_cmd);
    assert!(
        t_stop - t_cmd <= 0.2,
        "stopped {:.3} s after the last command",
        t_stop - t_cmd
    );
}

#[test]
fn a_hung_driver_trips_the_watchdog_within_200_ms_of_its_last_command() {
    // SIGSTOP: the driver's connection stays open, so no disconnect notice comes; only the
    // robot's watchdog can stop it.
    let mut rig = rig("tests/data/ipc_slow.ron", "1");
    let (p, addr) = (rig.plan.clone(), rig.addr.clone());
    let (tx, lines) = std::sync::mpsc::channel();
    let err = rig.robot.0.stderr.take().unwrap();
    std::thread::spawn(move || {
        for l in BufReader::new(err).lines().map_while(Result::ok) {
            let _ = tx.send(l);
        }
    });
    let mut w = watcher(&addr, "test_watch_h");
    w.subscribe("carmen_base_velocity").ok();
    let drive = Proc(
        prrt(&["drive", p.to_str().unwrap(), "--central", &addr])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let (mut moving, mut hung, mut last_cmd) = (false, false, f64::NEG_INFINITY);
    let mut stop_line = None;
    let mut rest_at = None;
    let deadline = Instant::now() + Duration::from_secs(30);
    while Instant::now() < deadline && (stop_line.is_none() || rest_at.is_none()) {
        match w.next_event(Duration::from_millis(200)).unwrap() {
            Some(Event::Message { name, value }) if name == "carmen_base_odometry" => {
                if let Value::Struct(f) = &value
                    && let (Some(Value::Double(tv)), Some(Value::Double(t))) = (f.get(3), f.get(6))
                {
                    moving |= *tv > 0.4;
                    if stop_line.is_some() && tv.abs() < 0.02 && rest_at.is_none() {
                        rest_at = Some(*t);
                    }
                }
            }
            Some(Event::Message { name, value }) if name == "carmen_base_velocity" => {
                if let Value::Struct(f) = &value
                    && let Some(Value::Double(t)) = f.get(2)
                {
                    last_cmd = last_cmd.max(*t);
                }
                if moving && !hung {
                    // SAFETY: signalling our own child process.
                    assert_eq!(unsafe { libc::kill(drive.0.id() as i32, libc::SIGSTOP) }, 0);
                    hung = true;
                }
            }
            _ => {}
        }
        while let Ok(l) = lines.try_recv() {
            if hung && l.contains("no command for") {
                stop_line = Some(l);
            }
        }
    }
    assert!(hung, "the robot never drove");
    let line = stop_line.expect("the watchdog never stopped the robot");
    // "... (last at t = X s): stopping at t = Y s"
    let num = |key: &str| -> f64 {
        let at = line.find(key).unwrap() + key.len();
        line[at..]
            .split_whitespace()
            .next()
            .unwrap()
            .trim_end_matches(')')
            .parse()
            .unwrap()
    };
    let (received, stopped) = (num("last at t = "), num("stopping at t = "));
    eprintln!("{line}; last command stamped {last_cmd:.3} s");
    // The command's stamp is the driver's latest odometry time, at or before it was sent.
    assert!(
        stopped - last_cmd <= 0.2,
        "zero velocity {:.3} s after the last command",
        stopped - last_cmd
    );
    assert!(stopped - received <= 0.2, "{line}");
    let rest = rest_at.expect("the robot never came to rest");
    assert!(
        rest - stopped < 0.3,
        "at rest {:.3} s after the stop command",
        rest - stopped
    );
}

#[test]
fn an_interrupted_driver_sends_the_stop_command_and_says_so() {
    let rig = rig("tests/data/ipc_slow.ron", "1");
    let (p, addr) = (rig.plan.clone(), rig.addr.clone());
    let mut w = watcher(&addr, "test_watch_e");
    w.subscribe("carmen_base_velocity").unwrap();
    let mut drive = Proc(
        prrt(&["drive", p.to_str().unwrap(), "--central", &addr])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut sent_signal = false;
    let mut stop_seen = false;
    while !stop_seen && Instant::now() < deadline {
        match w.next_event(Duration::from_millis(500)).unwrap() {
            Some(Event::Message { name, value }) if name == "carmen_base_odometry" && !sent_signal => {
                if let Value::Struct(f) = &value
                    && let Some(Value::Double(tv)) = f.get(3)
                    && *tv > 0.3
                {
                    // SAFETY: signalling our own child process.
                    unsafe { libc::kill(drive.0.id() as i32, libc::SIGTERM) };
                    sent_signal = true;
                }
            }
            Some(Event::Message { name, value }) if name == "carmen_base_velocity" && sent_signal => {
                if let Value::Struct(f) = &value
                    && let (Some(Value::Double(tv)), Some(Value::Double(rv))) = (f.first(), f.get(1))
                {
                    stop_seen = *tv == 0.0 && *rv == 0.0;
                }
            }
            _ => {}
        }
    }
    assert!(sent_signal, "the robot never drove");
    assert!(stop_seen, "no stop command after SIGTERM");
    let (code, err) = exit_of(&mut drive, 10);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("interrupted"), "{err}");
}

#[test]
fn a_silent_driver_trips_the_watchdog() {
    let (_central, addr) = central();
    let _robot = robot_sim(&addr, "tests/data/ipc_slow.ron", "1");
    let mut w = watcher(&addr, "test_watch_c");
    // One command, then silence (but connected): the robot must stop on its own after the
    // 150 ms watchdog.
    w.publish(
        "carmen_base_velocity",
        &Value::Struct(vec![
            Value::Double(0.5),
            Value::Double(0.0),
            Value::Double(0.0),
            Value::Str("test".into()),
        ]),
    )
    .unwrap();
    let (mut start, mut stop) = (None, None);
    let deadline = Instant::now() + Duration::from_secs(10);
    while stop.is_none() && Instant::now() < deadline {
        if let Some(Event::Message { value, .. }) = w.next_event(Duration::from_millis(500)).unwrap()
            && let Value::Struct(f) = &value
            && let (Some(Value::Double(tv)), Some(Value::Double(t))) = (f.get(3), f.get(6))
        {
            if start.is_none() && *tv > 0.1 {
                start = Some(*t);
            }
            if start.is_some() && tv.abs() < 0.02 {
                stop = Some(*t);
            }
        }
    }
    let (t0, t1) = (start.expect("never moved"), stop.expect("never stopped"));
    assert!(t1 - t0 > 0.05 && t1 - t0 < 0.35, "moved for {:.3} s", t1 - t0);
}

#[test]
fn drive_refuses_a_peer_with_other_formats() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("p.ron");
    plan("scenarios/atrv_test1.ron", &p);
    let (_central, addr) = central();
    let mut peer = Client::connect(&addr, "old_base", Duration::from_secs(3)).unwrap();
    peer.define("carmen_base_odometry", "{double,double,double}").unwrap();
    let out = prrt(&["drive", p.to_str().unwrap(), "--central", &addr])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("carmen_base_odometry") && err.contains("{double, double, double}"),
        "{err}"
    );
    // No central at all: a clear error, not a hang.
    let out = prrt(&["drive", p.to_str().unwrap(), "--central", "127.0.0.1:1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("connect to central"));
}
