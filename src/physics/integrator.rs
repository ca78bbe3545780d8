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
use serde::{Deserialize, Serialize};

use crate::physics::bodies::Bodies;
use crate::physics::field::ForceField;

crate::choice! {
/// The time integrator.
#[derive(Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator: "integrator" {
    /// The cheapest method that meets the run's energy tolerance, chosen when
    /// the simulation starts from what `larson bench precision` measured
    /// ([`Integrator::resolve`]; default).
    #[default]
    Auto => "auto",
    /// Kick-drift-kick leapfrog, second order, symplectic for gravity.
    /// Known failure: with a fixed step, close approaches break its energy accuracy.
    Leapfrog => "leapfrog",
    /// Drift-kick-drift leapfrog, second order, symplectic: x += v h/2;
    /// evaluate; v += a h; x += v h/2 (REBOUND's `leapfrog`). One evaluation
    /// a step, as kick-drift-kick, but at the half step, so the field at the
    /// step's end is evaluated only when something reads it (a recorder,
    /// `--max-energy-error`, the run's end). Gravity only, no merging: the
    /// gas forces and the capture test read the field at the step's end.
    LeapfrogDkd => "leapfrog-dkd",
    /// Explicit (forward) Euler, first order: x += v h with the old v, then
    /// v += a(x_old) h. The baseline that fails: not symplectic, it gains
    /// energy in every orbit, so bound orbits spiral outwards.
    Euler => "euler",
    /// Classical Runge–Kutta, fourth order, four force evaluations a step.
    /// Known failure: not symplectic, so its energy error drifts secularly over
    /// many orbits, and it is four times the cost of leapfrog per step.
    Rk4 => "rk4",
    /// Yoshida's fourth-order composition of three leapfrog steps
    /// (w1 h, w0 h, w1 h with w1 = 1/(2 − 2^(1/3)), w0 = 1 − 2 w1), symplectic
    /// for gravity. Known failure: the middle substep runs backwards in time
    /// (w0 < 0), which the one-sided viscosity and the merging do not tolerate
    /// well; it is meant for gravity-dominated accuracy.
    Yoshida4 => "yoshida4",
    /// IAS15 (Rein & Spiegel 2015): 15th-order Gauss–Radau with a
    /// predictor–corrector and its own step control (`--epsilon`), to
    /// machine precision on smooth forces ([`crate::physics::ias15`]).
    /// Gravity only (with or without merging): the neighbour pressure and
    /// the one-sided viscosity are not smooth, and with them its step
    /// collapses, so it is refused with gas and `auto` never chooses it there.
    Ias15 => "ias15",
}
}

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

    /// What `auto` runs: the cheapest method whose expected error meets
    /// `tolerance` (relative energy error for gravity only, the energy-budget
    /// residual with gas) at the adaptive step's `eta`. Other methods resolve
    /// to themselves.
    ///
    /// With gas (`gas` = pressure or viscosity on): leapfrog, whatever the
    /// tolerance. On the fig2 chart (docs/speed-and-accuracy.md) its
    /// curve lies below every other method's at every residual measured
    /// (4·10⁻² … 3·10⁻⁴): RK4 and Yoshida-4 cost 3–4× as much for the same
    /// residual, because the one-sided viscosity and the merging, not the
    /// integrator's order, set the residual; Euler breaks the budget (> 1).
    ///
    /// Gravity only: leapfrog when its expected error c η^p at this η
    /// ([`AUTO_MODEL`]) meets the tolerance, otherwise IAS15 at the ε
    /// [`ias15_epsilon_for`] gives for the tolerance. On the gravity-only
    /// Plummer N = 150 chart (docs/speed-and-accuracy.md) IAS15's curve lies
    /// below RK4's and Yoshida-4's at every error they reach, by 2–10×, so
    /// neither is chosen any more; Euler never was.
    pub fn resolve(self, gas: bool, eta: f64, tolerance: f64) -> Integrator {
        if self != Integrator::Auto {
            return self;
        }
        if gas || AUTO_MODEL[0].error(eta) <= tolerance {
            return Integrator::Leapfrog;
        }
        Integrator::Ias15
    }
}

/// The ε for which IAS15 is expected to meet `tolerance` (relative energy
/// error): the fit error = 5.4·10⁻² ε^3.5 to the Plummer N = 150 chart to
/// t = 2 (ε = 0.1 gave 1.7·10⁻⁵, 10⁻² gave 3.5·10⁻⁸, 10⁻³ gave 1.6·10⁻¹²;
/// to t = 1 the errors were 40–4000× smaller: at loose ε the close
/// encounters, more than ε, set the error), asked of tolerance / 100 (two
/// decades cost IAS15 only 100^{1/7} ≈ 1.9× the steps), kept within the ε
/// measured (10⁻¹ … 10⁻⁶).
pub fn ias15_epsilon_for(tolerance: f64) -> f64 {
    (tolerance / 100.0 / 5.4e-2)
        .powf(1.0 / 3.5)
        .clamp(1e-6, 0.1)
}

/// A method's measured cost and error model, for [`Integrator::resolve`].
#[derive(Debug, Clone, Copy)]
pub struct MethodModel {
    /// The method.
    pub integrator: Integrator,
    /// Wall time per step relative to leapfrog's.
    pub cost_per_step: f64,
    /// Error at η = 1 of the fit error = c η^p.
    pub c: f64,
    /// Exponent of the fit.
    pub p: f64,
}

impl MethodModel {
    /// The expected error at `eta`.
    pub fn error(&self, eta: f64) -> f64 {
        self.c * eta.powf(self.p)
    }
}

/// Gravity-only models of the adaptive-step methods, in order of cost, fitted to
/// `larson bench precision --ic docs/ic/plummer-150.csv --gravity-only
/// --softening 0.01 --t-end-code 2` (η = 0.2 … 0.025; `docs/precision/plummer-150.csv`):
/// leapfrog 133 µs a step, Yoshida-4 419, RK4 563.
pub const AUTO_MODEL: [MethodModel; 3] = [
    MethodModel {
        integrator: Integrator::Leapfrog,
        cost_per_step: 1.0,
        c: 1.89e-3,
        p: 2.14,
    },
    MethodModel {
        integrator: Integrator::Yoshida4,
        cost_per_step: 3.15,
        c: 3.77e-2,
        p: 4.73,
    },
    MethodModel {
        integrator: Integrator::Rk4,
        cost_per_step: 4.23,
        c: 1.01e-3,
        p: 4.90,
    },
];

/// How the step size is chosen.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub enum StepSize {
    /// Global adaptive step from the criteria of [`crate::physics::timestep`] (default).
    #[default]
    Adaptive,
    /// A fixed step, code units.
    Fixed(f64),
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
        field.gravity.clone(),
        field.pressure.clone(),
        field.viscosity.clone(),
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
