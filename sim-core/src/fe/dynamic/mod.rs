//! The FE reference model in the time domain (SPEC §6–§7): the track of [`TrackFe`] (IIE
//! Timoshenko rails, Euler sleepers on a Winkler foundation, pad spring–dashpots), the vehicle
//! of [`crate::vehicle`] and the wheel–rail contact of [`crate::contact`], with the same
//! irregularities, start, stop and outputs as the modal model ([`crate::model`]). It is both
//! the validation reference of the modal model and the baseline a user would otherwise pick,
//! so it is built to be fast: the track matrix is factored once and reused every step.
//!
//! # Equations
//! - Track: M ü + C u̇ + K u = L(t), with K, M, C of [`TrackFe`] and the contact loads
//!   L = −Σ_w F_w N_w, N_w the work-equivalent load vector of a unit force at the contact point
//!   x_c,w (the IIE shape functions of the element there, [`TrackFe::rail_point`]).
//! - Vehicle, eq. (7): M_v ẅ + D_v ẇ + K_v w = F_ext + Bᵀ F ([`Vehicle`]; B = the wheel map).
//! - Contact per wheel, as in the modal model: F_w = law(α_w, δ_w) with
//!   δ_w = (v(x_c) + r(x_c)) − (B_w w + η_w) ([`compression`]), F = 0 for δ ≤ 0; with a table,
//!   η(α) and the pressure-centre offset e(α, F) come from the table and x_c = x_wheel + e.
//!   The rail displacement at the contact point is the shape-function interpolation N·u plus
//!   the clamped-element correction of the loaded element ([`TrackFe::clamped_element_response`],
//!   quasi-static: the element is a few centimetres long, its internal modes far above the
//!   band of interest). Without it the FE contact point is too stiff (−0.57 % static deflection
//!   mid-element, [`crate::fe::track`]).
//! - Not represented: the rail's modal damping ratio (Table 1 gives 0; a non-zero value is
//!   refused, naming `track.rail_damping_ratio`) and the nonlinear pad and ballast laws
//!   (refused, naming the key). The modal model's mode counts (`track.rail_modes`,
//!   `track.sleeper_modes`) and its integrator (`[solver]`) do not apply: the mesh is
//!   [`FeSettings::elements_per_bay`] and [`FeSettings::sleeper_elements`], the step
//!   [`FeSettings::time_step_s`] (scenario table `[fe]`).
//!
//! # Time integration: HHT-α
//! Hilber, Hughes & Taylor (1977), "Improved numerical dissipation for time integration
//! algorithms in structural dynamics", Earthq. Eng. Struct. Dyn. 5, 283–292; Hughes, *The
//! Finite Element Method* (1987), §9.3. With Newmark's (1959) updates
//! u_{n+1} = ũ + β h² a_{n+1}, v_{n+1} = ṽ + γ h a_{n+1} (predictors
//! ũ = u_n + h v_n + h²(½ − β) a_n, ṽ = v_n + h(1 − γ) a_n) the equation of motion is enforced
//! in the weighted form
//!
//! M a_{n+1} + (1 + α)(C v_{n+1} + K u_{n+1}) − α(C v_n + K u_n) = (1 + α) f_{n+1} − α f_n,
//!
//! with γ = ½ − α, β = ¼ (1 − α)², −⅓ ≤ α ≤ 0. It is unconditionally stable and second-order
//! accurate; α = 0 is Newmark's average-acceleration (trapezoidal) rule, which conserves the
//! energy of an undamped linear system exactly and elongates the period of a mode ω to
//! ω̄ h = 2 atan(ω h / 2) (tested). α < 0 damps the modes with ω h ≫ 1 (spectral radius
//! (1 + α)/(1 − α)) and hardly the resolved ones.
//!
//! **Choice (default [`DEFAULT_HHT_ALPHA`] = 0, the average-acceleration rule).** It has no
//! numerical dissipation, like the modal model it is compared with, and conserves the energy
//! of the undamped track (tested to 1e-13). The usual reason for HHT-α, spurious ringing of the
//! unresolved high-frequency FE modes (the 4 cm rail elements' shear and rotary modes, far
//! above what a 10 µs step resolves) excited by the impact, was looked for and not found:
//! on the benchmark's rounded flat at 50 and 100 km/h, h = 10 µs, α = −0.05 changes the peak
//! contact force by 0.002 % and the whole force history by < 0.1 % of the peak, and α = 0 is
//! the closer of the two to the h = 2.5 µs solution (the rms second difference of the sampled
//! force, a measure of high-frequency content, is the same for both). The pads' and ballast's
//! dashpots damp the track's high modes physically. α < 0 stays available (`fe.hht_alpha`) for
//! harsher excitations.
//!
//! In the acceleration form the unknown is a_{n+1}, the effective matrix
//! K̂ = M + (1 + α) γ h C + (1 + α) β h² K is constant (the track is linear) and is factored
//! **once** with the banded LDLᵀ of [`crate::numeric::band`] (half-bandwidth 19 for the benchmark,
//! whatever the rail mesh); the vehicle's few DOFs use a dense inverse of its own K̂_v.
//!
//! # The contact in each step
//! Because the track and the vehicle are linear, the state at t_{n+1} is the response to the
//! known loads plus the response to the unknown contact forces: a = a* − (1 + α) Σ_k F_k G_k
//! with a* = K̂⁻¹(known right-hand side) (one back-substitution per step) and G_k = K̂⁻¹ N_k.
//! G_k is a combination of the four columns of K̂⁻¹ at the DOFs of the element under wheel k,
//! computed (four back-substitutions) only when the wheel enters a new element and reused
//! while it crosses it. The compressions are then
//!
//! δ_j(F) = δ*_j − Σ_k A_jk F_k,   A_jk = (1 + α) β h² (N_jᵀ G_k + (B K̂_v⁻¹ Bᵀ)_jk) + c_jk,
//!
//! (c_jk the clamped-element flexibility, only for two loads in one element) and
//! F_j = law(α_j, δ_j(F)) is solved by nonlinear Gauss–Seidel over the wheels, each wheel
//! by a safeguarded scalar Newton on the monotone F − law(d − A_jj F) = 0 (the problem is the
//! minimisation of a strictly convex function over F ≥ 0, so it converges from anywhere;
//! the wheels are only weakly coupled and it takes two or three sweeps). Loss of contact is
//! F_j = 0, exactly. With a table the contact point x_c = x + e(α, F) is iterated with it.
//! There is no re-factorisation and no Jacobian of the track.
//!
//! # Static equilibrium
//! The start, as in the modal model: the wheels at their start positions at rest,
//! K_v w = F_ext + Bᵀ F and K u = L(F) with the contact iterated: Newton on the vehicle
//! coordinates w with the contact forces F(w) solved for each w by the same contact solver on
//! the static flexibilities of the FE track ([`TrackFe::static_solve`] and
//! [`crate::fe::track::TrackStatic::rail_displacement`], clamped-element correction included),
//! Jacobian K_v + Bᵀ (I + k A)⁻¹ k B. The vehicle's rigid-rail equilibrium (with the track's
//! point compliance in series with the contact) is the initial guess, lowered by a wheel's
//! rigid drop when it starts on its flat, as the modal model does. The dynamic state starts
//! with zero velocities and accelerations.
//!
//! # Cost
//! Per step: one product with C and K (compressed rows: 24 794 non-zeros for the benchmark's
//! 4 530 DOFs), one back-substitution with the banded factor (half-bandwidth 19, ≈ 0.17 M
//! multiply-adds, L stored by rows so that it vectorises: [`RowLdlt`]), the contact solve
//! (n_w × n_w), vector updates; plus four back-substitutions per wheel per element entered.
//! Measured times per step and against the modal model: `docs/performance.md`.
//!
//! # Convergence and the modal model (SPEC §7, measured)
//! The benchmark's rounded flat (150 mm × 2.15 mm, Hertz, one wheelset), from 0.35 m before
//! the flat's centre to 0.35 m after it, peak contact force sampled at 100 kHz (kN; the
//! wheel loses contact for 3.2 ms at 100 km/h and 16.3 ms in all at 50 km/h):
//!
//! | run | 50 km/h | 100 km/h |
//! | --- | --- | --- |
//! | FE, h = 10 µs, 16 elements per bay, 12 per sleeper, α = 0 | 222.85 | 339.48 |
//! | FE, h = 5 µs / 2.5 µs | 222.86 / 222.87 | 339.45 / 339.43 |
//! | FE, 8 / 32 elements per bay | 223.06 / 222.85 | 340.87 / 339.25 |
//! | FE, 24 elements per sleeper; α = −0.05 | 222.85; 222.84 | 339.49; 339.49 |
//! | modal, 90 rail modes with the static correction (the default) | 222.01 (−0.38 %) | 336.62 (−0.84 %) |
//! | modal, 90 rail modes without it (`rail_static_correction = false`) | 228.79 (+2.67 %) | 373.04 (+9.89 %) |
//! | modal without it, 120 / 150 / 174 rail modes | 227.11 / 227.61 / 226.30 | 343.75 / 348.55 / 350.12 |
//!
//! The FE peak is converged far below 1 % in step and mesh (the default step, 16.7 µs at the
//! default 20 kHz output, is within 0.04 % of 5 µs). The modal model meets the SPEC §7 target
//! of 2 % with its static correction ([`crate::model::residual_flexibility`]); the plain modal rail
//! is too stiff statically mid-bay (−4 %), which shows in the peaks. At the default 20 kHz
//! output, h = 50 µs with 8 elements per bay is within 1 % of the converged FE; what that FE
//! run costs against the modal one (benches/fe_vs_modal.rs) is in `docs/performance.md`.
//! On a level rail at 100 km/h the FE contact force varies by ±7.5 % of P₀ with the sleeper
//! passing; the modal one (90 modes, static correction) differs from it by at most 0.86 % of
//! P₀ (4.4 % without the correction).
//!
//! # Files
//! - `storage.rs`: the operators of a step ([`StepOperators`]): [`BandOperators`] for the
//!   track (K̂ factored by [`RowLdlt`], the shared banded numerics), [`DenseOperators`] for
//!   the vehicle;
//! - `stepper.rs`: one HHT-α step ([`Stepper`], [`Kinematics`]; the scheme's parameters are
//!   [`crate::integrate::hht::Hht`]);
//! - `contact.rs`: the contact solve of a step ([`solve_contact`]);
//! - `driver.rs`: the simulation ([`FeSimulation`]): build, static equilibrium, steps, outputs.
//!
//! [`TrackFe`]: crate::fe::track::TrackFe
//! [`RowLdlt`]: crate::numeric::band::RowLdlt
//! [`TrackFe::rail_point`]: crate::fe::track::TrackFe::rail_point
//! [`TrackFe::clamped_element_response`]: crate::fe::track::TrackFe::clamped_element_response
//! [`TrackFe::static_solve`]: crate::fe::track::TrackFe::static_solve
//! [`Vehicle`]: crate::vehicle::Vehicle
//! [`compression`]: crate::contact::irregularity::compression
//! [`FeSettings::elements_per_bay`]: crate::run::scenario::FeSettings::elements_per_bay
//! [`FeSettings::sleeper_elements`]: crate::run::scenario::FeSettings::sleeper_elements
//! [`FeSettings::time_step_s`]: crate::run::scenario::FeSettings::time_step_s
//! [`DEFAULT_HHT_ALPHA`]: crate::run::scenario::DEFAULT_HHT_ALPHA

mod contact;
mod driver;
mod stepper;
mod storage;
#[cfg(test)]
mod tests;

pub use contact::solve_contact;
pub use driver::{FeSimulation, FeStatic, FeStats};
pub use stepper::{Kinematics, Stepper};
pub use storage::{BandOperators, DenseOperators, StepOperators};
