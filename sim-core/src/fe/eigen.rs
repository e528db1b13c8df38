//! Lowest eigenpairs of the generalized symmetric problem K x = λ M x (λ = ω²).
//!
//! Banded problems use Sturm-sequence bisection: the number of eigenvalues below σ equals the
//! number of negative pivots of the LDLᵀ factorisation of K − σM (Sylvester's law of inertia;
//! Bathe, Finite Element Procedures; Wittrick & Williams 1971). Each eigenvalue is bisected to a relative
//! tolerance; the count also proves that none was missed. Cost: about 50 banded factorisations
//! (O(n b²) each) per eigenvalue. Eigenvectors come from inverse iteration at the converged λ.
//! A dense solver (faer) is provided for small cross-checks.

use crate::error::{NumericalFailure, Stage};
use crate::numeric::band::{negative_count_shifted, Ldlt, SymBandMatrix};
use crate::SimError;

/// Number of eigenvalues of K x = λ M x below σ (K symmetric, M symmetric positive definite).
pub fn count_below(k: &SymBandMatrix, m: &SymBandMatrix, sigma: f64) -> usize {
    negative_count_shifted(k, m, sigma, &mut Vec::new())
}

/// The `count` lowest eigenvalues λ (= ω², ascending) of K x = λ M x by Sturm-sequence
/// bisection, each to `rel_tol` relative (plus an absolute 1e-20 of the bracket's upper end, so
/// the zero eigenvalues of free-free models converge to within that of 0).
pub fn lowest_eigenvalues(
    k: &SymBandMatrix,
    m: &SymBandMatrix,
    count: usize,
    rel_tol: f64,
) -> Result<Vec<f64>, SimError> {
    check_problem(k, m, count)?;
    if !(1e-15..1.0).contains(&rel_tol) {
        return Err(SimError::invalid(
            "eigen tolerance",
            format!("{rel_tol}; allowed 1e-15 <= tol < 1"),
        ));
    }
    let (lo, hi) = initial_interval(k, m, count)?;
    let mut work = Vec::new();
    let atol = 1e-20 * hi;
    let mut lower = vec![lo; count];
    let mut upper = vec![hi; count];
    for i in 0..count {
        while upper[i] - lower[i] > rel_tol * upper[i].abs().max(lower[i].abs()) + atol {
            let mid = 0.5 * (lower[i] + upper[i]);
            let c = negative_count_shifted(k, m, mid, &mut work);
            for u in upper.iter_mut().take(c.min(count)) {
                *u = u.min(mid);
            }
            for l in lower.iter_mut().skip(c) {
                *l = l.max(mid);
            }
        }
    }
    Ok(lower
        .iter()
        .zip(&upper)
        .map(|(l, u)| 0.5 * (l + u))
        .collect())
}

fn check_problem(k: &SymBandMatrix, m: &SymBandMatrix, count: usize) -> Result<(), SimError> {
    if k.dim() != m.dim() {
        return Err(SimError::invalid(
            "eigen problem",
            format!("K is {0}x{0} but M is {1}x{1}", k.dim(), m.dim()),
        ));
    }
    if count > k.dim() {
        return Err(SimError::invalid(
            "eigen count",
            format!("{count} eigenvalues asked of a {0}-DOF model", k.dim()),
        ));
    }
    Ok(())
}

/// A bracket [lo, hi] with no eigenvalue below lo and at least `count` below hi.
fn initial_interval(
    k: &SymBandMatrix,
    m: &SymBandMatrix,
    count: usize,
) -> Result<(f64, f64), SimError> {
    let grow = |start: f64, ok: &dyn Fn(f64) -> bool| -> Option<f64> {
        let mut s = start;
        for _ in 0..400 {
            if ok(s) {
                return Some(s);
            }
            s *= 4.0;
        }
        None
    };
    let fail = || {
        SimError::numerical(
            Stage::EigenProblem,
            NumericalFailure::NoBracket,
            "no finite bracket for the eigenvalues; K must be symmetric and M positive definite",
        )
    };
    let hi = grow(1.0, &|s| count_below(k, m, s) >= count).ok_or_else(fail)?;
    let lo = grow(-1.0, &|s| count_below(k, m, s) == 0).ok_or_else(fail)?;
    Ok((lo, hi))
}

/// The M-normalised eigenvector (xᵀ M x = 1) for the eigenvalue `lambda`, by three steps of
/// inverse iteration with the shift `lambda` from a fixed start vector. The sign is arbitrary;
/// `lambda` must be an isolated eigenvalue converged well below its distance to the neighbours
/// (e.g. from [`lowest_eigenvalues`] at 1e-12).
pub fn eigenvector(k: &SymBandMatrix, m: &SymBandMatrix, lambda: f64) -> Vec<f64> {
    let n = k.dim();
    let f = Ldlt::factor_shifted_indefinite(k, m, lambda);
    let mut x: Vec<f64> = (0..n)
        .map(|i| 1.0 + 0.5 * (i as f64 * 0.618).sin())
        .collect();
    let mut mx = vec![0.0; n];
    for _ in 0..3 {
        m.mul_vec(&x, &mut mx);
        f.solve_in_place(&mut mx);
        std::mem::swap(&mut x, &mut mx);
        m.mul_vec(&x, &mut mx);
        let norm = x.iter().zip(&mx).map(|(a, b)| a * b).sum::<f64>().sqrt();
        x.iter_mut().for_each(|v| *v /= norm);
    }
    x
}

/// All eigenvalues (ascending) of K x = λ M x by a dense solve: M = L Lᵀ (Cholesky), then the
/// symmetric eigenvalues of L⁻¹ K L⁻ᵀ (faer). O(n³): for small models and cross-checks only.
pub fn dense_eigenvalues(k: &SymBandMatrix, m: &SymBandMatrix) -> Result<Vec<f64>, SimError> {
    check_problem(k, m, 0)?;
    let (kd, md) = (k.to_dense(), m.to_dense());
    let llt = md.llt(faer::Side::Lower).map_err(|e| {
        SimError::numerical(
            Stage::EigenProblem,
            NumericalFailure::NotPositiveDefinite { pivot: None },
            format!("M not positive definite: {e:?}"),
        )
    })?;
    let l = llt.L();
    let par = faer::Par::Seq;
    let mut x = kd.clone();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, x.as_mut(), par);
    let mut c = x.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, c.as_mut(), par);
    let n = c.nrows();
    let sym = faer::Mat::from_fn(n, n, |i, j| 0.5 * (c[(i, j)] + c[(j, i)]));
    sym.self_adjoint_eigenvalues(faer::Side::Lower)
        .map_err(|e| {
            SimError::numerical(
                Stage::EigenProblem,
                NumericalFailure::NotConverged {
                    iterations: None,
                    residual: None,
                },
                format!("dense eigen failed: {e:?}"),
            )
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::beam::{euler_winkler_beam, timoshenko_beam};
    use crate::track::beam::BeamSection;

    /// Sturm bisection reproduces every one of the dense eigenvalues of a 20-element Timoshenko
    /// beam (relative 1e-10 for elastic modes; the two rigid ones within 1e-9 of the first
    /// elastic one).
    #[test]
    fn sturm_bisection_matches_dense_solver() {
        let fe = timoshenko_beam(&BeamSection::paper_rail(), 2.0, 20).unwrap();
        let dense = dense_eigenvalues(&fe.stiffness, &fe.mass).unwrap();
        let n = fe.dofs();
        let band = lowest_eigenvalues(&fe.stiffness, &fe.mass, n, 1e-13).unwrap();
        for i in 0..n {
            if i < 2 {
                assert!(band[i].abs() < 1e-9 * dense[2] && dense[i].abs() < 1e-9 * dense[2]);
            } else {
                let rel = (band[i] - dense[i]).abs() / dense[i];
                assert!(rel < 1e-10, "eigenvalue {i}: {} vs {}", band[i], dense[i]);
            }
        }
    }

    /// A mass matrix that is not positive definite is a numerical failure of the eigenproblem
    /// (not an input error), of kind `NotPositiveDefinite`.
    #[test]
    fn an_indefinite_mass_matrix_is_a_not_positive_definite_failure() {
        let fe = timoshenko_beam(&BeamSection::paper_rail(), 2.0, 4).unwrap();
        let minus_m = SymBandMatrix::linear_combination(-1.0, &fe.mass, 0.0, &fe.mass);
        let e = dense_eigenvalues(&fe.stiffness, &minus_m).unwrap_err();
        assert!(
            matches!(
                e,
                SimError::Numerical {
                    stage: Stage::EigenProblem,
                    failure: NumericalFailure::NotPositiveDefinite { .. },
                    ..
                }
            ),
            "{e:?}"
        );
        assert!(e
            .to_string()
            .starts_with("eigen problem failed: M not positive definite"));
    }

    /// Inverse iteration returns an M-normalised vector satisfying K x = λ M x (residual 1e-9
    /// relative to ‖K x‖).
    #[test]
    fn inverse_iteration_gives_eigenvectors() {
        let fe = euler_winkler_beam(&BeamSection::paper_sleeper(), 2.36, 30, 67.8e6).unwrap();
        let lam = lowest_eigenvalues(&fe.stiffness, &fe.mass, 6, 1e-14).unwrap();
        for &l in &lam[2..] {
            let x = eigenvector(&fe.stiffness, &fe.mass, l);
            let n = x.len();
            let (mut kx, mut mx) = (vec![0.0; n], vec![0.0; n]);
            fe.stiffness.mul_vec(&x, &mut kx);
            fe.mass.mul_vec(&x, &mut mx);
            let norm: f64 = x.iter().zip(&mx).map(|(a, b)| a * b).sum();
            assert!((norm - 1.0).abs() < 1e-12);
            let kn = kx.iter().map(|v| v * v).sum::<f64>().sqrt();
            let res = kx
                .iter()
                .zip(&mx)
                .map(|(a, b)| (a - l * b).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(res < 1e-9 * kn, "residual {res} vs {kn}");
        }
    }

    /// Asking for more eigenvalues than DOFs is refused.
    #[test]
    fn refuses_too_many_eigenvalues() {
        let fe = timoshenko_beam(&BeamSection::paper_rail(), 1.0, 2).unwrap();
        assert!(lowest_eigenvalues(&fe.stiffness, &fe.mass, 7, 1e-10).is_err());
    }
}
