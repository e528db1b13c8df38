//! Tests of the integrators against closed forms, exact amplification factors and invariants.

use std::f64::consts::PI;
use std::ops::ControlFlow;

use super::rk4::Rk4Work;
use super::tsit5::{self, Tsit5Work};
use super::*;

fn oscillator(omega: f64) -> FnSystem<impl FnMut(f64, &[f64], &mut [f64])> {
    FnSystem::new(2, move |_t, y: &[f64], dy: &mut [f64]| {
        dy[0] = y[1];
        dy[1] = -omega * omega * y[0];
    })
}

/// y' = y cos t, y(0) = 1: y = exp(sin t).
fn exp_sin() -> FnSystem<impl FnMut(f64, &[f64], &mut [f64])> {
    FnSystem::new(1, |t, y: &[f64], dy: &mut [f64]| dy[0] = y[0] * t.cos())
}

/// `e` as the user is shown it: its message with the front end's advice
/// ([`crate::io::hints::render`]).
fn advised(e: &IntegrationError) -> String {
    crate::io::hints::render(&SimError::Integration(Box::new(e.clone())))
}

fn run(
    sys: &mut dyn OdeSystem,
    settings: &SolverSettings,
    span: TimeSpan,
    y0: &[f64],
) -> (Result<Outcome, Box<IntegrationError>>, Recorder) {
    let mut rec = Recorder::all();
    let r = integrate(sys, settings, &span, y0, &mut rec);
    (r, rec)
}

fn tight() -> SolverSettings {
    SolverSettings {
        tsit5: Tsit5Settings {
            rtol: 1e-10,
            atol: 1e-13,
            max_step_s: f64::INFINITY,
        },
        ..Default::default()
    }
}

// ---------------------------------------------------------------------------------------------
// Tableau
// ---------------------------------------------------------------------------------------------

#[test]
fn tsit5_tableau_satisfies_the_order_conditions() {
    use tsit5::*;
    let c = [0.0, C2, C3, C4, C5, 1.0, 1.0];
    let a: [[f64; 7]; 7] = [
        [0.0; 7],
        [A21, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [A31, A32, 0.0, 0.0, 0.0, 0.0, 0.0],
        [A41, A42, A43, 0.0, 0.0, 0.0, 0.0],
        [A51, A52, A53, A54, 0.0, 0.0, 0.0],
        [A61, A62, A63, A64, A65, 0.0, 0.0],
        [B1, B2, B3, B4, B5, B6, 0.0],
    ];
    let b = [B1, B2, B3, B4, B5, B6, 0.0];
    let e = [E1, E2, E3, E4, E5, E6, E7];
    let bhat: Vec<f64> = b.iter().zip(&e).map(|(b, e)| b - e).collect();
    let dot = |w: &[f64], f: &dyn Fn(usize) -> f64| (0..7).map(|i| w[i] * f(i)).sum::<f64>();
    let ac = |i: usize| (0..7).map(|j| a[i][j] * c[j]).sum::<f64>();
    let ac2 = |i: usize| (0..7).map(|j| a[i][j] * c[j] * c[j]).sum::<f64>();
    let aac = |i: usize| (0..7).map(|j| a[i][j] * ac(j)).sum::<f64>();
    // Row sums.
    for i in 0..7 {
        assert!((a[i].iter().sum::<f64>() - c[i]).abs() < 1e-15, "row {i}");
    }
    // Order 5 for b (all 17 conditions are implied by these and the row sums for this family;
    // we check the ones that involve every stage).
    let tol = 1e-12;
    let conds5: [(&dyn Fn(usize) -> f64, f64); 9] = [
        (&|_| 1.0, 1.0),
        (&|i| c[i], 1.0 / 2.0),
        (&|i| c[i].powi(2), 1.0 / 3.0),
        (&|i| ac(i), 1.0 / 6.0),
        (&|i| c[i].powi(3), 1.0 / 4.0),
        (&|i| c[i] * ac(i), 1.0 / 8.0),
        (&|i| ac2(i), 1.0 / 12.0),
        (&|i| aac(i), 1.0 / 24.0),
        (&|i| c[i].powi(4), 1.0 / 5.0),
    ];
    for (k, (f, v)) in conds5.iter().enumerate() {
        assert!(
            (dot(&b, f) - v).abs() < tol,
            "b, condition {k}: {}",
            dot(&b, f)
        );
    }
    // Order 4 for the embedded b̂ (the first eight conditions).
    for (k, (f, v)) in conds5.iter().take(8).enumerate() {
        assert!((dot(&bhat, f) - v).abs() < tol, "b̂, condition {k}");
    }
    // The pair differs: b̂ is not 5th order.
    assert!((dot(&bhat, &|i| c[i].powi(4)) - 0.2).abs() > 1e-4);
    // Dense output: b(1) = b, and the quadrature conditions of order 4 hold at every θ.
    let w1 = dense_weights(1.0);
    for i in 0..7 {
        assert!((w1[i] - b[i]).abs() < 1e-13, "b_{i}(1)");
    }
    for theta in [0.1, 0.37, 0.5, 0.9] {
        let w = dense_weights(theta);
        for p in 0..4 {
            let s: f64 = (0..7).map(|i| w[i] * c[i].powi(p)).sum();
            let exact = theta.powi(p + 1) / (p + 1) as f64;
            assert!((s - exact).abs() < tol, "θ = {theta}, p = {p}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Convergence order
// ---------------------------------------------------------------------------------------------

/// Error at t = 2 of `steps` fixed Tsit5 steps on y' = y cos t.
fn tsit5_fixed_step_error(steps: usize) -> f64 {
    let mut sys = exp_sin();
    let mut w = Tsit5Work::new(&sys, &[1.0], 1.0);
    let h = 2.0 / steps as f64;
    for s in 0..steps {
        let t = s as f64 * h;
        sys.rhs(t, &w.y, &mut w.k[0]);
        w.attempt(&mut sys, t, h, 1.0);
        w.advance(0);
    }
    (w.y[0] - 2f64.sin().exp()).abs()
}

/// Global error at t = 100 of fixed Tsit5 steps h on x'' = −x, x(0) = 1.
fn tsit5_fixed_step_oscillator_error(h: f64) -> f64 {
    let mut sys = oscillator(1.0);
    let mut w = Tsit5Work::new(&sys, &[1.0, 0.0], 1.0);
    let steps = (100.0 / h).round() as usize;
    for s in 0..steps {
        let t = s as f64 * h;
        sys.rhs(t, &w.y, &mut w.k[0]);
        w.attempt(&mut sys, t, h, 1.0);
        w.advance(0);
    }
    let t = steps as f64 * h;
    ((w.y[0] - t.cos()).powi(2) + (w.y[1] + t.sin()).powi(2)).sqrt()
}

#[test]
fn tsit5_is_fifth_order_error_ratio_32_when_halving_the_step() {
    // On x'' = −x one step multiplies (x, ẋ) by R(ih), R(z) − e^z = 4.33e-5 z^6 − 1.98e-4 z^7 + …
    // (the tableau test checks the coefficients). The z^7 term is out of phase with the z^6 term
    // on the imaginary axis, so the ratio is 32 to within 1 % already at h = 0.02.
    let (e1, e2) = (
        tsit5_fixed_step_oscillator_error(0.02),
        tsit5_fixed_step_oscillator_error(0.01),
    );
    assert!(e2 > 1e-13, "errors must stay above round-off: {e2}");
    assert!((30.0..34.0).contains(&(e1 / e2)), "ratio {}", e1 / e2);
    // Nonlinear problem y' = y cos t, global error at t = 2. Tsit5's leading error term is small
    // by design, so at these steps the next one still shows: the observed order lies between
    // 5 and 6 and falls towards 5 as h shrinks.
    let e1 = tsit5_fixed_step_error(20);
    let e2 = tsit5_fixed_step_error(40);
    let e3 = tsit5_fixed_step_error(80);
    let (p1, p2) = ((e1 / e2).log2(), (e2 / e3).log2());
    assert!(e3 > 1e-14, "errors must stay above round-off: {e3}");
    assert!(
        (5.0..6.0).contains(&p1) && (5.0..6.0).contains(&p2),
        "orders {p1}, {p2}"
    );
    assert!(p2 < p1, "orders {p1}, {p2}");
}

#[test]
fn rk4_is_fourth_order_error_ratio_16_when_halving_the_step() {
    let err = |h: f64| {
        let (r, _) = run(
            &mut exp_sin(),
            &SolverSettings::rk4(h),
            TimeSpan::new(0.0, 2.0, 0.5),
            &[1.0],
        );
        (r.unwrap().y[0] - 2f64.sin().exp()).abs()
    };
    let (e1, e2, e3) = (err(0.05), err(0.025), err(0.0125));
    let (r1, r2) = (e1 / e2, e2 / e3);
    assert!((15.0..17.0).contains(&r2), "ratios {r1}, {r2}");
    assert!((14.0..18.0).contains(&r1), "ratios {r1}, {r2}");
}

#[test]
fn tsit5_error_shrinks_with_the_tolerance() {
    let err = |rtol: f64| {
        let s = SolverSettings {
            tsit5: Tsit5Settings {
                rtol,
                atol: rtol * 1e-3,
                max_step_s: f64::INFINITY,
            },
            ..Default::default()
        };
        let (r, _) = run(&mut exp_sin(), &s, TimeSpan::new(0.0, 10.0, 1.0), &[1.0]);
        (r.unwrap().y[0] - 10f64.sin().exp()).abs() / 10f64.sin().exp()
    };
    let (e6, e9) = (err(1e-6), err(1e-9));
    assert!(e6 < 1e-5, "{e6}");
    assert!(e9 < 1e-8, "{e9}");
    assert!(e6 / e9 > 100.0, "{e6} {e9}");
}

// ---------------------------------------------------------------------------------------------
// Invariants and closed forms
// ---------------------------------------------------------------------------------------------

#[test]
fn rk4_oscillator_energy_follows_the_exact_amplification_factor() {
    // For x'' = -ω² x, one RK4 step multiplies the energy by
    // |R(iωh)|² = (1 − z²/2 + z⁴/24)² + (z − z³/6)², z = ωh.
    let omega = 3.0;
    let period = 2.0 * PI / omega;
    let h = period / 40.0;
    let (r, rec) = run(
        &mut oscillator(omega),
        &SolverSettings::rk4(h),
        TimeSpan::new(0.0, 50.0 * period, period),
        &[1.0, 0.0],
    );
    let out = r.unwrap();
    assert_eq!(out.stats.accepted_steps, 50 * 40);
    let z = omega * h;
    let amp2 = (1.0 - z * z / 2.0 + z.powi(4) / 24.0).powi(2) + (z - z.powi(3) / 6.0).powi(2);
    let energy = |y: &[f64]| omega * omega * y[0] * y[0] + y[1] * y[1];
    let e0 = energy(rec.sample(0));
    for k in 0..rec.len() {
        let expect = e0 * amp2.powi(40 * k as i32);
        let got = energy(rec.sample(k));
        assert!(
            ((got - expect) / expect).abs() < 1e-12,
            "period {k}: {got} vs {expect}"
        );
    }
    // RK4 is dissipative on the imaginary axis.
    assert!(amp2 < 1.0 && energy(&out.y) < e0);
}

#[test]
fn tsit5_oscillator_energy_drift_is_bounded_by_the_tolerance() {
    let omega = 2.0 * PI; // period 1 s
    let drift = |rtol: f64| {
        let s = SolverSettings {
            tsit5: Tsit5Settings {
                rtol,
                atol: rtol,
                max_step_s: f64::INFINITY,
            },
            ..Default::default()
        };
        let (r, rec) = run(
            &mut oscillator(omega),
            &s,
            TimeSpan::new(0.0, 100.0, 1.0),
            &[1.0, 0.0],
        );
        let out = r.unwrap();
        let energy = |y: &[f64]| omega * omega * y[0] * y[0] + y[1] * y[1];
        let e0 = energy(rec.sample(0));
        let worst = (0..rec.len())
            .map(|k| ((energy(rec.sample(k)) - e0) / e0).abs())
            .fold(0.0, f64::max);
        (worst, out.stats.accepted_steps)
    };
    let (d6, n6) = drift(1e-6);
    let (d9, n9) = drift(1e-9);
    // Each accepted step's local error is below the tolerance (in the weighted RMS norm), so the
    // relative energy error is at most about 2 × steps × rtol; in practice far less.
    assert!(d6 < 2.0 * n6 as f64 * 1e-6, "{d6} after {n6} steps");
    assert!(d9 < 2.0 * n9 as f64 * 1e-9, "{d9} after {n9} steps");
    assert!(d6 < 1e-3 && d9 < 1e-6, "{d6} {d9}");
    assert!(d6 / d9 > 100.0, "{d6} {d9}");
}

#[test]
fn exponential_decay_matches_the_closed_form() {
    let rates = [1.0, 50.0, 400.0];
    let decay = || {
        FnSystem::new(3, move |_t, y: &[f64], dy: &mut [f64]| {
            for i in 0..3 {
                dy[i] = -rates[i] * y[i];
            }
        })
    };
    let span = TimeSpan::new(0.0, 0.2, 0.01);
    // Tsit5: relative error in the slowest component, absolute in the others.
    let s = SolverSettings {
        tsit5: Tsit5Settings {
            rtol: 1e-9,
            atol: 1e-12,
            max_step_s: f64::INFINITY,
        },
        ..Default::default()
    };
    let (r, rec) = run(&mut decay(), &s, span, &[1.0; 3]);
    r.unwrap();
    assert_eq!(rec.len(), 21);
    for k in 0..rec.len() {
        let t = rec.t[k];
        for (rate, &got) in rates.iter().zip(rec.sample(k)) {
            let exact = (-rate * t).exp();
            assert!(
                (got - exact).abs() < 1e-8 * exact + 1e-11,
                "t = {t}, rate {rate}: {got} vs {exact}"
            );
        }
    }
    // RK4 on a linear problem: y_n = R(−λh)^n y_0 exactly, R(z) = 1 + z + z²/2 + z³/6 + z⁴/24.
    let h = 1e-3;
    let (r, rec) = run(&mut decay(), &SolverSettings::rk4(h), span, &[1.0; 3]);
    r.unwrap();
    for k in 0..rec.len() {
        for (rate, &got) in rates.iter().zip(rec.sample(k)) {
            let z = -rate * h;
            let amp = 1.0 + z + z * z / 2.0 + z.powi(3) / 6.0 + z.powi(4) / 24.0;
            let expect = amp.powi(10 * k as i32);
            assert!(
                (got - expect).abs() <= 1e-13 * expect.abs() + 1e-300,
                "{got} vs {expect}"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Output sampling
// ---------------------------------------------------------------------------------------------

#[test]
fn samples_fall_exactly_on_the_requested_times() {
    for settings in [tight(), SolverSettings::rk4(1e-3)] {
        // t1 off the grid: samples at 0.1 + 0.07 k, k = 0..=12.
        let span = TimeSpan::new(0.1, 1.0, 0.07);
        let (r, rec) = run(
            &mut oscillator(1.0),
            &settings,
            span,
            &[0.1f64.cos(), -0.1f64.sin()],
        );
        let out = r.unwrap();
        assert_eq!(rec.len(), 13, "{:?}", settings.method);
        for k in 0..rec.len() {
            assert_eq!(rec.t[k], 0.1 + k as f64 * 0.07);
            assert!((rec.sample(k)[0] - rec.t[k].cos()).abs() < 1e-9);
        }
        assert_eq!(out.t, 1.0);
        assert!((out.y[0] - 1f64.cos()).abs() < 1e-9);
        assert_eq!(out.stats.samples, 13);

        // t1 on the grid: the last sample is t1 itself.
        let span = TimeSpan::new(0.0, 1.0, 0.1);
        let (r, rec) = run(&mut oscillator(1.0), &settings, span, &[1.0, 0.0]);
        r.unwrap();
        assert_eq!(rec.len(), 11);
        assert_eq!(*rec.t.last().unwrap(), 1.0);
    }
}

#[test]
fn dense_output_is_accurate_between_steps() {
    // Steps of ~0.5 s, samples every 0.01 s: nearly all samples come from the interpolant.
    let s = SolverSettings {
        tsit5: Tsit5Settings {
            rtol: 1e-10,
            atol: 1e-12,
            max_step_s: f64::INFINITY,
        },
        ..Default::default()
    };
    let (r, rec) = run(&mut exp_sin(), &s, TimeSpan::new(0.0, 10.0, 0.01), &[1.0]);
    let out = r.unwrap();
    assert!(out.stats.accepted_steps < 400, "{:?}", out.stats);
    assert_eq!(rec.len(), 1001);
    let worst = (0..rec.len())
        .map(|k| (rec.sample(k)[0] - rec.t[k].sin().exp()).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-8, "{worst}");
}

#[test]
fn the_observer_can_stop_the_run_when_the_vehicle_reaches_a_position() {
    // x' = 30 m/s from x = 0; stop at the first sample with x ≥ 1 m: t = 0.034 s.
    let mut sys = FnSystem::new(1, |_t, _y: &[f64], dy: &mut [f64]| dy[0] = 30.0);
    for settings in [SolverSettings::default(), SolverSettings::rk4(1e-4)] {
        let mut times = Vec::new();
        let mut obs = |_: &mut _, t: f64, y: &[f64]| {
            times.push(t);
            if y[0] >= 1.0 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        };
        let span = TimeSpan::new(0.0, 1.0, 1e-3);
        let out = integrate(&mut sys, &settings, &span, &[0.0], &mut obs).unwrap();
        assert!(out.stopped_early);
        assert!((out.t - 0.034).abs() < 1e-12, "{}", out.t);
        assert!((out.y[0] - 1.02).abs() < 1e-9);
        assert_eq!(times.len(), 35);
        assert_eq!(out.stats.samples, 35);
    }
}

// ---------------------------------------------------------------------------------------------
// Failures
// ---------------------------------------------------------------------------------------------

/// y' = y², y(0) = 1: y = 1/(1 − t), blows up at t = 1.
fn blow_up() -> FnSystem<impl FnMut(f64, &[f64], &mut [f64])> {
    FnSystem::new(1, |_t, y: &[f64], dy: &mut [f64]| dy[0] = y[0] * y[0])
}

#[test]
fn tsit5_blow_up_stops_with_step_too_small_and_keeps_the_samples() {
    let span = TimeSpan::new(0.0, 2.0, 0.1);
    let (r, rec) = run(&mut blow_up(), &SolverSettings::default(), span, &[1.0]);
    let e = r.unwrap_err();
    assert!(
        matches!(e.failure, Failure::StepTooSmall { .. }),
        "{:?}",
        e.failure
    );
    assert!((e.t - 1.0).abs() < 1e-6, "{}", e.t);
    assert!(e.to_string().contains("t = 1.000000") || e.to_string().contains("t = 0.99999"));
    assert!(e.y[0] > 1e6, "{:?}", e.y);
    // Every sample before the blow-up was delivered, and is right (the numerical solution may
    // pass t = 1 by a hair and deliver that sample too).
    assert!(rec.len() == 10 || rec.len() == 11, "{}", rec.len());
    assert_eq!(e.stats.samples, rec.len() as u64);
    for k in 0..10 {
        let exact = 1.0 / (1.0 - rec.t[k]);
        assert!((rec.sample(k)[0] - exact).abs() < 1e-5 * exact);
    }
    let msg = e.to_string();
    assert!(msg.contains("step size fell"), "{msg}");
    assert!(msg.contains("output samples were written"), "{msg}");
    // The integrator names no setting; the front end's advice does, before the samples note.
    assert!(!msg.contains("solver."), "{msg}");
    let advised = advised(&e);
    assert!(advised.contains("solver.min_step_s"), "{advised}");
    assert!(advised.contains("solver.method = \"rk4\""), "{advised}");
    assert!(
        advised.ends_with("output samples were written before the failure)"),
        "{advised}"
    );
}

#[test]
fn rk4_blow_up_reports_a_non_finite_state_and_keeps_the_samples() {
    let span = TimeSpan::new(0.0, 2.0, 0.1);
    let (r, rec) = run(&mut blow_up(), &SolverSettings::rk4(0.01), span, &[1.0]);
    let e = r.unwrap_err();
    assert!(
        matches!(e.failure, Failure::NonFiniteState { component: 0, .. }),
        "{:?}",
        e.failure
    );
    assert!(e.t > 0.9 && e.t < 1.5, "{}", e.t);
    assert!(rec.len() >= 10);
    for k in 0..10 {
        let exact = 1.0 / (1.0 - rec.t[k]);
        assert!((rec.sample(k)[0] - exact).abs() < 1e-3 * exact);
    }
    assert!(e.y[0].is_finite());
    assert!(e.to_string().contains("state 0 became NaN or infinite"));
}

#[test]
fn rk4_beyond_its_stability_limit_reports_a_non_finite_state() {
    // ω h = 3 > 2.83: |R| ≈ 1.5 per step, overflow after ~1750 steps.
    let omega = 1000.0;
    let span = TimeSpan::new(0.0, 10.0, 0.003);
    let (r, rec) = run(
        &mut oscillator(omega),
        &SolverSettings::rk4(3e-3),
        span,
        &[1.0, 0.0],
    );
    let e = r.unwrap_err();
    assert!(matches!(e.failure, Failure::NonFiniteState { .. }));
    assert!(e.stats.accepted_steps > 1000 && e.stats.accepted_steps < 2500);
    assert_eq!(rec.len() as u64, e.stats.accepted_steps + 1);
    assert!(!e.to_string().contains("solver."), "{e}");
    assert!(
        advised(&e).contains("halve solver.step_s"),
        "{}",
        advised(&e)
    );
}

#[test]
fn a_right_hand_side_that_turns_nan_is_reported() {
    let mut sys = FnSystem::new(1, |t, _y: &[f64], dy: &mut [f64]| {
        dy[0] = if t > 0.5 { f64::NAN } else { 1.0 }
    });
    let span = TimeSpan::new(0.0, 1.0, 0.1);
    let (r, rec) = run(&mut sys, &SolverSettings::default(), span, &[0.0]);
    let e = r.unwrap_err();
    assert!(
        matches!(e.failure, Failure::NonFiniteRhs { .. }),
        "{:?}",
        e.failure
    );
    assert!((e.t - 0.5).abs() < 1e-9, "{}", e.t);
    // Samples at 0, 0.1, ..., 0.4; the one at 0.5 would need a step to end exactly there.
    assert_eq!(rec.len(), 5);
    assert!(e.to_string().contains("NaN"));

    let (r, _) = run(&mut sys, &SolverSettings::rk4(1e-3), span, &[0.0]);
    assert!(matches!(
        r.unwrap_err().failure,
        Failure::NonFiniteState { .. }
    ));
}

#[test]
fn invalid_inputs_are_rejected_before_any_work() {
    let span = TimeSpan::new(0.0, 1.0, 0.1);
    let (r, rec) = run(
        &mut oscillator(1.0),
        &SolverSettings::default(),
        span,
        &[1.0],
    );
    assert!(matches!(r.unwrap_err().failure, Failure::Invalid { .. }));
    assert!(rec.is_empty());
    let (r, _) = run(
        &mut oscillator(1.0),
        &SolverSettings::default(),
        span,
        &[f64::NAN, 0.0],
    );
    assert!(matches!(
        r.unwrap_err().failure,
        Failure::NonFiniteStart {
            component: 0,
            in_rhs: false,
            ..
        }
    ));
    let (r, _) = run(
        &mut oscillator(1.0),
        &SolverSettings::default(),
        TimeSpan::new(1.0, 1.0, 0.1),
        &[1.0, 0.0],
    );
    let e: SimError = r.unwrap_err().into();
    assert!(e.to_string().contains("t1 > t0"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// Non-smooth contact
// ---------------------------------------------------------------------------------------------

/// Ball dropped from height `h0` at rest onto a linear one-sided spring, ÿ = −g + ω² max(−y, 0):
/// the exact periodic solution (free flight, a half-oscillation about y = −g/ω², free flight).
fn bounce_exact(t: f64, h0: f64, g: f64, omega: f64) -> f64 {
    let t_fall = (2.0 * h0 / g).sqrt();
    let v0 = (2.0 * g * h0).sqrt();
    let s = g / (omega * omega);
    let phi = (v0 * omega / g).atan();
    let r = (s * s + (v0 / omega).powi(2)).sqrt();
    let t_contact = (2.0 * PI - 2.0 * phi) / omega;
    let tau = t % (2.0 * t_fall + t_contact);
    if tau < t_fall {
        h0 - 0.5 * g * tau * tau
    } else if tau < t_fall + t_contact {
        r * (omega * (tau - t_fall) + phi).cos() - s
    } else {
        let u = tau - t_fall - t_contact;
        v0 * u - 0.5 * g * u * u
    }
}

/// Worst position error against the exact solution over three bounces of a 10 mm drop on a
/// linear one-sided spring (ω = 2000 rad/s), and the final height.
fn linear_bounce_error(settings: &SolverSettings, report_regime: bool) -> (f64, f64, Stats) {
    let (g, omega, h0): (f64, f64, f64) = (9.81, 2000.0, 0.01);
    let v0 = (2.0 * g * h0).sqrt();
    let period = 2.0 * (2.0 * h0 / g).sqrt() + (2.0 * PI - 2.0 * (v0 * omega / g).atan()) / omega;
    let span = TimeSpan::new(0.0, 3.0 * period, 5e-5);
    let mut ball = Ball::new(g, omega * omega, 1.0, report_regime);
    let (r, rec) = run(&mut ball, settings, span, &[h0, 0.0]);
    let out = r.unwrap();
    let worst = (0..rec.len())
        .map(|k| (rec.sample(k)[0] - bounce_exact(rec.t[k], h0, g, omega)).abs())
        .fold(0.0, f64::max);
    (worst, (out.y[0] - h0).abs(), out.stats)
}

#[test]
fn ball_on_a_stiff_one_sided_spring_passes_loss_of_contact_with_bounded_error() {
    let tsit5 = SolverSettings {
        tsit5: Tsit5Settings {
            rtol: 1e-8,
            atol: 1e-11,
            ..Default::default()
        },
        ..Default::default()
    };
    // Contact changes reported: six crossings with steps ≤ 1 µs; the error over ~2800 steps
    // stays below 1e-6 of the 10 mm drop, and the ball returns to its drop height.
    let (worst, end, st) = linear_bounce_error(&tsit5, true);
    assert!(worst < 1e-8 && end < 1e-8, "worst {worst}, end {end}");
    assert_eq!(st.regime_changes, 6);
    // Not reported: still bounded, but the steps across the kinks cost accuracy.
    let (worst_blind, end_blind, _) = linear_bounce_error(&tsit5, false);
    assert!(
        worst_blind < 1e-6 && end_blind < 1e-6,
        "{worst_blind} {end_blind}"
    );
    assert!(worst_blind > 10.0 * worst, "{worst_blind} vs {worst}");
    // Fixed-step RK4 at 2 µs (ω h = 0.004).
    let (worst, end, _) = linear_bounce_error(&SolverSettings::rk4(2e-6), false);
    assert!(worst < 1e-7 && end < 1e-7, "rk4: worst {worst}, end {end}");
}

/// Ball on a one-sided spring, ÿ = −g + κ max(−y, 0)^p (p = 1 linear, p = 1.5 Hertz),
/// optionally reporting contact as its regime.
struct Ball {
    g: f64,
    kappa: f64,
    power: f64,
    report_regime: bool,
    in_contact: bool,
}

impl Ball {
    fn new(g: f64, kappa: f64, power: f64, report_regime: bool) -> Self {
        Ball {
            g,
            kappa,
            power,
            report_regime,
            in_contact: false,
        }
    }
}

impl OdeSystem for Ball {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        let delta = (-y[0]).max(0.0);
        self.in_contact = delta > 0.0;
        dy[0] = y[1];
        dy[1] = -self.g
            + self.kappa
                * if self.power == 1.0 {
                    delta
                } else {
                    delta * delta.sqrt()
                };
    }
    fn regime(&self) -> u64 {
        u64::from(self.report_regime && self.in_contact)
    }
}

/// Worst relative drift of the invariant ½ẏ² + g y + (2/5) κ max(−y, 0)^2.5 over 4 bounces.
fn hertz_ball_energy_drift(report_regime: bool, max_step_s: f64) -> (f64, Stats) {
    // κ: a 900 kg wheel on a 1e11 N/m^1.5 Hertz spring (≈ 1.4e3 rad/s at the peak of contact).
    let (g, kappa, h0) = (9.81, 1e11 / 900.0, 1e-3);
    let mut ball = Ball::new(g, kappa, 1.5, report_regime);
    let energy =
        |y: &[f64]| 0.5 * y[1] * y[1] + g * y[0] + 0.4 * kappa * (-y[0]).max(0.0).powf(2.5);
    let settings = SolverSettings {
        tsit5: Tsit5Settings {
            rtol: 1e-8,
            atol: 1e-12,
            max_step_s,
        },
        ..Default::default()
    };
    let t_end = 4.0 * 2.0 * (2.0 * h0 / g).sqrt();
    let span = TimeSpan::new(0.0, t_end, 1e-5);
    let (r, rec) = run(&mut ball, &settings, span, &[h0, 0.0]);
    let out = r.unwrap();
    let e0 = energy(&[h0, 0.0]);
    let worst = (0..rec.len())
        .map(|k| ((energy(rec.sample(k)) - e0) / e0).abs())
        .fold(0.0, f64::max);
    // It did bounce: four contact phases.
    let contacts = (1..rec.len())
        .filter(|&k| rec.sample(k - 1)[0] > 0.0 && rec.sample(k)[0] <= 0.0)
        .count();
    assert_eq!(contacts, 4);
    (worst, out.stats)
}

#[test]
fn hertz_ball_keeps_its_energy_through_impacts_when_contact_changes_are_reported() {
    // Reported regime: every contact change is crossed with a step ≤ 1 µs, and the energy is
    // kept to within 30 × rtol over ~1300 steps.
    let (drift, st) = hertz_ball_energy_drift(true, 1e-4);
    assert!(drift < 3e-7, "relative energy drift {drift}");
    assert_eq!(st.regime_changes, 8, "{st:?}");
    // Without it the steps that straddle contact onset (F ∝ δ^1.5) carry an error the embedded
    // estimate underrates: bounded, but set by the step length rather than the tolerance.
    let (drift_blind, _) = hertz_ball_energy_drift(false, 1e-4);
    assert!(drift_blind < 1e-4, "relative energy drift {drift_blind}");
    assert!(drift_blind > 10.0 * drift, "{drift_blind} vs {drift}");
    let (drift_short, _) = hertz_ball_energy_drift(false, 1e-5);
    assert!(
        drift_short < drift_blind / 10.0,
        "{drift_short} vs {drift_blind}"
    );
}

// ---------------------------------------------------------------------------------------------
// Counters, bounds, settings
// ---------------------------------------------------------------------------------------------

#[test]
fn stats_count_every_right_hand_side_evaluation() {
    let span = TimeSpan::new(0.0, 10.0, 0.5);
    let count = |settings: &SolverSettings| {
        let mut calls = 0u64;
        let st = {
            let mut sys = FnSystem::new(2, |_t, y: &[f64], dy: &mut [f64]| {
                calls += 1;
                dy[0] = y[1];
                dy[1] = -y[0];
            });
            run(&mut sys, settings, span, &[1.0, 0.0]).0.unwrap().stats
        };
        (calls, st)
    };
    let (calls, st) = count(&tight());
    assert_eq!(calls, st.rhs_evals);
    // FSAL: 6 per attempt, plus the first and the starting-step evaluation.
    assert_eq!(
        st.rhs_evals,
        6 * (st.accepted_steps + st.rejected_steps) + 2
    );

    let (calls, st) = count(&SolverSettings::rk4(0.03));
    assert_eq!(calls, st.rhs_evals);
    assert_eq!(st.accepted_steps, 20 * 17); // ceil(0.5 / 0.03) = 17 steps per interval
    assert_eq!(st.rhs_evals, 4 * st.accepted_steps);
    assert_eq!(st.rejected_steps, 0);
}

#[test]
fn steps_stay_within_the_maximum_step() {
    let s = SolverSettings {
        tsit5: Tsit5Settings {
            max_step_s: 0.01,
            ..tight().tsit5
        },
        ..tight()
    };
    let (r, _) = run(
        &mut oscillator(1.0),
        &s,
        TimeSpan::new(0.0, 1.0, 0.1),
        &[1.0, 0.0],
    );
    let st = r.unwrap().stats;
    assert!(st.max_step_s <= 0.01 * (1.0 + 1e-12), "{st:?}");
    assert!(st.accepted_steps >= 100);
}

#[test]
fn too_many_steps_is_reported_with_its_key() {
    let s = SolverSettings {
        max_steps: 10,
        ..tight()
    };
    let (r, _) = run(
        &mut oscillator(1.0),
        &s,
        TimeSpan::new(0.0, 100.0, 1.0),
        &[1.0, 0.0],
    );
    let e = r.unwrap_err();
    assert!(matches!(
        e.failure,
        Failure::TooManySteps { max_steps: 10, .. }
    ));
    assert!(advised(&e).contains("solver.max_steps"), "{}", advised(&e));
}

#[test]
fn settings_validate_names_the_key_at_fault() {
    SolverSettings::default().validate().unwrap();
    SolverSettings::rk4(1e-6).validate().unwrap();
    let cases = [
        (
            SolverSettings {
                tsit5: Tsit5Settings {
                    rtol: 0.0,
                    ..Default::default()
                },
                ..Default::default()
            },
            "solver.rtol",
        ),
        (
            SolverSettings {
                tsit5: Tsit5Settings {
                    rtol: f64::NAN,
                    ..Default::default()
                },
                ..Default::default()
            },
            "solver.rtol",
        ),
        (
            SolverSettings {
                tsit5: Tsit5Settings {
                    atol: -1.0,
                    ..Default::default()
                },
                ..Default::default()
            },
            "solver.atol",
        ),
        (
            SolverSettings {
                tsit5: Tsit5Settings {
                    max_step_s: 1e-13,
                    ..Default::default()
                },
                ..Default::default()
            },
            "solver.max_step_s",
        ),
        (
            SolverSettings {
                min_step_s: 0.0,
                ..Default::default()
            },
            "solver.min_step_s",
        ),
        (
            SolverSettings {
                initial_step_s: -1.0,
                ..Default::default()
            },
            "solver.initial_step_s",
        ),
        (
            SolverSettings {
                rk4: Rk4Settings {
                    step_s: f64::INFINITY,
                },
                ..Default::default()
            },
            "solver.step_s",
        ),
        (
            SolverSettings {
                max_steps: 0,
                ..Default::default()
            },
            "solver.max_steps",
        ),
    ];
    for (s, key) in cases {
        let msg = s.validate().unwrap_err().to_string();
        assert!(msg.contains(key), "{msg}");
    }
}

#[test]
fn settings_read_from_a_solver_table_and_unknown_keys_are_errors() {
    #[derive(Deserialize)]
    struct Scenario {
        solver: SolverSettings,
    }
    let s: Scenario = toml::from_str(
        "[solver]\nmethod = \"rk4\"\nstep_s = 2e-6\nrtol = 1e-7\nmax_step_s = inf\n",
    )
    .unwrap();
    assert_eq!(s.solver.method, Method::Rk4);
    assert_eq!(s.solver.rk4.step_s, 2e-6);
    assert_eq!(s.solver.tsit5.rtol, 1e-7);
    assert_eq!(s.solver.tsit5.max_step_s, f64::INFINITY);
    assert_eq!(s.solver.tsit5.atol, SolverSettings::default().tsit5.atol);
    s.solver.validate().unwrap();

    let s: Scenario = toml::from_str("[solver]\n").unwrap();
    assert_eq!(s.solver, SolverSettings::default());

    let e = toml::from_str::<Scenario>("[solver]\nrtoll = 1e-6\n")
        .err()
        .unwrap();
    assert!(e.to_string().contains("rtoll"), "{e}");
    let e = toml::from_str::<Scenario>("[solver]\nmethod = \"dopri\"\n")
        .err()
        .unwrap();
    assert!(e.to_string().contains("dopri"), "{e}");

    // And back: the settings serialise to the same table.
    let text = toml::to_string(&SolverSettings::rk4(1e-6)).unwrap();
    let back: SolverSettings = toml::from_str(&text).unwrap();
    assert_eq!(back, SolverSettings::rk4(1e-6));
}

#[test]
fn rk4_work_step_matches_the_textbook_formula() {
    // One step on y' = y from y = 1: 1 + h + h²/2 + h³/6 + h⁴/24.
    let mut sys = FnSystem::new(1, |_t, y: &[f64], dy: &mut [f64]| dy[0] = y[0]);
    let mut w = Rk4Work::new(&[1.0]);
    let h = 0.1;
    sys.rhs(0.0, &w.y, &mut w.k[0]);
    w.step(&mut sys, 0.0, h);
    w.advance();
    let expect = 1.0 + h + h * h / 2.0 + h.powi(3) / 6.0 + h.powi(4) / 24.0;
    assert!((w.y[0] - expect).abs() < 1e-16);
}

/// The `[solver]` table is written flat, key for key in the file's order, whichever method's
/// settings each key belongs to, and reads back to the same settings.
#[test]
fn solver_table_is_written_flat_in_the_files_order_and_reads_back() {
    let mut s = SolverSettings::rk4(2e-6);
    s.tsit5.rtol = 1e-7;
    s.exponential.force_rtol = 2e-3;
    let text = toml::to_string(&s).unwrap();
    let keys: Vec<&str> = text
        .lines()
        .filter_map(|l| l.split(" = ").next().filter(|_| l.contains(" = ")))
        .collect();
    assert_eq!(
        keys[..9],
        [
            "method",
            "rtol",
            "atol",
            "max_step_s",
            "min_step_s",
            "initial_step_s",
            "switch_step_s",
            "step_s",
            "max_steps"
        ],
        "{text}"
    );
    assert!(text.contains("[exponential]\nrtol = "), "{text}");
    assert_eq!(toml::from_str::<SolverSettings>(&text).unwrap(), s);
    let e = toml::from_str::<SolverSettings>("tsit5 = 1\n").unwrap_err();
    assert!(e.to_string().contains("unknown field `tsit5`"), "{e}");
}
