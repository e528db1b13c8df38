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

/// A fresh, empty scratch directory under the system temp dir, unique to this process and call.
pub fn scratch_dir(name: &str) -> PathBuf {
    tables::test_support::scratch_dir("e2e", name)
}

/// A synthetic but valid contact table of the paper's wheel (R 0.5 m, crown 0.3 m, steel) with
/// tread `surface`, `angles` (rad) and `loads_n`: Hertz's law at every angle (k = `k_hertz`,
/// gamma = 1.5), the exact rigid drop of a fresh flat (0 otherwise), Hertz-sized patches. For
/// tests of what reads tables (the simulator's checks, the decoders), not of contact physics.
pub fn synthetic_table(
    surface: WheelSurface,
    angles: Vec<f64>,
    loads_n: &[f64],
    k_hertz: f64,
) -> tables::ContactTable {
    use tables::{AngleFit, CaseResult, ContactTable, RigidDropCurve, SolverRecord, TableHeader};
    let mut geometry = Geometry::paper();
    geometry.surface = surface.clone();
    let r = geometry.wheel_radius_m;
    let eta = |alpha: f64| match surface {
        WheelSurface::FreshFlat { length_m } => {
            let beta = (0.5 * length_m / r).asin();
            let t = beta - alpha.abs();
            if t > 0.0 {
                r * (1.0 - t.cos())
            } else {
                0.0
            }
        }
        _ => 0.0,
    };
    let angle_fits = angles
        .iter()
        .map(|&a| AngleFit {
            rigid_drop_m: eta(a),
            rigid_contact_x_m: 0.0,
            k: k_hertz,
            gamma: 1.5,
            k_hertz,
            fit_residual: 0.0,
        })
        .collect();
    let mut cases = Vec::new();
    for &a in &angles {
        for &load in loads_n {
            let delta = (load / k_hertz).powf(2.0 / 3.0);
            let half = (r * delta).sqrt();
            cases.push(CaseResult {
                elastic_approach_m: delta,
                total_approach_m: eta(a) + delta,
                pressure_centre_x_m: 0.0,
                pressure_centre_y_m: 0.0,
                contact_area_m2: std::f64::consts::PI * half * half,
                max_pressure_pa: 1.5 * load / (std::f64::consts::PI * half * half),
                patch_x_m: [-half, half],
                patch_y_m: [-half, half],
                cells: 1024,
                cell_size_m: [half / 16.0, half / 16.0],
                iterations: 1,
                complementarity_violation: 0.0,
            });
        }
    }
    let (lo, hi) = (angles[0], angles[angles.len() - 1]);
    let n = ((hi - lo) / 0.01f64.to_radians()).ceil().max(1.0) as usize;
    let fine: Vec<f64> = (0..=n)
        .map(|k| lo + (hi - lo) * k as f64 / n as f64)
        .collect();
    ContactTable {
        header: TableHeader {
            software_version: "railmodal-e2e synthetic table".into(),
            geometry,
            solver: SolverRecord {
                solver: SolverKind::Cg,
                tolerance: 1e-8,
                cells_across: 24,
                max_aspect: 4.0,
                cell_size_override_m: None,
            },
        },
        rigid_drop: RigidDropCurve {
            rigid_drop_m: fine.iter().map(|&a| eta(a)).collect(),
            angles_rad: fine,
        },
        angles_rad: angles,
        loads_n: loads_n.to_vec(),
        angle_fits,
        cases,
        round_wheel_hertz_constant: k_hertz,
    }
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
