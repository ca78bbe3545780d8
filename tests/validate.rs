//! Each of the paper's section-2 checks (`larson validate`) at fast settings,
//! with the same tolerances. Four checks do not pass at full settings with the
//! default (Table 1) calibration f = 0.60 (see docs/checks.md); their
//! tests state what we measure instead, as relations where we have them: the
//! wall pressure names the f that would pass (P ∝ f), the critical temperature
//! is ½ in the temperature the wall implies, and the oscillation period moves
//! towards the acoustic one with N. The disc thickness is pinned to the range
//! of its robust FAIL.

use larson::physics::params::DEFAULT_PRESSURE_CALIBRATION;
use larson::studies::checks::{self, CheckResult, Fidelity, Settings};

fn check(name: &str) -> CheckResult {
    check_with(name, Fidelity::Fast.into())
}

fn check_with(name: &str, settings: Settings) -> CheckResult {
    let r = checks::run(name, settings, &mut checks::no_recorders).unwrap();
    eprintln!(
        "{name} ({settings:?}): measured {} expected {} accepted {:?} passed {}: {}",
        r.measured, r.expected, r.accepted, r.passed, r.detail
    );
    r
}

fn calibrated(f: f64) -> Settings {
    Settings {
        pressure_calibration: Some(f),
        ..Fidelity::Fast.into()
    }
}

fn resolved(n: usize) -> Settings {
    Settings {
        n: Some(n),
        ..Fidelity::Fast.into()
    }
}

fn assert_passes(r: &CheckResult) {
    assert!(
        r.passed,
        "{}: {} = {} outside {:?}: {}",
        r.name, r.quantity, r.measured, r.accepted, r.detail
    );
}

/// Known FAIL at the default: the Table 1 fit f = 0.60 makes the gas at α
/// push on the wall with less than ρc² (0.82 at full settings). The whole
/// dynamics scales with C, so P ∝ f: rerun at the f the check names, the wall
/// feels ρc² within the same 5 % (a test of that scaling, and of the name).
#[test]
fn the_table_1_calibration_under_supports_the_wall_and_the_f_it_names_passes() {
    let r = check("wall-pressure");
    assert!(
        !r.passed,
        "it passes now: update docs/checks.md and this test"
    );
    assert!(r.measured < 1.0, "under-supported: {}", r.detail);
    let f_wall = DEFAULT_PRESSURE_CALIBRATION / r.measured;
    assert_passes(&check_with("wall-pressure", calibrated(f_wall)));
}

/// Known FAIL at the default: the critical α at β = 0 lies above the accepted
/// 0.4–0.6 (0.6125 at full settings). Measured in the temperature the wall
/// pressure implies (c_wall² = P_wall/ρ = 0.82 c² at full settings), it is ½
/// within the same 20 %: two independent measurements, a bounded gas without
/// gravity and a collapsing cloud, agree. (Running the scan at the wall's f
/// instead would be the same runs relabelled, as α enters only through C² ∝ fα.)
#[test]
fn in_the_temperature_the_wall_implies_the_critical_temperature_is_one_half() {
    let wall = check("wall-pressure");
    let critical = check("critical-temperature");
    assert!(
        !critical.passed,
        "it passes now: update docs/checks.md and this test"
    );
    let in_wall_units = critical.measured * wall.measured;
    assert!(
        (critical.accepted.0..=critical.accepted.1).contains(&in_wall_units),
        "alpha_crit {} x P_wall/(rho c²) {} = {in_wall_units} outside {:?}",
        critical.measured,
        wall.measured,
        critical.accepted
    );
}

/// Known FAIL at the paper's 100 particles: the mode rings faster than the
/// acoustic 1.398 R/c (0.83 R/c at full settings, N = 150). With 400 the
/// period has moved most of the way there (full settings: 1.28 at N = 400,
/// 1.39 at N = 1000): the error at least halves.
#[test]
fn the_oscillation_period_is_short_at_100_particles_and_converges_with_n() {
    let coarse = check("oscillation-period");
    assert!(
        !coarse.passed,
        "it passes now: update docs/checks.md and this test"
    );
    assert!(
        coarse.measured < coarse.accepted.0,
        "{}: {}",
        coarse.measured,
        coarse.detail
    );
    let fine = check_with("oscillation-period", resolved(400));
    let err = |r: &CheckResult| (r.measured - r.expected).abs();
    assert!(
        err(&fine) < 0.5 * err(&coarse),
        "N = 400: {} against N = 100: {} (expected {})",
        fine.measured,
        coarse.measured,
        coarse.expected
    );
}

#[test]
fn isothermal_collapse_develops_rho_proportional_to_r_to_the_minus_two() {
    assert_passes(&check("density-slope"));
}

/// Known FAIL: pooled over fig1's parameters, seeds 1-8 (48 rotation-dominated
/// disc particles), the disc is 0.53 as thick as wide, seeds 9-16 give 0.37
/// (and 16 seeds 0.41 with every body near the centre counted): both far
/// above 1.2 alpha beta = 0.08 and the 0.2 limit, so the FAIL is robust.
#[test]
fn fig1_disc_is_thicker_than_a_tenth_of_its_diameter() {
    let r = check("disc-thickness");
    assert!(
        !r.passed,
        "it passes now: update docs/checks.md and this test"
    );
    assert!(
        (0.25..=1.0).contains(&r.measured),
        "{}: {}",
        r.measured,
        r.detail
    );
}

/// Pooled median over seeds 1-8 (50 disc particles, 33 absorbed): 66; seeds
/// 9-16 give 30 and seeds 1-16 47, all within 25-100.
#[test]
fn disc_particles_spiral_in_with_a_reynolds_number_of_about_fifty() {
    assert_passes(&check("reynolds-number"));
}

#[test]
fn cold_pressure_free_collapse_reaches_the_centre_at_t_ff() {
    assert_passes(&check("cold-collapse"));
}

#[test]
fn a_bad_override_is_refused_by_name_and_value() {
    let err = checks::run("wall-pressure", resolved(5), &mut checks::no_recorders).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("--n") && msg.contains('5'), "{msg}");
    let err =
        checks::run("wall-pressure", calibrated(-1.0), &mut checks::no_recorders).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("--pressure-calibration") && msg.contains("-1"),
        "{msg}"
    );
}

#[test]
fn an_unknown_check_is_refused_by_name() {
    let err = checks::run("nope", Fidelity::Fast, &mut checks::no_recorders).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("nope") && msg.contains("wall-pressure"),
        "{msg}"
    );
}
