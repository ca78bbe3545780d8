//! The one parameters struct of a run. Every field documents its meaning, unit
//! and default; [`Params::validate`] refuses a bad value before any work is done,
//! naming the CLI flag and the accepted range.
//!
//! Units throughout: G = 1, total mass M = 1, initial cloud radius R0 = 1
//! (docs/physics.md). Times on the command line are in free-fall times
//! t_ff = π / (2√2) code units; [`crate::physics::units`] converts.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

// The closed choices and limits the parameters name, defined here so that
// this module depends on no other part of the physics (their behaviour is
// implemented where it runs: `integrator`, `forces::gravity`, `auto`).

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

crate::choice! {
/// Whether every body takes the one global step or a step of its own.
#[derive(Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TimeSteps: "time steps" {
    /// Every body takes the global adaptive step, the smallest any body
    /// needs (default; the paper's scheme).
    #[default]
    Global => "global",
    /// Individual power-of-two ("block") steps: each body steps by
    /// dt_max / 2^k, k the coarsest level within its own step
    /// ([`crate::physics::timestep::per_body`]), with the neighbour limiter
    /// (the two ends of a neighbour pair at most two levels apart) and
    /// waking; kick-drift-kick leapfrog only (docs/time-steps.md).
    Block => "block",
    /// Block steps without the neighbour limiter: a slow body next to a
    /// fast one keeps its long step. For comparison only: it is the scheme
    /// `tests/physics/failures.rs` shows failing.
    BlockNoLimiter => "block-no-limiter",
    /// Global below [`BLOCK_FROM_N`] bodies, block from there.
    Auto => "auto",
}
}

/// η of global steps when `--eta` is not given: the value the paper-N
/// tables and every global sweep were run at.
pub const DEFAULT_ETA: f64 = 0.05;

/// η of block steps when `--eta` is not given. Chosen from the energy
/// budget of 16 N = 1 500 runs to 4 t_ff: at 0.05 six of them end above the
/// 10⁻³ tolerance, at 0.035 none (docs/time-steps.md).
pub const DEFAULT_BLOCK_ETA: f64 = 0.035;

/// Bodies from which `--time-steps auto` takes block steps: a choice, not
/// a measured crossover (block steps are faster from N = 150 on, but gain
/// only 8–15 % there and conserve momentum only to 10⁻³; docs/time-steps.md).
pub const BLOCK_FROM_N: usize = 1_000;

impl TimeSteps {
    /// What a run of `n` bodies takes: `auto` resolved by [`BLOCK_FROM_N`].
    pub(crate) fn resolve(self, n: usize) -> TimeSteps {
        match self {
            TimeSteps::Auto if n >= BLOCK_FROM_N => TimeSteps::Block,
            TimeSteps::Auto => TimeSteps::Global,
            s => s,
        }
    }

    /// The η a run with these (resolved) time steps takes when `--eta` is
    /// not given: [`DEFAULT_ETA`] for global steps, [`DEFAULT_BLOCK_ETA`]
    /// for block steps.
    pub fn default_eta(self) -> f64 {
        if self.is_block() {
            DEFAULT_BLOCK_ETA
        } else {
            DEFAULT_ETA
        }
    }

    /// Whether these are block steps (with or without the limiter).
    pub(crate) fn is_block(self) -> bool {
        matches!(self, TimeSteps::Block | TimeSteps::BlockNoLimiter)
    }

    /// Whether this is the default, global steps (left out of a run's
    /// parameters when written, so files of global runs are as before).
    pub(crate) fn is_global(&self) -> bool {
        *self == TimeSteps::Global
    }
}

/// How the step size is chosen.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub enum StepSize {
    /// Global adaptive step from the criteria of [`crate::physics::timestep`] (default).
    #[default]
    Adaptive,
    /// A fixed step, code units; accepted [`range::DT`].
    Fixed(f64),
}

crate::choice! {
/// The pair kernel. Closed choice, detected at run time.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kernel: "kernel" {
    /// Portable scalar loop: 1/√r² by `sqrt` and a division. The reference.
    Scalar => "scalar",
    /// 256-bit AVX2 + FMA, four pairs a vector; 1/√r² from the hardware's
    /// single-precision estimate refined to double precision (x86-64 only).
    Avx2 => "avx2",
    /// 512-bit AVX-512F, eight pairs a vector: the AVX2 kernel's
    /// arithmetic lane for lane, so bitwise its results (x86-64 only).
    Avx512 => "avx512",
    /// 512-bit AVX-512F with its own rounding: 1/√r² from the
    /// double-precision estimate and two refinement steps, eight-lane sums,
    /// masked tails; the fastest, not bitwise the AVX2 kernel (x86-64 only).
    Avx512Fast => "avx512-fast",
}
}

/// IAS15's accuracy parameter ε: default, and what `--epsilon` accepts.
pub(crate) const DEFAULT_EPSILON: f64 = 1e-9;

/// The default opening angle.
pub(crate) const DEFAULT_THETA: f64 = 0.5;

/// The most bodies a simulation holds, from `--n` or an `--ic` file alike.
pub const MAX_BODIES: usize = 100_000;

/// Global factor between the virial value of C² and the C² applied (the
/// scheme's one calibration constant). Default 0.58, fixed once by the
/// procedure in `docs/calibration.md` (fitted with the counting rule to
/// Tables 1 and 2 jointly on seeds 1–16, the rule chosen by its score on
/// seeds the fit did not use); never tuned per cell or per scene.
pub const DEFAULT_PRESSURE_CALIBRATION: f64 = 0.58;

/// The counting rule's floor: a merged body of fewer particles is never an
/// object (`docs/calibration.md`).
pub const DEFAULT_MIN_PARTICLES: u32 = 2;

/// The counting rule chosen with f: a merged body is an object from this
/// fraction of the cloud's initial Jeans mass (and at least
/// [`DEFAULT_MIN_PARTICLES`] particles): [`Params::object_min_particles`].
pub const DEFAULT_MIN_JEANS_FRACTION: f64 = 0.1;

/// The initial Jeans mass of a cloud of `n` particles at `alpha`, in
/// particles: N (2α)^(3/2), from M / M_J = (2α)^(−3/2).
pub(crate) fn jeans_particles(alpha: f64, n: usize) -> f64 {
    n as f64 * (2.0 * alpha).powf(1.5)
}

/// Which forces act. All on by default; `--gravity-only` switches pressure and
/// viscosity off, for comparisons with pure N-body codes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ForceSwitches {
    /// Inverse-square gravity between all pairs. Default on.
    pub gravity: bool,
    /// Pressure C²/r between neighbour pairs (eq. 1). Default on.
    pub pressure: bool,
    /// Shock viscosity Q u_r²/r between approaching neighbour pairs (eq. 2). Default on.
    pub viscosity: bool,
}

impl Default for ForceSwitches {
    fn default() -> Self {
        Self {
            gravity: true,
            pressure: true,
            viscosity: true,
        }
    }
}

/// Accuracy parameters of the adaptive global step (see [`crate::physics::timestep`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepControl {
    /// Courant-like safety factor for the acceleration, approach and sound-crossing
    /// criteria. Dimensionless, accepted [`range::ETA`]. Default
    /// [`DEFAULT_ETA`] (0.05) here; the command line and the sweep take
    /// [`TimeSteps::default_eta`] of the steps the run takes
    /// ([`Params::default_eta`]), 0.035 for block steps.
    pub eta: f64,
    /// Fraction of the viscous-overshoot limit r / (Q |u_r|) a step may use.
    /// Dimensionless, default 0.5, accepted [`range::ETA_VISCOUS`].
    pub eta_viscous: f64,
    /// Apply the viscous-overshoot limit at all. Default true; off only to show
    /// the failure it guards against.
    pub viscous_limit: bool,
    /// Largest step, code units. Default 0.01 (≈ 0.009 t_ff). IAS15 is
    /// bounded by its ε alone (it tries its first step at dt_max).
    pub dt_max: f64,
    /// Smallest step before the run is stopped as collapsed, code units. Default 1e-9.
    pub dt_min: f64,
    /// IAS15's accuracy parameter ε (`--epsilon`): the largest |b₆| relative
    /// to the largest acceleration a step may leave. Dimensionless, default
    /// 1e-9 (Rein & Spiegel 2015), accepted [`range::EPSILON`]. Only IAS15 reads it.
    #[serde(default = "default_epsilon")]
    pub epsilon: f64,
}

fn default_epsilon() -> f64 {
    DEFAULT_EPSILON
}

impl Default for StepControl {
    fn default() -> Self {
        Self {
            eta: DEFAULT_ETA,
            eta_viscous: 0.5,
            viscous_limit: true,
            dt_max: 0.01,
            dt_min: 1e-9,
            epsilon: default_epsilon(),
        }
    }
}

/// Everything that defines a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Params {
    /// Number of equal-mass particles N. Default 150; accepted [`range::N`].
    pub n: usize,
    /// α = E_thermal / |W| of the initial configuration. Default 0.25; accepted [`range::ALPHA`].
    pub alpha: f64,
    /// β = E_rot / |W| of the initial configuration. Default 0.30; accepted [`range::BETA`].
    pub beta: f64,
    /// Seed of the ChaCha8 generator that places the particles. Default 1.
    pub seed: u64,
    /// End time in free-fall times. Default 4.0; accepted [`range::T_END_TFF`].
    pub t_end_tff: f64,
    /// Each particle interacts with its k nearest neighbours, pairs counted once.
    /// Default 1 (the paper's ≈ 1.5 partners); 3 for the Fig. 6 variant; accepted
    /// [`range::NEIGHBOURS`], below N.
    pub neighbours: usize,
    /// Viscosity coefficient Q of eq. (2). Dimensionless, default 0.5; accepted [`range::Q`].
    pub q: f64,
    /// Capture radius r_c: bodies closer than this merge. Code units, default
    /// R0/200 = 0.005; 0 disables merging; accepted [`range::CAPTURE_RADIUS`].
    pub capture_radius: f64,
    /// Plummer softening length ε of gravity. Code units, default 0; accepted [`range::SOFTENING`].
    pub softening: f64,
    /// Factor between the virial C² and the applied C². Default
    /// [`DEFAULT_PRESSURE_CALIBRATION`]; accepted [`range::PRESSURE_CALIBRATION`]
    /// (the flag: [`range::PRESSURE_CALIBRATION_FLAG`]).
    pub pressure_calibration: f64,
    /// A merged body counts as an object from this many particles (the
    /// rule's floor). Default [`DEFAULT_MIN_PARTICLES`] = 2; accepted ≥ 2.
    pub min_particles: u32,
    /// A merged body counts as an object from this fraction of the initial
    /// Jeans mass N (2α)^(3/2) particles, and from `min_particles` at least
    /// ([`Params::object_min_particles`]). Default
    /// [`DEFAULT_MIN_JEANS_FRACTION`] = 0.1, chosen with f
    /// (docs/calibration.md); 0 counts by particles alone (and is what
    /// parameters written before this field read as); accepted
    /// [`range::MIN_JEANS_FRACTION`].
    #[serde(default)]
    pub min_jeans_fraction: f64,
    /// Radius R of a rigid, reflecting spherical wall centred on the origin
    /// (the bounded gas sphere of the paper's §2 checks; see [`crate::physics::wall`]).
    /// Code units, default 0 = no wall; accepted [`range::WALL_RADIUS`].
    #[serde(default)]
    pub wall_radius: f64,
    /// Which forces act. Default all.
    pub forces: ForceSwitches,
    /// Which neighbour pairs push: the union of every body's k nearest, each
    /// pair once (default), or every body's own pairs, a mutual pair twice
    /// (docs/physics.md, "Which pairs push").
    #[serde(default)]
    pub pair_rule: PairRule,
    /// Factor on the pressure force of a pair one of whose bodies is merged
    /// (2 or more particles): 1 (default) is eq. (1) for every pair, 0 leaves
    /// merged bodies out of the pressure (the viscosity still acts).
    /// Accepted [`range::MERGED_PRESSURE`].
    #[serde(default = "default_merged_pressure")]
    pub merged_pressure: f64,
    /// The time integrator. Default `auto`: resolved when the simulation
    /// starts to the cheapest method meeting `tolerance`
    /// ([`Integrator::resolve`]).
    pub integrator: Integrator,
    /// The energy error the run is meant to stay within, relative to |E0|:
    /// the relative energy error for gravity only, the energy-budget residual
    /// with gas. Only `auto` reads it. Default 1e-3; accepted [`range::TOLERANCE`].
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// The gravity pair kernel. Default `None`: chosen when the run starts
    /// ([`crate::physics::forces::gravity::Kernel::default_for`]: with gas the
    /// fastest that gives the AVX2 kernel's bits, gravity only the fastest)
    /// and recorded as `Some`. The
    /// kernels agree to round-off, but a fragmentation run is chaotic, so to
    /// reproduce a run bitwise on another CPU pass the kernel it used
    /// (`scalar` runs everywhere).
    #[serde(default)]
    pub kernel: Option<Kernel>,
    /// How gravity is summed: `auto` (default; resolved when the run starts
    /// by [`GravitySolver::resolve`]), `direct` (every pair) or `tree`
    /// (Barnes–Hut at opening angle `theta`).
    /// (A file from before this field was summed directly, and reads so.)
    #[serde(default = "direct")]
    pub gravity_solver: GravitySolver,
    /// The tree's opening angle θ. Default 0.5; accepted [`range::THETA`].
    #[serde(default = "default_theta")]
    pub theta: f64,
    /// Adaptive (default) or fixed step.
    pub step_size: StepSize,
    /// Accuracy of the adaptive step.
    pub step_control: StepControl,
    /// One global step (default) or block steps (`auto` resolved when the
    /// run starts, from [`BLOCK_FROM_N`] bodies). Left out of the written
    /// parameters when global.
    #[serde(default, skip_serializing_if = "TimeSteps::is_global")]
    pub time_steps: TimeSteps,
}

fn direct() -> GravitySolver {
    GravitySolver::Direct
}

fn default_theta() -> f64 {
    DEFAULT_THETA
}

crate::choice! {
    /// How gravity is summed.
    #[derive(Serialize, Deserialize, Default)]
    #[serde(rename_all = "kebab-case")]
    pub enum GravitySolver: "gravity solver" {
        /// Direct below [`TREE_FROM_N`] bodies, the tree from there (the
        /// measured crossover of `larson bench scaling`).
        #[default]
        Auto => "auto",
        /// Every pair, exact to rounding (the paper's method).
        Direct => "direct",
        /// Barnes–Hut at opening angle `--theta`.
        Tree => "tree",
    }
}

/// Bodies from which `auto` sums gravity by the tree: the crossover of a whole
/// step, direct against tree, measured by `larson bench scaling --n
/// 1000,2000,3000,4000,6000,8000 --steps 5` (docs/speed-and-accuracy.md,
/// "Scaling", gives the figures and the machine).
pub const TREE_FROM_N: usize = 5_000;

impl GravitySolver {
    /// What a run of `n` bodies uses: `auto` resolved by [`TREE_FROM_N`].
    pub fn resolve(self, n: usize) -> GravitySolver {
        match self {
            GravitySolver::Auto if n >= TREE_FROM_N => GravitySolver::Tree,
            GravitySolver::Auto => GravitySolver::Direct,
            s => s,
        }
    }
}

fn default_tolerance() -> f64 {
    1e-3
}

fn default_merged_pressure() -> f64 {
    1.0
}

impl Params {
    /// The fewest particles of an object: max(`min_particles`,
    /// ⌈`min_jeans_fraction` × N (2α)^(3/2)⌉).
    pub fn object_min_particles(&self) -> u32 {
        let jeans = (self.min_jeans_fraction * jeans_particles(self.alpha, self.n)).ceil();
        self.min_particles
            .max(jeans.clamp(0.0, u32::MAX as f64) as u32)
    }
}

crate::choice! {
    /// Which neighbour pairs push (the paper: "pressure forces act only
    /// between nearest neighbouring particles", which reads either way).
    #[derive(Serialize, Deserialize, Default)]
    #[serde(rename_all = "kebab-case")]
    pub enum PairRule: "pair rule" {
        /// The union of every body's k nearest, each pair pushing once.
        #[default]
        Union => "union",
        /// Every body's own k nearest push, so a mutual pair pushes twice:
        /// Σ r·F = 2 C² Σ_bodies k μ, whatever the pair graph does.
        OwnNeighbour => "own-neighbour",
    }
}

impl Default for Params {
    fn default() -> Self {
        Self {
            n: 150,
            alpha: 0.25,
            beta: 0.30,
            seed: 1,
            t_end_tff: 4.0,
            neighbours: 1,
            q: 0.5,
            capture_radius: 0.005,
            softening: 0.0,
            pressure_calibration: DEFAULT_PRESSURE_CALIBRATION,
            min_particles: DEFAULT_MIN_PARTICLES,
            min_jeans_fraction: DEFAULT_MIN_JEANS_FRACTION,
            wall_radius: 0.0,
            forces: ForceSwitches::default(),
            pair_rule: PairRule::Union,
            merged_pressure: 1.0,
            integrator: Integrator::default(),
            gravity_solver: GravitySolver::default(),
            theta: default_theta(),
            tolerance: default_tolerance(),
            kernel: None,
            step_size: StepSize::Adaptive,
            step_control: StepControl::default(),
            time_steps: TimeSteps::Global,
        }
    }
}

/// The interval a real parameter accepts, stated once: [`Params::validate`]
/// tests a value against it and words its error from it, and each field's
/// documentation names its constant in [`range`] (whose value the API
/// documentation shows).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Accepted {
    /// Lower bound.
    pub lo: f64,
    /// Whether the lower bound itself is accepted.
    pub lo_included: bool,
    /// Upper bound.
    pub hi: f64,
    /// Whether the upper bound itself is accepted.
    pub hi_included: bool,
}

impl Accepted {
    /// [lo, hi].
    pub const fn closed(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            lo_included: true,
            hi,
            hi_included: true,
        }
    }
    /// [lo, hi).
    pub const fn below(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            lo_included: true,
            hi,
            hi_included: false,
        }
    }
    /// (lo, hi].
    pub const fn above(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            lo_included: false,
            hi,
            hi_included: true,
        }
    }

    /// Whether `x` is finite and inside.
    pub fn contains(&self, x: f64) -> bool {
        let lo = if self.lo_included {
            x >= self.lo
        } else {
            x > self.lo
        };
        let hi = if self.hi_included {
            x <= self.hi
        } else {
            x < self.hi
        };
        x.is_finite() && lo && hi
    }

    /// The interval in words, for `name`: "0 <= alpha < 1".
    pub fn describe(&self, name: &str) -> String {
        let op = |included: bool| if included { "<=" } else { "<" };
        format!(
            "{} {} {name} {} {}",
            self.lo,
            op(self.lo_included),
            op(self.hi_included),
            self.hi
        )
    }
}

/// The accepted interval of every real parameter ([`Accepted`]).
pub mod range {
    use super::Accepted;

    /// α, `--alpha`.
    pub const ALPHA: Accepted = Accepted::below(0.0, 1.0);
    /// β, `--beta`.
    pub const BETA: Accepted = Accepted::below(0.0, 1.0);
    /// The end time, `--t-end`, free-fall times.
    pub const T_END_TFF: Accepted = Accepted::above(0.0, 100.0);
    /// Q, `--q`.
    pub const Q: Accepted = Accepted::closed(0.0, 10.0);
    /// r_c, `--capture-radius`, R0 (0 disables merging).
    pub const CAPTURE_RADIUS: Accepted = Accepted::below(0.0, 1.0);
    /// ε, `--softening`, R0.
    pub const SOFTENING: Accepted = Accepted::below(0.0, 1.0);
    /// `--merged-pressure`.
    pub const MERGED_PRESSURE: Accepted = Accepted::closed(0.0, 1.0);
    /// The library's guard on the pressure calibration f: wider than the
    /// flag's [`PRESSURE_CALIBRATION_FLAG`], because the oscillation check
    /// rescales f by the relaxed gas's pair count (about 1.2×) to hold C².
    pub const PRESSURE_CALIBRATION: Accepted = Accepted::above(0.0, 10.0);
    /// `--pressure-calibration`, wherever it is given (`run`, `validate`, `sweep`).
    pub const PRESSURE_CALIBRATION_FLAG: Accepted = Accepted::above(0.0, 5.0);
    /// `--tolerance`.
    pub const TOLERANCE: Accepted = Accepted::above(0.0, 1.0);
    /// The wall's radius, R0 (0: no wall).
    pub const WALL_RADIUS: Accepted = Accepted::closed(0.0, 100.0);
    /// `--min-jeans-fraction` (0 counts by `--min-particles` alone).
    pub const MIN_JEANS_FRACTION: Accepted = Accepted::closed(0.0, 10.0);
    /// A fixed step, `--dt`, code units.
    pub const DT: Accepted = Accepted::above(0.0, 1.0);
    /// η, `--eta`.
    pub const ETA: Accepted = Accepted::above(0.0, 1.0);
    /// θ, `--theta`.
    pub const THETA: Accepted = Accepted::above(0.0, 1.0);
    /// IAS15's ε, `--epsilon`.
    pub const EPSILON: Accepted = Accepted::above(0.0, 1.0);
    /// The viscous-overshoot fraction.
    pub const ETA_VISCOUS: Accepted = Accepted::above(0.0, 1.0);
    /// N, `--n`: an integer from 2 to [`super::MAX_BODIES`].
    pub const N: std::ops::RangeInclusive<usize> = 2..=super::MAX_BODIES;
    /// k, `--neighbours`: an integer in this range and below N.
    pub const NEIGHBOURS: std::ops::RangeInclusive<usize> = 1..=16;
}

/// The largest factor `--pressure-calibration` accepts
/// ([`range::PRESSURE_CALIBRATION_FLAG`]).
pub const PRESSURE_CALIBRATION_MAX: f64 = range::PRESSURE_CALIBRATION_FLAG.hi;

/// Refuses a `--pressure-calibration` outside [`range::PRESSURE_CALIBRATION_FLAG`].
pub fn check_pressure_calibration(f: f64) -> Result<()> {
    check(
        "--pressure-calibration",
        f,
        range::PRESSURE_CALIBRATION_FLAG,
        "",
    )
}

/// Refuses `value` outside `range`, naming `name` and the interval (worded
/// for the flag without its dashes, or the field after `Params::`), and
/// `note` after it.
fn check(name: &'static str, value: f64, range: Accepted, note: &str) -> Result<()> {
    if range.contains(value) {
        return Ok(());
    }
    let short = name
        .strip_prefix("--")
        .or_else(|| name.rsplit('.').next().filter(|_| name.contains('.')))
        .or_else(|| name.strip_prefix("Params::"))
        .unwrap_or(name);
    let accepted = range.describe(short);
    Err(Error::invalid(
        name,
        value,
        if note.is_empty() {
            accepted
        } else {
            format!("{accepted} ({note})")
        },
    ))
}

impl Params {
    /// Refuses any value outside its range ([`range`]), naming the flag.
    pub fn validate(&self) -> Result<()> {
        if !range::N.contains(&self.n) {
            return Err(Error::invalid(
                "--n",
                self.n,
                format!("an integer from {} to {}", range::N.start(), range::N.end()),
            ));
        }
        check("--alpha", self.alpha, range::ALPHA, "")?;
        check("--beta", self.beta, range::BETA, "")?;
        check(
            "--t-end",
            self.t_end_tff,
            range::T_END_TFF,
            "free-fall times",
        )?;
        if !range::NEIGHBOURS.contains(&self.neighbours) || self.neighbours >= self.n {
            return Err(Error::invalid(
                "--neighbours",
                self.neighbours,
                format!(
                    "an integer from {} to {} and below N = {}",
                    range::NEIGHBOURS.start(),
                    range::NEIGHBOURS.end(),
                    self.n
                ),
            ));
        }
        check("--q", self.q, range::Q, "")?;
        check(
            "--capture-radius",
            self.capture_radius,
            range::CAPTURE_RADIUS,
            "0 disables merging",
        )?;
        check("--softening", self.softening, range::SOFTENING, "")?;
        check(
            "--merged-pressure",
            self.merged_pressure,
            range::MERGED_PRESSURE,
            "a factor on the pressure of pairs with a merged body",
        )?;
        check(
            "Params::pressure_calibration",
            self.pressure_calibration,
            range::PRESSURE_CALIBRATION,
            "the library's guard; the flag accepts up to 5",
        )?;
        check("--tolerance", self.tolerance, range::TOLERANCE, "")?;
        if let Some(k) = self.kernel.filter(|k| !k.available()) {
            return Err(Error::invalid(
                "--kernel",
                k.name(),
                "a kernel this CPU runs (scalar runs everywhere)",
            ));
        }
        check(
            "Params::wall_radius",
            self.wall_radius,
            range::WALL_RADIUS,
            "0: no wall; R0",
        )?;
        if self.min_particles < 2 || self.min_particles as usize > self.n {
            return Err(Error::invalid(
                "--min-particles",
                self.min_particles,
                format!("an integer from 2 to N = {} (no object could form)", self.n),
            ));
        }
        check(
            "--min-jeans-fraction",
            self.min_jeans_fraction,
            range::MIN_JEANS_FRACTION,
            "of the initial Jeans mass; 0 counts by --min-particles alone",
        )?;
        if let StepSize::Fixed(dt) = self.step_size {
            check("--dt", dt, range::DT, "code units")?;
        }
        let sc = &self.step_control;
        check("--eta", sc.eta, range::ETA, "")?;
        if self.integrator == Integrator::Ias15 && (self.forces.pressure || self.forces.viscosity) {
            return Err(Error::invalid(
                "--integrator",
                "ias15 with pressure or viscosity on",
                "ias15 for gravity only (--gravity-only, or --no-pressure and --no-viscosity): the neighbour pressure and the one-sided viscosity are not smooth in time, and its step collapses on them (fig2: below 1e-9 within 23 steps); use leapfrog or auto with gas",
            ));
        }
        if self.integrator == Integrator::LeapfrogDkd
            && (self.forces.pressure || self.forces.viscosity || self.capture_radius > 0.0)
        {
            return Err(Error::invalid(
                "--integrator",
                "leapfrog-dkd with pressure, viscosity or merging on",
                "leapfrog-dkd for gravity only without merging (--gravity-only): it evaluates the forces at the half step, and the gas forces and the capture test need them at the step's end; use leapfrog",
            ));
        }
        self.check_time_steps()?;
        check("--theta", self.theta, range::THETA, "")?;
        check("--epsilon", sc.epsilon, range::EPSILON, "")?;
        check(
            "Params::step_control.eta_viscous",
            sc.eta_viscous,
            range::ETA_VISCOUS,
            "",
        )?;
        // The step's bounds depend on each other: worded here, once.
        if !(sc.dt_max > 0.0 && sc.dt_max.is_finite()) {
            return Err(Error::invalid(
                "Params::step_control.dt_max",
                sc.dt_max,
                "dt_max > 0 (code units)",
            ));
        }
        if !(sc.dt_min > 0.0 && sc.dt_min < sc.dt_max) {
            return Err(Error::invalid(
                "Params::step_control.dt_min",
                sc.dt_min,
                "0 < dt_min < dt_max (code units)",
            ));
        }
        Ok(())
    }

    /// Block steps are kick-drift-kick leapfrog on the adaptive criteria,
    /// without the wall: named block steps with anything else are refused,
    /// with the reason.
    fn check_time_steps(&self) -> Result<()> {
        match self.block_refusal() {
            Some((what, why)) if self.time_steps.is_block() => Err(Error::invalid(
                "--time-steps",
                format!("{} with {what}", self.time_steps.name()),
                format!("block steps with the adaptive step and leapfrog (or auto), without a wall: {why}"),
            )),
            _ => Ok(()),
        }
    }

    /// Why these parameters cannot take block steps (what, and why), or
    /// `None` if they can.
    fn block_refusal(&self) -> Option<(String, &'static str)> {
        match self.integrator {
            Integrator::Auto | Integrator::Leapfrog => {}
            Integrator::Ias15 => {
                return Some((
                    "--integrator ias15".into(),
                    "IAS15 chooses one step for all bodies from its own error control",
                ))
            }
            other => {
                return Some((
                    format!("--integrator {}", other.name()),
                    "block steps are kick-drift-kick leapfrog, whose kicks at the two ends of each body's step let bodies of different levels meet",
                ))
            }
        }
        if let StepSize::Fixed(dt) = self.step_size {
            return Some((
                format!("--dt {dt}"),
                "each body's step comes from the adaptive criteria",
            ));
        }
        if self.wall_radius > 0.0 {
            return Some((
                format!("a wall (radius {})", self.wall_radius),
                "a bounce between a body's two kicks is not handled on levels",
            ));
        }
        None
    }

    /// Resolves the time steps for a run of `n` bodies: `auto` is block
    /// steps from [`BLOCK_FROM_N`] bodies where block steps are possible,
    /// else global; block steps make the integrator leapfrog (the one they
    /// accept besides `auto`).
    pub(crate) fn resolve_time_steps(&mut self, n: usize) {
        self.time_steps = match self.time_steps {
            TimeSteps::Auto if self.block_refusal().is_some() => TimeSteps::Global,
            t => t.resolve(n),
        };
        if self.time_steps.is_block() {
            self.integrator = Integrator::Leapfrog;
        }
    }

    /// The η of [`TimeSteps::default_eta`] for the time steps a run of `n`
    /// bodies with these parameters takes ([`Params::time_steps_for`]).
    pub fn default_eta(&self, n: usize) -> f64 {
        self.time_steps_for(n).default_eta()
    }

    /// The time steps a run of `n` bodies with these parameters takes:
    /// `auto` resolved as the run resolves it (block from [`BLOCK_FROM_N`]
    /// bodies, global where block steps are refused).
    pub fn time_steps_for(&self, n: usize) -> TimeSteps {
        let mut p = self.clone();
        p.resolve_time_steps(n);
        p.time_steps
    }

    /// Number of Jeans masses in the initial cloud, M/M_J = (2α)^(-3/2).
    pub fn jeans_masses(&self) -> f64 {
        (2.0 * self.alpha).powf(-1.5)
    }

    /// Gravity only: pressure and viscosity off.
    pub fn gravity_only(mut self) -> Self {
        self.forces.pressure = false;
        self.forces.viscosity = false;
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_range_accepts_its_included_bounds_and_words_them() {
        for (r, text) in [
            (range::ALPHA, "0 <= alpha < 1"),
            (range::T_END_TFF, "0 < alpha <= 100"),
            (range::Q, "0 <= alpha <= 10"),
        ] {
            assert_eq!(r.describe("alpha"), text);
        }
        let all = [
            range::ALPHA,
            range::BETA,
            range::T_END_TFF,
            range::Q,
            range::CAPTURE_RADIUS,
            range::SOFTENING,
            range::MERGED_PRESSURE,
            range::PRESSURE_CALIBRATION,
            range::PRESSURE_CALIBRATION_FLAG,
            range::TOLERANCE,
            range::WALL_RADIUS,
            range::MIN_JEANS_FRACTION,
            range::DT,
            range::ETA,
            range::THETA,
            range::EPSILON,
            range::ETA_VISCOUS,
        ];
        for r in all {
            assert_eq!(r.contains(r.lo), r.lo_included, "{r:?}");
            assert_eq!(r.contains(r.hi), r.hi_included, "{r:?}");
            assert!(r.contains(0.5 * (r.lo + r.hi)), "{r:?}");
            assert!(!r.contains(f64::NAN) && !r.contains(r.hi + 1.0), "{r:?}");
        }
    }

    #[test]
    fn a_field_names_its_range_instead_of_restating_it() {
        // Every "accepted" in this file's docs names a constant of `range`
        // (or is an integer rule worded in `validate`), never an interval.
        let source = include_str!("params.rs");
        let restated: Vec<&str> = source
            .lines()
            .filter(|l| l.trim_start().starts_with("///"))
            .filter(|l| {
                l.split("accepted ")
                    .skip(1)
                    .any(|after| after.starts_with(['(', '[']) && !after.starts_with("[`"))
            })
            .collect();
        assert!(restated.is_empty(), "restated ranges: {restated:#?}");
    }

    #[test]
    fn defaults_are_valid() {
        Params::default().validate().unwrap();
    }

    #[test]
    fn each_bad_value_names_its_flag() {
        let cases: Vec<(Params, &str)> = vec![
            (
                Params {
                    alpha: -1.0,
                    ..Default::default()
                },
                "--alpha",
            ),
            (
                Params {
                    beta: 1.2,
                    ..Default::default()
                },
                "--beta",
            ),
            (
                Params {
                    n: 1,
                    ..Default::default()
                },
                "--n",
            ),
            (
                Params {
                    t_end_tff: 0.0,
                    ..Default::default()
                },
                "--t-end",
            ),
            (
                Params {
                    alpha: f64::NAN,
                    ..Default::default()
                },
                "--alpha",
            ),
            (
                Params {
                    neighbours: 0,
                    ..Default::default()
                },
                "--neighbours",
            ),
            (
                Params {
                    step_size: StepSize::Fixed(-1.0),
                    ..Default::default()
                },
                "--dt",
            ),
        ];
        for (p, flag) in cases {
            let msg = p.validate().unwrap_err().to_string();
            assert!(msg.starts_with(flag), "{msg}");
            assert!(msg.contains("accepted"), "{msg}");
        }
    }

    #[test]
    fn jeans_masses_match_table_1() {
        let p = Params {
            alpha: 0.1,
            ..Default::default()
        };
        assert!((p.jeans_masses() - 11.18).abs() < 0.01);
    }
}
