//! The default bandwidth (`track.bandwidth_hz` = 6 kHz, `"auto"` mode counts) for the car on
//! its 101-sleeper, 65 m track: the cheap default-suite case of the mode study
//! (`scripts/mode_convergence.py`; docs/validation-tests.md, "Rail modes from a bandwidth").
//!
//! Measured on 2026-12-24 (`railmodal simulate`, the script's passages and scenario, with the
//! closed-form Hertz constant): 6 kHz (532 rail modes, 8 sleeper modes) against 11 kHz
//! (1 034, 11) over a sleeper, a quarter bay and mid-bay: 50 km/h −0.07/−0.04/−0.08 %,
//! 100 km/h −0.19/−0.41/+0.25 %, 150 km/h +0.31/−0.56/−0.16 %. This test's case (the
//! benchmark scenario, k_H = 90 GN/m^1.5): −0.37 % (279.8 against 280.9 kN).

use sim_core::io::simulate::run_in_memory;
use sim_core::run::scenario::Scenario;
use sim_core::vehicle::VehicleKind;
use tables::FlatKind;

/// One passage of the rounded flat on wheel 1 of the car at `speed_kmh`, striking `phase` of a
/// bay past sleeper 48 (30.55 m: the rear wheelset stays on the rail), with every mode up to
/// `bandwidth_hz`.
fn car_passage(speed_kmh: f64, phase: f64, bandwidth_hz: f64) -> Scenario {
    let mut s = Scenario::benchmark();
    s.vehicle.kind = VehicleKind::Car;
    s.track.sleepers = 101;
    s.track.bandwidth_hz = bandwidth_hz;
    s.output.plots = false;
    s.output.rail_seat_sleepers = vec![48];
    let spacing = s.track.sleeper_spacing_m;
    let x = (47.0 + phase) * spacing;
    let flat = &mut s.irregularity.flat;
    assert_eq!(flat.kind, FlatKind::Rounded);
    flat.position_m = x;
    s.run.speed_kmh = speed_kmh;
    s.run.start_m = Some(x - 3.5 * spacing);
    s.run.to_m = Some(x + 1.075);
    s
}

/// Peak contact force of wheel 1 (N).
fn peak(s: &Scenario) -> f64 {
    let r = run_in_memory(s, &Default::default(), &Default::default()).unwrap();
    r.summary.peak_contact_force_n[0]
}

/// At 100 km/h, a quarter bay past a sleeper (the worst 100 km/h case of the study), the
/// default 6 kHz keeps the car's impact peak within 1 % of the 11 kHz model's.
#[test]
fn the_default_bandwidth_holds_the_car_peak_to_one_percent_of_11_khz() {
    let default = car_passage(100.0, 0.25, Scenario::benchmark().track.bandwidth_hz);
    let reference = car_passage(100.0, 0.25, 11e3);
    let (p, q) = (peak(&default), peak(&reference));
    let deviation = p / q - 1.0;
    println!("car, 100 km/h, quarter bay: 6 kHz {p:.1} N, 11 kHz {q:.1} N, {deviation:+.4}");
    assert!(deviation.abs() < 0.01, "{:+.2} %", 100.0 * deviation);
}
