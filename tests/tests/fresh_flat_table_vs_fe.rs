//! The modal model at its defaults against the FE reference with **table contact** (issue 11,
//! SPEC §7): the paper's fresh flat (92.7 mm chord on R = 0.5 m) through a contact table that
//! contact-precompute computes here, both track models reading the same table (its fitted
//! F = k δ^γ per wheel angle, the rigid drop and the pressure-centre offset). So the check is
//! of the track models and their contact solve with a table, not of the table itself.
//!
//! Default suite: strikes over a sleeper and mid-bay at 100 km/h. Ignored: the sweep over
//! 30–150 km/h and strikes over a sleeper, a quarter bay and mid-bay
//! (`cargo test -p railmodal-e2e --release --test fresh_flat_table_vs_fe -- --ignored --nocapture`).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use contact_precompute::sweep::run_sweep;
use railmodal_e2e::{options, plan, run_in_scratch, scratch_dir};
use sim_core::contact::ContactModel;
use sim_core::io::simulate::RunResult;
use sim_core::run::scenario::{Scenario, TrackModel};
use tables::model::PAPER_FRESH_FLAT_LENGTH_M;
use tables::{FlatKind, WheelSurface};

/// Peak contact forces of the two models agree to this (SPEC §7: 2 %).
const PEAK_TOLERANCE: f64 = 0.02;

/// The fresh-flat table, computed once per test process: wheel angles −10° to +10° by 0.25°
/// (the flat spans ±5.3°), loads 10–410 kN by 50 kN (the power-law fit per angle covers the
/// range between and beyond). About 1 s on two cores.
fn fresh_flat_table() -> &'static Path {
    static TABLE: OnceLock<PathBuf> = OnceLock::new();
    TABLE.get_or_init(|| {
        let loads: Vec<f64> = (0..9).map(|k| 10e3 + 50e3 * k as f64).collect();
        let p = plan(
            WheelSurface::FreshFlat {
                length_m: PAPER_FRESH_FLAT_LENGTH_M,
            },
            "-10:0.25:10",
            &loads,
        );
        let path = scratch_dir("fresh-flat-table").join("fresh.rmct");
        run_sweep(&p, &options(path.clone(), 2)).expect("the fresh-flat sweep");
        path
    })
}

/// The benchmark wheelset at `speed_kmh` with the table's fresh flat striking at `phase` of
/// the bay after sleeper 26 (16.25 m; 0 over the sleeper, 0.5 mid-bay): one passage, from
/// 0.35 m before the strike to 0.35 m after, sampled at 100 kHz (sampling the peak costs
/// < 0.1 %).
fn strike(phase: f64, speed_kmh: f64) -> Scenario {
    let mut s = Scenario::benchmark();
    let x = 16.25 + phase * s.track.sleeper_spacing_m;
    s.contact.model = ContactModel::Table(fresh_flat_table().to_path_buf());
    let flat = &mut s.irregularity.flat;
    flat.kind = FlatKind::Fresh;
    flat.length_m = Some(PAPER_FRESH_FLAT_LENGTH_M);
    flat.depth_m = None;
    flat.position_m = x;
    s.run.speed_kmh = speed_kmh;
    s.run.start_m = Some(x - 0.35);
    s.run.to_m = Some(x + 0.35);
    s.run.output_rate_hz = 100e3;
    s.output.plots = false;
    s
}

/// Run `s` with `model` into a scratch folder (removed after).
fn run_with(s: &Scenario, model: TrackModel, name: &str) -> RunResult {
    let mut s = s.clone();
    s.run.model = model;
    run_in_scratch(&s, name)
}

/// The largest |modal/FE − 1| of the peak contact force over `cases` (phase, km/h), printed.
fn worst_against_fe(cases: &[(f64, f64)]) -> f64 {
    let mut worst = 0.0f64;
    for &(phase, speed) in cases {
        let s = strike(phase, speed);
        let name = format!("fresh-{phase}-{speed}");
        let modal = run_with(&s, TrackModel::Modal, &format!("{name}-modal"));
        let fe = run_with(&s, TrackModel::Fe, &format!("{name}-fe"));
        let (pm, pf) = (
            modal.summary.peak_contact_force_n[0],
            fe.summary.peak_contact_force_n[0],
        );
        let dev = pm / pf - 1.0;
        println!(
            "fresh flat (table), {phase} bay, {speed} km/h: modal {:.2} kN ({} steps), \
             FE {:.2} kN: {:+.2} %",
            pm * 1e-3,
            modal.summary.steps,
            pf * 1e-3,
            100.0 * dev
        );
        // The flat must strike (the table's law, not the round tread, sets the peak).
        assert!(
            pf > 1.2 * modal.summary.static_contact_force_n[0],
            "no impact: {pf} N"
        );
        worst = worst.max(dev.abs());
    }
    worst
}

/// Over a sleeper and mid-bay at 100 km/h, the peak contact force within 2 % of the FE.
#[test]
fn fresh_flat_table_defaults_match_fe_over_a_sleeper_and_mid_bay() {
    let worst = worst_against_fe(&[(0.0, 100.0), (0.5, 100.0)]);
    assert!(
        worst < PEAK_TOLERANCE,
        "worst modal/FE deviation {:.2} %",
        100.0 * worst
    );
}

/// The sweep: strikes over a sleeper, a quarter bay and mid-bay at 30, 50, 70, 100 and
/// 150 km/h.
#[test]
#[ignore = "about a minute: the strike x speed sweep with table contact against FE"]
fn fresh_flat_table_defaults_match_fe_over_the_strike_speed_sweep() {
    let mut cases = Vec::new();
    for phase in [0.0, 0.25, 0.5] {
        for speed in [30.0, 50.0, 70.0, 100.0, 150.0] {
            cases.push((phase, speed));
        }
    }
    let worst = worst_against_fe(&cases);
    assert!(
        worst < PEAK_TOLERANCE,
        "worst modal/FE deviation {:.2} %",
        100.0 * worst
    );
}
