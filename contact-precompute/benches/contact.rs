//! Contact-solver benchmarks (SPEC §8, issue "fast solver"): run `cargo bench -p
//! contact-precompute`, then `scripts/bench-table.sh` for the table of docs/performance.md.
//!
//! - `cg_solve/N`: one CG solve of the Hertz problem (round wheel, 100 kN) on about N cells;
//! - `cg_vs_qp/{cg,qp}/N`: both solvers on the same problem of N cells;
//! - `hertz_256`: a free (non-periodic) Hertz solve on a 256 x 256 grid to relative
//!   tolerance 1e-8, one core;
//! - `cg_precond/{none,fourier}/N`: the free Hertz solve on N x N (N = 128, 256, 512) without
//!   and with the Fourier preconditioner (tol 1e-8, one core above, all cores from 2^17 cells);
//! - `sweep/threads/T`: a 21-angle x 5-load CG sweep of the paper's flat with T threads.
//!
//! `CG_PROBE=N[,REPEATS] cargo bench -p contact-precompute --bench contact` instead solves the
//! free Hertz problem on N x N REPEATS times (default 3) for each preconditioner, alternating,
//! and prints iterations, the best and median time and the differences between the solutions
//! (for sizes criterion's ten samples would make slow, such as 1024).

use contact_precompute::case::{CaseSettings, ContactModel};
use contact_precompute::mesh::{BoundingBox, Grid};
use contact_precompute::problem::{ContactProblem, ContactSolver};
use contact_precompute::solver::cg::Preconditioner;
use contact_precompute::solver::{CgSettings, CgSolver, QpSolver};
use contact_precompute::sweep::{run_sweep, SolverSpec, SweepOptions, SweepPlan};
use criterion::{criterion_group, BenchmarkId, Criterion};
use std::hint::black_box;
use tables::{Geometry, SolverKind, WheelSurface};

fn round_wheel() -> ContactModel {
    let mut g = Geometry::paper();
    g.surface = WheelSurface::Round;
    ContactModel::new(&g).unwrap()
}

/// The Hertz problem at 100 kN on an nx x ny grid over a box 1.25 times the Hertz patch.
fn hertz_problem(m: &ContactModel, nx: usize, ny: usize) -> ContactProblem {
    let h = m.hertz().solve(1e5).unwrap();
    let (a, b) = (1.25 * h.semi_axis_x_m, 1.25 * h.semi_axis_y_m);
    let bbox = BoundingBox {
        x: [-a, a],
        y: [-b, b],
    };
    let grid = Grid::covering(
        &bbox,
        2.0 * a / nx as f64 * (1.0 + 1e-12),
        2.0 * b / ny as f64 * (1.0 + 1e-12),
    );
    let touch = m.geometry().rigid_touch(0.0);
    m.problem(&touch, grid, 1e5, h.approach_m)
}

/// Grid of about `cells` cells with the Hertz patch's aspect ratio.
fn shape(cells: usize) -> (usize, usize) {
    let ratio = 7.458 / 5.308;
    let ny = ((cells as f64 / ratio).sqrt()).round() as usize;
    ((cells as f64 / ny as f64).round() as usize, ny)
}

fn cg_scaling(c: &mut Criterion) {
    let m = round_wheel();
    let mut group = c.benchmark_group("cg_solve");
    group.sample_size(10);
    for cells in [1024, 4096, 16384, 65536] {
        let (nx, ny) = shape(cells);
        let p = hertz_problem(&m, nx, ny);
        p.convolution();
        let s = CgSolver::default().solve(&p, None).unwrap();
        eprintln!(
            "cg_solve/{cells}: {nx} x {ny} = {} cells, {} iterations",
            p.len(),
            s.iterations
        );
        group.bench_with_input(BenchmarkId::from_parameter(cells), &p, |bench, p| {
            bench.iter(|| CgSolver::default().solve(black_box(p), None).unwrap())
        });
    }
    group.finish();
}

fn cg_vs_qp(c: &mut Criterion) {
    let m = round_wheel();
    let mut group = c.benchmark_group("cg_vs_qp");
    group.sample_size(10);
    for (nx, ny) in [(24, 17), (36, 25), (47, 34)] {
        let p = hertz_problem(&m, nx, ny);
        let cells = p.len();
        group.bench_with_input(BenchmarkId::new("cg", cells), &p, |bench, p| {
            bench.iter(|| CgSolver::default().solve(black_box(p), None).unwrap())
        });
        group.bench_with_input(BenchmarkId::new("qp", cells), &p, |bench, p| {
            bench.iter(|| QpSolver::default().solve(black_box(p), None).unwrap())
        });
    }
    group.finish();
}

fn hertz_256(c: &mut Criterion) {
    let m = round_wheel();
    let p = hertz_problem(&m, 256, 256);
    let solver = CgSolver {
        settings: CgSettings {
            tolerance: 1e-8,
            ..CgSettings::default()
        },
    };
    let s = solver.solve(&p, None).unwrap();
    let hertz = m.hertz().solve(1e5).unwrap();
    eprintln!(
        "hertz_256: {} iterations, approach error {:+.4} %",
        s.iterations,
        100.0 * (s.approach_m / hertz.approach_m - 1.0)
    );
    let mut group = c.benchmark_group("hertz_256");
    group.sample_size(10);
    group.bench_function("cg_tol_1e-8", |bench| {
        bench.iter(|| {
            // Include planning the FFT of the kernel: a fresh problem per solve.
            let fresh = ContactProblem::new(
                p.grid,
                p.gap_m.clone(),
                p.kernel.clone(),
                p.load_n,
                p.approach_scale_m,
            );
            solver.solve(black_box(&fresh), None).unwrap()
        })
    });
    group.finish();
}

fn sweep_threads(c: &mut Criterion) {
    let plan = SweepPlan {
        geometry: Geometry::paper(),
        angles_rad: (0..21).map(|k| (-10.0 + k as f64).to_radians()).collect(),
        loads_n: vec![10e3, 40e3, 100e3, 170e3, 250e3],
        case: CaseSettings::default(),
        solver: SolverSpec {
            kind: SolverKind::Cg,
            qp: Default::default(),
            cg: Default::default(),
        },
    };
    let dir = std::env::temp_dir().join(format!("cp-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut group = c.benchmark_group("sweep");
    group.sample_size(10);
    for threads in [1, 2] {
        group.bench_with_input(
            BenchmarkId::new("threads", threads),
            &threads,
            |bench, &t| {
                bench.iter(|| {
                    let out = dir.join(format!("t{t}.rmct"));
                    let options = SweepOptions {
                        out,
                        threads: Some(t),
                        ..Default::default()
                    };
                    run_sweep(&plan, &options).unwrap()
                })
            },
        );
    }
    group.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

/// The solver with `preconditioner` at tolerance 1e-8.
fn cg_with(preconditioner: Preconditioner) -> CgSolver {
    CgSolver {
        settings: CgSettings {
            tolerance: 1e-8,
            preconditioner,
            ..CgSettings::default()
        },
    }
}

const PRECONDITIONERS: [(&str, Preconditioner); 3] = [
    ("none", Preconditioner::None),
    ("fourier", Preconditioner::Fourier),
    ("fourier_padded", Preconditioner::FourierPadded),
];

fn cg_precond(c: &mut Criterion) {
    let m = round_wheel();
    let mut group = c.benchmark_group("cg_precond");
    group.sample_size(10);
    for n in [128, 256, 512] {
        let p = hertz_problem(&m, n, n);
        p.convolution();
        for (name, kind) in &PRECONDITIONERS[..2] {
            let s = cg_with(*kind).solve(&p, None).unwrap();
            eprintln!("cg_precond/{name}/{n}: {} iterations", s.iterations);
            group.bench_with_input(BenchmarkId::new(*name, n), &p, |bench, p| {
                bench.iter(|| cg_with(*kind).solve(black_box(p), None).unwrap())
            });
        }
    }
    group.finish();
}

/// The `CG_PROBE` mode (see the module documentation).
fn probe(spec: &str) {
    let fields: Vec<&str> = spec.split(',').map(str::trim).collect();
    let number = |i: usize, default: usize| {
        fields
            .get(i)
            .map_or(default, |v| v.parse().expect("CG_PROBE=N[,R[,NAME]]"))
    };
    let (n, repeats) = (number(0, 256), number(1, 3));
    // A third field runs that preconditioner alone (for callgrind).
    let only: Vec<_> = PRECONDITIONERS
        .iter()
        .filter(|(name, _)| fields.get(2).is_none_or(|o| o == name))
        .copied()
        .collect();
    let m = round_wheel();
    let p = hertz_problem(&m, n, n);
    let hertz = m.hertz().solve(1e5).unwrap();
    p.convolution();
    let mut times = vec![Vec::new(); only.len()];
    let mut solutions = Vec::new();
    for r in 0..repeats {
        for (k, (_, kind)) in only.iter().enumerate() {
            let t = std::time::Instant::now();
            let s = cg_with(*kind).solve(&p, None).unwrap();
            times[k].push(t.elapsed().as_secs_f64());
            if r == 0 {
                solutions.push(s);
            }
        }
    }
    // The error of each against a tight solve (tolerance 1e-13, the old path).
    let mut tight = cg_with(Preconditioner::None);
    tight.settings.tolerance = 1e-13;
    let reference = tight.solve(&p, None).unwrap();
    let p_ref = reference.pressure_pa.iter().fold(0.0f64, |a, &v| a.max(v));
    for (k, (name, _)) in only.iter().enumerate() {
        let s = &solutions[k];
        times[k].sort_by(f64::total_cmp);
        let p_max = s.pressure_pa.iter().fold(0.0f64, |a, &v| a.max(v));
        let dp = s
            .pressure_pa
            .iter()
            .zip(&reference.pressure_pa)
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
        let cells = |s: &contact_precompute::problem::ContactSolution| {
            s.pressure_pa.iter().filter(|&&v| v > 0.0).count()
        };
        println!(
            "{n}x{n} {name:>15}: {:>4} iterations, best {:.4} s, median {:.4} s; \
             p_max vs Hertz {:+.4} %, approach vs Hertz {:+.5} %, \
             max|p - p_tight| / p_max {:.2e}, approach vs tight {:.1e}, contact cells {} \
             (tight: {})",
            s.iterations,
            times[k][0],
            times[k][times[k].len() / 2],
            100.0 * (p_max / hertz.max_pressure_pa - 1.0),
            100.0 * (s.approach_m / hertz.approach_m - 1.0),
            dp / p_ref,
            (s.approach_m / reference.approach_m - 1.0).abs(),
            cells(s),
            cells(&reference),
        );
    }
}

criterion_group!(
    benches,
    hertz_256,
    cg_scaling,
    cg_precond,
    cg_vs_qp,
    sweep_threads
);

fn main() {
    if let Ok(spec) = std::env::var("CG_PROBE") {
        probe(&spec);
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
