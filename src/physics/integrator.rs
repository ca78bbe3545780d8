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
//! [`crate::physics::timestep`] keeps h v / r bounded.

use glam::DVec3;

use crate::physics::bodies::Bodies;
use crate::physics::field::ForceField;
pub use crate::physics::params::{Integrator, StepSize};

impl Integrator {
    /// The order of the method (`auto`: that of what it resolves to for gas, leapfrog's).
    pub fn order(self) -> u32 {
        match self {
            Integrator::Euler => 1,
            Integrator::Leapfrog | Integrator::LeapfrogDkd | Integrator::Auto => 2,
            Integrator::Rk4 | Integrator::Yoshida4 => 4,
            Integrator::Ias15 => 15,
        }
    }
}

/// Work done by the non-gravitational forces during one step (code units).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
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
            // `Simulation::new` resolves `auto`; a bare field steps as leapfrog.
            Integrator::Leapfrog | Integrator::Auto => {
                let mut work = kick(bodies, field, 0.5 * dt);
                drift(bodies, dt);
                field.evaluate(bodies);
                work += kick(bodies, field, 0.5 * dt);
                work
            }
            Integrator::LeapfrogDkd => {
                drift(bodies, 0.5 * dt);
                field.evaluate(bodies);
                let work = kick(bodies, field, dt);
                drift(bodies, 0.5 * dt);
                work
            }
            Integrator::Euler => {
                // The field still holds a(x_old): drift with v_old, then kick with a(x_old).
                drift(bodies, dt);
                let work = kick(bodies, field, dt);
                field.evaluate(bodies);
                work
            }
            Integrator::Yoshida4 => {
                let w1 = 1.0 / (2.0 - 2f64.cbrt());
                let w0 = 1.0 - 2.0 * w1;
                let mut work = StepWork::default();
                for w in [w1, w0, w1] {
                    work += Integrator::Leapfrog.advance(bodies, field, w * dt);
                }
                work
            }
            Integrator::Rk4 => rk4(bodies, field, dt),
            // Without a simulation to keep its polynomial between steps: one
            // step of exactly dt from a fresh state (no step control).
            Integrator::Ias15 => {
                let _ = crate::physics::ias15::Ias15::default().step(
                    bodies,
                    field,
                    dt,
                    0.0,
                    f64::INFINITY,
                    0.0,
                );
                StepWork::default()
            }
        }
    }
}

/// Per-force accelerations of one evaluation.
type Stage = [Vec<DVec3>; 3];

fn stage(field: &ForceField) -> Stage {
    [
        field.state.gravity.clone(),
        field.state.pressure.clone(),
        field.state.viscosity.clone(),
    ]
}

/// Classical RK4 on (x, v) with a = a(x, v). The work of each force is booked
/// from the RK4-averaged acceleration of that force, which is exactly the
/// kinetic energy the step adds.
fn rk4(bodies: &mut Bodies, field: &mut ForceField, h: f64) -> StepWork {
    let n = bodies.len();
    let (x0, v0) = (bodies.pos.clone(), bodies.vel.clone());
    let total = |s: &Stage, i: usize| s[0][i] + s[1][i] + s[2][i];
    let a1 = stage(field);
    let mut ks: Vec<(Vec<DVec3>, Stage)> = vec![(v0.clone(), a1)];
    for frac in [0.5, 0.5, 1.0] {
        let (kv, ka) = ks.last().expect("one stage at least");
        for i in 0..n {
            bodies.pos[i] = x0[i] + frac * h * kv[i];
            bodies.vel[i] = v0[i] + frac * h * total(ka, i);
        }
        field.evaluate_forces(bodies);
        ks.push((bodies.vel.clone(), stage(field)));
    }
    let weights = [1.0, 2.0, 2.0, 1.0];
    let mut work = StepWork::default();
    for i in 0..n {
        let mut dx = DVec3::ZERO;
        let mut da = [DVec3::ZERO; 3];
        for (w, (kv, ka)) in weights.iter().zip(&ks) {
            dx += *w * kv[i];
            for f in 0..3 {
                da[f] += *w * ka[f][i];
            }
        }
        let a = da.map(|d| d / 6.0);
        bodies.pos[i] = x0[i] + h / 6.0 * dx;
        bodies.vel[i] = v0[i] + h * (a[0] + a[1] + a[2]);
        let v_mean = 0.5 * (v0[i] + bodies.vel[i]);
        let m = bodies.mass[i];
        work.pressure += m * a[1].dot(v_mean) * h;
        work.viscosity += m * a[2].dot(v_mean) * h;
    }
    field.evaluate(bodies);
    work
}

/// v += a h for every body; returns the work each force did.
pub fn kick(bodies: &mut Bodies, field: &ForceField, h: f64) -> StepWork {
    let n = bodies.len();
    kick_each(bodies, field, (0..n).map(|i| (i, h)))
}

/// x += v h for every body.
pub fn drift(bodies: &mut Bodies, h: f64) {
    for i in 0..bodies.len() {
        bodies.pos[i] += bodies.vel[i] * h;
    }
}

/// v += a h for the given bodies, each with its own h (block steps' kicks,
/// and the retraction of a woken body's kick, h < 0); returns the work each
/// force did, booked as [`kick`] books it.
pub(crate) fn kick_each(
    bodies: &mut Bodies,
    field: &ForceField,
    kicks: impl IntoIterator<Item = (usize, f64)>,
) -> StepWork {
    let mut work = StepWork::default();
    for (i, h) in kicks {
        let (ag, ap, av) = (
            field.state.gravity[i],
            field.state.pressure[i],
            field.state.viscosity[i],
        );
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
