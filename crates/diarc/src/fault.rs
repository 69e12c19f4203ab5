//! Measurement validation and the fault policy (what the controller does in
//! a period whose data it cannot trust, and how it comes back).
//!
//! Every period, before anything else, the measurement is checked against
//! [`MeasurementLimits`] (supply first, then axis by axis: position,
//! velocity, chamber a, chamber b):
//!
//! | signal | fault when | kind |
//! |---|---|---|
//! | any | NaN or infinite | [`FaultKind::NonFinite`] |
//! | position x_i | `|x_i| > L/2 + position_margin` | [`FaultKind::OutOfRange`] |
//! | velocity xd_i | `|xd_i| > velocity_max` | [`FaultKind::OutOfRange`] |
//! | pressure pa_i, pb_i | outside `(pressure_min, pressure_max_ratio * p_s]` | [`FaultKind::OutOfRange`] |
//! | supply p_s | outside `(pressure_min, pressure_max_ratio * p_s]` | [`FaultKind::OutOfRange`] |
//! | supply p_s | below `supply_min` | [`FaultKind::Low`] |
//!
//! (`p_s` in the bounds is the *nominal* supply pressure of the
//! configuration's [`pneu_model::PlantModel`], `L` its stroke.) The first
//! offending signal is reported as a [`MeasurementFault`].
//!
//! A period with a fault (a measurement fault, a non-finite reference, or a
//! latched fault awaiting [`crate::Controller::rearm`]) is a *fault period*:
//! every valve gets [`FaultPolicy::safe_command`] (default: the valve centre,
//! the pistons hold), and nothing is updated - not Z, not dc1/dc2, not the
//! estimates or covariances (their rates are set to 0), not the filters. The
//! safe command is remembered as the applied command (it is what drove the
//! pressures). See the crate docs for the resume behaviour.

use crate::error::{check, Error};
use nalgebra::{RealField, SVector};
use pneu_model::{convert as c, Measurement};

/// Which measured signal a [`MeasurementFault`] is about.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Signal {
    /// Position x_i.
    Position,
    /// Velocity xd_i.
    Velocity,
    /// Chamber a pressure pa_i.
    PressureA,
    /// Chamber b pressure pb_i.
    PressureB,
    /// Supply pressure p_s (common to all axes).
    Supply,
}

/// What is wrong with the signal.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum FaultKind {
    /// NaN or infinite.
    NonFinite,
    /// Finite but outside its plausible range (see [`MeasurementLimits`]).
    OutOfRange,
    /// The supply pressure is below [`MeasurementLimits::supply_min`]: too
    /// low to move the pistons.
    Low,
}

/// A measurement the controller rejected: which axis, which signal, why.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub struct MeasurementFault {
    /// The axis (0-based); `None` for [`Signal::Supply`], which all axes share.
    pub axis: Option<usize>,
    /// The signal.
    pub signal: Signal,
    /// What is wrong with it.
    pub kind: FaultKind,
}

/// Plausibility limits of the measurement (see the module docs). An
/// infinite limit disables that check; finiteness is always checked.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct MeasurementLimits<T> {
    /// How far beyond the end stops `+-L/2` a measured position may lie, m
    /// (default 5 mm; `>= 0`).
    pub position_margin: T,
    /// Largest plausible |velocity|, m/s (default 10 m/s, about three times
    /// the DGC-25's rated maximum; `> 0`).
    pub velocity_max: T,
    /// Absolute pressures (chambers and supply) must exceed this, Pa
    /// (default 0: a pressure reading of 0 or below is a sensor fault;
    /// `-inf` disables the check).
    pub pressure_min: T,
    /// Pressures (chambers and supply) must be at most `ratio * p_s` with
    /// the nominal supply pressure p_s (default 1.5; `> 0`).
    pub pressure_max_ratio: T,
    /// Lowest supply pressure that can still move the pistons, Pa absolute
    /// (default 2e5 Pa; `>= 0`, 0 disables the check).
    pub supply_min: T,
}

impl<T: RealField + Copy> MeasurementLimits<T> {
    /// The defaults: 5 mm beyond the stops, 10 m/s, pressures in
    /// `(0, 1.5 p_s]`, supply at least 2e5 Pa.
    pub fn paper() -> Self {
        Self {
            position_margin: c(5e-3),
            velocity_max: c(10.0),
            pressure_min: T::zero(),
            pressure_max_ratio: c(1.5),
            supply_min: c(2e5),
        }
    }

    /// Only finiteness is checked (every range check disabled).
    pub fn finite_only() -> Self {
        let inf = T::one() / T::zero();
        Self {
            position_margin: inf,
            velocity_max: inf,
            pressure_min: -inf,
            pressure_max_ratio: inf,
            supply_min: T::zero(),
        }
    }

    /// Check the fields (NaN is never allowed; `+inf` disables a check).
    pub fn validate(&self) -> Result<(), Error> {
        non_nan_at_least(self.position_margin, T::zero(), false, "position_margin")?;
        non_nan_at_least(self.velocity_max, T::zero(), true, "velocity_max")?;
        #[allow(clippy::eq_op)]
        if self.pressure_min != self.pressure_min || self.pressure_min == T::one() / T::zero() {
            return Err(Error::NonFinite("pressure_min"));
        }
        non_nan_at_least(
            self.pressure_max_ratio,
            T::zero(),
            true,
            "pressure_max_ratio",
        )?;
        check::non_negative(self.supply_min, "supply_min")
    }
}

impl<T: RealField + Copy> Default for MeasurementLimits<T> {
    fn default() -> Self {
        Self::paper()
    }
}

fn non_nan_at_least<T: RealField + Copy>(
    v: T,
    lo: T,
    strict: bool,
    name: &'static str,
) -> Result<(), Error> {
    #[allow(clippy::eq_op)]
    let nan = v != v;
    if nan || v == -(T::one() / T::zero()) {
        return Err(Error::NonFinite(name));
    }
    match (strict, v > lo, v >= lo) {
        (true, false, _) => Err(Error::NonPositive(name)),
        (false, _, false) => Err(Error::Negative(name)),
        _ => Ok(()),
    }
}

/// When the controller leaves a fault response.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Resume {
    /// On the first period whose measurement is valid again.
    Automatic,
    /// A measurement fault latches: the safe command stays (fault
    /// [`crate::Fault::AwaitingRearm`]) until [`crate::Controller::rearm`]
    /// is called, and then the first valid period resumes.
    Rearm,
}

/// What a fault period commands and how the controller resumes.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct FaultPolicy<T: RealField + Copy, const N: usize> {
    /// Resume automatically or after an explicit re-arm.
    pub resume: Resume,
    /// The command of every axis in a fault period, V, inside the valve's
    /// range (default: the valve centre, 5 V: both chambers closed, the
    /// pistons hold).
    pub safe_command: SVector<T, N>,
}

impl<T: RealField + Copy, const N: usize> FaultPolicy<T, N> {
    /// Automatic resume, valve centre `centre` on every axis.
    pub fn centred(centre: T) -> Self {
        Self {
            resume: Resume::Automatic,
            safe_command: SVector::repeat(centre),
        }
    }
}

/// The limits of [`MeasurementLimits`] made absolute for one configuration.
#[derive(Copy, Clone, Debug, PartialEq)]
pub(crate) struct Bounds<T> {
    pub x_max: T,
    pub v_max: T,
    pub p_min: T,
    pub p_max: T,
    pub supply_min: T,
}

impl<T: RealField + Copy> Bounds<T> {
    pub fn new(limits: &MeasurementLimits<T>, half_stroke: T, supply: T) -> Self {
        Self {
            x_max: half_stroke + limits.position_margin,
            v_max: limits.velocity_max,
            p_min: limits.pressure_min,
            p_max: limits.pressure_max_ratio * supply,
            supply_min: limits.supply_min,
        }
    }

    fn pressure(&self, p: T) -> Option<FaultKind> {
        if !p.is_finite() {
            Some(FaultKind::NonFinite)
        } else if !(p > self.p_min) || p > self.p_max {
            Some(FaultKind::OutOfRange)
        } else {
            None
        }
    }

    fn magnitude(v: T, max: T) -> Option<FaultKind> {
        if !v.is_finite() {
            Some(FaultKind::NonFinite)
        } else if v.abs() > max {
            Some(FaultKind::OutOfRange)
        } else {
            None
        }
    }

    /// The first offending signal of `m`, if any (supply first, then axis
    /// by axis: position, velocity, pa, pb).
    pub fn check<const N: usize>(&self, m: &Measurement<T, N>) -> Option<MeasurementFault> {
        let ps = m.p_supply;
        let supply = self.pressure(ps).or_else(|| {
            if ps < self.supply_min {
                Some(FaultKind::Low)
            } else {
                None
            }
        });
        if let Some(kind) = supply {
            return Some(MeasurementFault {
                axis: None,
                signal: Signal::Supply,
                kind,
            });
        }
        for i in 0..N {
            let found = [
                (Signal::Position, Self::magnitude(m.x[i], self.x_max)),
                (Signal::Velocity, Self::magnitude(m.xdot[i], self.v_max)),
                (Signal::PressureA, self.pressure(m.pa[i])),
                (Signal::PressureB, self.pressure(m.pb[i])),
            ]
            .into_iter()
            .find_map(|(signal, kind)| kind.map(|k| (signal, k)));
            if let Some((signal, kind)) = found {
                return Some(MeasurementFault {
                    axis: Some(i),
                    signal,
                    kind,
                });
            }
        }
        None
    }
}
