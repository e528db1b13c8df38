//! Synthetic tables ([`paper_like_table`], [`profile_table`], [`hertz_table`], and the
//! [`power_law_table`] they are built from) and scratch directories for tests: this crate's
//! unit tests, and (with the `test-support` feature) the other crates' tests, so that none
//! builds its own copy.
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
    let fine: Vec<f64> = (0..=40).map(|n| -0.02 + 0.001 * n as f64).collect();
    let law = |i: usize| (k_at(i), GAMMAS[i]);
    let mut t = power_law_table(&ANGLES, &LOADS, law, 1.05e11, eta, fine);
    t.header.software_version = "0.1.0-test".into();
    t.round_wheel_hertz_constant = HERTZ;
    for (fit, alpha) in t.angle_fits.iter_mut().zip(ANGLES) {
        fit.rigid_contact_x_m = 0.01 * alpha.signum();
        fit.fit_residual = 1e-12;
    }
    for (k, case) in t.cases.iter_mut().enumerate() {
        let (alpha, j) = (ANGLES[k / LOADS.len()], k % LOADS.len());
        let load = LOADS[j];
        *case = CaseResult {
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
            ..*case
        };
    }
    t
}

/// A table of the paper's wheel (QP solver) whose cases obey F = k_i delta^gamma_i exactly,
/// (k_i, gamma_i) = `law(i)` at angle i, with the rigid drop `eta(alpha)` (its curve sampled at
/// `rigid_drop_angles`) and `k_hertz` as every angle's and the round wheel's Hertz constant.
/// The fields no law fixes are placeholders (fit residual and pressure centre 0, a 10 mm x
/// 6 mm patch of 1000 cells, one iteration) for a test to set where it reads them.
pub fn power_law_table(
    angles_rad: &[f64],
    loads_n: &[f64],
    law: impl Fn(usize) -> (f64, f64),
    k_hertz: f64,
    eta: impl Fn(f64) -> f64,
    rigid_drop_angles: Vec<f64>,
) -> ContactTable {
    let angle_fits = angles_rad
        .iter()
        .enumerate()
        .map(|(i, &alpha)| AngleFit {
            rigid_drop_m: eta(alpha),
            rigid_contact_x_m: 0.0,
            k: law(i).0,
            gamma: law(i).1,
            k_hertz,
            fit_residual: 0.0,
        })
        .collect();
    let mut cases = Vec::new();
    for (i, &alpha) in angles_rad.iter().enumerate() {
        let (k, gamma) = law(i);
        for &load in loads_n {
            let delta = (load / k).powf(1.0 / gamma);
            cases.push(CaseResult {
                elastic_approach_m: delta,
                total_approach_m: eta(alpha) + delta,
                pressure_centre_x_m: 0.0,
                pressure_centre_y_m: 0.0,
                contact_area_m2: 6e-5,
                max_pressure_pa: 1.5 * load / 6e-5,
                patch_x_m: [-0.005, 0.005],
                patch_y_m: [-0.003, 0.003],
                cells: 1000,
                cell_size_m: [1e-4, 1e-4],
                iterations: 1,
                complementarity_violation: 0.0,
            });
        }
    }
    ContactTable {
        header: TableHeader {
            software_version: "railmodal synthetic power-law table".into(),
            geometry: Geometry::paper(),
            solver: SolverRecord {
                solver: SolverKind::Qp,
                tolerance: 1e-9,
                cells_across: 32,
                max_aspect: 2.0,
                cell_size_override_m: None,
            },
        },
        angles_rad: angles_rad.to_vec(),
        loads_n: loads_n.to_vec(),
        angle_fits,
        cases,
        rigid_drop: RigidDropCurve {
            rigid_drop_m: rigid_drop_angles.iter().map(|&a| eta(a)).collect(),
            angles_rad: rigid_drop_angles,
        },
        round_wheel_hertz_constant: k_hertz,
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

/// A synthetic but valid contact table of the paper's wheel (R 0.5 m, crown 0.3 m, steel) with
/// tread `surface`, `angles` (rad) and `loads_n`: Hertz's law at every angle (k = `k_hertz`,
/// gamma = 1.5, [`power_law_table`]), the exact rigid drop of a fresh flat (0 otherwise),
/// Hertz-sized patches, the CG solver. For tests of what reads tables (the simulator's checks,
/// the decoders), not of contact physics.
pub fn hertz_table(
    surface: WheelSurface,
    angles: Vec<f64>,
    loads_n: &[f64],
    k_hertz: f64,
) -> ContactTable {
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
    let (lo, hi) = (angles[0], angles[angles.len() - 1]);
    let n = ((hi - lo) / 0.01f64.to_radians()).ceil().max(1.0) as usize;
    let fine: Vec<f64> = (0..=n)
        .map(|k| lo + (hi - lo) * k as f64 / n as f64)
        .collect();
    let mut t = power_law_table(&angles, loads_n, |_| (k_hertz, 1.5), k_hertz, eta, fine);
    t.header.software_version = "railmodal synthetic Hertz table".into();
    t.header.geometry = geometry;
    t.header.solver = SolverRecord {
        solver: SolverKind::Cg,
        tolerance: 1e-8,
        cells_across: 24,
        max_aspect: 4.0,
        cell_size_override_m: None,
    };
    for (k, case) in t.cases.iter_mut().enumerate() {
        let load = loads_n[k % loads_n.len()];
        let half = (r * case.elastic_approach_m).sqrt();
        let area = std::f64::consts::PI * half * half;
        *case = CaseResult {
            contact_area_m2: area,
            max_pressure_pa: 1.5 * load / area,
            patch_x_m: [-half, half],
            patch_y_m: [-half, half],
            cells: 1024,
            cell_size_m: [half / 16.0, half / 16.0],
            ..*case
        };
    }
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
