//! Wall time of a track receptance sweep (SPEC §8: "a 0–3 kHz FRF sweep in about a second"),
//! modal (the paper's substructuring, [`sim_core::frf::receptance`]) against the FE reference
//! ([`sim_core::fe::harmonic`]), on the benchmark track at its defaults (51 sleepers, the rail and sleeper modes up to
//! 6 kHz; FE 16 rail elements per bay, 4 530 DOFs) at the middle of the middle bay, one core
//! (faer's global parallelism set to sequential).
//!
//! The table (one run of each) gives, for the modal method, the assembly, the
//! eigen-decomposition (the four symmetry blocks), the residues at the point and the
//! evaluation of the 3 001 frequencies (0 to 3 kHz by 1 Hz); for the FE method, the time per
//! frequency on a grid of 301 frequencies (0 to 3 kHz by 10 Hz), extrapolated to the 1 Hz
//! grid; and the ratio FE / modal on the 1 Hz grid.
//!
//! Run: `cargo bench -p sim-core --bench frf`; then criterion measures the modal sweep and one
//! FE frequency (`-- modal` or `-- fe` for one of them).

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, SamplingMode};
use sim_core::fe::harmonic::FeReceptance;
use sim_core::fe::track::TrackFe;
use sim_core::frf::receptance::{mid_bay_point, FrequencyGrid, ModalTrack};
use sim_core::run::scenario::DEFAULT_ELEMENTS_PER_BAY;
use sim_core::track::TrackSettings;

/// The modal sweep from the track settings to the 1 Hz receptance.
fn modal_sweep(track: &TrackSettings, x: f64) -> f64 {
    let modes = ModalTrack::new(track, track.rail_mode_count().expect("benchmark track"))
        .and_then(|m| m.decompose())
        .expect("benchmark track");
    let frf = modes
        .point_receptance(0, x)
        .expect("x on the rail")
        .sweep(&FrequencyGrid::default());
    black_box(frf.h_m_per_n[0].re)
}

fn seconds(start: Instant) -> f64 {
    start.elapsed().as_secs_f64()
}

fn table(track: &TrackSettings, x: f64) {
    let t = Instant::now();
    let mt = ModalTrack::new(track, track.rail_mode_count().expect("benchmark track"))
        .expect("benchmark track");
    let assembly = seconds(t);
    let t = Instant::now();
    let modes = mt.decompose().expect("decomposition");
    let decomposition = seconds(t);
    let t = Instant::now();
    let pr = modes.point_receptance(0, x).expect("x on the rail");
    let residues = seconds(t);
    let grid = FrequencyGrid::default();
    let t = Instant::now();
    let frf = pr.sweep(&grid);
    let sweep = seconds(t);
    let modal = assembly + decomposition + residues + sweep;
    println!(
        "\nmodal: {} coordinates, blocks {:?}: assembly {assembly:.3} s, eigen-decomposition \
         {decomposition:.3} s, residues {residues:.4} s, {} frequencies {sweep:.4} s; total \
         {modal:.3} s",
        mt.dof_count(),
        modes.block_sizes(),
        frf.f_hz.len()
    );
    let t = Instant::now();
    let fe = TrackFe::new(track, DEFAULT_ELEMENTS_PER_BAY).expect("benchmark track");
    let build = seconds(t);
    let coarse = FrequencyGrid {
        df_hz: 10.0,
        ..FrequencyGrid::default()
    };
    let t = Instant::now();
    let h = FeReceptance::new(&fe, 0, x)
        .expect("x on the rail")
        .sweep(&coarse, || {})
        .expect("Z(ω) regular on the grid");
    let per_frequency = seconds(t) / h.f_hz.len() as f64;
    let fe_total = build + per_frequency * grid.len() as f64;
    println!(
        "FE: {} DOFs, half-bandwidth {}: assembly and static factor {build:.3} s, \
         {:.2} ms per frequency ({} frequencies); {} frequencies {fe_total:.2} s \
         (extrapolated)\nFE / modal on the 1 Hz grid: {:.1}\n",
        fe.dofs(),
        fe.half_bandwidth(),
        1e3 * per_frequency,
        h.f_hz.len(),
        grid.len(),
        fe_total / modal
    );
}

fn main() {
    faer::set_global_parallelism(faer::Par::Seq);
    let track = TrackSettings::default();
    let x = mid_bay_point(&track, 0.5);
    let mut c = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(1))
        .measurement_time(Duration::from_secs(2))
        .configure_from_args();
    if !std::env::args().any(|a| a == "--list") {
        table(&track, x);
    }
    let mut group = c.benchmark_group("receptance 0-3 kHz, benchmark track");
    group.sampling_mode(SamplingMode::Flat);
    group.bench_function("modal sweep (3001 frequencies)", |b| {
        b.iter(|| modal_sweep(&track, x))
    });
    let fe = TrackFe::new(&track, DEFAULT_ELEMENTS_PER_BAY).expect("benchmark track");
    let point = FeReceptance::new(&fe, 0, x).expect("x on the rail");
    group.bench_function("fe one frequency (1 kHz)", |b| {
        b.iter(|| black_box(point.at_omega(2.0 * std::f64::consts::PI * 1000.0)))
    });
    group.finish();
    c.final_summary();
}
