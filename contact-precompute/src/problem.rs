//! The normal-contact problem as a value: what any solver needs, and what it must return.
//!
//! Kalker's variational formulation (Kalker 1990, *Three-Dimensional Elastic Bodies in Rolling
//! Contact*, ch. 5) on uniform cells with the half-space hypothesis: cell pressures p >= 0 and
//! the approach delta such that the deformed gap g = h + C f - delta satisfies g >= 0 where
//! p = 0 and g = 0 where p > 0, with the total load fixed, sum(f) = F, f = p dx dy. This is
//! the QP  min 1/2 f'Cf + h'f  s.t. f >= 0, sum(f) = F, whose equality multiplier is -delta.

use crate::influence::InfluenceKernel;
use crate::mesh::Grid;
use tables::SolverKind;

/// One contact problem: cells, undeformed gap, influence operator and total load.
#[derive(Clone, Debug)]
pub struct ContactProblem {
    /// The cells of the potential contact box.
    pub grid: Grid,
    /// Undeformed gap h at each cell centre (m), cells numbered `iy * nx + ix`.
    pub gap_m: Vec<f64>,
    /// Influence of a unit cell force on the surface displacements (m/N).
    pub kernel: InfluenceKernel,
    /// Total normal load F (N).
    pub load_n: f64,
    /// Expected size of the approach (m), used to scale the unknowns to order one.
    pub approach_scale_m: f64,
}

/// A solver's answer to a [`ContactProblem`].
#[derive(Clone, Debug, PartialEq)]
pub struct ContactSolution {
    /// Pressure on each cell (Pa), >= 0.
    pub pressure_pa: Vec<f64>,
    /// Elastic approach delta (m).
    pub approach_m: f64,
    /// Iterations the solver took.
    pub iterations: u32,
}

/// Why a solver gave up, in the solver's words.
#[derive(Clone, Debug, PartialEq)]
pub struct SolveFailure {
    /// The status the solver reported.
    pub status: String,
    /// What the user might change.
    pub hint: String,
}

/// A normal-contact solver. Both the QP (clarabel) and the CG (FFT) solvers implement it and
/// return the same result, so the sweep, tests and CLI never care which one ran.
pub trait ContactSolver: Sync {
    /// Which solver this is.
    fn kind(&self) -> SolverKind;
    /// Relative tolerance the solver runs to (recorded in table headers).
    fn tolerance(&self) -> f64;
    /// Solve `problem`.
    fn solve(&self, problem: &ContactProblem) -> Result<ContactSolution, SolveFailure>;
}

impl ContactProblem {
    /// Number of cells.
    pub fn len(&self) -> usize {
        self.gap_m.len()
    }

    /// Whether there are no cells.
    pub fn is_empty(&self) -> bool {
        self.gap_m.is_empty()
    }

    /// Deformed gap g = h + C f - delta at every cell (m), for pressures `p` and approach `delta`.
    pub fn deformed_gap(&self, pressure_pa: &[f64], approach_m: f64) -> Vec<f64> {
        let area = self.grid.cell_area();
        let forces: Vec<f64> = pressure_pa.iter().map(|p| p * area).collect();
        let mut u = vec![0.0; self.len()];
        self.kernel.apply_dense(&forces, &mut u);
        u.iter()
            .zip(&self.gap_m)
            .map(|(u, h)| h + u - approach_m)
            .collect()
    }

    /// Largest violation of the contact conditions, made dimensionless with the peak
    /// pressure and the approach: max over cells of max(-p/pmax, -g/delta, min(p/pmax, |g|/delta)).
    /// The last term is the natural residual of the complementarity p g = 0.
    pub fn complementarity_violation(&self, solution: &ContactSolution) -> f64 {
        let pmax = solution.pressure_pa.iter().fold(0.0f64, |m, &p| m.max(p));
        let delta = solution.approach_m.abs().max(f64::MIN_POSITIVE);
        let g = self.deformed_gap(&solution.pressure_pa, solution.approach_m);
        solution
            .pressure_pa
            .iter()
            .zip(&g)
            .map(|(&p, &g)| {
                let (p, g) = (p / pmax, g / delta);
                (-p).max(-g).max(p.min(g.abs()))
            })
            .fold(0.0, f64::max)
    }
}
