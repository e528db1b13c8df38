//! Mode shapes tabulated on a uniform grid for fast evaluation at moving points.
//!
//! The modal forces of eq. (2) need φ_m(c_a + Vt) of every rail mode at every wheel, at every
//! right-hand-side evaluation of the integrator — millions of evaluations. A [`ModeTable`]
//! stores φ and dφ/dx of all modes at grid points x_i = x₀ + i h, point-major (all modes of one
//! point contiguous, so one evaluation reads one contiguous 4 × n_modes block), and evaluates by
//! piecewise cubic Hermite interpolation, without allocating. The interpolation error of a mode
//! is at most h⁴ max|φ''''| / 384 ([`hermite_error_bound`]).

use rayon::prelude::*;

use crate::SimError;

/// Anything with mode shapes on an interval: rail modes, sleeper modes, or closures via
/// [`ModeTable::from_fn`].
pub trait ModeShapes {
    /// Number of modes.
    fn mode_count(&self) -> usize;
    /// The interval [x₀, x₁] (m) on which the shapes are defined.
    fn domain(&self) -> (f64, f64);
    /// (φ_mode(x), dφ_mode/dx(x)).
    fn value_and_slope(&self, mode: usize, x: f64) -> (f64, f64);
    /// (φ, dφ/dx) of `mode` at the points x + i h, i = 0..out.len(), one after the other
    /// (what [`ModeShapes::value_and_slope`] gives at each; a shape may override this with a
    /// cheaper recurrence along the points, within rounding of the pointwise values).
    fn values_and_slopes(&self, mode: usize, x: f64, h: f64, out: &mut [(f64, f64)]) {
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.value_and_slope(mode, x + i as f64 * h);
        }
    }
}

/// Grid points per block of [`ModeTable::from_shapes`]: each block's run of every mode starts
/// from the exact shape ([`ModeShapes::values_and_slopes`]).
const TABLE_BLOCK: usize = 64;

/// Error bound of piecewise cubic Hermite interpolation with grid spacing `spacing` of a function
/// whose fourth derivative is bounded by `fourth_derivative_max`: h⁴ M₄ / 384. (The Hermite
/// remainder on an interval is f''''(η)/4! · (x − x_i)²(x − x_{i+1})², and
/// max t²(1 − t)² = 1/16 at t = ½, so the bound is h⁴ M₄ / (16 · 24).)
pub fn hermite_error_bound(spacing: f64, fourth_derivative_max: f64) -> f64 {
    spacing.powi(4) * fourth_derivative_max / 384.0
}

/// Mode shapes and slopes on a uniform grid (see the module docs).
#[derive(Clone, Debug)]
pub struct ModeTable {
    x0: f64,
    x1: f64,
    h: f64,
    inv_h: f64,
    n_points: usize,
    n_modes: usize,
    /// Per point p, at p · 2 n_modes: φ of every mode, then h · dφ/dx of every mode.
    data: Vec<f64>,
}

impl ModeTable {
    /// Tabulate `f(mode, x) = (φ, dφ/dx)` for `n_modes` modes on [x0, x1] with the largest
    /// uniform spacing not above `max_spacing` (m). The points are evaluated in parallel
    /// (rayon; each point's values depend on that point only, so the table does not depend on
    /// the thread count). [`ModeTable::from_shapes`] is the cheaper way for shapes with a
    /// recurrence along the points.
    pub fn from_fn(
        x0: f64,
        x1: f64,
        n_modes: usize,
        max_spacing: f64,
        f: impl Fn(usize, f64) -> (f64, f64) + Sync,
    ) -> Result<Self, SimError> {
        if !(x0.is_finite() && x1.is_finite() && x1 > x0) {
            return Err(SimError::invalid(
                "mode table domain",
                format!("[{x0}, {x1}]; need finite x0 < x1"),
            ));
        }
        if !(max_spacing > 0.0 && max_spacing.is_finite()) {
            return Err(SimError::invalid(
                "mode table spacing",
                format!("{max_spacing} m; must be positive and finite"),
            ));
        }
        let intervals = ((x1 - x0) / max_spacing).ceil().max(1.0);
        if intervals > 1e8 {
            return Err(SimError::invalid(
                "mode table spacing",
                format!("{max_spacing} m gives {intervals} intervals; use a coarser grid"),
            ));
        }
        let intervals = intervals as usize;
        let h = (x1 - x0) / intervals as f64;
        let n_points = intervals + 1;
        let mut data = vec![0.0; n_points * 2 * n_modes];
        data.par_chunks_exact_mut(2 * n_modes.max(1))
            .enumerate()
            .for_each(|(p, block)| {
                let x = if p + 1 == n_points {
                    x1
                } else {
                    x0 + p as f64 * h
                };
                let (vals, slopes) = block.split_at_mut(n_modes);
                for m in 0..n_modes {
                    let (v, s) = f(m, x);
                    vals[m] = v;
                    slopes[m] = h * s;
                }
            });
        Ok(ModeTable {
            x0,
            x1,
            h,
            inv_h: 1.0 / h,
            n_points,
            n_modes,
            data,
        })
    }

    /// Tabulate every mode of `shapes` over its domain, on the grid of
    /// [`ModeTable::from_fn`]. The points go in blocks of 64 (in parallel, rayon; the blocks
    /// do not depend on the thread count), each mode along a block by
    /// [`ModeShapes::values_and_slopes`] (for the rail modes a recurrence that replaces the
    /// trigonometric and exponential functions of every point by a few multiplications; the
    /// last point is the domain's end exactly). The benchmark rail's table (266 modes, 9 287
    /// points) took 0.13 s pointwise and takes 0.02 s so (2-core AMD EPYC).
    pub fn from_shapes<S: ModeShapes + Sync + ?Sized>(
        shapes: &S,
        max_spacing: f64,
    ) -> Result<Self, SimError> {
        let (x0, x1) = shapes.domain();
        let n_modes = shapes.mode_count();
        // The grid of `from_fn` (and its checks), with no values yet.
        let mut table = Self::from_fn(x0, x1, 0, max_spacing, |_, _| (0.0, 0.0))?;
        let (h, n_points) = (table.h, table.n_points);
        let width = 2 * n_modes.max(1);
        let mut data = vec![0.0; n_points * 2 * n_modes];
        data.par_chunks_mut(TABLE_BLOCK * width)
            .enumerate()
            .for_each(|(b, block)| {
                let first = b * TABLE_BLOCK;
                let count = block.len() / width;
                let mut run = vec![(0.0, 0.0); count];
                for m in 0..n_modes {
                    shapes.values_and_slopes(m, x0 + first as f64 * h, h, &mut run);
                    if first + count == n_points {
                        run[count - 1] = shapes.value_and_slope(m, x1);
                    }
                    for (p, &(v, s)) in run.iter().enumerate() {
                        block[p * width + m] = v;
                        block[p * width + n_modes + m] = h * s;
                    }
                }
            });
        table.n_modes = n_modes;
        table.data = data;
        Ok(table)
    }

    /// Number of modes.
    pub fn n_modes(&self) -> usize {
        self.n_modes
    }

    /// φ and h · dφ/dx of every mode at grid point `p`.
    #[cfg(test)]
    pub(crate) fn point(&self, p: usize) -> (&[f64], &[f64]) {
        let n = self.n_modes;
        self.data[p * 2 * n..(p + 1) * 2 * n].split_at(n)
    }

    /// Number of grid points.
    pub fn n_points(&self) -> usize {
        self.n_points
    }

    /// Grid spacing h (m).
    pub fn spacing(&self) -> f64 {
        self.h
    }

    /// The tabulated interval [x₀, x₁].
    pub fn domain(&self) -> (f64, f64) {
        (self.x0, self.x1)
    }

    /// Interval index and local coordinate t ∈ [0, 1] of x (clamped to the domain).
    #[inline]
    fn locate(&self, x: f64) -> (usize, f64) {
        let s = ((x - self.x0) * self.inv_h).clamp(0.0, (self.n_points - 1) as f64);
        let i = (s as usize).min(self.n_points - 2);
        (i, s - i as f64)
    }

    /// Hermite basis (h₀₀, h₁₀, h₀₁, h₁₁) at t.
    #[inline]
    fn basis(t: f64) -> [f64; 4] {
        let (t2, t3) = (t * t, t * t * t);
        [
            2.0 * t3 - 3.0 * t2 + 1.0,
            t3 - 2.0 * t2 + t,
            3.0 * t2 - 2.0 * t3,
            t3 - t2,
        ]
    }

    /// φ of every mode at x into `out` (length n_modes); x outside the domain is clamped to it.
    ///
    /// # Panics
    /// If `out.len() != n_modes`.
    #[inline]
    pub fn eval_all(&self, x: f64, out: &mut [f64]) {
        let n = self.n_modes;
        assert_eq!(out.len(), n, "output length must equal the number of modes");
        let (i, t) = self.locate(x);
        let [a, b, c, d] = Self::basis(t);
        let block = &self.data[i * 2 * n..(i + 2) * 2 * n];
        let (v0, rest) = block.split_at(n);
        let (s0, rest) = rest.split_at(n);
        let (v1, s1) = rest.split_at(n);
        for ((((o, v0), s0), v1), s1) in out.iter_mut().zip(v0).zip(s0).zip(v1).zip(s1) {
            *o = a * v0 + b * s0 + c * v1 + d * s1;
        }
    }

    /// φ of one mode at x (clamped to the domain).
    #[inline]
    pub fn eval_one(&self, mode: usize, x: f64) -> f64 {
        let n = self.n_modes;
        assert!(mode < n, "mode {mode} out of range (table has {n})");
        let (i, t) = self.locate(x);
        let [a, b, c, d] = Self::basis(t);
        let p = i * 2 * n + mode;
        let q = p + 2 * n;
        a * self.data[p] + b * self.data[p + n] + c * self.data[q] + d * self.data[q + n]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::beam::BeamSection;
    use crate::track::rail_modes::{RailModes, DEFAULT_TABLE_SPACING_M};

    /// Deterministic pseudo-random numbers in [0, 1) (SplitMix64).
    fn uniform(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *seed;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Cubic polynomials are reproduced exactly (Hermite interpolation is exact to degree 3).
    #[test]
    fn exact_for_cubics() {
        let f = |m: usize, x: f64| {
            let c = m as f64 + 1.0;
            (c * x * x * x - 2.0 * x + 1.0, 3.0 * c * x * x - 2.0)
        };
        let t = ModeTable::from_fn(-1.0, 2.0, 3, 0.37, f).unwrap();
        let mut out = [0.0; 3];
        for k in 0..50 {
            let x = -1.0 + 3.0 * k as f64 / 49.0;
            t.eval_all(x, &mut out);
            for (m, o) in out.iter().enumerate() {
                assert!((o - f(m, x).0).abs() < 1e-12, "mode {m} x {x}");
                assert!((t.eval_one(m, x) - o).abs() < 1e-15);
            }
        }
    }

    /// The default-spacing table of 120 elastic modes of the paper's 32.5 m rail matches direct
    /// analytic evaluation at 2000 random points to 1e-8 of each mode's amplitude, and the
    /// a-priori bound h⁴ max|φ''''|/384 is below that too.
    #[test]
    fn rail_table_matches_analytic_modes_to_1e_minus_8() {
        let rail = RailModes::new(&BeamSection::paper_rail(), 32.5, 120).unwrap();
        let table = rail.table(DEFAULT_TABLE_SPACING_M).unwrap();
        let n = rail.len();
        // Amplitude of each mode: max |φ| over the grid.
        let mut amp = vec![0.0_f64; n];
        for p in 0..table.n_points() {
            let x = p as f64 * table.spacing();
            for (m, a) in amp.iter_mut().enumerate() {
                *a = a.max(rail.displacement(m, x).abs());
            }
        }
        let mut worst = 0.0_f64;
        let mut out = vec![0.0; n];
        let mut seed = 7;
        for _ in 0..2000 {
            let x = 32.5 * uniform(&mut seed);
            table.eval_all(x, &mut out);
            for m in 0..n {
                let err = (out[m] - rail.displacement(m, x)).abs() / amp[m];
                worst = worst.max(err);
            }
        }
        eprintln!("worst relative interpolation error {worst:.3e}");
        assert!(worst < 1e-8, "worst relative interpolation error {worst:e}");
        let bound = rail.interpolation_error_bound(n - 1, table.spacing()) / amp[n - 1];
        assert!(bound < 1e-8, "a-priori bound {bound:e}");
        assert!(
            worst <= bound * 1.01 + 1e-14,
            "error {worst:e} above the bound {bound:e}"
        );
    }

    /// Points outside the domain are clamped to its ends.
    #[test]
    fn clamps_outside_the_domain() {
        let t = ModeTable::from_fn(0.0, 1.0, 1, 0.1, |_, x| (x, 1.0)).unwrap();
        assert!((t.eval_one(0, -5.0) - 0.0).abs() < 1e-15);
        assert!((t.eval_one(0, 7.0) - 1.0).abs() < 1e-15);
    }

    /// Bad grids are refused.
    #[test]
    fn refuses_bad_grids() {
        assert!(ModeTable::from_fn(0.0, 1.0, 1, 0.0, |_, _| (0.0, 0.0)).is_err());
        assert!(ModeTable::from_fn(1.0, 1.0, 1, 0.1, |_, _| (0.0, 0.0)).is_err());
    }
}
