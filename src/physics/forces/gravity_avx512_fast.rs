//! The fast AVX-512 pair kernel: eight sources a 512-bit vector with its
//! own rounding, at the limit of this loop on the CPU (within a few per cent
//! of `../shared/peer/nbk.c`'s best symmetric f64 variant, measured by
//! `larson bench forces`; docs/speed-and-accuracy.md).
//!
//! What makes it faster than [`super::gravity_avx512`], which reproduces the
//! AVX2 kernel's bits:
//! - 1/√r² from the double-precision estimate `vrsqrt14pd` (relative error
//!   below 2⁻¹⁴), a Newton step (2⁻²⁸) and a third-order step on the
//!   residual (about an ulp), all in double precision, instead of a round
//!   trip through single precision;
//! - a row's own sums in eight-lane accumulators, reduced once per row;
//! - the row's tail in one masked pass instead of a four-lane chunk and
//!   scalar lanes.
//!
//! So its results differ from the AVX2 kernel's in the last bits (tested to
//! 1e-12 against the scalar reference), and a chaotic run with it diverges
//! from an AVX2 machine's; `--kernel avx2` (or `avx512`) reproduces those.

use super::gravity::{scalar_rows, Sinks, Sources};

/// Whether the CPU runs AVX-512F.
pub fn available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("fma")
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
            // SAFETY: the CPU supports avx512f and fma (checked above).
            return unsafe { x86::rows(src, range, out) };
        }
    }
    scalar_rows(src, range, out)
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::*;

    use super::{Sinks, Sources};

    /// Eight sources from `j` (lanes past `n` masked off): the factors of the
    /// separation in a_i and a_j, the separations, and m_j / r.
    struct Pairs {
        dx: __m512d,
        dy: __m512d,
        dz: __m512d,
        fj: __m512d,
        fi: __m512d,
        pot: __m512d,
    }

    /// # Safety
    /// The CPU must support AVX-512F and FMA; `j < n` where n is the length
    /// of every source slice (masked lanes are never read or written).
    #[inline]
    #[target_feature(enable = "avx512f,fma")]
    unsafe fn pairs(
        src: &Sources,
        j: usize,
        k: __mmask8,
        (xi, yi, zi, mi): (__m512d, __m512d, __m512d, __m512d),
        eps2: __m512d,
    ) -> Pairs {
        // SAFETY: lanes j … j + 7 that `k` keeps are inside the slices; the
        // masked-off lanes are not accessed (AVX-512 masked loads do not fault).
        let (xj, yj, zj, mj) = unsafe {
            (
                _mm512_maskz_loadu_pd(k, src.x.as_ptr().add(j)),
                _mm512_maskz_loadu_pd(k, src.y.as_ptr().add(j)),
                _mm512_maskz_loadu_pd(k, src.z.as_ptr().add(j)),
                _mm512_maskz_loadu_pd(k, src.m.as_ptr().add(j)),
            )
        };
        let dx = _mm512_sub_pd(xj, xi);
        let dy = _mm512_sub_pd(yj, yi);
        let dz = _mm512_sub_pd(zj, zi);
        let r2 = _mm512_fmadd_pd(
            dz,
            dz,
            _mm512_fmadd_pd(dy, dy, _mm512_fmadd_pd(dx, dx, eps2)),
        );
        // 1/√r²: the 14-bit estimate, a Newton step y ← y (3 − r² y²)/2 (28
        // bits), then a third-order step on the residual e = 1 − r² y²,
        // y ← y + y e (1/2 + 3e/8), whose rounding is that of one fused
        // add: within about an ulp, against two or three for a second
        // Newton step (which an IAS15 run's energy error shows).
        let half = _mm512_mul_pd(r2, _mm512_set1_pd(0.5));
        let y0 = _mm512_rsqrt14_pd(r2);
        let y1 = _mm512_mul_pd(
            y0,
            _mm512_fnmadd_pd(half, _mm512_mul_pd(y0, y0), _mm512_set1_pd(1.5)),
        );
        let e = _mm512_fnmadd_pd(r2, _mm512_mul_pd(y1, y1), _mm512_set1_pd(1.0));
        let p = _mm512_fmadd_pd(e, _mm512_set1_pd(0.375), _mm512_set1_pd(0.5));
        let y = _mm512_fmadd_pd(y1, _mm512_mul_pd(e, p), y1);
        let inv_r3 = _mm512_mul_pd(_mm512_mul_pd(y, y), y);
        // Masked lanes are zero whatever r² was (a zero r² gives ∞ · 0).
        Pairs {
            dx,
            dy,
            dz,
            fj: _mm512_maskz_mul_pd(k, mj, inv_r3),
            fi: _mm512_maskz_mul_pd(k, mi, inv_r3),
            pot: _mm512_maskz_mul_pd(k, mj, y),
        }
    }

    /// s[j … j + 7] −= f d, a whole aligned line (f is zero in masked lanes,
    /// so they keep their values): unmasked, so the next row's load of the
    /// line is forwarded from this store (a masked store is not).
    ///
    /// # Safety
    /// `s` is 64-byte aligned and valid for j + 8 elements, j a multiple of 8.
    #[inline]
    #[target_feature(enable = "avx512f,fma")]
    unsafe fn sub(s: *mut f64, j: usize, f: __m512d, d: __m512d) {
        // SAFETY: the caller's contract.
        unsafe {
            let p = s.add(j);
            _mm512_store_pd(p, _mm512_fnmadd_pd(f, d, _mm512_load_pd(p)));
        }
    }

    /// Eight pairs into the row's sums (`acc`: a_x, a_y, a_z, m_j / r) and
    /// into the sources' sinks at line `j`.
    ///
    /// # Safety
    /// As [`sub`], for each of the three sinks.
    #[inline]
    #[target_feature(enable = "avx512f,fma")]
    unsafe fn apply(
        p: &Pairs,
        j: usize,
        acc: &mut [__m512d; 4],
        (px, py, pz): (*mut f64, *mut f64, *mut f64),
    ) {
        acc[0] = _mm512_fmadd_pd(p.fj, p.dx, acc[0]);
        acc[1] = _mm512_fmadd_pd(p.fj, p.dy, acc[1]);
        acc[2] = _mm512_fmadd_pd(p.fj, p.dz, acc[2]);
        acc[3] = _mm512_add_pd(acc[3], p.pot);
        // SAFETY: the caller's contract.
        unsafe {
            sub(px, j, p.fi, p.dx);
            sub(py, j, p.fi, p.dy);
            sub(pz, j, p.fi, p.dz);
        }
    }

    /// The rows: sources j from i + 1, sixteen a pass in two interleaved
    /// chains, the head and tail masked.
    ///
    /// # Safety
    /// The CPU must support AVX-512F and FMA.
    #[target_feature(enable = "avx512f,fma")]
    pub unsafe fn rows(src: Sources, range: std::ops::Range<usize>, out: &mut Sinks) -> f64 {
        let n = src.x.len();
        assert!(src.y.len() == n && src.z.len() == n && src.m.len() == n);
        assert!(out.ax.len() == n && out.ay.len() == n && out.az.len() == n);
        assert!(range.end <= n);
        let eps2 = _mm512_set1_pd(src.eps2);
        // The sinks padded to whole 64-byte lines (see [`sub`]).
        let sinks = (
            out.ax.padded_mut_ptr(),
            out.ay.padded_mut_ptr(),
            out.az.padded_mut_ptr(),
        );
        let mut potential = 0.0;
        for i in range {
            let bi = (
                _mm512_set1_pd(src.x[i]),
                _mm512_set1_pd(src.y[i]),
                _mm512_set1_pd(src.z[i]),
                _mm512_set1_pd(src.m[i]),
            );
            // The row's sums: a_x, a_y, a_z and m_j / r.
            let mut acc = [_mm512_setzero_pd(); 4];
            // j from i + 1, in vectors at multiples of eight (the head masked):
            // every row then loads and stores the sinks at the same offsets,
            // so a row's loads meet the previous row's stores whole.
            let mut j = (i + 1) & !7;
            let mut head: __mmask8 = 0xff << ((i + 1) - j);
            while j < n {
                let left = n - j;
                let ka: __mmask8 = head & if left >= 8 { 0xff } else { (1u8 << left) - 1 };
                head = 0xff;
                // SAFETY: j < n and the masks keep source lanes below n only;
                // j is a multiple of 8, so the sinks' line at j (and at j + 8
                // when more than 8 lanes are left) lies within their padding.
                unsafe {
                    if left > 8 {
                        let kb: __mmask8 = if left >= 16 {
                            0xff
                        } else {
                            (1u8 << (left - 8)) - 1
                        };
                        let a = pairs(&src, j, ka, bi, eps2);
                        let b = pairs(&src, j + 8, kb, bi, eps2);
                        apply(&a, j, &mut acc, sinks);
                        apply(&b, j + 8, &mut acc, sinks);
                        j += 16;
                    } else {
                        let a = pairs(&src, j, ka, bi, eps2);
                        apply(&a, j, &mut acc, sinks);
                        j += 8;
                    }
                }
            }
            out.ax[i] += _mm512_reduce_add_pd(acc[0]);
            out.ay[i] += _mm512_reduce_add_pd(acc[1]);
            out.az[i] += _mm512_reduce_add_pd(acc[2]);
            potential -= src.m[i] * _mm512_reduce_add_pd(acc[3]);
        }
        potential
    }
}
