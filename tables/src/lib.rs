//! railmodal contact tables: the versioned binary file, its export for other tools, and the
//! interpolated contact law a simulator evaluates.
//!
//! A *contact table* holds, for a wheel with a flat (or any tread shape) on a rail, the
//! results of normal-contact solves over a grid of wheel angles x loads, with a power-law fit
//! F = k delta_e^gamma per angle ([`ContactTable`]). `contact-precompute` writes tables;
//! `sim-core` reads them through [`ContactLaw`]. This crate depends on neither.
//!
//! | module       | what |
//! |--------------|------|
//! | [`model`]    | the data: [`ContactTable`] and the types it is made of |
//! | [`validate`] | [`ContactTable::validate`]: the invariants every table satisfies |
//! | [`codec`]    | the file format ([`encode`], [`decode`], [`read_file`], [`write_file`]) and [`codec::RecordLog`], an append-only checkpoint file |
//! | [`export`]   | [`export_csv`] and [`export_npy`] for Python, MATLAB and spreadsheets |
//! | [`interp`]   | [`ContactLaw`]: force, stiffness, pressure-centre offset and rigid drop |
//! | [`error`]    | [`TableError`], the one error type |
//!
//! # Conventions
//!
//! * SI units everywhere (m, N, Pa, rad); field and column names end in their unit.
//! * x along the rail in the direction of travel, y transverse, z vertical up.
//! * The wheel angle alpha of a flat is 0 when the flat's centre is at the bottom (a fresh
//!   flat parallel to the rail) and positive once the flat's centre has passed the contact
//!   (the wheel rolled on): alpha = (x_wheel - x_flat_centre_contact) / R.
//! * eta(alpha) ("rigid drop") is how far the wheel centre drops, relative to a round wheel,
//!   when the undeformed wheel touches the undeformed rail; delta_e ("elastic approach") is
//!   the further approach after first touch, on which the force depends; e(alpha, F) is the
//!   longitudinal offset of the resultant force from the wheel centre's vertical projection,
//!   + in the direction of travel.
//! * Cases are stored angle-major: case (i, j) (angle i, load j) is
//!   `cases[i * loads_n.len() + j]`; see [`ContactTable::case`].
//!
//! # Interpolation and out-of-range policy
//!
//! (Details in [`interp`].)
//!
//! * Between table angles, the *force* of the two neighbouring angles' laws is interpolated
//!   linearly in alpha (never k and gamma); likewise e and eta.
//! * Per angle the force law is the fit F = k delta_e^gamma ([`ForceModel::Fit`], default) or
//!   a monotone cubic (PCHIP) through the tabulated (delta_e, F) points ([`ForceModel::Raw`]),
//!   continued beyond the tabulated approaches by the power law through the end point with
//!   the fitted gamma.
//! * delta_e <= 0 is loss of contact: F = 0, stiffness 0, not counted.
//! * Outside the table's angle range (after wrapping alpha into (-pi, pi]): the round-wheel
//!   Hertz law F = K_H delta^1.5 with K_H = `round_wheel_hertz_constant`, e = 0, eta = 0;
//!   counted as `outside_angle_range` (normal when the flat is far from the contact).
//! * Outside the load range: the force is extrapolated as above and e is clamped to the end
//!   load; both are counted (`below_load_range`, `above_load_range`), see
//!   [`ContactLaw::out_of_range`]. A simulator should report these counts.
//!
//! # File format, byte by byte
//!
//! All integers and floats are little-endian; floats are IEEE 754 binary64 (`f64`).
//!
//! ## Header (24 bytes)
//!
//! | offset | size | type    | content |
//! |-------:|-----:|---------|---------|
//! | 0      | 8    | bytes   | magic `RMCTABLE` (`52 4D 43 54 41 42 4C 45`) |
//! | 8      | 4    | u32     | format version, currently [`FORMAT_VERSION`] = 1 |
//! | 12     | 8    | u64     | payload length P (bytes); the file is exactly 24 + P bytes |
//! | 20     | 4    | u32     | CRC32 (IEEE 802.3 polynomial, as zlib / `crc32fast`) of the payload |
//!
//! A reader must refuse a version newer than it knows. Versions are never reused: any change
//! to the payload layout below bumps the version.
//!
//! ## Payload (version 1)
//!
//! The payload is the bincode 2 encoding (standard configuration, little-endian, fixed-width
//! integers) of [`ContactTable`]. In that encoding a struct is its fields in declaration
//! order with no names or padding; `f64` is 8 bytes, `u32` 4 bytes; a `Vec` or `String` is a
//! u64 element count (a `String`: its UTF-8 byte count) followed by the elements; an array
//! `[f64; 2]` is its two values with no count; an `Option` is a byte 0 (`None`) or 1 (`Some`)
//! followed by the value; an enum is a u32 variant index followed by the variant's fields.
//! So the payload is, in order:
//!
//! | field | encoding |
//! |-------|----------|
//! | `header.software_version` | u64 n, n bytes UTF-8 |
//! | `header.geometry.wheel_radius_m` | f64 |
//! | `header.geometry.wheel_transverse_radius_m` | f64 (`+inf`: cylindrical tread) |
//! | `header.geometry.rail_crown_radius_m` | f64 |
//! | `header.geometry.surface` | u32 variant, then: 0 `Round`: nothing; 1 `FreshFlat`: f64 `length_m`; 2 `RoundedFlat`: f64 `length_m`, f64 `depth_m`; 3 `Profile`: `source` (u64 n, n bytes), `angles_rad` (u64 n, n f64), `deviation_m` (u64 n, n f64) |
//! | `header.geometry.wheel_material` | f64 `young_pa`, f64 `poisson` |
//! | `header.geometry.rail_material` | f64 `young_pa`, f64 `poisson` |
//! | `header.solver.solver` | u32: 0 `Qp`, 1 `Cg` |
//! | `header.solver.tolerance` | f64 |
//! | `header.solver.cells_across` | u32 |
//! | `header.solver.max_aspect` | f64 |
//! | `header.solver.cell_size_override_m` | u8 0, or u8 1 then f64 dx, f64 dy |
//! | `angles_rad` | u64 n_a, n_a f64 |
//! | `loads_n` | u64 n_l, n_l f64 |
//! | `angle_fits` | u64 n_a, then per angle 6 f64 (48 bytes): `rigid_drop_m`, `rigid_contact_x_m`, `k`, `gamma`, `k_hertz`, `fit_residual` |
//! | `cases` | u64 n_a n_l, then per case (angle-major) 112 bytes: f64 `elastic_approach_m`, f64 `total_approach_m`, f64 `pressure_centre_x_m`, f64 `pressure_centre_y_m`, f64 `contact_area_m2`, f64 `max_pressure_pa`, 2 f64 `patch_x_m` [min, max], 2 f64 `patch_y_m` [min, max], u32 `cells`, 2 f64 `cell_size_m` [dx, dy], u32 `iterations`, f64 `complementarity_violation` |
//! | `rigid_drop.angles_rad` | u64 n, n f64 |
//! | `rigid_drop.rigid_drop_m` | u64 n, n f64 |
//! | `round_wheel_hertz_constant` | f64 |
//!
//! A test in [`codec`] re-creates this layout by hand from the table above and compares it
//! with the encoder's output, so this documentation cannot drift from the code.
//!
//! ## Reading untrusted files
//!
//! [`decode`] never panics and checks, in order: a whole header is present, the magic, the
//! version, that the payload length equals the bytes that follow (before allocating
//! anything), the CRC, the payload decoding with nothing left over, and finally
//! [`ContactTable::validate`]. [`read_file`] refuses files over 4 GiB. Memory used while
//! decoding is bounded by a small multiple of the file size (see [`codec`]).
//!
//! ## Exports
//!
//! Users who do not use Rust read tables through [`export_csv`] (CSV + `header.json`) or
//! [`export_npy`] (NumPy `.npy` + `header.json`); the files and columns are listed in
//! [`export`]. In `header.json` an infinite value (the transverse radius of a cylindrical
//! tread) is written as `null`.

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod codec;
pub mod csv_text;
pub mod error;
pub mod export;
pub mod interp;
pub mod model;
pub mod validate;

#[cfg(any(test, feature = "test-support"))]
pub mod test_support;

pub use codec::{decode, encode, read_file, write_file, FORMAT_VERSION};
pub use csv_text::{csv_records, CsvLineError, CsvRecord};
pub use error::TableError;
pub use export::{export_csv, export_npy, header_json};
pub use interp::{ContactLaw, ForceEval, ForceModel, OutOfRangeCounts};
pub use model::{
    AngleFit, CaseResult, ContactTable, FlatKind, Geometry, Material, RigidDropCurve, SolverKind,
    SolverRecord, TableHeader, WheelSurface,
};
