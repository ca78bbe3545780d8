//! A rigid, reflecting spherical wall of radius R about the origin: the
//! boundary of the paper's "bounded gas sphere" tests (§2, Larson 1978b).
//!
//! After each step, any body found outside the wall (|x| > R) is mirrored back
//! inside, x → x̂ (2R − |x|), and its outward radial velocity is reversed,
//! v → v − 2 (v·x̂) x̂ (only if v·x̂ > 0). The reflection is elastic: kinetic
//! energy is unchanged. The wall receives the momentum 2 m (v·x̂) per bounce,
//! and its time average per unit area is the wall pressure:
//!
//!   P = Σ_bounces 2 m v_r / (4π R² T).
//!
//! With the wall off (R = 0, the default) nothing here runs, so every other
//! run is bitwise unchanged.

use crate::physics::bodies::Bodies;

/// What one reflection pass did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Bounces {
    /// Bodies reflected.
    pub count: usize,
    /// Outward momentum given to the wall, Σ 2 m v_r, code units.
    pub impulse: f64,
}

/// Reflects every body outside radius `r_wall` back inside; returns the bounces.
pub fn reflect(bodies: &mut Bodies, r_wall: f64) -> Bounces {
    let mut out = Bounces::default();
    for i in 0..bodies.len() {
        let r = bodies.pos[i].length();
        if r <= r_wall || r == 0.0 {
            continue;
        }
        let n = bodies.pos[i] / r;
        // Mirror in the wall; a body more than 2R out (never in practice) is put on it.
        bodies.pos[i] = n * (2.0 * r_wall - r).max(0.0);
        let v_r = bodies.vel[i].dot(n);
        if v_r > 0.0 {
            bodies.vel[i] -= 2.0 * v_r * n;
            out.impulse += 2.0 * bodies.mass[i] * v_r;
        }
        out.count += 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn an_outgoing_body_is_mirrored_and_gives_twice_its_radial_momentum() {
        let mut b = Bodies::default();
        b.push(
            0,
            0.5,
            DVec3::new(1.1, 0.0, 0.0),
            DVec3::new(2.0, 1.0, 0.0),
            1,
        );
        b.push(
            1,
            0.5,
            DVec3::new(0.5, 0.0, 0.0),
            DVec3::new(3.0, 0.0, 0.0),
            1,
        );
        let hit = reflect(&mut b, 1.0);
        assert_eq!(hit.count, 1);
        assert!((hit.impulse - 2.0).abs() < 1e-15);
        assert!((b.pos[0].x - 0.9).abs() < 1e-15);
        assert_eq!(b.vel[0], DVec3::new(-2.0, 1.0, 0.0));
        assert_eq!(b.vel[1], DVec3::new(3.0, 0.0, 0.0), "inside: untouched");
    }
}
