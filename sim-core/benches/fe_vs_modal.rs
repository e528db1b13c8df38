//! Modal against FE in the time domain at matched accuracy (SPEC §8: "far faster than the FE
//! reference at the same accuracy").
//!
//! The cases: the benchmark scenario's rounded flat (150 mm × 2.15 mm, Hertz, one wheelset) at
//! 100 km/h and 50 km/h striking over a sleeper, and at 100 km/h mid-bay, from 0.35 m before
//! the flat's centre to 0.35 m after it (one impact), the contact force sampled at the default 20 kHz (the FE step divides the output
//! interval, so a finer output grid would cap the FE step and penalise it). Each model is run
//! at a resolution converged to 1 % on the (sampled) peak contact force *in its own
//! discretisation*:
//!
//! - modal, as the FE below: starting from the exponential integrator's `force_rtol` 0.1
//!   (`rtol` 1e-3, `atol` 1e-6 m) and rail and sleeper modes up to 3 kHz, the three
//!   tolerances are cut 10x together and
//!   the bandwidth raised a rung (3, 4.5, 6, 9 kHz) until neither changes the peak by 1 % or
//!   more; the converged rung is the coarsest one whose both refinements change it by less
//!   than 1 %. The defaults (modes to 6 kHz, `force_rtol` 1e-3, converged much tighter than
//!   1 %) are timed too, and checked against a finer modal model (modes up to 9 kHz,
//!   exponential rtol 1e-8, force_rtol 1e-5);
//! - FE: starting from 8 rail elements per bay and one step per output sample (50 µs), the
//!   step is halved and the mesh doubled until neither changes the peak by 1 % or more (the
//!   refinement that changes it most is taken first); the converged pair is the coarsest one
//!   whose both refinements change it by less than 1 %.
//!
//! Then the whole benchmark run (1 s at 100 km/h, 27.8 m) with each model at its converged
//! setting. The speed ratios are given against both modal settings: at its defaults, and
//! converged to 1 % (the "matched accuracy").
//!
//! Every timed run starts as a fresh process would (`sim_core::model::forget_shared_data`):
//! the modal run builds its rail modes, step tables and static state, not those of the run
//! before (an impact study's runs on one track share them: the study bench).
//!
//! Each run is the whole `simulate::run` (plots off); "integration" is its `wall_time_s` (the
//! time stepping with the history written at every sample), "total" adds building the model
//! (modes or FE matrices and factorisation) and the static solve. The speed ratio is FE over
//! modal on the integration and on the total. The integration is single-threaded; both models
//! write `history.csv` on a thread of their own (`sim_core::io::history_csv`). Both models
//! share the machine with whatever else runs: compare rows of one run of the table, not
//! across runs.
//!
//! Run: `cargo bench -p sim-core --bench fe_vs_modal` (about 10 s on a quiet 2-core AMD EPYC
//! once built, 2026-12-25).
//!
//! # Measured before the exponential integrator and the bandwidth rule (release build, 2 shared cores, AVX2 + FMA kernels; wall times are noisy, the
//! # ratios are what to read)
//!
//! | case | modal (90 modes, static correction, rtol 1e-6) | FE converged to 1 % | FE / modal, integration (total) |
//! | --- | --- | --- | --- |
//! | flat, 100 km/h, 0.7 m | 336.62 kN; 202 steps; 0.018 s (total 0.268 s) | h 50 µs, 8/bay: 341.45 kN; 504 steps; 0.097 s (0.103 s) | 5.5 (0.4) |
//! | flat, 50 km/h, 0.7 m | 221.95 kN; 388 steps; 0.034 s (0.273 s) | h 50 µs, 8/bay: 222.60 kN; 1008 steps; 0.194 s (0.199 s) | 5.7 (0.7) |
//! | benchmark, 1 s at 100 km/h | 333.27 kN; 7 649 steps; 0.662 s (0.904 s) | h 50 µs, 8/bay: 339.61 kN; 20 000 steps; 4.03 s (4.03 s) | 6.1 (4.5) |
//!
//! The FE ladder at 100 km/h: 8/bay, h = 50 µs → 25 µs: −0.25 %; → 16/bay: −0.43 % (50 km/h:
//! +0.13 %, −0.08 %): converged at the first rung. The modal peak (rtol 1e-6 → 1e-8: 0.00 %)
//! is 1.4 % (100 km/h) and 0.3 % (50 km/h) below that FE one, 1.9 % on the whole run: matched
//! accuracy within the 2 % of SPEC §7.
//!
//! **FE / modal at matched accuracy is about 6 (integration), short of the 20x target**, and
//! not for want of a fair baseline: the track is one-dimensional, so the FE's effective matrix
//! keeps a half-bandwidth of 19 whatever the mesh, factored once, and one step (a banded
//! back-substitution plus the contact iteration on ~4 500 DOFs) costs about 200 µs, while the
//! implicit rule takes the 50 µs steps the impact needs. The modal model takes 131 µs steps on
//! average (set by the explicit method's stability on the 2.1–2.3 kHz top modes), each seven
//! right-hand sides of ~36 k multiply–adds (~12 µs each with AVX2 + FMA). Building the modal
//! model (modes, tables, the static correction) and its static solve take 0.24 s, more than a
//! short impact run's integration: on the 0.7 m cases the FE is the faster in total.

use std::time::Instant;

use sim_core::io::simulate::{run, RunOptions};
use sim_core::run::scenario::FeSettings;
use sim_core::run::scenario::{Scenario, TrackModel};

/// The impact case at `speed_kmh`, the flat striking `phase` of a bay past sleeper 26.
fn case(speed_kmh: f64, phase: f64) -> Scenario {
    let mut s = Scenario::benchmark();
    let x = s.irregularity.flat.position_m + phase * s.track.sleeper_spacing_m;
    s.irregularity.flat.position_m = x;
    s.run.speed_kmh = speed_kmh;
    s.run.start_m = Some(x - 0.35);
    s.run.to_m = Some(x + 0.35);
    s.output.plots = false;
    s
}

/// One run's peak force of wheel 1 (N), integration and total wall times (s), steps.
struct Timing {
    peak: f64,
    integration: f64,
    total: f64,
    steps: u64,
}

fn time(s: &Scenario) -> Timing {
    let out = std::env::temp_dir().join(format!(
        "railmodal-bench-fe-vs-modal-{}",
        std::process::id()
    ));
    // Every run as a fresh process would: no rail modes, step tables or static state kept
    // from the run before.
    sim_core::model::forget_shared_data();
    let started = Instant::now();
    let r = run(
        s,
        &RunOptions {
            out: out.clone(),
            ..Default::default()
        },
    )
    .expect("the case runs");
    let total = started.elapsed().as_secs_f64();
    std::fs::remove_dir_all(&out).ok();
    Timing {
        peak: r.summary.peak_contact_force_n[0],
        integration: r.summary.wall_time_s,
        total,
        steps: r.summary.steps,
    }
}

fn row(label: &str, t: &Timing, reference: Option<f64>) {
    let change = reference.map_or(String::new(), |p| {
        format!("{:+.2} %", 100.0 * (t.peak / p - 1.0))
    });
    println!(
        "{label:<34} {:>10.2} {:>10} {:>8} {:>12.3} {:>10.3}",
        t.peak * 1e-3,
        change,
        t.steps,
        t.integration,
        t.total
    );
}

/// The modal ladder's rail and sleeper bandwidths (Hz): the SPEC's 3 kHz to 9 kHz.
const BANDWIDTHS_HZ: [f64; 4] = [3000.0, 4500.0, 6000.0, 9000.0];

/// The modal model at rung (`k`, `j`) of its ladder: `force_rtol` 10^(−1−k) with `rtol`
/// 10^(−3−k) and `atol` 10^(−6−k) m (rung 2 is the default 1e-3, 1e-5, 1e-8 m), modes up to
/// `BANDWIDTHS_HZ[j]`.
fn modal_at(base: &Scenario, k: i32, j: usize) -> Scenario {
    let mut s = base.clone();
    s.solver.exponential.force_rtol = 10f64.powi(-1 - k);
    s.solver.exponential.rtol = 10f64.powi(-3 - k);
    s.solver.exponential.atol = 10f64.powi(-6 - k);
    s.track.bandwidth_hz = BANDWIDTHS_HZ[j];
    s
}

fn modal_label(k: i32, j: usize) -> String {
    format!(
        "modal force_rtol 1e{}, {:.1} kHz",
        -1 - k,
        BANDWIDTHS_HZ[j] * 1e-3
    )
}

/// The modal ladder (module docs): from `force_rtol` 0.1 and modes to 3 kHz, the tolerances
/// cut 10x a rung or the bandwidth raised one.
fn converge_modal(base: &Scenario) -> ((i32, usize), Timing) {
    converge(
        (0, 0),
        |(k, j)| {
            [
                Some((k + 1, j)),
                (j + 1 < BANDWIDTHS_HZ.len()).then_some((k, j + 1)),
            ]
        },
        |(k, j)| modal_at(base, k, j),
        |(k, j)| modal_label(k, j),
    )
}

/// The modal model refined: every mode up to 9 kHz, the exponential integrator at tight
/// tolerances.
fn finer_modal(base: &Scenario) -> Scenario {
    let mut s = base.clone();
    s.track.bandwidth_hz = 9000.0;
    s.solver.exponential.rtol = 1e-8;
    s.solver.exponential.atol = 1e-11;
    s.solver.exponential.force_rtol = 1e-5;
    s
}

fn fe(base: &Scenario, step_s: f64, elements_per_bay: usize) -> Scenario {
    let mut s = base.clone();
    s.run.model = TrackModel::Fe;
    s.fe = FeSettings {
        time_step_s: step_s,
        elements_per_bay,
        ..FeSettings::default()
    };
    s
}

/// The FE ladder (module docs): from 8 elements per bay and one step per output sample, the
/// step halved or the mesh doubled.
fn converge_fe(base: &Scenario) -> ((f64, usize), Timing) {
    converge(
        (1.0 / base.run.output_rate_hz, 8),
        |(h, e)| [Some((h / 2.0, e)), Some((h, 2 * e))],
        |(h, e)| fe(base, h, e),
        |(h, e)| format!("FE h {:.2} us, {e}/bay", h * 1e6),
    )
}

/// The ladder rule of both models: from `start`, each of the (up to) two refinements of
/// `refine` is run, until neither changes the peak by 1 % or more, going on from the one that
/// changes it most; returns the coarsest rung whose refinements both change it by less than
/// 1 %, and its timing. `scenario` gives a rung's run, `label` its row.
fn converge<R: Copy>(
    start: R,
    refine: impl Fn(R) -> [Option<R>; 2],
    scenario: impl Fn(R) -> Scenario,
    label: impl Fn(R) -> String,
) -> (R, Timing) {
    let mut rung = start;
    let mut here = time(&scenario(rung));
    row(&label(rung), &here, None);
    loop {
        let finer = refine(rung).map(|r| {
            r.map(|r| {
                let t = time(&scenario(r));
                row(&label(r), &t, Some(here.peak));
                (r, t)
            })
        });
        let change = |f: &Option<(R, Timing)>| {
            f.as_ref()
                .map_or(0.0, |(_, t)| (t.peak / here.peak - 1.0).abs())
        };
        let (d0, d1) = (change(&finer[0]), change(&finer[1]));
        if d0 < 0.01 && d1 < 0.01 {
            return (rung, here);
        }
        let [first, second] = finer;
        (rung, here) = if d0 >= d1 { first } else { second }.expect("the refinement run");
    }
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    for (speed, phase) in [(100.0, 0.0), (50.0, 0.0), (100.0, 0.5)] {
        let base = case(speed, phase);
        println!(
            "\nrounded flat at {speed} km/h striking {phase} bay past a sleeper, {:.2} m around \
             the flat, 20 kHz output\n\
             {:<34} {:>10} {:>10} {:>8} {:>12} {:>10}",
            base.run.to_m.unwrap() - base.run.start_m.unwrap(),
            "run",
            "peak kN",
            "vs prev",
            "steps",
            "integr. s",
            "total s"
        );
        let modal = time(&base);
        row("modal, defaults", &modal, None);
        row(
            "modal, 9 kHz, tight",
            &time(&finer_modal(&base)),
            Some(modal.peak),
        );
        let ((k, j), modal_1) = converge_modal(&base);
        let ((h, e), fe) = converge_fe(&base);
        println!(
            "converged modal: {}: peak {:.2} kN; converged FE: h {:.2} us, {e} elements per bay: \
             peak {:.2} kN; modal (defaults) - FE {:+.2} %\n\
             speed ratio FE / modal at its defaults: integration {:.1}, total {:.1}\n\
             speed ratio FE / modal converged to 1 %: integration {:.1}, total {:.1}",
            modal_label(k, j),
            modal_1.peak * 1e-3,
            h * 1e6,
            fe.peak * 1e-3,
            100.0 * (modal.peak / fe.peak - 1.0),
            fe.integration / modal.integration,
            fe.total / modal.total,
            fe.integration / modal_1.integration,
            fe.total / modal_1.total
        );
        if speed == 100.0 && phase == 0.0 {
            full_run(h, e, (k, j));
        }
    }
}

/// The benchmark run, 1 s at 100 km/h: the modal model at its defaults and at its rung
/// `modal_rung` converged to 1 %, and the FE at (`h`, `per_bay`).
fn full_run(h: f64, per_bay: usize, modal_rung: (i32, usize)) {
    let mut s = Scenario::benchmark();
    s.output.plots = false;
    s.run.duration_s = Some(1.0);
    println!(
        "\nthe benchmark run, 1 s at 100 km/h\n{:<34} {:>10} {:>10} {:>8} {:>12} {:>10}",
        "run", "peak kN", "vs modal", "steps", "integr. s", "total s"
    );
    let modal = time(&s);
    row("modal, defaults", &modal, None);
    let (k, j) = modal_rung;
    let modal_1 = time(&modal_at(&s, k, j));
    row(&modal_label(k, j), &modal_1, Some(modal.peak));
    let fe_run = time(&fe(&s, h, per_bay));
    row(
        &format!("FE h {:.2} us, {per_bay}/bay", h * 1e6),
        &fe_run,
        Some(modal.peak),
    );
    println!(
        "speed ratio FE / modal at its defaults: integration {:.1}, total {:.1}; real-time \
         factor modal {:.2}, FE {:.2}\n\
         speed ratio FE / modal converged to 1 %: integration {:.1}, total {:.1}; real-time \
         factor modal {:.2}",
        fe_run.integration / modal.integration,
        fe_run.total / modal.total,
        1.0 / modal.integration,
        1.0 / fe_run.integration,
        fe_run.integration / modal_1.integration,
        fe_run.total / modal_1.total,
        1.0 / modal_1.integration
    );
}
