//! Design quantities: the rail's bending moment under a wheel, the sleepers' bending moments at
//! the rail seat and at the centre, and the ballast force under a sleeper, from the modal state
//! (`summary.json` `impacts`, [`crate::run::impacts`]).
//!
//! # Sign convention
//! z up, so M = EI dψ/dx (rail, Timoshenko: ψ the cross-section rotation) and M = EI u''
//! (sleeper, Euler) are **sagging positive**: tension in the bottom fibre, as under a wheel or
//! at a rail seat; hogging (tension on top, e.g. at a sleeper's centre) is negative. Forces
//! are compression positive (railpad, ballast).
//!
//! # Why not the plain modal sum
//! A point load puts a kink in the bending moment, and its modal series converges like 1/N:
//! measured on the benchmark track under the static wheel load, the plain sum Σ EI ψ'_m q_m of
//! the default 266 elastic rail modes (6 kHz) misses the moment under the wheel by −4.4 % over
//! a sleeper and −6.0 % mid-bay against the FE model (test
//! `static_moments_match_the_fe_model`). The moment is therefore taken by the
//! **mode-acceleration method** (Craig & Kurdila, *Fundamentals of Structural Dynamics*,
//! 2006, §14.4; the moment's counterpart of the displacement's residual flexibility in
//! [`crate::model::residual_flexibility`]): the static moment of the loads acting now, in closed
//! form, plus the dynamic part of the kept modes,
//!
//! ```text
//! M(x, t) = Σ_j F_j M_G(x, ξ_j) + Σ_m EI ψ'_m(x) (q_m − f_m / λ_m²),
//! ```
//!
//! F_j the forces on the beam (z up: pad forces, contact forces with a minus), f_m = Σ_j F_j
//! φ_m(ξ_j) their modal forces and M_G(x, ξ) the static moment at x of a unit upward force at
//! ξ (rail: the free-free beam balanced by its rigid-body inertia, as G of
//! [`crate::model::residual_flexibility`]; sleeper: the free-free beam on the Winkler ballast,
//! Hetényi's finite beam). In statics q_m = f_m / λ_m² and the moment is the exact one of the
//! loads. The dynamic sum of the rail runs over the modes up to
//! [`DYNAMIC_MOMENT_MAX_HZ`] (the modes above respond quasi-statically to a wheel-flat
//! impact; this keeps the per-sample cost small), the sleeper's over all its modes.

use crate::track::beam::BeamSection;
use crate::track::mode_table::{ModeShapes, ModeTable};
use crate::track::rail_modes::{RailModes, DEFAULT_TABLE_SPACING_M};
use crate::track::sleeper_modes::SleeperModes;
use crate::SimError;

/// Rail modes up to this frequency (Hz) enter the dynamic part of the rail moment; the others
/// count by their static response (module docs).
pub const DYNAMIC_MOMENT_MAX_HZ: f64 = 3000.0;

/// Sleepers sampled around each flat wheel: the two on each side of its contact point.
pub const NEAR_SLEEPERS: usize = 4;

/// The first of the [`NEAR_SLEEPERS`] sleepers around `x` (0-based), for seats at `seats_x`.
pub fn near_sleepers(x: f64, seats_x: &[f64]) -> usize {
    let n = seats_x.len();
    let i = seats_x.partition_point(|&b| b <= x);
    i.saturating_sub(NEAR_SLEEPERS / 2)
        .min(n.saturating_sub(NEAR_SLEEPERS))
}

/// One sleeper's design quantities at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SleeperValues {
    /// Bending moment at the rail seats y = ±d_r, rail 0 then rail 1 (N m, sagging +).
    pub seat_moment_nm: [f64; 2],
    /// Bending moment at the centre (N m, sagging +).
    pub centre_moment_nm: f64,
    /// Total ballast force under the sleeper (N, compression +).
    pub ballast_n: f64,
}

/// The design quantities of one flat wheel at one output sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DesignSample {
    /// The wheel's rail (0-based).
    pub rail: usize,
    /// Rail bending moment at the contact point (N m, sagging +).
    pub rail_moment_nm: f64,
    /// The first of the sleepers sampled (0-based; [`near_sleepers`]).
    pub first_sleeper: usize,
    /// Sleepers `first_sleeper ..` in order.
    pub sleepers: [SleeperValues; NEAR_SLEEPERS],
}

impl DesignSample {
    /// Σ_k w_k samples_k (interpolation between sub-points of one step, whose samples share
    /// their rail and sleepers).
    pub fn combine(samples: &[&DesignSample], weights: &[f64]) -> DesignSample {
        let mut out = DesignSample {
            rail: samples[0].rail,
            first_sleeper: samples[0].first_sleeper,
            ..DesignSample::default()
        };
        for (d, w) in samples.iter().zip(weights) {
            out.rail_moment_nm += w * d.rail_moment_nm;
            for (o, v) in out.sleepers.iter_mut().zip(&d.sleepers) {
                o.seat_moment_nm[0] += w * v.seat_moment_nm[0];
                o.seat_moment_nm[1] += w * v.seat_moment_nm[1];
                o.centre_moment_nm += w * v.centre_moment_nm;
                o.ballast_n += w * v.ballast_n;
            }
        }
        out
    }
}

/// The rail's bending moment from its modal state (module docs).
#[derive(Clone, Debug)]
pub struct RailBending {
    /// EI ψ'_m and EI ψ''_m of the dynamic modes.
    table: ModeTable,
    /// 1/λ_m² (0 for the rigid modes, whose ψ' is 0).
    inv_lambda2: Vec<f64>,
    length: f64,
    rho_a: f64,
    rho_i: f64,
    /// c² = 1/(ρA L³/12 + ρI L), the rigid rotation's normalisation.
    c2: f64,
}

/// The bending moments EI dψ/dx of the first `n` rail modes and their slopes, as shapes for
/// [`ModeTable::from_shapes`].
struct MomentShapes<'a> {
    modes: &'a RailModes,
    n: usize,
    ei: f64,
}

impl ModeShapes for MomentShapes<'_> {
    fn mode_count(&self) -> usize {
        self.n
    }

    fn domain(&self) -> (f64, f64) {
        (0.0, self.modes.length())
    }

    fn value_and_slope(&self, mode: usize, x: f64) -> (f64, f64) {
        let (d1, d2) = self.modes.rotation_derivatives(mode, x);
        (self.ei * d1, self.ei * d2)
    }

    fn values_and_slopes(&self, mode: usize, x: f64, h: f64, out: &mut [(f64, f64)]) {
        self.modes.rotation_derivatives_run(mode, x, h, out);
        for o in out.iter_mut() {
            *o = (self.ei * o.0, self.ei * o.1);
        }
    }
}

impl RailBending {
    /// The moments of `modes`, the dynamic part over those up to `max_hz`.
    pub fn new(modes: &RailModes, max_hz: f64) -> Result<Self, SimError> {
        let omega = modes.angular_frequencies();
        let n = omega
            .iter()
            .take_while(|&&w| w <= std::f64::consts::TAU * max_hz)
            .count()
            .max(2);
        let ei = modes.section().bending_stiffness();
        let table =
            ModeTable::from_shapes(&MomentShapes { modes, n, ei }, DEFAULT_TABLE_SPACING_M)?;
        let sec = modes.section();
        let l = modes.length();
        let (rho_a, rho_i) = (sec.mass_per_length(), sec.rotary_inertia_per_length());
        Ok(RailBending {
            table,
            inv_lambda2: omega[..n]
                .iter()
                .map(|&w| if w > 0.0 { 1.0 / (w * w) } else { 0.0 })
                .collect(),
            length: l,
            rho_a,
            rho_i,
            c2: 1.0 / (rho_a * l * l * l / 12.0 + rho_i * l),
        })
    }

    /// Modes in the dynamic part (the first ones of the rail's).
    pub fn modes(&self) -> usize {
        self.inv_lambda2.len()
    }

    /// M_G(x, ξ) (N m per N): the static moment at `x` of a unit upward force at `xi` on the
    /// free-free rail balanced by its rigid-body inertia (the derivative of EI ψ of
    /// [`crate::model::residual_flexibility`]'s closed form; the rigid modes have ψ' = 0):
    /// EI ψ' = ⟨x − ξ⟩ − a x²/2 − b (x³/6 − L x²/4) − m₀ x.
    pub fn static_moment(&self, x: f64, xi: f64) -> f64 {
        let l = self.length;
        let h = xi - 0.5 * l;
        let (a, b, m0) = (1.0 / l, self.rho_a * self.c2 * h, -self.rho_i * self.c2 * h);
        let d = (x - xi).max(0.0);
        let x2 = x * x;
        d - 0.5 * a * x2 - b * (x2 * x / 6.0 - 0.25 * l * x2) - m0 * x
    }

    /// 1/λ_m² of the dynamic modes (0 for the rigid ones).
    pub fn inv_lambda2(&self) -> &[f64] {
        &self.inv_lambda2
    }

    /// Σ_j F_j M_G(x, ξ_j) for the forces `loads` = (ξ, F up), by the sums ΣF, ΣF h(ξ) and
    /// ΣF ⟨x − ξ⟩ ([`Self::static_moment`] is linear in h(ξ) = ξ − L/2).
    pub fn static_moment_of(&self, x: f64, loads: impl IntoIterator<Item = (f64, f64)>) -> f64 {
        let l = self.length;
        let (mut sum, mut sum_h, mut sum_d) = (0.0, 0.0, 0.0);
        for (xi, f) in loads {
            sum += f;
            sum_h += f * (xi - 0.5 * l);
            sum_d += f * (x - xi).max(0.0);
        }
        let x2 = x * x;
        sum_d - 0.5 * sum * x2 / l - self.rho_a * self.c2 * sum_h * (x2 * x / 6.0 - 0.25 * l * x2)
            + self.rho_i * self.c2 * sum_h * x
    }

    /// M(x) (N m, sagging +) from the dynamic modes' q_m − f_m/λ_m² (`residual`, [`Self::modes`]
    /// long) and every force on the rail, `loads` = (ξ, F up); `scratch` holds
    /// [`Self::modes`] values.
    pub fn moment_of_residual(
        &self,
        x: f64,
        residual: &[f64],
        loads: impl IntoIterator<Item = (f64, f64)>,
        scratch: &mut [f64],
    ) -> f64 {
        let n = self.modes();
        self.table.eval_all(x, &mut scratch[..n]);
        let dynamic: f64 = scratch[..n].iter().zip(residual).map(|(c, r)| c * r).sum();
        dynamic + self.static_moment_of(x, loads)
    }

    /// M(x) (N m, sagging +) from the dynamic modes' coordinates `q` and modal forces `f`
    /// (at least [`Self::modes`] long) and every force on the rail, `loads` = (ξ, F up);
    /// `scratch` holds 2 [`Self::modes`] values.
    pub fn moment(
        &self,
        x: f64,
        q: &[f64],
        f: &[f64],
        loads: impl IntoIterator<Item = (f64, f64)>,
        scratch: &mut [f64],
    ) -> f64 {
        let n = self.modes();
        let (residual, rest) = scratch.split_at_mut(n);
        for m in 0..n {
            residual[m] = q[m] - f[m] * self.inv_lambda2[m];
        }
        self.moment_of_residual(x, residual, loads, rest)
    }
}

/// The sleeper's bending moments and ballast force from its modal state (module docs).
#[derive(Clone, Debug)]
pub struct SleeperBending {
    /// EI u''_n at the seats (rail 0, rail 1) and at the centre, `[point][n]`.
    curvature: [Vec<f64>; 3],
    /// u_n at the seats, `[r][n]`.
    seat_shape: [Vec<f64>; 2],
    inv_omega2: Vec<f64>,
    /// M_G at the seats and the centre of a unit upward force at each seat, `[point][r]`.
    static_moment: [[f64; 2]; 3],
    /// (k_w, c_w) ∫ u_0 dy: the ballast force per unit bounce coordinate and rate (the other
    /// modes integrate to zero).
    ballast: (f64, f64),
}

impl SleeperBending {
    /// The sleeper of `modes` with its rail seats at `seats_y` (m from the centre).
    pub fn new(modes: &SleeperModes, seats_y: [f64; 2]) -> Self {
        let ei = modes.section().bending_stiffness();
        let n = modes.len();
        let points = [seats_y[0], seats_y[1], 0.0];
        let curvature = points.map(|y| (0..n).map(|m| ei * modes.curvature(m, y)).collect());
        let seat_shape = seats_y.map(|y| (0..n).map(|m| modes.displacement(m, y)).collect());
        let green = WinklerBeam::new(modes.section(), modes.foundation_modulus(), modes.length());
        let static_moment = points.map(|y| seats_y.map(|eta| green.moment(y, eta)));
        let integral = modes.displacement(0, 0.0) * modes.length();
        SleeperBending {
            curvature,
            seat_shape,
            inv_omega2: modes
                .angular_frequencies()
                .iter()
                .map(|w| 1.0 / (w * w))
                .collect(),
            static_moment,
            ballast: (
                modes.foundation_modulus() * integral,
                modes.foundation_damping() * integral,
            ),
        }
    }

    /// The values from the modal coordinates `q`, their rates `qd` and the two railpad forces
    /// `pads` (N, compression +: down on the sleeper).
    pub fn values(&self, q: &[f64], qd: &[f64], pads: [f64; 2]) -> SleeperValues {
        let mut dynamic = [0.0; 3];
        for m in 0..self.inv_omega2.len() {
            let f = -(self.seat_shape[0][m] * pads[0] + self.seat_shape[1][m] * pads[1]);
            let residual = q[m] - f * self.inv_omega2[m];
            for (d, c) in dynamic.iter_mut().zip(&self.curvature) {
                *d += c[m] * residual;
            }
        }
        let moment = |p: usize| -> f64 {
            dynamic[p] - pads[0] * self.static_moment[p][0] - pads[1] * self.static_moment[p][1]
        };
        SleeperValues {
            seat_moment_nm: [moment(0), moment(1)],
            centre_moment_nm: moment(2),
            ballast_n: -(self.ballast.0 * q[0] + self.ballast.1 * qd[0]),
        }
    }
}

/// The static free-free Euler beam on a Winkler foundation under a point force (Hetényi,
/// *Beams on Elastic Foundation*, 1946, ch. 3): the infinite beam's solution plus the four
/// homogeneous solutions e^{±βy} (cos βy, sin βy) that free both ends (M = V = 0),
/// β = (k/4EI)^¼.
#[derive(Clone, Copy, Debug)]
struct WinklerBeam {
    ei: f64,
    beta: f64,
    half: f64,
}

impl WinklerBeam {
    fn new(section: &BeamSection, modulus: f64, length: f64) -> Self {
        let ei = section.bending_stiffness();
        WinklerBeam {
            ei,
            beta: (modulus / (4.0 * ei)).powf(0.25),
            half: 0.5 * length,
        }
    }

    /// The infinite beam's (M, V) at y for a unit upward force at η:
    /// M = −e^{−βr}(cos βr − sin βr)/(4β), V = sgn(y − η) e^{−βr} cos βr / 2, r = |y − η|.
    fn infinite(&self, y: f64, eta: f64) -> (f64, f64) {
        let b = self.beta;
        let r = (y - eta).abs();
        let (s, c) = (b * r).sin_cos();
        let e = (-b * r).exp();
        let sign = if y >= eta { 1.0 } else { -1.0 };
        (-e * (c - s) / (4.0 * b), sign * 0.5 * e * c)
    }

    /// The n-th derivatives (n = 2: M/EI, 3: V/EI) of the four homogeneous solutions at y:
    /// Re and −Im of λⁿ e^{λy} for λ = β(1 + i), then for λ = β(−1 + i).
    fn homogeneous(&self, y: f64, n: i32) -> [f64; 4] {
        let mut out = [0.0; 4];
        for (k, sigma) in [1.0, -1.0].into_iter().enumerate() {
            let (lr, li) = (sigma * self.beta, self.beta);
            // λⁿ by repeated complex multiplication.
            let (mut pr, mut pi) = (1.0, 0.0);
            for _ in 0..n {
                (pr, pi) = (pr * lr - pi * li, pr * li + pi * lr);
            }
            let mag = (lr * y).exp();
            let (s, c) = (li * y).sin_cos();
            let (er, ei) = (mag * c, mag * s);
            let (vr, vi) = (pr * er - pi * ei, pr * ei + pi * er);
            out[2 * k] = vr;
            out[2 * k + 1] = -vi;
        }
        out
    }

    /// M_G(y, η) (N m per N, sagging +): the moment at y of a unit upward force at η.
    fn moment(&self, y: f64, eta: f64) -> f64 {
        let mut a = [[0.0; 4]; 4];
        let mut rhs = [0.0; 4];
        for (e, end) in [-self.half, self.half].into_iter().enumerate() {
            let (m, v) = self.infinite(end, eta);
            a[2 * e] = self.homogeneous(end, 2).map(|h| self.ei * h);
            a[2 * e + 1] = self.homogeneous(end, 3).map(|h| self.ei * h);
            rhs[2 * e] = -m;
            rhs[2 * e + 1] = -v;
        }
        let c = solve4(a, rhs);
        let h = self.homogeneous(y, 2);
        self.infinite(y, eta).0 + self.ei * (0..4).map(|k| c[k] * h[k]).sum::<f64>()
    }
}

/// x of A x = b (4 × 4, Gaussian elimination with partial pivoting; A regular).
fn solve4(mut a: [[f64; 4]; 4], mut b: [f64; 4]) -> [f64; 4] {
    for c in 0..4 {
        let p = (c..4)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .expect("rows");
        a.swap(p, c);
        b.swap(p, c);
        let pivot = a[c];
        for i in c + 1..4 {
            let f = a[i][c] / pivot[c];
            a[i][c..]
                .iter_mut()
                .zip(&pivot[c..])
                .for_each(|(x, p)| *x -= f * p);
            b[i] -= f * b[c];
        }
    }
    let mut x = [0.0; 4];
    for c in (0..4).rev() {
        let s: f64 = (c + 1..4).map(|k| a[c][k] * x[k]).sum();
        x[c] = (b[c] - s) / a[c][c];
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::TrackSettings;

    /// The closed-form static moment of the free-free rail is the limit of its modal series
    /// Σ EI ψ'_m(x) φ_m(ξ) / λ_m² (away from the load, where it converges fast), and the
    /// plain series with the model's modes misses the moment under the load.
    #[test]
    fn rail_static_moment_is_the_modal_series_limit() {
        let t = TrackSettings::default();
        let l = t.rail_length_m();
        let rail = RailModes::new(&t.rail, l, 600).unwrap();
        let b = RailBending::new(&rail, 1e9).unwrap();
        let ei = t.rail.bending_stiffness();
        let xi = 16.25;
        for x in [15.6, 16.9, 17.2] {
            let series: f64 = (2..rail.len())
                .map(|m| {
                    let w = rail.angular_frequencies()[m];
                    ei * rail.rotation_derivatives(m, x).0 * rail.displacement(m, xi) / (w * w)
                })
                .sum();
            let exact = b.static_moment(x, xi);
            assert!(
                (series - exact).abs() < 2e-3 * exact.abs().max(0.05),
                "x {x}: series {series} closed form {exact}"
            );
        }
        // Free ends carry no moment.
        assert!(b.static_moment(l, xi).abs() < 1e-9);
        assert!(b.static_moment(0.0, xi).abs() < 1e-12);
    }

    /// Hetényi's finite beam is the static limit of the sleeper's modes on the Winkler
    /// foundation: displacement (fast series) through the moment's derivative check, and the
    /// moment at the centre and at the other seat (smooth there) against 400 modes.
    #[test]
    fn winkler_beam_moment_is_the_modal_series_limit() {
        let t = TrackSettings::default();
        let mut t400 = t.clone();
        t400.sleeper_modes = 400.into();
        let modes = t400.sleeper_mode_set().unwrap();
        let green = WinklerBeam::new(modes.section(), modes.foundation_modulus(), modes.length());
        let ei = modes.section().bending_stiffness();
        let eta = t.rail_y_m(0);
        for y in [0.0, t.rail_y_m(1), 0.5 * eta] {
            let series: f64 = (0..modes.len())
                .map(|n| {
                    let w = modes.angular_frequencies()[n];
                    ei * modes.curvature(n, y) * modes.displacement(n, eta) / (w * w)
                })
                .sum();
            let exact = green.moment(y, eta);
            assert!(
                (series - exact).abs() < 2e-3 * exact.abs(),
                "y {y}: series {series} Hetényi {exact}"
            );
        }
        // Free ends.
        assert!(green.moment(modes.length() / 2.0, eta).abs() < 1e-9);
    }

    /// In statics the ballast carries the pad forces: the bounce mode's static coordinate
    /// gives a ballast force equal to their sum.
    #[test]
    fn static_ballast_force_is_the_sum_of_the_pad_forces() {
        let t = TrackSettings::default();
        let modes = t.sleeper_mode_set().unwrap();
        let sb = SleeperBending::new(&modes, [t.rail_y_m(0), t.rail_y_m(1)]);
        let pads = [60e3, 45e3];
        let q: Vec<f64> = (0..modes.len())
            .map(|n| {
                let f = -(modes.displacement(n, t.rail_y_m(0)) * pads[0]
                    + modes.displacement(n, t.rail_y_m(1)) * pads[1]);
                let w = modes.angular_frequencies()[n];
                f / (w * w)
            })
            .collect();
        let v = sb.values(&q, &vec![0.0; q.len()], pads);
        assert!(
            (v.ballast_n / (pads[0] + pads[1]) - 1.0).abs() < 1e-12,
            "{v:?}"
        );
        // Static: the moments are Hetényi's alone; sagging at the seats, hogging at the centre
        // for these loads.
        assert!(
            v.seat_moment_nm[0] > 0.0 && v.centre_moment_nm < 0.0,
            "{v:?}"
        );
    }

    /// Relative difference in %.
    fn pct(a: f64, b: f64) -> f64 {
        100.0 * (a - b) / b.abs()
    }

    /// The benchmark wheelset with its rounded flat at `flat_x`, starting at `start`.
    fn wheelset(start: f64, flat_x: f64) -> crate::run::scenario::Scenario {
        let mut s = crate::run::scenario::Scenario::benchmark();
        s.output.plots = false;
        s.irregularity.flat.kind = tables::FlatKind::Rounded;
        s.irregularity.flat.position_m = flat_x;
        s.run.start_m = Some(start);
        s
    }

    /// Static, wheel over a sleeper and mid-bay: the modal model's rail moment under the
    /// wheel, the sleepers' moments and ballast forces against the FE model's (within 2 %),
    /// and the statics: the rail-seat forces carry the wheel loads, each sleeper's ballast
    /// its two seats' forces.
    #[test]
    fn static_moments_match_the_fe_model() {
        let t = TrackSettings::default();
        for (case, start) in [
            ("over a sleeper", t.sleeper_x_m(25)),
            ("mid-bay", t.sleeper_x_m(25) + 0.5 * t.sleeper_spacing_m),
        ] {
            let s = wheelset(start, 28.0);
            let mut m = crate::model::Model::new(&s).unwrap();
            let st = m.static_equilibrium().unwrap();
            let mut fe = crate::fe::dynamic::FeSimulation::new(&s).unwrap();
            let fst = fe.static_equilibrium().unwrap();
            let (dm, df) = (&st.forces.design[0], &fst.forces.design[0]);
            assert_eq!(dm.first_sleeper, df.first_sleeper);
            let plain: f64 = {
                let rail = RailModes::new(&t.rail, t.rail_length_m(), m.rail_mode_count).unwrap();
                let x = st.forces.contact_x_m[0];
                (2..m.rail_mode_count)
                    .map(|k| {
                        t.rail.bending_stiffness() * rail.rotation_derivatives(k, x).0 * st.state[k]
                    })
                    .sum()
            };
            println!(
                "{case}: rail moment modal {:.1} N m, FE {:.1} N m ({:+.2} %); plain modal sum of {} modes {:.1} N m ({:+.2} %)",
                dm.rail_moment_nm, df.rail_moment_nm, pct(dm.rail_moment_nm, df.rail_moment_nm),
                m.rail_mode_count, plain, pct(plain, df.rail_moment_nm)
            );
            assert!(
                pct(dm.rail_moment_nm, df.rail_moment_nm).abs() < 2.0,
                "{case}"
            );
            for k in 0..NEAR_SLEEPERS {
                let (a, b) = (&dm.sleepers[k], &df.sleepers[k]);
                println!(
                    "  sleeper {}: seat {:.1}/{:.1} N m ({:+.2} %), centre {:.1}/{:.1} N m ({:+.2} %), ballast {:.0}/{:.0} N ({:+.2} %)",
                    dm.first_sleeper + k + 1,
                    a.seat_moment_nm[0], b.seat_moment_nm[0], pct(a.seat_moment_nm[0], b.seat_moment_nm[0]),
                    a.centre_moment_nm, b.centre_moment_nm, pct(a.centre_moment_nm, b.centre_moment_nm),
                    a.ballast_n, b.ballast_n, pct(a.ballast_n, b.ballast_n)
                );
                // The two sleepers next to the wheel carry the design values.
                if k == 1 || k == 2 {
                    assert!(
                        pct(a.seat_moment_nm[0], b.seat_moment_nm[0]).abs() < 2.0,
                        "{case} sleeper {k}"
                    );
                    assert!(
                        pct(a.centre_moment_nm, b.centre_moment_nm).abs() < 2.0,
                        "{case} sleeper {k}"
                    );
                    assert!(
                        pct(a.ballast_n, b.ballast_n).abs() < 2.0,
                        "{case} sleeper {k}"
                    );
                }
                let sl = dm.first_sleeper + k;
                let seats = st.forces.railpad_n[sl] + st.forces.railpad_n[t.sleepers + sl];
                assert!(
                    (a.ballast_n / seats - 1.0).abs() < 1e-6,
                    "{case}: ballast {} seats {seats}",
                    a.ballast_n
                );
            }
            let pads: f64 = st.forces.railpad_n.iter().sum();
            let wheels: f64 = st.forces.contact_n.iter().sum();
            assert!((pads / wheels - 1.0).abs() < 1e-6, "{pads} vs {wheels}");
        }
    }

    /// Under an impact (the rounded flat at 100 km/h, struck over a sleeper and mid-bay): the
    /// peaks of the impact's window, modal (default integrator) against FE, within 2 %.
    #[test]
    fn impact_moments_match_the_fe_model() {
        let t = TrackSettings::default();
        for (case, flat) in [
            ("over a sleeper", t.sleeper_x_m(25)),
            ("mid-bay", t.sleeper_x_m(25) + 0.5 * t.sleeper_spacing_m),
        ] {
            let mut s = wheelset(flat - 0.8, flat);
            s.run.to_m = Some(flat + 0.6);
            let modal =
                crate::io::simulate::run_in_memory(&s, &Default::default(), &Default::default())
                    .unwrap()
                    .summary;
            s.run.model = crate::run::scenario::TrackModel::Fe;
            let fe =
                crate::io::simulate::run_in_memory(&s, &Default::default(), &Default::default())
                    .unwrap()
                    .summary;
            let (a, b) = (&modal.impacts[0], &fe.impacts[0]);
            assert_eq!(a.peak_rail_seat_sleeper, b.peak_rail_seat_sleeper, "{case}");
            println!(
                "{case}: peak rail seat at sleeper {}",
                a.peak_rail_seat_sleeper
            );
            for (what, x, y) in [
                (
                    "peak contact force",
                    a.peak_contact_force_n,
                    b.peak_contact_force_n,
                ),
                (
                    "peak rail-seat force",
                    a.peak_rail_seat_force_n,
                    b.peak_rail_seat_force_n,
                ),
                (
                    "peak ballast force",
                    a.peak_ballast_force_n,
                    b.peak_ballast_force_n,
                ),
                (
                    "max rail moment",
                    a.max_rail_bending_moment_nm,
                    b.max_rail_bending_moment_nm,
                ),
                (
                    "max sleeper seat moment",
                    a.max_sleeper_seat_moment_nm,
                    b.max_sleeper_seat_moment_nm,
                ),
                (
                    "min sleeper centre moment",
                    a.min_sleeper_centre_moment_nm,
                    b.min_sleeper_centre_moment_nm,
                ),
            ] {
                println!("  {what}: modal {x:.1}, FE {y:.1} ({:+.2} %)", pct(x, y));
                assert!(pct(x, y).abs() < 2.0, "{case}, {what}: modal {x} FE {y}");
            }
        }
    }

    /// The exponential integrator's design quantities (kept modes propagated to sub-points,
    /// interpolated at the samples) against those of the exact state at every sample
    /// (`tsit5`, [`crate::model::Model::evaluate_design`]), under the impact: within 0.5 %.
    #[test]
    fn exponential_design_output_matches_the_exact_state() {
        let t = TrackSettings::default();
        let flat = t.sleeper_x_m(25) + 0.5 * t.sleeper_spacing_m;
        let mut s = wheelset(flat - 0.8, flat);
        s.run.to_m = Some(flat + 0.6);
        let exp = crate::io::simulate::run_in_memory(&s, &Default::default(), &Default::default())
            .unwrap()
            .summary;
        s.solver.method = crate::integrate::Method::Tsit5;
        s.solver.tsit5.rtol = 1e-6;
        s.solver.tsit5.atol = 1e-9;
        s.solver.tsit5.max_step_s = 2e-5;
        let rk = crate::io::simulate::run_in_memory(&s, &Default::default(), &Default::default())
            .unwrap()
            .summary;
        let (a, b) = (&exp.impacts[0], &rk.impacts[0]);
        for (what, x, y) in [
            (
                "peak contact force",
                a.peak_contact_force_n,
                b.peak_contact_force_n,
            ),
            (
                "max rail moment",
                a.max_rail_bending_moment_nm,
                b.max_rail_bending_moment_nm,
            ),
            (
                "min rail moment",
                a.min_rail_bending_moment_nm,
                b.min_rail_bending_moment_nm,
            ),
            (
                "peak ballast force",
                a.peak_ballast_force_n,
                b.peak_ballast_force_n,
            ),
            (
                "max sleeper seat moment",
                a.max_sleeper_seat_moment_nm,
                b.max_sleeper_seat_moment_nm,
            ),
            (
                "min sleeper centre moment",
                a.min_sleeper_centre_moment_nm,
                b.min_sleeper_centre_moment_nm,
            ),
        ] {
            println!(
                "{what}: exponential {x:.1}, tsit5 {y:.1} ({:+.3} %)",
                pct(x, y)
            );
            assert!(pct(x, y).abs() < 0.5, "{what}: exponential {x} tsit5 {y}");
        }
    }
}
