//! Wall time of the benchmark scenario (SPEC §8: "faster than real time on one core").
//!
//! Cases, each 1 s simulated at 100 km/h (27.8 m of travel) with Hertz contact and the
//! benchmark's rounded flat (150 mm x 2.15 mm) on wheel 1, contact forces sampled at the default
//! 20 kHz, each track with two integrators: `tsit5` (the explicit Runge–Kutta at rtol 1e-6,
//! atol 1e-9, max step 0.2 ms) and `exponential` (the default for linear tracks, at its
//! defaults; [`sim_core::model::exponential`]):
//!
//! | case | track | rail modes |
//! | --- | --- | --- |
//! | `wheelset` | the benchmark at the defaults: 51 sleepers, 32.5 m | auto (6 kHz) |
//! | `wheelset-90` | the same with the paper's 90 modes (2.1 kHz) | 90 |
//! | `wheelset-plain` | 90 modes without the static correction (the paper's plain modal rail) | 90 |
//! | `car` | 101 sleepers, 65 m (*), the defaults | auto (6 kHz) |
//!
//! (*) The car's wheelsets span 20.5 m: with the rear wheelset starting mid third bay, 1 s at
//! 100 km/h needs 1.6 + 20.5 + 27.8 m of rail, more than the benchmark's 32.5 m; 101 sleepers
//! (65 m) hold it.
//!
//! What is timed: the time integration from the static equilibrium (built and solved before the
//! clock starts), with an observer that evaluates the forces at every output sample
//! (`Model::evaluate_forces`) and stores the contact forces in memory, as `simulate::run` does, but
//! writes no `history.csv` (the row formatting and writing cost is measured separately, once, in
//! the table: the `simulate::run` row, which writes history.csv and summary.json to a temporary
//! folder). The integration is single-threaded. The dense loops use AVX2 + FMA where the CPU has
//! them (`sim_core::numeric::kernels`, chosen at run time; the table's first line says which); the
//! table's `wheelset, portable kernels` row runs the wheelset again with the portable (SSE2)
//! kernels, a baseline measured in the same process.
//!
//! Run: `cargo bench -p sim-core --bench simulate`. A table (one run per case) is printed
//! first; then criterion measures each case with 10 samples of one run each
//! (`cargo bench -p sim-core --bench simulate -- wheelset` for one case).

use std::hint::black_box;
use std::ops::ControlFlow;
use std::time::{Duration, Instant};

use criterion::{Criterion, SamplingMode};
use sim_core::integrate::{integrate, Method, OdeSystem, Stats, TimeSpan};
use sim_core::io::simulate::{resolved_method, run, RunOptions};
use sim_core::model::exponential;
use sim_core::model::Model;
use sim_core::numeric::kernels;
use sim_core::run::scenario::Scenario;
use sim_core::run::Forces;
use sim_core::vehicle::VehicleKind;

/// Simulated time of every case (s).
const SIMULATED_S: f64 = 1.0;

/// The scenario of a case `track/method`: track `wheelset`, `wheelset-90`, `wheelset-plain`,
/// `car`; method `tsit5` (the explicit Runge–Kutta) or `exponential`.
fn scenario(case: &str) -> Scenario {
    let (track, method) = case.split_once('/').expect("track/method");
    let mut s = Scenario::benchmark();
    s.output.plots = false;
    s.run.speed_kmh = 100.0;
    s.run.duration_s = Some(SIMULATED_S);
    match track {
        "wheelset" => {}
        "wheelset-90" => s.track.rail_modes = 90.into(),
        "wheelset-plain" => {
            s.track.rail_modes = 90.into();
            s.track.rail_static_correction = false;
        }
        "car" => {
            s.vehicle.kind = VehicleKind::Car;
            s.track.sleepers = 101;
            s.output.rail_seat_sleepers = vec![51];
        }
        _ => unreachable!("unknown case {case}"),
    }
    match method {
        "tsit5" => {
            s.solver.method = Method::Tsit5;
            s.solver.tsit5.rtol = 1e-6;
            s.solver.tsit5.atol = 1e-9;
            s.solver.tsit5.max_step_s = 2e-4;
        }
        "exponential" => s.solver.method = Method::Exponential,
        _ => unreachable!("unknown method {case}"),
    }
    s
}

/// A built model and its static equilibrium (not timed).
struct Prepared {
    scenario: Scenario,
    model: Model,
    y0: Vec<f64>,
}

fn prepare(case: &str) -> Prepared {
    let scenario = scenario(case);
    let mut model = Model::new(&scenario).expect("valid benchmark scenario");
    model
        .check_wheels_on_the_track(SIMULATED_S)
        .expect("the track holds the whole run");
    let y0 = model
        .static_equilibrium()
        .expect("static equilibrium")
        .state;
    Prepared {
        scenario,
        model,
        y0,
    }
}

/// One timed run: the integration with in-memory outputs. Returns the work counters and the
/// largest contact force.
fn simulate(p: &mut Prepared) -> (Stats, f64) {
    let dt = 1.0 / p.scenario.run.output_rate_hz;
    let span = TimeSpan::new(0.0, SIMULATED_S, dt);
    let nw = p.model.wheel_count();
    let mut forces = Vec::with_capacity(nw * (span.sample_count() as usize + 1));
    let method = resolved_method(&p.model, p.scenario.solver.method);
    let out = if method == Method::Exponential {
        let mut observer = |_: &Model, _t: f64, f: &Forces| {
            forces.extend_from_slice(&f.contact_n);
            ControlFlow::Continue(())
        };
        exponential::integrate(
            &mut p.model,
            &p.scenario.solver,
            &span,
            &p.y0,
            &mut observer,
        )
    } else {
        let mut observer = |m: &mut Model, t: f64, y: &[f64]| {
            m.evaluate_forces(t, y);
            forces.extend_from_slice(&m.forces.contact_n);
            ControlFlow::Continue(())
        };
        let mut settings = p.scenario.solver.clone();
        settings.method = method;
        integrate(&mut p.model, &settings, &span, &p.y0, &mut observer)
    }
    .expect("the benchmark run finishes");
    let peak = forces.iter().fold(0.0f64, |m, &f| m.max(f));
    (out.stats, black_box(peak))
}

const CASES: [&str; 8] = [
    "wheelset/tsit5",
    "wheelset/exponential",
    "wheelset-90/tsit5",
    "wheelset-90/exponential",
    "wheelset-plain/tsit5",
    "wheelset-plain/exponential",
    "car/tsit5",
    "car/exponential",
];

/// One timed run of `case`, printed as a table row labelled `label`.
fn table_row(case: &str, label: &str) {
    let mut p = prepare(case);
    let states = p.model.dim();
    let started = Instant::now();
    let (stats, peak) = simulate(&mut p);
    let wall = started.elapsed().as_secs_f64();
    println!(
        "{:<28} {:>7} {:>8} {:>9} {:>10.3} {:>10.3} {:>14.3}",
        label,
        states,
        stats.accepted_steps,
        stats.rhs_evals,
        peak / 1e3,
        wall,
        SIMULATED_S / wall
    );
}

fn table() {
    println!(
        "\nkernels: {}",
        if kernels::simd_enabled() {
            "AVX2 + FMA"
        } else {
            "portable (no AVX2 + FMA on this CPU)"
        }
    );
    println!(
        "{:<28} {:>7} {:>8} {:>9} {:>10} {:>10} {:>14}",
        "case (1 s at 100 km/h)", "states", "steps", "rhs", "peak kN", "wall s", "sim s / wall s"
    );
    // RAILMODAL_BENCH_FILTER=wheelset/ runs the table's rows with that substring only.
    let filter = std::env::var("RAILMODAL_BENCH_FILTER").unwrap_or_default();
    for case in CASES.iter().filter(|c| c.contains(filter.as_str())) {
        table_row(case, case);
    }
    // The same-run baseline of the kernels: the wheelset with the portable (SSE2) ones.
    if kernels::simd_enabled() && "wheelset-90/tsit5, portable".contains(filter.as_str()) {
        kernels::force_portable(true);
        table_row("wheelset-90/tsit5", "wheelset-90/tsit5, portable");
        kernels::force_portable(false);
    }
    // The whole library run, with history.csv (20 kHz) and summary.json.
    let s = scenario("wheelset/exponential");
    let dir = std::env::temp_dir().join(format!("railmodal-bench-simulate-{}", std::process::id()));
    let started = Instant::now();
    let r = run(
        &s,
        &RunOptions {
            out: dir.clone(),
            ..Default::default()
        },
    )
    .expect("the benchmark run finishes");
    let total = started.elapsed().as_secs_f64();
    println!(
        "{:<28} {:>7} {:>8} {:>9} {:>10.1} {:>10.3} {:>14.3}   (integration + CSV {:.3} s; \
         model, modes, static solve {:.3} s)",
        "wheelset, simulate::run",
        r.summary.states,
        r.summary.steps,
        r.summary.rhs_evaluations,
        r.summary.peak_contact_force_n[0] / 1e3,
        total,
        SIMULATED_S / total,
        r.summary.wall_time_s,
        total - r.summary.wall_time_s
    );
    std::fs::remove_dir_all(&dir).ok();
    println!();
}

fn main() {
    let mut c = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(1))
        .measurement_time(Duration::from_secs(1))
        .configure_from_args();
    // The table unless criterion is only listing or filtering to a case.
    if !std::env::args().any(|a| a == "--list") {
        table();
    }
    // RAILMODAL_BENCH_TABLE_ONLY=1: the table only, no criterion runs.
    if std::env::var_os("RAILMODAL_BENCH_TABLE_ONLY").is_some() {
        return;
    }
    let mut group = c.benchmark_group("simulate 1 s at 100 km/h");
    group.sampling_mode(SamplingMode::Flat);
    for case in CASES {
        let mut p = prepare(case);
        group.bench_function(case, |b| b.iter(|| simulate(&mut p)));
    }
    group.finish();
    c.final_summary();
}
