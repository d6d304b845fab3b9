//! The built-in messages central answers itself, with the classes and formats the stock IPC
//! 3.9.1 central registers them with, and the fixed data it answers with. libipc queries every
//! one of them while a C module connects, defines and subscribes, and gives up when one is
//! not answered (the recorded traces in `tests/data/ipc-traces/` show each exchange).

use crate::ipc::names::*;

/// A central global variable that libipc reads or watches.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Var {
    TerminalLog,
    FileLog,
    TappedMsgs,
    BroadcastMsgs,
}

/// What a built-in message does when a module sends it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Builtin {
    MsgInfo,
    ClassInfo,
    ModuleConnect,
    Wait,
    RegisterMessage,
    RegisterHandler,
    DeregisterHandler,
    LimitPending,
    DirectMsg,
    ModuleConnected,
    HandlerChangeNotify,
    Close,
    /// Broadcasts central sends and modules only receive.
    Notify,
    GetVar(Var),
    WatchVar(Var),
}

/// One built-in: what it does, its name, IPC class, message format and reply format.
pub type Entry = (Builtin, &'static str, i32, Option<&'static str>, Option<&'static str>);

const Q: i32 = 3;
const I: i32 = 6;
const B: i32 = 15;

/// A variable's read: a query with no data, answered with the value.
const fn get(var: Var, name: &'static str, format: &'static str) -> Entry {
    (Builtin::GetVar(var), name, Q, None, Some(format))
}

/// A variable's watch: the broadcast central sends to its handlers when the value changes.
const fn watch(var: Var, name: &'static str, format: &'static str) -> Entry {
    (Builtin::WatchVar(var), name, B, Some(format), None)
}

/// Every built-in, in the order central numbers them (ids 1, 2, ...). The msgInfo query is
/// first: its id is the raw i32 of central's greeting.
pub const TABLE: &[Entry] = &[
    (
        Builtin::MsgInfo,
        MSG_INFO,
        Q,
        Some(MSG_INFO_QUERY),
        Some(MSG_INFO_REPLY),
    ),
    (
        Builtin::ClassInfo,
        CLASS_INFO,
        Q,
        Some(CLASS_INFO_QUERY),
        Some(CLASS_INFO_REPLY),
    ),
    (
        Builtin::ModuleConnect,
        MODULE_CONNECT,
        Q,
        Some(MODULE_CONNECT_QUERY),
        Some(MODULE_CONNECT_REPLY),
    ),
    (Builtin::Wait, WAIT, Q, None, Some("int")),
    (
        Builtin::RegisterMessage,
        REGISTER_MESSAGE,
        I,
        Some(REGISTER_MESSAGE_FORMAT),
        None,
    ),
    (
        Builtin::RegisterHandler,
        REGISTER_HANDLER,
        I,
        Some(REGISTER_HANDLER_FORMAT),
        None,
    ),
    (
        Builtin::DeregisterHandler,
        DEREGISTER_HANDLER,
        I,
        Some(REGISTER_HANDLER_FORMAT),
        None,
    ),
    (
        Builtin::LimitPending,
        LIMIT_PENDING,
        I,
        Some(LIMIT_PENDING_FORMAT),
        None,
    ),
    (
        Builtin::DirectMsg,
        DIRECT_MSG,
        Q,
        Some("string"),
        Some(DIRECT_MSG_REPLY),
    ),
    (
        Builtin::ModuleConnected,
        MODULE_CONNECTED,
        Q,
        Some("string"),
        Some("int"),
    ),
    (
        Builtin::HandlerChangeNotify,
        HANDLER_CHANGE_NOTIFY,
        I,
        Some("string"),
        None,
    ),
    (Builtin::Close, CLOSE, I, None, None),
    (Builtin::Notify, CONNECT_NOTIFY, B, Some("string"), None),
    (Builtin::Notify, DISCONNECT_NOTIFY, B, Some("string"), None),
    get(Var::TerminalLog, "V_get_CENTRAL_TERMINAL_LOG_VAR", LOG_VAR),
    watch(Var::TerminalLog, "V_watch_CENTRAL_TERMINAL_LOG_VAR", LOG_VAR),
    get(Var::FileLog, "V_get_CENTRAL_FILE_LOG_VAR", LOG_VAR),
    watch(Var::FileLog, "V_watch_CENTRAL_FILE_LOG_VAR", LOG_VAR),
    get(Var::TappedMsgs, "V_get_X_IPC_TAPPED_MSG_VAR", STR_LIST),
    watch(Var::TappedMsgs, "V_watch_X_IPC_TAPPED_MSG_VAR", STR_LIST),
    get(Var::BroadcastMsgs, "V_get_X_IPC_BROADCAST_MSG_VAR", STR_LIST),
    watch(Var::BroadcastMsgs, "V_watch_X_IPC_BROADCAST_MSG_VAR", STR_LIST),
];

/// The name of the watch message of `var`.
pub fn watch_name(var: Var) -> &'static str {
    TABLE
        .iter()
        .find(|e| e.0 == Builtin::WatchVar(var))
        .map(|e| e.1)
        .expect("every variable has a watch message")
}

/// The class-data formats the stock central reports to `x_ipc_classInfoMsg` (libipc asks for
/// these ten while connecting); any other class has none (a null reply pointer).
pub const CLASS_FORMATS: &[(i32, &str)] = &[
    (2, "string"),
    (4, "int"),
    (5, "{int, int}"),
    (7, "int"),
    (8, "{{int, {int, int}}, {int, {int, int}}, *{int, int, int, int, int}}"),
    (9, "int"),
    (10, "{{int, {int, int}}, {int, {int, int}}, *{int, int, int, int, int}}"),
    (13, "string"),
    (14, "int"),
    (16, "{int, int}"),
];

/// The log settings central reports, as the stock central started with `-u -s` does: for
/// the terminal log, messages, status, time and data on, flush on; no file log. The first
/// field is the C central's `FILE *` marshalled as `*int`, so it carries that FILE's first
/// word (glibc's `_IO_MAGIC` flags); libipc only tests the pointer for null.
pub fn log_var(var: Var) -> (Option<i32>, [i32; 11]) {
    match var {
        Var::TerminalLog => (Some(0xfbad2884u32 as i32), [1, 1, 1, 1, 0, 0, 0, 0, 1, 0, 0]),
        _ => (None, [0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 0]),
    }
}
