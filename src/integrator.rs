//! Time integration, matched in one place ([`Integrator::advance`]).
//!
//! Kick-drift-kick leapfrog (second order, symplectic for the conservative
//! part): v += a h/2; x += v h; re-evaluate forces; v += a h/2. Pressure and
//! viscosity depend on the neighbour graph and on velocities, so the scheme is
//! symplectic only for gravity; the work each force does is booked exactly as
//! the kinetic energy its kicks add: ΔK = Σ m a·v̄ h/2 with v̄ the mean of the
//! velocities before and after the half-kick, which is linear in a and so
//! splits exactly into gravity, pressure and viscosity.
//!
//! Known failure: with a fixed step it loses energy accuracy at close
//! approaches (the error grows as (h v / r)²); the adaptive step of
//! [`crate::timestep`] keeps h v / r bounded.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::bodies::Bodies;
use crate::field::ForceField;

/// The time integrator. Later integrators add variants here.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// Kick-drift-kick leapfrog, second order, symplectic for gravity (default).
    /// Known failure: with a fixed step, close approaches break its energy accuracy.
    #[default]
    Leapfrog,
    /// Explicit (forward) Euler, first order: x += v h with the old v, then
    /// v += a(x_old) h. The baseline that fails: not symplectic, it gains
    /// energy in every orbit, so bound orbits spiral outwards.
    Euler,
}

/// How the step size is chosen.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub enum StepSize {
    /// Global adaptive step from the criteria of [`crate::timestep`] (default).
    #[default]
    Adaptive,
    /// A fixed step, code units.
    Fixed(f64),
}

/// Work done by the non-gravitational forces during one step (code units).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepWork {
    /// Work done by pressure.
    pub pressure: f64,
    /// Work done by viscosity (≤ 0 for a single kick of approaching pairs).
    pub viscosity: f64,
}

impl std::ops::AddAssign for StepWork {
    fn add_assign(&mut self, rhs: Self) {
        self.pressure += rhs.pressure;
        self.viscosity += rhs.viscosity;
    }
}

impl Integrator {
    /// Advances `bodies` by `dt`, leaving `field` evaluated at the new state.
    pub fn advance(self, bodies: &mut Bodies, field: &mut ForceField, dt: f64) -> StepWork {
        match self {
            Integrator::Leapfrog => {
                let mut work = kick(bodies, field, 0.5 * dt);
                drift(bodies, dt);
                field.evaluate(bodies);
                work += kick(bodies, field, 0.5 * dt);
                work
            }
            Integrator::Euler => {
                // The field still holds a(x_old): drift with v_old, then kick with a(x_old).
                drift(bodies, dt);
                let work = kick(bodies, field, dt);
                field.evaluate(bodies);
                work
            }
        }
    }
}

/// v += a h for every body; returns the work each force did.
pub fn kick(bodies: &mut Bodies, field: &ForceField, h: f64) -> StepWork {
    let mut work = StepWork::default();
    for i in 0..bodies.len() {
        let (ag, ap, av) = (field.gravity[i], field.pressure[i], field.viscosity[i]);
        let a = ag + ap + av;
        let v_old = bodies.vel[i];
        let v_new = v_old + a * h;
        let v_mean: DVec3 = 0.5 * (v_old + v_new);
        let m = bodies.mass[i];
        work.pressure += m * ap.dot(v_mean) * h;
        work.viscosity += m * av.dot(v_mean) * h;
        bodies.vel[i] = v_new;
    }
    work
}

/// x += v h for every body.
pub fn drift(bodies: &mut Bodies, h: f64) {
    for i in 0..bodies.len() {
        bodies.pos[i] += bodies.vel[i] * h;
    }
}
