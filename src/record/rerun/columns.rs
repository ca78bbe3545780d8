//! The `.rrd` writer's column buffers: one entity's recorded steps held as
//! concatenated instance data with per-step lengths, turned into Rerun
//! component columns for `send_columns` (one serialisation per batch).
//!
//! The bulky components (positions, vectors, origins, colours) are built as
//! Arrow arrays straight from flat buffers, with the descriptors and data types
//! of Rerun's own archetypes, instead of through the SDK's per-instance
//! serialisation: the same columns, for a fraction of the writer's time.

use std::sync::Arc;

use rerun::external::arrow::array::{
    ArrayRef, FixedSizeListArray, Float32Array, ListArray, UInt32Array,
};
use rerun::external::arrow::buffer::OffsetBuffer;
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

/// A column of line strips (`List<FixedSizeList<Float32, width>>`, Rerun's
/// `LineStrip3D` / `LineStrip2D`): the strips' points flat, `width` floats
/// each, with the points per strip, and the strips per row.
fn strips(
    descriptor: ComponentDescriptor,
    datatype: DataType,
    flat: Vec<f32>,
    strip_lens: &[usize],
    lens: &[usize],
) -> rerun::SerializationResult<SerializedComponentColumn> {
    // (The errors are not reached: the strip components are lists of points.)
    let DataType::List(item) = datatype else {
        return Err(rerun::SerializationError::not_implemented(
            descriptor.component.as_str(),
            "not a list of points",
        ));
    };
    let DataType::FixedSizeList(point, width) = item.data_type().clone() else {
        return Err(rerun::SerializationError::not_implemented(
            descriptor.component.as_str(),
            "not a list of fixed-size points",
        ));
    };
    let points = FixedSizeListArray::new(point, width, Arc::new(Float32Array::from(flat)), None);
    let array: ArrayRef = Arc::new(ListArray::new(
        item,
        OffsetBuffer::from_lengths(strip_lens.iter().copied()),
        Arc::new(points),
        None,
    ));
    SerializedComponentBatch::new(array, descriptor).partitioned(lens.iter().copied())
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
    /// Line strips' points, flat (3 floats a point in 3D, 2 in 2D).
    pub(super) strip_points: Vec<f32>,
    /// Points per line strip.
    pub(super) strip_lens: Vec<usize>,
    pub(super) vectors: Vec<Vec3>,
}

impl Rows {
    /// Empties the rows, keeping their buffers for the next batch.
    pub(super) fn clear(&mut self) {
        self.steps.clear();
        self.times.clear();
        self.lens.clear();
        self.p3.clear();
        self.p2.clear();
        self.radii.clear();
        self.colors.clear();
        self.labels.clear();
        self.class_ids.clear();
        self.strip_points.clear();
        self.strip_lens.clear();
        self.vectors.clear();
    }

    /// The line strips and their colours.
    fn strip_columns(
        &self,
        strips_descriptor: ComponentDescriptor,
        datatype: DataType,
        colors_descriptor: ComponentDescriptor,
    ) -> Columns {
        Ok(vec![
            strips(
                strips_descriptor,
                datatype,
                self.strip_points.clone(),
                &self.strip_lens,
                &self.lens,
            )?,
            colors(colors_descriptor, &self.colors, &self.lens)?,
        ])
    }

    pub(super) fn columns(&self, kind: Kind) -> Columns {
        let lens = &self.lens;
        let cols: Vec<SerializedComponentColumn> = match kind {
            Kind::Gas3D => vec![
                vec3s(rerun::Points3D::descriptor_positions(), &self.p3, lens)?,
                colors(rerun::Points3D::descriptor_colors(), &self.colors, lens)?,
            ],
            Kind::Bodies3D => {
                let mut c = vec![vec3s(
                    rerun::Points3D::descriptor_positions(),
                    &self.p3,
                    lens,
                )?];
                c.extend(
                    rerun::Points3D::update_fields()
                        .with_radii(self.radii.iter().copied())
                        .with_labels(self.labels.iter().map(String::as_str))
                        .with_class_ids(self.class_ids.iter().copied())
                        .columns(lens.iter().copied())?,
                );
                c
            }
            Kind::Gas2D | Kind::DiscMembers => vec![vec2s(
                rerun::Points2D::descriptor_positions(),
                &self.p2,
                lens,
            )?],
            Kind::Bodies2D => {
                let mut c = vec![vec2s(
                    rerun::Points2D::descriptor_positions(),
                    &self.p2,
                    lens,
                )?];
                c.extend(
                    rerun::Points2D::update_fields()
                        .with_radii(self.radii.iter().copied())
                        .with_labels(self.labels.iter().map(String::as_str))
                        .columns(lens.iter().copied())?,
                );
                c
            }
            Kind::DiscCentre => rerun::Points2D::update_fields()
                .with_positions(self.p2.iter().copied())
                .with_radii(self.radii.iter().copied())
                .columns(lens.iter().copied())?
                .collect(),
            Kind::Pairs | Kind::Polylines3D => self.strip_columns(
                rerun::LineStrips3D::descriptor_strips(),
                <rerun::components::LineStrip3D as Loggable>::arrow_datatype(),
                rerun::LineStrips3D::descriptor_colors(),
            )?,
            Kind::Polylines2D => self.strip_columns(
                rerun::LineStrips2D::descriptor_strips(),
                <rerun::components::LineStrip2D as Loggable>::arrow_datatype(),
                rerun::LineStrips2D::descriptor_colors(),
            )?,
            Kind::Arrows => vec![
                vec3s(rerun::Arrows3D::descriptor_vectors(), &self.vectors, lens)?,
                vec3s(rerun::Arrows3D::descriptor_origins(), &self.p3, lens)?,
            ],
        };
        Ok(cols)
    }
}
