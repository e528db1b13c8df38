//! Mesh-convergence studies, too slow for the default suite with the dense QP solver.
//! Run them with `scripts/convergence.sh` (or `cargo test --release -p contact-precompute
//! --test convergence -- --ignored --nocapture`). The cheap versions of these checks run in
//! the default suite (`case::tests`).

use contact_precompute::case::{CaseSettings, ContactModel};
use contact_precompute::solver::QpSolver;
use tables::{Geometry, WheelSurface};

fn approach(model: &ContactModel, cells_across: u32, alpha_deg: f64, load: f64) -> (f64, u32) {
    let mut s = CaseSettings::default();
    s.mesh.cells_across = cells_across;
    let r = model
        .solve_case(&QpSolver::default(), &s, alpha_deg.to_radians(), load)
        .unwrap()
        .result;
    (r.elastic_approach_m, r.cells)
}

/// Mesh halving (SPEC §7): delta_e changes by less than 0.5 % from 16 to 32 cells across,
/// for a fresh flat in full contact, in edge contact and on the round tread.
#[test]
#[ignore = "convergence study: minutes with the dense QP; run scripts/convergence.sh"]
fn fresh_flat_mesh_halving_changes_delta_by_under_half_a_percent() {
    let model = ContactModel::new(&Geometry::paper()).unwrap();
    println!("alpha_deg load_n  delta(16) [m]  cells  delta(32) [m]  cells  change");
    let mut worst: f64 = 0.0;
    for &(alpha, load) in &[
        (0.0, 1e5),
        (0.0, 2.5e4),
        (3.0, 1e5),
        (-5.0, 5e4),
        (8.0, 1e5),
    ] {
        let (d16, c16) = approach(&model, 16, alpha, load);
        let (d32, c32) = approach(&model, 32, alpha, load);
        let change = (d16 / d32 - 1.0).abs();
        worst = worst.max(change);
        println!(
            "{alpha:9} {load:7} {d16:.6e} {c16:6} {d32:.6e} {c32:6} {:.3} %",
            100.0 * change
        );
    }
    assert!(worst < 0.005, "largest change {:.3} %", 100.0 * worst);
}

/// Hertz errors of the round wheel at 100 kN against the mesh.
#[test]
#[ignore = "convergence study; run scripts/convergence.sh"]
fn round_wheel_hertz_error_decreases_with_the_mesh() {
    let mut g = Geometry::paper();
    g.surface = WheelSurface::Round;
    let model = ContactModel::new(&g).unwrap();
    let hertz = model.hertz().solve(1e5).unwrap();
    println!("cells_across  cells  delta error");
    let mut errors = Vec::new();
    for n in [8, 16, 32] {
        let (d, cells) = approach(&model, n, 0.0, 1e5);
        let e = (d / hertz.approach_m - 1.0).abs();
        println!("{n:12} {cells:6} {:.4} %", 100.0 * e);
        errors.push(e);
    }
    assert!(errors[2] < errors[0] && errors[2] < 0.002);
}
