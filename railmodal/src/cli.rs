//! The `railmodal` command line (SPEC §10): the simulator's commands ([`sim_core::io::cli`]) and
//! `study` / `study-merge` ([`crate::study`]).

use std::io::Write;
use std::path::PathBuf;

use clap::{Parser, Subcommand};

use contact_precompute::shard::ShardSpec;
use railmodal_numeric::CancellationToken;
use sim_core::SimError;

use crate::study::{merge_parts, run_study, Study, StudyOptions, EXAMPLE_TOML};
use crate::StudyError;

/// railmodal: modal-substructuring vehicle–track simulation (wheel flats, corrugation).
#[derive(Debug, Parser)]
#[command(
    name = "railmodal",
    version,
    about,
    long_about = "railmodal: modal-substructuring vehicle–track simulation (wheel flats, \
                  corrugation), after L. Baeza, A. Roda and J.C.O. Nielsen, \"Railway \
                  vehicle/track interaction analysis using a modal substructuring approach\", \
                  Journal of Sound and Vibration 293 (2006) 112–124."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    #[command(flatten)]
    Sim(sim_core::io::cli::Command),
    /// Run an impact study: the product of the study file's lists of speeds, flats, strike
    /// positions, wheels, vehicles and contact laws; results.csv, summary.json and plots in
    /// --out (`railmodal study --example` prints a commented study file).
    Study(StudyArgs),
    /// Merge the folders of a sharded study's parts (`study --shard I/N`) into one study.
    StudyMerge(StudyMergeArgs),
}

#[derive(Debug, clap::Args)]
struct StudyArgs {
    /// Study file (TOML)
    #[arg(required_unless_present = "example")]
    study: Option<PathBuf>,
    /// Print a commented example study file and exit
    #[arg(long, conflicts_with_all = ["study", "out"])]
    example: bool,
    /// Output directory
    #[arg(long, required_unless_present = "example")]
    out: Option<PathBuf>,
    /// Continue an interrupted study from the checkpoint in --out
    #[arg(long)]
    resume: bool,
    /// Worker threads [default: all cores]
    #[arg(long)]
    threads: Option<usize>,
    /// Run only shard I of N (1 <= I <= N): the runs whose index i has i % N = I - 1
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// No progress bar
    #[arg(long)]
    quiet: bool,
}

#[derive(Debug, clap::Args)]
struct StudyMergeArgs {
    /// The parts' output folders (one per shard)
    #[arg(required = true)]
    parts: Vec<PathBuf>,
    /// Output directory
    #[arg(long)]
    out: PathBuf,
}

/// The `railmodal` program: Ctrl-C, SIGTERM and SIGHUP stop a run at the next output sample
/// (a simulation still writes what it computed; a study keeps its finished runs for
/// `--resume`), then exit with status 1 and say so; a user error goes to stderr with exit
/// status 1. Diagnostics never panic, even when stderr cannot be written.
pub fn main() -> std::process::ExitCode {
    let cancel = CancellationToken::new();
    let on_signal = cancel.clone();
    let _ = ctrlc::set_handler(move || {
        on_signal.cancel();
    });
    let mut out = std::io::stdout();
    match run_until(std::env::args_os(), &mut out, &cancel) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        // A reader that stops early (`railmodal scenario --default | head`) is not an error.
        Err(StudyError::Sim(SimError::Io { path, source, .. }))
            if source.kind() == std::io::ErrorKind::BrokenPipe && path.as_os_str() == "stdout" =>
        {
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            let message = match &e {
                StudyError::Sim(e) => sim_core::io::hints::render(e),
                StudyError::Contact(e) => contact_precompute::hints::render(
                    e,
                    contact_precompute::hints::Front::CommandLine,
                ),
                e => e.to_string(),
            };
            sim_core::io::cli::note(&format!("railmodal: {message}"));
            std::process::ExitCode::from(1)
        }
    }
}

/// Parse `args` and run; output goes to `out`. Errors are user errors (exit status 1).
/// Nothing cancels it ([`main`] passes its signal handler's token to [`run_until`]).
pub fn run<I, T>(args: I, out: &mut dyn Write) -> Result<(), StudyError>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    run_until(args, out, &CancellationToken::new())
}

/// [`run`], stopped at the next output sample, case or run once `cancel` is cancelled.
pub fn run_until<I, T>(
    args: I,
    out: &mut dyn Write,
    cancel: &CancellationToken,
) -> Result<(), StudyError>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) if e.use_stderr() => return Err(SimError::Usage(e.to_string()).into()),
        Err(e) => {
            let _ = write!(out, "{e}");
            return Ok(());
        }
    };
    match cli.command {
        Command::Sim(c) => Ok(sim_core::io::cli::run_command(c, out, cancel)?),
        Command::Study(a) => study(&a, out, cancel),
        Command::StudyMerge(a) => {
            let n = merge_parts(&a.parts, &a.out)?;
            writeln!(
                out,
                "merged {} parts: {n} runs; wrote {}",
                a.parts.len(),
                a.out.join("results.csv").display()
            )
            .map_err(stdout_error)
        }
    }
}

fn stdout_error(e: std::io::Error) -> StudyError {
    SimError::io("writing", "stdout", e).into()
}

fn study(a: &StudyArgs, out: &mut dyn Write, cancel: &CancellationToken) -> Result<(), StudyError> {
    if a.example {
        return write!(out, "{EXAMPLE_TOML}").map_err(stdout_error);
    }
    // clap requires both unless --example.
    let (Some(path), Some(dir)) = (&a.study, &a.out) else {
        return Err(SimError::Usage("give STUDY.toml and --out DIR".into()).into());
    };
    if a.threads == Some(0) {
        return Err(SimError::invalid(
            "--threads",
            "0; give at least 1 (or leave it out: all cores)",
        )
        .into());
    }
    let shard = a.shard.as_deref().map(ShardSpec::parse).transpose()?;
    let study = Study::from_file(path)?;
    let options = StudyOptions {
        out: dir.clone(),
        resume: a.resume,
        threads: a.threads,
        shard,
        progress: !a.quiet,
        cancel: cancel.clone(),
    };
    let r = run_study(&study, &options)?;
    writeln!(
        out,
        "railmodal study: {} runs ({} now, {} from the checkpoint) on {} threads in {:.1} s{}; \
         {} did not finish\nwrote {}",
        r.runs,
        r.computed,
        r.resumed,
        r.threads,
        r.wall_time_s,
        if r.computed > 0 {
            format!(", {:.2} runs/s", r.computed as f64 / r.wall_time_s)
        } else {
            String::new()
        },
        r.not_finished,
        dir.join("results.csv").display()
    )
    .map_err(stdout_error)
}
