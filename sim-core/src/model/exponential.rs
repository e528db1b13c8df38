//! The exponential collocation integrator of the modal model: the linear track and vehicle
//! propagated exactly, the interaction forces (railpads, wheel–rail contacts) solved at the
//! collocation nodes of each step.
//!
//! # Why
//! An explicit Runge–Kutta method on the model of [`crate::model`] takes steps set by the
//! stability of its highest modes (7 600 steps per simulated second with 90 rail modes,
//! three times that with 240), not by what the contact force does. But every rail and sleeper
//! mode on its own is a linear oscillator, eqs. (4), (6), and the vehicle, eq. (7), is linear
//! too: only the interaction forces couple them, and only the contact is nonlinear.
//!
//! # The method
//! Over a step [t, t + h] every interaction force — each railpad force R (eq. (10), linear) and
//! each contact force F (eq. (8) or (9)) — is represented by its interpolation polynomial
//! through its values at the Lobatto nodes t + c_i h (c_0 = 0 < c_1 < … < c_s = 1; default
//! 0, ½, 1). Each mode is then propagated *exactly* under that polynomial modal force
//! ([`crate::integrate::collocation`]): its state at node j is
//!
//! ```text
//! (q, p)(t + c_j h) = e^{A_m c_j h} (q, p)(t) + Σ_i W_{m,ji} f_{m,i},
//! ```
//!
//! f_{m,i} the modal force at node i (eq. (2) for the rails, eq. (1) for the sleepers), and
//! the vehicle likewise with its 2n_v × 2n_v matrix. The forces at the nodes j = 1..s are the
//! unknowns; collocation asks that each satisfies its law at its node's state:
//!
//! * **Railpads** (linear, so this is a linear system): R_j = K_s χ_j + c_p χ̇_j, where the
//!   compressions χ_j depend linearly on all the R_i and F_i through the propagation. The
//!   matrix of that system depends on h only; it is assembled and LU-factored once per step
//!   size (step sizes come from a ladder 2^(k/4) s, so a run uses a few dozen), split in the
//!   track's lateral symmetric and antisymmetric parts (the two rails are identical and every
//!   sleeper mode is even or odd). K_s = k_p (I + k_p C_ss)⁻¹ with the static correction
//!   ([`crate::model::residual_flexibility`]), k_p I without.
//! * **Contacts**: F_j = F(α_j, δ_j) with δ_j the compression at node j, solved by Newton's
//!   method on all wheels' node forces at once (they are coupled through the rail within the
//!   step and through the vehicle), with the rail's residual compliance in series and, with a
//!   table, the pressure-centre offset e(α, F) moving the contact point.
//! * The two are coupled (a contact force moves the nearby rail seats within the step): block
//!   Gauss–Seidel, pads for the current contact forces, then contacts for those pads. The
//!   contacts see the pads through a local linear model (the ±4 rail seats nearest each wheel,
//!   built once per attempt), so the passes contract fast; they stop when the contact forces
//!   change by less than the tolerance, or when the contraction θ seen times the last change is
//!   below a tenth of it (the stopping rule of a contracting fixed point). The first guess of
//!   the contact forces is the previous step's polynomial, extrapolated.
//!
//! With c_s = 1 the forces at a step's last node are those of the next step's first: one
//! evaluation of the couplings (rail-seat products Φq and ΦᵀR) per inner node and pass.
//!
//! # Accuracy and step control
//! The linear track is exact for any step, so the step is set by how well polynomials of
//! degree s follow the interaction forces. The local error is estimated from the history: the
//! node polynomial through the previous step's inner node (a degree-s+1 term the collocation
//! polynomial leaves out), falling back to the difference against the trapezoidal rule of the
//! forces on the first step, measured in the same weighted norm as Tsit5 (`rtol`, `atol` of
//! `[solver.exponential]` and [`crate::integrate::OdeSystem::atol_weights`]), plus the contact
//! forces' interpolation error against `force_rtol` × max(F, P0). A rejected step is retried
//! at h · 0.9 ‖e‖^(−1/3) (at least 0.2 h); after an accepted one the next is
//! h · 0.8 ‖e‖^(−1/4), within [0.2 h, 2 h], rounded down to the ladder and at most
//! `max_step_s`. A step across which a wheel makes or loses contact, or enters or leaves its
//! flat's zone, is rejected and retried up to the change (located by bisection on the node
//! polynomials), until it is crossed by a step of at most `switch_step_s`: the steps after
//! the rejection aim at the located change (each is the largest ladder step that ends short
//! of it) instead of growing past it again. (The restart after the change grows at most 2x a
//! step: a faster restart, 4x, saved 2 % of the attempts on the benchmark but moved the
//! rail's hogging moment by 0.6 %, `exponential_design_output_matches_the_exact_state`.)
//!
//! Output samples inside a long step come from a dense output: the modes under the wheels are
//! propagated exactly to 8 sub-points of the step under the force polynomials and the contact
//! law is evaluated there; samples between sub-points are cubic interpolants. Railpad forces
//! are the node polynomials.
//!
//! # Limits
//! Linear railpads and linear ballast only (the pad system is linear): a nonlinear pad law,
//! tension-less ballast or voided sleepers need `tsit5` (`method = "auto"` chooses it).

// The step's loops run over modes, seats and wheels of several parallel arrays at once; an
// index reads as the equations do.
#![allow(clippy::needless_range_loop)]

use std::collections::HashMap;
use std::ops::ControlFlow;
use std::sync::{Arc, Mutex};

use nalgebra::{DMatrix, DVector};

use crate::contact::irregularity::compression;
use crate::contact::{wheel_angle_and_drop, WheelRailContact, ROUND_WHEEL_ANGLE};
use crate::integrate::collocation::{
    polynomial_input_response, DenseModal, ModalPropagator, Nodes, PolynomialResponse,
};
use crate::integrate::{
    Failure, IntegrationError, Method, OdeSystem, Outcome, SolverSettings, Stats, TimeSpan,
};
use crate::model::Model;
use crate::numeric::kernels;
use crate::run::Forces;
use crate::track::bending::{near_sleepers, DesignSample, NEAR_SLEEPERS};
use crate::track::symmetry::SeatSplit;
use crate::SimError;

/// Step sizes per octave on the ladder h = 2^(k/4) s.
const LADDER_PER_OCTAVE: f64 = 4.0;

/// The ladder index of the largest ladder step ≤ h.
fn ladder_index(h: f64) -> i32 {
    (h.log2() * LADDER_PER_OCTAVE + 1e-9).floor() as i32
}

/// The ladder step of index k (s).
fn ladder_step(k: i32) -> f64 {
    2f64.powf(k as f64 / LADDER_PER_OCTAVE)
}

/// Rail seats each side of a wheel in the contacts' model of the pads
/// ([`Exponential::pad_model`]).
const LOCAL_SEATS: usize = 4;

/// Sub-intervals of a step for the dense output under the wheels.
const DENSE_SUB_STEPS: usize = 8;

/// Most Gauss–Seidel passes (pads, then contacts) in one step; a step that needs more is
/// retried shorter.
const MAX_PASSES: usize = 12;

/// The design quantities are computed at every this many dense sub-points (θ = 0, ½, 1).
const DESIGN_STRIDE: usize = 4;

/// Most sleeper modes the design output handles on the stack.
const MAX_SLEEPER_MODES: usize = 64;

/// The seat-pair coordinates u of the seats `seats` (a run of consecutive seats): also a
/// run, u_lo..u_hi (a run across the middle folds onto the pairs nearest the middle).
fn pair_range(split: &SeatSplit, seats: std::ops::Range<usize>) -> std::ops::Range<usize> {
    let (mut lo, mut hi) = (usize::MAX, 0);
    for a in seats {
        let (u, _, _) = split.seat_weight(a);
        lo = lo.min(u);
        hi = hi.max(u + 1);
    }
    lo.min(hi)..hi
}

/// Reused buffers of [`Exponential::dense_output`].
#[derive(Clone, Debug, Default)]
struct DenseScratch {
    /// The rails' modal forces per node, `[i][r * nr + m]`.
    g: Vec<Vec<f64>>,
    /// The vehicle's inputs per node (the contact forces and 1).
    u: Vec<DVector<f64>>,
    /// The sub-point values' buffers (moved into `last.sub`).
    sub: Vec<Vec<[f64; 5]>>,
    phi: Vec<f64>,
    /// The rails' modal displacements at the sub-point, `[r * nr + m]` (shared by the
    /// wheels on a rail).
    qs: Vec<f64>,
    gs: Vec<f64>,
    r1: Vec<f64>,
}

/// Reused buffers of [`Exponential::design_output`].
#[derive(Clone, Debug, Default)]
struct DesignScratch {
    g: Vec<f64>,
    fs: Vec<f64>,
    first: Vec<usize>,
    residual: Vec<f64>,
    scratch: Vec<f64>,
}

/// Why the model cannot be integrated by this method (linear couplings only), or `None`.
pub fn unsupported_reason(model: &Model) -> Option<String> {
    if !model.track.pad.is_linear() {
        return Some(
            "track.railpad.law is not \"linear\": the exponential integrator solves the railpads \
             as a linear system"
                .into(),
        );
    }
    if model.track.rail_parities().is_none() {
        return Some(
            "a rail mode is neither even nor odd about the track's centre at the rail seats: \
             the exponential integrator splits the railpad system by that symmetry"
                .into(),
        );
    }
    if !model.ballast.nonlinear_sleepers().is_empty() {
        return Some(
            "the ballast is tension-less or has voided sleepers: the exponential integrator \
             needs linear ballast"
                .into(),
        );
    }
    None
}

/// Everything of one step size: the exact propagation weights of every mode and of the
/// vehicle, the railpad system factored, and the error-estimate weights.
struct StepTables {
    rail: ModalPropagator,
    sleeper: ModalPropagator,
    /// The vehicle's response; inputs: the wheels' contact forces, then the constant loads.
    vehicle: PolynomialResponse,
    /// Rail-seat influence of the pad forces, per node pair (j, i ≥ 1), index
    /// (j − 1) s + (i − 1): displacement and velocity (row-major n_s × n_s, seat of the
    /// response × seat of the force).
    g_q: Vec<Vec<f64>>,
    /// The inverses of the pad systems of the symmetric (+) and antisymmetric (−) parts
    /// `[part]`, each as its blocks in the seat-pair coordinates of the longitudinal split
    /// `[class]` (even, odd; [`SeatSplit::seats_to_pairs`]; row-major, s n_class square; the
    /// systems are I plus a small coupling, well conditioned).
    pad_inverse: [[Vec<f64>; 2]; 2],
    /// The same, column-major (contiguous columns for the contacts' pad model).
    pad_inverse_columns: [[Vec<f64>; 2]; 2],
    /// The rails' velocity weights W^p − c W^q per node pair `[j − 1][i]`.
    rail_wqd: Vec<Vec<Vec<f64>>>,
    /// Sleeper-seat influence per node pair (same rail, other rail): displacement, velocity.
    sl_q: Vec<[f64; 2]>,
    /// Error weights W_si − W̃_si of the rails and sleepers (on q, on p) per input node i,
    /// and of the vehicle.
    err_rail: Vec<[Vec<f64>; 2]>,
    err_sleeper: Vec<[Vec<f64>; 2]>,
    err_vehicle: Vec<DMatrix<f64>>,
    /// The vehicle's end-of-step response to the node polynomial (2 n_v × inputs).
    vehicle_node_polynomial: DMatrix<f64>,
    /// The rails' and the vehicle's propagation to the dense-output sub-points.
    dense_rail: DenseModal,
    /// The sleepers' (for the design quantities, [`Exponential::design_output`]).
    dense_sleeper: DenseModal,
    dense_vehicle: PolynomialResponse,
}

/// Everything [`Exponential::build_tables`] reads besides the step size: two runs whose
/// inputs are equal (to the bit) have the same tables. The speed, the irregularities and the
/// contact law do not enter, so the runs of an impact study on one track and vehicle share
/// them.
#[derive(Debug, PartialEq)]
struct TableInputs {
    collocation_nodes: usize,
    rail_c: Vec<f64>,
    rail_omega2: Vec<f64>,
    sleeper_c: Vec<f64>,
    sleeper_omega2: Vec<f64>,
    seat_phi: Vec<f64>,
    psi: Vec<f64>,
    veh_a: DMatrix<f64>,
    veh_b: DMatrix<f64>,
    ks: Option<Vec<f64>>,
    kp: f64,
    cp: f64,
}

/// The step tables of the last system integrated in this process, by ladder index: a run
/// builds the few dozen it uses (what that costs: `docs/performance.md`); the next run on the
/// same system takes them from here.
static SHARED_TABLES: Mutex<Option<SharedTables>> = Mutex::new(None);

/// One system's inputs and its step tables by ladder index.
type SharedTables = (Arc<TableInputs>, HashMap<i32, Arc<StepTables>>);

/// Drop the shared step tables ([`SHARED_TABLES`]).
pub(crate) fn forget_shared_tables() {
    *SHARED_TABLES.lock().unwrap_or_else(|e| e.into_inner()) = None;
}

/// The shared tables of ladder step `k` for `inputs`, if built.
fn shared_tables(inputs: &Arc<TableInputs>, k: i32) -> Option<Arc<StepTables>> {
    let shared = SHARED_TABLES.lock().unwrap_or_else(|e| e.into_inner());
    match shared.as_ref() {
        Some((key, tables)) if Arc::ptr_eq(key, inputs) || **key == **inputs => {
            tables.get(&k).cloned()
        }
        _ => None,
    }
}

/// Share `tables` (ladder step `k` of `inputs`); a new system replaces the old one's.
fn share_tables(inputs: &Arc<TableInputs>, k: i32, tables: &Arc<StepTables>) {
    let mut shared = SHARED_TABLES.lock().unwrap_or_else(|e| e.into_inner());
    let same =
        matches!(shared.as_ref(), Some((key, _)) if Arc::ptr_eq(key, inputs) || **key == **inputs);
    if !same {
        *shared = Some((inputs.clone(), HashMap::new()));
    }
    if let Some((_, map)) = shared.as_mut() {
        map.entry(k).or_insert_with(|| tables.clone());
    }
}

/// The contact of one wheel at one node.
#[derive(Clone, Debug, Default)]
struct ContactNode {
    /// Wheel centre x (m).
    x: f64,
    /// Contact point x_c (m).
    xc: f64,
    alpha: f64,
    eta: f64,
    /// Rail irregularity at x_c (m).
    rail_irregularity: f64,
    /// φ(x_c), every rail mode.
    phi: Vec<f64>,
    /// r₁(x_c) = K_s g(x_c) (static correction only).
    r1: Vec<f64>,
    /// g(x_c) (static correction only).
    g: Vec<f64>,
    /// The rail's residual compliance in series, c_eff (m/N).
    c_eff: f64,
    force: f64,
    /// The contact's own compression δ_c (m).
    compression: f64,
    /// The total compression (m), for locating contact changes.
    total: f64,
    rail_z: f64,
    wheel_z: f64,
    stiffness: f64,
    /// The static correction's gᵀR⁰ = r₁ᵀχ at the contact (m).
    explicit: f64,
}

/// Per-node values of the last accepted step, for output samples and the predictor.
#[derive(Clone, Debug, Default)]
struct NodeHistory {
    t0: f64,
    h: f64,
    /// Per wheel, per node: force, rail z, wheel z, compression, x_c.
    wheel: Vec<Vec<[f64; 5]>>,
    /// The same at the dense-output sub-points θ = k/K, k = 0..=K (empty: not computed).
    sub: Vec<Vec<[f64; 5]>>,
    /// Pad forces per node, `[r * n_s + s]`.
    pads: Vec<Vec<f64>>,
    /// The flat wheels' design quantities at the sub-points θ = k/K, k = 0..=K, `[k][slot]`
    /// (empty: the step has no output sample, or no wheel has a flat).
    design_sub: Vec<Vec<DesignSample>>,
    /// The modal forces at the last inner node c_{s−1} (rails `[r * nr + m]`, sleepers
    /// `[sleeper * ns + n]`, the wheels' contact forces), for the error estimate.
    rail_force: Vec<f64>,
    sleeper_force: Vec<f64>,
    wheel_force: Vec<f64>,
}

/// The integrator's state and scratch (allocated once).
pub struct Exponential {
    nodes: Nodes,
    trapezoid: Nodes,
    s: usize,
    nr: usize,
    ns: usize,
    n_s: usize,
    nw: usize,
    nv: usize,
    kp: f64,
    cp: f64,
    /// K_s = k_p A⁻¹ (row-major), with the static correction.
    ks: Option<Vec<f64>>,
    /// The rail seats split by the track's longitudinal symmetry, and K_s (k_p I without the
    /// static correction) in its even and odd seat-pair blocks: the pad systems of the step
    /// tables are built and inverted per block ([`crate::track::symmetry`]).
    split: SeatSplit,
    ks_blocks: [DMatrix<f64>; 2],
    /// ψ_n(y_r) `[r * ns + n]`.
    psi: Vec<f64>,
    /// Vehicle first-order matrices.
    veh_a: DMatrix<f64>,
    veh_b: DMatrix<f64>,
    wheel_map: DMatrix<f64>,
    /// The step tables built or shared so far, by ladder index.
    cache: HashMap<i32, Arc<StepTables>>,
    /// What the tables are built from: the key of the process-wide [`SHARED_TABLES`].
    inputs: Arc<TableInputs>,
    /// The modal forces of the rails, sleepers and wheels at every node (the error
    /// estimate's buffers, kept between steps).
    node_forces: [Vec<Vec<f64>>; 3],
    /// `atol` × [`OdeSystem::atol_weights`]: the absolute tolerance per state.
    atol_weights: Vec<f64>,
    rtol: f64,
    gs_tol: f64,
    /// Time and state at the start of the next step.
    t: f64,
    y: Vec<f64>,
    y_new: Vec<f64>,
    err: Vec<f64>,
    /// Pad forces per node i = 0..=s, `[i][r * n_s + s]`.
    pads: Vec<Vec<f64>>,
    /// ΦᵀR per node and rail `[i][r * nr + m]`.
    tr: Vec<Vec<f64>>,
    /// Σ φ(x_c) F of the contacts per node and rail as used in the bases, `[i][r * nr + m]`.
    cuse: Vec<Vec<f64>>,
    /// Rail bases per inner node j: q̂, p̂, q̂̇, `[j − 1][r * nr + m]`.
    qb: Vec<Vec<f64>>,
    pb: Vec<Vec<f64>>,
    qdb: Vec<Vec<f64>>,
    /// Rail-seat motion per inner node: `[j − 1][s] = (v₀, v̇₀, v₁, v̇₁)`.
    seat: Vec<Vec<[f64; 4]>>,
    /// Sleeper-seat motion per inner node (u₀, u̇₀, u₁, u̇₁).
    sleeper_seat: Vec<Vec<[f64; 4]>>,
    /// Sleeper bases per inner node: `[j − 1][sleeper * 2 ns + (q | p)]`.
    sb: Vec<Vec<f64>>,
    /// Vehicle bases per inner node (2 n_v).
    vb: Vec<DVector<f64>>,
    /// Pad compressions after the solve per inner node `[j − 1][r * n_s + s]`.
    chi: Vec<Vec<f64>>,
    /// Contacts `[w][i]`, i = 0..=s.
    contact: Vec<Vec<ContactNode>>,
    /// The last accepted step's node values.
    last: NodeHistory,
    /// Whether the last accepted step is a good predictor (no regime change in it).
    predict: bool,
    /// Gauss–Seidel passes of the last attempt.
    passes: usize,
    stats: Stats,
    /// The contacts' model of the pads ([`Exponential::pad_model`]) with the ladder index and
    /// the first wheel's x it was built for.
    pad_model: Option<PadModel>,
    /// The mean sleeper spacing (m).
    seat_spacing: f64,
    pad_scratch: PadScratch,
    contact_scratch: ContactScratch,
    pair_scratch: Vec<[f64; 2]>,
    /// The Gauss–Seidel contraction seen (the contacts' model error per pass).
    contraction: f64,
    /// The output interval (s): steps shorter than 1.5 of it need no dense output.
    pub output_interval: f64,
    /// The contact forces the last pad solve was made for, per (wheel, inner node).
    used_force: Vec<f64>,
    /// max |Π_i(θ − c_i)| over θ ∈ [0, 1].
    node_polynomial_max: f64,
    /// The contact forces' tolerance between the nodes, relative to max(F, P0).
    force_rtol: f64,
    /// P0 (N).
    p0: f64,
    design_scratch: DesignScratch,
    dense_scratch: DenseScratch,
    /// The time of the regime change the last rejected step located, while the steps
    /// approach it.
    event_at: Option<f64>,
}

/// The contacts' linearised model of the pads ([`Exponential::pad_model`]), with the
/// buffers it is built in (kept between attempts).
#[derive(Default)]
struct PadModel {
    /// E = C X (n_w s × n_w s).
    e: DMatrix<f64>,
    /// X: the pads' response to a unit contact force per (wheel, inner node), one row of
    /// 2 n_s s each (row-major), laid out `[((j − 1) * 2 + r) * n_s + seat]`.
    x: Vec<f64>,
    /// Per column (wheel, inner node): the first local seat and the local compressions per
    /// unit force `[(l * s + j) * width + a]`.
    first_seat: Vec<usize>,
    chi: Vec<f64>,
    wphi: Vec<f64>,
    wphid: Vec<f64>,
    dots1: Vec<[f64; 1]>,
    dots2: Vec<[f64; 2]>,
    chi_row: Vec<f64>,
    chid_row: Vec<f64>,
    /// B on the local seats, `[j * width + a]`, and the same with a class's sign.
    b_loc: Vec<f64>,
    bw: Vec<f64>,
    /// X's column of one part in the seat-pair coordinates (even, odd).
    pair_out: [Vec<f64>; 2],
    cls: [Vec<f64>; 2],
    rows: Vec<(usize, usize, f64)>,
    /// With the static correction: the dense row c_k of E = C X over X's layout, and X c_k.
    ck: Vec<f64>,
    edots: Vec<[f64; 1]>,
}

/// Scratch of the contact Newton ([`Exponential::solve_contacts`]), n = n_w s unknowns;
/// the n × n matrices row-major.
#[derive(Default)]
struct ContactScratch {
    used_x: Vec<f64>,
    /// The rails' modal displacements without inner-node contact forces `[j][r * nr + m]`.
    qnc: Vec<f64>,
    wphi: Vec<f64>,
    /// The rail's wheels (on one rail), the φ rows of them at one node (row-major) and
    /// their dot products ([`Exponential::rail_influences`]).
    rail_wheels: Vec<usize>,
    phi_rows: Vec<f64>,
    dots: Vec<[f64; 1]>,
    /// φ_kᵀ q̂: the rail displacement under each contact without its inner-node forces.
    vm: Vec<f64>,
    forces: Vec<f64>,
    a: Vec<f64>,
    rail_a: Vec<f64>,
    wheel_a: Vec<f64>,
    explicit_v: Vec<f64>,
    /// D: the compressions' influence per contact force (rail, vehicle and pad model).
    d: Vec<f64>,
    /// The vehicle's part of D.
    wheel_d: Vec<f64>,
    /// D F.
    df: Vec<f64>,
    g: Vec<f64>,
    jac: Vec<f64>,
}

impl ContactScratch {
    fn resize(&mut self, n: usize, s: usize, nr: usize) {
        for v in [
            &mut self.used_x,
            &mut self.forces,
            &mut self.a,
            &mut self.rail_a,
            &mut self.wheel_a,
            &mut self.explicit_v,
            &mut self.df,
            &mut self.g,
            &mut self.vm,
        ] {
            v.resize(n, 0.0);
        }
        for v in [&mut self.d, &mut self.wheel_d, &mut self.jac] {
            v.resize(n * n, 0.0);
        }
        self.qnc.resize(s * 2 * nr, 0.0);
        self.wphi.resize(nr, 0.0);
    }

    /// df = D F (each row summed in order).
    fn multiply_d(&mut self, n: usize) {
        for (k, df) in self.df.iter_mut().enumerate() {
            let row = &self.d[k * n..(k + 1) * n];
            *df = row
                .iter()
                .zip(&self.forces)
                .fold(0.0, |acc, (d, f)| acc + d * f);
        }
    }
}

/// Scratch of the pad solves.
#[derive(Default)]
struct PadScratch {
    b: Vec<f64>,
    chi: Vec<f64>,
    tmp: Vec<f64>,
    sym: [Vec<f64>; 2],
    solved: [Vec<f64>; 2],
    /// A part's right-hand side and solution in the seat-pair coordinates: even, odd.
    pairs: [Vec<f64>; 2],
    pairs_solved: [Vec<f64>; 2],
    rows: Vec<[f64; 1]>,
}

impl PadScratch {
    /// Sized for pad systems of `size` unknowns per part, `classes` (even, odd) of them in
    /// each longitudinal class.
    fn resize(&mut self, size: usize, classes: [usize; 2]) {
        let n_s = self.b.len() / 2;
        if self.sym[0].len() == size && n_s > 0 {
            return;
        }
        self.b.resize(2 * n_s, 0.0);
        self.chi.resize(n_s, 0.0);
        self.tmp.resize(n_s, 0.0);
        for v in self.sym.iter_mut().chain(self.solved.iter_mut()) {
            v.resize(size, 0.0);
        }
        for (l, &n) in classes.iter().enumerate() {
            self.pairs[l].resize(n, 0.0);
            self.pairs_solved[l].resize(n, 0.0);
        }
        self.rows.resize(size.max(n_s), [0.0]);
    }
}

/// The outcome of one step attempt.
enum Attempt {
    /// The error norm (≤ 1: acceptable).
    Done { error: f64 },
    /// A regime change inside the step at fraction θ of it.
    Event { theta: f64 },
    /// Newton or Gauss–Seidel did not converge: retry shorter.
    Failed,
}

impl Exponential {
    /// The integrator for `model` from the state `y0` at `t0`, with the tolerances of
    /// `settings`.
    pub fn new(
        model: &mut Model,
        settings: &SolverSettings,
        t0: f64,
        y0: &[f64],
    ) -> Result<Self, SimError> {
        if let Some(why) = unsupported_reason(model) {
            let alternatives = &[Method::Auto, Method::Tsit5];
            return Err(
                IntegrationError::unsupported(Method::Exponential, why, alternatives).into(),
            );
        }
        let ex = &settings.exponential;
        let nodes = Nodes::lobatto(ex.collocation_nodes);
        let s = nodes.degree();
        let (nr, ns, n_s) = (
            model.rail_mode_count,
            model.sleeper_mode_count,
            model.sleeper_count,
        );
        let nw = model.wheel_count();
        let nv = model.vehicle.dof_count();
        let (kp, cp) = model.track.pad.linear_coefficients();
        let ks = model.rail_residual.as_ref().map(|r| r.relieved_stiffness());
        let (veh_a, veh_b) = vehicle_first_order(model);
        let unsupported = |why: String| -> SimError {
            IntegrationError::unsupported(Method::Exponential, why, &[Method::Tsit5]).into()
        };
        let split = SeatSplit::new(&model.track)
            .ok_or_else(|| unsupported(unsupported_reason(model).unwrap_or_default()))?;
        let ks_whole = match &ks {
            Some(k) => DMatrix::from_row_slice(n_s, n_s, k),
            None => DMatrix::identity(n_s, n_s) * kp,
        };
        let (ks_blocks, cross) = split.pair_blocks(&ks_whole, 1);
        if cross > 1e-9 {
            return Err(unsupported(format!(
                "the railpads' stiffness is not symmetric under the track's reversal \
                 (coupling {cross:.1e} of its largest entry)"
            )));
        }
        let mut weights = vec![0.0; model.dim()];
        model.atol_weights(&mut weights);
        let atol_weights = weights.iter().map(|w| ex.atol * w).collect();
        let inputs = Arc::new(TableInputs {
            collocation_nodes: ex.collocation_nodes,
            veh_a: veh_a.clone(),
            veh_b: veh_b.clone(),
            ks: ks.clone(),
            rail_c: model.track.rail_c.clone(),
            rail_omega2: model.track.rail_omega2.clone(),
            sleeper_c: model.track.sleeper_c.clone(),
            sleeper_omega2: model.track.sleeper_omega2.clone(),
            seat_phi: model.track.seat_phi.clone(),
            psi: model.track.seat_psi.clone(),
            kp,
            cp,
        });
        let mut me = Exponential {
            trapezoid: Nodes::lobatto(2),
            s,
            nr,
            ns,
            n_s,
            nw,
            nv,
            kp,
            cp,
            ks,
            split,
            ks_blocks,
            psi: model.track.seat_psi.clone(),
            veh_a,
            veh_b,
            wheel_map: model.vehicle.wheel_map(),
            cache: HashMap::new(),
            inputs,
            atol_weights,
            node_forces: Default::default(),
            rtol: ex.rtol,
            gs_tol: settings.exponential.rtol,
            t: t0,
            y: y0.to_vec(),
            y_new: vec![0.0; y0.len()],
            err: vec![0.0; y0.len()],
            pads: vec![vec![0.0; 2 * n_s]; s + 1],
            tr: vec![vec![0.0; 2 * nr]; s + 1],
            cuse: vec![vec![0.0; 2 * nr]; s + 1],
            qb: vec![vec![0.0; 2 * nr]; s],
            pb: vec![vec![0.0; 2 * nr]; s],
            qdb: vec![vec![0.0; 2 * nr]; s],
            seat: vec![vec![[0.0; 4]; n_s]; s],
            sleeper_seat: vec![vec![[0.0; 4]; n_s]; s],
            sb: vec![vec![0.0; 2 * ns * n_s]; s],
            vb: vec![DVector::zeros(2 * nv); s],
            chi: vec![vec![0.0; 2 * n_s]; s],
            contact: vec![vec![ContactNode::default(); s + 1]; nw],
            last: NodeHistory::default(),
            predict: false,
            passes: 0,
            stats: Stats::default(),
            pad_model: None,
            pad_scratch: PadScratch {
                b: vec![0.0; 2 * n_s],
                ..Default::default()
            },
            contact_scratch: ContactScratch::default(),
            pair_scratch: Vec::new(),
            used_force: vec![0.0; nw * s],
            output_interval: 0.0,
            contraction: 1.0,
            seat_spacing: if n_s > 1 {
                (model.track.seat_x[n_s - 1] - model.track.seat_x[0]) / (n_s - 1) as f64
            } else {
                1.0
            },
            node_polynomial_max: 0.0,
            force_rtol: ex.force_rtol,
            p0: model.vehicle.static_wheel_load_n(),
            design_scratch: DesignScratch::default(),
            dense_scratch: DenseScratch::default(),
            event_at: None,
            nodes,
        };
        let np = me.nodes.node_polynomial();
        me.node_polynomial_max = (0..=1000)
            .map(|k| {
                let th = k as f64 / 1000.0;
                np.iter().rev().fold(0.0, |acc, &a| acc * th + a).abs()
            })
            .fold(0.0, f64::max);
        me.start_node(model)?;
        Ok(me)
    }

    /// The time of the state.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The state at [`Exponential::time`].
    pub fn state(&self) -> &[f64] {
        &self.y
    }

    /// Work counters so far.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// The forces at the current state (node 0 of the next step) from the model's own
    /// right-hand side: the first node's pad forces, contact forces and points.
    fn start_node(&mut self, model: &mut Model) -> Result<(), SimError> {
        let (t, y) = (self.t, self.y.clone());
        model.evaluate_forces(t, &y);
        let f = model.forces.clone();
        if let Some(i) = y
            .iter()
            .chain(&f.railpad_n)
            .chain(&f.contact_n)
            .position(|v| !v.is_finite())
        {
            return Err(SimError::invalid(
                "initial state",
                format!("value {i} of the state or its forces is NaN or infinite"),
            ));
        }
        self.pads[0].copy_from_slice(&f.railpad_n);
        for w in 0..self.nw {
            let x = model.wheel_x(w, t);
            let mut c = self.contact_at(model, w, x, f.contact_x_m[w]);
            c.force = f.contact_n[w];
            c.compression = f.compression_m[w];
            c.rail_z = f.rail_z_m[w];
            c.wheel_z = f.wheel_z_m[w];
            c.total = f.compression_m[w] + c.c_eff * c.force;
            let r = model.wheel_rail[w];
            let o = model.rail_offset(r);
            let vm: f64 = c
                .phi
                .iter()
                .zip(&y[o..o + self.nr])
                .map(|(p, q)| p * q)
                .sum();
            c.explicit = c.rail_z + c.c_eff * c.force - vm;
            self.contact[w][0] = c;
        }
        self.node_zero_loads(model);
        self.last = NodeHistory::default();
        self.predict = false;
        Ok(())
    }

    /// ΦᵀR₀ and the contacts' modal loads at node 0.
    fn node_zero_loads(&mut self, model: &Model) {
        let (nr, n_s) = (self.nr, self.n_s);
        let tr = &mut self.tr[0];
        tr.fill(0.0);
        let (p0, p1) = self.pads[0].split_at(n_s);
        let (f0, f1) = tr.split_at_mut(nr);
        kernels::accumulate_rows(&model.track.seat_phi, [p0, p1], [f0, f1]);
        self.node_zero_contact_loads(model);
    }

    /// The contacts' modal loads at node 0, Σ_w φ_w F_w per rail. After a step ΦᵀR₀ is the
    /// step's last node's, kept with its pads (the pad solve and its model update keep the
    /// two together).
    fn node_zero_contact_loads(&mut self, model: &Model) {
        let nr = self.nr;
        let cu = &mut self.cuse[0];
        cu.fill(0.0);
        for w in 0..self.nw {
            let r = model.wheel_rail[w];
            let c = &self.contact[w][0];
            for m in 0..nr {
                cu[r * nr + m] += c.phi[m] * c.force;
            }
        }
    }

    /// The geometry of wheel `w` centred at `x` with its contact at `xc`: α, η, the rail
    /// irregularity, φ(x_c) and the residual terms.
    fn contact_at(&self, model: &Model, w: usize, x: f64, xc: f64) -> ContactNode {
        let mut c = ContactNode::default();
        self.place_contact(model, w, x, xc, &mut c);
        c
    }

    /// [`Exponential::contact_at`] into `c`, reusing its buffers.
    fn place_contact(&self, model: &Model, w: usize, x: f64, xc: f64, c: &mut ContactNode) {
        let (alpha, eta) = wheel_angle_and_drop(&model.contact, &model.irregularities, w, x);
        let (phi, g, r1) = (
            std::mem::take(&mut c.phi),
            std::mem::take(&mut c.g),
            std::mem::take(&mut c.r1),
        );
        *c = ContactNode {
            x,
            alpha,
            eta,
            phi,
            g,
            r1,
            ..Default::default()
        };
        c.phi.resize(self.nr, 0.0);
        self.set_contact_point(model, w, xc, c);
    }

    /// Move `c`'s contact point to `xc` (clamped to the rail).
    fn set_contact_point(&self, model: &Model, w: usize, xc: f64, c: &mut ContactNode) {
        let xc = xc.clamp(0.0, model.rail_length);
        c.xc = xc;
        let r = model.wheel_rail[w];
        c.rail_irregularity = model.irregularities.rail(r, xc);
        model.rail_table.eval_all(xc, &mut c.phi);
        if let Some(res) = &model.rail_residual {
            c.g.resize(self.n_s, 0.0);
            c.r1.resize(self.n_s, 0.0);
            // No pad forces: only g, r₁ and c_eff are wanted here.
            let (_, c_eff) = res.contact_terms(xc, &[], &mut c.g, &mut c.r1);
            c.c_eff = c_eff;
        }
    }

    /// The tables of ladder step `k`: this run's, another run's on the same system
    /// ([`SHARED_TABLES`]), or built on first use (and shared).
    fn tables(&mut self, model: &Model, k: i32) -> Result<Arc<StepTables>, SimError> {
        if let Some(t) = self.cache.get(&k) {
            return Ok(t.clone());
        }
        if let Some(t) = shared_tables(&self.inputs, k) {
            self.cache.insert(k, t.clone());
            return Ok(t);
        }
        let t = Arc::new(self.build_tables(model, ladder_step(k))?);
        share_tables(&self.inputs, k, &t);
        self.cache.insert(k, t.clone());
        Ok(t)
    }

    fn build_tables(&self, model: &Model, h: f64) -> Result<StepTables, SimError> {
        let (s, nr, ns) = (self.s, self.nr, self.ns);
        let (rail, dense_rail) = ModalPropagator::with_dense(
            &model.track.rail_c,
            &model.track.rail_omega2,
            &self.nodes,
            h,
            DENSE_SUB_STEPS,
            false,
        );
        let (sleeper, dense_sleeper) = ModalPropagator::with_dense(
            &model.track.sleeper_c,
            &model.track.sleeper_omega2,
            &self.nodes,
            h,
            DENSE_SUB_STEPS,
            true,
        );
        let vehicle = PolynomialResponse::new(&self.veh_a, &self.veh_b, &self.nodes, h);
        // Pad influences: G^q_ji = T diag(W^q) Tᵀ, G^q̇_ji = T diag(W^p − c W^q) Tᵀ.
        let mut diagonals = Vec::with_capacity(2 * s * s);
        for j in 0..s {
            for i in 1..=s {
                let [wq, wp] = &rail.weights[j][i];
                let wqd: Vec<f64> = (0..nr)
                    .map(|m| wp[m] - model.track.rail_c[m] * wq[m])
                    .collect();
                diagonals.push(wq.clone());
                diagonals.push(wqd);
            }
        }
        // The products per class of the longitudinal split (even, odd), in the seat-pair
        // coordinates: [class][2 idx] on q, [class][2 idx + 1] on q̇, idx = (j − 1) s + i − 1.
        let split = &self.split;
        let products: [Vec<DMatrix<f64>>; 2] = [true, false].map(|even| {
            let (modes, n) = (split.modes(even), split.seats(even));
            let weights: Vec<Vec<f64>> = diagonals
                .iter()
                .map(|d| modes.iter().map(|&m| d[m]).collect())
                .collect();
            seat_products(split.rows(even), modes.len(), &weights)
                .into_iter()
                .map(|v| DMatrix::from_row_slice(n, n, &v))
                .collect()
        });
        let (mut g_q, mut sl_q, mut sl_qd) = (vec![], vec![], vec![]);
        for j in 0..s {
            for i in 1..=s {
                let idx = 2 * (j * s + i - 1);
                g_q.push(split.join_pair_blocks([&products[0][idx], &products[1][idx]], 1));
                let [sq, sp] = &sleeper.weights[j][i];
                let sqd: Vec<f64> = (0..ns)
                    .map(|n| sp[n] - model.track.sleeper_c[n] * sq[n])
                    .collect();
                let pair = |w: &[f64]| -> Result<[f64; 2], SimError> {
                    let (p0, p1) = self.psi.split_at(ns);
                    let same: f64 = (0..ns).map(|n| p0[n] * p0[n] * w[n]).sum();
                    let same1: f64 = (0..ns).map(|n| p1[n] * p1[n] * w[n]).sum();
                    let other: f64 = (0..ns).map(|n| p0[n] * p1[n] * w[n]).sum();
                    if (same - same1).abs() > 1e-9 * same.abs().max(1e-300) {
                        let why = "the sleepers are not symmetric about the track centre line";
                        let e = IntegrationError::unsupported(
                            Method::Exponential,
                            why,
                            &[Method::Tsit5],
                        );
                        return Err(e.into());
                    }
                    Ok([same, other])
                };
                sl_q.push(pair(sq)?);
                sl_qd.push(pair(&sqd)?);
            }
        }
        // The pad system of each lateral part (+, −) per longitudinal class: I + K_s (G^q + σ I)
        // + c_p (G^q̇ + σ̇ I) per node pair, inverted per class block and kept so (the whole
        // inverse is Sᵀ diag(even, odd) S: half the entries, applied in the pair coordinates).
        let mut pad_inverse: [[Vec<f64>; 2]; 2] = Default::default();
        let mut pad_inverse_columns: [[Vec<f64>; 2]; 2] = Default::default();
        for (c, sign) in [1.0, -1.0].into_iter().enumerate() {
            let inverses = [0, 1].map(|l| {
                let n = split.seats(l == 0);
                let mut p = DMatrix::identity(s * n, s * n);
                for j in 0..s {
                    for i in 0..s {
                        let idx = j * s + i;
                        let gq = &products[l][2 * idx]
                            + DMatrix::identity(n, n) * (sl_q[idx][0] + sign * sl_q[idx][1]);
                        let gqd = &products[l][2 * idx + 1]
                            + DMatrix::identity(n, n) * (sl_qd[idx][0] + sign * sl_qd[idx][1]);
                        let block = &self.ks_blocks[l] * gq + gqd * self.cp;
                        let mut view = p.view_mut((j * n, i * n), (n, n));
                        view += block;
                    }
                }
                sequential_inverse(faer::Mat::<f64>::from_fn(s * n, s * n, |r, c| p[(r, c)]))
            });
            for (l, inv) in inverses.iter().enumerate() {
                let n = inv.nrows();
                pad_inverse[c][l] = (0..n * n).map(|k| inv[(k / n, k % n)]).collect();
                pad_inverse_columns[c][l] = (0..n * n).map(|k| inv[(k % n, k / n)]).collect();
            }
        }
        // Error weights: the end state with the forces linear through nodes 0 and s.
        let lin_vehicle = PolynomialResponse::new(&self.veh_a, &self.veh_b, &self.trapezoid, h);
        let err_modal = |full: &ModalPropagator| -> Vec<[Vec<f64>; 2]> {
            (0..=s)
                .map(|i| {
                    std::array::from_fn(|k| {
                        let mut v = full.weights[s - 1][i][k].clone();
                        let li = if i == 0 {
                            Some(0)
                        } else if i == s {
                            Some(1)
                        } else {
                            None
                        };
                        if let Some(li) = li {
                            v.iter_mut()
                                .zip(&full.trapezoid[li][k])
                                .for_each(|(a, b)| *a -= b);
                        }
                        v
                    })
                })
                .collect()
        };
        let err_vehicle = (0..=s)
            .map(|i| {
                let mut e = vehicle.weights[s - 1][i].clone();
                if i == 0 {
                    e -= &lin_vehicle.weights[0][0];
                } else if i == s {
                    e -= &lin_vehicle.weights[0][1];
                }
                e
            })
            .collect();
        let vehicle_node_polynomial =
            polynomial_input_response(&self.veh_a, &self.veh_b, &self.nodes.node_polynomial(), h);
        let dense_vehicle = PolynomialResponse::at_sub_points(
            &self.veh_a,
            &self.veh_b,
            &self.nodes,
            h,
            DENSE_SUB_STEPS,
        );
        Ok(StepTables {
            dense_rail,
            dense_sleeper,
            dense_vehicle,
            vehicle_node_polynomial,
            err_rail: err_modal(&rail),
            err_sleeper: err_modal(&sleeper),
            err_vehicle,
            sleeper,
            vehicle,
            rail_wqd: (0..s)
                .map(|j| {
                    (0..=s)
                        .map(|i| {
                            let [wq, wp] = &rail.weights[j][i];
                            (0..nr)
                                .map(|m| wp[m] - model.track.rail_c[m] * wq[m])
                                .collect()
                        })
                        .collect()
                })
                .collect(),
            g_q,
            pad_inverse_columns,
            pad_inverse,
            rail,
            sl_q,
        })
    }

    /// One accepted step of at most `h_max` (and the step size the controller proposes
    /// next). `h_try` is the size to try first.
    fn step(
        &mut self,
        model: &mut Model,
        mut h_try: f64,
        settings: &SolverSettings,
        next_output: f64,
    ) -> Result<(f64, f64), Failure> {
        loop {
            let k = ladder_index(h_try.min(settings.exponential.max_step_s));
            let h = ladder_step(k);
            if h < settings.min_step_s.max(8.0 * f64::EPSILON * self.t.abs()) {
                return Err(Failure::StepTooSmall {
                    step_s: h,
                    min_step_s: settings.min_step_s,
                });
            }
            if self.stats.accepted_steps + self.stats.rejected_steps >= settings.max_steps {
                return Err(Failure::TooManySteps {
                    max_steps: settings.max_steps,
                    step_s: h,
                });
            }
            let attempt = self
                .attempt(model, k)
                .map_err(|_| Failure::NonFiniteRhs { step_s: h })?;
            match attempt {
                Attempt::Event { theta } if h > settings.switch_step_s => {
                    self.stats.rejected_steps += 1;
                    self.event_at = Some(self.t + theta * h);
                    h_try = (theta * h).max(settings.switch_step_s).min(0.5 * h);
                }
                Attempt::Failed => {
                    self.stats.rejected_steps += 1;
                    h_try = 0.25 * h;
                }
                Attempt::Done { error } if !(error <= 1.0) => {
                    self.stats.rejected_steps += 1;
                    let f = if error.is_finite() {
                        (0.9 * error.powf(-1.0 / 3.0)).clamp(0.2, 0.9)
                    } else {
                        0.25
                    };
                    h_try = h * f;
                }
                done => {
                    let error = match done {
                        Attempt::Done { error } => error,
                        _ => 0.0,
                    };
                    let event = matches!(done, Attempt::Event { .. });
                    let tb = self.cache[&k].clone();
                    let sampled = self.t + h >= next_output;
                    let dense = sampled && h > 1.5 * self.output_interval;
                    self.commit(model, h, event, &tb, dense, sampled);
                    // The error grows like h³ (the forces' interpolation) to h⁵ (Simpson
                    // cancellation in the slow modes): grow with the cautious exponent.
                    let grow = if error > 0.0 {
                        (0.8 * error.powf(-0.25)).clamp(0.2, 2.0)
                    } else {
                        2.0
                    };
                    let mut h_next = h * grow;
                    // Approaching a located regime change: end the next step at it.
                    if event {
                        self.event_at = None;
                    } else if let Some(te) = self.event_at {
                        let left = te - self.t;
                        if left > 0.0 && left < h_next {
                            h_next = left.max(settings.switch_step_s);
                        } else if left <= 0.0 {
                            self.event_at = None;
                        }
                    }
                    return Ok((h, h_next));
                }
            }
        }
    }

    /// Try one step of ladder size `k` from the current state; on success the end state is
    /// in `y_new` and the node values in `pads`, `contact`.
    fn attempt(&mut self, model: &Model, k: i32) -> Result<Attempt, SimError> {
        let tb = self.tables(model, k)?;
        Ok(self.attempt_with(model, &tb, ladder_step(k)))
    }

    fn attempt_with(&mut self, model: &Model, tb: &StepTables, h: f64) -> Attempt {
        let (s, nr, n_s) = (self.s, self.nr, self.n_s);
        // Kinematics and the predicted contact forces at the inner nodes.
        for w in 0..self.nw {
            for j in 1..=s {
                let tj = self.t + self.nodes.c()[j] * h;
                let x = model.wheel_x(w, tj);
                let f = self.predicted_force(w, tj);
                let xc = match &model.contact {
                    WheelRailContact::Table { .. }
                        if self.contact[w][0].alpha != ROUND_WHEEL_ANGLE =>
                    {
                        let (alpha, _) =
                            wheel_angle_and_drop(&model.contact, &model.irregularities, w, x);
                        x + model.contact.offset(alpha, f)
                    }
                    _ => x,
                };
                let mut c = std::mem::take(&mut self.contact[w][j]);
                self.place_contact(model, w, x, xc, &mut c);
                c.force = f;
                self.contact[w][j] = c;
            }
        }
        for j in 1..=s {
            let cu = &mut self.cuse[j];
            cu.fill(0.0);
            for w in 0..self.nw {
                let r = model.wheel_rail[w];
                let c = &self.contact[w][j];
                for m in 0..nr {
                    cu[r * nr + m] += c.phi[m] * c.force;
                }
            }
        }
        self.rail_bases(model, tb);
        self.sleeper_bases(model, tb);
        self.vehicle_bases(tb);
        self.passes = 0;
        let mut last_change = 0.0f64;
        let tol = self.gs_tol;
        loop {
            self.passes += 1;
            self.solve_pads(model, tb);
            if self.passes == 1 {
                let mut pm = self.pad_model.take().unwrap_or_default();
                self.pad_model(model, tb, &mut pm);
                self.pad_model = Some(pm);
            }
            let pm = self.pad_model.take();
            let change = self.solve_contacts(model, tb, pm.as_ref().map(|m| &m.e));
            self.pad_model = pm;
            let Some(change) = change else {
                return Attempt::Failed;
            };
            if self.passes > 1 && last_change > 0.0 {
                // The contraction of a pass (the error of the contacts' model of the pads),
                // remembered with a slow decay so that one lucky pass does not lower it.
                let theta = (change / last_change).min(1.0);
                self.contraction = theta.max(0.7 * self.contraction);
            }
            // Stop when the next pass would change the forces by less than the tolerance:
            // ‖Δ‖ ≤ tol, or θ ‖Δ‖ ≤ tol/10 with θ the contraction seen (the stopping rule of
            // Hairer & Wanner, Solving ODEs II, §IV.8). The pads then follow the last change
            // through the model.
            if change <= tol || self.contraction * change <= 0.1 * tol {
                self.model_pad_update(model);
                break;
            }
            last_change = change;
            if self.passes >= MAX_PASSES {
                return Attempt::Failed;
            }
            self.correct_bases(model, tb);
        }
        self.stats.rhs_evals += (self.passes * s) as u64;
        // Fold the contacts' last change into the bases (the pads' response to it is below
        // the Gauss–Seidel tolerance).
        self.fold_contact_change(model, tb);
        if let Some(theta) = self.event(model, h) {
            self.end_state(model, tb);
            return Attempt::Event { theta };
        }
        self.end_state(model, tb);
        let error = self.error_norm(model, tb, h);
        let _ = n_s;
        Attempt::Done { error }
    }

    /// The contact force of wheel `w` at time `t` predicted from the last step's polynomial
    /// (constant after a regime change or at the start).
    fn predicted_force(&self, w: usize, t: f64) -> f64 {
        if !self.predict || self.last.h == 0.0 {
            return self.contact[w][0].force;
        }
        let theta = (t - self.last.t0) / self.last.h;
        let mut values = [0.0; 8];
        let nodes = &self.last.wheel[w];
        values.iter_mut().zip(nodes).for_each(|(v, n)| *v = n[0]);
        self.nodes
            .interpolate(theta, &values[..nodes.len()])
            .max(0.0)
    }

    /// q̂, p̂, q̂̇ of both rails at the inner nodes (everything but the inner nodes' pad
    /// forces) and the rail-seat motion of the bases.
    fn rail_bases(&mut self, model: &Model, tb: &StepTables) {
        let (s, nr) = (self.s, self.nr);
        for j in 0..s {
            let tr = &tb.rail.transition[j];
            let [wq0, wp0] = &tb.rail.weights[j][0];
            for r in 0..2 {
                let o = model.rail_offset(r);
                let (q, p) = (&self.y[o..o + nr], &self.y[o + nr..o + 2 * nr]);
                let (t0, c0) = (
                    &self.tr[0][r * nr..(r + 1) * nr],
                    &self.cuse[0][r * nr..(r + 1) * nr],
                );
                let qb = &mut self.qb[j][r * nr..(r + 1) * nr];
                let pb = &mut self.pb[j][r * nr..(r + 1) * nr];
                let (tr0, tr1, tr2, tr3) = (&tr[0][..nr], &tr[1][..nr], &tr[2][..nr], &tr[3][..nr]);
                let (wq0, wp0, t0, c0) = (&wq0[..nr], &wp0[..nr], &t0[..nr], &c0[..nr]);
                for m in 0..nr {
                    let g0 = t0[m] - c0[m];
                    qb[m] = tr0[m] * q[m] + tr1[m] * p[m] + wq0[m] * g0;
                    pb[m] = tr2[m] * q[m] + tr3[m] * p[m] + wp0[m] * g0;
                }
                for i in 1..=s {
                    let [wq, wp] = &tb.rail.weights[j][i];
                    let c = &self.cuse[i][r * nr..(r + 1) * nr];
                    for (((q, p), c), (wq, wp)) in qb
                        .iter_mut()
                        .zip(pb.iter_mut())
                        .zip(c)
                        .zip(wq.iter().zip(wp))
                    {
                        *q -= wq * c;
                        *p -= wp * c;
                    }
                }
                let qdb = &mut self.qdb[j][r * nr..(r + 1) * nr];
                for (((qd, q), p), c) in qdb
                    .iter_mut()
                    .zip(qb.iter())
                    .zip(pb.iter())
                    .zip(&model.track.rail_c)
                {
                    *qd = p - c * q;
                }
            }
            let (q0, q1) = self.qb[j].split_at(nr);
            let (d0, d1) = self.qdb[j].split_at(nr);
            kernels::row_dots(
                &model.track.seat_phi,
                nr,
                [q0, d0, q1, d1],
                &mut self.seat[j],
            );
        }
    }

    /// The sleepers' bases at the inner nodes and their seat motion.
    fn sleeper_bases(&mut self, model: &Model, tb: &StepTables) {
        let (s, ns, n_s) = (self.s, self.ns, self.n_s);
        let (psi0, psi1) = self.psi.split_at(ns);
        let damping = &model.track.sleeper_c[..ns];
        let pads0 = &self.pads[0];
        for j in 0..s {
            let tr = &tb.sleeper.transition[j];
            let (t0, t1, t2, t3) = (&tr[0][..ns], &tr[1][..ns], &tr[2][..ns], &tr[3][..ns]);
            let [wq0, wp0] = &tb.sleeper.weights[j][0];
            let (wq0, wp0) = (&wq0[..ns], &wp0[..ns]);
            let bases = self.sb[j].chunks_exact_mut(2 * ns);
            for ((sl, sb), seat) in bases.enumerate().zip(self.sleeper_seat[j].iter_mut()) {
                let o = model.sleeper_offset(sl);
                let (q, p) = (&self.y[o..o + ns], &self.y[o + ns..o + 2 * ns]);
                let (sq, sp) = sb.split_at_mut(ns);
                let (r0, r1) = (pads0[sl], pads0[n_s + sl]);
                let (mut u0, mut ud0, mut u1, mut ud1) = (0.0, 0.0, 0.0, 0.0);
                for n in 0..ns {
                    let g0 = -(psi0[n] * r0 + psi1[n] * r1);
                    let qv = t0[n] * q[n] + t1[n] * p[n] + wq0[n] * g0;
                    let pv = t2[n] * q[n] + t3[n] * p[n] + wp0[n] * g0;
                    sq[n] = qv;
                    sp[n] = pv;
                    let qd = pv - damping[n] * qv;
                    u0 += psi0[n] * qv;
                    ud0 += psi0[n] * qd;
                    u1 += psi1[n] * qv;
                    ud1 += psi1[n] * qd;
                }
                *seat = [u0, ud0, u1, ud1];
            }
        }
    }

    /// The vehicle's bases: the start state, node 0's forces and the constant loads.
    fn vehicle_bases(&mut self, tb: &StepTables) {
        let (s, nw, nv) = (self.s, self.nw, self.nv);
        let vo = self.y.len() - 2 * nv;
        let v0 = DVector::from_column_slice(&self.y[vo..]);
        let mut u0 = DVector::zeros(nw + 1);
        for w in 0..nw {
            u0[w] = self.contact[w][0].force;
        }
        u0[nw] = 1.0;
        for j in 0..s {
            let mut b = &tb.vehicle.transition[j] * &v0 + &tb.vehicle.weights[j][0] * &u0;
            for i in 1..=s {
                b += tb.vehicle.weights[j][i].column(nw);
            }
            self.vb[j] = b;
        }
    }

    /// Solve the pad system for the current contact forces (`cuse`), then ΦᵀR and, with the
    /// static correction, the pad compressions.
    fn solve_pads(&mut self, model: &Model, tb: &StepTables) {
        let (s, nr, n_s) = (self.s, self.nr, self.n_s);
        let mut sc = std::mem::take(&mut self.pad_scratch);
        let split = &self.split;
        sc.resize(s * n_s, [s * split.seats(true), s * split.seats(false)]);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        for j in 0..s {
            for r in 0..2 {
                let b = &mut sc.b[r * n_s..(r + 1) * n_s];
                for sl in 0..n_s {
                    let (st, sl_) = (&self.seat[j][sl], &self.sleeper_seat[j][sl]);
                    sc.chi[sl] = sl_[2 * r] - st[2 * r];
                    b[sl] = self.cp * (sl_[2 * r + 1] - st[2 * r + 1]);
                }
                match &self.ks {
                    Some(ks) => {
                        apply(ks, &sc.chi, &mut sc.tmp, &mut sc.rows[..n_s]);
                        b.iter_mut().zip(&sc.tmp).for_each(|(bv, k)| *bv += k);
                    }
                    None => b
                        .iter_mut()
                        .zip(&sc.chi)
                        .for_each(|(bv, c)| *bv += self.kp * c),
                }
            }
            if self.ks.is_some() {
                for w in 0..self.nw {
                    let r = model.wheel_rail[w];
                    let c = &self.contact[w][j + 1];
                    let b = &mut sc.b[r * n_s..(r + 1) * n_s];
                    b.iter_mut()
                        .zip(&c.r1)
                        .for_each(|(bv, r1)| *bv += r1 * c.force);
                }
            }
            for sl in 0..n_s {
                let (b0, b1) = (sc.b[sl], sc.b[n_s + sl]);
                sc.sym[0][j * n_s + sl] = h * (b0 + b1);
                sc.sym[1][j * n_s + sl] = h * (b0 - b1);
            }
        }
        for c in 0..2 {
            let [even, odd] = &mut sc.pairs;
            split.seats_to_pairs(&sc.sym[c], s, even, odd);
            for l in 0..2 {
                let (v, out) = (&sc.pairs[l], &mut sc.pairs_solved[l]);
                apply(&tb.pad_inverse[c][l], v, out, &mut sc.rows[..v.len()]);
            }
            let [even, odd] = &sc.pairs_solved;
            split.seats_from_pairs(even, odd, s, &mut sc.solved[c]);
        }
        for j in 0..s {
            let pads = &mut self.pads[j + 1];
            for sl in 0..n_s {
                let (p, m) = (sc.solved[0][j * n_s + sl], sc.solved[1][j * n_s + sl]);
                pads[sl] = h * (p + m);
                pads[n_s + sl] = h * (p - m);
            }
            let tr = &mut self.tr[j + 1];
            tr.fill(0.0);
            let (p0, p1) = pads.split_at(n_s);
            let (f0, f1) = tr.split_at_mut(nr);
            kernels::accumulate_rows(&model.track.seat_phi, [p0, p1], [f0, f1]);
        }
        self.pad_scratch = sc;
        if self.ks.is_some() {
            self.pad_compressions(tb);
        }
    }

    /// χ_j = χ̂_j − Σ_i (G_ji + S_ji) R_i, for the static correction's gᵀR⁰ = r₁ᵀχ.
    fn pad_compressions(&mut self, tb: &StepTables) {
        let (s, n_s) = (self.s, self.n_s);
        let mut gr = std::mem::take(&mut self.pair_scratch);
        gr.resize(n_s, [0.0; 2]);
        for j in 0..s {
            for r in 0..2 {
                for sl in 0..n_s {
                    self.chi[j][r * n_s + sl] =
                        self.sleeper_seat[j][sl][2 * r] - self.seat[j][sl][2 * r];
                }
            }
            for i in 1..=s {
                let idx = j * s + (i - 1);
                let [same, other] = tb.sl_q[idx];
                let (r0, r1) = self.pads[i].split_at(n_s);
                kernels::row_dots(&tb.g_q[idx], n_s, [r0, r1], &mut gr);
                let chi = &mut self.chi[j];
                for a in 0..n_s {
                    chi[a] -= gr[a][0] + same * r0[a] + other * r1[a];
                    chi[n_s + a] -= gr[a][1] + same * r1[a] + other * r0[a];
                }
            }
        }
        self.pair_scratch = gr;
    }

    /// Newton on every wheel's inner-node forces with the pads fixed; with a table, the
    /// contact points follow the offsets. Returns the largest change of a contact force
    /// against the forces the pads were solved for (relative to P0, with the contact points'
    /// shift), or None if Newton fails.
    fn solve_contacts(
        &mut self,
        model: &Model,
        tb: &StepTables,
        pad_model: Option<&DMatrix<f64>>,
    ) -> Option<f64> {
        let (s, nr, nw) = (self.s, self.nr, self.nw);
        let n = nw * s;
        let p0 = model.vehicle.static_wheel_load_n();
        let mut sc = std::mem::take(&mut self.contact_scratch);
        sc.resize(n, s, nr);
        for k in 0..n {
            let c = &self.contact[k / s][k % s + 1];
            self.used_force[k] = c.force;
            sc.used_x[k] = c.xc;
        }
        sc.forces.copy_from_slice(&self.used_force);
        // The rails' modal displacement at the inner nodes without any inner-node contact force.
        for (j, q) in sc.qnc.chunks_exact_mut(2 * nr).enumerate() {
            q.copy_from_slice(&self.qb[j]);
            for i in 1..=s {
                let wq = &tb.rail.weights[j][i][0];
                let inputs = self.tr[i]
                    .chunks_exact(nr)
                    .zip(self.cuse[i].chunks_exact(nr));
                for (q, (tr, cu)) in q.chunks_exact_mut(nr).zip(inputs) {
                    for (((q, w), t), c) in q.iter_mut().zip(wq).zip(tr).zip(cu) {
                        *q += w * (t + c);
                    }
                }
            }
        }
        let result = self.contact_newton(model, tb, pad_model, &mut sc, p0);
        let change = result.map(|()| {
            (0..n)
                .map(|k| {
                    let c = &self.contact[k / s][k % s + 1];
                    ((c.force - self.used_force[k]).abs()
                        + c.force * (c.xc - sc.used_x[k]).abs() / 1e-3)
                        / p0
                })
                .fold(0.0, f64::max)
        });
        self.contact_scratch = sc;
        change
    }

    /// The rail's part of the contact Newton at the current contact points, into `sc`: the
    /// rail displacement under each contact without the inner nodes' contact forces
    /// (`vm[k] = φ_kᵀ q̂_j`) and the influences between contacts on the same rail,
    /// `d[k n + l] = φ_kᵀ diag(W^q_ji) φ_l` (zero across the rails). One [`kernels::row_dots`]
    /// per (rail, node j) and per column: the rows are the φ of the rail's wheels at node j.
    fn rail_influences(&self, model: &Model, tb: &StepTables, sc: &mut ContactScratch) {
        let (s, nr, nw) = (self.s, self.nr, self.nw);
        let n = nw * s;
        sc.d.iter_mut().for_each(|d| *d = 0.0);
        for r in 0..2 {
            sc.rail_wheels.clear();
            sc.rail_wheels
                .extend((0..nw).filter(|&w| model.wheel_rail[w] == r));
            let m = sc.rail_wheels.len();
            if m == 0 {
                continue;
            }
            sc.phi_rows.resize(m * nr, 0.0);
            sc.dots.resize(m, [0.0]);
            for j in 0..s {
                for (row, &w) in sc.phi_rows.chunks_exact_mut(nr).zip(&sc.rail_wheels) {
                    row.copy_from_slice(&self.contact[w][j + 1].phi);
                }
                let q = &sc.qnc[j * 2 * nr + r * nr..][..nr];
                kernels::row_dots(&sc.phi_rows, nr, [q], &mut sc.dots);
                for (&w, d) in sc.rail_wheels.iter().zip(&sc.dots) {
                    sc.vm[w * s + j] = d[0];
                }
                for i in 0..s {
                    let wq = &tb.rail.weights[j][i + 1][0];
                    for &w2 in &sc.rail_wheels {
                        let phi2 = &self.contact[w2][i + 1].phi;
                        for ((v, w), p) in sc.wphi.iter_mut().zip(wq).zip(phi2) {
                            *v = w * p;
                        }
                        kernels::row_dots(&sc.phi_rows, nr, [&sc.wphi], &mut sc.dots);
                        let l = w2 * s + i;
                        for (&w, d) in sc.rail_wheels.iter().zip(&sc.dots) {
                            sc.d[(w * s + j) * n + l] = d[0];
                        }
                    }
                }
            }
        }
    }

    /// The Newton iterations of [`Exponential::solve_contacts`], and with a table the
    /// contact points' moves (at most 8 rounds), on the scratch `sc` it prepared.
    fn contact_newton(
        &mut self,
        model: &Model,
        tb: &StepTables,
        pad_model: Option<&DMatrix<f64>>,
        sc: &mut ContactScratch,
        p0: f64,
    ) -> Option<()> {
        let (s, nw, nv) = (self.s, self.nw, self.nv);
        let n = nw * s;
        for _offset_pass in 0..8 {
            self.rail_influences(model, tb, sc);
            // Affine parts and influences at the current contact points.
            for k in 0..n {
                let (w, j) = (k / s, k % s);
                let r = model.wheel_rail[w];
                let c = &self.contact[w][j + 1];
                let vm = sc.vm[k];
                let explicit = if self.ks.is_some() {
                    let chi = &self.chi[j][r * self.n_s..(r + 1) * self.n_s];
                    c.r1.iter().zip(chi).map(|(a, b)| a * b).sum()
                } else {
                    0.0
                };
                let wz: f64 = (0..nv)
                    .map(|dof| self.wheel_map[(w, dof)] * self.vb[j][dof])
                    .sum();
                sc.rail_a[k] = vm + explicit;
                sc.explicit_v[k] = explicit;
                sc.wheel_a[k] = wz;
                sc.a[k] = compression(vm + explicit, c.rail_irregularity, wz, c.eta);
                for l in 0..n {
                    let (w2, i) = (l / s, l % s);
                    let wv = &tb.vehicle.weights[j][i + 1];
                    let vehicle: f64 = (0..nv)
                        .map(|dof| self.wheel_map[(w, dof)] * wv[(dof, w2)])
                        .sum();
                    sc.wheel_d[k * n + l] = vehicle;
                    sc.d[k * n + l] += vehicle;
                }
            }
            // The pads' linearised response to the contact forces' change from those they
            // were solved for: δ = a − D F + E (F − F_used).
            if let Some(e) = pad_model {
                for k in 0..n {
                    let eu = (0..n).fold(0.0, |acc, l| acc + e[(k, l)] * self.used_force[l]);
                    sc.a[k] -= eu;
                    sc.rail_a[k] -= eu;
                    for l in 0..n {
                        sc.d[k * n + l] -= e[(k, l)];
                    }
                }
            }
            // Newton on G(F) = F − F_ser(α, a − D F).
            let mut converged = false;
            for _ in 0..40 {
                sc.multiply_d(n);
                let mut g_max = 0.0f64;
                for k in 0..n {
                    let (w, j) = (k / s, k % s);
                    let c = &self.contact[w][j + 1];
                    let total = sc.a[k] - sc.df[k];
                    let (_, f) = model.contact.force_in_series(c.alpha, total, c.c_eff);
                    sc.g[k] = sc.forces[k] - f.force_n;
                    g_max = g_max.max(sc.g[k].abs());
                    for l in 0..n {
                        let identity = if k == l { 1.0 } else { 0.0 };
                        sc.jac[k * n + l] = identity + f.stiffness_n_per_m * sc.d[k * n + l];
                    }
                }
                if g_max <= 1e-11 * p0 {
                    converged = true;
                    break;
                }
                if !solve_small(n, &mut sc.jac, &mut sc.g) {
                    return None;
                }
                for k in 0..n {
                    sc.forces[k] = (sc.forces[k] - sc.g[k]).max(0.0);
                }
                if !sc.forces.iter().all(|f| f.is_finite()) {
                    return None;
                }
            }
            if !converged {
                return None;
            }
            // Store the node values; with a table, move the contact points.
            sc.multiply_d(n);
            let mut moved = 0.0f64;
            for k in 0..n {
                let (w, j) = (k / s, k % s);
                let total = sc.a[k] - sc.df[k];
                let c = &self.contact[w][j + 1];
                let (delta_c, f) = model.contact.force_in_series(c.alpha, total, c.c_eff);
                let wheel_dyn: f64 = (0..n).map(|l| sc.wheel_d[k * n + l] * sc.forces[l]).sum();
                let rail_dyn = sc.df[k] - wheel_dyn;
                let c = &mut self.contact[w][j + 1];
                c.force = sc.forces[k];
                c.compression = delta_c;
                c.total = total;
                c.stiffness = f.stiffness_n_per_m;
                c.rail_z = sc.rail_a[k] - rail_dyn - c.c_eff * sc.forces[k];
                c.wheel_z = sc.wheel_a[k] + wheel_dyn;
                c.explicit = sc.explicit_v[k];
                if let Some(e) = model.contact.contact_point_shift(c.alpha, sc.forces[k]) {
                    let xc = (c.x + e).clamp(0.0, model.rail_length);
                    moved = moved.max((xc - c.xc).abs());
                }
            }
            if moved <= 1e-9 {
                break;
            }
            for k in 0..n {
                let (w, j) = (k / s, k % s);
                let (alpha, x, f) = {
                    let c = &self.contact[w][j + 1];
                    (c.alpha, c.x, c.force)
                };
                if f > 0.0 && alpha != ROUND_WHEEL_ANGLE {
                    let xc = x + model.contact.offset(alpha, f);
                    let mut c = std::mem::take(&mut self.contact[w][j + 1]);
                    self.set_contact_point(model, w, xc, &mut c);
                    self.contact[w][j + 1] = c;
                }
            }
        }
        Some(())
    }

    /// The contacts' linearised view of the pads, E = C P⁻¹ B (n_w s × n_w s): how the
    /// compression at each wheel and inner node rises through the pads' response when a
    /// contact force rises (module docs). Built from the rail seats within [`LOCAL_SEATS`]
    /// of each wheel (the rail's response within one step spreads over a few bays), with the
    /// exact pad system; it only guides the contact Newton, the pad solves stay exact.
    fn pad_model(&self, model: &Model, tb: &StepTables, pm: &mut PadModel) {
        let (s, nr, n_s, nw) = (self.s, self.nr, self.n_s, self.nw);
        let n = nw * s;
        let size = s * n_s;
        let width = 2 * LOCAL_SEATS + 1;
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let local = |xc: f64| -> std::ops::Range<usize> {
            let a0 = ((xc - model.track.seat_x[0]) / self.seat_spacing)
                .round()
                .clamp(0.0, (n_s - 1) as f64) as usize;
            a0.saturating_sub(LOCAL_SEATS)..(a0 + LOCAL_SEATS + 1).min(n_s)
        };
        pm.wphi.resize(nr, 0.0);
        pm.wphid.resize(nr, 0.0);
        pm.chi.clear();
        pm.chi.resize(n * s * width, 0.0);
        pm.first_seat.clear();
        pm.chi_row.resize(n_s, 0.0);
        pm.chid_row.resize(n_s, 0.0);
        let xlen = 2 * n_s * s;
        pm.x.resize(n * xlen, 0.0);
        for c in pm.cls.iter_mut() {
            c.resize(size, 0.0);
        }
        // Per column (w', i): the local compression changes per unit force at every inner
        // node j (displacement, velocity), the local pad right-hand side B and X = P⁻¹ B.
        for l in 0..n {
            let (w2, i) = (l / s, l % s + 1);
            let r2 = model.wheel_rail[w2];
            let c2 = &self.contact[w2][i];
            let seats = local(c2.xc);
            pm.first_seat.push(seats.start);
            // B on (node j, seat a) of rail r2, local seats only.
            pm.b_loc.clear();
            for j in 0..s {
                let wq = &tb.rail.weights[j][i][0];
                let wqd = &tb.rail_wqd[j][i];
                for (((v, vd), (w, wd)), p) in pm
                    .wphi
                    .iter_mut()
                    .zip(pm.wphid.iter_mut())
                    .zip(wq.iter().zip(wqd))
                    .zip(&c2.phi)
                {
                    *v = w * p;
                    *vd = wd * p;
                }
                pm.dots2.clear();
                pm.dots2.resize(seats.len(), [0.0; 2]);
                kernels::row_dots(
                    &model.track.seat_phi[seats.start * nr..seats.end * nr],
                    nr,
                    [&pm.wphi, &pm.wphid],
                    &mut pm.dots2,
                );
                let (chi, chid) = (&mut pm.chi_row, &mut pm.chid_row);
                for (a, d) in seats.clone().zip(&pm.dots2) {
                    chi[a] = d[0];
                    chid[a] = d[1];
                }
                for a in seats.clone() {
                    let mut bv = self.cp * chid[a];
                    match &self.ks {
                        Some(ks) => {
                            let row = &ks[a * n_s..(a + 1) * n_s];
                            bv += seats.clone().map(|c| row[c] * chi[c]).sum::<f64>();
                            if j + 1 == i {
                                bv += c2.r1[a];
                            }
                        }
                        None => bv += self.kp * chi[a],
                    }
                    pm.b_loc.push(bv);
                }
                let keep = &mut pm.chi[(l * s + j) * width..][..seats.len()];
                keep.copy_from_slice(&chi[seats.clone()]);
            }
            // X = P⁻¹ B per part: B on rail r2 is (B/√2)(1, ±1) in the (+, −) parts. P⁻¹ is
            // Sᵀ diag(P_even⁻¹, P_odd⁻¹) S in the seat-pair coordinates, where the local seats
            // of node j are the consecutive pairs `pair_range`: B's pair coordinates weight
            // those columns of each class's block.
            let width_l = seats.len();
            let pairs = pair_range(&self.split, seats.clone());
            let classes = [self.split.seats(true), self.split.seats(false)];
            for (c, out) in pm.cls.iter_mut().enumerate() {
                let sign = if c == 1 && r2 == 1 { -h } else { h };
                for (l, &n) in classes.iter().enumerate() {
                    let (size_l, inv) = (s * n, &tb.pad_inverse_columns[c][l]);
                    let acc = &mut pm.pair_out[l];
                    acc.clear();
                    acc.resize(size_l, 0.0);
                    let (lo, hi) = (pairs.start, pairs.end.min(n));
                    if lo >= hi {
                        continue;
                    }
                    for j in 0..s {
                        pm.bw.clear();
                        pm.bw.resize(hi - lo, 0.0);
                        for (a, bv) in seats.clone().zip(&pm.b_loc[j * width_l..(j + 1) * width_l])
                        {
                            let (u, even, odd) = self.split.seat_weight(a);
                            let weight = if l == 0 { even } else { odd };
                            if u < hi {
                                pm.bw[u - lo] += weight * sign * bv;
                            }
                        }
                        let first = j * n + lo;
                        let block = &inv[first * size_l..(first + hi - lo) * size_l];
                        kernels::accumulate_rows(block, [&pm.bw], [&mut acc[..]]);
                    }
                }
                let [even, odd] = &pm.pair_out;
                self.split.seats_from_pairs(even, odd, s, out);
            }
            let x = &mut pm.x[l * xlen..(l + 1) * xlen];
            let [plus, minus] = &pm.cls;
            for j in 0..s {
                for a in 0..n_s {
                    let (p, m) = (plus[j * n_s + a], minus[j * n_s + a]);
                    x[(j * 2) * n_s + a] = h * (p + m);
                    x[(j * 2 + 1) * n_s + a] = h * (p - m);
                }
            }
        }
        // E = C X + the direct seat path, C the compressions' sensitivity to the pad forces
        // (local seats).
        if pm.e.shape() != (n, n) {
            pm.e = DMatrix::zeros(n, n);
        }
        for k in 0..n {
            let (w, j) = (k / s, k % s);
            let r = model.wheel_rail[w];
            let c = &self.contact[w][j + 1];
            let seats = local(c.xc);
            // Rail modal path: Σ_i Σ_a T_a(W^q_ji ⊙ φ) R_{r,i,a}.
            pm.rows.clear();
            for i in 0..s {
                let wq = &tb.rail.weights[j][i + 1][0];
                for ((v, w), p) in pm.wphi.iter_mut().zip(wq).zip(&c.phi) {
                    *v = w * p;
                }
                pm.dots1.clear();
                pm.dots1.resize(seats.len(), [0.0; 1]);
                kernels::row_dots(
                    &model.track.seat_phi[seats.start * nr..seats.end * nr],
                    nr,
                    [&pm.wphi],
                    &mut pm.dots1,
                );
                for (a, d) in seats.clone().zip(&pm.dots1) {
                    pm.rows.push((i, a, d[0]));
                }
            }
            // With the static correction, the rows above and −Σ_i r₁ᵀ(G_ji + S_ji) R_i (r₁ on
            // the local seats) as one dense row c_k over X's layout, E_k· = X c_k by
            // row_dots; without it the rows alone, sparse.
            if self.ks.is_some() {
                let ck = &mut pm.ck;
                ck.clear();
                ck.resize(xlen, 0.0);
                for &(i, a, coef) in &pm.rows {
                    ck[(i * 2 + r) * n_s + a] += coef;
                }
                for i in 0..s {
                    let idx = j * s + i;
                    let g = &tb.g_q[idx];
                    let [same, other] = tb.sl_q[idx];
                    let (lo, hi) = ck.split_at_mut((i * 2 + 1) * n_s);
                    let (first, second) = (&mut lo[i * 2 * n_s..], &mut hi[..n_s]);
                    let (same_rail, other_rail) = if r == 0 {
                        (first, second)
                    } else {
                        (second, first)
                    };
                    for a in seats.clone() {
                        let ra = c.r1[a];
                        let grow = &g[a * n_s..(a + 1) * n_s];
                        same_rail
                            .iter_mut()
                            .zip(grow)
                            .for_each(|(v, gv)| *v -= ra * gv);
                        same_rail[a] -= same * ra;
                        other_rail[a] -= other * ra;
                    }
                }
                pm.edots.resize(n, [0.0]);
                kernels::row_dots(&pm.x, xlen, [&pm.ck], &mut pm.edots);
            }
            for l in 0..n {
                let mut v = if self.ks.is_some() {
                    pm.edots[l][0]
                } else {
                    let x = &pm.x[l * xlen..(l + 1) * xlen];
                    pm.rows
                        .iter()
                        .map(|&(i, a, coef)| coef * x[(i * 2 + r) * n_s + a])
                        .sum()
                };
                // The force moves the rail seats near the wheel, and with them r₁ᵀχ directly.
                if self.ks.is_some() && model.wheel_rail[l / s] == r {
                    let first = pm.first_seat[l];
                    let chi = &pm.chi[(l * s + j) * width..][..width];
                    v += seats
                        .clone()
                        .map(|a| {
                            let chi_a = match a.checked_sub(first) {
                                Some(o) if o < width => chi[o],
                                _ => 0.0,
                            };
                            c.r1[a] * chi_a
                        })
                        .sum::<f64>();
                }
                pm.e[(k, l)] = v;
            }
        }
    }

    /// On leaving the Gauss–Seidel passes: the pads' response to the contacts' last change
    /// (the forces the pads were solved for → the final ones), by the model the contact
    /// Newton assumed, R += X ΔF, and ΦᵀR with it.
    fn model_pad_update(&mut self, model: &Model) {
        let (s, nr, n_s) = (self.s, self.nr, self.n_s);
        let Some(pm) = &self.pad_model else {
            return;
        };
        let mut dr = vec![0.0; 2 * n_s * s];
        let mut any = false;
        for (l, x) in pm.x.chunks_exact(2 * n_s * s).enumerate() {
            let (w, i) = (l / s, l % s + 1);
            let c = &self.contact[w][i];
            let r = model.wheel_rail[w];
            // The force the pads were solved for: cuse's share of this wheel, φ·c / |φ|².
            let used = self.used_force[l];
            let df = c.force - used;
            if df != 0.0 {
                any = true;
                dr.iter_mut().zip(x).for_each(|(d, xv)| *d += xv * df);
            }
            let _ = r;
        }
        if !any {
            return;
        }
        for j in 0..s {
            let (d0, d1) = (
                &dr[(j * 2) * n_s..(j * 2 + 1) * n_s],
                &dr[(j * 2 + 1) * n_s..(j * 2 + 2) * n_s],
            );
            let pads = &mut self.pads[j + 1];
            pads[..n_s].iter_mut().zip(d0).for_each(|(p, d)| *p += d);
            pads[n_s..].iter_mut().zip(d1).for_each(|(p, d)| *p += d);
            let (f0, f1) = self.tr[j + 1].split_at_mut(nr);
            kernels::accumulate_rows(&model.track.seat_phi, [d0, d1], [f0, f1]);
        }
    }

    /// Δc_i = Σ φ(x_c) F − cuse_i per rail and inner node i.
    fn contact_change(&self, model: &Model) -> Vec<Vec<f64>> {
        let (s, nr) = (self.s, self.nr);
        let mut dc = vec![vec![0.0; 2 * nr]; s];
        for (i, d) in dc.iter_mut().enumerate() {
            d.copy_from_slice(&self.cuse[i + 1]);
            d.iter_mut().for_each(|v| *v = -*v);
            for w in 0..self.nw {
                let r = model.wheel_rail[w];
                let c = &self.contact[w][i + 1];
                d[r * nr..(r + 1) * nr]
                    .iter_mut()
                    .zip(&c.phi)
                    .for_each(|(d, p)| *d += p * c.force);
            }
        }
        dc
    }

    /// After a contact solve: move the rail bases (and their seat motion) to the new contact
    /// loads, for the next pad solve.
    fn correct_bases(&mut self, model: &Model, tb: &StepTables) {
        let (s, nr) = (self.s, self.nr);
        let dc = self.contact_change(model);
        let mut dq = vec![0.0; 2 * nr];
        let mut dqd = vec![0.0; 2 * nr];
        let mut out = vec![[0.0; 4]; self.n_s];
        for j in 0..s {
            dq.fill(0.0);
            dqd.fill(0.0);
            for (i, d) in dc.iter().enumerate() {
                let [wq, wp] = &tb.rail.weights[j][i + 1];
                for r in 0..2 {
                    for m in 0..nr {
                        let v = d[r * nr + m];
                        dq[r * nr + m] -= wq[m] * v;
                        dqd[r * nr + m] -= (wp[m] - model.track.rail_c[m] * wq[m]) * v;
                        self.pb[j][r * nr + m] -= wp[m] * v;
                    }
                }
            }
            for k in 0..2 * nr {
                self.qb[j][k] += dq[k];
                self.qdb[j][k] += dqd[k];
            }
            let (q0, q1) = dq.split_at(nr);
            let (d0, d1) = dqd.split_at(nr);
            kernels::row_dots(&model.track.seat_phi, nr, [q0, d0, q1, d1], &mut out);
            for (st, o) in self.seat[j].iter_mut().zip(&out) {
                for k in 0..4 {
                    st[k] += o[k];
                }
            }
        }
        for (i, d) in dc.iter().enumerate() {
            for (c, v) in self.cuse[i + 1].iter_mut().zip(d) {
                *c += v;
            }
        }
    }

    /// Fold the last contact change into the rail bases q̂, p̂ (not the seat motion).
    fn fold_contact_change(&mut self, model: &Model, tb: &StepTables) {
        let (s, nr) = (self.s, self.nr);
        let dc = self.contact_change(model);
        for j in 0..s {
            for (i, d) in dc.iter().enumerate() {
                let [wq, wp] = &tb.rail.weights[j][i + 1];
                let rails = self.qb[j]
                    .chunks_exact_mut(nr)
                    .zip(self.pb[j].chunks_exact_mut(nr));
                for ((qb, pb), d) in rails.zip(d.chunks_exact(nr)) {
                    for ((((q, p), d), wq), wp) in qb.iter_mut().zip(pb).zip(d).zip(wq).zip(wp) {
                        *q -= wq * d;
                        *p -= wp * d;
                    }
                }
            }
        }
        for (i, d) in dc.iter().enumerate() {
            for (c, v) in self.cuse[i + 1].iter_mut().zip(d) {
                *c += v;
            }
        }
    }

    /// A regime change inside the step (contact made or lost, a flat's zone entered or
    /// left): the fraction θ of the step where the first one happens.
    fn event(&self, model: &Model, h: f64) -> Option<f64> {
        let s = self.s;
        let c = self.nodes.c();
        let mut first: Option<f64> = None;
        for w in 0..self.nw {
            let nodes = &self.contact[w];
            let bit = |i: usize| model.wheel_regime_bits(w, self.t + c[i] * h, nodes[i].force);
            let b0 = bit(0);
            if (1..=s).all(|i| bit(i) == b0) {
                continue;
            }
            // Contact: the total compression's polynomial crosses 0; zone: bisect on x.
            let totals: Vec<f64> = nodes.iter().map(|n| n.total).collect();
            let contact_changes = (1..=s).any(|i| (nodes[i].force > 0.0) != (nodes[0].force > 0.0));
            let theta = if contact_changes {
                let g = |th: f64| self.nodes.interpolate(th, &totals);
                bisect(g, 0.0, 1.0)
            } else {
                let g = |th: f64| {
                    if model.wheel_regime_bits(w, self.t + th * h, nodes[0].force) & 2 == b0 & 2 {
                        -1.0
                    } else {
                        1.0
                    }
                };
                bisect(g, 0.0, 1.0)
            };
            first = Some(first.map_or(theta, |f: f64| f.min(theta)));
        }
        first
    }

    /// The end state into `y_new`.
    fn end_state(&mut self, model: &Model, tb: &StepTables) {
        let (s, nr, ns, n_s, nv) = (self.s, self.nr, self.ns, self.n_s, self.nv);
        let j = s - 1;
        for r in 0..2 {
            let o = model.rail_offset(r);
            let rail = r * nr..(r + 1) * nr;
            let (yq, yp) = self.y_new[o..o + 2 * nr].split_at_mut(nr);
            yq.copy_from_slice(&self.qb[j][rail.clone()]);
            yp.copy_from_slice(&self.pb[j][rail.clone()]);
            for i in 1..=s {
                let [wq, wp] = &tb.rail.weights[j][i];
                let tr = &self.tr[i][rail.clone()];
                for ((((q, p), wq), wp), f) in
                    yq.iter_mut().zip(yp.iter_mut()).zip(wq).zip(wp).zip(tr)
                {
                    *q += wq * f;
                    *p += wp * f;
                }
            }
        }
        let (psi0, psi1) = self.psi.split_at(ns);
        for sl in 0..n_s {
            let o = model.sleeper_offset(sl);
            for n in 0..ns {
                let mut q = self.sb[j][sl * 2 * ns + n];
                let mut p = self.sb[j][sl * 2 * ns + ns + n];
                for i in 1..=s {
                    let [wq, wp] = &tb.sleeper.weights[j][i];
                    let f = -(psi0[n] * self.pads[i][sl] + psi1[n] * self.pads[i][n_s + sl]);
                    q += wq[n] * f;
                    p += wp[n] * f;
                }
                self.y_new[o + n] = q;
                self.y_new[o + ns + n] = p;
            }
        }
        let vo = self.y.len() - 2 * nv;
        let mut v = self.vb[j].clone();
        for i in 1..=s {
            let w = &tb.vehicle.weights[j][i];
            for wh in 0..self.nw {
                let f = self.contact[wh][i].force;
                for k in 0..2 * nv {
                    v[k] += w[(k, wh)] * f;
                }
            }
        }
        self.y_new[vo..].copy_from_slice(v.as_slice());
    }

    /// The modal forces at node i: rails ΦᵀR − Σ φ F, sleepers −ψR, the wheels' F.
    fn node_modal_forces(
        &self,
        model: &Model,
        i: usize,
        rail: &mut [f64],
        sleeper: &mut [f64],
        wheel: &mut [f64],
    ) {
        let (nr, ns, n_s) = (self.nr, self.ns, self.n_s);
        rail.copy_from_slice(&self.tr[i]);
        for w in 0..self.nw {
            let r = model.wheel_rail[w];
            let c = &self.contact[w][i];
            rail[r * nr..(r + 1) * nr]
                .iter_mut()
                .zip(&c.phi)
                .for_each(|(f, p)| *f -= p * c.force);
            wheel[w] = c.force;
        }
        let (psi0, psi1) = self.psi.split_at(ns);
        for sl in 0..n_s {
            for n in 0..ns {
                sleeper[sl * ns + n] =
                    -(psi0[n] * self.pads[i][sl] + psi1[n] * self.pads[i][n_s + sl]);
            }
        }
    }

    /// The error estimate into `err`: the leading interpolation error of the force
    /// polynomials, κ Π_i(θ − c_i) with κ from the previous step's last inner node (module
    /// docs), propagated exactly through every mode; without a usable previous step, the
    /// difference to linear forces between the step's ends.
    fn error_estimate(&mut self, model: &Model, tb: &StepTables, h: f64) {
        let (s, nr, ns, n_s, nv, nw) = (self.s, self.nr, self.ns, self.n_s, self.nv, self.nw);
        self.err.fill(0.0);
        // The node forces' buffers, kept between steps.
        let [mut rail, mut sleeper, mut wheel] = std::mem::take(&mut self.node_forces);
        for (v, len) in [
            (&mut rail, 2 * nr),
            (&mut sleeper, n_s * ns),
            (&mut wheel, nw),
        ] {
            v.resize_with(s + 1, Vec::new);
            v.iter_mut().for_each(|x| x.resize(len, 0.0));
        }
        for i in 0..=s {
            let (r, sl, w) = (&mut rail[i], &mut sleeper[i], &mut wheel[i]);
            self.node_modal_forces(model, i, r, sl, w);
        }
        let vo = self.y.len() - 2 * nv;
        if self.predict && self.last.h > 0.0 && !self.last.rail_force.is_empty() {
            let theta = (self.nodes.c()[s - 1] - 1.0) * self.last.h / h;
            let mut l = vec![0.0; s + 1];
            self.nodes.lagrange(theta, &mut l);
            let denom: f64 = self.nodes.c().iter().map(|c| theta - c).product();
            // κ = (history − the node polynomial there) / Π(θ − c_i), per modal force.
            let kappa = |hist: &[f64], node: &[Vec<f64>], out: &mut [f64]| {
                out.copy_from_slice(hist);
                for (li, f) in l.iter().zip(node) {
                    out.iter_mut().zip(f).for_each(|(o, f)| *o -= li * f);
                }
                out.iter_mut().for_each(|o| *o /= denom);
            };
            let mut k_rail = vec![0.0; 2 * nr];
            kappa(&self.last.rail_force, &rail, &mut k_rail);
            let [zq, zp] = &tb.rail.node_polynomial;
            for r in 0..2 {
                let o = model.rail_offset(r);
                let k = &k_rail[r * nr..(r + 1) * nr];
                let (eq, ep) = self.err[o..o + 2 * nr].split_at_mut(nr);
                for m in 0..nr {
                    eq[m] = k[m] * zq[m];
                    ep[m] = k[m] * zp[m];
                }
            }
            let mut k_sleeper = vec![0.0; n_s * ns];
            kappa(&self.last.sleeper_force, &sleeper, &mut k_sleeper);
            let [zq, zp] = &tb.sleeper.node_polynomial;
            for sl in 0..n_s {
                let o = model.sleeper_offset(sl);
                for n in 0..ns {
                    let k = k_sleeper[sl * ns + n];
                    self.err[o + n] = k * zq[n];
                    self.err[o + ns + n] = k * zp[n];
                }
            }
            let mut k_wheel = vec![0.0; nw];
            kappa(&self.last.wheel_force, &wheel, &mut k_wheel);
            let z = &tb.vehicle_node_polynomial;
            for w in 0..nw {
                let k = k_wheel[w];
                for d in 0..2 * nv {
                    self.err[vo + d] += k * z[(d, w)];
                }
            }
            self.node_forces = [rail, sleeper, wheel];
            return;
        }
        for i in 0..=s {
            let [eq, ep] = &tb.err_rail[i];
            for r in 0..2 {
                let o = model.rail_offset(r);
                for m in 0..nr {
                    let f = rail[i][r * nr + m];
                    self.err[o + m] += eq[m] * f;
                    self.err[o + nr + m] += ep[m] * f;
                }
            }
            let [eq, ep] = &tb.err_sleeper[i];
            for sl in 0..n_s {
                let o = model.sleeper_offset(sl);
                for n in 0..ns {
                    let f = sleeper[i][sl * ns + n];
                    self.err[o + n] += eq[n] * f;
                    self.err[o + ns + n] += ep[n] * f;
                }
            }
            let ev = &tb.err_vehicle[i];
            for k in 0..2 * nv {
                let mut e = ev[(k, nw)];
                for w in 0..nw {
                    e += ev[(k, w)] * wheel[i][w];
                }
                self.err[vo + k] += e;
            }
        }
        self.node_forces = [rail, sleeper, wheel];
    }

    /// The weighted RMS norm of the error estimate (module docs).
    fn error_norm(&mut self, model: &Model, tb: &StepTables, h: f64) -> f64 {
        self.error_estimate(model, tb, h);
        let sum = kernels::error_sum(
            1.0,
            [1.0],
            [&self.err],
            &self.y,
            &self.y_new,
            &self.atol_weights,
            self.rtol,
        );
        let mut norm = (sum / self.err.len() as f64).sqrt();
        // The contact forces between the nodes (what the output samples show): their own
        // interpolation error against atol of compression × the contact stiffness + rtol |F|.
        if self.predict && self.last.h > 0.0 && !self.last.wheel_force.is_empty() {
            let s = self.s;
            let theta = (self.nodes.c()[s - 1] - 1.0) * self.last.h / h;
            let mut l = vec![0.0; s + 1];
            self.nodes.lagrange(theta, &mut l);
            let denom: f64 = self.nodes.c().iter().map(|c| theta - c).product();
            for w in 0..self.nw {
                let p: f64 = (0..=s).map(|i| l[i] * self.contact[w][i].force).sum();
                let kappa = (self.last.wheel_force[w] - p) / denom;
                let (f, k) = (0..=s).fold((0.0f64, 0.0f64), |(f, k), i| {
                    let c = &self.contact[w][i];
                    (f.max(c.force), k.max(c.stiffness))
                });
                let _ = k;
                let scale = self.force_rtol * f.max(self.p0);
                if scale > 0.0 {
                    norm = norm.max((kappa * self.node_polynomial_max).abs() / scale);
                }
            }
        }
        norm
    }

    /// Accept the attempted step of size h.
    fn commit(
        &mut self,
        model: &Model,
        h: f64,
        event: bool,
        tb: &StepTables,
        dense: bool,
        sampled: bool,
    ) {
        let s = self.s;
        self.last.t0 = self.t;
        self.last.h = h;
        // An empty `last.sub` means no dense output; its buffers are kept for the next one.
        let spent = std::mem::take(&mut self.last.sub);
        if !spent.is_empty() {
            self.dense_scratch.sub = spent;
        }
        if dense {
            self.dense_output(model, tb, h);
        }
        self.last.design_sub.clear();
        if sampled && !model.design_wheels.is_empty() {
            self.design_output(model, tb);
        }
        self.last.wheel.resize_with(self.nw, Vec::new);
        for (last, nodes) in self.last.wheel.iter_mut().zip(&self.contact) {
            last.clear();
            last.extend(
                nodes
                    .iter()
                    .map(|c| [c.force, c.rail_z, c.wheel_z, c.compression, c.xc]),
            );
        }
        self.last.pads.clone_from(&self.pads);
        let (nr, ns, n_s, nw) = (self.nr, self.ns, self.n_s, self.nw);
        let mut rail = std::mem::take(&mut self.last.rail_force);
        let mut sleeper = std::mem::take(&mut self.last.sleeper_force);
        let mut wheel = std::mem::take(&mut self.last.wheel_force);
        rail.resize(2 * nr, 0.0);
        sleeper.resize(n_s * ns, 0.0);
        wheel.resize(nw, 0.0);
        self.node_modal_forces(model, s - 1, &mut rail, &mut sleeper, &mut wheel);
        self.last.rail_force = rail;
        self.last.sleeper_force = sleeper;
        self.last.wheel_force = wheel;
        self.predict = !event;
        std::mem::swap(&mut self.y, &mut self.y_new);
        self.t += h;
        self.stats.accept(h);
        if event {
            self.stats.regime_changes += 1;
        }
        // The last node is the next step's first.
        self.pads.swap(0, s);
        self.tr.swap(0, s);
        for w in 0..self.nw {
            self.contact[w].swap(0, s);
        }
        self.node_zero_contact_loads(model);
    }

    /// The values under every wheel at the sub-points θ = k/K of the accepted step (before
    /// the state moves on): the rail's exact modal response there to the step's node forces,
    /// the wheel's likewise, and the contact law at that compression (module docs).
    fn dense_output(&mut self, model: &Model, tb: &StepTables, h: f64) {
        let (s, nr, nv, nw) = (self.s, self.nr, self.nv, self.nw);
        let count = tb.dense_rail.count;
        let mut ds = std::mem::take(&mut self.dense_scratch);
        // The modal forces of the rails at every node.
        ds.g.resize_with(s + 1, Vec::new);
        ds.u.resize_with(s + 1, || DVector::zeros(nw + 1));
        for i in 0..=s {
            let g = &mut ds.g[i];
            g.clear();
            g.extend_from_slice(&self.tr[i]);
            for w in 0..nw {
                let c = &self.contact[w][i];
                let r = model.wheel_rail[w];
                for (g, p) in g[r * nr..(r + 1) * nr].iter_mut().zip(&c.phi) {
                    *g -= p * c.force;
                }
                ds.u[i][w] = c.force;
            }
            ds.u[i][nw] = 1.0;
        }
        let (g, u) = (&ds.g, &ds.u);
        let vo = self.y.len() - 2 * nv;
        let v0 = DVector::from_column_slice(&self.y[vo..]);
        let mut sub = std::mem::take(&mut ds.sub);
        sub.resize_with(nw, Vec::new);
        for v in sub.iter_mut() {
            v.clear();
            v.resize(count + 1, [0.0; 5]);
        }
        for w in 0..nw {
            let c0 = &self.contact[w][0];
            let cs = &self.contact[w][s];
            sub[w][0] = [c0.force, c0.rail_z, c0.wheel_z, c0.compression, c0.xc];
            sub[w][count] = [cs.force, cs.rail_z, cs.wheel_z, cs.compression, cs.xc];
        }
        ds.phi.resize(nr, 0.0);
        ds.qs.resize(2 * nr, 0.0);
        ds.gs.resize(self.n_s, 0.0);
        ds.r1.resize(self.n_s, 0.0);
        let (phi, qs, gs, r1) = (&mut ds.phi, &mut ds.qs, &mut ds.gs, &mut ds.r1);
        let mut l = [0.0; 8];
        let l = &mut l[..s + 1];
        let mut vs = DVector::zeros(2 * nv);
        let mut vi = DVector::zeros(2 * nv);
        for k in 1..count {
            let theta = k as f64 / count as f64;
            self.nodes.lagrange(theta, l);
            let t = self.t + theta * h;
            vs.gemv(1.0, &tb.dense_vehicle.transition[k - 1], &v0, 0.0);
            for i in 0..=s {
                vi.gemv(1.0, &tb.dense_vehicle.weights[k - 1][i], &u[i], 0.0);
                vs += &vi;
            }
            let [e0, e1] = &tb.dense_rail.transition[k - 1];
            let wk = &tb.dense_rail.weights[k - 1];
            // The rails' modal displacements at θ: the free response and the node forces'.
            for (r, qs) in qs.chunks_exact_mut(nr).enumerate() {
                let o = model.rail_offset(r);
                let (yq, yp) = self.y[o..o + 2 * nr].split_at(nr);
                for (((q, e0), e1), (yq, yp)) in
                    qs.iter_mut().zip(e0).zip(e1).zip(yq.iter().zip(yp))
                {
                    *q = e0 * yq + e1 * yp;
                }
                for (wki, gi) in wk.iter().zip(g.iter()) {
                    let gi = &gi[r * nr..(r + 1) * nr];
                    for ((q, w), f) in qs.iter_mut().zip(wki).zip(gi) {
                        *q += w * f;
                    }
                }
            }
            for w in 0..nw {
                let nodes = &self.contact[w];
                let interp = |f: &dyn Fn(&ContactNode) -> f64| -> f64 {
                    nodes.iter().zip(l.iter()).map(|(n, a)| a * f(n)).sum()
                };
                let r = model.wheel_rail[w];
                let x = model.wheel_x(w, t);
                let (alpha, eta) =
                    wheel_angle_and_drop(&model.contact, &model.irregularities, w, x);
                let f_guess = interp(&|n| n.force).max(0.0);
                let xc = match model.contact.contact_point_shift(alpha, f_guess) {
                    Some(e) => (x + e).clamp(0.0, model.rail_length),
                    None => x.clamp(0.0, model.rail_length),
                };
                model.rail_table.eval_all(xc, phi);
                let qs = &qs[r * nr..(r + 1) * nr];
                let vm = kernels::dot(phi, qs);
                let explicit = interp(&|n| n.explicit);
                let c_eff = match &model.rail_residual {
                    Some(res) => res.contact_terms(xc, &[], gs, r1).1,
                    None => 0.0,
                };
                let wz: f64 = (0..nv).map(|d| self.wheel_map[(w, d)] * vs[d]).sum();
                let rirr = model.irregularities.rail(r, xc);
                let total = compression(vm + explicit, rirr, wz, eta);
                let (delta_c, f) = model.contact.force_in_series(alpha, total, c_eff);
                sub[w][k] = [
                    f.force_n,
                    vm + explicit - c_eff * f.force_n,
                    wz,
                    delta_c,
                    xc,
                ];
            }
        }
        self.last.sub = sub;
        self.dense_scratch = ds;
    }

    /// The flat wheels' design quantities ([`crate::track::bending`]) at every
    /// [`DESIGN_STRIDE`]-th sub-point θ = k/K of the accepted step (before the state moves
    /// on), into `last.design_sub`: the kept rail modes' and the nearby sleepers' exact
    /// response there to the step's node forces (as [`Exponential::dense_output`] for the
    /// displacement), the forces at θ from the dense output or the node polynomials. Steps
    /// with an output sample only.
    fn design_output(&mut self, model: &Model, tb: &StepTables) {
        let (s, nr, ns, n_s, nw) = (self.s, self.nr, self.ns, self.n_s, self.nw);
        let rb = &model.rail_bending;
        let (n, inv) = (rb.modes(), rb.inv_lambda2());
        let count = tb.dense_rail.count;
        let slots = model.design_wheels.len();
        let mut ds = std::mem::take(&mut self.design_scratch);
        // Per slot: the rail's modal forces of the dynamic modes per node `[i n + m]`, the
        // nearby sleepers' modal forces per node `[(j (s + 1) + i) ns + m]`.
        ds.g.resize(slots * (s + 1) * n, 0.0);
        ds.fs.resize(slots * NEAR_SLEEPERS * (s + 1) * ns, 0.0);
        ds.first.clear();
        let (psi0, psi1) = self.psi.split_at(ns);
        for (slot, &w) in model.design_wheels.iter().enumerate() {
            let r = model.wheel_rail[w];
            let xc = 0.5 * (self.contact[w][0].xc + self.contact[w][s].xc);
            let first = near_sleepers(xc, &model.track.seat_x);
            ds.first.push(first);
            for i in 0..=s {
                let g = &mut ds.g[(slot * (s + 1) + i) * n..][..n];
                g.copy_from_slice(&self.tr[i][r * nr..r * nr + n]);
                for v in (0..nw).filter(|&v| model.wheel_rail[v] == r) {
                    let c = &self.contact[v][i];
                    g.iter_mut()
                        .zip(&c.phi)
                        .for_each(|(g, p)| *g -= p * c.force);
                }
                for j in 0..NEAR_SLEEPERS {
                    let sl = first + j;
                    let (a, b) = (self.pads[i][sl], self.pads[i][n_s + sl]);
                    let fs = &mut ds.fs[((slot * NEAR_SLEEPERS + j) * (s + 1) + i) * ns..][..ns];
                    for m in 0..ns {
                        fs[m] = -(psi0[m] * a + psi1[m] * b);
                    }
                }
            }
        }
        ds.residual.resize(n, 0.0);
        ds.scratch.resize(n, 0.0);
        let mut l = [0.0; 8];
        let l = &mut l[..s + 1];
        let mut pads = vec![0.0; 2 * n_s];
        let mut wheels = vec![(0.0, 0.0); nw];
        let mut out = Vec::with_capacity(count / DESIGN_STRIDE + 1);
        for k in (0..=count).step_by(DESIGN_STRIDE) {
            self.nodes.lagrange(k as f64 / count as f64, l);
            for (j, p) in pads.iter_mut().enumerate() {
                *p = (0..=s).map(|i| l[i] * self.pads[i][j]).sum();
            }
            for (w, fx) in wheels.iter_mut().enumerate() {
                *fx = match self.last.sub.get(w) {
                    Some(sub) => (sub[k][0], sub[k][4]),
                    None => {
                        let c = &self.contact[w];
                        let f: f64 = (0..=s).map(|i| l[i] * c[i].force).sum();
                        (f.max(0.0), (0..=s).map(|i| l[i] * c[i].xc).sum())
                    }
                };
            }
            let mut samples = Vec::with_capacity(slots);
            for (slot, &w) in model.design_wheels.iter().enumerate() {
                let r = model.wheel_rail[w];
                let o = model.rail_offset(r);
                let g = &ds.g[slot * (s + 1) * n..(slot + 1) * (s + 1) * n];
                // q − f/λ² of the dynamic modes at θ.
                let res = &mut ds.residual;
                if k == 0 || k == count {
                    let y = if k == 0 { &self.y } else { &self.y_new };
                    res.copy_from_slice(&y[o..o + n]);
                } else {
                    let [e0, e1] = &tb.dense_rail.transition[k - 1];
                    for m in 0..n {
                        res[m] = e0[m] * self.y[o + m] + e1[m] * self.y[o + nr + m];
                    }
                    for (i, wi) in tb.dense_rail.weights[k - 1].iter().enumerate() {
                        let gi = &g[i * n..(i + 1) * n];
                        for m in 0..n {
                            res[m] += wi[m] * gi[m];
                        }
                    }
                }
                for (i, &li) in l.iter().enumerate() {
                    let gi = &g[i * n..(i + 1) * n];
                    for m in 0..n {
                        res[m] -= li * gi[m] * inv[m];
                    }
                }
                let seats = model.track.seat_x.iter().zip(&pads[r * n_s..(r + 1) * n_s]);
                let contacts = (0..nw)
                    .filter(|&v| model.wheel_rail[v] == r)
                    .map(|v| (wheels[v].1, -wheels[v].0));
                let rail_moment_nm = rb.moment_of_residual(
                    wheels[w].1,
                    res,
                    seats.map(|(&b, &p)| (b, p)).chain(contacts),
                    &mut ds.scratch,
                );
                let first = ds.first[slot];
                let sleeper = |j: usize| {
                    let sl = first + j;
                    let o = model.sleeper_offset(sl);
                    let fs = &ds.fs[(slot * NEAR_SLEEPERS + j) * (s + 1) * ns..][..(s + 1) * ns];
                    let (mut q, mut qd) = ([0.0; MAX_SLEEPER_MODES], [0.0; MAX_SLEEPER_MODES]);
                    for m in 0..ns {
                        let (y0, p0) = (self.y[o + m], self.y[o + ns + m]);
                        let (qm, pm) = if k == 0 {
                            (y0, p0)
                        } else if k == count {
                            (self.y_new[o + m], self.y_new[o + ns + m])
                        } else {
                            let d = &tb.dense_sleeper;
                            let [e0, e1] = &d.transition[k - 1];
                            let [r0, r1] = &d.rate_transition[k - 1];
                            let (mut qm, mut pm) =
                                (e0[m] * y0 + e1[m] * p0, r0[m] * y0 + r1[m] * p0);
                            for i in 0..=s {
                                qm += d.weights[k - 1][i][m] * fs[i * ns + m];
                                pm += d.rate_weights[k - 1][i][m] * fs[i * ns + m];
                            }
                            (qm, pm)
                        };
                        q[m] = qm;
                        qd[m] = pm - model.track.sleeper_c[m] * qm;
                    }
                    model
                        .sleeper_bending
                        .values(&q[..ns], &qd[..ns], [pads[sl], pads[n_s + sl]])
                };
                samples.push(DesignSample {
                    rail: r,
                    rail_moment_nm,
                    first_sleeper: first,
                    sleepers: std::array::from_fn(sleeper),
                });
            }
            out.push(samples);
        }
        self.last.design_sub = out;
        self.design_scratch = ds;
    }

    /// The forces at time `t` inside the last accepted step (from the node polynomials) into
    /// `forces`.
    fn sample(&self, model: &Model, t: f64, forces: &mut Forces) {
        let theta = ((t - self.last.t0) / self.last.h).clamp(0.0, 1.0);
        let mut l = [0.0; 8];
        let l = &mut l[..self.nodes.len()];
        self.nodes.lagrange(theta, l);
        // Cubic interpolation on the dense-output sub-points, when the step has them.
        let count = self
            .last
            .sub
            .first()
            .map_or(0, |v| v.len().saturating_sub(1));
        let (base, cubic) = match cubic_weights(theta, count) {
            Some((i0, w)) => (i0, Some(w)),
            None => (0, None),
        };
        debug_assert_eq!(
            DENSE_SUB_STEPS / DESIGN_STRIDE,
            2,
            "three design sub-points"
        );
        // The design quantities: quadratic through their three sub-points θ = 0, ½, 1.
        let design = &self.last.design_sub;
        forces.design.clear();
        if design.len() == 3 {
            let u = 2.0 * theta;
            let w = [
                0.5 * (u - 1.0) * (u - 2.0),
                -u * (u - 2.0),
                0.5 * u * (u - 1.0),
            ];
            forces.design.extend((0..design[0].len()).map(|slot| {
                let parts = [&design[0][slot], &design[1][slot], &design[2][slot]];
                DesignSample::combine(&parts, &w)
            }));
        }
        // Each value Σ_i a_i v_i, added in the order of i from −0 as `Iterator::sum` does.
        for w in 0..self.nw {
            let (points, weights): (&[[f64; 5]], &[f64]) = match &cubic {
                Some(c) => (&self.last.sub[w][base..base + 4], c),
                None => (&self.last.wheel[w], l),
            };
            let mut v = [-0.0; 5];
            for (p, &a) in points.iter().zip(weights) {
                v.iter_mut().zip(p).for_each(|(v, &p)| *v += a * p);
            }
            forces.contact_n[w] = v[0].max(0.0);
            forces.rail_z_m[w] = v[1];
            forces.wheel_z_m[w] = v[2];
            forces.compression_m[w] = v[3];
            forces.contact_x_m[w] = v[4];
        }
        let pads = &mut forces.railpad_n;
        pads.fill(-0.0);
        for (nodes, &a) in self.last.pads.iter().zip(l.iter()) {
            pads.iter_mut().zip(nodes).for_each(|(f, &p)| *f += a * p);
        }
        let _ = model;
    }
}

/// The sub-point (first of four) and the cubic Lagrange weights at θ ∈ [0, 1] on `count`
/// sub-intervals, or `None` with fewer than 3.
fn cubic_weights(theta: f64, count: usize) -> Option<(usize, [f64; 4])> {
    if count < 3 {
        return None;
    }
    let u = theta * count as f64;
    let i0 = (u.floor() as usize).saturating_sub(1).min(count - 3);
    let x = u - i0 as f64;
    Some((
        i0,
        [
            -(x - 1.0) * (x - 2.0) * (x - 3.0) / 6.0,
            x * (x - 2.0) * (x - 3.0) / 2.0,
            -x * (x - 1.0) * (x - 3.0) / 2.0,
            x * (x - 1.0) * (x - 2.0) / 6.0,
        ],
    ))
}

/// T diag(w_k) Tᵀ (row-major n_s × n_s, symmetric) for every weight vector w_k, T the
/// row-major n_s × nr rail-seat matrix: each entry a ≤ b once, as the dot product of row b
/// of T with row a scaled by every w_k in one pass ([`kernels::row_dots`]), then mirrored.
fn seat_products(t: &[f64], nr: usize, weights: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let n_s = t.len() / nr;
    let mut out = vec![vec![0.0; n_s * n_s]; weights.len()];
    let mut scaled = vec![vec![0.0; nr]; 4];
    // Groups of up to 4 weight vectors per pass (the kernel's register blocks).
    for (g, group) in weights.chunks(4).enumerate() {
        let mut dots = vec![[0.0; 4]; n_s];
        for a in 0..n_s {
            let row = &t[a * nr..(a + 1) * nr];
            for (k, w) in group.iter().enumerate() {
                scaled[k]
                    .iter_mut()
                    .zip(row.iter().zip(w))
                    .for_each(|(v, (p, x))| *v = p * x);
            }
            for k in group.len()..4 {
                scaled[k].fill(0.0);
            }
            let v = [
                &scaled[0][..],
                &scaled[1][..],
                &scaled[2][..],
                &scaled[3][..],
            ];
            let rest = &mut dots[a..];
            kernels::row_dots(&t[a * nr..], nr, v, rest);
            for (k, product) in out[4 * g..4 * g + group.len()].iter_mut().enumerate() {
                for (b, d) in (a..n_s).zip(rest.iter()) {
                    product[a * n_s + b] = d[k];
                    product[b * n_s + a] = d[k];
                }
            }
        }
    }
    out
}

/// A⁻¹ by faer's blocked LU with partial pivoting, on this thread only (the integration is
/// single-threaded; nalgebra's unblocked inverse was a quarter of the step tables' cost).
fn sequential_inverse(a: faer::Mat<f64>) -> faer::Mat<f64> {
    let n = a.nrows();
    kernels::sequential_lu_solve(a, faer::Mat::<f64>::identity(n, n))
}

/// out = M v for the row-major square matrix M (SIMD row kernel).
fn apply(m: &[f64], v: &[f64], out: &mut [f64], scratch: &mut [[f64; 1]]) {
    kernels::row_dots(m, v.len(), [v], scratch);
    out.iter_mut()
        .zip(scratch.iter())
        .for_each(|(o, s)| *o = s[0]);
}

/// Solve the small dense system A x = b in place (A row-major n × n, overwritten; b becomes
/// x) by Gaussian elimination with partial pivoting. False if A is singular.
fn solve_small(n: usize, a: &mut [f64], b: &mut [f64]) -> bool {
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| a[i * n + c].abs().total_cmp(&a[j * n + c].abs()))
            .expect("n > 0");
        if !(a[p * n + c].abs() > 0.0) {
            return false;
        }
        if p != c {
            for k in 0..n {
                a.swap(p * n + k, c * n + k);
            }
            b.swap(p, c);
        }
        let piv = a[c * n + c];
        for i in c + 1..n {
            let f = a[i * n + c] / piv;
            if f != 0.0 {
                for k in c..n {
                    a[i * n + k] -= f * a[c * n + k];
                }
                b[i] -= f * b[c];
            }
        }
    }
    for c in (0..n).rev() {
        let mut v = b[c];
        for k in c + 1..n {
            v -= a[c * n + k] * b[k];
        }
        b[c] = v / a[c * n + c];
    }
    true
}

/// The vehicle of eq. (7) in first order: ẋ = A x + B u, x = (w, ẇ), u = (the contact
/// forces, 1), B's last column the constant loads.
fn vehicle_first_order(model: &Model) -> (DMatrix<f64>, DMatrix<f64>) {
    let v = &model.vehicle;
    let nv = v.dof_count();
    let nw = v.wheel_count();
    let minv = DMatrix::from_diagonal(&v.mass_matrix().diagonal().map(|m| 1.0 / m));
    let mut a = DMatrix::zeros(2 * nv, 2 * nv);
    a.view_mut((0, nv), (nv, nv)).fill_with_identity();
    a.view_mut((nv, 0), (nv, nv))
        .copy_from(&(-(&minv * v.stiffness_matrix())));
    a.view_mut((nv, nv), (nv, nv))
        .copy_from(&(-(&minv * v.damping_matrix())));
    let mut b = DMatrix::zeros(2 * nv, nw + 1);
    let map = v.wheel_map();
    let mb = &minv * map.transpose();
    b.view_mut((nv, 0), (nv, nw)).copy_from(&mb);
    let fext = DVector::from_column_slice(v.external_force());
    b.view_mut((nv, nw), (nv, 1)).copy_from(&(&minv * fext));
    (a, b)
}

/// The root of g in [lo, hi] where g changes sign (g(lo) and g(hi) of opposite signs, else
/// the end where |g| is smallest), to 1e-9.
fn bisect(g: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let (glo, ghi) = (g(lo), g(hi));
    if glo.signum() == ghi.signum() {
        return if glo.abs() < ghi.abs() { lo } else { hi };
    }
    let s0 = glo.signum();
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if g(mid).signum() == s0 {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-9 {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// Integrate `model` from `y0` over `span` with the exponential collocation method, handing
/// the forces at every output time to `observer` (the first at `span.t0`). As
/// [`crate::integrate::integrate`] for the other methods: the run stops early when the
/// observer breaks, and a failure carries the last good state.
pub fn integrate<O>(
    model: &mut Model,
    settings: &SolverSettings,
    span: &TimeSpan,
    y0: &[f64],
    observer: &mut O,
) -> Result<Outcome, Box<IntegrationError>>
where
    O: FnMut(&Model, f64, &Forces) -> ControlFlow<()>,
{
    let fail = |failure: Failure, t: f64, y: Vec<f64>, stats: Stats| {
        Box::new(IntegrationError {
            failure,
            method: Method::Exponential,
            t,
            y,
            stats,
        })
    };
    let invalid = |e: SimError| {
        let (what, detail) = match e {
            SimError::Invalid { what, detail } => (what, detail),
            SimError::Integration(e) => return e,
            other => ("settings".into(), other.to_string()),
        };
        fail(
            Failure::Invalid { what, detail },
            span.t0,
            Vec::new(),
            Stats::default(),
        )
    };
    settings.validate().map_err(invalid)?;
    span.validate().map_err(invalid)?;
    let mut ex = Exponential::new(model, settings, span.t0, y0).map_err(invalid)?;
    ex.output_interval = span.output_interval_s;
    let mut forces = model.forces.clone();
    model.evaluate_forces(span.t0, y0);
    model.evaluate_design(y0);
    let mut stats_samples = 1;
    if observer(model, span.t0, &model.forces.clone()).is_break() {
        return Ok(Outcome {
            t: span.t0,
            y: y0.to_vec(),
            stopped_early: true,
            stats: ex.stats,
        });
    }
    let n_samples = span.sample_count();
    let mut next_sample = 1u64;
    let mut h = settings
        .initial_step_s
        .max(0.0)
        .min(settings.exponential.max_step_s);
    if h == 0.0 {
        h = 1e-5f64.min(settings.exponential.max_step_s);
    }
    while next_sample < n_samples {
        let next_output = span.sample_time(next_sample);
        let (_, h_next) = ex.step(model, h, settings, next_output).map_err(|f| {
            let mut st = ex.stats;
            st.samples = stats_samples;
            fail(f, ex.t, ex.y.clone(), st)
        })?;
        h = h_next;
        if !ex.y.iter().all(|v| v.is_finite()) {
            let mut st = ex.stats;
            st.samples = stats_samples;
            return Err(fail(
                Failure::NonFiniteRhs { step_s: ex.last.h },
                ex.last.t0,
                ex.y.clone(),
                st,
            ));
        }
        while next_sample < n_samples {
            let ts = span.sample_time(next_sample);
            if ts > ex.t + 1e-12 * ex.t.abs().max(1.0) {
                break;
            }
            ex.sample(model, ts, &mut forces);
            next_sample += 1;
            stats_samples += 1;
            if observer(model, ts, &forces).is_break() {
                let mut st = ex.stats;
                st.samples = stats_samples;
                return Ok(Outcome {
                    t: ts,
                    y: ex.y.clone(),
                    stopped_early: true,
                    stats: st,
                });
            }
        }
    }
    let mut st = ex.stats;
    st.samples = stats_samples;
    Ok(Outcome {
        t: ex.t,
        y: ex.y,
        stopped_early: false,
        stats: st,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rail-seat products T diag(w) Tᵀ of the step tables against the plain triple sum:
    /// 1, 4 and 6 weight vectors (a partial group of the kernel), 13 seats, 37 modes, to
    /// 1e-13 of the largest entry.
    #[test]
    fn seat_products_match_the_plain_sum() {
        let (n_s, nr) = (13, 37);
        let t: Vec<f64> = (0..n_s * nr)
            .map(|k| ((k * 7 % 23) as f64 * 0.37).sin())
            .collect();
        for count in [1, 4, 6] {
            let weights: Vec<Vec<f64>> = (0..count)
                .map(|w| {
                    (0..nr)
                        .map(|m| ((w * 5 + m) as f64).cos() / (1.0 + m as f64))
                        .collect()
                })
                .collect();
            let products = seat_products(&t, nr, &weights);
            assert_eq!(products.len(), count);
            for (w, g) in weights.iter().zip(&products) {
                let mut worst = 0.0f64;
                let mut scale = 0.0f64;
                for a in 0..n_s {
                    for b in 0..n_s {
                        let want: f64 = (0..nr).map(|m| t[a * nr + m] * w[m] * t[b * nr + m]).sum();
                        worst = worst.max((g[a * n_s + b] - want).abs());
                        scale = scale.max(want.abs());
                    }
                }
                assert!(
                    worst <= 1e-13 * scale,
                    "{count} weights: {worst} of {scale}"
                );
            }
        }
    }

    /// The sequential LU inverse of a non-symmetric, row-pivoting matrix (a zero leading
    /// entry) of the pad system's size: A A⁻¹ = I to 1e-13.
    #[test]
    fn sequential_inverse_inverts() {
        let n = 102;
        let a = faer::Mat::<f64>::from_fn(n, n, |r, c| {
            if r == c {
                if r == 0 {
                    0.0
                } else {
                    2.0 + (r as f64).sin()
                }
            } else {
                0.3 * ((3 * r + 7 * c) as f64).cos() / (1.0 + (r as f64 - c as f64).abs())
            }
        });
        let x = sequential_inverse(a.clone());
        let prod = &a * &x;
        let mut worst = 0.0f64;
        for r in 0..n {
            for c in 0..n {
                let want = if r == c { 1.0 } else { 0.0 };
                worst = worst.max((prod[(r, c)] - want).abs());
            }
        }
        assert!(worst < 1e-13, "|A A^-1 - I| = {worst:e}");
    }
}
