//! Angles on the wheel's circumference.

use std::f64::consts::PI;

/// Wrap an angle (rad) into (-pi, pi]; an angle already there is returned unchanged (bit for
/// bit).
pub fn wrap_pi(a: f64) -> f64 {
    if a > -PI && a <= PI {
        return a;
    }
    let w = a.rem_euclid(2.0 * PI);
    if w > PI {
        w - 2.0 * PI
    } else {
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    #[test]
    fn wrap_lands_in_the_half_open_interval_and_keeps_angles_there() {
        assert_eq!(wrap_pi(PI), PI);
        assert_eq!(wrap_pi(-PI), PI);
        assert_eq!(wrap_pi(0.3), 0.3);
        for k in -5..=5 {
            for &a in &[-3.0, -0.1, 0.0, 0.7, 3.1] {
                let w = wrap_pi(a + k as f64 * TAU);
                assert!(w > -PI && w <= PI, "{a} + {k} 2pi -> {w}");
                assert!((w - a).abs() < 1e-12, "{a} + {k} 2pi -> {w}");
            }
        }
    }
}
