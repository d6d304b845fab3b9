//! The 28-byte frame header: seven big-endian i32, whatever the data's byte order.

use super::{ByteOrder, CodecError};

pub const HEADER_LEN: usize = 28;

/// The message classes IPC uses. Any other class makes the real central exit, so none other
/// can be built or accepted; class 0 only ever comes from central.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Class {
    /// Class 0 (`UNKNOWN` in libipc): the stock central's greeting frames and every reply it
    /// makes itself (intent -4) carry it. Modules never send it.
    Central = 0,
    Query = 3,
    Inform = 6,
    Reply = 11,
    Success = 12,
    Failure = 13,
    Broadcast = 15,
}

impl Class {
    pub fn from_number(n: u32) -> Option<Class> {
        Some(match n {
            0 => Class::Central,
            3 => Class::Query,
            6 => Class::Inform,
            11 => Class::Reply,
            12 => Class::Success,
            13 => Class::Failure,
            15 => Class::Broadcast,
            _ => return None,
        })
    }
}

/// A decoded header.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Header {
    pub class_len: u32,
    pub msg_len: u32,
    pub parent_ref: i32,
    /// Message id (module -> central, new messages), handler id (deliveries), -4 (reply to
    /// this module's query), -1 (replies and acks sent).
    pub intent: i32,
    pub class: Class,
    pub data_order: ByteOrder,
    pub class_order: ByteOrder,
    pub dispatch_ref: i32,
    pub msg_ref: i32,
}

impl Header {
    /// A header for a frame this machine sends (its own byte order for both data parts).
    pub fn new(class: Class, intent: i32, class_len: usize, msg_len: usize) -> Header {
        Header {
            class_len: class_len as u32,
            msg_len: msg_len as u32,
            parent_ref: -1,
            intent,
            class,
            data_order: ByteOrder::native(),
            class_order: ByteOrder::native(),
            dispatch_ref: -1,
            msg_ref: -1,
        }
    }

    /// A frame central makes itself, as the stock central makes it: class 0, parent and
    /// dispatch 0, `intent` (0 in the greeting, -4 on a reply) and `msg_ref` (0, or the
    /// query's ref).
    pub fn central(intent: i32, msg_ref: i32) -> Header {
        Header {
            parent_ref: 0,
            dispatch_ref: 0,
            msg_ref,
            ..Header::new(Class::Central, intent, 0, 0)
        }
    }

    /// The class_id word: class, zero alignment byte, the two byte-order nibbles.
    pub fn class_word(&self) -> u32 {
        (self.class_order.flag() << 28) | (self.data_order.flag() << 24) | self.class as u32
    }

    pub fn encode(&self) -> [u8; HEADER_LEN] {
        let words = [
            self.class_len as i32,
            self.msg_len as i32,
            self.parent_ref,
            self.intent,
            self.class_word() as i32,
            self.dispatch_ref,
            self.msg_ref,
        ];
        let mut out = [0u8; HEADER_LEN];
        for (i, w) in words.iter().enumerate() {
            out[4 * i..4 * i + 4].copy_from_slice(&w.to_be_bytes());
        }
        out
    }

    /// Decode and validate; `max_len` bounds class plus message data (a peer cannot make us
    /// allocate more).
    pub fn decode(b: &[u8; HEADER_LEN], max_len: usize) -> Result<Header, CodecError> {
        let w = |i: usize| i32::from_be_bytes([b[4 * i], b[4 * i + 1], b[4 * i + 2], b[4 * i + 3]]);
        let bad = |s: String| Err(CodecError::Header(s));
        let (class_len, msg_len) = (w(0), w(1));
        if class_len < 0 || msg_len < 0 {
            return bad(format!("negative length (class {class_len}, message {msg_len})"));
        }
        if class_len as usize + msg_len as usize > max_len {
            return bad(format!(
                "frame of {} bytes exceeds the {max_len}-byte limit",
                class_len as usize + msg_len as usize
            ));
        }
        let word = w(4) as u32;
        if (word >> 16) & 0xff != 0 {
            return bad(format!("non-zero alignment byte in class word {word:#010x}"));
        }
        let Some(class) = Class::from_number(word & 0xffff) else {
            return bad(format!("unknown message class {}", word & 0xffff));
        };
        let (Some(data_order), Some(class_order)) = (
            ByteOrder::from_flag((word >> 24) & 0xf),
            ByteOrder::from_flag(word >> 28),
        ) else {
            return bad(format!("bad byte-order flags in class word {word:#010x}"));
        };
        Ok(Header {
            class_len: class_len as u32,
            msg_len: msg_len as u32,
            parent_ref: w(2),
            intent: w(3),
            class,
            data_order,
            class_order,
            dispatch_ref: w(5),
            msg_ref: w(6),
        })
    }
}
