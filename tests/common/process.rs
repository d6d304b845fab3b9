//! Child processes of the `prrt` binary for the tests that run several (a central, a robot):
//! killed when dropped, so a failing test leaves nothing running.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};

pub const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// A child process killed when dropped.
pub struct Proc(pub Child);

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `prrt ARGS`, run from the repository root.
pub fn prrt(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_prrt"));
    c.args(args).current_dir(ROOT);
    c
}

/// Start a central on a free port (with `extra` flags); returns it and "127.0.0.1:PORT".
pub fn central_with(extra: &[&str]) -> (Proc, String) {
    let mut child = prrt(&[&["ipc", "central", "--port", "0", "--bind", "127.0.0.1"], extra].concat())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let port = line.trim().rsplit(':').next().unwrap().to_owned();
    (Proc(child), format!("127.0.0.1:{port}"))
}
