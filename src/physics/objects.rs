//! Objects: the paper's "coalesced objects" are merged bodies. A body counts
//! as an object once it holds at least `min_particles` original particles.
//!
//! Default 3, because: the paper's smallest objects are "about one-fifth of the
//! initial Jeans mass", which at α = 0.10, N = 150 is 150 / 11.2 / 5 ≈ 2.7
//! particles, and a two-particle body is the most common spurious merger (a
//! chance close pass, not a bound condensation).

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::physics::bodies::Bodies;

/// One object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Object {
    /// The body's id (stable while it accretes).
    pub id: u32,
    /// Original particles it holds.
    pub particles: u32,
    /// Its share of the total mass, 0–1.
    pub mass_share: f64,
    /// Position, code units.
    pub position: [f64; 3],
}

/// The objects, most massive first (ties by id).
pub fn objects(bodies: &Bodies, min_particles: u32) -> Vec<Object> {
    let total = bodies.total_mass();
    let mut out: Vec<Object> = (0..bodies.len())
        .filter(|&i| bodies.particles[i] >= min_particles)
        .map(|i| Object {
            id: bodies.id[i],
            particles: bodies.particles[i],
            mass_share: bodies.mass[i] / total,
            position: bodies.pos[i].to_array(),
        })
        .collect();
    out.sort_by(|a, b| b.mass_share.total_cmp(&a.mass_share).then(a.id.cmp(&b.id)));
    out
}

/// Number of objects and the largest object's share of the total mass (0 if none).
pub fn count_and_largest_share(bodies: &Bodies, min_particles: u32) -> (usize, f64) {
    let total = bodies.total_mass();
    let mut count = 0;
    let mut largest: f64 = 0.0;
    for i in 0..bodies.len() {
        if bodies.particles[i] >= min_particles {
            count += 1;
            largest = largest.max(bodies.mass[i] / total);
        }
    }
    (count, largest)
}

/// Position of an object as a vector.
pub fn position(o: &Object) -> DVec3 {
    DVec3::from_array(o.position)
}
