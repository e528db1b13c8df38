//! Modal against FE in the time domain at matched accuracy (SPEC §8: "far faster than the FE
//! reference at the same accuracy").
//!
//! The cases: the benchmark scenario's rounded flat (150 mm × 2.15 mm, Hertz, one wheelset) at
//! 100 km/h and 50 km/h striking over a sleeper, and at 100 km/h mid-bay, from 0.35 m before
//! the flat's centre to 0.35 m after it (one impact), the contact force sampled at the default 20 kHz (the FE step divides the output
//! interval, so a finer output grid would cap the FE step and penalise it); then the whole
//! benchmark run (1 s at 100 km/h, 27.8 m, nine impacts). On each, the two models are timed
//! at matched accuracy, each converged to 1 % on the peak contact force *in its own
//! discretisation*: against its own converged reference, every wheel's (sampled) peak within
//! 1 %, and the cheapest such setting (least integration time) timed against the other's
//! (the ratios from the medians of three runs of each, alternated with the modal defaults).
//!
//! - modal: the reference has every rail and sleeper mode up to 9 kHz and the exponential
//!   integrator at tight tolerances (`rtol` 1e-8, `force_rtol` 1e-5); the candidates are
//!   `force_rtol` 0.1, 0.01 and 0.001 (with `rtol` 1e-3, 1e-4, 1e-5 and `atol` 1e-6, 1e-7,
//!   1e-8 m) with modes up to 3, 4.5, 6 and 9 kHz. The defaults (modes to 6 kHz, `force_rtol`
//!   1e-3) are one of them, timed on their own too;
//! - FE: the reference takes 12.5 µs steps on 32 rail elements per bay; the candidates one or
//!   two steps per output sample (50, 25 µs) on 8 or 16 elements per bay.
//!
//! Every wheel, not wheel 1's alone, and a reference, not successive rungs: the ladder used
//! until 2026-12-25 stopped at the first rung whose two refinements changed wheel 1's peak
//! by less than 1 %. On the 1 s run it took `force_rtol` 0.1 (modes to 4.5 kHz): wheel 1
//! peaked within 1 % of the FE (341.2 against 339.6 kN), but its history was off by up to
//! 58 kN and the round wheel 2 showed a 0.6 ms hump to 138–143 kN (FE and the defaults:
//! 98 kN). At such loose tolerances the peaks move erratically (at `force_rtol` 0.1 a
//! wheel's peak on the 1 s run is 3.8–46 % off the reference, for every bandwidth), so two
//! rungs agreeing within 1 % was sometimes chance. The speed ratios are given against
//! both modal settings: at its defaults, and at matched accuracy (the issue's).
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
//! Run: `cargo bench -p sim-core --bench fe_vs_modal` (about 1.5 minutes on a 2-core AMD EPYC
//! once built, most of it the FE reference and candidates on the 1 s run).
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

/// One run's peak force of every wheel (N), simulated time, integration and total wall times
/// (s), steps.
struct Timing {
    peaks: Vec<f64>,
    simulated: f64,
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
        peaks: r.summary.peak_contact_force_n.clone(),
        simulated: r.summary.simulated_s,
        integration: r.summary.wall_time_s,
        total,
        steps: r.summary.steps,
    }
}

impl Timing {
    /// Wheel 1's peak (N).
    fn peak(&self) -> f64 {
        self.peaks[0]
    }

    /// The largest relative change of a wheel's peak from `reference`'s (signed).
    fn change_from(&self, reference: &Timing) -> f64 {
        self.peaks
            .iter()
            .zip(&reference.peaks)
            .map(|(p, r)| p / r - 1.0)
            .fold(
                0.0,
                |worst, d| if d.abs() > worst.abs() { d } else { worst },
            )
    }
}

/// A table row: wheel 1's peak, the other wheel's, and the largest change of a wheel's peak
/// from `reference`.
fn row(label: &str, t: &Timing, reference: Option<&Timing>) {
    let change = reference.map_or(String::new(), |r| {
        format!("{:+.2} %", 100.0 * t.change_from(r))
    });
    println!(
        "{label:<34} {:>10.2} {:>10.2} {:>10} {:>8} {:>12.3} {:>10.3}",
        t.peak() * 1e-3,
        t.peaks.get(1).copied().unwrap_or(f64::NAN) * 1e-3,
        change,
        t.steps,
        t.integration,
        t.total
    );
}

/// The table's header.
fn header() -> String {
    format!(
        "{:<34} {:>10} {:>10} {:>10} {:>8} {:>12} {:>10}",
        "run", "peak kN", "wheel 2 kN", "vs prev", "steps", "integr. s", "total s"
    )
}

/// The modal candidates' rail and sleeper bandwidths (Hz): the SPEC's 3 kHz to 9 kHz.
const BANDWIDTHS_HZ: [f64; 4] = [3000.0, 4500.0, 6000.0, 9000.0];

/// The modal candidate (`k`, `j`): `force_rtol` 10^(−1−k) with `rtol` 10^(−3−k) and `atol`
/// 10^(−6−k) m (k = 2 is the default 1e-3, 1e-5, 1e-8 m), modes up to `BANDWIDTHS_HZ[j]`.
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

/// The modal model refined: every mode up to 9 kHz, the exponential integrator at tight
/// tolerances (its own converged reference).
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

fn fe_label(h: f64, e: usize) -> String {
    format!("FE h {:.2} us, {e}/bay", h * 1e6)
}

/// How much finer the FE reference is than the coarsest FE candidate, in its step and in its
/// mesh.
const FE_REFERENCE_REFINEMENT: usize = 4;

/// The coarsest FE candidate's rail elements per bay.
const FE_COARSEST_PER_BAY: usize = 8;

/// Runs to choose from, each with its label.
type Candidates = Vec<(String, Scenario)>;

/// The modal candidates (`force_rtol` 0.1, 0.01, 0.001 × modes to 3, 4.5, 6, 9 kHz), the FE's
/// (one or two steps per output sample × 8 or 16 elements per bay).
fn candidates(base: &Scenario) -> (Candidates, Candidates) {
    let modal = (0..3)
        .flat_map(|k| (0..BANDWIDTHS_HZ.len()).map(move |j| (k, j)))
        .map(|(k, j)| (modal_label(k, j), modal_at(base, k, j)))
        .collect();
    let h0 = 1.0 / base.run.output_rate_hz;
    let e0 = FE_COARSEST_PER_BAY;
    let fe = [(h0, e0), (h0 / 2.0, e0), (h0, 2 * e0), (h0 / 2.0, 2 * e0)]
        .into_iter()
        .map(|(h, e)| (fe_label(h, e), fe(base, h, e)))
        .collect();
    (modal, fe)
}

/// The cheapest of `candidates` (least integration time) whose every wheel's peak is within
/// 1 % of `reference`'s, with its label and run; every candidate's row is printed.
fn cheapest_within(
    reference: &Timing,
    candidates: Candidates,
) -> Option<(String, Scenario, Timing)> {
    let mut best: Option<(String, Scenario, Timing)> = None;
    for (label, s) in candidates {
        let t = time(&s);
        let within = t.change_from(reference).abs() < 0.01;
        row(
            &format!("{label}{}", if within { " *" } else { "" }),
            &t,
            Some(reference),
        );
        if within
            && best
                .as_ref()
                .is_none_or(|(_, _, b)| t.integration < b.integration)
        {
            best = Some((label, s, t));
        }
    }
    best
}

/// Times each of the ratios' runs is repeated, alternated (the machine is shared: one run of
/// each can be 30 % off).
const REPEATS: usize = 3;

/// The median (integration, total) wall times of `runs` timed [`REPEATS`] times, alternated.
fn medians(runs: &[&Scenario]) -> Vec<(f64, f64)> {
    let mut times = vec![(vec![], vec![]); runs.len()];
    for _ in 0..REPEATS {
        for (s, (integration, total)) in runs.iter().zip(&mut times) {
            let t = time(s);
            integration.push(t.integration);
            total.push(t.total);
        }
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    times
        .iter_mut()
        .map(|(i, t)| (median(i), median(t)))
        .collect()
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    for (speed, phase) in [(100.0, 0.0), (50.0, 0.0), (100.0, 0.5)] {
        let base = case(speed, phase);
        println!(
            "\nrounded flat at {speed} km/h striking {phase} bay past a sleeper, {:.2} m around \
             the flat, 20 kHz output\n{}",
            base.run.to_m.unwrap() - base.run.start_m.unwrap(),
            header()
        );
        compare(&base);
    }
    let mut s = Scenario::benchmark();
    s.output.plots = false;
    s.run.duration_s = Some(1.0);
    println!(
        "\nthe benchmark run, 1 s at 100 km/h (nine impacts)\n{}",
        header()
    );
    compare(&s);
}

/// Each model's candidates against its own converged reference (modal: modes to 9 kHz at
/// tight tolerances; FE: 12.5 µs steps, 32 elements per bay), the cheapest within 1 % on
/// every wheel's peak timed against the other, and the modal defaults too.
fn compare(base: &Scenario) {
    let modal = time(base);
    row("modal, defaults", &modal, None);
    let modal_ref = time(&finer_modal(base));
    row("reference: modal 9 kHz, tight", &modal_ref, Some(&modal));
    let h_ref = 1.0 / base.run.output_rate_hz / FE_REFERENCE_REFINEMENT as f64;
    let e_ref = FE_COARSEST_PER_BAY * FE_REFERENCE_REFINEMENT;
    let fe_ref = time(&fe(base, h_ref, e_ref));
    row(
        &format!("reference: {}", fe_label(h_ref, e_ref)),
        &fe_ref,
        Some(&modal),
    );
    println!(
        "modal defaults against the modal reference {:+.2} %, against the FE reference {:+.2} % \
         (largest over the wheels' peaks)",
        100.0 * modal.change_from(&modal_ref),
        100.0 * modal.change_from(&fe_ref)
    );
    let (modal_c, fe_c) = candidates(base);
    let best_modal = cheapest_within(&modal_ref, modal_c);
    let best_fe = cheapest_within(&fe_ref, fe_c);
    let (Some((ml, ms, m1)), Some((fl, fs, f1))) = (best_modal, best_fe) else {
        println!("no candidate within 1 % of its reference: no ratio at matched accuracy");
        return;
    };
    let timed = medians(&[base, &ms, &fs]);
    let [(d_i, d_t), (m_i, m_t), (f_i, f_t)] = [timed[0], timed[1], timed[2]];
    println!(
        "matched accuracy (* within 1 % of its own reference): {ml} ({:.2} kN) against {fl} \
         ({:.2} kN)\n\
         integration (total) s, median of {REPEATS} alternated runs: modal defaults {d_i:.3} \
         ({d_t:.3}), modal matched {m_i:.3} ({m_t:.3}), FE matched {f_i:.3} ({f_t:.3})\n\
         speed ratio FE / modal at its defaults: integration {:.1}, total {:.1}\n\
         speed ratio FE / modal at matched accuracy: integration {:.1}, total {:.1}\n\
         real-time factor: modal defaults {:.2}, modal matched {:.2}, FE matched {:.2}",
        m1.peak() * 1e-3,
        f1.peak() * 1e-3,
        f_i / d_i,
        f_t / d_t,
        f_i / m_i,
        f_t / m_t,
        modal.simulated / d_i,
        m1.simulated / m_i,
        f1.simulated / f_i,
    );
}
