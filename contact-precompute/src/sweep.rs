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

use crate::case::{CaseSettings, ContactModel};
use crate::error::ContactError;
use crate::fit::fit_power_law;
use crate::problem::ContactSolver;
use crate::solver::{QpSettings, QpSolver};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;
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
}

impl SolverSpec {
    /// Build the solver.
    pub fn build(&self) -> Result<Box<dyn ContactSolver>, ContactError> {
        match self.kind {
            SolverKind::Qp => Ok(Box::new(QpSolver {
                settings: self.qp.clone(),
            })),
            SolverKind::Cg => Err(ContactError::invalid(
                "--solver",
                "cg: the matrix-free CG solver is not part of this build yet; use --solver qp (clarabel)",
            )),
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
    /// Number of cases.
    pub fn case_count(&self) -> usize {
        self.angles_rad.len() * self.loads_n.len()
    }

    /// Check the plan before any work.
    pub fn validate(&self) -> Result<ContactModel, ContactError> {
        self.case.validate()?;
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
        self.solver.build()?;
        ContactModel::new(&self.geometry)
    }
}

/// How to run a sweep.
#[derive(Clone, Debug, Default)]
pub struct SweepOptions {
    /// The table to write.
    pub out: PathBuf,
    /// Continue from the checkpoint `OUT.partial` if there is one.
    pub resume: bool,
    /// Worker threads; default: rayon's (all cores).
    pub threads: Option<usize>,
    /// Show a progress bar on stderr (hidden anyway when stderr is not a terminal).
    pub progress: bool,
    /// Stop (as if interrupted) once this many cases have been solved in this run: for
    /// testing resumption. Default none.
    pub stop_after: Option<usize>,
}

/// Set by the Ctrl-C handler the CLI installs: the sweep starts no new case once it is set,
/// finishes the ones in flight, and returns [`ContactError::Interrupted`].
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// What a finished sweep did.
#[derive(Clone, Debug)]
pub struct SweepSummary {
    /// The table.
    pub table: ContactTable,
    /// Cases solved in this run.
    pub solved: usize,
    /// Cases taken from the checkpoint.
    pub resumed: usize,
}

#[derive(Serialize, Deserialize, PartialEq)]
struct CheckpointHeader {
    software_version: String,
    plan: SweepPlan,
}

#[derive(Serialize, Deserialize)]
struct CaseRecord {
    index: u64,
    result: CaseResult,
}

/// Path of the checkpoint that belongs to the table `out`.
pub fn checkpoint_path(out: &Path) -> PathBuf {
    let mut name = out.as_os_str().to_owned();
    name.push(".partial");
    PathBuf::from(name)
}

/// Run the sweep and write the table to `options.out`.
pub fn run_sweep(plan: &SweepPlan, options: &SweepOptions) -> Result<SweepSummary, ContactError> {
    let model = plan.validate()?;
    let solver = plan.solver.build()?;
    let (mut log, done) = open_checkpoint(plan, options)?;
    let mut results: Vec<Option<CaseResult>> = vec![None; plan.case_count()];
    for record in done {
        if let Some(slot) = results.get_mut(record.index as usize) {
            *slot = Some(record.result);
        }
    }
    let resumed = results.iter().filter(|r| r.is_some()).count();
    let todo: Vec<usize> = (0..results.len())
        .filter(|&i| results[i].is_none())
        .collect();
    let progress = progress_bar(todo.len() as u64, resumed as u64, options.progress);
    let nl = plan.loads_n.len();
    let log_mutex = Mutex::new(&mut log);
    let started = AtomicUsize::new(0);
    let finished = AtomicUsize::new(0);
    let interrupted = || {
        INTERRUPTED.load(Ordering::Relaxed)
            || options
                .stop_after
                .is_some_and(|n| started.fetch_add(1, Ordering::Relaxed) >= n)
    };
    let stop = || ContactError::Interrupted {
        done: resumed + finished.load(Ordering::Relaxed),
        total: plan.case_count(),
        checkpoint: checkpoint_path(&options.out),
    };
    let solve_all = || {
        todo.par_iter()
            .map(|&index| {
                if interrupted() {
                    return Err(stop());
                }
                let (alpha, load) = (plan.angles_rad[index / nl], plan.loads_n[index % nl]);
                let case = model.solve_case(solver.as_ref(), &plan.case, alpha, load)?;
                let record = CaseRecord {
                    index: index as u64,
                    result: case.result,
                };
                log_mutex
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .append(&record)?;
                finished.fetch_add(1, Ordering::Relaxed);
                progress.inc(1);
                Ok((index, case.result))
            })
            .collect::<Result<Vec<_>, ContactError>>()
    };
    let solved = match options.threads {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| ContactError::invalid("--threads", e.to_string()))?
            .install(solve_all),
        None => solve_all(),
    };
    progress.finish_and_clear();
    let solved = match solved {
        // Report the count after the cases in flight have finished.
        Err(ContactError::Interrupted { .. }) => return Err(stop()),
        other => other?,
    };
    let solved_count = solved.len();
    for (index, result) in solved {
        results[index] = Some(result);
    }
    let results: Vec<CaseResult> = results
        .into_iter()
        .map(|r| r.expect("every case solved"))
        .collect();
    let table = assemble_table(plan, &model, solver.as_ref(), results)?;
    tables::write_file(&options.out, &table)?;
    drop(log);
    let _ = std::fs::remove_file(checkpoint_path(&options.out));
    Ok(SweepSummary {
        table,
        solved: solved_count,
        resumed,
    })
}

fn open_checkpoint(
    plan: &SweepPlan,
    options: &SweepOptions,
) -> Result<(RecordLog, Vec<CaseRecord>), ContactError> {
    let path = checkpoint_path(&options.out);
    let header = CheckpointHeader {
        software_version: SOFTWARE_VERSION.to_string(),
        plan: plan.clone(),
    };
    if !path.exists() {
        return Ok((RecordLog::create(&path, &header)?, Vec::new()));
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
    if let TailStatus::DroppedIncomplete { bytes, .. } = tail {
        eprintln!(
            "checkpoint: dropped an incomplete last record ({bytes} bytes) from the interruption"
        );
    }
    Ok((RecordLog::open_append(&path)?, records))
}

fn progress_bar(len: u64, already: u64, show: bool) -> ProgressBar {
    if !show || len == 0 {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix} [{elapsed_precise}] {wide_bar} {pos}/{len} cases, ETA {eta}",
        )
        .expect("constant template is valid"),
    );
    if already > 0 {
        bar.set_prefix(format!("sweep ({already} resumed)"));
    } else {
        bar.set_prefix("sweep");
    }
    bar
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
