//! The force field: working buffers that hold, for the current state of the
//! bodies, the neighbour pairs, the per-force accelerations and the
//! gravitational potential. Kept apart from the state ([`crate::physics::bodies`]); it
//! is recomputed from the bodies by [`ForceField::evaluate`].

use std::time::Instant;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::partner;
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

/// What an evaluation leaves: the neighbour pairs, the per-force
/// accelerations and the potential of one state. It is part of a run's
/// state, not a function of its bodies alone (the leapfrog evaluates the
/// viscosity with the half-step velocities, before the closing kick), so a
/// checkpoint stores it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FieldState {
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
}

/// The force field: its constants, what the last evaluation left
/// ([`FieldState`]), and the workspace of evaluations (scratch, timers,
/// mode switches).
#[derive(Debug, Clone)]
pub struct ForceField {
    /// Constants.
    pub constants: ForceConstants,
    /// What the last evaluation left.
    pub state: FieldState,
    /// Time spent per stage. Neighbours and pair forces run beside the
    /// gravity where a second core takes one side, so these stages can add
    /// up to more than [`ForceField::wall_secs`].
    pub timers: StageTimers,
    /// Wall time spent in evaluations, seconds.
    wall_secs: f64,
    /// Whether an evaluation may hand its gravity to a second core
    /// ([`crate::partner`], or a thread pool's idle worker);
    /// either way the same bits ([`ForceField::set_share_cores`]).
    share_cores: bool,
    /// Whether evaluations read the clock for [`ForceField::timers`] and
    /// [`ForceField::wall_secs`] (on by default; [`ForceField::set_time_stages`]).
    time_stages: bool,
    /// Whether [`ForceField::evaluate`] finds the neighbour pairs. Off only
    /// when nothing reads them (no pressure, no viscosity, no merging, a
    /// step not set from the nearest distances, nothing recorded): then
    /// `pairs` and `pair_forces` stay empty and every `nearest` is ∞
    /// ([`ForceField::set_neighbours`]).
    neighbours_on: bool,
    neighbour_scratch: neighbours::NeighbourScratch,
    gravity_scratch: gravity::GravityScratch,
    tree_scratch: tree::TreeScratch,
    /// Block steps' workspace: each body's neighbour choices (so a search
    /// of the active bodies still gives everyone's pairs) and full-length
    /// buffers the active rows are copied from.
    blocks: BlockScratch,
}

/// What [`ForceField::evaluate_active`] keeps between substeps.
#[derive(Debug, Clone, Default)]
struct BlockScratch {
    /// Whether block steps keep the choices (a full evaluation then finds
    /// the pairs through them, the same pairs).
    on: bool,
    choices: neighbours::Choices,
    pressure: Vec<DVec3>,
    viscosity: Vec<DVec3>,
}

impl ForceField {
    /// An empty field with the given constants.
    pub fn new(constants: ForceConstants) -> Self {
        let kernel = constants.kernel;
        Self {
            constants,
            state: FieldState::default(),
            timers: StageTimers::default(),
            wall_secs: 0.0,
            share_cores: true,
            time_stages: true,
            neighbours_on: true,
            neighbour_scratch: Default::default(),
            gravity_scratch: gravity::GravityScratch::new(kernel, gravity::PARALLEL_MIN_N),
            tree_scratch: tree::TreeScratch::default(),
            blocks: BlockScratch::default(),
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
    pub(crate) fn evaluate_forces(&mut self, bodies: &Bodies) {
        self.evaluate_with(bodies, false);
    }

    fn evaluate_with(&mut self, bodies: &Bodies, with_potential: bool) {
        let timing = self.time_stages;
        let start = timing.then(Instant::now);
        let n = bodies.len();
        let c = self.constants;
        for a in [
            &mut self.state.gravity,
            &mut self.state.pressure,
            &mut self.state.viscosity,
        ] {
            a.clear();
            a.resize(n, DVec3::ZERO);
        }
        let ForceField {
            state:
                FieldState {
                    pairs,
                    nearest,
                    pair_forces,
                    gravity,
                    pressure,
                    viscosity,
                    potential,
                },
            timers,
            wall_secs,
            share_cores,
            neighbours_on,
            neighbour_scratch,
            gravity_scratch,
            tree_scratch,
            blocks,
            ..
        } = self;
        let mut gas = PairOutputs {
            pairs,
            nearest,
            pair_forces,
            pressure,
            viscosity,
            scratch: neighbour_scratch,
            choices: blocks.on.then_some(&mut blocks.choices),
            only: None,
        };
        let gas_part = |gas: &mut PairOutputs| {
            if *neighbours_on {
                gas.evaluate(bodies, &c, timing)
            } else {
                gas.pairs.clear();
                gas.pair_forces.clear();
                gas.nearest.clear();
                gas.nearest.resize(n, f64::INFINITY);
                StageTimers::default()
            }
        };
        let mut gravity_part = || {
            let t = timing.then(Instant::now);
            let w = match (c.forces.gravity, c.tree_theta) {
                (false, _) => None,
                (true, None) if !with_potential => {
                    gravity::forces(bodies, c.softening, gravity_scratch, gravity);
                    None
                }
                (true, None) => Some(gravity::accelerations(
                    bodies,
                    c.softening,
                    gravity_scratch,
                    gravity,
                )),
                (true, Some(theta)) => Some(tree::accelerations(
                    bodies,
                    c.softening,
                    theta,
                    tree_scratch,
                    gravity,
                )),
            };
            (w, t.map_or(0.0, |t| t.elapsed().as_secs_f64()))
        };
        // The two parts read the same bodies and write disjoint buffers, so
        // running them side by side changes no bit. The gas part runs on this
        // thread and the gravity is offered to another: inside a thread pool
        // to an idle worker (a busy pool, a sweep with one run per core, leaves
        // it to this thread after the gas part, at the cost of a queue push),
        // outside one to the spinning partner (docs/speed-and-accuracy.md,
        // "Two cores for one run").
        let (gas_times, (w, gravity_secs)) = if !c.forces.gravity || !*share_cores {
            (gas_part(&mut gas), gravity_part())
        } else if rayon::current_thread_index().is_some() {
            rayon::join(|| gas_part(&mut gas), gravity_part)
        } else {
            partner::join(|| gas_part(&mut gas), gravity_part)
        };
        timers.add(&gas_times);
        timers.add_secs(Stage::Gravity, gravity_secs);
        if with_potential {
            *potential = w.unwrap_or(0.0);
        }
        if let Some(start) = start {
            *wall_secs += start.elapsed().as_secs_f64();
        }
    }

    /// Keeps each body's neighbour choices from now on, for
    /// [`ForceField::evaluate_active`] (the same pairs and forces).
    pub(crate) fn keep_choices(&mut self) {
        self.blocks.on = true;
        self.gravity_scratch.set_rows_in_parallel(false);
    }

    /// Finds every body's neighbour choices at these positions if the field
    /// has none that fit (a run resumed from a checkpoint, which stores the
    /// pairs but not the choices): the choices the evaluation that left this
    /// state made, so a resumed run continues as the run did.
    pub(crate) fn ensure_choices(&mut self, bodies: &Bodies) {
        let k = self.constants.neighbours;
        let finite = bodies.pos.iter().all(|p| p.is_finite());
        let tree = bodies.len() >= neighbours::tree_min_n(k) && finite;
        if !self.blocks.on
            || !(tree || (k == 1 && finite))
            || self.blocks.choices.fit(bodies.len(), k)
        {
            return;
        }
        let (mut pairs, mut nearest) = (Vec::new(), Vec::new());
        neighbours::tree_pairs_of(
            bodies,
            k,
            self.constants.pair_rule == PairRule::Union,
            None,
            &mut self.blocks.choices,
            &mut self.neighbour_scratch,
            &mut pairs,
            &mut nearest,
        );
    }

    /// Body `i` merged into `survivor` (its index before the removal) and
    /// was removed from the bodies: its rows go from every per-body buffer.
    /// The pairs, their forces and the potential are stale until the next
    /// evaluation.
    pub(crate) fn remove_body(&mut self, i: usize, survivor: usize) {
        let s = &mut self.state;
        for a in [&mut s.gravity, &mut s.pressure, &mut s.viscosity] {
            if i < a.len() {
                a.remove(i);
            }
        }
        if i < s.nearest.len() {
            s.nearest.remove(i);
        }
        let n = s.nearest.len();
        if self.blocks.choices.fit(n + 1, self.constants.neighbours) {
            self.blocks.choices.remove(i, survivor);
        }
    }

    /// Block steps' evaluation at a substep, for the `active` bodies
    /// (ascending; all of them: [`ForceField::evaluate`]). Every body is at
    /// its predicted position, with the velocity it drifts with.
    ///
    /// - Neighbours: the active bodies search afresh; the others keep the
    ///   choices of their last search, so the pairs are everyone's, and each
    ///   active body's nearest distance is new.
    /// - Pressure and viscosity of every pair; only the active bodies take
    ///   the new accelerations (an inactive body's are those its last kick
    ///   used, as its closing kick needs).
    /// - Gravity for the active bodies only.
    /// - The potential is not evaluated (it stays that of the last full
    ///   evaluation).
    pub(crate) fn evaluate_active(&mut self, bodies: &Bodies, active: &[u32]) {
        let n = bodies.len();
        if active.len() == n {
            self.evaluate(bodies);
            return;
        }
        let timing = self.time_stages;
        let start = timing.then(Instant::now);
        let c = self.constants;
        let ForceField {
            state:
                FieldState {
                    pairs,
                    nearest,
                    pair_forces,
                    gravity: g_state,
                    pressure: p_state,
                    viscosity: v_state,
                    ..
                },
            timers,
            wall_secs,
            share_cores,
            neighbour_scratch,
            gravity_scratch,
            tree_scratch,
            blocks,
            ..
        } = self;
        let BlockScratch {
            choices,
            pressure: p_all,
            viscosity: v_all,
            ..
        } = blocks;
        for a in [&mut *p_all, &mut *v_all] {
            a.clear();
            a.resize(n, DVec3::ZERO);
        }
        let mut gas_part = || {
            let times = PairOutputs {
                pairs,
                nearest,
                pair_forces,
                pressure: p_all,
                viscosity: v_all,
                scratch: neighbour_scratch,
                choices: Some(choices),
                only: Some(active),
            }
            .evaluate(bodies, &c, timing);
            for &i in active {
                p_state[i as usize] = p_all[i as usize];
                v_state[i as usize] = v_all[i as usize];
            }
            times
        };
        let mut gravity_part = || {
            let t = timing.then(Instant::now);
            match (c.forces.gravity, c.tree_theta) {
                (false, _) => {}
                (true, None) => {
                    gravity::accelerations_of(bodies, c.softening, active, gravity_scratch, g_state)
                }
                (true, Some(theta)) => tree::accelerations_of(
                    bodies,
                    c.softening,
                    theta,
                    active,
                    tree_scratch,
                    g_state,
                ),
            }
            t.map_or(0.0, |t| t.elapsed().as_secs_f64())
        };
        let (gas_times, gravity_secs) = if !c.forces.gravity || !*share_cores {
            (gas_part(), gravity_part())
        } else if rayon::current_thread_index().is_some() {
            rayon::join(gas_part, gravity_part)
        } else {
            partner::join(gas_part, gravity_part)
        };
        timers.add(&gas_times);
        timers.add_secs(Stage::Gravity, gravity_secs);
        if let Some(start) = start {
            *wall_secs += start.elapsed().as_secs_f64();
        }
    }

    /// Whether an evaluation may hand its gravity to a second core.
    pub(crate) fn shares_cores(&self) -> bool {
        self.share_cores
    }

    /// Lets evaluations hand their gravity to a second core, or not.
    pub fn set_share_cores(&mut self, on: bool) {
        self.share_cores = on;
    }

    /// Whether evaluations time their stages.
    pub(crate) fn times_stages(&self) -> bool {
        self.time_stages
    }

    /// Times the evaluations' stages, or not (the same bits either way).
    pub fn set_time_stages(&mut self, on: bool) {
        self.time_stages = on;
    }

    /// Wall time spent in evaluations so far, seconds (what a stage that
    /// triggers evaluations leaves out of its own time).
    pub fn wall_secs(&self) -> f64 {
        self.wall_secs
    }

    /// Turns the neighbour search on (finding this state's pairs at once,
    /// the accelerations left as they are) or off for the next evaluation.
    pub fn set_neighbours(&mut self, on: bool, bodies: &Bodies) {
        if on && !self.neighbours_on {
            self.neighbours_on = true;
            let (p, v) = (self.state.pressure.clone(), self.state.viscosity.clone());
            self.neighbours_and_pair_forces(bodies);
            (self.state.pressure, self.state.viscosity) = (p, v);
        }
        self.neighbours_on = on;
    }

    /// The neighbour search and the pressure and viscosity it gives, each
    /// timed under its own stage.
    fn neighbours_and_pair_forces(&mut self, bodies: &Bodies) {
        let start = Instant::now();
        let c = self.constants;
        let times = PairOutputs {
            pairs: &mut self.state.pairs,
            nearest: &mut self.state.nearest,
            pair_forces: &mut self.state.pair_forces,
            pressure: &mut self.state.pressure,
            viscosity: &mut self.state.viscosity,
            scratch: &mut self.neighbour_scratch,
            choices: self.blocks.on.then_some(&mut self.blocks.choices),
            only: None,
        }
        .evaluate(bodies, &c, true);
        self.timers.add(&times);
        self.wall_secs += start.elapsed().as_secs_f64();
    }

    /// Mean interacting partners per body (distinct partners: a pair that
    /// pushes twice counts once).
    pub fn mean_neighbours(&self) -> f64 {
        let s = &self.state;
        neighbours::mean_partners(neighbours::distinct_pairs(&s.pairs), s.nearest.len())
    }
}

/// What the neighbour search and the pair forces write, borrowed apart from
/// the gravity's buffers so the two can run side by side.
struct PairOutputs<'a> {
    pairs: &'a mut Vec<(u32, u32)>,
    nearest: &'a mut Vec<f64>,
    pair_forces: &'a mut Vec<PairForce>,
    pressure: &'a mut [DVec3],
    viscosity: &'a mut [DVec3],
    scratch: &'a mut neighbours::NeighbourScratch,
    /// Block steps' neighbour choices (`None`: global steps, which keep none).
    choices: Option<&'a mut neighbours::Choices>,
    /// The bodies to search afresh (`None`: all).
    only: Option<&'a [u32]>,
}

impl PairOutputs<'_> {
    /// The neighbour pairs, then pressure and viscosity; the time of each
    /// if `timing` (else zero).
    fn evaluate(&mut self, bodies: &Bodies, c: &ForceConstants, timing: bool) -> StageTimers {
        let mut timers = StageTimers::default();
        let t = timing.then(Instant::now);
        let unique = c.pair_rule == PairRule::Union;
        let finite = bodies.pos.iter().all(|p| p.is_finite());
        let tree = bodies.len() >= neighbours::tree_min_n(c.neighbours) && finite;
        match self.choices.as_deref_mut() {
            // The same pairs as the search below makes, through the choices
            // (below the tree's N every body is searched at every substep:
            // the vectorised brute force of all pairs is then faster than a
            // search of some bodies).
            Some(choices) if tree || (c.neighbours == 1 && finite) => neighbours::tree_pairs_of(
                bodies,
                c.neighbours,
                unique,
                self.only,
                choices,
                self.scratch,
                self.pairs,
                self.nearest,
            ),
            _ => {
                let search = if unique {
                    neighbours::find_pairs
                } else {
                    neighbours::find_own_pairs
                };
                search(bodies, c.neighbours, self.scratch, self.pairs, self.nearest);
            }
        }
        let t = t.map(|t| timers.lap(Stage::Neighbours, t));
        pressure::accelerations(
            bodies,
            self.pairs,
            c,
            self.pressure,
            self.viscosity,
            self.pair_forces,
        );
        if let Some(t) = t {
            timers.lap(Stage::PairForces, t);
        }
        timers
    }
}
