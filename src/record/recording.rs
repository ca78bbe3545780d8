//! A recording read back, whatever its format: the parameters, every recorded
//! step's bodies, and the events. Used by `larson events`, `larson inspect`
//! and the tests.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::snapshot::{BodyView, RecordedParams};
use crate::error::{Error, Result};
use crate::physics::events::Event;

/// One recorded step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    /// Step.
    pub step: u64,
    /// Simulated time, t_ff.
    pub time_tff: f64,
    /// Unmerged gas particles drawn.
    pub gas: usize,
    /// Their positions, as recorded (f32 precision).
    #[serde(default)]
    pub gas_positions: Vec<[f64; 3]>,
    /// Merged bodies drawn (2 or more particles), with radii.
    pub bodies: Vec<BodyView>,
    /// Objects (bodies of at least `min_particles`), as the run counted them.
    pub object_count: usize,
    /// The largest object's share of the mass, as the run computed it.
    pub largest_share: f64,
    /// The bound systems among the objects, as the recorder found them from
    /// the run's full state (empty in recordings made before they were
    /// recorded).
    #[serde(default)]
    pub systems: Vec<crate::analysis::systems::System>,
}

/// A recording read back: its steps, its events, and what it holds at a
/// time or a step.
///
/// Find where the first object formed and what the recording holds there:
///
/// ```
/// use larson::{Event, InitialConditions, RecordOptions, Recording, RunOptions, Scene, Simulation};
///
/// # let dir = tempfile::tempdir()?;
/// # let path = dir.path().join("fig3.mcap");
/// # let (scene, seed) = Scene::find("fig3")?;
/// # let mut params = scene.params(seed);
/// # params.t_end_tff = 1.8;
/// # let mut sim = Simulation::new(params, InitialConditions::Sphere)?;
/// # let mut rec = larson::create_recorder(&path, "fig3", RecordOptions::default())?;
/// # larson::run(&mut sim, &mut rec, RunOptions::default())?;
/// let rec = Recording::open(&path)?; // a `.rrd` or an `.mcap`, told by its first bytes
/// let formed = rec
///     .events
///     .iter()
///     .find_map(|e| match e {
///         Event::Formed(f) => Some(f),
///         Event::Merge(_) => None,
///     })
///     .expect("an object forms by 1.8 t_ff");
/// let there = rec.inspect_step(formed.step)?;
/// assert!(there.object_count >= 1);
/// // The step before it holds one object fewer.
/// let before = rec.inspect_step(formed.step - 1)?;
/// assert_eq!(before.object_count + 1, there.object_count);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recording {
    /// The file.
    pub path: PathBuf,
    /// The parameters and calibration, if the recording holds them.
    pub params: Option<RecordedParams>,
    /// Recorded steps in order.
    pub steps: Vec<StepRecord>,
    /// Events in order.
    pub events: Vec<Event>,
    /// False when the file ends without its footer (a killed run); what it
    /// held up to the break is still here.
    pub complete: bool,
    /// What is wrong with an incomplete recording (truncated, corrupted).
    pub problem: Option<String>,
    /// Warnings the run recorded about itself (an energy-budget residual
    /// above the tolerance), in order.
    #[serde(default)]
    pub warnings: Vec<String>,
    /// Binaries formed and disrupted and triples formed, in order (empty in
    /// recordings made before they were logged).
    #[serde(default)]
    pub system_events: Vec<crate::analysis::systems::SystemEvent>,
    /// The checkpoints it holds, in step order (`run --from`).
    #[serde(default)]
    pub checkpoints: Vec<CheckpointRecord>,
}

/// One recorded checkpoint, as stored: read into a state only when its
/// checksum holds ([`Recording::checkpoint_at`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CheckpointRecord {
    /// Step.
    pub step: u64,
    /// Time, t_ff.
    pub time_tff: f64,
    /// The state as JSON.
    pub json: String,
    /// Its recorded checksum (FNV-1a 64 of the JSON).
    pub checksum: u64,
}

/// The objects at a time, for `larson inspect`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Inspection {
    /// Requested time, t_ff.
    pub requested_tff: f64,
    /// The step shown: the last recorded at or before the requested time.
    pub step: u64,
    /// Its time, t_ff.
    pub time_tff: f64,
    /// Object count.
    pub object_count: usize,
    /// Largest object's share.
    pub largest_share: f64,
    /// The objects, most massive first.
    pub objects: Vec<BodyView>,
    /// Unmerged gas particles.
    pub gas: usize,
    /// Every merged body (including those below `min_particles`).
    pub merged_bodies: usize,
    /// The recorded parameters.
    pub params: Option<RecordedParams>,
    /// False when the recording was truncated.
    pub complete: bool,
    /// The warnings the run recorded about itself.
    pub warnings: Vec<String>,
    /// The bound systems among the objects at the step (members, a, e,
    /// period, mass ratio, level, stability); empty in older recordings.
    pub systems: Vec<crate::analysis::systems::System>,
    /// The checkpoint a branch at the requested time would start from
    /// (`larson run --from FILE --at T`): its step and time; `None` when
    /// the recording holds none at or before it.
    pub checkpoint: Option<(u64, f64)>,
}

impl Recording {
    /// The last checkpoint at or before `t_tff`, read back and checked: its
    /// checksum must hold and it must parse. At exactly an event's time (as
    /// `larson events` prints it), the checkpoint of the step before the
    /// event, so a branch there replays the event. Refused, naming what is there,
    /// when there is none (no checkpoints, or `t_tff` before the first).
    pub fn checkpoint_at(
        &self,
        t_tff: f64,
    ) -> Result<(u64, super::checkpoint::RecordedCheckpoint)> {
        use crate::physics::simulation::checkpoint::checksum;
        let fail = |message: String| Error::Recording {
            path: self.path.clone(),
            message,
        };
        let (Some(first), Some(last)) = (self.checkpoints.first(), self.checkpoints.last()) else {
            return Err(fail(
                "holds no checkpoint to branch from (recorded with --checkpoint-every 0, or before checkpoints were recorded)".into(),
            ));
        };
        if !t_tff.is_finite() || t_tff < first.time_tff {
            return Err(Error::invalid(
                "--at",
                t_tff,
                format!(
                    "a time at or after the first checkpoint, t = {} t_ff (step {}); the last is at t = {} t_ff (step {})",
                    first.time_tff, first.step, last.time_tff, last.step
                ),
            ));
        }
        let end = self.steps.last().map_or(last.time_tff, |s| s.time_tff);
        if t_tff > end * (1.0 + 1e-12) {
            return Err(Error::invalid(
                "--at",
                t_tff,
                format!("a time within the recording, which ends at t = {end} t_ff"),
            ));
        }
        let c = self.branch_checkpoint(t_tff).unwrap_or(first);
        if checksum(&c.json) != c.checksum {
            return Err(fail(format!(
                "the checkpoint at step {} fails its checksum (the file is damaged): refused",
                c.step
            )));
        }
        let cp = serde_json::from_str(&c.json).map_err(|e| {
            fail(format!(
                "the checkpoint at step {} does not parse: {e}",
                c.step
            ))
        })?;
        Ok((c.step, cp))
    }

    /// The checkpoint a branch at `t_tff` starts from: the last at or before
    /// it, except at exactly an event's time (as `larson events` prints it),
    /// where it is the checkpoint of the step before the event (when the
    /// recording has one), so the branch replays the event rather than
    /// starting from the state it left.
    fn branch_checkpoint(&self, t_tff: f64) -> Option<&CheckpointRecord> {
        let c = self
            .checkpoints
            .iter()
            .rev()
            .find(|c| c.time_tff <= t_tff)?;
        let event_at = |step: u64| {
            self.events
                .iter()
                .any(|e| e.step() == step && e.time_tff() == t_tff)
                || self
                    .system_events
                    .iter()
                    .any(|e| e.step == step && e.time_tff == t_tff)
        };
        if c.time_tff == t_tff && event_at(c.step) {
            if let Some(before) = self.checkpoints.iter().rev().find(|b| b.step + 1 == c.step) {
                return Some(before);
            }
        }
        Some(c)
    }

    /// Opens a `.rrd` or `.mcap` recording, chosen by its first bytes.
    pub fn open(path: &Path) -> Result<Self> {
        let fail = |message: String| Error::Recording {
            path: path.to_path_buf(),
            message,
        };
        // A FIFO or a device would block the open, or never end: a recording
        // is a regular file.
        if std::fs::metadata(path).is_ok_and(|m| !m.is_file()) {
            return Err(fail(
                "not a regular file (a recording is a .rrd or .mcap file, not a FIFO, device or folder)"
                    .into(),
            ));
        }
        let mut head = [0u8; 8];
        {
            use std::io::Read;
            let mut f = std::fs::File::open(path).map_err(|e| fail(format!("cannot open: {e}")))?;
            let n = f
                .read(&mut head)
                .map_err(|e| fail(format!("cannot read: {e}")))?;
            if n < 4 {
                return Err(fail(format!(
                    "{n} bytes: too short to be a recording (.rrd or .mcap)"
                )));
            }
        }
        let mut rec = if head.starts_with(b"RRF") || head.starts_with(b"RRIO") {
            super::rerun::reader::read(path)?
        } else if head.starts_with(super::mcap::reader::MAGIC) {
            super::mcap::reader::read(path)?
        } else {
            return Err(fail(
                "not a recording: accepted are Rerun .rrd files and MCAP files written by larson"
                    .into(),
            ));
        };
        rec.steps.sort_by_key(|s| s.step);
        if rec.steps.is_empty() {
            return Err(fail(match &rec.problem {
                Some(p) => format!("holds no readable step: {p}"),
                None => "holds no recorded steps (is it a larson recording?)".into(),
            }));
        }
        Ok(rec)
    }

    /// The fewest particles of an object in the run
    /// ([`crate::Params::object_min_particles`]; 3 if the parameters are missing).
    pub fn min_particles(&self) -> u32 {
        self.params
            .as_ref()
            .map_or(3, |p| p.params.object_min_particles())
    }

    /// The last step recorded at or before `t_tff` (with 1e-9 slack).
    pub fn at(&self, t_tff: f64) -> Result<&StepRecord> {
        let (first, last) = (&self.steps[0], &self.steps[self.steps.len() - 1]);
        let slack = 1e-9;
        if !t_tff.is_finite() || t_tff < first.time_tff - slack || t_tff > last.time_tff + slack {
            return Err(Error::invalid(
                "--at",
                t_tff,
                format!(
                    "a time within the recording, {:.4} to {:.4} t_ff",
                    first.time_tff, last.time_tff
                ),
            ));
        }
        let i = self.steps.partition_point(|s| s.time_tff <= t_tff + slack);
        Ok(&self.steps[i.max(1) - 1])
    }

    /// The recorded step numbered `step` (as `larson events` prints it); an
    /// error naming the nearest recorded steps when the cadence left it out.
    pub fn step(&self, step: u64) -> Result<&StepRecord> {
        let i = self.steps.partition_point(|s| s.step < step);
        if let Some(s) = self.steps.get(i).filter(|s| s.step == step) {
            return Ok(s);
        }
        let before = i.checked_sub(1).map(|k| self.steps[k].step);
        let after = self.steps.get(i).map(|s| s.step);
        let near = match (before, after) {
            (Some(b), Some(a)) => format!("the nearest recorded are {b} and {a}"),
            (Some(b), None) => format!("the last recorded is {b}"),
            (None, Some(a)) => format!("the first recorded is {a}"),
            (None, None) => "none is recorded".into(),
        };
        Err(Error::invalid(
            "--step",
            step,
            format!("a recorded step ({near}; a cadence such as --log-every records only some)"),
        ))
    }

    /// The objects at `t_tff` (the last recorded step at or before it).
    pub fn inspect(&self, t_tff: f64) -> Result<Inspection> {
        let s = self.at(t_tff)?;
        self.inspection(s, t_tff)
    }

    /// The objects at recorded step `step`.
    pub fn inspect_step(&self, step: u64) -> Result<Inspection> {
        let s = self.step(step)?;
        self.inspection(s, s.time_tff)
    }

    fn inspection(&self, s: &StepRecord, t_tff: f64) -> Result<Inspection> {
        let min = self.min_particles();
        let mut objects: Vec<BodyView> = s
            .bodies
            .iter()
            .filter(|b| b.particles >= min)
            .cloned()
            .collect();
        objects.sort_by(|a, b| b.mass_share.total_cmp(&a.mass_share).then(a.id.cmp(&b.id)));
        Ok(Inspection {
            requested_tff: t_tff,
            step: s.step,
            time_tff: s.time_tff,
            object_count: s.object_count,
            largest_share: s.largest_share,
            objects,
            gas: s.gas,
            merged_bodies: s.bodies.len(),
            params: self.params.clone(),
            complete: self.complete,
            warnings: self.warnings.clone(),
            systems: s.systems.clone(),
            checkpoint: self.branch_checkpoint(t_tff).map(|c| (c.step, c.time_tff)),
        })
    }
}
