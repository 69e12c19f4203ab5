//! The plumbing / movement check: before any closed loop or identification
//! runs on a rig, a short test (under 1 s per axis, commands at most
//! +-1 V off centre, the stroke window supervised) that finds a miswired
//! axis and names the fault.
//!
//! Per axis, the others centred, from rest:
//! 1. **Baseline** (40 periods centred): the noise of every signal.
//! 2. **Pressure pulse** (+0.8 V for 10 periods, then -0.8 V for 10,
//!    then centred): a command above the centre opens the supply to
//!    chamber a and chamber b to the exhaust, so p_a must rise and p_b
//!    fall. The response's sign is read off `p_a - p_b` at the end of the
//!    positive half. The pulse is too short to break the piston away
//!    (about a third of the lowest breakaway force of the documented
//!    family).
//! 3. **Movement** (+1 V until the piston moved 2 mm or 300 periods, then
//!    centred for 120 periods: the centred valve locks the air and brakes
//!    the piston on its gas springs; then the same with -1 V, back
//!    towards the start).
//!
//! What is reported ([`Fault`]), from what the controller sees:
//!
//! | pressure difference vs command | motion vs command | fault |
//! |---|---|---|
//! | along | along | none |
//! | against | against (motion follows the pressures) | [`Fault::InvertedValve`] |
//! | against | along (motion against the pressure difference) | [`Fault::SwappedTubes`] |
//! | along | against (against the pressure difference too) | [`Fault::InvertedPosition`] |
//!
//! plus [`Fault::DeadSensor`] (a signal not finite, or not changing while
//! the other signals show the axis responding) and [`Fault::NoMotion`]
//! (pressures respond, nothing moves: a blocked axis or no air).
//! An inverted valve and tubes swapped between valve and cylinder look the
//! same from the controller (both mirror the command); pressure sensors
//! swapped between the chambers look like [`Fault::SwappedTubes`].

use crate::axis_io::{AxisIo, Signal, Stop, Supervisor};
use nalgebra::SVector;
use std::fmt;

/// A plumbing fault of one axis.
#[derive(Copy, Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", content = "signal")]
pub enum Fault {
    /// Chamber pressures respond opposite to the command while the motion
    /// follows the command (against the measured pressure difference):
    /// the tubes (or the pressure sensors) of chambers a and b are swapped.
    SwappedTubes,
    /// Pressures and motion both respond opposite to the command: the
    /// valve's polarity is inverted (or the tubes between valve and
    /// cylinder are crossed).
    InvertedValve,
    /// The pressures follow the command, the measured motion goes against
    /// the command and the pressure difference: the position (and
    /// velocity) sensor counts backwards.
    InvertedPosition,
    /// A sensor reports no finite value, or no change while the axis is
    /// seen responding on the other signals.
    DeadSensor(Signal),
    /// The pressures respond but the piston does not move (blocked, or
    /// friction above what +-1 V builds up in 0.3 s).
    NoMotion,
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Fault::SwappedTubes => write!(f, "swapped tubes (chamber pressures respond opposite to the command, the motion does not)"),
            Fault::InvertedValve => write!(f, "inverted valve (pressures and motion opposite to the command)"),
            Fault::InvertedPosition => write!(f, "inverted position sensor (motion opposite to the command and to the pressure difference)"),
            Fault::DeadSensor(s) => write!(f, "dead sensor: {}", s.name()),
            Fault::NoMotion => write!(f, "no motion (pressures respond, the piston does not move)"),
        }
    }
}

impl Fault {
    /// The short name in reports and JSON.
    pub fn name(&self) -> String {
        match self {
            Fault::SwappedTubes => "swapped_tubes".into(),
            Fault::InvertedValve => "inverted_valve".into(),
            Fault::InvertedPosition => "inverted_position".into(),
            Fault::DeadSensor(s) => format!("dead_sensor:{}", s.name()),
            Fault::NoMotion => "no_motion".into(),
        }
    }
}

/// What the check saw on one axis.
#[derive(Copy, Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AxisCheck {
    /// Change of `p_a - p_b` at the end of the +0.8 V pulse, Pa (positive
    /// on a rig plumbed right).
    pub pressure_response: f64,
    /// Change of p_a alone, Pa.
    pub pa_response: f64,
    /// Change of p_b alone, Pa.
    pub pb_response: f64,
    /// Displacement under +1 V, m (positive on a rig plumbed right; 0 if
    /// it did not move).
    pub motion: f64,
    /// Pressure-difference force change when the motion was detected, N
    /// (its sign is the direction the pressures push).
    pub force_at_motion: f64,
    /// The fault found, if any.
    pub fault: Option<Fault>,
}

/// The check of every axis.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PlumbingReport {
    /// Per axis.
    pub axes: Vec<AxisCheck>,
    /// Periods the check took.
    pub periods: usize,
}

impl PlumbingReport {
    /// The first fault, with its axis (0-based).
    pub fn first_fault(&self) -> Option<(usize, Fault)> {
        self.axes
            .iter()
            .enumerate()
            .find_map(|(i, a)| a.fault.map(|f| (i, f)))
    }
}

/// A failure of the check itself (not a fault of the rig).
#[derive(Clone, Debug, PartialEq)]
pub struct CheckError(pub Stop);

impl fmt::Display for CheckError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "plumbing check: {}", self.0)
    }
}

impl std::error::Error for CheckError {}

/// Command offsets of the check, V.
const PULSE: f64 = 0.8;
const MOVE: f64 = 1.0;
/// Displacement that counts as motion, m.
const MOVED: f64 = 2e-3;

fn spread(v: impl Iterator<Item = f64>) -> f64 {
    let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
        (l.min(x), h.max(x))
    });
    if hi >= lo {
        hi - lo
    } else {
        0.0
    }
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// Run the check on every axis of `io` (centre command `centre`, stroke
/// window `window` m around mid-stroke, chamber area `area` m^2 for the
/// force). A fault is reported in the result, not as an error; an error
/// is an I/O failure or the window being left.
pub fn check<const N: usize, IO: AxisIo<N> + ?Sized>(
    io: &mut IO,
    centre: SVector<f64, N>,
    window: f64,
    area: f64,
) -> Result<PlumbingReport, CheckError> {
    let mut sup = Supervisor::new(io, centre, window, MOVE);
    let mut axes = Vec::with_capacity(N);
    let mut periods = 0;
    for axis in 0..N {
        sup.clear();
        let a = check_axis(&mut sup, axis, area);
        periods += sup.u.len();
        match a {
            Ok(a) => axes.push(a),
            Err(Stop::NonFinite { signal, .. }) => axes.push(AxisCheck {
                pressure_response: f64::NAN,
                pa_response: f64::NAN,
                pb_response: f64::NAN,
                motion: f64::NAN,
                force_at_motion: f64::NAN,
                fault: Some(Fault::DeadSensor(signal)),
            }),
            Err(e) => return Err(CheckError(e)),
        }
    }
    Ok(PlumbingReport { axes, periods })
}

fn check_axis<const N: usize, IO: AxisIo<N> + ?Sized>(
    sup: &mut Supervisor<'_, N, IO>,
    axis: usize,
    area: f64,
) -> Result<AxisCheck, Stop> {
    let c = sup.centre[axis];
    // 1. Baseline.
    sup.run(axis, 40, |_, _| (c, true))?;
    let base = |s: Signal, sup: &Supervisor<'_, N, IO>| {
        mean(
            &sup.m[20..40]
                .iter()
                .map(|m| s.of(m, axis))
                .collect::<Vec<_>>(),
        )
    };
    let (pa0, pb0, x0) = (
        base(Signal::PressureA, sup),
        base(Signal::PressureB, sup),
        base(Signal::Position, sup),
    );
    let noise_p = {
        let d: Vec<f64> = sup.m[20..40]
            .windows(2)
            .map(|w| w[1].pa[axis] - w[0].pa[axis])
            .collect();
        (d.iter().map(|x| x * x).sum::<f64>() / d.len().max(1) as f64).sqrt()
    };
    // 2. Pressure pulse; the response is read 4 periods after the positive
    // half (dead time and spool lag) as the peak of p_a - p_b.
    let start = sup.m.len();
    sup.run(axis, 60, |k, _| {
        let u = if k < 10 {
            c + PULSE
        } else if k < 20 {
            c - PULSE
        } else {
            c
        };
        (u, true)
    })?;
    let pulse = &sup.m[start..start + 18];
    let pick = |f: &dyn Fn(&pneu_model::Measurement<f64, N>) -> f64| {
        pulse
            .iter()
            .map(f)
            .fold(0.0f64, |acc, v| if v.abs() > acc.abs() { v } else { acc })
    };
    let dpa = pick(&|m| m.pa[axis] - pa0);
    let dpb = pick(&|m| m.pb[axis] - pb0);
    let dp = pick(&|m| (m.pa[axis] - m.pb[axis]) - (pa0 - pb0));
    let threshold = (12.0 * noise_p).max(1500.0);
    let mut check = AxisCheck {
        pressure_response: dp,
        pa_response: dpa,
        pb_response: dpb,
        motion: 0.0,
        force_at_motion: 0.0,
        fault: None,
    };
    // A frozen pressure channel, or one silent while the other responds.
    let all = &sup.m[..];
    for (s, d, other) in [(Signal::PressureA, dpa, dpb), (Signal::PressureB, dpb, dpa)] {
        let frozen = spread(all.iter().map(|m| s.of(m, axis))) == 0.0;
        if frozen || (d.abs() < threshold && other.abs() > 3.0 * threshold) {
            check.fault = Some(Fault::DeadSensor(s));
            return Ok(check);
        }
    }
    let pressure_along = if dp.abs() < threshold {
        None
    } else {
        Some(dp > 0.0)
    };
    // 3. Movement: +1 V until moved, then centred; then back with -1 V.
    let mut moves = [0.0f64; 2];
    let mut forces = [0.0f64; 2];
    let mut vel_seen = [0.0f64; 2];
    for (j, sign) in [1.0f64, -1.0].into_iter().enumerate() {
        let from = sup.m.len();
        let xs = sup.m.last().map(|m| m.x[axis]).unwrap_or(x0);
        let (pa_s, pb_s) = sup
            .m
            .last()
            .map(|m| (m.pa[axis], m.pb[axis]))
            .unwrap_or((pa0, pb0));
        let mut moved = 0.0;
        let mut force = 0.0;
        sup.run(axis, 300, |_, m| {
            let dx = m.x[axis] - xs;
            if dx.abs() > MOVED {
                moved = dx;
                force = area * ((m.pa[axis] - m.pb[axis]) - (pa_s - pb_s));
                (c, false)
            } else {
                (c + sign * MOVE, true)
            }
        })?;
        if moved != 0.0 {
            // Brake: the opposite command (whatever the plumbing, it
            // reverses the force that moved the piston) until the measured
            // position stops moving away, at most 40 periods.
            let mut prev = sup.m.last().map(|m| m.x[axis]).unwrap_or(xs);
            let away = moved.signum();
            sup.run(axis, 40, |k, m| {
                let x = m.x[axis];
                let going = (x - prev) * away > 0.0;
                prev = x;
                if k > 0 && !going {
                    (c, false)
                } else {
                    (c - sign * MOVE, true)
                }
            })?;
        }
        vel_seen[j] = sup.m[from..]
            .iter()
            .map(|m| m.xdot[axis].abs())
            .fold(0.0, f64::max);
        if moved == 0.0 {
            force = area
                * sup
                    .m
                    .last()
                    .map(|m| (m.pa[axis] - m.pb[axis]) - (pa_s - pb_s))
                    .unwrap_or(0.0);
        }
        moves[j] = moved;
        forces[j] = force;
        sup.run(axis, 120, |_, _| (c, true))?;
    }
    check.motion = moves[0];
    check.force_at_motion = forces[0];
    let x_spread = spread(sup.m.iter().map(|m| m.x[axis]));
    let v_spread = spread(sup.m.iter().map(|m| m.xdot[axis]));
    if moves[0] == 0.0 && moves[1] == 0.0 {
        check.fault = Some(if x_spread == 0.0 || vel_seen.iter().any(|v| *v > 0.05) {
            Fault::DeadSensor(Signal::Position)
        } else {
            Fault::NoMotion
        });
        return Ok(check);
    }
    if v_spread == 0.0 {
        check.fault = Some(Fault::DeadSensor(Signal::Velocity));
        return Ok(check);
    }
    // The first move that happened decides (a second one confirms).
    let (dx, sign, f) = if moves[0] != 0.0 {
        (moves[0], 1.0, forces[0])
    } else {
        (moves[1], -1.0, forces[1])
    };
    let motion_along = dx * sign > 0.0;
    let pressure_along = pressure_along.unwrap_or(f * sign > 0.0);
    check.fault = match (pressure_along, motion_along) {
        (true, true) => None,
        (false, false) => Some(Fault::InvertedValve),
        (false, true) => Some(Fault::SwappedTubes),
        (true, false) => Some(Fault::InvertedPosition),
    };
    Ok(check)
}
