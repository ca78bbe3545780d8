//! The Rerun recorder: every recorded step of a run into a `.rrd` file, with
//! a blueprint, for offline viewing (`rerun FILE.rrd`). No viewer, no server.
//!
//! Timelines: `step` (sequence) and `t_ff` (simulated time; the viewer shows
//! it as seconds, each second being one free-fall time). Wall-clock log time
//! is off. Static data (view coordinates, series styles, the parameters) is
//! logged once; the rest each recorded step. Entity paths: [`super::paths`].

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::mpsc::SyncSender;
use std::thread::JoinHandle;

use rerun::blueprint::{
    Blueprint, Horizontal, Spatial2DView, Spatial3DView, TextLogView, TimePanel, TimeSeriesView,
    Vertical,
};
use rerun::external::glam::{Vec2, Vec3};
use rerun::{AnyValues, RecordingStream};

use super::paths::{self, plots};
use super::snapshot::{step_checksum, RecordOptions, RecordedParams, Snapshot, GAS_RADIUS};
use crate::error::{Error, Result};
use crate::events::Event;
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

/// Time series are sent as columns every this many recorded steps.
const SERIES_BATCH: usize = 4096;

fn rerun_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Recorder(format!("{}: {e}", path.display()))
}

fn v3(x: [f64; 3]) -> Vec3 {
    Vec3::new(x[0] as f32, x[1] as f32, x[2] as f32)
}

/// The paper's projections, drawn in 2D views whose y axis points down: the
/// second coordinate is negated so +y (or +z) is up, as in the figures.
fn v2(a: f64, b: f64) -> Vec2 {
    Vec2::new(a as f32, -b as f32)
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
        let mut writer = Writer {
            rec: stream,
            path: path.to_path_buf(),
            force_diagnostics: options.force_diagnostics,
            series: BTreeMap::new(),
            pending: 0,
        };
        let worker = std::thread::Builder::new()
            .name("rrd-writer".into())
            .spawn(move || {
                let result = receiver.iter().try_for_each(|m| match m {
                    Message::Static(p) => writer.log_static(&p),
                    Message::Step(s) => writer.log_step(&s),
                });
                let flushed = writer.flush_series();
                let synced = writer
                    .rec
                    .flush_blocking()
                    .map_err(|e| rerun_err(&writer.path, e));
                drop(writer); // the file sink writes its footer when the last handle drops
                result.and(flushed).and(synced)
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

/// The worker's side: owns the stream.
struct Writer {
    rec: RecordingStream,
    path: PathBuf,
    force_diagnostics: bool,
    series: BTreeMap<&'static str, Series>,
    pending: usize,
}

#[derive(Default)]
struct Series {
    steps: Vec<i64>,
    times: Vec<f64>,
    values: Vec<f64>,
}

impl Writer {
    fn push(&mut self, path: &'static str, step: u64, time_tff: f64, value: f64) {
        let s = self.series.entry(path).or_default();
        s.steps.push(step as i64);
        s.times.push(time_tff);
        s.values.push(value);
    }

    fn flush_series(&mut self) -> Result<()> {
        let e = |err: rerun::RecordingStreamError| rerun_err(&self.path, err);
        for (path, s) in std::mem::take(&mut self.series) {
            if s.values.is_empty() {
                continue;
            }
            let columns = rerun::Scalars::new(s.values)
                .columns_of_unit_batches()
                .map_err(|err| rerun_err(&self.path, err))?;
            self.rec
                .send_columns(
                    path,
                    [
                        rerun::TimeColumn::new_sequence(paths::TIMELINE_STEP, s.steps),
                        rerun::TimeColumn::new_duration_secs(paths::TIMELINE_TFF, s.times),
                    ],
                    columns,
                )
                .map_err(e)?;
        }
        self.pending = 0;
        Ok(())
    }

    fn log_static(&self, params: &RecordedParams) -> Result<()> {
        let rec = &self.rec;
        let e = |err| rerun_err(&self.path, err);
        let json = serde_json::to_string(params).map_err(|err| Error::Recorder(err.to_string()))?;
        let c = &params.calibration;
        let p = &params.params;
        let values = AnyValues::default()
            .with_component::<rerun::components::Text>("json", [json])
            .with_component::<rerun::components::Text>("label", [params.label.clone()])
            .with_component::<rerun::components::Text>(
                "larson_version",
                [params.larson_version.clone()],
            )
            .with_component::<rerun::components::Scalar>("n", [c.n as f64])
            .with_component::<rerun::components::Scalar>("alpha", [p.alpha])
            .with_component::<rerun::components::Scalar>("beta", [p.beta])
            .with_component::<rerun::components::Scalar>("seed", [p.seed as f64])
            .with_component::<rerun::components::Scalar>("t_end_tff", [p.t_end_tff])
            .with_component::<rerun::components::Scalar>("neighbours", [p.neighbours as f64])
            .with_component::<rerun::components::Scalar>("q", [p.q])
            .with_component::<rerun::components::Scalar>("capture_radius", [p.capture_radius])
            .with_component::<rerun::components::Scalar>("softening", [p.softening])
            .with_component::<rerun::components::Scalar>(
                "pressure_calibration",
                [p.pressure_calibration],
            )
            .with_component::<rerun::components::Scalar>("min_particles", [p.min_particles as f64])
            .with_component::<rerun::components::Scalar>("realised_alpha", [c.alpha])
            .with_component::<rerun::components::Scalar>("realised_beta", [c.beta])
            .with_component::<rerun::components::Scalar>("c_squared", [c.c2])
            .with_component::<rerun::components::Scalar>(
                "c_over_sound_speed",
                [c.c_over_sound_speed],
            )
            .with_component::<rerun::components::Scalar>("mean_neighbours", [c.mean_neighbours]);
        rec.send_property(paths::PARAMS, &values).map_err(e)?;
        rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())
            .map_err(e)?;
        let series: [(&str, &str, [u8; 3]); 16] = [
            (plots::KINETIC, "kinetic K", [230, 90, 60]),
            (plots::POTENTIAL, "gravitational W", [70, 110, 220]),
            (plots::THERMAL, "thermal-equivalent", [240, 170, 40]),
            (plots::OFFSET, "removed by mergers", [150, 150, 150]),
            (plots::WORK_PRESSURE, "work by pressure", [60, 180, 90]),
            (plots::WORK_VISCOSITY, "work by viscosity", [180, 60, 180]),
            (
                plots::RESIDUAL,
                "energy-budget residual / |E0|",
                [220, 40, 40],
            ),
            (plots::MOMENTUM_ERROR, "momentum error", [40, 140, 200]),
            (
                plots::ANGULAR_MOMENTUM_ERROR,
                "angular-momentum error",
                [40, 200, 140],
            ),
            (plots::DT, "time step (code units)", [120, 120, 200]),
            (plots::OBJECT_COUNT, "objects", [240, 200, 40]),
            (
                plots::LARGEST_SHARE,
                "largest object's mass share",
                [240, 120, 40],
            ),
            (plots::MAX_PAIR_FORCE, "largest pair force", [200, 80, 80]),
            (
                plots::MEAN_NEIGHBOURS,
                "mean neighbours per body",
                [80, 160, 200],
            ),
            (
                plots::DISC_THICKNESS,
                "disc thickness / diameter",
                [160, 120, 220],
            ),
            (plots::DISC_MEMBERS, "disc members", [120, 200, 120]),
        ];
        for (path, name, color) in series {
            rec.log_static(
                path,
                &rerun::SeriesLines::new()
                    .with_names([name])
                    .with_colors([color]),
            )
            .map_err(e)?;
        }
        // Static data goes to the head of the file, so even a truncated file has it.
        rec.flush_blocking()
            .map_err(|err| rerun_err(&self.path, err))?;
        Ok(())
    }

    fn log_step(&mut self, snap: &Snapshot) -> Result<()> {
        let rec = &self.rec;
        let e = |err| rerun_err(&self.path, err);
        rec.set_time_sequence(paths::TIMELINE_STEP, snap.step as i64);
        rec.set_duration_secs(paths::TIMELINE_TFF, snap.time_tff);

        let gas: Vec<Vec3> = snap.gas.iter().map(|&x| v3(x)).collect();
        rec.log(
            paths::GAS,
            &rerun::Points3D::new(gas.iter().copied())
                .with_colors(snap.gas_colors.iter().copied())
                .with_radii([GAS_RADIUS as f32]),
        )
        .map_err(e)?;
        let body_pos: Vec<Vec3> = snap.bodies.iter().map(|b| v3(b.position)).collect();
        let radii: Vec<f32> = snap.bodies.iter().map(|b| b.radius as f32).collect();
        let labels: Vec<String> = snap
            .bodies
            .iter()
            .map(|b| b.particles.to_string())
            .collect();
        let class_ids: Vec<u16> = snap.bodies.iter().map(|b| (b.id % 65536) as u16).collect();
        rec.log(
            paths::OBJECTS,
            &rerun::Points3D::new(body_pos.iter().copied())
                .with_radii(radii.iter().copied())
                .with_labels(labels.iter().cloned())
                .with_class_ids(class_ids.iter().copied())
                .with_colors([[250u8, 250, 250]]),
        )
        .map_err(e)?;
        for (gas_path, body_path, pick) in [
            (paths::XY_GAS, paths::XY_OBJECTS, (0usize, 1usize)),
            (paths::XZ_GAS, paths::XZ_OBJECTS, (0, 2)),
        ] {
            rec.log(
                gas_path,
                &rerun::Points2D::new(snap.gas.iter().map(|x| v2(x[pick.0], x[pick.1])))
                    .with_radii([GAS_RADIUS as f32])
                    .with_colors([[200u8, 200, 200]]),
            )
            .map_err(e)?;
            rec.log(
                body_path,
                &rerun::Points2D::new(
                    snap.bodies
                        .iter()
                        .map(|b| v2(b.position[pick.0], b.position[pick.1])),
                )
                .with_radii(radii.iter().copied())
                .with_labels(labels.iter().cloned())
                .with_colors([[250u8, 250, 250]]),
            )
            .map_err(e)?;
        }
        let (edge, face) = match &snap.disc {
            Some(d) => (
                d.edge_on.iter().map(|p| v2(p[0], p[1])).collect::<Vec<_>>(),
                d.face_on.iter().map(|p| v2(p[0], p[1])).collect::<Vec<_>>(),
            ),
            None => (Vec::new(), Vec::new()),
        };
        for (path, pts) in [(paths::DISC_EDGE_ON, edge), (paths::DISC_FACE_ON, face)] {
            rec.log(
                format!("{path}/members"),
                &rerun::Points2D::new(pts).with_radii([GAS_RADIUS as f32 / 2.0]),
            )
            .map_err(e)?;
            let centre = snap
                .disc
                .as_ref()
                .map(|d| (d.centre_particles as f64).sqrt() * GAS_RADIUS / 2.0);
            rec.log(
                format!("{path}/centre"),
                &rerun::Points2D::new(centre.map(|_| Vec2::ZERO))
                    .with_radii(centre.map(|r| r as f32))
                    .with_colors([[250u8, 250, 250]]),
            )
            .map_err(e)?;
        }

        if self.force_diagnostics {
            let max_force = snap.pairs.iter().map(|p| p.force).fold(0.0, f64::max);
            for (path, viscous, base) in [
                (paths::PAIRS_PRESSURE, false, [70.0, 140.0, 255.0]),
                (paths::PAIRS_VISCOUS, true, [255.0, 140.0, 40.0]),
            ] {
                let chosen: Vec<_> = snap.pairs.iter().filter(|p| p.viscous == viscous).collect();
                let strips: Vec<[Vec3; 2]> = chosen.iter().map(|p| [v3(p.a), v3(p.b)]).collect();
                let colors: Vec<[u8; 3]> = chosen
                    .iter()
                    .map(|p| {
                        // Brightness from 30 % to 100 % with log force relative to the step's largest.
                        let s = if max_force > 0.0 {
                            (1.0 + (p.force / max_force).log10() / 4.0).clamp(0.3, 1.0)
                        } else {
                            0.3
                        };
                        [
                            (base[0] * s) as u8,
                            (base[1] * s) as u8,
                            (base[2] * s) as u8,
                        ]
                    })
                    .collect();
                rec.log(
                    path,
                    &rerun::LineStrips3D::new(strips)
                        .with_colors(colors)
                        .with_radii([0.002f32]),
                )
                .map_err(e)?;
            }
            if let Some(a) = &snap.arrows {
                let origins: Vec<Vec3> = a.origins.iter().map(|&x| v3(x)).collect();
                for (path, field, color) in [
                    (paths::ACCEL_GRAVITY, &a.gravity, [90u8, 130, 255]),
                    (paths::ACCEL_PRESSURE, &a.pressure, [80, 220, 120]),
                    (paths::ACCEL_VISCOSITY, &a.viscosity, [255, 120, 60]),
                ] {
                    // Zero arrows (viscosity on receding pairs) are not drawn.
                    let (vectors, from): (Vec<Vec3>, Vec<Vec3>) = field
                        .iter()
                        .zip(&origins)
                        .filter(|(a, _)| **a != [0.0; 3])
                        .map(|(&a, &o)| (v3(a), o))
                        .unzip();
                    rec.log(
                        path,
                        &rerun::Arrows3D::from_vectors(vectors)
                            .with_origins(from)
                            .with_colors([color]),
                    )
                    .map_err(e)?;
                }
            }
        }

        let d = &snap.diagnostics;
        let scalars: [(&str, f64); 14] = [
            (plots::KINETIC, d.kinetic),
            (plots::POTENTIAL, d.potential),
            (plots::THERMAL, d.thermal_equivalent),
            (plots::OFFSET, d.energy_offset),
            (plots::WORK_PRESSURE, d.work_pressure),
            (plots::WORK_VISCOSITY, d.work_viscosity),
            (plots::RESIDUAL, d.energy_budget_residual),
            (plots::MOMENTUM_ERROR, d.momentum_error),
            (plots::ANGULAR_MOMENTUM_ERROR, d.angular_momentum_error),
            (plots::DT, d.dt),
            (plots::OBJECT_COUNT, d.object_count as f64),
            (plots::LARGEST_SHARE, d.largest_share),
            (plots::MAX_PAIR_FORCE, d.max_pair_force),
            (plots::MEAN_NEIGHBOURS, d.mean_neighbours),
        ];

        for event in &snap.events {
            let level = match event {
                Event::Merge(_) => rerun::TextLogLevel::INFO,
                Event::Formed(_) => rerun::TextLogLevel::WARN,
            };
            let json =
                serde_json::to_string(event).map_err(|err| Error::Recorder(err.to_string()))?;
            rec.log(
                paths::EVENTS,
                &[
                    &rerun::TextLog::new(event.describe()).with_level(level)
                        as &dyn rerun::AsComponents,
                    &AnyValues::default()
                        .with_component::<rerun::components::Text>("event_json", [json]),
                ],
            )
            .map_err(e)?;
        }

        let checksum = step_checksum(
            snap.time_tff,
            &gas.iter().map(|v| v.to_array()).collect::<Vec<_>>(),
            &snap
                .bodies
                .iter()
                .zip(&body_pos)
                .zip(&radii)
                .map(|((b, p), r)| (p.to_array(), *r, b.id, b.particles, b.mass_share))
                .collect::<Vec<_>>(),
        );
        let summary = AnyValues::default()
            .with_component::<rerun::components::Scalar>("checksum", [checksum as f64])
            .with_component::<rerun::components::Scalar>("time_tff", [snap.time_tff])
            .with_component::<rerun::components::Scalar>("gas", [snap.gas.len() as f64])
            .with_component::<rerun::components::Scalar>("object_count", [d.object_count as f64])
            .with_component::<rerun::components::Scalar>("largest_share", [d.largest_share])
            .with_component::<rerun::components::Scalar>(
                "body_ids",
                snap.bodies.iter().map(|b| b.id as f64),
            )
            .with_component::<rerun::components::Scalar>(
                "body_particles",
                snap.bodies.iter().map(|b| b.particles as f64),
            )
            .with_component::<rerun::components::Scalar>(
                "body_mass_shares",
                snap.bodies.iter().map(|b| b.mass_share),
            );
        rec.log(paths::SUMMARY, &summary).map_err(e)?;
        for (path, value) in scalars {
            self.push(path, snap.step, snap.time_tff, value);
        }
        if let Some(disc) = &snap.disc {
            self.push(
                plots::DISC_THICKNESS,
                snap.step,
                snap.time_tff,
                disc.thickness_ratio,
            );
            self.push(
                plots::DISC_MEMBERS,
                snap.step,
                snap.time_tff,
                disc.members() as f64,
            );
        }
        self.pending += 1;
        if self.pending >= SERIES_BATCH {
            self.flush_series()?;
        }
        Ok(())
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
