//! The exact one-step propagation of one modal oscillator under polynomial forces, by its
//! φ-functions: the exponential of the augmented matrix of [`crate::integrate::collocation`]
//! without forming it.
//!
//! # What is computed
//! A mode in the paper's first-order form, q̇ = −c q + p, ṗ = −ω² q + f (eqs. (4), (6)), is
//! ẋ = A x + b f with A = [[−c, 1], [−ω², 0]] and b = e_1. Over the fraction θ of a step h
//! (τ = θh) its augmented matrix θ [[A h, b h e_0ᵀ], [0, N]] (N the nilpotent shift of the
//! monomial inputs (σ/h)^k / k!, k = 0..=p − 1) has the exponential
//!
//! ```text
//! [[e^{Aτ}, Y_0 … Y_{p−1}], [0, e^{θN}]],   Y_k = θ^k τ φ_{k+1}(Aτ) b,
//! ```
//!
//! with the φ-functions φ_0(Z) = e^Z, φ_k(Z) = Σ_{n≥0} Zⁿ / (n + k)! (Y_k is the response to
//! the input (σ/h)^k / k!: ∫_0^τ (τ − σ)ⁿ σ^k dσ = τ^{n+k+1} n! k! / (n + k + 1)!), and
//! e^{θN} upper triangular with the entries θ^m / m!.
//!
//! # How
//! The φ-functions of the 2 × 2 matrix Z = Aτ by scaling and modified squaring (Skaflestad &
//! Wright 2009, "The scaling and modified squaring method for matrix functions related to the
//! exponential", *Appl. Numer. Math.* 59, 783–799): a Taylor polynomial of φ_p at Z / 2^s with
//! ‖Z / 2^s‖₁ ≤ ½ (degree 14: truncation below 0.5^15 / 15! ≈ 2e-17 of φ_p's leading term), the
//! lower ones by φ_k = W φ_{k+1} + I / k!, then s doublings
//!
//! ```text
//! φ_k(2W) = 2^{−k} [φ_0(W) φ_k(W) + Σ_{j=1}^{k} φ_j(W) / (k − j)!].
//! ```
//!
//! Z is first balanced by D = diag(1, d), d the power of two nearest ω: D⁻¹ Z D =
//! τ [[−c, d], [−ω²/d, 0]] has entries of about ωτ instead of τ and ω²τ side by side (as the
//! balanced 6 × 6 exponential did), which saves about log₂ ω doublings and their rounding.
//! The same algorithm covers every kind of mode: rigid (ω = 0, A nilpotent), undamped,
//! underdamped, critically damped and overdamped.
//!
//! # Why
//! The step tables of the exponential integrator need this for every mode and step size.
//! A 2 × 2 recursion costs about a tenth of the general 6 × 6 scaling and squaring it
//! replaces (measured in the tests' comparison: equal to rounding).

/// A 2 × 2 matrix, row-major.
type M2 = [[f64; 2]; 2];

const IDENTITY: M2 = [[1.0, 0.0], [0.0, 1.0]];

/// Degree of the Taylor polynomial of φ_p after scaling (module docs).
const TAYLOR_DEGREE: usize = 14;

fn mul(a: &M2, b: &M2) -> M2 {
    [
        [
            a[0][0] * b[0][0] + a[0][1] * b[1][0],
            a[0][0] * b[0][1] + a[0][1] * b[1][1],
        ],
        [
            a[1][0] * b[0][0] + a[1][1] * b[1][0],
            a[1][0] * b[0][1] + a[1][1] * b[1][1],
        ],
    ]
}

/// a + w I.
fn plus_identity(a: &M2, w: f64) -> M2 {
    [[a[0][0] + w, a[0][1]], [a[1][0], a[1][1] + w]]
}

/// a + w b.
fn axpy(a: &M2, w: f64, b: &M2) -> M2 {
    [
        [a[0][0] + w * b[0][0], a[0][1] + w * b[0][1]],
        [a[1][0] + w * b[1][0], a[1][1] + w * b[1][1]],
    ]
}

fn scaled(a: &M2, w: f64) -> M2 {
    [[a[0][0] * w, a[0][1] * w], [a[1][0] * w, a[1][1] * w]]
}

/// 1/k! for k < 24.
const INVERSE_FACTORIALS: [f64; 24] = {
    let mut f = [1.0; 24];
    let mut k = 1;
    while k < 24 {
        f[k] = f[k - 1] / k as f64;
        k += 1;
    }
    f
};

fn inverse_factorial(k: usize) -> f64 {
    INVERSE_FACTORIALS[k]
}

/// φ_0 … φ_p of the 2 × 2 matrix `z` (module docs), `p` ≤ 7.
fn phi_functions(z: &M2, p: usize) -> [M2; 8] {
    let norm = (z[0][0].abs() + z[1][0].abs()).max(z[0][1].abs() + z[1][1].abs());
    let squarings = if norm > 0.5 {
        (norm / 0.5).log2().ceil() as i32
    } else {
        0
    };
    let w = scaled(z, 0.5f64.powi(squarings));
    let mut phi = [[[0.0; 2]; 2]; 8];
    // φ_p(W) = Σ_{n ≤ degree} Wⁿ / (n + p)!, by Horner.
    let mut f = scaled(&IDENTITY, inverse_factorial(TAYLOR_DEGREE + p));
    for n in (0..TAYLOR_DEGREE).rev() {
        f = plus_identity(&mul(&w, &f), inverse_factorial(n + p));
    }
    phi[p] = f;
    for k in (0..p).rev() {
        phi[k] = plus_identity(&mul(&w, &phi[k + 1]), inverse_factorial(k));
    }
    for _ in 0..squarings {
        let old = phi;
        for k in 0..=p {
            let mut v = mul(&old[0], &old[k]);
            for (j, phi_j) in old.iter().enumerate().take(k + 1).skip(1) {
                v = axpy(&v, inverse_factorial(k - j), phi_j);
            }
            phi[k] = scaled(&v, 0.5f64.powi(k as i32));
        }
    }
    phi
}

/// The power of two nearest √ω² (1 for a rigid mode): the balancing of the module docs.
fn balance_scale(omega2: f64) -> f64 {
    if omega2 > 0.0 {
        2f64.powi((0.5 * omega2.log2()).round() as i32)
    } else {
        1.0
    }
}

/// exp(θ [[A h, b h e_0ᵀ], [0, N]]) for the mode (c, ω²) with N − 2 monomial inputs
/// (module docs): the same matrix as the collocation module's general scaling and squaring
/// of the augmented matrix, to rounding.
pub fn oscillator_exponential<const N: usize>(
    c: f64,
    omega2: f64,
    h: f64,
    theta: f64,
) -> [[f64; N]; N] {
    let inputs = N - 2;
    let tau = theta * h;
    let d = balance_scale(omega2);
    let z = [[-c * tau, d * tau], [-omega2 / d * tau, 0.0]];
    let phi = phi_functions(&z, inputs);
    let mut e = [[0.0; N]; N];
    // e^{Aτ} = D φ_0 D⁻¹.
    e[0][0] = phi[0][0][0];
    e[0][1] = phi[0][0][1] / d;
    e[1][0] = phi[0][1][0] * d;
    e[1][1] = phi[0][1][1];
    // Y_k = θ^k τ D φ_{k+1} D⁻¹ e_1 (D⁻¹ e_1 = e_1 / d).
    let mut weight = tau;
    for k in 0..inputs {
        e[0][2 + k] = weight * phi[k + 1][0][1] / d;
        e[1][2 + k] = weight * phi[k + 1][1][1];
        weight *= theta;
    }
    // e^{θN}: θ^m / m! on the m-th superdiagonal.
    for i in 0..inputs {
        let mut v = 1.0;
        for m in 0..inputs - i {
            e[2 + i][2 + i + m] = v;
            v *= theta / (m + 1) as f64;
        }
    }
    e
}

/// The largest error, relative to each entry's scale, of an undamped mode's propagator
/// against its closed form over 0.5 Hz–6 kHz and steps of 1 µs–4 ms: `exp(ω, h)` gives the
/// first two rows of e^{Ah} of the mode augmented with a unit constant force,
/// [[cos ωh, sin ωh / ω, (1 − cos ωh)/ω²], [−ω sin ωh, cos ωh, sin ωh / ω]]. Shared by the
/// tests of this module and of [`crate::integrate::collocation`].
#[cfg(test)]
pub(crate) fn undamped_closed_form_error(exp: impl Fn(f64, f64) -> [[f64; 3]; 2]) -> f64 {
    let mut worst = 0.0f64;
    for f_hz in [0.5, 50.0, 600.0, 6000.0] {
        let w = 2.0 * std::f64::consts::PI * f_hz;
        for h in [1e-6, 3e-5, 1e-3, 4e-3] {
            let e = exp(w, h);
            let (c, s) = ((w * h).cos(), (w * h).sin());
            let exact = [[c, s / w], [-w * s, c]];
            for i in 0..2 {
                for j in 0..2 {
                    // Relative to the entry's scale (1, 1/ω, ω).
                    let scale = [[1.0, 1.0 / w], [w, 1.0]][i][j];
                    worst = worst.max((e[i][j] - exact[i][j]).abs() / scale);
                }
            }
            // 1 − cos ωh without cancellation.
            let forced = 2.0 * (0.5 * w * h).sin().powi(2) / (w * w);
            worst = worst.max((e[0][2] - forced).abs() / (1.0 / (w * w)).min(h * h));
            worst = worst.max((e[1][2] - s / w).abs() / (1.0 / w).min(h));
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::collocation::expm_fixed;

    /// The augmented matrix θ [[A h, b h e_0ᵀ], [0, N]] (as the collocation module builds it).
    fn augmented<const N: usize>(c: f64, omega2: f64, h: f64, theta: f64) -> [[f64; N]; N] {
        let mut big = [[0.0; N]; N];
        big[0][0] = -c * h * theta;
        big[0][1] = h * theta;
        big[1][0] = -omega2 * h * theta;
        big[1][2] = h * theta;
        for k in 0..N - 3 {
            big[2 + k][3 + k] = theta;
        }
        big
    }

    /// The largest error of `e` against `reference`, per column relative to the column's
    /// largest entry after scaling the p row by 1/d (the balanced form, where q and p rows
    /// have one scale).
    fn column_error<const N: usize>(e: &[[f64; N]; N], reference: &[[f64; N]; N], d: f64) -> f64 {
        let row_scale = |i: usize| if i == 1 { 1.0 / d } else { 1.0 };
        (0..N)
            .map(|j| {
                let size = (0..N)
                    .map(|i| (reference[i][j] * row_scale(i)).abs())
                    .fold(0.0, f64::max);
                let err = (0..N)
                    .map(|i| ((e[i][j] - reference[i][j]) * row_scale(i)).abs())
                    .fold(0.0, f64::max);
                if size > 0.0 {
                    err / size
                } else {
                    err
                }
            })
            .fold(0.0, f64::max)
    }

    fn worst_against_expm<const N: usize>() -> f64 {
        let mut worst = 0.0f64;
        for f_hz in [0.0, 0.5, 50.0, 600.0, 6000.0, 9000.0] {
            let w = 2.0 * std::f64::consts::PI * f_hz;
            // Damping ratios from undamped to overdamped, and a rigid mode with damping.
            for zeta in [0.0, 0.05, 0.7, 1.0, 3.0] {
                let c = if f_hz == 0.0 {
                    40.0 * zeta
                } else {
                    2.0 * zeta * w
                };
                for h in [1e-7, 1e-6, 3e-5, 2.5e-4, 1e-3, 4e-3] {
                    for theta in [0.125, 0.5, 1.0] {
                        let e = oscillator_exponential::<N>(c, w * w, h, theta);
                        let reference = expm_fixed(&augmented::<N>(c, w * w, h, theta));
                        let err = column_error(&e, &reference, balance_scale(w * w));
                        assert!(
                            err.is_finite(),
                            "f {f_hz} Hz, zeta {zeta}, h {h}, theta {theta}"
                        );
                        worst = worst.max(err);
                    }
                }
            }
        }
        worst
    }

    /// Equal to the general balanced scaling and squaring of the whole augmented matrix, for
    /// 3 and 4 collocation nodes (and the dense output's one input fewer), over rigid to
    /// 9 kHz modes, undamped to overdamped, steps of 0.1 µs to 4 ms and fractions 1/8 to 1.
    #[test]
    fn matches_the_general_exponential() {
        let worst = [
            worst_against_expm::<5>(),
            worst_against_expm::<6>(),
            worst_against_expm::<7>(),
        ];
        for w in worst {
            assert!(w < 1e-12, "largest relative column difference {worst:?}");
        }
    }

    /// An undamped mode against the closed form (see [`undamped_closed_form_error`]).
    #[test]
    fn matches_the_undamped_closed_form() {
        let worst = undamped_closed_form_error(|w, h| {
            let e = oscillator_exponential::<6>(0.0, w * w, h, 1.0);
            [[e[0][0], e[0][1], e[0][2]], [e[1][0], e[1][1], e[1][2]]]
        });
        assert!(worst < 1e-11, "largest relative error {worst:e}");
    }

    /// A rigid undamped mode is a double integrator: q = τ² θ^k / (k + 2)! … exactly
    /// polynomial, Y_k = (θ^k τ² / (k + 2)!, θ^k τ / (k + 1)!).
    #[test]
    fn rigid_mode_is_a_double_integrator() {
        let (h, theta) = (2e-3, 0.5);
        let tau = h * theta;
        let e = oscillator_exponential::<6>(0.0, 0.0, h, theta);
        assert_eq!(e[0][0], 1.0);
        assert_eq!(e[1][1], 1.0);
        assert!((e[0][1] - tau).abs() < 1e-18);
        for k in 0..4 {
            let q = theta.powi(k as i32) * tau * tau * inverse_factorial(k + 2);
            let p = theta.powi(k as i32) * tau * inverse_factorial(k + 1);
            assert!((e[0][2 + k] - q).abs() < 1e-15 * q, "{k}");
            assert!((e[1][2 + k] - p).abs() < 1e-15 * p, "{k}");
        }
    }
}
