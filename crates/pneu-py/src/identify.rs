//! `pneu.identify`: the plumbing check and the identification of
//! `pneu::identify`, on the simulated rig (GIL released) or on any rig
//! through a pair of Python callbacks `measure()` / `apply(u)`.

use crate::config::PyRigConfig;
use crate::convert::{to_py, type_error, value_error};
use crate::rig::{extract_measurement, extract_rig_config, extract_seed};
use nalgebra::SVector;
use numpy::PyArray1;
use pneu::axis_io::{AxisIo, IoError};
use pneu::identify::{
    identify as run_identify, identify_simulated, report_json, report_table, AxisIdentified,
    Estimate, IdentifiedRig, IdentifyError, IdentifyOptions,
};
use pneu_model::{Measurement, RigConfig};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

pyo3::create_exception!(
    _pneu,
    PlumbingError,
    PyRuntimeError,
    "The plumbing check found a fault (swapped tubes, inverted valve or position sensor, dead sensor, no motion): the rig is refused. The message names the axis (1-based) and the fault; args are (message, axis (0-based), fault name)."
);

/// One identified value with its uncertainty (one standard error).
#[pyclass(module = "pneu._pneu", name = "Estimate", frozen)]
#[derive(Clone, Copy)]
pub struct PyEstimate {
    inner: Estimate,
}

#[pymethods]
impl PyEstimate {
    /// The estimate.
    #[getter]
    fn value(&self) -> f64 {
        self.inner.value
    }
    /// Its standard error (same unit).
    #[getter]
    fn sigma(&self) -> f64 {
        self.inner.sigma
    }
    fn __float__(&self) -> f64 {
        self.inner.value
    }
    fn __repr__(&self) -> String {
        format!(
            "Estimate({:.6} +- {:.6})",
            self.inner.value, self.inner.sigma
        )
    }
}

fn est(e: Estimate) -> PyEstimate {
    PyEstimate { inner: e }
}

/// What was identified on one axis (every value an `Estimate`).
#[pyclass(module = "pneu._pneu", name = "AxisIdentification", frozen)]
pub struct PyAxisIdentification {
    inner: AxisIdentified,
}

#[pymethods]
impl PyAxisIdentification {
    /// Spool natural frequency, Hz.
    #[getter]
    fn valve_frequency(&self) -> PyEstimate {
        est(self.inner.valve_frequency)
    }
    /// Spool damping ratio.
    #[getter]
    fn valve_damping(&self) -> PyEstimate {
        est(self.inner.valve_damping)
    }
    /// Flow gain relative to the nominal valve table.
    #[getter]
    fn valve_gain(&self) -> PyEstimate {
        est(self.inner.valve_gain)
    }
    /// Command of zero flow, V.
    #[getter]
    fn valve_null(&self) -> PyEstimate {
        est(self.inner.valve_null)
    }
    /// Dead time, whole periods beyond the sample-and-hold's one.
    #[getter]
    fn dead_time(&self) -> usize {
        self.inner.dead_time
    }
    /// Residual of the second-best dead time over the best's.
    #[getter]
    fn dead_time_contrast(&self) -> f64 {
        self.inner.dead_time_contrast
    }
    /// (second-best residual - best) / noise variance of the fit.
    #[getter]
    fn dead_time_chi2(&self) -> f64 {
        self.inner.dead_time_chi2
    }
    /// Moving mass including payload, kg.
    #[getter]
    fn mass(&self) -> PyEstimate {
        est(self.inner.mass)
    }
    /// Viscous friction, N s/m.
    #[getter]
    fn viscous(&self) -> PyEstimate {
        est(self.inner.viscous)
    }
    /// Coulomb friction, N.
    #[getter]
    fn coulomb(&self) -> PyEstimate {
        est(self.inner.coulomb)
    }
    /// Static (breakaway) friction, N.
    #[getter]
    fn stiction(&self) -> PyEstimate {
        est(self.inner.stiction)
    }
    /// Constant load, N (positive towards +x).
    #[getter]
    fn load(&self) -> PyEstimate {
        est(self.inner.load)
    }
    /// Periods of this axis' experiment.
    #[getter]
    fn periods(&self) -> usize {
        self.inner.periods
    }
    fn __repr__(&self) -> String {
        let a = &self.inner;
        format!(
            "AxisIdentification(valve_frequency={:.1} Hz, dead_time={}, mass={:.3} kg, coulomb={:.1} N, stiction={:.1} N)",
            a.valve_frequency.value, a.dead_time, a.mass.value, a.coulomb.value, a.stiction.value
        )
    }
}

/// The result of `pneu.identify`.
#[pyclass(module = "pneu._pneu", name = "IdentifyResult", frozen)]
pub struct PyIdentifyResult {
    inner: IdentifiedRig,
    datasheet: RigConfig<f64, 2>,
    truth: Option<(RigConfig<f64, 2>, usize)>,
}

impl PyIdentifyResult {
    /// The identification `inner` of a rig with datasheet `datasheet` (and
    /// the simulated rig's truth and delay, if simulated).
    pub(crate) fn new(
        inner: IdentifiedRig,
        datasheet: RigConfig<f64, 2>,
        truth: Option<(RigConfig<f64, 2>, usize)>,
    ) -> Self {
        Self {
            inner,
            datasheet,
            truth,
        }
    }

    /// The identification.
    pub(crate) fn inner(&self) -> &IdentifiedRig {
        &self.inner
    }
}

#[pymethods]
impl PyIdentifyResult {
    /// Per axis.
    #[getter]
    fn axes(&self) -> Vec<PyAxisIdentification> {
        self.inner
            .axes
            .iter()
            .map(|a| PyAxisIdentification { inner: *a })
            .collect()
    }
    /// Supply pressure, Pa absolute.
    #[getter]
    fn supply_pressure(&self) -> PyEstimate {
        est(self.inner.supply_pressure)
    }
    /// "sensor" or "chambers".
    #[getter]
    fn supply_source(&self) -> &'static str {
        match self.inner.supply_source {
            pneu::identify::SupplySource::Sensor => "sensor",
            pneu::identify::SupplySource::Chambers => "chambers",
        }
    }
    /// The largest dead time of the axes, periods.
    #[getter]
    fn dead_time(&self) -> usize {
        self.inner.dead_time()
    }
    /// Periods of the whole run (plumbing check included).
    #[getter]
    fn periods(&self) -> usize {
        self.inner.periods
    }
    /// The plumbing check (dict: axes, periods).
    #[getter]
    fn plumbing<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.inner.plumbing)
    }
    /// The simulated rig's truth (None on a rig driven by callbacks).
    #[getter]
    fn truth(&self) -> Option<PyRigConfig> {
        self.truth.map(|(c, _)| PyRigConfig::new(c))
    }
    /// The identified rig as a `RigConfig` (the datasheet's geometry, gas,
    /// valve table and sensors; the dead time is `dead_time`).
    fn to_rig_config(&self) -> PyResult<PyRigConfig> {
        self.inner
            .to_rig_config(&self.datasheet)
            .map(PyRigConfig::new)
            .map_err(value_error)
    }
    /// Everything as plain Python values: the JSON document of
    /// `pneu identify --json` (schema pneu.identify/1).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let t = self.truth.as_ref().map(|(c, d)| (c, *d));
        to_py(py, &report_json(&self.inner, &self.datasheet, t))
    }
    /// The text table of `pneu identify`.
    fn table(&self) -> String {
        let t = self.truth.as_ref().map(|(c, d)| (c, *d));
        report_table(&self.inner, t)
    }
    fn __repr__(&self) -> String {
        format!(
            "IdentifyResult(axes={}, supply_pressure={:.0} Pa, dead_time={}, periods={})",
            self.inner.axes.len(),
            self.inner.supply_pressure.value,
            self.inner.dead_time(),
            self.inner.periods
        )
    }
}

/// A rig driven by Python callbacks.
pub(crate) struct CallbackIo<'py> {
    py: Python<'py>,
    measure: Bound<'py, PyAny>,
    apply: Bound<'py, PyAny>,
    ts: f64,
    error: Option<PyErr>,
}

impl<'py> CallbackIo<'py> {
    /// The rig behind `measure()` / `apply(u)` at period `ts`.
    pub(crate) fn new(
        py: Python<'py>,
        measure: &Bound<'py, PyAny>,
        apply: &Bound<'py, PyAny>,
        ts: f64,
    ) -> Self {
        Self {
            py,
            measure: measure.clone(),
            apply: apply.clone(),
            ts,
            error: None,
        }
    }

    /// The first Python exception a callback raised (or Ctrl-C), if any.
    pub(crate) fn take_error(&mut self) -> Option<PyErr> {
        self.error.take()
    }

    fn fail(&mut self, e: PyErr) -> IoError {
        let msg = e.to_string();
        self.error.get_or_insert(e);
        IoError(msg)
    }
}

impl AxisIo<2> for CallbackIo<'_> {
    fn measure(&mut self) -> Result<Measurement<f64, 2>, IoError> {
        if let Err(e) = self.py.check_signals() {
            return Err(self.fail(e));
        }
        let r = self
            .measure
            .call0()
            .and_then(|m| extract_measurement(&m, f64::NAN));
        r.map_err(|e| self.fail(e))
    }
    fn apply(&mut self, u: &SVector<f64, 2>) -> Result<(), IoError> {
        let arr = PyArray1::from_slice(self.py, u.as_slice());
        match self.apply.call1((arr,)) {
            Ok(_) => Ok(()),
            Err(e) => Err(self.fail(e)),
        }
    }
    fn ts(&self) -> f64 {
        self.ts
    }
}

pub(crate) fn to_py_err(e: IdentifyError) -> PyErr {
    match &e {
        IdentifyError::Plumbing { axis, fault } => {
            PlumbingError::new_err((e.to_string(), *axis, fault.name()))
        }
        IdentifyError::Options(_) => value_error(e.to_string()),
        _ => PyRuntimeError::new_err(e.to_string()),
    }
}

/// Identify a rig (`pneu::identify`): a plumbing check (< 1 s per axis;
/// `PlumbingError` naming the axis and fault on a miswired rig), then per
/// axis a < 10 s experiment inside a +-`window` m stroke window that
/// identifies valve natural frequency and damping, dead time, valve null
/// and gain, moving mass, viscous, Coulomb and static friction and the
/// supply pressure, each with one standard error.
///
/// * Simulated (default): `rig` (a preset name or a `RigConfig`, default
///   "paper-like") is simulated with noise seed `seed`, measurement delay
///   `delay` periods and, unless `supply_sensor=False`, a supply sensor.
///   GIL released.
/// * A real rig: `measure` (returns a `Measurement`, a dict or an object
///   with x, xdot, pa, pb and optionally p_supply, SI units, absolute
///   pressures) and `apply` (takes the two valve commands in V as a NumPy
///   array) are called once each per period; `rig` is then the datasheet
///   (geometry, gas, valve table, period; its per-axis values are not
///   used). An exception in a callback (or Ctrl-C) stops the run and is
///   re-raised.
#[pyfunction]
#[pyo3(signature = (rig = None, seed = None, *, delay = 0, supply_sensor = true, measure = None, apply = None, window = 0.05, max_offset = 1.5))]
#[allow(clippy::too_many_arguments)]
pub fn identify(
    py: Python<'_>,
    rig: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
    delay: usize,
    supply_sensor: bool,
    measure: Option<&Bound<'_, PyAny>>,
    apply: Option<&Bound<'_, PyAny>>,
    window: f64,
    max_offset: f64,
) -> PyResult<PyIdentifyResult> {
    let rig = RigArgs {
        rig,
        seed,
        delay,
        supply_sensor,
        measure,
        apply,
    };
    let options = IdentifyOptions {
        window,
        max_offset,
        ..IdentifyOptions::default()
    };
    identify_rig(py, &rig, &options)
}

/// The arguments of `pneu.identify` (and `pneu.commission`) that say which
/// rig is identified: the simulated one or one driven by callbacks.
pub(crate) struct RigArgs<'a, 'py> {
    pub rig: Option<&'a Bound<'py, PyAny>>,
    pub seed: Option<&'a Bound<'py, PyAny>>,
    pub delay: usize,
    pub supply_sensor: bool,
    pub measure: Option<&'a Bound<'py, PyAny>>,
    pub apply: Option<&'a Bound<'py, PyAny>>,
}

/// Which rig `pneu.identify` (or `pneu.commission`) identifies, checked.
pub(crate) enum RigSource<'py> {
    /// A rig driven by `measure()` / `apply(u)`; `datasheet` is its
    /// datasheet.
    Callbacks {
        datasheet: RigConfig<f64, 2>,
        measure: Bound<'py, PyAny>,
        apply: Bound<'py, PyAny>,
    },
    /// The simulated rig `truth` (sensor-noise seed, measurement delay,
    /// supply sensor).
    Simulated {
        truth: RigConfig<f64, 2>,
        seed: u64,
        delay: usize,
        supply_sensor: bool,
    },
}

/// The rig `args` names (errors name the argument).
pub(crate) fn rig_source<'py>(args: &RigArgs<'_, 'py>) -> PyResult<RigSource<'py>> {
    let cfg = match args.rig {
        Some(r) if !r.is_none() => extract_rig_config(r)?.0,
        _ => RigConfig::paper_like(),
    };
    let seed = args.seed.filter(|s| !s.is_none());
    match (args.measure, args.apply) {
        (Some(m), Some(a)) => {
            if !m.is_callable() || !a.is_callable() {
                return Err(type_error("measure, apply: expected two callables"));
            }
            if seed.is_some() {
                return Err(value_error(
                    "seed: only for the simulated rig (not with measure/apply)",
                ));
            }
            Ok(RigSource::Callbacks {
                datasheet: cfg,
                measure: m.clone(),
                apply: a.clone(),
            })
        }
        (None, None) => {
            if cfg.axes.iter().any(|t| !t.spool_dynamics) {
                return Err(value_error(
                    "rig: a rig without spool dynamics (the ideal rig) has no valve to identify",
                ));
            }
            Ok(RigSource::Simulated {
                truth: cfg,
                seed: seed.map(extract_seed).transpose()?.unwrap_or(1),
                delay: args.delay,
                supply_sensor: args.supply_sensor,
            })
        }
        _ => Err(type_error(
            "measure, apply: give both callbacks (a real rig) or neither (the simulated rig)",
        )),
    }
}

/// Identify a rig driven by callbacks on this thread (an exception of a
/// callback, or Ctrl-C, stops the run and is raised).
pub(crate) fn identify_callbacks(
    py: Python<'_>,
    datasheet: RigConfig<f64, 2>,
    measure: &Bound<'_, PyAny>,
    apply: &Bound<'_, PyAny>,
    options: &IdentifyOptions,
) -> PyResult<PyIdentifyResult> {
    let mut io = CallbackIo::new(py, measure, apply, datasheet.ts);
    let r = run_identify(&mut io, &datasheet, options);
    if let Some(e) = io.take_error() {
        return Err(e);
    }
    Ok(PyIdentifyResult::new(
        r.map_err(to_py_err)?,
        datasheet,
        None,
    ))
}

/// Identify the rig `args` names with `options` (see [`identify`]).
pub(crate) fn identify_rig(
    py: Python<'_>,
    args: &RigArgs<'_, '_>,
    options: &IdentifyOptions,
) -> PyResult<PyIdentifyResult> {
    match rig_source(args)? {
        RigSource::Callbacks {
            datasheet,
            measure,
            apply,
        } => identify_callbacks(py, datasheet, &measure, &apply, options),
        RigSource::Simulated {
            truth,
            seed,
            delay,
            supply_sensor,
        } => {
            let r = py.detach(|| identify_simulated(&truth, seed, delay, supply_sensor, options));
            Ok(PyIdentifyResult::new(
                r.map_err(to_py_err)?,
                truth,
                Some((truth, delay)),
            ))
        }
    }
}

/// Register the classes and the function.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyEstimate>()?;
    m.add_class::<PyAxisIdentification>()?;
    m.add_class::<PyIdentifyResult>()?;
    m.add("PlumbingError", m.py().get_type::<PlumbingError>())?;
    m.add_function(wrap_pyfunction!(identify, m)?)?;
    Ok(())
}
