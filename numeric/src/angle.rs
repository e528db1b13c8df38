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

/// Wrap an angle (rad) into (-pi, pi] as pi − ((pi − a) mod 2pi): the wrap the simulator's
/// wheel irregularities are computed with. It rounds every angle, also one already in range
/// (by about an ulp of pi: 0.1 comes back 3.6e-16 off), which [`wrap_pi`] does not; the
/// simulator keeps it so that its outputs stay what they were (changing it changes the
/// round-off of every flat run).
pub fn wrap_pi_by_reflection(a: f64) -> f64 {
    PI - (PI - a).rem_euclid(2.0 * PI)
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

    /// The reflection form lands in (-pi, pi] too, within rounding of [`wrap_pi`].
    #[test]
    fn reflection_wrap_lands_in_the_half_open_interval() {
        assert_eq!(wrap_pi_by_reflection(PI), PI);
        assert!((wrap_pi_by_reflection(-PI) - PI).abs() < 1e-15);
        for k in -5..=5 {
            for &a in &[-3.0, -0.1, 0.0, 0.7, 3.1] {
                let w = wrap_pi_by_reflection(a + k as f64 * TAU);
                assert!(w > -PI && w <= PI, "{a} + {k} 2pi -> {w}");
                assert!((w - wrap_pi(a + k as f64 * TAU)).abs() < 1e-12);
            }
        }
    }
}
