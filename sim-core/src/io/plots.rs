//! The plots of a run: contact force of every wheel against its track position and against
//! time, and the recorded rail-seat forces; the receptance |H(f)| of `railmodal frf`; the
//! rail modes needed of `railmodal modes-needed` (SVG and PNG, by `railmodal-plot`).

use std::path::Path;

use railmodal_plot::{write_figure, Figure, Series};
use rayon::prelude::*;

use crate::frf::receptance::Frf;
use crate::frf::truncation::ModesNeeded;
use crate::io::outputs::{History, Summary};
use crate::SimError;

/// Most impacts drawn in the impact zoom figure (the first ones of the run): as many as the
/// palette has distinct colours.
pub const MAX_ZOOMED_IMPACTS: usize = 7;

/// Write `contact_force_vs_x`, `contact_force_vs_t`, `contact_force_impacts` (with a flat)
/// and (if recorded) `rail_seat_forces` into `dir`. Every title carries the run's load case
/// and track as a caption; the contact-force plots draw the static load P0 as a reference.
pub fn write_plots(history: &History, summary: &Summary, dir: &Path) -> Result<(), SimError> {
    let caption = run_caption(summary);
    let titled = |what: &str| format!("{what}\n{caption}");
    let t_ms: Vec<f64> = history
        .column("t_s")
        .unwrap_or_default()
        .into_iter()
        .map(|t| t * 1e3)
        .collect();
    let mut by_x = Vec::new();
    let mut by_t = Vec::new();
    let mut x_range = (f64::INFINITY, f64::NEG_INFINITY);
    for w in 1..=summary.peak_contact_force_n.len() {
        let (Some(x), Some(f)) = (
            history.column(&format!("x_m_{w}")),
            history.column(&format!("force_n_{w}")),
        ) else {
            continue;
        };
        for &v in &x {
            x_range = (x_range.0.min(v), x_range.1.max(v));
        }
        let label = wheel_label(summary, w);
        by_x.push(Series::line(label.clone(), x, kn(f.clone())));
        by_t.push(Series::line(label, t_ms.clone(), kn(f)));
    }
    let p0 = static_load_kn(summary);
    if let Some(p0) = p0 {
        if x_range.0 <= x_range.1 {
            by_x.push(p0_line(p0, x_range));
        }
        if let (Some(&t0), Some(&t1)) = (t_ms.first(), t_ms.last()) {
            by_t.push(p0_line(p0, (t0, t1)));
        }
    }
    // The figures first, then all written at once (in parallel: each file is its own).
    let mut figures: Vec<(Figure, &str)> = Vec::new();
    let force = |title: String, x_label: &str, series| Figure {
        title,
        x_label: x_label.into(),
        y_label: "contact force [kN]".into(),
        series,
        log_y: false,
    };
    figures.push((
        force(
            titled("Wheel–rail contact force"),
            "wheel position x [m]",
            by_x,
        ),
        "contact_force_vs_x",
    ));
    figures.push((
        force(titled("Wheel–rail contact force"), "time t [ms]", by_t),
        "contact_force_vs_t",
    ));
    let impacts = impact_series(history, summary);
    if !impacts.is_empty() {
        let shown = summary.impacts.len().min(MAX_ZOOMED_IMPACTS);
        let mut what = match one_wheel(summary) {
            Some(w) => format!(
                "Contact force at each impact of {}",
                wheel_label(summary, w)
            ),
            None => "Contact force at each impact".into(),
        };
        if shown < summary.impacts.len() {
            what += &format!(" (the first {shown} of {})", summary.impacts.len());
        }
        let mut series = impacts;
        if let Some(p0) = p0 {
            series.push(p0_line(p0, (-ZOOM_HALF_WIDTH_M, ZOOM_HALF_WIDTH_M)));
        }
        figures.push((
            force(
                titled(&what),
                "wheel position from the strike point x - x_strike [m]",
                series,
            ),
            "contact_force_impacts",
        ));
    }
    let seats: Vec<Series> = history
        .columns
        .iter()
        .filter(|c| c.starts_with("rail_seat_force_n_"))
        .filter_map(|c| {
            let label = c.trim_start_matches("rail_seat_force_n_").replace('_', " ");
            Some(Series::line(
                format!("rail seat {label}"),
                t_ms.clone(),
                kn(history.column(c)?),
            ))
        })
        .collect();
    if !seats.is_empty() {
        figures.push((
            Figure {
                title: titled("Railpad (rail-seat) forces"),
                x_label: "time t [ms]".into(),
                y_label: "rail-seat force [kN]".into(),
                series: seats,
                log_y: false,
            },
            "rail_seat_forces",
        ));
    }
    figures.par_iter().try_for_each(|(figure, stem)| {
        write_figure(figure, dir, stem)?;
        Ok(())
    })
}

/// Half-width of the impact zoom around each strike point (m).
pub const ZOOM_HALF_WIDTH_M: f64 = 0.3;

/// Newtons to kilonewtons.
fn kn(v: Vec<f64>) -> Vec<f64> {
    v.into_iter().map(|f| f * 1e-3).collect()
}

/// The caption of a run's plots: its load case, then its track, model and integrator.
fn run_caption(s: &Summary) -> String {
    format!(
        "{}\n{}\n{}; {} integrator",
        s.load_case, s.track_layout, s.track_discretisation, s.integrator
    )
}

/// The legend label of wheel `w` (1-based): "wheel 1: wheelset 1 right (flat)".
fn wheel_label(s: &Summary, w: usize) -> String {
    let name = s.wheel_names.get(w - 1).cloned().unwrap_or_default();
    let flat = if s.flat_wheels.contains(&w) {
        " (flat)"
    } else {
        ""
    };
    format!("wheel {w}: {name}{flat}")
}

/// The mean static contact force P0 (kN), if the summary has one.
fn static_load_kn(s: &Summary) -> Option<f64> {
    let f = &s.static_contact_force_n;
    (!f.is_empty()).then(|| 1e-3 * f.iter().sum::<f64>() / f.len() as f64)
}

/// The static load P0 (kN) as a dashed reference line over `range`.
fn p0_line(p0: f64, range: (f64, f64)) -> Series {
    Series::dashed(
        format!("static load P0 = {p0:.1} kN"),
        vec![range.0, range.1],
        vec![p0, p0],
    )
    .with_color([110, 110, 110])
}

/// The wheel (1-based) of every zoomed impact, if they are all on one wheel.
fn one_wheel(s: &Summary) -> Option<usize> {
    let mut wheels = s.impacts.iter().take(MAX_ZOOMED_IMPACTS).map(|i| i.wheel);
    let first = wheels.next()?;
    wheels.all(|w| w == first).then_some(first)
}

/// The contact force of the first [`MAX_ZOOMED_IMPACTS`] impacts against the wheel's
/// distance from the strike point, within [`ZOOM_HALF_WIDTH_M`] of it.
fn impact_series(history: &History, s: &Summary) -> Vec<Series> {
    let same_wheel = one_wheel(s).is_some();
    s.impacts
        .iter()
        .take(MAX_ZOOMED_IMPACTS)
        .filter_map(|i| {
            let x = history.column(&format!("x_m_{}", i.wheel))?;
            let f = history.column(&format!("force_n_{}", i.wheel))?;
            let (dx, f): (Vec<f64>, Vec<f64>) = x
                .iter()
                .zip(&f)
                .map(|(&x, &f)| (x - i.strike_x_m, f * 1e-3))
                .filter(|(d, _)| d.abs() <= ZOOM_HALF_WIDTH_M)
                .unzip();
            let wheel = if same_wheel {
                String::new()
            } else {
                format!("wheel {}, ", i.wheel)
            };
            let label = format!(
                "{wheel}x = {:.2} m: peak {:.1} kN",
                i.strike_x_m,
                i.peak_contact_force_n * 1e-3
            );
            (!dx.is_empty()).then(|| Series::line(label, dx, f))
        })
        .collect()
}

/// Write `frf.svg` and `frf.png` into `dir`: |H| (m/N, log scale) against f (Hz).
pub fn write_frf_plot(frf: &Frf, label: &str, title: &str, dir: &Path) -> Result<(), SimError> {
    write_figure(
        &Figure {
            title: title.into(),
            x_label: "frequency f [Hz]".into(),
            y_label: "receptance |H| [m/N]".into(),
            series: vec![Series::line(label, frf.f_hz.clone(), frf.magnitude())],
            log_y: true,
        },
        dir,
        "frf",
    )?;
    Ok(())
}

/// Write `modes_needed.svg` and `.png` into `dir`: rail modes needed against sleeper bays,
/// one series per f_max (the paper's Fig. 12), with the capped counts drawn apart
/// (`modes_needed_series`). `caption` says what track and tolerance.
pub fn write_modes_needed_plot(
    rows: &[ModesNeeded],
    reference_modes: usize,
    caption: &str,
    dir: &Path,
) -> Result<(), SimError> {
    write_figure(
        &Figure {
            title: format!("Rail modes needed, criterion (18)\n{caption}"),
            x_label: "sleeper bays".into(),
            y_label: "elastic rail modes".into(),
            series: modes_needed_series(rows, reference_modes),
            log_y: false,
        },
        dir,
        "modes_needed",
    )?;
    Ok(())
}

/// The points of Fig. 12: one series per f_max of the counts found, and one grey series of
/// the counts equal to `reference_modes`. Those are a cap, not a result (no fewer modes than
/// the reference meet the tolerance), and are labelled so, with their f_max.
fn modes_needed_series(rows: &[ModesNeeded], reference_modes: usize) -> Vec<Series> {
    let mut fmax: Vec<f64> = rows.iter().map(|r| r.fmax_hz).collect();
    fmax.sort_by(f64::total_cmp);
    fmax.dedup();
    let khz = |f: f64| format!("0-{} kHz", f * 1e-3);
    let mut series: Vec<Series> = fmax
        .iter()
        .map(|&f| {
            let (x, y) = rows
                .iter()
                .filter(|r| r.fmax_hz == f && r.modes != reference_modes)
                .map(|r| (r.bays as f64, r.modes as f64))
                .unzip();
            Series::points(khz(f), x, y)
        })
        .collect();
    let capped: Vec<&ModesNeeded> = rows.iter().filter(|r| r.modes == reference_modes).collect();
    if !capped.is_empty() {
        let mut which: Vec<f64> = capped.iter().map(|r| r.fmax_hz).collect();
        which.sort_by(f64::total_cmp);
        which.dedup();
        let which: Vec<String> = which.into_iter().map(khz).collect();
        series.push(
            Series::points(
                format!(
                    "{}: capped at the {reference_modes} reference modes, more needed \
                     (raise --reference-modes)",
                    which.join(", ")
                ),
                capped.iter().map(|r| r.bays as f64).collect(),
                capped.iter().map(|r| r.modes as f64).collect(),
            )
            .with_color([160, 160, 160]),
        );
    }
    series
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(bays: usize, fmax_hz: f64, modes: usize) -> ModesNeeded {
        ModesNeeded {
            bays,
            rail_length_m: bays as f64 * 0.65,
            x_m: 0.0,
            fmax_hz,
            modes,
            criterion_pct: 1.0,
            top_mode_hz: 0.0,
        }
    }

    /// A count equal to the reference is drawn as a capped point, apart from its f_max's
    /// series, never as a result.
    #[test]
    fn capped_counts_are_drawn_apart_and_labelled() {
        let rows = [
            row(35, 3000.0, 86),
            row(45, 3000.0, 106),
            row(35, 4000.0, 115),
            row(45, 4000.0, 120),
        ];
        let series = modes_needed_series(&rows, 120);
        assert_eq!(series.len(), 3);
        assert_eq!(series[1].label, "0-4 kHz");
        assert_eq!(
            (series[1].x.clone(), series[1].y.clone()),
            (vec![35.0], vec![115.0])
        );
        let capped = &series[2];
        assert!(
            capped.label.starts_with("0-4 kHz: capped at the 120"),
            "{}",
            capped.label
        );
        assert_eq!(
            (capped.x.clone(), capped.y.clone()),
            (vec![45.0], vec![120.0])
        );
        let uncapped = modes_needed_series(&rows[..3], 120);
        assert!(uncapped.iter().all(|s| !s.label.contains("capped")));
    }
}
