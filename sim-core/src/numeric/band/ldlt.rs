//! [`Ldlt`]: the banded LDLᵀ factor in the [`SymBandMatrix`] layout, real or complex symmetric,
//! with its three pivot policies (the module table of [`super`]).

use super::{BandScalar, NotPositiveDefinite, SymBandMatrix, ZeroPivot};

/// LDLᵀ factorisation A = L D Lᵀ of a symmetric banded matrix without pivoting (L unit lower
/// triangular with the same band; Golub & Van Loan 2013, §4.3), kept in the [`SymBandMatrix`]
/// layout: strictly lower part = L, diagonal = D. Transposes, never conjugates: for a complex A
/// this is the factorisation of a complex symmetric matrix.
#[derive(Clone, Debug)]
pub struct Ldlt<T = f64> {
    f: SymBandMatrix<T>,
}

impl Ldlt<f64> {
    /// Factor a symmetric positive definite A; the first pivot d_i ≤ 0 (or NaN) is an error.
    pub fn factor(a: &SymBandMatrix) -> Result<Self, NotPositiveDefinite> {
        let mut f = a.clone();
        factor_in_place(&mut f.data, f.n, f.bw, |index, d: f64| {
            if d > 0.0 {
                Ok(d)
            } else {
                Err(NotPositiveDefinite { index, pivot: d })
            }
        })?;
        Ok(Ldlt { f })
    }

    /// Factor a symmetric, possibly indefinite A for its inertia or for inverse iteration, as
    /// the classical Sturm-sequence eigen-solvers of structural dynamics do (Bathe, Finite
    /// Element Procedures): an exactly zero pivot is replaced by ε·max|A_ii|, so this never
    /// fails.
    pub fn factor_indefinite(a: &SymBandMatrix) -> Self {
        let mut f = a.clone();
        factor_regularised(&mut f.data, f.n, f.bw);
        Ldlt { f }
    }

    /// [`Ldlt::factor_indefinite`] of K − σM without forming it separately (K and M of the same
    /// dimension).
    pub fn factor_shifted_indefinite(k: &SymBandMatrix, m: &SymBandMatrix, sigma: f64) -> Self {
        let mut f = SymBandMatrix::linear_combination(1.0, k, -sigma, m);
        factor_regularised(&mut f.data, f.n, f.bw);
        Ldlt { f }
    }

    /// Number of negative pivots = number of negative eigenvalues of A (Sylvester's law of
    /// inertia).
    pub fn negative_pivots(&self) -> usize {
        self.pivots().filter(|d| *d < 0.0).count()
    }
}

impl<T: BandScalar> Ldlt<T> {
    /// Factor a symmetric (real) or complex symmetric A that need not be definite; an exactly
    /// zero pivot (a singular leading principal submatrix) is an error.
    pub fn factor_symmetric(a: &SymBandMatrix<T>) -> Result<Self, ZeroPivot> {
        let mut f = a.clone();
        factor_in_place(&mut f.data, f.n, f.bw, |index, d: T| {
            if d.magnitude() == 0.0 {
                Err(ZeroPivot { index })
            } else {
                Ok(d)
            }
        })?;
        Ok(Ldlt { f })
    }

    /// Dimension n.
    pub fn dim(&self) -> usize {
        self.f.n
    }

    /// The pivots D.
    pub fn pivots(&self) -> impl Iterator<Item = T> + '_ {
        (0..self.f.n).map(|i| self.f.data[i * (self.f.bw + 1)])
    }

    /// Solve A x = b in place.
    ///
    /// # Panics
    /// If b has not length n.
    pub fn solve_in_place(&self, b: &mut [T]) {
        solve_factored(&self.f.data, self.f.n, self.f.bw, b);
    }
}

/// Number of negative eigenvalues of K − σM, factoring in the caller's buffer `work` (reused
/// across calls to avoid re-allocating in bisection loops); zero pivots as in
/// [`Ldlt::factor_indefinite`].
pub(crate) fn negative_count_shifted(
    k: &SymBandMatrix,
    m: &SymBandMatrix,
    sigma: f64,
    work: &mut Vec<f64>,
) -> usize {
    assert_eq!(k.n, m.n, "dimension mismatch");
    let (n, bw) = (k.n, k.bw.max(m.bw));
    let w = bw + 1;
    work.clear();
    work.resize(n * w, 0.0);
    if k.bw == m.bw {
        for ((o, a), b) in work.iter_mut().zip(&k.data).zip(&m.data) {
            *o = a - sigma * b;
        }
    } else {
        for i in 0..n {
            for d in 0..=bw.min(i) {
                work[i * w + d] = k.get(i, i - d) - sigma * m.get(i, i - d);
            }
        }
    }
    factor_regularised(work, n, bw);
    (0..n).filter(|i| work[i * w] < 0.0).count()
}

/// [`factor_in_place`] with an exactly zero pivot replaced by ε·max|A_ii| (never fails).
fn factor_regularised<T: BandScalar>(data: &mut [T], n: usize, bw: usize) {
    let w = bw + 1;
    let scale = (0..n).fold(0.0_f64, |m, i| m.max(data[i * w].magnitude()));
    let tiny = T::real(f64::EPSILON * scale.max(f64::MIN_POSITIVE));
    let never = factor_in_place(data, n, bw, |_, d: T| {
        Ok::<T, std::convert::Infallible>(if d.magnitude() == 0.0 { tiny } else { d })
    });
    never.unwrap_or_else(|e| match e {});
}

/// Row-oriented banded LDLᵀ in the [`SymBandMatrix`] layout: for row i and j < i,
/// L_ij = (A_ij − Σ_{k<j} (L_ik D_k) L_jk) / D_j and D_i = A_ii − Σ_{k<i} (L_ik D_k) L_ik, all sums
/// over the band (transposes, never conjugates). Each computed D_i goes through `pivot(i, D_i)`,
/// which returns the pivot to keep or stops the factorisation with its error (the data is then
/// partly factored). Cost ≈ n b² / 2 multiply-adds.
fn factor_in_place<T: BandScalar, E>(
    data: &mut [T],
    n: usize,
    bw: usize,
    mut pivot: impl FnMut(usize, T) -> Result<T, E>,
) -> Result<(), E> {
    let w = bw + 1;
    // u[k − j0] = L_ik D_k for the current row i.
    let mut u = vec![T::ZERO; w];
    for i in 0..n {
        let j0 = i.saturating_sub(bw);
        let (done, rest) = data.split_at_mut(i * w);
        let row = &mut rest[..w];
        for j in j0..i {
            let jrow = &done[j * w..(j + 1) * w];
            // Σ_{k = j0}^{j−1} u[k − j0] L_jk, with L_jk = jrow[j − k].
            let s = dot_reversed(&u[..j - j0], &jrow[1..=j - j0]);
            let l = (row[i - j] - s) / jrow[0];
            row[i - j] = l;
            u[j - j0] = l * jrow[0];
        }
        let d = row[0] - dot_reversed(&u[..i - j0], &row[1..=i - j0]);
        row[0] = pivot(i, d)?;
    }
    Ok(())
}

/// Solve L D Lᵀ x = b in place with the factor from [`factor_in_place`].
fn solve_factored<T: BandScalar>(d: &[T], n: usize, bw: usize, b: &mut [T]) {
    let w = bw + 1;
    assert_eq!(b.len(), n, "dimension mismatch");
    // Forward: b_i −= Σ_{k = i − bw}^{i−1} L_ik b_k, with L_ik = d[i w + (i − k)].
    for i in 0..n {
        let k0 = i.saturating_sub(bw);
        let (done, rest) = b.split_at_mut(i);
        rest[0] = rest[0] - dot_reversed(&done[k0..], &d[i * w + 1..=i * w + (i - k0)]);
    }
    for i in 0..n {
        b[i] = b[i] / d[i * w];
    }
    // Backward: b_i −= Σ_{k = i+1}^{i + bw} L_ki b_k.
    for i in (0..n).rev() {
        let k1 = (i + bw + 1).min(n);
        let mut s = b[i];
        for (k, bk) in (i + 1..k1).zip(&b[i + 1..k1]) {
            s = s - d[k * w + (k - i)] * *bk;
        }
        b[i] = s;
    }
}

/// Σ_t a[t] · b[len − 1 − t]: a against b reversed (equal lengths).
#[inline]
fn dot_reversed<T: BandScalar>(a: &[T], b: &[T]) -> T {
    a.iter()
        .zip(b.iter().rev())
        .fold(T::ZERO, |s, (&x, &y)| s + x * y)
}

#[cfg(test)]
mod tests {
    use super::super::tests::sample;
    use super::*;
    use faer::c64;
    use faer::linalg::solvers::Solve;

    /// Relative max-norm distance between x and a dense solution.
    fn rel_err<T: BandScalar>(x: &[T], want: &[T]) -> f64 {
        let scale = want.iter().fold(0.0_f64, |m, v| m.max(v.magnitude()));
        x.iter()
            .zip(want)
            .fold(0.0_f64, |m, (a, b)| m.max((*a - *b).magnitude()))
            / scale
    }

    /// The positive definite factor solves like faer's dense Cholesky (1e-12 relative), at
    /// awkward sizes (1, 2, 3, bandwidth ± 1, 30).
    #[test]
    fn positive_definite_factor_matches_a_dense_solve() {
        for n in [1, 2, 3, 4, 30] {
            let a = sample(n, 1.0);
            let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin() + 0.5).collect();
            let want = a
                .to_dense()
                .llt(faer::Side::Lower)
                .unwrap()
                .solve(faer::Mat::from_fn(n, 1, |i, _| b[i]));
            let want: Vec<f64> = (0..n).map(|i| want[(i, 0)]).collect();
            let mut x = b.clone();
            Ldlt::factor(&a).unwrap().solve_in_place(&mut x);
            assert!(rel_err(&x, &want) < 1e-12, "n = {n}");
        }
    }

    /// An indefinite matrix is refused by the positive definite factor, at its first negative
    /// pivot (the smallest leading principal submatrix with a negative eigenvalue); a matrix
    /// with a zero leading entry at its zero pivot.
    #[test]
    fn a_non_positive_definite_matrix_is_an_error() {
        let mut a = sample(30, 1.0);
        a.add(10, 10, -6.5);
        let e = Ldlt::factor(&a).unwrap_err();
        let first_negative = (1..=30)
            .find(|&m| {
                let sub = faer::Mat::from_fn(m, m, |i, j| a.get(i, j));
                let eig = sub.self_adjoint_eigenvalues(faer::Side::Lower).unwrap();
                eig.iter().any(|v| *v < 0.0)
            })
            .unwrap();
        assert_eq!(e.index, first_negative - 1);
        assert!(e.pivot < 0.0, "{e}");
        let z = SymBandMatrix::<f64>::zeros(3, 1);
        assert_eq!(Ldlt::factor(&z).unwrap_err().index, 0);
        assert_eq!(
            Ldlt::factor_symmetric(&z).unwrap_err(),
            ZeroPivot { index: 0 }
        );
    }

    /// The indefinite factor solves A x = b like a dense LU (1e-12 relative), also where the
    /// positive definite one refuses A.
    #[test]
    fn indefinite_factor_solves_indefinite_banded_systems() {
        let a = sample(30, 5.0);
        let b: Vec<f64> = (0..30).map(|i| (i as f64 * 0.7).sin()).collect();
        let want = a
            .to_dense()
            .partial_piv_lu()
            .solve(faer::Mat::from_fn(30, 1, |i, _| b[i]));
        let want: Vec<f64> = (0..30).map(|i| want[(i, 0)]).collect();
        let mut x = b.clone();
        Ldlt::factor_indefinite(&a).solve_in_place(&mut x);
        assert!(rel_err(&x, &want) < 1e-12);
        let mut y = b.clone();
        Ldlt::factor_symmetric(&a).unwrap().solve_in_place(&mut y);
        assert_eq!(x, y, "the two policies differ only at zero pivots");
    }

    /// Negative-pivot count equals the number of negative eigenvalues from a dense solver, and
    /// the shifted factor and the buffered count agree with it.
    #[test]
    fn negative_pivots_count_negative_eigenvalues() {
        let (k, m) = (sample(30, 0.0), sample(30, 3.5));
        for shift in [0.0, 3.1, 5.0, 7.7, 20.0] {
            let a = sample(30, shift);
            let eig = a
                .to_dense()
                .self_adjoint_eigenvalues(faer::Side::Lower)
                .unwrap();
            let neg = eig.iter().filter(|v| **v < 0.0).count();
            assert_eq!(
                Ldlt::factor_indefinite(&a).negative_pivots(),
                neg,
                "shift {shift}"
            );
            let sigma = 0.3 * shift;
            let shifted = Ldlt::factor_shifted_indefinite(&k, &m, sigma).negative_pivots();
            let kd = SymBandMatrix::linear_combination(1.0, &k, -sigma, &m).to_dense();
            let want = kd
                .self_adjoint_eigenvalues(faer::Side::Lower)
                .unwrap()
                .iter()
                .filter(|v| **v < 0.0)
                .count();
            assert_eq!(shifted, want, "sigma {sigma}");
            assert_eq!(negative_count_shifted(&k, &m, sigma, &mut Vec::new()), want);
        }
    }

    /// An exactly zero pivot is regularised by the indefinite factor: the count still sees
    /// the negative eigenvalue after it (diag(0, −1) has one).
    #[test]
    fn indefinite_factor_survives_a_zero_pivot() {
        let mut a = SymBandMatrix::zeros(2, 1);
        a.add(1, 1, -1.0);
        let f = Ldlt::factor_indefinite(&a);
        assert_eq!(f.negative_pivots(), 1);
        assert!(f.pivots().all(|d| d != 0.0));
    }

    /// The complex LDLᵀ of Z = K − ω²M + iωC (complex symmetric, indefinite real part)
    /// agrees with faer's dense LU (1e-12 relative).
    #[test]
    fn complex_ldlt_solves_complex_symmetric_systems() {
        let n = 30;
        let (k, m, c) = (sample(n, 0.0), sample(n, -1.0), sample(n, 2.5));
        let omega = 1.3;
        let z = SymBandMatrix::dynamic_stiffness(&k, &m, &c, omega);
        let b: Vec<c64> = (0..n)
            .map(|i| c64::new((0.7 * i as f64).sin(), (0.3 * i as f64).cos()))
            .collect();
        let want = z
            .to_dense()
            .partial_piv_lu()
            .solve(faer::Mat::<c64>::from_fn(n, 1, |i, _| b[i]));
        let want: Vec<c64> = (0..n).map(|i| want[(i, 0)]).collect();
        let mut y = b.clone();
        Ldlt::factor_symmetric(&z).unwrap().solve_in_place(&mut y);
        assert!(rel_err(&y, &want) < 1e-12);
    }
}
