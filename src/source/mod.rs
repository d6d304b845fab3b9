//! Where input comes from and output goes to: the file system, or the shipped files compiled
//! into the binary (everything under `scenarios/` and `assets/`) under the `<embedded>/`
//! prefix, so every default works from any directory with no files at all; and atomic writes.

use crate::budget;
use crate::diag::Pos;
use std::path::{Component, Path, PathBuf};

/// Path prefix of compiled-in files.
pub const EMBEDDED: &str = "<embedded>";

/// Every file under `scenarios/` and `assets/`, by its path in the repository (build.rs).
static FILES: &[(&str, &[u8])] = include!(concat!(env!("OUT_DIR"), "/embedded.rs"));

/// The path of the embedded default scenario.
pub fn default_scenario() -> PathBuf {
    Path::new(EMBEDDED).join("scenarios/default.ron")
}

fn embedded_key(path: &Path) -> Option<String> {
    let rest = path.strip_prefix(EMBEDDED).ok()?;
    Some(rest.to_string_lossy().replace('\\', "/"))
}

/// Why an input file could not be read as what prrt expects; `pos` when the bytes themselves
/// are at fault (not UTF-8).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct ReadError {
    pub pos: Option<Pos>,
    pub message: String,
}

impl ReadError {
    fn io(e: std::io::Error) -> ReadError {
        ReadError {
            pos: None,
            message: e.to_string(),
        }
    }
}

/// Read a text file, from the binary when the path is under `<embedded>/`. A UTF-8 byte-order
/// mark is dropped (editors on Windows write one); bytes that are not UTF-8 are reported at
/// their line:column.
pub fn read_text(path: &Path) -> Result<String, ReadError> {
    decode_text(read_bytes_limited(path, budget::MAX_TEXT_BYTES)?)
}

/// `bytes` as text: BOM dropped, the first byte that is not UTF-8 located.
pub fn decode_text(mut bytes: Vec<u8>) -> Result<String, ReadError> {
    if bytes.starts_with(b"\xEF\xBB\xBF") {
        bytes.drain(..3);
    }
    String::from_utf8(bytes).map_err(|e| {
        let good = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let text = std::str::from_utf8(good).unwrap_or_default();
        let line = text.matches('\n').count() + 1;
        let col = text.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        ReadError {
            pos: Some(Pos { line, col }),
            message: format!(
                "not UTF-8 text: byte 0x{:02X} cannot start or continue a character",
                e.as_bytes()[good.len()]
            ),
        }
    })
}

/// Read a binary file (terrain images), from the binary when the path is under `<embedded>/`.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>, ReadError> {
    read_bytes_limited(path, budget::MAX_BINARY_BYTES)
}

fn read_bytes_limited(path: &Path, limit: u64) -> Result<Vec<u8>, ReadError> {
    match embedded_key(path) {
        Some(key) => FILES
            .iter()
            .find(|(k, _)| *k == key)
            .map(|(_, v)| v.to_vec())
            .ok_or_else(|| ReadError {
                pos: None,
                message: "no such embedded file".into(),
            }),
        None => read_file(path, limit),
    }
}

/// Whether `path` names a file that exists (on disk or embedded).
pub fn exists(path: &Path) -> bool {
    match embedded_key(path) {
        Some(key) => FILES.iter().any(|(k, _)| *k == key),
        None => path.is_file(),
    }
}

/// A shipped file, `rel` to the repository root (`scenarios/...`), as the binary holds it.
pub fn shipped(rel: &str) -> PathBuf {
    Path::new(EMBEDDED).join(rel)
}

/// The bytes of a regular file no larger than `limit`, checked before anything is read.
fn read_file(path: &Path, limit: u64) -> Result<Vec<u8>, ReadError> {
    let meta = std::fs::metadata(path).map_err(ReadError::io)?;
    let refuse = |message: String| ReadError { pos: None, message };
    if meta.is_dir() {
        return Err(refuse("it is a directory, not a file".into()));
    }
    if meta.len() > limit {
        return Err(refuse(format!(
            "file is {} bytes, more than the limit of {limit} (docs/BUDGETS.md)",
            meta.len()
        )));
    }
    std::fs::read(path).map_err(ReadError::io)
}

/// Write `bytes` to `path` atomically (temporary file in the same folder, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    // A failed write (a full disk) or rename leaves neither a partial file nor the temporary.
    let written = std::fs::File::create(&tmp).and_then(|mut f| {
        std::io::Write::write_all(&mut f, bytes)?;
        f.sync_all()
    });
    written.and_then(|_| std::fs::rename(&tmp, path)).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

/// Fail now, before any work, when `path`'s folder cannot take a new file (missing, read-only,
/// not a folder), so a long run does not end in an error about its output.
pub fn probe_writable(path: &Path) -> std::io::Result<()> {
    if path.is_dir() {
        return Err(std::io::Error::other("it is a directory, not a file"));
    }
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    // Unique per call: trials probe their folders in parallel.
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let k = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let probe = dir.join(format!(".prrt-probe-{}-{k}", std::process::id()));
    std::fs::write(&probe, b"").and_then(|_| std::fs::remove_file(&probe))
}

/// `target` as a path relative to the folder `base` (both made absolute first), for a file
/// that must find another from wherever the two are moved together. Embedded paths stay as
/// they are.
pub fn relative_to(target: &Path, base: &Path) -> PathBuf {
    if target.starts_with(EMBEDDED) {
        return target.to_path_buf();
    }
    let abs =
        |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| std::env::current_dir().unwrap_or_default().join(p));
    let (t, b) = (abs(target), abs(base));
    let common = t.components().zip(b.components()).take_while(|(x, y)| x == y).count();
    let mut out = PathBuf::new();
    for _ in b.components().skip(common) {
        out.push("..");
    }
    for c in t.components().skip(common) {
        out.push(c.as_os_str());
    }
    out
}

/// Resolve `rel` against the folder of `file` (absolute `rel` stays as it is), folding `..`.
/// An embedded `rel` stays as it is too: [`relative_to`] keeps a shipped config's path
/// embedded, and a campaign folder that names one must find it again (`experiment merge`).
pub fn resolve(file: &Path, rel: &str) -> PathBuf {
    let rel = Path::new(rel);
    if rel.is_absolute() || rel.starts_with(EMBEDDED) {
        return rel.to_path_buf();
    }
    let base = file.parent().unwrap_or(Path::new(""));
    let mut out = PathBuf::new();
    for c in base.join(rel).components() {
        match c {
            Component::ParentDir if matches!(out.components().next_back(), Some(Component::Normal(_))) => {
                out.pop();
            }
            Component::CurDir => {}
            other => out.push(other.as_os_str()),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_embedded_path_survives_relative_to_and_resolve() {
        let shipped = shipped("scenarios/experiments/fig2.ron");
        let rel = relative_to(&shipped, Path::new("out/a"));
        assert_eq!(resolve(Path::new("out/a/campaign.ron"), rel.to_str().unwrap()), shipped);
    }

    #[test]
    fn embedded_default_and_relative_resolution() {
        let d = default_scenario();
        assert!(read_text(&d).unwrap().contains("Scenario"));
        let v = resolve(&d, "vehicles/4wb.ron");
        assert_eq!(v, Path::new("<embedded>/scenarios/vehicles/4wb.ron"));
        assert!(read_text(&v).is_ok());
        assert_eq!(resolve(Path::new("a/b/c.ron"), "../d.ron"), Path::new("a/d.ron"));
        assert!(read_text(Path::new("<embedded>/nope.ron")).is_err());
    }

    #[test]
    fn bom_is_dropped_and_bad_bytes_are_located() {
        assert_eq!(decode_text(b"\xEF\xBB\xBF(a: 1)".to_vec()).unwrap(), "(a: 1)");
        let e = decode_text(b"(\n  na\xFFme: 1)".to_vec()).unwrap_err();
        assert_eq!(e.pos, Some(Pos { line: 2, col: 5 }));
        assert!(e.message.contains("0xFF"), "{}", e.message);
        let dir = read_text(Path::new("src")).unwrap_err();
        assert!(dir.message.contains("directory"), "{}", dir.message);
    }
}
