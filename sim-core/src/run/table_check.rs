//! A contact table checked against the scenario that uses it ([`check_table_against_scenario`]):
//! the wheel, rail and materials a table was computed for, its tread and its coverage must be
//! those of the scenario, so that no part of either is silently ignored.

use std::path::Path;

use tables::{ContactTable, WheelSurface};

use crate::contact::HertzClosedForm;
use crate::run::scenario::Scenario;
use crate::SimError;
use tables::FlatKind;

/// What [`check_table_against_scenario`] found.
#[derive(Clone, Debug, Default)]
pub struct TableCheck {
    /// Warnings for the console and `summary.json`: agreements that are close but not exact,
    /// and a scenario Hertz constant that differs from the table's round-wheel constant.
    pub warnings: Vec<String>,
}

/// Relative difference above which a flat dimension stated by the scenario is refused
/// against the table's (below it, but above 1e-9, a warning says the table's is used).
pub const FLAT_MISMATCH_TOLERANCE: f64 = 0.01;

/// Relative difference of the scenario's Hertz constant from the table's round-wheel constant
/// above which a warning is given.
pub const HERTZ_MISMATCH_WARNING: f64 = 0.01;

/// Check that the contact table `table` (read from `path`) describes the wheel and rail of
/// `scenario`, so that no part of either is silently ignored:
///
/// * the wheel radius (always), and the rail crown radius, the wheel's transverse radius and
///   the materials where the scenario's `[contact]` states them, agree with the table's;
/// * the tread: a table describes one tread, flat included. The scenario's flat kind must be
///   the table's (`none` for a round-wheel table; any flat for a profile table, whose shape
///   then comes from the table), and a length or depth the scenario states must agree with the
///   table's to [`FLAT_MISMATCH_TOLERANCE`] (the table's is used; a difference below it gives
///   a warning). Unstated dimensions are the table's;
/// * the table's angles cover the flat and the contact patch beyond it: ±(the flat's
///   half-angle + the Hertz semi-axis along x at the table's largest load / R). Past its
///   range the table falls back to the round wheel, with η = 0, which on a flat is nonsense.
///
/// A scenario Hertz constant that differs from the table's round-wheel constant by more than
/// [`HERTZ_MISMATCH_WARNING`] gives a warning: a Hertz run of the same scenario would then use
/// another stiffness than this table's round wheel.
pub fn check_table_against_scenario(
    table: &ContactTable,
    path: &Path,
    scenario: &Scenario,
) -> Result<TableCheck, SimError> {
    let key = "contact.model (--contact)";
    let name = path.display();
    let g = &table.header.geometry;
    let c = &scenario.contact;
    let mut check = TableCheck::default();
    let differs = |a: f64, b: f64| {
        if a == b {
            false
        } else {
            (a - b).abs() > 1e-9 * a.abs().max(b.abs())
        }
    };
    let r = scenario.irregularity.wheel_radius_m;
    let stated: [(&str, Option<f64>, f64); 7] = [
        ("irregularity.wheel_radius_m", Some(r), g.wheel_radius_m),
        (
            "contact.rail_crown_radius_m",
            c.rail_crown_radius_m,
            g.rail_crown_radius_m,
        ),
        (
            "contact.wheel_transverse_radius_m",
            c.wheel_transverse_radius_m,
            g.wheel_transverse_radius_m,
        ),
        ("contact.young_pa", c.young_pa, g.wheel_material.young_pa),
        ("contact.poisson", c.poisson, g.wheel_material.poisson),
        (
            "contact.rail_young_pa",
            c.rail_young_pa.or(c.young_pa),
            g.rail_material.young_pa,
        ),
        (
            "contact.rail_poisson",
            c.rail_poisson.or(c.poisson),
            g.rail_material.poisson,
        ),
    ];
    for (what, mine, theirs) in stated {
        if let Some(mine) = mine.filter(|&m| differs(m, theirs)) {
            if what == "irregularity.wheel_radius_m" {
                return Err(SimError::invalid(
                    key,
                    format!(
                        "{name} is for a wheel of radius {theirs} m but the scenario has {mine} \
                         m (irregularity.wheel_radius_m); run this wheel with --wheel-radius-m \
                         {theirs} (or wheel_radius_m = {theirs} under [irregularity]), or make \
                         a table for R = {mine} m (contact-precompute sweep --wheel-radius-m \
                         {mine})"
                    ),
                ));
            }
            return Err(SimError::invalid(
                key,
                format!(
                    "{name} is for {what} = {theirs} but the scenario has {mine} ([contact]); use \
                     a table of this wheel and rail, or change the scenario"
                ),
            ));
        }
    }
    check_flat(table, path, scenario, &mut check)?;
    check_coverage(table, path, scenario)?;
    if let Some(k) = c.hertz_constant {
        let kt = table.round_wheel_hertz_constant;
        if (k / kt - 1.0).abs() > HERTZ_MISMATCH_WARNING {
            check.warnings.push(format!(
                "the scenario's Hertz constant {k:.4e} N/m^1.5 differs from the table's \
                 round-wheel constant {kt:.4e} by {:+.1} %: this run uses the table's; a Hertz \
                 run of this scenario would use another stiffness (leave contact.hertz_constant \
                 out to get the closed form of the geometry, {:.4e})",
                100.0 * (k / kt - 1.0),
                c.resolved_hertz_constant_unstated(r)
            ));
        }
    }
    Ok(check)
}

fn check_flat(
    table: &ContactTable,
    path: &Path,
    scenario: &Scenario,
    check: &mut TableCheck,
) -> Result<(), SimError> {
    let key = "irregularity.flat (--flat, --flat-length-m, --flat-depth-m)";
    let name = path.display();
    let flat = &scenario.irregularity.flat;
    let surface = &table.header.geometry.surface;
    let theirs = describe_surface(surface);
    let mine = match flat.kind {
        FlatKind::None => "no flat".to_string(),
        FlatKind::Fresh => "a fresh flat".to_string(),
        FlatKind::Rounded => "a rounded flat".to_string(),
    };
    let kind_ok = matches!(
        (surface, flat.kind),
        (WheelSurface::Round, FlatKind::None)
            | (WheelSurface::FreshFlat { .. }, FlatKind::Fresh)
            | (WheelSurface::RoundedFlat { .. }, FlatKind::Rounded)
            | (
                WheelSurface::Profile { .. },
                FlatKind::Fresh | FlatKind::Rounded
            )
    );
    if !kind_ok {
        let fix = match surface {
            WheelSurface::Round => "--flat none".to_string(),
            WheelSurface::FreshFlat { .. } => "--flat fresh".to_string(),
            WheelSurface::RoundedFlat { .. } => "--flat rounded".to_string(),
            WheelSurface::Profile { .. } => {
                "--flat fresh or rounded (the shape comes from the table)".to_string()
            }
        };
        return Err(SimError::invalid(
            key,
            format!(
                "{name} describes {theirs}, but the scenario has {mine}; a table describes one \
                 tread, flat included: use {fix}, or a table of this tread"
            ),
        ));
    }
    let dims: Vec<(&str, Option<f64>, f64)> = match surface {
        WheelSurface::FreshFlat { length_m } => vec![("length_m", flat.length_m, *length_m)],
        WheelSurface::RoundedFlat { length_m, depth_m } => vec![
            ("length_m", flat.length_m, *length_m),
            ("depth_m", flat.depth_m, *depth_m),
        ],
        _ => Vec::new(),
    };
    for (what, mine, theirs) in dims {
        let Some(mine) = mine else { continue };
        let rel = (mine - theirs).abs() / theirs.abs();
        if rel > FLAT_MISMATCH_TOLERANCE {
            return Err(SimError::invalid(
                key,
                format!(
                    "{name} describes {}, but the scenario has irregularity.flat.{what} = {mine} \
                     m; a table describes one tread: leave {what} out (the table's is used) or \
                     use a table of this flat",
                    describe_surface(surface)
                ),
            ));
        }
        if rel > 1e-9 {
            check.warnings.push(format!(
                "irregularity.flat.{what} = {mine} m differs from the table's {theirs} m by \
                 {:.2} %: the table's flat is used",
                100.0 * rel
            ));
        }
    }
    Ok(())
}

/// "a fresh flat of length 92.7 mm" and the like.
fn describe_surface(surface: &WheelSurface) -> String {
    match surface {
        WheelSurface::Round => "a round wheel (no flat)".to_string(),
        WheelSurface::FreshFlat { length_m } => {
            format!("a fresh flat of length {:.1} mm", length_m * 1e3)
        }
        WheelSurface::RoundedFlat { length_m, depth_m } => format!(
            "a rounded flat of length {:.1} mm and depth {:.3} mm",
            length_m * 1e3,
            depth_m * 1e3
        ),
        WheelSurface::Profile { source, .. } => format!("the measured profile {source}"),
    }
}

/// The table's angles must cover the flat and the patch beyond it (see
/// [`check_table_against_scenario`]).
fn check_coverage(table: &ContactTable, path: &Path, scenario: &Scenario) -> Result<(), SimError> {
    let g = &table.header.geometry;
    let r = g.wheel_radius_m;
    let half_angle = match &g.surface {
        WheelSurface::FreshFlat { length_m } => (0.5 * length_m / r).clamp(-1.0, 1.0).asin(),
        WheelSurface::RoundedFlat { length_m, .. } => 0.5 * length_m / r,
        // A round wheel has no flat; a profile may be out of round everywhere.
        WheelSurface::Round | WheelSurface::Profile { .. } => return Ok(()),
    };
    if scenario.irregularity.flat.kind == FlatKind::None {
        return Ok(());
    }
    let top = table.loads_n[table.loads_n.len() - 1];
    let hertz = HertzClosedForm::of_geometry(g);
    let patch = hertz.semi_axes(top).0 / r;
    let need = half_angle + patch;
    let (lo, hi) = (
        table.angles_rad[0],
        table.angles_rad[table.angles_rad.len() - 1],
    );
    let tol = 1e-9;
    if lo > -need + tol || hi < need - tol {
        return Err(SimError::invalid(
            "contact.model (--contact)",
            format!(
                "{} covers the wheel angles [{:.2}, {:.2}] deg, but the flat spans ±{:.2} deg and \
                 the contact patch reaches {:.2} deg beyond it (Hertz semi-axis {:.1} mm at the \
                 table's top load {:.0} kN): the table must cover at least [{:.2}, {:.2}] deg, or \
                 past its range the force falls back to the round wheel's with eta = 0; sweep \
                 --angles-deg wider",
                path.display(),
                lo.to_degrees(),
                hi.to_degrees(),
                half_angle.to_degrees(),
                patch.to_degrees(),
                patch * r * 1e3,
                top / 1e3,
                -need.to_degrees(),
                need.to_degrees()
            ),
        ));
    }
    Ok(())
}
