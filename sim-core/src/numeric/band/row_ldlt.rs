//! [`RowLdlt`]: the banded LDLᵀ of a positive definite matrix with L stored by rows, the layout
//! each FE time step's back-substitution vectorises in.

use super::{NotPositiveDefinite, SymBandMatrix};
use crate::numeric::kernels::dot;

/// A symmetric positive definite banded matrix factored A = L D Lᵀ without pivoting, as
/// [`Ldlt::factor`](super::Ldlt::factor) (Golub & Van Loan 2013, §4.3), but with the strictly
/// lower part of L stored **by rows**: row i holds L[i, i − b .. i] contiguously. The forward
/// solve is then a contiguous dot product per row and the backward solve a contiguous axpy per
/// row, which vectorise; [`Ldlt`](super::Ldlt)'s layout walks a column with a stride of b + 1 in
/// the backward solve. This is what each time step of the FE model spends most of its time in.
#[derive(Clone, Debug)]
pub struct RowLdlt {
    n: usize,
    bw: usize,
    /// Row i, entry m ∈ [i − b, i): at `l[i b + m + b − i]` (zero where m < 0).
    l: Vec<f64>,
    inv_d: Vec<f64>,
}

impl RowLdlt {
    /// Factor `a` (row-wise, "up-looking": row i of L from the rows above it); the first pivot
    /// d_i ≤ 0 (or NaN) is an error.
    pub fn factor(a: &SymBandMatrix) -> Result<Self, NotPositiveDefinite> {
        let (n, bw) = (a.dim(), a.half_bandwidth());
        let mut l = vec![0.0; n * bw];
        let mut d = vec![0.0; n];
        // w[m] = L[i, m] D[m] for the row being computed.
        let mut w = vec![0.0; bw];
        for i in 0..n {
            let lo = i.saturating_sub(bw);
            let row = i * bw + bw - i; // + m
            for k in lo..i {
                let krow = k * bw + bw - k;
                let m0 = lo.max(k.saturating_sub(bw));
                let mut s = a.get(i, k);
                for m in m0..k {
                    s -= w[m + bw - i] * l[krow + m];
                }
                l[row + k] = s / d[k];
                w[k + bw - i] = s;
            }
            let mut di = a.get(i, i);
            for m in lo..i {
                di -= w[m + bw - i] * l[row + m];
            }
            if !(di > 0.0) {
                return Err(NotPositiveDefinite {
                    index: i,
                    pivot: di,
                });
            }
            d[i] = di;
        }
        Ok(RowLdlt {
            n,
            bw,
            l,
            inv_d: d.iter().map(|x| 1.0 / x).collect(),
        })
    }

    /// Dimension n.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Solve A x = b in place.
    ///
    /// # Panics
    /// If b has not length n.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        let (n, bw) = (self.n, self.bw);
        assert_eq!(b.len(), n, "dimension mismatch");
        for i in 0..n {
            let lo = i.saturating_sub(bw);
            let row = &self.l[i * bw + bw - (i - lo)..(i + 1) * bw];
            b[i] -= dot(row, &b[lo..i]);
        }
        b.iter_mut().zip(&self.inv_d).for_each(|(x, d)| *x *= d);
        for k in (0..n).rev() {
            let lo = k.saturating_sub(bw);
            let row = &self.l[k * bw + bw - (k - lo)..(k + 1) * bw];
            let xk = b[k];
            b[lo..k].iter_mut().zip(row).for_each(|(x, l)| *x -= xk * l);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::sample;
    use super::super::Ldlt;
    use super::*;

    /// The row-stored factor solves like the band-stored one (1e-12 relative: the same
    /// factorisation, its sums in another order) at awkward sizes (1, 2, 3, bandwidth ± 1, 30),
    /// and both like a dense Cholesky solve.
    #[test]
    fn row_factor_solves_like_the_band_factor_and_a_dense_solve() {
        use faer::linalg::solvers::Solve;
        for n in [1, 2, 3, 4, 30] {
            let a = sample(n, 1.0);
            let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin() + 0.2).collect();
            let (mut x, mut y) = (b.clone(), b.clone());
            RowLdlt::factor(&a).unwrap().solve_in_place(&mut x);
            Ldlt::factor(&a).unwrap().solve_in_place(&mut y);
            let want = a
                .to_dense()
                .llt(faer::Side::Lower)
                .unwrap()
                .solve(faer::Mat::from_fn(n, 1, |i, _| b[i]));
            let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for i in 0..n {
                assert!((x[i] - y[i]).abs() < 1e-12 * scale, "n = {n}, row {i}");
                assert!(
                    (x[i] - want[(i, 0)]).abs() < 1e-12 * scale,
                    "n = {n}, row {i}"
                );
            }
        }
    }

    /// A matrix that is not positive definite is refused at the same pivot as by the band
    /// factor, with a negative pivot value.
    #[test]
    fn a_non_positive_definite_matrix_is_an_error() {
        let mut a = sample(30, 1.0);
        a.add(10, 10, -6.5);
        let e = RowLdlt::factor(&a).unwrap_err();
        assert_eq!(e.index, Ldlt::factor(&a).unwrap_err().index);
        assert!(e.pivot < 0.0, "{e}");
        assert_eq!(
            RowLdlt::factor(&SymBandMatrix::zeros(2, 1))
                .unwrap_err()
                .index,
            0
        );
    }
}
