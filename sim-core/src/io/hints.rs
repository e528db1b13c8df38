//! The front end's advice for a failure: which flag or scenario key to change, keyed by the
//! kind of failure ([`NumericalFailure`], [`Failure`]).
//!
//! The solvers and integrators say what went wrong in their own terms; the setting that cures
//! it is named here, where the error is reported (the command line, `summary.json`, the
//! Python exceptions), so that a renamed key changes one file.

use crate::error::{NumericalFailure, Stage};
use crate::integrate::{Failure, IntegrationError, Method};
use crate::SimError;

/// The advice for `e`'s kind of failure, empty or beginning with "; " (to follow its
/// message).
pub fn hint(e: &SimError) -> String {
    match e {
        SimError::Integration(e) => integration_hint(e),
        SimError::Numerical {
            stage: Stage::FeTimeIntegration | Stage::FeContact,
            failure: NumericalFailure::NotConverged { .. },
            ..
        } => "; try a smaller fe.time_step_s".into(),
        SimError::NotInFeModel { .. } => {
            "; the modal model has it: use --model modal (run.model = \"modal\")".into()
        }
        _ => String::new(),
    }
}

/// `e`'s message with its advice ([`hint`]) where it reads best, as the user is shown it.
pub fn render(e: &SimError) -> String {
    match e {
        SimError::Integration(ie) => ie.with_advice(&integration_hint(ie)).to_string(),
        e => format!("{e}{}", hint(e)),
    }
}

/// The advice for a failed time integration: the setting of the `[solver]` table to change.
fn integration_hint(e: &IntegrationError) -> String {
    match &e.failure {
        Failure::StepTooSmall { .. } => "; the minimum is solver.min_step_s: try solver.method \
             = \"rk4\" with a smaller solver.step_s, or check the scenario"
            .into(),
        Failure::NonFiniteState { .. } => {
            "; halve solver.step_s, or use solver.method = \"tsit5\"".into()
        }
        Failure::TooManySteps { .. } => "; raise solver.max_steps".into(),
        Failure::Unsupported { alternatives, .. } => {
            format!("; use solver.method = {}", quoted_methods(alternatives))
        }
        Failure::Invalid { .. } | Failure::NonFiniteStart { .. } | Failure::NonFiniteRhs { .. } => {
            String::new()
        }
    }
}

/// `"auto" or "tsit5"`.
fn quoted_methods(methods: &[Method]) -> String {
    let quoted: Vec<String> = methods.iter().map(|m| format!("\"{m}\"")).collect();
    quoted.join(" or ")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What the FE reference does not model is refused by the FE run as such, without advice
    /// in the library's message; the front end points to the modal model.
    #[test]
    fn what_the_fe_model_lacks_is_advised_the_modal_model() {
        let mut s = crate::run::scenario::Scenario::benchmark();
        s.run.model = crate::run::scenario::TrackModel::Fe;
        s.output.plots = false;
        s.track.ballast.tension_less = true;
        let out = tables::test_support::TempDir::new("not-in-fe");
        let e = crate::io::simulate::run(
            &s,
            &crate::io::simulate::RunOptions {
                out: out.path().to_path_buf(),
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(matches!(e, SimError::NotInFeModel { .. }), "{e:?}");
        assert!(!e.to_string().contains("--model"), "{e}");
        assert!(
            render(&e).ends_with("use --model modal (run.model = \"modal\")"),
            "{}",
            render(&e)
        );
    }

    /// The exponential integrator's refusal of a nonlinear model reads as before the advice
    /// moved here: the cause, then the methods that can run it, as the `[solver]` key.
    #[test]
    fn an_unsupported_method_is_advised_the_alternatives_as_the_solver_key() {
        let why = "track.railpad.law is not \"linear\"";
        let e =
            IntegrationError::unsupported(Method::Exponential, why, &[Method::Auto, Method::Tsit5]);
        let e = SimError::from(e);
        assert!(matches!(&e, SimError::Integration(_)), "{e:?}");
        assert!(!e.to_string().contains("solver.method"), "{e}");
        assert_eq!(
            render(&e),
            "the exponential integrator cannot run this model: track.railpad.law is not \
             \"linear\"; use solver.method = \"auto\" or \"tsit5\""
        );
    }

    /// The FE contact's non-convergence, inside a time step, is advised a smaller FE step; a
    /// singular matrix of the same stage is not.
    #[test]
    fn fe_non_convergence_is_advised_a_smaller_time_step() {
        let failure = NumericalFailure::NotConverged {
            iterations: Some(100),
            residual: None,
        };
        let e = SimError::numerical(Stage::FeTimeIntegration, failure, "at t = 0.001000 s: ...");
        assert_eq!(hint(&e), "; try a smaller fe.time_step_s");
        assert!(render(&e).starts_with("fe time integration failed: at t = 0.001000 s"));
        let e = SimError::numerical(Stage::FeTimeIntegration, NumericalFailure::Singular, "x");
        assert_eq!(hint(&e), "");
    }

    /// An input error needs no advice: its message names the key and what is allowed.
    #[test]
    fn an_input_error_is_rendered_as_its_message() {
        let e = SimError::invalid("track.sleepers", "1; allowed 2 to 2000");
        assert_eq!(render(&e), "invalid track.sleepers: 1; allowed 2 to 2000");
    }
}
