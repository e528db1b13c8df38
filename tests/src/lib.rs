//! Shared helpers of the end-to-end tests in `tests/tests/`.

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use contact_precompute::case::CaseSettings;
use contact_precompute::config::parse_angles_deg;
use contact_precompute::sweep::{SolverSpec, SweepOptions, SweepPlan};
use tables::{Geometry, SolverKind, WheelSurface};

/// A sweep of the paper's wheel with tread `surface` over `angles_deg` (MIN:STEP:MAX) x
/// `loads_n`, with the default solver (CG) and mesh rule.
pub fn plan(surface: WheelSurface, angles_deg: &str, loads_n: &[f64]) -> SweepPlan {
    let mut geometry = Geometry::paper();
    geometry.surface = surface;
    SweepPlan {
        geometry,
        angles_rad: parse_angles_deg(angles_deg).unwrap(),
        loads_n: loads_n.to_vec(),
        case: CaseSettings::default(),
        solver: SolverSpec {
            kind: SolverKind::Cg,
            qp: Default::default(),
            cg: Default::default(),
        },
    }
}

/// Sweep options writing to `out` with `threads` threads, quietly, without resume.
pub fn options(out: PathBuf, threads: usize) -> SweepOptions {
    SweepOptions {
        out,
        resume: false,
        threads: Some(threads),
        progress: false,
        stop_after: None,
    }
}

/// A fresh, empty scratch directory under the system temp dir, unique to this process and call.
pub fn scratch_dir(name: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "railmodal-e2e-{}-{}-{name}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir is writable");
    dir
}
