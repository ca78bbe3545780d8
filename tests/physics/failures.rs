//! Where the scheme fails, and the guards: a non-finite state stops the run
//! with an error naming the step and the body, and nothing non-finite reaches
//! a recording, which is still closed properly.

use glam::DVec3;
use larson::physics::bodies::Bodies;
use larson::physics::integrator::StepSize;
use larson::physics::params::ForceSwitches;
use larson::record::{RecordOptions, Recording, RerunRecorder};
use larson::{Error, InitialConditions, Params, Simulation};

/// Two bodies flying head-on through each other with every force off land on
/// the same point at step 2 (0.25 − 2 × 0.125 = 0 exactly); the pair direction
/// d/|d| is then 0/0, and the velocities go non-finite.
#[test]
fn a_non_finite_state_stops_the_run_naming_step_and_body_and_the_recording_stays_clean() {
    let mut b = Bodies::default();
    b.push(
        0,
        0.5,
        DVec3::new(0.25, 0.0, 0.0),
        DVec3::new(-1.0, 0.0, 0.0),
        1,
    );
    b.push(
        1,
        0.5,
        DVec3::new(-0.25, 0.0, 0.0),
        DVec3::new(1.0, 0.0, 0.0),
        1,
    );
    let params = Params {
        alpha: 0.0,
        capture_radius: 0.0,
        step_size: StepSize::Fixed(0.125),
        t_end_tff: 2.0,
        forces: ForceSwitches {
            gravity: false,
            pressure: true,
            viscosity: false,
        },
        ..Params::default()
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("nan.rrd");
    let mut sim = Simulation::new(params, InitialConditions::Bodies(b)).unwrap();
    let mut rec = RerunRecorder::create(&path, "nan", RecordOptions::default()).unwrap();
    let err = larson::physics::run::run(&mut sim, &mut rec, Default::default()).unwrap_err();
    match &err {
        Error::NonFinite {
            step, id, quantity, ..
        } => {
            assert_eq!(*step, 2);
            assert!(*id <= 1);
            assert_eq!(*quantity, "velocity");
        }
        other => panic!("expected a non-finite error, got {other}"),
    }
    let msg = err.to_string();
    assert!(msg.contains("step 2") && msg.contains("body"), "{msg}");
    let back = Recording::open(&path).unwrap();
    assert!(back.complete, "closed on the error path");
    assert_eq!(
        back.steps.iter().map(|s| s.step).collect::<Vec<_>>(),
        vec![0, 1],
        "the bad step is not recorded"
    );
    assert!(back.steps.iter().all(|s| s.time_tff.is_finite()));
}

/// A circular two-body orbit (G M = 1, separation 1, period 2π), gravity only,
/// fixed step P/400, through 100 orbits. Returns, per orbit, the energy at the
/// orbit's end and the largest |E − E0| / |E0| during it.
fn orbit_energies(integrator: larson::physics::integrator::Integrator) -> Vec<(f64, f64)> {
    let mut b = Bodies::default();
    b.push(
        0,
        0.5,
        DVec3::new(0.5, 0.0, 0.0),
        DVec3::new(0.0, 0.5, 0.0),
        1,
    );
    b.push(
        1,
        0.5,
        DVec3::new(-0.5, 0.0, 0.0),
        DVec3::new(0.0, -0.5, 0.0),
        1,
    );
    let period = 2.0 * std::f64::consts::PI;
    let params = Params {
        capture_radius: 0.0,
        integrator,
        step_size: StepSize::Fixed(period / 400.0),
        ..Params::default().gravity_only()
    };
    let mut sim = Simulation::new(params, InitialConditions::Bodies(b)).unwrap();
    let energy = |s: &Simulation| s.diagnostics().kinetic + s.diagnostics().potential;
    let e0 = energy(&sim);
    let mut out = Vec::new();
    for orbit in 1..=100 {
        let mut worst: f64 = 0.0;
        while sim.time() < orbit as f64 * period * (1.0 - 1e-12) {
            sim.step(orbit as f64 * period).unwrap();
            worst = worst.max((energy(&sim) - e0).abs() / e0.abs());
        }
        out.push((energy(&sim), worst));
    }
    out
}

#[test]
fn explicit_euler_gains_energy_orbit_after_orbit_while_leapfrog_stays_bounded() {
    use larson::physics::integrator::Integrator;
    let euler = orbit_energies(Integrator::Euler);
    let leapfrog = orbit_energies(Integrator::Leapfrog);
    // Euler: the energy at the end of each orbit is higher than at the end of the one before,
    // and after 100 orbits it is off by more than 10 %.
    assert!(
        euler.windows(2).all(|w| w[1].0 > w[0].0),
        "Euler's energy must grow every orbit"
    );
    assert!(
        euler[99].1 > 0.1,
        "Euler after 100 orbits: {:.3e}",
        euler[99].1
    );
    // Leapfrog: the error oscillates with a bounded amplitude, (ω h)² ~ 2.5e-4 here,
    // and the last ten orbits are no worse than the first ten.
    let amplitude = |orbits: &[(f64, f64)]| orbits.iter().map(|o| o.1).fold(0.0, f64::max);
    let (first, last) = (amplitude(&leapfrog[..10]), amplitude(&leapfrog[90..]));
    assert!(
        last < 1e-3,
        "leapfrog's energy error over 100 orbits: {last:.3e}"
    );
    assert!(
        last < 1.5 * first,
        "leapfrog's error amplitude grows: {first:.3e} -> {last:.3e}"
    );
    assert!(euler[99].1 > 100.0 * last, "Euler fails, leapfrog does not");
}

/// Viscosity alone (no pressure, no gravity) can only slow an approach. A
/// half-kick of h/2 changes the pair's radial velocity by Q u_r² h / r, which
/// reverses the approach once h > r / (Q |u_r|). With Q = 2 and η = 1 the
/// other criteria allow such steps; the viscous-overshoot limit forbids them.
fn approach_reverses(viscous_limit: bool) -> bool {
    let mut b = Bodies::default();
    b.push(
        0,
        0.5,
        DVec3::new(0.05, 0.0, 0.0),
        DVec3::new(-1.0, 0.0, 0.0),
        1,
    );
    b.push(
        1,
        0.5,
        DVec3::new(-0.05, 0.0, 0.0),
        DVec3::new(1.0, 0.0, 0.0),
        1,
    );
    let params = Params {
        alpha: 0.0,
        q: 2.0,
        capture_radius: 0.0,
        forces: ForceSwitches {
            gravity: false,
            pressure: false,
            viscosity: true,
        },
        step_control: larson::physics::params::StepControl {
            eta: 1.0,
            viscous_limit,
            dt_max: 1.0,
            ..Default::default()
        },
        ..Params::default()
    };
    let mut sim = Simulation::new(params, InitialConditions::Bodies(b)).unwrap();
    let u_r = |s: &Simulation| {
        let b = s.bodies();
        (b.vel[0] - b.vel[1]).dot((b.pos[0] - b.pos[1]).normalize())
    };
    for _ in 0..2000 {
        let before = u_r(&sim);
        sim.step(1e9).unwrap();
        if before < 0.0 && u_r(&sim) > 0.0 {
            return true;
        }
    }
    false
}

#[test]
fn the_viscous_kick_reverses_an_approach_only_without_the_overshoot_limit() {
    assert!(
        approach_reverses(false),
        "with the limit disabled the viscous kick reverses the approach"
    );
    assert!(!approach_reverses(true), "with the limit on it never does");
}

/// One orbit of an eccentric (e = 0.5) two-body orbit, gravity only, with a
/// fixed step P/steps: the system must come back to where it started, so the
/// distance from the start measures the error.
fn one_orbit_error(integrator: larson::physics::integrator::Integrator, steps: u32) -> f64 {
    let (r_a, v_a) = (1.5, (0.5f64 / 1.5).sqrt());
    let mut b = Bodies::default();
    b.push(
        0,
        0.5,
        DVec3::new(r_a / 2.0, 0.0, 0.0),
        DVec3::new(0.0, v_a / 2.0, 0.0),
        1,
    );
    b.push(
        1,
        0.5,
        DVec3::new(-r_a / 2.0, 0.0, 0.0),
        DVec3::new(0.0, -v_a / 2.0, 0.0),
        1,
    );
    let start = b.pos[0];
    let period = 2.0 * std::f64::consts::PI;
    let params = Params {
        capture_radius: 0.0,
        integrator,
        step_size: StepSize::Fixed(period / steps as f64),
        ..Params::default().gravity_only()
    };
    let mut sim = Simulation::new(params, InitialConditions::Bodies(b)).unwrap();
    while sim.time() < period * (1.0 - 1e-12) {
        sim.step(period).unwrap();
    }
    (sim.bodies().pos[0] - start).length()
}

/// Each integrator's order, confirmed by its error convergence: the slope of
/// log(error) against log(step) is within ±0.3 of the order.
#[test]
fn each_integrator_converges_at_its_order() {
    use larson::physics::integrator::Integrator;
    for (integrator, coarse) in [
        (Integrator::Euler, 4000),
        (Integrator::Leapfrog, 400),
        (Integrator::LeapfrogDkd, 400),
        (Integrator::Rk4, 200),
        (Integrator::Yoshida4, 200),
    ] {
        let e1 = one_orbit_error(integrator, coarse);
        let e2 = one_orbit_error(integrator, 2 * coarse);
        let slope = (e1 / e2).log2();
        let order = integrator.order() as f64;
        eprintln!(
            "{integrator:?}: steps {coarse} -> {}: error {e1:.3e} -> {e2:.3e}, slope {slope:.2}",
            2 * coarse
        );
        assert!(
            (slope - order).abs() <= 0.3,
            "{integrator:?}: errors {e1:.3e} -> {e2:.3e}, slope {slope:.2}, order {order}"
        );
    }
}

/// An eccentric two-body orbit (G M = 1, a = 1, e = 0.95, period 2π) over
/// three orbits, gravity only, merging off: pericentre r_p = 0.05 is passed at
/// v_p ≈ 6.2. Returns the largest |E − E0| / |E0| and the steps taken.
fn eccentric_orbit(step_size: StepSize, eta: f64) -> (f64, u64) {
    let e: f64 = 0.95;
    // Start at apocentre r_a = a (1 + e) with relative speed sqrt((1 − e) / r_a).
    let (ra, va) = (1.0 + e, ((1.0 - e) / (1.0 + e)).sqrt());
    let mut b = Bodies::default();
    b.push(
        0,
        0.5,
        DVec3::new(0.5 * ra, 0.0, 0.0),
        DVec3::new(0.0, 0.5 * va, 0.0),
        1,
    );
    b.push(
        1,
        0.5,
        DVec3::new(-0.5 * ra, 0.0, 0.0),
        DVec3::new(0.0, -0.5 * va, 0.0),
        1,
    );
    let mut params = Params {
        capture_radius: 0.0,
        integrator: larson::physics::integrator::Integrator::Leapfrog,
        step_size,
        ..Params::default().gravity_only()
    };
    params.step_control.eta = eta;
    let mut sim = Simulation::new(params, InitialConditions::Bodies(b)).unwrap();
    let energy = |s: &Simulation| s.diagnostics().kinetic + s.diagnostics().potential;
    let e0 = energy(&sim);
    let t_end = 3.0 * 2.0 * std::f64::consts::PI;
    let mut worst: f64 = 0.0;
    while sim.time() < t_end * (1.0 - 1e-12) {
        sim.step(t_end).unwrap();
        worst = worst.max((energy(&sim) - e0).abs() / e0.abs());
    }
    (worst, sim.step_count())
}

#[test]
fn fixed_step_leapfrog_breaks_at_a_close_approach_while_the_adaptive_step_holds() {
    // The adaptive step at η = 0.01 shrinks near pericentre (h v / r ≤ η);
    // the error of the global adaptive leapfrog goes as η² (measured: 2.0e-2,
    // 5.2e-3, 8.6e-4 at η = 0.05, 0.025, 0.01), so η = 0.01 meets 1e-3.
    let (adaptive, steps) = eccentric_orbit(StepSize::Adaptive, 0.01);
    // The same number of steps, evenly spaced: h v_p / r_p ≈ 0.6 at pericentre.
    let dt = 3.0 * 2.0 * std::f64::consts::PI / steps as f64;
    let (fixed, fixed_steps) = eccentric_orbit(StepSize::Fixed(dt), 0.01);
    eprintln!("adaptive: {adaptive:.3e} in {steps} steps; fixed: {fixed:.3e} in {fixed_steps}");
    assert!(
        fixed_steps.abs_diff(steps) <= 1,
        "the same work: {fixed_steps} vs {steps} steps"
    );
    assert!(
        fixed > 0.1,
        "fixed-step leapfrog held |ΔE/E| = {fixed:.3e} through pericentre"
    );
    assert!(
        adaptive < 1e-3,
        "adaptive leapfrog: |ΔE/E| = {adaptive:.3e}"
    );
}

/// Drift-kick-drift leaves the field at the half step: unrecorded, a step's
/// energy is unknown (NaN) until the run's end evaluates the field there;
/// recorded (or with an energy limit), every step's is measured, and both
/// runs end with the same state and the same final residual.
#[test]
fn drift_kick_drift_measures_the_energy_where_it_is_read() {
    use larson::physics::integrator::Integrator;
    use larson::physics::run::{self, RunOptions};
    let params = Params {
        capture_radius: 0.0,
        integrator: Integrator::LeapfrogDkd,
        step_size: StepSize::Fixed(2e-3),
        softening: 0.05,
        t_end_tff: 0.5,
        ..Params::default().gravity_only()
    };
    let mut bare = Simulation::new(params.clone(), InitialConditions::Sphere).unwrap();
    bare.step(1.0).unwrap();
    assert!(bare.diagnostics().energy_budget_residual.is_nan());
    bare.synchronise();
    let first = bare.diagnostics().energy_budget_residual;
    assert!(first.is_finite() && first.abs() < 1e-3, "{first}");
    let mut plain = Simulation::new(params.clone(), InitialConditions::Sphere).unwrap();
    let a = run::run(&mut plain, &mut (), RunOptions::default()).unwrap();
    let mut limited = Simulation::new(params.clone(), InitialConditions::Sphere).unwrap();
    let options = RunOptions {
        max_energy_error: Some(0.9),
        ..RunOptions::default()
    };
    let b = run::run(&mut limited, &mut (), options).unwrap();
    assert!(a.energy_budget_residual.is_finite());
    assert_eq!(a.energy_budget_residual, b.energy_budget_residual);
    assert_eq!(plain.bodies().pos, limited.bodies().pos);
    assert!(b.max_energy_budget_residual >= b.energy_budget_residual.abs());
    // With gas or merging it is refused: they read the field at the step's end.
    for p in [
        Params {
            integrator: Integrator::LeapfrogDkd,
            ..Params::default()
        },
        Params {
            capture_radius: 0.005,
            ..params
        },
    ] {
        let err = Simulation::new(p, InitialConditions::Sphere).unwrap_err();
        assert!(err.to_string().contains("leapfrog-dkd"), "{err}");
    }
}

/// Block time steps: a close approach that block steps without the
/// neighbour limiter get wrong, and the limiter fixes.
mod block_steps {
    use glam::DVec3;
    use larson::physics::bodies::Bodies;
    use larson::physics::params::TimeSteps;
    use larson::{InitialConditions, Params, Simulation};

    fn run(params: Params, ic: InitialConditions, t_end: f64) -> Simulation {
        let mut sim = Simulation::new(params, ic).unwrap();
        while sim.time() < t_end * (1.0 - 1e-12) {
            sim.step(t_end).unwrap();
        }
        sim
    }

    /// A slow pair (bodies 0 and 1, 0.3 apart, on long steps) and a tight
    /// binary (2 and 3, 0.02 apart, on short steps) flying at 100 past body 0
    /// at 0.05: from out of body 0's neighbour distance to past it within one
    /// of its steps. Gravity only, no merging, `eta` the step's safety
    /// factor; returns body 0's velocity at the end.
    fn flyby(time_steps: TimeSteps, eta: f64) -> (DVec3, Simulation) {
        let mut b = Bodies::default();
        let v_pair = (0.8f64 / 0.3).sqrt() * 0.5;
        b.push(0, 0.4, DVec3::ZERO, DVec3::new(0.0, -v_pair, 0.0), 1);
        b.push(
            1,
            0.4,
            DVec3::new(0.3, 0.0, 0.0),
            DVec3::new(0.0, v_pair, 0.0),
            1,
        );
        let (m, a): (f64, f64) = (0.1, 0.02);
        let v_orb = (2.0 * m / a).sqrt() * 0.5;
        let centre = DVec3::new(-1.0, -0.05, 0.0);
        let drift = DVec3::new(100.0, 0.0, 0.0);
        let half = DVec3::new(0.0, 0.5 * a, 0.0);
        let orbit = DVec3::new(v_orb, 0.0, 0.0);
        b.push(2, m, centre + half, drift + orbit, 1);
        b.push(3, m, centre - half, drift - orbit, 1);
        let mut params = Params {
            capture_radius: 0.0,
            time_steps,
            integrator: larson::physics::integrator::Integrator::Leapfrog,
            ..Params::default().gravity_only()
        };
        params.step_control.eta = eta;
        let sim = run(params, InitialConditions::Bodies(b), 0.03);
        (sim.bodies().vel[0], sim)
    }

    #[test]
    fn a_fast_pair_past_a_slow_body_needs_the_limiter() {
        let v0 = DVec3::new(0.0, -(0.8f64 / 0.3).sqrt() * 0.5, 0.0);
        let (reference, _) = flyby(TimeSteps::Global, 0.005);
        let kick = (reference - v0).length();
        let err = |v: DVec3| (v - reference).length() / kick;
        let (global, g) = flyby(TimeSteps::Global, 0.05);
        let (block, b) = flyby(TimeSteps::Block, 0.05);
        let (unlimited, u) = flyby(TimeSteps::BlockNoLimiter, 0.05);
        eprintln!(
            "kick {kick:.3e}; error global {:.3e} ({} steps), block {:.3e} ({:?}), no limiter {:.3e} ({:?})",
            err(global),
            g.step_count(),
            err(block),
            b.block_counts(),
            err(unlimited),
            u.block_counts()
        );
        // The limiter wakes body 0 for the flyby: its kick within 5 %
        // (the global step at the same η: 0.02 %); without the limiter body 0
        // keeps its long step through it, and its kick is wrong by more
        // than half.
        assert!(b.block_counts().woken > 0);
        assert!(err(block) < 0.05, "with the limiter: {:.3e}", err(block));
        assert!(err(unlimited) > 0.5, "without: {:.3e}", err(unlimited));
        assert_eq!(u.block_counts().woken, 0);
    }
}
