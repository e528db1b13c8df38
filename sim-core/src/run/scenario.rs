//! The scenario: everything a simulation needs, read from a TOML file whose tables mirror the
//! modules (`[track]`, `[vehicle]`, `[contact]`, `[irregularity]`, `[run]`, `[solver]`,
//! `[output]`, `[fe]`). Every key has a default; unknown keys are errors that name the key.
//!
//! The built-in benchmark ([`Scenario::benchmark`], printed by `railmodal scenario --default`)
//! is the paper's: Table 1, 51 sleepers at 0.65 m, 32.5 m rails, 90 modes per rail, one loaded
//! wheelset at 100 km/h with a 150 mm x 2.15 mm rounded flat and Hertz contact. It is the file
//! `sim-core/scenarios/benchmark.toml`, compiled in.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::contact::irregularity::IrregularitySettings;
use crate::contact::ContactSettings;
use crate::integrate::hht::Hht;
use crate::integrate::SolverSettings;
use crate::track::TrackSettings;
use crate::vehicle::VehicleSettings;
use crate::SimError;

/// The built-in benchmark scenario, as commented TOML.
pub const BENCHMARK_TOML: &str = include_str!("../../scenarios/benchmark.toml");

/// Largest output rate (`run.output_rate_hz`), Hz: each sample costs about one evaluation of
/// the forces, so 1 MHz is already 20 times the integration's own work on the benchmark.
pub const MAX_OUTPUT_RATE_HZ: f64 = 1e6;

/// A whole scenario.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Rails, sleepers, railpads, ballast.
    pub track: TrackSettings,
    /// The vehicle.
    pub vehicle: VehicleSettings,
    /// The wheel–rail contact law.
    pub contact: ContactSettings,
    /// Wheel flats, out-of-roundness, corrugation, roughness.
    pub irregularity: IrregularitySettings,
    /// Speed, start, stop and output rate.
    pub run: RunSettings,
    /// The time integrator.
    pub solver: SolverSettings,
    /// What is written besides the contact forces.
    pub output: OutputSettings,
    /// The FE reference model's time step and mesh (used with `run.model = "fe"`).
    pub fe: FeSettings,
}

/// Which track model a run integrates (`run.model`, `--model`; `frf --method`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum TrackModel {
    /// The paper's modal substructuring ([`crate::model`]); the default.
    #[default]
    Modal,
    /// The FE reference model ([`crate::fe::dynamic`]).
    Fe,
}

impl std::fmt::Display for TrackModel {
    /// The name scenarios and flags use: `modal`, `fe`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            TrackModel::Modal => "modal",
            TrackModel::Fe => "fe",
        })
    }
}

/// The run (scenario table `[run]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunSettings {
    /// Track model: `modal` or `fe` [default: modal] (`--model`).
    pub model: TrackModel,
    /// Vehicle speed V (km/h) [default: 100] (`--speed-kmh`).
    pub speed_kmh: f64,
    /// Track x of the front wheelset at t = 0 (m) [default: the rearmost wheelset in the
    /// middle of the third sleeper bay, where the paper starts] (`--start-m`).
    pub start_m: Option<f64>,
    /// Stop when the front wheelset reaches this x (m) [default: the middle of the third
    /// sleeper bay from the far end] (`--to-m`). Exclusive with `duration_s`.
    pub to_m: Option<f64>,
    /// Or stop after this simulated time (s) (`--duration-s`).
    pub duration_s: Option<f64>,
    /// Output samples per second (Hz) [default: 20000] (`--output-rate-hz`).
    pub output_rate_hz: f64,
}

impl Default for RunSettings {
    fn default() -> Self {
        RunSettings {
            model: TrackModel::Modal,
            speed_kmh: 100.0,
            start_m: None,
            to_m: None,
            duration_s: None,
            output_rate_hz: 20_000.0,
        }
    }
}

/// Outputs (scenario table `[output]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputSettings {
    /// Sleepers (1-based) whose rail-seat (railpad) forces go into `history.csv`, both rails
    /// [default: `[26]`, the middle sleeper of the benchmark].
    pub rail_seat_sleepers: Vec<usize>,
    /// Write SVG and PNG plots [default: true].
    pub plots: bool,
}

impl Default for OutputSettings {
    fn default() -> Self {
        OutputSettings {
            rail_seat_sleepers: vec![26],
            plots: true,
        }
    }
}

impl Scenario {
    /// The built-in benchmark (see the module docs).
    pub fn benchmark() -> Self {
        Self::from_toml(BENCHMARK_TOML, Path::new("<built-in benchmark>"))
            .expect("the built-in benchmark scenario parses")
    }

    /// Parse a scenario from TOML text; `source` names it in errors. Relative roughness CSV
    /// paths are resolved against the folder of `source`.
    pub fn from_toml(text: &str, source: &Path) -> Result<Self, SimError> {
        let mut s: Scenario = toml::from_str(text).map_err(|e| SimError::Scenario {
            path: source.to_path_buf(),
            message: e.to_string(),
        })?;
        let dir = source.parent().unwrap_or(Path::new("."));
        for r in &mut s.irregularity.roughness {
            if r.csv.is_relative() {
                r.csv = dir.join(&r.csv);
            }
        }
        Ok(s)
    }

    /// Read a scenario file.
    pub fn from_file(path: &Path) -> Result<Self, SimError> {
        let text = std::fs::read_to_string(path).map_err(|e| SimError::io("reading", path, e))?;
        Self::from_toml(&text, path)
    }

    /// Speed (m/s).
    pub fn speed_m_s(&self) -> f64 {
        self.run.speed_kmh / 3.6
    }

    /// The load case in words, for plot captions and the console header: vehicle, speed,
    /// irregularities, wheel radius and contact law, e.g. `"wheelset at 100 km/h; rounded
    /// flat 150 x 2.15 mm on wheelset 1 right; R = 0.5 m; Hertz contact (C = 9.00e10
    /// N/m^1.5)"`.
    pub fn describe_load_case(&self) -> Result<String, SimError> {
        let ir = &self.irregularity;
        let r = ir.wheel_radius_m;
        let mut parts = vec![format!(
            "{} at {} km/h",
            self.vehicle.kind.name(),
            self.run.speed_kmh
        )];
        let flat = ir.flat.describe(r)?;
        parts.push(match ir.flat.kind {
            tables::FlatKind::None => flat,
            _ => format!("{flat} on {}", describe_wheels(&ir.flat.wheels)),
        });
        if !ir.corrugation.is_empty() {
            let c = &ir.corrugation[0];
            parts.push(format!(
                "corrugation {} mm, {} um peak to peak{}",
                c.wavelength_m * 1e3,
                c.amplitude_m * 1e6,
                if ir.corrugation.len() > 1 {
                    format!(" (+{} more)", ir.corrugation.len() - 1)
                } else {
                    String::new()
                }
            ));
        }
        parts.push(format!("R = {r} m"));
        parts.push(match self.contact.model.table_path() {
            None => format!(
                "Hertz contact (C = {:.3e} N/m^1.5)",
                self.contact.resolved_hertz_constant(r)
            ),
            Some(path) => {
                let name = path
                    .file_name()
                    .map_or(self.contact.model.to_string(), |n| {
                        n.to_string_lossy().into_owned()
                    });
                format!("table contact ({name})")
            }
        });
        Ok(parts.join("; "))
    }

    /// The scenario checked ([`Scenario::validate`]) as the type that the model, the FE
    /// reference and a run take: a [`ValidScenario`] exists only for a scenario that passed.
    pub fn validated(&self) -> Result<ValidScenario, SimError> {
        self.validate()?;
        Ok(ValidScenario(self.clone()))
    }

    /// Check every value that can be checked without building the model.
    pub fn validate(&self) -> Result<(), SimError> {
        self.track.validate()?;
        self.vehicle.validate()?;
        self.contact.validate()?;
        self.irregularity.validate()?;
        self.solver.validate()?;
        self.fe.validate()?;
        let r = &self.run;
        if !(r.speed_kmh > 0.0 && r.speed_kmh <= 500.0) {
            return Err(SimError::invalid(
                "run.speed_kmh (--speed-kmh)",
                format!("{}; allowed 0 < V <= 500 km/h", r.speed_kmh),
            ));
        }
        if !(r.output_rate_hz >= 1.0 && r.output_rate_hz <= MAX_OUTPUT_RATE_HZ) {
            return Err(SimError::invalid(
                "run.output_rate_hz (--output-rate-hz)",
                format!(
                    "{}; allowed 1 Hz to 1 MHz (each sample costs about one evaluation of the \
                     forces)",
                    r.output_rate_hz
                ),
            ));
        }
        if self.solver.method == crate::integrate::Method::Rk4
            && r.output_rate_hz * self.solver.rk4.step_s > 1.0 + 1e-9
        {
            return Err(SimError::invalid(
                "run.output_rate_hz (--output-rate-hz)",
                format!(
                    "{} Hz samples more often than the rk4 step solver.step_s (--step-s) = {} s \
                     (at most {:.0} Hz): a sample between two steps adds nothing; lower the \
                     rate or the step",
                    r.output_rate_hz,
                    self.solver.rk4.step_s,
                    1.0 / self.solver.rk4.step_s
                ),
            ));
        }
        if r.to_m.is_some() && r.duration_s.is_some() {
            return Err(SimError::invalid(
                "run.to_m / run.duration_s (--to-m / --duration-s)",
                "both given; give one of them",
            ));
        }
        if let Some(d) = r.duration_s {
            if !(d > 0.0 && d.is_finite()) {
                return Err(SimError::invalid(
                    "run.duration_s (--duration-s)",
                    format!("{d}; must be positive"),
                ));
            }
        }
        for &s in &self.output.rail_seat_sleepers {
            if !(1..=self.track.sleepers).contains(&s) {
                return Err(SimError::invalid(
                    "output.rail_seat_sleepers",
                    format!(
                        "sleeper {s}; the track has sleepers 1 to {}",
                        self.track.sleepers
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Wheels in words: `"wheelset 1 right"`, `"every wheel"`, or a list of wheel names.
fn describe_wheels(w: &crate::contact::irregularity::WheelSelection) -> String {
    use crate::contact::irregularity::WheelSelection;
    match w {
        WheelSelection::First => crate::vehicle::wheel_name(0),
        WheelSelection::All => "every wheel".into(),
        WheelSelection::Wheels(list) => list
            .iter()
            .map(|&n| crate::vehicle::wheel_name(n.saturating_sub(1)))
            .collect::<Vec<_>>()
            .join(", "),
    }
}

/// Rail elements per sleeper bay unless told otherwise (the paper's FE model, section 4.3).
pub const DEFAULT_ELEMENTS_PER_BAY: usize = 16;

/// Elements per sleeper unless told otherwise.
pub const DEFAULT_SLEEPER_ELEMENTS: usize = 12;

/// Largest time step unless told otherwise (s): 20 µs, 50 steps per period of 1 kHz (the
/// P1–P2 band of a wheel-flat impact). The step used divides the output interval.
pub const DEFAULT_TIME_STEP_S: f64 = 2e-5;

/// HHT-α parameter unless told otherwise (see [`crate::fe::dynamic`] for the choice).
pub const DEFAULT_HHT_ALPHA: f64 = 0.0;

/// Settings of the FE reference model (scenario table `[fe]`, used with `run.model = "fe"`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FeSettings {
    /// Largest time step h (s) [default: 2e-5]; the step used is the largest that divides the
    /// output interval into whole steps. Allowed: 1e-8 to 1e-3 s.
    pub time_step_s: f64,
    /// Rail elements per sleeper bay [default: 16, the paper's FE model, section 4.3].
    pub elements_per_bay: usize,
    /// Elements per sleeper [default: 12; at least 3 so that both rail seats are nodes].
    pub sleeper_elements: usize,
    /// HHT-α parameter, −1/3 ≤ α ≤ 0 [default: 0, Newmark's average-acceleration rule; module
    /// docs].
    pub hht_alpha: f64,
}

impl Default for FeSettings {
    fn default() -> Self {
        FeSettings {
            time_step_s: DEFAULT_TIME_STEP_S,
            elements_per_bay: DEFAULT_ELEMENTS_PER_BAY,
            sleeper_elements: DEFAULT_SLEEPER_ELEMENTS,
            hht_alpha: DEFAULT_HHT_ALPHA,
        }
    }
}

impl FeSettings {
    /// Check the settings (the mesh sizes are checked by [`crate::fe::track::TrackFe`]).
    pub fn validate(&self) -> Result<(), SimError> {
        let h = self.time_step_s;
        if !(1e-8..=1e-3).contains(&h) {
            return Err(SimError::invalid(
                "fe.time_step_s",
                format!("{h}; allowed 1e-8 to 1e-3 s (default 2e-5)"),
            ));
        }
        Hht::new(self.hht_alpha, h).map(|_| ())
    }
}

/// A [`Scenario`] that passed [`Scenario::validate`], made only by [`Scenario::validated`]:
/// what [`crate::model::Model::from_valid`], [`crate::fe::dynamic::FeSimulation::from_valid`]
/// and a run's internals take, so that each checks nothing again and an unchecked scenario
/// cannot reach them. Read it as a `&Scenario` (it derefs to one).
#[derive(Clone, Debug)]
pub struct ValidScenario(Scenario);

impl std::ops::Deref for ValidScenario {
    type Target = Scenario;
    fn deref(&self) -> &Scenario {
        &self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A checked scenario is the scenario itself; a bad one gets none, with validate's error.
    #[test]
    fn only_a_scenario_that_validates_becomes_a_valid_scenario() {
        let s = Scenario::benchmark();
        let v = s.validated().unwrap();
        assert_eq!(*v, s);
        let mut bad = s.clone();
        bad.run.speed_kmh = -1.0;
        let e = bad.validated().unwrap_err().to_string();
        assert_eq!(e, bad.validate().unwrap_err().to_string());
        assert!(e.contains("run.speed_kmh"), "{e}");
    }

    #[test]
    fn the_built_in_benchmark_parses_and_is_valid() {
        let s = Scenario::benchmark();
        s.validate().unwrap();
        assert_eq!(s.track, TrackSettings::default());
        assert_eq!(s.vehicle, VehicleSettings::default());
        assert_eq!(s.solver, SolverSettings::default());
    }

    #[test]
    fn unknown_keys_are_errors_that_name_the_key() {
        let e = Scenario::from_toml("[track]\nsleeperz = 3\n", Path::new("s.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("sleeperz") && e.contains("s.toml"), "{e}");
    }

    #[test]
    fn non_physical_values_are_refused_with_the_range() {
        let mut s = Scenario::benchmark();
        s.run.speed_kmh = -5.0;
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("--speed-kmh") && e.contains("500"), "{e}");
    }
}
