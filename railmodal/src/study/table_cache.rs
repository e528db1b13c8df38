//! Contact tables made on demand: a run with `contact = "table"` gets a table of its own
//! wheel and flat, built with contact-precompute's library at its defaults for that geometry
//! (the paper preset's angles and loads, or the study's `[tables]`), and cached.
//!
//! The cache is a folder (`DIR/tables`, or the study's `tables.dir`) of files
//! `table-HHHHHHHHHHHHHHHH.rmct`, named by a 64-bit FNV-1a hash of the encoded
//! [`SweepPlan`] (geometry, angles, loads, case and solver settings): a table is reused by
//! every run, study and shard that asks for the same plan, and a table of another plan never
//! is (its plan is checked on reading, not only its name). A build interrupted by Ctrl-C or a
//! kill resumes from contact-precompute's checkpoint (`TABLE.partial`) on the next start.

use std::path::{Path, PathBuf};

use contact_precompute::config::{GeometryInput, SweepConfig};
use contact_precompute::lock::OutputLock;
use contact_precompute::sweep::{run_sweep, SweepOptions, SweepPlan};
use contact_precompute::ContactError;
use railmodal_numeric::{CancellationToken, Observer};
use sim_core::run::scenario::Scenario;
use tables::FlatKind;

use super::definition::{RunPoint, TablePlan};

/// The plan of the table for run `p` on `base`: its wheel radius and flat, the base
/// scenario's rail crown, wheel transverse radius and materials, the grid of `plan` or the
/// paper preset's.
pub fn table_plan(
    base: &Scenario,
    p: &RunPoint,
    plan: &TablePlan,
) -> Result<SweepPlan, ContactError> {
    let c = &base.contact;
    let flat = p.flat_kind;
    let mut config = SweepConfig::paper();
    config.geometry = GeometryInput {
        wheel_radius_m: Some(p.wheel_radius_m),
        flat: Some(flat),
        flat_length_m: p.flat_length_m,
        flat_depth_m: if flat == FlatKind::Rounded {
            p.flat_depth_m
        } else {
            None
        },
        profile_csv: None,
        rail_crown_radius_m: c.rail_crown_radius_m,
        wheel_transverse_radius_m: c.wheel_transverse_radius_m,
        young_pa: c.young_pa,
        poisson: c.poisson,
        rail_young_pa: c.rail_young_pa,
        rail_poisson: c.rail_poisson,
    };
    if let Some(a) = &plan.angles_deg {
        config.sweep.angles_deg = Some(a.clone());
    }
    if let Some(l) = &plan.loads_n {
        config.sweep.loads_n = Some(l.clone());
    }
    let plan = SweepPlan::from_config(&config)?;
    plan.validate()?;
    Ok(plan)
}

/// The cache file of `plan` in `dir`.
pub fn cache_path(dir: &Path, plan: &SweepPlan) -> PathBuf {
    dir.join(format!(
        "table-{:016x}.rmct",
        fnv1a(&tables::codec::encode_value(plan))
    ))
}

/// 64-bit FNV-1a of `bytes` (Fowler, Noll and Vo): a stable name, not a security hash.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The table of `plan` at `path`: reused if it is there and is this plan's, else built
/// (resuming an interrupted build). `threads` as contact-precompute's `--threads`; the sweep
/// reports to `progress` (with an observer, notes on waiting for another builder go to
/// stderr too) and stops once `cancel` is cancelled, as does the wait.
pub fn ensure_table(
    plan: &SweepPlan,
    path: &Path,
    threads: Option<usize>,
    progress: &Observer,
    cancel: &CancellationToken,
) -> Result<(), ContactError> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| ContactError::io("creating", dir, e))?;
    }
    // One builder per table: the shards of a study that share a cache wait for each other.
    let _builder = wait_for_builder_lock(path, progress.is_some(), cancel)?;
    if path.exists() {
        let table = tables::read_file(path).map_err(ContactError::from)?;
        if table.header.geometry == plan.geometry
            && table.angles_rad == plan.angles_rad
            && table.loads_n == plan.loads_n
        {
            return Ok(());
        }
        return Err(ContactError::invalid(
            "the table cache",
            format!(
                "{} is not the table of this geometry and grid (a hash collision, or a file \
                 put there by hand); delete it",
                path.display()
            ),
        ));
    }
    run_sweep(
        plan,
        &SweepOptions {
            out: path.to_path_buf(),
            resume: true,
            threads,
            progress: progress.clone(),
            cancel: cancel.clone(),
            stop_after: None,
        },
    )?;
    Ok(())
}

/// How long a study waits between two tries for a table another process is building.
const BUILDER_POLL: std::time::Duration = std::time::Duration::from_secs(2);

/// Take the lock `TABLE.build` (distinct from the sweep's own `TABLE.lock`), waiting while
/// another process holds it: that process is building this table, which this one then reads.
fn wait_for_builder_lock(
    path: &Path,
    progress: bool,
    cancel: &CancellationToken,
) -> Result<OutputLock, ContactError> {
    let mut name = path.as_os_str().to_owned();
    name.push(".build");
    let guard = PathBuf::from(name);
    let mut said = false;
    loop {
        match OutputLock::acquire(&guard, "railmodal study table build") {
            Ok(lock) => return Ok(lock),
            Err(e) if e.to_string().contains("is being written by") => {
                if progress && !said {
                    sim_core::io::cli::note(&format!(
                        "railmodal study: waiting for another process to build {}",
                        path.display()
                    ));
                    said = true;
                }
                if cancel.is_cancelled() {
                    return Err(ContactError::invalid(
                        "the table cache",
                        format!("interrupted while waiting for {}", path.display()),
                    ));
                }
                std::thread::sleep(BUILDER_POLL);
            }
            Err(e) => return Err(e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::definition::StudyContact;

    #[test]
    fn fnv1a_matches_its_published_test_vectors() {
        // From the FNV reference test suite (Noll): "" and "a".
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn plans_differ_by_flat_and_name_different_files() {
        let base = Scenario::benchmark();
        let p = |l: f64| RunPoint {
            speed_kmh: 100.0,
            flat_kind: tables::FlatKind::Fresh,
            flat_length_m: Some(l),
            flat_depth_m: None,
            strike_phase: Some(0.0),
            wheel_radius_m: 0.5,
            vehicle: sim_core::vehicle::VehicleKind::Wheelset,
            contact: StudyContact::Built,
            model: sim_core::run::scenario::TrackModel::Modal,
            flat_entry: 0,
        };
        let plan = TablePlan::default();
        let a = table_plan(&base, &p(0.0927), &plan).unwrap();
        let b = table_plan(&base, &p(0.08), &plan).unwrap();
        assert_eq!(a.angles_rad.len(), 201, "the paper preset's angles");
        let dir = Path::new("c");
        assert_ne!(cache_path(dir, &a), cache_path(dir, &b));
        assert_eq!(cache_path(dir, &a), cache_path(dir, &a.clone()));
    }

    #[test]
    fn a_flat_the_contact_solver_refuses_is_an_error_naming_it() {
        let base = Scenario::benchmark();
        let p = RunPoint {
            speed_kmh: 100.0,
            // The simulator takes a rounded flat up to d < R; the contact solver up to R / 10.
            flat_kind: tables::FlatKind::Rounded,
            flat_length_m: Some(0.15),
            flat_depth_m: Some(0.04),
            strike_phase: Some(0.0),
            wheel_radius_m: 0.3,
            vehicle: sim_core::vehicle::VehicleKind::Wheelset,
            contact: StudyContact::Built,
            model: sim_core::run::scenario::TrackModel::Modal,
            flat_entry: 0,
        };
        let e = table_plan(&base, &p, &TablePlan::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("flat depth") && e.contains("0.03"), "{e}");
    }
}
