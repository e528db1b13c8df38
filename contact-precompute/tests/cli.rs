//! The command-line contract of SPEC §10: JSON keys, CSV columns, exit status 1 with a
//! message that names the flag on user errors, never a panic.

use std::path::PathBuf;
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_contact-precompute"))
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("the binary runs")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cp-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

#[test]
fn solve_json_has_the_contract_keys() {
    let v = json(&run(&[
        "solve",
        "--angle-deg",
        "2",
        "--load-n",
        "80000",
        "--json",
    ]));
    for key in [
        "angle_rad",
        "load_n",
        "rigid_drop_m",
        "elastic_approach_m",
        "pressure_centre_x_m",
        "pressure_centre_y_m",
        "contact_area_m2",
        "max_pressure_pa",
        "patch_x_m",
        "patch_y_m",
        "cells",
        "cell_size_m",
        "solver",
        "iterations",
        "complementarity_violation",
    ] {
        assert!(v.get(key).is_some(), "solve --json lacks {key}: {v}");
    }
    assert_eq!(v["solver"], "cg", "cg is the default solver");
    assert_eq!(v["patch_x_m"].as_array().unwrap().len(), 2);
    assert!((v["angle_rad"].as_f64().unwrap() - 2f64.to_radians()).abs() < 1e-15);
}

#[test]
fn hertz_json_has_the_contract_keys_and_the_closed_form() {
    let v = json(&run(&["hertz", "--load-n", "100000", "--json"]));
    for key in [
        "semi_axis_x_m",
        "semi_axis_y_m",
        "max_pressure_pa",
        "approach_m",
        "hertz_constant",
    ] {
        assert!(v.get(key).is_some(), "hertz --json lacks {key}");
    }
    // F = k_H delta^1.5 at the load given.
    let (k, d) = (
        v["hertz_constant"].as_f64().unwrap(),
        v["approach_m"].as_f64().unwrap(),
    );
    assert!((k * d.powf(1.5) / 1e5 - 1.0).abs() < 1e-12);
}

fn assert_user_error(args: &[&str], names: &str) {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{args:?} exits 1; stderr: {err}"
    );
    assert!(
        err.contains(names),
        "{args:?}: message should name {names}: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn user_errors_exit_1_and_name_the_flag() {
    assert_user_error(&["solve", "--angle-deg", "0", "--load-n", "-5"], "--load-n");
    assert_user_error(
        &[
            "solve",
            "--angle-deg",
            "0",
            "--load-n",
            "1e5",
            "--flat-length-m",
            "1.5",
        ],
        "--flat-length-m",
    );
    assert_user_error(
        &[
            "solve",
            "--angle-deg",
            "0",
            "--load-n",
            "1e5",
            "--poisson",
            "0.7",
        ],
        "--poisson",
    );
    assert_user_error(
        &[
            "solve",
            "--angle-deg",
            "0",
            "--load-n",
            "1e5",
            "--solver",
            "lu",
        ],
        "--solver",
    );
    assert_user_error(
        &[
            "solve",
            "--angle-deg",
            "0",
            "--load-n",
            "1e5",
            "--flat",
            "fresh",
            "--flat-depth-m",
            "1e-3",
        ],
        "--flat-depth-m",
    );
    assert_user_error(
        &[
            "solve",
            "--angle-deg",
            "0",
            "--load-n",
            "1e5",
            "--cell-size-m",
            "x",
        ],
        "--cell-size-m",
    );
    assert_user_error(
        &[
            "sweep",
            "--angles-deg",
            "-10:0.3:10",
            "--loads-n",
            "1e4,2e4",
            "--out",
            "/tmp/x.rmct",
        ],
        "--angles-deg",
    );
    assert_user_error(
        &[
            "sweep",
            "--angles-deg",
            "0",
            "--loads-n",
            "2e4,1e4",
            "--out",
            "/tmp/x.rmct",
        ],
        "--loads-n",
    );
    assert_user_error(
        &["sweep", "--preset", "fast", "--out", "/tmp/x.rmct"],
        "--preset",
    );
    assert_user_error(
        &[
            "solve",
            "--angle-deg",
            "0",
            "--load-n",
            "1e5",
            "--profile-csv",
            "/nonexistent.csv",
        ],
        "/nonexistent.csv",
    );
    assert_user_error(&["report", "/nonexistent.rmct"], "/nonexistent.rmct");
    assert_user_error(&["solve", "--bogus"], "--bogus");
    for shard in ["0/4", "5/4", "2", "a/b"] {
        assert_user_error(
            &["sweep", "--shard", shard, "--out", "/tmp/x.part"],
            "--shard",
        );
    }
    // A shard owns whole angles: no more shards than angles.
    assert_user_error(
        &[
            "sweep",
            "--angles-deg",
            "0:1:2",
            "--loads-n",
            "2e4,1e5",
            "--shard",
            "4/4",
            "--out",
            "/tmp/x.part",
        ],
        "at most 3 shards",
    );
    assert_user_error(&["merge", "--out", "/tmp/x.rmct"], "<PART>");
    assert_user_error(
        &["merge", "/nonexistent.part", "--out", "/tmp/x.rmct"],
        "/nonexistent.part",
    );
}

#[test]
fn damaged_table_is_a_clear_error_not_a_panic() {
    let d = scratch("damaged");
    let f = d.join("garbage.rmct");
    std::fs::write(&f, b"this is not a table at all, just text").unwrap();
    assert_user_error(
        &["report", f.to_str().unwrap()],
        "not a railmodal contact table",
    );
}

#[test]
fn bad_config_key_is_named() {
    let d = scratch("config");
    let f = d.join("c.toml");
    std::fs::write(
        &f,
        "[geometry]\nwheel_radius_m = 0.5\nflat_lenght_m = 0.1\n",
    )
    .unwrap();
    assert_user_error(
        &[
            "sweep",
            "--config",
            f.to_str().unwrap(),
            "--out",
            "/tmp/x.rmct",
        ],
        "flat_lenght_m",
    );
}

#[test]
fn profile_csv_wheel_sweeps_and_a_dent_drops_the_wheel() {
    let d = scratch("profile");
    let csv = d.join("wheel.csv");
    // A 0.5 mm deep V-shaped dent 60 mrad wide, round elsewhere.
    std::fs::write(
        &csv,
        "angle_rad,radius_deviation_m\n-3.0,0\n-0.03,0\n0.0,-0.0005\n0.03,0\n3.0,0\n",
    )
    .unwrap();
    let v = json(&run(&[
        "solve",
        "--profile-csv",
        csv.to_str().unwrap(),
        "--angle-deg",
        "0",
        "--load-n",
        "50000",
        "--json",
    ]));
    let eta = v["rigid_drop_m"].as_f64().unwrap();
    assert!(
        eta > 0.0 && eta < 5e-4,
        "the dent lowers the wheel by less than its depth: {eta}"
    );
}

#[test]
fn sweep_export_and_report_work_from_the_command_line() {
    let d = scratch("sweep");
    let table = d.join("t.rmct");
    let out = run(&[
        "sweep",
        "--flat",
        "rounded",
        "--angles-deg",
        "-4:4:4",
        "--loads-n",
        "20000,100000",
        "--out",
        table.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = d.join("csv");
    assert!(run(&[
        "export",
        table.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap()
    ])
    .status
    .success());
    let cases = std::fs::read_to_string(csv.join("cases.csv")).unwrap();
    assert_eq!(
        cases.lines().count(),
        1 + 3 * 2,
        "header plus one row per case"
    );
    let report = run(&[
        "report",
        table.to_str().unwrap(),
        "--plots",
        d.join("plots").to_str().unwrap(),
    ]);
    assert!(
        report.status.success(),
        "{}",
        String::from_utf8_lossy(&report.stderr)
    );
    assert!(d.join("plots").join("gamma_vs_angle.png").exists());
}
