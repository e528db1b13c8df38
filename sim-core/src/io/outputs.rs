//! What a run records ([`crate::io::simulate`]): the summary (`summary.json`, [`Summary`]) and
//! the sampled history (`history.csv`, [`History`]), which the plots ([`crate::io::plots`])
//! draw.

use serde::Serialize;

use crate::run::impacts::Impact;

/// `summary.json` (SPEC §10 keys first; arrays are per wheel).
#[derive(Clone, Debug, Default, Serialize)]
pub struct Summary {
    /// Static contact force per wheel (N).
    pub static_contact_force_n: Vec<f64>,
    /// Static rail deflection under each wheel (m, z up: negative is down).
    pub static_rail_deflection_m: Vec<f64>,
    /// Largest contact force per wheel (N).
    pub peak_contact_force_n: Vec<f64>,
    /// Smallest contact force per wheel (N).
    pub min_contact_force_n: Vec<f64>,
    /// Time without contact per wheel (s), summed over the output samples.
    pub loss_of_contact_s: Vec<f64>,
    /// Integration steps (accepted; the FE model's time steps).
    pub steps: u64,
    /// Wall time of the integration (s).
    pub wall_time_s: f64,
    /// "finished", "diverged" or "interrupted".
    pub status: String,
    /// The error, if the run did not finish.
    pub message: Option<String>,
    /// Simulated time (s).
    pub simulated_s: f64,
    /// Rejected steps.
    pub rejected_steps: u64,
    /// Right-hand-side evaluations (the FE model: back-substitutions with its factored
    /// effective matrix).
    pub rhs_evaluations: u64,
    /// Largest railpad force of the recorded rail seats (N).
    pub peak_rail_seat_force_n: f64,
    /// Speed (m/s).
    pub speed_m_s: f64,
    /// States of the model (the FE model: 2 × its DOFs, as first-order equations count them).
    pub states: usize,
    /// The track model: "modal" or "fe".
    pub model: String,
    /// Elastic rail modes per rail (the modal model; 0 for the FE model).
    pub rail_modes: usize,
    /// Elastic sleeper modes per sleeper (the modal model; 0 for the FE model).
    pub sleeper_modes: usize,
    /// The track's discretisation in words: the mode counts and their top frequencies, or the
    /// FE mesh.
    pub track_discretisation: String,
    /// The time integrator that ran: "exponential", "tsit5" or "rk4" (modal), "hht-alpha"
    /// (the FE model's fixed-step stepper).
    pub integrator: String,
    /// How the contact forces compared with the contact table's range (table runs only).
    pub out_of_range: Option<OutOfRange>,
    /// Warnings (also printed by the CLI): a table that does not quite match the scenario,
    /// forces beyond the table's load range, a run cut short by the track's length.
    pub warnings: Vec<String>,
    /// The load case in words ([`crate::run::scenario::Scenario::describe_load_case`]).
    pub load_case: String,
    /// The track's layout in words ([`crate::track::TrackSettings::describe_layout`]).
    pub track_layout: String,
    /// Each wheel's name, in the order of the per-wheel arrays and of history.csv's
    /// columns `_1`, `_2`, ...: "wheelset 1 right", "wheelset 1 left", ...
    pub wheel_names: Vec<String>,
    /// The wheels with the flat (1-based).
    pub flat_wheels: Vec<usize>,
    /// Each passage of the flat under its wheel ([`crate::run::impacts`]): peak, minimum and
    /// contact-loss time per impact, and the design quantities over its window (peak
    /// rail-seat force and its sleeper, ballast force, rail and sleeper bending moments).
    pub impacts: Vec<Impact>,
    /// Static rail bending moment under each wheel (N m, sagging +; [`crate::track::bending`]).
    pub static_rail_bending_moment_nm: Vec<f64>,
}

/// Contact forces outside the contact table's load range, as counted over the output samples
/// (per wheel) and, for the modal model, over every evaluation of the table's law
/// ([`tables::ContactLaw::out_of_range`]; the integrator's stages and its rejected steps
/// included). Past the table's top load the force is extrapolated by each angle's power law.
#[derive(Clone, Debug, Default, Serialize)]
pub struct OutOfRange {
    /// The table's smallest and largest load (N).
    pub table_load_range_n: [f64; 2],
    /// The table's first and last angle (rad).
    pub table_angle_range_rad: [f64; 2],
    /// Output samples with the wheel in contact, per wheel.
    pub samples_in_contact: Vec<u64>,
    /// Output samples with a force above the table's largest load, per wheel.
    pub samples_above_load_range: Vec<u64>,
    /// Output samples with a positive force below the table's smallest load, per wheel.
    pub samples_below_load_range: Vec<u64>,
    /// Evaluations of the table's law below its load range (modal model).
    pub evaluations_below_load_range: Option<u64>,
    /// Evaluations above its load range (modal model).
    pub evaluations_above_load_range: Option<u64>,
    /// Evaluations outside its angle range, where the round wheel's law applies: normal away
    /// from the flat (modal model).
    pub evaluations_outside_angle_range: Option<u64>,
}

/// Share of the in-contact output samples below the table's smallest load above which a run
/// warns (forces above its largest load warn from the first sample: they are the impact
/// peaks).
pub const BELOW_RANGE_WARNING_SHARE: f64 = 0.01;

/// Most output samples a run may write (`history.csv` rows).
pub const MAX_OUTPUT_SAMPLES: f64 = 1e8;

/// Most rows of the history kept in memory ([`History`]); a longer run keeps every
/// [`History::every`]-th sample (history.csv has them all).
pub const MAX_KEPT_ROWS: usize = 100_000;

/// The recorded history (streamed to `history.csv`; in memory at most [`MAX_KEPT_ROWS`] rows).
#[derive(Clone, Debug, Default)]
pub struct History {
    /// Column names.
    pub columns: Vec<String>,
    /// Rows, one per kept output sample: every sample of a run of up to [`MAX_KEPT_ROWS`]
    /// samples, else every [`History::every`]-th.
    pub rows: Vec<Vec<f64>>,
    /// Samples per kept row (1: every sample is kept); a power of 2.
    pub every: usize,
}

impl History {
    /// Column `name` as a vector.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }
}
