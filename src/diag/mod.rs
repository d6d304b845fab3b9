//! Diagnostics for user input: every problem names the file, the line:column when the format
//! has one, and the field, so a user can fix the file without reading our code.

mod locate;

pub use locate::{FieldMap, field_at, locate_fields, top_level_name};

use std::fmt;
use std::path::{Path, PathBuf};

/// A 1-based line and column in a text file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Pos {
    pub line: usize,
    pub col: usize,
}

impl fmt::Display for Pos {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.line, self.col)
    }
}

/// One problem in one input file.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    pub file: PathBuf,
    pub pos: Option<Pos>,
    /// Dotted field path such as `vehicle.wheel.radius` or `obstacles.keep_out[1].radius`.
    pub field: Option<String>,
    pub message: String,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(p) = self.pos {
            write!(f, ":{p}")?;
        }
        write!(f, ": ")?;
        if let Some(field) = &self.field {
            write!(f, "field `{field}`: ")?;
        }
        write!(f, "{}", self.message)
    }
}

/// Every problem found in an input, reported together (a user fixes them in one pass).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Diagnostics(pub Vec<Diagnostic>);

impl Diagnostics {
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
    pub fn len(&self) -> usize {
        self.0.len()
    }
    pub fn push(&mut self, d: Diagnostic) {
        self.0.push(d);
    }
    pub fn extend(&mut self, other: Diagnostics) {
        self.0.extend(other.0);
    }
    /// `Ok(value)` when nothing was reported, the diagnostics otherwise.
    pub fn into_result<T>(self, value: T) -> Result<T, Diagnostics> {
        if self.0.is_empty() { Ok(value) } else { Err(self) }
    }
    pub fn single(file: &Path, pos: Option<Pos>, field: Option<&str>, message: String) -> Self {
        Diagnostics(vec![Diagnostic {
            file: file.to_path_buf(),
            pos,
            field: field.map(str::to_owned),
            message,
        }])
    }
}

impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // A generated file can hold a problem per line; the first ones are what a user fixes.
        for (i, d) in self.0.iter().take(crate::budget::MAX_REPORTED).enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "error: {d}")?;
        }
        if let Some(rest) = self.0.len().checked_sub(crate::budget::MAX_REPORTED).filter(|&n| n > 0) {
            write!(f, "\n... and {rest} more, not listed")?;
        }
        Ok(())
    }
}

impl std::error::Error for Diagnostics {}

/// The widest range of any number prrt reads, in SI units, for fields with no narrower range
/// of their own: products of two such numbers stay far from overflow, and a typo of `1e300`
/// is refused rather than simulated.
pub const MAX_MAGNITUDE: f64 = 1e9;

/// Collects semantic problems of one RON file, resolving field paths to source positions.
pub struct Checker<'a> {
    file: &'a Path,
    fields: &'a FieldMap,
    prefix: String,
    out: Diagnostics,
}

impl<'a> Checker<'a> {
    pub fn new(file: &'a Path, fields: &'a FieldMap) -> Self {
        Checker {
            file,
            fields,
            prefix: String::new(),
            out: Diagnostics::default(),
        }
    }

    /// A checker for a sub-structure: field paths it reports get `prefix.` in front.
    pub fn nested(file: &'a Path, fields: &'a FieldMap, prefix: &str) -> Self {
        Checker {
            file,
            fields,
            prefix: prefix.to_owned(),
            out: Diagnostics::default(),
        }
    }

    fn full(&self, field: &str) -> String {
        if self.prefix.is_empty() {
            field.to_owned()
        } else if field.is_empty() {
            self.prefix.clone()
        } else {
            format!("{}.{}", self.prefix, field)
        }
    }

    /// Report a problem at `field` (the position is the field's, or its nearest written parent's).
    pub fn error(&mut self, field: &str, message: impl Into<String>) {
        let full = self.full(field);
        let pos = self.fields.lookup(&full);
        self.out.push(Diagnostic {
            file: self.file.to_path_buf(),
            pos,
            field: Some(full),
            message: message.into(),
        });
    }

    /// `value` must be finite, > 0 and at most [`MAX_MAGNITUDE`].
    pub fn positive(&mut self, field: &str, value: f64) {
        if !(value.is_finite() && value > 0.0 && value <= MAX_MAGNITUDE) {
            self.error(
                field,
                format!("expected a number in (0, {}], got {}", num(MAX_MAGNITUDE), num(value)),
            );
        }
    }

    /// `value` must lie in `[0, MAX_MAGNITUDE]`.
    pub fn non_negative(&mut self, field: &str, value: f64) {
        self.in_range(field, value, 0.0, MAX_MAGNITUDE);
    }

    /// `value` must lie in `[-MAX_MAGNITUDE, MAX_MAGNITUDE]`.
    pub fn finite(&mut self, field: &str, value: f64) {
        self.in_range(field, value, -MAX_MAGNITUDE, MAX_MAGNITUDE);
    }

    /// An angle a user writes, rad: one turn either way.
    pub fn angle(&mut self, field: &str, value: f64) {
        self.in_range(field, value, -std::f64::consts::TAU, std::f64::consts::TAU);
    }

    /// `value` must lie in `[lo, hi]`.
    pub fn in_range(&mut self, field: &str, value: f64, lo: f64, hi: f64) {
        if !(value.is_finite() && value >= lo && value <= hi) {
            self.error(
                field,
                format!("expected a number in [{}, {}], got {}", num(lo), num(hi), num(value)),
            );
        }
    }

    /// Whether any problem was reported so far.
    pub fn has_errors(&self) -> bool {
        !self.out.is_empty()
    }

    pub fn push_all(&mut self, other: Diagnostics) {
        self.out.extend(other);
    }

    pub fn finish(self) -> Diagnostics {
        self.out
    }
}

/// A number as a reader wants it in a message: `1e300`, not three hundred digits.
pub fn num(v: f64) -> String {
    if v.is_finite() && v != 0.0 && (v.abs() >= 1e6 || v.abs() < 1e-4) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Turn a RON deserialisation error into a diagnostic naming the field that encloses it.
pub fn from_ron_error(file: &Path, src: &str, err: &ron::error::SpannedError) -> Diagnostics {
    let pos = Pos {
        line: err.span.start.line,
        col: err.span.start.col,
    };
    let fields = locate_fields(src);
    let mut field = field_at(&fields, pos);
    // ron names the offending field itself for these; prefer its exact name.
    use ron::error::Error as E;
    let named = match &err.code {
        E::NoSuchStructField { found, .. } => Some(found.to_string()),
        E::MissingStructField { field, .. } => Some(field.to_string()),
        E::DuplicateStructField { field, .. } => Some(field.to_string()),
        _ => None,
    };
    if let Some(name) = named {
        let leaf_matches = field
            .as_deref()
            .is_some_and(|f| f == name || f.ends_with(&format!(".{name}")));
        if !leaf_matches {
            field = Some(match field {
                Some(parent) => format!("{parent}.{name}"),
                None => name,
            });
        }
    }
    Diagnostics::single(file, Some(pos), field.as_deref(), err.code.to_string())
}
