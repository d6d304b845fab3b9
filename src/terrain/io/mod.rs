//! Heightmap files: ESRI ASCII grid, 16-bit grayscale PNG and float32 GeoTIFF, read and written.
//!
//! Image rows run north to south (row 0 = largest y); the grid's rows run south to north, so
//! every reader and writer flips rows.

mod asc;
mod geotiff;
mod png16;

pub use asc::{read_asc, write_asc};
pub use geotiff::{read_geotiff, write_geotiff};
pub use png16::{read_png16, write_png16};

use crate::diag::Pos;
use std::path::Path;

/// Why a terrain file could not be read; `pos` for text formats.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct TerrainFileError {
    pub pos: Option<Pos>,
    pub message: String,
}

impl TerrainFileError {
    pub fn new(message: impl Into<String>) -> Self {
        TerrainFileError {
            pos: None,
            message: message.into(),
        }
    }
    pub fn at(pos: Pos, message: impl Into<String>) -> Self {
        TerrainFileError {
            pos: Some(pos),
            message: message.into(),
        }
    }
}

/// Supported heightmap formats, chosen by file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Asc,
    Png,
    GeoTiff,
}

impl Format {
    pub fn from_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "asc" => Some(Format::Asc),
            "png" => Some(Format::Png),
            "tif" | "tiff" => Some(Format::GeoTiff),
            _ => None,
        }
    }
}

/// Reject grids that no simulator can use.
pub(crate) fn check_grid(nx: usize, ny: usize, values: &[f32]) -> Result<(), TerrainFileError> {
    if nx < 2 || ny < 2 {
        return Err(TerrainFileError::new(format!(
            "grid is {nx} x {ny}; at least 2 x 2 samples are needed"
        )));
    }
    if nx.saturating_mul(ny) > super::generate::MAX_SAMPLES {
        return Err(TerrainFileError::new(format!(
            "grid of {nx} x {ny} samples is larger than the limit"
        )));
    }
    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
        return Err(TerrainFileError::new(format!(
            "sample at column {}, row {} (from the top) is not a finite number",
            k % nx,
            k / nx
        )));
    }
    Ok(())
}

/// Convert top-to-bottom image rows to the grid's bottom-to-top rows.
pub(crate) fn flip_rows<T: Copy>(nx: usize, ny: usize, top_down: &[T]) -> Vec<T> {
    let mut out = Vec::with_capacity(nx * ny);
    for r in (0..ny).rev() {
        out.extend_from_slice(&top_down[r * nx..(r + 1) * nx]);
    }
    out
}

/// Write `bytes` to `path` atomically (temporary file in the same folder, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}
