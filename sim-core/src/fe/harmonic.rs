//! Harmonic response of the FE track: the reference receptance against which the modal one
//! ([`crate::frf::receptance`], the paper's section 4.2) is checked, as in the paper's Figs. 10–11
//! (an FE model with 16 Timoshenko elements per sleeper bay).
//!
//! # Method
//! For every frequency the complex symmetric system Z(ω) u = F with the dynamic stiffness
//! Z = K − ω²M + iωC of [`TrackFe`] (consistent masses, pad dashpots and distributed ballast
//! damping) is factored and solved directly — banded LDLᵀ in complex arithmetic
//! ([`Ldlt::factor_symmetric`] of a [`SymBandMatrix<c64>`]), about n b²/2 complex multiply-adds per frequency (4 530 DOFs and
//! b = 19 for the benchmark), no dense matrix and no modal truncation.
//!
//! # The loaded point between nodes
//! A unit vertical force at x inside rail element e (length l, x at a = ξl from its left node,
//! b = l − a from its right one) is applied, and the displacement read, at an extra node at x:
//! element e is replaced by two IIE Timoshenko sub-elements of lengths a and b with their
//! consistent masses, and the extra node's (w, θ) are condensed out at each ω:
//!
//! ```text
//! S = Z_BB − Z_BI Z_II⁻¹ Z_IB,   F_B = −Z_BI Z_II⁻¹ e_w,   w(x) = (Z_II⁻¹)_ww + F_Bᵀ u_B,
//! ```
//!
//! (B the element's four nodal DOFs, I the extra node's), i.e. the global Z gets S − Z_e on
//! element e's DOFs and F = F_B there. This is exactly the FE solution of the mesh refined by a
//! node at x, without re-meshing. The first term of w(x) is the dynamic response of the
//! element clamped at both ends to the load (the static clamped-element correction of
//! [`super::track::TrackStatic::rail_displacement`] at ω = 0, to which this reduces exactly:
//! S = K_e and F_B = the IIE shape functions then); the second is the shape-function
//! interpolation of the nodal response with the dynamically condensed load vector. A point on
//! a node is loaded and read on that node's w DOF.
//!
//! # Accuracy (measured, the benchmark track, x mid-bay near the centre; tests)
//! At ω = 0 the receptance equals the static solve with the clamped-element correction
//! (exact for the rail on this support, 1e-10). At ω > 0 the error is the rail mesh's: the
//! IIE element has a constant shear strain, so under inertia loads it converges at second
//! order (error ÷ 4 per halving of the elements). Against 64 elements per bay, the paper's
//! 16 per bay is within 0.5 % from 1 to 3 kHz (9e-5 at 300 Hz), except on the steep flank
//! of the pinned–pinned peak near 0.9 kHz (4 % at 900 Hz: a small frequency shift); see the
//! test `the_rail_mesh_converges_at_second_order`.

use faer::c64;

use crate::fe::element::{self, ElementMatrix};
use crate::fe::track::TrackFe;
use crate::frf::receptance::{check_on_rail, FrequencyGrid, Frf, ReceptanceSettings};
use crate::numeric::band::{Ldlt, SymBandMatrix, ZeroPivot};
use crate::track::TrackSettings;
use crate::SimError;

/// Where the unit force acts and the displacement is read.
#[derive(Clone, Copy, Debug)]
enum Point {
    /// On the rail node with this w DOF.
    Node(usize),
    /// Inside the rail element with these DOFs (w₀, θ₀, w₁, θ₁), of length `l`, at `a` from
    /// its left node.
    Inside { dofs: [usize; 4], l: f64, a: f64 },
}

/// The point receptance of the FE track at one rail point.
#[derive(Clone, Debug)]
pub struct FeReceptance<'a> {
    fe: &'a TrackFe,
    point: Point,
}

/// The condensed extra node of [`Point::Inside`] at one frequency (module docs).
struct Condensed {
    /// S − Z_e on the element's DOFs.
    delta: ElementMatrix,
    /// F_B.
    load: [f64; 4],
    /// (Z_II⁻¹)_ww: the clamped element's dynamic point receptance at x.
    clamped: f64,
}

impl<'a> FeReceptance<'a> {
    /// The receptance of rail `rail` at x (m) on `fe`.
    pub fn new(fe: &'a TrackFe, rail: usize, x_m: f64) -> Result<Self, SimError> {
        let len = fe.rail_node_x().last().copied().unwrap_or(0.0);
        check_on_rail(rail, x_m, len)?;
        let (e, xi) = fe.rail_element(x_m);
        let dofs = fe.rail_element_dofs(rail, e);
        let xs = fe.rail_node_x();
        let l = xs[e + 1] - xs[e];
        let point = if xi <= 1e-9 {
            Point::Node(dofs[0])
        } else if xi >= 1.0 - 1e-9 {
            Point::Node(dofs[2])
        } else {
            Point::Inside { dofs, l, a: xi * l }
        };
        Ok(FeReceptance { fe, point })
    }

    /// H(ω) (m/N) at angular frequency `omega` (rad/s), assembling Z in `work`.
    fn solve(&self, omega: f64, work: &mut Workspace) -> Result<c64, SimError> {
        let fe = self.fe;
        let z = &mut work.z;
        z.refill(fe.stiffness(), fe.mass(), fe.damping(), omega);
        let f = &mut work.f;
        f.clear();
        f.resize(z.dim(), c64::new(0.0, 0.0));
        match self.point {
            Point::Node(dof) => {
                f[dof] = c64::new(1.0, 0.0);
                factor(z, omega)?.solve_in_place(f);
                Ok(f[dof])
            }
            Point::Inside { dofs, l, a } => {
                let c = Condensed::new(fe, l, a, omega);
                for i in 0..4 {
                    for j in 0..=i {
                        z.add(dofs[i], dofs[j], c64::new(c.delta[i][j], 0.0));
                    }
                    f[dofs[i]] = c64::new(c.load[i], 0.0);
                }
                factor(z, omega)?.solve_in_place(f);
                let nodal: c64 = (0..4).map(|i| f[dofs[i]] * c.load[i]).sum();
                Ok(nodal + c.clamped)
            }
        }
    }

    /// H at angular frequency `omega` (rad/s), m/N; an error if Z(ω) is singular.
    pub fn at_omega(&self, omega: f64) -> Result<c64, SimError> {
        self.solve(omega, &mut Workspace::new(self.fe))
    }

    /// H on `grid`; `tick` is called after every frequency (a progress bar). An error if Z(ω)
    /// is singular at one of the frequencies.
    pub fn sweep(&self, grid: &FrequencyGrid, mut tick: impl FnMut()) -> Result<Frf, SimError> {
        let mut work = Workspace::new(self.fe);
        let f_hz = grid.frequencies_hz();
        let h_m_per_n = f_hz
            .iter()
            .map(|&f| {
                let h = self.solve(2.0 * std::f64::consts::PI * f, &mut work);
                tick();
                h
            })
            .collect::<Result<_, _>>()?;
        Ok(Frf { f_hz, h_m_per_n })
    }
}

/// The LDLᵀ factor of Z at ω (complex symmetric, not definite: a zero pivot is an error).
fn factor(z: &SymBandMatrix<c64>, omega: f64) -> Result<Ldlt<c64>, SimError> {
    Ldlt::factor_symmetric(z).map_err(|ZeroPivot { index }| {
        SimError::invalid(
            "fe receptance",
            format!(
                "the dynamic stiffness K − ω²M + iωC is singular at {:.6} Hz (zero pivot {index}); \
                 move the frequency grid off this frequency",
                omega / (2.0 * std::f64::consts::PI)
            ),
        )
    })
}

/// Storage reused across the frequencies of a sweep.
struct Workspace {
    z: SymBandMatrix<c64>,
    f: Vec<c64>,
}

impl Workspace {
    fn new(fe: &TrackFe) -> Self {
        Workspace {
            z: SymBandMatrix::dynamic_stiffness(fe.stiffness(), fe.mass(), fe.damping(), 0.0),
            f: Vec::new(),
        }
    }
}

impl Condensed {
    /// The element of length `l` split at `a`, condensed at ω (module docs).
    fn new(fe: &TrackFe, l: f64, a: f64, omega: f64) -> Self {
        let section = fe.rail_section();
        let w2 = omega * omega;
        let dyn_stiffness = |len: f64| {
            let (k, m) = (
                element::timoshenko_stiffness(section, len),
                element::timoshenko_mass(section, len),
            );
            let mut z = k;
            for i in 0..4 {
                for j in 0..4 {
                    z[i][j] -= w2 * m[i][j];
                }
            }
            z
        };
        let (z1, z2, ze) = (dyn_stiffness(a), dyn_stiffness(l - a), dyn_stiffness(l));
        // B = (w₀, θ₀, w₁, θ₁): z1's DOFs 0, 1 and z2's 2, 3; I = z1's 2, 3 = z2's 0, 1.
        let zbb = |i: usize, j: usize| match (i < 2, j < 2) {
            (true, true) => z1[i][j],
            (false, false) => z2[i][j],
            _ => 0.0,
        };
        let zbi = |i: usize, k: usize| if i < 2 { z1[i][k + 2] } else { z2[i][k] };
        let zii = [
            [z1[2][2] + z2[0][0], z1[2][3] + z2[0][1]],
            [z1[3][2] + z2[1][0], z1[3][3] + z2[1][1]],
        ];
        let det = zii[0][0] * zii[1][1] - zii[0][1] * zii[1][0];
        let inv = [
            [zii[1][1] / det, -zii[0][1] / det],
            [-zii[1][0] / det, zii[0][0] / det],
        ];
        // Z_BI Z_II⁻¹ (4 × 2).
        let zbi_inv = |i: usize, k: usize| (0..2).map(|m| zbi(i, m) * inv[m][k]).sum::<f64>();
        let mut delta = [[0.0; 4]; 4];
        let mut load = [0.0; 4];
        for i in 0..4 {
            for j in 0..4 {
                let schur: f64 = (0..2).map(|k| zbi_inv(i, k) * zbi(j, k)).sum();
                delta[i][j] = zbb(i, j) - schur - ze[i][j];
            }
            load[i] = -zbi_inv(i, 0);
        }
        Condensed {
            delta,
            load,
            clamped: inv[0][0],
        }
    }
}

/// The FE receptance of `track` (with `elements_per_bay` rail elements per bay) as `settings`
/// ask (their `rail_modes` is not used); `tick` is called after every frequency.
pub fn fe_receptance(
    track: &TrackSettings,
    settings: &ReceptanceSettings,
    elements_per_bay: usize,
    tick: impl FnMut(),
) -> Result<Frf, SimError> {
    settings.grid.validate()?;
    let x = settings.point_on(track)?;
    let fe = TrackFe::new(track, elements_per_bay)?;
    FeReceptance::new(&fe, settings.rail, x)?.sweep(&settings.grid, tick)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::track::RailLoad;
    use crate::frf::receptance::mid_bay_point;
    use crate::run::scenario::DEFAULT_ELEMENTS_PER_BAY;
    use std::f64::consts::PI;

    fn unit_up(rail: usize, x: f64) -> RailLoad {
        RailLoad {
            rail,
            x_m: x,
            load_n: -1.0,
        }
    }

    /// At ω = 0 the receptance is the static solve with the clamped-element correction, for a
    /// point inside an element and on a node (1e-10 relative).
    #[test]
    fn static_limit_is_the_static_solve_with_the_clamped_correction() {
        let t = TrackSettings::default();
        let fe = TrackFe::new(&t, DEFAULT_ELEMENTS_PER_BAY).unwrap();
        for x in [mid_bay_point(&t, 0.5 + 0.01), mid_bay_point(&t, 0.5), 0.3] {
            let h = FeReceptance::new(&fe, 0, x).unwrap().at_omega(0.0).unwrap();
            let st = fe.static_solve(&[unit_up(0, x)]).unwrap();
            let w = st.rail_displacement(0, x);
            println!("x = {x} m: H(0) = {h:.9e}, static {w:.9e}");
            assert!(h.im.abs() < 1e-14 * w.abs());
            assert!((h.re / w - 1.0).abs() < 1e-10, "{h} vs {w}");
        }
    }

    /// Rail-mesh convergence at a point on a node of every mesh (mid-bay) and at one inside
    /// an element of the coarser meshes (17/32 of the bay): against 64 elements per bay, the
    /// error of 8 and 16 elements per bay at 0.3, 1, 2 and 3 kHz. The IIE element's constant
    /// shear strain makes it second order under inertia loads (error ÷ 4 per halving); with
    /// the paper's 16 per bay it is below 0.5 % away from the 0.9 kHz pinned–pinned peak
    /// (where the steep slope turns a small frequency shift into 4 %). Measured (mid-bay,
    /// 16/bay): 8.9e-5, 4.5e-3, 4.8e-3, 4.4e-3; error ratios 8/16 per bay 3.0 to 4.6.
    #[test]
    fn the_rail_mesh_converges_at_second_order() {
        let t = TrackSettings::default();
        let meshes: Vec<TrackFe> = [8, 16, 64]
            .iter()
            .map(|&n| TrackFe::new(&t, n).unwrap())
            .collect();
        for frac in [0.5, 17.0 / 32.0] {
            let x = t.sleeper_x_m(25) + t.sleeper_spacing_m * frac;
            for f in [300.0, 1000.0, 2000.0, 3000.0] {
                let h: Vec<c64> = meshes
                    .iter()
                    .map(|m| {
                        FeReceptance::new(m, 0, x)
                            .unwrap()
                            .at_omega(2.0 * PI * f)
                            .unwrap()
                    })
                    .collect();
                let err = |i: usize| (h[i] - h[2]).norm() / h[2].norm();
                let (e8, e16) = (err(0), err(1));
                println!(
                    "x = {x:.4} m, {f} Hz: error 8/bay {e8:.2e}, 16/bay {e16:.2e} (ratio {:.2})",
                    e8 / e16
                );
                assert!(e16 < 6e-3, "{f} Hz: 16/bay error {e16}");
                assert!(
                    (2.5..6.0).contains(&(e8 / e16)),
                    "{f} Hz: order, ratio {}",
                    e8 / e16
                );
            }
        }
    }

    /// The complex banded solve satisfies Z u = F (1e-10 relative residual) near a resonance.
    #[test]
    fn the_harmonic_solution_satisfies_the_equations() {
        let t = TrackSettings {
            sleepers: 6,
            ..TrackSettings::default()
        };
        let fe = TrackFe::new(&t, 8).unwrap();
        let omega = 2.0 * PI * 1000.0;
        let z = SymBandMatrix::dynamic_stiffness(fe.stiffness(), fe.mass(), fe.damping(), omega);
        let n = z.dim();
        let f: Vec<c64> = (0..n).map(|i| c64::new((i as f64).sin(), 0.3)).collect();
        let mut u = f.clone();
        factor(&z, omega).unwrap().solve_in_place(&mut u);
        let mut r = vec![c64::new(0.0, 0.0); n];
        z.mul_vec(&u, &mut r);
        let err = r
            .iter()
            .zip(&f)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        let scale = f.iter().map(|v| v.norm()).fold(0.0, f64::max);
        assert!(err < 1e-10 * scale, "{err}");
    }
}
