//! Analytic modes of a free-free Rayleigh–Timoshenko beam (the rail, paper section 2.1, eq. 2).
//!
//! # Model
//! Displacement w(x, t) and cross-section rotation ψ(x, t) obey (Timoshenko 1921; Han, Benaroya
//! & Wei 1999, J. Sound Vib. 225, 935–988)
//!
//! ```text
//! ρA ẅ = κGA (w'' − ψ'),          ρI ψ̈ = EI ψ'' + κGA (w' − ψ),
//! ```
//!
//! free at both ends: bending moment EI ψ' = 0 and shear force κGA (w' − ψ) = 0 at x = 0, L.
//! Harmonic solutions e^{sξ} (ξ = x − L/2 from the centre) satisfy
//! s⁴ + ω²(ρI/EI + ρA/κGA) s² + (ρAω²/EI)(ω²/ω_c² − 1) = 0 with the critical frequency
//! ω_c = √(κGA/ρI). Below ω_c the roots are s = ±α (real) and s = ±iβ:
//!
//! ```text
//! β² − α² = ω²(ρI/EI + ρA/κGA),     α²β² = (ρAω²/EI)(1 − ω²/ω_c²).
//! ```
//!
//! The beam is symmetric about its centre, so each mode is symmetric (w even) or antisymmetric
//! (w odd). With p₁ = α² + ρAω²/κGA, p₂ = β² − ρAω²/κGA (both > 0 below ω_c), r₂ = p₂/β and
//! the exponentially scaled functions ĉ(ξ) = cosh αξ / cosh αh, ŝ(ξ) = sinh αξ / cosh αh
//! (h = L/2; they never overflow):
//!
//! ```text
//! symmetric:      w = A ĉ + B cos βξ,      ψ = A p₁ ŝ/α − B r₂ sin βξ,   (A, B) ∝ (p₂ cos βh, p₁)
//! antisymmetric:  w = A α ŝ + B sin βξ,    ψ = A p₁ ĉ + B r₂ cos βξ,     (A, B) ∝ (cos βh / β, 1)
//! ```
//!
//! and the free-end conditions reduce to phase equations, with T = tanh(αh)/α,
//!
//! ```text
//! symmetric:      βh + atan(p₂ β T / p₁) = kπ,        βh ∈ ((k − ½)π, kπ),
//! antisymmetric:  βh − atan(p₁ α² T / (p₂ β)) = kπ,   βh ∈ (kπ, (k + ½)π),   k = 1, 2, …
//! ```
//!
//! — the free-free characteristic determinant divided by its cosh αh growth, so it stays O(1)
//! for any mode number. The phase changes sign across each bracket (the atan terms lie in
//! (0, π/2)), and it increases monotonically there (checked in the tests for every mode of the
//! paper's rail, and confirmed index by index against FE), so each bracket holds one root; roots
//! are found in β by Brent's method and ω follows from the lower (first-spectrum) branch of the
//! dispersion relation. The brackets interlace, so elastic mode j is symmetric for odd j and
//! antisymmetric for even j. In the Euler–Bernoulli limit the equations reduce to
//! tan βh = ∓tanh βh, i.e. cos βL cosh βL = 1.
//!
//! Modes are mass-normalised, ∫₀ᴸ (ρA φ² + ρI ψ²) dx = 1, with closed-form integrals.
//! Two rigid-body modes come first (the paper's m = −1, 0): translation φ = 1/√(ρAL), ψ = 0,
//! and rotation about the centre φ = −c (x − L/2), ψ = −c. Every mode is signed so φ(0) > 0.
//!
//! # Second spectrum
//! Above ω_c, α becomes imaginary and both wave types oscillate: the "second spectrum" of the
//! Timoshenko beam (Traill-Nash & Collar 1953; Stephen 2006). This module computes only modes
//! below ω_c and refuses (with the number available) a request for more; for the paper's rail
//! (ω_c ≈ 29 100 rad/s ≈ 4.63 kHz) a 32.5 m rail has 174 elastic modes below ω_c, more than the
//! 120 of the paper's study. Use [`elastic_modes_below_critical`] to ask first.

use std::f64::consts::PI;

use crate::beam::BeamSection;
use crate::mode_table::{ModeShapes, ModeTable};
use crate::SimError;
use tables::numeric::brent_root;

/// Elastic rail modes used by the simulator unless told otherwise (the paper's benchmark,
/// section 5: 90 modes per rail).
pub const DEFAULT_RAIL_ELASTIC_MODES: usize = 90;

/// Default grid spacing (m) of the rail's [`ModeTable`]: 3.5 mm keeps the cubic Hermite
/// interpolation error of the 120th elastic mode of the paper's 32.5 m rail below 1e-8 of the
/// mode's amplitude (bound h⁴ max|φ''''| / 384; see [`RailModes::interpolation_error_bound`]).
pub const DEFAULT_TABLE_SPACING_M: f64 = 0.0035;

/// Critical angular frequency ω_c = √(κGA / ρI) (rad/s) above which the free-free Timoshenko
/// beam's characteristic roots change type (the second spectrum).
pub fn critical_angular_frequency(section: &BeamSection) -> f64 {
    (section.shear_stiffness() / section.rotary_inertia_per_length()).sqrt()
}

/// Number of elastic free-free modes of a beam of this section and length with natural
/// frequency below ω_c (the most [`RailModes::new`] can provide).
pub fn elastic_modes_below_critical(
    section: &BeamSection,
    length_m: f64,
) -> Result<usize, SimError> {
    check_inputs(section, length_m)?;
    let c = Coeffs::new(section, length_m);
    let mut j = 1;
    while c.elastic_root(j).is_some() {
        j += 1;
    }
    Ok(j - 1)
}

/// The shape of one mode (internal representation, see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Translation,
    Rotation,
    Symmetric,
    Antisymmetric,
}

#[derive(Clone, Copy, Debug)]
struct Shape {
    kind: Kind,
    alpha: f64,
    beta: f64,
    /// Coefficient A (or the rigid-mode amplitude).
    a: f64,
    /// Coefficient B.
    b: f64,
    p1: f64,
    r2: f64,
}

impl Shape {
    /// (φ, dφ/dx, ψ) at ξ = x − L/2.
    fn eval(&self, xi: f64, h: f64) -> (f64, f64, f64) {
        let (al, be, a, b) = (self.alpha, self.beta, self.a, self.b);
        match self.kind {
            Kind::Translation => (a, 0.0, 0.0),
            Kind::Rotation => (a * xi, a, a),
            Kind::Symmetric => {
                let (c, s) = (c_hat(al, xi, h), s_hat_over_alpha(al, xi, h));
                let (cb, sb) = ((be * xi).cos(), (be * xi).sin());
                (
                    a * c + b * cb,
                    a * al * al * s - b * be * sb,
                    a * self.p1 * s - b * self.r2 * sb,
                )
            }
            Kind::Antisymmetric => {
                let (c, s) = (c_hat(al, xi, h), s_hat_over_alpha(al, xi, h));
                let (cb, sb) = ((be * xi).cos(), (be * xi).sin());
                (
                    a * al * al * s + b * sb,
                    a * al * al * c + b * be * cb,
                    a * self.p1 * c + b * self.r2 * cb,
                )
            }
        }
    }

    /// An upper bound of |d⁴φ/dx⁴| over the beam.
    fn fourth_derivative_bound(&self, h: f64) -> f64 {
        let (al, be) = (self.alpha, self.beta);
        match self.kind {
            Kind::Translation | Kind::Rotation => 0.0,
            // |ĉ| ≤ 1 and |ŝ| ≤ tanh αh = α T.
            Kind::Symmetric => self.a.abs() * al.powi(4) + self.b.abs() * be.powi(4),
            Kind::Antisymmetric => {
                self.a.abs() * al.powi(6) * tanh_over(al, h) + self.b.abs() * be.powi(4)
            }
        }
    }
}

/// The section constants and the dispersion relation.
#[derive(Clone, Copy, Debug)]
struct Coeffs {
    /// ρI / EI (s²).
    ri_ei: f64,
    /// ρA / κGA (s²/m²).
    ra_kga: f64,
    /// ρA / EI (s²/m⁴).
    ra_ei: f64,
    /// Half length h = L/2.
    h: f64,
    /// β at ω = ω_c: β_c² = ω_c² (ρI/EI + ρA/κGA).
    beta_c: f64,
    /// ω_c².
    omega_c2: f64,
}

/// Wave numbers and derived quantities at one frequency of the first spectrum.
#[derive(Clone, Copy, Debug)]
struct Waves {
    alpha: f64,
    p1: f64,
    p2: f64,
    /// T = tanh(αh) / α (h when α = 0).
    t: f64,
}

impl Coeffs {
    fn new(s: &BeamSection, length_m: f64) -> Self {
        let (ei, kga, ra, ri) = (
            s.bending_stiffness(),
            s.shear_stiffness(),
            s.mass_per_length(),
            s.rotary_inertia_per_length(),
        );
        let omega_c2 = kga / ri;
        Coeffs {
            ri_ei: ri / ei,
            ra_kga: ra / kga,
            ra_ei: ra / ei,
            h: 0.5 * length_m,
            beta_c: (omega_c2 * (ri / ei + ra / kga)).sqrt(),
            omega_c2,
        }
    }

    /// ω² on the lower branch of the dispersion relation for wave number β: the smaller root of
    /// (ρAρI/(EIκGA)) ω⁴ − ((ρI/EI + ρA/κGA) β² + ρA/EI) ω² + β⁴ = 0, in cancellation-free form.
    fn omega2(&self, beta: f64) -> f64 {
        let (a, b, c) = (self.ri_ei, self.ra_kga, self.ra_ei);
        let b2 = beta * beta;
        let q = (a + b) * b2 + c;
        let disc = (a - b) * (a - b) * b2 * b2 + 2.0 * (a + b) * c * b2 + c * c;
        2.0 * b2 * b2 / (q + disc.sqrt())
    }

    fn waves(&self, beta: f64) -> Waves {
        let omega2 = self.omega2(beta);
        let alpha2 =
            (self.ra_ei * omega2 * (1.0 - omega2 / self.omega_c2) / (beta * beta)).max(0.0);
        let alpha = alpha2.sqrt();
        let shear = self.ra_kga * omega2;
        Waves {
            alpha,
            p1: alpha2 + shear,
            p2: beta * beta - shear,
            t: tanh_over(alpha, self.h),
        }
    }

    /// The phase function whose zero is elastic mode j (module docs), at wave number β.
    fn phase(&self, j: usize, beta: f64) -> f64 {
        let w = self.waves(beta);
        let k = j.div_ceil(2) as f64;
        if j % 2 == 1 {
            beta * self.h + (w.p2 * beta * w.t).atan2(w.p1) - k * PI
        } else {
            beta * self.h - (w.p1 * w.alpha * w.alpha * w.t).atan2(w.p2 * beta) - k * PI
        }
    }

    /// Wave number β of elastic mode j ≥ 1, or None if its frequency is not below ω_c.
    fn elastic_root(&self, j: usize) -> Option<f64> {
        let k = j.div_ceil(2) as f64;
        let (lo, hi) = if j % 2 == 1 {
            ((k - 0.5) * PI / self.h, k * PI / self.h)
        } else {
            (k * PI / self.h, (k + 0.5) * PI / self.h)
        };
        if lo >= self.beta_c {
            return None;
        }
        let hi = hi.min(self.beta_c);
        let f = |b: f64| self.phase(j, b);
        if f(hi) <= 0.0 {
            return None;
        }
        Some(brent_root(f, lo, hi, 1e-15 * hi.abs()))
    }

    /// The mass-normalised shape of elastic mode j for the root β.
    fn elastic_shape(&self, j: usize, beta: f64, ra: f64, ri: f64) -> Shape {
        let w = self.waves(beta);
        let h = self.h;
        let (cb, r2) = ((beta * h).cos(), w.p2 / beta);
        let symmetric = j % 2 == 1;
        let (kind, a, b) = if symmetric {
            (Kind::Symmetric, w.p2 * cb, w.p1)
        } else {
            (Kind::Antisymmetric, cb / beta, 1.0)
        };
        let ints = Integrals::new(w.alpha, beta, h);
        let (al2, p1) = (w.alpha * w.alpha, w.p1);
        let norm = if symmetric {
            ra * (a * a * ints.cc + 2.0 * a * b * ints.c_cos + b * b * ints.cos2)
                + ri * (a * a * p1 * p1 * ints.ss - 2.0 * a * b * p1 * r2 * ints.s_sin
                    + b * b * r2 * r2 * ints.sin2)
        } else {
            ra * (a * a * al2 * al2 * ints.ss + 2.0 * a * b * al2 * ints.s_sin + b * b * ints.sin2)
                + ri * (a * a * p1 * p1 * ints.cc
                    + 2.0 * a * b * p1 * r2 * ints.c_cos
                    + b * b * r2 * r2 * ints.cos2)
        };
        let s = 1.0 / norm.sqrt();
        let mut shape = Shape {
            kind,
            alpha: w.alpha,
            beta,
            a: a * s,
            b: b * s,
            p1,
            r2,
        };
        if shape.eval(-h, h).0 < 0.0 {
            shape.a = -shape.a;
            shape.b = -shape.b;
        }
        shape
    }
}

/// Integrals over ξ ∈ [−h, h] of the products in the normalisation.
struct Integrals {
    /// ∫ ĉ²
    cc: f64,
    /// ∫ (ŝ/α)²
    ss: f64,
    /// ∫ cos² βξ
    cos2: f64,
    /// ∫ sin² βξ
    sin2: f64,
    /// ∫ ĉ cos βξ
    c_cos: f64,
    /// ∫ (ŝ/α) sin βξ
    s_sin: f64,
}

impl Integrals {
    fn new(alpha: f64, beta: f64, h: f64) -> Self {
        let u = alpha * h;
        let sech2 = sech_squared(u);
        let t = tanh_over(alpha, h);
        let (sb, cb) = (beta * h).sin_cos();
        let s2 = (2.0 * beta * h).sin() / (2.0 * beta);
        let ab = alpha * alpha + beta * beta;
        Integrals {
            cc: h * sech2 + t,
            ss: int_s_over_alpha_squared(alpha, h),
            cos2: h + s2,
            sin2: h - s2,
            c_cos: 2.0 * (alpha * alpha * t * cb + beta * sb) / ab,
            s_sin: 2.0 * (sb - beta * t * cb) / ab,
        }
    }
}

/// ∫_{−h}^{h} (sinh αξ / (α cosh αh))² dξ = (T − h sech² αh)/α², with the series
/// h³ sech²u Σ_{k≥1} 4^k u^{2k−2}/(2k+1)! (u = αh) where the closed form cancels (u < 1).
pub(crate) fn int_s_over_alpha_squared(alpha: f64, h: f64) -> f64 {
    let u = alpha * h;
    if u >= 1.0 {
        (tanh_over(alpha, h) - h * sech_squared(u)) / (alpha * alpha)
    } else {
        let (mut term, mut sum, mut k) = (4.0 / 6.0, 0.0_f64, 1.0);
        while term > 1e-18 * sum.max(1e-300) {
            sum += term;
            term *= 4.0 * u * u / ((2.0 * k + 2.0) * (2.0 * k + 3.0));
            k += 1.0;
        }
        h * h * h * sech_squared(u) * sum
    }
}

/// sech² u, overflow-free.
pub(crate) fn sech_squared(u: f64) -> f64 {
    let e = (-2.0 * u.abs()).exp();
    4.0 * e / ((1.0 + e) * (1.0 + e))
}

/// tanh(α h) / α, with the limit h at α = 0.
pub(crate) fn tanh_over(alpha: f64, h: f64) -> f64 {
    if alpha == 0.0 {
        h
    } else {
        (alpha * h).tanh() / alpha
    }
}

/// ĉ(ξ) = cosh αξ / cosh αh for |ξ| ≤ h, overflow-free.
pub(crate) fn c_hat(alpha: f64, xi: f64, h: f64) -> f64 {
    let z = xi.abs();
    ((alpha * (z - h)).exp() + (-alpha * (z + h)).exp()) / (1.0 + (-2.0 * alpha * h).exp())
}

/// ŝ(ξ)/α = sinh αξ / (α cosh αh) for |ξ| ≤ h (ξ at α = 0), overflow- and cancellation-free.
pub(crate) fn s_hat_over_alpha(alpha: f64, xi: f64, h: f64) -> f64 {
    if alpha == 0.0 {
        return xi;
    }
    let z = alpha * xi.abs();
    let den = 1.0 + (-2.0 * alpha * h).exp();
    let s = if z < 0.5 {
        2.0 * (-alpha * h).exp() * z.sinh() / den
    } else {
        ((alpha * (xi.abs() - h)).exp() - (-alpha * (xi.abs() + h)).exp()) / den
    };
    xi.signum() * s / alpha
}

fn check_inputs(section: &BeamSection, length_m: f64) -> Result<(), SimError> {
    section.validate("rail")?;
    if !(length_m > 0.0 && length_m.is_finite()) {
        return Err(SimError::invalid(
            "rail length",
            format!("{length_m} m; must be positive and finite"),
        ));
    }
    Ok(())
}

/// The modes of a free-free Rayleigh–Timoshenko rail: 2 rigid-body modes then `elastic_modes`
/// elastic ones in ascending frequency. Index 0 is the translation (the paper's m = −1), 1 the
/// rotation about the centre (m = 0), 2 + j − 1 the j-th elastic mode (m = j).
#[derive(Clone, Debug)]
pub struct RailModes {
    section: BeamSection,
    length: f64,
    omega: Vec<f64>,
    shapes: Vec<Shape>,
}

impl RailModes {
    /// Compute the modes of a rail of `length_m` (m). Fails on invalid inputs and when
    /// `elastic_modes` exceeds the number of modes below ω_c (the message says how many there
    /// are and what to change).
    pub fn new(
        section: &BeamSection,
        length_m: f64,
        elastic_modes: usize,
    ) -> Result<Self, SimError> {
        check_inputs(section, length_m)?;
        let c = Coeffs::new(section, length_m);
        let (ra, ri) = (
            section.mass_per_length(),
            section.rotary_inertia_per_length(),
        );
        let h = 0.5 * length_m;
        let mut omega = vec![0.0, 0.0];
        let mut shapes = vec![
            rigid(Kind::Translation, 1.0 / (ra * length_m).sqrt()),
            rigid(
                Kind::Rotation,
                -1.0 / (ra * 2.0 * h * h * h / 3.0 + ri * length_m).sqrt(),
            ),
        ];
        for j in 1..=elastic_modes {
            let beta = c
                .elastic_root(j)
                .ok_or_else(|| too_many_modes(section, length_m, elastic_modes, j - 1))?;
            omega.push(c.omega2(beta).sqrt());
            shapes.push(c.elastic_shape(j, beta, ra, ri));
        }
        Ok(RailModes {
            section: section.clone(),
            length: length_m,
            omega,
            shapes,
        })
    }

    /// Number of modes, elastic + 2 rigid.
    pub fn len(&self) -> usize {
        self.omega.len()
    }

    /// Always false: the two rigid-body modes are always present.
    pub fn is_empty(&self) -> bool {
        self.omega.is_empty()
    }

    /// Number of elastic modes.
    pub fn elastic_len(&self) -> usize {
        self.omega.len() - 2
    }

    /// Rail length L (m).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// The cross-section and material.
    pub fn section(&self) -> &BeamSection {
        &self.section
    }

    /// Natural angular frequencies λ_m (rad/s): index 0 translation (0), 1 rotation (0), then
    /// the elastic modes ascending.
    pub fn angular_frequencies(&self) -> &[f64] {
        &self.omega
    }

    /// The modal damping coefficients 2 ζ λ_m of eq. (6) for one damping ratio ζ for every mode
    /// (zero for the rigid modes, whose λ is 0).
    pub fn damping_coefficients(&self, zeta: f64) -> Vec<f64> {
        self.omega.iter().map(|w| 2.0 * zeta * w).collect()
    }

    /// Displacement φ_mode(x) (m per unit modal coordinate), 0 ≤ x ≤ L.
    pub fn displacement(&self, mode: usize, x: f64) -> f64 {
        self.eval(mode, x).0
    }

    /// Slope dφ_mode/dx at x.
    pub fn slope(&self, mode: usize, x: f64) -> f64 {
        self.eval(mode, x).1
    }

    /// Cross-section rotation ψ_mode(x) (differs from the slope by the shear strain).
    pub fn rotation(&self, mode: usize, x: f64) -> f64 {
        self.eval(mode, x).2
    }

    fn eval(&self, mode: usize, x: f64) -> (f64, f64, f64) {
        let h = 0.5 * self.length;
        self.shapes[mode].eval(x - h, h)
    }

    /// Upper bound of the cubic Hermite interpolation error of mode `mode` on a grid of spacing
    /// `spacing_m`: h⁴ max|φ''''| / 384 ([`crate::mode_table::hermite_error_bound`]).
    pub fn interpolation_error_bound(&self, mode: usize, spacing_m: f64) -> f64 {
        let d4 = self.shapes[mode].fourth_derivative_bound(0.5 * self.length);
        crate::mode_table::hermite_error_bound(spacing_m, d4)
    }

    /// Tabulate φ and dφ/dx of all modes on a uniform grid of spacing at most `spacing_m` over
    /// [0, L] (see [`DEFAULT_TABLE_SPACING_M`]).
    pub fn table(&self, spacing_m: f64) -> Result<ModeTable, SimError> {
        ModeTable::from_shapes(self, spacing_m)
    }
}

impl ModeShapes for RailModes {
    fn mode_count(&self) -> usize {
        self.len()
    }

    fn domain(&self) -> (f64, f64) {
        (0.0, self.length)
    }

    fn value_and_slope(&self, mode: usize, x: f64) -> (f64, f64) {
        let (w, dw, _) = self.eval(mode, x);
        (w, dw)
    }
}

fn rigid(kind: Kind, a: f64) -> Shape {
    Shape {
        kind,
        alpha: 0.0,
        beta: 0.0,
        a,
        b: 0.0,
        p1: 0.0,
        r2: 0.0,
    }
}

fn too_many_modes(s: &BeamSection, length_m: f64, asked: usize, available: usize) -> SimError {
    let wc = critical_angular_frequency(s);
    SimError::invalid(
        "rail modes",
        format!(
            "{asked} elastic modes requested but a {length_m} m rail of this section has only \
             {available} below the critical frequency omega_c = sqrt(kappa G A / rho I) = \
             {wc:.0} rad/s ({:.0} Hz); above it the Timoshenko beam's second spectrum starts, \
             which this analytic model does not compute. Use at most {available} rail modes, or a \
             longer rail (the count grows in proportion to the length)",
            wc / (2.0 * PI)
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::{self, quadrature::integrate};

    const L: f64 = 32.5;

    fn paper(n: usize) -> RailModes {
        RailModes::new(&BeamSection::paper_rail(), L, n).unwrap()
    }

    /// ∫₀ᴸ (ρA φ_a φ_b + ρI ψ_a ψ_b) dx by composite Gauss (5 cm panels of 10 points: converged
    /// far below 1e-9 for the modes tested).
    fn mass_product(r: &RailModes, a: usize, b: usize) -> f64 {
        let s = r.section();
        let (ra, ri) = (s.mass_per_length(), s.rotary_inertia_per_length());
        let panels = (r.length() / 0.05).ceil() as usize;
        integrate(
            |x| {
                let (wa, _, pa) = r.eval(a, x);
                let (wb, _, pb) = r.eval(b, x);
                ra * wa * wb + ri * pa * pb
            },
            0.0,
            r.length(),
            panels,
            10,
        )
    }

    /// The FE reference: IIE Timoshenko elements of length `len / n_el`, lowest `count`
    /// eigenvalues ω² (rad²/s²), rigid ones included.
    fn fe_eigenvalues(s: &BeamSection, len: f64, n_el: usize, count: usize) -> Vec<f64> {
        let beam = fe::timoshenko_beam(s, len, n_el).unwrap();
        fe::lowest_eigenvalues(&beam.stiffness, &beam.mass, count, 1e-13).unwrap()
    }

    /// As [`fe_eigenvalues`], as frequencies ω (rad/s).
    fn fe_frequencies(s: &BeamSection, len: f64, n_el: usize, count: usize) -> Vec<f64> {
        let lam = fe_eigenvalues(s, len, n_el, count);
        lam.iter().map(|l| l.max(0.0).sqrt()).collect()
    }

    /// SPEC §7: the first 100 elastic frequencies of the paper's 32.5 m rail agree with a fine
    /// FE model (2600 IIE elements of 12.5 mm, 5202 DOFs) within 0.1 %, and the FE values — a
    /// Rayleigh–Ritz approximation — lie above the exact ones (up to a 1e-7 round-off floor: the
    /// lowest FE eigenvalues of a free-free beam lose digits as K − σM approaches singularity).
    ///
    /// The IIE element's frequencies converge as l² (constant shear strain per element), so a
    /// second mesh of 1300 elements gives the Richardson extrapolation (4λ_{l/2} − λ_l)/3. It
    /// must match every analytic mode below 0.98 ω_c (170 of the 174 below ω_c) within 1e-5,
    /// index by index — no mode missing or spurious —, the last four (up to 29 083 rad/s, where
    /// the FE is not yet in its asymptotic range; see `near_critical_modes_match_very_fine_fe`)
    /// within 1e-3, and the next extrapolated FE eigenvalue must lie above ω_c.
    #[test]
    fn frequencies_match_fine_fe() {
        let s = BeamSection::paper_rail();
        let avail = elastic_modes_below_critical(&s, L).unwrap();
        let rail = paper(avail);
        let w = rail.angular_frequencies();
        let fine = fe_eigenvalues(&s, L, 2600, avail + 3);
        let coarse = fe_eigenvalues(&s, L, 1300, avail + 3);
        let mut worst = 0.0_f64;
        for m in 2..102 {
            let rel = (fine[m].sqrt() - w[m]) / w[m];
            assert!(
                rel > -1e-7,
                "mode {m}: FE {} below analytic {}",
                fine[m].sqrt(),
                w[m]
            );
            worst = worst.max(rel);
        }
        eprintln!("max relative error of 100 rail modes vs FE (2600 el.): {worst:.3e}");
        assert!(worst < 1e-3, "max relative error {worst:e}");
        let extrapolated: Vec<f64> = (0..avail + 3)
            .map(|m| ((4.0 * fine[m] - coarse[m]) / 3.0).max(0.0).sqrt())
            .collect();
        let mut worst_x = 0.0_f64;
        let wc = critical_angular_frequency(&s);
        let mut asymptotic = 0;
        for m in 2..avail + 2 {
            let e = (extrapolated[m] - w[m]).abs() / w[m];
            if w[m] < 0.98 * wc {
                worst_x = worst_x.max(e);
                asymptotic += 1;
            } else {
                assert!(e < 1e-3, "mode {m} (near omega_c): {e:e}");
            }
        }
        eprintln!("max rel. error of {asymptotic} rail modes vs extrapolated FE: {worst_x:.3e}");
        assert!(worst_x < 1e-5, "{worst_x:e}");
        assert!(
            extrapolated[avail + 2] > wc,
            "{} vs {wc}",
            extrapolated[avail + 2]
        );
    }

    /// Every mode below ω_c (174 elastic and the 2 rigid ones) is mass-normalised to 1e-6 by
    /// quadrature.
    #[test]
    fn modes_are_mass_normalised() {
        let avail = elastic_modes_below_critical(&BeamSection::paper_rail(), L).unwrap();
        let rail = paper(avail);
        let mut worst = 0.0_f64;
        for m in 0..rail.len() {
            let n = mass_product(&rail, m, m);
            worst = worst.max((n - 1.0).abs());
        }
        eprintln!(
            "worst normalisation error of {} modes: {worst:.2e}",
            rail.len()
        );
        assert!(worst < 1e-6, "{worst:e}");
    }

    /// Distinct modes are mass-orthogonal (|∫…| < 1e-6), for symmetric/antisymmetric pairs,
    /// same-symmetry pairs, rigid/elastic pairs, low and high modes up to the last below ω_c.
    #[test]
    fn distinct_modes_are_orthogonal() {
        let rail = paper(174);
        let pairs = [
            (0, 1),
            (0, 2),
            (1, 3),
            (2, 3),
            (2, 4),
            (3, 5),
            (0, 60),
            (1, 61),
            (50, 52),
            (51, 53),
            (100, 101),
            (99, 101),
            (120, 121),
            (119, 121),
            (172, 174),
            (173, 175),
            (174, 175),
        ];
        for (a, b) in pairs {
            let p = mass_product(&rail, a, b);
            assert!(p.abs() < 1e-6, "modes {a}, {b}: {p}");
        }
    }

    /// The shapes satisfy the free-end conditions at both ends, for all 174 modes below ω_c:
    /// shear force zero, w' = ψ, to 1e-9 of the max slope; bending moment zero, dψ/dx = 0 (by a
    /// second-order one-sided difference, step 0.1 mm), to 1e-6 of β max|ψ|.
    #[test]
    fn ends_are_shear_and_moment_free() {
        let rail = paper(174);
        let max_abs = |f: &dyn Fn(f64) -> f64| {
            (0..4000)
                .map(|i| f(L * i as f64 / 3999.0).abs())
                .fold(0.0, f64::max)
        };
        let d = 1e-4;
        for m in 2..rail.len() {
            let slope_max = max_abs(&|x| rail.slope(m, x));
            let rot_max = max_abs(&|x| rail.rotation(m, x));
            let beta = rail.shapes[m].beta;
            for (x, dir) in [(0.0, 1.0), (L, -1.0)] {
                let gamma = rail.slope(m, x) - rail.rotation(m, x);
                assert!(
                    gamma.abs() < 1e-9 * slope_max,
                    "mode {m} at x = {x}: {gamma}"
                );
                let p = |k: f64| rail.rotation(m, x + dir * k * d);
                let dpsi = (-3.0 * p(0.0) + 4.0 * p(1.0) - p(2.0)) / (2.0 * d);
                assert!(
                    dpsi.abs() < 1e-6 * beta * rot_max,
                    "mode {m} at x = {x}: {dpsi}"
                );
            }
        }
    }

    /// Mode shapes agree with FE eigenvectors (1300 elements, mass-normalised, sign matched) at
    /// every node: displacement and rotation within 1e-3 of their maxima up to mode 57 and within
    /// 5e-3 for modes 99–100, where the FE shape error (O(l²)) is about 4e-3.
    #[test]
    fn shapes_match_fe_eigenvectors() {
        let rail = paper(100);
        let beam = fe::timoshenko_beam(rail.section(), L, 1300).unwrap();
        let fe_l = fe::lowest_eigenvalues(&beam.stiffness, &beam.mass, 102, 1e-13).unwrap();
        for m in [2, 3, 20, 57, 100, 101] {
            let w = rail.angular_frequencies()[m];
            assert!((fe_l[m].sqrt() - w).abs() < 2e-3 * w, "mode {m}");
            let v = fe::eigenvector(&beam.stiffness, &beam.mass, fe_l[m]);
            let sign = v[0].signum();
            let (mut ew, mut er, mut mw, mut mr) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
            for (i, x) in beam.node_x.iter().enumerate() {
                let (w, _, p) = rail.eval(m, *x);
                ew = ew.max((sign * v[2 * i] - w).abs());
                er = er.max((sign * v[2 * i + 1] - p).abs());
                mw = mw.max(w.abs());
                mr = mr.max(p.abs());
            }
            eprintln!(
                "mode {m}: shape error {:.2e}, rotation error {:.2e}",
                ew / mw,
                er / mr
            );
            let tol = if m < 60 { 1e-3 } else { 5e-3 };
            assert!(
                ew < tol * mw && er < tol * mr,
                "mode {m}: {ew:e}/{mw:e}, {er:e}/{mr:e}"
            );
        }
    }

    /// With κGA → ∞ and ρI → 0 (E × 1e6, I × 1e-6: same EI, rotary inertia and shear
    /// flexibility 1e6 times smaller) the frequencies approach the Euler–Bernoulli free-free
    /// ones, λ_n = (β_nL)² √(EI/ρA)/L² with cos βL cosh βL = 1 (within 1e-6 for 30 modes).
    #[test]
    fn euler_bernoulli_limit() {
        let mut s = BeamSection::paper_rail();
        s.young_pa *= 1e6;
        s.second_moment_m4 *= 1e-6;
        let rail = RailModes::new(&s, L, 30).unwrap();
        let c = (s.bending_stiffness() / s.mass_per_length()).sqrt();
        for n in 1..=30 {
            // Root of cos z cosh z − 1 = 0 near (n + 1/2)π, written as cos z − sech z = 0.
            let g = |z: f64| z.cos() - 1.0 / z.cosh();
            let z0 = (n as f64 + 0.5) * PI;
            let z = brent_root(g, z0 - 0.4, z0 + 0.4, 1e-15 * (z0 + 0.4).abs());
            let euler = z * z * c / (L * L);
            let got = rail.angular_frequencies()[n + 1];
            assert!(
                (got - euler).abs() < 1e-6 * euler,
                "mode {n}: {got} vs {euler}"
            );
        }
    }

    /// Second spectrum: a 1 m length of the paper's rail has few modes below ω_c. Asking for
    /// more is refused with a message naming the number available; that number equals the FE
    /// count of eigenvalues below ω_c (Sturm sequence, 400 elements), and the modes given agree
    /// with FE to 0.1 %.
    #[test]
    fn refuses_modes_above_the_critical_frequency() {
        let s = BeamSection::paper_rail();
        let len = 1.0;
        let avail = elastic_modes_below_critical(&s, len).unwrap();
        let wc = critical_angular_frequency(&s);
        let beam = fe::timoshenko_beam(&s, len, 400).unwrap();
        let fe_below = fe::count_below(&beam.stiffness, &beam.mass, wc * wc) - 2;
        assert_eq!(avail, fe_below);
        assert!(avail >= 3, "{avail}");
        let err = RailModes::new(&s, len, avail + 1).unwrap_err().to_string();
        assert!(err.contains(&format!("only {avail} below")), "{err}");
        let rail = RailModes::new(&s, len, avail).unwrap();
        let fe = fe_frequencies(&s, len, 400, avail + 2);
        for (m, (f, a)) in fe
            .iter()
            .zip(rail.angular_frequencies())
            .enumerate()
            .skip(2)
        {
            assert!(*a < wc);
            assert!((f - a).abs() < 1e-3 * a, "mode {m}: {f} vs {a}");
        }
    }

    /// The paper's rail: ω_c ≈ 29 100 rad/s (4.63 kHz); the frequencies of the modes below it
    /// ascend strictly (rigid ones are zero) and the count of modes below it is refused one
    /// further.
    #[test]
    fn paper_rail_critical_frequency_and_ordering() {
        let s = BeamSection::paper_rail();
        let wc = critical_angular_frequency(&s);
        assert!((wc - 29_091.0).abs() < 5.0, "{wc}");
        let avail = elastic_modes_below_critical(&s, L).unwrap();
        assert!(avail > 150, "{avail}");
        let rail = paper(avail);
        let w = rail.angular_frequencies();
        assert_eq!(&w[..2], &[0.0, 0.0]);
        assert!(w.windows(2).skip(1).all(|p| p[1] > p[0]));
        assert!(*w.last().unwrap() < wc);
        assert!(RailModes::new(&s, L, avail + 1).is_err());
    }

    /// The phase functions are increasing over every bracket (one root each) — sampled at 64
    /// points per bracket for all 174 modes of the paper's rail and a 1 m stub.
    #[test]
    fn phase_functions_are_monotonic() {
        let s = BeamSection::paper_rail();
        for len in [L, 1.0] {
            let c = Coeffs::new(&s, len);
            let n = elastic_modes_below_critical(&s, len).unwrap();
            for j in 1..=n {
                let k = j.div_ceil(2) as f64;
                let lo = if j % 2 == 1 { k - 0.5 } else { k } * PI / c.h;
                let hi = (lo + 0.5 * PI / c.h).min(c.beta_c);
                let vals: Vec<f64> = (0..64)
                    .map(|i| c.phase(j, lo + (hi - lo) * i as f64 / 63.0))
                    .collect();
                assert!(
                    vals.windows(2).all(|p| p[1] > p[0]),
                    "mode {j}, length {len}"
                );
            }
        }
    }

    /// Invalid inputs are refused.
    #[test]
    fn refuses_bad_inputs() {
        let s = BeamSection::paper_rail();
        assert!(RailModes::new(&s, 0.0, 10).is_err());
        let mut bad = s.clone();
        bad.shear_coefficient = 0.0;
        assert!(RailModes::new(&bad, L, 10).is_err());
    }

    /// Print the frequencies of modes 90/100/120 and ω_c (run with --ignored --nocapture).
    #[test]
    #[ignore]
    fn report_frequencies() {
        let s = BeamSection::paper_rail();
        let rail = paper(174);
        let wc = critical_angular_frequency(&s);
        for j in [1, 2, 10, 50, 90, 100, 120, 150, 173, 174] {
            let w = rail.angular_frequencies()[j + 1];
            eprintln!("elastic mode {j}: {w:.3} rad/s = {:.3} Hz", w / (2.0 * PI));
        }
        eprintln!("omega_c = {wc:.3} rad/s = {:.3} Hz", wc / (2.0 * PI));
        for m in [91, 101, 121] {
            let b = rail.interpolation_error_bound(m, DEFAULT_TABLE_SPACING_M);
            eprintln!("hermite bound mode index {m} at default spacing: {b:e}");
        }
    }

    /// Convergence study: max relative error of the first 100 (and 150) elastic frequencies vs FE
    /// meshes of 325 to 2600 elements (run with --ignored --nocapture).
    #[test]
    #[ignore]
    fn fe_convergence_study() {
        let rail = paper(150);
        for n_el in [325, 650, 1300, 2600, 5200] {
            let fe = fe_frequencies(rail.section(), L, n_el, 152);
            let err = |n: usize| {
                (2..n + 2)
                    .map(|m| ((fe[m] - rail.angular_frequencies()[m]) / fe[m]).abs())
                    .fold(0.0, f64::max)
            };
            eprintln!(
                "{n_el} elements: 100 modes {:.3e}, 150 modes {:.3e}; mode 1 rel. {:.3e}",
                err(100),
                err(150),
                (fe[2] - rail.angular_frequencies()[2]) / rail.angular_frequencies()[2]
            );
        }
    }

    /// The two modes just below ω_c converge slowly in FE (pre-asymptotic): on 20 800 elements
    /// (1.6 mm) the FE matches them within 5e-5, and the next FE eigenvalue (the start of the
    /// second spectrum, not computed analytically) lies above ω_c. About a minute in the dev
    /// profile; run with --ignored.
    #[test]
    #[ignore]
    fn near_critical_modes_match_very_fine_fe() {
        let s = BeamSection::paper_rail();
        let avail = elastic_modes_below_critical(&s, L).unwrap();
        let rail = paper(avail);
        let w = rail.angular_frequencies();
        let fe = fe_frequencies(&s, L, 20_800, avail + 3);
        for m in avail - 3..avail + 2 {
            let e = (fe[m] - w[m]) / w[m];
            eprintln!("mode {m}: analytic {:.3} FE {:.3} rel {e:.2e}", w[m], fe[m]);
            assert!(e > -1e-7 && e < 5e-5, "mode {m}: {e:e}");
        }
        assert!(fe[avail + 2] > critical_angular_frequency(&s));
    }
}
