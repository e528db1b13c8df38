//! Rigid wheel–rail geometry: the first-touch point, the rigid drop eta(alpha) and the
//! undeformed gap h(x, y) over a box (the paper's Fig. 4).
//!
//! Frame: the wheel centre's vertical projection on the rail is the origin, x along the rail
//! in the direction of travel, y transverse, z up; the undeformed rail top is z = 0 at y = 0.
//! A wheel point at polar angle phi (measured from the downward vertical, positive towards
//! +x) lies at (r sin phi, -r cos phi) from the centre, with r = r(phi + alpha): at wheel angle
//! alpha the flat's centre sits at phi = -alpha, behind the bottom once the wheel has rolled on.
//!
//! The wheel centre height when the rigid wheel touches the rigid rail is
//! z_c(alpha) = max_phi r(phi + alpha) cos(phi), so eta(alpha) = R - z_c(alpha) (exact, no
//! small-angle approximation). Across the tread a wheel of transverse radius R_w loses
//! R_w - sqrt(R_w^2 - y^2) of radius, and the rail crown of radius R_c falls by
//! R_c - sqrt(R_c^2 - y^2).

use crate::error::ContactError;
use crate::mesh::{BoundingBox, Grid};
use crate::wheel::Wheel;
use railmodal_numeric::{brent_root, golden_max, wrap_pi};
use tables::Geometry;

/// Rigid contact geometry of one wheel and rail.
#[derive(Clone, Debug)]
pub struct ContactGeometry {
    wheel: Wheel,
    transverse_radius: f64,
    crown_radius: f64,
}

/// Where and how the rigid wheel first touches the rigid rail at one angle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidTouch {
    /// Wheel angle alpha (rad).
    pub alpha: f64,
    /// Wheel centre height above the rail top z_c (m).
    pub centre_height: f64,
    /// Rigid drop eta = R - z_c (m).
    pub rigid_drop: f64,
    /// Polar angle phi of the first-touch point (rad).
    pub phi: f64,
    /// x of the first-touch point (m): the rigid pressure-centre offset.
    pub x: f64,
}

impl ContactGeometry {
    /// Check `geometry` and build the rigid geometry.
    pub fn new(geometry: &Geometry) -> Result<Self, ContactError> {
        let wheel = Wheel::new(geometry)?;
        let rw = geometry.wheel_transverse_radius_m;
        if !(rw > 0.0) || rw.is_nan() {
            return Err(ContactError::invalid(
                "--wheel-transverse-radius-m",
                format!("{rw} m; must be > 0, or inf for a cylindrical tread"),
            ));
        }
        let rc = geometry.rail_crown_radius_m;
        if !(rc > 0.0 && rc.is_finite()) {
            return Err(ContactError::invalid(
                "--rail-crown-radius-m",
                format!("{rc} m; must be > 0 and finite, e.g. 0.3"),
            ));
        }
        Ok(ContactGeometry {
            wheel,
            transverse_radius: rw,
            crown_radius: rc,
        })
    }

    /// The wheel tread.
    pub fn wheel(&self) -> &Wheel {
        &self.wheel
    }

    /// Loss of wheel radius at lateral position y (m).
    fn tread_drop(&self, y: f64) -> f64 {
        if self.transverse_radius.is_infinite() {
            0.0
        } else {
            let r = self.transverse_radius;
            r - (r * r - y * y).max(0.0).sqrt()
        }
    }

    /// Height of the rail surface at lateral position y (m), <= 0.
    fn rail_height(&self, y: f64) -> f64 {
        let r = self.crown_radius;
        -(r - (r * r - y * y).max(0.0).sqrt())
    }

    /// Depth r(phi + alpha) cos(phi) of the wheel point at polar angle phi below the centre.
    fn reach(&self, alpha: f64, phi: f64) -> f64 {
        self.wheel.radius(phi + alpha) * phi.cos()
    }

    /// Angular window |phi| <= W that can hold the lowest wheel point.
    fn search_window(&self) -> f64 {
        let r = self.wheel.nominal_radius();
        let (lo, hi) = self.wheel.deviation_range();
        // r(phi) cos(phi) <= (R + hi) cos(phi) < R + lo for |phi| beyond this angle.
        let w = ((r + lo) / (r + hi)).clamp(-1.0, 1.0).acos();
        (w + 1e-3).min(1.0)
    }

    /// First touch of the rigid wheel at angle `alpha` (rad): maximise r(phi+alpha) cos(phi).
    pub fn rigid_touch(&self, alpha: f64) -> RigidTouch {
        let w = self.search_window();
        // Samples 0.2 mrad apart or closer; the maximum is then refined between neighbours.
        let n = ((2.0 * w / 2e-4).ceil() as usize).clamp(200, 4000);
        let step = 2.0 * w / n as f64;
        let mut best = (0.0, self.reach(alpha, 0.0));
        for k in 0..=n {
            let phi = -w + k as f64 * step;
            let z = self.reach(alpha, phi);
            if z > best.1 {
                best = (phi, z);
            }
        }
        // Refine inside the bracketing samples (the function is smooth between kinks).
        let refined = golden_max(
            |p| self.reach(alpha, p),
            best.0 - step,
            best.0 + step,
            1e-13,
        );
        let refined = (refined, self.reach(alpha, refined));
        if refined.1 > best.1 {
            best = refined;
        }
        // The maximum may sit exactly on a kink (a fresh flat's edge).
        for psi in self.wheel.kinks() {
            let phi = wrap_pi(psi - alpha);
            if phi.abs() <= w {
                let z = self.reach(alpha, phi);
                if z > best.1 {
                    best = (phi, z);
                }
            }
        }
        let (phi, zc) = best;
        RigidTouch {
            alpha,
            centre_height: zc,
            rigid_drop: self.wheel.nominal_radius() - zc,
            phi,
            x: self.wheel.radius(phi + alpha) * phi.sin(),
        }
    }

    /// x (m) of the tread's sharp edges on the lower half of the wheel at `touch`.
    pub fn sharp_edges_x(&self, touch: &RigidTouch) -> Vec<f64> {
        self.wheel
            .sharp_edges()
            .into_iter()
            .map(|psi| wrap_pi(psi - touch.alpha))
            .filter(|phi| phi.abs() < 0.5 * std::f64::consts::PI)
            .map(|phi| self.wheel.radius(phi + touch.alpha) * phi.sin())
            .collect()
    }

    /// Height above z = 0 of the lower wheel surface at (x, y), wheel centre at `touch`.
    fn wheel_surface(&self, touch: &RigidTouch, x: f64, y: f64) -> f64 {
        let shift = self.tread_drop(y);
        let r0 = self.wheel.nominal_radius();
        if self.wheel.deviation_range().1 == 0.0 && x.abs() < r0 - shift {
            // Where the round wheel's angle asin(x / (R - shift)) lies off the defect, it is
            // the root of [`Self::wheel_surface_by_root`] (the lower surface is a graph over
            // x): the closed form, without the root search (most of the samples of the
            // interpenetration box).
            let phi = (x / (r0 - shift)).asin();
            if self.wheel.radius(phi + touch.alpha) == r0 {
                return touch.centre_height - (r0 - shift) * phi.cos();
            }
        }
        self.wheel_surface_by_root(touch, x, shift)
    }

    /// [`Self::wheel_surface`] by a root search for the angle phi of the surface point above
    /// x, for the tread lowered by `shift` (m) at this y.
    fn wheel_surface_by_root(&self, touch: &RigidTouch, x: f64, shift: f64) -> f64 {
        let r0 = self.wheel.nominal_radius();
        let (lo, hi) = self.wheel.deviation_range();
        let rho = |phi: f64| self.wheel.radius(phi + touch.alpha) - shift;
        // rho(phi) sin(phi) = x: phi lies where sin(phi) is between x/rho_max and x/rho_min.
        let (rmin, rmax) = (r0 + lo - shift, r0 + hi - shift);
        let s1 = (x / rmax).clamp(-1.0, 1.0).asin();
        let s2 = (x / rmin).clamp(-1.0, 1.0).asin();
        let (a, b) = (s1.min(s2) - 1e-12, s1.max(s2) + 1e-12);
        let phi = brent_root(|p| rho(p) * p.sin() - x, a, b, 1e-15);
        touch.centre_height - rho(phi) * phi.cos()
    }

    /// Undeformed gap h(x, y) >= 0 between wheel and rail (m), zero at the first touch.
    pub fn gap_at(&self, touch: &RigidTouch, x: f64, y: f64) -> f64 {
        self.wheel_surface(touch, x, y) - self.rail_height(y)
    }

    /// The gap at every cell centre of `grid` (cells numbered `iy * nx + ix`).
    pub fn gap_on(&self, touch: &RigidTouch, grid: &Grid) -> Vec<f64> {
        let mut h = Vec::with_capacity(grid.len());
        if self.transverse_radius.is_infinite() {
            // The wheel surface does not depend on y: one root solve per column.
            let wheel: Vec<f64> = (0..grid.nx)
                .map(|ix| self.wheel_surface(touch, grid.x(ix), 0.0))
                .collect();
            for iy in 0..grid.ny {
                let rail = self.rail_height(grid.y(iy));
                h.extend(wheel.iter().map(|w| w - rail));
            }
        } else {
            for iy in 0..grid.ny {
                for ix in 0..grid.nx {
                    h.push(self.gap_at(touch, grid.x(ix), grid.y(iy)));
                }
            }
        }
        h
    }

    /// Bounding box of the rigid interpenetration region {h(x, y) < depth}.
    ///
    /// h grows away from y = 0 at every x (the crown falls, the tread rises), so the x extent
    /// is that of h(x, 0) < depth, and the y extent is that at the first-touch point.
    pub fn interpenetration_box(&self, touch: &RigidTouch, depth: f64) -> BoundingBox {
        let r = self.wheel.nominal_radius();
        let half_span = r * (self.wheel.defect_half_angle().min(0.5) + (2.0 * depth / r).sqrt())
            + 4.0 * (2.0 * r * depth).sqrt();
        // Samples at most 0.1 mm apart; the boundary is then found by root finding.
        let n = ((2.0 * half_span / 1e-4).ceil() as usize).clamp(100, 4000);
        let step = 2.0 * half_span / n as f64;
        let inside = |x: f64| self.gap_at(touch, x, 0.0) < depth;
        let (mut first, mut last) = (None, None);
        for k in 0..=n {
            let x = touch.x - half_span + k as f64 * step;
            if inside(x) {
                first.get_or_insert(k);
                last = Some(k);
            }
        }
        let x_at = |k: usize| touch.x - half_span + k as f64 * step;
        let (x0, x1) = match (first, last) {
            (Some(f), Some(l)) => {
                let g = |x: f64| self.gap_at(touch, x, 0.0) - depth;
                let lo = if f == 0 {
                    x_at(0)
                } else {
                    brent_root(g, x_at(f - 1), x_at(f), 1e-12)
                };
                let hi = if l == n {
                    x_at(n)
                } else {
                    brent_root(g, x_at(l), x_at(l + 1), 1e-12)
                };
                (lo, hi)
            }
            _ => (touch.x - step, touch.x + step),
        };
        let gy = |y: f64| self.gap_at(touch, touch.x, y) - depth;
        let ymax = 0.9 * self.crown_radius;
        let y1 = if gy(ymax) < 0.0 {
            ymax
        } else {
            brent_root(gy, 0.0, ymax, 1e-12)
        };
        BoundingBox {
            x: [x0, x1],
            y: [-y1, y1],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tables::WheelSurface;

    fn geometry(surface: WheelSurface) -> ContactGeometry {
        let mut g = Geometry::paper();
        g.surface = surface;
        ContactGeometry::new(&g).unwrap()
    }

    #[test]
    fn round_wheel_has_zero_rigid_drop_at_every_angle() {
        let g = geometry(WheelSurface::Round);
        for k in -10..=10 {
            let t = g.rigid_touch(k as f64 * 0.3);
            assert!(t.rigid_drop.abs() < 1e-15, "eta = {}", t.rigid_drop);
            assert!(t.x.abs() < 1e-12);
        }
    }

    #[test]
    fn fresh_flat_drop_matches_the_chord_closed_form() {
        // |alpha| < beta: the lower flat edge touches, z_c = R cos(beta - |alpha|);
        // |alpha| >= beta: the round tread touches, eta = 0.
        let (r, l) = (0.5f64, 0.0927f64);
        let beta = (0.5 * l / r).asin();
        let g = geometry(WheelSurface::FreshFlat { length_m: l });
        for k in -60..=60 {
            let alpha = (k as f64 * 0.2).to_radians();
            let exact = if alpha.abs() < beta {
                r * (1.0 - (beta - alpha.abs()).cos())
            } else {
                0.0
            };
            let t = g.rigid_touch(alpha);
            assert!(
                (t.rigid_drop - exact).abs() < 1e-14,
                "alpha {alpha}: {} vs {exact}",
                t.rigid_drop
            );
        }
        // Full flat contact: eta is the flat's depth R(1 - cos beta).
        let t = g.rigid_touch(0.0);
        assert!((t.rigid_drop - r * (1.0 - beta.cos())).abs() < 1e-15);
    }

    #[test]
    fn fresh_flat_touches_at_the_trailing_edge_after_the_centre_passed() {
        // alpha > 0: the flat's centre is behind the contact, its front edge touches ahead.
        let (r, l) = (0.5f64, 0.0927f64);
        let beta = (0.5 * l / r).asin();
        let g = geometry(WheelSurface::FreshFlat { length_m: l });
        let alpha = 2f64.to_radians();
        let t = g.rigid_touch(alpha);
        assert!((t.phi - (beta - alpha)).abs() < 1e-12);
        assert!((t.x - r * (beta - alpha).sin()).abs() < 1e-12);
    }

    #[test]
    fn gap_is_nonnegative_and_zero_at_the_first_touch() {
        let g = geometry(WheelSurface::RoundedFlat {
            length_m: 0.15,
            depth_m: 2.15e-3,
        });
        for &alpha in &[-0.1, -0.03, 0.0, 0.05] {
            let t = g.rigid_touch(alpha);
            assert!(g.gap_at(&t, t.x, 0.0).abs() < 1e-14);
            for i in -20..=20 {
                for j in -5..=5 {
                    let h = g.gap_at(&t, t.x + i as f64 * 1e-3, j as f64 * 1e-3);
                    assert!(h >= -1e-15, "h = {h}");
                }
            }
        }
    }

    #[test]
    fn round_wheel_gap_is_the_exact_two_circle_gap() {
        let mut geo = Geometry::paper();
        geo.surface = WheelSurface::Round;
        geo.wheel_transverse_radius_m = 0.8;
        let g = ContactGeometry::new(&geo).unwrap();
        let t = g.rigid_touch(0.0);
        let (x, y) = (0.006, -0.004);
        let rho = 0.5 - (0.8 - (0.64f64 - y * y).sqrt());
        let exact = 0.5 - (rho * rho - x * x).sqrt() + (0.3 - (0.09f64 - y * y).sqrt());
        assert!((g.gap_at(&t, x, y) - exact).abs() < 1e-15);
    }

    #[test]
    fn closed_form_surface_off_the_defect_equals_the_root_search() {
        // Both flat kinds, across the defect and the round tread around it, at two angles
        // and off the crown (y != 0 lowers the tread).
        for surface in [
            WheelSurface::FreshFlat { length_m: 0.0927 },
            WheelSurface::RoundedFlat {
                length_m: 0.15,
                depth_m: 0.00215,
            },
        ] {
            let g = geometry(surface.clone());
            for alpha in [0.0, 0.07] {
                let t = g.rigid_touch(alpha);
                for k in -60..=60 {
                    let (x, y) = (t.x + k as f64 * 2e-3, 1e-3 * (k % 5) as f64);
                    let shift = g.tread_drop(y);
                    let (fast, root) = (
                        g.wheel_surface(&t, x, y),
                        g.wheel_surface_by_root(&t, x, shift),
                    );
                    assert!(
                        (fast - root).abs() < 1e-14,
                        "{surface:?} x {x}: {fast} vs {root}"
                    );
                }
            }
        }
    }

    #[test]
    fn interpenetration_box_of_round_wheel_is_the_circle_section() {
        let g = geometry(WheelSurface::Round);
        let t = g.rigid_touch(0.0);
        let d = 1e-4;
        let b = g.interpenetration_box(&t, d);
        // x: 0.5 - sqrt(0.25 - x^2) = d; y: 0.3 - sqrt(0.09 - y^2) = d.
        let xe = (0.25f64 - (0.5 - d) * (0.5 - d)).sqrt();
        let ye = (0.09f64 - (0.3 - d) * (0.3 - d)).sqrt();
        assert!((b.x[1] - xe).abs() < 1e-10 && (b.x[0] + xe).abs() < 1e-10);
        assert!((b.y[1] - ye).abs() < 1e-10);
    }
}
