//! The Rerun recorder: every recorded step of a run into a `.rrd` file, with
//! a blueprint, for offline viewing (`rerun FILE.rrd`). No viewer, no server.
//!
//! Timelines: `step` (sequence) and `t_ff` (simulated time; the viewer shows
//! it as seconds, each second being one free-fall time). Wall-clock log time
//! is off. Static data (view coordinates, series styles, the parameters) is
//! logged once; the rest each recorded step. Entity paths: [`super::paths`].

use std::path::{Path, PathBuf};
use std::sync::mpsc::SyncSender;
use std::thread::JoinHandle;

use rerun::blueprint::{
    Blueprint, Horizontal, Spatial2DView, Spatial3DView, TextLogView, TimePanel, TimeSeriesView,
    Vertical,
};

use super::paths;
use super::rrd_writer::Writer;
use super::snapshot::{RecordOptions, RecordedParams, Snapshot};
use crate::error::{Error, Result};
use crate::recorder::Recorder;
use crate::simulation::Simulation;

/// Application id of every larson recording.
pub const APP_ID: &str = "larson";

/// Writes a `.rrd` recording. The simulation thread only builds a
/// [`Snapshot`] per recorded step and hands it to a worker thread, which owns
/// the Rerun stream; time series are buffered and sent as columns.
pub struct RerunRecorder {
    path: PathBuf,
    label: String,
    options: RecordOptions,
    sender: Option<SyncSender<Message>>,
    worker: Option<JoinHandle<Result<()>>>,
    last_recorded: Option<u64>,
}

enum Message {
    Static(Box<RecordedParams>),
    Step(Box<Snapshot>),
}

pub(crate) fn rerun_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Recorder(format!("{}: {e}", path.display()))
}


fn blueprint() -> Blueprint {
    Blueprint::new(Horizontal::new([
        Vertical::new([
            Spatial3DView::new("3D").with_origin("/world").into(),
            TextLogView::new("Events").with_origin("/events").into(),
        ])
        .with_row_shares([3.0, 1.0])
        .into(),
        Vertical::new([
            Horizontal::new([
                Spatial2DView::new("XY (equatorial, Figs 1–6)")
                    .with_origin("/xy")
                    .into(),
                Spatial2DView::new("XZ (edge-on, Fig. 1c)")
                    .with_origin("/xz")
                    .into(),
            ])
            .into(),
            Horizontal::new([
                Spatial2DView::new("Disc edge-on")
                    .with_origin("/disc/edge_on")
                    .into(),
                Spatial2DView::new("Disc face-on")
                    .with_origin("/disc/face_on")
                    .into(),
            ])
            .into(),
        ])
        .into(),
        Vertical::new([
            TimeSeriesView::new("Energy")
                .with_origin("/plots/energy")
                .into(),
            TimeSeriesView::new("Errors")
                .with_origin("/plots/errors")
                .into(),
            TimeSeriesView::new("Objects")
                .with_origin("/plots/objects")
                .into(),
            TimeSeriesView::new("Forces and step")
                .with_contents(["/plots/forces/**", "/plots/timestep/**", "/plots/disc/**"])
                .into(),
        ])
        .into(),
    ]))
    .with_auto_views(false)
    .with_time_panel(TimePanel::new().with_timeline(paths::TIMELINE_STEP))
}

impl RerunRecorder {
    /// Opens `path` for writing and starts the worker.
    pub fn create(path: &Path, label: &str, options: RecordOptions) -> Result<Self> {
        let stream = rerun::RecordingStreamBuilder::new(APP_ID)
            .recording_name(label)
            .enabled(true)
            // Every entity flushes a chunk each 256 rows, so all entities reach
            // the file at about the same step and a truncated file loses only its tail.
            .batcher_config(rerun::log::ChunkBatcherConfig {
                flush_num_rows: 256,
                ..rerun::log::ChunkBatcherConfig::DEFAULT
            })
            .with_blueprint(blueprint())
            .save(path)
            .map_err(|e| rerun_err(path, e))?;
        stream.set_log_time_enabled(false);
        let (sender, receiver) = std::sync::mpsc::sync_channel::<Message>(64);
        let mut writer = Writer::new(stream, path, options.force_diagnostics);
        let worker = std::thread::Builder::new()
            .name("rrd-writer".into())
            .spawn(move || {
                let result = receiver.iter().try_for_each(|m| match m {
                    Message::Static(p) => writer.log_static(&p),
                    Message::Step(s) => writer.log_step(&s),
                });
                // Sends the buffered columns; the file sink writes its footer
                // when the stream's last handle drops, inside `close`.
                result.and(writer.close())
            })
            .map_err(|e| rerun_err(path, e))?;
        Ok(Self {
            path: path.to_path_buf(),
            label: label.to_string(),
            options,
            sender: Some(sender),
            worker: Some(worker),
            last_recorded: None,
        })
    }

    fn send(&mut self, message: Message) -> Result<()> {
        let Some(sender) = &self.sender else {
            return Err(Error::Recorder(format!(
                "{}: already finished",
                self.path.display()
            )));
        };
        if sender.send(message).is_err() {
            // The worker stopped on an error: report it.
            self.sender = None;
            return self.join();
        }
        Ok(())
    }

    fn join(&mut self) -> Result<()> {
        match self.worker.take().map(JoinHandle::join) {
            Some(Ok(result)) => result,
            Some(Err(_)) => Err(Error::Recorder(format!(
                "{}: the writer thread panicked",
                self.path.display()
            ))),
            None => Ok(()),
        }
    }

    fn step(&mut self, sim: &Simulation) -> Result<()> {
        self.last_recorded = Some(sim.step_count());
        let snap = Snapshot::of(sim, self.options.force_diagnostics);
        self.send(Message::Step(Box::new(snap)))
    }
}

impl Recorder for RerunRecorder {
    fn start(&mut self, sim: &Simulation) -> Result<()> {
        let params = RecordedParams::of(&self.label, sim);
        self.send(Message::Static(Box::new(params)))?;
        self.step(sim)
    }

    fn record(&mut self, sim: &Simulation) -> Result<()> {
        if self.options.records(sim) {
            self.step(sim)?;
        }
        Ok(())
    }

    /// Records the final step if it was skipped, then closes the file with its footer.
    fn finish(&mut self, sim: &Simulation) -> Result<()> {
        if self.sender.is_none() && self.worker.is_none() {
            return Ok(());
        }
        let last = if self.sender.is_some() && self.last_recorded != Some(sim.step_count()) {
            self.step(sim)
        } else {
            Ok(())
        };
        self.sender = None; // closes the channel: the worker drains it and closes the file
        let joined = self.join();
        last.and(joined)
    }
}

impl Drop for RerunRecorder {
    fn drop(&mut self) {
        self.sender = None;
        let _ = self.join();
    }
}
