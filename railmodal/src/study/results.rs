//! What a study keeps of each run ([`RunOutcome`], a checkpoint record) and `results.csv`,
//! one row a run, every grid value and result a column whose name ends in its unit.
//!
//! The rows are in the study's run order whatever order the runs finished in, and every
//! number is written as the shortest decimal that reads back to the same f64, so the file's
//! bytes depend only on the runs' results: the same for any thread count, after a resume, and
//! for merged shards. The one exception is the last column, `wall_time_s`, which is measured.

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use sim_core::io::outputs::Summary;

use super::definition::RunPoint;
use super::placement::Placement;
use crate::StudyError;

/// The values taken from the run's impact, the passage of the flat at the run's strike
/// ([`sim_core::run::impacts::Impact`]), in the order of [`RunOutcome::impact`].
///
/// The design quantities are over the impact's window ([`sim_core::track::bending`]): the largest
/// railpad force over every rail seat of the flat wheel's rail and its sleeper (1-based), the
/// largest ballast force under that sleeper, the extremes of the rail bending moment at the
/// contact point and of that sleeper's moments at the wheel's rail seat and at its centre.
/// Moments are sagging positive (tension in the bottom fibre), so `min_` is the hogging
/// extreme; forces are compression positive.
pub const IMPACT_COLUMNS: [&str; 13] = [
    "impact_peak_force_n",
    "impact_peak_x_m",
    "impact_min_force_n",
    "impact_loss_of_contact_s",
    "impact_peak_rail_seat_force_n",
    "impact_peak_rail_seat_sleeper",
    "impact_peak_ballast_force_n",
    "impact_max_rail_bending_moment_nm",
    "impact_min_rail_bending_moment_nm",
    "impact_max_sleeper_seat_moment_nm",
    "impact_min_sleeper_seat_moment_nm",
    "impact_max_sleeper_centre_moment_nm",
    "impact_min_sleeper_centre_moment_nm",
];

/// A run's fate and results (a checkpoint record's payload).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunOutcome {
    /// Where its flat struck and where it ran; None if the run failed before (its table).
    pub placement: Option<Placement>,
    /// `finished`, `diverged` (the integration failed; the values are up to the failure) or
    /// `failed` (no simulation: its contact table could not be built, or its model refused
    /// the input).
    pub status: String,
    /// The error of a run that did not finish.
    pub message: Option<String>,
    /// [`IMPACT_COLUMNS`] of the impact at the strike (NaN: not sampled); None without a flat.
    pub impact: Option<Vec<f64>>,
    /// The flat wheel's static contact force (N) (wheel 1 without a flat).
    pub static_contact_force_n: Option<f64>,
    /// Per wheel, over the whole run: peak and minimum contact force (N), time without
    /// contact (s).
    pub wheels: Vec<[f64; 3]>,
    /// Integration steps.
    pub steps: u64,
    /// Wall time of the run (s).
    pub wall_time_s: f64,
}

impl RunOutcome {
    /// A run that failed before it could be simulated.
    pub fn failed(placement: Option<Placement>, message: String) -> Self {
        RunOutcome {
            placement,
            status: "failed".into(),
            message: Some(message),
            impact: None,
            static_contact_force_n: None,
            wheels: Vec::new(),
            steps: 0,
            wall_time_s: 0.0,
        }
    }

    /// The outcome of a simulated run from its summary.
    pub fn from_summary(placement: Placement, s: &Summary, wall_time_s: f64) -> Self {
        let impact = placement.flat_wheel.and_then(|w| {
            let x_f = placement.flat_position_m?;
            s.impacts
                .iter()
                .find(|i| {
                    i.wheel == w + 1 && (i.strike_x_m - x_f).abs() <= 1e-9 * x_f.abs().max(1.0)
                })
                .map(|i| {
                    vec![
                        i.peak_contact_force_n,
                        i.peak_x_m,
                        i.min_contact_force_n,
                        i.loss_of_contact_s,
                        i.peak_rail_seat_force_n,
                        i.peak_rail_seat_sleeper as f64,
                        i.peak_ballast_force_n,
                        i.max_rail_bending_moment_nm,
                        i.min_rail_bending_moment_nm,
                        i.max_sleeper_seat_moment_nm,
                        i.min_sleeper_seat_moment_nm,
                        i.max_sleeper_centre_moment_nm,
                        i.min_sleeper_centre_moment_nm,
                    ]
                })
        });
        let wheel = placement.flat_wheel.unwrap_or(0);
        RunOutcome {
            placement: Some(placement),
            status: s.status.clone(),
            message: s.message.clone(),
            impact,
            static_contact_force_n: s.static_contact_force_n.get(wheel).copied(),
            wheels: (0..s.peak_contact_force_n.len())
                .map(|w| {
                    [
                        s.peak_contact_force_n[w],
                        s.min_contact_force_n[w],
                        s.loss_of_contact_s[w],
                    ]
                })
                .collect(),
            steps: s.steps,
            wall_time_s,
        }
    }
}

/// The columns of `results.csv` for a study whose largest vehicle has `wheels` wheels.
pub fn columns(wheels: usize) -> Vec<String> {
    let mut c: Vec<String> = [
        "run",
        "speed_kmh",
        "flat_kind",
        "flat_length_m",
        "flat_depth_m",
        "strike_phase",
        "wheel_radius_m",
        "vehicle",
        "contact",
        "model",
        "flat_position_m",
        "flat_strikes_from_m",
        "start_m",
        "to_m",
        "status",
        "message",
    ]
    .map(String::from)
    .to_vec();
    c.extend(IMPACT_COLUMNS.map(String::from));
    c.push("static_contact_force_n".into());
    for w in 1..=wheels {
        c.push(format!("peak_contact_force_n_{w}"));
        c.push(format!("min_contact_force_n_{w}"));
        c.push(format!("loss_of_contact_s_{w}"));
    }
    c.push("steps".into());
    c.push("wall_time_s".into());
    c
}

/// The row of run `index` (0-based; the `run` column is 1-based), padded to `wheels` wheels.
pub fn row(index: usize, p: &RunPoint, o: &RunOutcome, wheels: usize) -> Vec<String> {
    let num = |v: Option<f64>| v.map(|v| v.to_string()).unwrap_or_default();
    let pl = o.placement.as_ref();
    let mut r = vec![
        (index + 1).to_string(),
        p.speed_kmh.to_string(),
        p.flat_kind.name().to_string(),
        num(p.flat_length_m),
        num(p.flat_depth_m),
        num(p.strike_phase),
        p.wheel_radius_m.to_string(),
        p.vehicle.name().to_string(),
        p.contact.to_string(),
        p.model.to_string(),
        num(pl.and_then(|p| p.flat_position_m)),
        num(pl.and_then(|p| p.strikes_from_m)),
        num(pl.map(|p| p.start_m)),
        num(pl.map(|p| p.to_m)),
        o.status.clone(),
        o.message.clone().unwrap_or_default(),
    ];
    match &o.impact {
        // A quantity that was never sampled (NaN, `null` in summary.json) is a blank.
        Some(v) => r.extend(
            (0..IMPACT_COLUMNS.len()).map(|k| num(v.get(k).copied().filter(|x| x.is_finite()))),
        ),
        None => r.extend(IMPACT_COLUMNS.map(|_| String::new())),
    }
    r.push(num(o.static_contact_force_n));
    for w in 0..wheels {
        match o.wheels.get(w) {
            Some(v) => r.extend(v.iter().map(|x| x.to_string())),
            None => r.extend([String::new(), String::new(), String::new()]),
        }
    }
    r.push(if o.status == "failed" {
        String::new()
    } else {
        o.steps.to_string()
    });
    r.push(o.wall_time_s.to_string());
    r
}

/// Write `results.csv` of the `runs` (index, outcome), in the order given, atomically.
pub fn write_results_csv(
    path: &Path,
    points: &[RunPoint],
    runs: &[(usize, RunOutcome)],
    wheels: usize,
) -> Result<(), StudyError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let write_err = |e: csv::Error| StudyError::io("writing", path, std::io::Error::other(e));
    w.write_record(columns(wheels)).map_err(write_err)?;
    for (i, o) in runs {
        w.write_record(row(*i, &points[*i], o, wheels))
            .map_err(write_err)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| StudyError::io("writing", path, std::io::Error::other(e.to_string())))?;
    write_atomically(path, &bytes)
}

/// Write `bytes` to `path` through a temporary file in the same folder and a rename, so that
/// `path` holds either its old content or all of the new.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), StudyError> {
    let tmp = path.with_extension(format!(
        "{}.tmp",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    let mut f = std::fs::File::create(&tmp).map_err(|e| StudyError::io("creating", &tmp, e))?;
    f.write_all(bytes)
        .and_then(|()| f.sync_all())
        .map_err(|e| StudyError::io("writing", &tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| StudyError::io("renaming into", path, e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::definition::StudyContact;

    #[test]
    fn a_row_has_a_value_or_a_blank_for_every_column() {
        let p = RunPoint {
            speed_kmh: 50.0,
            flat_kind: tables::FlatKind::None,
            flat_length_m: None,
            flat_depth_m: None,
            strike_phase: None,
            wheel_radius_m: 0.5,
            vehicle: sim_core::vehicle::VehicleKind::Wheelset,
            contact: StudyContact::Hertz,
            model: sim_core::run::scenario::TrackModel::Modal,
            flat_entry: 0,
        };
        let o = RunOutcome::failed(None, "no table, x".into());
        for wheels in [2, 8] {
            assert_eq!(row(0, &p, &o, wheels).len(), columns(wheels).len());
        }
        let mut done = o.clone();
        done.status = "finished".into();
        done.wheels = vec![[1.0, 0.5, 0.0]; 2];
        done.impact = Some(vec![1.0; IMPACT_COLUMNS.len()]);
        assert_eq!(row(3, &p, &done, 8).len(), columns(8).len());
        assert_eq!(row(3, &p, &done, 8)[0], "4", "the run column is 1-based");
    }

    #[test]
    fn numbers_are_written_so_that_they_read_back_exactly() {
        for v in [0.1_f64 + 0.2, 1.0 / 3.0, 74_600.123_456_789, 5e-324, 1e300] {
            let s = v.to_string();
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{s}");
        }
    }
}
