//! A simulation run: the model, the static equilibrium, the time integration and the outputs
//! (`history.csv`, `summary.json`, plots; SPEC §10), with the modal model or the FE reference
//! model ([`crate::fe::dynamic`], `run.model = "fe"`): the same columns, keys and plots.
//!
//! Nothing is lost on failure or interruption: the history is streamed to `history.csv` as it
//! is sampled, and `summary.json` is written for whatever was computed, with `"status"` saying
//! whether the run finished, diverged or was interrupted.

use std::io::Write;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use serde::Serialize;

use crate::fe::dynamic::FeSimulation;
use crate::integrate::{integrate, OdeSystem, TimeSpan};
use crate::model::{default_stop_position, Forces, Model};
use crate::scenario::{Scenario, TrackModel};
use crate::SimError;

/// Options of a run that are not part of the scenario.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Output directory.
    pub out: PathBuf,
    /// Show a progress bar.
    pub progress: bool,
}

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
}

/// The recorded history (also streamed to `history.csv`).
#[derive(Clone, Debug, Default)]
pub struct History {
    /// Column names.
    pub columns: Vec<String>,
    /// Rows, one per output sample.
    pub rows: Vec<Vec<f64>>,
}

impl History {
    /// Column `name` as a vector.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }
}

/// The result of [`run`].
#[derive(Debug)]
pub struct RunResult {
    /// The summary (as written).
    pub summary: Summary,
    /// The history (as written).
    pub history: History,
}

/// Set by Ctrl-C; the run stops at the next output sample and writes what it has.
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Run `scenario` with its track model (`run.model`: the modal model, or the FE reference
/// model of [`crate::fe::dynamic`]), writing into `options.out`. A run that diverges still
/// writes its history and summary and then returns the error.
pub fn run(scenario: &Scenario, options: &RunOptions) -> Result<RunResult, SimError> {
    let out = Some(options.out.as_path());
    match scenario.run.model {
        TrackModel::Modal => run_modal(scenario, out, options.progress),
        TrackModel::Fe => run_fe(scenario, out, options.progress),
    }
}

/// Run `scenario` as [`run`] does, computing exactly the same history and summary, but write
/// no files (for front ends that keep the results in memory, such as the Python package).
/// A run that diverges or is interrupted is not an error here: it returns what was computed,
/// with `summary.status` "diverged" (and `summary.message`) or "interrupted".
pub fn run_in_memory(scenario: &Scenario, progress: bool) -> Result<RunResult, SimError> {
    match scenario.run.model {
        TrackModel::Modal => run_modal(scenario, None, progress),
        TrackModel::Fe => run_fe(scenario, None, progress),
    }
}

/// Create the output directory, if there is one.
fn create_out(out: Option<&Path>) -> Result<(), SimError> {
    match out {
        Some(dir) => std::fs::create_dir_all(dir).map_err(|e| SimError::io("creating", dir, e)),
        None => Ok(()),
    }
}

/// The modal run: [`Model`] integrated by [`integrate`].
fn run_modal(
    scenario: &Scenario,
    out: Option<&Path>,
    progress: bool,
) -> Result<RunResult, SimError> {
    let mut model = Model::new(scenario)?;
    let (t1, dt) = time_span(scenario, model.wheel_x(0, 0.0), model.speed_m_s())?;
    model.check_wheels_on_the_track(t1)?;
    create_out(out)?;
    let st = model.static_equilibrium()?;
    let mut rec = Recording::start(
        scenario,
        out,
        progress,
        &st.forces,
        Summary {
            speed_m_s: model.speed_m_s(),
            states: model.dim(),
            model: "modal".into(),
            ..Summary::default()
        },
        t1,
        dt,
    )?;
    let mut observer = |m: &mut Model, t: f64, y: &[f64]| {
        // Evaluate the forces at exactly this state.
        m.evaluate_forces(t, y);
        let x: Vec<f64> = (0..m.wheel_count()).map(|w| m.wheel_x(w, t)).collect();
        rec.sample(t, &x, &m.forces)
    };
    let span = TimeSpan::new(0.0, t1, dt);
    let started = Instant::now();
    let outcome = integrate(
        &mut model,
        &scenario.solver,
        &span,
        &st.state,
        &mut observer,
    );
    let wall = started.elapsed().as_secs_f64();
    let (stats, failure) = match &outcome {
        Ok(o) => (o.stats, None),
        Err(e) => (e.stats, Some(e.to_string())),
    };
    let work = Work {
        steps: stats.accepted_steps,
        rejected_steps: stats.rejected_steps,
        rhs_evaluations: stats.rhs_evals,
        wall_time_s: wall,
    };
    rec.finish(scenario, out, work, failure)
}

/// The FE run: [`FeSimulation`] stepped at its fixed step, sampled every output interval.
fn run_fe(scenario: &Scenario, out: Option<&Path>, progress: bool) -> Result<RunResult, SimError> {
    let mut sim = FeSimulation::new(scenario)?;
    let (t1, dt) = time_span(scenario, sim.wheel_x(0, 0.0), sim.speed_m_s())?;
    sim.check_wheels_on_the_track(t1)?;
    create_out(out)?;
    let st = sim.static_equilibrium()?;
    let mut rec = Recording::start(
        scenario,
        out,
        progress,
        &st.forces,
        Summary {
            speed_m_s: sim.speed_m_s(),
            states: sim.states(),
            model: "fe".into(),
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
                failure = Some(e.to_string());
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
/// extremes, the progress bar; shared by the modal and the FE runs.
struct Recording {
    /// history.csv; `None` for a run in memory.
    csv: Option<CsvStream>,
    history: History,
    summary: Summary,
    bar: Option<indicatif::ProgressBar>,
    seats: Vec<(usize, usize)>,
    sleepers: usize,
    dt: f64,
    write_error: Option<SimError>,
}

impl Recording {
    /// Open history.csv in `out` (which must exist; `None`: no files) and start the summary
    /// `summary` with the static forces.
    fn start(
        scenario: &Scenario,
        out: Option<&Path>,
        progress: bool,
        static_forces: &Forces,
        summary: Summary,
        t1: f64,
        dt: f64,
    ) -> Result<Self, SimError> {
        let seats = rail_seats(scenario);
        let nw = static_forces.contact_n.len();
        let columns = history_columns(nw, &seats);
        let csv = match out {
            Some(dir) => Some(CsvStream::create(&dir.join("history.csv"), &columns)?),
            None => None,
        };
        Ok(Recording {
            csv,
            history: History {
                columns,
                rows: Vec::new(),
            },
            summary: Summary {
                static_contact_force_n: static_forces.contact_n.clone(),
                static_rail_deflection_m: static_forces.rail_z_m.clone(),
                peak_contact_force_n: vec![f64::NEG_INFINITY; nw],
                min_contact_force_n: vec![f64::INFINITY; nw],
                loss_of_contact_s: vec![0.0; nw],
                ..summary
            },
            bar: progress_bar(progress, t1),
            seats,
            sleepers: scenario.track.sleepers,
            dt,
            write_error: None,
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
        for &(sl, r) in &self.seats {
            let f = forces.railpad_n[r * self.sleepers + sl].abs();
            s.peak_rail_seat_force_n = s.peak_rail_seat_force_n.max(f);
        }
        if let Some(Err(e)) = self.csv.as_mut().map(|csv| csv.write(&row)) {
            self.write_error = Some(e);
            return ControlFlow::Break(());
        }
        self.history.rows.push(row);
        if let Some(b) = &self.bar {
            b.set_position((t * 1e6) as u64);
        }
        if INTERRUPTED.load(Ordering::Relaxed) {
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
        failure: Option<String>,
    ) -> Result<RunResult, SimError> {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
        if let Some(csv) = &mut self.csv {
            csv.flush()?;
        }
        if let Some(e) = self.write_error {
            return Err(e);
        }
        let s = &mut self.summary;
        s.wall_time_s = work.wall_time_s;
        s.steps = work.steps;
        s.rejected_steps = work.rejected_steps;
        s.rhs_evaluations = work.rhs_evaluations;
        s.simulated_s = self.history.rows.last().map_or(0.0, |r| r[0]);
        let result = match failure {
            None => {
                s.status = if INTERRUPTED.load(Ordering::Relaxed) {
                    "interrupted".into()
                } else {
                    "finished".into()
                };
                Ok(())
            }
            Some(message) => {
                s.status = "diverged".into();
                s.message = Some(message.clone());
                match out {
                    Some(dir) => Err(SimError::Diverged {
                        message,
                        out: dir.to_path_buf(),
                    }),
                    None => Ok(()),
                }
            }
        };
        if let Some(dir) = out {
            write_summary(&dir.join("summary.json"), &self.summary)?;
            let nw = self.summary.peak_contact_force_n.len();
            if scenario.output.plots && !self.history.rows.is_empty() {
                crate::plots::write_plots(&self.history, nw, dir)?;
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
    Ok((n * dt, dt))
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
    let mut row = vec![t];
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

/// history.csv, written row by row and flushed at the end (and on drop).
struct CsvStream {
    file: std::io::BufWriter<std::fs::File>,
    path: PathBuf,
}

impl CsvStream {
    fn create(path: &Path, columns: &[String]) -> Result<Self, SimError> {
        let f = std::fs::File::create(path).map_err(|e| SimError::io("writing", path, e))?;
        let mut s = CsvStream {
            file: std::io::BufWriter::new(f),
            path: path.to_path_buf(),
        };
        writeln!(s.file, "{}", columns.join(",")).map_err(|e| SimError::io("writing", path, e))?;
        Ok(s)
    }

    /// One row, the values in `{:e}` comma-separated, formatted straight into the buffer
    /// (no string per value or per line: 20 000 rows per simulated second).
    fn write(&mut self, row: &[f64]) -> Result<(), SimError> {
        let mut line = || -> std::io::Result<()> {
            for (i, v) in row.iter().enumerate() {
                if i > 0 {
                    self.file.write_all(b",")?;
                }
                write!(self.file, "{v:e}")?;
            }
            self.file.write_all(b"\n")
        };
        line().map_err(|e| SimError::io("writing", &self.path, e))
    }

    fn flush(&mut self) -> Result<(), SimError> {
        self.file
            .flush()
            .map_err(|e| SimError::io("writing", &self.path, e))
    }
}

fn write_summary(path: &Path, summary: &Summary) -> Result<(), SimError> {
    let text = serde_json::to_string_pretty(summary).expect("the summary serialises");
    std::fs::write(path, text + "\n").map_err(|e| SimError::io("writing", path, e))
}

fn progress_bar(show: bool, t1: f64) -> Option<indicatif::ProgressBar> {
    if !show {
        return None;
    }
    let b = indicatif::ProgressBar::new((t1 * 1e6) as u64);
    b.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {percent}% simulated, ETA {eta}",
        )
        .expect("constant template")
        .progress_chars("=> "),
    );
    Some(b)
}
