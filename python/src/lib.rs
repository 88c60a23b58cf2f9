//! `dual_arm_guard._native`: the guard, batched distance queries, trajectory checks and the
//! harness's closed loop for Python. The Python package (`python/dual_arm_guard`) wraps it:
//! it turns lists and other numeric dtypes into float64 arrays and adds the Dask commands.
//!
//! Every call that loops (a batch, a trajectory, a closed-loop run) releases the GIL, and
//! every error — the Rust API's, or a panic — comes back as a Python exception: bad input is a
//! `ValueError` carrying the Rust API's message, a panic a `RuntimeError`.

mod batch;
mod config;
mod simulate;

use dual_arm_guard::guard::pairs::{closest_pairs, closest_pairs_within};
use dual_arm_guard::guard::{self, Data, DistanceMode, Model, Output, Owner};
use numpy::{PyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Runs `f`, turning a panic into a `RuntimeError` so that it never reaches the interpreter
/// as an abort.
pub(crate) fn no_panic<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(PyRuntimeError::new_err(format!(
                "dual_arm_guard internal error (please report): {what}"
            )))
        }
    }
}

pub(crate) fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The name of owner `o` as the CLI's JSON writes it.
pub(crate) fn owner_name(o: Owner) -> &'static str {
    match o {
        Owner::Arm1 => "arm1",
        Owner::Arm2 => "arm2",
        Owner::Obstacle => "obstacle",
    }
}

/// The mode named `name` (`hierarchical`, `all_pairs`; the CLI's `all-pairs` too).
pub(crate) fn mode_of(name: &str) -> PyResult<DistanceMode> {
    match name {
        "all-pairs" => Ok(DistanceMode::AllPairs),
        _ => DistanceMode::from_name(name).ok_or_else(|| {
            PyValueError::new_err(format!(
                "mode: expected 'hierarchical' or 'all_pairs', got '{name}'"
            ))
        }),
    }
}

/// One guard instance: a [`Model`] (the PUMA cell or a cell file's, with the configuration
/// given) and its [`Data`] workspace. Not picklable on purpose: Dask workers get the cell's
/// path and the configuration and build their own.
#[pyclass(module = "dual_arm_guard._native", subclass)]
pub struct Guard {
    model: Model,
    data: Data,
    cell: Option<String>,
    dtau: [Vec<f64>; 2],
}

#[pymethods]
impl Guard {
    /// `Guard(cell=None, **config)`: the PUMA cell, or the cell file at `cell`; `config` holds
    /// guard parameters by name (`k1`, `k2`, `k3`, `d0`, `force_cap`, `ddf_time_constant`,
    /// `mass_ratio_limit`, `distance_mode`), and for the PUMA cell `base1`/`base2` as
    /// `(x, y, z[, yaw])`. A cell's `[guard]` values are the defaults the keywords override.
    #[new]
    #[pyo3(signature = (cell=None, **config))]
    fn new(cell: Option<String>, config: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let settings = config::Settings::from_kwargs(config)?;
        let model = no_panic(|| settings.model(cell.as_deref()))?;
        let data = Data::new(&model);
        let dtau = [vec![0.0; model.dof(0)], vec![0.0; model.dof(1)]];
        Ok(Self {
            model,
            data,
            cell,
            dtau,
        })
    }

    /// Joints of arm 1 and arm 2.
    #[getter]
    fn dof(&self) -> (usize, usize) {
        (self.model.dof(0), self.model.dof(1))
    }

    /// The cell's name (`puma560_pair` for the built-in cell).
    #[getter]
    fn name(&self) -> String {
        if self.model.is_puma() {
            "puma560_pair".into()
        } else {
            self.model.name().into()
        }
    }

    /// The cell file this guard was built from, if any.
    #[getter]
    fn cell(&self) -> Option<String> {
        self.cell.clone()
    }

    /// The joint names of arm `arm` (0 or 1).
    fn joint_names(&self, arm: usize) -> PyResult<Vec<String>> {
        if arm > 1 {
            return Err(PyValueError::new_err("arm must be 0 or 1"));
        }
        Ok(self.model.arm(arm).joint_names.clone())
    }

    /// The model's warnings (e.g. an arm without inertias has the mass limiter off).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.model.warnings().to_vec()
    }

    /// The guard parameters in use, by name (the FMU's parameter names).
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        config::config_dict(py, self.model.config())
    }

    /// Forgets the impedance state and the warm starts: the next step is a first sample.
    fn reset(&mut self) {
        self.data.reset();
    }

    /// One control sample `dt` seconds after the previous one: the torque corrections and the
    /// rest of the output as a dict (see the README); with `pairs = k > 0` also `"pairs"`, the
    /// step's `k` closest pairs (see `closest_pairs`).
    #[pyo3(signature = (q1, dq1, q2, dq2, dt, pairs=0))]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        q1: Vec<f64>,
        dq1: Vec<f64>,
        q2: Vec<f64>,
        dq2: Vec<f64>,
        dt: f64,
        pairs: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let Self {
            model, data, dtau, ..
        } = self;
        let [t1, t2] = dtau;
        let out = no_panic(|| {
            guard::step_into(model, data, dt, &q1, &dq1, &q2, &dq2, t1, t2).map_err(value_error)
        })?;
        let d = output_dict(py, model, &out, t1, t2)?;
        if pairs > 0 {
            d.set_item("pairs", pairs_list(py, model, data, pairs, None)?)?;
        }
        Ok(d)
    }

    /// `closest_pairs(k=4, reach=None)`: the `k` closest body pairs of the last step, within
    /// `reach` (default `d0`) of the minimum distance, closest first (in contact deepest first),
    /// each a dict with the CLI's keys: `d`, `signed_distance`, `depth`, `collision`,
    /// `normal`, `p1`, `p2`, `link1_name`, `link2_name`, `link1`, `link2`, `pair`, `body1`,
    /// `body2`, `owner1`, `owner2` and `jd`, the distance Jacobian row (n1 + n2 values) with
    /// `d(signed_distance)/dt = jd @ [dq1; dq2]`.
    #[pyo3(signature = (k=4, reach=None))]
    fn closest_pairs<'py>(
        &mut self,
        py: Python<'py>,
        k: usize,
        reach: Option<f64>,
    ) -> PyResult<Bound<'py, PyList>> {
        pairs_list(py, &self.model, &mut self.data, k, reach)
    }

    /// `distance_batch(Q1, Q2, mode="hierarchical", threads=None, pairs=0)`: the minimum
    /// distance of every row `(Q1[i], Q2[i])`, computed on `threads` threads (default: every
    /// core) with one workspace each; the result does not depend on the thread count. With
    /// `pairs = k > 0` also each row's `k` closest pairs, as arrays (see `Batch::into_dict`).
    #[pyo3(signature = (q1, q2, mode="hierarchical", threads=None, pairs=0))]
    fn distance_batch<'py>(
        &self,
        py: Python<'py>,
        q1: PyReadonlyArray2<'py, f64>,
        q2: PyReadonlyArray2<'py, f64>,
        mode: &str,
        threads: Option<usize>,
        pairs: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let mode = mode_of(mode)?;
        let rows = batch::Rows::new(&self.model, &q1, &q2)?;
        let threads = batch::thread_count(threads)?;
        let model = &self.model;
        // More slots than pairs would be empty in every row.
        let k = pairs.min(model.pair_count());
        let result = py.detach(|| no_panic(|| batch::run(model, &rows, mode, threads, k)))?;
        result.into_dict(py, model)
    }

    /// `check_trajectory(Q1, Q2, margin, t=None, mode="hierarchical", threads=None)`: the
    /// smallest distance along the trajectory, when and between which bodies, and the first
    /// sample closer than `margin` (None if there is none).
    #[pyo3(signature = (q1, q2, margin, t=None, mode="hierarchical", threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn check_trajectory<'py>(
        &self,
        py: Python<'py>,
        q1: PyReadonlyArray2<'py, f64>,
        q2: PyReadonlyArray2<'py, f64>,
        margin: f64,
        t: Option<PyReadonlyArray2<'py, f64>>,
        mode: &str,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        if !margin.is_finite() {
            return Err(PyValueError::new_err(format!(
                "margin must be a finite number, got {margin}"
            )));
        }
        let mode = mode_of(mode)?;
        let rows = batch::Rows::new(&self.model, &q1, &q2)?;
        let times = match &t {
            Some(t) => Some(batch::times(t, rows.n)?),
            None => None,
        };
        let threads = batch::thread_count(threads)?;
        let model = &self.model;
        let result = py.detach(|| no_panic(|| batch::run(model, &rows, mode, threads, 0)))?;
        result.check_dict(py, model, margin, times.as_deref())
    }
}

fn output_dict<'py>(
    py: Python<'py>,
    model: &Model,
    o: &Output,
    dtau1: &[f64],
    dtau2: &[f64],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("dtau1", PyArray1::from_slice(py, dtau1))?;
    d.set_item("dtau2", PyArray1::from_slice(py, dtau2))?;
    d.set_item("distance", o.distance)?;
    d.set_item("distance_rate", o.distance_rate)?;
    d.set_item("p1", o.p1.to_vec())?;
    d.set_item("p2", o.p2.to_vec())?;
    d.set_item("normal", o.normal.to_vec())?;
    d.set_item("link1", o.link1)?;
    d.set_item("link2", o.link2)?;
    d.set_item("body1", o.body1)?;
    d.set_item("body2", o.body2)?;
    d.set_item("owner1", owner_name(o.owner1))?;
    d.set_item("owner2", owner_name(o.owner2))?;
    d.set_item("link1_name", model.body_name(o.owner1, o.body1 as usize))?;
    d.set_item("link2_name", model.body_name(o.owner2, o.body2 as usize))?;
    d.set_item("force", o.repulsion.force)?;
    d.set_item("collision", o.collision)?;
    d.set_item("penetration_depth", o.penetration_depth)?;
    d.set_item("limit_warning", o.limit_warning)?;
    d.set_item("limit_bits1", o.limit_bits1)?;
    d.set_item("limit_bits2", o.limit_bits2)?;
    d.set_item("gjk_calls", o.gjk_calls)?;
    d.set_item("blended_pairs", o.blended_pairs)?;
    Ok(d)
}

/// The `k` closest pairs of the last query on `data` (within `reach`, default `d0`), as a
/// list of dicts with the CLI's keys.
fn pairs_list<'py>(
    py: Python<'py>,
    model: &Model,
    data: &mut Data,
    k: usize,
    reach: Option<f64>,
) -> PyResult<Bound<'py, PyList>> {
    let ranked = no_panic(|| {
        match reach {
            Some(r) => closest_pairs_within(model, data, k, r),
            None => closest_pairs(model, data, k),
        }
        .map_err(value_error)
    })?;
    let list = PyList::empty(py);
    for (i, p) in ranked.pairs().iter().enumerate() {
        let d = PyDict::new(py);
        d.set_item("d", p.distance)?;
        d.set_item("signed_distance", p.signed_distance)?;
        d.set_item("depth", p.depth)?;
        d.set_item("collision", p.collision)?;
        d.set_item("normal", p.normal.as_slice().to_vec())?;
        d.set_item("p1", p.p1.as_slice().to_vec())?;
        d.set_item("p2", p.p2.as_slice().to_vec())?;
        d.set_item("link1_name", model.body_name(p.owner1, p.body1))?;
        d.set_item("link2_name", model.body_name(p.owner2, p.body2))?;
        d.set_item("link1", p.link1)?;
        d.set_item("link2", p.link2)?;
        d.set_item("pair", p.pair)?;
        d.set_item("body1", p.body1)?;
        d.set_item("body2", p.body2)?;
        d.set_item("owner1", owner_name(p.owner1))?;
        d.set_item("owner2", owner_name(p.owner2))?;
        d.set_item("jd", PyArray1::from_slice(py, ranked.jacobian(i)))?;
        list.append(d)?;
    }
    Ok(list)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Guard>()?;
    m.add_class::<simulate::Simulator>()?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::shipped_runs, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
