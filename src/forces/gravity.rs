//! Direct-summation Newtonian gravity between all pairs, with optional Plummer
//! softening ε:
//!
//!   a_i = −Σ_{j≠i} G m_j (x_i − x_j) / (|x_i − x_j|² + ε²)^{3/2},
//!   W   = −Σ_{i<j} G m_i m_j / (|x_i − x_j|² + ε²)^{1/2}.
//!
//! The symmetric pair loop visits each pair once and applies equal and
//! opposite forces, so the sum of m a is zero to round-off.

use glam::DVec3;

use crate::bodies::Bodies;

/// Scratch arrays for the kernel (structure of arrays).
#[derive(Debug, Default, Clone)]
pub struct GravityScratch {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    m: Vec<f64>,
    ax: Vec<f64>,
    ay: Vec<f64>,
    az: Vec<f64>,
}

/// Gravitational accelerations into `acc` (overwritten); returns the potential energy W.
pub fn accelerations(
    bodies: &Bodies,
    softening: f64,
    scratch: &mut GravityScratch,
    acc: &mut [DVec3],
) -> f64 {
    let n = bodies.len();
    let s = scratch;
    s.x.clear();
    s.y.clear();
    s.z.clear();
    s.m.clear();
    for i in 0..n {
        s.x.push(bodies.pos[i].x);
        s.y.push(bodies.pos[i].y);
        s.z.push(bodies.pos[i].z);
        s.m.push(bodies.mass[i]);
    }
    s.ax.clear();
    s.ax.resize(n, 0.0);
    s.ay.clear();
    s.ay.resize(n, 0.0);
    s.az.clear();
    s.az.resize(n, 0.0);
    let eps2 = softening * softening;
    let mut potential = 0.0;
    for i in 0..n {
        let (xi, yi, zi, mi) = (s.x[i], s.y[i], s.z[i], s.m[i]);
        let (mut axi, mut ayi, mut azi, mut pot_i) = (0.0, 0.0, 0.0, 0.0);
        // Iterators over the tails j > i: no bounds checks in the hot loop.
        let sources = s.x[i + 1..]
            .iter()
            .zip(&s.y[i + 1..])
            .zip(&s.z[i + 1..])
            .zip(&s.m[i + 1..]);
        let sinks = s.ax[i + 1..]
            .iter_mut()
            .zip(s.ay[i + 1..].iter_mut())
            .zip(s.az[i + 1..].iter_mut());
        for ((((xj, yj), zj), mj), ((axj, ayj), azj)) in sources.zip(sinks) {
            let dx = xj - xi;
            let dy = yj - yi;
            let dz = zj - zi;
            let r2 = dx * dx + dy * dy + dz * dz + eps2;
            let inv_r = 1.0 / r2.sqrt();
            let inv_r3 = inv_r * inv_r * inv_r;
            let fj = mj * inv_r3;
            let fi = mi * inv_r3;
            axi += fj * dx;
            ayi += fj * dy;
            azi += fj * dz;
            *axj -= fi * dx;
            *ayj -= fi * dy;
            *azj -= fi * dz;
            pot_i += mj * inv_r;
        }
        s.ax[i] += axi;
        s.ay[i] += ayi;
        s.az[i] += azi;
        potential -= mi * pot_i;
    }
    for (i, a) in acc.iter_mut().enumerate().take(n) {
        *a = DVec3::new(s.ax[i], s.ay[i], s.az[i]);
    }
    potential
}

/// Potential energy W alone (used for the initial conditions).
pub fn potential_energy(bodies: &Bodies, softening: f64) -> f64 {
    let eps2 = softening * softening;
    let mut w = 0.0;
    for i in 0..bodies.len() {
        for j in i + 1..bodies.len() {
            let r2 = bodies.pos[i].distance_squared(bodies.pos[j]) + eps2;
            w -= bodies.mass[i] * bodies.mass[j] / r2.sqrt();
        }
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_bodies_attract_by_inverse_square() {
        let mut b = Bodies::default();
        b.push(0, 2.0, DVec3::ZERO, DVec3::ZERO, 1);
        b.push(1, 3.0, DVec3::new(2.0, 0.0, 0.0), DVec3::ZERO, 1);
        let mut acc = vec![DVec3::ZERO; 2];
        let w = accelerations(&b, 0.0, &mut GravityScratch::default(), &mut acc);
        assert!((acc[0].x - 3.0 / 4.0).abs() < 1e-15);
        assert!((acc[1].x + 2.0 / 4.0).abs() < 1e-15);
        assert!((w + 3.0).abs() < 1e-15);
        assert!((w - potential_energy(&b, 0.0)).abs() < 1e-15);
    }
}
