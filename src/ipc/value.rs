//! Data encoded by a format: packed, no padding, in the sender's byte order; and the
//! variable-length envelope `{int, <byte:1>}` every CARMEN-style message travels in.

use super::format::{Format, MAX_DEPTH, Primitive};
use super::{ByteOrder, CodecError, Reader, Writer};

/// A value of some format.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Int(i32),
    UInt(u32),
    Bool(bool),
    Float(f32),
    Double(f64),
    /// `byte`, `ubyte` and `char`: one byte.
    Byte(u8),
    /// `short`.
    Short(i16),
    /// `ushort` and `twobyte`.
    UShort(u16),
    Str(String),
    /// An inline format tree (`format`; `None` is the -1 "no format").
    Format(Option<Format>),
    /// A raw block (`Format::Length`).
    Bytes(Vec<u8>),
    Struct(Vec<Value>),
    /// Fixed or variable array elements, row-major.
    Array(Vec<Value>),
    Pointer(Option<Box<Value>>),
    Enum(i32),
}

fn mismatch<T>(f: &Format, v: &Value) -> Result<T, CodecError> {
    Err(CodecError::Mismatch(format!("{v:?} is not a `{f}`")))
}

fn product(d: &[i32]) -> usize {
    d.iter().map(|&x| x.max(0) as usize).product()
}

/// The element count a variable array must have, from its struct's size fields.
fn var_count(fields: &[Value], idx: &[i32]) -> Result<usize, CodecError> {
    let mut n = 1usize;
    for &k in idx {
        match fields.get(k as usize - 1) {
            Some(Value::Int(c)) if *c >= 0 => n *= *c as usize,
            other => {
                return Err(CodecError::Mismatch(format!(
                    "size field {k} of a variable array is {other:?}, not a count"
                )));
            }
        }
    }
    Ok(n)
}

fn write(f: &Format, v: &Value, w: &mut Writer) -> Result<(), CodecError> {
    match (f, v) {
        (Format::Prim(p), v) => write_prim(*p, f, v, w)?,
        (Format::Length(n), Value::Bytes(b)) if b.len() == *n as usize => w.buf.extend_from_slice(b),
        (Format::Struct(fs), Value::Struct(vs)) if fs.len() == vs.len() => {
            for (ff, vv) in fs.iter().zip(vs) {
                if let (Format::VarArray(t, idx), Value::Array(items)) = (ff, vv) {
                    let n = var_count(vs, idx)?;
                    if items.len() != n {
                        return Err(CodecError::Mismatch(format!(
                            "variable array has {} elements, its size fields say {n}",
                            items.len()
                        )));
                    }
                    w.i32(n as i32);
                    for it in items {
                        write(t, it, w)?;
                    }
                } else {
                    write(ff, vv, w)?;
                }
            }
        }
        (Format::FixedArray(t, d), Value::Array(items)) if items.len() == product(d) => {
            for it in items {
                write(t, it, w)?;
            }
        }
        (Format::Pointer(t), Value::Pointer(p)) => match p {
            Some(x) => {
                w.u8(b'Z');
                write(t, x, w)?;
            }
            None => w.u8(0),
        },
        (Format::Enum { .. }, Value::Enum(x)) => w.i32(*x),
        (Format::Named(n), _) => {
            return Err(CodecError::Mismatch(format!("named format `{n}` is not known here")));
        }
        _ => return mismatch(f, v),
    }
    Ok(())
}

fn write_prim(p: Primitive, f: &Format, v: &Value, w: &mut Writer) -> Result<(), CodecError> {
    use Primitive as P;
    match (p, v) {
        (P::Int, Value::Int(x)) => w.i32(*x),
        (P::UInt, Value::UInt(x)) => w.put(&x.to_le_bytes()),
        (P::Boolean, Value::Bool(b)) => w.i32(*b as i32),
        (P::Float, Value::Float(x)) => w.put(&x.to_le_bytes()),
        (P::Double, Value::Double(x)) => w.put(&x.to_le_bytes()),
        (P::Byte | P::UByte | P::Char, Value::Byte(x)) => w.u8(*x),
        (P::Short, Value::Short(x)) => w.put(&x.to_le_bytes()),
        (P::UShort | P::TwoByte, Value::UShort(x)) => w.put(&x.to_le_bytes()),
        (P::String, Value::Str(s)) => w.string(s),
        (P::Format, Value::Format(t)) => Format::write_top(t.as_ref(), w),
        (P::Long | P::ULong, _) => {
            return Err(CodecError::Mismatch(
                "long and ulong have the sender's sizeof(long); not encoded".into(),
            ));
        }
        _ => return mismatch(f, v),
    }
    Ok(())
}

fn read(f: &Format, r: &mut Reader, depth: usize) -> Result<Value, CodecError> {
    if depth == 0 {
        return Err(CodecError::Mismatch("value nested too deeply".into()));
    }
    Ok(match f {
        Format::Prim(p) => read_prim(*p, r)?,
        Format::Length(n) => Value::Bytes(r.take((*n).max(0) as usize)?.to_vec()),
        Format::Struct(fs) => {
            let mut vs = Vec::with_capacity(fs.len());
            let mut counts = Vec::new();
            for ff in fs {
                if let Format::VarArray(t, idx) = ff {
                    let n = r.i32()?;
                    if n < 0 || n as usize > r.remaining() {
                        return Err(CodecError::Mismatch(format!("bad variable array count {n}")));
                    }
                    let items = (0..n).map(|_| read(t, r, depth - 1)).collect::<Result<Vec<_>, _>>()?;
                    counts.push((vs.len(), idx.clone()));
                    vs.push(Value::Array(items));
                } else {
                    vs.push(read(ff, r, depth - 1)?);
                }
            }
            // The count on the wire must agree with the struct's size fields.
            for (i, idx) in counts {
                let want = var_count(&vs, &idx)?;
                if let Value::Array(items) = &vs[i]
                    && items.len() != want
                {
                    return Err(CodecError::Mismatch(format!(
                        "variable array field {} carries {} elements, its size fields say {want}",
                        i + 1,
                        items.len()
                    )));
                }
            }
            Value::Struct(vs)
        }
        Format::FixedArray(t, d) => {
            let n = product(d);
            if n > r.remaining() {
                return Err(CodecError::Truncated {
                    at: r.at,
                    need: n - r.remaining(),
                });
            }
            Value::Array((0..n).map(|_| read(t, r, depth - 1)).collect::<Result<_, _>>()?)
        }
        Format::VarArray(..) => {
            return Err(CodecError::Mismatch("a variable array outside a struct".into()));
        }
        Format::Pointer(t) => match r.u8()? {
            0 => Value::Pointer(None),
            b'Z' => Value::Pointer(Some(Box::new(read(t, r, depth - 1)?))),
            b => return Err(CodecError::Mismatch(format!("bad pointer byte {b}"))),
        },
        Format::Enum { .. } => Value::Enum(r.i32()?),
        Format::Named(n) => return Err(CodecError::Mismatch(format!("named format `{n}` is not known here"))),
    })
}

fn read_prim(p: Primitive, r: &mut Reader) -> Result<Value, CodecError> {
    use Primitive as P;
    Ok(match p {
        P::Int => Value::Int(r.i32()?),
        P::UInt => Value::UInt(u32::from_le_bytes(r.array()?)),
        P::Boolean => Value::Bool(r.i32()? != 0),
        P::Float => Value::Float(f32::from_le_bytes(r.array()?)),
        P::Double => Value::Double(f64::from_le_bytes(r.array()?)),
        P::Byte | P::UByte | P::Char => Value::Byte(r.u8()?),
        P::Short => Value::Short(i16::from_le_bytes(r.array()?)),
        P::UShort | P::TwoByte => Value::UShort(u16::from_le_bytes(r.array()?)),
        P::String => Value::Str(r.string()?),
        P::Format => Value::Format(Format::read_top(r, MAX_DEPTH)?),
        P::Long | P::ULong => {
            return Err(CodecError::Mismatch(
                "long and ulong have the sender's sizeof(long); not decoded".into(),
            ));
        }
    })
}

/// Encode `v` by `f` in `order`.
pub fn encode(f: &Format, v: &Value, order: ByteOrder) -> Result<Vec<u8>, CodecError> {
    let mut w = Writer::new(order);
    write(f, v, &mut w)?;
    Ok(w.buf)
}

/// Decode all of `b` by `f` (sent in `order`).
pub fn decode(f: &Format, b: &[u8], order: ByteOrder) -> Result<Value, CodecError> {
    let mut r = Reader::new(b, order);
    let v = read(f, &mut r, MAX_DEPTH)?;
    if r.remaining() > 0 {
        return Err(CodecError::Trailing(r.remaining()));
    }
    Ok(v)
}

/// The variable-length envelope: i32 L, i32 L again (the `<byte:1>` count), then the L bytes
/// of `v` encoded by the user format `f`.
pub fn encode_envelope(f: &Format, v: &Value, order: ByteOrder) -> Result<Vec<u8>, CodecError> {
    let user = encode(f, v, order)?;
    let mut w = Writer::new(order);
    w.i32(user.len() as i32);
    w.i32(user.len() as i32);
    w.buf.extend_from_slice(&user);
    Ok(w.buf)
}

/// The user bytes of an envelope; both counts must agree with each other and the data.
pub fn decode_envelope(b: &[u8], order: ByteOrder) -> Result<&[u8], CodecError> {
    let mut r = Reader::new(b, order);
    let (l1, l2) = (r.i32()?, r.i32()?);
    if l1 != l2 {
        return Err(CodecError::Envelope(format!("counts disagree: {l1} and {l2}")));
    }
    if l1 < 0 || l1 as usize != r.remaining() {
        return Err(CodecError::Envelope(format!(
            "count {l1} but {} bytes follow",
            r.remaining()
        )));
    }
    Ok(&b[8..])
}
