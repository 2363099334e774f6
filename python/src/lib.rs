//! kanegen's Python module `kanegen._native` (PyO3): the models (every built-in one on
//! its generated code, any model file on the numeric solver) behind the runtime traits
//! [`Model`] and [`BoundModel`], evaluated on NumPy arrays one state or a batch at a time
//! (the batch loop in Rust, the GIL released), a native right-hand side for
//! `scipy.integrate.solve_ivp`, and the `simulate`, `modes` and `tune` commands.
//!
//! The Python package `kanegen` (`python/kanegen/`) re-exports these and adds the
//! conversions that are not in any inner loop (the reports of `modes` and `tune` as
//! arrays, the simulation result as a pandas-ready mapping). Every error is a
//! `kanegen.KanegenError` (a `ValueError`) with the command line's message; the methods
//! check every size before they call the traits (which panic on a wrong length).

use std::sync::Arc;

use kanegen::source::{Solver, resolve_model};
use kanegen_models::{BoundModel, Model};
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

pyo3::create_exception!(
    kanegen,
    KanegenError,
    pyo3::exceptions::PyValueError,
    "An error of kanegen (a bad model or scenario file, an unknown name, a wrong size): the command line's message."
);

/// A `KanegenError` with a message (a located report's trailing blank line dropped).
fn err(message: impl Into<String>) -> PyErr {
    KanegenError::new_err(message.into().trim_end().to_owned())
}

fn owned(names: &[&str]) -> Vec<String> {
    names.iter().map(|s| (*s).to_owned()).collect()
}

fn known(names: &[&str]) -> String {
    if names.is_empty() {
        "(none)".to_owned()
    } else {
        names.join(", ")
    }
}

fn parse_solver(solver: Option<&str>) -> PyResult<Option<Solver>> {
    solver.map(Solver::parse).transpose().map_err(err)
}

/// The names of the built-in models.
#[pyfunction]
fn models() -> Vec<String> {
    owned(&kanegen::source::built_in_names())
}

/// A model ready to bind: a built-in model (its generated code, or the numeric solver
/// when asked) or a model file (the numeric solver).
#[pyclass(frozen, module = "kanegen", name = "Model")]
struct PyModel {
    model: Arc<dyn Model>,
    /// What it was loaded from (a name or a path), for `modes` and `tune`.
    arg: String,
}

/// Loads a model by built-in name or model-file path.
#[pyfunction]
#[pyo3(signature = (model, solver=None))]
fn load(py: Python<'_>, model: String, solver: Option<&str>) -> PyResult<PyModel> {
    let solver = parse_solver(solver)?;
    let arg = model.clone();
    let model = py
        .detach(move || resolve_model(&model, solver))
        .map_err(err)?;
    Ok(PyModel { model, arg })
}

/// Parameter values by name over the defaults, checked as the command line checks them.
fn parameter_values(m: &dyn Model, given: &[(String, f64)]) -> PyResult<Vec<f64>> {
    kanegen::eval::once_each(given.iter().map(|(n, _)| n.as_str()), "parameters").map_err(err)?;
    let mut params = m.default_parameters();
    for (name, v) in given {
        let Some(k) = m.parameters().iter().position(|p| p == name) else {
            return Err(err(format!(
                "unknown parameter `{name}` of model `{}`; parameters: {}",
                m.name(),
                known(m.parameters())
            )));
        };
        if !v.is_finite() {
            return Err(err(format!(
                "parameter `{name}` = {v} is not a finite number; every value given must be finite"
            )));
        }
        params[k] = *v;
    }
    kanegen::source::check_parameters(
        m.source(),
        m.origin(),
        m.parameters(),
        &m.default_parameters(),
        &params,
    )
    .map_err(err)?;
    Ok(params)
}

/// `NAME → value` pairs of an optional mapping and keyword arguments.
fn pairs(
    mapping: Option<&Bound<'_, PyAny>>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<Vec<(String, f64)>> {
    let mut out = Vec::new();
    for d in [mapping, kwargs.map(|k| k.as_any())].into_iter().flatten() {
        let d = d
            .cast::<PyDict>()
            .map_err(|_| err("parameters are given as a mapping of names to numbers"))?;
        for (k, v) in d.iter() {
            let name: String = k
                .extract()
                .map_err(|_| err("a parameter name is a string"))?;
            let value: f64 = v
                .extract()
                .map_err(|_| err(format!("parameter `{name}`: the value is not a number")))?;
            out.push((name, value));
        }
    }
    Ok(out)
}

#[pymethods]
impl PyModel {
    /// Its name (the model file's stem).
    #[getter]
    fn name(&self) -> String {
        self.model.name().to_owned()
    }
    /// Which solver serves it: `generated` or `generic`.
    #[getter]
    fn solver(&self) -> String {
        self.model.solver().to_owned()
    }
    /// Its model file (workspace-relative for a built-in model).
    #[getter]
    fn origin(&self) -> String {
        self.model.origin().to_owned()
    }
    /// The description of its model file.
    #[getter]
    fn description(&self) -> String {
        self.model.description().to_owned()
    }
    /// The text of its model file.
    #[getter]
    fn source(&self) -> String {
        self.model.source().to_owned()
    }
    /// The coordinate names `q`, in order.
    #[getter]
    fn coordinates(&self) -> Vec<String> {
        owned(self.model.coordinates())
    }
    /// The generalized speed names `u`, in order (a speed that is a coordinate's rate has
    /// its coordinate's name).
    #[getter]
    fn speeds(&self) -> Vec<String> {
        owned(self.model.speeds())
    }
    /// The speeds that nonholonomic constraints make dependent (not in `u`).
    #[getter]
    fn dependent_speeds(&self) -> Vec<String> {
        owned(self.model.dependent_speeds())
    }
    /// The parameters and their default values, in order.
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (n, v) in self
            .model
            .parameters()
            .iter()
            .zip(self.model.default_parameters())
        {
            d.set_item(*n, v)?;
        }
        Ok(d)
    }
    /// The input names.
    #[getter]
    fn inputs(&self) -> Vec<String> {
        owned(self.model.inputs())
    }
    /// The named points.
    #[getter]
    fn points(&self) -> Vec<String> {
        owned(self.model.points())
    }
    /// The bodies (the ground excluded).
    #[getter]
    fn bodies(&self) -> Vec<String> {
        owned(self.model.bodies())
    }
    /// What it was loaded from (a built-in name or a path).
    #[getter]
    fn argument(&self) -> String {
        self.arg.clone()
    }
    /// Whether its speeds are its coordinates' rates (else `q̇` comes from the kinematic
    /// equations).
    #[getter]
    fn speeds_are_rates(&self) -> bool {
        self.model.speeds() == self.model.coordinates()
    }

    fn __repr__(&self) -> String {
        format!(
            "<kanegen.Model {} ({} solver): {} coordinates, {} speeds, {} parameters, {} inputs>",
            self.model.name(),
            self.model.solver(),
            self.model.coordinates().len(),
            self.model.speeds().len(),
            self.model.parameters().len(),
            self.model.inputs().len()
        )
    }

    /// Binds parameter values (a mapping and/or keywords; the others keep their
    /// defaults), checked as the model file's values are.
    #[pyo3(signature = (params=None, **kwargs))]
    fn bind(
        &self,
        py: Python<'_>,
        params: Option<&Bound<'_, PyAny>>,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<PyBound> {
        let given = pairs(params, kwargs)?;
        let model = self.model.clone();
        let values = py.detach(|| parameter_values(model.as_ref(), &given))?;
        let bound: Arc<dyn BoundModel> = Arc::from(model.bind(&values));
        Ok(PyBound {
            model: PyModel {
                model,
                arg: self.arg.clone(),
            },
            bound,
            params: values,
        })
    }
}

/// A model with bound parameters, evaluated at one state (1-D arrays) or a batch (2-D
/// arrays, one state a row).
#[pyclass(frozen, module = "kanegen", name = "Bound")]
struct PyBound {
    model: PyModel,
    bound: Arc<dyn BoundModel>,
    params: Vec<f64>,
}

/// An argument: one row (shared by every state of a batch) or a batch of rows.
struct Rows<'a> {
    data: &'a [f64],
    width: usize,
    /// `None` for one row.
    count: Option<usize>,
}

impl Rows<'_> {
    fn row(&self, i: usize) -> &[f64] {
        match self.count {
            None => self.data,
            Some(_) => &self.data[i * self.width..(i + 1) * self.width],
        }
    }
}

/// A float64 C-contiguous view of an array-like argument (converted by NumPy when it is
/// not one already).
fn array<'py>(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<PyReadonlyArrayDyn<'py, f64>> {
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'py, f64>>()
        && a.is_c_contiguous()
    {
        return Ok(a);
    }
    let np = obj.py().import("numpy")?;
    let c = np
        .call_method1("ascontiguousarray", (obj, "float64"))
        .map_err(|e| err(format!("{what}: not an array of numbers ({e})")))?;
    c.extract::<PyReadonlyArrayDyn<'py, f64>>()
        .map_err(|e| err(format!("{what}: not an array of numbers ({e})")))
}

/// One argument's rows, its width checked (`names` says what its columns are).
fn rows<'a>(a: &'a PyReadonlyArrayDyn<'_, f64>, what: &str, names: &[&str]) -> PyResult<Rows<'a>> {
    let data = a.as_slice().map_err(|e| err(format!("{what}: {e}")))?;
    let shape = a.shape();
    let (width, count) = match shape.len() {
        1 => (shape[0], None),
        2 => (shape[1], Some(shape[0])),
        _ => {
            return Err(err(format!(
                "{what} has shape {shape:?}: give one state (a 1-D array of {}) or a batch (a 2-D array, one state a row)",
                names.len()
            )));
        }
    };
    if width != names.len() {
        let has = if count.is_some() {
            format!("rows of {width} values")
        } else {
            format!("{width} values")
        };
        return Err(err(format!(
            "{what} has {has} but the model has {} ({})",
            names.len(),
            known(names)
        )));
    }
    Ok(Rows { data, width, count })
}

/// The number of states of a batch: the common row count of the batched arguments
/// (`None` when every argument is one row).
fn batch_size(args: &[(&Rows<'_>, &str)]) -> PyResult<Option<usize>> {
    let mut n: Option<(usize, &str)> = None;
    for (r, what) in args {
        if let Some(c) = r.count {
            match n {
                None => n = Some((c, what)),
                Some((m, first)) if m != c => {
                    return Err(err(format!(
                        "{first} has {m} rows but {what} has {c}: a batch has one row per state in every argument"
                    )));
                }
                _ => {}
            }
        }
    }
    Ok(n.map(|x| x.0))
}

/// Evaluates `f(i, out_row)` for each state of a batch (the GIL released) into an array of
/// shape `[n] + shape` (or `shape` for one state).
fn evaluate<'py>(
    py: Python<'py>,
    count: Option<usize>,
    shape: &[usize],
    f: impl Fn(usize, &mut [f64]) + Send + Sync,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let width: usize = shape.iter().product();
    let n = count.unwrap_or(1);
    let out = py.detach(|| {
        let mut out = vec![0.0; n * width];
        if width == 0 {
            // Still evaluate nothing: an empty output has no row to write.
            return out;
        }
        for (i, row) in out.chunks_exact_mut(width).enumerate() {
            f(i, row);
        }
        out
    });
    let mut dims: Vec<usize> = count.into_iter().collect();
    dims.extend_from_slice(shape);
    let a = ArrayD::from_shape_vec(IxDyn(&dims), out).map_err(|e| err(e.to_string()))?;
    Ok(a.into_pyarray(py))
}

/// The state arguments of an evaluation, read and checked.
struct State<'py> {
    /// `t` as an array, unless it is a number (`t_value`).
    t: Option<PyReadonlyArrayDyn<'py, f64>>,
    t_value: [f64; 1],
    q: Option<PyReadonlyArrayDyn<'py, f64>>,
    u: Option<PyReadonlyArrayDyn<'py, f64>>,
    inputs: Option<PyReadonlyArrayDyn<'py, f64>>,
    extra: Option<PyReadonlyArrayDyn<'py, f64>>,
}

impl PyBound {
    fn m(&self) -> &dyn Model {
        self.model.model.as_ref()
    }

    /// Whether the equations need the coordinates normalized first (unit quaternions,
    /// closed loops assembled), as the command line and the simulator do.
    fn normalizes(&self) -> bool {
        self.m().speeds() != self.m().coordinates()
    }

    /// The inputs argument: absent (zeros), a mapping by name, or an array.
    fn inputs_array<'py>(
        &self,
        py: Python<'py>,
        inputs: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Option<PyReadonlyArrayDyn<'py, f64>>> {
        let Some(obj) = inputs else {
            return Ok(None);
        };
        if obj.is_none() {
            return Ok(None);
        }
        if let Ok(d) = obj.cast::<PyDict>() {
            let names = self.m().inputs();
            let mut v = vec![0.0; names.len()];
            for (k, x) in d.iter() {
                let name: String = k.extract().map_err(|_| err("an input name is a string"))?;
                let Some(i) = names.iter().position(|n| *n == name) else {
                    return Err(err(format!(
                        "unknown input `{name}` of model `{}`; inputs: {}",
                        self.m().name(),
                        known(names)
                    )));
                };
                v[i] = x
                    .extract()
                    .map_err(|_| err(format!("input `{name}`: the value is not a number")))?;
            }
            return Ok(Some(numpy::PyArray1::from_vec(py, v).to_dyn().readonly()));
        }
        array(obj, "inputs").map(Some)
    }

    #[allow(
        clippy::too_many_arguments,
        reason = "each optional part of a state, read in one place"
    )]
    fn state<'py>(
        &self,
        py: Python<'py>,
        t: Option<&Bound<'py, PyAny>>,
        q: Option<&Bound<'py, PyAny>>,
        u: Option<&Bound<'py, PyAny>>,
        inputs: Option<&Bound<'py, PyAny>>,
        extra: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<State<'py>> {
        // A number (the common case) without a round trip through NumPy.
        let (t, t_value) = match t {
            None => (None, 0.0),
            Some(t) => match t.extract::<f64>() {
                Ok(v) => (None, v),
                Err(_) => (Some(array(t, "t")?), 0.0),
            },
        };
        Ok(State {
            t,
            t_value: [t_value],
            q: q.map(|q| array(q, "q")).transpose()?,
            u: u.map(|u| array(u, "u")).transpose()?,
            inputs: self.inputs_array(py, inputs)?,
            extra: extra.map(|x| array(x, "qdd")).transpose()?,
        })
    }
}

/// What an evaluation reads per state: `t`, `q`, `u`, the inputs and `qdd`.
struct Reader<'a> {
    t: Rows<'a>,
    q: Rows<'a>,
    u: Rows<'a>,
    inputs: Rows<'a>,
    extra: Rows<'a>,
    count: Option<usize>,
}

const EMPTY: Rows<'static> = Rows {
    data: &[],
    width: 0,
    count: None,
};

impl PyBound {
    fn reader<'a>(&self, s: &'a State<'_>, zeros: &'a [f64]) -> PyResult<Reader<'a>> {
        let m = self.m();
        let t = match &s.t {
            None => Rows {
                data: &s.t_value,
                width: 1,
                count: None,
            },
            Some(ta) => {
                let data = ta.as_slice().map_err(|e| err(format!("t: {e}")))?;
                match ta.ndim() {
                    0 => Rows {
                        data,
                        width: 1,
                        count: None,
                    },
                    1 if data.len() == 1 => Rows {
                        data,
                        width: 1,
                        count: None,
                    },
                    1 => Rows {
                        data,
                        width: 1,
                        count: Some(data.len()),
                    },
                    _ => return Err(err("t is a number or a 1-D array (one time a state)")),
                }
            }
        };
        let q = match &s.q {
            Some(a) => rows(a, "q", m.coordinates())?,
            None => EMPTY,
        };
        let u = match &s.u {
            Some(a) => rows(a, "u", m.speeds())?,
            None => EMPTY,
        };
        let inputs = match &s.inputs {
            Some(a) => rows(a, "inputs", m.inputs())?,
            None => Rows {
                data: &zeros[..m.inputs().len()],
                width: m.inputs().len(),
                count: None,
            },
        };
        let extra = match &s.extra {
            Some(a) => rows(a, "qdd", m.speeds())?,
            None => EMPTY,
        };
        let count = batch_size(&[
            (&t, "t"),
            (&q, "q"),
            (&u, "u"),
            (&inputs, "inputs"),
            (&extra, "qdd"),
        ])?;
        Ok(Reader {
            t,
            q,
            u,
            inputs,
            extra,
            count,
        })
    }
}

/// Runs `f(bound, t, q, u, inputs, qdd, out)` per state, `q` normalized where the model
/// needs it.
type Eval<'f> =
    dyn Fn(&dyn BoundModel, f64, &[f64], &[f64], &[f64], &[f64], &mut [f64]) + Send + Sync + 'f;

impl PyBound {
    #[allow(
        clippy::too_many_arguments,
        reason = "each optional part of a state, read in one place"
    )]
    fn run<'py>(
        &self,
        py: Python<'py>,
        t: Option<&Bound<'py, PyAny>>,
        q: Option<&Bound<'py, PyAny>>,
        u: Option<&Bound<'py, PyAny>>,
        inputs: Option<&Bound<'py, PyAny>>,
        extra: Option<&Bound<'py, PyAny>>,
        shape: &[usize],
        f: &Eval<'_>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let s = self.state(py, t, q, u, inputs, extra)?;
        let zeros = vec![0.0; self.m().inputs().len()];
        let r = self.reader(&s, &zeros)?;
        let bound = self.bound.as_ref();
        let normalize = self.normalizes() && s.q.is_some();
        evaluate(py, r.count, shape, |i, out| {
            let q = r.q.row(i);
            if normalize {
                let mut qn = q.to_vec();
                bound.normalize(&mut qn);
                f(
                    bound,
                    r.t.row(i)[0],
                    &qn,
                    r.u.row(i),
                    r.inputs.row(i),
                    r.extra.row(i),
                    out,
                );
            } else {
                f(
                    bound,
                    r.t.row(i)[0],
                    q,
                    r.u.row(i),
                    r.inputs.row(i),
                    r.extra.row(i),
                    out,
                );
            }
        })
    }

    fn n(&self) -> usize {
        self.m().speeds().len()
    }
}

#[pymethods]
impl PyBound {
    /// The model.
    #[getter]
    fn model(&self) -> PyModel {
        PyModel {
            model: self.model.model.clone(),
            arg: self.model.arg.clone(),
        }
    }

    /// The bound parameter values by name.
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (n, v) in self.m().parameters().iter().zip(&self.params) {
            d.set_item(*n, *v)?;
        }
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "<kanegen.Bound {} ({} solver)>",
            self.m().name(),
            self.m().solver()
        )
    }

    /// The mass matrix `M(q)`: `(n, n)`, or `(N, n, n)` for a batch.
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.n();
        self.run(
            py,
            None,
            Some(q),
            None,
            None,
            None,
            &[n, n],
            &|b, _, q, _, _, _, out| b.mass_matrix(q, out),
        )
    }

    /// The forcing `f(t, q, u, inputs)` of `M u̇ = f`: `(n,)` or `(N, n)`.
    #[pyo3(signature = (t, q, u, inputs=None))]
    fn forcing<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        inputs: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.n();
        self.run(
            py,
            Some(t),
            Some(q),
            Some(u),
            inputs,
            None,
            &[n],
            &|b, t, q, u, x, _, out| b.forcing(t, q, u, x, out),
        )
    }

    /// The speeds' rates `u̇ = M⁻¹ f` (the coordinate accelerations when the speeds are
    /// the rates): `(n,)` or `(N, n)`.
    #[pyo3(signature = (t, q, u, inputs=None))]
    fn qdd<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        inputs: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.n();
        self.run(
            py,
            Some(t),
            Some(q),
            Some(u),
            inputs,
            None,
            &[n],
            &|b, t, q, u, x, _, out| b.qdd(t, q, u, x, out),
        )
    }

    /// The kinetic energy: a number, or `(N,)` for a batch.
    fn kinetic_energy<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let a = self.run(
            py,
            None,
            Some(q),
            Some(u),
            None,
            None,
            &[],
            &|b, _, q, u, _, _, out| out[0] = b.kinetic_energy(q, u),
        )?;
        scalar_or_array(a)
    }

    /// The potential energy (springs, gravity): a number, or `(N,)` for a batch.
    fn potential_energy<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let a = self.run(
            py,
            None,
            Some(q),
            None,
            None,
            None,
            &[],
            &|b, _, q, _, _, _, out| out[0] = b.potential_energy(q),
        )?;
        scalar_or_array(a)
    }

    /// The named points' positions in ground coordinates: `(points, 3)` or `(N, points, 3)`.
    fn point_positions<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let p = self.m().points().len();
        self.run(
            py,
            None,
            Some(q),
            None,
            None,
            None,
            &[p, 3],
            &|b, _, q, _, _, _, out| {
                let mut v = vec![[0.0; 3]; p];
                b.point_positions(q, &mut v);
                out.copy_from_slice(v.as_flattened());
            },
        )
    }

    /// The named points' velocities in the ground frame: `(points, 3)` or `(N, points, 3)`.
    fn point_velocities<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let p = self.m().points().len();
        self.run(
            py,
            None,
            Some(q),
            Some(u),
            None,
            None,
            &[p, 3],
            &|b, _, q, u, _, _, out| {
                let mut v = vec![[0.0; 3]; p];
                b.point_velocities(q, u, &mut v);
                out.copy_from_slice(v.as_flattened());
            },
        )
    }

    /// The named points' accelerations in the ground frame, given the speeds' rates:
    /// `(points, 3)` or `(N, points, 3)`.
    fn point_accelerations<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let p = self.m().points().len();
        self.run(
            py,
            None,
            Some(q),
            Some(u),
            None,
            Some(qdd),
            &[p, 3],
            &|b, _, q, u, _, a, out| {
                let mut v = vec![[0.0; 3]; p];
                b.point_accelerations(q, u, a, &mut v);
                out.copy_from_slice(v.as_flattened());
            },
        )
    }

    /// The bodies' rotation matrices `R_N←body`: `(bodies, 3, 3)` or `(N, bodies, 3, 3)`.
    fn body_rotations<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nb = self.m().bodies().len();
        self.run(
            py,
            None,
            Some(q),
            None,
            None,
            None,
            &[nb, 3, 3],
            &|b, _, q, _, _, _, out| {
                let mut v = vec![[[0.0; 3]; 3]; nb];
                b.body_rotations(q, &mut v);
                out.copy_from_slice(v.as_flattened().as_flattened());
            },
        )
    }

    /// The bodies' angular velocities in the ground frame: `(bodies, 3)` or `(N, bodies, 3)`.
    fn body_angular_velocities<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nb = self.m().bodies().len();
        self.run(
            py,
            None,
            Some(q),
            Some(u),
            None,
            None,
            &[nb, 3],
            &|b, _, q, u, _, _, out| {
                let mut v = vec![[0.0; 3]; nb];
                b.body_angular_velocities(q, u, &mut v);
                out.copy_from_slice(v.as_flattened());
            },
        )
    }

    /// The kinematic equations: the coordinates' rates `q̇ = N(q) u`: `(n_q,)` or
    /// `(N, n_q)` (`u` itself when the speeds are the rates).
    fn kinematics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nq = self.m().coordinates().len();
        self.run(
            py,
            None,
            Some(q),
            Some(u),
            None,
            None,
            &[nq],
            &|b, _, q, u, _, _, out| b.kinematics(q, u, out),
        )
    }

    /// The coordinates brought back to their constraints (unit quaternions, closed loops
    /// assembled), as every evaluation sees them: `(n_q,)` or `(N, n_q)`.
    fn normalize<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nq = self.m().coordinates().len();
        self.run(
            py,
            None,
            Some(q),
            None,
            None,
            None,
            &[nq],
            &|_, _, q, _, _, _, out| {
                // `run` normalized it already.
                out.copy_from_slice(q)
            },
        )
    }

    /// The dependent speeds of the nonholonomic constraints at a state: `(d,)` or `(N, d)`.
    #[pyo3(signature = (t, q, u))]
    fn dependent_speeds<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let d = self.m().dependent_speeds().len();
        self.run(
            py,
            Some(t),
            Some(q),
            Some(u),
            None,
            None,
            &[d],
            &|b, t, q, u, _, _, out| b.dependent_speeds(t, q, u, out),
        )
    }

    /// The input matrix `∂f/∂inputs`: `(n, inputs)` or `(N, n, inputs)`.
    #[pyo3(signature = (t, q, u, inputs=None))]
    fn input_matrix<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        inputs: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (n, ni) = (self.n(), self.m().inputs().len());
        self.run(
            py,
            Some(t),
            Some(q),
            Some(u),
            inputs,
            None,
            &[n, ni],
            &|b, t, q, u, x, _, out| b.input_matrix(t, q, u, x, out),
        )
    }

    /// The Jacobians of the residual `r = M u̇ − f` at a state: `(K, C)` with
    /// `K = ∂r/∂q` `(n, n_q)` and `C = ∂r/∂u` `(n, n)` (a leading `N` for a batch).
    /// `qdd` defaults to the state's own accelerations (then `M δü + C δu̇ + K δq = 0`
    /// about the motion through it).
    #[pyo3(signature = (t, q, u, qdd=None, inputs=None))]
    fn linearization<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        qdd: Option<&Bound<'py, PyAny>>,
        inputs: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let (n, nq) = (self.n(), self.m().coordinates().len());
        let given = qdd.is_some();
        let both = self.run(
            py,
            Some(t),
            Some(q),
            Some(u),
            inputs,
            qdd,
            &[n * nq + n * n],
            &|b, t, q, u, x, a, out| {
                let (k, c) = out.split_at_mut(n * nq);
                if given {
                    b.linearization(t, q, u, a, x, k, c);
                } else {
                    let mut acc = vec![0.0; n];
                    b.qdd(t, q, u, x, &mut acc);
                    b.linearization(t, q, u, &acc, x, k, c);
                }
            },
        )?;
        let np = py.import("numpy")?;
        let lead: Vec<usize> = both.shape()[..both.ndim() - 1].to_vec();
        let split = np.call_method1("split", (&both, [n * nq], both.ndim() - 1))?;
        let parts: Vec<Bound<'py, PyAny>> = split.extract()?;
        let shape = |tail: [usize; 2]| {
            let mut s = lead.clone();
            s.extend(tail);
            PyTuple::new(py, s)
        };
        let k = parts[0].call_method1("reshape", (shape([n, nq])?,))?;
        let c = parts[1].call_method1("reshape", (shape([n, n])?,))?;
        PyTuple::new(py, [k, c])
    }

    /// A right-hand side `f(t, y)` of `y = [q, u]` for `scipy.integrate.solve_ivp`,
    /// evaluated natively; `inputs` are zero, constant (an array or a mapping by name), or
    /// a Python callable `inputs(t, y)` (called on every evaluation).
    #[pyo3(signature = (inputs=None))]
    fn rhs(&self, py: Python<'_>, inputs: Option<&Bound<'_, PyAny>>) -> PyResult<Rhs> {
        let m = self.m();
        let ni = m.inputs().len();
        let inputs = match inputs {
            None => Inputs::Constant(vec![0.0; ni]),
            Some(x) if x.is_none() => Inputs::Constant(vec![0.0; ni]),
            Some(x) if x.is_callable() && x.cast::<PyDict>().is_err() => {
                Inputs::Callable(x.clone().unbind())
            }
            Some(x) => {
                let a = self
                    .inputs_array(py, Some(x))?
                    .ok_or_else(|| err("inputs"))?;
                let r = rows(&a, "inputs", m.inputs())?;
                if r.count.is_some() {
                    return Err(err(
                        "the inputs of a right-hand side are one row (constant)",
                    ));
                }
                Inputs::Constant(r.data.to_vec())
            }
        };
        Ok(Rhs {
            bound: self.bound.clone(),
            nq: m.coordinates().len(),
            nu: m.speeds().len(),
            ni,
            rates: m.speeds() == m.coordinates(),
            inputs,
            name: m.name().to_owned(),
        })
    }
}

fn scalar_or_array<'py>(a: Bound<'py, PyArrayDyn<f64>>) -> PyResult<Bound<'py, PyAny>> {
    if a.ndim() == 0 {
        a.call_method0("item")
    } else {
        Ok(a.into_any())
    }
}

enum Inputs {
    Constant(Vec<f64>),
    Callable(Py<PyAny>),
}

/// The native right-hand side `f(t, y)` of the first-order equations in `y = [q, u]`:
/// `ẏ = [N(q) u, M⁻¹ f]`. A 1-D `y` gives a 1-D `ẏ`; a 2-D `y` of shape `(n_y, k)` (the
/// columns states, as `solve_ivp(..., vectorized=True)` passes them) gives `(n_y, k)`.
#[pyclass(frozen, module = "kanegen", name = "Rhs")]
struct Rhs {
    bound: Arc<dyn BoundModel>,
    nq: usize,
    nu: usize,
    ni: usize,
    rates: bool,
    inputs: Inputs,
    name: String,
}

impl Rhs {
    /// `ẏ` at one state (`y` of length `n_q + n_u`).
    fn eval_one(&self, t: f64, y: &[f64], x: &[f64], dy: &mut [f64]) {
        let (q, u) = y.split_at(self.nq);
        let (dq, du) = dy.split_at_mut(self.nq);
        if self.rates {
            dq.copy_from_slice(u);
            self.bound.qdd(t, q, u, x, du);
        } else {
            let mut qn = q.to_vec();
            self.bound.normalize(&mut qn);
            self.bound.kinematics(&qn, u, dq);
            self.bound.qdd(t, &qn, u, x, du);
        }
    }

    fn inputs_at(&self, py: Python<'_>, t: f64, y: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        match &self.inputs {
            Inputs::Constant(v) => Ok(v.clone()),
            Inputs::Callable(f) => {
                let r = f.bind(py).call1((t, y))?;
                let a = array(&r, "inputs(t, y)")?;
                let v = a.as_slice().map_err(|e| err(e.to_string()))?.to_vec();
                if v.len() != self.ni {
                    return Err(err(format!(
                        "inputs(t, y) returned {} values but the model has {} inputs",
                        v.len(),
                        self.ni
                    )));
                }
                Ok(v)
            }
        }
    }
}

#[pymethods]
impl Rhs {
    /// `ẏ = f(t, y)`.
    fn __call__<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        y: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let ny = self.nq + self.nu;
        let a = array(y, "y")?;
        let data = a.as_slice().map_err(|e| err(format!("y: {e}")))?;
        let shape = a.shape();
        if shape.first() != Some(&ny) || shape.len() > 2 {
            return Err(err(format!(
                "y has shape {shape:?} but the state of model `{}` is [q, u] of {} + {} = {ny} values (a 2-D y has one state a column)",
                self.name, self.nq, self.nu
            )));
        }
        if shape.len() == 1 {
            let x = self.inputs_at(py, t, y)?;
            let mut dy = vec![0.0; ny];
            self.eval_one(t, data, &x, &mut dy);
            return Ok(numpy::PyArray1::from_vec(py, dy).into_any());
        }
        let k = shape[1];
        let x = match &self.inputs {
            Inputs::Constant(v) => vec![v.clone(); k],
            Inputs::Callable(_) => {
                let cols = y.call_method0("transpose")?;
                (0..k)
                    .map(|j| self.inputs_at(py, t, &cols.get_item(j)?))
                    .collect::<PyResult<Vec<_>>>()?
            }
        };
        let out = py.detach(|| {
            let mut out = vec![0.0; ny * k];
            let (mut col, mut dcol) = (vec![0.0; ny], vec![0.0; ny]);
            for j in 0..k {
                for i in 0..ny {
                    col[i] = data[i * k + j];
                }
                self.eval_one(t, &col, &x[j], &mut dcol);
                for i in 0..ny {
                    out[i * k + j] = dcol[i];
                }
            }
            out
        });
        let a = ArrayD::from_shape_vec(IxDyn(&[ny, k]), out).map_err(|e| err(e.to_string()))?;
        Ok(a.into_pyarray(py).into_any())
    }

    /// The number of coordinates (the first `nq` entries of `y`).
    #[getter]
    fn nq(&self) -> usize {
        self.nq
    }

    /// The number of speeds (the last `nu` entries of `y`).
    #[getter]
    fn nu(&self) -> usize {
        self.nu
    }

    fn __repr__(&self) -> String {
        format!(
            "<kanegen.Rhs of {}: y = [q ({}), u ({})]>",
            self.name, self.nq, self.nu
        )
    }
}

/// Runs a scenario (a file, or a scenario's text with the origin its relative paths and
/// its name come from) with parameter overrides; the result as plain values for the
/// Python layer: `(name, model, solver, columns, units, t, rows, error, summary JSON,
/// counts, tuned)`.
#[pyfunction]
#[pyo3(signature = (path=None, text=None, origin=None, solver=None, overrides=Vec::new()))]
fn simulate_raw<'py>(
    py: Python<'py>,
    path: Option<String>,
    text: Option<String>,
    origin: Option<String>,
    solver: Option<&str>,
    overrides: Vec<(String, f64)>,
) -> PyResult<Bound<'py, PyDict>> {
    use kanegen::analysis::study;
    use kanegen::sim::{report, run};
    let solver = parse_solver(solver)?;
    let done = py.detach(move || -> Result<_, String> {
        let sc = match (path, text) {
            (Some(p), None) => {
                let (st, sc) = study::Study::open(&p, solver)?;
                if overrides.is_empty() {
                    sc
                } else {
                    st.load(&overrides)?
                }
            }
            (None, Some(src)) => {
                let origin = origin.unwrap_or_else(|| "scenario.yaml".to_owned());
                let options = kanegen::sim::scenario::Options {
                    overrides,
                    solver,
                    model: None,
                };
                study::load(&src, &origin, &options).map_err(|e| e.to_string())?
            }
            _ => return Err("give a scenario file or a scenario's text".to_owned()),
        };
        let traj = run::run(&sc, &mut |_| {});
        let summary = report::summary_json(&sc, &run::summarize(&sc, &traj));
        let tuned = sc
            .tuned
            .map(|(i, v)| (sc.model.parameters()[i].to_owned(), v));
        Ok((
            sc.name.clone(),
            sc.model.name().to_owned(),
            sc.model.solver().to_owned(),
            traj,
            summary.to_string(),
            tuned,
        ))
    });
    let (name, model, solver, traj, summary, tuned) = done.map_err(err)?;
    let d = PyDict::new(py);
    d.set_item("scenario", name)?;
    d.set_item("model", model)?;
    d.set_item("solver", solver)?;
    d.set_item("names", &traj.names)?;
    d.set_item("units", &traj.units)?;
    d.set_item("t", numpy::PyArray1::from_slice(py, &traj.t))?;
    let width = traj.names.len();
    let flat: Vec<f64> = traj.rows.iter().flatten().copied().collect();
    let rows = ArrayD::from_shape_vec(IxDyn(&[traj.t.len(), width]), flat)
        .map_err(|e| err(e.to_string()))?;
    d.set_item("rows", rows.into_pyarray(py))?;
    d.set_item("error", traj.error.clone())?;
    d.set_item("summary", summary)?;
    let counts = PyDict::new(py);
    counts.set_item("accepted", traj.counts.accepted)?;
    counts.set_item("rejected", traj.counts.rejected)?;
    counts.set_item("evaluations", traj.counts.evaluations)?;
    d.set_item("counts", counts)?;
    d.set_item("tuned", tuned)?;
    Ok(d)
}

/// The shared setup of `modes` and `tune`, as the command line's options.
#[allow(
    clippy::too_many_arguments,
    reason = "the command line's options, one each"
)]
fn setup(
    at: Vec<String>,
    lock: Option<String>,
    set: Vec<String>,
    inputs: Vec<String>,
    t: f64,
    solver: Option<&str>,
) -> PyResult<kanegen::analysis::commands::Setup> {
    Ok(kanegen::analysis::commands::Setup {
        at,
        lock,
        set,
        inputs,
        t,
        solver: parse_solver(solver)?,
    })
}

/// `kanegen modes --json`: the report's JSON text.
#[pyfunction]
#[pyo3(signature = (model, at=Vec::new(), lock=None, set=Vec::new(), inputs=Vec::new(), t=0.0, solver=None))]
#[allow(
    clippy::too_many_arguments,
    reason = "the command line's options, one each"
)]
fn modes_json(
    py: Python<'_>,
    model: String,
    at: Vec<String>,
    lock: Option<String>,
    set: Vec<String>,
    inputs: Vec<String>,
    t: f64,
    solver: Option<&str>,
) -> PyResult<String> {
    let s = setup(at, lock, set, inputs, t, solver)?;
    py.detach(move || kanegen::analysis::commands::modes_command(&model, &s, false, true))
        .map_err(err)
}

/// `kanegen tune --json`: the report's JSON text.
#[pyfunction]
#[pyo3(signature = (model, param, ratio=None, frequency=None, mode=None, pair=None, range=None, root="largest", at=Vec::new(), lock=None, set=Vec::new(), inputs=Vec::new(), t=0.0, solver=None))]
#[allow(
    clippy::too_many_arguments,
    reason = "the command line's options, one each"
)]
fn tune_json(
    py: Python<'_>,
    model: String,
    param: String,
    ratio: Option<String>,
    frequency: Option<f64>,
    mode: Option<usize>,
    pair: Option<String>,
    range: Option<String>,
    root: &str,
    at: Vec<String>,
    lock: Option<String>,
    set: Vec<String>,
    inputs: Vec<String>,
    t: f64,
    solver: Option<&str>,
) -> PyResult<String> {
    use kanegen::analysis::tune::Root;
    let root = match root {
        "largest" => Root::Largest,
        "smallest" => Root::Smallest,
        other => {
            return Err(err(format!("root `{other}`: give `largest` or `smallest`")));
        }
    };
    let s = setup(at, lock, set, inputs, t, solver)?;
    let args = kanegen::analysis::commands::TuneArgs {
        param,
        ratio,
        frequency,
        mode,
        pair,
        range,
        root,
    };
    py.detach(move || kanegen::analysis::commands::tune_command(&model, &s, &args, true))
        .map_err(err)
}

/// The module `kanegen._native`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("KanegenError", m.py().get_type::<KanegenError>())?;
    m.add_function(wrap_pyfunction!(models, m)?)?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_raw, m)?)?;
    m.add_function(wrap_pyfunction!(modes_json, m)?)?;
    m.add_function(wrap_pyfunction!(tune_json, m)?)?;
    m.add_class::<PyModel>()?;
    m.add_class::<PyBound>()?;
    m.add_class::<Rhs>()?;
    Ok(())
}
