//! `railmodal study` end to end: a study's runs are the runs of `railmodal simulate` with the
//! same settings (bit for bit), its results.csv is the same after a kill and a resume, for
//! any thread count and for merged shards, bad grid values name their key, and a table the
//! contact solver refuses fails its run alone.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::railmodal;
use railmodal::study::runner::{CheckpointHeader, RunRecord};
use tables::codec::RecordLog;

fn scratch(name: &str) -> PathBuf {
    common::scratch("study", name)
}

/// A base scenario without plots (they cost more than the short runs).
const BASE: &str = "[output]\nplots = false\n";

/// The tests' study: 2 speeds x 2 strike positions x 2 flats, the paper's wheelset.
const STUDY: &str = r#"
base = "base.toml"
[grid]
speed_kmh = [60, 120]
strike_phase = [0.0, 0.5]
[[grid.flat]]
kind = "rounded"
length_m = [0.15]
depth_m = [2.15e-3]
[[grid.flat]]
kind = "fresh"
length_m = [0.0927]
[output]
plots = false
"#;

/// Write `study` (and the base scenario) into `dir`; the study file's path.
fn write_study(dir: &Path, study: &str) -> PathBuf {
    std::fs::write(dir.join("base.toml"), BASE).unwrap();
    let path = dir.join("study.toml");
    std::fs::write(&path, study).unwrap();
    path
}

/// `railmodal study` with `extra` flags, which must succeed.
fn study(file: &Path, out: &Path, extra: &[&str]) {
    let mut args = vec![
        "study",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    args.extend_from_slice(extra);
    let (code, stdout, stderr) = railmodal(&args);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
}

/// results.csv as rows of named fields.
fn rows(out: &Path) -> Vec<Vec<(String, String)>> {
    let text = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            header
                .iter()
                .cloned()
                .zip(l.split(',').map(String::from))
                .collect()
        })
        .collect()
}

fn field<'a>(row: &'a [(String, String)], name: &str) -> &'a str {
    &row.iter()
        .find(|(k, _)| k == name)
        .unwrap_or_else(|| panic!("no column {name}"))
        .1
}

/// results.csv without its last column, `wall_time_s` (measured, so never repeatable).
fn results_without_wall_time(out: &Path) -> String {
    let text = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert!(text.lines().next().unwrap().ends_with(",wall_time_s"));
    text.lines()
        .map(|l| l.rsplit_once(',').unwrap().0)
        .collect::<Vec<_>>()
        .join("\n")
}

fn num(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap()
}

/// The default run-in has settled: the impact's peak moves less than 0.3 % when the run-in
/// grows by 5 m (120 km/h, where the settling is slowest; see `study::placement`).
#[test]
fn the_default_run_in_has_settled() {
    use railmodal::study::definition::{RunPoint, RunWindow, StudyContact};
    use railmodal::study::placement::{run_scenario, DEFAULT_RUN_IN_M};
    let mut base = sim_core::run::scenario::Scenario::benchmark();
    base.output.plots = false;
    let p = RunPoint {
        speed_kmh: 120.0,
        flat_kind: tables::FlatKind::Rounded,
        flat_length_m: Some(0.15),
        flat_depth_m: Some(2.15e-3),
        strike_phase: Some(0.0),
        wheel_radius_m: 0.5,
        vehicle: sim_core::vehicle::VehicleKind::Wheelset,
        contact: StudyContact::Hertz,
        model: sim_core::run::scenario::TrackModel::Modal,
        flat_entry: 0,
    };
    let peak = |run_in: Option<f64>| {
        let window = RunWindow {
            run_in_m: run_in,
            run_out_m: Some(0.5),
        };
        let (s, placement) = run_scenario(&base, &p, &window, None, false).unwrap();
        let r = sim_core::io::simulate::run_in_memory(&s, &Default::default(), &Default::default())
            .unwrap();
        let x_f = placement.flat_position_m.unwrap();
        let impacts: Vec<_> = r.summary.impacts.iter().filter(|i| i.wheel == 1).collect();
        let strike = impacts
            .iter()
            .find(|i| (i.strike_x_m - x_f).abs() < 1e-9)
            .unwrap();
        strike.peak_contact_force_n
    };
    let (default, longer) = (peak(None), peak(Some(DEFAULT_RUN_IN_M + 5.0)));
    let change = default / longer - 1.0;
    assert!(
        change.abs() < 3e-3,
        "{default} N vs {longer} N with 5 m more: {change:e}"
    );
}

#[test]
fn each_run_is_bit_identical_to_the_same_simulate() {
    let dir = scratch("vs-simulate");
    let file = write_study(&dir, STUDY);
    let out = dir.join("out");
    study(&file, &out, &[]);
    let rows = rows(&out);
    assert_eq!(rows.len(), 8);
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(field(r, "status"), "finished");
        let run = dir.join(format!("simulate-{k}"));
        let mut args = vec![
            "simulate".to_string(),
            dir.join("base.toml").to_string_lossy().into_owned(),
            "--quiet".into(),
            "--out".into(),
            run.to_string_lossy().into_owned(),
        ];
        for (flag, column) in [
            ("--speed-kmh", "speed_kmh"),
            ("--flat", "flat_kind"),
            ("--flat-length-m", "flat_length_m"),
            ("--flat-position-m", "flat_position_m"),
            ("--flat-strikes-from-m", "flat_strikes_from_m"),
            ("--start-m", "start_m"),
            ("--to-m", "to_m"),
        ] {
            args.push(flag.into());
            args.push(field(r, column).into());
        }
        if field(r, "flat_kind") == "rounded" {
            args.push("--flat-depth-m".into());
            args.push(field(r, "flat_depth_m").into());
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (code, _, stderr) = railmodal(&args);
        assert_eq!(code, 0, "{stderr}");
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap())
                .unwrap();
        let x_f: f64 = field(r, "flat_position_m").parse().unwrap();
        let impact = s["impacts"]
            .as_array()
            .unwrap()
            .iter()
            .find(|i| i["wheel"] == 1 && (num(&i["strike_x_m"]) - x_f).abs() < 1e-9)
            .expect("the strike's impact");
        let same = |column: &str, v: f64| {
            let study: f64 = field(r, column).parse().unwrap();
            assert_eq!(
                study.to_bits(),
                v.to_bits(),
                "run {}: {column} {study} vs {v}",
                k + 1
            );
        };
        same("impact_peak_force_n", num(&impact["peak_contact_force_n"]));
        same("impact_min_force_n", num(&impact["min_contact_force_n"]));
        same(
            "impact_loss_of_contact_s",
            num(&impact["loss_of_contact_s"]),
        );
        same("peak_contact_force_n_2", num(&s["peak_contact_force_n"][1]));
        same(
            "static_contact_force_n",
            num(&s["static_contact_force_n"][0]),
        );
        same("steps", num(&s["steps"]));
    }
    // The strike positions are over a sleeper and mid-bay of the paper's 0.65 m bays.
    for r in &rows {
        let x: f64 = field(r, "flat_position_m").parse().unwrap();
        let phase: f64 = field(r, "strike_phase").parse().unwrap();
        assert!(((x / 0.65).fract() - phase).abs() < 1e-9, "{x} {phase}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Finished runs in the checkpoint of `out` (0 before it exists).
fn checkpoint_records(out: &Path) -> usize {
    RecordLog::read::<CheckpointHeader, RunRecord>(out.join("checkpoint.rmlog"))
        .map(|(_, r, _)| r.len())
        .unwrap_or(0)
}

#[test]
fn a_killed_study_resumes_and_shards_merge_to_the_same_results_for_any_thread_count() {
    let dir = scratch("resume");
    let file = write_study(&dir, STUDY);
    let whole = dir.join("whole");
    study(&file, &whole, &["--threads", "2"]);
    let expected = results_without_wall_time(&whole);

    // Kill -9 a one-thread study once two runs are in its checkpoint, then resume it.
    let killed = dir.join("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_railmodal"))
        .args([
            "study",
            file.to_str().unwrap(),
            "--out",
            killed.to_str().unwrap(),
        ])
        .args(["--quiet", "--threads", "1"])
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while checkpoint_records(&killed) < 2 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the study ended before the kill"
        );
        assert!(t0.elapsed().as_secs() < 300, "no progress");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = checkpoint_records(&killed);
    assert!((2..8).contains(&before), "{before} runs at the kill");
    // Without --resume the checkpoint is not overwritten.
    let (code, _, stderr) = railmodal(&[
        "study",
        file.to_str().unwrap(),
        "--out",
        killed.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 1);
    assert!(stderr.contains("--resume"), "{stderr}");
    study(&file, &killed, &["--resume", "--threads", "1"]);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(killed.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(s["resumed"].as_u64().unwrap() as usize, before);
    assert_eq!(results_without_wall_time(&killed), expected);

    // Two shards, merged.
    let parts: Vec<PathBuf> = (1..=2).map(|i| dir.join(format!("part{i}"))).collect();
    for (i, p) in parts.iter().enumerate() {
        study(&file, p, &["--shard", &format!("{}/2", i + 1)]);
        assert_eq!(rows(p).len(), 4);
    }
    let merged = dir.join("merged");
    let (code, _, stderr) = railmodal(&[
        "study-merge",
        parts[0].to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "one part of two");
    assert!(stderr.contains("shard 2/2 is missing"), "{stderr}");
    let (code, _, stderr) = railmodal(&[
        "study-merge",
        parts[0].to_str().unwrap(),
        parts[1].to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(results_without_wall_time(&merged), expected);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_grid_value_names_the_key_and_the_allowed_range() {
    let dir = scratch("bad");
    for (text, expect) in [
        (
            "[grid]\nspeed_kmh = [50, 900]\n",
            "grid.speed_kmh[1]: 900; allowed 0 < V <= 500 km/h",
        ),
        (
            "[grid]\nstrike_phase = [-0.1]\n",
            "grid.strike_phase[0]: -0.1; allowed 0 <= phase < 1",
        ),
        ("[grid]\nspeed = [50]\n", "unknown field `speed`"),
        ("[run]\nrun_in_m = 40.0\n", "track.sleepers"),
    ] {
        let file = write_study(&dir, text);
        let (code, _, stderr) = railmodal(&[
            "study",
            file.to_str().unwrap(),
            "--out",
            dir.join("o").to_str().unwrap(),
        ]);
        assert_eq!(code, 1, "{text}");
        assert!(stderr.contains(expect), "{text}: {stderr}");
        assert!(!dir.join("o").join("results.csv").exists(), "nothing run");
    }
    let (code, stdout, _) = railmodal(&["study", "--example"]);
    assert_eq!(code, 0);
    assert!(stdout.contains("[[grid.flat]]"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_table_the_contact_solver_refuses_fails_its_run_alone_and_tables_are_cached() {
    let dir = scratch("tables");
    // R = 0.3 m: the contact solver takes a rounded flat up to R / 10 = 30 mm deep, the
    // simulator deeper; the 40 mm flat's run must fail, the fresh flat's must run.
    let text = r#"
base = "base.toml"
[grid]
speed_kmh = [80]
wheel_radius_m = [0.3]
contact = ["table"]
[[grid.flat]]
kind = "rounded"
length_m = [0.15]
depth_m = [0.04]
[[grid.flat]]
kind = "fresh"
length_m = [0.06]
[tables]
angles_deg = "-10:1:10"
loads_n = [20e3, 80e3, 200e3, 400e3]
dir = "cache"
[output]
plots = false
"#;
    let file = write_study(&dir, text);
    let out = dir.join("out");
    study(&file, &out, &[]);
    let r = rows(&out);
    assert_eq!(r.len(), 2);
    assert_eq!(field(&r[0], "status"), "failed");
    assert!(field(&r[0], "message").contains("flat depth"), "{:?}", r[0]);
    assert_eq!(field(&r[1], "status"), "finished");
    let tables: Vec<_> = std::fs::read_dir(dir.join("cache"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "rmct"))
        .collect();
    assert_eq!(tables.len(), 1, "{tables:?}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["runs_failed"], 1);
    assert!(summary["failures"][0]["message"]
        .as_str()
        .unwrap()
        .contains("flat depth"));

    // The run is the simulation with that table; a second study reuses the cached table.
    let modified = std::fs::metadata(&tables[0]).unwrap().modified().unwrap();
    let again = dir.join("again");
    study(&file, &again, &[]);
    assert_eq!(
        std::fs::metadata(&tables[0]).unwrap().modified().unwrap(),
        modified
    );
    assert_eq!(
        results_without_wall_time(&again),
        results_without_wall_time(&out)
    );
    let sim = dir.join("sim");
    let row = &r[1];
    let (code, _, stderr) = railmodal(&[
        "simulate",
        dir.join("base.toml").to_str().unwrap(),
        "--quiet",
        "--out",
        sim.to_str().unwrap(),
        "--contact",
        tables[0].to_str().unwrap(),
        "--wheel-radius-m",
        "0.3",
        "--speed-kmh",
        "80",
        "--flat",
        "fresh",
        "--flat-length-m",
        "0.06",
        "--flat-position-m",
        field(row, "flat_position_m"),
        "--flat-strikes-from-m",
        field(row, "flat_strikes_from_m"),
        "--start-m",
        field(row, "start_m"),
        "--to-m",
        field(row, "to_m"),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sim.join("summary.json")).unwrap()).unwrap();
    let peak: f64 = field(row, "peak_contact_force_n_1").parse().unwrap();
    assert_eq!(peak.to_bits(), num(&s["peak_contact_force_n"][0]).to_bits());
    let _ = std::fs::remove_dir_all(&dir);
}
