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
        sim_core::run::scenario::Scenario::from_toml(&stdout, std::path::Path::new("stdout"))
            .unwrap();
    assert_eq!(parsed, sim_core::run::scenario::Scenario::benchmark());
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

/// One passage of the benchmark's flat: the console says what runs before it starts, the
/// summary names the wheels and lists the impact, whose peak and contact loss are the wheel's
/// (the impact windows tile the run), and the plots carry the load case, the wheel names, P0
/// and the impact zoom.
#[test]
fn a_flat_run_reports_its_impact_names_the_wheels_and_zooms_on_the_strike() {
    let dir = scratch("impact");
    let out = dir.join("o");
    let (code, stdout, err) = railmodal(&[
        "simulate",
        "--out",
        out.to_str().unwrap(),
        "--start-m",
        "15.6",
        "--to-m",
        "17.0",
        "--rail-modes",
        "60",
        "--quiet",
    ]);
    assert_eq!(code, 0, "{err}");
    for text in [
        "railmodal simulate: wheelset at 100 km/h; rounded flat 150 x 2.15 mm on wheelset 1 right",
        "Hertz contact (C = 9.000e10 N/m^1.5)",
        "track: 51 sleepers at 0.65 m, 32.50 m of rail",
        "model: modal, 60 rail modes per rail",
        "wheel 1 (wheelset 1 right) at x = 16.250 m: peak",
    ] {
        assert!(stdout.contains(text), "stdout lacks {text:?}:\n{stdout}");
    }
    let s = common::summary_with_contract_keys(&out);
    assert_eq!(
        s["wheel_names"],
        serde_json::json!(["wheelset 1 right", "wheelset 1 left"])
    );
    assert_eq!(s["flat_wheels"], serde_json::json!([1]));
    let impacts = s["impacts"].as_array().unwrap();
    assert_eq!(impacts.len(), 1, "{impacts:?}");
    let i = &impacts[0];
    let num = |v: &serde_json::Value| v.as_f64().unwrap();
    assert_eq!(i["wheel"], 1);
    assert!((num(&i["strike_x_m"]) - 16.25).abs() < 1e-12);
    // The one impact's window holds the whole run: its peak and loss are the wheel's.
    assert_eq!(
        num(&i["peak_contact_force_n"]),
        num(&s["peak_contact_force_n"][0])
    );
    let (loss, total) = (
        num(&i["loss_of_contact_s"]),
        num(&s["loss_of_contact_s"][0]),
    );
    assert!(
        loss > 1e-3 && (loss - total).abs() < 1e-12,
        "{loss} against {total}"
    );
    // A rounded flat strikes within its half length after its centre passes.
    let after = num(&i["peak_x_m"]) - 16.25;
    assert!(
        (0.0..0.075).contains(&after),
        "the peak {after} m after the strike point"
    );
    let svg = |stem: &str| std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
    let zoom = svg("contact_force_impacts");
    for text in [
        "static load P0 = 74.6 kN",
        "rounded flat 150 x 2.15 mm",
        "60 rail modes",
    ] {
        assert!(zoom.contains(text), "the impact zoom lacks {text:?}");
    }
    assert!(out.join("contact_force_impacts.png").exists());
    let by_x = svg("contact_force_vs_x");
    // (The legend wraps a label to its strip: "(flat)" may be on a line of its own.)
    assert!(by_x.contains("wheel 1: wheelset 1 right") && by_x.contains("(flat)"));
    assert!(by_x.contains("wheel 2: wheelset 1 left"));
    std::fs::remove_dir_all(&dir).ok();
}

/// A car on the benchmark's 32.5 m track stops after 0.315 s because every wheel must stay on
/// the track: the run says so (console and summary) and names the track length that gives a
/// run as long as the car; a run with its own end does not warn.
#[test]
fn a_car_cut_short_by_the_track_says_why() {
    let dir = scratch("car");
    let out = dir.join("o");
    let args = |extra: &[&'static str]| {
        let mut a = vec![
            "simulate",
            "--out",
            out.to_str().unwrap(),
            "--vehicle",
            "car",
        ];
        a.extend([
            "--flat",
            "none",
            "--rail-modes",
            "20",
            "--sleeper-modes",
            "2",
            "--quiet",
        ]);
        a.extend_from_slice(extra);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let run = |a: Vec<String>| railmodal(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let (code, _, err) = run(args(&["--output-rate-hz", "2000"]));
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("warning: the run is short")
            && err.contains("travels only 8.75 m (0.315 s)")
            && err.contains("track.sleepers = 70"),
        "{err}"
    );
    let s = common::summary_with_contract_keys(&out);
    assert!((s["simulated_s"].as_f64().unwrap() - 0.315).abs() < 1e-3);
    assert!(s["warnings"].to_string().contains("the run is short"));
    let (code, _, err) = run(args(&["--duration-s", "0.002"]));
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("short"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

/// A reader that stops early (`railmodal scenario --default | head -1`) is no error: the
/// program exits 0 and writes nothing to stderr. The pipe's read end is closed before the
/// program starts, so its first write fails every time.
#[test]
fn a_closed_stdout_pipe_exits_quietly() {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_railmodal"))
        .args(["scenario", "--default"])
        .stdout(writer)
        .stderr(std::process::Stdio::piped())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.is_empty(), "stderr: {err}");
}

/// `simulate --help` shows the defaults of the flags a user changes first.
#[test]
fn simulate_help_shows_the_defaults() {
    let (code, stdout, _) = railmodal(&["simulate", "--help"]);
    assert_eq!(code, 0);
    for text in [
        "[default: 100]",
        "[default: wheelset]",
        "[default: hertz]",
        "[default: rounded, 0.15 m x 2.15 mm",
        "--wheel-radius-m",
        "[default: 0.5]",
        "[default: auto]",
    ] {
        assert!(stdout.contains(text), "the help lacks {text:?}");
    }
    // The program's help cites the source paper, once.
    let (code, stdout, _) = railmodal(&["--help"]);
    assert_eq!(code, 0);
    assert_eq!(
        stdout
            .matches("Journal of Sound and Vibration 293 (2006)")
            .count(),
        1,
        "{stdout}"
    );
    assert!(!stdout.contains("SPEC"), "{stdout}");
}

/// `railmodal simulate --model fe` writes the contract's history columns and summary keys.
#[test]
fn cli_model_fe_writes_the_contract_outputs() {
    let out = scratch("model-fe");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_railmodal"))
        .args([
            "simulate",
            "--model",
            "fe",
            "--flat",
            "none",
            "--start-m",
            "15",
            "--duration-s",
            "0.002",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    let csv = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert_eq!(
        header,
        "t_s,x_m_1,force_n_1,wheel_z_m_1,rail_z_m_1,x_m_2,force_n_2,wheel_z_m_2,rail_z_m_2,\
         rail_seat_force_n_s26_r1,rail_seat_force_n_s26_r2"
    );
    assert_eq!(csv.lines().count(), 1 + 41, "0.002 s at 20 kHz");
    let summary = common::summary_with_contract_keys(&out);
    assert_eq!(summary["model"], "fe");
    assert_eq!(summary["status"], "finished");
    assert_eq!(
        summary["steps"],
        40 * 3,
        "3 steps of 16.7 us per 50 us sample"
    );
    for plot in ["contact_force_vs_x.svg", "contact_force_vs_t.png"] {
        assert!(out.join(plot).exists(), "{plot}");
    }
    let _ = std::fs::remove_dir_all(&out);
}
