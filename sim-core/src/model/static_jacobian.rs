//! The preconditioner of the static equilibrium's Newton steps
//! ([`super::Model::static_equilibrium`]), for GMRES ([`crate::numeric::gmres`]) on
//! J Δ = g, J the Jacobian of the static residual over the rails' modal coordinates, the
//! sleepers' and the vehicle's displacements (in that order, `Model::static_unknowns`).
//!
//! A dense LU of the whole J (1 048 unknowns for the benchmark wheelset, 2 092 for the car on
//! its 65 m track), and its finite differences (one residual per unknown), cost more than
//! everything else in a short run's set-up. The sleepers couple to each other only through
//! the rails (and weakly through the rail static correction's pad relief), so the
//! preconditioner is J's blocks in block Gauss–Seidel order: the LU of the block J_PP of the
//! rails and the vehicle (P: about half the unknowns, an eighth of the dense LU's flops),
//! the coupling J_SP of the sleepers to them, and each sleeper's own block J_ss:
//!
//! x_P = J_PP⁻¹ v_P,  x_s = J_ss⁻¹ (v_s − (J_SP x_P)_s) for each sleeper s.
//!
//! Building it takes a residual per P unknown and one per sleeper mode number (all sleepers
//! moved at once); GMRES then takes a few dozen finite-difference products with J for the
//! steps of a solve.

use crate::numeric::kernels::{self, SequentialLu};

/// GMRES iterations of a Newton step before the dense LU takes over.
pub(crate) const STATIC_GMRES_ITERATIONS: usize = 100;

/// The relative residual ‖J Δ − g‖₂ / ‖g‖₂ of a step's GMRES solve: an inexact Newton step
/// that cuts the static residual about a million times, within what the finite-difference
/// products resolve (about 1e-8).
pub(crate) const STATIC_GMRES_RTOL: f64 = 1e-6;

/// J's blocks, factored (module docs).
pub(crate) struct StaticPreconditioner {
    /// The unknowns of the rails and the vehicle (P), in order.
    primary: Vec<usize>,
    primary_lu: SequentialLu,
    /// The first sleeper unknown and the modes per sleeper.
    sleeper_start: usize,
    sleeper_modes: usize,
    /// Each sleeper block's inverse, row-major.
    sleeper_inverse: Vec<Vec<f64>>,
    /// J_SP: the sleeper rows over the P columns, column-major.
    coupling: Vec<f64>,
}

impl StaticPreconditioner {
    /// From J's P columns (`primary_columns`, each of all `n` rows, column-major; P the
    /// unknowns before `sleeper_start` and after the sleepers') and the sleepers' own blocks
    /// (`blocks`, `sleepers` row-major `sleeper_modes`² blocks).
    pub(crate) fn new(
        primary_columns: &[f64],
        blocks: &[f64],
        n: usize,
        sleeper_start: usize,
        sleepers: usize,
        sleeper_modes: usize,
    ) -> Self {
        let ns = sleeper_modes;
        let sleeper_end = sleeper_start + sleepers * ns;
        let primary: Vec<usize> = (0..sleeper_start).chain(sleeper_end..n).collect();
        let p = primary.len();
        assert_eq!(primary_columns.len(), n * p, "J's P columns");
        assert_eq!(blocks.len(), sleepers * ns * ns, "the sleepers' blocks");
        let primary_lu = SequentialLu::new(faer::Mat::from_fn(p, p, |i, j| {
            primary_columns[j * n + primary[i]]
        }));
        let sleeper_inverse = blocks
            .chunks_exact(ns * ns)
            .map(|b| {
                let lu = SequentialLu::new(faer::Mat::from_fn(ns, ns, |i, j| b[i * ns + j]));
                let mut inv = faer::Mat::<f64>::identity(ns, ns);
                lu.solve_in_place(&mut inv);
                (0..ns * ns).map(|k| inv[(k / ns, k % ns)]).collect()
            })
            .collect();
        let coupling = primary_columns
            .chunks_exact(n)
            .flat_map(|c| c[sleeper_start..sleeper_end].iter().copied())
            .collect();
        StaticPreconditioner {
            primary,
            primary_lu,
            sleeper_start,
            sleeper_modes,
            sleeper_inverse,
            coupling,
        }
    }

    /// out = M⁻¹ v (module docs).
    pub(crate) fn precondition(&self, v: &[f64], out: &mut [f64]) {
        let vp: Vec<f64> = self.primary.iter().map(|&i| v[i]).collect();
        let xp = self.primary_lu.solve(&vp);
        for (&i, &x) in self.primary.iter().zip(&xp) {
            out[i] = x;
        }
        let ns = self.sleeper_modes;
        let mut c = vec![0.0; self.sleeper_inverse.len() * ns];
        kernels::accumulate_rows(&self.coupling, [&xp], [&mut c]);
        let mut r = vec![0.0; ns];
        for (s, inv) in self.sleeper_inverse.iter().enumerate() {
            let o = self.sleeper_start + s * ns;
            for k in 0..ns {
                r[k] = v[o + k] - c[s * ns + k];
            }
            for k in 0..ns {
                out[o + k] = kernels::dot(&inv[k * ns..(k + 1) * ns], &r);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A block system shaped as the static one: P (4 unknowns) then 3 sleepers of 2, coupled
    /// to P; the sleepers not to each other. There the preconditioner is block Gauss–Seidel,
    /// and M⁻¹ J is the identity plus what J_PS feeds back: checked against the exact M⁻¹.
    #[test]
    fn the_preconditioner_inverts_its_lower_block_triangle() {
        let (sleepers, ns, p0) = (3, 2, 4);
        let n = p0 + sleepers * ns;
        let start = 2; // P: 0, 1 and the last two unknowns
        let mut j = vec![0.0; n * n]; // row-major
        for i in 0..n {
            j[i * n + i] = 5.0 + i as f64;
        }
        let primary: Vec<usize> = (0..start).chain(start + sleepers * ns..n).collect();
        for (a, &pi) in primary.iter().enumerate() {
            for (b, &pj) in primary.iter().enumerate() {
                if a != b {
                    j[pi * n + pj] = 0.3 * (a as f64 - b as f64);
                }
            }
            for s in 0..sleepers * ns {
                j[(start + s) * n + pi] = -0.7 + 0.1 * s as f64; // J_SP
                j[pi * n + start + s] = 0.4; // J_PS (not in M)
            }
        }
        for s in 0..sleepers {
            let o = start + s * ns;
            j[o * n + o + 1] = 0.9;
            j[(o + 1) * n + o] = -0.2;
        }
        let columns: Vec<f64> = primary
            .iter()
            .flat_map(|&c| (0..n).map(move |r| (r, c)))
            .map(|(r, c)| j[r * n + c])
            .collect();
        let blocks: Vec<f64> = (0..sleepers)
            .flat_map(|s| {
                let o = start + s * ns;
                (0..ns * ns).map(move |k| (o + k / ns, o + k % ns))
            })
            .map(|(r, c)| j[r * n + c])
            .collect();
        let pre = StaticPreconditioner::new(&columns, &blocks, n, start, sleepers, ns);
        // M: J without J_PS (the P rows' sleeper columns).
        let mut m = j.clone();
        for &pi in &primary {
            for s in 0..sleepers * ns {
                m[pi * n + start + s] = 0.0;
            }
        }
        for col in 0..n {
            let e: Vec<f64> = (0..n).map(|i| f64::from(i == col)).collect();
            let mut x = vec![0.0; n];
            pre.precondition(&e, &mut x);
            // M x = e.
            for r in 0..n {
                let mx: f64 = (0..n).map(|c| m[r * n + c] * x[c]).sum();
                assert!((mx - e[r]).abs() < 1e-13, "column {col}, row {r}: {mx}");
            }
        }
    }
}
