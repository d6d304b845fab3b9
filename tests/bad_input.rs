//! The bad-input corpus: every file under tests/bad_input/ must make `prrt check` exit with
//! code 2, without a panic, with a message naming the file, a line:column, and the field its
//! header announces (`// expect-field: ...`, one line per expected problem).

use std::path::{Path, PathBuf};
use std::process::Command;

fn corpus() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_input");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("corpus folder")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    files
}

fn expected_fields(text: &str) -> Vec<String> {
    text.lines()
        .filter_map(|l| l.strip_prefix("// expect-field: "))
        .map(|f| f.trim().to_owned())
        .collect()
}

#[test]
fn corpus_is_large_enough() {
    assert!(corpus().len() >= 20, "the corpus must hold at least 20 broken files");
}

#[test]
fn every_bad_file_is_rejected_clearly() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for file in corpus() {
        let rel = file.strip_prefix(root).unwrap();
        let text = std::fs::read_to_string(&file).unwrap();
        let fields = expected_fields(&text);
        assert!(!fields.is_empty(), "{} has no `// expect-field:` header", rel.display());
        let out = Command::new(env!("CARGO_BIN_EXE_prrt"))
            .arg("check")
            .arg(rel)
            .current_dir(root)
            .output()
            .expect("run prrt");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{}: exit code; stderr:\n{stderr}",
            rel.display()
        );
        assert!(!stderr.contains("panicked"), "{} panicked:\n{stderr}", rel.display());
        for field in &fields {
            let line = stderr
                .lines()
                .find(|l| l.contains(&format!("field `{field}`")))
                .unwrap_or_else(|| panic!("{}: no message names field `{field}`:\n{stderr}", rel.display()));
            // error: FILE:LINE:COL: field `...`: message
            let prefix = format!("error: {}:", rel.display());
            let rest = line
                .strip_prefix(&prefix)
                .unwrap_or_else(|| panic!("{}: message does not start with the file:\n{line}", rel.display()));
            let mut parts = rest.splitn(3, ':');
            let ln: usize = parts
                .next()
                .and_then(|s| s.parse().ok())
                .unwrap_or_else(|| panic!("{}: no line number in\n{line}", rel.display()));
            let col: usize = parts
                .next()
                .and_then(|s| s.parse().ok())
                .unwrap_or_else(|| panic!("{}: no column in\n{line}", rel.display()));
            // The position must point at the field (missing fields point at the enclosing struct).
            if !line.contains("missing field") {
                let src_line = text.lines().nth(ln - 1).unwrap_or_default();
                let leaf = field.rsplit('.').next().unwrap().split('[').next().unwrap();
                assert!(
                    src_line.contains(leaf),
                    "{}: {ln}:{col} is `{src_line}`, which does not hold `{leaf}`",
                    rel.display()
                );
                assert!(
                    col >= 1 && col <= src_line.chars().count() + 1,
                    "{}: column {col} is off line {ln}",
                    rel.display()
                );
            }
        }
        assert!(!stdout_has_ok(&out.stdout), "{}: printed ok", rel.display());
    }
}

fn stdout_has_ok(stdout: &[u8]) -> bool {
    String::from_utf8_lossy(stdout).contains(": ok")
}

#[test]
fn several_problems_are_reported_together() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = Command::new(env!("CARGO_BIN_EXE_prrt"))
        .args(["check", "tests/bad_input/several_problems.ron"])
        .current_dir(root)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        stderr.lines().filter(|l| l.starts_with("error: ")).count(),
        3,
        "{stderr}"
    );
    assert!(stderr.contains("3 problems found"));
}

#[test]
fn missing_scenario_file_is_bad_input() {
    let out = Command::new(env!("CARGO_BIN_EXE_prrt"))
        .args(["check", "no/such/file.ron"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no/such/file.ron"));
}
