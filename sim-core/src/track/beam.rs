//! Beam cross-sections and their materials, with the paper's Table 1 as defaults.

use serde::{Deserialize, Serialize};

use crate::SimError;

/// A uniform beam: material and cross-section. Every field is SI.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeamSection {
    /// Young's modulus E (Pa).
    pub young_pa: f64,
    /// Poisson's ratio nu; the shear modulus is G = E / (2 (1 + nu)).
    pub poisson: f64,
    /// Second moment of area I about the bending axis (m^4).
    pub second_moment_m4: f64,
    /// Cross-sectional area A (m^2).
    pub area_m2: f64,
    /// Timoshenko shear coefficient kappa (only the rail uses it).
    pub shear_coefficient: f64,
    /// Density rho (kg/m^3).
    pub density_kg_m3: f64,
}

impl BeamSection {
    /// The paper's rail (Table 1): E 210 GPa, nu 0.3, I 3.05e-5 m^4, A 7.69e-3 m^2,
    /// kappa 0.32, rho 7700 kg/m^3.
    pub fn paper_rail() -> Self {
        BeamSection {
            young_pa: 210e9,
            poisson: 0.3,
            second_moment_m4: 3.05e-5,
            area_m2: 7.69e-3,
            shear_coefficient: 0.32,
            density_kg_m3: 7700.0,
        }
    }

    /// The paper's sleeper (Table 1): E 64 GPa, nu 0.15, I 1.75e-4 m^4, A 5.138e-2 m^2,
    /// rho 3070 kg/m^3 (kappa 0.83 for a rectangle; unused by the Euler model).
    pub fn paper_sleeper() -> Self {
        BeamSection {
            young_pa: 64e9,
            poisson: 0.15,
            second_moment_m4: 1.75e-4,
            area_m2: 5.138e-2,
            shear_coefficient: 0.83,
            density_kg_m3: 3070.0,
        }
    }

    /// Shear modulus G = E / (2 (1 + nu)) (Pa).
    pub fn shear_modulus_pa(&self) -> f64 {
        self.young_pa / (2.0 * (1.0 + self.poisson))
    }

    /// Mass per unit length rho A (kg/m).
    pub fn mass_per_length(&self) -> f64 {
        self.density_kg_m3 * self.area_m2
    }

    /// Rotary inertia per unit length rho I (kg m).
    pub fn rotary_inertia_per_length(&self) -> f64 {
        self.density_kg_m3 * self.second_moment_m4
    }

    /// Bending stiffness E I (N m^2).
    pub fn bending_stiffness(&self) -> f64 {
        self.young_pa * self.second_moment_m4
    }

    /// Shear stiffness kappa G A (N).
    pub fn shear_stiffness(&self) -> f64 {
        self.shear_coefficient * self.shear_modulus_pa() * self.area_m2
    }

    /// Check every field; `what` names the section in the message (e.g. "rail").
    pub fn validate(&self, what: &str) -> Result<(), SimError> {
        let positive = [
            ("young_pa", self.young_pa),
            ("second_moment_m4", self.second_moment_m4),
            ("area_m2", self.area_m2),
            ("shear_coefficient", self.shear_coefficient),
            ("density_kg_m3", self.density_kg_m3),
        ];
        for (name, v) in positive {
            if !(v > 0.0 && v.is_finite()) {
                return Err(SimError::invalid(
                    format!("{what}.{name}"),
                    format!("{v}; must be positive and finite"),
                ));
            }
        }
        if !(self.poisson > -1.0 && self.poisson < 0.5) {
            return Err(SimError::invalid(
                format!("{what}.poisson"),
                format!("{}; allowed -1 < nu < 0.5", self.poisson),
            ));
        }
        Ok(())
    }
}
