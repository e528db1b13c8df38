//! Closed-form Hertz contact of two non-conformal bodies with an elliptical patch.
//!
//! Johnson, *Contact Mechanics* (1985) §4.2(b), eqs. (3.63)–(3.64), (4.39): with relative
//! curvatures A <= B (A along the major axis a), e = sqrt(1 - b^2/a^2), and
//! p(x, y) = p0 sqrt(1 - x^2/a^2 - y^2/b^2),
//!
//! ```text
//! A = p0 b / (E* e^2 a^2) (K(e) - E(e))
//! B = p0 b / (E* e^2 a^2) ((a/b)^2 E(e) - K(e))
//! delta = p0 b K(e) / E*,          F = (2/3) pi a b p0
//! ```
//!
//! so B/A fixes e, then a^3 = 3 F (K - E) / (2 pi A E* e^2) and everything follows.

use crate::elliptic::{ellip_k, k_minus_e_over_e2};
use crate::error::ContactError;
use std::f64::consts::PI;
use tables::Geometry;

/// The data of a Hertz problem: the relative curvatures and the contact modulus.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HertzContact {
    /// Relative curvature along x (rolling direction), A = (1/R1x + 1/R2x) / 2 (1/m).
    pub curvature_x: f64,
    /// Relative curvature along y (transverse), B = (1/R1y + 1/R2y) / 2 (1/m).
    pub curvature_y: f64,
    /// Combined modulus E*, 1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2 (Pa).
    pub effective_modulus: f64,
}

/// The closed-form solution at one load.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct HertzSolution {
    /// Semi-axis along x (m).
    pub semi_axis_x_m: f64,
    /// Semi-axis along y (m).
    pub semi_axis_y_m: f64,
    /// Peak pressure p0 (Pa).
    pub max_pressure_pa: f64,
    /// Approach of distant points delta (m).
    pub approach_m: f64,
    /// k_H in F = k_H delta^1.5 (N/m^1.5).
    pub hertz_constant: f64,
}

impl HertzContact {
    /// Hertz data of a round wheel on the rail: wheel radius R along x (the rail is straight
    /// along x), the wheel transverse radius and the rail crown radius along y.
    pub fn for_round_wheel(geometry: &Geometry) -> Self {
        HertzContact {
            curvature_x: 0.5 / geometry.wheel_radius_m,
            curvature_y: 0.5
                * (1.0 / geometry.wheel_transverse_radius_m + 1.0 / geometry.rail_crown_radius_m),
            effective_modulus: geometry.effective_modulus(),
        }
    }

    /// Solve for the patch, pressure and approach under the normal load `load_n` (N).
    pub fn solve(&self, load_n: f64) -> Result<HertzSolution, ContactError> {
        let (a_c, b_c) = (self.curvature_x, self.curvature_y);
        if !(a_c > 0.0 && b_c > 0.0 && a_c.is_finite() && b_c.is_finite()) {
            return Err(ContactError::invalid(
                "Hertz curvatures",
                format!("A = {a_c}, B = {b_c} 1/m; both bodies' summed curvatures must be positive and finite"),
            ));
        }
        if !(load_n > 0.0 && load_n.is_finite()) {
            return Err(ContactError::invalid(
                "--load-n",
                format!("{load_n} N; the load must be > 0"),
            ));
        }
        // Work with A <= B so that a (along the A direction) is the major semi-axis.
        let swapped = a_c > b_c;
        let (small, large) = if swapped { (b_c, a_c) } else { (a_c, b_c) };
        let e = eccentricity_for_ratio(large / small);
        let km_e = k_minus_e_over_e2(e); // (K - E) / e^2
        let k = ellip_k(e);
        let e_star = self.effective_modulus;
        let major = (3.0 * load_n * km_e / (2.0 * PI * small * e_star)).cbrt();
        let minor = major * (1.0 - e * e).sqrt();
        let p0 = 3.0 * load_n / (2.0 * PI * major * minor);
        let delta = p0 * minor * k / e_star;
        let (ax, ay) = if swapped {
            (minor, major)
        } else {
            (major, minor)
        };
        Ok(HertzSolution {
            semi_axis_x_m: ax,
            semi_axis_y_m: ay,
            max_pressure_pa: p0,
            approach_m: delta,
            hertz_constant: load_n / delta.powf(1.5),
        })
    }

    /// k_H in F = k_H delta^1.5 (N/m^1.5); independent of the load.
    pub fn hertz_constant(&self) -> Result<f64, ContactError> {
        Ok(self.solve(1.0)?.hertz_constant)
    }
}

/// B/A as a function of e: ((a/b)^2 E - K) / (K - E), rewritten without cancellation as
/// (K - (K - E)/e^2) / ((1 - e^2) (K - E)/e^2).
fn curvature_ratio(e: f64) -> f64 {
    let km_e = k_minus_e_over_e2(e);
    (ellip_k(e) - km_e) / ((1.0 - e * e) * km_e)
}

/// Solve curvature_ratio(e) = ratio (>= 1) for e in [0, 1) by bisection (the ratio is
/// monotone increasing in e).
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

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere(radius: f64, e_star: f64) -> HertzContact {
        HertzContact {
            curvature_x: 0.5 / radius,
            curvature_y: 0.5 / radius,
            effective_modulus: e_star,
        }
    }

    #[test]
    fn sphere_on_flat_matches_circular_hertz() {
        // Johnson eq. (4.22)-(4.23): a = (3FR/4E*)^(1/3), delta = a^2/R, p0 = 3F/(2 pi a^2).
        let (r, e_star, f) = (0.02, 1.1e11, 500.0);
        let s = sphere(r, e_star).solve(f).unwrap();
        let a = (3.0 * f * r / (4.0 * e_star)).cbrt();
        assert!((s.semi_axis_x_m / a - 1.0).abs() < 1e-12);
        assert!((s.semi_axis_y_m / a - 1.0).abs() < 1e-12);
        assert!((s.approach_m / (a * a / r) - 1.0).abs() < 1e-12);
        assert!((s.max_pressure_pa / (3.0 * f / (2.0 * PI * a * a)) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn elliptical_solution_satisfies_johnson_equations() {
        let c = HertzContact {
            curvature_x: 1.0,
            curvature_y: 1.0 / 0.6,
            effective_modulus: 210e9 / (2.0 * (1.0 - 0.09)),
        };
        let s = c.solve(1e5).unwrap();
        let (a, b) = (s.semi_axis_x_m, s.semi_axis_y_m);
        assert!(a > b, "the major axis lies along the smaller curvature");
        let e = (1.0 - b * b / (a * a)).sqrt();
        let pre = s.max_pressure_pa * b / (c.effective_modulus * a * a);
        let k = ellip_k(e);
        let km_e = k_minus_e_over_e2(e);
        let ee = k - e * e * km_e;
        assert!((pre * km_e / c.curvature_x - 1.0).abs() < 1e-10);
        assert!((pre * ((a * a / (b * b)) * ee - k) / (e * e) / c.curvature_y - 1.0).abs() < 1e-8);
        assert!((2.0 / 3.0 * PI * a * b * s.max_pressure_pa / 1e5 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn swapping_curvatures_swaps_axes() {
        let c = HertzContact {
            curvature_x: 2.0,
            curvature_y: 0.7,
            effective_modulus: 1e11,
        };
        let d = HertzContact {
            curvature_x: 0.7,
            curvature_y: 2.0,
            effective_modulus: 1e11,
        };
        let (s, t) = (c.solve(1e4).unwrap(), d.solve(1e4).unwrap());
        assert!((s.semi_axis_x_m - t.semi_axis_y_m).abs() < 1e-15);
        assert!((s.approach_m - t.approach_m).abs() < 1e-18);
    }

    #[test]
    fn force_scales_with_approach_to_the_power_three_halves() {
        let c = HertzContact::for_round_wheel(&Geometry::paper());
        let s1 = c.solve(1e4).unwrap();
        let s2 = c.solve(2e5).unwrap();
        assert!((s1.hertz_constant / s2.hertz_constant - 1.0).abs() < 1e-12);
    }
}
