//! Capture: two bodies closer than the capture radius r_c (default R0/200)
//! merge (paper, section 3). The new body has the summed mass, sits at the
//! pair's centre of mass with the centre-of-mass velocity, and keeps the
//! pair's internal angular momentum μ (x_i − x_j) × (v_i − v_j) plus both
//! spins as its spin, so mass, momentum and angular momentum are conserved
//! exactly. Kinetic energy ½ μ |v_i − v_j|² and the pair's potential are
//! removed; the simulation books the removed energy in its offset.
//!
//! The closest captured pair merges first, and the search repeats, since a
//! merged body may land within r_c of a third. The search is every pair below
//! [`GRID_MIN_N`] bodies and a grid of cells of side ≈ r_c from there (O(N)
//! a search, the same pair: the same distances and the same order of ties).

use glam::DVec3;

use crate::physics::bodies::Bodies;
use crate::physics::events::{Event, Formed, Merger};

/// Merges every pair closer than `capture_radius`; returns the events.
pub fn merge_captured(
    bodies: &mut Bodies,
    capture_radius: f64,
    min_particles: u32,
    step: u64,
    time_tff: f64,
) -> Vec<Event> {
    let mut events = Vec::new();
    if capture_radius <= 0.0 {
        return events;
    }
    let rc2 = capture_radius * capture_radius;
    loop {
        let closest = if bodies.len() >= GRID_MIN_N {
            closest_by_grid(&bodies.pos, capture_radius)
        } else {
            closest_brute_force(&bodies.pos, rc2)
        };
        let Some((r2, i, j)) = closest else {
            return events;
        };
        merge_pair(
            bodies,
            (r2, i, j),
            min_particles,
            step,
            time_tff,
            &mut events,
        );
    }
}

/// Merges bodies `i` < `j`, `r2` apart (squared), and pushes the events;
/// returns the survivor's index before the removal and the absorbed body's
/// index (removed).
pub(crate) fn merge_pair(
    bodies: &mut Bodies,
    (r2, i, j): (f64, usize, usize),
    min_particles: u32,
    step: u64,
    time_tff: f64,
    events: &mut Vec<Event>,
) -> (usize, usize) {
    // The survivor is the more massive body; on a tie, the lower id (i < j).
    let (s, a) = if bodies.mass[j] > bodies.mass[i] {
        (j, i)
    } else {
        (i, j)
    };
    let was_object = bodies.particles[s] >= min_particles;
    let (ms, ma) = (bodies.mass[s], bodies.mass[a]);
    let m = ms + ma;
    let mu = ms * ma / m;
    let x = (ms * bodies.pos[s] + ma * bodies.pos[a]) / m;
    let v = (ms * bodies.vel[s] + ma * bodies.vel[a]) / m;
    let internal = mu * (bodies.pos[s] - bodies.pos[a]).cross(bodies.vel[s] - bodies.vel[a]);
    let absorbed_spin = bodies.spin[a];
    bodies.spin[s] += absorbed_spin + internal;
    bodies.mass[s] = m;
    bodies.pos[s] = x;
    bodies.vel[s] = v;
    bodies.particles[s] += bodies.particles[a];
    let merger = Merger {
        step,
        time_tff,
        survivor: bodies.id[s],
        absorbed: bodies.id[a],
        survivor_mass: ms,
        absorbed_mass: ma,
        particles: bodies.particles[s],
        position: x.to_array(),
        separation: r2.sqrt(),
    };
    let formed = (!was_object && bodies.particles[s] >= min_particles).then(|| Formed {
        step,
        time_tff,
        id: bodies.id[s],
        particles: bodies.particles[s],
        mass: m,
    });
    bodies.remove(a);
    events.push(Event::Merge(merger));
    if let Some(f) = formed {
        events.push(Event::Formed(f));
    }
    (s, a)
}

/// The energy a merger of bodies `i` and `j` removes, from the pair alone:
/// the kinetic energy of their relative motion, ½ μ |v_i − v_j|², and the
/// change of the potential energy, −(W_after − W_before), summed over the
/// terms the merger changes (the pair's own, and each pair's and the new
/// body's with every other body, softened as the field is). O(N); the same
/// as the difference of two full evaluations, to rounding.
pub(crate) fn merger_energy(bodies: &Bodies, i: usize, j: usize, softening: f64) -> f64 {
    let eps2 = softening * softening;
    let (mi, mj) = (bodies.mass[i], bodies.mass[j]);
    let m = mi + mj;
    let x = (mi * bodies.pos[i] + mj * bodies.pos[j]) / m;
    let inv = |a: DVec3, b: DVec3| 1.0 / (a.distance_squared(b) + eps2).sqrt();
    let mut w_before = -mi * mj * inv(bodies.pos[i], bodies.pos[j]);
    let mut w_after = 0.0;
    for k in (0..bodies.len()).filter(|&k| k != i && k != j) {
        let (pk, mk) = (bodies.pos[k], bodies.mass[k]);
        w_before -= mk * (mi * inv(bodies.pos[i], pk) + mj * inv(bodies.pos[j], pk));
        w_after -= mk * m * inv(x, pk);
    }
    let mu = mi * mj / m;
    0.5 * mu * (bodies.vel[i] - bodies.vel[j]).length_squared() + (w_before - w_after)
}

/// Bodies from which the closest captured pair is found on a grid.
pub const GRID_MIN_N: usize = 1000;

/// The closest pair closer than √rc2, ties to the first (i, j) in order:
/// every pair, O(N²).
pub fn closest_brute_force(pos: &[DVec3], rc2: f64) -> Option<(f64, usize, usize)> {
    let mut closest: Option<(f64, usize, usize)> = None;
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            let r2 = pos[i].distance_squared(pos[j]);
            if r2 < rc2 && closest.is_none_or(|c| r2 < c.0) {
                closest = Some((r2, i, j));
            }
        }
    }
    closest
}

/// [`closest_brute_force`]'s pair, found on a grid of cells a little wider
/// than the capture radius (so two bodies closer than it are in the same or
/// adjacent cells whatever the rounding of x / cell): O(N) a search. The
/// same distance² of the same two positions and the same order of ties, so
/// the same pair (`tests/capture.rs` holds the two equal).
pub fn closest_by_grid(pos: &[DVec3], capture_radius: f64) -> Option<(f64, usize, usize)> {
    let rc2 = capture_radius * capture_radius;
    let cell = capture_radius * 1.001;
    let key = |p: DVec3| {
        let c = (p / cell).floor();
        (c.x as i64, c.y as i64, c.z as i64)
    };
    if pos.iter().any(|p| !p.is_finite()) {
        return closest_brute_force(pos, rc2);
    }
    let mut cells: std::collections::HashMap<(i64, i64, i64), Vec<u32>> =
        std::collections::HashMap::with_capacity(pos.len());
    for (i, p) in pos.iter().enumerate() {
        cells.entry(key(*p)).or_default().push(i as u32);
    }
    let mut closest: Option<(f64, usize, usize)> = None;
    for (i, p) in pos.iter().enumerate() {
        let (cx, cy, cz) = key(*p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(list) = cells.get(&(cx + dx, cy + dy, cz + dz)) else {
                        continue;
                    };
                    for &j in list {
                        let j = j as usize;
                        if j <= i {
                            continue;
                        }
                        let r2 = pos[i].distance_squared(pos[j]);
                        if r2 < rc2 && closest.is_none_or(|c| (r2, i, j) < c) {
                            closest = Some((r2, i, j));
                        }
                    }
                }
            }
        }
    }
    closest
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn survivor_is_the_heavier_body_and_formation_is_reported_once() {
        let mut b = Bodies::default();
        b.push(0, 0.1, DVec3::ZERO, DVec3::ZERO, 1);
        b.push(1, 0.2, DVec3::new(0.001, 0.0, 0.0), DVec3::ZERO, 2);
        b.push(2, 0.1, DVec3::new(0.5, 0.0, 0.0), DVec3::ZERO, 1);
        let ev = merge_captured(&mut b, 0.005, 3, 7, 1.0);
        assert_eq!(b.len(), 2);
        assert_eq!(b.id, vec![1, 2]);
        assert_eq!(b.particles[0], 3);
        assert_eq!(ev.len(), 2);
        assert!(matches!(&ev[0], Event::Merge(m) if m.survivor == 1 && m.absorbed == 0));
        assert!(matches!(&ev[1], Event::Formed(f) if f.id == 1 && f.particles == 3));
    }
}
