//! The MCAP recorder: the same steps and names as the `.rrd`, as Foxglove's
//! well-known protobuf schemas, so Foxglove, Lichtblick and Rerun's MCAP
//! importer show the file without plugins.
//!
//! Encoding: protobuf through the `foxglove` crate for the bulky content (point
//! clouds, scene updates, logs) — measured on a comparable scene about 2.8×
//! smaller and 8× faster to write than hand-written JSON schemas — and JSON
//! for the two small per-step messages scripts read (`plots`, `summary`),
//! which Foxglove's Plot panel reads by path (`/plots.energy.kinetic`).
//!
//! Topics are the entity paths of [`super::paths`]. Log time is simulated
//! time with one "second" per free-fall time (as the `.rrd`'s `t_ff`
//! timeline). Frames: `world` for 3D, `xy`, `xz`, `disc_edge_on` and
//! `disc_face_on` for the projections, whose points are (a, b, 0). Chunked,
//! zstd-compressed, with summary, indexes and CRCs.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use foxglove::bytes::Bytes;
use foxglove::messages::{
    line_primitive, log, packed_element_field::NumericType, scene_entity_deletion, Color,
    LinePrimitive, Log, PackedElementField, Point3, PointCloud, Pose, Quaternion, SceneEntity,
    SceneEntityDeletion, SceneUpdate, SpherePrimitive, TextPrimitive, Timestamp, Vector3,
};
use foxglove::{
    Channel, Context, McapCompression, McapWriteOptions, McapWriterHandle, PartialMetadata,
    RawChannel, Schema,
};
use serde::{Deserialize, Serialize};

use super::paths::{self};
use super::snapshot::{BodyView, RecordOptions, RecordedParams, Snapshot};
use super::threaded::{SnapshotWriter, ThreadedRecorder};
use crate::error::{Error, Result};
use crate::events::Event;

/// The per-step message scripts read (topic `summary`, JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SummaryMessage {
    /// Step.
    pub step: u64,
    /// Time, t_ff.
    pub time_tff: f64,
    /// Unmerged gas particles.
    pub gas: usize,
    /// Objects.
    pub object_count: usize,
    /// Largest object's share.
    pub largest_share: f64,
    /// Energies: kinetic, potential, thermal-equivalent, removed by mergers, budget residual.
    #[serde(default)]
    pub energies: Energies,
    /// Merged bodies with particles, shares, positions, drawn radii.
    pub bodies: Vec<BodyView>,
    /// The step's events.
    pub events: Vec<Event>,
}

/// The energies of a step, in code units (the residual relative to |E0|).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Energies {
    /// Kinetic energy K.
    pub kinetic: f64,
    /// Gravitational energy W.
    pub potential: f64,
    /// Thermal-equivalent energy of the neighbour graph.
    pub thermal_equivalent: f64,
    /// Energy removed by mergers so far.
    pub merger_offset: f64,
    /// Energy-budget residual / |E0|.
    pub budget_residual: f64,
}

/// Writes `.mcap` recordings.
pub struct McapRecorder;

impl McapRecorder {
    /// Opens `path` for writing (replacing it) and starts the worker.
    pub fn create(path: &Path, label: &str, options: RecordOptions) -> Result<ThreadedRecorder> {
        let writer = Writer::open(path, options.force_diagnostics)?;
        ThreadedRecorder::spawn(path, label, options, writer)
    }
}

struct Channels {
    gas: Channel<PointCloud>,
    objects: Channel<SceneUpdate>,
    xy_gas: Channel<PointCloud>,
    xy_objects: Channel<SceneUpdate>,
    xz_gas: Channel<PointCloud>,
    xz_objects: Channel<SceneUpdate>,
    disc_edge: Channel<PointCloud>,
    disc_face: Channel<PointCloud>,
    pairs_pressure: Channel<SceneUpdate>,
    pairs_viscous: Channel<SceneUpdate>,
    accel: [Channel<SceneUpdate>; 3],
    events: Channel<Log>,
    plots: Arc<RawChannel>,
    summary: Arc<RawChannel>,
}

struct Writer {
    path: PathBuf,
    // Channels hold a weak reference to the context: keep it alive until close.
    _context: Arc<Context>,
    handle: McapWriterHandle<BufWriter<File>>,
    channels: Channels,
    force_diagnostics: bool,
}

fn mcap_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Recorder(format!("{}: {e}", path.display()))
}

fn timestamp(time_tff: f64) -> (u64, Timestamp) {
    let ns = (time_tff.max(0.0) * 1e9).round() as u64;
    (
        ns,
        Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32),
    )
}

fn pose(x: f64, y: f64, z: f64) -> Pose {
    Pose {
        position: Some(Vector3 { x, y, z }),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }),
    }
}

fn rgb(c: [u8; 3]) -> Color {
    Color {
        r: c[0] as f64 / 255.0,
        g: c[1] as f64 / 255.0,
        b: c[2] as f64 / 255.0,
        a: 1.0,
    }
}

const WHITE: [u8; 3] = [250, 250, 250];

/// A cloud with float32 x, y, z and packed rgba (uint8 × 4) per point.
fn cloud(
    ts: Timestamp,
    frame: &str,
    points: impl Iterator<Item = ([f32; 3], [u8; 3])>,
) -> PointCloud {
    let mut data = Vec::new();
    for (p, c) in points {
        for v in p {
            data.extend_from_slice(&v.to_le_bytes());
        }
        data.extend_from_slice(&[c[0], c[1], c[2], 255]);
    }
    let f = |name: &str, offset, t: NumericType| PackedElementField {
        name: name.into(),
        offset,
        r#type: t as i32,
    };
    PointCloud {
        timestamp: Some(ts),
        frame_id: frame.into(),
        pose: Some(pose(0.0, 0.0, 0.0)),
        point_stride: 16,
        fields: vec![
            f("x", 0, NumericType::Float32),
            f("y", 4, NumericType::Float32),
            f("z", 8, NumericType::Float32),
            f("red", 12, NumericType::Uint8),
            f("green", 13, NumericType::Uint8),
            f("blue", 14, NumericType::Uint8),
            f("alpha", 15, NumericType::Uint8),
        ],
        data: Bytes::from(data),
    }
}

/// Merged bodies as spheres (diameter 2r) with their particle counts; the
/// update first deletes everything, so absorbed bodies disappear.
fn bodies_update(
    ts: Timestamp,
    frame: &str,
    bodies: &[BodyView],
    project: impl Fn(&[f64; 3]) -> [f64; 3],
) -> SceneUpdate {
    let entities = bodies
        .iter()
        .map(|b| {
            let p = project(&b.position);
            SceneEntity {
                timestamp: Some(ts),
                frame_id: frame.into(),
                id: format!("body/{}", b.id),
                spheres: vec![SpherePrimitive {
                    pose: Some(pose(p[0], p[1], p[2])),
                    size: Some(Vector3 {
                        x: 2.0 * b.radius,
                        y: 2.0 * b.radius,
                        z: 2.0 * b.radius,
                    }),
                    color: Some(rgb(WHITE)),
                }],
                texts: vec![TextPrimitive {
                    pose: Some(pose(p[0] + b.radius, p[1] + b.radius, p[2])),
                    billboard: true,
                    font_size: 14.0,
                    scale_invariant: true,
                    color: Some(rgb(WHITE)),
                    text: b.particles.to_string(),
                }],
                ..Default::default()
            }
        })
        .collect();
    SceneUpdate {
        deletions: vec![SceneEntityDeletion {
            timestamp: Some(ts),
            r#type: scene_entity_deletion::Type::All as i32,
            id: String::new(),
        }],
        entities,
    }
}

/// One line list as a scene update (entity id = the topic).
fn lines_update(ts: Timestamp, id: &str, points: Vec<Point3>, colors: Vec<Color>) -> SceneUpdate {
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![SceneEntity {
            timestamp: Some(ts),
            frame_id: "world".into(),
            id: id.into(),
            lines: vec![LinePrimitive {
                r#type: line_primitive::Type::LineList as i32,
                pose: Some(pose(0.0, 0.0, 0.0)),
                thickness: 1.5,
                scale_invariant: true,
                points,
                color: Some(rgb(WHITE)),
                colors,
                indices: Vec::new(),
            }],
            ..Default::default()
        }],
    }
}

fn p3(x: [f64; 3]) -> Point3 {
    Point3 {
        x: x[0],
        y: x[1],
        z: x[2],
    }
}

impl Writer {
    fn open(path: &Path, force_diagnostics: bool) -> Result<Self> {
        let file = File::create(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let context = Context::new();
        let options = McapWriteOptions::new()
            .compression(Some(McapCompression::Zstd))
            .chunk_size(Some(256 * 1024))
            .compression_level(1);
        let handle = context
            .mcap_writer_with_options(options)
            .create(BufWriter::new(file))
            .map_err(|e| mcap_err(path, e))?;
        let json = |topic: &str, name: &str| -> Result<Arc<RawChannel>> {
            context
                .channel_builder(topic)
                .message_encoding("json")
                .schema(Schema::new(
                    name.to_string(),
                    "jsonschema",
                    br#"{"type":"object"}"#.to_vec(),
                ))
                .build_raw()
                .map_err(|e| mcap_err(path, e))
        };
        let channels = Channels {
            gas: context.channel_builder(paths::GAS).build(),
            objects: context.channel_builder(paths::OBJECTS).build(),
            xy_gas: context.channel_builder(paths::XY_GAS).build(),
            xy_objects: context.channel_builder(paths::XY_OBJECTS).build(),
            xz_gas: context.channel_builder(paths::XZ_GAS).build(),
            xz_objects: context.channel_builder(paths::XZ_OBJECTS).build(),
            disc_edge: context
                .channel_builder(format!("{}/members", paths::DISC_EDGE_ON))
                .build(),
            disc_face: context
                .channel_builder(format!("{}/members", paths::DISC_FACE_ON))
                .build(),
            pairs_pressure: context.channel_builder(paths::PAIRS_PRESSURE).build(),
            pairs_viscous: context.channel_builder(paths::PAIRS_VISCOUS).build(),
            accel: [
                context.channel_builder(paths::ACCEL_GRAVITY).build(),
                context.channel_builder(paths::ACCEL_PRESSURE).build(),
                context.channel_builder(paths::ACCEL_VISCOSITY).build(),
            ],
            events: context.channel_builder(paths::EVENTS).build(),
            plots: json("plots", "larson.Plots")?,
            summary: json(paths::SUMMARY, "larson.Summary")?,
        };
        Ok(Self {
            path: path.to_path_buf(),
            _context: context,
            handle,
            channels,
            force_diagnostics,
        })
    }

    fn json(&self, channel: &RawChannel, value: &impl Serialize, ns: u64) -> Result<()> {
        let bytes = serde_json::to_vec(value).map_err(|e| mcap_err(&self.path, e))?;
        channel.log_with_meta(&bytes, PartialMetadata::with_log_time(ns));
        Ok(())
    }
}

impl SnapshotWriter for Writer {
    /// The parameters as an MCAP metadata record `params`.
    fn write_static(&mut self, params: &RecordedParams) -> Result<()> {
        let (c, p) = (&params.calibration, &params.params);
        let mut map = BTreeMap::new();
        let json = serde_json::to_string(params).map_err(|e| mcap_err(&self.path, e))?;
        map.insert("json".to_string(), json);
        map.insert("label".to_string(), params.label.clone());
        map.insert("larson_version".to_string(), params.larson_version.clone());
        for (k, v) in [
            ("n", c.n as f64),
            ("alpha", p.alpha),
            ("beta", p.beta),
            ("seed", p.seed as f64),
            ("t_end_tff", p.t_end_tff),
            ("neighbours", p.neighbours as f64),
            ("q", p.q),
            ("capture_radius", p.capture_radius),
            ("softening", p.softening),
            ("pressure_calibration", p.pressure_calibration),
            ("min_particles", p.min_particles as f64),
            ("realised_alpha", c.alpha),
            ("realised_beta", c.beta),
            ("c_squared", c.c2),
            ("c_over_sound_speed", c.c_over_sound_speed),
            ("mean_neighbours", c.mean_neighbours),
        ] {
            map.insert(k.to_string(), v.to_string());
        }
        self.handle
            .write_metadata(paths::PARAMS, map)
            .map_err(|e| mcap_err(&self.path, e))
    }

    fn write_step(&mut self, snap: &Snapshot) -> Result<()> {
        let (ns, ts) = timestamp(snap.time_tff);
        let ch = &self.channels;
        let f32s = |x: [f64; 3]| [x[0] as f32, x[1] as f32, x[2] as f32];
        ch.gas.log_with_time(
            &cloud(
                ts,
                "world",
                snap.gas
                    .iter()
                    .zip(&snap.gas_colors)
                    .map(|(p, c)| (f32s(*p), *c)),
            ),
            ns,
        );
        ch.objects
            .log_with_time(&bodies_update(ts, "world", &snap.bodies, |p| *p), ns);
        let grey = [200u8, 200, 200];
        for (gas, objects, frame, (a, b)) in [
            (&ch.xy_gas, &ch.xy_objects, "xy", (0usize, 1usize)),
            (&ch.xz_gas, &ch.xz_objects, "xz", (0, 2)),
        ] {
            gas.log_with_time(
                &cloud(
                    ts,
                    frame,
                    snap.gas
                        .iter()
                        .map(|p| ([p[a] as f32, p[b] as f32, 0.0], grey)),
                ),
                ns,
            );
            objects.log_with_time(
                &bodies_update(ts, frame, &snap.bodies, |p| [p[a], p[b], 0.0]),
                ns,
            );
        }
        let (edge, face): (&[[f64; 2]], &[[f64; 2]]) = match &snap.disc {
            Some(d) => (&d.edge_on, &d.face_on),
            None => (&[], &[]),
        };
        for (channel, frame, pts) in [
            (&ch.disc_edge, "disc_edge_on", edge),
            (&ch.disc_face, "disc_face_on", face),
        ] {
            channel.log_with_time(
                &cloud(
                    ts,
                    frame,
                    pts.iter().map(|p| ([p[0] as f32, p[1] as f32, 0.0], grey)),
                ),
                ns,
            );
        }
        if self.force_diagnostics {
            let max_force = snap.pairs.iter().map(|p| p.force).fold(0.0, f64::max);
            for (channel, viscous, base) in [
                (&ch.pairs_pressure, false, [70.0, 140.0, 255.0]),
                (&ch.pairs_viscous, true, [255.0, 140.0, 40.0]),
            ] {
                let (mut points, mut colors) = (Vec::new(), Vec::new());
                for p in snap.pairs.iter().filter(|p| p.viscous == viscous) {
                    let s = if max_force > 0.0 {
                        (1.0 + (p.force / max_force).log10() / 4.0).clamp(0.3, 1.0)
                    } else {
                        0.3
                    };
                    let c = rgb([
                        (base[0] * s) as u8,
                        (base[1] * s) as u8,
                        (base[2] * s) as u8,
                    ]);
                    points.extend([p3(p.a), p3(p.b)]);
                    colors.extend([c, c]);
                }
                let id = if viscous {
                    paths::PAIRS_VISCOUS
                } else {
                    paths::PAIRS_PRESSURE
                };
                channel.log_with_time(&lines_update(ts, id, points, colors), ns);
            }
            if let Some(a) = &snap.arrows {
                let ids = [
                    paths::ACCEL_GRAVITY,
                    paths::ACCEL_PRESSURE,
                    paths::ACCEL_VISCOSITY,
                ];
                let fields = [&a.gravity, &a.pressure, &a.viscosity];
                let colors = [[90u8, 130, 255], [80, 220, 120], [255, 120, 60]];
                for k in 0..3 {
                    let mut points = Vec::new();
                    for (v, o) in fields[k].iter().zip(&a.origins) {
                        if *v != [0.0; 3] {
                            points.push(p3(*o));
                            points.push(p3([o[0] + v[0], o[1] + v[1], o[2] + v[2]]));
                        }
                    }
                    let mut update = lines_update(ts, ids[k], points, Vec::new());
                    update.entities[0].lines[0].color = Some(rgb(colors[k]));
                    ch.accel[k].log_with_time(&update, ns);
                }
            }
        }
        for e in &snap.events {
            let level = match e {
                Event::Merge(_) => log::Level::Info,
                Event::Formed(_) => log::Level::Warning,
            };
            ch.events.log_with_time(
                &Log {
                    timestamp: Some(ts),
                    level: level as i32,
                    message: e.describe(),
                    name: "larson".into(),
                    ..Default::default()
                },
                ns,
            );
        }
        let d = &snap.diagnostics;
        let disc = snap.disc.as_ref();
        let plots = serde_json::json!({
            "step": snap.step,
            "time_tff": snap.time_tff,
            "energy": {
                "kinetic": d.kinetic, "potential": d.potential, "thermal_equivalent": d.thermal_equivalent,
                "merger_offset": d.energy_offset, "work_pressure": d.work_pressure, "work_viscosity": d.work_viscosity,
            },
            "errors": {
                "energy_budget_residual": d.energy_budget_residual, "momentum": d.momentum_error,
                "angular_momentum": d.angular_momentum_error,
            },
            "timestep": { "dt": d.dt },
            "objects": { "count": d.object_count, "largest_share": d.largest_share },
            "forces": { "max_pair_force": d.max_pair_force, "mean_neighbours": d.mean_neighbours },
            "disc": {
                "thickness_ratio": disc.map(|x| x.thickness_ratio),
                "members": disc.map(|x| x.members()),
            },
        });
        self.json(&self.channels.plots, &plots, ns)?;
        let summary = SummaryMessage {
            step: snap.step,
            time_tff: snap.time_tff,
            gas: snap.gas.len(),
            object_count: d.object_count,
            largest_share: d.largest_share,
            energies: Energies {
                kinetic: d.kinetic,
                potential: d.potential,
                thermal_equivalent: d.thermal_equivalent,
                merger_offset: d.energy_offset,
                budget_residual: d.energy_budget_residual,
            },
            // Single precision, as drawn and as the .rrd holds them, so both
            // formats read back the same numbers.
            bodies: snap
                .bodies
                .iter()
                .map(|b| BodyView {
                    position: b.position.map(|c| c as f32 as f64),
                    radius: b.radius as f32 as f64,
                    ..b.clone()
                })
                .collect(),
            events: snap.events.clone(),
        };
        self.json(&self.channels.summary, &summary, ns)
    }

    fn close(self) -> Result<()> {
        let path = self.path.clone();
        self.handle.close().map_err(|e| mcap_err(&path, e))?;
        Ok(())
    }
}
