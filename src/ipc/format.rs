//! IPC format strings (`{int, <byte:1>}`) and the parsed trees central exchanges.

use super::{CodecError, Reader, Writer};
use std::fmt;

/// The primitive types, with their tree numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Primitive {
    Int,
    Boolean,
    Float,
    Double,
    Byte,
    TwoByte,
    String,
    Format,
    UByte,
    Char,
    Short,
    Long,
    UShort,
    UInt,
    ULong,
}

const PRIMITIVES: [(Primitive, i32, &str); 15] = [
    (Primitive::Int, 1, "int"),
    (Primitive::Boolean, 2, "boolean"),
    (Primitive::Float, 3, "float"),
    (Primitive::Double, 4, "double"),
    (Primitive::Byte, 5, "byte"),
    (Primitive::TwoByte, 6, "twobyte"),
    (Primitive::String, 7, "string"),
    (Primitive::Format, 8, "format"),
    (Primitive::UByte, 9, "ubyte"),
    (Primitive::Char, 16, "char"),
    (Primitive::Short, 17, "short"),
    (Primitive::Long, 18, "long"),
    (Primitive::UShort, 28, "ushort"),
    (Primitive::UInt, 29, "uint"),
    (Primitive::ULong, 30, "ulong"),
];

impl Primitive {
    pub fn number(self) -> i32 {
        PRIMITIVES.iter().find(|p| p.0 == self).map_or(0, |p| p.1)
    }
    pub fn name(self) -> &'static str {
        PRIMITIVES.iter().find(|p| p.0 == self).map_or("?", |p| p.2)
    }
    pub fn from_number(n: i32) -> Option<Primitive> {
        PRIMITIVES.iter().find(|p| p.1 == n).map(|p| p.0)
    }
    pub fn from_name(s: &str) -> Option<Primitive> {
        PRIMITIVES.iter().find(|p| p.2 == s).map(|p| p.0)
    }
}

/// A parsed format.
#[derive(Clone, Debug, PartialEq)]
pub enum Format {
    Prim(Primitive),
    /// A raw block of this many bytes (tree kind 1).
    Length(i32),
    Struct(Vec<Format>),
    Pointer(Box<Format>),
    /// `[T:n,m]`: n*m elements, no count on the wire.
    FixedArray(Box<Format>, Vec<i32>),
    /// `<T:k>`: the 1-based indexes of the enclosing struct's int fields holding the sizes.
    VarArray(Box<Format>, Vec<i32>),
    /// A format registered under a name.
    Named(String),
    /// `{enum A, B}` (names) or `{enum : max}`.
    Enum {
        names: Vec<String>,
        max: i32,
    },
}

impl fmt::Display for Format {
    /// The canonical string: what `parse` reads back to the same tree.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let list = |v: &[i32]| v.iter().map(i32::to_string).collect::<Vec<_>>().join(",");
        match self {
            Format::Prim(p) => write!(f, "{}", p.name()),
            Format::Length(n) => write!(f, "[byte:{n}]"),
            Format::Struct(fields) => {
                let s: Vec<String> = fields.iter().map(|x| x.to_string()).collect();
                write!(f, "{{{}}}", s.join(", "))
            }
            Format::Pointer(t) => write!(f, "*{t}"),
            Format::FixedArray(t, d) => write!(f, "[{t}:{}]", list(d)),
            Format::VarArray(t, d) => write!(f, "<{t}:{}>", list(d)),
            Format::Named(n) => write!(f, "{n}"),
            Format::Enum { names, max } if names.is_empty() => write!(f, "{{enum : {max}}}"),
            Format::Enum { names, .. } => write!(f, "{{enum {}}}", names.join(", ")),
        }
    }
}

struct Parser<'a> {
    src: &'a str,
    at: usize,
}

impl Parser<'_> {
    fn err<T>(&self, why: impl Into<String>) -> Result<T, CodecError> {
        Err(CodecError::FormatSyntax {
            format: self.src.to_owned(),
            column: self.at + 1,
            why: why.into(),
        })
    }
    fn skip(&mut self) {
        while self.src[self.at..].starts_with(char::is_whitespace) {
            self.at += 1;
        }
    }
    fn peek(&mut self) -> Option<char> {
        self.skip();
        self.src[self.at..].chars().next()
    }
    fn eat(&mut self, c: char) -> Result<(), CodecError> {
        if self.peek() == Some(c) {
            self.at += c.len_utf8();
            Ok(())
        } else {
            self.err(format!("expected `{c}`"))
        }
    }
    fn word(&mut self) -> String {
        self.skip();
        let rest = &self.src[self.at..];
        let n = rest
            .find(|c: char| !(c.is_alphanumeric() || c == '_'))
            .unwrap_or(rest.len());
        self.at += n;
        rest[..n].to_owned()
    }
    fn number(&mut self) -> Result<i32, CodecError> {
        let w = self.word();
        match w.parse::<i32>() {
            Ok(n) if n > 0 => Ok(n),
            _ => self.err(format!("expected a positive number, got `{w}`")),
        }
    }
    fn numbers(&mut self) -> Result<Vec<i32>, CodecError> {
        let mut v = vec![self.number()?];
        while self.peek() == Some(',') {
            self.at += 1;
            v.push(self.number()?);
        }
        Ok(v)
    }
    fn format(&mut self, in_struct: bool) -> Result<Format, CodecError> {
        match self.peek() {
            Some('{') => {
                self.at += 1;
                let save = self.at;
                if self.word() == "enum" {
                    return self.enumeration();
                }
                self.at = save;
                let mut fields = vec![self.format(true)?];
                while self.peek() == Some(',') {
                    self.at += 1;
                    fields.push(self.format(true)?);
                }
                self.eat('}')?;
                check_var_arrays(&fields).or_else(|why| self.err(why))?;
                Ok(Format::Struct(fields))
            }
            Some('[') => {
                self.at += 1;
                let t = self.format(false)?;
                self.eat(':')?;
                let dims = self.numbers()?;
                self.eat(']')?;
                Ok(Format::FixedArray(Box::new(t), dims))
            }
            Some('<') => {
                if !in_struct {
                    return self.err("a variable array `<T:k>` must be a field of a struct");
                }
                self.at += 1;
                let t = self.format(false)?;
                self.eat(':')?;
                let idx = self.numbers()?;
                self.eat('>')?;
                Ok(Format::VarArray(Box::new(t), idx))
            }
            Some('*') => {
                self.at += 1;
                Ok(Format::Pointer(Box::new(self.format(false)?)))
            }
            Some(c) if c.is_alphabetic() || c == '_' => {
                let at = self.at;
                let w = self.word();
                match Primitive::from_name(&w) {
                    Some(Primitive::Long | Primitive::ULong) => {
                        self.at = at;
                        self.err(format!("`{w}` has the sender's sizeof(long): use int or double"))
                    }
                    Some(p) => Ok(Format::Prim(p)),
                    None => Ok(Format::Named(w)),
                }
            }
            Some(c) => self.err(format!("unexpected `{c}`")),
            None => self.err("unexpected end of format"),
        }
    }
    fn enumeration(&mut self) -> Result<Format, CodecError> {
        if self.peek() == Some(':') {
            self.at += 1;
            let max = self.number()?;
            self.eat('}')?;
            return Ok(Format::Enum { names: vec![], max });
        }
        let mut names = vec![self.word()];
        while self.peek() == Some(',') {
            self.at += 1;
            names.push(self.word());
        }
        if names.iter().any(String::is_empty) {
            return self.err("expected enum value names");
        }
        self.eat('}')?;
        let max = names.len() as i32 - 1;
        Ok(Format::Enum { names, max })
    }
}

/// Every `<T:k>` of a struct must name an int field of that struct other than itself.
fn check_var_arrays(fields: &[Format]) -> Result<(), String> {
    for (i, f) in fields.iter().enumerate() {
        if let Format::VarArray(_, idx) = f {
            for &k in idx {
                let ok = k >= 1
                    && (k as usize) <= fields.len()
                    && k as usize != i + 1
                    && matches!(fields[k as usize - 1], Format::Prim(Primitive::Int));
                if !ok {
                    return Err(format!(
                        "field {} `<..:{k}>`: field {k} is not an int of this struct",
                        i + 1
                    ));
                }
            }
        }
    }
    Ok(())
}

impl Format {
    /// Parse a format string.
    pub fn parse(src: &str) -> Result<Format, CodecError> {
        let mut p = Parser { src, at: 0 };
        let f = p.format(false)?;
        if p.peek().is_some() {
            return p.err("trailing characters");
        }
        Ok(f)
    }

    /// Append the parsed tree (as central sends it).
    pub(crate) fn write_tree(&self, w: &mut Writer) {
        match self {
            Format::Prim(p) => {
                w.i32(0);
                w.i32(p.number());
            }
            Format::Length(n) => {
                w.i32(1);
                w.i32(*n);
            }
            Format::Struct(fields) => {
                w.i32(2);
                w.i32(fields.len() as i32 + 1);
                for f in fields {
                    f.write_tree(w);
                }
            }
            Format::Pointer(t) => {
                w.i32(3);
                w.u8(b'Z');
                t.write_tree(w);
            }
            Format::FixedArray(t, d) | Format::VarArray(t, d) => {
                w.i32(if matches!(self, Format::FixedArray(..)) { 4 } else { 5 });
                w.i32(d.len() as i32 + 2);
                t.write_tree(w);
                for &x in d {
                    w.i32(x);
                }
            }
            Format::Named(n) => {
                w.i32(7);
                w.string(n);
            }
            Format::Enum { names, max } => {
                w.i32(8);
                w.i32(names.len() as i32 + 2);
                w.i32(*max);
                for n in names {
                    w.string(n);
                }
            }
        }
    }

    /// A format field as a top-level tree: i32 -1 for none.
    pub(crate) fn write_top(f: Option<&Format>, w: &mut Writer) {
        match f {
            Some(f) => f.write_tree(w),
            None => w.i32(-1),
        }
    }

    pub(crate) fn read_top(r: &mut Reader, depth: usize) -> Result<Option<Format>, CodecError> {
        let save = r.at;
        if r.i32()? == -1 {
            return Ok(None);
        }
        r.at = save;
        Ok(Some(Format::read_tree(r, depth)?))
    }

    /// Read a tree, at most `depth` levels deep (a peer cannot make us recurse without end).
    pub(crate) fn read_tree(r: &mut Reader, depth: usize) -> Result<Format, CodecError> {
        let bad = |s: String| Err(CodecError::FormatTree(s));
        if depth == 0 {
            return bad("nested too deeply".into());
        }
        let count = |r: &mut Reader, what: &str, min: i32| -> Result<usize, CodecError> {
            let n = r.i32()?;
            if n < min || n as usize > r.remaining() {
                return Err(CodecError::FormatTree(format!("bad {what} count {n}")));
            }
            Ok(n as usize)
        };
        match r.i32()? {
            0 => {
                let n = r.i32()?;
                Primitive::from_number(n).map_or_else(|| bad(format!("unknown primitive {n}")), |p| Ok(Format::Prim(p)))
            }
            1 => Ok(Format::Length(r.i32()?)),
            2 => {
                let n = count(r, "struct field", 1)? - 1;
                let fields = (0..n)
                    .map(|_| Format::read_tree(r, depth - 1))
                    .collect::<Result<Vec<_>, _>>()?;
                Ok(Format::Struct(fields))
            }
            3 => match r.u8()? {
                b'Z' => Ok(Format::Pointer(Box::new(Format::read_tree(r, depth - 1)?))),
                0 => bad("null pointer format".into()),
                b => bad(format!("bad pointer byte {b}")),
            },
            k @ (4 | 5) => {
                let n = count(r, "array dimension", 3)? - 2;
                let t = Box::new(Format::read_tree(r, depth - 1)?);
                let d = (0..n).map(|_| r.i32()).collect::<Result<Vec<_>, _>>()?;
                Ok(if k == 4 {
                    Format::FixedArray(t, d)
                } else {
                    Format::VarArray(t, d)
                })
            }
            7 => Ok(Format::Named(r.string()?)),
            8 => {
                let n = count(r, "enum", 2)? - 2;
                let max = r.i32()?;
                let names = (0..n).map(|_| r.string()).collect::<Result<Vec<_>, _>>()?;
                Ok(Format::Enum { names, max })
            }
            k => bad(format!("unknown node kind {k}")),
        }
    }

    /// The tree's bytes.
    pub fn tree_bytes(&self, order: super::ByteOrder) -> Vec<u8> {
        let mut w = Writer::new(order);
        self.write_tree(&mut w);
        w.buf
    }

    /// Parse tree bytes (all of them).
    pub fn from_tree_bytes(b: &[u8], order: super::ByteOrder) -> Result<Format, CodecError> {
        let mut r = Reader::new(b, order);
        let f = Format::read_tree(&mut r, MAX_DEPTH)?;
        if r.remaining() > 0 {
            return Err(CodecError::Trailing(r.remaining()));
        }
        Ok(f)
    }
}

/// Deepest format tree or value accepted from a peer.
pub const MAX_DEPTH: usize = 32;
