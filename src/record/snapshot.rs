//! What a recorder draws for one step, built from the simulation without any
//! recording library, so the Rerun and MCAP recorders show the same thing.
//!
//! The colours, radii and scales are [`super::style`]'s.

use serde::{Deserialize, Serialize};

use super::style;
use crate::analysis::disc::{self, Disc};
use crate::analysis::systems::{bound_systems, System, SystemEvent};
use crate::physics::diagnostics::Diagnostics;
use crate::physics::events::Event;
use crate::physics::simulation::Simulation;

/// A merged body as drawn.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BodyView {
    /// Stable id.
    pub id: u32,
    /// Particles it holds.
    pub particles: u32,
    /// Share of the total mass.
    pub mass_share: f64,
    /// Position.
    pub position: [f64; 3],
    /// Drawn radius, [`style::body_radius`].
    pub radius: f64,
}

/// A neighbour pair as drawn (its ends on the [`style::DRAWN_QUANTUM`] grid).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairView {
    /// One end.
    pub a: [f64; 3],
    /// The other end.
    pub b: [f64; 3],
    /// True while viscosity acts (the pair approaches).
    pub viscous: bool,
    /// Pressure + viscous force magnitude.
    pub force: f64,
}

/// Everything drawn for a step.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// Step.
    pub step: u64,
    /// Time, t_ff.
    pub time_tff: f64,
    /// Gas positions.
    pub gas: Vec<[f64; 3]>,
    /// Gas colours (RGB) by local density.
    pub gas_colors: Vec<[u8; 3]>,
    /// Merged bodies, by id.
    pub bodies: Vec<BodyView>,
    /// Neighbour pairs (empty without force diagnostics).
    pub pairs: Vec<PairView>,
    /// Arrow origins (all bodies) and the three scaled acceleration fields.
    pub arrows: Option<Arrows>,
    /// The disc around the largest body.
    pub disc: Option<Disc>,
    /// The step's diagnostics.
    pub diagnostics: Diagnostics,
    /// The step's events.
    pub events: Vec<Event>,
    /// The bound systems among the objects (`analysis::systems`).
    pub systems: Vec<System>,
    /// Binaries formed or disrupted and triples formed at this step (set by
    /// the recorder, which follows every step).
    pub system_events: Vec<SystemEvent>,
}

/// Per-body acceleration arrows, lengths log-scaled, origins and vectors on
/// the [`style::DRAWN_QUANTUM`] grid.
#[derive(Debug, Clone)]
pub struct Arrows {
    /// Origins.
    pub origins: Vec<[f64; 3]>,
    /// Gravity.
    pub gravity: Vec<[f64; 3]>,
    /// Pressure.
    pub pressure: Vec<[f64; 3]>,
    /// Viscosity.
    pub viscosity: Vec<[f64; 3]>,
}

impl Snapshot {
    /// Builds the snapshot; `force_diagnostics` adds pairs and arrows.
    pub fn of(sim: &Simulation, force_diagnostics: bool) -> Self {
        let systems = bound_systems(sim.bodies(), sim.params().object_min_particles());
        Self::with_systems(sim, force_diagnostics, systems)
    }

    /// [`Snapshot::of`] with the step's bound systems found already.
    pub fn with_systems(sim: &Simulation, force_diagnostics: bool, systems: Vec<System>) -> Self {
        let mut snap = Self {
            step: 0,
            time_tff: 0.0,
            gas: Vec::new(),
            gas_colors: Vec::new(),
            bodies: Vec::new(),
            pairs: Vec::new(),
            arrows: None,
            disc: None,
            diagnostics: sim.diagnostics().clone(),
            events: Vec::new(),
            systems: Vec::new(),
            system_events: Vec::new(),
        };
        snap.refill(sim, force_diagnostics, systems);
        snap
    }

    /// Makes this snapshot the one [`Snapshot::with_systems`] would build,
    /// reusing its buffers: the recorder hands the writer's used snapshots
    /// back to the simulation thread, so a step allocates nothing.
    pub(crate) fn refill(
        &mut self,
        sim: &Simulation,
        force_diagnostics: bool,
        systems: Vec<System>,
    ) {
        let b = sim.bodies();
        let field = sim.field();
        let total = b.total_mass();
        self.step = sim.step_count();
        self.time_tff = sim.time_tff();
        self.gas.clear();
        self.gas_colors.clear();
        self.bodies.clear();
        for i in 0..b.len() {
            if b.particles[i] == 1 {
                self.gas.push(b.pos[i].to_array());
                let d = field.state.nearest.get(i).copied().unwrap_or(f64::INFINITY);
                let rho = b.mass[i] / (4.0 / 3.0 * std::f64::consts::PI * d.powi(3));
                self.gas_colors.push(style::density_color(rho));
            } else {
                self.bodies.push(BodyView {
                    id: b.id[i],
                    particles: b.particles[i],
                    mass_share: b.mass[i] / total,
                    position: b.pos[i].to_array(),
                    radius: style::body_radius(b.particles[i]),
                });
            }
        }
        self.pairs.clear();
        if force_diagnostics {
            self.pairs
                .extend(field.state.pair_forces.iter().map(|p| PairView {
                    a: style::drawn3(b.pos[p.i as usize].to_array()),
                    b: style::drawn3(b.pos[p.j as usize].to_array()),
                    viscous: p.viscosity > 0.0,
                    force: p.pressure + p.viscosity,
                }));
            let arrows = self.arrows.get_or_insert_with(|| Arrows {
                origins: Vec::new(),
                gravity: Vec::new(),
                pressure: Vec::new(),
                viscosity: Vec::new(),
            });
            let drawn = |to: &mut Vec<[f64; 3]>, a: &[glam::DVec3]| {
                to.clear();
                to.extend(a.iter().map(|&a| style::drawn3(style::arrow(a))));
            };
            arrows.origins.clear();
            arrows
                .origins
                .extend(b.pos.iter().map(|x| style::drawn3(x.to_array())));
            drawn(&mut arrows.gravity, &field.state.gravity);
            drawn(&mut arrows.pressure, &field.state.pressure);
            drawn(&mut arrows.viscosity, &field.state.viscosity);
        } else {
            self.arrows = None;
        }
        self.disc = disc::analyse(b, disc::DISC_RADIUS);
        self.diagnostics.clone_from(sim.diagnostics());
        self.events.clear();
        self.events.extend_from_slice(sim.events());
        self.systems = systems;
        self.system_events.clear();
    }
}

/// The scene parameters and calibration, as stored in a recording.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecordedParams {
    /// Scene name or "custom" / the IC file.
    pub label: String,
    /// The crate version that wrote the recording.
    pub larson_version: String,
    /// Every parameter.
    pub params: crate::physics::params::Params,
    /// What the initial configuration realised (α, β, C, neighbours).
    pub calibration: crate::physics::simulation::Calibration,
}

impl RecordedParams {
    /// From a simulation.
    pub fn of(label: &str, sim: &Simulation) -> Self {
        Self {
            label: label.to_string(),
            larson_version: env!("CARGO_PKG_VERSION").to_string(),
            params: sim.params().clone(),
            calibration: *sim.calibration(),
        }
    }
}

/// Options shared by the recorders: what is drawn, and which steps are recorded.
///
/// The cadence: every step by default; every K-th step (`log_every`), or the
/// first step at or past each multiple of `log_dt_tff` t_ff, for long runs
/// (`larson run` chooses one by N when given neither: [`super::budget`]).
/// Whatever the cadence, the first and the last step and every step with an
/// event are recorded, and with `event_window` = K also the K steps before and
/// the K steps after each event step, so a fragmentation event can be stepped
/// through step by step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordOptions {
    /// Record every K-th step. Default 1 (every step).
    pub log_every: u64,
    /// Record the first step at or past each multiple of this simulated time,
    /// t_ff, instead of every K-th step. Default none.
    pub log_dt_tff: Option<f64>,
    /// Steps recorded on each side of an event step. Default 0.
    pub event_window: u64,
    /// Record neighbour pairs and acceleration arrows. Default true.
    pub force_diagnostics: bool,
    /// Write the run's full state (a checkpoint to branch from) at every
    /// step with an event and every K steps otherwise, and at the first and
    /// last step; 0: none. Default [`DEFAULT_CHECKPOINT_EVERY`].
    pub checkpoint_every: u64,
    /// The least time between two checkpoints, t_ff (an event's pair, the
    /// state before it and after it, counts as one): checkpoints sooner
    /// are not written. Default none (every one); `larson run` sets it with
    /// the cadence it chooses by N ([`super::budget`]).
    pub checkpoint_dt_tff: Option<f64>,
}

/// Steps between checkpoints when no event comes sooner. fig2 at N = 150
/// writes 51 (its event steps, every 1 000th step, the first and the last):
/// 3.2 MB of JSON, 2.2 MB in the `.rrd` and 1.4 MB in the `.mcap`, beside a
/// 76 MB every-step `.rrd` (docs/recordings.md).
pub const DEFAULT_CHECKPOINT_EVERY: u64 = 1000;

impl Default for RecordOptions {
    fn default() -> Self {
        Self {
            log_every: 1,
            log_dt_tff: None,
            event_window: 0,
            force_diagnostics: true,
            checkpoint_every: DEFAULT_CHECKPOINT_EVERY,
            checkpoint_dt_tff: None,
        }
    }
}

impl RecordOptions {
    /// Every step, all content.
    pub fn every_step() -> Self {
        Self::default()
    }

    /// Refuses a cadence that is not one: names the flag and what it accepts.
    pub fn validate(&self) -> crate::Result<()> {
        if self.log_every < 1 {
            return Err(crate::Error::invalid(
                "--log-every",
                self.log_every,
                "an integer >= 1",
            ));
        }
        for (name, dt) in [
            ("--log-dt", self.log_dt_tff),
            ("the checkpoint spacing", self.checkpoint_dt_tff),
        ] {
            if let Some(dt) = dt.filter(|dt| !(*dt > 0.0 && dt.is_finite())) {
                return Err(crate::Error::invalid(
                    name,
                    dt,
                    "a finite time > 0 (free-fall times)",
                ));
            }
        }
        if self.event_window > 100_000 {
            return Err(crate::Error::invalid(
                "--event-window",
                self.event_window,
                "an integer from 0 to 100000",
            ));
        }
        Ok(())
    }
}

/// Which steps a recorder writes (the state of [`RecordOptions`]' cadence).
#[derive(Debug, Clone)]
pub struct Cadence {
    options: RecordOptions,
    /// The next cadence time, t_ff (with `log_dt_tff`).
    next_tff: f64,
    /// Steps still to record after the last event step.
    after: u64,
}

/// What to do with a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Decision {
    /// Record it.
    Record,
    /// Record it, after the held steps before it (an event step).
    RecordWithHeld,
    /// Skip it, but hold it: an event may follow within the window.
    Hold,
    /// Skip it.
    Skip,
}

impl Cadence {
    /// The cadence of these options, before the first step.
    pub fn new(options: RecordOptions) -> Self {
        Self {
            options,
            next_tff: 0.0,
            after: 0,
        }
    }

    /// Decides about the step now in `sim` (call once per step, in order).
    pub(crate) fn decide(&mut self, step: u64, time_tff: f64, has_events: bool) -> Decision {
        let o = &self.options;
        let on_cadence = match o.log_dt_tff {
            Some(dt) => {
                let due = step == 0 || time_tff >= self.next_tff * (1.0 - 1e-12);
                if due {
                    self.next_tff = ((time_tff / dt).floor() + 1.0) * dt;
                }
                due
            }
            None => step.is_multiple_of(o.log_every),
        };
        if has_events {
            self.after = o.event_window;
            return Decision::RecordWithHeld;
        }
        if self.after > 0 {
            self.after -= 1;
            return Decision::Record;
        }
        if on_cadence {
            Decision::Record
        } else if o.event_window > 0 {
            Decision::Hold
        } else {
            Decision::Skip
        }
    }

    /// Steps held for the window before an event.
    pub fn window(&self) -> usize {
        self.options.event_window as usize
    }
}

/// The version of [`step_checksum`] the writer stores beside it
/// (`checksum_version` in the summary); a summary without one holds
/// version 1, which covered only the time, the gas and the bodies.
pub const CHECKSUM_VERSION: u32 = 2;

/// What a step's checksum covers: everything `larson events` and `inspect`
/// report of it, as written (positions and radii in f32).
pub struct StepContent<'a> {
    /// The step number.
    pub step: u64,
    /// Simulated time, t_ff.
    pub time_tff: f64,
    /// Gas positions.
    pub gas: &'a [[f32; 3]],
    /// Bodies: position, radius, id, particles, mass share.
    pub bodies: &'a [([f32; 3], f32, u32, u32, f64)],
    /// Objects, as the run counted them.
    pub object_count: usize,
    /// The largest object's mass share.
    pub largest_share: f64,
    /// The step's events as their recorded JSON, in any order.
    pub events: &'a [String],
}

fn fnv1a(h: &mut u32, bytes: &[u8]) {
    for &b in bytes {
        *h ^= b as u32;
        *h = h.wrapping_mul(0x0100_0193);
    }
}

/// FNV-1a (32 bit) over a step's content, at `version` (1 or 2; `None` for
/// another). Stored in the step's summary so the reader can tell a corrupted
/// step from a good one: `.rrd` has no checksums. Version 2 adds the step
/// number, the object count, the largest share and the events (each hashed
/// alone, the hashes sorted: the order rows come back in does not matter).
pub fn step_checksum(c: &StepContent, version: u32) -> Option<u32> {
    if !(1..=CHECKSUM_VERSION).contains(&version) {
        return None;
    }
    let mut h: u32 = 0x811c_9dc5;
    fnv1a(&mut h, &c.time_tff.to_le_bytes());
    for p in c.gas {
        for x in p {
            fnv1a(&mut h, &x.to_le_bytes());
        }
    }
    for (p, r, id, particles, share) in c.bodies {
        for x in p {
            fnv1a(&mut h, &x.to_le_bytes());
        }
        fnv1a(&mut h, &r.to_le_bytes());
        fnv1a(&mut h, &id.to_le_bytes());
        fnv1a(&mut h, &particles.to_le_bytes());
        fnv1a(&mut h, &share.to_le_bytes());
    }
    if version >= 2 {
        fnv1a(&mut h, &c.step.to_le_bytes());
        fnv1a(&mut h, &(c.object_count as u64).to_le_bytes());
        fnv1a(&mut h, &c.largest_share.to_le_bytes());
        let mut events: Vec<u32> = c
            .events
            .iter()
            .map(|json| {
                let mut e: u32 = 0x811c_9dc5;
                fnv1a(&mut e, json.as_bytes());
                e
            })
            .collect();
        events.sort_unstable();
        for e in events {
            fnv1a(&mut h, &e.to_le_bytes());
        }
    }
    Some(h)
}
