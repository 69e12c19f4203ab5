//! Measurement validation, the fault response, the bumpless resume and the
//! re-arm policy, on hand-made measurements.

use diarc::compensation::projected_rates;
use diarc::{
    Controller, Diarc, DiarcConfig, Error, Fault, FaultKind, MeasurementFault, MeasurementLimits,
    Reference, Resume, Signal,
};
use nalgebra::{SVector, Vector2};
use pneu_model::{known_pressure_term, Measurement, PathCoefficients};
use rlse::FilterState;

fn good() -> Measurement<f64, 2> {
    Measurement {
        x: Vector2::new(0.01, 0.012),
        xdot: Vector2::new(0.05, 0.04),
        pa: Vector2::new(4.1e5, 4.0e5),
        pb: Vector2::new(3.9e5, 4.0e5),
        p_supply: 7e5,
    }
}

/// A slowly moving measurement sequence (so the estimators and the filters
/// have non-trivial states).
fn moving(k: usize) -> Measurement<f64, 2> {
    let t = k as f64 * 1e-3;
    let s = (3.0 * t).sin();
    let mut m = good();
    m.x = Vector2::new(0.02 * s, 0.02 * s + 1e-4);
    m.xdot = Vector2::repeat(0.06 * (3.0 * t).cos());
    m.pa = Vector2::new(4.0e5 + 3e4 * s, 4.1e5 - 2e4 * s);
    m.pb = Vector2::new(4.0e5 - 3e4 * s, 3.9e5 + 2e4 * s);
    m
}

fn reference(k: usize) -> Reference<f64> {
    let t = k as f64 * 1e-3;
    Reference {
        x: 0.02 * (3.0 * t).sin(),
        xdot: 0.06 * (3.0 * t).cos(),
        xddot: -0.18 * (3.0 * t).sin(),
        xdddot: -0.54 * (3.0 * t).cos(),
    }
}

fn detail(axis: Option<usize>, signal: Signal, kind: FaultKind) -> Option<MeasurementFault> {
    Some(MeasurementFault { axis, signal, kind })
}

#[test]
fn every_signal_and_kind_is_detected_and_named() {
    let d = Diarc::new(DiarcConfig::<f64, 2>::paper()).unwrap();
    let half = 0.25;
    assert_eq!(d.check_measurement(&good()), None);
    type Case = (fn(&mut Measurement<f64, 2>), Option<MeasurementFault>);
    let cases: Vec<Case> = vec![
        (
            |m| m.x[1] = f64::NAN,
            detail(Some(1), Signal::Position, FaultKind::NonFinite),
        ),
        (
            |m| m.x[0] = 0.2551,
            detail(Some(0), Signal::Position, FaultKind::OutOfRange),
        ),
        (
            |m| m.x[1] = -0.2551,
            detail(Some(1), Signal::Position, FaultKind::OutOfRange),
        ),
        (
            |m| m.xdot[0] = f64::INFINITY,
            detail(Some(0), Signal::Velocity, FaultKind::NonFinite),
        ),
        (
            |m| m.xdot[1] = -10.5,
            detail(Some(1), Signal::Velocity, FaultKind::OutOfRange),
        ),
        (
            |m| m.pa[0] = f64::NAN,
            detail(Some(0), Signal::PressureA, FaultKind::NonFinite),
        ),
        (
            |m| m.pa[1] = 0.0,
            detail(Some(1), Signal::PressureA, FaultKind::OutOfRange),
        ),
        (
            |m| m.pa[0] = -3e5,
            detail(Some(0), Signal::PressureA, FaultKind::OutOfRange),
        ),
        (
            |m| m.pb[1] = 1.0501e6,
            detail(Some(1), Signal::PressureB, FaultKind::OutOfRange),
        ),
        (
            |m| m.pb[0] = f64::NEG_INFINITY,
            detail(Some(0), Signal::PressureB, FaultKind::NonFinite),
        ),
        (
            |m| m.p_supply = f64::NAN,
            detail(None, Signal::Supply, FaultKind::NonFinite),
        ),
        (
            |m| m.p_supply = 1.9e5,
            detail(None, Signal::Supply, FaultKind::Low),
        ),
        (
            |m| m.p_supply = 0.0,
            detail(None, Signal::Supply, FaultKind::OutOfRange),
        ),
        (
            |m| m.p_supply = 2e6,
            detail(None, Signal::Supply, FaultKind::OutOfRange),
        ),
    ];
    for (k, (corrupt, want)) in cases.iter().enumerate() {
        let mut m = good();
        corrupt(&mut m);
        assert_eq!(d.check_measurement(&m), *want, "case {k}");
        let mut c = Controller::from_diarc(d);
        let out = c.update(&m, &Reference::hold(0.0));
        let f = want.unwrap();
        assert_eq!(out.diagnostics.measurement_fault, Some(f), "case {k}");
        assert_eq!(out.diagnostics.fault, Some(Fault::of_measurement(&f)));
        assert_eq!(out.u, Vector2::repeat(5.0));
    }
    // The limits themselves are valid: the stops plus the margin, 1.5 p_s,
    // 2e5 Pa.
    let mut m = good();
    m.x = Vector2::new(half + 5e-3, -half - 5e-3);
    m.pa = Vector2::repeat(1.05e6);
    m.pb = Vector2::repeat(1.0);
    m.p_supply = 2e5;
    m.xdot = Vector2::new(10.0, -10.0);
    assert_eq!(d.check_measurement(&m), None);
    // The first offending signal is reported: supply, then axis by axis.
    let mut m = good();
    m.pb[0] = f64::NAN;
    m.x[1] = 1.0;
    assert_eq!(
        d.check_measurement(&m),
        detail(Some(0), Signal::PressureB, FaultKind::NonFinite)
    );
    m.p_supply = 1e5;
    assert_eq!(
        d.check_measurement(&m),
        detail(None, Signal::Supply, FaultKind::Low)
    );
    // With finiteness checks only, absurd but finite data pass.
    let lax = Diarc::new(DiarcConfig::<f64, 2>::paper().without_safeguards()).unwrap();
    let mut m = good();
    m.x[0] = 1e9;
    m.pa[1] = -1e12;
    m.p_supply = 0.0;
    assert_eq!(lax.check_measurement(&m), None);
    m.xdot[1] = f64::NAN;
    assert_eq!(
        lax.check_measurement(&m),
        detail(Some(1), Signal::Velocity, FaultKind::NonFinite)
    );
    // Fault codes are stable (the root crate records `fault as u32 + 1`).
    assert_eq!(Fault::NonFiniteMeasurement.code(), 1);
    assert_eq!(Fault::NonFiniteReference.code(), 2);
    assert_eq!(Fault::NonFiniteDemand.code(), 3);
    assert_eq!(Fault::MeasurementOutOfRange.code(), 4);
    assert_eq!(Fault::SupplyLow.code(), 5);
    assert_eq!(Fault::AwaitingRearm.code(), 6);
}

#[test]
fn a_fault_period_commands_the_safe_command_and_updates_nothing() {
    let mut cfg = DiarcConfig::<f64, 2>::paper();
    cfg.fault_policy.safe_command = Vector2::new(4.5, 5.5);
    let mut c = Controller::new(cfg).unwrap();
    for k in 0..300 {
        c.update(&moving(k), &reference(k));
    }
    let before = *c.state();
    let bad: [fn(&mut Measurement<f64, 2>); 5] = [
        |m| m.pa[0] = f64::NAN,
        |m| m.x[1] = 0.4,
        |m| m.p_supply = 1e5,
        |m| m.xdot[0] = -1e9,
        |m| m.pb[1] = 0.0,
    ];
    for (j, corrupt) in bad.iter().enumerate() {
        let mut m = moving(300 + j);
        corrupt(&mut m);
        let out = c.update(&m, &reference(300 + j));
        assert_eq!(out.u, Vector2::new(4.5, 5.5));
        assert!(out.diagnostics.fault.unwrap().is_fault_period());
        let s = c.state();
        assert_eq!(s.integral(), before.integral());
        assert_eq!(s.dc1(), before.dc1());
        assert_eq!(s.dc2(), before.dc2());
        assert_eq!(s.theta1(), before.theta1());
        assert_eq!(s.theta2(), before.theta2());
        for i in 0..2 {
            let (a, b) = (s.estimator(i).unwrap(), before.estimator(i).unwrap());
            assert_eq!(a.filter_states(), b.filter_states());
            assert_eq!(
                a.theta1_estimator().covariance(),
                b.theta1_estimator().covariance()
            );
            assert_eq!(
                a.theta2_estimator().covariance(),
                b.theta2_estimator().covariance()
            );
            // Rates are zero while held.
            assert_eq!(a.theta1_rate(), nalgebra::Vector3::zeros());
        }
        assert_eq!(*s.last_command(), Vector2::new(4.5, 5.5));
    }
    // A non-finite reference is a fault period too.
    let mut r = reference(310);
    r.xddot = f64::INFINITY;
    let out = c.update(&moving(310), &r);
    assert_eq!(out.diagnostics.fault, Some(Fault::NonFiniteReference));
    assert_eq!(out.u, Vector2::new(4.5, 5.5));
    assert_eq!(c.state().integral(), before.integral());
}

/// The law of one period recomputed from the public pure functions, with
/// the states `z`, `dc1`, `dc2`, `theta1`, `theta2` and a zero estimator
/// rate.
fn law_with_held_states(
    d: &Diarc<f64, 2>,
    m: &Measurement<f64, 2>,
    r: &Reference<f64>,
    s: &diarc::DiarcState<f64, 2>,
) -> SVector<f64, 2> {
    let cfg = d.config();
    let model = &cfg.model;
    let cond = d.conditions(m);
    let paths: [PathCoefficients<f64>; 2] =
        core::array::from_fn(|i| PathCoefficients::new(model, &cond[i]));
    let f_p = SVector::<f64, 2>::from_fn(|i, _| known_pressure_term(model, &cond[i]));
    let p_load = m.pa - m.pb;
    let theta1 = s.theta1();
    let shapes = d.coulomb_shapes(&m.xdot, r);
    let demand = d.load_pressure_demand(&m.x, &m.xdot, &theta1, s.dc1(), s.integral(), r, &shapes);
    let dc1_rate = projected_rates(s.dc1(), &demand.errors.r, &cfg.gamma_c1, &cfg.dc1_max);
    let zero = [nalgebra::Vector3::zeros(); 2];
    let rate = d.load_pressure_rate(
        &m.x, &m.xdot, &p_load, &theta1, &zero, &dc1_rate, r, &shapes,
    );
    let flow = d.load_flow_demand(
        &p_load,
        &demand.p_ld,
        &demand.errors.r,
        &f_p,
        &s.theta2(),
        &rate.pdot_ldc,
        s.dc2(),
    );
    d.valve_command(&flow.q_ld, &paths).u
}

#[test]
fn resume_is_bumpless_states_held_filters_restarted_at_rest() {
    let cfg = DiarcConfig::<f64, 2>::paper();
    let mut c = Controller::new(cfg).unwrap();
    for k in 0..400 {
        c.update(&moving(k), &reference(k));
    }
    let held = *c.state();
    // 50 ms of NaN on one pressure sensor; the motion goes on meanwhile.
    for k in 400..450 {
        let mut m = moving(k);
        m.pb[1] = f64::NAN;
        let out = c.update(&m, &reference(k));
        assert_eq!(out.u, Vector2::repeat(5.0));
        assert_eq!(
            out.diagnostics.measurement_fault,
            detail(Some(1), Signal::PressureB, FaultKind::NonFinite)
        );
    }
    // The first valid period: the law with the held states and a zero
    // estimator rate, bit for bit ...
    let (m, r) = (moving(450), reference(450));
    let want = law_with_held_states(c.diarc(), &m, &r, &held);
    let out = c.update(&m, &r);
    assert_eq!(out.diagnostics.fault, None);
    assert_eq!(out.u, want);
    let d = &out.diagnostics;
    assert_eq!(d.z, *held.integral());
    assert_eq!(d.dc1, *held.dc1());
    assert_eq!(d.dc2, *held.dc2());
    assert_eq!(d.theta1, held.theta1());
    assert_eq!(d.theta2, held.theta2());
    assert_eq!(d.theta1_rate, [nalgebra::Vector3::zeros(); 2]);
    // ... and every filter channel restarted at rest for this sample, so
    // the filtered derivatives (velocity, acceleration, pLdot) are 0, not a
    // spike from the 50 ms gap.
    for i in 0..2 {
        let f = c.state().estimator(i).unwrap().filter_states();
        assert_eq!(f[0], FilterState::at_rest(m.x[i]));
        assert_eq!(f[1], FilterState::at_rest(m.pa[i] - m.pb[i]));
        assert_eq!(f[3], FilterState::at_rest(1.0));
        assert_eq!(d.estimation[i].phi1.x, 0.0);
    }
    // What continuing the filters across the gap would have produced: the
    // 50 ms of motion arrive as one sample's jump, and the filtered
    // acceleration (the x channel's d2, which feeds y1 = M d2 - A pL) swings
    // far beyond that of the restarted filter over the next 50 ms.
    let filter = c.diarc().filter();
    let mut continued = held.estimator(0).unwrap().filter_states()[0];
    let mut restarted = FilterState::at_rest(m.x[0]);
    let (mut peak_c, mut peak_r) = (0.0f64, 0.0f64);
    for k in 450..500 {
        let x = moving(k).x[0];
        filter.step(&mut continued, x);
        filter.step(&mut restarted, x);
        peak_c = peak_c.max(continued.d2().abs());
        peak_r = peak_r.max(restarted.d2().abs());
    }
    println!("filtered acceleration over 50 ms after the gap: restarted {peak_r:.3} m/s^2, continued {peak_c:.3} m/s^2");
    assert!(peak_c > 3.0 * peak_r);
}

#[test]
fn rearm_policy_latches_until_rearm() {
    let mut cfg = DiarcConfig::<f64, 2>::paper();
    cfg.fault_policy.resume = Resume::Rearm;
    let mut c = Controller::new(cfg).unwrap();
    for k in 0..100 {
        assert_eq!(c.update(&moving(k), &reference(k)).diagnostics.fault, None);
    }
    let held = *c.state();
    let mut m = moving(100);
    m.p_supply = 1.5e5;
    let out = c.update(&m, &reference(100));
    assert_eq!(out.diagnostics.fault, Some(Fault::SupplyLow));
    assert!(c.state().awaiting_rearm());
    for k in 101..150 {
        let out = c.update(&moving(k), &reference(k));
        assert_eq!(out.diagnostics.fault, Some(Fault::AwaitingRearm));
        assert_eq!(out.diagnostics.measurement_fault, None);
        assert_eq!(out.u, Vector2::repeat(5.0));
    }
    assert_eq!(c.state().integral(), held.integral());
    assert_eq!(c.state().theta1(), held.theta1());
    // Re-arming while the measurement is still bad latches again.
    c.rearm();
    let mut m = moving(150);
    m.x[0] = f64::NAN;
    assert_eq!(
        c.update(&m, &reference(150)).diagnostics.fault,
        Some(Fault::NonFiniteMeasurement)
    );
    assert_eq!(
        c.update(&moving(151), &reference(151)).diagnostics.fault,
        Some(Fault::AwaitingRearm)
    );
    // Re-armed with a valid measurement: the law runs with the held states.
    c.rearm();
    assert!(!c.state().awaiting_rearm());
    let (m, r) = (moving(152), reference(152));
    let want = law_with_held_states(c.diarc(), &m, &r, &held);
    let out = c.update(&m, &r);
    assert_eq!(out.diagnostics.fault, None);
    assert_eq!(out.u, want);
    // A non-finite reference does not latch (it is the caller's error).
    let mut r = reference(153);
    r.x = f64::NAN;
    c.update(&moving(153), &r);
    assert!(!c.state().awaiting_rearm());
    assert_eq!(
        c.update(&moving(154), &reference(154)).diagnostics.fault,
        None
    );
    // reset() clears the latch too.
    let mut m = moving(155);
    m.pa[0] = 0.0;
    c.update(&m, &reference(155));
    assert!(c.state().awaiting_rearm());
    c.reset();
    assert!(!c.state().awaiting_rearm());
    // Automatic (the default) resumes on the first valid period.
    let mut a = Controller::new(DiarcConfig::<f64, 2>::paper()).unwrap();
    a.update(&m, &reference(0));
    assert_eq!(a.update(&moving(1), &reference(1)).diagnostics.fault, None);
}

#[test]
fn reliability_configuration_is_validated() {
    let p = DiarcConfig::<f64, 2>::paper();
    let mut c = p;
    c.fault_policy.safe_command[1] = 10.5;
    assert_eq!(c.validate(), Err(Error::OutOfRange("safe_command")));
    c.fault_policy.safe_command[1] = f64::NAN;
    assert_eq!(c.validate(), Err(Error::OutOfRange("safe_command")));
    let mut c = p;
    c.limits.position_margin = -1e-3;
    assert_eq!(c.validate(), Err(Error::Negative("position_margin")));
    let mut c = p;
    c.limits.velocity_max = 0.0;
    assert_eq!(c.validate(), Err(Error::NonPositive("velocity_max")));
    let mut c = p;
    c.limits.pressure_max_ratio = f64::NAN;
    assert_eq!(c.validate(), Err(Error::NonFinite("pressure_max_ratio")));
    let mut c = p;
    c.limits.supply_min = -1.0;
    assert_eq!(c.validate(), Err(Error::Negative("supply_min")));
    let mut c = p;
    c.limits = MeasurementLimits::finite_only();
    assert_eq!(c.validate(), Ok(()));
    let mut c = p;
    c.anti_windup.stall_periods = 0;
    assert_eq!(c.validate(), Err(Error::NonPositive("stall_periods")));
    let mut c = p;
    c.anti_windup.z_max[0] = 0.0;
    assert_eq!(c.validate(), Err(Error::NonPositive("z_max")));
    let mut c = p;
    c.supervisor.release_below = 3e-3;
    assert_eq!(c.validate(), Err(Error::OutOfRange("release_below")));
    let mut c = p;
    c.supervisor.release_ramp = -0.1;
    assert_eq!(c.validate(), Err(Error::Negative("release_ramp")));
    assert_eq!(p.without_safeguards().validate(), Ok(()));
    // f32 defaults are valid too.
    assert_eq!(DiarcConfig::<f32, 2>::paper().validate(), Ok(()));
}
