//! `simulate`, `run_suite` and the `RunResult` they return.
//!
//! Everything runs the engine's closed loop (`pneu_sim::engine::run`)
//! through the root crate's runner: a scenario (a preset, a `Scenario` with
//! its loads, truth changes, delay and faults, or a reference wrapped in
//! one) with a named controller or a configuration object goes through
//! `pneu::runner::run`, the function behind the `pneu` command, so records
//! and metrics are identical to the CLI's; a Python callable as reference or
//! an existing `Controller` runs `pneu::runner::run_loop`, the same loop.

use crate::config::{rig_preset, RIG_PRESETS};
use crate::controller::{check_ts, controller_kind, extract_reference, ControllerSpec};
use crate::convert::{json_to_py, to_py, type_error, type_name, value_error};
use crate::rig::{extract_rig_config, extract_seed};
use crate::trajectory::{
    extract_load, samples_from_data, scenario_by_name, PyScenario, PyTrajectory, Traj,
};
use numpy::{PyArray1, PyArrayMethods};
use pneu::controllers::ControllerConfig;
use pneu::metrics::Metrics;
use pneu::record::Record;
use pneu::runner::{
    self, ControllerSpec as RunController, Outcome, RigSpec, RunOptions, RunResult,
};
use pneu::scenario::{PaperFigures, Scenario, NAMES};
use pneu_model::Rig;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::sync::Arc;

/// Longest run, periods (the record takes about 250 bytes per period).
const MAX_STEPS: usize = 10_000_000;

/// The result of one closed-loop run: every signal as NumPy arrays (true
/// positions and pressures, one row per controller period; each access
/// returns a fresh copy), the outcome and the metrics.
#[pyclass(module = "pneu._pneu", name = "RunResult", frozen)]
pub struct PyRunResult {
    record: Record,
    outcome: Outcome,
    metrics: Option<Metrics>,
    scenario: Scenario,
    controller: String,
    rig: String,
    axes: usize,
    ts: f64,
    seed: u64,
    settle: f64,
    json: serde_json::Value,
}

impl PyRunResult {
    fn from_runner(r: RunResult) -> Self {
        Self {
            json: pneu::table::run_json(&r),
            outcome: r.outcome,
            metrics: r.metrics,
            controller: r.options.controller.label(),
            rig: r.options.rig.label(),
            axes: r.options.axes,
            ts: r.options.ts,
            seed: r.options.noise_seed(),
            settle: r.options.settle,
            scenario: r.options.scenario,
            record: r.record,
        }
    }
}

fn col<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// Per-axis columns as an n x N array.
fn pair<'py>(py: Python<'py>, v: &[Vec<f64>]) -> PyResult<Bound<'py, PyAny>> {
    let axes = v.len();
    let n = v.iter().map(|c| c.len()).min().unwrap_or(0);
    let mut flat = Vec::with_capacity(axes * n);
    for k in 0..n {
        for c in v {
            flat.push(c[k]);
        }
    }
    Ok(PyArray1::from_vec(py, flat).reshape([n, axes])?.into_any())
}

/// The unit of every signal of a `RunResult` (`RunResult.units`).
pub const UNITS: [(&str, &str); 28] = [
    ("t", "s"),
    ("x_d", "m"),
    ("xdot_d", "m/s"),
    ("x", "m"),
    ("xdot", "m/s"),
    ("pa", "Pa"),
    ("pb", "Pa"),
    ("x_measured", "m"),
    ("xdot_measured", "m/s"),
    ("pa_measured", "Pa"),
    ("pb_measured", "Pa"),
    ("u", "V"),
    ("e", "m"),
    ("sigma", "m"),
    ("theta1", "N s/m, N, N"),
    ("theta1_b", "N s/m"),
    ("theta1_Af", "N"),
    ("theta1_Fn", "N"),
    ("theta2", "Pa/s"),
    ("dc1", "N"),
    ("dc2", "Pa/s"),
    ("load", "N"),
    ("air", "kg"),
    ("fault", ""),
    ("guard_mode", ""),
    ("metrics", "mm"),
    ("ts", "s"),
    ("settle", "s"),
];

/// Version of the pickled state of a `RunResult`.
const STATE_VERSION: u32 = 1;

/// The pickled metadata of a `RunResult` (everything but the record).
#[derive(serde::Serialize, serde::Deserialize)]
struct Meta {
    outcome: Outcome,
    metrics: Option<Metrics>,
    scenario: Scenario,
    controller: String,
    rig: String,
    axes: usize,
    ts: f64,
    seed: u64,
    settle: f64,
    json: serde_json::Value,
}

fn vec_of(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let a = obj
        .cast::<PyArray1<f64>>()
        .map_err(|_| type_error(format!("RunResult state: `{name}` is not a float64 array")))?;
    Ok(a.readonly().as_array().to_vec())
}

fn vecs_of(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<Vec<f64>>> {
    obj.try_iter()?.map(|c| vec_of(&c?, name)).collect()
}

fn cols<'py>(py: Python<'py>, v: &[Vec<f64>]) -> PyResult<Bound<'py, PyList>> {
    PyList::new(py, v.iter().map(|c| col(py, c)))
}

fn state_err(e: impl std::fmt::Display) -> PyErr {
    value_error(format!("RunResult state: {e}"))
}

impl PyRunResult {
    /// The columns of the record (for pickling): 1-D float64 arrays, lists
    /// of them per axis, theta1 a list (axes) of lists (3).
    fn columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = &self.record;
        let d = PyDict::new(py);
        d.set_item("t", col(py, &r.t))?;
        d.set_item("x_d", col(py, &r.x_d))?;
        d.set_item("xdot_d", col(py, &r.xdot_d))?;
        d.set_item("sigma", col(py, &r.sigma))?;
        d.set_item("air", col(py, &r.air))?;
        for (k, v) in [
            ("x", &r.x),
            ("xdot", &r.xdot),
            ("pa", &r.pa),
            ("pb", &r.pb),
            ("x_measured", &r.x_measured),
            ("xdot_measured", &r.xdot_measured),
            ("pa_measured", &r.pa_measured),
            ("pb_measured", &r.pb_measured),
            ("u", &r.u),
            ("e", &r.e),
            ("theta2", &r.theta2),
            ("dc1", &r.dc1),
            ("dc2", &r.dc2),
            ("load", &r.load),
        ] {
            d.set_item(k, cols(py, v)?)?;
        }
        let th = PyList::empty(py);
        for a in &r.theta1 {
            th.append(cols(py, a)?)?;
        }
        d.set_item("theta1", th)?;
        d.set_item("fault", PyArray1::from_slice(py, &r.fault))?;
        d.set_item("guard_mode", PyArray1::from_slice(py, &r.guard_mode))?;
        Ok(d)
    }

    fn record_of(d: &Bound<'_, PyDict>) -> PyResult<Record> {
        let get = |k: &str| -> PyResult<Bound<'_, PyAny>> {
            d.get_item(k)?
                .ok_or_else(|| state_err(format!("no column `{k}`")))
        };
        let one = |k: &str| vec_of(&get(k)?, k);
        let axes = |k: &str| vecs_of(&get(k)?, k);
        let theta1 = get("theta1")?
            .try_iter()?
            .map(|a| {
                let v = vecs_of(&a?, "theta1")?;
                <[Vec<f64>; 3]>::try_from(v)
                    .map_err(|_| state_err("theta1 needs three parameters per axis"))
            })
            .collect::<PyResult<Vec<_>>>()?;
        let fault = get("fault")?
            .cast::<PyArray1<u32>>()
            .map_err(|_| state_err("`fault` is not a uint32 array"))?
            .readonly()
            .as_array()
            .to_vec();
        let guard_mode = get("guard_mode")?
            .cast::<PyArray1<u8>>()
            .map_err(|_| state_err("`guard_mode` is not a uint8 array"))?
            .readonly()
            .as_array()
            .to_vec();
        Ok(Record {
            t: one("t")?,
            x_d: one("x_d")?,
            xdot_d: one("xdot_d")?,
            x: axes("x")?,
            xdot: axes("xdot")?,
            pa: axes("pa")?,
            pb: axes("pb")?,
            x_measured: axes("x_measured")?,
            xdot_measured: axes("xdot_measured")?,
            pa_measured: axes("pa_measured")?,
            pb_measured: axes("pb_measured")?,
            u: axes("u")?,
            e: axes("e")?,
            sigma: one("sigma")?,
            theta1,
            theta2: axes("theta2")?,
            dc1: axes("dc1")?,
            dc2: axes("dc2")?,
            load: axes("load")?,
            air: one("air")?,
            fault,
            guard_mode,
        })
    }

    /// Everything but the record, as CBOR (for pickling; CBOR keeps the
    /// NaN a metric can be, JSON would not).
    fn meta(&self) -> PyResult<Vec<u8>> {
        let m = Meta {
            outcome: self.outcome.clone(),
            metrics: self.metrics.clone(),
            scenario: self.scenario.clone(),
            controller: self.controller.clone(),
            rig: self.rig.clone(),
            axes: self.axes,
            ts: self.ts,
            seed: self.seed,
            settle: self.settle,
            json: self.json.clone(),
        };
        let mut out = Vec::new();
        ciborium::into_writer(&m, &mut out)
            .map_err(|e| value_error(format!("cannot pickle this RunResult: {e}")))?;
        Ok(out)
    }

    fn from_state(state: &Bound<'_, PyAny>) -> PyResult<Self> {
        let d = state.cast::<PyDict>().map_err(|_| {
            type_error(format!(
                "RunResult state: expected a dict, got {}",
                type_name(state)
            ))
        })?;
        let version: u32 = d
            .get_item("version")?
            .ok_or_else(|| state_err("no version"))?
            .extract()?;
        if version != STATE_VERSION {
            return Err(state_err(format!(
                "version {version} (this pneu reads version {STATE_VERSION})"
            )));
        }
        let meta = d.get_item("meta")?.ok_or_else(|| state_err("no meta"))?;
        let meta = meta
            .cast::<pyo3::types::PyBytes>()
            .map_err(|_| state_err("meta is not bytes"))?;
        let m: Meta = ciborium::from_reader(meta.as_bytes()).map_err(state_err)?;
        let columns = d
            .get_item("columns")?
            .ok_or_else(|| state_err("no columns"))?;
        let columns = columns
            .cast::<PyDict>()
            .map_err(|_| state_err("columns is not a dict"))?;
        Ok(Self {
            record: Self::record_of(columns)?,
            outcome: m.outcome,
            metrics: m.metrics,
            scenario: m.scenario,
            controller: m.controller,
            rig: m.rig,
            axes: m.axes,
            ts: m.ts,
            seed: m.seed,
            settle: m.settle,
            json: m.json,
        })
    }

    /// Call `pneu.<module>.<function>(self, *args)` (the Python layer).
    fn delegate<'py>(
        slf: &Bound<'py, Self>,
        module: &str,
        function: &str,
        kwargs: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        slf.py()
            .import(module)?
            .getattr(function)?
            .call((slf,), kwargs)
    }
}

/// Rebuild a pickled `RunResult` (the inverse of `RunResult.__reduce__`).
#[pyfunction]
#[pyo3(name = "_run_result_from_state")]
pub fn run_result_from_state(state: &Bound<'_, PyAny>) -> PyResult<PyRunResult> {
    PyRunResult::from_state(state)
}

/// The file value of a two-axis controller specification's configuration
/// at period `ts` (what `RunResult.config` reads back).
fn spec_json(spec: &ControllerSpec, ts: f64) -> serde_json::Value {
    use crate::controller::AnyController;
    let cfg: ControllerConfig<2> = match spec {
        ControllerSpec::Kind(k) => k.config::<2>(ts),
        ControllerSpec::Diarc(c) => ControllerConfig::Diarc(c.with_ts(ts)),
        ControllerSpec::Pid(c) => ControllerConfig::Pid(diarc::pid::PidConfig { ts, ..**c }),
        ControllerSpec::Extended(c) => {
            ControllerConfig::Extended(Box::new(diarc::extended::ExtendedConfig {
                inner: c.inner.with_ts(ts),
                ..**c
            }))
        }
        ControllerSpec::Existing(c, _) => match c.as_ref() {
            AnyController::Diarc(c, _) => ControllerConfig::Diarc(*c.diarc().config()),
            AnyController::Pid(p) => ControllerConfig::Pid(*p.config()),
            AnyController::Extended(e, _) => ControllerConfig::Extended(Box::new(*e.config())),
        },
    };
    pneu::files::controller_value(&spec.label(), &cfg)
}

#[pymethods]
impl PyRunResult {
    /// Time, s (n).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        col(py, &self.record.t)
    }
    /// Reference position x_d, m (n).
    #[getter]
    fn x_d<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        col(py, &self.record.x_d)
    }
    /// Reference velocity, m/s (n).
    #[getter]
    fn xdot_d<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        col(py, &self.record.xdot_d)
    }
    /// Measured positions (what the controller was given: noise,
    /// quantisation, delay, faults), m (n x N).
    #[getter]
    fn x_measured<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        pair(py, &self.record.x_measured)
    }
    /// Measured velocities, m/s (n x N).
    #[getter]
    fn xdot_measured<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        pair(py, &self.record.xdot_measured)
    }
    /// Measured chamber a pressures, Pa (n x N).
    #[getter]
    fn pa_measured<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        pair(py, &self.record.pa_measured)
    }
    /// Measured chamber b pressures, Pa (n x N).
    #[getter]
    fn pb_measured<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        pair(py, &self.record.pb_measured)
    }
    /// True positions, m (n x N).
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        pair(py, &self.record.x)
    }
    /// True velocities, m/s (n x 2).
    #[getter]
    fn xdot<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        pair(py, &self.record.xdot)
    }
    /// True chamber a pressures, Pa (n x 2).
    #[getter]
    fn pa<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        pair(py, &self.record.pa)
    }
    /// True chamber b pressures, Pa (n x 2).
    #[getter]
    fn pb<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        pair(py, &self.record.pb)
    }
    /// Valve commands, V (n x 2): u[k] was computed from the state at t[k].
    #[getter]
    fn u<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        pair(py, &self.record.u)
    }
    /// Tracking errors e = x - x_d, m (n x 2).
    #[getter]
    fn e<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        pair(py, &self.record.e)
    }
    /// Synchronization error sigma_1 = e_1 - e_2, m (n).
    #[getter]
    fn sigma<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        col(py, &self.record.sigma)
    }
    /// theta1_hat = [b, A_f, -F_L + f_n] per axis (n x 2 x 3; NaN for PID).
    #[getter]
    fn theta1<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let th = &self.record.theta1;
        let n = th
            .iter()
            .flat_map(|a| a.iter())
            .map(|v| v.len())
            .min()
            .unwrap_or(0);
        let mut flat = Vec::with_capacity(3 * th.len() * n);
        for k in 0..n {
            for a in th.iter() {
                for c in a.iter() {
                    flat.push(c[k]);
                }
            }
        }
        Ok(PyArray1::from_vec(py, flat)
            .reshape([n, th.len(), 3])?
            .into_any())
    }
    /// theta2_hat = d_n per axis (n x 2; NaN for PID).
    #[getter]
    fn theta2<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        pair(py, &self.record.theta2)
    }
    /// Fast compensation dc1_hat per axis, N (n x 2; NaN for PID).
    #[getter]
    fn dc1<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        pair(py, &self.record.dc1)
    }
    /// Fast compensation dc2_hat per axis, Pa/s (n x 2; NaN for PID).
    #[getter]
    fn dc2<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        pair(py, &self.record.dc2)
    }
    /// Load force per axis, N (n x 2).
    #[getter]
    fn load<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        pair(py, &self.record.load)
    }
    /// Air taken from the supply so far, kg (n).
    #[getter]
    fn air<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        col(py, &self.record.air)
    }
    /// Controller fault code per period (n): 0 = none, else the DIARC
    /// `Fault::code()` (1 + the variant's index: 1 non-finite measurement,
    /// 2 non-finite reference, 3 non-finite demand, ...; see
    /// `Controller.diagnostics["fault"]` for the name).
    #[getter]
    fn fault<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        PyArray1::from_slice(py, &self.record.fault)
    }

    /// The sensor-fault guard's mode per period (n): 0 normal (or no
    /// guard), 1 degraded, 2 stopping, 3 holding.
    #[getter]
    fn guard_mode<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u8>> {
        PyArray1::from_slice(py, &self.record.guard_mode)
    }

    /// The metrics as a dict mirroring the Rust `Metrics` (and the CLI's
    /// JSON): l2_e, max_e, l2_sigma, max_sigma (mm, over t >= settle_s),
    /// end_of_dwell, load_phase, valve {at_limit_fraction, mean_abs_du,
    /// air_g_per_s}, settle_s. An empty dict if the run diverged (a
    /// diverged run has no numbers; `to_json()["metrics"]` is None then).
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match &self.metrics {
            Some(m) => to_py(py, m),
            None => Ok(PyDict::new(py).into_any()),
        }
    }

    /// {"status": "completed"} or {"status": "diverged", "t": ..., "reason": ...}.
    #[getter]
    fn outcome<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.outcome)
    }

    /// Whether the run completed (did not diverge).
    #[getter]
    fn completed(&self) -> bool {
        self.outcome.completed()
    }

    /// The scenario name ("custom" for other references).
    #[getter]
    fn scenario(&self) -> &str {
        &self.scenario.name
    }

    /// The scenario that ran (with its loads, truth changes, delay, faults).
    #[getter]
    fn scenario_spec(&self) -> PyScenario {
        PyScenario {
            inner: self.scenario.clone(),
        }
    }

    /// Number of axes.
    #[getter]
    fn axes(&self) -> usize {
        self.axes
    }

    /// The controller label.
    #[getter]
    fn controller(&self) -> &str {
        &self.controller
    }

    /// The rig label.
    #[getter]
    fn rig(&self) -> &str {
        &self.rig
    }

    /// Sample period, s.
    #[getter]
    fn ts(&self) -> f64 {
        self.ts
    }

    /// Sensor-noise seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }

    /// Settling window of the metrics, s.
    #[getter]
    fn settle(&self) -> f64 {
        self.settle
    }

    /// Requested run length, s.
    #[getter]
    fn duration(&self) -> f64 {
        self.scenario.duration
    }

    /// The first load step (dict) or None.
    #[getter]
    fn load_step<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.scenario.loads.first())
    }

    /// The paper's figures for a preset scenario (dict), else None.
    #[getter]
    fn paper<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let p = self.scenario.paper;
        if p == PaperFigures::default() {
            return Ok(py.None().into_bound(py));
        }
        to_py(py, &p)
    }

    /// This run as one entry of the CLI's JSON document (`runs[i]`): the
    /// scenario, controller and rig (their full configurations where the
    /// run had them), the outcome and the metrics.
    fn to_json<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.json)
    }

    /// Write every signal as CSV (the CLI's `--csv` format).
    fn to_csv(&self, path: std::path::PathBuf) -> PyResult<()> {
        let f = std::fs::File::create(&path).map_err(|e| {
            pyo3::exceptions::PyOSError::new_err(format!("cannot write {}: {e}", path.display()))
        })?;
        self.record
            .write_csv(std::io::BufWriter::new(f))
            .map_err(|e| {
                pyo3::exceptions::PyOSError::new_err(format!(
                    "cannot write {}: {e}",
                    path.display()
                ))
            })
    }

    /// The unit of every signal (attribute name -> unit: t "s", x "m",
    /// xdot "m/s", pa/pb "Pa", u "V", e/sigma "m", load "N", air "kg",
    /// theta1 per parameter (theta1_b "N s/m", theta1_Af "N", theta1_Fn
    /// "N"), theta2 "Pa/s", ...; "metrics": "mm", the unit of `metrics()`).
    #[getter]
    fn units<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, u) in UNITS {
            d.set_item(k, u)?;
        }
        Ok(d)
    }

    /// The controller configuration that ran: a `DiarcConfig`, `PidConfig`
    /// or `ExtendedConfig` (a copy) for two axes, else its file value (the
    /// dict `to_json()["controller_config"]`); None if unknown.
    #[getter]
    fn config(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        use crate::config::{PyDiarcConfig, PyExtendedConfig, PyPidConfig};
        let v = &self.json["controller_config"];
        if v.is_null() {
            return Ok(py.None());
        }
        if self.axes == 2 {
            if let Ok(RunController::Two(cfg, _)) = pneu::files::controller_from_value(v) {
                return Ok(match *cfg {
                    ControllerConfig::Diarc(c) => Py::new(py, PyDiarcConfig::new(c))?.into_any(),
                    ControllerConfig::Pid(c) => Py::new(py, PyPidConfig::new(c))?.into_any(),
                    ControllerConfig::Extended(c) => {
                        Py::new(py, PyExtendedConfig::new(*c))?.into_any()
                    }
                });
            }
        }
        Ok(json_to_py(py, v)?.unbind())
    }

    /// A pandas DataFrame indexed by t (one column per signal and axis,
    /// units in the names: `x1 [m]`; `df.attrs["units"]`). Needs pandas.
    fn to_pandas<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        Self::delegate(slf, "pneu._frames", "to_pandas", None)
    }

    /// Write `to_pandas()` as a Parquet file (units and metrics as JSON in
    /// its metadata). Needs pandas and pyarrow.
    fn to_parquet<'py>(slf: &Bound<'py, Self>, path: &Bound<'py, PyAny>) -> PyResult<()> {
        slf.py()
            .import("pneu._frames")?
            .getattr("to_parquet")?
            .call1((slf, path))?;
        Ok(())
    }

    /// An xarray Dataset with dimensions time and axis (theta1 also
    /// parameter), units in the variables' attrs. Needs xarray.
    fn to_xarray<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        Self::delegate(slf, "pneu._frames", "to_xarray", None)
    }

    /// python-control's `TimeResponseData`: time t, inputs u (V, one per
    /// axis), outputs x (m, one per axis). Needs the `control` package.
    fn to_control<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        Self::delegate(slf, "pneu._frames", "to_control", None)
    }

    /// The same as `to_control()`.
    fn to_timeresponse<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        Self::delegate(slf, "pneu._frames", "to_control", None)
    }

    /// Plot signals against time (`pneu.plot.signals`): into `ax` (one
    /// matplotlib Axes for every signal, or one Axes per signal), else into
    /// a new figure with one panel per signal. `signals`: names of
    /// attributes (default e and sigma). Returns the figure.
    #[pyo3(signature = (ax = None, signals = None))]
    fn plot<'py>(
        slf: &Bound<'py, Self>,
        ax: Option<&Bound<'py, PyAny>>,
        signals: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let kw = PyDict::new(slf.py());
        kw.set_item("ax", ax)?;
        kw.set_item("signals", signals)?;
        Self::delegate(slf, "pneu.plot", "signals", Some(&kw))
    }

    /// Pickling: the record's columns (NumPy arrays) and the metadata
    /// (JSON); the copy has equal arrays, metrics and labels.
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyDict>,))> {
        let state = PyDict::new(py);
        state.set_item("version", STATE_VERSION)?;
        state.set_item("meta", pyo3::types::PyBytes::new(py, &self.meta()?))?;
        state.set_item("columns", self.columns(py)?)?;
        let f = py.import("pneu._pneu")?.getattr("_run_result_from_state")?;
        Ok((f, (state,)))
    }

    /// Number of recorded periods.
    fn __len__(&self) -> usize {
        self.record.len()
    }

    fn __repr__(&self) -> String {
        let status = self.outcome.describe();
        match &self.metrics {
            Some(m) => {
                let j = |v: &[f64]| {
                    v.iter()
                        .map(|x| format!("{x:.3}"))
                        .collect::<Vec<_>>()
                        .join("/")
                };
                format!(
                    "RunResult({} / {} / {}, seed {}, {} periods, {status}: L2[e] {} mm, max|e| {} mm, L2[sigma] {:.3} mm, max|sigma| {:.3} mm)",
                    self.scenario.name, self.controller, self.rig, self.seed, self.record.len(),
                    j(&m.l2_e), j(&m.max_e), m.l2_sigma, m.max_sigma
                )
            }
            None => format!(
                "RunResult({} / {} / {}, seed {}, {} periods, {status})",
                self.scenario.name,
                self.controller,
                self.rig,
                self.seed,
                self.record.len()
            ),
        }
    }
}

enum RefSpec {
    Scenario(Box<Scenario>),
    Traj(Box<Traj>),
    Callable(Py<PyAny>),
}

fn extract_ref(obj: &Bound<'_, PyAny>, ts: f64) -> PyResult<RefSpec> {
    if let Ok(s) = obj.extract::<String>() {
        return Ok(RefSpec::Scenario(Box::new(scenario_by_name(&s)?)));
    }
    if let Ok(s) = obj.cast::<PyScenario>() {
        return Ok(RefSpec::Scenario(Box::new(s.get().inner.clone())));
    }
    if let Ok(t) = obj.cast::<PyTrajectory>() {
        return Ok(RefSpec::Traj(Box::new(t.get().inner.clone())));
    }
    if obj.is_callable() {
        return Ok(RefSpec::Callable(obj.clone().unbind()));
    }
    Ok(RefSpec::Traj(Box::new(Traj::Samples(Arc::new(
        samples_from_data(obj, ts)?,
    )))))
}

fn positive_finite(v: f64, name: &str) -> PyResult<f64> {
    if v > 0.0 && v.is_finite() {
        Ok(v)
    } else {
        Err(value_error(format!(
            "{name} must be positive and finite, got {v}"
        )))
    }
}

/// The runner's controller for a Python specification (None: an existing
/// controller, which runs as it is).
fn run_controller(spec: &ControllerSpec) -> Option<RunController> {
    let label = spec.label();
    Some(match spec {
        ControllerSpec::Kind(k) => RunController::Kind(*k),
        ControllerSpec::Diarc(c) => {
            RunController::Two(Box::new(ControllerConfig::Diarc(**c)), label)
        }
        ControllerSpec::Pid(c) => RunController::Two(Box::new(ControllerConfig::Pid(**c)), label),
        ControllerSpec::Extended(c) => {
            RunController::Two(Box::new(ControllerConfig::Extended(c.clone())), label)
        }
        ControllerSpec::Existing(..) => return None,
    })
}

fn guard_arg(g: Option<&str>) -> PyResult<pneu::controllers::GuardSetting> {
    use pneu::controllers::GuardSetting;
    match g.map(|s| s.replace('_', "-").to_lowercase()).as_deref() {
        None | Some("off") => Ok(GuardSetting::Off),
        Some("on") => Ok(GuardSetting::On),
        Some("position-only") => Ok(GuardSetting::PositionOnly),
        Some(other) => Err(value_error(format!(
            "guard must be \"off\", \"on\" or \"position-only\", got {other:?}"
        ))),
    }
}

fn axes_arg(axes: usize) -> PyResult<usize> {
    if runner::AXES.contains(&axes) {
        Ok(axes)
    } else {
        Err(value_error(format!("axes must be 2, 3 or 4, got {axes}")))
    }
}

/// What `simulate` was asked to run, checked.
struct Prepared {
    spec: ControllerSpec,
    rig_spec: RigSpec,
    scenario: Scenario,
    callable: Option<Py<PyAny>>,
    axes: usize,
    ts: f64,
    seed: u64,
    settle: f64,
    n: usize,
    guard: pneu::controllers::GuardSetting,
}

impl Prepared {
    /// The runner's options, when the runner can run this (a scenario or
    /// trajectory with a name or a configuration as controller).
    fn options(&self) -> Option<RunOptions> {
        if self.callable.is_some() {
            return None;
        }
        Some(RunOptions {
            scenario: self.scenario.clone(),
            controller: run_controller(&self.spec)?,
            rig: self.rig_spec.clone(),
            axes: self.axes,
            ts: self.ts,
            seed: self.seed,
            settle: self.settle,
            guard: self.guard,
            record: true,
        })
    }
}

#[allow(clippy::too_many_arguments)]
fn prepare(
    reference: &Bound<'_, PyAny>,
    controller: Option<&Bound<'_, PyAny>>,
    rig: Option<&Bound<'_, PyAny>>,
    duration: Option<f64>,
    ts: Option<f64>,
    seed: Option<&Bound<'_, PyAny>>,
    settle: Option<f64>,
    load: Option<&Bound<'_, PyAny>>,
    axes: usize,
    guard: Option<&str>,
) -> PyResult<Prepared> {
    let axes = axes_arg(axes)?;
    let guard = guard_arg(guard)?;
    let spec = match controller {
        Some(c) if !c.is_none() => ControllerSpec::extract(c)?,
        _ => ControllerSpec::Kind(pneu::controllers::ControllerKind::Diarc),
    };
    let ts = check_ts(ts.or(spec.own_ts()).unwrap_or(1e-3))?;
    let rig_spec = match rig {
        Some(r) if !r.is_none() => match extract_rig_config(r)? {
            (_, Some(p)) => RigSpec::Preset(p),
            (c, None) => RigSpec::Two(Box::new(c), "custom".into()),
        },
        _ => RigSpec::Preset(pneu::runner::RigPreset::PaperLike),
    };
    let seed = match seed {
        Some(s) if !s.is_none() => extract_seed(s)?,
        _ => 1,
    };
    let refspec = extract_ref(reference, ts)?;
    let (mut scenario, callable) = match refspec {
        RefSpec::Scenario(s) => (*s, None),
        RefSpec::Traj(t) => {
            let d = match (duration, t.sampled_duration()) {
                (Some(d), _) => d,
                (None, Some(d)) => d,
                (None, None) => {
                    return Err(value_error(
                        "duration is required for a Trajectory reference",
                    ))
                }
            };
            (Scenario::new("custom", *t, d), None)
        }
        RefSpec::Callable(f) => {
            let d = duration
                .ok_or_else(|| value_error("duration is required for a callable reference"))?;
            (Scenario::new("custom", Traj::Constant(0.0), d), Some(f))
        }
    };
    if let Some(d) = duration {
        scenario.duration = positive_finite(d, "duration")?;
    }
    if let Some(s) = settle {
        scenario.settle = s;
    }
    match load {
        None => {}
        Some(l) if l.is_none() => {}
        Some(l) if l.is_instance_of::<pyo3::types::PyBool>() => {
            if l.extract::<bool>()? {
                return Err(type_error(
                    "load: True is not a load step (use None, False or (axis, force, start, end))",
                ));
            }
            scenario.loads.clear();
            scenario.load_phase = None;
        }
        Some(l) => {
            scenario.loads = vec![extract_load(l)?];
            scenario.load_phase = None;
        }
    }
    let n = (scenario.duration / ts).round();
    if !(n >= 1.0) || n > MAX_STEPS as f64 {
        return Err(value_error(format!(
            "duration / ts must give between 1 and {MAX_STEPS} periods, got {n}"
        )));
    }
    let n = n as usize;
    let half = pneu_model::PlantModel::<f64>::paper()
        .cylinder
        .half_stroke();
    if callable.is_none() {
        scenario.validate(axes, half).map_err(value_error)?;
    } else if !(scenario.settle >= 0.0 && scenario.settle < scenario.duration) {
        return Err(value_error(format!(
            "settle must be >= 0 and shorter than the duration ({} s), got {}",
            scenario.duration, scenario.settle
        )));
    }
    let settle = scenario.settle;

    Ok(Prepared {
        spec,
        rig_spec,
        scenario,
        callable,
        axes,
        ts,
        seed,
        settle,
        n,
        guard,
    })
}

/// Run one closed loop in Rust (without the GIL, except to call a Python
/// reference function) and return its `RunResult`.
///
/// * `reference`: a scenario name (see `scenarios()`) or a `Scenario` (with
///   its loads, truth changes, measurement delay and sensor faults); a
///   `Trajectory`; x_d samples at t = k ts (1-D array, n x 4 array of x,
///   xdot, xddot, xdddot, or a dict of arrays; missing derivatives by
///   finite differences); or a Python callable `f(t) -> (x, xdot, xddot,
///   xdddot)` (called once per period with the GIL taken: slower; two axes).
/// * `controller`: a name ("diarc", "diarc-tuned", "diarc-tuned-harsh", "diarc-robust",
///   "diarc-uncoupled", "pid", "diarc-extended"), a `DiarcConfig`, a
///   `PidConfig`, an `ExtendedConfig` or a `Controller` (its configuration,
///   from a fresh state).
/// * `rig`: "paper-like", "ideal", "harsh" or a `RigConfig` (its `ts` is
///   replaced by the run's).
/// * `duration` (s): default the scenario's or the samples' length;
///   required for a Trajectory or a callable.
/// * `ts` (s, in (0, 0.01]): default 1 ms, or the `ts` of a configuration
///   object given as controller; it overrides the configurations' own.
/// * `seed`: sensor-noise seed (default 1, like the CLI; a scenario's own
///   `seed` takes precedence).
/// * `settle` (s): the metrics use t >= settle (default the scenario's, 2 s);
///   it must be shorter than the run.
/// * `load`: None (the scenario's loads), False (none), or a load step
///   (axis, force N, start s, end s) / dict.
/// * `axes`: number of cylinders, 2..4 (presets and names only for 3 and 4).
/// * `guard`: the sensor-fault guard around the controller (`diarc::guard`):
///   "off" (default), "on", or "position-only" (no velocity sensor: the
///   velocity estimated from the position).
#[pyfunction]
#[pyo3(signature = (reference, controller = None, rig = None, *, duration = None, ts = None, seed = None, settle = None, load = None, axes = 2, guard = None))]
#[allow(clippy::too_many_arguments)]
pub fn simulate(
    py: Python<'_>,
    reference: &Bound<'_, PyAny>,
    controller: Option<&Bound<'_, PyAny>>,
    rig: Option<&Bound<'_, PyAny>>,
    duration: Option<f64>,
    ts: Option<f64>,
    seed: Option<&Bound<'_, PyAny>>,
    settle: Option<f64>,
    load: Option<&Bound<'_, PyAny>>,
    axes: usize,
    guard: Option<&str>,
) -> PyResult<PyRunResult> {
    let Prepared {
        spec,
        rig_spec,
        scenario,
        callable,
        axes,
        ts,
        seed,
        settle,
        n,
        guard,
    } = prepare(
        reference, controller, rig, duration, ts, seed, settle, load, axes, guard,
    )?;
    // The runner itself, when it can run this.
    if let (None, Some(controller)) = (&callable, run_controller(&spec)) {
        let opts = RunOptions {
            scenario,
            controller,
            rig: rig_spec,
            axes,
            ts,
            seed,
            settle,
            guard,
            record: true,
        };
        let r = py.detach(|| runner::run(&opts));
        if let Outcome::Diverged { reason, .. } = &r.outcome {
            if r.record.is_empty() {
                return Err(value_error(reason.clone()));
            }
        }
        return Ok(PyRunResult::from_runner(r));
    }

    // The same loop with an existing controller or a Python reference.
    if axes != 2 {
        return Err(value_error(
            "axes: a Python callable reference or an existing Controller runs two axes",
        ));
    }
    let ctrl = match guard.wrap(spec.build(ts)?, ts).map_err(value_error)? {
        Ok(_) => return Err(value_error(
            "guard: a Python callable reference or an existing Controller runs without the guard",
        )),
        Err(c) => c,
    };
    let rig_cfg = rig_spec.config::<2>(ts).map_err(value_error)?;
    let rig_sim = Rig::new(rig_cfg, scenario.seed.unwrap_or(seed))
        .map_err(|e| value_error(format!("RigConfig: {e}")))?;
    let (outcome, record, metrics) = match callable {
        None => {
            let traj = scenario.reference.clone();
            py.detach(|| {
                runner::run_loop::<std::convert::Infallible, 2, _>(
                    &mut |_, t| Ok(diarc::Trajectory::at(&traj, t)),
                    &scenario,
                    ctrl,
                    rig_sim,
                    n,
                    ts,
                    settle,
                    true,
                )
            })
            .unwrap_or_else(|e| match e {})
        }
        Some(f) => py.detach(|| {
            runner::run_loop::<PyErr, 2, _>(
                &mut |k, t| {
                    Python::attach(|py| {
                        if k % 1024 == 1023 {
                            py.check_signals()?;
                        }
                        let r = f.bind(py).call1((t,))?;
                        extract_reference(&r).map_err(|e| {
                            let msg = format!("reference function at t = {t}: {e}");
                            if e.is_instance_of::<pyo3::exceptions::PyTypeError>(py) {
                                type_error(msg)
                            } else {
                                value_error(msg)
                            }
                        })
                    })
                },
                &scenario,
                ctrl,
                rig_sim,
                n,
                ts,
                settle,
                true,
            )
        })?,
    };
    let json = serde_json::json!({
        "scenario": scenario.name,
        "controller": spec.label(),
        "rig": rig_spec.label(),
        "axes": 2,
        "ts": ts,
        "seed": seed,
        "noise_seed": scenario.seed.unwrap_or(seed),
        "settle_s": settle,
        "duration_s": scenario.duration,
        "outcome": outcome,
        "metrics": metrics,
        "paper": scenario.paper,
        "scenario_spec": scenario,
        "controller_config": spec_json(&spec, ts),
        "rig_config": pneu::files::rig_value(&rig_spec, 2, ts),
    });
    Ok(PyRunResult {
        json,
        record,
        outcome,
        metrics,
        controller: spec.label(),
        rig: rig_spec.label(),
        axes: 2,
        ts,
        seed: scenario.seed.unwrap_or(seed),
        settle,
        scenario,
    })
}

/// Run scenarios x controllers in parallel on all cores (the CLI's suite,
/// `pneu::runner::run_all`, without the GIL) and return the results in
/// scenario-major order. Defaults: every scenario, the suite's controllers
/// (diarc, diarc-uncoupled, pid, diarc-tuned, diarc-extended).
/// `progress`: None (default), True (a tqdm bar, or lines on stderr
/// without tqdm) or a callable (done, total) over the runs, called on the
/// calling thread; Ctrl-C raises KeyboardInterrupt.
#[pyfunction]
#[pyo3(signature = (scenarios = None, controllers = None, rig = "paper-like", *, ts = 1e-3, seed = None, settle = None, axes = 2, progress = None))]
#[allow(clippy::too_many_arguments)]
pub fn run_suite<'py>(
    py: Python<'py>,
    scenarios: Option<Vec<Bound<'py, PyAny>>>,
    controllers: Option<Vec<String>>,
    rig: &str,
    ts: f64,
    seed: Option<&Bound<'_, PyAny>>,
    settle: Option<f64>,
    axes: usize,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Vec<PyRunResult>> {
    let ts = check_ts(ts)?;
    let axes = axes_arg(axes)?;
    let seed = match seed {
        Some(s) if !s.is_none() => extract_seed(s)?,
        _ => 1,
    };
    let preset = rig_preset(rig)?;
    let scs: Vec<Scenario> = match scenarios {
        None => Scenario::all(),
        Some(v) => v
            .iter()
            .map(|o| {
                if let Ok(s) = o.cast::<PyScenario>() {
                    Ok(s.get().inner.clone())
                } else {
                    scenario_by_name(&o.extract::<String>()?)
                }
            })
            .collect::<PyResult<_>>()?,
    };
    let kinds = match controllers {
        Some(c) => c
            .iter()
            .map(|k| controller_kind(k))
            .collect::<PyResult<Vec<_>>>()?,
        None => pneu::controllers::ControllerKind::suite().to_vec(),
    };
    let half = pneu_model::PlantModel::<f64>::paper()
        .cylinder
        .half_stroke();
    let mut jobs = Vec::new();
    for sc in &scs {
        let mut sc = sc.clone();
        if let Some(s) = settle {
            sc.settle = s;
        }
        sc.validate(axes, half).map_err(value_error)?;
        for k in &kinds {
            jobs.push(RunOptions {
                rig: RigSpec::Preset(preset),
                axes,
                ts,
                seed,
                ..RunOptions::new(sc.clone(), *k)
            });
        }
    }
    run_batch(py, jobs, progress)
}

/// Run many closed loops in parallel on all cores, without the GIL: `runs`
/// is a list of dicts of `simulate`'s keyword arguments (`reference`
/// required; `controller`, `rig`, `duration`, `ts`, `seed`, `settle`,
/// `load`, `axes`, `guard`), each a scenario or trajectory with a named
/// controller or a configuration object. The results are in the order of
/// `runs` and identical to one `simulate` call each. `progress`: True (tqdm
/// or lines on stderr) or a callable (done, total); Ctrl-C raises
/// KeyboardInterrupt.
#[pyfunction]
#[pyo3(signature = (runs, *, progress = None))]
pub fn simulate_many<'py>(
    py: Python<'py>,
    runs: Vec<Bound<'py, PyDict>>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Vec<PyRunResult>> {
    const KEYS: [&str; 10] = [
        "reference",
        "controller",
        "rig",
        "duration",
        "ts",
        "seed",
        "settle",
        "load",
        "axes",
        "guard",
    ];
    let mut jobs = Vec::with_capacity(runs.len());
    for (i, d) in runs.iter().enumerate() {
        for k in d.keys() {
            let k: String = k.extract()?;
            if !KEYS.contains(&k.as_str()) {
                return Err(type_error(format!(
                    "simulate_many: runs[{i}]: unknown argument `{k}` (one of: {})",
                    KEYS.join(", ")
                )));
            }
        }
        let get = |k: &str| d.get_item(k);
        let reference = get("reference")?
            .ok_or_else(|| value_error(format!("simulate_many: runs[{i}] needs `reference`")))?;
        let float = |k: &str| -> PyResult<Option<f64>> {
            match get(k)? {
                Some(v) if !v.is_none() => Ok(Some(v.extract()?)),
                _ => Ok(None),
            }
        };
        let (controller, rig, seed, load) =
            (get("controller")?, get("rig")?, get("seed")?, get("load")?);
        let axes: usize = match get("axes")? {
            Some(v) if !v.is_none() => v.extract()?,
            _ => 2,
        };
        let guard: Option<String> = match get("guard")? {
            Some(v) if !v.is_none() => Some(v.extract()?),
            _ => None,
        };
        let p = prepare(
            &reference,
            controller.as_ref(),
            rig.as_ref(),
            float("duration")?,
            float("ts")?,
            seed.as_ref(),
            float("settle")?,
            load.as_ref(),
            axes,
            guard.as_deref(),
        )
        .map_err(|e| value_error(format!("simulate_many: runs[{i}]: {e}")))?;
        jobs.push(p.options().ok_or_else(|| {
            value_error(format!(
                "simulate_many: runs[{i}]: a Python callable reference or an existing Controller runs only in simulate()"
            ))
        })?);
    }
    run_batch(py, jobs, progress)
}

/// `runner::run_all` on all cores without the GIL, interruptible, with
/// progress (the batch behind `run_suite` and `simulate_many`).
fn run_batch<'py>(
    py: Python<'py>,
    jobs: Vec<RunOptions>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Vec<PyRunResult>> {
    let mut reporter = crate::analysis::Reporter::new(py, progress, "runs")?;
    let results = crate::analysis::interruptible(py, &mut reporter, move |hooks| {
        runner::run_all(&jobs, |done, total, _| {
            if let Some(p) = &hooks.progress {
                p(done, total);
            }
        })
    })?;
    Ok(results.into_iter().map(PyRunResult::from_runner).collect())
}

/// The scenario preset names, in suite order.
#[pyfunction]
pub fn scenarios() -> Vec<&'static str> {
    NAMES.to_vec()
}

/// The figures the paper published for scenario `name` (mm), as in the
/// CLI's JSON: l2_e, max_e, l2_sigma, max_sigma, end_of_dwell_sigma (None
/// where the paper gives none).
#[pyfunction]
pub fn paper_figures<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
    to_py(py, &scenario_by_name(name)?.paper)
}

/// The names accepted by `controller=` (kinds), `rig=` (presets).
pub fn names<'py>(py: Python<'py>) -> PyResult<(Bound<'py, PyList>, Bound<'py, PyList>)> {
    Ok((
        PyList::new(py, crate::controller::KINDS)?,
        PyList::new(py, RIG_PRESETS)?,
    ))
}

/// Read a controller file (written by `pneu tune --output`, `pneu config`
/// or `save_controller_config`) for two axes: a `DiarcConfig`, `PidConfig`
/// or `ExtendedConfig`, exactly the configuration the CLI's `--config`
/// runs.
#[pyfunction]
pub fn load_controller_config(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Py<PyAny>> {
    use crate::config::{PyDiarcConfig, PyExtendedConfig, PyPidConfig};
    let spec = pneu::files::load_controller(&path).map_err(value_error)?;
    let RunController::Two(cfg, _) = spec else {
        return Err(value_error(format!(
            "{}: the configuration is for {} axes; the Python configuration classes hold two",
            path.display(),
            spec.axes().unwrap_or(0)
        )));
    };
    Ok(match *cfg {
        ControllerConfig::Diarc(c) => Py::new(py, PyDiarcConfig::new(c))?.into_any(),
        ControllerConfig::Pid(c) => Py::new(py, PyPidConfig::new(c))?.into_any(),
        ControllerConfig::Extended(c) => Py::new(py, PyExtendedConfig::new(*c))?.into_any(),
    })
}

/// Write a controller file (JSON, or TOML for `.toml`) from a
/// `DiarcConfig`, `PidConfig`, `ExtendedConfig` or a controller name, that
/// `pneu --config FILE` runs unchanged.
#[pyfunction]
#[pyo3(signature = (config, path, name = None))]
pub fn save_controller_config(
    config: &Bound<'_, PyAny>,
    path: std::path::PathBuf,
    name: Option<String>,
) -> PyResult<()> {
    let spec = ControllerSpec::extract(config)?;
    let label = name.unwrap_or_else(|| spec.label());
    let cfg = match spec {
        ControllerSpec::Kind(k) => k.config::<2>(1e-3),
        ControllerSpec::Diarc(c) => ControllerConfig::Diarc(*c),
        ControllerSpec::Pid(c) => ControllerConfig::Pid(*c),
        ControllerSpec::Extended(c) => ControllerConfig::Extended(c),
        ControllerSpec::Existing(..) => {
            return Err(type_error(
                "save_controller_config: pass the controller's .config, not the Controller",
            ))
        }
    };
    pneu::files::save_controller(&path, &label, &cfg).map_err(value_error)
}
