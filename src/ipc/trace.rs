//! Wire traces of IPC conversations, as the logging proxy of `tests/data/ipc-traces/` writes
//! them (its README gives the format). They are the ground truth for conformance with the
//! stock CMU IPC 3.9.1: tests replay one side of a recorded conversation and compare what the
//! other side says with what the stock peer said.

use super::HEADER_LEN;

/// Who sent a frame: `C->S` a module to central, `S->C` central to a module.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dir {
    ToCentral,
    ToModule,
}

/// A frame exactly as recorded: the seven header words are kept raw, so frames that prrt's
/// own decoder would refuse can be replayed too.
#[derive(Clone, Debug, PartialEq)]
pub struct RawFrame {
    /// class_len, msg_len, parent_ref, intent, class word, dispatch_ref, msg_ref.
    pub words: [i32; 7],
    pub class_data: Vec<u8>,
    pub data: Vec<u8>,
}

impl RawFrame {
    pub fn parent(&self) -> i32 {
        self.words[2]
    }
    pub fn intent(&self) -> i32 {
        self.words[3]
    }
    /// The message class (low 16 bits of the class word).
    pub fn class(&self) -> u32 {
        self.words[4] as u32 & 0xffff
    }
    pub fn dispatch(&self) -> i32 {
        self.words[5]
    }
    pub fn msg_ref(&self) -> i32 {
        self.words[6]
    }
    /// Header, class data and data, as on the wire.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut b = Vec::with_capacity(HEADER_LEN + self.class_data.len() + self.data.len());
        for w in self.words {
            b.extend_from_slice(&w.to_be_bytes());
        }
        b.extend_from_slice(&self.class_data);
        b.extend_from_slice(&self.data);
        b
    }
    /// From a frame read off a socket.
    pub fn from_frame(f: &super::Frame) -> RawFrame {
        let h = f.header.encode();
        let mut words = [0i32; 7];
        for (i, w) in words.iter_mut().enumerate() {
            *w = i32::from_be_bytes([h[4 * i], h[4 * i + 1], h[4 * i + 2], h[4 * i + 3]]);
        }
        RawFrame {
            words,
            class_data: f.class_data.clone(),
            data: f.data.clone(),
        }
    }
}

/// One recorded event on one connection.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    Open,
    /// The raw big-endian i32 central sends first (the msgInfo query's id).
    Greeting(i32),
    Frame(Dir, RawFrame),
    Eof(Dir),
}

/// One event with its time (seconds since the proxy started) and connection number.
#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    pub t: f64,
    pub conn: u32,
    pub event: Event,
}

/// A malformed trace line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("trace line {line}: {why}")]
pub struct TraceError {
    pub line: usize,
    pub why: String,
}

fn hex(s: &str, line: usize) -> Result<Vec<u8>, TraceError> {
    let bad = || TraceError {
        line,
        why: format!("`{s}` is not hex"),
    };
    if !s.len().is_multiple_of(2) {
        return Err(bad());
    }
    (0..s.len() / 2)
        .map(|i| u8::from_str_radix(s.get(2 * i..2 * i + 2).ok_or_else(bad)?, 16).map_err(|_| bad()))
        .collect()
}

/// Parse a whole trace.
pub fn parse(text: &str) -> Result<Vec<Entry>, TraceError> {
    let mut out = Vec::new();
    let mut lines = text.lines().enumerate().peekable();
    while let Some((i, l)) = lines.next() {
        let line = i + 1;
        let err = |why: &str| TraceError {
            line,
            why: why.to_owned(),
        };
        let f: Vec<&str> = l.split_whitespace().collect();
        if f.is_empty() {
            continue;
        }
        let t: f64 = f[0].parse().map_err(|_| err("expected a time"))?;
        let conn: u32 = f
            .get(1)
            .and_then(|c| c.strip_prefix("conn"))
            .and_then(|c| c.parse().ok())
            .ok_or_else(|| err("expected connN"))?;
        let dir = match f.get(2) {
            Some(&"C->S") => Dir::ToCentral,
            Some(&"S->C") => Dir::ToModule,
            Some(&"open") => {
                out.push(Entry {
                    t,
                    conn,
                    event: Event::Open,
                });
                continue;
            }
            _ => return Err(err("expected open, C->S or S->C")),
        };
        let event = match f.get(3) {
            Some(&"EOF") => Event::Eof(dir),
            Some(&"raw") => Event::Greeting(f.get(5).and_then(|v| v.parse().ok()).ok_or_else(|| err("raw i32"))?),
            Some(_) => {
                let field = |k: &str| -> Result<i64, TraceError> {
                    let v = f
                        .iter()
                        .find_map(|x| x.strip_prefix(k).and_then(|x| x.strip_prefix('=')))
                        .ok_or_else(|| err(&format!("no {k}=")))?;
                    match v.strip_prefix("0x") {
                        Some(h) => i64::from_str_radix(h, 16),
                        None => v.parse(),
                    }
                    .map_err(|_| err(&format!("bad {k}")))
                };
                let words = [
                    field("cls_len")? as i32,
                    field("msg_len")? as i32,
                    field("parent")? as i32,
                    field("intent")? as i32,
                    field("class_word")? as u32 as i32,
                    field("dispatch")? as i32,
                    field("ref")? as i32,
                ];
                let mut part = |key: &str| -> Result<Vec<u8>, TraceError> {
                    let (j, l) = lines.next().ok_or_else(|| err(&format!("missing {key}= line")))?;
                    let v = l.trim().strip_prefix(key).ok_or_else(|| TraceError {
                        line: j + 1,
                        why: format!("expected {key}="),
                    })?;
                    hex(v, j + 1)
                };
                let class_data = part("class=")?;
                let data = part("data=")?;
                if class_data.len() != words[0] as usize || data.len() != words[1] as usize {
                    return Err(err("lengths do not match the header"));
                }
                Event::Frame(
                    dir,
                    RawFrame {
                        words,
                        class_data,
                        data,
                    },
                )
            }
            None => return Err(err("expected an event")),
        };
        out.push(Entry { t, conn, event });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_frames_greetings_and_eof() {
        let t = "   0.1 conn1 open from ('127.0.0.1', 1)\n   0.2 conn1 S->C raw i32 182\n   0.3 conn1 C->S Query     cls_len=0 msg_len=2 parent=-1 intent=182 class_word=0x22000003 dispatch=-1 ref=1\n        class=\n        data=0a0b\n   0.4 conn1 S->C EOF\n";
        let e = parse(t).unwrap();
        assert_eq!(e.len(), 4);
        assert_eq!(e[1].event, Event::Greeting(182));
        let Event::Frame(Dir::ToCentral, f) = &e[2].event else {
            panic!()
        };
        assert_eq!((f.class(), f.intent(), f.msg_ref()), (3, 182, 1));
        assert_eq!(f.data, vec![10, 11]);
        assert_eq!(f.to_bytes().len(), 30);
        assert!(parse("   0.3 conn1 C->S Query cls_len=1 msg_len=0 parent=0 intent=0 class_word=0x0 dispatch=0 ref=0\n class=\n data=\n").is_err());
    }
}
