//! `railmodal frf` and `railmodal modes-needed` end to end: the contract names (SPEC §10),
//! the files, clear errors naming the flag, exit status.

mod common;

use common::railmodal;

use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    common::scratch("frf", name)
}

/// The rows of a CSV file after its header, parsed as numbers.
fn rows(path: &Path, header: &str) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(header), "{}", path.display());
    lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

fn assert_plot(dir: &Path, stem: &str) {
    for ext in ["svg", "png"] {
        let p = dir.join(format!("{stem}.{ext}"));
        let len = std::fs::metadata(&p).map(|m| m.len()).unwrap_or(0);
        assert!(len > 1000, "{} missing or empty", p.display());
    }
}

const FRF_HEADER: &str = "f_hz,re_m_per_n,im_m_per_n,abs_m_per_n,phase_rad";

/// The default sweep (0–3 kHz by 1 Hz, modal, the rail modes up to 6 kHz): 3001 rows, consistent
/// columns, a positive static receptance, the plot.
#[test]
fn modal_frf_writes_the_contract_csv_and_a_plot() {
    let dir = scratch("modal");
    let out = dir.join("o");
    let (code, stdout, err) =
        railmodal(&["frf", "--x-m", "16.575", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("modal, 266 rail modes per rail (auto: up to 6000 Hz; top 5993 Hz)")
            && stdout.contains("3001 frequencies"),
        "{stdout}"
    );
    let r = rows(&out.join("frf.csv"), FRF_HEADER);
    assert_eq!(r.len(), 3001);
    for (i, row) in r.iter().enumerate() {
        assert_eq!(row[0], i as f64);
        let (re, im) = (row[1], row[2]);
        assert!((row[3] - re.hypot(im)).abs() <= 1e-12 * row[3], "row {i}");
        assert!((row[4] - im.atan2(re)).abs() < 1e-12, "row {i}");
    }
    assert!(r[0][1] > 5e-9 && r[0][1] < 2e-8, "H(0) = {} m/N", r[0][1]);
    assert_plot(&out, "frf");
}

/// The FE method on a coarse grid agrees with the modal one at 0 Hz within 5 % (the modal
/// is stiffer by rail-mode truncation, -3.9 % with 90 modes) and both write the same grid.
#[test]
fn fe_frf_on_a_coarse_grid_agrees_with_the_modal_static_limit() {
    let dir = scratch("fe");
    let grid = [
        "--fmax-hz",
        "400",
        "--df-hz",
        "100",
        "--x-m",
        "16.575",
        "--quiet",
    ];
    let mut h0 = Vec::new();
    for method in ["fe", "modal"] {
        let out = dir.join(method);
        let mut args = vec!["frf", "--method", method, "--out", out.to_str().unwrap()];
        args.extend(grid);
        let (code, _, err) = railmodal(&args);
        assert_eq!(code, 0, "{method}: {err}");
        let r = rows(&out.join("frf.csv"), FRF_HEADER);
        assert_eq!(
            r.iter().map(|r| r[0]).collect::<Vec<_>>(),
            [0.0, 100.0, 200.0, 300.0, 400.0]
        );
        h0.push(r[0][1]);
    }
    let rel = h0[1] / h0[0] - 1.0;
    assert!(rel < 0.0 && rel > -0.05, "modal vs FE H(0): {h0:?}");
}

/// Bad input exits 1 with a message naming the flag and the allowed range.
#[test]
fn bad_frf_input_exits_1_naming_the_flag() {
    let dir = scratch("bad");
    let out = dir.join("o");
    let o = out.to_str().unwrap();
    for (args, want) in [
        (vec!["--x-m", "40"], vec!["--x-m", "32.5"]),
        (vec!["--x-m", "-1"], vec!["--x-m", "0 <= x"]),
        (
            vec!["--x-m", "1", "--fmin-hz", "100", "--fmax-hz", "50"],
            vec!["--fmax-hz", "fmin"],
        ),
        (vec!["--x-m", "1", "--df-hz", "0"], vec!["--df-hz"]),
        (
            vec!["--x-m", "1", "--method", "bem"],
            vec!["--method", "modal or fe"],
        ),
        (
            vec!["--x-m", "1", "--rail-modes", "5000"],
            vec!["--rail-modes", "2000"],
        ),
        (vec![], vec!["--x-m"]),
    ] {
        let mut a = vec!["frf", "--out", o];
        a.extend(&args);
        let (code, _, err) = railmodal(&a);
        assert_eq!(code, 1, "{args:?}: {err}");
        for w in want {
            assert!(err.contains(w), "{args:?}: {err}");
        }
    }
    assert!(
        !out.join("frf.csv").exists(),
        "nothing written on a user error"
    );
}

/// `modes-needed` prints the table and writes the CSV and the plot.
#[test]
fn modes_needed_prints_the_table_and_writes_csv_and_plot() {
    let dir = scratch("modes");
    let out = dir.join("o");
    let (code, stdout, err) = railmodal(&[
        "modes-needed",
        "--bays",
        "35",
        "--fmax-hz",
        "500,1000",
        "--df-hz",
        "5",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("rail modes needed") && stdout.contains("22.75"),
        "{stdout}"
    );
    let r = rows(
        &out.join("modes_needed.csv"),
        "bays,rail_length_m,x_m,fmax_hz,rail_modes,criterion_pct",
    );
    assert_eq!(r.len(), 2);
    assert_eq!((r[0][0], r[0][3], r[1][3]), (35.0, 500.0, 1000.0));
    assert!(
        r[1][4] >= r[0][4],
        "a wider band needs at least as many modes: {r:?}"
    );
    assert!(r.iter().all(|row| row[5] < 2.0), "{r:?}");
    assert_plot(&out, "modes_needed");
}

/// A reference beyond the allowed range, and bad settings, exit 1 naming the flag.
#[test]
fn bad_modes_needed_input_exits_1_naming_the_flag_and_the_limit() {
    let (code, _, err) = railmodal(&["modes-needed", "--reference-modes", "401"]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("--reference-modes") && err.contains("400"),
        "{err}"
    );
    for (flag, value, want) in [
        ("--tolerance-pct", "0", "--tolerance-pct"),
        ("--bays", "0", "--bays"),
        ("--bays", "x", "--bays"),
        ("--fmax-hz", "-5", "--fmax-hz"),
        ("--reference-modes", "0", "--reference-modes"),
    ] {
        let (code, _, err) = railmodal(&["modes-needed", flag, value]);
        assert_eq!(code, 1, "{flag} {value}: {err}");
        assert!(err.contains(want), "{flag} {value}: {err}");
    }
}
