//! Each of the paper's section-2 checks (`larson validate`) at fast settings,
//! with the same tolerances. Four checks do not pass at full settings (see
//! README, "Scheme checks"); their tests pin down what we measure.

use larson::validate::{self, CheckResult, Fidelity};

fn check(name: &str) -> CheckResult {
    let r = validate::run(name, Fidelity::Fast, &mut validate::no_recorders).unwrap();
    eprintln!(
        "{name}: measured {} expected {} accepted {:?} passed {}: {}",
        r.measured, r.expected, r.accepted, r.passed, r.detail
    );
    r
}

fn assert_passes(r: &CheckResult) {
    assert!(
        r.passed,
        "{}: {} = {} outside {:?}: {}",
        r.name, r.quantity, r.measured, r.accepted, r.detail
    );
}

/// Known FAIL: with c from the calibration (C² n_b0 / 6 on the random start)
/// the wall feels ~1.35 ρc²: the relaxed gas has more neighbour pairs
/// (n_b 1.35 → 1.58) and keeps ~15 % of (3/2)Mc² as random motion.
#[test]
fn wall_pressure_exceeds_rho_c_squared_by_about_a_third() {
    let r = check("wall-pressure");
    assert!(!r.passed, "it passes now: update the README and this test");
    assert!((1.2..=1.5).contains(&r.measured), "{}", r.measured);
}

/// Known FAIL: the ensemble mean of the imposed mode's amplitude (4 seeds,
/// N = 100) rings, but with a period of 0.56 R/c (seed halves 0.61 and 0.54),
/// 0.4 of the acoustic 1.398 R/c, and γ/ω ≈ 0.25 (full settings: README).
#[test]
fn oscillation_period_rings_at_less_than_half_the_acoustic_period() {
    let r = check("oscillation-period");
    assert!(!r.passed, "it passes now: update the README and this test");
    assert!(
        (0.4..=0.8).contains(&r.measured),
        "{}: {}",
        r.measured,
        r.detail
    );
}

#[test]
fn isothermal_collapse_develops_rho_proportional_to_r_to_the_minus_two() {
    assert_passes(&check("density-slope"));
}

/// Known FAIL, narrowly: seeds 1-4, α 0.45-0.70 by 0.05 collapse up to 0.55,
/// 3 of 4 at 0.60, none from 0.65: threshold 0.617 (halves 0.600, 0.625);
/// the full scan (8 seeds, step 0.025) gives 0.6125 ± 0.018 (README).
#[test]
fn critical_temperature_lies_just_above_the_accepted_range() {
    let r = check("critical-temperature");
    assert!(!r.passed, "it passes now: update the README and this test");
    assert!(
        (0.58..=0.66).contains(&r.measured),
        "{}: {}",
        r.measured,
        r.detail
    );
}

/// Known FAIL: pooled over fig1's parameters, seeds 1-8 (48 rotation-dominated
/// disc particles), the disc is 0.53 as thick as wide, seeds 9-16 give 0.37
/// (and 16 seeds 0.41 with every body near the centre counted): both far
/// above 1.2 alpha beta = 0.08 and the 0.2 limit, so the FAIL is robust.
#[test]
fn fig1_disc_is_thicker_than_a_tenth_of_its_diameter() {
    let r = check("disc-thickness");
    assert!(!r.passed, "it passes now: update the README and this test");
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
fn an_unknown_check_is_refused_by_name() {
    let err = validate::run("nope", Fidelity::Fast, &mut validate::no_recorders).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("nope") && msg.contains("wall-pressure"),
        "{msg}"
    );
}
