//! The paper's six figures as named presets. N, α, β, the neighbour rule and
//! the snapshot times come from the captions; the seeds are ours (Larson's
//! random numbers are not known), fixed so a scene is reproducible.

use serde::Serialize;

use crate::error::{Error, Result};
use crate::physics::params::Params;

/// A named scene.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Scene {
    /// Name on the command line.
    pub name: &'static str,
    /// Number of particles.
    pub n: usize,
    /// α.
    pub alpha: f64,
    /// β.
    pub beta: f64,
    /// k of the neighbour rule.
    pub neighbours: usize,
    /// The caption's snapshot times, t_ff; the last is the end time.
    pub times_tff: &'static [f64],
    /// Seeds; fig6 has two (6a, 6b).
    pub seeds: &'static [u64],
    /// What the paper shows.
    pub paper_saw: &'static str,
}

/// All scenes in figure order.
pub const SCENES: [Scene; 6] = [
    Scene {
        name: "fig1",
        n: 100,
        alpha: 0.35,
        beta: 0.19,
        neighbours: 1,
        times_tff: &[1.5, 4.2],
        seeds: &[1],
        paper_saw: "one central object that has accreted 28 particles by 4.2 t_ff, in a flattened envelope whose inner part is an accretion disc (XZ view)",
    },
    Scene {
        name: "fig2",
        n: 150,
        alpha: 0.25,
        beta: 0.30,
        neighbours: 1,
        times_tff: &[2.3, 2.9, 4.0],
        seeds: &[1],
        paper_saw: "a central object and a transient spiral arm, part of which condenses into a second object; a binary of two nearly equal objects at 4.0 t_ff",
    },
    Scene {
        name: "fig3",
        n: 150,
        alpha: 0.20,
        beta: 0.30,
        neighbours: 1,
        times_tff: &[2.0, 2.6, 4.3],
        seeds: &[1],
        paper_saw: "about four condensations early, two of which merge; a hierarchical triple that survives to 4.3 t_ff",
    },
    Scene {
        name: "fig4",
        n: 150,
        alpha: 0.15,
        beta: 0.19,
        neighbours: 1,
        times_tff: &[1.7, 3.7],
        seeds: &[1],
        paper_saw: "a more compact collapse; six objects at 3.7 t_ff, dominated by two binary pairs with two smaller peripheral objects",
    },
    Scene {
        name: "fig5",
        n: 150,
        alpha: 0.10,
        beta: 0.30,
        neighbours: 1,
        times_tff: &[2.3, 3.5],
        seeds: &[1],
        paper_saw: "a very irregular collapse with many condensations, most of which survive as objects; binary subsystems",
    },
    Scene {
        name: "fig6",
        n: 150,
        alpha: 0.075,
        beta: 0.30,
        neighbours: 3,
        times_tff: &[4.0],
        seeds: &[1, 2],
        paper_saw: "with ~3.8 neighbours per particle: more low-mass objects, more mass accreted, binaries, multiples and a hierarchy of subsystems (6a and 6b differ only in the random positions)",
    },
];

/// Every name [`Scene::find`] accepts: the six scenes, and fig6's two seeds
/// as `fig6a` and `fig6b`.
pub const SCENE_NAMES: [&str; 8] = [
    "fig1", "fig2", "fig3", "fig4", "fig5", "fig6", "fig6a", "fig6b",
];

impl Scene {
    /// Looks a scene up by name; `fig6a` and `fig6b` select fig6's seeds.
    /// Returns the scene and the seed to use.
    pub fn find(name: &str) -> Result<(Scene, u64)> {
        let (base, variant) = match name {
            "fig6a" => ("fig6", 0),
            "fig6b" => ("fig6", 1),
            other => (other, 0),
        };
        let scene = SCENES
            .iter()
            .find(|s| s.name == base)
            .copied()
            .ok_or_else(|| Error::UnknownScene(name.to_string()))?;
        Ok((scene, scene.seeds[variant]))
    }

    /// The end time, t_ff (the last snapshot).
    pub fn t_end_tff(&self) -> f64 {
        self.times_tff.last().copied().unwrap_or(4.0)
    }

    /// The scene's parameters with the given seed, defaults elsewhere.
    pub fn params(&self, seed: u64) -> Params {
        Params {
            n: self.n,
            alpha: self.alpha,
            beta: self.beta,
            neighbours: self.neighbours,
            seed,
            t_end_tff: self.t_end_tff(),
            ..Params::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_scene_is_valid_and_found_by_name() {
        for s in SCENES {
            let (found, seed) = Scene::find(s.name).unwrap();
            found.params(seed).validate().unwrap();
        }
        assert_eq!(Scene::find("fig6b").unwrap().1, 2);
        assert!(Scene::find("nope").is_err());
    }
}
