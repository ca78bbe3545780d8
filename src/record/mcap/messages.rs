//! The MCAP messages: the two JSON messages scripts read (`summary`, `plots`)
//! and the builders of Foxglove's protobuf messages (point clouds, scene
//! updates of spheres, labels and lines) from the shared drawing vocabulary.

use foxglove::messages::{
    scene_entity_deletion, Color, FrameTransform, FrameTransforms, Pose, Quaternion, SceneEntity,
    SceneEntityDeletion, SceneUpdate, SpherePrimitive, TextPrimitive, Timestamp, Vector3,
};
use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::physics::events::Event;
use crate::record::names;
use crate::record::snapshot::BodyView;
use crate::record::style::{self, Rgb};
use std::path::Path;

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
    /// The bound systems among the objects (absent in older files).
    #[serde(default)]
    pub systems: Vec<crate::analysis::systems::System>,
    /// Binaries formed or disrupted and triples formed at the step.
    #[serde(default)]
    pub system_events: Vec<crate::analysis::systems::SystemEvent>,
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

pub(super) fn mcap_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Recorder(format!("{}: {e}", path.display()))
}

pub(super) fn timestamp(time_tff: f64) -> (u64, Timestamp) {
    let ns = (time_tff.max(0.0) * 1e9).round() as u64;
    (
        ns,
        Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32),
    )
}

pub(super) fn pose(x: f64, y: f64, z: f64) -> Pose {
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

pub(super) fn rgb(c: Rgb) -> Color {
    Color {
        r: c[0] as f64 / 255.0,
        g: c[1] as f64 / 255.0,
        b: c[2] as f64 / 255.0,
        a: 1.0,
    }
}

/// The transforms that place every view's frame in `world`
/// ([`style::VIEW_PLACEMENTS`]): written once at t = 0, so a viewer that
/// resolves frames (Rerun's MCAP importer needs one root to draw anything in
/// its 3D view; Foxglove lets each panel pick its display frame) has them all.
pub(super) fn view_transforms() -> FrameTransforms {
    FrameTransforms {
        transforms: style::VIEW_PLACEMENTS
            .iter()
            .map(|(frame, t, q)| FrameTransform {
                timestamp: Some(Timestamp::new(0, 0)),
                parent_frame_id: names::WORLD.into(),
                child_frame_id: (*frame).into(),
                translation: Some(Vector3 {
                    x: t[0],
                    y: t[1],
                    z: t[2],
                }),
                rotation: Some(Quaternion {
                    x: q[0],
                    y: q[1],
                    z: q[2],
                    w: q[3],
                }),
            })
            .collect(),
    }
}

/// The `closeup` frame at `centre` (R0, in `world`), at `ts`: it follows the
/// largest merged body ([`style::Closeup`]) from step to step.
pub(super) fn closeup_transform(ts: Timestamp, centre: [f64; 3]) -> FrameTransforms {
    FrameTransforms {
        transforms: vec![FrameTransform {
            timestamp: Some(ts),
            parent_frame_id: names::WORLD.into(),
            child_frame_id: names::CLOSEUP_FRAME_ID.into(),
            translation: Some(Vector3 {
                x: centre[0],
                y: centre[1],
                z: centre[2],
            }),
            rotation: Some(Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 1.0,
            }),
        }],
    }
}

/// Merged bodies as spheres (diameter 2r) with their particle counts; the
/// update first deletes everything, so absorbed bodies disappear.
pub(super) fn bodies_update(
    ts: Timestamp,
    frame: &str,
    bodies: &[BodyView],
    project: impl Fn(&[f64; 3]) -> [f64; 3],
) -> SceneUpdate {
    let entities = bodies
        .iter()
        .map(|b| {
            let p = f32_precision(project(&b.position));
            let r = b.radius as f32 as f64;
            SceneEntity {
                timestamp: Some(ts),
                frame_id: frame.into(),
                id: format!("body/{}", b.id),
                spheres: vec![SpherePrimitive {
                    pose: Some(pose(p[0], p[1], p[2])),
                    size: Some(Vector3 {
                        x: 2.0 * r,
                        y: 2.0 * r,
                        z: 2.0 * r,
                    }),
                    color: Some(rgb(style::WHITE)),
                }],
                texts: vec![TextPrimitive {
                    pose: Some(pose(p[0] + r, p[1] + r, p[2])),
                    billboard: true,
                    font_size: style::LABEL_FONT_PX,
                    scale_invariant: true,
                    color: Some(rgb(style::WHITE)),
                    text: style::body_label(b.particles),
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

/// Coordinates rounded to single precision.
pub(super) fn f32_precision(x: [f64; 3]) -> [f64; 3] {
    x.map(|c| c as f32 as f64)
}
