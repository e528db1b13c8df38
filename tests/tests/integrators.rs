//! End to end: the exponential collocation integrator (`sim_core::model::exponential`, the default
//! for linear tracks) against the explicit Tsit5 at a tight tolerance (a converged reference of the
//! same modal model), across the parameter space: flats striking over a sleeper and mid-bay, slow
//! and fast, rounded and fresh, one wheel and both, wheelset and car.
//!
//! | test | truth |
//! | --- | --- |
//! | `exponential_matches_tight_tsit5_across_strikes_speeds_and_flats` | peak and history within 0.1 % / 0.5 % of the peak |
//! | `exponential_matches_tight_tsit5_for_the_car` | the same for the car's four wheels |
//! | `exponential_follows_a_corrugated_rail_as_tight_tsit5_does` | steady ripple within 0.5 % of P0 |
//! | `nonlinear_pads_run_with_tsit5_under_auto_and_are_refused_by_exponential` | the method's limit |
//! | `long_run_on_a_corrugated_rail_is_stable_and_bounded` (~3 s) | 10 s at the defaults: bounded, mean P0 |
//! | `undamped_exponential_run_keeps_its_energy` | energy kept to the tolerance, converging |
//!
//! The tracks are shortened and their rail modes fixed at the benchmark's modal density (about
//! three modes per metre) so that the tight Tsit5 reference stays cheap; the integrators do not
//! depend on the track's size. Each test prints what it measured (`-- --nocapture`).

use railmodal_e2e::scratch_dir;
use sim_core::contact::irregularity::{CorrugationSettings, WheelSelection};
use sim_core::integrate::Method;
use sim_core::io::simulate::{run, RunOptions, RunResult};
use sim_core::run::scenario::Scenario;
use sim_core::track::railpad::RailpadLaw;
use sim_core::vehicle::VehicleKind;
use tables::FlatKind;

/// The benchmark on `sleepers` sleepers with `rail_modes` rail modes, no plots, samples at
/// 100 kHz (so that sampling the peak costs less than 0.1 %).
fn short_track(sleepers: usize, rail_modes: usize) -> Scenario {
    let mut s = Scenario::benchmark();
    s.output.plots = false;
    s.track.sleepers = sleepers;
    s.track.rail_modes = rail_modes.into();
    s.track.sleeper_modes = 5.into();
    s.output.rail_seat_sleepers = vec![sleepers / 2 + 1];
    s.run.output_rate_hz = 100e3;
    s
}

/// One passage of a flat on the first wheelset striking at `phase` of the bay after sleeper
/// `sleeper` (0-based): from 0.35 m before the flat's centre to 0.25 m after it.
fn strike(s: &mut Scenario, sleeper: usize, phase: f64, speed_kmh: f64, kind: FlatKind) {
    let x = s.track.sleeper_x_m(sleeper) + phase * s.track.sleeper_spacing_m;
    let flat = &mut s.irregularity.flat;
    flat.kind = kind;
    flat.position_m = x;
    if kind == FlatKind::Fresh {
        flat.length_m = Some(0.0927);
        flat.depth_m = None;
    }
    s.run.speed_kmh = speed_kmh;
    s.run.start_m = Some(x - 0.35);
    s.run.to_m = Some(x + 0.25);
}

fn run_with(s: &Scenario, method: Method, name: &str) -> RunResult {
    let mut s = s.clone();
    s.solver.method = method;
    if method == Method::Tsit5 {
        s.solver.tsit5.rtol = 1e-9;
        s.solver.tsit5.atol = 1e-12;
    }
    railmodal_e2e::run_in_scratch(&s, name)
}

/// (largest relative peak difference over the wheels, largest |ΔF| over every sample and wheel
/// relative to the largest peak) of `a` against the reference `b`.
fn compare(a: &RunResult, b: &RunResult) -> (f64, f64) {
    let nw = b.summary.peak_contact_force_n.len();
    let top = b
        .summary
        .peak_contact_force_n
        .iter()
        .fold(0.0f64, |m, &p| m.max(p));
    let mut peak = 0.0f64;
    let mut history = 0.0f64;
    for w in 0..nw {
        let (pa, pb) = (
            a.summary.peak_contact_force_n[w],
            b.summary.peak_contact_force_n[w],
        );
        peak = peak.max((pa / pb - 1.0).abs());
        let col = format!("force_n_{}", w + 1);
        let (fa, fb) = (
            a.history.column(&col).unwrap(),
            b.history.column(&col).unwrap(),
        );
        assert_eq!(fa.len(), fb.len(), "the same samples");
        for (x, y) in fa.iter().zip(&fb) {
            history = history.max((x - y).abs() / top);
        }
    }
    (peak, history)
}

/// Run `s` with both integrators, print and return the comparison.
fn exponential_vs_tsit5(s: &Scenario, label: &str) -> (f64, f64) {
    let exp = run_with(s, Method::Exponential, "exp");
    let reference = run_with(s, Method::Tsit5, "tsit5");
    let (peak, history) = compare(&exp, &reference);
    println!(
        "{label}: peak {:.2} kN (Tsit5 1e-9: {:.2} kN), peak diff {:.4} %, largest |dF| {:.4} % \
         of the peak; steps exponential {} (wall {:.2} s), Tsit5 {} (wall {:.2} s)",
        exp.summary.peak_contact_force_n[0] * 1e-3,
        reference.summary.peak_contact_force_n[0] * 1e-3,
        100.0 * peak,
        100.0 * history,
        exp.summary.steps,
        exp.summary.wall_time_s,
        reference.summary.steps,
        reference.summary.wall_time_s
    );
    (peak, history)
}

/// The exponential integrator at its defaults reproduces the converged Tsit5 run on impacts:
/// peaks within 0.1 %, every sample within 0.5 % of the peak; over a sleeper and mid-bay, at
/// 50 and 150 km/h, rounded flat on one wheel and fresh flats on both (Hertz contact).
#[test]
fn exponential_matches_tight_tsit5_across_strikes_speeds_and_flats() {
    let cases = [
        (0.0, 50.0, FlatKind::Rounded, WheelSelection::First),
        (0.5, 150.0, FlatKind::Rounded, WheelSelection::First),
        (0.5, 50.0, FlatKind::Fresh, WheelSelection::All),
        (0.0, 150.0, FlatKind::Fresh, WheelSelection::All),
    ];
    for (phase, speed, kind, wheels) in cases {
        let mut s = short_track(21, 40);
        strike(&mut s, 8, phase, speed, kind);
        s.irregularity.flat.wheels = wheels.clone();
        let (peak, history) = exponential_vs_tsit5(
            &s,
            &format!("{kind:?} flat, {phase} bay, {speed} km/h, {wheels:?}"),
        );
        assert!(peak < 1e-3, "peak differs by {:.4} %", 100.0 * peak);
        assert!(
            history < 5e-3,
            "history differs by {:.4} % of the peak",
            100.0 * history
        );
    }
}

/// The same for the car (four wheels, the bogies and the car body in the coupling): the flat on
/// wheel 1 striking a quarter bay past a sleeper at 100 km/h.
#[test]
fn exponential_matches_tight_tsit5_for_the_car() {
    let mut s = short_track(41, 80);
    s.vehicle.kind = VehicleKind::Car;
    strike(&mut s, 37, 0.25, 100.0, FlatKind::Rounded);
    let (peak, history) = exponential_vs_tsit5(&s, "car, rounded flat, 0.25 bay, 100 km/h");
    assert!(peak < 1e-3, "peak differs by {:.4} %", 100.0 * peak);
    assert!(
        history < 5e-3,
        "history differs by {:.4} % of the peak",
        100.0 * history
    );
}

/// A corrugated rail (40 mm, 20 µm) at 50 km/h, no flat: a forced steady ripple at
/// V/λ = 347 Hz over many wavelengths; the two integrators agree on every sample within 0.5 %
/// of the static load.
#[test]
fn exponential_follows_a_corrugated_rail_as_tight_tsit5_does() {
    let mut s = short_track(21, 40);
    s.irregularity.flat.kind = FlatKind::None;
    s.irregularity.corrugation = vec![CorrugationSettings {
        wavelength_m: 0.04,
        amplitude_m: 20e-6,
        from_m: 4.0,
        to_m: 9.0,
        ..CorrugationSettings::default()
    }];
    s.run.speed_kmh = 50.0;
    s.run.start_m = Some(3.8);
    s.run.to_m = Some(8.8);
    s.run.output_rate_hz = 20e3;
    let exp = run_with(&s, Method::Exponential, "corr-exp");
    let reference = run_with(&s, Method::Tsit5, "corr-tsit5");
    let p0 = s.vehicle.static_wheel_load_n;
    let (fa, fb) = (
        exp.history.column("force_n_1").unwrap(),
        reference.history.column("force_n_1").unwrap(),
    );
    let worst = fa
        .iter()
        .zip(&fb)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    let swing = fb.iter().fold(0.0f64, |m, f| m.max((f - p0).abs()));
    println!(
        "corrugation at 50 km/h over 5 m: ripple ±{:.1} % of P0; largest |dF| {:.4} % of P0; \
         steps exponential {}, Tsit5 {}",
        100.0 * swing / p0,
        100.0 * worst / p0,
        exp.summary.steps,
        reference.summary.steps
    );
    assert!(
        swing > 0.05 * p0,
        "the corrugation excites the contact: {swing} N"
    );
    assert!(worst < 5e-3 * p0, "largest difference {worst} N");
}

/// The exponential integrator needs linear couplings: with a pad curve `auto` runs
/// Tsit5, and an explicit `exponential` is refused naming the key.
#[test]
fn nonlinear_pads_run_with_tsit5_under_auto_and_are_refused_by_exponential() {
    let mut s = short_track(21, 40);
    // A piecewise-linear pad curve (here through the linear pad's own line): not "linear".
    let k = s.track.railpad.stiffness_n_per_m;
    s.track.railpad.law = RailpadLaw::Curve {
        points: vec![[-0.01, -0.01 * k], [0.0, 0.0], [0.01, 0.01 * k]],
        tension_less: false,
    };
    s.track.rail_static_correction = false;
    s.irregularity.flat.kind = FlatKind::None;
    s.run.start_m = Some(5.0);
    s.run.to_m = Some(5.3);
    s.solver.method = Method::Auto;
    let out = scratch_dir("auto-nonlinear");
    let r = run(
        &s,
        &RunOptions {
            out: out.clone(),
            ..Default::default()
        },
    )
    .expect("auto runs");
    assert_eq!(r.summary.integrator, "tsit5");
    s.solver.method = Method::Exponential;
    let e = run(
        &s,
        &RunOptions {
            out: out.clone(),
            ..Default::default()
        },
    )
    .unwrap_err()
    .to_string();
    let _ = std::fs::remove_dir_all(&out);
    assert!(e.contains("track.railpad.law"), "{e}");
}

/// A long run at the defaults (the benchmark track's rail and sleeper modes up to 6 kHz, the
/// exponential integrator): 10 s over a corrugated rail (50 mm, 30 µm, the whole track) at
/// 10 km/h. Stable and bounded: it finishes, and the contact force stays within P0 ± 50 %
/// with its mean within 1 % of P0 (the corrugation's forced ripple, no drift). In the default
/// suite: about 7 700 steps, 3 s (measured F in [0.929, 1.074] P0, mean −0.001 %).
#[test]
fn long_run_on_a_corrugated_rail_is_stable_and_bounded() {
    let mut s = Scenario::benchmark();
    s.output.plots = false;
    s.irregularity.flat.kind = FlatKind::None;
    s.irregularity.corrugation = vec![CorrugationSettings {
        wavelength_m: 0.05,
        amplitude_m: 30e-6,
        from_m: 0.0,
        to_m: 32.5,
        ..CorrugationSettings::default()
    }];
    s.run.speed_kmh = 10.0;
    s.run.start_m = None;
    s.run.to_m = None;
    s.run.duration_s = Some(10.0);
    s.run.output_rate_hz = 2e3;
    let out = scratch_dir("long-run");
    let r = run(
        &s,
        &RunOptions {
            out: out.clone(),
            ..Default::default()
        },
    )
    .expect("the long run finishes");
    let _ = std::fs::remove_dir_all(&out);
    let p0 = s.vehicle.static_wheel_load_n;
    let f = r.history.column("force_n_1").unwrap();
    let mean = f.iter().sum::<f64>() / f.len() as f64;
    let (lo, hi) = f
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
    println!(
        "10 s at 10 km/h on corrugation: {} steps in {:.1} s wall ({}); F in [{:.3}, {:.3}] P0, \
         mean {:+.3} %",
        r.summary.steps,
        r.summary.wall_time_s,
        r.summary.track_discretisation,
        lo / p0,
        hi / p0,
        100.0 * (mean / p0 - 1.0)
    );
    assert_eq!(r.summary.status, "finished");
    assert!(lo > 0.5 * p0 && hi < 1.5 * p0, "F in [{lo}, {hi}] N");
    assert!((mean / p0 - 1.0).abs() < 0.01, "mean {mean} N");
}

/// Energy balance, undamped, of the exponential integrator: every damper off (pads, ballast, rail
/// modes; a lone wheelset has no suspension), Hertz contact, a level rail, and the wheelset's
/// bounce kicked by 0.02 m/s at the static state, at creep speed (1e-4 km/h, so the moving contact
/// does no measurable work: it starts mid-bay, where the static deflection is level). Wheel, rails,
/// pads, sleepers and ballast then exchange the kick's energy through the contact and the supports,
/// and the total E (kinetic, strain, pad, ballast, contact and vehicle potential energy,
/// [`sim_core::model::energy`]) must stay what it was, up to the integrator's error. The
/// exponential step is exact for the linear track and collocates the pad and contact forces to
/// `force_rtol`; its drift must fall with that tolerance.
///
/// Measured over 0.1 s (max |E - E0| / E_kick at 0.02, 0.05, 0.1 s): force_rtol 1e-3 (the
/// default) 8.3e-3 in 338 steps, 1e-4 3.4e-4, 1e-5 3.1e-5 in 1 662 steps; Tsit5 at rtol 1e-9
/// 3.2e-5 in 2 048 steps.
#[test]
fn undamped_exponential_run_keeps_its_energy() {
    use sim_core::integrate::{SolverSettings, TimeSpan, Tsit5Settings};
    use sim_core::model::Model;
    use std::ops::ControlFlow;
    let mut s = short_track(21, 40);
    railmodal_e2e::undamped_level_rail(&mut s);
    s.run.speed_kmh = 1e-4;
    let kick = 0.02;
    let drift = |method: Method, force_rtol: f64| -> (f64, f64, u64) {
        let mut model = Model::new(&s).unwrap();
        let st = model.static_equilibrium().unwrap();
        let mut y0 = st.state.clone();
        let dofs = model.vehicle.dof_count();
        let bounce = model.vehicle.wheels()[0].bounce_dof;
        y0[model.vehicle_offset() + dofs + bounce] += kick;
        let e0 = model.energy(0.0, &y0).total_j();
        let e_kick = e0 - model.energy(0.0, &st.state).total_j();
        let mut worst: f64 = 0.0;
        let mut steps = 0;
        for t1 in [0.02, 0.05, 0.1] {
            let span = TimeSpan::new(0.0, t1, 1e-3);
            let out = match method {
                Method::Exponential => {
                    let mut solver = s.solver.clone();
                    solver.exponential.force_rtol = force_rtol;
                    let mut keep_going = |_: &Model, _: f64, _: &_| ControlFlow::Continue(());
                    sim_core::model::exponential::integrate(
                        &mut model,
                        &solver,
                        &span,
                        &y0,
                        &mut keep_going,
                    )
                    .unwrap()
                }
                _ => {
                    let solver = SolverSettings {
                        tsit5: Tsit5Settings {
                            rtol: 1e-9,
                            atol: 1e-12,
                            ..s.solver.tsit5.clone()
                        },
                        method: Method::Tsit5,
                        ..s.solver.clone()
                    };
                    let mut keep_going =
                        |_: &mut Model, _: f64, _: &[f64]| ControlFlow::Continue(());
                    sim_core::integrate::integrate(&mut model, &solver, &span, &y0, &mut keep_going)
                        .unwrap()
                }
            };
            let e = model.energy(out.t, &out.y).total_j();
            worst = worst.max((e - e0).abs() / e_kick);
            steps = out.stats.accepted_steps;
        }
        (worst, e_kick, steps)
    };
    let (tsit5, e_kick, tsit5_steps) = drift(Method::Tsit5, 0.0);
    let exp: Vec<(f64, f64, u64)> = [1e-3, 1e-4, 1e-5]
        .into_iter()
        .map(|fr| {
            let (d, _, steps) = drift(Method::Exponential, fr);
            (fr, d, steps)
        })
        .collect();
    println!(
        "undamped, kicked by {kick} m/s ({e_kick:.4} J): max |E - E0| / E_kick over 0.1 s: \
         tsit5 rtol 1e-9 {tsit5:.2e} ({tsit5_steps} steps); exponential {}",
        exp.iter()
            .map(|(fr, d, n)| format!("force_rtol {fr:.0e} {d:.2e} ({n} steps)"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    assert!(e_kick > 0.1, "the kick carries energy: {e_kick} J");
    assert!(
        tsit5 < 1e-4,
        "the reference keeps its energy to {tsit5:.2e}"
    );
    assert!(
        exp[0].1 < 1.5e-2,
        "at the defaults the drift is {:.2e} of the kick",
        exp[0].1
    );
    assert!(
        exp[1].1 < 0.2 * exp[0].1 && exp[2].1 < 0.2 * exp[1].1,
        "the drift does not fall with force_rtol: {exp:?}"
    );
    assert!(
        exp[2].1 < 1e-4,
        "at force_rtol 1e-5 the drift is {:.2e}",
        exp[2].1
    );
}

/// ∫ f dt over [t₀, t₂] by Simpson's rule on the unequal panels t₀ < t₁ < t₂.
fn simpson(t: &[f64], f: &[f64]) -> f64 {
    let (h1, h2) = (t[1] - t[0], t[2] - t[1]);
    let h = h1 + h2;
    h / 6.0 * ((2.0 - h2 / h1) * f[0] + h * h / (h1 * h2) * f[1] + (2.0 - h1 / h2) * f[2])
}

/// Energy balance, undamped, of the exponential integrator with the contact **moving** at
/// 100 km/h (the moving-load counterpart of `undamped_exponential_run_keeps_its_energy`, and of
/// `undamped_run_conserves_energy_up_to_the_work_of_the_moving_contact` in `simulate.rs` for
/// Tsit5): every damper off, Hertz contact, a level rail, from the static state. The only
/// energy source is then the moving contact point, so E(t) − E(0) = W_in(t) =
/// ∫ P_in dt ([`sim_core::model::energy`]). The exponential integrator carries no extra states
/// for W_in, so the run is chained in short segments (each a restart from the last state), and
/// W_in is integrated by Simpson's rule over P_in at the segment ends. The undamped rail
/// vibrates to its top modes, so P_in needs the short segments; they also set the step, so the
/// residual falls with the segment, not with `force_rtol`.
///
/// Measured over 0.06 s (4.9 J exchanged): 50 µs segments 2.9e-4 of the exchange, 25 µs
/// 1.3e-4 (12.5 µs: the same; Tsit5 at rtol 1e-9 over 0.15 s: 3.8e-5).
#[test]
fn undamped_exponential_run_balances_the_work_of_the_moving_contact() {
    use sim_core::integrate::TimeSpan;
    use sim_core::model::Model;
    use std::ops::ControlFlow;
    let mut s = short_track(21, 40);
    railmodal_e2e::undamped_level_rail(&mut s);
    let t1 = 0.06f64;
    let balance = |dt: f64| -> (f64, f64) {
        let mut model = Model::new(&s).unwrap();
        let mut y = model.static_equilibrium().unwrap().state;
        let e0 = model.energy(0.0, &y).total_j();
        let solver = s.solver.clone();
        let mut keep_going = |_: &Model, _: f64, _: &_| ControlFlow::Continue(());
        // The exponential integrator ends a span at the first step end at or past its last
        // sample: the segments start where the last one ended, at the times `t`.
        let (mut t, mut power) = (vec![0.0], vec![model.power(0.0, &y).input_w]);
        let (mut w_in, mut worst, mut exchanged) = (0.0, 0.0f64, 0.0f64);
        while t[t.len() - 1] < t1 {
            let ta = t[t.len() - 1];
            let span = TimeSpan::new(ta, ta + dt, dt);
            let out = sim_core::model::exponential::integrate(
                &mut model,
                &solver,
                &span,
                &y,
                &mut keep_going,
            )
            .unwrap();
            y = out.y;
            t.push(out.t);
            power.push(model.power(out.t, &y).input_w);
            let k = t.len() - 1;
            if k % 2 == 0 {
                w_in += simpson(&t[k - 2..=k], &power[k - 2..=k]);
                let e = model.energy(out.t, &y).total_j();
                worst = worst.max((e - e0 - w_in).abs());
                exchanged = exchanged.max(w_in.abs()).max((e - e0).abs());
            }
        }
        (worst / exchanged, exchanged)
    };
    let [(coarse, _), (fine, exchanged)] = [50e-6, 25e-6].map(balance);
    println!(
        "undamped, 100 km/h, {t1} s, exponential at the defaults: max |E - E0 - W_in| / \
         exchanged {coarse:.2e} (50 us segments), {fine:.2e} (25 us); exchanged {exchanged:.3e} J"
    );
    assert!(
        exchanged > 1e-3,
        "the moving contact should exchange energy: {exchanged:.3e} J"
    );
    assert!(
        fine < coarse,
        "the residual does not fall with the segment: {coarse:.2e}, {fine:.2e}"
    );
    assert!(
        fine < 5e-4,
        "with 25 us segments the balance is off by {fine:.2e} of the exchange"
    );
}
