//! The fast AVX-512 pair kernel: eight sources a 512-bit vector with its
//! own rounding, at the limit of this loop on the CPU (within a few per cent
//! of the best symmetric f64 variant of a hand-written C pair loop, measured by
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
//!   scalar lanes;
//! - two rows a pass over aligned lines, so each line of the sinks is loaded
//!   and stored once for both (the same sums in the same order as one row a
//!   pass, tested to the bit); `larson bench forces` measures it, and the
//!   figures are in docs/speed-and-accuracy.md.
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
            return unsafe { x86::rows::<true>(src, range, out) };
        }
    }
    scalar_rows(src, range, out)
}

/// [`rows`] without the potential (returns 0): the same accelerations, bit
/// for bit, two operations a pair fewer. For evaluations whose W nothing
/// reads (IAS15's nodes, RK4's inner stages).
pub(crate) fn force_rows(src: Sources, range: std::ops::Range<usize>, out: &mut Sinks) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        if available() {
            // SAFETY: the CPU supports avx512f and fma (checked above).
            return unsafe { x86::rows::<false>(src, range, out) };
        }
    }
    scalar_rows(src, range, out);
    0.0
}

#[cfg(target_arch = "x86_64")]
pub(super) mod x86 {
    use std::arch::x86_64::*;

    use super::{Sinks, Sources};

    /// Eight sources from `j` (lanes past `n` masked off): the factors of the
    /// separation in a_i and a_j, the separations, and m_j / r.
    pub(in crate::physics::forces) struct Pairs {
        pub(in crate::physics::forces) dx: __m512d,
        pub(in crate::physics::forces) dy: __m512d,
        pub(in crate::physics::forces) dz: __m512d,
        pub(in crate::physics::forces) fj: __m512d,
        fi: __m512d,
        pot: __m512d,
    }

    /// # Safety
    /// The CPU must support AVX-512F and FMA; `j < n` where n is the length
    /// of every source slice (masked lanes are never read or written).
    #[inline]
    #[target_feature(enable = "avx512f,fma")]
    pub(in crate::physics::forces) unsafe fn pairs<const POT: bool>(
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
            pot: if POT {
                _mm512_maskz_mul_pd(k, mj, y)
            } else {
                _mm512_setzero_pd()
            },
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
    unsafe fn apply<const POT: bool>(
        p: &Pairs,
        j: usize,
        acc: &mut [__m512d; 4],
        (px, py, pz): (*mut f64, *mut f64, *mut f64),
    ) {
        row_sums::<POT>(p, acc);
        // SAFETY: the caller's contract.
        unsafe {
            sub(px, j, p.fi, p.dx);
            sub(py, j, p.fi, p.dy);
            sub(pz, j, p.fi, p.dz);
        }
    }

    /// Eight pairs into a row's own sums (`acc`: a_x, a_y, a_z and, with
    /// `POT`, m_j / r).
    #[inline]
    #[target_feature(enable = "avx512f,fma")]
    fn row_sums<const POT: bool>(p: &Pairs, acc: &mut [__m512d; 4]) {
        acc[0] = _mm512_fmadd_pd(p.fj, p.dx, acc[0]);
        acc[1] = _mm512_fmadd_pd(p.fj, p.dy, acc[1]);
        acc[2] = _mm512_fmadd_pd(p.fj, p.dz, acc[2]);
        if POT {
            acc[3] = _mm512_add_pd(acc[3], p.pot);
        }
    }

    /// The lanes of the line at `j` from `start` on and below `n`.
    #[inline]
    pub(in crate::physics::forces) fn lanes(j: usize, start: usize, n: usize) -> __mmask8 {
        let head: __mmask8 = if start <= j {
            0xff
        } else if start - j >= 8 {
            0
        } else {
            0xff << (start - j)
        };
        let left = n - j;
        head & if left >= 8 { 0xff } else { (1u8 << left) - 1 }
    }

    /// The rows, two at a time ([`two_rows`]; the last alone if the range
    /// holds an odd number).
    ///
    /// # Safety
    /// The CPU must support AVX-512F and FMA.
    #[target_feature(enable = "avx512f,fma")]
    pub unsafe fn rows<const POT: bool>(
        src: Sources,
        range: std::ops::Range<usize>,
        out: &mut Sinks,
    ) -> f64 {
        let n = src.x.len();
        assert!(src.y.len() == n && src.z.len() == n && src.m.len() == n);
        assert!(out.ax.len() == n && out.ay.len() == n && out.az.len() == n);
        assert!(range.end <= n);
        let mut potential = 0.0;
        let mut i = range.start;
        while i < range.end {
            let both = i + 1 < range.end;
            // SAFETY: the CPU supports AVX-512F and FMA (the caller's
            // contract); i (and i + 1 when both) are rows below n.
            unsafe { two_rows::<POT>(&src, i, both, out, &mut potential) };
            i += if both { 2 } else { 1 };
        }
        potential
    }

    /// Row i, and row k = i + 1 if `both`, their share of W taken from
    /// `potential` in row order, in one pass over the sources'
    /// lines from i + 1 (at multiples of eight, the heads masked): each line
    /// of the sinks is loaded once, takes row i's pairs and then row k's,
    /// and is stored once. Every sum takes its terms in the order of one row
    /// after the other (a sink at j takes row i's term, then row k's; a
    /// row's own sums go line by line), so the results are those of the
    /// rows one at a time, with half the sinks' loads and stores.
    ///
    /// # Safety
    /// The CPU must support AVX-512F and FMA; i < n, and i + 1 < n if `both`.
    #[inline]
    #[target_feature(enable = "avx512f,fma")]
    pub(super) unsafe fn two_rows<const POT: bool>(
        src: &Sources,
        i: usize,
        both: bool,
        out: &mut Sinks,
        potential: &mut f64,
    ) {
        let n = src.x.len();
        let eps2 = _mm512_set1_pd(src.eps2);
        // The sinks padded to whole 64-byte lines (see [`sub`]).
        let sinks = (
            out.ax.padded_mut_ptr(),
            out.ay.padded_mut_ptr(),
            out.az.padded_mut_ptr(),
        );
        let body = |b: usize| {
            (
                _mm512_set1_pd(src.x[b]),
                _mm512_set1_pd(src.y[b]),
                _mm512_set1_pd(src.z[b]),
                _mm512_set1_pd(src.m[b]),
            )
        };
        let k = i + 1;
        let (bi, bk) = (body(i), if both { body(k) } else { body(i) });
        // The rows' sums: a_x, a_y, a_z and m_j / r.
        let mut acc_i = [_mm512_setzero_pd(); 4];
        let mut acc_k = [_mm512_setzero_pd(); 4];
        let mut j = (i + 1) & !7;
        while j < n {
            let ki = lanes(j, i + 1, n);
            let kk = if both { lanes(j, k + 1, n) } else { 0 };
            // SAFETY: j < n and the masks keep source lanes below n only; j
            // is a multiple of 8, so the sinks' line at j lies within their
            // padding.
            unsafe {
                let a = pairs::<POT>(src, j, ki, bi, eps2);
                if kk == 0 {
                    apply::<POT>(&a, j, &mut acc_i, sinks);
                } else {
                    let b = pairs::<POT>(src, j, kk, bk, eps2);
                    apply2::<POT>(&a, &b, j, (&mut acc_i, &mut acc_k), sinks);
                }
            }
            j += 8;
        }
        for (row, acc) in [(i, &acc_i), (k, &acc_k)]
            .into_iter()
            .take(1 + both as usize)
        {
            out.ax[row] += _mm512_reduce_add_pd(acc[0]);
            out.ay[row] += _mm512_reduce_add_pd(acc[1]);
            out.az[row] += _mm512_reduce_add_pd(acc[2]);
            if POT {
                *potential -= src.m[row] * _mm512_reduce_add_pd(acc[3]);
            }
        }
    }

    /// [`apply`] of two rows' pairs `a` and `b` on the line at `j`: each
    /// sink line loaded once, `a`'s term taken before `b`'s, stored once.
    ///
    /// # Safety
    /// As [`sub`], for each of the three sinks.
    #[inline]
    #[target_feature(enable = "avx512f,fma")]
    unsafe fn apply2<const POT: bool>(
        a: &Pairs,
        b: &Pairs,
        j: usize,
        (acc_a, acc_b): (&mut [__m512d; 4], &mut [__m512d; 4]),
        (px, py, pz): (*mut f64, *mut f64, *mut f64),
    ) {
        row_sums::<POT>(a, acc_a);
        row_sums::<POT>(b, acc_b);
        // SAFETY: the caller's contract.
        unsafe {
            for (s, da, db) in [(px, a.dx, b.dx), (py, a.dy, b.dy), (pz, a.dz, b.dz)] {
                let line = s.add(j);
                let v = _mm512_fnmadd_pd(a.fi, da, _mm512_load_pd(line));
                _mm512_store_pd(line, _mm512_fnmadd_pd(b.fi, db, v));
            }
        }
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::physics::forces::gravity::Sinks;

    /// `n` bodies of a seeded cloud, some of them at the same place.
    fn cloud(n: usize, seed: u64) -> [Vec<f64>; 4] {
        let mut s = seed;
        let mut next = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut c: [Vec<f64>; 4] = Default::default();
        for b in 0..n {
            let p = if b % 7 == 3 && b > 0 {
                [c[0][b - 1], c[1][b - 1], c[2][b - 1]]
            } else {
                [next() - 0.5, next() - 0.5, next() - 0.5]
            };
            for (v, x) in c.iter_mut().zip(p) {
                v.push(x);
            }
            c[3].push(0.5 + next());
        }
        c
    }

    fn sinks(n: usize) -> Sinks {
        let mut s = Sinks::default();
        for v in [&mut s.ax, &mut s.ay, &mut s.az] {
            v.resize(n, 0.0);
        }
        s
    }

    /// Two rows a pass give every sum, bit for bit, that one row a pass
    /// gives (the same terms in the same order), over whole and partial
    /// ranges of rows (the parallel blocks' ranges), odd and even, with and
    /// without softening. Without AVX-512 there is nothing to compare.
    #[test]
    fn two_rows_a_pass_are_one_row_a_pass_bit_for_bit() {
        if !available() {
            return;
        }
        let mut compared = 0;
        for n in [1usize, 2, 3, 7, 8, 9, 10, 15, 16, 17, 40, 150, 333, 1000] {
            let [x, y, z, m] = cloud(n, n as u64);
            for eps2 in [0.0, 1e-4] {
                let src = Sources {
                    x: &x,
                    y: &y,
                    z: &z,
                    m: &m,
                    eps2,
                };
                for range in [0..n, 1..n, 0..n / 2, n / 3..n, n / 2..n / 2 + 1] {
                    let (mut pairs, mut single) = (sinks(n), sinks(n));
                    // SAFETY: the CPU runs AVX-512F and FMA (checked above).
                    let w_pairs = unsafe { x86::rows::<true>(src, range.clone(), &mut pairs) };
                    let mut w_single = 0.0;
                    for i in range.clone() {
                        // SAFETY: as above; i < n.
                        unsafe {
                            x86::two_rows::<true>(&src, i, false, &mut single, &mut w_single)
                        };
                    }
                    assert!(
                        w_pairs.to_bits() == w_single.to_bits()
                            || (w_pairs.is_nan() && w_single.is_nan()),
                        "n {n}, {range:?}"
                    );
                    for (a, b) in [
                        (&pairs.ax, &single.ax),
                        (&pairs.ay, &single.ay),
                        (&pairs.az, &single.az),
                    ] {
                        // Bits, NaNs as one (coincident bodies without
                        // softening: which NaN comes out is not a result).
                        let bits = |v: &[f64]| {
                            v.iter()
                                .map(|x| if x.is_nan() { u64::MAX } else { x.to_bits() })
                                .collect::<Vec<_>>()
                        };
                        assert_eq!(bits(a), bits(b), "n {n}, {range:?}, eps² {eps2}");
                    }
                    compared += 1;
                }
            }
        }
        assert_eq!(compared, 14 * 2 * 5);
    }
}
