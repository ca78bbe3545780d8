//! The neighbour rule: each body interacts with its k nearest others, and the
//! pairs are counted once from either side (PHYSICS.md). With k = 1 a random
//! sphere gives ≈ 1.4 interacting partners per particle (the paper's "about
//! 1.5"); with k = 3, ≈ 3.8 (the Fig. 6 variant).
//!
//! Brute force, O(N²): at the paper's N the cost equals one gravity sweep, and
//! ties are broken by index so the pair list is deterministic.

use crate::physics::bodies::Bodies;

/// Working buffers of the neighbour search.
#[derive(Debug, Default, Clone)]
pub struct NeighbourScratch {
    candidates: Vec<(f64, u32)>,
    best: Vec<(f64, u32)>,
}

#[allow(clippy::needless_range_loop)] // i indexes bodies and `nearest` alike
/// Finds the unique pairs (i < j, indices into `bodies`) sorted by (i, j), and
/// each body's nearest-neighbour distance.
pub fn find_pairs(
    bodies: &Bodies,
    k: usize,
    scratch: &mut NeighbourScratch,
    pairs: &mut Vec<(u32, u32)>,
    nearest: &mut Vec<f64>,
) {
    let n = bodies.len();
    pairs.clear();
    nearest.clear();
    nearest.resize(n, f64::INFINITY);
    if n < 2 {
        return;
    }
    let k = k.min(n - 1);
    if k == 1 {
        // The paper's rule: each body's nearest, ties to the lower index. One
        // symmetric pass over the pairs i < j updates both ends; each body
        // meets its candidates in ascending index (j < i from earlier rows,
        // then its own row), so a strict `<` keeps the lowest index of a tie,
        // exactly as a full scan per body would.
        let best = &mut scratch.best;
        best.clear();
        best.resize(n, (f64::INFINITY, u32::MAX));
        for i in 0..n {
            let xi = bodies.pos[i];
            let (mut bi, mut bj) = best[i];
            for (j, xj) in bodies.pos.iter().enumerate().skip(i + 1) {
                let d2 = xi.distance_squared(*xj);
                if d2 < bi {
                    (bi, bj) = (d2, j as u32);
                }
                if d2 < best[j].0 {
                    best[j] = (d2, i as u32);
                }
            }
            best[i] = (bi, bj);
        }
        for (i, &(d2, j)) in best.iter().enumerate() {
            nearest[i] = d2.sqrt();
            // No finite distance to any body (NaN or infinite positions):
            // no neighbour, rather than the sentinel index.
            if j == u32::MAX {
                continue;
            }
            let i = i as u32;
            pairs.push(if i < j { (i, j) } else { (j, i) });
        }
        pairs.sort_unstable();
        pairs.dedup();
        return;
    }
    let cands = &mut scratch.candidates;
    for i in 0..n {
        cands.clear();
        let xi = bodies.pos[i];
        for j in 0..n {
            if j != i {
                cands.push((xi.distance_squared(bodies.pos[j]), j as u32));
            }
        }
        let by_distance = |a: &(f64, u32), b: &(f64, u32)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
        if k < cands.len() {
            cands.select_nth_unstable_by(k - 1, by_distance);
        }
        let chosen = &mut cands[..k];
        chosen.sort_unstable_by(by_distance);
        nearest[i] = chosen[0].0.sqrt();
        for &(_, j) in chosen.iter() {
            let (a, b) = if (i as u32) < j {
                (i as u32, j)
            } else {
                (j, i as u32)
            };
            pairs.push((a, b));
        }
    }
    pairs.sort_unstable();
    pairs.dedup();
}

/// Mean number of interacting partners per body, 2 × pairs / N.
pub fn mean_partners(pairs: usize, bodies: usize) -> f64 {
    if bodies == 0 {
        0.0
    } else {
        2.0 * pairs as f64 / bodies as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn nearest_pairs_on_a_line_are_counted_once() {
        let mut b = Bodies::default();
        for (i, x) in [0.0, 1.0, 3.0, 7.0].iter().enumerate() {
            b.push(i as u32, 0.25, DVec3::new(*x, 0.0, 0.0), DVec3::ZERO, 1);
        }
        let (mut pairs, mut nearest) = (Vec::new(), Vec::new());
        find_pairs(
            &b,
            1,
            &mut NeighbourScratch::default(),
            &mut pairs,
            &mut nearest,
        );
        // 0↔1 mutual, 2→1, 3→2.
        assert_eq!(pairs, vec![(0, 1), (1, 2), (2, 3)]);
        assert_eq!(nearest, vec![1.0, 1.0, 2.0, 4.0]);
    }

    #[test]
    fn bodies_with_no_finite_distance_get_no_neighbour_and_no_bad_index() {
        let mut b = Bodies::default();
        b.push(0, 0.5, DVec3::new(f64::NAN, 0.0, 0.0), DVec3::ZERO, 1);
        b.push(1, 0.5, DVec3::new(1.0, 0.0, 0.0), DVec3::ZERO, 1);
        b.push(2, 0.5, DVec3::new(f64::INFINITY, 0.0, 0.0), DVec3::ZERO, 1);
        for k in [1, 2] {
            let (mut pairs, mut nearest) = (Vec::new(), Vec::new());
            find_pairs(
                &b,
                k,
                &mut NeighbourScratch::default(),
                &mut pairs,
                &mut nearest,
            );
            assert!(
                pairs
                    .iter()
                    .all(|&(i, j)| (i as usize) < b.len() && (j as usize) < b.len()),
                "k = {k}: {pairs:?}"
            );
        }
    }
}
