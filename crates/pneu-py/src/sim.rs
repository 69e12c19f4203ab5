//! `simulate`, `run_suite` and the `RunResult` they return.
//!
//! Preset scenarios with preset controllers go through
//! `pneu::runner::run`, the very function behind the `pneu` command, so
//! their records and metrics are identical to the CLI's. Everything else
//! (a Trajectory, samples, a Python callable, a configuration object as
//! controller) runs `pneu::runner::run_loop`, the same loop in the same order (load,
//! reference, measure, controller step, record the truth, rig step) over the
//! same pieces.

use crate::config::{rig_preset, RIG_PRESETS};
use crate::controller::{check_ts, controller_kind, extract_reference, ControllerSpec};
use crate::convert::{to_py, type_error, value_error};
use crate::rig::{extract_rig_config, extract_seed};
use crate::trajectory::{
    extract_load, samples_from_data, scenario_by_name, PyScenario, PyTrajectory, Traj,
};
use diarc::Trajectory;
use numpy::{PyArray1, PyArrayMethods};
use pneu::metrics::Metrics;
use pneu::record::Record;
use pneu::runner::{self, Outcome, RigPreset, RunOptions, RunResult};
use pneu::scenario::{LoadStep, PaperFigures, Scenario, NAMES};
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
    scenario: String,
    controller: String,
    rig: String,
    ts: f64,
    seed: u64,
    settle: f64,
    duration: f64,
    paper: Option<PaperFigures>,
    load: Option<LoadStep>,
}

impl PyRunResult {
    fn from_runner(r: RunResult, rig_label: &str) -> Self {
        Self {
            outcome: r.outcome,
            metrics: r.metrics,
            scenario: r.options.scenario.name.into(),
            controller: r.options.controller.label().into(),
            rig: rig_label.into(),
            ts: r.options.ts,
            seed: r.options.seed,
            settle: r.options.settle,
            duration: r.options.scenario.duration,
            paper: Some(r.options.scenario.paper),
            load: r.options.scenario.load,
            record: r.record,
        }
    }
}

fn col<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

fn pair<'py>(py: Python<'py>, v: &[Vec<f64>; 2]) -> PyResult<Bound<'py, PyAny>> {
    let n = v[0].len().min(v[1].len());
    let mut flat = Vec::with_capacity(2 * n);
    for (a, b) in v[0].iter().zip(v[1].iter()) {
        flat.push(*a);
        flat.push(*b);
    }
    Ok(PyArray1::from_vec(py, flat).reshape([n, 2])?.into_any())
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
    /// True positions, m (n x 2).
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
        let mut flat = Vec::with_capacity(6 * n);
        for k in 0..n {
            for a in th.iter() {
                for c in a.iter() {
                    flat.push(c[k]);
                }
            }
        }
        Ok(PyArray1::from_vec(py, flat).reshape([n, 2, 3])?.into_any())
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

    /// The metrics as a dict mirroring the Rust `Metrics` (and the CLI's
    /// JSON): l2_e, max_e, l2_sigma, max_sigma (mm, over t >= settle_s),
    /// end_of_dwell, load_phase, valve {at_limit_fraction, mean_abs_du,
    /// air_g_per_s}, settle_s. None if the run diverged.
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.metrics)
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
        &self.scenario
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
        self.duration
    }

    /// The load step (dict) or None.
    #[getter]
    fn load_step<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.load)
    }

    /// The paper's figures for a preset scenario (dict), else None.
    #[getter]
    fn paper<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.paper)
    }

    /// This run as one entry of the CLI's JSON document (`runs[i]`).
    fn to_json<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("scenario", &self.scenario)?;
        d.set_item("controller", &self.controller)?;
        d.set_item("rig", &self.rig)?;
        d.set_item("ts", self.ts)?;
        d.set_item("seed", self.seed)?;
        d.set_item("duration_s", self.duration)?;
        d.set_item("outcome", self.outcome(py)?)?;
        d.set_item("metrics", self.metrics(py)?)?;
        d.set_item("paper", self.paper(py)?)?;
        Ok(d)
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

    /// Number of recorded periods.
    fn __len__(&self) -> usize {
        self.record.len()
    }

    fn __repr__(&self) -> String {
        let status = self.outcome.describe();
        match &self.metrics {
            Some(m) => format!(
                "RunResult({} / {} / {}, seed {}, {} periods, {status}: L2[e] {:.3}/{:.3} mm, max|e| {:.3}/{:.3} mm, L2[sigma] {:.3} mm, max|sigma| {:.3} mm)",
                self.scenario, self.controller, self.rig, self.seed, self.record.len(),
                m.l2_e[0], m.l2_e[1], m.max_e[0], m.max_e[1], m.l2_sigma, m.max_sigma
            ),
            None => format!(
                "RunResult({} / {} / {}, seed {}, {} periods, {status})",
                self.scenario,
                self.controller,
                self.rig,
                self.seed,
                self.record.len()
            ),
        }
    }
}

enum RefSpec {
    Scenario(Scenario),
    Traj(Traj),
    Callable(Py<PyAny>),
}

fn extract_ref(obj: &Bound<'_, PyAny>, ts: f64) -> PyResult<RefSpec> {
    if let Ok(s) = obj.extract::<String>() {
        return Ok(RefSpec::Scenario(scenario_by_name(&s)?));
    }
    if let Ok(s) = obj.cast::<PyScenario>() {
        return Ok(RefSpec::Scenario(s.get().inner));
    }
    if let Ok(t) = obj.cast::<PyTrajectory>() {
        return Ok(RefSpec::Traj(t.get().inner.clone()));
    }
    if obj.is_callable() {
        return Ok(RefSpec::Callable(obj.clone().unbind()));
    }
    Ok(RefSpec::Traj(Traj::Samples(Arc::new(samples_from_data(
        obj, ts,
    )?))))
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

/// Run one closed loop in Rust (without the GIL, except to call a Python
/// reference function) and return its `RunResult`.
///
/// * `reference`: a scenario name (see `scenarios()`) or `Scenario`; a
///   `Trajectory`; x_d samples at t = k ts (1-D array, n x 4 array of x,
///   xdot, xddot, xdddot, or a dict of arrays; missing derivatives by
///   finite differences); or a Python callable `f(t) -> (x, xdot, xddot,
///   xdddot)` (called once per period with the GIL taken: slower).
/// * `controller`: "diarc", "diarc-uncoupled", "pid", a `DiarcConfig`, a
///   `PidConfig` or a `Controller` (its configuration, from a fresh state).
/// * `rig`: "paper-like", "ideal", "harsh" or a `RigConfig` (its `ts` is
///   replaced by the run's).
/// * `duration` (s): default the scenario's or the samples' length;
///   required for a Trajectory or a callable.
/// * `ts` (s, in (0, 0.01]): default 1 ms, or the `ts` of a configuration
///   object given as controller; it overrides the configurations' own.
/// * `seed`: sensor-noise seed (default 1, like the CLI).
/// * `settle` (s): the metrics use t >= settle (default 2).
/// * `load`: None (the scenario's load step, if any), False (none), or a
///   load step (axis, force N, start s, end s) / dict.
///
/// A preset scenario with a preset controller runs `pneu::runner::run`,
/// the function behind the `pneu` command: same records, same metrics.
#[pyfunction]
#[pyo3(signature = (reference, controller = None, rig = None, *, duration = None, ts = None, seed = None, settle = 2.0, load = None))]
#[allow(clippy::too_many_arguments)]
pub fn simulate(
    py: Python<'_>,
    reference: &Bound<'_, PyAny>,
    controller: Option<&Bound<'_, PyAny>>,
    rig: Option<&Bound<'_, PyAny>>,
    duration: Option<f64>,
    ts: Option<f64>,
    seed: Option<&Bound<'_, PyAny>>,
    settle: f64,
    load: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyRunResult> {
    let spec = match controller {
        Some(c) if !c.is_none() => ControllerSpec::extract(c)?,
        _ => ControllerSpec::Kind(pneu::runner::ControllerKind::Diarc),
    };
    let ts = check_ts(ts.or(spec.own_ts()).unwrap_or(1e-3))?;
    let (rig_cfg, preset) = match rig {
        Some(r) if !r.is_none() => extract_rig_config(r)?,
        _ => (RigPreset::PaperLike.config(ts), Some(RigPreset::PaperLike)),
    };
    let rig_label = preset.map(|p| p.label()).unwrap_or("custom");
    let seed = match seed {
        Some(s) if !s.is_none() => extract_seed(s)?,
        _ => 1,
    };
    if !(settle >= 0.0 && settle.is_finite()) {
        return Err(value_error(format!(
            "settle must be >= 0 and finite, got {settle}"
        )));
    }
    let refspec = extract_ref(reference, ts)?;
    let load_override: Option<Option<LoadStep>> = match load {
        None => None,
        Some(l) if l.is_none() => None,
        Some(l) if l.is_instance_of::<pyo3::types::PyBool>() => {
            if l.extract::<bool>()? {
                return Err(type_error(
                    "load: True is not a load step (use None, False or (axis, force, start, end))",
                ));
            }
            Some(None)
        }
        Some(l) => Some(Some(extract_load(l)?)),
    };
    let duration = match (&refspec, duration) {
        (_, Some(d)) => positive_finite(d, "duration")?,
        (RefSpec::Scenario(s), None) => s.duration,
        (RefSpec::Traj(t), None) => t
            .sampled_duration()
            .ok_or_else(|| value_error("duration is required for a Trajectory reference"))?,
        (RefSpec::Callable(_), None) => {
            return Err(value_error("duration is required for a callable reference"))
        }
    };
    let n = (duration / ts).round();
    if !(n >= 1.0) || n > MAX_STEPS as f64 {
        return Err(value_error(format!(
            "duration / ts must give between 1 and {MAX_STEPS} periods, got {n}"
        )));
    }
    let n = n as usize;

    // The runner itself, when it can run this.
    let runner_controller = match &spec {
        ControllerSpec::Kind(k) => Some((*k, None)),
        ControllerSpec::Diarc(c) => Some((pneu::runner::ControllerKind::Diarc, Some(**c))),
        _ => None,
    };
    if let (RefSpec::Scenario(sc), Some((kind, diarc_config))) = (&refspec, runner_controller) {
        let mut sc = *sc;
        sc.duration = duration;
        if let Some(l) = load_override {
            sc.load = l;
        }
        let opts = RunOptions {
            scenario: sc,
            controller: kind,
            rig: preset.unwrap_or(RigPreset::PaperLike),
            rig_config: if preset.is_none() {
                Some(rig_cfg)
            } else {
                None
            },
            diarc_config,
            ts,
            seed,
            settle,
        };
        if let Some(c) = opts.rig_config {
            let mut c = c;
            c.ts = ts;
            c.validate()
                .map_err(|e| value_error(format!("RigConfig: {e}")))?;
        }
        let r = py.detach(|| runner::run(&opts));
        if let Outcome::Diverged { reason, .. } = &r.outcome {
            if r.record.is_empty() {
                return Err(value_error(reason.clone()));
            }
        }
        let mut res = PyRunResult::from_runner(r, rig_label);
        res.controller = spec.label();
        return Ok(res);
    }

    // The same loop over anything else.
    let ctrl = spec.build(ts)?;
    let mut cfg = rig_cfg;
    cfg.ts = ts;
    let rig_sim = Rig::new(cfg, seed).map_err(|e| value_error(format!("RigConfig: {e}")))?;
    let (scenario_name, paper, default_load) = match &refspec {
        RefSpec::Scenario(s) => (s.name.to_string(), Some(s.paper), s.load),
        _ => ("custom".to_string(), None, None),
    };
    let load_step = load_override.unwrap_or(default_load);
    let (outcome, record, metrics) = match refspec {
        RefSpec::Scenario(sc) => {
            let traj = sc.reference;
            py.detach(|| {
                runner::run_loop::<std::convert::Infallible>(
                    &mut |_, t| Ok(traj.at(t)),
                    load_step,
                    ctrl,
                    rig_sim,
                    n,
                    ts,
                    settle,
                )
            })
            .unwrap_or_else(|e| match e {})
        }
        RefSpec::Traj(traj) => py
            .detach(|| {
                runner::run_loop::<std::convert::Infallible>(
                    &mut |_, t| Ok(traj.at(t)),
                    load_step,
                    ctrl,
                    rig_sim,
                    n,
                    ts,
                    settle,
                )
            })
            .unwrap_or_else(|e| match e {}),
        RefSpec::Callable(f) => py.detach(|| {
            runner::run_loop::<PyErr>(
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
                load_step,
                ctrl,
                rig_sim,
                n,
                ts,
                settle,
            )
        })?,
    };
    Ok(PyRunResult {
        record,
        outcome,
        metrics,
        scenario: scenario_name,
        controller: spec.label(),
        rig: rig_label.into(),
        ts,
        seed,
        settle,
        duration,
        paper,
        load: load_step,
    })
}

/// Run scenarios x controllers in parallel on all cores (the CLI's suite,
/// `pneu::runner::run_all`, without the GIL) and return the results in
/// scenario-major order. Defaults: every scenario, the three controllers.
#[pyfunction]
#[pyo3(signature = (scenarios = None, controllers = None, rig = "paper-like", *, ts = 1e-3, seed = None, settle = 2.0))]
pub fn run_suite(
    py: Python<'_>,
    scenarios: Option<Vec<String>>,
    controllers: Option<Vec<String>>,
    rig: &str,
    ts: f64,
    seed: Option<&Bound<'_, PyAny>>,
    settle: f64,
) -> PyResult<Vec<PyRunResult>> {
    let ts = check_ts(ts)?;
    if !(settle >= 0.0 && settle.is_finite()) {
        return Err(value_error(format!(
            "settle must be >= 0 and finite, got {settle}"
        )));
    }
    let seed = match seed {
        Some(s) if !s.is_none() => extract_seed(s)?,
        _ => 1,
    };
    let preset = rig_preset(rig)?;
    let names: Vec<String> =
        scenarios.unwrap_or_else(|| NAMES.iter().map(|s| s.to_string()).collect());
    let kinds = match controllers {
        Some(c) => c
            .iter()
            .map(|k| controller_kind(k))
            .collect::<PyResult<Vec<_>>>()?,
        None => pneu::runner::ControllerKind::suite().to_vec(),
    };
    let mut jobs = Vec::new();
    for n in &names {
        let sc = scenario_by_name(n)?;
        for k in &kinds {
            jobs.push(RunOptions {
                scenario: sc,
                controller: *k,
                rig: preset,
                rig_config: None,
                diarc_config: None,
                ts,
                seed,
                settle,
            });
        }
    }
    let results = py.detach(|| runner::run_all(&jobs, |_, _, _| {}));
    Ok(results
        .into_iter()
        .map(|r| PyRunResult::from_runner(r, preset.label()))
        .collect())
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
