//! Profiling aid: 20 CG solves of the 256 x 256 Hertz problem (run under `perf record`);
//! with `CG_ITERS=1` set it also prints the iterations of each solve.
//! `cg_profile N REPEATS`: REPEATS solves on N x N instead (e.g. `cg_profile 1024 1`).
use contact_precompute::case::ContactModel;
use contact_precompute::mesh::{BoundingBox, Grid};
use contact_precompute::problem::{ContactProblem, ContactSolver};
use contact_precompute::solver::{CgSettings, CgSolver};
use tables::{Geometry, WheelSurface};
fn main() {
    let arg = |i: usize, default: usize| {
        std::env::args()
            .nth(i)
            .map_or(default, |a| a.parse().expect("N and REPEATS are integers"))
    };
    let (cells, repeats) = (arg(1, 256), arg(2, 20) as u32);
    let mut g = Geometry::paper();
    g.surface = WheelSurface::Round;
    let m = ContactModel::new(&g).unwrap();
    let h = m.hertz().solve(1e5).unwrap();
    let (a, b) = (1.25 * h.semi_axis_x_m, 1.25 * h.semi_axis_y_m);
    let bbox = BoundingBox {
        x: [-a, a],
        y: [-b, b],
    };
    let grid = Grid::covering(
        &bbox,
        2.0 * a / cells as f64 * (1.0 + 1e-12),
        2.0 * b / cells as f64 * (1.0 + 1e-12),
    );
    let touch = m.geometry().rigid_touch(0.0);
    let p = m.problem(&touch, grid, 1e5, h.approach_m);
    let solver = CgSolver {
        settings: CgSettings {
            tolerance: 1e-8,
            ..Default::default()
        },
    };
    let t = std::time::Instant::now();
    for _ in 0..repeats {
        let fresh = ContactProblem::new(
            p.grid,
            p.gap_m.clone(),
            p.kernel.clone(),
            p.load_n,
            p.approach_scale_m,
        );
        let s = solver.solve(&fresh, None).unwrap();
        if std::env::var_os("CG_ITERS").is_some() {
            eprintln!("{} iterations", s.iterations);
        }
        std::hint::black_box(s);
    }
    println!("{:?} per solve", t.elapsed() / repeats);
}
