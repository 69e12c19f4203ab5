//! `tune` and `robustness_map`: the gain tuner (`pneu::tune::tune`) and the
//! robustness maps (`pneu::maps::robustness_map`), both run in Rust without
//! the GIL (their runs go in parallel on all cores, rayon).
//!
//! Both take seconds to minutes, so both can be interrupted: the work runs
//! on a worker thread while the calling thread waits in slices of
//! [`POLL`] without the GIL and, between slices, runs Python's signal
//! handlers (`check_signals`) and the `progress` callback. On Ctrl-C (or an
//! exception from the callback) it sets the cancellation flag of
//! [`pneu::tune::Hooks`] (the runs not yet started are skipped), waits up
//! to [`GRACE`] for the runs in flight to finish and raises. A run is cut
//! only between runs: on a busy machine one can outlast the grace period,
//! and then finishes on the (detached) worker thread after the exception,
//! touching nothing of Python's.

use crate::config::PyDiarcConfig;
use crate::convert::{float, from_py, to_py, type_error, type_name, value_error};
use crate::trajectory::scenario_by_name;
use numpy::{PyArray1, PyArrayMethods};
use pneu::maps::{MapConfig, MapOptions, MapResult};
use pneu::metrics::Metrics;
use pneu::tune::Hooks;
use pneu::tune::{Evaluator, TuneOptions, TuneRun, TuneRunResult, Weights};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// How often the waiting Python thread checks for signals and progress.
pub const POLL: Duration = Duration::from_millis(10);

/// How long a cancelled call waits for its runs in flight before it raises
/// anyway (KeyboardInterrupt within 0.2 s of Ctrl-C).
pub const GRACE: Duration = Duration::from_millis(150);

/// How a long call shows its progress.
pub(crate) enum Reporter<'py> {
    /// Not at all (`progress=None` or `False`).
    Quiet,
    /// `progress(done, total)`.
    Call(Bound<'py, PyAny>),
    /// A tqdm bar (`progress=True` with tqdm installed), made at the first
    /// report.
    Tqdm {
        class: Bound<'py, PyAny>,
        bar: Option<Bound<'py, PyAny>>,
        shown: usize,
        desc: &'static str,
    },
    /// Lines on `sys.stderr` (`progress=True` without tqdm), every 10 %.
    Text { desc: &'static str, tenth: usize },
}

impl<'py> Reporter<'py> {
    pub(crate) fn new(
        py: Python<'py>,
        progress: Option<&Bound<'py, PyAny>>,
        desc: &'static str,
    ) -> PyResult<Self> {
        let Some(p) = progress.filter(|p| !p.is_none()) else {
            return Ok(Reporter::Quiet);
        };
        if let Ok(b) = p.cast::<PyBool>() {
            if !b.is_true() {
                return Ok(Reporter::Quiet);
            }
            let tqdm = py
                .import("tqdm.auto")
                .or_else(|_| py.import("tqdm"))
                .and_then(|m| m.getattr("tqdm"));
            return Ok(match tqdm {
                Ok(class) => Reporter::Tqdm {
                    class,
                    bar: None,
                    shown: 0,
                    desc,
                },
                Err(_) => Reporter::Text {
                    desc,
                    tenth: usize::MAX,
                },
            });
        }
        if p.is_callable() {
            return Ok(Reporter::Call(p.clone()));
        }
        Err(type_error(format!(
            "progress: expected None, a bool or a callable (done, total), got {}",
            type_name(p)
        )))
    }

    fn update(&mut self, py: Python<'py>, done: usize, total: usize) -> PyResult<()> {
        match self {
            Reporter::Quiet => Ok(()),
            Reporter::Call(f) => f.call1((done, total)).map(|_| ()),
            Reporter::Tqdm {
                class,
                bar,
                shown,
                desc,
            } => {
                if bar.is_none() {
                    let kw = PyDict::new(py);
                    kw.set_item("total", total)?;
                    kw.set_item("desc", *desc)?;
                    *bar = Some(class.call((), Some(&kw))?);
                }
                if let Some(b) = bar {
                    if done > *shown {
                        b.call_method1("update", (done - *shown,))?;
                        *shown = done;
                    }
                }
                Ok(())
            }
            Reporter::Text { desc, tenth } => {
                let t = (done * 10).checked_div(total).unwrap_or(10);
                if t != *tenth {
                    *tenth = t;
                    py.import("sys")?
                        .getattr("stderr")?
                        .call_method1("write", (format!("{desc}: {done}/{total}\n"),))?;
                }
                Ok(())
            }
        }
    }

    fn close(&mut self) {
        if let Reporter::Tqdm { bar: Some(b), .. } = self {
            let _ = b.call_method0("close");
        }
    }
}

/// Run `work` on a worker thread while this thread (holding the GIL between
/// slices) waits, runs the signal handlers and reports progress; see the
/// module documentation. A Python exception (KeyboardInterrupt from a
/// signal handler, or from the progress callback) cancels the work and is
/// raised once the worker has stopped, or after [`GRACE`].
pub(crate) fn interruptible<'py, T, F>(
    py: Python<'py>,
    reporter: &mut Reporter<'py>,
    work: F,
) -> PyResult<T>
where
    T: Send + 'static,
    F: FnOnce(&Hooks) -> T + Send + 'static,
{
    let cancel = Arc::new(AtomicBool::new(false));
    // (done, total, reported at least once)
    let state = Arc::new((
        AtomicUsize::new(0),
        AtomicUsize::new(0),
        AtomicBool::new(false),
    ));
    let waiting = std::thread::current();
    let hooks = Hooks {
        cancel: Some(cancel.clone()),
        progress: Some({
            let state = state.clone();
            let waiting = waiting.clone();
            Arc::new(move |done, total| {
                state.1.store(total, Ordering::SeqCst);
                state.0.store(done, Ordering::SeqCst);
                state.2.store(true, Ordering::SeqCst);
                waiting.unpark();
            })
        }),
        evaluate: None,
    };
    let mut seen = None;
    let mut report = |reporter: &mut Reporter<'py>| -> PyResult<()> {
        if !state.2.load(Ordering::SeqCst) {
            return Ok(());
        }
        let now = (
            state.0.load(Ordering::SeqCst),
            state.1.load(Ordering::SeqCst),
        );
        if seen != Some(now) {
            seen = Some(now);
            reporter.update(py, now.0, now.1)?;
        }
        Ok(())
    };
    // Unnamed: rayon's pool, started from here on the first call, would
    // inherit the name.
    let worker = std::thread::Builder::new()
        .spawn(move || {
            let r = work(&hooks);
            waiting.unpark();
            r
        })
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start a worker thread: {e}")))?;
    let mut failure = None;
    while !worker.is_finished() {
        py.detach(|| std::thread::park_timeout(POLL));
        if let Err(e) = py.check_signals().and_then(|()| report(reporter)) {
            failure = Some(e);
            break;
        }
    }
    let out = if let Some(e) = failure {
        // The runs not yet started are skipped; the ones in flight get
        // GRACE to finish.
        cancel.store(true, Ordering::SeqCst);
        let deadline = std::time::Instant::now() + GRACE;
        py.detach(|| {
            while !worker.is_finished() && std::time::Instant::now() < deadline {
                std::thread::park_timeout(
                    POLL.min(deadline.saturating_duration_since(std::time::Instant::now())),
                );
            }
        });
        if worker.is_finished() {
            let _ = worker.join();
        }
        Err(e)
    } else {
        match py.detach(|| worker.join()) {
            Ok(r) => report(reporter).map(|()| r),
            Err(_) => Err(PyRuntimeError::new_err("the worker thread panicked")),
        }
    };
    reporter.close();
    out
}

/// The first Python exception of a Python evaluator (re-raised as it is).
pub(crate) type PyFailure = Arc<Mutex<Option<PyErr>>>;

/// A Python callable `evaluate(runs) -> results` as the tuner's
/// [`Evaluator`]: it gets a list of dicts (each a [`TuneRun`]) and returns
/// one result per run (the dict `_tune_run(run)` returns). Called from the
/// tuner's worker thread with the GIL taken; its first exception is kept
/// in the returned slot.
pub(crate) fn python_evaluator(evaluate: &Bound<'_, PyAny>) -> PyResult<(Evaluator, PyFailure)> {
    if !evaluate.is_callable() {
        return Err(type_error(format!(
            "evaluate: expected a callable (runs) -> results, got {}",
            type_name(evaluate)
        )));
    }
    let f: Py<PyAny> = evaluate.clone().unbind();
    let slot: PyFailure = Arc::default();
    let failure = slot.clone();
    let ev: Evaluator = Arc::new(move |runs: &[TuneRun]| {
        Python::attach(|py| {
            let call = || -> PyResult<Vec<TuneRunResult>> {
                let items = runs
                    .iter()
                    .map(|r| to_py(py, r))
                    .collect::<PyResult<Vec<_>>>()?;
                let out = f.bind(py).call1((PyList::new(py, items)?,))?;
                out.try_iter()?
                    .map(|x| {
                        let v = from_py(py, &x?)?;
                        serde_json::from_value(v)
                            .map_err(|e| value_error(format!("evaluate: a result: {e}")))
                    })
                    .collect()
            };
            call().map_err(|e| {
                let msg = format!("evaluate: {e}");
                if let Ok(mut s) = failure.lock() {
                    s.get_or_insert(e);
                }
                msg
            })
        })
    });
    Ok((ev, slot))
}

/// One closed-loop run of a tuner evaluation (the task of
/// `pneu.cluster.tune`): `run` is a dict an `evaluate` callable of
/// `tune` got; returns {outcome, metrics} (GIL released while it runs).
#[pyfunction]
#[pyo3(name = "_tune_run")]
pub fn tune_run<'py>(py: Python<'py>, run: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let job: TuneRun =
        serde_json::from_value(from_py(py, run)?).map_err(|e| value_error(format!("run: {e}")))?;
    let r = py.detach(|| job.run());
    to_py(py, &r)
}

/// Run `work` with the hooks of [`interruptible`] and `evaluate` (a Python
/// evaluator, or None: the rayon path); a Python exception of the
/// evaluator is raised as it is.
pub(crate) fn interruptible_with<'py, T, F>(
    py: Python<'py>,
    reporter: &mut Reporter<'py>,
    evaluate: Option<&Bound<'py, PyAny>>,
    work: F,
) -> PyResult<Result<T, String>>
where
    T: Send + 'static,
    F: FnOnce(&Hooks) -> Result<T, String> + Send + 'static,
{
    let (ev, failure) = match evaluate.filter(|e| !e.is_none()) {
        Some(e) => {
            let (ev, f) = python_evaluator(e)?;
            (Some(ev), Some(f))
        }
        None => (None, None),
    };
    let r = interruptible(py, reporter, move |hooks| {
        let mut hooks = hooks.clone();
        hooks.evaluate = ev;
        work(&hooks)
    })?;
    if r.is_err() {
        if let Some(e) = failure.and_then(|f| f.lock().ok().and_then(|mut s| s.take())) {
            return Err(e);
        }
    }
    Ok(r)
}

/// The names of the robustness-map configurations.
pub const MAP_CONFIGS: [&str; 3] = ["faithful", "tuned", "tuned-harsh"];

fn map_config(name: &str) -> PyResult<MapConfig> {
    let n = name.replace('_', "-").to_lowercase();
    MapConfig::ALL
        .into_iter()
        .find(|c| c.label() == n)
        .ok_or_else(|| {
            value_error(format!(
                "unknown map configuration `{name}` (one of: {})",
                MAP_CONFIGS.join(", ")
            ))
        })
}

/// Weights from None (`base`), a dict (accuracy, sync, valve, air, peak,
/// du, limit_cycle; missing keys keep `base`'s), a string
/// "acc,sync,valve,air[,peak[,du[,cycle]]]" or a sequence of 4 to 7 numbers.
pub(crate) fn extract_weights(obj: Option<&Bound<'_, PyAny>>, base: Weights) -> PyResult<Weights> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(base);
    };
    if let Ok(s) = obj.extract::<String>() {
        return Weights::parse(&s).map_err(value_error);
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut w = base;
        for (k, v) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| type_error("weights: keys must be str"))?;
            let x = float(&v, format_args!("weights[{k:?}]"))?;
            if !(x.is_finite() && x >= 0.0) {
                return Err(value_error(format!(
                    "weights[{k:?}] must be finite and >= 0, got {x}"
                )));
            }
            match k.as_str() {
                "accuracy" | "acc" => w.accuracy = x,
                "sync" => w.sync = x,
                "valve" => w.valve = x,
                "air" => w.air = x,
                "peak" => w.peak = x,
                "du" => w.du = x,
                "limit_cycle" | "cycle" => w.limit_cycle = x,
                _ => {
                    return Err(value_error(format!(
                        "weights: unknown key `{k}` (accuracy, sync, valve, air, peak, du, limit_cycle)"
                    )))
                }
            }
        }
        return Ok(w);
    }
    if let Ok(v) = obj.extract::<Vec<f64>>() {
        let s = v
            .iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(",");
        return Weights::parse(&s).map_err(value_error);
    }
    Err(type_error(format!(
        "weights: expected None, a dict, a str or a sequence of numbers, got {}",
        type_name(obj)
    )))
}

/// Tune the DIARC gains by simulation (`pneu::tune::tune`, the engine of
/// `pneu tune`; Nelder-Mead over the gains in log-space, every evaluation's
/// runs in parallel, GIL released). Deterministic for given arguments.
///
/// * `rig`: "paper-like" (default), "harsh", "ideal" or a `RigConfig` (any
///   two-axis rig: the tuner starts at its slowest valve);
/// * `scenarios`: scenario names (default sine-0.25, sine-0.5, multisine);
/// * `seed`: seed of the initial simplex; `iterations`: Nelder-Mead
///   iterations (each costs 1-2 evaluations);
/// * `weights`: the objective's weights: a dict with keys accuracy, sync,
///   valve, air, peak, du, limit_cycle (missing keys keep their defaults 1,
///   1, 5, 0.01, 1, 0, 1), a string `"acc,sync,valve,air[,peak[,du[,cycle]]]"`
///   or 4-7 numbers;
/// * `family`: more rigs the objective is taken over besides `rig`: a
///   sequence of `RigConfig` or `(RigConfig, delay_periods)` pairs (e.g.
///   draws from a family around the rig);
/// * `aggregate`: how the per-rig mean scores combine: "mean" (default),
///   "worst" or "cvar:ALPHA" (the mean of the worst fraction ALPHA);
/// * `noise_seeds`: the sensor-noise seeds of every evaluation (default `[1]`);
/// * `params`: the gains searched (default all: k_r, k_r_ratio, k_pl,
///   lambda, k_sigma, beta, gamma_c1, dc1_max, af_max, fl_max);
/// * `progress`: None (default), True (a tqdm bar if tqdm is installed,
///   else lines on stderr) or a callable called with (done, total)
///   iterations from the calling thread;
/// * `evaluate`: None (default: every evaluation's runs in parallel here)
///   or a callable that runs them elsewhere: it gets the list of one
///   evaluation's runs (dicts) and returns, in order, for each the dict
///   `pneu._pneu._tune_run(run)` returns (`pneu.cluster.tune` submits them
///   to a Dask cluster); the numbers are the same, bit for bit. An
///   exception from it stops the search and is raised.
///
/// Ctrl-C (SIGINT) stops the search within about one closed-loop run and
/// raises KeyboardInterrupt; an exception from `progress` stops it too.
///
/// Returns a dict: objective, start_objective, gains (name -> value),
/// config (the tuned, validated `DiarcConfig`), rust_code, command,
/// evaluations, iterations, seed, history (best objective per iteration,
/// NumPy array), termination, wall_s, weights, runs (the best
/// configuration's runs with their metrics, scores and rig index: 0 the
/// rig, i the family's rig i - 1), rig, aggregate, per_rig_objective.
#[pyfunction]
#[pyo3(signature = (rig = None, scenarios = None, seed = 1, iterations = 80, weights = None, *, noise_seeds = None, params = None, progress = None, family = None, aggregate = "mean", evaluate = None, extended = false))]
#[allow(clippy::too_many_arguments)]
pub fn tune<'py>(
    py: Python<'py>,
    rig: Option<&Bound<'py, PyAny>>,
    scenarios: Option<Vec<String>>,
    seed: u64,
    iterations: u64,
    weights: Option<&Bound<'py, PyAny>>,
    noise_seeds: Option<Vec<u64>>,
    params: Option<Vec<String>>,
    progress: Option<&Bound<'py, PyAny>>,
    family: Option<Vec<Bound<'py, PyAny>>>,
    aggregate: &str,
    evaluate: Option<&Bound<'py, PyAny>>,
    extended: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let mut reporter = Reporter::new(py, progress, "tune")?;
    let mut opts = match rig {
        Some(r) if !r.is_none() => match crate::rig::extract_rig_config(r)? {
            (_, Some(p)) => TuneOptions::new(p),
            (c, None) => TuneOptions::for_rig(c, "custom"),
        },
        _ => TuneOptions::new(pneu::runner::RigPreset::PaperLike),
    };
    if let Some(names) = scenarios {
        opts.scenarios = names
            .iter()
            .map(|n| scenario_by_name(n))
            .collect::<PyResult<_>>()?;
    }
    if let Some(s) = noise_seeds {
        opts.noise_seeds = s;
    }
    if extended {
        opts.extension = Some(diarc::extended::ExtendedConfig::paper_like());
        opts.extension_params = pneu::tune::ExtParam::ALL.to_vec();
    }
    if let Some(p) = params {
        let (gains, extension) = pneu::tune::parse_params(&p).map_err(value_error)?;
        opts.params = gains;
        opts.extension_params = extension;
    }
    opts.weights = extract_weights(weights, Weights::default())?;
    opts.aggregate = pneu::tune::Aggregate::parse(aggregate).map_err(value_error)?;
    for (i, f) in family.unwrap_or_default().iter().enumerate() {
        let (rig, delay) = match f.extract::<(Bound<'py, PyAny>, usize)>() {
            Ok((r, d)) => (r, d),
            Err(_) => (f.clone(), 0),
        };
        let config = match crate::rig::extract_rig_config(&rig) {
            Ok((c, _)) => c,
            Err(e) => {
                return Err(type_error(format!(
                    "family[{i}]: expected a RigConfig or (RigConfig, delay_periods): {e}"
                )))
            }
        };
        opts.family.push(pneu::tune::FamilyRig { config, delay });
    }
    opts.seed = seed;
    opts.iterations = iterations;
    let report = interruptible_with(py, &mut reporter, evaluate, move |hooks| {
        pneu::tune::tune_with(&opts, hooks)
    })?
    .map_err(value_error)?;
    let d = PyDict::new(py);
    d.set_item("rig", report.options.rig_label())?;
    d.set_item("objective", report.objective)?;
    d.set_item("start_objective", report.start_objective)?;
    let gains = PyDict::new(py);
    for (p, v) in &report.gains {
        gains.set_item(p.name(), *v)?;
    }
    d.set_item("gains", gains)?;
    d.set_item("config", PyDiarcConfig::new(report.config))?;
    match report.extension {
        Some(e) => {
            let ext = PyDict::new(py);
            for (p, v) in &report.extension_gains {
                ext.set_item(p.name(), *v)?;
            }
            d.set_item("extension_gains", ext)?;
            d.set_item("extension", crate::config::PyExtendedConfig::new(e))?;
        }
        None => {
            d.set_item("extension_gains", py.None())?;
            d.set_item("extension", py.None())?;
        }
    }
    d.set_item(
        "rust_code",
        report.rust_code(
            "tuned_custom",
            &format!("Gains tuned by `{}`.", report.command()),
        ),
    )?;
    d.set_item("command", report.command())?;
    d.set_item("evaluations", report.evaluations)?;
    d.set_item("iterations", report.iterations)?;
    d.set_item("seed", report.seed)?;
    d.set_item("history", PyArray1::from_slice(py, &report.history))?;
    d.set_item("termination", &report.termination)?;
    d.set_item("wall_s", report.wall_s)?;
    d.set_item("weights", to_py(py, &report.options.weights)?)?;
    d.set_item("runs", to_py(py, &report.runs)?)?;
    d.set_item("aggregate", report.options.aggregate.to_arg())?;
    d.set_item("per_rig_objective", report.per_rig.clone())?;
    Ok(d)
}

/// A metric grid `[friction][frequency]` as a 2-D float array (NaN where
/// the run diverged).
fn grid<'py, F>(
    py: Python<'py>,
    r: &MapResult,
    c: MapConfig,
    metric: F,
) -> PyResult<Bound<'py, PyAny>>
where
    F: Fn(&Metrics) -> f64,
{
    let g = r.grid(c, metric);
    let flat: Vec<f64> = g
        .iter()
        .flat_map(|row| row.iter().map(|v| v.unwrap_or(f64::NAN)))
        .collect();
    Ok(PyArray1::from_vec(py, flat)
        .reshape([r.friction_scales.len(), r.valve_hz.len()])?
        .into_any())
}

/// Robustness maps (`pneu::maps::robustness_map`, the engine of `pneu
/// maps`): one closed-loop DIARC run per configuration x friction scale x
/// valve frequency on `paper_like()` with every axis' spool natural
/// frequency set to the cell's and F_c, F_s multiplied by the cell's scale;
/// in parallel on all cores, GIL released.
///
/// Defaults: frequencies 60, 100, 150, 200, 250 Hz; friction scales 0.5,
/// 1, 1.5, 2; configs "faithful" (`DiarcConfig.paper()`), "tuned",
/// "tuned-harsh"; scenario sine-0.25; seed 1 (sensor noise); Ts 1 ms;
/// metrics over t >= settle.
///
/// Returns a dict: scenario, seed, ts, settle, frequencies (Hz, NumPy),
/// friction_scales (NumPy), configs (names), and maps: config name -> dict
/// of 2-D arrays indexed [friction, frequency] (NaN: diverged):
/// l2_sigma (mm), max_sigma (mm), l2_e (mean of the axes, mm), at_limit
/// (fraction of periods with a valve command at a limit), mean_abs_du (V),
/// air_g_per_s, and completed (bool).
///
/// `progress`: None (default), True (tqdm bar or lines on stderr) or a
/// callable called with (done, total) cells from the calling thread. Ctrl-C
/// stops the map within about one closed-loop run and raises
/// KeyboardInterrupt.
#[pyfunction]
#[pyo3(signature = (frequencies = None, friction_scales = None, configs = None, scenario = "sine-0.25", seed = 1, *, ts = 1e-3, settle = 2.0, progress = None))]
#[allow(clippy::too_many_arguments)]
pub fn robustness_map<'py>(
    py: Python<'py>,
    frequencies: Option<Vec<f64>>,
    friction_scales: Option<Vec<f64>>,
    configs: Option<Vec<String>>,
    scenario: &str,
    seed: u64,
    ts: f64,
    settle: f64,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut reporter = Reporter::new(py, progress, "map")?;
    let mut o = MapOptions::new();
    o.scenario = scenario_by_name(scenario)?;
    if let Some(f) = frequencies {
        o.valve_hz = f;
    }
    if let Some(s) = friction_scales {
        o.friction_scales = s;
    }
    if let Some(c) = configs {
        o.configs = c.iter().map(|n| map_config(n)).collect::<PyResult<_>>()?;
    }
    o.seed = seed;
    o.ts = crate::controller::check_ts(ts)?;
    if !(settle >= 0.0 && settle.is_finite()) {
        return Err(value_error(format!(
            "settle must be >= 0 and finite, got {settle}"
        )));
    }
    o.settle = settle;
    let job = o.clone();
    let r = interruptible(py, &mut reporter, move |hooks| {
        pneu::maps::robustness_map_with(&job, hooks)
    })?
    .map_err(value_error)?;
    let d = PyDict::new(py);
    d.set_item("scenario", &r.scenario)?;
    d.set_item("seed", seed)?;
    d.set_item("ts", o.ts)?;
    d.set_item("settle", o.settle)?;
    d.set_item("frequencies", PyArray1::from_slice(py, &r.valve_hz))?;
    d.set_item(
        "friction_scales",
        PyArray1::from_slice(py, &r.friction_scales),
    )?;
    d.set_item(
        "configs",
        PyList::new(py, r.configs.iter().map(|c| c.label()))?,
    )?;
    let maps = PyDict::new(py);
    for &c in &r.configs {
        let m = PyDict::new(py);
        m.set_item("l2_sigma", grid(py, &r, c, |m| m.l2_sigma)?)?;
        m.set_item("max_sigma", grid(py, &r, c, |m| m.max_sigma)?)?;
        m.set_item("l2_e", grid(py, &r, c, |m| 0.5 * (m.l2_e[0] + m.l2_e[1]))?)?;
        m.set_item("at_limit", grid(py, &r, c, |m| m.valve.at_limit_fraction)?)?;
        m.set_item("mean_abs_du", grid(py, &r, c, |m| m.valve.mean_abs_du)?)?;
        m.set_item("air_g_per_s", grid(py, &r, c, |m| m.valve.air_g_per_s)?)?;
        let completed = grid(py, &r, c, |_| 1.0)?;
        let completed = completed.call_method1("__eq__", (1.0,))?;
        m.set_item("completed", completed)?;
        maps.set_item(c.label(), m)?;
    }
    d.set_item("maps", maps)?;
    Ok(d)
}
