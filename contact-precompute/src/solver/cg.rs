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
//! 5. rescale to sum(f) = F; stop when sum|f - f_old| / F < tolerance, or when the gap is
//!    level on the contact set, sqrt(G / n_c) < tolerance * delta, after a step that opened
//!    no overlap.
//!
//! C f is not recomputed each iteration: f changes by -tau t (whose image C t is already
//! known) plus the few cells the projection moved, so u = C f is updated from those, and
//! recomputed by FFT every 32 iterations or when more than a few cells moved. One FFT product per
//! iteration instead of two.
//!
//! The approach is recovered at the end as the mean of h + C f over the contact set.

use crate::convolution::{ConvolutionScratch, FftConvolution};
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
    /// this, or when the rms deviation of the gap on the contact set falls below this
    /// fraction of the approach. Default 1e-8 (the approach then agrees with clarabel to
    /// ~1e-8).
    pub tolerance: f64,
    /// Iteration limit. Default 20000.
    pub max_iter: u32,
    /// Largest grid a solve accepts. Default 4 194 304 cells (2^22), about 0.8 GB: a case
    /// holds about 200 bytes a cell, most of it the zero-padded FFT grid of 4x the cells
    /// (the kernel's spectrum, the transform's work space) and eight cell arrays of the
    /// iteration (measured: a 708 156-cell Hertz solve peaks at 136 MB resident, 192 bytes a
    /// cell). The Fourier preconditioner adds two cell arrays and its periodic spectrum,
    /// about 35 bytes a cell (a 1 054 935-cell Hertz solve: 164 MB without, 201 MB with). A larger grid is refused with a hint before it is allocated, instead of
    /// exhausting memory; the paper's table needs at most about 60 000.
    pub max_cells: usize,
    /// The preconditioner of the CG step on the contact set ([`Preconditioner`]). Default
    /// [`Preconditioner::DEFAULT`].
    pub preconditioner: Preconditioner,
}

/// The preconditioner z = P M P g of the CG direction, where g is the gap on the contact set
/// I_c, P masks to I_c and takes off the mean there (the load constraint), and M
/// approximates the inverse of the influence operator C. Step 2 of the iteration then reads
/// t = z + beta t with beta = <g, z> / <g_old, z_old> (preconditioned CG, e.g. Saad 2003,
/// *Iterative Methods for Sparse Linear Systems*, §9.2), and an overlap cell re-enters with
/// f = -tau d g, d the diagonal of M (without a preconditioner d = 1, Polonsky & Keer's step).
///
/// Fourier preconditioning of the contact CG is Vollebregt's (2014, "A new solver for the
/// elastic normal contact problem using conjugate gradients, deflation, and an FFT-based
/// preconditioner", J. Comput. Phys. 257, 333–351): C is block-Toeplitz, so an operator
/// diagonal in Fourier space that inverts its symbol removes most of its ill-conditioning.
/// The half-space's symbol is u(k) = 2 p(k) / (E* |k|) (Stanley & Kato 1997, "An FFT-based
/// method for rough surface contact", J. Tribol. 119, 481–485), so C's condition number
/// grows with the cells across the patch and the plain CG's iterations with its square
/// root; what the preconditioner leaves is the edge of the contact set.
///
/// Measured (free Hertz at 100 kN on N x N cells over 1.25 times the patch, tol 1e-8,
/// iterations none / fourier / fourier_padded): 128²: 42 / 17 / 33; 256²: 55 / 19 / 41;
/// 512²: 70 / 23 / 45; 1024²: 90 / 25 / 81. A fresh flat at 0° and 100 kN (7134 cells):
/// 53 / 17 / 46. Both preconditioned solves land as near a tolerance-1e-13 solve as the plain
/// one (pressure within 1e-5 of p_max, approach within 4e-9).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preconditioner {
    /// None: the plain Polonsky–Keer CG (z = P g), the solver before issue 16's
    /// preconditioner; kept for comparison.
    None,
    /// M = the half-derivative |k|, periodic on the grid (zero-padded only to a fast FFT
    /// length, not doubled): |k|^2 = (2 sin(pi kx / mx) / dx)^2 + (2 sin(pi ky / my) / dy)^2,
    /// the inverse of the half-space symbol up to a constant factor (which the CG step
    /// absorbs). Its kernel decays as 1 / r^3, so the periodic wrap-around barely matters.
    /// Costs about half a product C t (the transform is half as long each way, but the
    /// padded product transforms only the ny non-zero rows along x) and two cell arrays.
    Fourier,
    /// M = the exact inverse of C's circulant embedding on the 2x zero-padded grid, 1 / K(k)
    /// (the spectrum the product C t uses). Costs as much as a product C t, and converges
    /// worse than [`Preconditioner::Fourier`] when the patch nearly fills the grid (the
    /// embedding's wrapped offsets are not the half-space's); kept for comparison.
    FourierPadded,
}

impl Preconditioner {
    /// The default of [`CgSettings::preconditioner`].
    pub const DEFAULT: Preconditioner = Preconditioner::Fourier;
}

/// Default [`CgSettings::max_cells`].
pub const CG_MAX_CELLS: usize = 1 << 22;

impl Default for CgSettings {
    fn default() -> Self {
        CgSettings {
            tolerance: 1e-8,
            max_iter: 20_000,
            max_cells: CG_MAX_CELLS,
            preconditioner: Preconditioner::DEFAULT,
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

/// The operator M of [`Preconditioner`] for `problem`'s grid (None: no preconditioner).
fn preconditioner(kind: Preconditioner, problem: &ContactProblem) -> Option<FftConvolution> {
    let grid = &problem.grid;
    match kind {
        Preconditioner::None => None,
        Preconditioner::Fourier => Some(FftConvolution::periodic_multiplier(
            grid.nx,
            grid.ny,
            |(kx, mx), (ky, my)| {
                let sx = 2.0 * (std::f64::consts::PI * kx / mx).sin() / grid.dx;
                let sy = 2.0 * (std::f64::consts::PI * ky / my).sin() / grid.dy;
                (sx * sx + sy * sy).sqrt() * grid.dx * grid.dy
            },
        )),
        Preconditioner::FourierPadded => Some(problem.convolution().inverse()),
    }
}

/// Interleaved partial sums of the vector loops: [`lane_sums`] keeps `LANES` accumulators per
/// sum, so that the loop runs in f64 SIMD lanes (AVX: 4). The summation order is fixed, so the
/// result depends on the data only (not on the thread count or the machine).
const LANES: usize = 4;

/// Sums over i in 0..n of the K terms `term(i)` (which may also write cell i), in
/// [`LANES`] interleaved accumulators.
#[inline(always)]
fn lane_sums<const K: usize>(n: usize, mut term: impl FnMut(usize) -> [f64; K]) -> [f64; K] {
    let mut acc = [[0.0f64; LANES]; K];
    let full = n - n % LANES;
    for i in (0..full).step_by(LANES) {
        for (l, lane) in (i..i + LANES).enumerate() {
            let t = term(lane);
            for k in 0..K {
                acc[k][l] += t[k];
            }
        }
    }
    let mut out = [0.0; K];
    for k in 0..K {
        out[k] = (acc[k][0] + acc[k][1]) + (acc[k][2] + acc[k][3]);
    }
    for i in full..n {
        let t = term(i);
        for k in 0..K {
            out[k] += t[k];
        }
    }
    out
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
        let pre = preconditioner(self.settings.preconditioner, problem);
        // The overlap step of a preconditioned direction scales g by M's diagonal.
        let diag = pre.as_ref().map_or(1.0, |m| m.diagonal());
        let pre_cells = if pre.is_some() { n } else { 0 };
        let (mut w, mut z) = (vec![0.0; pre_cells], vec![0.0; pre_cells]);
        let mut pre_scratch = None;
        conv.apply(&f, &mut u, &mut scratch);
        for iteration in 1..=self.settings.max_iter {
            // 1. Gap g = h + u, its mean over the contact set (the current approach) and
            //    G = sum over I_c of (g - mean)^2, summed after the mean is taken off (the
            //    one-pass sum g^2 - nc mean^2 cancels to round-off near convergence).
            // (Branch-free loops: `mask` is 1 on the contact set, 0 elsewhere.)
            let [ncf, sum] = lane_sums(n, |i| {
                let m = if f[i] > 0.0 { 1.0 } else { 0.0 };
                mask[i] = m;
                g[i] = u[i] + h[i];
                [m, m * g[i]]
            });
            let ncf = ncf.max(1.0);
            let mean = sum / ncf;
            let [big_g] = lane_sums(n, |i| {
                g[i] -= mean;
                [mask[i] * g[i] * g[i]]
            });
            // 2. Conjugate direction on the contact set: t = z + beta t, z = P M P g
            //    (z = P g = g on I_c without a preconditioner), beta = <g, z> / <g, z>_old.
            let rho = match &pre {
                None => big_g,
                Some(m) => {
                    let s = pre_scratch.get_or_insert_with(ConvolutionScratch::default);
                    precondition(m, &mask, &g, (&mut w, &mut z), s)
                }
            };
            let direction = if pre.is_some() { &z } else { &g };
            let beta = if conjugate { rho / g_old } else { 0.0 };
            g_old = rho;
            for i in 0..n {
                t[i] = mask[i] * (direction[i] + beta * t[i]);
            }
            // 3. Step length tau = <g, t> / <r - mean(r), t> over I_c, r = C t.
            conv.apply(&t, &mut r, &mut scratch);
            // t vanishes off the contact set.
            let [num, rt, r_sum, t_sum] =
                lane_sums(n, |i| [g[i] * t[i], r[i] * t[i], mask[i] * r[i], t[i]]);
            let den = rt - r_sum / ncf * t_sum;
            let level = big_g <= ncf * (self.settings.tolerance * mean).powi(2);
            if den <= 0.0 || (level && conjugate) {
                // The gap is level on the contact set, whose last step opened no overlap:
                // its rms deviation there, sqrt(G / nc), is below `tolerance` of the
                // approach (the mean gap).
                return Ok(finish(problem, f, &u, iteration));
            }
            let tau = num / den;
            // 4. Projected step and overlap cells; count the cells where f departs from
            //    f - tau t (found again below only if few enough to correct u column-wise).
            f_old.copy_from_slice(&f);
            let [total, moved, overlaps] = lane_sums(n, |i| {
                let linear = f[i] - tau * t[i];
                let clipped = linear.max(0.0);
                let overlap = clipped == 0.0 && g[i] < 0.0;
                let next = if overlap { -tau * diag * g[i] } else { clipped };
                f[i] = next;
                [
                    next,
                    if next != linear { 1.0 } else { 0.0 },
                    if overlap { 1.0 } else { 0.0 },
                ]
            });
            conjugate = overlaps == 0.0;
            let sparse = iteration % 32 != 0 && moved <= MAX_SPARSE_CORRECTIONS as f64;
            corrections.clear();
            if sparse && moved > 0.0 {
                for i in 0..n {
                    let linear = f_old[i] - tau * t[i];
                    if f[i] != linear {
                        corrections.push((i, f[i] - linear));
                    }
                }
            }
            // 5. Back to the load, and the displacement of the new forces: u - tau C t plus
            //    the few corrected cells (exactly recomputed every 32 iterations, or when
            //    more cells moved than a product costs).
            let scale = load / total;
            let [change] = lane_sums(n, |i| {
                f[i] *= scale;
                [(f[i] - f_old[i]).abs()]
            });
            let change = change / load;
            // Each corrected cell costs a full pass over u (a kernel column); beyond a few, one
            // FFT product is cheaper and also exact.
            if !sparse {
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

/// z = P M P g on the contact set (`mask`), P the mask with the mean over I_c taken off
/// (g has mean zero there already); `w` is work space. Returns <g, z>.
fn precondition(
    m: &FftConvolution,
    mask: &[f64],
    g: &[f64],
    (w, z): (&mut [f64], &mut [f64]),
    s: &mut ConvolutionScratch,
) -> f64 {
    let n = g.len();
    for i in 0..n {
        w[i] = mask[i] * g[i];
    }
    m.apply(w, z, s);
    let [nc, zs] = lane_sums(n, |i| [mask[i], mask[i] * z[i]]);
    let mean = zs / nc.max(1.0);
    let [rho] = lane_sums(n, |i| {
        z[i] = mask[i] * (z[i] - mean);
        [w[i] * z[i]]
    });
    rho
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
