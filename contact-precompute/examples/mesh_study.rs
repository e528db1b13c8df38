//! Mesh study for the fine default: delta_e of representative cases for a mesh rule and for
//! the same rule with twice the cells in each direction, with the CG solver.
//! `cargo run --release -p contact-precompute --example mesh_study -- CELLS_ACROSS CELLS_ALONG MAX_ASPECT`
//! (defaults 16 64 4). The sweep-level study is the ignored test
//! `fine_default_mesh_is_within_half_a_percent_of_a_4x_finer_mesh` in tests/convergence.rs.
use contact_precompute::case::{CaseSettings, ContactModel};
use contact_precompute::solver::CgSolver;
use tables::Geometry;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: u32 = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(16);
    let along: u32 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(64);
    let asp: f64 = args.get(3).map(|s| s.parse().unwrap()).unwrap_or(4.0);
    let m = ContactModel::new(&Geometry::paper()).unwrap();
    let mut worst: f64 = 0.0;
    let all = [
        (0.2, 1e4),
        (0.4, 5e4),
        (5.2, 1e4),
        (0.0, 1e4),
        (0.0, 1e5),
        (0.0, 2.5e5),
        (0.1, 1e5),
        (0.2, 1e5),
        (0.3, 2.5e5),
        (0.5, 2.5e5),
        (1.0, 1e4),
        (2.0, 1e5),
        (5.0, 1e5),
        (5.2, 1e5),
        (5.3, 5e4),
        (5.5, 2.5e5),
        (6.0, 1e5),
        (8.0, 1e4),
    ];
    let only: Option<Vec<f64>> = std::env::var("ANGLES")
        .ok()
        .map(|s| s.split(',').map(|v| v.parse().unwrap()).collect());
    for &(a, f) in all
        .iter()
        .filter(|(a, _)| only.as_ref().is_none_or(|o| o.contains(a)))
    {
        let mut s = CaseSettings::default();
        s.mesh.cells_across = n;
        s.mesh.cells_along = along;
        s.mesh.max_aspect = asp;
        let t = std::time::Instant::now();
        let c1 = m
            .solve_case(&CgSolver::default(), &s, f64::to_radians(a), f)
            .unwrap();
        let t1 = t.elapsed();
        s.mesh.cells_across = 2 * n;
        s.mesh.cells_along = 2 * along;
        let c2 = m
            .solve_case(&CgSolver::default(), &s, f64::to_radians(a), f)
            .unwrap();
        let ch = (c1.result.elastic_approach_m / c2.result.elastic_approach_m - 1.0).abs();
        s.mesh.cells_across = 4 * n;
        s.mesh.cells_along = 4 * along;
        let c4 = m
            .solve_case(&CgSolver::default(), &s, f64::to_radians(a), f)
            .unwrap();
        let err = (c1.result.elastic_approach_m / c4.result.elastic_approach_m - 1.0).abs();
        worst = worst.max(err);
        println!("alpha {a:4} F {f:7}: cells {:6} ({:2} solves, {:6.1} ms): halving change {:.3} %, vs 4x finer ({} cells) {:.3} %", c1.result.cells, c1.solves, t1.as_secs_f64() * 1e3, 100.0 * ch, c4.result.cells, 100.0 * err);
    }
    println!(
        "worst difference from the 4x finer mesh {:.3} %",
        100.0 * worst
    );
}
