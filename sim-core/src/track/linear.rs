//! The linear track in modal coordinates: both rails' and every sleeper's modes, where the
//! railpads couple them, and the pads' linear coefficients — eqs. (1)–(6) and (10)–(15) of
//! the paper without the vehicle and the contact.
//!
//! # Why one object
//! The time-domain model ([`crate::model::Model`]), its energy audit
//! ([`crate::model::energy`]), the exponential integrator ([`crate::model::exponential`]) and
//! the track receptance ([`crate::frf::receptance::ModalTrack`]) all work on this one system:
//!
//! ```text
//! q̈_m + 2ζω_m q̇_m + ω_m² q_m = φ_m(x_c) F − Σ_s φ_m(b_s) R_{r,s}        (each rail r, eq. (4))
//! ü_n + c_n u̇_n + ω_n² u_n = Σ_r ψ_n(y_r) R_{r,s}                      (sleeper s, eq. (6))
//! R_{r,s} = k_p χ + c_p χ̇,  χ = Σ_n ψ_n(y_r) u_n − Σ_m φ_m(b_s) q_m     (eq. (10), linear)
//! ```
//!
//! so it is assembled here once, from the [`TrackSettings`], and each user reads the modal
//! frequencies, damping and coupling vectors from it. A new track component (a support, a
//! second pad layer) is added here and reaches all of them; the FE reference
//! ([`crate::fe::track`]) discretises the same [`TrackSettings`] on its own.

use std::sync::Arc;

use crate::track::rail_modes::RailModes;
use crate::track::railpad::Railpad;
use crate::track::sleeper_modes::SleeperModes;
use crate::track::TrackSettings;
use crate::SimError;

/// The modal track of a [`TrackSettings`] (module docs). Cheap to share: the rail modes are
/// behind an [`Arc`].
#[derive(Clone, Debug)]
pub struct LinearTrack {
    /// The rail modes (2 rigid + elastic), the same for both rails.
    pub(crate) rail: Arc<RailModes>,
    /// The sleeper modes (2 rigid + elastic), the same for every sleeper.
    pub(crate) sleeper: SleeperModes,
    /// ω_m² of the rail modes (rad²/s²).
    pub(crate) rail_omega2: Vec<f64>,
    /// 2ζω_m of the rail modes (1/s).
    pub(crate) rail_c: Vec<f64>,
    /// ω_n² of the sleeper modes (rad²/s²).
    pub(crate) sleeper_omega2: Vec<f64>,
    /// The sleeper modes' damping c_n (1/s), the ballast's dampers included.
    pub(crate) sleeper_c: Vec<f64>,
    /// The rail seats b_s (m).
    pub(crate) seat_x: Vec<f64>,
    /// φ_m(b_s), `[s * n_r + m]`.
    pub(crate) seat_phi: Vec<f64>,
    /// ψ_n(y_r) for r = 0, 1, `[r * n_n + n]`.
    pub(crate) seat_psi: Vec<f64>,
    /// The railpads (their law may be nonlinear; [`LinearTrack::pad_coefficients`] is the
    /// linear part).
    pub(crate) pad: Railpad,
}

impl LinearTrack {
    /// The modal track of `t` (validated first), with `t.rail_modes` and `t.sleeper_modes`
    /// elastic modes per rail and sleeper. Fails on invalid settings and when
    /// [`RailModes::new`] cannot provide the modes.
    pub fn new(t: &TrackSettings) -> Result<Self, SimError> {
        t.validate()?;
        let rail = RailModes::new(&t.rail, t.rail_length_m(), t.rail_mode_count()?)?;
        Self::with_rail_modes(t, Arc::new(rail))
    }

    /// The modal track of `t` on the rail modes `rail` (of `t.rail`; the caller has built or
    /// kept them).
    pub fn with_rail_modes(t: &TrackSettings, rail: Arc<RailModes>) -> Result<Self, SimError> {
        let sleeper = t.sleeper_mode_set()?;
        let (nr, ns, n_s) = (rail.len(), sleeper.len(), t.sleepers);
        let seat_x = t.sleeper_positions_m();
        let mut seat_phi = vec![0.0; n_s * nr];
        for (s, &b) in seat_x.iter().enumerate() {
            for m in 0..nr {
                seat_phi[s * nr + m] = rail.displacement(m, b);
            }
        }
        let mut seat_psi = vec![0.0; 2 * ns];
        for r in 0..2 {
            for n in 0..ns {
                seat_psi[r * ns + n] = sleeper.displacement(n, t.rail_y_m(r));
            }
        }
        Ok(LinearTrack {
            rail_omega2: squares(rail.angular_frequencies()),
            rail_c: rail.damping_coefficients(t.rail_damping_ratio),
            sleeper_omega2: squares(sleeper.angular_frequencies()),
            sleeper_c: sleeper.damping_coefficients().to_vec(),
            seat_x,
            seat_phi,
            seat_psi,
            pad: Railpad::new(&t.railpad)?,
            rail,
            sleeper,
        })
    }

    /// The rail modes.
    pub fn rail_modes(&self) -> &Arc<RailModes> {
        &self.rail
    }

    /// The sleeper modes.
    pub fn sleeper_modes(&self) -> &SleeperModes {
        &self.sleeper
    }

    /// Modes per rail (2 rigid + elastic).
    pub fn rail_mode_count(&self) -> usize {
        self.rail.len()
    }

    /// Modes per sleeper (2 rigid + elastic).
    pub fn sleeper_mode_count(&self) -> usize {
        self.sleeper.len()
    }

    /// Number of sleepers N_s (= rail seats per rail).
    pub fn sleeper_count(&self) -> usize {
        self.seat_x.len()
    }

    /// Modal coordinates of eq. (15): 2 × rail modes + N_s × sleeper modes.
    pub fn dof_count(&self) -> usize {
        2 * self.rail_mode_count() + self.sleeper_count() * self.sleeper_mode_count()
    }

    /// ψ_n(y_r) of rail r's seat on a sleeper, every sleeper mode n.
    pub fn seat_psi_of(&self, r: usize) -> &[f64] {
        let ns = self.sleeper_mode_count();
        &self.seat_psi[r * ns..(r + 1) * ns]
    }

    /// The railpads' linear stiffness and damping (k_p, c_p) (N/m, N s/m).
    pub fn pad_coefficients(&self) -> (f64, f64) {
        self.pad.linear_coefficients()
    }
}

/// ω² of every ω.
fn squares(w: &[f64]) -> Vec<f64> {
    w.iter().map(|w| w * w).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The coupling vectors are the mode shapes at the seats, the rigid modes included: the
    /// rigid translation φ_0 = 1/√(ρA L) is the same at every seat, and the sleeper's rigid
    /// translation is the same under both rails (the sleeper's mass-normalised ψ_0).
    #[test]
    fn coupling_vectors_are_the_mode_shapes_at_the_seats() {
        let t = TrackSettings {
            rail_modes: 20.into(),
            ..Default::default()
        };
        let lt = LinearTrack::new(&t).unwrap();
        let (nr, n_s) = (lt.rail_mode_count(), lt.sleeper_count());
        assert_eq!((nr, n_s), (22, t.sleepers));
        assert_eq!(lt.dof_count(), 2 * 22 + n_s * lt.sleeper_mode_count());
        let phi0 = lt.seat_phi[0];
        for s in 0..n_s {
            assert!((lt.seat_phi[s * nr] - phi0).abs() < 1e-12 * phi0.abs());
            let b = t.sleeper_x_m(s);
            for m in [1, 5, nr - 1] {
                assert_eq!(lt.seat_phi[s * nr + m], lt.rail.displacement(m, b));
            }
        }
        let (psi0, psi1) = (lt.seat_psi_of(0), lt.seat_psi_of(1));
        assert!((psi0[0] - psi1[0]).abs() < 1e-12 * psi0[0].abs());
        // The sleeper's rigid rotation is odd about its centre: opposite under the two rails.
        assert!((psi0[1] + psi1[1]).abs() < 1e-12 * psi0[1].abs());
        for (w2, w) in lt.rail_omega2.iter().zip(lt.rail.angular_frequencies()) {
            assert_eq!(*w2, w * w);
        }
    }
}
