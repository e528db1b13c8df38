//! A simulation run: the model, the static equilibrium, the time integration and the outputs
//! (`history.csv`, `summary.json`, plots; SPEC §10), with the modal model or the FE reference
//! model ([`crate::fe::dynamic`], `run.model = "fe"`): the same columns, keys and plots.
//!
//! Nothing is lost on failure or interruption: the history is streamed to `history.csv` as it
//! is sampled, and `summary.json` is written for whatever was computed, with `"status"` saying
//! whether the run finished, diverged or was interrupted.

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::fe::dynamic::FeSimulation;
use crate::integrate::{integrate, Method, OdeSystem, SolverSettings, TimeSpan};
use crate::io::history_csv::HistoryCsv;
use crate::io::outputs::{
    History, OutOfRange, Summary, BELOW_RANGE_WARNING_SHARE, MAX_KEPT_ROWS, MAX_OUTPUT_SAMPLES,
};
use crate::model::Model;
use crate::run::impacts::ImpactTracker;
use crate::run::scenario::{Scenario, TrackModel, ValidScenario};
use crate::run::{default_stop_position, Forces};
use crate::SimError;
use railmodal_numeric::{CancellationToken, Observer};

/// Options of a run that are not part of the scenario.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Output directory.
    pub out: PathBuf,
    /// Told the run's progress in microseconds of simulated time ("simulated"); default
    /// none. The command line's bar is [`crate::io::cli::TerminalProgress::simulation`].
    pub progress: Observer,
    /// Polled at every output sample: once cancelled, the run stops there and writes what it
    /// has, with `summary.status` "interrupted".
    pub cancel: CancellationToken,
}

/// The result of [`run`].
#[derive(Debug)]
pub struct RunResult {
    /// The summary (as written).
    pub summary: Summary,
    /// The history (as written).
    pub history: History,
}

/// The observer and the token of a run ([`RunOptions`]).
struct Watch {
    progress: Observer,
    cancel: CancellationToken,
}

/// Run `scenario` with its track model (`run.model`: the modal model, or the FE reference
/// model of [`crate::fe::dynamic`]), writing into `options.out`. A run that diverges still
/// writes its history and summary and then returns the error.
pub fn run(scenario: &Scenario, options: &RunOptions) -> Result<RunResult, SimError> {
    let scenario = &scenario.validated()?;
    let provenance = Provenance::of(scenario)?;
    check_output_dir(&options.out)?;
    let out = Some(options.out.as_path());
    let watch = Watch {
        progress: options.progress.clone(),
        cancel: options.cancel.clone(),
    };
    match scenario.run.model {
        TrackModel::Modal => run_modal(scenario, out, watch, provenance),
        TrackModel::Fe => run_fe(scenario, out, watch, provenance),
    }
}

/// Run `scenario` as [`run`] does, computing exactly the same history and summary, but write
/// no files (for front ends that keep the results in memory, such as the Python package; the
/// history kept is bounded as [`History`] says). A run that diverges or is interrupted is not
/// an error here: it returns what was computed, with `summary.status` "diverged" (and
/// `summary.message`) or "interrupted" (`cancel`). `progress` as [`RunOptions::progress`].
pub fn run_in_memory(
    scenario: &Scenario,
    progress: &Observer,
    cancel: &CancellationToken,
) -> Result<RunResult, SimError> {
    let scenario = &scenario.validated()?;
    let provenance = Provenance::of(scenario)?;
    let watch = Watch {
        progress: progress.clone(),
        cancel: cancel.clone(),
    };
    match scenario.run.model {
        TrackModel::Modal => run_modal(scenario, None, watch, provenance),
        TrackModel::Fe => run_fe(scenario, None, watch, provenance),
    }
}

/// Create the output directory, if there is one.
fn create_out(out: Option<&Path>) -> Result<(), SimError> {
    match out {
        Some(dir) => std::fs::create_dir_all(dir).map_err(|e| SimError::io("creating", dir, e)),
        None => Ok(()),
    }
}

/// The output folder must be a folder (or not exist yet).
fn check_output_dir(out: &Path) -> Result<(), SimError> {
    if out.exists() && !out.is_dir() {
        return Err(SimError::invalid(
            "--out",
            format!(
                "{} exists and is not a folder; give a folder",
                out.display()
            ),
        ));
    }
    Ok(())
}

/// What made a run's outputs, written into its folder before the run starts
/// (`scenario.toml`, the resolved scenario; `provenance.json`, the rest), and the contact
/// table's checks.
struct Provenance {
    /// The table's path, header and range, with Table runs.
    table: Option<TableInfo>,
    /// Warnings from the table's checks.
    warnings: Vec<String>,
    /// The Hertz constant of a Hertz run (N/m^1.5).
    hertz_constant: Option<f64>,
}

struct TableInfo {
    path: PathBuf,
    crc32: u32,
    software_version: String,
    angles_rad: [f64; 2],
    loads_n: [f64; 2],
}

impl Provenance {
    /// Read and check the contact table of `scenario`, if it has one
    /// ([`crate::run::table_check::check_table_against_scenario`]).
    fn of(scenario: &ValidScenario) -> Result<Self, SimError> {
        let c = &scenario.contact;
        let Some(path) = c.model.table_path() else {
            return Ok(Provenance {
                table: None,
                warnings: Vec::new(),
                hertz_constant: Some(
                    c.resolved_hertz_constant(scenario.irregularity.wheel_radius_m),
                ),
            });
        };
        let path = path.to_path_buf();
        let table = crate::contact::read_table(&path)?;
        let check = crate::run::table_check::check_table_against_scenario(&table, &path, scenario)?;
        let last = |v: &[f64]| v[v.len() - 1];
        Ok(Provenance {
            table: Some(TableInfo {
                crc32: tables::codec::payload_crc32(&table),
                software_version: table.header.software_version.clone(),
                angles_rad: [table.angles_rad[0], last(&table.angles_rad)],
                loads_n: [table.loads_n[0], last(&table.loads_n)],
                path,
            }),
            warnings: check.warnings,
            hertz_constant: None,
        })
    }

    /// Write `scenario.toml` and `provenance.json` into `dir`.
    fn write(&self, scenario: &Scenario, dir: &Path) -> Result<(), SimError> {
        let toml = toml::to_string_pretty(scenario).map_err(|e| {
            SimError::invalid("scenario", format!("cannot be written as TOML: {e}"))
        })?;
        let path = dir.join("scenario.toml");
        std::fs::write(
            &path,
            format!(
                "# The resolved scenario of this run (file and flags); rerun it with\n\
                 # railmodal simulate scenario.toml --out DIR\n{toml}"
            ),
        )
        .map_err(|e| SimError::io("writing", &path, e))?;
        let table = self.table.as_ref().map(|t| {
            serde_json::json!({
                "path": t.path.display().to_string(),
                "absolute_path": std::fs::canonicalize(&t.path)
                    .map(|p| p.display().to_string())
                    .unwrap_or_default(),
                "payload_crc32": format!("{:08x}", t.crc32),
                "software_version": t.software_version,
                "angle_range_rad": t.angles_rad,
                "load_range_n": t.loads_n,
            })
        });
        let started = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        let value = serde_json::json!({
            "software": concat!("railmodal (sim-core) ", env!("CARGO_PKG_VERSION")),
            "command_line": std::env::args_os()
                .map(|a| a.to_string_lossy().into_owned())
                .collect::<Vec<_>>(),
            "working_directory": std::env::current_dir()
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
            "started_unix_s": started,
            "scenario": "scenario.toml",
            "contact_table": table,
            "hertz_constant_n_per_m1_5": self.hertz_constant,
        });
        let path = dir.join("provenance.json");
        let text = serde_json::to_string_pretty(&value).expect("plain values serialise");
        std::fs::write(&path, text + "\n").map_err(|e| SimError::io("writing", &path, e))
    }
}

/// `force_rtol` above which the exponential integrator's contact force histories are no
/// longer within a few per cent of the converged run's.
const LOOSE_FORCE_RTOL: f64 = 1e-2;

/// A warning if the exponential integrator runs with a `force_rtol` above
/// [`LOOSE_FORCE_RTOL`]. Measured on the benchmark's 1 s run (nine impacts), the largest
/// difference of a contact force sample from the defaults' run: 1.4 % of the peak at 1e-2,
/// 6.8 % at 3e-2 and 17 % at 0.1 (where wheel 1 still peaks within 1 %), against 0.37 % of the
/// defaults from a tight run (`docs/performance.md`, sixteenth session).
fn loose_force_tolerance(solver: &SolverSettings) -> Option<String> {
    let f = solver.exponential.force_rtol;
    (solver.method == Method::Exponential && f > LOOSE_FORCE_RTOL).then(|| {
        format!(
            "solver.exponential.force_rtol = {f} is loose: above {LOOSE_FORCE_RTOL} the contact \
             forces between the peaks can be off by several per cent of the peak (on the \
             benchmark's 1 s run 6.8 % at 0.03, 17 % at 0.1, while the peak stays within 1 %); \
             the default is 1e-3"
        )
    })
}

/// The modal run: [`Model`] integrated by [`integrate`].
fn run_modal(
    scenario: &ValidScenario,
    out: Option<&Path>,
    watch: Watch,
    provenance: Provenance,
) -> Result<RunResult, SimError> {
    let mut model = Model::from_valid(scenario)?;
    let start_x: Vec<f64> = (0..model.wheel_count())
        .map(|w| model.wheel_x(w, 0.0))
        .collect();
    let mut provenance = provenance;
    let (t1, dt) = run_span(scenario, &start_x, model.speed_m_s(), &mut provenance)?;
    model.check_wheels_on_the_track(t1)?;
    create_out(out)?;
    let st = model.static_equilibrium()?;
    if let Some(imbalance) = st.start_imbalance_n {
        provenance.warnings.push(format!(
            "the static start takes the tension-less pads and ballast as linear (the model has \
             no rail weight or fastening preload to seat them): the tension it leaves in the \
             lifted ones, at most {:.2} kN ({:.2} % of the static wheel load), is released at \
             t = 0 and settles in the run-in",
            imbalance / 1e3,
            100.0 * imbalance / model.vehicle.static_wheel_load_n()
        ));
    }
    let static_moments = (0..model.wheel_count())
        .map(|w| model.rail_moment(&st.state, w))
        .collect();
    let mut solver = scenario.solver.clone();
    solver.method = resolved_method(&model, solver.method);
    if let Some(w) = loose_force_tolerance(&solver) {
        provenance.warnings.push(w);
    }
    let track = &scenario.track;
    // Count the table's out-of-range evaluations of the time integration only.
    let law = match &model.contact {
        crate::contact::WheelRailContact::Table { law, .. } => Some(law.clone()),
        crate::contact::WheelRailContact::Hertz { .. } => None,
    };
    if let Some(law) = &law {
        law.reset_counters();
    }
    let mut rec = Recording::start(
        scenario,
        out,
        watch,
        provenance,
        &st.forces,
        Summary {
            speed_m_s: model.speed_m_s(),
            states: model.dim(),
            model: "modal".into(),
            rail_modes: model.track.rail_modes().elastic_len(),
            sleeper_modes: model.track.sleeper_mode_count() - 2,
            track_discretisation: track
                .describe_built_modes(model.track.rail_modes(), model.track.sleeper_modes()),
            integrator: solver.method.to_string(),
            static_rail_bending_moment_nm: static_moments,
            ..Summary::default()
        },
        t1,
        dt,
    )?;
    let span = TimeSpan::new(0.0, t1, dt);
    let started = Instant::now();
    let outcome = if solver.method == Method::Exponential {
        let mut observer = |m: &Model, t: f64, forces: &Forces| {
            let x: Vec<f64> = (0..m.wheel_count()).map(|w| m.wheel_x(w, t)).collect();
            rec.sample(t, &x, forces)
        };
        crate::model::exponential::integrate(&mut model, &solver, &span, &st.state, &mut observer)
    } else {
        let mut observer = |m: &mut Model, t: f64, y: &[f64]| {
            // Evaluate the forces at exactly this state.
            m.evaluate_forces(t, y);
            m.evaluate_design(y);
            let x: Vec<f64> = (0..m.wheel_count()).map(|w| m.wheel_x(w, t)).collect();
            rec.sample(t, &x, &m.forces)
        };
        integrate(&mut model, &solver, &span, &st.state, &mut observer)
    };
    let wall = started.elapsed().as_secs_f64();
    let (stats, failure) = match outcome {
        Ok(o) => (o.stats, None),
        Err(e) => (e.stats, Some(SimError::from(e))),
    };
    let work = Work {
        steps: stats.accepted_steps,
        rejected_steps: stats.rejected_steps,
        rhs_evaluations: stats.rhs_evals,
        wall_time_s: wall,
    };
    if let (Some(law), Some(o)) = (&law, rec.summary.out_of_range.as_mut()) {
        let c = law.out_of_range();
        o.evaluations_below_load_range = Some(c.below_load_range);
        o.evaluations_above_load_range = Some(c.above_load_range);
        o.evaluations_outside_angle_range = Some(c.outside_angle_range);
    }
    rec.finish(scenario, out, work, failure)
}

/// The method `method` resolves to for `model`: `auto` is `exponential` when the model's
/// couplings are linear ([`crate::model::exponential::unsupported_reason`]), else `tsit5`.
pub fn resolved_method(model: &Model, method: Method) -> Method {
    match method {
        Method::Auto if crate::model::exponential::unsupported_reason(model).is_none() => {
            Method::Exponential
        }
        Method::Auto => Method::Tsit5,
        m => m,
    }
}

/// The FE run: [`FeSimulation`] stepped at its fixed step, sampled every output interval.
fn run_fe(
    scenario: &ValidScenario,
    out: Option<&Path>,
    watch: Watch,
    provenance: Provenance,
) -> Result<RunResult, SimError> {
    let mut sim = FeSimulation::from_valid(scenario)?;
    let start_x: Vec<f64> = (0..sim.wheel_count())
        .map(|w| sim.wheel_x(w, 0.0))
        .collect();
    let mut provenance = provenance;
    let (t1, dt) = run_span(scenario, &start_x, sim.speed_m_s(), &mut provenance)?;
    sim.check_wheels_on_the_track(t1)?;
    create_out(out)?;
    let st = sim.static_equilibrium()?;
    let static_moments = (0..sim.wheel_count()).map(|w| sim.rail_moment(w)).collect();
    let mut rec = Recording::start(
        scenario,
        out,
        watch,
        provenance,
        &st.forces,
        Summary {
            speed_m_s: sim.speed_m_s(),
            states: sim.states(),
            model: "fe".into(),
            track_discretisation: format!(
                "FE: {} rail elements per bay, {} elements per sleeper",
                scenario.fe.elements_per_bay, scenario.fe.sleeper_elements
            ),
            integrator: "hht-alpha".into(),
            static_rail_bending_moment_nm: static_moments,
            ..Summary::default()
        },
        t1,
        dt,
    )?;
    let samples = TimeSpan::new(0.0, t1, dt).sample_count();
    let per_sample = sim.steps_per_output();
    let wheel_x = |sim: &FeSimulation, t: f64| -> Vec<f64> {
        (0..sim.wheel_count()).map(|w| sim.wheel_x(w, t)).collect()
    };
    let started = Instant::now();
    let mut failure = None;
    let mut flow = rec.sample(0.0, &wheel_x(&sim, 0.0), &st.forces);
    'samples: for k in 1..samples {
        if flow.is_break() {
            break;
        }
        for _ in 0..per_sample {
            if let Err(e) = sim.step() {
                failure = Some(e);
                break 'samples;
            }
        }
        // The sample time exactly on the output grid (the steps' sum drifts by rounding).
        let t = k as f64 * dt;
        flow = rec.sample(t, &wheel_x(&sim, t), &sim.forces());
    }
    let work = Work {
        steps: sim.stats().steps,
        rejected_steps: 0,
        rhs_evaluations: sim.stats().back_substitutions,
        wall_time_s: started.elapsed().as_secs_f64(),
    };
    rec.finish(scenario, out, work, failure)
}

/// Work counters of a run for the summary.
struct Work {
    steps: u64,
    rejected_steps: u64,
    rhs_evaluations: u64,
    wall_time_s: f64,
}

/// The outputs of a run while it runs: history.csv streamed, the history kept, the summary's
/// extremes, the progress and the cancellation; shared by the modal and the FE runs.
struct Recording {
    /// history.csv; `None` for a run in memory.
    csv: Option<HistoryCsv>,
    history: History,
    summary: Summary,
    watch: Watch,
    /// The progress reported so far (µs of simulated time).
    shown_us: u64,
    seats: Vec<(usize, usize)>,
    sleepers: usize,
    dt: f64,
    write_error: Option<SimError>,
    /// Output samples so far.
    samples: usize,
    /// Time of the last sample (s).
    last_t: f64,
    /// The table's load range (N), with a table.
    load_range: Option<[f64; 2]>,
    /// The flat's passages.
    impacts: ImpactTracker,
}

impl Recording {
    /// Open history.csv in `out` (which must exist; `None`: no files) and start the summary
    /// `summary` with the static forces.
    #[allow(clippy::too_many_arguments)] // the run's parts, each used once
    fn start(
        scenario: &Scenario,
        out: Option<&Path>,
        watch: Watch,
        provenance: Provenance,
        static_forces: &Forces,
        summary: Summary,
        t1: f64,
        dt: f64,
    ) -> Result<Self, SimError> {
        if let Some(dir) = out {
            provenance.write(scenario, dir)?;
        }
        let seats = rail_seats(scenario);
        let nw = static_forces.contact_n.len();
        let columns = history_columns(nw, &seats);
        let csv = match out {
            Some(dir) => Some(HistoryCsv::create(&dir.join("history.csv"), &columns)?),
            None => None,
        };
        let impacts = ImpactTracker::new(scenario, nw)?;
        let out_of_range = provenance.table.as_ref().map(|t| OutOfRange {
            table_load_range_n: t.loads_n,
            table_angle_range_rad: t.angles_rad,
            samples_in_contact: vec![0; nw],
            samples_above_load_range: vec![0; nw],
            samples_below_load_range: vec![0; nw],
            ..OutOfRange::default()
        });
        Ok(Recording {
            csv,
            history: History {
                columns,
                rows: Vec::new(),
                every: 1,
            },
            summary: Summary {
                static_contact_force_n: static_forces.contact_n.clone(),
                static_rail_deflection_m: static_forces.rail_z_m.clone(),
                peak_contact_force_n: vec![f64::NEG_INFINITY; nw],
                min_contact_force_n: vec![f64::INFINITY; nw],
                loss_of_contact_s: vec![0.0; nw],
                out_of_range,
                warnings: provenance.warnings,
                load_case: scenario.describe_load_case()?,
                track_layout: scenario.track.describe_layout(),
                wheel_names: (0..nw).map(crate::vehicle::wheel_name).collect(),
                flat_wheels: impacts.wheels().iter().map(|w| w + 1).collect(),
                ..summary
            },
            watch: started(watch, t1),
            shown_us: 0,
            seats,
            sleepers: scenario.track.sleepers,
            dt,
            write_error: None,
            samples: 0,
            last_t: 0.0,
            load_range: provenance.table.as_ref().map(|t| t.loads_n),
            impacts,
        })
    }

    /// Record the sample at `t` (wheel centres `wheel_x`, interaction forces `forces`); breaks
    /// on a write error or an interruption.
    fn sample(&mut self, t: f64, wheel_x: &[f64], forces: &Forces) -> ControlFlow<()> {
        let row = history_row(t, wheel_x, forces, &self.seats, self.sleepers);
        let s = &mut self.summary;
        for (w, &f) in forces.contact_n.iter().enumerate() {
            s.peak_contact_force_n[w] = s.peak_contact_force_n[w].max(f);
            s.min_contact_force_n[w] = s.min_contact_force_n[w].min(f);
            if f <= 0.0 {
                s.loss_of_contact_s[w] += self.dt;
            }
        }
        self.impacts.sample(wheel_x, forces, self.dt);
        for &(sl, r) in &self.seats {
            let f = forces.railpad_n[r * self.sleepers + sl].abs();
            s.peak_rail_seat_force_n = s.peak_rail_seat_force_n.max(f);
        }
        if let (Some([lo, hi]), Some(o)) = (self.load_range, s.out_of_range.as_mut()) {
            for (w, &f) in forces.contact_n.iter().enumerate() {
                if f > 0.0 {
                    o.samples_in_contact[w] += 1;
                    if f > hi {
                        o.samples_above_load_range[w] += 1;
                    } else if f < lo {
                        o.samples_below_load_range[w] += 1;
                    }
                }
            }
        }
        if let Some(Err(e)) = self.csv.as_mut().map(|csv| csv.write(&row)) {
            self.write_error = Some(e);
            return ControlFlow::Break(());
        }
        self.last_t = t;
        if self.samples.is_multiple_of(self.history.every) {
            self.history.rows.push(row);
            if self.history.rows.len() > MAX_KEPT_ROWS {
                // Keep every other row: the kept samples are then the multiples of 2 every.
                let mut k = 0;
                self.history.rows.retain(|_| {
                    k += 1;
                    k % 2 == 1
                });
                self.history.every *= 2;
            }
        }
        self.samples += 1;
        let t_us = (t * 1e6) as u64;
        self.watch
            .progress
            .advance(t_us.saturating_sub(self.shown_us));
        self.shown_us = self.shown_us.max(t_us);
        if self.watch.cancel.is_cancelled() {
            return ControlFlow::Break(());
        }
        ControlFlow::Continue(())
    }

    /// Flush history.csv, write summary.json (status from `failure` and the interruption
    /// flag) and the plots into `out`; with no `out`, write nothing and return a diverged run
    /// as a result.
    fn finish(
        mut self,
        scenario: &Scenario,
        out: Option<&Path>,
        work: Work,
        failure: Option<SimError>,
    ) -> Result<RunResult, SimError> {
        self.watch.progress.finish();
        if let Some(csv) = &mut self.csv {
            csv.finish()?;
        }
        if let Some(e) = self.write_error {
            return Err(e);
        }
        let s = &mut self.summary;
        s.wall_time_s = work.wall_time_s;
        s.steps = work.steps;
        s.rejected_steps = work.rejected_steps;
        s.rhs_evaluations = work.rhs_evaluations;
        s.simulated_s = self.last_t;
        s.impacts = self.impacts.impacts();
        if let Some(o) = &s.out_of_range {
            let [lo, hi] = o.table_load_range_n;
            for w in 0..o.samples_in_contact.len() {
                let (above, below) = (o.samples_above_load_range[w], o.samples_below_load_range[w]);
                let contact = o.samples_in_contact[w].max(1) as f64;
                if above > 0 {
                    s.warnings.push(format!(
                        "wheel {}: the contact force exceeded the table's largest load {:.1} kN \
                         in {above} output samples (peak {:.1} kN), where it is extrapolated by \
                         the power law of each angle; sweep the table to a higher load \
                         (--loads-n) for these peaks",
                        w + 1,
                        hi / 1e3,
                        s.peak_contact_force_n[w] / 1e3
                    ));
                }
                if below as f64 > BELOW_RANGE_WARNING_SHARE * contact {
                    s.warnings.push(format!(
                        "wheel {}: the contact force was below the table's smallest load {:.1} \
                         kN in {below} of {} samples in contact ({:.1} %), where it is \
                         extrapolated; sweep the table from a lower load",
                        w + 1,
                        lo / 1e3,
                        o.samples_in_contact[w],
                        100.0 * below as f64 / contact
                    ));
                }
            }
        }
        let result = match failure {
            None => {
                s.status = if self.watch.cancel.is_cancelled() {
                    "interrupted".into()
                } else {
                    "finished".into()
                };
                Ok(())
            }
            Some(cause) => {
                let message = crate::io::hints::render(&cause);
                s.status = "diverged".into();
                s.message = Some(message.clone());
                match out {
                    Some(dir) => Err(SimError::Diverged {
                        source: Box::new(cause),
                        message,
                        out: dir.to_path_buf(),
                    }),
                    None => Ok(()),
                }
            }
        };
        if let Some(dir) = out {
            #[cfg(not(feature = "plots"))]
            if scenario.output.plots {
                self.summary.warnings.push(
                    "no plots: output.plots is true, but sim-core was built without its \
                     feature plots"
                        .into(),
                );
            }
            write_summary(&dir.join("summary.json"), &self.summary)?;
            #[cfg(feature = "plots")]
            if scenario.output.plots && !self.history.rows.is_empty() {
                crate::io::plots::write_plots(&self.history, &self.summary, dir)?;
            }
        }
        result.map(|()| RunResult {
            summary: self.summary,
            history: self.history,
        })
    }
}

/// End time and output interval of the run.
fn time_span(scenario: &Scenario, x_front: f64, v: f64) -> Result<(f64, f64), SimError> {
    let t1 = match (scenario.run.duration_s, scenario.run.to_m) {
        (Some(d), _) => d,
        (None, to) => {
            let to = to.unwrap_or_else(|| default_stop_position(scenario));
            let t = (to - x_front) / v;
            if !(t > 0.0) {
                return Err(SimError::invalid(
                    "run.to_m (--to-m)",
                    format!("{to} m is not ahead of the front wheelset's start {x_front:.3} m"),
                ));
            }
            t
        }
    };
    let dt = 1.0 / scenario.run.output_rate_hz;
    // A whole number of output intervals.
    let n = (t1 / dt).round().max(1.0);
    if n > MAX_OUTPUT_SAMPLES {
        return Err(SimError::invalid(
            "run.output_rate_hz (--output-rate-hz)",
            format!(
                "{} Hz over {t1:.4} s simulated is {n:.3e} output samples, more than the \
                 {MAX_OUTPUT_SAMPLES:.0e} a run writes; lower the output rate or shorten the run",
                scenario.run.output_rate_hz
            ),
        ));
    }
    Ok((n * dt, dt))
}

/// End time and output interval of the run ([`time_span`]) for wheels starting at `start_x`
/// (front wheelset first) at speed `v`, with the short-run warning added to `provenance`.
fn run_span(
    scenario: &Scenario,
    start_x: &[f64],
    v: f64,
    provenance: &mut Provenance,
) -> Result<(f64, f64), SimError> {
    let (t1, dt) = time_span(scenario, start_x[0], v)?;
    provenance
        .warnings
        .extend(short_run_warning(scenario, start_x, t1));
    Ok((t1, dt))
}

/// A warning when the run's default end (no `run.to_m` or `run.duration_s`) leaves a run
/// shorter than the vehicle's own length: every wheel must stay on the track, so a car on
/// the paper's 32.5 m track travels only about 9 m. It says how many sleepers give a run as
/// long as the vehicle. `start_x` are the wheel centres at t = 0 (m), `t1` the run's end (s).
fn short_run_warning(scenario: &Scenario, start_x: &[f64], t1: f64) -> Option<String> {
    if scenario.run.to_m.is_some() || scenario.run.duration_s.is_some() {
        return None;
    }
    let (lo, hi) = start_x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
    let span = hi - lo;
    let travel = scenario.speed_m_s() * t1;
    if !(travel < span) {
        return None;
    }
    let t = &scenario.track;
    let more = ((span - travel) / t.sleeper_spacing_m).ceil() as usize;
    Some(format!(
        "the run is short: the {}'s wheelsets span {span:.2} m of the {:.2} m track and every \
         wheel must stay on it, so the front wheelset travels only {travel:.2} m ({t1:.3} s); \
         for a run as long as the vehicle, lengthen the track to track.sleepers = {} (or set \
         run.start_m and run.to_m)",
        scenario.vehicle.kind.name(),
        t.rail_length_m(),
        t.sleepers + more
    ))
}

/// (sleeper index, rail) pairs whose railpad forces are recorded.
fn rail_seats(scenario: &Scenario) -> Vec<(usize, usize)> {
    scenario
        .output
        .rail_seat_sleepers
        .iter()
        .flat_map(|&s| [(s - 1, 0), (s - 1, 1)])
        .collect()
}

/// `t_s`, then per wheel `x_m_w`, `force_n_w`, `wheel_z_m_w`, `rail_z_m_w`, then the rail-seat
/// forces `rail_seat_force_n_s{S}_r{R}` (SPEC §10; wheels and sleepers 1-based).
pub fn history_columns(wheels: usize, seats: &[(usize, usize)]) -> Vec<String> {
    let mut c = vec!["t_s".to_string()];
    for w in 1..=wheels {
        c.extend([
            format!("x_m_{w}"),
            format!("force_n_{w}"),
            format!("wheel_z_m_{w}"),
            format!("rail_z_m_{w}"),
        ]);
    }
    for &(s, r) in seats {
        c.push(format!("rail_seat_force_n_s{}_r{}", s + 1, r + 1));
    }
    c
}

fn history_row(
    t: f64,
    wheel_x: &[f64],
    forces: &Forces,
    seats: &[(usize, usize)],
    sleepers: usize,
) -> Vec<f64> {
    let mut row = Vec::with_capacity(1 + 4 * wheel_x.len() + seats.len());
    row.push(t);
    for (w, &x) in wheel_x.iter().enumerate() {
        row.extend([
            x,
            forces.contact_n[w],
            forces.wheel_z_m[w],
            forces.rail_z_m[w],
        ]);
    }
    for &(s, r) in seats {
        row.push(forces.railpad_n[r * sleepers + s]);
    }
    row
}

fn write_summary(path: &Path, summary: &Summary) -> Result<(), SimError> {
    let text = serde_json::to_string_pretty(summary).expect("the summary serialises");
    std::fs::write(path, text + "\n").map_err(|e| SimError::io("writing", path, e))
}

/// `watch` with its observer told that a run to `t1` (s) starts, in µs of simulated time.
fn started(watch: Watch, t1: f64) -> Watch {
    watch.progress.start((t1 * 1e6) as u64, 0, "simulated");
    watch
}

#[cfg(test)]
mod tests {
    use super::*;
    use railmodal_numeric::ProgressTally;

    /// 2 ms of the benchmark with a round wheel, on fewer modes.
    fn short_run() -> Scenario {
        let mut s = Scenario::benchmark();
        s.output.plots = false;
        s.irregularity.flat.kind = tables::FlatKind::None;
        s.track.rail_modes = 90.into();
        s.track.sleeper_modes = 5.into();
        s.run.duration_s = Some(2e-3);
        s
    }

    /// A loose `force_rtol` is warned about in the summary; the default is not.
    #[test]
    fn a_loose_force_tolerance_is_warned_about() {
        let mut s = Scenario::benchmark();
        s.output.plots = false;
        s.track.rail_modes = 90.into();
        s.track.sleeper_modes = 5.into();
        s.run.duration_s = Some(1e-3);
        let warned = |s: &Scenario| {
            let r = run_in_memory(s, &Observer::default(), &CancellationToken::new()).unwrap();
            r.summary.warnings.iter().any(|w| w.contains("force_rtol"))
        };
        assert!(!warned(&s));
        s.solver.exponential.force_rtol = 0.05;
        assert!(warned(&s));
        s.solver.method = Method::Tsit5;
        assert!(!warned(&s), "Tsit5 does not use force_rtol");
    }

    /// Tension-less pads and ballast start (from the equilibrium with the laws' linear parts,
    /// the tension released at t = 0 below 1 % of the wheel load, and said so), never pull,
    /// and carry the vehicle: on a level rail the contact force averages the static wheel
    /// load to 0.5 % once the release has settled.
    #[test]
    fn tension_less_pads_and_ballast_start_never_pull_and_carry_the_load() {
        use crate::track::railpad::RailpadLaw;
        for (pads, ballast) in [(true, false), (false, true), (true, true)] {
            let mut s = Scenario::benchmark();
            s.output.plots = false;
            s.irregularity.flat.kind = tables::FlatKind::None;
            s.track.rail_modes = 90.into();
            s.track.sleeper_modes = 5.into();
            s.run.duration_s = Some(0.1);
            if pads {
                s.track.railpad.law = RailpadLaw::TensionLess;
                s.track.rail_static_correction = false;
            }
            s.track.ballast.tension_less = ballast;
            let r = run_in_memory(&s, &Observer::default(), &CancellationToken::new()).unwrap();
            let note = r
                .summary
                .warnings
                .iter()
                .find(|w| w.contains("released at t = 0"));
            let note = note.unwrap_or_else(|| panic!("{:?}", r.summary.warnings));
            let share: f64 = note
                .split(" kN (")
                .nth(1)
                .unwrap()
                .split(' ')
                .next()
                .unwrap()
                .parse()
                .unwrap();
            assert!(share < 1.0, "{note}");
            let h = &r.history;
            if pads {
                let seats = h
                    .columns
                    .iter()
                    .filter(|c| c.starts_with("rail_seat_force_n"));
                for c in seats {
                    let min = h
                        .column(c)
                        .unwrap()
                        .into_iter()
                        .fold(f64::INFINITY, f64::min);
                    assert!(min >= 0.0, "{c}: {min} N");
                }
            }
            // Over whole bays (the sleeper passing is periodic), after the release.
            let bay_s = s.track.sleeper_spacing_m / s.speed_m_s();
            let window = 0.05..0.05 + 2.0 * bay_s;
            let (t, f) = (h.column("t_s").unwrap(), h.column("force_n_1").unwrap());
            let settled: Vec<f64> = t
                .iter()
                .zip(&f)
                .filter(|(t, _)| window.contains(*t))
                .map(|(_, f)| *f)
                .collect();
            let mean = settled.iter().sum::<f64>() / settled.len() as f64;
            let p0 = s.vehicle.static_wheel_load_n;
            assert!(
                (mean / p0 - 1.0).abs() < 5e-3,
                "pads {pads}, ballast {ballast}: {mean} N"
            );
        }
    }

    #[test]
    fn the_observer_is_told_the_whole_simulated_time_once_from_start_to_finish() {
        let tally = ProgressTally::default();
        let r = run_in_memory(
            &short_run(),
            &Observer::new(tally.clone()),
            &CancellationToken::new(),
        )
        .unwrap();
        assert_eq!(r.summary.status, "finished");
        let total = (r.summary.simulated_s * 1e6) as u64;
        assert_eq!(tally.starts(), [(total, 0, "simulated".into())]);
        assert_eq!(tally.advanced(), total);
        assert_eq!(tally.finished(), 1);
    }

    #[test]
    fn a_cancelled_run_stops_at_its_first_output_sample_and_says_interrupted() {
        let cancel = CancellationToken::new();
        cancel.cancel();
        for model in [TrackModel::Modal, TrackModel::Fe] {
            let mut s = short_run();
            s.run.model = model;
            let r = run_in_memory(&s, &Observer::none(), &cancel).unwrap();
            assert_eq!(r.summary.status, "interrupted", "{model:?}");
            assert_eq!(r.history.rows.len(), 1, "{model:?}");
            assert_eq!(r.summary.simulated_s, 0.0, "{model:?}");
        }
    }

    use crate::integrate::Failure;
    use std::error::Error as _;

    /// A modal run that stops at `solver.max_steps` diverges with the integrator's typed error
    /// as its source, and the message (also summary.json's) carries the advice naming the key.
    #[test]
    fn a_diverged_run_keeps_the_integration_error_as_its_source() {
        let mut s = Scenario::benchmark();
        s.output.plots = false;
        s.track.sleepers = 21;
        s.track.rail_modes = 20.into();
        s.track.sleeper_modes = 2.into();
        s.output.rail_seat_sleepers = vec![11];
        s.irregularity.flat.kind = tables::FlatKind::None;
        s.run.start_m = Some(5.0);
        s.run.to_m = Some(5.3);
        s.solver.method = Method::Tsit5;
        s.solver.max_steps = 5;
        let out = tables::test_support::TempDir::new("diverged");
        let options = RunOptions {
            out: out.path().to_path_buf(),
            ..Default::default()
        };
        let e = run(&s, &options).unwrap_err();
        let shown = e.to_string();
        let SimError::Diverged {
            source, message, ..
        } = e
        else {
            panic!("not a divergence: {shown}");
        };
        let SimError::Integration(integration) = source.as_ref() else {
            panic!("not the integrator's error: {source:?}");
        };
        assert!(
            matches!(
                integration.failure,
                Failure::TooManySteps { max_steps: 5, .. }
            ),
            "{:?}",
            integration.failure
        );
        let chained = source
            .source()
            .expect("the integration error is the source");
        assert_eq!(chained.to_string(), integration.to_string());
        assert!(message.contains("solver.max_steps"), "{message}");
        assert!(shown.starts_with(&message), "{shown}");
        let summary = std::fs::read_to_string(out.path().join("summary.json")).unwrap();
        let summary: serde_json::Value = serde_json::from_str(&summary).unwrap();
        assert_eq!(summary["status"], "diverged");
        assert_eq!(summary["message"], message.as_str());
    }
}
