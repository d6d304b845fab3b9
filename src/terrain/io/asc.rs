//! ESRI ASCII grid (`.asc`): a six-line header then rows of heights, north row first.

use super::{TerrainFileError, check_grid, flip_rows};
use crate::diag::Pos;
use crate::terrain::Heightmap;
use std::fmt::Write;

/// Parse an ASCII grid. Cell-corner headers (`xllcorner`) are converted to sample positions
/// (cell centres); NODATA samples are errors because the simulator needs every height.
pub fn read_asc(text: &str) -> Result<Heightmap, TerrainFileError> {
    let mut header = std::collections::HashMap::new();
    let mut lines = text.lines().enumerate().peekable();
    while let Some(&(ln, line)) = lines.peek() {
        let mut it = line.split_whitespace();
        let Some(key) = it.next() else {
            lines.next();
            continue;
        };
        if !key.chars().next().is_some_and(char::is_alphabetic) {
            break;
        }
        let key = key.to_ascii_lowercase();
        let value = it.next().ok_or_else(|| {
            TerrainFileError::at(Pos { line: ln + 1, col: 1 }, format!("header `{key}` has no value"))
        })?;
        let at = Pos {
            line: ln + 1,
            col: line.find(value).unwrap_or(0) + 1,
        };
        let v: f64 = value.parse().ok().filter(|v: &f64| v.is_finite()).ok_or_else(|| {
            TerrainFileError::at(at, format!("header `{key}`: expected a finite number, got `{value}`"))
        })?;
        if let Some(&(_, first)) = header.get(&key) {
            return Err(TerrainFileError::at(
                Pos { line: ln + 1, col: 1 },
                format!("header `{key}` given twice (first on line {first})"),
            ));
        }
        header.insert(key, (v, ln + 1));
        lines.next();
    }
    let get = |k: &str| header.get(k).map(|&(v, _)| v);
    let need =
        |k: &str| get(k).ok_or_else(|| TerrainFileError::at(Pos { line: 1, col: 1 }, format!("missing header `{k}`")));
    let ncols = need("ncols")?;
    let nrows = need("nrows")?;
    let cell = need("cellsize")?;
    if !(ncols >= 2.0 && nrows >= 2.0 && ncols.fract() == 0.0 && nrows.fract() == 0.0) {
        return Err(TerrainFileError::at(
            Pos { line: 1, col: 1 },
            format!("ncols and nrows must be whole numbers >= 2, got {ncols} and {nrows}"),
        ));
    }
    // Finer than 0.1 mm or coarser than 10 km is no terrain a rover drives on.
    if !(1e-4..=1e4).contains(&cell) {
        let line = header["cellsize"].1;
        return Err(TerrainFileError::at(
            Pos { line, col: 1 },
            format!("cellsize must be in [1e-4, 1e4] m, got {}", crate::diag::num(cell)),
        ));
    }
    let (nx, ny) = (ncols as usize, nrows as usize);
    if nx.saturating_mul(ny) > crate::terrain::generate::MAX_SAMPLES {
        return Err(TerrainFileError::new(format!(
            "grid of {nx} x {ny} samples is larger than the limit"
        )));
    }
    let x0 = match (get("xllcenter"), get("xllcorner")) {
        (Some(c), _) => c,
        (None, Some(c)) => c + cell / 2.0,
        _ => {
            return Err(TerrainFileError::at(
                Pos { line: 1, col: 1 },
                "missing header `xllcorner` or `xllcenter`",
            ));
        }
    };
    let y0 = match (get("yllcenter"), get("yllcorner")) {
        (Some(c), _) => c,
        (None, Some(c)) => c + cell / 2.0,
        _ => {
            return Err(TerrainFileError::at(
                Pos { line: 1, col: 1 },
                "missing header `yllcorner` or `yllcenter`",
            ));
        }
    };
    let nodata = get("nodata_value");
    let mut values = Vec::with_capacity(nx * ny);
    let mut last = Pos { line: 1, col: 1 };
    for (ln, line) in lines {
        let mut col = 0;
        for tok in line.split_whitespace() {
            col = line[col..].find(tok).map_or(col, |c| c + col);
            let pos = Pos {
                line: ln + 1,
                col: col + 1,
            };
            col += tok.len();
            last = pos;
            let v: f64 = tok
                .parse()
                .map_err(|_| TerrainFileError::at(pos, format!("expected a height, got `{tok}`")))?;
            // Heights are stored as f32: 1e39 is finite here and infinite there.
            if !(v as f32).is_finite() {
                return Err(TerrainFileError::at(
                    pos,
                    format!("height is not a finite number within ±3.4e38: `{tok}`"),
                ));
            }
            if nodata == Some(v) {
                return Err(TerrainFileError::at(pos, "NODATA sample: every height must be known"));
            }
            if values.len() == nx * ny {
                return Err(TerrainFileError::at(
                    pos,
                    format!("more than ncols x nrows = {} samples", nx * ny),
                ));
            }
            values.push(v as f32);
        }
    }
    if values.len() != nx * ny {
        return Err(TerrainFileError::at(
            last,
            format!("file is truncated: {} of {} samples", values.len(), nx * ny),
        ));
    }
    check_grid(nx, ny, &values)?;
    Ok(Heightmap::new(nx, ny, (x0, y0), cell, flip_rows(nx, ny, &values)))
}

/// Render a heightmap as an ASCII grid (cell-centre header, heights to 0.1 mm).
pub fn write_asc(map: &Heightmap) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "ncols {}\nnrows {}", map.nx, map.ny);
    let _ = writeln!(s, "xllcenter {}\nyllcenter {}", map.origin.0, map.origin.1);
    let _ = writeln!(s, "cellsize {}\nNODATA_value -9999", map.resolution);
    for j in (0..map.ny).rev() {
        let row: Vec<String> = (0..map.nx).map(|i| format!("{:.4}", map.at(i, j))).collect();
        let _ = writeln!(s, "{}", row.join(" "));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_orientation() {
        let text = "ncols 3\nnrows 2\nxllcorner 10\nyllcorner 20\ncellsize 0.5\nNODATA_value -9999\n1 2 3\n4 5 6\n";
        let m = read_asc(text).unwrap();
        assert_eq!((m.nx, m.ny, m.resolution), (3, 2, 0.5));
        assert_eq!(m.origin, (10.25, 20.25));
        // The last file row is the southern (j = 0) row.
        assert_eq!(m.at(0, 0), 4.0);
        assert_eq!(m.at(2, 1), 3.0);
        let again = read_asc(&write_asc(&m)).unwrap();
        assert_eq!(again, m);
    }

    #[test]
    fn errors_have_positions() {
        let e = read_asc("ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n3 x\n").unwrap_err();
        assert_eq!(e.pos, Some(Pos { line: 7, col: 3 }));
        let e = read_asc("ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n3\n").unwrap_err();
        assert!(e.message.contains("truncated"), "{}", e.message);
        let e = read_asc("ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 nan\n3 4\n").unwrap_err();
        assert_eq!(e.pos, Some(Pos { line: 6, col: 3 }));
        // Finite as f64, infinite as the f32 the map stores: still reported where it is.
        let e = read_asc("ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n3 1e39\n").unwrap_err();
        assert_eq!(e.pos, Some(Pos { line: 7, col: 3 }));
    }
}
