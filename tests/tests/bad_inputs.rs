//! The bad-input catalogue: what a new user may type, run through both programs, with the
//! exit status each must give and a word its message must contain. None may panic (exit 101),
//! abort (134), hang or take more than 2 s; a user error is exit status 1 with a message that
//! names the flag, key or file (SPEC §10).
//!
//! The programs are this package's `e2e-contact-precompute` and `e2e-railmodal`, whose `main`
//! is the real binaries' (`contact_precompute::cli::main`, `railmodal::cli::main`), so that the
//! catalogue always runs the current code. `{dir}` in an argument is the scratch folder with
//! the fixtures (tables, configs, a damaged checkpoint, a held lock) made by [`fixtures`].
//!
//! `cargo test -p railmodal-e2e --test bad_inputs -- --nocapture` prints the table of results.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc::RecvTimeoutError;
use std::time::{Duration, Instant};

use contact_precompute::sweep::{CaseRecord, CheckpointHeader};
use railmodal_e2e::{angles_deg, scratch_dir};
use tables::codec::RecordLog;
use tables::test_support::hertz_table;
use tables::WheelSurface;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Bin {
    Cp,
    Rm,
}

/// One case: the program, its arguments, the exit status, a word of the message (stderr and
/// stdout together, case-insensitive), and whether stderr is `/dev/full`.
struct Case {
    bin: Bin,
    args: &'static [&'static str],
    code: i32,
    word: &'static str,
    stderr_full: bool,
    /// A path (with `{dir}`) that must not exist afterwards: no checkpoint left behind.
    absent: Option<&'static str>,
}

const fn cp(args: &'static [&'static str], code: i32, word: &'static str) -> Case {
    Case {
        bin: Bin::Cp,
        args,
        code,
        word,
        stderr_full: false,
        absent: None,
    }
}

const fn rm(args: &'static [&'static str], code: i32, word: &'static str) -> Case {
    Case {
        bin: Bin::Rm,
        args,
        code,
        word,
        stderr_full: false,
        absent: None,
    }
}

const fn full_stderr(mut c: Case) -> Case {
    c.stderr_full = true;
    c
}

const fn leaves_no(mut c: Case, path: &'static str) -> Case {
    c.absent = Some(path);
    c
}

/// The catalogue.
fn catalogue() -> Vec<Case> {
    vec![
        // ---- contact-precompute: bounded work and memory
        cp(
            &[
                "solve",
                "--cell-size-m",
                "1e-9",
                "--angle-deg",
                "3",
                "--load-n",
                "1e5",
            ],
            1,
            "max_cells",
        ),
        cp(
            &[
                "solve",
                "--cell-size-m",
                "1e-6",
                "--angle-deg",
                "3",
                "--load-n",
                "1e5",
            ],
            1,
            "max_cells",
        ),
        cp(
            &["solve", "--angle-deg", "0", "--load-n", "1e12"],
            1,
            "half-space",
        ),
        cp(
            &["solve", "--angle-deg", "0", "--load-n", "1e10"],
            1,
            "half-space",
        ),
        cp(&["hertz", "--load-n", "1e10"], 1, "half-space"),
        cp(
            &[
                "solve",
                "--angle-deg",
                "0",
                "--load-n",
                "1e5",
                "--cells-across",
                "3000",
            ],
            1,
            "cells_across",
        ),
        // ---- loads, angles
        cp(
            &["solve", "--angle-deg", "0", "--load-n", "-5"],
            1,
            "--load-n",
        ),
        cp(
            &["solve", "--angle-deg", "0", "--load-n", "0"],
            1,
            "--load-n",
        ),
        cp(
            &["solve", "--angle-deg", "nan", "--load-n", "1e5"],
            1,
            "--angle-deg",
        ),
        cp(&["solve", "--angle-deg", "3"], 1, "--load-n"),
        cp(
            &["solve", "--angle-deg", "1e9", "--load-n", "1e5"],
            1,
            "--angle-deg",
        ),
        // ---- geometry flags (negative numbers reach the range check)
        cp(
            &["--wheel-radius-m", "-0.5", "hertz", "--load-n", "1e5"],
            1,
            "--wheel-radius-m",
        ),
        cp(
            &["hertz", "--load-n", "1e5", "--wheel-radius-m", "-0.5"],
            1,
            "--wheel-radius-m",
        ),
        cp(
            &["hertz", "--load-n", "1e5", "--poisson", "-0.2"],
            0,
            "hertz constant",
        ),
        cp(
            &["hertz", "--load-n", "1e5", "--poisson", "0.7"],
            1,
            "poisson",
        ),
        cp(&["hertz", "--load-n", "1e5", "--young-pa", "0"], 1, "young"),
        cp(
            &["hertz", "--load-n", "1e5", "--rail-crown-radius-m", "1e274"],
            1,
            "rail_crown_radius_m",
        ),
        cp(
            &[
                "hertz",
                "--load-n",
                "1e5",
                "--wheel-transverse-radius-m",
                "-1",
            ],
            1,
            "transverse",
        ),
        cp(
            &[
                "solve",
                "--angle-deg",
                "0",
                "--load-n",
                "1e5",
                "--flat-length-m",
                "2",
            ],
            1,
            "length",
        ),
        cp(
            &[
                "solve",
                "--angle-deg",
                "0",
                "--load-n",
                "1e5",
                "--flat",
                "none",
                "--flat-length-m",
                "0.1",
            ],
            1,
            "--flat-length-m",
        ),
        cp(
            &[
                "solve",
                "--angle-deg",
                "0",
                "--load-n",
                "1e5",
                "--flat-depth-m",
                "1e-3",
            ],
            1,
            "--flat-depth-m",
        ),
        cp(
            &[
                "solve",
                "--angle-deg",
                "0",
                "--load-n",
                "1e5",
                "--flat",
                "oval",
            ],
            1,
            "--flat",
        ),
        cp(
            &[
                "solve",
                "--angle-deg",
                "0",
                "--load-n",
                "1e5",
                "--solver",
                "lu",
            ],
            1,
            "--solver",
        ),
        cp(
            &[
                "solve",
                "--angle-deg",
                "0",
                "--load-n",
                "1e5",
                "--cell-size-m",
                "-1e-4",
            ],
            1,
            "--cell-size-m",
        ),
        cp(
            &[
                "solve",
                "--angle-deg",
                "0",
                "--load-n",
                "1e5",
                "--cell-size-m",
                "a,b",
            ],
            1,
            "--cell-size-m",
        ),
        cp(
            &[
                "solve",
                "--angle-deg",
                "0",
                "--load-n",
                "1e5",
                "--profile-csv",
                "{dir}/nope.csv",
            ],
            1,
            "nope.csv",
        ),
        cp(
            &[
                "solve",
                "--angle-deg",
                "0",
                "--load-n",
                "1e5",
                "--profile-csv",
                "{dir}/bad-profile.csv",
            ],
            1,
            "bad-profile.csv",
        ),
        cp(
            &[
                "solve",
                "--angle-deg",
                "0",
                "--load-n",
                "1e5",
                "--flat",
                "fresh",
                "--profile-csv",
                "{dir}/profile.csv",
            ],
            1,
            "--profile-csv",
        ),
        // ---- sweep: everything checked before the work, no checkpoint left behind
        leaves_no(
            cp(&["sweep", "--quiet", "--out", "{dir}/adir"], 1, "directory"),
            "{dir}/adir.partial",
        ),
        leaves_no(
            cp(
                &[
                    "sweep",
                    "--quiet",
                    "--angles-deg",
                    "-180:180:180",
                    "--loads-n",
                    "1e4,2e4",
                    "--out",
                    "{dir}/a180.rmct",
                ],
                1,
                "(-180, 180]",
            ),
            "{dir}/a180.rmct.partial",
        ),
        leaves_no(
            cp(
                &[
                    "sweep",
                    "--quiet",
                    "--config",
                    "{dir}/negative-tolerance.toml",
                    "--out",
                    "{dir}/tol.rmct",
                ],
                1,
                "solver.cg.tolerance",
            ),
            "{dir}/tol.rmct.partial",
        ),
        cp(
            &[
                "sweep",
                "--quiet",
                "--config",
                "{dir}/qp-threads.toml",
                "--out",
                "{dir}/q.rmct",
            ],
            1,
            "solver.qp.threads",
        ),
        cp(
            &[
                "sweep",
                "--quiet",
                "--config",
                "{dir}/cg-max-iter.toml",
                "--out",
                "{dir}/q.rmct",
            ],
            1,
            "solver.cg.max_iter",
        ),
        cp(
            &[
                "sweep",
                "--quiet",
                "--config",
                "{dir}/max-cells.toml",
                "--out",
                "{dir}/q.rmct",
            ],
            1,
            "solver.cg.max_cells",
        ),
        cp(
            &[
                "sweep",
                "--quiet",
                "--config",
                "{dir}/enlargements.toml",
                "--out",
                "{dir}/q.rmct",
            ],
            1,
            "max_enlargements",
        ),
        cp(
            &[
                "sweep",
                "--quiet",
                "--config",
                "{dir}/unknown-key.toml",
                "--out",
                "{dir}/q.rmct",
            ],
            1,
            "wheel_radius",
        ),
        cp(
            &[
                "sweep",
                "--quiet",
                "--config",
                "{dir}/nope.toml",
                "--out",
                "{dir}/q.rmct",
            ],
            1,
            "nope.toml",
        ),
        cp(
            &[
                "sweep",
                "--quiet",
                "--preset",
                "fast",
                "--out",
                "{dir}/q.rmct",
            ],
            1,
            "--preset",
        ),
        cp(
            &[
                "sweep",
                "--quiet",
                "--angles-deg",
                "0:1:2",
                "--loads-n",
                "1e4",
                "--out",
                "{dir}/q.rmct",
            ],
            1,
            "at least 2",
        ),
        cp(
            &[
                "sweep",
                "--quiet",
                "--angles-deg",
                "0:1:2",
                "--loads-n",
                "2e4,1e4",
                "--out",
                "{dir}/q.rmct",
            ],
            1,
            "increasing",
        ),
        cp(
            &[
                "sweep",
                "--quiet",
                "--angles-deg",
                "0:1:2",
                "--loads-n",
                "-1e4,1e4",
                "--out",
                "{dir}/q.rmct",
            ],
            1,
            "--loads-n",
        ),
        leaves_no(
            cp(
                &[
                    "sweep",
                    "--quiet",
                    "--angles-deg",
                    "0:1:2",
                    "--loads-n",
                    "1e4,1e12",
                    "--out",
                    "{dir}/big.rmct",
                ],
                1,
                "half-space",
            ),
            "{dir}/big.rmct.partial",
        ),
        // A mesh too fine for cg.max_cells, found when the first case is meshed: the
        // checkpoint, which could never finish, is removed.
        leaves_no(
            cp(
                &[
                    "--cell-size-m",
                    "1e-7",
                    "sweep",
                    "--quiet",
                    "--angles-deg",
                    "0:1:2",
                    "--loads-n",
                    "1e4,2e4",
                    "--out",
                    "{dir}/fine.rmct",
                ],
                1,
                "max_cells",
            ),
            "{dir}/fine.rmct.partial",
        ),
        cp(
            &[
                "sweep",
                "--quiet",
                "--angles-deg",
                "1:0:2",
                "--out",
                "{dir}/q.rmct",
            ],
            1,
            "--angles-deg",
        ),
        cp(
            &[
                "sweep",
                "--quiet",
                "--angles-deg",
                "0:1e-6:100",
                "--out",
                "{dir}/q.rmct",
            ],
            1,
            "million",
        ),
        cp(
            &[
                "sweep",
                "--quiet",
                "--angles-deg",
                "0:1:2",
                "--shard",
                "0/3",
                "--out",
                "{dir}/q.part",
            ],
            1,
            "--shard",
        ),
        cp(
            &[
                "sweep",
                "--quiet",
                "--angles-deg",
                "0:1:2",
                "--shard",
                "5/3",
                "--out",
                "{dir}/q.part",
            ],
            1,
            "--shard",
        ),
        cp(
            &[
                "sweep",
                "--quiet",
                "--angles-deg",
                "0:1:2",
                "--shard",
                "4/4",
                "--out",
                "{dir}/q.part",
            ],
            1,
            "at most 3 shards",
        ),
        cp(
            &[
                "sweep",
                "--quiet",
                "--threads",
                "100000",
                "--out",
                "{dir}/q.rmct",
            ],
            1,
            "--threads",
        ),
        cp(
            &["sweep", "--quiet", "--out", "{dir}/no-such-folder/t.rmct"],
            1,
            "does not exist",
        ),
        cp(&["sweep"], 1, "--out"),
        // ---- checkpoints and concurrent writers
        cp(
            &[
                "sweep",
                "--quiet",
                "--flat",
                "none",
                "--angles-deg",
                "0:1:1",
                "--loads-n",
                "1e4,2e4",
                "--out",
                "{dir}/damaged.rmct",
                "--resume",
            ],
            1,
            "damaged",
        ),
        cp(
            &[
                "sweep",
                "--quiet",
                "--flat",
                "none",
                "--angles-deg",
                "0:1:1",
                "--loads-n",
                "1e4,2e4",
                "--out",
                "{dir}/interrupted.rmct",
            ],
            1,
            "pass --resume to continue it",
        ),
        // ... and the checkpoint is still there to be resumed.
        cp(
            &[
                "sweep",
                "--quiet",
                "--flat",
                "none",
                "--angles-deg",
                "0:1:1",
                "--loads-n",
                "1e4,2e4",
                "--out",
                "{dir}/interrupted.rmct",
                "--resume",
            ],
            0,
            "1 resumed",
        ),
        cp(
            &[
                "sweep",
                "--quiet",
                "--flat",
                "none",
                "--angles-deg",
                "0:1:1",
                "--loads-n",
                "1e4,2e4",
                "--out",
                "{dir}/other-plan.rmct",
                "--resume",
            ],
            1,
            "different sweep",
        ),
        cp(
            &[
                "sweep",
                "--quiet",
                "--flat",
                "none",
                "--angles-deg",
                "0:1:1",
                "--loads-n",
                "1e4,2e4",
                "--out",
                "{dir}/locked.rmct",
            ],
            1,
            "being written by",
        ),
        cp(
            &["merge", "{dir}/p1.part", "--out", "{dir}/locked.rmct"],
            1,
            "being written by",
        ),
        cp(
            &["merge", "{dir}/p1.part", "--out", "{dir}/p1.part"],
            1,
            "one of the parts",
        ),
        cp(&["merge", "--out", "{dir}/m.rmct"], 1, "PART"),
        cp(
            &["merge", "{dir}/t.rmct", "--out", "{dir}/m.rmct"],
            1,
            "not a railmodal record log",
        ),
        cp(
            &["merge", "{dir}/nope.part", "--out", "{dir}/m.rmct"],
            1,
            "nope.part",
        ),
        cp(
            &["merge", "{dir}/p1.part", "--out", "{dir}/adir"],
            1,
            "directory",
        ),
        cp(
            &["merge", "{dir}/p1.part", "--out", "{dir}/m.rmct"],
            1,
            "missing",
        ),
        cp(
            &["merge", "{dir}/damaged-part.part", "--out", "{dir}/m.rmct"],
            1,
            "damaged",
        ),
        // ---- reading tables
        cp(&["report", "{dir}/nope.rmct"], 1, "nope.rmct"),
        cp(&["report", "/dev/zero"], 1, "not a railmodal contact table"),
        cp(
            &["report", "{dir}/garbage.rmct"],
            1,
            "not a railmodal contact table",
        ),
        cp(&["report", "{dir}/truncated.rmct"], 1, "truncated"),
        cp(&["report", "{dir}/bad-crc.rmct"], 1, "checksum"),
        cp(&["report", "{dir}/hostile.rmct"], 1, "rigid_drop_m"),
        cp(&["report", "{dir}/hostile-patch.rmct"], 1, "patch_x_m"),
        cp(&["report", "{dir}/adir"], 1, "directory"),
        cp(&["report", "{dir}/t.rmct"], 0, "far from the flat"),
        // ---- contact-precompute: flags a command ignores are accepted (the command-line contract
        // takes the geometry flags on every command), with a warning naming what fixes the value
        cp(
            &["report", "{dir}/t.rmct", "--flat", "none"],
            0,
            "warning: --flat has no effect on `report`: the table's header fixes",
        ),
        cp(
            &["--wheel-radius-m", "0.4", "report", "{dir}/t.rmct"],
            0,
            "warning: --wheel-radius-m has no effect on `report`",
        ),
        cp(
            &[
                "export",
                "{dir}/t.rmct",
                "--csv",
                "{dir}/ignored",
                "--solver=qp",
            ],
            0,
            "warning: --solver has no effect on `export`",
        ),
        cp(
            &[
                "--young-pa",
                "2e11",
                "export",
                "{dir}/t.rmct",
                "--npy",
                "{dir}/ignored",
            ],
            0,
            "warning: --young-pa has no effect on `export`",
        ),
        cp(
            &[
                "merge",
                "{dir}/p1.part",
                "--out",
                "{dir}/ignored.rmct",
                "--cell-size-m",
                "1e-4",
            ],
            1, // one part of two: the merge itself fails, after the warning
            "warning: --cell-size-m has no effect on `merge`: the part files fix",
        ),
        cp(
            &[
                "--flat",
                "rounded",
                "merge",
                "{dir}/p1.part",
                "--out",
                "{dir}/ignored.rmct",
            ],
            1, // one part of two: the merge itself fails, after the warning
            "warning: --flat has no effect on `merge`",
        ),
        cp(
            &["hertz", "--load-n", "1e5", "--flat", "fresh"],
            0,
            "warning: --flat has no effect on `hertz`: the closed form is for the round wheel",
        ),
        cp(
            &["--solver", "qp", "hertz", "--load-n", "1e5"],
            0,
            "warning: --solver has no effect on `hertz`",
        ),
        cp(
            &["--cell-size-m", "2e-4", "hertz", "--load-n", "1e5"],
            0,
            "warning: --cell-size-m has no effect on `hertz`",
        ),
        cp(
            &["hertz", "--load-n", "1e5", "--rail-crown-radius-m", "0.25"],
            0,
            "Hertz, round wheel",
        ),
        full_stderr(cp(&["report", "{dir}/nope.rmct"], 1, "")),
        full_stderr(cp(&["solve", "--angle-deg", "0", "--load-n", "-1"], 1, "")),
        cp(&["export", "{dir}/t.rmct"], 1, "--csv"),
        cp(
            &["export", "{dir}/t.rmct", "--csv", "{dir}/t.rmct"],
            1,
            "t.rmct",
        ),
        cp(
            &["config", "--config", "{dir}/negative-tolerance.toml"],
            1,
            "tolerance",
        ),
        cp(&["transmogrify"], 1, "unrecognized"),
        cp(&["--help"], 0, "usage"),
        // ---- railmodal: bounded output
        rm(
            &["simulate", "--out", "{dir}/o", "--output-rate-hz", "1e7"],
            1,
            "--output-rate-hz",
        ),
        rm(
            &[
                "simulate",
                "--out",
                "{dir}/o",
                "--output-rate-hz",
                "5e5",
                "--integrator",
                "rk4",
            ],
            1,
            "rk4",
        ),
        rm(
            &["simulate", "--out", "{dir}/o", "--output-rate-hz", "0"],
            1,
            "--output-rate-hz",
        ),
        // ---- flats
        rm(
            &[
                "simulate",
                "--quiet",
                "--out",
                "{dir}/fresh-run",
                "--flat",
                "fresh",
                "--flat-length-m",
                "0.05",
                "--duration-s",
                "0.002",
                "--rail-modes",
                "20",
            ],
            0,
            "finished",
        ),
        rm(
            &["simulate", "--out", "{dir}/o", "--flat", "oval"],
            1,
            "--flat",
        ),
        rm(
            &[
                "simulate",
                "--out",
                "{dir}/o",
                "--flat",
                "rounded",
                "--flat-length-m",
                "-0.1",
            ],
            1,
            "length_m",
        ),
        rm(
            &[
                "simulate",
                "--out",
                "{dir}/o",
                "--flat",
                "fresh",
                "--flat-length-m",
                "2",
            ],
            1,
            "length_m",
        ),
        rm(
            &[
                "simulate",
                "--out",
                "{dir}/o",
                "--flat",
                "fresh",
                "--flat-depth-m",
                "1e-3",
            ],
            1,
            "depth_m",
        ),
        // ---- tables in the simulator: no silent wrong answers
        rm(
            &[
                "simulate",
                "--out",
                "{dir}/o",
                "--contact",
                "{dir}/narrow.rmct",
                "--flat",
                "fresh",
            ],
            1,
            "covers the wheel angles",
        ),
        rm(
            &[
                "simulate",
                "--out",
                "{dir}/o",
                "--contact",
                "{dir}/fresh.rmct",
                "--flat",
                "rounded",
            ],
            1,
            "describes a fresh flat",
        ),
        rm(
            &[
                "simulate",
                "--out",
                "{dir}/o",
                "--contact",
                "{dir}/fresh.rmct",
                "--flat",
                "none",
            ],
            1,
            "no flat",
        ),
        rm(
            &[
                "simulate",
                "--out",
                "{dir}/o",
                "--contact",
                "{dir}/fresh.rmct",
                "--flat",
                "fresh",
                "--flat-length-m",
                "0.05",
            ],
            1,
            "length_m",
        ),
        rm(
            &[
                "simulate",
                "--out",
                "{dir}/o",
                "--contact",
                "{dir}/r046.rmct",
                "--flat",
                "fresh",
            ],
            1,
            "radius",
        ),
        rm(
            &[
                "simulate",
                "{dir}/crown.toml",
                "--out",
                "{dir}/o",
                "--contact",
                "{dir}/fresh.rmct",
                "--flat",
                "fresh",
            ],
            1,
            "rail_crown_radius_m",
        ),
        rm(
            &[
                "simulate",
                "--out",
                "{dir}/o",
                "--contact",
                "{dir}/garbage.rmct",
            ],
            1,
            "--contact",
        ),
        rm(
            &[
                "simulate",
                "--out",
                "{dir}/o",
                "--contact",
                "{dir}/nope.rmct",
            ],
            1,
            "nope.rmct",
        ),
        rm(
            &[
                "simulate",
                "--out",
                "{dir}/o",
                "--contact",
                "{dir}/hostile.rmct",
                "--flat",
                "fresh",
            ],
            1,
            "rigid_drop_m",
        ),
        // ---- other simulator inputs
        rm(
            &["simulate", "--out", "{dir}/o", "--speed-kmh", "-3"],
            1,
            "--speed-kmh",
        ),
        rm(
            &["simulate", "--out", "{dir}/o", "--speed-kmh", "1e9"],
            1,
            "--speed-kmh",
        ),
        rm(
            &["simulate", "--out", "{dir}/o", "--hertz-constant", "-1"],
            1,
            "--hertz-constant",
        ),
        rm(
            &["simulate", "--out", "{dir}/o", "--rail-modes", "5000"],
            1,
            "--rail-modes",
        ),
        rm(
            &["simulate", "--out", "{dir}/o", "--rail-modes", "lots"],
            1,
            "auto",
        ),
        rm(
            &["simulate", "--out", "{dir}/o", "--bandwidth-hz", "50"],
            1,
            "--bandwidth-hz",
        ),
        rm(
            &["simulate", "--out", "{dir}/o", "--bandwidth-hz", "1e6"],
            1,
            "--bandwidth-hz",
        ),
        rm(
            &["simulate", "--out", "{dir}/o", "--duration-s", "-1"],
            1,
            "--duration-s",
        ),
        rm(
            &[
                "simulate",
                "--out",
                "{dir}/o",
                "--duration-s",
                "1",
                "--to-m",
                "3",
            ],
            1,
            "--to-m",
        ),
        rm(
            &["simulate", "--out", "{dir}/o", "--vehicle", "tram"],
            1,
            "--vehicle",
        ),
        rm(
            &["simulate", "--out", "{dir}/o", "--integrator", "euler"],
            1,
            "--integrator",
        ),
        rm(
            &[
                "simulate",
                "--out",
                "{dir}/o",
                "--corrugation-wavelength-m",
                "-0.05",
            ],
            1,
            "wavelength",
        ),
        rm(
            &["simulate", "{dir}/nope.toml", "--out", "{dir}/o"],
            1,
            "nope.toml",
        ),
        rm(
            &[
                "simulate",
                "{dir}/unknown-scenario-key.toml",
                "--out",
                "{dir}/o",
            ],
            1,
            "sleeperz",
        ),
        rm(
            &["simulate", "{dir}/bad-contact.toml", "--out", "{dir}/o"],
            1,
            "contact.young_pa",
        ),
        rm(&["simulate", "--out", "{dir}/a-file"], 1, "not a folder"),
        rm(&["simulate"], 1, "--out"),
        full_stderr(rm(
            &["simulate", "--out", "{dir}/o", "--speed-kmh", "-3"],
            1,
            "",
        )),
        rm(
            &[
                "frf", "--x-m", "16.5", "--method", "magic", "--out", "{dir}/f",
            ],
            1,
            "--method",
        ),
        rm(&["frf", "--x-m", "1e9", "--out", "{dir}/f"], 1, "x"),
        rm(
            &["frf", "--x-m", "16.5", "--df-hz", "0", "--out", "{dir}/f"],
            1,
            "df",
        ),
        rm(&["modes-needed", "--tolerance-pct", "-1"], 1, "tolerance"),
        rm(&["teleport"], 1, "unrecognized"),
        rm(&["--version"], 0, "railmodal"),
        // Studies: every mistake is found before the first run.
        rm(&["study", "--out", "{dir}/s"], 1, "STUDY"),
        rm(&["study", "{dir}/study-speed.toml"], 1, "--out"),
        rm(
            &["study", "{dir}/missing.toml", "--out", "{dir}/s"],
            1,
            "missing.toml",
        ),
        rm(
            &["study", "{dir}/study-speed.toml", "--out", "{dir}/s"],
            1,
            "grid.speed_kmh[1]",
        ),
        rm(
            &["study", "{dir}/study-phase.toml", "--out", "{dir}/s"],
            1,
            "grid.strike_phase[0]",
        ),
        rm(
            &["study", "{dir}/study-key.toml", "--out", "{dir}/s"],
            1,
            "speeds",
        ),
        rm(
            &["study", "{dir}/study-flat.toml", "--out", "{dir}/s"],
            1,
            "grid.flat[0].kind",
        ),
        rm(
            &["study", "{dir}/study-base.toml", "--out", "{dir}/s"],
            1,
            "sleeperz",
        ),
        rm(
            &["study", "{dir}/study-fit.toml", "--out", "{dir}/s"],
            1,
            "track.sleepers",
        ),
        rm(
            &["study", "{dir}/study-huge.toml", "--out", "{dir}/s"],
            1,
            "at most",
        ),
        rm(
            &[
                "study",
                "{dir}/study-speed.toml",
                "--out",
                "{dir}/s",
                "--shard",
                "3/2",
            ],
            1,
            "--shard",
        ),
        rm(
            &[
                "study",
                "{dir}/study-speed.toml",
                "--out",
                "{dir}/s",
                "--threads",
                "0",
            ],
            1,
            "--threads",
        ),
        rm(
            &["study", "{dir}/study-ok.toml", "--out", "{dir}/a-file"],
            1,
            "a-file",
        ),
        rm(
            &["study-merge", "{dir}/adir", "--out", "{dir}/m"],
            1,
            "checkpoint",
        ),
        rm(&["study-merge", "--out", "{dir}/m"], 1, "PARTS"),
    ]
}

/// The files the catalogue refers to as `{dir}/...`.
fn fixtures(dir: &Path) {
    let write = |name: &str, text: &str| std::fs::write(dir.join(name), text).unwrap();
    std::fs::create_dir_all(dir.join("adir")).unwrap();
    write("a-file", "not a folder\n");
    write("negative-tolerance.toml", "[solver.cg]\ntolerance = -1\n");
    write("qp-threads.toml", "[solver.qp]\nthreads = 0\n");
    write("cg-max-iter.toml", "[solver.cg]\nmax_iter = 0\n");
    write("max-cells.toml", "[solver.cg]\nmax_cells = 0\n");
    write("enlargements.toml", "[case]\nmax_enlargements = 1000000\n");
    write("unknown-key.toml", "[geometry]\nwheel_radius = 0.5\n");
    write("bad-profile.csv", "angle_rad,radius_deviation_m\n0,zero\n");
    write(
        "profile.csv",
        "angle_rad,radius_deviation_m\n0,0\n0.1,-1e-4\n0.2,0\n",
    );
    write("unknown-scenario-key.toml", "[track]\nsleeperz = 3\n");
    write("bad-contact.toml", "[contact]\nyoung_pa = 1e30\n");
    write("crown.toml", &format!("{}\n", crown_scenario()));
    write("study-ok.toml", "[grid]\nspeed_kmh = [50]\n");
    write("study-speed.toml", "[grid]\nspeed_kmh = [50, 1e9]\n");
    write("study-phase.toml", "[grid]\nstrike_phase = [1.5]\n");
    write("study-key.toml", "[grid]\nspeeds = [50]\n");
    write("study-flat.toml", "[[grid.flat]]\nkind = \"square\"\n");
    write("study-base.toml", "base = \"unknown-scenario-key.toml\"\n");
    write("study-fit.toml", "[run]\nrun_in_m = 1e6\n");
    let many: Vec<String> = (1..=1001).map(|v| format!("{}", v as f64 * 0.1)).collect();
    write(
        "study-huge.toml",
        &format!(
            "[grid]\nspeed_kmh = [{}]\nstrike_phase = [{}]\n",
            many.join(", "),
            (0..1000)
                .map(|k| format!("{}", k as f64 / 1000.0))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    );
    write(
        "garbage.rmct",
        "this is not a table, just text that is long enough\n",
    );

    // Tables: a valid synthetic one, its damaged versions, and ones that do not fit.
    let loads = [1e4, 5e4, 1e5, 2.5e5];
    let fresh = WheelSurface::FreshFlat { length_m: 0.0927 };
    let table = hertz_table(fresh.clone(), angles_deg(-10.0, 10.0, 40), &loads, 9.6e10);
    tables::write_file(dir.join("t.rmct"), &table).unwrap();
    tables::write_file(dir.join("fresh.rmct"), &table).unwrap();
    let narrow = hertz_table(fresh.clone(), angles_deg(-2.0, 2.0, 8), &loads, 9.6e10);
    tables::write_file(dir.join("narrow.rmct"), &narrow).unwrap();
    let mut r046 = table.clone();
    r046.header.geometry.wheel_radius_m = 0.46;
    tables::write_file(dir.join("r046.rmct"), &r046).unwrap();
    let bytes = tables::encode(&table);
    std::fs::write(dir.join("truncated.rmct"), &bytes[..bytes.len() / 2]).unwrap();
    let mut bad_crc = bytes.clone();
    let last = bad_crc.len() - 1;
    bad_crc[last] ^= 0x55;
    std::fs::write(dir.join("bad-crc.rmct"), &bad_crc).unwrap();
    // Valid CRC, hostile payload: encode() does not validate.
    let mut hostile = table.clone();
    hostile.angle_fits[3].rigid_drop_m = -4.2e274;
    std::fs::write(dir.join("hostile.rmct"), tables::encode(&hostile)).unwrap();
    let mut hostile = table.clone();
    hostile.cases[5].patch_x_m = [0.034, 1e9];
    std::fs::write(dir.join("hostile-patch.rmct"), tables::encode(&hostile)).unwrap();

    // A checkpoint of an interrupted sweep (one case of a round wheel's 2), in four copies:
    // damaged with a valid CRC, intact, and under another plan's name.
    let status = program(Bin::Cp)
        .args([
            "--flat",
            "none",
            "sweep",
            "--quiet",
            "--angles-deg",
            "0:1:1",
        ])
        .args(["--loads-n", "1e4,2e4", "--stop-after", "1", "--out"])
        .arg(dir.join("interrupted.rmct"))
        .output()
        .unwrap();
    assert_eq!(status.status.code(), Some(1), "{status:?}");
    let checkpoint = dir.join("interrupted.rmct.partial");
    let (header, mut records, _) =
        RecordLog::decode::<CheckpointHeader, CaseRecord>(&std::fs::read(&checkpoint).unwrap())
            .unwrap();
    records[0].result.patch_x_m = [0.034, 1e9];
    let damaged = RecordLog::encode(&header, &records).unwrap();
    std::fs::write(dir.join("damaged.rmct.partial"), damaged).unwrap();
    let mut other = header.clone();
    other.plan.loads_n[1] = 3e4;
    let other = RecordLog::encode(&other, &records[..0]).unwrap();
    std::fs::write(dir.join("other-plan.rmct.partial"), other).unwrap();

    // A part file (shard 1/2 of a round wheel's 2 angles x 2 loads) and a damaged copy.
    let plan = railmodal_e2e::plan(WheelSurface::Round, "0:1:1", &[1e4, 2e4]);
    let part = dir.join("p1.part");
    contact_precompute::shard::run_shard_sweep(
        &plan,
        &railmodal_e2e::options(part.clone(), 1),
        contact_precompute::shard::ShardSpec::new(1, 2).unwrap(),
    )
    .unwrap();
    let (header, mut records, _) =
        RecordLog::decode::<CheckpointHeader, CaseRecord>(&std::fs::read(&part).unwrap()).unwrap();
    records[1].result.cell_size_m = [1e-4, 3.0];
    std::fs::write(
        dir.join("damaged-part.part"),
        RecordLog::encode(&header, &records).unwrap(),
    )
    .unwrap();
}

/// The benchmark scenario with a rail crown radius that differs from the tables'.
fn crown_scenario() -> String {
    let mut s = sim_core::run::scenario::Scenario::benchmark();
    s.contact.rail_crown_radius_m = Some(0.25);
    s.output.plots = false;
    toml::to_string(&s).unwrap()
}

fn program(bin: Bin) -> Command {
    Command::new(match bin {
        Bin::Cp => env!("CARGO_BIN_EXE_e2e-contact-precompute"),
        Bin::Rm => env!("CARGO_BIN_EXE_e2e-railmodal"),
    })
}

fn name(bin: Bin) -> &'static str {
    match bin {
        Bin::Cp => "contact-precompute",
        Bin::Rm => "railmodal",
    }
}

/// Run `case` with a 10 s watchdog: (exit code, stdout + stderr, wall time).
fn run(case: &Case, dir: &Path) -> (Option<i32>, String, Duration) {
    let args: Vec<String> = case
        .args
        .iter()
        .map(|a| a.replace("{dir}", dir.to_str().unwrap()))
        .collect();
    let mut command = program(case.bin);
    command.args(&args).current_dir(dir).stdin(Stdio::null());
    command.stdout(Stdio::piped());
    if case.stderr_full {
        command.stderr(
            std::fs::OpenOptions::new()
                .write(true)
                .open("/dev/full")
                .unwrap(),
        );
    } else {
        command.stderr(Stdio::piped());
    }
    let started = Instant::now();
    let child = command.spawn().unwrap();
    let id = child.id();
    // The watchdog kills the case only while it runs: once it has been waited for, its id may
    // name another process. Dropping `finished` wakes it at once.
    let (finished, wake) = std::sync::mpsc::channel::<()>();
    let watchdog = std::thread::spawn(move || {
        if let Err(RecvTimeoutError::Timeout) = wake.recv_timeout(Duration::from_secs(10)) {
            let _ = Command::new("kill").args(["-9", &id.to_string()]).status();
        }
    });
    let out = child.wait_with_output().unwrap();
    let wall = started.elapsed();
    drop(finished);
    let _ = watchdog.join();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.code(), text, wall)
}

#[test]
fn every_bad_input_gets_its_exit_status_and_a_message_naming_the_fault() {
    let dir = scratch_dir("bad-inputs");
    fixtures(&dir);
    // A lock held by this process, as if a sweep were writing {dir}/locked.rmct.
    let _lock =
        contact_precompute::lock::OutputLock::acquire(&dir.join("locked.rmct"), "test").unwrap();
    let cases = catalogue();
    assert!(cases.len() >= 60, "the catalogue has {} cases", cases.len());
    let mut failures = Vec::new();
    let mut slowest = (Duration::ZERO, String::new());
    let (mut cp_cases, mut rm_cases) = (0, 0);
    for case in &cases {
        match case.bin {
            Bin::Cp => cp_cases += 1,
            Bin::Rm => rm_cases += 1,
        }
        let (code, text, wall) = run(case, &dir);
        let line = format!("{} {}", name(case.bin), case.args.join(" "));
        if wall > slowest.0 {
            slowest = (wall, line.clone());
        }
        let mut faults = Vec::new();
        if code != Some(case.code) {
            faults.push(format!("exit {code:?}, expected {}", case.code));
        }
        if !text.to_lowercase().contains(&case.word.to_lowercase()) {
            faults.push(format!("message lacks {:?}", case.word));
        }
        if text.contains("panicked") || text.contains("RUST_BACKTRACE") {
            faults.push("panicked".into());
        }
        if wall > Duration::from_secs(2) {
            faults.push(format!("took {:.2} s", wall.as_secs_f64()));
        }
        if let Some(path) = case.absent {
            let path = PathBuf::from(path.replace("{dir}", dir.to_str().unwrap()));
            if path.exists() {
                faults.push(format!("left {} behind", path.display()));
            }
        }
        let verdict = if faults.is_empty() { "ok" } else { "FAIL" };
        println!(
            "{verdict:4} {:>5.2} s exit {:>4} | {line}\n            {}",
            wall.as_secs_f64(),
            code.map_or("sig".into(), |c| c.to_string()),
            text.lines()
                .last()
                .unwrap_or("")
                .chars()
                .take(160)
                .collect::<String>()
        );
        if !faults.is_empty() {
            failures.push(format!(
                "{line}: {}\n    output: {}",
                faults.join("; "),
                text.trim()
            ));
        }
    }
    println!(
        "{} cases ({cp_cases} contact-precompute, {rm_cases} railmodal), {} failed; slowest {:.2} s: {}",
        cases.len(),
        failures.len(),
        slowest.0.as_secs_f64(),
        slowest.1
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    std::fs::remove_dir_all(&dir).ok();
}
