//! Track receptance (FRF) by modal substructuring: the paper's section 4.2, eqs. (11)–(17).
//!
//! # Model
//! The coordinates q are the modal coordinates of the two rails ([`RailModes`]: two rigid-body
//! and N_mr elastic modes of the free-free Timoshenko rail per rail) and of the N_s sleepers
//! ([`SleeperModes`]: bounce, rocking and N_ms elastic modes of the free-free Euler sleeper on
//! its Winkler foundation), all mass-normalised, so that the modal mass matrix is I — the same
//! modal track as the time-domain simulator ([`crate::model`]). The physical coordinates of
//! eq. (11), x = T q, are the rail displacements φ(b_s)·q_r at the sleepers, the sleepers'
//! displacements ψ(∓d_r)·q_s at the rail seats and, added as a new coordinate (end of section
//! 4.2), the rail displacement φ(x)·q_r at the response point x.
//!
//! - Railpads, linearised (eq. 12): F_p = −K_p x − D_p ẋ, each pad a spring k_p and a dashpot
//!   c_p on its compression χ = ψ(∓d_r)·q_s − φ(b_s)·q_r, with (k_p, c_p) =
//!   [`Railpad::linear_coefficients`](crate::track::railpad::Railpad::linear_coefficients) (the tangent about the unloaded pad, as in the FE model
//!   [`crate::fe::track`]).
//! - Ballast: inside the sleeper modes (eq. 3): ω_n² contains k_w/ρA and the uniform foundation
//!   damping is exactly modal, 2ξ_nω_n = c_w/ρA ([`crate::track::sleeper_modes`]). Nonlinear
//!   ballast laws (tension-less, voided sleepers) are not represented: every sleeper rests on the
//!   linear foundation (the ballast in contact).
//! - Rail modal damping 2ζλ_m (eq. 5), ζ = `track.rail_damping_ratio` (0 in Table 1).
//!
//! Eq. (15) is then q̈ + D q̇ + K q = Tᵀ F_c with K = k + TᵀK_pT and D = d + TᵀD_pT (k, d the
//! diagonal modal stiffness ω² and damping of eqs. (3), (5)), and the receptance at x of
//! eqs. (16)–(17) is, for a unit force on rail r at x,
//!
//! ```text
//! H(ω) = t_xᵀ [−ω² I + iω D + K]⁻¹ t_x,     t_x = φ(x) on rail r's coordinates, 0 elsewhere.
//! ```
//!
//! H is the displacement per unit force in the same direction (m/N; H(0) > 0).
//!
//! # Pole–residue evaluation
//! Solving (16) per frequency would factor a dense complex n × n matrix each time
//! (n = 2 (N_mr + 2) + N_s (N_ms + 2) = 541 for the benchmark). Instead the first-order form,
//! with the state z = [s q; q̇],
//!
//! ```text
//! ż = A z + [0; t_x] F,   A = [[0, s I], [−K/s, −D]],   w(x) = [t_x/s; 0]ᵀ z,
//! ```
//!
//! is diagonalised once, A = V Λ V⁻¹ (faer's real non-symmetric eigen-solver), and
//!
//! ```text
//! H(ω) = Σ_k c_k b_k / (iω − λ_k),   b = V⁻¹ [0; t_x],   c = [t_x/s; 0]ᵀ V,
//! ```
//!
//! with b from one LU factorisation of V (reused for every response point). The scale
//! s = √max_i K_ii balances the two off-diagonal blocks (entries of one order for the
//! eigen-solver); it cancels in H. The poles λ_k are the track's complex natural frequencies.
//!
//! # Symmetry: four uncoupled problems
//! *Lateral.* The track is symmetric about its centre line (rails at y = ∓d_r on symmetric
//! sleepers), and every sleeper mode is symmetric, ψ(d_r) = ψ(−d_r), or antisymmetric,
//! ψ(d_r) = −ψ(−d_r). With the rail coordinates q_± = (q_0 ± q_1)/√2 (orthonormal, so M stays
//! I), the pad energy ½k_p(χ_0² + χ_1²) splits into ½k_p(√2 ψ_+(−d_r)·q_s+ − φ(b_s)·q_+)² for
//! the symmetric sleeper modes and the same with the antisymmetric ones and q_−: eq. (15)
//! decouples into a symmetric and an antisymmetric problem, each like one rail on pads whose
//! seat displacements are √2 ψ. Then q_0 = (q_+ + q_−)/√2 and q_1 = (q_+ − q_−)/√2, so the
//! point receptance is H_00 = H_11 = (H_+ + H_−)/2, H_± that of the q_± problem at φ(x).
//!
//! *Longitudinal.* The sleepers are symmetric about the rail's centre (b_{N−1−s} = L − b_s)
//! and every free-free rail mode is even or odd about it, φ_m(L − x) = ±φ_m(x). With the
//! sleeper pairs (q_s ± q_{N−1−s})/√2 the pad energy of sleepers s and N − 1 − s splits the
//! same way: the even rail modes couple only to the sum pairs (with the rail shapes × √2) and
//! to the middle sleeper of an odd N (shapes × 1), the odd modes only to the difference pairs.
//! The rail coordinates are unchanged, so the point receptance at any x (not only symmetric
//! ones) is the sum of the four problems' receptances.
//!
//! For the benchmark the 541 coordinates become problems of 150, 146, 124 and 121
//! coordinates (and 26, 25, 26, 25 pad states with the static correction), whose
//! eigen-decompositions cost about 1/16 of the whole one. A class whose
//! modes do not all have a parity at the seats (impossible with [`RailModes`] and
//! [`SleeperModes`]; the test is numerical) is not split.

//! # Checked (tests) and measured
//! - The pole–residue form against the direct solve of (16) on the whole (not split) system
//!   (with the static correction: the frequency-domain elimination of the pad states):
//!   1e-8 relative asserted, 1e-9 measured ([`ModalTrack::direct_receptance`]).
//! - Speed (`cargo bench -p sim-core --bench frf`): the measured times, modal and FE, are in
//!   `docs/performance.md`.
//! - The resonances of the benchmark track (mid-bay, middle of the track), modal and FE:
//!   91 Hz (the track on the ballast), 195 Hz (the sleeper's first bending mode), 328 Hz
//!   (the rail on the pads; plain modal 334 Hz) and 909 / 910 Hz (pinned–pinned), each within 10 % (1 % for
//!   pinned–pinned) of an independent estimate.
//! - Against the FE receptance ([`crate::fe::harmonic`]), criterion (18), benchmark track
//!   mid-bay in the middle. Plain modal (`rail_static_correction = false`, the paper's): 66 %
//!   over 0–3 kHz with the benchmark's 90 rail modes, H(0) 3.9 % stiff. With the static
//!   correction (the default, the section below): H(0) within 0.04 % of the FE's, 90
//!   modes 0.94 % over 0–2 kHz (their top mode is 2.13 kHz, so 38 % over 0–3 kHz), and 240
//!   modes **1.12 % over 0–3 kHz** (1 Hz grid, FE with 128 elements per bay; 200 modes 2.11 %).
//!
//! # The static correction (`track.rail_static_correction`, default true)
//! The rail modes left out respond quasi-statically: the rail seats move by the residual
//! u = C_ss R + g F besides φ·q, and the response point by c_res(x, x) F + gᵀR
//! ([`crate::model::residual_flexibility`]). Each pad then acts through a massless coordinate u
//! between the pad and the modal rail, a first-order state when the pad is damped (the poles
//! gain one real pole per pad), and is eliminated into the relieved spring K̃ = (C_ss + I/k_p)⁻¹
//! when it is not. The symmetry split carries over (C_ss is symmetric under the track's
//! reversal). The pole–residue form keeps one constant term, the point's residual compliance.
//! Checked against the frequency-domain elimination (pads as z_p = k_p + iωc_p in series with
//! C_ss) to 1e-9.

use std::f64::consts::SQRT_2;
use std::io::Write;
use std::path::Path;

use faer::linalg::solvers::{PartialPivLu, Solve};
use faer::{c64, Mat};

use crate::error::{NumericalFailure, Stage};
use crate::model::residual_flexibility::free_free_flexibility;
use crate::track::linear::LinearTrack;
use crate::track::rail_modes::RailModes;
#[cfg(doc)]
use crate::track::sleeper_modes::SleeperModes;
use crate::track::TrackSettings;
use crate::SimError;

/// Most frequencies a [`FrequencyGrid`] may hold.
pub const MAX_FREQUENCIES: usize = 10_000_000;

/// A uniform frequency grid f_i = fmin + i·df, i = 0, 1, … while f_i ≤ fmax (to within 1e-9 df).
#[derive(Clone, Debug, PartialEq)]
pub struct FrequencyGrid {
    /// Lowest frequency (Hz) [default: 0] (`--fmin-hz`).
    pub fmin_hz: f64,
    /// Highest frequency (Hz) [default: 3000, the paper's section 4] (`--fmax-hz`).
    pub fmax_hz: f64,
    /// Spacing (Hz) [default: 1] (`--df-hz`).
    pub df_hz: f64,
}

impl Default for FrequencyGrid {
    fn default() -> Self {
        FrequencyGrid {
            fmin_hz: 0.0,
            fmax_hz: 3000.0,
            df_hz: 1.0,
        }
    }
}

impl FrequencyGrid {
    /// Check the grid; messages name the CLI flags and the allowed ranges.
    pub fn validate(&self) -> Result<(), SimError> {
        let (f0, f1, df) = (self.fmin_hz, self.fmax_hz, self.df_hz);
        if !(f0 >= 0.0 && f0.is_finite()) {
            return Err(SimError::invalid(
                "--fmin-hz",
                format!("{f0} Hz; allowed 0 <= fmin < fmax"),
            ));
        }
        if !(f1 > f0 && f1 <= 1e6) {
            return Err(SimError::invalid(
                "--fmax-hz",
                format!("{f1} Hz; allowed fmin = {f0} Hz < fmax <= 1e6 Hz"),
            ));
        }
        if !(df > 0.0 && df <= f1 - f0) {
            return Err(SimError::invalid(
                "--df-hz",
                format!("{df} Hz; allowed 0 < df <= fmax - fmin = {} Hz", f1 - f0),
            ));
        }
        let n = (f1 - f0) / df;
        if n >= MAX_FREQUENCIES as f64 {
            return Err(SimError::invalid(
                "--df-hz",
                format!(
                    "{df} Hz gives {n:.0} frequencies from {f0} to {f1} Hz; at most \
                     {MAX_FREQUENCIES} are allowed: use a larger --df-hz"
                ),
            ));
        }
        Ok(())
    }

    /// Number of frequencies (call [`Self::validate`] first).
    pub fn len(&self) -> usize {
        ((self.fmax_hz - self.fmin_hz) / self.df_hz + 1e-9).floor() as usize + 1
    }

    /// Always false for a valid grid (it holds at least fmin and fmin + df).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The frequencies f_i = fmin + i·df (Hz).
    pub fn frequencies_hz(&self) -> Vec<f64> {
        (0..self.len())
            .map(|i| self.fmin_hz + i as f64 * self.df_hz)
            .collect()
    }
}

/// What to compute: where, on which rail, with how many rail modes, at which frequencies.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReceptanceSettings {
    /// The rail loaded and measured: 0 (right, y = −d_r) or 1 (left) [default: 0]. By the
    /// track's lateral symmetry the point receptance is the same on both.
    pub rail: usize,
    /// The rail point x (m from the rail's start) where the unit force acts and the
    /// displacement is taken [default: `None`, the middle of the middle bay,
    /// [`mid_bay_point`] with fraction 0.5] (`--x-m`).
    pub x_m: Option<f64>,
    /// Elastic rail modes N_mr per rail [default: `None`, the track's `rail_modes`]
    /// (`--rail-modes`).
    pub rail_modes: Option<usize>,
    /// The frequencies [default: 0 to 3000 Hz by 1 Hz].
    pub grid: FrequencyGrid,
}

impl ReceptanceSettings {
    /// The response point on `track` (the default resolved) after checking it lies on the rail.
    pub fn point_on(&self, track: &TrackSettings) -> Result<f64, SimError> {
        let x = self.x_m.unwrap_or_else(|| mid_bay_point(track, 0.5));
        check_point(track, self.rail, x)?;
        Ok(x)
    }

    /// The number of elastic rail modes on `track` (the override, or the track's count,
    /// [`TrackSettings::rail_mode_count`]).
    pub fn rail_modes_on(&self, track: &TrackSettings) -> Result<usize, SimError> {
        match self.rail_modes {
            Some(n) => Ok(n),
            None => track.rail_mode_count(),
        }
    }
}

/// The point `fraction` of a bay after the sleeper that starts the middle bay: bay
/// ⌊(N_s − 1)/2⌋ (0-based), so between sleepers 26 and 27 (1-based) of the benchmark's 50 bays,
/// and the middle one of an odd number of bays (m).
pub fn mid_bay_point(track: &TrackSettings, fraction: f64) -> f64 {
    let bays = track.sleepers - 1;
    track.sleeper_x_m(bays / 2) + fraction * track.sleeper_spacing_m
}

/// Check that `rail` exists and x lies on it (errors name `--x-m` and the allowed range).
pub fn check_point(track: &TrackSettings, rail: usize, x: f64) -> Result<(), SimError> {
    check_on_rail(rail, x, track.rail_length_m())
}

/// As [`check_point`] for a rail of length `len` (m).
pub(crate) fn check_on_rail(rail: usize, x: f64, len: f64) -> Result<(), SimError> {
    if rail > 1 {
        return Err(SimError::invalid(
            "rail",
            format!("{rail}; the track has rails 0 (right) and 1 (left)"),
        ));
    }
    if !(x >= 0.0 && x <= len) {
        return Err(SimError::invalid(
            "--x-m",
            format!("{x} m is off the rail; allowed 0 <= x <= {len} m (the rail length)"),
        ));
    }
    Ok(())
}

/// A receptance H(f) on a frequency grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Frf {
    /// Frequencies (Hz).
    pub f_hz: Vec<f64>,
    /// Receptance H (m/N): displacement per unit force in the same direction.
    pub h_m_per_n: Vec<c64>,
}

/// The header of `frf.csv` (SPEC §10).
pub const FRF_CSV_HEADER: &str = "f_hz,re_m_per_n,im_m_per_n,abs_m_per_n,phase_rad";

impl Frf {
    /// |H| (m/N) at every frequency.
    pub fn magnitude(&self) -> Vec<f64> {
        self.h_m_per_n.iter().map(|h| h.norm()).collect()
    }

    /// Grid spacing df (Hz) (the grid is uniform), 0 for a single frequency.
    pub fn df_hz(&self) -> f64 {
        match self.f_hz.as_slice() {
            [a, b, ..] => b - a,
            _ => 0.0,
        }
    }

    /// The local maxima of |H| (interior grid points higher than both neighbours), as
    /// (f (Hz), |H| (m/N)), ascending in f.
    pub fn peaks(&self) -> Vec<(f64, f64)> {
        let a = self.magnitude();
        (1..a.len().saturating_sub(1))
            .filter(|&i| a[i] > a[i - 1] && a[i] >= a[i + 1])
            .map(|i| (self.f_hz[i], a[i]))
            .collect()
    }

    /// The highest peak of |H| with f_lo ≤ f ≤ f_hi, if any.
    pub fn highest_peak_in(&self, f_lo: f64, f_hi: f64) -> Option<(f64, f64)> {
        self.peaks()
            .into_iter()
            .filter(|&(f, _)| f >= f_lo && f <= f_hi)
            .max_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// Write `path` as CSV with the header [`FRF_CSV_HEADER`]; the phase is arg H in (−π, π].
    pub fn write_csv(&self, path: &Path) -> Result<(), SimError> {
        let io = |e| SimError::io("writing", path, e);
        let file = std::fs::File::create(path).map_err(io)?;
        let mut w = std::io::BufWriter::new(file);
        writeln!(w, "{FRF_CSV_HEADER}").map_err(io)?;
        for (f, h) in self.f_hz.iter().zip(&self.h_m_per_n) {
            writeln!(w, "{f},{:e},{:e},{:e},{}", h.re, h.im, h.norm(), h.arg()).map_err(io)?;
        }
        w.flush().map_err(io)
    }
}

/// The linearised modal track of eqs. (11)–(15): the [`LinearTrack`] of a [`TrackSettings`]
/// (shared with the time-domain model) with its pads linear, and the static correction in
/// the exact frequency-domain form (the private `SeatResidual`, documented below).
#[derive(Clone, Debug)]
pub struct ModalTrack {
    track: LinearTrack,
    /// Linear railpad (k_p, c_p).
    pad: (f64, f64),
    /// The static correction of the truncated rail modes (`track.rail_static_correction`).
    residual: Option<SeatResidual>,
}

/// The truncated rail modes' static flexibility at the rail seats (module docs,
/// [`crate::model::residual_flexibility`]): the rail seat b_j moves by the modal φ(b_j)·q plus the
/// residual u = C_ss R + g F under the pad forces R and a force F at x (g_j = c_res(b_j, x)),
/// and x by c_res(x, x) F + gᵀR more. The residual modes respond quasi-statically, so u is a
/// massless coordinate between the pad and the modal rail: the pad force is R = C_ss⁻¹(u − gF)
/// and also k_p(χ_m − u) + c_p(χ̇_m − u̇), χ_m the modal compression. Hence
///
/// ```text
/// c_p u̇ = k_p (χ_m − u) + c_p χ̇_m − C_ss⁻¹ (u − g F),
/// w(x) = φ(x)·q + gᵀ C_ss⁻¹ u + (c_res(x, x) − gᵀ C_ss⁻¹ g) F,
/// ```
///
/// first-order states u, one per pad, beside eq. (15) (whose pads are replaced by them). In the
/// frequency domain this is the pad impedance z_p = k_p + iωc_p in series with the rail's
/// residual flexibility, Z̃ = (C_ss + I/z_p)⁻¹ ([`ModalTrack::direct_receptance`]). Undamped
/// pads (c_p = 0) make u algebraic: the pad springs become K̃ = (C_ss + I/k_p)⁻¹ in K, as in the
/// simulator ([`crate::model`]), which relieves the pad springs only — with the benchmark's
/// damping-dominated pads above ~500 Hz (ωc_p > k_p), relieving the dampers as well matters
/// here: the receptance takes the exact form.
#[derive(Clone, Debug)]
struct SeatResidual {
    /// The rail seats b_j (m).
    seats_x: Vec<f64>,
    /// C_ss (m/N), N_s × N_s, symmetric positive definite.
    c: Mat<f64>,
    /// How the pads meet C_ss (N/m): the relieved springs K̃ = (C_ss + I/k_p)⁻¹ for undamped
    /// pads, C_ss⁻¹ (the pad states' coupling) for damped ones.
    coupling: Mat<f64>,
    /// The linear pad (k_p, c_p).
    pad: (f64, f64),
}

impl SeatResidual {
    /// C_ss from the closed-form G minus the kept modes (`seat_phi`: φ_m(b_s), `[s * n_r + m]`).
    fn new(
        rail: &RailModes,
        seats_x: Vec<f64>,
        seat_phi: &[f64],
        pad: (f64, f64),
    ) -> Result<Self, SimError> {
        let ns = seats_x.len();
        let nr = rail.len();
        let inv_w2 = inverse_squares(rail.angular_frequencies());
        let kept = |i: usize, j: usize| -> f64 {
            let (a, b) = (
                &seat_phi[i * nr..(i + 1) * nr],
                &seat_phi[j * nr..(j + 1) * nr],
            );
            a.iter()
                .zip(b)
                .zip(&inv_w2)
                .map(|((p, q), w)| p * q * w)
                .sum()
        };
        let mut c = Mat::<f64>::zeros(ns, ns);
        for i in 0..ns {
            for j in 0..=i {
                let g = free_free_flexibility(rail, seats_x[i], seats_x[j]);
                let g_sym = free_free_flexibility(rail, seats_x[j], seats_x[i]);
                c[(i, j)] = 0.5 * (g + g_sym) - kept(i, j);
                c[(j, i)] = c[(i, j)];
            }
        }
        // Undamped pads: K̃, positive definite since C_ss is semi-definite.
        let shift = if pad.1 == 0.0 { 1.0 / pad.0 } else { 0.0 };
        let coupling = spd_inverse(&c, shift).ok_or_else(|| {
            SimError::numerical(
                Stage::RailStaticCorrection,
                NumericalFailure::Singular,
                format!(
                    "the residual flexibility of the rail modes left out beyond the {} kept is \
                     singular at the rail seats (below rounding); use fewer rail modes or set \
                     track.rail_static_correction = false",
                    rail.len()
                ),
            )
        })?;
        Ok(SeatResidual {
            seats_x,
            c,
            coupling,
            pad,
        })
    }

    /// c_res(x, ξ) = G(x, ξ) − Σ_kept φ_m(x) φ_m(ξ)/λ_m² (m/N) for every ξ of `xis`.
    fn residuals(rail: &RailModes, x: f64, xis: &[f64]) -> Vec<f64> {
        let inv_w2 = inverse_squares(rail.angular_frequencies());
        let phi_x: Vec<f64> = (0..rail.len()).map(|m| rail.displacement(m, x)).collect();
        xis.iter()
            .map(|&xi| {
                let kept: f64 = (0..rail.len())
                    .map(|m| phi_x[m] * rail.displacement(m, xi) * inv_w2[m])
                    .sum();
                free_free_flexibility(rail, x, xi) - kept
            })
            .collect()
    }

    /// c_res(x, x) (m/N).
    fn flexibility_at(&self, rail: &RailModes, x: f64) -> f64 {
        Self::residuals(rail, x, &[x])[0]
    }

    /// g (g_j = c_res(b_j, x)) and the direct compliance (m/N) at x: c_res(x, x) − gᵀ K g
    /// with K the pads' [`SeatResidual::coupling`] (K̃ or C_ss⁻¹).
    fn point(&self, rail: &RailModes, x: f64) -> (Vec<f64>, f64) {
        let g = Self::residuals(rail, x, &self.seats_x);
        let kg = &self.coupling * faer::col::ColRef::from_slice(&g);
        let stiffening: f64 = g.iter().zip(kg.iter()).map(|(a, b)| a * b).sum();
        (g, (self.flexibility_at(rail, x) - stiffening).max(0.0))
    }

    /// Z̃(ω) = (C_ss + I/z_p)⁻¹, z_p = k_p + iωc_p: a rail's pads in series with its residual
    /// flexibility (N/m).
    fn series_impedance(&self, omega: f64) -> Mat<c64> {
        let n = self.c.nrows();
        let zp_inv = c64::new(1.0, 0.0) / c64::new(self.pad.0, omega * self.pad.1);
        let a = Mat::<c64>::from_fn(n, n, |i, j| {
            c64::new(self.c[(i, j)], 0.0) + if i == j { zp_inv } else { c64::new(0.0, 0.0) }
        });
        a.partial_piv_lu().solve(Mat::<c64>::identity(n, n))
    }
}

/// (A + shift I)⁻¹ of a symmetric matrix by Cholesky, `None` if not positive definite.
fn spd_inverse(a: &Mat<f64>, shift: f64) -> Option<Mat<f64>> {
    let n = a.nrows();
    let s = Mat::<f64>::from_fn(n, n, |i, j| a[(i, j)] + if i == j { shift } else { 0.0 });
    let llt = s.llt(faer::Side::Lower).ok()?;
    Some(llt.solve(Mat::<f64>::identity(n, n)))
}

/// With the static correction: the seat kernel g of x and the direct compliance; else
/// (None, 0).
fn residual_at(res: Option<&SeatResidual>, rail: &RailModes, x: f64) -> (Option<Vec<f64>>, f64) {
    match res {
        Some(res) => {
            let (g, direct) = res.point(rail, x);
            (Some(g), direct)
        }
        None => (None, 0.0),
    }
}

/// 1/ω² per mode, 0 for the rigid-body modes (ω = 0).
fn inverse_squares(w: &[f64]) -> Vec<f64> {
    w.iter()
        .map(|&w| if w > 0.0 { 1.0 / (w * w) } else { 0.0 })
        .collect()
}

/// One uncoupled part of eq. (15): K and D, and how each rail's modal force enters it.
struct Block {
    k: Mat<f64>,
    d: Mat<f64>,
    rails: RailPlacement,
    /// With the static correction: the pads, which are then not in K and D (undamped pads:
    /// their relieved springs are in K).
    residual: Option<BlockResidual>,
}

/// A block's pads with the static correction ([`SeatResidual`]), in its unit basis: the units'
/// sleeper combinations P (orthonormal), Ĉ⁻¹ = Pᵀ C_ss⁻¹ P or K̂ = Pᵀ K̃ P, and the pads'
/// compression rows.
struct BlockResidual {
    /// `[group][unit]`: the unit's pad compression χ̂ = b_u · (block coordinates), sparse.
    rows: Vec<Vec<Vec<(usize, f64)>>>,
    /// Pᵀ K (units × N_s), K = K̃ (undamped pads) or C_ss⁻¹: maps a seat kernel g to K̂ ĝ.
    coupling_pt: Mat<f64>,
    /// P K̂ Pᵀ restricted to the units: K̂ (units × units).
    coupling: Mat<f64>,
    /// The pads (k_p, c_p); c_p = 0: quasi-static (K̃ in K), else the states u.
    pad: (f64, f64),
}

impl BlockResidual {
    /// (K̂ ĝ)_u for the seat kernel g.
    fn load(&self, g: &[f64]) -> Vec<f64> {
        let v = &self.coupling_pt * faer::col::ColRef::from_slice(g);
        v.iter().copied().collect()
    }

    /// The first-order pad states u: damped pads only.
    fn states(&self) -> usize {
        if self.pad.1 > 0.0 {
            self.rows.len() * self.rows[0].len()
        } else {
            0
        }
    }

    /// The group of rail r's pads (1 group after the lateral split).
    fn group(&self, r: usize) -> usize {
        if self.rows.len() == 1 {
            0
        } else {
            r
        }
    }
}

/// The force a unit force on rail r at x puts on the coordinates of a block of `n`, with the
/// static correction's share through the rows (the seat kernel g's load, weighted); and, for
/// damped pads, on the pad states (see [`SeatResidual`]).
fn block_input(
    rails: &RailPlacement,
    residual: Option<&BlockResidual>,
    n: usize,
    rail: &RailModes,
    r: usize,
    x: f64,
    g: Option<&[f64]>,
) -> (Vec<f64>, Vec<f64>) {
    let mut s = vec![0.0; n];
    for (i, v) in rails.input(rail, r, x) {
        s[i] += v;
    }
    let mut on_states = Vec::new();
    if let (Some(res), Some(g)) = (residual, g) {
        let load = res.load(g);
        let group = res.group(r);
        for (row, c) in res.rows[group].iter().zip(&load) {
            for &(i, b) in row {
                s[i] += rails.weight[r] * c * b;
            }
        }
        if res.states() > 0 {
            let units = res.rows[0].len();
            on_states = vec![0.0; res.states()];
            let w = rails.weight[r];
            for (u, c) in load.iter().enumerate() {
                on_states[group * units + u] = w * c;
            }
        }
    }
    (s, on_states)
}

/// Where the rails' modal coordinates sit in a block.
#[derive(Clone, Debug)]
struct RailPlacement {
    /// The rail modes (indices into [`RailModes`]) whose coordinates the block holds.
    modes: Vec<usize>,
    /// Where rail r's coordinates start in the block.
    offset: [usize; 2],
    /// Rail r's modal coordinate q_rm = weight · (the block's coordinate) + (other blocks').
    weight: [f64; 2],
}

impl RailPlacement {
    /// t_x of eq. (17) for a unit force on rail r at x, in the block's coordinates:
    /// (row, value) pairs.
    fn input(&self, rail: &RailModes, r: usize, x: f64) -> Vec<(usize, f64)> {
        self.modes
            .iter()
            .enumerate()
            .map(|(i, &m)| (self.offset[r] + i, self.weight[r] * rail.displacement(m, x)))
            .collect()
    }
}

/// A railpad in a [`Layout`]: χ = seat·q_unit − rail·q_group (q_group: the block's rail
/// coordinates of group `group`, q_unit: the sleeper unit's).
struct Pad {
    group: usize,
    rail: Vec<f64>,
    seat: Vec<f64>,
}

/// A sleeper unit of a [`Layout`]: a sleeper, or a symmetric or antisymmetric pair.
struct Unit {
    /// The unit as a combination of sleepers: (sleeper, coefficient), orthonormal.
    combo: Vec<(usize, f64)>,
    /// Its railpads, one per rail group.
    pads: Vec<Pad>,
}

/// The coordinates of a [`Block`]: `groups` sets of the rail modes `rail_modes` (1 after the
/// lateral split, 2 = both rails otherwise), then per sleeper unit (a sleeper, or a
/// symmetric or antisymmetric pair of sleepers after the longitudinal split) the sleeper
/// modes `sleeper_modes`, with each unit's railpads.
struct Layout {
    rails: RailPlacement,
    groups: usize,
    sleeper_modes: Vec<usize>,
    units: Vec<Unit>,
}

/// The classes of a split: +1 and −1, or one class (`None`: no split) if `parities` is `None`.
fn classes(parities: &Option<Vec<f64>>) -> Vec<Option<f64>> {
    match parities {
        Some(_) => vec![Some(1.0), Some(-1.0)],
        None => vec![None],
    }
}

/// The indices whose parity is `class` (all if there is no split).
fn members(parities: &Option<Vec<f64>>, count: usize, class: Option<f64>) -> Vec<usize> {
    match (parities, class) {
        (Some(p), Some(c)) => (0..count).filter(|&i| p[i] == c).collect(),
        _ => (0..count).collect(),
    }
}

impl ModalTrack {
    /// The modal track of `track` with `rail_modes` elastic modes per rail (the track's
    /// `rail_modes` is replaced). Fails on invalid settings and when [`RailModes::new`] cannot
    /// provide the modes (its message names the limit).
    pub fn new(track: &TrackSettings, rail_modes: usize) -> Result<Self, SimError> {
        let mut t = track.clone();
        t.rail_modes = rail_modes.into();
        let track = LinearTrack::new(&t)?;
        let pad = track.pad_coefficients();
        let residual = if t.rail_static_correction {
            Some(SeatResidual::new(
                &track.rail,
                track.seat_x.clone(),
                &track.seat_phi,
                pad,
            )?)
        } else {
            None
        };
        Ok(ModalTrack {
            track,
            pad,
            residual,
        })
    }

    /// The rail modes.
    pub fn rail_modes(&self) -> &RailModes {
        &self.track.rail
    }

    /// The linear track this receptance is of.
    pub fn linear_track(&self) -> &LinearTrack {
        &self.track
    }

    /// Modal coordinates of eq. (15): 2 × rail modes + N_s × sleeper modes.
    pub fn dof_count(&self) -> usize {
        self.track.dof_count()
    }

    /// The layouts of the uncoupled problems: split by the lateral and the longitudinal
    /// symmetry where every mode has a parity (module docs), or the whole system.
    fn layouts(&self) -> Vec<Layout> {
        let (lateral, longitudinal) = (self.track.sleeper_parities(), self.track.rail_parities());
        let mut out = Vec::new();
        for lat in classes(&lateral) {
            for lon in classes(&longitudinal) {
                let rail_modes = members(&longitudinal, self.track.rail.len(), lon);
                let sleeper_modes = members(&lateral, self.track.sleeper_omega2.len(), lat);
                out.push(self.layout(rail_modes, sleeper_modes, lat, lon));
            }
        }
        out
    }

    /// The whole system as one block: rails 0 and 1, then every sleeper's modes.
    fn whole_layout(&self) -> Layout {
        let (nr, ns) = (self.track.rail.len(), self.track.sleeper_omega2.len());
        self.layout((0..nr).collect(), (0..ns).collect(), None, None)
    }

    /// The layout of one class: lateral class `lat` (+1: q_+ with the symmetric sleeper
    /// modes, −1: q_−, `None`: both rails) and longitudinal class `lon` (+1: the symmetric
    /// rail modes with the pairs q_s + q_{N−1−s} (and the middle sleeper), −1: the
    /// antisymmetric ones with q_s − q_{N−1−s}, `None`: every sleeper on its own).
    fn layout(
        &self,
        rail_modes: Vec<usize>,
        sleeper_modes: Vec<usize>,
        lat: Option<f64>,
        lon: Option<f64>,
    ) -> Layout {
        let nr = self.track.rail.len();
        // Seat displacement per unit sleeper coordinate under each rail group.
        let seats: Vec<Vec<f64>> = match lat {
            Some(_) => vec![sleeper_modes
                .iter()
                .map(|&n| SQRT_2 * self.track.seat_psi_of(0)[n])
                .collect()],
            None => (0..2)
                .map(|r| {
                    sleeper_modes
                        .iter()
                        .map(|&n| self.track.seat_psi_of(r)[n])
                        .collect()
                })
                .collect(),
        };
        // Each unit as a combination of sleepers; its first sleeper's seat values are used,
        // the rail shapes scaled by 1/(its coefficient) (√2 for a pair).
        let n_s = self.track.sleeper_count();
        let units: Vec<Vec<(usize, f64)>> = match lon {
            None => (0..n_s).map(|s| vec![(s, 1.0)]).collect(),
            Some(e) => {
                let pair = |s: usize| vec![(s, 1.0 / SQRT_2), (n_s - 1 - s, e / SQRT_2)];
                let mut u: Vec<_> = (0..n_s / 2).map(pair).collect();
                if e > 0.0 && n_s % 2 == 1 {
                    u.push(vec![(n_s / 2, 1.0)]);
                }
                u
            }
        };
        let units = units
            .into_iter()
            .map(|combo| {
                let (s, coefficient) = combo[0];
                let factor = 1.0 / coefficient;
                let rail: Vec<f64> = rail_modes
                    .iter()
                    .map(|&m| factor * self.track.seat_phi[s * nr + m])
                    .collect();
                let pads = (0..seats.len())
                    .map(|g| Pad {
                        group: g,
                        rail: rail.clone(),
                        seat: seats[g].clone(),
                    })
                    .collect();
                Unit { combo, pads }
            })
            .collect();
        let nb = rail_modes.len();
        let (offset, weight) = match lat {
            Some(p) => ([0, 0], [1.0 / SQRT_2, p / SQRT_2]),
            None => ([0, nb], [1.0, 1.0]),
        };
        Layout {
            rails: RailPlacement {
                modes: rail_modes,
                offset,
                weight,
            },
            groups: seats.len(),
            sleeper_modes,
            units,
        }
    }

    /// K = k + TᵀK_pT and D = d + TᵀD_pT of eq. (15) in the coordinates of `layout`; with the
    /// static correction ([`SeatResidual`]) the pads are left out of K and D and described by
    /// a [`BlockResidual`], and undamped pads put their relieved springs in K.
    fn block(&self, layout: Layout) -> Block {
        let (nb, nm) = (layout.rails.modes.len(), layout.sleeper_modes.len());
        let sleeper0 = layout.groups * nb;
        let n = sleeper0 + layout.units.len() * nm;
        let mut k = Mat::<f64>::zeros(n, n);
        let mut d = Mat::<f64>::zeros(n, n);
        for g in 0..layout.groups {
            for (i, &m) in layout.rails.modes.iter().enumerate() {
                k[(g * nb + i, g * nb + i)] = self.track.rail_omega2[m];
                d[(g * nb + i, g * nb + i)] = self.track.rail_c[m];
            }
        }
        let (kp, cp) = self.pad;
        // rows[g][u]: the compression of unit u's pad under rail group g.
        let mut rows = vec![Vec::with_capacity(layout.units.len()); layout.groups];
        for (u, unit) in layout.units.iter().enumerate() {
            let o = sleeper0 + u * nm;
            for (j, &mode) in layout.sleeper_modes.iter().enumerate() {
                k[(o + j, o + j)] = self.track.sleeper_omega2[mode];
                d[(o + j, o + j)] = self.track.sleeper_c[mode];
            }
            for pad in &unit.pads {
                let g0 = pad.group * nb;
                let mut t: Vec<(usize, f64)> = Vec::with_capacity(nb + nm);
                t.extend(pad.rail.iter().enumerate().map(|(i, &p)| (g0 + i, -p)));
                t.extend(pad.seat.iter().enumerate().map(|(j, &v)| (o + j, v)));
                if self.residual.is_none() {
                    add_outer(&mut k, &t, kp);
                    add_outer(&mut d, &t, cp);
                }
                rows[pad.group].push(t);
            }
        }
        let residual = self.residual.as_ref().map(|res| {
            let combos: Vec<&[(usize, f64)]> =
                layout.units.iter().map(|u| u.combo.as_slice()).collect();
            let coupling_pt = unit_coupling(&res.coupling, &combos);
            let coupling = Mat::<f64>::from_fn(combos.len(), combos.len(), |u, v| {
                combos[v]
                    .iter()
                    .map(|&(j, b)| b * coupling_pt[(u, j)])
                    .sum()
            });
            if res.pad.1 == 0.0 {
                for group in &rows {
                    add_coupled(&mut k, group, &coupling);
                }
            }
            BlockResidual {
                rows,
                coupling_pt,
                coupling,
                pad: res.pad,
            }
        });
        Block {
            k,
            d,
            rails: layout.rails,
            residual,
        }
    }

    /// Diagonalise eq. (15) in first-order form (module docs): the poles and what is needed
    /// for the residues at any rail point.
    pub fn decompose(&self) -> Result<TrackModes, SimError> {
        let blocks = self
            .layouts()
            .into_iter()
            .map(|l| BlockModes::new(self.block(l)))
            .collect::<Result<_, _>>()?;
        Ok(TrackModes {
            rail: self.track.rail.clone(),
            blocks,
            residual: self.residual.clone(),
        })
    }

    /// The receptance at rail `rail`, point `x` (m) and angular frequency `omega` (rad/s) by the
    /// direct solve of eq. (16) on the whole system (a dense complex LU: for checks). With the
    /// static correction the pads enter as the impedance z_p = k_p + iωc_p in series with the
    /// residual flexibility, Z̃ = (C_ss + I/z_p)⁻¹ on each rail's seats (module docs, the static correction):
    /// K(ω) += Bᵀ Z̃ B, the input and output t + BᵀZ̃g, and c_res(x, x) − gᵀZ̃g.
    pub fn direct_receptance(&self, rail: usize, x: f64, omega: f64) -> Result<c64, SimError> {
        self.check_point(rail, x)?;
        let b = self.block(self.whole_layout());
        let n = b.k.nrows();
        let mut z = Mat::<c64>::from_fn(n, n, |i, j| {
            let m = if i == j { omega * omega } else { 0.0 };
            c64::new(b.k[(i, j)] - m, omega * b.d[(i, j)])
        });
        let (t, _) = block_input(&b.rails, None, n, &self.track.rail, rail, x, None);
        let mut s: Vec<c64> = t.iter().map(|&v| c64::new(v, 0.0)).collect();
        let mut direct = c64::new(0.0, 0.0);
        if let (Some(res), Some(br)) = (&self.residual, &b.residual) {
            let (g, _) = res.point(&self.track.rail, x);
            let zt = res.series_impedance(omega);
            if res.pad.1 > 0.0 {
                for rows in &br.rows {
                    for (u, tu) in rows.iter().enumerate() {
                        for (v, tv) in rows.iter().enumerate() {
                            for &(i, a) in tu {
                                for &(j, bb) in tv {
                                    z[(i, j)] += zt[(u, v)] * (a * bb);
                                }
                            }
                        }
                    }
                }
            }
            let zg: Vec<c64> = (0..g.len())
                .map(|u| (0..g.len()).map(|v| zt[(u, v)] * g[v]).sum())
                .collect();
            for (row, c) in br.rows[rail].iter().zip(&zg) {
                for &(i, a) in row {
                    s[i] += *c * a;
                }
            }
            let gzg: c64 = g.iter().zip(&zg).map(|(a, b)| *b * *a).sum();
            direct = c64::new(res.flexibility_at(&self.track.rail, x), 0.0) - gzg;
        }
        let rhs = Mat::<c64>::from_fn(n, 1, |i, _| s[i]);
        let h = z.partial_piv_lu().solve(rhs);
        Ok(s.iter()
            .enumerate()
            .map(|(i, &v)| h[(i, 0)] * v)
            .sum::<c64>()
            + direct)
    }

    fn check_point(&self, rail: usize, x: f64) -> Result<(), SimError> {
        check_on_rail(rail, x, self.track.rail.length())
    }
}

/// The real vector `t` as a complex column.
fn column(t: &[f64]) -> Mat<c64> {
    Mat::<c64>::from_fn(t.len(), 1, |i, _| c64::new(t[i], 0.0))
}

/// K̂ Pᵀ = Pᵀ K̃ (units × N_s): row u is Σ_i P_iu K̃_i·, P's columns the units' combinations.
fn unit_coupling(relieved: &Mat<f64>, combos: &[&[(usize, f64)]]) -> Mat<f64> {
    let ns = relieved.ncols();
    Mat::<f64>::from_fn(combos.len(), ns, |u, j| {
        combos[u].iter().map(|&(i, a)| a * relieved[(i, j)]).sum()
    })
}

/// M += Σ_uv K̂_uv t_u t_vᵀ for the sparse rows t_u.
fn add_coupled(m: &mut Mat<f64>, rows: &[Vec<(usize, f64)>], khat: &Mat<f64>) {
    for (u, tu) in rows.iter().enumerate() {
        for (v, tv) in rows.iter().enumerate() {
            let w = khat[(u, v)];
            for &(i, a) in tu {
                for &(j, b) in tv {
                    m[(i, j)] += w * a * b;
                }
            }
        }
    }
}

/// M += w t tᵀ for a sparse t.
fn add_outer(m: &mut Mat<f64>, t: &[(usize, f64)], w: f64) {
    for &(i, a) in t {
        for &(j, b) in t {
            m[(i, j)] += w * a * b;
        }
    }
}

/// One block's first-order eigen-decomposition A = V Λ V⁻¹ (module docs).
struct BlockModes {
    poles: Vec<c64>,
    v: Mat<c64>,
    lu: PartialPivLu<c64>,
    scale: f64,
    /// Scale σ of the pad states: the state is σ u (balances A's blocks).
    state_scale: f64,
    /// Second-order coordinates n (the first-order state is 2n + pad states).
    n: usize,
    rails: RailPlacement,
    residual: Option<BlockResidual>,
}

impl BlockModes {
    fn new(b: Block) -> Result<Self, SimError> {
        let n = b.k.nrows();
        let kmax = (0..n).fold(0.0f64, |m, i| m.max(b.k[(i, i)]));
        let s = kmax.sqrt().max(1.0);
        let m = b.residual.as_ref().map_or(0, BlockResidual::states);
        let mut a = Mat::<f64>::zeros(2 * n + m, 2 * n + m);
        for i in 0..n {
            a[(i, n + i)] = s;
            for j in 0..n {
                a[(n + i, j)] = -b.k[(i, j)] / s;
                a[(n + i, n + j)] = -b.d[(i, j)];
            }
        }
        let mut sigma = 1.0;
        if let Some(res) = b.residual.as_ref().filter(|_| m > 0) {
            sigma = pad_states(&mut a, res, n, s);
        }
        let eig = a.eigen().map_err(|e| {
            SimError::numerical(
                Stage::ModalReceptance,
                NumericalFailure::NotConverged {
                    iterations: None,
                    residual: None,
                },
                format!("the eigen-solver did not converge ({e:?}) on the {n}-coordinate track"),
            )
        })?;
        let poles: Vec<c64> = eig.S().column_vector().iter().copied().collect();
        let v = eig.U().to_owned();
        let lu = v.partial_piv_lu();
        Ok(BlockModes {
            poles,
            v,
            lu,
            scale: s,
            state_scale: sigma,
            n,
            rails: b.rails,
            residual: b.residual,
        })
    }

    fn dim(&self) -> usize {
        self.n
    }

    /// Residues c_k b_k of the unit force and the displacement at x of rail r (`g`: the
    /// seat kernel of x with the static correction). Damped pads: the force enters through
    /// t + BᵀĈ⁻¹ĝ and the pad states, the displacement is read from t·q and ĝᵀĈ⁻¹u
    /// ([`SeatResidual`]); otherwise both are the one input vector.
    fn residues(&self, rail: &RailModes, r: usize, x: f64, g: Option<&[f64]>) -> Vec<c64> {
        let n = self.n;
        let res = self.residual.as_ref();
        let (t, on_states) = block_input(&self.rails, res, n, rail, r, x, g);
        let sigma = self.state_scale;
        let damped = !on_states.is_empty();
        // Input [0; t; σ Ĉ⁻¹ĝ / c_p].
        let mut z = vec![0.0; n];
        z.extend_from_slice(&t);
        if damped {
            let cp = res.expect("pad states").pad.1;
            z.extend(on_states.iter().map(|v| sigma * v / cp));
        }
        let b = self.lu.solve(column(&z));
        // Output [t_x/s; 0; Ĉ⁻¹ĝ/σ] (damped) or [t/s; 0].
        let mut out: Vec<(usize, f64)> = Vec::new();
        if damped {
            let (tx, _) = block_input(&self.rails, None, n, rail, r, x, None);
            out.extend(nonzero(&tx, 0, 1.0 / self.scale));
            out.extend(nonzero(&on_states, 2 * n, 1.0 / sigma));
        } else {
            out.extend(nonzero(&t, 0, 1.0 / self.scale));
        }
        (0..self.v.ncols())
            .map(|k| {
                let c: c64 = out.iter().map(|&(i, v)| self.v[(i, k)] * v).sum();
                c * b[(k, 0)]
            })
            .collect()
    }
}

/// The non-zero entries of `v` as (row0 + i, scale · v_i).
fn nonzero(v: &[f64], row0: usize, scale: f64) -> impl Iterator<Item = (usize, f64)> + '_ {
    v.iter()
        .enumerate()
        .filter(|(_, x)| **x != 0.0)
        .map(move |(i, &x)| (row0 + i, scale * x))
}

/// Fill the rows and columns of the pad states w = σu of [`SeatResidual`] into the
/// first-order matrix `a` (state [s q; q̇; w], n coordinates, scale s) and return σ:
///
/// ```text
/// q̈ ∋ −Σ_u b_u (Ĉ⁻¹u)_u,   c_p u̇ = k_p (b·q − u) + c_p b·q̇ − Ĉ⁻¹ u   (per rail group).
/// ```
///
/// σ = √(max Ĉ⁻¹_uu) balances the coupling blocks (−BᵀĈ⁻¹/σ against σB).
fn pad_states(a: &mut Mat<f64>, res: &BlockResidual, n: usize, s: f64) -> f64 {
    let (kp, cp) = res.pad;
    let units = res.rows[0].len();
    let cmax = (0..units).fold(0.0f64, |m, u| m.max(res.coupling[(u, u)]));
    let sigma = cmax.sqrt().max(1.0);
    for (g, rows) in res.rows.iter().enumerate() {
        let w0 = 2 * n + g * units;
        for (u, tu) in rows.iter().enumerate() {
            for &(i, b) in tu {
                a[(w0 + u, i)] += sigma * kp / cp * b / s;
                a[(w0 + u, n + i)] += sigma * b;
                for v in 0..units {
                    a[(n + i, w0 + v)] -= b * res.coupling[(u, v)] / sigma;
                }
            }
            a[(w0 + u, w0 + u)] -= kp / cp;
            for v in 0..units {
                a[(w0 + u, w0 + v)] -= res.coupling[(u, v)] / cp;
            }
        }
    }
    sigma
}

/// The diagonalised modal track: poles of eq. (15) and, per rail point, the residues.
pub struct TrackModes {
    rail: std::sync::Arc<RailModes>,
    blocks: Vec<BlockModes>,
    residual: Option<SeatResidual>,
}

impl TrackModes {
    /// All poles λ_k (rad/s; Re λ < 0, conjugate pairs) of the track's first-order system.
    pub fn poles(&self) -> Vec<c64> {
        self.blocks
            .iter()
            .flat_map(|b| b.poles.iter().copied())
            .collect()
    }

    /// Sizes (coordinates) of the uncoupled problems solved (module docs, lateral symmetry).
    pub fn block_sizes(&self) -> Vec<usize> {
        self.blocks.iter().map(BlockModes::dim).collect()
    }

    /// The point receptance at x (m) of rail `rail` in pole–residue form.
    pub fn point_receptance(&self, rail: usize, x: f64) -> Result<PoleResidue, SimError> {
        check_on_rail(rail, x, self.rail.length())?;
        let (g, direct_m_per_n) = residual_at(self.residual.as_ref(), &self.rail, x);
        let mut poles = Vec::new();
        let mut residues = Vec::new();
        for b in &self.blocks {
            poles.extend_from_slice(&b.poles);
            residues.extend(b.residues(&self.rail, rail, x, g.as_deref()));
        }
        Ok(PoleResidue {
            poles,
            residues,
            direct_m_per_n,
        })
    }
}

/// H(ω) = Σ_k r_k / (iω − λ_k): a receptance in pole–residue form.
#[derive(Clone, Debug, PartialEq)]
pub struct PoleResidue {
    /// Poles λ_k (rad/s).
    pub poles: Vec<c64>,
    /// Residues r_k (m/(N s)).
    pub residues: Vec<c64>,
    /// A frequency-independent term (m/N): the static correction's compliance c_eff at the
    /// point (0 without it).
    pub direct_m_per_n: f64,
}

impl PoleResidue {
    /// H at angular frequency ω (rad/s), m/N.
    pub fn at_omega(&self, omega: f64) -> c64 {
        let s = c64::new(0.0, omega);
        self.poles
            .iter()
            .zip(&self.residues)
            .map(|(&l, &r)| r / (s - l))
            .sum::<c64>()
            + self.direct_m_per_n
    }

    /// H at frequency f (Hz).
    pub fn at_hz(&self, f_hz: f64) -> c64 {
        self.at_omega(2.0 * std::f64::consts::PI * f_hz)
    }

    /// H on `grid`.
    pub fn sweep(&self, grid: &FrequencyGrid) -> Frf {
        let f_hz = grid.frequencies_hz();
        let h_m_per_n = f_hz.iter().map(|&f| self.at_hz(f)).collect();
        Frf { f_hz, h_m_per_n }
    }
}

/// The modal receptance of `track` as `settings` ask (the whole of this module in one call).
pub fn modal_receptance(
    track: &TrackSettings,
    settings: &ReceptanceSettings,
) -> Result<Frf, SimError> {
    modal_receptance_with_modes(track, settings).map(|(frf, _)| frf)
}

/// [`modal_receptance`], and the modes it took in words
/// ([`TrackSettings::describe_built_modes`]): a caption from the receptance's own modes, with
/// no second Wittrick–Williams count and no second set of rail modes.
pub fn modal_receptance_with_modes(
    track: &TrackSettings,
    settings: &ReceptanceSettings,
) -> Result<(Frf, String), SimError> {
    settings.grid.validate()?;
    let x = settings.point_on(track)?;
    let modal = ModalTrack::new(track, settings.rail_modes_on(track)?)?;
    let built = modal.linear_track();
    let words = track.describe_built_modes(built.rail_modes(), built.sleeper_modes());
    let modes = modal.decompose()?;
    let frf = modes
        .point_receptance(settings.rail, x)?
        .sweep(&settings.grid);
    Ok((frf, words))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::harmonic::fe_receptance;
    use crate::frf::truncation::criterion_pct;
    use std::f64::consts::PI;

    fn benchmark() -> TrackSettings {
        TrackSettings::default()
    }

    fn grid(fmax_hz: f64, df_hz: f64) -> FrequencyGrid {
        FrequencyGrid {
            fmin_hz: 0.0,
            fmax_hz,
            df_hz,
        }
    }

    /// Modal (`modes` rail modes) and FE (16 elements per bay) receptances of `t` at the
    /// middle of the middle bay on `g`.
    fn modal_and_fe(t: &TrackSettings, modes: usize, g: &FrequencyGrid) -> (Frf, Frf) {
        let s = ReceptanceSettings {
            rail_modes: Some(modes),
            grid: g.clone(),
            ..ReceptanceSettings::default()
        };
        let fe = fe_receptance(t, &s, crate::run::scenario::DEFAULT_ELEMENTS_PER_BAY, || {});
        (modal_receptance(t, &s).unwrap(), fe.unwrap())
    }

    /// Criterion (18) of `a` against `b` on [0, fmax].
    fn criterion_to(a: &Frf, b: &Frf, fmax: f64) -> f64 {
        let n = (fmax / b.df_hz() + 1e-9) as usize + 1;
        criterion_pct(&a.h_m_per_n[..n], &b.h_m_per_n[..n], b.df_hz()).unwrap()
    }

    /// The pole–residue form (split four ways by the track's symmetries) agrees with the direct
    /// solve of eq. (16) on the whole system within 1e-8 relative: both rails, frequencies
    /// from 0 to 2.95 kHz, points mid-bay off the centre, over a sleeper, near and at the
    /// rail's end.
    #[test]
    fn pole_residue_form_matches_the_direct_solve() {
        let t = benchmark();
        let mt = ModalTrack::new(&t, t.rail_mode_count().unwrap()).unwrap();
        let start = std::time::Instant::now();
        let modes = mt.decompose().unwrap();
        println!(
            "{} coordinates; eigen-decomposition of the blocks {:?}: {:.3} s",
            mt.dof_count(),
            modes.block_sizes(),
            start.elapsed().as_secs_f64()
        );
        assert_eq!(modes.block_sizes().iter().sum::<usize>(), mt.dof_count());
        // Two per coordinate, and one per pad with the static correction's damped pads.
        assert_eq!(modes.poles().len(), 2 * mt.dof_count() + 2 * t.sleepers);
        assert!(
            modes.poles().iter().all(|l| l.re < 0.0),
            "every pole damped"
        );
        for (rail, x) in [
            (0, mid_bay_point(&t, 0.5)),
            (1, t.sleeper_x_m(20)),
            (0, 0.41),
            (1, 0.0),
        ] {
            let pr = modes.point_receptance(rail, x).unwrap();
            for f in [0.0, 37.0, 250.0, 1003.5, 2950.0] {
                let w = 2.0 * PI * f;
                let (h, d) = (pr.at_omega(w), mt.direct_receptance(rail, x, w).unwrap());
                let rel = (h - d).norm() / d.norm();
                println!("rail {rail}, x = {x} m, {f} Hz: H = {h:.6e}, direct {d:.6e}, {rel:.1e}");
                assert!(
                    rel < 1e-8,
                    "rail {rail}, x {x}, {f} Hz: {h} vs {d} ({rel:e})"
                );
            }
        }
    }

    /// Errors name the flag and the allowed range.
    #[test]
    fn bad_grids_and_points_are_refused_naming_the_flag() {
        let t = benchmark();
        let bad = |g: FrequencyGrid| g.validate().unwrap_err().to_string();
        let e = bad(grid(0.0, 1.0));
        assert!(e.contains("--fmax-hz") && e.contains("fmin"), "{e}");
        let e = bad(FrequencyGrid {
            fmin_hz: -1.0,
            ..grid(10.0, 1.0)
        });
        assert!(e.contains("--fmin-hz"), "{e}");
        let e = bad(grid(10.0, 0.0));
        assert!(e.contains("--df-hz") && e.contains("10"), "{e}");
        let e = bad(grid(1e6, 1e-4));
        assert!(e.contains("--df-hz") && e.contains("at most"), "{e}");
        for x in [-0.1, 32.6, f64::NAN] {
            let s = ReceptanceSettings {
                x_m: Some(x),
                ..ReceptanceSettings::default()
            };
            let e = modal_receptance(&t, &s).unwrap_err().to_string();
            assert!(e.contains("--x-m") && e.contains("32.5"), "{e}");
        }
        let s = ReceptanceSettings {
            rail_modes: Some(5000),
            ..ReceptanceSettings::default()
        };
        let e = modal_receptance(&t, &s).unwrap_err().to_string();
        assert!(e.contains("--rail-modes"), "{e}");
    }

    /// The grid, the peaks and the CSV (header, one row per frequency, |H| and phase).
    #[test]
    fn grid_peaks_and_csv() {
        let g = FrequencyGrid {
            fmin_hz: 10.0,
            fmax_hz: 20.0,
            df_hz: 2.5,
        };
        assert_eq!(g.frequencies_hz(), vec![10.0, 12.5, 15.0, 17.5, 20.0]);
        let h = [1.0, 3.0, 2.0, 2.0, 5.0].map(|v| c64::new(0.0, -v));
        let frf = Frf {
            f_hz: g.frequencies_hz(),
            h_m_per_n: h.to_vec(),
        };
        assert_eq!(frf.peaks(), vec![(12.5, 3.0)]);
        assert_eq!(frf.highest_peak_in(0.0, 11.0), None);
        let dir = tables::test_support::TempDir::new("frf-csv");
        let path = dir.path().join("frf.csv");
        frf.write_csv(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], FRF_CSV_HEADER);
        assert_eq!(lines.len(), 6);
        let row: Vec<f64> = lines[2].split(',').map(|v| v.parse().unwrap()).collect();
        assert_eq!(row[..4], [12.5, 0.0, -3.0, 3.0]);
        assert!((row[4] + 0.5 * PI).abs() < 1e-15);
    }

    /// With a shear-stiff rail (κ × 10⁴) the modal series converges fast (bending only) and
    /// the modal receptance (174 rail modes, to 10.2 kHz) meets criterion (18) against the
    /// FE's over 0–3 kHz: < 2 % (measured 1.26 % on a 5 Hz grid; 8.3 % with 90 modes, 0.35 %
    /// with 250). The two independent implementations agree where truncation does not
    /// interfere. 10 Hz grid.
    #[test]
    fn modal_and_fe_agree_for_a_shear_stiff_rail() {
        let mut t = benchmark();
        t.rail.shear_coefficient *= 1e4;
        let (modal, fe) = modal_and_fe(&t, 174, &grid(3000.0, 10.0));
        let c = criterion_to(&modal, &fe, 3000.0);
        println!("shear-stiff rail, 174 modes: criterion (18) 0-3 kHz {c:.3} %");
        assert!(c < 2.0, "{c} %");
    }

    /// The paper's plain modal receptance (`rail_static_correction = false`) on the benchmark
    /// track, mid-bay in the middle: criterion (18) against the FE's (16 elements per bay)
    /// with 90, 120 and 174 rail modes over 0–1, 0–2 and 0–3 kHz, and the static limit H(0).
    /// Measured (5 Hz grid):
    ///
    /// | rail modes (top mode) | 0–1 kHz | 0–2 kHz | 0–3 kHz | H(0) modal − FE |
    /// | --- | --- | --- | --- | --- |
    /// | 90 (2.13 kHz) | 5.8 % | 20.4 % | 66.0 % | −3.93 % |
    /// | 120 (3.04 kHz) | 2.6 % | 16.5 % | 50.3 % | −1.71 % |
    /// | 174 (4.63 kHz) | 1.9 % | 11.1 % | 24.1 % | −1.15 % |
    ///
    /// Too stiff at 0 Hz and too flexible above ~1 kHz: the truncated modes' static (mainly
    /// shear) flexibility, whose modal series converges like 1/N, is missing (see
    /// [`static_correction_fits_fe_to_2_khz_with_90_modes`] for the corrected receptance).
    /// Asserted: the criterion falls with the modes in every band and the modal H(0) is below
    /// the FE's (stiffer) by a shrinking amount. 20 Hz grid.
    #[test]
    fn plain_modal_converges_to_fe_as_rail_modes_are_added() {
        let mut t = benchmark();
        t.rail_static_correction = false;
        let g = grid(3000.0, 20.0);
        let mut last = [f64::INFINITY; 4];
        for modes in [90, 120, 174] {
            let (modal, fe) = modal_and_fe(&t, modes, &g);
            let c = [1000.0, 2000.0, 3000.0].map(|f| criterion_to(&modal, &fe, f));
            let h0 = modal.h_m_per_n[0].re / fe.h_m_per_n[0].re - 1.0;
            println!(
                "plain modal, {modes} rail modes: criterion (18) 0-1 kHz {:.2} %, 0-2 kHz \
                 {:.2} %, 0-3 kHz {:.2} %; H(0) modal {:.5e} m/N, FE {:.5e} m/N ({:+.2} %)",
                c[0],
                c[1],
                c[2],
                modal.h_m_per_n[0].re,
                fe.h_m_per_n[0].re,
                100.0 * h0
            );
            assert!(h0 < 0.0, "modal H(0) stiffer than FE");
            let now = [c[0], c[1], c[2], -h0];
            for k in 0..4 {
                assert!(now[k] < last[k], "{modes} modes: {now:?} vs {last:?}");
            }
            last = now;
        }
    }

    /// With the static correction ([`SeatResidual`], the default) the benchmark's 90 rail
    /// modes fit the FE receptance (16 elements per bay, converged there: 0.54 % from 64)
    /// over 0–2 kHz: criterion (18) < 2 % (measured 0.91 % on this 20 Hz grid, 0.94 % on
    /// 1 Hz against 128 elements per bay; plain modal 20.4 %), and H(0) equals the FE's
    /// within 0.1 % (measured −0.04 %; plain −3.93 %). Over 0–3 kHz they cannot: the 90th
    /// mode of the 32.5 m rail is at 2.13 kHz (37 %; see
    /// [`spec_modal_vs_fe_below_2_pct_over_3_khz`]).
    #[test]
    fn static_correction_fits_fe_to_2_khz_with_90_modes() {
        let t = benchmark();
        assert!(t.rail_static_correction, "the default");
        let (modal, fe) = modal_and_fe(&t, t.rail_mode_count().unwrap(), &grid(2000.0, 20.0));
        let c = criterion_to(&modal, &fe, 2000.0);
        let h0 = modal.h_m_per_n[0].re / fe.h_m_per_n[0].re - 1.0;
        println!(
            "static correction, 90 rail modes: criterion (18) 0-2 kHz {c:.2} %; H(0) {:+.3} %",
            100.0 * h0
        );
        assert!(c < 2.0, "{c} %");
        assert!(h0.abs() < 1e-3, "H(0) {h0:e}");
    }

    /// SPEC §7 "modal FRF vs FE FRF, 0–3 kHz: criterion (18) below 2 % with enough modes", on
    /// the benchmark track (51 sleepers, 32.5 m), mid-bay in the middle, with the static
    /// correction, **at the defaults**: every rail and sleeper mode up to 6 kHz (266 rail modes,
    /// the second spectrum included; 8 sleeper modes) against the FE with 64 elements per bay.
    /// Measured: see `docs/validation-tests.md`, the receptance table. Earlier, with 240 rail
    /// modes (to 5.5 kHz): 0.93 % on this 5 Hz grid; on 1 Hz against 128
    /// elements per bay (converged: 64 differ by 0.37 %) 1.12 %, with 200 modes 2.11 %, 174
    /// 2.24 %, 90 37.9 % (their top mode is 2.13 kHz). The FE needs the fine mesh: the
    /// anti-resonance at 2.42 kHz moves with it (16 elements per bay differ from 64 by 7.8 %
    /// in this criterion, 32 by 1.5 %; `cargo test --release -p sim-core --lib receptance --
    /// --ignored` for the study).
    #[test]
    fn spec_modal_vs_fe_below_2_pct_over_3_khz() {
        let t = TrackSettings::default();
        let s = ReceptanceSettings {
            grid: grid(3000.0, 5.0),
            ..ReceptanceSettings::default()
        };
        let fe = fe_receptance(&t, &s, 64, || {}).unwrap();
        let modal = modal_receptance(&t, &s).unwrap();
        let c = criterion_to(&modal, &fe, 3000.0);
        println!(
            "defaults ({}) vs FE 64 elements per bay, 0-3 kHz, 5 Hz grid: {c:.3} %",
            t.describe_modes().unwrap()
        );
        assert!(c < 2.0, "{c} %");
    }

    /// The study behind [`spec_modal_vs_fe_below_2_pct_over_3_khz`] on the SPEC's 1 Hz grid:
    /// the FE mesh convergence (16, 32, 64 against 128 elements per bay) and the criterion
    /// against the 128-element FE for 90 to 240 rail modes. About 10 minutes.
    #[test]
    #[ignore = "study (about 10 min): cargo test --release -p sim-core --lib receptance -- --ignored --nocapture"]
    fn receptance_convergence_study_on_the_1_hz_grid() {
        let t = benchmark();
        let g = FrequencyGrid::default();
        let settings = |modes: usize| ReceptanceSettings {
            rail_modes: Some(modes),
            grid: g.clone(),
            ..ReceptanceSettings::default()
        };
        let fe = |e: usize| fe_receptance(&t, &settings(90), e, || {}).unwrap();
        let reference = fe(128);
        for e in [16, 32, 64] {
            let c = [1000.0, 2000.0, 3000.0].map(|f| criterion_to(&fe(e), &reference, f));
            println!("FE {e} vs 128 elements per bay: 0-1/2/3 kHz {c:.2?} %");
        }
        for modes in [90, 120, 174, 200, 240] {
            let modal = modal_receptance(&t, &settings(modes)).unwrap();
            let c = [1000.0, 2000.0, 3000.0].map(|f| criterion_to(&modal, &reference, f));
            println!("{modes} rail modes vs FE 128: 0-1/2/3 kHz {c:.2?} %");
            if modes == 240 {
                assert!(c[2] < 2.0, "{c:?}");
            }
        }
    }

    /// The paper's Fig. 11: an undamped 3-bay track (4 sleepers, pads and ballast without
    /// dampers), the point 0.65/√2 m from the second sleeper where no mode has a node. "10
    /// rail modes fit the FE receptance, 4 do not": every one of the FE's ten strongest
    /// resonances above 500 Hz (0–3 kHz, 1 Hz) has a modal peak within 1 % with 10 rail modes
    /// (measured ≤ 0.7 %), while with 4 the 2.77 kHz rail resonance has none within 5 %
    /// (nearest 17.6 % off). The rail modes above the first 10 are the second spectrum.
    #[test]
    fn three_undamped_bays_are_fitted_by_10_rail_modes_and_not_by_4() {
        let mut t = benchmark();
        t.sleepers = 4;
        t.railpad.damping_n_s_per_m = 0.0;
        t.ballast.damping_n_s_per_m2 = 0.0;
        let x = t.sleeper_x_m(1) + t.sleeper_spacing_m / 2f64.sqrt();
        let g = grid(3000.0, 1.0);
        let at = |modes: Option<usize>| {
            let s = ReceptanceSettings {
                x_m: Some(x),
                rail_modes: modes,
                grid: g.clone(),
                ..ReceptanceSettings::default()
            };
            match modes {
                Some(_) => modal_receptance(&t, &s).unwrap(),
                None => fe_receptance(
                    &t,
                    &s,
                    crate::run::scenario::DEFAULT_ELEMENTS_PER_BAY,
                    || {},
                )
                .unwrap(),
            }
        };
        let fe = at(None);
        let mut strongest: Vec<(f64, f64)> =
            fe.peaks().into_iter().filter(|p| p.0 > 500.0).collect();
        strongest.sort_by(|a, b| b.1.total_cmp(&a.1));
        strongest.truncate(10);
        let misfit = |modal: &Frf| {
            let peaks: Vec<f64> = modal.peaks().iter().map(|p| p.0).collect();
            strongest
                .iter()
                .map(|&(f, _)| {
                    let near = peaks
                        .iter()
                        .map(|q| (q / f - 1.0).abs())
                        .fold(f64::INFINITY, f64::min);
                    (f, near)
                })
                .collect::<Vec<_>>()
        };
        let (m10, m4) = (misfit(&at(Some(10))), misfit(&at(Some(4))));
        println!("FE peaks > 500 Hz and the nearest modal peak: 10 modes {m10:?}; 4 modes {m4:?}");
        assert!(m10.iter().all(|&(_, e)| e < 0.01), "10 modes: {m10:?}");
        assert!(m4.iter().any(|&(_, e)| e > 0.05), "4 modes: {m4:?}");
    }

    /// The resonances of the benchmark track, from both models, against independent
    /// estimates: the track on the ballast and the rail on the pads from the two-mass model of
    /// one bay (rail ρA D on k_p on half a sleeper on half its ballast k_w L_s/2), the first
    /// sleeper bending mode on the ballast ([`SleeperModes`]) and the pinned–pinned frequency
    /// (the Timoshenko beam simply supported over one bay, k = π/D). Measured peaks (1 Hz):
    /// FE 91, 195, 328, 910 Hz; modal (90 modes) 91, 195, 328, 909 Hz (plain modal: 334 Hz for
    /// the rail on the pads); estimates 94.2, 199.8,
    /// 348, 909.6 Hz. Asserted: the highest peak near each estimate is within 10 % of it (1 %
    /// for pinned–pinned), and modal and FE peaks agree within 2.5 %. 1 Hz grid to 1.1 kHz.
    #[test]
    fn resonances_match_independent_estimates_in_both_models() {
        let t = benchmark();
        let (modal, fe) = modal_and_fe(&t, t.rail_mode_count().unwrap(), &grid(1100.0, 1.0));
        let est = resonance_estimates(&t);
        println!("estimates [Hz]: {est:?}");
        println!(
            "FE peaks: {:?}",
            fe.peaks().iter().map(|p| p.0).collect::<Vec<_>>()
        );
        println!(
            "modal peaks: {:?}",
            modal.peaks().iter().map(|p| p.0).collect::<Vec<_>>()
        );
        for (name, f_est, tol) in [
            ("track on ballast", est[0], 0.1),
            ("sleeper bending", est[1], 0.1),
            ("rail on pads", est[2], 0.1),
            ("pinned-pinned", est[3], 0.01),
        ] {
            let window = |frf: &Frf| frf.highest_peak_in(0.8 * f_est, 1.2 * f_est).unwrap().0;
            let (fm, ff) = (window(&modal), window(&fe));
            println!("{name}: estimate {f_est:.1} Hz, FE {ff} Hz, modal {fm} Hz");
            assert!((ff / f_est - 1.0).abs() < tol, "{name}: FE {ff} vs {f_est}");
            assert!(
                (fm / f_est - 1.0).abs() < tol,
                "{name}: modal {fm} vs {f_est}"
            );
            assert!(
                (fm / ff - 1.0).abs() < 0.025,
                "{name}: modal {fm} vs FE {ff}"
            );
        }
    }

    /// [track on ballast, sleeper bending, rail on pads, pinned–pinned] (Hz), see
    /// [`resonances_match_independent_estimates_in_both_models`].
    fn resonance_estimates(t: &TrackSettings) -> [f64; 4] {
        let mr = t.rail.mass_per_length() * t.sleeper_spacing_m;
        let ms = 0.5 * t.sleeper.mass_per_length() * t.sleeper_length_m;
        let (kp, kb) = (
            t.railpad.stiffness_n_per_m,
            0.5 * t.ballast.stiffness_n_per_m2 * t.sleeper_length_m,
        );
        // det [[kp − ω² mr, −kp], [−kp, kp + kb − ω² ms]] = 0, a quadratic in ω².
        let (a, b, c) = (mr * ms, mr * (kp + kb) + ms * kp, kp * kb);
        let disc = (b * b - 4.0 * a * c).sqrt();
        let hz = |w2: f64| w2.sqrt() / (2.0 * PI);
        let sleeper = crate::track::sleeper_modes::SleeperModes::new(
            &t.sleeper,
            t.sleeper_length_m,
            t.ballast.stiffness_n_per_m2,
            0.0,
            1,
        )
        .unwrap();
        // Timoshenko dispersion at k = π/D: a ω⁴ − b ω² + c = 0, the lower root.
        let r = &t.rail;
        let k2 = (PI / t.sleeper_spacing_m).powi(2);
        let (ra, ri, ei, gs) = (
            r.mass_per_length(),
            r.rotary_inertia_per_length(),
            r.bending_stiffness(),
            r.shear_stiffness(),
        );
        let (pa, pb, pc) = (ri * ra / gs, ra + k2 * (ri + ei * ra / gs), ei * k2 * k2);
        let pp = (pb - (pb * pb - 4.0 * pa * pc).sqrt()) / (2.0 * pa);
        [
            hz((b - disc) / (2.0 * a)),
            sleeper.angular_frequencies()[2] / (2.0 * PI),
            hz((b + disc) / (2.0 * a)),
            hz(pp),
        ]
    }
}
