//! Sweeps split over the tasks of a cluster job: `sweep --shard I/N` solves a fixed 1/N of a
//! sweep's cases into a *part file*, and `merge` checks that a set of parts is one complete
//! sweep and assembles the table, byte for byte the table of the unsharded sweep.
//!
//! # Which cases a shard owns
//!
//! Shard I of N (1 <= I <= N) owns whole angles: the angle indices i (0-based, in increasing
//! angle) with `i % N == I - 1`, each with all its loads ([`ShardSpec::owns_angle`]). Whole
//! angles, so that the loads of an angle can be solved in sequence, each case warm-started
//! from the previous load; round-robin, so that the expensive angles (near the flat) spread
//! over all shards. The choice depends on the plan and on (I, N) only, so every task of a job
//! array computes the same shard however often it is restarted. A sweep can be split into at
//! most as many shards as it has angles.
//!
//! # Part files
//!
//! A part is a [`RecordLog`] (the checkpoint format, see [`tables::codec`]): a header record
//! holding the software version, the full [`SweepPlan`] and the shard (I, N), then one record
//! per case of the shard, `(case index, CaseResult)` in increasing case index (the index is
//! angle-major: angle i, load j is case `i * loads + j`). It is written at once and
//! atomically when the shard's last case is done, so its bytes depend only on the plan and
//! the shard. While the shard runs, its checkpoint is `PART.partial`, in the same format with
//! the records in the order they finished; `--resume` continues it as for an unsharded sweep.
//!
//! # Merging
//!
//! [`merge_parts`] refuses parts that do not belong together (another software version or
//! plan, another N, a shard given twice, a shard missing, a shard that has not finished, a
//! case in two parts) with a message that names the files. It then assembles the table with
//! [`assemble_table`], the function the unsharded sweep uses. A shard solves each of its
//! angles with the same inputs as the unsharded sweep, so the merged table is byte-identical
//! to the unsharded sweep's.

use crate::error::ContactError;
use crate::lock::{checkpoint_path, OutputLock};
/// The shard spec lives in [`crate::shard_spec`], below the sweep loop that runs a shard's cases.
pub use crate::shard_spec::ShardSpec;
use crate::sweep::{
    assemble_table, check_output_path, check_records, give_up, solve_cases, CaseRecord,
    CheckpointHeader, SolveCount, SweepOptions, SweepPlan, SOFTWARE_VERSION,
};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use tables::codec::{RecordLog, TailStatus};
use tables::{CaseResult, ContactTable};

/// What a finished shard sweep did.
#[derive(Clone, Debug)]
pub struct ShardSummary {
    /// The shard.
    pub shard: ShardSpec,
    /// Angles the shard owns.
    pub angles: usize,
    /// Cases the shard owns (all of them are in the part file).
    pub cases: usize,
    /// Cases solved in this run.
    pub solved: usize,
    /// Cases taken from the checkpoint, or from a finished part file (`--resume`).
    pub resumed: usize,
    /// Solves of the cases solved in this run.
    pub solves: SolveCount,
}

/// Solve the cases of `shard` and write them to the part file `options.out`.
///
/// As for [`crate::sweep::run_sweep`], the checkpoint is `OUT.partial` and `options.resume`
/// continues it. With `options.resume` and no checkpoint, a finished part of the same plan
/// and shard at `options.out` is kept as it is and nothing is solved, so that rerunning a
/// finished task of a job array is harmless.
pub fn run_shard_sweep(
    plan: &SweepPlan,
    options: &SweepOptions,
    shard: ShardSpec,
) -> Result<ShardSummary, ContactError> {
    plan.validate()?;
    shard.check_angles(plan.angles_rad.len())?;
    options.validate()?;
    let _lock = OutputLock::acquire(&options.out, "sweep --shard")?;
    let angles = shard.angle_indices(plan.angles_rad.len()).count();
    let cases = shard.case_count(plan.angles_rad.len(), plan.loads_n.len());
    let header = CheckpointHeader {
        software_version: SOFTWARE_VERSION.to_string(),
        plan: plan.clone(),
        shard: Some(shard),
    };
    if options.resume
        && !checkpoint_path(&options.out).exists()
        && is_finished_part(&options.out, &header, shard, cases)
    {
        return Ok(ShardSummary {
            shard,
            angles,
            cases,
            solved: 0,
            resumed: cases,
            solves: SolveCount::default(),
        });
    }
    let done = solve_cases(plan, options, Some(shard)).map_err(|e| give_up(e, &options.out))?;
    let records: Vec<CaseRecord> = done
        .results
        .iter()
        .enumerate()
        .filter_map(|(index, r)| {
            r.map(|result| CaseRecord {
                index: index as u64,
                result,
            })
        })
        .collect();
    RecordLog::write_complete(&options.out, &header, &records)?;
    let _ = std::fs::remove_file(checkpoint_path(&options.out));
    Ok(ShardSummary {
        shard,
        angles,
        cases: records.len(),
        solved: done.solved,
        resumed: done.resumed,
        solves: done.solves,
    })
}

/// Whether `path` is a finished part of `shard` with this header: all `cases` of the shard,
/// each once, in increasing order.
fn is_finished_part(
    path: &Path,
    header: &CheckpointHeader,
    shard: ShardSpec,
    cases: usize,
) -> bool {
    if !path.exists() {
        return false;
    }
    let Ok((found, records, TailStatus::Complete)) =
        RecordLog::read::<CheckpointHeader, CaseRecord>(path)
    else {
        return false;
    };
    let (n, nl) = (header.plan.case_count(), header.plan.loads_n.len());
    let owned = |r: &CaseRecord| (r.index as usize) < n && shard.owns_angle(r.index as usize / nl);
    found == *header
        && records.len() == cases
        && records.windows(2).all(|w| w[0].index < w[1].index)
        && records.iter().all(owned)
        && check_records(path, &header.plan, &records).is_ok()
}

/// What a merge did.
#[derive(Clone, Debug)]
pub struct MergeSummary {
    /// The table written.
    pub table: ContactTable,
    /// The number of shards (and part files) merged.
    pub shards: u32,
}

/// A part file as read by [`merge_parts`].
struct Part {
    path: PathBuf,
    shard: ShardSpec,
    software_version: String,
    plan: SweepPlan,
    records: Vec<CaseRecord>,
}

/// Check that `parts` are all the shards of one sweep, assemble the table and write it to
/// `out` (atomically, with [`tables::write_file`]). The table is the one the unsharded sweep
/// of the same plan writes, byte for byte. Errors name the files and what is wrong with them.
pub fn merge_parts(parts: &[PathBuf], out: &Path) -> Result<MergeSummary, ContactError> {
    if parts.is_empty() {
        return Err(merge_error(
            "no part files given; pass every PART written by `sweep --shard I/N --out PART`",
        ));
    }
    check_output_path(out)?;
    for part in parts {
        if same_file(part, out) {
            return Err(ContactError::invalid(
                "--out",
                format!(
                    "{} is also one of the parts being merged; write the table to another file",
                    out.display()
                ),
            ));
        }
    }
    let _lock = OutputLock::acquire(out, "merge")?;
    let parts = parts
        .iter()
        .map(|p| read_part(p))
        .collect::<Result<Vec<_>, _>>()?;
    check_parts_belong_together(&parts)?;
    let plan = &parts[0].plan;
    let results = collect_cases(plan, &parts)?;
    let model = plan.validate()?;
    let solver = plan.solver.build()?;
    let table = assemble_table(plan, &model, solver.as_ref(), results)?;
    tables::write_file(out, &table)?;
    Ok(MergeSummary {
        table,
        shards: parts[0].shard.count(),
    })
}

/// Whether `a` and `b` name the same file (the same inode on Unix, or the same canonical
/// path), also through links; a file that does not exist is the same as nothing.
fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(x), Ok(y)) = (std::fs::metadata(a), std::fs::metadata(b)) {
            return x.dev() == y.dev() && x.ino() == y.ino();
        }
    }
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

fn merge_error(detail: impl Into<String>) -> ContactError {
    ContactError::Merge {
        detail: detail.into(),
    }
}

/// A file name for messages: the path as given.
fn name(path: &Path) -> String {
    path.display().to_string()
}

fn read_part(path: &Path) -> Result<Part, ContactError> {
    let (header, records, tail) =
        RecordLog::read::<CheckpointHeader, CaseRecord>(path).map_err(|e| {
            merge_error(format!(
                "{e}; merge takes the part files that `sweep --shard I/N --out PART` writes"
            ))
        })?;
    let file = name(path);
    if let TailStatus::DroppedIncomplete { bytes, .. } = tail {
        return Err(merge_error(format!(
            "{file} ends in an incomplete record ({bytes} bytes): it was cut short while being \
             copied, or it is the checkpoint of a shard that is still running or was \
             interrupted; copy it again, or finish the shard with `sweep ... --resume`"
        )));
    }
    let Some(shard) = header.shard else {
        return Err(merge_error(format!(
            "{file} is the checkpoint of an unsharded sweep, not a shard part: finish it with \
             `sweep ... --resume`, or compute parts with `sweep ... --shard I/N`"
        )));
    };
    if !shard.is_valid() {
        return Err(merge_error(format!(
            "{file} names shard {shard}, which does not exist (the file is damaged); recompute \
             that shard"
        )));
    }
    header.plan.validate().map_err(|e| {
        merge_error(format!(
            "{file} holds a plan that is not valid ({e}): the file is damaged; recompute that \
             shard"
        ))
    })?;
    check_records(path, &header.plan, &records)?;
    Ok(Part {
        path: path.to_path_buf(),
        shard,
        software_version: header.software_version,
        plan: header.plan,
        records,
    })
}

/// Same software version (this one) and plan, the same N, each shard once, none missing.
fn check_parts_belong_together(parts: &[Part]) -> Result<(), ContactError> {
    let first = &parts[0];
    let mut seen: BTreeMap<u32, &Part> = BTreeMap::new();
    for part in parts {
        let file = name(&part.path);
        if part.software_version != SOFTWARE_VERSION {
            return Err(merge_error(format!(
                "{file} was computed by {}, but this is {SOFTWARE_VERSION}; merge with the \
                 version that computed the shards, or recompute them with this one",
                part.software_version
            )));
        }
        if part.plan != first.plan {
            return Err(merge_error(format!(
                "{file} was computed with a different plan than {} ({}); every shard must come \
                 from the same sweep command (config, --angles-deg, --loads-n, geometry, mesh \
                 and solver flags)",
                name(&first.path),
                plan_difference(&first.plan, &part.plan)
            )));
        }
        if part.shard.count() != first.shard.count() {
            return Err(merge_error(format!(
                "{file} is shard {} but {} is shard {}: they come from sweeps split {} and {} \
                 ways; merge the parts of one split",
                part.shard,
                name(&first.path),
                first.shard,
                part.shard.count(),
                first.shard.count()
            )));
        }
        if let Some(earlier) = seen.insert(part.shard.index(), part) {
            return Err(merge_error(format!(
                "part {file} is shard {} but {} is shard {} too; give each shard once",
                part.shard,
                name(&earlier.path),
                earlier.shard
            )));
        }
    }
    let count = first.shard.count();
    let missing: Vec<String> = (1..=count)
        .filter(|i| !seen.contains_key(i))
        .map(|i| format!("{i}/{count}"))
        .collect();
    if !missing.is_empty() {
        let (what, verb) = if missing.len() == 1 {
            ("shard", "is")
        } else {
            ("shards", "are")
        };
        let how = if missing.len() == 1 {
            format!("`sweep ... --shard {}`", missing[0])
        } else {
            format!("`sweep ... --shard I/{count}` for each")
        };
        return Err(merge_error(format!(
            "{what} {} {verb} missing ({} of {count} parts given); compute {} with {how} and \
             merge all {count} parts",
            missing.join(", "),
            parts.len(),
            if missing.len() == 1 { "it" } else { "them" },
        )));
    }
    first.shard.check_angles(first.plan.angles_rad.len())?;
    Ok(())
}

/// Which parts of two plans differ, e.g. "geometry differs".
fn plan_difference(a: &SweepPlan, b: &SweepPlan) -> String {
    let mut parts = Vec::new();
    if a.geometry != b.geometry {
        parts.push("geometry");
    }
    if a.angles_rad != b.angles_rad {
        parts.push("angles");
    }
    if a.loads_n != b.loads_n {
        parts.push("loads");
    }
    if a.case != b.case {
        parts.push("case settings (contact box and mesh rule)");
    }
    if a.solver != b.solver {
        parts.push("solver");
    }
    match parts.len() {
        0 => "the plans differ".to_string(),
        1 => format!("{} differs", parts[0]),
        _ => format!("{} differ", parts.join(", ")),
    }
}

/// Every case of the plan from the parts, in case order: each record must be a case of its
/// part's shard and appear once, and each part must hold all the cases of its shard.
fn collect_cases(plan: &SweepPlan, parts: &[Part]) -> Result<Vec<CaseResult>, ContactError> {
    let nl = plan.loads_n.len();
    let n = plan.case_count();
    let mut results: Vec<Option<(CaseResult, &Path)>> = vec![None; n];
    let describe = |index: usize| {
        format!(
            "case {index} (angle {} deg, load {} N)",
            plan.angles_rad[index / nl].to_degrees(),
            plan.loads_n[index % nl]
        )
    };
    for part in parts {
        let file = name(&part.path);
        for record in &part.records {
            let index = record.index as usize;
            if index >= n {
                return Err(merge_error(format!(
                    "{file} holds case {index}, but the plan has {n} cases (the file is \
                     damaged); recompute shard {}",
                    part.shard
                )));
            }
            if !part.shard.owns_angle(index / nl) {
                return Err(merge_error(format!(
                    "{file} is shard {} but holds {}, which belongs to another shard (the file \
                     is damaged); recompute shard {}",
                    part.shard,
                    describe(index),
                    part.shard
                )));
            }
            if let Some((_, other)) = results[index] {
                return Err(merge_error(format!(
                    "{} is in both {} and {file}; each case must be in one part",
                    describe(index),
                    name(other)
                )));
            }
            results[index] = Some((record.result, &part.path));
        }
        let expected = part
            .shard
            .case_count(plan.angles_rad.len(), plan.loads_n.len());
        if part.records.len() != expected {
            return Err(merge_error(format!(
                "{file} holds {} of the {expected} cases of shard {}: the shard has not \
                 finished (is it the checkpoint of an interrupted run?); finish it with \
                 `sweep ... --shard {} --resume` and merge again",
                part.records.len(),
                part.shard,
                part.shard
            )));
        }
    }
    results
        .into_iter()
        .enumerate()
        .map(|(index, r)| {
            r.map(|(result, _)| result)
                .ok_or_else(|| merge_error(format!("{} is in none of the parts", describe(index))))
        })
        .collect()
}
