//! Two-node beam element matrices.
//!
//! Degrees of freedom of every element, in this order: (w₁, θ₁, w₂, θ₂) — the transverse
//! displacement w (m, positive up) and the cross-section rotation θ (rad, positive
//! counter-clockwise, i.e. θ = dw/dx for an Euler beam) at the left node (local x = 0) and at
//! the right node (x = l).

use crate::track::beam::BeamSection;

/// A 4 × 4 element matrix in the DOF order (w₁, θ₁, w₂, θ₂).
pub type ElementMatrix = [[f64; 4]; 4];

/// The shear-flexibility parameter Φ = 12 EI / (κGA l²) of a Timoshenko element of length `l`
/// (Friedman & Kosmatka 1993). Φ → 0 is the Euler–Bernoulli limit.
pub fn shear_parameter(section: &BeamSection, l: f64) -> f64 {
    12.0 * section.bending_stiffness() / (section.shear_stiffness() * l * l)
}

/// Values and x-derivatives of the interdependent-interpolation (IIE) Timoshenko shape functions
/// at local coordinate ξ = x / l ∈ [0, 1] (Friedman & Kosmatka 1993, "An improved two-node
/// Timoshenko beam finite element", Comput. Struct. 47, 473–481): cubic
/// displacement and quadratic rotation interpolations that solve the static homogeneous
/// Timoshenko equations exactly, so the element has constant shear strain and no shear locking.
///
/// Returns `[n_w, dn_w, n_theta, dn_theta]`: `w(x) = Σ n_w[i] q_i`, `θ(x) = Σ n_theta[i] q_i`, and
/// their derivatives d/dx.
pub fn iie_shape_functions(phi: f64, l: f64, xi: f64) -> [[f64; 4]; 4] {
    let c = 1.0 / (1.0 + phi);
    let (x, x2, x3) = (xi, xi * xi, xi * xi * xi);
    let n_w = [
        c * (2.0 * x3 - 3.0 * x2 - phi * x + 1.0 + phi),
        c * l * (x3 - (2.0 + phi / 2.0) * x2 + (1.0 + phi / 2.0) * x),
        -c * (2.0 * x3 - 3.0 * x2 - phi * x),
        c * l * (x3 - (1.0 - phi / 2.0) * x2 - (phi / 2.0) * x),
    ];
    let dn_w = [
        c * (6.0 * x2 - 6.0 * x - phi) / l,
        c * (3.0 * x2 - (4.0 + phi) * x + 1.0 + phi / 2.0),
        -c * (6.0 * x2 - 6.0 * x - phi) / l,
        c * (3.0 * x2 - (2.0 - phi) * x - phi / 2.0),
    ];
    let n_t = [
        c * 6.0 * (x2 - x) / l,
        c * (3.0 * x2 - (4.0 + phi) * x + 1.0 + phi),
        -c * 6.0 * (x2 - x) / l,
        c * (3.0 * x2 - (2.0 - phi) * x),
    ];
    let dn_t = [
        c * 6.0 * (2.0 * x - 1.0) / (l * l),
        c * (6.0 * x - 4.0 - phi) / l,
        -c * 6.0 * (2.0 * x - 1.0) / (l * l),
        c * (6.0 * x - 2.0 + phi) / l,
    ];
    [n_w, dn_w, n_t, dn_t]
}

/// Stiffness matrix of the IIE Timoshenko element (Friedman & Kosmatka 1993; the same matrix as
/// Przemieniecki's 1968 shear-deformable beam element): K = EI / ((1 + Φ) l³) ·
/// [[12, 6l, −12, 6l], [6l, (4+Φ)l², −6l, (2−Φ)l²], [−12, −6l, 12, −6l], [6l, (2−Φ)l², −6l, (4+Φ)l²]].
pub fn timoshenko_stiffness(section: &BeamSection, l: f64) -> ElementMatrix {
    let phi = shear_parameter(section, l);
    let s = section.bending_stiffness() / ((1.0 + phi) * l * l * l);
    let (a, b, c, d) = (12.0, 6.0 * l, (4.0 + phi) * l * l, (2.0 - phi) * l * l);
    scale(
        [[a, b, -a, b], [b, c, -b, d], [-a, -b, a, -b], [b, d, -b, c]],
        s,
    )
}

/// Consistent mass matrix of the IIE Timoshenko element, translational (ρA) plus rotary (ρI)
/// inertia, i.e. ∫ (ρA N_wᵀN_w + ρI N_θᵀN_θ) dx with the shape functions of
/// [`iie_shape_functions`] (closed form of Friedman & Kosmatka 1993; a test checks it against
/// Gauss quadrature of the shape functions).
pub fn timoshenko_mass(section: &BeamSection, l: f64) -> ElementMatrix {
    let p = shear_parameter(section, l);
    let p2 = p * p;
    let ta = section.mass_per_length() * l / (210.0 * (1.0 + p) * (1.0 + p));
    let m1 = 70.0 * p2 + 147.0 * p + 78.0;
    let m2 = (35.0 * p2 + 77.0 * p + 44.0) * l / 4.0;
    let m3 = 35.0 * p2 + 63.0 * p + 27.0;
    let m4 = -(35.0 * p2 + 63.0 * p + 26.0) * l / 4.0;
    let m5 = (7.0 * p2 + 14.0 * p + 8.0) * l * l / 4.0;
    let m6 = -(7.0 * p2 + 14.0 * p + 6.0) * l * l / 4.0;
    let trans = scale(
        [
            [m1, m2, m3, m4],
            [m2, m5, -m4, m6],
            [m3, -m4, m1, -m2],
            [m4, m6, -m2, m5],
        ],
        ta,
    );
    let ri = section.rotary_inertia_per_length() / (30.0 * (1.0 + p) * (1.0 + p) * l);
    let m7 = 36.0;
    let m8 = (3.0 - 15.0 * p) * l;
    let m9 = (10.0 * p2 + 5.0 * p + 4.0) * l * l;
    let m10 = (5.0 * p2 - 5.0 * p - 1.0) * l * l;
    let rot = scale(
        [
            [m7, m8, -m7, m8],
            [m8, m9, -m8, m10],
            [-m7, -m8, m7, -m8],
            [m8, m10, -m8, m9],
        ],
        ri,
    );
    add(trans, rot)
}

/// Stiffness matrix of the Euler–Bernoulli (Hermite cubic) element (Przemieniecki 1968, Theory
/// of Matrix Structural Analysis):
/// K = EI / l³ · [[12, 6l, −12, 6l], [6l, 4l², −6l, 2l²], [−12, −6l, 12, −6l], [6l, 2l², −6l, 4l²]].
pub fn euler_stiffness(bending_stiffness: f64, l: f64) -> ElementMatrix {
    let (a, b, c, d) = (12.0, 6.0 * l, 4.0 * l * l, 2.0 * l * l);
    scale(
        [[a, b, -a, b], [b, c, -b, d], [-a, -b, a, -b], [b, d, -b, c]],
        bending_stiffness / (l * l * l),
    )
}

/// The Hermite-cubic "consistent" matrix q · ∫ NᵀN dx = q l / 420 ·
/// [[156, 22l, 54, −13l], [22l, 4l², 13l, −3l²], [54, 13l, 156, −22l], [−13l, −3l², −22l, 4l²]]
/// (Przemieniecki 1968; Archer 1963), for a quantity q distributed per unit length.
fn hermite_consistent(q: f64, l: f64) -> ElementMatrix {
    let (a, b, c, d, e, f) = (156.0, 22.0 * l, 54.0, 13.0 * l, 4.0 * l * l, 3.0 * l * l);
    scale(
        [[a, b, c, -d], [b, e, d, -f], [c, d, a, -b], [-d, -f, -b, e]],
        q * l / 420.0,
    )
}

/// Consistent mass matrix of the Euler–Bernoulli element with mass per length ρA (no rotary
/// inertia).
pub fn euler_mass(mass_per_length: f64, l: f64) -> ElementMatrix {
    hermite_consistent(mass_per_length, l)
}

/// Consistent Winkler-foundation stiffness of the Euler–Bernoulli element: the foundation
/// pressure k_w w (k_w in N/m per metre of beam, i.e. N/m²) discretised with the element's own
/// Hermite shape functions, k_w ∫ NᵀN dx — the mass matrix with ρA replaced by k_w. The same form
/// with c_w gives the consistent foundation damping.
pub fn winkler_foundation(modulus: f64, l: f64) -> ElementMatrix {
    hermite_consistent(modulus, l)
}

fn scale(mut m: ElementMatrix, s: f64) -> ElementMatrix {
    m.iter_mut().flatten().for_each(|v| *v *= s);
    m
}

fn add(mut a: ElementMatrix, b: ElementMatrix) -> ElementMatrix {
    for (ra, rb) in a.iter_mut().zip(b) {
        for (x, y) in ra.iter_mut().zip(rb) {
            *x += y;
        }
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numeric::quadrature::gauss_legendre;

    /// A thick element (Φ ≈ 0.5 for the paper rail at l = 0.25 m) so the shear terms matter.
    fn thick() -> (BeamSection, f64) {
        (BeamSection::paper_rail(), 0.25)
    }

    /// ∫_0^l f(ξ) dx with a 6-point Gauss rule (exact for degree ≤ 11).
    fn quad(l: f64, f: impl Fn(f64) -> ElementMatrix) -> ElementMatrix {
        let (xs, ws) = gauss_legendre(6);
        let mut out = [[0.0; 4]; 4];
        for (x, w) in xs.iter().zip(&ws) {
            let m = f(0.5 * (1.0 + x));
            out = add(out, scale(m, 0.5 * l * w));
        }
        out
    }

    fn outer(a: &[f64; 4], b: &[f64; 4], s: f64) -> ElementMatrix {
        let mut m = [[0.0; 4]; 4];
        for i in 0..4 {
            for j in 0..4 {
                m[i][j] = s * a[i] * b[j];
            }
        }
        m
    }

    fn assert_close(a: &ElementMatrix, b: &ElementMatrix, rel: f64) {
        let norm = a.iter().flatten().fold(0.0_f64, |m, v| m.max(v.abs()));
        for i in 0..4 {
            for j in 0..4 {
                assert!(
                    (a[i][j] - b[i][j]).abs() <= rel * norm,
                    "({i},{j}): {} vs {}",
                    a[i][j],
                    b[i][j]
                );
            }
        }
    }

    /// The closed-form IIE mass equals ∫ (ρA N_wᵀN_w + ρI N_θᵀN_θ) of the shape functions (1e-13).
    #[test]
    fn timoshenko_mass_is_the_integral_of_the_shape_functions() {
        let (s, l) = thick();
        let phi = shear_parameter(&s, l);
        assert!(
            phi > 0.3,
            "test element should be shear-flexible, phi {phi}"
        );
        let q = quad(l, |xi| {
            let [nw, _, nt, _] = iie_shape_functions(phi, l, xi);
            add(
                outer(&nw, &nw, s.mass_per_length()),
                outer(&nt, &nt, s.rotary_inertia_per_length()),
            )
        });
        assert_close(&timoshenko_mass(&s, l), &q, 1e-13);
    }

    /// The closed-form IIE stiffness equals ∫ (EI θ'ᵀθ' + κGA γᵀγ), γ = w' − θ (1e-13).
    #[test]
    fn timoshenko_stiffness_is_the_integral_of_the_shape_functions() {
        let (s, l) = thick();
        let phi = shear_parameter(&s, l);
        let q = quad(l, |xi| {
            let [_, dw, nt, dt] = iie_shape_functions(phi, l, xi);
            let g = [dw[0] - nt[0], dw[1] - nt[1], dw[2] - nt[2], dw[3] - nt[3]];
            add(
                outer(&dt, &dt, s.bending_stiffness()),
                outer(&g, &g, s.shear_stiffness()),
            )
        });
        assert_close(&timoshenko_stiffness(&s, l), &q, 1e-13);
    }

    /// Shape functions interpolate the nodal DOFs and have constant shear strain.
    #[test]
    fn iie_shape_functions_interpolate_and_have_constant_shear_strain() {
        let (s, l) = thick();
        let phi = shear_parameter(&s, l);
        let [w0, _, t0, _] = iie_shape_functions(phi, l, 0.0);
        let [w1, _, t1, _] = iie_shape_functions(phi, l, 1.0);
        let unit = |i: usize| {
            let mut e = [0.0; 4];
            e[i] = 1.0;
            e
        };
        for (got, want) in [(w0, unit(0)), (t0, unit(1)), (w1, unit(2)), (t1, unit(3))] {
            for k in 0..4 {
                assert!((got[k] - want[k]).abs() < 1e-14);
            }
        }
        let shear = |xi: f64, k: usize| {
            let [_, dw, nt, _] = iie_shape_functions(phi, l, xi);
            dw[k] - nt[k]
        };
        for k in 0..4 {
            assert!((shear(0.1, k) - shear(0.8, k)).abs() < 1e-12);
        }
    }

    /// Rigid motions cost no strain energy: K·(1, 0, 1, 0) = 0 and K·(−l/2, 1, l/2, 1) = 0.
    #[test]
    fn rigid_motions_are_in_the_stiffness_null_space() {
        let (s, l) = thick();
        for k in [timoshenko_stiffness(&s, l), euler_stiffness(2.0, l)] {
            let scale = k[0][0];
            for v in [[1.0, 0.0, 1.0, 0.0], [-l / 2.0, 1.0, l / 2.0, 1.0]] {
                for row in &k {
                    let r: f64 = row.iter().zip(&v).map(|(a, b)| a * b).sum();
                    assert!(r.abs() < 1e-12 * scale);
                }
            }
        }
    }

    /// Total translational mass: (1,0,1,0)ᵀ M (1,0,1,0) = ρA l for both elements (1e-14).
    #[test]
    fn mass_matrices_carry_the_element_mass() {
        let (s, l) = thick();
        let v = [1.0, 0.0, 1.0, 0.0];
        for m in [timoshenko_mass(&s, l), euler_mass(s.mass_per_length(), l)] {
            let total: f64 = (0..4)
                .map(|i| (0..4).map(|j| v[i] * m[i][j] * v[j]).sum::<f64>())
                .sum();
            let want = s.mass_per_length() * l;
            assert!((total - want).abs() < 1e-14 * want);
        }
    }

    /// A cantilever of one IIE element under a tip load P gives the exact Timoshenko tip
    /// deflection P l³/(3EI) + P l/(κGA) (the element is exact for static end loads).
    #[test]
    fn one_element_cantilever_tip_deflection_is_exact() {
        let (s, l) = thick();
        let k = timoshenko_stiffness(&s, l);
        // Clamp node 1: solve the 2x2 system for (w2, θ2) under P at w2.
        let (a, b, c, d) = (k[2][2], k[2][3], k[3][2], k[3][3]);
        let p = 1000.0;
        let w2 = p * d / (a * d - b * c);
        let exact = p * l.powi(3) / (3.0 * s.bending_stiffness()) + p * l / s.shear_stiffness();
        assert!((w2 - exact).abs() < 1e-12 * exact, "{w2} vs {exact}");
    }
}
