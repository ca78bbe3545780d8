//! One-sided rows of direct gravity, for the active bodies of a block time
//! step ([`super::gravity::accelerations_of`]): each active body i against
//! every source j ≠ i,
//!
//!   a_i = −Σ_{j≠i} G m_j (x_i − x_j) / (|x_i − x_j|² + ε²)^{3/2},
//!
//! the paper's direct sum (section 2) for a subset of the rows. Unlike the
//! symmetric loop of [`super::gravity`], a row writes only its own sum, so
//! rows are independent: any cut of the rows into threads gives the same
//! bits, and a row costs N − 1 pair evaluations (of less work each: no
//! source is updated) where the symmetric loop costs N/2 a row.
//!
//! The kernels, by [`Kernel`]:
//! - `scalar`: the portable reference (exact `1/sqrt`);
//! - `avx2`: four sources a 256-bit vector with the AVX2 kernel's 1/r
//!   ([`super::gravity_avx2`]'s estimate and refinement), the sources before
//!   i and those after it as two segments, each one's last few one at a time;
//! - `avx512`: the same rows eight sources a 512-bit vector, each block's
//!   halves added in the AVX2 row's order (as [`super::gravity_avx512`]
//!   does), so its active rows are an AVX2 machine's, bit for bit (tested),
//!   as its full evaluation is;
//! - `avx512-fast`: eight sources a 512-bit vector with
//!   [`super::gravity_avx512_fast`]'s 1/r (`vrsqrt14pd` and two steps), the
//!   self-pair and the row's tail masked off.
//!
//! Each agrees with the scalar reference to round-off (the tests hold it to
//! 1e-12 relative). The AVX2 estimate's range applies as in the full
//! evaluation: the caller checks the bounding box and runs `scalar` beyond it.

use glam::DVec3;

use super::gravity::{Kernel, Sources};

/// The accelerations of the bodies `active` into `out` (one entry per active
/// body, in order) by `kernel`, which this CPU must run (an unavailable one
/// runs the scalar rows).
pub(super) fn rows(kernel: Kernel, src: Sources, active: &[u32], out: &mut [DVec3]) {
    debug_assert_eq!(active.len(), out.len());
    #[cfg(target_arch = "x86_64")]
    match kernel {
        Kernel::Avx512Fast if super::gravity_avx512_fast::available() => {
            // SAFETY: the CPU supports avx512f and fma (checked above).
            return unsafe { x86::rows_avx512(src, active, out) };
        }
        Kernel::Avx512 if super::gravity_avx512::available() => {
            // SAFETY: the CPU supports avx512f, avx2 and fma (checked above).
            return unsafe { x86::rows_avx512_as_avx2(src, active, out) };
        }
        Kernel::Avx2 | Kernel::Avx512 if super::gravity_avx2::available() => {
            // SAFETY: the CPU supports avx2 and fma (checked above).
            return unsafe { x86::rows_avx2(src, active, out) };
        }
        _ => {}
    }
    let _ = kernel;
    for (o, &i) in out.iter_mut().zip(active) {
        *o = scalar_row(&src, i as usize);
    }
}

/// Row i by the portable loop: the reference.
pub(super) fn scalar_row(src: &Sources, i: usize) -> DVec3 {
    let (xi, yi, zi) = (src.x[i], src.y[i], src.z[i]);
    let (mut ax, mut ay, mut az) = (0.0, 0.0, 0.0);
    for j in (0..src.x.len()).filter(|&j| j != i) {
        let (dx, dy, dz) = (src.x[j] - xi, src.y[j] - yi, src.z[j] - zi);
        let r2 = dx * dx + dy * dy + dz * dz + src.eps2;
        let inv_r = 1.0 / r2.sqrt();
        let f = src.m[j] * inv_r * inv_r * inv_r;
        ax += f * dx;
        ay += f * dy;
        az += f * dz;
    }
    DVec3::new(ax, ay, az)
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::*;

    use glam::DVec3;

    use super::Sources;
    use crate::physics::forces::gravity_avx2::x86 as avx2;
    use crate::physics::forces::gravity_avx512::x86 as avx512;
    use crate::physics::forces::gravity_avx512_fast::x86 as fast;

    /// The AVX2 rows.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn rows_avx2(src: Sources, active: &[u32], out: &mut [DVec3]) {
        let n = src.x.len();
        assert!(src.y.len() == n && src.z.len() == n && src.m.len() == n);
        for (o, &i) in out.iter_mut().zip(active) {
            *o = row_avx2(&src, i as usize);
        }
    }

    /// Row i: the sources before i, then those after it, each segment four
    /// at a time (two chunks a pass, their chains interleaved) and its last
    /// (length mod 4) sources one at a time.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn row_avx2(src: &Sources, i: usize) -> DVec3 {
        let (bi, eps2) = splat4(src, i);
        let mut acc = [_mm256_setzero_pd(); 3];
        let mut rest = DVec3::ZERO;
        for (start, end) in [(0, i), (i + 1, src.x.len())] {
            let mut j = start;
            while j + 8 <= end {
                chunk4(src, j, bi, eps2, &mut acc);
                chunk4(src, j + 4, bi, eps2, &mut acc);
                j += 8;
            }
            finish_segment(src, i, j, end, (bi, eps2), &mut acc, &mut rest);
        }
        DVec3::new(avx2::hsum(acc[0]), avx2::hsum(acc[1]), avx2::hsum(acc[2])) + rest
    }

    /// Body i's position and ε², four lanes each.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn splat4(src: &Sources, i: usize) -> ((__m256d, __m256d, __m256d), __m256d) {
        (
            (
                _mm256_set1_pd(src.x[i]),
                _mm256_set1_pd(src.y[i]),
                _mm256_set1_pd(src.z[i]),
            ),
            _mm256_set1_pd(src.eps2),
        )
    }

    /// A segment's sources from j (fewer than eight left) to `end`: one
    /// chunk of four if there are four, then one at a time into `rest`.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn finish_segment(
        src: &Sources,
        i: usize,
        mut j: usize,
        end: usize,
        (bi, eps2): ((__m256d, __m256d, __m256d), __m256d),
        acc: &mut [__m256d; 3],
        rest: &mut DVec3,
    ) {
        if j + 4 <= end {
            chunk4(src, j, bi, eps2, acc);
            j += 4;
        }
        for j in j..end {
            let (dx, dy, dz) = (
                src.x[j] - src.x[i],
                src.y[j] - src.y[i],
                src.z[j] - src.z[i],
            );
            let r2 = dz.mul_add(dz, dy.mul_add(dy, dx.mul_add(dx, src.eps2)));
            let inv_r = 1.0 / r2.sqrt();
            let f = src.m[j] * (inv_r * inv_r * inv_r);
            *rest += DVec3::new(f * dx, f * dy, f * dz);
        }
    }

    /// The `avx512` kernel's rows: [`row_avx2`]'s arithmetic eight sources
    /// a vector, each block's two halves added to the four-lane sums in the
    /// AVX2 row's order (`add_halves`, as the full `avx512` kernel), so the
    /// bits are the AVX2 rows'.
    ///
    /// # Safety
    /// The CPU must support AVX-512F, AVX2 and FMA.
    #[target_feature(enable = "avx512f,avx2,fma")]
    pub(super) unsafe fn rows_avx512_as_avx2(src: Sources, active: &[u32], out: &mut [DVec3]) {
        let n = src.x.len();
        assert!(src.y.len() == n && src.z.len() == n && src.m.len() == n);
        for (o, &i) in out.iter_mut().zip(active) {
            *o = row_avx512_as_avx2(&src, i as usize);
        }
    }

    #[inline]
    #[target_feature(enable = "avx512f,avx2,fma")]
    fn row_avx512_as_avx2(src: &Sources, i: usize) -> DVec3 {
        let (xi, yi, zi) = (
            _mm512_set1_pd(src.x[i]),
            _mm512_set1_pd(src.y[i]),
            _mm512_set1_pd(src.z[i]),
        );
        let eps2 = _mm512_set1_pd(src.eps2);
        let four = splat4(src, i);
        let mut acc = [_mm256_setzero_pd(); 3];
        let mut rest = DVec3::ZERO;
        for (start, end) in [(0, i), (i + 1, src.x.len())] {
            let mut j = start;
            while j + 8 <= end {
                let dx = _mm512_sub_pd(avx512::load8(src.x, j), xi);
                let dy = _mm512_sub_pd(avx512::load8(src.y, j), yi);
                let dz = _mm512_sub_pd(avx512::load8(src.z, j), zi);
                let r2 = _mm512_fmadd_pd(
                    dz,
                    dz,
                    _mm512_fmadd_pd(dy, dy, _mm512_fmadd_pd(dx, dx, eps2)),
                );
                let inv_r = avx512::rsqrt8(r2);
                let inv_r3 = _mm512_mul_pd(_mm512_mul_pd(inv_r, inv_r), inv_r);
                let f = _mm512_mul_pd(avx512::load8(src.m, j), inv_r3);
                acc[0] = avx512::add_halves(acc[0], f, dx);
                acc[1] = avx512::add_halves(acc[1], f, dy);
                acc[2] = avx512::add_halves(acc[2], f, dz);
                j += 8;
            }
            finish_segment(src, i, j, end, four, &mut acc, &mut rest);
        }
        DVec3::new(avx2::hsum(acc[0]), avx2::hsum(acc[1]), avx2::hsum(acc[2])) + rest
    }

    /// Sources j … j + 3 into the row's sums.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn chunk4(
        src: &Sources,
        j: usize,
        (xi, yi, zi): (__m256d, __m256d, __m256d),
        eps2: __m256d,
        acc: &mut [__m256d; 3],
    ) {
        let dx = _mm256_sub_pd(avx2::load4(src.x, j), xi);
        let dy = _mm256_sub_pd(avx2::load4(src.y, j), yi);
        let dz = _mm256_sub_pd(avx2::load4(src.z, j), zi);
        let r2 = _mm256_fmadd_pd(
            dz,
            dz,
            _mm256_fmadd_pd(dy, dy, _mm256_fmadd_pd(dx, dx, eps2)),
        );
        let inv_r = avx2::rsqrt(r2);
        let inv_r3 = _mm256_mul_pd(_mm256_mul_pd(inv_r, inv_r), inv_r);
        let f = _mm256_mul_pd(avx2::load4(src.m, j), inv_r3);
        acc[0] = _mm256_fmadd_pd(f, dx, acc[0]);
        acc[1] = _mm256_fmadd_pd(f, dy, acc[1]);
        acc[2] = _mm256_fmadd_pd(f, dz, acc[2]);
    }

    /// The AVX-512 rows.
    ///
    /// # Safety
    /// The CPU must support AVX-512F and FMA.
    #[target_feature(enable = "avx512f,fma")]
    pub(super) unsafe fn rows_avx512(src: Sources, active: &[u32], out: &mut [DVec3]) {
        let n = src.x.len();
        assert!(src.y.len() == n && src.z.len() == n && src.m.len() == n);
        for (o, &i) in out.iter_mut().zip(active) {
            assert!((i as usize) < n);
            // SAFETY: the CPU's features are the caller's contract; i < n.
            *o = unsafe { row_avx512(&src, i as usize) };
        }
    }

    /// Row i: the sources eight at a time from 0, the lanes at i and from n
    /// on masked off (masked lanes are neither read nor summed).
    ///
    /// # Safety
    /// The CPU must support AVX-512F and FMA; i < n.
    #[inline]
    #[target_feature(enable = "avx512f,fma")]
    unsafe fn row_avx512(src: &Sources, i: usize) -> DVec3 {
        let n = src.x.len();
        let bi = (
            _mm512_set1_pd(src.x[i]),
            _mm512_set1_pd(src.y[i]),
            _mm512_set1_pd(src.z[i]),
            _mm512_set1_pd(src.m[i]),
        );
        let eps2 = _mm512_set1_pd(src.eps2);
        let mut acc = [_mm512_setzero_pd(); 3];
        let mut j = 0;
        while j < n {
            let mut k = fast::lanes(j, 0, n);
            if (j..j + 8).contains(&i) {
                k &= !(1u8 << (i - j));
            }
            // SAFETY: j < n, and `k` keeps lanes below n only.
            let p = unsafe { fast::pairs::<false>(src, j, k, bi, eps2) };
            acc[0] = _mm512_fmadd_pd(p.fj, p.dx, acc[0]);
            acc[1] = _mm512_fmadd_pd(p.fj, p.dy, acc[1]);
            acc[2] = _mm512_fmadd_pd(p.fj, p.dz, acc[2]);
            j += 8;
        }
        DVec3::new(
            _mm512_reduce_add_pd(acc[0]),
            _mm512_reduce_add_pd(acc[1]),
            _mm512_reduce_add_pd(acc[2]),
        )
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use crate::physics::bodies::Bodies;
    use crate::physics::forces::gravity::{accelerations_of, forces, GravityScratch, Kernel};

    const KERNELS: [Kernel; 4] = [
        Kernel::Scalar,
        Kernel::Avx2,
        Kernel::Avx512,
        Kernel::Avx512Fast,
    ];

    /// `k` of `n` bodies spread over the indices, ascending (0 among them).
    fn spread(n: usize, k: usize) -> Vec<u32> {
        (0..k).map(|t| (t * n / k) as u32).collect()
    }

    /// The active sets of the tests: one body (first, middle, last), 10 %,
    /// 60 % and all.
    fn active_sets(n: usize) -> Vec<Vec<u32>> {
        vec![
            vec![0],
            vec![n as u32 / 2],
            vec![n as u32 - 1],
            spread(n, n / 10),
            spread(n, n * 6 / 10),
            spread(n, n),
        ]
    }

    /// `acc` filled with NaN, then the active rows (one-sided, whatever the
    /// fraction): the inactive entries must still be NaN.
    fn rows_of(b: &Bodies, eps: f64, active: &[u32], scratch: &mut GravityScratch) -> Vec<DVec3> {
        scratch.set_active_full_from(f64::INFINITY);
        let mut acc = vec![DVec3::NAN; b.len()];
        accelerations_of(b, eps, active, scratch, &mut acc);
        for (i, a) in acc.iter().enumerate() {
            assert_eq!(
                active.binary_search(&(i as u32)).is_ok(),
                !a.is_nan(),
                "body {i}: {a}"
            );
        }
        acc
    }

    #[test]
    fn active_rows_agree_with_the_full_evaluation_and_leave_the_rest_on_every_kernel() {
        let mut checked = 0;
        // Odd N: every segment of a row ends in a partial chunk.
        for (n, eps) in [(1003, 0.0), (640, 1e-3)] {
            let b = crate::physics::initial::rotating_sphere(n, 0.3, 11, 0.0);
            let mut reference = vec![DVec3::ZERO; n];
            forces(
                &b,
                eps,
                &mut GravityScratch::new(Kernel::Scalar, usize::MAX),
                &mut reference,
            );
            for kernel in KERNELS.into_iter().filter(|k| k.available()) {
                let mut full = vec![DVec3::ZERO; n];
                forces(
                    &b,
                    eps,
                    &mut GravityScratch::new(kernel, usize::MAX),
                    &mut full,
                );
                // Serial, and in parallel blocks.
                for parallel_min_n in [usize::MAX, 100] {
                    let mut scratch = GravityScratch::new(kernel, parallel_min_n);
                    for active in active_sets(n) {
                        let acc = rows_of(&b, eps, &active, &mut scratch);
                        for &i in &active {
                            let (a, f, r) =
                                (acc[i as usize], full[i as usize], reference[i as usize]);
                            assert!(a.is_finite(), "{kernel:?}: body {i}: {a}");
                            for want in [f, r] {
                                assert!(
                                    (a - want).length() <= 1e-12 * want.length(),
                                    "{kernel:?}, N {n}, {} active: body {i}: {a} against {want}",
                                    active.len()
                                );
                            }
                        }
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked >= 2 * 2 * 2 * 6);
    }

    #[test]
    fn the_avx512_kernels_active_rows_are_the_avx2_kernels_bit_for_bit() {
        if !Kernel::Avx512.available() {
            return;
        }
        let b = crate::physics::initial::rotating_sphere(501, 0.3, 5, 0.0);
        let active = spread(501, 120);
        let avx2 = rows_of(
            &b,
            1e-3,
            &active,
            &mut GravityScratch::new(Kernel::Avx2, usize::MAX),
        );
        let avx512 = rows_of(
            &b,
            1e-3,
            &active,
            &mut GravityScratch::new(Kernel::Avx512, usize::MAX),
        );
        for &i in &active {
            let bits = |a: DVec3| a.to_array().map(f64::to_bits);
            assert_eq!(bits(avx2[i as usize]), bits(avx512[i as usize]), "body {i}");
        }
    }

    #[test]
    fn from_the_crossover_on_the_active_rows_are_the_full_evaluations_bits() {
        let n = 700;
        let b = crate::physics::initial::rotating_sphere(n, 0.3, 9, 0.0);
        for kernel in KERNELS.into_iter().filter(|k| k.available()) {
            let mut scratch = GravityScratch::new(kernel, 100);
            let mut full = vec![DVec3::ZERO; n];
            forces(&b, 1e-3, &mut scratch, &mut full);
            for (from, active) in [(0.5, spread(n, n)), (0.5, spread(n, n / 2)), (0.0, vec![3])] {
                scratch.set_active_full_from(from);
                let mut acc = vec![DVec3::NAN; n];
                accelerations_of(&b, 1e-3, &active, &mut scratch, &mut acc);
                for (i, a) in acc.iter().enumerate() {
                    if active.binary_search(&(i as u32)).is_ok() {
                        assert_eq!(
                            a.to_array().map(f64::to_bits),
                            full[i].to_array().map(f64::to_bits)
                        );
                    } else {
                        assert!(a.is_nan(), "{kernel:?}: inactive body {i} written");
                    }
                }
            }
        }
    }

    #[test]
    fn an_empty_active_set_changes_nothing() {
        let b = crate::physics::initial::rotating_sphere(300, 0.3, 2, 0.0);
        for from in [f64::INFINITY, 0.0] {
            let mut scratch = GravityScratch::default();
            scratch.set_active_full_from(from);
            let mut acc = vec![DVec3::NAN; 300];
            accelerations_of(&b, 0.0, &[], &mut scratch, &mut acc);
            assert!(acc
                .iter()
                .all(|a| a.x.is_nan() && a.y.is_nan() && a.z.is_nan()));
        }
    }

    #[test]
    fn active_rows_are_the_same_bits_on_one_and_two_threads() {
        let n = 2000;
        let b = crate::physics::initial::rotating_sphere(n, 0.3, 4, 0.0);
        let active = spread(n, 300);
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            pool.install(|| {
                // 300 rows of 1 999 pairs: above the blocks' threshold.
                let mut scratch = GravityScratch::new(Kernel::detect(), 300);
                rows_of(&b, 1e-3, &active, &mut scratch)
            })
        };
        let (one, two) = (run(1), run(2));
        for &i in &active {
            let bits = |a: DVec3| a.to_array().map(f64::to_bits);
            assert_eq!(bits(one[i as usize]), bits(two[i as usize]), "body {i}");
        }
    }
}
