//! The MCAP recorder: the same steps and names as the `.rrd`, as Foxglove's
//! well-known protobuf schemas, so Foxglove, Lichtblick and Rerun's MCAP
//! importer show the file without plugins.
//!
//! Encoding: Foxglove's protobuf schemas for the bulky content (point
//! clouds, scene updates, logs) — measured on a comparable scene about 2.8×
//! smaller and 8× faster to write than hand-written JSON schemas — and JSON
//! for the two small per-step messages scripts read (`plots`, `summary`),
//! which Foxglove's Plot panel reads by path (`/plots.energy.kinetic`). The
//! point clouds and line lists, most of the bytes, are encoded by
//! `proto` (prost's bytes, without its intermediate messages); the bodies,
//! logs and transforms by the `foxglove` crate's types.
//!
//! Topics are the entity paths of [`crate::record::names`]. Log time is simulated
//! time with one "second" per free-fall time (as the `.rrd`'s `t_ff`
//! timeline). Frames: `world` for 3D, `xy`, `xz`, `disc_edge_on` and
//! `disc_face_on` for the projections, whose points are (a, b, 0). Chunked,
//! zstd-compressed (level 1, 4 MiB chunks), with summary, indexes and CRCs.
//!
//! - `writer`: the worker that writes a snapshot's messages;
//! - [`messages`]: the messages and their builders;
//! - `proto`: the point clouds and line lists as protobuf bytes;
//! - [`reader`]: reading an `.mcap` back.

pub mod messages;
mod proto;
pub mod reader;
mod writer;

use std::path::Path;

pub use messages::{Energies, SummaryMessage};

use crate::error::Result;
use crate::record::snapshot::RecordOptions;
use crate::record::threaded::ThreadedRecorder;
use writer::Writer;

/// Writes `.mcap` recordings.
pub struct McapRecorder;

impl McapRecorder {
    /// Opens `path` for writing (replacing it) and starts the worker.
    pub fn create(path: &Path, label: &str, options: RecordOptions) -> Result<ThreadedRecorder> {
        let writer = Writer::open(path, options.force_diagnostics)?;
        ThreadedRecorder::spawn(path, label, options, writer)
    }
}
