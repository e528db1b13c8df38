//! Export of a table for other tools: CSV + JSON ([`export_csv`]) or NumPy .npy + JSON
//! ([`export_npy`]).
//!
//! # CSV (`export_csv`)
//!
//! | file               | one row per | columns |
//! |--------------------|-------------|---------|
//! | `angles.csv`       | angle | `angle_rad,rigid_drop_m,k,gamma,k_hertz,fit_residual` |
//! | `angles_full.csv`  | angle | the same plus `rigid_contact_x_m` after `rigid_drop_m` |
//! | `cases.csv`        | case, angle-major | `angle_rad,load_n,elastic_approach_m,pressure_centre_x_m,pressure_centre_y_m,contact_area_m2,max_pressure_pa` |
//! | `cases_full.csv`   | case, angle-major | every [`CaseResult`] field (see [`CASES_FULL_COLUMNS`]) |
//! | `rigid_drop.csv`   | fine angle | `angle_rad,rigid_drop_m` (the fine eta curve) |
//! | `header.json`      | — | see below |
//!
//! The column sets of `angles.csv` and `cases.csv` are part of the command-line contract
//! (SPEC §10): columns may be added to the `_full` files, never renamed. Numbers are written
//! with Rust's shortest round-trip formatting (`{}`), so reading them back gives the same
//! `f64` bit for bit. The table is validated first, so no numeric column holds `inf` or `NaN`.
//!
//! # NumPy (`export_npy`)
//!
//! Little-endian `.npy` files (format 1.0) that `numpy.load` reads: `float64` (`<f8`), except
//! `iterations.npy` and `cells.npy`, which are `int64` (`<i8`). 1-D, one value per angle:
//! `angles_rad`, `rigid_drop_m`, `rigid_contact_x_m`, `k`, `gamma`, `k_hertz`, `fit_residual`;
//! 1-D: `loads_n`, and the fine curve `rigid_drop_fine_angles_rad`, `rigid_drop_fine_m`;
//! 2-D, C order, shape `(n_angles, n_loads)`: `elastic_approach_m`, `total_approach_m`,
//! `pressure_centre_x_m`, `pressure_centre_y_m`, `contact_area_m2`, `max_pressure_pa`,
//! `iterations`, `cells`, `complementarity_violation`; 3-D, shape `(n_angles, n_loads, 2)`:
//! `patch_x_m` and `patch_y_m` (`[..., 0]` = min, `[..., 1]` = max) and `cell_size_m`
//! (`[..., 0]` = dx, `[..., 1]` = dy). Plus `header.json`.
//!
//! # `header.json`
//!
//! The [`TableHeader`] as JSON (`software_version`, `geometry`, `solver`) plus
//! `format_version`, `n_angles`, `n_loads`, `angle_range_rad` [min, max], `load_range_n`
//! [min, max] and `round_wheel_hertz_constant`. JSON has no infinity: **an infinite value is
//! written as `null`**; the only field that may be infinite is
//! `geometry.wheel_transverse_radius_m` (a cylindrical tread). Enums are written as
//! `"Round"`, `{"FreshFlat": {"length_m": ...}}`, `"Qp"`, and so on.

use std::fs::{self, File};
use std::io::{self, BufWriter};
use std::path::Path;

use serde::Serialize;

use crate::codec::FORMAT_VERSION;
use crate::model::{CaseResult, ContactTable, TableHeader};
use crate::TableError;

/// Columns of `angles.csv` (SPEC §10; never rename).
pub const ANGLES_COLUMNS: [&str; 6] = [
    "angle_rad",
    "rigid_drop_m",
    "k",
    "gamma",
    "k_hertz",
    "fit_residual",
];

/// Columns of `angles_full.csv`.
pub const ANGLES_FULL_COLUMNS: [&str; 7] = [
    "angle_rad",
    "rigid_drop_m",
    "rigid_contact_x_m",
    "k",
    "gamma",
    "k_hertz",
    "fit_residual",
];

/// Columns of `cases.csv` (SPEC §10; never rename).
pub const CASES_COLUMNS: [&str; 7] = [
    "angle_rad",
    "load_n",
    "elastic_approach_m",
    "pressure_centre_x_m",
    "pressure_centre_y_m",
    "contact_area_m2",
    "max_pressure_pa",
];

/// Columns of `cases_full.csv`: every field of [`CaseResult`], arrays split into columns.
pub const CASES_FULL_COLUMNS: [&str; 18] = [
    "angle_rad",
    "load_n",
    "rigid_drop_m",
    "elastic_approach_m",
    "total_approach_m",
    "pressure_centre_x_m",
    "pressure_centre_y_m",
    "contact_area_m2",
    "max_pressure_pa",
    "patch_x_min_m",
    "patch_x_max_m",
    "patch_y_min_m",
    "patch_y_max_m",
    "cells",
    "cell_dx_m",
    "cell_dy_m",
    "iterations",
    "complementarity_violation",
];

/// Write the CSV files and `header.json` (see the module docs) into `dir`, creating it if
/// needed. Existing files of the same names are replaced.
pub fn export_csv(table: &ContactTable, dir: impl AsRef<Path>) -> Result<(), TableError> {
    let dir = dir.as_ref();
    table.validate()?;
    create_dir(dir)?;
    let angles = table.angles_rad.iter().zip(&table.angle_fits);
    write_csv(
        &dir.join("angles.csv"),
        &ANGLES_COLUMNS,
        angles
            .clone()
            .map(|(a, f)| nums(&[*a, f.rigid_drop_m, f.k, f.gamma, f.k_hertz, f.fit_residual])),
    )?;
    write_csv(
        &dir.join("angles_full.csv"),
        &ANGLES_FULL_COLUMNS,
        angles.map(|(a, f)| {
            nums(&[
                *a,
                f.rigid_drop_m,
                f.rigid_contact_x_m,
                f.k,
                f.gamma,
                f.k_hertz,
                f.fit_residual,
            ])
        }),
    )?;
    write_csv(
        &dir.join("cases.csv"),
        &CASES_COLUMNS,
        cases(table).map(|(a, f, _, c)| {
            nums(&[
                a,
                f,
                c.elastic_approach_m,
                c.pressure_centre_x_m,
                c.pressure_centre_y_m,
                c.contact_area_m2,
                c.max_pressure_pa,
            ])
        }),
    )?;
    write_csv(
        &dir.join("cases_full.csv"),
        &CASES_FULL_COLUMNS,
        cases(table).map(|(a, f, eta, c)| full_case_row(a, f, eta, c)),
    )?;
    let curve = &table.rigid_drop;
    write_csv(
        &dir.join("rigid_drop.csv"),
        &["angle_rad", "rigid_drop_m"],
        curve
            .angles_rad
            .iter()
            .zip(&curve.rigid_drop_m)
            .map(|(a, eta)| nums(&[*a, *eta])),
    )?;
    write_header_json(table, &dir.join("header.json"))
}

/// Every case as (angle, load, rigid drop at the angle, result), angle-major.
fn cases(table: &ContactTable) -> impl Iterator<Item = (f64, f64, f64, &CaseResult)> + '_ {
    let n_loads = table.loads_n.len();
    table.cases.iter().enumerate().map(move |(n, c)| {
        let (i, j) = (n / n_loads, n % n_loads);
        (
            table.angles_rad[i],
            table.loads_n[j],
            table.angle_fits[i].rigid_drop_m,
            c,
        )
    })
}

fn full_case_row(angle: f64, load: f64, eta: f64, c: &CaseResult) -> Vec<String> {
    let mut row = nums(&[
        angle,
        load,
        eta,
        c.elastic_approach_m,
        c.total_approach_m,
        c.pressure_centre_x_m,
        c.pressure_centre_y_m,
        c.contact_area_m2,
        c.max_pressure_pa,
        c.patch_x_m[0],
        c.patch_x_m[1],
        c.patch_y_m[0],
        c.patch_y_m[1],
    ]);
    row.push(c.cells.to_string());
    row.extend(nums(&[c.cell_size_m[0], c.cell_size_m[1]]));
    row.push(c.iterations.to_string());
    row.push(c.complementarity_violation.to_string());
    row
}

/// Numbers in shortest round-trip form.
fn nums(values: &[f64]) -> Vec<String> {
    values.iter().map(|v| v.to_string()).collect()
}

fn create_dir(dir: &Path) -> Result<(), TableError> {
    fs::create_dir_all(dir).map_err(|e| TableError::io("create directory", dir, e))
}

fn write_csv(
    path: &Path,
    columns: &[&str],
    rows: impl Iterator<Item = Vec<String>>,
) -> Result<(), TableError> {
    let err = |error| TableError::Csv {
        path: path.to_path_buf(),
        error,
    };
    let mut writer = csv::Writer::from_path(path).map_err(err)?;
    writer.write_record(columns).map_err(err)?;
    for row in rows {
        writer.write_record(&row).map_err(err)?;
    }
    writer.flush().map_err(|e| err(e.into()))
}

/// What `header.json` holds (see the module docs).
#[derive(Serialize)]
struct HeaderJson<'a> {
    format_version: u32,
    n_angles: usize,
    n_loads: usize,
    angle_range_rad: [f64; 2],
    load_range_n: [f64; 2],
    round_wheel_hertz_constant: f64,
    #[serde(flatten)]
    header: &'a TableHeader,
}

impl<'a> HeaderJson<'a> {
    /// The header of `table`, which must have non-empty axes (a validated table has).
    fn of(table: &'a ContactTable) -> Self {
        let (a, l) = (&table.angles_rad, &table.loads_n);
        HeaderJson {
            format_version: FORMAT_VERSION,
            n_angles: a.len(),
            n_loads: l.len(),
            angle_range_rad: [a[0], a[a.len() - 1]],
            load_range_n: [l[0], l[l.len() - 1]],
            round_wheel_hertz_constant: table.round_wheel_hertz_constant,
            header: &table.header,
        }
    }
}

/// What the exports write to `header.json` (module docs), as a JSON value: infinite values
/// are `null`, as in the file. For front ends that hand the header over as a dictionary (the
/// Python package). The table is validated first.
pub fn header_json(table: &ContactTable) -> Result<serde_json::Value, TableError> {
    table.validate()?;
    serde_json::to_value(HeaderJson::of(table)).map_err(|error| TableError::Json {
        path: "header.json".into(),
        error,
    })
}

fn write_header_json(table: &ContactTable, path: &Path) -> Result<(), TableError> {
    // Validated by the callers: both axes are non-empty.
    let json = HeaderJson::of(table);
    let mut text = serde_json::to_string_pretty(&json).map_err(|error| TableError::Json {
        path: path.to_path_buf(),
        error,
    })?;
    text.push('\n');
    fs::write(path, text).map_err(|e| TableError::io("write", path, e))
}

/// A named column of an export: its file name and how to get its value from a record.
pub type Column<T, V> = (&'static str, fn(&T) -> V);

/// The `.npy` arrays per angle (shape (angles,)), by file name.
pub const NPY_PER_ANGLE: [Column<crate::AngleFit, f64>; 6] = [
    ("rigid_drop_m", |f| f.rigid_drop_m),
    ("rigid_contact_x_m", |f| f.rigid_contact_x_m),
    ("k", |f| f.k),
    ("gamma", |f| f.gamma),
    ("k_hertz", |f| f.k_hertz),
    ("fit_residual", |f| f.fit_residual),
];

/// The float64 `.npy` arrays per case (shape (angles, loads)), by file name.
pub const NPY_PER_CASE: [Column<CaseResult, f64>; 7] = [
    ("elastic_approach_m", |c| c.elastic_approach_m),
    ("total_approach_m", |c| c.total_approach_m),
    ("pressure_centre_x_m", |c| c.pressure_centre_x_m),
    ("pressure_centre_y_m", |c| c.pressure_centre_y_m),
    ("contact_area_m2", |c| c.contact_area_m2),
    ("max_pressure_pa", |c| c.max_pressure_pa),
    ("complementarity_violation", |c| c.complementarity_violation),
];

/// The int64 `.npy` arrays per case (shape (angles, loads)), by file name.
pub const NPY_PER_CASE_INT: [Column<CaseResult, i64>; 2] = [
    ("iterations", |c| i64::from(c.iterations)),
    ("cells", |c| i64::from(c.cells)),
];

/// The `.npy` pairs per case (shape (angles, loads, 2)), by file name.
pub const NPY_PAIRS: [Column<CaseResult, [f64; 2]>; 3] = [
    ("patch_x_m", |c| c.patch_x_m),
    ("patch_y_m", |c| c.patch_y_m),
    ("cell_size_m", |c| c.cell_size_m),
];

/// Write the `.npy` files and `header.json` (see the module docs) into `dir`, creating it if
/// needed. Existing files of the same names are replaced.
pub fn export_npy(table: &ContactTable, dir: impl AsRef<Path>) -> Result<(), TableError> {
    let dir = dir.as_ref();
    table.validate()?;
    create_dir(dir)?;
    let n = table.angles_rad.len() as u64;
    let m = table.loads_n.len() as u64;
    let fits = &table.angle_fits;
    let vectors: [(&str, &[f64]); 4] = [
        ("angles_rad", &table.angles_rad),
        ("loads_n", &table.loads_n),
        ("rigid_drop_fine_angles_rad", &table.rigid_drop.angles_rad),
        ("rigid_drop_fine_m", &table.rigid_drop.rigid_drop_m),
    ];
    for (name, values) in vectors {
        write_f64(dir, name, &[values.len() as u64], values.iter().copied())?;
    }
    for (name, field) in NPY_PER_ANGLE {
        write_f64(dir, name, &[n], fits.iter().map(field))?;
    }
    let cases = &table.cases;
    for (name, field) in NPY_PER_CASE {
        write_f64(dir, name, &[n, m], cases.iter().map(field))?;
    }
    for (name, field) in NPY_PER_CASE_INT {
        write_npy(dir, name, "<i8", &[n, m], cases.iter().map(field))?;
    }
    for (name, field) in NPY_PAIRS {
        write_f64(dir, name, &[n, m, 2], cases.iter().flat_map(field))?;
    }
    write_header_json(table, &dir.join("header.json"))
}

/// Write `dir/name.npy` as little-endian float64.
fn write_f64(
    dir: &Path,
    name: &str,
    shape: &[u64],
    values: impl Iterator<Item = f64>,
) -> Result<(), TableError> {
    write_npy(dir, name, "<f8", shape, values)
}

/// Write `dir/name.npy` with the given NumPy type string and shape (C order).
fn write_npy<T: npyz::Serialize>(
    dir: &Path,
    name: &str,
    type_str: &str,
    shape: &[u64],
    values: impl Iterator<Item = T>,
) -> Result<(), TableError> {
    use npyz::WriterBuilder;
    let path = dir.join(format!("{name}.npy"));
    let err = |error| TableError::Npy {
        path: path.clone(),
        error,
    };
    let type_str: npyz::TypeStr = type_str
        .parse()
        .map_err(|e: npyz::ParseTypeStrError| err(io::Error::other(e.to_string())))?;
    let file = File::create(&path).map_err(err)?;
    let mut writer = npyz::WriteOptions::<T>::new()
        .dtype(npyz::DType::Plain(type_str))
        .shape(shape)
        .writer(BufWriter::new(file))
        .begin_nd()
        .map_err(err)?;
    writer.extend(values).map_err(err)?;
    // `finish` checks the element count against the shape and flushes the BufWriter.
    writer.finish().map_err(err)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{paper_like_table, profile_table, TempDir};

    fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
        let mut reader = csv::Reader::from_path(path).unwrap();
        let header = reader.headers().unwrap().iter().map(String::from).collect();
        let rows = reader
            .records()
            .map(|r| r.unwrap().iter().map(String::from).collect())
            .collect();
        (header, rows)
    }

    fn first_line(path: &Path) -> String {
        fs::read_to_string(path)
            .unwrap()
            .lines()
            .next()
            .unwrap()
            .to_string()
    }

    #[test]
    fn csv_header_lines_are_exact() {
        let dir = TempDir::new("export-csv-header");
        export_csv(&paper_like_table(), dir.path()).unwrap();
        assert_eq!(
            first_line(&dir.path().join("angles.csv")),
            "angle_rad,rigid_drop_m,k,gamma,k_hertz,fit_residual"
        );
        assert_eq!(
            first_line(&dir.path().join("cases.csv")),
            "angle_rad,load_n,elastic_approach_m,pressure_centre_x_m,pressure_centre_y_m,\
             contact_area_m2,max_pressure_pa"
        );
        assert_eq!(
            first_line(&dir.path().join("cases_full.csv")),
            CASES_FULL_COLUMNS.join(",")
        );
    }

    #[test]
    fn csv_values_round_trip_exactly_and_are_angle_major() {
        let dir = TempDir::new("export-csv-values");
        let table = paper_like_table();
        export_csv(&table, dir.path()).unwrap();
        let parse = |s: &str| s.parse::<f64>().unwrap();

        let (_, rows) = read_csv(&dir.path().join("angles.csv"));
        assert_eq!(rows.len(), table.angles_rad.len());
        for (i, row) in rows.iter().enumerate() {
            assert_eq!(parse(&row[0]), table.angles_rad[i]);
            assert_eq!(parse(&row[2]), table.angle_fits[i].k);
            assert_eq!(parse(&row[3]), table.angle_fits[i].gamma);
        }

        let (_, rows) = read_csv(&dir.path().join("cases.csv"));
        assert_eq!(rows.len(), table.cases.len());
        let n_loads = table.loads_n.len();
        for (n, row) in rows.iter().enumerate() {
            let (i, j) = (n / n_loads, n % n_loads);
            let c = table.case(i, j);
            assert_eq!(parse(&row[0]), table.angles_rad[i]);
            assert_eq!(parse(&row[1]), table.loads_n[j]);
            assert_eq!(parse(&row[2]), c.elastic_approach_m);
            assert_eq!(parse(&row[6]), c.max_pressure_pa);
            assert!(row.iter().all(|v| parse(v).is_finite()));
        }

        let (header, rows) = read_csv(&dir.path().join("cases_full.csv"));
        let col = |name: &str| header.iter().position(|h| h == name).unwrap();
        let c = table.case(3, 4);
        let row = &rows[3 * n_loads + 4];
        assert_eq!(parse(&row[col("patch_x_max_m")]), c.patch_x_m[1]);
        assert_eq!(parse(&row[col("cell_dy_m")]), c.cell_size_m[1]);
        assert_eq!(row[col("iterations")], c.iterations.to_string());
        assert_eq!(row[col("cells")], c.cells.to_string());

        let (_, rows) = read_csv(&dir.path().join("rigid_drop.csv"));
        assert_eq!(rows.len(), table.rigid_drop.angles_rad.len());
    }

    #[test]
    fn header_json_is_valid_with_null_for_infinity() {
        let dir = TempDir::new("export-json");
        let table = paper_like_table();
        export_csv(&table, dir.path()).unwrap();
        let text = fs::read_to_string(dir.path().join("header.json")).unwrap();
        let json: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(json["format_version"], FORMAT_VERSION);
        assert_eq!(json["n_angles"], 5);
        assert_eq!(json["n_loads"], 5);
        assert_eq!(json["software_version"], "0.1.0-test");
        assert!(json["geometry"]["wheel_transverse_radius_m"].is_null());
        assert_eq!(json["geometry"]["wheel_radius_m"], 0.5);
        assert_eq!(json["geometry"]["surface"]["FreshFlat"]["length_m"], 0.0927);
        assert_eq!(json["solver"]["solver"], "Qp");
        assert_eq!(
            json["round_wheel_hertz_constant"],
            table.round_wheel_hertz_constant
        );

        // A finite transverse radius is a number.
        export_csv(&profile_table(), dir.path()).unwrap();
        let text = fs::read_to_string(dir.path().join("header.json")).unwrap();
        let json: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(json["geometry"]["wheel_transverse_radius_m"], 0.35);
    }

    /// Read a .npy file: (type string, shape, raw little-endian bytes of the data).
    fn read_npy_f64(path: &Path) -> (String, Vec<u64>, Vec<f64>) {
        let bytes = fs::read(path).unwrap();
        let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
        let dtype = npy.dtype().descr();
        let shape = npy.shape().to_vec();
        assert_eq!(npy.order(), npyz::Order::C);
        (dtype, shape, npy.into_vec::<f64>().unwrap())
    }

    #[test]
    fn npy_files_read_back_with_the_right_shapes_and_values() {
        let dir = TempDir::new("export-npy");
        let table = paper_like_table();
        export_npy(&table, dir.path()).unwrap();
        let (n, m) = (table.angles_rad.len() as u64, table.loads_n.len() as u64);
        let p = |name: &str| dir.path().join(format!("{name}.npy"));

        let (dtype, shape, angles) = read_npy_f64(&p("angles_rad"));
        assert_eq!(dtype, "'<f8'");
        assert_eq!(shape, vec![n]);
        assert_eq!(angles, table.angles_rad);

        let (_, shape, k) = read_npy_f64(&p("k"));
        assert_eq!(shape, vec![n]);
        assert_eq!(k, table.angle_fits.iter().map(|f| f.k).collect::<Vec<_>>());

        let (_, shape, fine) = read_npy_f64(&p("rigid_drop_fine_m"));
        assert_eq!(shape, vec![table.rigid_drop.rigid_drop_m.len() as u64]);
        assert_eq!(fine, table.rigid_drop.rigid_drop_m);

        let (_, shape, delta) = read_npy_f64(&p("elastic_approach_m"));
        assert_eq!(shape, vec![n, m]);
        // C order: element (i, j) at i * m + j.
        for i in 0..n as usize {
            for j in 0..m as usize {
                assert_eq!(
                    delta[i * m as usize + j],
                    table.case(i, j).elastic_approach_m
                );
            }
        }

        let (_, shape, patch) = read_npy_f64(&p("patch_x_m"));
        assert_eq!(shape, vec![n, m, 2]);
        // Element (i, j, k) at (i * m + j) * 2 + k.
        let m = m as usize;
        assert_eq!(patch[2], table.case(0, 1).patch_x_m[0]);
        assert_eq!(patch[(m + 1) * 2 + 1], table.case(1, 1).patch_x_m[1]);
        let m = m as u64;

        let bytes = fs::read(p("iterations")).unwrap();
        let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
        assert_eq!(npy.dtype().descr(), "'<i8'");
        assert_eq!(npy.shape(), &[n, m]);
        let iterations: Vec<i64> = npy.into_vec().unwrap();
        assert_eq!(iterations[7], i64::from(table.cases[7].iterations));

        for name in [
            "loads_n",
            "rigid_drop_m",
            "rigid_contact_x_m",
            "gamma",
            "k_hertz",
            "fit_residual",
            "rigid_drop_fine_angles_rad",
            "total_approach_m",
            "pressure_centre_x_m",
            "pressure_centre_y_m",
            "contact_area_m2",
            "max_pressure_pa",
            "complementarity_violation",
        ] {
            assert!(p(name).exists(), "{name}.npy missing");
        }
        assert!(dir.path().join("header.json").exists());
    }

    #[test]
    fn exports_refuse_an_invalid_table() {
        let dir = TempDir::new("export-invalid");
        let mut table = paper_like_table();
        table.cases[0].contact_area_m2 = f64::INFINITY;
        assert!(matches!(
            export_csv(&table, dir.path()),
            Err(TableError::Invalid(_))
        ));
        assert!(matches!(
            export_npy(&table, dir.path()),
            Err(TableError::Invalid(_))
        ));
    }
}
