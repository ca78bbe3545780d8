//! Fragmentation events: what the simulation reports to recorders besides its state.

use serde::{Deserialize, Serialize};

/// Something that happened during a step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Event {
    /// Two bodies came within the capture radius and merged.
    Merge(Merger),
    /// A body reached `min_particles` and became an object.
    Formed(Formed),
}

/// A merger. The survivor keeps its id; the absorbed body disappears.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Merger {
    /// Step during which it happened.
    pub step: u64,
    /// Simulated time, t_ff.
    pub time_tff: f64,
    /// Id of the surviving (more massive; on a tie, lower-id) body.
    pub survivor: u32,
    /// Id of the absorbed body.
    pub absorbed: u32,
    /// Mass of the survivor before the merger.
    pub survivor_mass: f64,
    /// Mass of the absorbed body.
    pub absorbed_mass: f64,
    /// Particles in the merged body.
    pub particles: u32,
    /// Position of the merged body (the pair's centre of mass).
    pub position: [f64; 3],
    /// Separation at capture.
    pub separation: f64,
}

/// An object formed: a body reached `min_particles`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Formed {
    /// Step.
    pub step: u64,
    /// Simulated time, t_ff.
    pub time_tff: f64,
    /// The body's id.
    pub id: u32,
    /// Its particles.
    pub particles: u32,
    /// Its mass.
    pub mass: f64,
}

impl Event {
    /// The step.
    pub fn step(&self) -> u64 {
        match self {
            Event::Merge(m) => m.step,
            Event::Formed(f) => f.step,
        }
    }

    /// Simulated time, t_ff.
    pub fn time_tff(&self) -> f64 {
        match self {
            Event::Merge(m) => m.time_tff,
            Event::Formed(f) => f.time_tff,
        }
    }

    /// "merge" or "formed".
    pub fn kind(&self) -> &'static str {
        match self {
            Event::Merge(_) => "merge",
            Event::Formed(_) => "formed",
        }
    }

    /// A one-line description for logs.
    pub fn describe(&self) -> String {
        match self {
            Event::Merge(m) => format!(
                "merge: body {} (m = {:.4}) absorbed body {} (m = {:.4}) -> {} particles at ({:.3}, {:.3}, {:.3})",
                m.survivor, m.survivor_mass, m.absorbed, m.absorbed_mass, m.particles,
                m.position[0], m.position[1], m.position[2]
            ),
            Event::Formed(f) => format!(
                "formed: body {} became an object with {} particles (m = {:.4})",
                f.id, f.particles, f.mass
            ),
        }
    }
}
