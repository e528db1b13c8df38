//! End to end: a sweep split into shards (`sweep --shard I/N`) and merged gives the table of
//! the unsharded sweep, byte for byte; `merge` refuses parts that do not form one sweep.

use contact_precompute::lock::checkpoint_path;
use contact_precompute::shard::{merge_parts, run_shard_sweep, ShardSpec};
use contact_precompute::sweep::{run_sweep, SweepPlan};
use contact_precompute::ContactError;
use railmodal_e2e::{options, plan, scratch_dir};
use std::path::{Path, PathBuf};
use tables::WheelSurface;

/// 5 angles x 2 loads of the paper's fresh flat: 10 cheap cases.
fn small_plan() -> SweepPlan {
    plan(
        WheelSurface::FreshFlat { length_m: 0.0927 },
        "-4:2:4",
        &[2e4, 1.2e5],
    )
}

fn shard(i: u32, n: u32) -> ShardSpec {
    ShardSpec::new(i, n).unwrap()
}

/// Run shard i/n of `plan` into `dir/part-i.part`.
fn run_part(plan: &SweepPlan, dir: &Path, i: u32, n: u32) -> PathBuf {
    let path = dir.join(format!("part-{i}.part"));
    let s = run_shard_sweep(plan, &options(path.clone(), 2), shard(i, n)).unwrap();
    assert_eq!(s.cases, s.solved);
    path
}

fn merge_error(parts: &[PathBuf], out: &Path) -> String {
    match merge_parts(parts, out) {
        Err(e @ ContactError::Merge { .. }) => e.to_string(),
        other => panic!("expected a merge error, got {other:?}"),
    }
}

#[test]
fn three_shards_merged_are_byte_identical_to_the_unsharded_sweep() {
    let dir = scratch_dir("shards");
    let p = small_plan();
    let whole = dir.join("whole.rmct");
    let reference = run_sweep(&p, &options(whole.clone(), 2)).unwrap();

    // Shards 1..3 of 5 angles own angles {0, 3}, {1, 4}, {2}: 4 + 4 + 2 cases.
    let parts: Vec<PathBuf> = (1..=3).map(|i| run_part(&p, &dir, i, 3)).collect();
    for part in &parts {
        assert!(!checkpoint_path(part).exists(), "checkpoint removed");
    }
    // Parts in any order.
    let merged = dir.join("merged.rmct");
    let order = [parts[2].clone(), parts[0].clone(), parts[1].clone()];
    let summary = merge_parts(&order, &merged).unwrap();
    assert_eq!(summary.shards, 3);
    assert_eq!(summary.table, reference.table);
    assert!(
        std::fs::read(&merged).unwrap() == std::fs::read(&whole).unwrap(),
        "the merged table differs from the unsharded sweep's"
    );

    // A part's bytes depend only on the plan and the shard: recomputing it with another
    // thread count, through an interruption and --resume, gives the same file.
    let again = dir.join("again.part");
    let mut o = options(again.clone(), 1);
    o.stop_after = Some(1);
    match run_shard_sweep(&p, &o, shard(1, 3)) {
        Err(ContactError::Interrupted { done, total, .. }) => {
            assert!(done >= 1 && total == 4, "{done} of {total}")
        }
        other => panic!("expected an interruption, got {other:?}"),
    }
    let mut o = options(again.clone(), 1);
    o.resume = true;
    let resumed = run_shard_sweep(&p, &o, shard(1, 3)).unwrap();
    assert!(resumed.resumed >= 1 && resumed.resumed + resumed.solved == 4);
    assert_eq!(
        std::fs::read(&again).unwrap(),
        std::fs::read(&parts[0]).unwrap()
    );
    // Resuming a finished part solves nothing and keeps it.
    let done = run_shard_sweep(&p, &o, shard(1, 3)).unwrap();
    assert_eq!((done.solved, done.resumed), (0, 4));
}

#[test]
fn merge_names_missing_duplicate_and_mismatched_parts() {
    let dir = scratch_dir("shard-errors");
    let out = dir.join("t.rmct");
    // 3 angles x 2 loads at the flat's edge, the cheapest cases (about 0.3 s each).
    let p = plan(
        WheelSurface::FreshFlat { length_m: 0.0927 },
        "2:1:4",
        &[2e4, 1.2e5],
    );
    let parts: Vec<PathBuf> = (1..=3).map(|i| run_part(&p, &dir, i, 3)).collect();

    let e = merge_error(&parts[..2], &out);
    assert!(e.contains("shard 3/3 is missing"), "{e}");

    let twice = [parts[0].clone(), parts[1].clone(), parts[1].clone()];
    let e = merge_error(&twice, &out);
    assert!(
        e.contains("part-2.part is shard 2/3 but") && e.contains("part-2.part is shard 2/3 too"),
        "{e}"
    );

    // The same shard of a sweep with another wheel radius.
    let mut other = p.clone();
    other.geometry.wheel_radius_m = 0.46;
    let odd = dir.join("odd");
    std::fs::create_dir_all(&odd).unwrap();
    let foreign = run_part(&other, &odd, 3, 3);
    let e = merge_error(&[parts[0].clone(), parts[1].clone(), foreign], &out);
    assert!(
        e.contains("odd/part-3.part was computed with a different plan")
            && e.contains("geometry differs"),
        "{e}"
    );

    // Parts of another split.
    let two = run_part(&p, &odd, 2, 2);
    let e = merge_error(&[parts[0].clone(), two], &out);
    assert!(
        e.contains("is shard 2/2 but") && e.contains("split 2 and 3 ways"),
        "{e}"
    );

    // An unfinished shard: its checkpoint, given in place of the part.
    let cut = dir.join("cut.part");
    let mut o = options(cut.clone(), 1);
    o.stop_after = Some(1);
    assert!(run_shard_sweep(&p, &o, shard(3, 3)).is_err());
    let e = merge_error(
        &[parts[0].clone(), parts[1].clone(), checkpoint_path(&cut)],
        &out,
    );
    assert!(e.contains("of the 2 cases of shard 3/3"), "{e}");
    assert!(e.contains("--resume"), "{e}");

    assert!(
        !out.exists(),
        "no table is written when the parts are refused"
    );
    merge_parts(&parts, &out).unwrap();
    // A table is not a part.
    let e = merge_error(std::slice::from_ref(&out), &dir.join("again.rmct"));
    assert!(e.contains("t.rmct") && e.contains("sweep --shard"), "{e}");
    // Nor is the checkpoint of an unsharded sweep.
    let unsharded = dir.join("unsharded.rmct");
    let mut o = options(unsharded.clone(), 1);
    o.stop_after = Some(1);
    assert!(run_sweep(&p, &o).is_err());
    let e = merge_error(&[checkpoint_path(&unsharded)], &out);
    assert!(e.contains("checkpoint of an unsharded sweep"), "{e}");
}

#[test]
fn a_shard_needs_an_angle_and_a_valid_spec() {
    let p = plan(WheelSurface::Round, "-1:1:1", &[2e4, 1e5]);
    let dir = scratch_dir("shard-spec");
    let e = run_shard_sweep(&p, &options(dir.join("x.part"), 1), shard(4, 4))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("--shard") && e.contains("at most 3 shards"),
        "{e}"
    );
    assert!(ShardSpec::new(5, 4).is_err());
    assert!(ShardSpec::parse("0/4").is_err());
}
