//! `Measurement` and the simulated `Rig`.

use crate::config::{rig_preset, PyRigConfig};
use crate::convert::{array, axes, float, type_error, type_name, value_error};
use nalgebra::Vector2;
use pneu_model::{Measurement, Rig};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

/// What the sensors report in one period (or the rig's true signals):
/// positions `x` (m from mid-stroke), velocities `xdot` (m/s), chamber
/// pressures `pa`, `pb` (Pa absolute), one value per axis, and the supply
/// pressure `p_supply` (Pa absolute).
#[pyclass(module = "pneu._pneu", name = "Measurement", frozen)]
#[derive(Clone, Copy)]
pub struct PyMeasurement {
    /// The Rust measurement.
    pub inner: Measurement<f64, 2>,
}

#[pymethods]
impl PyMeasurement {
    #[new]
    #[pyo3(signature = (x, xdot, pa, pb, p_supply = None))]
    fn py_new(
        x: &Bound<'_, PyAny>,
        xdot: &Bound<'_, PyAny>,
        pa: &Bound<'_, PyAny>,
        pb: &Bound<'_, PyAny>,
        p_supply: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        Ok(Self {
            inner: Measurement {
                x: axes(x, "Measurement.x")?.into(),
                xdot: axes(xdot, "Measurement.xdot")?.into(),
                pa: axes(pa, "Measurement.pa")?.into(),
                pb: axes(pb, "Measurement.pb")?.into(),
                p_supply: match p_supply {
                    Some(p) if !p.is_none() => float(p, "Measurement.p_supply")?,
                    _ => pneu_model::PlantModel::<f64>::paper().supply_pressure,
                },
            },
        })
    }

    /// Positions, m (one per axis).
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        array(py, self.inner.x.as_slice())
    }

    /// Velocities, m/s.
    #[getter]
    fn xdot<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        array(py, self.inner.xdot.as_slice())
    }

    /// Chamber a pressures, Pa.
    #[getter]
    fn pa<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        array(py, self.inner.pa.as_slice())
    }

    /// Chamber b pressures, Pa.
    #[getter]
    fn pb<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        array(py, self.inner.pb.as_slice())
    }

    /// Supply pressure, Pa.
    #[getter]
    fn p_supply(&self) -> f64 {
        self.inner.p_supply
    }

    /// As a dict of NumPy arrays (and the float `p_supply`).
    #[allow(clippy::wrong_self_convention)]
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("x", self.x(py))?;
        d.set_item("xdot", self.xdot(py))?;
        d.set_item("pa", self.pa(py))?;
        d.set_item("pb", self.pb(py))?;
        d.set_item("p_supply", self.inner.p_supply)?;
        Ok(d)
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<Self>()
            .map(|o| o.get().inner == self.inner)
            .unwrap_or(false)
    }

    fn __getnewargs__(&self) -> ([f64; 2], [f64; 2], [f64; 2], [f64; 2], f64) {
        let m = &self.inner;
        (
            [m.x[0], m.x[1]],
            [m.xdot[0], m.xdot[1]],
            [m.pa[0], m.pa[1]],
            [m.pb[0], m.pb[1]],
            m.p_supply,
        )
    }

    fn __repr__(&self) -> String {
        let m = &self.inner;
        format!(
            "Measurement(x=[{:?}, {:?}], xdot=[{:?}, {:?}], pa=[{:?}, {:?}], pb=[{:?}, {:?}], p_supply={:?})",
            m.x[0], m.x[1], m.xdot[0], m.xdot[1], m.pa[0], m.pa[1], m.pb[0], m.pb[1], m.p_supply
        )
    }
}

/// A measurement from a `Measurement`, a dict or any object with the
/// attributes `x`, `xdot`, `pa`, `pb` and optionally `p_supply` (default:
/// `default_supply`).
pub fn extract_measurement(
    obj: &Bound<'_, PyAny>,
    default_supply: f64,
) -> PyResult<Measurement<f64, 2>> {
    if let Ok(m) = obj.cast::<PyMeasurement>() {
        return Ok(m.get().inner);
    }
    let dict = obj.cast::<PyDict>().ok();
    if dict.is_none() && obj.is_instance_of::<PyString>() {
        return Err(type_error("measurement: expected a pneu.Measurement, a dict or an object with x, xdot, pa, pb, got str"));
    }
    let get = |k: &str| -> PyResult<Option<Bound<'_, PyAny>>> {
        match &dict {
            Some(d) => d.get_item(k),
            None => obj.getattr_opt(k),
        }
    };
    let need = |k: &str| -> PyResult<[f64; 2]> {
        let v = get(k)?.ok_or_else(|| {
            type_error(format!(
                "measurement: expected a pneu.Measurement, a dict or an object with x, xdot, pa, pb (and optionally p_supply); {} has no `{k}`",
                type_name(obj)
            ))
        })?;
        axes(&v, format_args!("measurement.{k}"))
    };
    let x = need("x")?;
    let xdot = need("xdot")?;
    let pa = need("pa")?;
    let pb = need("pb")?;
    let p_supply = match get("p_supply")? {
        Some(v) if !v.is_none() => float(&v, "measurement.p_supply")?,
        _ => default_supply,
    };
    Ok(Measurement {
        x: x.into(),
        xdot: xdot.into(),
        pa: pa.into(),
        pb: pb.into(),
        p_supply,
    })
}

/// A rig configuration from a preset name or a `RigConfig`.
pub fn extract_rig_config(
    obj: &Bound<'_, PyAny>,
) -> PyResult<(
    pneu_model::RigConfig<f64, 2>,
    Option<pneu::runner::RigPreset>,
)> {
    if let Ok(c) = obj.cast::<PyRigConfig>() {
        return Ok((c.borrow().inner, None));
    }
    if let Ok(s) = obj.extract::<String>() {
        let p = rig_preset(&s)?;
        return Ok((p.config(1e-3), Some(p)));
    }
    Err(type_error(format!(
        "rig: expected a preset name (paper-like, ideal, harsh) or a pneu.RigConfig, got {}",
        type_name(obj)
    )))
}

/// A noise seed (a non-negative int below 2**64).
pub fn extract_seed(obj: &Bound<'_, PyAny>) -> PyResult<u64> {
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(type_error("seed: expected an int, got bool"));
    }
    let v: i128 = obj
        .extract()
        .map_err(|_| type_error(format!("seed: expected an int, got {}", type_name(obj))))?;
    u64::try_from(v).map_err(|_| value_error(format!("seed: must be in [0, 2**64), got {v}")))
}

/// The simulated two-axis rig (docs/model.md §2.7): two rodless cylinders with
/// proportional valves, ideal-gas chambers, Stribeck stick-slip friction,
/// spool dynamics, inelastic end stops and seeded sensor noise.
///
/// `Rig(config="paper-like", seed=1, ts=None, **fields)`: a preset name
/// (`"paper-like"`, `"ideal"`, `"harsh"`) or a `RigConfig`; keyword
/// arguments change fields of the configuration (`mass=[2.7, 2.5]`,
/// `pressure_noise=0`); `ts` replaces the configuration's period.
#[pyclass(module = "pneu._pneu", name = "Rig")]
pub struct PyRig {
    rig: Rig<f64, 2>,
    load: [f64; 2],
    seed: u64,
}

#[pymethods]
impl PyRig {
    #[new]
    #[pyo3(signature = (config = None, seed = None, ts = None, **kwargs))]
    fn py_new(
        py: Python<'_>,
        config: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
        ts: Option<&Bound<'_, PyAny>>,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let (mut cfg, _) = match config {
            Some(c) => extract_rig_config(c)?,
            None => (pneu_model::RigConfig::paper_like(), None),
        };
        if let Some(kw) = kwargs {
            cfg = crate::config::apply(
                &cfg,
                &crate::config::flatten::<crate::config::RigCfg>(kw)?,
                pyo3::exceptions::PyTypeError::new_err,
            )?;
        }
        if let Some(ts) = ts {
            if !ts.is_none() {
                cfg.ts = float(ts, "ts")?;
            }
        }
        let seed = match seed {
            Some(s) if !s.is_none() => extract_seed(s)?,
            _ => 1,
        };
        let _ = py;
        let rig = Rig::new(cfg, seed).map_err(|e| value_error(format!("RigConfig: {e}")))?;
        Ok(Self {
            rig,
            load: [0.0; 2],
            seed,
        })
    }

    /// Advance one period `ts` with valve commands `u` (V, one per axis,
    /// inside the valve's range [0, 10] V). A non-finite command or one
    /// outside the range raises ValueError naming the axis (the Rust rig
    /// itself clamps and centres on NaN; from Python such a command is a
    /// caller's mistake).
    fn step(&mut self, u: &Bound<'_, PyAny>) -> PyResult<()> {
        let u = axes(u, "commands")?;
        let v = self.rig.config().model.valve;
        for (i, x) in u.iter().enumerate() {
            if !x.is_finite() {
                return Err(value_error(format!(
                    "commands[{i}] = {x}: a valve command must be finite"
                )));
            }
            if *x < v.command_min - 1e-9 || *x > v.command_max + 1e-9 {
                return Err(value_error(format!(
                    "commands[{i}] = {x} V is outside the valve's range [{}, {}] V",
                    v.command_min, v.command_max
                )));
            }
        }
        self.rig.step(&Vector2::from(u));
        Ok(())
    }

    /// What the sensors read now (draws sensor noise).
    fn measure(&mut self) -> PyMeasurement {
        PyMeasurement {
            inner: self.rig.measure(),
        }
    }

    /// The true signals, without sensor noise.
    fn truth(&self) -> PyMeasurement {
        PyMeasurement {
            inner: self.rig.truth(),
        }
    }

    /// Back to the initial state (pistons at rest at their initial
    /// positions, chambers at the leakage equilibrium, no load, noise
    /// restarted from the seed).
    fn reset(&mut self) {
        self.rig.reset();
        self.load = [0.0; 2];
    }

    /// External load force F_L per axis, N (a positive load pushes towards
    /// -x).
    #[getter]
    fn get_load_force<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        array(py, &self.load)
    }

    #[setter]
    fn set_load_force(&mut self, f: &Bound<'_, PyAny>) -> PyResult<()> {
        let f = axes(f, "load_force")?;
        self.rig.set_load_force(Vector2::from(f));
        self.load = f;
        Ok(())
    }

    /// Change the true per-axis parameters or the supply pressure of the
    /// running rig without a reset (`rig.set_truth(coulomb=[80, 90],
    /// mass=3.0, supply_pressure=6e5)`): the same field names as
    /// `RigConfig`, validated (ValueError naming the field; a rejected set
    /// changes nothing); only per-axis truth fields (mass, friction, valve
    /// gain and dynamics, initial position) and `supply_pressure` (Pa
    /// absolute) can change on a running rig.
    #[pyo3(signature = (**kwargs))]
    fn set_truth(&mut self, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
        let Some(kw) = kwargs else {
            return Ok(());
        };
        let old = *self.rig.config();
        let new = crate::config::apply(
            &old,
            &crate::config::flatten::<crate::config::RigCfg>(kw)?,
            pyo3::exceptions::PyTypeError::new_err,
        )?;
        let mut rest = new;
        rest.axes = old.axes;
        rest.model.supply_pressure = old.model.supply_pressure;
        if rest != old {
            return Err(value_error(
                "set_truth changes per-axis truth fields and supply_pressure only (mass, viscous, coulomb, stiction, stribeck_velocity, friction, valve_gain, spool_dynamics, valve_frequency, valve_damping, initial_position, supply_pressure); build a new pneu.Rig for the others",
            ));
        }
        // Both changes or neither.
        let mut next = self.rig.clone();
        next.set_supply_pressure(new.model.supply_pressure)
            .and_then(|()| next.set_axis_truth(new.axes))
            .map_err(|e| value_error(format!("RigConfig: {e}")))?;
        self.rig = next;
        Ok(())
    }

    /// Hold axis `axis` (0 or 1) where it is (an obstacle) until released.
    fn set_blocked(&mut self, axis: usize, blocked: bool) -> PyResult<()> {
        check_axis(axis)?;
        self.rig.set_blocked(axis, blocked);
        Ok(())
    }

    /// Put axis `axis` at rest at `x` with chamber pressures `pa`, `pb`.
    fn set_axis_at_rest(&mut self, axis: usize, x: f64, pa: f64, pb: f64) -> PyResult<()> {
        check_axis(axis)?;
        if !(x.is_finite() && pa > 0.0 && pb > 0.0 && pa.is_finite() && pb.is_finite()) {
            return Err(value_error(
                "set_axis_at_rest: x must be finite and pa, pb positive and finite",
            ));
        }
        self.rig.set_axis_at_rest(axis, x, pa, pb);
        Ok(())
    }

    /// The true state of axis `axis` as a dict (x, xdot, pa, pb, ma, mb,
    /// ta, tb, spool, air_in, air_out, stuck).
    fn axis<'py>(&self, py: Python<'py>, axis: usize) -> PyResult<Bound<'py, PyDict>> {
        check_axis(axis)?;
        let s = self
            .rig
            .axis(axis)
            .ok_or_else(|| value_error("axis out of range"))?;
        let d = PyDict::new(py);
        d.set_item("x", s.x)?;
        d.set_item("xdot", s.xdot)?;
        d.set_item("pa", s.pa)?;
        d.set_item("pb", s.pb)?;
        d.set_item("ma", s.ma)?;
        d.set_item("mb", s.mb)?;
        d.set_item("ta", s.ta)?;
        d.set_item("tb", s.tb)?;
        d.set_item("spool", s.spool)?;
        d.set_item("air_in", s.air_in)?;
        d.set_item("air_out", s.air_out)?;
        d.set_item("stuck", s.stuck)?;
        Ok(d)
    }

    /// Simulated time since reset, s.
    #[getter]
    fn time(&self) -> f64 {
        self.rig.time()
    }

    /// Periods stepped since reset.
    #[getter]
    fn steps(&self) -> u64 {
        self.rig.steps()
    }

    /// The period of one step, s.
    #[getter]
    fn ts(&self) -> f64 {
        self.rig.config().ts
    }

    /// The noise seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }

    /// Air taken from the supply since reset by both axes, kg.
    #[getter]
    fn air_consumed(&self) -> f64 {
        self.rig.air_consumed()
    }

    /// Half the stroke, m (the end stops are at +-half_stroke).
    #[getter]
    fn half_stroke(&self) -> f64 {
        self.rig.config().model.cylinder.half_stroke()
    }

    /// The chamber pressure an idle chamber settles at, Pa.
    #[getter]
    fn leakage_equilibrium_pressure(&self) -> f64 {
        self.rig.leakage_equilibrium_pressure()
    }

    /// A copy of the configuration (changing it does not change the rig:
    /// build a new `Rig(config)`).
    #[getter]
    fn config(&self) -> PyRigConfig {
        PyRigConfig::read_only(
            *self.rig.config(),
            "this is a read-only copy of the rig's configuration: changing it would not change \
the rig; edit cfg = rig.config.copy() and build pneu.Rig(cfg) (or pass fields: \
pneu.Rig(mass=[2.7, 2.5]))",
        )
    }

    fn __repr__(&self) -> String {
        format!(
            "Rig(seed={}, ts={:?}, t={:?} s, x=[{:?}, {:?}])",
            self.seed,
            self.rig.config().ts,
            self.rig.time(),
            self.rig.truth().x[0],
            self.rig.truth().x[1]
        )
    }
}

fn check_axis(axis: usize) -> PyResult<()> {
    if axis < 2 {
        Ok(())
    } else {
        Err(value_error(format!("axis must be 0 or 1, got {axis}")))
    }
}
