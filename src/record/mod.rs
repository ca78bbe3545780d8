//! Recorders and read-back. Recorders are [`Observer`]s of a run; the physics
//! core never imports this module.
//!
//! - [`names`]: the entity paths / topics both formats share;
//! - [`style`]: the drawing vocabulary both formats share (colours, radii,
//!   pair brightness, arrow scaling, labels, the recorded parameter list);
//! - [`snapshot`]: what a step looks like, independent of any format, and
//!   which steps are recorded ([`RecordOptions`]);
//! - [`budget`]: the cadence `larson run` chooses by N to keep a file
//!   within a size budget;
//! - [`threaded`]: the writer thread both recorders run on;
//! - [`rerun`] and [`mcap`]: one folder per format, writer and reader;
//! - [`recording`]: a recording read back, for `events`, `inspect` and tests;
//!   `builder` assembles it from what either reader decodes;
//! - [`create`]: the one place that picks a writer from a file's extension.

pub mod budget;
mod builder;
pub mod checkpoint;
pub mod mcap;
pub mod names;
pub mod recording;
pub mod rerun;
pub mod snapshot;
pub mod style;
pub mod threaded;

use std::path::Path;

pub use self::mcap::McapRecorder;
pub use self::rerun::RerunRecorder;
pub use recording::{Inspection, Recording, StepRecord};
pub use snapshot::{RecordOptions, DEFAULT_CHECKPOINT_EVERY};
pub use threaded::ThreadedRecorder;

use crate::error::{Error, Result};
#[cfg(doc)]
use crate::physics::observer::Observer;

crate::choice! {
    /// A recording format, named by its file extension.
    pub enum Format: "recording format" {
        /// Rerun's `.rrd` (`rerun FILE.rrd`).
        Rrd => "rrd",
        /// MCAP with Foxglove's protobuf schemas (Foxglove, Lichtblick, Rerun).
        Mcap => "mcap",
    }
}

impl Format {
    /// The format a file's extension names; an error naming `flag`, the file
    /// and the accepted extensions otherwise.
    pub fn of(flag: &'static str, path: &Path) -> Result<Format> {
        path.extension()
            .and_then(|e| e.to_str())
            .and_then(|e| e.parse().ok())
            .ok_or_else(|| {
                Error::invalid(flag, path.display(), "FILE.rrd (Rerun) or FILE.mcap (MCAP)")
            })
    }
}

/// Opens a recorder for `path`, the format chosen by its extension
/// ([`Format::of`]), writing on its own thread.
pub fn create(path: &Path, label: &str, options: RecordOptions) -> Result<ThreadedRecorder> {
    match Format::of("--out", path)? {
        Format::Rrd => RerunRecorder::create(path, label, options),
        Format::Mcap => McapRecorder::create(path, label, options),
    }
}
