//! Contact solves and sweeps (`contact-precompute`), as its command line runs them: the
//! geometry and configuration are the CLI's `GeometryInput` and `SweepConfig` (the keys of
//! `contact-precompute config`), resolved and checked by the same library functions.

use std::path::PathBuf;

use contact_precompute::case::ContactModel;
use contact_precompute::config::{GeometryInput, SweepConfig};
use contact_precompute::lock::checkpoint_path;
use contact_precompute::progress::SweepBar;
use contact_precompute::sweep::{run_sweep, SolverSpec, SweepOptions, SweepPlan};
use contact_precompute::ContactError;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use railmodal_numeric::CancellationToken;

use crate::convert::{detached, from_python, guarded, keyboard_interrupt, to_python};
use crate::errors;
use crate::table::Table;

/// The geometry dict (keys of `[geometry]`, every one optional) or the defaults.
fn geometry_input(geometry: Option<&Bound<'_, PyAny>>) -> PyResult<GeometryInput> {
    match geometry {
        Some(g) if !g.is_none() => from_python(g, "geometry"),
        _ => Ok(GeometryInput::default()),
    }
}

/// Closed-form Hertz of the round tread (`contact-precompute hertz --json`): the geometry's
/// flat keys are ignored, as the CLI ignores the flat flags.
#[pyfunction]
#[pyo3(signature = (load_n, geometry=None))]
pub fn hertz<'py>(
    py: Python<'py>,
    load_n: f64,
    geometry: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    guarded(|| {
        let mut input = geometry_input(geometry)?;
        input.flat = Some(tables::FlatKind::None);
        input.flat_length_m = None;
        input.flat_depth_m = None;
        input.profile_csv = None;
        let geometry = input.resolve().map_err(errors::contact)?;
        let model = ContactModel::new(&geometry).map_err(errors::contact)?;
        let s = model.hertz().solve(load_n).map_err(errors::contact)?;
        to_python(py, &s)
    })
}

/// One contact case (`contact-precompute solve --json`), plus the pressure field.
#[pyfunction]
#[pyo3(signature = (angle_rad, load_n, geometry=None, solver=None, cell_size_m=None, cells_across=None))]
pub fn solve_contact<'py>(
    py: Python<'py>,
    angle_rad: f64,
    load_n: f64,
    geometry: Option<&Bound<'py, PyAny>>,
    solver: Option<String>,
    cell_size_m: Option<[f64; 2]>,
    cells_across: Option<u32>,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(|| {
        // As the CLI's flags apply to the default configuration.
        let mut config = SweepConfig::default();
        config.geometry = config.geometry.overridden_by(&geometry_input(geometry)?);
        if let Some(name) = solver {
            config.solver.kind =
                Some(contact_precompute::config::parse_solver(&name).map_err(errors::contact)?);
        }
        config.use_the_solvers_mesh_rule();
        if cell_size_m.is_some() {
            config.case.mesh.cell_size_m = cell_size_m;
        }
        if let Some(n) = cells_across {
            config.case.mesh.cells_across = n;
        }
        let geometry = config.geometry.resolve().map_err(errors::contact)?;
        let settings = config.case.clone();
        settings.validate().map_err(errors::contact)?;
        let solver = SolverSpec::from_config(&config)
            .and_then(|s| s.build())
            .map_err(errors::contact)?;
        let model = ContactModel::new(&geometry).map_err(errors::contact)?;
        let never = railmodal_numeric::CancellationToken::new();
        let run = detached(py, &never, || {
            model.solve_case(solver.as_ref(), &settings, angle_rad, load_n)
        })?;
        let case = run.value_unless_interrupted()?.map_err(errors::contact)?;
        let r = &case.result;
        let d = PyDict::new(py);
        d.set_item("angle_rad", angle_rad)?;
        d.set_item("load_n", load_n)?;
        d.set_item("rigid_drop_m", case.touch.rigid_drop)?;
        d.set_item("rigid_contact_x_m", case.touch.x)?;
        d.set_item("elastic_approach_m", r.elastic_approach_m)?;
        d.set_item("total_approach_m", r.total_approach_m)?;
        d.set_item("pressure_centre_x_m", r.pressure_centre_x_m)?;
        d.set_item("pressure_centre_y_m", r.pressure_centre_y_m)?;
        d.set_item("contact_area_m2", r.contact_area_m2)?;
        d.set_item("max_pressure_pa", r.max_pressure_pa)?;
        d.set_item("patch_x_m", r.patch_x_m.to_vec())?;
        d.set_item("patch_y_m", r.patch_y_m.to_vec())?;
        let [semi_x, semi_y] = contact_precompute::patch::equivalent_semi_axes(
            &case.problem.grid,
            &case.solution.pressure_pa,
        );
        d.set_item("equivalent_semi_axis_x_m", semi_x)?;
        d.set_item("equivalent_semi_axis_y_m", semi_y)?;
        d.set_item("cells", r.cells)?;
        d.set_item("cell_size_m", r.cell_size_m.to_vec())?;
        d.set_item("solver", solver.kind().name())?;
        d.set_item("iterations", r.iterations)?;
        d.set_item("complementarity_violation", r.complementarity_violation)?;
        d.set_item("solves", case.solves)?;
        let g = &case.problem.grid;
        let x: Vec<f64> = (0..g.nx).map(|i| g.x(i)).collect();
        let y: Vec<f64> = (0..g.ny).map(|j| g.y(j)).collect();
        let p = PyArray1::from_vec(py, case.solution.pressure_pa.clone()).reshape([g.ny, g.nx])?;
        d.set_item("pressure_pa", p)?;
        d.set_item("x_m", PyArray1::from_vec(py, x))?;
        d.set_item("y_m", PyArray1::from_vec(py, y))?;
        Ok(d)
    })
}

/// The `paper` preset as a dict (`contact-precompute config`'s keys; unset geometry keys are
/// `None`, meaning the defaults).
#[pyfunction]
pub fn default_sweep_config(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    guarded(|| to_python(py, &SweepConfig::paper()))
}

/// The configuration (dict, TOML path or `None` for the preset) as the commented TOML of
/// `contact-precompute config`, every default filled in.
#[pyfunction]
#[pyo3(signature = (config=None))]
pub fn sweep_config_toml(config: Option<&Bound<'_, PyAny>>) -> PyResult<String> {
    guarded(|| {
        let config = sweep_config(config)?;
        SweepPlan::from_config(&config).map_err(errors::contact)?;
        contact_precompute::config::render_toml(&config).map_err(errors::contact)
    })
}

/// A configuration from a dict, a TOML file or the `paper` preset, with the solver's mesh
/// rule applied as the CLI applies it.
fn sweep_config(config: Option<&Bound<'_, PyAny>>) -> PyResult<SweepConfig> {
    let mut c = match config {
        None => SweepConfig::paper(),
        Some(c) if c.is_none() => SweepConfig::paper(),
        Some(c) if c.is_instance_of::<PyDict>() => from_python(c, "sweep config")?,
        Some(c) => {
            let path: PathBuf = c.extract()?;
            SweepConfig::from_file(&path).map_err(errors::contact)?
        }
    };
    c.use_the_solvers_mesh_rule();
    Ok(c)
}

/// Sweep angles x loads into a table (`contact-precompute sweep`); returns the table and the
/// cases solved and resumed. Ctrl-C stops it with the checkpoint kept (`KeyboardInterrupt`).
#[pyfunction]
#[pyo3(signature = (config, out, angles_deg=None, loads_n=None, resume=false, threads=None, progress=true))]
#[allow(clippy::too_many_arguments)]
pub fn sweep(
    py: Python<'_>,
    config: Option<&Bound<'_, PyAny>>,
    out: PathBuf,
    angles_deg: Option<String>,
    loads_n: Option<Vec<f64>>,
    resume: bool,
    threads: Option<usize>,
    progress: bool,
) -> PyResult<(Table, usize, usize)> {
    guarded(|| {
        let mut config = sweep_config(config)?;
        if angles_deg.is_some() {
            config.sweep.angles_deg = angles_deg;
        }
        if loads_n.is_some() {
            config.sweep.loads_n = loads_n;
        }
        let plan = SweepPlan::from_config(&config).map_err(errors::contact)?;
        let options = SweepOptions {
            out: out.clone(),
            resume,
            threads,
            progress: SweepBar::observer(progress),
            cancel: CancellationToken::new(),
            stop_after: None,
        };
        let run = detached(py, &options.cancel, || run_sweep(&plan, &options))?;
        match (run.value, run.interrupted) {
            (Ok(summary), None) => Ok((
                Table {
                    table: std::sync::Arc::new(summary.table),
                },
                summary.solved,
                summary.resumed,
            )),
            (Err(ContactError::Interrupted { done, total, .. }), Some(_)) => {
                Err(keyboard_interrupt(format!(
                "sweep interrupted after {done} of {total} cases; the finished ones are kept in \
                 {}: call sweep again with the same arguments and resume=True to finish",
                checkpoint_path(&out).display()
            )))
            }
            (Err(e), None) => Err(errors::contact(e)),
            // Ctrl-C is never swallowed, even if the sweep failed or finished meanwhile.
            (_, Some(interrupt)) => Err(interrupt),
        }
    })
}
