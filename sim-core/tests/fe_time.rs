//! The FE reference model in the time domain against the modal model (SPEC §7: "time domain:
//! modal vs FE reference, rounded flat at several speeds: peak force within 2 %"), through
//! `simulate::run` (the same outputs; the command line's `--model fe` is tested in the
//! `railmodal` crate's `tests/cli.rs`).
//!
//! Default suite (cheap): a level-rail run of both models, the FE's convergence on the rounded
//! flat's impact. Ignored: the modal-vs-FE agreement checks, which **fail**
//! with the benchmark's 90 rail modes (measured in the tests' docs and in
//! [`sim_core::fe::dynamic`]); run them with
//! `cargo test -p sim-core --release --test fe_time -- --ignored --nocapture`.

use std::path::PathBuf;

use sim_core::io::simulate::{run, RunOptions, RunResult};
use sim_core::run::scenario::{Scenario, TrackModel};
use tables::FlatKind;

/// A fresh, empty scratch folder for test `name`.
fn scratch(name: &str) -> PathBuf {
    tables::test_support::scratch_dir("fe-time", name)
}

/// Run `scenario` with `model`, no plots, into a scratch folder.
fn run_with(scenario: &Scenario, model: TrackModel, name: &str) -> RunResult {
    let mut s = scenario.clone();
    s.run.model = model;
    s.output.plots = false;
    let out = scratch(name);
    let r = run(
        &s,
        &RunOptions {
            out: out.clone(),
            ..Default::default()
        },
    )
    .unwrap();
    let _ = std::fs::remove_dir_all(&out);
    r
}

/// The benchmark's rounded flat (150 mm × 2.15 mm, Hertz, one wheelset) at `speed_kmh`, from
/// 0.35 m before the flat's centre to 0.35 m after it, sampled at 100 kHz (so that sampling
/// the peak costs less than 0.1 %).
fn rounded_flat(speed_kmh: f64) -> Scenario {
    let mut s = Scenario::benchmark();
    assert_eq!(s.irregularity.flat.kind, FlatKind::Rounded);
    let x = s.irregularity.flat.position_m;
    s.run.speed_kmh = speed_kmh;
    s.run.start_m = Some(x - 0.35);
    s.run.to_m = Some(x + 0.35);
    s.run.output_rate_hz = 100e3;
    s
}

/// Peak contact force of wheel 1 (N) of a run.
fn peak(r: &RunResult) -> f64 {
    r.summary.peak_contact_force_n[0]
}

/// Modal and FE peak force on the rounded flat at `speed_kmh`: printed; returns
/// (modal, FE) peaks.
fn compare_on_the_flat(speed_kmh: f64) -> (f64, f64) {
    let s = rounded_flat(speed_kmh);
    let modal = run_with(&s, TrackModel::Modal, &format!("flat-modal-{speed_kmh}"));
    let fe = run_with(&s, TrackModel::Fe, &format!("flat-fe-{speed_kmh}"));
    let (pm, pf) = (peak(&modal), peak(&fe));
    println!(
        "rounded flat at {speed_kmh} km/h: peak contact force modal {:.2} kN, FE {:.2} kN \
         (modal - FE {:+.2} %); min modal {:.2} kN, FE {:.2} kN; loss of contact modal {:.3} ms, \
         FE {:.3} ms; wall modal {:.2} s ({} steps), FE {:.2} s ({} steps)",
        pm * 1e-3,
        pf * 1e-3,
        100.0 * (pm / pf - 1.0),
        modal.summary.min_contact_force_n[0] * 1e-3,
        fe.summary.min_contact_force_n[0] * 1e-3,
        modal.summary.loss_of_contact_s[0] * 1e3,
        fe.summary.loss_of_contact_s[0] * 1e3,
        modal.summary.wall_time_s,
        modal.summary.steps,
        fe.summary.wall_time_s,
        fe.summary.steps,
    );
    (pm, pf)
}

/// The benchmark without a flat at 100 km/h from x = 15 m (5 cm past sleeper 24) over `bays`
/// sleeper bays.
fn level(bays: f64) -> Scenario {
    let mut s = Scenario::benchmark();
    s.irregularity.flat.kind = FlatKind::None;
    s.run.start_m = Some(15.0);
    s.run.to_m = Some(15.0 + bays * s.track.sleeper_spacing_m);
    s
}

/// (largest |F/P₀ − 1|, mean F/P₀ − 1) of wheel 1.
fn deviation(r: &RunResult, p0: f64) -> (f64, f64) {
    let f = r.history.column("force_n_1").unwrap();
    let worst = f.iter().fold(0.0f64, |m, x| m.max((x / p0 - 1.0).abs()));
    (worst, f.iter().sum::<f64>() / f.len() as f64 / p0 - 1.0)
}

/// Level rail, no flat, 100 km/h over one sleeper bay: both models write the same columns and
/// rows; the FE contact force averages P₀ within 0.5 % (measured +0.05 % over two bays) and
/// varies with the sleeper passing by less than 10 % of P₀ (measured ±7.5 %, converged in
/// step and mesh to 0.1 % of P₀; the modal model with 90 rail modes: ±3.1 %).
#[test]
fn level_rail_fe_contact_force_averages_the_static_load() {
    let s = level(1.0);
    let modal = run_with(&s, TrackModel::Modal, "level-modal");
    let fe = run_with(&s, TrackModel::Fe, "level-fe");
    assert_eq!(modal.history.columns, fe.history.columns);
    assert_eq!(modal.history.rows.len(), fe.history.rows.len());
    let p0 = s.vehicle.static_wheel_load_n;
    let (worst, mean) = deviation(&fe, p0);
    let (zm, zf) = (
        modal.summary.static_rail_deflection_m[0],
        fe.summary.static_rail_deflection_m[0],
    );
    println!(
        "level rail, one bay: FE force within {:.3} % of P0, mean {:+.3} %; modal within {:.3} %; \
         static rail deflection modal {zm:.4e} m, FE {zf:.4e} m ({:+.2} %)",
        100.0 * worst,
        100.0 * mean,
        100.0 * deviation(&modal, p0).0,
        100.0 * (zm / zf - 1.0),
    );
    assert!(mean.abs() < 0.005, "FE mean force vs P0: {mean}");
    assert!(worst < 0.10, "FE force vs P0: {worst}");
}

/// Level rail over two bays: the modal contact force (90 rail modes, static correction)
/// against the FE one at every sample, within 2 % of P₀. Measured: 0.86 % of P₀ (without the
/// static correction 4.4 %: the plain modal track is too stiff mid-bay).
#[test]
fn level_rail_modal_contact_force_matches_fe() {
    let s = level(2.0);
    let modal = run_with(&s, TrackModel::Modal, "level2-modal");
    let fe = run_with(&s, TrackModel::Fe, "level2-fe");
    let p0 = s.vehicle.static_wheel_load_n;
    let (fm, ff) = (
        modal.history.column("force_n_1").unwrap(),
        fe.history.column("force_n_1").unwrap(),
    );
    let worst = fm
        .iter()
        .zip(&ff)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs() / p0));
    println!(
        "level rail, two bays: |modal - FE| <= {:.3} % of P0",
        100.0 * worst
    );
    assert!(
        worst < 0.02,
        "modal vs FE force: {:.3} % of P0",
        100.0 * worst
    );
}

/// The FE reference is converged on the rounded flat's impact at 100 km/h (from 0.25 m before
/// the flat's centre to 0.1 m after it, the peak at about 0.04 m after it): halving the step
/// (10 → 5 µs) or the mesh (16 → 8 elements per bay) changes the peak by less than 1 %
/// (measured over the longer window: 0.01 % and 0.4 %).
#[test]
fn rounded_flat_fe_peak_force_is_converged_in_step_and_mesh() {
    let mut s = rounded_flat(100.0);
    let x = s.irregularity.flat.position_m;
    s.run.start_m = Some(x - 0.25);
    s.run.to_m = Some(x + 0.1);
    let at = |h: f64, per_bay: usize| {
        let mut c = s.clone();
        c.fe.time_step_s = h;
        c.fe.elements_per_bay = per_bay;
        peak(&run_with(
            &c,
            TrackModel::Fe,
            &format!("conv-{h}-{per_bay}"),
        ))
    };
    let (base, half_step, coarse) = (at(1e-5, 16), at(5e-6, 16), at(1e-5, 8));
    println!(
        "FE peak at 100 km/h: {:.2} kN (10 us, 16/bay), {:.2} kN (5 us: {:+.3} %), {:.2} kN \
         (8/bay: {:+.3} %)",
        base * 1e-3,
        half_step * 1e-3,
        100.0 * (half_step / base - 1.0),
        coarse * 1e-3,
        100.0 * (coarse / base - 1.0)
    );
    assert!((half_step / base - 1.0).abs() < 0.01);
    assert!((coarse / base - 1.0).abs() < 0.01);
    assert!(
        base > 3.0 * s.vehicle.static_wheel_load_n,
        "an impact: {base} N"
    );
}

/// SPEC §7 at 100 km/h: the peak contact force over the impact of the rounded flat, modal
/// (90 rail modes, static correction, default tolerances) against FE (16 elements per bay,
/// default step), within 2 %. Measured: modal 336.62 kN, FE 339.48 kN (−0.84 %); without the
/// static correction +9.89 %.
#[test]
fn rounded_flat_peak_force_modal_vs_fe_at_100_kmh() {
    let (pm, pf) = compare_on_the_flat(100.0);
    assert!((pm / pf - 1.0).abs() < 0.02, "modal {pm} N vs FE {pf} N");
}

/// The same at 50 km/h. Measured: modal 222.01 kN, FE 222.85 kN (−0.38 %; without the static
/// correction +2.67 %).
#[test]
fn rounded_flat_peak_force_modal_vs_fe_at_50_kmh() {
    let (pm, pf) = compare_on_the_flat(50.0);
    assert!((pm / pf - 1.0).abs() < 0.02, "modal {pm} N vs FE {pf} N");
}

/// The benchmark's flat moved to strike at `phase` of the bay after sleeper 25 (16.25 m; 0 is
/// over the sleeper, 0.5 mid-bay), of `kind` (a fresh flat: the paper's 92.7 mm chord), Hertz
/// contact, at `speed_kmh`: one passage, as [`rounded_flat`].
fn strike(phase: f64, speed_kmh: f64, kind: FlatKind) -> Scenario {
    let mut s = rounded_flat(speed_kmh);
    let x = 16.25 + phase * s.track.sleeper_spacing_m;
    let flat = &mut s.irregularity.flat;
    flat.position_m = x;
    flat.kind = kind;
    if kind == FlatKind::Fresh {
        flat.length_m = Some(0.0927);
        flat.depth_m = None;
    }
    s.run.start_m = Some(x - 0.35);
    s.run.to_m = Some(x + 0.35);
    s
}

/// Modal at the defaults (rail and sleeper modes up to 6 kHz, the exponential integrator)
/// against FE over the cases; returns the largest |modal/FE − 1|.
fn defaults_against_fe(cases: &[(f64, f64, FlatKind)]) -> f64 {
    let mut worst = 0.0f64;
    for &(phase, speed, kind) in cases {
        let s = strike(phase, speed, kind);
        let name = format!("strike-{phase}-{speed}-{kind:?}");
        let modal = run_with(&s, TrackModel::Modal, &format!("{name}-modal"));
        let fe = run_with(&s, TrackModel::Fe, &format!("{name}-fe"));
        let (pm, pf) = (peak(&modal), peak(&fe));
        let dev = pm / pf - 1.0;
        println!(
            "{kind:?} flat, {phase} bay, {speed} km/h: modal {:.2} kN ({}; {} steps, {:.2} s), \
             FE {:.2} kN ({:.2} s): {:+.2} %",
            pm * 1e-3,
            modal.summary.track_discretisation,
            modal.summary.steps,
            modal.summary.wall_time_s,
            pf * 1e-3,
            fe.summary.wall_time_s,
            100.0 * dev
        );
        worst = worst.max(dev.abs());
    }
    worst
}

/// SPEC §7 at the defaults, not at one point: the rounded flat striking over a sleeper and
/// mid-bay, at 50 and 150 km/h, peak contact force within 2 % of the FE reference (the
/// 90-mode modal model of the paper missed the mid-bay strike at 100 km/h by +6.7 %).
/// Measured: −0.19 %, −0.18 % (50 km/h over a sleeper, mid-bay), +1.01 %, +0.03 % (150 km/h).
#[test]
fn defaults_match_fe_over_a_sleeper_and_mid_bay() {
    let cases = [
        (0.0, 50.0, FlatKind::Rounded),
        (0.5, 50.0, FlatKind::Rounded),
        (0.0, 150.0, FlatKind::Rounded),
        (0.5, 150.0, FlatKind::Rounded),
    ];
    let worst = defaults_against_fe(&cases);
    assert!(
        worst < 0.02,
        "worst modal/FE deviation {:.2} %",
        100.0 * worst
    );
}

/// The whole sweep: strikes over a sleeper, a quarter bay and mid-bay; 30 to 150 km/h; rounded
/// and fresh flats. About 5 minutes:
/// `cargo test -p sim-core --release --test fe_time -- --ignored --nocapture over_the_strike`.
#[test]
#[ignore = "about 5 min: the full strike x speed x flat sweep against FE"]
fn defaults_match_fe_over_the_strike_speed_flat_sweep() {
    let mut cases = Vec::new();
    for kind in [FlatKind::Rounded, FlatKind::Fresh] {
        for phase in [0.0, 0.25, 0.5] {
            for speed in [30.0, 50.0, 70.0, 100.0, 150.0] {
                cases.push((phase, speed, kind));
            }
        }
    }
    let worst = defaults_against_fe(&cases);
    assert!(
        worst < 0.02,
        "worst modal/FE deviation {:.2} %",
        100.0 * worst
    );
}
