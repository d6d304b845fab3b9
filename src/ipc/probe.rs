//! `prrt ipc probe`: what a central is and whether it will carry prrt's and libipc's traffic.
//! It connects as a module, reads the version and the broadcast list central keeps, checks
//! that every built-in libipc queries while connecting is defined, compares the robot's
//! messages with the formats central holds, and round-trips one message through central.

use super::client::{Client, Event};
use super::names::*;
use super::{IpcError, Value};
use std::fmt::Write;
use std::time::{Duration, Instant};

/// The built-ins a stock C module (libipc 3.9.1) looks up while it connects, defines and
/// subscribes; a central missing one of them cannot serve C modules.
pub const LIBIPC_NEEDS: [&str; 13] = [
    MSG_INFO,
    CLASS_INFO,
    MODULE_CONNECT,
    WAIT,
    REGISTER_MESSAGE,
    REGISTER_HANDLER,
    LIMIT_PENDING,
    DIRECT_MSG,
    CLOSE,
    "V_get_CENTRAL_TERMINAL_LOG_VAR",
    "V_get_CENTRAL_FILE_LOG_VAR",
    "V_get_X_IPC_BROADCAST_MSG_VAR",
    "V_watch_X_IPC_BROADCAST_MSG_VAR",
];

/// The message the probe sends to itself.
pub const ECHO: &str = "prrt_probe_echo";
const ECHO_FORMAT: &str = "{int, string}";

/// What the probe found; `ok` is false when prrt's traffic cannot run through central as
/// configured (a missing libipc built-in is reported, but only C modules need those).
pub struct Probe {
    pub text: String,
    pub ok: bool,
}

/// The strings of a `STR_LIST` value (`{length, size, <string:2>}`).
fn str_list(v: &Value) -> Vec<String> {
    let Value::Struct(f) = v else { return vec![] };
    let (Some(Value::Int(n)), Some(Value::Array(items))) = (f.first(), f.get(2)) else {
        return vec![];
    };
    items
        .iter()
        .take((*n).max(0) as usize)
        .filter_map(|s| match s {
            Value::Str(s) => Some(s.clone()),
            _ => None,
        })
        .collect()
}

/// Probe central at `addr` as module `module`; `messages` are (name, format) pairs the user's
/// configuration expects central to hold.
pub fn probe(addr: &str, module: &str, messages: &[(&str, &str)], timeout: Duration) -> Result<Probe, IpcError> {
    let t0 = Instant::now();
    let mut c = Client::connect(addr, module, timeout)?;
    let mut out = String::new();
    let mut ok = true;
    let _ = writeln!(
        out,
        "central {}: IPC {}.{}, connected as `{module}` in {:.1} ms",
        super::client::central_address(addr),
        c.version.0,
        c.version.1,
        t0.elapsed().as_secs_f64() * 1e3
    );
    let missing: Vec<&str> = LIBIPC_NEEDS
        .iter()
        .copied()
        .filter(|n| !matches!(c.lookup(n), Ok(Some(_))))
        .collect();
    if missing.is_empty() {
        let _ = writeln!(out, "built-ins libipc needs: all {} defined", LIBIPC_NEEDS.len());
    } else {
        let _ = writeln!(
            out,
            "built-ins libipc needs: {} of {} missing ({}); stock C modules cannot connect through it",
            missing.len(),
            LIBIPC_NEEDS.len(),
            missing.join(", ")
        );
    }
    match c.central_var(BROADCAST_MSG_VAR)? {
        Some(v) => {
            let l = str_list(&v);
            let _ = writeln!(
                out,
                "broadcasts with subscribers: {}",
                if l.is_empty() { "none".into() } else { l.join(", ") }
            );
        }
        None => {
            let _ = writeln!(out, "broadcasts with subscribers: central keeps no such list");
        }
    }
    for (name, format) in messages {
        let line = match c.lookup(name)? {
            None => "not defined yet (the robot's base defines it when it connects)".to_string(),
            Some(i) => match &i.user_format {
                Some(f) if f.to_string() == super::Format::parse(format)?.to_string() => {
                    format!("defined as `{f}`, as configured")
                }
                other => {
                    ok = false;
                    let have = other.as_ref().map_or("no format".into(), |f| format!("`{f}`"));
                    format!("defined as {have}, configured `{format}`: drive would refuse to start")
                }
            },
        };
        let _ = writeln!(out, "message `{name}`: {line}");
    }
    // One message out and back through central.
    c.define(ECHO, ECHO_FORMAT)?;
    c.subscribe(ECHO)?;
    let mut times = Vec::new();
    for i in 0..5 {
        let sent = Value::Struct(vec![Value::Int(i), Value::Str(module.into())]);
        let t = Instant::now();
        c.publish(ECHO, &sent)?;
        loop {
            match c.next_event(timeout)? {
                Some(Event::Message { name, value }) if name == ECHO && value == sent => break,
                Some(_) => {}
                None => {
                    return Err(IpcError::Timeout(
                        timeout.as_millis() as u64,
                        format!("`{ECHO}` to come back through central"),
                    ));
                }
            }
        }
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    let _ = writeln!(
        out,
        "round trip of `{ECHO}` through central: median {:.2} ms over {} (range {:.2}-{:.2} ms)",
        times[times.len() / 2],
        times.len(),
        times[0],
        times[times.len() - 1]
    );
    c.close()?;
    Ok(Probe { text: out, ok })
}
