//! The normal-contact problem as a value: what any solver needs, and what it must return.
//!
//! Kalker's variational formulation (Kalker 1990, *Three-Dimensional Elastic Bodies in Rolling
//! Contact*, ch. 5) on uniform cells with the half-space hypothesis: cell pressures p >= 0 and
//! the approach delta such that the deformed gap g = h + C f - delta satisfies g >= 0 where
//! p = 0 and g = 0 where p > 0, with the total load fixed, sum(f) = F, f = p dx dy. This is
//! the QP  min 1/2 f'Cf + h'f  s.t. f >= 0, sum(f) = F, whose equality multiplier is -delta.

use crate::convolution::{ConvolutionScratch, FftConvolution};
pub use crate::error::SolveFailure;
use crate::influence::InfluenceKernel;
use crate::mesh::Grid;
use std::sync::OnceLock;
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
    /// The FFT plan of the kernel, built on first use by [`ContactProblem::convolution`].
    pub convolution: OnceLock<FftConvolution>,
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

/// A normal-contact solver. Both the QP (clarabel) and the CG (FFT) solvers implement it and
/// return the same result, so the sweep, tests and CLI never care which one ran.
pub trait ContactSolver: Sync {
    /// Which solver this is.
    fn kind(&self) -> SolverKind;
    /// Relative tolerance the solver runs to (recorded in table headers).
    fn tolerance(&self) -> f64;
    /// Largest grid (cells) the solver accepts; the case solve refuses a larger grid before
    /// building its problem. Default: no limit.
    fn max_cells(&self) -> usize {
        usize::MAX
    }
    /// Solve `problem`, optionally starting from the cell pressures `start` (Pa), e.g. the
    /// solution at the previous load (a solver may ignore the start).
    fn solve(
        &self,
        problem: &ContactProblem,
        start: Option<&[f64]>,
    ) -> Result<ContactSolution, SolveFailure>;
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

    /// A problem on `grid` with gap `gap_m` (one value per cell).
    pub fn new(
        grid: Grid,
        gap_m: Vec<f64>,
        kernel: InfluenceKernel,
        load_n: f64,
        approach_scale_m: f64,
    ) -> Self {
        ContactProblem {
            grid,
            gap_m,
            kernel,
            load_n,
            approach_scale_m,
            convolution: OnceLock::new(),
        }
    }

    /// The kernel's FFT convolution plan (built once, on first use).
    pub fn convolution(&self) -> &FftConvolution {
        self.convolution
            .get_or_init(|| FftConvolution::new(&self.kernel))
    }

    /// Surface displacement u = C f (m) for cell forces f (N): dense for small grids, by
    /// FFT above 1024 cells.
    pub fn displacement(&self, forces: &[f64]) -> Vec<f64> {
        let mut u = vec![0.0; self.len()];
        if self.len() <= 1024 {
            self.kernel.apply_dense(forces, &mut u);
        } else {
            self.convolution()
                .apply(forces, &mut u, &mut ConvolutionScratch::default());
        }
        u
    }

    /// Deformed gap g = h + C f - delta at every cell (m), for pressures `p` and approach `delta`.
    pub fn deformed_gap(&self, pressure_pa: &[f64], approach_m: f64) -> Vec<f64> {
        let area = self.grid.cell_area();
        let forces: Vec<f64> = pressure_pa.iter().map(|p| p * area).collect();
        let u = self.displacement(&forces);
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
