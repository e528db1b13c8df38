//! Assembly of uniform beams into banded stiffness and mass matrices.
//!
//! Nodes i = 0..=n_elements at x_i = i l (l = length / n_elements); DOF 2i is the displacement
//! w_i, DOF 2i + 1 the rotation θ_i. The half-bandwidth is 3.

use crate::fe::element::{self, ElementMatrix};
use crate::numeric::band::SymBandMatrix;
use crate::track::beam::BeamSection;
use crate::SimError;

/// An assembled free-free beam: K and M over the DOFs (w₀, θ₀, w₁, θ₁, …).
#[derive(Clone, Debug)]
pub struct BeamFe {
    /// Stiffness matrix K (N/m, N, N m per DOF pair).
    pub stiffness: SymBandMatrix,
    /// Mass matrix M (kg, kg m, kg m²).
    pub mass: SymBandMatrix,
    /// Node coordinates, x_0 = 0 to x_n = length (m).
    pub node_x: Vec<f64>,
}

impl BeamFe {
    /// Number of DOFs, 2 (n_elements + 1).
    pub fn dofs(&self) -> usize {
        self.stiffness.dim()
    }
}

/// Half-bandwidth of a two-node, two-DOF-per-node beam mesh.
pub const BEAM_HALF_BANDWIDTH: usize = 3;

/// Free-free Timoshenko beam of IIE elements ([`element::timoshenko_stiffness`],
/// [`element::timoshenko_mass`]).
pub fn timoshenko_beam(
    section: &BeamSection,
    length_m: f64,
    n_elements: usize,
) -> Result<BeamFe, SimError> {
    section.validate("fe beam")?;
    let l = element_length(length_m, n_elements)?;
    let ke = element::timoshenko_stiffness(section, l);
    let me = element::timoshenko_mass(section, l);
    Ok(assemble_uniform(length_m, n_elements, &ke, &me))
}

/// Free-free Euler–Bernoulli beam of Hermite elements on a Winkler foundation of modulus
/// `foundation_modulus` (N/m², consistent matrix [`element::winkler_foundation`]; 0 for none).
pub fn euler_winkler_beam(
    section: &BeamSection,
    length_m: f64,
    n_elements: usize,
    foundation_modulus: f64,
) -> Result<BeamFe, SimError> {
    section.validate("fe beam")?;
    if !(foundation_modulus >= 0.0 && foundation_modulus.is_finite()) {
        return Err(SimError::invalid(
            "fe foundation modulus",
            format!("{foundation_modulus}; must be finite and >= 0"),
        ));
    }
    let l = element_length(length_m, n_elements)?;
    let mut ke = element::euler_stiffness(section.bending_stiffness(), l);
    let kw = element::winkler_foundation(foundation_modulus, l);
    for (r, rw) in ke.iter_mut().zip(kw) {
        r.iter_mut().zip(rw).for_each(|(a, b)| *a += b);
    }
    let me = element::euler_mass(section.mass_per_length(), l);
    Ok(assemble_uniform(length_m, n_elements, &ke, &me))
}

fn element_length(length_m: f64, n_elements: usize) -> Result<f64, SimError> {
    if !(length_m > 0.0 && length_m.is_finite()) {
        return Err(SimError::invalid(
            "fe beam length",
            format!("{length_m} m; must be positive and finite"),
        ));
    }
    if n_elements == 0 {
        return Err(SimError::invalid("fe beam elements", "0; need at least 1"));
    }
    Ok(length_m / n_elements as f64)
}

fn assemble_uniform(
    length_m: f64,
    n_elements: usize,
    ke: &ElementMatrix,
    me: &ElementMatrix,
) -> BeamFe {
    let n = 2 * (n_elements + 1);
    let mut k = SymBandMatrix::zeros(n, BEAM_HALF_BANDWIDTH);
    let mut m = SymBandMatrix::zeros(n, BEAM_HALF_BANDWIDTH);
    for e in 0..n_elements {
        let dofs = [2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3];
        k.add_element(&dofs, ke);
        m.add_element(&dofs, me);
    }
    let node_x = (0..=n_elements)
        .map(|i| length_m * i as f64 / n_elements as f64)
        .collect();
    BeamFe {
        stiffness: k,
        mass: m,
        node_x,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The assembled mass carries the beam's total mass ρA L and rotary inertia about the centre
    /// ρA L³/12 + ρI L (Timoshenko) for rigid translation and rotation (1e-12).
    #[test]
    fn assembled_mass_has_the_rigid_body_inertia() {
        let s = BeamSection::paper_rail();
        let len = 3.0;
        let fe = timoshenko_beam(&s, len, 12).unwrap();
        let n = fe.dofs();
        let quad = |v: &[f64]| {
            let mut y = vec![0.0; n];
            fe.mass.mul_vec(v, &mut y);
            v.iter().zip(&y).map(|(a, b)| a * b).sum::<f64>()
        };
        let trans: Vec<f64> = (0..n).map(|d| if d % 2 == 0 { 1.0 } else { 0.0 }).collect();
        let rot: Vec<f64> = (0..n)
            .map(|d| {
                if d % 2 == 0 {
                    fe.node_x[d / 2] - len / 2.0
                } else {
                    1.0
                }
            })
            .collect();
        let ma = s.mass_per_length() * len;
        assert!((quad(&trans) - ma).abs() < 1e-12 * ma);
        let j = ma * len * len / 12.0 + s.rotary_inertia_per_length() * len;
        assert!((quad(&rot) - j).abs() < 1e-12 * j);
    }

    /// Bad inputs are refused with a message.
    #[test]
    fn refuses_bad_mesh() {
        let s = BeamSection::paper_rail();
        assert!(timoshenko_beam(&s, 1.0, 0).is_err());
        assert!(timoshenko_beam(&s, -1.0, 4).is_err());
        assert!(euler_winkler_beam(&s, 1.0, 4, -1.0).is_err());
    }
}
