//! An IPC module: connect (with the wait query), define with a format check, subscribe,
//! publish, acknowledge every delivery, query and respond, close. Every blocking call has a
//! timeout. A reader thread turns the socket into a channel, so timeouts never cut a frame.

use super::frame::{DEFAULT_MAX_FRAME, Frame, IpcError};
use super::names::*;
use super::{
    ByteOrder, Class, Format, Header, Reader, Value, Writer, decode, decode_envelope, encode, encode_envelope,
};
use std::collections::{HashMap, VecDeque};
use std::io::Read;
use std::net::{Shutdown, TcpStream, ToSocketAddrs};
use std::sync::mpsc::{Receiver, RecvTimeoutError, channel};
use std::time::{Duration, Instant};

/// What central knows about a message.
#[derive(Clone, Debug, PartialEq)]
pub struct MsgInfo {
    pub id: i32,
    pub name: String,
    pub class: i32,
    pub msg_format: Option<Format>,
    pub user_format: Option<Format>,
}

impl MsgInfo {
    /// Is this a variable-length message (data in the `{int, <byte:1>}` envelope)?
    fn enveloped(&self) -> bool {
        self.msg_format.as_ref().is_some_and(|f| f.to_string() == ENVELOPE)
    }
    /// Decode a delivery's data.
    pub fn decode(&self, data: &[u8], order: ByteOrder) -> Result<Value, IpcError> {
        if self.enveloped() {
            let user = decode_envelope(data, order)?;
            let f = self.user_format.as_ref().ok_or_else(|| IpcError::Message {
                name: self.name.clone(),
                why: "no user format".into(),
            })?;
            return Ok(decode(f, user, order)?);
        }
        match &self.msg_format {
            Some(f) => Ok(decode(f, data, order)?),
            None => Ok(Value::Struct(vec![])),
        }
    }
}

/// Something central delivered.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    /// A published message, already acknowledged.
    Message { name: String, value: Value },
    /// A query for a message this module handles; answer it with [`Client::respond`].
    Query {
        name: String,
        value: Value,
        token: QueryToken,
    },
}

/// Identifies a query delivery to answer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct QueryToken {
    msg_ref: i32,
}

pub struct Client {
    stream: TcpStream,
    frames: Receiver<Result<Frame, String>>,
    /// Frames that arrived while a query waited for its reply.
    pending: VecDeque<Frame>,
    order: ByteOrder,
    next_ref: i32,
    info: HashMap<String, MsgInfo>,
    /// handler id -> message name.
    handlers: HashMap<i32, String>,
    next_handler: i32,
    pub timeout: Duration,
    pub module: String,
    /// The protocol version central reported at connect (major, minor).
    pub version: (i32, i32),
}

/// `host[:port]` to an address, port 1381 by default (as `CENTRALHOST`).
pub fn central_address(s: &str) -> String {
    if s.rsplit_once(':').is_some_and(|(_, p)| p.parse::<u16>().is_ok()) {
        s.to_owned()
    } else {
        format!("{s}:1381")
    }
}

impl Client {
    /// Connect to central at `addr` as `module`, with the full handshake.
    pub fn connect(addr: &str, module: &str, timeout: Duration) -> Result<Client, IpcError> {
        let addr = central_address(addr);
        let sock = addr
            .to_socket_addrs()?
            .next()
            .ok_or_else(|| IpcError::Protocol(format!("cannot resolve {addr}")))?;
        let stream = TcpStream::connect_timeout(&sock, timeout)?;
        stream.set_nodelay(true)?;
        stream.set_write_timeout(Some(timeout))?;
        let mut rd = stream.try_clone()?;
        rd.set_read_timeout(Some(timeout))?;
        // Central speaks first: the msgInfo query id, raw, then its two format trees.
        let mut id = [0u8; 4];
        rd.read_exact(&mut id)
            .map_err(|_| IpcError::Timeout(timeout.as_millis() as u64, "central's greeting".into()))?;
        let msg_info_id = i32::from_be_bytes(id);
        for _ in 0..2 {
            let f = Frame::read_from(&mut rd, DEFAULT_MAX_FRAME)?;
            Format::from_tree_bytes(&f.data, f.header.data_order)?;
        }
        rd.set_read_timeout(None)?;
        let (tx, frames) = channel();
        std::thread::spawn(move || {
            loop {
                let r = Frame::read_from(&mut rd, DEFAULT_MAX_FRAME).map_err(|e| e.to_string());
                let stop = r.is_err();
                if tx.send(r).is_err() || stop {
                    break;
                }
            }
        });
        let mut c = Client {
            stream,
            frames,
            pending: VecDeque::new(),
            order: ByteOrder::native(),
            next_ref: 1,
            info: HashMap::new(),
            handlers: HashMap::new(),
            next_handler: 2,
            timeout,
            module: module.to_owned(),
            version: (0, 0),
        };
        c.info.insert(
            MSG_INFO.into(),
            MsgInfo {
                id: msg_info_id,
                name: MSG_INFO.into(),
                class: 3,
                msg_format: Some(Format::parse(MSG_INFO_QUERY)?),
                user_format: Some(Format::parse(MSG_INFO_REPLY)?),
            },
        );
        let host = hostname();
        let reply = c.query_builtin(
            MODULE_CONNECT,
            &Value::Struct(vec![Value::Str(module.into()), Value::Str(host)]),
        )?;
        let ver: &[Value] = match &reply {
            Value::Struct(v) => match v.first() {
                Some(Value::Struct(ver)) => ver,
                _ => &[],
            },
            _ => &[],
        };
        let [Value::Int(3), minor @ ..] = ver else {
            return Err(IpcError::Protocol(format!("central is not IPC 3.x: {reply:?}")));
        };
        c.version = (3, if let [Value::Int(m), ..] = minor { *m } else { 0 });
        c.query_builtin(WAIT, &Value::Struct(vec![]))?;
        Ok(c)
    }

    fn fresh_ref(&mut self) -> i32 {
        let r = self.next_ref;
        self.next_ref += 1;
        r
    }

    fn send(&mut self, f: Frame) -> Result<(), IpcError> {
        f.write_to(&mut self.stream)
    }

    /// Write bytes to central as they are, unchecked: for conformance and fault tests, and
    /// for probing a central with a frame prrt would not build.
    pub fn send_raw(&mut self, bytes: &[u8]) -> Result<(), IpcError> {
        use std::io::Write;
        self.stream.write_all(bytes)?;
        Ok(())
    }

    /// The next frame from central, from the backlog first.
    fn next_frame(&mut self, deadline: Instant) -> Result<Option<Frame>, IpcError> {
        if let Some(f) = self.pending.pop_front() {
            return Ok(Some(f));
        }
        let left = deadline.saturating_duration_since(Instant::now());
        match self.frames.recv_timeout(left) {
            Ok(Ok(f)) => Ok(Some(f)),
            Ok(Err(e)) => Err(IpcError::Protocol(format!("central: {e}"))),
            Err(RecvTimeoutError::Timeout) => Ok(None),
            Err(RecvTimeoutError::Disconnected) => Err(IpcError::Closed),
        }
    }

    /// Send a query frame and wait for its reply, keeping other frames for later.
    fn query_frame(&mut self, id: i32, data: Vec<u8>, what: &str) -> Result<Frame, IpcError> {
        let r = self.fresh_ref();
        let mut h = Header::new(Class::Query, id, 0, 0);
        h.msg_ref = r;
        self.send(Frame::new(h, vec![], data))?;
        let deadline = Instant::now() + self.timeout;
        let mut held = Vec::new();
        let out = loop {
            let Some(f) = self
                .frames
                .recv_timeout(deadline.saturating_duration_since(Instant::now()))
                .ok()
            else {
                break Err(IpcError::Timeout(
                    self.timeout.as_millis() as u64,
                    format!("the reply to {what}"),
                ));
            };
            let f = f.map_err(|e| IpcError::Protocol(format!("central: {e}")))?;
            let h = f.header;
            if h.intent == -4 && h.msg_ref == r {
                if h.class == Class::Failure {
                    break Err(IpcError::Message {
                        name: what.into(),
                        why: "central answered with Failure".into(),
                    });
                }
                break Ok(f);
            }
            held.push(f);
        };
        self.pending.extend(held);
        out
    }

    fn query_builtin(&mut self, name: &str, v: &Value) -> Result<Value, IpcError> {
        let info = self.lookup(name)?.ok_or_else(|| IpcError::Message {
            name: name.into(),
            why: "central does not know it".into(),
        })?;
        let data = match &info.msg_format {
            Some(f) => encode(f, v, self.order)?,
            None => vec![],
        };
        let reply = self.query_frame(info.id, data, name)?;
        match &info.user_format {
            Some(f) => Ok(decode(f, &reply.data, reply.header.data_order)?),
            None => Ok(Value::Struct(vec![])),
        }
    }

    /// The value of one of central's global variables (`V_get_<var>`), `None` when central
    /// has no such variable.
    pub fn central_var(&mut self, var: &str) -> Result<Option<Value>, IpcError> {
        let name = format!("V_get_{var}");
        if self.lookup(&name)?.is_none() {
            return Ok(None);
        }
        self.query_builtin(&name, &Value::Struct(vec![])).map(Some)
    }

    /// What central knows about `name` (`None`: not defined).
    pub fn lookup(&mut self, name: &str) -> Result<Option<MsgInfo>, IpcError> {
        if let Some(i) = self.info.get(name) {
            return Ok(Some(i.clone()));
        }
        let id = self.info[MSG_INFO].id;
        let q = Format::parse(MSG_INFO_QUERY)?;
        let data = encode(
            &q,
            &Value::Struct(vec![Value::Str(name.into()), Value::Str(String::new())]),
            self.order,
        )?;
        let reply = self.query_frame(id, data, "x_ipc_msgInfoMsg")?;
        let v = decode(&Format::parse(MSG_INFO_REPLY)?, &reply.data, reply.header.data_order)?;
        let Value::Pointer(Some(b)) = v else { return Ok(None) };
        let Value::Struct(f) = *b else {
            return Err(IpcError::Protocol("malformed msgInfo reply".into()));
        };
        let (Some(Value::Int(id)), Some(Value::Str(n)), Some(Value::Int(class))) = (f.first(), f.get(1), f.get(2))
        else {
            return Err(IpcError::Protocol("malformed msgInfo reply".into()));
        };
        if *id < 0 {
            return Err(IpcError::Message {
                name: name.into(),
                why: "central runs it in direct mode, which prrt does not speak".into(),
            });
        }
        let fmt = |i: usize| match f.get(i) {
            Some(Value::Format(x)) => x.clone(),
            _ => None,
        };
        let info = MsgInfo {
            id: *id,
            name: n.clone(),
            class: *class,
            msg_format: fmt(3),
            user_format: fmt(4),
        };
        self.info.insert(name.into(), info.clone());
        Ok(Some(info))
    }

    /// Define a variable-length broadcast message with `user_format`, refusing when a peer has
    /// already defined it differently; then check central agrees.
    pub fn define(&mut self, name: &str, user_format: &str) -> Result<(), IpcError> {
        let want = Format::parse(user_format)?;
        self.info.remove(name);
        if let Some(have) = self.lookup(name)?
            && let Some(theirs) = &have.user_format
            && *theirs != want
        {
            return Err(IpcError::Message {
                name: name.into(),
                why: format!("a peer defined it as `{theirs}`, we are configured for `{want}`"),
            });
        }
        let reg = self
            .lookup(REGISTER_MESSAGE)?
            .ok_or_else(|| IpcError::Protocol("no register message".into()))?;
        let v = Value::Struct(vec![
            Value::Str(name.into()),
            Value::Int(15),
            Value::Str(ENVELOPE.into()),
            Value::Str(want.to_string()),
        ]);
        let data = encode(&Format::parse(REGISTER_MESSAGE_FORMAT)?, &v, self.order)?;
        let r = self.fresh_ref();
        let mut h = Header::new(Class::Inform, reg.id, 0, 0);
        h.msg_ref = r;
        self.send(Frame::new(h, vec![], data))?;
        self.info.remove(name);
        match self.lookup(name)? {
            Some(i) if i.user_format.as_ref() == Some(&want) => Ok(()),
            Some(i) => Err(IpcError::Message {
                name: name.into(),
                why: format!(
                    "central holds `{}`, we defined `{want}`",
                    i.user_format.map_or("none".into(), |f| f.to_string())
                ),
            }),
            None => Err(IpcError::Message {
                name: name.into(),
                why: "central did not register it".into(),
            }),
        }
    }

    /// Receive `name` (deliveries come from [`Client::next_event`]); returns the handler id.
    pub fn subscribe(&mut self, name: &str) -> Result<i32, IpcError> {
        self.lookup(name)?.ok_or_else(|| IpcError::Message {
            name: name.into(),
            why: "not defined".into(),
        })?;
        let id = self.next_handler;
        self.next_handler += 1;
        let reg = self
            .lookup(REGISTER_HANDLER)?
            .ok_or_else(|| IpcError::Protocol("no handler message".into()))?;
        let v = Value::Struct(vec![
            Value::Int(id),
            Value::Str(name.into()),
            Value::Str(format!("{}_{name}_{id}", self.module)),
        ]);
        let data = encode(&Format::parse(REGISTER_HANDLER_FORMAT)?, &v, self.order)?;
        let mut h = Header::new(Class::Inform, reg.id, 0, 0);
        h.msg_ref = self.fresh_ref();
        self.send(Frame::new(h, vec![], data))?;
        self.handlers.insert(id, name.into());
        // Informs have no reply. A lookup under the handler's name is the round trip that makes
        // sure central registered the handler before anyone relies on it; it is also what
        // libipc asks on a handler's first delivery, after which the stock central leaves the
        // message name out of the deliveries.
        self.lookup_for_handler(name, &format!("{}_{name}_{id}", self.module))?;
        Ok(id)
    }

    /// Look `name` up as handled by `handler` (a round trip; the answer is not needed).
    fn lookup_for_handler(&mut self, name: &str, handler: &str) -> Result<(), IpcError> {
        let id = self.info[MSG_INFO].id;
        let data = encode(
            &Format::parse(MSG_INFO_QUERY)?,
            &Value::Struct(vec![Value::Str(name.into()), Value::Str(handler.into())]),
            self.order,
        )?;
        self.query_frame(id, data, MSG_INFO).map(|_| ())
    }

    /// Publish `v` as `name` (looked up, never a hard-coded id).
    pub fn publish(&mut self, name: &str, v: &Value) -> Result<(), IpcError> {
        let info = self.lookup(name)?.ok_or_else(|| IpcError::Message {
            name: name.into(),
            why: "not defined".into(),
        })?;
        let f = info.user_format.clone().ok_or_else(|| IpcError::Message {
            name: name.into(),
            why: "no user format".into(),
        })?;
        let data = encode_envelope(&f, v, self.order)?;
        let mut h = Header::new(Class::Broadcast, info.id, 0, 0);
        h.msg_ref = self.fresh_ref();
        self.send(Frame::new(h, vec![], data))
    }

    /// Ask the module handling `name` and wait for its reply (decoded by `reply_name`'s format).
    pub fn query(&mut self, name: &str, v: &Value, reply_name: &str) -> Result<Value, IpcError> {
        let info = self.lookup(name)?.ok_or_else(|| IpcError::Message {
            name: name.into(),
            why: "not defined".into(),
        })?;
        let f = info.user_format.clone().unwrap_or(Format::Struct(vec![]));
        let data = encode_envelope(&f, v, self.order)?;
        let reply = self.query_frame(info.id, data, name)?;
        let rinfo = self.lookup(reply_name)?.ok_or_else(|| IpcError::Message {
            name: reply_name.into(),
            why: "not defined".into(),
        })?;
        rinfo.decode(&reply.data, reply.header.data_order)
    }

    /// Answer a query delivery with `v` as message `reply_name`.
    pub fn respond(&mut self, token: QueryToken, reply_name: &str, v: &Value) -> Result<(), IpcError> {
        let info = self.lookup(reply_name)?.ok_or_else(|| IpcError::Message {
            name: reply_name.into(),
            why: "not defined".into(),
        })?;
        let f = info.user_format.clone().unwrap_or(Format::Struct(vec![]));
        let data = encode_envelope(&f, v, self.order)?;
        let mut cw = Writer::new(self.order);
        cw.string(reply_name);
        let mut h = Header::new(Class::Reply, -1, 0, 0);
        h.dispatch_ref = token.msg_ref;
        h.parent_ref = token.msg_ref;
        self.send(Frame::new(h, cw.buf, data))
    }

    /// The next delivery within `timeout` (`None`: nothing came). Every Broadcast delivery is
    /// acknowledged, even one this module cannot decode, or central would send no more.
    pub fn next_event(&mut self, timeout: Duration) -> Result<Option<Event>, IpcError> {
        let deadline = Instant::now() + timeout;
        while let Some(f) = self.next_frame(deadline)? {
            let h = f.header;
            match h.class {
                Class::Broadcast => {
                    let mut ack = Header::new(Class::Success, -1, 0, 0);
                    ack.dispatch_ref = h.msg_ref;
                    ack.parent_ref = h.msg_ref;
                    self.send(Frame::new(ack, vec![], vec![]))?;
                    let Some(name) = self.handlers.get(&h.intent).cloned() else {
                        continue;
                    };
                    let info = self.lookup(&name)?.ok_or_else(|| IpcError::Message {
                        name: name.clone(),
                        why: "vanished".into(),
                    })?;
                    let value = info.decode(&f.data, h.data_order)?;
                    return Ok(Some(Event::Message { name, value }));
                }
                Class::Query => {
                    let name = Reader::new(&f.class_data, h.class_order)
                        .string()
                        .ok()
                        .or_else(|| self.handlers.get(&h.intent).cloned())
                        .unwrap_or_default();
                    let info = self.lookup(&name)?.ok_or_else(|| IpcError::Message {
                        name: name.clone(),
                        why: "unknown query".into(),
                    })?;
                    let value = info.decode(&f.data, h.data_order)?;
                    return Ok(Some(Event::Query {
                        name,
                        value,
                        token: QueryToken { msg_ref: h.msg_ref },
                    }));
                }
                _ => {}
            }
        }
        Ok(None)
    }

    /// Clean close: tell central, then shut the socket.
    pub fn close(mut self) -> Result<(), IpcError> {
        if let Some(c) = self.lookup(CLOSE)? {
            let mut h = Header::new(Class::Inform, c.id, 0, 0);
            h.msg_ref = self.fresh_ref();
            self.send(Frame::new(h, vec![], vec![]))?;
        }
        let _ = self.stream.shutdown(Shutdown::Both);
        Ok(())
    }
}

/// This machine's name, at most 32 characters (central's limit).
pub(crate) fn hostname() -> String {
    let mut buf = [0u8; 64];
    // SAFETY: gethostname writes at most `buf.len()` bytes into a buffer we own.
    let ok = unsafe { libc::gethostname(buf.as_mut_ptr() as *mut libc::c_char, buf.len()) } == 0;
    let s = if ok {
        let n = buf.iter().position(|&b| b == 0).unwrap_or(buf.len());
        String::from_utf8_lossy(&buf[..n]).into_owned()
    } else {
        "localhost".into()
    };
    s.chars().take(32).collect()
}
