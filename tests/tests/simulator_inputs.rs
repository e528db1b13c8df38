//! End to end: what the simulator does with its inputs beyond the physics — the Hertz
//! constant of the geometry, a contact table's load range, the provenance of a run and the
//! bound on the history it keeps in memory.
//!
//! | test | truth |
//! | --- | --- |
//! | `simulator_hertz_constant_is_contact_precomputes_closed_form` | sim-core's closed form = contact-precompute's `hertz` |
//! | `forces_beyond_the_tables_top_load_are_counted_and_warned_about` | summary.json `out_of_range`, `warnings` |
//! | `every_output_folder_records_what_made_it` | scenario.toml parses back to the run's scenario; provenance.json |
//! | `a_long_history_is_kept_decimated_in_memory_and_whole_on_disk` | history.csv has every sample |

use railmodal_e2e::{angles_deg, scratch_dir};
use sim_core::contact::{hertz_constant_of, ContactModel, HertzClosedForm};
use sim_core::io::outputs::MAX_KEPT_ROWS;
use sim_core::io::simulate::{run, RunOptions};
use sim_core::run::scenario::Scenario;
use tables::test_support::hertz_table;
use tables::FlatKind;
use tables::{Geometry, Material, WheelSurface};

/// The benchmark on a short track with few modes, without plots.
fn small() -> Scenario {
    let mut s = Scenario::benchmark();
    s.track.sleepers = 11;
    s.track.rail_modes = 20.into();
    s.output.rail_seat_sleepers = vec![6];
    s.output.plots = false;
    s
}

#[test]
fn simulator_hertz_constant_is_contact_precomputes_closed_form() {
    let cases = [
        (0.5, f64::INFINITY, 0.3, Material::STEEL, Material::STEEL),
        (0.46, f64::INFINITY, 0.3, Material::STEEL, Material::STEEL),
        (
            0.42,
            0.4,
            0.25,
            Material {
                young_pa: 200e9,
                poisson: 0.28,
            },
            Material {
                young_pa: 180e9,
                poisson: 0.27,
            },
        ),
        // A transverse curvature larger than the rolling one: the major axis turns to y.
        (0.5, 0.2, 0.3, Material::STEEL, Material::STEEL),
    ];
    for (r, rt, rc, wheel, rail) in cases {
        let mut g = Geometry::paper();
        g.surface = WheelSurface::Round;
        g.wheel_radius_m = r;
        g.wheel_transverse_radius_m = rt;
        g.rail_crown_radius_m = rc;
        g.wheel_material = wheel;
        g.rail_material = rail;
        let precompute = contact_precompute::hertz::HertzContact::for_round_wheel(&g);
        let k_cp = precompute.hertz_constant().unwrap();
        let m = |m: Material| (m.young_pa, m.poisson);
        let k_sim = hertz_constant_of(r, rt, rc, m(wheel), m(rail));
        let rel = k_sim / k_cp - 1.0;
        let (a, b, d) = HertzClosedForm::of_geometry(&g).semi_axes(1e5);
        let s = precompute.solve(1e5).unwrap();
        println!(
            "R {r} m, transverse {rt} m, crown {rc} m: k_H sim-core {k_sim:.6e}, \
             contact-precompute {k_cp:.6e} ({rel:+.1e}); a {:+.1e}, b {:+.1e}, delta {:+.1e}",
            a / s.semi_axis_x_m - 1.0,
            b / s.semi_axis_y_m - 1.0,
            d / s.approach_m - 1.0
        );
        assert!(rel.abs() < 1e-10, "{rel}");
        assert!((a / s.semi_axis_x_m - 1.0).abs() < 1e-10);
        assert!((b / s.semi_axis_y_m - 1.0).abs() < 1e-10);
        assert!((d / s.approach_m - 1.0).abs() < 1e-10);
    }
    // The scenario default is that constant; the benchmark states the paper's 90e9.
    let mut s = Scenario::benchmark();
    assert_eq!(s.contact.hertz_constant, Some(90e9));
    s.contact.hertz_constant = None;
    let k = s.contact.resolved_hertz_constant(0.5);
    assert!((k / 96.26e9 - 1.0).abs() < 1e-3, "{k}");
}

#[test]
fn forces_beyond_the_tables_top_load_are_counted_and_warned_about() {
    // A fresh-flat table whose top load, 60 kN, is below the static wheel load (74.6 kN).
    let dir = scratch_dir("out-of-range");
    let table = hertz_table(
        WheelSurface::FreshFlat { length_m: 0.0927 },
        angles_deg(-10.0, 10.0, 40),
        &[1e4, 3e4, 6e4],
        9.6e10,
    );
    let path = dir.join("low.rmct");
    tables::write_file(&path, &table).unwrap();
    let mut s = small();
    s.contact.model = ContactModel::Table(path.clone());
    s.irregularity.flat.kind = FlatKind::Fresh;
    s.irregularity.flat.length_m = None;
    s.irregularity.flat.depth_m = None;
    s.run.duration_s = Some(0.002);
    // The flat meets the rail 2 mm after the start (the wheel rolls 56 mm in 2 ms).
    let vehicle = sim_core::vehicle::Vehicle::new(&s.vehicle).unwrap();
    s.irregularity.flat.position_m = sim_core::run::start_position(&s, &vehicle) + 0.002;
    let out = dir.join("run");
    let r = run(
        &s,
        &RunOptions {
            out: out.clone(),
            ..Default::default()
        },
    )
    .unwrap();
    let o = r.summary.out_of_range.as_ref().expect("a table run counts");
    println!("{o:?}\nwarnings: {:?}", r.summary.warnings);
    assert_eq!(o.table_load_range_n, [1e4, 6e4]);
    assert!(o.samples_above_load_range[0] > 0);
    assert!(o.samples_above_load_range[0] <= o.samples_in_contact[0]);
    // Wheel 2 has no flat: it runs at its static load, above the top load, all the time.
    assert_eq!(o.samples_above_load_range[1], o.samples_in_contact[1]);
    assert!(o.evaluations_above_load_range.unwrap() > 0);
    // The benchmark's 90e9 differs from the table's 96e9 by 6 %: a warning too.
    assert!(
        r.summary
            .warnings
            .iter()
            .any(|w| w.contains("exceeded the table's largest load 60.0 kN")),
        "{:?}",
        r.summary.warnings
    );
    assert!(r
        .summary
        .warnings
        .iter()
        .any(|w| w.contains("Hertz constant")));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(summary["out_of_range"]["samples_above_load_range"][0].as_u64() > Some(0));
    assert!(!summary["warnings"].as_array().unwrap().is_empty());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn every_output_folder_records_what_made_it() {
    let dir = scratch_dir("provenance");
    let table = hertz_table(
        WheelSurface::FreshFlat { length_m: 0.0927 },
        angles_deg(-10.0, 10.0, 40),
        &[1e4, 1e5, 3e5],
        9.6e10,
    );
    let path = dir.join("t.rmct");
    tables::write_file(&path, &table).unwrap();
    let mut s = small();
    s.contact.model = ContactModel::Table(path.clone());
    s.contact.hertz_constant = None;
    s.irregularity.flat.kind = FlatKind::Fresh;
    s.irregularity.flat.length_m = Some(0.0927);
    s.irregularity.flat.depth_m = None;
    s.run.duration_s = Some(0.001);
    let out = dir.join("run");
    run(
        &s,
        &RunOptions {
            out: out.clone(),
            ..Default::default()
        },
    )
    .unwrap();
    let text = std::fs::read_to_string(out.join("scenario.toml")).unwrap();
    let back = Scenario::from_toml(&text, &out.join("scenario.toml")).unwrap();
    assert_eq!(back, s, "scenario.toml is the run's scenario");
    let p: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("provenance.json")).unwrap())
            .unwrap();
    println!("{p:#}");
    let crc = format!("{:08x}", tables::codec::payload_crc32(&table));
    assert_eq!(p["contact_table"]["payload_crc32"], crc.as_str());
    assert_eq!(
        p["contact_table"]["path"],
        path.display().to_string().as_str()
    );
    assert!(p["software"].as_str().unwrap().contains("railmodal"));
    assert!(!p["command_line"].as_array().unwrap().is_empty());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_long_history_is_kept_decimated_in_memory_and_whole_on_disk() {
    let dir = scratch_dir("long-history");
    let mut s = small();
    s.irregularity.flat.kind = FlatKind::None;
    s.irregularity.flat.length_m = None;
    s.irregularity.flat.depth_m = None;
    s.run.output_rate_hz = 1e6;
    let samples = MAX_KEPT_ROWS + MAX_KEPT_ROWS / 2;
    s.run.duration_s = Some((samples - 1) as f64 / 1e6);
    let out = dir.join("run");
    let r = run(
        &s,
        &RunOptions {
            out: out.clone(),
            ..Default::default()
        },
    )
    .unwrap();
    let rows = std::fs::read_to_string(out.join("history.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    println!(
        "{rows} samples on disk, {} in memory (every {})",
        r.history.rows.len(),
        r.history.every
    );
    assert_eq!(rows, samples);
    assert_eq!(r.history.every, 2);
    assert!(r.history.rows.len() <= MAX_KEPT_ROWS);
    assert_eq!(r.history.rows.len(), samples.div_ceil(2));
    // The kept rows are every other sample, in order, and the summary saw them all.
    let t = r.history.column("t_s").unwrap();
    assert!((t[1] - t[0] - 2e-6).abs() < 1e-12);
    assert!((r.summary.simulated_s - (samples - 1) as f64 * 1e-6).abs() < 1e-9);
    std::fs::remove_dir_all(&dir).ok();
}
