//! The vocabulary of a run that the modal model ([`crate::model`]) and the FE reference
//! ([`crate::fe::dynamic`]) share, so that neither imports the other and both read the same
//! inputs and report the same outputs:
//!
//! - [`scenario`]: the scenario file (TOML), its settings tables and the built-in benchmark;
//! - [`table_check`]: a contact table checked against the scenario that uses it;
//! - [`impacts`]: the impacts of a run, tracked from the forces either model reports;
//! - this module: where the wheels start and stop, the check that they stay on the rail, and
//!   the interaction [`Forces`] a model computes at one state.
//!
//! Something both models need to agree on goes here; the run itself (integration, outputs,
//! plots) is in [`crate::io`].

use crate::run::scenario::Scenario;
use crate::track::bending::DesignSample;
use crate::vehicle::Vehicle;
use crate::SimError;

pub mod impacts;
pub mod scenario;
pub mod table_check;

/// What the right-hand side computed at one state: the interaction forces.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Forces {
    /// Contact force per wheel (N, >= 0).
    pub contact_n: Vec<f64>,
    /// Contact point x_c per wheel (m).
    pub contact_x_m: Vec<f64>,
    /// Rail displacement at each wheel's contact point (m, z up).
    pub rail_z_m: Vec<f64>,
    /// Wheel vertical displacement per wheel (m, z up).
    pub wheel_z_m: Vec<f64>,
    /// Compression per wheel (m).
    pub compression_m: Vec<f64>,
    /// Railpad force, `[r * N_s + s]` (N, compression > 0).
    pub railpad_n: Vec<f64>,
    /// The design quantities of each flat wheel ([`crate::run::impacts::flat_wheels`]), at output
    /// samples only (empty after a right-hand side; [`crate::model::Model::evaluate_design`]).
    pub design: Vec<DesignSample>,
}

/// Every wheel, at `xs` (m) at time `t`, must be on the rail of length `rail_length` (both
/// the modal and the FE model check it); the error names the flags that move the wheels.
pub fn check_wheels_on_rail(xs: &[f64], t: f64, rail_length: f64) -> Result<(), SimError> {
    for (w, &x) in xs.iter().enumerate() {
        if !(x >= 0.0 && x <= rail_length) {
            return Err(SimError::invalid(
                "run.start_m / run.to_m (--start-m, --to-m, --duration-s)",
                format!(
                    "wheel {} is at x = {x:.3} m at t = {t:.4} s, off the {rail_length:.2} m rail; \
                     start further in, stop earlier or lengthen the track",
                    w + 1,
                ),
            ));
        }
    }
    Ok(())
}

/// Every wheel's position at the start (m): [`start_position`] plus its offset.
pub fn start_wheel_positions(scenario: &Scenario, vehicle: &Vehicle) -> Vec<f64> {
    let start = start_position(scenario, vehicle);
    vehicle
        .wheels()
        .iter()
        .map(|w| start + w.x_offset_m)
        .collect()
}

/// Where the front wheelset starts: `run.start_m`, or the rearmost wheelset in the middle of
/// the third sleeper bay.
pub fn start_position(scenario: &Scenario, vehicle: &Vehicle) -> f64 {
    if let Some(x) = scenario.run.start_m {
        return x;
    }
    let t = &scenario.track;
    let rearmost = vehicle
        .wheels()
        .iter()
        .map(|w| w.x_offset_m)
        .fold(0.0, f64::min);
    t.sleeper_x_m(2) + 0.5 * t.sleeper_spacing_m - rearmost
}

/// Where the front wheelset stops by default: the middle of the third sleeper bay from the
/// far end.
pub fn default_stop_position(scenario: &Scenario) -> f64 {
    let t = &scenario.track;
    t.sleeper_x_m(t.sleepers - 3) - 0.5 * t.sleeper_spacing_m
}
