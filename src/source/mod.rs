//! Where input text comes from: the file system, or the files compiled into the binary (the
//! default scenario and the paper's vehicles) under the `<embedded>/` prefix, so `prrt plan`
//! works from any directory with no files at all.

use std::path::{Component, Path, PathBuf};

/// Path prefix of compiled-in files.
pub const EMBEDDED: &str = "<embedded>";

static FILES: &[(&str, &str)] = &[
    ("scenarios/default.ron", include_str!("../../scenarios/default.ron")),
    (
        "scenarios/vehicles/4wb.ron",
        include_str!("../../scenarios/vehicles/4wb.ron"),
    ),
    (
        "scenarios/vehicles/6wb.ron",
        include_str!("../../scenarios/vehicles/6wb.ron"),
    ),
    (
        "scenarios/vehicles/6wrb.ron",
        include_str!("../../scenarios/vehicles/6wrb.ron"),
    ),
    (
        "scenarios/vehicles/atrv_jr.ron",
        include_str!("../../scenarios/vehicles/atrv_jr.ron"),
    ),
];

/// The path of the embedded default scenario.
pub fn default_scenario() -> PathBuf {
    Path::new(EMBEDDED).join("scenarios/default.ron")
}

fn embedded_key(path: &Path) -> Option<String> {
    let rest = path.strip_prefix(EMBEDDED).ok()?;
    Some(rest.to_string_lossy().replace('\\', "/"))
}

/// Read a text file, from the binary when the path is under `<embedded>/`.
pub fn read_text(path: &Path) -> std::io::Result<String> {
    if let Some(key) = embedded_key(path) {
        return FILES
            .iter()
            .find(|(k, _)| *k == key)
            .map(|(_, v)| v.to_string())
            .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::NotFound, "no such embedded file"));
    }
    std::fs::read_to_string(path)
}

/// Read a binary file (terrain images); embedded files hold text only.
pub fn read_bytes(path: &Path) -> std::io::Result<Vec<u8>> {
    if embedded_key(path).is_some() {
        return read_text(path).map(String::into_bytes);
    }
    std::fs::read(path)
}

/// Resolve `rel` against the folder of `file` (absolute `rel` stays as it is), folding `..`.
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

pub fn resolve(file: &Path, rel: &str) -> PathBuf {
    let rel = Path::new(rel);
    if rel.is_absolute() {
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
    fn embedded_default_and_relative_resolution() {
        let d = default_scenario();
        assert!(read_text(&d).unwrap().contains("Scenario"));
        let v = resolve(&d, "vehicles/4wb.ron");
        assert_eq!(v, Path::new("<embedded>/scenarios/vehicles/4wb.ron"));
        assert!(read_text(&v).is_ok());
        assert_eq!(resolve(Path::new("a/b/c.ron"), "../d.ron"), Path::new("a/d.ron"));
        assert!(read_text(Path::new("<embedded>/nope.ron")).is_err());
    }
}
