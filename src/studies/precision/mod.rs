//! Work against precision: each integrator run over a range of step sizes
//! (fixed step) or accuracy parameters (the adaptive step's η), its wall time
//! measured (median of repeats) and its error against a reference run at
//! tight tolerance. Used by `larson bench precision`; the numbers behind
//! `--integrator auto` ([`crate::physics::integrator::Integrator::Auto`]).
//!
//! The errors, per run:
//! - `error`: for a gravity-only run with merging off, the relative energy
//!   error |E(T) − E0| / |E0|, both energies summed compensated
//!   ([`gravity::energy_compensated`], outside the timed loop) so errors down
//!   to 10⁻¹⁶ are measured; for a full run the final |energy-budget
//!   residual| relative to |E0|, what the budget leaves unexplained after the
//!   work of pressure and viscosity and the merging offset;
//! - `position_rms`: the rms distance of the bodies from where the reference
//!   run put them at T (defined only when both runs end with the same bodies);
//! - the outcome's drift from the reference: objects and largest share.

pub mod recording;

use crate::choice::Choice;
use crate::render::chart::Curve;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::physics::forces::gravity;
use crate::physics::integrator::{Integrator, StepSize};
use crate::physics::observer::EventLog;
use crate::physics::params::Params;
use crate::physics::run::{self, RunOptions};
use crate::physics::simulation::{InitialConditions, Simulation};

crate::choice! {
    /// A method of the chart: an integrator and how its step is chosen.
    #[derive(Serialize, Deserialize)]
    #[serde(rename_all = "kebab-case")]
    pub enum Method: "method" {
        /// Explicit Euler on the adaptive step (parameter η).
        Euler => "euler",
        /// Kick-drift-kick leapfrog on a fixed step (parameter dt, code units).
        LeapfrogFixed => "leapfrog-fixed",
        /// Drift-kick-drift leapfrog on a fixed step (parameter dt, code units).
        LeapfrogDkd => "leapfrog-dkd",
        /// Kick-drift-kick leapfrog on the adaptive step (parameter η): the core's scheme.
        Leapfrog => "leapfrog",
        /// Classical RK4 on the adaptive step (parameter η).
        Rk4 => "rk4",
        /// Yoshida's fourth-order leapfrog composition on the adaptive step (parameter η).
        Yoshida4 => "yoshida4",
        /// Yoshida-4 on a fixed step (parameter dt, code units).
        Yoshida4Fixed => "yoshida4-fixed",
        /// IAS15 on its own step control (parameter ε).
        Ias15 => "ias15",
    }
}

/// Each method's colour, chart and recording alike, in [`Choice::ALL`] order.
const METHOD_COLORS: [(u8, u8, u8); 8] = [
    (200, 60, 40),
    (230, 150, 30),
    (150, 100, 20),
    (40, 120, 200),
    (40, 160, 80),
    (140, 80, 180),
    (190, 130, 220),
    (20, 20, 20),
];

/// The chart's curves: per method, in [`Choice::ALL`] order, the (median wall
/// time, error) of its runs that finished with an error above 0, then the
/// other codes' (dashed).
pub fn curves(rows: &[Row]) -> Vec<Curve> {
    groups(rows)
        .into_iter()
        .map(|g| Curve {
            name: g.name,
            color: g.color,
            dashed: g.peer,
            points: g.runs.iter().map(|r| (r.wall_secs, r.error)).collect(),
        })
        .collect()
}

/// One curve's rows.
#[derive(Debug, Clone)]
pub struct Group<'a> {
    /// The method's name (`rebound-ias15` for another code's).
    pub name: String,
    /// Its colour.
    pub color: (u8, u8, u8),
    /// Another code's runs.
    pub peer: bool,
    /// Its drawable runs.
    pub runs: Vec<&'a Row>,
}

/// The rows by curve: ours per method in [`Choice::ALL`] order, then each
/// other code's method (any other name, e.g. `rebound-ias15`) in the order
/// first met, in the colour of our method of the same name after the code's
/// prefix. Only runs that finished with an error and a time above 0 (a
/// log-log chart has no place for an error of exactly 0).
pub fn groups(rows: &[Row]) -> Vec<Group<'_>> {
    let drawable = |r: &&Row| r.outcome == "ok" && r.error > 0.0 && r.wall_secs > 0.0;
    let mut out: Vec<Group> = Method::ALL
        .iter()
        .map(|&m| Group {
            name: m.name().to_string(),
            color: m.color(),
            peer: false,
            runs: rows
                .iter()
                .filter(|r| r.method == m.name())
                .filter(drawable)
                .collect(),
        })
        .collect();
    for r in rows {
        if r.method.parse::<Method>().is_ok() || out.iter().any(|g| g.name == r.method) {
            continue;
        }
        let color = r
            .method
            .split_once('-')
            .and_then(|(_, m)| m.parse::<Method>().ok())
            .map_or((120, 120, 120), Method::color);
        out.push(Group {
            name: r.method.clone(),
            color,
            peer: true,
            runs: rows
                .iter()
                .filter(|x| x.method == r.method)
                .filter(drawable)
                .collect(),
        });
    }
    out
}

impl Method {
    /// Its colour in the chart and the recording.
    pub fn color(self) -> (u8, u8, u8) {
        let k = Method::ALL.iter().position(|&m| m == self).unwrap_or(0);
        METHOD_COLORS[k % METHOD_COLORS.len()]
    }

    /// What its parameter is: `dt` (fixed step), `epsilon` (IAS15) or `eta`
    /// (adaptive step).
    pub fn param_name(self) -> &'static str {
        match self {
            Method::LeapfrogFixed | Method::LeapfrogDkd | Method::Yoshida4Fixed => "dt",
            Method::Ias15 => "epsilon",
            _ => "eta",
        }
    }

    /// The integrator it runs.
    pub fn integrator(self) -> Integrator {
        match self {
            Method::Euler => Integrator::Euler,
            Method::LeapfrogFixed | Method::Leapfrog => Integrator::Leapfrog,
            Method::LeapfrogDkd => Integrator::LeapfrogDkd,
            Method::Rk4 => Integrator::Rk4,
            Method::Yoshida4 | Method::Yoshida4Fixed => Integrator::Yoshida4,
            Method::Ias15 => Integrator::Ias15,
        }
    }

    /// `params` set up to run this method at parameter `value`.
    pub fn configure(self, params: &Params, value: f64) -> Params {
        let mut p = params.clone();
        p.integrator = self.integrator();
        match self {
            Method::LeapfrogFixed | Method::LeapfrogDkd | Method::Yoshida4Fixed => {
                p.step_size = StepSize::Fixed(value)
            }
            Method::Ias15 => {
                p.step_size = StepSize::Adaptive;
                p.step_control.epsilon = value;
            }
            _ => {
                p.step_size = StepSize::Adaptive;
                p.step_control.eta = value;
            }
        }
        p
    }
}

/// The problem every run of a chart solves.
#[derive(Debug, Clone)]
pub struct Problem {
    /// For the chart's title: the scene or the IC file.
    pub label: String,
    /// The parameters (integrator and step are set per run).
    pub params: Params,
    /// The initial state.
    pub ic: InitialConditions,
}

/// What a run ended with.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Final |energy-budget residual| / |E0|.
    pub error: f64,
    /// Objects at the end.
    pub objects: usize,
    /// The largest object's share of the mass at the end.
    pub largest_share: f64,
    /// Steps taken.
    pub steps: u64,
    /// Final positions by body id (ids sorted), for the position error.
    pub positions: Vec<(u32, glam::DVec3)>,
}

/// Runs `params` on the problem once; returns the outcome and the run loop's wall time.
pub fn run_once(problem: &Problem, params: Params) -> Result<(Outcome, f64)> {
    let mut sim = Simulation::new(params, problem.ic.clone())?;
    // Gravity alone with no merging: the relative energy error, each energy
    // summed compensated (outside the timed loop), so errors down to 1e-16
    // are measured, not the kernel's rounding of W.
    let p = sim.params();
    let conservative = !(p.forces.pressure || p.forces.viscosity) && p.capture_radius == 0.0;
    let softening = p.softening;
    let e0 = gravity::energy_compensated(sim.bodies(), softening);
    let options = RunOptions::default();
    let start = Instant::now();
    let summary = run::run(&mut sim, &mut EventLog::default(), options)?;
    let wall = start.elapsed().as_secs_f64();
    let error = if conservative {
        ((gravity::energy_compensated(sim.bodies(), softening) - e0) / e0).abs()
    } else {
        summary.energy_budget_residual.abs()
    };
    let b = sim.bodies();
    let positions = b.id.iter().copied().zip(b.pos.iter().copied()).collect();
    Ok((
        Outcome {
            error,
            objects: summary.object_count,
            largest_share: summary.largest_share,
            steps: summary.steps,
            positions,
        },
        wall,
    ))
}

/// One row of the chart's CSV.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The method's name.
    pub method: String,
    /// `dt` or `eta`.
    pub param_name: String,
    /// The parameter's value.
    pub param: f64,
    /// Median wall time of the repeats, seconds.
    pub wall_secs: f64,
    /// Final |energy-budget residual| / |E0| (relative energy error for gravity only).
    pub error: f64,
    /// Rms distance from the reference's positions at T (NaN if the bodies differ).
    pub position_rms: f64,
    /// Objects at the end.
    pub objects: usize,
    /// Largest share at the end.
    pub largest_share: f64,
    /// objects − the reference's objects.
    pub objects_drift: i64,
    /// largest_share − the reference's.
    pub share_drift: f64,
    /// Steps taken.
    pub steps: u64,
    /// `ok`, or `failed: <why>` (then the numbers are NaN or 0).
    pub outcome: String,
}

/// Rms distance between two runs' final positions, NaN if their bodies differ.
pub fn position_rms(a: &[(u32, glam::DVec3)], b: &[(u32, glam::DVec3)]) -> f64 {
    if a.len() != b.len() || a.iter().zip(b).any(|(x, y)| x.0 != y.0) {
        return f64::NAN;
    }
    let sum: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| x.1.distance_squared(y.1))
        .sum();
    (sum / a.len().max(1) as f64).sqrt()
}

/// Measures `method` at `value`: median wall time over `repeats`, errors
/// against `reference`. A run that fails (step collapse, a non-finite state)
/// gives a row with outcome `failed: …`, not an error.
pub fn measure(
    problem: &Problem,
    method: Method,
    value: f64,
    repeats: usize,
    reference: &Outcome,
) -> Row {
    let params = method.configure(&problem.params, value);
    let mut walls = Vec::with_capacity(repeats);
    let mut last = None;
    let mut failure = None;
    for _ in 0..repeats.max(1) {
        match run_once(problem, params.clone()) {
            Ok((outcome, wall)) => {
                walls.push(wall);
                last = Some(outcome);
            }
            Err(e) => {
                failure = Some(e.to_string());
                break;
            }
        }
    }
    walls.sort_by(f64::total_cmp);
    let base = Row {
        method: method.name().to_string(),
        param_name: method.param_name().to_string(),
        param: value,
        wall_secs: f64::NAN,
        error: f64::NAN,
        position_rms: f64::NAN,
        objects: 0,
        largest_share: f64::NAN,
        objects_drift: 0,
        share_drift: f64::NAN,
        steps: 0,
        outcome: String::new(),
    };
    match (failure, last) {
        (None, Some(o)) => Row {
            wall_secs: walls[walls.len() / 2],
            error: o.error,
            position_rms: position_rms(&o.positions, &reference.positions),
            objects: o.objects,
            largest_share: o.largest_share,
            objects_drift: o.objects as i64 - reference.objects as i64,
            share_drift: o.largest_share - reference.largest_share,
            steps: o.steps,
            outcome: "ok".to_string(),
            ..base
        },
        (why, _) => Row {
            outcome: format!(
                "failed: {}",
                why.unwrap_or_else(|| "no run".to_string())
                    .replace(['\n', ','], ";")
            ),
            ..base
        },
    }
}

/// The reference: adaptive leapfrog at η = `eta` (gas present: the
/// higher-order methods gain nothing against one-sided viscosity and merging)
/// or IAS15 at ε = [`REFERENCE_EPSILON`] (gravity only: machine precision).
pub fn reference(problem: &Problem, eta: f64) -> Result<Outcome> {
    let (method, value) = if problem.params.forces.pressure || problem.params.forces.viscosity {
        (Method::Leapfrog, eta)
    } else {
        (Method::Ias15, REFERENCE_EPSILON)
    };
    Ok(run_once(problem, method.configure(&problem.params, value))?.0)
}

/// IAS15's ε for the gravity-only reference run.
pub const REFERENCE_EPSILON: f64 = 1e-10;

/// IAS15's default ε values on the chart, loose to tight.
pub const DEFAULT_EPSILONS: [f64; 6] = [1e-1, 1e-2, 1e-3, 1e-4, 1e-6, 1e-9];

/// The default parameter values of a method: η from loose to tight for the
/// adaptive step, [`DEFAULT_EPSILONS`] for IAS15; for the fixed step with
/// gas, dt from the (leapfrog) reference run's mean step × 8 down to × 1,
/// and for gravity only T/100 … T/10 000, half a decade apart.
pub fn default_values(method: Method, reference: &Outcome, t_end: f64, gas: bool) -> Vec<f64> {
    match method {
        Method::LeapfrogFixed | Method::LeapfrogDkd | Method::Yoshida4Fixed if gas => {
            let mean = t_end / reference.steps.max(1) as f64;
            [8.0, 4.0, 2.0, 1.0].iter().map(|k| k * mean).collect()
        }
        Method::LeapfrogFixed | Method::LeapfrogDkd | Method::Yoshida4Fixed => {
            [100.0, 300.0, 1000.0, 3000.0, 10_000.0]
                .iter()
                .map(|k| t_end / k)
                .collect()
        }
        Method::Ias15 => DEFAULT_EPSILONS.to_vec(),
        _ => vec![0.2, 0.1, 0.05, 0.025],
    }
}

/// The fit of log error against log wall time of one method's rows: slope
/// (how many decades of error a decade of time buys). NaN with fewer than two
/// successful rows.
pub fn loglog_slope(rows: &[&Row]) -> f64 {
    let pts: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.outcome == "ok" && r.error > 0.0 && r.wall_secs > 0.0)
        .map(|r| (r.wall_secs.log10(), r.error.log10()))
        .collect();
    if pts.len() < 2 {
        return f64::NAN;
    }
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn methods_round_trip_their_names_and_set_their_parameter() {
        for &m in Method::ALL {
            assert_eq!(m.name().parse::<Method>(), Ok(m));
            let p = m.configure(&Params::default(), 0.01);
            assert_eq!(p.integrator, m.integrator());
            match m {
                Method::LeapfrogFixed | Method::LeapfrogDkd | Method::Yoshida4Fixed => {
                    assert_eq!(p.step_size, StepSize::Fixed(0.01))
                }
                Method::Ias15 => assert_eq!(p.step_control.epsilon, 0.01),
                _ => assert_eq!(p.step_control.eta, 0.01),
            }
        }
        assert!("verlet".parse::<Method>().is_err());
    }

    #[test]
    fn position_rms_needs_the_same_bodies() {
        use glam::DVec3;
        let a = vec![(1, DVec3::ZERO), (2, DVec3::X)];
        let b = vec![(1, DVec3::new(0.0, 3.0, 4.0)), (2, DVec3::X)];
        assert!((position_rms(&a, &b) - (12.5f64).sqrt()).abs() < 1e-15);
        assert!(position_rms(&a, &b[..1]).is_nan());
    }
}
