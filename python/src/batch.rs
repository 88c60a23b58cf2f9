//! Distance queries over many configurations, split over threads by contiguous blocks of
//! rows. Each thread has its own [`Data`]; a query neither reads nor leaves warm starts
//! (`guard::distance_only`), so every row's answer is the one a single workspace gives,
//! whatever the thread count or the order.

use crate::{no_panic, owner_name, value_error};
use dual_arm_guard::guard::pairs::{closest_pairs, FLAT_HEAD};
use dual_arm_guard::guard::{self, Data, DistanceMode, Model, Owner, Separation};
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The two joint arrays of a batch, row-major, checked against the model's joint counts.
pub struct Rows<'a> {
    pub n: usize,
    dof: [usize; 2],
    q: [&'a [f64]; 2],
}

impl<'a> Rows<'a> {
    pub fn new(
        model: &Model,
        q1: &'a PyReadonlyArray2<'_, f64>,
        q2: &'a PyReadonlyArray2<'_, f64>,
    ) -> PyResult<Self> {
        let dof = [model.dof(0), model.dof(1)];
        let (s1, s2) = (q1.shape(), q2.shape());
        for (name, s, n) in [("Q1", s1, dof[0]), ("Q2", s2, dof[1])] {
            if s[1] != n {
                return Err(PyValueError::new_err(format!(
                    "{name} must have shape (N, {n}) (arm {} has {n} joints), got ({}, {})",
                    if name == "Q1" { 1 } else { 2 },
                    s[0],
                    s[1]
                )));
            }
        }
        if s1[0] != s2[0] {
            return Err(PyValueError::new_err(format!(
                "Q1 and Q2 must have the same number of rows, got {} and {}",
                s1[0], s2[0]
            )));
        }
        let slice = |a: &'a PyReadonlyArray2<'_, f64>, name: &str| {
            a.as_slice().map_err(|_| {
                PyValueError::new_err(format!("{name} must be a C-contiguous float64 array"))
            })
        };
        Ok(Self {
            n: s1[0],
            dof,
            q: [slice(q1, "Q1")?, slice(q2, "Q2")?],
        })
    }

    fn row(&self, arm: usize, i: usize) -> &'a [f64] {
        let n = self.dof[arm];
        &self.q[arm][i * n..(i + 1) * n]
    }
}

/// A time column for a trajectory of `n` samples (one column, or a flat array).
pub fn times(t: &PyReadonlyArray2<'_, f64>, n: usize) -> PyResult<Vec<f64>> {
    let v: Vec<f64> = t.as_array().iter().copied().collect();
    if v.len() != n {
        return Err(PyValueError::new_err(format!(
            "t must have {n} samples (one per row), got {}",
            v.len()
        )));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "t[{i}] is not a finite number"
        )));
    }
    Ok(v)
}

pub fn thread_count(threads: Option<usize>) -> PyResult<usize> {
    match threads {
        Some(0) => Err(PyValueError::new_err("threads must be at least 1")),
        Some(n) => Ok(n),
        None => Ok(std::thread::available_parallelism().map_or(1, |n| n.get())),
    }
}

/// Every row's separation, and its closest pairs when asked for.
pub struct Batch {
    pub seps: Vec<Separation>,
    pub pairs: Option<Pairs>,
}

/// The `k` closest pairs of every row: `flat` holds row `i`'s slots at `i k stride`, in
/// [`dual_arm_guard::guard::pairs::ClosestPairs::write_flat`]'s layout (`d, σ, n, p1, p2, jd`; empty slots `d = σ = f64::MAX`
/// and zeros); `meta` the slots' `pair, link1, link2, body1, body2, owner1, owner2` (−1 and
/// zeros when empty); `count` how many slots of the row hold a pair.
pub struct Pairs {
    k: usize,
    width: usize,
    flat: Vec<f64>,
    meta: Vec<[i64; META]>,
    count: Vec<i64>,
}

const META: usize = 7;

impl Pairs {
    fn stride(&self) -> usize {
        FLAT_HEAD + self.width
    }
}

/// The meta of an empty slot.
const EMPTY: [i64; META] = [-1, 0, 0, 0, 0, 0, 0];

/// The rows' separations (and with `k > 0` their `k` closest pairs, ranked after each row's
/// query on its thread's workspace) on `threads` threads; the first failing row's error (by
/// row index, so the message does not depend on the threads either).
pub fn run(
    model: &Model,
    rows: &Rows<'_>,
    mode: DistanceMode,
    threads: usize,
    k: usize,
) -> PyResult<Batch> {
    let n = rows.n;
    let width = model.dof(0) + model.dof(1);
    let stride = FLAT_HEAD + width;
    let mut slots: Vec<Option<Separation>> = vec![None; n];
    let mut flat = vec![0.0; n * k * stride];
    let mut meta = vec![EMPTY; n * k];
    let mut count = vec![0i64; if k > 0 { n } else { 0 }];
    let threads = threads.clamp(1, n.max(1));
    let block = n.div_ceil(threads).max(1);
    // Every thread gets its rows' share of each output (empty shares when k = 0).
    let share = |len: usize| (len / n.max(1)) * block;
    let (fb, mb, cb) = (
        share(flat.len()).max(1),
        share(meta.len()).max(1),
        share(count.len()).max(1),
    );
    let mut flat_chunks = flat.chunks_mut(fb);
    let mut meta_chunks = meta.chunks_mut(mb);
    let mut count_chunks = count.chunks_mut(cb);
    let errors: Vec<PyResult<()>> = std::thread::scope(|s| {
        let handles: Vec<_> = slots
            .chunks_mut(block)
            .enumerate()
            .map(|(c, out)| {
                let flat = flat_chunks.next().unwrap_or_default();
                let meta = meta_chunks.next().unwrap_or_default();
                let count = count_chunks.next().unwrap_or_default();
                s.spawn(move || {
                    no_panic(|| {
                        let mut data = Data::new(model);
                        data.reserve_pairs(k);
                        for (r, sep) in out.iter_mut().enumerate() {
                            let i = c * block + r;
                            let row_error = |e: guard::Error| value_error(format!("row {i}: {e}"));
                            *sep = Some(
                                guard::distance_only(
                                    model,
                                    &mut data,
                                    rows.row(0, i),
                                    rows.row(1, i),
                                    mode,
                                )
                                .map_err(row_error)?,
                            );
                            if k == 0 {
                                continue;
                            }
                            let ranked = closest_pairs(model, &mut data, k).map_err(row_error)?;
                            let at = r * k;
                            count[r] = ranked
                                .write_flat(k, &mut flat[at * stride..(at + k) * stride])
                                .map_err(row_error)? as i64;
                            for (slot, m) in meta[at..at + k].iter_mut().enumerate() {
                                *m = ranked.pairs().get(slot).map_or(EMPTY, |p| {
                                    [
                                        p.pair as i64,
                                        p.link1.into(),
                                        p.link2.into(),
                                        p.body1 as i64,
                                        p.body2 as i64,
                                        owner_code(p.owner1),
                                        owner_code(p.owner2),
                                    ]
                                });
                            }
                        }
                        Ok(())
                    })
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join().unwrap_or_else(|_| {
                    Err(pyo3::exceptions::PyRuntimeError::new_err(
                        "dual_arm_guard internal error: a batch thread panicked",
                    ))
                })
            })
            .collect()
    });
    // Blocks are in row order, and each stops at its first bad row.
    for e in errors {
        e?;
    }
    let seps = slots.into_iter().flatten().collect::<Vec<_>>();
    debug_assert_eq!(seps.len(), n);
    let pairs = (k > 0).then_some(Pairs {
        k,
        width,
        flat,
        meta,
        count,
    });
    Ok(Batch { seps, pairs })
}

fn owner_code(o: Owner) -> i64 {
    match o {
        Owner::Arm1 => 0,
        Owner::Arm2 => 1,
        Owner::Obstacle => 2,
    }
}

impl Pairs {
    /// `distance_batch`'s `pairs` entry for `n` rows: `count` (N,); `distance`,
    /// `signed_distance` (N, k); `normal`, `p1`, `p2` (N, k, 3); `jd` (N, k, n1 + n2);
    /// `pair`, `link1`, `link2`, `body1`, `body2`, `owner1`, `owner2` (N, k; `pair` −1 in an
    /// empty slot, whose distances are `f64::MAX`, as in the FMU's slots).
    fn into_dict<'py>(self, py: Python<'py>, n: usize) -> PyResult<Bound<'py, PyDict>> {
        let (k, stride) = (self.k, self.stride());
        let d = PyDict::new(py);
        d.set_item("count", PyArray1::from_vec(py, self.count))?;
        let slots = || self.flat.chunks_exact(stride);
        for (key, at) in [("distance", 0), ("signed_distance", 1)] {
            let v: Vec<f64> = slots().map(|s| s[at]).collect();
            let a = Array2::from_shape_vec((n, k), v).map_err(value_error)?;
            d.set_item(key, a.into_pyarray(py))?;
        }
        for (key, at, len) in [
            ("normal", 2, 3),
            ("p1", 5, 3),
            ("p2", 8, 3),
            ("jd", FLAT_HEAD, self.width),
        ] {
            let v: Vec<f64> = slots()
                .flat_map(|s| s[at..at + len].iter().copied())
                .collect();
            let a = Array3::from_shape_vec((n, k, len), v).map_err(value_error)?;
            d.set_item(key, a.into_pyarray(py))?;
        }
        for (c, key) in [
            "pair", "link1", "link2", "body1", "body2", "owner1", "owner2",
        ]
        .into_iter()
        .enumerate()
        {
            let v: Vec<i64> = self.meta.iter().map(|m| m[c]).collect();
            let a = Array2::from_shape_vec((n, k), v).map_err(value_error)?;
            d.set_item(key, a.into_pyarray(py))?;
        }
        Ok(d)
    }
}

impl Batch {
    /// The arrays of `distance_batch`.
    pub fn into_dict<'py>(self, py: Python<'py>, model: &Model) -> PyResult<Bound<'py, PyDict>> {
        let n = self.seps.len();
        let s = &self.seps;
        let col = |f: fn(&Separation) -> i64| -> Vec<i64> { s.iter().map(f).collect() };
        let points = |f: fn(&Separation) -> [f64; 3]| -> PyResult<Vec<f64>> {
            Ok(s.iter().flat_map(f).collect())
        };
        let d = PyDict::new(py);
        d.set_item(
            "distance",
            PyArray1::from_vec(py, s.iter().map(|x| x.distance).collect()),
        )?;
        for (key, v) in [
            ("p1", points(|x| x.p1.into())?),
            ("p2", points(|x| x.p2.into())?),
            ("normal", points(|x| x.normal.into())?),
        ] {
            let a = Array2::from_shape_vec((n, 3), v).map_err(value_error)?;
            d.set_item(key, a.into_pyarray(py))?;
        }
        d.set_item("link1", PyArray1::from_vec(py, col(|x| x.link1.into())))?;
        d.set_item("link2", PyArray1::from_vec(py, col(|x| x.link2.into())))?;
        d.set_item("body1", PyArray1::from_vec(py, col(|x| x.body1 as i64)))?;
        d.set_item("body2", PyArray1::from_vec(py, col(|x| x.body2 as i64)))?;
        d.set_item(
            "owner1",
            PyArray1::from_vec(py, col(|x| owner_code(x.owner1))),
        )?;
        d.set_item(
            "owner2",
            PyArray1::from_vec(py, col(|x| owner_code(x.owner2))),
        )?;
        d.set_item("pair", PyArray1::from_vec(py, col(|x| x.pair as i64)))?;
        d.set_item(
            "collision",
            PyArray1::from_vec(py, s.iter().map(|x| x.collision).collect()),
        )?;
        d.set_item(
            "gjk_calls",
            PyArray1::from_vec(py, col(|x| x.gjk_calls.into())),
        )?;
        // Names for the pair codes: names[owner][body].
        let names: Vec<Vec<String>> = [Owner::Arm1, Owner::Arm2, Owner::Obstacle]
            .into_iter()
            .map(|o| {
                (0..model.body_count(o))
                    .map(|b| model.body_name(o, b).to_string())
                    .collect()
            })
            .collect();
        d.set_item("body_names", names)?;
        if let Some(p) = self.pairs {
            d.set_item("pairs", p.into_dict(py, n)?)?;
        }
        Ok(d)
    }

    /// The summary of `check_trajectory` for `margin` and optional sample times.
    pub fn check_dict<'py>(
        self,
        py: Python<'py>,
        model: &Model,
        margin: f64,
        times: Option<&[f64]>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let s = &self.seps;
        d.set_item("samples", s.len())?;
        let time = |i: usize| times.map_or(i as f64, |t| t[i]);
        // The first sample of the smallest distance (ties keep the earliest).
        let imin = (0..s.len()).reduce(|a, b| if s[b].distance < s[a].distance { b } else { a });
        let first = s.iter().position(|x| x.distance < margin);
        match imin {
            None => {
                for k in [
                    "min_distance",
                    "min_index",
                    "min_time",
                    "link1",
                    "link2",
                    "link1_name",
                    "link2_name",
                    "owner1",
                    "owner2",
                    "p1",
                    "p2",
                ] {
                    d.set_item(k, py.None())?;
                }
            }
            Some(i) => {
                let x = &s[i];
                d.set_item("min_distance", x.distance)?;
                d.set_item("min_index", i)?;
                d.set_item("min_time", time(i))?;
                d.set_item("link1", x.link1)?;
                d.set_item("link2", x.link2)?;
                d.set_item("link1_name", model.body_name(x.owner1, x.body1))?;
                d.set_item("link2_name", model.body_name(x.owner2, x.body2))?;
                d.set_item("owner1", owner_name(x.owner1))?;
                d.set_item("owner2", owner_name(x.owner2))?;
                let (p1, p2): ([f64; 3], [f64; 3]) = (x.p1.into(), x.p2.into());
                d.set_item("p1", p1.to_vec())?;
                d.set_item("p2", p2.to_vec())?;
            }
        }
        d.set_item("first_violation_index", first)?;
        d.set_item("first_violation_time", first.map(time))?;
        d.set_item("collision", s.iter().any(|x| x.collision))?;
        d.set_item("margin", margin)?;
        Ok(d)
    }
}
