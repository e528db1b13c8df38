//! The simulator's commands of the `railmodal` command line (SPEC §10): `simulate`, `frf`,
//! `modes-needed` and `scenario --default`, as a clap [`Command`] that the `railmodal` crate's
//! program (which adds `study`, the command that also needs the contact solver) flattens into
//! its own, and [`run_command`] that runs one.
//!
//! Flags override the scenario file, which overrides the built-in benchmark. SI units in every
//! flag unless its name says otherwise (`--speed-kmh`).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use clap::{Parser, Subcommand, ValueEnum};

use crate::contact::irregularity::{CorrugationSettings, WheelSelection};
use crate::contact::ContactModel;
use crate::fe::harmonic::fe_receptance;
use crate::frf::receptance::{modal_receptance_with_modes, FrequencyGrid, Frf, ReceptanceSettings};
use crate::frf::truncation::{self, ModesNeeded, TruncationSettings};
use crate::integrate::Method;
use crate::io::plots::{write_frf_plot, write_modes_needed_plot};
use crate::io::simulate::{run as run_simulation, RunOptions};
use crate::run::scenario::{Scenario, TrackModel, BENCHMARK_TOML};
use crate::track::ModeCount;
use crate::vehicle::VehicleKind;
use crate::SimError;
use railmodal_numeric::{CancellationToken, Observer, Progress};
use tables::FlatKind;

/// The simulator's commands alone, as a program: how [`apply_simulate_flags`] and [`run`]
/// parse their words.
#[derive(Debug, Parser)]
#[command(name = "railmodal", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The simulator's commands (SPEC §10).
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a simulation: history.csv, summary.json and plots in --out.
    Simulate(Box<SimulateArgs>),
    /// Track receptance H(f) at a rail point (paper section 4.2): frf.csv and a plot in --out.
    Frf(Box<FrfArgs>),
    /// Rail modes needed for criterion (18) against sleeper bays and bandwidth (Fig. 12).
    ModesNeeded(Box<ModesNeededArgs>),
    /// Print the built-in benchmark scenario as commented TOML.
    Scenario {
        /// Print the built-in default (the paper's benchmark).
        #[arg(long)]
        default: bool,
    },
}

/// The flags of `simulate`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct SimulateArgs {
    /// Scenario file (TOML) [default: the built-in benchmark, `railmodal scenario --default`]
    scenario: Option<PathBuf>,
    /// Output directory
    #[arg(long)]
    out: PathBuf,
    /// Track model: modal (the paper's method) or fe (the FE reference model, scenario
    /// table [fe]) [default: the scenario's run.model, modal]
    #[arg(long, value_name = "modal|fe", value_parser = one_of::<TrackModel>)]
    model: Option<TrackModel>,
    /// Vehicle speed (km/h) [default: 100]
    #[arg(long)]
    speed_kmh: Option<f64>,
    /// Vehicle configuration [default: wheelset]
    #[arg(long, value_name = "wheelset|bogie|car", value_parser = one_of::<VehicleKind>)]
    vehicle: Option<VehicleKind>,
    /// Contact law: hertz, or the path of a contact table from contact-precompute
    /// [default: hertz]
    #[arg(long, value_name = "hertz|TABLE")]
    contact: Option<ContactModel>,
    /// Hertz constant (N/m^1.5) [default: 9e10, the paper's]
    #[arg(long)]
    hertz_constant: Option<f64>,
    /// Wheel radius R (m); a contact table's wheel radius must match it [default: 0.5]
    #[arg(long)]
    wheel_radius_m: Option<f64>,
    /// Wheel flat [default: rounded, 0.15 m x 2.15 mm, the paper's Fig. 4]
    #[arg(long, value_name = "none|fresh|rounded", value_parser = one_of::<FlatKind>)]
    flat: Option<FlatKind>,
    /// Flat length (m) [default: 0.15 rounded, 0.0927 fresh]
    #[arg(long)]
    flat_length_m: Option<f64>,
    /// Rounded-flat depth (m) [default: 2.15e-3; a fresh flat's follows from its length]
    #[arg(long)]
    flat_depth_m: Option<f64>,
    /// Track x of the wheel centre when the flat's centre is at the bottom (alpha = 0); the
    /// flat strikes again every 2 pi R (m) [default: 16.25, over the middle sleeper]
    #[arg(long)]
    flat_position_m: Option<f64>,
    /// Track x from which the flat strikes (m): the wheel is round while its centre is before
    /// it [default: the flat strikes at every x_f + k 2 pi R]
    #[arg(long)]
    flat_strikes_from_m: Option<f64>,
    /// Wheels with the flat: first (wheelset 1's right wheel) or all [default: first]
    #[arg(long, value_name = "first|all", value_parser = one_of::<FlatWheels>)]
    flat_wheels: Option<FlatWheels>,
    /// Corrugation wavelength (m) [default: none; 0.05 once any corrugation flag is given]
    #[arg(long)]
    corrugation_wavelength_m: Option<f64>,
    /// Corrugation amplitude, peak to peak (m) [default: 50e-6]
    #[arg(long)]
    corrugation_amplitude_m: Option<f64>,
    /// Corrugation start (m) [default: 10]
    #[arg(long)]
    corrugation_from_m: Option<f64>,
    /// Corrugation end (m) [default: 20]
    #[arg(long)]
    corrugation_to_m: Option<f64>,
    /// Elastic modes per rail: a number, or auto (every mode up to --bandwidth-hz)
    #[arg(long, value_name = "N|auto")]
    rail_modes: Option<ModeCount>,
    /// Elastic modes per sleeper: a number, or auto (every mode up to --bandwidth-hz)
    #[arg(long, value_name = "N|auto")]
    sleeper_modes: Option<ModeCount>,
    /// Bandwidth the auto mode counts keep (Hz) [default: 6000]
    #[arg(long)]
    bandwidth_hz: Option<f64>,
    /// Front wheelset's x at t = 0 (m) [default: the rearmost wheelset mid-bay in the third
    /// bay]
    #[arg(long)]
    start_m: Option<f64>,
    /// Stop when the front wheelset reaches this x (m) [default: mid-bay in the third bay
    /// from the far end]
    #[arg(long, conflicts_with = "duration_s")]
    to_m: Option<f64>,
    /// Or stop after this simulated time (s)
    #[arg(long)]
    duration_s: Option<f64>,
    /// Output samples per second (Hz) [default: 20000]
    #[arg(long)]
    output_rate_hz: Option<f64>,
    /// Integrator: auto (exponential with linear pads and ballast, else tsit5), exponential
    /// (the linear track exact, the interaction forces collocated), tsit5 (adaptive
    /// Runge–Kutta) or rk4 (fixed step, --step-s) [default: auto]
    #[arg(long, value_name = "auto|exponential|tsit5|rk4", value_parser = one_of::<Method>)]
    integrator: Option<Method>,
    /// Fixed step of rk4 (s)
    #[arg(long)]
    step_s: Option<f64>,
    /// No progress bar
    #[arg(long)]
    quiet: bool,
}

/// The wheels `--flat-wheels` names (the scenario's `irregularity.flat.wheels` also takes a
/// list of wheel numbers, [`WheelSelection::Wheels`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum FlatWheels {
    /// Wheel 1, the front wheelset's right wheel.
    First,
    /// Every wheel.
    All,
}

impl From<FlatWheels> for WheelSelection {
    fn from(w: FlatWheels) -> Self {
        match w {
            FlatWheels::First => WheelSelection::First,
            FlatWheels::All => WheelSelection::All,
        }
    }
}

/// The value parser of an enum flag: the [`ValueEnum`] `E` named by `word`, else the names
/// allowed in words (`allowed wheelset, bogie or car`), which clap prefixes with the word and
/// the flag (`invalid value 'tram' for '--vehicle <wheelset|bogie|car>': allowed ...`). The
/// flag's `value_name` spells the names in the help, so clap's own list of possible values is
/// not added there.
///
/// The Python bindings parse the same words with it (`frf(method=...)`).
pub fn one_of<E: ValueEnum>(word: &str) -> Result<E, String> {
    E::from_str(word, false).map_err(|_| format!("allowed {}", names_of::<E>()))
}

/// The names of `E`'s values in words: `a`, `a or b`, `a, b or c`.
fn names_of<E: ValueEnum>() -> String {
    let names: Vec<String> = E::value_variants()
        .iter()
        .filter_map(|v| v.to_possible_value())
        .map(|p| p.get_name().to_string())
        .collect();
    match names.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        None => String::new(),
    }
}

/// The flags of `frf`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct FrfArgs {
    /// Scenario file (TOML) [default: the built-in benchmark]; its [track] is used
    scenario: Option<PathBuf>,
    /// Rail point where the unit force acts and the displacement is taken (m from the rail's
    /// start; the benchmark's middle bay is 16.25 to 16.9)
    #[arg(long)]
    x_m: f64,
    /// Lowest frequency (Hz)
    #[arg(long, default_value_t = 0.0)]
    fmin_hz: f64,
    /// Highest frequency (Hz)
    #[arg(long, default_value_t = 3000.0)]
    fmax_hz: f64,
    /// Frequency step (Hz)
    #[arg(long, default_value_t = 1.0)]
    df_hz: f64,
    /// Elastic modes per rail (modal method): a number, or auto (every mode up to
    /// --bandwidth-hz) [default: the scenario's]
    #[arg(long, value_name = "N|auto")]
    rail_modes: Option<ModeCount>,
    /// Bandwidth the auto mode counts keep (Hz) [default: the scenario's, 6000]
    #[arg(long)]
    bandwidth_hz: Option<f64>,
    /// modal (the paper's substructuring, eqs. 11-17) or fe (the FE reference, a direct
    /// solve per frequency)
    #[arg(long, default_value = "modal", value_name = "modal|fe", value_parser = one_of::<TrackModel>)]
    method: TrackModel,
    /// Rail elements per sleeper bay (fe method)
    #[arg(long, default_value_t = crate::run::scenario::DEFAULT_ELEMENTS_PER_BAY)]
    elements_per_bay: usize,
    /// Output directory
    #[arg(long)]
    out: PathBuf,
    /// No progress bar
    #[arg(long)]
    quiet: bool,
}

/// The flags of `modes-needed`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct ModesNeededArgs {
    /// Scenario file (TOML) [default: the built-in benchmark]; its [track] gives the
    /// properties of the study's tracks
    scenario: Option<PathBuf>,
    /// Sleeper bays of the tracks, comma-separated [default: 35,40,45,50]
    #[arg(long, value_delimiter = ',')]
    bays: Option<Vec<usize>>,
    /// Upper frequencies f_max (Hz), comma-separated [default: 1000,2000,3000,4000]
    #[arg(long, value_delimiter = ',')]
    fmax_hz: Option<Vec<f64>>,
    /// Tolerance on criterion (18) (%)
    #[arg(long, default_value_t = 2.0)]
    tolerance_pct: f64,
    /// Rail modes of the exact (reference) receptance
    #[arg(long, default_value_t = 120)]
    reference_modes: usize,
    /// Frequency step of the receptances (Hz)
    #[arg(long, default_value_t = 1.0)]
    df_hz: f64,
    /// Output directory for modes_needed.csv and the plot [default: print only]
    #[arg(long)]
    out: Option<PathBuf>,
    /// No progress bar
    #[arg(long)]
    quiet: bool,
}

/// Write one diagnostic line to stderr, ignoring a failure to write it.
pub fn note(line: &str) {
    let _ = writeln!(std::io::stderr().lock(), "{line}");
}

/// Parse `args` as one of the simulator's commands and run it; output goes to `out`. Errors
/// are user errors (exit status 1). Nothing cancels it (the `railmodal` program itself,
/// `railmodal::run`, passes the token its signal handler sets).
pub fn run<I, T>(args: I, out: &mut dyn Write) -> Result<(), SimError>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) if e.use_stderr() => return Err(SimError::Usage(e.to_string())),
        Err(e) => {
            let _ = write!(out, "{e}");
            return Ok(());
        }
    };
    run_command(cli.command, out, &CancellationToken::new())
}

/// Run one of the simulator's commands; output goes to `out`. Errors are user errors (exit
/// status 1). A simulation stops at its next output sample once `cancel` is cancelled.
pub fn run_command(
    command: Command,
    out: &mut dyn Write,
    cancel: &CancellationToken,
) -> Result<(), SimError> {
    match command {
        Command::Scenario { default: _ } => write!(out, "{BENCHMARK_TOML}").map_err(stdout_error),
        Command::Simulate(args) => simulate(&args, out, cancel),
        Command::Frf(args) => frf(&args, out),
        Command::ModesNeeded(args) => modes_needed(&args, out),
    }
}

/// The scenario file, or the built-in benchmark.
fn load_scenario(path: Option<&Path>) -> Result<Scenario, SimError> {
    match path {
        Some(p) => Scenario::from_file(p),
        None => Ok(Scenario::benchmark()),
    }
}

/// A progress bar of `len` steps labelled `what`, or none.
fn progress_bar(show: bool, len: usize, what: &str) -> Option<indicatif::ProgressBar> {
    if !show {
        return None;
    }
    let b = indicatif::ProgressBar::new(len as u64);
    let template = format!("{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {what}, ETA {{eta}}");
    b.set_style(
        indicatif::ProgressStyle::with_template(&template)
            .expect("constant template")
            .progress_chars("=> "),
    );
    Some(b)
}

/// The command line's progress bars on stderr, as a run's [`Progress`] observer: a
/// simulation's ("…% simulated") or a count's ("pos/len runs"). The bar appears when the run
/// starts its task and is cleared when it finishes.
pub struct TerminalProgress {
    /// Whether the task counts steps (`pos/len what`) or simulated time (percent).
    counts: bool,
    bar: Mutex<Option<indicatif::ProgressBar>>,
}

impl TerminalProgress {
    /// The bar of a simulation ([`crate::io::simulate::RunOptions::progress`]), or none when
    /// not `show`.
    pub fn simulation(show: bool) -> Observer {
        Self::observer(show, false)
    }

    /// A bar counting the task's units by its name (`12/40 runs`), or none when not `show`.
    pub fn count(show: bool) -> Observer {
        Self::observer(show, true)
    }

    fn observer(show: bool, counts: bool) -> Observer {
        if !show {
            return Observer::none();
        }
        Observer::new(TerminalProgress {
            counts,
            bar: Mutex::new(None),
        })
    }

    fn bar(&self) -> std::sync::MutexGuard<'_, Option<indicatif::ProgressBar>> {
        self.bar.lock().unwrap_or_else(|p| p.into_inner())
    }
}

impl Progress for TerminalProgress {
    fn start(&self, total: u64, done: u64, what: &str) {
        let b = if self.counts {
            progress_bar(true, total as usize, what)
        } else {
            simulation_bar(total)
        };
        if done > 0 {
            b.iter().for_each(|b| b.set_position(done));
        }
        *self.bar() = b;
    }

    fn advance(&self, n: u64) {
        self.bar().iter().for_each(|b| b.inc(n));
    }

    fn finish(&self) {
        self.bar().take().iter().for_each(|b| b.finish_and_clear());
    }
}

/// The bar of a simulation over `total_us` µs of simulated time.
fn simulation_bar(total_us: u64) -> Option<indicatif::ProgressBar> {
    let b = indicatif::ProgressBar::new(total_us);
    b.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {percent}% simulated, ETA {eta}",
        )
        .expect("constant template")
        .progress_chars("=> "),
    );
    Some(b)
}

fn stdout_error(e: std::io::Error) -> SimError {
    SimError::io("writing", "stdout", e)
}

fn frf(a: &FrfArgs, out: &mut dyn Write) -> Result<(), SimError> {
    let mut scenario = load_scenario(a.scenario.as_deref())?;
    if let Some(n) = a.rail_modes {
        scenario.track.rail_modes = n;
    }
    if let Some(f) = a.bandwidth_hz {
        scenario.track.bandwidth_hz = f;
    }
    let track = &scenario.track;
    track.validate()?;
    let settings = ReceptanceSettings {
        rail: 0,
        x_m: Some(a.x_m),
        rail_modes: None,
        grid: FrequencyGrid {
            fmin_hz: a.fmin_hz,
            fmax_hz: a.fmax_hz,
            df_hz: a.df_hz,
        },
    };
    settings.grid.validate()?;
    settings.point_on(track)?;
    let start = Instant::now();
    let (frf, what) = match a.method {
        TrackModel::Modal => {
            let (frf, modes) = modal_receptance_with_modes(track, &settings)?;
            let correction = if track.rail_static_correction {
                "static correction"
            } else {
                "plain (track.rail_static_correction = false)"
            };
            (frf, format!("modal, {modes}, {correction}"))
        }
        TrackModel::Fe => {
            let bar = progress_bar(!a.quiet, settings.grid.len(), "frequencies");
            let tick = || bar.iter().for_each(|b| b.inc(1));
            let frf = fe_receptance(track, &settings, a.elements_per_bay, tick)?;
            bar.iter().for_each(|b| b.finish_and_clear());
            (
                frf,
                format!("FE, {} rail elements per bay", a.elements_per_bay),
            )
        }
    };
    let wall = start.elapsed().as_secs_f64();
    std::fs::create_dir_all(&a.out).map_err(|e| SimError::io("creating", &a.out, e))?;
    frf.write_csv(&a.out.join("frf.csv"))?;
    let title = format!(
        "Track receptance at x = {} m, rail 1\n{}",
        a.x_m,
        track.describe_layout()
    );
    write_frf_plot(&frf, &what, &title, &a.out)?;
    write_frf_summary(&frf, &what, a.x_m, wall, &a.out, out)
}

fn write_frf_summary(
    frf: &Frf,
    what: &str,
    x: f64,
    wall: f64,
    dir: &Path,
    out: &mut dyn Write,
) -> Result<(), SimError> {
    let mut peaks = frf.peaks();
    peaks.sort_by(|a, b| b.1.total_cmp(&a.1));
    peaks.truncate(6);
    peaks.sort_by(|a, b| a.0.total_cmp(&b.0));
    let peaks: Vec<String> = peaks
        .iter()
        .map(|(f, h)| format!("{f} Hz ({h:.3e} m/N)"))
        .collect();
    let (f0, f1) = (frf.f_hz[0], frf.f_hz[frf.f_hz.len() - 1]);
    writeln!(
        out,
        "receptance ({what}) at x = {x} m: {} frequencies, {f0} to {f1} Hz, in {wall:.2} s\n\
         |H({f0} Hz)| = {:.4e} m/N\n\
         highest peaks: {}\n\
         wrote {}",
        frf.f_hz.len(),
        frf.h_m_per_n[0].norm(),
        if peaks.is_empty() {
            "none".into()
        } else {
            peaks.join(", ")
        },
        dir.join("frf.csv").display()
    )
    .map_err(stdout_error)
}

fn modes_needed(a: &ModesNeededArgs, out: &mut dyn Write) -> Result<(), SimError> {
    let scenario = load_scenario(a.scenario.as_deref())?;
    let defaults = TruncationSettings::default();
    let settings = TruncationSettings {
        bays: a.bays.clone().unwrap_or(defaults.bays),
        fmax_hz: a.fmax_hz.clone().unwrap_or(defaults.fmax_hz),
        tolerance_pct: a.tolerance_pct,
        reference_modes: a.reference_modes,
        df_hz: a.df_hz,
    };
    settings.validate()?;
    let bar = progress_bar(!a.quiet, 1, "modal decompositions");
    let rows = truncation::modes_needed(&scenario.track, &settings, |done, total| {
        if let Some(b) = &bar {
            b.set_length(total as u64);
            b.set_position(done as u64);
        }
    });
    bar.iter().for_each(|b| b.finish_and_clear());
    let rows = rows?;
    write_modes_table(&rows, &settings, out)?;
    writeln!(
        out,
        "the scenario's own track ({} sleepers, {:.2} m): {}",
        scenario.track.sleepers,
        scenario.track.rail_length_m(),
        scenario.track.describe_modes()?
    )
    .map_err(stdout_error)?;
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir).map_err(|e| SimError::io("creating", dir, e))?;
        truncation::write_csv(&rows, &dir.join("modes_needed.csv"))?;
        let caption = format!(
            "{}; criterion (18) < {} % against {} modes; sleepers at {} m; {}",
            if scenario.track.rail_static_correction {
                "modal, with the static correction"
            } else {
                "plain modal (rail_static_correction = false)"
            },
            settings.tolerance_pct,
            settings.reference_modes,
            scenario.track.sleeper_spacing_m,
            scenario.track.describe_supports()
        );
        write_modes_needed_plot(&rows, settings.reference_modes, &caption, dir)?;
        writeln!(out, "wrote {}", dir.join("modes_needed.csv").display()).map_err(stdout_error)?;
    }
    Ok(())
}

fn write_modes_table(
    rows: &[ModesNeeded],
    settings: &TruncationSettings,
    out: &mut dyn Write,
) -> Result<(), SimError> {
    writeln!(
        out,
        "rail modes needed for criterion (18) < {} % against {} modes\n\
         {:>5} {:>10} {:>9} {:>11} {:>11} {:>15} {:>13}",
        settings.tolerance_pct,
        settings.reference_modes,
        "bays",
        "rail [m]",
        "x [m]",
        "f_max [Hz]",
        "rail modes",
        "criterion [%]",
        "top mode [Hz]"
    )
    .map_err(stdout_error)?;
    let mut capped = false;
    for r in rows {
        let mark = if r.modes == settings.reference_modes {
            capped = true;
            " *"
        } else {
            ""
        };
        writeln!(
            out,
            "{:>5} {:>10.2} {:>9.4} {:>11} {:>11} {:>15.3} {:>13.0}{mark}",
            r.bays, r.rail_length_m, r.x_m, r.fmax_hz, r.modes, r.criterion_pct, r.top_mode_hz
        )
        .map_err(stdout_error)?;
    }
    if capped {
        writeln!(
            out,
            "* no fewer modes than the reference meet the tolerance (raise --reference-modes)"
        )
        .map_err(stdout_error)?;
    }
    Ok(())
}

fn simulate(
    args: &SimulateArgs,
    out: &mut dyn Write,
    cancel: &CancellationToken,
) -> Result<(), SimError> {
    let scenario = scenario_with_flags(args)?;
    let options = RunOptions {
        out: args.out.clone(),
        progress: TerminalProgress::simulation(!args.quiet),
        cancel: cancel.clone(),
    };
    write_run_header(&scenario, out)?;
    let r = run_simulation(&scenario, &options)?;
    let s = &r.summary;
    for w in &s.warnings {
        note(&format!("railmodal: warning: {w}"));
    }
    let kn = |v: &[f64]| {
        v.iter()
            .map(|f| format!("{:.1}", f * 1e-3))
            .collect::<Vec<_>>()
            .join(", ")
    };
    writeln!(
        out,
        "{} ({} states; {}; {} integrator): {:.4} s simulated in {:.2} s wall, {} steps\n\
         static contact force [kN]: {}\n\
         peak contact force [kN]:   {}\n\
         min contact force [kN]:    {}\n\
         loss of contact [ms]:      {}\n\
         wrote {}",
        s.status,
        s.states,
        s.track_discretisation,
        s.integrator,
        s.simulated_s,
        s.wall_time_s,
        s.steps,
        kn(&s.static_contact_force_n),
        kn(&s.peak_contact_force_n),
        kn(&s.min_contact_force_n),
        s.loss_of_contact_s
            .iter()
            .map(|t| format!("{:.2}", t * 1e3))
            .collect::<Vec<_>>()
            .join(", "),
        args.out.display()
    )
    .map_err(stdout_error)?;
    write_impacts(&s.impacts, out)?;
    if s.status == "interrupted" {
        // The exit status tells the truth: the folder holds part of the run.
        return Err(SimError::Interrupted {
            simulated_s: s.simulated_s,
            out: args.out.clone(),
        });
    }
    Ok(())
}

/// What a run is, printed before it starts: the load case, the track and its model.
fn write_run_header(scenario: &Scenario, out: &mut dyn Write) -> Result<(), SimError> {
    scenario.validate()?;
    let model = match scenario.run.model {
        TrackModel::Modal => format!(
            "modal, {}",
            crate::model::describe_track_modes(&scenario.track)?
        ),
        TrackModel::Fe => format!(
            "FE, {} rail elements per bay, {} elements per sleeper",
            scenario.fe.elements_per_bay, scenario.fe.sleeper_elements
        ),
    };
    writeln!(
        out,
        "railmodal simulate: {}\n\
         track: {}\n\
         model: {model}; integrator {}",
        scenario.describe_load_case()?,
        scenario.track.describe_layout(),
        match scenario.solver.method {
            Method::Auto =>
                "auto (exponential with linear pads and ballast, else tsit5)".to_string(),
            m => m.to_string(),
        }
    )
    .map_err(stdout_error)
}

/// Most impacts listed on the console (summary.json has them all).
const MAX_LISTED_IMPACTS: usize = 12;

/// One line per impact: where, its peak and its contact loss.
fn write_impacts(
    impacts: &[crate::run::impacts::Impact],
    out: &mut dyn Write,
) -> Result<(), SimError> {
    if impacts.is_empty() {
        return Ok(());
    }
    writeln!(out, "impacts (summary.json \"impacts\"):").map_err(stdout_error)?;
    for i in impacts.iter().take(MAX_LISTED_IMPACTS) {
        writeln!(
            out,
            "  wheel {} ({}) at x = {:.3} m: peak {:.1} kN at x = {:.3} m, min {:.1} kN, \
             contact lost {:.2} ms",
            i.wheel,
            i.wheel_name,
            i.strike_x_m,
            i.peak_contact_force_n * 1e-3,
            i.peak_x_m,
            i.min_contact_force_n * 1e-3,
            i.loss_of_contact_s * 1e3
        )
        .map_err(stdout_error)?;
    }
    if impacts.len() > MAX_LISTED_IMPACTS {
        writeln!(out, "  ... {} more", impacts.len() - MAX_LISTED_IMPACTS).map_err(stdout_error)?;
    }
    Ok(())
}

/// The scenario file (or the benchmark) with every flag applied.
fn scenario_with_flags(a: &SimulateArgs) -> Result<Scenario, SimError> {
    apply_flags(load_scenario(a.scenario.as_deref())?, a)
}

/// `scenario` with `railmodal simulate`'s flags applied, the flags given as command-line
/// words without the scenario file and `--out`, e.g. `["--speed-kmh", "50", "--flat",
/// "fresh"]`: for front ends (the Python package) that accept exactly the simulate flags and
/// must give exactly the command line's messages. `--quiet` is accepted and has no effect.
pub fn apply_simulate_flags<I, T>(scenario: Scenario, flags: I) -> Result<Scenario, SimError>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let words = ["railmodal", "simulate", "--out", "."].map(std::ffi::OsString::from);
    let words = words.into_iter().chain(flags.into_iter().map(Into::into));
    match Cli::try_parse_from(words) {
        Ok(Cli {
            command: Command::Simulate(args),
        }) => apply_flags(scenario, &args),
        Ok(_) => Err(SimError::Usage("expected the flags of simulate".into())),
        Err(e) => Err(SimError::Usage(e.to_string())),
    }
}

/// `s` with every flag of `a` applied (the scenario file of `a` is not read).
fn apply_flags(mut s: Scenario, a: &SimulateArgs) -> Result<Scenario, SimError> {
    let set = |target: &mut f64, v: Option<f64>| {
        if let Some(v) = v {
            *target = v;
        }
    };
    if let Some(m) = a.model {
        s.run.model = m;
    }
    set(&mut s.run.speed_kmh, a.speed_kmh);
    set(&mut s.irregularity.wheel_radius_m, a.wheel_radius_m);
    if a.hertz_constant.is_some() {
        s.contact.hertz_constant = a.hertz_constant;
    }
    set(&mut s.run.output_rate_hz, a.output_rate_hz);
    set(&mut s.solver.rk4.step_s, a.step_s);
    if let Some(v) = a.vehicle {
        s.vehicle.kind = v;
    }
    if let Some(c) = &a.contact {
        s.contact.model = c.clone();
    }
    if let Some(kind) = a.flat {
        if kind != s.irregularity.flat.kind {
            // The scenario's length and depth were for its own flat kind; the flags below
            // give this kind's, and the kind's defaults fill in the rest.
            s.irregularity.flat.length_m = None;
            s.irregularity.flat.depth_m = None;
        }
        s.irregularity.flat.kind = kind;
    }
    if a.flat_length_m.is_some() {
        s.irregularity.flat.length_m = a.flat_length_m;
    }
    if a.flat_depth_m.is_some() {
        s.irregularity.flat.depth_m = a.flat_depth_m;
    }
    if let Some(x) = a.flat_position_m {
        s.irregularity.flat.position_m = x;
    }
    if a.flat_strikes_from_m.is_some() {
        s.irregularity.flat.strikes_from_m = a.flat_strikes_from_m;
    }
    if let Some(w) = a.flat_wheels {
        s.irregularity.flat.wheels = w.into();
    }
    let corrugation = [
        a.corrugation_wavelength_m,
        a.corrugation_amplitude_m,
        a.corrugation_from_m,
        a.corrugation_to_m,
    ];
    if corrugation.iter().any(Option::is_some) {
        if s.irregularity.corrugation.is_empty() {
            s.irregularity
                .corrugation
                .push(CorrugationSettings::default());
        }
        let c = &mut s.irregularity.corrugation[0];
        set(&mut c.wavelength_m, a.corrugation_wavelength_m);
        set(&mut c.amplitude_m, a.corrugation_amplitude_m);
        set(&mut c.from_m, a.corrugation_from_m);
        set(&mut c.to_m, a.corrugation_to_m);
    }
    if let Some(n) = a.rail_modes {
        s.track.rail_modes = n;
    }
    if let Some(n) = a.sleeper_modes {
        s.track.sleeper_modes = n;
    }
    if let Some(f) = a.bandwidth_hz {
        s.track.bandwidth_hz = f;
    }
    if a.start_m.is_some() {
        s.run.start_m = a.start_m;
    }
    if a.to_m.is_some() {
        s.run.to_m = a.to_m;
        s.run.duration_s = None;
    }
    if a.duration_s.is_some() {
        s.run.duration_s = a.duration_s;
        s.run.to_m = None;
    }
    if let Some(m) = a.integrator {
        s.solver.method = m;
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The words each enum flag takes are the words its scenario key takes (serde), so a flag
    /// and a file say the same thing.
    fn names_match_the_scenario_words<E>()
    where
        E: ValueEnum + serde::Serialize,
    {
        for v in E::value_variants() {
            let flag = v.to_possible_value().unwrap().get_name().to_string();
            let key = serde_json::to_value(v).unwrap();
            assert_eq!(key.as_str(), Some(flag.as_str()));
            assert!(one_of::<E>(&flag).is_ok(), "{flag}");
        }
    }

    #[test]
    fn enum_flags_take_the_scenario_keys_words() {
        names_match_the_scenario_words::<TrackModel>();
        names_match_the_scenario_words::<VehicleKind>();
        names_match_the_scenario_words::<FlatKind>();
        names_match_the_scenario_words::<Method>();
        assert_eq!(names_of::<FlatWheels>(), "first or all");
        assert_eq!(
            names_of::<Method>(),
            "auto, exponential, tsit5 or rk4",
            "the --integrator help's order"
        );
    }

    #[test]
    fn a_bad_enum_flag_names_the_flag_and_the_words_allowed() {
        let flags = |words: &[&str]| {
            apply_simulate_flags(Scenario::benchmark(), words)
                .unwrap_err()
                .to_string()
        };
        let e = flags(&["--vehicle", "tram"]);
        assert!(
            e.contains("'tram'")
                && e.contains("--vehicle")
                && e.contains("allowed wheelset, bogie or car"),
            "{e}"
        );
        let e = flags(&["--flat", "squashed"]);
        assert!(
            e.contains("--flat") && e.contains("allowed none, fresh or rounded"),
            "{e}"
        );
        let s = apply_simulate_flags(
            Scenario::benchmark(),
            [
                "--model",
                "fe",
                "--integrator",
                "rk4",
                "--flat-wheels",
                "all",
                "--contact",
                "t.rmct",
            ],
        )
        .unwrap();
        assert_eq!(s.run.model, TrackModel::Fe);
        assert_eq!(s.solver.method, Method::Rk4);
        assert_eq!(s.irregularity.flat.wheels, WheelSelection::All);
        assert_eq!(s.contact.model, ContactModel::from_name("t.rmct"));
    }
}
