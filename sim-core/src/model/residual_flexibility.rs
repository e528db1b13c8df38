//! The static (residual) flexibility of the rail modes a model leaves out.
//!
//! # Why
//! A modal rail with N_mr elastic modes is too stiff under a point load: the rail's shear
//! deflection under a point load has a kink, and its modal series converges only like 1/N
//! (measured: 90 modes of the benchmark rail make the static deflection under a wheel mid-bay
//! 4.1 % too small against the FE track, see [`crate::fe::track`]). The modes left out have
//! natural frequencies far above the excitation, so they respond quasi-statically: at the
//! contact point x they add the deflection c_res(x) F under a force F, with the residual
//! flexibility (the "static correction" of modal synthesis; e.g. Craig & Kurdila, Fundamentals
//! of Structural Dynamics, 2006, §14.4 "mode-acceleration")
//!
//! ```text
//! c_res(x) = G(x, x) − Σ_{kept elastic m} φ_m(x)² / λ_m²,
//! ```
//!
//! where G(x, ξ) = Σ_{all elastic m} φ_m(x) φ_m(ξ) / λ_m² is the elastic flexibility of the
//! free-free rail. The contact then sees the residual spring in series with the contact
//! spring ([`crate::model`]).
//!
//! # The free-free flexibility in closed form
//! G is the static response of the free-free Timoshenko beam to a unit force at ξ balanced by
//! its own rigid-body inertia loads ("inertia relief": the load f − M Φ_r Φ_rᵀ f, Φ_r the two
//! mass-normalised rigid modes of [`crate::track::rail_modes`]), made M-orthogonal to the rigid
//! modes. With h(x) = x − L/2, a = 1/L, b = ρA c² h(ξ), m₀ = −ρI c² h(ξ) and
//! c² = 1/(ρA L³/12 + ρI L), the load is a unit force at ξ, the distributed force
//! −a − b h(x) and the distributed moment m₀; integrating V' = −q, EI ψ'' = −V − m₀ from the
//! free end x = 0 (V = EI ψ' = 0; the moment and the shear force vanish at x = L too, by
//! construction) gives, with ⟨s⟩ = max(s, 0),
//!
//! ```text
//! V(x)    = −H(x − ξ) + a x + b (x²/2 − L x/2)               (V = κGA (w' − ψ))
//! EI ψ(x) = ⟨x − ξ⟩²/2 − a x³/6 − b (x⁴/24 − L x³/12) − m₀ x²/2
//! w(x)    = [⟨x − ξ⟩³/6 − a x⁴/24 − b (x⁵/120 − L x⁴/48) − m₀ x³/6] / EI
//!         + [−⟨x − ξ⟩ + a x²/2 + b (x³/6 − L x²/4)] / κGA,
//! ```
//!
//! and G(x, ξ) = w(x) − Σ_r φ_r(x) ∫₀ᴸ (ρA φ_r w + ρI ψ_r ψ) dx (the projection integrals of
//! these piecewise polynomials by Gauss–Legendre on [0, ξ] and [ξ, L], exact). The tests check
//! G against the modal sum, which converges to it.

use nalgebra::DMatrix;

use crate::numeric::quadrature::gauss_legendre;
use crate::track::mode_table::ModeTable;
use crate::track::rail_modes::RailModes;

/// Gauss points per segment for the projection integrals (degree ≤ 6: 4 are exact).
const PROJECTION_POINTS: usize = 4;

/// The elastic flexibility G(x, ξ) (m/N) of a free-free Timoshenko beam: the displacement at
/// `x` under a unit force at `xi`, rigid-body motion removed (see the module docs).
pub fn free_free_flexibility(modes: &RailModes, x: f64, xi: f64) -> f64 {
    UnitLoad::new(modes, xi).flexibility(x)
}

/// A unit force at ξ on the free-free rail: its inertia-relieved static response and the
/// response's rigid-mode projections, so that G(x, ξ) costs one polynomial evaluation.
#[derive(Clone, Debug)]
struct UnitLoad {
    relief: InertiaRelief,
    /// ⟨Φ_0, u⟩ / √(ρA L)-scaled projection: the rigid translation to remove, φ_0(x) ⟨Φ_0, u⟩.
    translation: f64,
    /// The rigid rotation to remove per unit h(x): c² ⟨(h, 1), u⟩_M.
    rotation: f64,
}

impl UnitLoad {
    fn new(modes: &RailModes, xi: f64) -> Self {
        let s = InertiaRelief::new(modes, xi);
        let (gx, gw) = gauss_legendre(PROJECTION_POINTS);
        let (mut c0, mut c1) = (0.0, 0.0);
        for (lo, hi) in [(0.0, xi), (xi, s.length)] {
            let half = 0.5 * (hi - lo);
            for (p, w) in gx.iter().zip(&gw) {
                let t = lo + half * (1.0 + p);
                let (wt, psi) = s.response(t);
                // ⟨Φ_0, u⟩ and ⟨Φ_1, u⟩ with φ_0 = 1/√(ρAL), (φ_1, ψ_1) = −c (h(t), 1).
                c0 += w * half * s.rho_a * wt;
                c1 += w * half * (s.rho_a * (t - 0.5 * s.length) * wt + s.rho_i * psi);
            }
        }
        // u_e = u − Φ_0 ⟨Φ_0, u⟩ − Φ_1 ⟨Φ_1, u⟩; φ_0(x) φ_0 = 1/(ρA L), φ_1(x) φ_1 = c² h(x).
        UnitLoad {
            translation: c0 / (s.rho_a * s.length),
            rotation: s.c2 * c1,
            relief: s,
        }
    }

    /// G(x, ξ).
    fn flexibility(&self, x: f64) -> f64 {
        let h = x - 0.5 * self.relief.length;
        self.relief.deflection(x) - self.translation - self.rotation * h
    }
}

/// The inertia-relieved static problem for a unit force at ξ.
#[derive(Clone, Debug)]
struct InertiaRelief {
    length: f64,
    xi: f64,
    rho_a: f64,
    rho_i: f64,
    ei: f64,
    kga: f64,
    c2: f64,
    a: f64,
    b: f64,
    m0: f64,
}

impl InertiaRelief {
    fn new(modes: &RailModes, xi: f64) -> Self {
        let sec = modes.section();
        let l = modes.length();
        let (rho_a, rho_i) = (sec.mass_per_length(), sec.rotary_inertia_per_length());
        let c2 = 1.0 / (rho_a * l * l * l / 12.0 + rho_i * l);
        let h = xi - 0.5 * l;
        InertiaRelief {
            length: l,
            xi,
            rho_a,
            rho_i,
            ei: sec.bending_stiffness(),
            kga: sec.shear_stiffness(),
            c2,
            a: 1.0 / l,
            b: rho_a * c2 * h,
            m0: -rho_i * c2 * h,
        }
    }

    /// (w, ψ) at x, with w(0) = ψ(0) = 0 (before the rigid-mode projection).
    fn response(&self, x: f64) -> (f64, f64) {
        let (l, a, b, m0) = (self.length, self.a, self.b, self.m0);
        let d = (x - self.xi).max(0.0);
        let (x2, x3) = (x * x, x * x * x);
        let x4 = x2 * x2;
        let psi = (0.5 * d * d - a * x3 / 6.0 - b * (x4 / 24.0 - l * x3 / 12.0) - 0.5 * m0 * x2)
            / self.ei;
        (self.deflection(x), psi)
    }

    /// w(x) alone.
    fn deflection(&self, x: f64) -> f64 {
        let (l, a, b, m0) = (self.length, self.a, self.b, self.m0);
        let d = (x - self.xi).max(0.0);
        let (x2, x3) = (x * x, x * x * x);
        let x4 = x2 * x2;
        let bend =
            d * d * d / 6.0 - a * x4 / 24.0 - b * (x4 * x / 120.0 - l * x4 / 48.0) - m0 * x3 / 6.0;
        let shear = -d + 0.5 * a * x2 + b * (x3 / 6.0 - 0.25 * l * x2);
        bend / self.ei + shear / self.kga
    }
}

/// The residual flexibility of a rail on linear railpads: c_res(x, x) tabulated on the grid
/// of a rail [`ModeTable`] (linearly interpolated), the seat–seat matrix C_ss and the factor
/// of A = I + k_p C_ss that turns modal pad forces into corrected ones.
///
/// # The corrected interface forces (quasi-static residual, linear pads)
/// The rail displacement at an interface point is the modal one plus the residual response to
/// every interface force: seats b_j (pad forces R, up on the rail) and the contact point x_c
/// (force F, down). With g_j = c_res(b_j, x_c), c = c_res(x_c, x_c) and p the pad forces from
/// the modal compressions χ_m (p = k_p χ_m + c_p χ̇_m), the pad law on the corrected
/// compression χ_m − (C_ss R − g F) gives A R = p + k_p g F, so
///
/// ```text
/// R = R⁰ + F r₁,     R⁰ = A⁻¹ p,     r₁ = k_p A⁻¹ g,
/// v(x_c) = v_m(x_c) + gᵀ R⁰ − (c − k_p gᵀ A⁻¹ g) F,
/// ```
///
/// the contact seeing the compliance c_eff = c − k_p gᵀA⁻¹g (≥ 0, a Schur complement) in
/// series ([`crate::contact::WheelRailContact::force_in_series`]). The damper sees the modal
/// rate only (the residual's rate, of relative size c_p ω c_res ≈ 3 % at 500 Hz, is left out),
/// and so does a second wheel on the same rail (the wheels' mutual residual terms are left
/// out: the kernel c_res(x, ξ) at a bogie's wheel spacing is below 3 % of c_res(x, x)).
/// In a static equilibrium the correction is exact: the rail's flexibility is then G itself.
#[derive(Clone, Debug)]
pub struct ResidualFlexibility {
    x0: f64,
    spacing: f64,
    n_points: usize,
    n_seats: usize,
    /// Per grid point: c_res(x, x), c_eff(x), g(x) (n_seats), r₁(x) (n_seats).
    rows: Vec<f64>,
    /// A unit load at each rail seat.
    seats: Vec<UnitLoad>,
    /// φ_m(b_j) / λ_m² (0 for the rigid modes), `[j * n_modes + m]`.
    seat_phi_scaled: Vec<f64>,
    n_modes: usize,
    pad_stiffness: f64,
    /// A⁻¹ = (I + k_p C_ss)⁻¹, row-major.
    a_inverse: Vec<f64>,
    /// C_ss, for the energy.
    seat_matrix: DMatrix<f64>,
}

impl ResidualFlexibility {
    /// The residual flexibility of `modes` (tabulated in `table`) for the rail seats `seats_x`
    /// (m) on linear pads of stiffness `pad_stiffness` (N/m), tabulated on the grid of `table`.
    pub fn new(modes: &RailModes, table: &ModeTable, seats_x: &[f64], pad_stiffness: f64) -> Self {
        let (x0, x1) = table.domain();
        let n_points = table.n_points();
        let inverse_omega2: Vec<f64> = modes
            .angular_frequencies()
            .iter()
            .map(|&w| if w > 0.0 { 1.0 / (w * w) } else { 0.0 })
            .collect();
        let n_modes = table.n_modes();
        let mut phi = vec![0.0; n_modes];
        let mut seat_phi_scaled = Vec::with_capacity(seats_x.len() * n_modes);
        for &b in seats_x {
            table.eval_all(b, &mut phi);
            seat_phi_scaled.extend(phi.iter().zip(&inverse_omega2).map(|(p, w)| p * w));
        }
        let mut res = ResidualFlexibility {
            x0,
            spacing: (x1 - x0) / (n_points - 1) as f64,
            n_points,
            n_seats: seats_x.len(),
            rows: Vec::new(),
            seats: seats_x.iter().map(|&b| UnitLoad::new(modes, b)).collect(),
            seat_phi_scaled,
            n_modes,
            pad_stiffness,
            a_inverse: Vec::new(),
            seat_matrix: DMatrix::zeros(0, 0),
        };
        res.invert_seats(table, seats_x);
        res.tabulate(modes, table, &inverse_omega2);
        res
    }

    /// C_ss and A⁻¹ = (I + k_p C_ss)⁻¹ (A is symmetric positive definite: C_ss is a sum of
    /// φφᵀ/λ² over the modes left out, so positive semi-definite).
    fn invert_seats(&mut self, table: &ModeTable, seats_x: &[f64]) {
        let ns = seats_x.len();
        let mut phi = vec![0.0; table.n_modes()];
        let mut c = DMatrix::zeros(ns, ns);
        let mut col = vec![0.0; ns];
        for (k, &b) in seats_x.iter().enumerate() {
            table.eval_all(b, &mut phi);
            self.seat_kernel(b, &phi, &mut col);
            c.column_mut(k).copy_from_slice(&col);
        }
        // Symmetrise (G and the modal sum are symmetric up to rounding).
        let c = (&c + c.transpose()) * 0.5;
        let a = DMatrix::identity(ns, ns) + &c * self.pad_stiffness;
        let inverse = a
            .cholesky()
            .expect("I + k_p C_ss is positive definite")
            .inverse();
        self.a_inverse = inverse.transpose().as_slice().to_vec();
        self.seat_matrix = c;
    }

    /// The rows c_res(x, x), c_eff(x), g(x), r₁(x) on the grid.
    fn tabulate(&mut self, modes: &RailModes, table: &ModeTable, inverse_omega2: &[f64]) {
        use rayon::prelude::*;
        let ns = self.n_seats;
        let stride = self.stride();
        let mut rows = vec![0.0; self.n_points * stride];
        // Each grid point's row depends on that point only: in parallel, the same bytes
        // whatever the thread count.
        rows.par_chunks_exact_mut(stride).enumerate().for_each_init(
            || {
                let rows = vec![[0.0]; ns];
                (
                    vec![0.0; table.n_modes()],
                    vec![0.0; ns],
                    vec![0.0; ns],
                    rows,
                )
            },
            |(phi, g, r1, dots), (i, row)| {
                let x = self.x0 + self.spacing * i as f64;
                table.eval_all(x, phi);
                let kept: f64 = phi.iter().zip(inverse_omega2).map(|(p, w)| p * p * w).sum();
                let c = (free_free_flexibility(modes, x, x) - kept).max(0.0);
                self.seat_kernel_with(x, phi, g, dots);
                self.relieve(g, r1, dots);
                r1.iter_mut().for_each(|v| *v *= self.pad_stiffness);
                let stiffening: f64 = g.iter().zip(r1.iter()).map(|(a, b)| a * b).sum();
                row[0] = c;
                row[1] = (c - stiffening).max(0.0);
                row[2..2 + ns].copy_from_slice(g);
                row[2 + ns..].copy_from_slice(r1);
            },
        );
        self.rows = rows;
    }

    fn stride(&self) -> usize {
        2 + 2 * self.n_seats
    }

    /// The grid rows around x and their Catmull–Rom weights (a C¹ cubic through the grid
    /// values, Catmull & Rom 1974; the end rows are repeated at the rail ends).
    fn weights(&self, x: f64) -> ([usize; 4], [f64; 4]) {
        let u = ((x - self.x0) / self.spacing).max(0.0);
        let i = (u as usize).min(self.n_points - 2);
        let t = (u - i as f64).min(1.0);
        let (t2, t3) = (t * t, t * t * t);
        let rows = [
            i.saturating_sub(1),
            i,
            i + 1,
            (i + 2).min(self.n_points - 1),
        ];
        let w = [
            -0.5 * t + t2 - 0.5 * t3,
            1.0 - 2.5 * t2 + 1.5 * t3,
            0.5 * t + 2.0 * t2 - 1.5 * t3,
            -0.5 * t2 + 0.5 * t3,
        ];
        (rows, w)
    }

    /// Column `k` of the rows interpolated at x.
    fn interpolate(&self, x: f64, k: usize) -> f64 {
        let (rows, w) = self.weights(x);
        let st = self.stride();
        rows.iter()
            .zip(&w)
            .map(|(&i, w)| w * self.rows[i * st + k])
            .sum()
    }

    /// c_res(x, x) (m/N), x clamped to the rail.
    pub fn at(&self, x: f64) -> f64 {
        self.interpolate(x, 0)
    }

    /// g_j = c_res(b_j, x) for every seat, with `phi` the mode shapes at x (exact; the model
    /// uses the tabulated one, [`ResidualFlexibility::contact_terms`]).
    pub fn seat_kernel(&self, x: f64, phi: &[f64], g: &mut [f64]) {
        let mut kept = vec![[0.0]; g.len()];
        self.seat_kernel_with(x, phi, g, &mut kept);
    }

    /// [`ResidualFlexibility::seat_kernel`] with its scratch (`g.len()` entries).
    fn seat_kernel_with(&self, x: f64, phi: &[f64], g: &mut [f64], kept: &mut [[f64; 1]]) {
        crate::numeric::kernels::row_dots(
            &self.seat_phi_scaled[..g.len() * self.n_modes],
            self.n_modes,
            [phi],
            kept,
        );
        for (j, (gj, k)) in g.iter_mut().zip(kept.iter()).enumerate() {
            *gj = self.seats[j].flexibility(x) - k[0];
        }
    }

    /// out = A⁻¹ p (SIMD rows; `dots`: n_seats of scratch).
    fn relieve(&self, p: &[f64], out: &mut [f64], dots: &mut [[f64; 1]]) {
        crate::numeric::kernels::row_dots(&self.a_inverse, self.n_seats, [p], dots);
        out.iter_mut().zip(dots.iter()).for_each(|(o, d)| *o = d[0]);
    }

    /// p ← A⁻¹ p for both rails at once: the modal pad spring forces `[r * n_seats + s]` to
    /// the corrected R⁰ (one pass over A⁻¹ for the two rails; `tmp`: n_seats pairs of
    /// scratch).
    ///
    /// # Panics
    /// If `pad_forces` is not 2 n_seats long or `tmp` not n_seats.
    pub fn relieve_pads(&self, pad_forces: &mut [f64], tmp: &mut [[f64; 2]]) {
        let ns = self.n_seats;
        assert_eq!(pad_forces.len(), 2 * ns, "pad forces of both rails");
        let (p0, p1) = pad_forces.split_at(ns);
        crate::numeric::kernels::row_dots(&self.a_inverse, ns, [p0, p1], tmp);
        let (p0, p1) = pad_forces.split_at_mut(ns);
        for ((a, b), t) in p0.iter_mut().zip(p1.iter_mut()).zip(tmp.iter()) {
            (*a, *b) = (t[0], t[1]);
        }
    }

    /// For a contact at x and the corrected pad forces `r0` of its rail: the tabulated g(x)
    /// into `g` and r₁(x) = k_p A⁻¹ g into `r1` (interpolated linearly in the grid values,
    /// which keeps r₁ = k_p A⁻¹ g exact), and returns (gᵀR⁰, c_eff(x)). The energy's c is
    /// c_eff + gᵀr₁. An empty `r0` (no pad forces) gives gᵀR⁰ = 0.
    pub fn contact_terms(&self, x: f64, r0: &[f64], g: &mut [f64], r1: &mut [f64]) -> (f64, f64) {
        let (rows, w) = self.weights(x);
        let (ns, st) = (self.n_seats, self.stride());
        let row = |k: usize| &self.rows[rows[k] * st..(rows[k] + 1) * st];
        let rows = [row(0), row(1), row(2), row(3)];
        let c_eff: f64 = rows.iter().zip(&w).map(|(r, wi)| wi * r[1]).sum();
        crate::numeric::kernels::lincomb(g, None, 1.0, w, rows.map(|r| &r[2..2 + ns]));
        crate::numeric::kernels::lincomb(r1, None, 1.0, w, rows.map(|r| &r[2 + ns..]));
        let explicit: f64 = g.iter().zip(r0).map(|(a, b)| a * b).sum();
        (explicit, c_eff.max(0.0))
    }

    /// The relieved pad stiffness K_s = k_p A⁻¹ (n_seats × n_seats, row-major, symmetric): the
    /// corrected spring forces of one rail are R⁰ = K_s χ_m.
    pub fn relieved_stiffness(&self) -> Vec<f64> {
        self.a_inverse
            .iter()
            .map(|a| a * self.pad_stiffness)
            .collect()
    }

    /// Number of rail seats.
    pub fn seat_count(&self) -> usize {
        self.n_seats
    }

    /// ½ Rᵀ C_ss R (J): the energy the pad forces `r` of one rail store in its residual
    /// flexibility.
    pub fn seat_energy(&self, r: &[f64]) -> f64 {
        let rv = nalgebra::DVectorView::from_slice(r, r.len());
        0.5 * rv.dot(&(&self.seat_matrix * rv))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::beam::BeamSection;
    use crate::track::rail_modes::{elastic_modes_below_critical, DEFAULT_TABLE_SPACING_M};

    fn modal_sum(modes: &RailModes, x: f64, xi: f64, from: usize) -> f64 {
        let w = modes.angular_frequencies();
        (from..modes.len())
            .map(|m| modes.displacement(m, x) * modes.displacement(m, xi) / (w[m] * w[m]))
            .sum()
    }

    /// The shear-wave estimate of the diagonal tail: the modes left out are shear waves
    /// φ ≈ √(2/ρAL) cos kx with λ² ≈ (κG/ρ) k², k = nπ/L, so with cos² averaged to ½,
    /// Σ_{n>N} φ²/λ² ≈ L / (π² κGA N).
    fn shear_tail(s: &BeamSection, l: f64, n: usize) -> f64 {
        l / (std::f64::consts::PI.powi(2) * s.shear_stiffness() * n as f64)
    }

    /// G against the modal series: reciprocity; away from the load point (where the series
    /// converges fast) the sum over all modes below ω_c reproduces G; on the diagonal the
    /// remainder is the shear-wave tail.
    #[test]
    fn closed_form_flexibility_is_the_limit_of_the_modal_series() {
        let s = BeamSection::paper_rail();
        let l = 6.5;
        let n = elastic_modes_below_critical(&s, l).unwrap();
        let modes = RailModes::new(&s, l, n).unwrap();
        for &(x, xi) in &[(0.4, 2.9), (1.0, 5.9), (0.0, 6.5), (3.0, 3.6)] {
            let g = free_free_flexibility(&modes, x, xi);
            let sym = free_free_flexibility(&modes, xi, x);
            assert!(
                ((g - sym) / g.abs()).abs() < 1e-9,
                "Maxwell reciprocity {g} {sym}"
            );
            let rest = g - modal_sum(&modes, x, xi, 2);
            println!(
                "x {x} ξ {xi}: G {g:.6e}, G − Σ_{n} {rest:.2e} ({:.1e} of G)",
                rest / g
            );
            assert!(
                (rest / g).abs() < 2e-3,
                "off-diagonal series misses G by {rest:e}"
            );
        }
        for &x in &[0.9, 2.1, 3.25] {
            let g = free_free_flexibility(&modes, x, x);
            for k in [n / 2, n] {
                let rest = g - modal_sum(&modes, x, x, 2) + modal_sum(&modes, x, x, 2 + k);
                let est = shear_tail(&s, l, k);
                println!("x {x}: G {g:.4e}, tail after {k} modes {rest:.3e}, estimate {est:.3e}");
                assert!(
                    (rest / est - 1.0).abs() < 0.2,
                    "diagonal tail {rest:e} vs {est:e}"
                );
            }
        }
    }

    /// The tabulated residual of the benchmark's 32.5 m rail with 90 modes is the shear-wave
    /// tail, and it vanishes with the rail's shear flexibility.
    #[test]
    fn residual_of_the_benchmark_rail_is_the_shear_tail() {
        let s = BeamSection::paper_rail();
        let l = 32.5;
        let modes = RailModes::new(&s, l, 90).unwrap();
        let table = modes.table(DEFAULT_TABLE_SPACING_M).unwrap();
        let res = ResidualFlexibility::new(&modes, &table, &[], 0.0);
        let x = 16.25 + 0.325;
        let c = res.at(x);
        let estimate = shear_tail(&s, l, 90);
        println!("c_res mid-bay {c:.3e} m/N, shear-tail estimate {estimate:.3e}");
        assert!((c / estimate - 1.0).abs() < 0.2);
        let mut stiff = s.clone();
        stiff.shear_coefficient *= 100.0;
        let modes = RailModes::new(&stiff, l, 90).unwrap();
        let table = modes.table(DEFAULT_TABLE_SPACING_M).unwrap();
        let c_stiff = ResidualFlexibility::new(&modes, &table, &[], 0.0).at(x);
        println!("shear-stiff rail: {c_stiff:.3e} m/N");
        assert!(c_stiff < 0.2 * c);
    }
}
