//! Float32 GeoTIFF heightmaps. Georeference comes from ModelPixelScale (33550) and
//! ModelTiepoint (33922) when present (PixelIsArea: the tie point is the north-west pixel
//! corner); otherwise the scenario must give resolution and origin.

use super::{TerrainFileError, check_grid, flip_rows};
use crate::terrain::Heightmap;
use tiff::decoder::{Decoder, DecodingResult};
use tiff::encoder::{TiffEncoder, colortype};
use tiff::tags::Tag;

/// Georeference read from the file: (resolution, origin of sample (0, 0) = south-west centre).
pub type GeoRef = (f64, (f64, f64));

/// Decode a single-band float32 TIFF. `fallback` is used when the file has no georeference.
pub fn read_geotiff(bytes: &[u8], fallback: Option<GeoRef>) -> Result<Heightmap, TerrainFileError> {
    let bad = |e: tiff::TiffError| TerrainFileError::new(format!("not a readable TIFF: {e}"));
    let mut dec = Decoder::new(std::io::Cursor::new(bytes)).map_err(bad)?;
    let (w, h) = dec.dimensions().map_err(bad)?;
    let (nx, ny) = (w as usize, h as usize);
    if nx.saturating_mul(ny) > crate::terrain::generate::MAX_SAMPLES {
        return Err(TerrainFileError::new(format!(
            "grid of {nx} x {ny} samples is larger than the limit"
        )));
    }
    let scale = dec
        .find_tag(Tag::ModelPixelScaleTag)
        .ok()
        .flatten()
        .and_then(|v| v.into_f64_vec().ok());
    let tie = dec
        .find_tag(Tag::ModelTiepointTag)
        .ok()
        .flatten()
        .and_then(|v| v.into_f64_vec().ok());
    let values = match dec
        .read_image()
        .map_err(|e| TerrainFileError::new(format!("TIFF data is damaged or truncated: {e}")))?
    {
        DecodingResult::F32(v) => v,
        DecodingResult::F64(v) => v.into_iter().map(|x| x as f32).collect(),
        _ => {
            return Err(TerrainFileError::new(
                "expected float32 samples (a single-band elevation GeoTIFF)",
            ));
        }
    };
    if values.len() != nx * ny {
        return Err(TerrainFileError::new(format!(
            "expected {} single-band samples, got {}",
            nx * ny,
            values.len()
        )));
    }
    check_grid(nx, ny, &values)?;
    let georef = match (scale, tie) {
        (Some(s), Some(t)) if s.len() >= 2 && t.len() >= 6 => {
            if (s[0] - s[1]).abs() > 1e-9 * s[0].abs().max(1.0) {
                return Err(TerrainFileError::new(format!(
                    "pixels must be square, got {} x {} m",
                    s[0], s[1]
                )));
            }
            let res = s[0];
            // Tie point (i, j) -> (X, Y): pixel corner at the north-west.
            let x_corner = t[3] - t[0] * res;
            let y_corner = t[4] + t[1] * res;
            (res, (x_corner + res / 2.0, y_corner - (ny as f64 - 0.5) * res))
        }
        _ => fallback.ok_or_else(|| {
            TerrainFileError::new(
                "the TIFF has no ModelPixelScale/ModelTiepoint tags; give `resolution` and `origin` in the scenario",
            )
        })?,
    };
    if !(georef.0.is_finite() && georef.0 > 0.0) {
        return Err(TerrainFileError::new(format!(
            "pixel size must be > 0, got {}",
            georef.0
        )));
    }
    Ok(Heightmap::new(nx, ny, georef.1, georef.0, flip_rows(nx, ny, &values)))
}

/// Encode a heightmap as float32 GeoTIFF with pixel scale and tie point tags.
pub fn write_geotiff(map: &Heightmap) -> Result<Vec<u8>, TerrainFileError> {
    let err = |e: tiff::TiffError| TerrainFileError::new(e.to_string());
    let mut out = std::io::Cursor::new(Vec::new());
    let top_down = flip_rows(map.nx, map.ny, &map.heights);
    {
        let mut enc = TiffEncoder::new(&mut out).map_err(err)?;
        let mut img = enc
            .new_image::<colortype::Gray32Float>(map.nx as u32, map.ny as u32)
            .map_err(err)?;
        let res = map.resolution;
        let x_corner = map.origin.0 - res / 2.0;
        let y_corner = map.origin.1 + (map.ny as f64 - 0.5) * res;
        img.encoder()
            .write_tag(Tag::ModelPixelScaleTag, &[res, res, 0.0][..])
            .map_err(err)?;
        img.encoder()
            .write_tag(Tag::ModelTiepointTag, &[0.0, 0.0, 0.0, x_corner, y_corner, 0.0][..])
            .map_err(err)?;
        img.write_data(&top_down).map_err(err)?;
    }
    Ok(out.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_with_georeference() {
        let mut m = Heightmap::flat(6, 3, (-2.5, 4.0), 0.2);
        for (k, h) in m.heights.iter_mut().enumerate() {
            *h = k as f32 * 0.01;
        }
        let bytes = write_geotiff(&m).unwrap();
        let back = read_geotiff(&bytes, None).unwrap();
        assert_eq!(back.nx, 6);
        assert!((back.resolution - 0.2).abs() < 1e-12);
        assert!(
            (back.origin.0 + 2.5).abs() < 1e-9 && (back.origin.1 - 4.0).abs() < 1e-9,
            "{:?}",
            back.origin
        );
        assert_eq!(back.heights, m.heights);
        assert!(read_geotiff(&bytes[..bytes.len() - 20], None).is_err());
    }
}
