//! Barnes–Hut gravity (Barnes & Hut 1986, Nature 324, 446): an octree of
//! cells, each with its mass and centre of mass; a body sees a cell as one
//! point mass when the cell is small enough seen from it, and opens it
//! otherwise. O(N log N) against direct summation's O(N²), at a force error
//! set by the opening angle θ.
//!
//! - The tree: the bounding cube of the bodies, split into octants until a
//!   cell holds at most [`LEAF`] bodies (or is [`MAX_DEPTH`] deep: coincident
//!   bodies). Cells are built by partitioning an index array in place, so
//!   the build is O(N log N) with no per-body allocation.
//! - The opening criterion: a cell of side s whose centre of mass lies δ
//!   from its geometric centre is taken whole by a body at distance d from
//!   that centre of mass when d > s/θ + δ (the Barnes–Hut s/d < θ with the
//!   offset of Salmon & Warren 1994, so a body inside or near a lopsided cell
//!   always opens it). Leaves are summed body by body.
//! - Softening as in the direct sum: m/(r² + ε²)^{3/2}, so θ → 0 is the
//!   direct sum (to rounding).
//! - The potential W = ½ Σ m_i φ_i with φ_i from the same walk.
//! - Bodies are walked in parallel (rayon), each from its own stack: a
//!   body's force does not depend on the thread count, bit for bit.
//!
//! Known failure: the forces are not pairwise antisymmetric (a cell's pull
//! on a body is not the body's pull on the cell's members), so momentum is
//! conserved only to the force error, not to rounding as with direct
//! summation; `tests/tree.rs` measures both.

use glam::DVec3;
use rayon::prelude::*;

use crate::physics::bodies::Bodies;

/// Most bodies in a leaf cell.
pub const LEAF: usize = 8;

/// Deepest cell (coincident bodies stop the split here).
pub const MAX_DEPTH: usize = 48;

/// The default opening angle.
pub const DEFAULT_THETA: f64 = 0.5;

#[derive(Debug, Clone, Copy)]
struct Cell {
    /// Geometric centre and half side.
    centre: DVec3,
    half: f64,
    /// Mass and centre of mass.
    mass: f64,
    com: DVec3,
    /// The squared opening distance (s/θ + δ)².
    open2: f64,
    /// Bodies `order[first..first + count]`.
    first: u32,
    count: u32,
    /// Index of the first of the children (consecutive), 0 for a leaf.
    children: u32,
    /// How many children.
    n_children: u8,
}

/// The tree's buffers, kept between evaluations.
#[derive(Debug, Default, Clone)]
pub struct TreeScratch {
    cells: Vec<Cell>,
    order: Vec<u32>,
    pos: Vec<DVec3>,
    mass: Vec<f64>,
}

impl TreeScratch {
    /// Builds the tree of `bodies` for opening angle `theta`.
    fn build(&mut self, bodies: &Bodies, theta: f64) {
        let n = bodies.len();
        self.cells.clear();
        self.order.clear();
        self.order.extend(0..n as u32);
        self.pos.clear();
        self.pos.extend_from_slice(&bodies.pos);
        self.mass.clear();
        self.mass.extend_from_slice(&bodies.mass);
        if n == 0 {
            return;
        }
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for p in &self.pos {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        let centre = 0.5 * (lo + hi);
        let half = (0.5 * (hi - lo).max_element()).max(f64::MIN_POSITIVE) * (1.0 + 1e-12);
        self.cells.push(Cell {
            centre,
            half,
            mass: 0.0,
            com: DVec3::ZERO,
            open2: 0.0,
            first: 0,
            count: n as u32,
            children: 0,
            n_children: 0,
        });
        self.split(0, 0, theta);
    }

    /// Splits cell `c` (recursively) and fills its mass, centre of mass and
    /// opening distance.
    fn split(&mut self, c: usize, depth: usize, theta: f64) {
        let cell = self.cells[c];
        let (first, count) = (cell.first as usize, cell.count as usize);
        if count > LEAF && depth < MAX_DEPTH {
            // Partition order[first..first+count] by octant (x, then y, then z).
            let slice = first..first + count;
            let mut bounds = [first; 9];
            let key = |p: DVec3| {
                (usize::from(p.x >= cell.centre.x))
                    | (usize::from(p.y >= cell.centre.y) << 1)
                    | (usize::from(p.z >= cell.centre.z) << 2)
            };
            let mut counts = [0usize; 8];
            for &i in &self.order[slice.clone()] {
                counts[key(self.pos[i as usize])] += 1;
            }
            for o in 0..8 {
                bounds[o + 1] = bounds[o] + counts[o];
            }
            let mut sorted = vec![0u32; count];
            let mut next = bounds;
            for &i in &self.order[slice.clone()] {
                let o = key(self.pos[i as usize]);
                sorted[next[o] - first] = i;
                next[o] += 1;
            }
            self.order[slice].copy_from_slice(&sorted);
            let children = self.cells.len();
            let mut made = 0u8;
            for o in 0..8 {
                if bounds[o + 1] > bounds[o] {
                    let offset = DVec3::new(
                        if o & 1 == 1 { 0.5 } else { -0.5 },
                        if o & 2 == 2 { 0.5 } else { -0.5 },
                        if o & 4 == 4 { 0.5 } else { -0.5 },
                    ) * cell.half;
                    self.cells.push(Cell {
                        centre: cell.centre + offset,
                        half: 0.5 * cell.half,
                        mass: 0.0,
                        com: DVec3::ZERO,
                        open2: 0.0,
                        first: bounds[o] as u32,
                        count: (bounds[o + 1] - bounds[o]) as u32,
                        children: 0,
                        n_children: 0,
                    });
                    made += 1;
                }
            }
            self.cells[c].children = children as u32;
            self.cells[c].n_children = made;
            for k in 0..made as usize {
                self.split(children + k, depth + 1, theta);
            }
        }
        // Mass and centre of mass, from the bodies (exact, any depth).
        let (mut m, mut mx) = (0.0, DVec3::ZERO);
        for &i in &self.order[first..first + count] {
            m += self.mass[i as usize];
            mx += self.mass[i as usize] * self.pos[i as usize];
        }
        let com = if m > 0.0 { mx / m } else { cell.centre };
        let delta = com.distance(cell.centre);
        let open = 2.0 * cell.half / theta + delta;
        let cell = &mut self.cells[c];
        cell.mass = m;
        cell.com = com;
        cell.open2 = open * open;
    }

    /// The acceleration and potential at body `i`.
    fn walk(&self, i: usize, eps2: f64, stack: &mut Vec<u32>) -> (DVec3, f64) {
        let xi = self.pos[i];
        let (mut a, mut phi) = (DVec3::ZERO, 0.0);
        stack.clear();
        stack.push(0);
        while let Some(c) = stack.pop() {
            let cell = &self.cells[c as usize];
            let d = cell.com - xi;
            let r2 = d.length_squared();
            if cell.n_children == 0 {
                for &j in &self.order[cell.first as usize..(cell.first + cell.count) as usize] {
                    if j as usize == i {
                        continue;
                    }
                    let d = self.pos[j as usize] - xi;
                    let s2 = d.length_squared() + eps2;
                    let inv = 1.0 / s2.sqrt();
                    let m = self.mass[j as usize];
                    a += m * inv * inv * inv * d;
                    phi -= m * inv;
                }
            } else if r2 > cell.open2 {
                let inv = 1.0 / (r2 + eps2).sqrt();
                a += cell.mass * inv * inv * inv * d;
                phi -= cell.mass * inv;
            } else {
                for k in 0..cell.n_children as u32 {
                    stack.push(cell.children + k);
                }
            }
        }
        (a, phi)
    }
}

/// Gravitational accelerations into `acc` by the tree at opening angle
/// `theta`; returns the potential energy W.
pub fn accelerations(
    bodies: &Bodies,
    softening: f64,
    theta: f64,
    scratch: &mut TreeScratch,
    acc: &mut [DVec3],
) -> f64 {
    scratch.build(bodies, theta);
    let eps2 = softening * softening;
    let tree = &*scratch;
    let per_body: Vec<(DVec3, f64)> = (0..bodies.len())
        .into_par_iter()
        .map_init(Vec::new, |stack, i| tree.walk(i, eps2, stack))
        .collect();
    let mut w = 0.0;
    for (i, (a, phi)) in per_body.into_iter().enumerate() {
        acc[i] = a;
        w += 0.5 * bodies.mass[i] * phi;
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_zero_angle_opens_every_cell_and_gives_the_direct_sum() {
        let b = crate::physics::initial::rotating_sphere(300, 0.3, 3, 0.0);
        let mut acc = vec![DVec3::ZERO; b.len()];
        let w = accelerations(&b, 0.01, 1e-9, &mut TreeScratch::default(), &mut acc);
        let mut direct = vec![DVec3::ZERO; b.len()];
        let mut scratch = crate::physics::forces::gravity::GravityScratch::new(
            crate::physics::forces::gravity::Kernel::Scalar,
            usize::MAX,
        );
        let wd =
            crate::physics::forces::gravity::accelerations(&b, 0.01, &mut scratch, &mut direct);
        for (t, d) in acc.iter().zip(&direct) {
            assert!((*t - *d).length() < 1e-12 * d.length(), "{t} vs {d}");
        }
        assert!(((w - wd) / wd).abs() < 1e-12, "{w} vs {wd}");
    }
}
