//! The force field: working buffers that hold, for the current state of the
//! bodies, the neighbour pairs, the per-force accelerations and the
//! gravitational potential. Kept apart from the state ([`crate::physics::bodies`]); it
//! is recomputed from the bodies by [`ForceField::evaluate`].

use glam::DVec3;

use crate::physics::bodies::Bodies;
use crate::physics::forces::{gravity, neighbours, pressure, tree, PairForce};
use crate::physics::params::{ForceSwitches, PairRule};
use crate::physics::timers::{Stage, StageTimers};

/// The constants the forces need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceConstants {
    /// Applied C² of eq. (1), code units.
    pub c2: f64,
    /// Q of eq. (2).
    pub q: f64,
    /// Plummer softening ε.
    pub softening: f64,
    /// k of the neighbour rule.
    pub neighbours: usize,
    /// Which forces act.
    pub forces: ForceSwitches,
    /// The gravity pair kernel.
    pub kernel: gravity::Kernel,
    /// Which neighbour pairs push.
    pub pair_rule: PairRule,
    /// Factor on the pressure of a pair with a merged body.
    pub merged_pressure: f64,
    /// Gravity by the Barnes–Hut tree at this opening angle; `None`:
    /// direct summation.
    pub tree_theta: Option<f64>,
}

/// Accelerations and pair diagnostics at the current state.
#[derive(Debug, Clone)]
pub struct ForceField {
    /// Constants.
    pub constants: ForceConstants,
    /// The neighbour pairs that push (indices, i < j), sorted: each once
    /// under [`PairRule::Union`]; under [`PairRule::OwnNeighbour`] a pair
    /// that both ends chose appears twice.
    pub pairs: Vec<(u32, u32)>,
    /// Each body's nearest-neighbour distance.
    pub nearest: Vec<f64>,
    /// Per-pair pressure and viscous forces.
    pub pair_forces: Vec<PairForce>,
    /// Gravitational acceleration of each body.
    pub gravity: Vec<DVec3>,
    /// Pressure acceleration of each body.
    pub pressure: Vec<DVec3>,
    /// Viscous acceleration of each body.
    pub viscosity: Vec<DVec3>,
    /// Gravitational potential energy W.
    pub potential: f64,
    /// Time spent per stage.
    pub timers: StageTimers,
    /// Whether [`ForceField::evaluate`] finds the neighbour pairs. Off only
    /// when nothing reads them (no pressure, no viscosity, no merging, a
    /// step not set from the nearest distances, nothing recorded): then
    /// `pairs` and `pair_forces` stay empty and every `nearest` is ∞.
    pub neighbours_on: bool,
    neighbour_scratch: neighbours::NeighbourScratch,
    gravity_scratch: gravity::GravityScratch,
    tree_scratch: tree::TreeScratch,
}

impl ForceField {
    /// An empty field with the given constants.
    pub fn new(constants: ForceConstants) -> Self {
        let kernel = constants.kernel;
        Self {
            constants,
            pairs: Vec::new(),
            nearest: Vec::new(),
            pair_forces: Vec::new(),
            gravity: Vec::new(),
            pressure: Vec::new(),
            viscosity: Vec::new(),
            potential: 0.0,
            timers: StageTimers::default(),
            neighbours_on: true,
            neighbour_scratch: Default::default(),
            gravity_scratch: gravity::GravityScratch::new(kernel, gravity::PARALLEL_MIN_N),
            tree_scratch: tree::TreeScratch::default(),
        }
    }

    /// Recomputes everything from the bodies: neighbours → pressure and
    /// viscosity → gravity.
    pub fn evaluate(&mut self, bodies: &Bodies) {
        self.evaluate_with(bodies, true);
    }

    /// [`ForceField::evaluate`] for a state whose potential energy nothing
    /// reads (IAS15's nodes, RK4's inner stages): the same accelerations, bit
    /// for bit; `potential` is left as it was, and the kernels that can
    /// leave W out of the pair loop do.
    pub fn evaluate_forces(&mut self, bodies: &Bodies) {
        self.evaluate_with(bodies, false);
    }

    fn evaluate_with(&mut self, bodies: &Bodies, with_potential: bool) {
        let n = bodies.len();
        let c = self.constants;
        for a in [&mut self.gravity, &mut self.pressure, &mut self.viscosity] {
            a.clear();
            a.resize(n, DVec3::ZERO);
        }
        if self.neighbours_on {
            self.neighbours_and_pair_forces(bodies);
        } else {
            self.pairs.clear();
            self.pair_forces.clear();
            self.nearest.clear();
            self.nearest.resize(n, f64::INFINITY);
        }
        let t = self.timers.start();
        let potential = match (c.forces.gravity, c.tree_theta) {
            (false, _) => 0.0,
            (true, None) if !with_potential => {
                gravity::forces(
                    bodies,
                    c.softening,
                    &mut self.gravity_scratch,
                    &mut self.gravity,
                );
                self.potential
            }
            (true, None) => gravity::accelerations(
                bodies,
                c.softening,
                &mut self.gravity_scratch,
                &mut self.gravity,
            ),
            (true, Some(theta)) => tree::accelerations(
                bodies,
                c.softening,
                theta,
                &mut self.tree_scratch,
                &mut self.gravity,
            ),
        };
        if with_potential {
            self.potential = potential;
        }
        self.timers.lap(Stage::Gravity, t);
    }

    /// Turns the neighbour search on (finding this state's pairs at once,
    /// the accelerations left as they are) or off for the next evaluation.
    pub fn set_neighbours(&mut self, on: bool, bodies: &Bodies) {
        if on && !self.neighbours_on {
            self.neighbours_on = true;
            let (p, v) = (self.pressure.clone(), self.viscosity.clone());
            self.neighbours_and_pair_forces(bodies);
            (self.pressure, self.viscosity) = (p, v);
        }
        self.neighbours_on = on;
    }

    /// The neighbour search and the pressure and viscosity it gives, each
    /// timed under its own stage.
    fn neighbours_and_pair_forces(&mut self, bodies: &Bodies) {
        let c = self.constants;
        let t = self.timers.start();
        let search = match c.pair_rule {
            PairRule::Union => neighbours::find_pairs,
            PairRule::OwnNeighbour => neighbours::find_own_pairs,
        };
        search(
            bodies,
            c.neighbours,
            &mut self.neighbour_scratch,
            &mut self.pairs,
            &mut self.nearest,
        );
        let t = self.timers.lap(Stage::Neighbours, t);
        pressure::accelerations(
            bodies,
            &self.pairs,
            &c,
            &mut self.pressure,
            &mut self.viscosity,
            &mut self.pair_forces,
        );
        self.timers.lap(Stage::PairForces, t);
    }

    /// Mean interacting partners per body (distinct partners: a pair that
    /// pushes twice counts once).
    pub fn mean_neighbours(&self) -> f64 {
        neighbours::mean_partners(neighbours::distinct_pairs(&self.pairs), self.nearest.len())
    }
}
