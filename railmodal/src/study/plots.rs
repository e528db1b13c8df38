//! The study's figures (SVG + PNG in `DIR/plots`), one set per flat (and per wheel radius,
//! vehicle, contact law and track model when those are swept):
//!
//! - each result of [`QUANTITIES`] against speed (the impact's peak contact force, rail-seat
//!   force, rail bending moment under the wheel, and the sleeper's moments at the rail seat and
//!   the centre), a line per strike position and the envelope over the strike positions
//!   (dashed: the largest and the smallest);
//! - a heat map of the peak contact force over speed x strike position.

use std::collections::BTreeMap;
use std::path::Path;

use railmodal_plot::colour_map::{write_colour_map, ColourMap};
use railmodal_plot::{write_figure, Figure, Series};

use tables::FlatKind;

use super::definition::RunPoint;
use super::results::{RunOutcome, IMPACT_COLUMNS};
use crate::StudyError;

/// The plotted results: (column of [`IMPACT_COLUMNS`], file stem, axis label, colour-bar
/// label, scale to the axis unit; a negative scale plots a hogging moment as positive).
pub const QUANTITIES: [(&str, &str, &str, &str, f64); 5] = [
    (
        "impact_peak_force_n",
        "peak-contact-force",
        "peak contact force at the impact [kN]",
        "peak force [kN]",
        1e-3,
    ),
    (
        "impact_peak_rail_seat_force_n",
        "peak-rail-seat-force",
        "peak rail-seat force [kN]",
        "rail-seat force [kN]",
        1e-3,
    ),
    (
        "impact_max_rail_bending_moment_nm",
        "rail-bending-moment",
        "peak rail bending moment under the wheel (sagging) [kN m]",
        "rail moment [kN m]",
        1e-3,
    ),
    (
        "impact_max_sleeper_seat_moment_nm",
        "sleeper-seat-moment",
        "peak sleeper moment at the rail seat (sagging) [kN m]",
        "seat moment [kN m]",
        1e-3,
    ),
    (
        "impact_min_sleeper_centre_moment_nm",
        "sleeper-centre-moment",
        "peak sleeper moment at the centre (hogging, -M) [kN m]",
        "centre moment [kN m]",
        -1e-3,
    ),
];

/// The runs of one figure set: the grid values other than speed and strike position.
type GroupKey = (usize, String, String, String, String, String);

/// Write the figures of `runs` into `dir`.
pub fn write_study_plots(
    dir: &Path,
    points: &[RunPoint],
    runs: &[(usize, RunOutcome)],
) -> Result<(), StudyError> {
    let mut groups: BTreeMap<GroupKey, Vec<(usize, &RunOutcome)>> = BTreeMap::new();
    for (i, o) in runs {
        let p = &points[*i];
        if p.strike_phase.is_none() {
            continue; // no flat: no impact to plot
        }
        let key = (
            p.flat_entry,
            format!("{:?}/{:?}", p.flat_length_m, p.flat_depth_m),
            p.wheel_radius_m.to_string(),
            p.vehicle.name().to_string(),
            p.contact.to_string(),
            p.model.to_string(),
        );
        groups.entry(key).or_default().push((*i, o));
    }
    let several = |f: fn(&RunPoint) -> String| {
        let mut v: Vec<String> = points.iter().map(f).collect();
        v.sort();
        v.dedup();
        v.len() > 1
    };
    let swept = [
        several(|p| p.wheel_radius_m.to_string()),
        several(|p| p.vehicle.name().to_string()),
        several(|p| p.contact.to_string()),
        several(|p| p.model.to_string()),
    ];
    for runs in groups.values() {
        let p = &points[runs[0].0];
        let stem = group_stem(p, swept);
        let caption = group_caption(p);
        for (column, name, label, short_label, scale) in QUANTITIES {
            let k = IMPACT_COLUMNS
                .iter()
                .position(|c| *c == column)
                .unwrap_or(0);
            let table = value_table(points, runs, k, scale);
            write_figure(
                &speed_figure(&table, label, &caption),
                dir,
                &format!("{stem}-{name}"),
            )
            .map_err(plot_error)?;
            if column == "impact_peak_force_n" && table.speeds.len() > 1 && table.phases.len() > 1 {
                write_colour_map(
                    &heat_map(&table, label, short_label, &caption),
                    dir,
                    &format!("{stem}-{name}-map"),
                )
                .map_err(plot_error)?;
            }
        }
    }
    Ok(())
}

fn plot_error(e: railmodal_plot::PlotError) -> StudyError {
    StudyError::Mismatch(format!("writing the study's plots: {e}"))
}

/// One result over speed x strike phase (NaN where a run has no value).
struct ValueTable {
    speeds: Vec<f64>,
    phases: Vec<f64>,
    /// `values[phase][speed]`.
    values: Vec<Vec<f64>>,
}

fn value_table(
    points: &[RunPoint],
    runs: &[(usize, &RunOutcome)],
    column: usize,
    scale: f64,
) -> ValueTable {
    let mut speeds: Vec<f64> = runs.iter().map(|(i, _)| points[*i].speed_kmh).collect();
    let mut phases: Vec<f64> = runs
        .iter()
        .filter_map(|(i, _)| points[*i].strike_phase)
        .collect();
    for v in [&mut speeds, &mut phases] {
        v.sort_by(f64::total_cmp);
        v.dedup();
    }
    let mut values = vec![vec![f64::NAN; speeds.len()]; phases.len()];
    for (i, o) in runs {
        let p = &points[*i];
        let (Some(s), Some(f)) = (
            speeds.iter().position(|&v| v == p.speed_kmh),
            phases.iter().position(|&v| Some(v) == p.strike_phase),
        ) else {
            continue;
        };
        if let Some(v) = o.impact.as_ref().and_then(|v| v.get(column)) {
            values[f][s] = v * scale;
        }
    }
    ValueTable {
        speeds,
        phases,
        values,
    }
}

/// A line per strike phase against speed, and the envelope over the phases.
fn speed_figure(t: &ValueTable, label: &str, caption: &str) -> Figure {
    let mut series = Vec::new();
    for (f, phase) in t.phases.iter().enumerate() {
        let (x, y) = finite_pairs(&t.speeds, &t.values[f]);
        series.push(Series::line(format!("strike at {phase} bay"), x, y));
    }
    if t.phases.len() > 1 {
        let envelope = |pick: fn(f64, f64) -> f64| -> Vec<f64> {
            (0..t.speeds.len())
                .map(|s| {
                    t.values
                        .iter()
                        .map(|row| row[s])
                        .filter(|v| v.is_finite())
                        .reduce(pick)
                        .unwrap_or(f64::NAN)
                })
                .collect()
        };
        let (x, y) = finite_pairs(&t.speeds, &envelope(f64::max));
        series.push(Series::dashed("envelope: largest", x, y).with_color([0, 0, 0]));
        let (x, y) = finite_pairs(&t.speeds, &envelope(f64::min));
        series.push(Series::dashed("envelope: smallest", x, y).with_color([110, 110, 110]));
    }
    Figure {
        title: format!("{} against speed\n{caption}", first_word_upper(label)),
        x_label: "speed [km/h]".into(),
        y_label: label.into(),
        series,
        log_y: false,
    }
}

fn finite_pairs(x: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>) {
    x.iter()
        .zip(y)
        .filter(|(_, y)| y.is_finite())
        .map(|(x, y)| (*x, *y))
        .unzip()
}

/// The peak over speed x strike phase, on a uniform grid of the smallest steps of each (each
/// cell takes the run nearest to it; a uniform grid of runs maps one to one).
fn heat_map(t: &ValueTable, label: &str, short_label: &str, caption: &str) -> ColourMap {
    let step = |v: &[f64]| {
        v.windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min)
    };
    let (ds, df) = (step(&t.speeds), step(&t.phases));
    let cells = |v: &[f64], d: f64| ((v[v.len() - 1] - v[0]) / d).round() as usize + 1;
    let (nx, ny) = (cells(&t.speeds, ds), cells(&t.phases, df));
    let nearest = |v: &[f64], x: f64| {
        (0..v.len())
            .min_by(|&a, &b| (v[a] - x).abs().total_cmp(&(v[b] - x).abs()))
            .unwrap_or(0)
    };
    let mut values = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        let f = nearest(&t.phases, t.phases[0] + j as f64 * df);
        for i in 0..nx {
            let s = nearest(&t.speeds, t.speeds[0] + i as f64 * ds);
            values.push(t.values[f][s]);
        }
    }
    ColourMap {
        title: format!(
            "{} over speed and strike position\n{caption}",
            first_word_upper(label)
        ),
        x_label: "speed [km/h]".into(),
        y_label: "strike position [% of the bay: 0 over a sleeper, 50 mid-bay]".into(),
        value_label: short_label.into(),
        outline_label: "runs".into(),
        x0: t.speeds[0],
        y0: 100.0 * t.phases[0],
        dx: ds,
        dy: 100.0 * df,
        nx,
        ny,
        values,
        outline_above: f64::MIN,
    }
}

fn first_word_upper(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_uppercase().chain(c).collect(),
        None => String::new(),
    }
}

/// The file stem of a group: the flat, and the swept values among R, vehicle, contact, model.
fn group_stem(p: &RunPoint, swept: [bool; 4]) -> String {
    let mm = |v: Option<f64>| {
        v.map(|v| format!("{}", (v * 1e5).round() / 1e2))
            .unwrap_or_default()
    };
    let mut s = format!("{}-{}mm", p.flat_kind.name(), mm(p.flat_length_m));
    if p.flat_kind == FlatKind::Rounded {
        s.push_str(&format!("x{}mm", mm(p.flat_depth_m)));
    }
    let contact = Path::new(&p.contact.to_string())
        .file_stem()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    for (on, part) in swept.into_iter().zip([
        format!("R{}m", p.wheel_radius_m),
        p.vehicle.name().to_string(),
        contact,
        p.model.to_string(),
    ]) {
        if on {
            s.push('-');
            s.push_str(&part);
        }
    }
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn group_caption(p: &RunPoint) -> String {
    // Millimetres to the micrometre, without trailing zeros: 150, 2.15, 92.7.
    let mm = |v: Option<f64>| {
        let t = format!("{:.3}", v.unwrap_or(0.0) * 1e3);
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    };
    let flat = if p.flat_kind == FlatKind::Rounded {
        format!(
            "rounded flat {} x {} mm",
            mm(p.flat_length_m),
            mm(p.flat_depth_m)
        )
    } else {
        format!(
            "fresh flat {} mm ({} mm deep)",
            mm(p.flat_length_m),
            mm(p.flat_depth_m)
        )
    };
    format!(
        "{flat}; R = {} m; {}; {} contact; {} model",
        p.wheel_radius_m,
        p.vehicle.name(),
        p.contact,
        p.model
    )
}
