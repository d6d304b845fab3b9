//! Central's answers to the built-in messages: lookups, connect, wait, definitions, handlers,
//! pending limits, the direct-message query, variables. Each decodes the request by the
//! built-in's own format; malformed data drops the connection (the stock central would exit),
//! a request it will not carry out is refused by name.

use super::builtin::{Builtin, CLASS_FORMATS};
use super::state::{Handler, Message, State};
use super::{Central, Next, log, refuse};
use crate::ipc::frame::IpcError;
use crate::ipc::names::*;
use crate::ipc::{Format, Header, Value};

fn fields(v: Value, what: &str) -> Result<Vec<Value>, IpcError> {
    match v {
        Value::Struct(f) => Ok(f),
        other => Err(IpcError::Protocol(format!("malformed {what}: {other:?}"))),
    }
}

fn string(f: &[Value], i: usize, what: &str) -> Result<String, IpcError> {
    match f.get(i) {
        Some(Value::Str(s)) => Ok(s.clone()),
        other => Err(IpcError::Protocol(format!("malformed {what}: field {i} is {other:?}"))),
    }
}

fn int(f: &[Value], i: usize, what: &str) -> Result<i32, IpcError> {
    match f.get(i) {
        Some(Value::Int(x)) => Ok(*x),
        other => Err(IpcError::Protocol(format!("malformed {what}: field {i} is {other:?}"))),
    }
}

impl Central {
    /// Answer built-in `b` (message `name`) of a request frame `h`, its data decoded by the
    /// built-in's format into `request`.
    pub(super) fn builtin(
        &self,
        st: &mut State,
        conn: u64,
        (b, name): (Builtin, &str),
        h: Header,
        request: Value,
    ) -> Result<Next, IpcError> {
        let name = name.to_owned();
        match b {
            Builtin::MsgInfo => {
                let q = fields(request, "msgInfo query")?;
                let wanted = string(&q, 0, "msgInfo query")?;
                // Asked under a handler's name: that handler now knows the message, and later
                // deliveries to it leave the name out, as the stock central's do.
                let handler = string(&q, 1, "msgInfo query")?;
                let id = st.id_of(&wanted);
                if !handler.is_empty() && id.is_some() {
                    for x in st.handlers.iter_mut().filter(|x| x.conn == conn && x.name == handler) {
                        x.knows_message = true;
                    }
                }
                let info = id.and_then(|id| st.message(id).map(|m| (id, m))).map(|(id, m)| {
                    Box::new(Value::Struct(vec![
                        Value::Int(id),
                        Value::Str(m.name.clone()),
                        Value::Int(m.class),
                        Value::Format(m.msg_format.clone()),
                        Value::Format(m.user_format.clone()),
                    ]))
                });
                st.reply_value(conn, h.msg_ref, &name, &Value::Pointer(info));
            }
            Builtin::ClassInfo => {
                let Value::Int(class) = request else {
                    return bad_data(&name);
                };
                let info = CLASS_FORMATS.iter().find(|c| c.0 == class).map(|c| {
                    Box::new(Value::Struct(vec![
                        Value::Int(class),
                        Value::Format(Some(Format::parse(c.1).expect("class format"))),
                    ]))
                });
                st.reply_value(conn, h.msg_ref, &name, &Value::Pointer(info));
            }
            Builtin::ModuleConnect => {
                let q = fields(request, "connect query")?;
                let (module, host) = (string(&q, 0, "connect")?, string(&q, 1, "connect")?);
                if module.is_empty() || module.len() >= 100 || host.len() > 32 {
                    return Err(IpcError::Protocol(format!(
                        "bad module name `{module}` or host `{host}`"
                    )));
                }
                if st.modules.values().any(|m| m.name == module) {
                    log(format!("a second module named `{module}` connected (both are served)"));
                }
                if let Some(m) = st.modules.get_mut(&conn) {
                    (m.name, m.host) = (module.clone(), host.clone());
                }
                if self.config.verbose {
                    log(format!("{module} connected from {host}"));
                }
                let reply = Value::Struct(vec![
                    Value::Struct(vec![Value::Int(VERSION.0), Value::Int(VERSION.1)]),
                    Value::Bool(false),
                ]);
                st.reply_value(conn, h.msg_ref, &name, &reply);
                st.broadcast_value(CONNECT_NOTIFY, &Value::Str(module));
            }
            Builtin::Wait => {
                st.reply_value(conn, h.msg_ref, &name, &Value::Int(1));
                if let Some(m) = st.modules.get_mut(&conn) {
                    m.waiting = true;
                }
                st.pump(conn);
            }
            Builtin::RegisterMessage => return self.register_message(st, conn, request),
            Builtin::RegisterHandler => return self.register_handler(st, conn, request),
            Builtin::DeregisterHandler => {
                let q = fields(request, "deregister")?;
                let (id, message) = (int(&q, 0, "deregister")?, string(&q, 1, "deregister")?);
                st.handlers
                    .retain(|x| !(x.conn == conn && x.id == id && x.message == message));
                st.clean_broadcast();
            }
            Builtin::LimitPending => {
                let q = fields(request, "limitPending")?;
                let (message, module, limit) = (
                    string(&q, 0, "limitPending")?,
                    string(&q, 1, "limitPending")?,
                    int(&q, 2, "limitPending")?,
                );
                if limit < 0 {
                    return refuse(st, conn, &name, format!("negative limit {limit} for `{message}`"));
                }
                let target = st.modules.iter_mut().find(|(_, m)| m.name == module);
                match target {
                    Some((_, m)) => {
                        m.limits.insert(message, limit as usize);
                    }
                    None => return refuse(st, conn, &name, format!("no module `{module}`")),
                }
            }
            Builtin::DirectMsg => {
                let Value::Str(message) = request else {
                    return bad_data(&name);
                };
                match st.direct_handlers(&message) {
                    Some(v) => st.reply_value(conn, h.msg_ref, &name, &v),
                    None => st.central_reply(conn, h.msg_ref, vec![]),
                }
            }
            Builtin::ModuleConnected => {
                let Value::Str(module) = request else {
                    return bad_data(&name);
                };
                let found = st.modules.values().any(|m| m.name == module);
                st.reply_value(conn, h.msg_ref, &name, &Value::Int(found as i32));
            }
            Builtin::HandlerChangeNotify => {
                return refuse(
                    st,
                    conn,
                    &name,
                    "handler-change notification needs direct mode, which prrt's central does not run",
                );
            }
            Builtin::Close => return Ok(Next::Closed),
            Builtin::GetVar(var) => {
                let v = st.var_value(var);
                st.reply_value(conn, h.msg_ref, &name, &v);
            }
            Builtin::Notify | Builtin::WatchVar(_) => {
                return refuse(st, conn, &name, "only central sends it");
            }
        }
        Ok(Next::Serve)
    }

    fn register_message(&self, st: &mut State, conn: u64, v: Value) -> Result<Next, IpcError> {
        let what = REGISTER_MESSAGE;
        let q = fields(v, "define")?;
        let (name, class, mf, uf) = (
            string(&q, 0, what)?,
            int(&q, 1, what)?,
            string(&q, 2, what)?,
            string(&q, 3, what)?,
        );
        if !matches!(class, 3 | 6 | 15) {
            return refuse(
                st,
                conn,
                &format!("the definition of `{name}`"),
                format!("class {class} is not Query, Inform or Broadcast"),
            );
        }
        let parse = |s: &str| {
            if s.is_empty() {
                Ok(None)
            } else {
                Format::parse(s).map(Some)
            }
        };
        let (mf, uf) = match (parse(&mf), parse(&uf)) {
            (Ok(a), Ok(b)) => (a, b),
            (Err(e), _) | (_, Err(e)) => {
                return refuse(st, conn, &format!("the definition of `{name}`"), e.to_string());
            }
        };
        match st.id_of(&name) {
            Some(id) if st.message(id).is_some_and(|m| m.builtin.is_some()) => {
                return refuse(
                    st,
                    conn,
                    &format!("the definition of `{name}`"),
                    "it is one of central's own messages",
                );
            }
            // Re-defining replaces the formats, as the stock central does.
            Some(id) => {
                let m = &mut st.messages[id as usize - 1];
                (m.class, m.msg_format, m.user_format) = (class, mf, uf);
            }
            None => st.messages.push(Message {
                name: name.clone(),
                class,
                msg_format: mf,
                user_format: uf,
                builtin: None,
            }),
        }
        // A handler may have come first: the broadcast list follows the message's class.
        let handled = st.handlers.iter().any(|h| h.message == name);
        if class == 15 && handled {
            st.record_broadcast(&name, true);
        } else if class != 15 {
            st.record_broadcast(&name, false);
        }
        Ok(Next::Serve)
    }

    fn register_handler(&self, st: &mut State, conn: u64, v: Value) -> Result<Next, IpcError> {
        let what = REGISTER_HANDLER;
        let q = fields(v, "subscribe")?;
        let (id, message, hname) = (int(&q, 0, what)?, string(&q, 1, what)?, string(&q, 2, what)?);
        if id < 0 {
            return refuse(
                st,
                conn,
                &format!("the handler of `{message}`"),
                format!("handler id {id} < 0"),
            );
        }
        let defined = st
            .id_of(&message)
            .and_then(|i| st.message(i))
            .map(|m| (m.class, m.builtin));
        if let Some((_, Some(b))) = defined
            && !matches!(b, Builtin::Notify | Builtin::WatchVar(_))
        {
            return refuse(
                st,
                conn,
                &format!("the handler of `{message}`"),
                "central handles it itself",
            );
        }
        // As the stock central: the list changes (and watchers hear of it) before the new
        // handler is in place; a handler of a message not yet defined counts as a broadcast.
        if matches!(defined, Some((15, _))) {
            st.record_broadcast(&message, true);
        }
        st.handlers.retain(|x| !(x.conn == conn && x.name == hname));
        st.handlers.push(Handler {
            conn,
            id,
            message: message.clone(),
            name: hname,
            knows_message: false,
        });
        if defined.is_none() {
            st.record_broadcast(&message, true);
        }
        Ok(Next::Serve)
    }
}

fn bad_data(name: &str) -> Result<Next, IpcError> {
    Err(IpcError::Protocol(format!("malformed data for `{name}`")))
}
