//! The simulation: state, calibration and the step.
//!
//! [`Simulation::step`] reads like the algorithm: choose the step → kick, drift,
//! [neighbours → pressure and viscosity → gravity], kick → merge → diagnostics.
//! With a reflecting wall ([`crate::physics::wall`]) bodies that crossed it are
//! mirrored back after the drift. Each stage is timed. Merging comes after the closing kick, so a captured
//! pair has received all its kicks before its energy is booked (PHYSICS.md).

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::physics::bodies::Bodies;
use crate::physics::capture;
use crate::physics::diagnostics::Diagnostics;
use crate::physics::events::Event;
use crate::physics::field::{ForceConstants, ForceField};
use crate::physics::forces::gravity::Kernel;
use crate::physics::forces::{gravity, pressure};
use crate::physics::initial;
use crate::physics::integrator::{StepSize, StepWork};
use crate::physics::objects;
use crate::physics::params::Params;
use crate::physics::timers::{Stage, StageTimers};
use crate::physics::timestep::{self, Limiter};
use crate::physics::units;
use crate::physics::wall;

/// Where the initial state comes from.
#[derive(Debug, Clone)]
pub enum InitialConditions {
    /// The paper's rotating uniform sphere from `Params::{n, beta, seed}`.
    Sphere,
    /// Given bodies (e.g. read from CSV); `Params::alpha` calibrates C.
    Bodies(Bodies),
}

/// What the initial configuration realised, and the derived constants.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// Bodies at the start.
    pub n: usize,
    /// Gravitational energy W0 of the initial configuration (softened as the force is).
    pub w0: f64,
    /// E0 = K0 + W0 (W0 counted only when gravity acts).
    pub e0: f64,
    /// Realised α: half the virial of the pressure force at C²_virial over |W0|.
    pub alpha: f64,
    /// Realised β: K0 / |W0| (all initial motion is rotation for the sphere).
    pub beta: f64,
    /// Isothermal sound speed c, from α|W0| = (3/2) M c².
    pub sound_speed: f64,
    /// The virial value of C² on the initial neighbour pairs.
    pub c2_virial: f64,
    /// The calibration factor applied.
    pub pressure_calibration: f64,
    /// The applied C² = factor × C²_virial (0 with pressure off).
    pub c2: f64,
    /// C / c.
    pub c_over_sound_speed: f64,
    /// Mean interacting partners per particle at the start.
    pub mean_neighbours: f64,
    /// Number of Jeans masses (2α)^(-3/2).
    pub jeans_masses: f64,
}

/// A running simulation.
#[derive(Debug, Clone)]
pub struct Simulation {
    params: Params,
    bodies: Bodies,
    field: ForceField,
    calibration: Calibration,
    step: u64,
    time: f64,
    work: StepWork,
    energy_offset: f64,
    wall_impulse: f64,
    wall_bounces: u64,
    p0: DVec3,
    l0: DVec3,
    p_scale: f64,
    l_scale: f64,
    e_scale: f64,
    diagnostics: Diagnostics,
    events: Vec<Event>,
    timers: StageTimers,
}

impl Simulation {
    /// Validates the parameters, builds the initial state and calibrates C.
    pub fn new(mut params: Params, ic: InitialConditions) -> Result<Self> {
        params.validate()?;
        let gas = params.forces.pressure || params.forces.viscosity;
        params.integrator = match params.step_size {
            StepSize::Adaptive => {
                params
                    .integrator
                    .resolve(gas, params.step_control.eta, params.tolerance)
            }
            StepSize::Fixed(_) => params.integrator.resolve(true, 0.0, params.tolerance),
        };
        let bodies = match ic {
            InitialConditions::Sphere => {
                initial::rotating_sphere(params.n, params.beta, params.seed, params.softening)
            }
            InitialConditions::Bodies(b) => b,
        };
        if params.neighbours >= bodies.len() {
            return Err(Error::invalid(
                "--neighbours",
                params.neighbours,
                format!("below the number of bodies, {}", bodies.len()),
            ));
        }
        let w_ref = gravity::potential_energy(&bodies, params.softening);
        let mut field = ForceField::new(ForceConstants {
            c2: 0.0,
            q: params.q,
            softening: params.softening,
            neighbours: params.neighbours,
            forces: params.forces,
            kernel: params.kernel.unwrap_or_else(Kernel::detect),
        });
        params.kernel = Some(field.constants.kernel);
        field.evaluate(&bodies);
        let mass = bodies.total_mass();
        let c2_virial = pressure::virial_c_squared(&bodies, &field.pairs, params.alpha, w_ref);
        let c2 = if params.forces.pressure {
            params.pressure_calibration * c2_virial
        } else {
            0.0
        };
        field.constants.c2 = c2;
        field.evaluate(&bodies);
        let sound_speed = (2.0 * params.alpha * w_ref.abs() / (3.0 * mass)).sqrt();
        let k0 = bodies.kinetic_energy();
        let e0 = k0 + field.potential;
        let calibration = Calibration {
            n: bodies.len(),
            w0: w_ref,
            e0,
            alpha: pressure::thermal_equivalent(&bodies, &field.pairs, c2_virial) / w_ref.abs(),
            beta: k0 / w_ref.abs(),
            sound_speed,
            c2_virial,
            pressure_calibration: params.pressure_calibration,
            c2,
            c_over_sound_speed: if sound_speed > 0.0 {
                c2.sqrt() / sound_speed
            } else {
                0.0
            },
            mean_neighbours: field.mean_neighbours(),
            jeans_masses: params.jeans_masses(),
        };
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
        let mut sim = Self {
            p0: bodies.momentum(),
            l0,
            p_scale,
            l_scale,
            e_scale,
            params,
            bodies,
            field,
            calibration,
            step: 0,
            time: 0.0,
            work: StepWork::default(),
            energy_offset: 0.0,
            wall_impulse: 0.0,
            wall_bounces: 0,
            diagnostics: empty_diagnostics(),
            events: Vec::new(),
            timers: StageTimers::default(),
        };
        sim.diagnostics = sim.measure(0.0, Limiter::Maximum);
        Ok(sim)
    }

    /// One step, never past `t_limit` (code units); returns this step's events.
    pub fn step(&mut self, t_limit: f64) -> Result<&[Event]> {
        let t = self.timers.start();
        let (dt, limiter) = match self.params.step_size {
            StepSize::Fixed(h) => (h, Limiter::Fixed),
            StepSize::Adaptive => {
                let (h, why) =
                    timestep::adaptive(&self.bodies, &self.field, &self.params.step_control);
                if h < self.params.step_control.dt_min {
                    return Err(Error::StepCollapsed {
                        step: self.step,
                        time_tff: self.time_tff(),
                        dt: h,
                        floor: self.params.step_control.dt_min,
                    });
                }
                (h, why)
            }
        };
        let dt = dt.min(t_limit - self.time).max(0.0);
        let t = self.timers.lap(Stage::Timestep, t);

        let field_before = self.field.timers.total();
        self.work += self
            .params
            .integrator
            .advance(&mut self.bodies, &mut self.field, dt);
        self.time += dt;
        self.step += 1;
        if self.params.wall_radius > 0.0 {
            let hit = wall::reflect(&mut self.bodies, self.params.wall_radius);
            if hit.count > 0 {
                self.wall_impulse += hit.impulse;
                self.wall_bounces += hit.count as u64;
                self.field.evaluate(&self.bodies);
            }
        }
        let t = {
            let now = self.timers.start();
            let in_field = (self.field.timers.total() - field_before).as_secs_f64();
            self.timers.kick_drift_secs += (now - t).as_secs_f64() - in_field;
            now
        };

        // The field was evaluated at these positions (kicks do not move bodies),
        // so its nearest-neighbour distances say whether any pair is captured:
        // the O(N²) capture search runs only when one is.
        let rc = self.params.capture_radius;
        self.events.clear();
        // (A little slack, so the square root's rounding never hides a capture.)
        if self.field.nearest.iter().any(|&d| d < rc * (1.0 + 1e-12)) {
            let energy_before = self.bodies.kinetic_energy() + self.field.potential;
            self.events = capture::merge_captured(
                &mut self.bodies,
                rc,
                self.params.min_particles,
                self.step,
                units::code_to_tff(self.time),
            );
            if !self.events.is_empty() {
                self.field.evaluate(&self.bodies);
                let energy_after = self.bodies.kinetic_energy() + self.field.potential;
                self.energy_offset += energy_before - energy_after;
            }
        }
        let t = self.timers.lap(Stage::Merge, t);

        self.check_finite()?;
        self.diagnostics = self.measure(dt, limiter);
        self.timers.lap(Stage::Diagnostics, t);
        Ok(&self.events)
    }

    /// True when every position and velocity is finite.
    pub fn is_finite(&self) -> bool {
        self.check_finite().is_ok()
    }

    fn check_finite(&self) -> Result<()> {
        for i in 0..self.bodies.len() {
            let quantity = if !self.bodies.pos[i].is_finite() {
                "position"
            } else if !self.bodies.vel[i].is_finite() {
                "velocity"
            } else {
                continue;
            };
            return Err(Error::NonFinite {
                step: self.step,
                time_tff: self.time_tff(),
                id: self.bodies.id[i],
                quantity,
            });
        }
        Ok(())
    }

    fn measure(&self, dt: f64, limiter: Limiter) -> Diagnostics {
        let b = &self.bodies;
        let kinetic = b.kinetic_energy();
        let potential = self.field.potential;
        let budget =
            kinetic + potential + self.energy_offset - self.work.pressure - self.work.viscosity;
        let p = b.momentum();
        let l = b.angular_momentum();
        let (object_count, largest_share) =
            objects::count_and_largest_share(b, self.params.min_particles);
        Diagnostics {
            step: self.step,
            time_tff: self.time_tff(),
            dt,
            limiter,
            kinetic,
            potential,
            thermal_equivalent: pressure::thermal_equivalent(
                b,
                &self.field.pairs,
                self.field.constants.c2,
            ),
            energy_offset: self.energy_offset,
            work_pressure: self.work.pressure,
            work_viscosity: self.work.viscosity,
            energy_budget_residual: (budget - self.calibration.e0) / self.e_scale,
            momentum: p.to_array(),
            angular_momentum: l.to_array(),
            momentum_error: (p - self.p0).length() / self.p_scale,
            angular_momentum_error: (l - self.l0).length() / self.l_scale,
            mean_neighbours: self.field.mean_neighbours(),
            bodies: b.len(),
            gas: b.particles.iter().filter(|&&p| p == 1).count(),
            object_count,
            largest_share,
            max_pair_force: self
                .field
                .pair_forces
                .iter()
                .map(|f| f.pressure + f.viscosity)
                .fold(0.0, f64::max),
        }
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }
    /// The bodies.
    pub fn bodies(&self) -> &Bodies {
        &self.bodies
    }
    /// The force field at the current state (pairs, per-force accelerations).
    pub fn field(&self) -> &ForceField {
        &self.field
    }
    /// What the initial configuration realised.
    pub fn calibration(&self) -> &Calibration {
        &self.calibration
    }
    /// Diagnostics of the last step.
    pub fn diagnostics(&self) -> &Diagnostics {
        &self.diagnostics
    }
    /// Events of the last step.
    pub fn events(&self) -> &[Event] {
        &self.events
    }
    /// Steps taken.
    pub fn step_count(&self) -> u64 {
        self.step
    }
    /// Total outward momentum given to the reflecting wall so far (0 without
    /// one), code units; its rate per unit area is the wall pressure.
    pub fn wall_impulse(&self) -> f64 {
        self.wall_impulse
    }
    /// Bounces off the reflecting wall so far.
    pub fn wall_bounces(&self) -> u64 {
        self.wall_bounces
    }
    /// Simulated time, code units.
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Simulated time, t_ff.
    pub fn time_tff(&self) -> f64 {
        units::code_to_tff(self.time)
    }
    /// Wall time per stage so far.
    pub fn timers(&self) -> StageTimers {
        let mut t = self.timers;
        t.add(&self.field.timers);
        t
    }
    /// The objects now, most massive first.
    pub fn objects(&self) -> Vec<objects::Object> {
        objects::objects(&self.bodies, self.params.min_particles)
    }
}

fn empty_diagnostics() -> Diagnostics {
    Diagnostics {
        step: 0,
        time_tff: 0.0,
        dt: 0.0,
        limiter: Limiter::Maximum,
        kinetic: 0.0,
        potential: 0.0,
        thermal_equivalent: 0.0,
        energy_offset: 0.0,
        work_pressure: 0.0,
        work_viscosity: 0.0,
        energy_budget_residual: 0.0,
        momentum: [0.0; 3],
        angular_momentum: [0.0; 3],
        momentum_error: 0.0,
        angular_momentum_error: 0.0,
        mean_neighbours: 0.0,
        bodies: 0,
        gas: 0,
        object_count: 0,
        largest_share: 0.0,
        max_pair_force: 0.0,
    }
}
