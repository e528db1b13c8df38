//! Influence coefficients of the elastic half-space for uniform pressure on rectangles.
//!
//! Love (1929), "The stress produced in a semi-infinite solid by pressure on part of the
//! boundary", Phil. Trans. R. Soc. A 228; Johnson, *Contact Mechanics* §3.9, eq. (3.25).
//! The combined normal displacement of the two surfaces at (X, Y) due to a uniform pressure p
//! on the rectangle |x| <= a, |y| <= b is
//!
//! ```text
//! u(X, Y) = p / (pi E*) * I(X, Y),   I = ∫∫ dξ dη / sqrt((X-ξ)^2 + (Y-η)^2)
//! I = G(X+a, Y+b) - G(X-a, Y+b) - G(X+a, Y-b) + G(X-a, Y-b),
//! G(u, v) = u asinh(v/|u|) + v asinh(u/|v|)
//! ```
//!
//! (G differs from the textbook antiderivative u ln(v + r) + v ln(u + r) by terms in u alone
//! and v alone, which cancel in the four-corner sum; this form has no cancellation at r -> |v|.)
//! 1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2 gives the combined compliance of wheel and rail.

use crate::mesh::Grid;

/// G(u, v) of the module docs, with the u = 0 and v = 0 limits taken.
fn corner(u: f64, v: f64) -> f64 {
    let mut g = 0.0;
    if u != 0.0 {
        g += u * (v / u.abs()).asinh();
    }
    if v != 0.0 {
        g += v * (u / v.abs()).asinh();
    }
    g
}

/// ∫∫ over the rectangle |ξ| <= a, |η| <= b of 1/r, seen from (x, y) (m).
pub fn rectangle_integral(x: f64, y: f64, a: f64, b: f64) -> f64 {
    corner(x + a, y + b) - corner(x - a, y + b) - corner(x + a, y - b) + corner(x - a, y - b)
}

/// The influence of one cell on every other cell of a uniform grid: a Toeplitz kernel.
///
/// `value(di, dj)` is the combined surface displacement (m) at a cell centre offset by
/// (di dx, dj dy) from a cell carrying a total force of 1 N spread uniformly over it. By
/// symmetry it depends on |di| and |dj| only, so one quadrant is stored.
#[derive(Clone, Debug)]
pub struct InfluenceKernel {
    nx: usize,
    ny: usize,
    values: Vec<f64>,
}

impl InfluenceKernel {
    /// Kernel of `grid` for the contact modulus `effective_modulus` (Pa).
    ///
    /// The four corners of offset (di, dj) are the lattice points ((di +- 1/2) dx,
    /// (dj +- 1/2) dy), shared with the neighbouring offsets, and G is odd in each argument;
    /// so G is evaluated once per lattice point (i + 1/2, j + 1/2), i < nx, j < ny.
    pub fn new(grid: &Grid, effective_modulus: f64) -> Self {
        let (nx, ny) = (grid.nx, grid.ny);
        let (a, b) = (0.5 * grid.dx, 0.5 * grid.dy);
        // Rows of the lattice on all cores (each value is computed alone: the same whatever
        // the thread count); a small grid (a sweep's case, solved on one worker) in one task.
        let mut lattice = vec![0.0; nx * ny];
        let row = |(j, values): (usize, &mut [f64])| {
            for (i, v) in values.iter_mut().enumerate() {
                *v = corner(a + i as f64 * grid.dx, b + j as f64 * grid.dy);
            }
        };
        if nx * ny >= crate::mesh::PARALLEL_CELLS {
            use rayon::prelude::*;
            lattice.par_chunks_mut(nx).enumerate().for_each(row);
        } else {
            lattice.chunks_mut(nx).enumerate().for_each(row);
        }
        // G at corner index (i, j) for the signed lattice: index -1 is the mirror of 0.
        let g = |i: isize, j: isize| {
            let (si, ui) = if i < 0 {
                (-1.0, (-1 - i) as usize)
            } else {
                (1.0, i as usize)
            };
            let (sj, uj) = if j < 0 {
                (-1.0, (-1 - j) as usize)
            } else {
                (1.0, j as usize)
            };
            si * sj * lattice[uj * nx + ui]
        };
        let scale = 1.0 / (std::f64::consts::PI * effective_modulus * grid.dx * grid.dy);
        let mut values = Vec::with_capacity(nx * ny);
        for dj in 0..ny as isize {
            for di in 0..nx as isize {
                // Corners X +- a = (di +- 1/2) dx sit at lattice indices di and di - 1.
                let integral = g(di, dj) - g(di - 1, dj) - g(di, dj - 1) + g(di - 1, dj - 1);
                values.push(scale * integral);
            }
        }
        InfluenceKernel { nx, ny, values }
    }

    /// Displacement (m) at offset (di, dj) cells per newton on the source cell.
    #[inline]
    pub fn value(&self, di: isize, dj: isize) -> f64 {
        self.values[dj.unsigned_abs() * self.nx + di.unsigned_abs()]
    }

    /// The quadrant values, row-major in (dj, di): `quadrant()[dj * nx + di]`.
    pub fn quadrant(&self) -> &[f64] {
        &self.values
    }

    /// Grid size the kernel was built for.
    pub fn shape(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    /// Column `j` of the dense compliance matrix C (m/N): displacement at every cell due to
    /// 1 N on cell `j`. Cells are numbered `iy * nx + ix`.
    pub fn column(&self, j: usize, out: &mut [f64]) {
        let (jx, jy) = ((j % self.nx) as isize, (j / self.nx) as isize);
        for iy in 0..self.ny {
            for ix in 0..self.nx {
                out[iy * self.nx + ix] = self.value(ix as isize - jx, iy as isize - jy);
            }
        }
    }

    /// out += weight * (column `j` of C): the displacement of `weight` newtons on cell `j`.
    pub fn add_column(&self, j: usize, weight: f64, out: &mut [f64]) {
        let (jx, jy) = (j % self.nx, j / self.nx);
        for iy in 0..self.ny {
            let row = &mut out[iy * self.nx..(iy + 1) * self.nx];
            let k = &self.values[iy.abs_diff(jy) * self.nx..];
            for (ix, u) in row.iter_mut().enumerate() {
                *u += weight * k[ix.abs_diff(jx)];
            }
        }
    }

    /// u = C f for cell forces f (N): the dense O(N^2) product (the QP path; the CG solver
    /// applies the same kernel by FFT).
    pub fn apply_dense(&self, forces: &[f64], out: &mut [f64]) {
        let (nx, ny) = (self.nx as isize, self.ny as isize);
        out.iter_mut().for_each(|u| *u = 0.0);
        for (j, &f) in forces.iter().enumerate() {
            if f == 0.0 {
                continue;
            }
            let (jx, jy) = (j as isize % nx, j as isize / nx);
            for iy in 0..ny {
                let row = &mut out[(iy * nx) as usize..((iy + 1) * nx) as usize];
                let dj = (iy - jy).unsigned_abs() * self.nx;
                for (ix, u) in row.iter_mut().enumerate() {
                    *u += f * self.values[dj + (ix as isize - jx).unsigned_abs()];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tensor Gauss–Legendre quadrature of 1/r over a rectangle seen from a point outside it.
    fn quadrature(x: f64, y: f64, a: f64, b: f64) -> f64 {
        // 20-point rule on [-1, 1] built by Newton iteration on P_20.
        let n = 20;
        let mut nodes = vec![0.0; n];
        let mut weights = vec![0.0; n];
        for i in 0..n {
            let mut t = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, t);
                for k in 2..=n {
                    let p2 = ((2 * k - 1) as f64 * t * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
                let dp = n as f64 * (t * p1 - p0) / (t * t - 1.0);
                let dt = p1 / dp;
                t -= dt;
                if dt.abs() < 1e-16 {
                    nodes[i] = t;
                    weights[i] = 2.0 / ((1.0 - t * t) * dp * dp);
                    break;
                }
            }
        }
        let mut s = 0.0;
        for i in 0..n {
            for j in 0..n {
                let (xi, eta) = (a * nodes[i], b * nodes[j]);
                s += weights[i] * weights[j] / ((x - xi).powi(2) + (y - eta).powi(2)).sqrt();
            }
        }
        s * a * b
    }

    #[test]
    fn love_formula_matches_quadrature_away_from_the_rectangle() {
        for &(x, y, a, b) in &[
            (3.0, 0.5, 1.0, 0.5),
            (-2.5, -3.0, 0.7, 1.3),
            (0.0, 4.0, 2.0, 0.25),
            (10.0, 10.0, 1.0, 1.0),
        ] {
            let exact = rectangle_integral(x, y, a, b);
            let quad = quadrature(x, y, a, b);
            assert!(
                (exact / quad - 1.0).abs() < 1e-10,
                "({x}, {y}): {exact} vs {quad}"
            );
        }
    }

    #[test]
    fn centre_of_a_square_has_the_closed_form_8a_asinh1() {
        // Johnson §3.9: the centre of a square of side 2a sees I = 8 a asinh(1).
        let a = 0.37;
        assert!(
            (rectangle_integral(0.0, 0.0, a, a) / (8.0 * a * 1f64.asinh()) - 1.0).abs() < 1e-14
        );
    }

    #[test]
    fn far_field_tends_to_a_point_force() {
        // At r >> cell size, I -> area / r.
        let (a, b) = (0.5, 0.25);
        let r = 400.0;
        let i = rectangle_integral(r * 0.6, r * 0.8, a, b);
        assert!((i * r / (4.0 * a * b) - 1.0).abs() < 1e-5);
    }

    #[test]
    fn lattice_kernel_equals_the_four_corner_formula() {
        let grid = Grid {
            nx: 9,
            ny: 4,
            dx: 7e-4,
            dy: 3e-4,
            x0: 0.0,
            y0: 0.0,
        };
        let k = InfluenceKernel::new(&grid, 1e11);
        let scale = 1.0 / (std::f64::consts::PI * 1e11 * grid.dx * grid.dy);
        for dj in 0..4 {
            for di in 0..9 {
                let direct = scale
                    * rectangle_integral(
                        di as f64 * grid.dx,
                        dj as f64 * grid.dy,
                        0.5 * grid.dx,
                        0.5 * grid.dy,
                    );
                let v = k.value(di, dj);
                assert!(
                    (v / direct - 1.0).abs() < 1e-12,
                    "({di}, {dj}): {v} vs {direct}"
                );
            }
        }
    }

    #[test]
    fn dense_product_is_symmetric_and_matches_columns() {
        let grid = Grid {
            nx: 5,
            ny: 3,
            dx: 1e-3,
            dy: 0.5e-3,
            x0: 0.0,
            y0: 0.0,
        };
        let k = InfluenceKernel::new(&grid, 1e11);
        let n = 15;
        let mut col_a = vec![0.0; n];
        let mut col_b = vec![0.0; n];
        k.column(2, &mut col_a);
        k.column(11, &mut col_b);
        assert_eq!(col_a[11], col_b[2], "C is symmetric");
        let mut f = vec![0.0; n];
        f[2] = 1.0;
        let mut u = vec![0.0; n];
        k.apply_dense(&f, &mut u);
        assert_eq!(u, col_a);
    }
}
