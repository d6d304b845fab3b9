//! Shared by the integration tests that run the `prrt` binary.

use std::process::Command;

/// Run `prrt ARGS` from the repository root: (exit code, stdout, stderr).
pub fn prrt(args: &[&str]) -> (i32, String, String) {
    prrt_in(std::path::Path::new(env!("CARGO_MANIFEST_DIR")), args)
}

/// Run `prrt ARGS` from `dir`: (exit code, stdout, stderr).
pub fn prrt_in(dir: &std::path::Path, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_prrt"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run prrt");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}
