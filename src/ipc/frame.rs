//! Frames on a stream: header, class data, message data. Reads are bounded by a maximum
//! frame size so a peer cannot make us allocate without limit.

use super::{CodecError, HEADER_LEN, Header};
use std::io::{Read, Write};

/// One frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    pub header: Header,
    pub class_data: Vec<u8>,
    pub data: Vec<u8>,
}

/// What can go wrong on a connection.
#[derive(Debug, thiserror::Error)]
pub enum IpcError {
    #[error("i/o: {0}")]
    Io(#[from] std::io::Error),
    #[error("{0}")]
    Codec(#[from] CodecError),
    #[error("timed out after {0} ms waiting for {1}")]
    Timeout(u64, String),
    #[error("protocol: {0}")]
    Protocol(String),
    #[error("message `{name}`: {why}")]
    Message { name: String, why: String },
    #[error("the connection was closed")]
    Closed,
}

/// Default bound on class plus message data, bytes.
pub const DEFAULT_MAX_FRAME: usize = 1 << 20;

impl Frame {
    pub fn new(mut header: Header, class_data: Vec<u8>, data: Vec<u8>) -> Frame {
        header.class_len = class_data.len() as u32;
        header.msg_len = data.len() as u32;
        Frame {
            header,
            class_data,
            data,
        }
    }

    pub fn write_to(&self, w: &mut impl Write) -> Result<(), IpcError> {
        let mut buf = Vec::with_capacity(HEADER_LEN + self.class_data.len() + self.data.len());
        buf.extend_from_slice(&self.header.encode());
        buf.extend_from_slice(&self.class_data);
        buf.extend_from_slice(&self.data);
        w.write_all(&buf)?;
        w.flush()?;
        Ok(())
    }

    /// Read one frame; EOF before a header is `Closed`.
    pub fn read_from(r: &mut impl Read, max_len: usize) -> Result<Frame, IpcError> {
        let mut h = [0u8; HEADER_LEN];
        read_exact_or_closed(r, &mut h)?;
        let header = Header::decode(&h, max_len)?;
        let mut class_data = vec![0u8; header.class_len as usize];
        r.read_exact(&mut class_data)?;
        let mut data = vec![0u8; header.msg_len as usize];
        r.read_exact(&mut data)?;
        Ok(Frame {
            header,
            class_data,
            data,
        })
    }
}

fn read_exact_or_closed(r: &mut impl Read, buf: &mut [u8]) -> Result<(), IpcError> {
    let mut got = 0;
    while got < buf.len() {
        match r.read(&mut buf[got..]) {
            Ok(0) if got == 0 => return Err(IpcError::Closed),
            Ok(0) => return Err(IpcError::Protocol("connection closed inside a frame header".into())),
            Ok(n) => got += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e.into()),
        }
    }
    Ok(())
}
