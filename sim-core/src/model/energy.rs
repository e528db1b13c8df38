//! The mechanical energy of the assembled model and its balance, for validation.
//!
//! # The energy
//!
//! With q̇ = p − 2ζω q the modal velocity of a rail or sleeper mode (the state holds p, see
//! [`crate::model`]), the energy of a state at time t is ([`Model::energy`])
//!
//! E = Σ_rail modes ½(q̇² + ω² q²) + Σ_sleeper modes ½(q̇² + ω² q²)
//!   + ½ ẇᵀ M ẇ + ½ wᵀ K w − F_extᵀ w
//!   + Σ_pads U_p(χ) + Σ_wheels U_c(δ) + V_b,
//!
//! * the sleeper modes' ½ ω² q² holds the sleeper's strain energy **and** the linear Winkler
//!   ballast's (the foundation is inside the sleeper frequencies);
//! * U_p(χ) = ∫₀^χ F_p(s, 0) ds, the pad law at zero rate: ½ k_p χ² for the linear law;
//! * U_c(δ) = ∫₀^δ F(s) ds, (2/5) k_H δ^{5/2} for Hertz (0 without contact);
//! * with the rail's static correction ([`crate::model::residual_flexibility`]; linear pads) the
//!   pads store R_s²/(2 k_p) (R_s their spring forces after the correction, so U_p of the pads'
//!   actual compression), the rails' residual flexibility ½ fᵀ C f for the interface forces
//!   f (pads up, contacts down), and δ in U_c is the contact's own share of the compression.
//!   Exact for one wheel per rail (the wheels' mutual residual terms are not in the model);
//! * V_b = −Σ_j w_j ∫₀^{u_j} c(s, 0) ds, the potential of the nonlinear-ballast corrections c
//!   (tension-less or voided sleepers) at the model's quadrature points y_j (0 for linear
//!   ballast): the model adds exactly these corrections, so V_b is exact for the model.
//!
//! # The balance
//!
//! The equations of motion (eqs. (4), (6), (7) with the interaction forces) give, term by term
//! (pad forces do work on rail and sleeper, the contact force on rail and wheel),
//!
//! dE/dt = P_in − P_diss,
//!
//! * **P_in**, the power put in by the moving contact. U_c depends on time explicitly: the
//!   compression δ = v(x_c(t)) + r(x_c(t)) − (B w + η(x(t))) is evaluated at the contact point
//!   x_c = x₀ + V t, which moves along the rail. At a fixed state,
//!   P_in = ∂U_c/∂t|_state = Σ_wheels F_c ∂δ/∂t|_state = Σ F_c V (v′(x_c) + r′(x_c) − η′(x)),
//!   where v′ = Σ φ_m′(x_c) q_m is the rail slope under the wheel. (The other terms of dU_c/dt,
//!   F_c (Σ φ_m(x_c) q̇_m − B ẇ), cancel the work of the contact force on the rail modes and on
//!   the vehicle.) It is the work the traction does to pull the wheel over a rail that is
//!   deflected or irregular ahead of it; over a level, rigid rail it is zero. It is computed
//!   as a central difference of U_c in t at the fixed state, with a time step of 1 µm of
//!   travel, from the model's own compressions ([`Model::power`]), so whatever the model's
//!   compression contains (irregularities, flats) is included.
//! * **P_diss** ≥ 0 (for the usual laws), the dissipation: Σ 2ζω q̇² over rail and sleeper
//!   modes (the sleepers' includes the linear ballast dampers), Σ_pads (F_p(χ, χ̇) − F_p(χ, 0)) χ̇,
//!   ẇᵀ D ẇ for the suspension, and −Σ_j w_j (c(u_j, u̇_j) − c(u_j, 0)) u̇_j for the ballast
//!   corrections.
//!
//! So E(t) − E(0) = W_in(t) − W_diss(t) with W = ∫ P dt; [`EnergyAudit`] integrates W_in and
//! W_diss alongside the state, to the integrator's accuracy. The identity holds exactly for
//! the continuous model; what remains in a run is the integrator's error, which falls with
//! the tolerance.
//!
//! # Limits
//!
//! * With a **contact table** the force acts at x_c = x + e(α, F), and e depends on the force:
//!   then the contact force is not the gradient of a potential, and U_c (computed by quadrature
//!   of F(α, s) over s at the current α) with P_in as above balances only approximately. The
//!   balance is exact for Hertz contact (and for tables without a pressure-centre offset).
//! * A pad law whose spring part has kinks inside [0, χ] (a `curve` law) is integrated by a
//!   composite Gauss rule, accurate to the rule; the `linear` and `tension_less` laws are
//!   integrated exactly.
//!
//! Every function here allocates (a state-sized buffer) and calls the right-hand side: they
//! are for tests and diagnostics, not for the time loop.

use crate::contact::{WheelRailContact, ROUND_WHEEL_ANGLE};
use crate::integrate::OdeSystem;
use crate::model::Model;
use crate::numeric::quadrature::gauss_legendre;
use crate::track::ballast::BallastLaw;

/// The terms of the energy of one state (J). See the module docs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energy {
    /// Σ ½ q̇² over the modes of both rails.
    pub rail_kinetic_j: f64,
    /// Σ ½ ω² q² over the modes of both rails (rail strain energy).
    pub rail_strain_j: f64,
    /// Σ ½ q̇² over the modes of every sleeper.
    pub sleeper_kinetic_j: f64,
    /// Σ ½ ω² q² over the modes of every sleeper: sleeper strain + linear ballast.
    pub sleeper_strain_j: f64,
    /// V_b, the potential of the nonlinear-ballast corrections (0 for linear ballast).
    pub ballast_correction_j: f64,
    /// Σ U_p(χ) over the railpads.
    pub railpad_j: f64,
    /// ½ ẇᵀ M ẇ.
    pub vehicle_kinetic_j: f64,
    /// ½ wᵀ K w − F_extᵀ w: suspension springs, gravity and the static top load.
    pub vehicle_potential_j: f64,
    /// Σ U_c(δ) over the wheels.
    pub contact_j: f64,
    /// ½ fᵀ C f in the rails' residual flexibility (0 without the static correction).
    pub residual_j: f64,
}

impl Energy {
    /// The total E (J).
    pub fn total_j(&self) -> f64 {
        self.rail_kinetic_j
            + self.rail_strain_j
            + self.sleeper_kinetic_j
            + self.sleeper_strain_j
            + self.ballast_correction_j
            + self.railpad_j
            + self.vehicle_kinetic_j
            + self.vehicle_potential_j
            + self.contact_j
            + self.residual_j
    }
}

/// The power terms of the balance dE/dt = P_in − P_diss at one state (W).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Power {
    /// P_in = ∂U_c/∂t at the fixed state: the work rate of the moving contact.
    pub input_w: f64,
    /// P_diss: modal, railpad, ballast and suspension damping.
    pub dissipated_w: f64,
}

/// Travel over which ∂U_c/∂t is differenced (m): small against every length of the model
/// (the 3.5 mm mode-table spacing, flats, corrugation), large against rounding.
const DIFFERENCE_TRAVEL_M: f64 = 1e-6;

/// Composite Gauss rule for ∫₀^χ F_p(s, 0) ds: panels and points per panel.
const PAD_PANELS: usize = 8;
const PAD_POINTS: usize = 3;
/// Gauss points for ∫₀^δ F(s) ds of a tabulated law (after s = δ u²).
const CONTACT_POINTS: usize = 12;

impl Model {
    /// The energy of state `y` at time `t` (see the module docs). Calls the right-hand side
    /// once (it leaves [`Model::forces`] as at (t, y)).
    pub fn energy(&mut self, t: f64, y: &[f64]) -> Energy {
        let mut dy = vec![0.0; self.dim()];
        self.rhs(t, y, &mut dy);
        let (nr, ns, n_s) = (
            self.rail_mode_count,
            self.sleeper_mode_count,
            self.sleeper_count,
        );
        let mut e = Energy::default();
        for r in 0..2 {
            let o = self.rail_offset(r);
            for m in 0..nr {
                let (q, p) = (y[o + m], y[o + nr + m]);
                let qd = p - self.track.rail_c[m] * q;
                e.rail_kinetic_j += 0.5 * qd * qd;
                e.rail_strain_j += 0.5 * self.track.rail_omega2[m] * q * q;
            }
        }
        for s in 0..n_s {
            let o = self.sleeper_offset(s);
            for n in 0..ns {
                let (q, p) = (y[o + n], y[o + ns + n]);
                let qd = p - self.track.sleeper_c[n] * q;
                e.sleeper_kinetic_j += 0.5 * qd * qd;
                e.sleeper_strain_j += 0.5 * self.track.sleeper_omega2[n] * q * q;
            }
            let law = self.ballast.law(s);
            if !law.is_linear() {
                let k = self.ballast.stiffness_n_per_m2();
                let weights = self.ballast.quadrature().weights();
                for (j, &wj) in weights.iter().enumerate() {
                    let (u, _) = self.ballast_point(y, s, j);
                    e.ballast_correction_j -= wj * correction_integral(law, k, u);
                }
            }
        }
        for r in 0..2 {
            for s in 0..n_s {
                let (chi, _) = self.pad_compression(y, r, s);
                e.railpad_j += self.pad_energy(chi);
            }
        }
        let (w, wd) = self.vehicle_state(y);
        let m = self.vehicle.mass_matrix();
        let k = self.vehicle.stiffness_matrix();
        let f_ext = self.vehicle.external_force();
        let nv = w.len();
        for i in 0..nv {
            for j in 0..nv {
                e.vehicle_kinetic_j += 0.5 * wd[i] * m[(i, j)] * wd[j];
                e.vehicle_potential_j += 0.5 * w[i] * k[(i, j)] * w[j];
            }
            e.vehicle_potential_j -= f_ext[i] * w[i];
        }
        e.contact_j = self.contact_energy(t);
        if let Some((pads, residual)) = self.corrected_interface_energy() {
            e.railpad_j = pads;
            e.residual_j = residual;
        }
        e
    }

    /// The energy that depends on the contact point at a fixed state: U_c and, with the static
    /// correction, the pads' and the residual flexibility's (from the last right-hand side).
    fn moving_energy(&self, t: f64) -> f64 {
        let (pads, residual) = self.corrected_interface_energy().unwrap_or((0.0, 0.0));
        self.contact_energy(t) + pads + residual
    }

    /// With the static correction: (Σ R_s² / 2k_p, ½ fᵀ C f) at the last right-hand side.
    fn corrected_interface_energy(&self) -> Option<(f64, f64)> {
        let res = self.rail_residual.as_ref()?;
        let (k_p, _) = self.track.pad.linear_coefficients();
        let n_s = self.sleeper_count;
        let pads = self.pad_spring.iter().map(|r| r * r / (2.0 * k_p)).sum();
        let mut residual: f64 = (0..2)
            .map(|r| res.seat_energy(&self.pad_spring[r * n_s..(r + 1) * n_s]))
            .sum();
        let (mut g, mut r1) = (vec![0.0; n_s], vec![0.0; n_s]);
        for w in 0..self.wheel_count() {
            let (f, xc) = (self.forces.contact_n[w], self.forces.contact_x_m[w]);
            if f == 0.0 {
                continue;
            }
            let spring = &self.pad_spring[self.wheel_rail[w] * n_s..][..n_s];
            // The model's (tabulated) kernel; c = c_eff + gᵀr₁ as the model implies.
            let (gr, c_eff) = res.contact_terms(xc, spring, &mut g, &mut r1);
            let c = c_eff + g.iter().zip(&r1).map(|(a, b)| a * b).sum::<f64>();
            residual += 0.5 * c * f * f - f * gr;
        }
        Some((pads, residual))
    }

    /// The power terms at state `y` and time `t` (see the module docs). Calls the right-hand
    /// side three times (at t ± h and at t, which it leaves in [`Model::forces`]).
    pub fn power(&mut self, t: f64, y: &[f64]) -> Power {
        let mut dy = vec![0.0; self.dim()];
        self.power_and_rhs(t, y, &mut dy)
    }

    /// [`Model::power`], leaving f(t, y) in `dy`.
    fn power_and_rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Power {
        let input_w = if self.speed > 0.0 {
            let h = DIFFERENCE_TRAVEL_M / self.speed;
            self.rhs(t + h, y, dy);
            let ahead = self.moving_energy(t + h);
            self.rhs(t - h, y, dy);
            let behind = self.moving_energy(t - h);
            (ahead - behind) / (2.0 * h)
        } else {
            0.0
        };
        self.rhs(t, y, dy);
        Power {
            input_w,
            dissipated_w: self.dissipation(y),
        }
    }

    /// P_diss at state `y`.
    fn dissipation(&self, y: &[f64]) -> f64 {
        let (nr, ns, n_s) = (
            self.rail_mode_count,
            self.sleeper_mode_count,
            self.sleeper_count,
        );
        let mut p = 0.0;
        for r in 0..2 {
            let o = self.rail_offset(r);
            for m in 0..nr {
                let c = self.track.rail_c[m];
                let qd = y[o + nr + m] - c * y[o + m];
                p += c * qd * qd;
            }
        }
        for s in 0..n_s {
            let o = self.sleeper_offset(s);
            for n in 0..ns {
                let c = self.track.sleeper_c[n];
                let qd = y[o + ns + n] - c * y[o + n];
                p += c * qd * qd;
            }
            let law = self.ballast.law(s);
            if !law.is_linear() {
                let (k, cw) = (
                    self.ballast.stiffness_n_per_m2(),
                    self.ballast.damping_n_s_per_m2(),
                );
                let weights = self.ballast.quadrature().weights();
                for (j, &wj) in weights.iter().enumerate() {
                    let (u, ud) = self.ballast_point(y, s, j);
                    let viscous = law.correction(k, cw, u, ud) - law.correction(k, cw, u, 0.0);
                    p -= wj * viscous * ud;
                }
            }
            for r in 0..2 {
                let (chi, chi_dot) = self.pad_compression(y, r, s);
                p +=
                    (self.track.pad.force(chi, chi_dot) - self.track.pad.force(chi, 0.0)) * chi_dot;
            }
        }
        let (_, wd) = self.vehicle_state(y);
        let d = self.vehicle.damping_matrix();
        for i in 0..wd.len() {
            for j in 0..wd.len() {
                p += wd[i] * d[(i, j)] * wd[j];
            }
        }
        p
    }

    /// (w, ẇ) of the vehicle.
    fn vehicle_state<'y>(&self, y: &'y [f64]) -> (&'y [f64], &'y [f64]) {
        let vo = self.vehicle_offset();
        let nv = self.vehicle.dof_count();
        (&y[vo..vo + nv], &y[vo + nv..vo + 2 * nv])
    }

    /// Compression χ and its rate of the pad of rail `r` at sleeper `s`.
    fn pad_compression(&self, y: &[f64], r: usize, s: usize) -> (f64, f64) {
        let (nr, ns) = (self.rail_mode_count, self.sleeper_mode_count);
        let phi = &self.track.seat_phi[s * nr..(s + 1) * nr];
        let psi = &self.track.seat_psi[r * ns..(r + 1) * ns];
        let (ro, so) = (self.rail_offset(r), self.sleeper_offset(s));
        let (mut chi, mut chi_dot) = (0.0, 0.0);
        for m in 0..nr {
            let (q, p) = (y[ro + m], y[ro + nr + m]);
            chi -= phi[m] * q;
            chi_dot -= phi[m] * (p - self.track.rail_c[m] * q);
        }
        for n in 0..ns {
            let (q, p) = (y[so + n], y[so + ns + n]);
            chi += psi[n] * q;
            chi_dot += psi[n] * (p - self.track.sleeper_c[n] * q);
        }
        (chi, chi_dot)
    }

    /// Sleeper `s`'s displacement and velocity at ballast quadrature point `j`.
    fn ballast_point(&self, y: &[f64], s: usize, j: usize) -> (f64, f64) {
        let ns = self.sleeper_mode_count;
        let psi = &self.ballast_psi[j * ns..(j + 1) * ns];
        let o = self.sleeper_offset(s);
        let (mut u, mut ud) = (0.0, 0.0);
        for n in 0..ns {
            let (q, p) = (y[o + n], y[o + ns + n]);
            u += psi[n] * q;
            ud += psi[n] * (p - self.track.sleeper_c[n] * q);
        }
        (u, ud)
    }

    /// U_p(χ) = ∫₀^χ F_p(s, 0) ds by a composite Gauss rule (exact for the linear and
    /// tension-less laws).
    fn pad_energy(&self, chi: f64) -> f64 {
        if chi == 0.0 {
            return 0.0;
        }
        let (x, w) = gauss_legendre(PAD_POINTS);
        let h = chi / PAD_PANELS as f64;
        let mut sum = 0.0;
        for panel in 0..PAD_PANELS {
            let mid = (panel as f64 + 0.5) * h;
            for (xi, wi) in x.iter().zip(&w) {
                sum += wi * self.track.pad.force(mid + 0.5 * h * xi, 0.0);
            }
        }
        0.5 * h * sum
    }

    /// Σ_wheels U_c(δ) with the compressions of the last right-hand-side call (at time `t`).
    fn contact_energy(&self, t: f64) -> f64 {
        let mut u = 0.0;
        for w in 0..self.wheel_count() {
            let delta = self.forces.compression_m[w];
            if !(delta > 0.0) {
                continue;
            }
            u += match &self.contact {
                WheelRailContact::Hertz { hertz_constant } => {
                    0.4 * hertz_constant * delta * delta * delta.sqrt()
                }
                WheelRailContact::Table { .. } => {
                    // Without a flat the model queries the round-wheel law.
                    let alpha = self
                        .irregularities
                        .flat_angle(w, self.wheel_x(w, t))
                        .unwrap_or(ROUND_WHEEL_ANGLE);
                    // s = δ u², ds = 2 δ u du: the integrand is smooth for F ∝ s^γ.
                    let (x, wt) = gauss_legendre(CONTACT_POINTS);
                    let mut sum = 0.0;
                    for (xi, wi) in x.iter().zip(&wt) {
                        let v = 0.5 * (xi + 1.0);
                        sum += 0.5 * wi * self.contact.force(alpha, delta * v * v).force_n * v;
                    }
                    2.0 * delta * sum
                }
            };
        }
        u
    }
}

/// ∫₀^u c(s, 0) ds for a nonlinear ballast law with modulus `k` (N/m²): with
/// c(s, 0) = max(0, k (−s − g)) + k s, it is k u²/2 − (k/2) max(0, −u − g)² (g = 0 for the
/// tension-less law; 0 for the linear law).
fn correction_integral(law: BallastLaw, k: f64, u: f64) -> f64 {
    let gap = match law {
        BallastLaw::Linear => return 0.0,
        BallastLaw::TensionLess => 0.0,
        BallastLaw::Voided { gap_m } => gap_m,
    };
    let pushed = (-u - gap).max(0.0);
    0.5 * k * (u * u - pushed * pushed)
}

/// The model with two more states, W_in and W_diss (J), integrated alongside:
/// dW_in/dt = P_in, dW_diss/dt = P_diss ([`Model::power`]). Then
/// E(t) − E(0) = W_in(t) − W_diss(t) checks the whole right-hand side. Each right-hand side
/// costs three of the model's.
pub struct EnergyAudit<'a> {
    /// The model.
    pub model: &'a mut Model,
}

impl EnergyAudit<'_> {
    /// The state of `audit` for the model state `y`: y, W_in = 0, W_diss = 0.
    pub fn initial_state(y: &[f64]) -> Vec<f64> {
        let mut v = y.to_vec();
        v.extend([0.0, 0.0]);
        v
    }
}

impl OdeSystem for EnergyAudit<'_> {
    fn dim(&self) -> usize {
        self.model.dim() + 2
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let n = self.model.dim();
        let p = self.model.power_and_rhs(t, &y[..n], &mut dy[..n]);
        dy[n] = p.input_w;
        dy[n + 1] = p.dissipated_w;
    }

    /// The model's weights; the works get the static wheel load (N) as weight, so that
    /// `atol` (metres) becomes the work of the static load over `atol`.
    fn atol_weights(&self, w: &mut [f64]) {
        let n = self.model.dim();
        self.model.atol_weights(&mut w[..n]);
        let p0 = self.model.vehicle.static_wheel_load_n();
        w[n] = p0;
        w[n + 1] = p0;
    }

    fn state_name(&self, i: usize) -> String {
        let n = self.model.dim();
        match i.checked_sub(n) {
            Some(0) => "work in".into(),
            Some(_) => "work dissipated".into(),
            None => self.model.state_name(i),
        }
    }

    fn regime(&self) -> u64 {
        self.model.regime()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ballast_correction_integral_is_the_antiderivative() {
        let k = 67.8e6;
        for law in [
            BallastLaw::TensionLess,
            BallastLaw::Voided { gap_m: 0.3e-3 },
        ] {
            for &u in &[-1.2e-3, -0.2e-3, 0.0, 0.1e-3, 0.9e-3] {
                let n = 20_000;
                let h = u / n as f64;
                let mid: f64 = (0..n)
                    .map(|i| law.correction(k, 0.0, (i as f64 + 0.5) * h, 0.0) * h)
                    .sum();
                let exact = correction_integral(law, k, u);
                assert!(
                    (mid - exact).abs() <= 1e-6 * (0.5 * k * u * u) + 1e-12,
                    "{law:?} u {u}: {mid} vs {exact}"
                );
            }
        }
        assert_eq!(correction_integral(BallastLaw::Linear, k, 1e-3), 0.0);
    }
}
