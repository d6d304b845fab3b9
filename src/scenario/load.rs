//! Reading a scenario: parse, check every field, resolve the vehicle, build the terrain, then
//! check placement on the built map. All problems are collected before anything is returned.

use super::validate::{check_placement, validate_scenario};
use super::{Scenario, TerrainSource, VehicleSource};
use crate::diag::{Checker, Diagnostics, FieldMap, field_at, from_ron_error, locate_fields};
use crate::source;
use crate::terrain::{Terrain, generate, io};
use crate::vehicle::{VehicleSpec, complete_and_check};
use serde::de::DeserializeOwned;
use std::path::{Path, PathBuf};

/// A scenario ready to simulate and plan on.
#[derive(Clone, Debug)]
pub struct Loaded {
    pub path: PathBuf,
    pub scenario: Scenario,
    pub vehicle: VehicleSpec,
    /// The vehicle file, when the scenario names one.
    pub vehicle_path: Option<PathBuf>,
    pub terrain: Terrain,
    /// SHA-256 of the scenario file's text and its vehicle file's, hex: what a plan records
    /// to recognise the scenario it was made for.
    pub digest: String,
}

/// RON as prrt reads it: `Some(..)` may be left out around optional values.
pub fn ron_options() -> ron::Options {
    ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .with_recursion_limit(crate::budget::MAX_NESTING)
}

/// Read and deserialise one RON file, with its field map for later semantic errors.
pub fn parse_ron<T: DeserializeOwned>(path: &Path) -> Result<(T, String, FieldMap), Diagnostics> {
    let src = source::read_text(path).map_err(|e| match e.pos {
        Some(pos) => {
            // Name the field the bad byte sits in: the lossy text keeps every position.
            let lossy = std::fs::read(path).map(|b| String::from_utf8_lossy(&b).into_owned());
            let field = lossy.ok().and_then(|t| field_at(&locate_fields(&t), pos));
            Diagnostics::single(path, Some(pos), field.as_deref(), e.message)
        }
        None => Diagnostics::single(path, None, None, format!("cannot read file: {}", e.message)),
    })?;
    let value = ron_options()
        .from_str::<T>(&src)
        .map_err(|e| from_ron_error(path, &src, &e))?;
    let fields = locate_fields(&src);
    Ok((value, src, fields))
}

/// Load and check a vehicle file.
pub fn load_vehicle(path: &Path) -> Result<VehicleSpec, Diagnostics> {
    let (mut spec, _, fields) = parse_ron::<VehicleSpec>(path)?;
    let mut c = Checker::new(path, &fields);
    complete_and_check(&mut spec, &fields, "", &mut c);
    c.finish().into_result(spec)
}

/// Load a scenario file (or `source::default_scenario()`), reporting every problem at once.
pub fn load_scenario(path: &Path) -> Result<Loaded, Diagnostics> {
    let (scenario, text, fields) = parse_ron::<Scenario>(path)?;
    let mut c = Checker::new(path, &fields);
    validate_scenario(&scenario, &mut c);
    let mut diags = c.finish();

    let (vehicle, vehicle_path) = match &scenario.vehicle {
        VehicleSource::File(rel) => {
            let vpath = source::resolve(path, rel);
            match load_vehicle(&vpath) {
                Ok(v) => (Some(v), Some(vpath)),
                Err(d) => {
                    if let Some(why) = d.0.iter().find_map(|x| x.message.strip_prefix("cannot read file: ")) {
                        let mut c = Checker::new(path, &fields);
                        c.error(
                            "vehicle",
                            format!("cannot read vehicle file {}: {why}", vpath.display()),
                        );
                        diags.extend(c.finish());
                    } else {
                        diags.extend(d);
                    }
                    (None, Some(vpath))
                }
            }
        }
        VehicleSource::Inline(spec) => {
            let mut c = Checker::nested(path, &fields, "vehicle");
            let mut spec = (**spec).clone();
            complete_and_check(&mut spec, &fields, "vehicle.", &mut c);
            let d = c.finish();
            let ok = d.is_empty();
            diags.extend(d);
            (ok.then_some(spec), None)
        }
    };

    // Only build a terrain whose description passed its checks.
    let terrain_ok = !diags
        .0
        .iter()
        .any(|d| d.file == path && d.field.as_deref().is_some_and(|f| f.starts_with("terrain")));
    let terrain = if terrain_ok {
        match build_terrain(path, &scenario, &fields) {
            Ok(t) => Some(t),
            Err(d) => {
                diags.extend(d);
                None
            }
        }
    } else {
        None
    };

    if let (Some(t), Some(v)) = (&terrain, &vehicle) {
        let mut c = Checker::new(path, &fields);
        check_placement(&scenario, v, t, &mut c);
        diags.extend(c.finish());
    }

    if !diags.is_empty() {
        return Err(diags);
    }
    let vehicle_text = vehicle_path.as_deref().and_then(|p| source::read_text(p).ok());
    // A heightmap file is part of the scenario too: a plan made on another map is another plan.
    let terrain_bytes = match &scenario.terrain {
        TerrainSource::File { path: rel, .. } => source::read_bytes(&source::resolve(path, rel)).unwrap_or_default(),
        _ => Vec::new(),
    };
    Ok(Loaded {
        digest: {
            let mut parts = vec![text.as_bytes(), vehicle_text.as_deref().unwrap_or("").as_bytes()];
            if !terrain_bytes.is_empty() {
                parts.push(&terrain_bytes);
            }
            digest(&parts)
        },
        path: path.to_path_buf(),
        scenario,
        vehicle: vehicle.expect("no diagnostics means the vehicle loaded"),
        vehicle_path,
        terrain: terrain.expect("no diagnostics means the terrain built"),
    })
}

/// Hex SHA-256 of the parts, each length-prefixed (so the split between them counts).
pub fn digest(parts: &[&[u8]]) -> String {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    for p in parts {
        h.update((p.len() as u64).to_le_bytes());
        h.update(p);
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

fn build_terrain(path: &Path, sc: &Scenario, fields: &FieldMap) -> Result<Terrain, Diagnostics> {
    let map = match &sc.terrain {
        TerrainSource::Generated { .. } => {
            generate::generate(&sc.terrain.generated().expect("generated variant"), sc.seed)
        }
        file @ TerrainSource::File { .. } => read_terrain_file(path, file).map_err(|msg| {
            let mut c = Checker::new(path, fields);
            c.error("terrain.path", msg);
            c.finish()
        })?,
    };
    let mut terrain = Terrain::new(map);
    generate::stamp_rocks(&mut terrain.map, &sc.obstacles.rocks);
    terrain.friction.patches = sc.friction.patches.clone();
    Ok(terrain)
}

/// Read the heightmap a scenario names; the error text names the terrain file and, for ASC,
/// the line:column inside it.
pub(crate) fn read_terrain_file(scenario: &Path, src: &TerrainSource) -> Result<crate::terrain::Heightmap, String> {
    let TerrainSource::File {
        path,
        resolution,
        origin,
        height_range,
    } = src
    else {
        return Err("not a terrain file".into());
    };
    let tpath = source::resolve(scenario, path);
    let shown = tpath.display();
    let format = io::Format::from_path(&tpath)
        .ok_or_else(|| format!("{shown}: unknown heightmap format (expected .asc, .png, .tif or .tiff)"))?;
    let bytes = source::read_bytes(&tpath).map_err(|e| format!("cannot read terrain file {shown}: {e}"))?;
    let origin = origin.unwrap_or((0.0, 0.0));
    let result = match format {
        io::Format::Asc => match source::decode_text(bytes) {
            Ok(text) => io::read_asc(&text),
            Err(e) => Err(io::TerrainFileError {
                pos: e.pos,
                message: e.message,
            }),
        },
        io::Format::Png => {
            let (Some(res), Some(range)) = (*resolution, *height_range) else {
                return Err(format!(
                    "{shown}: a PNG heightmap needs `resolution` and `height_range`"
                ));
            };
            io::read_png16(&bytes, res, range, origin)
        }
        io::Format::GeoTiff => io::read_geotiff(&bytes, resolution.map(|r| (r, origin))),
    };
    result.map_err(|e| match e.pos {
        Some(p) => format!("terrain file {shown}:{p}: {}", e.message),
        None => format!("terrain file {shown}: {}", e.message),
    })
}
