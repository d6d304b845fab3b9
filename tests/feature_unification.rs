//! The README's second command (`cargo test --release`) must reuse what its first command
//! (`cargo build --release`) built. Cargo resolves features without the dev-dependencies for
//! the first and with them for the second; a shared dependency that gets an extra feature from
//! a dev-dependency is compiled twice, with everything above it (for `regex-syntax`, arrow and
//! every rerun crate: a 16-minute rebuild). This test asks cargo itself for both resolutions.

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

/// `package version -> the feature sets it is compiled with`, as `cargo tree` resolves them
/// for the given edge kinds (a package can be compiled twice: once for the target, once as a
/// build dependency for the host).
fn resolve(edges: &str) -> BTreeMap<String, BTreeSet<String>> {
    let out = Command::new(env!("CARGO"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "tree",
            "--offline",
            "--locked",
            "--prefix",
            "none",
            "-f",
            "{p}|{f}",
            "-e",
            edges,
        ])
        .output()
        .expect("run cargo tree");
    assert!(
        out.status.success(),
        "cargo tree failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut map: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let line = line.trim_end_matches(" (*)");
        let Some((pkg, features)) = line.split_once('|') else {
            continue;
        };
        // `{p}` is "name vX.Y.Z" plus " (path)" for the root; the root's features are ours.
        let pkg: String = pkg.split_whitespace().take(2).collect::<Vec<_>>().join(" ");
        map.entry(pkg).or_default().insert(features.to_owned());
    }
    map
}

#[test]
fn dev_dependencies_add_no_feature_to_a_shared_dependency() {
    let build = resolve("normal,build");
    let test = resolve("normal,build,dev");
    assert!(build.len() > 100, "cargo tree listed only {} packages", build.len());
    assert!(
        build.keys().any(|k| k.starts_with("rerun ")),
        "rerun is not in the build graph"
    );
    let differ: Vec<String> = build
        .iter()
        .filter_map(|(pkg, f)| match test.get(pkg) {
            Some(g) if g != f => Some(format!("{pkg}: build {f:?}, test {g:?}")),
            _ => None,
        })
        .collect();
    assert!(
        differ.is_empty(),
        "these dependencies are compiled twice (add the test build's features to [dependencies] in Cargo.toml):\n{}",
        differ.join("\n")
    );
}
