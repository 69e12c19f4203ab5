//! Reference trajectories and the paper's scenarios.

use crate::convert::{float, float_vec, to_py, type_error, type_name, value_error};
use diarc::trajectory::{
    Constant, Delayed, Hold, MultiSine, Offset, Sine, SmoothMove, SmoothSteps, Trajectory,
};
use diarc::Reference;
use numpy::{PyArray1, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pneu::scenario::{LoadStep, Scenario, ScenarioReference, NAMES};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::sync::Arc;

/// Sampled reference: x_d and its derivatives at t = k ts.
#[derive(Clone, Debug, PartialEq)]
pub struct Samples {
    /// Sample spacing, s.
    pub ts: f64,
    /// x, xdot, xddot, xdddot per sample.
    pub v: [Vec<f64>; 4],
}

impl Samples {
    fn at(&self, t: f64) -> Reference<f64> {
        let n = self.v[0].len();
        let get = |k: usize| Reference {
            x: self.v[0][k],
            xdot: self.v[1][k],
            xddot: self.v[2][k],
            xdddot: self.v[3][k],
        };
        if n == 0 || t.is_nan() {
            return Reference::hold(f64::NAN);
        }
        let pos = t / self.ts;
        if !(pos > 0.0) {
            return get(0);
        }
        let k = pos.round();
        if (pos - k).abs() <= 1e-9 * pos.max(1.0) {
            let k = k as usize;
            return if k < n {
                get(k)
            } else {
                Reference::hold(self.v[0][n - 1])
            };
        }
        let k0 = pos.floor() as usize;
        if k0 + 1 >= n {
            return Reference::hold(self.v[0][n - 1]);
        }
        let w = pos - k0 as f64;
        let lerp = |c: &Vec<f64>| c[k0] + (c[k0 + 1] - c[k0]) * w;
        Reference {
            x: lerp(&self.v[0]),
            xdot: lerp(&self.v[1]),
            xddot: lerp(&self.v[2]),
            xdddot: lerp(&self.v[3]),
        }
    }

    /// Duration covered by the samples, s.
    pub fn duration(&self) -> f64 {
        self.v[0].len() as f64 * self.ts
    }
}

/// Second-order numerical derivative (central inside, one-sided second
/// order at the ends; `numpy.gradient(v, h, edge_order=2)`).
pub fn gradient(v: &[f64], h: f64) -> Vec<f64> {
    let n = v.len();
    match n {
        0 => vec![],
        1 => vec![0.0],
        2 => {
            let d = (v[1] - v[0]) / h;
            vec![d, d]
        }
        _ => {
            let mut d = vec![0.0; n];
            for k in 1..n - 1 {
                d[k] = (v[k + 1] - v[k - 1]) / (2.0 * h);
            }
            d[0] = (-3.0 * v[0] + 4.0 * v[1] - v[2]) / (2.0 * h);
            d[n - 1] = (3.0 * v[n - 1] - 4.0 * v[n - 2] + v[n - 3]) / (2.0 * h);
            d
        }
    }
}

/// Any reference the package can evaluate in Rust.
#[derive(Clone, Debug, PartialEq)]
pub enum Traj {
    /// A scenario's reference.
    Scenario(ScenarioReference),
    /// One sine.
    Sine(Sine<f64>),
    /// A sum of sines.
    MultiSine(MultiSine<f64>),
    /// Smooth steps with dwells.
    SmoothSteps(SmoothSteps<f64>),
    /// One smooth move.
    SmoothMove(SmoothMove<f64>),
    /// A constant position.
    Constant(f64),
    /// Samples.
    Samples(Arc<Samples>),
    /// Shifted in position.
    Offset(Box<Traj>, f64),
    /// Started late.
    Delayed(Box<Traj>, f64),
    /// Held after a time.
    Hold(Box<Traj>, f64),
}

impl Trajectory<f64> for Traj {
    fn at(&self, t: f64) -> Reference<f64> {
        match self {
            Traj::Scenario(s) => s.at(t),
            Traj::Sine(s) => s.at(t),
            Traj::MultiSine(s) => s.at(t),
            Traj::SmoothSteps(s) => s.at(t),
            Traj::SmoothMove(s) => s.at(t),
            Traj::Constant(x) => Constant(*x).at(t),
            Traj::Samples(s) => s.at(t),
            Traj::Offset(inner, o) => Offset {
                inner: inner.as_ref(),
                offset: *o,
            }
            .at(t),
            Traj::Delayed(inner, d) => Delayed {
                inner: inner.as_ref(),
                delay: *d,
            }
            .at(t),
            Traj::Hold(inner, d) => Hold {
                inner: inner.as_ref(),
                duration: *d,
            }
            .at(t),
        }
    }
}

impl Traj {
    fn describe(&self) -> String {
        match self {
            Traj::Scenario(ScenarioReference::Sine(s)) | Traj::Sine(s) => format!(
                "sine(amplitude={:?}, frequency_hz={:?}, phase={:?}, offset={:?})",
                s.amplitude, s.frequency_hz, s.phase, s.offset
            ),
            Traj::Scenario(ScenarioReference::MultiSine(m)) | Traj::MultiSine(m) => {
                format!("multisine({} components)", m.components().len())
            }
            Traj::Scenario(ScenarioReference::SmoothSteps(_)) | Traj::SmoothSteps(_) => {
                "smooth_steps(...)".into()
            }
            Traj::SmoothMove(m) => format!(
                "smooth_move(start={:?}, end={:?}, duration={:?})",
                m.from(),
                m.to(),
                m.duration()
            ),
            Traj::Constant(x) => format!("constant({x:?})"),
            Traj::Samples(s) => format!("samples(n={}, ts={:?})", s.v[0].len(), s.ts),
            Traj::Offset(i, o) => format!("{}.offset({o:?})", i.describe()),
            Traj::Delayed(i, d) => format!("{}.delayed({d:?})", i.describe()),
            Traj::Hold(i, d) => format!("{}.hold_after({d:?})", i.describe()),
        }
    }

    /// The natural length of a sampled reference.
    pub fn sampled_duration(&self) -> Option<f64> {
        match self {
            Traj::Samples(s) => Some(s.duration()),
            Traj::Offset(i, _) => i.sampled_duration(),
            _ => None,
        }
    }
}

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
                Some(v) => float(&v, &format!("multisine component {k}")),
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
            inner: Traj::SmoothMove(m),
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
        if [start, high, low, v_max, a_max, dwell]
            .iter()
            .all(|v| v.is_none())
        {
            return Ok(Self {
                inner: Traj::SmoothSteps(SmoothSteps::spec()),
            });
        }
        let s = SmoothSteps::new(
            start.unwrap_or(0.0),
            high.unwrap_or(0.1),
            low.unwrap_or(-0.1),
            v_max.unwrap_or(0.3),
            a_max.unwrap_or(0.75 * std::f64::consts::PI),
            dwell.unwrap_or(2.0),
        )
        .map_err(|e| value_error(format!("Trajectory.smooth_steps: {e}")))?;
        Ok(Self {
            inner: Traj::SmoothSteps(s),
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
    if !(ts > 0.0 && ts.is_finite()) {
        return Err(value_error(format!(
            "ts must be positive and finite, got {ts}"
        )));
    }
    let x = float_vec(x, "x")?;
    if x.is_empty() {
        return Err(value_error("x: the reference needs at least one sample"));
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(value_error(format!("x: sample {i} is not finite")));
    }
    let names = ["xdot", "xddot", "xdddot"];
    let mut cols: [Vec<f64>; 4] = [x, vec![], vec![], vec![]];
    for (i, d) in derivs.iter().enumerate() {
        cols[i + 1] = match d {
            Some(o) if !o.is_none() => {
                let v = float_vec(o, names[i])?;
                if v.len() != cols[0].len() {
                    return Err(value_error(format!(
                        "{}: expected {} samples (as many as x), got {}",
                        names[i],
                        cols[0].len(),
                        v.len()
                    )));
                }
                if let Some(k) = v.iter().position(|v| !v.is_finite()) {
                    return Err(value_error(format!(
                        "{}: sample {k} is not finite",
                        names[i]
                    )));
                }
                v
            }
            _ => gradient(&cols[i], ts),
        };
    }
    Ok(Samples { ts, v: cols })
}

/// A reference from array-like data: a 1-D array (x_d samples), an n x 4
/// array (x, xdot, xddot, xdddot per row) or a dict of arrays with the keys
/// x and optionally xdot, xddot, xdddot.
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

/// One of the paper's experiments: reference, duration, load step and the
/// figures the paper published. `Scenario(name)`; see `pneu.scenarios()`.
#[pyclass(module = "pneu._pneu", name = "Scenario", frozen)]
#[derive(Clone, Copy)]
pub struct PyScenario {
    /// The Rust scenario.
    pub inner: Scenario,
}

#[pymethods]
impl PyScenario {
    #[new]
    fn py_new(name: &str) -> PyResult<Self> {
        Ok(Self {
            inner: scenario_by_name(name)?,
        })
    }

    /// Preset name.
    #[getter]
    fn name(&self) -> &'static str {
        self.inner.name
    }

    /// The reference in words.
    #[getter]
    fn description(&self) -> &'static str {
        self.inner.description
    }

    /// Run length, s.
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration
    }

    /// The reference as a Trajectory (callable: `sc.reference(t)`).
    #[getter]
    fn reference(&self) -> PyTrajectory {
        PyTrajectory {
            inner: Traj::Scenario(self.inner.reference),
        }
    }

    /// The load step as a dict (axis, force N, start s, end s), or None.
    #[getter]
    fn load<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.inner.load)
    }

    /// The paper's published figures (mm), as in the CLI's JSON.
    #[getter]
    fn paper<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.inner.paper)
    }

    /// The load force on each axis at time `t` (N).
    fn load_at<'py>(&self, py: Python<'py>, t: f64) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.load_at(t))
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<Self>()
            .map(|o| o.get().inner == self.inner)
            .unwrap_or(false)
    }

    fn __getnewargs__(&self) -> (&'static str,) {
        (self.inner.name,)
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
