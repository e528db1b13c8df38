//! Track receptance (`railmodal frf`): the modal method of [`sim_core::frf::receptance`] or the FE
//! reference of [`sim_core::fe::harmonic`], on the CLI's uniform grid or at any frequencies.

use std::f64::consts::PI;

use numpy::{Complex64, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use railmodal_numeric::CancellationToken;
use sim_core::fe::harmonic::FeReceptance;
use sim_core::fe::track::TrackFe;
use sim_core::frf::receptance::{modal_receptance, FrequencyGrid, ModalTrack, ReceptanceSettings};
use sim_core::run::scenario::TrackModel;
use sim_core::SimError;

use crate::convert::{detached, guarded, keyboard_interrupt};
use crate::errors;
use crate::simulation::load_scenario;

/// The frequencies (Hz) and the complex receptance (m/N) at them.
type Receptance<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<Complex64>>);

/// The receptance of the scenario's track; returns (f (Hz), H (m/N), complex).
#[pyfunction]
#[pyo3(signature = (scenario=None, x_m=None, f_hz=None, fmin_hz=0.0, fmax_hz=3000.0, df_hz=1.0, method="modal", rail_modes=None, elements_per_bay=sim_core::run::scenario::DEFAULT_ELEMENTS_PER_BAY, rail=0))]
#[allow(clippy::too_many_arguments)]
pub fn frf<'py>(
    py: Python<'py>,
    scenario: Option<&Bound<'py, PyAny>>,
    x_m: Option<f64>,
    f_hz: Option<PyReadonlyArray1<'py, f64>>,
    fmin_hz: f64,
    fmax_hz: f64,
    df_hz: f64,
    method: &str,
    rail_modes: Option<String>,
    elements_per_bay: usize,
    rail: usize,
) -> PyResult<Receptance<'py>> {
    guarded(|| {
        // `frf --method`'s words, parsed as the flag parses them.
        let method: TrackModel = sim_core::io::cli::one_of(method)
            .map_err(|allowed| errors::invalid("--method", format!("{method:?}; {allowed}")))?;
        let mut scenario = load_scenario(scenario)?;
        if let Some(n) = rail_modes {
            // Parsed and applied by the CLI's own code (`--rail-modes` of `railmodal simulate`,
            // which `railmodal frf` shares), so every value it accepts works here, with its
            // messages.
            scenario =
                sim_core::io::cli::apply_simulate_flags(scenario, [format!("--rail-modes={n}")])
                    .map_err(errors::sim)?;
        }
        let track = &scenario.track;
        track.validate().map_err(errors::sim)?;
        let settings = ReceptanceSettings {
            rail,
            x_m,
            rail_modes: None,
            grid: FrequencyGrid {
                fmin_hz,
                fmax_hz,
                df_hz,
            },
        };
        let frequencies: Vec<f64> = match &f_hz {
            Some(f) => {
                let f = f.as_slice()?.to_vec();
                if let Some(bad) = f.iter().find(|f| !(f.is_finite() && **f >= 0.0)) {
                    return Err(errors::invalid(
                        "f_hz",
                        format!("{bad} Hz; every frequency must be finite and >= 0"),
                    ));
                }
                f
            }
            None => {
                settings.grid.validate().map_err(errors::sim)?;
                settings.grid.frequencies_hz()
            }
        };
        let x = settings.point_on(track).map_err(errors::sim)?;
        let on_grid = f_hz.is_none();
        // Cancelled on Ctrl-C: the FE sweep stops at the next frequency.
        let cancel = CancellationToken::new();
        let work = || -> Result<Vec<Complex64>, SimError> {
            match method {
                TrackModel::Modal if on_grid => Ok(modal_receptance(track, &settings)?.h_m_per_n),
                TrackModel::Modal => {
                    let modes =
                        ModalTrack::new(track, settings.rail_modes_on(track)?)?.decompose()?;
                    let h = modes.point_receptance(rail, x)?;
                    Ok(frequencies.iter().map(|&f| h.at_hz(f)).collect())
                }
                TrackModel::Fe => {
                    let fe = TrackFe::new(track, elements_per_bay)?;
                    let point = FeReceptance::new(&fe, rail, x)?;
                    let mut h = Vec::with_capacity(frequencies.len());
                    for &f in &frequencies {
                        if cancel.is_cancelled() {
                            break;
                        }
                        h.push(point.at_omega(2.0 * PI * f)?);
                    }
                    Ok(h)
                }
            }
        };
        let ran = detached(py, &cancel, work)?;
        let h = match ran.interrupted {
            Some(_) => {
                let done = ran.value.map_or(0, |h| h.len());
                return Err(keyboard_interrupt(format!(
                    "receptance interrupted after {done} of {} frequencies",
                    frequencies.len()
                )));
            }
            None => ran.value.map_err(errors::sim)?,
        };
        Ok((
            PyArray1::from_vec(py, frequencies),
            PyArray1::from_vec(py, h),
        ))
    })
}
