//! The `railmodal` command line: the contract names, clear errors on bad input, exit status.

mod common;

use common::railmodal;

use std::path::PathBuf;

fn scratch(name: &str) -> PathBuf {
    common::scratch("cli", name)
}

#[test]
fn scenario_default_prints_the_benchmark_that_parses_back() {
    let (code, stdout, _) = railmodal(&["scenario", "--default"]);
    assert_eq!(code, 0);
    let parsed =
        sim_core::scenario::Scenario::from_toml(&stdout, std::path::Path::new("stdout")).unwrap();
    assert_eq!(parsed, sim_core::scenario::Scenario::benchmark());
    assert!(stdout.contains("sleepers = 51") && stdout.contains("rail_modes = \"auto\""));
}

#[test]
fn bad_values_and_unknown_keys_exit_1_naming_the_flag_or_key() {
    let dir = scratch("bad");
    let out = dir.join("o");
    let out = out.to_str().unwrap();
    let (code, _, err) = railmodal(&["simulate", "--out", out, "--speed-kmh", "-3"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("--speed-kmh") && err.contains("500"), "{err}");
    let (code, _, err) = railmodal(&["simulate", "--out", out, "--vehicle", "tram"]);
    assert_eq!(code, 1);
    assert!(
        err.contains("--vehicle") && err.contains("wheelset"),
        "{err}"
    );
    let (code, _, err) = railmodal(&["simulate", "--out", out, "--model", "beam"]);
    assert_eq!(code, 1);
    assert!(err.contains("--model") && err.contains("fe"), "{err}");
    let file = dir.join("s.toml");
    std::fs::write(&file, "[track]\nsleeper_count = 10\n").unwrap();
    let (code, _, err) = railmodal(&["simulate", file.to_str().unwrap(), "--out", out]);
    assert_eq!(code, 1);
    assert!(err.contains("sleeper_count"), "{err}");
    let (code, _, err) = railmodal(&["simulate", "--out", out, "--rail-modes", "5000"]);
    assert_eq!(code, 1);
    assert!(err.contains("--rail-modes"), "{err}");
}

#[test]
fn a_short_run_writes_the_contract_columns_and_keys() {
    let dir = scratch("run");
    let out = dir.join("o");
    let (code, stdout, err) = railmodal(&[
        "simulate",
        "--out",
        out.to_str().unwrap(),
        "--flat",
        "none",
        "--duration-s",
        "0.01",
        "--rail-modes",
        "30",
        "--quiet",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("finished"), "{stdout}");
    let csv = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.starts_with(
            "t_s,x_m_1,force_n_1,wheel_z_m_1,rail_z_m_1,x_m_2,force_n_2,wheel_z_m_2,rail_z_m_2"
        ),
        "{header}"
    );
    let rows = csv.lines().count() - 1;
    assert_eq!(rows, 201, "0.01 s at 20 kHz is 201 samples");
    let summary = common::summary_with_contract_keys(&out);
    assert_eq!(summary["peak_contact_force_n"].as_array().unwrap().len(), 2);
    for stem in [
        "contact_force_vs_x",
        "contact_force_vs_t",
        "rail_seat_forces",
    ] {
        assert!(
            out.join(format!("{stem}.svg")).exists() && out.join(format!("{stem}.png")).exists()
        );
    }
}
