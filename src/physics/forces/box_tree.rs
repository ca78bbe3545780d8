//! The k-d tree that block steps' partial neighbour searches reuse between
//! substeps. Its shape (the order of the bodies and the median splits) is
//! that of the full search's tree at the last full evaluation; at each
//! partial search only its boxes are refitted to where the bodies now are,
//! in O(N), instead of the tree being rebuilt (O(N log N)). The answers do
//! not depend on the shape, only the cost does, and the bodies drift for at
//! most one cycle between builds. Two queries:
//!
//! - a body's k nearest: a subtree is skipped when the distance² from the
//!   query to its box is above the k-th best so far. For a body inside a
//!   box, each per-axis gap to the box is at most its coordinate
//!   difference, and rounding is monotonic, so the box distance² (summed in
//!   `distance_squared`'s order) is never above the body's own rounded
//!   distance²: no body at or below the bound is skipped.
//! - the bodies a point is within reach of (distance² at most theirs): a
//!   subtree is skipped when the point is outside the box of its bodies'
//!   reach balls, widened to cover rounding (`reach_box`). Bounding the
//!   balls, not the positions widened by the largest reach, matters: the
//!   sparse outer bodies reach far, and with the largest reach a query from
//!   the dense centre opened 2.5 times the nodes (measured at N = 15 000
//!   after the collapse).

use glam::DVec3;

// Leaves hold the full search's leaf size, so the shape is the full tree's.
use super::neighbours::LEAF;

/// A body merged away since the tree was built.
const GONE: u32 = u32::MAX;

#[derive(Debug, Clone, Copy)]
struct Node {
    /// The node's range of `order`: a leaf holds all of it; an internal node
    /// holds `order[mid]` and its children the two sides.
    lo: u32,
    hi: u32,
    /// Children (0: a leaf; the root is never a child).
    left: u32,
    right: u32,
    min: DVec3,
    max: DVec3,
    /// The box of the balls the bodies inside reach (each body's position
    /// ± √reach, widened to cover rounding): a body outside it is within
    /// no inside body's reach.
    rlo: DVec3,
    rhi: DVec3,
}

/// See the module docs.
#[derive(Debug, Default, Clone)]
pub(crate) struct BoxTree {
    order: Vec<u32>,
    nodes: Vec<Node>,
    /// Bodies in the tree (those not merged away).
    bodies: usize,
}

impl BoxTree {
    /// Takes the shape of a tree arranged by the full search's `build`
    /// (median in the middle of each range, halves on either side).
    pub(crate) fn set_shape(&mut self, order: &[u32]) {
        self.order.clear();
        self.order.extend_from_slice(order);
        self.nodes.clear();
        self.bodies = order.len();
        if !order.is_empty() {
            self.make(0, order.len());
        }
    }

    fn make(&mut self, lo: usize, hi: usize) -> u32 {
        let at = self.nodes.len() as u32;
        self.nodes.push(Node {
            lo: lo as u32,
            hi: hi as u32,
            left: 0,
            right: 0,
            min: DVec3::INFINITY,
            max: DVec3::NEG_INFINITY,
            rlo: DVec3::INFINITY,
            rhi: DVec3::NEG_INFINITY,
        });
        if hi - lo > LEAF {
            let mid = lo + (hi - lo) / 2;
            let left = self.make(lo, mid);
            let right = self.make(mid + 1, hi);
            let node = &mut self.nodes[at as usize];
            node.left = left;
            node.right = right;
        }
        at
    }

    /// Whether the tree holds `n` bodies (its shape is usable for them).
    pub(crate) fn fits(&self, n: usize) -> bool {
        !self.nodes.is_empty() && self.bodies == n
    }

    /// Body `i` was removed from the bodies: it leaves the tree, and the
    /// indices above it move down by one.
    pub(crate) fn remove(&mut self, i: usize) {
        if self.nodes.is_empty() {
            return;
        }
        let i = i as u32;
        for b in &mut self.order {
            if *b == i {
                *b = GONE;
                self.bodies -= 1;
            } else if *b != GONE && *b > i {
                *b -= 1;
            }
        }
    }

    /// Fits every box to `pos` and every node's reach to `reach`.
    pub(crate) fn refit(&mut self, pos: &[DVec3], reach: &[f64]) {
        // Children come after their parent: the reverse visits them first.
        for at in (0..self.nodes.len()).rev() {
            let node = self.nodes[at];
            let (mut min, mut max) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
            let (mut rlo, mut rhi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
            let mut take = |b: u32| {
                if b != GONE {
                    let p = pos[b as usize];
                    min = min.min(p);
                    max = max.max(p);
                    let (lo, hi) = reach_box(p, reach[b as usize]);
                    rlo = rlo.min(lo);
                    rhi = rhi.max(hi);
                }
            };
            if node.left == 0 {
                self.order[node.lo as usize..node.hi as usize]
                    .iter()
                    .for_each(|&b| take(b));
            } else {
                take(self.order[(node.lo + (node.hi - node.lo) / 2) as usize]);
                for c in [node.left, node.right] {
                    let c = &self.nodes[c as usize];
                    min = min.min(c.min);
                    max = max.max(c.max);
                    rlo = rlo.min(c.rlo);
                    rhi = rhi.max(c.rhi);
                }
            }
            let node = &mut self.nodes[at];
            node.min = min;
            node.max = max;
            node.rlo = rlo;
            node.rhi = rhi;
        }
    }

    /// Body i's k best (distance², index), sorted, offered through `offer`
    /// (which keeps them); the boxes must fit the positions.
    pub(crate) fn nearest(
        &self,
        pos: &[DVec3],
        i: u32,
        k: usize,
        best: &mut Vec<(f64, u32)>,
        offer: impl Fn(&[DVec3], u32, u32, usize, &mut Vec<(f64, u32)>) + Copy,
    ) {
        if !self.nodes.is_empty() {
            self.nearest_in(0, pos, i, k, best, offer);
        }
    }

    fn nearest_in(
        &self,
        at: u32,
        pos: &[DVec3],
        i: u32,
        k: usize,
        best: &mut Vec<(f64, u32)>,
        offer: impl Fn(&[DVec3], u32, u32, usize, &mut Vec<(f64, u32)>) + Copy,
    ) {
        let node = &self.nodes[at as usize];
        let range = &self.order[node.lo as usize..node.hi as usize];
        if node.left == 0 {
            for &j in range {
                if j != GONE {
                    offer(pos, i, j, k, best);
                }
            }
            return;
        }
        let m = range[range.len() / 2];
        if m != GONE {
            offer(pos, i, m, k, best);
        }
        let p = pos[i as usize];
        let (l, r) = (node.left, node.right);
        let (dl, dr) = (
            box_d2(p, &self.nodes[l as usize]),
            box_d2(p, &self.nodes[r as usize]),
        );
        let near_first = if dl <= dr {
            [(l, dl), (r, dr)]
        } else {
            [(r, dr), (l, dl)]
        };
        for (c, d) in near_first {
            if best.len() < k || d <= best[k - 1].0 {
                self.nearest_in(c, pos, i, k, best, offer);
            }
        }
    }

    /// The bodies j ≠ i that body i is within reach of (distance² at most
    /// `reach[j]`); the boxes and reaches must be refitted.
    pub(crate) fn within_reach(&self, pos: &[DVec3], i: u32, reach: &[f64], found: &mut Vec<u32>) {
        if !self.nodes.is_empty() {
            self.within_reach_in(0, pos, i, reach, found);
        }
    }

    fn within_reach_in(&self, at: u32, pos: &[DVec3], i: u32, reach: &[f64], found: &mut Vec<u32>) {
        let node = &self.nodes[at as usize];
        let p = pos[i as usize];
        if !(p.cmpge(node.rlo).all() && p.cmple(node.rhi).all()) {
            return;
        }
        let range = &self.order[node.lo as usize..node.hi as usize];
        let mut take = |j: u32| {
            if j != GONE && j != i && p.distance_squared(pos[j as usize]) <= reach[j as usize] {
                found.push(j);
            }
        };
        if node.left == 0 {
            range.iter().for_each(|&j| take(j));
            return;
        }
        take(range[range.len() / 2]);
        self.within_reach_in(node.left, pos, i, reach, found);
        self.within_reach_in(node.right, pos, i, reach, found);
    }
}

/// The box around `p` that holds every point within distance² `reach` of
/// it, as `distance_squared` rounds: a point whose rounded distance² is at
/// most `reach` has each rounded coordinate difference at most √reach
/// (1 + 2⁻⁵²), so the box is √reach wider by a relative 10⁻¹², and its edges
/// are moved out by 10⁻¹⁵ of their size for their own rounding.
fn reach_box(p: DVec3, reach: f64) -> (DVec3, DVec3) {
    let s = reach.sqrt() * (1.0 + 1e-12);
    let margin = (p.abs() + s) * 1e-15;
    (p - s - margin, p + s + margin)
}

/// The distance² from `p` to the node's box (0 inside), summed as
/// `distance_squared` sums: never above the distance² of a body inside.
fn box_d2(p: DVec3, node: &Node) -> f64 {
    let gap = |x: f64, lo: f64, hi: f64| {
        if x < lo {
            lo - x
        } else if x > hi {
            x - hi
        } else {
            0.0
        }
    };
    let (gx, gy, gz) = (
        gap(p.x, node.min.x, node.max.x),
        gap(p.y, node.min.y, node.max.y),
        gap(p.z, node.min.z, node.max.z),
    );
    gx * gx + gy * gy + gz * gz
}
