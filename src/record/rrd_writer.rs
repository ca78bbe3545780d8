//! The worker side of the Rerun recorder: turns snapshots into Rerun data.
//!
//! Per-step entities are buffered and sent as columns (`send_columns`) every
//! [`BATCH`] recorded steps: one serialisation per entity per batch instead
//! of one per step, and no per-row work in the SDK's batcher. What does not
//! change (radii, colours, series styles, view coordinates, the parameters)
//! is logged once, statically. Events and the per-step summary are logged row
//! by row.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rerun::external::glam::{Vec2, Vec3};
use rerun::{
    AnyValues, AsComponents, Color, RecordingStream, SerializedComponentColumn, TimeColumn,
};

use super::paths::{self, plots};
use super::rrd::rerun_err;
use super::snapshot::{step_checksum, RecordedParams, Snapshot, GAS_RADIUS};
use crate::error::{Error, Result};
use crate::events::Event;

/// Per-step entities are sent as columns every this many recorded steps.
pub const BATCH: usize = 256;

fn v3(x: [f64; 3]) -> Vec3 {
    Vec3::new(x[0] as f32, x[1] as f32, x[2] as f32)
}

/// The paper's projections, drawn in 2D views whose y axis points down: the
/// second coordinate is negated so +y (or +z) is up, as in the figures.
fn v2(a: f64, b: f64) -> Vec2 {
    Vec2::new(a as f32, -b as f32)
}

/// What an entity's rows hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Gas3D,
    Bodies3D,
    Gas2D,
    Bodies2D,
    DiscMembers,
    DiscCentre,
    Pairs,
    Arrows,
}

/// Buffered rows of one entity: instance data concatenated, with per-row lengths.
#[derive(Default)]
struct Rows {
    steps: Vec<i64>,
    times: Vec<f64>,
    lens: Vec<usize>,
    p3: Vec<Vec3>,
    p2: Vec<Vec2>,
    radii: Vec<f32>,
    colors: Vec<Color>,
    labels: Vec<String>,
    class_ids: Vec<u16>,
    strips: Vec<[Vec3; 2]>,
    vectors: Vec<Vec3>,
}

impl Rows {
    fn columns(self, kind: Kind) -> rerun::SerializationResult<Vec<SerializedComponentColumn>> {
        let lens = self.lens;
        let cols: Vec<SerializedComponentColumn> = match kind {
            Kind::Gas3D => rerun::Points3D::update_fields()
                .with_positions(self.p3)
                .with_colors(self.colors)
                .columns(lens)?
                .collect(),
            Kind::Bodies3D => rerun::Points3D::update_fields()
                .with_positions(self.p3)
                .with_radii(self.radii)
                .with_labels(self.labels)
                .with_class_ids(self.class_ids)
                .columns(lens)?
                .collect(),
            Kind::Gas2D | Kind::DiscMembers => rerun::Points2D::update_fields()
                .with_positions(self.p2)
                .columns(lens)?
                .collect(),
            Kind::Bodies2D => rerun::Points2D::update_fields()
                .with_positions(self.p2)
                .with_radii(self.radii)
                .with_labels(self.labels)
                .columns(lens)?
                .collect(),
            Kind::DiscCentre => rerun::Points2D::update_fields()
                .with_positions(self.p2)
                .with_radii(self.radii)
                .columns(lens)?
                .collect(),
            Kind::Pairs => rerun::LineStrips3D::update_fields()
                .with_strips(self.strips)
                .with_colors(self.colors)
                .columns(lens)?
                .collect(),
            Kind::Arrows => rerun::Arrows3D::update_fields()
                .with_vectors(self.vectors)
                .with_origins(self.p3)
                .columns(lens)?
                .collect(),
        };
        Ok(cols)
    }
}

/// Buffered time-series rows: steps, times (t_ff), values.
type SeriesRows = (Vec<i64>, Vec<f64>, Vec<f64>);

/// Owns the stream; lives on the worker thread.
pub struct Writer {
    rec: RecordingStream,
    path: PathBuf,
    force_diagnostics: bool,
    rows: BTreeMap<&'static str, (Kind, Rows)>,
    series: BTreeMap<&'static str, SeriesRows>,
    pending: usize,
}

const SERIES: [(&str, &str, [u8; 3]); 16] = [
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

const WHITE: [u8; 3] = [250, 250, 250];

impl Writer {
    /// A writer on an open stream.
    pub fn new(rec: RecordingStream, path: &Path, force_diagnostics: bool) -> Self {
        Self {
            rec,
            path: path.to_path_buf(),
            force_diagnostics,
            rows: BTreeMap::new(),
            series: BTreeMap::new(),
            pending: 0,
        }
    }

    fn err(&self, e: impl std::fmt::Display) -> Error {
        rerun_err(&self.path, e)
    }

    fn row(&mut self, path: &'static str, kind: Kind, step: u64, time_tff: f64) -> &mut Rows {
        let (_, rows) = self
            .rows
            .entry(path)
            .or_insert_with(|| (kind, Rows::default()));
        rows.steps.push(step as i64);
        rows.times.push(time_tff);
        rows
    }

    fn push_series(&mut self, path: &'static str, step: u64, time_tff: f64, value: f64) {
        let s = self.series.entry(path).or_default();
        s.0.push(step as i64);
        s.1.push(time_tff);
        s.2.push(value);
    }

    fn indexes(steps: Vec<i64>, times: Vec<f64>) -> [TimeColumn; 2] {
        [
            TimeColumn::new_sequence(paths::TIMELINE_STEP, steps),
            TimeColumn::new_duration_secs(paths::TIMELINE_TFF, times),
        ]
    }

    /// Sends every buffered row as columns.
    pub fn flush(&mut self) -> Result<()> {
        for (path, (kind, rows)) in std::mem::take(&mut self.rows) {
            if rows.steps.is_empty() {
                continue;
            }
            let (steps, times) = (rows.steps.clone(), rows.times.clone());
            let columns = rows.columns(kind).map_err(|e| self.err(e))?;
            self.rec
                .send_columns(path, Self::indexes(steps, times), columns)
                .map_err(|e| self.err(e))?;
        }
        for (path, (steps, times, values)) in std::mem::take(&mut self.series) {
            let columns = rerun::Scalars::new(values)
                .columns_of_unit_batches()
                .map_err(|e| self.err(e))?;
            self.rec
                .send_columns(path, Self::indexes(steps, times), columns)
                .map_err(|e| self.err(e))?;
        }
        self.pending = 0;
        Ok(())
    }

    /// Flushes, then closes the file (the footer is written when the stream drops).
    pub fn close(mut self) -> Result<()> {
        let flushed = self.flush();
        let synced = self.rec.flush_blocking().map_err(|e| self.err(e));
        drop(self.rec);
        flushed.and(synced)
    }

    fn log_static_at(&self, path: &str, what: &dyn AsComponents) -> Result<()> {
        self.rec.log_static(path, what).map_err(|e| self.err(e))
    }

    /// The parameters as a recording property, and everything static.
    pub fn log_static(&self, params: &RecordedParams) -> Result<()> {
        use rerun::components::{Scalar, Text};
        let json = serde_json::to_string(params).map_err(|e| Error::Recorder(e.to_string()))?;
        let (c, p) = (&params.calibration, &params.params);
        let values = AnyValues::default()
            .with_component::<Text>("json", [json])
            .with_component::<Text>("label", [params.label.clone()])
            .with_component::<Text>("larson_version", [params.larson_version.clone()])
            .with_component::<Scalar>("n", [c.n as f64])
            .with_component::<Scalar>("alpha", [p.alpha])
            .with_component::<Scalar>("beta", [p.beta])
            .with_component::<Scalar>("seed", [p.seed as f64])
            .with_component::<Scalar>("t_end_tff", [p.t_end_tff])
            .with_component::<Scalar>("neighbours", [p.neighbours as f64])
            .with_component::<Scalar>("q", [p.q])
            .with_component::<Scalar>("capture_radius", [p.capture_radius])
            .with_component::<Scalar>("softening", [p.softening])
            .with_component::<Scalar>("pressure_calibration", [p.pressure_calibration])
            .with_component::<Scalar>("min_particles", [p.min_particles as f64])
            .with_component::<Scalar>("realised_alpha", [c.alpha])
            .with_component::<Scalar>("realised_beta", [c.beta])
            .with_component::<Scalar>("c_squared", [c.c2])
            .with_component::<Scalar>("c_over_sound_speed", [c.c_over_sound_speed])
            .with_component::<Scalar>("mean_neighbours", [c.mean_neighbours]);
        self.rec
            .send_property(paths::PARAMS, &values)
            .map_err(|e| self.err(e))?;
        self.log_static_at("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
        let gas_r = GAS_RADIUS as f32;
        self.log_static_at(
            paths::GAS,
            &rerun::Points3D::update_fields().with_radii([gas_r]),
        )?;
        self.log_static_at(
            paths::OBJECTS,
            &rerun::Points3D::update_fields().with_colors([WHITE]),
        )?;
        for path in [paths::XY_GAS, paths::XZ_GAS] {
            let style = rerun::Points2D::update_fields()
                .with_radii([gas_r])
                .with_colors([[200u8, 200, 200]]);
            self.log_static_at(path, &style)?;
        }
        for path in [paths::XY_OBJECTS, paths::XZ_OBJECTS] {
            self.log_static_at(path, &rerun::Points2D::update_fields().with_colors([WHITE]))?;
        }
        for path in [paths::DISC_EDGE_ON, paths::DISC_FACE_ON] {
            let members = rerun::Points2D::update_fields().with_radii([gas_r / 2.0]);
            self.log_static_at(&format!("{path}/members"), &members)?;
            let centre = rerun::Points2D::update_fields().with_colors([WHITE]);
            self.log_static_at(&format!("{path}/centre"), &centre)?;
        }
        for path in [paths::PAIRS_PRESSURE, paths::PAIRS_VISCOUS] {
            self.log_static_at(
                path,
                &rerun::LineStrips3D::update_fields().with_radii([0.002f32]),
            )?;
        }
        for (path, color) in [
            (paths::ACCEL_GRAVITY, [90u8, 130, 255]),
            (paths::ACCEL_PRESSURE, [80, 220, 120]),
            (paths::ACCEL_VISCOSITY, [255, 120, 60]),
        ] {
            self.log_static_at(path, &rerun::Arrows3D::update_fields().with_colors([color]))?;
        }
        for (path, name, color) in SERIES {
            self.log_static_at(
                path,
                &rerun::SeriesLines::new()
                    .with_names([name])
                    .with_colors([color]),
            )?;
        }
        // Static data goes to the head of the file, so even a truncated file has it.
        self.rec.flush_blocking().map_err(|e| self.err(e))
    }

    /// Buffers one step (and sends the buffers every [`BATCH`] steps).
    pub fn log_step(&mut self, snap: &Snapshot) -> Result<()> {
        let (step, t) = (snap.step, snap.time_tff);
        let gas: Vec<Vec3> = snap.gas.iter().map(|&x| v3(x)).collect();
        let body_pos: Vec<Vec3> = snap.bodies.iter().map(|b| v3(b.position)).collect();
        let radii: Vec<f32> = snap.bodies.iter().map(|b| b.radius as f32).collect();
        let labels: Vec<String> = snap
            .bodies
            .iter()
            .map(|b| b.particles.to_string())
            .collect();

        let r = self.row(paths::GAS, Kind::Gas3D, step, t);
        r.lens.push(gas.len());
        r.p3.extend_from_slice(&gas);
        r.colors.extend(
            snap.gas_colors
                .iter()
                .map(|c| Color::from_rgb(c[0], c[1], c[2])),
        );
        let r = self.row(paths::OBJECTS, Kind::Bodies3D, step, t);
        r.lens.push(body_pos.len());
        r.p3.extend_from_slice(&body_pos);
        r.radii.extend_from_slice(&radii);
        r.labels.extend(labels.iter().cloned());
        r.class_ids
            .extend(snap.bodies.iter().map(|b| (b.id % 65536) as u16));
        for (gas_path, body_path, (a, b)) in [
            (paths::XY_GAS, paths::XY_OBJECTS, (0usize, 1usize)),
            (paths::XZ_GAS, paths::XZ_OBJECTS, (0, 2)),
        ] {
            let r = self.row(gas_path, Kind::Gas2D, step, t);
            r.lens.push(snap.gas.len());
            r.p2.extend(snap.gas.iter().map(|x| v2(x[a], x[b])));
            let r = self.row(body_path, Kind::Bodies2D, step, t);
            r.lens.push(snap.bodies.len());
            r.p2.extend(snap.bodies.iter().map(|x| v2(x.position[a], x.position[b])));
            r.radii.extend_from_slice(&radii);
            r.labels.extend(labels.iter().cloned());
        }
        for (path, members, centre, face) in [
            (
                paths::DISC_EDGE_ON,
                "disc/edge_on/members",
                "disc/edge_on/centre",
                false,
            ),
            (
                paths::DISC_FACE_ON,
                "disc/face_on/members",
                "disc/face_on/centre",
                true,
            ),
        ] {
            let _ = path;
            let points: &[[f64; 2]] = match (&snap.disc, face) {
                (Some(d), false) => &d.edge_on,
                (Some(d), true) => &d.face_on,
                (None, _) => &[],
            };
            let r = self.row(members, Kind::DiscMembers, step, t);
            r.lens.push(points.len());
            r.p2.extend(points.iter().map(|p| v2(p[0], p[1])));
            let r = self.row(centre, Kind::DiscCentre, step, t);
            match &snap.disc {
                Some(d) => {
                    r.lens.push(1);
                    r.p2.push(Vec2::ZERO);
                    r.radii
                        .push(((d.centre_particles as f64).sqrt() * GAS_RADIUS / 2.0) as f32);
                }
                None => r.lens.push(0),
            }
        }
        if self.force_diagnostics {
            self.log_forces(snap);
        }

        let d = &snap.diagnostics;
        for (path, value) in [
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
        ] {
            self.push_series(path, step, t, value);
        }
        if let Some(disc) = &snap.disc {
            self.push_series(plots::DISC_THICKNESS, step, t, disc.thickness_ratio);
            self.push_series(plots::DISC_MEMBERS, step, t, disc.members() as f64);
        }

        self.rec
            .set_time_sequence(paths::TIMELINE_STEP, step as i64);
        self.rec.set_duration_secs(paths::TIMELINE_TFF, t);
        self.log_events(&snap.events)?;
        let checksum = step_checksum(
            t,
            &gas.iter().map(|v| v.to_array()).collect::<Vec<_>>(),
            &snap
                .bodies
                .iter()
                .zip(&body_pos)
                .zip(&radii)
                .map(|((b, p), r)| (p.to_array(), *r, b.id, b.particles, b.mass_share))
                .collect::<Vec<_>>(),
        );
        use rerun::components::Scalar;
        let summary = AnyValues::default()
            .with_component::<Scalar>("checksum", [checksum as f64])
            .with_component::<Scalar>("time_tff", [t])
            .with_component::<Scalar>("gas", [snap.gas.len() as f64])
            .with_component::<Scalar>("object_count", [d.object_count as f64])
            .with_component::<Scalar>("largest_share", [d.largest_share])
            .with_component::<Scalar>("body_ids", snap.bodies.iter().map(|b| b.id as f64))
            .with_component::<Scalar>(
                "body_particles",
                snap.bodies.iter().map(|b| b.particles as f64),
            )
            .with_component::<Scalar>("body_mass_shares", snap.bodies.iter().map(|b| b.mass_share));
        self.rec
            .log(paths::SUMMARY, &summary)
            .map_err(|e| self.err(e))?;

        self.pending += 1;
        if self.pending >= BATCH {
            self.flush()?;
        }
        Ok(())
    }

    /// Neighbour pairs coloured by which force acts (blue: pressure only;
    /// orange: pressure and viscosity), brighter with the force relative to the
    /// step's largest; acceleration arrows per force (zero arrows skipped).
    fn log_forces(&mut self, snap: &Snapshot) {
        let (step, t) = (snap.step, snap.time_tff);
        let max_force = snap.pairs.iter().map(|p| p.force).fold(0.0, f64::max);
        for (path, viscous, base) in [
            (paths::PAIRS_PRESSURE, false, [70.0, 140.0, 255.0]),
            (paths::PAIRS_VISCOUS, true, [255.0, 140.0, 40.0]),
        ] {
            let r = self.row(path, Kind::Pairs, step, t);
            let mut n = 0;
            for p in snap.pairs.iter().filter(|p| p.viscous == viscous) {
                let s = if max_force > 0.0 {
                    (1.0 + (p.force / max_force).log10() / 4.0).clamp(0.3, 1.0)
                } else {
                    0.3
                };
                r.strips.push([v3(p.a), v3(p.b)]);
                r.colors.push(Color::from_rgb(
                    (base[0] * s) as u8,
                    (base[1] * s) as u8,
                    (base[2] * s) as u8,
                ));
                n += 1;
            }
            r.lens.push(n);
        }
        if let Some(a) = &snap.arrows {
            for (path, field) in [
                (paths::ACCEL_GRAVITY, &a.gravity),
                (paths::ACCEL_PRESSURE, &a.pressure),
                (paths::ACCEL_VISCOSITY, &a.viscosity),
            ] {
                let r = self.row(path, Kind::Arrows, step, t);
                let mut n = 0;
                for (v, o) in field.iter().zip(&a.origins) {
                    if *v != [0.0; 3] {
                        r.vectors.push(v3(*v));
                        r.p3.push(v3(*o));
                        n += 1;
                    }
                }
                r.lens.push(n);
            }
        }
    }

    fn log_events(&self, events: &[Event]) -> Result<()> {
        for event in events {
            let level = match event {
                Event::Merge(_) => rerun::TextLogLevel::INFO,
                Event::Formed(_) => rerun::TextLogLevel::WARN,
            };
            let json = serde_json::to_string(event).map_err(|e| Error::Recorder(e.to_string()))?;
            let text = rerun::TextLog::new(event.describe()).with_level(level);
            let data = AnyValues::default()
                .with_component::<rerun::components::Text>("event_json", [json]);
            self.rec
                .log(paths::EVENTS, &[&text as &dyn AsComponents, &data])
                .map_err(|e| self.err(e))?;
        }
        Ok(())
    }
}
