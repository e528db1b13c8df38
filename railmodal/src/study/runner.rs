//! Running a study: its runs in parallel over rayon, each recorded in a checkpoint as it
//! finishes, `--resume` skipping the finished ones, `--shard I/N` running a fixed 1/N of them
//! and [`merge_parts`] putting the parts together.
//!
//! # Files in `--out DIR`
//!
//! - `checkpoint.rmlog`: a [`tables::codec::RecordLog`] whose header is the study (its
//!   software version, a hash of everything that determines its runs, the shard, the runs'
//!   grid values) and whose records are the finished runs `(index, outcome)`, in the order
//!   they finished. A kill loses at most the runs in flight.
//! - `results.csv` ([`super::results`]), `summary.json`, `plots/` ([`super::plots`]) and, with
//!   `output.keep_histories`, `runs/run-NNNN/` (each run's `history.csv`, `summary.json`).
//! - `tables/`: the contact tables built on demand ([`super::table_cache`]).
//!
//! # Determinism
//!
//! A run is a pure function of its scenario, computed on one thread; the results are
//! written in run order once the runs are done. So `results.csv` is byte-identical for any
//! `--threads`, after any number of kills and resumes, and for merged shards, except for its
//! measured `wall_time_s` column.
//!
//! # Shards
//!
//! Shard I of N owns the runs whose 0-based index i has `i % N == I - 1` (round-robin, so that
//! the slow runs, at low speed, spread over the shards). Each shard is its own `--out` folder;
//! `railmodal study-merge PART... --out DIR` checks that the parts are the N shards of one
//! study, each finished, and writes `results.csv`, `summary.json` and the plots of the whole.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use contact_precompute::lock::OutputLock;
use contact_precompute::progress::SweepBar;
use contact_precompute::shard::ShardSpec;
use railmodal_numeric::{CancellationToken, Observer};
use sim_core::contact::ContactModel;
use sim_core::io::cli::TerminalProgress;
use sim_core::io::simulate::{run as run_to_folder, run_in_memory, RunOptions};
use sim_core::vehicle::{Vehicle, VehicleKind};
use sim_core::SimError;
use tables::codec::RecordLog;

use super::definition::{RunPoint, Study, StudyContact};
use super::placement::run_scenario;
use super::results::{write_atomically, write_results_csv, RunOutcome};
use super::table_cache::{cache_path, ensure_table, fnv1a, table_plan};
use crate::StudyError;

/// The software that writes the checkpoints: a checkpoint of another version is not resumed.
pub const SOFTWARE_VERSION: &str = concat!("railmodal ", env!("CARGO_PKG_VERSION"));

/// The checkpoint's file name in `--out`.
pub const CHECKPOINT: &str = "checkpoint.rmlog";

/// How to run a study.
#[derive(Clone, Debug, Default)]
pub struct StudyOptions {
    /// The output folder.
    pub out: PathBuf,
    /// Continue from the checkpoint in `out`.
    pub resume: bool,
    /// Worker threads [default: rayon's, all cores].
    pub threads: Option<usize>,
    /// Run only this shard's runs.
    pub shard: Option<ShardSpec>,
    /// A progress bar (runs done, ETA) on stderr, the bars of the contact tables it builds,
    /// and notes on the tables.
    pub progress: bool,
    /// Polled before each run, by each run at its output samples and by the table sweeps
    /// before each case: once cancelled, the study keeps its finished runs in the checkpoint
    /// and returns [`StudyError::Interrupted`].
    pub cancel: CancellationToken,
}

/// The checkpoint's header: what the runs are.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CheckpointHeader {
    /// [`SOFTWARE_VERSION`].
    pub software: String,
    /// FNV-1a of everything that determines the runs: the base scenario, the grid, the run
    /// window, the table plan, whether histories are kept.
    pub study_hash: u64,
    /// (I, N) of a shard.
    pub shard: Option<(u32, u32)>,
    /// Every run of the study (not only the shard's), in order.
    pub points: Vec<RunPoint>,
    /// Whether the study wants plots.
    pub plots: bool,
}

/// One finished run (a checkpoint record).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// The run's index (0-based).
    pub index: usize,
    /// Its outcome.
    pub outcome: RunOutcome,
}

/// What [`run_study`] did.
#[derive(Clone, Debug)]
pub struct StudyReport {
    /// The runs of this study (or shard).
    pub runs: usize,
    /// Runs computed now.
    pub computed: usize,
    /// Runs taken from the checkpoint.
    pub resumed: usize,
    /// Runs that did not finish (failed or diverged).
    pub not_finished: usize,
    /// Wall time of this invocation (s).
    pub wall_time_s: f64,
    /// Threads the runs used.
    pub threads: usize,
}

/// Run `study` into `options.out`.
pub fn run_study(study: &Study, options: &StudyOptions) -> Result<StudyReport, StudyError> {
    let start = Instant::now();
    let points = study.points()?;
    check_runs(study, &points)?;
    let out = &options.out;
    std::fs::create_dir_all(out).map_err(|e| StudyError::io("creating", out, e))?;
    let _lock = OutputLock::acquire(&out.join("results.csv"), "railmodal study")?;
    let header = CheckpointHeader {
        software: SOFTWARE_VERSION.into(),
        study_hash: study_hash(study, &points),
        shard: options.shard.map(|s| (s.index(), s.count())),
        points: points.clone(),
        plots: study.file.output.plots,
    };
    let (mut log, mut done) = open_checkpoint(&out.join(CHECKPOINT), &header, options.resume)?;
    let owned: Vec<usize> = (0..points.len())
        .filter(|&i| options.shard.is_none_or(|s| s.owns_angle(i)))
        .collect();
    let todo: Vec<usize> = owned
        .iter()
        .copied()
        .filter(|i| !done.contains_key(i))
        .collect();
    let resumed = owned.len() - todo.len();
    let tables = build_tables(study, &points, &todo, out, options)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.threads.unwrap_or(0))
        .build()
        .map_err(|e| StudyError::Mismatch(format!("cannot start the worker threads: {e}")))?;
    let threads = pool.current_num_threads();
    let bar = TerminalProgress::count(options.progress);
    bar.start(owned.len() as u64, resumed as u64, "runs");
    let log_error: Mutex<Option<StudyError>> = Mutex::new(None);
    let finished: Mutex<Vec<RunRecord>> = Mutex::new(Vec::new());
    let log_mutex = Mutex::new(&mut log);
    pool.install(|| {
        todo.par_iter().with_max_len(1).for_each(|&i| {
            if options.cancel.is_cancelled() || lock(&log_error).is_some() {
                return;
            }
            let table = tables.get(&i);
            let Some(outcome) = run_one(study, &points[i], i, table, out, &options.cancel) else {
                return;
            };
            let record = RunRecord { index: i, outcome };
            if let Err(e) = lock(&log_mutex).append(&record) {
                lock(&log_error).get_or_insert(e.into());
                return;
            }
            lock(&finished).push(record);
            bar.advance(1);
        })
    });
    bar.finish();
    if let Some(e) = log_error.into_inner().unwrap_or_else(|e| e.into_inner()) {
        return Err(e);
    }
    let computed = lock(&finished).len();
    for r in finished.into_inner().unwrap_or_else(|e| e.into_inner()) {
        done.insert(r.index, r.outcome);
    }
    let runs: Vec<(usize, RunOutcome)> = done.into_iter().collect();
    let report = StudyReport {
        runs: owned.len(),
        computed,
        resumed,
        not_finished: runs.iter().filter(|(_, o)| o.status != "finished").count(),
        wall_time_s: start.elapsed().as_secs_f64(),
        threads,
    };
    let complete = runs.len() == owned.len();
    write_outputs(out, &header, &runs, &report, complete)?;
    if !complete {
        return Err(StudyError::Interrupted {
            done: runs.len(),
            total: owned.len(),
            checkpoint: out.join(CHECKPOINT),
        });
    }
    Ok(report)
}

/// Lock a mutex, recovering it from a panicked holder (the data are records, still valid).
fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// Check every run's scenario before any work, so that a bad combination of grid values is
/// reported at once, naming the run and the key.
fn check_runs(study: &Study, points: &[RunPoint]) -> Result<(), StudyError> {
    for (i, p) in points.iter().enumerate() {
        let checked =
            run_scenario(&study.base, p, &study.file.run, None, false).and_then(|(mut s, _)| {
                if p.contact == StudyContact::Built {
                    s.contact.model = ContactModel::Hertz;
                }
                s.validate()?;
                Vehicle::new(&s.vehicle).map(|_| ())
            });
        if let Err(e) = checked {
            return Err(StudyError::Invalid {
                path: study.path.clone(),
                key: format!("run {} ({})", i + 1, describe(p)),
                detail: e.to_string(),
            });
        }
    }
    Ok(())
}

/// A run's grid values in words, for messages.
pub fn describe(p: &RunPoint) -> String {
    let flat = match (p.flat_length_m, p.flat_depth_m) {
        (Some(l), Some(d)) => format!("{} flat {l} m x {d} m", p.flat_kind),
        _ => "no flat".into(),
    };
    let phase = p
        .strike_phase
        .map(|f| format!(", strike phase {f}"))
        .unwrap_or_default();
    format!(
        "{} km/h, {flat}{phase}, R {} m, {}, {} contact, {} model",
        p.speed_kmh, p.wheel_radius_m, p.vehicle, p.contact, p.model
    )
}

/// The hash of everything that determines the study's runs.
fn study_hash(study: &Study, points: &[RunPoint]) -> u64 {
    let f = &study.file;
    fnv1a(&tables::codec::encode_value(&(
        &study.base,
        points,
        &f.run,
        &f.tables.angles_deg,
        &f.tables.loads_n,
        f.output.keep_histories,
    )))
}

/// Open (or create) the checkpoint; the finished runs it holds.
fn open_checkpoint(
    path: &Path,
    header: &CheckpointHeader,
    resume: bool,
) -> Result<(RecordLog, BTreeMap<usize, RunOutcome>), StudyError> {
    if !path.exists() {
        return Ok((RecordLog::create(path, header)?, BTreeMap::new()));
    }
    let (old, records, _tail): (CheckpointHeader, Vec<RunRecord>, _) = RecordLog::read(path)?;
    if !resume {
        return Err(StudyError::Mismatch(format!(
            "{} holds a study's checkpoint ({} runs finished): give --resume to continue it, \
             or choose another --out",
            path.display(),
            records.len()
        )));
    }
    if old != *header {
        let what = if old.software != header.software {
            format!("written by {}, this is {}", old.software, header.software)
        } else if old.shard != header.shard {
            format!("of shard {:?}, this is shard {:?}", old.shard, header.shard)
        } else {
            "of another study (another base scenario, grid, run window or table plan)".into()
        };
        return Err(StudyError::Mismatch(format!(
            "cannot resume from {}: it is {what}; use another --out for this study",
            path.display()
        )));
    }
    let done = records.into_iter().map(|r| (r.index, r.outcome)).collect();
    Ok((RecordLog::open_append(path)?, done))
}

/// The table of every run to do with `contact = "table"`: its path, or why it could not be
/// built (that run then fails; the others go on).
fn build_tables(
    study: &Study,
    points: &[RunPoint],
    todo: &[usize],
    out: &Path,
    options: &StudyOptions,
) -> Result<HashMap<usize, Result<PathBuf, String>>, StudyError> {
    let dir = study
        .file
        .tables
        .dir
        .clone()
        .unwrap_or_else(|| out.join("tables"));
    let mut built: HashMap<PathBuf, Result<(), String>> = HashMap::new();
    let mut tables = HashMap::new();
    for &i in todo {
        let p = &points[i];
        if p.contact != StudyContact::Built {
            continue;
        }
        let plan = match table_plan(&study.base, p, &study.file.tables) {
            Ok(plan) => plan,
            Err(e) => {
                tables.insert(i, Err(format!("contact-precompute refused the table: {e}")));
                continue;
            }
        };
        let path = cache_path(&dir, &plan);
        let status = built.entry(path.clone()).or_insert_with(|| {
            if options.progress && !path.exists() {
                sim_core::io::cli::note(&format!(
                    "railmodal study: building the contact table of {} ({} cases) into {}",
                    describe(p),
                    plan.case_count(),
                    path.display()
                ));
            }
            let progress = SweepBar::observer(options.progress);
            ensure_table(&plan, &path, options.threads, &progress, &options.cancel)
                .map_err(|e| format!("building its contact table failed: {e}"))
        });
        if options.cancel.is_cancelled() {
            return Err(StudyError::Interrupted {
                done: 0,
                total: todo.len(),
                checkpoint: out.join(CHECKPOINT),
            });
        }
        tables.insert(i, status.clone().map(|()| path));
    }
    Ok(tables)
}

/// Run `p` (run `index`); None if it was interrupted (it is then not recorded).
fn run_one(
    study: &Study,
    p: &RunPoint,
    index: usize,
    table: Option<&Result<PathBuf, String>>,
    out: &Path,
    cancel: &CancellationToken,
) -> Option<RunOutcome> {
    let start = Instant::now();
    let table = match table {
        Some(Ok(path)) => Some(path.as_path()),
        Some(Err(message)) => return Some(RunOutcome::failed(None, message.clone())),
        None => None,
    };
    let keep = study.file.output.keep_histories;
    let plots = keep && study.base.output.plots;
    let (scenario, placement) = match run_scenario(&study.base, p, &study.file.run, table, plots) {
        Ok(x) => x,
        Err(e) => return Some(RunOutcome::failed(None, e.to_string())),
    };
    let result = if keep {
        let options = RunOptions {
            out: run_folder(out, index),
            progress: Observer::none(),
            cancel: cancel.clone(),
        };
        run_to_folder(&scenario, &options)
    } else {
        run_in_memory(&scenario, &Observer::none(), cancel)
    };
    let wall = start.elapsed().as_secs_f64();
    match result {
        Ok(r) if r.summary.status == "interrupted" => None,
        Ok(r) => Some(RunOutcome::from_summary(placement, &r.summary, wall)),
        Err(SimError::Interrupted { .. }) => None,
        Err(e @ SimError::Diverged { .. }) => {
            let mut o = RunOutcome::failed(Some(placement), e.to_string());
            o.status = "diverged".into();
            o.wall_time_s = wall;
            Some(o)
        }
        Err(e) => Some(RunOutcome::failed(Some(placement), e.to_string())),
    }
}

/// `DIR/runs/run-NNNN` of run `index` (1-based in the name, as in `results.csv`).
pub fn run_folder(out: &Path, index: usize) -> PathBuf {
    out.join("runs").join(format!("run-{:04}", index + 1))
}

/// The most wheels of the study's vehicles (the per-wheel columns of `results.csv`).
fn max_wheels(points: &[RunPoint]) -> usize {
    points
        .iter()
        .map(|p| match p.vehicle {
            VehicleKind::Car => 8,
            VehicleKind::Bogie => 4,
            VehicleKind::Wheelset => 2,
        })
        .max()
        .unwrap_or(2)
}

/// `summary.json` of a study.
#[derive(Debug, Serialize)]
struct StudySummary<'a> {
    software: &'a str,
    status: &'a str,
    shard: Option<(u32, u32)>,
    runs: usize,
    runs_done: usize,
    runs_finished: usize,
    runs_failed: usize,
    runs_diverged: usize,
    computed_now: Option<usize>,
    resumed: Option<usize>,
    threads: Option<usize>,
    wall_time_s: Option<f64>,
    run_wall_time_s: f64,
    runs_per_second: Option<f64>,
    failures: Vec<Failure<'a>>,
}

/// A run that did not finish, in `summary.json`.
#[derive(Debug, Serialize)]
struct Failure<'a> {
    run: usize,
    status: &'a str,
    message: &'a str,
}

/// Write `results.csv`, `summary.json` and (for a whole, complete study) the plots.
fn write_outputs(
    out: &Path,
    header: &CheckpointHeader,
    runs: &[(usize, RunOutcome)],
    report: &StudyReport,
    complete: bool,
) -> Result<(), StudyError> {
    write_results_csv(
        &out.join("results.csv"),
        &header.points,
        runs,
        max_wheels(&header.points),
    )?;
    let count = |s: &str| runs.iter().filter(|(_, o)| o.status == s).count();
    let summary = StudySummary {
        software: &header.software,
        status: if complete { "finished" } else { "interrupted" },
        shard: header.shard,
        runs: report.runs,
        runs_done: runs.len(),
        runs_finished: count("finished"),
        runs_failed: count("failed"),
        runs_diverged: count("diverged"),
        computed_now: Some(report.computed),
        resumed: Some(report.resumed),
        threads: Some(report.threads),
        wall_time_s: Some(report.wall_time_s),
        run_wall_time_s: runs.iter().map(|(_, o)| o.wall_time_s).sum(),
        runs_per_second: (report.computed > 0).then(|| report.computed as f64 / report.wall_time_s),
        failures: failures(runs),
    };
    write_summary(out, &summary)?;
    if complete && header.plots && header.shard.is_none() {
        super::plots::write_study_plots(&out.join("plots"), &header.points, runs)?;
    }
    Ok(())
}

fn failures(runs: &[(usize, RunOutcome)]) -> Vec<Failure<'_>> {
    runs.iter()
        .filter(|(_, o)| o.status != "finished")
        .map(|(i, o)| Failure {
            run: i + 1,
            status: &o.status,
            message: o.message.as_deref().unwrap_or(""),
        })
        .collect()
}

fn write_summary(out: &Path, summary: &StudySummary) -> Result<(), StudyError> {
    let path = out.join("summary.json");
    let mut text = serde_json::to_string_pretty(summary)
        .map_err(|e| StudyError::io("writing", &path, std::io::Error::other(e)))?;
    text.push('\n');
    write_atomically(&path, text.as_bytes())
}

/// Merge the shards' folders `parts` into `out`: check they are the N shards of one study,
/// each finished, then write `results.csv`, `summary.json` and the plots of the whole study.
/// Returns the number of runs.
pub fn merge_parts(parts: &[PathBuf], out: &Path) -> Result<usize, StudyError> {
    let mismatch = StudyError::Mismatch;
    let mut first: Option<(PathBuf, CheckpointHeader)> = None;
    let mut shards: BTreeMap<u32, PathBuf> = BTreeMap::new();
    let mut runs: BTreeMap<usize, RunOutcome> = BTreeMap::new();
    for part in parts {
        let path = part.join(CHECKPOINT);
        let (h, records, _): (CheckpointHeader, Vec<RunRecord>, _) = RecordLog::read(&path)?;
        let Some((i, n)) = h.shard else {
            return Err(mismatch(format!(
                "{} is an unsharded study, not a part (its results.csv is already whole)",
                part.display()
            )));
        };
        if let Some((f, h0)) = &first {
            let same = h0.software == h.software
                && h0.study_hash == h.study_hash
                && h0.points == h.points
                && h0.shard.map(|s| s.1) == Some(n);
            if !same {
                return Err(mismatch(format!(
                    "{} and {} are not parts of one study (another study, software version \
                     or shard count)",
                    f.display(),
                    part.display()
                )));
            }
        }
        if let Some(other) = shards.insert(i, part.clone()) {
            return Err(mismatch(format!(
                "shard {i}/{n} given twice: {} and {}",
                other.display(),
                part.display()
            )));
        }
        let owned = (0..h.points.len())
            .filter(|k| *k % n as usize == (i - 1) as usize)
            .count();
        if records.len() != owned {
            return Err(mismatch(format!(
                "{} (shard {i}/{n}) has {} of its {owned} runs: it has not finished; run it \
                 again with --resume",
                part.display(),
                records.len()
            )));
        }
        for r in records {
            runs.insert(r.index, r.outcome);
        }
        first.get_or_insert((part.clone(), h));
    }
    let Some((_, header)) = first else {
        return Err(mismatch("no parts given".into()));
    };
    let n = header.shard.map_or(1, |s| s.1);
    if let Some(missing) = (1..=n).find(|i| !shards.contains_key(i)) {
        return Err(mismatch(format!(
            "shard {missing}/{n} is missing: give all {n} parts"
        )));
    }
    std::fs::create_dir_all(out).map_err(|e| StudyError::io("creating", out, e))?;
    let _lock = OutputLock::acquire(&out.join("results.csv"), "railmodal study-merge")?;
    let runs: Vec<(usize, RunOutcome)> = runs.into_iter().collect();
    let whole = CheckpointHeader {
        shard: None,
        ..header
    };
    write_results_csv(
        &out.join("results.csv"),
        &whole.points,
        &runs,
        max_wheels(&whole.points),
    )?;
    let count = |s: &str| runs.iter().filter(|(_, o)| o.status == s).count();
    let summary = StudySummary {
        software: &whole.software,
        status: "finished",
        shard: None,
        runs: runs.len(),
        runs_done: runs.len(),
        runs_finished: count("finished"),
        runs_failed: count("failed"),
        runs_diverged: count("diverged"),
        computed_now: None,
        resumed: None,
        threads: None,
        wall_time_s: None,
        run_wall_time_s: runs.iter().map(|(_, o)| o.wall_time_s).sum(),
        runs_per_second: None,
        failures: failures(&runs),
    };
    write_summary(out, &summary)?;
    if whole.plots {
        super::plots::write_study_plots(&out.join("plots"), &whole.points, &runs)?;
    }
    Ok(runs.len())
}
