//! The operators an HHT-α step needs ([`StepOperators`]), in the storage made for the
//! per-step work: the track's K and C in compressed rows with the factor of K̂ by rows
//! ([`BandOperators`]), the vehicle's few DOFs dense ([`DenseOperators`]).

use nalgebra::{DMatrix, DVector};

use crate::error::{NumericalFailure, Stage};
use crate::integrate::hht::Hht;
use crate::numeric::band::{RowLdlt, SymBandMatrix};
use crate::SimError;

/// The operators of a linear structure M ẍ + C ẋ + K x = f that an HHT-α step needs.
pub trait StepOperators {
    /// Number of DOFs.
    fn dim(&self) -> usize;
    /// out = C x + K y.
    fn damping_stiffness_product(&mut self, x: &[f64], y: &[f64], out: &mut [f64]);
    /// b ← K̂⁻¹ b with the effective matrix K̂ = M + c_C C + c_K K.
    fn solve(&self, b: &mut [f64]);
}

/// Banded K, C and the factor of K̂ (the track), in layouts made for the per-step work: K and
/// C in compressed rows (their non-zeros only: C lives on the sleepers and pads alone) and
/// K̂ = L D Lᵀ with L stored by rows ([`RowLdlt`]).
#[derive(Clone, Debug)]
pub struct BandOperators {
    product: CsrPair,
    factor: RowLdlt,
}

impl BandOperators {
    /// Assemble and factor K̂ = M + c_C C + c_K K for `hht` (once).
    pub fn new(
        stiffness: &SymBandMatrix,
        mass: &SymBandMatrix,
        damping: &SymBandMatrix,
        hht: &Hht,
    ) -> Result<Self, SimError> {
        let (cc, ck) = hht.effective_coefficients();
        let mc = SymBandMatrix::linear_combination(1.0, mass, cc, damping);
        let eff = SymBandMatrix::linear_combination(1.0, &mc, ck, stiffness);
        Ok(BandOperators {
            product: CsrPair::new(damping, stiffness),
            factor: RowLdlt::factor(&eff).map_err(|e| {
                SimError::numerical(
                    Stage::FeEffectiveMatrix,
                    NumericalFailure::NotPositiveDefinite {
                        pivot: Some(e.index),
                    },
                    format!(
                        "M + c_C C + c_K K is not positive definite (pivot {}: {:e}); the mass \
                         matrix must be positive definite",
                        e.index, e.pivot
                    ),
                )
            })?,
        })
    }
}

impl StepOperators for BandOperators {
    fn dim(&self) -> usize {
        self.factor.dim()
    }

    fn damping_stiffness_product(&mut self, x: &[f64], y: &[f64], out: &mut [f64]) {
        self.product.apply(x, y, out);
    }

    fn solve(&self, b: &mut [f64]) {
        self.factor.solve_in_place(b);
    }
}

/// Two symmetric matrices of one sparsity pattern in compressed rows (both triangles), for
/// out = A x + B y in one pass.
#[derive(Clone, Debug)]
pub(super) struct CsrPair {
    row_start: Vec<usize>,
    pub(super) col: Vec<usize>,
    a: Vec<f64>,
    b: Vec<f64>,
}

impl CsrPair {
    /// The non-zeros of `a` and `b` (banded, same dimension).
    pub(super) fn new(a: &SymBandMatrix, b: &SymBandMatrix) -> Self {
        let n = a.dim();
        let bw = a.half_bandwidth().max(b.half_bandwidth());
        let mut m = CsrPair {
            row_start: vec![0],
            col: Vec::new(),
            a: Vec::new(),
            b: Vec::new(),
        };
        for i in 0..n {
            for j in i.saturating_sub(bw)..(i + bw + 1).min(n) {
                let (va, vb) = (a.get(i, j), b.get(i, j));
                if va != 0.0 || vb != 0.0 {
                    m.col.push(j);
                    m.a.push(va);
                    m.b.push(vb);
                }
            }
            m.row_start.push(m.col.len());
        }
        m
    }

    pub(super) fn apply(&self, x: &[f64], y: &[f64], out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate() {
            let r = self.row_start[i]..self.row_start[i + 1];
            *o = self.col[r.clone()]
                .iter()
                .zip(&self.a[r.clone()])
                .zip(&self.b[r])
                .map(|((&j, &va), &vb)| va * x[j] + vb * y[j])
                .sum();
        }
    }
}

/// Dense K, C and the inverse of K̂ (the vehicle: a handful of DOFs).
#[derive(Clone, Debug)]
pub struct DenseOperators {
    stiffness: DMatrix<f64>,
    damping: DMatrix<f64>,
    inverse: DMatrix<f64>,
}

impl DenseOperators {
    /// Invert K̂ = M + c_C C + c_K K for `hht` (once).
    pub fn new(
        stiffness: &DMatrix<f64>,
        mass: &DMatrix<f64>,
        damping: &DMatrix<f64>,
        hht: &Hht,
    ) -> Result<Self, SimError> {
        let (cc, ck) = hht.effective_coefficients();
        let eff = mass + damping * cc + stiffness * ck;
        let inverse = eff.try_inverse().ok_or_else(|| {
            SimError::numerical(
                Stage::FeVehicle,
                NumericalFailure::Singular,
                "the effective matrix M + c_C D + c_K K is singular (a massless coordinate?)",
            )
        })?;
        Ok(DenseOperators {
            stiffness: stiffness.clone(),
            damping: damping.clone(),
            inverse,
        })
    }

    /// K̂⁻¹.
    pub fn inverse(&self) -> &DMatrix<f64> {
        &self.inverse
    }
}

impl StepOperators for DenseOperators {
    fn dim(&self) -> usize {
        self.stiffness.nrows()
    }

    fn damping_stiffness_product(&mut self, x: &[f64], y: &[f64], out: &mut [f64]) {
        let n = self.dim();
        for (i, o) in out.iter_mut().enumerate().take(n) {
            *o = (0..n)
                .map(|j| self.damping[(i, j)] * x[j] + self.stiffness[(i, j)] * y[j])
                .sum();
        }
    }

    fn solve(&self, b: &mut [f64]) {
        let x = &self.inverse * DVector::from_column_slice(b);
        b.copy_from_slice(x.as_slice());
    }
}
