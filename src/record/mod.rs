//! Recorders and read-back. The physics core never imports this module.
//!
//! - [`paths`]: the entity paths / topics both formats share;
//! - [`snapshot`]: what a step looks like, independent of any format;
//! - [`rrd`]: the Rerun recorder; [`read_rrd`]: reading `.rrd` back;
//! - [`recording`]: a recording read back, for `events`, `inspect` and tests.

pub mod mcap_writer;
pub mod paths;
pub mod precision_rrd;
pub mod read_mcap;
pub mod read_rrd;
pub mod recording;
pub mod rrd;
pub mod rrd_writer;
pub mod snapshot;
pub mod threaded;

pub use mcap_writer::McapRecorder;
pub use recording::{Inspection, Recording, StepRecord};
pub use rrd::RerunRecorder;
pub use snapshot::RecordOptions;
pub use threaded::ThreadedRecorder;
