//! Gauss–Legendre quadrature: the one rule of the crate, for the ballast's bed along the
//! sleeper, the energy audit, the residual flexibility's projections, the FE element
//! integrals and checks of analytic integrals.

/// Nodes and weights of the `n`-point Gauss–Legendre rule on [-1, 1] (exact for polynomials of
/// degree ≤ 2n − 1). Nodes by Newton's method on P_n from the first guess
/// cos(π (i + 3/4) / (n + 1/2)) (as in Numerical Recipes, 3rd ed., §4.6); weights
/// w_i = 2 / ((1 − x_i²) P_n'(x_i)²). Accurate to ~1e-15 for n up to a few hundred.
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut nodes = vec![0.0; n];
    let mut weights = vec![0.0; n];
    for i in 0..n.div_ceil(2) {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (p, d) = legendre_and_derivative(n, x);
            dp = d;
            let dx = p / d;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let (_, d) = legendre_and_derivative(n, x);
        dp = if d.is_finite() { d } else { dp };
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        nodes[i] = -x;
        nodes[n - 1 - i] = x;
        weights[i] = w;
        weights[n - 1 - i] = w;
    }
    (nodes, weights)
}

/// P_n(x) and P_n'(x) by the three-term recurrence.
fn legendre_and_derivative(n: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    if n == 0 {
        return (1.0, 0.0);
    }
    for k in 2..=n {
        let kf = k as f64;
        let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
        p0 = p1;
        p1 = p2;
    }
    let d = n as f64 * (x * p1 - p0) / (x * x - 1.0);
    (p1, d)
}

/// ∫_a^b f by a composite Gauss–Legendre rule: `panels` equal panels of `points` nodes each.
pub fn integrate(f: impl Fn(f64) -> f64, a: f64, b: f64, panels: usize, points: usize) -> f64 {
    let (xs, ws) = gauss_legendre(points);
    let h = (b - a) / panels as f64;
    let mut sum = 0.0;
    for p in 0..panels {
        let mid = a + (p as f64 + 0.5) * h;
        let part: f64 = xs
            .iter()
            .zip(&ws)
            .map(|(x, w)| w * f(mid + 0.5 * h * x))
            .sum();
        sum += 0.5 * h * part;
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An n-point rule integrates x^k exactly for k ≤ 2n − 1 (to 1e-14).
    #[test]
    fn exact_for_polynomials_up_to_degree_2n_minus_1() {
        for n in [1, 2, 3, 4, 7, 16, 40] {
            let (x, w) = gauss_legendre(n);
            for k in 0..2 * n {
                let got: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(k as i32)).sum();
                let exact = if k % 2 == 1 {
                    0.0
                } else {
                    2.0 / (k as f64 + 1.0)
                };
                assert!((got - exact).abs() < 1e-14, "n {n} k {k}: {got} vs {exact}");
            }
        }
    }

    /// The two- and three-point rules in closed form (nodes ascending).
    #[test]
    fn gauss_legendre_has_the_known_two_and_three_point_rules() {
        let (x, w) = gauss_legendre(2);
        let r = 1.0 / 3f64.sqrt();
        assert!((x[0] + r).abs() < 1e-15 && (x[1] - r).abs() < 1e-15);
        assert!((w[0] - 1.0).abs() < 1e-15 && (w[1] - 1.0).abs() < 1e-15);
        let (x, w) = gauss_legendre(3);
        let s = 0.6f64.sqrt();
        assert!((x[0] + s).abs() < 1e-15 && x[1].abs() < 1e-15 && (x[2] - s).abs() < 1e-15);
        assert!((w[0] - 5.0 / 9.0).abs() < 1e-15 && (w[1] - 8.0 / 9.0).abs() < 1e-15);
    }

    /// Composite rule on a smooth oscillatory integrand: ∫_0^π sin = 2 to 1e-13.
    #[test]
    fn composite_rule_integrates_sine() {
        let got = integrate(f64::sin, 0.0, std::f64::consts::PI, 3, 8);
        assert!((got - 2.0).abs() < 1e-13);
    }
}
