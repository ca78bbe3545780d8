//! The paper's neighbour rule at k = 1, every body's nearest other: the
//! brute force of [`super::neighbours`] below its tree's
//! [`super::neighbours::TREE_MIN_N`], vectorised.
//!
//! The scalar path, the reference, is one symmetric pass over the pairs
//! i < j: each body meets its candidates in ascending index (the rows before
//! it update it as a column, then its own row), and a strictly smaller
//! distance² replaces the best, so a tie keeps the lowest index. The vector
//! paths scan every body's whole row instead (twice the pairs, but no stores
//! into other bodies' bests, whose store-to-load forwarding across
//! overlapping rows stalled the symmetric vector pass): the minimum is kept
//! per lane (ascending j within a lane, strict <, the body itself masked
//! out) and reduced to the smallest distance², ties to the lowest index.
//! Each pair's distance² is computed as `glam`'s `distance_squared` does,
//! ((Δx² + Δy²) + Δz²), rounded after every operation and without fused
//! multiply-adds; xᵢ − xⱼ is exactly −(xⱼ − xᵢ), so a row and a column see
//! the same bits. So every path finds the same nearest neighbour and
//! distance for every body (`tests/neighbours.rs` holds them to every bit on
//! random, clumped and lattice sets, ties everywhere).

/// A path of the pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Path {
    /// One pair at a time: the reference.
    Scalar,
    /// Four pairs a 256-bit vector (AVX2).
    Avx2,
    /// Eight pairs a 512-bit vector (AVX-512F).
    Avx512,
}

impl Path {
    /// The fastest path this CPU runs.
    pub fn best() -> Path {
        if Path::Avx512.available() {
            Path::Avx512
        } else if Path::Avx2.available() {
            Path::Avx2
        } else {
            Path::Scalar
        }
    }

    /// Whether this CPU runs the path.
    pub fn available(self) -> bool {
        match self {
            Path::Scalar => true,
            #[cfg(target_arch = "x86_64")]
            Path::Avx2 => std::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Path::Avx512 => std::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }
}

/// Every body's nearest other body by `path` (or the scalar pass where the
/// CPU lacks it): on return `best_d2[i]` is the smallest distance² of body i
/// to any other and `best_j[i]` that body's index (the lowest of a tie);
/// `f64::INFINITY` and `u64::MAX` when no distance² is finite and smaller
/// than infinity (NaN or infinite positions). All slices have one entry a body.
pub fn nearest(
    path: Path,
    x: &[f64],
    y: &[f64],
    z: &[f64],
    best_d2: &mut [f64],
    best_j: &mut [u64],
) {
    let n = x.len();
    assert!(y.len() == n && z.len() == n && best_d2.len() == n && best_j.len() == n);
    best_d2.fill(f64::INFINITY);
    best_j.fill(u64::MAX);
    #[cfg(target_arch = "x86_64")]
    {
        if path == Path::Avx512 && path.available() {
            // SAFETY: the CPU supports AVX-512F (checked); the slices have n entries.
            unsafe { x86::nearest_avx512(x, y, z, best_d2, best_j) };
            return;
        }
        if path == Path::Avx2 && path.available() {
            // SAFETY: the CPU supports AVX2 (checked); the slices have n entries.
            unsafe { x86::nearest_avx2(x, y, z, best_d2, best_j) };
            return;
        }
    }
    let _ = path;
    for i in 0..n {
        row_scalar(i, i + 1, x, y, z, best_d2, best_j);
    }
}

/// Row i against columns `from..n`, one pair at a time, after whatever the
/// vector part of the row found (already in `best_d2[i]`, `best_j[i]`, all
/// of lower index than `from`).
#[inline]
fn row_scalar(
    i: usize,
    from: usize,
    x: &[f64],
    y: &[f64],
    z: &[f64],
    best_d2: &mut [f64],
    best_j: &mut [u64],
) {
    let (xi, yi, zi) = (x[i], y[i], z[i]);
    let (mut bi, mut bj) = (best_d2[i], best_j[i]);
    for j in from..x.len() {
        let (dx, dy, dz) = (xi - x[j], yi - y[j], zi - z[j]);
        let d2 = dx * dx + dy * dy + dz * dz;
        if d2 < bi {
            (bi, bj) = (d2, j as u64);
        }
        if d2 < best_d2[j] {
            best_d2[j] = d2;
            best_j[j] = i as u64;
        }
    }
    best_d2[i] = bi;
    best_j[i] = bj;
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::*;

    /// # Safety
    /// The CPU must support AVX-512F; all slices have the same length.
    #[target_feature(enable = "avx512f")]
    pub unsafe fn nearest_avx512(
        x: &[f64],
        y: &[f64],
        z: &[f64],
        best_d2: &mut [f64],
        best_j: &mut [u64],
    ) {
        let n = x.len();
        const L: usize = 8;
        let lane = _mm512_set_epi64(7, 6, 5, 4, 3, 2, 1, 0);
        let inf = _mm512_set1_pd(f64::INFINITY);
        for i in 0..n {
            let (xi, yi, zi) = (
                _mm512_set1_pd(x[i]),
                _mm512_set1_pd(y[i]),
                _mm512_set1_pd(z[i]),
            );
            let iv = _mm512_set1_epi64(i as i64);
            // One block: the distance² of lanes j … j + 7 and which of them
            // are candidates (not the body itself, not past n).
            let block = |j: usize, live: __mmask8| {
                // SAFETY: only the `live` lanes, all below n, are read.
                let (dx, dy, dz) = unsafe {
                    (
                        _mm512_sub_pd(xi, _mm512_maskz_loadu_pd(live, x.as_ptr().add(j))),
                        _mm512_sub_pd(yi, _mm512_maskz_loadu_pd(live, y.as_ptr().add(j))),
                        _mm512_sub_pd(zi, _mm512_maskz_loadu_pd(live, z.as_ptr().add(j))),
                    )
                };
                let d2 = _mm512_add_pd(
                    _mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)),
                    _mm512_mul_pd(dz, dz),
                );
                let jv = _mm512_add_epi64(_mm512_set1_epi64(j as i64), lane);
                (d2, jv, live & !_mm512_cmpeq_epi64_mask(jv, iv))
            };
            // Each lane keeps its smallest distance² (ascending j, strict <).
            let keep = |(vmin, vidx): &mut (__m512d, __m512i), (d2, jv, c)| {
                let row = _mm512_mask_cmp_pd_mask::<_CMP_LT_OQ>(c, d2, *vmin);
                *vmin = _mm512_mask_blend_pd(row, *vmin, d2);
                *vidx = _mm512_mask_blend_epi64(row, *vidx, jv);
            };
            // Two accumulators over alternate blocks, so a block's
            // compare-and-blend does not wait for the one before it.
            let none = (inf, _mm512_set1_epi64(-1));
            let (mut a, mut b) = (none, none);
            let mut j = 0;
            while j + 2 * L <= n {
                keep(&mut a, block(j, 0xff));
                keep(&mut b, block(j + L, 0xff));
                j += 2 * L;
            }
            while j < n {
                // The last block is masked: lanes past n read nothing.
                let live: __mmask8 = if n - j >= L {
                    0xff
                } else {
                    (1u8 << (n - j)) - 1
                };
                keep(&mut a, block(j, live));
                j += L;
            }
            // Lane by lane, b's entry where it is smaller, or equal with a
            // lower index: each lane then holds its lowest-index minimum.
            let take = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(b.0, a.0)
                | (_mm512_cmp_pd_mask::<_CMP_EQ_OQ>(b.0, a.0) & _mm512_cmplt_epu64_mask(b.1, a.1));
            let vmin = _mm512_mask_blend_pd(take, a.0, b.0);
            let vidx = _mm512_mask_blend_epi64(take, a.1, b.1);
            // The smallest distance², then the lowest index among the lanes
            // that hold it (each lane holds its own lowest). A lane that
            // found nothing holds (∞, u64::MAX), so no candidate gives that.
            let md = _mm512_reduce_min_pd(vmin);
            let at = _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(vmin, _mm512_set1_pd(md));
            best_d2[i] = md;
            best_j[i] = _mm512_mask_reduce_min_epu64(at, vidx);
        }
    }

    /// # Safety
    /// The CPU must support AVX2; all slices have the same length.
    #[target_feature(enable = "avx2")]
    pub unsafe fn nearest_avx2(
        x: &[f64],
        y: &[f64],
        z: &[f64],
        best_d2: &mut [f64],
        best_j: &mut [u64],
    ) {
        let n = x.len();
        const L: usize = 4;
        let blocks = n / L;
        let lane = _mm256_set_epi64x(3, 2, 1, 0);
        let inf = _mm256_set1_pd(f64::INFINITY);
        for i in 0..n {
            let (xi, yi, zi) = (
                _mm256_set1_pd(x[i]),
                _mm256_set1_pd(y[i]),
                _mm256_set1_pd(z[i]),
            );
            let iv = _mm256_set1_epi64x(i as i64);
            let mut vmin = inf;
            let mut vidx = _mm256_set1_epi64x(-1);
            for b in 0..blocks {
                let j = b * L;
                // SAFETY: j + L <= n, and every slice has n entries.
                let (dx, dy, dz) = unsafe {
                    (
                        _mm256_sub_pd(xi, _mm256_loadu_pd(x.as_ptr().add(j))),
                        _mm256_sub_pd(yi, _mm256_loadu_pd(y.as_ptr().add(j))),
                        _mm256_sub_pd(zi, _mm256_loadu_pd(z.as_ptr().add(j))),
                    )
                };
                let d2 = _mm256_add_pd(
                    _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                    _mm256_mul_pd(dz, dz),
                );
                let jv = _mm256_add_epi64(_mm256_set1_epi64x(j as i64), lane);
                // The body itself is no candidate.
                let own = _mm256_castsi256_pd(_mm256_cmpeq_epi64(jv, iv));
                let d2 = _mm256_blendv_pd(d2, inf, own);
                let row = _mm256_cmp_pd::<_CMP_LT_OQ>(d2, vmin);
                vmin = _mm256_blendv_pd(vmin, d2, row);
                vidx = _mm256_castpd_si256(_mm256_blendv_pd(
                    _mm256_castsi256_pd(vidx),
                    _mm256_castsi256_pd(jv),
                    row,
                ));
            }
            let mut d = [0.0f64; L];
            let mut k = [0u64; L];
            // SAFETY: the arrays hold L lanes.
            unsafe {
                _mm256_storeu_pd(d.as_mut_ptr(), vmin);
                _mm256_storeu_si256(k.as_mut_ptr().cast(), vidx);
            }
            let best = reduce(&d, &k);
            (best_d2[i], best_j[i]) = tail(i, blocks * L, best, x, y, z);
        }
    }

    /// Body i against the bodies `from..n` one at a time, after the vector
    /// part's best (all of lower index): a strictly smaller distance² wins.
    #[inline]
    fn tail(
        i: usize,
        from: usize,
        (mut bd, mut bj): (f64, u64),
        x: &[f64],
        y: &[f64],
        z: &[f64],
    ) -> (f64, u64) {
        for j in (from..x.len()).filter(|&j| j != i) {
            let (dx, dy, dz) = (x[i] - x[j], y[i] - y[j], z[i] - z[j]);
            let d2 = dx * dx + dy * dy + dz * dz;
            if d2 < bd {
                (bd, bj) = (d2, j as u64);
            }
        }
        (bd, bj)
    }

    /// A row's lane minima reduced: the smallest distance², ties to the
    /// lowest index (each lane holds its own lowest); (∞, u64::MAX) if none.
    #[inline]
    fn reduce(d: &[f64], k: &[u64]) -> (f64, u64) {
        let (mut md, mut mk) = (f64::INFINITY, u64::MAX);
        for (&dl, &kl) in d.iter().zip(k) {
            if dl < md || (dl == md && kl < mk) {
                (md, mk) = (dl, kl);
            }
        }
        (md, mk)
    }
}
