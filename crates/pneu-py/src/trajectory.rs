//! Reference trajectories and the paper's scenarios.

use crate::convert::{float, float_vec, to_py, type_error, type_name, value_error};
use diarc::trajectory::{MultiSine, Sine, SmoothMove, Trajectory};
use numpy::{PyArray1, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pneu::scenario::{LoadStep, Scenario, NAMES};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::sync::Arc;

pub use pneu::reference::{gradient, MoveParams, Samples, StepsParams, Traj};

fn finite(v: f64, name: &str) -> PyResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(value_error(format!("{name} must be finite, got {v}")))
    }
}

fn sine_from(obj: &Bound<'_, PyAny>) -> PyResult<Sine<f64>> {
    if let Ok(t) = obj.cast::<PyTrajectory>() {
        if let Traj::Sine(s) = t.get().inner {
            return Ok(s);
        }
        return Err(type_error("multisine: every component must be a Trajectory.sine(...) or an (amplitude, frequency_hz[, phase[, offset]]) tuple"));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let get = |k: &str, def: Option<f64>| -> PyResult<f64> {
            match d.get_item(k)? {
                Some(v) => float(&v, format_args!("multisine component {k}")),
                None => def
                    .ok_or_else(|| value_error(format!("multisine: a component dict needs `{k}`"))),
            }
        };
        return Ok(Sine {
            amplitude: get("amplitude", None)?,
            frequency_hz: get("frequency_hz", None)?,
            phase: get("phase", Some(0.0))?,
            offset: get("offset", Some(0.0))?,
        });
    }
    let v = float_vec(obj, "multisine component")?;
    if !(2..=4).contains(&v.len()) {
        return Err(value_error(format!(
            "multisine: a component is (amplitude, frequency_hz[, phase[, offset]]), got {} values",
            v.len()
        )));
    }
    Ok(Sine {
        amplitude: v[0],
        frequency_hz: v[1],
        phase: v.get(2).copied().unwrap_or(0.0),
        offset: v.get(3).copied().unwrap_or(0.0),
    })
}

/// A reference trajectory x_d(t) with analytic derivatives up to the jerk,
/// evaluated in Rust (so `simulate` runs it without the GIL). Calling it,
/// `traj(t)`, gives (x, xdot, xddot, xdddot) for a float `t` and an n x 4
/// array for an array of times.
///
/// Build one with the static methods `sine`, `multisine`, `smooth_move`,
/// `smooth_steps`, `constant`, `samples`; combine with `offset`, `delayed`,
/// `hold_after`.
#[pyclass(module = "pneu._pneu", name = "Trajectory", frozen)]
#[derive(Clone)]
pub struct PyTrajectory {
    /// The Rust trajectory.
    pub inner: Traj,
}

#[pymethods]
impl PyTrajectory {
    /// `offset + amplitude sin(2 pi frequency_hz t + phase)` (m, Hz, rad).
    #[staticmethod]
    #[pyo3(signature = (amplitude, frequency_hz, phase = 0.0, offset = 0.0))]
    fn sine(amplitude: f64, frequency_hz: f64, phase: f64, offset: f64) -> PyResult<Self> {
        let s = Sine {
            amplitude,
            frequency_hz,
            phase,
            offset,
        };
        s.validate()
            .map_err(|e| value_error(format!("Trajectory.sine: {e}")))?;
        Ok(Self {
            inner: Traj::Sine(s),
        })
    }

    /// A sum of up to 8 sines: each a `Trajectory.sine(...)`, an
    /// (amplitude, frequency_hz[, phase[, offset]]) tuple or a dict.
    #[staticmethod]
    fn multisine(components: &Bound<'_, PyAny>) -> PyResult<Self> {
        let mut v = Vec::new();
        for c in components.try_iter()? {
            v.push(sine_from(&c?)?);
        }
        let m =
            MultiSine::new(&v).map_err(|e| value_error(format!("Trajectory.multisine: {e}")))?;
        Ok(Self {
            inner: Traj::MultiSine(m),
        })
    }

    /// A smooth point-to-point move from `start` to `end` (m) starting at
    /// t = 0: half-sine acceleration pulses of peak `a_max` (m/s^2) up to
    /// the cruise speed `v_max` (m/s).
    #[staticmethod]
    fn smooth_move(start: f64, end: f64, v_max: f64, a_max: f64) -> PyResult<Self> {
        let m = SmoothMove::new(start, end, v_max, a_max)
            .map_err(|e| value_error(format!("Trajectory.smooth_move: {e}")))?;
        Ok(Self {
            inner: Traj::SmoothMove(
                m,
                MoveParams {
                    from: start,
                    to: end,
                    v_max,
                    a_max,
                },
            ),
        })
    }

    /// The smooth-step pattern: a move `start -> high`, then moves
    /// alternating `high -> low -> high ...`, each followed by `dwell` s at
    /// rest. Without arguments: the paper's (0 -> 0.1 m, +-0.1 m, 0.3 m/s,
    /// 0.75 pi m/s^2, 2 s).
    #[staticmethod]
    #[pyo3(signature = (start = None, high = None, low = None, v_max = None, a_max = None, dwell = None))]
    fn smooth_steps(
        start: Option<f64>,
        high: Option<f64>,
        low: Option<f64>,
        v_max: Option<f64>,
        a_max: Option<f64>,
        dwell: Option<f64>,
    ) -> PyResult<Self> {
        let p = StepsParams::paper();
        let p = StepsParams {
            start: start.unwrap_or(p.start),
            high: high.unwrap_or(p.high),
            low: low.unwrap_or(p.low),
            v_max: v_max.unwrap_or(p.v_max),
            a_max: a_max.unwrap_or(p.a_max),
            dwell: dwell.unwrap_or(p.dwell),
        };
        Ok(Self {
            inner: Traj::smooth_steps(p).map_err(|e| value_error(format!("Trajectory.{e}")))?,
        })
    }

    /// Standing still at `x` (m).
    #[staticmethod]
    fn constant(x: f64) -> PyResult<Self> {
        Ok(Self {
            inner: Traj::Constant(finite(x, "Trajectory.constant: x")?),
        })
    }

    /// A sampled reference: `x[k]` at t = k ts (and the derivatives if
    /// given; missing ones are computed from the samples by second-order
    /// finite differences, numpy.gradient(edge_order=2), which amplifies
    /// noise: give them if you have them). Between samples the values are
    /// interpolated linearly; after the last sample the reference holds its
    /// last position at rest.
    #[staticmethod]
    #[pyo3(signature = (x, xdot = None, xddot = None, xdddot = None, ts = 1e-3))]
    fn samples(
        x: &Bound<'_, PyAny>,
        xdot: Option<&Bound<'_, PyAny>>,
        xddot: Option<&Bound<'_, PyAny>>,
        xdddot: Option<&Bound<'_, PyAny>>,
        ts: f64,
    ) -> PyResult<Self> {
        let s = samples_from(x, [xdot, xddot, xdddot], ts)?;
        Ok(Self {
            inner: Traj::Samples(Arc::new(s)),
        })
    }

    /// This trajectory shifted by `dx` (m).
    fn offset(&self, dx: f64) -> PyResult<Self> {
        Ok(Self {
            inner: Traj::Offset(Box::new(self.inner.clone()), finite(dx, "offset")?),
        })
    }

    /// This trajectory started `delay` s later, resting at its start before.
    fn delayed(&self, delay: f64) -> PyResult<Self> {
        if !(delay >= 0.0 && delay.is_finite()) {
            return Err(value_error(format!(
                "delay must be >= 0 and finite, got {delay}"
            )));
        }
        Ok(Self {
            inner: Traj::Delayed(Box::new(self.inner.clone()), delay),
        })
    }

    /// This trajectory until `duration` s, then resting where it was.
    fn hold_after(&self, duration: f64) -> PyResult<Self> {
        if !(duration >= 0.0 && duration.is_finite()) {
            return Err(value_error(format!(
                "duration must be >= 0 and finite, got {duration}"
            )));
        }
        Ok(Self {
            inner: Traj::Hold(Box::new(self.inner.clone()), duration),
        })
    }

    /// The reference at `t`: a tuple (x, xdot, xddot, xdddot) for a float,
    /// an n x 4 array for an array of times.
    fn at<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        self.__call__(py, t)
    }

    fn __call__<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        if crate::convert::is_number(t) {
            let r = self.inner.at(float(t, "t")?);
            return Ok(PyTuple::new(py, [r.x, r.xdot, r.xddot, r.xdddot])?.into_any());
        }
        let ts = float_vec(t, "t")?;
        let mut flat = Vec::with_capacity(ts.len() * 4);
        for t in ts.iter() {
            let r = self.inner.at(*t);
            flat.extend_from_slice(&[r.x, r.xdot, r.xddot, r.xdddot]);
        }
        Ok(PyArray1::from_vec(py, flat)
            .reshape([ts.len(), 4])?
            .into_any())
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<Self>()
            .map(|o| o.get().inner == self.inner)
            .unwrap_or(false)
    }

    fn __repr__(&self) -> String {
        format!("Trajectory.{}", self.inner.describe())
    }
}

/// Samples from x and optional derivative arrays.
pub fn samples_from(
    x: &Bound<'_, PyAny>,
    derivs: [Option<&Bound<'_, PyAny>>; 3],
    ts: f64,
) -> PyResult<Samples> {
    let x = float_vec(x, "x")?;
    let names = ["xdot", "xddot", "xdddot"];
    let mut cols: [Option<Vec<f64>>; 3] = [None, None, None];
    for (i, d) in derivs.iter().enumerate() {
        if let Some(o) = d {
            if !o.is_none() {
                cols[i] = Some(float_vec(o, names[i])?);
            }
        }
    }
    Samples::new(ts, x, cols).map_err(value_error)
}

/// Samples from a 1-D array of x_d, an n x 4 array (x, xdot, xddot,
/// xdddot) or a dict of arrays.
pub fn samples_from_data(obj: &Bound<'_, PyAny>, ts: f64) -> PyResult<Samples> {
    if let Ok(d) = obj.cast::<PyDict>() {
        let x = d.get_item("x")?.ok_or_else(|| {
            value_error("reference dict: needs the key `x` (and optionally xdot, xddot, xdddot)")
        })?;
        let a = d.get_item("xdot")?;
        let b = d.get_item("xddot")?;
        let c = d.get_item("xdddot")?;
        return samples_from(&x, [a.as_ref(), b.as_ref(), c.as_ref()], ts);
    }
    let py = obj.py();
    let np = py.import("numpy")?;
    let arr = np
        .call_method1("asarray", (obj, "float64"))
        .map_err(|_| {
            type_error(format!(
                "reference: expected a scenario name, a Scenario, a Trajectory, a callable or an array, got {}",
                type_name(obj)
            ))
        })?;
    let a = arr.cast::<PyUntypedArray>()?;
    match a.ndim() {
        1 => samples_from(&arr, [None, None, None], ts),
        2 if a.shape()[1] == 4 => {
            let n = a.shape()[0];
            let col = |j: usize| -> PyResult<Bound<'_, PyAny>> {
                let s = pyo3::types::PySlice::full(py);
                arr.get_item((s, j))
            };
            let _ = n;
            let (x, b, c, d) = (col(0)?, col(1)?, col(2)?, col(3)?);
            samples_from(&x, [Some(&b), Some(&c), Some(&d)], ts)
        }
        _ => Err(value_error(format!(
            "reference array: expected shape (n,) of x_d samples or (n, 4) of (x, xdot, xddot, xdddot), got {:?}",
            a.shape()
        ))),
    }
}

/// A scenario preset by name.
pub fn scenario_by_name(name: &str) -> PyResult<Scenario> {
    Scenario::preset(name).ok_or_else(|| {
        value_error(format!(
            "unknown scenario `{name}` (known: {})",
            NAMES.join(", ")
        ))
    })
}

/// A scenario: reference, duration, settling window, loads, rig-truth
/// changes, measurement delay, sensor faults, noise seed (the same data as
/// the CLI's scenario files).
///
/// `Scenario("sine-0.25")` is a preset; `Scenario.from_file(path)` reads a JSON
/// or TOML file, `Scenario.from_json(text)` / `from_dict(d)` parse one;
/// `Scenario.build(name, reference, duration, **fields)` builds one from a
/// `Trajectory` (or a preset's name) and the file's fields as keywords.
/// `save(path)`, `to_json()`, `to_dict()` write it back.
#[pyclass(module = "pneu._pneu", name = "Scenario", frozen)]
#[derive(Clone)]
pub struct PyScenario {
    /// The Rust scenario.
    pub inner: Scenario,
}

fn json_error(what: &str, e: impl std::fmt::Display) -> PyErr {
    value_error(format!("{what}: {e}"))
}

#[pymethods]
impl PyScenario {
    /// A preset by name.
    #[new]
    fn py_new(name: &str) -> PyResult<Self> {
        Ok(Self {
            inner: scenario_by_name(name)?,
        })
    }

    /// A scenario from a reference and the file's fields as keywords:
    /// `settle`, `loads` (list of dicts axis/force/start/end), `load_phase`
    /// ([start, end]), `truth` (list of dicts at/axis/field/value), `delay`
    /// (dict position/velocity/pressure/supply, periods), `faults` (list of
    /// dicts axis/channel/kind/start/duration), `seed`, `description`.
    #[staticmethod]
    #[pyo3(signature = (name, reference, duration, **fields))]
    fn build(
        py: Python<'_>,
        name: &str,
        reference: &Bound<'_, PyAny>,
        duration: f64,
        fields: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let traj = if let Ok(t) = reference.cast::<PyTrajectory>() {
            t.get().inner.clone()
        } else if let Ok(n) = reference.extract::<String>() {
            scenario_by_name(&n)?.reference
        } else {
            return Err(type_error(format!(
                "Scenario.build: reference must be a Trajectory or a preset's name, got {}",
                type_name(reference)
            )));
        };
        let base = Scenario::new(name, traj, duration);
        let mut v = serde_json::to_value(&base).map_err(|e| json_error("Scenario", e))?;
        if let Some(f) = fields {
            let extra: serde_json::Value = crate::convert::from_py(py, f.as_any())?;
            if let (Some(obj), Some(add)) = (v.as_object_mut(), extra.as_object()) {
                for (k, x) in add {
                    obj.insert(k.clone(), x.clone());
                }
            }
        }
        let inner: Scenario = serde_json::from_value(v).map_err(|e| json_error("Scenario", e))?;
        Ok(Self { inner })
    }

    /// Read a scenario file (JSON, or TOML for `.toml`).
    #[staticmethod]
    fn from_file(path: std::path::PathBuf) -> PyResult<Self> {
        Ok(Self {
            inner: Scenario::load(&path).map_err(value_error)?,
        })
    }

    /// Parse a scenario from JSON text.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        Ok(Self {
            inner: Scenario::parse(text, false).map_err(|e| json_error("Scenario", e))?,
        })
    }

    /// Parse a scenario from TOML text.
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Self> {
        Ok(Self {
            inner: Scenario::parse(text, true).map_err(|e| json_error("Scenario", e))?,
        })
    }

    /// A scenario from a dict (the file's structure).
    #[staticmethod]
    fn from_dict(py: Python<'_>, d: &Bound<'_, PyAny>) -> PyResult<Self> {
        let v: serde_json::Value = crate::convert::from_py(py, d)?;
        Ok(Self {
            inner: serde_json::from_value(v).map_err(|e| json_error("Scenario", e))?,
        })
    }

    /// Write the scenario file (TOML for `.toml`, else JSON).
    fn save(&self, path: std::path::PathBuf) -> PyResult<()> {
        self.inner.save(&path).map_err(value_error)
    }

    /// The scenario as JSON text.
    fn to_json(&self) -> PyResult<String> {
        self.inner.to_json().map_err(value_error)
    }

    /// The scenario as TOML text.
    fn to_toml(&self) -> PyResult<String> {
        self.inner.to_toml().map_err(value_error)
    }

    /// The scenario as a dict (the file's structure).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.inner)
    }

    /// A copy with fields replaced (the keywords of `build`, plus
    /// `duration`, `name`).
    #[pyo3(signature = (**fields))]
    fn replace(&self, py: Python<'_>, fields: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut v = serde_json::to_value(&self.inner).map_err(|e| json_error("Scenario", e))?;
        if let Some(f) = fields {
            let extra: serde_json::Value = crate::convert::from_py(py, f.as_any())?;
            if let (Some(obj), Some(add)) = (v.as_object_mut(), extra.as_object()) {
                for (k, x) in add {
                    obj.insert(k.clone(), x.clone());
                }
            }
        }
        Ok(Self {
            inner: serde_json::from_value(v).map_err(|e| json_error("Scenario.replace", e))?,
        })
    }

    /// The name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// What it is, in words.
    #[getter]
    fn description(&self) -> String {
        self.inner.description.clone()
    }

    /// Run length, s.
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration
    }

    /// Settling window of the metrics, s.
    #[getter]
    fn settle(&self) -> f64 {
        self.inner.settle
    }

    /// The reference trajectory.
    #[getter]
    fn reference(&self) -> PyTrajectory {
        PyTrajectory {
            inner: self.inner.reference.clone(),
        }
    }

    /// The first load step (dict) or None.
    #[getter]
    fn load<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.inner.loads.first())
    }

    /// Every load (list of dicts).
    #[getter]
    fn loads<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.inner.loads)
    }

    /// The rig-truth changes (list of dicts).
    #[getter]
    fn truth<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.inner.truth)
    }

    /// The measurement delay per signal kind, periods (dict).
    #[getter]
    fn delay<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.inner.delay)
    }

    /// The sensor faults (list of dicts).
    #[getter]
    fn faults<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.inner.faults)
    }

    /// The noise seed the scenario fixes, or None.
    #[getter]
    fn seed(&self) -> Option<u64> {
        self.inner.seed
    }

    /// The paper's figures (dict).
    #[getter]
    fn paper<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.inner.paper)
    }

    /// The load force on each of `axes` axes at `t`, N.
    #[pyo3(signature = (t, axes = 2))]
    fn load_at<'py>(&self, py: Python<'py>, t: f64, axes: usize) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.load_at(t, axes))
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<Self>()
            .map(|o| o.get().inner == self.inner)
            .unwrap_or(false)
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let cls = slf.getattr("from_json")?;
        Ok((cls, (slf.get().to_json()?,)))
    }

    fn __repr__(&self) -> String {
        format!("Scenario('{}')", self.inner.name)
    }
}

/// A load step from a tuple (axis, force, start, end) or a dict.
pub fn extract_load(obj: &Bound<'_, PyAny>) -> PyResult<LoadStep> {
    let (axis, force, start, end) = if let Ok(d) = obj.cast::<PyDict>() {
        let get = |k: &str| -> PyResult<Bound<'_, PyAny>> {
            d.get_item(k)?.ok_or_else(|| {
                value_error(format!(
                    "load: the dict needs axis, force, start, end; `{k}` is missing"
                ))
            })
        };
        (get("axis")?, get("force")?, get("start")?, get("end")?)
    } else {
        let items: Vec<Bound<'_, PyAny>> = obj
            .try_iter()
            .map_err(|_| {
                type_error(format!(
                    "load: expected (axis, force, start, end) or a dict, got {}",
                    type_name(obj)
                ))
            })?
            .collect::<PyResult<_>>()?;
        let [a, b, c, d]: [Bound<'_, PyAny>; 4] = items.try_into().map_err(|v: Vec<_>| {
            value_error(format!(
                "load: expected (axis, force, start, end), got {} values",
                v.len()
            ))
        })?;
        (a, b, c, d)
    };
    let axis: usize = axis
        .extract()
        .map_err(|_| value_error("load: axis must be 0 or 1"))?;
    if axis > 1 {
        return Err(value_error(format!(
            "load: axis must be 0 or 1, got {axis}"
        )));
    }
    let force = float(&force, "load.force")?;
    let start = float(&start, "load.start")?;
    let end = float(&end, "load.end")?;
    if !force.is_finite() || !start.is_finite() || !end.is_finite() || !(end > start) {
        return Err(value_error(
            "load: force, start and end must be finite with end > start",
        ));
    }
    Ok(LoadStep {
        axis,
        force,
        start,
        end,
    })
}
