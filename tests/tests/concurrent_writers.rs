//! Two `merge`s of different sweeps into one `--out`, started together, many times: the file
//! always decodes and holds the table of a merge that exited 0 — the last one if both did
//! (they then ran one after the other) — and a merge that exited 1 says which process held
//! the file. No temporary or lock file is left behind.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use contact_precompute::shard::{run_shard_sweep, ShardSpec};
use railmodal_e2e::{options, plan, scratch_dir};
use tables::WheelSurface;

/// A one-shard part of a round wheel's 2 angles x 2 loads, the second load `top`.
fn part(dir: &Path, name: &str, top: f64) -> (PathBuf, Vec<u8>) {
    let p = plan(WheelSurface::Round, "0:1:1", &[1e4, top]);
    let path = dir.join(name);
    run_shard_sweep(&p, &options(path.clone(), 1), ShardSpec::new(1, 1).unwrap()).unwrap();
    let table = dir.join(format!("{name}.rmct"));
    contact_precompute::shard::merge_parts(std::slice::from_ref(&path), &table).unwrap();
    let bytes = std::fs::read(&table).unwrap();
    std::fs::remove_file(&table).unwrap();
    (path, bytes)
}

#[test]
fn concurrent_merges_into_one_file_leave_the_bytes_of_a_merge_that_succeeded() {
    let dir = scratch_dir("concurrent-merges");
    let (a, table_a) = part(&dir, "a.part", 2e4);
    let (b, table_b) = part(&dir, "b.part", 3e4);
    assert_ne!(table_a, table_b);
    let out = dir.join("merged.rmct");
    let (mut both, mut one, mut refusals) = (0, 0, 0);
    let trials = 40;
    for _ in 0..trials {
        let _ = std::fs::remove_file(&out);
        let spawn = |part: &Path| {
            Command::new(env!("CARGO_BIN_EXE_e2e-contact-precompute"))
                .arg("merge")
                .arg(part)
                .arg("--out")
                .arg(&out)
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        };
        let (pa, pb) = (spawn(&a), spawn(&b));
        let (ra, rb) = (
            pa.wait_with_output().unwrap(),
            pb.wait_with_output().unwrap(),
        );
        let bytes = std::fs::read(&out).expect("one of the merges wrote the table");
        tables::decode(&bytes).expect("the file is a whole table");
        for r in [&ra, &rb] {
            if !r.status.success() {
                let e = String::from_utf8_lossy(&r.stderr);
                assert!(
                    e.contains("is being written by another process (pid"),
                    "{e}"
                );
                refusals += 1;
            }
        }
        match (ra.status.success(), rb.status.success()) {
            (true, true) => {
                both += 1;
                assert!(bytes == table_a || bytes == table_b);
            }
            (true, false) => {
                one += 1;
                assert!(
                    bytes == table_a,
                    "a succeeded alone, the file is not its table"
                );
            }
            (false, true) => {
                one += 1;
                assert!(
                    bytes == table_b,
                    "b succeeded alone, the file is not its table"
                );
            }
            (false, false) => panic!("both merges failed"),
        }
    }
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp") || n.ends_with(".lock"))
        .collect();
    println!(
        "{trials} pairs of concurrent merges: {both} ran one after the other (both exit 0), {one} \
         overlapped (one refused: {refusals} refusals naming the holder); every file a whole table \
         of a merge that exited 0"
    );
    assert!(names.is_empty(), "left behind: {names:?}");
    std::fs::remove_dir_all(&dir).ok();
}
