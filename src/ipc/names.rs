//! The messages central itself defines, and their formats, as the stock IPC 3.9.1 central
//! registers them (centralMsg.h, globalVar.c, msgTap.c of the public release).

pub const MSG_INFO: &str = "x_ipc_msgInfoMsg";
pub const CLASS_INFO: &str = "x_ipc_classInfoMsg";
pub const MODULE_CONNECT: &str = "x_ipc_newModuleConnectMsg";
pub const WAIT: &str = "x_ipc_waitMsg";
pub const REGISTER_MESSAGE: &str = "x_ipc_registerMessageMsg";
pub const REGISTER_HANDLER: &str = "x_ipc_registerHandlerMsg";
pub const DEREGISTER_HANDLER: &str = "x_ipc_deregisterHandlerMsg";
pub const LIMIT_PENDING: &str = "x_ipc_limitPendingMsg";
pub const DIRECT_MSG: &str = "x_ipc_directMsgQuery";
pub const MODULE_CONNECTED: &str = "x_ipc_moduleConnectedQ";
pub const HANDLER_CHANGE_NOTIFY: &str = "x_ipc_notifyHandlerChange";
pub const CLOSE: &str = "x_ipc_CloseMsg";
pub const CONNECT_NOTIFY: &str = "x_ipc_connectNotify";
pub const DISCONNECT_NOTIFY: &str = "x_ipc_disconnectNotify";

/// Central's global variables that libipc reads (`V_get_<var>`) and watches
/// (`V_watch_<var>`) while it connects.
pub const TERMINAL_LOG_VAR: &str = "CENTRAL_TERMINAL_LOG_VAR";
pub const FILE_LOG_VAR: &str = "CENTRAL_FILE_LOG_VAR";
pub const TAPPED_MSG_VAR: &str = "X_IPC_TAPPED_MSG_VAR";
/// The broadcast messages that have at least one handler: libipc publishes a broadcast only
/// when its name is in this list, so central must keep it and push every change to watchers.
pub const BROADCAST_MSG_VAR: &str = "X_IPC_BROADCAST_MSG_VAR";
pub const VAR_GET_PREFIX: &str = "V_get_";
pub const VAR_WATCH_PREFIX: &str = "V_watch_";

/// The message format of every variable-length (CARMEN-style) message.
pub const ENVELOPE: &str = "{int, <byte:1>}";

pub const MSG_INFO_QUERY: &str = "{string, string}";
pub const MSG_INFO_REPLY: &str = "*{int, string, int, format, format}";
pub const CLASS_INFO_QUERY: &str = "int";
pub const CLASS_INFO_REPLY: &str = "*{int, format}";
pub const MODULE_CONNECT_QUERY: &str = "{string, string}";
pub const MODULE_CONNECT_REPLY: &str = "{{int, int}, boolean}";
pub const REGISTER_MESSAGE_FORMAT: &str = "{string, int, string, string}";
pub const REGISTER_HANDLER_FORMAT: &str = "{int, string, string}";
pub const LIMIT_PENDING_FORMAT: &str = "{string, string, int}";
/// `{int, <directMsgHandler: 1>}` with the named format `directMsgHandler` expanded, as central
/// sends its tree: handler id, two socket numbers, port, host, module.
pub const DIRECT_MSG_REPLY: &str = "{int, <{int, int, int, int, string, string}:1>}";
/// A string list: length, allocated size, then `size` strings (unused slots empty).
pub const STR_LIST: &str = "{int, int, <string:2>}";
/// A log setting: libipc's `LOG_TYPE` (the FILE pointer marshalled as `*int`, then flags).
pub const LOG_VAR: &str = "{*int, int, int, int, int, int, int, int, int, int, int, int}";

/// Protocol version central reports (IPC 3.9).
pub const VERSION: (i32, i32) = (3, 9);
