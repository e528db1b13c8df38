//! The two solvers on the same contact problems: the matrix-free CG solver agrees with the
//! clarabel QP on the same mesh, and on a fine mesh it reproduces closed-form Hertz.

use contact_precompute::case::{CaseSettings, ContactModel};
use contact_precompute::problem::{ContactProblem, ContactSolution, ContactSolver};
use contact_precompute::solver::{CgSolver, QpSolver};
use tables::{Geometry, WheelSurface};

fn model(surface: WheelSurface) -> ContactModel {
    let mut g = Geometry::paper();
    g.surface = surface;
    ContactModel::new(&g).unwrap()
}

/// The final problem of an adaptive clarabel case: a realistic mesh of at most 1600 cells.
fn problem(m: &ContactModel, alpha_deg: f64, load: f64, cells_across: u32) -> ContactProblem {
    let mut s = CaseSettings {
        mesh: contact_precompute::mesh::MeshSettings::coarse(),
        ..CaseSettings::default()
    };
    s.mesh.cells_across = cells_across;
    let case = m
        .solve_case(&QpSolver::default(), &s, alpha_deg.to_radians(), load)
        .unwrap();
    assert!(case.problem.len() <= 1600, "{} cells", case.problem.len());
    case.problem
}

fn centre_x(p: &ContactProblem, s: &ContactSolution) -> f64 {
    let g = &p.grid;
    let (mut sum, mut sx) = (0.0, 0.0);
    for iy in 0..g.ny {
        for ix in 0..g.nx {
            let v = s.pressure_pa[iy * g.nx + ix];
            sum += v;
            sx += v * g.x(ix);
        }
    }
    sx / sum
}

#[test]
fn cg_agrees_with_clarabel_on_the_same_mesh() {
    let cases = [
        (model(WheelSurface::Round), 0.0, 1e5, 16),
        (model(WheelSurface::Round), 0.0, 1e5, 26),
        (
            model(WheelSurface::FreshFlat { length_m: 0.0927 }),
            0.0,
            1e5,
            12,
        ),
        (
            model(WheelSurface::FreshFlat { length_m: 0.0927 }),
            2.5,
            5e4,
            16,
        ),
        (
            model(WheelSurface::FreshFlat { length_m: 0.0927 }),
            -5.5,
            2e5,
            16,
        ),
        (
            model(WheelSurface::RoundedFlat {
                length_m: 0.15,
                depth_m: 2.15e-3,
            }),
            1.0,
            1e5,
            16,
        ),
    ];
    for (m, alpha, load, n) in cases {
        let p = problem(&m, alpha, load, n);
        let qp = QpSolver::default().solve(&p, None).unwrap();
        let cg = CgSolver::default().solve(&p, None).unwrap();
        let pmax = qp.pressure_pa.iter().fold(0.0f64, |a, &b| a.max(b));
        let dp = qp
            .pressure_pa
            .iter()
            .zip(&cg.pressure_pa)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let dd = (cg.approach_m / qp.approach_m - 1.0).abs();
        let dc = (centre_x(&p, &cg) - centre_x(&p, &qp)).abs() / p.grid.dx;
        println!(
            "alpha {alpha:5} deg, {load:7} N, {:4} cells: delta {dd:.2e} rel, pressure {:.2e} pmax, centre {dc:.2e} dx; iterations qp {} cg {}",
            p.len(),
            dp / pmax,
            qp.iterations,
            cg.iterations
        );
        assert!(dd < 1e-6, "approach differs by {dd:e}");
        assert!(
            dp < 1e-4 * pmax,
            "pressure differs by {:e} of pmax",
            dp / pmax
        );
        assert!(dc < 1e-3, "pressure centre differs by {dc:e} cells");
    }
}

#[test]
fn cg_on_a_fine_mesh_matches_hertz_within_0_3pct() {
    let m = model(WheelSurface::Round);
    let hertz = m.hertz().solve(1e5).unwrap();
    let mut s = CaseSettings {
        mesh: contact_precompute::mesh::MeshSettings::coarse(),
        ..CaseSettings::default()
    };
    s.mesh.cell_size_m = Some([1e-4, 1e-4]);
    let case = m.solve_case(&CgSolver::default(), &s, 0.0, 1e5).unwrap();
    // Semi-axes from the pressure's second moments, <x^2> = a^2 / 5 for Hertz's pressure.
    let (g, p) = (&case.problem.grid, &case.solution.pressure_pa);
    let (mut s0, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for iy in 0..g.ny {
        for ix in 0..g.nx {
            let v = p[iy * g.nx + ix];
            s0 += v;
            sxx += v * g.x(ix).powi(2);
            syy += v * g.y(iy).powi(2);
        }
    }
    let (a, b) = ((5.0 * sxx / s0).sqrt(), (5.0 * syy / s0).sqrt());
    let r = case.result;
    let errors = [
        r.elastic_approach_m / hertz.approach_m - 1.0,
        a / hertz.semi_axis_x_m - 1.0,
        b / hertz.semi_axis_y_m - 1.0,
        r.max_pressure_pa / hertz.max_pressure_pa - 1.0,
    ];
    println!(
        "Hertz, 0.1 mm cells ({} cells): delta {:+.4} %, a {:+.4} %, b {:+.4} %, p0 {:+.4} %",
        r.cells,
        100.0 * errors[0],
        100.0 * errors[1],
        100.0 * errors[2],
        100.0 * errors[3]
    );
    assert!(errors.iter().all(|e| e.abs() < 0.003), "{errors:?}");
}

#[test]
fn cg_warm_start_converges_to_the_same_solution_in_fewer_iterations() {
    let m = model(WheelSurface::FreshFlat { length_m: 0.0927 });
    let p = problem(&m, 3.0, 1e5, 16);
    let cold = CgSolver::default().solve(&p, None).unwrap();
    // Start from the converged field of a nearby load, rescaled by the solver.
    let start: Vec<f64> = cold.pressure_pa.iter().map(|v| 0.8 * v).collect();
    let warm = CgSolver::default().solve(&p, Some(&start)).unwrap();
    assert!((warm.approach_m / cold.approach_m - 1.0).abs() < 1e-8);
    assert!(
        warm.iterations < cold.iterations,
        "{} vs {}",
        warm.iterations,
        cold.iterations
    );
}

#[test]
fn a_tighter_cg_tolerance_takes_more_iterations_and_lands_nearer_clarabel() {
    // The CG's stopping tests are both relative: the force change per iteration and the rms
    // deviation of the gap on the contact set (against the approach). Neither may stop a
    // solve early by round-off, so the error against the exact QP falls with the tolerance.
    let m = model(WheelSurface::FreshFlat { length_m: 0.0927 });
    let p = problem(&m, 2.0, 1e5, 16);
    let qp = QpSolver::default().solve(&p, None).unwrap();
    let cg = |tolerance: f64| {
        let settings = contact_precompute::solver::CgSettings {
            tolerance,
            ..Default::default()
        };
        CgSolver { settings }.solve(&p, None).unwrap()
    };
    let (loose, tight) = (cg(1e-5), cg(1e-10));
    let err = |s: &ContactSolution| (s.approach_m / qp.approach_m - 1.0).abs();
    println!(
        "tolerance 1e-5: {} iterations, delta {:.1e}; 1e-10: {} iterations, delta {:.1e}",
        loose.iterations,
        err(&loose),
        tight.iterations,
        err(&tight)
    );
    assert!(tight.iterations > loose.iterations);
    assert!(err(&tight) < 1e-7, "tight: {:e}", err(&tight));
    assert!(err(&tight) <= err(&loose));
}

/// The CG solver with `preconditioner`, default otherwise.
fn cg_with(preconditioner: contact_precompute::solver::cg::Preconditioner) -> CgSolver {
    CgSolver {
        settings: contact_precompute::solver::CgSettings {
            preconditioner,
            ..Default::default()
        },
    }
}

/// Max |p_a - p_b| / max p_a and the relative approach difference.
fn difference(a: &ContactSolution, b: &ContactSolution) -> (f64, f64) {
    let pmax = a.pressure_pa.iter().fold(0.0f64, |m, &v| m.max(v));
    let dp = a
        .pressure_pa
        .iter()
        .zip(&b.pressure_pa)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    (dp / pmax, (a.approach_m / b.approach_m - 1.0).abs())
}

#[test]
fn preconditioned_cg_matches_the_plain_cg_and_hertz() {
    use contact_precompute::solver::cg::Preconditioner;
    let m = model(WheelSurface::Round);
    let hertz = m.hertz().solve(1e5).unwrap();
    // Two cell sizes (about 24 000 and 48 000 cells) of the CLI's fixed-cell-size path.
    for dx in [1e-4, 7e-5] {
        let mut s = CaseSettings::default();
        s.mesh.cell_size_m = Some([dx, dx]);
        let plain = m
            .solve_case(&cg_with(Preconditioner::None), &s, 0.0, 1e5)
            .unwrap();
        for kind in [Preconditioner::Fourier, Preconditioner::FourierPadded] {
            let p = &plain.problem;
            let pre = cg_with(kind).solve(p, None).unwrap();
            let (dp, dd) = difference(&plain.solution, &pre);
            // Hertz's contact area pi a b against the cells in contact.
            let cells = pre.pressure_pa.iter().filter(|&&v| v > 0.0).count() as f64;
            let area = cells * p.grid.cell_area();
            let ab = std::f64::consts::PI * hertz.semi_axis_x_m * hertz.semi_axis_y_m;
            let p_max = pre.pressure_pa.iter().fold(0.0f64, |a, &v| a.max(v));
            let errors = [p_max / hertz.max_pressure_pa - 1.0, area / ab - 1.0];
            println!(
                "{dx:e} m, {} cells, {kind:?}: {} iterations (none: {}), pressure {dp:.1e} \
                 of pmax, delta {dd:.1e}; vs Hertz p0 {:+.3} %, area {:+.3} %",
                p.len(),
                pre.iterations,
                plain.solution.iterations,
                100.0 * errors[0],
                100.0 * errors[1]
            );
            assert!(dd < 1e-6, "approach differs by {dd:e}");
            assert!(dp < 1e-4, "pressure differs by {dp:e} of pmax");
            assert!(errors[0].abs() < 0.003, "{errors:?}");
            // The area counts whole cells: its error is about a cell row around the ellipse.
            assert!(errors[1].abs() < 0.03, "{errors:?}");
        }
    }
}

#[test]
fn preconditioned_cg_matches_the_plain_cg_on_a_flat() {
    use contact_precompute::solver::cg::Preconditioner;
    // A fresh flat's sharp edges in the patch, on the sweep's automatic CG mesh.
    let m = model(WheelSurface::FreshFlat { length_m: 0.0927 });
    for (alpha, load) in [(0.0, 1e5), (3.0, 5e4)] {
        let case = m
            .solve_case(
                &cg_with(Preconditioner::None),
                &CaseSettings::default(),
                f64::to_radians(alpha),
                load,
            )
            .unwrap();
        for kind in [Preconditioner::Fourier, Preconditioner::FourierPadded] {
            let pre = cg_with(kind).solve(&case.problem, None).unwrap();
            let (dp, dd) = difference(&case.solution, &pre);
            println!(
                "flat, alpha {alpha} deg, {load} N, {} cells, {kind:?}: {} iterations (none: \
                 {}), pressure {dp:.1e} of pmax, delta {dd:.1e}",
                case.problem.len(),
                pre.iterations,
                case.solution.iterations
            );
            assert!(dd < 1e-6, "approach differs by {dd:e}");
            assert!(dp < 1e-4, "pressure differs by {dp:e} of pmax");
        }
    }
}
