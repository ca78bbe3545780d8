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
    /// IAS15's own error control (ε_b against `--epsilon`).
    Epsilon,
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
    // The acceleration criterion η √(d/a) is a rounded square root and a
    // rounded product of d/a, both monotone, so its smallest value over the
    // bodies is η √(min d/a) to the bit: one square root instead of N.
    let mut ratio = f64::INFINITY;
    for i in 0..bodies.len() {
        let a =
            (field.state.gravity[i] + field.state.pressure[i] + field.state.viscosity[i]).length();
        if a > 0.0 && field.state.nearest[i].is_finite() {
            let x = field.state.nearest[i] / a;
            if x < ratio {
                ratio = x;
            }
        }
    }
    if ratio < f64::INFINITY {
        consider(eta * ratio.sqrt(), Limiter::Acceleration);
    }
    let c = field.constants.c2.sqrt();
    let q = field.constants.q;
    let viscous_on = field.constants.forces.viscosity && q > 0.0 && control.viscous_limit;
    for p in &field.state.pair_forces {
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

/// Each body's own adaptive step: the smallest of the criteria above that
/// involve it (its acceleration, and each neighbour pair it is in), at most
/// dt_max. Their minimum is [`adaptive`]'s step, to the bit (the same
/// expressions). What a scheme of individual steps would give each body.
pub fn per_body(bodies: &Bodies, field: &ForceField, control: &StepControl) -> Vec<f64> {
    per_body_of(bodies, field, control, None)
}

/// [`per_body`] for the bodies flagged in `of` only (`None`: all), the
/// others left at dt_max: the same bits for the flagged ones (a minimum over
/// the same criteria, taken in any order), at the cost of those bodies and
/// their pairs.
pub(crate) fn per_body_of(
    bodies: &Bodies,
    field: &ForceField,
    control: &StepControl,
    of: Option<&[bool]>,
) -> Vec<f64> {
    let eta = control.eta;
    let wanted = |i: usize| of.is_none_or(|f| f[i]);
    let mut h = vec![control.dt_max; bodies.len()];
    for (i, h) in h.iter_mut().enumerate() {
        if !wanted(i) {
            continue;
        }
        let a =
            (field.state.gravity[i] + field.state.pressure[i] + field.state.viscosity[i]).length();
        if a > 0.0 && field.state.nearest[i].is_finite() {
            *h = h.min(eta * (field.state.nearest[i] / a).sqrt());
        }
    }
    for p in &field.state.pair_forces {
        let (i, j) = (p.i as usize, p.j as usize);
        if !wanted(i) && !wanted(j) {
            continue;
        }
        let limit = pair_limit(bodies, field, control, p);
        h[i] = h[i].min(limit);
        h[j] = h[j].min(limit);
    }
    h
}

/// The step a neighbour pair allows both its ends: the smallest of the
/// approach, sound and viscous-overshoot criteria (∞ when none applies).
pub(crate) fn pair_limit(
    bodies: &Bodies,
    field: &ForceField,
    control: &StepControl,
    p: &crate::physics::forces::PairForce,
) -> f64 {
    let (eta, q) = (control.eta, field.constants.q);
    let c = field.constants.c2.sqrt();
    let viscous_on = field.constants.forces.viscosity && q > 0.0 && control.viscous_limit;
    let mut limit = f64::INFINITY;
    let v = (bodies.vel[p.i as usize] - bodies.vel[p.j as usize]).length();
    if v > 0.0 {
        limit = limit.min(eta * p.r / v);
    }
    if c > 0.0 && field.constants.forces.pressure {
        limit = limit.min(eta * p.r / c);
    }
    if viscous_on && p.u_r < 0.0 {
        limit = limit.min(control.eta_viscous * p.r / (q * -p.u_r));
    }
    limit
}

/// The level of block steps anchored at `anchor` for a body whose own step
/// is `h`: the smallest k ≤ `max_level` with anchor / 2^k ≤ h.
pub(crate) fn level_for(h: f64, anchor: f64, max_level: u32) -> u32 {
    let mut k = 0;
    while k < max_level && anchor / 2f64.powi(k as i32) > h {
        k += 1;
    }
    k
}

/// Bodies by level of a block (power-of-two) scheme of individual steps:
/// level k steps by h·2^k, h the smallest step, 2^k the largest power of two
/// with h·2^k at most the body's own step ([`per_body`]); levels above
/// `max_level` are counted at it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BlockLevels {
    /// The smallest step (the global step's).
    pub h_min: f64,
    /// Bodies at each level 0 ..= max_level.
    pub counts: Vec<usize>,
    /// The body updates a block scheme makes over those of the global step,
    /// per unit time: Σ 2^(−k_i) / N, in (0, 1]. A lower bound on its cost:
    /// it leaves out predicting the inactive bodies and the bookkeeping.
    pub work_ratio: f64,
}

/// The block levels of bodies whose own steps are `steps`.
pub fn block_levels(steps: &[f64], max_level: u32) -> BlockLevels {
    let h_min = steps.iter().copied().fold(f64::INFINITY, f64::min);
    let mut counts = vec![0; max_level as usize + 1];
    let mut work = 0.0;
    for &h in steps {
        let mut k = 0;
        while k < max_level && h_min * f64::from(1u32 << (k + 1)) <= h {
            k += 1;
        }
        counts[k as usize] += 1;
        work += 1.0 / f64::from(1u32 << k);
    }
    BlockLevels {
        h_min,
        counts,
        work_ratio: if steps.is_empty() {
            1.0
        } else {
            work / steps.len() as f64
        },
    }
}

/// The levels a block scheme anchored at `dt_max` gives bodies whose own
/// steps are `steps`, as codes of individual steps assign them (Phantom's
/// `ibin`, GADGET's time bins): level k steps by dt_max / 2^k, k the
/// smallest level whose step is at most the body's own (level 0 is the
/// coarsest here, the reverse of [`BlockLevels`]); then the limiter of
/// Saitoh & Makino (2009): the two ends of a neighbour pair are at most
/// `max_gap` levels apart, the coarser end refined, repeated until no pair
/// is farther apart (a refinement can pass along a chain of pairs). Levels
/// are capped at `max_level`.
pub fn anchored_levels(
    steps: &[f64],
    dt_max: f64,
    pairs: &[(u32, u32)],
    max_gap: u32,
    max_level: u32,
) -> Vec<u32> {
    let mut levels: Vec<u32> = steps
        .iter()
        .map(|&h| level_for(h, dt_max, max_level))
        .collect();
    loop {
        let mut changed = false;
        for &(i, j) in pairs {
            let (i, j) = (i as usize, j as usize);
            let (coarse, fine) = if levels[i] < levels[j] {
                (i, j)
            } else {
                (j, i)
            };
            if levels[fine] - levels[coarse] > max_gap {
                levels[coarse] = levels[fine] - max_gap;
                changed = true;
            }
        }
        if !changed {
            return levels;
        }
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;
    use crate::physics::field::ForceConstants;
    use crate::physics::forces::gravity::Kernel;
    use crate::physics::forces::PairForce;
    use crate::physics::params::ForceSwitches;

    /// Two bodies 0.1 apart with the given velocities, and a field built by
    /// hand so each criterion can be set alone.
    fn setup(vel: [DVec3; 2], accel: DVec3, c2: f64, u_r: f64) -> (Bodies, ForceField) {
        let mut b = Bodies::default();
        b.push(0, 0.5, DVec3::ZERO, vel[0], 1);
        b.push(1, 0.5, DVec3::new(0.1, 0.0, 0.0), vel[1], 1);
        let mut f = ForceField::new(ForceConstants {
            c2,
            q: 0.5,
            softening: 0.0,
            neighbours: 1,
            forces: ForceSwitches::default(),
            kernel: Kernel::Scalar,
            pair_rule: crate::physics::params::PairRule::Union,
            merged_pressure: 1.0,
            tree_theta: None,
        });
        f.state.pairs = vec![(0, 1)];
        f.state.nearest = vec![0.1, 0.1];
        f.state.pair_forces = vec![PairForce {
            i: 0,
            j: 1,
            r: 0.1,
            u_r,
            pressure: 0.0,
            viscosity: 0.0,
        }];
        f.state.gravity = vec![accel, DVec3::ZERO];
        f.state.pressure = vec![DVec3::ZERO; 2];
        f.state.viscosity = vec![DVec3::ZERO; 2];
        (b, f)
    }

    fn control() -> StepControl {
        StepControl {
            eta: 0.05,
            eta_viscous: 0.2,
            viscous_limit: true,
            dt_max: 0.01,
            dt_min: 1e-12,
            epsilon: 1e-9,
        }
    }

    #[test]
    fn block_levels_take_the_largest_power_of_two_within_each_step() {
        let b = block_levels(&[1.0, 1.9, 2.0, 4.1, 8.0, 100.0], 3);
        assert_eq!(b.h_min, 1.0);
        assert_eq!(b.counts, vec![2, 1, 1, 2]);
        assert_eq!(b.work_ratio, (1.0 + 1.0 + 0.5 + 0.25 + 0.125 + 0.125) / 6.0);
        // One step for all: no saving.
        let same = block_levels(&[0.3; 5], 10);
        assert_eq!(same.counts[0], 5);
        assert_eq!(same.work_ratio, 1.0);
    }

    #[test]
    fn each_pair_limits_both_its_bodies_and_the_smallest_is_the_global_step() {
        let (b, f) = setup(
            [DVec3::new(1.0, 0.0, 0.0), DVec3::ZERO],
            DVec3::new(1.0, 0.0, 0.0),
            0.0,
            -1.0,
        );
        let c = control();
        let h = per_body(&b, &f, &c);
        let (global, _) = adaptive(&b, &f, &c);
        assert_eq!(h[0], h[1], "one pair sets both");
        assert_eq!(h.iter().copied().fold(f64::INFINITY, f64::min), global);
    }

    #[test]
    fn with_nothing_to_resolve_the_step_is_dt_max() {
        let (b, f) = setup([DVec3::ZERO; 2], DVec3::ZERO, 0.0, 0.0);
        assert_eq!(adaptive(&b, &f, &control()), (0.01, Limiter::Maximum));
    }

    #[test]
    fn acceleration_sets_eta_sqrt_d_over_a() {
        let (b, f) = setup([DVec3::ZERO; 2], DVec3::new(0.0, 4.0, 0.0), 0.0, 0.0);
        let (h, why) = adaptive(&b, &f, &control());
        assert_eq!(why, Limiter::Acceleration);
        assert!((h - 0.05 * (0.1f64 / 4.0).sqrt()).abs() < 1e-15, "{h}");
    }

    #[test]
    fn approach_sets_eta_r_over_relative_speed() {
        let v = [DVec3::new(1.0, 0.0, 0.0), DVec3::new(-1.0, 0.0, 0.0)];
        let (b, f) = setup(v, DVec3::ZERO, 0.0, 0.0);
        let (h, why) = adaptive(&b, &f, &control());
        assert_eq!(why, Limiter::Approach);
        assert!((h - 0.05 * 0.1 / 2.0).abs() < 1e-15, "{h}");
    }

    #[test]
    fn sound_sets_eta_r_over_c_only_with_pressure_on() {
        let (b, mut f) = setup([DVec3::ZERO; 2], DVec3::ZERO, 9.0, 0.0);
        let (h, why) = adaptive(&b, &f, &control());
        assert_eq!(why, Limiter::Sound);
        assert!((h - 0.05 * 0.1 / 3.0).abs() < 1e-15, "{h}");
        f.constants.forces.pressure = false;
        assert_eq!(adaptive(&b, &f, &control()).1, Limiter::Maximum);
    }

    #[test]
    fn viscous_overshoot_bounds_approaching_pairs_unless_switched_off() {
        // u_r = −30: h ≤ η_v r / (Q |u_r|) = 0.2 · 0.1 / 15.
        let (b, f) = setup([DVec3::ZERO; 2], DVec3::ZERO, 0.0, -30.0);
        let (h, why) = adaptive(&b, &f, &control());
        assert_eq!(why, Limiter::Viscous);
        assert!((h - 0.2 * 0.1 / 15.0).abs() < 1e-15, "{h}");
        // A receding pair, or the limit switched off, leaves dt_max.
        let (b2, f2) = setup([DVec3::ZERO; 2], DVec3::ZERO, 0.0, 30.0);
        assert_eq!(adaptive(&b2, &f2, &control()).1, Limiter::Maximum);
        let off = StepControl {
            viscous_limit: false,
            ..control()
        };
        assert_eq!(adaptive(&b, &f, &off).1, Limiter::Maximum);
    }

    #[test]
    fn the_smallest_criterion_wins() {
        // Approach gives 0.0025, sound (C = 10) 0.0005, acceleration 0.0079.
        let v = [DVec3::new(1.0, 0.0, 0.0), DVec3::new(-1.0, 0.0, 0.0)];
        let (b, f) = setup(v, DVec3::new(4.0, 0.0, 0.0), 100.0, 0.0);
        let (h, why) = adaptive(&b, &f, &control());
        assert_eq!(why, Limiter::Sound);
        assert!((h - 0.0005).abs() < 1e-15, "{h}");
    }

    #[test]
    fn anchored_levels_quantise_down_from_dt_max_and_keep_neighbours_within_the_gap() {
        // dt_max = 1: steps 1, 0.5, 0.3 (-> 0.25), 0.01 (-> 1/128).
        let steps = [1.0, 0.5, 0.3, 0.01];
        assert_eq!(anchored_levels(&steps, 1.0, &[], 2, 30), vec![0, 1, 2, 7]);
        // A chain 0 - 1 - 2 - 3: body 3 at level 7 pulls body 2 to 5, body 1
        // to 3 and body 0 to 1, whatever their own steps.
        let chain = [(0, 1), (1, 2), (2, 3)];
        assert_eq!(
            anchored_levels(&steps, 1.0, &chain, 2, 30),
            vec![1, 3, 5, 7]
        );
        // With a gap of 1 every link is one level.
        assert_eq!(
            anchored_levels(&steps, 1.0, &chain, 1, 30),
            vec![4, 5, 6, 7]
        );
        // The cap.
        assert_eq!(anchored_levels(&[1e-30], 1.0, &[], 2, 20), vec![20]);
    }
}
