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
            "sample at column {}, row {} (1-based, row 1 at the top) is not a finite number",
            k % nx + 1,
            k / nx + 1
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
