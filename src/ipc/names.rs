//! The messages central itself defines, and their formats (docs/reference/IPC.md).

pub const MSG_INFO: &str = "x_ipc_msgInfoMsg";
pub const MODULE_CONNECT: &str = "x_ipc_newModuleConnectMsg";
pub const WAIT: &str = "x_ipc_waitMsg";
pub const REGISTER_MESSAGE: &str = "x_ipc_registerMessageMsg";
pub const REGISTER_HANDLER: &str = "x_ipc_registerHandlerMsg";
pub const CLOSE: &str = "x_ipc_CloseMsg";
pub const CONNECT_NOTIFY: &str = "x_ipc_connectNotify";
pub const DISCONNECT_NOTIFY: &str = "x_ipc_disconnectNotify";

/// The message format of every variable-length (CARMEN-style) message.
pub const ENVELOPE: &str = "{int, <byte:1>}";

pub const MSG_INFO_QUERY: &str = "{string, string}";
pub const MSG_INFO_REPLY: &str = "*{int, string, int, format, format}";
pub const MODULE_CONNECT_QUERY: &str = "{string, string}";
pub const MODULE_CONNECT_REPLY: &str = "{{int, int}, boolean}";
pub const REGISTER_MESSAGE_FORMAT: &str = "{string, int, string, string}";
pub const REGISTER_HANDLER_FORMAT: &str = "{int, string, string}";

/// Protocol version central reports (IPC 3.9).
pub const VERSION: (i32, i32) = (3, 9);

/// (name, class, message format, reply or user format) of the built-in messages, in id order
/// starting at 1.
pub const BUILTIN: [(&str, i32, Option<&str>, Option<&str>); 8] = [
    (MSG_INFO, 3, Some(MSG_INFO_QUERY), Some(MSG_INFO_REPLY)),
    (
        MODULE_CONNECT,
        3,
        Some(MODULE_CONNECT_QUERY),
        Some(MODULE_CONNECT_REPLY),
    ),
    (WAIT, 3, None, Some("int")),
    (REGISTER_MESSAGE, 6, Some(REGISTER_MESSAGE_FORMAT), None),
    (REGISTER_HANDLER, 6, Some(REGISTER_HANDLER_FORMAT), None),
    (CLOSE, 6, None, None),
    (CONNECT_NOTIFY, 15, Some("string"), None),
    (DISCONNECT_NOTIFY, 15, Some("string"), None),
];
