//! Symmetric banded matrices and their LDLᵀ factorisation.
//!
//! A beam (or a whole track with its DOFs numbered along x) assembles into a symmetric matrix
//! whose non-zeros lie within a narrow band |i − j| ≤ b. Storing the lower band only, the
//! LDLᵀ factorisation costs O(n b²) and the inertia of K − σM (Sylvester's law) gives the number
//! of eigenvalues below σ (the Sturm-sequence property used in [`crate::fe::eigen`]).
//!
//! The same factorisation, in complex arithmetic, solves the complex symmetric (not Hermitian)
//! dynamic stiffness K − ω²M + iωC of a harmonic analysis ([`ComplexSymBand`],
//! [`crate::fe::harmonic`]); both share one generic kernel.

use std::ops::{Add, Div, Mul, Sub};

use faer::c64;

/// A symmetric n × n matrix with half-bandwidth b (A_ij = 0 for |i − j| > b), lower band stored
/// row by row: entry (i, j), j ≤ i, at `data[i (b + 1) + (i − j)]`.
#[derive(Clone, Debug, PartialEq)]
pub struct SymBandMatrix {
    n: usize,
    bw: usize,
    data: Vec<f64>,
}

impl SymBandMatrix {
    /// The n × n zero matrix with half-bandwidth `half_bandwidth`.
    pub fn zeros(n: usize, half_bandwidth: usize) -> Self {
        SymBandMatrix {
            n,
            bw: half_bandwidth,
            data: vec![0.0; n * (half_bandwidth + 1)],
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
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.index(i, j).map_or(0.0, |k| self.data[k])
    }

    /// A_ij += v (and so A_ji, the matrix being symmetric).
    ///
    /// # Panics
    /// If (i, j) lies outside the matrix or its band: that is an assembly bug (a DOF numbering
    /// wider than the bandwidth chosen).
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        match self.index(i, j) {
            Some(k) => self.data[k] += v,
            None => panic!(
                "entry ({i}, {j}) outside the {0}x{0} matrix of half-bandwidth {1}",
                self.n, self.bw
            ),
        }
    }

    /// Scatter-add an element matrix: `A[dofs[a], dofs[b]] += ke[a][b]` for every a ≥ b (ke must
    /// be symmetric; its upper triangle is not read).
    pub fn add_element<const N: usize>(&mut self, dofs: &[usize; N], ke: &[[f64; N]; N]) {
        for a in 0..N {
            for b in 0..=a {
                self.add(dofs[a], dofs[b], ke[a][b]);
            }
        }
    }

    /// y = A x.
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        assert!(x.len() == self.n && y.len() == self.n, "dimension mismatch");
        y.iter_mut().for_each(|v| *v = 0.0);
        for i in 0..self.n {
            let row = &self.data[i * (self.bw + 1)..(i + 1) * (self.bw + 1)];
            for (d, &a) in row.iter().enumerate().take(i + 1) {
                let j = i - d;
                y[i] += a * x[j];
                if d > 0 {
                    y[j] += a * x[i];
                }
            }
        }
    }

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

    /// The full dense matrix (for small cross-checks and dense solvers).
    pub fn to_dense(&self) -> faer::Mat<f64> {
        faer::Mat::from_fn(self.n, self.n, |i, j| self.get(i, j))
    }
}

/// LDLᵀ factorisation of a symmetric banded matrix without pivoting (L unit lower triangular
/// with the same band; Golub & Van Loan 2013, §4.3). Used on the indefinite K − σM only for
/// its inertia and for inverse iteration, as in the classical Sturm-sequence eigen-solvers of
/// structural dynamics (Bathe, Finite Element Procedures): an exactly zero pivot
/// is replaced by ε·max|A_ii|.
#[derive(Clone, Debug)]
pub struct BandLdlt {
    /// The factor in the [`SymBandMatrix`] layout: strictly lower part = L, diagonal = D.
    f: SymBandMatrix,
}

impl BandLdlt {
    /// Factor A = L D Lᵀ.
    pub fn factor(a: &SymBandMatrix) -> Self {
        let mut f = a.clone();
        factor_in_place(&mut f.data, f.n, f.bw);
        BandLdlt { f }
    }

    /// Factor K − σM without forming it separately (K and M of the same dimension).
    pub fn factor_shifted(k: &SymBandMatrix, m: &SymBandMatrix, sigma: f64) -> Self {
        let mut f = SymBandMatrix::linear_combination(1.0, k, -sigma, m);
        factor_in_place(&mut f.data, f.n, f.bw);
        BandLdlt { f }
    }

    /// The pivots D.
    pub fn pivots(&self) -> impl Iterator<Item = f64> + '_ {
        (0..self.f.n).map(|i| self.f.data[i * (self.f.bw + 1)])
    }

    /// Number of negative pivots = number of negative eigenvalues of A (Sylvester's law of
    /// inertia).
    pub fn negative_pivots(&self) -> usize {
        self.pivots().filter(|d| *d < 0.0).count()
    }

    /// Solve A x = b in place.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        solve_factored(&self.f.data, self.f.n, self.f.bw, b);
    }
}

/// Number of negative eigenvalues of K − σM, factoring in the caller's buffer `work` (reused
/// across calls to avoid re-allocating in bisection loops).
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
    factor_in_place(work, n, bw);
    (0..n).filter(|i| work[i * w] < 0.0).count()
}

/// The arithmetic the banded LDLᵀ needs: f64 for K − σM, c64 for K − ω²M + iωC.
pub(crate) trait BandScalar:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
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

/// Row-oriented banded LDLᵀ in the [`SymBandMatrix`] layout: for row i and j < i,
/// L_ij = (A_ij − Σ_{k<j} (L_ik D_k) L_jk) / D_j and D_i = A_ii − Σ_{k<i} (L_ik D_k) L_ik, all sums
/// over the band (transposes, never conjugates: for a complex A this is A = L D Lᵀ of a complex
/// symmetric matrix). Cost ≈ n b² / 2 multiply-adds.
fn factor_in_place<T: BandScalar>(data: &mut [T], n: usize, bw: usize) {
    let w = bw + 1;
    let scale = (0..n).fold(0.0_f64, |m, i| m.max(data[i * w].magnitude()));
    let tiny = T::real(f64::EPSILON * scale.max(f64::MIN_POSITIVE));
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
        row[0] = if d.magnitude() == 0.0 { tiny } else { d };
    }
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

/// A complex symmetric n × n banded matrix (Z = Zᵀ, not Hermitian) in the [`SymBandMatrix`]
/// layout: the dynamic stiffness K − ω²M + iωC of a harmonic analysis. Factor it with
/// [`ComplexSymBand::factor_in_place`] (LDLᵀ without pivoting, as for [`BandLdlt`]), then solve.
#[derive(Clone, Debug, PartialEq)]
pub struct ComplexSymBand {
    n: usize,
    bw: usize,
    data: Vec<c64>,
    factored: bool,
}

impl ComplexSymBand {
    /// Z = K − ω²M + iωC for real banded K, M, C of the same dimension (bandwidth: the
    /// largest of the three).
    pub fn dynamic_stiffness(
        k: &SymBandMatrix,
        m: &SymBandMatrix,
        c: &SymBandMatrix,
        omega: f64,
    ) -> Self {
        let mut z = ComplexSymBand {
            n: k.n,
            bw: k.bw.max(m.bw).max(c.bw),
            data: Vec::new(),
            factored: false,
        };
        z.refill(k, m, c, omega);
        z
    }

    /// Overwrite with K − ω²M + iωC (the same K, M, C dimensions as at construction),
    /// reusing the storage: one call per frequency of a sweep.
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
            self.data.resize(n * (bw + 1), <c64 as BandScalar>::ZERO);
            for i in 0..n {
                for d in 0..=bw.min(i) {
                    let (kk, mm, cc) = (k.get(i, i - d), m.get(i, i - d), c.get(i, i - d));
                    self.data[i * (bw + 1) + d] = c64::new(kk - omega * omega * mm, omega * cc);
                }
            }
        }
        self.factored = false;
    }

    /// Dimension n.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Z_ij += v (and so Z_ji).
    ///
    /// # Panics
    /// Outside the matrix or its band, or after factoring.
    pub fn add(&mut self, i: usize, j: usize, v: c64) {
        assert!(!self.factored, "add after factor_in_place");
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        assert!(
            i < self.n && i - j <= self.bw,
            "entry ({i}, {j}) outside the {0}x{0} matrix of half-bandwidth {1}",
            self.n,
            self.bw
        );
        self.data[i * (self.bw + 1) + (i - j)] += v;
    }

    /// Z x (before factoring).
    ///
    /// # Panics
    /// After factoring, or if x has the wrong length.
    pub fn mul_vec(&self, x: &[c64]) -> Vec<c64> {
        assert!(!self.factored, "mul_vec after factor_in_place");
        assert_eq!(x.len(), self.n, "dimension mismatch");
        let w = self.bw + 1;
        let mut y = vec![<c64 as BandScalar>::ZERO; self.n];
        for i in 0..self.n {
            for d in 0..=self.bw.min(i) {
                let (a, j) = (self.data[i * w + d], i - d);
                y[i] += a * x[j];
                if d > 0 {
                    y[j] += a * x[i];
                }
            }
        }
        y
    }

    /// Replace Z by its LDLᵀ factor (an exactly zero pivot by ε·max|Z_ii|, as in [`BandLdlt`]).
    pub fn factor_in_place(&mut self) {
        if !self.factored {
            factor_in_place(&mut self.data, self.n, self.bw);
            self.factored = true;
        }
    }

    /// Solve Z x = b in place (factoring first if needed).
    pub fn solve_in_place(&mut self, b: &mut [c64]) {
        self.factor_in_place();
        solve_factored(&self.data, self.n, self.bw, b);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small indefinite banded matrix: tridiagonal-plus (b = 2) with a shifted diagonal.
    fn sample(n: usize, shift: f64) -> SymBandMatrix {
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

    /// The LDLᵀ solve reproduces b from A x = b (1e-12), also for an indefinite A.
    #[test]
    fn ldlt_solves_indefinite_banded_systems() {
        let a = sample(30, 5.0);
        let x: Vec<f64> = (0..30).map(|i| (i as f64 * 0.7).sin()).collect();
        let mut b = vec![0.0; 30];
        a.mul_vec(&x, &mut b);
        BandLdlt::factor(&a).solve_in_place(&mut b);
        for (u, v) in b.iter().zip(&x) {
            assert!((u - v).abs() < 1e-12, "{u} vs {v}");
        }
    }

    /// Negative-pivot count equals the number of negative eigenvalues from a dense solver.
    #[test]
    fn negative_pivots_count_negative_eigenvalues() {
        for shift in [0.0, 3.1, 5.0, 7.7, 20.0] {
            let a = sample(30, shift);
            let eig = a
                .to_dense()
                .self_adjoint_eigenvalues(faer::Side::Lower)
                .unwrap();
            let neg = eig.iter().filter(|v| **v < 0.0).count();
            assert_eq!(BandLdlt::factor(&a).negative_pivots(), neg, "shift {shift}");
        }
    }

    /// The complex LDLᵀ of Z = K − ω²M + iωC (complex symmetric, indefinite real part)
    /// agrees with faer's dense LU (1e-12 relative), and mul_vec with the dense product.
    #[test]
    fn complex_ldlt_solves_complex_symmetric_systems() {
        use faer::linalg::solvers::Solve;
        let n = 30;
        let (k, m, c) = (sample(n, 0.0), sample(n, -1.0), sample(n, 2.5));
        let omega = 1.3;
        let mut z = ComplexSymBand::dynamic_stiffness(&k, &m, &c, omega);
        let dense = faer::Mat::<c64>::from_fn(n, n, |i, j| {
            c64::new(
                k.get(i, j) - omega * omega * m.get(i, j),
                omega * c.get(i, j),
            )
        });
        let b: Vec<c64> = (0..n)
            .map(|i| c64::new((0.7 * i as f64).sin(), (0.3 * i as f64).cos()))
            .collect();
        let zb = z.mul_vec(&b);
        let want = &dense * faer::Mat::<c64>::from_fn(n, 1, |i, _| b[i]);
        for i in 0..n {
            assert!((zb[i] - want[(i, 0)]).norm() < 1e-12 * want.norm_max());
        }
        let x = dense
            .partial_piv_lu()
            .solve(faer::Mat::<c64>::from_fn(n, 1, |i, _| b[i]));
        let mut y = b.clone();
        z.solve_in_place(&mut y);
        for i in 0..n {
            assert!((y[i] - x[(i, 0)]).norm() < 1e-12 * x.norm_max(), "{i}");
        }
    }

    /// mul_vec agrees with the dense matrix product; linear_combination is entry-wise.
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
}
