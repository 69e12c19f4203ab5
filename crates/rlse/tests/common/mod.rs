//! Shared helpers for the integration tests.
#![allow(dead_code)]

use core::f64::consts::PI;

use nalgebra::{convert, RealField, SVector, Vector1, Vector3};
use rlse::RlsConfig;

/// docs/model.md §7 defaults for the 3-parameter axis estimator.
pub fn axis_config<T: RealField + Copy>(ts: f64) -> RlsConfig<T, 3> {
    let v = |a: f64, b: f64, c: f64| Vector3::new(convert(a), convert(b), convert(c));
    RlsConfig {
        gamma0: v(100.0, 100.0, 100.0),
        forgetting: convert(0.1),
        normalization: convert(0.1),
        rate_limit: v(10.0, 10.0, 10.0),
        covariance_bound: convert(1000.0),
        theta_min: v(0.0, 0.0, -100.0),
        theta_max: v(300.0, 250.0, 100.0),
        theta0: v(100.0, 80.0, 0.0),
        ts: convert(ts),
    }
}

/// docs/model.md §7 defaults for the 1-parameter estimator.
pub fn scalar_config<T: RealField + Copy>(ts: f64) -> RlsConfig<T, 1> {
    RlsConfig {
        gamma0: Vector1::new(convert(10.0)),
        forgetting: convert(0.1),
        normalization: convert(0.1),
        rate_limit: Vector1::new(convert(5.0)),
        covariance_bound: convert(100.0),
        theta_min: Vector1::new(convert(-100.0)),
        theta_max: Vector1::new(convert(100.0)),
        theta0: Vector1::new(convert(0.0)),
        ts: convert(ts),
    }
}

/// Persistently exciting 3-regressor (multi-sine, plus a biased channel like
/// the constant regressor of an offset/disturbance parameter).
pub fn regressor(t: f64) -> Vector3<f64> {
    let w = 2.0 * PI;
    Vector3::new(
        (w * 0.5 * t).sin() + 0.5 * (w * 3.3 * t).sin(),
        2.0 * (w * 1.1 * t).cos() + 0.3 * (w * 0.13 * t).sin(),
        1.0 + 0.5 * (w * 0.21 * t).sin(),
    )
}

/// xorshift64* PRNG, deterministic.
pub struct XorShift(pub u64);

impl XorShift {
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in [-1, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

pub fn rel_err<const P: usize>(est: &SVector<f64, P>, truth: &SVector<f64, P>) -> f64 {
    est.iter()
        .zip(truth.iter())
        .map(|(e, t)| ((e - t) / t).abs())
        .fold(0.0, f64::max)
}
