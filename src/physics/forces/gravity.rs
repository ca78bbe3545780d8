//! Direct-summation Newtonian gravity between all pairs, with optional Plummer
//! softening ε (the paper's section 2: "the gravitational force between all
//! pairs of particles is computed directly"):
//!
//!   a_i = −Σ_{j≠i} G m_j (x_i − x_j) / (|x_i − x_j|² + ε²)^{3/2},
//!   W   = −Σ_{i<j} G m_i m_j / (|x_i − x_j|² + ε²)^{1/2}.
//!
//! The hot loop of the whole code. Its structure:
//! - structure of arrays (x, y, z, m and the accelerations as separate `f64`
//!   arrays), so four consecutive sources load as one 256-bit vector;
//! - the symmetric pair loop: each pair i < j is visited once and applies
//!   equal and opposite forces, so Σ m a = 0 to round-off and the work per
//!   pair is half that of the "every i against every j" loop;
//! - a [`Kernel`] chosen at run time: AVX-512F where the CPU has it
//!   ([`super::gravity_avx512`], bitwise the AVX2 kernel's results), else AVX2
//!   and FMA ([`super::gravity_avx2`]), otherwise the portable scalar loop, which is
//!   also the reference the vector kernel is tested against (1e-12 relative);
//! - threads (rayon) from [`PARALLEL_MIN_N`] bodies: the rows i are cut into
//!   [`BLOCKS`] blocks of equal pair count, each block sums into its own
//!   buffers and the buffers are added in block order. The cut depends only on
//!   N, never on the thread count, so results are bitwise identical for any
//!   `RAYON_NUM_THREADS`.
//! - for a block time step, [`accelerations_of`]: the active bodies' rows
//!   alone, one-sided ([`super::gravity_active`]), or the full evaluation
//!   from the active fraction where that is faster.

use glam::DVec3;
use rayon::prelude::*;

use crate::physics::bodies::Bodies;

/// Bodies from which the kernel runs its rows in parallel blocks. Measured with
/// `larson bench forces --parallel-from N` on the 2-core development machine,
/// quiet: two threads already win at N = 150 (4.67 against 5.27 ns a pair) and
/// by N = 300 clearly (3.50 against 5.09). The threshold is 300 all the same:
/// the paper's runs have N ≤ 150, sweeps run one per core, and the blocked sum
/// rounds differently, so those results keep the single-threaded order
/// (docs/speed-and-accuracy.md, "The force kernel").
pub const PARALLEL_MIN_N: usize = 300;

/// Blocks of rows in the parallel loop (fixed, so the summation order never
/// depends on the thread count).
pub const BLOCKS: usize = 8;

pub use crate::physics::params::Kernel;

impl Kernel {
    /// The kernel a run gets when none is named. With gas, the fastest that
    /// gives the AVX2 kernel's bits (`avx512` on an AVX-512 CPU, else as
    /// [`Kernel::detect`]): a fragmentation run is chaotic, and so the
    /// paper's scenes and every documented outcome reproduce bit for bit on
    /// AVX2 and AVX-512 machines alike (of one vendor). Gravity only, the
    /// fastest ([`Kernel::detect`]), about 1.4× `avx512`'s speed.
    pub fn default_for(gas: bool) -> Kernel {
        if gas && Kernel::Avx512.available() {
            Kernel::Avx512
        } else {
            Kernel::detect()
        }
    }

    /// The fastest kernel this CPU runs.
    pub fn detect() -> Kernel {
        if Kernel::Avx512Fast.available() {
            Kernel::Avx512Fast
        } else if Kernel::Avx2.available() {
            Kernel::Avx2
        } else {
            Kernel::Scalar
        }
    }

    /// Whether this CPU can run the kernel.
    pub fn available(self) -> bool {
        match self {
            Kernel::Scalar => true,
            Kernel::Avx2 => super::gravity_avx2::available(),
            Kernel::Avx512 => super::gravity_avx512::available(),
            Kernel::Avx512Fast => super::gravity_avx512_fast::available(),
        }
    }
}

/// Sources of the field, structure of arrays.
#[derive(Debug, Clone, Copy)]
pub struct Sources<'a> {
    /// Positions, x.
    pub x: &'a [f64],
    /// Positions, y.
    pub y: &'a [f64],
    /// Positions, z.
    pub z: &'a [f64],
    /// Masses.
    pub m: &'a [f64],
    /// Softening length squared.
    pub eps2: f64,
}

/// Accelerations being summed, structure of arrays.
#[derive(Debug, Default, Clone)]
pub struct Sinks {
    /// Accelerations, x.
    pub ax: Aligned,
    /// Accelerations, y.
    pub ay: Aligned,
    /// Accelerations, z.
    pub az: Aligned,
}

/// Eight doubles on a 64-byte boundary (one cache line, one 512-bit vector).
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(64))]
struct Line([f64; 8]);

/// A growable array of `f64` that starts on a 64-byte boundary, so a
/// 512-bit vector at a multiple of eight elements never splits a cache line.
#[derive(Debug, Default, Clone)]
pub struct Aligned {
    lines: Vec<Line>,
    len: usize,
}

impl Aligned {
    /// Empties it (keeping the memory).
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// `len` elements, whatever they hold (finite values: what was there,
    /// or zero), for a caller that overwrites them all.
    pub fn set_len(&mut self, len: usize) {
        if self.lines.len() < len.div_ceil(8) {
            self.lines.resize(len.div_ceil(8), Line::default());
        }
        self.len = len;
    }

    /// `len` elements, the new ones `value`.
    pub(crate) fn resize(&mut self, len: usize, value: f64) {
        let old = self.len;
        if self.lines.len() < len.div_ceil(8) {
            self.lines.resize(len.div_ceil(8), Line::default());
        }
        self.len = len;
        if len > old {
            self[old..].fill(value);
        }
    }

    /// The first element's address, 64-byte aligned and valid for reads and
    /// writes of `len` rounded up to a multiple of eight elements (the last
    /// line's padding holds finite values: zero, or what was there before).
    pub(crate) fn padded_mut_ptr(&mut self) -> *mut f64 {
        self.lines.as_mut_ptr().cast::<f64>()
    }
}

impl std::ops::Deref for Aligned {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        // SAFETY: `lines` holds len.div_ceil(8) lines of eight initialised
        // f64 each, contiguous (repr(C), size 64), so the first `len`
        // doubles are valid and aligned.
        unsafe { std::slice::from_raw_parts(self.lines.as_ptr().cast::<f64>(), self.len) }
    }
}

impl std::ops::DerefMut for Aligned {
    fn deref_mut(&mut self) -> &mut [f64] {
        // SAFETY: as in `deref`, uniquely borrowed.
        unsafe { std::slice::from_raw_parts_mut(self.lines.as_mut_ptr().cast::<f64>(), self.len) }
    }
}

impl Sinks {
    fn reset(&mut self, n: usize) {
        for v in [&mut self.ax, &mut self.ay, &mut self.az] {
            v.clear();
            v.resize(n, 0.0);
        }
    }
}

/// Scratch memory of the kernel and its configuration; the bodies are passed in.
#[derive(Debug, Clone)]
pub struct GravityScratch {
    x: Aligned,
    y: Aligned,
    z: Aligned,
    m: Aligned,
    sinks: Sinks,
    blocks: Vec<Sinks>,
    kernel: Kernel,
    parallel_min_n: usize,
    /// Whether [`accelerations_of`]'s one-sided rows may run in parallel.
    rows_in_parallel: bool,
    /// [`accelerations_of`]'s rows, one per active body.
    active_rows: Vec<DVec3>,
    /// [`accelerations_of`]'s full evaluation above the crossover.
    full: Vec<DVec3>,
    /// The active fraction from which [`accelerations_of`] runs the full kernel.
    active_full_from: f64,
}

impl Default for GravityScratch {
    /// The detected kernel, threads from [`PARALLEL_MIN_N`].
    fn default() -> Self {
        GravityScratch::new(Kernel::detect(), PARALLEL_MIN_N)
    }
}

impl GravityScratch {
    /// A given kernel (it falls back to scalar if the CPU lacks it) and
    /// threshold for the parallel blocks (`usize::MAX`: never).
    pub fn new(kernel: Kernel, parallel_min_n: usize) -> Self {
        let kernel = if kernel.available() {
            kernel
        } else {
            Kernel::Scalar
        };
        GravityScratch {
            x: Aligned::default(),
            y: Aligned::default(),
            z: Aligned::default(),
            m: Aligned::default(),
            sinks: Sinks::default(),
            blocks: Vec::new(),
            kernel,
            parallel_min_n,
            rows_in_parallel: true,
            active_rows: Vec::new(),
            full: Vec::new(),
            active_full_from: kernel.active_full_from(),
        }
    }

    /// The active fraction from which [`accelerations_of`] evaluates every
    /// body with the symmetric kernel and copies the active ones (default
    /// [`Kernel::active_full_from`]; `f64::INFINITY`: never, `0.0`: always).
    pub fn set_active_full_from(&mut self, fraction: f64) {
        self.active_full_from = fraction;
    }

    /// Lets [`accelerations_of`]'s one-sided rows run in parallel blocks,
    /// or not (the same bits either way). Block steps turn it off: their
    /// rows run on one core beside the neighbour search on the other, and
    /// handing a short evaluation on to the thread pool from there cost
    /// more than the rows (`larson bench run --time-steps block`, the
    /// gravity stage, docs/time-steps.md).
    pub(crate) fn set_rows_in_parallel(&mut self, on: bool) {
        self.rows_in_parallel = on;
    }

    /// The kernel in use.
    pub fn kernel(&self) -> Kernel {
        self.kernel
    }
}

/// Gravitational accelerations into `acc` (overwritten); returns the potential energy W.
pub fn accelerations(
    bodies: &Bodies,
    softening: f64,
    scratch: &mut GravityScratch,
    acc: &mut [DVec3],
) -> f64 {
    evaluate(bodies, softening, scratch, acc, true)
}

/// [`accelerations`] for an evaluation whose W nothing reads: the same
/// accelerations, bit for bit; the kernels that can leave the potential out
/// (`avx512-fast`) do.
pub fn forces(bodies: &Bodies, softening: f64, scratch: &mut GravityScratch, acc: &mut [DVec3]) {
    evaluate(bodies, softening, scratch, acc, false);
}

impl Kernel {
    /// Active fraction (active bodies / N) from which [`accelerations_of`]
    /// evaluates every body with the symmetric kernel (N(N − 1)/2 pairs,
    /// each updating both ends) and copies the active rows, rather than
    /// running one-sided rows for the active bodies alone (k (N − 1) pairs
    /// of less work each). Measured by `larson bench active-gravity --n
    /// 1500,15000 --fractions 1 --kernel K`, its "crossover" lines (the full
    /// kernel's time over that of all N rows, the fastest of interleaved
    /// calls: the rows' cost is linear in k, so this is where the two meet),
    /// on the 2-core development machine (AMD EPYC, Zen 4, shared): at
    /// N = 1500 and 15 000, over three or four runs each, `avx512-fast` 0.55–0.70, `avx512` 0.79–0.84 (its
    /// full loop is the slower of the two AVX-512 loops, its rows nearly as
    /// fast as `avx512-fast`'s), `avx2` 0.52–0.57, `scalar` 0.50–0.75. Near
    /// the crossover the two cost the same, so the values are rounded down
    /// (docs/speed-and-accuracy.md, "Active bodies").
    pub fn active_full_from(self) -> f64 {
        match self {
            Kernel::Avx512Fast => 0.6,
            Kernel::Avx512 => 0.8,
            Kernel::Avx2 => 0.5,
            Kernel::Scalar => 0.5,
        }
    }
}

/// Gravitational accelerations of the bodies `active` alone (indices,
/// ascending and distinct), for a block time step: `acc[i]` is overwritten
/// for every i in `active`, and every other entry is left as it was. No
/// potential.
///
/// Below the kernel's crossover fraction of the bodies
/// ([`Kernel::active_full_from`]), each active body's row against
/// every other body ([`super::gravity_active`]: k (N − 1) pair evaluations,
/// by the scratch's kernel, agreeing with the full evaluation's to
/// round-off), in [`BLOCKS`] parallel blocks of rows from as many pair
/// evaluations as the full kernel's threshold ([`PARALLEL_MIN_N`]) holds;
/// each row is summed alone, so the bits depend on neither the thread count
/// nor the cut. From that fraction on, [`forces`] for all bodies, and the
/// active ones copied: their bits are then the full evaluation's.
pub fn accelerations_of(
    bodies: &Bodies,
    softening: f64,
    active: &[u32],
    scratch: &mut GravityScratch,
    acc: &mut [DVec3],
) {
    let n = bodies.len();
    if !super::check_active(active, n, acc.len()) {
        return;
    }
    if active.len() as f64 >= scratch.active_full_from * n as f64 {
        let mut full = std::mem::take(&mut scratch.full);
        full.clear();
        full.resize(n, DVec3::ZERO);
        evaluate(bodies, softening, scratch, &mut full, false);
        for &i in active {
            acc[i as usize] = full[i as usize];
        }
        scratch.full = full;
        return;
    }
    let kernel = load(bodies, softening, scratch);
    let s = scratch;
    let src = Sources {
        x: &s.x,
        y: &s.y,
        z: &s.z,
        m: &s.m,
        eps2: softening * softening,
    };
    let out = &mut s.active_rows;
    out.clear();
    out.resize(active.len(), DVec3::ZERO);
    let pmin = s.parallel_min_n;
    let parallel_pairs = pmin.saturating_mul(pmin.saturating_sub(1)) / 2;
    let parallel = s.rows_in_parallel
        && active.len() >= 2
        && active.len() * (n - 1) >= parallel_pairs
        && rayon::current_num_threads() > 1;
    if parallel {
        let size = active.len().div_ceil(BLOCKS);
        out.par_chunks_mut(size)
            .zip(active.par_chunks(size))
            .for_each(|(o, a)| super::gravity_active::rows(kernel, src, a, o));
    } else {
        super::gravity_active::rows(kernel, src, active, out);
    }
    for (&i, a) in active.iter().zip(out.iter()) {
        acc[i as usize] = *a;
    }
}

fn evaluate(
    bodies: &Bodies,
    softening: f64,
    scratch: &mut GravityScratch,
    acc: &mut [DVec3],
    potential: bool,
) -> f64 {
    let n = bodies.len();
    let kernel = load(bodies, softening, scratch);
    let s = scratch;
    let src = Sources {
        x: &s.x,
        y: &s.y,
        z: &s.z,
        m: &s.m,
        eps2: softening * softening,
    };
    s.sinks.reset(n);
    let w = if n >= s.parallel_min_n {
        blocked_rows(kernel, potential, src, &mut s.blocks, &mut s.sinks)
    } else {
        rows(kernel, potential, src, 0..n, &mut s.sinks)
    };
    for (i, a) in acc.iter_mut().enumerate().take(n) {
        *a = DVec3::new(s.sinks.ax[i], s.sinks.ay[i], s.sinks.az[i]);
    }
    w
}

/// Copies the bodies into the scratch's arrays and returns the kernel to
/// run: the scratch's, or `scalar` where the vector kernel's 1/r estimate
/// does not hold for this cloud (checked once per evaluation).
fn load(bodies: &Bodies, softening: f64, s: &mut GravityScratch) -> Kernel {
    let n = bodies.len();
    for v in [&mut s.x, &mut s.y, &mut s.z, &mut s.m] {
        v.set_len(n);
    }
    // One pass: the arrays and the bounding box.
    let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
    let (x, y, z, m) = (&mut s.x[..], &mut s.y[..], &mut s.z[..], &mut s.m[..]);
    for (i, (p, &mass)) in bodies.pos.iter().zip(&bodies.mass).enumerate().take(n) {
        (x[i], y[i], z[i], m[i]) = (p.x, p.y, p.z, mass);
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let extents = if n == 0 {
        [0.0; 3]
    } else {
        (hi - lo).to_array()
    };
    match s.kernel {
        Kernel::Avx2 | Kernel::Avx512
            if !super::gravity_avx2::extents_in_estimate_range(extents, softening * softening) =>
        {
            Kernel::Scalar
        }
        k => k,
    }
}

/// Rows `range` of the pair loop (pairs i < j with i in `range`), added into
/// `out`; returns their share of W (0 from a kernel that leaves it out when
/// `potential` is false).
fn rows(
    kernel: Kernel,
    potential: bool,
    src: Sources,
    range: std::ops::Range<usize>,
    out: &mut Sinks,
) -> f64 {
    match kernel {
        Kernel::Avx512Fast if !potential => super::gravity_avx512_fast::force_rows(src, range, out),
        Kernel::Scalar => scalar_rows(src, range, out),
        Kernel::Avx2 => super::gravity_avx2::rows(src, range, out),
        Kernel::Avx512 => super::gravity_avx512::rows(src, range, out),
        Kernel::Avx512Fast => super::gravity_avx512_fast::rows(src, range, out),
    }
}

/// The rows cut into [`BLOCKS`] of equal pair count, run in parallel, summed in block order.
fn blocked_rows(
    kernel: Kernel,
    potential: bool,
    src: Sources,
    blocks: &mut Vec<Sinks>,
    out: &mut Sinks,
) -> f64 {
    let n = src.x.len();
    let cuts = block_cuts(n, BLOCKS);
    blocks.resize_with(BLOCKS, Sinks::default);
    let block = |(buf, w): (&mut Sinks, &[usize])| {
        buf.reset(n);
        rows(kernel, potential, src, w[0]..w[1], buf)
    };
    // One thread in the pool: the blocks in turn here, without handing them
    // to the pool and waiting on it (`RAYON_NUM_THREADS=1`: measured 9 % of
    // N = 1 000's evaluation in the kernel's task switches). The same blocks,
    // so the same bits.
    let potentials: Vec<f64> = if rayon::current_num_threads() == 1 {
        blocks.iter_mut().zip(cuts.windows(2)).map(block).collect()
    } else {
        blocks
            .par_iter_mut()
            .zip(cuts.par_windows(2))
            .map(block)
            .collect()
    };
    for buf in blocks.iter() {
        for (o, b) in [
            (&mut out.ax, &buf.ax),
            (&mut out.ay, &buf.ay),
            (&mut out.az, &buf.az),
        ] {
            for (o, b) in o.iter_mut().zip(b.iter()) {
                *o += b;
            }
        }
    }
    potentials.iter().sum()
}

/// Row boundaries 0 = c_0 ≤ … ≤ c_k = n with about equal pairs Σ (n − 1 − i) per block.
pub(crate) fn block_cuts(n: usize, k: usize) -> Vec<usize> {
    let total = (n * n.saturating_sub(1) / 2) as f64;
    let mut cuts = vec![0];
    let mut done = 0.0;
    let mut next = 1;
    for i in 0..n {
        done += (n - 1 - i) as f64;
        while next < k && done >= total * next as f64 / k as f64 {
            cuts.push(i + 1);
            next += 1;
        }
    }
    while cuts.len() <= k {
        cuts.push(n);
    }
    cuts
}

/// The portable reference rows.
pub(crate) fn scalar_rows(src: Sources, range: std::ops::Range<usize>, out: &mut Sinks) -> f64 {
    let mut potential = 0.0;
    for i in range {
        let (xi, yi, zi, mi) = (src.x[i], src.y[i], src.z[i], src.m[i]);
        let (mut axi, mut ayi, mut azi, mut pot_i) = (0.0, 0.0, 0.0, 0.0);
        // Iterators over the tails j > i: no bounds checks in the hot loop.
        let sources = src.x[i + 1..]
            .iter()
            .zip(&src.y[i + 1..])
            .zip(&src.z[i + 1..])
            .zip(&src.m[i + 1..]);
        let sinks = out.ax[i + 1..]
            .iter_mut()
            .zip(out.ay[i + 1..].iter_mut())
            .zip(out.az[i + 1..].iter_mut());
        for ((((xj, yj), zj), mj), ((axj, ayj), azj)) in sources.zip(sinks) {
            let dx = xj - xi;
            let dy = yj - yi;
            let dz = zj - zi;
            let r2 = dx * dx + dy * dy + dz * dz + src.eps2;
            let inv_r = 1.0 / r2.sqrt();
            let inv_r3 = inv_r * inv_r * inv_r;
            let fj = mj * inv_r3;
            let fi = mi * inv_r3;
            axi += fj * dx;
            ayi += fj * dy;
            azi += fj * dz;
            *axj -= fi * dx;
            *ayj -= fi * dy;
            *azj -= fi * dz;
            pot_i += mj * inv_r;
        }
        out.ax[i] += axi;
        out.ay[i] += ayi;
        out.az[i] += azi;
        potential -= mi * pot_i;
    }
    potential
}

/// Kinetic plus potential energy, each term summed with Neumaier's
/// compensated summation and 1/r from a correctly rounded square root: the
/// energy to a few units of the last place, whatever N, for measuring
/// energy errors down to 10⁻¹⁶ (the force kernels' own W sums in vector
/// lanes and carries rounding of order 10⁻¹⁵ relative). O(N²); for
/// diagnostics at the start and end of a run, not per step.
pub fn energy_compensated(bodies: &Bodies, softening: f64) -> f64 {
    let eps2 = softening * softening;
    let mut sum = Neumaier::default();
    for i in 0..bodies.len() {
        sum.add(0.5 * bodies.mass[i] * bodies.vel[i].length_squared());
        for j in i + 1..bodies.len() {
            let r2 = bodies.pos[i].distance_squared(bodies.pos[j]) + eps2;
            sum.add(-bodies.mass[i] * bodies.mass[j] / r2.sqrt());
        }
    }
    sum.value()
}

/// Neumaier's variant of Kahan summation (robust when a term exceeds the sum).
#[derive(Debug, Default, Clone, Copy)]
struct Neumaier {
    sum: f64,
    c: f64,
}

impl Neumaier {
    fn add(&mut self, x: f64) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.c += (self.sum - t) + x;
        } else {
            self.c += (x - t) + self.sum;
        }
        self.sum = t;
    }

    fn value(self) -> f64 {
        self.sum + self.c
    }
}

/// The most bodies whose set-up potential ([`potential_energy`]) is the
/// pairwise sum in index order. Every documented run (N ≤ 15 000) is below
/// it, so its cloud, calibration and trajectory are the same bits as ever.
pub const EXACT_POTENTIAL_MAX_N: usize = 20_000;

/// Potential energy W alone (the initial conditions and the set-up's
/// calibration). Up to [`EXACT_POTENTIAL_MAX_N`] bodies, the pairwise sum in
/// index order on one core (O(N²) scalar: 3.5 s at 20 000 bodies); above it,
/// the force kernel's W (SIMD, on every core), which agrees with that sum to
/// rounding (`tests` below: 1e-12 relative) but not in its last bits.
pub fn potential_energy(bodies: &Bodies, softening: f64) -> f64 {
    potential_energy_above(bodies, softening, EXACT_POTENTIAL_MAX_N)
}

/// [`potential_energy`] with the kernel taking over above `exact_max_n`.
fn potential_energy_above(bodies: &Bodies, softening: f64, exact_max_n: usize) -> f64 {
    if bodies.len() > exact_max_n {
        let mut scratch = GravityScratch::new(Kernel::default_for(true), PARALLEL_MIN_N);
        let mut acc = vec![DVec3::ZERO; bodies.len()];
        return accelerations(bodies, softening, &mut scratch, &mut acc);
    }
    let eps2 = softening * softening;
    let mut w = 0.0;
    for i in 0..bodies.len() {
        for j in i + 1..bodies.len() {
            let r2 = bodies.pos[i].distance_squared(bodies.pos[j]) + eps2;
            w -= bodies.mass[i] * bodies.mass[j] / r2.sqrt();
        }
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_set_up_potential_by_the_kernel_agrees_with_the_pairwise_sum() {
        for (n, softening) in [(2_000, 0.0), (3_001, 1e-3)] {
            let b = crate::physics::initial::rotating_sphere(n, 0.3, 4, 0.0);
            let exact = potential_energy_above(&b, softening, usize::MAX);
            let kernel = potential_energy_above(&b, softening, n - 1);
            assert!(exact < 0.0);
            assert!(
                ((kernel - exact) / exact).abs() < 1e-12,
                "N = {n}: {kernel} against {exact}"
            );
            // Below the threshold, the sum in index order itself.
            assert_eq!(
                potential_energy_above(&b, softening, n).to_bits(),
                exact.to_bits()
            );
        }
    }

    #[test]
    fn forces_alone_are_the_accelerations_bit_for_bit_on_every_kernel() {
        let b = crate::physics::initial::rotating_sphere(700, 0.3, 9, 0.0);
        let mut checked = 0;
        for kernel in [
            Kernel::Scalar,
            Kernel::Avx2,
            Kernel::Avx512,
            Kernel::Avx512Fast,
        ] {
            if !kernel.available() {
                continue;
            }
            // Serial and in parallel blocks.
            for parallel_min_n in [usize::MAX, 100] {
                let mut scratch = GravityScratch::new(kernel, parallel_min_n);
                let (mut with_w, mut alone) = (vec![DVec3::ZERO; 700], vec![DVec3::ZERO; 700]);
                let w = accelerations(&b, 1e-3, &mut scratch, &mut with_w);
                assert!(w < 0.0);
                forces(&b, 1e-3, &mut scratch, &mut alone);
                for (x, y) in with_w.iter().zip(&alone) {
                    assert_eq!(
                        x.to_array().map(f64::to_bits),
                        y.to_array().map(f64::to_bits)
                    );
                }
                checked += 1;
            }
        }
        assert!(checked >= 2);
    }

    #[test]
    fn two_bodies_attract_by_inverse_square() {
        for kernel in [
            Kernel::Scalar,
            Kernel::Avx2,
            Kernel::Avx512,
            Kernel::Avx512Fast,
        ] {
            let mut b = Bodies::default();
            b.push(0, 2.0, DVec3::ZERO, DVec3::ZERO, 1);
            b.push(1, 3.0, DVec3::new(2.0, 0.0, 0.0), DVec3::ZERO, 1);
            let mut acc = vec![DVec3::ZERO; 2];
            let mut scratch = GravityScratch::new(kernel, usize::MAX);
            let w = accelerations(&b, 0.0, &mut scratch, &mut acc);
            assert!((acc[0].x - 3.0 / 4.0).abs() < 1e-15);
            assert!((acc[1].x + 2.0 / 4.0).abs() < 1e-15);
            assert!((w + 3.0).abs() < 1e-15);
            assert!((w - potential_energy(&b, 0.0)).abs() < 1e-15);
        }
    }

    #[test]
    fn blocks_cover_every_row_once_with_balanced_pairs() {
        for n in [0, 1, 2, 7, 150, 1000] {
            let cuts = block_cuts(n, BLOCKS);
            assert_eq!(cuts.len(), BLOCKS + 1);
            assert_eq!((cuts[0], cuts[BLOCKS]), (0, n));
            assert!(cuts.windows(2).all(|w| w[0] <= w[1]), "{cuts:?}");
            if n == 1000 {
                let pairs = |a: usize, b: usize| (a..b).map(|i| n - 1 - i).sum::<usize>();
                let ideal = n * (n - 1) / 2 / BLOCKS;
                for w in cuts.windows(2) {
                    let p = pairs(w[0], w[1]);
                    assert!(p.abs_diff(ideal) < n, "block pairs {p}, ideal {ideal}");
                }
            }
        }
    }
}
