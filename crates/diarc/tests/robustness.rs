//! Every command is finite and inside [0, 10] V whatever the measurement;
//! non-finite data centre the valves and set the fault flag; configuration
//! errors name the field.

use diarc::{Controller, DiarcConfig, Error, Fault, Pid, PidConfig, Reference, SyncController};
use nalgebra::{Vector2, Vector3};
use pneu_model::Measurement;
use proptest::prelude::*;

fn absurd() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -1.0f64..1.0,
        1 => Just(0.0),
        1 => -1e12f64..1e12,
        1 => prop_oneof![Just(1e12), Just(-1e12), Just(1e300), Just(-1e300), Just(f64::MIN_POSITIVE)],
    ]
}

fn pressure() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => 0.9e5f64..7.1e5,
        1 => Just(0.0),
        1 => -1e6f64..0.0,
        1 => prop_oneof![Just(1e12), Just(-1e12), Just(1e300)],
    ]
}

fn measurement() -> impl Strategy<Value = Measurement<f64, 2>> {
    (
        [absurd(), absurd()],
        [absurd(), absurd()],
        [pressure(), pressure()],
        [pressure(), pressure()],
        pressure(),
    )
        .prop_map(|(x, xd, pa, pb, ps)| Measurement {
            x: Vector2::from(x),
            xdot: Vector2::from(xd),
            pa: Vector2::from(pa),
            pb: Vector2::from(pb),
            p_supply: ps,
        })
}

fn reference() -> impl Strategy<Value = Reference<f64>> {
    (absurd(), absurd(), absurd(), absurd()).prop_map(|(x, xdot, xddot, xdddot)| Reference {
        x,
        xdot,
        xddot,
        xdddot,
    })
}

fn to_f32(m: &Measurement<f64, 2>) -> Measurement<f32, 2> {
    Measurement {
        x: m.x.cast(),
        xdot: m.xdot.cast(),
        pa: m.pa.cast(),
        pb: m.pb.cast(),
        p_supply: m.p_supply as f32,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn commands_stay_finite_and_in_range(
        seq in proptest::collection::vec((measurement(), reference()), 1..40)
    ) {
        let mut c64 = Controller::new(DiarcConfig::<f64, 2>::paper()).unwrap();
        let mut c32 = Controller::new(DiarcConfig::<f32, 2>::paper()).unwrap();
        let mut pid = Pid::new(PidConfig::<f64, 2>::tuned()).unwrap();
        let ok = |u: f64| u.is_finite() && (0.0..=10.0).contains(&u);
        for (m, r) in &seq {
            let out = c64.update(m, r);
            prop_assert!(out.u.iter().all(|u| ok(*u)), "{:?} -> {:?}", m, out.u);
            // The state stays finite, so the controller keeps working.
            prop_assert!(c64.state().integral().iter().all(|v| v.is_finite()));
            prop_assert!(c64.state().dc1().iter().all(|v| v.is_finite() && v.abs() <= 10.0));
            prop_assert!(c64.state().dc2().iter().all(|v| v.is_finite() && v.abs() <= 10.0));
            for th in c64.state().theta1() {
                prop_assert!(th.iter().all(|v| v.is_finite()));
            }
            let r32 = Reference { x: r.x as f32, xdot: r.xdot as f32, xddot: r.xddot as f32, xdddot: r.xdddot as f32 };
            let u32 = c32.step(&to_f32(m), &r32);
            prop_assert!(u32.iter().all(|u| u.is_finite() && (0.0..=10.0).contains(u)));
            prop_assert!(pid.step(m, r).iter().all(|u| ok(*u)));
        }
        // After any history, a sane measurement still gives a sane command.
        let sane = Measurement { x: Vector2::zeros(), xdot: Vector2::zeros(),
            pa: Vector2::repeat(4e5), pb: Vector2::repeat(4e5), p_supply: 7e5 };
        let out = c64.update(&sane, &Reference::hold(0.0));
        prop_assert!(out.u.iter().all(|u| ok(*u)));
    }
}

#[test]
fn non_finite_measurement_centres_and_flags() {
    let mut c = Controller::new(DiarcConfig::<f64, 2>::paper()).unwrap();
    let good = Measurement::<f64, 2> {
        x: Vector2::new(0.01, 0.012),
        xdot: Vector2::new(0.05, 0.04),
        pa: Vector2::new(4.1e5, 4.0e5),
        pb: Vector2::new(3.9e5, 4.0e5),
        p_supply: 7e5,
    };
    let r = Reference::hold(0.0);
    for _ in 0..50 {
        c.update(&good, &r);
    }
    let before = *c.state();
    for bad_field in 0..5 {
        let mut m = good;
        match bad_field {
            0 => m.x[1] = f64::NAN,
            1 => m.xdot[0] = f64::INFINITY,
            2 => m.pa[0] = f64::NAN,
            3 => m.pb[1] = f64::NEG_INFINITY,
            _ => m.p_supply = f64::NAN,
        }
        let out = c.update(&m, &r);
        assert_eq!(out.u, Vector2::repeat(5.0));
        assert_eq!(out.diagnostics.fault, Some(Fault::NonFiniteMeasurement));
        // Estimates, integral and compensation are not updated.
        assert_eq!(c.state().theta1(), before.theta1());
        assert_eq!(c.state().theta2(), before.theta2());
        assert_eq!(c.state().integral(), before.integral());
        assert_eq!(c.state().dc1(), before.dc1());
        assert_eq!(c.state().dc2(), before.dc2());
    }
    let mut rr = r;
    rr.xdddot = f64::NAN;
    let out = c.update(&good, &rr);
    assert_eq!(out.u, Vector2::repeat(5.0));
    assert_eq!(out.diagnostics.fault, Some(Fault::NonFiniteReference));
    // And it carries on.
    let out = c.update(&good, &r);
    assert_eq!(out.diagnostics.fault, None);
    assert!(out.u.iter().all(|u| (0.0..=10.0).contains(u)));
    // The PID baseline centres too.
    let mut pid = Pid::new(PidConfig::<f64, 2>::tuned()).unwrap();
    let mut m = good;
    m.pa[0] = f64::NAN;
    assert_eq!(pid.step(&m, &r), Vector2::repeat(5.0));
}

#[test]
fn reset_restores_the_initial_state() {
    let mut c = Controller::new(DiarcConfig::<f64, 2>::paper()).unwrap();
    let fresh = *c.state();
    let m = Measurement::<f64, 2> {
        x: Vector2::new(0.01, 0.012),
        xdot: Vector2::new(0.05, 0.04),
        pa: Vector2::new(4.1e5, 4.0e5),
        pb: Vector2::new(3.9e5, 4.0e5),
        p_supply: 7e5,
    };
    let first = c.update(&m, &Reference::hold(0.0));
    for _ in 0..100 {
        c.update(&m, &Reference::hold(0.0));
    }
    assert_ne!(*c.state(), fresh);
    SyncController::reset(&mut c);
    assert_eq!(*c.state(), fresh);
    assert_eq!(c.update(&m, &Reference::hold(0.0)), first);
}

#[test]
fn validation_names_the_field() {
    let p = DiarcConfig::<f64, 2>::paper();
    assert_eq!(p.validate(), Ok(()));
    let mut c = p;
    c.k_p[1] = 0.0;
    assert_eq!(c.validate(), Err(Error::NonPositive("k_p")));
    let mut c = p;
    c.lambda[0] = -1.0;
    assert_eq!(c.validate(), Err(Error::NonPositive("lambda")));
    let mut c = p;
    c.beta[0] = -0.1;
    assert_eq!(c.validate(), Err(Error::Negative("beta")));
    let mut c = p;
    c.eta2[1] = f64::NAN;
    assert_eq!(c.validate(), Err(Error::NonFinite("eta2")));
    let mut c = p;
    c.dc1_max[0] = 0.0;
    assert_eq!(c.validate(), Err(Error::NonPositive("dc1_max")));
    let mut c = p;
    c.ts = 0.0;
    assert_eq!(c.validate(), Err(Error::NonPositive("ts")));
    let mut c = p;
    c.ts = f64::INFINITY;
    assert_eq!(c.validate(), Err(Error::NonFinite("ts")));
    let mut c = p;
    c.model.mass = -2.0;
    assert_eq!(
        c.validate(),
        Err(Error::Model(pneu_model::Error::NonPositive("mass")))
    );
    let mut c = p;
    c.theta1.theta_max = Vector3::new(300.0, 250.0, -200.0);
    assert_eq!(
        c.validate(),
        Err(Error::Estimator {
            config: "theta1",
            error: rlse::Error::EmptyBox("theta_max")
        })
    );
    let mut c = p;
    c.theta2.gamma0[0] = 0.0;
    assert_eq!(
        c.validate(),
        Err(Error::Estimator {
            config: "theta2",
            error: rlse::Error::NonPositive("gamma0")
        })
    );
    let mut c = p;
    c.filter.pole = -50.0;
    assert_eq!(
        c.validate(),
        Err(Error::Estimator {
            config: "filter",
            error: rlse::Error::NonPositive("pole")
        })
    );
    // The controller's ts overrides the estimators' (no double bookkeeping).
    let mut c = p;
    c.theta1.ts = -1.0;
    assert_eq!(c.validate(), Ok(()));
    assert!(Controller::new(c).is_ok());
    // Errors are Copy and display the field.
    let e = Error::NonPositive("k_q");
    let e2 = e;
    assert_eq!(e, e2);
    assert!(format!("{e}").contains("k_q"));
    // PID.
    let mut pc = PidConfig::<f64, 2>::tuned();
    pc.integral_limit[0] = 0.0;
    assert_eq!(pc.validate(), Err(Error::NonPositive("integral_limit")));
    let mut pc = PidConfig::<f64, 2>::tuned();
    pc.kp[1] = -1.0;
    assert_eq!(Pid::new(pc).unwrap_err(), Error::Negative("kp"));
}
