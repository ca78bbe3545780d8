//! The adaptive global step: the smallest of four documented criteria, each a
//! fraction of a local time scale.
//!
//! - acceleration: h ≤ η sqrt(d_i / |a_i|), with d_i the body's nearest-neighbour distance;
//! - approach:     h ≤ η r_ij / |v_i − v_j| for every neighbour pair (the nearest body
//!   is always a neighbour, so every close encounter is covered);
//! - sound:        h ≤ η r_ij / C, the sound crossing of a neighbour separation;
//! - viscous overshoot: h ≤ η_v r_ij / (Q |u_r|) for approaching pairs. A half-kick
//!   of h/2 changes the pair's relative radial velocity by 2 Q u_r² (h/2) / r
//!   (each body feels Q u_r²/r), which reverses the approach once h > r / (Q|u_r|):
//!   the viscous force, meant only to stop an approach, would push the pair apart.
//!
//! Then h ≤ dt_max. A step below dt_min stops the run ([`crate::Error::StepCollapsed`]).

use serde::{Deserialize, Serialize};

use crate::physics::bodies::Bodies;
use crate::physics::field::ForceField;
use crate::physics::params::StepControl;

/// Which criterion set the step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Limiter {
    /// dt_max.
    Maximum,
    /// Acceleration.
    Acceleration,
    /// Approach speed of a neighbour pair.
    Approach,
    /// Sound crossing.
    Sound,
    /// Viscous overshoot.
    Viscous,
    /// Fixed step.
    Fixed,
}

/// The adaptive step for the current state and what set it.
pub fn adaptive(bodies: &Bodies, field: &ForceField, control: &StepControl) -> (f64, Limiter) {
    let eta = control.eta;
    let mut best = (control.dt_max, Limiter::Maximum);
    let mut consider = |h: f64, why: Limiter| {
        if h < best.0 {
            best = (h, why);
        }
    };
    for i in 0..bodies.len() {
        let a = (field.gravity[i] + field.pressure[i] + field.viscosity[i]).length();
        if a > 0.0 && field.nearest[i].is_finite() {
            consider(eta * (field.nearest[i] / a).sqrt(), Limiter::Acceleration);
        }
    }
    let c = field.constants.c2.sqrt();
    let q = field.constants.q;
    let viscous_on = field.constants.forces.viscosity && q > 0.0 && control.viscous_limit;
    for p in &field.pair_forces {
        let v = (bodies.vel[p.i as usize] - bodies.vel[p.j as usize]).length();
        if v > 0.0 {
            consider(eta * p.r / v, Limiter::Approach);
        }
        if c > 0.0 && field.constants.forces.pressure {
            consider(eta * p.r / c, Limiter::Sound);
        }
        if viscous_on && p.u_r < 0.0 {
            consider(control.eta_viscous * p.r / (q * -p.u_r), Limiter::Viscous);
        }
    }
    best
}
