//! Time-integration benchmark on a representative ~1000-state modal track system.
//!
//! The system (`ModalTrack` below) has the structure and the stiffness of the paper's model
//! (eqs. (4), (6), (7)), simplified where that does not change the integrator's work:
//!
//! - two rails, 33.15 m, 92 mass-normalised bending modes each (pinned–pinned sine shapes, UIC60
//!   EI and mass: ω_j = (jπ/L)² √(EI/m), up to 2.5e4 rad/s), 2 % modal damping;
//! - 51 sleepers at 0.65 m, 6 modes each (rigid bounce and roll on a Winkler bed, 4 free–free
//!   elastic modes, 494–7900 rad/s), 2 % damping;
//! - 102 linear railpads (150 MN/m, 15 kN s/m) joining each rail to each sleeper seat;
//! - two 900 kg wheels, 100 kN static load each, on Hertz springs (1e11 N/m^1.5) at 40 m/s;
//!   wheel 1 has a rounded flat (80 mm long, 0.6 mm deep) that makes it lose contact for
//!   0.7 ms and hit back at 2.75 × the static load, wheel 2 is round;
//! - the model reports its regime (`OdeSystem::regime`: wheel in contact, wheel on its flat);
//! - start from the static equilibrium in the third sleeper bay (as in the paper), 30 ms
//!   simulated (1.2 m), contact forces sampled every 10 µs.
//!
//! 2 × 2 × 92 + 51 × 2 × 6 + 4 = 984 states. Each right-hand side costs two 51 × 92 modal
//! transformations per rail and their transposes (≈ 40 kflop), as in the real model.
//!
//! Accuracy is the largest contact-force error over all samples, relative to the static load,
//! against a reference run of the hand-written Tsit5 at rtol 1e-11 (checked against RK4 at a
//! 0.2 µs step).
//!
//! Run: `cargo bench -p sim-core --bench integrate`. The table is printed first, then criterion
//! measures the main settings once more.
//!
//! # Result and the choice of integrator
//!
//! Measured here (2 cores shared with other builds, load ≈ 4, so times are ±30 %; the
//! right-hand side costs the same 17–23 µs in every method, so the evaluation count is the
//! robust measure of work). diffsol 0.19.0's `tsit45` was run through the same system with
//! `OdeBuilder::<NalgebraMat<f64>>::new().rtol(rtol).atol([atol]).h0(1e-6).rhs(closure)`,
//! `problem.tsit45()`, `set_stop_time(t1)`, `step()` and `interpolate_inplace` at the output
//! times (its right-hand side is an `Fn` closure, so the model sat in a `RefCell`).
//!
//! | method | rtol (atol = rtol/1000) | time (ms) | steps | rejected | rhs evals | max \|F − F_ref\| / W |
//! | --- | --- | ---: | ---: | ---: | ---: | ---: |
//! | tsit5 (ours) | 1e-5 | 88 | 712 | 25 | 4424 | 1.1e-6 |
//! | tsit5 (ours), regime ignored | 1e-5 | 88 | 690 | 11 | 4208 | 1.2e-5 |
//! | diffsol tsit45 | 1e-5 | 110 | 700 | 59 | 4556 | 2.3e-5 |
//! | tsit5 (ours) | 1e-6 | 129 | 1129 | 23 | 6914 | 6.9e-8 |
//! | tsit5 (ours), regime ignored | 1e-6 | 124 | 1115 | 11 | 6758 | 7.0e-7 |
//! | diffsol tsit45 | 1e-6 | 173 | 1104 | 64 | 7010 | 7.7e-7 |
//! | tsit5 (ours) | 1e-7 | 214 | 1791 | 20 | 10868 | 2.8e-8 |
//! | tsit5 (ours), regime ignored | 1e-7 | 201 | 1781 | 10 | 10748 | 9.3e-7 |
//! | diffsol tsit45 | 1e-7 | 287 | 1748 | 82 | 10982 | 1.0e-7 |
//! | tsit5 (ours) | 1e-8 | 382 | 2854 | 18 | 17234 | 1.2e-8 |
//! | tsit5 (ours), regime ignored | 1e-8 | 392 | 2848 | 15 | 17180 | 5.1e-8 |
//! | diffsol tsit45 | 1e-8 | 440 | 2768 | 105 | 17240 | 5.6e-9 |
//! | rk4 | step 5e-6 s | 442 | 6000 | 0 | 24000 | 1.9e-6 |
//! | rk4 | step 2e-6 s | 1012 | 15000 | 0 | 60000 | 9.2e-8 |
//!
//! (criterion, same run: tsit5 at rtol 1e-6 161 ms, diffsol tsit45 162 ms, rk4 at 5 µs 408 ms.)
//!
//! - Per evaluation the two Tsit5 implementations cost the same: the right-hand side dominates.
//! - Given the same information (regime ignored), the two take the same work for the same
//!   tolerance; at rtol 1e-5 and 1e-6 they are equally accurate, at 1e-7 and 1e-8 diffsol's run
//!   was 9 times closer to the reference. The error is set by the few steps that straddle the
//!   loss and return of contact and the flat's ends, where the embedded error estimate is blind,
//!   so it depends on where those steps happen to fall.
//! - With the model's regime reported, the hand-written Tsit5 crosses each contact change with a
//!   ≤ 1 µs step: 4–30 times smaller force errors for 0.3–5 % more work, and it reaches diffsol's
//!   accuracy with ~1.6 times fewer evaluations (rtol 1e-5: 4424 evals for 1.1e-6 vs diffsol's
//!   7010 at rtol 1e-6 for 7.7e-7; rtol 1e-6: 6914 for 6.9e-8 vs 10982 at 1e-7 for 1.0e-7).
//!   diffsol could do the same only through its root finding and a restart per event.
//! - diffsol also cost ≈ 105 s of extra compilation on this 2-core machine (release profile,
//!   measured with `cargo --timings`): 75 s for a second build of faer 0.24 with the feature set
//!   diffsol-la asks for, 27 s for diffsol, diffsol-la, diffsol-nl, petgraph and their small
//!   dependencies.
//!
//! So sim-core uses its own Tsit5 and does not depend on diffsol.

use std::hint::black_box;
use std::ops::ControlFlow;
use std::time::Instant;

use criterion::Criterion;
use sim_core::integrate::{integrate, OdeSystem, SolverSettings, Stats, TimeSpan};

const NR: usize = 92; // rail modes
const NSL: usize = 51; // sleepers
const NS: usize = 6; // modes per sleeper

const RAIL_LEN: f64 = NSL as f64 * 0.65;
const RAIL_EI: f64 = 210e9 * 3.05e-5;
const RAIL_MASS: f64 = 7700.0 * 7.69e-3; // kg/m
const RAIL_ZETA: f64 = 0.02;
const SLEEPER_ZETA: f64 = 0.02;
const PAD_K: f64 = 150e6;
const PAD_C: f64 = 15e3;
const WHEEL_MASS: f64 = 900.0;
const WHEEL_LOAD: f64 = 100e3;
const HERTZ: f64 = 1e11;
const SPEED: f64 = 40.0;
const X0: f64 = 2.0 * 0.65 + 0.325; // middle of the third sleeper bay
const FLAT_START: f64 = X0 + 0.3;
const FLAT_LEN: f64 = 0.08;
const FLAT_DEPTH: f64 = 0.6e-3;
const T_END: f64 = 0.03;
const OUTPUT: f64 = 1e-5;

/// The benchmark system. States: rail r modal displacements then velocities at
/// `r · 2NR`; sleeper s modal displacements then velocities at `4NR + s · 2NS`; wheel heights
/// then velocities at the end.
#[derive(Clone)]
struct ModalTrack {
    rail_omega: Vec<f64>,
    /// Rail mode shapes at the sleepers, `[s · NR + j]`.
    phi: Vec<f64>,
    sleeper_omega: [f64; NS],
    /// Sleeper mode shapes at the two rail seats.
    psi: [[f64; NS]; 2],
    /// Contact force replaced by the static load (for the static solve).
    static_load: bool,
    // Scratch.
    pad: [[f64; NSL]; 2],
    phi_c: [f64; NR],
    /// Right-hand-side evaluations.
    calls: u64,
    /// The regime at the last right-hand side (see `OdeSystem::regime`).
    regime: u64,
}

const W0: usize = 4 * NR + NSL * 2 * NS;
const DIM: usize = W0 + 4;

impl ModalTrack {
    fn new() -> Self {
        let scale = (2.0 / (RAIL_MASS * RAIL_LEN)).sqrt();
        let rail_omega = (1..=NR)
            .map(|j| {
                (j as f64 * std::f64::consts::PI / RAIL_LEN).powi(2) * (RAIL_EI / RAIL_MASS).sqrt()
            })
            .collect();
        let mut phi = vec![0.0; NSL * NR];
        for s in 0..NSL {
            let x = 0.325 + 0.65 * s as f64;
            for j in 0..NR {
                phi[s * NR + j] =
                    scale * ((j + 1) as f64 * std::f64::consts::PI * x / RAIL_LEN).sin();
            }
        }
        // Sleeper: 2.6 m, 410 kg, EI 1.12e7 N m², Winkler bed 3.85e7 N/m²; seats at ±0.75 m.
        let (rho_a, ei, kw): (f64, f64, f64) = (3070.0 * 0.05138, 64e9 * 1.75e-4, 1e8 / 2.6);
        let mut sleeper_omega = [0.0; NS];
        sleeper_omega[0] = (kw / rho_a).sqrt();
        sleeper_omega[1] = (kw / rho_a).sqrt();
        for (k, bl) in [4.730040745, 7.853204624, 10.99560784, 14.13716549]
            .iter()
            .enumerate()
        {
            let beta: f64 = bl / 2.6;
            sleeper_omega[k + 2] = (kw / rho_a + beta.powi(4) * ei / rho_a).sqrt();
        }
        // Mass-normalised shapes at the seats (free–free beam functions).
        let left = [0.04938, -0.04934, 0.004987, -0.044397, -0.064968, -0.053766];
        let right = [0.04938, 0.04934, 0.004987, 0.044397, -0.064968, 0.053766];
        ModalTrack {
            rail_omega,
            phi,
            sleeper_omega,
            psi: [left, right],
            static_load: false,
            pad: [[0.0; NSL]; 2],
            phi_c: [0.0; NR],
            calls: 0,
            regime: 0,
        }
    }

    /// Rigid irregularity of wheel r at position x: a rounded flat on wheel 1.
    fn eta(r: usize, x: f64) -> f64 {
        if r == 0 && (FLAT_START..=FLAT_START + FLAT_LEN).contains(&x) {
            0.5 * FLAT_DEPTH
                * (1.0 - (2.0 * std::f64::consts::PI * (x - FLAT_START) / FLAT_LEN).cos())
        } else {
            0.0
        }
    }

    /// Rail mode shapes at x into `out` (sine recurrence).
    fn shapes_at(x: f64, out: &mut [f64; NR]) {
        let scale = (2.0 / (RAIL_MASS * RAIL_LEN)).sqrt();
        let a = std::f64::consts::PI * x / RAIL_LEN;
        let (s1, c1) = a.sin_cos();
        let (mut prev, mut cur) = (0.0, s1);
        for o in out.iter_mut() {
            *o = scale * cur;
            let next = 2.0 * c1 * cur - prev;
            prev = cur;
            cur = next;
        }
    }

    /// Contact force of wheel r.
    fn contact(&mut self, r: usize, t: f64, y: &[f64]) -> f64 {
        let x = X0 + SPEED * t;
        Self::shapes_at(x, &mut self.phi_c);
        let q = &y[r * 2 * NR..r * 2 * NR + NR];
        let w_rail: f64 = q.iter().zip(&self.phi_c).map(|(a, b)| a * b).sum();
        let delta = w_rail - y[W0 + r] - Self::eta(r, x);
        if delta > 0.0 {
            HERTZ * delta * delta.sqrt()
        } else {
            0.0
        }
    }

    /// Both contact forces at (t, y).
    fn contact_forces(&mut self, t: f64, y: &[f64]) -> [f64; 2] {
        [self.contact(0, t, y), self.contact(1, t, y)]
    }

    /// The static equilibrium under the static loads: rail and sleeper modes from a dense
    /// solve of K q = f (K assembled column by column from the right-hand side), the wheels at
    /// the Hertz approach of the static load.
    fn static_state(&self) -> Vec<f64> {
        let mut sys = self.clone();
        sys.static_load = true;
        let nq: Vec<usize> = (0..2)
            .flat_map(|r| (0..NR).map(move |j| r * 2 * NR + j))
            .chain((0..NSL).flat_map(|s| (0..NS).map(move |k| 4 * NR + s * 2 * NS + k)))
            .collect();
        let acc = |i: usize| if i < 4 * NR { i + NR } else { i + NS };
        let mut y = vec![0.0; DIM];
        let mut f0 = vec![0.0; DIM];
        sys.rhs(0.0, &y, &mut f0);
        let m = nq.len();
        let mut kmat = nalgebra::DMatrix::<f64>::zeros(m, m);
        let mut f = vec![0.0; DIM];
        for (c, &i) in nq.iter().enumerate() {
            y[i] = 1.0;
            sys.rhs(0.0, &y, &mut f);
            y[i] = 0.0;
            for (r, &k) in nq.iter().enumerate() {
                kmat[(r, c)] = f0[acc(k)] - f[acc(k)];
            }
        }
        let rhs = nalgebra::DVector::from_iterator(m, nq.iter().map(|&k| f0[acc(k)]));
        let q = kmat.lu().solve(&rhs).expect("static stiffness is regular");
        for (c, &i) in nq.iter().enumerate() {
            y[i] = q[c];
        }
        let approach = (WHEEL_LOAD / HERTZ).powf(2.0 / 3.0);
        for r in 0..2 {
            Self::shapes_at(X0, &mut sys.phi_c);
            let w_rail: f64 = y[r * 2 * NR..r * 2 * NR + NR]
                .iter()
                .zip(&sys.phi_c)
                .map(|(a, b)| a * b)
                .sum();
            y[W0 + r] = w_rail - approach;
        }
        y
    }
}

impl OdeSystem for ModalTrack {
    fn dim(&self) -> usize {
        DIM
    }

    fn regime(&self) -> u64 {
        self.regime
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.calls += 1;
        for r in 0..2 {
            let base = r * 2 * NR;
            let (q, qd) = (&y[base..base + NR], &y[base + NR..base + 2 * NR]);
            // Railpad forces on the rail (up), eq. (10) without the nonlinear term.
            for s in 0..NSL {
                let phi = &self.phi[s * NR..(s + 1) * NR];
                let (mut wr, mut wrd) = (0.0, 0.0);
                for j in 0..NR {
                    wr += phi[j] * q[j];
                    wrd += phi[j] * qd[j];
                }
                let sb = 4 * NR + s * 2 * NS;
                let (sq, sqd) = (&y[sb..sb + NS], &y[sb + NS..sb + 2 * NS]);
                let psi = &self.psi[r];
                let (mut ws, mut wsd) = (0.0, 0.0);
                for k in 0..NS {
                    ws += psi[k] * sq[k];
                    wsd += psi[k] * sqd[k];
                }
                self.pad[r][s] = PAD_K * (ws - wr) + PAD_C * (wsd - wrd);
            }
            let f = if self.static_load {
                Self::shapes_at(X0, &mut self.phi_c);
                WHEEL_LOAD
            } else {
                self.contact(r, t, y)
            };
            // Regime: bit r while wheel r touches, bit 2 + r while it runs on its flat.
            let x = X0 + SPEED * t;
            let on_flat = r == 0 && (FLAT_START..=FLAT_START + FLAT_LEN).contains(&x);
            let bits = u64::from(f > 0.0) << r | u64::from(on_flat) << (2 + r);
            self.regime = (self.regime & !(0b101 << r)) | bits;
            // Rail modal equations (4).
            let (dq, dqd) = dy[base..base + 2 * NR].split_at_mut(NR);
            dq.copy_from_slice(qd);
            for j in 0..NR {
                let w = self.rail_omega[j];
                dqd[j] = -2.0 * RAIL_ZETA * w * qd[j] - w * w * q[j] - f * self.phi_c[j];
            }
            for s in 0..NSL {
                let fp = self.pad[r][s];
                let phi = &self.phi[s * NR..(s + 1) * NR];
                for j in 0..NR {
                    dqd[j] += fp * phi[j];
                }
            }
            // Wheel, eq. (7) for one unsprung mass under its static load.
            dy[W0 + r] = y[W0 + 2 + r];
            dy[W0 + 2 + r] = if self.static_load {
                0.0
            } else {
                (f - WHEEL_LOAD) / WHEEL_MASS
            };
        }
        // Sleeper modal equations (6).
        for s in 0..NSL {
            let sb = 4 * NR + s * 2 * NS;
            for k in 0..NS {
                let w = self.sleeper_omega[k];
                let (qk, qdk) = (y[sb + k], y[sb + NS + k]);
                dy[sb + k] = qdk;
                dy[sb + NS + k] = -2.0 * SLEEPER_ZETA * w * qdk
                    - w * w * qk
                    - self.psi[0][k] * self.pad[0][s]
                    - self.psi[1][k] * self.pad[1][s];
            }
        }
    }
}

/// A run's contact forces (one pair per sample), work and wall time.
struct Run {
    forces: Vec<[f64; 2]>,
    steps: u64,
    rejected: u64,
    rhs_evals: u64,
    seconds: f64,
}

fn run_ours(y0: &[f64], settings: &SolverSettings) -> Run {
    let mut sys = ModalTrack::new();
    let mut forces = Vec::with_capacity((T_END / OUTPUT) as usize + 2);
    let mut obs = |s: &mut ModalTrack, t: f64, y: &[f64]| {
        forces.push(s.contact_forces(t, y));
        ControlFlow::Continue(())
    };
    let start = Instant::now();
    let out = integrate(
        &mut sys,
        settings,
        &TimeSpan::new(0.0, T_END, OUTPUT),
        y0,
        &mut obs,
    )
    .expect("benchmark integration succeeds");
    let seconds = start.elapsed().as_secs_f64();
    let Stats {
        accepted_steps,
        rejected_steps,
        ..
    } = out.stats;
    Run {
        forces,
        steps: accepted_steps,
        rejected: rejected_steps,
        rhs_evals: sys.calls,
        seconds,
    }
}

/// Largest contact-force difference over all samples, relative to the static load.
fn force_error(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| [(x[0] - y[0]).abs(), (x[1] - y[1]).abs()])
        .fold(0.0, f64::max)
        / WHEEL_LOAD
}

fn best_of<F: FnMut() -> Run>(n: usize, mut f: F) -> Run {
    let mut best = f();
    for _ in 1..n {
        let r = f();
        if r.seconds < best.seconds {
            best = r;
        }
    }
    best
}

fn unbounded(rtol: f64, atol: f64) -> SolverSettings {
    let mut s = SolverSettings::tsit5(rtol, atol);
    s.tsit5.max_step_s = f64::INFINITY;
    s
}

/// The work–precision table (printed before the criterion measurements).
fn report(y0: &[f64]) {
    let reference = run_ours(y0, &unbounded(1e-11, 1e-15));
    let check = run_ours(y0, &SolverSettings::rk4(2e-7));
    let peak = reference.forces.iter().map(|f| f[0]).fold(0.0, f64::max);
    let unloaded = reference.forces.iter().filter(|f| f[0] == 0.0).count();
    println!(
        "reference: tsit5 rtol 1e-11, {} steps; vs rk4 at 0.2 µs: {:.1e}; peak force {:.0} kN, \
         {} of {} samples without contact",
        reference.steps,
        force_error(&reference.forces, &check.forces),
        peak / 1e3,
        unloaded,
        reference.forces.len()
    );
    println!(
        "| method | setting | time per run (ms) | steps | rejected | rhs evals | max |F − F_ref| / W |"
    );
    println!("| --- | --- | ---: | ---: | ---: | ---: | ---: |");
    let row = |name: &str, setting: String, r: &Run| {
        println!(
            "| {name} | {setting} | {:.1} | {} | {} | {} | {:.1e} |",
            r.seconds * 1e3,
            r.steps,
            r.rejected,
            r.rhs_evals,
            force_error(&r.forces, &reference.forces)
        );
    };
    for rtol in [1e-4, 1e-5, 1e-6, 1e-7, 1e-8] {
        let atol = rtol * 1e-3;
        let r = best_of(3, || run_ours(y0, &unbounded(rtol, atol)));
        row(
            "tsit5 (ours)",
            format!("rtol {rtol:.0e}, atol {atol:.0e}"),
            &r,
        );
        let blind = SolverSettings {
            switch_step_s: 0.0,
            ..unbounded(rtol, atol)
        };
        let r = best_of(3, || run_ours(y0, &blind));
        row(
            "tsit5 (ours), regime ignored",
            format!("rtol {rtol:.0e}, atol {atol:.0e}"),
            &r,
        );
    }
    let defaults = SolverSettings::default();
    let r = best_of(3, || run_ours(y0, &defaults));
    row(
        "tsit5 (ours)",
        "defaults (rtol 1e-6, atol 1e-9, max step 1e-4 s)".into(),
        &r,
    );
    for step in [1e-5, 5e-6, 2e-6, 1e-6] {
        let r = best_of(3, || run_ours(y0, &SolverSettings::rk4(step)));
        row("rk4", format!("step {step:.0e} s"), &r);
    }
}

fn main() {
    let y0 = ModalTrack::new().static_state();
    // The table only under `cargo bench` (not `cargo test --benches`).
    if std::env::args().any(|a| a == "--bench") {
        report(&y0);
    }
    let mut c = Criterion::default().sample_size(10).configure_from_args();
    let mut g = c.benchmark_group("modal_track_984_states_30ms");
    g.bench_function("tsit5_rtol1e-6", |b| {
        b.iter(|| run_ours(black_box(&y0), &unbounded(1e-6, 1e-9)).steps)
    });
    g.bench_function("rk4_step5e-6", |b| {
        b.iter(|| run_ours(black_box(&y0), &SolverSettings::rk4(5e-6)).steps)
    });
    g.finish();
    c.final_summary();
}
