//! The ATRV-Jr bridge end to end, as separate processes on loopback: our central, the
//! simulated robot and the driver; plus a central that outlives bad clients.

use prrt::ipc::client::{Client, Event};
use prrt::ipc::{ByteOrder, Class, Frame, Header, Value};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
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
fn central_drops_bad_clients_and_keeps_serving_the_others() {
    let (_central, addr) = central();
    let mut a = Client::connect(&addr, "test_a", Duration::from_secs(3)).unwrap();
    a.define("test_msg", "{int, string}").unwrap();
    a.subscribe("test_msg").unwrap();
    let mut b = Client::connect(&addr, "test_b", Duration::from_secs(3)).unwrap();
    let define = b.lookup("x_ipc_registerMessageMsg").unwrap().unwrap().id;
    let reg_handler = b.lookup("x_ipc_registerHandlerMsg").unwrap().unwrap().id;
    let frame = |class, intent, data: Vec<u8>| {
        let mut u = Vec::new();
        Frame::new(Header::new(class, intent, 0, 0), vec![], data)
            .write_to(&mut u)
            .unwrap();
        u
    };
    // Bad clients: an unknown class, a non-zero alignment byte, an oversized length, a broadcast
    // of a message id nobody defined... where the stock central would exit. Each is dropped
    // (EOF), nobody else notices.
    let bad_frames: Vec<Vec<u8>> = {
        let good = Header::new(Class::Inform, define, 0, 0).encode();
        let edit = |i: usize, b: &[u8]| {
            let mut h = good;
            h[i..i + b.len()].copy_from_slice(b);
            h.to_vec()
        };
        // A deterministic stream of junk.
        let mut x = 0x9e37_79b9u32;
        let junk: Vec<u8> = (0..300)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 17;
                x ^= x << 5;
                x as u8
            })
            .collect();
        vec![
            edit(16, &[0x22, 0, 0, 7]),                  // unknown class 7
            edit(16, &[0x22, 0, 0, 0]),                  // class 0: central's own
            edit(16, &[0x22, 1, 0, 6]),                  // non-zero alignment byte
            edit(16, &[0x33, 0, 0, 6]),                  // bad byte-order nibbles
            edit(0, &(-5i32).to_be_bytes()),             // negative class length
            edit(4, &(1i32 << 30).to_be_bytes()),        // 1 GiB message: over the limit
            good[..10].to_vec(),                         // header cut short
            frame(Class::Broadcast, 999, vec![0; 8]),    // unknown message id
            frame(Class::Query, -7, vec![]),             // query for a bad id
            frame(Class::Inform, define, vec![1, 2, 3]), // define with malformed data
            junk,
        ]
    };
    for bad in bad_frames {
        let mut s = TcpStream::connect(&addr).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(3))).unwrap();
        let mut greeting = vec![0u8; 4];
        s.read_exact(&mut greeting).unwrap();
        s.write_all(&bad).unwrap();
        if bad.len() < 28 {
            // A frame cut short, then EOF.
            s.shutdown(std::net::Shutdown::Write).unwrap();
        }
        let mut rest = Vec::new();
        // Central closes the connection: read reaches EOF (after the greeting's two frames).
        let r = s.read_to_end(&mut rest);
        assert!(r.is_ok(), "central kept a bad client ({bad:?}): {r:?}");
        assert!(rest.len() < 200, "central kept talking to a bad client");
    }
    // Requests central understands but refuses (named in its log) do not cost the module its
    // connection, as they would not on the stock central: a reply to no query, a redefinition
    // of a built-in, a handler for a built-in query, a bad format string.
    let s = |v: &str| {
        let mut w = Vec::new();
        w.extend_from_slice(&(v.len() as i32).to_le_bytes());
        w.extend_from_slice(if v.is_empty() { b"Z" } else { v.as_bytes() });
        w
    };
    let refused: Vec<Vec<u8>> = vec![
        frame(Class::Reply, -1, vec![]),
        frame(
            Class::Inform,
            define,
            [s("x_ipc_waitMsg"), 15i32.to_le_bytes().to_vec(), s(""), s("")].concat(),
        ),
        frame(
            Class::Inform,
            define,
            [s("test_bad"), 15i32.to_le_bytes().to_vec(), s("{int"), s("")].concat(),
        ),
        frame(
            Class::Inform,
            reg_handler,
            [7i32.to_le_bytes().to_vec(), s("x_ipc_waitMsg"), s("h")].concat(),
        ),
    ];
    let mut raw = Client::connect(&addr, "test_refused", Duration::from_secs(3)).unwrap();
    for r in refused {
        raw.send_raw(&r).unwrap();
        // Still served: a lookup round trip answers.
        assert!(raw.lookup("test_not_defined").unwrap().is_none());
    }
    assert!(raw.lookup("test_bad").unwrap().is_none());
    raw.close().unwrap();
    // Three messages all arrive: acks keep central's capacity-1 queue moving.
    for i in 0..3 {
        b.publish(
            "test_msg",
            &Value::Struct(vec![Value::Int(i), Value::Str(format!("m{i}"))]),
        )
        .unwrap();
    }
    let mut got = Vec::new();
    while got.len() < 3 {
        match a.next_event(Duration::from_secs(3)).unwrap() {
            Some(Event::Message { value, .. }) => got.push(value),
            Some(_) => {}
            None => panic!("only {} of 3 messages arrived", got.len()),
        }
    }
    assert_eq!(got[2], Value::Struct(vec![Value::Int(2), Value::Str("m2".into())]));
    // Query and respond through central.
    a.define("test_query", "{int}").unwrap();
    a.define("test_answer", "{int}").unwrap();
    a.subscribe("test_query").unwrap();
    let responder = std::thread::spawn(move || {
        loop {
            if let Some(Event::Query { value, token, .. }) = a.next_event(Duration::from_secs(5)).unwrap() {
                let Value::Struct(f) = value else { panic!() };
                let Some(Value::Int(x)) = f.first() else { panic!() };
                a.respond(token, "test_answer", &Value::Struct(vec![Value::Int(x * 2)]))
                    .unwrap();
                return;
            }
        }
    });
    let r = b
        .query("test_query", &Value::Struct(vec![Value::Int(21)]), "test_answer")
        .unwrap();
    assert_eq!(r, Value::Struct(vec![Value::Int(42)]));
    responder.join().unwrap();
    let _ = ByteOrder::native();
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

#[test]
fn probe_reports_what_central_is_and_round_trips_a_message() {
    let (_central, addr) = central();
    let out = prrt(&["ipc", "probe", "--central", &addr]).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}{}", String::from_utf8_lossy(&out.stderr));
    assert!(text.contains("IPC 3.9"), "{text}");
    assert!(text.contains("built-ins libipc needs: all 13 defined"), "{text}");
    assert!(
        text.contains("message `carmen_base_velocity`: not defined yet"),
        "{text}"
    );
    assert!(
        text.contains("round trip of `prrt_probe_echo` through central: median"),
        "{text}"
    );
    // A peer that defined the drive message differently makes the probe fail, naming it.
    let mut peer = Client::connect(&addr, "test_peer", Duration::from_secs(3)).unwrap();
    peer.define("carmen_base_velocity", "{double, double}").unwrap();
    let out = prrt(&["ipc", "probe", "--central", &addr]).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(text.contains("defined as `{double, double}`, configured"), "{text}");
    // No central: a clear error.
    let out = prrt(&["ipc", "probe", "--central", "127.0.0.1:1"]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("probe of central"));
}

#[test]
fn central_drops_silent_connections_and_keeps_room_for_healthy_modules() {
    // 1 s, not less: under a loaded CI machine a healthy module took over 0.3 s to send its
    // connect request and was dropped as silent.
    let (_central, addr) = central_with(&["--handshake-timeout", "1.0", "--max-connections", "3"]);
    let silent = || {
        let s = TcpStream::connect(&addr).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        s
    };
    // A connection that sends nothing (slow-loris) is dropped after the handshake timeout.
    let t0 = Instant::now();
    let mut s = silent();
    let mut rest = Vec::new();
    assert!(s.read_to_end(&mut rest).is_ok(), "central kept a silent connection");
    let waited = t0.elapsed().as_secs_f64();
    assert!((0.9..4.0).contains(&waited), "dropped after {waited:.3} s");
    // Full of silent connections, a healthy module still gets in: it takes the place of the
    // oldest connection that never sent its connect request.
    let mut a = Client::connect(&addr, "test_a", Duration::from_secs(3)).unwrap();
    let (mut s1, _s2) = (silent(), silent());
    // Let central's threads register both silent connections first: a connection counts from
    // when its thread registers it, and had b's thread come first, b would be the oldest
    // connection without a connect request and be the one dropped (seen on a loaded machine).
    // Well inside the 1 s timeout; were s1 dropped by it instead, b still gets in.
    std::thread::sleep(Duration::from_millis(300));
    let mut b = Client::connect(&addr, "test_b", Duration::from_secs(3)).unwrap();
    rest.clear();
    assert!(s1.read_to_end(&mut rest).is_ok());
    // A connected module may stay quiet longer than the timeout.
    std::thread::sleep(Duration::from_millis(1500));
    assert!(a.lookup("test_not_defined").unwrap().is_none());
    assert!(b.lookup("test_not_defined").unwrap().is_none());
    // With every place taken by a connected module, a newcomer is refused, not left hanging.
    let _c = Client::connect(&addr, "test_c", Duration::from_secs(3)).unwrap();
    let t0 = Instant::now();
    assert!(Client::connect(&addr, "test_d", Duration::from_secs(3)).is_err());
    assert!(t0.elapsed() < Duration::from_secs(2));
}
