//! The dense inner loops of the right-hand side, with AVX2 + FMA versions chosen at run time.
//!
//! # Why
//! Most of a right-hand side of [`crate::model::Model`] is three dense products over
//! the rail seats: the rail motion at the seats (Φ q for the displacements and velocities of
//! both rails, [`row_dots`]), the rails' modal pad loads (Φᵀ R, [`accumulate_rows`]) and, with
//! the static correction, A⁻¹ p on the pad forces ([`row_dots`] again). The crate is built for
//! baseline x86-64 (SSE2; CI and users' machines differ, so no `target-cpu=native`), where
//! these loops run at about a quarter of what AVX2 + FMA give. So each kernel has a portable
//! version (4-lane accumulators the compiler vectorises with SSE2) and, on x86-64, an
//! `#[target_feature(enable = "avx2,fma")]` version used when the CPU has both
//! ([`simd_enabled`]; [`force_portable`] switches it off, for comparisons).
//!
//! # Same sums, to rounding
//! Both versions add the same products in the same order, with the same 4-lane split of a
//! dot product (element m in lane m mod 4, as if zero-padded to a multiple of 4, the lanes then
//! summed as (l₀ + l₁) + (l₂ + l₃)); the AVX2 version fuses each multiply–add (FMA), so the two
//! agree to a rounding per term, not bit for bit (the tests check that).

use std::sync::atomic::{AtomicU8, Ordering};

/// 0: not yet decided; 1: AVX2 + FMA; 2: portable.
static MODE: AtomicU8 = AtomicU8::new(0);

/// Whether the AVX2 + FMA kernels are in use: the CPU has both and [`force_portable`] is off.
pub fn simd_enabled() -> bool {
    match MODE.load(Ordering::Relaxed) {
        1 => true,
        2 => false,
        _ => {
            let on = cpu_has_avx2_fma();
            MODE.store(if on { 1 } else { 2 }, Ordering::Relaxed);
            on
        }
    }
}

/// Use the portable kernels even on a CPU with AVX2 + FMA (`true`), or pick by the CPU again
/// (`false`). Process-wide; meant for benchmarks and tests that compare the two.
pub fn force_portable(portable: bool) {
    let mode = if !portable && cpu_has_avx2_fma() {
        1
    } else {
        2
    };
    MODE.store(mode, Ordering::Relaxed);
}

fn cpu_has_avx2_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// `out[i][j] = row_i · v[j]` for the rows of the row-major matrix `mat` (`out.len()` rows of
/// `cols` values): K dot products per row in one pass over it.
///
/// # Panics
/// If `mat.len() != out.len() * cols` or a `v[j]` is not `cols` long.
pub fn row_dots<const K: usize>(mat: &[f64], cols: usize, v: [&[f64]; K], out: &mut [[f64; K]]) {
    row_dots_with(simd_enabled(), mat, cols, v, out);
}

/// a · b in four independent lanes, so that the loop vectorises (a strict left-to-right sum
/// cannot be reordered by the compiler); for vectors too short or too few for [`row_dots`].
///
/// # Panics
/// If `b` is shorter than `a`.
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    portable::dots(a, &[&b[..a.len()]])[0]
}

/// [`row_dots`] with the AVX2 version (`simd`, if the CPU has it) or the portable one.
fn row_dots_with<const K: usize>(
    simd: bool,
    mat: &[f64],
    cols: usize,
    v: [&[f64]; K],
    out: &mut [[f64; K]],
) {
    assert_eq!(mat.len(), out.len() * cols, "matrix size");
    assert!(v.iter().all(|x| x.len() == cols), "vector lengths");
    #[cfg(target_arch = "x86_64")]
    if simd && cpu_has_avx2_fma() {
        // SAFETY: the CPU has AVX2 and FMA (checked above); the lengths are checked above.
        unsafe { avx::row_dots(mat, cols, &v, out) };
        return;
    }
    portable::row_dots(mat, cols, &v, out);
}

/// `f[j] += Σ_i a[j][i] row_i` for the rows of the row-major matrix `mat` (`a[j].len()` rows
/// of `f[j].len()` values): f_j += matᵀ a_j, the rows taken in order.
///
/// # Panics
/// If the lengths do not fit: every `a[j]` has `rows` values, every `f[j]` `cols`, and
/// `mat.len() == rows * cols`.
pub fn accumulate_rows<const K: usize>(mat: &[f64], a: [&[f64]; K], f: [&mut [f64]; K]) {
    accumulate_rows_with(simd_enabled(), mat, a, f);
}

/// [`accumulate_rows`] with the AVX2 version (`simd`, if the CPU has it) or the portable one.
fn accumulate_rows_with<const K: usize>(
    simd: bool,
    mat: &[f64],
    a: [&[f64]; K],
    f: [&mut [f64]; K],
) {
    let rows = a.first().map_or(0, |x| x.len());
    let cols = f.first().map_or(0, |x| x.len());
    assert!(a.iter().all(|x| x.len() == rows), "weight lengths");
    assert!(f.iter().all(|x| x.len() == cols), "output lengths");
    assert_eq!(mat.len(), rows * cols, "matrix size");
    #[cfg(target_arch = "x86_64")]
    if simd && cpu_has_avx2_fma() {
        // SAFETY: the CPU has AVX2 and FMA (checked above); the lengths are checked above.
        unsafe { avx::accumulate_rows(mat, rows, cols, &a, f) };
        return;
    }
    portable::accumulate_rows(mat, cols, &a, f);
}

/// `out[i] = base[i] + h Σ_m a[m] v[m][i]` (the sum over m in order, then scaled and added), or
/// `h Σ_m a[m] v[m][i]` without a base: a Runge–Kutta stage or update, or a weighted sum
/// of table rows.
///
/// # Panics
/// If `base` or a `v[m]` is not `out.len()` long.
pub fn lincomb<const S: usize>(
    out: &mut [f64],
    base: Option<&[f64]>,
    h: f64,
    a: [f64; S],
    v: [&[f64]; S],
) {
    lincomb_with(simd_enabled(), out, base, h, a, v);
}

/// [`lincomb`] with the AVX2 version (`simd`, if the CPU has it) or the portable one.
fn lincomb_with<const S: usize>(
    simd: bool,
    out: &mut [f64],
    base: Option<&[f64]>,
    h: f64,
    a: [f64; S],
    v: [&[f64]; S],
) {
    let n = out.len();
    assert!(base.is_none_or(|b| b.len() == n), "base length");
    assert!(v.iter().all(|x| x.len() == n), "vector lengths");
    #[cfg(target_arch = "x86_64")]
    if simd && cpu_has_avx2_fma() && S > 0 {
        // SAFETY: the CPU has AVX2 and FMA (checked above); the lengths are checked above.
        unsafe { avx::lincomb(out, base, h, &a, &v) };
        return;
    }
    portable::lincomb(out, base, h, &a, &v);
}

/// The error sum of an embedded Runge–Kutta step: Σ_i (e_i / s_i)² with the error estimate
/// e_i = h Σ_m w_m k_{m,i} and the scale s_i = atol_i + rtol · max(|y_i|, |y_new_i|), summed
/// in four lanes (as [`row_dots`]). NaN in a k or in y_new gives NaN (or a finite sum with
/// the NaN's term left out of the scale, as `f64::max` does; the caller checks y_new).
///
/// # Panics
/// If a slice is not `y.len()` long.
pub fn error_sum<const S: usize>(
    h: f64,
    w: [f64; S],
    k: [&[f64]; S],
    y: &[f64],
    y_new: &[f64],
    atol: &[f64],
    rtol: f64,
) -> f64 {
    error_sum_with(simd_enabled(), h, w, k, [y, y_new, atol], rtol)
}

/// [`error_sum`] with the AVX2 version (`simd`, if the CPU has it) or the portable one;
/// `yya` = (y, y_new, atol).
fn error_sum_with<const S: usize>(
    simd: bool,
    h: f64,
    w: [f64; S],
    k: [&[f64]; S],
    yya: [&[f64]; 3],
    rtol: f64,
) -> f64 {
    let n = yya[0].len();
    assert!(k.iter().chain(&yya).all(|x| x.len() == n), "lengths");
    #[cfg(target_arch = "x86_64")]
    if simd && cpu_has_avx2_fma() && S > 0 {
        // SAFETY: the CPU has AVX2 and FMA (checked above); the lengths are checked above.
        return unsafe { avx::error_sum(h, &w, &k, &yya, rtol) };
    }
    portable::error_sum(h, &w, &k, &yya, rtol)
}

/// The portable kernels (vectorised by the compiler for the baseline target).
mod portable {
    /// See [`super::row_dots`] (lengths checked by the caller).
    pub fn row_dots<const K: usize>(
        mat: &[f64],
        cols: usize,
        v: &[&[f64]; K],
        out: &mut [[f64; K]],
    ) {
        if cols == 0 {
            out.iter_mut().for_each(|o| *o = [0.0; K]);
            return;
        }
        for (row, o) in mat.chunks_exact(cols).zip(out.iter_mut()) {
            *o = dots(row, v);
        }
    }

    /// (a·v₀, …, a·v_{K−1}) in one pass over `a`, each in four lanes.
    pub fn dots<const K: usize>(a: &[f64], v: &[&[f64]; K]) -> [f64; K] {
        let n = a.len();
        let mut acc = [[0.0f64; 4]; K];
        let full = n - n % 4;
        for (c, ca) in a[..full].chunks_exact(4).enumerate() {
            for (acc_j, vj) in acc.iter_mut().zip(v) {
                let cv = &vj[4 * c..4 * c + 4];
                for k in 0..4 {
                    acc_j[k] += ca[k] * cv[k];
                }
            }
        }
        for (acc_j, vj) in acc.iter_mut().zip(v) {
            for m in full..n {
                acc_j[m - full] += a[m] * vj[m];
            }
        }
        acc.map(|l| (l[0] + l[1]) + (l[2] + l[3]))
    }

    /// See [`super::lincomb`] (lengths checked by the caller).
    pub fn lincomb<const S: usize>(
        out: &mut [f64],
        base: Option<&[f64]>,
        h: f64,
        a: &[f64; S],
        v: &[&[f64]; S],
    ) {
        let n = out.len();
        let v = v.map(|x| &x[..n]);
        for i in 0..n {
            let mut s = 0.0;
            for m in 0..S {
                s += a[m] * v[m][i];
            }
            out[i] = match base {
                Some(b) => b[i] + h * s,
                None => h * s,
            };
        }
    }

    /// See [`super::error_sum`] (lengths checked by the caller).
    pub fn error_sum<const S: usize>(
        h: f64,
        w: &[f64; S],
        k: &[&[f64]; S],
        yya: &[&[f64]; 3],
        rtol: f64,
    ) -> f64 {
        let [y, y_new, atol] = *yya;
        let n = y.len();
        let mut lanes = [0.0f64; 4];
        for i in 0..n {
            let mut s = 0.0;
            for m in 0..S {
                s += w[m] * k[m][i];
            }
            let scale = atol[i] + rtol * y[i].abs().max(y_new[i].abs());
            let r = h * s / scale;
            lanes[i % 4] += r * r;
        }
        (lanes[0] + lanes[1]) + (lanes[2] + lanes[3])
    }

    /// See [`super::accumulate_rows`] (lengths checked by the caller).
    pub fn accumulate_rows<const K: usize>(
        mat: &[f64],
        cols: usize,
        a: &[&[f64]; K],
        mut f: [&mut [f64]; K],
    ) {
        if cols == 0 {
            return;
        }
        for (i, row) in mat.chunks_exact(cols).enumerate() {
            for (fj, aj) in f.iter_mut().zip(a) {
                let w = aj[i];
                fj.iter_mut().zip(row).for_each(|(x, p)| *x += w * p);
            }
        }
    }
}

/// The AVX2 + FMA kernels. Every function needs a CPU with both; the callers check the
/// lengths, so the loops index by raw pointers within them.
// The register blocks are indexed together (acc[r][j] with row r and vector j), which reads
// better than zipped iterators here.
#[cfg(target_arch = "x86_64")]
#[allow(clippy::needless_range_loop)]
mod avx {
    use std::arch::x86_64::*;

    /// Rows taken together by [`row_dots`] (columns by [`accumulate_rows`]) for K vectors:
    /// enough independent 4-wide accumulators (block·K) to hide the FMA latency, few enough to
    /// stay in the 16 registers.
    const fn register_block(k: usize) -> usize {
        if k >= 3 {
            2
        } else {
            4
        }
    }

    /// See [`super::row_dots`].
    ///
    /// # Safety
    ///
    /// The CPU must have AVX2 and FMA, and the slices the lengths that the safe wrapper in the
    /// parent module checks (the loops read and write through raw pointers within them).
    #[target_feature(enable = "avx2,fma")]
    pub unsafe fn row_dots<const K: usize>(
        mat: &[f64],
        cols: usize,
        v: &[&[f64]; K],
        out: &mut [[f64; K]],
    ) {
        // SAFETY: the function's contract (# Safety): AVX2 and FMA present, every pointer
        // within the slices.
        unsafe {
            let rows = out.len();
            let mut i = 0;
            if register_block(K) == 4 {
                while i + 4 <= rows {
                    dots_block::<K, 4>(mat, cols, i, v, out);
                    i += 4;
                }
            }
            while i + 2 <= rows {
                dots_block::<K, 2>(mat, cols, i, v, out);
                i += 2;
            }
            while i < rows {
                dots_block::<K, 1>(mat, cols, i, v, out);
                i += 1;
            }
        }
    }

    /// Rows `first .. first + R` of [`row_dots`].
    ///
    /// # Safety
    ///
    /// The CPU must have AVX2 and FMA, and the slices the lengths that the safe wrapper in the
    /// parent module checks (the loops read and write through raw pointers within them).
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn dots_block<const K: usize, const R: usize>(
        mat: &[f64],
        cols: usize,
        first: usize,
        v: &[&[f64]; K],
        out: &mut [[f64; K]],
    ) {
        // SAFETY: the function's contract (# Safety): AVX2 and FMA present, every pointer
        // within the slices.
        unsafe {
            let base = mat.as_ptr().add(first * cols);
            let mut acc = [[_mm256_setzero_pd(); K]; R];
            let full = cols - cols % 4;
            let mut m = 0;
            while m < full {
                let mut vv = [_mm256_setzero_pd(); K];
                for j in 0..K {
                    vv[j] = _mm256_loadu_pd(v[j].as_ptr().add(m));
                }
                for r in 0..R {
                    let a = _mm256_loadu_pd(base.add(r * cols + m));
                    for j in 0..K {
                        acc[r][j] = _mm256_fmadd_pd(a, vv[j], acc[r][j]);
                    }
                }
                m += 4;
            }
            if full < cols {
                // The last 1–3 columns, the lanes past the end masked to zero.
                let mask = tail_mask(cols - full);
                let mut vv = [_mm256_setzero_pd(); K];
                for j in 0..K {
                    vv[j] = _mm256_maskload_pd(v[j].as_ptr().add(full), mask);
                }
                for r in 0..R {
                    let a = _mm256_maskload_pd(base.add(r * cols + full), mask);
                    for j in 0..K {
                        acc[r][j] = _mm256_fmadd_pd(a, vv[j], acc[r][j]);
                    }
                }
            }
            for r in 0..R {
                lane_sums(&acc[r], &mut out[first + r]);
            }
        }
    }

    /// The mask of the first `n` (1–3) of 4 lanes.
    ///
    /// # Safety
    ///
    /// The CPU must have AVX2 and FMA, and the slices the lengths that the safe wrapper in the
    /// parent module checks (the loops read and write through raw pointers within them).
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn tail_mask(n: usize) -> __m256i {
        let on = |k: usize| if k < n { -1 } else { 0 };
        _mm256_set_epi64x(on(3), on(2), on(1), on(0))
    }

    /// `out[j] = (l₀ + l₁) + (l₂ + l₃)` of the lanes l of `acc[j]`, two accumulators at a time
    /// (one horizontal add gives both pairs' sums).
    ///
    /// # Safety
    ///
    /// The CPU must have AVX2 and FMA, and the slices the lengths that the safe wrapper in the
    /// parent module checks (the loops read and write through raw pointers within them).
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn lane_sums<const K: usize>(acc: &[__m256d; K], out: &mut [f64; K]) {
        // SAFETY: the function's contract (# Safety): AVX2 and FMA present, every pointer
        // within the slices.
        unsafe {
            let mut j = 0;
            while j < K {
                let other = if j + 1 < K { acc[j + 1] } else { acc[j] };
                // [a₀ + a₁, b₀ + b₁, a₂ + a₃, b₂ + b₃]
                let h = _mm256_hadd_pd(acc[j], other);
                let pair = _mm_add_pd(_mm256_castpd256_pd128(h), _mm256_extractf128_pd::<1>(h));
                if j + 1 < K {
                    _mm_storeu_pd(out.as_mut_ptr().add(j), pair);
                } else {
                    _mm_store_sd(out.as_mut_ptr().add(j), pair);
                }
                j += 2;
            }
        }
    }

    /// See [`super::lincomb`] (S ≥ 1).
    ///
    /// # Safety
    ///
    /// The CPU must have AVX2 and FMA, and the slices the lengths that the safe wrapper in the
    /// parent module checks (the loops read and write through raw pointers within them).
    #[target_feature(enable = "avx2,fma")]
    pub unsafe fn lincomb<const S: usize>(
        out: &mut [f64],
        base: Option<&[f64]>,
        h: f64,
        a: &[f64; S],
        v: &[&[f64]; S],
    ) {
        // SAFETY: the function's contract (# Safety): AVX2 and FMA present, every pointer
        // within the slices.
        unsafe {
            let n = out.len();
            let full = n - n % 4;
            let mut aa = [_mm256_setzero_pd(); S];
            for m in 0..S {
                aa[m] = _mm256_set1_pd(a[m]);
            }
            let hh = _mm256_set1_pd(h);
            let o = out.as_mut_ptr();
            let mut i = 0;
            while i < full {
                let mut s = _mm256_mul_pd(aa[0], _mm256_loadu_pd(v[0].as_ptr().add(i)));
                for m in 1..S {
                    s = _mm256_fmadd_pd(aa[m], _mm256_loadu_pd(v[m].as_ptr().add(i)), s);
                }
                let r = match base {
                    Some(b) => _mm256_fmadd_pd(hh, s, _mm256_loadu_pd(b.as_ptr().add(i))),
                    None => _mm256_mul_pd(hh, s),
                };
                _mm256_storeu_pd(o.add(i), r);
                i += 4;
            }
            for i in full..n {
                let mut s = a[0] * v[0][i];
                for m in 1..S {
                    s = a[m].mul_add(v[m][i], s);
                }
                out[i] = match base {
                    Some(b) => h.mul_add(s, b[i]),
                    None => h * s,
                };
            }
        }
    }

    /// See [`super::error_sum`] (S ≥ 1). The last `n mod 4` elements go to lanes 0, 1, 2.
    ///
    /// # Safety
    ///
    /// The CPU must have AVX2 and FMA, and the slices the lengths that the safe wrapper in the
    /// parent module checks (the loops read and write through raw pointers within them).
    #[target_feature(enable = "avx2,fma")]
    pub unsafe fn error_sum<const S: usize>(
        h: f64,
        w: &[f64; S],
        k: &[&[f64]; S],
        yya: &[&[f64]; 3],
        rtol: f64,
    ) -> f64 {
        // SAFETY: the function's contract (# Safety): AVX2 and FMA present, every pointer
        // within the slices.
        unsafe {
            let [y, y_new, atol] = *yya;
            let n = y.len();
            let full = n - n % 4;
            let mut ww = [_mm256_setzero_pd(); S];
            for m in 0..S {
                ww[m] = _mm256_set1_pd(w[m]);
            }
            let (hh, rr) = (_mm256_set1_pd(h), _mm256_set1_pd(rtol));
            let sign = _mm256_set1_pd(-0.0);
            let mut acc = _mm256_setzero_pd();
            let mut i = 0;
            while i < full {
                let mut s = _mm256_mul_pd(ww[0], _mm256_loadu_pd(k[0].as_ptr().add(i)));
                for m in 1..S {
                    s = _mm256_fmadd_pd(ww[m], _mm256_loadu_pd(k[m].as_ptr().add(i)), s);
                }
                let a = _mm256_andnot_pd(sign, _mm256_loadu_pd(y.as_ptr().add(i)));
                let b = _mm256_andnot_pd(sign, _mm256_loadu_pd(y_new.as_ptr().add(i)));
                // max(b, a): a where b is NaN, as f64::max.
                let big = _mm256_max_pd(b, a);
                let scale = _mm256_fmadd_pd(rr, big, _mm256_loadu_pd(atol.as_ptr().add(i)));
                let r = _mm256_div_pd(_mm256_mul_pd(hh, s), scale);
                acc = _mm256_fmadd_pd(r, r, acc);
                i += 4;
            }
            let mut lanes = [0.0f64; 4];
            _mm256_storeu_pd(lanes.as_mut_ptr(), acc);
            for i in full..n {
                let mut s = w[0] * k[0][i];
                for m in 1..S {
                    s = w[m].mul_add(k[m][i], s);
                }
                let scale = rtol.mul_add(y[i].abs().max(y_new[i].abs()), atol[i]);
                let r = h * s / scale;
                lanes[i - full] = r.mul_add(r, lanes[i - full]);
            }
            (lanes[0] + lanes[1]) + (lanes[2] + lanes[3])
        }
    }

    /// See [`super::accumulate_rows`]: column blocks outside, rows inside, so that the
    /// partial sums stay in registers through all the rows.
    ///
    /// # Safety
    ///
    /// The CPU must have AVX2 and FMA, and the slices the lengths that the safe wrapper in the
    /// parent module checks (the loops read and write through raw pointers within them).
    #[target_feature(enable = "avx2,fma")]
    pub unsafe fn accumulate_rows<const K: usize>(
        mat: &[f64],
        rows: usize,
        cols: usize,
        a: &[&[f64]; K],
        mut f: [&mut [f64]; K],
    ) {
        // SAFETY: the function's contract (# Safety): AVX2 and FMA present, every pointer
        // within the slices.
        unsafe {
            let mut m = 0;
            if register_block(K) == 4 {
                while m + 16 <= cols {
                    columns_block::<K, 4>(mat, rows, cols, m, a, &mut f);
                    m += 16;
                }
            }
            while m + 8 <= cols {
                columns_block::<K, 2>(mat, rows, cols, m, a, &mut f);
                m += 8;
            }
            while m + 4 <= cols {
                columns_block::<K, 1>(mat, rows, cols, m, a, &mut f);
                m += 4;
            }
            for c in m..cols {
                for (fj, aj) in f.iter_mut().zip(a) {
                    let mut s = fj[c];
                    for (i, &w) in aj.iter().enumerate() {
                        s += w * mat[i * cols + c];
                    }
                    fj[c] = s;
                }
            }
        }
    }

    /// Columns `first .. first + 4 W` of [`accumulate_rows`].
    ///
    /// # Safety
    ///
    /// The CPU must have AVX2 and FMA, and the slices the lengths that the safe wrapper in the
    /// parent module checks (the loops read and write through raw pointers within them).
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn columns_block<const K: usize, const W: usize>(
        mat: &[f64],
        rows: usize,
        cols: usize,
        first: usize,
        a: &[&[f64]; K],
        f: &mut [&mut [f64]; K],
    ) {
        // SAFETY: the function's contract (# Safety): AVX2 and FMA present, every pointer
        // within the slices.
        unsafe {
            let mut acc = [[_mm256_setzero_pd(); W]; K];
            for j in 0..K {
                for w in 0..W {
                    acc[j][w] = _mm256_loadu_pd(f[j].as_ptr().add(first + 4 * w));
                }
            }
            let mut p = mat.as_ptr().add(first);
            for i in 0..rows {
                let mut row = [_mm256_setzero_pd(); W];
                for w in 0..W {
                    row[w] = _mm256_loadu_pd(p.add(4 * w));
                }
                for j in 0..K {
                    let s = _mm256_broadcast_sd(a[j].get_unchecked(i));
                    for w in 0..W {
                        acc[j][w] = _mm256_fmadd_pd(s, row[w], acc[j][w]);
                    }
                }
                p = p.add(cols);
            }
            for j in 0..K {
                for w in 0..W {
                    _mm256_storeu_pd(f[j].as_mut_ptr().add(first + 4 * w), acc[j][w]);
                }
            }
        }
    }
}

/// X = A⁻¹ B by faer's blocked LU with partial pivoting, on this thread only. faer's
/// parallel LU rounds differently with each thread count; this gives the same bits on every
/// machine and inside any thread pool (a study's runs are bit-identical to `simulate`'s).
pub fn sequential_lu_solve(a: faer::Mat<f64>, mut b: faer::Mat<f64>) -> faer::Mat<f64> {
    SequentialLu::new(a).solve_in_place(&mut b);
    b
}

/// faer's blocked LU with partial pivoting on this thread only, kept for several solves
/// (the same bits on every machine; [`sequential_lu_solve`] is one factorisation, one solve).
pub struct SequentialLu {
    lu: faer::Mat<f64>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
}

impl SequentialLu {
    /// Factor A (partial pivoting, on this thread only).
    pub fn new(mut a: faer::Mat<f64>) -> Self {
        use faer::dyn_stack::{MemBuffer, MemStack};
        use faer::linalg::lu::partial_pivoting::factor;
        let (n, par) = (a.nrows(), faer::Par::Seq);
        let (mut perm, mut perm_inv) = (vec![0usize; n], vec![0usize; n]);
        let mut buf = MemBuffer::new(factor::lu_in_place_scratch::<usize, f64>(
            n,
            n,
            par,
            Default::default(),
        ));
        factor::lu_in_place(
            a.as_mut(),
            &mut perm,
            &mut perm_inv,
            par,
            MemStack::new(&mut buf),
            Default::default(),
        );
        SequentialLu {
            lu: a,
            perm,
            perm_inv,
        }
    }

    /// A⁻¹ b.
    pub fn solve(&self, b: &[f64]) -> Vec<f64> {
        let mut x = faer::Mat::from_fn(b.len(), 1, |i, _| b[i]);
        self.solve_in_place(&mut x);
        x.col(0).iter().copied().collect()
    }

    /// B ← A⁻¹ B.
    pub fn solve_in_place(&self, b: &mut faer::Mat<f64>) {
        use faer::dyn_stack::{MemBuffer, MemStack};
        use faer::linalg::lu::partial_pivoting::solve;
        use faer::perm::PermRef;
        let (n, k, par) = (self.lu.nrows(), b.ncols(), faer::Par::Seq);
        let mut buf = MemBuffer::new(solve::solve_in_place_scratch::<usize, f64>(n, k, par));
        let perm = PermRef::new_checked(&self.perm, &self.perm_inv, n);
        solve::solve_in_place(
            self.lu.as_ref(),
            self.lu.as_ref(),
            perm,
            b.as_mut(),
            par,
            MemStack::new(&mut buf),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic values in [−1, 1) (SplitMix64).
    fn values(seed: u64, n: usize) -> Vec<f64> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
                let mut z = s;
                z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
                2.0 * (((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64) - 1.0
            })
            .collect()
    }

    /// Σ |a_i b_i|: the scale of a dot product's rounding error.
    fn abs_dot(a: &[f64], b: &[f64]) -> f64 {
        a.iter().zip(b).map(|(x, y)| (x * y).abs()).sum()
    }

    /// The kernels against the textbook loops, on the model's shapes (51 × 92, 51 × 51) and on
    /// odd ones (tails of every length, a single row or column, nothing), with whichever
    /// version this CPU runs and with the portable one: each result within a few roundings of
    /// the exact sum (relative to Σ|terms|).
    #[test]
    fn kernels_match_the_plain_sums_to_rounding() {
        let shapes = [
            (51, 92),
            (51, 51),
            (7, 5),
            (3, 17),
            (1, 1),
            (4, 4),
            (5, 0),
            (0, 3),
        ];
        for simd in [true, false] {
            for &(rows, cols) in &shapes {
                check_row_dots(simd, rows, cols);
                check_accumulate_rows(simd, rows, cols);
            }
        }
    }

    fn check_row_dots(simd: bool, rows: usize, cols: usize) {
        let mat = values(1, rows * cols);
        let v: Vec<Vec<f64>> = (0..4).map(|j| values(10 + j, cols)).collect();
        let mut out4 = vec![[0.0; 4]; rows];
        row_dots_with(simd, &mat, cols, [&v[0], &v[1], &v[2], &v[3]], &mut out4);
        let mut out2 = vec![[0.0; 2]; rows];
        row_dots_with(simd, &mat, cols, [&v[0], &v[1]], &mut out2);
        let mut out1 = vec![[0.0; 1]; rows];
        row_dots_with(simd, &mat, cols, [&v[2]], &mut out1);
        for i in 0..rows {
            let row = &mat[i * cols..(i + 1) * cols];
            for j in 0..4 {
                let exact: f64 = row.iter().zip(&v[j]).map(|(a, b)| a * b).sum();
                let tol = 4.0 * f64::EPSILON * abs_dot(row, &v[j]) + 1e-300;
                assert!(
                    (out4[i][j] - exact).abs() <= tol,
                    "{rows}x{cols} row {i} v{j}"
                );
                if j < 2 {
                    assert!((out2[i][j] - exact).abs() <= tol);
                }
                if j == 2 {
                    assert!((out1[i][0] - exact).abs() <= tol);
                }
            }
        }
    }

    fn check_accumulate_rows(simd: bool, rows: usize, cols: usize) {
        let mat = values(2, rows * cols);
        let a: Vec<Vec<f64>> = (0..2).map(|j| values(20 + j, rows)).collect();
        let f0: Vec<Vec<f64>> = (0..2).map(|j| values(30 + j, cols)).collect();
        let mut f = f0.clone();
        let (fa, fb) = f.split_at_mut(1);
        accumulate_rows_with(simd, &mat, [&a[0], &a[1]], [&mut fa[0], &mut fb[0]]);
        let mut g = f0[0].clone();
        accumulate_rows_with(simd, &mat, [&a[1]], [&mut g]);
        for c in 0..cols {
            let column: Vec<f64> = (0..rows).map(|i| mat[i * cols + c]).collect();
            for j in 0..2 {
                let exact = f0[j][c] + column.iter().zip(&a[j]).map(|(x, y)| x * y).sum::<f64>();
                let scale = f0[j][c].abs() + abs_dot(&column, &a[j]);
                let tol = 4.0 * f64::EPSILON * scale;
                assert!((f[j][c] - exact).abs() <= tol, "{rows}x{cols} col {c} f{j}");
            }
            let exact = f0[0][c] + column.iter().zip(&a[1]).map(|(x, y)| x * y).sum::<f64>();
            let tol = 4.0 * f64::EPSILON * (f0[0][c].abs() + abs_dot(&column, &a[1]));
            assert!((g[c] - exact).abs() <= tol);
        }
    }

    /// lincomb against the plain loop, with and without a base, for every tail length and the
    /// Tsit5 stage counts, both versions.
    #[test]
    fn lincomb_matches_the_plain_sum_to_rounding() {
        for simd in [true, false] {
            for n in [0, 1, 3, 4, 7, 104, 1086] {
                let v: Vec<Vec<f64>> = (0..7).map(|m| values(50 + m, n)).collect();
                let a = [0.3, -1.7, 2.5, 0.01, -0.6, 1.1, 0.9];
                let base = values(60, n);
                let (mut with, mut without) = (vec![0.0; n], vec![0.0; n]);
                let vs: [&[f64]; 7] = std::array::from_fn(|m| v[m].as_slice());
                lincomb_with(simd, &mut with, Some(&base), 1e-4, a, vs);
                lincomb_with(simd, &mut without, None, 1.0, [a[0], a[1]], [vs[0], vs[1]]);
                for i in 0..n {
                    let terms: Vec<f64> = (0..7).map(|m| a[m] * v[m][i]).collect();
                    let scale: f64 = terms.iter().map(|t| t.abs()).sum();
                    let exact = base[i] + 1e-4 * terms.iter().sum::<f64>();
                    let tol = 8.0 * f64::EPSILON * (base[i].abs() + 1e-4 * scale);
                    assert!((with[i] - exact).abs() <= tol, "n {n} i {i}");
                    let exact2 = terms[0] + terms[1];
                    let tol2 = 4.0 * f64::EPSILON * (terms[0].abs() + terms[1].abs());
                    assert!((without[i] - exact2).abs() <= tol2, "n {n} i {i}");
                }
            }
        }
    }

    /// error_sum against the plain loop, both versions, every tail length.
    #[test]
    fn error_sum_matches_the_plain_sum_to_rounding() {
        for simd in [true, false] {
            for n in [1, 3, 4, 7, 1086] {
                let k: Vec<Vec<f64>> = (0..7).map(|m| values(70 + m, n)).collect();
                let ks: [&[f64]; 7] = std::array::from_fn(|m| k[m].as_slice());
                let (y, y_new) = (values(80, n), values(81, n));
                let atol: Vec<f64> = values(82, n).iter().map(|a| 1e-3 * (1.5 + a)).collect();
                let w = [0.3, -1.7, 2.5, 0.01, -0.6, 1.1, 0.9];
                let (h, rtol) = (1e-4, 1e-2);
                let got = error_sum_with(simd, h, w, ks, [&y, &y_new, &atol], rtol);
                let exact: f64 = (0..n)
                    .map(|i| {
                        let e: f64 = (0..7).map(|m| w[m] * k[m][i]).sum::<f64>() * h;
                        let sc = atol[i] + rtol * y[i].abs().max(y_new[i].abs());
                        (e / sc).powi(2)
                    })
                    .sum();
                assert!((got / exact - 1.0).abs() < 1e-12, "n {n}: {got} vs {exact}");
            }
        }
    }

    /// The AVX2 + FMA and the portable kernels agree to rounding on the model's shapes (the
    /// differences are the FMA's single roundings).
    #[test]
    fn avx_and_portable_kernels_agree_to_rounding() {
        if !cpu_has_avx2_fma() {
            eprintln!("no AVX2 + FMA on this CPU: only the portable kernels run");
            return;
        }
        for (rows, cols) in [(51, 92), (51, 51), (51, 14)] {
            let worst = kernel_difference(rows, cols);
            println!("{rows} x {cols}: largest difference {worst:.2e} (of the sums of |terms|)");
            assert!(worst < 8.0 * f64::EPSILON, "{worst:e}");
        }
    }

    /// The largest difference between the AVX2 and the portable row_dots and accumulate_rows
    /// on a `rows` x `cols` matrix, relative to the sums of |terms|; asserts that they differ
    /// somewhere (so that the AVX2 version did run).
    fn kernel_difference(rows: usize, cols: usize) -> f64 {
        let mat = values(3, rows * cols);
        let n = rows.max(cols);
        let v: Vec<Vec<f64>> = (0..4).map(|j| values(40 + j, n)).collect();
        let vc: [&[f64]; 4] = std::array::from_fn(|j| &v[j][..cols]);
        let run = |simd: bool| {
            let mut out = vec![[0.0; 4]; rows];
            row_dots_with(simd, &mat, cols, vc, &mut out);
            let a = [&v[0][..rows], &v[3][..rows]];
            let (mut f, mut g) = (vc[1].to_vec(), vc[2].to_vec());
            accumulate_rows_with(simd, &mat, a, [&mut f, &mut g]);
            (out, f, g)
        };
        let (fast, slow) = (run(true), run(false));
        assert!(fast.0 != slow.0, "FMA rounds differently somewhere");
        let mut worst = 0.0f64;
        for i in 0..rows {
            let row = &mat[i * cols..(i + 1) * cols];
            for (j, vj) in vc.iter().enumerate() {
                let d = (fast.0[i][j] - slow.0[i][j]).abs() / abs_dot(row, vj);
                worst = worst.max(d);
            }
        }
        for c in 0..cols {
            let column: Vec<f64> = (0..rows).map(|i| mat[i * cols + c]).collect();
            let pairs = [(1, 0, fast.1[c], slow.1[c]), (2, 3, fast.2[c], slow.2[c])];
            for (start, weights, x, y) in pairs {
                let scale = v[start][c].abs() + abs_dot(&column, &v[weights][..rows]);
                worst = worst.max((x - y).abs() / scale);
            }
        }
        worst
    }
}
