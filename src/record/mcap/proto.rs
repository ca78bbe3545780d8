//! The bulky per-step messages (line lists and point clouds) encoded straight
//! into protobuf bytes, for [`foxglove::RawChannel`]s with Foxglove's own
//! schemas.
//!
//! The same bytes as `prost` gives for the message built by
//! message built from `foxglove`'s types (the tests below hold them equal,
//! byte for byte, to the builders the writer used before): proto3 field order, default
//! scalars left out, an optional message present even when empty. What it
//! saves is the work in between: no `Vec<Point3>` of nested messages, no
//! length computed again at every level of nesting, no copy of the point
//! data into a `Bytes`. A line list's points have their length known (each
//! a `Point3` of at most three doubles), and a nested message's length is
//! put in front of it once it is written.

use foxglove::messages::line_primitive::Type as LineType;
use foxglove::messages::packed_element_field::NumericType;
use foxglove::messages::Timestamp;

use crate::record::style::{self, Rgb};

const VARINT: u32 = 0;
const FIXED64: u32 = 1;
const LEN: u32 = 2;
const FIXED32: u32 = 5;

fn varint(buf: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        buf.push(v as u8 | 0x80);
        v >>= 7;
    }
    buf.push(v as u8);
}

fn key(buf: &mut Vec<u8>, field: u32, wire: u32) {
    varint(buf, u64::from(field << 3 | wire));
}

/// A `double` field, left out at 0 (and so at −0, which prost's `!= 0.0`
/// also leaves out).
fn double(buf: &mut Vec<u8>, field: u32, v: f64) {
    if v != 0.0 {
        key(buf, field, FIXED64);
        buf.extend_from_slice(&v.to_le_bytes());
    }
}

fn uint(buf: &mut Vec<u8>, field: u32, v: u64) {
    if v != 0 {
        key(buf, field, VARINT);
        varint(buf, v);
    }
}

fn fixed32(buf: &mut Vec<u8>, field: u32, v: u32) {
    if v != 0 {
        key(buf, field, FIXED32);
        buf.extend_from_slice(&v.to_le_bytes());
    }
}

fn string(buf: &mut Vec<u8>, field: u32, s: &str) {
    if !s.is_empty() {
        key(buf, field, LEN);
        varint(buf, s.len() as u64);
        buf.extend_from_slice(s.as_bytes());
    }
}

/// A length-delimited field written by `body`, its length put in front.
fn nested(buf: &mut Vec<u8>, field: u32, body: impl FnOnce(&mut Vec<u8>)) {
    key(buf, field, LEN);
    let start = buf.len();
    body(buf);
    let len = buf.len() - start;
    if len < 0x80 {
        buf.insert(start, len as u8);
    } else {
        let mut prefix = Vec::with_capacity(10);
        varint(&mut prefix, len as u64);
        buf.splice(start..start, prefix);
    }
}

fn timestamp(buf: &mut Vec<u8>, field: u32, ts: Timestamp) {
    nested(buf, field, |b| {
        uint(b, 1, u64::from(ts.sec()));
        uint(b, 2, u64::from(ts.nsec()));
    });
}

/// The identity pose: an empty position, the orientation (0, 0, 0, 1).
fn identity_pose(buf: &mut Vec<u8>, field: u32) {
    nested(buf, field, |b| {
        nested(b, 1, |_| {});
        nested(b, 2, |q| double(q, 4, 1.0));
    });
}

fn color(buf: &mut Vec<u8>, field: u32, c: Rgb) {
    nested(buf, field, |b| {
        for (i, v) in c.iter().enumerate() {
            double(b, i as u32 + 1, f64::from(*v) / 255.0);
        }
        double(b, 4, 1.0);
    });
}

/// A `Point3` (field `field`), its length known: 9 bytes a non-zero coordinate.
fn point3(buf: &mut Vec<u8>, field: u32, p: [f64; 3]) {
    key(buf, field, LEN);
    let len = p.iter().filter(|v| **v != 0.0).count() * 9;
    buf.push(len as u8);
    for (i, v) in p.iter().enumerate() {
        double(buf, i as u32 + 1, *v);
    }
}

/// A `foxglove.SceneUpdate` of one entity (id `id`, in `frame`) holding one
/// line primitive of type `kind` per entry of `lines` (its colour and
/// points): the bytes of prost's encoding of that message, into `buf`
/// (cleared first).
pub(super) fn lines(
    buf: &mut Vec<u8>,
    ts: Timestamp,
    frame: &str,
    id: &str,
    kind: LineType,
    lines: &[(Rgb, &[[f64; 3]])],
) {
    buf.clear();
    nested(buf, 2, |e| {
        timestamp(e, 1, ts);
        string(e, 2, frame);
        string(e, 3, id);
        for (c, points) in lines {
            nested(e, 11, |l| {
                uint(l, 1, kind as u64);
                identity_pose(l, 2);
                double(l, 3, style::LINE_THICKNESS_PX);
                uint(l, 4, 1);
                l.reserve(points.len() * 29);
                for p in points.iter() {
                    point3(l, 5, *p);
                }
                color(l, 6, *c);
            });
        }
    });
}

/// A `foxglove.PointCloud` in `frame` with float32 x, y, z and packed rgba
/// per point: the bytes of prost's encoding of that message, into `buf`
/// (cleared first).
pub(super) fn cloud(
    buf: &mut Vec<u8>,
    ts: Timestamp,
    frame: &str,
    points: impl ExactSizeIterator<Item = ([f32; 3], Rgb)>,
) {
    buf.clear();
    timestamp(buf, 1, ts);
    string(buf, 2, frame);
    identity_pose(buf, 3);
    fixed32(buf, 4, 16);
    for (name, offset, t) in CLOUD_FIELDS {
        nested(buf, 5, |f| {
            string(f, 1, name);
            fixed32(f, 2, offset);
            uint(f, 3, t as u64);
        });
    }
    let len = points.len() * 16;
    if len > 0 {
        key(buf, 6, LEN);
        varint(buf, len as u64);
        buf.reserve(len);
        for (p, c) in points {
            for v in p {
                buf.extend_from_slice(&v.to_le_bytes());
            }
            buf.extend_from_slice(&[c[0], c[1], c[2], 255]);
        }
    }
}

/// The point clouds' fields: name, byte offset, type.
pub(super) const CLOUD_FIELDS: [(&str, u32, NumericType); 7] = [
    ("x", 0, NumericType::Float32),
    ("y", 4, NumericType::Float32),
    ("z", 8, NumericType::Float32),
    ("red", 12, NumericType::Uint8),
    ("green", 13, NumericType::Uint8),
    ("blue", 14, NumericType::Uint8),
    ("alpha", 15, NumericType::Uint8),
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::mcap::messages::{f32_precision, pose, rgb};
    use foxglove::bytes::Bytes;
    use foxglove::messages::{
        LinePrimitive, PackedElementField, Point3, PointCloud, SceneEntity, SceneUpdate,
    };
    use prost::Message;

    /// [`cloud`]'s message built from `foxglove`'s types, as the writer
    /// built it before, for prost to encode: the reference.
    fn prost_cloud(
        ts: Timestamp,
        frame: &str,
        points: impl Iterator<Item = ([f32; 3], Rgb)>,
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

    /// [`lines`]' message built from `foxglove`'s types, as the writer
    /// built it before, for prost to encode: the reference.
    fn prost_lines(
        ts: Timestamp,
        frame: &str,
        id: &str,
        kind: LineType,
        lists: Vec<(Rgb, Vec<Point3>)>,
    ) -> SceneUpdate {
        let lines = lists
            .into_iter()
            .map(|(color, points)| LinePrimitive {
                r#type: kind as i32,
                pose: Some(pose(0.0, 0.0, 0.0)),
                thickness: style::LINE_THICKNESS_PX,
                scale_invariant: true,
                points,
                color: Some(rgb(color)),
                colors: Vec::new(),
                indices: Vec::new(),
            })
            .collect();
        SceneUpdate {
            deletions: Vec::new(),
            entities: vec![SceneEntity {
                timestamp: Some(ts),
                frame_id: frame.into(),
                id: id.into(),
                lines,
                ..Default::default()
            }],
        }
    }

    /// A point at single precision, as the writer sends them.
    fn p3(x: [f64; 3]) -> Point3 {
        let [x, y, z] = f32_precision(x);
        Point3 { x, y, z }
    }

    /// Coordinates of every kind the writer sends: zeros (left out), −0,
    /// f32-precision values, large and tiny ones.
    fn coords(seed: u64, n: usize) -> Vec<[f64; 3]> {
        let mut s = seed;
        let mut next = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            s >> 11
        };
        (0..n)
            .map(|_| {
                let mut c = [0.0; 3];
                for v in &mut c {
                    *v = match next() % 6 {
                        0 => 0.0,
                        1 => -0.0,
                        2 => (next() as f64 / (1u64 << 53) as f64 - 0.5) * 4.0,
                        3 => 1e30 * next() as f64,
                        4 => 1e-30 / (1 + next()) as f64,
                        _ => -((next() % 1000) as f64) * 5e-4,
                    };
                }
                f32_precision(c)
            })
            .collect()
    }

    #[test]
    fn lines_are_prosts_bytes() {
        let mut buf = Vec::new();
        for (seed, (sizes, sec, nsec)) in [
            (vec![], 0, 0),
            (vec![0], 3, 0),
            (vec![1, 2], 0, 999_999_999),
            (vec![300, 7, 0, 2000], 12, 345),
            (vec![5000], u32::MAX, 1),
        ]
        .into_iter()
        .enumerate()
        {
            let ts = Timestamp::new(sec, nsec);
            let lists: Vec<(Rgb, Vec<[f64; 3]>)> = sizes
                .iter()
                .enumerate()
                .map(|(k, &n)| {
                    (
                        [(k * 90) as u8, 255 - k as u8, 0],
                        coords(seed as u64 + k as u64, n),
                    )
                })
                .collect();
            for (frame, id, kind) in [
                ("world", "world/pairs/pressure", LineType::LineList),
                ("", "", LineType::LineList),
                ("xy", "xy/orbits", LineType::LineStrip),
                ("world", "world/orbits", LineType::LineLoop),
            ] {
                let reference = prost_lines(
                    ts,
                    frame,
                    id,
                    kind,
                    lists
                        .iter()
                        .map(|(c, v)| (*c, v.iter().map(|p| p3(*p)).collect()))
                        .collect(),
                )
                .encode_to_vec();
                let borrowed: Vec<(Rgb, &[[f64; 3]])> =
                    lists.iter().map(|(c, v)| (*c, v.as_slice())).collect();
                lines(&mut buf, ts, frame, id, kind, &borrowed);
                assert_eq!(buf, reference, "sizes {sizes:?}, frame {frame:?}");
            }
        }
    }

    #[test]
    fn clouds_are_prosts_bytes() {
        let mut buf = Vec::new();
        for (n, sec, nsec) in [
            (0usize, 0, 0),
            (1, 1, 2),
            (7, 0, 5),
            (150, 4, 999_999_999),
            (9000, 9, 0),
        ] {
            let ts = Timestamp::new(sec, nsec);
            let points: Vec<([f32; 3], Rgb)> = coords(n as u64, n)
                .into_iter()
                .enumerate()
                .map(|(i, c)| (c.map(|v| v as f32), [i as u8, (i * 7) as u8, 3]))
                .collect();
            for frame in ["world", "", "disc_edge_on"] {
                let reference = prost_cloud(ts, frame, points.iter().copied()).encode_to_vec();
                cloud(&mut buf, ts, frame, points.iter().copied());
                assert_eq!(buf, reference, "{n} points, frame {frame:?}");
            }
        }
    }
}
