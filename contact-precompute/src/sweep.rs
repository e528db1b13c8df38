//! The angle x load sweep: cases in parallel (rayon), a progress bar, a checkpoint that makes
//! an interrupted sweep resumable, and the assembly of the finished cases into a table.
//!
//! Determinism: every case is solved on its own (same inputs, a single-threaded solver), and
//! the table is assembled in case order, so the bytes do not depend on the thread count, on
//! the order cases finished in, or on how often the sweep was interrupted and resumed.
//!
//! The checkpoint `OUT.partial` is a [`RecordLog`]: a header record holding the full
//! [`SweepPlan`] and software version, then one record per finished case, flushed as it is
//! written. `--resume` reads it back, checks that it belongs to the same plan, and solves
//! only the missing cases.
//!
//! A sharded sweep (`--shard I/N`, [`crate::shard`]) runs the same loop over the cases of its
//! shard only, with the shard in the checkpoint header, and writes a part file instead of a
//! table; `merge` assembles the parts with [`assemble_table`], as [`run_sweep`] does.

use crate::case::{CasePrior, CaseSettings, ContactModel};
use crate::error::ContactError;
use crate::fit::fit_power_law;
use crate::lock::{checkpoint_path, OutputLock};
use crate::mesh::BoundingBox;
use crate::problem::ContactSolver;
use crate::progress::note;
use crate::shard_spec::ShardSpec;
use crate::solver::{CgSettings, CgSolver, QpSettings, QpSolver};
use railmodal_numeric::{CancellationToken, Observer};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;
use tables::codec::{RecordLog, TailStatus};
use tables::{
    AngleFit, CaseResult, ContactTable, Geometry, RigidDropCurve, SolverKind, SolverRecord,
    TableHeader,
};

/// The software version written into tables and checkpoints.
pub const SOFTWARE_VERSION: &str = concat!("contact-precompute ", env!("CARGO_PKG_VERSION"));

/// Which solver, with its settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolverSpec {
    /// The solver.
    pub kind: SolverKind,
    /// clarabel settings (used by `qp`).
    pub qp: QpSettings,
    /// CG settings (used by `cg`).
    pub cg: CgSettings,
}

impl SolverSpec {
    /// The solver of a configuration (`[solver]`, default cg), checked.
    pub fn from_config(config: &crate::config::SweepConfig) -> Result<Self, ContactError> {
        let spec = SolverSpec {
            kind: config.solver.kind.unwrap_or(SolverKind::Cg),
            qp: config.solver.qp.clone(),
            cg: config.solver.cg.clone(),
        };
        spec.validate()?;
        Ok(spec)
    }

    /// Check both solvers' settings (both are part of the plan) before any work.
    pub fn validate(&self) -> Result<(), ContactError> {
        self.qp.validate()?;
        self.cg.validate()
    }

    /// Build the solver.
    pub fn build(&self) -> Result<Box<dyn ContactSolver>, ContactError> {
        match self.kind {
            SolverKind::Qp => Ok(Box::new(QpSolver {
                settings: self.qp.clone(),
            })),
            SolverKind::Cg => Ok(Box::new(CgSolver {
                settings: self.cg.clone(),
            })),
        }
    }
}

/// Everything that determines a table: geometry, grid, case settings and solver.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepPlan {
    /// Wheel, rail and materials.
    pub geometry: Geometry,
    /// Wheel angles (rad), strictly increasing.
    pub angles_rad: Vec<f64>,
    /// Loads (N), strictly increasing.
    pub loads_n: Vec<f64>,
    /// Adaptive box and mesh rule.
    pub case: CaseSettings,
    /// Solver.
    pub solver: SolverSpec,
}

impl SweepPlan {
    /// The plan of a configuration (a `--config` file, a preset, with the flags applied): its
    /// settings checked first, so that a file's mistakes are reported whatever else is
    /// missing; the angles and loads must be given.
    pub fn from_config(config: &crate::config::SweepConfig) -> Result<Self, ContactError> {
        let solver = SolverSpec::from_config(config)?;
        config.case.validate()?;
        let geometry = config.geometry.resolve()?;
        let angles = config.sweep.angles_deg.as_deref().ok_or_else(|| {
            ContactError::invalid(
                "--angles-deg",
                "no angles given (flag or [sweep] angles_deg)",
            )
        })?;
        let loads = config.sweep.loads_n.clone().ok_or_else(|| {
            ContactError::invalid("--loads-n", "no loads given (flag or [sweep] loads_n)")
        })?;
        Ok(SweepPlan {
            geometry,
            angles_rad: crate::config::parse_angles_deg(angles)?,
            loads_n: loads,
            case: config.case.clone(),
            solver,
        })
    }

    /// Number of cases.
    pub fn case_count(&self) -> usize {
        self.angles_rad.len() * self.loads_n.len()
    }

    /// Check the plan before any work: every setting, the grid, the loads against the
    /// geometry ([`ContactModel::check_load`]), so that nothing computed is lost to a check
    /// that could have been made at the start.
    pub fn validate(&self) -> Result<ContactModel, ContactError> {
        self.case.validate()?;
        self.solver.validate()?;
        crate::config::check_loads(&self.loads_n)?;
        if self.loads_n.len() < 2 {
            return Err(ContactError::invalid(
                "--loads-n",
                "one load; the per-angle fit F = k delta^gamma needs at least 2",
            ));
        }
        if self.angles_rad.is_empty() || self.angles_rad.windows(2).any(|w| !(w[1] > w[0])) {
            return Err(ContactError::invalid(
                "--angles-deg",
                "angles must be given and strictly increasing",
            ));
        }
        let (first, last) = (
            self.angles_rad[0],
            self.angles_rad[self.angles_rad.len() - 1],
        );
        if !(first > -std::f64::consts::PI && last <= std::f64::consts::PI) {
            return Err(ContactError::invalid(
                "--angles-deg",
                format!(
                    "angles span [{}, {}] deg; a table's angles must lie in (-180, 180] deg",
                    first.to_degrees(),
                    last.to_degrees()
                ),
            ));
        }
        let cases = self.angles_rad.len().saturating_mul(self.loads_n.len());
        if cases > MAX_CASES {
            return Err(ContactError::invalid(
                "--angles-deg / --loads-n",
                format!(
                    "{} angles x {} loads = {cases} cases; a sweep has at most {MAX_CASES} (split \
                     it into several tables)",
                    self.angles_rad.len(),
                    self.loads_n.len()
                ),
            ));
        }
        self.solver.build()?;
        let model = ContactModel::new(&self.geometry)?;
        model.check_load(self.loads_n[self.loads_n.len() - 1])?;
        Ok(model)
    }
}

/// Most cases of one sweep (each holds about 150 bytes in memory while the sweep runs).
pub const MAX_CASES: usize = 4_000_000;

/// Most worker threads (`--threads`).
pub const MAX_THREADS: usize = 1024;

/// At most this long between two fsyncs of the checkpoint: a power cut (or a crash of the
/// machine) loses at most the cases of the last second. A killed process loses nothing that
/// was appended: each record is handed to the operating system as it is written.
pub const CHECKPOINT_SYNC_INTERVAL: std::time::Duration = std::time::Duration::from_secs(1);

impl SweepOptions {
    /// Check the output path and the thread count before any work: `out` must not be a
    /// directory, its folder must exist, and `threads` may be 0 (all cores) to
    /// [`MAX_THREADS`].
    pub fn validate(&self) -> Result<(), ContactError> {
        check_output_path(&self.out)?;
        if let Some(n) = self.threads.filter(|&n| n > MAX_THREADS) {
            return Err(ContactError::invalid(
                "--threads",
                format!("{n}; allowed 0 (all cores) to {MAX_THREADS}"),
            ));
        }
        Ok(())
    }
}

/// `out` names a file that can be written: not a directory, in a folder that exists.
pub fn check_output_path(out: &Path) -> Result<(), ContactError> {
    if out.as_os_str().is_empty() {
        return Err(ContactError::invalid("--out", "empty; give a file name"));
    }
    if out.is_dir() {
        return Err(ContactError::invalid(
            "--out",
            format!(
                "{} is a directory; give a file name, e.g. {}",
                out.display(),
                out.join("table.rmct").display()
            ),
        ));
    }
    let dir = match out.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(ContactError::invalid(
            "--out",
            format!(
                "the folder {} of {} does not exist; create it first",
                dir.display(),
                out.display()
            ),
        ));
    }
    Ok(())
}

/// Whether a sweep stopped by `e` while solving its cases can be continued with `--resume`:
/// an interruption, a failing file operation (disk full, a lost mount) or a checkpoint that
/// does not fit can; a case that fails with these settings (the solver, or a box that does
/// not settle) would fail again, since every case is deterministic.
pub(crate) fn resumable(e: &ContactError) -> bool {
    !matches!(
        e,
        ContactError::SolverFailed { .. }
            | ContactError::GridTooLarge { .. }
            | ContactError::BoxDidNotSettle { .. }
    )
}

/// After a case failure that resuming would repeat, remove the checkpoint of `out` (it can
/// never finish) and say so in the error.
pub(crate) fn give_up(e: ContactError, out: &Path) -> ContactError {
    if resumable(&e) {
        return e;
    }
    abandon(e, out)
}

/// Remove the checkpoint of `out`, which can never finish, and say so in the error.
fn abandon(e: ContactError, out: &Path) -> ContactError {
    let checkpoint = checkpoint_path(out);
    if std::fs::remove_file(&checkpoint).is_ok() {
        return ContactError::Abandoned {
            error: Box::new(e),
            checkpoint,
        };
    }
    e
}

/// How to run a sweep.
#[derive(Clone, Debug, Default)]
pub struct SweepOptions {
    /// The table to write (for a shard, [`crate::shard::run_shard_sweep`], the part file).
    pub out: PathBuf,
    /// Continue from the checkpoint `OUT.partial` if there is one.
    pub resume: bool,
    /// Worker threads; default (and 0): rayon's, all cores.
    pub threads: Option<usize>,
    /// Told the sweep's progress in cases (started with the cases to solve, those resumed and
    /// the label `"sweep"` or `"shard I/N"`); default none. The command line's bar is
    /// [`crate::progress::SweepBar`].
    pub progress: Observer,
    /// Polled before each case: once cancelled, the sweep starts no new case, finishes the
    /// ones in flight, keeps the checkpoint and returns [`ContactError::Interrupted`].
    pub cancel: CancellationToken,
    /// Stop (as if interrupted) once this many cases have been solved in this run: for
    /// testing resumption. Default none.
    pub stop_after: Option<usize>,
}

/// What a finished sweep did.
#[derive(Clone, Debug)]
pub struct SweepSummary {
    /// The table.
    pub table: ContactTable,
    /// Cases solved in this run.
    pub solved: usize,
    /// Cases taken from the checkpoint.
    pub resumed: usize,
    /// Solves of the cases solved in this run (locating, enlargements, re-meshes, final).
    pub solves: SolveCount,
}

/// How many solves the cases of a run took: each case is one final solve, plus one per
/// enlargement of its box or re-mesh (and the locating solve of a case without a prior).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SolveCount {
    /// Cases counted.
    pub cases: usize,
    /// Solves in all.
    pub total: usize,
    /// Most solves of one case.
    pub max: u32,
}

impl SolveCount {
    /// Count one case that took `solves` solves.
    pub fn add(&mut self, solves: u32) {
        self.cases += 1;
        self.total += solves as usize;
        self.max = self.max.max(solves);
    }

    /// Mean solves per case (0 with no case).
    pub fn mean(&self) -> f64 {
        self.total as f64 / self.cases.max(1) as f64
    }
}

impl std::fmt::Display for SolveCount {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:.2} solves a case, at most {}", self.mean(), self.max)
    }
}

/// The header record of a checkpoint, and of a shard part file.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CheckpointHeader {
    /// The software that wrote it ([`SOFTWARE_VERSION`]).
    pub software_version: String,
    /// The sweep.
    pub plan: SweepPlan,
    /// The shard this checkpoint or part belongs to; `None` for an unsharded sweep.
    pub shard: Option<ShardSpec>,
}

/// One finished case: its index in the plan (angle-major) and its results.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CaseRecord {
    /// The case's index, `angle index * loads + load index`.
    pub index: u64,
    /// Its results.
    pub result: CaseResult,
}

/// Decode the bytes of a checkpoint or part file and check it as `--resume` and `merge` do
/// before using it: a valid plan, and every record a case of the plan with results in their
/// physical ranges. `path` names the file in errors. Never panics, whatever the bytes.
pub fn decode_checkpoint(
    bytes: &[u8],
    path: &Path,
) -> Result<(CheckpointHeader, Vec<CaseRecord>, TailStatus), ContactError> {
    let (header, records, tail): (CheckpointHeader, Vec<CaseRecord>, TailStatus) =
        RecordLog::decode(bytes)?;
    header.plan.validate()?;
    check_records(path, &header.plan, &records)?;
    Ok((header, records, tail))
}

/// Run the sweep and write the table to `options.out`.
///
/// Everything is checked first ([`SweepPlan::validate`], [`SweepOptions::validate`]); then
/// the output's lock is taken ([`OutputLock`]), so a second sweep or merge to the same file
/// stops at once. A case that fails with these settings removes the checkpoint, which could
/// never finish ([`ContactError::Abandoned`]).
pub fn run_sweep(plan: &SweepPlan, options: &SweepOptions) -> Result<SweepSummary, ContactError> {
    plan.validate()?;
    options.validate()?;
    let _lock = OutputLock::acquire(&options.out, "sweep")?;
    let out = &options.out;
    let done = solve_cases(plan, options, None).map_err(|e| give_up(e, out))?;
    let results: Vec<CaseResult> = done
        .results
        .into_iter()
        .map(|r| r.expect("every case solved"))
        .collect();
    // Every case is solved: a failing fit would fail again on every resume.
    let table = assemble_table(plan, &done.model, done.solver.as_ref(), results)
        .map_err(|e| abandon(e, out))?;
    tables::write_file(&options.out, &table)?;
    let _ = std::fs::remove_file(checkpoint_path(&options.out));
    Ok(SweepSummary {
        table,
        solved: done.solved,
        resumed: done.resumed,
        solves: done.solves,
    })
}

/// The cases of a sweep, or of one shard of it, all solved.
pub(crate) struct SolvedCases {
    /// The contact model of the plan's geometry.
    pub(crate) model: ContactModel,
    /// The plan's solver.
    pub(crate) solver: Box<dyn ContactSolver>,
    /// One slot per case of the plan (angle-major); `Some` for every case of the shard.
    pub(crate) results: Vec<Option<CaseResult>>,
    /// Cases solved in this run.
    pub(crate) solved: usize,
    /// Cases taken from the checkpoint.
    pub(crate) resumed: usize,
    /// Solves of the cases solved in this run.
    pub(crate) solves: SolveCount,
}

/// Solve the cases of `shard` (all cases if `None`) that the checkpoint `OUT.partial` does
/// not hold yet, appending each to the checkpoint as it finishes. The checkpoint is left in
/// place: the caller removes it once the table or part file is written.
pub(crate) fn solve_cases(
    plan: &SweepPlan,
    options: &SweepOptions,
    shard: Option<ShardSpec>,
) -> Result<SolvedCases, ContactError> {
    let model = plan.validate()?;
    let solver = plan.solver.build()?;
    if let Some(shard) = shard {
        shard.check_angles(plan.angles_rad.len())?;
    }
    let nl = plan.loads_n.len();
    let in_shard = |index: usize| shard.is_none_or(|s| s.owns_angle(index / nl));
    let (mut log, done) = open_checkpoint(plan, options, shard)?;
    let mut results: Vec<Option<CaseResult>> = vec![None; plan.case_count()];
    for record in done {
        let index = record.index as usize;
        if let Some(slot) = results.get_mut(index).filter(|_| in_shard(index)) {
            *slot = Some(record.result);
        }
    }
    let resumed = results.iter().filter(|r| r.is_some()).count();
    let todo = (0..results.len())
        .filter(|&i| results[i].is_none() && in_shard(i))
        .count();
    let total = resumed + todo;
    let label = match shard {
        Some(s) => format!("shard {s}"),
        None => "sweep".to_string(),
    };
    let progress = &options.progress;
    progress.start(todo as u64, resumed as u64, &label);
    let log_mutex = Mutex::new((&mut log, Instant::now()));
    let solve_count = Mutex::new(SolveCount::default());
    let started = AtomicUsize::new(0);
    let finished = AtomicUsize::new(0);
    let interrupted = || {
        options.cancel.is_cancelled()
            || options
                .stop_after
                .is_some_and(|n| started.fetch_add(1, Ordering::Relaxed) >= n)
    };
    let stop = || ContactError::Interrupted {
        done: resumed + finished.load(Ordering::Relaxed),
        total,
        checkpoint: checkpoint_path(&options.out),
    };
    // Angles in parallel; the loads of one angle in increasing order, each case started
    // from the approach predicted by the finished lower loads of that angle. The prediction
    // uses only stored results, so a resumed sweep computes exactly what an uninterrupted one
    // would have.
    let solve_all = |results: &mut [Option<CaseResult>]| {
        results
            .par_chunks_mut(nl)
            .enumerate()
            .filter(|(i, _)| shard.is_none_or(|s| s.owns_angle(*i)))
            .try_for_each(|(i, row)| {
                for j in 0..nl {
                    if row[j].is_some() {
                        continue;
                    }
                    if interrupted() {
                        return Err(stop());
                    }
                    let load = plan.loads_n[j];
                    let prior = case_prior(&plan.loads_n[..j], &row[..j], load);
                    let case = model.solve_case_from(
                        solver.as_ref(),
                        &plan.case,
                        plan.angles_rad[i],
                        load,
                        prior.as_ref(),
                    )?;
                    let record = CaseRecord {
                        index: (i * nl + j) as u64,
                        result: case.result,
                    };
                    {
                        let mut guard = log_mutex.lock().unwrap_or_else(|p| p.into_inner());
                        let (log, synced) = &mut *guard;
                        log.append(&record)?;
                        if synced.elapsed() >= CHECKPOINT_SYNC_INTERVAL {
                            log.sync()?;
                            *synced = Instant::now();
                        }
                    }
                    finished.fetch_add(1, Ordering::Relaxed);
                    solve_count
                        .lock()
                        .unwrap_or_else(|p| p.into_inner())
                        .add(case.solves);
                    progress.advance(1);
                    row[j] = Some(case.result);
                }
                Ok(())
            })
    };
    let outcome = match options.threads {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| ContactError::invalid("--threads", e.to_string()))?
            .install(|| solve_all(&mut results)),
        None => solve_all(&mut results),
    };
    progress.finish();
    // Whatever happened, what was appended goes to the disk now.
    let _ = log.sync();
    match outcome {
        // Report the count after the cases in flight have finished.
        Err(ContactError::Interrupted { .. }) => return Err(stop()),
        other => other?,
    }
    let solved_count = finished.load(Ordering::Relaxed);
    drop(log);
    let solves = solve_count.into_inner().unwrap_or_else(|p| p.into_inner());
    Ok(SolvedCases {
        model,
        solver,
        results,
        solved: solved_count,
        resumed,
        solves,
    })
}

fn open_checkpoint(
    plan: &SweepPlan,
    options: &SweepOptions,
    shard: Option<ShardSpec>,
) -> Result<(RecordLog, Vec<CaseRecord>), ContactError> {
    let path = checkpoint_path(&options.out);
    let header = CheckpointHeader {
        software_version: SOFTWARE_VERSION.to_string(),
        plan: plan.clone(),
        shard,
    };
    if !path.exists() {
        return Ok((RecordLog::create(&path, &header)?, Vec::new()));
    }
    if path.is_dir() {
        return Err(ContactError::invalid(
            "--out",
            format!(
                "{} (the checkpoint of {}) is a directory; remove it or choose another --out",
                path.display(),
                options.out.display()
            ),
        ));
    }
    if !options.resume {
        return Err(ContactError::invalid(
            "--out",
            format!(
                "a checkpoint of an interrupted sweep exists at {}; pass --resume to continue it, or delete it to start over",
                path.display()
            ),
        ));
    }
    let (found, records, tail): (CheckpointHeader, Vec<CaseRecord>, TailStatus) =
        RecordLog::read(&path)?;
    if found.software_version != header.software_version {
        return Err(ContactError::CheckpointMismatch {
            path,
            detail: format!(
                "written by {}, this is {}",
                found.software_version, header.software_version
            ),
        });
    }
    if found.plan != header.plan {
        return Err(ContactError::CheckpointMismatch {
            path,
            detail: "geometry, grid, mesh or solver settings differ".into(),
        });
    }
    if found.shard != header.shard {
        let name = |s: Option<ShardSpec>| match s {
            Some(s) => format!("shard {s}"),
            None => "the unsharded sweep".to_string(),
        };
        return Err(ContactError::CheckpointMismatch {
            path,
            detail: format!(
                "it holds {}, this run is {}",
                name(found.shard),
                name(header.shard)
            ),
        });
    }
    check_records(&path, plan, &records)?;
    if let TailStatus::DroppedIncomplete { bytes, .. } = tail {
        note(&format!(
            "checkpoint: dropped an incomplete last record ({bytes} bytes) from the interruption"
        ));
    }
    Ok((RecordLog::open_append(&path)?, records))
}

/// Every record of a checkpoint or part file `path` is a case of `plan` whose results lie in
/// their physical ranges ([`tables::validate::validate_case`]): a damaged record whose CRC
/// happens to be valid must not size the next case's mesh (its patch does) nor go into a
/// table.
pub(crate) fn check_records(
    path: &Path,
    plan: &SweepPlan,
    records: &[CaseRecord],
) -> Result<(), ContactError> {
    let n = plan.case_count() as u64;
    for (k, record) in records.iter().enumerate() {
        let detail = if record.index >= n {
            Some(format!(
                "record {} names case {} of a plan with {n} cases",
                k + 1,
                record.index
            ))
        } else {
            let name = format!("record {} (case {})", k + 1, record.index);
            tables::validate::validate_case(&name, &record.result, &plan.geometry)
                .err()
                .map(|e| match e {
                    tables::TableError::Invalid(m) => m,
                    other => other.to_string(),
                })
        };
        if let Some(detail) = detail {
            return Err(ContactError::DamagedRecord {
                path: path.to_path_buf(),
                detail,
            });
        }
    }
    Ok(())
}

/// What the finished lower loads of one angle say about the case at `load`: the approach
/// by a power law through the last two (exponent clamped to [1, 2.5]) or with the Hertz
/// exponent 1.5 through the last one, and the last one's patch; `None` before any is done.
fn case_prior(loads: &[f64], done: &[Option<CaseResult>], load: f64) -> Option<CasePrior> {
    let mut finished = loads
        .iter()
        .zip(done)
        .rev()
        .filter_map(|(&f, r)| r.map(|r| (f, r)));
    let (f1, r1) = finished.next()?;
    let d1 = r1.elastic_approach_m;
    let gamma = match finished.next() {
        Some((f2, r2)) if r2.elastic_approach_m > 0.0 && d1 > r2.elastic_approach_m => {
            ((f1 / f2).ln() / (d1 / r2.elastic_approach_m).ln()).clamp(1.0, 2.5)
        }
        _ => 1.5,
    };
    let patch = BoundingBox {
        x: r1.patch_x_m,
        y: r1.patch_y_m,
    };
    Some(CasePrior {
        approach_m: d1 * (load / f1).powf(1.0 / gamma),
        previous_patch: Some((patch, load / f1)),
    })
}

/// Fits per angle, the fine eta curve and the header, around the finished cases.
pub fn assemble_table(
    plan: &SweepPlan,
    model: &ContactModel,
    solver: &dyn ContactSolver,
    cases: Vec<CaseResult>,
) -> Result<ContactTable, ContactError> {
    let k_hertz = model.hertz().hertz_constant()?;
    let nl = plan.loads_n.len();
    let angle_fits = plan
        .angles_rad
        .iter()
        .enumerate()
        .map(|(i, &alpha)| {
            let row = &cases[i * nl..(i + 1) * nl];
            let approach: Vec<f64> = row.iter().map(|c| c.elastic_approach_m).collect();
            let fit = fit_power_law(&approach, &plan.loads_n)?;
            let touch = model.geometry().rigid_touch(alpha);
            Ok(AngleFit {
                rigid_drop_m: touch.rigid_drop,
                rigid_contact_x_m: touch.x,
                k: fit.k,
                gamma: fit.gamma,
                k_hertz,
                fit_residual: fit.residual,
            })
        })
        .collect::<Result<Vec<_>, ContactError>>()?;
    Ok(ContactTable {
        header: TableHeader {
            software_version: SOFTWARE_VERSION.to_string(),
            geometry: plan.geometry.clone(),
            solver: SolverRecord {
                solver: solver.kind(),
                tolerance: solver.tolerance(),
                cells_across: plan.case.mesh.cells_across,
                max_aspect: plan.case.mesh.max_aspect,
                cell_size_override_m: plan.case.mesh.cell_size_m,
            },
        },
        angles_rad: plan.angles_rad.clone(),
        loads_n: plan.loads_n.clone(),
        angle_fits,
        cases,
        rigid_drop: rigid_drop_curve(model, &plan.angles_rad),
        round_wheel_hertz_constant: k_hertz,
    })
}

/// eta on a fine grid over the angle range: at most 0.01 deg apart and at least 10 samples
/// per solve step, so that linear interpolation of eta is accurate to ~1e-9 m.
fn rigid_drop_curve(model: &ContactModel, angles: &[f64]) -> RigidDropCurve {
    let (lo, hi) = (angles[0], angles[angles.len() - 1]);
    let coarse_step = if angles.len() > 1 {
        (hi - lo) / (angles.len() - 1) as f64
    } else {
        0.0
    };
    let step = 0.01f64.to_radians().min(coarse_step / 10.0).max(1e-7);
    let n = if hi > lo {
        ((hi - lo) / step).ceil() as usize
    } else {
        0
    };
    let angles_rad: Vec<f64> = (0..=n)
        .map(|k| lo + (hi - lo) * k as f64 / n.max(1) as f64)
        .collect();
    let rigid_drop_m = angles_rad
        .par_iter()
        .map(|&a| model.geometry().rigid_touch(a).rigid_drop)
        .collect();
    RigidDropCurve {
        angles_rad,
        rigid_drop_m,
    }
}
