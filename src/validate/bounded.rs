//! The bounded gas sphere (Larson 1978 §2, after Larson 1978b): the scheme
//! "represents both the static pressure and the period of radial oscillation
//! of a bounded gas sphere with an accuracy of the order of 5 per cent for a
//! system of 100–150 particles".
//!
//! **Set-up.** N particles (150; 100 fast) placed uniformly at random inside a
//! rigid reflecting wall of radius R = R0 = 1 ([`crate::wall`]), at rest, with
//! pressure and viscosity on and gravity off (a gas in a box), no merging. C² is
//! calibrated exactly as in every run: C² = f × α|W0| / Σ μ_ij on the initial
//! neighbour pairs (f = the global 0.60, α = 0.25; W0 is the configuration's
//! gravitational energy, used only to set the scale of C²).
//!
//! **The sound speed c of the particle gas.** A pair force F = 2μC²/r has
//! r·F = 2μC² at any separation, so the pressure virial of the gas is
//! Σ_pairs 2μC²; an isothermal gas of mass M has pressure virial 3PV = 3Mc².
//! Hence c² = 2C² Σ μ / (3M) = C² n_b / 6 for equal masses (PHYSICS.md's
//! C² = 6c²/n_b), with n_b the mean number of partners per particle. We take
//! n_b on the *initial* random configuration (as the calibration does): then
//! c² = f · 2α|W0| / (3M) is fixed before the run, and nothing is fitted. The
//! check can fail because the relaxed gas has a different neighbour graph
//! (n_b) than the random start, and because of leftover motion.
//!
//! **Wall pressure.** The gas relaxes for `RELAX` sound-crossing times R/c,
//! then the momentum the wall receives is summed over `MEASURE` crossing times:
//! P = Σ 2 m v_r / (4πR² T), held against ρc² = 3Mc²/(4πR³), ±5 %.
//!
//! **Oscillation period.** The relaxed gas is given the fundamental mode of a
//! rigid-walled isothermal sphere, v = A c j1(kr)/max(j1) r̂ with kR = 4.4934
//! (the radial velocity vanishes at the wall: j1(kR) = 0) and A = 0.5.
//! The mode's amplitude a(t) = Σ m v_r j1(k r) is followed; the period is twice
//! the mean spacing of its zero crossings (each counted once the signal has gone
//! past ±`HYSTERESIS` of its start on the other side) over `PERIODS` periods, held against
//! 2π/(kc) · R = 1.398 R/c, ±5 %.

use glam::DVec3;

use super::{advance, recorded, CheckResult, Fidelity, Recorders};
use crate::error::Result;
use crate::params::{ForceSwitches, Params};
use crate::{initial, InitialConditions, Simulation};

/// Wall radius R, code units.
pub const R_WALL: f64 = 1.0;
/// Sound-crossing times R/c of relaxation before measuring.
pub const RELAX: f64 = 40.0;
/// Sound-crossing times over which the wall pressure is averaged.
pub const MEASURE: f64 = 10.0;
/// Oscillation periods followed.
pub const PERIODS: f64 = 3.0;
/// First zero of the spherical Bessel function j1: kR of the fundamental mode.
pub const K_R: f64 = 4.493_409_457_909_064;
/// Noise band of the zero-crossing count, as a fraction of the initial mode amplitude.
pub const HYSTERESIS: f64 = 0.2;
/// Amplitude of the imposed mode, in units of c.
pub const AMPLITUDE: f64 = 0.5;

fn particles(fidelity: Fidelity) -> usize {
    match fidelity {
        Fidelity::Full => 150,
        Fidelity::Fast => 100,
    }
}

/// The bounded sphere, relaxed; returns it and the sound speed c.
fn relaxed_sphere(n: usize, recorders: &mut Recorders, label: &str) -> Result<(Simulation, f64)> {
    let params = Params {
        n,
        alpha: 0.25,
        beta: 0.0,
        capture_radius: 0.0,
        wall_radius: R_WALL,
        t_end_tff: 100.0,
        forces: ForceSwitches {
            gravity: false,
            pressure: true,
            viscosity: true,
        },
        ..Params::default()
    };
    let bodies = initial::rotating_sphere(n, 0.0, params.seed, 0.0);
    let mut sim = Simulation::new(params, InitialConditions::Bodies(bodies))?;
    let c = sound_speed(&sim);
    let t = RELAX * R_WALL / c;
    recorded(recorders, label, &mut sim, |sim, rec| {
        advance(sim, rec, t, |_| {})
    })?;
    Ok((sim, c))
}

/// c² = 2C² Σμ / (3M) on the initial pairs, i.e. C² n_b0 / 6 (module docs).
pub fn sound_speed(sim: &Simulation) -> f64 {
    let cal = sim.calibration();
    (cal.c2 * cal.mean_neighbours / 6.0).sqrt()
}

/// Mean wall pressure against ρc², ±5 %.
pub fn wall_pressure(fidelity: Fidelity, recorders: &mut Recorders) -> Result<CheckResult> {
    let n = particles(fidelity);
    let (mut sim, c) = relaxed_sphere(n, recorders, "wall-pressure-relax")?;
    let (j0, t0) = (sim.wall_impulse(), sim.time());
    let t1 = t0 + MEASURE * R_WALL / c;
    let mut nb = (0.0, 0usize);
    recorded(recorders, "wall-pressure", &mut sim, |sim, rec| {
        advance(sim, rec, t1, |s| {
            nb.0 += s.field().mean_neighbours();
            nb.1 += 1;
        })
    })?;
    let area = 4.0 * std::f64::consts::PI * R_WALL * R_WALL;
    let p = (sim.wall_impulse() - j0) / (area * (sim.time() - t0));
    let mass = sim.bodies().total_mass();
    let rho = 3.0 * mass / (4.0 * std::f64::consts::PI * R_WALL.powi(3));
    let expected = rho * c * c;
    let ratio = p / expected;
    let nb_mean = nb.0 / nb.1.max(1) as f64;
    Ok(CheckResult::new(
        "wall-pressure",
        "P_wall / (rho c^2)",
        ratio,
        1.0,
        CheckResult::relative(1.0, 0.05),
        "±5 %",
        format!(
            "N = {n} in a reflecting wall R = 1, gravity off; c = {c:.4} from C² n_b0/6 (n_b0 = {:.3} initially, {nb_mean:.3} mean while measuring); P = {p:.4e} over {MEASURE} R/c after {RELAX} R/c; rho c² = {expected:.4e}; kinetic energy left {:.2e} of (3/2) M c²",
            sim.calibration().mean_neighbours,
            sim.bodies().kinetic_energy() / (1.5 * mass * c * c),
        ),
    ))
}

/// j1(x) = sin x / x² − cos x / x.
fn j1(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        x / 3.0
    } else {
        x.sin() / (x * x) - x.cos() / x
    }
}

/// The mode's velocity amplitude Σ m v_r j1(k r).
fn mode_amplitude(sim: &Simulation, k: f64) -> f64 {
    let b = sim.bodies();
    (0..b.len())
        .map(|i| {
            let r = b.pos[i].length();
            let v_r = if r > 0.0 {
                b.vel[i].dot(b.pos[i]) / r
            } else {
                0.0
            };
            b.mass[i] * v_r * j1(k * r)
        })
        .sum()
}

/// Fundamental radial period against 1.398 R/c, ±5 %.
pub fn oscillation_period(fidelity: Fidelity, recorders: &mut Recorders) -> Result<CheckResult> {
    let n = particles(fidelity);
    let (mut sim, c) = relaxed_sphere(n, recorders, "oscillation-relax")?;
    let k = K_R / R_WALL;
    // max of j1 on [0, kR]: at x ≈ 2.0816.
    let j1_max = j1(2.081_575_977_818_101);
    let kick: Vec<DVec3> = sim
        .bodies()
        .pos
        .iter()
        .map(|x| {
            let r = x.length();
            if r > 0.0 {
                AMPLITUDE * c * j1(k * r) / j1_max * (*x / r)
            } else {
                DVec3::ZERO
            }
        })
        .collect();
    sim = perturbed(sim, &kick)?;
    let expected_period = 2.0 * std::f64::consts::PI / (k * c);
    let t_end = sim.time() + PERIODS * expected_period;
    let a0 = mode_amplitude(&sim, k);
    let mut pending: Option<f64> = None;
    let h = HYSTERESIS * a0.abs();
    let mut last = (sim.time(), a0);
    let mut sign = 1.0;
    let mut crossings: Vec<f64> = Vec::new();
    recorded(recorders, "oscillation-period", &mut sim, |sim, rec| {
        advance(sim, rec, t_end, |s| {
            let now = (s.time(), mode_amplitude(s, k));
            // A crossing of zero counts once the signal has gone on to the
            // other side of the noise band ±h (the last zero before that).
            if (now.1 < 0.0) != (last.1 < 0.0) {
                let t = last.0 + (now.0 - last.0) * last.1 / (last.1 - now.1);
                pending = Some(t);
            }
            if sign * now.1 < -h {
                if let Some(t) = pending.take() {
                    crossings.push(t);
                }
                sign = -sign;
            }
            last = now;
        })
    })?;
    let measured = if crossings.len() >= 2 {
        2.0 * (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64
    } else {
        f64::NAN
    };
    let expected = 2.0 * std::f64::consts::PI / K_R;
    Ok(CheckResult::new(
        "oscillation-period",
        "period / (R/c)",
        measured * c / R_WALL,
        expected,
        CheckResult::relative(expected, 0.05),
        "±5 %",
        format!(
            "the relaxed N = {n} sphere given v = {AMPLITUDE} c j1(kr)/max j1, kR = 4.4934; {} zero crossings of Σ m v_r j1(kr) over {PERIODS} expected periods, at t = {} R/c; c = {c:.4}",
            crossings.len(),
            crossings.iter().map(|t| format!("{:.2}", t * c / R_WALL)).collect::<Vec<_>>().join(", ")
        ),
    ))
}

/// The same simulation with velocities changed: a fresh [`Simulation`] from
/// the bodies, keeping C² (the calibration is redone on the same α, so the
/// factor is rescaled to give the same applied C²).
fn perturbed(sim: Simulation, kick: &[DVec3]) -> Result<Simulation> {
    let c2 = sim.calibration().c2;
    let mut bodies = sim.bodies().clone();
    for (v, dv) in bodies.vel.iter_mut().zip(kick) {
        *v += *dv;
    }
    let probe = Simulation::new(
        sim.params().clone(),
        InitialConditions::Bodies(bodies.clone()),
    )?;
    let factor = sim.params().pressure_calibration * c2 / probe.calibration().c2;
    let params = Params {
        pressure_calibration: factor,
        ..sim.params().clone()
    };
    Simulation::new(params, InitialConditions::Bodies(bodies))
}
