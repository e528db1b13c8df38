//! The data a contact table holds: the header (what was computed, and how) and the arrays.
//!
//! Conventions (SPEC §3): x along the rail in the direction of travel, y transverse, z up;
//! SI units everywhere. The wheel angle `alpha` is zero when the flat's centre is at the bottom
//! and positive once the flat's centre has passed the contact.

use serde::{Deserialize, Serialize};

/// Elastic constants of one body.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Young's modulus E (Pa).
    pub young_pa: f64,
    /// Poisson's ratio nu (-).
    pub poisson: f64,
}

impl Material {
    /// Rail steel of the paper's Table 1: E = 210 GPa, nu = 0.3.
    pub const STEEL: Material = Material {
        young_pa: 210e9,
        poisson: 0.3,
    };

    /// Plane-strain compliance (1 - nu^2) / E (1/Pa).
    pub fn plane_strain_compliance(&self) -> f64 {
        (1.0 - self.poisson * self.poisson) / self.young_pa
    }
}

/// Combined contact modulus E* of two bodies: 1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2
/// (Johnson, *Contact Mechanics*, eq. 3.30 / §4.2).
pub fn effective_modulus(a: &Material, b: &Material) -> f64 {
    1.0 / (a.plane_strain_compliance() + b.plane_strain_compliance())
}

/// The kind of wheel flat, as the `--flat` flag of both programs, the `[geometry] flat` key of
/// a sweep and the `[irregularity.flat] kind` key of a scenario name it (`none`, `fresh`,
/// `rounded`). With the `clap` feature it is a `clap::ValueEnum`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum FlatKind {
    /// Round wheel.
    #[default]
    None,
    /// Fresh flat: an exact chord.
    Fresh,
    /// Rounded flat: a raised-cosine radius deficit.
    Rounded,
}

impl FlatKind {
    /// Every kind, in the order of the flag's help.
    pub const ALL: [FlatKind; 3] = [FlatKind::None, FlatKind::Fresh, FlatKind::Rounded];

    /// The name the flags and files use.
    pub fn name(self) -> &'static str {
        match self {
            FlatKind::None => "none",
            FlatKind::Fresh => "fresh",
            FlatKind::Rounded => "rounded",
        }
    }

    /// The kind called `name`, if any.
    pub fn from_name(name: &str) -> Option<FlatKind> {
        FlatKind::ALL.into_iter().find(|k| k.name() == name)
    }
}

impl std::fmt::Display for FlatKind {
    /// [`FlatKind::name`].
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Shape of the wheel tread along its circumference.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum WheelSurface {
    /// A perfectly round wheel (the Hertz check).
    Round,
    /// A fresh flat: an exact chord of the given length (sharp edges).
    FreshFlat {
        /// Chord length l (m).
        length_m: f64,
    },
    /// A rounded flat: radius deficit (d/2)(1 + cos(2 pi s / L)) for |s| < L/2, s the arc
    /// length from the flat's centre.
    RoundedFlat {
        /// Length L along the circumference (m).
        length_m: f64,
        /// Depth d (m).
        depth_m: f64,
    },
    /// A user profile: radius deviation (m, + outward) against the angle from the defect's
    /// reference (rad), linearly interpolated and periodic over 2 pi.
    Profile {
        /// Where the profile came from (file name), for the record.
        source: String,
        /// Angles (rad), strictly increasing, spanning less than 2 pi.
        angles_rad: Vec<f64>,
        /// Radius deviation at each angle (m); negative is a loss of material.
        deviation_m: Vec<f64>,
    },
}

impl WheelSurface {
    /// Short name used in reports and CSV headers: `none`, `fresh`, `rounded` or `profile`.
    pub fn kind_name(&self) -> &'static str {
        match self {
            WheelSurface::Round => "none",
            WheelSurface::FreshFlat { .. } => "fresh",
            WheelSurface::RoundedFlat { .. } => "rounded",
            WheelSurface::Profile { .. } => "profile",
        }
    }
}

/// Wheel and rail geometry and materials of one table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Geometry {
    /// Nominal wheel rolling radius R (m).
    pub wheel_radius_m: f64,
    /// Wheel transverse (profile) radius (m); `f64::INFINITY` for a cylindrical tread.
    pub wheel_transverse_radius_m: f64,
    /// Rail crown radius in the y-z plane (m); the rail is straight along x.
    pub rail_crown_radius_m: f64,
    /// Tread shape along the circumference.
    pub surface: WheelSurface,
    /// Wheel material.
    pub wheel_material: Material,
    /// Rail material.
    pub rail_material: Material,
}

/// The paper's fresh-flat length (m), Fig. 4: a chord of 92.7 mm.
pub const PAPER_FRESH_FLAT_LENGTH_M: f64 = 0.0927;
/// The paper's rounded-flat length (m), Fig. 4: an arc of 150 mm.
pub const PAPER_ROUNDED_FLAT_LENGTH_M: f64 = 0.15;

/// Depth d of a fresh flat of chord `length` on a wheel of radius `radius`: the sagitta
/// R (1 − cos β) = 2R sin²(β/2), β = asin(L / 2R) (about L² / 8R; the sine form has no
/// cancellation for short flats). A chord longer than the diameter is taken as the diameter.
pub fn fresh_flat_depth(radius: f64, length: f64) -> f64 {
    let beta = (0.5 * length / radius).clamp(-1.0, 1.0).asin();
    2.0 * radius * (0.5 * beta).sin().powi(2)
}

impl Geometry {
    /// The paper's geometry: R = 0.5 m, fresh flat 92.7 mm, rail crown 0.3 m, steel on steel.
    pub fn paper() -> Self {
        Geometry {
            wheel_radius_m: 0.5,
            wheel_transverse_radius_m: f64::INFINITY,
            rail_crown_radius_m: 0.3,
            surface: WheelSurface::FreshFlat {
                length_m: PAPER_FRESH_FLAT_LENGTH_M,
            },
            wheel_material: Material::STEEL,
            rail_material: Material::STEEL,
        }
    }

    /// Combined contact modulus E* of wheel and rail (Pa).
    pub fn effective_modulus(&self) -> f64 {
        effective_modulus(&self.wheel_material, &self.rail_material)
    }
}

/// Which normal-contact solver produced the table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum SolverKind {
    /// Interior-point QP (clarabel), the reference.
    Qp,
    /// Bound-constrained conjugate gradient with FFT convolution (Polonsky & Keer 1999).
    Cg,
}

impl SolverKind {
    /// The CLI name: `qp` or `cg`.
    pub fn name(&self) -> &'static str {
        match self {
            SolverKind::Qp => "qp",
            SolverKind::Cg => "cg",
        }
    }
}

/// How the contact problems of a table were discretised and solved.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolverRecord {
    /// The solver.
    pub solver: SolverKind,
    /// Relative convergence tolerance the solver was run to.
    pub tolerance: f64,
    /// Automatic mesh rule: cells across the narrowest patch dimension.
    pub cells_across: u32,
    /// Automatic mesh rule: largest cell aspect ratio max(dx, dy) / min(dx, dy).
    pub max_aspect: f64,
    /// User override of the cell size [dx, dy] (m), if one was given.
    pub cell_size_override_m: Option<[f64; 2]>,
}

/// Everything that says what a table is, apart from its arrays.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TableHeader {
    /// Version of the software that wrote the table (`CARGO_PKG_VERSION` of contact-precompute).
    pub software_version: String,
    /// Geometry and materials.
    pub geometry: Geometry,
    /// Discretisation and solver settings.
    pub solver: SolverRecord,
}

/// Per-angle results: the rigid geometry and the fit F = k delta_e^gamma over the loads.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AngleFit {
    /// Rigid drop eta(alpha) of the wheel centre relative to a round wheel (m), >= 0.
    pub rigid_drop_m: f64,
    /// x of the rigid first-touch point relative to the wheel centre (m): the rigid
    /// ("non-elastic") pressure-centre offset of the paper's Fig. 7.
    pub rigid_contact_x_m: f64,
    /// Fitted constant k of F = k delta_e^gamma (N / m^gamma).
    pub k: f64,
    /// Fitted exponent gamma (-).
    pub gamma: f64,
    /// Hertz constant for the wheel's local radii away from the flat (N/m^1.5).
    pub k_hertz: f64,
    /// RMS residual of the fit in log space, sqrt(mean((ln F_fit - ln F)^2)) (-).
    pub fit_residual: f64,
}

/// Results of one (angle, load) contact case.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CaseResult {
    /// Elastic approach delta_e after first touch (m).
    pub elastic_approach_m: f64,
    /// Total approach eta + delta_e of the wheel centre relative to a round wheel (m).
    pub total_approach_m: f64,
    /// x of the pressure centre relative to the wheel centre's projection (m): e(alpha, F).
    pub pressure_centre_x_m: f64,
    /// y of the pressure centre (m).
    pub pressure_centre_y_m: f64,
    /// Contact area, the total area of cells carrying pressure (m^2).
    pub contact_area_m2: f64,
    /// Largest cell pressure (Pa).
    pub max_pressure_pa: f64,
    /// Extent of the loaded cells along x, [min, max] (m).
    pub patch_x_m: [f64; 2],
    /// Extent of the loaded cells along y, [min, max] (m).
    pub patch_y_m: [f64; 2],
    /// Number of cells in the final potential contact box.
    pub cells: u32,
    /// Cell size [dx, dy] (m).
    pub cell_size_m: [f64; 2],
    /// Solver iterations of the final solve.
    pub iterations: u32,
    /// Largest violation of the complementarity conditions, relative (see contact-precompute).
    pub complementarity_violation: f64,
}

/// eta(alpha) sampled finely, for interpolation between the solve angles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RigidDropCurve {
    /// Angles (rad), strictly increasing.
    pub angles_rad: Vec<f64>,
    /// eta at each angle (m).
    pub rigid_drop_m: Vec<f64>,
}

/// A complete contact table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactTable {
    /// What the table is.
    pub header: TableHeader,
    /// Wheel angles of the solves (rad), strictly increasing.
    pub angles_rad: Vec<f64>,
    /// Loads of the solves (N), strictly increasing, > 0.
    pub loads_n: Vec<f64>,
    /// One fit per angle.
    pub angle_fits: Vec<AngleFit>,
    /// One result per case, angle-major: case (i, j) is at `i * loads_n.len() + j`.
    pub cases: Vec<CaseResult>,
    /// eta(alpha) on a fine grid over the same angle range.
    pub rigid_drop: RigidDropCurve,
    /// Hertz constant of the round wheel (N/m^1.5): the law used outside the angle range.
    pub round_wheel_hertz_constant: f64,
}

impl ContactTable {
    /// Case (angle index i, load index j).
    pub fn case(&self, i: usize, j: usize) -> &CaseResult {
        &self.cases[i * self.loads_n.len() + j]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fresh flat's depth is the sagitta R − √(R² − (L/2)²): against that form for the
    /// paper's flat (where its cancellation is harmless), against the series
    /// L²/8R + L⁴/128R³ for a 0.1 mm flat (where the square-root form would lose 8 digits),
    /// and the diameter for a chord longer than it.
    #[test]
    fn fresh_flat_depth_is_the_sagitta() {
        let r = 0.5;
        let l = PAPER_FRESH_FLAT_LENGTH_M;
        let sagitta = r - (r * r - 0.25 * l * l).sqrt();
        assert!((fresh_flat_depth(r, l) / sagitta - 1.0).abs() < 1e-12);
        let l = 1e-4;
        let series = l * l / (8.0 * r) + l.powi(4) / (128.0 * r.powi(3));
        assert!((fresh_flat_depth(r, l) / series - 1.0).abs() < 1e-14);
        assert!((fresh_flat_depth(r, 3.0 * r) - r).abs() < 1e-15);
    }
}
