//! Chamber thermodynamics: the polytropic temperature estimate (paper Eq. 6)
//! and the pressure dynamics of one chamber (docs/model.md §2.3).

use crate::num::c;
use nalgebra::RealField;

/// The controller's polytropic temperature estimate (paper Eq. 6):
/// `T = T_s (p / (k p_s))^((n - 1)/n)` with `k = 0.8077` (the chamber pressure
/// at which the air is at supply temperature) and `n` the polytropic exponent.
///
/// Defined response for bad input: a non-positive or non-finite pressure ratio
/// gives `T_s` (the temperature is then unknown; the supply temperature is
/// the only defensible guess and keeps every later division finite).
pub fn polytropic_temperature<T: RealField + Copy>(p: T, p_supply: T, t_supply: T, n: T) -> T {
    let ratio = p / (p_supply * c(0.8077));
    if !(ratio > T::zero()) || !ratio.is_finite() {
        return t_supply;
    }
    t_supply * ratio.powf((n - T::one()) / n)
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
