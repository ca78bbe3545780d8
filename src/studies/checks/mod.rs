//! The paper's own checks of its scheme (Larson 1978, §2; each expected value
//! is derived in its module's docs, and docs/checks.md). Each check runs the
//! scheme, measures one number and holds it against the analytic expectation
//! with a stated tolerance; each module documents its boundary and measurement.
//!
//! - [`bounded`]: a static gas sphere in a reflecting wall — the wall pressure
//!   against ρc², and the fundamental radial oscillation period against 1.398 R/c;
//! - [`collapse`]: the isothermal collapse's ρ ∝ r⁻² envelope, the critical
//!   temperature α + β = ½, and the cold pressure-free collapse at t_ff;
//! - [`accretion`]: Fig. 1's disc thickness (≈ 10 % of its diameter) and the
//!   Reynolds number from the spiral-in time of its particles (≈ 50).
//!
//! Every check runs the same code at [`Fidelity::Full`] (`larson validate`) or
//! [`Fidelity::Fast`] (the tests): fewer particles or seeds, the same tolerance.

pub mod accretion;
pub mod bounded;
pub mod collapse;
pub mod fit;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::physics::observer::Observer;

/// How much work a check does; the tolerance is the same at both.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fidelity {
    /// `larson validate`: the sizes stated in each check's docs.
    Full,
    /// The tests: fewer particles, seeds or scan points.
    Fast,
}

/// How a check runs: its [`Fidelity`], and what a user may override to see how
/// a check responds (the tolerance never changes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Sizes and seeds.
    pub fidelity: Fidelity,
    /// Particles N in every check's runs instead of the fidelity's (bounded
    /// sphere 150, density slope 1000, critical scan 150, fig1 100); not the
    /// cold collapse's lattice. For resolution studies.
    pub n: Option<usize>,
    /// The pressure calibration factor f instead of the default
    /// ([`crate::physics::params::DEFAULT_PRESSURE_CALIBRATION`]), in every check's runs.
    pub pressure_calibration: Option<f64>,
    /// The pair rule instead of the default, in every check's runs.
    pub pair_rule: Option<crate::physics::params::PairRule>,
    /// The merged-pressure factor instead of the default, in every check's runs.
    pub merged_pressure: Option<f64>,
    /// The oscillation check's kick amplitude, in units of c, instead of
    /// [`bounded::AMPLITUDE`] (for its amplitude scan).
    pub amplitude: Option<f64>,
    /// Seeds of the oscillation check's ensemble instead of the fidelity's.
    pub seeds: Option<u64>,
}

impl From<Fidelity> for Settings {
    fn from(fidelity: Fidelity) -> Self {
        Self {
            fidelity,
            n: None,
            pressure_calibration: None,
            pair_rule: None,
            merged_pressure: None,
            amplitude: None,
            seeds: None,
        }
    }
}

impl Settings {
    /// `params` with the overridden N and calibration, if any.
    pub(crate) fn apply(&self, params: crate::Params) -> crate::Params {
        crate::Params {
            n: self.n.unwrap_or(params.n),
            pressure_calibration: self
                .pressure_calibration
                .unwrap_or(params.pressure_calibration),
            pair_rule: self.pair_rule.unwrap_or(params.pair_rule),
            merged_pressure: self.merged_pressure.unwrap_or(params.merged_pressure),
            ..params
        }
    }

    /// Refuses fewer than 10 particles or more than 20 000, and a calibration
    /// outside the flag's range, (0, 5] ([`crate::physics::params::PRESSURE_CALIBRATION_MAX`]).
    pub fn check(&self) -> Result<()> {
        if let Some(n) = self.n {
            if !(10..=20_000).contains(&n) {
                return Err(Error::invalid("--n", n, "10 to 20000"));
            }
        }
        if let Some(f) = self.pressure_calibration {
            crate::physics::params::check_pressure_calibration(f)?;
        }
        if let Some(s) = self.merged_pressure.filter(|s| !(0.0..=1.0).contains(s)) {
            return Err(Error::invalid("--merged-pressure", s, "a factor in [0, 1]"));
        }
        if let Some(k) = self.seeds.filter(|k| !(2..=10_000).contains(k)) {
            return Err(Error::invalid("--oscillation-seeds", k, "2 to 10000"));
        }
        if let Some(a) = self.amplitude.filter(|a| !(*a > 0.0 && *a <= 2.0)) {
            return Err(Error::invalid(
                "--amplitude",
                a,
                "0 < A <= 2 (the kick in units of c)",
            ));
        }
        Ok(())
    }
}

/// One of the paper's section-2 checks, in the order they run ([`Check::ALL`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Check {
    /// The wall pressure of a static sphere against ρc² ([`bounded`]).
    WallPressure,
    /// The fundamental radial oscillation period against 1.398 R/c ([`bounded`]).
    OscillationPeriod,
    /// The ρ ∝ r⁻² envelope of the isothermal collapse ([`collapse`]).
    DensitySlope,
    /// The critical temperature α + β = ½ ([`collapse`]).
    CriticalTemperature,
    /// Fig. 1's disc thickness, about 10 % of its diameter ([`accretion`]).
    DiscThickness,
    /// The Reynolds number from the disc's spiral-in time, about 50 ([`accretion`]).
    ReynoldsNumber,
    /// The cold pressure-free collapse at t_ff ([`collapse`]).
    ColdCollapse,
}

impl Check {
    /// Every check, in the order they run.
    pub const ALL: [Check; 7] = [
        Check::WallPressure,
        Check::OscillationPeriod,
        Check::DensitySlope,
        Check::CriticalTemperature,
        Check::DiscThickness,
        Check::ReynoldsNumber,
        Check::ColdCollapse,
    ];

    /// Its short name (`larson validate --only NAME`, the JSON's `name`).
    pub const fn name(self) -> &'static str {
        match self {
            Check::WallPressure => "wall-pressure",
            Check::OscillationPeriod => "oscillation-period",
            Check::DensitySlope => "density-slope",
            Check::CriticalTemperature => "critical-temperature",
            Check::DiscThickness => "disc-thickness",
            Check::ReynoldsNumber => "reynolds-number",
            Check::ColdCollapse => "cold-collapse",
        }
    }
}

impl std::fmt::Display for Check {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Check {
    type Err = Error;

    /// A check by its short name; anything else is refused, naming them all.
    fn from_str(name: &str) -> Result<Self> {
        Check::ALL
            .into_iter()
            .find(|c| c.name() == name)
            .ok_or_else(|| Error::invalid("--only", name, format!("one of {}", CHECKS.join(", "))))
    }
}

/// The checks' short names, in the order they run.
pub const CHECKS: [&str; 7] = {
    let mut names = [""; 7];
    let mut i = 0;
    while i < 7 {
        names[i] = Check::ALL[i].name();
        i += 1;
    }
    names
};

/// The outcome of one check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckResult {
    /// Which check (its short name in JSON).
    pub name: Check,
    /// What is measured, with its unit.
    pub quantity: &'static str,
    /// The measured value.
    pub measured: f64,
    /// The expected value.
    pub expected: f64,
    /// The accepted range, inclusive.
    pub accepted: (f64, f64),
    /// The tolerance in words (e.g. "±5 %").
    pub tolerance: &'static str,
    /// measured ∈ accepted.
    pub passed: bool,
    /// How it was measured, and anything worth knowing.
    pub detail: String,
}

impl CheckResult {
    fn new(
        name: Check,
        quantity: &'static str,
        measured: f64,
        expected: f64,
        accepted: (f64, f64),
        tolerance: &'static str,
        detail: String,
    ) -> Self {
        let passed = measured.is_finite() && measured >= accepted.0 && measured <= accepted.1;
        Self {
            name,
            quantity,
            measured,
            expected,
            accepted,
            tolerance,
            passed,
            detail,
        }
    }

    /// A check whose run stopped with an error: FAIL, the error as detail.
    pub fn failed_run(name: Check, error: Error) -> Self {
        Self {
            name,
            quantity: "(run failed)",
            measured: f64::NAN,
            expected: f64::NAN,
            accepted: (f64::NAN, f64::NAN),
            tolerance: "-",
            passed: false,
            detail: format!("the run stopped: {error}"),
        }
    }

    /// A range of ± `fraction` about `expected`.
    fn relative(expected: f64, fraction: f64) -> (f64, f64) {
        (expected * (1.0 - fraction), expected * (1.0 + fraction))
    }
}

/// Makes the recorder for one run of a check, given a label such as
/// `critical-temperature-alpha0.40`; the no-op recorder when not recording.
pub type Recorders<'a> = dyn FnMut(&str) -> Result<Box<dyn Observer>> + 'a;

/// Runs one check.
pub fn run(
    check: Check,
    settings: impl Into<Settings>,
    recorders: &mut Recorders,
) -> Result<CheckResult> {
    let s = &settings.into();
    s.check()?;
    match check {
        Check::WallPressure => bounded::wall_pressure(s, recorders),
        Check::OscillationPeriod => bounded::oscillation_period(s, recorders),
        Check::DensitySlope => collapse::density_slope(s, recorders),
        Check::CriticalTemperature => collapse::critical_temperature(s, recorders),
        Check::DiscThickness => accretion::disc_thickness(s, recorders),
        Check::ReynoldsNumber => accretion::reynolds_number(s, recorders),
        Check::ColdCollapse => collapse::cold_collapse(s, recorders),
    }
}

/// Recorders that record nothing.
pub fn no_recorders(_label: &str) -> Result<Box<dyn Observer>> {
    Ok(Box::new(()))
}

/// Steps `sim` to `t_code` (code units), recording every step and calling
/// `each` after it.
pub(crate) fn advance(
    sim: &mut crate::Simulation,
    rec: &mut dyn Observer,
    t_code: f64,
    mut each: impl FnMut(&crate::Simulation),
) -> Result<()> {
    while sim.time() < t_code * (1.0 - 1e-12) {
        sim.step(t_code)?;
        rec.record(sim)?;
        each(sim);
    }
    Ok(())
}

/// Runs `body` with a recorder from `recorders`, finishing it on every path.
pub(crate) fn recorded<T>(
    recorders: &mut Recorders,
    label: &str,
    sim: &mut crate::Simulation,
    body: impl FnOnce(&mut crate::Simulation, &mut dyn Observer) -> Result<T>,
) -> Result<T> {
    let mut rec = recorders(label)?;
    rec.start(sim)?;
    let out = body(sim, rec.as_mut());
    let finished = rec.finish(sim);
    let out = out?;
    finished?;
    Ok(out)
}
