//! Identification of a two-chamber pneumatic axis through the controller's
//! measurement / command interface ([`AxisIo`]): the same code runs on the
//! simulated rig ([`crate::axis_io::SimulatedRig`]) and, through a pair of
//! Python callbacks, on a real one.
//!
//! [`identify`] first runs the plumbing check ([`crate::plumbing`]) and
//! refuses a miswired rig ([`IdentifyError::Plumbing`], naming the axis and
//! the fault). Then, one axis at a time (the others centred), under the
//! [`Supervisor`] (every axis inside `+-window` of mid-stroke, default
//! +-50 mm, or all valves are centred and the run aborts; commands bounded
//! to `null +- max_offset`, default 1.5 V):
//!
//! | phase | excitation | identifies | why it is safe |
//! |---|---|---|---|
//! | centre | PD position loop (+-1 V) to mid-stroke, then 0.3 s centred | - | stops within 10 mm of mid-stroke, or a named error |
//! | quiet | 0.15 s centred | noise levels; the supply pressure where sensed (mean) | no flow but leakage |
//! | valve pulses | 8 pulse pairs: `+-d` V (0.5 ... 1.5 V) for 4-12 periods, the opposite for as long, 40 periods centred | spool natural frequency and damping, dead time, valve null and gain (and the supply pressure where it is not sensed) | the pressure-difference force stays below ~25 N: the piston stays stuck (a pulse in which it moved is dropped) |
//!
//! About 5.5-7 s per axis; docs/identify.md has the measured accuracy.
//! | breakaway ramps | a force loop ramps `A (p_a - p_b)` at 400 N/s, once each way, until the piston moves 20 um | static friction (and a constant load) | as soon as the piston moves a PD loop catches it (a centred valve would lock the breakaway force in) |
//! | motion | PD loop on a reference of steps (+-20 mm, 0.2 s each) and sines (15 mm at 1, 2, 3 Hz, 0.7 s each) | moving mass, viscous and Coulomb friction | the reference stays within +-20 mm, the command within the bound |
//!
//! **Valve, dead time, null, gain.** While the piston is stuck the chamber
//! pressures are driven by the valve alone: their rate is the orifice flow
//! through the spool's opening, so the pressure response to short command
//! pulses shows the spool's motion. The fit is grey-box: a one-axis
//! `pneu_model::Rig` (the same flow law, valve table, chamber and heat
//! models the simulated rig uses; nothing is re-derived) with the piston
//! held, started from the measured pressures, is driven with the recorded
//! commands, and its pressures are compared with the measured ones `d`
//! periods later. Nelder-Mead over (natural frequency, damping, gain,
//! null[, supply]) for every dead time `d = 0..=max_dead_time`; the dead
//! time with the least squared residual wins (its contrast, the second
//! best's residual over the best's, is reported). A command applied in
//! period k first shows in the measurement of period `k + 1 + d`: the
//! dead time counts the periods beyond the one of the sample-and-hold.
//! Per-segment pressure offsets are removed (the measured start pressures
//! are noisy).
//!
//! **Friction and mass.** Over windows of 10 periods in which the
//! piston slides one way faster than 30 mm/s (three Stribeck velocities
//! of the simulated rig: the Stribeck term is below 1e-4 of its size), the
//! force balance integrated over the window is linear in the unknowns:
//! `M (v(t1) - v(t0)) + b (x(t1) - x(t0)) + F_c s (t1 - t0) + F_0 (t1 - t0)
//! = int A (p_a - p_b) dt`, with `s` the sign of the motion and `F_0` a
//! constant load (gravity on an inclined axis, a cable). Integrating
//! instead of differentiating keeps the sensor noise out of the
//! acceleration. Least squares; standard errors from the residuals.
//! The breakaway force is `A (p_a - p_b)` in the last period before the
//! piston had moved 6 um, once each way: half their difference is the
//! static friction, half their sum the constant load.
//!
//! **Supply.** Where the supply pressure is sensed its mean over the quiet
//! phase. Where it is not, it is a parameter of the valve fit: the filling
//! chamber's rate scales with the supply pressure, the venting one's with
//! its own (measured) pressure, so gain and supply separate. The
//! textbook method (a chamber open to the supply, settled) needs the piston
//! held against an end stop or a force above the breakaway: not within a
//! +-50 mm window.
//!
//! **Uncertainties** are one standard error: for the valve parameters
//! from the Gauss-Newton covariance `s^2 (J^T J)^-1` of the pressure fit,
//! for mass and friction from the regression's, for the breakaway from
//! the two directions' spread and the ramp's force step; each is raised to
//! a floor for what the statistics cannot see (the model's structure:
//! docs/identify.md gives the floors and the coverage measured on the
//! family).

use crate::axis_io::{AxisIo, SimulatedRig, Stop, Supervisor};
use crate::plumbing::{self, CheckError, Fault, PlumbingReport};
use nalgebra::{SMatrix, SVector, Vector1};
use pneu_model::{Rig, RigConfig, Sensors};
use std::fmt;

/// A value with its uncertainty (one standard error).
#[derive(Copy, Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Estimate {
    /// The estimate.
    pub value: f64,
    /// Its standard error (same unit).
    pub sigma: f64,
}

impl Estimate {
    fn new(value: f64, sigma: f64) -> Self {
        Self { value, sigma }
    }

    /// `sigma` raised to at least `rel * |value|` and `abs`.
    fn floor(self, rel: f64, abs: f64) -> Self {
        let s = if self.sigma.is_finite() {
            self.sigma
        } else {
            f64::INFINITY
        };
        Self::new(self.value, s.max(rel * self.value.abs()).max(abs))
    }
}

/// Options of the identification run.
#[derive(Copy, Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IdentifyOptions {
    /// Half width of the stroke window around mid-stroke, m.
    pub window: f64,
    /// Largest command offset from the valve's centre, V.
    pub max_offset: f64,
    /// Largest dead time tried, periods.
    pub max_dead_time: usize,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        Self {
            window: 0.05,
            max_offset: 1.5,
            max_dead_time: 3,
        }
    }
}

impl IdentifyOptions {
    /// Check every field against the rig's half stroke (names the field).
    pub fn validate(&self, half_stroke: f64) -> Result<(), String> {
        if !(self.window >= 0.03 && self.window < half_stroke - 0.01) {
            return Err(format!(
                "window: must be in [0.03, {:.3}) m (the reference uses +-25 mm), got {}",
                half_stroke - 0.01,
                self.window
            ));
        }
        if !(self.max_offset >= 1.0 && self.max_offset <= 5.0) {
            return Err(format!(
                "max_offset: must be in [1, 5] V (the pulses use 1.5 V), got {}",
                self.max_offset
            ));
        }
        if self.max_dead_time > 8 {
            return Err(format!(
                "max_dead_time: at most 8 periods, got {}",
                self.max_dead_time
            ));
        }
        Ok(())
    }
}

/// What was identified on one axis.
#[derive(Copy, Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AxisIdentified {
    /// Spool natural frequency, Hz.
    pub valve_frequency: Estimate,
    /// Spool damping ratio.
    pub valve_damping: Estimate,
    /// Flow gain relative to the nominal valve table.
    pub valve_gain: Estimate,
    /// Command of zero flow (the valve's null), V.
    pub valve_null: Estimate,
    /// Dead time, whole periods beyond the sample-and-hold's one.
    pub dead_time: usize,
    /// Residual of the second-best dead time over the best's (> 1; the
    /// larger, the clearer).
    pub dead_time_contrast: f64,
    /// The same as a likelihood-ratio statistic: the second-best dead
    /// time's residual minus the best's, over the fit's noise variance
    /// (chi-square with about one degree of freedom under the second-best:
    /// above ~10 the data decide).
    pub dead_time_chi2: f64,
    /// Moving mass including payload, kg.
    pub mass: Estimate,
    /// Viscous friction b, N s/m.
    pub viscous: Estimate,
    /// Coulomb friction F_c, N.
    pub coulomb: Estimate,
    /// Static (breakaway) friction F_s, N.
    pub stiction: Estimate,
    /// A constant load on the axis, N (positive pushes towards +x).
    pub load: Estimate,
    /// The supply pressure from this axis' pressure fit, Pa (None where
    /// the supply is sensed: then it is not fitted).
    pub supply_fit: Option<Estimate>,
    /// Periods the axis' experiment took.
    pub periods: usize,
    /// Windows of the force-balance regression.
    pub motion_windows: usize,
}

/// Where the supply pressure came from.
#[derive(Copy, Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SupplySource {
    /// The supply pressure sensor (mean over the quiet phases).
    Sensor,
    /// The chamber-pressure fits of the axes (their mean).
    Chambers,
}

/// The result of [`identify`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IdentifiedRig {
    /// Per axis.
    pub axes: Vec<AxisIdentified>,
    /// Supply pressure, Pa absolute.
    pub supply_pressure: Estimate,
    /// Where it came from.
    pub supply_source: SupplySource,
    /// The plumbing check that preceded the run.
    pub plumbing: PlumbingReport,
    /// Periods of the whole run (check included).
    pub periods: usize,
    /// The period, s.
    pub ts: f64,
}

impl IdentifiedRig {
    /// The largest dead time of the axes, periods (the rig's measurement
    /// delay, for a simulation of the identified rig).
    pub fn dead_time(&self) -> usize {
        self.axes.iter().map(|a| a.dead_time).max().unwrap_or(0)
    }

    /// `nominal` (geometry, gas, valve table, sensors) with the identified
    /// values: per axis mass, viscous, Coulomb and static friction (at
    /// least the Coulomb), valve gain, natural frequency and damping; the
    /// supply pressure; the valve table's centre at the axes' mean null
    /// (the rig model has one table for all axes). The dead time is not
    /// part of a `RigConfig`: see [`IdentifiedRig::dead_time`].
    pub fn to_rig_config<const N: usize>(
        &self,
        nominal: &RigConfig<f64, N>,
    ) -> Result<RigConfig<f64, N>, String> {
        if self.axes.len() != N {
            return Err(format!(
                "axes: identified {} axes, the rig has {N}",
                self.axes.len()
            ));
        }
        let mut c = *nominal;
        c.model.supply_pressure = self.supply_pressure.value;
        c.model.valve.centre = self.axes.iter().map(|a| a.valve_null.value).sum::<f64>() / N as f64;
        for (t, a) in c.axes.iter_mut().zip(self.axes.iter()) {
            t.mass = a.mass.value;
            t.viscous = a.viscous.value.max(0.0);
            t.coulomb = a.coulomb.value.max(0.0);
            t.stiction = a.stiction.value.max(t.coulomb);
            t.valve_gain = a.valve_gain.value;
            t.valve_frequency = a.valve_frequency.value;
            t.valve_damping = a.valve_damping.value;
            t.spool_dynamics = true;
            t.initial_position = 0.0;
        }
        c.validate().map_err(|e| format!("identified rig: {e}"))?;
        Ok(c)
    }
}

/// Why [`identify`] gave no result.
#[derive(Clone, Debug, PartialEq)]
pub enum IdentifyError {
    /// An option is out of range (names the field).
    Options(String),
    /// The plumbing check found a fault: the rig is not identified.
    Plumbing {
        /// Axis, 0-based.
        axis: usize,
        /// The fault.
        fault: Fault,
    },
    /// The plumbing check could not run.
    Check(CheckError),
    /// The supervisor stopped the run.
    Stopped(Stop),
    /// A phase did not yield what it identifies.
    Failed {
        /// Axis, 0-based.
        axis: usize,
        /// What failed.
        what: String,
    },
}

impl fmt::Display for IdentifyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IdentifyError::Options(e) => write!(f, "identify options: {e}"),
            IdentifyError::Plumbing { axis, fault } => write!(
                f,
                "axis {}: {fault}: refusing to identify (or enable) this rig",
                axis + 1
            ),
            IdentifyError::Check(e) => write!(f, "{e}"),
            IdentifyError::Stopped(s) => write!(f, "identification stopped: {s}"),
            IdentifyError::Failed { axis, what } => write!(f, "axis {}: {what}", axis + 1),
        }
    }
}

impl std::error::Error for IdentifyError {}

impl From<Stop> for IdentifyError {
    fn from(s: Stop) -> Self {
        IdentifyError::Stopped(s)
    }
}

/// Uncertainty floors (relative) for what the statistics do not see.
const FLOOR_FREQUENCY: f64 = 0.04;
const FLOOR_DAMPING: f64 = 0.05;
const FLOOR_GAIN: f64 = 0.02;
const FLOOR_MASS: f64 = 0.02;
const FLOOR_FRICTION: f64 = 0.03;
const FLOOR_SUPPLY: f64 = 0.003;

/// Run the plumbing check, then identify every axis of `io`. `datasheet`
/// gives what is not identified (cylinder geometry, gas, heat transfer,
/// the valve table's shape, the period); its per-axis values are not used.
pub fn identify<const N: usize, IO: AxisIo<N> + ?Sized>(
    io: &mut IO,
    datasheet: &RigConfig<f64, N>,
    options: &IdentifyOptions,
) -> Result<IdentifiedRig, IdentifyError> {
    let half = datasheet.model.cylinder.half_stroke();
    options.validate(half).map_err(IdentifyError::Options)?;
    let ts = io.ts();
    if !((ts - datasheet.ts).abs() <= 1e-9 * datasheet.ts.abs()) {
        return Err(IdentifyError::Options(format!(
            "ts: the rig's period {ts} s differs from the datasheet's {} s",
            datasheet.ts
        )));
    }
    let centre = SVector::<f64, N>::repeat(datasheet.model.valve.centre);
    let area = datasheet.model.cylinder.area;
    let report = plumbing::check(io, centre, options.window, area).map_err(IdentifyError::Check)?;
    if let Some((axis, fault)) = report.first_fault() {
        return Err(IdentifyError::Plumbing { axis, fault });
    }
    let mut periods = report.periods;
    let mut sup = Supervisor::new(io, centre, options.window, options.max_offset);
    let map = &datasheet.model.valve;
    sup.overlap = map
        .offsets()
        .iter()
        .zip(map.areas())
        .filter(|(_, a)| **a <= map.areas()[0])
        .map(|(o, _)| *o)
        .fold(0.0, f64::max);
    let mut axes = Vec::with_capacity(N);
    let mut supply_samples = Vec::new();
    for axis in 0..N {
        sup.clear();
        let a = identify_axis(&mut sup, axis, datasheet, options, &mut supply_samples)?;
        periods += sup.u.len();
        axes.push(a);
    }
    let (supply_pressure, supply_source) = if supply_samples.len() > 10 {
        let (m, s) = mean_sd(&supply_samples);
        (
            Estimate::new(m, s / (supply_samples.len() as f64).sqrt()).floor(FLOOR_SUPPLY, 0.0),
            SupplySource::Sensor,
        )
    } else {
        let fits: Vec<Estimate> = axes.iter().filter_map(|a| a.supply_fit).collect();
        let w: f64 = fits.iter().map(|e| 1.0 / (e.sigma * e.sigma)).sum();
        let m = fits
            .iter()
            .map(|e| e.value / (e.sigma * e.sigma))
            .sum::<f64>()
            / w;
        (
            Estimate::new(m, (1.0 / w).sqrt()).floor(FLOOR_SUPPLY, 0.0),
            SupplySource::Chambers,
        )
    };
    Ok(IdentifiedRig {
        axes,
        supply_pressure,
        supply_source,
        plumbing: report,
        periods,
        ts,
    })
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0).max(1.0);
    (m, var.sqrt())
}

/// PD loop on position, V per m and V per m/s.
const KP: f64 = 60.0;
const KD: f64 = 5.0;
/// The PD loop of the motion phase.
const KP_MOTION: f64 = 100.0;
const KD_MOTION: f64 = 3.0;

/// Mid-stroke within this, m, counts as centred.
const CENTRED: f64 = 1e-2;

/// Bring `axis` to mid-stroke (PD loop, +-1 V) and hold the valve centred
/// for `hold` periods.
fn centre_axis<const N: usize, IO: AxisIo<N> + ?Sized>(
    sup: &mut Supervisor<'_, N, IO>,
    axis: usize,
    null: f64,
    hold: usize,
) -> Result<(), IdentifyError> {
    let mut calm = 0usize;
    let first = sup.read_last_x(axis);
    let lap = 0.8 * sup.overlap;
    if first.map(|x| x.abs() > CENTRED).unwrap_or(true) {
        let mut x_end = 0.0;
        let mut done = false;
        sup.run(axis, 1500, |_, m| {
            let (x, v) = (m.x[axis], m.xdot[axis]);
            if v.abs() < 0.005 {
                calm += 1;
            } else {
                calm = 0;
            }
            x_end = x;
            done = (calm >= 30 && x.abs() < CENTRED) || (calm >= 150 && x.abs() < 2.0 * CENTRED);
            (null + position_loop(-x, v, KP, KD, lap), !done)
        })
        .map_err(IdentifyError::Stopped)?;
        if !done && x_end.abs() > 2.0 * CENTRED {
            return Err(IdentifyError::Failed {
                axis,
                what: format!(
                    "centring: the piston stays at {:.1} mm (stick-slip or a load the +-1 V loop cannot hold)",
                    x_end * 1e3
                ),
            });
        }
    }
    sup.run(axis, hold, |_, _| (null, true))
        .map_err(IdentifyError::Stopped)?;
    Ok(())
}

/// The PD position loop of the experiment: `kp e - kd v` plus most of the
/// valve's overlap in the direction it pushes (commands inside the overlap
/// move nothing), clamped to +-1 V; nothing inside 1 mm at rest.
fn position_loop(e: f64, v: f64, kp: f64, kd: f64, lap: f64) -> f64 {
    if e.abs() < 1e-3 && v.abs() < 0.01 {
        return 0.0;
    }
    let pd = kp * e - kd * v;
    (pd + lap * pd.signum()).clamp(-1.0, 1.0)
}

impl<const N: usize, IO: AxisIo<N> + ?Sized> Supervisor<'_, N, IO> {
    fn read_last_x(&self, axis: usize) -> Option<f64> {
        self.m.last().map(|m| m.x[axis])
    }
}

/// One pulse segment of the valve phase: log indices.
#[derive(Copy, Clone, Debug)]
struct Segment {
    /// First period of the pulse.
    start: usize,
    /// Periods modelled.
    len: usize,
    /// Start state: position, pressures.
    x: f64,
    pa: f64,
    pb: f64,
}

fn identify_axis<const N: usize, IO: AxisIo<N> + ?Sized>(
    sup: &mut Supervisor<'_, N, IO>,
    axis: usize,
    datasheet: &RigConfig<f64, N>,
    options: &IdentifyOptions,
    supply_samples: &mut Vec<f64>,
) -> Result<AxisIdentified, IdentifyError> {
    let c0 = sup.centre[axis];
    let area = datasheet.model.cylinder.area;
    centre_axis(sup, axis, c0, 300)?;
    // Quiet phase.
    let q0 = sup.m.len();
    sup.run(axis, 150, |_, _| (c0, true))?;
    for m in &sup.m[q0..] {
        if m.p_supply.is_finite() && m.p_supply > 0.0 {
            supply_samples.push(m.p_supply);
        }
    }
    let sensed = sup.m[q0..]
        .iter()
        .all(|m| m.p_supply.is_finite() && m.p_supply > 0.0);
    let supply_now = if sensed {
        Some(mean_sd(&sup.m[q0..].iter().map(|m| m.p_supply).collect::<Vec<_>>()).0)
    } else {
        None
    };
    // Valve pulses.
    let pulses: [(f64, usize); 8] = [
        (0.7, 8),
        (-0.7, 8),
        (1.0, 6),
        (-1.0, 6),
        (0.5, 12),
        (-0.5, 12),
        (1.5, 4),
        (-1.5, 4),
    ];
    let tail = 30usize;
    let mut segments = Vec::new();
    for (d, n_on) in pulses {
        let pre = sup.m.len();
        sup.run(axis, 20, |_, _| (c0, true))?;
        let w = &sup.m[pre + 10..pre + 20];
        let avg = |f: &dyn Fn(&pneu_model::Measurement<f64, N>) -> f64| {
            w.iter().map(f).sum::<f64>() / w.len() as f64
        };
        let seg = Segment {
            start: sup.m.len(),
            len: 2 * n_on + tail,
            x: avg(&|m| m.x[axis]),
            pa: avg(&|m| m.pa[axis]),
            pb: avg(&|m| m.pb[axis]),
        };
        sup.run(axis, 2 * n_on + 40, |k, _| {
            let u = if k < n_on {
                c0 + d
            } else if k < 2 * n_on {
                c0 - d
            } else {
                c0
            };
            (u, true)
        })?;
        // A segment in which the piston moved is not a held-piston record.
        let moved = sup.m[seg.start..seg.start + seg.len]
            .iter()
            .any(|m| (m.x[axis] - seg.x).abs() > 5e-5);
        if !moved {
            segments.push(seg);
        }
    }
    if segments.len() < 4 {
        return Err(IdentifyError::Failed {
            axis,
            what: format!(
                "valve pulses: the piston moved in {} of 8 pulses (static friction below ~25 N?)",
                8 - segments.len()
            ),
        });
    }
    let valve = fit_valve(
        &sup.m,
        &sup.u,
        &segments,
        axis,
        datasheet,
        supply_now,
        options.max_dead_time,
    )
    .ok_or_else(|| IdentifyError::Failed {
        axis,
        what: "valve fit did not converge".into(),
    })?;
    let null = valve.null.value;
    // Breakaway ramps, one each way.
    let mut breakaway = [0.0f64; 2];
    let mut steps = [0.0f64; 2];
    for (j, s) in [1.0f64, -1.0].into_iter().enumerate() {
        centre_axis(sup, axis, null, 200)?;
        let from = sup.m.len();
        let (x0, f0) = {
            let w = &sup.m[from - 20..from];
            (
                w.iter().map(|m| m.x[axis]).sum::<f64>() / 20.0,
                w.iter()
                    .map(|m| area * (m.pa[axis] - m.pb[axis]))
                    .sum::<f64>()
                    / 20.0,
            )
        };
        let rate = 400.0 * sup.ts();
        let mut found = None;
        let mut last_still = f0;
        let mut prev_still = f0;
        let n = sup.run(axis, 1500, |k, m| {
            let f = area * (m.pa[axis] - m.pb[axis]);
            let dx = (m.x[axis] - x0).abs();
            if dx <= 6e-6 {
                prev_still = last_still;
                last_still = f;
            }
            if dx > 2e-5 {
                found = Some((last_still, (last_still - prev_still).abs()));
                return (null, false);
            }
            let fref = f0 + s * rate * k as f64;
            let u = null + s * 0.2 + 0.004 * (fref - f);
            (u.clamp(null - 1.0, null + 1.0), true)
        })?;
        let Some((f, step)) = found else {
            return Err(IdentifyError::Failed {
                axis,
                what: format!(
                    "breakaway ramp ({}): no motion after {n} periods, {:.0} N",
                    if s > 0.0 { "+" } else { "-" },
                    rate * n as f64 / sup.ts() * sup.ts()
                ),
            });
        };
        breakaway[j] = f;
        steps[j] = step;
        // Catch the piston: a centred valve would lock the breakaway force
        // in the chambers and let it run.
        let lap = 0.8 * sup.overlap;
        sup.run(axis, 150, |_, m| {
            let u = position_loop(x0 - m.x[axis], m.xdot[axis], KP, KD, lap);
            (null + u, true)
        })?;
    }
    let stiction_v = 0.5 * (breakaway[0] - breakaway[1]);
    let load_b = 0.5 * (breakaway[0] + breakaway[1]);
    let stiction = Estimate::new(stiction_v, (load_b.abs() + steps[0].max(steps[1])).max(1.0))
        .floor(FLOOR_FRICTION, 0.0);
    // Motion.
    centre_axis(sup, axis, null, 100)?;
    let m0 = sup.m.len();
    let ts = sup.ts();
    let reference = move |t: f64| -> f64 {
        // Steps of +-20 mm, 0.2 s each, for 0.8 s; then 15 mm sines at 1,
        // 2 and 3 Hz, 0.7 s each; then back to 0.
        let a = 0.02;
        if t < 0.8 {
            let k = (t / 0.2) as usize;
            if k % 2 == 0 {
                a
            } else {
                -a
            }
        } else if t < 2.9 {
            let tt = t - 0.8;
            let f = 1.0 + (tt / 0.7).floor();
            0.015 * (2.0 * std::f64::consts::PI * f * tt).sin()
        } else {
            0.0
        }
    };
    let max_off = options.max_offset;
    let lap = 0.8 * sup.overlap;
    sup.run(axis, 3000, |k, m| {
        let r = reference(k as f64 * ts);
        let pd = KP_MOTION * (r - m.x[axis]) - KD_MOTION * m.xdot[axis];
        let u = null + (pd + lap * pd.signum()).clamp(-max_off, max_off);
        (u, true)
    })?;
    let reg =
        regress_motion(&sup.m[m0..], axis, area, ts).ok_or_else(|| IdentifyError::Failed {
            axis,
            what: "motion: too few sliding windows for the force balance".into(),
        })?;
    centre_axis(sup, axis, null, 50)?;
    Ok(AxisIdentified {
        valve_frequency: valve.frequency.floor(FLOOR_FREQUENCY, 0.0),
        valve_damping: valve.damping.floor(FLOOR_DAMPING, 0.0),
        valve_gain: valve.gain.floor(FLOOR_GAIN, 0.0),
        valve_null: valve.null.floor(0.0, 0.01),
        dead_time: valve.dead_time,
        dead_time_contrast: valve.contrast,
        dead_time_chi2: valve.chi2,
        mass: reg.mass.floor(FLOOR_MASS, 0.0),
        viscous: reg.viscous.floor(FLOOR_FRICTION, 1.0),
        coulomb: reg.coulomb.floor(FLOOR_FRICTION, 1.0),
        stiction,
        load: reg.load.floor(0.0, 1.0),
        supply_fit: valve.supply.map(|e| e.floor(FLOOR_SUPPLY, 0.0)),
        periods: sup.u.len(),
        motion_windows: reg.windows,
    })
}

struct ValveFit {
    frequency: Estimate,
    damping: Estimate,
    gain: Estimate,
    null: Estimate,
    supply: Option<Estimate>,
    dead_time: usize,
    contrast: f64,
    chi2: f64,
}

/// The parameters of the valve fit: natural frequency (Hz), damping, gain,
/// null offset from the nominal centre (V), and the supply (Pa) when it is
/// fitted.
fn model_config<const N: usize>(
    datasheet: &RigConfig<f64, N>,
    axis: usize,
    p: &[f64],
    supply: Option<f64>,
) -> Option<RigConfig<f64, 1>> {
    let mut a = datasheet.axes[axis];
    a.valve_frequency = p[0];
    a.valve_damping = p[1];
    a.valve_gain = p[2];
    a.spool_dynamics = true;
    a.initial_position = 0.0;
    let mut model = datasheet.model;
    model.supply_pressure = match supply {
        Some(s) => s,
        None => *p.get(4)?,
    };
    let cfg = RigConfig::<f64, 1> {
        model,
        axes: [a],
        sensors: Sensors::perfect(),
        thermodynamics: datasheet.thermodynamics,
        valve_leakage: datasheet.valve_leakage,
        ts: datasheet.ts,
        max_substep: datasheet.max_substep,
        integrator: datasheet.integrator,
    };
    cfg.validate().ok()?;
    Some(cfg)
}

/// The residuals (Pa) of the held-piston model with parameters `p` and
/// dead time `d`, per-segment offsets removed; None for parameters the
/// rig refuses.
#[allow(clippy::too_many_arguments)]
fn valve_residuals<const N: usize>(
    m: &[pneu_model::Measurement<f64, N>],
    u: &[f64],
    segments: &[Segment],
    axis: usize,
    datasheet: &RigConfig<f64, N>,
    supply: Option<f64>,
    p: &[f64],
    d: usize,
    out: &mut Vec<f64>,
) -> Option<()> {
    out.clear();
    let cfg = model_config(datasheet, axis, p, supply)?;
    let mut rig = Rig::new(cfg, 0).ok()?;
    let shift = p[3];
    for s in segments {
        rig.reset();
        rig.set_axis_at_rest(0, s.x, s.pa, s.pb);
        rig.set_blocked(0, true);
        let first = out.len();
        for j in 0..s.len {
            let k = s.start + j;
            let mk = m.get(k + 1 + d)?;
            rig.step(&Vector1::new(*u.get(k)? - shift));
            let t = rig.truth();
            out.push(mk.pa[axis] - t.pa[0]);
            out.push(mk.pb[axis] - t.pb[0]);
        }
        // Remove the offsets of both channels (noisy start pressures).
        for ch in 0..2 {
            let idx = (first + ch..out.len()).step_by(2);
            let n = idx.len().max(1) as f64;
            let mean = idx.clone().map(|i| out[i]).sum::<f64>() / n;
            for i in idx {
                out[i] -= mean;
            }
        }
    }
    Some(())
}

fn fit_valve<const N: usize>(
    m: &[pneu_model::Measurement<f64, N>],
    u: &[f64],
    segments: &[Segment],
    axis: usize,
    datasheet: &RigConfig<f64, N>,
    supply: Option<f64>,
    max_dead_time: usize,
) -> Option<ValveFit> {
    let fit_supply = supply.is_none();
    let mut buf = Vec::new();
    let sse = |p: &[f64], d: usize, buf: &mut Vec<f64>| -> f64 {
        match valve_residuals(m, u, segments, axis, datasheet, supply, p, d, buf) {
            Some(()) => buf.iter().map(|r| r * r).sum(),
            None => f64::INFINITY,
        }
    };
    let mut x0 = vec![150.0, 0.7, 1.0, 0.0];
    let mut step = vec![60.0, 0.2, 0.15, 0.05];
    if fit_supply {
        x0.push(6e5);
        step.push(0.8e5);
    }
    let mut results: Vec<(f64, Vec<f64>)> = Vec::new();
    for d in 0..=max_dead_time {
        let mut best: Option<(Vec<f64>, f64)> = None;
        for f_start in [110.0, 200.0] {
            let mut s0 = x0.clone();
            s0[0] = f_start;
            let (p, v) = nelder_mead(|p| sse(p, d, &mut buf), &s0, &step, 260);
            // Restart from the optimum (Nelder-Mead stalls in valleys).
            let st: Vec<f64> = step.iter().map(|s| s * 0.3).collect();
            let (p, v2) = nelder_mead(|q| sse(q, d, &mut buf), &p, &st, 160);
            let v = v.min(v2);
            if best.as_ref().map(|b| v < b.1).unwrap_or(true) {
                best = Some((p, v));
            }
        }
        let (p, v) = best?;
        results.push((v, p));
    }
    let (dead_time, (best_sse, p)) = results
        .iter()
        .enumerate()
        .min_by(|a, b| a.1 .0.total_cmp(&b.1 .0))
        .map(|(d, r)| (d, r.clone()))?;
    if !best_sse.is_finite() {
        return None;
    }
    let second = results
        .iter()
        .enumerate()
        .filter(|(d, _)| *d != dead_time)
        .map(|(_, r)| r.0)
        .fold(f64::INFINITY, f64::min);
    // Gauss-Newton covariance at the optimum.
    valve_residuals(
        m, u, segments, axis, datasheet, supply, &p, dead_time, &mut buf,
    )?;
    let n = buf.len();
    let k = p.len();
    let mut cols: Vec<Vec<f64>> = Vec::with_capacity(k);
    for j in 0..k {
        let h = step[j] * 1e-3;
        let mut pp = p.clone();
        pp[j] += h;
        valve_residuals(
            m, u, segments, axis, datasheet, supply, &pp, dead_time, &mut buf,
        )?;
        let rp = buf.clone();
        pp[j] -= 2.0 * h;
        valve_residuals(
            m, u, segments, axis, datasheet, supply, &pp, dead_time, &mut buf,
        )?;
        cols.push((0..n).map(|i| (rp[i] - buf[i]) / (2.0 * h)).collect());
    }
    // J^T J, padded to 5x5 with ones on the unused diagonal.
    let mut jtj = SMatrix::<f64, 5, 5>::identity();
    for a in 0..k {
        for b in 0..k {
            jtj[(a, b)] = cols[a].iter().zip(cols[b].iter()).map(|(x, y)| x * y).sum();
        }
    }
    let s2 = best_sse / (n.saturating_sub(k).max(1)) as f64;
    let cov = jtj.try_inverse()? * s2;
    let se = |j: usize| cov[(j, j)].max(0.0).sqrt();
    Some(ValveFit {
        frequency: Estimate::new(p[0], se(0)),
        damping: Estimate::new(p[1], se(1)),
        gain: Estimate::new(p[2], se(2)),
        null: Estimate::new(datasheet.model.valve.centre + p[3], se(3)),
        supply: if fit_supply {
            Some(Estimate::new(p[4], se(4)))
        } else {
            None
        },
        dead_time,
        contrast: second / best_sse,
        chi2: (second - best_sse) / s2,
    })
}

/// Nelder-Mead minimisation from `x0` with initial steps `step`.
fn nelder_mead<F: FnMut(&[f64]) -> f64>(
    mut f: F,
    x0: &[f64],
    step: &[f64],
    iterations: usize,
) -> (Vec<f64>, f64) {
    let n = x0.len();
    let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(n + 1);
    simplex.push((x0.to_vec(), f(x0)));
    for i in 0..n {
        let mut x = x0.to_vec();
        x[i] += step[i];
        let v = f(&x);
        simplex.push((x, v));
    }
    for _ in 0..iterations {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let centroid: Vec<f64> = (0..n)
            .map(|j| simplex[..n].iter().map(|s| s.0[j]).sum::<f64>() / n as f64)
            .collect();
        let worst = simplex[n].clone();
        let along = |t: f64| -> Vec<f64> {
            (0..n)
                .map(|j| centroid[j] + t * (worst.0[j] - centroid[j]))
                .collect()
        };
        let xr = along(-1.0);
        let fr = f(&xr);
        if fr < simplex[0].1 {
            let xe = along(-2.0);
            let fe = f(&xe);
            simplex[n] = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < simplex[n - 1].1 {
            simplex[n] = (xr, fr);
        } else {
            let (xc, fc) = if fr < worst.1 {
                let x = along(-0.5);
                let v = f(&x);
                (x, v)
            } else {
                let x = along(0.5);
                let v = f(&x);
                (x, v)
            };
            if fc < worst.1.min(fr) {
                simplex[n] = (xc, fc);
            } else {
                let best = simplex[0].0.clone();
                for s in simplex.iter_mut().skip(1) {
                    let x: Vec<f64> = (0..n).map(|j| best[j] + 0.5 * (s.0[j] - best[j])).collect();
                    let v = f(&x);
                    *s = (x, v);
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    let (x, v) = simplex.swap_remove(0);
    (x, v)
}

struct MotionFit {
    mass: Estimate,
    viscous: Estimate,
    coulomb: Estimate,
    load: Estimate,
    windows: usize,
}

/// Window length of the force-balance regression, periods.
const WINDOW: usize = 10;
/// Slowest sliding speed used, m/s.
const SLIDING: f64 = 0.03;

fn regress_motion<const N: usize>(
    m: &[pneu_model::Measurement<f64, N>],
    axis: usize,
    area: f64,
    ts: f64,
) -> Option<MotionFit> {
    let mut rows: Vec<[f64; 4]> = Vec::new();
    let mut rhs: Vec<f64> = Vec::new();
    let mut k = 0;
    while k + WINDOW < m.len() {
        let w = &m[k..=k + WINDOW];
        let s = w[0].xdot[axis].signum();
        let sliding = w
            .iter()
            .all(|q| q.xdot[axis] * s > SLIDING && q.xdot[axis].is_finite());
        if sliding {
            let force: f64 = w
                .iter()
                .enumerate()
                .map(|(i, q)| {
                    let f = area * (q.pa[axis] - q.pb[axis]);
                    if i == 0 || i == WINDOW {
                        0.5 * f
                    } else {
                        f
                    }
                })
                .sum::<f64>()
                * ts;
            let dt = WINDOW as f64 * ts;
            rows.push([
                w[WINDOW].xdot[axis] - w[0].xdot[axis],
                w[WINDOW].x[axis] - w[0].x[axis],
                s * dt,
                dt,
            ]);
            rhs.push(force);
            k += WINDOW;
        } else {
            k += 1;
        }
    }
    let n = rows.len();
    if n < 20 {
        return None;
    }
    let mut ata = SMatrix::<f64, 4, 4>::zeros();
    let mut atb = SVector::<f64, 4>::zeros();
    for (row, y) in rows.iter().zip(rhs.iter()) {
        let a = SVector::<f64, 4>::from_column_slice(row);
        ata += a * a.transpose();
        atb += a * *y;
    }
    let inv = ata.try_inverse()?;
    let theta = inv * atb;
    let sse: f64 = rows
        .iter()
        .zip(rhs.iter())
        .map(|(row, y)| {
            let a = SVector::<f64, 4>::from_column_slice(row);
            let r = y - a.dot(&theta);
            r * r
        })
        .sum();
    let s2 = sse / (n - 4) as f64;
    let se = |j: usize| (inv[(j, j)] * s2).max(0.0).sqrt();
    Some(MotionFit {
        mass: Estimate::new(theta[0], se(0)),
        viscous: Estimate::new(theta[1], se(1)),
        coulomb: Estimate::new(theta[2], se(2)),
        load: Estimate::new(-theta[3], se(3)),
        windows: n,
    })
}

/// Identify a simulated rig: `truth` behind [`SimulatedRig`] with noise
/// seed `seed`, measurement delay `delay` periods and (if `supply_sensed`)
/// a supply sensor. The datasheet is `truth` itself (its geometry, gas and
/// valve table: the per-axis values the run identifies are not read).
pub fn identify_simulated<const N: usize>(
    truth: &RigConfig<f64, N>,
    seed: u64,
    delay: usize,
    supply_sensed: bool,
    options: &IdentifyOptions,
) -> Result<IdentifiedRig, IdentifyError> {
    let mut io = SimulatedRig::new(*truth, seed, delay).map_err(IdentifyError::Options)?;
    if !supply_sensed {
        io = io.without_supply_sensor();
    }
    identify(&mut io, truth, options)
}

/// One row of the report: name, unit, identified, true value.
type Row = (&'static str, &'static str, Estimate, Option<f64>);

/// The true values of a simulated rig beside an identification, per
/// axis.
fn rows<const N: usize>(
    r: &IdentifiedRig,
    truth: Option<(&RigConfig<f64, N>, usize)>,
) -> Vec<Vec<Row>> {
    r.axes
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let t = truth.and_then(|(c, _)| c.axes.get(i).map(|t| (c, t)));
            let dt = truth.map(|(_, d)| d as f64);
            vec![
                (
                    "valve_frequency",
                    "Hz",
                    a.valve_frequency,
                    t.map(|(_, t)| t.valve_frequency),
                ),
                (
                    "valve_damping",
                    "",
                    a.valve_damping,
                    t.map(|(_, t)| t.valve_damping),
                ),
                (
                    "dead_time",
                    "periods",
                    Estimate::new(a.dead_time as f64, 0.0),
                    dt,
                ),
                (
                    "valve_null",
                    "V",
                    a.valve_null,
                    t.map(|(c, _)| c.model.valve.centre),
                ),
                ("valve_gain", "", a.valve_gain, t.map(|(_, t)| t.valve_gain)),
                ("mass", "kg", a.mass, t.map(|(_, t)| t.mass)),
                ("viscous", "N s/m", a.viscous, t.map(|(_, t)| t.viscous)),
                ("coulomb", "N", a.coulomb, t.map(|(_, t)| t.coulomb)),
                ("stiction", "N", a.stiction, t.map(|(_, t)| t.stiction)),
                ("load", "N", a.load, t.map(|_| 0.0)),
                (
                    "supply_pressure",
                    "bar",
                    Estimate::new(
                        r.supply_pressure.value * 1e-5,
                        r.supply_pressure.sigma * 1e-5,
                    ),
                    t.map(|(c, _)| c.model.supply_pressure * 1e-5),
                ),
            ]
        })
        .collect()
}

/// The text table of `pneu identify`: per axis identified +- one standard
/// error, and (for a simulated rig) the true value and the error.
pub fn report_table<const N: usize>(
    r: &IdentifiedRig,
    truth: Option<(&RigConfig<f64, N>, usize)>,
) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "plumbing check: {} ({} periods); whole run, check included: {} periods = {:.1} s; supply from the {}",
        match r.plumbing.first_fault() {
            None => "ok".to_string(),
            Some((i, f)) => format!("axis {}: {f}", i + 1),
        },
        r.plumbing.periods,
        r.periods,
        r.periods as f64 * r.ts,
        match r.supply_source {
            SupplySource::Sensor => "supply sensor",
            SupplySource::Chambers => "chamber pressures (no supply sensor)",
        }
    );
    for (i, axis) in rows(r, truth).into_iter().enumerate() {
        let a = &r.axes[i];
        let _ = writeln!(
            s,
            "\naxis {} ({} periods = {:.1} s; dead time: residual contrast {:.2}, chi2 {:.0}; {} force-balance windows)",
            i + 1,
            a.periods,
            a.periods as f64 * r.ts,
            a.dead_time_contrast,
            a.dead_time_chi2,
            a.motion_windows
        );
        let _ = writeln!(
            s,
            "  {:<22} {:>10} {:>10}  {:>10} {:>8}  {:>6}",
            "quantity", "identified", "+- 1 se", "true", "error", "z"
        );
        for (name, unit, e, t) in axis {
            let label = if unit.is_empty() {
                name.to_string()
            } else {
                format!("{name} [{unit}]")
            };
            let (tv, err, z) = match t {
                Some(t) => {
                    let err = if t.abs() > 0.0 {
                        format!("{:+.1} %", 100.0 * (e.value - t) / t)
                    } else {
                        format!("{:+.3}", e.value - t)
                    };
                    let z = if e.sigma > 0.0 {
                        format!("{:+.2}", (e.value - t) / e.sigma)
                    } else {
                        "-".into()
                    };
                    (format!("{t:.4}"), err, z)
                }
                None => ("-".into(), "-".into(), "-".into()),
            };
            let _ = writeln!(
                s,
                "  {:<22} {:>10.4} {:>10.4}  {:>10} {:>8}  {:>6}",
                label, e.value, e.sigma, tv, err, z
            );
        }
    }
    s
}

/// The JSON document of `pneu identify --json` (schema `pneu.identify/1`):
/// the result (every estimate with its `sigma`, the plumbing report), the
/// identified rig as a rig file value (`rig_config`, loadable with
/// `--rig-file`) and, for a simulated rig, the truth per axis.
pub fn report_json<const N: usize>(
    r: &IdentifiedRig,
    datasheet: &RigConfig<f64, N>,
    truth: Option<(&RigConfig<f64, N>, usize)>,
) -> serde_json::Value {
    let cfg = r
        .to_rig_config(datasheet)
        .ok()
        .and_then(|c| serde_json::to_value(c).ok())
        .map(|c| serde_json::json!({ "name": "identified", "axes": N, "config": c }))
        .unwrap_or(serde_json::Value::Null);
    let truth_v = truth.map(|(c, d)| {
        serde_json::json!({
            "delay": d,
            "supply_pressure": c.model.supply_pressure,
            "axes": c.axes.iter().map(|t| serde_json::json!({
                "valve_frequency": t.valve_frequency,
                "valve_damping": t.valve_damping,
                "valve_null": c.model.valve.centre,
                "valve_gain": t.valve_gain,
                "mass": t.mass,
                "viscous": t.viscous,
                "coulomb": t.coulomb,
                "stiction": t.stiction,
            })).collect::<Vec<_>>(),
        })
    });
    serde_json::json!({
        "schema": "pneu.identify/1",
        "version": env!("CARGO_PKG_VERSION"),
        "result": serde_json::to_value(r).unwrap_or(serde_json::Value::Null),
        "dead_time": r.dead_time(),
        "rig_config": cfg,
        "truth": truth_v.unwrap_or(serde_json::Value::Null),
    })
}
