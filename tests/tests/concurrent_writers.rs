//! Two `merge`s of different sweeps into one `--out`, started together, many times: the file
//! always decodes and holds the table of a merge that exited 0 — the last one if both did
//! (they then ran one after the other) — and a merge that exited 1 says which process held
//! the file. No temporary or lock file is left behind.
//!
//! Two sweeps into one `--out`: the second stops at once, with or without `--resume`, naming
//! the process that writes the file (not "a checkpoint of an interrupted sweep exists"), and
//! computes nothing; the first finishes, and its table is the one in the file.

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

/// A fresh-flat sweep (25 angles x 4 loads, one thread) long enough (a second or more) for a
/// second one to start meanwhile.
fn sweep(out: &Path, resume: bool) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_e2e-contact-precompute"));
    c.args([
        "sweep",
        "--quiet",
        "--threads",
        "1",
        "--angles-deg",
        "-6:0.5:6",
        "--loads-n",
        "1e4,5e4,1e5,2.5e5",
        "--out",
    ])
    .arg(out);
    if resume {
        c.arg("--resume");
    }
    c.stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    c
}

#[test]
fn a_second_sweep_into_the_same_out_stops_at_once_naming_the_first() {
    let dir = scratch_dir("concurrent-sweeps");
    let out = dir.join("t.rmct");
    let lock = contact_precompute::lock::lock_path(&out);
    let first = sweep(&out, false).spawn().unwrap();
    let started = std::time::Instant::now();
    while !lock.exists() {
        assert!(
            started.elapsed() < std::time::Duration::from_secs(10),
            "the first sweep never took its lock"
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    for resume in [false, true] {
        let t = std::time::Instant::now();
        let second = sweep(&out, resume).output().unwrap();
        let e = String::from_utf8_lossy(&second.stderr);
        assert_eq!(second.status.code(), Some(1), "resume {resume}: {e}");
        assert!(
            e.contains(&format!(
                "is being written by another process (pid {}",
                first.id()
            )),
            "resume {resume}: {e}"
        );
        assert!(!e.contains("interrupted sweep"), "{e}");
        assert!(t.elapsed() < std::time::Duration::from_secs(2), "{e}");
    }
    let first = first.wait_with_output().unwrap();
    assert!(
        first.status.success(),
        "the first sweep was disturbed: {}",
        String::from_utf8_lossy(&first.stderr)
    );
    let table = tables::read_file(&out).expect("the first sweep's table");
    assert_eq!(table.cases.len(), 25 * 4);
    let left: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "t.rmct")
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
    std::fs::remove_dir_all(&dir).ok();
}
