//! User inputs: geometry from flags or a TOML file, the angle x load grid, the built-in
//! `paper` preset. Everything is SI; angles are in degrees only where the key says `_deg`.

use crate::case::CaseSettings;
use crate::error::ContactError;
use crate::mesh::MeshSettings;
use crate::solver::{CgSettings, QpSettings};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use tables::{FlatKind, Geometry, Material, SolverKind, WheelSurface};

/// The paper's flat lengths (the fresh one also sets the default rounded-flat depth) and the
/// fresh flat's depth, shared with the simulator (`tables::model`).
pub use tables::model::{fresh_flat_depth, PAPER_FRESH_FLAT_LENGTH_M, PAPER_ROUNDED_FLAT_LENGTH_M};

/// Geometry as given by the user: every field optional, defaults applied by [`resolve`].
///
/// [`resolve`]: GeometryInput::resolve
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeometryInput {
    /// Wheel radius (m), default 0.5.
    pub wheel_radius_m: Option<f64>,
    /// Tread kind, default fresh.
    pub flat: Option<FlatKind>,
    /// Flat length (m): chord length of a fresh flat (0.0927), arc length of a rounded one (0.15).
    pub flat_length_m: Option<f64>,
    /// Rounded-flat depth (m); default the depth of a 92.7 mm fresh flat on the same wheel.
    pub flat_depth_m: Option<f64>,
    /// Wheel profile CSV (`angle_rad,radius_deviation_m`), instead of `flat`.
    pub profile_csv: Option<PathBuf>,
    /// Rail crown radius (m), default 0.3.
    pub rail_crown_radius_m: Option<f64>,
    /// Wheel transverse radius (m), default inf (cylindrical tread).
    pub wheel_transverse_radius_m: Option<f64>,
    /// Young's modulus of the wheel, and of the rail unless `rail_young_pa` is given (Pa), default 210e9.
    pub young_pa: Option<f64>,
    /// Poisson's ratio of the wheel, and of the rail unless `rail_poisson` is given, default 0.3.
    pub poisson: Option<f64>,
    /// Young's modulus of the rail (Pa), default `young_pa`.
    pub rail_young_pa: Option<f64>,
    /// Poisson's ratio of the rail, default `poisson`.
    pub rail_poisson: Option<f64>,
}

macro_rules! override_fields {
    ($base:expr, $over:expr, $($f:ident),*) => { $( if $over.$f.is_some() { $base.$f = $over.$f.clone(); } )* };
}

impl GeometryInput {
    /// This input with every field that `over` sets replaced by `over`'s value.
    pub fn overridden_by(mut self, over: &GeometryInput) -> GeometryInput {
        override_fields!(
            self,
            over,
            wheel_radius_m,
            flat,
            flat_length_m,
            flat_depth_m,
            profile_csv,
            rail_crown_radius_m,
            wheel_transverse_radius_m,
            young_pa,
            poisson,
            rail_young_pa,
            rail_poisson
        );
        self
    }

    /// Apply the command-line defaults and build the geometry (reads the profile CSV if any).
    pub fn resolve(&self) -> Result<Geometry, ContactError> {
        let radius = self.wheel_radius_m.unwrap_or(0.5);
        let surface = match (&self.profile_csv, self.flat) {
            (Some(_), Some(kind)) => {
                return Err(ContactError::invalid(
                    "--profile-csv",
                    format!("given together with --flat {kind:?}; a profile replaces the flat, give one of the two"),
                ))
            }
            (Some(path), None) => {
                self.refuse_flat_dimensions("--profile-csv")?;
                crate::wheel::read_profile_csv(path)?
            }
            (None, kind) => self.flat_surface(kind.unwrap_or(FlatKind::Fresh), radius)?,
        };
        let young = self.young_pa.unwrap_or(Material::STEEL.young_pa);
        let poisson = self.poisson.unwrap_or(Material::STEEL.poisson);
        Ok(Geometry {
            wheel_radius_m: radius,
            wheel_transverse_radius_m: self.wheel_transverse_radius_m.unwrap_or(f64::INFINITY),
            rail_crown_radius_m: self.rail_crown_radius_m.unwrap_or(0.3),
            surface,
            wheel_material: Material {
                young_pa: young,
                poisson,
            },
            rail_material: Material {
                young_pa: self.rail_young_pa.unwrap_or(young),
                poisson: self.rail_poisson.unwrap_or(poisson),
            },
        })
    }

    fn refuse_flat_dimensions(&self, because: &str) -> Result<(), ContactError> {
        if self.flat_length_m.is_some() {
            return Err(ContactError::invalid(
                "--flat-length-m",
                format!("does not apply with {because}"),
            ));
        }
        if self.flat_depth_m.is_some() {
            return Err(ContactError::invalid(
                "--flat-depth-m",
                format!("does not apply with {because}"),
            ));
        }
        Ok(())
    }

    fn flat_surface(&self, kind: FlatKind, radius: f64) -> Result<WheelSurface, ContactError> {
        Ok(match kind {
            FlatKind::None => {
                self.refuse_flat_dimensions("--flat none")?;
                WheelSurface::Round
            }
            FlatKind::Fresh => {
                if self.flat_depth_m.is_some() {
                    return Err(ContactError::invalid(
                        "--flat-depth-m",
                        "applies to --flat rounded only; a fresh flat's depth follows from its length",
                    ));
                }
                WheelSurface::FreshFlat {
                    length_m: self.flat_length_m.unwrap_or(PAPER_FRESH_FLAT_LENGTH_M),
                }
            }
            FlatKind::Rounded => WheelSurface::RoundedFlat {
                length_m: self.flat_length_m.unwrap_or(PAPER_ROUNDED_FLAT_LENGTH_M),
                depth_m: self
                    .flat_depth_m
                    .unwrap_or_else(|| fresh_flat_depth(radius, PAPER_FRESH_FLAT_LENGTH_M)),
            },
        })
    }
}

/// The angle x load grid as given by the user.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridInput {
    /// Angles `MIN:STEP:MAX` in degrees.
    pub angles_deg: Option<String>,
    /// Loads (N).
    pub loads_n: Option<Vec<f64>>,
}

/// Solver choice as given by the user.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverInput {
    /// `cg` (default) or `qp` (clarabel).
    #[serde(default, with = "solver_name", skip_serializing_if = "Option::is_none")]
    pub kind: Option<SolverKind>,
    /// clarabel settings.
    #[serde(default)]
    pub qp: QpSettings,
    /// CG settings.
    #[serde(default)]
    pub cg: CgSettings,
}

/// A sweep configuration file (TOML). Unknown keys are errors.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepConfig {
    /// `[geometry]`.
    #[serde(default)]
    pub geometry: GeometryInput,
    /// `[sweep]`: angles and loads.
    #[serde(default)]
    pub sweep: GridInput,
    /// `[solver]`.
    #[serde(default)]
    pub solver: SolverInput,
    /// `[case]` and `[case.mesh]`: the adaptive box and the mesh rule.
    #[serde(default)]
    pub case: CaseSettings,
}

impl SweepConfig {
    /// The built-in `paper` preset: the paper's wheel (R 0.5 m, fresh flat 92.7 mm, crown
    /// 0.3 m, steel), alpha from -10 to +10 deg by 0.1 deg, 25 loads from 10 to 250 kN by
    /// 10 kN (5025 cases), the default (fine) mesh rule and the CG solver.
    pub fn paper() -> Self {
        SweepConfig {
            sweep: GridInput {
                angles_deg: Some("-10:0.1:10".into()),
                loads_n: Some((1..=25).map(|k| k as f64 * 10e3).collect()),
            },
            ..SweepConfig::default()
        }
    }

    /// The default mesh rule depends on the solver: the fine rule ([`MeshSettings::default`])
    /// for cg, the coarse one ([`MeshSettings::coarse`]) for the dense qp solve, whose memory
    /// grows as the square of the cell count. A mesh rule the user changed is kept.
    pub fn use_the_solvers_mesh_rule(&mut self) {
        if self.solver.kind == Some(SolverKind::Qp) && self.case.mesh == MeshSettings::default() {
            self.case.mesh = MeshSettings::coarse();
        }
    }

    /// Read a TOML file; unknown keys and type errors name the key and line.
    pub fn from_file(path: &Path) -> Result<Self, ContactError> {
        let text =
            std::fs::read_to_string(path).map_err(|e| ContactError::io("reading", path, e))?;
        toml::from_str(&text).map_err(|e| ContactError::Config {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    }
}

/// The configuration as a TOML file a user can edit and pass back with `--config`: the
/// geometry with every default filled in, and every setting with its value.
pub fn render_toml(config: &SweepConfig) -> Result<String, ContactError> {
    let g = config.geometry.resolve()?;
    let mut full = config.clone();
    let (flat, length, depth) = match &g.surface {
        WheelSurface::Round => (Some(FlatKind::None), None, None),
        WheelSurface::FreshFlat { length_m } => (Some(FlatKind::Fresh), Some(*length_m), None),
        WheelSurface::RoundedFlat { length_m, depth_m } => {
            (Some(FlatKind::Rounded), Some(*length_m), Some(*depth_m))
        }
        WheelSurface::Profile { .. } => (None, None, None),
    };
    full.geometry = GeometryInput {
        wheel_radius_m: Some(g.wheel_radius_m),
        flat,
        flat_length_m: length,
        flat_depth_m: depth,
        profile_csv: config.geometry.profile_csv.clone(),
        rail_crown_radius_m: Some(g.rail_crown_radius_m),
        wheel_transverse_radius_m: Some(g.wheel_transverse_radius_m),
        young_pa: Some(g.wheel_material.young_pa),
        poisson: Some(g.wheel_material.poisson),
        rail_young_pa: Some(g.rail_material.young_pa),
        rail_poisson: Some(g.rail_material.poisson),
    };
    if full.solver.kind.is_none() {
        full.solver.kind = Some(SolverKind::Cg);
    }
    let body = toml::to_string_pretty(&full)
        .map_err(|e| ContactError::invalid("config", e.to_string()))?;
    Ok(format!(
        "# contact-precompute sweep configuration (SI units; `_deg` keys in degrees).\n\
         # [geometry] wheel_radius_m; flat = none | fresh | rounded, or profile_csv = \"FILE\"\n\
         #   (angle_rad,radius_deviation_m); flat_length_m (chord of a fresh flat, arc of a rounded\n\
         #   one); flat_depth_m (rounded flat); rail_crown_radius_m; wheel_transverse_radius_m\n\
         #   (inf: a cylindrical tread); young_pa, poisson (the wheel, and the rail unless\n\
         #   rail_young_pa, rail_poisson are given).\n\
         # [sweep] angles_deg = \"MIN:STEP:MAX\", loads_n = [N, ...] increasing.\n\
         # [solver] kind = qp (clarabel) | cg; [solver.qp] tolerance, max_iter, threads, max_cells;\n\
         #   [solver.cg] tolerance, max_iter, max_cells (2^22 cells: about 0.8 GB a case),\n\
         #   preconditioner = fourier (default) | none | fourier_padded.\n\
         # [case] max_enlargements, max_remesh, contact_threshold;\n\
         # [case.mesh] cells_across (narrowest patch dimension), edge_cells_across (the same for a\n\
         #   patch holding a flat's sharp edge), cells_along (longest dimension, at least), max_aspect,\n\
         #   margin, cell_size_m = [dx, dy].\n\
         # Use: contact-precompute sweep --config THIS.toml --out table.rmct\n\n{body}"
    ))
}

/// Parse `MIN:STEP:MAX` (degrees) into angles in radians, min + k step for k = 0..=n.
pub fn parse_angles_deg(spec: &str) -> Result<Vec<f64>, ContactError> {
    let bad = |why: &str| {
        ContactError::invalid(
            "--angles-deg",
            format!("'{spec}': {why}; expected MIN:STEP:MAX in degrees, e.g. -10:0.5:10"),
        )
    };
    let parts: Vec<f64> = spec
        .split(':')
        .map(|s| s.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad("not three numbers"))?;
    let (min, step, max) = match parts[..] {
        [min, step, max] => (min, step, max),
        [single] => (single, 1.0, single),
        _ => return Err(bad("not three numbers")),
    };
    if !(min.is_finite() && max.is_finite() && step.is_finite() && step > 0.0) || max < min {
        return Err(bad("need STEP > 0 and MAX >= MIN"));
    }
    let n = ((max - min) / step).round();
    if ((min + n * step) - max).abs() > 1e-9 * step.max(1.0) {
        return Err(bad("MAX is not MIN plus a whole number of STEPs"));
    }
    if n > 1e6 {
        return Err(bad("more than a million angles"));
    }
    if min <= -180.0 || max > 180.0 {
        return Err(bad(
            "angles must lie in (-180, 180] degrees (a table's angles are in (-pi, pi])",
        ));
    }
    Ok((0..=n as usize)
        .map(|k| (min + k as f64 * step).to_radians())
        .collect())
}

/// Check a load list: finite, > 0, strictly increasing.
pub fn check_loads(loads: &[f64]) -> Result<(), ContactError> {
    if loads.is_empty() {
        return Err(ContactError::invalid(
            "--loads-n",
            "no loads given; e.g. --loads-n 10000,50000,100000",
        ));
    }
    if let Some(l) = loads.iter().find(|l| !(**l > 0.0 && l.is_finite())) {
        return Err(ContactError::invalid(
            "--loads-n",
            format!("load {l} N; every load must be > 0"),
        ));
    }
    if loads.len() > 100_000 {
        return Err(ContactError::invalid(
            "--loads-n",
            format!("{} loads; at most 100 000", loads.len()),
        ));
    }
    if loads.windows(2).any(|w| !(w[1] > w[0])) {
        return Err(ContactError::invalid(
            "--loads-n",
            "loads must be strictly increasing",
        ));
    }
    Ok(())
}

/// Parse a solver name.
pub fn parse_solver(name: &str) -> Result<SolverKind, ContactError> {
    solver_by_name(name)
        .ok_or_else(|| ContactError::invalid("--solver", format!("'{name}'; allowed qp or cg")))
}

/// The solver called `name` (`qp` or `cg`), if any.
fn solver_by_name(name: &str) -> Option<SolverKind> {
    [SolverKind::Qp, SolverKind::Cg]
        .into_iter()
        .find(|k| k.name() == name)
}

/// `[solver] kind` in a configuration file: the CLI names `cg` and `qp` (the table header's
/// [`SolverKind`] keeps its own serde names).
mod solver_name {
    use super::SolverKind;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(kind: &Option<SolverKind>, s: S) -> Result<S::Ok, S::Error> {
        match kind {
            Some(k) => s.serialize_str(k.name()),
            None => s.serialize_none(),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<SolverKind>, D::Error> {
        let name = Option::<String>::deserialize(d)?;
        name.map(|n| {
            super::solver_by_name(&n)
                .ok_or_else(|| serde::de::Error::custom(format!("solver '{n}'; allowed qp or cg")))
        })
        .transpose()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers_geometry() {
        assert_eq!(
            GeometryInput::default().resolve().unwrap(),
            Geometry::paper()
        );
    }

    #[test]
    fn rounded_flat_depth_defaults_to_the_fresh_flat_depth() {
        let g = GeometryInput {
            flat: Some(FlatKind::Rounded),
            ..Default::default()
        }
        .resolve()
        .unwrap();
        match g.surface {
            WheelSurface::RoundedFlat { length_m, depth_m } => {
                assert_eq!(length_m, 0.15);
                // Series of the exact chord depth: l^2/8R + l^4/128R^3 + O(l^6/R^5).
                let (l, r) = (0.0927f64, 0.5f64);
                let series = l * l / (8.0 * r) + l.powi(4) / (128.0 * r.powi(3));
                assert!((depth_m - series).abs() < 1e-7, "{depth_m} vs {series}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn angle_ranges_parse_exactly_and_bad_ones_name_the_flag() {
        let a = parse_angles_deg("-10:0.5:10").unwrap();
        assert_eq!(a.len(), 41);
        assert_eq!(a[20], 0.0);
        assert!((a[40] - 10f64.to_radians()).abs() < 1e-15);
        assert_eq!(
            parse_angles_deg("0:90:180").unwrap()[2],
            std::f64::consts::PI
        );
        for bad in [
            "-10:0.3:10",
            "1:0:2",
            "a:b:c",
            "5:1:1",
            "-180:180:180",
            "-180",
        ] {
            let e = parse_angles_deg(bad).unwrap_err().to_string();
            assert!(e.contains("--angles-deg"), "{e}");
        }
    }

    #[test]
    fn unknown_toml_keys_are_errors_that_name_the_key() {
        let e = toml::from_str::<SweepConfig>("[geometry]\nwheel_radius = 0.5\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("wheel_radius"), "{e}");
    }

    #[test]
    fn flags_override_the_config() {
        let file = GeometryInput {
            wheel_radius_m: Some(0.46),
            poisson: Some(0.28),
            ..Default::default()
        };
        let flags = GeometryInput {
            wheel_radius_m: Some(0.45),
            ..Default::default()
        };
        let g = file.overridden_by(&flags);
        assert_eq!(g.wheel_radius_m, Some(0.45));
        assert_eq!(g.poisson, Some(0.28));
    }

    #[test]
    fn the_qp_solver_defaults_to_the_coarse_mesh_and_keeps_a_users_rule() {
        let mut c = SweepConfig::paper();
        c.use_the_solvers_mesh_rule();
        assert_eq!(
            c.case.mesh,
            MeshSettings::default(),
            "cg keeps the fine rule"
        );
        c.solver.kind = Some(SolverKind::Qp);
        c.use_the_solvers_mesh_rule();
        assert_eq!(c.case.mesh, MeshSettings::coarse());
        let mut c = SweepConfig::paper();
        c.solver.kind = Some(SolverKind::Qp);
        c.case.mesh.cells_across = 20;
        c.use_the_solvers_mesh_rule();
        assert_eq!(c.case.mesh.cells_across, 20);
        assert_eq!(c.case.mesh.cells_along, MeshSettings::default().cells_along);
    }
}
