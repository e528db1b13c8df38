//! The reference solver: the contact QP solved exactly by clarabel's interior-point method.
//!
//! Unknowns are the cell forces scaled by the load, x = f / F, so that sum(x) = 1; the
//! objective is divided by F delta_s (delta_s = `approach_scale_m`):
//!
//! ```text
//! min 1/2 x' P x + q' x,  P = F C / delta_s,  q = h / delta_s,
//! s.t. 1'x = 1 (zero cone),  x >= 0 (nonnegative cone)
//! ```
//!
//! clarabel's stationarity P x + q + A'z = 0 with A = [1'; -I] gives
//! z_nonneg = P x + q + z_eq = (h + C f)/delta_s + z_eq, the scaled deformed gap, so the
//! approach is delta = -z_eq delta_s.

use crate::error::ContactError;
use crate::problem::{ContactProblem, ContactSolution, ContactSolver, SolveFailure};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use serde::{Deserialize, Serialize};
use tables::SolverKind;

/// Settings of the clarabel solve. Every field has a documented default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QpSettings {
    /// Relative gap and feasibility tolerance of the interior-point method. Default 1e-10.
    pub tolerance: f64,
    /// Iteration limit. Default 200.
    pub max_iter: u32,
    /// Threads of clarabel's KKT solve. Default 1: a sweep parallelises over cases instead.
    pub threads: u32,
    /// Largest grid the dense solve accepts. Default 6000 cells (about 0.6 GB for the matrix
    /// and its factor); a larger grid is refused with a hint instead of exhausting memory.
    pub max_cells: usize,
}

impl QpSettings {
    /// Check every field before any work; errors name the `[solver.qp]` key.
    pub fn validate(&self) -> Result<(), ContactError> {
        if !(self.tolerance > 0.0 && self.tolerance < 0.1) {
            return Err(ContactError::invalid(
                "solver.qp.tolerance",
                format!(
                    "{}; allowed 0 < tolerance < 0.1 (default 1e-10)",
                    self.tolerance
                ),
            ));
        }
        if !(1..=100_000).contains(&self.max_iter) {
            return Err(ContactError::invalid(
                "solver.qp.max_iter",
                format!("{}; allowed 1 to 100 000 (default 200)", self.max_iter),
            ));
        }
        if !(1..=1024).contains(&self.threads) {
            return Err(ContactError::invalid(
                "solver.qp.threads",
                format!("{}; allowed 1 to 1024 (default 1)", self.threads),
            ));
        }
        if !(1..=100_000).contains(&self.max_cells) {
            return Err(ContactError::invalid(
                "solver.qp.max_cells",
                format!(
                    "{}; allowed 1 to 100 000 (default 6000: the dense matrix and its factor \
                     take about 16 n^2 bytes, 0.6 GB at 6000 cells)",
                    self.max_cells
                ),
            ));
        }
        Ok(())
    }
}

impl Default for QpSettings {
    fn default() -> Self {
        QpSettings {
            tolerance: 1e-10,
            max_iter: 200,
            threads: 1,
            max_cells: 6000,
        }
    }
}

/// The clarabel (feature `faer-sparse`) solver.
#[derive(Clone, Debug, Default)]
pub struct QpSolver {
    /// Its settings.
    pub settings: QpSettings,
}

impl QpSolver {
    fn clarabel_settings(&self) -> DefaultSettings<f64> {
        let tol = self.settings.tolerance;
        DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(self.settings.max_iter)
            .tol_gap_abs(tol)
            .tol_gap_rel(tol)
            .tol_feas(tol)
            .max_threads(self.settings.threads)
            .direct_solve_method("faer".to_string())
            .build()
            .expect("constant clarabel settings are valid")
    }
}

/// Upper triangle of the dense matrix `scale * C` in compressed-column form.
fn upper_triangle(problem: &ContactProblem, scale: f64) -> CscMatrix<f64> {
    let n = problem.len();
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::with_capacity(n * (n + 1) / 2);
    let mut nzval = Vec::with_capacity(n * (n + 1) / 2);
    let mut column = vec![0.0; n];
    colptr.push(0);
    for j in 0..n {
        problem.kernel.column(j, &mut column);
        for (i, &c) in column.iter().enumerate().take(j + 1) {
            rowval.push(i);
            nzval.push(scale * c);
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(n, n, colptr, rowval, nzval)
}

/// Constraint matrix [1'; -I] (n + 1 rows).
fn constraints(n: usize) -> CscMatrix<f64> {
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::with_capacity(2 * n);
    let mut nzval = Vec::with_capacity(2 * n);
    colptr.push(0);
    for j in 0..n {
        rowval.extend([0, j + 1]);
        nzval.extend([1.0, -1.0]);
        colptr.push(rowval.len());
    }
    CscMatrix::new(n + 1, n, colptr, rowval, nzval)
}

impl ContactSolver for QpSolver {
    fn kind(&self) -> SolverKind {
        SolverKind::Qp
    }

    fn tolerance(&self) -> f64 {
        self.settings.tolerance
    }

    fn max_cells(&self) -> usize {
        self.settings.max_cells
    }

    fn solve(
        &self,
        problem: &ContactProblem,
        _start: Option<&[f64]>,
    ) -> Result<ContactSolution, SolveFailure> {
        let n = problem.len();
        if n > self.settings.max_cells {
            return Err(SolveFailure::GridTooLarge {
                cells: n,
                limit: self.settings.max_cells,
            });
        }
        let ds = problem.approach_scale_m;
        let p = upper_triangle(problem, problem.load_n / ds);
        let q: Vec<f64> = problem.gap_m.iter().map(|h| h / ds).collect();
        let a = constraints(n);
        let mut b = vec![0.0; n + 1];
        b[0] = 1.0;
        let cones = [
            SupportedConeT::ZeroConeT(1),
            SupportedConeT::NonnegativeConeT(n),
        ];
        let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, self.clarabel_settings())
            .map_err(|e| SolveFailure::QpSetup(e.to_string()))?;
        solver.solve();
        let sol = &solver.solution;
        match sol.status {
            SolverStatus::Solved => {}
            SolverStatus::MaxIterations => {
                return Err(SolveFailure::MaxIterations {
                    limit: self.settings.max_iter,
                })
            }
            status => return Err(SolveFailure::Qp(status)),
        }
        let area = problem.grid.cell_area();
        let pressure_pa = sol
            .x
            .iter()
            .map(|x| x.max(0.0) * problem.load_n / area)
            .collect();
        Ok(ContactSolution {
            pressure_pa,
            approach_m: -sol.z[0] * ds,
            iterations: sol.iterations,
        })
    }
}
