//! Complete elliptic integrals through Carlson's symmetric forms.
//!
//! B. C. Carlson, "Numerical computation of real or complex elliptic integrals",
//! Numerical Algorithms 10 (1995) 13–26: the duplication algorithm for R_F and R_D.
//! With m = e^2 (the parameter), K(e) = R_F(0, 1 - m, 1) and
//! K(e) - E(e) = (m / 3) R_D(0, 1 - m, 1) (DLMF 19.25.1), which keeps K - E accurate as e -> 0.

/// Carlson's R_F(x, y, z), x, y, z >= 0, at most one of them zero.
pub fn carlson_rf(mut x: f64, mut y: f64, mut z: f64) -> f64 {
    for _ in 0..100 {
        let mu = (x + y + z) / 3.0;
        let (dx, dy, dz) = (1.0 - x / mu, 1.0 - y / mu, 1.0 - z / mu);
        if dx.abs().max(dy.abs()).max(dz.abs()) < 1e-4 {
            // Fifth-order Taylor series about the mean (Carlson 1995, eq. 2.2): error < 1e-20.
            let e2 = dx * dy - dz * dz;
            let e3 = dx * dy * dz;
            return (1.0 - e2 / 10.0 + e3 / 14.0 + e2 * e2 / 24.0 - 3.0 * e2 * e3 / 44.0)
                / mu.sqrt();
        }
        let (sx, sy, sz) = (x.sqrt(), y.sqrt(), z.sqrt());
        let lambda = sx * (sy + sz) + sy * sz;
        x = 0.25 * (x + lambda);
        y = 0.25 * (y + lambda);
        z = 0.25 * (z + lambda);
    }
    f64::NAN
}

/// Carlson's R_D(x, y, z) = R_J(x, y, z, z), x, y >= 0 (not both zero), z > 0.
pub fn carlson_rd(mut x: f64, mut y: f64, mut z: f64) -> f64 {
    let mut sum = 0.0;
    let mut scale = 1.0;
    for _ in 0..100 {
        let mu = (x + y + 3.0 * z) / 5.0;
        let (dx, dy, dz) = (1.0 - x / mu, 1.0 - y / mu, 1.0 - z / mu);
        if dx.abs().max(dy.abs()).max(dz.abs()) < 1e-4 {
            // Carlson 1995, eq. 2.29.
            let ea = dx * dy;
            let eb = dz * dz;
            let ec = ea - eb;
            let ed = ea - 6.0 * eb;
            let ee = ed + ec + ec;
            let series = 1.0
                + ed * (-3.0 / 14.0 + 9.0 / 88.0 * ed - 9.0 / 52.0 * dz * ee)
                + dz * (ee / 6.0 + dz * (-9.0 / 22.0 * ec + dz * 3.0 / 26.0 * ea));
            return 3.0 * sum + scale * series / (mu * mu.sqrt());
        }
        let (sx, sy, sz) = (x.sqrt(), y.sqrt(), z.sqrt());
        let lambda = sx * (sy + sz) + sy * sz;
        sum += scale / (sz * (z + lambda));
        scale *= 0.25;
        x = 0.25 * (x + lambda);
        y = 0.25 * (y + lambda);
        z = 0.25 * (z + lambda);
    }
    f64::NAN
}

/// Complete elliptic integral of the first kind K(e), e the modulus (0 <= e < 1).
pub fn ellip_k(e: f64) -> f64 {
    carlson_rf(0.0, 1.0 - e * e, 1.0)
}

/// (K(e) - E(e)) / e^2, finite and accurate down to e = 0 (where it is pi/4).
pub fn k_minus_e_over_e2(e: f64) -> f64 {
    carlson_rd(0.0, 1.0 - e * e, 1.0) / 3.0
}

/// Complete elliptic integral of the second kind E(e).
pub fn ellip_e(e: f64) -> f64 {
    ellip_k(e) - e * e * k_minus_e_over_e2(e)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn limits_at_zero_modulus_are_pi_over_two_and_pi_over_four() {
        assert!((ellip_k(0.0) - PI / 2.0).abs() < 1e-15);
        assert!((ellip_e(0.0) - PI / 2.0).abs() < 1e-15);
        assert!((k_minus_e_over_e2(0.0) - PI / 4.0).abs() < 1e-15);
    }

    #[test]
    fn matches_reference_values_and_legendre_relation() {
        // Abramowitz & Stegun Table 17.1, m = sin^2(45 deg) = 0.5.
        let e = 0.5f64.sqrt();
        assert!((ellip_k(e) - 1.854_074_677_301_372).abs() < 1e-14);
        assert!((ellip_e(e) - 1.350_643_881_047_675).abs() < 1e-14);
        // Legendre's relation E K' + E' K - K K' = pi / 2, for k and its complement k'.
        for &k in &[0.1, 0.3, 0.6, 0.9, 0.99] {
            let kp = (1.0f64 - k * k).sqrt();
            let lhs =
                ellip_e(k) * ellip_k(kp) + ellip_e(kp) * ellip_k(k) - ellip_k(k) * ellip_k(kp);
            assert!((lhs - PI / 2.0).abs() < 1e-13, "k = {k}: {lhs}");
        }
    }
}
