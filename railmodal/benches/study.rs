//! The impact-study benchmark (issue 12): the example study (`railmodal study --example`, 5
//! speeds x 4 strike positions x 3 flats = 60 wheelset runs, each past one flat passage) on
//! 1 and on 2 threads, alternated in one run so that the machine's load falls on both alike.
//! Prints runs per second and the parallel efficiency T₁ / (2 T₂).
//!
//! Run: `cargo bench -p railmodal --bench study` (about 2 minutes on 2 cores);
//! `RAILMODAL_BENCH_REPEATS=N` for N alternations (default 2).

use std::path::Path;
use std::time::Instant;

use railmodal::study::{run_study, Study, StudyOptions, EXAMPLE_TOML};

fn main() {
    // `cargo bench` passes --bench; nothing else is accepted.
    let repeats: usize = std::env::var("RAILMODAL_BENCH_REPEATS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2);
    let dir = std::env::temp_dir().join(format!("railmodal-bench-study-{}", std::process::id()));
    let study = Study::from_toml(EXAMPLE_TOML, &dir.join("study.toml")).expect("the example");
    let runs = study.points().expect("its runs").len();
    let mut times = [Vec::new(), Vec::new()];
    for _ in 0..repeats {
        for (k, threads) in [1usize, 2].into_iter().enumerate() {
            let out = dir.join(format!("t{threads}"));
            let _ = std::fs::remove_dir_all(&out);
            let t0 = Instant::now();
            let r = run_study(
                &study,
                &StudyOptions {
                    out: out.clone(),
                    threads: Some(threads),
                    ..StudyOptions::default()
                },
            )
            .expect("the study runs");
            times[k].push(t0.elapsed().as_secs_f64());
            assert_eq!(r.not_finished, 0);
            assert_eq!(r.runs, runs);
        }
    }
    let best = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let (t1, t2) = (best(&times[0]), best(&times[1]));
    println!(
        "impact study: {runs} runs (example study: wheelset, 5 speeds x 4 strike positions x 3 \
         flats), best of {repeats}"
    );
    println!("| threads | wall [s] | runs/s | all times [s] |");
    println!("| --- | --- | --- | --- |");
    for (k, t) in [t1, t2].into_iter().enumerate() {
        println!(
            "| {} | {t:.2} | {:.2} | {} |",
            k + 1,
            runs as f64 / t,
            times[k]
                .iter()
                .map(|t| format!("{t:.2}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    println!("parallel efficiency T1 / (2 T2) = {:.2}", t1 / (2.0 * t2));
    let _ = std::fs::remove_dir_all(Path::new(&dir));
}
