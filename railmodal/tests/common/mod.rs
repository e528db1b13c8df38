//! Helpers shared by the end-to-end tests of `railmodal`.
#![allow(dead_code)] // each test file uses a part

use std::path::{Path, PathBuf};
use std::process::Command;

/// Run the `railmodal` binary: (exit code, stdout, stderr).
pub fn railmodal(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_railmodal"))
        .args(args)
        .output()
        .expect("the binary runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A fresh, empty scratch folder `railmodal-{suite}-{pid}-{name}` in the temporary directory.
pub fn scratch(suite: &str, name: &str) -> PathBuf {
    tables::test_support::scratch_dir(suite, name)
}

/// `summary.json` of a run in `dir`, checked to hold every key of the SPEC §10 contract.
pub fn summary_with_contract_keys(dir: &Path) -> serde_json::Value {
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for key in [
        "static_contact_force_n",
        "static_rail_deflection_m",
        "peak_contact_force_n",
        "min_contact_force_n",
        "loss_of_contact_s",
        "steps",
        "wall_time_s",
    ] {
        assert!(summary.get(key).is_some(), "summary.json lacks {key}");
    }
    summary
}
