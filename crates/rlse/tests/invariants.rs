//! Property tests: box, rate limit and covariance invariants hold for random,
//! huge and adversarial data (f64 and f32), and rejected samples leave the
//! state untouched.

mod common;

use common::axis_config;
use nalgebra::{convert, Cholesky, Matrix3, RealField, SMatrix, SVector, Vector3};
use proptest::prelude::*;
use rlse::{BadData, Rls, RlsConfig};

/// Mostly ordinary values, plus a wide range of magnitudes and extreme values.
fn scalar() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -10.0..10.0f64,
        3 => (-30i32..=30, -1.0..1.0f64).prop_map(|(e, m)| m * 10f64.powi(e)),
        1 => prop_oneof![
            Just(0.0),
            Just(1e30),
            Just(-1e30),
            Just(1e-30),
            Just(1e15),
            Just(f64::MAX / 8.0),
            Just(-f64::MAX),
            Just(f64::MIN_POSITIVE),
            Just(5e-324),
        ],
    ]
}

/// A sample (phi, y), repeated `n` times (sticky excitation drives the
/// covariance towards its limits).
fn samples() -> impl Strategy<Value = Vec<([f64; 3], f64, usize)>> {
    prop::collection::vec(
        (
            [scalar(), scalar(), scalar()],
            scalar(),
            prop_oneof![3 => Just(1usize), 1 => 1usize..200],
        ),
        1..40,
    )
}

fn pow10(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo..hi).prop_map(|e| 10f64.powf(e))
}

fn config() -> impl Strategy<Value = RlsConfig<f64, 3>> {
    let defaults = Just(axis_config::<f64>(1e-3));
    let random = (
        [pow10(-2.0, 3.0), pow10(-2.0, 3.0), pow10(-2.0, 3.0)],
        prop_oneof![Just(0.0), Just(0.1), 0.0..10.0f64],
        prop_oneof![Just(0.0), Just(0.1), 0.0..1.0f64],
        [pow10(-1.0, 2.0), pow10(-1.0, 2.0), pow10(-1.0, 2.0)],
        pow10(0.0, 4.0),
        pow10(-4.0, -2.0),
        [
            (-100.0..100.0f64, 0.01..200.0f64, 0.0..1.0f64),
            (-100.0..100.0f64, 0.01..200.0f64, 0.0..1.0f64),
            (-100.0..100.0f64, 0.01..200.0f64, 0.0..1.0f64),
        ],
    )
        .prop_map(|(g, alpha, nu, rate, rho, ts, bx)| {
            let lo = Vector3::from_fn(|i, _| bx[i].0);
            let hi = Vector3::from_fn(|i, _| bx[i].0 + bx[i].1);
            let th0 = Vector3::from_fn(|i, _| bx[i].0 + bx[i].1 * bx[i].2);
            RlsConfig {
                gamma0: Vector3::from(g),
                forgetting: alpha,
                normalization: nu,
                rate_limit: Vector3::from(rate),
                covariance_bound: rho,
                theta_min: lo,
                theta_max: hi,
                theta0: th0.zip_zip_map(&lo, &hi, |t, l, h| t.clamp(l, h)),
                ts,
            }
        });
    prop_oneof![1 => defaults, 3 => random]
}

/// Checks every invariant on the current state; `prev` is the state before
/// the update and `accepted` whether it was accepted.
fn check<T: RealField + Copy + Into<f64>, const P: usize>(
    rls: &Rls<T, P>,
    prev: &Rls<T, P>,
    phi: &SVector<T, P>,
    y: T,
    res: &Result<rlse::Step<T>, BadData>,
) -> Result<(), TestCaseError> {
    let f = |v: T| -> f64 { v.into() };
    if let Err(BadData::NonFiniteUpdate) = res {
        // Only an overflowing prediction error eps = phi^T theta_hat - y may
        // cause a rejection of finite data.
        let phi_max = phi.iter().map(|v| f(*v).abs()).fold(0.0, f64::max);
        let th_sum: f64 = prev.estimate().iter().map(|v| f(*v).abs()).sum();
        let bound = phi_max * th_sum + f(y).abs();
        let tmax = f(T::max_value().unwrap());
        prop_assert!(bound > 0.5 * tmax, "rejected although |eps| <= {bound:e}");
    }
    let cfg = rls.config();
    let theta = rls.estimate().map(f);
    let lo = cfg.theta_min.map(f);
    let hi = cfg.theta_max.map(f);
    for i in 0..P {
        prop_assert!(
            lo[i] <= theta[i] && theta[i] <= hi[i],
            "theta {theta} outside box"
        );
    }
    let rate = rls.rate().map(f);
    let rate_norm = rate.norm();
    let m = f(rls.rate_limit_norm());
    let eps: f64 = f(T::default_epsilon());
    prop_assert!(
        rate_norm <= m * (1.0 + 16.0 * eps),
        "rate {rate_norm} > {m}"
    );

    let g: SMatrix<f64, P, P> = rls.covariance().map(f);
    prop_assert_eq!(g, g.transpose(), "covariance not symmetric");
    prop_assert!(g.iter().all(|v| v.is_finite()));
    prop_assert!(
        Cholesky::new(g).is_some(),
        "covariance not PD (Cholesky): {}",
        g
    );
    let (lmin, lmax) = extreme_eigenvalues(&g);
    prop_assert!(lmin > 0.0, "lambda_min {lmin}");
    let rho = f(cfg.covariance_bound);
    let a = 1.0 + f(cfg.forgetting) * f(cfg.ts);
    let g0max = cfg.gamma0.map(f).max();
    prop_assert!(
        lmax <= (rho * a).max(g0max) * (1.0 + 64.0 * eps),
        "lambda_max {lmax} > bound {}",
        (rho * a).max(g0max)
    );
    match res {
        Ok(step) => {
            prop_assert!(f(step.prediction_error).is_finite());
        }
        Err(_) => {
            prop_assert_eq!(rls.estimate(), prev.estimate());
            prop_assert_eq!(rls.covariance(), prev.covariance());
            prop_assert!(rate_norm == 0.0);
        }
    }
    Ok(())
}

/// Largest observed condition number, for the record.
fn condition<T: RealField + Copy + Into<f64>, const P: usize>(rls: &Rls<T, P>) -> f64 {
    let g: SMatrix<f64, P, P> = rls.covariance().map(|v| v.into());
    let (lmin, lmax) = extreme_eigenvalues(&g);
    lmax / lmin
}

/// (lambda_min, lambda_max) of a symmetric P x P matrix, P <= 3: embedded in a
/// 3 x 3 matrix padded with g[0][0] on the diagonal (a Rayleigh quotient, so it
/// lies between the extreme eigenvalues and does not change them).
fn extreme_eigenvalues<const P: usize>(g: &SMatrix<f64, P, P>) -> (f64, f64) {
    assert!(P <= 3);
    let m = Matrix3::from_fn(|i, j| {
        if i < P && j < P {
            g[(i, j)]
        } else if i == j {
            g[(0, 0)]
        } else {
            0.0
        }
    });
    let e = m.symmetric_eigen().eigenvalues;
    (e.min(), e.max())
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 512,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn invariants_hold_f64(cfg in config(), data in samples()) {
        let mut rls = Rls::new(cfg).unwrap();
        for (phi, y, n) in data {
            let phi = SVector::<f64, 3>::from(phi);
            for _ in 0..n {
                let prev = rls;
                let res = rls.update(&phi, y);
                check(&rls, &prev, &phi, y, &res)?;
            }
        }
    }

    #[test]
    fn invariants_hold_f32(cfg in config(), data in samples()) {
        let c32 = RlsConfig::<f32, 3> {
            gamma0: cfg.gamma0.map(|v| v as f32),
            forgetting: cfg.forgetting as f32,
            normalization: cfg.normalization as f32,
            rate_limit: cfg.rate_limit.map(|v| v as f32),
            covariance_bound: cfg.covariance_bound as f32,
            theta_min: cfg.theta_min.map(|v| v as f32),
            theta_max: cfg.theta_max.map(|v| v as f32),
            theta0: cfg.theta0.map(|v| v as f32),
            ts: cfg.ts as f32,
        };
        // the f32 rounding of the box may make it degenerate; skip those
        prop_assume!(c32.validate().is_ok());
        let mut rls = Rls::new(c32).unwrap();
        for (phi, y, n) in data {
            // f64 -> f32 saturates huge values to +-inf: those are rejected
            let phi = SVector::<f64, 3>::from(phi).map(|v| v as f32);
            for _ in 0..n {
                let prev = rls;
                let res = rls.update(&phi, y as f32);
                if !phi.iter().all(|v| v.is_finite()) {
                    prop_assert_eq!(res.unwrap_err(), BadData::NonFiniteRegressor);
                }
                check(&rls, &prev, &phi, y as f32, &res)?;
            }
        }
    }

    #[test]
    fn invariants_hold_scalar(phi in prop::collection::vec((scalar(), scalar()), 1..300)) {
        let mut rls = Rls::new(common::scalar_config::<f64>(1e-3)).unwrap();
        for (p, y) in phi {
            let prev = rls;
            let phi = nalgebra::Vector1::new(p);
            let res = rls.update(&phi, y);
            check(&rls, &prev, &phi, y, &res)?;
        }
    }
}

/// Deterministic stress: long stretches of huge regressors along one axis
/// mixed with tiny/ordinary ones along others drive an exact-arithmetic
/// covariance to a condition number far beyond 1/eps; the PD guard keeps it
/// numerically positive definite.
fn stress<T: RealField + Copy + Into<f64>>(label: &str, big: f64) {
    let f = |v: T| -> f64 { v.into() };
    for nu in [0.0, 0.1] {
        let mut cfg = axis_config::<T>(1e-3);
        cfg.normalization = convert(nu);
        let mut rls = Rls::<T, 3>::new(cfg).unwrap();
        let mut worst: f64 = 0.0;
        let mut rejected = 0;
        let phis = [
            Vector3::new(big, 0.0, 0.0),
            Vector3::new(big, 1.0, 0.0),
            Vector3::new(0.0, 1e-3, 1.0),
            Vector3::new(1.0, 1.0, 1.0),
            Vector3::new(0.0, 0.0, 0.0),
        ];
        for round in 0..40 {
            let phi = phis[round % phis.len()].map(|v| convert::<f64, T>(v));
            for _ in 0..2000 {
                let prev = rls;
                let res = rls.update(&phi, convert(3.0));
                if res.is_err() {
                    rejected += 1;
                }
                check(&rls, &prev, &phi, convert(3.0), &res).unwrap();
            }
            worst = worst.max(condition(&rls));
        }
        println!("{label} stress (nu={nu}, |phi|={big:e}): worst condition number {worst:.2e}, rejected {rejected}");
        assert_eq!(rejected, 0);
        // condition number stays below about 1/delta (delta = 128 eps)
        let eps: f64 = f(T::default_epsilon());
        assert!(worst < 2.0 / (128.0 * eps), "{worst}");
    }
}

#[test]
fn stress_huge_regressor_f64() {
    stress::<f64>("f64", 1e30);
    stress::<f64>("f64", 1e150);
    stress::<f64>("f64", 1e300);
}

#[test]
fn stress_huge_regressor_f32() {
    stress::<f32>("f32", 1e30);
    stress::<f32>("f32", 1e6);
}
