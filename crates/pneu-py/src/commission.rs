//! `pneu.commission`: `pneu::commission` from Python. The identification
//! runs as in `pneu.identify` (the simulated rig without the GIL, or a rig
//! driven by `measure()` / `apply(u)` callbacks on the calling thread); the
//! family and the tuning then run like `pneu.tune`, on a worker thread
//! without the GIL, interruptible by Ctrl-C (as `pneu.tune`); the
//! verification on the rig (step 5) runs where the identification ran.

use crate::analysis::{extract_weights, interruptible_with, Reporter};
use crate::config::{diarc_preset, PyDiarcConfig, PyExtendedConfig, PyRigConfig};
use crate::convert::{to_py, type_error, type_name, value_error};
use crate::identify::{
    identify_callbacks, rig_source, to_py_err, CallbackIo, PyIdentifyResult, RigArgs, RigSource,
};
use pneu::axis_io::SimulatedRig;
use pneu::commission::{
    commission_identified, verify_commissioned, CommissionOptions, CommissionReport,
};
use pneu::identify::{identify, IdentifyError, IdentifyOptions};
use pneu::tune::Aggregate;
use pneu::verify::VerifyOptions;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The result of `pneu.commission`.
#[pyclass(module = "pneu._pneu", name = "CommissionResult", frozen)]
pub struct PyCommissionResult {
    report: CommissionReport,
    identified: Py<PyIdentifyResult>,
}

#[pymethods]
impl PyCommissionResult {
    /// The identification (what `pneu.identify` returns).
    #[getter]
    fn identified(&self, py: Python<'_>) -> Py<PyIdentifyResult> {
        self.identified.clone_ref(py)
    }
    /// The family of rigs the gains were tuned for: a dict with centre (the
    /// identified rig, a `RigConfig`), axes (per axis the relative half
    /// widths valve_frequency, valve_damping, valve_gain, mass, coulomb,
    /// stiction), supply (relative half width), delay ((lowest, highest)
    /// dead time, periods) and description.
    #[getter]
    fn family<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let f = &self.report.family;
        let d = PyDict::new(py);
        d.set_item("centre", PyRigConfig::new(f.centre))?;
        d.set_item("axes", to_py(py, &f.axes)?)?;
        d.set_item("supply", f.supply)?;
        d.set_item("delay", f.delay)?;
        d.set_item("description", self.report.tune.family_description())?;
        Ok(d)
    }
    /// The commissioned controller configuration: an `ExtendedConfig` (the
    /// default: `diarc-robust`'s law with the tuned gains inside and its
    /// valve governor, attached after the tuning) or, when the tuning
    /// started from a `DiarcConfig`, a `DiarcConfig`.
    #[getter]
    fn config(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        Ok(match self.report.controller() {
            pneu::controllers::ControllerConfig::Extended(e) => {
                Py::new(py, PyExtendedConfig::new(*e))?.into_any()
            }
            _ => Py::new(py, PyDiarcConfig::new(self.report.tune.config))?.into_any(),
        })
    }
    /// The tuned gains (name -> value).
    #[getter]
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (p, v) in &self.report.tune.gains {
            d.set_item(p.name(), *v)?;
        }
        Ok(d)
    }
    /// The tuner's objective of `config` (the aggregate over the rigs).
    #[getter]
    fn objective(&self) -> f64 {
        self.report.tune.objective
    }
    /// The objective of the start configuration.
    #[getter]
    fn start_objective(&self) -> f64 {
        self.report.tune.start_objective
    }
    /// `config` has the start's gains, not the tuned ones: with the valve
    /// governor attached they scored better on the tuning's rigs, or on
    /// the rig itself in the verification (False without a governor).
    #[getter]
    fn start_kept(&self) -> bool {
        self.report.start_kept()
    }
    /// The verification on the rig (step 5), or None when it did not run
    /// (`verify=False`, or the tuning's rigs already kept the start's
    /// gains): a dict with start_kept and candidates (label "tuned" and
    /// "start", each with objective and runs: scenario, stopped (None or
    /// why the safety layer stopped it), metrics (from the measured
    /// positions; no air), score).
    #[getter]
    fn verification<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.report
            .verification
            .as_ref()
            .map(|v| {
                let d = PyDict::new(py);
                d.set_item("start_kept", v.start_kept)?;
                d.set_item("candidates", to_py(py, &v.candidates)?)?;
                Ok(d.into_any())
            })
            .transpose()
    }
    /// The measurement delay of every rig tuned on (0: the identified
    /// rig, then the draws), periods.
    #[getter]
    fn rig_delays(&self) -> Vec<usize> {
        self.report.rigs.iter().map(|r| r.delay).collect()
    }
    /// The predicted metrics of `config`, one dict per rig of the family
    /// (0: the identified rig, then the draws): rig, delay, objective, runs,
    /// completed, and the means over its completed runs of l2_e, l2_sigma,
    /// at_limit_fraction, mean_abs_du, air_g_per_s, limit_cycle_s (and the
    /// largest max_sigma), mm, V, g/s, s.
    #[getter]
    fn predicted<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.report.predicted())
    }
    /// Every run of `config` on the tuning's rigs (rig, scenario,
    /// noise_seed, outcome, metrics, score), as the `runs` of `pneu.tune`:
    /// with the valve governor attached when there is one (the runs the
    /// `predicted` rows average).
    #[getter]
    fn runs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.report.runs())
    }
    /// The text report of `pneu commission`.
    #[getter]
    fn report(&self) -> String {
        self.report.render()
    }
    /// Everything as plain Python values: the JSON document of `pneu
    /// commission --json` (schema pneu.commission/1; the command adds the
    /// simulated rig's name and seed).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.report.json())
    }
    /// `predicted` as a pandas DataFrame indexed by rig (needs pandas).
    fn to_pandas<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        slf.py()
            .import("pneu._frames")?
            .getattr("commission_to_pandas")?
            .call1((slf,))
    }
    fn __repr__(&self) -> String {
        let t = &self.report.tune;
        format!(
            "CommissionResult(rigs={}, objective={:.5}, start_objective={:.5}, evaluations={})",
            self.report.rigs.len(),
            t.objective,
            t.start_objective,
            t.evaluations
        )
    }
}

/// Where the tuner starts, and the law it tunes: None, "robust" or
/// "diarc-robust" (the default of `CommissionOptions`: `diarc-robust`'s
/// law from `ExtendedConfig::commissioning_start()`, judged against
/// `diarc-robust` itself), an `ExtendedConfig` (its law, from its gains,
/// judged against it), a
/// `DiarcConfig` or another preset name (the plain law from those gains) or
/// "valve" (the plain law from the start for the identified valve).
/// An `ExtendedConfig`'s valve governor is attached to the result after
/// the tuning, which runs without it (as the default's).
type Start = (
    Option<diarc::DiarcConfig<f64, 2>>,
    Option<diarc::extended::ExtendedConfig<f64, 2>>,
    Option<diarc::extended::ValveGovernor<f64>>,
    Option<diarc::extended::ExtendedConfig<f64, 2>>,
);

fn extract_start(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Start> {
    let d = CommissionOptions::default();
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok((d.start, d.extension, d.governor, d.incumbent));
    };
    if let Ok(c) = obj.cast::<PyDiarcConfig>() {
        return Ok((Some(c.borrow().inner), None, None, None));
    }
    if let Ok(c) = obj.cast::<PyExtendedConfig>() {
        let e = c.borrow().inner;
        let tuned = diarc::extended::ExtendedConfig {
            governor: None,
            ..e
        };
        return Ok((Some(e.inner), Some(tuned), e.governor, Some(e)));
    }
    if let Ok(s) = obj.extract::<String>() {
        return match s.as_str() {
            "valve" => Ok((None, None, None, None)),
            "robust" | "diarc-robust" => Ok((d.start, d.extension, d.governor, d.incumbent)),
            _ => diarc_preset(&s)
                .map(|c| (Some(c), None, None, None))
                .map_err(|e| value_error(format!("start: {e}"))),
        };
    }
    Err(type_error(format!(
        "start: expected None, a DiarcConfig, an ExtendedConfig, a preset name or \"valve\", got {}",
        type_name(obj)
    )))
}

/// Commission a rig (`pneu::commission`, the engine of `pneu commission`):
/// identify it (plumbing check first: `PlumbingError` on a miswired rig),
/// build a family of rigs around what was identified (half widths of
/// `widen` standard errors, at least `floor`; the dead time as identified
/// and one period more), tune the DIARC gains on the identified rig plus
/// `draws` rigs of that family and return a `CommissionResult`.
///
/// * The rig, as in `pneu.identify`: simulated (`rig`, `seed` (its sensor
///   noise), `delay`, `supply_sensor`; GIL released) or a real rig through
///   `measure()` / `apply(u)` (`rig` is then the datasheet); `window`,
///   `max_offset`: the identification's stroke window (m) and largest
///   command offset (V).
/// * The family: `widen`, `floor` (0..=0.5), `draws`, `family_seed`.
/// * The tuning: `aggregate` ("mean", "worst" or "cvar:ALPHA"), `weights`
///   (as `pneu.tune`; missing keys keep the commissioning defaults: air
///   0.05), `iterations`, `start` (None or "robust": `diarc-robust`'s law
///   with desired compensation, tuned from the gains it had before its
///   estimator's gate and governed K_sigma, and judged against
///   `diarc-robust` itself, which is written when the tuned gains do not
///   win; an `ExtendedConfig`: its law from its gains, judged against it; a
///   `DiarcConfig` or another preset name: the paper's plain law from
///   those gains; "valve": the plain law from the start for the identified
///   rig's slowest valve), `tune_seed` (the initial simplex).
/// * `verify`: when the tuned gains win on the tuning's rigs, run them and
///   the start's on the rig itself (sine-0.25, sine-0.5 and multisine, 68 s
///   each, through the same rig as the identification: the callbacks or
///   the simulated rig; stroke window +-0.2 m, tracking error at most
///   20 mm, else the valves are centred and that run scores as diverged)
///   and keep the tuned gains only if they have at most 10 % more
///   `L2[sigma]` and 1 % more periods at a valve limit there, and the
///   lower objective or both strictly better; otherwise write the start's
///   (`verification`).
/// * `progress`: as `pneu.tune` (Nelder-Mead iterations); `evaluate`: as
///   `pneu.tune` (where the tuner's runs go; `pneu.cluster.commission`).
///
/// The defaults are those of `pneu commission`. Ctrl-C raises
/// KeyboardInterrupt within about one closed-loop run (on the simulated rig
/// during the identification too: the work runs on a worker thread as in
/// `pneu.tune`); on a rig driven by callbacks, during its identification at
/// the next period.
/// Errors: ValueError naming the option.
#[pyfunction]
#[pyo3(signature = (rig = None, seed = None, *, delay = 0, supply_sensor = true, measure = None, apply = None, window = 0.05, max_offset = 1.5, widen = 3.0, floor = 0.1, draws = 4, family_seed = 1, aggregate = "cvar:0.3", weights = None, iterations = 60, start = None, tune_seed = 1, verify = true, progress = None, evaluate = None))]
#[allow(clippy::too_many_arguments)]
pub fn commission<'py>(
    py: Python<'py>,
    rig: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
    delay: usize,
    supply_sensor: bool,
    measure: Option<&Bound<'py, PyAny>>,
    apply: Option<&Bound<'py, PyAny>>,
    window: f64,
    max_offset: f64,
    widen: f64,
    floor: f64,
    draws: i128,
    family_seed: i128,
    aggregate: &str,
    weights: Option<&Bound<'py, PyAny>>,
    iterations: i128,
    start: Option<&Bound<'py, PyAny>>,
    tune_seed: i128,
    verify: bool,
    progress: Option<&Bound<'py, PyAny>>,
    evaluate: Option<&Bound<'py, PyAny>>,
) -> PyResult<PyCommissionResult> {
    let d = CommissionOptions::default();
    let int = |v: i128, name: &str| {
        u64::try_from(v).map_err(|_| value_error(format!("{name}: must be in [0, 2**64), got {v}")))
    };
    let draws = int(draws, "draws")?;
    let start = extract_start(start)?;
    let opts = CommissionOptions {
        identify: IdentifyOptions {
            window,
            max_offset,
            ..d.identify
        },
        widen,
        floor,
        draws: usize::try_from(draws)
            .map_err(|_| value_error(format!("draws: too large, got {draws}")))?,
        family_seed: int(family_seed, "family_seed")?,
        aggregate: Aggregate::parse(aggregate).map_err(value_error)?,
        iterations: int(iterations, "iterations")?,
        weights: extract_weights(weights, d.weights)?,
        start: start.0,
        extension: start.1,
        governor: start.2,
        incumbent: start.3,
        verify: verify.then(VerifyOptions::default),
        seed: int(tune_seed, "tune_seed")?,
    };
    // Bad options before the rig moves.
    opts.validate().map_err(value_error)?;
    let mut reporter = Reporter::new(py, progress, "commission")?;
    let rig = RigArgs {
        rig,
        seed,
        delay,
        supply_sensor,
        measure,
        apply,
    };
    let (report, identified) = match rig_source(&rig)? {
        RigSource::Callbacks {
            datasheet,
            measure,
            apply,
        } => {
            // The callbacks need this thread; the tuning then goes to the
            // worker.
            let identified = identify_callbacks(py, datasheet, &measure, &apply, &opts.identify)?;
            let id = identified.inner().clone();
            let verify = opts.verify.clone();
            let weights = opts.weights;
            let mut report = interruptible_with(py, &mut reporter, evaluate, move |hooks| {
                commission_identified(id, &datasheet, &opts, hooks)
            })?
            .map_err(value_error)?;
            if let Some(v) = &verify {
                // Back on this thread: the callbacks drive the rig.
                let mut io = CallbackIo::new(py, &measure, &apply, datasheet.ts);
                let r = verify_commissioned(&mut io, &datasheet, &mut report, v, &weights);
                if let Some(e) = io.take_error() {
                    return Err(e);
                }
                r.map_err(value_error)?;
            }
            (report, identified)
        }
        RigSource::Simulated {
            truth,
            seed,
            delay,
            supply_sensor,
        } => {
            // Identification and tuning on the worker: Ctrl-C is honoured
            // during both (a cancelled identification finishes in the
            // background, then the tuning skips its runs).
            let r = interruptible_with(py, &mut reporter, evaluate, move |hooks| {
                let mut io = match SimulatedRig::new(truth, seed, delay) {
                    Ok(io) if supply_sensor => io,
                    Ok(io) => io.without_supply_sensor(),
                    Err(e) => return Ok(Err(IdentifyError::Options(e))),
                };
                match identify(&mut io, &truth, &opts.identify) {
                    Err(e) => Ok(Err(e)),
                    Ok(id) => {
                        let mut report = commission_identified(id, &truth, &opts, hooks)?;
                        if let Some(v) = &opts.verify {
                            if hooks.cancelled() {
                                return Err(pneu::tune::CANCELLED.to_string());
                            }
                            verify_commissioned(&mut io, &truth, &mut report, v, &opts.weights)?;
                        }
                        Ok(Ok(report))
                    }
                }
            })?
            .map_err(value_error)?;
            let report = r.map_err(to_py_err)?;
            let identified =
                PyIdentifyResult::new(report.identified.clone(), truth, Some((truth, delay)));
            (report, identified)
        }
    };
    Ok(PyCommissionResult {
        report,
        identified: Py::new(py, identified)?,
    })
}

/// Register the class and the function.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCommissionResult>()?;
    m.add_function(wrap_pyfunction!(commission, m)?)?;
    Ok(())
}
