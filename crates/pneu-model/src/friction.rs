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

/// `(v/v_s)^2` beyond which [`stribeck_magnitude`] skips the `exp`: there
/// `(F_s - F_c) exp(-(v/v_s)^2)` is below a quarter of `F_c`'s last bit
/// (f32 and f64, for `F_s - F_c <= 1000 F_c`), so the sum rounds to `F_c`
/// exactly and skipping it changes no bit. `exp(-45) = 2.9e-20`, and
/// `1000 * 2.9e-20 < 2^-52 / 4 = 5.6e-17`.
pub const STRIBECK_EXP_CUTOFF: f64 = 45.0;

/// Magnitude of the rig's Stribeck friction at sliding speed `v` (without the
/// viscous term): `F_c + (F_s - F_c) exp(-(v/v_s)^2)`.
///
/// At high speed (`(v/v_s)^2 > 45`, 67 mm/s for v_s = 10 mm/s) the exp
/// term is below the last bit of `F_c` and is not computed (the result is
/// the same to the bit; see [`STRIBECK_EXP_CUTOFF`]).
#[inline]
pub fn stribeck_magnitude<T: RealField + Copy>(
    v: T,
    coulomb: T,
    stiction: T,
    stribeck_velocity: T,
) -> T {
    let q = v / stribeck_velocity;
    let q2 = q * q;
    let excess = stiction - coulomb;
    if q2 > c(STRIBECK_EXP_CUTOFF) && excess <= coulomb * c(1000.0) && excess >= T::zero() {
        return coulomb;
    }
    coulomb + excess * (-q2).exp()
}

/// [`stribeck_magnitude`] with `1 / v_s` given (the rig's inner loop).
#[inline]
pub(crate) fn stribeck_magnitude_inv<T: RealField + Copy>(
    v: T,
    coulomb: T,
    stiction: T,
    inv_stribeck_velocity: T,
) -> T {
    let q = v * inv_stribeck_velocity;
    let q2 = q * q;
    let excess = stiction - coulomb;
    if q2 > c(STRIBECK_EXP_CUTOFF) && excess <= coulomb * c(1000.0) && excess >= T::zero() {
        return coulomb;
    }
    coulomb + excess * (-q2).exp()
}
