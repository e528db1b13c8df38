//! Railpad force laws, eq. (10) of the paper: F_p = k_p chi + c_p chi_dot + h_p(chi, chi_dot).
//!
//! chi is the **compression** of the pad: the sleeper's rail-seat displacement minus the rail's
//! displacement at the sleeper, x = b_s, both measured z-up ([`pad_compression`]); chi > 0 when
//! the rail has moved down towards the sleeper. The force F is **compressive-positive**: F > 0
//! pushes the rail up and the sleeper down (the model applies the signs).
//!
//! Three laws ([`RailpadLaw`]):
//!
//! * `linear`: F = k_p chi + c_p chi_dot (Table 1: k_p = 150 MN/m, c_p = 50 kN s/m).
//! * `tension_less`: F = max(0, k_p chi + c_p chi_dot). The pad transmits no tension. The clamp
//!   acts on the **total** spring + dashpot force, so the law is continuous in (chi, chi_dot),
//!   which is what an adaptive Runge–Kutta error control needs. Two consequences, both confined
//!   to a deflection of c_p |chi_dot| / k_p (c_p / k_p = 0.33 ms with Table 1, so about 3 µm at
//!   10 mm/s): a pad that is opening fast lets go slightly before chi reaches 0, and a pad that
//!   is closing fast starts to push slightly before chi reaches 0. The alternative (the dashpot
//!   acting only while chi > 0) jumps by c_p chi_dot at touch-down.
//! * `curve`: a measured force–deflection curve F_s(chi) given as points (chi_i, F_i), linear
//!   between points and extrapolated linearly with the first and last segments' slopes, plus the
//!   dashpot: F = F_s(chi) + c_p chi_dot, optionally clamped at 0 like `tension_less`. chi is
//!   measured from the assembled, unloaded fastening, so the curve must pass through (0, 0).
//!
//! The tangent stiffness dF/dchi and damping dF/dchi_dot ([`Railpad::tangent_stiffness`],
//! [`Railpad::tangent_damping`]) give the K_p and D_p of the linearised model (eq. (11) ff.)
//! and the Jacobian of the static-equilibrium solve.

use serde::{Deserialize, Serialize};

use crate::SimError;

/// Compression chi of a railpad (m): the sleeper's seat displacement minus the rail's
/// displacement at the sleeper, both z-up. Positive when the pad is squeezed.
pub fn pad_compression(rail_displacement_m: f64, seat_displacement_m: f64) -> f64 {
    seat_displacement_m - rail_displacement_m
}

/// The force–deflection law of the railpads (the same for every pad).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum RailpadLaw {
    /// F = k_p chi + c_p chi_dot. The default (the paper's Table 1 benchmark).
    #[default]
    Linear,
    /// F = max(0, k_p chi + c_p chi_dot): no tension (see the module docs for the dashpot).
    TensionLess,
    /// F = F_s(chi) + c_p chi_dot with F_s piecewise linear through `points`; the settings'
    /// `stiffness_n_per_m` is not used.
    Curve {
        /// Points [chi_m, force_n]: chi strictly increasing, force non-decreasing, passing
        /// through (0, 0) (exactly or by interpolation).
        points: Vec<[f64; 2]>,
        /// Clamp the total force at zero, as in `tension_less` [default: false].
        #[serde(default)]
        tension_less: bool,
    },
}

/// Railpad settings (scenario table `[railpad]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RailpadSettings {
    /// Pad stiffness k_p (N/m) for the `linear` and `tension_less` laws [default: 150e6, Table 1].
    pub stiffness_n_per_m: f64,
    /// Pad damping c_p (N s/m), used by every law [default: 50e3, Table 1].
    pub damping_n_s_per_m: f64,
    /// Force law [default: linear].
    pub law: RailpadLaw,
}

impl Default for RailpadSettings {
    fn default() -> Self {
        RailpadSettings {
            stiffness_n_per_m: 150e6,
            damping_n_s_per_m: 50e3,
            law: RailpadLaw::Linear,
        }
    }
}

impl RailpadSettings {
    /// Check every field; messages name the scenario key and the allowed range.
    pub fn validate(&self) -> Result<(), SimError> {
        let k = self.stiffness_n_per_m;
        if !(k > 0.0 && k.is_finite()) {
            return Err(SimError::invalid(
                "railpad.stiffness_n_per_m",
                format!("{k}; must be positive and finite (Table 1: 150e6)"),
            ));
        }
        let c = self.damping_n_s_per_m;
        if !(c >= 0.0 && c.is_finite()) {
            return Err(SimError::invalid(
                "railpad.damping_n_s_per_m",
                format!("{c}; must be >= 0 and finite (Table 1: 50e3)"),
            ));
        }
        if let RailpadLaw::Curve { points, .. } = &self.law {
            PadCurve::new(points)?;
        }
        Ok(())
    }
}

/// A checked piecewise-linear force–deflection curve with its segment slopes.
#[derive(Clone, Debug, PartialEq)]
struct PadCurve {
    chi: Vec<f64>,
    force: Vec<f64>,
    /// slope[i] of the segment from point i to point i + 1.
    slope: Vec<f64>,
}

impl PadCurve {
    const KEY: &'static str = "railpad.law.curve.points";

    fn new(points: &[[f64; 2]]) -> Result<Self, SimError> {
        if points.len() < 2 {
            return Err(SimError::invalid(
                Self::KEY,
                format!(
                    "{} point(s); give at least 2 [chi_m, force_n] pairs",
                    points.len()
                ),
            ));
        }
        check_points(points)?;
        let chi: Vec<f64> = points.iter().map(|p| p[0]).collect();
        let force: Vec<f64> = points.iter().map(|p| p[1]).collect();
        let slope = chi
            .windows(2)
            .zip(force.windows(2))
            .map(|(x, f)| (f[1] - f[0]) / (x[1] - x[0]))
            .collect();
        let curve = PadCurve { chi, force, slope };
        curve.check_origin()?;
        Ok(curve)
    }

    /// Index of the segment used at `chi` (end segments extend to +-infinity; at a node the
    /// segment to its right).
    fn segment(&self, chi: f64) -> usize {
        let above = self.chi.partition_point(|&c| c <= chi);
        above.saturating_sub(1).min(self.slope.len() - 1)
    }

    /// Spring force F_s(chi) (N) and its slope dF_s/dchi (N/m).
    fn eval(&self, chi: f64) -> (f64, f64) {
        let i = self.segment(chi);
        let s = self.slope[i];
        (self.force[i] + s * (chi - self.chi[i]), s)
    }

    fn check_origin(&self) -> Result<(), SimError> {
        let scale = self.force.iter().fold(0.0f64, |m, f| m.max(f.abs()));
        let f0 = self.eval(0.0).0;
        if f0.abs() > 1e-9 * scale.max(f64::MIN_POSITIVE) {
            return Err(SimError::invalid(
                Self::KEY,
                format!(
                    "the curve gives {f0} N at chi = 0; it must pass through (0, 0) \
                     (chi is measured from the unloaded, assembled fastening)"
                ),
            ));
        }
        Ok(())
    }
}

/// Finite values, strictly increasing chi, non-decreasing force.
fn check_points(points: &[[f64; 2]]) -> Result<(), SimError> {
    for (i, p) in points.iter().enumerate() {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return Err(SimError::invalid(
                PadCurve::KEY,
                format!("point {} is {:?}; values must be finite", i + 1, p),
            ));
        }
    }
    for (i, w) in points.windows(2).enumerate() {
        if !(w[1][0] > w[0][0]) {
            return Err(SimError::invalid(
                PadCurve::KEY,
                format!(
                    "chi {} at point {} does not exceed chi {} at point {}; chi must be \
                     strictly increasing",
                    w[1][0],
                    i + 2,
                    w[0][0],
                    i + 1
                ),
            ));
        }
        if w[1][1] < w[0][1] {
            return Err(SimError::invalid(
                PadCurve::KEY,
                format!(
                    "force falls from {} N to {} N between points {} and {}; a pad's force \
                     must not decrease with compression (negative stiffness)",
                    w[0][1],
                    w[1][1],
                    i + 1,
                    i + 2
                ),
            ));
        }
    }
    Ok(())
}

/// The spring part of a law, ready to evaluate.
#[derive(Clone, Debug, PartialEq)]
enum Spring {
    Linear(f64),
    Curve(PadCurve),
}

/// A checked railpad law, cheap to evaluate (no allocation) in the right-hand side.
#[derive(Clone, Debug, PartialEq)]
pub struct Railpad {
    spring: Spring,
    damping: f64,
    tension_less: bool,
}

impl Railpad {
    /// Whether the law is `"linear"`: F = k_p χ + c_p χ̇ for every compression, tension
    /// included (the exponential integrator and the static correction need it).
    pub fn is_linear(&self) -> bool {
        matches!(self.spring, Spring::Linear(_)) && !self.tension_less
    }

    /// Check `settings` and build the law.
    pub fn new(settings: &RailpadSettings) -> Result<Self, SimError> {
        settings.validate()?;
        let k = settings.stiffness_n_per_m;
        let (spring, tension_less) = match &settings.law {
            RailpadLaw::Linear => (Spring::Linear(k), false),
            RailpadLaw::TensionLess => (Spring::Linear(k), true),
            RailpadLaw::Curve {
                points,
                tension_less,
            } => (Spring::Curve(PadCurve::new(points)?), *tension_less),
        };
        Ok(Railpad {
            spring,
            damping: settings.damping_n_s_per_m,
            tension_less,
        })
    }

    /// Whether the force is clamped at zero in tension (`tension_less`, or a curve with
    /// `tension_less = true`).
    pub fn is_tension_less(&self) -> bool {
        self.tension_less
    }

    /// Spring force and its slope at `chi`.
    fn spring(&self, chi: f64) -> (f64, f64) {
        match &self.spring {
            Spring::Linear(k) => (k * chi, *k),
            Spring::Curve(c) => c.eval(chi),
        }
    }

    /// Unclamped spring + dashpot force and whether the clamp at zero is active.
    fn raw(&self, chi: f64, chi_dot: f64) -> (f64, f64, bool) {
        let (fs, ks) = self.spring(chi);
        let f = fs + self.damping * chi_dot;
        (f, ks, self.tension_less && !(f > 0.0))
    }

    /// Pad force F_p(chi, chi_dot) (N, compressive-positive), eq. (10).
    pub fn force(&self, chi: f64, chi_dot: f64) -> f64 {
        let (f, _, clamped) = self.raw(chi, chi_dot);
        if clamped {
            0.0
        } else {
            f
        }
    }

    /// Tangent stiffness dF/dchi (N/m) at (chi, chi_dot): 0 where the tension-less clamp
    /// holds (including its boundary F = 0); at a curve node, the slope of the segment above.
    pub fn tangent_stiffness(&self, chi: f64, chi_dot: f64) -> f64 {
        let (_, ks, clamped) = self.raw(chi, chi_dot);
        if clamped {
            0.0
        } else {
            ks
        }
    }

    /// Tangent damping dF/dchi_dot (N s/m) at (chi, chi_dot): c_p, or 0 where clamped.
    pub fn tangent_damping(&self, chi: f64, chi_dot: f64) -> f64 {
        let (_, _, clamped) = self.raw(chi, chi_dot);
        if clamped {
            0.0
        } else {
            self.damping
        }
    }

    /// The linear part (k_p, c_p) of eq. (10) about the unloaded pad: the tangent at
    /// chi = 0+, chi_dot = 0 for the spring and c_p for the dashpot.
    pub fn linear_coefficients(&self) -> (f64, f64) {
        (self.spring(0.0).1, self.damping)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Only the `"linear"` law is linear: tension-less and curve laws (even a straight
    /// curve) are not.
    #[test]
    fn only_the_linear_law_is_linear() {
        let with = |law| {
            Railpad::new(&RailpadSettings {
                law,
                ..Default::default()
            })
            .unwrap()
        };
        assert!(with(RailpadLaw::Linear).is_linear());
        assert!(!with(RailpadLaw::TensionLess).is_linear());
        let points = vec![[-1e-3, -1.5e5], [0.0, 0.0], [1e-3, 1.5e5]];
        for tension_less in [false, true] {
            let curve = RailpadLaw::Curve {
                points: points.clone(),
                tension_less,
            };
            assert!(!with(curve).is_linear());
        }
    }
    use serde::de::value::{Error as DeError, MapDeserializer};

    fn pad(law: RailpadLaw) -> Railpad {
        Railpad::new(&RailpadSettings {
            law,
            ..RailpadSettings::default()
        })
        .unwrap()
    }

    fn stiffening_curve() -> RailpadLaw {
        RailpadLaw::Curve {
            points: vec![[-1e-3, -50e3], [0.0, 0.0], [0.5e-3, 40e3], [1.5e-3, 240e3]],
            tension_less: false,
        }
    }

    fn all_laws() -> Vec<Railpad> {
        vec![
            pad(RailpadLaw::Linear),
            pad(RailpadLaw::TensionLess),
            pad(stiffening_curve()),
            pad(RailpadLaw::Curve {
                points: vec![[0.0, 0.0], [1e-3, 100e3], [2e-3, 300e3]],
                tension_less: true,
            }),
        ]
    }

    #[test]
    fn linear_law_is_table_1_spring_and_dashpot() {
        let p = pad(RailpadLaw::Linear);
        let f = p.force(2e-4, -0.01);
        assert!((f - (150e6 * 2e-4 - 50e3 * 0.01)).abs() < 1e-9);
        assert_eq!(p.linear_coefficients(), (150e6, 50e3));
    }

    #[test]
    fn every_law_is_continuous() {
        // Across the tension-less clamp, the curve nodes and the extrapolation boundaries.
        let h = 1e-12;
        for p in all_laws() {
            for k in -300..=300 {
                let chi = k as f64 * 1e-5;
                for &v in &[-0.2, -0.01, 0.0, 0.01, 0.2] {
                    let jump = (p.force(chi + h, v) - p.force(chi - h, v)).abs();
                    assert!(jump < 1e-3, "chi {chi} v {v}: jump {jump} N");
                }
            }
        }
    }

    #[test]
    fn tangents_match_finite_differences_away_from_kinks() {
        let h = 1e-9;
        for p in all_laws() {
            for &(chi, v) in &[(2e-4, 0.0), (1.2e-3, 0.05), (-7e-4, 0.01), (2.5e-3, -0.3)] {
                let fd_k = (p.force(chi + h, v) - p.force(chi - h, v)) / (2.0 * h);
                let fd_c = (p.force(chi, v + 1e-7) - p.force(chi, v - 1e-7)) / 2e-7;
                let k = p.tangent_stiffness(chi, v);
                let c = p.tangent_damping(chi, v);
                assert!((fd_k - k).abs() <= 1e-5 * k.abs().max(1.0), "{fd_k} vs {k}");
                assert!((fd_c - c).abs() <= 1e-5 * c.abs().max(1.0), "{fd_c} vs {c}");
            }
        }
    }

    #[test]
    fn tension_less_pad_vanishes_in_tension_and_is_linear_in_compression() {
        let p = pad(RailpadLaw::TensionLess);
        let lin = pad(RailpadLaw::Linear);
        for k in 1..100 {
            let chi = -(k as f64) * 1e-5;
            assert_eq!(p.force(chi, 0.0), 0.0);
            assert_eq!(p.force(chi, -0.05), 0.0);
            assert_eq!(p.tangent_stiffness(chi, 0.0), 0.0);
            assert_eq!(p.tangent_damping(chi, 0.0), 0.0);
            assert_eq!(p.force(-chi, 0.0), lin.force(-chi, 0.0));
        }
        // The clamp acts on the total force: a fast-opening pad lets go before chi = 0 ...
        assert_eq!(p.force(1e-6, -0.01), 0.0);
        // ... and the force is never tensile.
        assert!(lin.force(1e-6, -0.01) < 0.0);
    }

    #[test]
    fn curve_interpolates_and_extrapolates_with_the_end_slopes() {
        let p = pad(stiffening_curve());
        assert!((p.force(0.25e-3, 0.0) - 20e3).abs() < 1e-6);
        assert!((p.force(1.0e-3, 0.0) - 140e3).abs() < 1e-6);
        // Beyond the last point: slope 200e6 N/m; below the first: 50e6 N/m.
        assert!((p.force(2.5e-3, 0.0) - 440e3).abs() < 1e-6);
        assert!((p.force(-2e-3, 0.0) + 100e3).abs() < 1e-6);
        assert_eq!(p.tangent_stiffness(2.5e-3, 0.0), 200e6);
        // At a node, the segment above.
        assert_eq!(p.tangent_stiffness(0.5e-3, 0.0), 200e6);
        assert!((p.force(1.0e-3, 0.02) - (140e3 + 50e3 * 0.02)).abs() < 1e-6);
    }

    #[test]
    fn bad_curves_are_rejected_with_the_key_name() {
        let bad = [
            vec![[0.0, 0.0]],
            vec![[0.0, 0.0], [0.0, 1.0]],
            vec![[0.0, 0.0], [1e-3, 1e5], [0.5e-3, 2e5]],
            vec![[0.0, 0.0], [1e-3, 1e5], [2e-3, 0.5e5]],
            vec![[0.0, 0.0], [1e-3, f64::NAN]],
            vec![[0.0, 1e3], [1e-3, 1e5]],
            vec![[1e-3, 1e5], [2e-3, 3e5]],
        ];
        for points in bad {
            let s = RailpadSettings {
                law: RailpadLaw::Curve {
                    points: points.clone(),
                    tension_less: false,
                },
                ..RailpadSettings::default()
            };
            let err = s.validate().expect_err(&format!("{points:?} accepted"));
            assert!(
                err.to_string().contains("railpad.law.curve.points"),
                "{err}"
            );
        }
    }

    #[test]
    fn non_physical_coefficients_are_rejected() {
        for (k, c) in [(0.0, 50e3), (-1.0, 50e3), (f64::INFINITY, 0.0), (1e8, -1.0)] {
            let s = RailpadSettings {
                stiffness_n_per_m: k,
                damping_n_s_per_m: c,
                ..RailpadSettings::default()
            };
            assert!(s.validate().is_err(), "k {k} c {c} accepted");
        }
        assert!(RailpadSettings::default().validate().is_ok());
    }

    #[test]
    fn settings_default_missing_keys_and_refuse_unknown_ones() {
        let de = MapDeserializer::<_, DeError>::new(vec![("damping_n_s_per_m", 1e4)].into_iter());
        let s = RailpadSettings::deserialize(de).unwrap();
        assert_eq!(s.damping_n_s_per_m, 1e4);
        assert_eq!(s.stiffness_n_per_m, 150e6);
        let de = MapDeserializer::<_, DeError>::new(vec![("stifness_n_per_m", 1e8)].into_iter());
        assert!(RailpadSettings::deserialize(de).is_err());
    }

    #[test]
    fn compression_is_seat_minus_rail() {
        // Rail pushed 1 mm down onto a fixed sleeper squeezes the pad by 1 mm.
        assert_eq!(pad_compression(-1e-3, 0.0), 1e-3);
        assert_eq!(pad_compression(0.0, -1e-3), -1e-3);
    }
}
