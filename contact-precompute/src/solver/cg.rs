//! The fast solver: bound-constrained conjugate gradient with the total load fixed.
//!
//! Polonsky & Keer (1999), "A numerical method for solving rough contact problems based on the
//! multi-level multi-summation and conjugate gradient techniques", Wear 231, 206–219, §3,
//! with the influence operator applied by zero-padded FFT ([`crate::convolution`]). The
//! unknowns are the cell forces f >= 0 with sum(f) = F. Each iteration:
//!
//! 1. g = h + C f, minus its mean over the contact set I_c = {f > 0} (that mean is the
//!    current approach delta);
//! 2. conjugate direction t = g + beta t on I_c (beta = G/G_old, reset after an overlap step),
//!    t = 0 elsewhere;
//! 3. step tau = <g, t> / <r, t> on I_c, with r = C t minus its mean on I_c;
//! 4. f <- max(f - tau t, 0); cells with f = 0 and g < 0 (overlap) re-enter with f = -tau g,
//!    which also resets the conjugacy;
//! 5. rescale to sum(f) = F; stop when sum|f - f_old| / F < tolerance.
//!
//! C f is not recomputed each iteration: f changes by -tau t (whose image C t is already
//! known) plus the few cells the projection moved, so u = C f is updated from those, and
//! recomputed by FFT every 32 iterations or when more than a few cells moved. One FFT product per
//! iteration instead of two.
//!
//! The approach is recovered at the end as the mean of h + C f over the contact set.

use crate::convolution::ConvolutionScratch;
use crate::error::ContactError;
use crate::problem::{ContactProblem, ContactSolution, ContactSolver, SolveFailure};
use serde::{Deserialize, Serialize};
use tables::SolverKind;

/// Most cells the projection may move before u = C f is recomputed by FFT instead of being
/// corrected column by column (measured on the 256 x 256 Hertz benchmark: 4 gives the fewest
/// iterations and the shortest time of 2, 4, 8 and 24).
const MAX_SPARSE_CORRECTIONS: usize = 4;

/// Settings of the CG solve. Every field has a documented default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CgSettings {
    /// Stop when the relative change of the cell forces, sum|f - f_old| / F, falls below
    /// this. Default 1e-8 (the approach then agrees with clarabel to ~1e-8).
    pub tolerance: f64,
    /// Iteration limit. Default 20000.
    pub max_iter: u32,
    /// Largest grid a solve accepts. Default 4 194 304 cells (2^22), about 0.8 GB: a case
    /// holds about 200 bytes a cell, most of it the zero-padded FFT grid of 4x the cells
    /// (the kernel's spectrum, the transform's work space) and eight cell arrays of the
    /// iteration (measured: a 708 156-cell Hertz solve peaks at 136 MB resident, 192 bytes a
    /// cell). A larger grid is refused with a hint before it is allocated, instead of
    /// exhausting memory; the paper's table needs at most about 60 000.
    pub max_cells: usize,
}

/// Default [`CgSettings::max_cells`].
pub const CG_MAX_CELLS: usize = 1 << 22;

impl Default for CgSettings {
    fn default() -> Self {
        CgSettings {
            tolerance: 1e-8,
            max_iter: 20_000,
            max_cells: CG_MAX_CELLS,
        }
    }
}

impl CgSettings {
    /// Check every field before any work; errors name the `[solver.cg]` key.
    pub fn validate(&self) -> Result<(), ContactError> {
        if !(self.tolerance > 0.0 && self.tolerance < 0.1) {
            return Err(ContactError::invalid(
                "solver.cg.tolerance",
                format!(
                    "{}; allowed 0 < tolerance < 0.1 (default 1e-8)",
                    self.tolerance
                ),
            ));
        }
        if !(1..=10_000_000).contains(&self.max_iter) {
            return Err(ContactError::invalid(
                "solver.cg.max_iter",
                format!("{}; allowed 1 to 10 000 000 (default 20000)", self.max_iter),
            ));
        }
        if !(1..=1 << 30).contains(&self.max_cells) {
            return Err(ContactError::invalid(
                "solver.cg.max_cells",
                format!(
                    "{}; allowed 1 to 2^30 (default 2^22 = {CG_MAX_CELLS}, about 0.8 GB a case)",
                    self.max_cells
                ),
            ));
        }
        Ok(())
    }
}

/// The Polonsky–Keer CG solver.
#[derive(Clone, Debug, Default)]
pub struct CgSolver {
    /// Its settings.
    pub settings: CgSettings,
}

/// Cell forces of a cold start: the rigid interpenetration at the approach scale,
/// f ~ max(0, delta_s - h), a paraboloid like Hertz's pressure squared.
fn cold_start(problem: &ContactProblem) -> Vec<f64> {
    let ds = problem.approach_scale_m;
    let f: Vec<f64> = problem.gap_m.iter().map(|h| (ds - h).max(0.0)).collect();
    if f.iter().any(|&v| v > 0.0) {
        return f;
    }
    // No interpenetration at that depth: start on the cell(s) of smallest gap.
    let hmin = problem.gap_m.iter().fold(f64::INFINITY, |m, &h| m.min(h));
    problem
        .gap_m
        .iter()
        .map(|&h| if h <= hmin { 1.0 } else { 0.0 })
        .collect()
}

fn scale_to_load(f: &mut [f64], load: f64) {
    let total: f64 = f.iter().sum();
    if total > 0.0 {
        let s = load / total;
        f.iter_mut().for_each(|v| *v *= s);
    }
}

impl ContactSolver for CgSolver {
    fn kind(&self) -> SolverKind {
        SolverKind::Cg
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
        start: Option<&[f64]>,
    ) -> Result<ContactSolution, SolveFailure> {
        let n = problem.len();
        let area = problem.grid.cell_area();
        let load = problem.load_n;
        let h = &problem.gap_m;
        let conv = problem.convolution();
        let mut scratch = ConvolutionScratch::default();
        let mut f = match start {
            Some(p) if p.len() == n && p.iter().any(|&v| v > 0.0) => {
                p.iter().map(|p| p.max(0.0) * area).collect()
            }
            _ => cold_start(problem),
        };
        scale_to_load(&mut f, load);
        let (mut u, mut g, mut t, mut r) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut f_old = vec![0.0; n];
        let mut mask = vec![0.0; n];
        let (mut conjugate, mut g_old) = (false, 1.0);
        let mut corrections: Vec<(usize, f64)> = Vec::new();
        conv.apply(&f, &mut u, &mut scratch);
        for iteration in 1..=self.settings.max_iter {
            // 1. Gap g = h + u, its mean over the contact set (the current approach) and
            //    G = sum over I_c of (g - mean)^2 = sum g^2 - nc mean^2.
            // (Branch-free loops: `mask` is 1 on the contact set, 0 elsewhere.)
            let (mut ncf, mut sum, mut sum_sq) = (0.0, 0.0, 0.0);
            for i in 0..n {
                let m = if f[i] > 0.0 { 1.0 } else { 0.0 };
                mask[i] = m;
                g[i] = u[i] + h[i];
                sum += m * g[i];
                sum_sq += m * g[i] * g[i];
                ncf += m;
            }
            let ncf = ncf.max(1.0);
            let mean = sum / ncf;
            let big_g = (sum_sq - ncf * mean * mean).max(0.0);
            // 2. Conjugate direction on the contact set.
            let beta = if conjugate { big_g / g_old } else { 0.0 };
            g_old = big_g;
            for i in 0..n {
                g[i] -= mean;
                t[i] = mask[i] * (g[i] + beta * t[i]);
            }
            // 3. Step length tau = <g, t> / <r - mean(r), t> over I_c, r = C t.
            conv.apply(&t, &mut r, &mut scratch);
            let (mut num, mut rt, mut r_sum, mut t_sum) = (0.0, 0.0, 0.0, 0.0);
            for i in 0..n {
                // t vanishes off the contact set.
                num += g[i] * t[i];
                rt += r[i] * t[i];
                r_sum += mask[i] * r[i];
                t_sum += t[i];
            }
            let den = rt - r_sum / ncf * t_sum;
            if den <= 0.0 || big_g == 0.0 {
                // The gap is exactly level on the contact set: converged.
                return Ok(finish(problem, f, &u, iteration));
            }
            let tau = num / den;
            // 4. Projected step and overlap cells; remember where f departs from f - tau t.
            f_old.copy_from_slice(&f);
            corrections.clear();
            let mut overlap = false;
            let mut total = 0.0;
            for i in 0..n {
                let linear = f[i] - tau * t[i];
                let mut next = linear.max(0.0);
                if next == 0.0 && g[i] < 0.0 {
                    next = -tau * g[i];
                    overlap = true;
                }
                if next != linear {
                    corrections.push((i, next - linear));
                }
                f[i] = next;
                total += next;
            }
            conjugate = !overlap;
            // 5. Back to the load, and the displacement of the new forces: u - tau C t plus
            //    the few corrected cells (exactly recomputed every 32 iterations, or when
            //    more cells moved than a product costs).
            let scale = load / total;
            let mut change = 0.0;
            for i in 0..n {
                f[i] *= scale;
                change += (f[i] - f_old[i]).abs();
            }
            change /= load;
            // Each corrected cell costs a full pass over u (a kernel column); beyond a few, one
            // FFT product is cheaper and also exact.
            if iteration % 32 == 0 || corrections.len() > MAX_SPARSE_CORRECTIONS {
                conv.apply(&f, &mut u, &mut scratch);
            } else {
                for &(j, df) in &corrections {
                    problem.kernel.add_column(j, df, &mut u);
                }
                for i in 0..n {
                    u[i] = scale * (u[i] - tau * r[i]);
                }
            }
            if !change.is_finite() {
                return Err(SolveFailure {
                    status: "NumericalError (non-finite forces)".into(),
                    hint: "; check the geometry and the load".into(),
                });
            }
            if change < self.settings.tolerance {
                return Ok(finish(problem, f, &u, iteration));
            }
        }
        Err(SolveFailure {
            status: format!("MaxIterations ({})", self.settings.max_iter),
            hint: "; raise cg.max_iter or loosen cg.tolerance".into(),
        })
    }
}

/// Pressures and the approach (mean of h + u over the contact set) of the final forces f,
/// with u = C f as kept up to date by the iteration.
fn finish(problem: &ContactProblem, f: Vec<f64>, u: &[f64], iterations: u32) -> ContactSolution {
    let (mut sum, mut nc) = (0.0, 0usize);
    for i in 0..f.len() {
        if f[i] > 0.0 {
            sum += u[i] + problem.gap_m[i];
            nc += 1;
        }
    }
    let area = problem.grid.cell_area();
    ContactSolution {
        pressure_pa: f.iter().map(|f| f / area).collect(),
        approach_m: sum / nc.max(1) as f64,
        iterations,
    }
}
