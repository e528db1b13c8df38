//! A simulation run: the model, the static equilibrium, the time integration and the outputs
//! (`history.csv`, `summary.json`, plots; SPEC §10).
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

use crate::integrate::{integrate, OdeSystem, TimeSpan};
use crate::model::{default_stop_position, Model};
use crate::scenario::Scenario;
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
    /// Integration steps (accepted).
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
    /// Right-hand-side evaluations.
    pub rhs_evaluations: u64,
    /// Largest railpad force of the recorded rail seats (N).
    pub peak_rail_seat_force_n: f64,
    /// Speed (m/s).
    pub speed_m_s: f64,
    /// States of the model.
    pub states: usize,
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

/// Run `scenario`, writing into `options.out`. A run that diverges still writes its history
/// and summary and then returns the error.
pub fn run(scenario: &Scenario, options: &RunOptions) -> Result<RunResult, SimError> {
    let mut model = Model::new(scenario)?;
    let (t1, dt) = time_span(scenario, &model)?;
    model.check_wheels_on_the_track(t1)?;
    std::fs::create_dir_all(&options.out).map_err(|e| SimError::io("creating", &options.out, e))?;
    let st = model.static_equilibrium()?;
    let seats = rail_seats(scenario, &model);
    let columns = history_columns(model.wheel_count(), &seats);
    let csv_path = options.out.join("history.csv");
    let mut csv = CsvStream::create(&csv_path, &columns)?;
    let mut history = History {
        columns,
        rows: Vec::new(),
    };
    let nw = model.wheel_count();
    let mut summary = Summary {
        static_contact_force_n: st.forces.contact_n.clone(),
        static_rail_deflection_m: st.forces.rail_z_m.clone(),
        peak_contact_force_n: vec![f64::NEG_INFINITY; nw],
        min_contact_force_n: vec![f64::INFINITY; nw],
        loss_of_contact_s: vec![0.0; nw],
        speed_m_s: model.speed_m_s(),
        states: model.dim(),
        ..Summary::default()
    };
    let bar = progress_bar(options.progress, t1);
    let mut scratch = vec![0.0; model.dim()];
    let mut write_error = None;
    let mut observer = |m: &mut Model, t: f64, y: &[f64]| {
        // Evaluate the forces at exactly this state.
        m.rhs(t, y, &mut scratch);
        let row = history_row(m, t, &seats);
        for w in 0..nw {
            let f = m.forces.contact_n[w];
            summary.peak_contact_force_n[w] = summary.peak_contact_force_n[w].max(f);
            summary.min_contact_force_n[w] = summary.min_contact_force_n[w].min(f);
            if f <= 0.0 {
                summary.loss_of_contact_s[w] += dt;
            }
        }
        for &(s, r) in &seats {
            let f = m.forces.railpad_n[r * m.sleeper_count + s].abs();
            summary.peak_rail_seat_force_n = summary.peak_rail_seat_force_n.max(f);
        }
        if let Err(e) = csv.write(&row) {
            write_error = Some(e);
            return ControlFlow::Break(());
        }
        history.rows.push(row);
        if let Some(b) = &bar {
            b.set_position((t * 1e6) as u64);
        }
        if INTERRUPTED.load(Ordering::Relaxed) {
            return ControlFlow::Break(());
        }
        ControlFlow::Continue(())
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
    summary.wall_time_s = started.elapsed().as_secs_f64();
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    csv.flush()?;
    if let Some(e) = write_error {
        return Err(e);
    }
    summary.simulated_s = history.rows.last().map_or(0.0, |r| r[0]);
    let result = match &outcome {
        Ok(o) => {
            summary.steps = o.stats.accepted_steps;
            summary.rejected_steps = o.stats.rejected_steps;
            summary.rhs_evaluations = o.stats.rhs_evals;
            summary.status = if INTERRUPTED.load(Ordering::Relaxed) {
                "interrupted".into()
            } else {
                "finished".into()
            };
            Ok(())
        }
        Err(e) => {
            summary.steps = e.stats.accepted_steps;
            summary.rejected_steps = e.stats.rejected_steps;
            summary.rhs_evaluations = e.stats.rhs_evals;
            summary.status = "diverged".into();
            summary.message = Some(e.to_string());
            Err(SimError::Diverged {
                message: e.to_string(),
                out: options.out.clone(),
            })
        }
    };
    write_summary(&options.out.join("summary.json"), &summary)?;
    if scenario.output.plots && !history.rows.is_empty() {
        crate::plots::write_plots(&history, nw, &options.out)?;
    }
    result.map(|()| RunResult { summary, history })
}

/// End time and output interval of the run.
fn time_span(scenario: &Scenario, model: &Model) -> Result<(f64, f64), SimError> {
    let v = model.speed_m_s();
    let t1 = match (scenario.run.duration_s, scenario.run.to_m) {
        (Some(d), _) => d,
        (None, to) => {
            let to = to.unwrap_or_else(|| default_stop_position(scenario));
            let t = (to - model.wheel_x(0, 0.0)) / v;
            if !(t > 0.0) {
                return Err(SimError::invalid(
                    "run.to_m (--to-m)",
                    format!(
                        "{to} m is not ahead of the front wheelset's start {:.3} m",
                        model.wheel_x(0, 0.0)
                    ),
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
fn rail_seats(scenario: &Scenario, _model: &Model) -> Vec<(usize, usize)> {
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

fn history_row(m: &Model, t: f64, seats: &[(usize, usize)]) -> Vec<f64> {
    let mut row = vec![t];
    for w in 0..m.wheel_count() {
        row.extend([
            m.wheel_x(w, t),
            m.forces.contact_n[w],
            m.forces.wheel_z_m[w],
            m.forces.rail_z_m[w],
        ]);
    }
    for &(s, r) in seats {
        row.push(m.forces.railpad_n[r * m.sleeper_count + s]);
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

    fn write(&mut self, row: &[f64]) -> Result<(), SimError> {
        let line: Vec<String> = row.iter().map(|v| format!("{v:e}")).collect();
        writeln!(self.file, "{}", line.join(","))
            .map_err(|e| SimError::io("writing", &self.path, e))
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
