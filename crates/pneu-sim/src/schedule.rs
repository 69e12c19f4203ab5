//! What happens to the rig during a run: external loads and changes of its
//! true parameters at given times.

use nalgebra::{RealField, SVector};
use pneu_model::{AxisTruth, Error, Rig};

/// An external load force on one axis, active for `start <= t < end`.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct LoadEvent<T> {
    /// Axis index, 0-based.
    pub axis: usize,
    /// Force F_L, N (enters the piston's equation of motion as -F_L: a
    /// positive load pushes towards -x).
    pub force: T,
    /// Start, s.
    pub start: f64,
    /// End (exclusive), s.
    pub end: f64,
}

impl<T: RealField + Copy> LoadEvent<T> {
    /// Whether the load acts at `t`.
    pub fn active(&self, t: f64) -> bool {
        t >= self.start && t < self.end
    }
}

/// The load force on every axis at `t`: the sum of the active events.
pub fn load_at<T: RealField + Copy, const N: usize>(
    events: &[LoadEvent<T>],
    t: f64,
) -> SVector<T, N> {
    let mut f = SVector::<T, N>::zeros();
    for e in events.iter().filter(|e| e.active(t) && e.axis < N) {
        f[e.axis] += e.force;
    }
    f
}

/// A true parameter of the rig that a schedule may change (any field
/// [`Rig::set_axis_truth`] accepts, and the supply pressure).
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(tag = "field", content = "value", rename_all = "snake_case")
)]
pub enum TruthField<T> {
    /// Moving mass M, kg.
    Mass(T),
    /// Viscous friction b, N s/m.
    Viscous(T),
    /// Coulomb friction F_c, N.
    Coulomb(T),
    /// Static friction F_s, N.
    Stiction(T),
    /// Stribeck velocity v_s, m/s.
    StribeckVelocity(T),
    /// Valve flow gain relative to the nominal table.
    ValveGain(T),
    /// Spool natural frequency, Hz.
    ValveFrequency(T),
    /// Spool damping ratio.
    ValveDamping(T),
    /// Supply pressure p_s, Pa absolute (the whole rig; `axis` ignored).
    SupplyPressure(T),
}

impl<T: RealField + Copy> TruthField<T> {
    /// Apply to one axis's truth (the supply pressure is not an axis
    /// field: unchanged here).
    pub fn apply(&self, a: &mut AxisTruth<T>) {
        match *self {
            TruthField::Mass(v) => a.mass = v,
            TruthField::Viscous(v) => a.viscous = v,
            TruthField::Coulomb(v) => a.coulomb = v,
            TruthField::Stiction(v) => a.stiction = v,
            TruthField::StribeckVelocity(v) => a.stribeck_velocity = v,
            TruthField::ValveGain(v) => a.valve_gain = v,
            TruthField::ValveFrequency(v) => a.valve_frequency = v,
            TruthField::ValveDamping(v) => a.valve_damping = v,
            TruthField::SupplyPressure(_) => {}
        }
    }
}

/// A change of the rig's truth at time `at` on one axis (`axis: None`: every
/// axis), applied once, in the first period with `t >= at`.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TruthChange<T> {
    /// When, s.
    pub at: f64,
    /// Axis index, 0-based, or None for every axis.
    #[cfg_attr(feature = "serde", serde(default))]
    pub axis: Option<usize>,
    /// What changes to what.
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub change: TruthField<T>,
}

impl<T: RealField + Copy> TruthChange<T> {
    /// Whether it falls into the period `k` of length `ts` (t = k ts).
    pub fn due(&self, k: usize, ts: f64) -> bool {
        let t = k as f64 * ts;
        let before = if k == 0 {
            f64::NEG_INFINITY
        } else {
            (k - 1) as f64 * ts
        };
        self.at <= t && self.at > before
    }

    /// Apply to the running rig (state kept). An invalid value changes
    /// nothing and names the field.
    pub fn apply<const N: usize>(&self, rig: &mut Rig<T, N>) -> Result<(), Error> {
        if let TruthField::SupplyPressure(p) = self.change {
            return rig.set_supply_pressure(p);
        }
        let mut axes = rig.config().axes;
        for (i, a) in axes.iter_mut().enumerate() {
            if self.axis.is_none_or(|j| j == i) {
                self.change.apply(a);
            }
        }
        rig.set_axis_truth(axes)
    }
}
