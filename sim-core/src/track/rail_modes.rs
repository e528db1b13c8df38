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
//! Above ω_c the constant term of the characteristic equation changes sign and both root pairs
//! are imaginary, s = ±iα̃ and s = ±iβ: both wave types oscillate, the "second spectrum" of the
//! Timoshenko beam (Traill-Nash & Collar 1953, Q. J. Mech. Appl. Math. 6, 186–222; Han,
//! Benaroya & Wei 1999; Stephen 2006, J. Sound Vib. 292, 372–389), with
//!
//! ```text
//! β² + α̃² = ω²(ρI/EI + ρA/κGA),     α̃²β² = (ρAω²/EI)(ω²/ω_c² − 1).
//! ```
//!
//! Both regimes are one formula in a = α² (a = −α̃² above ω_c, 0 at ω_c), with the functions
//! C(ξ) = cosh(√a ξ) = cos α̃ξ and S(ξ) = sinh(√a ξ)/√a = sin(α̃ξ)/α̃, entire in a (S = ξ at
//! a = 0, so ω = ω_c needs no limit formula). The shapes are those above with ĉ → C, ŝ/α → S and
//! α² → a (the exponential scaling is not needed: C and S are bounded):
//!
//! ```text
//! symmetric:      w = A C + B cos βξ,      ψ = A p₁ S − B r₂ sin βξ,
//! antisymmetric:  w = A a S + B sin βξ,    ψ = A p₁ C + B r₂ cos βξ,
//! ```
//!
//! with p₁ = a + ρAω²/κGA = ρAω²/κGA − α̃² and p₂ = β² − ρAω²/κGA, both still positive (the
//! quadratic in −s² is negative at ρAω²/κGA, which so lies between its roots α̃² and β²). The
//! free-end conditions (moment row, shear row) are
//!
//! ```text
//! symmetric:      [p₁ C(h), −p₂ cos βh; S(h), sin βh / β] (A, B)ᵀ = 0,
//!                 D_s(ω) = p₁ C(h) sin βh / β + p₂ S(h) cos βh = 0,
//! antisymmetric:  [p₁ a S(h), −p₂ sin βh; −C(h), cos βh / β] (A, B)ᵀ = 0,
//!                 D_a(ω) = p₂ C(h) sin βh − p₁ a S(h) cos βh / β = 0,
//! ```
//!
//! (below ω_c, D_s = (C(h)/β)(p₁ sin βh + p₂ β T cos βh) and D_a = C(h)(p₂ sin βh −
//! p₁ α² T cos βh / β), whose zeros are those of the phase equations; above it they are their
//! continuation α → iα̃). (A, B) is taken from the row that is larger relative to its scale
//! (either row may vanish above ω_c). The bases are non-degenerate (their
//! centre values (w, M) resp. (ψ, Q) are independent since p₁ + p₂ = a + β² > 0), so every zero
//! of D is a simple eigenvalue and D changes sign there. The closed-form normalisation
//! integrals over [−h, h] are ∫C² = h + C(h)S(h), ∫S² = (C(h)S(h) − h)/a (the series
//! Σ_{k≥1} 4^k a^{k−1} h^{2k+1}/(2k+1)! for |a|h² < 1), ∫C cos βξ = 2(a S(h) cos βh +
//! β C(h) sin βh)/(a + β²) and ∫S sin βξ = 2(C(h) sin βh − β S(h) cos βh)/(a + β²)
//! (integration by parts, C'' = aC, S'' = aS).
//!
//! Above ω_c the roots of D_s and D_a come from two interlacing wave families (β and α̃) in no
//! fixed pattern, so they are bracketed by an eigenvalue count, the Wittrick–Williams algorithm
//! (Wittrick & Williams 1971, Q. J. Mech. Appl. Math. 24, 263–284; for Timoshenko members
//! Howson & Williams 1973, J. Sound Vib. 26, 503–515). The symmetric (antisymmetric) modes are
//! those of the half beam 0 ≤ ξ ≤ h with ψ = 0 (w = 0) at the centre and a free end. Cut into n
//! equal members of length l, its number of eigenfrequencies below ω is J = J₀ + s{K(ω)}: s{K}
//! the number of negative pivots of the LDLᵀ factorisation of the assembled exact dynamic
//! stiffness matrix, J₀ the members' clamped-clamped eigenvalues below ω. J₀ = 0 when
//! ω² ≤ 0.8 min(κGA π²/(2ρA l²), (EI π²/l² − κGA)/ρI), a lower bound of the clamped-clamped
//! member's Rayleigh quotient (∫ψ'² ≥ (π/l)²∫ψ², ∫w'² ≥ (π/l)²∫w² and (w' − ψ)² ≥ w'²/2 − ψ²),
//! so n is chosen by that bound at each ω. The member stiffness follows from the transfer matrix
//! T = exp(A l) of y = (w, ψ, Q, M), Q = κGA(w' − ψ), M = EIψ' (Pestel & Leckie 1963, Matrix
//! Methods in Elastomechanics),
//!
//! ```text
//! y' = A y,  A = [0, 1, 1/κGA, 0; 0, 0, 0, 1/EI; −ρAω², 0, 0, 0; 0, −ρIω², −1, 0],
//! exp(A l) = e₀ I + o₀ A + e₁ A² + o₁ A³        (Cayley–Hamilton: (A² − a)(A² + β²) = 0),
//! e₁ = (C(l) − cos βl)/(a + β²), o₁ = (S(l) − sin βl / β)/(a + β²) (series for βl ≤ 2),
//! e₀ = cos βl + β² e₁, o₀ = sin βl / β + β² o₁,
//! K = [T₁₂⁻¹T₁₁, −T₁₂⁻¹; −T₁₂⁻ᵀ, T₂₂T₁₂⁻¹]    (DOFs w, ψ at both ends).
//! ```
//!
//! The search: the first-spectrum roots from the phase brackets above, up to the split
//! frequency ω_s = ω_c (1 − 10⁻⁸); the counts at ω_s must then equal 1 + the numbers of
//! symmetric and antisymmetric roots found (the rigid mode of each class included), which
//! certifies that none was missed. (The split lies just below ω_c so that a root within
//! round-off of ω_c, where the two schemes could disagree on its side, is left to the second
//! search, whose formulas hold on both sides.) Above ω_s each root of each class is
//! isolated by bisection on its count (a bracket [ω₁, ω₂] with J(ω₁) = k, J(ω₂) = k + 1, so
//! exactly one eigenvalue) and refined by Brent's method on D_s or D_a, which changes sign
//! there; the two classes are merged in ascending order (above ω_c symmetric and antisymmetric
//! modes no longer alternate). A root that cannot be isolated or bracketed is an error, never a
//! wrong mode. For the paper's rail (ω_c ≈ 29 100 rad/s ≈ 4.63 kHz) a 32.5 m rail has 174
//! elastic modes below ω_c, a 1.95 m one (3 sleeper bays) only 10; [`elastic_modes_below_critical`]
//! gives the count.

use std::f64::consts::PI;

use crate::numeric::band::{Ldlt, SymBandMatrix};
use crate::track::beam::BeamSection;
use crate::track::mode_table::{ModeShapes, ModeTable};
use crate::SimError;
use railmodal_numeric::brent_root;

/// Elastic rail modes used by the simulator unless told otherwise (the paper's benchmark,
/// section 5: 90 modes per rail).
pub const DEFAULT_RAIL_ELASTIC_MODES: usize = 90;

/// Most elastic modes [`RailModes::new`] computes (a guard against absurd requests: 5000 modes of
/// the paper's 1.95 m rail reach 1.7 MHz and take a few seconds).
pub const MAX_ELASTIC_MODES: usize = 5000;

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

/// Number of elastic free-free modes of a beam of this section and length with natural
/// frequency below `omega` (rad/s), first and second spectrum: the Wittrick–Williams count of
/// each symmetry class at ω (its rigid mode taken off), without computing the modes. The same
/// count [`RailModes::new`] certifies its roots with.
pub fn elastic_modes_below(
    section: &BeamSection,
    length_m: f64,
    omega: f64,
) -> Result<usize, SimError> {
    check_inputs(section, length_m)?;
    if !(omega.is_finite() && omega > 0.0) {
        return Err(SimError::invalid(
            "mode-count frequency",
            format!("{omega} rad/s; must be positive and finite"),
        ));
    }
    let c = Coeffs::new(section, length_m);
    let classes = [Kind::Symmetric, Kind::Antisymmetric];
    Ok(classes
        .into_iter()
        .map(|kind| c.count_below(kind, omega).saturating_sub(1))
        .sum())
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
    /// α below ω_c, α̃ above it: √|a|.
    alpha: f64,
    beta: f64,
    /// Coefficient A (or the rigid-mode amplitude).
    a: f64,
    /// Coefficient B.
    b: f64,
    p1: f64,
    r2: f64,
    /// `Some(a)` (a = α², negative above ω_c) for a mode of the second-spectrum search: the
    /// unscaled C, S of the module docs; `None`: the scaled ĉ, ŝ/α of the first spectrum.
    second: Option<f64>,
}

impl Shape {
    /// (C or ĉ, S or ŝ/α, a = ±α²) at ξ: the second- or first-spectrum functions.
    fn alpha_functions(&self, xi: f64, h: f64) -> (f64, f64, f64) {
        let al = self.alpha;
        match self.second {
            Some(a) => (cosh_gen(a, xi), sinh_gen(a, xi), a),
            None => (c_hat(al, xi, h), s_hat_over_alpha(al, xi, h), al * al),
        }
    }

    /// (φ, dφ/dx, ψ) at ξ = x − L/2.
    fn eval(&self, xi: f64, h: f64) -> (f64, f64, f64) {
        let (be, a, b) = (self.beta, self.a, self.b);
        match self.kind {
            Kind::Translation => (a, 0.0, 0.0),
            Kind::Rotation => (a * xi, a, a),
            Kind::Symmetric => {
                let (c, s, a2) = self.alpha_functions(xi, h);
                let (sb, cb) = (be * xi).sin_cos();
                (
                    a * c + b * cb,
                    a * a2 * s - b * be * sb,
                    a * self.p1 * s - b * self.r2 * sb,
                )
            }
            Kind::Antisymmetric => {
                let (c, s, a2) = self.alpha_functions(xi, h);
                let (sb, cb) = (be * xi).sin_cos();
                (
                    a * a2 * s + b * sb,
                    a * a2 * c + b * be * cb,
                    a * self.p1 * c + b * self.r2 * cb,
                )
            }
        }
    }

    /// (φ, dφ/dx) at ξ₀ + i d for every entry of `out`: [`Shape::eval`]'s values along a run
    /// of points ([`Shape::run`]).
    fn eval_run(&self, xi0: f64, d: f64, h: f64, out: &mut [(f64, f64)]) {
        let (be, a, b) = (self.beta, self.a, self.b);
        let odd = self.kind == Kind::Antisymmetric;
        self.run(
            xi0,
            d,
            h,
            out,
            |xi| {
                let (v, dv, _) = self.eval(xi, h);
                (v, dv)
            },
            |[c, s, a2, sb, cb]| {
                if odd {
                    (a * a2 * s + b * sb, a * a2 * c + b * be * cb)
                } else {
                    (a * c + b * cb, a * a2 * s - b * be * sb)
                }
            },
        );
    }

    /// (dψ/dx, d²ψ/dx²) at ξ₀ + i d for every entry of `out`: [`Shape::rotation_derivatives`]
    /// along a run of points ([`Shape::run`]).
    fn rotation_derivatives_run(&self, xi0: f64, d: f64, h: f64, out: &mut [(f64, f64)]) {
        let (be, p2) = (self.beta, self.r2 * self.beta);
        let (a, b, p1) = (self.a, self.b, self.p1);
        let odd = self.kind == Kind::Antisymmetric;
        self.run(
            xi0,
            d,
            h,
            out,
            |xi| self.rotation_derivatives(xi, h),
            |[c, s, a2, sb, cb]| {
                if odd {
                    (
                        a * p1 * a2 * s - b * p2 * sb,
                        a * p1 * a2 * c - b * p2 * be * cb,
                    )
                } else {
                    (a * p1 * c - b * p2 * cb, a * p1 * a2 * s + b * p2 * be * sb)
                }
            },
        );
    }

    /// `combine([c, s, a, sin βξ, cos βξ])` at ξ₀ + i d for every entry of `out`, with (c, s,
    /// a) the α functions of [`Shape::alpha_functions`]; the trigonometric and exponential
    /// functions of each point come from the previous point's by the addition theorems
    /// (cos β(ξ + d) = cos βξ cos βd − sin βξ sin βd, …; e^{±α(ξ+d)} = e^{±αξ} e^{±αd}): a
    /// few multiplications a point, their rounding growing with the run's length (the caller
    /// keeps runs short: [`crate::track::mode_table::ModeTable::from_shapes`]). The rigid modes
    /// and the α = 0 limits go point by point (`pointwise`).
    fn run(
        &self,
        xi0: f64,
        d: f64,
        h: f64,
        out: &mut [(f64, f64)],
        pointwise: impl Fn(f64) -> (f64, f64),
        combine: impl Fn([f64; 5]) -> (f64, f64),
    ) {
        // (c, s) of the α part: C, S (second spectrum) as rotations or hyperbolic rotations
        // of (c, r s) by d, or ĉ, ŝ/α (first) from P = e^{α(ξ−h)}, Q = e^{−α(ξ+h)} scaled by
        // e^{±αd}: ĉ = (P + Q)/(1 + e^{−2αh}), ŝ/α = (P − Q)/(α (1 + e^{−2αh})), P, Q ≤ 1
        // on the beam.
        enum Alpha {
            Trig {
                c: f64,
                s: f64,
                cd: f64,
                sd: f64,
                r: f64,
            },
            Hyp {
                c: f64,
                s: f64,
                cd: f64,
                sd: f64,
                r: f64,
            },
            Scaled {
                p: f64,
                q: f64,
                ep: f64,
                eq: f64,
                den: f64,
            },
        }
        let al = self.alpha;
        let elastic = matches!(self.kind, Kind::Symmetric | Kind::Antisymmetric);
        let start = match self.second {
            _ if !elastic => None,
            Some(a2) if a2 < 0.0 => {
                let r = (-a2).sqrt();
                let (sd, cd) = (r * d).sin_cos();
                let (c, s) = (cosh_gen(a2, xi0), r * sinh_gen(a2, xi0));
                Some((Alpha::Trig { c, s, cd, sd, r }, a2))
            }
            Some(a2) if a2 > 0.0 => {
                let r = a2.sqrt();
                let (cd, sd) = ((r * d).cosh(), (r * d).sinh());
                let (c, s) = (cosh_gen(a2, xi0), r * sinh_gen(a2, xi0));
                Some((Alpha::Hyp { c, s, cd, sd, r }, a2))
            }
            None if al > 0.0 => {
                let den = al * (1.0 + (-2.0 * al * h).exp());
                let (p, q) = ((al * (xi0 - h)).exp(), (-al * (xi0 + h)).exp());
                let (ep, eq) = ((al * d).exp(), (-al * d).exp());
                Some((Alpha::Scaled { p, q, ep, eq, den }, al * al))
            }
            _ => None,
        };
        let Some((mut alpha, a2)) = start else {
            for (i, o) in out.iter_mut().enumerate() {
                *o = pointwise(xi0 + i as f64 * d);
            }
            return;
        };
        let be = self.beta;
        let (mut sb, mut cb) = (be * xi0).sin_cos();
        let (sbd, cbd) = (be * d).sin_cos();
        for o in out.iter_mut() {
            let (c, s) = match &mut alpha {
                Alpha::Trig { c, s, cd, sd, r } => {
                    let v = (*c, *s / *r);
                    (*c, *s) = (*c * *cd - *s * *sd, *s * *cd + *c * *sd);
                    v
                }
                Alpha::Hyp { c, s, cd, sd, r } => {
                    let v = (*c, *s / *r);
                    (*c, *s) = (*c * *cd + *s * *sd, *s * *cd + *c * *sd);
                    v
                }
                Alpha::Scaled { p, q, ep, eq, den } => {
                    let v = (al * (*p + *q) / *den, (*p - *q) / *den);
                    (*p, *q) = (*p * *ep, *q * *eq);
                    v
                }
            };
            *o = combine([c, s, a2, sb, cb]);
            (sb, cb) = (sb * cbd + cb * sbd, cb * cbd - sb * sbd);
        }
    }

    /// dψ/dx at ξ (the bending moment over EI), analytically.
    #[cfg(test)]
    fn rotation_slope(&self, xi: f64, h: f64) -> f64 {
        self.rotation_derivatives(xi, h).0
    }

    /// (dψ/dx, d²ψ/dx²) at ξ: the bending moment over EI and its slope (the shear force of
    /// the bending part over EI), from the shapes of the module docs with ĉ' = α² ŝ/α,
    /// (ŝ/α)' = ĉ (C' = a S, S' = C above ω_c).
    fn rotation_derivatives(&self, xi: f64, h: f64) -> (f64, f64) {
        let (be, p2) = (self.beta, self.r2 * self.beta);
        let (c, s, a2) = self.alpha_functions(xi, h);
        let (sb, cb) = (be * xi).sin_cos();
        let (a, b, p1) = (self.a, self.b, self.p1);
        match self.kind {
            Kind::Translation | Kind::Rotation => (0.0, 0.0),
            Kind::Symmetric => (a * p1 * c - b * p2 * cb, a * p1 * a2 * s + b * p2 * be * sb),
            Kind::Antisymmetric => (
                a * p1 * a2 * s - b * p2 * sb,
                a * p1 * a2 * c - b * p2 * be * cb,
            ),
        }
    }

    /// An upper bound of |d⁴φ/dx⁴| over the beam.
    fn fourth_derivative_bound(&self, h: f64) -> f64 {
        let (al, be) = (self.alpha, self.beta);
        // |ĉ| ≤ 1, |ŝ/α| ≤ tanh(αh)/α; |C|, |S| ≤ their bounds (`c_s_max`).
        let (c_max, s_max) = match self.second {
            Some(a) => c_s_max(a, h),
            None => (1.0, tanh_over(al, h)),
        };
        match self.kind {
            Kind::Translation | Kind::Rotation => 0.0,
            Kind::Symmetric => self.a.abs() * al.powi(4) * c_max + self.b.abs() * be.powi(4),
            Kind::Antisymmetric => self.a.abs() * al.powi(6) * s_max + self.b.abs() * be.powi(4),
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
    /// EI, κGA, ρA, ρI.
    ei: f64,
    kga: f64,
    ra: f64,
    ri: f64,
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
            ei,
            kga,
            ra,
            ri,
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
    fn elastic_shape(&self, j: usize, beta: f64) -> Shape {
        let w = self.waves(beta);
        let cb = (beta * self.h).cos();
        let (kind, a, b) = if j % 2 == 1 {
            (Kind::Symmetric, w.p2 * cb, w.p1)
        } else {
            (Kind::Antisymmetric, cb / beta, 1.0)
        };
        let shape = Shape {
            kind,
            alpha: w.alpha,
            beta,
            a,
            b,
            p1: w.p1,
            r2: w.p2 / beta,
            second: None,
        };
        let ints = Integrals::new(w.alpha, beta, self.h);
        self.normalised(shape, w.alpha * w.alpha, &ints)
    }

    /// `shape` scaled to unit modal mass (closed-form integrals `ints`, `al2` = a = ±α²) and
    /// signed so φ(0) > 0.
    fn normalised(&self, mut shape: Shape, al2: f64, ints: &Integrals) -> Shape {
        let (a, b, p1, r2) = (shape.a, shape.b, shape.p1, shape.r2);
        let norm = if shape.kind == Kind::Symmetric {
            self.ra * (a * a * ints.cc + 2.0 * a * b * ints.c_cos + b * b * ints.cos2)
                + self.ri
                    * (a * a * p1 * p1 * ints.ss - 2.0 * a * b * p1 * r2 * ints.s_sin
                        + b * b * r2 * r2 * ints.sin2)
        } else {
            self.ra
                * (a * a * al2 * al2 * ints.ss + 2.0 * a * b * al2 * ints.s_sin + b * b * ints.sin2)
                + self.ri
                    * (a * a * p1 * p1 * ints.cc
                        + 2.0 * a * b * p1 * r2 * ints.c_cos
                        + b * b * r2 * r2 * ints.cos2)
        };
        let mut s = 1.0 / norm.sqrt();
        if shape.eval(-self.h, self.h).0 < 0.0 {
            s = -s;
        }
        shape.a *= s;
        shape.b *= s;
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

    /// The same integrals of the unscaled C = cosh_gen(a, ·), S = sinh_gen(a, ·) (module docs,
    /// "Second spectrum"; any sign of a = α², used above ω_c where a ≤ 0).
    fn unscaled(a: f64, beta: f64, h: f64) -> Self {
        let (c, s) = (cosh_gen(a, h), sinh_gen(a, h));
        let (sb, cb) = (beta * h).sin_cos();
        let s2 = (2.0 * beta * h).sin() / (2.0 * beta);
        let d = a + beta * beta;
        Integrals {
            cc: h + c * s,
            ss: int_sinh_gen_squared(a, h),
            cos2: h + s2,
            sin2: h - s2,
            c_cos: 2.0 * (a * s * cb + beta * c * sb) / d,
            s_sin: 2.0 * (c * sb - beta * s * cb) / d,
        }
    }
}

/// ∫_{−h}^{h} S(ξ)² dξ = (C(h)S(h) − h)/a for S = sinh_gen(a, ·), with the series
/// Σ_{k≥1} 4^k a^{k−1} h^{2k+1}/(2k+1)! where the closed form cancels (|a| h² < 1).
fn int_sinh_gen_squared(a: f64, h: f64) -> f64 {
    let ah2 = a * h * h;
    if ah2.abs() >= 1.0 {
        return (cosh_gen(a, h) * sinh_gen(a, h) - h) / a;
    }
    let (mut term, mut sum) = (4.0 * h * h * h / 6.0, 0.0);
    for k in 1..30 {
        sum += term;
        let k = k as f64;
        term *= 4.0 * ah2 / ((2.0 * k + 2.0) * (2.0 * k + 3.0));
    }
    sum
}

/// cosh(√a x) for a ≥ 0, cos(√−a x) for a < 0: entire in a.
fn cosh_gen(a: f64, x: f64) -> f64 {
    if a >= 0.0 {
        (a.sqrt() * x).cosh()
    } else {
        ((-a).sqrt() * x).cos()
    }
}

/// sinh(√a x)/√a for a > 0, sin(√−a x)/√−a for a < 0, x at a = 0: entire in a.
fn sinh_gen(a: f64, x: f64) -> f64 {
    if a > 0.0 {
        let r = a.sqrt();
        (r * x).sinh() / r
    } else {
        sin_over((-a).sqrt(), x)
    }
}

/// sin(b x)/b, with the limit x at b = 0.
fn sin_over(b: f64, x: f64) -> f64 {
    if b == 0.0 {
        x
    } else {
        (b * x).sin() / b
    }
}

/// Wave numbers at a frequency ω in the form valid on both sides of ω_c: `a` = α² (> 0 below
/// ω_c, = −α̃² < 0 above), β, p₁ = a + ρAω²/κGA and p₂ = β² − ρAω²/κGA (module docs).
#[derive(Clone, Copy, Debug)]
struct Dispersion {
    a: f64,
    beta: f64,
    p1: f64,
    p2: f64,
}

/// Relative distance below ω_c of [`Coeffs::split_frequency`].
const SPLIT_MARGIN: f64 = 1e-8;

/// Bisection steps allowed to isolate one second-spectrum root by its count.
const MAX_ISOLATION_STEPS: usize = 200;

/// Member-length margin of the Wittrick–Williams count: ω² ≤ this × the clamped-clamped bound.
const J0_MARGIN: f64 = 0.8;

impl Coeffs {
    fn omega_c(&self) -> f64 {
        self.omega_c2.sqrt()
    }

    /// Where the second-spectrum search takes over: just below ω_c, so a root within round-off
    /// of ω_c is found once, by the search valid on both sides.
    fn split_frequency(&self) -> f64 {
        self.omega_c() * (1.0 - SPLIT_MARGIN)
    }

    /// α² and β at ω: the roots −s² of s⁴ + ω²(ρI/EI + ρA/κGA)s² + (ρAω²/EI)(ω²/ω_c² − 1),
    /// β² = (q + √Δ)/2 and a = −2 c/(q + √Δ) (cancellation-free at ω_c), q = ω²(ρI/EI + ρA/κGA),
    /// Δ = ω⁴(ρI/EI − ρA/κGA)² + 4ρAω²/EI.
    fn dispersion(&self, omega: f64) -> Dispersion {
        let l = omega * omega;
        let q = (self.ri_ei + self.ra_kga) * l;
        let d = self.ri_ei - self.ra_kga;
        let big = q + (d * d * l * l + 4.0 * self.ra_ei * l).sqrt();
        if big == 0.0 {
            return Dispersion {
                a: 0.0,
                beta: 0.0,
                p1: 0.0,
                p2: 0.0,
            };
        }
        let a = 2.0 * self.ra_ei * l * (self.omega_c2 - l) / (self.omega_c2 * big);
        let (beta2, shear) = (0.5 * big, self.ra_kga * l);
        Dispersion {
            a,
            beta: beta2.sqrt(),
            p1: a + shear,
            p2: beta2 - shear,
        }
    }

    /// The frequency determinant D_s (`Kind::Symmetric`) or D_a (antisymmetric) at ω (module
    /// docs, "Second spectrum"): zero exactly at the free-free eigenfrequencies of that class.
    fn determinant(&self, kind: Kind, omega: f64) -> f64 {
        let d = self.dispersion(omega);
        let h = self.h;
        let (c, s) = (cosh_gen(d.a, h), sinh_gen(d.a, h));
        let (sb, cb) = (d.beta * h).sin_cos();
        if kind == Kind::Symmetric {
            d.p1 * c * sb / d.beta + d.p2 * s * cb
        } else {
            d.p2 * c * sb - d.p1 * d.a * s * cb / d.beta
        }
    }

    /// Transfer matrix exp(A l) of y = (w, ψ, Q, M) over a length l at ω, by Cayley–Hamilton
    /// (module docs).
    fn transfer(&self, omega: f64, l: f64) -> [[f64; 4]; 4] {
        let d = self.dispersion(omega);
        let (mu1, mu2) = (d.a, -d.beta * d.beta);
        let (e1, o1) = divided_differences(mu1, mu2, l);
        let e0 = (d.beta * l).cos() - mu2 * e1;
        let o0 = sin_over(d.beta, l) - mu2 * o1;
        let w2 = omega * omega;
        let a = [
            [0.0, 1.0, 1.0 / self.kga, 0.0],
            [0.0, 0.0, 0.0, 1.0 / self.ei],
            [-self.ra * w2, 0.0, 0.0, 0.0],
            [0.0, -self.ri * w2, -1.0, 0.0],
        ];
        let a2 = mul4(&a, &a);
        let a3 = mul4(&a2, &a);
        let mut t = [[0.0; 4]; 4];
        for i in 0..4 {
            for j in 0..4 {
                t[i][j] = o0 * a[i][j] + e1 * a2[i][j] + o1 * a3[i][j];
            }
            t[i][i] += e0;
        }
        t
    }

    /// Exact dynamic stiffness matrix of a member of length l at ω, DOFs (w, ψ) at its two ends
    /// (the order of [`crate::fe::element`]): K = [T₁₂⁻¹T₁₁, −T₁₂⁻¹; −T₁₂⁻ᵀ, T₂₂T₁₂⁻¹].
    fn member_stiffness(&self, omega: f64, l: f64) -> [[f64; 4]; 4] {
        let t = self.transfer(omega, l);
        let block = |r: usize, c: usize| [[t[r][c], t[r][c + 1]], [t[r + 1][c], t[r + 1][c + 1]]];
        let g = inv2(&block(0, 2));
        let (k11, k22) = (mul2(&g, &block(0, 0)), mul2(&block(2, 2), &g));
        let mut k = [[0.0; 4]; 4];
        for i in 0..2 {
            for j in 0..2 {
                k[i][j] = k11[i][j];
                k[i][j + 2] = -g[i][j];
                k[i + 2][j] = -g[j][i];
                k[i + 2][j + 2] = k22[i][j];
            }
        }
        k
    }

    /// Members the half beam is cut into for the count at ω, so that no member has a
    /// clamped-clamped eigenvalue below ω (J₀ = 0; module docs).
    fn count_members(&self, omega: f64) -> usize {
        let w2 = omega * omega / J0_MARGIN;
        let k2 = (2.0 * self.ra * w2 / self.kga).max((self.ri * w2 + self.kga) / self.ei);
        ((self.h * k2.sqrt() / PI).ceil() as usize).max(1)
    }

    /// Wittrick–Williams count: the number of free-free modes of class `kind` (its rigid mode
    /// included) with frequency below ω.
    fn count_below(&self, kind: Kind, omega: f64) -> usize {
        let n = self.count_members(omega);
        let ke = self.member_stiffness(omega, self.h / n as f64);
        // The DOF kept at the centre: w for symmetric modes (ψ = 0), ψ for antisymmetric (w = 0).
        let keep = usize::from(kind == Kind::Antisymmetric);
        let dof = |node: usize, d: usize| match node {
            0 => (d == keep).then_some(0),
            _ => Some(2 * node - 1 + d),
        };
        let mut k = SymBandMatrix::zeros(2 * n + 1, 3);
        for e in 0..n {
            for (p, row) in ke.iter().enumerate() {
                for (q, v) in row.iter().enumerate().take(p + 1) {
                    if let (Some(i), Some(j)) = (dof(e + p / 2, p % 2), dof(e + q / 2, q % 2)) {
                        k.add(i, j, *v);
                    }
                }
            }
        }
        Ldlt::factor_indefinite(&k).negative_pivots()
    }
}

/// A bracket [lo, hi] of frequencies with the counts of modes below each end.
#[derive(Clone, Copy, Debug)]
struct Bracket {
    lo: f64,
    n_lo: usize,
    hi: f64,
    n_hi: usize,
}

impl Coeffs {
    /// The `needed` lowest elastic modes above the split frequency, (ω, class) ascending, given
    /// the numbers of symmetric and antisymmetric first-spectrum modes found below it. Errs
    /// (with the reason) if the counts disagree or a root cannot be isolated and bracketed.
    fn second_spectrum(
        &self,
        sym_below: usize,
        anti_below: usize,
        needed: usize,
    ) -> Result<Vec<(f64, Kind)>, String> {
        let split = self.split_frequency();
        let classes = [
            (Kind::Symmetric, sym_below),
            (Kind::Antisymmetric, anti_below),
        ];
        let mut lo = [0; 2];
        for (n, (kind, found)) in lo.iter_mut().zip(classes) {
            *n = self.count_below(kind, split);
            if *n != found + 1 {
                return Err(format!(
                    "the Wittrick-Williams count gives {n} {kind:?} modes (the rigid one \
                     included) below {split:.3} rad/s, but the phase brackets found {found} \
                     elastic ones"
                ));
            }
        }
        let (hi, n_hi) = self.upper_frequency(lo, needed)?;
        let mut roots = Vec::new();
        for (c, (kind, _)) in classes.into_iter().enumerate() {
            let all = Bracket {
                lo: split,
                n_lo: lo[c],
                hi,
                n_hi: n_hi[c],
            };
            for b in self.isolate(kind, all)? {
                roots.push((self.refine(kind, b)?, kind));
            }
        }
        roots.sort_by(|p, q| p.0.total_cmp(&q.0));
        roots.truncate(needed);
        Ok(roots)
    }

    /// A frequency ω_hi (and the counts below it) with at least `needed` elastic modes between
    /// the split frequency and ω_hi, the counts at the split frequency being `lo`.
    fn upper_frequency(&self, lo: [usize; 2], needed: usize) -> Result<(f64, [usize; 2]), String> {
        let mut hi = self.split_frequency();
        for _ in 0..200 {
            hi *= 1.25;
            let n = [
                self.count_below(Kind::Symmetric, hi),
                self.count_below(Kind::Antisymmetric, hi),
            ];
            if n[0] + n[1] >= lo[0] + lo[1] + needed {
                return Ok((hi, n));
            }
        }
        Err(format!(
            "no frequency with {needed} modes above omega_c found"
        ))
    }

    /// Brackets each holding exactly one mode of class `kind`, for every mode in `all`, by
    /// bisection on the count (bounds shared between the modes, as in Sturm bisection).
    fn isolate(&self, kind: Kind, all: Bracket) -> Result<Vec<Bracket>, String> {
        let m = all.n_hi.saturating_sub(all.n_lo);
        let mut b = vec![all; m];
        for i in 0..m {
            let target = all.n_lo + i;
            let mut steps = 0;
            while b[i].n_lo != target || b[i].n_hi != target + 1 {
                steps += 1;
                if steps > MAX_ISOLATION_STEPS {
                    return Err(format!(
                        "{kind:?} mode {} could not be isolated in [{}, {}] rad/s",
                        target, b[i].lo, b[i].hi
                    ));
                }
                let mid = 0.5 * (b[i].lo + b[i].hi);
                let n = self.count_below(kind, mid);
                for (j, bj) in b.iter_mut().enumerate().skip(i) {
                    if n <= all.n_lo + j {
                        if mid > bj.lo {
                            (bj.lo, bj.n_lo) = (mid, n);
                        }
                    } else if mid < bj.hi {
                        (bj.hi, bj.n_hi) = (mid, n);
                    }
                }
            }
        }
        Ok(b)
    }

    /// The root of D in an isolating bracket, by Brent's method; D must change sign there.
    fn refine(&self, kind: Kind, b: Bracket) -> Result<f64, String> {
        let f = |w: f64| self.determinant(kind, w);
        let (f_lo, f_hi) = (f(b.lo), f(b.hi));
        if f_lo * f_hi > 0.0 {
            return Err(format!(
                "the {kind:?} frequency determinant has no sign change in [{}, {}] rad/s, \
                 which holds one mode by the count",
                b.lo, b.hi
            ));
        }
        Ok(brent_root(f, b.lo, b.hi, 1e-15 * b.hi))
    }

    /// The mass-normalised shape of the mode of class `kind` at ω found by the second-spectrum
    /// search (unscaled C, S; any sign of a, though a ≤ 0 but just below ω_c).
    fn second_shape(&self, kind: Kind, omega: f64) -> Shape {
        let d = self.dispersion(omega);
        let (h, be, a) = (self.h, d.beta, d.a);
        let (c, s) = (cosh_gen(a, h), sinh_gen(a, h));
        let (c_max, s_max) = c_s_max(a, h);
        let (sb, cb) = (be * h).sin_cos();
        // Rows of the end-condition matrix with their scales (module docs).
        let (coef_a, coef_b) = if kind == Kind::Symmetric {
            null_vector(
                ([d.p1 * c, -d.p2 * cb], (d.p1 * c_max).hypot(d.p2)),
                ([s, sb / be], s_max.hypot(1.0 / be)),
            )
        } else {
            null_vector(
                ([-c, cb / be], c_max.hypot(1.0 / be)),
                ([d.p1 * a * s, -d.p2 * sb], (d.p1 * a * s_max).hypot(d.p2)),
            )
        };
        let shape = Shape {
            kind,
            alpha: a.abs().sqrt(),
            beta: be,
            a: coef_a,
            b: coef_b,
            p1: d.p1,
            r2: d.p2 / be,
            second: Some(a),
        };
        self.normalised(shape, a, &Integrals::unscaled(a, be, h))
    }
}

/// Bounds of |C| and |S| = |sinh_gen(a, ξ)| over |ξ| ≤ h: cosh(√a h), sinh(√a h)/√a for
/// a ≥ 0; 1, min(h, 1/α̃) for a = −α̃² < 0.
fn c_s_max(a: f64, h: f64) -> (f64, f64) {
    if a >= 0.0 {
        (cosh_gen(a, h), sinh_gen(a, h))
    } else {
        (1.0, h.min(1.0 / (-a).sqrt()))
    }
}

/// A null vector (A, B) of a singular 2 × 2 matrix given by its rows and their scales, from the
/// row that is larger relative to its scale.
fn null_vector(r1: ([f64; 2], f64), r2: ([f64; 2], f64)) -> (f64, f64) {
    let size = |(r, s): ([f64; 2], f64)| r[0].hypot(r[1]) / s;
    let ([x, y], _) = if size(r1) >= size(r2) { r1 } else { r2 };
    (y, -x)
}

/// The divided differences over {μ₁, μ₂} of cosh(√μ l) and of sinh(√μ l)/√μ (|μ₁| ≤ |μ₂|):
/// their Taylor series Σ_{n≥1} l^{2n}/(2n)! h_{n−1}, Σ l^{2n+1}/(2n+1)! h_{n−1} (h_m the complete
/// symmetric polynomials of μ₁, μ₂) for |μ₂| l² ≤ 4, the quotients otherwise.
fn divided_differences(mu1: f64, mu2: f64, l: f64) -> (f64, f64) {
    let l2 = l * l;
    if mu2.abs().max(mu1.abs()) * l2 > 4.0 {
        let d = mu1 - mu2;
        return (
            (cosh_gen(mu1, l) - cosh_gen(mu2, l)) / d,
            (sinh_gen(mu1, l) - sinh_gen(mu2, l)) / d,
        );
    }
    let (mut e, mut o, mut hm, mut mu2m) = (0.0, 0.0, 1.0, 1.0);
    let (mut fe, mut fo) = (0.5 * l2, l2 * l / 6.0);
    for n in 1..24 {
        e += fe * hm;
        o += fo * hm;
        mu2m *= mu2;
        hm = mu1 * hm + mu2m;
        let n = n as f64;
        fe *= l2 / ((2.0 * n + 1.0) * (2.0 * n + 2.0));
        fo *= l2 / ((2.0 * n + 2.0) * (2.0 * n + 3.0));
    }
    (e, o)
}

fn mul4(a: &[[f64; 4]; 4], b: &[[f64; 4]; 4]) -> [[f64; 4]; 4] {
    let mut c = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            c[i][j] = (0..4).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

fn mul2(a: &[[f64; 2]; 2], b: &[[f64; 2]; 2]) -> [[f64; 2]; 2] {
    let m = |i: usize, j: usize| a[i][0] * b[0][j] + a[i][1] * b[1][j];
    [[m(0, 0), m(0, 1)], [m(1, 0), m(1, 1)]]
}

fn inv2(a: &[[f64; 2]; 2]) -> [[f64; 2]; 2] {
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    [
        [a[1][1] / det, -a[0][1] / det],
        [-a[1][0] / det, a[0][0] / det],
    ]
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
    /// Compute the modes of a rail of `length_m` (m), below and above ω_c (module docs). Fails
    /// on invalid inputs, on more than [`MAX_ELASTIC_MODES`] elastic modes, and if the root
    /// search cannot certify a mode above ω_c (the message says why).
    pub fn new(
        section: &BeamSection,
        length_m: f64,
        elastic_modes: usize,
    ) -> Result<Self, SimError> {
        check_inputs(section, length_m)?;
        if elastic_modes > MAX_ELASTIC_MODES {
            return Err(SimError::invalid(
                "rail modes",
                format!("{elastic_modes} elastic modes requested; at most {MAX_ELASTIC_MODES}"),
            ));
        }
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
        let mut below = 0;
        while below < elastic_modes {
            let Some(beta) = c.elastic_root(below + 1) else {
                break;
            };
            let w = c.omega2(beta).sqrt();
            if w >= c.split_frequency() {
                break;
            }
            below += 1;
            omega.push(w);
            shapes.push(c.elastic_shape(below, beta));
        }
        if elastic_modes > below {
            let roots = c
                .second_spectrum(below.div_ceil(2), below / 2, elastic_modes - below)
                .map_err(|why| uncertified(section, length_m, elastic_modes, &why))?;
            for (w, kind) in roots {
                omega.push(w);
                shapes.push(c.second_shape(kind, w));
            }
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

    /// (dψ_mode/dx, d²ψ_mode/dx²) at x: EI times the first is the mode's bending moment
    /// M = EI dψ/dx (sagging positive with z up; [`crate::track::bending`]).
    pub fn rotation_derivatives(&self, mode: usize, x: f64) -> (f64, f64) {
        let h = 0.5 * self.length;
        self.shapes[mode].rotation_derivatives(x - h, h)
    }

    /// (dψ/dx, d²ψ/dx²) of `mode` at x + i h for every entry of `out`: what
    /// [`RailModes::rotation_derivatives`] gives at each, by a recurrence along the points
    /// (within rounding; for short runs, as in [`ModeTable::from_shapes`]).
    pub fn rotation_derivatives_run(&self, mode: usize, x: f64, h: f64, out: &mut [(f64, f64)]) {
        let half = 0.5 * self.length;
        self.shapes[mode].rotation_derivatives_run(x - half, h, half, out);
    }

    /// Upper bound of the cubic Hermite interpolation error of mode `mode` on a grid of spacing
    /// `spacing_m`: h⁴ max|φ''''| / 384 ([`crate::track::mode_table::hermite_error_bound`]).
    pub fn interpolation_error_bound(&self, mode: usize, spacing_m: f64) -> f64 {
        let d4 = self.shapes[mode].fourth_derivative_bound(0.5 * self.length);
        crate::track::mode_table::hermite_error_bound(spacing_m, d4)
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

    fn values_and_slopes(&self, mode: usize, x: f64, h: f64, out: &mut [(f64, f64)]) {
        let half = 0.5 * self.length;
        self.shapes[mode].eval_run(x - half, h, half, out);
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
        second: None,
    }
}

fn uncertified(s: &BeamSection, length_m: f64, asked: usize, why: &str) -> SimError {
    let wc = critical_angular_frequency(s);
    SimError::invalid(
        "rail modes",
        format!(
            "{asked} elastic modes requested for a {length_m} m rail, but the root search above \
             the critical frequency omega_c = sqrt(kappa G A / rho I) = {wc:.0} rad/s ({:.0} Hz) \
             could not certify them: {why}. Ask for fewer modes (this rail has {} below omega_c) \
             or report the section and length",
            wc / (2.0 * PI),
            elastic_modes_below_critical(s, length_m).unwrap_or(0)
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe;
    use crate::numeric::quadrature::integrate;

    const L: f64 = 32.5;

    fn paper(n: usize) -> RailModes {
        RailModes::new(&BeamSection::paper_rail(), L, n).unwrap()
    }

    /// ∫₀ᴸ (ρA φ_a φ_b + ρI ψ_a ψ_b) dx by composite Gauss (panels of 10 points, at most 5 cm
    /// and at most 2 rad of the product's highest wave number β_a + β_b: converged far below
    /// 1e-10 for the modes tested).
    fn mass_product(r: &RailModes, a: usize, b: usize) -> f64 {
        let s = r.section();
        let (ra, ri) = (s.mass_per_length(), s.rotary_inertia_per_length());
        let k = r.shapes[a].beta + r.shapes[b].beta;
        let panels = (r.length() / 0.05).max(r.length() * k / 2.0).ceil() as usize;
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

    /// Asserts the free-end conditions of modes `modes` of `rail` at both ends: shear force
    /// κGA (w' − ψ) and bending moment EI ψ' (analytic) below `tol` times their maxima over the
    /// rail (sampled at 4000 points; the scales the ends are compared with).
    fn assert_free_ends(rail: &RailModes, modes: std::ops::Range<usize>, tol: f64) {
        let (len, h) = (rail.length(), 0.5 * rail.length());
        let shear = |m: usize, x: f64| rail.slope(m, x) - rail.rotation(m, x);
        let moment = |m: usize, x: f64| rail.shapes[m].rotation_slope(x - h, h);
        let max_abs = |f: &dyn Fn(f64) -> f64| {
            (0..4000)
                .map(|i| f(len * i as f64 / 3999.0).abs())
                .fold(0.0, f64::max)
        };
        for m in modes {
            let (q_max, m_max) = (max_abs(&|x| shear(m, x)), max_abs(&|x| moment(m, x)));
            for x in [0.0, len] {
                let (q, mo) = (shear(m, x), moment(m, x));
                assert!(q.abs() < tol * q_max, "mode {m} at x = {x}: shear {q:e}");
                assert!(mo.abs() < tol * m_max, "mode {m} at x = {x}: moment {mo:e}");
            }
        }
    }

    /// The shapes satisfy the free-end conditions at both ends, for all 174 modes below ω_c:
    /// shear force and bending moment below 1e-9 of their maxima along the rail.
    #[test]
    fn ends_are_shear_and_moment_free() {
        let rail = paper(174);
        assert_free_ends(&rail, 2..rail.len(), 1e-9);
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

    /// A 1 m length of the paper's rail has few modes below ω_c; their number equals the FE
    /// count of eigenvalues below ω_c (Sturm sequence, 400 elements). Asking for 20 more gives
    /// the second spectrum: the first `avail` modes are below ω_c, the rest above, and all agree
    /// with FE (1000 elements) index by index within 0.1 %.
    #[test]
    fn short_rail_continues_above_the_critical_frequency() {
        let s = BeamSection::paper_rail();
        let len = 1.0;
        let avail = elastic_modes_below_critical(&s, len).unwrap();
        let wc = critical_angular_frequency(&s);
        let beam = fe::timoshenko_beam(&s, len, 400).unwrap();
        let fe_below = fe::count_below(&beam.stiffness, &beam.mass, wc * wc) - 2;
        assert_eq!(avail, fe_below);
        assert!(avail >= 3, "{avail}");
        let rail = RailModes::new(&s, len, avail + 20).unwrap();
        let w = rail.angular_frequencies();
        assert!(w[avail + 1] < wc && w[avail + 2] > wc);
        let err = max_error_vs_fe(&rail, 1000);
        assert!(err < 1e-3, "{err:e}");
    }

    /// The paper's rail: ω_c ≈ 29 100 rad/s (4.63 kHz); the frequencies of the modes below it
    /// ascend strictly (rigid ones are zero) and one mode more is the first above it.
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
        let more = paper(avail + 1).angular_frequencies()[avail + 2];
        assert!(more > wc, "{more}");
    }

    /// The Wittrick–Williams count of the modes below a frequency is the number of computed
    /// modes below it, in the first spectrum and past ω_c: the benchmark's and the car's rails
    /// at 2, 6 and 9 kHz and a short rail at 20 kHz.
    #[test]
    fn counted_modes_below_a_frequency_are_the_computed_ones() {
        let s = BeamSection::paper_rail();
        for (length, f_hz) in [
            (L, 2000.0),
            (L, 6000.0),
            (L, 9000.0),
            (65.0, 6000.0),
            (1.95, 2e4),
        ] {
            let omega = 2.0 * PI * f_hz;
            let n = elastic_modes_below(&s, length, omega).unwrap();
            let rail = RailModes::new(&s, length, n + 2).unwrap();
            let w = &rail.angular_frequencies()[2..];
            let computed = w.iter().filter(|&&w| w < omega).count();
            assert_eq!(n, computed, "{length} m, {f_hz} Hz");
            assert!(
                w[n] > omega,
                "{length} m, {f_hz} Hz: the next mode is above"
            );
        }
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

    /// The modes on either side of ω_c converge slowly in FE (pre-asymptotic): on 20 800
    /// elements (1.6 mm) the FE matches the last three below ω_c and the first three above it
    /// (the start of the second spectrum) within 5e-5, index by index.
    #[test]
    #[ignore = "about 10 s: cargo test -p sim-core --lib rail_modes -- --ignored near_critical"]
    fn near_critical_modes_match_very_fine_fe() {
        let s = BeamSection::paper_rail();
        let avail = elastic_modes_below_critical(&s, L).unwrap();
        let rail = paper(avail + 3);
        let w = rail.angular_frequencies();
        assert!(w[avail + 1] < critical_angular_frequency(&s));
        assert!(w[avail + 2] > critical_angular_frequency(&s));
        let beam = fe::timoshenko_beam(&s, L, 20_800).unwrap();
        let fe = fe_frequencies_near(&beam, w, 1e-3);
        for m in avail - 1..avail + 5 {
            let e = (fe[m] - w[m]) / w[m];
            eprintln!("mode {m}: analytic {:.3} FE {:.3} rel {e:.2e}", w[m], fe[m]);
            assert!(e > -1e-7 && e < 5e-5, "mode {m}: {e:e}");
        }
    }

    /// The FE frequency of index m (rigid modes included) of `beam` for each analytic ω_m,
    /// m ≥ 2, bisected by Sturm counts inside [ω_m (1 − tol), ω_m (1 + tol)] to 1e-7; panics if
    /// the FE eigenvalue of that index is not there (so the match is index by index: no mode
    /// missed or spurious).
    fn fe_frequencies_near(beam: &fe::BeamFe, omega: &[f64], tol: f64) -> Vec<f64> {
        let count = |w: f64| fe::count_below(&beam.stiffness, &beam.mass, w * w);
        let mut out = vec![0.0; 2];
        for (m, w) in omega.iter().enumerate().skip(2) {
            let (mut lo, mut hi) = (w * (1.0 - tol), w * (1.0 + tol));
            let (n_lo, n_hi) = (count(lo), count(hi));
            assert!(
                n_lo <= m && n_hi > m,
                "mode {m} ({w} rad/s): FE counts {n_lo} below and {n_hi} within {tol:e}"
            );
            while hi - lo > 1e-7 * hi {
                let mid = 0.5 * (lo + hi);
                if count(mid) > m {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            out.push(0.5 * (lo + hi));
        }
        out
    }

    /// Max relative error of the analytic elastic frequencies of `rail` vs FE (`n_el` IIE
    /// elements), index by index within 0.1 %; the FE (a Rayleigh–Ritz model) must lie above (up to
    /// the 1e-7 of the bisection).
    fn max_error_vs_fe(rail: &RailModes, n_el: usize) -> f64 {
        let beam = fe::timoshenko_beam(rail.section(), rail.length(), n_el).unwrap();
        let w = rail.angular_frequencies();
        let fe = fe_frequencies_near(&beam, w, 1e-3);
        let mut worst = 0.0_f64;
        for m in 2..w.len() {
            let rel = (fe[m] - w[m]) / w[m];
            assert!(
                rel > -1e-7,
                "mode {m}: FE {} below analytic {}",
                fe[m],
                w[m]
            );
            worst = worst.max(rel);
        }
        worst
    }

    /// The 3-bay rail of the paper's FRF study (1.95 m): its first 120 elastic frequencies —
    /// 10 below ω_c, 110 of the second spectrum — match a converged FE model (4000 IIE elements
    /// of 0.49 mm; `second_spectrum_fe_convergence_study` shows the l² convergence) index by
    /// index within 0.1 %, the FE above the analytic ones.
    #[test]
    fn short_rail_120_modes_match_fe() {
        let s = BeamSection::paper_rail();
        let len = 1.95;
        let rail = RailModes::new(&s, len, 120).unwrap();
        let below = elastic_modes_below_critical(&s, len).unwrap();
        let w = rail.angular_frequencies();
        assert!(w[below + 1] < critical_angular_frequency(&s));
        assert!(w[below + 2] > critical_angular_frequency(&s));
        let err = max_error_vs_fe(&rail, 4000);
        eprintln!("1.95 m rail, 120 modes ({below} below omega_c): max rel. error vs FE {err:.3e}");
        assert!(err < 1e-3, "{err:e}");
    }

    /// The 25-bay rail (16.25 m): 120 elastic modes (87 below ω_c) match FE (2600 elements of
    /// 6.25 mm) index by index within 0.1 %, including the pair straddling ω_c.
    #[test]
    fn long_rail_120_modes_match_fe() {
        let s = BeamSection::paper_rail();
        let len = 16.25;
        let rail = RailModes::new(&s, len, 120).unwrap();
        let below = elastic_modes_below_critical(&s, len).unwrap();
        let err = max_error_vs_fe(&rail, 2600);
        eprintln!(
            "16.25 m rail, 120 modes ({below} below omega_c): max rel. error vs FE {err:.3e}"
        );
        assert!(err < 1e-3, "{err:e}");
    }

    /// Second-spectrum modes are mass-normalised to 1e-10 (quadrature), and pairs straddling ω_c
    /// (same and opposite symmetry), pairs above it and rigid/second-spectrum pairs are
    /// mass-orthogonal (|∫…| < 1e-10).
    #[test]
    fn second_spectrum_modes_are_normalised_and_orthogonal() {
        let s = BeamSection::paper_rail();
        for len in [1.95, 16.25] {
            let rail = RailModes::new(&s, len, 120).unwrap();
            let first = 2 + elastic_modes_below_critical(&s, len).unwrap();
            for m in first..rail.len() {
                let n = mass_product(&rail, m, m);
                assert!((n - 1.0).abs() < 1e-10, "{len} m, mode {m}: {n}");
            }
            let pairs = [
                (first - 2, first),
                (first - 2, first + 1),
                (first - 1, first),
                (first - 1, first + 1),
                (first, first + 1),
                (first, first + 2),
                (first + 1, first + 3),
                (0, first),
                (1, first + 1),
                (0, 121),
                (1, 120),
                (100, 101),
                (99, 121),
                (120, 121),
            ];
            for (a, b) in pairs {
                let p = mass_product(&rail, a, b);
                assert!(p.abs() < 1e-10, "{len} m, modes {a}, {b}: {p}");
            }
        }
    }

    /// Second-spectrum modes (and those below ω_c) of both rails are shear- and moment-free at
    /// both ends to 1e-9 of the force scales.
    #[test]
    fn second_spectrum_ends_are_free() {
        for len in [1.95, 16.25] {
            let rail = RailModes::new(&BeamSection::paper_rail(), len, 120).unwrap();
            assert_free_ends(&rail, 2..rail.len(), 1e-9);
        }
    }

    /// Asserts that, midway between consecutive frequencies of `rail`, the count of each class
    /// is the number of its modes below (rigid ones included).
    fn assert_counts_between_modes(rail: &RailModes) {
        let c = Coeffs::new(rail.section(), rail.length());
        let w = rail.angular_frequencies();
        let mut below = (1, 1);
        for m in 2..w.len() - 1 {
            match rail.shapes[m].kind {
                Kind::Symmetric => below.0 += 1,
                _ => below.1 += 1,
            }
            let mid = 0.5 * (w[m] + w[m + 1]);
            let counts = (
                c.count_below(Kind::Symmetric, mid),
                c.count_below(Kind::Antisymmetric, mid),
            );
            assert_eq!(counts, below, "between modes {m} and {}", m + 1);
        }
    }

    /// The Wittrick–Williams counts bracket every root: 1 mode of each class (the rigid one)
    /// below 1 rad/s, and the right counts midway between consecutive frequencies of 300 modes
    /// of the 1.95 m rail and 200 of the 16.25 m one.
    #[test]
    fn counts_bracket_every_root() {
        let s = BeamSection::paper_rail();
        for (len, n) in [(1.95, 300), (16.25, 200)] {
            let c = Coeffs::new(&s, len);
            assert_eq!(c.count_below(Kind::Symmetric, 1.0), 1);
            assert_eq!(c.count_below(Kind::Antisymmetric, 1.0), 1);
            assert_counts_between_modes(&RailModes::new(&s, len, n).unwrap());
        }
    }

    /// The member dynamic stiffness at low frequency is the exact static Timoshenko stiffness
    /// (the IIE element's, 1e-9) minus ω² times the IIE consistent mass (1e-5: the first term of
    /// the dynamic stiffness expansion is the consistent mass of the static shapes), and at
    /// 3 ω_c its diagonal blocks are symmetric (1e-9).
    #[test]
    fn member_stiffness_matches_the_iie_element() {
        let s = BeamSection::paper_rail();
        let c = Coeffs::new(&s, 10.0);
        let l = 0.1;
        let (ks, ms) = (
            fe::element::timoshenko_stiffness(&s, l),
            fe::element::timoshenko_mass(&s, l),
        );
        let scale = |m: &[[f64; 4]; 4], i: usize, j: usize| (m[i][i] * m[j][j]).abs().sqrt();
        let k0 = c.member_stiffness(1e-3, l);
        let w = 200.0;
        let k1 = c.member_stiffness(w, l);
        for i in 0..4 {
            for j in 0..4 {
                let e0 = (k0[i][j] - ks[i][j]).abs() / scale(&ks, i, j);
                assert!(e0 < 1e-9, "K({i},{j}): {e0:e}");
                let m = (ks[i][j] - k1[i][j]) / (w * w);
                let e1 = (m - ms[i][j]).abs() / scale(&ms, i, j);
                assert!(e1 < 1e-5, "M({i},{j}): {m} vs {}: {e1:e}", ms[i][j]);
            }
        }
        let k = c.member_stiffness(3.0 * c.omega_c(), 0.05);
        for (i, j) in [(0, 1), (2, 3)] {
            let e = (k[i][j] - k[j][i]).abs() / scale(&k, i, j);
            assert!(e < 1e-9, "K({i},{j}) asymmetric: {e:e}");
        }
    }

    /// The transfer matrix is exp(A l): T(0.3) = T(0.1)³ on both sides of ω_c and on both
    /// branches of the divided differences (series and quotient), entries scaled to
    /// dimensionless (w, ψ/β, Q/(κGA β), M/(EI β²)), to 1e-10.
    #[test]
    fn transfer_matrix_is_a_semigroup() {
        let c = Coeffs::new(&BeamSection::paper_rail(), 10.0);
        let wc = c.omega_c();
        for w in [0.3 * wc, wc, 1.0001 * wc, 4.0 * wc] {
            let be = c.dispersion(w).beta;
            let d = [1.0, be, c.kga * be, c.ei * be * be];
            let t1 = c.transfer(w, 0.1);
            let t3 = c.transfer(w, 0.3);
            let t13 = mul4(&mul4(&t1, &t1), &t1);
            for i in 0..4 {
                for j in 0..4 {
                    let e = (t3[i][j] - t13[i][j]).abs() * d[j] / d[i];
                    assert!(e < 1e-10, "omega {w}: T({i},{j}) {e:e}");
                }
            }
        }
    }

    /// A rail length tuned so that a symmetric root sits at ω_c to round-off (D_s(ω_c) = 0, near
    /// 16.25 m): the mode is found once (right counts between all 120 modes), the frequencies
    /// ascend strictly, and the mode there is normalised and free at the ends.
    #[test]
    fn a_root_at_the_critical_frequency_is_found_once() {
        let s = BeamSection::paper_rail();
        let wc = critical_angular_frequency(&s);
        let d = |len: f64| Coeffs::new(&s, len).determinant(Kind::Symmetric, wc);
        assert!(d(16.2) * d(16.3) < 0.0, "{} {}", d(16.2), d(16.3));
        let len = brent_root(d, 16.2, 16.3, 1e-15);
        let rail = RailModes::new(&s, len, 120).unwrap();
        let w = rail.angular_frequencies();
        assert!(w.windows(2).skip(1).all(|p| p[1] > p[0] * (1.0 + 1e-9)));
        let m = (2..w.len())
            .min_by(|&a, &b| (w[a] - wc).abs().total_cmp(&(w[b] - wc).abs()))
            .unwrap();
        assert!((w[m] - wc).abs() < 1e-9 * wc, "{} vs {wc}", w[m]);
        assert!((mass_product(&rail, m, m) - 1.0).abs() < 1e-10);
        assert_free_ends(&rail, m - 1..m + 2, 1e-9);
        assert_counts_between_modes(&rail);
    }

    /// The table of the 1.95 m rail's 120 modes (default spacing) interpolates every mode within
    /// its a-priori bound h⁴ max|φ⁗|/384 (checked at 2000 points), so
    /// `interpolation_error_bound` holds for the second-spectrum shapes.
    #[test]
    fn second_spectrum_table_is_within_its_bound() {
        let rail = RailModes::new(&BeamSection::paper_rail(), 1.95, 120).unwrap();
        let table = rail.table(DEFAULT_TABLE_SPACING_M).unwrap();
        let mut out = vec![0.0; rail.len()];
        let mut worst = vec![0.0_f64; rail.len()];
        for i in 0..2000 {
            let x = 1.95 * (i as f64 + 0.5) / 2000.0;
            table.eval_all(x, &mut out);
            for (m, o) in out.iter().enumerate() {
                worst[m] = worst[m].max((o - rail.displacement(m, x)).abs());
            }
        }
        for (m, e) in worst.iter().enumerate() {
            let bound = rail.interpolation_error_bound(m, table.spacing());
            assert!(
                *e <= 1.01 * bound + 1e-14,
                "mode {m}: {e:e} above {bound:e}"
            );
        }
    }

    /// The table's recurrence along each block of points gives the pointwise shapes: every
    /// tabulated value and slope of the benchmark rail's 266 elastic modes (first spectrum) and
    /// of the 1.95 m rail's 120 (past ω_c, second spectrum) within 1e-12 of the mode's largest
    /// (measured: 1.8e-13), and so do the bending moments' runs.
    #[test]
    fn tabulated_runs_match_the_pointwise_shapes() {
        for rail in [
            paper(266),
            RailModes::new(&BeamSection::paper_rail(), 1.95, 120).unwrap(),
        ] {
            let table = rail.table(DEFAULT_TABLE_SPACING_M).unwrap();
            let (n, h) = (rail.len(), table.spacing());
            let mut worst = 0.0f64;
            for p in 0..table.n_points() {
                let x = if p + 1 == table.n_points() {
                    rail.length()
                } else {
                    p as f64 * h
                };
                let (vals, slopes) = table.point(p);
                for m in 0..n {
                    let (v, s) = rail.value_and_slope(m, x);
                    let scale = rail.shapes[m].a.abs().max(rail.shapes[m].b.abs());
                    let beta = rail.shapes[m].beta.max(rail.shapes[m].alpha).max(1.0);
                    worst = worst
                        .max((vals[m] - v).abs() / scale)
                        .max((slopes[m] / h - s).abs() / (beta * scale));
                }
            }
            assert!(worst < 1e-12, "{} m rail: {worst:e}", rail.length());
            // The bending moments' run (RailBending's table): 64 points from a few starts.
            let mut run = vec![(0.0, 0.0); 64];
            let mut worst = 0.0f64;
            for start in [0.0, 0.3 * rail.length(), rail.length() - 63.0 * h] {
                for m in 0..n {
                    rail.rotation_derivatives_run(m, start, h, &mut run);
                    let scale = rail.shapes[m].a.abs().max(rail.shapes[m].b.abs());
                    let beta = rail.shapes[m].beta.max(rail.shapes[m].alpha).max(1.0);
                    for (i, &(d1, d2)) in run.iter().enumerate() {
                        let (e1, e2) = rail.rotation_derivatives(m, start + i as f64 * h);
                        worst = worst
                            .max((d1 - e1).abs() / (beta * beta * scale))
                            .max((d2 - e2).abs() / (beta * beta * beta * scale));
                    }
                }
            }
            assert!(
                worst < 1e-12,
                "{} m rail, moments: {worst:e}",
                rail.length()
            );
        }
    }

    /// A root search that cannot be certified is an error, not a wrong mode: counts at ω_c that
    /// disagree with the first-spectrum roots are refused, and so is an absurd mode count.
    #[test]
    fn uncertified_searches_are_errors() {
        let s = BeamSection::paper_rail();
        let c = Coeffs::new(&s, 1.95);
        let err = c.second_spectrum(4, 5, 10).unwrap_err();
        assert!(err.contains("Wittrick-Williams"), "{err}");
        assert!(c.second_spectrum(5, 5, 10).is_ok());
        let err = RailModes::new(&s, 1.95, MAX_ELASTIC_MODES + 1)
            .unwrap_err()
            .to_string();
        assert!(err.contains("at most"), "{err}");
    }

    /// Convergence of the FE reference for the 1.95 m rail (the errors of the 120 modes fall as
    /// l², a factor 4 per halving) and the time of `RailModes::new` for 120 modes.
    #[test]
    #[ignore = "study (about 15 s): cargo test -p sim-core --lib rail_modes -- --ignored --nocapture second_spectrum_fe"]
    fn second_spectrum_fe_convergence_study() {
        let s = BeamSection::paper_rail();
        let t = std::time::Instant::now();
        let rail = RailModes::new(&s, 1.95, 120).unwrap();
        eprintln!("RailModes::new(1.95 m, 120): {:?}", t.elapsed());
        let w = rail.angular_frequencies();
        for n_el in [1000, 2000, 4000, 8000] {
            let beam = fe::timoshenko_beam(&s, 1.95, n_el).unwrap();
            let fe = fe_frequencies_near(&beam, w, 1e-2);
            let (mut worst, mut at) = (0.0_f64, 0);
            for m in 2..w.len() {
                let e = (fe[m] - w[m]) / w[m];
                if e > worst {
                    (worst, at) = (e, m);
                }
            }
            eprintln!("{n_el} elements: max rel. error {worst:.3e} (mode index {at})");
        }
    }
}
