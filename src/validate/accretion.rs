//! Fig. 1's accretion disc (Larson 1978 §2–3): "an accretion disc with a
//! thickness as small as ≈ 10 per cent of its diameter", and "the rate at
//! which the particles in the disc spiral into the central object provides an
//! empirical estimate of the Reynolds number … R ≈ 50, which corresponds to a
//! spiralling-in time of the order of 5–10 orbital periods".
//!
//! **Disc thickness.** The fig1 scene (N = 100, α = 0.35, β = 0.19, seed 1) at
//! 4.2 t_ff; the members are the bodies within [`crate::disc::DISC_RADIUS`]
//! (0.25 R0) of the largest merged body, rotated so their angular momentum is
//! +z; thickness / diameter = z_rms / R_rms ([`crate::disc::analyse`]).
//! Expected ≈ 0.1 (PHYSICS.md: H/R ≈ 1.2 αβ ≈ 0.1); accepted 0.05 – 0.2.
//!
//! **Reynolds number.** With t_in ~ r²/ν the spiral-in time from radius r and
//! R = v_φ r / ν, each particle gives R = Ω t_in, Ω = v_φ / r its angular
//! velocity about the central object. The fig1 parameters (seeds 1–8; 1–3
//! fast, pooled: one run's disc holds only a handful) are run to `T_SELECT`
//! (4.2 t_ff, when Fig. 1 shows the disc); the gas particles then within
//! 0.25 R0 of the central (largest) body whose motion about it is mostly
//! rotation (v_φ > |v_r|) are the disc sample, each with its r and Ω. The run continues to
//! `T_FOLLOW`; a particle's t_in is the time until it is absorbed by the
//! central body (directly or inside a body the centre later absorbs). R is
//! the median of Ω t_in over the sample, particles never absorbed counting as
//! +∞ — the median is exact as long as more than half were absorbed, and the
//! check reports NaN (FAIL) otherwise. Expected ≈ 50; accepted 25 – 100.

use std::collections::BTreeMap;

use super::{advance, recorded, CheckResult, Fidelity, Recorders};
use crate::disc::{self, DISC_RADIUS};
use crate::error::Result;
use crate::events::Event;
use crate::scenes::Scene;
use crate::units;
use crate::{InitialConditions, Simulation};

/// When the disc sample is taken, t_ff.
pub const T_SELECT: f64 = 4.2;
/// How long the sample is followed, t_ff.
pub const T_FOLLOW: f64 = 10.0;

fn fig1(seed: Option<u64>) -> Result<Simulation> {
    let (scene, fig_seed) = Scene::find("fig1")?;
    let params = crate::Params {
        t_end_tff: T_FOLLOW,
        ..scene.params(seed.unwrap_or(fig_seed))
    };
    Simulation::new(params, InitialConditions::Sphere)
}

/// Thickness / diameter of fig1's inner envelope at 4.2 t_ff, 0.05 – 0.2.
pub fn disc_thickness(_fidelity: Fidelity, recorders: &mut Recorders) -> Result<CheckResult> {
    let mut sim = fig1(None)?;
    recorded(recorders, "disc-thickness", &mut sim, |sim, rec| {
        advance(sim, rec, units::tff_to_code(4.2), |_| {})
    })?;
    let d = disc::analyse(sim.bodies(), DISC_RADIUS);
    let (ratio, detail) = match &d {
        Some(d) => (
            d.thickness_ratio,
            format!(
                "fig1 (N = 100, alpha 0.35, beta 0.19, seed 1) at 4.2 t_ff: {} members within {DISC_RADIUS} R0 of the central object ({} particles); z_rms / R_rms in the disc frame",
                d.members(),
                d.centre_particles
            ),
        ),
        None => (f64::NAN, "fig1 at 4.2 t_ff: no central object with three disc members".into()),
    };
    Ok(CheckResult::new(
        "disc-thickness",
        "thickness / diameter",
        ratio,
        0.1,
        (0.05, 0.2),
        "0.05-0.2",
        detail,
    ))
}

/// A disc particle: radius and angular velocity about the centre at selection.
struct Member {
    r: f64,
    omega: f64,
    accreted_at: Option<f64>,
}

/// Seeds of the fig1 parameters pooled for the Reynolds number.
fn seeds(fidelity: Fidelity) -> std::ops::RangeInclusive<u64> {
    match fidelity {
        Fidelity::Full => 1..=8,
        Fidelity::Fast => 1..=3,
    }
}

/// The disc sample of one fig1-parameter run, followed to `T_FOLLOW`.
fn disc_sample(seed: u64, recorders: &mut Recorders) -> Result<Vec<Member>> {
    let mut sim = fig1(Some(seed))?;
    let (t_sel, t_end) = (units::tff_to_code(T_SELECT), units::tff_to_code(T_FOLLOW));
    let mut members: BTreeMap<u32, Member> = BTreeMap::new();
    let mut centre = 0;
    let mut host: BTreeMap<u32, u32> = BTreeMap::new();
    let label = format!("reynolds-number-seed{seed}");
    recorded(recorders, &label, &mut sim, |sim, rec| {
        advance(sim, rec, t_sel, |_| {})?;
        let b = sim.bodies();
        let c = (0..b.len())
            .max_by(|&x, &y| b.mass[x].total_cmp(&b.mass[y]).then(b.id[y].cmp(&b.id[x])))
            .filter(|&c| b.particles[c] >= 2);
        let Some(c) = c else { return Ok(()) };
        centre = b.id[c];
        for i in 0..b.len() {
            let (dx, dv) = (b.pos[i] - b.pos[c], b.vel[i] - b.vel[c]);
            let r = dx.length();
            let omega = if r > 0.0 {
                dx.cross(dv).length() / (r * r)
            } else {
                0.0
            };
            let v_r = if r > 0.0 { dv.dot(dx) / r } else { 0.0 };
            // Disc particles: gas near the centre whose motion is mostly rotation.
            if i != c && b.particles[i] == 1 && r <= DISC_RADIUS && omega * r > v_r.abs() {
                members.insert(
                    b.id[i],
                    Member {
                        r,
                        omega,
                        accreted_at: None,
                    },
                );
                host.insert(b.id[i], b.id[i]);
            }
        }
        let t0 = sim.time();
        advance(sim, rec, t_end, |s| {
            for e in s.events() {
                let Event::Merge(m) = e else { continue };
                if m.absorbed == centre {
                    centre = m.survivor;
                }
                for (id, h) in host.iter_mut() {
                    if *h == m.absorbed {
                        *h = m.survivor;
                    }
                    let mem = members.get_mut(id).expect("every host has a member");
                    if *h == centre && mem.accreted_at.is_none() {
                        mem.accreted_at = Some(s.time() - t0);
                    }
                }
            }
        })
    })?;
    Ok(members.into_values().collect())
}

/// Reynolds number Ω t_in of fig1's disc particles, 25 – 100.
pub fn reynolds_number(fidelity: Fidelity, recorders: &mut Recorders) -> Result<CheckResult> {
    let mut members = Vec::new();
    for seed in seeds(fidelity) {
        members.extend(disc_sample(seed, recorders)?);
    }
    let mut values: Vec<f64> = members
        .iter()
        .map(|m| m.accreted_at.map_or(f64::INFINITY, |t| m.omega * t))
        .collect();
    values.sort_by(f64::total_cmp);
    let accreted = members.iter().filter(|m| m.accreted_at.is_some()).count();
    let median = if values.is_empty() {
        f64::NAN
    } else {
        let k = values.len();
        let mid = if k % 2 == 1 {
            values[k / 2]
        } else {
            0.5 * (values[k / 2 - 1] + values[k / 2])
        };
        if mid.is_finite() {
            mid
        } else {
            f64::NAN
        }
    };
    let r_mean = members.iter().map(|m| m.r).sum::<f64>() / members.len().max(1) as f64;
    let orbits = median / std::f64::consts::TAU;
    Ok(CheckResult::new(
        "reynolds-number",
        "Reynolds number Omega t_in",
        median,
        50.0,
        (25.0, 100.0),
        "25-100",
        format!(
            "fig1's parameters, seeds {:?}: {} rotation-dominated gas particles within {DISC_RADIUS} R0 of the central object at {T_SELECT} t_ff (mean r {r_mean:.3} R0), {accreted} absorbed by it before {T_FOLLOW} t_ff; median Omega t_in (spiral-in in {orbits:.1} orbits)",
            seeds(fidelity),
            members.len()
        ),
    ))
}
