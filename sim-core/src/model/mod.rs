//! The modal model of the paper: the assembled vehicle–track model and its right-hand side
//! (this module), and around it
//!
//! - [`residual_flexibility`]: the static flexibility of the rail modes left out;
//! - [`exponential`]: its own time integrator (the linear track exact, the interaction forces
//!   collocated), which exploits the model's structure and so lives next to it;
//! - [`energy`]: the energy balance of a run (a test invariant).
//!
//! The model reads the scenario and reports its forces in the shared run vocabulary of
//! [`crate::run`], which the FE reference ([`crate::fe::dynamic`]) uses too. A new track
//! component is assembled here and in the FE reference; a new generic integrator goes in
//! [`crate::integrate`] and sees the model only through [`crate::integrate::OdeSystem`].
//!
//! # The state and the forces
//! The model's equations are eqs. (1), (2), (4), (6), (7) of the paper. The state vector is,
//! in this order,
//!
//! | block | size | what |
//! | --- | --- | --- |
//! | rail r = 0, 1 | 2 n_r each | q_rm then p_rm, eq. (6) |
//! | sleeper s = 0 .. N_s − 1 | 2 n_s each | q_sn then p_sn, eq. (4) |
//! | vehicle | 2 n_v | w then ẇ, eq. (7) |
//!
//! with the paper's first-order modal form q̇ = −2ζω q + p, ṗ = −ω² q + f (so q̇ = p − 2ζω q).
//! Signs, z up: a railpad in compression pushes its rail up and its sleeper down; a contact
//! force pushes its rail down and its wheel up. So the modal forces are
//! f_rm = Σ_s F_p φ_m(b_s) − Σ_w F_c φ_m(x_c) for the rails (eq. (2) with z up) and
//! f_sn = −Σ_r F_p ψ_n(±d_r) + (nonlinear ballast corrections) for the sleepers (eq. (1)).
//!
//! The compression of a wheel is δ = (v + r) − (w + η)
//! ([`crate::contact::irregularity::compression`]): v the rail displacement and r the rail
//! irregularity at the contact point, w the wheel's vertical displacement and η its rigid drop
//! (flat, out-of-roundness). With a contact table, η(α) and the pressure-centre offset e(α, F) come
//! from the table and the contact point is x_c = x_wheel + e; e is evaluated with the force at
//! x_wheel, then the force again at x_c.

pub mod energy;
pub mod exponential;
pub mod residual_flexibility;
mod static_jacobian;

use crate::track::ballast::{Ballast, BallastLaw};
use std::sync::{Arc, Mutex};

use crate::contact::irregularity::{compression, Irregularities};
use crate::contact::{flat_drop, wheel_angle_and_drop, WheelRailContact, ROUND_WHEEL_ANGLE};
use crate::error::{NumericalFailure, Stage};
use crate::integrate::OdeSystem;
use crate::model::residual_flexibility::ResidualFlexibility;
use crate::numeric::gmres::gmres;
use crate::numeric::kernels;
use crate::run::scenario::{Scenario, ValidScenario};
use crate::run::{check_wheels_on_rail, start_wheel_positions, Forces};
use crate::track::bending::{
    near_sleepers, DesignSample, RailBending, SleeperBending, SleeperValues,
};
use crate::track::linear::LinearTrack;
use crate::track::mode_table::ModeTable;
use crate::track::rail_modes::DEFAULT_TABLE_SPACING_M;
use crate::track::TrackSettings;
use crate::vehicle::Vehicle;
use crate::SimError;
use static_jacobian::{StaticPreconditioner, STATIC_GMRES_ITERATIONS, STATIC_GMRES_RTOL};

/// The model, built once from a [`Scenario`].
pub struct Model {
    /// Modes per rail (2 rigid + elastic).
    pub rail_mode_count: usize,
    /// Modes per sleeper (2 rigid + elastic).
    pub sleeper_mode_count: usize,
    /// Number of sleepers.
    pub sleeper_count: usize,
    pub(crate) rail_length: f64,
    /// The linear track: modes, damping, the pads' coupling vectors ([`LinearTrack`]).
    pub(crate) track: Arc<LinearTrack>,
    /// The sleeper motion at the rail seats as weights on a sleeper's state block (q, p):
    /// (ψ(y₀), 0) for the displacement at rail 0, (−2ζω ψ(y₀), ψ(y₀)) for its rate (since
    /// q̇ = p − 2ζω q), then the same for rail 1; 4 rows of 2 n_s.
    pub(crate) seat_psi_weights: Vec<f64>,
    /// ψ_n at the ballast quadrature points, point-major (only with nonlinear ballast).
    pub(crate) ballast_psi: Vec<f64>,
    pub(crate) rail_table: Arc<ModeTable>,
    /// The rail modes' residual flexibility at the contact point (`track.rail_static_correction`).
    pub(crate) rail_residual: Option<Arc<ResidualFlexibility>>,
    pub(crate) ballast: Ballast,
    /// The vehicle.
    pub vehicle: Vehicle,
    /// The contact law.
    pub contact: WheelRailContact,
    /// Irregularities.
    pub irregularities: Irregularities,
    pub(crate) speed: f64,
    /// x of each wheel at t = 0 (m).
    pub(crate) wheel_x0: Vec<f64>,
    /// Rail of each wheel.
    pub(crate) wheel_rail: Vec<usize>,
    scratch: Scratch,
    /// The railpads' spring forces after the static correction (with it only), for the
    /// energy, `[r * N_s + s]`.
    pub(crate) pad_spring: Vec<f64>,
    /// The last computed forces (filled by every right-hand-side evaluation).
    pub forces: Forces,
    /// Branches the non-smooth laws took at the last right-hand side (see [`OdeSystem::regime`]).
    regime: u64,
    /// The rail's bending moments ([`crate::track::bending`]).
    pub(crate) rail_bending: Arc<RailBending>,
    /// The sleepers' bending moments and ballast force.
    pub(crate) sleeper_bending: SleeperBending,
    /// The wheels with the flat, whose design quantities are sampled (0-based).
    pub(crate) design_wheels: Vec<usize>,
    /// While the static start is solved with tension-less pads or ballast: those laws act
    /// with their linear parts ([`Model::static_equilibrium`]).
    linear_start: bool,
}

#[derive(Default)]
struct Scratch {
    qd: Vec<f64>,
    /// q̇ of both rails' modes, `[r * n_r + m]`.
    rail_qd: Vec<f64>,
    phi: Vec<f64>,
    /// Rail motion at each seat s: (v, v̇) of rail 0, then of rail 1 (modal, eq. (2)).
    seat_motion: Vec<[f64; 4]>,
    /// Sleeper s's motion under the rails: (u, u̇) at rail 0, then at rail 1.
    sleeper_motion: Vec<[f64; 4]>,
    /// Scratch of the A⁻¹ products of both rails' pad forces, one pair per seat.
    seat_pairs: Vec<[f64; 2]>,
    wheel_acc: Vec<f64>,
    ballast_u: Vec<f64>,
    ballast_ud: Vec<f64>,
    ballast_f: Vec<f64>,
    /// The contacts' modal loads per rail, `[r * n_r + m]`; then the pads' are added.
    contact_modal: Vec<f64>,
    /// g = c_res(b_s, x_c) of the contact being computed.
    seat_g: Vec<f64>,
    /// r₁ = k_p A⁻¹ g of the contact being computed.
    seat_r1: Vec<f64>,
    /// Railpad dashpot forces c_p χ̇, `[r * N_s + s]` (with the static correction).
    pad_damping: Vec<f64>,
}

impl Model {
    /// Build the model of `scenario` (validated first).
    pub fn new(scenario: &Scenario) -> Result<Self, SimError> {
        Self::from_valid(&scenario.validated()?)
    }

    /// Build the model of a checked scenario.
    pub fn from_valid(scenario: &ValidScenario) -> Result<Self, SimError> {
        let t = &scenario.track;
        let rail_length = t.rail_length_m();
        let parts = rail_parts(t)?;
        let track = parts.track.clone();
        let sleeper = track.sleeper_modes();
        let (nr, ns, n_s) = (
            track.rail_mode_count(),
            track.sleeper_mode_count(),
            track.sleeper_count(),
        );
        let ballast = Ballast::new(&t.ballast, n_s, t.sleeper_length_m)?;
        let ballast_psi = ballast
            .quadrature()
            .points()
            .iter()
            .flat_map(|&y| (0..ns).map(move |n| (y, n)))
            .map(|(y, n)| sleeper.displacement(n, y))
            .collect();
        let vehicle = Vehicle::new(&scenario.vehicle)?;
        if (scenario.vehicle.wheel_lateral_half_spacing_m - t.rail_seat_m).abs() > 1e-9 {
            return Err(SimError::invalid(
                "vehicle.wheel_lateral_half_spacing_m",
                format!(
                    "{} m; the wheels run on the rails, so it must equal track.rail_seat_m = {} m",
                    scenario.vehicle.wheel_lateral_half_spacing_m, t.rail_seat_m
                ),
            ));
        }
        let contact =
            WheelRailContact::new(&scenario.contact, scenario.irregularity.wheel_radius_m)?;
        let irregularities = Irregularities::new(&scenario.irregularity, vehicle.wheel_count())?;
        let wheel_x0 = start_wheel_positions(scenario, &vehicle);
        let wheel_rail = vehicle.wheels().iter().map(|w| w.rail).collect();
        let nw = vehicle.wheel_count();
        let nq = ballast.quadrature().len();
        let scratch = Scratch {
            qd: vec![0.0; nr.max(ns)],
            rail_qd: vec![0.0; 2 * nr],
            phi: vec![0.0; nr],
            seat_motion: vec![[0.0; 4]; n_s],
            sleeper_motion: vec![[0.0; 4]; n_s],
            seat_pairs: vec![[0.0; 2]; n_s],
            wheel_acc: vec![0.0; vehicle.dof_count()],
            ballast_u: vec![0.0; nq],
            ballast_ud: vec![0.0; nq],
            ballast_f: vec![0.0; ns],
            contact_modal: vec![0.0; 2 * nr],
            seat_g: vec![0.0; n_s],
            seat_r1: vec![0.0; n_s],
            pad_damping: vec![0.0; 2 * n_s],
        };
        let forces = Forces {
            contact_n: vec![0.0; nw],
            contact_x_m: vec![0.0; nw],
            rail_z_m: vec![0.0; nw],
            wheel_z_m: vec![0.0; nw],
            compression_m: vec![0.0; nw],
            railpad_n: vec![0.0; 2 * n_s],
            design: Vec::new(),
        };
        let seat_psi_weights = seat_psi_weights(&track.seat_psi, &track.sleeper_c);
        let sleeper_bending = SleeperBending::new(sleeper, [t.rail_y_m(0), t.rail_y_m(1)]);
        let design_wheels = crate::run::impacts::flat_wheels(scenario, nw)?;
        let model = Model {
            rail_bending: parts.bending.clone(),
            sleeper_bending,
            design_wheels,
            rail_mode_count: nr,
            sleeper_mode_count: ns,
            sleeper_count: n_s,
            rail_length,
            seat_psi_weights,
            ballast_psi,
            rail_table: parts.table.clone(),
            rail_residual: parts.residual.clone(),
            ballast,
            vehicle,
            contact,
            irregularities,
            speed: scenario.speed_m_s(),
            wheel_x0,
            wheel_rail,
            scratch,
            pad_spring: vec![0.0; 2 * n_s],
            forces,
            regime: 0,
            track,
            linear_start: false,
        };
        model.check_wheels_on_the_track(0.0)?;
        Ok(model)
    }

    /// Rail length (m).
    pub fn rail_length_m(&self) -> f64 {
        self.rail_length
    }

    /// Speed (m/s).
    pub fn speed_m_s(&self) -> f64 {
        self.speed
    }

    /// x of wheel `w` at time `t` (m).
    pub fn wheel_x(&self, w: usize, t: f64) -> f64 {
        self.wheel_x0[w] + self.speed * t
    }

    /// Number of wheels.
    pub fn wheel_count(&self) -> usize {
        self.wheel_x0.len()
    }

    /// Offset of rail r's block in the state.
    pub(crate) fn rail_offset(&self, r: usize) -> usize {
        2 * r * self.rail_mode_count
    }

    /// Offset of sleeper s's block in the state.
    pub(crate) fn sleeper_offset(&self, s: usize) -> usize {
        4 * self.rail_mode_count + 2 * s * self.sleeper_mode_count
    }

    /// Offset of the vehicle block (w, then ẇ).
    pub fn vehicle_offset(&self) -> usize {
        self.sleeper_offset(self.sleeper_count)
    }

    /// Every wheel must stay on the rail, with room for the contact patch.
    pub fn check_wheels_on_the_track(&self, t: f64) -> Result<(), SimError> {
        let xs: Vec<f64> = (0..self.wheel_count())
            .map(|w| self.wheel_x(w, t))
            .collect();
        check_wheels_on_rail(&xs, t, self.rail_length)
    }

    /// Rail displacement (m) at `x` of rail `r` in state `y`, using `phi` as scratch.
    fn rail_displacement(&self, y: &[f64], r: usize, x: f64, phi: &mut [f64]) -> f64 {
        self.rail_table.eval_all(x, phi);
        let q = &y[self.rail_offset(r)..self.rail_offset(r) + self.rail_mode_count];
        dot(phi, q)
    }

    /// The static equilibrium at t = 0 (zero velocities), solved by Newton's method with the
    /// contact iterated, from the vehicle's equilibrium on a rigid rail. Returns the state.
    pub fn static_equilibrium(&mut self) -> Result<StaticSolution, SimError> {
        let n = self.dim();
        let mut y = vec![0.0; n];
        let rigid = self
            .vehicle
            .static_on_rigid_rail(|d| {
                let f = self.contact.force(ROUND_WHEEL_ANGLE, d);
                (f.force_n, f.stiffness_n_per_m)
            })
            .map_err(|e| match e {
                e @ SimError::Numerical { .. } => e,
                e => SimError::invalid("static equilibrium", e.to_string()),
            })?;
        let vo = self.vehicle_offset();
        y[vo..vo + self.vehicle.dof_count()].copy_from_slice(&rigid.displacements);
        // A wheel that starts on its flat sits lower by its rigid drop: lower its wheelset by
        // the larger drop of its two wheels, so that every wheel starts in contact.
        let mut lowered: Vec<usize> = Vec::new();
        for w in 0..self.wheel_count() {
            let dof = self.vehicle.wheels()[w].bounce_dof;
            if lowered.contains(&dof) {
                continue;
            }
            lowered.push(dof);
            let drop = (0..self.wheel_count())
                .filter(|&v| self.vehicle.wheels()[v].bounce_dof == dof)
                .map(|v| self.start_drop(v))
                .fold(0.0, f64::max);
            y[vo + dof] -= drop;
        }
        let unknowns = self.static_unknowns();
        // Tension-less pads or ballast: on the undeformed track every pad and ballast point
        // sits on the law's kink (no force, no stiffness in tension), where Newton's method has
        // no Jacobian, and with no rail weight or fastening preload in the model the lifted
        // parts of the track have no unique rest position. So the start is the equilibrium
        // with those laws' linear parts; the tension it puts in the lifted pads and ballast is
        // released at t = 0 (`start_imbalance_n`).
        let clamps = self.has_tension_clamps();
        self.linear_start = clamps;
        let recent = RECENT_STATIC_STATES
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone();
        let solved = match self.static_state_among(&recent, &unknowns) {
            Some(y) => Ok((y, 0)),
            None => self.static_newton(y, &unknowns),
        };
        self.linear_start = false;
        if let Ok((y, _)) = &solved {
            remember_static_state(y);
        }
        let (y, iterations) = solved?;
        let start_imbalance_n = clamps.then(|| max_abs(&self.static_residual(&y, &unknowns)));
        self.rhs(0.0, &y.clone(), &mut vec![0.0; n]);
        self.evaluate_design(&y);
        Ok(StaticSolution {
            state: y,
            iterations,
            forces: self.forces.clone(),
            start_imbalance_n,
        })
    }

    /// The first of `candidates` (recent runs' static states, [`RECENT_STATIC_STATES`]) that
    /// is this model's static equilibrium too: its residual is within the tolerance of
    /// [`Model::static_newton`]. A study's runs that differ in speed only start from the same
    /// rest, and the check (one residual) costs a thousandth of a solve.
    fn static_state_among(
        &mut self,
        candidates: &[Arc<Vec<f64>>],
        unknowns: &[usize],
    ) -> Option<Vec<f64>> {
        let (tol, n) = (self.static_tolerance_n(), self.dim());
        candidates.iter().filter(|y| y.len() == n).find_map(|y| {
            let mut y = y.as_ref().clone();
            self.set_static_momenta(&mut y);
            let norm = max_abs(&self.static_residual(&y, unknowns));
            (norm <= tol).then_some(y)
        })
    }

    /// The static residual (N) below which the state is the equilibrium: 1e-10 of the
    /// vehicle's weight.
    fn static_tolerance_n(&self) -> f64 {
        1e-10 * self.vehicle.static_wheel_load_n() * self.wheel_count() as f64
    }

    /// Whether a law clamps its force at zero in tension: tension-less pads or ballast.
    fn has_tension_clamps(&self) -> bool {
        self.track.pad.is_tension_less()
            || (0..self.sleeper_count).any(|s| self.ballast.law(s) == BallastLaw::TensionLess)
    }

    /// Newton's method with backtracking on the static residual from `y`: the state and the
    /// iterations taken.
    fn static_newton(
        &mut self,
        mut y: Vec<f64>,
        unknowns: &[usize],
    ) -> Result<(Vec<f64>, usize), SimError> {
        let tol = self.static_tolerance_n();
        let mut g = self.static_residual(&y, unknowns);
        let mut norm = max_abs(&g);
        // Newton–Krylov: each step by GMRES on finite-difference products with the Jacobian
        // at the current state, preconditioned by the Jacobian's blocks at the first
        // ([`StaticPreconditioner`]; a residual per rail mode, vehicle displacement and
        // sleeper mode number). Where GMRES does not converge, chord Newton on the whole
        // Jacobian (a residual per unknown, and faer's dense LU on this thread: the same bits
        // for every thread count). Either is rebuilt at the current state when a step cuts
        // the residual by less than 4x.
        let mut pre: Option<StaticPreconditioner> = None;
        let mut lu: Option<crate::numeric::kernels::SequentialLu> = None;
        let mut last_norm = f64::INFINITY;
        for iteration in 0..40 {
            if norm <= tol {
                return Ok((y, iteration));
            }
            if norm > 0.25 * last_norm {
                (pre, lu) = (None, None);
            }
            last_norm = norm;
            let step = self.static_step(&y, unknowns, &g, &mut pre, &mut lu);
            if !step.iter().all(|v| v.is_finite()) {
                return Err(SimError::numerical(
                    Stage::StaticEquilibrium,
                    NumericalFailure::Singular,
                    "singular Jacobian: a body is not supported (is every wheel in contact?)",
                ));
            }
            // Backtracking: halve the step until the residual falls.
            let mut lambda = 1.0;
            loop {
                let mut trial = y.clone();
                for (k, &i) in unknowns.iter().enumerate() {
                    trial[i] -= lambda * step[k];
                }
                self.set_static_momenta(&mut trial);
                let gt = self.static_residual(&trial, unknowns);
                let nt = max_abs(&gt);
                if nt < norm || lambda < 1e-6 {
                    (y, g, norm) = (trial, gt, nt);
                    break;
                }
                lambda *= 0.5;
            }
        }
        Err(SimError::numerical(
            Stage::StaticEquilibrium,
            NumericalFailure::NotConverged {
                iterations: Some(40),
                residual: Some(norm),
            },
            format!(
                "Newton's method did not converge in 40 iterations (residual {norm:.3e} N); \
                 check the contact law and the track stiffness"
            ),
        ))
    }

    /// The Newton step Δ with J Δ = g at `y` (J the static residual's Jacobian), by GMRES
    /// preconditioned by `pre` (built here if None), or, where that does not converge, by
    /// the dense LU `lu` of J (factored here if None; then kept for the next steps).
    fn static_step(
        &mut self,
        y: &[f64],
        unknowns: &[usize],
        g: &[f64],
        pre: &mut Option<StaticPreconditioner>,
        lu: &mut Option<crate::numeric::kernels::SequentialLu>,
    ) -> Vec<f64> {
        if lu.is_none() {
            if pre.is_none() {
                *pre = Some(self.static_preconditioner(y, unknowns, g));
            }
            let p = pre.as_ref().expect("built above");
            // The product's step: the columns' step, on the largest unknown.
            let size = unknowns.iter().fold(0.0f64, |m, &i| m.max(y[i].abs()));
            let h = static_fd_step(size);
            let mut trial = y.to_vec();
            let solved = gmres(
                g,
                STATIC_GMRES_RTOL,
                STATIC_GMRES_ITERATIONS,
                |v, out| {
                    let vmax = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                    let eps = h / vmax.max(f64::MIN_POSITIVE);
                    for (k, &i) in unknowns.iter().enumerate() {
                        trial[i] = y[i] + eps * v[k];
                    }
                    self.set_static_momenta(&mut trial);
                    let gp = self.static_residual(&trial, unknowns);
                    for ((o, a), b) in out.iter_mut().zip(&gp).zip(g) {
                        *o = (a - b) / eps;
                    }
                },
                |v, out| p.precondition(v, out),
            );
            if let Some((step, _)) = solved {
                return step;
            }
        }
        let lu = lu.get_or_insert_with(|| {
            let jac = self.static_jacobian(y, unknowns, g);
            crate::numeric::kernels::SequentialLu::new(jac)
        });
        lu.solve(g)
    }

    /// The static Jacobian's blocks at `y` ([`StaticPreconditioner`]): a finite-difference
    /// column for each rail mode and vehicle displacement, and each sleeper's own block from
    /// one residual per sleeper mode number, every sleeper moved at once (the sleepers couple
    /// to each other only through the rail).
    fn static_preconditioner(
        &mut self,
        y: &[f64],
        unknowns: &[usize],
        g: &[f64],
    ) -> StaticPreconditioner {
        let k = unknowns.len();
        let (nr, ns, n_s) = (
            self.rail_mode_count,
            self.sleeper_mode_count,
            self.sleeper_count,
        );
        let sleeper_start = 2 * nr;
        let sleeper_end = sleeper_start + n_s * ns;
        let step = static_fd_step;
        let mut trial = y.to_vec();
        let mut primary_columns = Vec::new();
        for col in (0..sleeper_start).chain(sleeper_end..k) {
            primary_columns.extend(self.static_column(&mut trial, y, unknowns, g, col));
        }
        let mut blocks = vec![0.0; n_s * ns * ns];
        for n in 0..ns {
            let cols: Vec<usize> = (0..n_s).map(|s| sleeper_start + s * ns + n).collect();
            for &c in &cols {
                trial[unknowns[c]] = y[unknowns[c]] + step(y[unknowns[c]]);
            }
            self.set_static_momenta(&mut trial);
            let gp = self.static_residual(&trial, unknowns);
            for (s, &c) in cols.iter().enumerate() {
                let h = step(y[unknowns[c]]);
                for m in 0..ns {
                    let row = sleeper_start + s * ns + m;
                    // Block s, row m, column n (row-major).
                    blocks[(s * ns + m) * ns + n] = (gp[row] - g[row]) / h;
                }
                trial[unknowns[c]] = y[unknowns[c]];
            }
        }
        self.set_static_momenta(&mut trial);
        StaticPreconditioner::new(&primary_columns, &blocks, k, sleeper_start, n_s, ns)
    }

    /// Indices of the static unknowns: every q and every w (not p, not ẇ).
    fn static_unknowns(&self) -> Vec<usize> {
        let mut u = Vec::new();
        for r in 0..2 {
            let o = self.rail_offset(r);
            u.extend(o..o + self.rail_mode_count);
        }
        for s in 0..self.sleeper_count {
            let o = self.sleeper_offset(s);
            u.extend(o..o + self.sleeper_mode_count);
        }
        let vo = self.vehicle_offset();
        u.extend(vo..vo + self.vehicle.dof_count());
        u
    }

    /// p = 2ζω q, so that q̇ = 0 (ẇ stays 0).
    fn set_static_momenta(&self, y: &mut [f64]) {
        let nr = self.rail_mode_count;
        for r in 0..2 {
            let o = self.rail_offset(r);
            for m in 0..nr {
                y[o + nr + m] = self.track.rail_c[m] * y[o + m];
            }
        }
        let ns = self.sleeper_mode_count;
        for s in 0..self.sleeper_count {
            let o = self.sleeper_offset(s);
            for n in 0..ns {
                y[o + ns + n] = self.track.sleeper_c[n] * y[o + n];
            }
        }
    }

    /// The static residual: the generalized accelerations ṗ (modal) and M ẅ (vehicle) at rest.
    fn static_residual(&mut self, y: &[f64], unknowns: &[usize]) -> Vec<f64> {
        let mut dy = vec![0.0; y.len()];
        self.rhs(0.0, y, &mut dy);
        let nr = self.rail_mode_count;
        let ns = self.sleeper_mode_count;
        let vo = self.vehicle_offset();
        let nv = self.vehicle.dof_count();
        let mass = self.vehicle.mass_matrix().diagonal();
        unknowns
            .iter()
            .map(|&i| {
                if i >= vo {
                    // ẅ at index vo + nv + (i - vo); scaled by the mass: a force.
                    dy[i + nv] * mass[i - vo]
                } else if i < 4 * nr {
                    dy[i + nr]
                } else {
                    dy[i + ns]
                }
            })
            .collect()
    }

    /// Finite-difference Jacobian of the static residual.
    fn static_jacobian(&mut self, y: &[f64], unknowns: &[usize], g: &[f64]) -> faer::Mat<f64> {
        let k = unknowns.len();
        let mut jac = faer::Mat::zeros(k, k);
        let mut trial = y.to_vec();
        for col in 0..k {
            let column = self.static_column(&mut trial, y, unknowns, g, col);
            for (row, v) in column.into_iter().enumerate() {
                jac[(row, col)] = v;
            }
        }
        self.set_static_momenta(&mut trial);
        jac
    }

    /// Column `col` of the static residual's Jacobian at `y` (residual `g`), by a forward
    /// difference of [`static_fd_step`]; `trial` holds `y` and is left so, its momenta those
    /// of the perturbed state.
    fn static_column(
        &mut self,
        trial: &mut [f64],
        y: &[f64],
        unknowns: &[usize],
        g: &[f64],
        col: usize,
    ) -> Vec<f64> {
        let i = unknowns[col];
        let h = static_fd_step(y[i]);
        trial[i] = y[i] + h;
        self.set_static_momenta(trial);
        let gp = self.static_residual(trial, unknowns);
        trial[i] = y[i];
        gp.iter().zip(g).map(|(a, b)| (a - b) / h).collect()
    }

    /// The contact point, compression and force of wheel `w` at time `t` in state `y`.
    fn wheel_contact(
        &mut self,
        t: f64,
        y: &[f64],
        w: usize,
        phi: &mut [f64],
        sc: &mut Scratch,
    ) -> (f64, f64, f64, f64) {
        let x = self.wheel_x(w, t);
        let r = self.wheel_rail[w];
        let vo = self.vehicle_offset();
        let wz = self
            .vehicle
            .wheel_displacement(w, &y[vo..vo + self.vehicle.dof_count()]);
        let (alpha, eta) = wheel_angle_and_drop(&self.contact, &self.irregularities, w, x);
        let mut xc = x;
        let (mut v, mut delta, mut f) = self.contact_at(y, r, xc, wz, eta, alpha, phi, sc);
        if let Some(e) = self.contact.contact_point_shift(alpha, f) {
            xc = (x + e).clamp(0.0, self.rail_length);
            (v, delta, f) = self.contact_at(y, r, xc, wz, eta, alpha, phi, sc);
        }
        self.forces.contact_x_m[w] = xc;
        self.forces.rail_z_m[w] = v;
        self.forces.wheel_z_m[w] = wz;
        self.forces.compression_m[w] = delta;
        (xc, v, delta, f)
    }

    /// (rail displacement, contact compression, force) with the contact at `xc` of rail `r`:
    /// the rail displacement v_m (modal, plus the residual response to the pad forces R⁰) gives
    /// the total compression δ = (v_m + r) − (w + η), shared between the contact and the
    /// rail's residual compliance c_eff ([`WheelRailContact::force_in_series`]); the rail then
    /// sits at v_m − c_eff F. Leaves r₁ in `sc.seat_r1` (see [`ResidualFlexibility`]).
    #[allow(clippy::too_many_arguments)]
    fn contact_at(
        &self,
        y: &[f64],
        r: usize,
        xc: f64,
        wz: f64,
        eta: f64,
        alpha: f64,
        phi: &mut [f64],
        sc: &mut Scratch,
    ) -> (f64, f64, f64) {
        let mut vm = self.rail_displacement(y, r, xc, phi);
        let mut c = 0.0;
        if let Some(res) = &self.rail_residual {
            let n_s = self.sleeper_count;
            let r0 = &self.forces.railpad_n[r * n_s..(r + 1) * n_s];
            let (explicit, c_eff) = res.contact_terms(xc, r0, &mut sc.seat_g, &mut sc.seat_r1);
            vm += explicit;
            c = c_eff;
        }
        let total = compression(vm, self.irregularities.rail(r, xc), wz, eta);
        let (delta, f) = self.contact.force_in_series(alpha, total, c);
        (vm - c * f.force_n, delta, f.force_n)
    }
}

impl Model {
    /// Rigid drop η of wheel `w` at t = 0 (m).
    fn start_drop(&self, w: usize) -> f64 {
        flat_drop(&self.contact, &self.irregularities, w, self.wheel_x(w, 0.0))
    }

    /// Regime bits of wheel `w` with force `f`: bit 0 contact, bit 1 on the flat's zone
    /// (a rounded flat's cosine, or within the fresh flat's or the table's angle range).
    pub(crate) fn wheel_regime_bits(&self, w: usize, t: f64, f: f64) -> u64 {
        let x = self.wheel_x(w, t);
        let on_flat = match self.irregularities.flat_angle(w, x) {
            Some(alpha) => match &self.contact {
                WheelRailContact::Table { law, .. } => {
                    let (a0, a1) = law.angle_range();
                    alpha >= a0 && alpha <= a1
                }
                WheelRailContact::Hertz { .. } => self.irregularities.flat_drop(w, x) > 0.0,
            },
            None => false,
        };
        u64::from(f > 0.0) | (u64::from(on_flat) << 1)
    }
}

/// The static equilibrium.
#[derive(Clone, Debug)]
pub struct StaticSolution {
    /// The state (velocities zero).
    pub state: Vec<f64>,
    /// Newton iterations.
    pub iterations: usize,
    /// The interaction forces in equilibrium.
    pub forces: Forces,
    /// With tension-less pads or ballast: the largest force imbalance (N) of the start under
    /// the true laws, the tension in the lifted pads and ballast of the linear-part
    /// equilibrium, released at t = 0 ([`Model::static_equilibrium`]). None otherwise.
    pub start_imbalance_n: Option<f64>,
}

/// The rail's modal data of a track: its modes, their table at moving points, the static
/// correction and the bending-moment tables. They depend on the track settings alone and are
/// a third of a short run's set-up (measured: `docs/performance.md`), so the
/// last track's are kept for the process: the runs of an impact study, or of a Python sweep,
/// on one track build them once. The shared data are the same bits as a fresh build.
struct RailParts {
    track: Arc<LinearTrack>,
    table: Arc<ModeTable>,
    residual: Option<Arc<ResidualFlexibility>>,
    bending: Arc<RailBending>,
}

/// The static states of the last few runs in this process, the newest first
/// ([`Model::static_state_among`]).
static RECENT_STATIC_STATES: Mutex<Vec<Arc<Vec<f64>>>> = Mutex::new(Vec::new());

/// How many static states [`RECENT_STATIC_STATES`] keeps: a study's two threads, and a run of
/// another model in between.
const RECENT_STATIC_STATE_COUNT: usize = 4;

/// Drop what this process keeps from its runs for the next ones: the last track's rail data,
/// the exponential integrator's step tables and the recent static states. The next run then
/// builds them as a fresh process does (a benchmark timing a single run; or to release their
/// memory, tens of MB on a long track).
pub fn forget_shared_data() {
    *LAST_RAIL.lock().unwrap_or_else(|e| e.into_inner()) = None;
    RECENT_STATIC_STATES
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .clear();
    exponential::forget_shared_tables();
}

/// Keep `y` in [`RECENT_STATIC_STATES`].
fn remember_static_state(y: &[f64]) {
    let mut recent = RECENT_STATIC_STATES
        .lock()
        .unwrap_or_else(|e| e.into_inner());
    if recent.iter().any(|r| r.as_slice() == y) {
        return;
    }
    recent.insert(0, Arc::new(y.to_vec()));
    recent.truncate(RECENT_STATIC_STATE_COUNT);
}

/// The last track's [`RailParts`] (see there).
static LAST_RAIL: Mutex<Option<(TrackSettings, Arc<RailParts>)>> = Mutex::new(None);

/// The [`RailParts`] of `t`, from [`LAST_RAIL`] or built (and kept). The lock is held while
/// building, so that parallel runs on one track build it once.
fn rail_parts(t: &TrackSettings) -> Result<Arc<RailParts>, SimError> {
    let mut last = LAST_RAIL.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((track, parts)) = last.as_ref() {
        if track == t {
            return Ok(parts.clone());
        }
    }
    let parts = Arc::new(build_rail_parts(t)?);
    *last = Some((t.clone(), parts.clone()));
    Ok(parts)
}

/// The modes of `t` in words ([`TrackSettings::describe_built_modes`]), from the process's
/// rail data, which the model then takes: a run header printed before the model is built
/// costs no second Wittrick–Williams count and no second set of rail modes.
pub fn describe_track_modes(t: &TrackSettings) -> Result<String, SimError> {
    let parts = rail_parts(t)?;
    Ok(t.describe_built_modes(parts.track.rail_modes(), parts.track.sleeper_modes()))
}

fn build_rail_parts(t: &TrackSettings) -> Result<RailParts, SimError> {
    let track = LinearTrack::new(t)?;
    let rail = track.rail_modes();
    let rail_table = rail.table(DEFAULT_TABLE_SPACING_M)?;
    let rail_residual = t
        .rail_static_correction
        .then(|| {
            if t.railpad.law != crate::track::railpad::RailpadLaw::Linear {
                return Err(SimError::invalid(
                    "track.rail_static_correction",
                    "the static correction needs linear railpads (track.railpad.law = \"linear\"); \
                     set track.rail_static_correction = false to use a nonlinear pad law",
                ));
            }
            let (k_p, _) = track.pad_coefficients();
            Ok::<_, SimError>(ResidualFlexibility::new(
                rail,
                &rail_table,
                &track.seat_x,
                k_p,
            ))
        })
        .transpose()?;
    let bending = RailBending::new(rail, crate::track::bending::DYNAMIC_MOMENT_MAX_HZ)?;
    Ok(RailParts {
        track: Arc::new(track),
        table: Arc::new(rail_table),
        residual: rail_residual.map(Arc::new),
        bending: Arc::new(bending),
    })
}

/// The rows of [`Model::seat_psi_weights`] from ψ at the two rail seats (`[r * n_s + n]`) and
/// the sleepers' 2ζω.
fn seat_psi_weights(seat_psi: &[f64], sleeper_c: &[f64]) -> Vec<f64> {
    let ns = sleeper_c.len();
    let mut w = Vec::with_capacity(8 * ns);
    for psi in seat_psi.chunks_exact(ns) {
        w.extend_from_slice(psi);
        w.extend(std::iter::repeat_n(0.0, ns));
        w.extend(psi.iter().zip(sleeper_c).map(|(p, c)| -c * p));
        w.extend_from_slice(psi);
    }
    w
}

/// Frequency scale (rad/s) below which velocity states are weighted as if at this frequency.
pub const VELOCITY_SCALE_RAD_S: f64 = 1000.0;

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The finite-difference step of a static unknown of size `v` (the static Jacobian's columns
/// and its products): 1e-7 of it, and at least 1e-13.
fn static_fd_step(v: f64) -> f64 {
    1e-7 * (1e-6 + v.abs())
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

impl OdeSystem for Model {
    fn dim(&self) -> usize {
        self.vehicle_offset() + 2 * self.vehicle.dof_count()
    }

    /// atol is meant in metres of displacement. A modal coordinate q of a mass-normalised mode
    /// of peak shape φ̂ moves the beam by about φ̂ q, so q gets the weight 1/φ̂; its partner p
    /// (a velocity) gets ω/φ̂, since a velocity error e becomes a displacement error e/ω
    /// (ω at least [`VELOCITY_SCALE_RAD_S`]). Vehicle velocities get that scale too.
    fn atol_weights(&self, w: &mut [f64]) {
        let (nr, ns) = (self.rail_mode_count, self.sleeper_mode_count);
        let rail_phi = self
            .track
            .seat_phi
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        let sleeper_phi = self
            .track
            .seat_psi
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        for r in 0..2 {
            let o = self.rail_offset(r);
            for m in 0..nr {
                w[o + m] = 1.0 / rail_phi;
                w[o + nr + m] =
                    self.track.rail_omega2[m].sqrt().max(VELOCITY_SCALE_RAD_S) / rail_phi;
            }
        }
        for s in 0..self.sleeper_count {
            let o = self.sleeper_offset(s);
            for n in 0..ns {
                w[o + n] = 1.0 / sleeper_phi;
                w[o + ns + n] = self.track.sleeper_omega2[n]
                    .sqrt()
                    .max(VELOCITY_SCALE_RAD_S)
                    / sleeper_phi;
            }
        }
        let vo = self.vehicle_offset();
        let nv = self.vehicle.dof_count();
        w[vo..vo + nv].fill(1.0);
        w[vo + nv..vo + 2 * nv].fill(VELOCITY_SCALE_RAD_S);
    }

    /// Two bits per wheel: in contact, and on its flat's zone (where η changes law).
    fn regime(&self) -> u64 {
        self.regime
    }

    fn state_name(&self, i: usize) -> String {
        let (nr, ns) = (self.rail_mode_count, self.sleeper_mode_count);
        let vo = self.vehicle_offset();
        if i < 4 * nr {
            let (r, k) = (i / (2 * nr), i % (2 * nr));
            let what = if k < nr { "q" } else { "p" };
            format!("rail {} mode {} {what}", r + 1, k % nr)
        } else if i < vo {
            let j = i - 4 * nr;
            let (s, k) = (j / (2 * ns), j % (2 * ns));
            let what = if k < ns { "q" } else { "p" };
            format!("sleeper {} mode {} {what}", s + 1, k % ns)
        } else {
            let nv = self.vehicle.dof_count();
            let k = i - vo;
            let names = self.vehicle.dof_names();
            if k < nv {
                format!("vehicle {}", names[k])
            } else {
                format!("vehicle {} velocity", names[k - nv])
            }
        }
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let mut sc = std::mem::take(&mut self.scratch);
        self.interaction_forces(t, y, &mut sc);
        self.sleeper_equations(y, dy, &mut sc);
        self.rail_equations(y, dy, &mut sc);
        // The vehicle (eq. (7)).
        let vo = self.vehicle_offset();
        let nv = self.vehicle.dof_count();
        let (wv, wd) = (&y[vo..vo + nv], &y[vo + nv..vo + 2 * nv]);
        self.vehicle
            .acceleration(wv, wd, &self.forces.contact_n, &mut sc.wheel_acc);
        dy[vo..vo + nv].copy_from_slice(wd);
        dy[vo + nv..vo + 2 * nv].copy_from_slice(&sc.wheel_acc);
        self.scratch = sc;
    }
}

impl Model {
    /// The interaction forces at state `y` and time `t` into [`Model::forces`], exactly as
    /// [`OdeSystem::rhs`] computes them, but without the derivatives (the sleeper, rail and
    /// vehicle equations: about a third of a right-hand side). For output samples, which need
    /// the forces only.
    ///
    /// # Panics
    /// If `y` is not [`OdeSystem::dim`] long.
    pub fn evaluate_forces(&mut self, t: f64, y: &[f64]) {
        assert_eq!(y.len(), self.dim(), "state length");
        let mut sc = std::mem::take(&mut self.scratch);
        self.interaction_forces(t, y, &mut sc);
        self.scratch = sc;
    }

    /// The design quantities of every flat wheel at state `y` into [`Forces::design`], from
    /// the forces of the last evaluation at `y` ([`Model::evaluate_forces`]): output samples
    /// only.
    pub fn evaluate_design(&mut self, y: &[f64]) {
        let design = (0..self.design_wheels.len())
            .map(|k| self.design_sample(y, self.design_wheels[k]))
            .collect();
        self.forces.design = design;
    }

    /// Wheel `w`'s design quantities at `y` (forces of [`Model::forces`]).
    fn design_sample(&self, y: &[f64], w: usize) -> DesignSample {
        let first = near_sleepers(self.forces.contact_x_m[w], &self.track.seat_x);
        DesignSample {
            rail: self.wheel_rail[w],
            rail_moment_nm: self.rail_moment(y, w),
            first_sleeper: first,
            sleepers: std::array::from_fn(|k| self.sleeper_values(y, first + k)),
        }
    }

    /// The rail bending moment (N m, sagging +) at wheel `w`'s contact point in state `y`
    /// with the forces of [`Model::forces`] ([`crate::track::bending`]).
    pub fn rail_moment(&self, y: &[f64], w: usize) -> f64 {
        let (nr, n_s) = (self.rail_mode_count, self.sleeper_count);
        let n = self.rail_bending.modes();
        let r = self.wheel_rail[w];
        let mut f = vec![0.0; n];
        let pads = &self.forces.railpad_n[r * n_s..(r + 1) * n_s];
        for (s, &p) in pads.iter().enumerate() {
            let row = &self.track.seat_phi[s * nr..s * nr + n];
            f.iter_mut().zip(row).for_each(|(f, phi)| *f += p * phi);
        }
        let mut phi = vec![0.0; nr.max(2 * n)];
        let on_rail: Vec<usize> = (0..self.wheel_count())
            .filter(|&v| self.wheel_rail[v] == r && self.forces.contact_n[v] != 0.0)
            .collect();
        for &v in &on_rail {
            self.rail_table
                .eval_all(self.forces.contact_x_m[v], &mut phi[..nr]);
            let force = self.forces.contact_n[v];
            f.iter_mut().zip(&phi).for_each(|(f, p)| *f -= force * p);
        }
        let o = self.rail_offset(r);
        let loads = self.track.seat_x.iter().zip(pads).map(|(&b, &p)| (b, p));
        let contacts = on_rail
            .iter()
            .map(|&v| (self.forces.contact_x_m[v], -self.forces.contact_n[v]));
        self.rail_bending.moment(
            self.forces.contact_x_m[w],
            &y[o..o + n],
            &f,
            loads.chain(contacts),
            &mut phi,
        )
    }

    /// Sleeper `s`'s moments and ballast force in state `y` with the pad forces of
    /// [`Model::forces`].
    fn sleeper_values(&self, y: &[f64], s: usize) -> SleeperValues {
        let (ns, n_s) = (self.sleeper_mode_count, self.sleeper_count);
        let o = self.sleeper_offset(s);
        let (q, p) = (&y[o..o + ns], &y[o + ns..o + 2 * ns]);
        let qd: Vec<f64> = (0..ns)
            .map(|n| p[n] - self.track.sleeper_c[n] * q[n])
            .collect();
        let pads = [self.forces.railpad_n[s], self.forces.railpad_n[n_s + s]];
        self.sleeper_bending.values(q, &qd, pads)
    }

    /// The pad and contact forces (and the regime) at (t, y): the part of the right-hand side
    /// before the equations of motion.
    fn interaction_forces(&mut self, t: f64, y: &[f64], sc: &mut Scratch) {
        self.seat_motion(y, sc);
        self.railpad_forces(y, sc);
        self.contact_forces(t, y, sc);
    }

    /// Rail displacements and velocities at the rail seats (eq. (2)), both rails in one pass
    /// over the seat shapes.
    fn seat_motion(&self, y: &[f64], sc: &mut Scratch) {
        let (nr, n_s) = (self.rail_mode_count, self.sleeper_count);
        for r in 0..2 {
            let o = self.rail_offset(r);
            let qd = &mut sc.rail_qd[r * nr..(r + 1) * nr];
            for (m, v) in qd.iter_mut().enumerate() {
                *v = y[o + nr + m] - self.track.rail_c[m] * y[o + m];
            }
        }
        let (o0, o1) = (self.rail_offset(0), self.rail_offset(1));
        let (q0, q1) = (&y[o0..o0 + nr], &y[o1..o1 + nr]);
        let (qd0, qd1) = sc.rail_qd.split_at(nr);
        debug_assert_eq!(sc.seat_motion.len(), n_s);
        kernels::row_dots(
            &self.track.seat_phi,
            nr,
            [q0, qd0, q1, qd1],
            &mut sc.seat_motion,
        );
    }

    /// Railpad forces (eq. (10)) from the modal compressions. With the static correction the
    /// spring parts k_p χ become R⁰ = A⁻¹ k_p χ ([`ResidualFlexibility`]; the contacts add
    /// their share in [`Model::contact_forces`]) and the dashpot parts c_p χ̇, which act on
    /// the modal compression rate, wait in `sc.pad_damping` until then.
    fn railpad_forces(&mut self, y: &[f64], sc: &mut Scratch) {
        let (ns, n_s) = (self.sleeper_mode_count, self.sleeper_count);
        let so = self.sleeper_offset(0);
        let w = &self.seat_psi_weights;
        let rows = [0, 1, 2, 3].map(|k| &w[2 * ns * k..2 * ns * (k + 1)]);
        let blocks = &y[so..so + 2 * ns * n_s];
        kernels::row_dots(blocks, 2 * ns, rows, &mut sc.sleeper_motion);
        let corrected = self.rail_residual.is_some();
        // The static start with tension-less pads: the law's linear part (`static_equilibrium`).
        let linear = self
            .linear_start
            .then(|| self.track.pad.linear_coefficients());
        let pad = &self.track.pad;
        let force = |chi: f64, chi_dot: f64| match linear {
            Some((k, c)) => k * chi + c * chi_dot,
            None => pad.force(chi, chi_dot),
        };
        let motion = sc.sleeper_motion.iter().zip(&sc.seat_motion).enumerate();
        for (s, (sleeper, rail)) in motion {
            for r in 0..2 {
                let chi = sleeper[2 * r] - rail[2 * r];
                let chi_dot = sleeper[2 * r + 1] - rail[2 * r + 1];
                let i = r * n_s + s;
                if corrected {
                    let spring = force(chi, 0.0);
                    self.forces.railpad_n[i] = spring;
                    sc.pad_damping[i] = force(chi, chi_dot) - spring;
                } else {
                    self.forces.railpad_n[i] = force(chi, chi_dot);
                }
            }
        }
        if let Some(res) = &self.rail_residual {
            res.relieve_pads(&mut self.forces.railpad_n, &mut sc.seat_pairs);
        }
    }

    /// Wheel–rail contact (section 2.4): forces, their modal loads on the rails, and their
    /// share of the pad forces.
    fn contact_forces(&mut self, t: f64, y: &[f64], sc: &mut Scratch) {
        let (nr, n_s) = (self.rail_mode_count, self.sleeper_count);
        sc.contact_modal.fill(0.0);
        let mut phi = std::mem::take(&mut sc.phi);
        let mut regime = 0u64;
        for w in 0..self.wheel_count() {
            let (_, _, _, f) = self.wheel_contact(t, y, w, &mut phi, sc);
            self.forces.contact_n[w] = f;
            regime |= self.wheel_regime_bits(w, t, f) << (2 * w.min(31));
            if f != 0.0 {
                // phi holds the shapes at the contact point, sc.seat_r1 its r₁.
                let r = self.wheel_rail[w];
                let cm = &mut sc.contact_modal[r * nr..(r + 1) * nr];
                cm.iter_mut().zip(&phi).for_each(|(c, p)| *c -= f * p);
                if self.rail_residual.is_some() {
                    let pads = &mut self.forces.railpad_n[r * n_s..(r + 1) * n_s];
                    pads.iter_mut()
                        .zip(&sc.seat_r1)
                        .for_each(|(p, r1)| *p += f * r1);
                }
            }
        }
        sc.phi = phi;
        self.regime = regime;
        if self.rail_residual.is_some() {
            self.pad_spring.copy_from_slice(&self.forces.railpad_n);
            let pads = self.forces.railpad_n.iter_mut();
            pads.zip(&sc.pad_damping).for_each(|(p, d)| *p += d);
        }
    }

    /// The sleeper equations (eqs. (1), (4)) with the pad forces and the ballast corrections.
    fn sleeper_equations(&mut self, y: &[f64], dy: &mut [f64], sc: &mut Scratch) {
        let (ns, n_s) = (self.sleeper_mode_count, self.sleeper_count);
        let (so, len) = (self.sleeper_offset(0), 2 * ns * n_s);
        let (psi0, psi1) = self.track.seat_psi.split_at(ns);
        let (c, w2) = (
            &self.track.sleeper_c[..ns],
            &self.track.sleeper_omega2[..ns],
        );
        let blocks = y[so..so + len].chunks_exact(2 * ns);
        let out = dy[so..so + len].chunks_exact_mut(2 * ns);
        for (s, (block, d)) in blocks.zip(out).enumerate() {
            let pad = [self.forces.railpad_n[s], self.forces.railpad_n[n_s + s]];
            let (q, p) = block.split_at(ns);
            let (dq, dp) = d.split_at_mut(ns);
            for n in 0..ns {
                dq[n] = -c[n] * q[n] + p[n];
                dp[n] = -w2[n] * q[n] + (-pad[0] * psi0[n] - pad[1] * psi1[n]);
            }
            let law = self.ballast.law(s);
            // The static start takes tension-less ballast as linear (`static_equilibrium`).
            let as_linear = self.linear_start && law == BallastLaw::TensionLess;
            if !law.is_linear() && !as_linear {
                self.ballast_correction(s, q, p, sc);
                dp.iter_mut().zip(&sc.ballast_f).for_each(|(f, b)| *f += b);
            }
        }
    }

    /// The nonlinear ballast's modal correction forces of sleeper `s` (state `q`, `p`) into
    /// `sc.ballast_f`.
    fn ballast_correction(&self, s: usize, q: &[f64], p: &[f64], sc: &mut Scratch) {
        let ns = self.sleeper_mode_count;
        for n in 0..ns {
            sc.qd[n] = p[n] - self.track.sleeper_c[n] * q[n];
        }
        let nq = self.ballast.quadrature().len();
        for j in 0..nq {
            let psi = &self.ballast_psi[j * ns..(j + 1) * ns];
            sc.ballast_u[j] = dot(psi, q);
            sc.ballast_ud[j] = dot(psi, &sc.qd[..ns]);
        }
        self.ballast.modal_correction(
            s,
            &sc.ballast_u,
            &sc.ballast_ud,
            &self.ballast_psi,
            &mut sc.ballast_f,
        );
    }

    /// Rail equations (eq. (6)): f_m = Σ_s F_s φ_m(b_s) accumulated sleeper by sleeper
    /// (contiguous rows), plus the contacts' modal loads.
    fn rail_equations(&self, y: &[f64], dy: &mut [f64], sc: &mut Scratch) {
        let (nr, n_s) = (self.rail_mode_count, self.sleeper_count);
        let (f0, f1) = sc.contact_modal.split_at_mut(nr);
        let (pads0, pads1) = self.forces.railpad_n.split_at(n_s);
        kernels::accumulate_rows(&self.track.seat_phi, [pads0, pads1], [f0, f1]);
        for r in 0..2 {
            let o = self.rail_offset(r);
            let f = &sc.contact_modal[r * nr..(r + 1) * nr];
            for m in 0..nr {
                let (q, p) = (y[o + m], y[o + nr + m]);
                dy[o + m] = -self.track.rail_c[m] * q + p;
                dy[o + nr + m] = -self.track.rail_omega2[m] * q + f[m];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn benchmark(kind: &str) -> Scenario {
        let mut s = Scenario::benchmark();
        s.vehicle.kind = match kind {
            "bogie" => crate::vehicle::VehicleKind::Bogie,
            "car" => crate::vehicle::VehicleKind::Car,
            _ => crate::vehicle::VehicleKind::Wheelset,
        };
        if kind == "car" {
            s.track.sleepers = 81;
        }
        s.irregularity.flat.kind = tables::FlatKind::None;
        s
    }

    /// The static correction assumes linear pads: a nonlinear law is refused, naming the key
    /// and the way out, and accepted with the correction off.
    #[test]
    fn static_correction_with_nonlinear_pads_is_refused_with_the_way_out() {
        let mut s = benchmark("wheelset");
        s.track.railpad.law = crate::track::railpad::RailpadLaw::TensionLess;
        let err = Model::new(&s).err().expect("refused").to_string();
        assert!(
            err.contains("track.rail_static_correction") && err.contains("false"),
            "{err}"
        );
        s.track.rail_static_correction = false;
        assert!(Model::new(&s).is_ok());
    }

    /// The output-sample path gives the right-hand side's forces and regime bit for bit, on
    /// a moving state with the flat (so the contact table and the static correction run).
    #[test]
    fn evaluate_forces_matches_the_right_hand_side() {
        for correction in [true, false] {
            let mut s = Scenario::benchmark();
            s.track.rail_static_correction = correction;
            let mut m = Model::new(&s).unwrap();
            let mut y = m.static_equilibrium().unwrap().state;
            for (i, v) in y.iter_mut().enumerate() {
                *v *= 1.0 + 1e-3 * ((i * 7919) % 13) as f64;
            }
            let t = 0.0123;
            let mut dy = vec![0.0; m.dim()];
            m.rhs(t, &y, &mut dy);
            let (forces, regime) = (m.forces.clone(), m.regime());
            let f = &mut m.forces;
            for v in [
                &mut f.contact_n,
                &mut f.contact_x_m,
                &mut f.rail_z_m,
                &mut f.wheel_z_m,
                &mut f.compression_m,
                &mut f.railpad_n,
            ] {
                v.fill(f64::NAN);
            }
            m.evaluate_forces(0.5 * t, &y);
            m.evaluate_forces(t, &y);
            assert_eq!(m.forces, forces);
            assert_eq!(m.regime(), regime);
        }
    }

    #[test]
    fn static_contact_forces_carry_the_vehicle_weight() {
        for kind in ["wheelset", "bogie", "car"] {
            let mut m = Model::new(&benchmark(kind)).unwrap();
            let st = m.static_equilibrium().unwrap();
            let p0 = m.vehicle.static_wheel_load_n();
            let total: f64 = st.forces.contact_n.iter().sum();
            println!(
                "{kind}: {} Newton iterations, forces {:?} N, rail z {:?} m",
                st.iterations, st.forces.contact_n, st.forces.rail_z_m
            );
            let weight = p0 * m.wheel_count() as f64;
            assert!(
                (total / weight - 1.0).abs() < 1e-8,
                "{kind}: {total} vs {weight}"
            );
            for &f in &st.forces.contact_n {
                assert!((f / p0 - 1.0).abs() < 2e-3, "{kind}: wheel force {f}");
            }
        }
    }

    #[test]
    fn a_recent_static_state_is_taken_only_where_it_is_the_equilibrium() {
        let s = benchmark("wheelset");
        let mut m = Model::new(&s).unwrap();
        let st = m.static_equilibrium().unwrap();
        let unknowns = m.static_unknowns();
        let solved = Arc::new(st.state.clone());
        // Off by 1 µm in the first rail mode: about 10 N of residual, far above 1e-10 of the
        // weight.
        let mut off = st.state.clone();
        off[unknowns[0]] += 1e-6;
        let off = Arc::new(off);
        let short = Arc::new(st.state[1..].to_vec());
        let found = m.static_state_among(&[short.clone(), off.clone(), solved.clone()], &unknowns);
        assert_eq!(found.as_deref(), Some(st.state.as_slice()));
        assert_eq!(m.static_state_among(&[short, off], &unknowns), None);
        // Another start (over the fourth sleeper instead of mid-bay): the state is not its
        // equilibrium.
        let mut later = s.clone();
        later.run.start_m = Some(s.track.sleeper_x_m(3));
        let mut m2 = Model::new(&later).unwrap();
        let u2 = m2.static_unknowns();
        assert_eq!(m2.static_state_among(&[solved], &u2), None);
        // The same scenario again: the same state (from the shared states or solved anew).
        let again = Model::new(&s).unwrap().static_equilibrium().unwrap();
        assert_eq!(again.state, st.state);
        assert_eq!(again.forces.contact_n, st.forces.contact_n);
    }

    #[test]
    fn a_wheel_starting_on_its_flat_still_finds_the_static_equilibrium() {
        let mut s = Scenario::benchmark();
        s.run.start_m = Some(s.irregularity.flat.position_m);
        let mut m = Model::new(&s).unwrap();
        let st = m.static_equilibrium().unwrap();
        let total: f64 = st.forces.contact_n.iter().sum();
        let weight = 2.0 * m.vehicle.static_wheel_load_n();
        assert!((total / weight - 1.0).abs() < 1e-8, "{total} vs {weight}");
        // The flat's centre is under wheel 1: its wheel sits lower than wheel 2.
        assert!(st.forces.wheel_z_m[0] < st.forces.wheel_z_m[1] - 1e-3);
    }
}
