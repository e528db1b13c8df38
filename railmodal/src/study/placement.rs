//! Each run's scenario: the base scenario with the run's grid values, and the flat's strike
//! placed by phase in a sleeper bay with room for the run-in and run-out.
//!
//! The flat wheel's centre is at the strike x_f when the flat's centre faces the rail
//! (`irregularity.flat.position_m`, SPEC §3). With a strike phase φ the strike is
//! x_f = b_k + φ s, b_k the k-th sleeper and s the spacing: φ = 0 over a sleeper, 0.5 mid-bay.
//! k is the middle sleeper of the track, or the first one after it from which the vehicle
//! (whose rearmost wheelset must start in the third bay, as every run does) has the whole
//! run-in before the strike. The run starts `run_in_m` before the strike and stops `run_out_m`
//! after it (the flat wheel's x). The flat strikes only from x_f − πR on
//! (`irregularity.flat.strikes_from_m`): the wheel is round over the run-in, so the run-in can
//! be as long as the static start needs to settle, and the run's impact is the flat's first.
//!
//! # The default run-in: [`DEFAULT_RUN_IN_M`] or [`DEFAULT_RUN_IN_S`] of travel
//!
//! The start is the static equilibrium; the moving wheel then settles into its periodic state
//! over the sleepers, ringing at the wheel-on-track resonance. Measured on the benchmark
//! wheelset (150 mm x 2.15 mm rounded flat over a sleeper, 2026-12-21), the impact's peak
//! against the run-in:
//!
//! | run-in | 1.42 m | 2.84 m | 5 m | 7 m | 10 m | 14 m |
//! | --- | --- | --- | --- | --- | --- | --- |
//! | 40 km/h (kN) | 232.2 | 232.1 | 232.1 | 232.2 | 232.1 | 232.0 |
//! | 120 km/h (kN) | 394.9 | 399.1 | 404.4 | 405.3 | 404.6 | 404.3 |
//! | 200 km/h (kN) | 469.0 | 468.2 | 472.9 | 472.9 | 472.9 | 472.6 |
//!
//! From 5 m on the peak stays within 0.25 % of the 14 m run's; at 2.84 m, the longest a
//! flat striking every 2πR allows, it is 1.3 % low at 120 km/h. The settling takes about as
//! long in time as in distance at low speed (0.13 s at 40 km/h), hence the time bound for
//! fast runs: 0.15 s is 12.5 m at 300 km/h.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use sim_core::contact::ContactModel;
use sim_core::run::scenario::Scenario;
use sim_core::run::{default_stop_position, start_position};
use sim_core::vehicle::Vehicle;
use sim_core::SimError;
use tables::FlatKind;

use super::definition::{RunPoint, RunWindow, StudyContact};

/// The default run-in's distance (m); see the module docs.
pub const DEFAULT_RUN_IN_M: f64 = 5.0;

/// The default run-in's time of travel (s), if longer; see the module docs.
pub const DEFAULT_RUN_IN_S: f64 = 0.15;

/// Where a run's flat strikes and where the run starts and stops (the `results.csv` columns
/// `flat_position_m`, `flat_strikes_from_m`, `start_m`, `to_m`: `railmodal simulate
/// --flat-position-m X --flat-strikes-from-m Y --start-m S --to-m E` with the run's grid values
/// repeats the run).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Placement {
    /// x_f (m); None without a flat.
    pub flat_position_m: Option<f64>,
    /// The front wheelset's start x (m).
    pub start_m: f64,
    /// The front wheelset's stop x (m).
    pub to_m: f64,
    /// Where the flat starts to strike (`irregularity.flat.strikes_from_m`, m): x_f − πR;
    /// None without a flat.
    pub strikes_from_m: Option<f64>,
    /// The wheel whose strike is the run's impact (0-based); None without a flat.
    pub flat_wheel: Option<usize>,
}

/// The scenario of run `p` on `base`: its grid values, its contact law (`table`, the path
/// of the table built for it) and its placement. Plots only when `plots`.
pub fn run_scenario(
    base: &Scenario,
    p: &RunPoint,
    window: &RunWindow,
    table: Option<&Path>,
    plots: bool,
) -> Result<(Scenario, Placement), SimError> {
    let mut s = base.clone();
    s.run.speed_kmh = p.speed_kmh;
    s.irregularity.wheel_radius_m = p.wheel_radius_m;
    s.vehicle.kind = p.vehicle;
    s.run.model = p.model;
    let kind = p.flat_kind;
    let flat = &mut s.irregularity.flat;
    flat.kind = kind;
    flat.length_m = p.flat_length_m;
    flat.depth_m = if kind == FlatKind::Rounded {
        p.flat_depth_m
    } else {
        None
    };
    s.contact.model = match (&p.contact, table) {
        (StudyContact::Hertz, _) => ContactModel::Hertz,
        (StudyContact::Built, Some(t)) => ContactModel::Table(t.to_path_buf()),
        // Not built yet (the runs' check): a placeholder the check replaces by Hertz.
        (StudyContact::Built, None) => ContactModel::Table(PathBuf::from("table")),
        (StudyContact::File(path), _) => ContactModel::Table(path.clone()),
    };
    s.output.plots = plots;
    let placement = place(&mut s, p, window)?;
    Ok((s, placement))
}

/// Place the strike of `s`'s flat (see the module docs) and set the run's start and stop.
fn place(s: &mut Scenario, p: &RunPoint, window: &RunWindow) -> Result<Placement, SimError> {
    let vehicle = Vehicle::new(&s.vehicle)?;
    let (Some(phase), Some(_)) = (p.strike_phase, p.flat_length_m) else {
        // No flat: the base scenario's own start and stop.
        let start = start_position(s, &vehicle);
        let to = match s.run.duration_s {
            Some(d) => start + s.speed_m_s() * d,
            None => s.run.to_m.unwrap_or_else(|| default_stop_position(s)),
        };
        return Ok(Placement {
            flat_position_m: None,
            start_m: start,
            to_m: to,
            strikes_from_m: None,
            flat_wheel: None,
        });
    };
    let wheels = s
        .irregularity
        .flat
        .wheels
        .resolve(vehicle.wheel_count(), "irregularity.flat.wheels")?;
    let w = wheels[0];
    let offset = vehicle.wheels()[w].x_offset_m;
    let r = p.wheel_radius_m;
    let run_in = window
        .run_in_m
        .unwrap_or(DEFAULT_RUN_IN_M.max(DEFAULT_RUN_IN_S * s.speed_m_s()));
    let run_out = window.run_out_m.unwrap_or(PI * r);
    let t = &s.track;
    let spacing = t.sleeper_spacing_m;
    let mut free = s.clone();
    free.run.start_m = None;
    let front_min = start_position(&free, &vehicle);
    let stop_max = default_stop_position(s);
    let mut k = (t.sleepers - 1) / 2;
    let strike = |k: usize| t.sleeper_x_m(k) + phase * spacing;
    let start_of = |k: usize| strike(k) - offset - run_in;
    if start_of(k) < front_min {
        k += ((front_min - start_of(k)) / spacing - 1e-9).ceil() as usize;
    }
    let x_f = strike(k);
    let (start, to) = (x_f - offset - run_in, x_f - offset + run_out);
    if k + 1 >= t.sleepers || to > stop_max {
        return Err(SimError::invalid(
            "the track's length (track.sleepers)",
            format!(
                "{} sleepers at {spacing} m leave no room for a {} with a {run_in:.3} m run-in \
                 and a {run_out:.3} m run-out (run.run_in_m, run.run_out_m): its front \
                 wheelset must run from x >= {front_min:.3} m to x <= {stop_max:.3} m; add \
                 sleepers in the base scenario or shorten the run",
                t.sleepers, p.vehicle
            ),
        ));
    }
    let strikes_from = x_f - PI * r;
    s.irregularity.flat.position_m = x_f;
    s.irregularity.flat.strikes_from_m = Some(strikes_from);
    s.run.start_m = Some(start);
    s.run.to_m = Some(to);
    s.run.duration_s = None;
    Ok(Placement {
        flat_position_m: Some(x_f),
        start_m: start,
        to_m: to,
        strikes_from_m: Some(strikes_from),
        flat_wheel: Some(w),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(vehicle: &str, phase: f64) -> RunPoint {
        RunPoint {
            speed_kmh: 100.0,
            flat_kind: FlatKind::Rounded,
            flat_length_m: Some(0.15),
            flat_depth_m: Some(2.15e-3),
            strike_phase: Some(phase),
            wheel_radius_m: 0.5,
            vehicle: crate::study::definition::vehicle_kind(vehicle).unwrap(),
            contact: StudyContact::Hertz,
            model: sim_core::run::scenario::TrackModel::Modal,
            flat_entry: 0,
        }
    }

    #[test]
    fn a_wheelset_strikes_in_the_middle_bay_at_its_phase() {
        let base = Scenario::benchmark();
        for phase in [0.0, 0.25, 0.5] {
            let (s, p) = run_scenario(
                &base,
                &point("wheelset", phase),
                &RunWindow::default(),
                None,
                false,
            )
            .unwrap();
            let x_f = 16.25 + phase * 0.65;
            assert!((p.flat_position_m.unwrap() - x_f).abs() < 1e-12);
            assert!((p.start_m - (x_f - DEFAULT_RUN_IN_M)).abs() < 1e-12);
            assert_eq!(s.irregularity.flat.strikes_from_m, Some(x_f - PI * 0.5));
            assert!((p.to_m - (x_f + PI * 0.5)).abs() < 1e-12);
            assert_eq!(s.irregularity.flat.position_m, x_f);
            s.validate().unwrap();
        }
    }

    #[test]
    fn a_car_strikes_where_it_fits_and_every_wheel_stays_on_the_track() {
        let base = Scenario::benchmark();
        let (s, p) = run_scenario(
            &base,
            &point("car", 0.5),
            &RunWindow::default(),
            None,
            false,
        )
        .unwrap();
        let v = Vehicle::new(&s.vehicle).unwrap();
        let mut free = s.clone();
        free.run.start_m = None;
        assert!(p.start_m >= start_position(&free, &v) - 1e-12);
        assert!(p.to_m <= default_stop_position(&s));
        // Still over the sleeper grid at the asked phase.
        let phase = (p.flat_position_m.unwrap() / 0.65).fract();
        assert!((phase - 0.5).abs() < 1e-9, "{phase}");
    }

    #[test]
    fn a_run_that_does_not_fit_says_what_to_change() {
        let base = Scenario::benchmark();
        let window = RunWindow {
            run_in_m: Some(30.0),
            run_out_m: None,
        };
        let e = run_scenario(&base, &point("wheelset", 0.0), &window, None, false)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("track.sleepers") && e.contains("run.run_in_m"),
            "{e}"
        );
    }
}
