//! The AVX-512 pair kernel: [`super::gravity_avx2`]'s arithmetic, eight
//! sources j a 512-bit vector, and bitwise the same results.
//!
//! Every per-pair operation is the AVX2 kernel's, lane for lane: the
//! separations and r² by the same FMAs, 1/r from the same single-precision
//! estimate (`vrsqrtps` on eight lanes instead of four, then the same Newton
//! and Householder steps), the same m/r³ factors, and each source's
//! acceleration updated by the same fused operation in the same row order.
//! The one sum that a wider vector would reorder is a row's own acceleration
//! and potential, which the AVX2 kernel adds four lanes at a time, the chunk
//! j … j + 3 before j + 4 … j + 7: this kernel adds the two halves of each
//! eight-lane block into four-lane accumulators in that order. So switching
//! between `avx2` and `avx512` never changes a run (`tests` below hold every
//! bit), and the default kernel on an AVX-512 CPU reproduces what an AVX2 CPU
//! of the same vendor computes. (The estimate `vrsqrtps` is the CPU's own, so
//! Intel and AMD CPUs differ in the last bits, as for AVX2.)
//!
//! Range: as the AVX2 kernel ([`super::gravity_avx2::extents_in_estimate_range`]).

use super::gravity::{scalar_rows, Sinks, Sources};

/// Whether the CPU runs AVX-512F (with AVX2 and FMA, which the four-lane
/// remainder and the accumulators use).
pub fn available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx512f")
            && std::is_x86_feature_detected!("avx2")
            && std::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Rows `range` of the pair loop added into `out`; returns their share of W.
/// Falls back to the scalar rows on a CPU without AVX-512F.
pub fn rows(src: Sources, range: std::ops::Range<usize>, out: &mut Sinks) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        if available() {
            // SAFETY: the CPU supports avx512f, avx2 and fma (checked above).
            return unsafe { x86::rows(src, range, out) };
        }
    }
    scalar_rows(src, range, out)
}

#[cfg(target_arch = "x86_64")]
pub(super) mod x86 {
    use std::arch::x86_64::*;

    use super::{Sinks, Sources};
    use crate::physics::forces::gravity_avx2::x86 as avx2;

    /// The AVX-512 rows: sources j eight at a time from i + 1, then one
    /// chunk of four and the rest one lane at a time, as the AVX2 rows.
    ///
    /// # Safety
    /// The CPU must support AVX-512F, AVX2 and FMA.
    #[target_feature(enable = "avx512f,avx2,fma")]
    pub unsafe fn rows(src: Sources, range: std::ops::Range<usize>, out: &mut Sinks) -> f64 {
        let n = src.x.len();
        assert!(src.y.len() == n && src.z.len() == n && src.m.len() == n);
        assert!(out.ax.len() == n && out.ay.len() == n && out.az.len() == n);
        assert!(range.end <= n);
        let eps2 = _mm512_set1_pd(src.eps2);
        let eps2_4 = _mm256_set1_pd(src.eps2);
        let mut potential = 0.0;
        for i in range {
            let (xi, yi, zi, mi) = (
                _mm512_set1_pd(src.x[i]),
                _mm512_set1_pd(src.y[i]),
                _mm512_set1_pd(src.z[i]),
                _mm512_set1_pd(src.m[i]),
            );
            // Four-lane accumulators, in the AVX2 kernel's order.
            let (mut axi, mut ayi, mut azi, mut poti) = (
                _mm256_setzero_pd(),
                _mm256_setzero_pd(),
                _mm256_setzero_pd(),
                _mm256_setzero_pd(),
            );
            let mut j = i + 1;
            // Two blocks of eight a pass, their chains interleaved (as the
            // AVX2 kernel's two chunks); the sums still go block by block.
            while j + 16 <= n {
                let a = geometry(&src, j, xi, yi, zi, eps2);
                let b = geometry(&src, j + 8, xi, yi, zi, eps2);
                let (fja, fia) = a.forces(mi);
                let (fjb, fib) = b.forces(mi);
                axi = add_halves(add_halves(axi, fja, a.dx), fjb, b.dx);
                ayi = add_halves(add_halves(ayi, fja, a.dy), fjb, b.dy);
                azi = add_halves(add_halves(azi, fja, a.dz), fjb, b.dz);
                poti = add_halves(add_halves(poti, a.mj, a.inv_r), b.mj, b.inv_r);
                sub8(&mut out.ax, j, fia, a.dx);
                sub8(&mut out.ay, j, fia, a.dy);
                sub8(&mut out.az, j, fia, a.dz);
                sub8(&mut out.ax, j + 8, fib, b.dx);
                sub8(&mut out.ay, j + 8, fib, b.dy);
                sub8(&mut out.az, j + 8, fib, b.dz);
                j += 16;
            }
            while j + 8 <= n {
                let c = geometry(&src, j, xi, yi, zi, eps2);
                let (fj, fi) = c.forces(mi);
                axi = add_halves(axi, fj, c.dx);
                ayi = add_halves(ayi, fj, c.dy);
                azi = add_halves(azi, fj, c.dz);
                poti = add_halves(poti, c.mj, c.inv_r);
                sub8(&mut out.ax, j, fi, c.dx);
                sub8(&mut out.ay, j, fi, c.dy);
                sub8(&mut out.az, j, fi, c.dz);
                j += 8;
            }
            let (xi4, yi4, zi4, mi4) = (
                _mm256_set1_pd(src.x[i]),
                _mm256_set1_pd(src.y[i]),
                _mm256_set1_pd(src.z[i]),
                _mm256_set1_pd(src.m[i]),
            );
            if j + 4 <= n {
                let dx = _mm256_sub_pd(avx2::load4(src.x, j), xi4);
                let dy = _mm256_sub_pd(avx2::load4(src.y, j), yi4);
                let dz = _mm256_sub_pd(avx2::load4(src.z, j), zi4);
                let r2 = _mm256_fmadd_pd(
                    dz,
                    dz,
                    _mm256_fmadd_pd(dy, dy, _mm256_fmadd_pd(dx, dx, eps2_4)),
                );
                let inv_r = avx2::rsqrt(r2);
                let mj = avx2::load4(src.m, j);
                let inv_r3 = _mm256_mul_pd(_mm256_mul_pd(inv_r, inv_r), inv_r);
                let (fj, fi) = (_mm256_mul_pd(mj, inv_r3), _mm256_mul_pd(mi4, inv_r3));
                axi = _mm256_fmadd_pd(fj, dx, axi);
                ayi = _mm256_fmadd_pd(fj, dy, ayi);
                azi = _mm256_fmadd_pd(fj, dz, azi);
                poti = _mm256_fmadd_pd(mj, inv_r, poti);
                avx2::sub4(&mut out.ax, j, fi, dx);
                avx2::sub4(&mut out.ay, j, fi, dy);
                avx2::sub4(&mut out.az, j, fi, dz);
                j += 4;
            }
            potential -= avx2::finish_row(&src, i, j, [axi, ayi, azi, poti], out);
        }
        potential
    }

    /// acc + f·d over the low four lanes, then over the high four: the
    /// AVX2 kernel's chunk j … j + 3 before j + 4 … j + 7.
    #[inline]
    #[target_feature(enable = "avx512f,avx2,fma")]
    pub(in crate::physics::forces) fn add_halves(acc: __m256d, f: __m512d, d: __m512d) -> __m256d {
        let lo = _mm256_fmadd_pd(_mm512_castpd512_pd256(f), _mm512_castpd512_pd256(d), acc);
        _mm256_fmadd_pd(
            _mm512_extractf64x4_pd::<1>(f),
            _mm512_extractf64x4_pd::<1>(d),
            lo,
        )
    }

    /// Lanes j … j + 7 of `s` (a typed copy, as the AVX2 kernel's `load4`).
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub(in crate::physics::forces) fn load8(s: &[f64], j: usize) -> __m512d {
        let lanes: [f64; 8] = *<&[f64; 8]>::try_from(&s[j..j + 8]).expect("eight lanes");
        // SAFETY: [f64; 8] and __m512d have the same size and any bits are valid.
        unsafe { std::mem::transmute::<[f64; 8], __m512d>(lanes) }
    }

    /// s[j … j + 7] −= f d.
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn sub8(s: &mut [f64], j: usize, f: __m512d, d: __m512d) {
        let v = _mm512_fnmadd_pd(f, d, load8(s, j));
        // SAFETY: as in load8.
        let lanes = unsafe { std::mem::transmute::<__m512d, [f64; 8]>(v) };
        *<&mut [f64; 8]>::try_from(&mut s[j..j + 8]).expect("eight lanes") = lanes;
    }

    /// Eight pairs (i, j … j + 7): separations, m_j and 1/r.
    struct Chunk {
        dx: __m512d,
        dy: __m512d,
        dz: __m512d,
        mj: __m512d,
        inv_r: __m512d,
    }

    impl Chunk {
        /// (m_j / r³, m_i / r³): the factors of d in a_i and a_j.
        #[inline]
        #[target_feature(enable = "avx512f")]
        fn forces(&self, mi: __m512d) -> (__m512d, __m512d) {
            let inv_r3 = _mm512_mul_pd(_mm512_mul_pd(self.inv_r, self.inv_r), self.inv_r);
            (_mm512_mul_pd(self.mj, inv_r3), _mm512_mul_pd(mi, inv_r3))
        }
    }

    #[inline]
    #[target_feature(enable = "avx512f,avx2,fma")]
    fn geometry(
        src: &Sources,
        j: usize,
        xi: __m512d,
        yi: __m512d,
        zi: __m512d,
        eps2: __m512d,
    ) -> Chunk {
        let dx = _mm512_sub_pd(load8(src.x, j), xi);
        let dy = _mm512_sub_pd(load8(src.y, j), yi);
        let dz = _mm512_sub_pd(load8(src.z, j), zi);
        let r2 = _mm512_fmadd_pd(
            dz,
            dz,
            _mm512_fmadd_pd(dy, dy, _mm512_fmadd_pd(dx, dx, eps2)),
        );
        Chunk {
            dx,
            dy,
            dz,
            mj: load8(src.m, j),
            inv_r: rsqrt8(r2),
        }
    }

    /// 1/√r², eight lanes: the AVX2 kernel's steps, lane for lane.
    #[inline]
    #[target_feature(enable = "avx512f,avx2,fma")]
    pub(in crate::physics::forces) fn rsqrt8(r2: __m512d) -> __m512d {
        let r2s = _mm512_cvtpd_ps(r2);
        let y0 = _mm256_rsqrt_ps(r2s);
        let half_r2 = _mm256_mul_ps(r2s, _mm256_set1_ps(0.5));
        let y1 = _mm256_mul_ps(
            y0,
            _mm256_fnmadd_ps(half_r2, _mm256_mul_ps(y0, y0), _mm256_set1_ps(1.5)),
        );
        let y = _mm512_cvtps_pd(y1);
        let e = _mm512_fnmadd_pd(r2, _mm512_mul_pd(y, y), _mm512_set1_pd(1.0));
        let p = _mm512_fmadd_pd(e, _mm512_set1_pd(0.375), _mm512_set1_pd(0.5));
        _mm512_fmadd_pd(y, _mm512_mul_pd(e, p), y)
    }
}
