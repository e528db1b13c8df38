//! A sweep killed at random moments, by SIGKILL, SIGINT or SIGTERM, and resumed with
//! `--resume` (perhaps killed again) ends with the table of the uninterrupted sweep, byte for
//! byte, and leaves no checkpoint, lock or temporary file behind.
//!
//! The default suite kills 6 times (each signal twice, one resume also killed); the long
//! version (`scripts/kill-resume.sh`, `KILL_ROUNDS`, default 60) many more. The moments are
//! drawn from a seed that the test prints (`KILL_SEED` replays it).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use railmodal_e2e::fuzz::Rng;
use railmodal_e2e::scratch_dir;

/// A sweep of 13 angles x 3 loads of the paper's fresh flat: a fraction of a second.
const SWEEP: &[&str] = &[
    "sweep",
    "--quiet",
    "--threads",
    "2",
    "--angles-deg",
    "-6:1:6",
    "--loads-n",
    "1e4,5e4,1.2e5",
];

fn sweep(out: &Path, resume: bool) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_e2e-contact-precompute"));
    c.args(SWEEP).arg("--out").arg(out);
    if resume {
        c.arg("--resume");
    }
    c.stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Signal {
    Kill,
    Int,
    Term,
}

impl Signal {
    fn name(self) -> &'static str {
        match self {
            Signal::Kill => "KILL",
            Signal::Int => "INT",
            Signal::Term => "TERM",
        }
    }
}

/// How a run that was sent a signal ended.
#[derive(Debug, Default)]
struct Tally {
    /// Finished before the signal arrived (exit 0).
    finished: usize,
    /// Stopped by the handler: exit 1, "interrupted ... --resume".
    interrupted: usize,
    /// Killed by the signal itself (SIGKILL, or before the handler was installed).
    killed: usize,
    /// Resumed runs (each to the end, or killed again).
    resumes: usize,
}

/// Start a sweep into `out`, send `signal` after `delay`, and classify the end.
fn run_and_signal(out: &Path, resume: bool, signal: Signal, delay: Duration, t: &mut Tally) {
    let child = sweep(out, resume).spawn().unwrap();
    std::thread::sleep(delay);
    let _ = Command::new("kill")
        .args([format!("-{}", signal.name()), child.id().to_string()])
        .stderr(Stdio::null())
        .status();
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    match output.status.code() {
        Some(0) => t.finished += 1,
        Some(1) => {
            assert!(
                stderr.contains("interrupted") && stderr.contains("--resume"),
                "SIG{} gave: {stderr}",
                signal.name()
            );
            t.interrupted += 1;
        }
        None => t.killed += 1,
        Some(c) => {
            // A second signal's immediate stop (130) cannot happen with one signal.
            panic!("exit {c} after SIG{}: {stderr}", signal.name());
        }
    }
}

/// `--resume` until the table is written.
fn finish(out: &Path, t: &mut Tally) {
    let output = sweep(out, true).output().unwrap();
    t.resumes += 1;
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

/// The files left in `dir` besides `keep`.
fn leftovers(dir: &Path, keep: &[PathBuf]) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| !keep.contains(p))
        .map(|p| p.display().to_string())
        .collect()
}

fn kill_and_resume(rounds: usize) {
    let seed: u64 = std::env::var("KILL_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .unwrap()
                .subsec_nanos() as u64
        });
    let mut rng = Rng::new(seed);
    let dir = scratch_dir("kill-resume");
    let reference = dir.join("reference.rmct");
    let started = Instant::now();
    let out = sweep(&reference, false).output().unwrap();
    assert!(out.status.success(), "{out:?}");
    let full = started.elapsed();
    let expected = std::fs::read(&reference).unwrap();
    let signals = [Signal::Kill, Signal::Int, Signal::Term];
    let mut tally = Tally::default();
    for round in 0..rounds {
        let signal = signals[round % 3];
        let table = dir.join(format!("round-{round}.rmct"));
        // A moment within the run (startup included), and for every other round a second
        // kill during the resume.
        let at = |rng: &mut Rng| full.mul_f64(rng.below(1000) as f64 / 1000.0);
        run_and_signal(&table, false, signal, at(&mut rng), &mut tally);
        if round % 2 == 1 && !table.exists() {
            tally.resumes += 1;
            run_and_signal(
                &table,
                true,
                signals[(round + 1) % 3],
                at(&mut rng),
                &mut tally,
            );
        }
        // A kill between writing the table and removing the checkpoint (or its lock) is
        // finished by the documented rerun with --resume.
        let checkpoint = contact_precompute::lock::checkpoint_path(&table);
        let lock = contact_precompute::lock::lock_path(&table);
        if !table.exists() || checkpoint.exists() || lock.exists() {
            finish(&table, &mut tally);
        }
        assert!(
            std::fs::read(&table).unwrap() == expected,
            "round {round} (SIG{}, seed {seed}): the resumed table differs",
            signal.name()
        );
        std::fs::remove_file(&table).unwrap();
    }
    let left = leftovers(&dir, &[reference]);
    println!(
        "{rounds} rounds (seed {seed}, uninterrupted sweep {:.2} s): {} finished before the \
         signal, {} interrupted by the handler, {} killed outright, {} resumes; every table \
         byte-identical; left behind: {left:?}",
        full.as_secs_f64(),
        tally.finished,
        tally.interrupted,
        tally.killed,
        tally.resumes
    );
    assert!(left.is_empty(), "left behind: {left:?}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn sweeps_killed_at_random_moments_resume_to_the_same_bytes() {
    kill_and_resume(6);
}

#[test]
#[ignore = "long: scripts/kill-resume.sh runs it"]
fn many_kills() {
    let rounds = std::env::var("KILL_ROUNDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60);
    kill_and_resume(rounds);
}

/// `railmodal simulate` stopped by SIGTERM (what Slurm sends on preemption) or SIGINT writes
/// what it computed, marks it `"interrupted"` in summary.json and exits with status 1 saying
/// so: a batch script never mistakes a partial run for a finished one.
#[test]
fn a_simulation_stopped_by_a_signal_keeps_its_outputs_and_says_so() {
    for signal in [Signal::Term, Signal::Int] {
        let dir = scratch_dir(&format!("simulate-{}", signal.name()));
        let out = dir.join("run");
        // 9 s simulated at walking pace (20 m of the 32.5 m rail): seconds of work, longer
        // than the wait below.
        let child = Command::new(env!("CARGO_BIN_EXE_e2e-railmodal"))
            .args([
                "simulate",
                "--quiet",
                "--speed-kmh",
                "8",
                "--duration-s",
                "9",
                "--out",
            ])
            .arg(&out)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Wait until the integration has started (the history file exists).
        let started = Instant::now();
        while !out.join("history.csv").exists() && started.elapsed() < Duration::from_secs(60) {
            std::thread::sleep(Duration::from_millis(50));
        }
        std::thread::sleep(Duration::from_millis(300));
        let _ = Command::new("kill")
            .args([format!("-{}", signal.name()), child.id().to_string()])
            .status();
        let output = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(
            output.status.code(),
            Some(1),
            "SIG{}: {stderr}",
            signal.name()
        );
        assert!(stderr.contains("interrupted at t ="), "{stderr}");
        let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
        assert!(summary.contains("\"interrupted\""), "{summary}");
        let rows = std::fs::read_to_string(out.join("history.csv"))
            .unwrap()
            .lines()
            .count();
        assert!(
            rows > 2,
            "the history up to the signal is kept ({rows} lines)"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
