//! The full state of a run at a step, in double precision, to continue it
//! from there: bitwise the original run with the same parameters, or a
//! branch with changed step control, integrator, kernel or Q.
//!
//! Everything [`Simulation::step`] reads is here, the force field included:
//! the field at the end of a step is not a function of the final state
//! alone (the leapfrog evaluates the viscosity with the half-step
//! velocities, before the closing kick), so it is stored, not evaluated
//! again. Floats are written in their shortest round-trip decimal
//! (`serde_json` with `float_roundtrip`), so a checkpoint read back is bit
//! for bit the state that was written. No random numbers are drawn after
//! t = 0, so there is no generator state to keep.

use serde::{Deserialize, Serialize};

use std::sync::OnceLock;

use super::{Simulation, State};
use crate::error::{Error, Result};
use crate::physics::diagnostics::Diagnostics;
pub use crate::physics::field::FieldState;
use crate::physics::field::ForceField;
use crate::physics::params::Params;

/// The version of the checkpoint layout written now.
pub const CHECKPOINT_VERSION: u32 = 1;

/// A run's full state at one step: the [`State`], the step's diagnostics,
/// the field's state and the integrator's. Written as one JSON object (the
/// state's fields at its top level, as in every version-1 checkpoint).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// Layout version ([`CHECKPOINT_VERSION`]).
    pub version: u32,
    /// The run's state.
    #[serde(flatten)]
    pub state: State,
    /// The diagnostics of the step.
    pub diagnostics: Diagnostics,
    /// The force field as the step left it.
    pub field: FieldState,
    /// IAS15's polynomial and next step, when it integrates (absent in
    /// checkpoints of the other integrators and of older versions).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ias15: Option<crate::physics::ias15::Ias15>,
}

impl Checkpoint {
    /// Refuses a checkpoint whose content no run could have left, naming
    /// what is wrong: a checksum finds damage, not an edit, so the content
    /// is held to what `--ic` holds a file to (arrays of one length, at
    /// least two bodies, positive finite masses, finite positions and
    /// velocities, particle counts of 1 or more that fit the counter, unique
    /// ids, no two bodies at one place) and to the run's own bounds (C² ≥ 0,
    /// a time and step that are not absurd, no more bodies than the run's
    /// N).
    pub fn check_content(&self) -> Result<()> {
        let bad = |what: String| Err(Error::invalid("checkpoint", what, "the state a run leaves"));
        let b = &self.state.bodies;
        let n = b.id.len();
        let lengths = [
            b.mass.len(),
            b.pos.len(),
            b.vel.len(),
            b.spin.len(),
            b.particles.len(),
        ];
        if lengths.iter().any(|&l| l != n) {
            return bad(format!(
                "bodies with arrays of lengths {n} (ids) and {lengths:?}"
            ));
        }
        if !(2..=super::MAX_BODIES).contains(&n) {
            return bad(format!(
                "{n} bodies (2 to {} are accepted)",
                super::MAX_BODIES
            ));
        }
        if let Some(i) = (0..n).find(|&i| !(b.mass[i] > 0.0 && b.mass[i].is_finite())) {
            return bad(format!("body {} with mass {}", b.id[i], b.mass[i]));
        }
        if let Some(i) = (0..n)
            .find(|&i| !(b.pos[i].is_finite() && b.vel[i].is_finite() && b.spin[i].is_finite()))
        {
            return bad(format!(
                "body {} with a non-finite position, velocity or spin",
                b.id[i]
            ));
        }
        let total: u64 = b.particles.iter().map(|&p| u64::from(p)).sum();
        if b.particles.contains(&0) || total > u64::from(u32::MAX) {
            return bad(format!(
                "particle counts summing to {total}, or a body of 0"
            ));
        }
        // Bodies only merge: never more of them than the run began with.
        if n > self.state.params.n {
            return bad(format!(
                "{n} bodies in a run of N = {}",
                self.state.params.n
            ));
        }
        let mut ids = b.id.clone();
        ids.sort_unstable();
        if let Some(w) = ids.windows(2).find(|w| w[0] == w[1]) {
            return bad(format!("id {} twice", w[0]));
        }
        let mut at: Vec<[u64; 3]> = b
            .pos
            .iter()
            .map(|p| p.to_array().map(|c| (c + 0.0).to_bits()))
            .collect();
        at.sort_unstable();
        if at.windows(2).any(|w| w[0] == w[1]) {
            return bad("two bodies at one position".to_string());
        }
        let c2 = self.state.calibration.c2;
        if !(c2 >= 0.0 && c2.is_finite()) {
            return bad(format!("C² = {c2}"));
        }
        if !(self.state.time >= 0.0 && self.state.time <= 1e9) {
            return bad(format!("time {}", self.state.time));
        }
        if self.state.step > 1 << 53 {
            return bad(format!("step {}", self.state.step));
        }
        Ok(())
    }
}

/// FNV-1a (64 bit) of a checkpoint's JSON: recorded beside it, and checked
/// before a checkpoint read back is used.
pub fn checksum(json: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in json.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

impl Simulation {
    /// The full state now.
    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint {
            version: CHECKPOINT_VERSION,
            state: self.state.clone(),
            diagnostics: self.diagnostics().clone(),
            field: self.field.state.clone(),
            ias15: self.stepper.ias15().cloned(),
        }
    }

    /// The simulation at a checkpoint, with `params` (the checkpoint's, or
    /// a branch's: [`Checkpoint::branch_params`] checks what may change).
    pub fn from_checkpoint(cp: &Checkpoint, params: Params) -> Result<Self> {
        if cp.version != CHECKPOINT_VERSION {
            return Err(Error::invalid(
                "checkpoint version",
                cp.version,
                format!("{CHECKPOINT_VERSION} (this larson's)"),
            ));
        }
        params.validate()?;
        cp.check_content()?;
        let st = &cp.state;
        let mut params = params;
        params.resolve_time_steps(st.bodies.len());
        let mut field = ForceField::new(super::force_constants(&params, st.calibration.c2));
        if params.time_steps.is_block() {
            field.keep_choices();
        }
        // Evaluated (to size the buffers and check the checkpoint holds the
        // bodies' own positions), then the stored state put back.
        field.evaluate(&st.bodies);
        let f = &cp.field;
        let n = st.bodies.len();
        if [
            f.nearest.len(),
            f.gravity.len(),
            f.pressure.len(),
            f.viscosity.len(),
        ]
        .iter()
        .any(|&len| len != n)
        {
            return Err(Error::invalid(
                "checkpoint",
                "a field of another size",
                format!("one entry per body ({n})"),
            ));
        }
        field.state = f.clone();
        field.set_neighbours(super::needs_neighbours(&params), &st.bodies);
        // IAS15 continues from its stored polynomial; a branch onto it
        // starts one (trying dt_max first, as a new run does).
        let stepper = super::stepper::Stepper::resume(
            params.integrator,
            cp.ias15
                .clone()
                .filter(|_| st.params.integrator == params.integrator),
        );
        params.kernel = Some(field.constants.kernel);
        let d = &cp.diagnostics;
        Ok(Self {
            state: State {
                params,
                ..st.clone()
            },
            field,
            stepper,
            ws: super::Workspace::new(OnceLock::from(d.clone()), (d.dt, d.limiter)),
        })
    }
}

impl Checkpoint {
    /// The parameters of a branch from here: `wanted` is the checkpoint's
    /// parameters with the user's changes. Step control, integrator,
    /// tolerance, kernel, Q, the counting rule and the end time may change;
    /// anything that defined the cloud or its calibration may not, and is
    /// refused naming the flag and why.
    pub fn branch_params(&self, wanted: &Params) -> Result<Params> {
        let p = &self.state.params;
        let fixed: [(&str, bool, &str); 11] = [
            ("--n", wanted.n != p.n, "N is the cloud itself"),
            (
                "--alpha",
                wanted.alpha != p.alpha,
                "alpha set the calibration of C at t = 0",
            ),
            (
                "--beta",
                wanted.beta != p.beta,
                "beta set the initial rotation",
            ),
            (
                "--seed",
                wanted.seed != p.seed,
                "the seed placed the particles at t = 0",
            ),
            (
                "--neighbours",
                wanted.neighbours != p.neighbours,
                "the neighbour rule set the calibration of C",
            ),
            (
                "--pressure-calibration",
                wanted.pressure_calibration != p.pressure_calibration,
                "C² was fixed at t = 0",
            ),
            (
                "--pair-rule",
                wanted.pair_rule != p.pair_rule,
                "the pair rule set the calibration of C",
            ),
            (
                "--merged-pressure",
                wanted.merged_pressure != p.merged_pressure,
                "the scheme's pressure rule is part of the calibration",
            ),
            (
                "--softening",
                wanted.softening != p.softening,
                "softening changes the energy the budget is kept against",
            ),
            (
                "--gravity-only / --no-pressure / --no-viscosity",
                wanted.forces != p.forces,
                "the forces define the run's energy budget",
            ),
            (
                "--capture-radius",
                wanted.capture_radius != p.capture_radius,
                "merging bookkeeping (the energy offset) assumes one capture radius",
            ),
        ];
        if let Some((flag, _, why)) = fixed.iter().find(|f| f.1) {
            return Err(Error::invalid(
                flag,
                "a new value",
                format!("the checkpoint's own value only: it cannot change mid-run ({why}); a branch may change --dt, --eta, --epsilon, --integrator, --tolerance, --kernel, --q, --min-particles and --t-end"),
            ));
        }
        let t_now = crate::physics::units::code_to_tff(self.state.time);
        if wanted.t_end_tff <= t_now {
            return Err(Error::invalid(
                "--t-end",
                wanted.t_end_tff,
                format!("a time after the checkpoint's t = {t_now} t_ff"),
            ));
        }
        let mut out = wanted.clone();
        out.resolve_time_steps(self.state.bodies.len());
        out.resolve_auto();
        Ok(out)
    }
}
