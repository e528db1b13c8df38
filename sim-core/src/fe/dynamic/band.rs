//! The banded LDLᵀ factorisation of the track's effective matrix K̂ with L stored by rows
//! ([`RowBandLdlt`]), the layout each time step's back-substitution vectorises in.

use crate::numeric::band::SymBandMatrix;
use crate::numeric::kernels::dot;
use crate::SimError;

/// A symmetric positive definite banded matrix factored A = L D Lᵀ without pivoting, as
/// [`BandLdlt`](crate::numeric::band::BandLdlt) (Golub & Van Loan 2013, §4.3), but with the
/// strictly lower part of L stored **by rows**: row i holds L[i, i − b .. i] contiguously. The
/// forward solve is then a contiguous dot product per row and the backward solve a contiguous axpy
/// per row, which vectorise; `BandLdlt`'s layout walks a column with a stride of b + 1 in the
/// backward solve. This is what each time step of the FE model spends most of its time in.
#[derive(Clone, Debug)]
pub struct RowBandLdlt {
    pub(super) n: usize,
    bw: usize,
    /// Row i, entry m ∈ [i − b, i): at `l[i b + m + b − i]` (zero where m < 0).
    l: Vec<f64>,
    inv_d: Vec<f64>,
}

impl RowBandLdlt {
    /// Factor `a` (row-wise, "up-looking": row i of L from the rows above it). Refuses a
    /// non-positive pivot.
    pub fn factor(a: &SymBandMatrix) -> Result<Self, SimError> {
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
                return Err(SimError::invalid(
                    "fe effective matrix",
                    format!(
                        "M + c_C C + c_K K is not positive definite (pivot {i}: {di:e}); the \
                         mass matrix must be positive definite"
                    ),
                ));
            }
            d[i] = di;
        }
        Ok(RowBandLdlt {
            n,
            bw,
            l,
            inv_d: d.iter().map(|x| 1.0 / x).collect(),
        })
    }

    /// Solve A x = b in place.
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
