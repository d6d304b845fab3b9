//! Embeds the shipped inputs (everything under `scenarios/` and `assets/`) in the binary, so
//! every default path (`<embedded>/scenarios/...`) works from any working directory and a
//! copied binary still has its scenarios, vehicles, configs and terrains.

use std::path::Path;

fn walk(dir: &Path, out: &mut Vec<String>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir).expect("shipped folder").flatten().collect();
    entries.sort_by_key(|e| e.path());
    for e in entries {
        let p = e.path();
        if p.is_dir() {
            walk(&p, out);
        } else {
            out.push(p.to_string_lossy().replace('\\', "/"));
        }
    }
}

fn main() {
    let root = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    let mut files = Vec::new();
    for sub in ["scenarios", "assets"] {
        println!("cargo:rerun-if-changed={sub}");
        walk(Path::new(&root).join(sub).as_path(), &mut files);
    }
    let mut table = String::from("&[\n");
    for f in &files {
        let rel = f.strip_prefix(&root).unwrap_or(f).trim_start_matches('/');
        table.push_str(&format!("    ({rel:?}, include_bytes!({f:?}).as_slice()),\n"));
    }
    table.push(']');
    let out = Path::new(&std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("embedded.rs");
    std::fs::write(out, table).expect("write the embedded table");
}
