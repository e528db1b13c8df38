//! The command-line contract: JSON keys, CSV columns, exit status 1 with a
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
    tables::test_support::scratch_dir("cp-cli", name)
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

/// The rows of a `--pressure-csv` file: (x, y, p).
fn pressure_rows(path: &std::path::Path) -> Vec<(f64, f64, f64)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("x_m,y_m,pressure_pa"));
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|c| c.parse().unwrap()).collect();
            (v[0], v[1], v[2])
        })
        .collect()
}

/// The round wheel at 100 kN with the pressure field written and drawn: its JSON, the CSV's
/// rows and the Hertz closed form.
fn round_wheel_field(
    name: &str,
) -> (
    serde_json::Value,
    Vec<(f64, f64, f64)>,
    serde_json::Value,
    PathBuf,
) {
    let d = scratch(name);
    let csv = d.join("p.csv");
    let v = json(&run(&[
        "solve",
        "--flat",
        "none",
        "--angle-deg",
        "0",
        "--load-n",
        "1e5",
        "--json",
        "--pressure-csv",
        csv.to_str().unwrap(),
        "--plot",
        d.join("plots").to_str().unwrap(),
    ]));
    let hertz = json(&run(&["hertz", "--load-n", "1e5", "--json"]));
    (v, pressure_rows(&csv), hertz, d)
}

#[test]
fn pressure_csv_carries_the_load_is_symmetric_and_peaks_at_hertz_p0() {
    let (v, rows, hertz, d) = round_wheel_field("field");
    assert_eq!(
        rows.len() as u64,
        v["cells"].as_u64().unwrap(),
        "one row a cell"
    );
    let cell = v["cell_size_m"].as_array().unwrap();
    let area = cell[0].as_f64().unwrap() * cell[1].as_f64().unwrap();
    // Equilibrium: sum p dA = F, to the solver's tolerance (1e-6 relative).
    let load: f64 = rows.iter().map(|r| r.2 * area).sum();
    assert!((load / 1e5 - 1.0).abs() < 1e-6, "sum p dA = {load} N");
    // The round wheel's field is symmetric in x and in y (to the solver's tolerance).
    let pmax = rows.iter().map(|r| r.2).fold(0.0, f64::max);
    let key = |x: f64, y: f64| ((x * 1e7).round() as i64, (y * 1e7).round() as i64);
    let field: std::collections::HashMap<_, _> =
        rows.iter().map(|&(x, y, p)| (key(x, y), p)).collect();
    let mut mirrored = 0;
    for &(x, y, p) in &rows {
        for k in [key(-x, y), key(x, -y)] {
            if let Some(&q) = field.get(&k) {
                mirrored += 1;
                assert!((p - q).abs() < 1e-4 * pmax, "p({x}, {y}) = {p}, mirror {q}");
            }
        }
    }
    assert!(
        mirrored > rows.len(),
        "most cells have mirror images ({mirrored})"
    );
    // The peak is Hertz's p0 within the 1 % of the mesh tests.
    let p0 = hertz["max_pressure_pa"].as_f64().unwrap();
    assert!(
        (pmax / p0 - 1.0).abs() < 0.01,
        "p_max {pmax}, Hertz p0 {p0}"
    );
    for ext in ["svg", "png"] {
        let f = d.join("plots").join(format!("pressure.{ext}"));
        assert!(
            std::fs::metadata(&f).unwrap().len() > 1000,
            "{}",
            f.display()
        );
    }
}

/// The equivalent semi-axes (pressure second moments) of the round wheel are Hertz's a, b
/// within 0.5 %, where the cell-bound patch extents are off by up to a cell (2.6 % in y here).
#[test]
fn equivalent_semi_axes_match_hertz_within_half_a_percent() {
    let (v, _, hertz, _) = round_wheel_field("semi-axes");
    let f = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap();
    let (a, b) = (
        f(&v, "equivalent_semi_axis_x_m"),
        f(&v, "equivalent_semi_axis_y_m"),
    );
    let (ah, bh) = (f(&hertz, "semi_axis_x_m"), f(&hertz, "semi_axis_y_m"));
    let half = |k: &str| {
        let e = v[k].as_array().unwrap();
        0.5 * (e[1].as_f64().unwrap() - e[0].as_f64().unwrap())
    };
    println!(
        "a {:+.3} % (cell bounds {:+.3} %), b {:+.3} % (cell bounds {:+.3} %)",
        100.0 * (a / ah - 1.0),
        100.0 * (half("patch_x_m") / ah - 1.0),
        100.0 * (b / bh - 1.0),
        100.0 * (half("patch_y_m") / bh - 1.0)
    );
    assert!((a / ah - 1.0).abs() < 0.005, "a = {a}, Hertz {ah}");
    assert!((b / bh - 1.0).abs() < 0.005, "b = {b}, Hertz {bh}");
    assert!((b / bh - 1.0).abs() < (half("patch_y_m") / bh - 1.0).abs());
}

/// `args` with stdout a pipe whose reader is already closed: every write fails with EPIPE.
fn run_into_closed_pipe(args: &[&str]) -> Output {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    bin()
        .args(args)
        .stdout(writer)
        .stderr(std::process::Stdio::piped())
        .output()
        .unwrap()
}

#[test]
fn a_closed_stdout_ends_every_command_quietly() {
    let d = scratch("epipe");
    let table = d.join("t.rmct");
    let t = table.to_str().unwrap();
    let sweep = run(&[
        "sweep",
        "--flat",
        "none",
        "--angles-deg",
        "0",
        "--loads-n",
        "2e4,1e5",
        "--out",
        t,
        "--quiet",
    ]);
    assert!(
        sweep.status.success(),
        "{}",
        String::from_utf8_lossy(&sweep.stderr)
    );
    let csv = d.join("csv");
    let part = d.join("p.part");
    let merged = d.join("m.rmct");
    let cases: Vec<Vec<&str>> = vec![
        vec!["report", t, "--json"],
        vec!["report", t],
        vec!["solve", "--angle-deg", "1", "--load-n", "5e4", "--json"],
        vec!["hertz", "--load-n", "1e5"],
        vec!["config"],
        vec!["export", t, "--csv", csv.to_str().unwrap()],
        vec!["--help"],
        vec![
            "sweep",
            "--flat",
            "none",
            "--angles-deg",
            "0",
            "--loads-n",
            "2e4,1e5",
            "--shard",
            "1/1",
            "--out",
            part.to_str().unwrap(),
            "--quiet",
        ],
        vec![
            "merge",
            part.to_str().unwrap(),
            "--out",
            merged.to_str().unwrap(),
        ],
    ];
    for args in cases {
        let out = run_into_closed_pipe(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.is_empty(), "{args:?} wrote to stderr: {err}");
        assert_eq!(out.status.code(), Some(0), "{args:?}");
    }
}

#[test]
fn help_lists_only_the_flags_a_command_uses_and_cites_the_paper_once() {
    let help = |args: &[&str]| String::from_utf8(run(args).stdout).unwrap();
    let hertz = help(&["hertz", "--help"]);
    for ignored in [
        "--flat",
        "--solver",
        "--cell-size-m",
        "--profile-csv",
        "--cells-across",
    ] {
        assert!(
            !hertz.contains(ignored),
            "hertz --help lists {ignored}:\n{hertz}"
        );
    }
    assert!(hertz.contains("--wheel-radius-m") && hertz.contains("--rail-young-pa"));
    for command in ["report", "export", "merge"] {
        let text = help(&[command, "--help"]);
        for ignored in ["--flat", "--wheel-radius-m", "--solver", "--young-pa"] {
            assert!(
                !text.contains(ignored),
                "{command} --help lists {ignored}:\n{text}"
            );
        }
    }
    for command in ["solve", "sweep", "config"] {
        let text = help(&[command, "--help"]);
        assert!(
            text.contains("--flat-length-m") && text.contains("--solver"),
            "{text}"
        );
    }
    let top = help(&["--help"]);
    assert_eq!(
        top.matches("Journal of Sound and Vibration").count(),
        1,
        "{top}"
    );
    assert!(top.contains("Baeza") && top.contains("(2006)"), "{top}");
    for command in [
        "", "solve", "sweep", "hertz", "report", "export", "merge", "config",
    ] {
        let args: Vec<&str> = [command, "--help"]
            .into_iter()
            .filter(|a| !a.is_empty())
            .collect();
        let text = help(&args);
        assert!(
            !text.contains("SPEC"),
            "{command} --help says SPEC:\n{text}"
        );
    }
}

#[test]
fn geometry_flags_before_or_after_the_command_give_the_same_case() {
    let before = json(&run(&[
        "--flat-length-m",
        "0.06",
        "solve",
        "--angle-deg",
        "1",
        "--load-n",
        "5e4",
        "--json",
    ]));
    let after = json(&run(&[
        "solve",
        "--angle-deg",
        "1",
        "--load-n",
        "5e4",
        "--json",
        "--flat-length-m",
        "0.06",
    ]));
    assert_eq!(before, after);
    let default = json(&run(&[
        "solve",
        "--angle-deg",
        "1",
        "--load-n",
        "5e4",
        "--json",
    ]));
    assert_ne!(before["rigid_drop_m"], default["rigid_drop_m"]);
}

/// Every table and key of a printed config, as `[table]` and `key`.
fn toml_names(value: &toml::Value, table: &str, out: &mut Vec<String>) {
    if let toml::Value::Table(t) = value {
        if !table.is_empty() {
            out.push(format!("[{table}]"));
        }
        for (key, v) in t {
            if v.is_table() {
                let path = if table.is_empty() {
                    key.clone()
                } else {
                    format!("{table}.{key}")
                };
                toml_names(v, &path, out);
            } else {
                out.push(key.clone());
            }
        }
    }
}

#[test]
fn config_header_names_every_table_and_key_it_prints() {
    for flags in [
        &[][..],
        &["--flat", "rounded", "--cell-size-m", "2e-4,1e-4"][..],
    ] {
        let out = run(&[&["config"][..], flags].concat());
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).unwrap();
        let header: String = text
            .lines()
            .take_while(|l| l.starts_with('#'))
            .collect::<Vec<_>>()
            .join("\n");
        let value: toml::Value = text.parse().expect("config prints valid TOML");
        let mut names = Vec::new();
        toml_names(&value, "", &mut names);
        assert!(names.len() > 20, "{names:?}");
        for name in names {
            assert!(header.contains(&name), "the header lacks {name}:\n{header}");
        }
    }
}
