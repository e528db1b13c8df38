//! The wheel–rail contact: the contact laws (this module) and the irregularities that add to
//! the compression ([`irregularity`]).
//!
//! A new contact law is a variant of [`WheelRailContact`], named by a variant of
//! [`ContactModel`] (the word of `contact.model` and `--contact`), with its settings in
//! [`ContactSettings`] (the scenario's `[contact]` table). The models ask the law what they
//! need through its methods, not by matching its variants: the force and stiffness
//! ([`WheelRailContact::force`], [`WheelRailContact::force_in_series`]), the rigid drop it
//! carries ([`WheelRailContact::rigid_drop`]), whether and where it moves the contact point
//! ([`WheelRailContact::has_pressure_centre_offset`],
//! [`WheelRailContact::contact_point_shift`]) and its round-wheel constant; a new law answers
//! each. [`wheel_angle_and_drop`] and [`flat_drop`] say how it combines with the flat. A new
//! irregularity goes in [`irregularity`]: its settings in `IrregularitySettings` and its
//! evaluation in `Irregularities`.
//!
//! # Contact laws
//! Wheel–rail normal contact laws (section 2.4 of the paper): Hertz, eq. (8), or a contact
//! table from contact-precompute, eq. (9), through the `tables` interpolation API.
//!
//! The compression is δ = (v_rail(x_c) + r_rail(x_c)) − (w_wheel − η) (SPEC §3), and F = 0
//! when δ <= 0 (loss of contact). With a table, η(α), F(α, δₑ) and the pressure-centre offset
//! e(α, F) come from the table; the force acts on the rail at x_c = x_wheel + e.

pub mod irregularity;

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};
use tables::{ContactLaw, ContactTable, ForceModel};

use crate::contact::irregularity::Irregularities;
use crate::SimError;

/// The table angle queried for a wheel without a flat: half a revolution from any flat, so
/// outside every table's angle range, where [`tables::ContactLaw`] gives the round-wheel law.
pub const ROUND_WHEEL_ANGLE: f64 = std::f64::consts::PI;

/// Where wheel `w` at centre position `x` queries the contact law and how far it drops
/// rigidly: (α, η). With a table and a flat, α is the flat angle and η the table's rigid drop
/// plus out-of-roundness; with a table and no flat, [`ROUND_WHEEL_ANGLE`] and out-of-roundness;
/// with Hertz, the flat's and out-of-roundness's drop (α unused). Shared by the modal and the
/// FE models.
pub fn wheel_angle_and_drop(
    contact: &WheelRailContact,
    irregularities: &Irregularities,
    w: usize,
    x: f64,
) -> (f64, f64) {
    match (contact, irregularities.flat_angle(w, x)) {
        (WheelRailContact::Table { .. }, Some(alpha)) => (
            alpha,
            contact.rigid_drop(alpha) + irregularities.out_of_round_drop(w, x),
        ),
        (WheelRailContact::Table { .. }, None) => {
            (ROUND_WHEEL_ANGLE, irregularities.out_of_round_drop(w, x))
        }
        (WheelRailContact::Hertz { .. }, _) => (0.0, irregularities.wheel_drop(w, x)),
    }
}

/// The flat's rigid drop of wheel `w` at `x` (no out-of-roundness): how far its wheelset is
/// lowered for a static solve when it starts on its flat.
pub fn flat_drop(
    contact: &WheelRailContact,
    irregularities: &Irregularities,
    w: usize,
    x: f64,
) -> f64 {
    match (contact, irregularities.flat_angle(w, x)) {
        (WheelRailContact::Table { .. }, Some(alpha)) => contact.rigid_drop(alpha),
        (WheelRailContact::Table { .. }, None) => 0.0,
        (WheelRailContact::Hertz { .. }, _) => irregularities.flat_drop(w, x),
    }
}

/// Which contact law a run uses (`contact.model`, `--contact`): `hertz`, or the path of a
/// contact table. Read and written as that one string, so a scenario file names it as before.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(from = "String", into = "String")]
pub enum ContactModel {
    /// F = k_H δ^1.5, eq. (8) (the word `hertz`).
    #[default]
    Hertz,
    /// The contact-precompute table (`.rmct`) at this path (any other word).
    Table(PathBuf),
}

impl ContactModel {
    /// The law a word names: `hertz`, else the path of a table.
    pub fn from_name(word: &str) -> Self {
        if word == "hertz" {
            ContactModel::Hertz
        } else {
            ContactModel::Table(PathBuf::from(word))
        }
    }

    /// The table's path, if the law is a table.
    pub fn table_path(&self) -> Option<&Path> {
        match self {
            ContactModel::Hertz => None,
            ContactModel::Table(path) => Some(path),
        }
    }
}

impl From<String> for ContactModel {
    fn from(word: String) -> Self {
        ContactModel::from_name(&word)
    }
}

impl From<ContactModel> for String {
    fn from(model: ContactModel) -> Self {
        model.to_string()
    }
}

impl std::str::FromStr for ContactModel {
    type Err = std::convert::Infallible;
    /// Every word names a law (an empty path is refused by [`ContactSettings::validate`]).
    fn from_str(word: &str) -> Result<Self, Self::Err> {
        Ok(ContactModel::from_name(word))
    }
}

impl std::fmt::Display for ContactModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ContactModel::Hertz => f.write_str("hertz"),
            ContactModel::Table(path) => write!(f, "{}", path.display()),
        }
    }
}

/// How a table's force is read (`contact.table_force`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TableForce {
    /// F = k(α) δₑ^γ(α), the paper's eq. (9) (the default).
    #[default]
    Fit,
    /// Monotone interpolation of the tabulated points.
    Raw,
}

impl From<TableForce> for ForceModel {
    fn from(f: TableForce) -> Self {
        match f {
            TableForce::Fit => ForceModel::Fit,
            TableForce::Raw => ForceModel::Raw,
        }
    }
}

/// Contact settings (scenario table `[contact]`).
///
/// The rail crown radius, the wheel's transverse radius and the materials are optional: they
/// set the closed-form Hertz constant when `hertz_constant` is not given, and when stated they
/// must agree with a contact table's geometry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactSettings {
    /// `hertz`, or the path of a contact table (`.rmct`) [default: hertz] (`--contact`).
    pub model: ContactModel,
    /// Hertz constant k_H (N/m^1.5) [default: the closed form of Hertz for the wheel and rail
    /// geometry, [`hertz_constant_of`]: 96.3e9 for R 0.5 m on a 0.3 m crown, steel on steel;
    /// the built-in benchmark states the paper's Table 1 value, 90e9] (`--hertz-constant`).
    pub hertz_constant: Option<f64>,
    /// With a table: `fit` (F = k(α) δₑ^γ(α), the paper's eq. (9)) or `raw` (monotone
    /// interpolation of the tabulated points) [default: fit].
    pub table_force: TableForce,
    /// Rail crown radius (m) [default: 0.3].
    pub rail_crown_radius_m: Option<f64>,
    /// Wheel transverse radius (m), `inf` for a cylindrical tread [default: inf].
    pub wheel_transverse_radius_m: Option<f64>,
    /// Young's modulus of the wheel, and of the rail unless `rail_young_pa` (Pa)
    /// [default: 210e9].
    pub young_pa: Option<f64>,
    /// Poisson's ratio of the wheel, and of the rail unless `rail_poisson` [default: 0.3].
    pub poisson: Option<f64>,
    /// Young's modulus of the rail (Pa) [default: `young_pa`].
    pub rail_young_pa: Option<f64>,
    /// Poisson's ratio of the rail [default: `poisson`].
    pub rail_poisson: Option<f64>,
}

impl Default for ContactSettings {
    fn default() -> Self {
        ContactSettings {
            model: ContactModel::Hertz,
            hertz_constant: None,
            table_force: TableForce::Fit,
            rail_crown_radius_m: None,
            wheel_transverse_radius_m: None,
            young_pa: None,
            poisson: None,
            rail_young_pa: None,
            rail_poisson: None,
        }
    }
}

/// Steel (Table 1): E = 210 GPa, ν = 0.3.
const STEEL: (f64, f64) = (210e9, 0.3);
/// The default rail crown radius (m).
const RAIL_CROWN_RADIUS_M: f64 = 0.3;

impl ContactSettings {
    /// Rail crown radius, wheel transverse radius (m) and the materials ((E, ν) of wheel and
    /// rail), with the defaults filled in.
    pub fn geometry(&self) -> (f64, f64, (f64, f64), (f64, f64)) {
        let wheel = (
            self.young_pa.unwrap_or(STEEL.0),
            self.poisson.unwrap_or(STEEL.1),
        );
        let rail = (
            self.rail_young_pa.unwrap_or(wheel.0),
            self.rail_poisson.unwrap_or(wheel.1),
        );
        (
            self.rail_crown_radius_m.unwrap_or(RAIL_CROWN_RADIUS_M),
            self.wheel_transverse_radius_m.unwrap_or(f64::INFINITY),
            wheel,
            rail,
        )
    }

    /// The Hertz constant of a run with Hertz contact (N/m^1.5): `hertz_constant` if given,
    /// else the closed form [`hertz_constant_of`] for a wheel of radius `wheel_radius_m` and
    /// this geometry.
    pub fn resolved_hertz_constant(&self, wheel_radius_m: f64) -> f64 {
        self.hertz_constant.unwrap_or_else(|| {
            let (crown, transverse, wheel, rail) = self.geometry();
            hertz_constant_of(wheel_radius_m, transverse, crown, wheel, rail)
        })
    }

    /// Check the settings (the table file is read by [`WheelRailContact::new`]).
    pub fn validate(&self) -> Result<(), SimError> {
        if let Some(k) = self.hertz_constant {
            if !(k > 0.0 && k.is_finite() && k < 1e17) {
                return Err(SimError::invalid(
                    "contact.hertz_constant (--hertz-constant)",
                    format!("{k}; must be positive, in N/m^1.5 (Table 1: 90e9), or left out for the closed form of the geometry"),
                ));
            }
        }
        for (key, v) in [
            ("contact.rail_crown_radius_m", self.rail_crown_radius_m),
            (
                "contact.wheel_transverse_radius_m",
                self.wheel_transverse_radius_m,
            ),
        ] {
            if let Some(r) = v {
                let transverse_inf = key.ends_with("transverse_radius_m") && r == f64::INFINITY;
                if !(transverse_inf || (1e-3..=1e3).contains(&r)) {
                    return Err(SimError::invalid(
                        key,
                        format!("{r} m; allowed 1e-3 to 1e3 m (the transverse radius also inf)"),
                    ));
                }
            }
        }
        for (key, v) in [
            ("contact.young_pa", self.young_pa),
            ("contact.rail_young_pa", self.rail_young_pa),
        ] {
            if let Some(e) = v.filter(|e| !(*e >= 1e6 && *e <= 1e13)) {
                return Err(SimError::invalid(
                    key,
                    format!("{e} Pa; allowed 1e6 to 1e13 Pa (steel: 210e9)"),
                ));
            }
        }
        for (key, v) in [
            ("contact.poisson", self.poisson),
            ("contact.rail_poisson", self.rail_poisson),
        ] {
            if let Some(nu) = v.filter(|nu| !(*nu > -1.0 && *nu < 0.5)) {
                return Err(SimError::invalid(
                    key,
                    format!("{nu}; allowed -1 < nu < 0.5 (steel: 0.3)"),
                ));
            }
        }
        if self.model.table_path() == Some(Path::new("")) {
            return Err(SimError::invalid(
                "contact.model (--contact)",
                "empty; give hertz or the path of a contact table",
            ));
        }
        Ok(())
    }
}

/// A contact force with its stiffness.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactForce {
    /// Contact force F (N), >= 0.
    pub force_n: f64,
    /// dF/dδ (N/m).
    pub stiffness_n_per_m: f64,
}

/// The contact law of every wheel.
#[derive(Clone, Debug)]
pub enum WheelRailContact {
    /// F = k_H δ^1.5, eq. (8).
    Hertz {
        /// k_H (N/m^1.5).
        hertz_constant: f64,
    },
    /// A contact-precompute table.
    Table {
        /// The interpolated law.
        law: Arc<ContactLaw>,
        /// Where it was read from.
        path: PathBuf,
    },
}

impl WheelRailContact {
    /// Build the law of `settings`, reading the table if one is named. A table must be for
    /// a wheel of radius `wheel_radius_m` (the scenario's `irregularity.wheel_radius_m`).
    pub fn new(settings: &ContactSettings, wheel_radius_m: f64) -> Result<Self, SimError> {
        settings.validate()?;
        let Some(path) = settings.model.table_path() else {
            return Ok(WheelRailContact::Hertz {
                hertz_constant: settings.resolved_hertz_constant(wheel_radius_m),
            });
        };
        let path = path.to_path_buf();
        let table = read_table(&path)?;
        let r = table.header.geometry.wheel_radius_m;
        if (r - wheel_radius_m).abs() > 1e-9 * r {
            return Err(SimError::invalid(
                "contact.model (--contact)",
                format!(
                    "{} is for a wheel of radius {r} m but irregularity.wheel_radius_m is \
                     {wheel_radius_m} m; use a table of this wheel, or set the radius: \
                     --wheel-radius-m {r}",
                    path.display()
                ),
            ));
        }
        let law = ContactLaw::new(&table, settings.table_force.into()).map_err(|e| {
            SimError::invalid(
                "contact.model (--contact)",
                format!("{}: {e}", path.display()),
            )
        })?;
        Ok(WheelRailContact::Table {
            law: Arc::new(law),
            path,
        })
    }

    /// Whether the law moves the contact point with the force: a table's pressure-centre
    /// offset e(α, F). Without one (Hertz) the point stays under the wheel centre, so a
    /// contact solve need not be repeated at a moved point.
    pub fn has_pressure_centre_offset(&self) -> bool {
        match self {
            WheelRailContact::Hertz { .. } => false,
            WheelRailContact::Table { .. } => true,
        }
    }

    /// How far the force `force_n` (N) acts ahead of the wheel centre at wheel angle `alpha`
    /// (m), where the law moves it: the table's pressure-centre offset e(α, F) for a wheel on
    /// its flat (α not [`ROUND_WHEEL_ANGLE`]) in contact (F > 0); `None` where the contact
    /// point is under the centre (Hertz, a round wheel, no contact).
    pub fn contact_point_shift(&self, alpha: f64, force_n: f64) -> Option<f64> {
        match self {
            WheelRailContact::Table { law, .. } if alpha != ROUND_WHEEL_ANGLE && force_n > 0.0 => {
                Some(law.pressure_centre_offset(alpha, force_n))
            }
            _ => None,
        }
    }

    /// Force at wheel angle `alpha` (rad; only tables use it) and compression `delta` (m).
    pub fn force(&self, alpha: f64, delta: f64) -> ContactForce {
        match self {
            WheelRailContact::Hertz { hertz_constant } => hertz(*hertz_constant, delta),
            WheelRailContact::Table { law, .. } => {
                let f = law.force(alpha, delta);
                ContactForce {
                    force_n: f.force_n,
                    stiffness_n_per_m: f.stiffness_n_per_m,
                }
            }
        }
    }

    /// The contact spring in series with a compliance `compliance` (m/N, the rail's residual
    /// flexibility, [`crate::model::residual_flexibility`]): with δ = δ_c + c F(δ_c) the total
    /// compression, solve for the contact's own compression δ_c ∈ [0, δ] (safeguarded Newton;
    /// δ_c + c F(δ_c) is increasing) and return (δ_c, the force at δ_c with the series
    /// tangent stiffness k_t / (1 + c k_t)).
    pub fn force_in_series(&self, alpha: f64, delta: f64, compliance: f64) -> (f64, ContactForce) {
        if !(delta > 0.0) || compliance == 0.0 {
            return (delta, self.force(alpha, delta));
        }
        let (mut lo, mut hi, mut d) = (0.0, delta, delta);
        let mut f = self.force(alpha, d);
        for _ in 0..SERIES_ITERATIONS {
            let h = d + compliance * f.force_n - delta;
            if h.abs() <= 1e-15 * delta {
                break;
            }
            if h > 0.0 {
                hi = d;
            } else {
                lo = d;
            }
            let next = d - h / (1.0 + compliance * f.stiffness_n_per_m);
            d = if next > lo && next < hi {
                next
            } else {
                0.5 * (lo + hi)
            };
            f = self.force(alpha, d);
        }
        let k = f.stiffness_n_per_m;
        f.stiffness_n_per_m = k / (1.0 + compliance * k);
        (d, f)
    }

    /// Rigid drop η(α) from the table (m); 0 for Hertz (the irregularity then carries it).
    pub fn rigid_drop(&self, alpha: f64) -> f64 {
        match self {
            WheelRailContact::Hertz { .. } => 0.0,
            WheelRailContact::Table { law, .. } => law.rigid_drop(alpha),
        }
    }

    /// Pressure-centre offset e(α, F) (m); 0 for Hertz.
    pub fn offset(&self, alpha: f64, force_n: f64) -> f64 {
        match self {
            WheelRailContact::Hertz { .. } => 0.0,
            WheelRailContact::Table { law, .. } => law.pressure_centre_offset(alpha, force_n),
        }
    }

    /// The round-wheel constant (N/m^1.5): k_H, or the table's round-wheel Hertz constant.
    pub fn round_wheel_constant(&self) -> f64 {
        match self {
            WheelRailContact::Hertz { hertz_constant } => *hertz_constant,
            WheelRailContact::Table { law, .. } => law.hertz_constant(),
        }
    }
}

/// Read the contact table at `path`; the error names `--contact` and the file.
pub fn read_table(path: &Path) -> Result<ContactTable, SimError> {
    tables::read_file(path).map_err(|e| {
        SimError::invalid(
            "contact.model (--contact)",
            format!(
                "{}: {e}; give hertz or a table written by contact-precompute sweep",
                path.display()
            ),
        )
    })
}

impl ContactSettings {
    /// The closed-form Hertz constant of this geometry, ignoring a stated `hertz_constant`.
    pub(crate) fn resolved_hertz_constant_unstated(&self, wheel_radius_m: f64) -> f64 {
        ContactSettings {
            hertz_constant: None,
            ..self.clone()
        }
        .resolved_hertz_constant(wheel_radius_m)
    }
}

/// Closed-form Hertz contact of a wheel on a rail (Johnson, *Contact Mechanics* §4.2,
/// eqs. (3.63)–(3.64), (4.39)): relative curvatures A = 1/(2R) along x and
/// B = (1/R_transverse + 1/R_crown)/2 across, E* from both materials. The same closed form as
/// contact-precompute's `hertz` (checked against it end to end), kept here because the
/// simulator does not depend on the contact solver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HertzClosedForm {
    /// A (1/m).
    pub curvature_x: f64,
    /// B (1/m).
    pub curvature_y: f64,
    /// E* (Pa).
    pub effective_modulus: f64,
}

impl HertzClosedForm {
    /// The wheel (radius `wheel_radius_m`, transverse radius `transverse_m`) on a rail of crown
    /// radius `crown_m`, materials (E, ν) `wheel` and `rail`.
    pub fn new(
        wheel_radius_m: f64,
        transverse_m: f64,
        crown_m: f64,
        wheel: (f64, f64),
        rail: (f64, f64),
    ) -> Self {
        let compliance = |(e, nu): (f64, f64)| (1.0 - nu * nu) / e;
        HertzClosedForm {
            curvature_x: 0.5 / wheel_radius_m,
            curvature_y: 0.5 * (1.0 / transverse_m + 1.0 / crown_m),
            effective_modulus: 1.0 / (compliance(wheel) + compliance(rail)),
        }
    }

    /// The round wheel of a table's geometry.
    pub fn of_geometry(g: &tables::Geometry) -> Self {
        let m = |m: &tables::Material| (m.young_pa, m.poisson);
        Self::new(
            g.wheel_radius_m,
            g.wheel_transverse_radius_m,
            g.rail_crown_radius_m,
            m(&g.wheel_material),
            m(&g.rail_material),
        )
    }

    /// Semi-axes (a along x, b along y) and approach δ (m) under the load `load_n` (N).
    pub fn semi_axes(&self, load_n: f64) -> (f64, f64, f64) {
        let (a_c, b_c) = (self.curvature_x, self.curvature_y);
        let swapped = a_c > b_c;
        let (small, large) = if swapped { (b_c, a_c) } else { (a_c, b_c) };
        let e = eccentricity_for_ratio(large / small);
        let (k, km_e) = elliptic_k_and_k_minus_e_over_e2(e);
        let e_star = self.effective_modulus;
        let major = (3.0 * load_n * km_e / (2.0 * PI * small * e_star)).cbrt();
        let minor = major * (1.0 - e * e).sqrt();
        let p0 = 3.0 * load_n / (2.0 * PI * major * minor);
        let delta = p0 * minor * k / e_star;
        if swapped {
            (minor, major, delta)
        } else {
            (major, minor, delta)
        }
    }

    /// k_H of F = k_H δ^1.5 (N/m^1.5).
    pub fn constant(&self) -> f64 {
        let (_, _, delta) = self.semi_axes(1.0);
        1.0 / delta.powf(1.5)
    }
}

/// The closed-form Hertz constant k_H (N/m^1.5) of a wheel of radius `wheel_radius_m` and
/// transverse radius `transverse_m` on a rail of crown radius `crown_m`, materials (E, ν)
/// `wheel` and `rail` ([`HertzClosedForm`]). 96.26e9 for the paper's wheel (0.5 m, 0.3 m
/// crown, steel on steel), against Table 1's 90e9.
pub fn hertz_constant_of(
    wheel_radius_m: f64,
    transverse_m: f64,
    crown_m: f64,
    wheel: (f64, f64),
    rail: (f64, f64),
) -> f64 {
    HertzClosedForm::new(wheel_radius_m, transverse_m, crown_m, wheel, rail).constant()
}

/// K(e) and (K(e) − E(e))/e² by the arithmetic–geometric mean (Abramowitz & Stegun 17.6),
/// e the modulus; exact at e = 0 (π/2, π/4).
fn elliptic_k_and_k_minus_e_over_e2(e: f64) -> (f64, f64) {
    let (mut a, mut b) = (1.0f64, (1.0 - e * e).max(0.0).sqrt());
    // K − E = K Σ 2^(n−1) c_n² with c_0 = e; divided by e² term by term.
    let mut sum_over_e2 = 0.5;
    let mut weight = 1.0;
    for _ in 0..60 {
        if (a - b).abs() <= 1e-16 * a {
            break;
        }
        let c = 0.5 * (a - b);
        let (na, nb) = (0.5 * (a + b), (a * b).sqrt());
        if e > 0.0 {
            sum_over_e2 += weight * c * c / (e * e);
        }
        weight *= 2.0;
        a = na;
        b = nb;
    }
    let k = PI / (2.0 * a);
    (k, k * sum_over_e2)
}

/// B/A as a function of e: (K − (K − E)/e²) / ((1 − e²)(K − E)/e²).
fn curvature_ratio(e: f64) -> f64 {
    let (k, km_e) = elliptic_k_and_k_minus_e_over_e2(e);
    (k - km_e) / ((1.0 - e * e) * km_e)
}

/// Solve curvature_ratio(e) = ratio (>= 1) for e in [0, 1) by bisection.
fn eccentricity_for_ratio(ratio: f64) -> f64 {
    if ratio <= 1.0 + 1e-15 {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid == lo || mid == hi {
            break;
        }
        if curvature_ratio(mid) < ratio {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Newton iterations of [`WheelRailContact::force_in_series`] at most (it converges in a
/// handful; the bound only guards against a law that is not monotone).
const SERIES_ITERATIONS: usize = 60;

/// F = k δ^1.5 and dF/dδ = 1.5 k δ^0.5 for δ > 0, zero otherwise (eq. (8)).
pub fn hertz(k: f64, delta: f64) -> ContactForce {
    if delta > 0.0 {
        let s = delta.sqrt();
        ContactForce {
            force_n: k * delta * s,
            stiffness_n_per_m: 1.5 * k * s,
        }
    } else {
        ContactForce {
            force_n: 0.0,
            stiffness_n_per_m: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// δ_c + c F(δ_c) = δ, and the series stiffness is the series combination.
    #[test]
    fn contact_in_series_with_a_compliance_splits_the_compression() {
        let law = WheelRailContact::Hertz {
            hertz_constant: 90e9,
        };
        let c = 2e-10;
        for (delta, c) in [
            (1e-7, c),
            (3e-5, c),
            (1e-4, c),
            (1e-3, c),
            (1e-6, 1e-7),
            (2e-5, 0.0),
        ] {
            let (dc, f) = law.force_in_series(0.0, delta, c);
            assert!(
                (dc + c * f.force_n - delta).abs() < 1e-14 * delta,
                "{delta}"
            );
            let k = hertz(90e9, dc).stiffness_n_per_m;
            assert!((f.stiffness_n_per_m - 1.0 / (1.0 / k + c)).abs() < 1e-9 * k);
            assert!((f.force_n - hertz(90e9, dc).force_n).abs() < 1e-9 * f.force_n);
        }
        assert_eq!(law.force_in_series(0.0, -1e-6, c).1.force_n, 0.0);
    }

    #[test]
    fn hertz_force_and_stiffness_match_the_closed_form_and_vanish_in_tension() {
        let k = 90e9;
        let d = 8.0e-5;
        let f = hertz(k, d);
        assert!((f.force_n - k * d.powf(1.5)).abs() < 1e-9 * f.force_n);
        let h = 1e-10;
        let fd = (hertz(k, d + h).force_n - hertz(k, d - h).force_n) / (2.0 * h);
        assert!((f.stiffness_n_per_m / fd - 1.0).abs() < 1e-6);
        assert_eq!(hertz(k, -1e-6).force_n, 0.0);
        assert_eq!(hertz(k, 0.0).stiffness_n_per_m, 0.0);
    }

    #[test]
    fn closed_form_hertz_constant_of_the_papers_wheel_and_a_sphere() {
        // The paper's wheel: contact-precompute's table constant, 96.26e9 (docs/user-guide.md).
        let k = hertz_constant_of(0.5, f64::INFINITY, 0.3, STEEL, STEEL);
        assert!((k / 96.26e9 - 1.0).abs() < 1e-3, "{k}");
        // Two equal spheres' worth of curvature: k = (4/3) E* sqrt(R) (Johnson eq. 3.38).
        let h = HertzClosedForm::new(0.2, 0.2, f64::INFINITY, STEEL, STEEL);
        let e_star = h.effective_modulus;
        let sphere = 4.0 / 3.0 * e_star * 0.2f64.sqrt();
        assert!(
            (h.constant() / sphere - 1.0).abs() < 1e-12,
            "{}",
            h.constant()
        );
        let (a, b, d) = h.semi_axes(1e5);
        assert!((a - b).abs() < 1e-12 * a && (a * a / 0.2 - d).abs() < 1e-9 * d);
        // The default scenario's Hertz constant is that closed form; a stated one wins.
        let s = ContactSettings::default();
        assert_eq!(s.resolved_hertz_constant(0.5), k);
        let s = ContactSettings {
            hertz_constant: Some(90e9),
            ..ContactSettings::default()
        };
        assert_eq!(s.resolved_hertz_constant(0.5), 90e9);
    }

    /// A table moves the contact point by its offset e(α, F) on the flat under load, and
    /// nowhere else; Hertz never does.
    #[test]
    fn only_a_table_on_its_flat_under_load_shifts_the_contact_point() {
        let hertz = WheelRailContact::Hertz {
            hertz_constant: 90e9,
        };
        assert!(!hertz.has_pressure_centre_offset());
        assert_eq!(hertz.contact_point_shift(0.0, 1e5), None);
        let table = tables::test_support::paper_like_table();
        let law = Arc::new(ContactLaw::new(&table, ForceModel::Fit).unwrap());
        let contact = WheelRailContact::Table {
            law: law.clone(),
            path: PathBuf::from("t.rmct"),
        };
        assert!(contact.has_pressure_centre_offset());
        let alpha = table.angles_rad[1];
        let e = law.pressure_centre_offset(alpha, 1e5);
        assert!(e != 0.0);
        assert_eq!(contact.contact_point_shift(alpha, 1e5), Some(e));
        assert_eq!(contact.contact_point_shift(alpha, 0.0), None);
        assert_eq!(contact.contact_point_shift(ROUND_WHEEL_ANGLE, 1e5), None);
    }

    /// `contact.model` is one string in the file, `hertz` or a path, read and written back as
    /// it was; `table_force` is `fit` or `raw`, anything else refused with both names.
    #[test]
    fn contact_model_and_table_force_read_and_write_the_same_words() {
        for (text, model, force) in [
            ("model = \"hertz\"\n", ContactModel::Hertz, TableForce::Fit),
            (
                "model = \"tables/w.rmct\"\ntable_force = \"raw\"\n",
                ContactModel::Table(PathBuf::from("tables/w.rmct")),
                TableForce::Raw,
            ),
        ] {
            let s: ContactSettings = toml::from_str(text).unwrap();
            assert_eq!((&s.model, s.table_force), (&model, force));
            let back = toml::to_string(&s).unwrap();
            assert!(
                back.starts_with(&format!("model = \"{model}\"\n")),
                "{back}"
            );
            assert_eq!(toml::from_str::<ContactSettings>(&back).unwrap(), s);
        }
        let e = toml::from_str::<ContactSettings>("table_force = \"spline\"\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("spline") && e.contains("fit") && e.contains("raw"),
            "{e}"
        );
        let empty = ContactSettings {
            model: ContactModel::from_name(""),
            ..ContactSettings::default()
        };
        let e = empty.validate().unwrap_err().to_string();
        assert!(e.contains("--contact") && e.contains("hertz"), "{e}");
    }

    #[test]
    fn a_missing_table_is_an_error_naming_the_flag_and_file() {
        let s = ContactSettings {
            model: ContactModel::from_name("/nonexistent/t.rmct"),
            ..ContactSettings::default()
        };
        let e = WheelRailContact::new(&s, 0.5).unwrap_err().to_string();
        assert!(
            e.contains("--contact") && e.contains("/nonexistent/t.rmct"),
            "{e}"
        );
    }
}
