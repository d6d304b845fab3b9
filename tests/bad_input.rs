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
        // Lossy: one case holds a byte that is not UTF-8 on purpose.
        let text = String::from_utf8_lossy(&std::fs::read(&file).unwrap()).into_owned();
        let fields = expected_fields(&text);
        assert!(!fields.is_empty(), "{} has no `// expect-field:` header", rel.display());
        // Under a 1 GiB address-space limit: a file that makes prrt allocate past its budget
        // fails here rather than exhausting the machine.
        let out = Command::new("sh")
            .args([
                "-c",
                "ulimit -v 1048576 && exec \"$0\" \"$@\"",
                env!("CARGO_BIN_EXE_prrt"),
            ])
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

#[test]
fn eighty_thousand_problems_are_counted_in_linear_time_and_the_first_hundred_listed() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(root.join("tests/bad_input/negative_radius.ron")).unwrap();
    let discs: Vec<String> = (0..80_000)
        .map(|i| format!("Disc(center: ({}.0, 1.0), radius: -1.0)", i % 7))
        .collect();
    let start = base.find("keep_out: [").expect("negative_radius.ron has keep_out") + "keep_out: [".len();
    let end = start + base[start..].find(']').unwrap();
    let text = format!("{}{}{}", &base[..start], discs.join(",\n"), &base[end..]);
    let text = text.replace("../../scenarios/", &format!("{}/scenarios/", root.display()));
    let file = dir.path().join("many.ron");
    std::fs::write(&file, text).unwrap();
    let t = std::time::Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_prrt"))
        .arg("check")
        .arg(&file)
        .output()
        .unwrap();
    // A hang guard, not a speed target: the quadratic report took 67 s.
    assert!(
        t.elapsed() < std::time::Duration::from_secs(30),
        "took {:?}",
        t.elapsed()
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        stderr.lines().filter(|l| l.starts_with("error: ")).count(),
        100,
        "{stderr}"
    );
    assert!(stderr.contains("... and 79900 more, not listed"), "{stderr}");
    assert!(stderr.contains("80000 problems found"), "{stderr}");
}

#[test]
fn a_byte_order_mark_is_accepted() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root.join("scenarios/default.ron")).unwrap();
    let text = text.replace("vehicles/", &format!("{}/scenarios/vehicles/", root.display()));
    let file = dir.path().join("bom.ron");
    std::fs::write(&file, [b"\xEF\xBB\xBF".as_slice(), text.as_bytes()].concat()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_prrt"))
        .arg("check")
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
}
