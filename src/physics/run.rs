//! Driving a simulation to its end time: the loop, the recorder calls, the
//! interrupt flag, the energy guard, and the summary.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::physics::objects::Object;
use crate::physics::observer::{Observer, SnapshotsAt};
use crate::physics::params::Params;
use crate::physics::simulation::{Calibration, Simulation};
use crate::physics::timers::StageTimers;
use crate::physics::units;

/// Which cores a run's force evaluations use: the caller's choice, since it
/// knows what else runs beside them (the physics never asks).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Cores {
    /// The gravity beside the neighbours and pair forces, on a second core
    /// ([`crate::partner`], or an idle worker of the thread pool the run is
    /// in). The same bits as one core.
    #[default]
    Two,
    /// Everything on the calling thread: for a caller whose own threads take
    /// the second core (a recorder's writer and the file format's threads:
    /// `larson bench record` measures a partner spinning beside them as a
    /// slower recorded run).
    One,
}

/// Options of the run loop.
#[derive(Default)]
pub struct RunOptions<'a> {
    /// The cores the force evaluations use ([`Cores::Two`] unless the
    /// caller's own threads need the second).
    pub cores: Cores,
    /// Times (t_ff) the run's own step lands on exactly. This changes the
    /// trajectory (a chaotic run then follows another path than the same
    /// parameters without stops), so no command uses it; it is here for a
    /// study that must compare methods at a time. For the state at a time
    /// without changing the run, use [`RunOptions::snapshots`].
    pub stop_times_tff: Vec<f64>,
    /// Snapshots at given times, each taken from a copy of the run that steps
    /// exactly to the time ([`SnapshotsAt`]); the run is not changed.
    pub snapshots: Option<&'a mut SnapshotsAt>,
    /// Abort once |energy-budget residual| exceeds this.
    pub max_energy_error: Option<f64>,
    /// Set from a signal handler: finish the current step and stop.
    pub interrupt: Option<&'a AtomicBool>,
    /// Called after every step (progress display).
    pub on_step: Option<&'a mut dyn FnMut(&Simulation)>,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Ending {
    /// Reached t_end.
    Completed,
    /// Stopped by the interrupt flag.
    Interrupted,
}

/// The end-of-run summary (`larson run --json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// How the run ended.
    pub ending: Ending,
    /// Simulated time reached, t_ff.
    pub time_tff: f64,
    /// Objects (bodies of at least `min_particles`).
    pub object_count: usize,
    /// The largest object's share of the total mass, 0–1.
    pub largest_share: f64,
    /// The objects, most massive first.
    pub objects: Vec<Object>,
    /// Unmerged gas particles.
    pub gas: usize,
    /// Mergers during the run.
    pub mergers: usize,
    /// Final energy-budget residual, relative to |E0|.
    pub energy_budget_residual: f64,
    /// Largest |residual| during the run.
    pub max_energy_budget_residual: f64,
    /// Final |P − P0| / sqrt(M|W0|).
    pub momentum_error: f64,
    /// Final |L − L0| / |L0|.
    pub angular_momentum_error: f64,
    /// Mean interacting partners per body at the end.
    pub mean_neighbours: f64,
    /// Steps taken (with block steps, cycles).
    pub steps: u64,
    /// What block steps did: substeps, body updates, bodies woken (absent
    /// with the global step).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blocks: Option<crate::physics::simulation::BlockCounts>,
    /// Wall time of the run loop, seconds.
    pub wall_secs: f64,
    /// Wall time per stage.
    pub stage_secs: StageTimers,
    /// The parameters.
    pub params: Params,
    /// What the initial configuration realised.
    pub calibration: Calibration,
}

/// Takes every snapshot due before or at the end of the step `sim` is about
/// to take: a copy steps to the time exactly (one shortened step, as a run
/// that stopped there would take), and `sim` is left as it was.
fn snapshots_before_step(
    sim: &Simulation,
    snaps: &mut SnapshotsAt,
    stop: f64,
    t_end: f64,
) -> Result<()> {
    let reach = sim.time() + sim.next_step_size(stop)?;
    while let Some(t) = snaps.next_due() {
        let target = units::tff_to_code(t);
        if target > t_end * (1.0 + 1e-12) || target > reach * (1.0 + 1e-12) {
            break;
        }
        let mut copy = sim.clone();
        while copy.time() < target * (1.0 - 1e-12) {
            copy.step(target)?;
        }
        snaps.keep(&copy);
    }
    Ok(())
}

/// Runs to `params.t_end_tff`, recording every step. The recorder is finished
/// on every path, including errors, before the error is returned.
pub fn run(
    sim: &mut Simulation,
    recorder: &mut dyn Observer,
    mut options: RunOptions,
) -> Result<Summary> {
    let start = Instant::now();
    let shared = sim.shares_cores();
    if options.cores == Cores::One {
        sim.share_cores(false);
    }
    let result = drive(sim, recorder, &mut options);
    sim.share_cores(shared);
    // The last step's energy, if its field was left at the half step.
    sim.synchronise();
    let finished = recorder.finish(sim);
    let (ending, mergers, max_residual) = result?;
    let max_residual = max_residual.max(sim.energy_budget_residual().abs());
    finished?;
    Ok(summarize(
        sim,
        ending,
        mergers,
        max_residual,
        start.elapsed().as_secs_f64(),
    ))
}

fn drive(
    sim: &mut Simulation,
    recorder: &mut dyn Observer,
    options: &mut RunOptions,
) -> Result<(Ending, usize, f64)> {
    let t_end = units::tff_to_code(sim.params().t_end_tff);
    let mut stops: Vec<f64> = options
        .stop_times_tff
        .iter()
        .map(|&t| units::tff_to_code(t))
        .filter(|&t| t > 0.0 && t < t_end)
        .collect();
    stops.push(t_end);
    stops.sort_by(f64::total_cmp);
    if recorder.wants_neighbours() {
        sim.keep_neighbours();
    }
    // Whatever reads every step's energy gets it every step.
    if recorder.wants_neighbours()
        || options.max_energy_error.is_some()
        || options.on_step.is_some()
    {
        sim.keep_synchronised();
    }
    recorder.start(sim)?;
    if let Some(snaps) = options.snapshots.as_deref_mut() {
        while snaps.next_due().is_some_and(|t| t <= 0.0) {
            snaps.keep(sim);
        }
    }
    let mut mergers = 0;
    let mut max_residual: f64 = 0.0;
    let done = |t: f64, target: f64| t >= target * (1.0 - 1e-12);
    for &stop in &stops {
        while !done(sim.time(), stop) {
            if options.interrupt.is_some_and(|f| f.load(Ordering::SeqCst)) {
                return Ok((Ending::Interrupted, mergers, max_residual));
            }
            if let Some(snaps) = options.snapshots.as_deref_mut() {
                snapshots_before_step(sim, snaps, stop, t_end)?;
            }
            sim.step(stop)?;
            mergers += sim
                .events()
                .iter()
                .filter(|e| matches!(e, crate::physics::events::Event::Merge(_)))
                .count();
            let residual = sim.energy_budget_residual().abs();
            max_residual = max_residual.max(residual);
            recorder.record(sim)?;
            if let Some(on_step) = options.on_step.as_mut() {
                on_step(sim);
            }
            if let Some(limit) = options.max_energy_error {
                if residual > limit {
                    return Err(Error::EnergyError {
                        step: sim.step_count(),
                        time_tff: sim.time_tff(),
                        residual,
                        limit,
                    });
                }
            }
        }
    }
    Ok((Ending::Completed, mergers, max_residual))
}

/// The summary of the simulation's current state.
pub(crate) fn summarize(
    sim: &Simulation,
    ending: Ending,
    mergers: usize,
    max_residual: f64,
    wall_secs: f64,
) -> Summary {
    let d = sim.diagnostics();
    Summary {
        ending,
        time_tff: sim.time_tff(),
        object_count: d.object_count,
        largest_share: d.largest_share,
        objects: sim.objects(),
        gas: d.gas,
        mergers,
        energy_budget_residual: d.energy_budget_residual,
        max_energy_budget_residual: max_residual,
        momentum_error: d.momentum_error,
        angular_momentum_error: d.angular_momentum_error,
        mean_neighbours: d.mean_neighbours,
        steps: sim.step_count(),
        wall_secs,
        stage_secs: sim.timers(),
        blocks: sim
            .params()
            .time_steps
            .is_block()
            .then(|| sim.block_counts()),
        params: sim.params().clone(),
        calibration: *sim.calibration(),
    }
}
