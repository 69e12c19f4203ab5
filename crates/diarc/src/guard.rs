//! Sensor-fault guard: detect, degrade, hold.
//!
//! [`Guarded`] wraps any [`SyncController`] (the DIARC [`crate::Controller`],
//! [`crate::Pid`], [`crate::extended::Extended`]) and stands between the
//! sensors and it. Every period it checks each signal of each axis, and
//! hands the inner controller a measurement in which a bad signal is
//! replaced by a model estimate, so the inner law keeps running instead of
//! centring its valves (a centred valve does not stop a piston whose
//! chambers are pressurised: see "Holding" below). Configuration
//! ([`GuardConfig`], validated into [`Guard`]) is separate from state
//! ([`GuardState`]); everything is `Copy`, allocation-free and generic over
//! the scalar and N. The full description, with the thresholds, their
//! latencies and the fault-free residual maxima they were chosen from, is
//! `docs/faults.md`.
//!
//! ## Detection (per axis and signal, inside the period)
//!
//! | detector | signals | fires when | latency |
//! |---|---|---|---|
//! | range | all | non-finite, or outside [`MeasurementLimits`] | 0 periods |
//! | spike | x, xd, pa, pb | `|x - x^| > position_spike`, `|xd - v^| > velocity_spike`, `|p - p^| > pressure_residual` (one-step predictions of the observers) | 0 periods |
//! | stuck | x, xd, pa, pb | the reading repeats exactly for `stuck_periods` while the estimates say it must change (position: the measured velocity moved the piston by `stuck_position_motion`; velocity: `|v^| or |v^ - xd| >= stuck_min_speed`; pressure: the chamber model's rate integrates to `stuck_pressure_change`) | `stuck_periods` |
//! | residual | xd | `|(x_k - x_{k-W}) / (W Ts) - mean_trapezoid(xd)| > velocity_residual` (W = `velocity_window`: velocity vs the derivative of position, model-free) | about W/2 periods for an offset of twice the threshold |
//! | supply low | p_s | a valid reading below [`MeasurementLimits::supply_min`] | 0 periods |
//!
//! A channel that fails any detector is *faulty*; it is trusted again after
//! `recovery_periods` consecutive good periods and then blended back in
//! over `blend_periods` (bumpless: the value the inner controller sees
//! moves linearly from the estimate to the reading).
//!
//! ## Degraded modes
//!
//! * **Velocity** bad (or [`VelocitySource::Estimated`]: no velocity sensor
//!   at all): the inner controller gets the observer's v^
//!   ([`crate::observer::AxisObserver`], from the position with the model
//!   acceleration as input). The load pressure of that model acceleration
//!   is the mean over the coming period: this period's `pa - pb` and the
//!   chamber model's prediction of the next (on the period-start pressure
//!   the forward-Euler step lags the fast pressure swings of the paper's
//!   gains by half a period: fault-free `|v^ - v|` rms 11-12 mm/s with the
//!   paper and extended laws, 5-7 mm/s with the mean).
//! * **Chamber pressure** bad: the chamber model's estimate
//!   ([`crate::observer::ChamberModel`], driven by the command) for at most
//!   [`FallbackConfig::pressure_model_time`]; after that the axis runs the
//!   pressure-free fallback law ([`FallbackConfig::pid`], the PID baseline
//!   with its pressure term off) until the sensor is healthy again.
//! * **Position** bad for one period or a few (a spike): the observer's
//!   prediction. Bad for more than [`StopConfig::position_grace`] periods:
//!   a latched **controlled stop** of all axes ([`StopReason::PositionLost`]):
//!   the common reference decelerates from its value at the fault along a
//!   smooth profile (peak deceleration [`StopConfig::deceleration`]) and
//!   then holds; the lost axis runs on dead reckoning (the integral of its
//!   healthy velocity sensor, [`AxisObserver::dead_reckon`]). The inner
//!   law tracks the profile (it knows its plant best); once the profile
//!   has ended every axis runs the guard's hold law ([`AxisLaw::Hold`],
//!   [`HoldConfig`], the same for every inner controller: see "Holding").
//!   With the velocity lost as well, that axis is braked by pressure
//!   balancing ([`AxisLaw::Brake`]: the valve drives `pa - pb` to 0,
//!   friction stops the piston).
//! * **Supply low**: the same latched stop ([`StopReason::SupplyLow`]),
//!   every axis on the fallback law (the DIARC law divides by flow
//!   coefficients that vanish with the supply).
//!
//! A stop stays latched until [`Guarded::rearm`].
//!
//! ## Holding
//!
//! A centred 5/3 valve shuts both chambers but for leakage: the pressure
//! difference that accelerated the piston stays (the measured case: 2.2 bar,
//! about 100 N), the piston keeps moving on the pneumatic spring of the
//! trapped air and the leakage slowly moves the spring's equilibrium. The
//! piston only comes to rest where the pneumatic force balances friction
//! and load, and only a closed loop puts that point where we want it.
//!
//! The inner laws are not made for that: an integrator (the PID's, the
//! DIARC's adaptation and fast compensation) or a very high pressure-loop
//! gain (the paper's DIARC gains) makes a piston at rest *hunt* on
//! stick-slip friction. The valve is a flow source and the chamber
//! integrates the flow, so while the piston sticks off its target the
//! command keeps charging the chamber until static friction breaks; the
//! friction then drops to its Coulomb level (F_s > F_c) and the piston
//! slides past the target: a +-1 mm limit cycle (measured before the hold
//! law: |sigma| up to 3.02 mm, drift 1.52 mm over 8..15 s). Hence, once the
//! stop profile has ended, the guard's hold law ([`HoldConfig`]) commands
//! every axis:
//!
//! ```text
//! u_i = centre - kp e_i - kd ed_i - kc (T^T sigma)_i - kpl (pL_i - pL0_i)
//! ```
//!
//! (`pL0`: the load pressure of the hold's first period, what carried the
//! piston then). It has no integrator and no overlap compensation, so at
//! rest the chambers stop charging where the command `centre + v` lets
//! through just the flow that replaces the valve's leakage (its closed
//! paths pull both chambers towards the same pressure, `pL -> 0`):
//! `v = v_leak`, at the edge of the 0.15 V overlap, i.e. at
//! `pL = pL0 - (kp e + kc (T^T sigma) + v_leak) / kpl`. The loop makes the
//! trapped air a stiff pneumatic spring about the held point (stiffness
//! `A kp / kpl` = 37 N/mm with the defaults) that stops charging once its
//! force is reached: the piston decelerates on it, sticks, and stays stuck
//! as long as `|A pL - F_load| < F_s`; the valve hovers at the edge of its
//! overlap, opening just enough to replace the leakage (measured, sine-0.5
//! seed 2, every kind, 8..15 s: commands 0.13-0.26 V below centre, `pL`
//! constant within 6 kPa, 3 N). The lost-position axis is held on its
//! dead-reckoned position (its error is the random walk of the velocity
//! noise, ~0.1 mm over 5 s with 1 mm/s rms at 1 kHz: 4 N on the spring).
//! Measured (`tests/guard.rs`, every kind, sine-0.25 and sine-0.5, seeds
//! 1-12): at rest with no drift (0.000 mm over 8..15 s), |sigma| <= 1.17 mm
//! from the fault on. The price of having no integrator: a load that
//! changes during the hold deflects the axis by `dF / (A kp / kpl)`
//! (2.7 mm per 100 N).
//!
//! ## Bit-identity
//!
//! The wrapped controller is *not* bit-identical to the bare one on
//! fault-free runs only if [`VelocitySource::Estimated`] is chosen; with
//! the sensor velocity and no detection the inner controller receives the
//! measurement unchanged (bit for bit) and its command is returned
//! unchanged (it is already clamped), so fault-free runs are bit-identical
//! (test `fault_free_runs_are_bit_identical`).

use crate::controller::SyncController;
use crate::coupling::Coupling;
use crate::error::{check, Error};
use crate::fault::MeasurementLimits;
use crate::observer::{AxisObserver, ChamberModel, ObserverConfig};
use crate::pid::{Pid, PidConfig};
use crate::trajectory::Reference;
use nalgebra::{RealField, SVector};
use pneu_model::{convert as c, FlowLaw, Measurement, PlantModel};

/// Longest velocity-residual window, periods.
pub const MAX_WINDOW: usize = 32;

/// Where the inner controller's velocity comes from.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum VelocitySource {
    /// The velocity sensor, the observer's estimate while it is faulty.
    Sensor,
    /// No velocity sensor: always the observer's estimate (the velocity
    /// channel is ignored, it may be NaN).
    Estimated,
}

/// Detector thresholds (see the module docs and `docs/faults.md`).
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct DetectionConfig<T> {
    /// Periods of an exactly repeated reading before "stuck" (default 5;
    /// `>= 2`).
    pub stuck_periods: u32,
    /// Stuck velocity: |v^| or |v^ - reading| at least this, m/s (default
    /// 5e-3).
    pub stuck_min_speed: T,
    /// Stuck position: the measured velocity moved the piston by at least
    /// this during the repeat, m (default 5e-5, 50 quanta of the
    /// paper-like sensor; only with a healthy velocity sensor).
    pub stuck_position_motion: T,
    /// Stuck pressure: the chamber model's rate integrated over the repeat
    /// is at least this, Pa (default 5e3).
    pub stuck_pressure_change: T,
    /// Position spike: |x - x^| above this, m (default 2e-3).
    pub position_spike: T,
    /// Velocity spike: |xd - v^| above this, m/s (default 0.3).
    pub velocity_spike: T,
    /// Window of the velocity residual, periods (default 10; 2..=32).
    pub velocity_window: u32,
    /// Velocity residual threshold, m/s (default 0.02).
    pub velocity_residual: T,
    /// Pressure residual |p - p^| threshold (one-step prediction of the
    /// chamber model), Pa (default 8e4).
    pub pressure_residual: T,
    /// Good periods before a faulty channel is trusted again (default 20).
    pub recovery_periods: u32,
    /// Periods over which a recovered channel is blended back in (default
    /// 20; `>= 1`).
    pub blend_periods: u32,
}

impl<T: RealField + Copy> DetectionConfig<T> {
    /// The defaults (chosen from the fault-free residual maxima on
    /// `Rig::paper_like()`, see `docs/faults.md`).
    pub fn paper() -> Self {
        Self {
            stuck_periods: 5,
            stuck_min_speed: c(5e-3),
            stuck_position_motion: c(5e-5),
            stuck_pressure_change: c(5e3),
            position_spike: c(2e-3),
            velocity_spike: c(0.3),
            velocity_window: 10,
            velocity_residual: c(0.02),
            pressure_residual: c(8e4),
            recovery_periods: 20,
            blend_periods: 20,
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<(), Error> {
        if self.stuck_periods < 2 {
            return Err(Error::OutOfRange("detection.stuck_periods"));
        }
        check::positive(self.stuck_min_speed, "detection.stuck_min_speed")?;
        check::positive(
            self.stuck_position_motion,
            "detection.stuck_position_motion",
        )?;
        check::positive(
            self.stuck_pressure_change,
            "detection.stuck_pressure_change",
        )?;
        check::positive(self.position_spike, "detection.position_spike")?;
        check::positive(self.velocity_spike, "detection.velocity_spike")?;
        if !(2..=MAX_WINDOW as u32).contains(&self.velocity_window) {
            return Err(Error::OutOfRange("detection.velocity_window"));
        }
        check::positive(self.velocity_residual, "detection.velocity_residual")?;
        check::positive(self.pressure_residual, "detection.pressure_residual")?;
        if self.blend_periods == 0 {
            return Err(Error::NonPositive("detection.blend_periods"));
        }
        Ok(())
    }
}

/// The controlled stop.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct StopConfig<T> {
    /// Peak deceleration of the stop profile, m/s^2 (default 8: from
    /// 0.39 m/s, the fastest paper sine, the stop takes 73 ms and 14 mm;
    /// `> 0`). The profile is `v = v0 (1 - s(tau / D))` with the smooth
    /// step `s(u) = 3u^2 - 2u^3` and `D = 1.5 |v0| / deceleration`; its
    /// length is `0.75 v0^2 / deceleration`.
    pub deceleration: T,
    /// Periods a position may be bad (predicted by the observer) before the
    /// stop (default 5).
    pub position_grace: u32,
    /// The law that holds the axes once the stop profile has ended (a
    /// lost position).
    pub hold: HoldConfig<T>,
}

impl<T: RealField + Copy> StopConfig<T> {
    /// The defaults.
    pub fn paper() -> Self {
        Self {
            deceleration: c(8.0),
            position_grace: 5,
            hold: HoldConfig::paper(),
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<(), Error> {
        check::positive(self.deceleration, "stop.deceleration")?;
        self.hold.validate()
    }
}

/// The guard's hold law ([`AxisLaw::Hold`], see "Holding" in the module
/// docs), the same for every inner controller: per axis
///
/// ```text
/// v_i = -kp e_i - kd ed_i - kc (T^T sigma)_i - kpl (pL_i - pL0_i)
/// u_i = centre + v_i
/// ```
///
/// with `e`, `ed` against the held reference, the ring transform `T`
/// (`sigma = T e`) and `pL0` the load pressure of the hold's first period
/// (what carried the piston then: friction and any steady load). No
/// integrator and no overlap compensation: at rest the valve settles
/// where its flow just replaces the leakage, at
/// `pL = pL0 - (kp e + kc (T^T sigma) + v_leak) / kpl` (`v_leak`: that
/// command, at the edge of the overlap), a pneumatic spring of stiffness
/// `A kp / kpl` (37 N/mm with the defaults) about the held point.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct HoldConfig<T> {
    /// Position gain, V/m (default 1500; `>= 0`).
    pub kp: T,
    /// Velocity gain, V s/m (default 40; `>= 0`).
    pub kd: T,
    /// Cross-coupling gain on `T^T sigma`, V/m (default 100; `>= 0`).
    pub kc: T,
    /// Load-pressure feedback, V/Pa (default 2e-5; `> 0`).
    pub kpl: T,
}

impl<T: RealField + Copy> HoldConfig<T> {
    /// The defaults.
    pub fn paper() -> Self {
        Self {
            kp: c(1500.0),
            kd: c(40.0),
            kc: c(100.0),
            kpl: c(2e-5),
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<(), Error> {
        check::non_negative(self.kp, "stop.hold.kp")?;
        check::non_negative(self.kd, "stop.hold.kd")?;
        check::non_negative(self.kc, "stop.hold.kc")?;
        check::positive(self.kpl, "stop.hold.kpl")
    }
}

/// The pressure-free fallback law and the brake.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct FallbackConfig<T: RealField + Copy, const N: usize> {
    /// How long a chamber may run on its model estimate before its axis
    /// changes to the fallback law, s (default 0.5; `>= 0`).
    pub pressure_model_time: T,
    /// The fallback law: the PID baseline (default `PidConfig::tuned()`
    /// with `kpl = 0`: no pressure term).
    pub pid: PidConfig<T, N>,
    /// Gain of the pressure-balancing brake, V/Pa (default 1e-5; `> 0`).
    pub brake_gain: T,
}

impl<T: RealField + Copy, const N: usize> FallbackConfig<T, N> {
    /// The defaults.
    pub fn paper() -> Self {
        let mut pid = PidConfig::tuned();
        pid.kpl = SVector::zeros();
        Self {
            pressure_model_time: c(0.5),
            pid,
            brake_gain: c(1e-5),
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<(), Error> {
        check::non_negative(self.pressure_model_time, "fallback.pressure_model_time")?;
        self.pid.validate()?;
        check::positive(self.brake_gain, "fallback.brake_gain")
    }
}

/// Everything the guard is configured with.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        deny_unknown_fields,
        bound(
            serialize = "T: RealField + Copy + serde::Serialize",
            deserialize = "T: RealField + Copy + serde::Deserialize<'de>"
        )
    )
)]
pub struct GuardConfig<T: RealField + Copy, const N: usize> {
    /// The nominal plant (observers, limits, valve).
    pub model: PlantModel<T>,
    /// Sample period, s.
    pub ts: T,
    /// Range limits (the same as the controller's, see [`crate::fault`]).
    pub limits: MeasurementLimits<T>,
    /// Velocity sensor or estimate.
    pub velocity_source: VelocitySource,
    /// The estimators.
    pub observer: ObserverConfig<T>,
    /// The detectors.
    pub detection: DetectionConfig<T>,
    /// The controlled stop.
    pub stop: StopConfig<T>,
    /// The fallback laws.
    pub fallback: FallbackConfig<T, N>,
}

impl<T: RealField + Copy, const N: usize> GuardConfig<T, N> {
    /// The defaults for the docs/model.md §7 plant, Ts = 1 ms.
    pub fn paper() -> Self {
        Self {
            model: PlantModel::paper(),
            ts: c(1e-3),
            limits: MeasurementLimits::paper(),
            velocity_source: VelocitySource::Sensor,
            observer: ObserverConfig::paper(),
            detection: DetectionConfig::paper(),
            stop: StopConfig::paper(),
            fallback: FallbackConfig::paper(),
        }
    }

    /// The same without a velocity sensor.
    pub fn position_only(mut self) -> Self {
        self.velocity_source = VelocitySource::Estimated;
        self
    }

    /// Check every field (errors name it, e.g. `detection.velocity_window`).
    pub fn validate(&self) -> Result<(), Error> {
        self.model.validate()?;
        check::positive(self.ts, "ts")?;
        self.limits.validate()?;
        self.observer.validate(self.ts)?;
        self.detection.validate()?;
        self.stop.validate()?;
        self.fallback.validate()
    }
}

impl<T: RealField + Copy, const N: usize> Default for GuardConfig<T, N> {
    fn default() -> Self {
        Self::paper()
    }
}

/// Which detector fired.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Detection {
    /// NaN or infinite.
    NonFinite,
    /// Outside [`MeasurementLimits`].
    OutOfRange,
    /// Repeated while it must change.
    Stuck,
    /// Far from the one-step prediction.
    Spike,
    /// Velocity vs the derivative of position.
    Residual,
}

/// Health of one channel.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Health {
    /// Trusted (possibly still being blended in, see
    /// [`ChannelReport::weight_full`]).
    Healthy,
    /// A detector fired in this period or within the last
    /// `recovery_periods`.
    Faulty,
}

/// One channel as the caller sees it.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub struct ChannelReport {
    /// Healthy or faulty.
    pub health: Health,
    /// The last detector that fired (kept after recovery).
    pub detection: Option<Detection>,
    /// Periods in the current health.
    pub periods: u32,
    /// Whether the reading is used at full weight (not blending, not
    /// substituted).
    pub weight_full: bool,
}

/// The law that commands an axis.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum AxisLaw {
    /// The inner controller.
    Inner,
    /// The pressure-free fallback law.
    Fallback,
    /// The pressure-balancing brake (position and velocity lost).
    Brake,
    /// The guard's hold law ([`HoldConfig`]): after the profile of a
    /// position-lost stop.
    Hold,
}

/// One axis as the caller sees it.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub struct AxisReport {
    /// Position x.
    pub position: ChannelReport,
    /// Velocity xd.
    pub velocity: ChannelReport,
    /// Chamber a pressure.
    pub pressure_a: ChannelReport,
    /// Chamber b pressure.
    pub pressure_b: ChannelReport,
    /// What commands the axis.
    pub law: AxisLaw,
}

/// Why a controlled stop was latched.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum StopReason {
    /// The position of this axis (0-based) was bad for longer than
    /// [`StopConfig::position_grace`].
    PositionLost(usize),
    /// The supply pressure is below [`MeasurementLimits::supply_min`].
    SupplyLow,
}

/// The guard's overall mode.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum GuardMode {
    /// Every channel healthy at full weight, every axis on the inner law.
    Normal,
    /// Some estimate or fallback in use.
    Degraded,
    /// A controlled stop: decelerating.
    Stopping,
    /// A controlled stop: at rest, holding.
    Holding,
}

/// What the guard did, readable after every period (`Copy`).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub struct GuardDiagnostics<const N: usize> {
    /// Periods run since the last reset.
    pub period: u64,
    /// The mode of the last period.
    pub mode: GuardMode,
    /// Per axis.
    pub axes: [AxisReport; N],
    /// The supply-pressure channel.
    pub supply: ChannelReport,
    /// The latched stop, if any.
    pub stop: Option<StopReason>,
    /// Channel detections (healthy -> faulty) since the reset.
    pub detections: u32,
    /// Mode changes since the reset.
    pub transitions: u32,
    /// Period of the first detection.
    pub first_detection: Option<u64>,
    /// Period of the last detection.
    pub last_detection: Option<u64>,
}

/// Largest residuals seen since the reset over the periods in which the
/// channel was healthy (how the thresholds were chosen).
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct ResidualPeaks<T> {
    /// |x - x^|, m.
    pub position: T,
    /// |xd - v^|, m/s.
    pub velocity: T,
    /// The windowed velocity residual, m/s.
    pub velocity_window: T,
    /// |p - p^|, Pa.
    pub pressure: T,
}

#[derive(Copy, Clone, Debug, PartialEq)]
struct ChannelState<T> {
    health: Health,
    detection: Option<Detection>,
    periods: u32,
    good_run: u32,
    weight: T,
    last: T,
    has_last: bool,
    frozen: u32,
    moved: T,
    bad_for: u32,
}

impl<T: RealField + Copy> ChannelState<T> {
    fn new() -> Self {
        Self {
            health: Health::Healthy,
            detection: None,
            periods: 0,
            good_run: 0,
            weight: T::one(),
            last: T::zero(),
            has_last: false,
            frozen: 0,
            moved: T::zero(),
            bad_for: 0,
        }
    }

    /// Exact repeats of the reading (and what the estimates say it should
    /// have moved meanwhile: `expected` per period).
    fn track_repeat(&mut self, v: T, expected: T) {
        if v.is_finite() && self.has_last && v == self.last {
            self.frozen += 1;
            self.moved += expected.abs();
        } else {
            self.frozen = 0;
            self.moved = T::zero();
        }
        if v.is_finite() {
            self.last = v;
            self.has_last = true;
        }
    }

    /// Apply this period's verdict; true on a new detection.
    fn judge(&mut self, bad: Option<Detection>, d: &DetectionConfig<T>) -> bool {
        let mut new = false;
        if let Some(kind) = bad {
            if self.health == Health::Healthy {
                new = true;
                self.periods = 0;
            }
            self.health = Health::Faulty;
            self.detection = Some(kind);
            self.good_run = 0;
            self.weight = T::zero();
            self.bad_for = self.bad_for.saturating_add(1);
        } else if self.health == Health::Faulty {
            self.good_run += 1;
            if self.good_run >= d.recovery_periods {
                self.health = Health::Healthy;
                self.periods = 0;
                self.bad_for = 0;
            }
        } else {
            let step = T::one() / c::<T>(d.blend_periods as f64);
            self.weight = (self.weight + step).min(T::one());
        }
        self.periods = self.periods.saturating_add(1);
        new
    }

    fn usable(&self) -> bool {
        self.health == Health::Healthy
    }

    fn report(&self) -> ChannelReport {
        ChannelReport {
            health: self.health,
            detection: self.detection,
            periods: self.periods,
            weight_full: self.health == Health::Healthy && self.weight >= T::one(),
        }
    }

    /// The value for the inner controller: the reading blended with the
    /// estimate by the weight (the reading itself at full weight).
    fn blend(&self, reading: T, estimate: T) -> T {
        if self.health == Health::Healthy && self.weight >= T::one() {
            reading
        } else if self.health == Health::Healthy {
            self.weight * reading + (T::one() - self.weight) * estimate
        } else {
            estimate
        }
    }
}

#[derive(Copy, Clone, Debug, PartialEq)]
struct AxisState<T> {
    x: ChannelState<T>,
    v: ChannelState<T>,
    pa: ChannelState<T>,
    pb: ChannelState<T>,
    obs: AxisObserver<T>,
    chambers: ChamberModel<T>,
    win_x: [T; MAX_WINDOW + 1],
    win_v: [T; MAX_WINDOW + 1],
    win_len: usize,
    v_prev: T,
    law: AxisLaw,
}

/// A controlled stop in progress.
#[derive(Copy, Clone, Debug, PartialEq)]
struct StopPlan<T> {
    reason: StopReason,
    x0: T,
    v0: T,
    duration: T,
    elapsed: T,
}

impl<T: RealField + Copy> StopPlan<T> {
    fn new(reason: StopReason, r: &Reference<T>, decel: T, ts: T) -> Self {
        let v0 = if r.xdot.is_finite() {
            r.xdot
        } else {
            T::zero()
        };
        let duration = (c::<T>(1.5) * v0.abs() / decel).max(ts);
        Self {
            reason,
            x0: r.x,
            v0,
            duration,
            elapsed: T::zero(),
        }
    }

    fn at(&self) -> Reference<T> {
        let d = self.duration;
        let u = (self.elapsed / d).min(T::one());
        let (one, two, three): (T, T, T) = (T::one(), c(2.0), c(3.0));
        let (six, twelve): (T, T) = (c(6.0), c(12.0));
        let s = u * u * (three - two * u);
        let big_s = u * u * u - u * u * u * u / two;
        if u >= one {
            return Reference::hold(self.x0 + self.v0 * d / two);
        }
        Reference {
            x: self.x0 + self.v0 * d * (u - big_s),
            xdot: self.v0 * (one - s),
            xddot: -self.v0 * six * u * (one - u) / d,
            xdddot: -self.v0 * (six - twelve * u) / (d * d),
        }
    }

    fn done(&self) -> bool {
        self.elapsed >= self.duration
    }
}

/// The validated configuration with its precomputed constants.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Guard<T: RealField + Copy, const N: usize> {
    cfg: GuardConfig<T, N>,
    law: FlowLaw<T>,
    gains: (T, T, T),
    x_max: T,
    p_max: T,
    ring: Coupling<T, N>,
}

impl<T: RealField + Copy, const N: usize> Guard<T, N> {
    /// Validate `cfg`.
    pub fn new(cfg: GuardConfig<T, N>) -> Result<Self, Error> {
        cfg.validate()?;
        Ok(Self {
            law: cfg.model.gas.flow_law(),
            gains: AxisObserver::gains(cfg.observer.bandwidth),
            x_max: cfg.model.cylinder.half_stroke() + cfg.limits.position_margin,
            p_max: cfg.limits.pressure_max_ratio * cfg.model.supply_pressure,
            ring: Coupling::ring(),
            cfg,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &GuardConfig<T, N> {
        &self.cfg
    }

    fn range_position(&self, x: T) -> Option<Detection> {
        if !x.is_finite() {
            Some(Detection::NonFinite)
        } else if x.abs() > self.x_max {
            Some(Detection::OutOfRange)
        } else {
            None
        }
    }

    fn range_velocity(&self, v: T) -> Option<Detection> {
        if !v.is_finite() {
            Some(Detection::NonFinite)
        } else if v.abs() > self.cfg.limits.velocity_max {
            Some(Detection::OutOfRange)
        } else {
            None
        }
    }

    fn range_pressure(&self, p: T) -> Option<Detection> {
        if !p.is_finite() {
            Some(Detection::NonFinite)
        } else if !(p > self.cfg.limits.pressure_min) || p > self.p_max {
            Some(Detection::OutOfRange)
        } else {
            None
        }
    }

    /// One period (see the module docs): check, substitute, run `inner`,
    /// override the commands of axes on a fallback law, update the
    /// estimators. The command is finite and inside the valve's range.
    pub fn update<C: SyncController<T, N> + ?Sized>(
        &self,
        st: &mut GuardState<T, N>,
        inner: &mut C,
        m: &Measurement<T, N>,
        r: &Reference<T>,
    ) -> SVector<T, N> {
        let cfg = &self.cfg;
        let d = &cfg.detection;
        let ts = cfg.ts;
        let valve = &cfg.model.valve;
        let centre = valve.centre;
        let period = st.period;
        let mut new_detections = 0u32;
        let estimated_v = cfg.velocity_source == VelocitySource::Estimated;

        // Supply.
        let ps_raw = m.p_supply;
        let ps_bad = self.range_pressure(ps_raw);
        st.supply.track_repeat(ps_raw, T::zero());
        if st.supply.judge(ps_bad, d) {
            new_detections += 1;
        }
        if ps_bad.is_none() {
            st.ps_good = ps_raw;
        }
        let ps = st.ps_good;
        if ps_bad.is_none() && ps_raw < cfg.limits.supply_min && st.stop.is_none() {
            st.stop = Some(StopPlan::new(
                StopReason::SupplyLow,
                &st.last_reference.unwrap_or(*r),
                cfg.stop.deceleration,
                ts,
            ));
        }

        let mut mm = *m;
        mm.p_supply = ps;
        for i in 0..N {
            let a = &mut st.axes[i];
            // Chamber model start.
            if !a.chambers.started()
                && self.range_pressure(m.pa[i]).is_none()
                && self.range_pressure(m.pb[i]).is_none()
            {
                a.chambers.start(m.pa[i], m.pb[i]);
            }
            // Pressures.
            let (pa_hat, pb_hat) = (a.chambers.pa, a.chambers.pb);
            let check_p = |ch: &mut ChannelState<T>, p: T, hat: T, rate: T, peak: &mut T| {
                ch.track_repeat(p, rate * ts);
                let mut bad = self.range_pressure(p);
                if bad.is_none() && a.chambers.started() {
                    let res = (p - hat).abs();
                    if res > d.pressure_residual {
                        bad = Some(Detection::Spike);
                    } else if ch.usable() && res > *peak {
                        *peak = res;
                    }
                }
                if bad.is_none()
                    && ch.frozen + 1 >= d.stuck_periods
                    && ch.moved >= d.stuck_pressure_change
                {
                    bad = Some(Detection::Stuck);
                }
                ch.judge(bad, d)
            };
            let mut peak_p = st.peaks.pressure;
            if check_p(&mut a.pa, m.pa[i], pa_hat, a.chambers.pa_rate, &mut peak_p) {
                new_detections += 1;
            }
            if check_p(&mut a.pb, m.pb[i], pb_hat, a.chambers.pb_rate, &mut peak_p) {
                new_detections += 1;
            }
            st.peaks.pressure = peak_p;

            // Position.
            let x_hat = a.obs.x;
            let v_hat = a.obs.v;
            let v_sensor_ok = !estimated_v && a.v.usable();
            // Motion evidence for a stuck position comes only from a healthy
            // velocity sensor (v^ is derived from the position itself).
            let v_for_motion = if v_sensor_ok { m.xdot[i] } else { T::zero() };
            a.x.track_repeat(m.x[i], v_for_motion * ts);
            let mut bad_x = self.range_position(m.x[i]);
            if bad_x.is_none() && a.obs.started() {
                let res = (m.x[i] - x_hat).abs();
                if res > d.position_spike {
                    bad_x = Some(Detection::Spike);
                } else if a.x.usable() && res > st.peaks.position {
                    st.peaks.position = res;
                }
            }
            if bad_x.is_none()
                && a.x.frozen + 1 >= d.stuck_periods
                && a.x.moved >= d.stuck_position_motion
            {
                bad_x = Some(Detection::Stuck);
            }
            if a.x.judge(bad_x, d) {
                new_detections += 1;
            }

            // Velocity.
            if !estimated_v {
                let v = m.xdot[i];
                a.v.track_repeat(v, T::zero());
                let mut bad_v = self.range_velocity(v);
                if bad_v.is_none() && a.obs.started() && a.x.usable() {
                    let res = (v - v_hat).abs();
                    if res > d.velocity_spike {
                        bad_v = Some(Detection::Spike);
                    } else if a.v.usable() && res > st.peaks.velocity {
                        st.peaks.velocity = res;
                    }
                }
                if bad_v.is_none()
                    && a.x.usable()
                    && a.v.frozen + 1 >= d.stuck_periods
                    && (v_hat.abs() >= d.stuck_min_speed || (v_hat - v).abs() >= d.stuck_min_speed)
                {
                    bad_v = Some(Detection::Stuck);
                }
                // Windowed residual: velocity vs the derivative of position.
                let w = d.velocity_window as usize;
                if bad_v.is_none() && a.x.usable() && a.win_len > w {
                    let n = a.win_len;
                    // Newest entries are at the end (index n - 1); this
                    // period's values are appended below, so use them here.
                    let x_now = m.x[i];
                    let x_old = a.win_x[n - w];
                    let mut sum = (v + a.win_v[n - 1]) * c(0.5);
                    for j in (n - w + 1)..n {
                        sum += (a.win_v[j] + a.win_v[j - 1]) * c(0.5);
                    }
                    let wt: T = c(w as f64);
                    let res = ((x_now - x_old) / (wt * ts) - sum / wt).abs();
                    if res > d.velocity_residual {
                        bad_v = Some(Detection::Residual);
                    } else if a.v.usable() && res > st.peaks.velocity_window {
                        st.peaks.velocity_window = res;
                    }
                }
                if a.v.judge(bad_v, d) {
                    new_detections += 1;
                }
            }

            // Substitution.
            mm.x[i] = if a.x.usable() { m.x[i] } else { x_hat };
            mm.xdot[i] = if estimated_v {
                v_hat
            } else {
                a.v.blend(m.xdot[i], v_hat)
            };
            mm.pa[i] = a.pa.blend(m.pa[i], pa_hat);
            mm.pb[i] = a.pb.blend(m.pb[i], pb_hat);

            // Stop on a lost position.
            if a.x.bad_for > cfg.stop.position_grace && st.stop.is_none() {
                st.stop = Some(StopPlan::new(
                    StopReason::PositionLost(i),
                    &st.last_reference.unwrap_or(*r),
                    cfg.stop.deceleration,
                    ts,
                ));
            }

            // The axis law.
            let over = |ch: &ChannelState<T>| {
                c::<T>(ch.bad_for as f64) * ts > cfg.fallback.pressure_model_time
            };
            let velocity_known = if estimated_v {
                a.x.usable()
            } else {
                a.v.usable() || a.x.usable()
            };
            a.law = if !a.x.usable() && !velocity_known {
                AxisLaw::Brake
            } else if over(&a.pa)
                || over(&a.pb)
                || matches!(
                    st.stop,
                    Some(StopPlan {
                        reason: StopReason::SupplyLow,
                        ..
                    })
                )
            {
                AxisLaw::Fallback
            } else {
                AxisLaw::Inner
            };
        }

        // The reference.
        let r_used = match st.stop.as_mut() {
            Some(plan) => {
                let rr = plan.at();
                plan.elapsed += ts;
                rr
            }
            None => *r,
        };
        if st.stop.is_none() {
            st.last_reference = Some(*r);
        }
        // The hold law after the profile of a position-lost stop.
        let holding = st
            .stop
            .is_some_and(|p| matches!(p.reason, StopReason::PositionLost(_)) && p.done());
        if holding {
            if !st.hold_started {
                st.hold_pl = (mm.pa - mm.pb).map(|p| if p.is_finite() { p } else { T::zero() });
                st.hold_started = true;
            }
            for a in st.axes.iter_mut() {
                if a.law == AxisLaw::Inner {
                    a.law = AxisLaw::Hold;
                }
            }
        }
        let hold = &cfg.stop.hold;
        let (e_hold, t_sigma) = if holding {
            let e = mm.x.add_scalar(-r_used.x);
            (e, self.ring.back(&self.ring.sync_error(&e)))
        } else {
            (SVector::zeros(), SVector::zeros())
        };

        let mut u = inner.step(&mm, &r_used);
        let u_fb = st.fallback.update(&mm, &r_used);
        for i in 0..N {
            let a = &st.axes[i];
            match a.law {
                AxisLaw::Inner => {}
                AxisLaw::Fallback => u[i] = u_fb[i],
                AxisLaw::Brake => {
                    let pl = mm.pa[i] - mm.pb[i];
                    u[i] = centre - cfg.fallback.brake_gain * pl;
                }
                AxisLaw::Hold => {
                    let pl = mm.pa[i] - mm.pb[i];
                    let ed = mm.xdot[i] - r_used.xdot;
                    u[i] = centre
                        - hold.kp * e_hold[i]
                        - hold.kd * ed
                        - hold.kc * t_sigma[i]
                        - hold.kpl * (pl - st.hold_pl[i]);
                }
            }
            u[i] = if u[i].is_finite() {
                valve.clamp_command(u[i])
            } else {
                centre
            };
        }

        // Estimators for the next period.
        for i in 0..N {
            let a = &mut st.axes[i];
            let pa_ok = a.pa.usable().then_some(m.pa[i]);
            let pb_ok = a.pb.usable().then_some(m.pb[i]);
            let model_ok = matches!(a.law, AxisLaw::Inner | AxisLaw::Hold) && a.chambers.started();
            a.chambers.correct(cfg.observer.pressure_gain, pa_ok, pb_ok);
            a.chambers.propagate(
                &cfg.observer,
                &cfg.model,
                &self.law,
                ts,
                u[i],
                mm.x[i],
                mm.xdot[i],
                ps,
            );
            // The load pressure over the coming period: the mean of this
            // period's and the chamber model's prediction of the next.
            let pl = model_ok.then(|| {
                let now = mm.pa[i] - mm.pb[i];
                let next = a.chambers.pa - a.chambers.pb;
                if next.is_finite() {
                    (now + next) * c(0.5)
                } else {
                    now
                }
            });
            let v_sensor = !estimated_v && a.v.usable();
            if a.x.usable() {
                a.obs
                    .update(&cfg.observer, &cfg.model, self.gains, ts, Some(m.x[i]), pl);
            } else if v_sensor {
                a.obs.dead_reckon(ts, m.xdot[i], a.v_prev);
            } else {
                a.obs
                    .update(&cfg.observer, &cfg.model, self.gains, ts, None, pl);
            }
            a.v_prev = mm.xdot[i];
            // Window (the values the residual needs: readings when finite,
            // else the estimates).
            let xv = if m.x[i].is_finite() { m.x[i] } else { mm.x[i] };
            let vv = if m.xdot[i].is_finite() {
                m.xdot[i]
            } else {
                mm.xdot[i]
            };
            if a.win_len == MAX_WINDOW + 1 {
                a.win_x.copy_within(1.., 0);
                a.win_v.copy_within(1.., 0);
                a.win_len -= 1;
            }
            a.win_x[a.win_len] = xv;
            a.win_v[a.win_len] = vv;
            a.win_len += 1;
        }

        // Mode and counters.
        let mode = match st.stop {
            Some(ref p) if p.done() => GuardMode::Holding,
            Some(_) => GuardMode::Stopping,
            None => {
                let all_full = st.supply.report().weight_full
                    && st.axes.iter().all(|a| {
                        a.law == AxisLaw::Inner
                            && a.x.report().weight_full
                            && (estimated_v || a.v.report().weight_full)
                            && a.pa.report().weight_full
                            && a.pb.report().weight_full
                    });
                if all_full {
                    GuardMode::Normal
                } else {
                    GuardMode::Degraded
                }
            }
        };
        if mode != st.mode {
            st.transitions += 1;
            st.mode = mode;
        }
        if new_detections > 0 {
            st.detections += new_detections;
            st.first_detection.get_or_insert(period);
            st.last_detection = Some(period);
        }
        st.period += 1;
        u
    }
}

/// The guard's state.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct GuardState<T: RealField + Copy, const N: usize> {
    axes: [AxisState<T>; N],
    supply: ChannelState<T>,
    ps_good: T,
    stop: Option<StopPlan<T>>,
    last_reference: Option<Reference<T>>,
    fallback: Pid<T, N>,
    hold_pl: SVector<T, N>,
    hold_started: bool,
    mode: GuardMode,
    period: u64,
    detections: u32,
    transitions: u32,
    first_detection: Option<u64>,
    last_detection: Option<u64>,
    peaks: ResidualPeaks<T>,
}

impl<T: RealField + Copy, const N: usize> GuardState<T, N> {
    /// The initial state for `guard`.
    pub fn new(guard: &Guard<T, N>) -> Result<Self, Error> {
        let cfg = guard.config();
        let axis = AxisState {
            x: ChannelState::new(),
            v: ChannelState::new(),
            pa: ChannelState::new(),
            pb: ChannelState::new(),
            obs: AxisObserver::new(),
            chambers: ChamberModel::new(cfg.model.valve.centre),
            win_x: [T::zero(); MAX_WINDOW + 1],
            win_v: [T::zero(); MAX_WINDOW + 1],
            win_len: 0,
            v_prev: T::zero(),
            law: AxisLaw::Inner,
        };
        Ok(Self {
            axes: [axis; N],
            supply: ChannelState::new(),
            ps_good: cfg.model.supply_pressure,
            stop: None,
            last_reference: None,
            fallback: Pid::new(cfg.fallback.pid)?,
            hold_pl: SVector::zeros(),
            hold_started: false,
            mode: GuardMode::Normal,
            period: 0,
            detections: 0,
            transitions: 0,
            first_detection: None,
            last_detection: None,
            peaks: ResidualPeaks {
                position: T::zero(),
                velocity: T::zero(),
                velocity_window: T::zero(),
                pressure: T::zero(),
            },
        })
    }

    /// What the guard did (see [`GuardDiagnostics`]).
    pub fn diagnostics(&self) -> GuardDiagnostics<N> {
        GuardDiagnostics {
            period: self.period,
            mode: self.mode,
            axes: core::array::from_fn(|i| {
                let a = &self.axes[i];
                AxisReport {
                    position: a.x.report(),
                    velocity: a.v.report(),
                    pressure_a: a.pa.report(),
                    pressure_b: a.pb.report(),
                    law: a.law,
                }
            }),
            supply: self.supply.report(),
            stop: self.stop.map(|p| p.reason),
            detections: self.detections,
            transitions: self.transitions,
            first_detection: self.first_detection,
            last_detection: self.last_detection,
        }
    }

    /// The observer's velocity estimate of axis `i` for the next period, m/s.
    pub fn velocity_estimate(&self, i: usize) -> Option<T> {
        self.axes.get(i).map(|a| a.obs.v)
    }

    /// The observer's position estimate of axis `i`, m.
    pub fn position_estimate(&self, i: usize) -> Option<T> {
        self.axes.get(i).map(|a| a.obs.x)
    }

    /// The chamber model's (p_a, p_b) of axis `i` for the next period, Pa.
    pub fn pressure_estimate(&self, i: usize) -> Option<(T, T)> {
        self.axes.get(i).map(|a| (a.chambers.pa, a.chambers.pb))
    }

    /// Largest residuals of healthy channels since the reset.
    pub fn residual_peaks(&self) -> ResidualPeaks<T> {
        self.peaks
    }
}

/// A controller behind the fault guard (implements [`SyncController`]).
#[derive(Copy, Clone, Debug)]
pub struct Guarded<C, T: RealField + Copy, const N: usize> {
    inner: C,
    guard: Guard<T, N>,
    state: GuardState<T, N>,
}

impl<C: SyncController<T, N>, T: RealField + Copy, const N: usize> Guarded<C, T, N> {
    /// Wrap `inner` with the validated `cfg`.
    pub fn new(inner: C, cfg: GuardConfig<T, N>) -> Result<Self, Error> {
        let guard = Guard::new(cfg)?;
        let state = GuardState::new(&guard)?;
        Ok(Self {
            inner,
            guard,
            state,
        })
    }

    /// Wrap `inner` with [`GuardConfig::paper`].
    pub fn paper(inner: C) -> Result<Self, Error> {
        Self::new(inner, GuardConfig::paper())
    }

    /// What the guard did in the last period.
    pub fn diagnostics(&self) -> GuardDiagnostics<N> {
        self.state.diagnostics()
    }

    /// The guard's state (estimates, residual peaks).
    pub fn state(&self) -> &GuardState<T, N> {
        &self.state
    }

    /// The guard (configuration).
    pub fn guard(&self) -> &Guard<T, N> {
        &self.guard
    }

    /// The inner controller.
    pub fn inner(&self) -> &C {
        &self.inner
    }

    /// The inner controller, mutable (e.g. to re-arm it).
    pub fn inner_mut(&mut self) -> &mut C {
        &mut self.inner
    }

    /// Release a latched stop: the caller's reference is followed again
    /// from the next period (the caller should bring it to the held point).
    pub fn rearm(&mut self) {
        self.state.stop = None;
        self.state.hold_started = false;
    }

    /// One period with the guard's diagnostics.
    pub fn update(
        &mut self,
        m: &Measurement<T, N>,
        r: &Reference<T>,
    ) -> (SVector<T, N>, GuardDiagnostics<N>) {
        let u = self.guard.update(&mut self.state, &mut self.inner, m, r);
        (u, self.state.diagnostics())
    }
}

impl<C: SyncController<T, N>, T: RealField + Copy, const N: usize> SyncController<T, N>
    for Guarded<C, T, N>
{
    fn step(&mut self, m: &Measurement<T, N>, r: &Reference<T>) -> SVector<T, N> {
        self.guard.update(&mut self.state, &mut self.inner, m, r)
    }

    fn reset(&mut self) {
        self.inner.reset();
        if let Ok(s) = GuardState::new(&self.guard) {
            self.state = s;
        }
    }
}
