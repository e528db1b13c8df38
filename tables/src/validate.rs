//! The invariants of a contact table, checked on every decode and before every write.
//!
//! Each failure is a [`TableError::Invalid`] whose message names the field (with its index)
//! and the allowed range, e.g. `loads_n[3] = 0 must be > 0 (N)`.

use std::f64::consts::PI;

use crate::model::{
    AngleFit, CaseResult, ContactTable, Geometry, Material, RigidDropCurve, SolverRecord,
    WheelSurface,
};
use crate::TableError;

/// Relative tolerance with which the fine rigid-drop curve must cover the solve angles.
const COVER_TOL: f64 = 1e-9;

/// The physical ranges every field is checked against. They are generous: they refuse
/// damaged or hostile files (a radius of 1e274 m, a rigid drop of -4e274 m), not unusual
/// designs. contact-precompute checks its inputs against the same ranges before a sweep
/// starts, so that a sweep never computes a table this crate would refuse.
pub mod limits {
    /// Wheel radius, rail crown radius and a finite wheel transverse radius (m).
    pub const RADIUS_M: (f64, f64) = (1e-3, 1e3);
    /// Young's modulus (Pa).
    pub const YOUNG_PA: (f64, f64) = (1e6, 1e13);
    /// Largest load of a table (N).
    pub const MAX_LOAD_N: f64 = 1e10;
    /// Fitted exponent gamma of F = k delta^gamma.
    pub const GAMMA: (f64, f64) = (0.2, 5.0);
    /// Hertz constants k_H (N/m^1.5): E* sqrt(R) over the radius and modulus ranges.
    pub const HERTZ_CONSTANT: (f64, f64) = (1e2, 1e17);
    /// Largest peak pressure (Pa).
    pub const MAX_PRESSURE_PA: f64 = 1e14;
    /// Most angles and most loads of a table.
    pub const MAX_AXIS_LEN: usize = 10_000_000;
}

type Check = Result<(), TableError>;

fn invalid(message: String) -> TableError {
    TableError::Invalid(message)
}

/// `value` must be finite and > 0.
fn positive(name: &str, value: f64, unit: &str) -> Check {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(format!(
            "{name} = {value} must be finite and > 0 ({unit})"
        )))
    }
}

/// `value` must be finite and >= 0.
fn non_negative(name: &str, value: f64, unit: &str) -> Check {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(invalid(format!(
            "{name} = {value} must be finite and >= 0 ({unit})"
        )))
    }
}

/// `value` must lie in [lo, hi].
fn within(name: &str, value: f64, (lo, hi): (f64, f64), unit: &str) -> Check {
    if value >= lo && value <= hi {
        Ok(())
    } else {
        Err(invalid(format!(
            "{name} = {value} must lie in [{lo}, {hi}] ({unit})"
        )))
    }
}

/// `value` must be finite.
fn finite(name: &str, value: f64, unit: &str) -> Check {
    if value.is_finite() {
        Ok(())
    } else {
        Err(invalid(format!("{name} = {value} must be finite ({unit})")))
    }
}

/// `values` must be finite and strictly increasing.
fn strictly_increasing(name: &str, values: &[f64], unit: &str) -> Check {
    for (i, &v) in values.iter().enumerate() {
        finite(&format!("{name}[{i}]"), v, unit)?;
    }
    for (i, w) in values.windows(2).enumerate() {
        if w[1] <= w[0] {
            return Err(invalid(format!(
                "{name}[{}] = {} is not greater than {name}[{i}] = {}: {name} must be strictly \
                 increasing",
                i + 1,
                w[1],
                w[0]
            )));
        }
    }
    Ok(())
}

/// `a` and `b` must have the same length.
fn same_length(a: &str, a_len: usize, b: &str, b_len: usize) -> Check {
    if a_len == b_len {
        Ok(())
    } else {
        Err(invalid(format!(
            "{a} has {a_len} values but {b} has {b_len}: they must have the same length"
        )))
    }
}

impl ContactTable {
    /// Check every invariant of the table: axes, array lengths, physical geometry and
    /// materials, finite results. [`crate::decode`] calls this, so a decoded table is valid.
    pub fn validate(&self) -> Result<(), TableError> {
        validate_geometry(&self.header.geometry)?;
        validate_solver(&self.header.solver)?;
        self.validate_axes()?;
        self.validate_fits()?;
        self.validate_cases()?;
        validate_rigid_drop(&self.rigid_drop, &self.angles_rad, &self.header.geometry)?;
        positive(
            "round_wheel_hertz_constant",
            self.round_wheel_hertz_constant,
            "N/m^1.5",
        )?;
        within(
            "round_wheel_hertz_constant",
            self.round_wheel_hertz_constant,
            limits::HERTZ_CONSTANT,
            "N/m^1.5",
        )
    }

    fn validate_axes(&self) -> Check {
        if self.angles_rad.is_empty() {
            return Err(invalid(
                "angles_rad is empty: a table needs at least one angle".into(),
            ));
        }
        strictly_increasing("angles_rad", &self.angles_rad, "rad")?;
        let (first, last) = (
            self.angles_rad[0],
            self.angles_rad[self.angles_rad.len() - 1],
        );
        if first <= -PI || last > PI {
            return Err(invalid(format!(
                "angles_rad spans [{first}, {last}], which must lie within (-pi, pi] (rad)"
            )));
        }
        if self.loads_n.len() < 2 {
            return Err(invalid(format!(
                "loads_n has {} value(s): the fit F = k delta^gamma needs at least 2 loads",
                self.loads_n.len()
            )));
        }
        for (name, len) in [
            ("angles_rad", self.angles_rad.len()),
            ("loads_n", self.loads_n.len()),
        ] {
            if len > limits::MAX_AXIS_LEN {
                return Err(invalid(format!(
                    "{name} has {len} values, more than the {} a table may hold",
                    limits::MAX_AXIS_LEN
                )));
            }
        }
        strictly_increasing("loads_n", &self.loads_n, "N")?;
        positive("loads_n[0]", self.loads_n[0], "N")?;
        let last = self.loads_n[self.loads_n.len() - 1];
        within(
            &format!("loads_n[{}]", self.loads_n.len() - 1),
            last,
            (0.0, limits::MAX_LOAD_N),
            "N",
        )
    }

    fn validate_fits(&self) -> Check {
        same_length(
            "angle_fits",
            self.angle_fits.len(),
            "angles_rad",
            self.angles_rad.len(),
        )?;
        let g = &self.header.geometry;
        for (i, fit) in self.angle_fits.iter().enumerate() {
            validate_fit(&format!("angle_fits[{i}]"), fit, g)?;
        }
        Ok(())
    }

    fn validate_cases(&self) -> Check {
        let (n_angles, n_loads) = (self.angles_rad.len(), self.loads_n.len());
        let expected = n_angles.checked_mul(n_loads).ok_or_else(|| {
            invalid(format!(
                "{n_angles} angles x {n_loads} loads is more cases than memory can hold"
            ))
        })?;
        if self.cases.len() != expected {
            return Err(invalid(format!(
                "cases has {} entries but {n_angles} angles x {n_loads} loads need {expected} \
                 (one per case, angle-major)",
                self.cases.len()
            )));
        }
        let g = &self.header.geometry;
        for (n, case) in self.cases.iter().enumerate() {
            let name = format!("cases[{n}] (angle {}, load {})", n / n_loads, n % n_loads);
            validate_case(&name, case, g)?;
        }
        Ok(())
    }
}

/// Check a geometry: radii and moduli within [`limits`], Poisson's ratios in (-1, 0.5), the
/// tread's dimensions against the wheel radius. [`ContactTable::validate`] calls it, and
/// contact-precompute before any work.
pub fn validate_geometry(g: &Geometry) -> Result<(), TableError> {
    positive("geometry.wheel_radius_m", g.wheel_radius_m, "m")?;
    within(
        "geometry.wheel_radius_m",
        g.wheel_radius_m,
        limits::RADIUS_M,
        "m",
    )?;
    let rt = g.wheel_transverse_radius_m;
    if rt.is_nan()
        || rt <= 0.0
        || (rt.is_finite() && !(rt >= limits::RADIUS_M.0 && rt <= limits::RADIUS_M.1))
    {
        return Err(invalid(format!(
            "geometry.wheel_transverse_radius_m = {rt} must lie in [{}, {}], or be +inf for a \
             cylindrical tread (m)",
            limits::RADIUS_M.0,
            limits::RADIUS_M.1
        )));
    }
    positive("geometry.rail_crown_radius_m", g.rail_crown_radius_m, "m")?;
    within(
        "geometry.rail_crown_radius_m",
        g.rail_crown_radius_m,
        limits::RADIUS_M,
        "m",
    )?;
    validate_material("geometry.wheel_material", &g.wheel_material)?;
    validate_material("geometry.rail_material", &g.rail_material)?;
    validate_surface(&g.surface, g.wheel_radius_m)
}

fn validate_material(name: &str, m: &Material) -> Check {
    positive(&format!("{name}.young_pa"), m.young_pa, "Pa")?;
    within(
        &format!("{name}.young_pa"),
        m.young_pa,
        limits::YOUNG_PA,
        "Pa",
    )?;
    let nu = m.poisson;
    if nu > -1.0 && nu < 0.5 {
        Ok(())
    } else {
        Err(invalid(format!(
            "{name}.poisson = {nu} must lie in (-1, 0.5)"
        )))
    }
}

/// A flat length must be in (0, 2R): a chord cannot be longer than the wheel's diameter.
fn flat_length(name: &str, length: f64, radius: f64) -> Check {
    if length > 0.0 && length < 2.0 * radius {
        Ok(())
    } else {
        Err(invalid(format!(
            "{name} = {length} must lie in (0, 2 x wheel radius) = (0, {}) (m)",
            2.0 * radius
        )))
    }
}

fn validate_surface(surface: &WheelSurface, radius: f64) -> Check {
    match surface {
        WheelSurface::Round => Ok(()),
        WheelSurface::FreshFlat { length_m } => {
            flat_length("geometry.surface.FreshFlat.length_m", *length_m, radius)
        }
        WheelSurface::RoundedFlat { length_m, depth_m } => {
            flat_length("geometry.surface.RoundedFlat.length_m", *length_m, radius)?;
            let d = *depth_m;
            if d > 0.0 && d < radius {
                Ok(())
            } else {
                Err(invalid(format!(
                    "geometry.surface.RoundedFlat.depth_m = {d} must lie in (0, wheel radius) \
                     = (0, {radius}) (m)"
                )))
            }
        }
        WheelSurface::Profile {
            angles_rad,
            deviation_m,
            ..
        } => validate_profile(angles_rad, deviation_m, radius),
    }
}

fn validate_profile(angles: &[f64], deviation: &[f64], radius: f64) -> Check {
    let name = "geometry.surface.Profile";
    same_length(
        &format!("{name}.angles_rad"),
        angles.len(),
        &format!("{name}.deviation_m"),
        deviation.len(),
    )?;
    if angles.len() < 2 {
        return Err(invalid(format!(
            "{name} has {} point(s): a profile needs at least 2",
            angles.len()
        )));
    }
    strictly_increasing(&format!("{name}.angles_rad"), angles, "rad")?;
    let span = angles[angles.len() - 1] - angles[0];
    if span >= 2.0 * PI {
        return Err(invalid(format!(
            "{name}.angles_rad spans {span} rad: it must span less than 2 pi (the profile is \
             periodic)"
        )));
    }
    for (i, &d) in deviation.iter().enumerate() {
        if !(d.is_finite() && d.abs() < radius) {
            return Err(invalid(format!(
                "{name}.deviation_m[{i}] = {d} must be finite and smaller in size than the wheel \
                 radius {radius} (m)"
            )));
        }
    }
    Ok(())
}

fn validate_solver(s: &SolverRecord) -> Check {
    positive("solver.tolerance", s.tolerance, "-")?;
    if s.cells_across == 0 {
        return Err(invalid("solver.cells_across = 0 must be >= 1".into()));
    }
    if !(s.max_aspect.is_finite() && s.max_aspect >= 1.0) {
        return Err(invalid(format!(
            "solver.max_aspect = {} must be finite and >= 1",
            s.max_aspect
        )));
    }
    if let Some([dx, dy]) = s.cell_size_override_m {
        positive("solver.cell_size_override_m[0]", dx, "m")?;
        positive("solver.cell_size_override_m[1]", dy, "m")?;
    }
    Ok(())
}

/// The range of the rigid drop eta (m) for a tread: 0 <= eta < R for a round wheel or a flat
/// (allowing round-off); for a profile also the lift of its largest radius excess.
fn rigid_drop_range(g: &Geometry) -> (f64, f64) {
    let r = g.wheel_radius_m;
    let (lift, sink) = match &g.surface {
        WheelSurface::Profile { deviation_m, .. } => deviation_m
            .iter()
            .fold((0.0f64, 0.0f64), |(l, s), &d| (l.max(d), s.max(-d))),
        _ => (0.0, 0.0),
    };
    (-lift - 1e-9 * r, r + sink)
}

fn validate_fit(name: &str, f: &AngleFit, g: &Geometry) -> Check {
    let r = g.wheel_radius_m;
    finite(&format!("{name}.rigid_drop_m"), f.rigid_drop_m, "m")?;
    within(
        &format!("{name}.rigid_drop_m"),
        f.rigid_drop_m,
        rigid_drop_range(g),
        "m: >= 0 and below the wheel radius",
    )?;
    within(
        &format!("{name}.rigid_contact_x_m"),
        f.rigid_contact_x_m,
        (-r, r),
        "m: within the wheel radius",
    )?;
    positive(&format!("{name}.k"), f.k, "N/m^gamma")?;
    within(&format!("{name}.gamma"), f.gamma, limits::GAMMA, "-")?;
    positive(&format!("{name}.k_hertz"), f.k_hertz, "N/m^1.5")?;
    within(
        &format!("{name}.k_hertz"),
        f.k_hertz,
        limits::HERTZ_CONSTANT,
        "N/m^1.5",
    )?;
    non_negative(&format!("{name}.fit_residual"), f.fit_residual, "-")
}

/// Check one case's results against their physical ranges for the wheel of `g`: a positive
/// elastic approach below a tenth of the radius, the pressure centre and the patch within
/// the wheel's radius (the rail crown's across), a positive cell size below the radius, a
/// finite peak pressure. [`ContactTable::validate`] calls it for every case; contact-precompute
/// for every record of a checkpoint or part file before it uses one (a record's patch sizes
/// the next case's mesh).
pub fn validate_case(name: &str, c: &CaseResult, g: &Geometry) -> Result<(), TableError> {
    let r = g.wheel_radius_m;
    let ry = r.max(g.rail_crown_radius_m);
    let d = c.elastic_approach_m;
    if !(d > 0.0 && d <= 0.1 * r) {
        return Err(invalid(format!(
            "{name}.elastic_approach_m = {d} must lie in (0, {}] (m: positive, at most a tenth \
             of the wheel radius)",
            0.1 * r
        )));
    }
    within(
        &format!("{name}.total_approach_m"),
        c.total_approach_m,
        (-2.0 * r, 2.0 * r),
        "m",
    )?;
    within(
        &format!("{name}.pressure_centre_x_m"),
        c.pressure_centre_x_m,
        (-r, r),
        "m: within the wheel radius",
    )?;
    within(
        &format!("{name}.pressure_centre_y_m"),
        c.pressure_centre_y_m,
        (-ry, ry),
        "m",
    )?;
    within(
        &format!("{name}.contact_area_m2"),
        c.contact_area_m2,
        (0.0, 4.0 * r * ry),
        "m^2",
    )?;
    within(
        &format!("{name}.max_pressure_pa"),
        c.max_pressure_pa,
        (0.0, limits::MAX_PRESSURE_PA),
        "Pa",
    )?;
    extent(&format!("{name}.patch_x_m"), c.patch_x_m, r)?;
    extent(&format!("{name}.patch_y_m"), c.patch_y_m, ry)?;
    for k in 0..2 {
        let dx = c.cell_size_m[k];
        if !(dx > 0.0 && dx <= r) {
            return Err(invalid(format!(
                "{name}.cell_size_m[{k}] = {dx} must lie in (0, {r}] (m)"
            )));
        }
    }
    non_negative(
        &format!("{name}.complementarity_violation"),
        c.complementarity_violation,
        "-",
    )
}

/// A [min, max] extent: both within [-bound, bound], min <= max.
fn extent(name: &str, [lo, hi]: [f64; 2], bound: f64) -> Check {
    within(&format!("{name}[0]"), lo, (-bound, bound), "m")?;
    within(&format!("{name}[1]"), hi, (-bound, bound), "m")?;
    if lo <= hi {
        Ok(())
    } else {
        Err(invalid(format!(
            "{name} = [{lo}, {hi}] must be [min, max] with min <= max (m)"
        )))
    }
}

fn validate_rigid_drop(curve: &RigidDropCurve, angles: &[f64], g: &Geometry) -> Check {
    same_length(
        "rigid_drop.angles_rad",
        curve.angles_rad.len(),
        "rigid_drop.rigid_drop_m",
        curve.rigid_drop_m.len(),
    )?;
    if curve.angles_rad.is_empty() {
        return Err(invalid(
            "rigid_drop.angles_rad is empty: the curve needs at least one point".into(),
        ));
    }
    strictly_increasing("rigid_drop.angles_rad", &curve.angles_rad, "rad")?;
    let range = rigid_drop_range(g);
    for (i, &eta) in curve.rigid_drop_m.iter().enumerate() {
        finite(&format!("rigid_drop.rigid_drop_m[{i}]"), eta, "m")?;
        within(
            &format!("rigid_drop.rigid_drop_m[{i}]"),
            eta,
            range,
            "m: >= 0 and below the wheel radius",
        )?;
    }
    let (lo, hi) = (angles[0], angles[angles.len() - 1]);
    let tol = COVER_TOL * (1.0 + lo.abs().max(hi.abs()));
    let (c_lo, c_hi) = (
        curve.angles_rad[0],
        curve.angles_rad[curve.angles_rad.len() - 1],
    );
    if c_lo > lo + tol || c_hi < hi - tol {
        return Err(invalid(format!(
            "rigid_drop.angles_rad spans [{c_lo}, {c_hi}] but must cover the solve angles \
             [{lo}, {hi}] (rad)"
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{paper_like_table, profile_table};

    /// The message of the validation error of `table`, which must be invalid.
    fn error_of(table: &ContactTable) -> String {
        match table.validate() {
            Err(TableError::Invalid(message)) => message,
            other => panic!("expected an Invalid error, got {other:?}"),
        }
    }

    /// Apply `edit` to a valid table and return the validation message.
    fn broken(edit: impl FnOnce(&mut ContactTable)) -> String {
        let mut t = paper_like_table();
        edit(&mut t);
        error_of(&t)
    }

    #[test]
    fn the_test_tables_are_valid() {
        paper_like_table().validate().unwrap();
        profile_table().validate().unwrap();
        let mut t = paper_like_table();
        t.header.geometry.wheel_transverse_radius_m = f64::INFINITY;
        t.validate().unwrap();
    }

    #[test]
    fn axes_must_be_strictly_increasing_and_finite() {
        let m = broken(|t| t.angles_rad[2] = t.angles_rad[1]);
        assert!(
            m.contains("angles_rad[2]") && m.contains("strictly increasing"),
            "{m}"
        );
        let m = broken(|t| t.angles_rad[0] = f64::NAN);
        assert!(m.contains("angles_rad[0] = NaN must be finite"), "{m}");
        let m = broken(|t| t.loads_n.swap(0, 1));
        assert!(m.contains("loads_n[1]"), "{m}");
        let m = broken(|t| t.loads_n[0] = 0.0);
        assert!(m.contains("loads_n[0] = 0 must be finite and > 0"), "{m}");
        let m = broken(|t| t.loads_n.truncate(1));
        assert!(m.contains("at least 2 loads"), "{m}");
        let m = broken(|t| {
            t.angles_rad = vec![3.0, 3.2];
            t.angle_fits.truncate(2);
        });
        assert!(m.contains("(-pi, pi]"), "{m}");
    }

    #[test]
    fn lengths_must_agree() {
        let m = broken(|t| {
            t.angle_fits.pop();
        });
        assert!(
            m.contains("angle_fits has 4 values but angles_rad has 5"),
            "{m}"
        );
        let m = broken(|t| {
            t.cases.pop();
        });
        assert!(
            m.contains("cases has 24 entries but 5 angles x 5 loads need 25"),
            "{m}"
        );
        let m = broken(|t| {
            t.rigid_drop.rigid_drop_m.pop();
        });
        assert!(m.contains("rigid_drop.angles_rad has 41"), "{m}");
    }

    #[test]
    fn rigid_drop_curve_must_increase_and_cover_the_angles() {
        let m = broken(|t| t.rigid_drop.angles_rad.swap(3, 4));
        assert!(m.contains("rigid_drop.angles_rad[4]"), "{m}");
        let m = broken(|t| {
            t.rigid_drop.angles_rad.pop();
            t.rigid_drop.rigid_drop_m.pop();
        });
        assert!(m.contains("must cover the solve angles"), "{m}");
    }

    #[test]
    fn geometry_must_be_physical() {
        let m = broken(|t| t.header.geometry.wheel_radius_m = -0.5);
        assert!(
            m.contains("geometry.wheel_radius_m = -0.5 must be finite and > 0"),
            "{m}"
        );
        let m = broken(|t| t.header.geometry.wheel_transverse_radius_m = f64::NAN);
        assert!(m.contains("+inf for a cylindrical tread"), "{m}");
        let m = broken(|t| t.header.geometry.rail_crown_radius_m = f64::INFINITY);
        assert!(m.contains("rail_crown_radius_m = inf"), "{m}");
        let m = broken(|t| t.header.geometry.rail_material.poisson = 0.5);
        assert!(
            m.contains("rail_material.poisson = 0.5 must lie in (-1, 0.5)"),
            "{m}"
        );
        let m = broken(|t| t.header.geometry.wheel_material.young_pa = 0.0);
        assert!(m.contains("wheel_material.young_pa"), "{m}");
        let m = broken(|t| t.header.geometry.surface = WheelSurface::FreshFlat { length_m: 1.0 });
        assert!(m.contains("(0, 2 x wheel radius) = (0, 1)"), "{m}");
        let m = broken(|t| {
            t.header.geometry.surface = WheelSurface::RoundedFlat {
                length_m: 0.15,
                depth_m: 0.0,
            }
        });
        assert!(m.contains("RoundedFlat.depth_m = 0"), "{m}");
    }

    #[test]
    fn profiles_must_be_well_formed() {
        let profile = |angles: Vec<f64>, deviation: Vec<f64>| {
            move |t: &mut ContactTable| {
                t.header.geometry.surface = WheelSurface::Profile {
                    source: "p.csv".into(),
                    angles_rad: angles,
                    deviation_m: deviation,
                }
            }
        };
        let m = broken(profile(vec![0.0, 1.0], vec![0.0]));
        assert!(m.contains("same length"), "{m}");
        let m = broken(profile(vec![0.0], vec![0.0]));
        assert!(m.contains("at least 2"), "{m}");
        let m = broken(profile(vec![0.0, 7.0], vec![0.0, 0.0]));
        assert!(m.contains("less than 2 pi"), "{m}");
        let m = broken(profile(vec![0.0, 1.0], vec![0.0, f64::INFINITY]));
        assert!(m.contains("deviation_m[1] = inf"), "{m}");
    }

    #[test]
    fn results_must_be_finite() {
        let m = broken(|t| t.cases[7].pressure_centre_x_m = f64::INFINITY);
        assert!(
            m.contains("cases[7] (angle 1, load 2).pressure_centre_x_m = inf"),
            "{m}"
        );
        let m = broken(|t| t.cases[3].patch_x_m = [0.001, 0.0]);
        assert!(m.contains("min <= max"), "{m}");
        let m = broken(|t| t.angle_fits[1].gamma = f64::NAN);
        assert!(m.contains("angle_fits[1].gamma = NaN"), "{m}");
        let m = broken(|t| t.round_wheel_hertz_constant = 0.0);
        assert!(m.contains("round_wheel_hertz_constant = 0"), "{m}");
        let m = broken(|t| t.header.solver.max_aspect = 0.5);
        assert!(m.contains("solver.max_aspect"), "{m}");
    }

    #[test]
    fn every_field_is_checked_against_its_physical_range() {
        let m = broken(|t| t.angle_fits[2].rigid_drop_m = -4.2e274);
        assert!(m.contains("angle_fits[2].rigid_drop_m"), "{m}");
        let m = broken(|t| t.rigid_drop.rigid_drop_m[3] = -1e-3);
        assert!(m.contains("rigid_drop.rigid_drop_m[3]"), "{m}");
        let m = broken(|t| t.rigid_drop.rigid_drop_m[3] = 0.6);
        assert!(m.contains("below the wheel radius"), "{m}");
        let m = broken(|t| t.cases[4].patch_x_m = [0.034, 1e9]);
        assert!(
            m.contains("cases[4] (angle 0, load 4).patch_x_m[1] = 1000000000"),
            "{m}"
        );
        let m = broken(|t| t.cases[1].elastic_approach_m = 0.0);
        assert!(m.contains("elastic_approach_m = 0"), "{m}");
        let m = broken(|t| t.cases[1].cell_size_m = [1e-4, 2.0]);
        assert!(m.contains("cell_size_m[1]"), "{m}");
        let m = broken(|t| t.header.geometry.wheel_radius_m = 1e274);
        assert!(m.contains("wheel_radius_m"), "{m}");
        let m = broken(|t| t.header.geometry.rail_material.young_pa = 1e30);
        assert!(m.contains("rail_material.young_pa"), "{m}");
        let m = broken(|t| t.angle_fits[0].gamma = 40.0);
        assert!(m.contains("angle_fits[0].gamma"), "{m}");
        let m = broken(|t| t.round_wheel_hertz_constant = 1e30);
        assert!(m.contains("round_wheel_hertz_constant"), "{m}");
        let m = broken(|t| *t.loads_n.last_mut().unwrap() = 1e300);
        assert!(m.contains("loads_n[4]"), "{m}");
        let m = broken(|t| t.cases[0].max_pressure_pa = 1e300);
        assert!(m.contains("max_pressure_pa"), "{m}");
        // A profile's radius excess lifts the wheel: eta may be negative by that much.
        let mut t = profile_table();
        t.validate().unwrap();
        if let WheelSurface::Profile { deviation_m, .. } = &t.header.geometry.surface {
            let lift = deviation_m.iter().fold(0.0f64, |m, &d| m.max(d));
            t.rigid_drop.rigid_drop_m[0] = -lift;
            t.validate().unwrap();
        }
    }
}
