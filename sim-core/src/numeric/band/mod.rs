//! Symmetric banded matrices and their LDLᵀ factorisations: one storage type, one
//! factorisation API, typed errors.
//!
//! A beam (or a whole track with its DOFs numbered along x) assembles into a symmetric matrix
//! whose non-zeros lie within a narrow band |i − j| ≤ b. Storing the lower band only
//! ([`SymBandMatrix`]), the LDLᵀ factorisation without pivoting costs O(n b²) (Golub & Van Loan
//! 2013, §4.3). The matrix is real (`SymBandMatrix<f64>`, the default) or complex symmetric
//! (`SymBandMatrix<c64>`, Z = Zᵀ, not Hermitian: the dynamic stiffness K − ω²M + iωC of a
//! harmonic analysis, [`crate::fe::harmonic`]).
//!
//! # Factorisations
//! In faer's style, a factorisation is a function of the matrix that returns the factor or a
//! typed error, and the factor solves; there is no "factored" state on the matrix. What each
//! does with a pivot d_i is explicit in its name:
//!
//! | constructor | pivot policy | used by |
//! |---|---|---|
//! | [`Ldlt::factor`] (real) | d_i > 0 or [`NotPositiveDefinite`] | static stiffness K ([`crate::fe::track`]) |
//! | [`Ldlt::factor_indefinite`], [`Ldlt::factor_shifted_indefinite`] (real) | an exactly zero d_i is replaced by ε·max\|A_ii\|, never fails | inertia and inverse iteration on K − σM ([`crate::fe::eigen`], [`crate::track::rail_modes`]) |
//! | [`Ldlt::factor_symmetric`] (real or complex) | d_i ≠ 0 or [`ZeroPivot`] | K − ω²M + iωC ([`crate::fe::harmonic`]) |
//! | [`RowLdlt::factor`] (real) | d_i > 0 or [`NotPositiveDefinite`] | the FE time stepper's K̂ ([`crate::fe::dynamic`]) |
//!
//! [`Ldlt`] keeps the factor in the [`SymBandMatrix`] layout; [`RowLdlt`] stores L by rows so
//! that its solve vectorises (the FE time stepper's inner loop). The two do their sums in
//! different orders, so their results differ in the last bits: each caller keeps the one it had.
//!
//! The inertia of K − σM (Sylvester's law: the number of negative pivots is the number of
//! eigenvalues below σ) is the Sturm-sequence property used in [`crate::fe::eigen`].

mod ldlt;
mod row_ldlt;

use std::ops::{Add, Div, Mul, Sub};

use faer::c64;

pub(crate) use ldlt::negative_count_shifted;
pub use ldlt::Ldlt;
pub use row_ldlt::RowLdlt;

/// A factorisation that needs a positive definite matrix met a pivot d_i ≤ 0 (or NaN).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error(
    "the matrix is not positive definite: pivot {index} of the LDLᵀ factorisation is {pivot:e}"
)]
pub struct NotPositiveDefinite {
    /// The row of the first non-positive pivot.
    pub index: usize,
    /// Its value.
    pub pivot: f64,
}

/// An LDLᵀ factorisation without pivoting met an exactly zero pivot: the matrix (or one of its
/// leading principal submatrices) is singular.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "pivot {index} of the LDLᵀ factorisation is exactly zero: a leading principal submatrix \
     is singular"
)]
pub struct ZeroPivot {
    /// The row of the first zero pivot.
    pub index: usize,
}

/// The arithmetic the banded storage and LDLᵀ need: f64 for K − σM, c64 for K − ω²M + iωC.
pub trait BandScalar:
    Copy
    + std::fmt::Debug
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
{
    /// Zero.
    const ZERO: Self;
    /// The real number v.
    fn real(v: f64) -> Self;
    /// |v|.
    fn magnitude(self) -> f64;
}

impl BandScalar for f64 {
    const ZERO: Self = 0.0;
    fn real(v: f64) -> Self {
        v
    }
    fn magnitude(self) -> f64 {
        self.abs()
    }
}

impl BandScalar for c64 {
    const ZERO: Self = c64 { re: 0.0, im: 0.0 };
    fn real(v: f64) -> Self {
        c64::new(v, 0.0)
    }
    fn magnitude(self) -> f64 {
        self.norm()
    }
}

/// A symmetric n × n matrix with half-bandwidth b (A_ij = 0 for |i − j| > b), lower band stored
/// row by row: entry (i, j), j ≤ i, at `data[i (b + 1) + (i − j)]`. Real by default; complex
/// symmetric (transposes, never conjugates) for `T = c64`.
#[derive(Clone, Debug, PartialEq)]
pub struct SymBandMatrix<T = f64> {
    n: usize,
    bw: usize,
    data: Vec<T>,
}

impl<T: BandScalar> SymBandMatrix<T> {
    /// The n × n zero matrix with half-bandwidth `half_bandwidth`.
    pub fn zeros(n: usize, half_bandwidth: usize) -> Self {
        SymBandMatrix {
            n,
            bw: half_bandwidth,
            data: vec![T::ZERO; n * (half_bandwidth + 1)],
        }
    }

    /// Dimension n.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Half-bandwidth b.
    pub fn half_bandwidth(&self) -> usize {
        self.bw
    }

    fn index(&self, i: usize, j: usize) -> Option<usize> {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        (i < self.n && i - j <= self.bw).then(|| i * (self.bw + 1) + (i - j))
    }

    /// Entry (i, j); zero outside the band.
    pub fn get(&self, i: usize, j: usize) -> T {
        self.index(i, j).map_or(T::ZERO, |k| self.data[k])
    }

    /// A_ij += v (and so A_ji, the matrix being symmetric).
    ///
    /// # Panics
    /// If (i, j) lies outside the matrix or its band: that is an assembly bug (a DOF numbering
    /// wider than the bandwidth chosen).
    pub fn add(&mut self, i: usize, j: usize, v: T) {
        match self.index(i, j) {
            Some(k) => self.data[k] = self.data[k] + v,
            None => panic!(
                "entry ({i}, {j}) outside the {0}x{0} matrix of half-bandwidth {1}",
                self.n, self.bw
            ),
        }
    }

    /// Scatter-add an element matrix: `A[dofs[a], dofs[b]] += ke[a][b]` for every a ≥ b (ke must
    /// be symmetric; its upper triangle is not read).
    pub fn add_element<const N: usize>(&mut self, dofs: &[usize; N], ke: &[[T; N]; N]) {
        for a in 0..N {
            for b in 0..=a {
                self.add(dofs[a], dofs[b], ke[a][b]);
            }
        }
    }

    /// y = A x.
    ///
    /// # Panics
    /// If x or y has not length n.
    pub fn mul_vec(&self, x: &[T], y: &mut [T]) {
        assert!(x.len() == self.n && y.len() == self.n, "dimension mismatch");
        y.iter_mut().for_each(|v| *v = T::ZERO);
        for i in 0..self.n {
            let row = &self.data[i * (self.bw + 1)..(i + 1) * (self.bw + 1)];
            for (d, &a) in row.iter().enumerate().take(i + 1) {
                let j = i - d;
                y[i] = y[i] + a * x[j];
                if d > 0 {
                    y[j] = y[j] + a * x[i];
                }
            }
        }
    }

    /// The full dense matrix (for small cross-checks and dense solvers).
    pub fn to_dense(&self) -> faer::Mat<T> {
        faer::Mat::from_fn(self.n, self.n, |i, j| self.get(i, j))
    }
}

impl SymBandMatrix<f64> {
    /// a A + b B for matrices of the same dimension (bandwidth: the larger of the two).
    pub fn linear_combination(a: f64, ma: &SymBandMatrix, b: f64, mb: &SymBandMatrix) -> Self {
        assert_eq!(ma.n, mb.n, "dimension mismatch");
        if ma.bw == mb.bw {
            let data = ma.data.iter().zip(&mb.data).map(|(x, y)| a * x + b * y);
            return SymBandMatrix {
                n: ma.n,
                bw: ma.bw,
                data: data.collect(),
            };
        }
        let mut out = SymBandMatrix::zeros(ma.n, ma.bw.max(mb.bw));
        for (s, m) in [(a, ma), (b, mb)] {
            for i in 0..m.n {
                for d in 0..=m.bw.min(i) {
                    out.add(i, i - d, s * m.data[i * (m.bw + 1) + d]);
                }
            }
        }
        out
    }
}

impl SymBandMatrix<c64> {
    /// Z = K − ω²M + iωC for real banded K, M, C of the same dimension (bandwidth: the
    /// largest of the three).
    pub fn dynamic_stiffness(
        k: &SymBandMatrix,
        m: &SymBandMatrix,
        c: &SymBandMatrix,
        omega: f64,
    ) -> Self {
        let mut z = SymBandMatrix {
            n: k.n,
            bw: k.bw.max(m.bw).max(c.bw),
            data: Vec::new(),
        };
        z.refill(k, m, c, omega);
        z
    }

    /// Overwrite with K − ω²M + iωC (the same K, M, C dimensions as at construction),
    /// reusing the storage: one call per frequency of a sweep.
    ///
    /// # Panics
    /// If K, M or C has another dimension than this matrix.
    pub fn refill(&mut self, k: &SymBandMatrix, m: &SymBandMatrix, c: &SymBandMatrix, omega: f64) {
        assert!(
            k.n == self.n && m.n == self.n && c.n == self.n,
            "dimension mismatch"
        );
        let (n, bw) = (self.n, self.bw);
        self.data.clear();
        if k.bw == bw && m.bw == bw && c.bw == bw {
            let w2 = omega * omega;
            self.data.extend(
                k.data
                    .iter()
                    .zip(&m.data)
                    .zip(&c.data)
                    .map(|((k, m), c)| c64::new(k - w2 * m, omega * c)),
            );
        } else {
            self.data.resize(n * (bw + 1), c64::ZERO);
            for i in 0..n {
                for d in 0..=bw.min(i) {
                    let (kk, mm, cc) = (k.get(i, i - d), m.get(i, i - d), c.get(i, i - d));
                    self.data[i * (bw + 1) + d] = c64::new(kk - omega * omega * mm, omega * cc);
                }
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A small indefinite banded matrix: tridiagonal-plus (b = 2) with a shifted diagonal
    /// (positive definite for shift ≤ 2: diagonally dominant).
    pub(crate) fn sample(n: usize, shift: f64) -> SymBandMatrix {
        let mut a = SymBandMatrix::zeros(n, 2);
        for i in 0..n {
            a.add(i, i, 4.0 + 0.3 * i as f64 - shift);
            if i >= 1 {
                a.add(i, i - 1, -1.0 + 0.05 * i as f64);
            }
            if i >= 2 {
                a.add(i, i - 2, 0.25);
            }
        }
        a
    }

    /// mul_vec agrees with the dense matrix product; linear_combination is entry-wise (1e-12).
    #[test]
    fn mul_vec_and_linear_combination_match_dense() {
        let (a, b) = (sample(12, 0.0), sample(12, 1.0));
        let c = SymBandMatrix::linear_combination(2.0, &a, -3.0, &b);
        let (da, db, dc) = (a.to_dense(), b.to_dense(), c.to_dense());
        let x: Vec<f64> = (0..12).map(|i| 1.0 + i as f64).collect();
        let mut y = vec![0.0; 12];
        a.mul_vec(&x, &mut y);
        for i in 0..12 {
            let yi: f64 = (0..12).map(|j| da[(i, j)] * x[j]).sum();
            assert!((yi - y[i]).abs() < 1e-12);
            for j in 0..12 {
                assert!((dc[(i, j)] - (2.0 * da[(i, j)] - 3.0 * db[(i, j)])).abs() < 1e-12);
            }
        }
    }

    /// Z = K − ω²M + iωC entry by entry, also when the three bandwidths differ, and its
    /// product with a vector is the dense one (1e-12 relative).
    #[test]
    fn dynamic_stiffness_is_k_minus_omega2_m_plus_i_omega_c() {
        let n = 9;
        let (k, m) = (sample(n, 0.0), sample(n, -1.0));
        let mut c = SymBandMatrix::zeros(n, 1);
        (0..n).for_each(|i| c.add(i, i, 0.5 + i as f64));
        let omega = 1.3;
        let z = SymBandMatrix::dynamic_stiffness(&k, &m, &c, omega);
        assert_eq!(z.half_bandwidth(), 2);
        let dense = faer::Mat::<c64>::from_fn(n, n, |i, j| {
            c64::new(
                k.get(i, j) - omega * omega * m.get(i, j),
                omega * c.get(i, j),
            )
        });
        for i in 0..n {
            for j in 0..n {
                assert_eq!(z.get(i, j), dense[(i, j)], "({i}, {j})");
            }
        }
        let x: Vec<c64> = (0..n)
            .map(|i| c64::new((0.7 * i as f64).sin(), (0.3 * i as f64).cos()))
            .collect();
        let mut zx = vec![c64::ZERO; n];
        z.mul_vec(&x, &mut zx);
        let want = &dense * faer::Mat::<c64>::from_fn(n, 1, |i, _| x[i]);
        for i in 0..n {
            assert!((zx[i] - want[(i, 0)]).norm() < 1e-12 * want.norm_max());
        }
    }
}
