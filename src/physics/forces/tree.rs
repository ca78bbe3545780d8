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
//!   from its geometric centre is taken whole when d > s/θ + δ, d the
//!   distance from that centre of mass (the Barnes–Hut s/d < θ with the
//!   offset of Salmon & Warren 1994, so a body inside or near a lopsided cell
//!   always opens it). Bodies of leaves that are opened are summed one by
//!   one.
//! - Group walks (Barnes 1990, J. Comput. Phys. 87, 161): the bodies of a
//!   cell of at most [`GROUP`] bodies walk the tree once, together, with d
//!   the distance from the cell's centre of mass to the group's bounding
//!   box, so every body of the group meets the criterion above for every
//!   cell it takes whole. The walk gives one interaction list (cells and
//!   bodies, structure of arrays) that each body of the group sums in a
//!   loop the compiler vectorises.
//! - The list sum is plain IEEE arithmetic (exact sqrt and division, no
//!   fused multiply-add) in eight partial sums combined in a fixed
//!   order, so the scalar, AVX2 and AVX-512 paths ([`TreePath`], chosen at
//!   run time) give the same bits, and so does any thread count.
//! - Softening as in the direct sum: m/(r² + ε²)^{3/2}, so θ → 0 is the
//!   direct sum (to rounding).
//! - The potential W = ½ Σ m_i φ_i with φ_i from the same lists.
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

/// Most bodies in a group: the bodies walked together, with one
/// interaction list. Larger groups open more cells (a smaller force error)
/// for a cheaper walk; chosen with `larson bench scaling` over 8 … 256
/// (docs/speed-and-accuracy.md, "Scaling", has the figures).
pub const GROUP: usize = 64;

/// Deepest cell (coincident bodies stop the split here).
pub const MAX_DEPTH: usize = 48;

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
    groups: Vec<u32>,
    phi: Vec<f64>,
    /// Whether each body is active ([`accelerations_of`]).
    active: Vec<bool>,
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

    /// The groups: the cells walked as one, each the first cell from the
    /// root down with at most [`GROUP`] bodies (or a leaf), in depth-first
    /// order.
    fn groups(&self, out: &mut Vec<u32>) {
        out.clear();
        if self.cells.is_empty() {
            return;
        }
        let mut stack = vec![0u32];
        while let Some(c) = stack.pop() {
            let cell = &self.cells[c as usize];
            if cell.count as usize <= GROUP || cell.n_children == 0 {
                out.push(c);
            } else {
                // Reversed, so the children come off the stack in order.
                for k in (0..cell.n_children as u32).rev() {
                    stack.push(cell.children + k);
                }
            }
        }
    }

    /// What group `g`'s bodies interact with, into `list` (padded, see
    /// [`List::pad`]): every cell far enough from the whole group as its
    /// mass at its centre of mass, and the bodies of every leaf that is not
    /// (the group's own bodies among them, each marked with its index).
    ///
    /// A cell is far when the group's bounding box lies beyond its opening
    /// distance s/θ + δ from its centre of mass. Every body of the group is
    /// then at least that far, so each body's own Barnes–Hut criterion
    /// holds: the group walk opens at least the cells a walk body by body
    /// opens. A cell holding a group's body is never far (the body is
    /// within √3 s/2 + δ of its centre of mass, less than s/θ + δ for any
    /// θ ≤ 1).
    fn interactions(&self, g: &Cell, stack: &mut Vec<u32>, list: &mut List) {
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for &i in &self.order[g.first as usize..(g.first + g.count) as usize] {
            lo = lo.min(self.pos[i as usize]);
            hi = hi.max(self.pos[i as usize]);
        }
        list.clear();
        stack.clear();
        stack.push(0);
        while let Some(c) = stack.pop() {
            let cell = &self.cells[c as usize];
            let p = cell.com;
            let gap = (lo - p).max(p - hi).max(DVec3::ZERO);
            if gap.length_squared() > cell.open2 {
                list.push(p, cell.mass, FAR | c);
            } else if cell.n_children == 0 {
                for &j in &self.order[cell.first as usize..(cell.first + cell.count) as usize] {
                    list.push(self.pos[j as usize], self.mass[j as usize], j);
                }
            } else {
                for k in (0..cell.n_children as u32).rev() {
                    stack.push(cell.children + k);
                }
            }
        }
        list.pad();
    }
}

impl TreeScratch {
    /// The built tree's group walks: each group holding a body for which
    /// `wanted` holds walks the tree once, and each such body sums the
    /// group's list (acceleration and potential φ), in parallel over the
    /// groups. A body's sum depends on its group's list alone, not on which
    /// other bodies are wanted or on the thread count.
    fn walk(
        &mut self,
        path: TreePath,
        softening: f64,
        wanted: impl Fn(u32) -> bool + Sync,
    ) -> Vec<Vec<(u32, DVec3, f64)>> {
        let mut groups = std::mem::take(&mut self.groups);
        self.groups(&mut groups);
        let eps2 = softening * softening;
        let tree = &*self;
        let members = |g: u32| {
            let cell = &tree.cells[g as usize];
            &tree.order[cell.first as usize..(cell.first + cell.count) as usize]
        };
        groups.retain(|&g| members(g).iter().any(|&i| wanted(i)));
        let per_group = groups
            .par_iter()
            .map_init(
                || (Vec::new(), List::default()),
                |(stack, list), &g| {
                    tree.interactions(&tree.cells[g as usize], stack, list);
                    members(g)
                        .iter()
                        .filter(|&&i| wanted(i))
                        .map(|&i| {
                            let (a, phi) = path.sum(tree.pos[i as usize], i, eps2, list);
                            (i, a, phi)
                        })
                        .collect()
                },
            )
            .collect();
        self.groups = groups;
        per_group
    }
}

/// Marks a cell's entry in a [`List`]: its id is `FAR | cell index`, a
/// body's its index (bodies are fewer than 2³¹).
const FAR: u32 = 1 << 31;

/// The id of a padding entry (see [`List::pad`]).
const PAD: u32 = u32::MAX;

/// Where padding entries sit: far enough that 1/r of them is tiny and
/// finite (so m/r and m/r³ are exactly 0 for m = 0, with no 0 · ∞), near
/// enough that r² does not overflow from any body of the cloud.
const PAD_AT: f64 = 1e150;

/// A group's interaction list, structure of arrays: positions, masses and
/// the id of each entry (a body's index, or [`FAR`] with a cell's).
#[derive(Debug, Default, Clone)]
struct List {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    m: Vec<f64>,
    id: Vec<u32>,
}

impl List {
    fn clear(&mut self) {
        for v in [&mut self.x, &mut self.y, &mut self.z, &mut self.m] {
            v.clear();
        }
        self.id.clear();
    }

    /// Pads the list to a whole number of [`LANES`] with massless entries
    /// ([`PAD`]) so far away that they add exactly +0 to every sum.
    fn pad(&mut self) {
        while !self.x.len().is_multiple_of(LANES) {
            self.push(DVec3::splat(PAD_AT), 0.0, PAD);
        }
    }

    fn push(&mut self, p: DVec3, m: f64, id: u32) {
        self.x.push(p.x);
        self.y.push(p.y);
        self.z.push(p.z);
        self.m.push(m);
        self.id.push(id);
    }
}

/// Lanes of the list sum: its partial sums are kept in this many
/// accumulators, so the loop vectorises (8 doubles: one AVX-512 register,
/// two AVX2 ones) and the result is the same on every path.
const LANES: usize = 8;

/// The acceleration and potential at body `i` (at `xi`) from `list`
/// (padded to whole chunks of [`LANES`]: [`List::pad`]).
///
/// IEEE arithmetic only (no fused multiply-add, sqrt and division exactly
/// rounded), each lane's terms in list order and the lanes combined in a
/// fixed order: the scalar, AVX2 and AVX-512 builds of this loop give the
/// same bits.
#[inline(always)]
fn sum_list(xi: DVec3, i: u32, eps2: f64, list: &List) -> (DVec3, f64) {
    debug_assert_eq!(list.x.len() % LANES, 0, "a padded list");
    let (mut ax, mut ay, mut az, mut ph) = ([0.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES]);
    let chunks = list
        .x
        .chunks_exact(LANES)
        .zip(list.y.chunks_exact(LANES))
        .zip(list.z.chunks_exact(LANES))
        .zip(list.m.chunks_exact(LANES))
        .zip(list.id.chunks_exact(LANES));
    for ((((x, y), z), m), id) in chunks {
        for k in 0..LANES {
            let (dx, dy, dz) = (x[k] - xi.x, y[k] - xi.y, z[k] - xi.z);
            let s2 = dx * dx + dy * dy + dz * dz + eps2;
            let inv = if id[k] == i { 0.0 } else { 1.0 / s2.sqrt() };
            let mi = m[k] * inv;
            let mi3 = mi * inv * inv;
            ax[k] += mi3 * dx;
            ay[k] += mi3 * dy;
            az[k] += mi3 * dz;
            ph[k] -= mi;
        }
    }
    let total = |v: [f64; LANES]| {
        let v4 = [v[0] + v[4], v[1] + v[5], v[2] + v[6], v[3] + v[7]];
        (v4[0] + v4[2]) + (v4[1] + v4[3])
    };
    (DVec3::new(total(ax), total(ay), total(az)), total(ph))
}

/// How the list sum runs: chosen once per evaluation from the CPU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TreePath {
    /// Plain x86-64 (SSE2) or any other target.
    Scalar,
    /// AVX2 (4 doubles a register).
    Avx2,
    /// AVX-512F (8 doubles a register).
    Avx512,
}

impl TreePath {
    /// The widest path this CPU runs.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx512f") {
                return TreePath::Avx512;
            }
            if std::is_x86_feature_detected!("avx2") {
                return TreePath::Avx2;
            }
        }
        TreePath::Scalar
    }

    /// Whether this CPU runs the path.
    pub fn available(self) -> bool {
        match self {
            TreePath::Scalar => true,
            #[cfg(target_arch = "x86_64")]
            TreePath::Avx2 => std::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            TreePath::Avx512 => std::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    fn sum(self, xi: DVec3, i: u32, eps2: f64, list: &List) -> (DVec3, f64) {
        match self {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `available` checked the CPU has AVX2.
            TreePath::Avx2 => unsafe { sum_avx2(xi, i, eps2, list) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `available` checked the CPU has AVX-512F.
            TreePath::Avx512 => unsafe { sum_avx512(xi, i, eps2, list) },
            _ => sum_list(xi, i, eps2, list),
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn sum_avx2(xi: DVec3, i: u32, eps2: f64, list: &List) -> (DVec3, f64) {
    sum_list(xi, i, eps2, list)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn sum_avx512(xi: DVec3, i: u32, eps2: f64, list: &List) -> (DVec3, f64) {
    sum_list(xi, i, eps2, list)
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
    accelerations_by(TreePath::detect(), bodies, softening, theta, scratch, acc)
}

/// [`accelerations`] by the given path (which this CPU must run: see
/// [`TreePath::available`]; an unavailable one runs the scalar loop).
pub(crate) fn accelerations_by(
    path: TreePath,
    bodies: &Bodies,
    softening: f64,
    theta: f64,
    scratch: &mut TreeScratch,
    acc: &mut [DVec3],
) -> f64 {
    let path = if path.available() {
        path
    } else {
        TreePath::Scalar
    };
    scratch.build(bodies, theta);
    let per_group = scratch.walk(path, softening, |_| true);
    let mut phi = std::mem::take(&mut scratch.phi);
    phi.clear();
    phi.resize(bodies.len(), 0.0);
    for (i, a, p) in per_group.into_iter().flatten() {
        acc[i as usize] = a;
        phi[i as usize] = p;
    }
    let w = phi.iter().zip(&bodies.mass).map(|(p, m)| 0.5 * m * p).sum();
    scratch.phi = phi;
    w
}

/// Gravitational accelerations of the bodies `active` alone (indices,
/// ascending and distinct), by the tree at opening angle `theta`, for a
/// block time step: `acc[i]` is overwritten for every i in `active`, and
/// every other entry is left as it was. No potential.
///
/// The tree is built from all the bodies, as for [`accelerations`]; only
/// the groups holding an active body walk it, and only their active bodies
/// sum the group's list. A body's sum depends on its group's list alone, so
/// each active body gets the bits [`accelerations`] gives it.
pub fn accelerations_of(
    bodies: &Bodies,
    softening: f64,
    theta: f64,
    active: &[u32],
    scratch: &mut TreeScratch,
    acc: &mut [DVec3],
) {
    accelerations_of_by(
        TreePath::detect(),
        bodies,
        softening,
        theta,
        active,
        scratch,
        acc,
    );
}

/// [`accelerations_of`] by the given path (as [`accelerations_by`]).
fn accelerations_of_by(
    path: TreePath,
    bodies: &Bodies,
    softening: f64,
    theta: f64,
    active: &[u32],
    scratch: &mut TreeScratch,
    acc: &mut [DVec3],
) {
    let n = bodies.len();
    if !super::check_active(active, n, acc.len()) {
        return;
    }
    let path = if path.available() {
        path
    } else {
        TreePath::Scalar
    };
    let mut is_active = std::mem::take(&mut scratch.active);
    is_active.clear();
    is_active.resize(n, false);
    for &i in active {
        is_active[i as usize] = true;
    }
    scratch.build(bodies, theta);
    let per_group = scratch.walk(path, softening, |i| is_active[i as usize]);
    for (i, a, _) in per_group.into_iter().flatten() {
        acc[i as usize] = a;
    }
    scratch.active = is_active;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A clumped cloud: a sphere with a dense core and coincident pairs.
    fn clumped(n: usize) -> Bodies {
        let mut b = crate::physics::initial::rotating_sphere(n, 0.3, 7, 0.0);
        for i in 0..n / 4 {
            b.pos[i] *= 0.01;
        }
        for i in (n / 4..n / 4 + 10).step_by(2) {
            b.pos[i + 1] = b.pos[i];
        }
        b
    }

    #[test]
    fn every_group_sees_every_mass_once_and_takes_whole_only_cells_each_body_may() {
        for (b, theta) in [
            (crate::physics::initial::plummer(3000, 2), 0.5),
            (clumped(2000), 0.7),
            (clumped(2000), 1.0),
        ] {
            let mut s = TreeScratch::default();
            s.build(&b, theta);
            let mut groups = Vec::new();
            s.groups(&mut groups);
            // The groups partition the bodies.
            let mut seen = vec![0u32; b.len()];
            let (mut stack, mut list) = (Vec::new(), List::default());
            let total: f64 = b.mass.iter().sum();
            for &g in &groups {
                let cell = s.cells[g as usize];
                let members = &s.order[cell.first as usize..(cell.first + cell.count) as usize];
                for &i in members {
                    seen[i as usize] += 1;
                }
                s.interactions(&cell, &mut stack, &mut list);
                let mass: f64 = list.m.iter().sum();
                assert!((mass - total).abs() < 1e-12 * total, "{mass} vs {total}");
                let mut bodies = 0;
                for (k, &id) in list.id.iter().enumerate() {
                    if id == PAD {
                        assert_eq!(list.m[k], 0.0);
                        continue;
                    }
                    if id & FAR == 0 {
                        bodies += 1;
                        continue;
                    }
                    let c = s.cells[(id & !FAR) as usize];
                    assert_eq!(list.m[k], c.mass);
                    for &i in members {
                        let d2 = (c.com - s.pos[i as usize]).length_squared();
                        assert!(d2 > c.open2, "group {g}: body {i} may not take cell {id}");
                    }
                }
                // Each of the group's own bodies is in its list.
                for &i in members {
                    assert_eq!(list.id.iter().filter(|&&id| id == i).count(), 1);
                }
                assert!(bodies >= members.len());
                assert_eq!(list.x.len() % LANES, 0);
                assert!(list.id.iter().filter(|&&id| id == PAD).count() < LANES);
            }
            assert!(seen.iter().all(|&k| k == 1));
        }
    }

    #[test]
    fn every_path_gives_the_same_bits() {
        let b = clumped(3000);
        let mut scalar = vec![DVec3::ZERO; b.len()];
        let ws = accelerations_by(
            TreePath::Scalar,
            &b,
            1e-3,
            0.5,
            &mut TreeScratch::default(),
            &mut scalar,
        );
        assert!(ws.is_finite() && scalar.iter().all(|a| a.is_finite()));
        for path in [TreePath::Avx2, TreePath::Avx512] {
            if !path.available() {
                continue;
            }
            let mut a = vec![DVec3::ZERO; b.len()];
            let w = accelerations_by(path, &b, 1e-3, 0.5, &mut TreeScratch::default(), &mut a);
            assert_eq!(w.to_bits(), ws.to_bits(), "{path:?}");
            for (x, y) in a.iter().zip(&scalar) {
                assert_eq!(
                    x.to_array().map(f64::to_bits),
                    y.to_array().map(f64::to_bits),
                    "{path:?}"
                );
            }
        }
    }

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

    /// `k` of `n` bodies spread over the indices, ascending.
    fn spread(n: usize, k: usize) -> Vec<u32> {
        (0..k).map(|t| (t * n / k) as u32).collect()
    }

    fn bits(a: DVec3) -> [u64; 3] {
        a.to_array().map(f64::to_bits)
    }

    #[test]
    fn active_bodies_get_the_full_trees_bits_and_the_rest_are_left() {
        let b = clumped(3000);
        let n = b.len();
        let sets = [
            vec![0],
            vec![n as u32 - 1],
            spread(n, n / 10),
            spread(n, n * 6 / 10),
            spread(n, n),
        ];
        for path in [TreePath::Scalar, TreePath::Avx2, TreePath::Avx512] {
            if !path.available() {
                continue;
            }
            let mut scratch = TreeScratch::default();
            let mut full = vec![DVec3::ZERO; n];
            accelerations_by(path, &b, 1e-3, 0.5, &mut scratch, &mut full);
            for active in &sets {
                let mut acc = vec![DVec3::NAN; n];
                accelerations_of_by(path, &b, 1e-3, 0.5, active, &mut scratch, &mut acc);
                for (i, a) in acc.iter().enumerate() {
                    if active.binary_search(&(i as u32)).is_ok() {
                        assert_eq!(bits(*a), bits(full[i]), "{path:?}: body {i}");
                    } else {
                        assert!(a.is_nan(), "{path:?}: inactive body {i} written: {a}");
                    }
                }
            }
        }
    }

    #[test]
    fn an_empty_active_set_changes_nothing() {
        let b = clumped(500);
        let mut acc = vec![DVec3::NAN; b.len()];
        accelerations_of(&b, 1e-3, 0.5, &[], &mut TreeScratch::default(), &mut acc);
        assert!(acc
            .iter()
            .all(|a| a.x.is_nan() && a.y.is_nan() && a.z.is_nan()));
    }

    #[test]
    fn active_bodies_get_the_same_bits_on_one_and_two_threads() {
        let b = clumped(4000);
        let active = spread(b.len(), 700);
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            pool.install(|| {
                let mut acc = vec![DVec3::ZERO; b.len()];
                accelerations_of(
                    &b,
                    1e-3,
                    0.5,
                    &active,
                    &mut TreeScratch::default(),
                    &mut acc,
                );
                acc
            })
        };
        let (one, two) = (run(1), run(2));
        for &i in &active {
            assert_eq!(bits(one[i as usize]), bits(two[i as usize]), "body {i}");
        }
    }
}
