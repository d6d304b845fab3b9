//! Our central against what the world sends it: bad clients (malformed frames, unknown ids,
//! junk) and silent connections are dropped while healthy modules keep being served; and
//! `prrt ipc probe` says what a central is. Separate processes on loopback, as in
//! `ipc_loopback.rs`, which drives a plan through the bridge.

use prrt::ipc::client::{Client, Event};
use prrt::ipc::{ByteOrder, Class, Frame, Header, Value};
use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

#[path = "common/process.rs"]
mod process;
use process::{Proc, central_with, prrt};

/// Start a central on a free port; returns it and "127.0.0.1:PORT".
fn central() -> (Proc, String) {
    central_with(&[])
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
