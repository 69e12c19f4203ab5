//! Small numeric helpers shared by the crate.

use nalgebra::RealField;

/// `sqrt(x)`, correctly rounded, on the FPU where there is one
/// ([`pneu_fpu::sqrt`]: `vsqrt.f32` on the Cortex-M4F, same bits as the
/// host's).
pub use pneu_fpu::sqrt;

/// Convert an `f64` literal to the scalar type.
#[inline]
pub fn c<T: RealField + Copy>(x: f64) -> T {
    nalgebra::convert(x)
}

/// `max(x, 0)` by one comparison (NaN maps to 0, like `max`): `max`
/// is a call to `fmaxf` on the Cortex-M4F, which has no `vmaxnm`.
#[inline(always)]
pub fn positive_part<T: RealField + Copy>(x: T) -> T {
    if x > T::zero() {
        x
    } else {
        T::zero()
    }
}

/// Clamp `v` to `[lo, hi]`; NaN maps to `lo`.
#[inline]
pub fn clamp<T: RealField + Copy>(v: T, lo: T, hi: T) -> T {
    if v >= hi {
        hi
    } else if v >= lo {
        v
    } else {
        lo
    }
}
