//! The AVX2 + FMA pair kernel: the rows of [`super::gravity`]'s symmetric loop,
//! four sources j a 256-bit vector.
//!
//! Per four pairs: d = x_j − x_i; r² = d·d + ε² (three FMAs); 1/r from the
//! hardware's single-precision estimate (`vrsqrtps`, relative error
//! ≤ 1.5·2⁻¹²), one Newton step in single precision (error ≈ 3·10⁻⁷) and one
//! third-order Householder step in double,
//!
//!   y ← y (1 + e/2 + 3e²/8),  e = 1 − r² y²,
//!
//! whose error (5/16) e³ ≈ 10⁻²⁰ is below double rounding: the kernel agrees
//! with the scalar `1/sqrt` reference to round-off (the test holds it to 1e-12
//! relative). No division and no `vsqrtpd`, which on this machine's Zen cores
//! would each cost more than the rest of the pair.
//!
//! Range: the estimate is taken in single precision, so r² must lie within
//! f32's normal range, 1.2·10⁻³⁸ < r² < 3.4·10³⁸ (code units, where the cloud
//! has radius 1). [`extents_in_estimate_range`] checks the bounding box, and the
//! dispatcher runs the scalar rows beyond it; coincident unsoftened bodies give inf/NaN in both kernels.

use super::gravity::{scalar_rows, Sinks, Sources};

/// Whether the CPU runs AVX2 and FMA.
pub fn available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Rows `range` of the pair loop added into `out`; returns their share of W.
/// Falls back to the scalar rows on a CPU without AVX2/FMA. The caller checks
/// [`extents_in_estimate_range`] once per evaluation, not once per block.
pub fn rows(src: Sources, range: std::ops::Range<usize>, out: &mut Sinks) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        if available() {
            // SAFETY: the CPU supports avx2 and fma (checked above).
            return unsafe { x86::rows(src, range, out) };
        }
    }
    scalar_rows(src, range, out)
}

/// Whether the estimate of 1/r holds for every pair of a cloud whose bounding
/// box has these extents (max − min per axis): the largest possible r²
/// (the box's diagonal squared plus ε²) stays below 10³⁸; the smallest is ε²
/// or a true separation, which only a coincidence takes below 10⁻³⁸.
pub fn extents_in_estimate_range(extents: [f64; 3], eps2: f64) -> bool {
    let [ex, ey, ez] = extents;
    let d2 = ex * ex + ey * ey + ez * ez + eps2;
    d2.is_finite() && d2 < 1e38
}

#[cfg(target_arch = "x86_64")]
pub(super) mod x86 {
    use std::arch::x86_64::*;

    use super::{Sinks, Sources};

    /// The AVX2 rows. Sources j are taken four at a time from i + 1; the last
    /// (n − i − 1) mod 4 pairs of a row go through the same arithmetic one lane
    /// at a time.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    pub unsafe fn rows(src: Sources, range: std::ops::Range<usize>, out: &mut Sinks) -> f64 {
        let n = src.x.len();
        assert!(src.y.len() == n && src.z.len() == n && src.m.len() == n);
        assert!(out.ax.len() == n && out.ay.len() == n && out.az.len() == n);
        assert!(range.end <= n);
        let eps2 = _mm256_set1_pd(src.eps2);
        let mut potential = 0.0;
        for i in range {
            let (xi, yi, zi, mi) = (
                _mm256_set1_pd(src.x[i]),
                _mm256_set1_pd(src.y[i]),
                _mm256_set1_pd(src.z[i]),
                _mm256_set1_pd(src.m[i]),
            );
            let (mut axi, mut ayi, mut azi, mut poti) = (
                _mm256_setzero_pd(),
                _mm256_setzero_pd(),
                _mm256_setzero_pd(),
                _mm256_setzero_pd(),
            );
            let mut j = i + 1;
            // Two chunks of four a pass: their dependency chains (≈ 80 cycles
            // from load to store) interleave, which the out-of-order window
            // alone does not achieve (measured 5.7 → 4.x ns a pair).
            while j + 8 <= n {
                let a = geometry(&src, j, xi, yi, zi, eps2);
                let b = geometry(&src, j + 4, xi, yi, zi, eps2);
                let fa = a.forces(mi);
                let fb = b.forces(mi);
                axi = _mm256_fmadd_pd(fa.0, a.dx, axi);
                ayi = _mm256_fmadd_pd(fa.0, a.dy, ayi);
                azi = _mm256_fmadd_pd(fa.0, a.dz, azi);
                poti = _mm256_fmadd_pd(a.mj, a.inv_r, poti);
                axi = _mm256_fmadd_pd(fb.0, b.dx, axi);
                ayi = _mm256_fmadd_pd(fb.0, b.dy, ayi);
                azi = _mm256_fmadd_pd(fb.0, b.dz, azi);
                poti = _mm256_fmadd_pd(b.mj, b.inv_r, poti);
                sub4(&mut out.ax, j, fa.1, a.dx);
                sub4(&mut out.ay, j, fa.1, a.dy);
                sub4(&mut out.az, j, fa.1, a.dz);
                sub4(&mut out.ax, j + 4, fb.1, b.dx);
                sub4(&mut out.ay, j + 4, fb.1, b.dy);
                sub4(&mut out.az, j + 4, fb.1, b.dz);
                j += 8;
            }
            if j + 4 <= n {
                let a = geometry(&src, j, xi, yi, zi, eps2);
                let (fj, fi) = a.forces(mi);
                axi = _mm256_fmadd_pd(fj, a.dx, axi);
                ayi = _mm256_fmadd_pd(fj, a.dy, ayi);
                azi = _mm256_fmadd_pd(fj, a.dz, azi);
                poti = _mm256_fmadd_pd(a.mj, a.inv_r, poti);
                sub4(&mut out.ax, j, fi, a.dx);
                sub4(&mut out.ay, j, fi, a.dy);
                sub4(&mut out.az, j, fi, a.dz);
                j += 4;
            }
            potential -= finish_row(&src, i, j, [axi, ayi, azi, poti], out);
        }
        potential
    }

    /// The rest of row i from source j on, one lane at a time, added to the
    /// row's vector sums `acc` (x, y, z, potential); the row's sums go into
    /// `out`, and its share of W (m_i Σ m_j / r) is returned. Shared with the
    /// AVX-512 kernel, so both end each row alike.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub(in crate::physics::forces) fn finish_row(
        src: &Sources,
        i: usize,
        j: usize,
        acc: [__m256d; 4],
        out: &mut Sinks,
    ) -> f64 {
        let n = src.x.len();
        let (mut sx, mut sy, mut sz, mut sp) =
            (hsum(acc[0]), hsum(acc[1]), hsum(acc[2]), hsum(acc[3]));
        let (xi, yi, zi, mi) = (src.x[i], src.y[i], src.z[i], src.m[i]);
        for j in j..n {
            let (dx, dy, dz) = (src.x[j] - xi, src.y[j] - yi, src.z[j] - zi);
            let r2 = dz.mul_add(dz, dy.mul_add(dy, dx.mul_add(dx, src.eps2)));
            let inv_r = 1.0 / r2.sqrt();
            let inv_r3 = inv_r * inv_r * inv_r;
            let (fj, fi) = (src.m[j] * inv_r3, mi * inv_r3);
            sx += fj * dx;
            sy += fj * dy;
            sz += fj * dz;
            sp += src.m[j] * inv_r;
            out.ax[j] -= fi * dx;
            out.ay[j] -= fi * dy;
            out.az[j] -= fi * dz;
        }
        out.ax[i] += sx;
        out.ay[i] += sy;
        out.az[i] += sz;
        mi * sp
    }

    /// Lanes j … j + 3 of `s`. A typed copy of a `[f64; 4]` (one unaligned
    /// vector load) rather than `_mm256_loadu_pd`, whose byte copy carries
    /// run-time precondition checks and a stack round trip in builds with
    /// debug assertions (measured: 12 ns a pair instead of 2.6).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub(in crate::physics::forces) fn load4(s: &[f64], j: usize) -> __m256d {
        let lanes: [f64; 4] = *<&[f64; 4]>::try_from(&s[j..j + 4]).expect("four lanes");
        // SAFETY: [f64; 4] and __m256d have the same size and any bits are valid.
        unsafe { std::mem::transmute::<[f64; 4], __m256d>(lanes) }
    }

    /// s[j … j + 3] −= f d (typed copies, as [`load4`]).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub(in crate::physics::forces) fn sub4(s: &mut [f64], j: usize, f: __m256d, d: __m256d) {
        let v = _mm256_fnmadd_pd(f, d, load4(s, j));
        // SAFETY: as in load4.
        let lanes = unsafe { std::mem::transmute::<__m256d, [f64; 4]>(v) };
        *<&mut [f64; 4]>::try_from(&mut s[j..j + 4]).expect("four lanes") = lanes;
    }

    /// Four pairs (i, j … j + 3): separations, m_j and 1/r.
    struct Chunk {
        dx: __m256d,
        dy: __m256d,
        dz: __m256d,
        mj: __m256d,
        inv_r: __m256d,
    }

    impl Chunk {
        /// (m_j / r³, m_i / r³): the factors of d in a_i and a_j.
        #[inline]
        #[target_feature(enable = "avx2,fma")]
        fn forces(&self, mi: __m256d) -> (__m256d, __m256d) {
            let inv_r3 = _mm256_mul_pd(_mm256_mul_pd(self.inv_r, self.inv_r), self.inv_r);
            (_mm256_mul_pd(self.mj, inv_r3), _mm256_mul_pd(mi, inv_r3))
        }
    }

    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn geometry(
        src: &Sources,
        j: usize,
        xi: __m256d,
        yi: __m256d,
        zi: __m256d,
        eps2: __m256d,
    ) -> Chunk {
        let dx = _mm256_sub_pd(load4(src.x, j), xi);
        let dy = _mm256_sub_pd(load4(src.y, j), yi);
        let dz = _mm256_sub_pd(load4(src.z, j), zi);
        let r2 = _mm256_fmadd_pd(
            dz,
            dz,
            _mm256_fmadd_pd(dy, dy, _mm256_fmadd_pd(dx, dx, eps2)),
        );
        Chunk {
            dx,
            dy,
            dz,
            mj: load4(src.m, j),
            inv_r: rsqrt(r2),
        }
    }

    /// 1/√r², four lanes, to double-precision round-off (module docs).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub(in crate::physics::forces) fn rsqrt(r2: __m256d) -> __m256d {
        let r2s = _mm256_cvtpd_ps(r2);
        let y0 = _mm_rsqrt_ps(r2s);
        // Newton in single precision: y (3/2 − r²y²/2).
        let half_r2 = _mm_mul_ps(r2s, _mm_set1_ps(0.5));
        let y1 = _mm_mul_ps(
            y0,
            _mm_fnmadd_ps(half_r2, _mm_mul_ps(y0, y0), _mm_set1_ps(1.5)),
        );
        // Householder, third order, in double: y (1 + e (1/2 + 3e/8)).
        let y = _mm256_cvtps_pd(y1);
        let e = _mm256_fnmadd_pd(r2, _mm256_mul_pd(y, y), _mm256_set1_pd(1.0));
        let p = _mm256_fmadd_pd(e, _mm256_set1_pd(0.375), _mm256_set1_pd(0.5));
        _mm256_fmadd_pd(y, _mm256_mul_pd(e, p), y)
    }

    /// The sum of four lanes.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub(in crate::physics::forces) fn hsum(v: __m256d) -> f64 {
        let lo = _mm256_castpd256_pd128(v);
        let hi = _mm256_extractf128_pd::<1>(v);
        let s = _mm_add_pd(lo, hi);
        _mm_cvtsd_f64(_mm_add_sd(s, _mm_unpackhi_pd(s, s)))
    }
}
