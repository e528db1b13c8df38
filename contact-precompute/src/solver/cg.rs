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
use crate::mesh::PARALLEL_CELLS;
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

/// Cells a vector loop of a large grid (at least [`PARALLEL_CELLS`] cells) gives one task.
/// The loop runs over chunks of this size, whose sums are added in a fixed binary tree: the
/// result depends on the data only, not on the thread count. A smaller grid is one chunk
/// (the loop on the calling thread, which in a sweep is one of the workers).
const CHUNK: usize = 1 << 14;

/// The iteration's cell arrays, all of one length; a vector loop's term sees one chunk of
/// them at a time ([`Cells::sums`]), indexed from the chunk's start.
struct Cells<'a> {
    /// Gap h of the problem (m).
    h: &'a [f64],
    /// Cell forces f (N) and their value before the step.
    f: &'a mut [f64],
    f_old: &'a mut [f64],
    /// Displacement u = C f (m), the gap g = h + u less its mean on I_c, the direction t and
    /// r = C t.
    u: &'a mut [f64],
    g: &'a mut [f64],
    t: &'a mut [f64],
    r: &'a mut [f64],
    /// 1 on the contact set I_c, 0 elsewhere.
    mask: &'a mut [f64],
    /// The preconditioner's input P g and output z.
    w: &'a mut [f64],
    z: &'a mut [f64],
}

impl Cells<'_> {
    fn len(&self) -> usize {
        self.h.len()
    }

    fn split_at(self, k: usize) -> (Self, Self) {
        let (h0, h1) = self.h.split_at(k);
        let (f0, f1) = self.f.split_at_mut(k);
        let (o0, o1) = self.f_old.split_at_mut(k);
        let (u0, u1) = self.u.split_at_mut(k);
        let (g0, g1) = self.g.split_at_mut(k);
        let (t0, t1) = self.t.split_at_mut(k);
        let (r0, r1) = self.r.split_at_mut(k);
        let (m0, m1) = self.mask.split_at_mut(k);
        let (w0, w1) = self.w.split_at_mut(k);
        let (z0, z1) = self.z.split_at_mut(k);
        (
            Cells {
                h: h0,
                f: f0,
                f_old: o0,
                u: u0,
                g: g0,
                t: t0,
                r: r0,
                mask: m0,
                w: w0,
                z: z0,
            },
            Cells {
                h: h1,
                f: f1,
                f_old: o1,
                u: u1,
                g: g1,
                t: t1,
                r: r1,
                mask: m1,
                w: w1,
                z: z1,
            },
        )
    }

    /// Sums over every cell of the K terms `term(chunk, i)` (which may also write cell i of
    /// the chunk): [`lane_sums`] per chunk of [`CHUNK`] cells on a large grid, the chunks on
    /// all cores (rayon::join) and their sums added in a fixed tree.
    fn sums<const K: usize>(
        self,
        term: &(impl Fn(&mut Cells, usize) -> [f64; K] + Sync),
    ) -> [f64; K] {
        if self.len() < PARALLEL_CELLS {
            return self.leaf_sums(term);
        }
        self.chunk_sums(term)
    }

    /// [`Self::sums`] on the calling thread. The slices are taken apart into locals and
    /// their lengths checked once, so that the loop keeps them in registers and needs no
    /// bounds checks (measured: a third fewer instructions in these loops than through
    /// `&mut self`).
    #[inline(always)]
    fn leaf_sums<const K: usize>(
        self,
        term: &(impl Fn(&mut Cells, usize) -> [f64; K] + Sync),
    ) -> [f64; K] {
        let n = self.len();
        let Cells {
            h,
            f,
            f_old,
            u,
            g,
            t,
            r,
            mask,
            w,
            z,
        } = self;
        let all = [
            f.len(),
            f_old.len(),
            u.len(),
            g.len(),
            t.len(),
            r.len(),
            mask.len(),
        ];
        assert!(all
            .iter()
            .chain([w.len(), z.len()].iter())
            .all(|&len| len == n));
        lane_sums(n, |i| {
            let mut cells = Cells {
                h,
                f: &mut *f,
                f_old: &mut *f_old,
                u: &mut *u,
                g: &mut *g,
                t: &mut *t,
                r: &mut *r,
                mask: &mut *mask,
                w: &mut *w,
                z: &mut *z,
            };
            term(&mut cells, i)
        })
    }

    fn chunk_sums<const K: usize>(
        self,
        term: &(impl Fn(&mut Cells, usize) -> [f64; K] + Sync),
    ) -> [f64; K] {
        let n = self.len();
        if n <= CHUNK {
            return self.leaf_sums(term);
        }
        // Split at a chunk boundary near the middle: the tree depends on n only.
        let mid = n.div_ceil(2 * CHUNK) * CHUNK;
        let (left, right) = self.split_at(mid);
        let (a, b) = rayon::join(|| left.chunk_sums(term), || right.chunk_sums(term));
        std::array::from_fn(|k| a[k] + b[k])
    }
}

/// The cell arrays of one solve ([`Cells`] borrows them).
struct Work {
    f: Vec<f64>,
    f_old: Vec<f64>,
    u: Vec<f64>,
    g: Vec<f64>,
    t: Vec<f64>,
    r: Vec<f64>,
    mask: Vec<f64>,
    w: Vec<f64>,
    z: Vec<f64>,
}

impl Work {
    /// Zeroed arrays of n cells for the forces `f`.
    fn new(f: Vec<f64>) -> Self {
        let n = f.len();
        let zero = || vec![0.0; n];
        Work {
            f,
            f_old: zero(),
            u: zero(),
            g: zero(),
            t: zero(),
            r: zero(),
            mask: zero(),
            w: zero(),
            z: zero(),
        }
    }

    fn cells<'a>(&'a mut self, h: &'a [f64]) -> Cells<'a> {
        Cells {
            h,
            f: &mut self.f,
            f_old: &mut self.f_old,
            u: &mut self.u,
            g: &mut self.g,
            t: &mut self.t,
            r: &mut self.r,
            mask: &mut self.mask,
            w: &mut self.w,
            z: &mut self.z,
        }
    }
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
        let h = &problem.gap_m[..];
        let conv = problem.convolution();
        let mut scratch = ConvolutionScratch::default();
        let mut f = match start {
            Some(p) if p.len() == n && p.iter().any(|&v| v > 0.0) => {
                p.iter().map(|p| p.max(0.0) * area).collect()
            }
            _ => cold_start(problem),
        };
        scale_to_load(&mut f, load);
        let mut v = Work::new(f);
        let (mut conjugate, mut g_old) = (false, 1.0);
        let mut corrections: Vec<(usize, f64)> = Vec::new();
        let pre = preconditioner(self.settings.preconditioner, problem);
        // The overlap step of a preconditioned direction scales g by M's diagonal.
        let diag = pre.as_ref().map_or(1.0, |m| m.diagonal());
        let mut pre_scratch = None;
        conv.apply(&v.f, &mut v.u, &mut scratch);
        for iteration in 1..=self.settings.max_iter {
            // 1. Gap g = h + u, its mean over the contact set (the current approach) and
            //    G = sum over I_c of (g - mean)^2, summed after the mean is taken off (the
            //    one-pass sum g^2 - nc mean^2 cancels to round-off near convergence).
            // (Branch-free loops: `mask` is 1 on the contact set, 0 elsewhere.)
            let [ncf, sum] = v.cells(h).sums(&|c, i| {
                let m = if c.f[i] > 0.0 { 1.0 } else { 0.0 };
                c.mask[i] = m;
                c.g[i] = c.u[i] + c.h[i];
                [m, m * c.g[i]]
            });
            let ncf = ncf.max(1.0);
            let mean = sum / ncf;
            let [big_g] = v.cells(h).sums(&|c, i| {
                c.g[i] -= mean;
                [c.mask[i] * c.g[i] * c.g[i]]
            });
            // 2. Conjugate direction on the contact set: t = z + beta t, z = P M P g
            //    (z = P g = g on I_c without a preconditioner), beta = <g, z> / <g, z>_old.
            let rho = match &pre {
                None => big_g,
                Some(m) => {
                    let s = pre_scratch.get_or_insert_with(ConvolutionScratch::default);
                    precondition(m, &mut v, h, s)
                }
            };
            let preconditioned = pre.is_some();
            let beta = if conjugate { rho / g_old } else { 0.0 };
            g_old = rho;
            v.cells(h).sums(&|c, i| {
                let direction = if preconditioned { c.z[i] } else { c.g[i] };
                c.t[i] = c.mask[i] * (direction + beta * c.t[i]);
                []
            });
            // 3. Step length tau = <g, t> / <r - mean(r), t> over I_c, r = C t.
            conv.apply(&v.t, &mut v.r, &mut scratch);
            // t vanishes off the contact set.
            let [num, rt, r_sum, t_sum] = v
                .cells(h)
                .sums(&|c, i| [c.g[i] * c.t[i], c.r[i] * c.t[i], c.mask[i] * c.r[i], c.t[i]]);
            let den = rt - r_sum / ncf * t_sum;
            let level = big_g <= ncf * (self.settings.tolerance * mean).powi(2);
            if den <= 0.0 || (level && conjugate) {
                // The gap is level on the contact set, whose last step opened no overlap:
                // its rms deviation there, sqrt(G / nc), is below `tolerance` of the
                // approach (the mean gap).
                return Ok(finish(problem, v.f, &v.u, iteration));
            }
            let tau = num / den;
            // 4. Projected step and overlap cells; count the cells where f departs from
            //    f - tau t (found again below only if few enough to correct u column-wise).
            let [total, moved, overlaps] = v.cells(h).sums(&|c, i| {
                c.f_old[i] = c.f[i];
                let linear = c.f[i] - tau * c.t[i];
                let clipped = linear.max(0.0);
                let overlap = clipped == 0.0 && c.g[i] < 0.0;
                let next = if overlap {
                    -tau * diag * c.g[i]
                } else {
                    clipped
                };
                c.f[i] = next;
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
                    let linear = v.f_old[i] - tau * v.t[i];
                    if v.f[i] != linear {
                        corrections.push((i, v.f[i] - linear));
                    }
                }
            }
            // 5. Back to the load, and the displacement of the new forces: u - tau C t plus
            //    the few corrected cells (exactly recomputed every 32 iterations, or when
            //    more cells moved than a product costs).
            let scale = load / total;
            let [change] = v.cells(h).sums(&|c, i| {
                c.f[i] *= scale;
                [(c.f[i] - c.f_old[i]).abs()]
            });
            let change = change / load;
            // Each corrected cell costs a full pass over u (a kernel column); beyond a few, one
            // FFT product is cheaper and also exact.
            if !sparse {
                conv.apply(&v.f, &mut v.u, &mut scratch);
            } else {
                for &(j, df) in &corrections {
                    problem.kernel.add_column(j, df, &mut v.u);
                }
                v.cells(h).sums(&|c, i| {
                    c.u[i] = scale * (c.u[i] - tau * c.r[i]);
                    []
                });
            }
            if !change.is_finite() {
                return Err(SolveFailure::NonFinite);
            }
            if change < self.settings.tolerance {
                return Ok(finish(problem, v.f, &v.u, iteration));
            }
        }
        Err(SolveFailure::MaxIterations {
            limit: self.settings.max_iter,
        })
    }
}

/// z = P M P g on the contact set (`mask`), P the mask with the mean over I_c taken off
/// (g has mean zero there already), with w = P g. Returns <g, z>.
fn precondition(m: &FftConvolution, v: &mut Work, h: &[f64], s: &mut ConvolutionScratch) -> f64 {
    v.cells(h).sums(&|c, i| {
        c.w[i] = c.mask[i] * c.g[i];
        []
    });
    m.apply(&v.w, &mut v.z, s);
    let [nc, zs] = v.cells(h).sums(&|c, i| [c.mask[i], c.mask[i] * c.z[i]]);
    let mean = zs / nc.max(1.0);
    let [rho] = v.cells(h).sums(&|c, i| {
        c.z[i] = c.mask[i] * (c.z[i] - mean);
        [c.w[i] * c.z[i]]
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Sums of a large grid's vector loop on one thread and on three: bit-equal, and equal
    /// to the plain sums to round-off; the cell writes reach every cell.
    #[test]
    fn chunked_sums_do_not_depend_on_the_thread_count() {
        let n = PARALLEL_CELLS + 12_345;
        let h: Vec<f64> = (0..n).map(|i| ((i * 7919) % 101) as f64 * 1e-6).collect();
        let f: Vec<f64> = (0..n).map(|i| ((i * 104_729) % 13) as f64 - 4.0).collect();
        let sums_on = |threads: usize| {
            let mut v = Work::new(f.clone());
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let s = pool.install(|| {
                v.cells(&h).sums(&|c, i| {
                    c.mask[i] = if c.f[i] > 0.0 { 1.0 } else { 0.0 };
                    c.g[i] = c.h[i] + c.f[i];
                    [c.mask[i], c.g[i] * c.f[i]]
                })
            });
            (s, v.g, v.mask)
        };
        let (one, g1, mask1) = sums_on(1);
        let (three, g3, mask3) = sums_on(3);
        assert!(
            one == three && g1 == g3 && mask1 == mask3,
            "{one:?} vs {three:?}"
        );
        let plain: f64 = (0..n).map(|i| (h[i] + f[i]) * f[i]).sum();
        let contact = f.iter().filter(|&&v| v > 0.0).count() as f64;
        assert_eq!(one[0], contact);
        assert!(
            (one[1] / plain - 1.0).abs() < 1e-12,
            "{} vs {plain}",
            one[1]
        );
    }
}
