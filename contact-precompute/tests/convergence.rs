//! Mesh-convergence studies. The full studies are ignored (minutes): run them with
//! `scripts/convergence.sh` (or `cargo test --release -p contact-precompute --test convergence
//! -- --ignored --nocapture`). Their cheap versions run in the default suite: the first test
//! below, and `case::tests::halving_the_round_wheel_mesh_...`.

use contact_precompute::case::{CaseSettings, ContactModel};
use contact_precompute::solver::QpSolver;
use tables::{Geometry, WheelSurface};

fn approach(model: &ContactModel, cells_across: u32, alpha_deg: f64, load: f64) -> (f64, u32) {
    let mut s = CaseSettings {
        mesh: contact_precompute::mesh::MeshSettings::coarse(),
        ..CaseSettings::default()
    };
    s.mesh.cells_across = cells_across;
    let r = model
        .solve_case(&QpSolver::default(), &s, alpha_deg.to_radians(), load)
        .unwrap()
        .result;
    (r.elastic_approach_m, r.cells)
}

/// Mesh halving on the default (fine) rule with the default solver (CG): delta_e changes by
/// less than 0.5 % when every cell count is doubled, for a fresh flat in full contact
/// (alpha = 0), just off it (0.2 deg, the worst angle of the 4x study below), in edge contact
/// (3 deg) and on the round tread (8 deg), at a light and a heavy load.
#[test]
fn default_mesh_halving_changes_the_fresh_flat_approach_by_under_half_a_percent() {
    use contact_precompute::solver::CgSolver;
    let model = ContactModel::new(&Geometry::paper()).unwrap();
    let fine = CaseSettings::default();
    let mut finer = CaseSettings::default();
    finer.mesh.cells_across *= 2;
    finer.mesh.edge_cells_across *= 2;
    finer.mesh.cells_along *= 2;
    let delta = |s: &CaseSettings, alpha_deg: f64, load: f64| {
        let r = model
            .solve_case(&CgSolver::default(), s, f64::to_radians(alpha_deg), load)
            .unwrap()
            .result;
        (r.elastic_approach_m, r.cells)
    };
    let mut worst: f64 = 0.0;
    for alpha_deg in [0.0, 0.2, 3.0, 8.0] {
        for load in [10e3, 150e3] {
            let ((d1, c1), (d2, c2)) = (
                delta(&fine, alpha_deg, load),
                delta(&finer, alpha_deg, load),
            );
            let change = (d1 / d2 - 1.0).abs();
            println!(
                "alpha {alpha_deg:4.1} deg, {load:>8} N: delta {d1:.6e} ({c1} cells) -> {d2:.6e} ({c2} cells): {:.3} %",
                100.0 * change
            );
            worst = worst.max(change);
        }
    }
    assert!(worst < 0.005, "largest change {:.3} %", 100.0 * worst);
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

/// The fine default mesh (CG), as the sweep uses it (warm-started along the loads): delta_e
/// within 0.5 % of a sweep on a mesh 4x finer in each direction, over the flat region of the
/// paper's table (alpha -6..6 deg by 0.2 deg, 10 to 250 kN).
#[test]
#[ignore = "convergence study: a minute; run scripts/convergence.sh"]
fn fine_default_mesh_is_within_half_a_percent_of_a_4x_finer_mesh() {
    use contact_precompute::sweep::{run_sweep, SolverSpec, SweepOptions, SweepPlan};
    let scratch = tables::test_support::TempDir::new("cp-convergence");
    let dir = scratch.path();
    let plan = |refine: u32| {
        let mut case = CaseSettings::default();
        case.mesh.cells_across *= refine;
        case.mesh.edge_cells_across *= refine;
        case.mesh.cells_along *= refine;
        SweepPlan {
            geometry: Geometry::paper(),
            angles_rad: (0..=60)
                .map(|k| (-6.0 + 0.2 * k as f64).to_radians())
                .collect(),
            loads_n: vec![10e3, 40e3, 70e3, 100e3, 130e3, 160e3, 190e3, 220e3, 250e3],
            case,
            solver: SolverSpec {
                kind: tables::SolverKind::Cg,
                qp: Default::default(),
                cg: Default::default(),
            },
        }
    };
    let sweep = |refine: u32| {
        let options = SweepOptions {
            out: dir.join(format!("r{refine}.rmct")),
            ..Default::default()
        };
        run_sweep(&plan(refine), &options).unwrap().table
    };
    let (fine, reference) = (sweep(1), sweep(4));
    let mut histogram = [0usize; 5];
    let (mut worst, mut at) = (0.0f64, 0);
    for (k, (a, b)) in fine.cases.iter().zip(&reference.cases).enumerate() {
        let error = (a.elastic_approach_m / b.elastic_approach_m - 1.0).abs();
        histogram[((error / 0.001) as usize).min(4)] += 1;
        if error > worst {
            (worst, at) = (error, k);
        }
    }
    let nl = fine.loads_n.len();
    println!(
        "cases by mesh error: <0.1 %: {}, 0.1-0.2 %: {}, 0.2-0.3 %: {}, 0.3-0.4 %: {}, >=0.4 %: {}",
        histogram[0], histogram[1], histogram[2], histogram[3], histogram[4]
    );
    println!(
        "largest {:.3} % at alpha {:.1} deg, {} N",
        100.0 * worst,
        fine.angles_rad[at / nl].to_degrees(),
        fine.loads_n[at % nl]
    );
    assert!(worst < 0.005);
}
