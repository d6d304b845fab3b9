//! 16-bit grayscale PNG heightmaps. A PNG holds no georeference, so metres per pixel, the height
//! range that black..white maps to, and the origin come from the scenario RON.

use super::{TerrainFileError, check_grid, flip_rows};
use crate::terrain::Heightmap;

/// Decode `bytes`; pixel value p maps to `height_range.0 + p / max * (height_range.1 - .0)`.
/// 8-bit grayscale is accepted too (coarser, but common).
pub fn read_png16(
    bytes: &[u8],
    resolution: f64,
    height_range: (f64, f64),
    origin: (f64, f64),
) -> Result<Heightmap, TerrainFileError> {
    let dec = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = dec
        .read_info()
        .map_err(|e| TerrainFileError::new(format!("not a readable PNG: {e}")))?;
    // The header alone says how large the image claims to be: refuse before allocating for it.
    let (w, h) = (reader.info().width as usize, reader.info().height as usize);
    if w.saturating_mul(h) > crate::terrain::generate::MAX_SAMPLES {
        return Err(TerrainFileError::new(format!(
            "PNG header claims {w} x {h} pixels, more than the limit of {} samples (docs/BUDGETS.md)",
            crate::terrain::generate::MAX_SAMPLES
        )));
    }
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| TerrainFileError::new("PNG is too large"))?;
    let mut buf = vec![0u8; size];
    let info = reader
        .next_frame(&mut buf)
        .map_err(|e| TerrainFileError::new(format!("PNG data is damaged or truncated: {e}")))?;
    if info.color_type != png::ColorType::Grayscale {
        return Err(TerrainFileError::new(format!(
            "expected a grayscale PNG, got {:?}",
            info.color_type
        )));
    }
    let (nx, ny) = (info.width as usize, info.height as usize);
    let (lo, hi) = height_range;
    let height = |t: f64| (lo + t * (hi - lo)) as f32;
    let values: Vec<f32> = match info.bit_depth {
        png::BitDepth::Sixteen => buf[..nx * ny * 2]
            .chunks_exact(2)
            .map(|c| height(u16::from_be_bytes([c[0], c[1]]) as f64 / 65535.0))
            .collect(),
        png::BitDepth::Eight => buf[..nx * ny].iter().map(|&b| height(b as f64 / 255.0)).collect(),
        other => {
            return Err(TerrainFileError::new(format!(
                "expected 16-bit (or 8-bit) samples, got {other:?}"
            )));
        }
    };
    drop(buf);
    check_grid(nx, ny, &values)?;
    Ok(Heightmap::new(nx, ny, origin, resolution, flip_rows(nx, ny, &values)))
}

/// Encode a heightmap as 16-bit grayscale; returns the bytes and the height range it maps to
/// (which the RON must repeat to read it back).
pub fn write_png16(map: &Heightmap) -> Result<(Vec<u8>, (f64, f64)), TerrainFileError> {
    let (lo, hi) = map.height_range();
    let span = if hi > lo { hi - lo } else { 1.0 };
    let mut data = Vec::with_capacity(map.nx * map.ny * 2);
    for j in (0..map.ny).rev() {
        for i in 0..map.nx {
            let t = ((map.at(i, j) - lo) / span * 65535.0).round().clamp(0.0, 65535.0) as u16;
            data.extend_from_slice(&t.to_be_bytes());
        }
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, map.nx as u32, map.ny as u32);
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Sixteen);
        let mut w = enc.write_header().map_err(|e| TerrainFileError::new(e.to_string()))?;
        w.write_image_data(&data)
            .map_err(|e| TerrainFileError::new(e.to_string()))?;
    }
    Ok((out, (lo, lo + span)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_within_quantisation() {
        let mut m = Heightmap::flat(5, 4, (1.0, 2.0), 0.25);
        for j in 0..4 {
            for i in 0..5 {
                m.set(i, j, (i as f64) * 0.1 - (j as f64) * 0.05);
            }
        }
        let (bytes, range) = write_png16(&m).unwrap();
        let back = read_png16(&bytes, 0.25, range, (1.0, 2.0)).unwrap();
        assert_eq!((back.nx, back.ny), (5, 4));
        for (a, b) in m.heights.iter().zip(&back.heights) {
            assert!((a - b).abs() < 1e-4, "{a} vs {b}");
        }
        assert!(read_png16(&bytes[..bytes.len() / 2], 0.25, range, (0.0, 0.0)).is_err());
    }

    #[test]
    fn a_header_claiming_a_huge_image_is_refused_before_allocation() {
        let mut bytes = write_png16(&Heightmap::flat(2, 2, (0.0, 0.0), 1.0)).unwrap().0;
        // IHDR data starts at byte 16: width, height (big-endian), then the chunk's CRC at 29.
        bytes[16..20].copy_from_slice(&200_000u32.to_be_bytes());
        bytes[20..24].copy_from_slice(&200_000u32.to_be_bytes());
        let crc = crc32fast::hash(&bytes[12..29]);
        bytes[29..33].copy_from_slice(&crc.to_be_bytes());
        let e = read_png16(&bytes, 1.0, (0.0, 1.0), (0.0, 0.0)).unwrap_err();
        assert!(e.message.contains("200000 x 200000"), "{}", e.message);
    }
}
