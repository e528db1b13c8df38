//! One HHT-α step of a linear structure ([`Stepper`]) on its [`Kinematics`], in two halves
//! so that the driver can add the contact response within the step.

use crate::integrate::hht::Hht;

use super::storage::StepOperators;

/// Displacements, velocities and accelerations of a linear structure.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Kinematics {
    /// Displacements.
    pub u: Vec<f64>,
    /// Velocities.
    pub v: Vec<f64>,
    /// Accelerations.
    pub a: Vec<f64>,
}

impl Kinematics {
    /// At rest at displacement `u`.
    pub fn at_rest(u: Vec<f64>) -> Self {
        let n = u.len();
        Kinematics {
            u,
            v: vec![0.0; n],
            a: vec![0.0; n],
        }
    }
}

/// One HHT-α step of a linear structure, in two halves so that a caller can add the response
/// to loads it solves for within the step (the contact): [`Stepper::begin`] forms the
/// predictors and a* = K̂⁻¹(f_w − C ṽ_w − K ũ_w) for the known weighted load f_w; the caller
/// completes the acceleration; [`Stepper::end`] applies the Newmark updates.
#[derive(Clone, Debug)]
pub struct Stepper<O> {
    hht: Hht,
    ops: O,
    pred_u: Vec<f64>,
    pred_v: Vec<f64>,
    weighted_u: Vec<f64>,
    weighted_v: Vec<f64>,
    product: Vec<f64>,
}

impl<O: StepOperators> Stepper<O> {
    /// A stepper of scheme `hht` on `ops` (whose K̂ must be that of `hht`).
    pub fn new(hht: Hht, ops: O) -> Self {
        let n = ops.dim();
        Stepper {
            hht,
            ops,
            pred_u: vec![0.0; n],
            pred_v: vec![0.0; n],
            weighted_u: vec![0.0; n],
            weighted_v: vec![0.0; n],
            product: vec![0.0; n],
        }
    }

    /// The scheme.
    pub fn hht(&self) -> &Hht {
        &self.hht
    }

    /// The operators.
    pub fn operators(&self) -> &O {
        &self.ops
    }

    /// First half of a step from `state`: `rhs` holds the known weighted load
    /// (1 + α) f_{n+1} − α f_n on entry and a* on return.
    pub fn begin(&mut self, state: &Kinematics, rhs: &mut [f64]) {
        let Hht {
            alpha,
            beta,
            gamma,
            step_s: h,
        } = self.hht;
        for i in 0..self.pred_u.len() {
            let (u, v, a) = (state.u[i], state.v[i], state.a[i]);
            self.pred_u[i] = u + h * v + h * h * (0.5 - beta) * a;
            self.pred_v[i] = v + h * (1.0 - gamma) * a;
            self.weighted_u[i] = (1.0 + alpha) * self.pred_u[i] - alpha * u;
            self.weighted_v[i] = (1.0 + alpha) * self.pred_v[i] - alpha * v;
        }
        self.ops
            .damping_stiffness_product(&self.weighted_v, &self.weighted_u, &mut self.product);
        rhs.iter_mut().zip(&self.product).for_each(|(r, p)| *r -= p);
        self.ops.solve(rhs);
    }

    /// The displacement of DOF `i` at the end of the step if its acceleration is `a`.
    pub fn displacement(&self, i: usize, a: f64) -> f64 {
        self.pred_u[i] + self.hht.beta_h2() * a
    }

    /// Second half: `state` ← (ũ + β h² a, ṽ + γ h a, a).
    pub fn end(&self, a: &[f64], state: &mut Kinematics) {
        let (bh2, gh) = (self.hht.beta_h2(), self.hht.gamma * self.hht.step_s);
        for (i, &ai) in a.iter().enumerate() {
            state.u[i] = self.pred_u[i] + bh2 * ai;
            state.v[i] = self.pred_v[i] + gh * ai;
        }
        state.a.copy_from_slice(a);
    }

    /// A whole step under the load f_{n+1} (`load_next`) after f_n (`load_now`).
    pub fn step(&mut self, state: &mut Kinematics, load_now: &[f64], load_next: &[f64]) {
        let alpha = self.hht.alpha;
        let mut rhs: Vec<f64> = load_next
            .iter()
            .zip(load_now)
            .map(|(f1, f0)| (1.0 + alpha) * f1 - alpha * f0)
            .collect();
        self.begin(state, &mut rhs);
        self.end(&rhs, state);
    }

    /// K̂⁻¹ b in place.
    pub fn solve(&self, b: &mut [f64]) {
        self.ops.solve(b);
    }
}
