//! `LawOptions::estimation_stride`: the axes' estimator updates spread
//! over the periods. The closed-loop judgement (rigs and seeds) is the
//! root package's `tests/stride.rs`; here: the schedule, the
//! discretisation at k Ts, bit for bit, and the field's errors.

use diarc::estimation::{AxisEstimator, EstimatorInput};
use diarc::extended::{Extended, ExtendedConfig};
use diarc::trajectory::Sine;
use diarc::{Controller, DiarcConfig, Error, LawOptions, Trajectory, MAX_ESTIMATION_STRIDE};
use pneu_model::Rig;
use rlse::{RegressorFilter, Rls};

fn strided(stride: u32) -> LawOptions<f64> {
    LawOptions {
        estimation_stride: stride,
        ..LawOptions::paper()
    }
}

#[test]
fn the_stride_must_lie_in_1_to_64() {
    for bad in [0, MAX_ESTIMATION_STRIDE + 1, u32::MAX] {
        assert_eq!(
            strided(bad).validate(),
            Err(Error::OutOfRange("estimation_stride"))
        );
        assert_eq!(
            Controller::<f64, 2>::with_options(DiarcConfig::paper(), strided(bad)).err(),
            Some(Error::OutOfRange("estimation_stride"))
        );
        let mut ext = ExtendedConfig::<f64, 2>::paper();
        ext.law = strided(bad);
        assert_eq!(
            Extended::new(ext).err(),
            Some(Error::OutOfRange("estimation_stride"))
        );
    }
    for good in [1, 2, 3, MAX_ESTIMATION_STRIDE] {
        assert_eq!(strided(good).validate(), Ok(()));
    }
    assert_eq!(LawOptions::<f64>::paper().estimation_stride, 1);
}

/// A closed loop of `periods` on the paper-like rig; per period and axis,
/// whether that axis's theta2 estimator updated (its prediction error is
/// reported) and whether its theta1 rate after the period is zero.
fn schedule(stride: u32, periods: usize) -> Vec<[(bool, bool); 2]> {
    let mut rig = Rig::<f64, 2>::paper_like();
    let mut c = Controller::with_options(DiarcConfig::paper(), strided(stride)).unwrap();
    let sine = Sine::spec_025();
    (0..periods)
        .map(|n| {
            let m = rig.measure();
            let out = c.update(&m, &sine.at(n as f64 * 1e-3));
            rig.step(&out.u);
            let rates = c.state().theta1_rate();
            core::array::from_fn(|i| {
                (
                    out.diagnostics.estimation[i].eps2.is_some(),
                    rates[i].iter().all(|v| *v == 0.0),
                )
            })
        })
        .collect()
}

#[test]
fn with_stride_2_one_axis_adapts_per_period() {
    // The paper's law: every axis every period.
    for p in schedule(1, 600) {
        assert!(p[0].0 && p[1].0);
    }
    let s = schedule(2, 600);
    let mut moved = [0usize; 2];
    for (n, p) in s.iter().enumerate() {
        let turn = n % 2;
        assert!(p[turn].0, "period {n}: axis {turn} did not update");
        assert!(!p[1 - turn].0, "period {n}: axis {} updated", 1 - turn);
        assert!(p[1 - turn].1, "period {n}: a held axis has a theta1 rate");
        moved[turn] += usize::from(!p[turn].1);
    }
    // theta1 does move on its axis's turns (the sine keeps both axes moving).
    assert!(moved[0] > 200 && moved[1] > 200, "{moved:?}");
    // With a stride above N some periods update no axis.
    let s = schedule(3, 300);
    for (n, p) in s.iter().enumerate() {
        assert_eq!(p[0].0, n % 3 == 0, "period {n}");
        assert_eq!(p[1].0, n % 3 == 1, "period {n}");
    }
}

/// An axis's estimators under a stride k are the same RLS discretised at
/// k Ts and fed the regression of every k-th period, bit for bit; the
/// regressor filters run every period as without a stride.
#[test]
fn strided_estimators_are_the_rls_at_k_ts_on_every_kth_sample() {
    let cfg = DiarcConfig::<f64, 2>::paper();
    let filter = RegressorFilter::new(cfg.filter, cfg.ts).unwrap();
    let (mut c1, mut c2) = (cfg.theta1, cfg.theta2);
    c1.ts = cfg.ts;
    c2.ts = cfg.ts;
    let every = (Rls::new(c1).unwrap(), Rls::new(c2).unwrap());
    let k = 3;
    c1.ts = cfg.ts * f64::from(k);
    c2.ts = cfg.ts * f64::from(k);
    let (mut r1, mut r2) = (Rls::new(c1).unwrap(), Rls::new(c2).unwrap());
    let mut plain = AxisEstimator::new(every.0, every.1);
    let mut sched = AxisEstimator::new(r1, r2);
    let (mass, area) = (cfg.model.mass, cfg.model.cylinder.area);
    let input = |n: usize| {
        let t = n as f64 * cfg.ts;
        let w = 2.0 * core::f64::consts::PI * 0.7;
        let v = 0.05 * w * (w * t).cos();
        EstimatorInput {
            x: 0.05 * (w * t).sin(),
            xdot: v,
            coulomb_shape: pneu_model::smooth_sign(v),
            p_load: 2e5 * (w * t + 0.3).sin() + 1e4,
            known_rate: 1e6 * (w * t + 0.1).cos(),
        }
    };
    plain.start(&input(0));
    sched.start(&input(0));
    let mut updates = 0;
    for n in 0..3000 {
        let inp = input(n);
        let a = plain.update(&filter, mass, area, &inp);
        let adapt = n % k as usize == 0;
        let b = sched.update_scheduled(&filter, mass, area, &inp, 0.0, adapt);
        // The same filters, so the same regression.
        assert_eq!((a.phi1, a.y1, a.y2), (b.phi1, b.y1, b.y2), "period {n}");
        assert_eq!(plain.filter_states(), sched.filter_states());
        if adapt {
            let e1 = r1.update(&b.phi1, b.y1).unwrap().prediction_error;
            let e2 = r2
                .update(&nalgebra::Vector1::new(1.0), b.y2)
                .unwrap()
                .prediction_error;
            assert_eq!((b.eps1, b.eps2), (Some(e1), Some(e2)), "period {n}");
            updates += 1;
        } else {
            assert_eq!((b.eps1, b.eps2), (None, None));
            assert_eq!(sched.theta1_rate(), nalgebra::Vector3::zeros());
            assert_eq!(sched.theta2_rate(), 0.0);
        }
        assert_eq!(sched.theta1(), *r1.estimate(), "period {n}");
        assert_eq!(sched.theta1_estimator().covariance(), r1.covariance());
        assert_eq!(sched.theta2(), r2.estimate().x);
    }
    assert_eq!(updates, 1000);
    // Both estimators moved (a test of something).
    assert_ne!(sched.theta1(), *every.0.estimate());
    assert_ne!(plain.theta1(), sched.theta1());
}

/// The controller builds its estimators at k Ts: the same covariance
/// trajectory as the standalone RLS of the test above needs the same
/// growth per update, which only k Ts gives.
#[test]
fn the_controller_builds_its_estimators_at_k_ts() {
    let cfg = DiarcConfig::<f64, 2>::paper();
    for k in [1u32, 2, 5] {
        let c = Controller::with_options(cfg, strided(k)).unwrap();
        let est = c.state().estimator(0).unwrap();
        assert_eq!(est.theta1_estimator().config().ts, cfg.ts * f64::from(k));
        assert_eq!(est.theta2_estimator().config().ts, cfg.ts * f64::from(k));
    }
}
