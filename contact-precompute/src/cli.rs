//! The `contact-precompute` command line. Units are SI in every flag and output unless the
//! flag's name says otherwise (`-deg`); conversion happens here and nowhere else.
//!
//! Geometry and solver flags go before the command or after it. `solve`, `sweep` and
//! `config` use all of them, `hertz` the radii and materials; `report`, `export` and `merge`
//! use none (a table's header fixes its geometry). The command-line contract accepts them on
//! every command, so a flag a command ignores is accepted with a warning on stderr, never
//! silently: each command's help lists only the flags it uses.

use crate::case::{CaseSettings, ContactModel};
use crate::config::{GeometryInput, SweepConfig};
use crate::error::ContactError;
pub use crate::progress::note;
use crate::progress::SweepBar;
use crate::shard::{merge_parts, run_shard_sweep, ShardSpec};
use crate::sweep::{run_sweep, SolverSpec, SweepOptions, SweepPlan};
use clap::{Args, Parser, Subcommand};
use railmodal_numeric::CancellationToken;
use serde_json::json;
use std::io::Write;
use std::path::PathBuf;
use tables::{FlatKind, SolverKind};

/// Kalker-style normal contact for wheel flats, swept over wheel angle x load into tables.
#[derive(Debug, Parser)]
#[command(
    name = "contact-precompute",
    version,
    about,
    long_about = None,
    allow_negative_numbers = true,
    after_help = SOURCE_PAPER
)]
pub struct Cli {
    #[command(
        flatten,
        next_help_heading = "Geometry and solver (for solve, sweep, config)"
    )]
    geometry: GeometryArgs,
    #[command(subcommand)]
    command: Command,
}

/// The paper the method and the defaults follow, cited once in `--help`.
const SOURCE_PAPER: &str = "Source: L. Baeza, A. Roda, J.C.O. Nielsen, \"Railway vehicle/track \
    interaction analysis using a modal substructuring approach\", Journal of Sound and \
    Vibration 293 (2006) 112-124.";

/// Geometry and solver flags: before the command, or after `solve`, `sweep` or `config`.
#[derive(Clone, Debug, Default, Args)]
struct GeometryArgs {
    /// Wheel radius R (m) [default: 0.5]
    #[arg(long, value_name = "M")]
    wheel_radius_m: Option<f64>,
    /// Tread: round wheel, fresh flat (exact chord) or rounded flat (raised cosine) [default: fresh]
    #[arg(long, value_enum)]
    flat: Option<FlatKind>,
    /// Flat length (m): chord of a fresh flat [0.0927], arc length of a rounded one [0.15]
    #[arg(long, value_name = "M")]
    flat_length_m: Option<f64>,
    /// Rounded-flat depth (m) [default: depth of a 92.7 mm fresh flat on the same wheel]
    #[arg(long, value_name = "M")]
    flat_depth_m: Option<f64>,
    /// Rail crown radius (m) [default: 0.3]
    #[arg(long, value_name = "M")]
    rail_crown_radius_m: Option<f64>,
    /// Wheel transverse radius (m), inf for a cylindrical tread [default: inf]
    #[arg(long, value_name = "M")]
    wheel_transverse_radius_m: Option<f64>,
    /// Young's modulus of the wheel, and of the rail unless --rail-young-pa (Pa) [default: 210e9]
    #[arg(long, value_name = "PA")]
    young_pa: Option<f64>,
    /// Poisson's ratio of the wheel, and of the rail unless --rail-poisson [default: 0.3]
    #[arg(long)]
    poisson: Option<f64>,
    /// Young's modulus of the rail (Pa) [default: --young-pa]
    #[arg(long, value_name = "PA")]
    rail_young_pa: Option<f64>,
    /// Poisson's ratio of the rail [default: --poisson]
    #[arg(long)]
    rail_poisson: Option<f64>,
    /// Wheel profile CSV with columns angle_rad,radius_deviation_m (replaces --flat)
    #[arg(long, value_name = "FILE")]
    profile_csv: Option<PathBuf>,
    /// Cell size DX or DX,DY (m), instead of the automatic mesh rule
    #[arg(
        long,
        value_name = "DX[,DY]",
        allow_hyphen_values = true,
        value_parser = parse_cell_size
    )]
    cell_size_m: Option<[f64; 2]>,
    /// Cells across the narrowest patch dimension (automatic mesh rule) [default: 24]
    #[arg(long, value_name = "N")]
    cells_across: Option<u32>,
    /// Normal-contact solver: cg (fast, matrix-free) or qp (clarabel, the exact reference) [default: cg]
    #[arg(long, value_name = "qp|cg", value_parser = solver_flag)]
    solver: Option<SolverKind>,
}

/// The flags the closed form uses: radii and materials (the tread is round, no mesh).
#[derive(Debug, Args)]
struct HertzArgs {
    /// Wheel radius R (m) [default: 0.5]
    #[arg(long, value_name = "M")]
    wheel_radius_m: Option<f64>,
    /// Rail crown radius (m) [default: 0.3]
    #[arg(long, value_name = "M")]
    rail_crown_radius_m: Option<f64>,
    /// Wheel transverse radius (m), inf for a cylindrical tread [default: inf]
    #[arg(long, value_name = "M")]
    wheel_transverse_radius_m: Option<f64>,
    /// Young's modulus of the wheel, and of the rail unless --rail-young-pa (Pa) [default: 210e9]
    #[arg(long, value_name = "PA")]
    young_pa: Option<f64>,
    /// Poisson's ratio of the wheel, and of the rail unless --rail-poisson [default: 0.3]
    #[arg(long)]
    poisson: Option<f64>,
    /// Young's modulus of the rail (Pa) [default: --young-pa]
    #[arg(long, value_name = "PA")]
    rail_young_pa: Option<f64>,
    /// Poisson's ratio of the rail [default: --poisson]
    #[arg(long)]
    rail_poisson: Option<f64>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Solve one contact case and print its results.
    #[command(allow_negative_numbers = true)]
    Solve {
        /// Wheel angle alpha (deg): 0 = flat centred on the contact, > 0 once it has passed
        #[arg(long, allow_hyphen_values = true)]
        angle_deg: f64,
        /// Normal load (N)
        #[arg(long, allow_hyphen_values = true)]
        load_n: f64,
        /// Print one JSON object
        #[arg(long)]
        json: bool,
        /// Write the pressure field to FILE as CSV: x_m,y_m,pressure_pa, one row a cell
        /// (cell centres in m, pressure in Pa; sum p dx dy is the load)
        #[arg(long, value_name = "FILE")]
        pressure_csv: Option<PathBuf>,
        /// Draw the pressure field as a colour map with the patch outline: DIR/pressure.svg
        /// and DIR/pressure.png
        #[arg(long, value_name = "DIR")]
        plot: Option<PathBuf>,
        #[command(flatten)]
        geometry: GeometryArgs,
    },
    /// Closed-form Hertz contact of the round wheel on the rail.
    #[command(allow_negative_numbers = true)]
    Hertz {
        /// Normal load (N)
        #[arg(long, allow_hyphen_values = true)]
        load_n: f64,
        /// Print one JSON object
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        geometry: HertzArgs,
    },
    /// Sweep angles x loads and write a contact table (with --shard, a part of one).
    #[command(allow_negative_numbers = true)]
    Sweep {
        /// TOML configuration (see `contact-precompute config`)
        #[arg(long, conflicts_with = "preset", value_name = "FILE.toml")]
        config: Option<PathBuf>,
        /// Built-in preset: `paper` (the default when no --config is given)
        #[arg(long, value_name = "NAME")]
        preset: Option<String>,
        /// Angles MIN:STEP:MAX (deg)
        #[arg(long, allow_hyphen_values = true, value_name = "MIN:STEP:MAX")]
        angles_deg: Option<String>,
        /// Loads (N), comma-separated, increasing
        #[arg(
            long,
            value_delimiter = ',',
            allow_hyphen_values = true,
            value_name = "F1,F2,..."
        )]
        loads_n: Option<Vec<f64>>,
        /// The table file to write (with --shard: the part file)
        #[arg(long, value_name = "FILE")]
        out: PathBuf,
        /// Continue an interrupted sweep from OUT.partial
        #[arg(long)]
        resume: bool,
        /// Compute only shard I of N (whole angles i with i % N = I - 1) into a part file
        /// for `merge`
        #[arg(long, value_name = "I/N", value_parser = parse_shard)]
        shard: Option<ShardSpec>,
        /// Worker threads; 0 or absent: all cores (at most 1024)
        #[arg(long)]
        threads: Option<usize>,
        /// No progress bar
        #[arg(long)]
        quiet: bool,
        /// Stop after solving N cases, as if interrupted (to try --resume)
        #[arg(long, hide = true, value_name = "N")]
        stop_after: Option<usize>,
        #[command(flatten)]
        geometry: GeometryArgs,
    },
    /// Check that shard part files are all the shards of one sweep and write its table.
    #[command(allow_negative_numbers = true)]
    Merge {
        /// The part files written by `sweep --shard I/N`, one per shard, in any order
        #[arg(required = true, value_name = "PART")]
        parts: Vec<PathBuf>,
        /// The table file to write
        #[arg(long, value_name = "FILE")]
        out: PathBuf,
    },
    /// Print a table's fits against Hertz, and plot them.
    #[command(allow_negative_numbers = true)]
    Report {
        /// The table file
        file: PathBuf,
        /// Write SVG and PNG plots into this directory
        #[arg(long, value_name = "DIR")]
        plots: Option<PathBuf>,
        /// Print the summary as JSON instead of text
        #[arg(long)]
        json: bool,
    },
    /// Export a table to CSV or .npy files.
    #[command(allow_negative_numbers = true)]
    Export {
        /// The table file
        file: PathBuf,
        /// Write angles.csv, cases.csv, ... into DIR
        #[arg(
            long,
            value_name = "DIR",
            required_unless_present = "npy",
            conflicts_with = "npy"
        )]
        csv: Option<PathBuf>,
        /// Write .npy arrays into DIR
        #[arg(long, value_name = "DIR")]
        npy: Option<PathBuf>,
    },
    /// Print the sweep configuration (the `paper` preset, or --config merged with the flags) as TOML.
    #[command(allow_negative_numbers = true)]
    Config {
        /// Start from this file instead of the preset
        #[arg(long, value_name = "FILE.toml")]
        config: Option<PathBuf>,
        #[command(flatten)]
        geometry: GeometryArgs,
    },
}

/// `--solver NAME`: `cg` or `qp`.
fn solver_flag(s: &str) -> Result<SolverKind, String> {
    crate::config::parse_solver(s).map_err(|e| e.to_string())
}

fn parse_shard(s: &str) -> Result<ShardSpec, String> {
    ShardSpec::parse(s).map_err(|e| match e {
        ContactError::Invalid { detail, .. } => detail,
        other => other.to_string(),
    })
}

fn parse_cell_size(s: &str) -> Result<[f64; 2], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("'{s}' is not DX or DX,DY in metres, e.g. 2e-4 or 4e-4,2e-4"))?;
    match v[..] {
        [d] => Ok([d, d]),
        [dx, dy] => Ok([dx, dy]),
        _ => Err(format!("'{s}': give one or two sizes, DX or DX,DY")),
    }
}

impl GeometryArgs {
    /// The flags given, by name.
    fn given(&self) -> Vec<&'static str> {
        let flags = [
            ("--wheel-radius-m", self.wheel_radius_m.is_some()),
            ("--flat", self.flat.is_some()),
            ("--flat-length-m", self.flat_length_m.is_some()),
            ("--flat-depth-m", self.flat_depth_m.is_some()),
            ("--rail-crown-radius-m", self.rail_crown_radius_m.is_some()),
            (
                "--wheel-transverse-radius-m",
                self.wheel_transverse_radius_m.is_some(),
            ),
            ("--young-pa", self.young_pa.is_some()),
            ("--poisson", self.poisson.is_some()),
            ("--rail-young-pa", self.rail_young_pa.is_some()),
            ("--rail-poisson", self.rail_poisson.is_some()),
            ("--profile-csv", self.profile_csv.is_some()),
            ("--cell-size-m", self.cell_size_m.is_some()),
            ("--cells-across", self.cells_across.is_some()),
            ("--solver", self.solver.is_some()),
        ];
        flags
            .iter()
            .filter(|(_, given)| *given)
            .map(|(name, _)| *name)
            .collect()
    }

    /// These flags (given after the command), falling back to `top`'s (given before it).
    fn or(&self, top: &GeometryArgs) -> GeometryArgs {
        let s = self.clone();
        GeometryArgs {
            wheel_radius_m: s.wheel_radius_m.or(top.wheel_radius_m),
            flat: s.flat.or(top.flat),
            flat_length_m: s.flat_length_m.or(top.flat_length_m),
            flat_depth_m: s.flat_depth_m.or(top.flat_depth_m),
            rail_crown_radius_m: s.rail_crown_radius_m.or(top.rail_crown_radius_m),
            wheel_transverse_radius_m: s
                .wheel_transverse_radius_m
                .or(top.wheel_transverse_radius_m),
            young_pa: s.young_pa.or(top.young_pa),
            poisson: s.poisson.or(top.poisson),
            rail_young_pa: s.rail_young_pa.or(top.rail_young_pa),
            rail_poisson: s.rail_poisson.or(top.rail_poisson),
            profile_csv: s.profile_csv.or_else(|| top.profile_csv.clone()),
            cell_size_m: s.cell_size_m.or(top.cell_size_m),
            cells_across: s.cells_across.or(top.cells_across),
            solver: s.solver.or(top.solver),
        }
    }

    /// Warn about every flag given to `command`, which ignores them. They are accepted, not
    /// refused: the command-line contract takes the geometry flags on every command, so a
    /// script that passes one set of flags to each command keeps working.
    fn warn_ignored(&self, command: &str) {
        for flag in self.given() {
            note(&format!(
                "contact-precompute: warning: {}",
                ignored_flag(flag, command)
            ));
        }
    }

    fn input(&self) -> GeometryInput {
        GeometryInput {
            wheel_radius_m: self.wheel_radius_m,
            flat: self.flat,
            flat_length_m: self.flat_length_m,
            flat_depth_m: self.flat_depth_m,
            profile_csv: self.profile_csv.clone(),
            rail_crown_radius_m: self.rail_crown_radius_m,
            wheel_transverse_radius_m: self.wheel_transverse_radius_m,
            young_pa: self.young_pa,
            poisson: self.poisson,
            rail_young_pa: self.rail_young_pa,
            rail_poisson: self.rail_poisson,
        }
    }

    /// `config` with every flag the user gave applied on top.
    fn apply(&self, mut config: SweepConfig) -> SweepConfig {
        config.geometry = config.geometry.overridden_by(&self.input());
        if self.solver.is_some() {
            config.solver.kind = self.solver;
        }
        config.use_the_solvers_mesh_rule();
        if self.cell_size_m.is_some() {
            config.case.mesh.cell_size_m = self.cell_size_m;
        }
        if let Some(n) = self.cells_across {
            config.case.mesh.cells_across = n;
        }
        config
    }
}

impl HertzArgs {
    /// The geometry flags of `hertz`: these, falling back to `top`'s, after a warning for each
    /// flag of `top` the closed form ignores (the flat, the profile, the mesh and the solver).
    fn geometry(&self, top: &GeometryArgs) -> GeometryArgs {
        for flag in top.given().into_iter().filter(|f| !HERTZ_FLAGS.contains(f)) {
            note(&format!(
                "contact-precompute: warning: {}",
                ignored_flag(flag, "hertz")
            ));
        }
        let own = GeometryArgs {
            wheel_radius_m: self.wheel_radius_m,
            rail_crown_radius_m: self.rail_crown_radius_m,
            wheel_transverse_radius_m: self.wheel_transverse_radius_m,
            young_pa: self.young_pa,
            poisson: self.poisson,
            rail_young_pa: self.rail_young_pa,
            rail_poisson: self.rail_poisson,
            ..GeometryArgs::default()
        };
        own.or(top)
    }
}

/// The warning for `flag` given to `command`, which ignores it: what fixes that value
/// instead.
fn ignored_flag(flag: &str, command: &str) -> String {
    let why = match command {
        "hertz" => "the closed form is for the round wheel on its own (no flat, no profile, no mesh, no solver); use `solve --flat none` for the numerical solution",
        "merge" => "the part files fix the geometry and solver (they were set for `sweep --shard`)",
        _ => "the table's header fixes the geometry and solver (they were set for `sweep`)",
    };
    format!("{flag} has no effect on `{command}`: {why}; it is ignored (leave it out)")
}

/// The flags of `hertz` itself: the closed form's radii and materials.
const HERTZ_FLAGS: [&str; 7] = [
    "--wheel-radius-m",
    "--rail-crown-radius-m",
    "--wheel-transverse-radius-m",
    "--young-pa",
    "--poisson",
    "--rail-young-pa",
    "--rail-poisson",
];

/// `args` with the geometry flags given after `report`, `export` or `merge` (which take none)
/// or after `hertz` (which takes only [`HERTZ_FLAGS`]) moved before the command, where the
/// program-level flags go: there they parse, and the command warns that it ignores them
/// ([`GeometryArgs::warn_ignored`]). Every geometry flag takes a value (`--flag V` or
/// `--flag=V`).
fn hoist_geometry_flags(args: &[std::ffi::OsString]) -> Vec<std::ffi::OsString> {
    let known = GeometryArgs::command_flags();
    let name = |a: &std::ffi::OsString| -> Option<String> {
        let a = a.to_str()?;
        a.starts_with("--")
            .then(|| a.split('=').next().unwrap_or(a).to_string())
    };
    let has_value = |a: &std::ffi::OsString| a.to_str().is_some_and(|a| a.contains('='));
    // The command: the first word that is neither a program-level flag nor its value.
    let mut i = 1;
    while i < args.len() {
        match name(&args[i]) {
            Some(n) if known.contains(&n) && !has_value(&args[i]) => i += 2,
            Some(_) => i += 1,
            None => break,
        }
    }
    let Some(command) = args.get(i).and_then(|a| a.to_str()) else {
        return args.to_vec();
    };
    let movable = |flag: &str| match command {
        "report" | "export" | "merge" => true,
        "hertz" => !HERTZ_FLAGS.contains(&flag),
        _ => false,
    };
    if !["report", "export", "merge", "hertz"].contains(&command) {
        return args.to_vec();
    }
    let (mut moved, mut rest) = (Vec::new(), vec![args[i].clone()]);
    let mut j = i + 1;
    while j < args.len() {
        if args[j] == "--" {
            rest.extend_from_slice(&args[j..]);
            break;
        }
        match name(&args[j]) {
            Some(n) if known.contains(&n) && movable(&n) => {
                moved.push(args[j].clone());
                if !has_value(&args[j]) && j + 1 < args.len() {
                    j += 1;
                    moved.push(args[j].clone());
                }
            }
            _ => rest.push(args[j].clone()),
        }
        j += 1;
    }
    let mut out = args[..i].to_vec();
    out.extend(moved);
    out.extend(rest);
    out
}

impl GeometryArgs {
    /// Every flag of [`GeometryArgs`], as `--name`.
    fn command_flags() -> Vec<String> {
        use clap::CommandFactory;
        Cli::command()
            .get_arguments()
            .filter(|a| !["help", "version"].contains(&a.get_id().as_str()))
            .filter_map(|a| a.get_long().map(|l| format!("--{l}")))
            .collect()
    }
}

/// The `contact-precompute` program: run the command line, print a user error to stderr and
/// exit 1. Diagnostics never panic, even when stderr cannot be written (a full disk,
/// `2>/dev/full`).
pub fn main() -> std::process::ExitCode {
    let mut stdout = std::io::stdout().lock();
    match run(std::env::args_os(), &mut stdout) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        // The reader of stdout left (`| head -1`): what it wanted it has; exit quietly.
        Err(e) if e.is_broken_stdout() => std::process::ExitCode::SUCCESS,
        Err(e) => {
            note(&format!(
                "error: {}",
                crate::hints::render(&e, crate::hints::Front::CommandLine)
            ));
            std::process::ExitCode::from(1)
        }
    }
}

/// Ctrl-C, SIGTERM (what Slurm sends on preemption) and SIGHUP: finish the cases in flight,
/// keep the checkpoint, say how to resume. A second signal stops at once (exit status 130);
/// the checkpoint then loses at most the records being written, which `--resume` drops.
///
/// Returns the token the handler cancels, to pass to the sweep. A process has one handler,
/// installed by the first call; later calls (the tests run the command line in-process)
/// return the same token.
fn install_interrupt_handler() -> CancellationToken {
    static TOKEN: std::sync::OnceLock<CancellationToken> = std::sync::OnceLock::new();
    TOKEN
        .get_or_init(|| {
            let token = CancellationToken::new();
            let cancel = token.clone();
            let _ = ctrlc::set_handler(move || {
                if cancel.cancel() {
                    note("second interrupt: stopping now; rerun the same command with --resume");
                    std::process::exit(130);
                }
                note(
                    "interrupted: finishing the cases in flight and keeping the checkpoint \
                     (interrupt again to stop at once)",
                );
            });
            token
        })
        .clone()
}

/// Parse `args` and run; output goes to `out`. Errors are user errors (exit status 1).
pub fn run<I, T>(args: I, out: &mut dyn Write) -> Result<(), ContactError>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let args: Vec<std::ffi::OsString> = args.into_iter().map(Into::into).collect();
    let args = hoist_geometry_flags(&args);
    let cli = match Cli::try_parse_from(&args) {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                write!(out, "{e}").map_err(|e| ContactError::io("writing", "stdout", e))?;
                return Ok(());
            }
            let text = e.render().to_string();
            return Err(ContactError::Usage(
                text.trim_start_matches("error: ").trim_end().to_string(),
            ));
        }
    };
    execute(cli, out)
}

fn execute(cli: Cli, out: &mut dyn Write) -> Result<(), ContactError> {
    let w = |out: &mut dyn Write, s: String| {
        writeln!(out, "{s}").map_err(|e| ContactError::io("writing", "stdout", e))
    };
    let top = &cli.geometry;
    match &cli.command {
        Command::Solve {
            angle_deg,
            load_n,
            json,
            pressure_csv,
            plot,
            geometry,
        } => {
            let outputs = FieldOutputs {
                csv: pressure_csv.as_deref(),
                plot: plot.as_deref(),
            };
            let text = solve(&geometry.or(top), *angle_deg, *load_n, *json, &outputs)?;
            w(out, text)
        }
        Command::Hertz {
            load_n,
            json,
            geometry,
        } => w(out, hertz(&geometry.geometry(top), *load_n, *json)?),
        Command::Sweep {
            config,
            preset,
            angles_deg,
            loads_n,
            out: table,
            resume,
            shard,
            threads,
            quiet,
            stop_after,
            geometry,
        } => {
            let base = base_config(config.as_ref(), preset.as_deref())?;
            let mut config = geometry.or(top).apply(base);
            if let Some(a) = angles_deg {
                config.sweep.angles_deg = Some(a.clone());
            }
            if let Some(l) = loads_n {
                config.sweep.loads_n = Some(l.clone());
            }
            let plan = SweepPlan::from_config(&config)?;
            let started = std::time::Instant::now();
            let mut options = SweepOptions {
                out: table.clone(),
                resume: *resume,
                threads: threads.filter(|&n| n > 0),
                progress: SweepBar::observer(!*quiet),
                cancel: CancellationToken::new(),
                stop_after: *stop_after,
            };
            // Everything is checked before the first case (and before the checkpoint exists).
            plan.validate()?;
            options.validate()?;
            if let Some(shard) = shard {
                shard.check_angles(plan.angles_rad.len())?;
            }
            options.cancel = install_interrupt_handler();
            if let Some(shard) = shard {
                let summary = run_shard_sweep(&plan, &options, *shard)?;
                return w(
                    out,
                    format!(
                        "wrote shard {shard} to {} ({} of {} angles x {} loads; {} cases solved, \
                         {} resumed; {}) in {:.1} s; once all {} shards are done: \
                         contact-precompute merge PART... --out TABLE",
                        table.display(),
                        summary.angles,
                        plan.angles_rad.len(),
                        plan.loads_n.len(),
                        summary.solved,
                        summary.resumed,
                        summary.solves,
                        started.elapsed().as_secs_f64(),
                        shard.count()
                    ),
                );
            }
            let summary = run_sweep(&plan, &options)?;
            w(
                out,
                format!(
                    "wrote {} ({} angles x {} loads; {} cases solved, {} resumed; {}) in {:.1} s",
                    table.display(),
                    plan.angles_rad.len(),
                    plan.loads_n.len(),
                    summary.solved,
                    summary.resumed,
                    summary.solves,
                    started.elapsed().as_secs_f64()
                ),
            )
        }
        Command::Merge { parts, out: table } => {
            top.warn_ignored("merge");
            let summary = merge_parts(parts, table)?;
            w(
                out,
                format!(
                    "merged {} shards into {} ({} angles x {} loads)",
                    summary.shards,
                    table.display(),
                    summary.table.angles_rad.len(),
                    summary.table.loads_n.len()
                ),
            )
        }
        Command::Report { file, plots, json } => {
            top.warn_ignored("report");
            let table = tables::read_file(file)?;
            let report = crate::report::summarize(&table);
            if *json {
                w(
                    out,
                    serde_json::to_string_pretty(&report).expect("report serialises"),
                )?;
            } else {
                w(out, crate::report::render_text(&report, &table))?;
            }
            if let Some(dir) = plots {
                let files = crate::report::write_plots(&table, dir)?;
                if !*json {
                    w(
                        out,
                        format!("plots: {} files in {}", files.len(), dir.display()),
                    )?;
                }
            }
            Ok(())
        }
        Command::Export { file, csv, npy } => {
            top.warn_ignored("export");
            let table = tables::read_file(file)?;
            if let Some(dir) = csv {
                tables::export_csv(&table, dir)?;
                w(
                    out,
                    format!(
                        "wrote angles.csv, cases.csv, cases_full.csv, header.json in {}",
                        dir.display()
                    ),
                )?;
            }
            if let Some(dir) = npy {
                tables::export_npy(&table, dir)?;
                w(
                    out,
                    format!("wrote .npy arrays and header.json in {}", dir.display()),
                )?;
            }
            Ok(())
        }
        Command::Config { config, geometry } => {
            let base = base_config(config.as_ref(), None)?;
            let config = geometry.or(top).apply(base);
            SweepPlan::from_config(&config)?;
            w(out, crate::config::render_toml(&config)?)
        }
    }
}

fn base_config(file: Option<&PathBuf>, preset: Option<&str>) -> Result<SweepConfig, ContactError> {
    match (file, preset) {
        (Some(path), _) => SweepConfig::from_file(path),
        (None, None | Some("paper")) => Ok(SweepConfig::paper()),
        (None, Some(other)) => Err(ContactError::invalid(
            "--preset",
            format!("'{other}'; the built-in preset is `paper`"),
        )),
    }
}

/// Where `solve` writes the pressure field, if anywhere.
struct FieldOutputs<'a> {
    /// `--pressure-csv FILE`.
    csv: Option<&'a std::path::Path>,
    /// `--plot DIR`.
    plot: Option<&'a std::path::Path>,
}

/// The colour map's title: the case, then the geometry and materials.
fn pressure_title(geometry: &tables::Geometry, angle_deg: f64, load_n: f64) -> String {
    format!(
        "Contact pressure p(x, y) at α = {} deg, F = {} kN\n{}",
        crate::report::trim(angle_deg, 3),
        crate::report::trim(load_n / 1e3, 3),
        crate::report::geometry_subtitle(geometry)
    )
}

fn solve(
    args: &GeometryArgs,
    angle_deg: f64,
    load_n: f64,
    as_json: bool,
    outputs: &FieldOutputs,
) -> Result<String, ContactError> {
    let config = args.apply(SweepConfig::default());
    let geometry = config.geometry.resolve()?;
    let settings: CaseSettings = config.case.clone();
    settings.validate()?;
    let solver = SolverSpec::from_config(&config)?.build()?;
    let model = ContactModel::new(&geometry)?;
    if !angle_deg.is_finite() || angle_deg.abs() > 360.0 {
        return Err(ContactError::invalid(
            "--angle-deg",
            format!("{angle_deg}; allowed -360 to 360 degrees"),
        ));
    }
    let case = model.solve_case(solver.as_ref(), &settings, angle_deg.to_radians(), load_n)?;
    let (grid, p) = (&case.problem.grid, &case.solution.pressure_pa);
    if let Some(path) = outputs.csv {
        crate::patch::write_pressure_csv(path, grid, p)?;
    }
    if let Some(dir) = outputs.plot {
        let title = pressure_title(&geometry, angle_deg, load_n);
        let threshold = settings.contact_threshold * case.result.max_pressure_pa;
        crate::patch::write_pressure_plot(dir, title, grid, p, threshold)?;
    }
    let [semi_x, semi_y] = crate::patch::equivalent_semi_axes(grid, p);
    let r = &case.result;
    let value = json!({
        "angle_rad": angle_deg.to_radians(),
        "load_n": load_n,
        "rigid_drop_m": case.touch.rigid_drop,
        "rigid_contact_x_m": case.touch.x,
        "elastic_approach_m": r.elastic_approach_m,
        "total_approach_m": r.total_approach_m,
        "pressure_centre_x_m": r.pressure_centre_x_m,
        "pressure_centre_y_m": r.pressure_centre_y_m,
        "contact_area_m2": r.contact_area_m2,
        "max_pressure_pa": r.max_pressure_pa,
        "patch_x_m": r.patch_x_m,
        "patch_y_m": r.patch_y_m,
        "equivalent_semi_axis_x_m": semi_x,
        "equivalent_semi_axis_y_m": semi_y,
        "cells": r.cells,
        "cell_size_m": r.cell_size_m,
        "solver": solver.kind().name(),
        "iterations": r.iterations,
        "complementarity_violation": r.complementarity_violation,
        "solves": case.solves,
    });
    if as_json {
        return Ok(value.to_string());
    }
    Ok(format!(
        "angle {angle_deg} deg, load {:.3} kN ({} solver)\n\
         rigid drop eta        {:.6} mm\n\
         elastic approach      {:.6} mm   (total {:.6} mm)\n\
         pressure centre x, y  {:.4} mm, {:.4} mm\n\
         contact area          {:.4} mm^2\n\
         peak pressure         {:.1} MPa\n\
         patch x               [{:.3}, {:.3}] mm\n\
         patch y               [{:.3}, {:.3}] mm\n\
         equivalent a, b       {:.4} mm, {:.4} mm   (pressure second moments)\n\
         mesh                  {} cells of {:.4} x {:.4} mm ({} solves)\n\
         iterations            {}\n\
         complementarity       {:.2e} (largest relative violation)",
        load_n / 1e3,
        solver.kind().name(),
        case.touch.rigid_drop * 1e3,
        r.elastic_approach_m * 1e3,
        r.total_approach_m * 1e3,
        r.pressure_centre_x_m * 1e3,
        r.pressure_centre_y_m * 1e3,
        r.contact_area_m2 * 1e6,
        r.max_pressure_pa / 1e6,
        r.patch_x_m[0] * 1e3,
        r.patch_x_m[1] * 1e3,
        r.patch_y_m[0] * 1e3,
        r.patch_y_m[1] * 1e3,
        semi_x * 1e3,
        semi_y * 1e3,
        r.cells,
        r.cell_size_m[0] * 1e3,
        r.cell_size_m[1] * 1e3,
        case.solves,
        r.iterations,
        r.complementarity_violation,
    ))
}

fn hertz(args: &GeometryArgs, load_n: f64, as_json: bool) -> Result<String, ContactError> {
    let mut input = args.input();
    // The closed form is for the round tread: the flat flags are irrelevant here.
    input.flat = Some(FlatKind::None);
    input.flat_length_m = None;
    input.flat_depth_m = None;
    input.profile_csv = None;
    let geometry = input.resolve()?;
    let model = ContactModel::new(&geometry)?;
    model.check_load(load_n)?;
    let s = model.hertz().solve(load_n)?;
    if as_json {
        return Ok(serde_json::to_string(&s).expect("plain numbers serialise"));
    }
    Ok(format!(
        "Hertz, round wheel R {} m on crown {} m, load {:.3} kN\n\
         semi-axes a (x), b (y)  {:.4} mm, {:.4} mm\n\
         peak pressure p0        {:.1} MPa\n\
         approach delta          {:.6} mm\n\
         Hertz constant k_H      {:.4e} N/m^1.5",
        geometry.wheel_radius_m,
        geometry.rail_crown_radius_m,
        load_n / 1e3,
        s.semi_axis_x_m * 1e3,
        s.semi_axis_y_m * 1e3,
        s.max_pressure_pa / 1e6,
        s.approach_m * 1e3,
        s.hertz_constant
    ))
}
