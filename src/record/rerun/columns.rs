//! The `.rrd` writer's column buffers: one entity's recorded steps held as
//! concatenated instance data with per-step lengths, turned into Rerun
//! component columns for `send_columns` (one serialisation per batch).

use rerun::external::glam::{Vec2, Vec3};
use rerun::{Color, SerializedComponentColumn};

/// What an entity's rows hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Kind {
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
pub(super) struct Rows {
    pub(super) steps: Vec<i64>,
    pub(super) times: Vec<f64>,
    pub(super) lens: Vec<usize>,
    pub(super) p3: Vec<Vec3>,
    pub(super) p2: Vec<Vec2>,
    pub(super) radii: Vec<f32>,
    pub(super) colors: Vec<Color>,
    pub(super) labels: Vec<String>,
    pub(super) class_ids: Vec<u16>,
    pub(super) strips: Vec<[Vec3; 2]>,
    pub(super) vectors: Vec<Vec3>,
}

impl Rows {
    pub(super) fn columns(
        self,
        kind: Kind,
    ) -> rerun::SerializationResult<Vec<SerializedComponentColumn>> {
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
