//! `Controller`: DIARC (any configuration) or the PID baseline, one call
//! per sample period.

use crate::config::{PyDiarcConfig, PyExtendedConfig, PyPidConfig};
use crate::convert::{
    array, float, floats, is_number, ro_array, type_error, type_name, value_error,
};
use crate::rig::extract_measurement;
use diarc::{Controller, Diagnostics, Reference, SyncController};
use numpy::{PyArray1, PyArrayMethods};
use pneu::controllers::{AnyController as AnyN, ControllerKind};

/// The two-axis controller of the Python classes.
pub type AnyController = AnyN<2>;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

const CONFIG_COPY: &str = "this is a read-only copy of the controller's configuration: \
changing it would not change the controller; edit cfg = controller.config.copy() and build \
pneu.Controller(cfg)";

/// The controller kind names (the CLI's, in its order).
pub const KINDS: [&str; 7] = [
    "diarc",
    "diarc-tuned",
    "diarc-tuned-harsh",
    "diarc-robust",
    "diarc-uncoupled",
    "pid",
    "diarc-extended",
];

/// A controller kind by name.
pub fn controller_kind(name: &str) -> PyResult<ControllerKind> {
    let norm = name.replace('_', "-").to_lowercase();
    ControllerKind::parse(&norm).ok_or_else(|| {
        value_error(format!(
            "unknown controller `{name}` (one of: {})",
            KINDS.join(", ")
        ))
    })
}

/// A check of a sample period: finite, in (0, 0.01] s (the CLI's range).
pub fn check_ts(ts: f64) -> PyResult<f64> {
    if ts > 0.0 && ts <= 0.01 {
        Ok(ts)
    } else {
        Err(value_error(format!("ts must be in (0, 0.01] s, got {ts}")))
    }
}

/// What a `controller=` argument stands for.
pub enum ControllerSpec {
    /// A preset of the runner.
    Kind(ControllerKind),
    /// A DIARC configuration.
    Diarc(Box<diarc::DiarcConfig<f64, 2>>),
    /// A PID configuration.
    Pid(Box<diarc::pid::PidConfig<f64, 2>>),
    /// An extended controller's configuration.
    Extended(Box<diarc::extended::ExtendedConfig<f64, 2>>),
    /// An existing controller (cloned and reset).
    Existing(Box<AnyController>, Option<&'static str>),
}

impl ControllerSpec {
    /// From a kind name, a `DiarcConfig`, a `PidConfig` or a `Controller`.
    pub fn extract(obj: &Bound<'_, PyAny>) -> PyResult<Self> {
        if let Ok(s) = obj.extract::<String>() {
            return Ok(Self::Kind(controller_kind(&s)?));
        }
        if let Ok(c) = obj.cast::<PyDiarcConfig>() {
            return Ok(Self::Diarc(Box::new(c.borrow().inner)));
        }
        if let Ok(c) = obj.cast::<PyPidConfig>() {
            return Ok(Self::Pid(Box::new(c.borrow().inner)));
        }
        if let Ok(c) = obj.cast::<PyExtendedConfig>() {
            return Ok(Self::Extended(Box::new(c.borrow().inner)));
        }
        if let Ok(c) = obj.cast::<PyController>() {
            let c = c.borrow();
            return Ok(Self::Existing(Box::new(c.ctrl.clone()), c.preset));
        }
        Err(type_error(format!(
            "controller: expected a kind ({}), a DiarcConfig, a PidConfig, an ExtendedConfig or a Controller, got {}",
            KINDS.join(", "),
            type_name(obj)
        )))
    }

    /// The sample period the specification carries, if any.
    pub fn own_ts(&self) -> Option<f64> {
        match self {
            Self::Kind(_) => None,
            Self::Diarc(c) => Some(c.ts),
            Self::Pid(c) => Some(c.ts),
            Self::Extended(c) => Some(c.inner.ts),
            Self::Existing(c, _) => Some(any_ts(c)),
        }
    }

    /// The preset label, if this is one.
    pub fn preset(&self) -> Option<&'static str> {
        match self {
            Self::Kind(k) => Some(k.label()),
            Self::Existing(_, p) => *p,
            _ => None,
        }
    }

    /// A label for results: the preset or "diarc (custom)" / "pid (custom)".
    pub fn label(&self) -> String {
        match self {
            Self::Kind(k) => k.label().into(),
            Self::Diarc(_) => "diarc (custom)".into(),
            Self::Pid(_) => "pid (custom)".into(),
            Self::Extended(_) => "diarc-extended (custom)".into(),
            Self::Existing(c, p) => match (p, c.as_ref()) {
                (Some(p), _) => (*p).into(),
                (None, AnyController::Diarc(..)) => "diarc (custom)".into(),
                (None, AnyController::Pid(_)) => "pid (custom)".into(),
                (None, AnyController::Extended(..)) => "diarc-extended (custom)".into(),
            },
        }
    }

    /// Build the controller at sample period `ts`.
    pub fn build(&self, ts: f64) -> PyResult<AnyController> {
        let c = match self {
            Self::Kind(k) => k.config::<2>(ts).build().map_err(value_error)?,
            Self::Diarc(c) => AnyController::Diarc(
                Box::new(
                    Controller::new(c.with_ts(ts))
                        .map_err(|e| value_error(format!("DiarcConfig: {e}")))?,
                ),
                Box::new(None),
            ),
            Self::Pid(c) => AnyController::Pid(Box::new(
                diarc::pid::Pid::new(diarc::pid::PidConfig { ts, ..**c })
                    .map_err(|e| value_error(format!("PidConfig: {e}")))?,
            )),
            Self::Extended(c) => {
                let cfg = diarc::extended::ExtendedConfig {
                    inner: c.inner.with_ts(ts),
                    ..**c
                };
                AnyController::Extended(
                    Box::new(
                        diarc::extended::Extended::new(cfg)
                            .map_err(|e| value_error(format!("ExtendedConfig: {e}")))?,
                    ),
                    Box::new(None),
                )
            }
            Self::Existing(c, _) => {
                if (any_ts(c) - ts).abs() > 0.0 {
                    return Err(value_error(format!(
                        "the Controller runs at ts = {} s but the simulation at ts = {ts} s",
                        any_ts(c)
                    )));
                }
                let mut c = (**c).clone();
                reset_any(&mut c);
                c
            }
        };
        Ok(c)
    }
}

fn any_ts(c: &AnyController) -> f64 {
    match c {
        AnyController::Diarc(d, _) => d.diarc().config().ts,
        AnyController::Pid(p) => p.config().ts,
        AnyController::Extended(e, _) => e.inner().diarc().config().ts,
    }
}

/// Back to the initial state.
pub fn reset_any(c: &mut AnyController) {
    match c {
        AnyController::Diarc(d, last) => {
            SyncController::reset(d.as_mut());
            **last = None;
        }
        AnyController::Pid(p) => SyncController::reset(p.as_mut()),
        AnyController::Extended(e, last) => {
            SyncController::reset(e.as_mut());
            **last = None;
        }
    }
}

/// Below this a finite pressure is a unit error, Pa absolute: no chamber
/// of a pneumatic axis is ever at 0.1 bar absolute, while a value in bar
/// (`pa = 5`) or in bar gauge lands here.
const PRESSURE_FLOOR: f64 = 1e4;

/// A clear error for pressures that are not absolute pascals (NaN and
/// infinities are not unit errors: the controller reports them as faults).
fn check_pressure_units(m: &pneu_model::Measurement<f64, 2>) -> PyResult<()> {
    let named = [
        ("pa", m.pa[0], 0),
        ("pa", m.pa[1], 1),
        ("pb", m.pb[0], 0),
        ("pb", m.pb[1], 1),
    ];
    for (name, v, i) in named {
        if v.is_finite() && v < PRESSURE_FLOOR {
            return Err(value_error(format!(
                "{name}[{i}] = {v} Pa: pressures are absolute, in Pa (1 bar = 1e5 Pa; was it bar?)"
            )));
        }
    }
    if m.p_supply.is_finite() && m.p_supply < PRESSURE_FLOOR {
        return Err(value_error(format!(
            "p_supply = {} Pa: pressures are absolute, in Pa (1 bar = 1e5 Pa; was it bar?)",
            m.p_supply
        )));
    }
    Ok(())
}

/// A reference: a 4-sequence (x, xdot, xddot, xdddot), a single float (hold
/// at that position), or a dict / object with those names.
pub fn extract_reference(obj: &Bound<'_, PyAny>) -> PyResult<Reference<f64>> {
    if let Ok(t) = obj.cast::<PyTuple>() {
        if t.len() == 4 {
            let g = |i: usize| -> PyResult<f64> { float(&*t.get_borrowed_item(i)?, "reference") };
            return Ok(Reference {
                x: g(0)?,
                xdot: g(1)?,
                xddot: g(2)?,
                xdddot: g(3)?,
            });
        }
    }
    if is_number(obj) {
        return Ok(Reference::hold(float(obj, "reference")?));
    }
    let names = ["x", "xdot", "xddot", "xdddot"];
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut v = [0.0; 4];
        for (i, k) in names.iter().enumerate() {
            let item = d.get_item(k)?.ok_or_else(|| {
                value_error(format!(
                    "reference: the dict needs the keys x, xdot, xddot, xdddot; `{k}` is missing"
                ))
            })?;
            v[i] = float(&item, format_args!("reference.{k}"))?;
        }
        return Ok(Reference {
            x: v[0],
            xdot: v[1],
            xddot: v[2],
            xdddot: v[3],
        });
    }
    if obj.try_iter().is_err() && obj.hasattr("xdddot")? {
        let mut v = [0.0; 4];
        for (i, k) in names.iter().enumerate() {
            v[i] = float(&obj.getattr(k)?, format_args!("reference.{k}"))?;
        }
        return Ok(Reference {
            x: v[0],
            xdot: v[1],
            xddot: v[2],
            xdddot: v[3],
        });
    }
    let [x, xdot, xddot, xdddot] = floats::<4>(obj, "reference", false, "x, xdot, xddot, xdddot")?;
    Ok(Reference {
        x,
        xdot,
        xddot,
        xdddot,
    })
}

/// The synchronization controller for the real-time use case: one
/// `step(measurement, reference)` per sample period.
///
/// `Controller(kind="diarc", ts=None)`: `kind` is `"diarc"` (the paper's
/// gains), `"diarc-uncoupled"` (beta = 0, K_sigma = 0), `"pid"` (the tuned
/// baseline), a `DiarcConfig` or a `PidConfig`. `ts` (s) overrides the
/// configuration's sample period (default 1 ms for the kinds).
#[pyclass(module = "pneu._pneu", name = "Controller")]
pub struct PyController {
    ctrl: AnyController,
    preset: Option<&'static str>,
    supply: f64,
    steps: u64,
    pid_last: Option<([f64; 2], [f64; 2])>,
}

fn vec2<'py>(py: Python<'py>, v: &nalgebra::SVector<f64, 2>) -> Bound<'py, PyArray1<f64>> {
    array(py, v.as_slice())
}

fn theta1_array<'py>(
    py: Python<'py>,
    t: &[nalgebra::Vector3<f64>; 2],
) -> PyResult<Bound<'py, PyAny>> {
    let flat = [t[0][0], t[0][1], t[0][2], t[1][0], t[1][1], t[1][2]];
    Ok(PyArray1::from_slice(py, &flat).reshape([2, 3])?.into_any())
}

/// `NonFiniteMeasurement` -> "non-finite-measurement".
pub fn kebab(debug: &str) -> String {
    let mut out = String::new();
    for (i, ch) in debug.chars().enumerate() {
        if ch.is_ascii_uppercase() {
            if i > 0 {
                out.push('-');
            }
            out.push(ch.to_ascii_lowercase());
        } else {
            out.push(ch);
        }
    }
    out
}

fn fault_name(f: Option<diarc::Fault>) -> Option<String> {
    f.map(|f| kebab(&format!("{f:?}")))
}

fn diarc_diagnostics<'py>(
    py: Python<'py>,
    d: &Diagnostics<f64, 2>,
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let put = |k: &str, v: &nalgebra::SVector<f64, 2>| out.set_item(k, vec2(py, v));
    put("e", &d.e)?;
    put("sigma", &d.sigma)?;
    put("e_c", &d.e_c)?;
    put("e_c_dot", &d.e_c_dot)?;
    put("r", &d.r)?;
    put("z", &d.z)?;
    put("p_ld", &d.p_ld)?;
    put("e_p", &d.e_p)?;
    put("q_ld", &d.q_ld)?;
    put("pdot_ldc", &d.pdot_ldc)?;
    put("xddot_hat", &d.xddot_hat)?;
    put("valve_area", &d.valve_area)?;
    put("u_unclamped", &d.u_unclamped)?;
    out.set_item("theta1", theta1_array(py, &d.theta1)?)?;
    put("theta2", &d.theta2)?;
    out.set_item("theta1_rate", theta1_array(py, &d.theta1_rate)?)?;
    put("dc1", &d.dc1)?;
    put("dc1_rate", &d.dc1_rate)?;
    put("dc2", &d.dc2)?;
    put("dc2_rate", &d.dc2_rate)?;
    put("temperature_a", &d.temperature_a)?;
    put("temperature_b", &d.temperature_b)?;
    put("f_p", &d.f_p)?;
    let p = PyDict::new(py);
    p.set_item("model", vec2(py, &d.p_ld_terms.model))?;
    p.set_item("compensation", vec2(py, &d.p_ld_terms.compensation))?;
    p.set_item("feedback", vec2(py, &d.p_ld_terms.feedback))?;
    p.set_item("robust", vec2(py, &d.p_ld_terms.robust))?;
    out.set_item("p_ld_terms", p)?;
    let q = PyDict::new(py);
    let t = &d.q_ld_terms;
    q.set_item("coupling", vec2(py, &t.coupling))?;
    q.set_item("known", vec2(py, &t.known))?;
    q.set_item("offset", vec2(py, &t.offset))?;
    q.set_item("feedforward", vec2(py, &t.feedforward))?;
    q.set_item("feedback", vec2(py, &t.feedback))?;
    q.set_item("compensation", vec2(py, &t.compensation))?;
    q.set_item("robust", vec2(py, &t.robust))?;
    out.set_item("q_ld_terms", q)?;
    let dirs: Vec<&str> = d
        .valve_direction
        .iter()
        .map(|v| match v {
            diarc::ValveDirection::TowardsA => "towards-a",
            diarc::ValveDirection::TowardsB => "towards-b",
        })
        .collect();
    out.set_item("valve_direction", PyList::new(py, dirs)?)?;
    let eps = |f: fn(&diarc::estimation::EstimationReport<f64>) -> Option<f64>| {
        [
            f(&d.estimation[0]).unwrap_or(f64::NAN),
            f(&d.estimation[1]).unwrap_or(f64::NAN),
        ]
    };
    out.set_item("eps1", array(py, &eps(|r| r.eps1)))?;
    out.set_item("eps2", array(py, &eps(|r| r.eps2)))?;
    out.set_item("fault", fault_name(d.fault))?;
    out.set_item("fault_code", d.fault_code())?;
    // Which axis and signal a measurement fault names (None in normal periods).
    match d.measurement_fault {
        Some(mf) => {
            let f = PyDict::new(py);
            f.set_item("axis", mf.axis)?;
            f.set_item("signal", kebab(&format!("{:?}", mf.signal)))?;
            f.set_item("kind", kebab(&format!("{:?}", mf.kind)))?;
            out.set_item("measurement_fault", f)?;
        }
        None => out.set_item("measurement_fault", py.None())?,
    }
    Ok(out)
}

impl PyController {
    /// What `diagnostics` holds, None before the first step.
    fn diagnostics_opt<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        match &self.ctrl {
            AnyController::Diarc(_, last) | AnyController::Extended(_, last) => match last.as_ref()
            {
                Some(d) => diarc_diagnostics(py, d).map(Some),
                None => Ok(None),
            },
            AnyController::Pid(p) => {
                let Some((e, s)) = self.pid_last else {
                    return Ok(None);
                };
                let out = PyDict::new(py);
                out.set_item("e", array(py, &e))?;
                out.set_item("sigma", array(py, &s))?;
                match p.terms() {
                    Some(t) => {
                        out.set_item("p", vec2(py, &t.p))?;
                        out.set_item("i", vec2(py, &t.i))?;
                        out.set_item("d", vec2(py, &t.d))?;
                        out.set_item("feedforward", vec2(py, &t.feedforward))?;
                        out.set_item("coupling", vec2(py, &t.coupling))?;
                        out.set_item("pressure", vec2(py, &t.pressure))?;
                        out.set_item("fault", py.None())?;
                    }
                    None => out.set_item("fault", "non-finite-input")?,
                }
                Ok(Some(out))
            }
        }
    }
}

#[pymethods]
impl PyController {
    #[new]
    #[pyo3(signature = (kind = None, ts = None))]
    fn py_new(kind: Option<&Bound<'_, PyAny>>, ts: Option<f64>) -> PyResult<Self> {
        let spec = match kind {
            Some(k) if !k.is_none() => ControllerSpec::extract(k)?,
            _ => ControllerSpec::Kind(ControllerKind::Diarc),
        };
        let ts = match ts {
            Some(t) => {
                if !(t > 0.0 && t.is_finite()) {
                    return Err(value_error(format!(
                        "ts must be positive and finite, got {t}"
                    )));
                }
                t
            }
            None => spec.own_ts().unwrap_or(1e-3),
        };
        let ctrl = spec.build(ts)?;
        let supply = match &ctrl {
            AnyController::Diarc(c, _) => c.diarc().config().model.supply_pressure,
            AnyController::Pid(_) => pneu_model::PlantModel::<f64>::paper().supply_pressure,
            AnyController::Extended(e, _) => e.inner().diarc().config().model.supply_pressure,
        };
        Ok(Self {
            ctrl,
            preset: spec.preset(),
            supply,
            steps: 0,
            pid_last: None,
        })
    }

    /// One sample period: the measurement (a `Measurement`, a dict or an
    /// object with `x`, `xdot`, `pa`, `pb` and optionally `p_supply`,
    /// default the nominal supply pressure) and the reference (x, xdot,
    /// xddot, xdddot) in; the two valve commands (V, in [0, 10]) out.
    ///
    /// Non-finite inputs do not raise: the controller centres the valves
    /// and reports a `fault` in `diagnostics`. A finite pressure below
    /// 1e4 Pa (0.1 bar absolute) raises ValueError: pressures are absolute
    /// pascals, and such a value is a unit error (bar, or gauge).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        measurement: &Bound<'py, PyAny>,
        reference: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let m = extract_measurement(measurement, self.supply)?;
        check_pressure_units(&m)?;
        let r = extract_reference(reference)?;
        let u = self.ctrl.step(&m, &r);
        if let AnyController::Pid(_) = &self.ctrl {
            let e = [m.x[0] - r.x, m.x[1] - r.x];
            self.pid_last = Some((e, [e[0] - e[1], e[1] - e[0]]));
        }
        self.steps += 1;
        Ok(array(py, u.as_slice()))
    }

    /// Clear a latched measurement fault (with
    /// `DiarcConfig.fault_policy.resume = "rearm"`): the next period with a
    /// valid measurement runs the law again. A no-op for the PID baseline
    /// and when nothing latched.
    fn rearm(&mut self) {
        match &mut self.ctrl {
            AnyController::Diarc(d, _) => d.rearm(),
            AnyController::Extended(e, _) => e.rearm(),
            AnyController::Pid(_) => {}
        }
    }

    /// Back to the initial state (estimates at their initial values,
    /// integrators and compensations at zero).
    fn reset(&mut self) {
        reset_any(&mut self.ctrl);
        self.steps = 0;
        self.pid_last = None;
    }

    /// What the last `step` computed, as a dict of NumPy arrays (one value
    /// per axis; `theta1` is 2 x 3), None before the first step.
    ///
    /// DIARC: e, sigma, e_c, e_c_dot, r, z, p_ld, e_p, q_ld, pdot_ldc,
    /// xddot_hat, valve_area, u_unclamped, theta1, theta2, theta1_rate, dc1,
    /// dc1_rate, dc2, dc2_rate, temperature_a, temperature_b, f_p,
    /// p_ld_terms (dict), q_ld_terms (dict), valve_direction, eps1, eps2,
    /// fault (None or a name). The estimates are the values the law used in
    /// that period (before its updates). An empty dict before the first
    /// step.
    ///
    /// PID: e, sigma and the terms p, i, d, feedforward, coupling, pressure
    /// (V); fault is "non-finite-input" when the inputs were not finite.
    #[getter]
    fn diagnostics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        Ok(self.diagnostics_opt(py)?.unwrap_or_else(|| PyDict::new(py)))
    }

    /// The current estimates (after the last step's updates): theta1 (2 x 3:
    /// [b, A_f, -F_L + f_n] per axis), theta2 (d_n), dc1, dc2, z (integral
    /// of sigma), theta1_rate, last_command; None for the PID.
    #[getter]
    fn estimates<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let c = match &self.ctrl {
            AnyController::Diarc(c, _) => c.as_ref(),
            // The law instance that ran the last period (the extension runs
            // moves from rest on a second instance).
            AnyController::Extended(e, _) => e.active(),
            AnyController::Pid(_) => return Ok(None),
        };
        let s = c.state();
        let out = PyDict::new(py);
        out.set_item("theta1", theta1_array(py, &s.theta1())?)?;
        out.set_item("theta2", vec2(py, &s.theta2()))?;
        out.set_item("dc1", vec2(py, s.dc1()))?;
        out.set_item("dc2", vec2(py, s.dc2()))?;
        out.set_item("z", vec2(py, s.integral()))?;
        out.set_item("theta1_rate", theta1_array(py, &s.theta1_rate())?)?;
        out.set_item("last_command", vec2(py, s.last_command()))?;
        Ok(Some(out))
    }

    /// The controller's name: the preset it was built from
    /// ("diarc-tuned", ...), or for a configuration object the law it
    /// runs ("diarc", "pid", "diarc-extended").
    #[getter]
    fn kind(&self) -> &'static str {
        if let Some(p) = self.preset {
            return p;
        }
        self.law()
    }

    /// The control law: "diarc", "pid" or "diarc-extended".
    #[getter]
    fn law(&self) -> &'static str {
        match self.ctrl {
            AnyController::Diarc(..) => "diarc",
            AnyController::Pid(_) => "pid",
            AnyController::Extended(..) => "diarc-extended",
        }
    }

    /// The preset the controller was built from ("diarc",
    /// "diarc-uncoupled", "pid"), None for a configuration object.
    #[getter]
    fn preset(&self) -> Option<&'static str> {
        self.preset
    }

    /// A copy of the configuration (a DiarcConfig, a PidConfig or, for the
    /// extended controller, its ExtendedConfig).
    #[getter]
    fn config(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        Ok(match &self.ctrl {
            AnyController::Diarc(c, _) => Py::new(
                py,
                PyDiarcConfig::read_only(*c.diarc().config(), CONFIG_COPY),
            )?
            .into_any(),
            AnyController::Pid(p) => {
                Py::new(py, PyPidConfig::read_only(*p.config(), CONFIG_COPY))?.into_any()
            }
            AnyController::Extended(e, _) => {
                Py::new(py, PyExtendedConfig::read_only(*e.config(), CONFIG_COPY))?.into_any()
            }
        })
    }

    /// The sample period, s.
    #[getter]
    fn ts(&self) -> f64 {
        any_ts(&self.ctrl)
    }

    /// Steps since construction or the last reset.
    #[getter]
    fn steps(&self) -> u64 {
        self.steps
    }

    /// The valve range [min, max], V.
    #[getter]
    fn command_range<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = match &self.ctrl {
            AnyController::Diarc(c, _) => c.diarc().config().model.valve,
            AnyController::Pid(p) => p.config().valve,
            AnyController::Extended(e, _) => e.inner().diarc().config().model.valve,
        };
        ro_array(py, &[v.command_min, v.command_max])
    }

    fn __repr__(&self) -> String {
        format!(
            "Controller({}, ts={:?}, steps={})",
            self.preset
                .map(|p| format!("'{p}'"))
                .unwrap_or_else(|| format!("{} (custom)", self.law())),
            any_ts(&self.ctrl),
            self.steps
        )
    }
}

/// Benchmark helper: `n` controller steps of `kind` in Rust alone (the
/// measurement of a paper-like rig at rest, the sine-0.25 reference at
/// t = k ms), without the GIL. Returns the elapsed seconds. Used by
/// bench/bench_step.py to separate the Python call overhead of `step` from
/// the controller's own cost.
#[pyfunction]
#[pyo3(name = "_bench_step")]
pub fn bench_step(py: Python<'_>, kind: &str, n: usize) -> PyResult<f64> {
    let kind = controller_kind(kind)?;
    let mut ctrl = kind.config::<2>(1e-3).build().map_err(value_error)?;
    let mut rig = pneu_model::Rig::<f64, 2>::paper_like().with_seed(1);
    let ms: Vec<pneu_model::Measurement<f64, 2>> = (0..64).map(|_| rig.measure()).collect();
    let traj = diarc::trajectory::Sine::<f64>::spec_025();
    Ok(py.detach(|| {
        let start = std::time::Instant::now();
        let mut acc = 0.0;
        for k in 0..n {
            let r = diarc::Trajectory::at(&traj, k as f64 * 1e-3);
            let u = ctrl.step(&ms[k % ms.len()], &r);
            acc += u[0];
        }
        let dt = start.elapsed().as_secs_f64();
        std::hint::black_box(acc);
        dt
    }))
}
