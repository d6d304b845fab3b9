//! CMU IPC 3.x (docs/reference/IPC.md): the wire codecs (frame headers, format strings and
//! their parsed trees, data encoded by a format: pure functions), and on top of them a module
//! client and a central.

pub mod central;
pub mod client;
mod format;
mod frame;
mod header;
pub mod names;
pub mod probe;
pub mod trace;
mod value;

pub use format::{Format, Primitive};
pub use frame::{DEFAULT_MAX_FRAME, Frame, IpcError};
pub use header::{Class, HEADER_LEN, Header};
pub use names::{CONNECT_NOTIFY, DISCONNECT_NOTIFY};
pub use value::{Value, decode, decode_envelope, encode, encode_envelope};

/// Byte order of a frame's data (or class data), as flagged in the header.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ByteOrder {
    Big,
    Little,
}

impl ByteOrder {
    /// The header nibble: 1 big, 2 little.
    pub fn flag(self) -> u32 {
        match self {
            ByteOrder::Big => 1,
            ByteOrder::Little => 2,
        }
    }
    pub fn from_flag(f: u32) -> Option<ByteOrder> {
        match f {
            1 => Some(ByteOrder::Big),
            2 => Some(ByteOrder::Little),
            _ => None,
        }
    }
    /// This machine's order: what a sender writes.
    pub fn native() -> ByteOrder {
        if cfg!(target_endian = "big") {
            ByteOrder::Big
        } else {
            ByteOrder::Little
        }
    }
}

/// Everything that can be wrong with bytes or formats.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CodecError {
    #[error("frame header: {0}")]
    Header(String),
    #[error("format `{format}` at column {column}: {why}")]
    FormatSyntax { format: String, column: usize, why: String },
    #[error("format tree: {0}")]
    FormatTree(String),
    #[error("data ends after {at} bytes, {need} more needed")]
    Truncated { at: usize, need: usize },
    #[error("value does not match the format: {0}")]
    Mismatch(String),
    #[error("{0} trailing bytes after the data")]
    Trailing(usize),
    #[error("envelope: {0}")]
    Envelope(String),
}

/// A cursor over received bytes in a given order.
pub(crate) struct Reader<'a> {
    pub buf: &'a [u8],
    pub at: usize,
    pub order: ByteOrder,
}

impl<'a> Reader<'a> {
    pub fn new(buf: &'a [u8], order: ByteOrder) -> Reader<'a> {
        Reader { buf, at: 0, order }
    }
    pub fn take(&mut self, n: usize) -> Result<&'a [u8], CodecError> {
        if self.buf.len() - self.at < n {
            return Err(CodecError::Truncated {
                at: self.at,
                need: n - (self.buf.len() - self.at),
            });
        }
        let s = &self.buf[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    pub fn array<const N: usize>(&mut self) -> Result<[u8; N], CodecError> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N)?);
        if self.order == ByteOrder::Big {
            a.reverse();
        }
        // `a` is now little-endian.
        Ok(a)
    }
    pub fn i32(&mut self) -> Result<i32, CodecError> {
        Ok(i32::from_le_bytes(self.array()?))
    }
    pub fn u8(&mut self) -> Result<u8, CodecError> {
        Ok(self.take(1)?[0])
    }
    pub fn remaining(&self) -> usize {
        self.buf.len() - self.at
    }
}

/// Bytes being written in a given order.
pub(crate) struct Writer {
    pub buf: Vec<u8>,
    pub order: ByteOrder,
}

impl Writer {
    pub fn new(order: ByteOrder) -> Writer {
        Writer { buf: Vec::new(), order }
    }
    /// Append little-endian bytes `le` in the writer's order.
    pub fn put(&mut self, le: &[u8]) {
        match self.order {
            ByteOrder::Little => self.buf.extend_from_slice(le),
            ByteOrder::Big => self.buf.extend(le.iter().rev()),
        }
    }
    pub fn i32(&mut self, v: i32) {
        self.put(&v.to_le_bytes());
    }
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    /// An IPC string: i32 length then the bytes; empty is length 0 and one filler `'Z'`.
    pub fn string(&mut self, s: &str) {
        self.i32(s.len() as i32);
        if s.is_empty() {
            self.buf.push(b'Z');
        } else {
            self.buf.extend_from_slice(s.as_bytes());
        }
    }
}

impl Reader<'_> {
    pub fn string(&mut self) -> Result<String, CodecError> {
        let n = self.i32()?;
        if n < 0 {
            return Err(CodecError::Mismatch(format!("negative string length {n}")));
        }
        if n == 0 {
            self.take(1)?;
            return Ok(String::new());
        }
        let b = self.take(n as usize)?;
        String::from_utf8(b.to_vec()).map_err(|_| CodecError::Mismatch("string is not UTF-8".into()))
    }
}
