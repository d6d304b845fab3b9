//! A central that stock C modules (linked with libipc 3.9.1) and prrt's own modules both
//! connect through. It answers the built-ins libipc uses as the stock central does (same
//! classes, intents, formats and data; `tests/ipc_conformance.rs` replays recorded stock
//! conversations against it), routes broadcasts with per-module capacity 1 and
//! acknowledgements, routes queries and replies, keeps the broadcast list libipc watches, and
//! sends connect and disconnect notifications.
//!
//! Unlike the C original it survives bad clients. A malformed frame, an unknown class, an
//! unknown message id or an oversized length (where the stock central exits) drops that one
//! connection with a logged reason. A request it understands but will not carry out (a
//! redefinition of a built-in, a reply to no query, ...) is refused with a logged, named
//! reason and the module keeps being served.

mod builtin;
mod requests;
mod state;

use crate::ipc::frame::{Frame, IpcError};
use crate::ipc::names::*;
use crate::ipc::{ByteOrder, Class, Format, Header, Value, decode};
use state::{Module, State};
use std::collections::{HashMap, VecDeque};
use std::net::{Shutdown, TcpListener, TcpStream};
use std::sync::{Arc, Mutex};

/// The central's configuration.
#[derive(Clone, Debug)]
pub struct CentralConfig {
    /// Largest class plus message data accepted in one frame, bytes.
    pub max_frame: usize,
    pub verbose: bool,
    /// Most connections served at once. When full, a new connection takes the place of the
    /// oldest one that has not sent its connect request yet; with none such, it is refused.
    pub max_connections: usize,
    /// A module must send its connect request within this of opening the connection, and
    /// every frame, once begun, must arrive whole within it (slow or silent peers are dropped).
    pub handshake_timeout: std::time::Duration,
}

impl Default for CentralConfig {
    fn default() -> Self {
        CentralConfig {
            max_frame: crate::ipc::frame::DEFAULT_MAX_FRAME,
            verbose: false,
            max_connections: 256,
            handshake_timeout: std::time::Duration::from_secs(10),
        }
    }
}

pub struct Central {
    state: Arc<Mutex<State>>,
    config: CentralConfig,
}

fn log(msg: impl AsRef<str>) {
    eprintln!("central: {}", msg.as_ref());
}

/// What handling one frame asks of the connection.
enum Next {
    Serve,
    /// The module closed cleanly.
    Closed,
}

/// A request central will not carry out; the module is told nothing more than the stock
/// central would tell it, and keeps being served.
fn refuse(st: &State, conn: u64, what: &str, why: impl AsRef<str>) -> Result<Next, IpcError> {
    log(format!(
        "refusing {what} from {}: {}",
        st.module_name(conn),
        why.as_ref()
    ));
    Ok(Next::Serve)
}

impl Central {
    pub fn new(config: CentralConfig) -> Central {
        Central {
            state: Arc::new(Mutex::new(State::new())),
            config,
        }
    }

    /// Serve forever on `listener`, one thread per module.
    pub fn serve(self, listener: TcpListener) -> std::io::Result<()> {
        let shared = Arc::new(self);
        for stream in listener.incoming() {
            let Ok(stream) = stream else { continue };
            let c = shared.clone();
            std::thread::spawn(move || c.connection(stream));
        }
        Ok(())
    }

    fn connection(&self, stream: TcpStream) {
        let peer = stream.peer_addr().map_or("?".into(), |a| a.to_string());
        let _ = stream.set_nodelay(true);
        // A module that stops reading must not hold central (and everyone else) up.
        let _ = stream.set_write_timeout(Some(std::time::Duration::from_secs(1)));
        let (Ok(mut reader), Ok(writer)) = (stream.try_clone(), stream.try_clone()) else {
            return;
        };
        let conn = {
            let mut st = self.state.lock().expect("central state");
            if st.modules.len() >= self.config.max_connections {
                let oldest_silent = st
                    .modules
                    .iter()
                    .filter(|(_, m)| m.name.is_empty())
                    .min_by_key(|(_, m)| m.opened)
                    .map(|(c, m)| (*c, m.peer.clone()));
                match oldest_silent {
                    Some((c, old)) => {
                        log(format!(
                            "{} connections (the limit): dropping {old}, which never sent its connect request, for {peer}",
                            st.modules.len()
                        ));
                        if let Some(m) = st.modules.get(&c) {
                            let _ = m.writer.shutdown(Shutdown::Both);
                        }
                    }
                    None => {
                        log(format!(
                            "refusing {peer}: {} modules connected, the limit (--max-connections)",
                            st.modules.len()
                        ));
                        let _ = stream.shutdown(Shutdown::Both);
                        return;
                    }
                }
            }
            st.next_conn += 1;
            let conn = st.next_conn;
            st.modules.insert(
                conn,
                Module {
                    name: String::new(),
                    host: String::new(),
                    peer: peer.clone(),
                    opened: std::time::Instant::now(),
                    writer,
                    waiting: false,
                    queue: VecDeque::new(),
                    in_flight: None,
                    limits: HashMap::new(),
                },
            );
            conn
        };
        let why = self.greet(conn).and_then(|_| self.serve_module(conn, &mut reader));
        let mut st = self.state.lock().expect("central state");
        let name = st.modules.get(&conn).map(|m| m.name.clone()).unwrap_or_default();
        match &why {
            Err(IpcError::Closed) | Ok(()) => {
                if self.config.verbose {
                    log(format!("{name} ({peer}) disconnected"));
                }
            }
            Err(e) => log(format!(
                "dropping {peer} ({}): {e}",
                if name.is_empty() { "?" } else { &name }
            )),
        }
        if let Some(m) = st.modules.remove(&conn) {
            let _ = m.writer.shutdown(Shutdown::Both);
        }
        st.handlers.retain(|h| h.conn != conn);
        st.queries.retain(|_, (querier, _)| *querier != conn);
        if !name.is_empty() {
            st.broadcast_value(DISCONNECT_NOTIFY, &Value::Str(name));
        }
        st.clean_broadcast();
    }

    /// The msgInfo query id, raw, then the query's two format trees, in class-0 frames.
    fn greet(&self, conn: u64) -> Result<(), IpcError> {
        let mut st = self.state.lock().expect("central state");
        let id = st.id_of(MSG_INFO).unwrap_or(1);
        let m = st.modules.get_mut(&conn).ok_or(IpcError::Closed)?;
        use std::io::Write;
        m.writer.write_all(&id.to_be_bytes())?;
        for f in [MSG_INFO_QUERY, MSG_INFO_REPLY] {
            let tree = Format::parse(f)?.tree_bytes(ByteOrder::native());
            Frame::new(Header::central(0, 0), vec![], tree).write_to(&mut m.writer)?;
        }
        Ok(())
    }

    fn serve_module(&self, conn: u64, reader: &mut TcpStream) -> Result<(), IpcError> {
        let limit = self.config.handshake_timeout;
        let deadline = std::time::Instant::now() + limit;
        // Once the module has sent its connect request it stays connected; until then the
        // state is asked after every frame.
        let mut named = false;
        loop {
            if named {
                // A connected module may stay quiet as long as it likes; once a frame begins,
                // it must arrive whole in time.
                reader.set_read_timeout(None)?;
                if reader.peek(&mut [0u8; 1])? == 0 {
                    return Err(IpcError::Closed);
                }
                reader.set_read_timeout(Some(limit))?;
            } else {
                let left = deadline.saturating_duration_since(std::time::Instant::now());
                reader.set_read_timeout(Some(left.max(std::time::Duration::from_millis(1))))?;
            }
            let f = Frame::read_from(reader, self.config.max_frame).map_err(|e| match e {
                IpcError::Io(io)
                    if matches!(io.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) =>
                {
                    IpcError::Timeout(
                        limit.as_millis() as u64,
                        if named {
                            "the rest of a frame".into()
                        } else {
                            "its connect request".into()
                        },
                    )
                }
                other => other,
            })?;
            let mut st = self.state.lock().expect("central state");
            if let Next::Closed = self.handle(&mut st, conn, f)? {
                return Ok(());
            }
            named = named || st.modules.get(&conn).is_some_and(|m| !m.name.is_empty());
        }
    }

    /// Handle one frame. `Err` drops the connection (where the stock central would exit).
    fn handle(&self, st: &mut State, conn: u64, f: Frame) -> Result<Next, IpcError> {
        let h = f.header;
        let bad = |s: String| Err(IpcError::Protocol(s));
        match h.class {
            Class::Query | Class::Inform | Class::Broadcast => {
                let Some(msg) = st.message(h.intent) else {
                    return bad(format!("{:?} of unknown message id {}", h.class, h.intent));
                };
                let Some(b) = msg.builtin else {
                    return Ok(self.user_message(st, conn, f));
                };
                // A built-in query or inform is decoded by its own format; data that does not
                // decode drops the module, as it would make the stock central exit. (Central's
                // own broadcasts are refused unread.)
                let request = match (&msg.msg_format, msg.class) {
                    (Some(fmt), 3 | 6) => decode(fmt, &f.data, h.data_order)?,
                    _ => Value::Struct(vec![]),
                };
                let name = msg.name.clone();
                self.builtin(st, conn, (b, &name), h, request)
            }
            Class::Success => {
                if let Some(m) = st.modules.get_mut(&conn)
                    && m.in_flight == Some(h.dispatch_ref)
                {
                    m.in_flight = None;
                }
                st.pump(conn);
                Ok(Next::Serve)
            }
            Class::Reply => {
                let Some((querier, r)) = st.queries.remove(&h.dispatch_ref) else {
                    return refuse(st, conn, "a reply", format!("no query {} is waiting", h.dispatch_ref));
                };
                // Forwarded as the responder sent it, to the querier's msg_ref.
                let mut rh = h;
                rh.intent = -4;
                rh.msg_ref = r;
                if let Some(m) = st.modules.get_mut(&querier) {
                    let _ = Frame::new(rh, f.class_data, f.data).write_to(&mut m.writer);
                }
                Ok(Next::Serve)
            }
            Class::Failure => Ok(Next::Serve),
            Class::Central => bad("class 0 is central's own; modules never send it".into()),
        }
    }

    /// A module's own message: broadcast to its handlers, or a query to the one handling it.
    fn user_message(&self, st: &mut State, conn: u64, f: Frame) -> Next {
        let h = f.header;
        match h.class {
            Class::Query => {
                if !st.forward_query(h.intent, conn, h.msg_ref, f.data, h.data_order) {
                    // No module handles it: fail the query rather than leave it waiting.
                    let mut fh = Header::new(Class::Failure, -4, 0, 0);
                    fh.msg_ref = h.msg_ref;
                    if let Some(m) = st.modules.get_mut(&conn) {
                        let _ = Frame::new(fh, vec![], vec![]).write_to(&mut m.writer);
                    }
                }
            }
            // A broadcast, or an inform: delivered to every handler.
            _ => st.broadcast(h.intent, &f.data, h.data_order),
        }
        Next::Serve
    }
}
