//! Fuzzing with a fixed budget, run by CI: mutated shipped inputs go through every decoder a
//! user's file or a peer's bytes reach (the RON loaders of every file kind, the three terrain
//! decoders, the plan loader and the IPC codec). Any result is fine except a panic, a hang or
//! an allocation past the budget. The seed is fixed so CI is repeatable; for a longer local
//! run set `PROPTEST_CASES=100000` and `PRRT_FUZZ_SEED` to any number.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use prrt::ipc::{ByteOrder, Format, Frame, HEADER_LEN, Header, decode, decode_envelope};
use prrt::terrain::io::{read_asc, read_geotiff, read_png16};
use std::path::{Path, PathBuf};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn config(cases: u32) -> Config {
    let seed = std::env::var("PRRT_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20_261_215);
    Config {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(cases),
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..Config::default()
    }
}

/// One edit of a byte string: what fuzzers do to find what hand-written cases miss.
#[derive(Clone, Debug)]
enum Edit {
    Flip(usize, u8),
    Insert(usize, Vec<u8>),
    Delete(usize, usize),
    Duplicate(usize, usize),
    Truncate(usize),
}

/// Bytes a RON or ASCII file is made of, plus the values most likely to break a number.
fn token() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        prop::sample::select(vec![
            "(",
            ")",
            "[",
            "]",
            ",",
            ":",
            "\"",
            "-",
            ".",
            "e",
            "0",
            "9",
            "NaN",
            "inf",
            "1e300",
            "-1e300",
            "1e-300",
            "18446744073709551615",
            "99999999999",
            "Some(",
            "None",
            "//",
            "/*",
            "\n",
            " ",
            "\u{feff}",
            "é",
        ])
        .prop_map(|s| s.as_bytes().to_vec()),
        prop::collection::vec(any::<u8>(), 1..4),
    ]
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Flip(i, b)),
        (any::<usize>(), token()).prop_map(|(i, t)| Edit::Insert(i, t)),
        (any::<usize>(), 1usize..64).prop_map(|(i, n)| Edit::Delete(i, n)),
        (any::<usize>(), 1usize..64).prop_map(|(i, n)| Edit::Duplicate(i, n)),
        any::<usize>().prop_map(Edit::Truncate),
    ]
}

fn apply(base: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut b = base.to_vec();
    for e in edits {
        let at = |i: usize, b: &Vec<u8>| if b.is_empty() { 0 } else { i % (b.len() + 1) };
        match e {
            Edit::Flip(i, v) if !b.is_empty() => {
                let k = i % b.len();
                b[k] = *v;
            }
            Edit::Insert(i, t) => {
                let k = at(*i, &b);
                b.splice(k..k, t.iter().copied());
            }
            Edit::Delete(i, n) => {
                let k = at(*i, &b);
                b.drain(k..(k + n).min(b.len()));
            }
            Edit::Duplicate(i, n) => {
                let k = at(*i, &b);
                let piece: Vec<u8> = b[k..(k + n).min(b.len())].to_vec();
                b.splice(k..k, piece);
            }
            Edit::Truncate(i) => {
                let k = at(*i, &b);
                b.truncate(k);
            }
            _ => {}
        }
    }
    b
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    prop::collection::vec(edit(), 1..6)
}

/// A shipped RON file with its relative paths made absolute, so a copy loads from a temp dir.
fn shipped(rel: &str) -> Vec<u8> {
    let path = Path::new(ROOT).join(rel);
    let dir = path.parent().unwrap().display().to_string();
    std::fs::read_to_string(&path)
        .unwrap()
        .replace("File(\"", &format!("File(\"{dir}/"))
        .into_bytes()
}

fn scratch(bytes: &[u8], name: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join(name);
    std::fs::write(&p, bytes).unwrap();
    (dir, p)
}

#[test]
fn ron_loaders_never_panic() {
    let scenario = shipped("scenarios/default.ron");
    let vehicle = std::fs::read(Path::new(ROOT).join("scenarios/vehicles/6wrb.ron")).unwrap();
    let robot = std::fs::read(Path::new(ROOT).join("scenarios/robots/atrv_jr_ipc.ron")).unwrap();
    proptest!(config(1000), |(e in edits())| {
        let (_d, p) = scratch(&apply(&scenario, &e), "s.ron");
        let _ = prrt::scenario::load_scenario(&p);
        let (_d, p) = scratch(&apply(&vehicle, &e), "v.ron");
        let _ = prrt::scenario::load_vehicle(&p);
        let (_d, p) = scratch(&apply(&robot, &e), "r.ron");
        let _ = prrt::robot::RobotConfig::load(&p);
    });
}

#[test]
fn the_plan_loader_never_panics() {
    let dir = tempfile::tempdir().unwrap();
    let plan_path = dir.path().join("plan.ron");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_prrt"))
        .args(["plan", "scenarios/atrv_test1.ron", "--out"])
        .arg(&plan_path)
        .current_dir(ROOT)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let plan = std::fs::read(&plan_path).unwrap();
    proptest!(config(1000), |(e in edits())| {
        let (_d, p) = scratch(&apply(&plan, &e), "p.ron");
        let _ = prrt::planner::Plan::load(&p);
    });
}

#[test]
fn terrain_decoders_never_panic() {
    let asc = std::fs::read(Path::new(ROOT).join("assets/hills_13m.asc")).unwrap();
    let png = std::fs::read(Path::new(ROOT).join("assets/craters_13m.png")).unwrap();
    let tif = std::fs::read(Path::new(ROOT).join("assets/very_rough_13m.tif")).unwrap();
    proptest!(config(300), |(e in edits())| {
        if let Ok(text) = String::from_utf8(apply(&asc, &e)) {
            let _ = read_asc(&text);
        }
        let _ = read_png16(&apply(&png, &e), 0.1, (0.0, 1.0), (0.0, 0.0));
        let _ = read_geotiff(&apply(&tif, &e), None);
    });
}

/// Frames and formats recorded between the stock CMU IPC central and stock C modules.
fn recorded() -> (Vec<Vec<u8>>, Vec<String>) {
    let text =
        std::fs::read_to_string(Path::new(ROOT).join("tests/data/ipc-traces/c_modules_real_central.log")).unwrap();
    let frames: Vec<Vec<u8>> = prrt::ipc::trace::parse(&text)
        .unwrap()
        .into_iter()
        .filter_map(|e| match e.event {
            prrt::ipc::trace::Event::Frame(_, f) => Some(f.to_bytes()),
            _ => None,
        })
        .collect();
    let formats = [
        "{double,double,double,double,double,double,double,string}",
        "{int, [float:3], <string:1>, *double}",
        "string",
    ]
    .map(str::to_owned)
    .to_vec();
    (frames, formats)
}

#[test]
fn the_ipc_decoder_never_panics() {
    let (frames, formats) = recorded();
    assert!(frames.len() > 50, "the trace holds frames");
    proptest!(config(5000), |(k in any::<usize>(), e in edits(), raw in prop::collection::vec(any::<u8>(), 0..256))| {
        let bytes = apply(&frames[k % frames.len()], &e);
        let _ = Frame::read_from(&mut bytes.as_slice(), 1 << 16);
        if bytes.len() >= HEADER_LEN {
            let _ = Header::decode(bytes[..HEADER_LEN].try_into().unwrap(), 1 << 16);
        }
        let text = String::from_utf8_lossy(&apply(formats[k % formats.len()].as_bytes(), &e)).into_owned();
        if let Ok(f) = Format::parse(&text) {
            for order in [ByteOrder::Little, ByteOrder::Big] {
                let _ = decode(&f, &raw, order);
                let _ = Format::from_tree_bytes(&raw, order);
            }
        }
        let _ = decode_envelope(&raw, ByteOrder::Little);
    });
}
