//! Rerun recordings of planning, simulation and execution (docs/RERUN.md lists the entity
//! paths). A [`Recorder`] saves an `.rrd` file (written to a temporary name and renamed when
//! complete, so no half-written recording is left behind) or streams to a live viewer.
//!
//! Recording is opt-in: without `--rerun` no recorder exists and no logging system is even
//! added to a schedule. Built without the `rerun` cargo feature, asking for one is an error.

#[cfg(feature = "rerun")]
mod colour;
#[cfg(feature = "rerun")]
mod scene;
#[cfg(feature = "rerun")]
pub mod tree;

#[cfg(feature = "rerun")]
pub use scene::{Pose3, log_execution, log_execution_path, log_plan, log_terrain, log_trajectories, observe_execution};
#[cfg(feature = "rerun")]
pub use tree::attach as observe_planner;

/// Without the feature no [`Recorder`] can exist, so these are never reached; they keep the
/// callers free of `cfg`.
#[cfg(not(feature = "rerun"))]
mod off {
    use super::Recorder;
    use crate::{
        planner::{Plan, Planner},
        terrain::Terrain,
        vehicle::VehicleSpec,
    };
    pub type Pose3 = (f64, [f64; 3], [f64; 4]);
    pub fn observe_planner(_: &mut Planner, _: &Recorder, _: &Terrain) {}
    pub fn observe_execution<P: crate::plant::Plant + 'static>(
        _: &mut crate::exec::Session<P>,
        _: &Recorder,
        _: usize,
        _: &VehicleSpec,
    ) -> Result<(), String> {
        Ok(())
    }
    pub fn log_execution_path(_: &Recorder, _: usize, _: &[Pose3], _: &VehicleSpec, _: &str) -> Result<(), String> {
        Ok(())
    }
    pub fn log_terrain(_: &Recorder, _: &Terrain) -> Result<(), String> {
        Ok(())
    }
    pub fn log_plan(_: &Recorder, _: &Plan, _: &Terrain) -> Result<(), String> {
        Ok(())
    }
    pub fn log_trajectories(_: &Recorder, _: &[(Vec<Pose3>, f64)], _: &VehicleSpec) -> Result<(), String> {
        Ok(())
    }
    pub fn log_execution(_: &Recorder, _: usize, _: &[Pose3], _: &VehicleSpec, _: &str) -> Result<(), String> {
        Ok(())
    }
}
#[cfg(not(feature = "rerun"))]
pub use off::*;

use std::path::PathBuf;

/// Where a recording goes.
#[derive(Clone, Debug, PartialEq)]
pub enum Sink {
    /// Save to an `.rrd` file.
    Save(PathBuf),
    /// Stream to a viewer at this URL (`None` = the local default).
    Connect(Option<String>),
}

/// The default viewer address (`rerun` listens there).
pub const DEFAULT_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

/// An open recording.
pub struct Recorder {
    #[cfg(feature = "rerun")]
    pub(crate) rec: rerun::RecordingStream,
    /// (the recording held in memory, the file it goes to), when saving. The file is written
    /// by us, atomically, at `finish`: rerun's own file sink logs a failed write (a full disk)
    /// and leaves a truncated `.rrd`, or blocks on its flush; ours reports it.
    #[cfg(feature = "rerun")]
    save: Option<(rerun::sink::MemorySinkStorage, PathBuf)>,
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut d = f.debug_struct("Recorder");
        #[cfg(feature = "rerun")]
        d.field("save", &self.save.as_ref().map(|(_, p)| p));
        d.finish()
    }
}

impl Recorder {
    /// Open a recording named `name`. A viewer that is not running is a warning (returns
    /// `Ok(None)`), an unwritable file an error.
    #[cfg(feature = "rerun")]
    pub fn open(name: &str, sink: &Sink) -> Result<Option<Recorder>, String> {
        let r = Self::open_stream(name, sink)?;
        if let Some(r) = &r {
            layout(&r.rec).map_err(|e| format!("recording: {e}"))?;
        }
        Ok(r)
    }

    #[cfg(feature = "rerun")]
    fn open_stream(name: &str, sink: &Sink) -> Result<Option<Recorder>, String> {
        let builder = rerun::RecordingStreamBuilder::new("prrt").recording_name(name);
        match sink {
            Sink::Save(path) => {
                if path.as_os_str().is_empty() || path.is_dir() {
                    return Err(format!("cannot write recording {}: not a file path", path.display()));
                }
                crate::source::probe_writable(path)
                    .map_err(|e| format!("cannot write recording {}: {e}", path.display()))?;
                let (rec, storage) = builder
                    .memory()
                    .map_err(|e| format!("cannot start recording {}: {e}", path.display()))?;
                Ok(Some(Recorder {
                    rec,
                    save: Some((storage, path.clone())),
                }))
            }
            Sink::Connect(url) => {
                let url = url.clone().unwrap_or_else(|| DEFAULT_URL.to_owned());
                if let Err(why) = reachable(&url) {
                    eprintln!("warning: no Rerun viewer at {url} ({why}); recording nothing");
                    return Ok(None);
                }
                let rec = builder
                    .connect_grpc_opts(url.clone())
                    .map_err(|e| format!("bad viewer URL {url}: {e}"))?;
                Ok(Some(Recorder { rec, save: None }))
            }
        }
    }

    #[cfg(not(feature = "rerun"))]
    pub fn open(_name: &str, _sink: &Sink) -> Result<Option<Recorder>, String> {
        Err("this prrt was built without the `rerun` feature".into())
    }

    /// Flush and close. A saved recording is encoded (with its footer) and written
    /// atomically; a write that fails (full disk, folder gone) is an error, and leaves no file.
    pub fn finish(self) -> Result<(), String> {
        #[cfg(feature = "rerun")]
        {
            let Recorder { rec, save } = self;
            if let Some((storage, path)) = save {
                let bytes = rerun::sink::MemorySinkStorage::concat_memory_sinks_as_bytes(&[&storage])
                    .map_err(|e| format!("cannot encode recording {}: {e}", path.display()))?;
                drop(storage);
                drop(rec);
                crate::source::write_atomic(&path, &bytes)
                    .map_err(|e| format!("cannot write recording {}: {e}", path.display()))?;
            } else if let Err(e) = rec.flush_blocking() {
                eprintln!("warning: the viewer may not have everything: {e}");
            }
        }
        Ok(())
    }
}

/// The viewer layout a recording opens with: the 3D scene large, the statistics, the plan's
/// summary and the split log beside it, time following the latest data.
#[cfg(feature = "rerun")]
fn layout(rec: &rerun::RecordingStream) -> rerun::RecordingStreamResult<()> {
    use rerun::blueprint::components::{PanelState, PlayState};
    use rerun::blueprint::{
        Blueprint, BlueprintPanel, Horizontal, SelectionPanel, Spatial3DView, TextDocumentView, TextLogView, TimePanel,
        TimeSeriesView, Vertical,
    };
    let scene = Spatial3DView::new("scene").with_origin("/").with_contents([
        "+ /**",
        "- /stats/**",
        "- /plan/summary",
        "- /tree/splits",
    ]);
    let side = Vertical::new([
        TimeSeriesView::new("statistics").with_origin("/stats").into(),
        TextDocumentView::new("plan").with_origin("/plan/summary").into(),
        TextLogView::new("cluster splits").with_origin("/tree/splits").into(),
    ]);
    Blueprint::new(Horizontal::new([scene.into(), side.into()]).with_column_shares([3.0, 1.0]))
        .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
        .with_time_panel(
            TimePanel::new()
                .with_state(PanelState::Collapsed)
                .with_play_state(PlayState::Following),
        )
        .send(rec, Default::default())
}

/// Can we open a TCP connection to the viewer at `url` (within half a second)?
#[cfg(feature = "rerun")]
fn reachable(url: &str) -> Result<(), String> {
    use std::net::ToSocketAddrs;
    let rest = url.split("://").nth(1).unwrap_or(url);
    let host_port = rest.split('/').next().unwrap_or(rest);
    let addrs = host_port
        .to_socket_addrs()
        .map_err(|e| format!("cannot resolve {host_port}: {e}"))?;
    for a in addrs {
        if std::net::TcpStream::connect_timeout(&a, std::time::Duration::from_millis(500)).is_ok() {
            return Ok(());
        }
    }
    Err("connection refused".into())
}

/// The `--rerun FILE` / `--rerun-connect [URL]` pair every command takes.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct RecordArgs {
    /// Save a Rerun recording to this .rrd file.
    #[arg(long, value_name = "FILE.rrd")]
    pub rerun: Option<PathBuf>,
    /// Stream to a running Rerun viewer (default URL: rerun+http://127.0.0.1:9876/proxy).
    #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = "")]
    pub rerun_connect: Option<String>,
}

impl RecordArgs {
    pub fn sink(&self) -> Option<Sink> {
        if let Some(p) = &self.rerun {
            return Some(Sink::Save(p.clone()));
        }
        self.rerun_connect
            .as_ref()
            .map(|u| Sink::Connect((!u.is_empty()).then(|| u.clone())))
    }
}
