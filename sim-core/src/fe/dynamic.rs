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
//! multiply-adds, L stored by rows so that it vectorises: [`RowBandLdlt`]), the contact solve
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

use nalgebra::{DMatrix, DVector};

use crate::contact::irregularity::{compression, Irregularities};
use crate::contact::{flat_drop, wheel_angle_and_drop, WheelRailContact, ROUND_WHEEL_ANGLE};
use crate::fe::track::{RailLoad, RailPoint, TrackFe};
use crate::integrate::hht::Hht;
use crate::numeric::band::SymBandMatrix;
use crate::numeric::kernels::dot;
use crate::run::scenario::FeSettings;
use crate::run::scenario::Scenario;
use crate::run::{check_wheels_on_rail, start_wheel_positions, Forces};
use crate::track::bending::{near_sleepers, DesignSample, SleeperValues};
use crate::track::railpad::{pad_compression, RailpadLaw};
use crate::vehicle::Vehicle;
use crate::SimError;

/// Largest Gauss–Seidel sweeps of the contact solve (it takes two or three).
const CONTACT_SWEEPS: usize = 100;

/// Largest passes of the table's contact-point iteration x_c = x + e(α, F) per step.
const OFFSET_PASSES: usize = 6;

/// Convergence of the contact point with a table (m).
const OFFSET_TOLERANCE_M: f64 = 1e-7;

/// Displacements, velocities and accelerations of a linear structure.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Kinematics {
    /// Displacements.
    pub u: Vec<f64>,
    /// Velocities.
    pub v: Vec<f64>,
    /// Accelerations.
    pub a: Vec<f64>,
}

impl Kinematics {
    /// At rest at displacement `u`.
    pub fn at_rest(u: Vec<f64>) -> Self {
        let n = u.len();
        Kinematics {
            u,
            v: vec![0.0; n],
            a: vec![0.0; n],
        }
    }
}

/// The operators of a linear structure M ẍ + C ẋ + K x = f that an HHT-α step needs.
pub trait StepOperators {
    /// Number of DOFs.
    fn dim(&self) -> usize;
    /// out = C x + K y.
    fn damping_stiffness_product(&mut self, x: &[f64], y: &[f64], out: &mut [f64]);
    /// b ← K̂⁻¹ b with the effective matrix K̂ = M + c_C C + c_K K.
    fn solve(&self, b: &mut [f64]);
}

/// Banded K, C and the factor of K̂ (the track), in layouts made for the per-step work: K and
/// C in compressed rows (their non-zeros only: C lives on the sleepers and pads alone) and
/// K̂ = L D Lᵀ with L stored by rows ([`RowBandLdlt`]).
#[derive(Clone, Debug)]
pub struct BandOperators {
    product: CsrPair,
    factor: RowBandLdlt,
}

impl BandOperators {
    /// Assemble and factor K̂ = M + c_C C + c_K K for `hht` (once).
    pub fn new(
        stiffness: &SymBandMatrix,
        mass: &SymBandMatrix,
        damping: &SymBandMatrix,
        hht: &Hht,
    ) -> Result<Self, SimError> {
        let (cc, ck) = hht.effective_coefficients();
        let mc = SymBandMatrix::linear_combination(1.0, mass, cc, damping);
        let eff = SymBandMatrix::linear_combination(1.0, &mc, ck, stiffness);
        Ok(BandOperators {
            product: CsrPair::new(damping, stiffness),
            factor: RowBandLdlt::factor(&eff)?,
        })
    }
}

impl StepOperators for BandOperators {
    fn dim(&self) -> usize {
        self.factor.n
    }

    fn damping_stiffness_product(&mut self, x: &[f64], y: &[f64], out: &mut [f64]) {
        self.product.apply(x, y, out);
    }

    fn solve(&self, b: &mut [f64]) {
        self.factor.solve_in_place(b);
    }
}

/// Two symmetric matrices of one sparsity pattern in compressed rows (both triangles), for
/// out = A x + B y in one pass.
#[derive(Clone, Debug)]
struct CsrPair {
    row_start: Vec<usize>,
    col: Vec<usize>,
    a: Vec<f64>,
    b: Vec<f64>,
}

impl CsrPair {
    /// The non-zeros of `a` and `b` (banded, same dimension).
    fn new(a: &SymBandMatrix, b: &SymBandMatrix) -> Self {
        let n = a.dim();
        let bw = a.half_bandwidth().max(b.half_bandwidth());
        let mut m = CsrPair {
            row_start: vec![0],
            col: Vec::new(),
            a: Vec::new(),
            b: Vec::new(),
        };
        for i in 0..n {
            for j in i.saturating_sub(bw)..(i + bw + 1).min(n) {
                let (va, vb) = (a.get(i, j), b.get(i, j));
                if va != 0.0 || vb != 0.0 {
                    m.col.push(j);
                    m.a.push(va);
                    m.b.push(vb);
                }
            }
            m.row_start.push(m.col.len());
        }
        m
    }

    fn apply(&self, x: &[f64], y: &[f64], out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate() {
            let r = self.row_start[i]..self.row_start[i + 1];
            *o = self.col[r.clone()]
                .iter()
                .zip(&self.a[r.clone()])
                .zip(&self.b[r])
                .map(|((&j, &va), &vb)| va * x[j] + vb * y[j])
                .sum();
        }
    }
}

/// A symmetric positive definite banded matrix factored A = L D Lᵀ without pivoting, as
/// [`BandLdlt`](crate::numeric::band::BandLdlt) (Golub & Van Loan 2013, §4.3), but with the strictly lower part of L stored
/// **by rows**: row i holds L[i, i − b .. i] contiguously. The forward solve is then a
/// contiguous dot product per row and the backward solve a contiguous axpy per row, which
/// vectorise; `BandLdlt`'s layout walks a column with a stride of b + 1 in the backward
/// solve. This is what each time step of the FE model spends most of its time in.
#[derive(Clone, Debug)]
pub struct RowBandLdlt {
    n: usize,
    bw: usize,
    /// Row i, entry m ∈ [i − b, i): at `l[i b + m + b − i]` (zero where m < 0).
    l: Vec<f64>,
    inv_d: Vec<f64>,
}

impl RowBandLdlt {
    /// Factor `a` (row-wise, "up-looking": row i of L from the rows above it). Refuses a
    /// non-positive pivot.
    pub fn factor(a: &SymBandMatrix) -> Result<Self, SimError> {
        let (n, bw) = (a.dim(), a.half_bandwidth());
        let mut l = vec![0.0; n * bw];
        let mut d = vec![0.0; n];
        // w[m] = L[i, m] D[m] for the row being computed.
        let mut w = vec![0.0; bw];
        for i in 0..n {
            let lo = i.saturating_sub(bw);
            let row = i * bw + bw - i; // + m
            for k in lo..i {
                let krow = k * bw + bw - k;
                let m0 = lo.max(k.saturating_sub(bw));
                let mut s = a.get(i, k);
                for m in m0..k {
                    s -= w[m + bw - i] * l[krow + m];
                }
                l[row + k] = s / d[k];
                w[k + bw - i] = s;
            }
            let mut di = a.get(i, i);
            for m in lo..i {
                di -= w[m + bw - i] * l[row + m];
            }
            if !(di > 0.0) {
                return Err(SimError::invalid(
                    "fe effective matrix",
                    format!(
                        "M + c_C C + c_K K is not positive definite (pivot {i}: {di:e}); the \
                         mass matrix must be positive definite"
                    ),
                ));
            }
            d[i] = di;
        }
        Ok(RowBandLdlt {
            n,
            bw,
            l,
            inv_d: d.iter().map(|x| 1.0 / x).collect(),
        })
    }

    /// Solve A x = b in place.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        let (n, bw) = (self.n, self.bw);
        assert_eq!(b.len(), n, "dimension mismatch");
        for i in 0..n {
            let lo = i.saturating_sub(bw);
            let row = &self.l[i * bw + bw - (i - lo)..(i + 1) * bw];
            b[i] -= dot(row, &b[lo..i]);
        }
        b.iter_mut().zip(&self.inv_d).for_each(|(x, d)| *x *= d);
        for k in (0..n).rev() {
            let lo = k.saturating_sub(bw);
            let row = &self.l[k * bw + bw - (k - lo)..(k + 1) * bw];
            let xk = b[k];
            b[lo..k].iter_mut().zip(row).for_each(|(x, l)| *x -= xk * l);
        }
    }
}

/// Dense K, C and the inverse of K̂ (the vehicle: a handful of DOFs).
#[derive(Clone, Debug)]
pub struct DenseOperators {
    stiffness: DMatrix<f64>,
    damping: DMatrix<f64>,
    inverse: DMatrix<f64>,
}

impl DenseOperators {
    /// Invert K̂ = M + c_C C + c_K K for `hht` (once).
    pub fn new(
        stiffness: &DMatrix<f64>,
        mass: &DMatrix<f64>,
        damping: &DMatrix<f64>,
        hht: &Hht,
    ) -> Result<Self, SimError> {
        let (cc, ck) = hht.effective_coefficients();
        let eff = mass + damping * cc + stiffness * ck;
        let inverse = eff.try_inverse().ok_or_else(|| {
            SimError::invalid(
                "fe vehicle",
                "the effective matrix M + c_C D + c_K K is singular (a massless coordinate?)",
            )
        })?;
        Ok(DenseOperators {
            stiffness: stiffness.clone(),
            damping: damping.clone(),
            inverse,
        })
    }

    /// K̂⁻¹.
    pub fn inverse(&self) -> &DMatrix<f64> {
        &self.inverse
    }
}

impl StepOperators for DenseOperators {
    fn dim(&self) -> usize {
        self.stiffness.nrows()
    }

    fn damping_stiffness_product(&mut self, x: &[f64], y: &[f64], out: &mut [f64]) {
        let n = self.dim();
        for (i, o) in out.iter_mut().enumerate().take(n) {
            *o = (0..n)
                .map(|j| self.damping[(i, j)] * x[j] + self.stiffness[(i, j)] * y[j])
                .sum();
        }
    }

    fn solve(&self, b: &mut [f64]) {
        let x = &self.inverse * DVector::from_column_slice(b);
        b.copy_from_slice(x.as_slice());
    }
}

/// One HHT-α step of a linear structure, in two halves so that a caller can add the response
/// to loads it solves for within the step (the contact): [`Stepper::begin`] forms the
/// predictors and a* = K̂⁻¹(f_w − C ṽ_w − K ũ_w) for the known weighted load f_w; the caller
/// completes the acceleration; [`Stepper::end`] applies the Newmark updates.
#[derive(Clone, Debug)]
pub struct Stepper<O> {
    hht: Hht,
    ops: O,
    pred_u: Vec<f64>,
    pred_v: Vec<f64>,
    weighted_u: Vec<f64>,
    weighted_v: Vec<f64>,
    product: Vec<f64>,
}

impl<O: StepOperators> Stepper<O> {
    /// A stepper of scheme `hht` on `ops` (whose K̂ must be that of `hht`).
    pub fn new(hht: Hht, ops: O) -> Self {
        let n = ops.dim();
        Stepper {
            hht,
            ops,
            pred_u: vec![0.0; n],
            pred_v: vec![0.0; n],
            weighted_u: vec![0.0; n],
            weighted_v: vec![0.0; n],
            product: vec![0.0; n],
        }
    }

    /// The scheme.
    pub fn hht(&self) -> &Hht {
        &self.hht
    }

    /// The operators.
    pub fn operators(&self) -> &O {
        &self.ops
    }

    /// First half of a step from `state`: `rhs` holds the known weighted load
    /// (1 + α) f_{n+1} − α f_n on entry and a* on return.
    pub fn begin(&mut self, state: &Kinematics, rhs: &mut [f64]) {
        let Hht {
            alpha,
            beta,
            gamma,
            step_s: h,
        } = self.hht;
        for i in 0..self.pred_u.len() {
            let (u, v, a) = (state.u[i], state.v[i], state.a[i]);
            self.pred_u[i] = u + h * v + h * h * (0.5 - beta) * a;
            self.pred_v[i] = v + h * (1.0 - gamma) * a;
            self.weighted_u[i] = (1.0 + alpha) * self.pred_u[i] - alpha * u;
            self.weighted_v[i] = (1.0 + alpha) * self.pred_v[i] - alpha * v;
        }
        self.ops
            .damping_stiffness_product(&self.weighted_v, &self.weighted_u, &mut self.product);
        rhs.iter_mut().zip(&self.product).for_each(|(r, p)| *r -= p);
        self.ops.solve(rhs);
    }

    /// The displacement of DOF `i` at the end of the step if its acceleration is `a`.
    pub fn displacement(&self, i: usize, a: f64) -> f64 {
        self.pred_u[i] + self.hht.beta_h2() * a
    }

    /// Second half: `state` ← (ũ + β h² a, ṽ + γ h a, a).
    pub fn end(&self, a: &[f64], state: &mut Kinematics) {
        let (bh2, gh) = (self.hht.beta_h2(), self.hht.gamma * self.hht.step_s);
        for (i, &ai) in a.iter().enumerate() {
            state.u[i] = self.pred_u[i] + bh2 * ai;
            state.v[i] = self.pred_v[i] + gh * ai;
        }
        state.a.copy_from_slice(a);
    }

    /// A whole step under the load f_{n+1} (`load_next`) after f_n (`load_now`).
    pub fn step(&mut self, state: &mut Kinematics, load_now: &[f64], load_next: &[f64]) {
        let alpha = self.hht.alpha;
        let mut rhs: Vec<f64> = load_next
            .iter()
            .zip(load_now)
            .map(|(f1, f0)| (1.0 + alpha) * f1 - alpha * f0)
            .collect();
        self.begin(state, &mut rhs);
        self.end(&rhs, state);
    }

    /// K̂⁻¹ b in place.
    pub fn solve(&self, b: &mut [f64]) {
        self.ops.solve(b);
    }
}

/// Solve the contact problem F_j = law(α_j, δ*_j − Σ_k A_jk F_k), F ≥ 0, by nonlinear
/// Gauss–Seidel (module docs), warm-started from `force`. Returns the sweeps used.
pub fn solve_contact(
    contact: &WheelRailContact,
    angles: &[f64],
    delta_star: &[f64],
    flexibility: &DMatrix<f64>,
    force_scale_n: f64,
    force: &mut [f64],
) -> Result<usize, SimError> {
    let n = force.len();
    let tol = 1e-10 * force_scale_n;
    for sweep in 1..=CONTACT_SWEEPS {
        let mut change = 0.0f64;
        for j in 0..n {
            let others: f64 = (0..n)
                .filter(|&k| k != j)
                .map(|k| flexibility[(j, k)] * force[k])
                .sum();
            let d = delta_star[j] - others;
            let f = contact
                .force_in_series(angles[j], d, flexibility[(j, j)])
                .1
                .force_n;
            change = change.max((f - force[j]).abs());
            force[j] = f;
        }
        if !change.is_finite() {
            break;
        }
        if change <= tol {
            return Ok(sweep);
        }
    }
    Err(SimError::invalid(
        "fe contact",
        format!(
            "the contact forces did not converge in {CONTACT_SWEEPS} sweeps (forces {force:?} N); \
             try a smaller fe.time_step_s"
        ),
    ))
}

/// The four columns of K̂⁻¹ at the DOFs of the element under a wheel, kept while the wheel
/// crosses the element.
#[derive(Clone, Debug, Default)]
struct InfluenceColumns {
    /// (rail, element) the columns are for.
    key: Option<(usize, usize)>,
    columns: [Vec<f64>; 4],
}

impl InfluenceColumns {
    /// Make the columns those of `point` on rail `rail`; returns the back-substitutions done.
    fn ensure<O: StepOperators>(
        &mut self,
        stepper: &Stepper<O>,
        rail: usize,
        point: &RailPoint,
    ) -> u64 {
        if self.key == Some((rail, point.element)) {
            return 0;
        }
        let n = stepper.operators().dim();
        for (col, &d) in self.columns.iter_mut().zip(&point.dofs) {
            col.clear();
            col.resize(n, 0.0);
            col[d] = 1.0;
            stepper.solve(col);
        }
        self.key = Some((rail, point.element));
        4
    }

    /// N_jᵀ K̂⁻¹ N_k: the shape functions `at` (on DOFs `dofs`) against these columns
    /// combined with `shape`.
    fn flexibility(&self, shape: &[f64; 4], at: &RailPoint) -> f64 {
        let mut s = 0.0;
        for (c, col) in self.columns.iter().enumerate() {
            for (n, &d) in at.shape.iter().zip(&at.dofs) {
                s += shape[c] * n * col[d];
            }
        }
        s
    }
}

/// One wheel's contact at the current time.
#[derive(Clone, Copy, Debug, PartialEq)]
struct WheelContact {
    /// Centre position x (m).
    x: f64,
    /// Contact point x_c (m).
    xc: f64,
    /// Where x_c is in the mesh.
    point: RailPoint,
    /// Contact-law angle α (rad) and rigid drop η (m).
    alpha: f64,
    eta: f64,
    /// Rail irregularity at x_c (m).
    rail_irregularity: f64,
}

/// Work counters of an FE run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FeStats {
    /// Time steps taken.
    pub steps: u64,
    /// Back-substitutions with the factored K̂ (one per step plus four per wheel per element
    /// entered).
    pub back_substitutions: u64,
    /// Gauss–Seidel sweeps of the contact solve, summed over the steps.
    pub contact_sweeps: u64,
}

/// The static equilibrium of the FE model.
#[derive(Clone, Debug)]
pub struct FeStatic {
    /// Newton iterations on the vehicle coordinates.
    pub iterations: usize,
    /// The interaction forces (contact, rail and wheel displacements, railpads).
    pub forces: Forces,
}

/// The FE vehicle–track simulation of a [`Scenario`] (module docs). Build it, call
/// [`FeSimulation::static_equilibrium`], then [`FeSimulation::step`] repeatedly.
pub struct FeSimulation {
    settings: FeSettings,
    steps_per_output: u64,
    track: TrackFe,
    vehicle: Vehicle,
    contact: WheelRailContact,
    irregularities: Irregularities,
    speed: f64,
    rail_length: f64,
    wheel_x0: Vec<f64>,
    wheel_rail: Vec<usize>,
    /// B (wheels × vehicle DOFs).
    wheel_map: DMatrix<f64>,
    track_stepper: Stepper<BandOperators>,
    vehicle_stepper: Stepper<DenseOperators>,
    /// K̂_v⁻¹ Bᵀ (vehicle DOFs × wheels).
    vehicle_influence: DMatrix<f64>,
    /// (1 + α) β h² B K̂_v⁻¹ Bᵀ: the vehicle's part of the contact flexibility in a step.
    vehicle_flexibility: DMatrix<f64>,
    influence: Vec<InfluenceColumns>,
    time: f64,
    track_state: Kinematics,
    vehicle_state: Kinematics,
    wheels: Vec<WheelContact>,
    force: Vec<f64>,
    stats: FeStats,
    force_scale: f64,
    /// The wheels with the flat, whose design quantities are sampled (0-based).
    design_wheels: Vec<usize>,
}

impl FeSimulation {
    /// Build the FE model of `scenario` with its `[fe]` settings; the time step is the largest
    /// not above `fe.time_step_s` that divides the output interval 1 / `run.output_rate_hz`
    /// ([`FeSimulation::step_for_output`]). Refuses what the FE model does not represent,
    /// naming the key.
    pub fn new(scenario: &Scenario) -> Result<Self, SimError> {
        scenario.validate()?;
        let settings = &scenario.fe;
        settings.validate()?;
        check_representable(scenario)?;
        let (step_s, steps_per_output) =
            Self::step_for_output(1.0 / scenario.run.output_rate_hz, settings.time_step_s);
        let t = &scenario.track;
        let track = TrackFe::with_sleeper_elements(
            t,
            settings.elements_per_bay,
            settings.sleeper_elements,
        )?;
        let vehicle = Vehicle::new(&scenario.vehicle)?;
        let contact =
            WheelRailContact::new(&scenario.contact, scenario.irregularity.wheel_radius_m)?;
        let irregularities = Irregularities::new(&scenario.irregularity, vehicle.wheel_count())?;
        let hht = Hht::new(settings.hht_alpha, step_s)?;
        let track_stepper = Stepper::new(
            hht,
            BandOperators::new(track.stiffness(), track.mass(), track.damping(), &hht)?,
        );
        let vehicle_stepper = Stepper::new(
            hht,
            DenseOperators::new(
                vehicle.stiffness_matrix(),
                vehicle.mass_matrix(),
                vehicle.damping_matrix(),
                &hht,
            )?,
        );
        let wheel_map = vehicle.wheel_map();
        let vehicle_influence = vehicle_stepper.operators().inverse() * wheel_map.transpose();
        let vehicle_flexibility =
            &wheel_map * &vehicle_influence * ((1.0 + hht.alpha) * hht.beta_h2());
        let wheel_x0 = start_wheel_positions(scenario, &vehicle);
        let wheel_rail = vehicle.wheels().iter().map(|w| w.rail).collect();
        let nw = vehicle.wheel_count();
        let force_scale = vehicle.static_wheel_load_n();
        let mut sim = FeSimulation {
            settings: settings.clone(),
            steps_per_output,
            rail_length: t.rail_length_m(),
            speed: scenario.speed_m_s(),
            track_state: Kinematics::at_rest(vec![0.0; track.dofs()]),
            vehicle_state: Kinematics::at_rest(vec![0.0; vehicle.dof_count()]),
            track,
            vehicle,
            contact,
            irregularities,
            wheel_x0,
            wheel_rail,
            wheel_map,
            track_stepper,
            vehicle_stepper,
            vehicle_influence,
            vehicle_flexibility,
            influence: vec![InfluenceColumns::default(); nw],
            time: 0.0,
            wheels: Vec::new(),
            force: vec![0.0; nw],
            stats: FeStats::default(),
            force_scale,
            design_wheels: crate::run::impacts::flat_wheels(scenario, nw)?,
        };
        sim.check_wheels_on_the_track(0.0)?;
        sim.wheels = (0..nw).map(|w| sim.wheel_contact(w, 0.0, 0.0)).collect();
        Ok(sim)
    }

    /// The step for an output interval `interval_s` and a largest step `max_step_s`: the
    /// largest that divides the interval into whole steps, and how many per interval.
    pub fn step_for_output(interval_s: f64, max_step_s: f64) -> (f64, u64) {
        let n = (interval_s / max_step_s - 1e-9).ceil().max(1.0);
        (interval_s / n, n as u64)
    }

    /// Time steps per output interval.
    pub fn steps_per_output(&self) -> u64 {
        self.steps_per_output
    }

    /// The settings.
    pub fn settings(&self) -> &FeSettings {
        &self.settings
    }

    /// The FE track.
    pub fn track(&self) -> &TrackFe {
        &self.track
    }

    /// The vehicle.
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// The scheme.
    pub fn hht(&self) -> &Hht {
        self.track_stepper.hht()
    }

    /// Number of wheels.
    pub fn wheel_count(&self) -> usize {
        self.wheel_x0.len()
    }

    /// Speed (m/s).
    pub fn speed_m_s(&self) -> f64 {
        self.speed
    }

    /// x of wheel `w` at time `t` (m).
    pub fn wheel_x(&self, w: usize, t: f64) -> f64 {
        self.wheel_x0[w] + self.speed * t
    }

    /// The current time (s).
    pub fn time_s(&self) -> f64 {
        self.time
    }

    /// The work counters.
    pub fn stats(&self) -> FeStats {
        self.stats
    }

    /// States as first-order equations would count them: 2 (track DOFs + vehicle DOFs).
    pub fn states(&self) -> usize {
        2 * (self.track.dofs() + self.vehicle.dof_count())
    }

    /// The track's current displacements, velocities and accelerations.
    pub fn track_state(&self) -> &Kinematics {
        &self.track_state
    }

    /// The vehicle's current coordinates, velocities and accelerations.
    pub fn vehicle_state(&self) -> &Kinematics {
        &self.vehicle_state
    }

    /// The contact forces at the current time (N, per wheel).
    pub fn contact_forces(&self) -> &[f64] {
        &self.force
    }

    /// Every wheel must stay on the rail.
    pub fn check_wheels_on_the_track(&self, t: f64) -> Result<(), SimError> {
        let xs: Vec<f64> = (0..self.wheel_count())
            .map(|w| self.wheel_x(w, t))
            .collect();
        check_wheels_on_rail(&xs, t, self.rail_length)
    }

    /// Wheel `w`'s contact geometry at time `t` with the force `force` (for the table's
    /// pressure-centre offset).
    fn wheel_contact(&self, w: usize, t: f64, force: f64) -> WheelContact {
        let x = self.wheel_x(w, t);
        let (alpha, eta) = wheel_angle_and_drop(&self.contact, &self.irregularities, w, x);
        let mut xc = x;
        if self.contact.is_table() && alpha != ROUND_WHEEL_ANGLE && force > 0.0 {
            xc = (x + self.contact.offset(alpha, force)).clamp(0.0, self.rail_length);
        }
        let r = self.wheel_rail[w];
        WheelContact {
            x,
            xc,
            point: self.track.rail_point(r, xc),
            alpha,
            eta,
            rail_irregularity: self.irregularities.rail(r, xc),
        }
    }

    /// Whether any wheel's contact point moved by more than the tolerance for `force`; the
    /// wheels are updated.
    fn update_contact_points(&mut self, t: f64) -> bool {
        let mut moved = false;
        for w in 0..self.wheel_count() {
            let c = self.wheel_contact(w, t, self.force[w]);
            moved |= (c.xc - self.wheels[w].xc).abs() > OFFSET_TOLERANCE_M;
            self.wheels[w] = c;
        }
        moved
    }

    /// The clamped-element flexibility between wheels j and k (m/N): the element-internal
    /// displacement at j per unit downward force at k, when both are in one element.
    fn clamped_flexibility(&self, j: usize, k: usize) -> f64 {
        let (a, b) = (&self.wheels[j], &self.wheels[k]);
        if self.wheel_rail[j] != self.wheel_rail[k] || a.point.element != b.point.element {
            return 0.0;
        }
        -self.track.clamped_element_response(b.xc, -1.0, a.xc)
    }

    /// The static equilibrium at t = 0 (module docs); sets the state. Returns the forces.
    pub fn static_equilibrium(&mut self) -> Result<FeStatic, SimError> {
        self.time = 0.0;
        let nw = self.wheel_count();
        let rigid = self.rigid_rail_guess()?;
        let mut w = DVector::from_vec(rigid.displacements);
        self.lower_wheelsets_on_their_flats(&mut w);
        self.force = rigid.wheel_forces;
        let scale = self.force_scale * nw as f64;
        let mut residual = self.static_residual(&w)?;
        for iteration in 0..40 {
            if residual.0.amax() <= 1e-10 * scale {
                return Ok(self.set_static_state(w, iteration));
            }
            let step = self
                .static_jacobian(&residual.1)
                .lu()
                .solve(&residual.0)
                .ok_or_else(|| {
                    SimError::invalid(
                        "fe static equilibrium",
                        "singular Jacobian: a body is not supported (is every wheel in contact?)",
                    )
                })?;
            let mut lambda = 1.0;
            loop {
                let trial = &w - &step * lambda;
                let saved = (self.force.clone(), self.wheels.clone());
                let r = self.static_residual(&trial)?;
                if r.0.amax() < residual.0.amax() || lambda < 1e-6 {
                    (w, residual) = (trial, r);
                    break;
                }
                (self.force, self.wheels) = saved;
                lambda *= 0.5;
            }
        }
        Err(SimError::invalid(
            "fe static equilibrium",
            format!(
                "Newton's method did not converge in 40 iterations (residual {:.3e} N); check \
                 the contact law and the track stiffness",
                residual.0.amax()
            ),
        ))
    }

    /// The vehicle on a rigid rail with the track's mean static point compliance at the wheels
    /// in series with the contact: the initial guess of the static solve.
    fn rigid_rail_guess(&self) -> Result<crate::vehicle::StaticState, SimError> {
        let nw = self.wheel_count();
        let mut c = 0.0;
        for j in 0..nw {
            c += self.static_flexibilities(j)?[j] / nw as f64;
        }
        self.vehicle
            .static_on_rigid_rail(|d| {
                let f = self.contact.force_in_series(ROUND_WHEEL_ANGLE, d, c).1;
                (f.force_n, f.stiffness_n_per_m)
            })
            .map_err(|e| SimError::invalid("fe static equilibrium", e.to_string()))
    }

    /// Lower each wheelset by the larger flat drop of its wheels (so that every wheel starts
    /// in contact, as in the modal model).
    fn lower_wheelsets_on_their_flats(&self, w: &mut DVector<f64>) {
        let info = self.vehicle.wheels();
        let mut lowered = Vec::new();
        for i in info {
            if lowered.contains(&i.bounce_dof) {
                continue;
            }
            lowered.push(i.bounce_dof);
            let drop = (0..self.wheel_count())
                .filter(|&v| info[v].bounce_dof == i.bounce_dof)
                .map(|v| flat_drop(&self.contact, &self.irregularities, v, self.wheel_x(v, 0.0)))
                .fold(0.0, f64::max);
            w[i.bounce_dof] -= drop;
        }
    }

    /// Static flexibilities of the FE track from wheel k to every wheel j at their contact
    /// points: the displacement at j (down positive) per unit load at k, clamped-element part
    /// included.
    fn static_flexibilities(&self, k: usize) -> Result<Vec<f64>, SimError> {
        let load = RailLoad {
            rail: self.wheel_rail[k],
            x_m: self.wheels[k].xc,
            load_n: 1.0,
        };
        let st = self.track.static_solve(&[load])?;
        Ok((0..self.wheel_count())
            .map(|j| -st.rail_displacement(self.wheel_rail[j], self.wheels[j].xc))
            .collect())
    }

    /// The static contact forces for vehicle coordinates `w` (into `self.force`, with the
    /// table's contact points iterated), and the residual K_v w − F_ext − Bᵀ F with the
    /// matrices the Jacobian needs.
    fn static_residual(
        &mut self,
        w: &DVector<f64>,
    ) -> Result<(DVector<f64>, StaticLinearisation), SimError> {
        let nw = self.wheel_count();
        let wheel_z = &self.wheel_map * w;
        let mut flex = DMatrix::zeros(nw, nw);
        for _ in 0..OFFSET_PASSES {
            for k in 0..nw {
                let column = self.static_flexibilities(k)?;
                for j in 0..nw {
                    flex[(j, k)] = column[j];
                }
            }
            let delta_star: Vec<f64> = (0..nw)
                .map(|j| {
                    let c = &self.wheels[j];
                    compression(0.0, c.rail_irregularity, wheel_z[j], c.eta)
                })
                .collect();
            let angles: Vec<f64> = self.wheels.iter().map(|c| c.alpha).collect();
            solve_contact(
                &self.contact,
                &angles,
                &delta_star,
                &flex,
                self.force_scale,
                &mut self.force,
            )?;
            if !self.update_contact_points(0.0) {
                break;
            }
        }
        let stiffness: Vec<f64> = (0..nw)
            .map(|j| {
                let delta = self.compression_with(j, &flex, &wheel_z);
                self.contact
                    .force(self.wheels[j].alpha, delta)
                    .stiffness_n_per_m
            })
            .collect();
        let f = DVector::from_column_slice(&self.force);
        let r = self.vehicle.stiffness_matrix() * w
            - DVector::from_column_slice(self.vehicle.external_force())
            - self.wheel_map.transpose() * f;
        Ok((r, StaticLinearisation { flex, stiffness }))
    }

    /// Static compression of wheel j for the current forces.
    fn compression_with(&self, j: usize, flex: &DMatrix<f64>, wheel_z: &DVector<f64>) -> f64 {
        let c = &self.wheels[j];
        let v: f64 = -(0..self.wheel_count())
            .map(|k| flex[(j, k)] * self.force[k])
            .sum::<f64>();
        compression(v, c.rail_irregularity, wheel_z[j], c.eta)
    }

    /// K_v + Bᵀ (I + k A)⁻¹ k B.
    fn static_jacobian(&self, lin: &StaticLinearisation) -> DMatrix<f64> {
        let nw = self.wheel_count();
        let k = DMatrix::from_diagonal(&DVector::from_column_slice(&lin.stiffness));
        let s = (DMatrix::identity(nw, nw) + &k * &lin.flex)
            .lu()
            .solve(&k)
            .unwrap_or_else(|| DMatrix::zeros(nw, nw));
        self.vehicle.stiffness_matrix() + self.wheel_map.transpose() * s * &self.wheel_map
    }

    /// Set the dynamic state to the static solution for vehicle coordinates `w` and the
    /// current forces.
    fn set_static_state(&mut self, w: DVector<f64>, iterations: usize) -> FeStatic {
        let loads = self.loads();
        let st = self
            .track
            .static_solve(&loads)
            .expect("contact points lie on the rail");
        self.track_state = Kinematics::at_rest(st.displacements().to_vec());
        self.vehicle_state = Kinematics::at_rest(w.iter().copied().collect());
        self.time = 0.0;
        FeStatic {
            iterations,
            forces: self.forces(),
        }
    }

    /// The contact loads on the rails.
    fn loads(&self) -> Vec<RailLoad> {
        (0..self.wheel_count())
            .map(|w| RailLoad {
                rail: self.wheel_rail[w],
                x_m: self.wheels[w].xc,
                load_n: self.force[w],
            })
            .collect()
    }

    /// The known weighted track load of a step: −α L_n (L_n = −Σ F N at the current points).
    fn track_known_load(&self) -> Vec<f64> {
        let alpha = self.hht().alpha;
        let mut f = vec![0.0; self.track.dofs()];
        for (c, &force) in self.wheels.iter().zip(&self.force) {
            for (&d, &n) in c.point.dofs.iter().zip(&c.point.shape) {
                f[d] += alpha * force * n;
            }
        }
        f
    }

    /// The known weighted vehicle load: F_ext − α Bᵀ F_n.
    fn vehicle_known_load(&self) -> Vec<f64> {
        let alpha = self.hht().alpha;
        let bf = self.wheel_map.transpose() * DVector::from_column_slice(&self.force);
        self.vehicle
            .external_force()
            .iter()
            .zip(bf.iter())
            .map(|(e, b)| e - alpha * b)
            .collect()
    }

    /// Advance one time step (module docs). On error (the contact solve failed, or the state
    /// is not finite) the state is left at the last good step.
    pub fn step(&mut self) -> Result<(), SimError> {
        let t = self.time + self.hht().step_s;
        let alpha = self.hht().alpha;
        let nw = self.wheel_count();
        let mut a_track = self.track_known_load();
        self.track_stepper.begin(&self.track_state, &mut a_track);
        let mut a_vehicle = self.vehicle_known_load();
        self.vehicle_stepper
            .begin(&self.vehicle_state, &mut a_vehicle);
        self.stats.back_substitutions += 1;
        // Vehicle: w_j = B_j (w̃ + βh² a*) + vehicle flexibility · F.
        let wheel_z0: Vec<f64> = (0..nw)
            .map(|j| {
                let info = self.vehicle.wheels()[j];
                let z = |i: usize| self.vehicle_stepper.displacement(i, a_vehicle[i]);
                z(info.bounce_dof) + info.y_m * z(info.roll_dof)
            })
            .collect();
        let saved = (self.force.clone(), self.wheels.clone());
        self.update_contact_points(t);
        for pass in 1..=OFFSET_PASSES {
            if let Err(e) = self.solve_step_contact(&a_track, &wheel_z0) {
                (self.force, self.wheels) = saved;
                return Err(self.diverged(t, &e.to_string()));
            }
            // With a table the contact point follows the force; Hertz is done in one pass.
            if !self.contact.is_table() || pass == OFFSET_PASSES {
                break;
            }
            let before = self.wheels.clone();
            if !self.update_contact_points(t) {
                self.wheels = before;
                break;
            }
        }
        // a = a* − (1 + α) Σ_k F_k K̂⁻¹ N_k, and the vehicle's a* + (1 + α) K̂_v⁻¹ Bᵀ F.
        for k in 0..nw {
            let f = (1.0 + alpha) * self.force[k];
            if f == 0.0 {
                continue;
            }
            let shape = self.wheels[k].point.shape;
            for (col, n) in self.influence[k].columns.iter().zip(shape) {
                let s = f * n;
                a_track.iter_mut().zip(col).for_each(|(a, c)| *a -= s * c);
            }
        }
        let fv = &self.vehicle_influence * DVector::from_column_slice(&self.force) * (1.0 + alpha);
        a_vehicle
            .iter_mut()
            .zip(fv.iter())
            .for_each(|(a, f)| *a += f);
        if !a_track.iter().chain(&a_vehicle).all(|a| a.is_finite()) {
            (self.force, self.wheels) = saved;
            return Err(self.diverged(t, "the accelerations are not finite"));
        }
        self.track_stepper.end(&a_track, &mut self.track_state);
        self.vehicle_stepper
            .end(&a_vehicle, &mut self.vehicle_state);
        self.time = t;
        self.stats.steps += 1;
        Ok(())
    }

    /// The contact forces of a step at the current contact points, given a* of the track
    /// (`a_track`) and the wheels' displacements without contact force (`wheel_z0`).
    fn solve_step_contact(&mut self, a_track: &[f64], wheel_z0: &[f64]) -> Result<(), SimError> {
        let nw = self.wheel_count();
        let weight = (1.0 + self.hht().alpha) * self.hht().beta_h2();
        for j in 0..nw {
            let point = self.wheels[j].point;
            self.stats.back_substitutions +=
                self.influence[j].ensure(&self.track_stepper, self.wheel_rail[j], &point);
        }
        let mut delta_star = vec![0.0; nw];
        let mut flex = DMatrix::zeros(nw, nw);
        for j in 0..nw {
            let c = &self.wheels[j];
            let v: f64 = (0..4)
                .map(|i| {
                    let d = c.point.dofs[i];
                    c.point.shape[i] * self.track_stepper.displacement(d, a_track[d])
                })
                .sum();
            delta_star[j] = compression(v, c.rail_irregularity, wheel_z0[j], c.eta);
            for k in 0..nw {
                let track = self.influence[k].flexibility(&self.wheels[k].point.shape, &c.point);
                flex[(j, k)] = weight * track
                    + self.vehicle_flexibility[(j, k)]
                    + self.clamped_flexibility(j, k);
            }
        }
        let angles: Vec<f64> = self.wheels.iter().map(|c| c.alpha).collect();
        let sweeps = solve_contact(
            &self.contact,
            &angles,
            &delta_star,
            &flex,
            self.force_scale,
            &mut self.force,
        )?;
        self.stats.contact_sweeps += sweeps as u64;
        Ok(())
    }

    fn diverged(&self, t: f64, why: &str) -> SimError {
        SimError::invalid("fe time integration", format!("at t = {t:.6} s: {why}"))
    }

    /// The interaction forces at the current state, in the modal model's layout
    /// ([`Forces`]: contact force, contact point, rail displacement at it (clamped-element part
    /// included), wheel displacement, compression per wheel; every railpad force).
    pub fn forces(&self) -> Forces {
        let nw = self.wheel_count();
        let u = &self.track_state.u;
        let mut f = Forces {
            contact_n: self.force.clone(),
            ..Forces::default()
        };
        for j in 0..nw {
            let c = &self.wheels[j];
            let mut v: f64 = (0..4).map(|i| c.point.shape[i] * u[c.point.dofs[i]]).sum();
            for k in 0..nw {
                v -= self.clamped_flexibility(j, k) * self.force[k];
            }
            let wz = self.vehicle.wheel_displacement(j, &self.vehicle_state.u);
            f.contact_x_m.push(c.xc);
            f.rail_z_m.push(v);
            f.wheel_z_m.push(wz);
            f.compression_m
                .push(compression(v, c.rail_irregularity, wz, c.eta));
        }
        let n_s = self.track.sleeper_count();
        f.railpad_n = (0..2 * n_s)
            .map(|i| self.railpad_force(i / n_s, i % n_s))
            .collect();
        f.design = self
            .design_wheels
            .iter()
            .map(|&w| self.design_sample(w))
            .collect();
        f
    }

    /// The rail bending moment (N m, sagging +) at wheel `w`'s contact point
    /// ([`TrackFe::rail_moment`] with every contact force on its rail).
    pub fn rail_moment(&self, w: usize) -> f64 {
        let r = self.wheel_rail[w];
        let loads: Vec<(f64, f64)> = (0..self.wheel_count())
            .filter(|&v| self.wheel_rail[v] == r)
            .map(|v| (self.wheels[v].xc, -self.force[v]))
            .collect();
        self.track
            .rail_moment(&self.track_state.u, r, self.wheels[w].xc, &loads)
    }

    /// Wheel `w`'s design quantities ([`crate::track::bending`]) at the current state.
    fn design_sample(&self, w: usize) -> DesignSample {
        let fe = &self.track;
        let seats: Vec<f64> = (0..fe.sleeper_count()).map(|s| fe.sleeper_x(s)).collect();
        let first = near_sleepers(self.wheels[w].xc, &seats);
        let st = &self.track_state;
        let values = |s: usize| SleeperValues {
            seat_moment_nm: [0, 1].map(|r| fe.sleeper_moment(&st.u, &st.v, &st.a, s, fe.seat_y(r))),
            centre_moment_nm: fe.sleeper_moment(&st.u, &st.v, &st.a, s, 0.0),
            ballast_n: fe.ballast_force_of(&st.u, &st.v, s),
        };
        DesignSample {
            rail: self.wheel_rail[w],
            rail_moment_nm: self.rail_moment(w),
            first_sleeper: first,
            sleepers: std::array::from_fn(|k| values(first + k)),
        }
    }

    /// Railpad force of rail `r` at sleeper `s` (N, compression positive): k_p χ + c_p χ̇.
    pub fn railpad_force(&self, r: usize, s: usize) -> f64 {
        let fe = &self.track;
        let (kp, cp) = fe.railpad_coefficients();
        let rail = fe.rail_w_dof(r, fe.sleeper_station(s));
        let seat = fe.sleeper_w_dof(s, fe.seat_node(r));
        let st = &self.track_state;
        kp * pad_compression(st.u[rail], st.u[seat]) + cp * pad_compression(st.v[rail], st.v[seat])
    }
}

/// The flexibilities and contact stiffnesses of a static residual evaluation.
struct StaticLinearisation {
    flex: DMatrix<f64>,
    stiffness: Vec<f64>,
}

/// Refuse what the FE model does not represent, naming the key.
fn check_representable(scenario: &Scenario) -> Result<(), SimError> {
    let t = &scenario.track;
    if t.rail_damping_ratio != 0.0 {
        return Err(SimError::invalid(
            "track.rail_damping_ratio",
            format!(
                "{}; the FE model has no modal rail damping (Table 1 gives 0): set it to 0 or \
                 use --model modal",
                t.rail_damping_ratio
            ),
        ));
    }
    if t.railpad.law != RailpadLaw::Linear {
        return Err(SimError::invalid(
            "track.railpad.law",
            "only \"linear\" pads are in the FE model; use --model modal for tension-less or \
             curve pads",
        ));
    }
    if t.ballast.tension_less || !t.ballast.voided_sleepers.is_empty() {
        return Err(SimError::invalid(
            "track.ballast.tension_less / track.ballast.voided_sleepers",
            "the FE model has linear ballast only; use --model modal for tension-less ballast \
             or voided sleepers",
        ));
    }
    if (scenario.vehicle.wheel_lateral_half_spacing_m - t.rail_seat_m).abs() > 1e-9 {
        return Err(SimError::invalid(
            "vehicle.wheel_lateral_half_spacing_m",
            format!(
                "{} m; the wheels run on the rails, so it must equal track.rail_seat_m = {} m",
                scenario.vehicle.wheel_lateral_half_spacing_m, t.rail_seat_m
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::irregularity::{CorrugationSettings, FlatKind};
    use crate::fe::beam::timoshenko_beam;
    use crate::fe::eigen::{eigenvector, lowest_eigenvalues};
    use crate::numeric::band::BandLdlt;
    use crate::track::TrackSettings;

    /// The benchmark scenario without a flat, the wheelset's front at `start`.
    fn level(start: f64) -> Scenario {
        let mut s = Scenario::benchmark();
        s.irregularity.flat.kind = FlatKind::None;
        s.run.start_m = Some(start);
        s
    }

    /// Upward zero crossings of a sampled signal (linear interpolation), in sample units.
    fn upward_crossings(x: &[f64]) -> Vec<f64> {
        (1..x.len())
            .filter(|&i| x[i - 1] < 0.0 && x[i] >= 0.0)
            .map(|i| (i - 1) as f64 + x[i - 1] / (x[i - 1] - x[i]))
            .collect()
    }

    /// Free vibration of a free-free Timoshenko FE beam (2 m of rail, 20 elements) in its
    /// first flexural mode, 40 steps per period: the average-acceleration rule oscillates at
    /// ω̄ = (2/h) atan(ω h / 2) (the rule's exact period elongation, Hughes 1987 §9.3) with ω
    /// the FE eigenfrequency — measured within 1e-5 — which is 0.2 % below ω; HHT-α with
    /// α = −0.1 decays at the same frequency to within 0.1 %.
    #[test]
    fn free_vibration_has_the_fe_frequency_with_the_schemes_period_elongation() {
        let rail = TrackSettings::default().rail;
        let beam = timoshenko_beam(&rail, 2.0, 20).unwrap();
        let n = beam.dofs();
        let lambda = lowest_eigenvalues(&beam.stiffness, &beam.mass, 3, 1e-14).unwrap()[2];
        let omega = lambda.sqrt();
        let phi = eigenvector(&beam.stiffness, &beam.mass, lambda);
        let h = 2.0 * std::f64::consts::PI / omega / 40.0;
        let zero = SymBandMatrix::zeros(n, 3);
        let load = vec![0.0; n];
        for alpha in [0.0, -0.1] {
            let hht = Hht::new(alpha, h).unwrap();
            let ops = BandOperators::new(&beam.stiffness, &beam.mass, &zero, &hht).unwrap();
            let mut stepper = Stepper::new(hht, ops);
            let mut st = Kinematics::at_rest(phi.clone());
            st.a = phi.iter().map(|p| -lambda * p).collect();
            let mut tip = vec![st.u[0]];
            for _ in 0..400 {
                stepper.step(&mut st, &load, &load);
                tip.push(st.u[0]);
            }
            let c = upward_crossings(&tip);
            let period = (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64 * h;
            let measured = 2.0 * std::f64::consts::PI / period;
            let expected = 2.0 / h * (omega * h / 2.0).atan();
            println!(
                "alpha {alpha}: omega FE {omega:.4} rad/s, scheme {expected:.4}, measured \
                 {measured:.4} ({:+.2e}); final amplitude {:.4} of the initial",
                measured / expected - 1.0,
                tip.iter()
                    .rev()
                    .take(40)
                    .fold(0.0f64, |m, x| m.max(x.abs()))
                    / tip[0].abs()
            );
            let tol = if alpha == 0.0 { 1e-5 } else { 1e-3 };
            assert!(
                (measured / expected - 1.0).abs() < tol,
                "{measured} vs {expected}"
            );
            assert!(
                measured / omega - 1.0 < -1e-3,
                "the period elongation is visible"
            );
        }
    }

    /// The energy ½ vᵀMv + ½ uᵀKu of an undamped FE track (7 sleepers, pads and ballast
    /// without dashpots) released from a static deflection is conserved by the
    /// average-acceleration rule to 1e-9 over 2000 steps, and dissipated by HHT-α.
    #[test]
    fn undamped_average_acceleration_conserves_energy() {
        let mut t = TrackSettings {
            sleepers: 7,
            ..TrackSettings::default()
        };
        t.railpad.damping_n_s_per_m = 0.0;
        t.ballast.damping_n_s_per_m2 = 0.0;
        let fe = TrackFe::new(&t, 4).unwrap();
        let n = fe.dofs();
        let load = RailLoad {
            rail: 0,
            x_m: 1.71,
            load_n: 50e3,
        };
        let u0 = fe.static_solve(&[load]).unwrap().displacements().to_vec();
        // Released: M a0 = −K u0.
        let mut a0 = vec![0.0; n];
        fe.stiffness().mul_vec(&u0, &mut a0);
        a0.iter_mut().for_each(|a| *a = -*a);
        BandLdlt::factor(fe.mass()).solve_in_place(&mut a0);
        let energy = |st: &Kinematics| {
            let (mut mv, mut ku) = (vec![0.0; n], vec![0.0; n]);
            fe.mass().mul_vec(&st.v, &mut mv);
            fe.stiffness().mul_vec(&st.u, &mut ku);
            0.5 * (0..n)
                .map(|i| st.v[i] * mv[i] + st.u[i] * ku[i])
                .sum::<f64>()
        };
        let zero = vec![0.0; n];
        for alpha in [0.0, -0.05] {
            let hht = Hht::new(alpha, 2e-5).unwrap();
            let ops = BandOperators::new(fe.stiffness(), fe.mass(), fe.damping(), &hht).unwrap();
            let mut stepper = Stepper::new(hht, ops);
            let mut st = Kinematics {
                u: u0.clone(),
                v: vec![0.0; n],
                a: a0.clone(),
            };
            let e0 = energy(&st);
            let mut worst = 0.0f64;
            for _ in 0..2000 {
                stepper.step(&mut st, &zero, &zero);
                worst = worst.max((energy(&st) / e0 - 1.0).abs());
            }
            let e1 = energy(&st);
            println!("alpha {alpha}: E0 {e0:.6e} J, after 2000 steps {e1:.6e} J, largest drift {worst:.2e}");
            if alpha == 0.0 {
                assert!(worst < 1e-9, "energy drift {worst}");
            } else {
                assert!(e1 < e0 * (1.0 - 1e-4), "HHT-alpha dissipates: {e1} vs {e0}");
            }
        }
    }

    /// The static equilibrium carries the weight (1e-8) and its rail displacement under each
    /// wheel is the FE static solve's ([`crate::fe::track::TrackStatic::rail_displacement`],
    /// clamped-element part included) for its contact forces; a wheelset mid-element and a
    /// bogie.
    #[test]
    fn static_equilibrium_is_the_fe_static_solve_and_carries_the_weight() {
        for kind in ["wheelset", "bogie"] {
            let mut s = level(16.26);
            if kind == "bogie" {
                s.vehicle.kind = crate::vehicle::VehicleKind::Bogie;
                s.run.start_m = Some(18.0);
            }
            let mut sim = FeSimulation::new(&s).unwrap();
            let st = sim.static_equilibrium().unwrap();
            let f = &st.forces;
            let p0 = sim.vehicle().static_wheel_load_n();
            let total: f64 = f.contact_n.iter().sum();
            let weight = p0 * sim.wheel_count() as f64;
            println!(
                "{kind}: {} iterations, forces {:?} N, rail z {:?} m",
                st.iterations, f.contact_n, f.rail_z_m
            );
            assert!((total / weight - 1.0).abs() < 1e-8, "{total} vs {weight}");
            let loads: Vec<RailLoad> = (0..sim.wheel_count())
                .map(|w| RailLoad {
                    rail: sim.vehicle().wheels()[w].rail,
                    x_m: f.contact_x_m[w],
                    load_n: f.contact_n[w],
                })
                .collect();
            let fs = sim.track().static_solve(&loads).unwrap();
            for (w, l) in loads.iter().enumerate() {
                let want = fs.rail_displacement(l.rail, l.x_m);
                assert!(
                    (f.rail_z_m[w] / want - 1.0).abs() < 1e-10,
                    "{kind} wheel {w}: {} vs {want}",
                    f.rail_z_m[w]
                );
                assert!((f.contact_n[w] / p0 - 1.0).abs() < 2e-3);
            }
        }
    }

    /// Stepping from the static equilibrium at a creeping speed stays there: the static
    /// state is an equilibrium of the discrete equations (zero initial accelerations).
    #[test]
    fn the_static_equilibrium_is_a_fixed_point_of_the_step() {
        let mut s = level(16.26);
        s.run.speed_kmh = 1e-6;
        let mut sim = FeSimulation::new(&s).unwrap();
        let f0 = sim.static_equilibrium().unwrap().forces.contact_n;
        for _ in 0..100 {
            sim.step().unwrap();
        }
        for (f, g) in sim.contact_forces().iter().zip(&f0) {
            assert!((f / g - 1.0).abs() < 1e-9, "{f} vs {g}");
        }
        assert!(sim.stats().contact_sweeps <= 3 * 100, "{:?}", sim.stats());
    }

    /// A corrugation of 2 mm peak to peak and 0.15 m wavelength at 100 km/h throws the wheels
    /// off the rail: the contact force is exactly 0 in flight, contact is made again, and the
    /// state stays finite.
    #[test]
    fn loss_of_contact_passes_cleanly() {
        let mut s = level(15.0);
        s.irregularity.corrugation.push(CorrugationSettings {
            wavelength_m: 0.15,
            amplitude_m: 2e-3,
            from_m: 15.05,
            to_m: 16.0,
            ..CorrugationSettings::default()
        });
        let mut sim = FeSimulation::new(&s).unwrap();
        sim.static_equilibrium().unwrap();
        let (mut flight, mut landed_after_flight, mut peak) = (0, false, 0.0f64);
        for _ in 0..1500 {
            sim.step().unwrap();
            let f = sim.contact_forces()[0];
            assert!(f.is_finite() && f >= 0.0);
            if f == 0.0 {
                flight += 1;
            } else if flight > 0 {
                landed_after_flight = true;
            }
            peak = peak.max(f);
        }
        println!(
            "steps in flight {flight}, peak {peak:.0} N, {:?}",
            sim.stats()
        );
        assert!(flight > 10 && landed_after_flight, "flight {flight}");
        assert!(peak > 1.5 * sim.vehicle().static_wheel_load_n());
    }

    /// What the FE model does not represent is refused, naming the key.
    #[test]
    fn unrepresented_features_are_refused_naming_the_key() {
        let mut s = level(16.0);
        s.track.rail_damping_ratio = 0.01;
        let e = FeSimulation::new(&s).err().unwrap().to_string();
        assert!(e.contains("track.rail_damping_ratio"), "{e}");
        let mut s = level(16.0);
        s.track.ballast.tension_less = true;
        let e = FeSimulation::new(&s).err().unwrap().to_string();
        assert!(e.contains("track.ballast.tension_less"), "{e}");
        let mut s = level(16.0);
        s.track.railpad.law = RailpadLaw::TensionLess;
        let e = FeSimulation::new(&s).err().unwrap().to_string();
        assert!(e.contains("track.railpad.law"), "{e}");
        let mut s = level(16.0);
        s.fe.hht_alpha = -0.5;
        let e = FeSimulation::new(&s).err().unwrap().to_string();
        assert!(e.contains("fe.hht_alpha"), "{e}");
    }

    /// The row-stored factor solves like [`BandLdlt`] (1e-12) and the compressed-row product
    /// is the banded one, on the benchmark track's effective matrix.
    #[test]
    fn row_band_factor_and_sparse_product_match_the_band_ones() {
        let fe = TrackFe::new(&TrackSettings::default(), 16).unwrap();
        let n = fe.dofs();
        let a = SymBandMatrix::linear_combination(1.0, fe.mass(), 1e-9, fe.stiffness());
        let rhs: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let (mut x, mut y) = (rhs.clone(), rhs.clone());
        RowBandLdlt::factor(&a).unwrap().solve_in_place(&mut x);
        BandLdlt::factor(&a).solve_in_place(&mut y);
        let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (p, q) in x.iter().zip(&y) {
            assert!((p - q).abs() < 1e-12 * scale, "{p} vs {q}");
        }
        let csr = CsrPair::new(fe.damping(), fe.stiffness());
        let z: Vec<f64> = (0..n).map(|i| (i as f64 * 0.11).cos()).collect();
        let mut out = vec![0.0; n];
        csr.apply(&rhs, &z, &mut out);
        let (mut c, mut k) = (vec![0.0; n], vec![0.0; n]);
        fe.damping().mul_vec(&rhs, &mut c);
        fe.stiffness().mul_vec(&z, &mut k);
        let scale = k.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..n {
            assert!((out[i] - c[i] - k[i]).abs() < 1e-12 * scale);
        }
        println!(
            "benchmark track: {n} DOFs, {} non-zeros in K and C together (band: {})",
            csr.col.len(),
            n * (2 * fe.half_bandwidth() + 1)
        );
    }

    /// The step divides the output interval.
    #[test]
    fn the_step_divides_the_output_interval() {
        assert_eq!(FeSimulation::step_for_output(5e-5, 2e-5).1, 3);
        assert_eq!(FeSimulation::step_for_output(4e-5, 2e-5).1, 2);
        assert_eq!(FeSimulation::step_for_output(1e-5, 2e-5).1, 1);
        let (h, n) = FeSimulation::step_for_output(5e-5, 2e-5);
        assert!((h * n as f64 - 5e-5).abs() < 1e-18);
    }
}
