//! Convergence, noise, tracking and f32/f64 agreement on synthetic regressions
//! with the docs/model.md §7 default configuration.

mod common;

use common::{axis_config, regressor, rel_err, scalar_config, XorShift};
use nalgebra::{convert, RealField, Vector1, Vector3};
use rlse::Rls;

const TS: f64 = 1e-3;

/// Runs `steps` samples of `y = phi^T theta(t) + noise(t)` and returns the
/// estimator. `truth(t)` gives the true parameters.
fn run<T: RealField + Copy>(
    rls: &mut Rls<T, 3>,
    steps: usize,
    t0: usize,
    truth: impl Fn(f64) -> Vector3<f64>,
    mut noise: impl FnMut() -> f64,
) {
    for n in t0..t0 + steps {
        let t = n as f64 * TS;
        let phi = regressor(t);
        let y = phi.dot(&truth(t)) + noise();
        let phi_t = phi.map(|v| convert::<f64, T>(v));
        rls.update(&phi_t, convert(y)).unwrap();
        assert!(rls.rate().iter().all(|r| r.is_finite()));
    }
}

fn truth_a() -> Vector3<f64> {
    Vector3::new(150.0, 120.0, 20.0)
}

#[test]
fn converges_noise_free_within_one_percent() {
    let mut rls = Rls::<f64, 3>::new(axis_config(TS)).unwrap();
    // first time after which the error stays below 1 %
    let mut settled = None;
    for n in 0..30_000 {
        run(&mut rls, 1, n, |_| truth_a(), || 0.0);
        let e = rel_err(rls.estimate(), &truth_a());
        match (e < 0.01, settled) {
            (true, None) => settled = Some(n),
            (false, Some(_)) => settled = None,
            _ => {}
        }
    }
    let err = rel_err(rls.estimate(), &truth_a());
    let settled = settled.expect("never settled") as f64 * TS;
    println!(
        "noise-free: estimate {:.5?} rel err {err:.2e} after 30 s; within 1 % from t = {settled:.2} s",
        rls.estimate().as_slice()
    );
    assert!(err < 1e-4, "{err}");
    assert!(settled < 15.0, "{settled}");
}

#[test]
fn converges_with_noise_within_tolerance() {
    // Output noise uniform in [-20, 20] (std 11.5; the noise-free y has an RMS
    // of about 210), i.e. a signal-to-noise ratio of about 25 dB.
    let mut rng = XorShift(0x9E37_79B9_7F4A_7C15);
    let mut rls = Rls::<f64, 3>::new(axis_config(TS)).unwrap();
    run(&mut rls, 30_000, 0, |_| truth_a(), || 20.0 * rng.uniform());
    // Average the estimate over the last 10 s to assess the bias-free level too.
    let mut mean = Vector3::zeros();
    let mut worst: f64 = 0.0;
    let k = 10_000;
    for i in 0..k {
        run(
            &mut rls,
            1,
            30_000 + i,
            |_| truth_a(),
            || 20.0 * rng.uniform(),
        );
        mean += rls.estimate() / k as f64;
        worst = worst.max(rel_err(rls.estimate(), &truth_a()));
    }
    let mean_err = rel_err(&mean, &truth_a());
    println!("noisy: worst instantaneous rel err {worst:.3e}, mean rel err {mean_err:.3e}");
    assert!(worst < 0.03, "{worst}");
    assert!(mean_err < 0.01, "{mean_err}");
}

#[test]
fn tracks_a_parameter_step_with_forgetting() {
    let truth_b = Vector3::new(200.0, 60.0, -30.0);
    let switch = 30_000;
    let truth = move |t: f64| {
        if t < switch as f64 * TS {
            truth_a()
        } else {
            truth_b
        }
    };
    let mut with = Rls::<f64, 3>::new(axis_config(TS)).unwrap();
    let mut cfg0 = axis_config::<f64>(TS);
    cfg0.forgetting = 0.0;
    let mut without = Rls::<f64, 3>::new(cfg0).unwrap();
    run(&mut with, switch, 0, truth, || 0.0);
    run(&mut without, switch, 0, truth, || 0.0);
    assert!(rel_err(with.estimate(), &truth_a()) < 0.01);
    let after = 60_000;
    run(&mut with, after, switch, truth, || 0.0);
    run(&mut without, after, switch, truth, || 0.0);
    let e_with = rel_err(with.estimate(), &truth_b);
    let e_without = rel_err(without.estimate(), &truth_b);
    println!(
        "tracking after 60 s: alpha=0.1 rel err {e_with:.2e} ({:.3?}), alpha=0 rel err {e_without:.2e} ({:.3?})",
        with.estimate().as_slice(),
        without.estimate().as_slice()
    );
    assert!(e_with < 0.01, "{e_with}");
    assert!(e_with < 0.5 * e_without, "forgetting should track faster");
}

#[test]
fn scalar_estimator_converges() {
    let mut rls = Rls::<f64, 1>::new(scalar_config(TS)).unwrap();
    let truth = 42.0;
    for n in 0..20_000 {
        let t = n as f64 * TS;
        let phi = 1.0 + 0.8 * (2.0 * core::f64::consts::PI * 0.7 * t).sin();
        rls.update(&Vector1::new(phi), phi * truth).unwrap();
        assert!(rls.rate()[0].abs() <= 5.0 * (1.0 + 1e-12));
    }
    // rate limit 5/s: needs at least 8.4 s
    assert!(
        (rls.estimate()[0] - truth).abs() < 0.01 * truth,
        "{}",
        rls.estimate()
    );
}

#[test]
fn rate_limit_is_active_early_on() {
    let mut rls = Rls::<f64, 3>::new(axis_config(TS)).unwrap();
    let phi = regressor(0.0);
    let step = rls.update(&phi, phi.dot(&truth_a())).unwrap();
    assert!(step.rate_saturated && step.covariance_frozen);
    assert!((rls.rate().norm() - rls.rate_limit_norm()).abs() < 1e-9);
    // the minimum time to cover the distance at the rate limit is respected
    let dist = (truth_a() - axis_config::<f64>(TS).theta0).norm();
    let mut rls = Rls::<f64, 3>::new(axis_config(TS)).unwrap();
    let n_min = (dist / rls.rate_limit_norm() / TS) as usize;
    run(&mut rls, n_min - 10, 0, |_| truth_a(), || 0.0);
    assert!(rel_err(rls.estimate(), &truth_a()) > 1e-3);
}

#[test]
fn f32_and_f64_agree() {
    let mut r64 = Rls::<f64, 3>::new(axis_config(TS)).unwrap();
    let mut r32 = Rls::<f32, 3>::new(axis_config(TS)).unwrap();
    let mut worst_traj: f64 = 0.0;
    for chunk in 0..30 {
        run(&mut r64, 1000, chunk * 1000, |_| truth_a(), || 0.0);
        run(&mut r32, 1000, chunk * 1000, |_| truth_a(), || 0.0);
        let e32 = r32.estimate().map(f64::from);
        let d = (e32 - r64.estimate()).amax() / r64.estimate().amax();
        worst_traj = worst_traj.max(d);
    }
    let e32 = r32.estimate().map(f64::from);
    let final_diff = rel_err(&e32, r64.estimate());
    let g32 = r32.covariance().map(f64::from);
    let gdiff = (g32 - r64.covariance()).amax() / r64.covariance().amax();
    println!(
        "f32 vs f64: worst trajectory diff {worst_traj:.2e} (rel to max|theta|), final rel diff {final_diff:.2e}, covariance rel diff {gdiff:.2e}"
    );
    assert!(worst_traj < 1e-3, "{worst_traj}");
    assert!(final_diff < 1e-3, "{final_diff}");
    assert!(gdiff < 1e-2, "{gdiff}");
    assert!(rel_err(&e32, &truth_a()) < 0.01);
}
