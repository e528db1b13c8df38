//! Analytic modes of a free-free Euler–Bernoulli sleeper on a Winkler foundation (the ballast;
//! paper section 2.1, eqs. 1, 3–4).
//!
//! # Model
//! EI u'''' + k_w u + c_w u̇ + ρA ü = f, free ends (u'' = u''' = 0 at y = ±L/2), y measured from
//! the sleeper centre (rail seats at y = ±d_r). A uniform foundation adds k_w/ρA to every ω²
//! without changing the free-free Euler shapes (substitute u = φ_n: EI φ_n'''' + k_w φ_n =
//! (EI β_n⁴ + k_w) φ_n, and the boundary conditions do not involve k_w): with the roots of
//! cos βL cosh βL = 1,
//!
//! ```text
//! ω_n² = (EI β_n⁴ + k_w) / (ρA),        rigid bounce and rocking:  ω² = k_w / (ρA).
//! ```
//!
//! A foundation damping c_w distributed like k_w is mass-proportional (c_w = (c_w/ρA)·ρA), so it
//! is exactly modal: 2 ξ_n ω_n = c_w / (ρA) for every mode.
//!
//! Shapes (h = L/2, ĉ = cosh βy / cosh βh, ŝ = sinh βy / cosh βh, overflow-free):
//! symmetric u = cos βh ĉ + cos βy with βh + atan(tanh βh) = kπ; antisymmetric
//! u = cos βh ŝ + sin βy with βh − atan(tanh βh) = kπ (k = 1, 2, …); these phase functions
//! have derivative h (1 ± sech²/(1 + tanh²)) > 0, so each bracket ((k − ½)π, kπ), (kπ, (k + ½)π)
//! holds exactly one root. Modes are mass-normalised, ∫ ρA u² dy = 1; index 0 is bounce
//! (the paper's n = −1), 1 rocking (n = 0), then elastic ascending; every mode is signed so
//! u(−L/2) > 0.
//!
//! # Ballast interpretation (Table 1)
//! The paper lists "ballast stiffness per rail seat 67.8 MN/m²" and "damping per rail seat
//! 25.4 kN s/m²". The unit N/m² is a stiffness per metre of sleeper, so it is taken as the
//! Winkler modulus k_w = 67.8e6 N/m² (and c_w = 25.4e3 N s/m²) along the whole 2.36 m sleeper:
//! 160 MN/m and 60 kN s/m per sleeper in total.
//!
//! # Default number of modes
//! [`DEFAULT_SLEEPER_ELASTIC_MODES`] = 5 elastic modes (plus bounce and rocking), the 5th at
//! 2.28 kHz. The 6th (3.18 kHz) and the 7th (4.23 kHz) are what set an explicit integrator's
//! step: on the benchmark (100 km/h, rounded flat) 7 modes need 2.1 times the right-hand sides
//! of 5 while the impact peak moves by 1.3e-4 of it. For receptances up to 3 kHz (paper
//! section 4) ask for 7 (`--sleeper-modes 7` or `track.sleeper_modes`), so that the modes left
//! out act on the rail seats only quasi-statically; higher ones (≥ 5.4 kHz) do not matter
//! below 3 kHz, where an Euler model of the sleeper is anyway no longer accurate.

use std::f64::consts::PI;

use crate::track::beam::BeamSection;
use crate::track::mode_table::ModeShapes;
use crate::track::rail_modes::{c_hat, s_hat_over_alpha, sech_squared};
use crate::SimError;
use railmodal_numeric::brent_root;

/// Elastic sleeper modes used unless told otherwise (module docs: up to ~2.3 kHz).
pub const DEFAULT_SLEEPER_ELASTIC_MODES: usize = 5;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Bounce,
    Rocking,
    Symmetric,
    Antisymmetric,
}

#[derive(Clone, Copy, Debug)]
struct Shape {
    kind: Kind,
    beta: f64,
    /// Overall amplitude (normalisation and sign).
    amp: f64,
    /// cos βh, the hyperbolic coefficient.
    a: f64,
}

impl Shape {
    /// (u, du/dy) at y.
    fn eval(&self, y: f64, h: f64) -> (f64, f64) {
        let (b, s) = (self.beta, self.amp);
        match self.kind {
            Kind::Bounce => (s, 0.0),
            Kind::Rocking => (s * y, s),
            Kind::Symmetric => {
                let u = self.a * c_hat(b, y, h) + (b * y).cos();
                let du = self.a * b * b * s_hat_over_alpha(b, y, h) - b * (b * y).sin();
                (s * u, s * du)
            }
            Kind::Antisymmetric => {
                let u = self.a * b * s_hat_over_alpha(b, y, h) + (b * y).sin();
                let du = self.a * b * c_hat(b, y, h) + b * (b * y).cos();
                (s * u, s * du)
            }
        }
    }
}

impl Shape {
    /// d²u/dy² at y (the bending moment over EI).
    fn curvature(&self, y: f64, h: f64) -> f64 {
        let (b, s) = (self.beta, self.amp);
        match self.kind {
            Kind::Bounce | Kind::Rocking => 0.0,
            Kind::Symmetric => s * b * b * (self.a * c_hat(b, y, h) - (b * y).cos()),
            Kind::Antisymmetric => {
                s * b * b * (self.a * b * s_hat_over_alpha(b, y, h) - (b * y).sin())
            }
        }
    }
}

/// Root βh of elastic free-free Euler mode j ≥ 1 (odd j symmetric, even j antisymmetric).
fn euler_root(j: usize) -> f64 {
    let k = j.div_ceil(2) as f64;
    if j % 2 == 1 {
        let f = |z: f64| z + z.tanh().atan() - k * PI;
        brent_root(f, (k - 0.5) * PI, k * PI, 1e-15 * k * PI)
    } else {
        let f = |z: f64| z - z.tanh().atan() - k * PI;
        brent_root(f, k * PI, (k + 0.5) * PI, 1e-15 * (k + 0.5) * PI)
    }
}

/// ∫_{−h}^{h} u² dy of the unnormalised elastic shape (closed form, α = β).
fn shape_square_integral(kind: Kind, beta: f64, a: f64, h: f64) -> f64 {
    let u = beta * h;
    let t = u.tanh() / beta;
    let (sb, cb) = u.sin_cos();
    let s2 = (2.0 * u).sin() / (2.0 * beta);
    let b2 = 2.0 * beta * beta;
    match kind {
        Kind::Symmetric => {
            let cc = h * sech_squared(u) + t;
            let c_cos = 2.0 * (beta * beta * t * cb + beta * sb) / b2;
            a * a * cc + 2.0 * a * c_cos + h + s2
        }
        Kind::Antisymmetric => {
            let ss = t - h * sech_squared(u); // ∫ ŝ² = β² ∫ (ŝ/β)²; βh > 4 here, no cancellation
            let s_sin = 2.0 * (beta * sb - beta * beta * t * cb) / b2;
            a * a * ss + 2.0 * a * s_sin + h - s2
        }
        Kind::Bounce | Kind::Rocking => unreachable!("rigid modes are normalised directly"),
    }
}

/// The modes of a free-free sleeper on a Winkler foundation: bounce, rocking, then
/// `elastic_modes` elastic modes ascending.
#[derive(Clone, Debug)]
pub struct SleeperModes {
    section: BeamSection,
    length: f64,
    foundation_modulus: f64,
    foundation_damping: f64,
    omega: Vec<f64>,
    damping: Vec<f64>,
    zeta: Vec<f64>,
    shapes: Vec<Shape>,
}

impl SleeperModes {
    /// Modes of a sleeper of length `length_m` (m) on a foundation of modulus
    /// `foundation_modulus` k_w (N/m², ≥ 0) and damping `foundation_damping` c_w (N s/m², ≥ 0)
    /// along its whole length (module docs for the paper's values).
    pub fn new(
        section: &BeamSection,
        length_m: f64,
        foundation_modulus: f64,
        foundation_damping: f64,
        elastic_modes: usize,
    ) -> Result<Self, SimError> {
        section.validate("sleeper")?;
        check(length_m, "sleeper length", "m", false)?;
        check(
            foundation_modulus,
            "ballast foundation modulus",
            "N/m^2",
            true,
        )?;
        check(
            foundation_damping,
            "ballast foundation damping",
            "N s/m^2",
            true,
        )?;
        let (ra, ei) = (section.mass_per_length(), section.bending_stiffness());
        let h = 0.5 * length_m;
        let mut shapes = vec![
            Shape {
                kind: Kind::Bounce,
                beta: 0.0,
                amp: 1.0 / (ra * length_m).sqrt(),
                a: 0.0,
            },
            Shape {
                kind: Kind::Rocking,
                beta: 0.0,
                amp: -1.0 / (ra * 2.0 * h * h * h / 3.0).sqrt(),
                a: 0.0,
            },
        ];
        let mut omega2 = vec![foundation_modulus / ra; 2];
        for j in 1..=elastic_modes {
            let beta = euler_root(j) / h;
            let kind = if j % 2 == 1 {
                Kind::Symmetric
            } else {
                Kind::Antisymmetric
            };
            let a = (beta * h).cos();
            let mut shape = Shape {
                kind,
                beta,
                amp: 1.0 / (ra * shape_square_integral(kind, beta, a, h)).sqrt(),
                a,
            };
            if shape.eval(-h, h).0 < 0.0 {
                shape.amp = -shape.amp;
            }
            shapes.push(shape);
            omega2.push((ei * beta.powi(4) + foundation_modulus) / ra);
        }
        let omega: Vec<f64> = omega2.iter().map(|w| w.sqrt()).collect();
        let c = foundation_damping / ra;
        let damping = vec![c; omega.len()];
        let zeta = omega
            .iter()
            .map(|w| if c == 0.0 { 0.0 } else { c / (2.0 * w) })
            .collect();
        Ok(SleeperModes {
            section: section.clone(),
            length: length_m,
            foundation_modulus,
            foundation_damping,
            omega,
            damping,
            zeta,
            shapes,
        })
    }

    /// Number of modes, elastic + 2 rigid.
    pub fn len(&self) -> usize {
        self.omega.len()
    }

    /// Always false: bounce and rocking are always present.
    pub fn is_empty(&self) -> bool {
        self.omega.is_empty()
    }

    /// Sleeper length L (m).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// The cross-section and material.
    pub fn section(&self) -> &BeamSection {
        &self.section
    }

    /// Winkler modulus k_w (N/m²).
    pub fn foundation_modulus(&self) -> f64 {
        self.foundation_modulus
    }

    /// Foundation damping c_w (N s/m²).
    pub fn foundation_damping(&self) -> f64 {
        self.foundation_damping
    }

    /// Natural angular frequencies ω_n (rad/s) on the foundation: bounce, rocking, elastic.
    pub fn angular_frequencies(&self) -> &[f64] {
        &self.omega
    }

    /// Modal damping coefficients 2 ξ_n ω_n = c_w / ρA (1/s) of eq. (4), equal for all modes.
    pub fn damping_coefficients(&self) -> &[f64] {
        &self.damping
    }

    /// Modal damping ratios ξ_n = c_w / (2 ρA ω_n) (infinite for a rigid mode when k_w = 0 and
    /// c_w > 0; use [`Self::damping_coefficients`] in the equations of motion).
    pub fn damping_ratios(&self) -> &[f64] {
        &self.zeta
    }

    /// Displacement u_mode(y) (m per unit modal coordinate), y from the centre, |y| ≤ L/2.
    pub fn displacement(&self, mode: usize, y: f64) -> f64 {
        self.shapes[mode].eval(y, 0.5 * self.length).0
    }

    /// Slope du_mode/dy at y.
    pub fn slope(&self, mode: usize, y: f64) -> f64 {
        self.shapes[mode].eval(y, 0.5 * self.length).1
    }

    /// Curvature d²u_mode/dy² at y: EI times it is the mode's bending moment (sagging
    /// positive with z up; [`crate::track::bending`]).
    pub fn curvature(&self, mode: usize, y: f64) -> f64 {
        self.shapes[mode].curvature(y, 0.5 * self.length)
    }
}

impl ModeShapes for SleeperModes {
    fn mode_count(&self) -> usize {
        self.len()
    }

    fn domain(&self) -> (f64, f64) {
        (-0.5 * self.length, 0.5 * self.length)
    }

    fn value_and_slope(&self, mode: usize, y: f64) -> (f64, f64) {
        self.shapes[mode].eval(y, 0.5 * self.length)
    }
}

fn check(v: f64, what: &str, unit: &str, zero_ok: bool) -> Result<(), SimError> {
    let ok = v.is_finite() && (v > 0.0 || (zero_ok && v == 0.0));
    if ok {
        Ok(())
    } else {
        let allowed = if zero_ok { ">= 0" } else { "> 0" };
        Err(SimError::invalid(
            what,
            format!("{v} {unit}; must be finite and {allowed}"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe;
    use crate::numeric::quadrature::integrate;

    const LEN: f64 = 2.36;
    const KW: f64 = 67.8e6;
    const CW: f64 = 25.4e3;

    fn paper(n: usize) -> SleeperModes {
        SleeperModes::new(&BeamSection::paper_sleeper(), LEN, KW, CW, n).unwrap()
    }

    /// SPEC §7: bounce, rocking and 12 elastic frequencies (the default 7 and beyond) agree with
    /// FE (80 Hermite elements with the consistent Winkler matrix) within 0.1 %; FE values are
    /// Rayleigh–Ritz upper bounds.
    #[test]
    fn frequencies_match_fe() {
        let sl = paper(12);
        let beam = fe::euler_winkler_beam(sl.section(), LEN, 80, KW).unwrap();
        let lam = fe::lowest_eigenvalues(&beam.stiffness, &beam.mass, sl.len(), 1e-13).unwrap();
        let (mut worst, mut worst_default) = (0.0_f64, 0.0_f64);
        for (m, (l, w)) in lam.iter().zip(sl.angular_frequencies()).enumerate() {
            let rel = (l.sqrt() - w) / w;
            assert!(rel > -1e-10, "mode {m}: FE below analytic");
            worst = worst.max(rel.abs());
            if m < 2 + DEFAULT_SLEEPER_ELASTIC_MODES {
                worst_default = worst_default.max(rel.abs());
            }
        }
        eprintln!(
            "sleeper vs FE (80 el.): default modes {worst_default:.3e}, 14 modes {worst:.3e}"
        );
        assert!(worst < 1e-3, "{worst:e}");
    }

    /// The two rigid modes have ω² = k_w/ρA exactly, and every elastic mode
    /// ω² = (EIβ⁴ + k_w)/ρA, so ω² − k_w/ρA is independent of k_w.
    #[test]
    fn rigid_modes_and_foundation_shift_in_closed_form() {
        let s = BeamSection::paper_sleeper();
        let sl = paper(7);
        let w0 = (KW / s.mass_per_length()).sqrt();
        assert_eq!(sl.angular_frequencies()[0], w0);
        assert_eq!(sl.angular_frequencies()[1], w0);
        let free = SleeperModes::new(&s, LEN, 0.0, 0.0, 7).unwrap();
        for m in 2..sl.len() {
            let shift = sl.angular_frequencies()[m].powi(2) - free.angular_frequencies()[m].powi(2);
            assert!((shift - w0 * w0).abs() < 1e-9 * sl.angular_frequencies()[m].powi(2));
        }
        assert_eq!(free.angular_frequencies()[0], 0.0);
        // The paper's sleeper: bounce at about 104 Hz, the 7th elastic mode at about 4.2 kHz.
        assert!((w0 / (2.0 * PI) - 104.4).abs() < 0.5, "{}", w0 / (2.0 * PI));
        let last = sl.angular_frequencies()[8] / (2.0 * PI);
        assert!(last > 4000.0 && last < 4400.0, "{last}");
    }

    /// Mass normalisation ∫ρA u² dy = 1 and orthogonality of distinct modes, by quadrature
    /// (1e-9).
    #[test]
    fn modes_are_mass_orthonormal() {
        let sl = paper(12);
        let ra = sl.section().mass_per_length();
        for a in 0..sl.len() {
            for b in a..sl.len() {
                let p = integrate(
                    |y| ra * sl.displacement(a, y) * sl.displacement(b, y),
                    -0.5 * LEN,
                    0.5 * LEN,
                    40,
                    10,
                );
                let want = if a == b { 1.0 } else { 0.0 };
                assert!((p - want).abs() < 1e-9, "modes {a}, {b}: {p}");
            }
        }
    }

    /// Exact modal damping: 2ξω = c_w/ρA for every mode, and ξ = c_w/(2ρAω).
    #[test]
    fn damping_is_mass_proportional() {
        let sl = paper(7);
        let c = CW / sl.section().mass_per_length();
        for ((d, z), w) in sl
            .damping_coefficients()
            .iter()
            .zip(sl.damping_ratios())
            .zip(sl.angular_frequencies())
        {
            assert!((d - c).abs() < 1e-12 * c);
            assert!((2.0 * z * w - c).abs() < 1e-12 * c);
        }
    }

    /// Shapes agree with FE eigenvectors (80 elements) at the nodes (1e-4 of the maximum), and
    /// are signed positive at y = −L/2.
    #[test]
    fn shapes_match_fe_eigenvectors() {
        let sl = paper(7);
        let beam = fe::euler_winkler_beam(sl.section(), LEN, 80, KW).unwrap();
        let lam = fe::lowest_eigenvalues(&beam.stiffness, &beam.mass, sl.len(), 1e-14).unwrap();
        for (m, l) in lam.iter().enumerate().skip(2) {
            let v = fe::eigenvector(&beam.stiffness, &beam.mass, *l);
            let sign = v[0].signum();
            let (mut err, mut max) = (0.0_f64, 0.0_f64);
            for (i, x) in beam.node_x.iter().enumerate() {
                let u = sl.displacement(m, x - 0.5 * LEN);
                err = err.max((sign * v[2 * i] - u).abs());
                max = max.max(u.abs());
            }
            eprintln!("sleeper mode {m}: shape error {:.2e}", err / max);
            assert!(err < 1e-4 * max, "mode {m}: {err:e} of {max:e}");
            assert!(sl.displacement(m, -0.5 * LEN) > 0.0);
        }
    }

    /// Free ends: the slope of the rigid modes and the end curvature of elastic modes (by a
    /// central difference of the slope, 1e-5 of β² max|u|) vanish.
    #[test]
    fn ends_are_moment_free() {
        let sl = paper(7);
        let h = 0.5 * LEN;
        for m in 2..sl.len() {
            let d = 1e-5;
            let curv = (sl.slope(m, h) - sl.slope(m, h - d)) / d;
            let beta = sl.shapes[m].beta;
            let scale = beta * beta * sl.displacement(m, h).abs();
            assert!(curv.abs() < 1e-4 * scale, "mode {m}: {curv} vs {scale}");
        }
    }

    /// Bad inputs are refused.
    #[test]
    fn refuses_bad_inputs() {
        let s = BeamSection::paper_sleeper();
        assert!(SleeperModes::new(&s, 0.0, KW, CW, 3).is_err());
        assert!(SleeperModes::new(&s, LEN, -1.0, CW, 3).is_err());
        assert!(SleeperModes::new(&s, LEN, KW, f64::NAN, 3).is_err());
    }
}
