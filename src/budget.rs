//! The resource budget every command works within (docs/BUDGETS.md). Each limit is checked
//! before the work or the allocation it bounds, so no input file or flag can make prrt run out
//! of memory, hang, or spend more than linear time on the size of its input.
//!
//! Limits that belong to one concept live with it and are listed here for the docs:
//! `terrain::generate::MAX_SAMPLES` (heightmap samples),
//! `planner::MAX_SPEED` and the plan-file limits, `exec::MAX_RATE_HZ`,
//! `experiments::MAX_TRIALS`, `cli::MAX_THREADS`, `ipc::frame::DEFAULT_MAX_FRAME` and
//! `ipc::format::MAX_DEPTH`.

/// Largest text input (scenario, vehicle, plan, config, ESRI ASCII terrain) read into memory.
/// The largest heightmap (`MAX_SAMPLES` heights) written as ASCII at about 8 bytes a height.
pub const MAX_TEXT_BYTES: u64 = 512 << 20;

/// Largest binary terrain file (PNG, GeoTIFF) read into memory.
pub const MAX_BINARY_BYTES: u64 = 512 << 20;

/// Deepest bracket nesting in a RON file. Our deepest file kind nests 6 levels; the RON parser
/// is given this limit so a file of unclosed brackets is refused at the first level past it.
pub const MAX_NESTING: usize = 64;

/// Problems printed for one input; the rest are counted, not listed.
pub const MAX_REPORTED: usize = 100;

/// Most particles per Monte Carlo batch (scenario field, `--particles`, experiment configs).
pub const MAX_PARTICLES: usize = 1_000_000;
