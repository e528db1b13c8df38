//! The wheel tread along its circumference: round, fresh flat, rounded flat or a user profile.
//!
//! The tread is described by its radius r(psi) as a function of the polar angle psi measured
//! from the flat's centre (the defect's reference angle for a profile), in the wheel's x-z
//! plane; the paper's Fig. 4.

use crate::error::ContactError;
use railmodal_numeric::wrap_pi;
use std::f64::consts::PI;
use std::path::Path;
use tables::{Geometry, WheelSurface};

/// The tread shape, checked and ready to evaluate.
#[derive(Clone, Debug)]
pub struct Wheel {
    radius: f64,
    shape: Shape,
}

#[derive(Clone, Debug)]
enum Shape {
    Round,
    /// A chord at distance `apothem` = R cos(beta) from the centre, for |psi| < beta.
    Fresh {
        half_angle: f64,
        apothem: f64,
    },
    /// Deficit (d/2)(1 + cos(2 pi s / L)), s = R psi, for |s| < L/2.
    Rounded {
        length: f64,
        depth: f64,
    },
    /// Periodic piecewise-linear deviation; `angles` start at `angles[0]` and span < 2 pi.
    Profile {
        angles: Vec<f64>,
        deviation: Vec<f64>,
    },
}

impl Wheel {
    /// Build and check the tread of `geometry`.
    pub fn new(geometry: &Geometry) -> Result<Self, ContactError> {
        let r = geometry.wheel_radius_m;
        if !(r > 0.0 && r.is_finite()) {
            return Err(ContactError::invalid(
                "--wheel-radius-m",
                format!("{r} m; must be > 0, e.g. 0.5"),
            ));
        }
        let shape = match &geometry.surface {
            WheelSurface::Round => Shape::Round,
            WheelSurface::FreshFlat { length_m } => {
                let l = *length_m;
                if !(l > 0.0 && l < 2.0 * r) {
                    return Err(ContactError::invalid(
                        "--flat-length-m",
                        format!(
                            "flat length {l} m must lie in (0, {}) m: the chord must be shorter than the wheel \
                             diameter 2 x --wheel-radius-m",
                            2.0 * r
                        ),
                    ));
                }
                let half_angle = (0.5 * l / r).asin();
                Shape::Fresh {
                    half_angle,
                    apothem: r * half_angle.cos(),
                }
            }
            WheelSurface::RoundedFlat { length_m, depth_m } => {
                let (l, d) = (*length_m, *depth_m);
                if !(l > 0.0 && l < PI * r) {
                    return Err(ContactError::invalid(
                        "--flat-length-m",
                        format!("rounded flat length {l} m must lie in (0, {}) m (half the circumference)", PI * r),
                    ));
                }
                if !(d > 0.0 && d < 0.1 * r) {
                    return Err(ContactError::invalid(
                        "--flat-depth-m",
                        format!(
                            "flat depth {d} m must lie in (0, {}) m (a tenth of the wheel radius)",
                            0.1 * r
                        ),
                    ));
                }
                Shape::Rounded {
                    length: l,
                    depth: d,
                }
            }
            WheelSurface::Profile {
                source,
                angles_rad,
                deviation_m,
            } => check_profile(source, angles_rad, deviation_m, r)?,
        };
        Ok(Wheel { radius: r, shape })
    }

    /// Nominal radius R (m).
    pub fn nominal_radius(&self) -> f64 {
        self.radius
    }

    /// Tread radius r(psi) (m) at the angle psi (rad) from the flat's centre.
    pub fn radius(&self, psi: f64) -> f64 {
        let psi = wrap_pi(psi);
        match &self.shape {
            Shape::Round => self.radius,
            Shape::Fresh {
                half_angle,
                apothem,
            } => {
                if psi.abs() < *half_angle {
                    apothem / psi.cos()
                } else {
                    self.radius
                }
            }
            Shape::Rounded { length, depth } => {
                let s = self.radius * psi;
                if s.abs() < 0.5 * length {
                    self.radius - 0.5 * depth * (1.0 + (2.0 * PI * s / length).cos())
                } else {
                    self.radius
                }
            }
            Shape::Profile { angles, deviation } => {
                self.radius + periodic_linear(angles, deviation, psi)
            }
        }
    }

    /// Angles psi (rad) where r(psi) has a slope discontinuity: the fresh flat's edges, or a
    /// profile's nodes. Rigid first touch can sit exactly on one of them.
    pub fn kinks(&self) -> Vec<f64> {
        match &self.shape {
            Shape::Fresh { half_angle, .. } => vec![-half_angle, *half_angle],
            Shape::Profile { angles, .. } => angles.iter().map(|&a| wrap_pi(a)).collect(),
            _ => Vec::new(),
        }
    }

    /// Angles psi (rad) of sharp edges (a fresh flat's ends), where the contact pressure
    /// concentrates and the mesh should have a cell boundary.
    pub fn sharp_edges(&self) -> Vec<f64> {
        match &self.shape {
            Shape::Fresh { half_angle, .. } => vec![-half_angle, *half_angle],
            _ => Vec::new(),
        }
    }

    /// Range [min, max] of r(psi) - R over the circumference (m).
    pub fn deviation_range(&self) -> (f64, f64) {
        match &self.shape {
            Shape::Round => (0.0, 0.0),
            Shape::Fresh { apothem, .. } => (apothem - self.radius, 0.0),
            Shape::Rounded { depth, .. } => (-depth, 0.0),
            Shape::Profile { deviation, .. } => deviation
                .iter()
                .fold((0.0f64, 0.0f64), |(lo, hi), &d| (lo.min(d), hi.max(d))),
        }
    }

    /// Half-angle (rad) of the part of the circumference that departs from the round wheel;
    /// pi for a profile.
    pub fn defect_half_angle(&self) -> f64 {
        match &self.shape {
            Shape::Round => 0.0,
            Shape::Fresh { half_angle, .. } => *half_angle,
            Shape::Rounded { length, .. } => 0.5 * length / self.radius,
            Shape::Profile { .. } => PI,
        }
    }
}

/// Linear interpolation of the periodic data (angles, values) at `a`.
fn periodic_linear(angles: &[f64], values: &[f64], a: f64) -> f64 {
    let start = angles[0];
    let t = start + (a - start).rem_euclid(2.0 * PI);
    let n = angles.len();
    // First node strictly greater than t.
    let k = angles.partition_point(|&x| x <= t);
    let (a0, v0, a1, v1) = if k == 0 || k == n {
        // Between the last node and the first node plus 2 pi.
        (angles[n - 1], values[n - 1], start + 2.0 * PI, values[0])
    } else {
        (angles[k - 1], values[k - 1], angles[k], values[k])
    };
    v0 + (v1 - v0) * (t - a0) / (a1 - a0)
}

fn check_profile(
    source: &str,
    angles: &[f64],
    deviation: &[f64],
    radius: f64,
) -> Result<Shape, ContactError> {
    let what = format!("profile {source}");
    if angles.len() < 3 || angles.len() != deviation.len() {
        return Err(ContactError::invalid(
            what,
            format!(
                "{} angles and {} deviations; need at least 3 rows of (angle_rad, radius_deviation_m)",
                angles.len(),
                deviation.len()
            ),
        ));
    }
    if let Some(w) = angles.windows(2).position(|w| !(w[1] > w[0])) {
        return Err(ContactError::invalid(
            what,
            format!(
                "angles must increase strictly; row {} ({}) follows {}",
                w + 2,
                angles[w + 1],
                angles[w]
            ),
        ));
    }
    if !(angles[angles.len() - 1] - angles[0] < 2.0 * PI) {
        return Err(ContactError::invalid(
            what,
            "the angles span 2 pi or more; give one revolution without repeating the first angle",
        ));
    }
    if let Some(d) = deviation
        .iter()
        .find(|d| !(d.is_finite() && d.abs() < 0.1 * radius))
    {
        return Err(ContactError::invalid(
            what,
            format!(
                "radius deviation {d} m; allowed |deviation| < {} m (a tenth of the radius)",
                0.1 * radius
            ),
        ));
    }
    Ok(Shape::Profile {
        angles: angles.to_vec(),
        deviation: deviation.to_vec(),
    })
}

/// Read a wheel profile CSV with the columns `angle_rad,radius_deviation_m` (a header row is
/// required; `#` starts a comment line). Positive deviation is material added.
pub fn read_profile_csv(path: &Path) -> Result<WheelSurface, ContactError> {
    let text = std::fs::read_to_string(path).map_err(|e| ContactError::io("reading", path, e))?;
    let (angles, deviation) =
        parse_profile_csv(&text, &format!("--profile-csv {}", path.display()))?;
    Ok(WheelSurface::Profile {
        source: path.display().to_string(),
        angles_rad: angles,
        deviation_m: deviation,
    })
}

/// The (angle, deviation) columns of a wheel profile CSV text (see [`read_profile_csv`]); `what`
/// names the file in errors, which give the line number.
fn parse_profile_csv(text: &str, what: &str) -> Result<(Vec<f64>, Vec<f64>), ContactError> {
    let invalid =
        |line: usize, msg: String| ContactError::invalid(what, format!("line {line}: {msg}"));
    let mut rows = tables::csv_records(text).map(|row| row.map_err(|e| invalid(e.line, e.message)));
    let header = rows
        .next()
        .ok_or_else(|| ContactError::invalid(what, "the file is empty"))??;
    if !header.fields.iter().eq(["angle_rad", "radius_deviation_m"]) {
        return Err(ContactError::invalid(
            what,
            format!(
                "header is {:?}; expected the columns angle_rad,radius_deviation_m",
                header.fields.iter().collect::<Vec<_>>()
            ),
        ));
    }
    let (mut angles, mut deviation) = (Vec::new(), Vec::new());
    for row in rows {
        let row = row?;
        let f = &row.fields;
        if f.len() != 2 {
            return Err(invalid(
                row.line,
                format!("expected 2 fields, found {}", f.len()),
            ));
        }
        let parse = |s: &str| s.parse::<f64>().ok().filter(|v| v.is_finite());
        match (parse(&f[0]), parse(&f[1])) {
            (Some(a), Some(d)) => {
                angles.push(a);
                deviation.push(d);
            }
            _ => {
                return Err(invalid(
                    row.line,
                    format!("'{}' is not two finite numbers", row.joined()),
                ));
            }
        }
    }
    Ok((angles, deviation))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wheel(surface: WheelSurface) -> Wheel {
        let mut g = Geometry::paper();
        g.surface = surface;
        Wheel::new(&g).unwrap()
    }

    #[test]
    fn fresh_flat_is_an_exact_chord() {
        let w = wheel(WheelSurface::FreshFlat { length_m: 0.0927 });
        let beta = (0.0927f64 / 2.0 / 0.5).asin();
        // Every point of the chord lies on the line z = -R cos(beta) in the wheel frame.
        for k in 0..=20 {
            let psi = -beta + 2.0 * beta * k as f64 / 20.0;
            let z = w.radius(psi) * psi.cos();
            assert!((z - 0.5 * beta.cos()).abs() < 1e-15);
        }
        assert_eq!(w.radius(beta + 1e-9), 0.5);
        assert!((w.deviation_range().0 + 0.5 * (1.0 - beta.cos())).abs() < 1e-15);
    }

    #[test]
    fn rounded_flat_deficit_is_the_raised_cosine() {
        let w = wheel(WheelSurface::RoundedFlat {
            length_m: 0.15,
            depth_m: 2e-3,
        });
        assert!((w.radius(0.0) - (0.5 - 2e-3)).abs() < 1e-15);
        let s = 0.0375; // quarter length: deficit d/2
        assert!((w.radius(s / 0.5) - (0.5 - 1e-3)).abs() < 1e-15);
        assert_eq!(w.radius(0.075 / 0.5 + 1e-12), 0.5);
    }

    #[test]
    fn profile_interpolates_periodically() {
        let w = wheel(WheelSurface::Profile {
            source: "test".into(),
            angles_rad: vec![-1.0, 0.0, 1.0],
            deviation_m: vec![0.0, -1e-3, 0.0],
        });
        assert!((w.radius(0.5) - (0.5 - 0.5e-3)).abs() < 1e-15);
        // Between the last node (1 rad) and the first + 2 pi the deviation is 0.
        assert_eq!(w.radius(3.0), 0.5);
        assert!((w.radius(0.5 + 2.0 * PI) - w.radius(0.5)).abs() < 1e-15);
    }

    /// Comments (indented or not) and blank lines are skipped, fields trimmed, the columns read
    /// in order.
    #[test]
    fn profile_csv_is_read_by_columns() {
        let text = "# measured\nangle_rad, radius_deviation_m\n  # first point\n-0.1,0\n\n0.0 , -1e-4\n0.1,0\n";
        let (a, d) = parse_profile_csv(text, "p.csv").unwrap();
        assert_eq!(a, [-0.1, 0.0, 0.1]);
        assert_eq!(d, [0.0, -1e-4, 0.0]);
    }

    /// A malformed file is refused naming the file, the line and what was wrong.
    #[test]
    fn malformed_profile_csv_names_the_file_and_line() {
        let cases = [
            ("", "empty"),
            ("angle,dev\n0,0\n", "header"),
            (
                "angle_rad,radius_deviation_m\n0,0\n# c\n0.1,x\n",
                "line 4: '0.1,x' is not two",
            ),
            (
                "angle_rad,radius_deviation_m\n0,0\n0.1,0,2\n",
                "line 3: expected 2 fields, found 3",
            ),
            ("angle_rad,radius_deviation_m\n0,inf\n", "line 2"),
        ];
        for (text, expect) in cases {
            let e = parse_profile_csv(text, "--profile-csv w.csv")
                .unwrap_err()
                .to_string();
            assert!(e.contains("w.csv") && e.contains(expect), "{text:?}: {e}");
        }
    }

    #[test]
    fn flat_longer_than_the_diameter_is_refused_with_the_flag_name() {
        let mut g = Geometry::paper();
        g.surface = WheelSurface::FreshFlat { length_m: 1.5 };
        let e = Wheel::new(&g).unwrap_err().to_string();
        assert!(
            e.contains("--flat-length-m") && e.contains("diameter"),
            "{e}"
        );
    }
}
