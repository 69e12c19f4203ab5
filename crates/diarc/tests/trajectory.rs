//! Reference trajectories: analytic derivatives against finite differences,
//! the docs/model.md §6 smooth-step shape, combinators.

use diarc::trajectory::{
    Constant, MultiSine, Sine, SmoothMove, SmoothSteps, Trajectory, MAX_SINES,
};
use diarc::{Error, Reference};
use std::f64::consts::PI;

/// Central differences of x, xdot, xddot at t agree with xdot, xddot, xdddot.
fn check_derivatives<Tr: Trajectory<f64>>(tr: &Tr, t: f64, scale: f64, what: &str) {
    let h = 1e-6;
    let (a, b, c) = (tr.at(t - h), tr.at(t), tr.at(t + h));
    let fd = |p: f64, q: f64| (q - p) / (2.0 * h);
    let pairs = [
        ("xdot", fd(a.x, c.x), b.xdot),
        ("xddot", fd(a.xdot, c.xdot), b.xddot),
        ("xdddot", fd(a.xddot, c.xddot), b.xdddot),
    ];
    for (name, num, ana) in pairs {
        let tol = 1e-6 * scale.max(ana.abs());
        assert!(
            (num - ana).abs() <= tol,
            "{what} t={t} {name}: finite difference {num} vs analytic {ana}"
        );
    }
}

#[test]
fn sine_derivatives_are_exact() {
    let s = Sine {
        amplitude: 0.125,
        frequency_hz: 0.7,
        phase: 0.3,
        offset: 0.01,
    };
    for k in 0..50 {
        check_derivatives(&s, k as f64 * 0.137, 10.0, "sine");
    }
    let r = s.at(0.0);
    assert!((r.x - (0.01 + 0.125 * 0.3f64.sin())).abs() < 1e-15);
    let spec = Sine::<f64>::spec_025().at(1.0);
    assert!((spec.x - 0.125).abs() < 1e-15 && spec.xdot.abs() < 1e-15);
}

#[test]
fn multisine_sums_components_and_is_bounded() {
    let m = MultiSine::<f64>::spec();
    assert_eq!(m.components().len(), 3);
    for k in 0..50 {
        let t = k as f64 * 0.31;
        check_derivatives(&m, t, 10.0, "multisine");
        let want = 0.05 * ((1.25 * PI * t).sin() + (PI * t).sin() + (0.5 * PI * t).sin());
        assert!((m.at(t).x - want).abs() < 1e-14);
    }
    // Period 8 s.
    assert!((m.at(1.3).x - m.at(9.3).x).abs() < 1e-12);
    let many = [Sine::new(0.01, 1.0); MAX_SINES + 1];
    assert_eq!(
        MultiSine::new(&many).unwrap_err(),
        Error::OutOfRange("components")
    );
    assert!(MultiSine::new(&many[..MAX_SINES]).is_ok());
    let bad = Sine::new(f64::NAN, 1.0);
    assert_eq!(
        MultiSine::new(&[bad]).unwrap_err(),
        Error::NonFinite("amplitude")
    );
}

#[test]
fn smooth_move_shape_and_derivatives() {
    let a_max = 0.75 * PI;
    let mv = SmoothMove::new(0.0, 0.1, 0.3, a_max).unwrap();
    // Ramp 0.2 s, ramps cover 0.03 m each, cruise 0.04/0.3 s.
    assert!((mv.ramp_duration() - 0.2).abs() < 1e-12);
    assert!((mv.duration() - (0.4 + 0.04 / 0.3)).abs() < 1e-12);
    let mut vmax = 0.0f64;
    let mut amax = 0.0f64;
    let n = 2000;
    for k in 0..=n {
        let t = -0.1 + (mv.duration() + 0.2) * k as f64 / n as f64;
        let r = mv.at(t);
        vmax = vmax.max(r.xdot.abs());
        amax = amax.max(r.xddot.abs());
        assert!(r.x >= -1e-15 && r.x <= 0.1 + 1e-15);
        assert!(r.xdot >= -1e-15);
    }
    assert!((vmax - 0.3).abs() < 1e-9, "v_max {vmax}");
    assert!((amax - a_max).abs() < 1e-3, "a_max {amax}");
    // Exact inside every piece (breakpoints 0, 0.2, 0.2 + cruise, end).
    let t1 = 0.2;
    let t2 = 0.2 + 0.04 / 0.3;
    for t in [0.05, 0.1, 0.17, 0.25, 0.3, t2 + 0.01, t2 + 0.1, t2 + 0.19] {
        check_derivatives(&mv, t, 10.0, "move");
    }
    // Position, velocity and acceleration are continuous at the breakpoints.
    for tb in [0.0, t1, t2, mv.duration()] {
        let (a, b) = (mv.at(tb - 1e-9), mv.at(tb + 1e-9));
        assert!((a.x - b.x).abs() < 1e-9);
        assert!((a.xdot - b.xdot).abs() < 1e-7);
        assert!((a.xddot - b.xddot).abs() < 1e-5);
    }
    assert_eq!(mv.at(10.0), Reference::hold(0.1));
    assert_eq!(mv.at(-1.0), Reference::hold(0.0));
    // Downward and short moves.
    let down = SmoothMove::new(0.1, -0.1, 0.3, a_max).unwrap();
    assert!((down.at(down.duration() / 2.0).xdot + 0.3).abs() < 1e-12);
    check_derivatives(&down, 0.1, 10.0, "down");
    check_derivatives(&down, down.duration() - 0.1, 10.0, "down");
    let short = SmoothMove::new(0.0, 0.01, 0.3, a_max).unwrap();
    assert!(short.peak_velocity() < 0.3);
    let end = short.at(short.duration());
    assert!((end.x - 0.01).abs() < 1e-12 && end.xdot.abs() < 1e-12);
    let mid = short.at(short.duration() / 2.0);
    assert!((mid.x - 0.005).abs() < 1e-12);
    assert!((mid.xdot - short.peak_velocity()).abs() < 1e-12);
    assert_eq!(
        SmoothMove::new(0.0, 0.1, 0.0, 1.0).unwrap_err(),
        Error::NonPositive("v_max")
    );
    assert_eq!(
        SmoothMove::new(0.0, 0.1, 1.0, -1.0).unwrap_err(),
        Error::NonPositive("a_max")
    );
    // A zero-length move rests.
    let none = SmoothMove::new(0.02, 0.02, 0.3, a_max).unwrap();
    assert_eq!(none.at(0.1), Reference::hold(0.02));
}

#[test]
fn smooth_steps_follow_spec_6() {
    let s = SmoothSteps::<f64>::spec();
    let general = SmoothSteps::new(0.0, 0.1, -0.1, 0.3, 0.75 * PI, 2.0).unwrap();
    let first = 0.4 + 0.04 / 0.3;
    let long = 0.4 + 0.14 / 0.3;
    for k in 0..400 {
        let t = k as f64 * 0.0613;
        let (a, b) = (s.at(t), general.at(t));
        assert!((a.x - b.x).abs() < 1e-12 && (a.xddot - b.xddot).abs() < 1e-9);
    }
    // At rest at +0.1 during the first dwell, at -0.1 during the second.
    let r = s.at(first + 1.0);
    assert!((r.x - 0.1).abs() < 1e-12 && r.xdot == 0.0);
    let r = s.at(first + 2.0 + long + 1.0);
    assert!((r.x + 0.1).abs() < 1e-12 && r.xdot == 0.0);
    // Back at +0.1 after the third move.
    let r = s.at(first + 2.0 + 2.0 * (long + 2.0) - 0.5);
    assert!((r.x - 0.1).abs() < 1e-12);
    assert!((s.period() - 2.0 * (long + 2.0)).abs() < 1e-12);
    assert!((s.dwell_end(0) - (first + 2.0)).abs() < 1e-12);
    assert!((s.dwell_end(1) - (first + 4.0 + long)).abs() < 1e-12);
    // Peak speed and derivatives inside the moves.
    let mid_down = first + 2.0 + long / 2.0;
    assert!((s.at(mid_down).xdot + 0.3).abs() < 1e-12);
    for t in [
        0.1,
        0.3,
        first + 2.1,
        mid_down,
        first + 2.0 + long - 0.1,
        15.0,
        19.9,
    ] {
        check_derivatives(&s, t, 10.0, "steps");
    }
}

#[test]
fn combinators() {
    let s = Sine::<f64>::new(0.1, 0.5);
    let o = s.offset(0.02);
    assert!((o.at(0.3).x - s.at(0.3).x - 0.02).abs() < 1e-15);
    assert_eq!(o.at(0.3).xdot, s.at(0.3).xdot);
    let d = s.delayed(1.5);
    assert_eq!(d.at(0.7), Reference::hold(0.0));
    assert_eq!(d.at(2.0), s.at(0.5));
    let h = s.hold_after(0.5);
    assert_eq!(h.at(0.25), s.at(0.25));
    assert_eq!(h.at(3.0), Reference::hold(s.at(0.5).x));
    // They compose, by value or by reference.
    let c = (&s).offset(0.01).delayed(1.0).hold_after(3.0);
    assert!((c.at(2.0).x - (s.at(1.0).x + 0.01)).abs() < 1e-15);
    assert_eq!(c.at(5.0).xdot, 0.0);
    assert_eq!(Constant(0.05).at(3.0), Reference::hold(0.05));
    // f32 works.
    let s32 = Sine::<f32>::spec_025();
    assert!((s32.at(1.0f32).x - 0.125).abs() < 1e-6);
    let st32 = SmoothSteps::<f32>::spec();
    assert!((st32.at(1.0f32).x - 0.1).abs() < 1e-6);
}
