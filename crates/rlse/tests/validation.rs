//! Bad data handling and configuration validation.

mod common;

use common::{axis_config, regressor};
use nalgebra::{Vector1, Vector3};
use rlse::{BadData, Error, Rls, RlsConfig};

const TS: f64 = 1e-3;

/// An estimator with a non-trivial state (nonzero rate, non-diagonal Gamma).
fn warmed_up() -> Rls<f64, 3> {
    let mut rls = Rls::new(axis_config(TS)).unwrap();
    let truth = Vector3::new(150.0, 120.0, 20.0);
    for n in 0..500 {
        let phi = regressor(n as f64 * TS);
        rls.update(&phi, phi.dot(&truth)).unwrap();
    }
    assert!(rls.rate().norm() > 0.0);
    rls
}

#[test]
fn non_finite_regressor_or_output_is_rejected_without_side_effects() {
    let cases: [(Vector3<f64>, f64, BadData); 6] = [
        (
            Vector3::new(f64::NAN, 1.0, 1.0),
            1.0,
            BadData::NonFiniteRegressor,
        ),
        (
            Vector3::new(1.0, f64::INFINITY, 1.0),
            1.0,
            BadData::NonFiniteRegressor,
        ),
        (
            Vector3::new(1.0, 1.0, f64::NEG_INFINITY),
            f64::NAN,
            BadData::NonFiniteRegressor,
        ),
        (
            Vector3::new(1.0, 1.0, 1.0),
            f64::NAN,
            BadData::NonFiniteOutput,
        ),
        (
            Vector3::new(1.0, 1.0, 1.0),
            f64::INFINITY,
            BadData::NonFiniteOutput,
        ),
        // finite inputs whose prediction error overflows
        (Vector3::repeat(f64::MAX), 0.0, BadData::NonFiniteUpdate),
    ];
    for (phi, y, expected) in cases {
        let mut rls = warmed_up();
        let before = rls;
        assert_eq!(rls.update(&phi, y), Err(expected));
        assert_eq!(rls.estimate(), before.estimate());
        assert_eq!(rls.covariance(), before.covariance());
        assert_eq!(rls.rate(), &Vector3::zeros());
        // and the estimator keeps working afterwards
        let phi = regressor(0.7);
        assert!(rls.update(&phi, 1.0).is_ok());
    }
    assert!(BadData::NonFiniteUpdate.to_string().contains("update"));
}

#[test]
fn f32_bad_data() {
    let mut rls = Rls::<f32, 1>::new(common::scalar_config(1e-3)).unwrap();
    let before = rls;
    assert_eq!(
        rls.update(&Vector1::new(f32::NAN), 1.0),
        Err(BadData::NonFiniteRegressor)
    );
    assert_eq!(
        rls.update(&Vector1::new(1.0), f32::INFINITY),
        Err(BadData::NonFiniteOutput)
    );
    assert_eq!(rls, before);
}

#[test]
fn huge_but_finite_inputs_are_handled() {
    // Huge regressors are processed (not rejected) thanks to the internal
    // scaling, in f64 and f32, including nu = 0.
    for nu in [0.0, 0.1] {
        let mut cfg = axis_config::<f64>(TS);
        cfg.normalization = nu;
        let mut rls = Rls::new(cfg).unwrap();
        let step = rls
            .update(&Vector3::new(1e300, -1e200, 3.0), 1e305)
            .unwrap();
        assert!(step.prediction_error.is_finite());
        assert!(step.rate_saturated);
        assert!(rls.rate().norm() <= rls.rate_limit_norm() * (1.0 + 1e-12));

        let mut cfg = axis_config::<f32>(1e-3);
        cfg.normalization = nu as f32;
        let mut rls = Rls::new(cfg).unwrap();
        assert!(rls.update(&Vector3::new(1e30, 1e-30, -1e20), 1e35).is_ok());
        assert!(rls.update(&Vector3::new(3e38, 3e38, 3e38), -3e38).is_err());
        assert!(rls.covariance().iter().all(|v| v.is_finite()));
    }
}

#[test]
fn hold_and_reset() {
    let mut rls = warmed_up();
    let before = rls;
    rls.hold();
    assert_eq!(rls.rate(), &Vector3::zeros());
    assert_eq!(rls.estimate(), before.estimate());
    assert_eq!(rls.covariance(), before.covariance());
    rls.reset();
    let fresh = Rls::new(axis_config::<f64>(TS)).unwrap();
    assert_eq!(rls, fresh);
    assert_eq!(rls.estimate(), &Vector3::new(100.0, 80.0, 0.0));
    assert_eq!(
        rls.covariance(),
        &nalgebra::Matrix3::from_diagonal_element(100.0)
    );
    assert_eq!(rls.config(), &axis_config::<f64>(TS));
    assert_eq!(rls.covariance_norm_bound(), 100.0);
}

#[test]
fn projection_holds_the_bound() {
    // True parameter outside the box: the estimate sticks to the bound exactly.
    let mut rls = Rls::new(axis_config::<f64>(TS)).unwrap();
    let truth = Vector3::new(400.0, 120.0, -150.0);
    for n in 0..40_000 {
        let phi = regressor(n as f64 * TS);
        rls.update(&phi, phi.dot(&truth)).unwrap();
    }
    let est = rls.estimate();
    assert_eq!(est[0], 300.0);
    assert_eq!(est[2], -100.0);
    assert!(est[1] > 0.0 && est[1] < 250.0);
}

#[test]
fn covariance_freezes_at_the_bound() {
    // No excitation (phi = 0): only forgetting acts, Gamma grows until the
    // lambda_max bound exceeds rho_M, then freezes.
    let mut rls = Rls::new(axis_config::<f64>(TS)).unwrap();
    let mut frozen_seen = false;
    for _ in 0..200_000 {
        let step = rls.update(&Vector3::zeros(), 0.0).unwrap();
        frozen_seen |= step.covariance_frozen;
        assert!(!step.rate_saturated);
    }
    assert!(frozen_seen);
    let b = rls.covariance_norm_bound();
    assert!(
        b > 1000.0 && b <= 1000.0 * (1.0 + 0.1 * TS) * (1.0 + 1e-12),
        "{b}"
    );
    // diag(gamma0) grows uniformly; Gershgorin (= max diagonal) is the active bound
    assert!((rls.covariance()[(0, 0)] - b).abs() < 1e-9);
}

fn expect_err(f: impl FnOnce(&mut RlsConfig<f64, 3>), err: Error) {
    let mut cfg = axis_config::<f64>(TS);
    f(&mut cfg);
    assert_eq!(cfg.validate(), Err(err));
    assert_eq!(Rls::new(cfg).unwrap_err(), err);
}

#[test]
fn invalid_configs_name_the_field() {
    use Error::*;
    assert!(axis_config::<f64>(TS).validate().is_ok());
    expect_err(|c| c.gamma0[1] = 0.0, NonPositive("gamma0"));
    expect_err(|c| c.gamma0[0] = -1.0, NonPositive("gamma0"));
    expect_err(|c| c.gamma0[2] = f64::NAN, NonFinite("gamma0"));
    expect_err(|c| c.forgetting = -0.1, Negative("forgetting"));
    expect_err(|c| c.forgetting = f64::INFINITY, NonFinite("forgetting"));
    expect_err(|c| c.normalization = -1e-9, Negative("normalization"));
    expect_err(|c| c.normalization = f64::NAN, NonFinite("normalization"));
    expect_err(|c| c.rate_limit[0] = 0.0, NonPositive("rate_limit"));
    expect_err(
        |c| c.rate_limit[1] = f64::NEG_INFINITY,
        NonFinite("rate_limit"),
    );
    expect_err(
        |c| c.covariance_bound = 0.0,
        NonPositive("covariance_bound"),
    );
    expect_err(
        |c| c.covariance_bound = f64::NAN,
        NonFinite("covariance_bound"),
    );
    expect_err(
        |c| c.theta_min[0] = f64::NEG_INFINITY,
        NonFinite("theta_min"),
    );
    expect_err(|c| c.theta_max[2] = f64::INFINITY, NonFinite("theta_max"));
    expect_err(|c| c.theta_max[1] = c.theta_min[1], EmptyBox("theta_max"));
    expect_err(|c| c.theta_min[2] = 200.0, EmptyBox("theta_max"));
    expect_err(|c| c.theta0[0] = 300.5, InitialOutsideBox("theta0"));
    expect_err(|c| c.theta0[2] = -100.1, InitialOutsideBox("theta0"));
    expect_err(|c| c.theta0[1] = f64::NAN, NonFinite("theta0"));
    expect_err(|c| c.ts = 0.0, NonPositive("ts"));
    expect_err(|c| c.ts = -1e-3, NonPositive("ts"));
    expect_err(|c| c.ts = f64::INFINITY, NonFinite("ts"));
    // theta0 on the bound is fine; zero forgetting / normalization are fine
    let mut cfg = axis_config::<f64>(TS);
    cfg.theta0 = cfg.theta_max;
    cfg.forgetting = 0.0;
    cfg.normalization = 0.0;
    assert!(Rls::new(cfg).is_ok());
    // rate limit whose norm overflows
    let mut cfg = axis_config::<f64>(TS);
    cfg.rate_limit = Vector3::repeat(f64::MAX);
    assert_eq!(cfg.validate(), Err(NonFinite("rate_limit")));
    assert!(NonPositive("gamma0").to_string().contains("gamma0"));
    assert!(EmptyBox("theta_max").to_string().contains("theta_max"));
}

#[test]
fn one_step_is_the_spec_formula() {
    // Unsaturated, unfrozen sample: theta and Gamma follow forward Euler of
    // docs/model.md §5.2 exactly (to rounding), including the sign of tau (erratum):
    // the estimate moves towards the data.
    let cfg = axis_config::<f64>(TS);
    let mut rls = Rls::new(cfg).unwrap();
    let phi = Vector3::new(0.3, -0.2, 1.0);
    let theta0 = cfg.theta0;
    let y = phi.dot(&theta0) + 0.05; // data say: phi^T theta should be larger
    let step = rls.update(&phi, y).unwrap();
    assert!(!step.rate_saturated && !step.covariance_frozen);
    let g0 = nalgebra::Matrix3::from_diagonal(&cfg.gamma0);
    let eps = phi.dot(&theta0) - y;
    assert!((step.prediction_error - eps).abs() < 1e-12);
    let m = 1.0 + cfg.normalization * phi.dot(&(g0 * phi));
    let tau = -phi * eps / m;
    let thetadot = g0 * tau;
    assert!((rls.rate() - thetadot).amax() < 1e-12);
    assert!((rls.estimate() - (theta0 + thetadot * TS)).amax() < 1e-12);
    let gdot = g0 * cfg.forgetting - g0 * phi * phi.transpose() * g0 / m;
    assert!((rls.covariance() - (g0 + gdot * TS)).amax() < 1e-12);
    // towards the data: the new prediction error is smaller in magnitude
    assert!((phi.dot(rls.estimate()) - y).abs() < eps.abs());
}
