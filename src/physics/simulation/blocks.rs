//! Block time steps (`--time-steps block`): each body steps by
//! anchor / 2^k, its level k the coarsest within its own step
//! ([`timestep::per_body`]), as direct N-body codes (Aarseth's block steps;
//! Makino 1991) and SPH codes (Phantom's `ibin`, GADGET's time bins) do.
//! docs/time-steps.md states the scheme's choices and what they cost.
//!
//! One step of the simulation is one **cycle**: from a moment when every
//! body has ended its step to the next (the anchor, dt_max or less, halved
//! for each level the coarsest body is below it). So a step still ends with
//! every body at one time, the field evaluated there, and the energy, the
//! events, `inspect`, `--from` and the checkpoints mean what they mean with
//! the global step. Inside a cycle, in integer ticks (2^[`MAX_LEVEL`] a
//! cycle of level 0):
//!
//! 1. at the cycle's start, every body's level from its own step, then the
//!    limiter over the neighbour pairs ([`timestep::anchored_levels`]);
//!    every body's opening half-kick;
//! 2. each substep: every body drifts to the next time a step ends; the
//!    bodies whose step ends there (the active ones) get their forces
//!    ([`ForceField::evaluate_active`](crate::physics::field::ForceField::evaluate_active))
//!    and their closing half-kick; active pairs inside the capture radius
//!    merge; each active body takes a new level (finer at will, coarser
//!    only where the new step fits the coarser level's grid), the limiter
//!    wakes the inactive bodies it must, and the active bodies take their
//!    opening half-kick;
//! 3. at the cycle's end every body is active: the field is a full
//!    evaluation, and capture runs as with the global step.
//!
//! With every body on one level a cycle is the global step's
//! kick-drift-kick, to the bit (`tests/physics/blocks.rs`).

use crate::error::{Error, Result};
use crate::physics::capture;
use crate::physics::integrator::{drift, kick_each, StepWork};
use crate::physics::params::TimeSteps;
use crate::physics::timers::Stage;
use crate::physics::timestep::{self, Limiter};
use crate::physics::units;

use super::Simulation;

/// The finest level below the anchor: a cycle of level 0 is 2^40 ticks.
pub const MAX_LEVEL: u32 = 40;

const TICKS: u64 = 1 << MAX_LEVEL;

/// The limiter (Saitoh & Makino 2009): the two ends of a neighbour pair are
/// at most this many levels apart (a factor 4 in step).
pub const LEVEL_GAP: u32 = 2;

/// The ticks of a step at `level`.
fn ticks(level: u32) -> u64 {
    TICKS >> level
}

/// Each body's level and the ticks its current step starts and ends at.
#[derive(Debug, Default)]
struct Levels {
    level: Vec<u32>,
    start: Vec<u64>,
    end: Vec<u64>,
}

impl Levels {
    fn remove(&mut self, i: usize) {
        self.level.remove(i);
        self.start.remove(i);
        self.end.remove(i);
    }
}

/// What block steps did over a run (zero with the global step).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BlockCounts {
    /// Substeps: the times inside the cycles at which some body's step ended.
    pub substeps: u64,
    /// Body updates: a body's forces evaluated and its closing kick given,
    /// summed over the substeps (the global step makes N a step).
    pub body_updates: u64,
    /// Inactive bodies the limiter woke (their step cut short).
    pub woken: u64,
}

impl Simulation {
    /// One cycle of block steps, never past `t_limit` (code units); returns
    /// its length and the criterion that set the finest body's step.
    pub(super) fn block_cycle(&mut self, t_limit: f64) -> Result<(f64, Limiter)> {
        let limited = self.state.params.time_steps == TimeSteps::Block;
        let anchor = self
            .state
            .params
            .step_control
            .dt_max
            .min(t_limit - self.state.time)
            .max(0.0);
        let tick = anchor / TICKS as f64;
        self.field.ensure_choices(&self.state.bodies);
        let (levels, limiter) = self.timed(Stage::Timestep, |s| s.cycle_levels(anchor, limited))?;
        self.state.step += 1;
        let n = levels.len();
        let mut lv = Levels {
            start: vec![0; n],
            end: levels.iter().map(|&k| ticks(k)).collect(),
            level: levels,
        };
        let cycle = lv.end.iter().copied().max().unwrap_or(TICKS);
        let t0 = self.state.time;
        let half = |lv: &Levels, i: usize| (lv.end[i] - lv.start[i]) as f64 * tick * 0.5;
        let work = self.timed(Stage::KickDrift, |s| {
            kick_each(
                &mut s.state.bodies,
                &s.field,
                (0..n).map(|i| (i, half(&lv, i))),
            )
        });
        self.state.work += work;
        let mut now = 0;
        let mut active: Vec<u32> = Vec::new();
        loop {
            let next = lv.end.iter().copied().min().unwrap_or(cycle);
            self.timed(Stage::KickDrift, |s| {
                drift(&mut s.state.bodies, (next - now) as f64 * tick)
            });
            now = next;
            self.state.time = t0 + now as f64 * tick;
            active.clear();
            active.extend((0..lv.end.len() as u32).filter(|&i| lv.end[i as usize] == now));
            self.field.evaluate_active(&self.state.bodies, &active);
            let work = self.timed(Stage::KickDrift, |s| {
                let kicks = active.iter().map(|&i| (i as usize, half(&lv, i as usize)));
                kick_each(&mut s.state.bodies, &s.field, kicks)
            });
            self.state.work += work;
            self.ws.blocks.substeps += 1;
            self.ws.blocks.body_updates += active.len() as u64;
            if now == cycle {
                break;
            }
            self.timed(Stage::Merge, |s| s.capture_active(&mut active, &mut lv));
            let work = self.timed(Stage::Timestep, |s| {
                s.next_levels(&mut lv, &active, now, tick, anchor, limited)
            })?;
            self.state.work += work;
        }
        self.timed(Stage::Merge, Self::capture);
        Ok((cycle as f64 * tick, limiter))
    }

    /// The levels at a cycle's start (every body at one time): each body's
    /// own, then the limiter; refused, as the global step is, when a body's
    /// own step is below the floor.
    fn cycle_levels(&self, anchor: f64, limited: bool) -> Result<(Vec<u32>, Limiter)> {
        let sc = &self.state.params.step_control;
        let (h_min, why) = timestep::adaptive(&self.state.bodies, &self.field, sc);
        self.check_floor(h_min, anchor)?;
        let h = timestep::per_body(&self.state.bodies, &self.field, sc);
        let gap = if limited { LEVEL_GAP } else { MAX_LEVEL };
        let levels = timestep::anchored_levels(&h, anchor, &self.field.state.pairs, gap, MAX_LEVEL);
        Ok((levels, why))
    }

    fn check_floor(&self, h: f64, anchor: f64) -> Result<()> {
        let floor = self
            .state
            .params
            .step_control
            .dt_min
            .max(anchor / TICKS as f64);
        if h < floor {
            return Err(Error::StepCollapsed {
                step: self.state.step,
                time_tff: self.time_tff(),
                dt: h,
                floor,
                hint: self.collapse_hint(),
            });
        }
        Ok(())
    }

    /// The active bodies' next levels at tick `now` inside the cycle, the
    /// limiter's waking, and the active bodies' opening half-kicks; returns
    /// the work of the kicks.
    fn next_levels(
        &mut self,
        lv: &mut Levels,
        active: &[u32],
        now: u64,
        tick: f64,
        anchor: f64,
        limited: bool,
    ) -> Result<StepWork> {
        let sc = self.state.params.step_control;
        let mut is_active = vec![false; lv.level.len()];
        for &i in active {
            is_active[i as usize] = true;
        }
        let h = timestep::per_body_of(&self.state.bodies, &self.field, &sc, Some(&is_active));
        // A step that starts at `now` fits the grids of the levels whose
        // step divides `now`: the finest of them is `align`, and the step
        // then ends inside the cycle.
        let align = MAX_LEVEL - now.trailing_zeros();
        for &i in active {
            let i = i as usize;
            self.check_floor(h[i], anchor)?;
            lv.level[i] = timestep::level_for(h[i], anchor, MAX_LEVEL).max(align);
        }
        let mut work = StepWork::default();
        if limited {
            work += self.limit(lv, &is_active, now, tick, anchor);
        }
        for &i in active {
            let i = i as usize;
            lv.start[i] = now;
            lv.end[i] = now + ticks(lv.level[i]);
        }
        let half = |i: usize| (lv.end[i] - lv.start[i]) as f64 * tick * 0.5;
        work += kick_each(
            &mut self.state.bodies,
            &self.field,
            active.iter().map(|&i| (i as usize, half(i as usize))),
        );
        Ok(work)
    }

    /// The limiter at tick `now`: for every neighbour pair, the coarser end
    /// is at most [`LEVEL_GAP`] levels above the finer, and an inactive end
    /// of a pair with an active one also takes the step the pair's own
    /// criteria allow (approach, sound, viscous overshoot: the viscous guard
    /// across levels). An active body's new level is raised; an inactive
    /// body is woken: its step ends at the first time after `now` on the
    /// finer level's grid, and its opening kick is cut to half of the
    /// shortened step (a kick back by the difference). Repeated until no
    /// pair is farther apart (a waking can pass along a chain). Returns the
    /// work of the kicks back.
    fn limit(
        &mut self,
        lv: &mut Levels,
        is_active: &[bool],
        now: u64,
        tick: f64,
        anchor: f64,
    ) -> StepWork {
        let sc = self.state.params.step_control;
        let mut work = StepWork::default();
        loop {
            let mut changed = false;
            for p in &self.field.state.pair_forces {
                let (i, j) = (p.i as usize, p.j as usize);
                let across = is_active[i] != is_active[j];
                let pair_level = if across {
                    let limit = timestep::pair_limit(&self.state.bodies, &self.field, &sc, p);
                    timestep::level_for(limit, anchor, MAX_LEVEL)
                } else {
                    0
                };
                for (e, o) in [(i, j), (j, i)] {
                    let mut need = lv.level[o].saturating_sub(LEVEL_GAP);
                    if across && is_active[o] {
                        need = need.max(pair_level);
                    }
                    if lv.level[e] >= need {
                        continue;
                    }
                    changed = true;
                    lv.level[e] = need;
                    if is_active[e] {
                        continue;
                    }
                    let step = ticks(need);
                    let end = (now / step + 1) * step;
                    if end < lv.end[e] {
                        let back = (end as f64 - lv.end[e] as f64) * tick * 0.5;
                        work += kick_each(&mut self.state.bodies, &self.field, [(e, back)]);
                        lv.end[e] = end;
                        self.ws.blocks.woken += 1;
                    }
                }
            }
            if !changed {
                return work;
            }
        }
    }

    /// Merges the active pairs inside the capture radius (both ends have
    /// just had their closing kick, so they are at one time), booking each
    /// merger's energy from the pair alone ([`capture::merger_energy`]),
    /// and evaluates the active bodies' forces again after any.
    fn capture_active(&mut self, active: &mut Vec<u32>, lv: &mut Levels) {
        let rc = self.state.params.capture_radius;
        let near = |i: &u32| self.field.state.nearest[*i as usize] < rc * (1.0 + 1e-12);
        if rc <= 0.0 || !active.iter().any(near) {
            return;
        }
        let mut merged = false;
        loop {
            let pos: Vec<_> = active
                .iter()
                .map(|&i| self.state.bodies.pos[i as usize])
                .collect();
            let closest = if pos.len() >= capture::GRID_MIN_N {
                capture::closest_by_grid(&pos, rc)
            } else {
                capture::closest_brute_force(&pos, rc * rc)
            };
            let Some((r2, a, b)) = closest else {
                break;
            };
            let (i, j) = (active[a] as usize, active[b] as usize);
            let removed =
                capture::merger_energy(&self.state.bodies, i, j, self.state.params.softening);
            let (survivor, gone) = capture::merge_pair(
                &mut self.state.bodies,
                (r2, i, j),
                self.state.params.object_min_particles(),
                self.state.step,
                units::code_to_tff(self.state.time),
                &mut self.ws.events,
            );
            self.state.energy_offset += removed;
            self.field.remove_body(gone, survivor);
            lv.remove(gone);
            active.retain(|&x| x as usize != gone);
            for x in active.iter_mut().filter(|x| **x as usize > gone) {
                *x -= 1;
            }
            merged = true;
        }
        if merged {
            self.field.evaluate_active(&self.state.bodies, active);
        }
    }
}
