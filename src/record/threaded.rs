//! A recorder that writes on its own thread. The simulation thread only
//! copies a [`Snapshot`] of each recorded step and hands it over a bounded
//! channel; a [`SnapshotWriter`] (Rerun or MCAP) turns snapshots into its
//! format on the worker thread. Both formats share this plumbing, so they
//! record the same steps and finish the same way on every exit path.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender};
use std::thread::JoinHandle;

use std::collections::VecDeque;

use super::snapshot::{Cadence, Decision, RecordOptions, RecordedParams, Snapshot};
use crate::analysis::systems::{bound_systems, System, SystemEvent, SystemTracker};
use crate::error::{Error, Result};
use crate::physics::observer::Observer;
use crate::physics::simulation::checkpoint::Checkpoint;
use crate::physics::simulation::Simulation;

/// A format's writer, living on the worker thread.
pub trait SnapshotWriter: Send + 'static {
    /// The parameters and everything static, once, first.
    fn write_static(&mut self, params: &RecordedParams) -> Result<()>;
    /// One recorded step.
    fn write_step(&mut self, snap: &Snapshot) -> Result<()>;
    /// A warning about the whole run, at its last step (in the event log).
    fn write_warning(&mut self, step: u64, time_tff: f64, text: &str) -> Result<()>;
    /// A checkpoint (the full state as JSON, and its checksum) at a step.
    fn write_checkpoint(
        &mut self,
        step: u64,
        time_tff: f64,
        json: &str,
        checksum: u64,
    ) -> Result<()>;
    /// Flushes and closes the file (footer, summary, index).
    fn close(self) -> Result<()>;
}

/// Messages are handed to the worker in batches of this many: one wake-up
/// of the worker (a futex call on each side) per batch rather than per step.
const BATCH: usize = 32;

/// The longest a lossy recorder's close waits for its writer.
const LOSSY_CLOSE: std::time::Duration = std::time::Duration::from_secs(5);

/// Batches in flight before the simulation thread waits for the writer.
const BATCHES_IN_FLIGHT: usize = 4;

enum Message {
    Static(Box<RecordedParams>),
    Step(Box<Snapshot>),
    Warning(u64, f64, String),
    Checkpoint(u64, f64, String),
}

/// Runs a [`SnapshotWriter`] on a worker thread as an [`Observer`].
pub struct ThreadedRecorder {
    path: PathBuf,
    label: String,
    options: RecordOptions,
    sender: Option<SyncSender<Vec<Message>>>,
    /// Messages not yet handed over (at most [`BATCH`]).
    outbox: Vec<Message>,
    /// Snapshots the writer has written, handed back to be refilled.
    returned: Receiver<Box<Snapshot>>,
    worker: Option<JoinHandle<Result<()>>>,
    last_recorded: Option<u64>,
    cadence: Cadence,
    /// The skipped steps since the last recorded one, at most the event window.
    held: VecDeque<Box<Snapshot>>,
    /// The largest |energy-budget residual| of any step, recorded or not.
    max_residual: f64,
    /// Follows the bound systems through every step, recorded or not.
    tracker: SystemTracker,
    /// The step of the last checkpoint written.
    last_checkpoint: Option<u64>,
    /// Its time, t_ff.
    last_checkpoint_tff: Option<f64>,
    /// A stream to a viewer (`--connect`): batches the writer cannot take at
    /// once are dropped (and counted) rather than waited for, and the close
    /// waits for the writer at most [`LOSSY_CLOSE`].
    lossy: bool,
    /// Recorded steps dropped so (`lossy` only).
    dropped: usize,
    /// The state after the previous step and the tracker's then, kept while
    /// checkpoints are written: an event's step is known only once it is
    /// taken, and the checkpoint before it lets a branch replay the event.
    previous: Option<(Checkpoint, SystemTracker)>,
}

impl ThreadedRecorder {
    /// Starts the worker around an open writer.
    pub fn spawn<W: SnapshotWriter>(
        path: &Path,
        label: &str,
        options: RecordOptions,
        mut writer: W,
    ) -> Result<Self> {
        let (sender, receiver) = std::sync::mpsc::sync_channel::<Vec<Message>>(BATCHES_IN_FLIGHT);
        let (give_back, returned) =
            std::sync::mpsc::sync_channel::<Box<Snapshot>>(BATCH * (BATCHES_IN_FLIGHT + 1));
        let worker = std::thread::Builder::new()
            .name("recording-writer".into())
            .spawn(move || {
                let result = receiver.iter().flatten().try_for_each(|m| match m {
                    Message::Static(p) => writer.write_static(&p),
                    Message::Step(s) => {
                        let written = writer.write_step(&s);
                        // Back to the simulation thread for reuse (or dropped when it has enough).
                        let _ = give_back.try_send(s);
                        written
                    }
                    Message::Warning(step, t, text) => writer.write_warning(step, t, &text),
                    Message::Checkpoint(step, t, json) => {
                        let sum = crate::physics::simulation::checkpoint::checksum(&json);
                        writer.write_checkpoint(step, t, &json, sum)
                    }
                });
                // Close even after an error, so the file is complete up to it.
                result.and(writer.close())
            })
            .map_err(|e| Error::Recorder(format!("{}: {e}", path.display())))?;
        Ok(Self {
            path: path.to_path_buf(),
            label: label.to_string(),
            options,
            sender: Some(sender),
            outbox: Vec::with_capacity(BATCH),
            returned,
            worker: Some(worker),
            last_recorded: None,
            cadence: Cadence::new(options),
            held: VecDeque::new(),
            max_residual: 0.0,
            tracker: SystemTracker::default(),
            last_checkpoint: None,
            last_checkpoint_tff: None,
            lossy: false,
            dropped: 0,
            previous: None,
        })
    }

    /// Queues a message; hands the queue over when it is full.
    fn send(&mut self, message: Message) -> Result<()> {
        if self.sender.is_none() {
            return Err(Error::Recorder(format!(
                "{}: already finished",
                self.path.display()
            )));
        }
        self.outbox.push(message);
        if self.outbox.len() >= BATCH {
            self.hand_over()?;
        }
        Ok(())
    }

    /// Hands the queued messages to the worker.
    fn hand_over(&mut self) -> Result<()> {
        let Some(sender) = &self.sender else {
            return Ok(());
        };
        if self.outbox.is_empty() {
            return Ok(());
        }
        let batch = std::mem::replace(&mut self.outbox, Vec::with_capacity(BATCH));
        let sent = if self.lossy {
            match sender.try_send(batch) {
                Err(std::sync::mpsc::TrySendError::Full(batch)) => {
                    self.dropped += batch
                        .iter()
                        .filter(|m| matches!(m, Message::Step(_)))
                        .count();
                    Ok(())
                }
                Err(std::sync::mpsc::TrySendError::Disconnected(_)) => Err(()),
                Ok(()) => Ok(()),
            }
        } else {
            sender.send(batch).map_err(|_| ())
        };
        if sent.is_err() {
            // The worker stopped on an error: report it.
            self.sender = None;
            return self.join();
        }
        Ok(())
    }

    /// Makes this a stream to a viewer: never waits for it (module docs of
    /// `lossy`). Returns self.
    pub fn lossy(mut self) -> Self {
        self.lossy = true;
        self
    }

    /// Recorded steps a lossy recorder dropped because its writer was behind.
    pub fn dropped(&self) -> usize {
        self.dropped
    }

    fn join(&mut self) -> Result<()> {
        if self.lossy {
            // A viewer that went away can hold the writer in its send: wait
            // a little, then leave the thread to the process's exit.
            let started = std::time::Instant::now();
            while self.worker.as_ref().is_some_and(|w| !w.is_finished()) {
                if started.elapsed() > LOSSY_CLOSE {
                    self.worker = None;
                    return Ok(());
                }
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
        }
        match self.worker.take().map(JoinHandle::join) {
            Some(Ok(result)) => result,
            Some(Err(_)) => Err(Error::Recorder(format!(
                "{}: the writer thread panicked",
                self.path.display()
            ))),
            None => Ok(()),
        }
    }

    fn step(
        &mut self,
        sim: &Simulation,
        (systems, system_events): (Vec<System>, Vec<SystemEvent>),
    ) -> Result<()> {
        self.last_recorded = Some(sim.step_count());
        self.held.clear();
        let mut snap = self.snapshot(sim, systems);
        snap.system_events = system_events;
        self.send(Message::Step(snap))
    }

    /// This step's snapshot, in a used one when the writer has handed one back.
    fn snapshot(&mut self, sim: &Simulation, systems: Vec<System>) -> Box<Snapshot> {
        let diagnostics = self.options.force_diagnostics;
        match self.returned.try_recv() {
            Ok(mut snap) => {
                snap.refill(sim, diagnostics, systems);
                snap
            }
            Err(_) => Box::new(Snapshot::with_systems(sim, diagnostics, systems)),
        }
    }

    /// Continues the bound-system tracker of the checkpoint a branch starts
    /// from, so the branch announces only what changes after its start.
    pub fn resume_systems(&mut self, tracker: SystemTracker) {
        self.tracker = tracker;
    }

    /// Sends a checkpoint of a state (with the tracker as it stood then).
    fn send_checkpoint(
        &mut self,
        cp: &Checkpoint,
        tracker: &SystemTracker,
        time_tff: f64,
    ) -> Result<()> {
        let json = super::checkpoint::to_json(cp, tracker)
            .map_err(|e| Error::Recorder(format!("{}: checkpoint: {e}", self.path.display())))?;
        self.last_checkpoint = Some(cp.state.step);
        self.last_checkpoint_tff = Some(time_tff);
        self.send(Message::Checkpoint(cp.state.step, time_tff, json))
    }

    /// The checkpoints of this step, and the state kept for the next.
    ///
    /// Written: at an event step (a merger, a binary or triple that forms or
    /// ends) the state after the step before it, so a branch can replay the
    /// event, and the state after it; every `checkpoint_every`-th step. With
    /// `checkpoint_dt_tff` (a cadenced recording within a budget) either is
    /// written only that long after the last checkpoint or later. The first
    /// and last states are written by `start` and `finish`.
    fn checkpoints(&mut self, sim: &Simulation, event: bool) -> Result<()> {
        let k = self.options.checkpoint_every;
        if k == 0 {
            return Ok(());
        }
        let step = sim.step_count();
        let spacing = self.options.checkpoint_dt_tff.is_some();
        let mut pair = false;
        if event {
            if let Some((cp, tracker)) = self.previous.take() {
                let t = crate::physics::units::code_to_tff(cp.state.time);
                if cp.state.step + 1 == step && self.last_checkpoint != Some(cp.state.step) {
                    // With a spacing, an event's pair is written whole or not at all.
                    if !spacing || self.spaced(t) {
                        self.send_checkpoint(&cp, &tracker, t)?;
                        pair = true;
                    }
                }
            }
        }
        let state = sim.checkpoint();
        let due = if spacing {
            pair || ((event || step.is_multiple_of(k)) && self.spaced(sim.time_tff()))
        } else {
            event || step.is_multiple_of(k)
        };
        if due {
            let tracker = self.tracker.clone();
            self.send_checkpoint(&state, &tracker, sim.time_tff())?;
        }
        self.previous = Some((state, self.tracker.clone()));
        Ok(())
    }

    /// Whether a checkpoint at `t_tff` is far enough from the last one.
    fn spaced(&self, t_tff: f64) -> bool {
        match (self.options.checkpoint_dt_tff, self.last_checkpoint_tff) {
            (Some(dt), Some(last)) => t_tff >= last + dt * (1.0 - 1e-12),
            _ => true,
        }
    }

    /// This step's bound systems, and its changes among them.
    fn system_events(&mut self, sim: &Simulation) -> (Vec<System>, Vec<SystemEvent>) {
        let systems = bound_systems(sim.bodies(), sim.params().object_min_particles());
        let events = self
            .tracker
            .update(sim.bodies(), &systems, sim.step_count(), sim.time_tff());
        (systems, events)
    }
}

impl Observer for ThreadedRecorder {
    fn wants_neighbours(&self) -> bool {
        true
    }

    fn start(&mut self, sim: &Simulation) -> Result<()> {
        let params = RecordedParams::of(&self.label, sim);
        self.send(Message::Static(Box::new(params)))?;
        // At once, not with the first batch: a file killed early still holds them.
        self.hand_over()?;
        let system_events = self.system_events(sim);
        self.cadence.decide(
            sim.step_count(),
            sim.time_tff(),
            !sim.events().is_empty() || !system_events.1.is_empty(),
        );
        self.step(sim, system_events)?;
        if self.options.checkpoint_every > 0 {
            let (state, tracker) = (sim.checkpoint(), self.tracker.clone());
            self.send_checkpoint(&state, &tracker, sim.time_tff())?;
            self.previous = Some((state, tracker));
        }
        Ok(())
    }

    fn record(&mut self, sim: &Simulation) -> Result<()> {
        let residual = sim.diagnostics().energy_budget_residual.abs();
        if residual.is_finite() {
            self.max_residual = self.max_residual.max(residual);
        }
        let system_events = self.system_events(sim);
        let event = !sim.events().is_empty() || !system_events.1.is_empty();
        self.checkpoints(sim, event)?;
        let decision = self.cadence.decide(sim.step_count(), sim.time_tff(), event);
        match decision {
            Decision::Record => self.step(sim, system_events),
            Decision::RecordWithHeld => {
                while let Some(held) = self.held.pop_front() {
                    self.send(Message::Step(held))?;
                }
                self.step(sim, system_events)
            }
            Decision::Hold => {
                let oldest = if self.held.len() == self.cadence.window() {
                    // The oldest held step leaves the window: its buffers hold this one.
                    self.held.pop_front()
                } else {
                    None
                };
                let snap = match oldest {
                    Some(mut old) => {
                        old.refill(sim, self.options.force_diagnostics, system_events.0);
                        old
                    }
                    None => self.snapshot(sim, system_events.0),
                };
                self.held.push_back(snap);
                Ok(())
            }
            Decision::Skip => Ok(()),
        }
    }

    /// Records the final step if it was skipped (and finite), then closes the file.
    fn finish(&mut self, sim: &Simulation) -> Result<()> {
        if self.sender.is_none() && self.worker.is_none() {
            return Ok(());
        }
        // The final state is recorded if it was skipped, unless it is the
        // non-finite state that stopped the run: nothing non-finite is recorded.
        let last = if self.sender.is_some()
            && self.last_recorded != Some(sim.step_count())
            && sim.is_finite()
        {
            self.step(
                sim,
                (
                    bound_systems(sim.bodies(), sim.params().object_min_particles()),
                    Vec::new(),
                ),
            )
        } else {
            Ok(())
        };
        // The last state is a checkpoint too, so a branch can start at the end.
        let last = match last {
            Ok(())
                if self.sender.is_some()
                    && self.options.checkpoint_every > 0
                    && self.last_checkpoint != Some(sim.step_count())
                    && sim.is_finite() =>
            {
                let (state, tracker) = (sim.checkpoint(), self.tracker.clone());
                self.send_checkpoint(&state, &tracker, sim.time_tff())
            }
            other => other,
        };
        // A tolerance that is shown is kept, or the recording says it was not.
        let tolerance = sim.params().tolerance;
        let warned = if last.is_ok() && self.sender.is_some() && self.max_residual > tolerance {
            let text = format!(
                "the energy-budget residual reached {:.2e}, above the tolerance {tolerance:.0e}: with gas the tolerance chooses the integrator, not the step, and the residual falls with --eta",
                self.max_residual
            );
            self.send(Message::Warning(sim.step_count(), sim.time_tff(), text))
        } else {
            Ok(())
        };
        // A stream that dropped steps says so in its own event log.
        let warned = match warned {
            Ok(()) if self.lossy && self.dropped > 0 && self.sender.is_some() => {
                let text = format!(
                    "the viewer fell behind: {} recorded steps were not streamed (a file given with --out holds every step)",
                    self.dropped
                );
                self.send(Message::Warning(sim.step_count(), sim.time_tff(), text))
            }
            other => other,
        };
        let handed = self.hand_over();
        self.sender = None; // closes the channel: the worker drains it and closes the file
        let joined = self.join();
        last.and(warned).and(handed).and(joined)
    }
}

impl Drop for ThreadedRecorder {
    fn drop(&mut self) {
        // What was queued still reaches the file.
        let _ = self.hand_over();
        self.sender = None;
        let _ = self.join();
    }
}
