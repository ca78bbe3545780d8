//! The neighbour rule: each body interacts with its k nearest others, and the
//! pairs are counted once from either side (PHYSICS.md). With k = 1 a random
//! sphere gives ≈ 1.4 interacting partners per particle (the paper's "about
//! 1.5"); with k = 3, ≈ 3.8 (the Fig. 6 variant).
//!
//! Ties are broken by index, so the pair list is deterministic: each body's
//! neighbours are its k smallest (distance², index) pairs. Two searches give
//! exactly the same lists ([`find_pairs`] picks; `tests/neighbours.rs` holds
//! them equal on random, clumped and lattice sets, ties everywhere):
//! - a k-d tree (from [`tree_min_n`] bodies: at k = 1 3 500 with the AVX-512
//!   pass, 900 with AVX2, 500 scalar; 1 000 above k = 1): rebuilt every call by median
//!   splits (O(N log N)), searched per body near side first, the far side
//!   skipped when the gap to the split plane alone exceeds the k-th best
//!   distance. A candidate's distance² is the brute force's own
//!   (`distance_squared` of the same two positions), and the gap test is exact
//!   (a rounded sum of squares is never below one of its terms), so the k
//!   smallest (distance², index) are the brute force's;
//! - brute force, O(N²), the reference: below [`tree_min_n`], where it is
//!   faster (at k = 1 the vectorised pass of [`super::nearest`]), and for
//!   positions that are not all finite.

use super::box_tree::BoxTree;
use crate::physics::bodies::Bodies;

/// Working buffers of the neighbour search.
#[derive(Debug, Default, Clone)]
pub struct NeighbourScratch {
    candidates: Vec<(f64, u32)>,
    best: Vec<(f64, u32)>,
    order: Vec<u32>,
    /// Positions by coordinate, and each body's best (distance², index), for
    /// the vectorised k = 1 pass ([`super::nearest`]).
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    best_d2: Vec<f64>,
    best_j: Vec<u64>,
    /// Pairs per first index, for [`finish`]'s counting sort.
    counts: Vec<u32>,
    sorted: Vec<(u32, u32)>,
}

/// Finds the unique pairs (i < j, indices into `bodies`) sorted by (i, j), and
/// each body's nearest-neighbour distance: by the k-d tree from
/// [`tree_min_n`] bodies with finite positions, else by brute force.
pub fn find_pairs(
    bodies: &Bodies,
    k: usize,
    scratch: &mut NeighbourScratch,
    pairs: &mut Vec<(u32, u32)>,
    nearest: &mut Vec<f64>,
) {
    search_pairs(bodies, k, true, scratch, pairs, nearest);
}

/// [`find_pairs`] under the own-neighbour reading of the rule
/// ([`crate::physics::params::PairRule::OwnNeighbour`]): every body's own k
/// pairs, so a pair that is each end's choice appears twice (adjacent, as
/// the list is sorted) and pushes twice.
pub(crate) fn find_own_pairs(
    bodies: &Bodies,
    k: usize,
    scratch: &mut NeighbourScratch,
    pairs: &mut Vec<(u32, u32)>,
    nearest: &mut Vec<f64>,
) {
    search_pairs(bodies, k, false, scratch, pairs, nearest);
}

fn search_pairs(
    bodies: &Bodies,
    k: usize,
    unique: bool,
    scratch: &mut NeighbourScratch,
    pairs: &mut Vec<(u32, u32)>,
    nearest: &mut Vec<f64>,
) {
    if bodies.len() >= tree_min_n(k) && bodies.pos.iter().all(|p| p.is_finite()) {
        tree_search(bodies, k, unique, scratch, pairs, nearest);
    } else {
        brute_force_search(bodies, k, unique, scratch, pairs, nearest);
    }
}

/// Sorts the pairs, and keeps each once if `unique`.
fn finish(pairs: &mut Vec<(u32, u32)>, unique: bool) {
    pairs.sort_unstable();
    if unique {
        pairs.dedup();
    }
}

/// [`finish`] for pairs whose first index is below `n`: a counting sort on
/// the first index, then each (short) run sorted by the second, and the
/// repeats dropped if `unique`: the same list as `finish`'s `sort_unstable`
/// (+ `dedup`).
fn finish_counting(pairs: &mut Vec<(u32, u32)>, n: usize, unique: bool, s: &mut NeighbourScratch) {
    s.counts.clear();
    s.counts.resize(n + 1, 0);
    for &(a, _) in pairs.iter() {
        s.counts[a as usize + 1] += 1;
    }
    for i in 0..n {
        s.counts[i + 1] += s.counts[i];
    }
    s.sorted.clear();
    s.sorted.resize(pairs.len(), (0, 0));
    for &(a, b) in pairs.iter() {
        let at = &mut s.counts[a as usize];
        s.sorted[*at as usize] = (a, b);
        *at += 1;
    }
    // Each run of one first index is now in place; sort it by the second.
    let mut start = 0;
    while start < s.sorted.len() {
        let a = s.sorted[start].0;
        let mut end = start + 1;
        while end < s.sorted.len() && s.sorted[end].0 == a {
            end += 1;
        }
        s.sorted[start..end].sort_unstable();
        start = end;
    }
    std::mem::swap(pairs, &mut s.sorted);
    if unique {
        pairs.dedup();
    }
}

/// Distinct pairs in a sorted list (repeats counted once).
pub fn distinct_pairs(pairs: &[(u32, u32)]) -> usize {
    pairs.len() - pairs.windows(2).filter(|w| w[0] == w[1]).count()
}

/// Empties the outputs for `n` bodies; the k a search of them uses (at most
/// n − 1), or `None` when there is nothing to pair.
fn start(n: usize, k: usize, pairs: &mut Vec<(u32, u32)>, nearest: &mut Vec<f64>) -> Option<usize> {
    pairs.clear();
    nearest.clear();
    nearest.resize(n, f64::INFINITY);
    (n >= 2).then(|| k.min(n - 1))
}

/// (distance², index) order: the neighbour rule's, ties to the lower index.
fn closer(a: &(f64, u32), b: &(f64, u32)) -> std::cmp::Ordering {
    a.0.total_cmp(&b.0).then(a.1.cmp(&b.1))
}

/// Bodies from which [`find_pairs`] uses the tree at k = 1 with the AVX2
/// pass ([`super::nearest`], tiles of four by four): below, the pass is
/// faster. Each threshold here is the crossover `larson bench neighbours`
/// measures on the paper's initial cloud; the figures and the machine are in
/// docs/speed-and-accuracy.md, "The neighbour search".
pub const TREE_MIN_N: usize = 900;

/// [`TREE_MIN_N`] with the scalar pass (no AVX2).
pub(crate) const TREE_MIN_N_SCALAR: usize = 500;

/// [`TREE_MIN_N`] with the AVX-512 pass (symmetric, in tiles of eight by
/// eight). The paper's N ≤ 150 never reaches any of them.
pub(crate) const TREE_MIN_N_AVX512: usize = 3500;

/// [`TREE_MIN_N`] for k ≥ 2, whose brute force is the scalar pass (each
/// body's k smallest).
pub(crate) const TREE_MIN_N_K: usize = 1000;

/// The bodies from which the search at `k` neighbours uses the tree, on
/// this CPU.
pub fn tree_min_n(k: usize) -> usize {
    if k != 1 {
        TREE_MIN_N_K
    } else {
        match super::nearest::Path::best() {
            super::nearest::Path::Avx512 => TREE_MIN_N_AVX512,
            super::nearest::Path::Avx2 => TREE_MIN_N,
            super::nearest::Path::Scalar => TREE_MIN_N_SCALAR,
        }
    }
}

/// Leaves of the tree hold at most this many bodies.
pub(super) const LEAF: usize = 8;

/// The k-d tree search (module docs). Positions must be finite.
pub fn tree_pairs(
    bodies: &Bodies,
    k: usize,
    scratch: &mut NeighbourScratch,
    pairs: &mut Vec<(u32, u32)>,
    nearest: &mut Vec<f64>,
) {
    tree_search(bodies, k, true, scratch, pairs, nearest);
}

fn tree_search(
    bodies: &Bodies,
    k: usize,
    unique: bool,
    scratch: &mut NeighbourScratch,
    pairs: &mut Vec<(u32, u32)>,
    nearest: &mut Vec<f64>,
) {
    let n = bodies.len();
    let Some(k) = start(n, k, pairs, nearest) else {
        return;
    };
    let pos = &bodies.pos;
    let order = &mut scratch.order;
    order.clear();
    order.extend(0..n as u32);
    build(pos, order, 0);
    let best = &mut scratch.best;
    for i in 0..n as u32 {
        best.clear();
        search(pos, order, 0, i, k, best);
        nearest[i as usize] = best[0].0.sqrt();
        for &(_, j) in best.iter() {
            pairs.push(if i < j { (i, j) } else { (j, i) });
        }
    }
    finish(pairs, unique);
}

/// Each body's k nearest others, kept between searches, so that a search
/// for some bodies only (the active bodies of block steps) still gives the
/// pairs of the rest: `of[i·k..]` are body i's neighbours from the last
/// search that included it, nearest first, and `reach[i]` the distance² of
/// the k-th then.
#[derive(Debug, Default, Clone)]
pub(crate) struct Choices {
    /// k (at most n − 1).
    k: usize,
    of: Vec<u32>,
    reach: Vec<f64>,
    /// The full search's tree, its boxes refitted at each partial search.
    tree: BoxTree,
    /// The bodies to search afresh.
    refresh: Vec<u32>,
    flag: Vec<bool>,
    /// Positions by coordinate and one row of distances², for the scans.
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    d2: Vec<f64>,
}

impl Choices {
    /// Whether these are the choices of `n` bodies at `k` neighbours.
    pub(crate) fn fit(&self, n: usize, k: usize) -> bool {
        n >= 2 && self.k == k.min(n - 1) && self.of.len() == n * self.k && self.reach.len() == n
    }

    /// Forgets body `i` (merged away), keeping the indices of the rest in
    /// step with the bodies': a choice of body `i` becomes the survivor's
    /// (`survivor`, its index before the removal). Every body that chose
    /// the survivor or `i` is searched again at the next evaluation that
    /// has the survivor active (it chose an active body).
    pub(crate) fn remove(&mut self, i: usize, survivor: usize) {
        let k = self.k;
        self.of.drain(i * k..(i + 1) * k);
        self.reach.remove(i);
        self.tree.remove(i);
        let (i, s) = (i as u32, survivor as u32);
        for c in &mut self.of {
            if *c == i {
                *c = s;
            }
            if *c > i {
                *c -= 1;
            }
        }
    }
}

/// The k-d tree search for some bodies (`only`, ascending; `None`: every
/// body), whose positions must be finite. The
/// bodies searched afresh are those of `only`, every body that chose one of
/// them at its last search, and every body one of them is now within reach
/// of (closer than that body's k-th choice was): so the pairs that touch a
/// body of `only` are those of a full search whenever the other bodies have
/// not moved since their last search (`tests/physics/blocks.rs` holds the
/// two equal). The others keep their choices and nearest distances. Then
/// the pairs of everyone's choices, as [`find_pairs`] (`unique`) or
/// [`find_own_pairs`] makes them. With `only = None` (or choices that do not
/// fit) every body is searched: the same pairs and distances as the tree
/// search of [`find_pairs`], to the bit.
///
/// How: few bodies to search (at most [`ROWS_MAX_BODIES`]) are scanned
/// against every body. Otherwise the tree of the last full search is kept
/// and its boxes refitted to the drifted positions ([`BoxTree`]): it answers both whom an active body reaches and
/// each search, with no rebuild between full searches.
#[allow(clippy::too_many_arguments)]
pub(crate) fn tree_pairs_of(
    bodies: &Bodies,
    k: usize,
    unique: bool,
    only: Option<&[u32]>,
    choices: &mut Choices,
    scratch: &mut NeighbourScratch,
    pairs: &mut Vec<(u32, u32)>,
    nearest: &mut Vec<f64>,
) {
    let n = bodies.len();
    pairs.clear();
    if n < 2 {
        nearest.clear();
        nearest.resize(n, f64::INFINITY);
        return;
    }
    let k = k.min(n - 1);
    let partial = matches!(only, Some(o) if choices.fit(n, k) && o.len() < n);
    if !partial {
        choices.k = k;
        choices.of.clear();
        choices.of.resize(n * k, 0);
        choices.reach.clear();
        choices.reach.resize(n, f64::INFINITY);
        nearest.clear();
        nearest.resize(n, f64::INFINITY);
    }
    let pos = &bodies.pos;
    // Few bodies to search: each against every body, with no tree (the same
    // lists: the same (distance², index) order).
    let by_rows = matches!(only, Some(o) if partial && o.len() <= ROWS_MAX_BODIES);
    let Choices {
        of,
        reach,
        tree,
        refresh,
        flag,
        x,
        y,
        z,
        d2,
        ..
    } = choices;
    if !partial || (!by_rows && !tree.fits(n)) {
        let order = &mut scratch.order;
        order.clear();
        order.extend(0..n as u32);
        build(pos, order, 0);
        tree.set_shape(order);
    }
    let use_tree = !by_rows;
    if partial && use_tree {
        tree.refit(pos, reach);
    }
    x.clear();
    refresh.clear();
    match only {
        Some(only) if partial => {
            flag.clear();
            flag.resize(n, false);
            for &i in only {
                flag[i as usize] = true;
            }
            // Who chose an active body, and whom an active body now reaches.
            let mut add = |j: u32, flag: &mut Vec<bool>| {
                if !flag[j as usize] {
                    flag[j as usize] = true;
                    refresh.push(j);
                }
            };
            let chose_active: Vec<u32> = of
                .chunks_exact(k)
                .enumerate()
                .filter(|(_, row)| row.iter().any(|&c| flag[c as usize]))
                .map(|(j, _)| j as u32)
                .collect();
            for j in chose_active {
                add(j, flag);
            }
            if use_tree {
                let mut found = Vec::new();
                for &i in only {
                    found.clear();
                    tree.within_reach(pos, i, reach, &mut found);
                    for &j in &found {
                        add(j, flag);
                    }
                }
            } else {
                soa(pos, x, y, z);
                d2.resize(n, 0.0);
                for &i in only {
                    distances_from(pos[i as usize], x, y, z, d2);
                    for (j, (&d, &r)) in d2.iter().zip(reach.iter()).enumerate() {
                        if d <= r && j != i as usize {
                            add(j as u32, flag);
                        }
                    }
                }
            }
            refresh.extend_from_slice(only);
            refresh.sort_unstable();
        }
        _ => refresh.extend(0..n as u32),
    }
    let best = &mut scratch.best;
    if by_rows && k == 1 && x.len() != n {
        soa(pos, x, y, z);
        d2.resize(n, 0.0);
    }
    let order = &scratch.order;
    for &i in refresh.iter() {
        best.clear();
        if by_rows && k == 1 {
            best.push(nearest_by_scan(i as usize, pos[i as usize], x, y, z, d2));
        } else if by_rows {
            for j in 0..n as u32 {
                offer(pos, i, j, k, best);
            }
        } else if partial {
            tree.nearest(pos, i, k, best, offer);
        } else {
            search(pos, order, 0, i, k, best);
        }
        nearest[i as usize] = best[0].0.sqrt();
        reach[i as usize] = best[k - 1].0;
        for (c, &(_, j)) in of[i as usize * k..].iter_mut().zip(best.iter()) {
            *c = j;
        }
    }
    for (i, row) in of.chunks_exact(k).enumerate() {
        let i = i as u32;
        for &j in row {
            pairs.push(if i < j { (i, j) } else { (j, i) });
        }
    }
    finish_counting(pairs, n, unique, scratch);
}

/// Positions by coordinate.
fn soa(pos: &[glam::DVec3], x: &mut Vec<f64>, y: &mut Vec<f64>, z: &mut Vec<f64>) {
    x.clear();
    y.clear();
    z.clear();
    x.extend(pos.iter().map(|p| p.x));
    y.extend(pos.iter().map(|p| p.y));
    z.extend(pos.iter().map(|p| p.z));
}

/// The distance² from `xi` to every body, as `DVec3::distance_squared`
/// rounds it ((xi − xj)² + (yi − yj)², + (zi − zj)²), in a loop the compiler
/// vectorises.
fn distances_from(xi: glam::DVec3, x: &[f64], y: &[f64], z: &[f64], d2: &mut [f64]) {
    for (((d, &xj), &yj), &zj) in d2.iter_mut().zip(x).zip(y).zip(z) {
        let (dx, dy, dz) = (xi.x - xj, xi.y - yj, xi.z - zj);
        *d = dx * dx + dy * dy + dz * dz;
    }
}

/// Body i's nearest other body by a scan of every distance²: the smallest,
/// ties to the lower index (the (distance², index) order of `closer`).
fn nearest_by_scan(
    i: usize,
    xi: glam::DVec3,
    x: &[f64],
    y: &[f64],
    z: &[f64],
    d2: &mut [f64],
) -> (f64, u32) {
    distances_from(xi, x, y, z, d2);
    d2[i] = f64::INFINITY;
    // Eight running minima (a loop the compiler vectorises), then the first
    // index that holds the smallest.
    let mut lanes = [f64::INFINITY; 8];
    let chunks = d2.chunks_exact(8);
    let tail = chunks.remainder();
    for c in chunks {
        for (m, &d) in lanes.iter_mut().zip(c) {
            *m = if d < *m { d } else { *m };
        }
    }
    let min = lanes
        .iter()
        .chain(tail)
        .copied()
        .fold(f64::INFINITY, |a, b| if b < a { b } else { a });
    let j = d2.iter().position(|&d| d == min).unwrap_or(0);
    (min, j as u32)
}

/// The most bodies to search for which a partial search scans every body
/// instead of refitting the kept tree (a refit costs about one pass over
/// the bodies, a scan two a body searched). With the tree from every larger
/// count, `larson run --n 1500 --time-steps block` spent 3.4–4.4 s in the
/// neighbour stage against 6.1–6.2 s when up to 2^20 distances were
/// scanned (Zen 4, alternated under load).
const ROWS_MAX_BODIES: usize = 4;

fn coord(p: glam::DVec3, axis: usize) -> f64 {
    match axis {
        0 => p.x,
        1 => p.y,
        _ => p.z,
    }
}

/// Arranges `idx` as an implicit tree: the median (by the depth's axis, ties
/// by index) in the middle, no greater coordinate before it and no smaller
/// after it, and each half the same way one axis on.
fn build(pos: &[glam::DVec3], idx: &mut [u32], depth: usize) {
    if idx.len() <= LEAF {
        return;
    }
    let axis = depth % 3;
    let mid = idx.len() / 2;
    idx.select_nth_unstable_by(mid, |&a, &b| {
        coord(pos[a as usize], axis)
            .total_cmp(&coord(pos[b as usize], axis))
            .then(a.cmp(&b))
    });
    let (left, right) = idx.split_at_mut(mid);
    build(pos, left, depth + 1);
    build(pos, &mut right[1..], depth + 1);
}

/// Offers body j to body i's k best (sorted by [`closer`]).
fn offer(pos: &[glam::DVec3], i: u32, j: u32, k: usize, best: &mut Vec<(f64, u32)>) {
    if i == j {
        return;
    }
    let c = (pos[i as usize].distance_squared(pos[j as usize]), j);
    if best.len() == k {
        if !closer(&c, &best[k - 1]).is_lt() {
            return;
        }
        best.pop();
    }
    let at = best.partition_point(|b| closer(b, &c).is_lt());
    best.insert(at, c);
}

/// Body i's k best in the subtree `idx`: the near side of the split first,
/// the far side only if the gap to the split plane, squared, is not above the
/// k-th best distance² (a far body is at least that gap away on that axis,
/// and a rounded sum of squares is never below one of its terms: exact).
fn search(
    pos: &[glam::DVec3],
    idx: &[u32],
    depth: usize,
    i: u32,
    k: usize,
    best: &mut Vec<(f64, u32)>,
) {
    if idx.len() <= LEAF {
        for &j in idx {
            offer(pos, i, j, k, best);
        }
        return;
    }
    let axis = depth % 3;
    let mid = idx.len() / 2;
    let split = coord(pos[idx[mid] as usize], axis);
    let xi = coord(pos[i as usize], axis);
    offer(pos, i, idx[mid], k, best);
    let (left, right) = (&idx[..mid], &idx[mid + 1..]);
    let (near, far) = if xi < split {
        (left, right)
    } else {
        (right, left)
    };
    search(pos, near, depth + 1, i, k, best);
    let gap = split - xi;
    if best.len() < k || gap * gap <= best[k - 1].0 {
        search(pos, far, depth + 1, i, k, best);
    }
}

/// The brute-force search, O(N²): the reference, and the search for
/// positions that are not all finite.
pub fn brute_force_pairs(
    bodies: &Bodies,
    k: usize,
    scratch: &mut NeighbourScratch,
    pairs: &mut Vec<(u32, u32)>,
    nearest: &mut Vec<f64>,
) {
    brute_force_search(bodies, k, true, scratch, pairs, nearest);
}

#[allow(clippy::needless_range_loop)] // i indexes bodies and `nearest` alike
fn brute_force_search(
    bodies: &Bodies,
    k: usize,
    unique: bool,
    scratch: &mut NeighbourScratch,
    pairs: &mut Vec<(u32, u32)>,
    nearest: &mut Vec<f64>,
) {
    let n = bodies.len();
    let Some(k) = start(n, k, pairs, nearest) else {
        return;
    };
    if k == 1 {
        // The paper's rule: each body's nearest, ties to the lower index: one
        // symmetric pass over the pairs i < j updates both ends, vectorised
        // where the CPU allows, every path the same pairs ([`super::nearest`]).
        let s = &mut *scratch;
        for (v, axis) in [(&mut s.x, 0), (&mut s.y, 1), (&mut s.z, 2)] {
            v.clear();
            v.extend(bodies.pos.iter().map(|p| p[axis]));
        }
        s.best_d2.resize(n, f64::INFINITY);
        s.best_j.resize(n, u64::MAX);
        super::nearest::nearest(
            super::nearest::Path::best(),
            &s.x,
            &s.y,
            &s.z,
            &mut s.best_d2,
            &mut s.best_j,
        );
        for (i, (&d2, &j)) in s.best_d2.iter().zip(&s.best_j).enumerate() {
            nearest[i] = d2.sqrt();
            // No finite distance to any body (NaN or infinite positions):
            // no neighbour, rather than the sentinel index.
            if j == u64::MAX {
                continue;
            }
            let (i, j) = (i as u32, j as u32);
            pairs.push(if i < j { (i, j) } else { (j, i) });
        }
        finish_counting(pairs, n, unique, s);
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
        if k < cands.len() {
            cands.select_nth_unstable_by(k - 1, closer);
        }
        let chosen = &mut cands[..k];
        chosen.sort_unstable_by(closer);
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
    finish(pairs, unique);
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

    /// A cloud of `n` bodies from a seeded generator (clumped: a third of
    /// them in a small knot, so reaches differ by orders of magnitude).
    fn cloud(n: usize, seed: u64) -> Bodies {
        let mut state = seed;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut b = Bodies::default();
        for i in 0..n {
            let scale = if i % 3 == 0 { 0.01 } else { 1.0 };
            let p = glam::DVec3::new(next(), next(), next()) * scale;
            b.push(i as u32, 1.0 / n as f64, p, glam::DVec3::ZERO, 1);
        }
        b
    }

    fn touching(pairs: &[(u32, u32)], active: &[bool]) -> Vec<(u32, u32)> {
        pairs
            .iter()
            .copied()
            .filter(|&(i, j)| active[i as usize] || active[j as usize])
            .collect()
    }

    #[test]
    fn a_search_of_every_body_through_the_choices_is_the_tree_search_to_the_bit() {
        let b = cloud(3000, 7);
        for (k, unique) in [(1, true), (3, true), (2, false)] {
            let (mut want, mut want_near) = (Vec::new(), Vec::new());
            let mut s = NeighbourScratch::default();
            tree_search(&b, k, unique, &mut s, &mut want, &mut want_near);
            let (mut pairs, mut near) = (Vec::new(), Vec::new());
            let mut c = Choices::default();
            tree_pairs_of(&b, k, unique, None, &mut c, &mut s, &mut pairs, &mut near);
            assert_eq!(pairs, want, "k = {k}");
            assert_eq!(near, want_near, "k = {k}");
        }
    }

    /// The active bodies move (the rest stay where their last search saw
    /// them): every pair that touches an active body, and each active body's
    /// nearest distance, are the full search's at the new positions.
    #[test]
    fn a_search_of_the_active_bodies_gives_the_full_searchs_pairs_that_touch_them() {
        for (k, unique, fraction) in [
            (1, true, 20),
            (1, true, 3),
            (1, true, 1000),
            (3, true, 10),
            (3, true, 1000),
            (2, false, 10),
        ] {
            let mut b = cloud(3000, 11);
            let mut s = NeighbourScratch::default();
            let mut c = Choices::default();
            let (mut pairs, mut near) = (Vec::new(), Vec::new());
            tree_pairs_of(&b, k, unique, None, &mut c, &mut s, &mut pairs, &mut near);
            let n = b.len();
            let active: Vec<u32> = (0..n as u32).filter(|i| i % fraction == 1).collect();
            let mut is_active = vec![false; n];
            for &i in &active {
                is_active[i as usize] = true;
                // Each moves by about its own neighbour distance.
                let d = near[i as usize];
                b.pos[i as usize] += glam::DVec3::new(d, -0.7 * d, 0.4 * d);
            }
            tree_pairs_of(
                &b,
                k,
                unique,
                Some(&active),
                &mut c,
                &mut s,
                &mut pairs,
                &mut near,
            );
            let (mut full, mut full_near) = (Vec::new(), Vec::new());
            tree_search(&b, k, unique, &mut s, &mut full, &mut full_near);
            assert_eq!(
                touching(&pairs, &is_active),
                touching(&full, &is_active),
                "k = {k}, 1 in {fraction} active"
            );
            for &i in &active {
                assert_eq!(near[i as usize], full_near[i as usize]);
            }
            // Moving only the active bodies changed the pairs (the test
            // tests something).
            let (mut before, mut bn) = (Vec::new(), Vec::new());
            tree_search(&cloud(3000, 11), k, unique, &mut s, &mut before, &mut bn);
            assert_ne!(touching(&before, &is_active), touching(&full, &is_active));
        }
    }

    /// The refitted tree's path (bodies past the tree's N, too many active
    /// for the scan), over several substeps with bodies merged away between
    /// them: after each, the pairs that touch an active body and the active
    /// bodies' nearest distances are a full search's at the new positions.
    #[test]
    fn the_refitted_tree_gives_the_full_searchs_pairs_over_substeps_and_removals() {
        for (k, unique) in [(1, true), (3, true), (2, false)] {
            let mut b = cloud(6000, 5);
            let mut s = NeighbourScratch::default();
            let mut c = Choices::default();
            let (mut pairs, mut near) = (Vec::new(), Vec::new());
            tree_pairs_of(&b, k, unique, None, &mut c, &mut s, &mut pairs, &mut near);
            for round in 0..4u32 {
                // Two bodies merge away into the next body, which takes
                // their choices and is active (merging bodies are).
                let mut survivors = Vec::new();
                for gone in [17 + 3 * round as usize, 401 + round as usize] {
                    b.remove(gone);
                    c.remove(gone, gone + 1);
                    survivors.push(gone as u32);
                }
                let n = b.len();
                let active: Vec<u32> = (0..n as u32)
                    .filter(|i| i % 4 == round % 4 || survivors.contains(i))
                    .collect();
                assert!(active.len() > ROWS_MAX_BODIES);
                let mut is_active = vec![false; n];
                for &i in &active {
                    is_active[i as usize] = true;
                    let d = near[i as usize].min(0.01);
                    let turn = f64::from(round + 1);
                    b.pos[i as usize] += glam::DVec3::new(d, -0.7 * d * turn, 0.4 * d);
                }
                // Everyone else drifts a little too, as between substeps.
                for (i, p) in b.pos.iter_mut().enumerate() {
                    if !is_active[i] {
                        *p *= 1.0 + 1e-9;
                    }
                }
                tree_pairs_of(
                    &b,
                    k,
                    unique,
                    Some(&active),
                    &mut c,
                    &mut s,
                    &mut pairs,
                    &mut near,
                );
                assert!(c.tree.fits(n), "the tree holds the bodies left");
                let (mut full, mut full_near) = (Vec::new(), Vec::new());
                tree_search(&b, k, unique, &mut s, &mut full, &mut full_near);
                assert_eq!(
                    touching(&pairs, &is_active),
                    touching(&full, &is_active),
                    "k = {k}, round {round}"
                );
                for &i in &active {
                    assert_eq!(near[i as usize], full_near[i as usize]);
                }
            }
        }
    }

    #[test]
    fn the_counting_sort_gives_the_sorted_list_with_and_without_repeats() {
        let mut s = NeighbourScratch::default();
        let mut state = 12345u64;
        for n in [1usize, 2, 7, 150, 1000] {
            for unique in [true, false] {
                let mut pairs = Vec::new();
                for _ in 0..2 * n {
                    state = state
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    let a = ((state >> 33) % n as u64) as u32;
                    let b = ((state >> 13) % n as u64) as u32;
                    pairs.push((a.min(b), a.max(b)));
                }
                let mut want = pairs.clone();
                finish(&mut want, unique);
                finish_counting(&mut pairs, n, unique, &mut s);
                assert_eq!(pairs, want, "n = {n}, unique = {unique}");
            }
        }
    }
    use glam::DVec3;

    #[test]
    fn under_the_own_neighbour_rule_a_mutual_pair_appears_twice() {
        let mut b = Bodies::default();
        for (i, x) in [0.0, 1.0, 2.5, 4.5].iter().enumerate() {
            b.push(i as u32, 0.25, DVec3::new(*x, 0.0, 0.0), DVec3::ZERO, 1);
        }
        let mut s = NeighbourScratch::default();
        let (mut union, mut own, mut nearest) = (Vec::new(), Vec::new(), Vec::new());
        find_pairs(&b, 1, &mut s, &mut union, &mut nearest);
        find_own_pairs(&b, 1, &mut s, &mut own, &mut nearest);
        // 0↔1 mutual; 2→1; 3→2.
        assert_eq!(union, vec![(0, 1), (1, 2), (2, 3)]);
        assert_eq!(own, vec![(0, 1), (0, 1), (1, 2), (2, 3)]);
        // One pair per body: Σ r·F = 2 μ C² per body, N of them.
        assert_eq!(own.len(), b.len());
        assert_eq!(distinct_pairs(&own), union.len());
        // The tree gives the same repeats (k = 2, more bodies than its minimum).
        let mut big = Bodies::default();
        for i in 0..TREE_MIN_N_K as u32 + 7 {
            let t = i as f64;
            big.push(
                i,
                1.0,
                DVec3::new((t * 0.37).sin(), (t * 0.91).cos(), (t * 0.13).sin() * 0.5),
                DVec3::ZERO,
                1,
            );
        }
        let (mut tree, mut brute) = (Vec::new(), Vec::new());
        tree_search(&big, 2, false, &mut s, &mut tree, &mut nearest);
        brute_force_search(&big, 2, false, &mut s, &mut brute, &mut nearest);
        assert_eq!(tree, brute);
        assert_eq!(tree.len(), 2 * big.len());
    }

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
