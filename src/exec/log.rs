//! Execution logs: what was commanded and where the vehicle was, in one CSV format
//! (docs/EXECUTION_LOG.md) that every executor writes and a fit reads. A user can convert
//! their own robot's odometry into it: a few `# key: value` lines, a column header, and one
//! row per odometry sample with the command in force from that sample to the next.

use super::Execution;
use crate::diag::{Diagnostic, Diagnostics, MAX_MAGNITUDE, Pos, num};
use crate::planner::{MAX_CURVATURE, MAX_SPEED};
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// The column header every log has.
pub const COLUMNS: &str = "t,x,y,yaw,v_cmd,curvature_cmd";
/// The first line: the format and its version.
pub const MAGIC: &str = "# prrt execution log v1";

/// One sample: the measured planar pose at `t` and the command in force from `t` on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    pub t: f64,
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
    pub v: f64,
    pub curvature: f64,
}

/// A log: its `# key: value` lines (vehicle, plant, friction, scenario, ...) and its rows.
#[derive(Clone, Debug, PartialEq)]
pub struct Log {
    pub meta: Vec<(String, String)>,
    pub rows: Vec<Row>,
}

impl Log {
    /// The rows of an execution, with `meta` for its header.
    pub fn of(e: &Execution, meta: Vec<(String, String)>) -> Log {
        let rows = e
            .trajectory
            .iter()
            .zip(&e.commands)
            .map(|(&(t, x, y, yaw), &(v, curvature))| Row {
                t,
                x,
                y,
                yaw,
                v,
                curvature,
            })
            .collect();
        Log { meta, rows }
    }

    pub fn meta(&self, key: &str) -> Option<&str> {
        self.meta.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }

    pub fn to_csv(&self) -> String {
        let mut s = format!("{MAGIC}\n");
        for (k, v) in &self.meta {
            let _ = writeln!(s, "# {k}: {}", v.replace('\n', " "));
        }
        let _ = writeln!(s, "{COLUMNS}");
        for r in &self.rows {
            let _ = writeln!(
                s,
                "{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}",
                r.t, r.x, r.y, r.yaw, r.v, r.curvature
            );
        }
        s
    }

    /// Parse a log; every problem with its line:column and column name, as for RON files.
    pub fn parse(path: &Path, text: &str) -> Result<Log, Diagnostics> {
        let mut out = Diagnostics::default();
        let (meta, rows) = {
            let mut report = |line: usize, col: usize, field: Option<&str>, message: String| {
                if out.len() < crate::budget::MAX_REPORTED * 10 {
                    out.push(Diagnostic {
                        file: path.to_path_buf(),
                        pos: Some(Pos { line, col }),
                        field: field.map(str::to_owned),
                        message,
                    });
                }
            };
            let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
            match lines.next() {
                Some((_, l)) if l.trim() == MAGIC => {}
                _ => report(1, 1, None, format!("expected `{MAGIC}` as the first line")),
            }
            let mut meta = Vec::new();
            let mut header_seen = false;
            let mut rows: Vec<Row> = Vec::new();
            let names: Vec<&str> = COLUMNS.split(',').collect();
            for (ln, line) in lines {
                if line.trim().is_empty() {
                    continue;
                }
                if let Some(rest) = line.strip_prefix('#') {
                    match rest.split_once(':') {
                        Some((k, v)) if !header_seen => meta.push((k.trim().to_owned(), v.trim().to_owned())),
                        _ => report(ln, 1, None, "expected `# key: value` before the column header".into()),
                    }
                    continue;
                }
                if !header_seen {
                    if line.trim() != COLUMNS {
                        report(ln, 1, None, format!("expected the column header `{COLUMNS}`"));
                    }
                    header_seen = true;
                    continue;
                }
                let mut v = [0.0f64; 6];
                let (mut col, mut ok, mut k) = (1usize, true, 0usize);
                for cell in line.split(',') {
                    if k < 6 {
                        let range = match k {
                            3 => 1000.0,
                            4 => MAX_SPEED,
                            5 => MAX_CURVATURE,
                            _ => MAX_MAGNITUDE,
                        };
                        match cell.trim().parse::<f64>() {
                            Ok(x) if x.is_finite() && x.abs() <= range => v[k] = x,
                            _ => {
                                report(
                                    ln,
                                    col,
                                    Some(names[k]),
                                    format!("expected a number in [-{}, {}], got `{cell}`", num(range), num(range)),
                                );
                                ok = false;
                            }
                        }
                    }
                    col += cell.len() + 1;
                    k += 1;
                }
                if k != 6 {
                    report(ln, 1, None, format!("expected 6 columns ({COLUMNS}), got {k}"));
                    continue;
                }
                if !ok {
                    continue;
                }
                if let Some(prev) = rows.last()
                    && v[0] <= prev.t
                {
                    report(ln, 1, Some("t"), format!("time {} does not follow {}", v[0], prev.t));
                    continue;
                }
                rows.push(Row {
                    t: v[0],
                    x: v[1],
                    y: v[2],
                    yaw: v[3],
                    v: v[4],
                    curvature: v[5],
                });
            }
            if rows.len() < 2 {
                report(
                    text.lines().count().max(1),
                    1,
                    None,
                    "expected at least two samples".into(),
                );
            }
            (meta, rows)
        };
        out.into_result(Log { meta, rows })
    }

    /// Read and parse a log file (within the text budget).
    pub fn read(path: &Path) -> Result<Log, Diagnostics> {
        let text = crate::source::read_text(path)
            .map_err(|e| Diagnostics::single(path, e.pos, None, format!("cannot read file: {}", e.message)))?;
        Log::parse(path, &text)
    }
}

/// `DIR/run-NNN.csv`: where `execute --log DIR` writes run `i`.
pub fn run_path(dir: &Path, i: usize) -> PathBuf {
    dir.join(format!("run-{i:03}.csv"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn log() -> Log {
        let row = |t: f64| Row {
            t,
            x: t,
            y: -t,
            yaw: 0.1,
            v: 0.5,
            curvature: -0.2,
        };
        Log {
            meta: vec![("vehicle".into(), "ATRV-Jr".into()), ("friction".into(), "0.6".into())],
            rows: vec![row(0.0), row(0.05), row(0.1)],
        }
    }

    #[test]
    fn round_trip() {
        let l = log();
        let back = Log::parse(Path::new("l.csv"), &l.to_csv()).unwrap();
        assert_eq!(back, l);
        assert_eq!(back.meta("friction"), Some("0.6"));
    }

    #[test]
    fn bad_rows_are_located() {
        let text = log().to_csv();
        let bad = text.replace("0.050000,0.050000,-0.050000", "0.050000,NaN,-0.050000");
        let e = Log::parse(Path::new("l.csv"), &bad).unwrap_err();
        let d = &e.0[0];
        assert_eq!((d.pos, d.field.as_deref()), (Some(Pos { line: 6, col: 10 }), Some("x")));
        let back_in_time = text.replace("0.100000,0.100000", "0.010000,0.100000");
        let e = Log::parse(Path::new("l.csv"), &back_in_time).unwrap_err();
        assert!(e.0[0].message.contains("does not follow"), "{e}");
        let short = text.lines().take(5).collect::<Vec<_>>().join("\n");
        assert!(Log::parse(Path::new("l.csv"), &short).is_err());
        assert!(Log::parse(Path::new("l.csv"), "t,x\n1,2\n").is_err());
        let fast = text.replace(",0.500000,", ",500.0,");
        let e = Log::parse(Path::new("l.csv"), &fast).unwrap_err();
        assert_eq!(e.0[0].field.as_deref(), Some("v_cmd"));
    }
}
