//! The contact law a simulator evaluates at every time step: force and stiffness from
//! (alpha, delta_e), the pressure-centre offset e(alpha, F) and the rigid drop eta(alpha).
//!
//! # Policy
//!
//! * **Angle.** alpha is first wrapped into (-pi, pi] (unchanged if already there). Between
//!   two table angles every quantity is interpolated *linearly in alpha between the values of
//!   the two angles' laws* — for the force, F = (1 - t) F_i(delta) + t F_{i+1}(delta), never
//!   by interpolating k and gamma (k's units depend on gamma). At a table angle the angle's
//!   own law is used exactly.
//! * **Outside the angle range** (the flat is far from the contact) the round-wheel law
//!   applies: F = K_H delta^1.5 with K_H = `round_wheel_hertz_constant`, e = 0, eta = 0. Each
//!   such call of [`ContactLaw::force`], [`ContactLaw::pressure_centre_offset`] or
//!   [`ContactLaw::rigid_drop`] adds one to `outside_angle_range`. This is informational and
//!   normal; a table should extend far enough that its edge angles behave like the round
//!   wheel, since the switch is otherwise a jump in force.
//! * **Loss of contact.** delta_e <= 0 gives F = 0 and dF/d delta = 0, and is not counted.
//! * **Force, [`ForceModel::Fit`].** Each angle's fit F = k delta^gamma, for any delta_e > 0.
//! * **Force, [`ForceModel::Raw`].** Each angle's tabulated points (delta_e(F_j), F_j) joined
//!   by a monotone piecewise-cubic Hermite interpolant (Fritsch–Carlson / PCHIP: continuous
//!   slope, no overshoot). Below the smallest or above the largest tabulated approach it
//!   continues as the power law through the end point with the angle's fitted exponent,
//!   F = F_end (delta / delta_end)^gamma: the force is continuous there, its slope may jump.
//!   Building a raw law fails if delta_e does not increase strictly with the load at some angle.
//! * **Load range.** In both force models, an evaluation whose delta_e is below (above) the
//!   approach tabulated for the smallest (largest) load — interpolated linearly in alpha
//!   between table angles — adds one to `below_load_range` (`above_load_range`); the value is
//!   still the extrapolation described above.
//! * **Pressure-centre offset.** Bilinear in (alpha, F) over the cases. A force outside the
//!   load range is clamped to the end load (counted as below / above); F <= 0 gives the value
//!   at the smallest load and is not counted.
//! * **Rigid drop.** Linear interpolation on the table's fine eta(alpha) curve.
//! * **Bad arguments.** A NaN or infinite alpha, or a NaN delta_e or force, gives NaN results
//!   (never a panic), so the simulator's own checks see them.
//!
//! The counters are atomics: a [`ContactLaw`] is `Send + Sync` and every method takes `&self`,
//! so one law can serve many threads.

use std::sync::atomic::{AtomicU64, Ordering};

use crate::model::ContactTable;
use crate::TableError;

/// Which per-angle force law [`ContactLaw`] uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ForceModel {
    /// The fitted power law F = k delta_e^gamma of each angle (the paper's approach).
    #[default]
    Fit,
    /// Monotone cubic (PCHIP) interpolation of the tabulated (delta_e, F) points of each angle.
    Raw,
}

/// A force evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceEval {
    /// Contact force F (N), >= 0 (compression).
    pub force_n: f64,
    /// Contact stiffness dF/d delta_e (N/m).
    pub stiffness_n_per_m: f64,
}

impl ForceEval {
    /// No contact.
    pub const ZERO: ForceEval = ForceEval {
        force_n: 0.0,
        stiffness_n_per_m: 0.0,
    };

    const NAN: ForceEval = ForceEval {
        force_n: f64::NAN,
        stiffness_n_per_m: f64::NAN,
    };

    /// (1 - t) a + t b, for force and stiffness.
    fn lerp(a: ForceEval, b: ForceEval, t: f64) -> ForceEval {
        ForceEval {
            force_n: lerp(a.force_n, b.force_n, t),
            stiffness_n_per_m: lerp(a.stiffness_n_per_m, b.stiffness_n_per_m, t),
        }
    }
}

/// How many evaluations fell outside the table (see the module docs for what is counted).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OutOfRangeCounts {
    /// Approach below the one tabulated for the smallest load, or a positive force below the
    /// smallest load.
    pub below_load_range: u64,
    /// Approach above the one tabulated for the largest load, or a force above the largest load.
    pub above_load_range: u64,
    /// alpha outside the table's angle range: the round-wheel law was used.
    pub outside_angle_range: u64,
}

#[derive(Debug, Default)]
struct Counters {
    below: AtomicU64,
    above: AtomicU64,
    outside: AtomicU64,
}

fn bump(counter: &AtomicU64) {
    counter.fetch_add(1, Ordering::Relaxed);
}

/// The force law of one table angle.
#[derive(Clone, Debug)]
struct AngleLaw {
    k: f64,
    gamma: f64,
    /// Tabulated approach at each load (m).
    delta: Vec<f64>,
    /// PCHIP slopes dF/d delta at the tabulated points (N/m); empty for [`ForceModel::Fit`].
    slopes: Vec<f64>,
}

/// The contact law of one table, ready for evaluation (see the module docs for the policy).
#[derive(Debug)]
pub struct ContactLaw {
    model: ForceModel,
    angles: Vec<f64>,
    loads: Vec<f64>,
    laws: Vec<AngleLaw>,
    /// Pressure-centre offsets e (m), angle-major like the cases.
    offsets: Vec<f64>,
    drop_angles: Vec<f64>,
    drop_values: Vec<f64>,
    hertz_constant: f64,
    counters: Counters,
}

impl ContactLaw {
    /// Build the law of `table` with the given force model. Validates the table; for
    /// [`ForceModel::Raw`] also requires delta_e to be positive and strictly increasing with
    /// the load at every angle ([`TableError::NonMonotone`] names the angle otherwise).
    pub fn new(table: &ContactTable, model: ForceModel) -> Result<Self, TableError> {
        table.validate()?;
        let n_loads = table.loads_n.len();
        let mut laws = Vec::with_capacity(table.angles_rad.len());
        for (i, fit) in table.angle_fits.iter().enumerate() {
            let delta: Vec<f64> = table.cases[i * n_loads..(i + 1) * n_loads]
                .iter()
                .map(|c| c.elastic_approach_m)
                .collect();
            let slopes = match model {
                ForceModel::Fit => Vec::new(),
                ForceModel::Raw => {
                    check_raw_points(table, i, &delta)?;
                    pchip_slopes(&delta, &table.loads_n)
                }
            };
            laws.push(AngleLaw {
                k: fit.k,
                gamma: fit.gamma,
                delta,
                slopes,
            });
        }
        Ok(ContactLaw {
            model,
            angles: table.angles_rad.clone(),
            loads: table.loads_n.clone(),
            laws,
            offsets: table.cases.iter().map(|c| c.pressure_centre_x_m).collect(),
            drop_angles: table.rigid_drop.angles_rad.clone(),
            drop_values: table.rigid_drop.rigid_drop_m.clone(),
            hertz_constant: table.round_wheel_hertz_constant,
            counters: Counters::default(),
        })
    }

    /// Contact force and stiffness at wheel angle `alpha` (rad) and elastic approach
    /// `delta_e` (m).
    pub fn force(&self, alpha: f64, delta_e: f64) -> ForceEval {
        if delta_e.is_nan() {
            return ForceEval::NAN;
        }
        if delta_e <= 0.0 {
            return ForceEval::ZERO;
        }
        let Some(alpha) = wrap_angle(alpha) else {
            return ForceEval::NAN;
        };
        let Some((i, t)) = self.bracket_angle(alpha) else {
            bump(&self.counters.outside);
            return self.hertz(delta_e);
        };
        self.count_approach(i, t, delta_e);
        let at_i = self.angle_force(i, delta_e);
        if t == 0.0 {
            return at_i;
        }
        ForceEval::lerp(at_i, self.angle_force(i + 1, delta_e), t)
    }

    /// Pressure-centre offset e(alpha, F) (m): + in the direction of travel from the wheel
    /// centre's vertical projection.
    pub fn pressure_centre_offset(&self, alpha: f64, force_n: f64) -> f64 {
        if force_n.is_nan() {
            return f64::NAN;
        }
        let Some(alpha) = wrap_angle(alpha) else {
            return f64::NAN;
        };
        let Some((i, t)) = self.bracket_angle(alpha) else {
            bump(&self.counters.outside);
            return 0.0;
        };
        let (j, u) = self.bracket_load(force_n);
        let at_i = self.offset_at(i, j, u);
        if t == 0.0 {
            return at_i;
        }
        lerp(at_i, self.offset_at(i + 1, j, u), t)
    }

    /// Rigid drop eta(alpha) of the wheel centre relative to a round wheel (m).
    pub fn rigid_drop(&self, alpha: f64) -> f64 {
        let Some(alpha) = wrap_angle(alpha) else {
            return f64::NAN;
        };
        if self.bracket_angle(alpha).is_none() {
            bump(&self.counters.outside);
            return 0.0;
        }
        interp_linear(&self.drop_angles, &self.drop_values, alpha)
    }

    /// The counts of out-of-range evaluations since construction or the last reset.
    pub fn out_of_range(&self) -> OutOfRangeCounts {
        let c = &self.counters;
        OutOfRangeCounts {
            below_load_range: c.below.load(Ordering::Relaxed),
            above_load_range: c.above.load(Ordering::Relaxed),
            outside_angle_range: c.outside.load(Ordering::Relaxed),
        }
    }

    /// Set the out-of-range counts to zero.
    pub fn reset_counters(&self) {
        let c = &self.counters;
        for counter in [&c.below, &c.above, &c.outside] {
            counter.store(0, Ordering::Relaxed);
        }
    }

    /// The force model.
    pub fn model(&self) -> ForceModel {
        self.model
    }

    /// The table's angle range [first, last] (rad).
    pub fn angle_range(&self) -> (f64, f64) {
        (self.angles[0], self.angles[self.angles.len() - 1])
    }

    /// The table's load range [smallest, largest] (N).
    pub fn load_range(&self) -> (f64, f64) {
        (self.loads[0], self.loads[self.loads.len() - 1])
    }

    /// The round-wheel Hertz constant used outside the angle range (N/m^1.5).
    pub fn hertz_constant(&self) -> f64 {
        self.hertz_constant
    }

    /// The round-wheel law F = K_H delta^1.5.
    fn hertz(&self, delta: f64) -> ForceEval {
        let root = delta.sqrt();
        ForceEval {
            force_n: self.hertz_constant * delta * root,
            stiffness_n_per_m: 1.5 * self.hertz_constant * root,
        }
    }

    /// `Some((i, t))` with alpha = (1 - t) angles[i] + t angles[i + 1], t in [0, 1), or
    /// `(last, 0)` at the last angle; `None` outside the angle range.
    fn bracket_angle(&self, alpha: f64) -> Option<(usize, f64)> {
        let a = &self.angles;
        let last = a.len() - 1;
        if alpha < a[0] || alpha > a[last] {
            return None;
        }
        Some(bracket(a, alpha))
    }

    /// (j, u) for bilinear interpolation in the load, clamping and counting out-of-range
    /// forces as the module docs say.
    fn bracket_load(&self, force: f64) -> (usize, f64) {
        let l = &self.loads;
        let last = l.len() - 1;
        if force <= 0.0 {
            return (0, 0.0);
        }
        if force < l[0] {
            bump(&self.counters.below);
            return (0, 0.0);
        }
        if force > l[last] {
            bump(&self.counters.above);
            return (last, 0.0);
        }
        bracket(l, force)
    }

    /// Count delta below / above the tabulated approaches, interpolated in alpha.
    fn count_approach(&self, i: usize, t: f64, delta: f64) {
        let ends = |law: &AngleLaw| (law.delta[0], law.delta[law.delta.len() - 1]);
        let (mut lo, mut hi) = ends(&self.laws[i]);
        if t != 0.0 {
            let (lo1, hi1) = ends(&self.laws[i + 1]);
            lo = lerp(lo, lo1, t);
            hi = lerp(hi, hi1, t);
        }
        if delta < lo {
            bump(&self.counters.below);
        } else if delta > hi {
            bump(&self.counters.above);
        }
    }

    /// The force law of table angle `i` at delta > 0.
    fn angle_force(&self, i: usize, delta: f64) -> ForceEval {
        let law = &self.laws[i];
        match self.model {
            ForceModel::Fit => power_law(law.k, law.gamma, delta),
            ForceModel::Raw => raw_force(law, &self.loads, delta),
        }
    }

    /// e at angle i, between loads j and j + 1.
    fn offset_at(&self, i: usize, j: usize, u: f64) -> f64 {
        let row = &self.offsets[i * self.loads.len()..];
        if u == 0.0 {
            row[j]
        } else {
            lerp(row[j], row[j + 1], u)
        }
    }
}

/// (1 - t) a + t b: exactly a at t = 0 and exactly b at t = 1.
fn lerp(a: f64, b: f64, t: f64) -> f64 {
    (1.0 - t) * a + t * b
}

/// alpha wrapped into (-pi, pi] ([`railmodal_numeric::wrap_pi`]: unchanged, bit for bit, if
/// already there). `None` if alpha is not finite.
fn wrap_angle(alpha: f64) -> Option<f64> {
    alpha.is_finite().then(|| railmodal_numeric::wrap_pi(alpha))
}

/// For x in [xs[0], xs[last]] (xs strictly increasing): (j, t) with x = (1 - t) xs[j] +
/// t xs[j + 1] and t in [0, 1), or (last, 0) when x is the last value.
fn bracket(xs: &[f64], x: f64) -> (usize, f64) {
    let last = xs.len() - 1;
    let j = xs.partition_point(|&v| v <= x).saturating_sub(1);
    if j >= last {
        return (last, 0.0);
    }
    (j, (x - xs[j]) / (xs[j + 1] - xs[j]))
}

/// Linear interpolation, constant beyond the ends.
fn interp_linear(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let x = x.clamp(xs[0], xs[xs.len() - 1]);
    let (j, t) = bracket(xs, x);
    if t == 0.0 {
        ys[j]
    } else {
        lerp(ys[j], ys[j + 1], t)
    }
}

/// F = k delta^gamma and its derivative.
fn power_law(k: f64, gamma: f64, delta: f64) -> ForceEval {
    let force = k * delta.powf(gamma);
    ForceEval {
        force_n: force,
        stiffness_n_per_m: gamma * force / delta,
    }
}

/// The power law F = f_end (delta / delta_end)^gamma through an end point.
fn power_through(delta_end: f64, force_end: f64, gamma: f64, delta: f64) -> ForceEval {
    let force = force_end * (delta / delta_end).powf(gamma);
    ForceEval {
        force_n: force,
        stiffness_n_per_m: gamma * force / delta,
    }
}

/// The raw law of one angle: PCHIP inside the tabulated approaches, power law outside.
fn raw_force(law: &AngleLaw, loads: &[f64], delta: f64) -> ForceEval {
    let d = &law.delta;
    let last = d.len() - 1;
    if delta < d[0] {
        return power_through(d[0], loads[0], law.gamma, delta);
    }
    if delta > d[last] {
        return power_through(d[last], loads[last], law.gamma, delta);
    }
    let (j, _) = bracket(d, delta);
    let j = j.min(last - 1);
    let m = &law.slopes;
    hermite(
        [d[j], d[j + 1]],
        [loads[j], loads[j + 1]],
        [m[j], m[j + 1]],
        delta,
    )
}

/// The cubic Hermite interpolant on [x0, x1] with values y and slopes m, and its derivative,
/// at x.
fn hermite(x: [f64; 2], y: [f64; 2], m: [f64; 2], at: f64) -> ForceEval {
    let h = x[1] - x[0];
    let t = (at - x[0]) / h;
    let (t2, t3) = (t * t, t * t * t);
    let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
    let h10 = t3 - 2.0 * t2 + t;
    let h01 = -2.0 * t3 + 3.0 * t2;
    let h11 = t3 - t2;
    let dh00 = 6.0 * t2 - 6.0 * t;
    let dh10 = 3.0 * t2 - 4.0 * t + 1.0;
    let dh01 = -6.0 * t2 + 6.0 * t;
    let dh11 = 3.0 * t2 - 2.0 * t;
    ForceEval {
        force_n: h00 * y[0] + h10 * h * m[0] + h01 * y[1] + h11 * h * m[1],
        stiffness_n_per_m: (dh00 * y[0] + dh01 * y[1]) / h + dh10 * m[0] + dh11 * m[1],
    }
}

/// Monotone slopes for piecewise-cubic Hermite interpolation of (x, y), x strictly
/// increasing (Fritsch & Carlson 1980, with the Fritsch–Butland weighted harmonic mean inside
/// and the shape-preserving three-point formula at the ends, as in SciPy's
/// `PchipInterpolator`). Two points give the straight line.
fn pchip_slopes(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    let d: Vec<f64> = (0..n - 1).map(|k| (y[k + 1] - y[k]) / h[k]).collect();
    if n == 2 {
        return vec![d[0], d[0]];
    }
    let mut m = vec![0.0; n];
    for k in 1..n - 1 {
        if d[k - 1] * d[k] > 0.0 {
            let w1 = 2.0 * h[k] + h[k - 1];
            let w2 = h[k] + 2.0 * h[k - 1];
            m[k] = (w1 + w2) / (w1 / d[k - 1] + w2 / d[k]);
        }
    }
    m[0] = pchip_end_slope(h[0], h[1], d[0], d[1]);
    m[n - 1] = pchip_end_slope(h[n - 2], h[n - 3], d[n - 2], d[n - 3]);
    m
}

/// The end slope from the end interval (h0, d0) and its neighbour (h1, d1).
fn pchip_end_slope(h0: f64, h1: f64, d0: f64, d1: f64) -> f64 {
    let m = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
    if m * d0 <= 0.0 {
        0.0
    } else if d0 * d1 <= 0.0 && m.abs() > 3.0 * d0.abs() {
        3.0 * d0
    } else {
        m
    }
}

/// The raw model needs delta_e > 0 and strictly increasing with load at angle `i`.
fn check_raw_points(table: &ContactTable, i: usize, delta: &[f64]) -> Result<(), TableError> {
    let angle = table.angles_rad[i];
    if delta[0].is_nan() || delta[0] <= 0.0 {
        return Err(TableError::Invalid(format!(
            "the elastic approach at angle {angle} rad (index {i}) and the smallest load {} N \
             is {} m; the raw force model needs it > 0 — use the fitted force model or \
             regenerate the table",
            table.loads_n[0], delta[0]
        )));
    }
    for j in 0..delta.len() - 1 {
        if delta[j + 1] <= delta[j] {
            return Err(TableError::NonMonotone {
                angle_rad: angle,
                angle_index: i,
                load_before: table.loads_n[j],
                delta_before: delta[j],
                load_after: table.loads_n[j + 1],
                delta_after: delta[j + 1],
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{
        delta_at, eta, k_at, offset, paper_like_table, ANGLES, GAMMAS, HERTZ, LOADS,
    };
    use std::f64::consts::{PI, TAU};

    fn law(model: ForceModel) -> ContactLaw {
        ContactLaw::new(&paper_like_table(), model).unwrap()
    }

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
    }

    /// Approaches from well below to well above the tabulated range (m).
    fn deltas() -> Vec<f64> {
        (0..200).map(|n| 1e-7 * 1.04f64.powi(n)).collect() // 1e-7 .. 2.5e-4
    }

    #[test]
    fn fit_mode_is_the_power_law_at_table_angles() {
        let law = law(ForceModel::Fit);
        for (i, &alpha) in ANGLES.iter().enumerate() {
            for delta in deltas() {
                let want = k_at(i) * delta.powf(GAMMAS[i]);
                let got = law.force(alpha, delta);
                assert!(rel(got.force_n, want) <= 1e-14, "angle {i}, delta {delta}");
                let want_k = GAMMAS[i] * k_at(i) * delta.powf(GAMMAS[i] - 1.0);
                assert!(rel(got.stiffness_n_per_m, want_k) <= 1e-13);
            }
        }
    }

    #[test]
    fn stiffness_matches_a_central_difference() {
        for model in [ForceModel::Fit, ForceModel::Raw] {
            let law = law(model);
            let mut alphas = ANGLES.to_vec();
            alphas.extend([-0.0137, 0.004, 0.0199, 0.3]);
            // Mid-points between tabulated approaches and points in the extrapolated ranges:
            // away from the two ends, where the raw law's slope may jump.
            for alpha in alphas {
                for delta in [5e-7, 3e-6, 2.2e-5, 4.1e-5, 7.7e-5, 1.9e-4, 4e-4] {
                    let h = 1e-6 * delta;
                    let up = law.force(alpha, delta + h).force_n;
                    let down = law.force(alpha, delta - h).force_n;
                    let fd = (up - down) / (2.0 * h);
                    let k = law.force(alpha, delta).stiffness_n_per_m;
                    assert!(
                        rel(k, fd) <= 1e-6,
                        "{model:?}, alpha {alpha}, delta {delta}: {k} vs {fd}"
                    );
                }
            }
        }
    }

    #[test]
    fn force_is_continuous_in_alpha_and_linear_between_angles() {
        for model in [ForceModel::Fit, ForceModel::Raw] {
            let law = law(model);
            let delta = 4e-5;
            for i in 1..ANGLES.len() - 1 {
                let at = law.force(ANGLES[i], delta).force_n;
                for eps in [1e-6, 1e-9, 1e-12] {
                    let left = law.force(ANGLES[i] - eps, delta).force_n;
                    let right = law.force(ANGLES[i] + eps, delta).force_n;
                    // |dF/d alpha| is below 200 F per rad here.
                    assert!(rel(left, at) <= 200.0 * eps, "{model:?} {i} {eps}");
                    assert!(rel(right, at) <= 200.0 * eps, "{model:?} {i} {eps}");
                }
                let mid = 0.5 * (ANGLES[i] + ANGLES[i + 1]);
                let next = law.force(ANGLES[i + 1], delta).force_n;
                let got = law.force(mid, delta).force_n;
                assert!(rel(got, 0.5 * (at + next)) <= 1e-13, "{model:?} {i}");
            }
        }
    }

    #[test]
    fn raw_mode_passes_through_every_tabulated_point() {
        let law = law(ForceModel::Raw);
        for (i, &alpha) in ANGLES.iter().enumerate() {
            for (j, &load) in LOADS.iter().enumerate() {
                let got = law.force(alpha, delta_at(i, j)).force_n;
                assert!(rel(got, load) <= 1e-12, "angle {i}, load {j}");
            }
        }
    }

    #[test]
    fn raw_mode_is_monotone_on_a_dense_sweep() {
        let law = law(ForceModel::Raw);
        let alphas = [-0.02, -0.013, -0.01, 0.0, 0.0049, 0.01, 0.02];
        for alpha in alphas {
            let mut previous = 0.0;
            for n in 1..=20_000 {
                let delta = 2.5e-4 * n as f64 / 20_000.0;
                let f = law.force(alpha, delta);
                assert!(f.force_n > previous, "alpha {alpha}, delta {delta}");
                assert!(f.stiffness_n_per_m >= 0.0);
                previous = f.force_n;
            }
        }
    }

    #[test]
    fn raw_extrapolation_is_the_fitted_exponent_through_the_end_points() {
        // The synthetic data lie on F = k delta^gamma, so the power law through an end point
        // with the fitted gamma is that same law: raw and fit agree outside the range.
        let (raw, fit) = (law(ForceModel::Raw), law(ForceModel::Fit));
        for (i, &alpha) in ANGLES.iter().enumerate() {
            let (lo, hi) = (delta_at(i, 0), delta_at(i, LOADS.len() - 1));
            for delta in [0.01 * lo, 0.5 * lo, 0.999 * lo, 1.001 * hi, 3.0 * hi] {
                let (r, f) = (raw.force(alpha, delta), fit.force(alpha, delta));
                assert!(
                    rel(r.force_n, f.force_n) <= 1e-12,
                    "angle {i}, delta {delta}"
                );
                assert!(rel(r.stiffness_n_per_m, f.stiffness_n_per_m) <= 1e-12);
            }
            // Continuous at both ends.
            for end in [lo, hi] {
                let inside = raw.force(alpha, end).force_n;
                let below = raw.force(alpha, end * (1.0 - 1e-12)).force_n;
                let above = raw.force(alpha, end * (1.0 + 1e-12)).force_n;
                assert!(rel(below, inside) <= 1e-11 && rel(above, inside) <= 1e-11);
            }
        }
    }

    #[test]
    fn outside_the_angle_range_the_round_wheel_law_applies() {
        let law = law(ForceModel::Fit);
        for alpha in [-0.5, 0.021, 1.0, PI, 2.0 * PI + 0.3] {
            for delta in [1e-6, 5e-5, 2e-4] {
                let f = law.force(alpha, delta);
                assert!(rel(f.force_n, HERTZ * delta.powf(1.5)) <= 1e-14);
                assert!(rel(f.stiffness_n_per_m, 1.5 * HERTZ * delta.sqrt()) <= 1e-14);
            }
            assert_eq!(law.pressure_centre_offset(alpha, 5e4), 0.0);
            assert_eq!(law.rigid_drop(alpha), 0.0);
        }
    }

    #[test]
    fn angles_are_wrapped_into_minus_pi_to_pi() {
        assert_eq!(wrap_angle(PI), Some(PI));
        assert_eq!(wrap_angle(-PI), Some(PI));
        assert_eq!(wrap_angle(0.01), Some(0.01));
        assert!(wrap_angle(f64::NAN).is_none() && wrap_angle(f64::INFINITY).is_none());
        let w = wrap_angle(0.01 + 6.0 * PI).unwrap();
        assert!((w - 0.01).abs() < 1e-14);
        let w = wrap_angle(-0.01 - 4.0 * PI).unwrap();
        assert!((w + 0.01).abs() < 1e-14);
        let law = law(ForceModel::Fit);
        let (a, b) = (law.force(0.01, 5e-5), law.force(0.01 + TAU, 5e-5));
        assert!(rel(b.force_n, a.force_n) <= 1e-9);
    }

    #[test]
    fn no_contact_gives_zero_and_bad_arguments_give_nan() {
        let law = law(ForceModel::Raw);
        assert_eq!(law.force(0.0, 0.0), ForceEval::ZERO);
        assert_eq!(law.force(0.5, -1e-5), ForceEval::ZERO);
        assert!(law.force(f64::NAN, 1e-5).force_n.is_nan());
        assert!(law.force(0.0, f64::NAN).force_n.is_nan());
        assert!(law.force(f64::INFINITY, 1e-5).force_n.is_nan());
        assert!(law.pressure_centre_offset(0.0, f64::NAN).is_nan());
        assert!(law.rigid_drop(f64::NEG_INFINITY).is_nan());
        assert_eq!(law.out_of_range(), OutOfRangeCounts::default());
    }

    #[test]
    fn rigid_drop_is_exact_at_nodes_and_linear_between() {
        let table = paper_like_table();
        let law = ContactLaw::new(&table, ForceModel::Fit).unwrap();
        let (xs, ys) = (&table.rigid_drop.angles_rad, &table.rigid_drop.rigid_drop_m);
        for k in 0..xs.len() {
            assert_eq!(law.rigid_drop(xs[k]), ys[k]);
        }
        for k in 0..xs.len() - 1 {
            for t in [0.25, 0.5, 0.9] {
                let alpha = xs[k] + t * (xs[k + 1] - xs[k]);
                let want = ys[k] + t * (ys[k + 1] - ys[k]);
                assert!((law.rigid_drop(alpha) - want).abs() <= 1e-12 * eta(0.0));
            }
        }
    }

    #[test]
    fn pressure_centre_is_exact_at_nodes_and_bilinear() {
        let law = law(ForceModel::Fit);
        for &alpha in &ANGLES {
            for &load in &LOADS {
                let want = offset(alpha, load);
                assert!((law.pressure_centre_offset(alpha, load) - want).abs() <= 1e-18);
            }
        }
        // The synthetic offsets are bilinear in (alpha, F): reproduced everywhere inside.
        for alpha in [-0.0199, -0.007, 0.0031, 0.0155] {
            for load in [1.2e4, 4.4e4, 9.9e4, 2.0e5] {
                let got = law.pressure_centre_offset(alpha, load);
                assert!((got - offset(alpha, load)).abs() <= 1e-15, "{alpha} {load}");
            }
        }
        // Out of the load range: clamped to the end loads.
        let alpha = 0.0031;
        let at = |f| law.pressure_centre_offset(alpha, f);
        assert_eq!(at(-5.0), at(LOADS[0]));
        assert_eq!(at(0.0), at(LOADS[0]));
        assert_eq!(at(1.0), at(LOADS[0]));
        assert_eq!(at(1e7), at(LOADS[4]));
    }

    #[test]
    fn counters_count_what_the_docs_say() {
        let law = law(ForceModel::Raw);
        let lo = delta_at(2, 0);
        let hi = delta_at(2, LOADS.len() - 1);
        law.force(0.0, 0.5 * lo); // below
        law.force(0.0, 2.0 * hi); // above
        law.force(0.0, 0.5 * (lo + hi)); // inside
        law.force(0.0, -1.0); // no contact: not counted
        law.force(0.3, 1e-5); // outside the angle range
        law.pressure_centre_offset(0.0, 1.0); // below
        law.pressure_centre_offset(0.0, 0.0); // F <= 0: not counted
        law.pressure_centre_offset(0.0, 1e6); // above
        law.pressure_centre_offset(-0.3, 1e5); // outside
        law.rigid_drop(0.5); // outside
        law.rigid_drop(0.0); // inside
        assert_eq!(
            law.out_of_range(),
            OutOfRangeCounts {
                below_load_range: 2,
                above_load_range: 2,
                outside_angle_range: 3,
            }
        );
        law.reset_counters();
        assert_eq!(law.out_of_range(), OutOfRangeCounts::default());

        // Between two angles the tabulated range is interpolated in alpha.
        let (lo1, lo2) = (delta_at(1, 0), delta_at(2, 0));
        let mid = 0.5 * (ANGLES[1] + ANGLES[2]);
        let threshold = 0.5 * (lo1 + lo2);
        law.force(mid, threshold * (1.0 + 1e-9));
        assert_eq!(law.out_of_range().below_load_range, 0);
        law.force(mid, threshold * (1.0 - 1e-9));
        assert_eq!(law.out_of_range().below_load_range, 1);
    }

    #[test]
    fn raw_mode_refuses_non_monotone_data_and_names_the_angle() {
        let mut table = paper_like_table();
        let n = LOADS.len();
        table.cases[3 * n + 2].elastic_approach_m = table.cases[3 * n + 1].elastic_approach_m;
        let err = ContactLaw::new(&table, ForceModel::Raw).unwrap_err();
        assert!(
            matches!(err, TableError::NonMonotone { angle_index: 3, .. }),
            "{err}"
        );
        assert!(err.to_string().contains("at angle 0.01 rad"), "{err}");
        // The fitted model does not need monotone data.
        ContactLaw::new(&table, ForceModel::Fit).unwrap();
    }

    #[test]
    fn a_single_angle_table_works() {
        let mut table = paper_like_table();
        table.angles_rad = vec![0.0];
        table.angle_fits = vec![table.angle_fits[2]];
        table.cases = table.cases[2 * LOADS.len()..3 * LOADS.len()].to_vec();
        let law = ContactLaw::new(&table, ForceModel::Raw).unwrap();
        assert!(rel(law.force(0.0, delta_at(2, 3)).force_n, LOADS[3]) <= 1e-12);
        assert!(rel(law.force(1e-9, 1e-5).force_n, HERTZ * 1e-5f64.powf(1.5)) <= 1e-14);
        assert_eq!(law.rigid_drop(0.0), eta(0.0));
    }

    #[test]
    fn pchip_slopes_reproduce_lines_and_stay_monotone() {
        let x = [0.0, 1.0, 1.5, 4.0];
        let line: Vec<f64> = x.iter().map(|v| 2.0 * v + 1.0).collect();
        for m in pchip_slopes(&x, &line) {
            assert!((m - 2.0).abs() <= 1e-14);
        }
        assert_eq!(pchip_slopes(&[0.0, 2.0], &[1.0, 2.0]), vec![0.5, 0.5]);
        // A step: flat, steep, flat. The interpolant must not overshoot.
        let x = [0.0, 1.0, 2.0, 3.0, 4.0];
        let y = [0.0, 1e-3, 1.0, 1.0 + 1e-3, 1.0 + 2e-3];
        let m = pchip_slopes(&x, &y);
        let mut previous = -1.0;
        for n in 0..=4000 {
            let at = n as f64 * 1e-3;
            let j = ((at as usize).min(3)).min(x.len() - 2);
            let f = hermite([x[j], x[j + 1]], [y[j], y[j + 1]], [m[j], m[j + 1]], at);
            assert!(f.force_n >= previous - 1e-15, "at {at}");
            assert!(f.force_n <= y[j + 1] + 1e-15 && f.force_n >= y[j] - 1e-15);
            previous = f.force_n;
        }
    }

    #[test]
    fn contact_law_is_send_and_sync() {
        fn check<T: Send + Sync>() {}
        check::<ContactLaw>();
    }
}
