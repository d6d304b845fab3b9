//! Faults outside the input files: an output folder of another campaign, slices of different
//! campaigns, a missing output folder, a full disk. Each is refused or reported non-zero with
//! the path, and leaves no partial or temporary file behind.

use std::path::{Path, PathBuf};

mod common;
use common::{prrt, prrt_in};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn trial_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> =
        std::fs::read_dir(dir.join("trials")).map_or(vec![], |it| it.map(|e| e.unwrap().path()).collect());
    v.sort();
    v
}

/// Every file under `dir` whose name marks it unfinished (`.tmp`, `.partial`, probes).
fn leftovers(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            if p.is_dir() {
                stack.push(p);
            } else if name.contains(".tmp") || name.ends_with(".partial") || name.starts_with(".prrt-probe") {
                out.push(p);
            }
        }
    }
    out
}

/// `experiment NAME --config CONFIG --out OUT --shard SHARD`.
fn slice<'a>(name: &'a str, config: &'a str, out: &'a Path, shard: &'a str) -> [&'a str; 8] {
    [
        "experiment",
        name,
        "--config",
        config,
        "--out",
        s(out),
        "--shard",
        shard,
    ]
}

#[test]
fn a_campaign_refuses_to_resume_or_merge_another_campaigns_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let (a, b, c) = (tmp.path().join("a"), tmp.path().join("b"), tmp.path().join("c"));
    let cfg = "tests/data/fig2_small.ron";
    let (code, _, err) = prrt(&slice("fig2", cfg, &a, "0/2"));
    assert_eq!(code, 0, "{err}");
    let before = trial_files(&a);
    assert!(!before.is_empty());

    // The same config from another working directory resumes (nothing left to run).
    let (code, _, err) = prrt_in(tmp.path(), &slice("fig2", s(&root.join(cfg)), &a, "0/2"));
    assert_eq!(code, 0, "{err}");

    // Another seed: refused, naming the difference, the folder untouched.
    let other = tmp.path().join("fig2_seed8.ron");
    let text = std::fs::read_to_string(root.join(cfg)).unwrap();
    let text = text
        .replace("seed: 7", "seed: 8")
        .replace("../../scenarios", s(&root.join("scenarios")));
    std::fs::write(&other, text).unwrap();
    let (code, _, err) = prrt(&slice("fig2", s(&other), &a, "0/2"));
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("another campaign") && err.contains("config differs"),
        "{err}"
    );
    assert_eq!(trial_files(&a), before);

    // A slice of the other seed, and a calibration folder, do not merge into it.
    let (code, _, err) = prrt(&slice("fig2", s(&other), &b, "1/2"));
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = prrt(&["experiment", "merge", s(&a), s(&b)]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("another campaign") && err.contains("config differs"),
        "{err}"
    );
    let cal = "tests/data/calibration_small.ron";
    let (code, _, err) = prrt(&slice("calibration", cal, &c, "1/2"));
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = prrt(&["experiment", "merge", s(&a), s(&c)]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("experiment `calibration`, not `fig2`"), "{err}");
    assert_eq!(trial_files(&a), before, "a refused merge copies nothing");

    // A folder with trials and no campaign.ron is not guessed at.
    std::fs::remove_file(a.join("campaign.ron")).unwrap();
    let (code, _, err) = prrt(&slice("fig2", cfg, &a, "0/2"));
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no campaign.ron"), "{err}");
}

#[test]
fn an_output_path_in_a_missing_folder_is_refused_before_the_work() {
    let missing = "/nonexistent/prrt-folder/out";
    for args in [
        vec!["plan", "--out", missing],
        vec!["simulate", "--action", "0.5,0,1", "--csv", missing],
        vec![
            "terrain",
            "generate",
            "--preset",
            "flat",
            "--out",
            "/nonexistent/prrt-folder/t.asc",
        ],
    ] {
        let (code, out, err) = prrt(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains("/nonexistent/prrt-folder"), "{args:?}: {err}");
        assert!(
            !out.contains("solved") && !out.contains("body"),
            "{args:?} did the work first:\n{out}"
        );
    }
}

/// A 256 KiB tmpfs, when this machine lets the test mount one (CI runs as root).
struct SmallDisk(tempfile::TempDir);

impl SmallDisk {
    fn mount() -> Option<SmallDisk> {
        let dir = tempfile::tempdir().ok()?;
        let ok = std::process::Command::new("mount")
            .args(["-t", "tmpfs", "-o", "size=256k", "tmpfs", s(dir.path())])
            .status()
            .is_ok_and(|st| st.success());
        ok.then_some(SmallDisk(dir))
    }
    fn path(&self) -> &Path {
        self.0.path()
    }
    /// Fill the disk but for `spare` bytes.
    fn fill(&self, spare: usize) {
        let _ = std::fs::remove_file(self.path().join("filler"));
        let mut f = std::fs::File::create(self.path().join("filler")).unwrap();
        let chunk = vec![0u8; 4096];
        while std::io::Write::write_all(&mut f, &chunk).is_ok() {}
        drop(f);
        let len = std::fs::metadata(self.path().join("filler")).unwrap().len();
        std::fs::OpenOptions::new()
            .write(true)
            .open(self.path().join("filler"))
            .unwrap()
            .set_len(len.saturating_sub(spare as u64))
            .unwrap();
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount").arg(self.path()).status();
    }
}

#[test]
fn a_full_disk_fails_the_command_with_the_path_and_leaves_nothing_behind() {
    let Some(disk) = SmallDisk::mount() else {
        eprintln!("cannot mount a tmpfs here (not root?): the full-disk test did not run");
        return;
    };
    let d = disk.path();
    // A recording far larger than what is left: exit 1, the path named, no file at all.
    disk.fill(16 * 1024);
    let rrd = d.join("plan.rrd");
    let (code, out, err) = prrt(&["plan", "scenarios/atrv_test1.ron", "--rerun", s(&rrd)]);
    if cfg!(feature = "rerun") {
        assert_eq!(code, 1, "{out}\n{err}");
        assert!(err.contains(s(&rrd)) && err.contains("No space left"), "{err}");
        assert!(!rrd.exists(), "a truncated recording was left");
    }
    // A plan file on a full disk.
    disk.fill(0);
    let plan = d.join("plan.ron");
    let (code, _, err) = prrt(&["plan", "scenarios/atrv_test1.ron", "--out", s(&plan)]);
    assert_ne!(code, 0, "{err}");
    assert!(err.contains(s(&plan)), "{err}");
    assert!(!plan.exists());
    // A campaign whose trial files do not fit: non-zero, the folder named.
    disk.fill(2 * 1024);
    let out_dir = d.join("campaign");
    let (code, _, err) = prrt(&[
        "experiment",
        "fig2",
        "--config",
        "tests/data/fig2_small.ron",
        "--out",
        s(&out_dir),
    ]);
    assert_ne!(code, 0, "{err}");
    assert!(err.contains(s(d)), "{err}");
    // Trial recordings that do not fit: the trials stand, the command fails naming a trial.
    if cfg!(feature = "rerun") {
        let elsewhere = tempfile::tempdir().unwrap();
        disk.fill(8 * 1024);
        let rrd_dir = d.join("rrd");
        let (code, _, err) = prrt(&[
            "experiment",
            "fig2",
            "--config",
            "tests/data/fig2_small.ron",
            "--out",
            s(elsewhere.path()),
            "--rerun-trials",
            s(&rrd_dir),
        ]);
        assert_ne!(code, 0, "{err}");
        assert!(err.contains("recording") && err.contains("trial"), "{err}");
        assert_eq!(trial_files(elsewhere.path()).len(), 4, "the trials were kept");
    }
    assert_eq!(leftovers(d), Vec::<PathBuf>::new(), "unfinished files left behind");
}
