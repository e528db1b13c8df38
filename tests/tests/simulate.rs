//! End to end: the simulator (sim-core) against physical truths.
//!
//! | test | truth |
//! | --- | --- |
//! | `steady_running_ripples_at_the_sleeper_passing_period` | level rail: F stays near P0, ripple period D_s / V |
//! | `round_wheel_table_reproduces_the_hertz_run` | a table with k = k_H, gamma = 1.5, eta = 0 is Hertz |
//! | `round_wheel_table_static_equilibrium_is_the_hertz_one` | same, for the static solve |
//! | `rounded_flat_impact_and_loss_of_contact` | flat: impact well above P0, loss of contact |
//! | `identical_flats_on_both_wheels_excite_no_roll` | left–right symmetry |
//! | `undamped_run_conserves_energy_up_to_the_work_of_the_moving_contact` | E(t) − E(0) = W_in(t) |
//! | `damped_run_balances_energy_with_the_dissipation` | E(t) − E(0) = W_in(t) − W_diss(t) |
//! | `summary_reports_a_plausible_static_rail_deflection` | summary.json: static deflection |
//!
//! Each test prints what it measured (`cargo test -p railmodal-e2e --test simulate --
//! --nocapture`). The flat speed sweep over the whole benchmark run (the CLI's default run) is
//! `#[ignore]`d: `-- --ignored full_run_flat_speed_sweep`.

use std::f64::consts::PI;
use std::ops::ControlFlow;
use tables::FlatKind;

use railmodal_e2e::scratch_dir;
use sim_core::contact::irregularity::{CorrugationSettings, RailSelection, WheelSelection};
use sim_core::integrate::{integrate, OdeSystem, SolverSettings, TimeSpan, Tsit5Settings};
use sim_core::io::simulate::{run, RunOptions};
use sim_core::model::energy::EnergyAudit;
use sim_core::model::Model;
use sim_core::run::scenario::Scenario;
use tables::{ContactTable, WheelSurface};

/// The paper's benchmark (Table 1: 51 sleepers, 90 rail modes, 5 sleeper modes, wheelset,
/// Hertz) without plots. These tests integrate with Tsit5 through `integrate` (the explicit
/// path any pad law can take), with the paper's mode counts: at 150 and more rail modes Tsit5
/// shows a spurious level-rail ripple on this scenario (docs/user-guide.md, "Known problems").
fn benchmark() -> Scenario {
    let mut s = Scenario::benchmark();
    s.output.plots = false;
    s.track.rail_modes = 90.into();
    s.track.sleeper_modes = 5.into();
    s
}

/// The benchmark on a shorter track with fewer rail modes (the same modal density, about
/// three modes per metre), for checks that do not depend on the track's size.
fn reduced(sleepers: usize, rail_modes: usize) -> Scenario {
    let mut s = benchmark();
    s.track.sleepers = sleepers;
    s.track.rail_modes = rail_modes.into();
    s.output.rail_seat_sleepers = vec![sleepers / 2 + 1];
    s
}

/// What a run recorded at every output sample.
struct Record {
    t: Vec<f64>,
    /// x of wheel 1 (m).
    x: Vec<f64>,
    /// Contact force per wheel (N), `force[w][k]`.
    force: Vec<Vec<f64>>,
    /// Vehicle coordinates w per sample.
    vehicle: Vec<Vec<f64>>,
    p0: f64,
    steps: u64,
}

/// Integrate `model` from `y0` over [0, t1] with samples every 1 / `rate_hz`, recording
/// forces and vehicle coordinates (no files).
fn integrate_model(
    model: &mut Model,
    solver: &SolverSettings,
    y0: &[f64],
    t1: f64,
    rate_hz: f64,
) -> Record {
    let nw = model.wheel_count();
    let vo = model.vehicle_offset();
    let nv = model.vehicle.dof_count();
    let mut rec = Record {
        t: Vec::new(),
        x: Vec::new(),
        force: vec![Vec::new(); nw],
        vehicle: Vec::new(),
        p0: model.vehicle.static_wheel_load_n(),
        steps: 0,
    };
    let mut scratch = vec![0.0; model.dim()];
    let mut observer = |m: &mut Model, t: f64, y: &[f64]| {
        m.rhs(t, y, &mut scratch);
        rec.t.push(t);
        rec.x.push(m.wheel_x(0, t));
        for w in 0..nw {
            rec.force[w].push(m.forces.contact_n[w]);
        }
        rec.vehicle.push(y[vo..vo + nv].to_vec());
        ControlFlow::Continue(())
    };
    let span = TimeSpan::new(0.0, t1, 1.0 / rate_hz);
    let out = integrate(model, solver, &span, y0, &mut observer).expect("the run finishes");
    rec.steps = out.stats.accepted_steps;
    rec
}

/// Build `s`, solve its static equilibrium and run it for `t1` seconds.
fn simulate(s: &Scenario, t1: f64, rate_hz: f64) -> Record {
    let mut model = Model::new(s).expect("valid scenario");
    model
        .check_wheels_on_the_track(t1)
        .expect("the wheels stay on the track");
    let st = model.static_equilibrium().expect("static equilibrium");
    integrate_model(&mut model, &s.solver, &st.state, t1, rate_hz)
}

/// |Σ f_k w_k e^{-2πi ν t_k}| with a Hann window w over the samples.
fn dft_magnitude(t: &[f64], f: &[f64], nu: f64) -> f64 {
    let n = f.len();
    let (mut re, mut im) = (0.0, 0.0);
    for k in 0..n {
        let w = 0.5 - 0.5 * (2.0 * PI * k as f64 / (n - 1) as f64).cos();
        let a = 2.0 * PI * nu * t[k];
        re += w * f[k] * a.cos();
        im -= w * f[k] * a.sin();
    }
    re.hypot(im)
}

/// The frequency of the largest (Hann-windowed) spectral peak of `f(t)` in [lo, hi] Hz: a
/// scan at a quarter of the resolution 1/T, then golden-section refinement.
fn dominant_frequency(t: &[f64], f: &[f64], lo: f64, hi: f64) -> f64 {
    let mean = f.iter().sum::<f64>() / f.len() as f64;
    let g: Vec<f64> = f.iter().map(|v| v - mean).collect();
    let span = t[t.len() - 1] - t[0];
    let step = 0.25 / span;
    let mut best = (lo, 0.0);
    let mut nu = lo;
    while nu <= hi {
        let m = dft_magnitude(t, &g, nu);
        if m > best.1 {
            best = (nu, m);
        }
        nu += step;
    }
    let (mut a, mut b) = (best.0 - step, best.0 + step);
    let r = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..60 {
        let (c, d) = (b - r * (b - a), a + r * (b - a));
        if dft_magnitude(t, &g, c) > dft_magnitude(t, &g, d) {
            b = d;
        } else {
            a = c;
        }
    }
    0.5 * (a + b)
}

#[test]
fn steady_running_ripples_at_the_sleeper_passing_period() {
    // The benchmark track and wheelset, no irregularity. The rail is stiffer over a sleeper
    // than mid-bay, so the force ripples with the sleeper-passing period D_s / V: its dominant
    // line is a harmonic k V / D_s (at 50 km/h the second, 42.7 Hz, near the wheel-on-track
    // resonance, outgrows the first).
    for speed_kmh in [50.0, 100.0] {
        let mut s = benchmark();
        s.irregularity.flat.kind = FlatKind::None;
        s.run.speed_kmh = speed_kmh;
        let v = s.speed_m_s();
        let ds = s.track.sleeper_spacing_m;
        let t1 = 0.45;
        let transient = 0.15;
        let rec = simulate(&s, t1, 5_000.0);
        let p0 = rec.p0;
        let keep: Vec<usize> = (0..rec.t.len())
            .filter(|&k| rec.t[k] >= transient)
            .collect();
        let t: Vec<f64> = keep.iter().map(|&k| rec.t[k]).collect();
        let f: Vec<f64> = keep.iter().map(|&k| rec.force[0][k]).collect();
        let (fmin, fmax) = f
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        let deviation = (fmax / p0 - 1.0).max(1.0 - fmin / p0);
        let nu = dominant_frequency(&t, &f, 5.0, 500.0);
        let harmonic = (nu * ds / v).round().max(1.0);
        let period = harmonic / nu;
        let expected = ds / v;
        println!(
            "level rail at {speed_kmh} km/h (t >= {transient} s, {} steps): F in [{:.2}, {:.2}] kN \
             = P0 {:+.2} % / {:+.2} %; dominant line {nu:.2} Hz = harmonic {harmonic} of a period \
             {:.3} ms vs D_s/V = {:.3} ms ({:+.3} %)",
            rec.steps,
            fmin / 1e3,
            fmax / 1e3,
            100.0 * (fmin / p0 - 1.0),
            100.0 * (fmax / p0 - 1.0),
            1e3 * period,
            1e3 * expected,
            100.0 * (period / expected - 1.0)
        );
        // "A few per cent": the static deflection under P0 varies by 5.9 % over a bay (0.670 mm
        // over a sleeper, 0.710 mm mid-bay, FE and modal alike), and at 100 km/h the sleeper
        // passing frequency (42.7 Hz) sits near the wheel-on-track resonance.
        assert!(
            deviation < 0.08,
            "{speed_kmh} km/h: force strays {:.2} % from P0",
            100.0 * deviation
        );
        assert!(
            (period / expected - 1.0).abs() < 0.05,
            "{speed_kmh} km/h: ripple period {period} s, sleeper passing {expected} s"
        );
    }
}

/// A contact table for a round wheel whose law is exactly Hertz
/// ([`tables::test_support::hertz_table`]): every angle's fit is k = k_H, gamma = 1.5, the
/// rigid drop is zero and the pressure centre is under the wheel. Angles cover [-3.1, 3.1] rad,
/// loads 5 kN to 1 MN.
fn round_hertz_table(k_h: f64) -> ContactTable {
    let angles: Vec<f64> = (-31..=31).map(|i| 0.1 * i as f64).collect();
    let loads: Vec<f64> = (0..=10)
        .map(|j| 5e3 * 200f64.powf(j as f64 / 10.0))
        .collect();
    tables::test_support::hertz_table(WheelSurface::Round, angles, &loads, k_h)
}

/// The reduced track at 50 km/h with a corrugation (100 µm peak to peak, 40 mm: 347 Hz) on
/// both rails from 2.0 m, which makes the force vary by about +-20 %.
fn corrugated() -> Scenario {
    let mut s = reduced(21, 40);
    s.run.speed_kmh = 50.0;
    s.irregularity.flat.kind = FlatKind::None;
    s.irregularity.corrugation = vec![CorrugationSettings {
        wavelength_m: 0.04,
        amplitude_m: 100e-6,
        from_m: 2.0,
        to_m: 4.0,
        rails: RailSelection::Both,
    }];
    s
}

/// `s` with the round Hertz table written to a scratch file. A table needs a wheel angle, so
/// every wheel gets a (rounded) flat whose centre is at the bottom mid-run: the table's rigid
/// drop, 0, replaces the flat's cosine, and alpha stays within the table's angles.
fn with_round_table(s: &Scenario, mid_run_x: f64) -> Scenario {
    let dir = scratch_dir("hertz-table");
    let path = dir.join("round-hertz.rmct");
    tables::write_file(&path, &round_hertz_table(s.contact.hertz_constant.unwrap())).unwrap();
    let mut t = s.clone();
    t.contact.model = sim_core::contact::ContactModel::Table(path.clone());
    t.irregularity.flat.kind = FlatKind::Rounded;
    t.irregularity.flat.wheels = WheelSelection::All;
    t.irregularity.flat.position_m = mid_run_x;
    t
}

#[test]
fn round_wheel_table_reproduces_the_hertz_run() {
    let hertz = corrugated();
    let t1 = 0.15;
    let x0 = sim_core::run::start_position(
        &hertz,
        &sim_core::vehicle::Vehicle::new(&hertz.vehicle).unwrap(),
    );
    let mid = x0 + 0.5 * hertz.speed_m_s() * t1;
    let table = with_round_table(&hertz, mid);
    let mut hm = Model::new(&hertz).unwrap();
    let st = hm.static_equilibrium().unwrap();
    let h = integrate_model(&mut hm, &hertz.solver, &st.state, t1, 50_000.0);
    // Both start from the Hertz static state (the table's own static solve is checked in
    // `round_wheel_table_static_equilibrium_is_the_hertz_one`); the state layouts are equal.
    let mut tm = Model::new(&table).unwrap();
    assert_eq!(tm.dim(), hm.dim());
    let tr = integrate_model(&mut tm, &table.solver, &st.state, t1, 50_000.0);
    let p0 = h.p0;
    let (mut max_diff, mut sq, mut n) = (0.0f64, 0.0, 0usize);
    for w in 0..2 {
        for (a, b) in h.force[w].iter().zip(&tr.force[w]) {
            max_diff = max_diff.max((a - b).abs());
            sq += (a - b) * (a - b);
            n += 1;
        }
    }
    let rms = (sq / n as f64).sqrt();
    let peak = |f: &[f64]| f.iter().fold(f64::NEG_INFINITY, |m, &x| m.max(x));
    let trough = |f: &[f64]| f.iter().fold(f64::INFINITY, |m, &x| m.min(x));
    let (ph, pt) = (peak(&h.force[0]), peak(&tr.force[0]));
    let counts = match &tm.contact {
        sim_core::contact::WheelRailContact::Table { law, .. } => law.out_of_range(),
        _ => unreachable!(),
    };
    println!(
        "round Hertz table vs Hertz, corrugation at 50 km/h: Hertz F in [{:.2}, {:.2}] kN, \
         table peak {:.3} kN; peak difference {:.2e} (relative), max |dF| {:.3e} P0, RMS dF \
         {:.3e} P0; table evaluations outside its angle range {}, outside its loads {}",
        trough(&h.force[0]) / 1e3,
        ph / 1e3,
        pt / 1e3,
        (pt / ph - 1.0).abs(),
        max_diff / p0,
        rms / p0,
        counts.outside_angle_range,
        counts.below_load_range + counts.above_load_range
    );
    assert!(
        ph > 1.1 * p0,
        "the corrugation should make the force vary: peak {ph} N"
    );
    assert_eq!(
        counts.outside_angle_range, 0,
        "the run must use the table's laws"
    );
    assert!((pt / ph - 1.0).abs() < 0.01, "peak {pt} vs {ph}");
    assert!(rms / p0 < 0.01, "RMS difference {rms} N");
}

#[test]
fn round_wheel_table_static_equilibrium_is_the_hertz_one() {
    let hertz = corrugated();
    let table = with_round_table(&hertz, 3.0);
    let hs = Model::new(&hertz).unwrap().static_equilibrium().unwrap();
    let ts = Model::new(&table)
        .unwrap()
        .static_equilibrium()
        .unwrap_or_else(|e| {
            panic!(
                "the static equilibrium with a contact table failed: {e} (it evaluates the table's \
                 round-wheel law, the rigid-rail start, before any flat)"
            )
        });
    let diff = hs
        .state
        .iter()
        .zip(&ts.state)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    let scale = hs.state.iter().fold(0.0f64, |m, a| m.max(a.abs()));
    println!(
        "static equilibrium, round Hertz table vs Hertz: max state difference {:.3e} of {:.3e}",
        diff, scale
    );
    assert!(diff <= 1e-9 * scale);
}

/// A flat's first impact on the benchmark track: the wheelset starts (from its static
/// equilibrium) 2 m before the flat's centre and runs 0.6 m past it. Returns (peak force,
/// min force, time without contact) of wheel 1 while it is within [-0.2, +0.6] m of the flat.
fn flat_impact(speed_kmh: f64, wheels: WheelSelection) -> (f64, f64, f64, Record) {
    let mut s = benchmark();
    s.run.speed_kmh = speed_kmh;
    s.irregularity.flat.wheels = wheels;
    let xf = s.irregularity.flat.position_m;
    s.run.start_m = Some(xf - 2.0);
    let t1 = 2.6 / s.speed_m_s();
    let rate = 100_000.0;
    let rec = simulate(&s, t1, rate);
    let (mut peak, mut low, mut lost) = (f64::NEG_INFINITY, f64::INFINITY, 0.0);
    for k in 0..rec.t.len() {
        if rec.x[k] >= xf - 0.2 && rec.x[k] <= xf + 0.6 {
            let f = rec.force[0][k];
            peak = peak.max(f);
            low = low.min(f);
            if f <= 0.0 {
                lost += 1.0 / rate;
            }
        }
    }
    (peak, low, lost, rec)
}

#[test]
fn rounded_flat_impact_and_loss_of_contact() {
    // The benchmark's rounded flat (L = 0.15 m, d = 2.15 mm), Hertz wheel-centre irregularity,
    // one loaded wheelset on the full benchmark track, first impact.
    let mut lines = Vec::new();
    let mut at_50 = None;
    for speed in [30.0, 50.0, 70.0, 100.0] {
        let (peak, low, lost, rec) = flat_impact(speed, WheelSelection::First);
        let p0 = rec.p0;
        lines.push(format!(
            "  {speed:>5.0} km/h: peak {:7.1} kN = {:.2} P0, min {:6.1} kN, contact lost {:.2} ms ({} steps)",
            peak / 1e3,
            peak / p0,
            low / 1e3,
            1e3 * lost,
            rec.steps
        ));
        assert!(
            peak > p0,
            "{speed} km/h: a flat must raise the force above P0"
        );
        if speed == 50.0 {
            at_50 = Some((peak / p0, lost));
        }
    }
    println!(
        "rounded flat 150 mm x 2.15 mm, wheelset, benchmark track, first impact (over sleeper 26):\n{}",
        lines.join("\n")
    );
    let (ratio, lost) = at_50.unwrap();
    assert!(ratio > 2.0, "50 km/h: peak only {ratio} P0");
    assert!(lost > 0.0, "50 km/h: contact should be lost");
}

#[test]
#[ignore = "slow: four whole benchmark runs (about 30 s)"]
fn full_run_flat_speed_sweep() {
    // The CLI's default run (third sleeper bay to the third from the end), through the
    // library's `simulate::run` with its files; the flat returns every 2 pi R = 3.14 m.
    for speed in [30.0, 50.0, 70.0, 100.0] {
        let mut s = benchmark();
        s.run.speed_kmh = speed;
        let dir = scratch_dir(&format!("flat-{speed}"));
        let r = run(
            &s,
            &RunOptions {
                out: dir.clone(),
                ..Default::default()
            },
        )
        .unwrap();
        let p0 = r.summary.static_contact_force_n[0];
        println!(
            "{speed:>5.0} km/h whole run: peak {:.1} kN = {:.2} P0, min {:.1} kN, contact lost {:.2} ms \
             in total, {} steps, wall {:.2} s for {:.3} s simulated",
            r.summary.peak_contact_force_n[0] / 1e3,
            r.summary.peak_contact_force_n[0] / p0,
            r.summary.min_contact_force_n[0] / 1e3,
            1e3 * r.summary.loss_of_contact_s[0],
            r.summary.steps,
            r.summary.wall_time_s,
            r.summary.simulated_s
        );
        assert!(r.summary.peak_contact_force_n[0] > p0);
        std::fs::remove_dir_all(&dir).ok();
    }
}

#[test]
fn identical_flats_on_both_wheels_excite_no_roll() {
    let (peak, _, lost, rec) = flat_impact(50.0, WheelSelection::All);
    let h = 0.75;
    let (mut df, mut fmax, mut roll, mut bounce) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for k in 0..rec.t.len() {
        df = df.max((rec.force[0][k] - rec.force[1][k]).abs());
        fmax = fmax.max(rec.force[0][k].abs());
        bounce = bounce.max(rec.vehicle[k][0].abs());
        roll = roll.max(rec.vehicle[k][1].abs());
    }
    println!(
        "flats on both wheels, 50 km/h: peak {:.1} kN, contact lost {:.2} ms; max |F1 - F2| = \
         {:.2e} of max F; max |roll| x h = {:.2e} m against max |bounce| {:.2e} m",
        peak / 1e3,
        1e3 * lost,
        df / fmax,
        roll * h,
        bounce
    );
    assert!(
        lost > 0.0,
        "the impact should be violent enough to lose contact"
    );
    assert!(df <= 1e-6 * fmax, "wheel forces differ by {df} N");
    assert!(roll * h <= 1e-6 * bounce, "roll {roll} rad");
}

/// Results of an energy-audited run.
struct Balance {
    /// max_t |E(t) − E(0) − (W_in(t) − W_diss(t))| (J).
    residual_j: f64,
    /// max_t |W_in(t)| (J).
    max_input_j: f64,
    /// W_diss at the end (J).
    dissipated_j: f64,
    /// max_t |E(t) − E(0)| (J).
    max_change_j: f64,
    /// The energy exchanged, max_t max(|W_in|, |W_diss|, |E − E0|) (J).
    exchanged_j: f64,
    steps: u64,
}

fn energy_balance(s: &Scenario, t1: f64, rtol: f64) -> Balance {
    let mut model = Model::new(s).unwrap();
    let st = model.static_equilibrium().unwrap();
    let n = model.dim();
    let e0 = model.energy(0.0, &st.state).total_j();
    let mut audit = EnergyAudit { model: &mut model };
    let y0 = EnergyAudit::initial_state(&st.state);
    let solver = SolverSettings {
        tsit5: Tsit5Settings {
            rtol,
            atol: 1e-3 * rtol,
            ..s.solver.tsit5.clone()
        },
        ..s.solver.clone()
    };
    let mut b = Balance {
        residual_j: 0.0,
        max_input_j: 0.0,
        dissipated_j: 0.0,
        max_change_j: 0.0,
        exchanged_j: 0.0,
        steps: 0,
    };
    let mut observer = |a: &mut EnergyAudit, t: f64, y: &[f64]| {
        let e = a.model.energy(t, &y[..n]).total_j();
        let (w_in, w_diss) = (y[n], y[n + 1]);
        b.residual_j = b.residual_j.max((e - e0 - (w_in - w_diss)).abs());
        b.max_input_j = b.max_input_j.max(w_in.abs());
        b.max_change_j = b.max_change_j.max((e - e0).abs());
        b.exchanged_j = b
            .exchanged_j
            .max(w_in.abs())
            .max(w_diss.abs())
            .max((e - e0).abs());
        b.dissipated_j = w_diss;
        ControlFlow::Continue(())
    };
    let span = TimeSpan::new(0.0, t1, 1e-4);
    let out = integrate(&mut audit, &solver, &span, &y0, &mut observer).unwrap();
    b.steps = out.stats.accepted_steps;
    b
}

#[test]
fn undamped_run_conserves_energy_up_to_the_work_of_the_moving_contact() {
    // Every damper off (railpads, ballast, rail modal damping; a lone wheelset has no
    // suspension), Hertz contact, no irregularity: the only energy source is the moving
    // contact point (the rail is deflected ahead of the wheel and sags between sleepers).
    let mut s = reduced(21, 40);
    railmodal_e2e::undamped_level_rail(&mut s);
    let t1 = 0.15;
    let mut residuals = Vec::new();
    for rtol in [1e-6, 1e-8, 1e-9] {
        let b = energy_balance(&s, t1, rtol);
        let rel = b.residual_j / b.exchanged_j;
        println!(
            "undamped, 100 km/h, {t1} s, rtol {rtol:.0e} ({} steps): max |W_in| {:.4e} J, max |E - E0| \
             {:.4e} J, W_diss {:.1e} J; max |E - E0 - W_in| = {:.3e} J = {:.2e} of the energy exchanged",
            b.steps, b.max_input_j, b.max_change_j, b.dissipated_j, b.residual_j, rel
        );
        assert_eq!(
            b.dissipated_j, 0.0,
            "nothing dissipates with every damper off"
        );
        assert!(
            b.max_input_j > 1e-3,
            "the moving contact should exchange energy"
        );
        residuals.push(rel);
    }
    // The identity is exact for the continuous model, so what remains is the integrator's
    // error: it must fall with the tolerance, and at rtol 1e-9 be below 1e-4 of the energy
    // exchanged (the integrated work W_in is itself only as accurate as the states).
    let last = residuals[residuals.len() - 1];
    assert!(
        last < residuals[0],
        "the residual does not fall with the tolerance: {residuals:?}"
    );
    assert!(last < 1e-4, "energy balance off by {last} of the exchange");
}

#[test]
fn damped_run_balances_energy_with_the_dissipation() {
    // The benchmark's damping (railpads, ballast), Hertz, a corrugation: energy comes in
    // through the moving contact and leaves through the dampers.
    let s = corrugated();
    let mut rel = f64::NAN;
    for rtol in [1e-6, 1e-9] {
        let b = energy_balance(&s, 0.15, rtol);
        rel = b.residual_j / b.exchanged_j;
        println!(
            "damped, corrugation, 50 km/h, 0.15 s, rtol {rtol:.0e} ({} steps): max |W_in| {:.4e} J, \
             W_diss {:.4e} J, max |E - E0| {:.4e} J; max |E - E0 - (W_in - W_diss)| = {:.3e} J = \
             {:.2e} of the energy exchanged",
            b.steps, b.max_input_j, b.dissipated_j, b.max_change_j, b.residual_j, rel
        );
        assert!(b.dissipated_j > 0.0);
    }
    assert!(
        rel < 1e-4,
        "energy balance off by {rel} of the exchange at rtol 1e-9"
    );
}

#[test]
fn summary_reports_a_plausible_static_rail_deflection() {
    let mut s = benchmark();
    s.irregularity.flat.kind = FlatKind::None;
    s.run.duration_s = Some(1e-3);
    let dir = scratch_dir("static");
    run(
        &s,
        &RunOptions {
            out: dir.clone(),
            ..Default::default()
        },
    )
    .unwrap();
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let summary: serde_json::Value = serde_json::from_str(&text).unwrap();
    let numbers = |key: &str| -> Vec<f64> {
        summary[key]
            .as_array()
            .unwrap_or_else(|| panic!("{key} is an array over wheels"))
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let z = numbers("static_rail_deflection_m");
    let f = numbers("static_contact_force_n");
    // A beam on a continuous elastic foundation (Winkler): w0 = P beta / (2 k), beta =
    // (k / 4 EI)^(1/4), with k the support stiffness per metre: the railpad in series with
    // the ballast under half the sleeper, per sleeper spacing (rigid sleeper).
    let t = &s.track;
    let p0 = s.vehicle.static_wheel_load_n;
    let ballast = t.ballast.stiffness_n_per_m2 * 0.5 * t.sleeper_length_m;
    let support = 1.0 / (1.0 / t.railpad.stiffness_n_per_m + 1.0 / ballast);
    let k = support / t.sleeper_spacing_m;
    let ei = t.rail.young_pa * t.rail.second_moment_m4;
    let beta = (k / (4.0 * ei)).powf(0.25);
    let w0 = p0 * beta / (2.0 * k);
    println!(
        "static rail deflection under P0 = {:.1} kN (mid third bay): {:?} mm; continuous Winkler \
         beam estimate {:.3} mm (ratio {:.3})",
        f[0] / 1e3,
        z.iter()
            .map(|v| (v * 1e6).round() / 1e3)
            .collect::<Vec<_>>(),
        -w0 * 1e3,
        -z[0] / w0
    );
    for (&zi, &fi) in z.iter().zip(&f) {
        assert!((fi / p0 - 1.0).abs() < 1e-6, "static force {fi}");
        assert!(zi < 0.0, "the rail deflects down under the wheel: {zi}");
        assert!(
            -zi / w0 > 0.7 && -zi / w0 < 1.5,
            "{zi} m vs estimate {w0} m"
        );
    }
    assert!((z[0] - z[1]).abs() < 1e-9 * z[0].abs(), "both rails alike");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_table_for_another_wheel_radius_is_refused_naming_both_radii() {
    let mut s = with_round_table(&corrugated(), 3.0);
    s.irregularity.wheel_radius_m = 0.46;
    let e = match Model::new(&s) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("a table of R = 0.5 m was accepted for a 0.46 m wheel"),
    };
    assert!(
        e.contains("--contact") && e.contains("0.46") && e.contains("0.5"),
        "{e}"
    );
    // It says how to match the table: the radius flag, with the table's value.
    assert!(e.contains("--wheel-radius-m 0.5"), "{e}");
}
