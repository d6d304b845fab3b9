//! `prrt terrain generate`: write synthetic terrains as `.asc`, `.png` or `.tif`.

use crate::diag::{Checker, Diagnostics, FieldMap};
use crate::scenario::{TerrainSource, parse_ron};
use crate::source::write_atomic;
use crate::terrain::generate::{GeneratedTerrain, Layer};
use crate::terrain::io::{self, Format};
use clap::{Subcommand, ValueEnum};
use std::path::{Path, PathBuf};

#[derive(Subcommand, Debug)]
pub enum TerrainCommand {
    /// Generate a terrain and write it; the format follows the extension of --out.
    Generate {
        /// Preset generator (ignored with --spec).
        #[arg(long, value_enum, default_value = "very-rough")]
        preset: Preset,
        /// A RON file holding a `Generated(size: .., resolution: .., layers: [..])` terrain, used
        /// instead of a preset.
        #[arg(long, value_name = "FILE")]
        spec: Option<PathBuf>,
        /// Extent WIDTHxDEPTH in metres.
        #[arg(long, default_value = "20x20", allow_hyphen_values = true)]
        size: String,
        /// Sample spacing, m.
        #[arg(long, default_value_t = 0.05)]
        resolution: f64,
        /// South-west corner X,Y in metres.
        #[arg(long, default_value = "0,0", allow_hyphen_values = true)]
        origin: String,
        /// Seed of the generator's random layers (the same seed gives the same terrain).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Slope of the incline preset, degrees.
        #[arg(long, default_value_t = 10.0, allow_hyphen_values = true)]
        angle: f64,
        /// Output file: .asc, .png (16-bit) or .tif (float32 GeoTIFF).
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Preset {
    /// Level ground.
    Flat,
    /// A plane rising along +x at --angle degrees.
    Incline,
    /// Fractal hills, 0.5 m amplitude, 5 m wavelength, 4 octaves.
    Hills,
    /// Impact craters, 0.4-2 m radius, 1.5 per 100 m^2.
    Craters,
    /// A rock field covering 10 % of the ground, rocks 0.1-0.6 m across.
    Rocks,
    /// Very rough ground: rolling hills, fine roughness, craters and a dense rock field.
    VeryRough,
}

impl Preset {
    fn layers(self, angle: f64) -> Vec<Layer> {
        match self {
            Preset::Flat => vec![],
            Preset::Incline => vec![Layer::Incline {
                angle_deg: angle,
                direction_deg: 0.0,
            }],
            Preset::Hills => vec![Layer::Hills {
                amplitude: 0.5,
                wavelength: 5.0,
                octaves: 4,
                persistence: 0.5,
            }],
            Preset::Craters => vec![Layer::Craters {
                density: 1.5,
                min_radius: 0.4,
                max_radius: 2.0,
                depth_ratio: 0.2,
                rim_ratio: 0.04,
            }],
            Preset::Rocks => vec![Layer::RockField {
                coverage: 0.1,
                min_diameter: 0.1,
                max_diameter: 0.6,
                height_ratio: 0.5,
            }],
            Preset::VeryRough => vec![Layer::VeryRough],
        }
    }
}

pub fn run(cmd: TerrainCommand) -> super::CliResult {
    let TerrainCommand::Generate {
        preset,
        spec,
        size,
        resolution,
        origin,
        seed,
        angle,
        out,
    } = cmd;
    let arg = |field: &str, msg: String| Diagnostics::single(Path::new("<command line>"), None, Some(field), msg);
    super::writable("--out", Some(&out))?;
    let spec = match spec {
        Some(p) => match parse_ron::<TerrainSource>(&p) {
            Ok((src, _, fields)) => {
                let Some(g) = src.generated() else {
                    return Err(arg(
                        "--spec",
                        format!("{}: expected Generated(...), not a terrain file", p.display()),
                    )
                    .into());
                };
                if let Err(d) = check_spec(&p, &g, &fields) {
                    return Err(d.into());
                }
                g
            }
            Err(d) => return Err(d.into()),
        },
        None => {
            let Some(size) = parse_pair(&size, 'x') else {
                return Err(arg("--size", format!("expected WIDTHxDEPTH in metres, got `{size}`")).into());
            };
            let Some(origin) = parse_pair(&origin, ',') else {
                return Err(arg("--origin", format!("expected X,Y in metres, got `{origin}`")).into());
            };
            let g = GeneratedTerrain {
                size,
                resolution,
                origin,
                seed: Some(seed),
                layers: preset.layers(angle),
            };
            if let Err(d) = check_spec(Path::new("<command line>"), &g, &FieldMap::default()) {
                return Err(as_flags(d).into());
            }
            g
        }
    };
    let Some(format) = Format::from_path(&out) else {
        return Err(arg(
            "--out",
            format!("{}: extension must be .asc, .png, .tif or .tiff", out.display()),
        )
        .into());
    };
    let progress = crate::progress::Progress::new(&format!("terrain {}", out.display()), "% of the layers", 100);
    let map =
        crate::terrain::generate::generate_observed(&spec, seed, |k, n| progress.set((100 * k / n.max(1)) as u64));
    progress.finish();
    let bytes = match format {
        Format::Asc => Ok(io::write_asc(&map).into_bytes()),
        Format::Png => io::write_png16(&map).map(|(b, range)| {
            println!(
                "PNG carries no scale: read it with File(path: \"{}\", resolution: {}, height_range: ({}, {}), origin: ({}, {}))",
                out.display(), map.resolution, range.0, range.1, map.origin.0, map.origin.1
            );
            b
        }),
        Format::GeoTiff => io::write_geotiff(&map),
    };
    let bytes = match bytes {
        Ok(b) => b,
        Err(e) => {
            return Err(super::CliError::unsuccessful(format!(
                "error: encoding {}: {e}",
                out.display()
            )));
        }
    };
    if let Err(e) = write_atomic(&out, &bytes) {
        return Err(arg("--out", format!("cannot write {}: {e}", out.display())).into());
    }
    let (lo, hi) = map.height_range();
    println!(
        "wrote {} ({} x {} samples at {} m, height {lo:.3}..{hi:.3} m)",
        out.display(),
        map.nx,
        map.ny,
        map.resolution
    );
    Ok(())
}

fn check_spec(path: &Path, g: &GeneratedTerrain, fields: &FieldMap) -> Result<(), Diagnostics> {
    // Reuse the scenario's terrain checks: they report under `terrain.*`.
    let mut c = Checker::new(path, fields);
    crate::scenario::validate_generated_terrain(g, &mut c);
    c.finish().into_result(())
}

/// The spec checks name `terrain.*` fields; on the command line the user wrote flags.
fn as_flags(mut d: Diagnostics) -> Diagnostics {
    for x in &mut d.0 {
        let flag = match x.field.as_deref() {
            Some("terrain.resolution") if x.message.contains("samples") => "--size, --resolution",
            Some("terrain.size") => "--size",
            Some("terrain.resolution") => "--resolution",
            Some("terrain.origin") => "--origin",
            Some(f) if f.ends_with("angle_deg") => "--angle",
            _ => continue,
        };
        x.field = Some(flag.to_owned());
    }
    d
}

fn parse_pair(s: &str, sep: char) -> Option<(f64, f64)> {
    let (a, b) = s.split_once(sep)?;
    let (a, b) = (a.trim().parse::<f64>().ok()?, b.trim().parse::<f64>().ok()?);
    (a.is_finite() && b.is_finite()).then_some((a, b))
}
