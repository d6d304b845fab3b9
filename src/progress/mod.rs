//! Progress of long work (campaigns, terrain generation, planning against a time budget): an
//! indicatif bar with an ETA on a terminal, and a plain line every few seconds when stderr is
//! a file or a pipe (CI logs, `nohup`), so a long run never looks hung. Nothing goes to stdout,
//! which stays the command's result.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Seconds between plain lines when stderr is not a terminal; `PRRT_PROGRESS_SECONDS`
/// overrides it (0: a line at every update, as the tests use).
pub const PLAIN_EVERY_SECONDS: f64 = 10.0;

/// Work of a known size, counted in `unit`s.
pub struct Progress {
    bar: ProgressBar,
    terminal: bool,
    label: String,
    unit: &'static str,
    total: u64,
    started: Instant,
    every: Duration,
    /// When the last plain line went out.
    last: Mutex<Option<Instant>>,
}

fn plain_interval() -> Duration {
    let s = std::env::var("PRRT_PROGRESS_SECONDS")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .filter(|v| v.is_finite() && *v >= 0.0)
        .unwrap_or(PLAIN_EVERY_SECONDS);
    Duration::from_secs_f64(s)
}

/// `1h02m`, `3m05s`, `42s`.
pub fn clock(d: Duration) -> String {
    let s = d.as_secs();
    if s >= 3600 {
        format!("{}h{:02}m", s / 3600, s / 60 % 60)
    } else if s >= 60 {
        format!("{}m{:02}s", s / 60, s % 60)
    } else {
        format!("{s}s")
    }
}

impl Progress {
    /// `total` units of work called `label` ("calibration", "terrain rows").
    pub fn new(label: &str, unit: &'static str, total: u64) -> Progress {
        let terminal = std::io::stderr().is_terminal();
        let bar = ProgressBar::new(total);
        if terminal {
            bar.set_style(
                ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} {msg} ({elapsed}, ETA {eta})")
                    .expect("a valid template")
                    .progress_chars("=> "),
            );
            bar.set_prefix(label.to_owned());
            bar.set_message(unit);
        } else {
            bar.set_draw_target(ProgressDrawTarget::hidden());
        }
        Progress {
            bar,
            terminal,
            label: label.to_owned(),
            unit,
            total,
            started: Instant::now(),
            every: plain_interval(),
            last: Mutex::new(None),
        }
    }

    /// `n` more units done (from any thread).
    pub fn inc(&self, n: u64) {
        self.bar.inc(n);
        self.plain();
    }

    /// The count reached so far is `pos` (for work measured rather than counted, such as
    /// seconds of a time budget).
    pub fn set(&self, pos: u64) {
        self.bar.set_position(pos.min(self.total));
        self.plain();
    }

    /// The plain line, if stderr is no terminal and the interval has passed.
    fn plain(&self) {
        if self.terminal {
            return;
        }
        let now = Instant::now();
        let mut last = self.last.lock().unwrap_or_else(|e| e.into_inner());
        let due = match *last {
            None => now.duration_since(self.started) >= self.every,
            Some(t) => now.duration_since(t) >= self.every,
        };
        if !due {
            return;
        }
        *last = Some(now);
        eprintln!("{}", self.line());
    }

    /// "calibration: 12/40 trials (30 %), 1m02s elapsed, ETA 2m25s".
    pub fn line(&self) -> String {
        let pos = self.bar.position();
        let elapsed = self.started.elapsed();
        let eta = if pos > 0 && pos < self.total {
            let rest = elapsed.as_secs_f64() * (self.total - pos) as f64 / pos as f64;
            format!(", ETA {}", clock(Duration::from_secs_f64(rest)))
        } else {
            String::new()
        };
        format!(
            "{}: {pos}/{} {} ({:.0} %), {} elapsed{eta}",
            self.label,
            self.total,
            self.unit,
            100.0 * pos as f64 / self.total.max(1) as f64,
            clock(elapsed)
        )
    }

    /// Done: the bar goes away.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clock_reads_like_a_person_writes_it() {
        assert_eq!(clock(Duration::from_secs(42)), "42s");
        assert_eq!(clock(Duration::from_secs(185)), "3m05s");
        assert_eq!(clock(Duration::from_secs(3720)), "1h02m");
    }

    #[test]
    fn the_plain_line_gives_count_share_and_eta() {
        let p = Progress::new("calibration", "trials", 40);
        p.bar.set_position(10);
        let l = p.line();
        assert!(l.starts_with("calibration: 10/40 trials (25 %), "), "{l}");
        assert!(l.contains("ETA"), "{l}");
    }
}
