//! A central for Rust modules: message lookups, module connect, wait, define, subscribe,
//! broadcast routing with per-module capacity 1 and acknowledgements, query routing, connect
//! and disconnect notifications, close. Unlike the C original it survives bad clients: a
//! malformed frame, unknown class, bad id or oversized length drops that one connection with
//! a logged reason, and everyone else keeps being served.

use super::frame::{Frame, IpcError};
use super::names::*;
use super::{ByteOrder, Class, Format, Header, Value, Writer, decode, encode};
use std::collections::{HashMap, VecDeque};
use std::net::{Shutdown, TcpListener, TcpStream};
use std::sync::{Arc, Mutex};

struct Message {
    name: String,
    class: i32,
    msg_format: Option<Format>,
    user_format: Option<Format>,
}

struct Module {
    name: String,
    writer: TcpStream,
    /// Has it sent the wait query (central delivers nothing before)?
    waiting: bool,
    /// Deliveries not yet sent; one is in flight until its Success.
    queue: VecDeque<Frame>,
    in_flight: Option<i32>,
}

struct Handler {
    conn: u64,
    id: i32,
    message: String,
    name: String,
}

#[derive(Default)]
struct State {
    messages: Vec<Message>,
    modules: HashMap<u64, Module>,
    handlers: Vec<Handler>,
    /// Central's dispatch id of a forwarded query -> (querier, its msg_ref).
    queries: HashMap<i32, (u64, i32)>,
    next_dispatch: i32,
    next_conn: u64,
}

/// The central's configuration.
#[derive(Clone, Debug)]
pub struct CentralConfig {
    /// Largest class plus message data accepted in one frame, bytes.
    pub max_frame: usize,
    pub verbose: bool,
}

impl Default for CentralConfig {
    fn default() -> Self {
        CentralConfig {
            max_frame: super::frame::DEFAULT_MAX_FRAME,
            verbose: false,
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

impl State {
    fn id_of(&self, name: &str) -> Option<i32> {
        self.messages.iter().position(|m| m.name == name).map(|i| i as i32 + 1)
    }
    fn message(&self, id: i32) -> Option<&Message> {
        (id >= 1).then(|| self.messages.get(id as usize - 1)).flatten()
    }
    fn dispatch(&mut self) -> i32 {
        self.next_dispatch += 1;
        self.next_dispatch
    }
    /// Send the next queued delivery of `conn` if none is in flight.
    fn pump(&mut self, conn: u64) {
        let Some(m) = self.modules.get_mut(&conn) else { return };
        if !m.waiting || m.in_flight.is_some() {
            return;
        }
        if let Some(f) = m.queue.pop_front() {
            let needs_ack = f.header.class == Class::Broadcast;
            if f.write_to(&mut m.writer).is_ok() && needs_ack {
                m.in_flight = Some(f.header.msg_ref);
            }
            if !needs_ack {
                self.pump(conn);
            }
        }
    }
    fn deliver(&mut self, conn: u64, f: Frame) {
        if let Some(m) = self.modules.get_mut(&conn) {
            m.queue.push_back(f);
        }
        self.pump(conn);
    }
    /// Broadcast `data` (encoded in `order`) as message `id` to every handler of it.
    fn broadcast(&mut self, id: i32, data: &[u8], order: ByteOrder) {
        let Some(name) = self.message(id).map(|m| m.name.clone()) else {
            return;
        };
        let targets: Vec<(u64, i32)> = self
            .handlers
            .iter()
            .filter(|h| h.message == name)
            .map(|h| (h.conn, h.id))
            .collect();
        for (conn, hid) in targets {
            let d = self.dispatch();
            let mut cw = Writer::new(order);
            cw.string(&name);
            let mut h = Header::new(Class::Broadcast, hid, 0, 0);
            h.data_order = order;
            h.class_order = order;
            h.msg_ref = d;
            self.deliver(conn, Frame::new(h, cw.buf, data.to_vec()));
        }
    }
    fn reply(&mut self, conn: u64, to_ref: i32, data: Vec<u8>) {
        let mut h = Header::new(Class::Reply, -4, 0, 0);
        h.msg_ref = to_ref;
        h.dispatch_ref = to_ref;
        if let Some(m) = self.modules.get_mut(&conn) {
            let _ = Frame::new(h, vec![], data).write_to(&mut m.writer);
        }
    }
}

impl Central {
    pub fn new(config: CentralConfig) -> Central {
        let mut st = State::default();
        for (name, class, mf, uf) in BUILTIN {
            st.messages.push(Message {
                name: name.into(),
                class,
                msg_format: mf.map(|f| Format::parse(f).expect("built-in format")),
                user_format: uf.map(|f| Format::parse(f).expect("built-in format")),
            });
        }
        Central {
            state: Arc::new(Mutex::new(st)),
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
            st.next_conn += 1;
            let conn = st.next_conn;
            st.modules.insert(
                conn,
                Module {
                    name: String::new(),
                    writer,
                    waiting: false,
                    queue: VecDeque::new(),
                    in_flight: None,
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
        if !name.is_empty()
            && let Some(id) = st.id_of(DISCONNECT_NOTIFY)
        {
            let order = ByteOrder::native();
            if let Ok(data) = encode(&Format::parse("string").expect("string"), &Value::Str(name), order) {
                st.broadcast(id, &data, order);
            }
        }
    }

    /// The msgInfo query id, raw, then the query's two format trees.
    fn greet(&self, conn: u64) -> Result<(), IpcError> {
        let mut st = self.state.lock().expect("central state");
        let id = st.id_of(MSG_INFO).unwrap_or(1);
        let m = st.modules.get_mut(&conn).ok_or(IpcError::Closed)?;
        use std::io::Write;
        m.writer.write_all(&id.to_be_bytes())?;
        for f in [MSG_INFO_QUERY, MSG_INFO_REPLY] {
            let tree = Format::parse(f)?.tree_bytes(ByteOrder::native());
            Frame::new(Header::new(Class::Inform, -1, 0, 0), vec![], tree).write_to(&mut m.writer)?;
        }
        Ok(())
    }

    fn serve_module(&self, conn: u64, reader: &mut TcpStream) -> Result<(), IpcError> {
        loop {
            let f = Frame::read_from(reader, self.config.max_frame)?;
            let mut st = self.state.lock().expect("central state");
            if !self.handle(&mut st, conn, f)? {
                return Ok(());
            }
        }
    }

    /// Handle one frame; `Ok(false)` = the module closed cleanly.
    fn handle(&self, st: &mut State, conn: u64, f: Frame) -> Result<bool, IpcError> {
        let h = f.header;
        let order = h.data_order;
        let bad = |s: String| Err(IpcError::Protocol(s));
        match h.class {
            Class::Query => {
                let Some(msg) = st.message(h.intent) else {
                    return bad(format!("query for unknown message id {}", h.intent));
                };
                let name = msg.name.clone();
                match name.as_str() {
                    MSG_INFO => {
                        let q = decode(&Format::parse(MSG_INFO_QUERY)?, &f.data, order)?;
                        let Value::Struct(v) = q else {
                            return bad("bad msgInfo query".into());
                        };
                        let Some(Value::Str(wanted)) = v.first() else {
                            return bad("bad msgInfo query".into());
                        };
                        let info = st
                            .id_of(wanted)
                            .and_then(|id| st.message(id).map(|m| (id, m)))
                            .map(|(id, m)| {
                                Box::new(Value::Struct(vec![
                                    Value::Int(id),
                                    Value::Str(m.name.clone()),
                                    Value::Int(m.class),
                                    Value::Format(m.msg_format.clone()),
                                    Value::Format(m.user_format.clone()),
                                ]))
                            });
                        let data = encode(
                            &Format::parse(MSG_INFO_REPLY)?,
                            &Value::Pointer(info),
                            ByteOrder::native(),
                        )?;
                        st.reply(conn, h.msg_ref, data);
                    }
                    MODULE_CONNECT => {
                        let q = decode(&Format::parse(MODULE_CONNECT_QUERY)?, &f.data, order)?;
                        let Value::Struct(v) = q else {
                            return bad("bad connect query".into());
                        };
                        let (Some(Value::Str(module)), Some(Value::Str(host))) = (v.first(), v.get(1)) else {
                            return bad("bad connect query".into());
                        };
                        if module.is_empty() || module.len() >= 100 || host.len() > 32 {
                            return bad(format!("bad module name `{module}` or host `{host}`"));
                        }
                        if st.modules.values().any(|m| m.name == *module) {
                            return bad(format!("a module named `{module}` is already connected"));
                        }
                        if let Some(m) = st.modules.get_mut(&conn) {
                            m.name = module.clone();
                        }
                        if self.config.verbose {
                            log(format!("{module} connected from {host}"));
                        }
                        let reply = Value::Struct(vec![
                            Value::Struct(vec![Value::Int(VERSION.0), Value::Int(VERSION.1)]),
                            Value::Bool(false),
                        ]);
                        let data = encode(&Format::parse(MODULE_CONNECT_REPLY)?, &reply, ByteOrder::native())?;
                        st.reply(conn, h.msg_ref, data);
                        if let Some(id) = st.id_of(CONNECT_NOTIFY) {
                            let n = encode(
                                &Format::parse("string")?,
                                &Value::Str(module.clone()),
                                ByteOrder::native(),
                            )?;
                            st.broadcast(id, &n, ByteOrder::native());
                        }
                    }
                    WAIT => {
                        let data = encode(&Format::parse("int")?, &Value::Int(1), ByteOrder::native())?;
                        st.reply(conn, h.msg_ref, data);
                        if let Some(m) = st.modules.get_mut(&conn) {
                            m.waiting = true;
                        }
                        st.pump(conn);
                    }
                    _ => {
                        // A user query goes to one handler; its reply comes back to the querier.
                        let Some(target) = st.handlers.iter().find(|x| x.message == name).map(|x| (x.conn, x.id))
                        else {
                            let mut fh = Header::new(Class::Failure, -4, 0, 0);
                            fh.msg_ref = h.msg_ref;
                            if let Some(m) = st.modules.get_mut(&conn) {
                                Frame::new(fh, vec![], vec![]).write_to(&mut m.writer)?;
                            }
                            return Ok(true);
                        };
                        let d = st.dispatch();
                        st.queries.insert(d, (conn, h.msg_ref));
                        let mut cw = Writer::new(order);
                        cw.string(&name);
                        let mut qh = Header::new(Class::Query, target.1, 0, 0);
                        qh.data_order = order;
                        qh.class_order = order;
                        qh.msg_ref = d;
                        st.deliver(target.0, Frame::new(qh, cw.buf, f.data));
                    }
                }
            }
            Class::Inform => {
                let Some(msg) = st.message(h.intent) else {
                    return bad(format!("inform for unknown message id {}", h.intent));
                };
                match msg.name.as_str() {
                    REGISTER_MESSAGE => {
                        let v = decode(&Format::parse(REGISTER_MESSAGE_FORMAT)?, &f.data, order)?;
                        let Value::Struct(v) = v else {
                            return bad("bad define".into());
                        };
                        let (
                            Some(Value::Str(name)),
                            Some(Value::Int(class)),
                            Some(Value::Str(mf)),
                            Some(Value::Str(uf)),
                        ) = (v.first(), v.get(1), v.get(2), v.get(3))
                        else {
                            return bad("bad define".into());
                        };
                        if !matches!(*class, 3 | 6 | 15) {
                            return bad(format!("define `{name}` with class {class}"));
                        }
                        let parse = |s: &str| {
                            if s.is_empty() {
                                Ok(None)
                            } else {
                                Format::parse(s).map(Some)
                            }
                        };
                        let (mf, uf) = (parse(mf)?, parse(uf)?);
                        if BUILTIN.iter().any(|b| b.0 == name) {
                            return bad(format!("module tried to redefine `{name}`"));
                        }
                        match st.id_of(name) {
                            // Re-defining replaces the formats, as the C central does.
                            Some(id) => {
                                let m = &mut st.messages[id as usize - 1];
                                m.class = *class;
                                m.msg_format = mf;
                                m.user_format = uf;
                            }
                            None => st.messages.push(Message {
                                name: name.clone(),
                                class: *class,
                                msg_format: mf,
                                user_format: uf,
                            }),
                        }
                    }
                    REGISTER_HANDLER => {
                        let v = decode(&Format::parse(REGISTER_HANDLER_FORMAT)?, &f.data, order)?;
                        let Value::Struct(v) = v else {
                            return bad("bad subscribe".into());
                        };
                        let (Some(Value::Int(id)), Some(Value::Str(message)), Some(Value::Str(name))) =
                            (v.first(), v.get(1), v.get(2))
                        else {
                            return bad("bad subscribe".into());
                        };
                        if *id < 2 || st.id_of(message).is_none() {
                            return bad(format!("subscribe to `{message}` with handler id {id}"));
                        }
                        st.handlers.retain(|x| !(x.conn == conn && x.name == *name));
                        st.handlers.push(Handler {
                            conn,
                            id: *id,
                            message: message.clone(),
                            name: name.clone(),
                        });
                    }
                    CLOSE => return Ok(false),
                    other => return bad(format!("inform to `{other}`, which central does not take")),
                }
            }
            Class::Broadcast => {
                if st.message(h.intent).is_none() {
                    return bad(format!("broadcast of unknown message id {}", h.intent));
                }
                if h.intent as usize <= BUILTIN.len() {
                    return bad("modules may not broadcast central's own messages".into());
                }
                st.broadcast(h.intent, &f.data, order);
            }
            Class::Success => {
                if let Some(m) = st.modules.get_mut(&conn)
                    && m.in_flight == Some(h.dispatch_ref)
                {
                    m.in_flight = None;
                }
                st.pump(conn);
            }
            Class::Reply => {
                let Some((querier, r)) = st.queries.remove(&h.dispatch_ref) else {
                    return bad(format!("reply to unknown query {}", h.dispatch_ref));
                };
                let mut rh = Header::new(Class::Reply, -4, 0, 0);
                rh.data_order = h.data_order;
                rh.class_order = h.class_order;
                rh.msg_ref = r;
                rh.dispatch_ref = r;
                if let Some(m) = st.modules.get_mut(&querier) {
                    let _ = Frame::new(rh, f.class_data, f.data).write_to(&mut m.writer);
                }
            }
            Class::Failure => {}
        }
        Ok(true)
    }
}
