//! The HHT-α scheme of a linear second-order structure M ü + C u̇ + K u = f (Hilber, Hughes &
//! Taylor 1977; Newmark's average-acceleration rule at α = 0): its parameters for a step. The
//! FE reference's time domain ([`crate::fe::dynamic`]) steps with it; the scenario's `[fe]`
//! settings ([`crate::run::scenario::FeSettings`]) are checked with it.

use crate::SimError;

/// The HHT-α scheme's parameters for a step h (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hht {
    /// α, −⅓ ≤ α ≤ 0.
    pub alpha: f64,
    /// β = ¼ (1 − α)².
    pub beta: f64,
    /// γ = ½ − α.
    pub gamma: f64,
    /// Step h (s).
    pub step_s: f64,
}

impl Hht {
    /// The scheme with parameter `alpha` and step `step_s`.
    pub fn new(alpha: f64, step_s: f64) -> Result<Self, SimError> {
        if !(-1.0 / 3.0 - 1e-12..=0.0).contains(&alpha) {
            return Err(SimError::invalid(
                "fe.hht_alpha",
                format!(
                    "{alpha}; allowed -1/3 <= alpha <= 0 (default 0: Newmark average \
                     acceleration)"
                ),
            ));
        }
        if !(step_s > 0.0 && step_s.is_finite()) {
            return Err(SimError::invalid(
                "fe.time_step_s",
                format!("{step_s}; must be positive"),
            ));
        }
        Ok(Hht {
            alpha,
            beta: 0.25 * (1.0 - alpha) * (1.0 - alpha),
            gamma: 0.5 - alpha,
            step_s,
        })
    }

    /// Coefficients (c_C, c_K) of the effective matrix K̂ = M + c_C C + c_K K.
    pub fn effective_coefficients(&self) -> (f64, f64) {
        let w = 1.0 + self.alpha;
        (
            w * self.gamma * self.step_s,
            w * self.beta * self.step_s * self.step_s,
        )
    }

    /// β h²: the displacement per unit acceleration at the end of a step.
    pub fn beta_h2(&self) -> f64 {
        self.beta * self.step_s * self.step_s
    }
}
