//! Chamber thermodynamics: the polytropic temperature estimate (paper Eq. 6)
//! and the pressure dynamics of one chamber (docs/model.md §2.3).

use crate::num::c;
use nalgebra::RealField;

/// The controller's polytropic temperature estimate (paper Eq. 6):
/// `T = T_s (p / (k p_s))^((n - 1)/n)` with `k = 0.8077` (the chamber pressure
/// at which the air is at supply temperature) and `n` the polytropic exponent.
///
/// Evaluated as `T_s exp((n-1)/n ln(ratio))` (within 2 ulp of `powf`, at a
/// third of its cost: the exponent's logarithm is small, so `exp` adds no
/// error beyond its own half ulp). Hot loops use [`PolytropicLaw`], which
/// also returns `sqrt(T)` for the flow law.
///
/// Defined response for bad input: a non-positive or non-finite pressure ratio
/// gives `T_s` (the temperature is then unknown; the supply temperature is
/// the only defensible guess and keeps every later division finite).
pub fn polytropic_temperature<T: RealField + Copy>(p: T, p_supply: T, t_supply: T, n: T) -> T {
    let ratio = p / (p_supply * c(REST_RATIO));
    if !(ratio > T::zero()) || !ratio.is_finite() {
        return t_supply;
    }
    t_supply * ((n - T::one()) / n * ratio.ln()).exp()
}

/// The pressure ratio p / p_s at which Eq. 6 gives the supply temperature.
const REST_RATIO: f64 = 0.8077;

/// Eq. 6 with its constants evaluated once, returning the temperature and
/// its square root from one `exp` and one `ln`:
/// `sqrt(T) = sqrt(T_s) exp((n-1)/(2n) ln(ratio))`, `T = T_s exp(..)^2`
/// (the orifice law needs `T` and `sqrt(T)`; a separate square root and
/// `powf` would cost three times as much). Agrees with
/// [`polytropic_temperature`] within 4 ulp. Same defined response for bad
/// input (`T_s`, `sqrt(T_s)`).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct PolytropicLaw<T> {
    t_supply: T,
    sqrt_t_supply: T,
    half_exponent: T,
}

impl<T: RealField + Copy> PolytropicLaw<T> {
    /// The law for supply temperature `t_supply` (K) and polytropic
    /// exponent `n`.
    pub fn new(t_supply: T, n: T) -> Self {
        Self {
            t_supply,
            sqrt_t_supply: crate::num::sqrt(t_supply),
            half_exponent: (n - T::one()) / (n * c(2.0)),
        }
    }

    /// `(T, sqrt(T))` of a chamber at pressure `p` with supply `p_supply`.
    #[inline]
    pub fn temperature_and_root(&self, p: T, p_supply: T) -> (T, T) {
        let ratio = p / (p_supply * c(REST_RATIO));
        if !(ratio > T::zero()) || !ratio.is_finite() {
            return (self.t_supply, self.sqrt_t_supply);
        }
        let root = (self.half_exponent * ratio.ln()).exp();
        (self.t_supply * root * root, self.sqrt_t_supply * root)
    }

    /// `sqrt(T_s)`.
    pub fn sqrt_t_supply(&self) -> T {
        self.sqrt_t_supply
    }
}

/// Rate of change of one chamber's pressure (docs/model.md §2.3):
///
/// `dp/dt = gamma R / V * enthalpy_flow - gamma * dV/dt * p / V + (gamma - 1)/V * Qdot`
///
/// where `enthalpy_flow = sum(mdot_in T_in) - sum(mdot_out T)` (kg K/s),
/// `dv_dt` the volume rate (A xd for chamber a, -A xd for chamber b) and
/// `heat_flow` Qdot = h S (T_wall - T) in W.
pub fn chamber_pressure_rate<T: RealField + Copy>(
    gamma: T,
    r: T,
    volume: T,
    pressure: T,
    enthalpy_flow: T,
    dv_dt: T,
    heat_flow: T,
) -> T {
    (gamma * r * enthalpy_flow - gamma * dv_dt * pressure + (gamma - T::one()) * heat_flow) / volume
}
