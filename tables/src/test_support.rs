//! Synthetic tables and scratch directories for tests: this crate's unit tests, and (with the
//! `test-support` feature) the other crates' tests, so that none builds its own copy.
//!
//! [`paper_like_table`] obeys F = k_i delta^gamma_i exactly at every case, so the fitted and
//! the raw force models agree at the nodes, and its pressure-centre offsets are a bilinear
//! function of (alpha, F), which bilinear interpolation must reproduce exactly.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::model::{
    AngleFit, CaseResult, ContactTable, Geometry, RigidDropCurve, SolverKind, SolverRecord,
    TableHeader, WheelSurface,
};

/// Table angles (rad).
pub const ANGLES: [f64; 5] = [-0.02, -0.01, 0.0, 0.01, 0.02];
/// Table loads (N).
pub const LOADS: [f64; 5] = [10e3, 25e3, 50e3, 100e3, 250e3];
/// Exponent gamma at each angle.
pub const GAMMAS: [f64; 5] = [1.5, 1.3, 1.05, 1.2, 1.45];
/// Every angle's law gives this approach at 100 kN (m).
pub const DELTA_AT_100KN: f64 = 60e-6;
/// The round-wheel Hertz constant of the test tables (N/m^1.5).
pub const HERTZ: f64 = 1.1e11;

/// k at angle index i: F = k delta^gamma passes through (DELTA_AT_100KN, 100 kN).
pub fn k_at(i: usize) -> f64 {
    100e3 / DELTA_AT_100KN.powf(GAMMAS[i])
}

/// The elastic approach of case (i, j).
pub fn delta_at(i: usize, j: usize) -> f64 {
    (LOADS[j] / k_at(i)).powf(1.0 / GAMMAS[i])
}

/// The pressure-centre offset used by the test tables: bilinear in (alpha, F).
pub fn offset(alpha: f64, force: f64) -> f64 {
    1e-3 + 0.3 * alpha + 2e-9 * force + 1e-6 * alpha * force
}

/// The rigid drop used by the test tables (m).
pub fn eta(alpha: f64) -> f64 {
    let u = alpha / 0.02;
    4e-4 * (1.0 - u * u) + 1e-5 * (1.0 + u)
}

/// A 5 x 5 table whose cases obey F = k delta^gamma exactly (see the module docs).
pub fn paper_like_table() -> ContactTable {
    let angle_fits = (0..ANGLES.len())
        .map(|i| AngleFit {
            rigid_drop_m: eta(ANGLES[i]),
            rigid_contact_x_m: 0.01 * ANGLES[i].signum(),
            k: k_at(i),
            gamma: GAMMAS[i],
            k_hertz: 1.05e11,
            fit_residual: 1e-12,
        })
        .collect();
    let mut cases = Vec::new();
    for (i, &alpha) in ANGLES.iter().enumerate() {
        for (j, &load) in LOADS.iter().enumerate() {
            let delta = delta_at(i, j);
            cases.push(CaseResult {
                elastic_approach_m: delta,
                total_approach_m: eta(alpha) + delta,
                pressure_centre_x_m: offset(alpha, load),
                pressure_centre_y_m: 1e-6 * j as f64,
                contact_area_m2: 1e-5 * (load / 1e5).powf(0.7),
                max_pressure_pa: 1e9 * (load / 1e5).powf(0.3),
                patch_x_m: [-0.004 - alpha, 0.005 - alpha],
                patch_y_m: [-0.003, 0.003],
                cells: 4096,
                cell_size_m: [1e-4, 2e-4],
                iterations: 10 + j as u32,
                complementarity_violation: 1e-10,
            });
        }
    }
    let fine: Vec<f64> = (0..=40).map(|n| -0.02 + 0.001 * n as f64).collect();
    ContactTable {
        header: TableHeader {
            software_version: "0.1.0-test".into(),
            geometry: Geometry::paper(),
            solver: SolverRecord {
                solver: SolverKind::Qp,
                tolerance: 1e-9,
                cells_across: 32,
                max_aspect: 2.0,
                cell_size_override_m: None,
            },
        },
        angles_rad: ANGLES.to_vec(),
        loads_n: LOADS.to_vec(),
        angle_fits,
        cases,
        rigid_drop: RigidDropCurve {
            rigid_drop_m: fine.iter().map(|&a| eta(a)).collect(),
            angles_rad: fine,
        },
        round_wheel_hertz_constant: HERTZ,
    }
}

/// [`paper_like_table`] with a user-profile wheel, a finite transverse radius, the CG solver
/// and a cell-size override: exercises every branch of the encoding.
pub fn profile_table() -> ContactTable {
    let mut t = paper_like_table();
    t.header.geometry.wheel_transverse_radius_m = 0.35;
    t.header.geometry.surface = WheelSurface::Profile {
        source: "measured wheel ä.csv".into(),
        angles_rad: vec![-0.1, 0.0, 0.1],
        deviation_m: vec![0.0, -1e-4, 0.0],
    };
    t.header.solver.solver = SolverKind::Cg;
    t.header.solver.cell_size_override_m = Some([1e-4, 1.5e-4]);
    t
}

/// A fresh, empty directory `railmodal-{suite}-{pid}-{n}-{name}` under the system's
/// temporary directory, unique to this process and call; it is left in place (for a look
/// after a failing test). [`TempDir`] removes its directory on drop.
pub fn scratch_dir(suite: &str, name: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let path = std::env::temp_dir().join(format!(
        "railmodal-{suite}-{}-{n}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&path);
    std::fs::create_dir_all(&path).expect("create a scratch directory");
    path
}

/// A fresh directory under the system's temporary directory, removed on drop.
pub struct TempDir(PathBuf);

impl TempDir {
    /// A new empty directory whose name contains `name`.
    pub fn new(name: &str) -> Self {
        TempDir(scratch_dir("tables", name))
    }
    /// The directory.
    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
