//! The state of the system: bodies (gas particles and the merged bodies they
//! form), kept as a structure of arrays and always sorted by id, so iteration
//! order — and therefore every floating-point sum — is deterministic.

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// All bodies. Index `i` of every array refers to the same body.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Bodies {
    /// Stable identity; a merged body keeps the id of its more massive parent.
    pub id: Vec<u32>,
    /// Mass, code units (M = 1 in total).
    pub mass: Vec<f64>,
    /// Position, code units.
    pub pos: Vec<DVec3>,
    /// Velocity, code units.
    pub vel: Vec<DVec3>,
    /// Internal angular momentum kept from mergers, code units.
    pub spin: Vec<DVec3>,
    /// Number of original particles the body contains (1 for gas).
    pub particles: Vec<u32>,
}

impl Bodies {
    /// Number of bodies.
    pub fn len(&self) -> usize {
        self.id.len()
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Appends one body.
    pub fn push(&mut self, id: u32, mass: f64, pos: DVec3, vel: DVec3, particles: u32) {
        self.id.push(id);
        self.mass.push(mass);
        self.pos.push(pos);
        self.vel.push(vel);
        self.spin.push(DVec3::ZERO);
        self.particles.push(particles);
    }

    /// Removes body `i`, keeping the order of the rest.
    pub fn remove(&mut self, i: usize) {
        self.id.remove(i);
        self.mass.remove(i);
        self.pos.remove(i);
        self.vel.remove(i);
        self.spin.remove(i);
        self.particles.remove(i);
    }

    /// Total mass.
    pub fn total_mass(&self) -> f64 {
        self.mass.iter().sum()
    }

    /// Centre of mass and its velocity.
    pub fn centre_of_mass(&self) -> (DVec3, DVec3) {
        let m = self.total_mass();
        let mut x = DVec3::ZERO;
        let mut v = DVec3::ZERO;
        for i in 0..self.len() {
            x += self.mass[i] * self.pos[i];
            v += self.mass[i] * self.vel[i];
        }
        (x / m, v / m)
    }

    /// Linear momentum Σ m v.
    pub fn momentum(&self) -> DVec3 {
        (0..self.len()).map(|i| self.mass[i] * self.vel[i]).sum()
    }

    /// Angular momentum about the origin, orbital Σ m x × v plus spin.
    pub fn angular_momentum(&self) -> DVec3 {
        (0..self.len())
            .map(|i| self.mass[i] * self.pos[i].cross(self.vel[i]) + self.spin[i])
            .sum()
    }

    /// Kinetic energy Σ ½ m v².
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.len())
            .map(|i| 0.5 * self.mass[i] * self.vel[i].length_squared())
            .sum()
    }
}
