//! End to end: geometry -> sweep -> table file -> fits, interpolation and exports, with the
//! default solver (CG) and mesh rule.

use contact_precompute::config::GeometryInput;
use contact_precompute::sweep::run_sweep;
use contact_precompute::ContactError;
use railmodal_e2e::{options, plan, scratch_dir};
use railmodal_numeric::{CancellationToken, Observer, ProgressTally};
use tables::{ContactLaw, ForceModel, WheelSurface};

const LOADS: [f64; 5] = [10e3, 30e3, 75e3, 150e3, 250e3];

#[test]
fn round_wheel_fit_recovers_hertz_gamma_and_k() {
    let dir = scratch_dir("round");
    let s = run_sweep(
        &plan(WheelSurface::Round, "0", &LOADS),
        &options(dir.join("t.rmct"), 2),
    )
    .unwrap();
    let fit = s.table.angle_fits[0];
    println!(
        "round wheel fit: gamma {:.5}, k/k_H {:.5}",
        fit.gamma,
        fit.k / fit.k_hertz
    );
    assert!((fit.gamma - 1.5).abs() < 0.01, "gamma = {}", fit.gamma);
    assert!(
        (fit.k / fit.k_hertz - 1.0).abs() < 0.02,
        "k/k_H = {}",
        fit.k / fit.k_hertz
    );
    assert_eq!(fit.rigid_drop_m, 0.0);
}

#[test]
fn fresh_flat_in_full_contact_is_nearly_linear() {
    let dir = scratch_dir("flat0");
    let p = plan(WheelSurface::FreshFlat { length_m: 0.0927 }, "0", &LOADS);
    let s = run_sweep(&p, &options(dir.join("t.rmct"), 2)).unwrap();
    let fit = s.table.angle_fits[0];
    println!("fresh flat, full contact: gamma {:.4}", fit.gamma);
    assert!(
        (0.9..=1.2).contains(&fit.gamma),
        "gamma at alpha = 0: {}",
        fit.gamma
    );
    // Full contact: the rigid drop is the flat's depth R (1 - cos beta).
    let beta = (0.0927f64 / 2.0 / 0.5).asin();
    assert!((fit.rigid_drop_m - 0.5 * (1.0 - beta.cos())).abs() < 1e-15);
}

#[test]
fn table_bytes_do_not_depend_on_the_thread_count() {
    let dir = scratch_dir("threads");
    let p = plan(
        WheelSurface::FreshFlat { length_m: 0.0927 },
        "-4:2:4",
        &[2e4, 1.2e5],
    );
    run_sweep(&p, &options(dir.join("one.rmct"), 1)).unwrap();
    run_sweep(&p, &options(dir.join("two.rmct"), 2)).unwrap();
    let (a, b) = (
        std::fs::read(dir.join("one.rmct")).unwrap(),
        std::fs::read(dir.join("two.rmct")).unwrap(),
    );
    assert!(a == b, "tables written with 1 and 2 threads differ");
}

#[test]
fn resume_after_interruption_recomputes_nothing_and_gives_the_same_table() {
    let dir = scratch_dir("resume");
    let p = plan(
        WheelSurface::FreshFlat { length_m: 0.0927 },
        "-3:1.5:3",
        &[3e4, 1.5e5],
    );
    let reference = run_sweep(&p, &options(dir.join("ref.rmct"), 2)).unwrap();
    let out = dir.join("t.rmct");
    let mut o = options(out.clone(), 2);
    o.stop_after = Some(4);
    match run_sweep(&p, &o) {
        Err(ContactError::Interrupted { done, total, .. }) => assert!(done >= 4 && total == 10),
        other => panic!("expected an interruption, got {other:?}"),
    }
    // Tear the last record, as a kill during a write would.
    let partial = contact_precompute::lock::checkpoint_path(&out);
    let len = std::fs::metadata(&partial).unwrap().len();
    let f = std::fs::OpenOptions::new()
        .write(true)
        .open(&partial)
        .unwrap();
    f.set_len(len - 7).unwrap();
    // Without --resume the checkpoint is kept, and the error says how to continue.
    let e = run_sweep(&p, &options(out.clone(), 2))
        .unwrap_err()
        .to_string();
    assert!(e.contains("--resume"), "{e}");
    let mut o = options(out.clone(), 2);
    o.resume = true;
    let resumed = run_sweep(&p, &o).unwrap();
    assert!(
        resumed.resumed >= 3,
        "finished cases were kept: {}",
        resumed.resumed
    );
    assert_eq!(
        resumed.resumed + resumed.solved,
        10,
        "no finished case was recomputed"
    );
    assert_eq!(
        std::fs::read(&out).unwrap(),
        std::fs::read(dir.join("ref.rmct")).unwrap()
    );
    assert!(
        !partial.exists(),
        "the checkpoint is removed once the table is written"
    );
    assert_eq!(resumed.table, reference.table);
}

#[test]
fn resume_refuses_a_checkpoint_of_another_sweep() {
    let dir = scratch_dir("mismatch");
    let out = dir.join("t.rmct");
    let p = plan(WheelSurface::Round, "0", &[3e4, 6e4]);
    let mut o = options(out.clone(), 1);
    o.stop_after = Some(1);
    assert!(run_sweep(&p, &o).is_err());
    let mut other = p.clone();
    other.geometry.wheel_radius_m = 0.46;
    let mut o = options(out, 1);
    o.resume = true;
    let e = run_sweep(&other, &o).unwrap_err().to_string();
    assert!(e.contains("different sweep"), "{e}");
}

#[test]
fn interpolated_law_reproduces_the_cases_and_the_rigid_geometry() {
    let dir = scratch_dir("interp");
    let p = plan(
        WheelSurface::FreshFlat { length_m: 0.0927 },
        "-8:2:8",
        &[2e4, 6e4, 1.2e5, 2.2e5],
    );
    let table = run_sweep(&p, &options(dir.join("t.rmct"), 2))
        .unwrap()
        .table;
    assert_eq!(tables::read_file(dir.join("t.rmct")).unwrap(), table);
    let raw = ContactLaw::new(&table, ForceModel::Raw).unwrap();
    let fit = ContactLaw::new(&table, ForceModel::Fit).unwrap();
    for (i, &alpha) in table.angles_rad.iter().enumerate() {
        for (j, &load) in table.loads_n.iter().enumerate() {
            let c = table.case(i, j);
            let f = raw.force(alpha, c.elastic_approach_m).force_n;
            assert!(
                (f / load - 1.0).abs() < 1e-10,
                "raw law through the case at ({i}, {j})"
            );
            let f = fit.force(alpha, c.elastic_approach_m).force_n;
            let tol = 4.0 * table.angle_fits[i].fit_residual.max(1e-3);
            assert!(
                (f / load).ln().abs() < tol,
                "fit within its residual at ({i}, {j})"
            );
            assert_eq!(
                raw.pressure_centre_offset(alpha, load),
                c.pressure_centre_x_m
            );
        }
    }
    // eta between the solve angles is the exact chord geometry.
    let (r, beta) = (0.5f64, (0.0927f64 / 2.0 / 0.5).asin());
    for k in 0..=160 {
        let alpha = (-8.0 + 0.1 * k as f64).to_radians();
        let exact = if alpha.abs() < beta {
            r * (1.0 - (beta - alpha.abs()).cos())
        } else {
            0.0
        };
        assert!(
            (raw.rigid_drop(alpha) - exact).abs() < 2e-8,
            "eta at {alpha}"
        );
    }
    // Far from the flat: the round-wheel law.
    let far = raw.force(0.5, 1e-4);
    assert!((far.force_n / (table.round_wheel_hertz_constant * 1e-6) - 1.0).abs() < 1e-12);
}

#[test]
fn exports_have_the_contract_columns_and_numpy_reads_them() {
    let dir = scratch_dir("export");
    let p = plan(
        WheelSurface::FreshFlat { length_m: 0.0927 },
        "-2:2:2",
        &[2e4, 1e5],
    );
    let table = run_sweep(&p, &options(dir.join("t.rmct"), 2))
        .unwrap()
        .table;
    tables::export_csv(&table, dir.join("csv")).unwrap();
    let first_line = |f: &str| {
        std::fs::read_to_string(dir.join("csv").join(f))
            .unwrap()
            .lines()
            .next()
            .unwrap()
            .to_string()
    };
    assert_eq!(
        first_line("angles.csv"),
        "angle_rad,rigid_drop_m,k,gamma,k_hertz,fit_residual"
    );
    assert_eq!(
        first_line("cases.csv"),
        "angle_rad,load_n,elastic_approach_m,pressure_centre_x_m,pressure_centre_y_m,contact_area_m2,max_pressure_pa"
    );
    tables::export_npy(&table, dir.join("npy")).unwrap();
    let expected_delta = table.case(2, 1).elastic_approach_m;
    let script = format!(
        "import numpy as np, sys\n\
         d = np.load(sys.argv[1] + '/elastic_approach_m.npy')\n\
         a = np.load(sys.argv[1] + '/angles_rad.npy')\n\
         assert d.shape == (3, 2), d.shape\n\
         assert a.shape == (3,)\n\
         assert d[2, 1] == {expected_delta:?}, d[2, 1]\n\
         print('ok')\n"
    );
    let out = std::process::Command::new("python3")
        .arg("-c")
        .arg(&script)
        .arg(dir.join("npy"))
        .output()
        .expect("python3 runs (scripts/test.sh installs numpy)");
    assert!(
        out.status.success(),
        "numpy could not read the export: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn flags_and_config_resolve_to_the_same_geometry() {
    let from_toml: contact_precompute::config::SweepConfig = toml::from_str(
        "[geometry]\nflat = \"rounded\"\nflat_length_m = 0.12\nwheel_transverse_radius_m = inf\n",
    )
    .unwrap();
    let from_flags = GeometryInput {
        flat: Some(tables::FlatKind::Rounded),
        flat_length_m: Some(0.12),
        ..Default::default()
    };
    assert_eq!(
        from_toml.geometry.resolve().unwrap(),
        from_flags.resolve().unwrap()
    );
}

#[test]
fn a_resumed_sweep_tells_its_observer_the_cases_resumed_and_each_case_solved() {
    let dir = scratch_dir("observer");
    let p = plan(WheelSurface::Round, "-1:1:1", &[3e4, 1.5e5]);
    let out = dir.join("t.rmct");
    let mut o = options(out.clone(), 2);
    o.stop_after = Some(2);
    assert!(matches!(
        run_sweep(&p, &o),
        Err(ContactError::Interrupted { .. })
    ));
    let tally = ProgressTally::default();
    let mut o = options(out, 2);
    o.resume = true;
    o.progress = Observer::new(tally.clone());
    let s = run_sweep(&p, &o).unwrap();
    assert!(s.resumed >= 2 && s.resumed + s.solved == 6, "{s:?}");
    let (todo, resumed) = (s.solved as u64, s.resumed as u64);
    assert_eq!(tally.starts(), [(todo, resumed, "sweep".to_string())]);
    assert_eq!(tally.advanced(), todo);
    assert_eq!(tally.finished(), 1);
}

#[test]
fn a_cancelled_sweep_solves_no_case_and_keeps_its_checkpoint() {
    let dir = scratch_dir("cancelled");
    let p = plan(WheelSurface::Round, "-1:1:1", &[3e4, 1.5e5]);
    let mut o = options(dir.join("t.rmct"), 2);
    o.cancel = CancellationToken::new();
    o.cancel.cancel();
    match run_sweep(&p, &o) {
        Err(ContactError::Interrupted {
            done,
            total,
            checkpoint,
        }) => {
            assert_eq!((done, total), (0, 6));
            assert!(checkpoint.exists(), "{}", checkpoint.display());
        }
        other => panic!("expected an interruption, got {other:?}"),
    }
}
