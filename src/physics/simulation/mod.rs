//! The simulation: its state (this file), the calibration of C
//! (`calibration.rs`) and the step as named stages (`step.rs`).

mod blocks;
mod calibration;
pub mod checkpoint;
mod step;
mod stepper;

pub use blocks::{BlockCounts, LEVEL_GAP, MAX_LEVEL};
pub use calibration::Calibration;

use std::sync::OnceLock;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::physics::bodies::Bodies;
use crate::physics::diagnostics::Diagnostics;
use crate::physics::events::Event;
use crate::physics::field::{ForceConstants, ForceField};
use crate::physics::forces::gravity::Kernel;
use crate::physics::forces::{gravity, pressure};
use crate::physics::ias15::Ias15;
use crate::physics::initial;
use crate::physics::integrator::StepWork;
use crate::physics::integrator::{Integrator, StepSize};
use crate::physics::objects;
use crate::physics::params::{GravitySolver, Params};
use crate::physics::timers::StageTimers;
use crate::physics::timestep::Limiter;
use crate::physics::units;

pub use crate::physics::params::MAX_BODIES;

/// Whether anything in a run with these parameters reads the neighbour
/// pairs: pressure, viscosity, merging (its test is the nearest distance) or
/// the adaptive step's acceleration criterion (η √(d/a), d the nearest
/// distance; IAS15 has its own control). Observers may still ask
/// ([`Simulation::keep_neighbours`]).
pub(crate) fn needs_neighbours(params: &Params) -> bool {
    params.forces.pressure
        || params.forces.viscosity
        || params.capture_radius > 0.0
        || (params.step_size == StepSize::Adaptive && params.integrator != Integrator::Ias15)
}

/// The force field's constants for `params` with applied C² `c2`: the kernel
/// named or the default for the forces ([`Kernel::default_for`]), the tree's
/// angle when gravity is summed by the tree.
pub(crate) fn force_constants(params: &Params, c2: f64) -> ForceConstants {
    ForceConstants {
        c2,
        q: params.q,
        softening: params.softening,
        neighbours: params.neighbours,
        forces: params.forces,
        kernel: params.kernel.unwrap_or_else(|| {
            Kernel::default_for(params.forces.pressure || params.forces.viscosity)
        }),
        pair_rule: params.pair_rule,
        merged_pressure: params.merged_pressure,
        tree_theta: (params.gravity_solver == GravitySolver::Tree).then_some(params.theta),
    }
}

/// Where the initial state comes from.
#[derive(Debug, Clone)]
pub enum InitialConditions {
    /// The paper's rotating uniform sphere from `Params::{n, beta, seed}`.
    Sphere,
    /// Given bodies (e.g. read from CSV); `Params::alpha` calibrates C.
    Bodies(Bodies),
}

/// A run at a step: its parameters and calibration, the bodies, the clock,
/// and what it has booked so far (the work of pressure and viscosity, the
/// energy mergers removed, the wall's impulse) against the initial
/// reference values. With the field's state
/// ([`FieldState`](crate::physics::field::FieldState)) and the
/// integrator's, it is everything the next step reads: a checkpoint is the
/// three of them ([`checkpoint::Checkpoint`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// Every parameter, with the integrator and kernel resolved.
    pub params: Params,
    /// The calibration (C², the energy scale E0, …).
    pub calibration: Calibration,
    /// Every body: ids, masses, particle counts, positions, velocities.
    pub bodies: Bodies,
    /// Steps taken.
    pub step: u64,
    /// Time, code units.
    pub time: f64,
    /// Work done by pressure and viscosity so far.
    pub work: StepWork,
    /// Energy removed by mergers so far.
    pub energy_offset: f64,
    /// Momentum delivered to the reflecting wall so far.
    pub wall_impulse: f64,
    /// Bounces off the wall so far.
    pub wall_bounces: u64,
    /// Initial momentum.
    pub p0: DVec3,
    /// Initial angular momentum.
    pub l0: DVec3,
    /// Momentum error scale.
    pub p_scale: f64,
    /// Angular-momentum error scale.
    pub l_scale: f64,
    /// Energy scale of the budget residual.
    pub e_scale: f64,
}

/// What a simulation keeps beside its state: caches and instrumentation,
/// none of it read by the next step.
#[derive(Debug, Clone)]
struct Workspace {
    /// The last step's diagnostics, measured when first asked for: a run
    /// that reads only the energy budget ([`Simulation::energy_budget_residual`])
    /// does not pay for the momenta, the objects and the pair sums each step.
    diagnostics: OnceLock<Diagnostics>,
    /// The last step's size and what limited it (for its diagnostics).
    last_step: (f64, Limiter),
    /// Events of the last step.
    events: Vec<Event>,
    /// Wall time per stage outside the force evaluations.
    timers: StageTimers,
    /// What block steps did (zero with the global step).
    blocks: BlockCounts,
}

impl Workspace {
    fn new(diagnostics: OnceLock<Diagnostics>, last_step: (f64, Limiter)) -> Self {
        Self {
            diagnostics,
            last_step,
            events: Vec::new(),
            timers: StageTimers::default(),
            blocks: BlockCounts::default(),
        }
    }
}

/// A running simulation: its [`State`], the force field (the field's state
/// and the evaluations' workspace), the integrator's state, and a workspace.
#[derive(Debug, Clone)]
pub struct Simulation {
    state: State,
    field: ForceField,
    /// The integrator and what it keeps between steps.
    stepper: stepper::Stepper,
    ws: Workspace,
}

impl Simulation {
    /// Validates the parameters, builds the initial state and calibrates C.
    pub fn new(mut params: Params, ic: InitialConditions) -> Result<Self> {
        params.validate()?;
        let bodies = match ic {
            InitialConditions::Sphere => {
                initial::rotating_sphere(params.n, params.beta, params.seed, params.softening)
            }
            InitialConditions::Bodies(b) => b,
        };
        params.resolve_time_steps(bodies.len());
        params.resolve_auto();
        if bodies.len() > MAX_BODIES {
            return Err(Error::invalid(
                "--ic",
                format!("a file of {} bodies", bodies.len()),
                format!("at most {MAX_BODIES} bodies, as --n"),
            ));
        }
        params.gravity_solver = params.gravity_solver.resolve(bodies.len());
        if params.neighbours >= bodies.len() {
            return Err(Error::invalid(
                "--neighbours",
                params.neighbours,
                format!("below the number of bodies, {}", bodies.len()),
            ));
        }
        let w_ref = gravity::potential_energy(&bodies, params.softening);
        let mut field = ForceField::new(force_constants(&params, 0.0));
        if params.time_steps.is_block() {
            field.keep_choices();
        }
        params.kernel = Some(field.constants.kernel);
        field.evaluate(&bodies);
        let mass = bodies.total_mass();
        let c2_virial =
            pressure::virial_c_squared(&bodies, &field.state.pairs, params.alpha, w_ref);
        let c2 = if params.forces.pressure {
            params.pressure_calibration * c2_virial
        } else {
            0.0
        };
        field.constants.c2 = c2;
        field.evaluate(&bodies);
        let calibration = Calibration::measure(&params, &bodies, &field, w_ref, c2_virial, c2);
        if !needs_neighbours(&params) {
            field.set_neighbours(false, &bodies);
            field.evaluate(&bodies);
        }
        let e0 = calibration.e0;
        let p_scale = (mass * w_ref.abs()).sqrt().max(f64::MIN_POSITIVE);
        let r_rms = ((0..bodies.len())
            .map(|i| bodies.mass[i] * bodies.pos[i].length_squared())
            .sum::<f64>()
            / mass)
            .sqrt();
        let l0 = bodies.angular_momentum();
        let l_scale = if l0.length() > 1e-9 * p_scale * r_rms {
            l0.length()
        } else {
            (p_scale * r_rms).max(f64::MIN_POSITIVE)
        };
        let e_scale = if e0 != 0.0 {
            e0.abs()
        } else {
            w_ref.abs().max(f64::MIN_POSITIVE)
        };
        let stepper = stepper::Stepper::new(params.integrator);
        Ok(Self {
            state: State {
                p0: bodies.momentum(),
                l0,
                p_scale,
                l_scale,
                e_scale,
                params,
                bodies,
                calibration,
                step: 0,
                time: 0.0,
                work: StepWork::default(),
                energy_offset: 0.0,
                wall_impulse: 0.0,
                wall_bounces: 0,
            },
            field,
            stepper,
            ws: Workspace::new(OnceLock::new(), (0.0, Limiter::Maximum)),
        })
    }

    /// Keeps the neighbour search on whatever the forces need (an observer
    /// that draws the pairs or colours gas by density asks for it).
    pub fn keep_neighbours(&mut self) {
        // The last step's diagnostics are of the field it left.
        let _ = self.diagnostics();
        self.field.set_neighbours(true, &self.state.bodies);
    }

    /// Whether force evaluations may run their gravity on a second core
    /// beside the rest (on by default; the same bits either way). A run
    /// turns it off while an observer keeps threads of its own busy.
    pub fn share_cores(&mut self, on: bool) {
        self.field.set_share_cores(on);
    }

    /// Whether the steps time their stages ([`Simulation::timers`], a run's
    /// `stage_secs`; on by default, and zero for the steps taken without).
    /// The same bits either way; a sweep, which reads no stage times, turns
    /// it off (the clock reads were about 3 % of a sweep's samples).
    pub fn time_stages(&mut self, on: bool) {
        self.field.set_time_stages(on);
    }

    /// Whether force evaluations may use a second core ([`Simulation::share_cores`]).
    pub fn shares_cores(&self) -> bool {
        self.field.shares_cores()
    }

    /// Evaluates the field at every step's end from now on, so every step's
    /// diagnostics hold its energy (an observer that records them, or an
    /// energy limit, asks for it). Only drift-kick-drift leapfrog skips that
    /// evaluation otherwise; the other integrators end each step with it.
    pub fn keep_synchronised(&mut self) {
        self.stepper.keep_synchronised();
        self.synchronise();
    }

    /// Evaluates the field at the current state if the last step left it at
    /// the half step (drift-kick-drift), and measures the step again: its
    /// energy, NaN until then, becomes known. A no-op otherwise.
    pub fn synchronise(&mut self) {
        if self
            .stepper
            .synchronise(&self.state.bodies, &mut self.field)
        {
            self.ws.diagnostics = OnceLock::new();
        }
    }

    /// IAS15's state (`None` for the other integrators): its next step, and
    /// its counts of rejected steps and predictor–corrector iterations.
    pub fn ias15(&self) -> Option<&Ias15> {
        self.stepper.ias15()
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.state.params
    }
    /// The bodies.
    pub fn bodies(&self) -> &Bodies {
        &self.state.bodies
    }
    /// The force field at the current state (pairs, per-force accelerations).
    pub fn field(&self) -> &ForceField {
        &self.field
    }
    /// What the initial configuration realised.
    pub fn calibration(&self) -> &Calibration {
        &self.state.calibration
    }
    /// Diagnostics of the last step (measured on the first call after it).
    pub fn diagnostics(&self) -> &Diagnostics {
        self.ws
            .diagnostics
            .get_or_init(|| self.measure(self.ws.last_step.0, self.ws.last_step.1))
    }

    /// The last step's energy-budget residual, relative to |E0|: its
    /// [`Diagnostics::energy_budget_residual`], to the bit, without the rest
    /// of its diagnostics.
    pub fn energy_budget_residual(&self) -> f64 {
        match self.ws.diagnostics.get() {
            Some(d) => d.energy_budget_residual,
            None => self.energy_budget(self.state.bodies.kinetic_energy()).1,
        }
    }
    /// Events of the last step.
    pub fn events(&self) -> &[Event] {
        &self.ws.events
    }
    /// Steps taken.
    pub fn step_count(&self) -> u64 {
        self.state.step
    }
    /// Total outward momentum given to the reflecting wall so far (0 without
    /// one), code units; its rate per unit area is the wall pressure.
    pub fn wall_impulse(&self) -> f64 {
        self.state.wall_impulse
    }
    /// Bounces off the reflecting wall so far.
    pub fn wall_bounces(&self) -> u64 {
        self.state.wall_bounces
    }
    /// Simulated time, code units.
    pub fn time(&self) -> f64 {
        self.state.time
    }
    /// Simulated time, t_ff.
    pub fn time_tff(&self) -> f64 {
        units::code_to_tff(self.state.time)
    }
    /// Wall time per stage so far.
    pub fn timers(&self) -> StageTimers {
        let mut t = self.ws.timers;
        t.add(&self.field.timers);
        t
    }
    /// What block steps have done so far (zero with the global step; a run
    /// resumed from a checkpoint counts from there).
    pub fn block_counts(&self) -> BlockCounts {
        self.ws.blocks
    }
    /// The objects now, most massive first.
    pub fn objects(&self) -> Vec<objects::Object> {
        objects::objects(&self.state.bodies, self.state.params.object_min_particles())
    }
}
