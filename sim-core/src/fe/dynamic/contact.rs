//! The contact in each step: the nonlinear Gauss–Seidel solve of the wheels' contact forces
//! ([`solve_contact`]) and the influence columns of K̂⁻¹ under each wheel it uses.

use nalgebra::DMatrix;

use crate::contact::WheelRailContact;
use crate::error::{NumericalFailure, Stage};
use crate::fe::track::RailPoint;
use crate::SimError;

use super::stepper::Stepper;
use super::storage::StepOperators;

/// Largest Gauss–Seidel sweeps of the contact solve (it takes two or three).
const CONTACT_SWEEPS: usize = 100;

/// Solve the contact problem F_j = law(α_j, δ*_j − Σ_k A_jk F_k), F ≥ 0, by nonlinear
/// Gauss–Seidel (module docs), warm-started from `force`. Returns the sweeps used.
pub fn solve_contact(
    contact: &WheelRailContact,
    angles: &[f64],
    delta_star: &[f64],
    flexibility: &DMatrix<f64>,
    force_scale_n: f64,
    force: &mut [f64],
) -> Result<usize, SimError> {
    let n = force.len();
    let tol = 1e-10 * force_scale_n;
    for sweep in 1..=CONTACT_SWEEPS {
        let mut change = 0.0f64;
        for j in 0..n {
            let others: f64 = (0..n)
                .filter(|&k| k != j)
                .map(|k| flexibility[(j, k)] * force[k])
                .sum();
            let d = delta_star[j] - others;
            let f = contact
                .force_in_series(angles[j], d, flexibility[(j, j)])
                .1
                .force_n;
            change = change.max((f - force[j]).abs());
            force[j] = f;
        }
        if !change.is_finite() {
            break;
        }
        if change <= tol {
            return Ok(sweep);
        }
    }
    Err(SimError::numerical(
        Stage::FeContact,
        NumericalFailure::NotConverged {
            iterations: Some(CONTACT_SWEEPS),
            residual: None,
        },
        format!(
            "the contact forces did not converge in {CONTACT_SWEEPS} sweeps (forces {force:?} N)"
        ),
    ))
}

/// The four columns of K̂⁻¹ at the DOFs of the element under a wheel, kept while the wheel
/// crosses the element.
#[derive(Clone, Debug, Default)]
pub(super) struct InfluenceColumns {
    /// (rail, element) the columns are for.
    pub(super) key: Option<(usize, usize)>,
    pub(super) columns: [Vec<f64>; 4],
}

impl InfluenceColumns {
    /// Make the columns those of `point` on rail `rail`; returns the back-substitutions done.
    pub(super) fn ensure<O: StepOperators>(
        &mut self,
        stepper: &Stepper<O>,
        rail: usize,
        point: &RailPoint,
    ) -> u64 {
        if self.key == Some((rail, point.element)) {
            return 0;
        }
        let n = stepper.operators().dim();
        for (col, &d) in self.columns.iter_mut().zip(&point.dofs) {
            col.clear();
            col.resize(n, 0.0);
            col[d] = 1.0;
            stepper.solve(col);
        }
        self.key = Some((rail, point.element));
        4
    }

    /// N_jᵀ K̂⁻¹ N_k: the shape functions `at` (on DOFs `dofs`) against these columns
    /// combined with `shape`.
    pub(super) fn flexibility(&self, shape: &[f64; 4], at: &RailPoint) -> f64 {
        let mut s = 0.0;
        for (c, col) in self.columns.iter().enumerate() {
            for (n, &d) in at.shape.iter().zip(&at.dofs) {
                s += shape[c] * n * col[d];
            }
        }
        s
    }
}

/// One wheel's contact at the current time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct WheelContact {
    /// Centre position x (m).
    pub(super) x: f64,
    /// Contact point x_c (m).
    pub(super) xc: f64,
    /// Where x_c is in the mesh.
    pub(super) point: RailPoint,
    /// Contact-law angle α (rad) and rigid drop η (m).
    pub(super) alpha: f64,
    pub(super) eta: f64,
    /// Rail irregularity at x_c (m).
    pub(super) rail_irregularity: f64,
}
