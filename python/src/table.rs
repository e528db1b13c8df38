//! Contact tables (`tables`): the arrays with the names and values of the `.npy` export, the
//! header as `header.json` has it, and the interpolation API ([`tables::ContactLaw`]).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use tables::{ContactLaw, ContactTable, ForceModel};

use crate::convert::guarded;
use crate::errors;

/// Two numpy arrays of f64 (a pair of results of the same shape).
type ArrayPair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// A contact table read from a file (opaque; `railmodal.ContactTable` wraps it).
#[pyclass(module = "railmodal._native", frozen)]
pub struct Table {
    pub(crate) table: Arc<ContactTable>,
}

/// Read and validate a table file.
#[pyfunction]
pub fn read_table(py: Python<'_>, path: PathBuf) -> PyResult<Table> {
    guarded(|| {
        let table = py
            .detach(|| tables::read_file(&path))
            .map_err(errors::table)?;
        Ok(Table {
            table: Arc::new(table),
        })
    })
}

/// A flat f64 array reshaped to `shape` (C order).
fn array<'py>(py: Python<'py>, values: Vec<f64>, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    let a = PyArray1::from_vec(py, values);
    Ok(a.reshape(shape.to_vec())?.into_any())
}

#[pymethods]
impl Table {
    /// Every array of the `.npy` export, by the export's file names: float64 except
    /// `iterations` and `cells` (int64); per angle 1-D, per case (angles, loads), pairs
    /// (angles, loads, 2).
    fn arrays<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guarded(|| {
            let t = &self.table;
            let (n, m) = (t.angles_rad.len(), t.loads_n.len());
            let d = PyDict::new(py);
            d.set_item("angles_rad", PyArray1::from_slice(py, &t.angles_rad))?;
            d.set_item("loads_n", PyArray1::from_slice(py, &t.loads_n))?;
            d.set_item(
                "rigid_drop_fine_angles_rad",
                PyArray1::from_slice(py, &t.rigid_drop.angles_rad),
            )?;
            d.set_item(
                "rigid_drop_fine_m",
                PyArray1::from_slice(py, &t.rigid_drop.rigid_drop_m),
            )?;
            // The export's own column lists, so that the two cannot drift apart.
            use tables::export::{NPY_PAIRS, NPY_PER_ANGLE, NPY_PER_CASE, NPY_PER_CASE_INT};
            for (name, field) in NPY_PER_ANGLE {
                let v: Vec<f64> = t.angle_fits.iter().map(field).collect();
                d.set_item(name, PyArray1::from_vec(py, v))?;
            }
            for (name, field) in NPY_PER_CASE {
                let v: Vec<f64> = t.cases.iter().map(field).collect();
                d.set_item(name, array(py, v, &[n, m])?)?;
            }
            for (name, field) in NPY_PER_CASE_INT {
                let v: Vec<i64> = t.cases.iter().map(field).collect();
                d.set_item(name, PyArray1::from_vec(py, v).reshape([n, m])?)?;
            }
            for (name, field) in NPY_PAIRS {
                let v: Vec<f64> = t.cases.iter().flat_map(field).collect();
                d.set_item(name, array(py, v, &[n, m, 2])?)?;
            }
            Ok(d)
        })
    }

    /// The header as `header.json` of the exports has it (an infinite value is `None`).
    fn header<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        guarded(|| {
            let json = tables::header_json(&self.table).map_err(errors::table)?;
            crate::convert::to_python(py, &json)
        })
    }

    /// The contact law with force model `fit` or `raw`.
    fn law(&self, model: &str) -> PyResult<Law> {
        guarded(|| {
            let force_model = match model {
                "fit" => ForceModel::Fit,
                "raw" => ForceModel::Raw,
                m => {
                    return Err(errors::invalid(
                        "model",
                        format!("{m:?}; allowed \"fit\" or \"raw\""),
                    ))
                }
            };
            let law = ContactLaw::new(&self.table, force_model).map_err(errors::table)?;
            Ok(Law { law: Arc::new(law) })
        })
    }

    /// Angles x loads.
    fn shape(&self) -> (usize, usize) {
        (self.table.angles_rad.len(), self.table.loads_n.len())
    }
}

/// [`tables::ContactLaw`] evaluated over 1-D float64 arrays (`railmodal.ContactLaw` does the
/// broadcasting).
#[pyclass(module = "railmodal._native", frozen)]
pub struct Law {
    law: Arc<ContactLaw>,
}

/// Two equally long 1-D arrays as slices.
fn pair<'a>(
    a: &'a PyReadonlyArray1<'_, f64>,
    b: &'a PyReadonlyArray1<'_, f64>,
) -> PyResult<(&'a [f64], &'a [f64])> {
    let (a, b) = (a.as_slice()?, b.as_slice()?);
    if a.len() != b.len() {
        return Err(errors::invalid(
            "arrays",
            format!("lengths {} and {} differ", a.len(), b.len()),
        ));
    }
    Ok((a, b))
}

#[pymethods]
impl Law {
    /// (F (N), dF/d delta (N/m)) at each (alpha (rad), delta_e (m)).
    fn force<'py>(
        &self,
        py: Python<'py>,
        alpha_rad: PyReadonlyArray1<'py, f64>,
        delta_m: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<ArrayPair<'py>> {
        guarded(|| {
            let (alpha, delta) = pair(&alpha_rad, &delta_m)?;
            let law = &self.law;
            // Evaluated with the GIL held (50 ns a point): the arrays stay numpy's.
            let (f, k): (Vec<f64>, Vec<f64>) = alpha
                .iter()
                .zip(delta)
                .map(|(&a, &d)| {
                    let e = law.force(a, d);
                    (e.force_n, e.stiffness_n_per_m)
                })
                .unzip();
            Ok((PyArray1::from_vec(py, f), PyArray1::from_vec(py, k)))
        })
    }

    /// e (m) at each (alpha (rad), F (N)).
    fn pressure_centre_offset<'py>(
        &self,
        py: Python<'py>,
        alpha_rad: PyReadonlyArray1<'py, f64>,
        force_n: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        guarded(|| {
            let (alpha, force) = pair(&alpha_rad, &force_n)?;
            let law = &self.law;
            let e: Vec<f64> = alpha
                .iter()
                .zip(force)
                .map(|(&a, &f)| law.pressure_centre_offset(a, f))
                .collect();
            Ok(PyArray1::from_vec(py, e))
        })
    }

    /// eta (m) at each alpha (rad).
    fn rigid_drop<'py>(
        &self,
        py: Python<'py>,
        alpha_rad: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        guarded(|| {
            let alpha = alpha_rad.as_slice()?;
            let law = &self.law;
            let eta: Vec<f64> = alpha.iter().map(|&a| law.rigid_drop(a)).collect();
            Ok(PyArray1::from_vec(py, eta))
        })
    }

    /// The out-of-range counts since the law was made or last reset.
    fn out_of_range(&self) -> BTreeMap<&'static str, u64> {
        let c = self.law.out_of_range();
        BTreeMap::from([
            ("below_load_range", c.below_load_range),
            ("above_load_range", c.above_load_range),
            ("outside_angle_range", c.outside_angle_range),
        ])
    }

    /// Set the counts to zero.
    fn reset_counters(&self) {
        self.law.reset_counters();
    }

    /// `fit` or `raw`.
    fn model(&self) -> &'static str {
        match self.law.model() {
            ForceModel::Fit => "fit",
            ForceModel::Raw => "raw",
        }
    }

    /// The table's angle range (rad).
    fn angle_range(&self) -> (f64, f64) {
        self.law.angle_range()
    }

    /// The table's load range (N).
    fn load_range(&self) -> (f64, f64) {
        self.law.load_range()
    }

    /// The round-wheel Hertz constant used outside the angle range (N/m^1.5).
    fn hertz_constant(&self) -> f64 {
        self.law.hertz_constant()
    }
}
