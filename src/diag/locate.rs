//! Maps RON field paths to source positions, so semantic errors found after deserialisation
//! (a negative radius, a goal off the map) still point at a line:column.
//!
//! A small tokenizer walks the text and records, for every named field and array element, the
//! dotted path (`obstacles.keep_out[1].radius`), where it starts and where its value ends.
//! Enum variant and struct names are transparent: `generator: Hills(amplitude: 1)` gives
//! `generator.amplitude`.

use super::Pos;
use crate::budget::MAX_NESTING;
use std::collections::HashMap;

#[derive(Clone, Debug)]
struct Entry {
    path: String,
    start: Pos,
    end: Pos,
}

/// Field paths of one RON text with their source extents.
#[derive(Clone, Debug, Default)]
pub struct FieldMap {
    entries: Vec<Entry>,
    /// First entry of each path, so reporting n problems costs n lookups, not n scans.
    index: HashMap<String, usize>,
}

impl FieldMap {
    /// Position of `path`, or of its nearest parent that is written in the file.
    pub fn lookup(&self, path: &str) -> Option<Pos> {
        let mut p = path;
        loop {
            if let Some(&i) = self.index.get(p) {
                return Some(self.entries[i].start);
            }
            let cut = p.rfind(['.', '['])?;
            p = &p[..cut];
        }
    }

    /// Whether the file writes the field at `path` itself.
    pub fn has(&self, path: &str) -> bool {
        self.index.contains_key(path)
    }

    /// The first identifier of the file (the top-level struct name, e.g. `Scenario`).
    pub fn paths(&self) -> impl Iterator<Item = &str> {
        self.entries.iter().map(|e| e.path.as_str())
    }
}

/// The innermost field whose extent contains `pos`.
pub fn field_at(map: &FieldMap, pos: Pos) -> Option<String> {
    map.entries
        .iter()
        .filter(|e| e.start <= pos && pos <= e.end)
        .max_by_key(|e| (e.start, e.path.len()))
        .map(|e| e.path.clone())
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Ident(String),
    Str(String),
    Open(char),
    Close,
    Comma,
    Colon,
    Other,
}

fn tokenize(src: &str) -> Vec<(Tok, Pos)> {
    let chars: Vec<char> = src.chars().collect();
    let mut out = Vec::new();
    let (mut i, mut line, mut col) = (0usize, 1usize, 1usize);
    let advance = |i: &mut usize, line: &mut usize, col: &mut usize, chars: &[char]| {
        if chars[*i] == '\n' {
            *line += 1;
            *col = 1;
        } else {
            *col += 1;
        }
        *i += 1;
    };
    while i < chars.len() {
        let c = chars[i];
        let pos = Pos { line, col };
        if c.is_whitespace() {
            advance(&mut i, &mut line, &mut col, &chars);
        } else if c == '/' && chars.get(i + 1) == Some(&'/') {
            while i < chars.len() && chars[i] != '\n' {
                advance(&mut i, &mut line, &mut col, &chars);
            }
        } else if c == '/' && chars.get(i + 1) == Some(&'*') {
            let mut depth = 0usize;
            while i < chars.len() {
                if chars[i] == '/' && chars.get(i + 1) == Some(&'*') {
                    depth += 1;
                    advance(&mut i, &mut line, &mut col, &chars);
                } else if chars[i] == '*' && chars.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    advance(&mut i, &mut line, &mut col, &chars);
                    if depth == 0 {
                        advance(&mut i, &mut line, &mut col, &chars);
                        break;
                    }
                }
                advance(&mut i, &mut line, &mut col, &chars);
            }
        } else if c == '"' {
            let mut s = String::new();
            advance(&mut i, &mut line, &mut col, &chars);
            while i < chars.len() && chars[i] != '"' {
                if chars[i] == '\\' && i + 1 < chars.len() {
                    advance(&mut i, &mut line, &mut col, &chars);
                }
                s.push(chars[i]);
                advance(&mut i, &mut line, &mut col, &chars);
            }
            if i < chars.len() {
                advance(&mut i, &mut line, &mut col, &chars);
            }
            out.push((Tok::Str(s), pos));
        } else if c.is_alphabetic() || c == '_' {
            let mut s = String::new();
            while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_' || chars[i] == '#') {
                s.push(chars[i]);
                advance(&mut i, &mut line, &mut col, &chars);
            }
            let s = s.strip_prefix("r#").map(str::to_owned).unwrap_or(s);
            out.push((Tok::Ident(s), pos));
        } else {
            let t = match c {
                '(' | '[' | '{' => Tok::Open(c),
                ')' | ']' | '}' => Tok::Close,
                ',' => Tok::Comma,
                ':' => Tok::Colon,
                _ => Tok::Other,
            };
            advance(&mut i, &mut line, &mut col, &chars);
            out.push((t, pos));
        }
    }
    out
}

struct Frame {
    path: String,
    is_array: bool,
    index: usize,
    /// Entry of the field or element currently being read in this frame.
    current: Option<usize>,
    /// Path for a child container opened now (the current field's path).
    child_path: String,
}

fn join(parent: &str, name: &str) -> String {
    if parent.is_empty() {
        name.to_owned()
    } else {
        format!("{parent}.{name}")
    }
}

/// Build the field map of a RON text. Never fails: on malformed text it records what it can.
pub fn locate_fields(src: &str) -> FieldMap {
    let toks = tokenize(src);
    let mut map = FieldMap::default();
    let mut stack: Vec<Frame> = vec![Frame {
        path: String::new(),
        is_array: false,
        index: 0,
        current: None,
        child_path: String::new(),
    }];
    let close_current = |map: &mut FieldMap, frame: &mut Frame, pos: Pos| {
        if let Some(ix) = frame.current.take() {
            map.entries[ix].end = pos;
        }
    };
    let mut k = 0;
    while k < toks.len() {
        let (tok, pos) = (&toks[k].0, toks[k].1);
        let next_is_colon = matches!(toks.get(k + 1), Some((Tok::Colon, _)));
        let depth = stack.len();
        // Past the nesting budget nothing is recorded (the parser refuses such a file anyway),
        // so the paths cannot grow with the depth and the map stays linear in the text.
        let record = depth <= MAX_NESTING;
        let top = stack.last_mut().expect("root frame");
        // An array element starts at its first token.
        if record && top.is_array && top.current.is_none() && !matches!(tok, Tok::Close | Tok::Comma) {
            let path = format!("{}[{}]", top.path, top.index);
            map.entries.push(Entry {
                path: path.clone(),
                start: pos,
                end: pos,
            });
            top.current = Some(map.entries.len() - 1);
            top.child_path = path;
        }
        match tok {
            Tok::Ident(name) | Tok::Str(name) if record && next_is_colon && !top.is_array => {
                close_current(&mut map, top, pos);
                let path = join(&top.path, name);
                map.entries.push(Entry {
                    path: path.clone(),
                    start: pos,
                    end: pos,
                });
                top.current = Some(map.entries.len() - 1);
                top.child_path = path;
                k += 1; // skip the colon
            }
            Tok::Open(c) => {
                let path = if record { top.child_path.clone() } else { String::new() };
                stack.push(Frame {
                    child_path: path.clone(),
                    path,
                    is_array: *c == '[',
                    index: 0,
                    current: None,
                });
            }
            Tok::Close if depth > 1 => {
                let mut f = stack.pop().expect("non-root frame");
                close_current(&mut map, &mut f, pos);
            }
            Tok::Comma => {
                close_current(&mut map, top, pos);
                top.index += 1;
                top.child_path = top.path.clone();
            }
            _ => {}
        }
        k += 1;
    }
    // Anything still open (a truncated file) runs past the end of the text.
    let end = Pos {
        line: usize::MAX,
        col: usize::MAX,
    };
    for e in &mut map.entries {
        if e.end < e.start {
            e.end = end;
        }
    }
    while let Some(mut f) = stack.pop() {
        close_current(&mut map, &mut f, end);
    }
    for (i, e) in map.entries.iter().enumerate() {
        map.index.entry(e.path.clone()).or_insert(i);
    }
    map
}

/// The first identifier in a RON text: the top-level type name, if the file writes one.
pub fn top_level_name(src: &str) -> Option<String> {
    tokenize(src).into_iter().find_map(|(t, _)| match t {
        Tok::Ident(s) => Some(s),
        _ => None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_and_positions() {
        let src = "Scenario(\n  name: \"x\",\n  goal: (x: 1.0, tolerance: -2),\n  obstacles: (keep_out: [Disc(center: (1, 2), radius: 3), Disc(radius: -1)]),\n)";
        let m = locate_fields(src);
        assert_eq!(m.lookup("name"), Some(Pos { line: 2, col: 3 }));
        assert_eq!(m.lookup("goal.tolerance"), Some(Pos { line: 3, col: 18 }));
        assert_eq!(m.lookup("obstacles.keep_out[1].radius"), Some(Pos { line: 4, col: 64 }));
        // Missing leaf falls back to the parent.
        assert_eq!(m.lookup("goal.heading"), Some(Pos { line: 3, col: 3 }));
        assert_eq!(
            field_at(&m, Pos { line: 3, col: 30 }).as_deref(),
            Some("goal.tolerance")
        );
        assert_eq!(top_level_name(src).as_deref(), Some("Scenario"));
    }

    #[test]
    fn comments_and_strings_do_not_confuse() {
        let src = "// a: (\n( /* b: [ */ p: \"q: (\", r: [1, 2, 3] )";
        let m = locate_fields(src);
        let paths: Vec<&str> = m.paths().collect();
        assert_eq!(paths, vec!["p", "r", "r[0]", "r[1]", "r[2]"]);
    }

    #[test]
    fn deep_nesting_records_nothing_past_the_budget() {
        let src = "[".repeat(40_000);
        let m = locate_fields(&src);
        assert_eq!(
            m.paths().count(),
            MAX_NESTING - 1,
            "one element per level below the root"
        );
        assert!(m.paths().all(|p| p.len() <= 4 * MAX_NESTING), "paths stay short");
    }
}
