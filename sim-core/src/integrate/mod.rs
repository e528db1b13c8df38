//! Time integration of the coupled first-order system, section 3 of the paper.
//!
//! The model (rail modes, eq. (4); sleeper modes, eq. (6); vehicle, eq. (7)) is written as
//! `dy/dt = f(t, y)` and implements [`OdeSystem`]. The integrator sees nothing else: it calls
//! [`OdeSystem::rhs`], and hands the state at each output time to an [`Observer`] that the caller
//! owns (it computes and stores whatever outputs it wants, and may stop the run).
//!
//! Two methods ([`Method`]):
//!
//! - **`tsit5`** (default): the explicit Runge–Kutta pair of order 5(4) of Tsitouras (2011),
//!   "Runge–Kutta pairs of order 5(4) satisfying only the first column simplifying assumption",
//!   *Comput. Math. Appl.* 62, 770–775. Seven stages, first-same-as-last (six right-hand-side
//!   evaluations per step), local extrapolation (the 5th-order solution is kept), and the
//!   free 4th-order continuous extension for output between steps (dense output). Step size
//!   control: the error estimate `e = h Σ (b_i − b̂_i) k_i` is measured in the weighted RMS norm
//!   `‖e‖ = sqrt(1/n Σ (e_i / (atol_i + rtol · max(|y_i|, |y_new_i|)))²)`; a step is accepted
//!   when `‖e‖ ≤ 1`, and the next step is `h · 0.9 · ‖e‖^(−0.17) · ‖e‖_prev^(0.04)` (the PI
//!   controller of DOPRI5, Hairer–Nørsett–Wanner vol. I §II.4), bounded to `[0.2 h, 10 h]`,
//!   with no growth right after a rejection, and to `[min_step_s, max_step_s]`. A rejected step
//!   is retried with `h · max(0.2, 0.9 ‖e‖^(−1/5))`.
//! - Non-smooth laws (`tsit5`): a model that reports the branch its force laws took
//!   ([`OdeSystem::regime`]: contact made or lost, a flat entered) gets every change crossed by
//!   a step of at most `switch_step_s` (default 1 µs). The embedded error estimate underrates
//!   the error of a step that straddles such a kink; on the benchmark this cuts the
//!   contact-force error 4–30 times (10 times at rtol 1e-6) for 0.3–5 % more work.
//! - **`rk4`**: the classical fixed-step 4th-order Runge–Kutta method. The step is
//!   `step_s` rounded down so that a whole number of steps fills each output interval: every
//!   output sample is a step end, never an interpolation.
//!
//! # Why a hand-written Tsit5 and not diffsol
//!
//! The design card names diffsol 0.19 (`tsit45`). Both were run on the same 984-state modal
//! track system (`benches/integrate.rs`: two rails × 92 modes, 51 sleepers × 6 modes, 102
//! railpads, two wheels on Hertz springs, one running over a rounded flat with loss of contact)
//! at the same tolerances. Per right-hand-side evaluation they cost the same; ignoring the
//! model's regime, they also need the same work at the same tolerance, with equal accuracy at
//! rtol 1e-5–1e-6 and diffsol closer at 1e-7–1e-8 (where the error comes from the few steps
//! across contact changes). Reporting the regime (contact made or lost) lets this Tsit5 reach
//! diffsol's contact-force accuracy with about 1.6 times fewer evaluations (e.g. 4424 evaluations for a
//! 1.1e-6 error relative to the static load, against 7010 for 7.7e-7), and diffsol adds about
//! 105 s of compilation on the 2-core build machine. The table is in the benchmark file; the
//! crate does not depend on diffsol.
//!
//! # Robustness
//!
//! The run stops with an [`IntegrationError`] that names the time and the likely cause when
//!
//! - the state or the right-hand side at `t0` is NaN or infinite;
//! - (`tsit5`) the step size the controller asks for falls below `max(min_step_s, 8 ε |t|)`
//!   before `t1`: the model is discontinuous or too stiff there, or diverges;
//! - (`tsit5`) the error estimate stays NaN or infinite (the right-hand side returns non-finite
//!   values) down to that minimum step;
//! - (`rk4`) the state becomes NaN or infinite (an unstable step, `h ω_max > 2.8`, or NaN from the
//!   model);
//! - more than `max_steps` steps are taken.
//!
//! Every output sample up to the failure has already been handed to the observer, so the caller
//! can write what was computed so far; the error also carries the last good state.
//!
//! # The folder
//!
//! This module holds the generic integrators (they see a model only through [`OdeSystem`]):
//! Tsit5 (`tsit5.rs`), RK4 (`rk4.rs`), the numerics of the exponential collocation method
//! ([`collocation`]; the method itself exploits the modal model's structure and lives next to
//! it, [`crate::model::exponential`]) and the HHT-α scheme of the FE time domain ([`hht`]).
//!
//! A new generic integrator goes here, in a file of its own with a `run` that takes only its
//! own settings: a variant of [`Method`] (its name is then the `solver.method` key's and the
//! `--integrator` flag's, through serde and [`clap::ValueEnum`]), its settings struct (like
//! [`Tsit5Settings`], [`Rk4Settings`]) as a field of [`SolverSettings`] with its keys in the
//! file's `[solver]` table (`SolverTable`) or a table of its own (like [`ExponentialSettings`],
//! `[solver.exponential]`), its checks in [`SolverSettings::validate`], and its dispatch in
//! [`integrate`] and [`crate::io::simulate`]. An integrator that exploits the modal model's
//! structure lives next to it in [`crate::model`], like [`crate::model::exponential`].
//!
//! # Example
//!
//! ```
//! use std::ops::ControlFlow;
//! use sim_core::integrate::{integrate, FnSystem, SolverSettings, TimeSpan, Tsit5Settings};
//!
//! // Undamped oscillator x'' = -x as a first-order system.
//! let mut sys = FnSystem::new(2, |_t: f64, y: &[f64], dy: &mut [f64]| {
//!     dy[0] = y[1];
//!     dy[1] = -y[0];
//! });
//! let mut samples = Vec::new();
//! let mut record = |_: &mut _, t: f64, y: &[f64]| {
//!     samples.push((t, y[0]));
//!     ControlFlow::Continue(())
//! };
//! let span = TimeSpan::new(0.0, 1.0, 0.25);
//! let tsit5 = Tsit5Settings { rtol: 1e-9, atol: 1e-12, max_step_s: 0.1 };
//! let settings = SolverSettings { tsit5, ..Default::default() };
//! let out = integrate(&mut sys, &settings, &span, &[1.0, 0.0], &mut record).unwrap();
//! assert_eq!(samples.len(), 5);
//! assert!((out.y[0] - 1f64.cos()).abs() < 1e-8);
//! ```

use std::fmt;
use std::ops::ControlFlow;

use serde::{Deserialize, Serialize};

use crate::SimError;

pub mod collocation;
pub mod hht;
pub mod oscillator;
mod rk4;
mod tsit5;

#[cfg(test)]
mod tests;

// ---------------------------------------------------------------------------------------------
// The problem
// ---------------------------------------------------------------------------------------------

/// A first-order ODE system `dy/dt = f(t, y)` with a fixed number of states.
///
/// `rhs` takes `&mut self` so the model can keep scratch buffers (physical displacements at the
/// railpads, contact forces, ...) and reuse them: it is called millions of times and must not
/// allocate. It must overwrite every element of `dy`. It may return NaN or infinite values (a
/// table lookup out of range, an overflow): the integrators detect them.
pub trait OdeSystem {
    /// The number of states n (`y.len()` and `dy.len()` in every call).
    fn dim(&self) -> usize;

    /// `dy = f(t, y)`.
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]);

    /// Per-state weights of the absolute tolerance: state i is controlled to
    /// `atol · w[i] + rtol · |y_i|`. The default is 1 for every state. A model whose states have
    /// very different scales (modal displacements and modal velocities, say) should fill `w` with
    /// the typical magnitude of each state relative to the one `atol` is meant for.
    fn atol_weights(&self, w: &mut [f64]) {
        w.fill(1.0);
    }

    /// A human-readable name of state `i` ("rail 1 mode 57 velocity"), used in error messages.
    fn state_name(&self, i: usize) -> String {
        format!("state {i}")
    }

    /// The regime of the model's non-smooth laws at the last [`rhs`](Self::rhs) call: a code
    /// of which branch each law took, e.g. bit `w` set while wheel `w` is in contact, or a bit
    /// per railpad in tension. It must depend on `(t, y)` of that call only. The default, 0,
    /// declares the model smooth.
    ///
    /// Why: a step that straddles a kink of a force law (Hertz contact onset, `F ∝ δ^1.5`, or
    /// loss of contact) has an error that the embedded estimate of `tsit5` underrates, so the
    /// accuracy there is set by the step length, not by the tolerance. When a stage of a step
    /// sees another regime than the step's start, `tsit5` rejects the step and halves it until
    /// it is at most [`SolverSettings::switch_step_s`], so the change is crossed with a short
    /// step. `rk4` ignores the regime.
    fn regime(&self) -> u64 {
        0
    }
}

impl<S: OdeSystem + ?Sized> OdeSystem for &mut S {
    fn dim(&self) -> usize {
        (**self).dim()
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        (**self).rhs(t, y, dy)
    }
    fn atol_weights(&self, w: &mut [f64]) {
        (**self).atol_weights(w)
    }
    fn state_name(&self, i: usize) -> String {
        (**self).state_name(i)
    }
    fn regime(&self) -> u64 {
        (**self).regime()
    }
}

/// An [`OdeSystem`] from a closure `f(t, y, dy)`, for tests and small problems.
pub struct FnSystem<F> {
    dim: usize,
    f: F,
}

impl<F: FnMut(f64, &[f64], &mut [f64])> FnSystem<F> {
    /// A system of `dim` states with right-hand side `f(t, y, dy)`.
    pub fn new(dim: usize, f: F) -> Self {
        FnSystem { dim, f }
    }
}

impl<F: FnMut(f64, &[f64], &mut [f64])> OdeSystem for FnSystem<F> {
    fn dim(&self) -> usize {
        self.dim
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        (self.f)(t, y, dy)
    }
}

// ---------------------------------------------------------------------------------------------
// Outputs
// ---------------------------------------------------------------------------------------------

/// Receives the state at each output time (see [`TimeSpan`]) and may stop the run.
///
/// It is given the system too, so that it can evaluate outputs that need the model (contact
/// forces, railpad forces) with the model's own scratch space. Return
/// [`ControlFlow::Break`] to end the integration at this sample (e.g. when the vehicle reaches
/// a position): the run then returns successfully with [`Outcome::stopped_early`] set.
///
/// Closures `FnMut(&mut S, f64, &[f64]) -> ControlFlow<()>` implement it.
pub trait Observer<S: ?Sized> {
    /// The state `y` at output time `t`.
    fn observe(&mut self, system: &mut S, t: f64, y: &[f64]) -> ControlFlow<()>;
}

impl<S: ?Sized, F> Observer<S> for F
where
    F: FnMut(&mut S, f64, &[f64]) -> ControlFlow<()>,
{
    fn observe(&mut self, system: &mut S, t: f64, y: &[f64]) -> ControlFlow<()> {
        self(system, t, y)
    }
}

/// An [`Observer`] that stores the time and chosen states of every sample.
#[derive(Clone, Debug, Default)]
pub struct Recorder {
    /// The states stored per sample (`None`: all of them).
    pub components: Option<Vec<usize>>,
    /// The output times.
    pub t: Vec<f64>,
    /// The stored states, one row of `width()` values per sample, row after row.
    pub values: Vec<f64>,
    width: usize,
}

impl Recorder {
    /// A recorder of the whole state.
    pub fn all() -> Self {
        Recorder::default()
    }

    /// A recorder of the given states only.
    pub fn components(components: Vec<usize>) -> Self {
        Recorder {
            width: components.len(),
            components: Some(components),
            ..Default::default()
        }
    }

    /// The number of samples recorded.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether no sample was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The number of values stored per sample.
    pub fn width(&self) -> usize {
        self.width
    }

    /// The values stored for sample `k`.
    pub fn sample(&self, k: usize) -> &[f64] {
        &self.values[k * self.width..(k + 1) * self.width]
    }
}

impl<S: ?Sized> Observer<S> for Recorder {
    fn observe(&mut self, _system: &mut S, t: f64, y: &[f64]) -> ControlFlow<()> {
        self.t.push(t);
        match &self.components {
            Some(c) => self.values.extend(c.iter().map(|&i| y[i])),
            None => {
                self.width = y.len();
                self.values.extend_from_slice(y);
            }
        }
        ControlFlow::Continue(())
    }
}

/// The time interval and the output grid: samples at `t0 + k · output_interval_s` for
/// `k = 0, 1, …` while `≤ t1` (a grid point within 1e-9 of an interval of `t1` counts as `t1`).
/// The first sample is the initial state at `t0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeSpan {
    /// Start time (s).
    pub t0: f64,
    /// End time (s), > t0.
    pub t1: f64,
    /// Output interval (s), > 0.
    pub output_interval_s: f64,
}

impl TimeSpan {
    /// From `t0` to `t1` with samples every `output_interval_s`.
    pub fn new(t0: f64, t1: f64, output_interval_s: f64) -> Self {
        TimeSpan {
            t0,
            t1,
            output_interval_s,
        }
    }

    /// Checks that the times are finite, `t1 > t0` and the interval positive.
    pub fn validate(&self) -> Result<(), SimError> {
        if !self.t0.is_finite() || !self.t1.is_finite() || !(self.t1 > self.t0) {
            return Err(SimError::invalid(
                "time span",
                format!(
                    "t0 = {} s, t1 = {} s: both must be finite and t1 > t0",
                    self.t0, self.t1
                ),
            ));
        }
        if !(self.output_interval_s > 0.0) || !self.output_interval_s.is_finite() {
            return Err(SimError::invalid(
                "output interval",
                format!(
                    "{} s: must be a positive, finite number of seconds",
                    self.output_interval_s
                ),
            ));
        }
        Ok(())
    }

    /// Number of output samples (including the one at `t0`).
    pub fn sample_count(&self) -> u64 {
        let k = ((self.t1 - self.t0) / self.output_interval_s + 1e-9).floor();
        k as u64 + 1
    }

    /// The time of output sample `k` (not past `t1`).
    pub fn sample_time(&self, k: u64) -> f64 {
        (self.t0 + k as f64 * self.output_interval_s).min(self.t1)
    }
}

// ---------------------------------------------------------------------------------------------
// Settings
// ---------------------------------------------------------------------------------------------

/// The integration method (`solver.method`, `--integrator`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// `exponential` for the modal model with linear railpads and ballast, `tsit5` otherwise
    /// (and for any other system) (the default).
    #[default]
    Auto,
    /// The exponential collocation method of [`crate::model::exponential`]: the linear track and
    /// vehicle exact, the interaction forces solved at Lobatto nodes (modal model only).
    Exponential,
    /// Adaptive Tsitouras 5(4) with error control and dense output.
    Tsit5,
    /// Classical fixed-step 4th-order Runge–Kutta.
    Rk4,
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Method::Auto => "auto",
            Method::Exponential => "exponential",
            Method::Tsit5 => "tsit5",
            Method::Rk4 => "rk4",
        })
    }
}

/// Solver settings, the `[solver]` table of a scenario:
///
/// ```toml
/// [solver]
/// method = "auto"      # "exponential" (linear pads and ballast), else "tsit5"; or "rk4"
/// rtol = 1e-6
/// atol = 1e-11
/// max_step_s = 2e-4
/// min_step_s = 1e-12
/// switch_step_s = 1e-6 # 0: no shortened steps at contact changes
/// step_s = 5e-6        # rk4 only
///
/// [solver.exponential]  # the exponential method's own tolerances
/// rtol = 1e-5
/// atol = 1e-8
/// force_rtol = 1e-3
/// max_step_s = 4e-3
/// collocation_nodes = 3
/// ```
///
/// Each method has its own settings (diffsol-style), and `method` selects the ones used:
/// [`Tsit5Settings`] (`rtol`, `atol` and `max_step_s` of `[solver]`), [`Rk4Settings`]
/// (`step_s`) and [`ExponentialSettings`] (`[solver.exponential]`: its error estimate measures
/// another quantity). `min_step_s`, `initial_step_s`, `switch_step_s` and `max_steps` are the
/// [`StepLimits`] the methods share. With `method = "auto"` the run chooses its method, so every
/// method's settings are kept, read and written; the file's `[solver]` table stays one flat
/// table, key for key as before.
///
/// Every field has a default; unknown keys are an error.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "SolverTable", into = "SolverTable")]
pub struct SolverSettings {
    /// Integration method. Default `auto`: `exponential` for a linear track (linear railpads
    /// and ballast), else `tsit5`.
    pub method: Method,
    /// The `tsit5` method's settings (`rtol`, `atol`, `max_step_s`).
    pub tsit5: Tsit5Settings,
    /// The `rk4` method's settings (`step_s`).
    pub rk4: Rk4Settings,
    /// The `exponential` method's settings (`[solver.exponential]`).
    pub exponential: ExponentialSettings,
    /// Smallest step (tsit5 and exponential), s, below which the run stops with an error.
    /// Default 1e-12 s.
    pub min_step_s: f64,
    /// First step (tsit5 and exponential), s; 0 chooses it automatically (tsit5:
    /// Hairer–Wanner's starting-step algorithm). Default 0.
    pub initial_step_s: f64,
    /// Longest step (tsit5 and exponential) allowed across a change of the model's regime
    /// ([`OdeSystem::regime`]: contact made or lost, a railpad going slack), s; 0 disables the
    /// check. Default 1e-6 s: the error of the step across a Hertz contact onset scales with
    /// about h^3.5 and is negligible at 1 µs, at the price of a few halved steps per event.
    pub switch_step_s: f64,
    /// Maximum number of steps (accepted and rejected, every method), a guard against a run
    /// that crawls. Default 20 000 000.
    pub max_steps: u64,
}

/// The `tsit5` method's settings: `rtol`, `atol` and `max_step_s` of the `[solver]` table.
#[derive(Clone, Debug, PartialEq)]
pub struct Tsit5Settings {
    /// Relative tolerance. Default 1e-6: contact forces to about 1e-5 relative on the
    /// benchmark. Allowed: 1e-13 ≤ rtol ≤ 0.1.
    pub rtol: f64,
    /// Absolute tolerance, in state units (m and m/s for physical states, modal units for
    /// modal ones), scaled per state by [`OdeSystem::atol_weights`]. Default 1e-11. Must be
    /// > 0.
    ///
    /// Why not 1e-9 (a nanometre, the default until 2026-12): Tsit5's steps sit at the
    /// stability limit of the top modes, whose amplitudes the error norm then lets grow up to
    /// the absolute tolerance, and through the contact stiffness (about 1.3 GN/m at the
    /// static load) that showed as a spurious 5.4 kHz ripple of ±8 kN on the contact force
    /// with the default 266 rail modes. Measured on the benchmark (0.3 s, level rail and the
    /// rounded flat at 30, 50, 100 and 150 km/h, against rtol 1e-10 / atol 1e-14): 1e-9 left
    /// 6.7–9.6 kN and a peak 2.4 % high at 100 km/h; 1e-11 leaves at most 0.10 kN, peaks within
    /// 0.02 %, for 2.5–4.7 % more steps. Over one passage of a flat struck over a sleeper and
    /// mid-bay (rounded and fresh flats, 30/100/150 km/h, wheelset and car,
    /// `scripts/tsit5_tolerance_sweep.py`): peaks within 3.14 % with 1e-9, within 0.024 % with
    /// 1e-11, for 0.1–5 % more steps.
    pub atol: f64,
    /// Largest step, s. Default 2e-4 s, so that no step can jump over a short irregularity:
    /// 2e-4 s is 6 mm at 108 km/h, which the stages sample every 1–2 mm (with the default 5
    /// sleeper modes the accuracy allows larger steps; 1e-4 s doubles the step count and moves
    /// a flat's impact peak by about 1e-4 of it). May be `inf`.
    pub max_step_s: f64,
}

impl Default for Tsit5Settings {
    fn default() -> Self {
        Tsit5Settings {
            rtol: 1e-6,
            atol: 1e-11,
            max_step_s: 2e-4,
        }
    }
}

/// The `rk4` method's settings: `step_s` of the `[solver]` table.
#[derive(Clone, Debug, PartialEq)]
pub struct Rk4Settings {
    /// Fixed step, s: the largest step; the step used is the largest that divides the output
    /// interval into whole steps. Default 5e-6 s, about 1/60 of the period of a 2e4 rad/s mode
    /// (RK4 is stable for h · ω < 2.8; accuracy asks for much less). Must be > 0.
    pub step_s: f64,
}

impl Default for Rk4Settings {
    fn default() -> Self {
        Rk4Settings { step_s: 5e-6 }
    }
}

/// The step limits the methods share (see [`SolverSettings`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepLimits {
    /// `solver.min_step_s` (tsit5 and exponential), s.
    pub min_step_s: f64,
    /// `solver.initial_step_s` (tsit5 and exponential), s; 0: automatic.
    pub initial_step_s: f64,
    /// `solver.switch_step_s` (tsit5 and exponential), s; 0: no check.
    pub switch_step_s: f64,
    /// `solver.max_steps` (every method).
    pub max_steps: u64,
}

/// The `[solver]` table as the file has it: one flat table of every method's keys, in this
/// order (a written scenario's `[solver]` is key for key what it was).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct SolverTable {
    method: Method,
    rtol: f64,
    atol: f64,
    max_step_s: f64,
    min_step_s: f64,
    initial_step_s: f64,
    switch_step_s: f64,
    step_s: f64,
    max_steps: u64,
    exponential: ExponentialSettings,
}

impl Default for SolverTable {
    fn default() -> Self {
        SolverSettings::default().into()
    }
}

impl From<SolverTable> for SolverSettings {
    fn from(t: SolverTable) -> Self {
        SolverSettings {
            method: t.method,
            tsit5: Tsit5Settings {
                rtol: t.rtol,
                atol: t.atol,
                max_step_s: t.max_step_s,
            },
            rk4: Rk4Settings { step_s: t.step_s },
            exponential: t.exponential,
            min_step_s: t.min_step_s,
            initial_step_s: t.initial_step_s,
            switch_step_s: t.switch_step_s,
            max_steps: t.max_steps,
        }
    }
}

impl From<SolverSettings> for SolverTable {
    fn from(s: SolverSettings) -> Self {
        SolverTable {
            method: s.method,
            rtol: s.tsit5.rtol,
            atol: s.tsit5.atol,
            max_step_s: s.tsit5.max_step_s,
            min_step_s: s.min_step_s,
            initial_step_s: s.initial_step_s,
            switch_step_s: s.switch_step_s,
            step_s: s.rk4.step_s,
            max_steps: s.max_steps,
            exponential: s.exponential,
        }
    }
}

/// The `exponential` method's settings, the `[solver.exponential]` table
/// ([`crate::model::exponential`]). Every field has a default; unknown keys are an error.
///
/// The defaults were chosen by measurement against Tsit5 at rtol 1e-9 on the same modal model
/// (benchmark wheelset, 1 s at 100 km/h, nine impacts with loss of contact; 90 and 240 rail
/// modes): peak contact force within 0.04 %, every output sample within ±0.1 kN.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExponentialSettings {
    /// Relative tolerance of the local error of the states. Default 1e-5.
    pub rtol: f64,
    /// Absolute tolerance, in metres of displacement, weighted per state as for Tsit5
    /// ([`OdeSystem::atol_weights`]). Default 1e-8.
    pub atol: f64,
    /// Tolerance on the contact forces' own interpolation error between the collocation
    /// nodes, relative to max(F, P0): it keeps the force polynomials that drive the rails
    /// close to the contact law between the nodes. Default 1e-3. (3e-3 takes 28 % fewer
    /// steps on the 1 s benchmark, 2187 against 3046, with its forces within 0.22 % of the
    /// peak of a run at rtol 1e-8, force_rtol 1e-5; but on a corrugated rail, where the force
    /// swings all the time, it leaves 1.09 % of P0 against tight Tsit5 where 1e-3 leaves
    /// 0.40 %: `exponential_follows_a_corrugated_rail_as_tight_tsit5_does`. At 0.1, the
    /// largest accepted, with rtol 1e-3 and atol 1e-6 m, the benchmark's wheel 1 still peaks
    /// within 1 % of the converged model, but its history is off by up to 17 % of the peak
    /// and the round wheel 2 shows a spurious hump to 143 kN against 98 kN: the `fe_vs_modal`
    /// bench.)
    pub force_rtol: f64,
    /// Largest step (s). Default 4e-3 (the linear track is exact at any step; the step is set
    /// by the contact forces and the moving load).
    pub max_step_s: f64,
    /// Lobatto nodes per step: 3 (0, ½, 1: the interaction forces quadratic over a step) or
    /// 4 (cubic). Default 3 (measured cheaper for the same accuracy).
    pub collocation_nodes: usize,
}

impl Default for ExponentialSettings {
    fn default() -> Self {
        ExponentialSettings {
            rtol: 1e-5,
            atol: 1e-8,
            force_rtol: 1e-3,
            max_step_s: 4e-3,
            collocation_nodes: 3,
        }
    }
}

impl ExponentialSettings {
    /// Checks every field; the message names the scenario key at fault.
    pub fn validate(&self) -> Result<(), SimError> {
        fn bad(key: &str, value: f64, allowed: &str) -> SimError {
            SimError::invalid(
                format!("solver.exponential.{key}"),
                format!("{value}: {allowed}"),
            )
        }
        if !(self.rtol >= 1e-13 && self.rtol <= 0.1) {
            return Err(bad("rtol", self.rtol, "must be between 1e-13 and 0.1"));
        }
        if !(self.atol > 0.0) || !self.atol.is_finite() {
            return Err(bad("atol", self.atol, "must be positive and finite"));
        }
        if !(self.force_rtol > 0.0 && self.force_rtol <= 0.1) {
            return Err(bad("force_rtol", self.force_rtol, "must be > 0 and ≤ 0.1"));
        }
        if !(self.max_step_s > 0.0) {
            return Err(bad(
                "max_step_s",
                self.max_step_s,
                "must be positive (it may be inf)",
            ));
        }
        if !(3..=4).contains(&self.collocation_nodes) {
            return Err(SimError::invalid(
                "solver.exponential.collocation_nodes",
                format!("{}: must be 3 or 4", self.collocation_nodes),
            ));
        }
        Ok(())
    }
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            method: Method::Auto,
            tsit5: Tsit5Settings::default(),
            rk4: Rk4Settings::default(),
            exponential: ExponentialSettings::default(),
            min_step_s: 1e-12,
            initial_step_s: 0.0,
            switch_step_s: 1e-6,
            max_steps: 20_000_000,
        }
    }
}

impl SolverSettings {
    /// The fixed-step RK4 settings with step `step_s`.
    pub fn rk4(step_s: f64) -> Self {
        SolverSettings {
            method: Method::Rk4,
            rk4: Rk4Settings { step_s },
            ..Default::default()
        }
    }

    /// The adaptive Tsit5 settings with the given tolerances.
    pub fn tsit5(rtol: f64, atol: f64) -> Self {
        SolverSettings {
            method: Method::Tsit5,
            tsit5: Tsit5Settings {
                rtol,
                atol,
                ..Default::default()
            },
            ..Default::default()
        }
    }

    /// The step limits the methods share.
    pub fn limits(&self) -> StepLimits {
        StepLimits {
            min_step_s: self.min_step_s,
            initial_step_s: self.initial_step_s,
            switch_step_s: self.switch_step_s,
            max_steps: self.max_steps,
        }
    }

    /// Checks every field; the message names the scenario key at fault.
    pub fn validate(&self) -> Result<(), SimError> {
        fn bad(key: &str, value: f64, allowed: &str) -> SimError {
            SimError::invalid(format!("solver.{key}"), format!("{value}: {allowed}"))
        }
        let ts = &self.tsit5;
        if !(ts.rtol >= 1e-13 && ts.rtol <= 0.1) {
            return Err(bad("rtol", ts.rtol, "must be between 1e-13 and 0.1"));
        }
        if !(ts.atol > 0.0) || !ts.atol.is_finite() {
            return Err(bad("atol", ts.atol, "must be positive and finite"));
        }
        if !(self.min_step_s > 0.0) || !self.min_step_s.is_finite() {
            return Err(bad(
                "min_step_s",
                self.min_step_s,
                "must be positive and finite (seconds)",
            ));
        }
        if !(ts.max_step_s > self.min_step_s) {
            return Err(bad(
                "max_step_s",
                ts.max_step_s,
                &format!(
                    "must be greater than solver.min_step_s = {} s (it may be inf)",
                    self.min_step_s
                ),
            ));
        }
        if !(self.initial_step_s >= 0.0) || !self.initial_step_s.is_finite() {
            return Err(bad(
                "initial_step_s",
                self.initial_step_s,
                "must be 0 (automatic) or a positive, finite number of seconds",
            ));
        }
        if !(self.switch_step_s == 0.0
            || (self.switch_step_s >= self.min_step_s && self.switch_step_s.is_finite()))
        {
            return Err(bad(
                "switch_step_s",
                self.switch_step_s,
                &format!(
                    "must be 0 (no regime check) or at least solver.min_step_s = {} s, and finite",
                    self.min_step_s
                ),
            ));
        }
        let step_s = self.rk4.step_s;
        if !(step_s > 0.0) || !step_s.is_finite() {
            return Err(bad(
                "step_s",
                step_s,
                "must be a positive, finite number of seconds",
            ));
        }
        self.exponential.validate()?;
        if self.max_steps == 0 {
            return Err(SimError::invalid(
                "solver.max_steps",
                "0: must be at least 1",
            ));
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Results and errors
// ---------------------------------------------------------------------------------------------

/// Work counters of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stats {
    /// Accepted steps.
    pub accepted_steps: u64,
    /// Rejected steps (tsit5: error estimate above tolerance or not finite, or a regime change
    /// inside a step longer than `switch_step_s`).
    pub rejected_steps: u64,
    /// Right-hand-side evaluations, including those of the starting-step choice.
    pub rhs_evals: u64,
    /// Output samples handed to the observer.
    pub samples: u64,
    /// Accepted steps (tsit5) across which the model's regime changed ([`OdeSystem::regime`]).
    pub regime_changes: u64,
    /// Smallest accepted step (s); `inf` before the first step.
    pub min_step_s: f64,
    /// Largest accepted step (s); 0 before the first step.
    pub max_step_s: f64,
}

impl Default for Stats {
    fn default() -> Self {
        Stats {
            accepted_steps: 0,
            rejected_steps: 0,
            rhs_evals: 0,
            samples: 0,
            regime_changes: 0,
            min_step_s: f64::INFINITY,
            max_step_s: 0.0,
        }
    }
}

impl Stats {
    pub(crate) fn accept(&mut self, h: f64) {
        self.accepted_steps += 1;
        self.min_step_s = self.min_step_s.min(h);
        self.max_step_s = self.max_step_s.max(h);
    }
}

/// A successful run.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The time reached: `t1`, or the sample time at which the observer stopped the run.
    pub t: f64,
    /// The state at `t`.
    pub y: Vec<f64>,
    /// Whether the observer stopped the run before `t1`.
    pub stopped_early: bool,
    /// Work counters.
    pub stats: Stats,
}

/// Why a run failed.
#[derive(Clone, Debug, PartialEq)]
pub enum Failure {
    /// The inputs (settings, time span, initial state length) are invalid.
    Invalid {
        /// The key or quantity at fault.
        what: String,
        /// What was given and what is allowed.
        detail: String,
    },
    /// The initial state, or the right-hand side at `t0`, is NaN or infinite.
    NonFiniteStart {
        /// The first non-finite state or derivative.
        component: usize,
        /// Its name ([`OdeSystem::state_name`]).
        name: String,
        /// Whether it is the derivative (right-hand side) rather than the state itself.
        in_rhs: bool,
    },
    /// (tsit5) The step size the error control asked for fell below the minimum.
    StepTooSmall {
        /// The step asked for (s).
        step_s: f64,
        /// The minimum in force, `max(min_step_s, 8 ε |t|)` (s).
        min_step_s: f64,
    },
    /// (tsit5) The error estimate was NaN or infinite for every step down to the minimum: the
    /// right-hand side returns non-finite values near this state.
    NonFiniteRhs {
        /// The last step tried (s).
        step_s: f64,
    },
    /// (rk4) The state became NaN or infinite.
    NonFiniteState {
        /// The first non-finite state.
        component: usize,
        /// Its name ([`OdeSystem::state_name`]).
        name: String,
        /// The fixed step in use (s).
        step_s: f64,
    },
    /// The method cannot integrate this system (a limit of the method, not of the input).
    Unsupported {
        /// Why, naming the model feature at fault.
        why: String,
        /// The methods that can integrate it.
        alternatives: &'static [Method],
    },
    /// More than `max_steps` steps.
    TooManySteps {
        /// The limit.
        max_steps: u64,
        /// The step size at that point (s).
        step_s: f64,
    },
}

/// A failed run: why, where, the last good state and the work done. Every output sample up to
/// `t` was already handed to the observer.
#[derive(Clone, Debug)]
pub struct IntegrationError {
    /// What went wrong.
    pub failure: Failure,
    /// The method in use.
    pub method: Method,
    /// The time of the last good state (s).
    pub t: f64,
    /// The last good state (empty for [`Failure::Invalid`]).
    pub y: Vec<f64>,
    /// Work counters up to the failure.
    pub stats: Stats,
}

impl IntegrationError {
    /// A failure before the first step: `method` cannot integrate the system, because of
    /// `why`; `alternatives` can.
    pub fn unsupported(
        method: Method,
        why: impl Into<String>,
        alternatives: &'static [Method],
    ) -> Self {
        IntegrationError {
            failure: Failure::Unsupported {
                why: why.into(),
                alternatives,
            },
            method,
            t: f64::NAN,
            y: Vec::new(),
            stats: Stats::default(),
        }
    }

    fn invalid(err: SimError, method: Method) -> Self {
        let (what, detail) = match err {
            SimError::Invalid { what, detail } => (what, detail),
            SimError::Integration(e) => return *e,
            other => ("settings".to_string(), other.to_string()),
        };
        IntegrationError {
            failure: Failure::Invalid { what, detail },
            method,
            t: f64::NAN,
            y: Vec::new(),
            stats: Stats::default(),
        }
    }
}

impl IntegrationError {
    /// The message with `advice` (the front end's: which setting to change, e.g.
    /// [`crate::io::hints::render`]) after the cause and before the note on the samples
    /// written.
    pub fn with_advice<'a>(&'a self, advice: &'a str) -> impl fmt::Display + 'a {
        struct WithAdvice<'a>(&'a IntegrationError, &'a str);
        impl fmt::Display for WithAdvice<'_> {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                self.0.write_message(f, self.1)
            }
        }
        WithAdvice(self, advice)
    }

    fn write_message(&self, f: &mut fmt::Formatter<'_>, advice: &str) -> fmt::Result {
        let t = self.t;
        match &self.failure {
            Failure::Invalid { what, detail } => {
                return write!(f, "invalid {what}: {detail}{advice}");
            }
            Failure::Unsupported { why, .. } => {
                return write!(
                    f,
                    "the {} integrator cannot run this model: {why}{advice}",
                    self.method
                );
            }
            Failure::NonFiniteStart {
                name,
                in_rhs: false,
                ..
            } => write!(
                f,
                "the initial state is NaN or infinite at t0 = {t} s ({name}): check the \
                 static-equilibrium solution and the scenario inputs"
            )?,
            Failure::NonFiniteStart {
                name, in_rhs: true, ..
            } => write!(
                f,
                "the right-hand side is NaN or infinite at the initial state, t0 = {t} s (the \
                 derivative of {name}): a force law, an irregularity or a contact-table lookup \
                 gives a non-finite value there; check the scenario inputs"
            )?,
            Failure::StepTooSmall { step_s, min_step_s } => write!(
                f,
                "time integration ({}) failed at t = {t:.9} s: the step size fell to {step_s:.3e} \
                 s, below the minimum {min_step_s:.3e} s. The contact, a railpad or a ballast law \
                 may be discontinuous or too stiff there, or the model diverges",
                self.method
            )?,
            Failure::NonFiniteRhs { step_s } => write!(
                f,
                "time integration ({}) failed at t = {t:.9} s: the right-hand side returned NaN \
                 or infinity for every step size down to {step_s:.3e} s. A force law, an \
                 irregularity or a contact-table lookup gives a non-finite value near this state; \
                 check the scenario inputs",
                self.method
            )?,
            Failure::NonFiniteState { name, step_s, .. } => write!(
                f,
                "time integration ({}) failed after t = {t:.9} s: {name} became NaN or infinite. \
                 The fixed step {step_s:.3e} s is probably too large for the stiffest mode or \
                 contact (RK4 needs step × ω_max < 2.8), or the model produced NaN",
                self.method
            )?,
            Failure::TooManySteps { max_steps, step_s } => write!(
                f,
                "time integration ({}) stopped at t = {t:.9} s after the most steps allowed, \
                 {max_steps} (the step size was {step_s:.3e} s): the scenario may have a stiff or \
                 discontinuous law",
                self.method
            )?,
        }
        write!(
            f,
            "{advice} ({} output samples were written before the failure)",
            self.stats.samples
        )
    }
}

impl fmt::Display for IntegrationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.write_message(f, "")
    }
}

impl std::error::Error for IntegrationError {}

// ---------------------------------------------------------------------------------------------
// The driver
// ---------------------------------------------------------------------------------------------

/// Integrates `system` from `span.t0` (state `y0`) to `span.t1` with the method of `settings`,
/// handing the state at each output time of `span` to `observer` (the first at `t0`).
///
/// Stops early, successfully, when the observer returns [`ControlFlow::Break`]. On failure
/// every sample taken so far has already been handed to the observer and the (boxed) error
/// carries the last good state. Workspace (a few state-sized vectors) is allocated once, before
/// the loop; the loop itself does not allocate.
pub fn integrate<S, O>(
    system: &mut S,
    settings: &SolverSettings,
    span: &TimeSpan,
    y0: &[f64],
    observer: &mut O,
) -> Result<Outcome, Box<IntegrationError>>
where
    S: OdeSystem + ?Sized,
    O: Observer<S> + ?Sized,
{
    let method = settings.method;
    settings
        .validate()
        .map_err(|e| Box::new(IntegrationError::invalid(e, method)))?;
    span.validate()
        .map_err(|e| Box::new(IntegrationError::invalid(e, method)))?;
    if y0.len() != system.dim() {
        return Err(Box::new(IntegrationError::invalid(
            SimError::invalid(
                "initial state",
                format!(
                    "{} values for a system of {} states",
                    y0.len(),
                    system.dim()
                ),
            ),
            method,
        )));
    }
    if let Some(i) = y0.iter().position(|v| !v.is_finite()) {
        return Err(Box::new(IntegrationError {
            failure: Failure::NonFiniteStart {
                component: i,
                name: system.state_name(i),
                in_rhs: false,
            },
            method,
            t: span.t0,
            y: y0.to_vec(),
            stats: Stats::default(),
        }));
    }
    match method {
        Method::Tsit5 | Method::Auto => tsit5::run(
            system,
            &settings.tsit5,
            settings.limits(),
            span,
            y0,
            observer,
        ),
        Method::Exponential => Err(Box::new(IntegrationError::unsupported(
            method,
            "it integrates the modal model only (sim_core::model::exponential)",
            &[Method::Tsit5, Method::Rk4],
        ))),
        Method::Rk4 => rk4::run(
            system,
            &settings.rk4,
            settings.max_steps,
            span,
            y0,
            observer,
        ),
    }
}

/// The first non-finite element, if any.
fn first_non_finite(v: &[f64]) -> Option<usize> {
    // Fast path: the sum is finite iff every element is finite (barring an overflow of the sum,
    // which the slow path then sorts out).
    if v.iter().sum::<f64>().is_finite() {
        return None;
    }
    v.iter().position(|x| !x.is_finite())
}

/// The error for a non-finite right-hand side at the initial state.
fn non_finite_start<S: OdeSystem + ?Sized>(
    system: &S,
    component: usize,
    method: Method,
    t0: f64,
    y0: &[f64],
    stats: Stats,
) -> IntegrationError {
    IntegrationError {
        failure: Failure::NonFiniteStart {
            component,
            name: system.state_name(component),
            in_rhs: true,
        },
        method,
        t: t0,
        y: y0.to_vec(),
        stats,
    }
}
