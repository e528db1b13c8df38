//! Fuzzing the decoders of untrusted input (see `railmodal_e2e::fuzz`): tables, checkpoints,
//! part files and scenarios, with raw, "valid CRC, hostile payload" and hostile-value
//! mutations. None may panic.
//!
//! The default suite runs a short proptest of each target (`PROPTEST_CASES`, default 256
//! each). `scripts/fuzz.sh` runs the long version, `long_fuzz_run` (`FUZZ_CASES`, default
//! 1e6 over the four targets; `FUZZ_SEED` to vary or replay).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::OnceLock;

use proptest::prelude::*;
use railmodal_e2e::fuzz::{run_case, Outcome, Seeds, Target, TARGETS};

fn seeds() -> &'static Seeds {
    static SEEDS: OnceLock<Seeds> = OnceLock::new();
    SEEDS.get_or_init(Seeds::new)
}

#[test]
fn the_seeds_themselves_are_accepted() {
    for target in TARGETS {
        // Seed 0 still mutates; check the unmutated inputs through a target's own path by
        // running many cases: some mutations are harmless, so some cases must be accepted.
        let mut o = Outcome::default();
        for seed in 0..400 {
            o.add(run_case(seeds(), target, seed));
        }
        assert!(o.refused > 0, "{target:?}: no mutation was refused");
        assert!(
            o.accepted > 0,
            "{target:?}: every mutation was refused, even harmless ones"
        );
    }
}

proptest! {
    #[test]
    fn table_decoder_never_panics(seed in any::<u64>()) {
        run_case(seeds(), Target::Table, seed);
    }

    #[test]
    fn checkpoint_decoder_never_panics(seed in any::<u64>()) {
        run_case(seeds(), Target::Checkpoint, seed);
    }

    #[test]
    fn part_decoder_never_panics(seed in any::<u64>()) {
        run_case(seeds(), Target::Part, seed);
    }

    #[test]
    fn scenario_parser_never_panics(seed in any::<u64>()) {
        run_case(seeds(), Target::Scenario, seed);
    }
}

#[test]
#[ignore = "long: scripts/fuzz.sh runs it (1e6 cases)"]
fn long_fuzz_run() {
    let total: u64 = std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .map_or(1_000_000, |v| v as u64);
    let base: u64 = std::env::var("FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0x5EED);
    let per_target = total.div_ceil(TARGETS.len() as u64);
    let started = std::time::Instant::now();
    let mut panics = Vec::new();
    for target in TARGETS {
        let t0 = std::time::Instant::now();
        let mut o = Outcome::default();
        for k in 0..per_target {
            let seed = base.wrapping_mul(0x1000_0000_01B3).wrapping_add(k);
            match catch_unwind(AssertUnwindSafe(|| run_case(seeds(), target, seed))) {
                Ok(x) => o.add(x),
                Err(_) => panics.push(format!("{target:?} seed {seed}")),
            }
        }
        println!(
            "{target:?}: {per_target} cases, {} accepted, {} refused, {} panicked, {:.1} s",
            o.accepted,
            o.refused,
            panics
                .iter()
                .filter(|p| p.starts_with(&format!("{target:?} ")))
                .count(),
            t0.elapsed().as_secs_f64()
        );
    }
    println!(
        "total: {} cases in {:.1} s, {} panicked (FUZZ_SEED={base})",
        per_target * TARGETS.len() as u64,
        started.elapsed().as_secs_f64(),
        panics.len()
    );
    assert!(
        panics.is_empty(),
        "panics (replay with run_case): {panics:?}"
    );
}
