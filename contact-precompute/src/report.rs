//! The `report` command: check a table's fitted exponents against Hertz.
//!
//! [`summarize`] turns a [`ContactTable`] into a [`Report`]: one [`AngleReport`] row per
//! table angle and a [`Summary`] of the facts to check first:
//!
//! * far from the flat the contact is a round wheel's, so gamma -> 1.5 and k -> k_H (Hertz);
//! * at alpha = 0 a fresh flat lies on the rail along its whole length, a line contact, so
//!   gamma is near 1;
//! * the fit residuals and the solver's complementarity violations are small.
//!
//! k has units N/m^gamma, so k/k_H is a pure ratio only where gamma = 1.5. The report therefore
//! also gives, per angle, the ratio of the fitted elastic approach to the Hertz approach at
//! one reference load, `delta/delta_H`, which compares the two laws at any gamma (1 means the
//! same stiffness as Hertz there, > 1 softer).
//!
//! [`render_text`] prints the report as a fixed-width table; [`write_plots`] draws F against
//! delta_e (log-log, with the fitted power laws), the stiffness at the reference load, gamma,
//! delta/delta_H, eta, e and the total approach against alpha as SVG and PNG (drawn by
//! `railmodal_plot`), each titled with the geometry and materials.
//!
//! Since k's unit depends on gamma, the stiffness plot compares the laws at the reference
//! load F_ref instead, on linear axes: the secant constant F_ref / delta^1.5 over k_H, which is
//! (delta_H / delta)^1.5, and the tangent stiffness dF/d delta = gamma F / delta over Hertz's
//! 1.5 F / delta_H, which is (gamma / 1.5) (delta_H / delta). Both are 1 for Hertz.
//!
//! The table stores SI units; the report shows mm, kN, GPa and degrees for reading, and its
//! JSON form ([`Report`] serialised) keeps SI units, with the angle also in degrees
//! (`alpha_deg`).

use std::fmt::Write as _;
#[cfg(feature = "plots")]
use std::path::{Path, PathBuf};

use serde::Serialize;
use tables::{
    ContactTable, Geometry, Material, SolverKind, SolverRecord, TableHeader, WheelSurface,
};

#[cfg(feature = "plots")]
use crate::error::ContactError;
#[cfg(feature = "plots")]
use railmodal_plot::{write_figure, write_figure_log_x, Figure, Series};

/// The exponent of the Hertz law F = k_H delta^1.5.
pub const HERTZ_GAMMA: f64 = 1.5;

/// Most loads drawn as separate lines in the offset and approach plots.
#[cfg(feature = "plots")]
const MAX_PLOTTED_LOADS: usize = 6;

/// Colour of reference curves (Hertz, rigid) in the plots: black.
#[cfg(feature = "plots")]
const REFERENCE_COLOR: [u8; 3] = [0, 0, 0];

/// Everything the report says about one table; serialisable as JSON (SI units).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    /// The table's header: software version, geometry, materials, solver settings.
    pub header: TableHeader,
    /// Wheel surface kind: `none`, `fresh`, `rounded` or `profile`.
    pub surface_kind: String,
    /// Half-angle (rad) of the wheel's defect: for |alpha| beyond it the rigid contact is on
    /// the round tread. `None` for a user profile (its extent is not known here); 0 for a
    /// round wheel.
    pub defect_half_angle_rad: Option<f64>,
    /// The table's loads (N).
    pub loads_n: Vec<f64>,
    /// The load at which `delta_over_delta_hertz` compares the laws (N): the geometric mean
    /// of the smallest and largest load.
    pub reference_load_n: f64,
    /// Hertz constant of the round wheel (N/m^1.5).
    pub round_wheel_hertz_constant: f64,
    /// One row per table angle, in table order.
    pub angles: Vec<AngleReport>,
    /// The facts to check first.
    pub summary: Summary,
}

/// The fit at one table angle, next to Hertz.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct AngleReport {
    /// Wheel angle alpha (rad).
    pub alpha_rad: f64,
    /// Wheel angle alpha (deg).
    pub alpha_deg: f64,
    /// Rigid drop eta(alpha) (m).
    pub rigid_drop_m: f64,
    /// Rigid first-touch offset from the wheel centre (m).
    pub rigid_contact_x_m: f64,
    /// Fitted k of F = k delta_e^gamma (N/m^gamma).
    pub k: f64,
    /// Fitted gamma (-).
    pub gamma: f64,
    /// Hertz constant for the local radii (N/m^1.5).
    pub k_hertz: f64,
    /// k / k_H: a pure ratio only where gamma = 1.5 (-).
    pub k_over_k_hertz: f64,
    /// Fitted approach over the Hertz approach at [`Report::reference_load_n`]:
    /// (F/k)^(1/gamma) / (F/k_H)^(2/3) (-); 1 is Hertz's stiffness, > 1 softer.
    pub delta_over_delta_hertz: f64,
    /// RMS log-space residual of the fit (-).
    pub fit_residual: f64,
    /// Largest complementarity violation over this angle's cases (-).
    pub max_complementarity_violation: f64,
}

/// The summary facts of a [`Report`]. Entries are `None` only for a table with no angles or
/// no cases (an invalid table).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Smallest fitted gamma and its angle.
    pub gamma_min: Option<AtAngle>,
    /// Largest fitted gamma and its angle.
    pub gamma_max: Option<AtAngle>,
    /// The angles farthest from the flat: the first table angle if it is < 0 and the last
    /// if it is > 0. Here gamma should be near 1.5 and k near k_H.
    pub far_from_flat: Vec<AngleCheck>,
    /// The table angle nearest to alpha = 0, if the table's range contains 0 (full flat
    /// contact for a fresh flat: gamma near 1).
    pub at_zero: Option<AngleCheck>,
    /// Largest fit residual and its angle.
    pub worst_fit_residual: Option<AtAngle>,
    /// Largest complementarity violation over all cases, with its case.
    pub worst_complementarity: Option<AtCase>,
    /// The solver, e.g. `qp (interior-point QP, clarabel), tolerance 1e-9`.
    pub solver: String,
    /// The mesh rule, e.g. `automatic: 32 cells across the narrowest patch dimension, cell
    /// aspect <= 2`.
    pub mesh: String,
    /// Fewest and most cells in a case's final potential contact box.
    pub cells: Option<[u32; 2]>,
}

/// A value found at one table angle.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct AtAngle {
    /// The value.
    pub value: f64,
    /// The angle (deg).
    pub alpha_deg: f64,
}

/// A value found at one case.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct AtCase {
    /// The value.
    pub value: f64,
    /// The case's angle (deg).
    pub alpha_deg: f64,
    /// The case's load (N).
    pub load_n: f64,
}

/// The fit at one angle singled out by the summary.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct AngleCheck {
    /// The angle (deg).
    pub alpha_deg: f64,
    /// Fitted gamma (-).
    pub gamma: f64,
    /// k / k_H (-).
    pub k_over_k_hertz: f64,
    /// See [`AngleReport::delta_over_delta_hertz`].
    pub delta_over_delta_hertz: f64,
    /// Whether |alpha| is beyond the defect's half-angle (`None` if that is unknown).
    pub beyond_defect: Option<bool>,
}

/// Summarise `table` for the report. Never panics; on an invalid table (see
/// [`ContactTable::validate`]) rows or summary entries may be missing.
pub fn summarize(table: &ContactTable) -> Report {
    let reference_load_n = reference_load(&table.loads_n);
    let angles: Vec<AngleReport> = table
        .angles_rad
        .iter()
        .zip(&table.angle_fits)
        .enumerate()
        .map(|(i, (&alpha, fit))| {
            let cases = angle_cases(table, i);
            AngleReport {
                alpha_rad: alpha,
                alpha_deg: alpha.to_degrees(),
                rigid_drop_m: fit.rigid_drop_m,
                rigid_contact_x_m: fit.rigid_contact_x_m,
                k: fit.k,
                gamma: fit.gamma,
                k_hertz: fit.k_hertz,
                k_over_k_hertz: fit.k / fit.k_hertz,
                delta_over_delta_hertz: approach_ratio(
                    fit.k,
                    fit.gamma,
                    fit.k_hertz,
                    reference_load_n,
                ),
                fit_residual: fit.fit_residual,
                max_complementarity_violation: cases
                    .iter()
                    .map(|c| c.complementarity_violation)
                    .fold(0.0, f64::max),
            }
        })
        .collect();
    let half_angle = defect_half_angle(&table.header.geometry);
    let summary = summarize_rows(table, &angles, half_angle);
    Report {
        header: table.header.clone(),
        surface_kind: table.header.geometry.surface.kind_name().to_string(),
        defect_half_angle_rad: half_angle,
        loads_n: table.loads_n.clone(),
        reference_load_n,
        round_wheel_hertz_constant: table.round_wheel_hertz_constant,
        angles,
        summary,
    }
}

/// The cases of angle index `i` (fewer than the loads, or none, if the table is short).
fn angle_cases(table: &ContactTable, i: usize) -> &[tables::CaseResult] {
    let n = table.loads_n.len();
    let start = i.saturating_mul(n).min(table.cases.len());
    let end = (start + n).min(table.cases.len());
    &table.cases[start..end]
}

/// Geometric mean of the smallest and largest load (N); NaN without loads.
fn reference_load(loads_n: &[f64]) -> f64 {
    match (loads_n.first(), loads_n.last()) {
        (Some(lo), Some(hi)) => (lo * hi).sqrt(),
        _ => f64::NAN,
    }
}

/// (F/k)^(1/gamma) / (F/k_H)^(1/1.5): fitted over Hertz approach at load F.
fn approach_ratio(k: f64, gamma: f64, k_hertz: f64, load_n: f64) -> f64 {
    (load_n / k).powf(1.0 / gamma) / (load_n / k_hertz).powf(1.0 / HERTZ_GAMMA)
}

/// Half-angle (rad) of the part of the tread that is not round; see
/// [`Report::defect_half_angle_rad`].
fn defect_half_angle(g: &Geometry) -> Option<f64> {
    let r = g.wheel_radius_m;
    match &g.surface {
        WheelSurface::Round => Some(0.0),
        WheelSurface::FreshFlat { length_m } => Some((0.5 * length_m / r).clamp(-1.0, 1.0).asin()),
        WheelSurface::RoundedFlat { length_m, .. } => Some(0.5 * length_m / r),
        WheelSurface::Profile { .. } => None,
    }
}

/// Depth of a fresh flat of chord `length` on a wheel of radius `r` (m).
fn chord_depth(r: f64, length: f64) -> f64 {
    r - (r * r - 0.25 * length * length).max(0.0).sqrt()
}

/// The [`Summary`] of the rows of `table`.
fn summarize_rows(table: &ContactTable, rows: &[AngleReport], half_angle: Option<f64>) -> Summary {
    let check = |row: &AngleReport| AngleCheck {
        alpha_deg: row.alpha_deg,
        gamma: row.gamma,
        k_over_k_hertz: row.k_over_k_hertz,
        delta_over_delta_hertz: row.delta_over_delta_hertz,
        beyond_defect: half_angle.map(|h| row.alpha_rad.abs() > h),
    };
    let far_from_flat = far_rows(rows).into_iter().map(check).collect();
    let at_zero = row_at_zero(rows).map(check);
    Summary {
        gamma_min: extreme(rows, |r| r.gamma, |a, b| a < b),
        gamma_max: extreme(rows, |r| r.gamma, |a, b| a > b),
        far_from_flat,
        at_zero,
        worst_fit_residual: extreme(rows, |r| r.fit_residual, |a, b| a > b),
        worst_complementarity: worst_complementarity(table),
        solver: solver_text(&table.header.solver),
        mesh: mesh_text(&table.header.solver),
        cells: cells_range(table),
    }
}

/// The row whose `value` is best by `better` (the first one on ties), with its angle.
fn extreme(
    rows: &[AngleReport],
    value: impl Fn(&AngleReport) -> f64,
    better: impl Fn(f64, f64) -> bool,
) -> Option<AtAngle> {
    let mut best: Option<AtAngle> = None;
    for row in rows {
        let v = value(row);
        if best.is_none_or(|b| better(v, b.value)) {
            best = Some(AtAngle {
                value: v,
                alpha_deg: row.alpha_deg,
            });
        }
    }
    best
}

/// The first row if its angle is < 0 and the last if its angle is > 0.
fn far_rows(rows: &[AngleReport]) -> Vec<&AngleReport> {
    let mut far = Vec::new();
    if let Some(first) = rows.first().filter(|r| r.alpha_rad < 0.0) {
        far.push(first);
    }
    if let Some(last) = rows.last().filter(|r| r.alpha_rad > 0.0) {
        far.push(last);
    }
    far
}

/// The row nearest to alpha = 0, if the rows' angles span 0.
fn row_at_zero(rows: &[AngleReport]) -> Option<&AngleReport> {
    let (first, last) = (rows.first()?, rows.last()?);
    if first.alpha_rad > 0.0 || last.alpha_rad < 0.0 {
        return None;
    }
    rows.iter()
        .min_by(|a, b| a.alpha_rad.abs().total_cmp(&b.alpha_rad.abs()))
}

/// The case with the largest complementarity violation.
fn worst_complementarity(table: &ContactTable) -> Option<AtCase> {
    let n_loads = table.loads_n.len().max(1);
    let (index, case) = table.cases.iter().enumerate().max_by(|a, b| {
        a.1.complementarity_violation
            .total_cmp(&b.1.complementarity_violation)
    })?;
    let angle = table
        .angles_rad
        .get(index / n_loads)
        .copied()
        .unwrap_or(f64::NAN);
    let load = table
        .loads_n
        .get(index % n_loads)
        .copied()
        .unwrap_or(f64::NAN);
    Some(AtCase {
        value: case.complementarity_violation,
        alpha_deg: angle.to_degrees(),
        load_n: load,
    })
}

/// Fewest and most cells of a case.
fn cells_range(table: &ContactTable) -> Option<[u32; 2]> {
    let cells = table.cases.iter().map(|c| c.cells);
    Some([cells.clone().min()?, cells.max()?])
}

/// One line describing the solver.
fn solver_text(s: &SolverRecord) -> String {
    let what = match s.solver {
        SolverKind::Qp => "interior-point QP, clarabel",
        SolverKind::Cg => "bound-constrained CG with FFT convolution",
    };
    format!("{} ({what}), tolerance {:e}", s.solver.name(), s.tolerance)
}

/// One line describing the mesh rule.
fn mesh_text(s: &SolverRecord) -> String {
    match s.cell_size_override_m {
        Some([dx, dy]) => format!(
            "fixed cell size {} mm x {} mm (--cell-size-m)",
            trim(dx * 1e3, 4),
            trim(dy * 1e3, 4)
        ),
        None => format!(
            "automatic: {} cells across the narrowest patch dimension, cell aspect <= {}",
            s.cells_across,
            trim(s.max_aspect, 3)
        ),
    }
}

/// `value` with at most `decimals` decimals, trailing zeros removed: 10.0 -> "10".
pub(crate) fn trim(value: f64, decimals: usize) -> String {
    let s = format!("{value:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A number for a table column: fixed-point with 4 decimals for moderate sizes, otherwise
/// scientific, right-aligned in `width`.
fn num(value: f64, width: usize) -> String {
    let a = value.abs();
    if value == 0.0 || (1e-2..1e4).contains(&a) {
        format!("{value:>width$.4}")
    } else {
        format!("{value:>width$.3e}")
    }
}

/// The report as readable text: a header block, one row per angle, and the summary.
pub fn render_text(report: &Report, table: &ContactTable) -> String {
    let mut out = String::new();
    render_header(&mut out, report, table);
    out.push('\n');
    render_rows(&mut out, report);
    out.push('\n');
    render_summary(&mut out, report);
    out
}

/// Append one `label  value` line of the header block.
fn line(out: &mut String, label: &str, value: impl std::fmt::Display) {
    // Writing to a String cannot fail.
    let _ = writeln!(out, "  {label:<25}{value}");
}

/// The header block: what the table is.
fn render_header(out: &mut String, report: &Report, table: &ContactTable) {
    let g = &report.header.geometry;
    out.push_str("Contact table report: fitted F = k delta_e^gamma against Hertz\n\n");
    line(out, "software version", &report.header.software_version);
    line(
        out,
        "wheel radius",
        format!("{} mm", trim(g.wheel_radius_m * 1e3, 3)),
    );
    let transverse = if g.wheel_transverse_radius_m.is_infinite() {
        "infinite (cylindrical tread)".to_string()
    } else {
        format!("{} mm", trim(g.wheel_transverse_radius_m * 1e3, 3))
    };
    line(out, "wheel transverse radius", transverse);
    line(
        out,
        "rail crown radius",
        format!("{} mm", trim(g.rail_crown_radius_m * 1e3, 3)),
    );
    line(
        out,
        "wheel surface",
        surface_text(g, report.defect_half_angle_rad),
    );
    line(out, "wheel material", material_text(&g.wheel_material));
    line(out, "rail material", material_text(&g.rail_material));
    line(out, "solver", &report.summary.solver);
    line(out, "mesh", &report.summary.mesh);
    if let Some([lo, hi]) = report.summary.cells {
        line(out, "cells per case", format!("{lo} .. {hi}"));
    }
    line(
        out,
        "angles",
        axis_text(table.angles_rad.iter().map(|a| a.to_degrees()), "deg"),
    );
    line(
        out,
        "loads",
        axis_text(table.loads_n.iter().map(|f| f / 1e3), "kN"),
    );
    line(
        out,
        "reference load",
        format!(
            "{} kN (for delta/delta_H)",
            trim(report.reference_load_n / 1e3, 3)
        ),
    );
    line(
        out,
        "round-wheel Hertz",
        format!("K_H = {:.4e} N/m^1.5", report.round_wheel_hertz_constant),
    );
}

/// One line naming the geometry and materials, for plot subtitles: wheel radius, the tread
/// (flat kind and size), the rail crown, E and nu.
#[cfg(feature = "plots")]
pub(crate) fn geometry_subtitle(g: &Geometry) -> String {
    let mm = |v: f64| trim(v * 1e3, 3);
    let surface = match &g.surface {
        WheelSurface::Round => "round wheel".to_string(),
        WheelSurface::FreshFlat { length_m } => format!(
            "fresh flat {} mm (depth {} mm)",
            mm(*length_m),
            mm(chord_depth(g.wheel_radius_m, *length_m))
        ),
        WheelSurface::RoundedFlat { length_m, depth_m } => format!(
            "rounded flat {} mm, depth {} mm",
            mm(*length_m),
            mm(*depth_m)
        ),
        WheelSurface::Profile { deviation_m, .. } => {
            format!("measured profile ({} points)", deviation_m.len())
        }
    };
    let transverse = if g.wheel_transverse_radius_m.is_finite() {
        format!(" (transverse {} mm)", mm(g.wheel_transverse_radius_m))
    } else {
        String::new()
    };
    let material = |m: &Material| {
        format!(
            "E {} GPa, ν {}",
            trim(m.young_pa / 1e9, 3),
            trim(m.poisson, 4)
        )
    };
    let materials = if g.wheel_material == g.rail_material {
        material(&g.wheel_material)
    } else {
        format!(
            "wheel {}; rail {}",
            material(&g.wheel_material),
            material(&g.rail_material)
        )
    };
    format!(
        "R {} mm{transverse}, {surface}, rail crown {} mm; {materials}",
        mm(g.wheel_radius_m),
        mm(g.rail_crown_radius_m)
    )
}

/// The wheel surface and its dimensions.
fn surface_text(g: &Geometry, half_angle: Option<f64>) -> String {
    let mm = |v: f64| trim(v * 1e3, 3);
    let spans = half_angle
        .map(|h| format!(", spans alpha in +-{} deg", trim(h.to_degrees(), 3)))
        .unwrap_or_default();
    match &g.surface {
        WheelSurface::Round => "round (no flat)".to_string(),
        WheelSurface::FreshFlat { length_m } => format!(
            "fresh flat: length {} mm, depth {} mm{spans}",
            mm(*length_m),
            mm(chord_depth(g.wheel_radius_m, *length_m))
        ),
        WheelSurface::RoundedFlat { length_m, depth_m } => format!(
            "rounded flat: length {} mm, depth {} mm{spans}",
            mm(*length_m),
            mm(*depth_m)
        ),
        WheelSurface::Profile {
            source,
            deviation_m,
            ..
        } => {
            let lo = deviation_m.iter().copied().fold(0.0, f64::min);
            let hi = deviation_m.iter().copied().fold(0.0, f64::max);
            format!(
                "profile {source:?}: {} points, radius deviation {} .. {} mm",
                deviation_m.len(),
                mm(lo),
                mm(hi)
            )
        }
    }
}

/// E and nu of a material.
fn material_text(m: &Material) -> String {
    format!(
        "E = {} GPa, nu = {}",
        trim(m.young_pa / 1e9, 3),
        trim(m.poisson, 4)
    )
}

/// `n values, first .. last unit` for an axis already in display units.
fn axis_text(values: impl Iterator<Item = f64>, unit: &str) -> String {
    let values: Vec<f64> = values.collect();
    match (values.first(), values.last()) {
        (Some(first), Some(last)) => format!(
            "{} values, {} .. {} {unit}",
            values.len(),
            trim(*first, 4),
            trim(*last, 4)
        ),
        _ => "none".to_string(),
    }
}

/// The per-angle table.
fn render_rows(out: &mut String, report: &Report) {
    let _ = writeln!(
        out,
        "{:>11} {:>10} {:>14} {:>8} {:>14} {:>11} {:>11} {:>10}",
        "alpha [deg]",
        "eta [mm]",
        "k [N/m^gamma]",
        "gamma",
        "k_H [N/m^1.5]",
        "k/k_H",
        "d/d_H",
        "residual"
    );
    for row in &report.angles {
        let _ = writeln!(
            out,
            "{:>11.3} {:>10.4} {:>14.4e} {:>8.4} {:>14.4e} {} {} {:>10.2e}",
            row.alpha_deg,
            row.rigid_drop_m * 1e3,
            row.k,
            row.gamma,
            row.k_hertz,
            num(row.k_over_k_hertz, 11),
            num(row.delta_over_delta_hertz, 11),
            row.fit_residual
        );
    }
}

/// The summary lines.
fn render_summary(out: &mut String, report: &Report) {
    let s = &report.summary;
    out.push_str("Summary\n");
    if let (Some(lo), Some(hi)) = (s.gamma_min, s.gamma_max) {
        line(
            out,
            "gamma range",
            format!(
                "{:.4} (at {:.3} deg) .. {:.4} (at {:.3} deg)",
                lo.value, lo.alpha_deg, hi.value, hi.alpha_deg
            ),
        );
    }
    for (n, far) in s.far_from_flat.iter().enumerate() {
        let label = if n == 0 { "far from the flat" } else { "" };
        line(out, label, far_text(far));
    }
    if s.far_from_flat.is_empty() {
        line(
            out,
            "far from the flat",
            "no table angle away from alpha = 0",
        );
    } else {
        line(
            out,
            "",
            "expected: gamma -> 1.5 and k -> k_H (Hertz) far from the flat",
        );
    }
    if let Some(zero) = &s.at_zero {
        line(
            out,
            "at alpha = 0",
            format!(
                "gamma {:.4} at {:.3} deg; {}",
                zero.gamma,
                zero.alpha_deg,
                zero_expectation(&report.surface_kind)
            ),
        );
    }
    if let Some(worst) = s.worst_fit_residual {
        line(
            out,
            "largest fit residual",
            format!("{:.3e} at {:.3} deg", worst.value, worst.alpha_deg),
        );
    }
    if let Some(worst) = s.worst_complementarity {
        line(
            out,
            "largest complementarity",
            format!(
                "{:.3e} at {:.3} deg, {} kN",
                worst.value,
                worst.alpha_deg,
                trim(worst.load_n / 1e3, 3)
            ),
        );
    }
}

/// One far-from-the-flat angle: gamma and k against Hertz.
fn far_text(far: &AngleCheck) -> String {
    let beyond = match far.beyond_defect {
        Some(true) => ", beyond the flat",
        Some(false) => ", still on the flat: the table range may be too short",
        None => "",
    };
    format!(
        "alpha {:.3} deg: gamma {:.4} ({:+.2} % from 1.5), k/k_H {:.4}, d/d_H {:.4}{beyond}",
        far.alpha_deg,
        far.gamma,
        100.0 * (far.gamma / HERTZ_GAMMA - 1.0),
        far.k_over_k_hertz,
        far.delta_over_delta_hertz
    )
}

/// What gamma at alpha = 0 should be, by surface kind.
fn zero_expectation(kind: &str) -> &'static str {
    match kind {
        "fresh" => "expected near 1 (the whole flat on the rail: a line contact)",
        "none" => "expected 1.5 (round wheel: Hertz)",
        _ => "the flat's centre is at the contact",
    }
}

/// Write the report's plots into `dir` (created if missing), each as SVG and PNG, and return
/// the files written:
///
/// * `force_vs_approach`: F against delta_e on log-log axes for a few angles (the cases as
///   points, the fitted F = k delta_e^gamma as lines) and the round wheel's Hertz law: the
///   plot for checking the exponents;
/// * `k_vs_angle`: the stiffness at the reference load against Hertz (module docs), linear;
/// * `gamma_vs_angle`: gamma(alpha) and Hertz's 1.5;
/// * `approach_ratio_vs_angle`: delta/delta_H at the reference load, and Hertz's 1;
/// * `rigid_drop_vs_angle`: eta(alpha) (fine curve) with the solve angles marked;
/// * `offset_vs_angle`: the pressure-centre offset e(alpha, F) for up to 6 loads, and the
///   rigid first-touch offset;
/// * `approach_vs_angle`: the total approach eta + delta_e for the same loads, and eta.
#[cfg(feature = "plots")]
pub fn write_plots(table: &ContactTable, dir: &Path) -> Result<Vec<PathBuf>, ContactError> {
    let report = summarize(table);
    let subtitle = geometry_subtitle(&table.header.geometry);
    let mut files = write_figure_log_x(
        &titled(force_approach_figure(table), &subtitle),
        dir,
        "force_vs_approach",
    )?;
    let figures = [
        ("k_vs_angle", k_figure(&report)),
        ("gamma_vs_angle", gamma_figure(table)),
        ("approach_ratio_vs_angle", approach_ratio_figure(&report)),
        ("rigid_drop_vs_angle", rigid_drop_figure(table)),
        ("offset_vs_angle", offset_figure(table)),
        ("approach_vs_angle", approach_figure(table)),
    ];
    for (stem, figure) in figures {
        files.extend(write_figure(&titled(figure, &subtitle), dir, stem)?);
    }
    Ok(files)
}

/// `figure` with `subtitle` as the title's second line.
#[cfg(feature = "plots")]
fn titled(mut figure: Figure, subtitle: &str) -> Figure {
    figure.title = format!("{}\n{subtitle}", figure.title);
    figure
}

/// Most angles drawn in the F-delta plot.
#[cfg(feature = "plots")]
const MAX_PLOTTED_ANGLES: usize = 4;

/// The angles of the F-delta plot: up to [`MAX_PLOTTED_ANGLES`] spread over alpha >= 0 (from
/// the angle nearest 0; flats are mirror-symmetric) when the table spans 0, else over all.
#[cfg(feature = "plots")]
fn chosen_angles(table: &ContactTable) -> Vec<usize> {
    let a = &table.angles_rad;
    let spans_zero = a.first().is_some_and(|&f| f <= 0.0) && a.last().is_some_and(|&l| l >= 0.0);
    let start = if spans_zero {
        (0..a.len())
            .min_by(|&i, &j| a[i].abs().total_cmp(&a[j].abs()))
            .unwrap_or(0)
    } else {
        0
    };
    representative_loads(a.len() - start, MAX_PLOTTED_ANGLES)
        .into_iter()
        .map(|i| i + start)
        .collect()
}

/// F against delta_e (mm, kN; log-log) at the chosen angles, with the fits, and the round
/// wheel's F = K_H delta^1.5.
#[cfg(feature = "plots")]
fn force_approach_figure(table: &ContactTable) -> Figure {
    let mut series = Vec::new();
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for (n, i) in chosen_angles(table).into_iter().enumerate() {
        let cases = angle_cases(table, i);
        let delta: Vec<f64> = cases.iter().map(|c| c.elastic_approach_m).collect();
        let (dmin, dmax) = delta
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(l, h), &d| (l.min(d), h.max(d)));
        lo = lo.min(dmin);
        hi = hi.max(dmax);
        let fit = &table.angle_fits[i];
        let colour = PLOT_COLOURS[n % PLOT_COLOURS.len()];
        let alpha = trim(table.angles_rad[i].to_degrees(), 2);
        let loads = table.loads_n[..cases.len()]
            .iter()
            .map(|f| f / 1e3)
            .collect();
        series.push(
            Series::points(
                format!("α = {alpha}°: cases"),
                delta.iter().map(|d| d * 1e3).collect(),
                loads,
            )
            .with_color(colour),
        );
        let (x, y) = power_law(fit.k, fit.gamma, dmin, dmax);
        series.push(
            Series::line(format!("α = {alpha}°: fit γ = {:.3}", fit.gamma), x, y)
                .with_color(colour),
        );
    }
    if hi > 0.0 {
        let (x, y) = power_law(table.round_wheel_hertz_constant, HERTZ_GAMMA, lo, hi);
        series.push(Series::dashed("round wheel: Hertz γ = 1.5", x, y).with_color(REFERENCE_COLOR));
    }
    Figure {
        title: "Load F against elastic approach δₑ, fits F = k·δₑ^γ".into(),
        x_label: "elastic approach δₑ [mm]  (log)".into(),
        y_label: "load F [kN]  (log)".into(),
        series,
        log_y: true,
    }
}

/// Colours of the F-delta plot's angles (points and fit alike): the plot crate's palette.
#[cfg(feature = "plots")]
const PLOT_COLOURS: [[u8; 3]; 4] = [[0, 114, 178], [213, 94, 0], [0, 158, 115], [204, 121, 167]];

/// 24 points of F = k delta^gamma (delta in mm, F in kN), delta log-spaced over [lo, hi] m.
#[cfg(feature = "plots")]
fn power_law(k: f64, gamma: f64, lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let n = 24;
    let delta: Vec<f64> = (0..n)
        .map(|j| lo * (hi / lo).powf(j as f64 / (n - 1) as f64))
        .collect();
    let force = delta.iter().map(|d| k * d.powf(gamma) / 1e3).collect();
    (delta.iter().map(|d| d * 1e3).collect(), force)
}

/// x-axis label of every plot.
#[cfg(feature = "plots")]
const ALPHA_LABEL: &str = "wheel angle α [deg]  (0: flat centre at the bottom)";

/// The table angles in degrees.
#[cfg(feature = "plots")]
fn angles_deg(table: &ContactTable) -> Vec<f64> {
    table.angles_rad.iter().map(|a| a.to_degrees()).collect()
}

/// One value per angle fit.
#[cfg(feature = "plots")]
fn per_angle(table: &ContactTable, value: impl Fn(&tables::AngleFit) -> f64) -> Vec<f64> {
    table.angle_fits.iter().map(value).collect()
}

/// The stiffness at the reference load against Hertz, secant and tangent (module docs).
#[cfg(feature = "plots")]
fn k_figure(report: &Report) -> Figure {
    let x: Vec<f64> = report.angles.iter().map(|r| r.alpha_deg).collect();
    let secant = report
        .angles
        .iter()
        .map(|r| r.delta_over_delta_hertz.powf(-HERTZ_GAMMA))
        .collect();
    let tangent = report
        .angles
        .iter()
        .map(|r| r.gamma / HERTZ_GAMMA / r.delta_over_delta_hertz)
        .collect();
    Figure {
        title: format!(
            "Contact stiffness at F_ref = {} kN against Hertz",
            trim(report.reference_load_n / 1e3, 2)
        ),
        x_label: ALPHA_LABEL.into(),
        y_label: "stiffness / Hertz's [-]".into(),
        series: vec![
            Series::line("secant: (F/δₑ^1.5) / k_H", x.clone(), secant),
            Series::line("tangent: (dF/dδₑ) / Hertz's", x.clone(), tangent),
            Series::dashed("Hertz: 1", x.clone(), vec![1.0; x.len()]).with_color(REFERENCE_COLOR),
        ],
        log_y: false,
    }
}

/// delta/delta_H at the reference load against alpha, and Hertz's 1.
#[cfg(feature = "plots")]
fn approach_ratio_figure(report: &Report) -> Figure {
    let x: Vec<f64> = report.angles.iter().map(|r| r.alpha_deg).collect();
    let ratio = report
        .angles
        .iter()
        .map(|r| r.delta_over_delta_hertz)
        .collect();
    Figure {
        title: format!(
            "Elastic approach δₑ/δ_H against Hertz at F_ref = {} kN",
            trim(report.reference_load_n / 1e3, 2)
        ),
        x_label: ALPHA_LABEL.into(),
        y_label: "δₑ / δ_H [-]  (> 1: softer than Hertz)".into(),
        series: vec![
            Series::line("fit (F_ref/k)^(1/γ) / δ_H", x.clone(), ratio),
            Series::dashed("Hertz: 1", x.clone(), vec![1.0; x.len()]).with_color(REFERENCE_COLOR),
        ],
        log_y: false,
    }
}

/// gamma(alpha) against Hertz's 1.5.
#[cfg(feature = "plots")]
fn gamma_figure(table: &ContactTable) -> Figure {
    let x = angles_deg(table);
    let hertz = vec![HERTZ_GAMMA; x.len()];
    Figure {
        title: "Exponent γ of F = k·δₑ^γ against Hertz".into(),
        x_label: ALPHA_LABEL.into(),
        y_label: "γ [-]".into(),
        series: vec![
            Series::line("fit γ(α)", x.clone(), per_angle(table, |f| f.gamma)),
            Series::dashed("Hertz γ = 1.5", x, hertz).with_color(REFERENCE_COLOR),
        ],
        log_y: false,
    }
}

/// eta(alpha) from the fine curve, with the solve angles as points.
#[cfg(feature = "plots")]
fn rigid_drop_figure(table: &ContactTable) -> Figure {
    let fine = &table.rigid_drop;
    Figure {
        title: "Rigid drop η of the wheel centre".into(),
        x_label: ALPHA_LABEL.into(),
        y_label: "rigid drop η [mm]".into(),
        series: vec![
            Series::line(
                "η(α)",
                fine.angles_rad.iter().map(|a| a.to_degrees()).collect(),
                fine.rigid_drop_m.iter().map(|e| e * 1e3).collect(),
            ),
            Series::points(
                "solve angles",
                angles_deg(table),
                per_angle(table, |f| f.rigid_drop_m * 1e3),
            ),
        ],
        log_y: false,
    }
}

/// e(alpha, F) for a few loads, and the rigid offset.
#[cfg(feature = "plots")]
fn offset_figure(table: &ContactTable) -> Figure {
    let mut series = load_series(table, |c| c.pressure_centre_x_m * 1e3);
    series.push(
        Series::dashed(
            "rigid first touch",
            angles_deg(table),
            per_angle(table, |f| f.rigid_contact_x_m * 1e3),
        )
        .with_color(REFERENCE_COLOR),
    );
    Figure {
        title: "Pressure-centre offset e (+ in the direction of travel)".into(),
        x_label: ALPHA_LABEL.into(),
        y_label: "offset e [mm]".into(),
        series,
        log_y: false,
    }
}

/// Total approach eta + delta_e for a few loads, and eta.
#[cfg(feature = "plots")]
fn approach_figure(table: &ContactTable) -> Figure {
    let mut series = load_series(table, |c| c.total_approach_m * 1e3);
    let fine = &table.rigid_drop;
    series.push(
        Series::dashed(
            "rigid drop η (F → 0)",
            fine.angles_rad.iter().map(|a| a.to_degrees()).collect(),
            fine.rigid_drop_m.iter().map(|e| e * 1e3).collect(),
        )
        .with_color(REFERENCE_COLOR),
    );
    Figure {
        title: "Total approach η + δₑ of the wheel centre".into(),
        x_label: ALPHA_LABEL.into(),
        y_label: "total approach η + δₑ [mm]".into(),
        series,
        log_y: false,
    }
}

/// One line per representative load of `value(case)` against alpha (deg).
#[cfg(feature = "plots")]
fn load_series(table: &ContactTable, value: impl Fn(&tables::CaseResult) -> f64) -> Vec<Series> {
    let x = angles_deg(table);
    representative_loads(table.loads_n.len(), MAX_PLOTTED_LOADS)
        .into_iter()
        .map(|j| {
            let y = (0..x.len())
                .map(|i| angle_cases(table, i).get(j).map_or(f64::NAN, &value))
                .collect();
            Series::line(
                format!("F = {} kN", trim(table.loads_n[j] / 1e3, 2)),
                x.clone(),
                y,
            )
        })
        .collect()
}

/// Indices of at most `max` loads out of `n`, spread evenly and including both ends.
#[cfg(feature = "plots")]
fn representative_loads(n: usize, max: usize) -> Vec<usize> {
    if n <= max || max < 2 {
        return (0..n.min(max)).collect();
    }
    let mut picked: Vec<usize> = (0..max)
        .map(|m| ((m * (n - 1)) as f64 / (max - 1) as f64).round() as usize)
        .collect();
    picked.dedup();
    picked
}

#[cfg(test)]
mod tests {
    use super::*;
    #[cfg(feature = "plots")]
    use railmodal_plot::testing::assert_svg_and_png;
    use tables::test_support::{power_law_table, TempDir};
    use tables::CaseResult;

    /// Table angles (rad): far from the flat at both ends, the flat's centre in the middle.
    const ANGLES: [f64; 5] = [-0.1, -0.05, 0.0, 0.05, 0.1];
    /// Table loads (N).
    const LOADS: [f64; 3] = [10e3, 50e3, 250e3];
    /// gamma at each angle: Hertz far away, a line contact at alpha = 0.
    const GAMMAS: [f64; 5] = [1.5, 1.2, 1.0, 1.25, 1.5];
    /// k / k_H at each angle.
    const K_RATIOS: [f64; 5] = [1.0, 0.01, 2e-4, 0.02, 0.98];
    /// k_H at every angle (N/m^1.5).
    const K_HERTZ: f64 = 1.0e11;

    /// The rigid drop of the synthetic table (m): a bump over the flat.
    fn eta(alpha: f64) -> f64 {
        let u = alpha / 0.09;
        (2e-4 * (1.0 - u * u)).max(0.0)
    }

    /// A 5 angles x 3 loads table whose cases obey F = k delta^gamma exactly
    /// ([`tables::test_support::power_law_table`]), with a per-angle fit residual, per-case
    /// cell counts and one worst complementarity for the summary to find.
    fn synthetic_table() -> ContactTable {
        let fine: Vec<f64> = (0..=20).map(|n| -0.1 + 0.01 * f64::from(n)).collect();
        let law = |i: usize| (K_RATIOS[i] * K_HERTZ, GAMMAS[i]);
        let mut table = power_law_table(&ANGLES, &LOADS, law, K_HERTZ, eta, fine);
        table.header.software_version = "0.1.0-report-test".into();
        for (i, fit) in table.angle_fits.iter_mut().enumerate() {
            fit.rigid_contact_x_m = 0.04 * ANGLES[i].signum();
            fit.fit_residual = 1e-4 * (i + 1) as f64;
        }
        for (k, case) in table.cases.iter_mut().enumerate() {
            let (i, j) = (k / LOADS.len(), k % LOADS.len());
            *case = CaseResult {
                pressure_centre_x_m: 0.3 * ANGLES[i] + 1e-8 * LOADS[j],
                contact_area_m2: 1e-4,
                max_pressure_pa: 1e9,
                cells: 1000 + 100 * k as u32,
                iterations: 12,
                // The worst case is angle 3, load 1.
                complementarity_violation: if (i, j) == (3, 1) { 5e-7 } else { 1e-9 },
                ..*case
            };
        }
        table.validate().expect("the synthetic table is valid");
        table
    }

    #[test]
    fn summarize_recovers_the_fits() {
        let table = synthetic_table();
        let report = summarize(&table);
        assert_eq!(report.angles.len(), ANGLES.len());
        for (i, row) in report.angles.iter().enumerate() {
            assert_eq!(row.alpha_rad, ANGLES[i]);
            assert_eq!(row.gamma, GAMMAS[i]);
            assert!(
                (row.k_over_k_hertz / K_RATIOS[i] - 1.0).abs() < 1e-15,
                "{row:?}"
            );
            assert_eq!(row.k_hertz, K_HERTZ);
        }
        // At the Hertz angles the fitted approach is the Hertz approach scaled by the ratio.
        let far = report.angles[0];
        assert!((far.delta_over_delta_hertz - 1.0).abs() < 1e-12, "{far:?}");
        assert!((report.reference_load_n - 50e3).abs() < 1e-9);
    }

    #[test]
    fn summary_reports_the_checks() {
        let s = summarize(&synthetic_table()).summary;
        let (lo, hi) = (s.gamma_min.unwrap(), s.gamma_max.unwrap());
        assert_eq!((lo.value, lo.alpha_deg), (1.0, 0.0));
        assert_eq!((hi.value, hi.alpha_deg), (1.5, -0.1f64.to_degrees()));
        assert_eq!(s.far_from_flat.len(), 2);
        let (left, right) = (s.far_from_flat[0], s.far_from_flat[1]);
        assert_eq!(left.alpha_deg, -0.1f64.to_degrees());
        assert_eq!((left.gamma, left.k_over_k_hertz), (1.5, 1.0));
        assert_eq!(right.gamma, 1.5);
        assert!((right.k_over_k_hertz - 0.98).abs() < 1e-15);
        // The paper's fresh flat spans +-5.3 deg; 0.1 rad = 5.7 deg is beyond it.
        assert_eq!(left.beyond_defect, Some(true));
        let zero = s.at_zero.unwrap();
        assert_eq!((zero.alpha_deg, zero.gamma), (0.0, 1.0));
        let worst = s.worst_fit_residual.unwrap();
        assert_eq!((worst.value, worst.alpha_deg), (5e-4, 0.1f64.to_degrees()));
        let worst = s.worst_complementarity.unwrap();
        assert_eq!((worst.value, worst.load_n), (5e-7, 50e3));
        assert_eq!(worst.alpha_deg, 0.05f64.to_degrees());
        assert_eq!(s.cells, Some([1000, 2400]));
        assert!(s.solver.starts_with("qp"), "{}", s.solver);
        assert!(s.mesh.contains("32 cells across"), "{}", s.mesh);
    }

    #[test]
    fn one_sided_and_empty_tables_do_not_panic() {
        let mut table = synthetic_table();
        table.angles_rad = vec![0.01, 0.02];
        table.angle_fits.truncate(2);
        let s = summarize(&table).summary;
        assert!(s.at_zero.is_none());
        assert_eq!(s.far_from_flat.len(), 1);
        table.angles_rad.clear();
        table.angle_fits.clear();
        table.cases.clear();
        let report = summarize(&table);
        assert!(report.summary.gamma_min.is_none() && report.summary.cells.is_none());
        let _ = render_text(&report, &table);
    }

    #[test]
    fn report_serialises_to_json() {
        let json = serde_json::to_value(summarize(&synthetic_table())).unwrap();
        assert_eq!(json["angles"].as_array().unwrap().len(), ANGLES.len());
        assert_eq!(json["summary"]["at_zero"]["gamma"], 1.0);
        assert_eq!(json["surface_kind"], "fresh");
        // The cylindrical tread's infinite transverse radius becomes null.
        assert!(json["header"]["geometry"]["wheel_transverse_radius_m"].is_null());
    }

    #[test]
    fn text_has_every_row_and_the_header() {
        let table = synthetic_table();
        let text = render_text(&summarize(&table), &table);
        for alpha in ANGLES {
            let cell = format!("{:>11.3} ", alpha.to_degrees());
            assert!(
                text.lines().any(|l| l.starts_with(&cell)),
                "no row for {alpha}:\n{text}"
            );
        }
        for fact in [
            "0.1.0-report-test",
            "wheel radius             500 mm",
            "fresh flat: length 92.7 mm, depth 2.153 mm, spans alpha in +-5.319 deg",
            "rail crown radius        300 mm",
            "E = 210 GPa, nu = 0.3",
            "qp (interior-point QP, clarabel)",
            "32 cells across",
            "k [N/m^gamma]",
            "k_H [N/m^1.5]",
            "gamma range",
            "far from the flat",
            "at alpha = 0",
            "largest fit residual",
            "largest complementarity  5.000e-7 at 2.865 deg, 50 kN",
        ] {
            assert!(text.contains(fact), "missing {fact:?} in:\n{text}");
        }
    }

    #[cfg(feature = "plots")]
    #[test]
    fn write_plots_writes_seven_svg_png_pairs() {
        let dir = TempDir::new("report-plots");
        let out = dir.path().join("plots");
        let files = write_plots(&synthetic_table(), &out).unwrap();
        assert_eq!(files.len(), 14);
        for pair in files.chunks(2) {
            assert_svg_and_png(pair);
        }
        for stem in [
            "force_vs_approach",
            "k_vs_angle",
            "gamma_vs_angle",
            "approach_ratio_vs_angle",
            "rigid_drop_vs_angle",
            "offset_vs_angle",
            "approach_vs_angle",
        ] {
            for ext in ["svg", "png"] {
                let path = out.join(format!("{stem}.{ext}"));
                assert!(
                    std::fs::metadata(&path).unwrap().len() > 0,
                    "{}",
                    path.display()
                );
            }
        }
        // Every title names the geometry and materials.
        let svg = std::fs::read_to_string(out.join("k_vs_angle.svg")).unwrap();
        assert!(svg.contains("fresh flat 92.7 mm") && svg.contains("E 210 GPa"));
    }

    /// The fitted line of each angle passes through that angle's cases (the synthetic cases
    /// obey their power law exactly): log-interpolated at a case's delta, the line gives its
    /// load within 1e-9.
    #[cfg(feature = "plots")]
    #[test]
    fn force_approach_fits_pass_through_their_cases() {
        let table = synthetic_table();
        let fig = force_approach_figure(&table);
        let chosen = chosen_angles(&table);
        assert_eq!(chosen, vec![2, 3, 4], "alpha >= 0 from the angle nearest 0");
        assert_eq!(
            fig.series.len(),
            2 * chosen.len() + 1,
            "points, fit, ..., Hertz"
        );
        for pair in fig.series[..2 * chosen.len()].chunks(2) {
            let (points, line) = (&pair[0], &pair[1]);
            for (&d, &f) in points.x.iter().zip(&points.y) {
                let at = line_at(&line.x, &line.y, d);
                assert!(
                    (at / f - 1.0).abs() < 1e-9,
                    "{}: {at} against {f}",
                    line.label
                );
            }
        }
        // The round wheel's line is k_H delta^1.5.
        let hertz = fig.series.last().unwrap();
        let (d, f) = (hertz.x[3] * 1e-3, hertz.y[3] * 1e3);
        assert!((f / (K_HERTZ * d.powf(1.5)) - 1.0).abs() < 1e-12);
    }

    /// `ys` at `x`, interpolated linearly in log-log between the neighbouring points.
    #[cfg(feature = "plots")]
    fn line_at(xs: &[f64], ys: &[f64], x: f64) -> f64 {
        let j = xs
            .windows(2)
            .position(|w| w[0] <= x * (1.0 + 1e-12) && x <= w[1] * (1.0 + 1e-12))
            .expect("x within the line");
        let t = (x.ln() - xs[j].ln()) / (xs[j + 1].ln() - xs[j].ln());
        (ys[j].ln() + t * (ys[j + 1].ln() - ys[j].ln())).exp()
    }

    #[cfg(feature = "plots")]
    #[test]
    fn stiffness_at_the_reference_load_is_one_where_the_law_is_hertz() {
        let report = summarize(&synthetic_table());
        let fig = k_figure(&report);
        // Angle 0 is Hertz (gamma 1.5, k = k_H): secant and tangent ratios are 1.
        for s in &fig.series[..2] {
            assert!((s.y[0] - 1.0).abs() < 1e-12, "{}: {}", s.label, s.y[0]);
        }
        // Elsewhere, tangent / secant = (gamma / 1.5) (delta/delta_H)^0.5.
        let r = report.angles[2];
        let expected = r.gamma / 1.5 * r.delta_over_delta_hertz.sqrt();
        assert!((fig.series[1].y[2] / fig.series[0].y[2] / expected - 1.0).abs() < 1e-12);
    }

    #[cfg(feature = "plots")]
    #[test]
    fn representative_loads_span_the_range() {
        assert_eq!(representative_loads(3, 6), vec![0, 1, 2]);
        assert_eq!(representative_loads(25, 6), vec![0, 5, 10, 14, 19, 24]);
        assert_eq!(representative_loads(7, 6), vec![0, 1, 2, 4, 5, 6]);
        assert!(representative_loads(0, 6).is_empty());
    }
}
