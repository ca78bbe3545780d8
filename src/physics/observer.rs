//! Recorders observe the simulation; the physics core never imports one.
//! [`Observer::record`] is called after every step (and once for the initial
//! state), [`Observer::finish`] on every exit path, errors included.

use crate::error::Result;
use crate::physics::simulation::Simulation;

/// An observer of a run.
pub trait Observer {
    /// Called once before the first step, with the initial state.
    fn start(&mut self, sim: &Simulation) -> Result<()> {
        let _ = sim;
        Ok(())
    }

    /// Called after each step; `sim.events()` holds the step's events.
    fn record(&mut self, sim: &Simulation) -> Result<()>;

    /// Called once at the end, whether the run finished, failed or was interrupted.
    fn finish(&mut self, sim: &Simulation) -> Result<()> {
        let _ = sim;
        Ok(())
    }
}

/// The no-op recorder.
impl Observer for () {
    fn record(&mut self, _sim: &Simulation) -> Result<()> {
        Ok(())
    }
}

/// Several recorders at once (e.g. `.rrd` and `.mcap` from one run).
impl Observer for Vec<Box<dyn Observer>> {
    fn start(&mut self, sim: &Simulation) -> Result<()> {
        self.iter_mut().try_for_each(|r| r.start(sim))
    }

    fn record(&mut self, sim: &Simulation) -> Result<()> {
        self.iter_mut().try_for_each(|r| r.record(sim))
    }

    /// Finishes every recorder even if one fails; reports the first failure.
    fn finish(&mut self, sim: &Simulation) -> Result<()> {
        let mut first = Ok(());
        for r in self.iter_mut() {
            let res = r.finish(sim);
            if first.is_ok() {
                first = res;
            }
        }
        first
    }
}

/// Collects every event; useful in tests and for the summary.
#[derive(Debug, Default, Clone)]
pub struct EventLog {
    /// The events in order.
    pub events: Vec<crate::physics::events::Event>,
}

impl Observer for EventLog {
    fn record(&mut self, sim: &Simulation) -> Result<()> {
        self.events.extend_from_slice(sim.events());
        Ok(())
    }
}

/// Keeps a copy of the bodies at each of the given times (t_ff); pass the same
/// times as [`crate::physics::run::RunOptions::stop_times_tff`] so the run lands on them.
#[derive(Debug, Default, Clone)]
pub struct SnapshotsAt {
    /// The times wanted, t_ff.
    pub times_tff: Vec<f64>,
    /// (time in t_ff, bodies) for each time reached, in order.
    pub taken: Vec<(f64, crate::physics::bodies::Bodies)>,
}

impl SnapshotsAt {
    /// Wants the bodies at these times.
    pub fn new(times_tff: &[f64]) -> Self {
        Self {
            times_tff: times_tff.to_vec(),
            taken: Vec::new(),
        }
    }

    fn take(&mut self, sim: &Simulation) {
        let t = sim.time_tff();
        let due = self
            .times_tff
            .iter()
            .any(|&w| (w - t).abs() <= 1e-9 * w.max(1.0));
        if due
            && self
                .taken
                .last()
                .is_none_or(|(last, _)| (last - t).abs() > 1e-12)
        {
            self.taken.push((t, sim.bodies().clone()));
        }
    }
}

impl Observer for SnapshotsAt {
    fn start(&mut self, sim: &Simulation) -> Result<()> {
        self.take(sim);
        Ok(())
    }

    fn record(&mut self, sim: &Simulation) -> Result<()> {
        self.take(sim);
        Ok(())
    }
}
