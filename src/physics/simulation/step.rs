//! The step, as the paper's section 2 reads: choose the step → kick, drift
//! (evaluating neighbours → pressure and viscosity → gravity), kick → reflect
//! at the wall → capture → check that the state is finite → measure.
//!
//! Each stage is a function of its own, timed once by [`Simulation::timed`]:
//! a stage's time excludes the force evaluations it triggers, which the field
//! books under its own stages (neighbours, pair forces, gravity), so
//! [`Simulation::timers`] adds the two without counting anything twice.
//! Capture comes after the closing kick, so a captured pair has received all
//! its kicks before its energy is booked (PHYSICS.md, "Merging").

use std::sync::OnceLock;
use std::time::Instant;

use super::Simulation;
use crate::error::{Error, Result};
use crate::physics::capture;
use crate::physics::diagnostics::Diagnostics;
use crate::physics::events::Event;
use crate::physics::forces::pressure;
use crate::physics::ias15::Refused;
use crate::physics::integrator::StepSize;
use crate::physics::objects;
use crate::physics::timers::Stage;
use crate::physics::timestep::{self, Limiter};
use crate::physics::units;
use crate::physics::wall;

impl Simulation {
    /// One step, never past `t_limit` (code units); returns this step's events.
    ///
    /// With block steps ([`crate::physics::params::TimeSteps::Block`]) a step
    /// is one cycle of them, from one time at which every body has ended its
    /// step to the next (`blocks.rs`).
    pub fn step(&mut self, t_limit: f64) -> Result<&[Event]> {
        self.ws.events.clear();
        let (dt, limiter) = if self.state.params.time_steps.is_block() {
            self.block_cycle(t_limit)?
        } else {
            let (dt, limiter) = self.timed(Stage::Timestep, |s| s.choose_step(t_limit))?;
            let dt = self.timed(Stage::KickDrift, |s| s.kick_drift(dt))?;
            self.timed(Stage::Wall, Self::reflect_at_wall);
            self.timed(Stage::Merge, Self::capture);
            (dt, limiter)
        };
        self.timed(Stage::Diagnostics, |s| {
            s.check_finite()?;
            s.ws.diagnostics = OnceLock::new();
            s.ws.last_step = (dt, limiter);
            Ok::<_, Error>(())
        })?;
        Ok(&self.ws.events)
    }

    /// Runs one stage and books its wall time, less the wall time of the
    /// force evaluations it triggered (which the field books under its own
    /// stages).
    pub(super) fn timed<T>(&mut self, stage: Stage, f: impl FnOnce(&mut Self) -> T) -> T {
        if !self.field.times_stages() {
            return f(self);
        }
        let start = Instant::now();
        let in_field_before = self.field.wall_secs();
        let out = f(self);
        let in_field = self.field.wall_secs() - in_field_before;
        self.ws
            .timers
            .add_secs(stage, start.elapsed().as_secs_f64() - in_field);
        out
    }

    /// The size of the step [`Simulation::step`] would take now towards
    /// `t_limit` (code units), without taking it.
    /// With block steps, the most a cycle can be (dt_max, or less to
    /// `t_limit`): its levels are chosen when it starts.
    pub fn next_step_size(&self, t_limit: f64) -> Result<f64> {
        if self.state.params.time_steps.is_block() {
            let dt_max = self.state.params.step_control.dt_max;
            return Ok(dt_max.min(t_limit - self.state.time).max(0.0));
        }
        self.choose_step(t_limit).map(|(dt, _)| dt)
    }

    /// The step size: fixed, or the adaptive criteria of
    /// [`crate::physics::timestep`], refused below the floor; never past `t_limit`.
    fn choose_step(&self, t_limit: f64) -> Result<(f64, Limiter)> {
        let sc = &self.state.params.step_control;
        let (dt, limiter) = match (self.state.params.step_size, self.stepper.own_step(sc)) {
            (StepSize::Fixed(h), _) => (h, Limiter::Fixed),
            // IAS15's control chose the step at the end of the last one (the
            // first is tried at dt_max and cut by the control if too long).
            (StepSize::Adaptive, Some(h)) => (h, Limiter::Epsilon),
            (StepSize::Adaptive, None) => {
                let (h, why) = timestep::adaptive(&self.state.bodies, &self.field, sc);
                if h < sc.dt_min {
                    return Err(Error::StepCollapsed {
                        step: self.state.step,
                        time_tff: self.time_tff(),
                        dt: h,
                        floor: sc.dt_min,
                        hint: self.collapse_hint(),
                    });
                }
                (h, why)
            }
        };
        Ok((dt.min(t_limit - self.state.time).max(0.0), limiter))
    }

    /// What to change when the step collapses: said from the closest pair
    /// (found once, by brute force, only on this error) and whether merging is on.
    pub(super) fn collapse_hint(&self) -> String {
        let pos = &self.state.bodies.pos;
        let mut closest: Option<(f64, usize, usize)> = None;
        for i in 0..pos.len() {
            for j in i + 1..pos.len() {
                let r = pos[i].distance(pos[j]);
                if closest.is_none_or(|(best, _, _)| r < best) {
                    closest = Some((r, i, j));
                }
            }
        }
        let capture = self.state.params.capture_radius;
        match closest {
            Some((0.0, i, j)) => format!(
                "bodies {} and {} are at the same position: bodies must not coincide (separate them)",
                self.state.bodies.id[i], self.state.bodies.id[j]
            ),
            _ if capture == 0.0 => "enable merging (--capture-radius) or add --softening".into(),
            Some((r, i, j)) if r < capture => format!(
                "bodies {} and {} are {r:.3e} apart, inside the capture radius ({capture}), but merging acts after a step: separate them in the initial conditions or add --softening",
                self.state.bodies.id[i], self.state.bodies.id[j]
            ),
            Some((r, i, j)) => format!(
                "merging is on (capture radius {capture}) and the closest bodies, {} and {}, are {r:.3e} apart; add --softening, or a larger --capture-radius",
                self.state.bodies.id[i], self.state.bodies.id[j]
            ),
            None => "add --softening".into(),
        }
    }

    /// The integrator's kicks and drifts (and the force evaluations between
    /// them); returns the step taken (IAS15 may take less than `dt`).
    fn kick_drift(&mut self, dt: f64) -> Result<f64> {
        let sc = self.state.params.step_control;
        let taken = self
            .stepper
            .step(
                &mut self.state.bodies,
                &mut self.field,
                dt,
                self.state.params.step_size,
                &sc,
            )
            .map_err(|Refused::Collapsed(h)| Error::StepCollapsed {
                step: self.state.step,
                time_tff: self.time_tff(),
                dt: h,
                floor: sc.dt_min,
                hint: self.collapse_hint(),
            })?;
        self.state.work += taken.work;
        self.state.time += taken.dt;
        self.state.step += 1;
        Ok(taken.dt)
    }

    /// Mirrors bodies that crossed the reflecting wall (none without one),
    /// books the impulse, and re-evaluates the forces if any bounced.
    fn reflect_at_wall(&mut self) {
        if self.state.params.wall_radius > 0.0 {
            let hit = wall::reflect(&mut self.state.bodies, self.state.params.wall_radius);
            if hit.count > 0 {
                self.state.wall_impulse += hit.impulse;
                self.state.wall_bounces += hit.count as u64;
                self.field.evaluate(&self.state.bodies);
                self.stepper.bodies_changed();
            }
        }
    }

    /// Merges pairs closer than the capture radius, books the energy the
    /// mergers remove in the offset, and re-evaluates the forces after any.
    ///
    /// The field was evaluated at these positions (kicks do not move bodies),
    /// so its nearest-neighbour distances say whether any pair is captured:
    /// the O(N²) capture search runs only when one is.
    pub(super) fn capture(&mut self) {
        let rc = self.state.params.capture_radius;
        // (A little slack, so the square root's rounding never hides a capture.)
        if self
            .field
            .state
            .nearest
            .iter()
            .any(|&d| d < rc * (1.0 + 1e-12))
        {
            let energy_before = self.state.bodies.kinetic_energy() + self.field.state.potential;
            let events = capture::merge_captured(
                &mut self.state.bodies,
                rc,
                self.state.params.object_min_particles(),
                self.state.step,
                units::code_to_tff(self.state.time),
            );
            if !events.is_empty() {
                self.ws.events.extend(events);
                self.field.evaluate(&self.state.bodies);
                self.stepper.bodies_changed();
                let energy_after = self.state.bodies.kinetic_energy() + self.field.state.potential;
                self.state.energy_offset += energy_before - energy_after;
            }
        }
    }

    /// True when every position and velocity is finite.
    pub fn is_finite(&self) -> bool {
        self.check_finite().is_ok()
    }

    fn check_finite(&self) -> Result<()> {
        // One pass without early exit (vectorised), then the search for the
        // body only if there is one.
        let all_finite = self
            .state
            .bodies
            .pos
            .iter()
            .chain(&self.state.bodies.vel)
            .fold(true, |ok, v| ok & v.is_finite());
        if all_finite {
            return Ok(());
        }
        for i in 0..self.state.bodies.len() {
            let quantity = if !self.state.bodies.pos[i].is_finite() {
                "position"
            } else if !self.state.bodies.vel[i].is_finite() {
                "velocity"
            } else {
                continue;
            };
            return Err(Error::NonFinite {
                step: self.state.step,
                time_tff: self.time_tff(),
                id: self.state.bodies.id[i],
                quantity,
            });
        }
        Ok(())
    }

    /// The potential energy (NaN while the field is at the half step) and
    /// the energy-budget residual, given the kinetic energy.
    pub(super) fn energy_budget(&self, kinetic: f64) -> (f64, f64) {
        let potential = if self.stepper.field_at_end() {
            self.field.state.potential
        } else {
            f64::NAN
        };
        let budget = kinetic + potential + self.state.energy_offset
            - self.state.work.pressure
            - self.state.work.viscosity;
        (
            potential,
            (budget - self.state.calibration.e0) / self.state.e_scale,
        )
    }

    pub(super) fn measure(&self, dt: f64, limiter: Limiter) -> Diagnostics {
        let b = &self.state.bodies;
        let kinetic = b.kinetic_energy();
        let (potential, energy_budget_residual) = self.energy_budget(kinetic);
        let p = b.momentum();
        let l = b.angular_momentum();
        let (object_count, largest_share) =
            objects::count_and_largest_share(b, self.state.params.object_min_particles());
        Diagnostics {
            step: self.state.step,
            time_tff: self.time_tff(),
            dt,
            limiter,
            kinetic,
            potential,
            thermal_equivalent: pressure::thermal_equivalent(
                b,
                &self.field.state.pairs,
                self.field.constants.c2,
                self.field.constants.merged_pressure,
            ),
            energy_offset: self.state.energy_offset,
            work_pressure: self.state.work.pressure,
            work_viscosity: self.state.work.viscosity,
            energy_budget_residual,
            momentum: p.to_array(),
            angular_momentum: l.to_array(),
            momentum_error: (p - self.state.p0).length() / self.state.p_scale,
            angular_momentum_error: (l - self.state.l0).length() / self.state.l_scale,
            mean_neighbours: self.field.mean_neighbours(),
            bodies: b.len(),
            gas: b.particles.iter().filter(|&&p| p == 1).count(),
            object_count,
            largest_share,
            max_pair_force: self
                .field
                .state
                .pair_forces
                .iter()
                .map(|f| f.pressure + f.viscosity)
                .fold(0.0, f64::max),
        }
    }
}
