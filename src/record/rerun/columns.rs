//! The `.rrd` writer's column buffers: one entity's recorded steps held as
//! concatenated instance data with per-step lengths, turned into Rerun
//! component columns for `send_columns` (one serialisation per batch).
//!
//! The bulky components (positions, vectors, origins, colours) are built as
//! Arrow arrays straight from flat buffers, with the descriptors and data types
//! of Rerun's own archetypes, instead of through the SDK's per-instance
//! serialisation: the same columns, for a fraction of the writer's time.

use std::sync::Arc;

use rerun::external::arrow::array::{ArrayRef, FixedSizeListArray, Float32Array, UInt32Array};
use rerun::external::arrow::datatypes::{DataType, Field};
use rerun::external::glam::{Vec2, Vec3};
use rerun::{
    Color, ComponentDescriptor, Loggable, SerializedComponentBatch, SerializedComponentColumn,
};

type Columns = rerun::SerializationResult<Vec<SerializedComponentColumn>>;

/// A column of fixed-size float lists of `datatype` (Rerun's `Position3D`,
/// `Vector3D`, `Position2D`: `FixedSizeList<Float32, width>`).
fn floats(
    descriptor: ComponentDescriptor,
    datatype: DataType,
    values: Vec<f32>,
    lens: &[usize],
) -> rerun::SerializationResult<SerializedComponentColumn> {
    let (field, width) = match datatype {
        DataType::FixedSizeList(field, width) => (field, width),
        // (Not reached: the component types are fixed-size lists.)
        _ => (Arc::new(Field::new("item", DataType::Float32, false)), 3),
    };
    let array: ArrayRef = Arc::new(FixedSizeListArray::new(
        field,
        width,
        Arc::new(Float32Array::from(values)),
        None,
    ));
    SerializedComponentBatch::new(array, descriptor).partitioned(lens.iter().copied())
}

fn vec3s(
    descriptor: ComponentDescriptor,
    v: &[Vec3],
    lens: &[usize],
) -> rerun::SerializationResult<SerializedComponentColumn> {
    let mut flat = Vec::with_capacity(3 * v.len());
    for p in v {
        flat.extend_from_slice(&[p.x, p.y, p.z]);
    }
    floats(
        descriptor,
        <rerun::components::Position3D as Loggable>::arrow_datatype(),
        flat,
        lens,
    )
}

fn vec2s(
    descriptor: ComponentDescriptor,
    v: &[Vec2],
    lens: &[usize],
) -> rerun::SerializationResult<SerializedComponentColumn> {
    let mut flat = Vec::with_capacity(2 * v.len());
    for p in v {
        flat.extend_from_slice(&[p.x, p.y]);
    }
    floats(
        descriptor,
        <rerun::components::Position2D as Loggable>::arrow_datatype(),
        flat,
        lens,
    )
}

fn colors(
    descriptor: ComponentDescriptor,
    c: &[Color],
    lens: &[usize],
) -> rerun::SerializationResult<SerializedComponentColumn> {
    let packed: Vec<u32> = c.iter().map(|c| c.0 .0).collect();
    let array: ArrayRef = Arc::new(UInt32Array::from(packed));
    SerializedComponentBatch::new(array, descriptor).partitioned(lens.iter().copied())
}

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
    Polylines3D,
    Polylines2D,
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
    pub(super) polylines3: Vec<Vec<Vec3>>,
    pub(super) polylines2: Vec<Vec<Vec2>>,
    pub(super) vectors: Vec<Vec3>,
}

impl Rows {
    pub(super) fn columns(self, kind: Kind) -> Columns {
        let lens = self.lens;
        let cols: Vec<SerializedComponentColumn> = match kind {
            Kind::Gas3D => vec![
                vec3s(rerun::Points3D::descriptor_positions(), &self.p3, &lens)?,
                colors(rerun::Points3D::descriptor_colors(), &self.colors, &lens)?,
            ],
            Kind::Bodies3D => {
                let mut c = vec![vec3s(
                    rerun::Points3D::descriptor_positions(),
                    &self.p3,
                    &lens,
                )?];
                c.extend(
                    rerun::Points3D::update_fields()
                        .with_radii(self.radii)
                        .with_labels(self.labels)
                        .with_class_ids(self.class_ids)
                        .columns(lens.iter().copied())?,
                );
                c
            }
            Kind::Gas2D | Kind::DiscMembers => vec![vec2s(
                rerun::Points2D::descriptor_positions(),
                &self.p2,
                &lens,
            )?],
            Kind::Bodies2D => {
                let mut c = vec![vec2s(
                    rerun::Points2D::descriptor_positions(),
                    &self.p2,
                    &lens,
                )?];
                c.extend(
                    rerun::Points2D::update_fields()
                        .with_radii(self.radii)
                        .with_labels(self.labels)
                        .columns(lens.iter().copied())?,
                );
                c
            }
            Kind::DiscCentre => rerun::Points2D::update_fields()
                .with_positions(self.p2)
                .with_radii(self.radii)
                .columns(lens)?
                .collect(),
            Kind::Pairs => {
                let mut c: Vec<SerializedComponentColumn> = rerun::LineStrips3D::update_fields()
                    .with_strips(self.strips)
                    .columns(lens.iter().copied())?
                    .collect();
                c.push(colors(
                    rerun::LineStrips3D::descriptor_colors(),
                    &self.colors,
                    &lens,
                )?);
                c
            }
            Kind::Polylines3D => rerun::LineStrips3D::update_fields()
                .with_strips(self.polylines3)
                .with_colors(self.colors)
                .columns(lens.iter().copied())?
                .collect(),
            Kind::Polylines2D => rerun::LineStrips2D::update_fields()
                .with_strips(self.polylines2)
                .with_colors(self.colors)
                .columns(lens.iter().copied())?
                .collect(),
            Kind::Arrows => vec![
                vec3s(rerun::Arrows3D::descriptor_vectors(), &self.vectors, &lens)?,
                vec3s(rerun::Arrows3D::descriptor_origins(), &self.p3, &lens)?,
            ],
        };
        Ok(cols)
    }
}
