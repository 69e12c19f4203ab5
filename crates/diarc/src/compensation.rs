//! Fast dynamic compensation with projection (paper Eqs. 24 and 40).
//!
//! ```text
//! d/dt dc_hat = 0              if |dc_hat| >= dcM and dc_hat * s > 0
//!             = gamma_c * s    otherwise
//! ```
//!
//! with `s = r` for dc1 (Step 1) and `s = e_p` for dc2 (Step 2), per axis
//! (the gains are diagonal). Discretized by forward Euler at Ts, followed by
//! a clamp to `[-dcM, dcM]`, so `|dc_hat| <= dcM` holds after every period,
//! not only in the limit.

use nalgebra::{RealField, SVector};
use pneu_model::clamp;

/// The projected rate `Proj(gamma_c * s)` for one axis.
///
/// A non-finite `s` gives rate 0 (the compensation holds).
pub fn projected_rate<T: RealField + Copy>(dc: T, s: T, gamma: T, bound: T) -> T {
    let rate = gamma * s;
    if !rate.is_finite() {
        return T::zero();
    }
    if dc.abs() >= bound && dc * s > T::zero() {
        T::zero()
    } else {
        rate
    }
}

/// One forward-Euler step `dc + ts * rate`, clamped to `[-bound, bound]`. A
/// non-finite result keeps `dc`.
pub fn euler_step<T: RealField + Copy>(dc: T, rate: T, ts: T, bound: T) -> T {
    let next = dc + ts * rate;
    if next.is_finite() {
        clamp(next, -bound, bound)
    } else {
        clamp(dc, -bound, bound)
    }
}

/// [`projected_rate`] for every axis.
pub fn projected_rates<T: RealField + Copy, const N: usize>(
    dc: &SVector<T, N>,
    s: &SVector<T, N>,
    gamma: &SVector<T, N>,
    bound: &SVector<T, N>,
) -> SVector<T, N> {
    SVector::from_fn(|i, _| projected_rate(dc[i], s[i], gamma[i], bound[i]))
}

/// [`euler_step`] for every axis.
pub fn euler_steps<T: RealField + Copy, const N: usize>(
    dc: &SVector<T, N>,
    rate: &SVector<T, N>,
    ts: T,
    bound: &SVector<T, N>,
) -> SVector<T, N> {
    SVector::from_fn(|i, _| euler_step(dc[i], rate[i], ts, bound[i]))
}
