//! Recorders observe the simulation; the physics core never imports one.
//! [`Recorder::record`] is called after every step (and once for the initial
//! state), [`Recorder::finish`] on every exit path, errors included.

use crate::error::Result;
use crate::simulation::Simulation;

/// An observer of a run.
pub trait Recorder {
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
impl Recorder for () {
    fn record(&mut self, _sim: &Simulation) -> Result<()> {
        Ok(())
    }
}

/// Several recorders at once (e.g. `.rrd` and `.mcap` from one run).
impl Recorder for Vec<Box<dyn Recorder>> {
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
    pub events: Vec<crate::events::Event>,
}

impl Recorder for EventLog {
    fn record(&mut self, sim: &Simulation) -> Result<()> {
        self.events.extend_from_slice(sim.events());
        Ok(())
    }
}
