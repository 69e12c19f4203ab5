//! Friction: the controller's smooth Coulomb sign (docs/model.md §2.1) and the rig's
//! Stribeck curve (docs/model.md §2.7).

use crate::num::c;
use nalgebra::RealField;

/// Slope of the smooth sign at zero velocity, 1/(m/s) (docs/model.md §2.1: 1000).
pub const SMOOTH_SIGN_SLOPE: f64 = 1000.0;

/// The controller's smooth Coulomb shape `S_f(v) = (2/pi) atan(1000 v)`.
pub fn smooth_sign<T: RealField + Copy>(v: T) -> T {
    c::<T>(2.0) / T::pi() * (v * c(SMOOTH_SIGN_SLOPE)).atan()
}

/// Derivative `S_f'(v) = (2/pi) 1000 / (1 + (1000 v)^2)`.
pub fn smooth_sign_derivative<T: RealField + Copy>(v: T) -> T {
    let k: T = c(SMOOTH_SIGN_SLOPE);
    let kv = k * v;
    c::<T>(2.0) / T::pi() * k / (T::one() + kv * kv)
}

/// Magnitude of the rig's Stribeck friction at sliding speed `v` (without the
/// viscous term): `F_c + (F_s - F_c) exp(-(v/v_s)^2)`.
pub fn stribeck_magnitude<T: RealField + Copy>(
    v: T,
    coulomb: T,
    stiction: T,
    stribeck_velocity: T,
) -> T {
    let q = v / stribeck_velocity;
    coulomb + (stiction - coulomb) * (-(q * q)).exp()
}
