//! Shared helpers of the end-to-end tests in `tests/tests/`.

#![forbid(unsafe_code)]

pub mod fuzz;

use std::path::PathBuf;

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
        progress: Default::default(),
        cancel: Default::default(),
        stop_after: None,
    }
}

/// Run `scenario` to a scratch folder `name` (removed after) and return what it recorded.
pub fn run_in_scratch(
    scenario: &sim_core::run::scenario::Scenario,
    name: &str,
) -> sim_core::io::simulate::RunResult {
    let out = scratch_dir(name);
    let r = sim_core::io::simulate::run(
        scenario,
        &sim_core::io::simulate::RunOptions {
            out: out.clone(),
            ..Default::default()
        },
    )
    .expect("the run finishes");
    let _ = std::fs::remove_dir_all(&out);
    r
}

/// A fresh, empty scratch directory under the system temp dir, unique to this process and call.
pub fn scratch_dir(name: &str) -> PathBuf {
    tables::test_support::scratch_dir("e2e", name)
}

/// Angles from `lo_deg` to `hi_deg` (inclusive) in `n` steps, in radians.
pub fn angles_deg(lo_deg: f64, hi_deg: f64, n: usize) -> Vec<f64> {
    (0..=n)
        .map(|k| (lo_deg + (hi_deg - lo_deg) * k as f64 / n as f64).to_radians())
        .collect()
}

/// `s` on a level rail with every damper off (railpads, ballast, rail modal damping; a lone
/// wheelset has no suspension): the set-up of the energy-balance tests, where nothing
/// dissipates.
pub fn undamped_level_rail(s: &mut sim_core::run::scenario::Scenario) {
    s.irregularity.flat.kind = tables::FlatKind::None;
    s.track.railpad.damping_n_s_per_m = 0.0;
    s.track.ballast.damping_n_s_per_m2 = 0.0;
    s.track.rail_damping_ratio = 0.0;
}
