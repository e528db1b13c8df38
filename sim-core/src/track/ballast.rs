//! The ballast: a Winkler foundation under every sleeper, linear through the sleeper modes,
//! with optional nonlinear behaviour as external correction forces (the paper's section 2.1:
//! nonlinearities "as external forces as a function of sleeper displacements", after its
//! Ref. \[6\]; section 2.5: "a similar procedure can be adopted ... for the ballast").
//!
//! The foundation has modulus k_w (N/m²) and damping c_w (N s/m²) **per unit length of
//! sleeper**, along the whole sleeper (Table 1 lists K_b = 67.8 MN/m² and C_b = 25.4 kN s/m²
//! "per rail seat"; their units are per length, and we apply them along the full 2.36 m, i.e.
//! 160 MN/m and 59.9 kN s/m per sleeper). The linear foundation is inside the sleeper modes:
//! k_w enters the Winkler-beam frequencies and, because it is uniform, c_w is exactly modal,
//! 2 xi_n omega_n = c_w / (rho A) for mass-normalised modes (the modal code's business).
//!
//! Sign convention: u(y) is the sleeper's vertical displacement (z-up) at the sleeper
//! coordinate y in [-L_s/2, L_s/2] (y = 0 on the track centre line, y > 0 to the left). The
//! ballast pressure p (N/m) is **compressive-positive**: it pushes the sleeper up. The linear
//! law is p_lin = -k_w u - c_w u_dot.
//!
//! Nonlinear laws ([`BallastLaw`]) replace p_lin by
//! * tension-less: p = max(0, -k_w u - c_w u_dot): no force once the sleeper lifts off;
//! * voided (gap g >= 0 between the sleeper and the ballast):
//!   p = max(0, k_w (-u - g) - c_w u_dot): the ballast only pushes once u < -g.
//!
//! As for the tension-less railpad, the clamp acts on the total (spring + dashpot) pressure,
//! which keeps p continuous in (u, u_dot); see [`crate::track::railpad`]. The model adds the
//! **correction** c = p - p_lin, projected on the sleeper modes with a quadrature rule
//! ([`Quadrature`]): f_n = sum_j w_j c(u(y_j), u_dot(y_j)) psi_n(y_j).

use serde::{Deserialize, Serialize};

use crate::numeric::quadrature::gauss_legendre;
use crate::SimError;

/// Ballast pressure law under one sleeper.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BallastLaw {
    /// p = -k_w u - c_w u_dot (exactly what the sleeper modes contain; correction 0).
    Linear,
    /// p = max(0, -k_w u - c_w u_dot).
    TensionLess,
    /// p = max(0, k_w (-u - g) - c_w u_dot) with the gap g = `gap_m` >= 0.
    Voided {
        /// Gap g between the unloaded sleeper and the ballast (m).
        gap_m: f64,
    },
}

impl BallastLaw {
    /// True for the linear law (the model can skip the sleeper's correction).
    pub fn is_linear(self) -> bool {
        matches!(self, BallastLaw::Linear)
    }

    /// Unclamped pressure and the gap of the law.
    fn raw(self, k: f64, c: f64, u: f64, u_dot: f64) -> f64 {
        let gap = match self {
            BallastLaw::Voided { gap_m } => gap_m,
            _ => 0.0,
        };
        k * (-u - gap) - c * u_dot
    }

    /// Ballast pressure p (N/m, compressive-positive, pushing the sleeper up) for the
    /// foundation modulus `k` (N/m²) and damping `c` (N s/m²), at displacement `u` (m, z-up)
    /// and velocity `u_dot` (m/s).
    pub fn pressure(self, k: f64, c: f64, u: f64, u_dot: f64) -> f64 {
        let p = self.raw(k, c, u, u_dot);
        match self {
            BallastLaw::Linear => p,
            _ => p.max(0.0),
        }
    }

    /// Correction pressure p - p_lin (N/m, pushing the sleeper up) that the model adds to
    /// the linear foundation already in the sleeper modes.
    pub fn correction(self, k: f64, c: f64, u: f64, u_dot: f64) -> f64 {
        match self {
            BallastLaw::Linear => 0.0,
            _ => self.pressure(k, c, u, u_dot) - (-k * u - c * u_dot),
        }
    }

    /// d(correction)/du (N/m²): 0 where the ballast pushes, +k where it has let go (the
    /// correction then cancels the linear -k u); for the static Newton solve.
    pub fn correction_stiffness(self, k: f64, c: f64, u: f64, u_dot: f64) -> f64 {
        match self {
            BallastLaw::Linear => 0.0,
            _ if self.raw(k, c, u, u_dot) > 0.0 => 0.0,
            _ => k,
        }
    }
}

/// One voided sleeper: its number and the gap under it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VoidedSleeper {
    /// Sleeper number s, 1-based as in the paper (s = 1 is the sleeper at the smallest x).
    /// Required.
    pub sleeper: usize,
    /// Gap between the sleeper and the ballast (m), 0 <= g < 0.1 [default: 1e-3].
    #[serde(default = "default_gap")]
    pub gap_m: f64,
}

fn default_gap() -> f64 {
    1e-3
}

/// Ballast settings (scenario table `[ballast]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BallastSettings {
    /// Winkler modulus k_w per unit sleeper length (N/m²) [default: 67.8e6, Table 1].
    pub stiffness_n_per_m2: f64,
    /// Damping c_w per unit sleeper length (N s/m²) [default: 25.4e3, Table 1].
    pub damping_n_s_per_m2: f64,
    /// Tension-less ballast under every sleeper that is not voided [default: false].
    pub tension_less: bool,
    /// Voided sleepers (each also tension-less) [default: none].
    pub voided_sleepers: Vec<VoidedSleeper>,
    /// Equal segments of the sleeper for the correction quadrature [default: 8]. The
    /// correction has a kink where the ballast lets go, so several short segments beat one
    /// high-order rule.
    pub quadrature_segments: usize,
    /// Gauss–Legendre points per segment, 1..=16 [default: 4: exact to degree 7 per segment].
    pub quadrature_points: usize,
}

impl Default for BallastSettings {
    fn default() -> Self {
        BallastSettings {
            stiffness_n_per_m2: 67.8e6,
            damping_n_s_per_m2: 25.4e3,
            tension_less: false,
            voided_sleepers: Vec::new(),
            quadrature_segments: 8,
            quadrature_points: 4,
        }
    }
}

impl BallastSettings {
    /// Check every field that does not depend on the track (see [`Ballast::new`] for the
    /// sleeper numbers).
    pub fn validate(&self) -> Result<(), SimError> {
        let k = self.stiffness_n_per_m2;
        if !(k > 0.0 && k.is_finite()) {
            return Err(SimError::invalid(
                "ballast.stiffness_n_per_m2",
                format!("{k}; must be positive and finite (Table 1: 67.8e6)"),
            ));
        }
        let c = self.damping_n_s_per_m2;
        if !(c >= 0.0 && c.is_finite()) {
            return Err(SimError::invalid(
                "ballast.damping_n_s_per_m2",
                format!("{c}; must be >= 0 and finite (Table 1: 25.4e3)"),
            ));
        }
        if !(1..=10_000).contains(&self.quadrature_segments) {
            return Err(SimError::invalid(
                "ballast.quadrature_segments",
                format!("{}; allowed 1..=10000", self.quadrature_segments),
            ));
        }
        if !(1..=MAX_GAUSS_POINTS).contains(&self.quadrature_points) {
            return Err(SimError::invalid(
                "ballast.quadrature_points",
                format!("{}; allowed 1..={MAX_GAUSS_POINTS}", self.quadrature_points),
            ));
        }
        self.voided_sleepers
            .iter()
            .enumerate()
            .try_for_each(check_void)
    }

    /// Check the voided sleepers' numbers against the track: 1..=`sleeper_count`, no repeats.
    pub fn validate_sleepers(&self, sleeper_count: usize) -> Result<(), SimError> {
        let mut seen = vec![false; sleeper_count];
        for (i, v) in self.voided_sleepers.iter().enumerate() {
            let key = format!("ballast.voided_sleepers[{i}].sleeper");
            if !(1..=sleeper_count).contains(&v.sleeper) {
                return Err(SimError::invalid(
                    key,
                    format!(
                        "{}; the track has {sleeper_count} sleepers (allowed 1..={sleeper_count})",
                        v.sleeper
                    ),
                ));
            }
            if std::mem::replace(&mut seen[v.sleeper - 1], true) {
                return Err(SimError::invalid(
                    key,
                    format!("sleeper {} is listed twice", v.sleeper),
                ));
            }
        }
        Ok(())
    }
}

fn check_void((i, v): (usize, &VoidedSleeper)) -> Result<(), SimError> {
    if !(v.gap_m >= 0.0 && v.gap_m < 0.1) {
        return Err(SimError::invalid(
            format!("ballast.voided_sleepers[{i}].gap_m"),
            format!("{} m; allowed 0 <= gap < 0.1 m (metres, not mm)", v.gap_m),
        ));
    }
    Ok(())
}

/// Largest number of Gauss–Legendre points per segment.
pub const MAX_GAUSS_POINTS: usize = 16;

/// A quadrature rule along the sleeper: points y_j (m) and weights w_j (m).
#[derive(Clone, Debug, PartialEq)]
pub struct Quadrature {
    points: Vec<f64>,
    weights: Vec<f64>,
    degree: usize,
}

impl Quadrature {
    /// Composite Gauss–Legendre rule on [a, b]: `segments` equal segments, `order` points on
    /// each; exact for polynomials of degree 2 order - 1 (on each segment).
    pub fn composite_gauss(a: f64, b: f64, segments: usize, order: usize) -> Self {
        assert!(b > a && segments >= 1 && (1..=MAX_GAUSS_POINTS).contains(&order));
        let (x, w) = gauss_legendre(order);
        let h = (b - a) / segments as f64;
        let mut points = Vec::with_capacity(segments * order);
        let mut weights = Vec::with_capacity(segments * order);
        for s in 0..segments {
            let mid = a + (s as f64 + 0.5) * h;
            points.extend(x.iter().map(|xi| mid + 0.5 * h * xi));
            weights.extend(w.iter().map(|wi| 0.5 * h * wi));
        }
        Quadrature {
            points,
            weights,
            degree: 2 * order - 1,
        }
    }

    /// Points y_j (m), increasing.
    pub fn points(&self) -> &[f64] {
        &self.points
    }

    /// Weights w_j (m), summing to the length.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True if there are no points (never, for a rule built by this module).
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Highest polynomial degree integrated exactly.
    pub fn degree(&self) -> usize {
        self.degree
    }

    /// sum_j w_j f(y_j).
    pub fn integrate(&self, f: impl Fn(f64) -> f64) -> f64 {
        self.points
            .iter()
            .zip(&self.weights)
            .map(|(&y, &w)| w * f(y))
            .sum()
    }
}

/// The ballast of a whole track, checked: per-sleeper laws and the quadrature rule.
#[derive(Clone, Debug, PartialEq)]
pub struct Ballast {
    stiffness: f64,
    damping: f64,
    laws: Vec<BallastLaw>,
    nonlinear: Vec<usize>,
    quadrature: Quadrature,
}

impl Ballast {
    /// Build the ballast of a track of `sleeper_count` sleepers of length `sleeper_length_m`
    /// (the quadrature spans y in [-L_s/2, L_s/2]).
    pub fn new(
        settings: &BallastSettings,
        sleeper_count: usize,
        sleeper_length_m: f64,
    ) -> Result<Self, SimError> {
        settings.validate()?;
        settings.validate_sleepers(sleeper_count)?;
        if !(sleeper_length_m > 0.0 && sleeper_length_m.is_finite()) {
            return Err(SimError::invalid(
                "sleeper length",
                format!("{sleeper_length_m} m; must be positive and finite"),
            ));
        }
        let base = if settings.tension_less {
            BallastLaw::TensionLess
        } else {
            BallastLaw::Linear
        };
        let mut laws = vec![base; sleeper_count];
        for v in &settings.voided_sleepers {
            laws[v.sleeper - 1] = BallastLaw::Voided { gap_m: v.gap_m };
        }
        let nonlinear = (0..sleeper_count)
            .filter(|&s| !laws[s].is_linear())
            .collect();
        let half = 0.5 * sleeper_length_m;
        Ok(Ballast {
            stiffness: settings.stiffness_n_per_m2,
            damping: settings.damping_n_s_per_m2,
            laws,
            nonlinear,
            quadrature: Quadrature::composite_gauss(
                -half,
                half,
                settings.quadrature_segments,
                settings.quadrature_points,
            ),
        })
    }

    /// Winkler modulus k_w (N/m²).
    pub fn stiffness_n_per_m2(&self) -> f64 {
        self.stiffness
    }

    /// Damping c_w (N s/m²).
    pub fn damping_n_s_per_m2(&self) -> f64 {
        self.damping
    }

    /// The law under sleeper `index` (0-based: index = s - 1).
    pub fn law(&self, index: usize) -> BallastLaw {
        self.laws[index]
    }

    /// 0-based indices of the sleepers whose law is not linear (those needing corrections).
    pub fn nonlinear_sleepers(&self) -> &[usize] {
        &self.nonlinear
    }

    /// The quadrature rule along every sleeper.
    pub fn quadrature(&self) -> &Quadrature {
        &self.quadrature
    }

    /// Correction pressure (N/m, pushing up) under sleeper `index` at (u, u_dot).
    pub fn correction(&self, index: usize, u: f64, u_dot: f64) -> f64 {
        self.laws[index].correction(self.stiffness, self.damping, u, u_dot)
    }

    /// Modal correction forces of sleeper `index`: f_n = sum_j w_j c(u_j, u_dot_j) psi_n(y_j),
    /// given u_j and u_dot_j at the quadrature points and the mode shapes `shapes`
    /// (point-major: `shapes[j * out.len() + n]` = psi_n(y_j)). Overwrites `out`.
    pub fn modal_correction(
        &self,
        index: usize,
        u: &[f64],
        u_dot: &[f64],
        shapes: &[f64],
        out: &mut [f64],
    ) {
        let modes = out.len();
        debug_assert_eq!(u.len(), self.quadrature.len());
        debug_assert_eq!(shapes.len(), modes * self.quadrature.len());
        out.fill(0.0);
        for (j, &w) in self.quadrature.weights.iter().enumerate() {
            let c = w * self.correction(index, u[j], u_dot[j]);
            if c != 0.0 {
                let psi = &shapes[j * modes..(j + 1) * modes];
                out.iter_mut().zip(psi).for_each(|(o, p)| *o += c * p);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const K: f64 = 67.8e6;
    const C: f64 = 25.4e3;

    #[test]
    fn linear_law_needs_no_correction() {
        for &(u, v) in &[(-1e-3, 0.0), (2e-3, -0.1), (0.0, 0.3)] {
            assert_eq!(BallastLaw::Linear.correction(K, C, u, v), 0.0);
            assert_eq!(BallastLaw::Linear.pressure(K, C, u, v), -K * u - C * v);
        }
    }

    #[test]
    fn tension_less_correction_cancels_the_linear_force_when_lifted() {
        let law = BallastLaw::TensionLess;
        // Lifted and not falling back faster than k u / c: no ballast force at all.
        for &(u, v) in &[(1e-4, 0.0), (1e-3, 0.05), (1e-3, -1.0)] {
            let lin = BallastLaw::Linear.pressure(K, C, u, v);
            assert_eq!(law.pressure(K, C, u, v), 0.0);
            assert!((law.correction(K, C, u, v) + lin).abs() <= 1e-12 * lin.abs());
            assert_eq!(law.correction_stiffness(K, C, u, v), K);
        }
        // Pressed down: identical to the linear ballast.
        assert_eq!(law.correction(K, C, -1e-3, 0.0), 0.0);
        assert_eq!(law.correction_stiffness(K, C, -1e-3, 0.0), 0.0);
        // The clamp acts on the total: a sleeper rising fast lets go before u = 0.
        assert_eq!(law.pressure(K, C, -1e-6, 0.1), 0.0);
    }

    #[test]
    fn voided_sleeper_rests_on_ballast_only_below_the_gap() {
        let g = 2e-3;
        let law = BallastLaw::Voided { gap_m: g };
        // In the gap: no force, the correction removes the linear support k|u|.
        for &u in &[-1.9e-3, -1e-3, -1e-5, 5e-4] {
            assert_eq!(law.pressure(K, C, u, 0.0), 0.0);
            assert!((law.correction(K, C, u, 0.0) - K * u).abs() < 1e-6);
        }
        // Below the gap: the linear force shifted by the gap, correction -k g.
        for &u in &[-2.1e-3, -3e-3, -1e-2] {
            assert!((law.pressure(K, C, u, 0.0) - K * (-u - g)).abs() < 1e-6);
            assert!((law.correction(K, C, u, 0.0) + K * g).abs() < 1e-6);
            assert_eq!(law.correction_stiffness(K, C, u, 0.0), 0.0);
        }
        // Continuous through u = -g.
        let jump = law.pressure(K, C, -g - 1e-12, 0.0) - law.pressure(K, C, -g + 1e-12, 0.0);
        assert!(jump.abs() < 1e-3);
    }

    #[test]
    fn correction_stiffness_matches_finite_differences() {
        let h = 1e-9;
        for law in [BallastLaw::TensionLess, BallastLaw::Voided { gap_m: 1e-3 }] {
            for &(u, v) in &[(-2e-3, 0.0), (-5e-4, 0.0), (1e-3, 0.01), (-3e-3, 0.02)] {
                let fd =
                    (law.correction(K, C, u + h, v) - law.correction(K, C, u - h, v)) / (2.0 * h);
                let k = law.correction_stiffness(K, C, u, v);
                assert!((fd - k).abs() < 1e-5 * K, "{law:?} u {u}: {fd} vs {k}");
            }
        }
    }

    #[test]
    fn quadrature_integrates_polynomials_exactly_to_its_degree() {
        let (a, b) = (-1.18, 1.18);
        for segments in [1, 2, 3, 8] {
            for order in 1..=MAX_GAUSS_POINTS {
                let q = Quadrature::composite_gauss(a, b, segments, order);
                assert_eq!(q.len(), segments * order);
                assert_eq!(q.degree(), 2 * order - 1);
                for p in 0..=q.degree() {
                    let f = |y: f64| (y - 0.3).powi(p as i32);
                    let exact = ((b - 0.3f64).powi(p as i32 + 1) - (a - 0.3f64).powi(p as i32 + 1))
                        / (p as f64 + 1.0);
                    let got = q.integrate(f);
                    assert!(
                        (got - exact).abs() < 1e-13 * exact.abs().max(1.0),
                        "{segments}x{order} degree {p}: {got} vs {exact}"
                    );
                }
            }
        }
        // One degree more is not exact on a single segment (the rule's degree is tight).
        let q = Quadrature::composite_gauss(-1.0, 1.0, 1, 2);
        assert!((q.integrate(|y| y.powi(4)) - 0.4).abs() > 1e-3);
    }

    #[test]
    fn voided_sleepers_are_numbered_from_one_and_checked() {
        let settings = BallastSettings {
            tension_less: true,
            voided_sleepers: vec![VoidedSleeper {
                sleeper: 26,
                gap_m: 1.5e-3,
            }],
            ..BallastSettings::default()
        };
        let b = Ballast::new(&settings, 51, 2.36).unwrap();
        assert_eq!(b.law(25), BallastLaw::Voided { gap_m: 1.5e-3 });
        assert_eq!(b.law(0), BallastLaw::TensionLess);
        assert_eq!(b.nonlinear_sleepers().len(), 51);
        let lin = Ballast::new(&BallastSettings::default(), 51, 2.36).unwrap();
        assert!(lin.nonlinear_sleepers().is_empty());
        for (s, gap) in [(0, 1e-3), (52, 1e-3), (3, -1e-3), (3, 2.0), (3, f64::NAN)] {
            let bad = BallastSettings {
                voided_sleepers: vec![VoidedSleeper {
                    sleeper: s,
                    gap_m: gap,
                }],
                ..BallastSettings::default()
            };
            let err = Ballast::new(&bad, 51, 2.36).expect_err("accepted");
            assert!(
                err.to_string().contains("ballast.voided_sleepers[0]"),
                "{err}"
            );
        }
        let twice = BallastSettings {
            voided_sleepers: vec![
                VoidedSleeper {
                    sleeper: 3,
                    gap_m: 1e-3,
                },
                VoidedSleeper {
                    sleeper: 3,
                    gap_m: 2e-3,
                },
            ],
            ..BallastSettings::default()
        };
        assert!(Ballast::new(&twice, 51, 2.36).is_err());
    }

    #[test]
    fn modal_correction_is_the_quadrature_of_the_correction_times_the_shapes() {
        // Rigid-body shapes of a 2.36 m sleeper: psi_0 = 1, psi_1 = y. A voided sleeper pushed
        // down uniformly below its gap gets the correction -k g along its whole length.
        let g = 1e-3;
        let settings = BallastSettings {
            voided_sleepers: vec![VoidedSleeper {
                sleeper: 1,
                gap_m: g,
            }],
            ..BallastSettings::default()
        };
        let b = Ballast::new(&settings, 5, 2.36).unwrap();
        let q = b.quadrature();
        let n = q.len();
        let shapes: Vec<f64> = q.points().iter().flat_map(|&y| [1.0, y]).collect();
        let u = vec![-3e-3; n];
        let v = vec![0.0; n];
        let mut f = [0.0; 2];
        b.modal_correction(0, &u, &v, &shapes, &mut f);
        assert!((f[0] + K * g * 2.36).abs() < 1e-6 * K * g);
        assert!(f[1].abs() < 1e-9 * K * g);
        // A linear sleeper gets nothing.
        b.modal_correction(1, &u, &v, &shapes, &mut f);
        assert_eq!(f, [0.0, 0.0]);
    }
}
