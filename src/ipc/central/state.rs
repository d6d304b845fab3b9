//! Central's tables (messages, modules, handlers, pending queries, the broadcast list) and
//! the routing built on them: deliveries with per-module capacity 1, the message name sent
//! only on a module's first delivery of a message, pending limits, and the replies central
//! makes itself (class 0, intent -4, as the stock central sends them).

use super::builtin::{Builtin, TABLE, Var, watch_name};
use crate::ipc::frame::Frame;
use crate::ipc::{ByteOrder, Class, Format, Header, Value, Writer, encode};
use std::collections::{HashMap, VecDeque};
use std::net::TcpStream;

pub struct Message {
    pub name: String,
    pub class: i32,
    pub msg_format: Option<Format>,
    pub user_format: Option<Format>,
    pub builtin: Option<Builtin>,
}

/// A delivery waiting for the module's capacity.
pub struct Delivery {
    pub frame: Frame,
    pub msg_id: i32,
}

impl Delivery {
    fn handler_id(&self) -> i32 {
        self.frame.header.intent
    }
}

pub struct Module {
    pub name: String,
    pub host: String,
    /// The peer's address, and when it connected.
    pub peer: String,
    pub opened: std::time::Instant,
    pub writer: TcpStream,
    /// Has it sent the wait query (central delivers nothing before)?
    pub waiting: bool,
    /// Deliveries not yet sent; one broadcast is in flight until its Success.
    pub queue: VecDeque<Delivery>,
    pub in_flight: Option<i32>,
    /// Pending limits set with `x_ipc_limitPendingMsg`: message name -> most kept queued.
    pub limits: HashMap<String, usize>,
}

pub struct Handler {
    pub conn: u64,
    pub id: i32,
    pub message: String,
    pub name: String,
    /// Has the module looked the message up under this handler's name? Until it has, every
    /// delivery carries the message name as class data (libipc looks it up on the first one).
    pub knows_message: bool,
}

/// libipc's `STR_LIST`: the strings, and an allocated size that grows in steps of 4 and never
/// shrinks (unused slots travel as empty strings).
#[derive(Default)]
pub struct StrList {
    pub items: Vec<String>,
    pub size: usize,
}

impl StrList {
    pub fn push_unique(&mut self, s: &str) -> bool {
        if self.items.iter().any(|x| x == s) {
            return false;
        }
        if self.items.len() == self.size {
            self.size += 4;
        }
        self.items.push(s.to_owned());
        true
    }
    pub fn remove(&mut self, s: &str) -> bool {
        let before = self.items.len();
        self.items.retain(|x| x != s);
        self.items.len() != before
    }
    pub fn value(&self) -> Value {
        let mut slots: Vec<Value> = self.items.iter().map(|s| Value::Str(s.clone())).collect();
        slots.resize(self.size, Value::Str(String::new()));
        Value::Struct(vec![
            Value::Int(self.items.len() as i32),
            Value::Int(self.size as i32),
            Value::Array(slots),
        ])
    }
}

#[derive(Default)]
pub struct State {
    pub messages: Vec<Message>,
    pub modules: HashMap<u64, Module>,
    pub handlers: Vec<Handler>,
    /// Central's dispatch id of a forwarded query -> (querier, its msg_ref).
    pub queries: HashMap<i32, (u64, i32)>,
    pub broadcast_msgs: StrList,
    pub tapped_msgs: StrList,
    next_dispatch: i32,
    pub next_conn: u64,
}

impl State {
    pub fn new() -> State {
        let mut st = State::default();
        for &(builtin, name, class, mf, uf) in TABLE {
            let parse = |f: Option<&str>| f.map(|f| Format::parse(f).expect("built-in format"));
            st.messages.push(Message {
                name: name.into(),
                class,
                msg_format: parse(mf),
                user_format: parse(uf),
                builtin: Some(builtin),
            });
        }
        st
    }
    pub fn id_of(&self, name: &str) -> Option<i32> {
        self.messages.iter().position(|m| m.name == name).map(|i| i as i32 + 1)
    }
    pub fn message(&self, id: i32) -> Option<&Message> {
        (id >= 1).then(|| self.messages.get(id as usize - 1)).flatten()
    }
    fn dispatch(&mut self) -> i32 {
        self.next_dispatch += 1;
        self.next_dispatch
    }
    pub fn module_name(&self, conn: u64) -> String {
        match self.modules.get(&conn) {
            Some(m) if !m.name.is_empty() => m.name.clone(),
            _ => "?".into(),
        }
    }

    /// Send the next queued delivery of `conn` if none is in flight.
    pub fn pump(&mut self, conn: u64) {
        let Some(m) = self.modules.get_mut(&conn) else { return };
        while m.waiting && m.in_flight.is_none() {
            let Some(d) = m.queue.pop_front() else {
                return;
            };
            let known = self.messages.get(d.msg_id as usize - 1).is_some_and(|msg| {
                self.handlers
                    .iter()
                    .any(|h| h.conn == conn && h.id == d.handler_id() && h.message == msg.name && h.knows_message)
            });
            let mut frame = d.frame;
            if known {
                frame.class_data.clear();
                frame.header.class_len = 0;
            }
            let needs_ack = frame.header.class == Class::Broadcast;
            if frame.write_to(&mut m.writer).is_ok() && needs_ack {
                m.in_flight = Some(frame.header.msg_ref);
            }
        }
    }

    /// Queue `frame` (a delivery of message `msg_id`) for `conn`, honouring its pending limit.
    fn deliver(&mut self, conn: u64, frame: Frame, msg_id: i32) {
        if let Some(m) = self.modules.get_mut(&conn) {
            m.queue.push_back(Delivery { frame, msg_id });
            let limit = match self.messages.get(msg_id as usize - 1) {
                Some(msg) if !m.limits.is_empty() => m.limits.get(&msg.name).copied(),
                _ => None,
            };
            if let Some(limit) = limit {
                // Drop the oldest queued deliveries of this message beyond the limit.
                let mut n = m.queue.iter().filter(|d| d.msg_id == msg_id).count();
                m.queue.retain(|d| {
                    let drop = n > limit && d.msg_id == msg_id;
                    n -= drop as usize;
                    !drop
                });
            }
        }
        self.pump(conn);
    }

    /// A delivery frame of message `id` to handler `hid`, carrying the message name as class
    /// data (removed again at send time when the module already knows the name).
    fn delivery(&mut self, class: Class, id: i32, hid: i32, data: Vec<u8>, order: ByteOrder) -> Frame {
        let name = self.message(id).map(|m| m.name.clone()).unwrap_or_default();
        let mut cw = Writer::new(order);
        cw.string(&name);
        let mut h = Header::new(class, hid, 0, 0);
        h.data_order = order;
        h.class_order = order;
        h.msg_ref = self.dispatch();
        Frame::new(h, cw.buf, data)
    }

    /// Broadcast `data` (encoded in `order`) as message `id` to every handler of it.
    pub fn broadcast(&mut self, id: i32, data: &[u8], order: ByteOrder) {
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
            let f = self.delivery(Class::Broadcast, id, hid, data.to_vec(), order);
            self.deliver(conn, f, id);
        }
    }

    /// Broadcast a value central makes (in this machine's order) as message `name`.
    pub fn broadcast_value(&mut self, name: &str, v: &Value) {
        let Some(id) = self.id_of(name) else { return };
        let Some(f) = self.message(id).and_then(|m| m.msg_format.clone()) else {
            return;
        };
        let order = ByteOrder::native();
        if let Ok(data) = encode(&f, v, order) {
            self.broadcast(id, &data, order);
        }
    }

    /// Hand a user query to the module handling it; `false` when none does.
    pub fn forward_query(&mut self, id: i32, from: u64, msg_ref: i32, data: Vec<u8>, order: ByteOrder) -> bool {
        let Some(name) = self.message(id).map(|m| m.name.clone()) else {
            return false;
        };
        let Some((conn, hid)) = self.handlers.iter().find(|x| x.message == name).map(|x| (x.conn, x.id)) else {
            return false;
        };
        let f = self.delivery(Class::Query, id, hid, data, order);
        self.queries.insert(f.header.msg_ref, (from, msg_ref));
        self.deliver(conn, f, id);
        true
    }

    /// A reply central makes itself: class 0, intent -4, parent and dispatch 0, the querier's
    /// msg_ref; `data` empty is the null reply.
    pub fn central_reply(&mut self, conn: u64, to_ref: i32, data: Vec<u8>) {
        if let Some(m) = self.modules.get_mut(&conn) {
            let _ = Frame::new(Header::central(-4, to_ref), vec![], data).write_to(&mut m.writer);
        }
    }

    /// Encode `v` by built-in `name`'s reply format and send it as central's reply.
    pub fn reply_value(&mut self, conn: u64, to_ref: i32, name: &str, v: &Value) {
        let f = self
            .id_of(name)
            .and_then(|id| self.message(id))
            .and_then(|m| m.user_format.clone());
        let data = f
            .and_then(|f| encode(&f, v, ByteOrder::native()).ok())
            .unwrap_or_default();
        self.central_reply(conn, to_ref, data);
    }

    /// Keep the broadcast list up to date and push each change to its watchers.
    pub fn record_broadcast(&mut self, name: &str, active: bool) {
        let changed = if active {
            self.broadcast_msgs.push_unique(name)
        } else {
            self.broadcast_msgs.remove(name)
        };
        if changed {
            let v = self.broadcast_msgs.value();
            self.broadcast_value(watch_name(Var::BroadcastMsgs), &v);
        }
    }

    /// Drop defined broadcast messages that have no handler left from the list.
    pub fn clean_broadcast(&mut self) {
        let idle: Vec<String> = self
            .broadcast_msgs
            .items
            .iter()
            .filter(|n| self.id_of(n).is_some() && !self.handlers.iter().any(|h| &h.message == *n))
            .cloned()
            .collect();
        for n in idle {
            self.record_broadcast(&n, false);
        }
    }

    /// The current value of one of central's variables.
    pub fn var_value(&self, var: Var) -> Value {
        match var {
            Var::BroadcastMsgs => self.broadcast_msgs.value(),
            Var::TappedMsgs => self.tapped_msgs.value(),
            Var::TerminalLog | Var::FileLog => {
                let (file, flags) = super::builtin::log_var(var);
                let mut v = vec![Value::Pointer(file.map(|w| Box::new(Value::Int(w))))];
                v.extend(flags.iter().map(|&x| Value::Int(x)));
                Value::Struct(v)
            }
        }
    }

    /// The handlers of `name` as `x_ipc_directMsgQuery` lists them (all of a broadcast's, the
    /// first of any other message's), or `None` when there are none.
    pub fn direct_handlers(&self, name: &str) -> Option<Value> {
        let broadcast = self
            .id_of(name)
            .and_then(|id| self.message(id))
            .is_some_and(|m| m.class == 15);
        let list: Vec<Value> = self
            .handlers
            .iter()
            .filter(|h| h.message == name)
            .take(if broadcast { usize::MAX } else { 1 })
            .map(|h| {
                let (module, host) = self
                    .modules
                    .get(&h.conn)
                    .map(|m| (m.name.clone(), m.host.clone()))
                    .unwrap_or_default();
                Value::Struct(vec![
                    Value::Int(h.id),
                    Value::Int(0),
                    Value::Int(0),
                    Value::Int(-1),
                    Value::Str(host),
                    Value::Str(module),
                ])
            })
            .collect();
        (!list.is_empty()).then(|| Value::Struct(vec![Value::Int(list.len() as i32), Value::Array(list)]))
    }
}
