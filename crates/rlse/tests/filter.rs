//! Regressor filter: DC gain, frequency response, derivative states, rest state.

use core::f64::consts::PI;

use nalgebra::{Complex, ComplexField, Matrix3, Vector3};
use rlse::{Error, FilterConfig, FilterState, RegressorFilter};

const TS: f64 = 1e-3;

fn paper() -> RegressorFilter<f64> {
    RegressorFilter::new(FilterConfig::paper(), TS).unwrap()
}

/// Discrete transfer function C (zI - Ad)^-1 (B0 + z B1) at z = e^{j omega Ts}.
fn discrete_response(f: &RegressorFilter<f64>, omega: f64) -> Complex<f64> {
    let ad = f.state_matrix().map(|v| Complex::new(v, 0.0));
    let (b0, b1) = f.input_vectors();
    let z = Complex::new((omega * f.ts()).cos(), (omega * f.ts()).sin());
    let bd = b0.map(|v| Complex::new(v, 0.0)) + b1.map(|v| Complex::new(v, 0.0) * z);
    let m = Matrix3::from_diagonal_element(z) - ad;
    let x = m.lu().solve(&bd).unwrap();
    x[0]
}

#[test]
fn coefficients_match_factored_form() {
    let c = FilterConfig::<f64>::paper();
    let [a0, a1, a2] = c.coefficients();
    // (s + 50)(s^2 + 200 s + 10000) = s^3 + 250 s^2 + 20000 s + 500000
    assert_eq!([a0, a1, a2], [500_000.0, 20_000.0, 250.0]);
    assert_eq!(c.magnitude(0.0), 1.0);
}

#[test]
fn dc_gain_is_exactly_one() {
    for cfg in [
        FilterConfig::<f64>::paper(),
        FilterConfig {
            pole: 3.0,
            natural_frequency: 700.0,
            damping: 0.3,
        },
        FilterConfig {
            pole: 2000.0,
            natural_frequency: 5.0,
            damping: 2.0,
        },
    ] {
        for ts in [1e-4, 1e-3, 1e-2] {
            let f = RegressorFilter::new(cfg, ts).unwrap();
            let ad = f.state_matrix();
            let (b0, b1) = f.input_vectors();
            let bd = b0 + b1;
            let x = (Matrix3::identity() - ad).lu().solve(&bd).unwrap();
            assert!(
                (x[0] - 1.0).abs() < 1e-12,
                "{cfg:?} ts={ts}: DC gain {}",
                x[0]
            );
            // and the rest state [u, 0, 0] is the fixed point
            assert!(x[1].abs() < 1e-9 * cfg.natural_frequency.max(cfg.pole));
            let g = discrete_response(&f, 0.0);
            assert!((g.modulus() - 1.0).abs() < 1e-12);
        }
    }
}

#[test]
fn rest_state_is_an_exact_fixed_point() {
    let f64f = paper();
    let f32f = RegressorFilter::<f32>::new(FilterConfig::paper(), 1e-3).unwrap();
    for u in [0.0, 1.0, -3.7, 1234.5, 1e-7] {
        let mut s = f64f.steady_state(u);
        let mut s32 = FilterState::<f32>::at_rest(u as f32);
        for _ in 0..1000 {
            f64f.step(&mut s, u);
            f32f.step(&mut s32, u as f32);
        }
        assert_eq!(s, FilterState::at_rest(u));
        assert_eq!(s32, FilterState::at_rest(u as f32));
    }
}

#[test]
fn step_response_settles_to_input() {
    let f = paper();
    let mut s = FilterState::new();
    for _ in 0..2000 {
        f.step(&mut s, 2.5);
    }
    assert!((s.value() - 2.5).abs() < 1e-9);
    assert!(s.d1().abs() < 1e-6 && s.d2().abs() < 1e-3);
}

#[test]
fn frequency_response_within_one_percent_up_to_20hz() {
    let f = paper();
    let cfg = FilterConfig::<f64>::paper();
    let mut worst = 0.0f64;
    for i in 0..=400 {
        let hz = 20.0 * i as f64 / 400.0;
        let w = 2.0 * PI * hz;
        let rel = discrete_response(&f, w).modulus() / cfg.magnitude(w) - 1.0;
        worst = worst.max(rel.abs());
    }
    println!("worst relative magnitude error up to 20 Hz: {worst:.3e}");
    assert!(worst < 0.01, "{worst}");
    // f32 build of the same filter
    let f32f = RegressorFilter::<f32>::new(FilterConfig::paper(), 1e-3).unwrap();
    let ad = f32f.state_matrix().map(f64::from);
    let ad64 = f.state_matrix();
    assert!((ad - ad64).amax() < 1e-5, "{}", (ad - ad64).amax());
}

#[test]
fn sine_amplitude_matches_continuous_response() {
    // Time-domain check of the same property by simulation.
    let f = paper();
    let cfg = FilterConfig::<f64>::paper();
    for hz in [1.0, 5.0, 12.0, 20.0] {
        let w = 2.0 * PI * hz;
        let mut s = FilterState::new();
        let mut amp = 0.0f64;
        for n in 0..4000 {
            f.step(&mut s, (w * n as f64 * TS).sin());
            if n >= 2000 {
                amp = amp.max(s.value().abs());
            }
        }
        let rel = amp / cfg.magnitude(w) - 1.0;
        assert!(rel.abs() < 0.01, "{hz} Hz: {rel}");
    }
}

#[test]
fn derivative_states_match_filtered_analytic_derivatives() {
    // u = sin(w t): filter A on u, B on u' = w cos(w t), C on u'' = -w^2 sin(w t).
    // After transients A.d1 == B.value and A.d2 == C.value.
    let f = paper();
    let mut worst1 = 0.0f64;
    let mut worst2 = 0.0f64;
    for hz in [0.5, 2.0, 5.0, 10.0, 20.0] {
        let w = 2.0 * PI * hz;
        let (mut a, mut b, mut c) = (FilterState::new(), FilterState::new(), FilterState::new());
        // scales for relative errors
        let s1 = w;
        let s2 = w * w;
        for n in 0..6000 {
            let t = n as f64 * TS;
            f.step(&mut a, (w * t).sin());
            f.step(&mut b, w * (w * t).cos());
            f.step(&mut c, -w * w * (w * t).sin());
            if n >= 3000 {
                worst1 = worst1.max((a.d1() - b.value()).abs() / s1);
                worst2 = worst2.max((a.d2() - c.value()).abs() / s2);
                // chained: B's own derivative is C's value
                worst2 = worst2.max((b.d1() - c.value()).abs() / s2);
            }
        }
    }
    println!("derivative state errors (relative to input derivative amplitude): d1 {worst1:.3e}, d2 {worst2:.3e}");
    assert!(worst1 < 1e-5, "d1 {worst1} d2 {worst2}");
    assert!(worst2 < 1e-5, "{worst2}");
}

#[test]
fn derivative_states_are_exact_for_polynomial_inputs() {
    // A ramp is linear between samples, so it is filtered exactly:
    // s H_f[3 t] settles to exactly 3 and s^2 H_f to 0.
    let f = paper();
    let mut s = FilterState::new();
    for n in 0..3000 {
        f.step(&mut s, 3.0 * n as f64 * TS);
    }
    assert!((s.d1() - 3.0).abs() < 1e-9, "{}", s.d1());
    assert!(s.d2().abs() < 1e-6);
}

#[test]
fn invalid_filter_configs_are_rejected() {
    let ok = FilterConfig::<f64>::paper();
    let bad = |c: FilterConfig<f64>, ts: f64| RegressorFilter::new(c, ts).unwrap_err();
    assert_eq!(
        bad(FilterConfig { pole: 0.0, ..ok }, TS),
        Error::NonPositive("pole")
    );
    assert_eq!(
        bad(
            FilterConfig {
                pole: f64::NAN,
                ..ok
            },
            TS
        ),
        Error::NonFinite("pole")
    );
    assert_eq!(
        bad(
            FilterConfig {
                natural_frequency: -1.0,
                ..ok
            },
            TS
        ),
        Error::NonPositive("natural_frequency")
    );
    assert_eq!(
        bad(
            FilterConfig {
                natural_frequency: f64::INFINITY,
                ..ok
            },
            TS
        ),
        Error::NonFinite("natural_frequency")
    );
    assert_eq!(
        bad(FilterConfig { damping: 0.0, ..ok }, TS),
        Error::NonPositive("damping")
    );
    assert_eq!(bad(ok, 0.0), Error::NonPositive("ts"));
    assert_eq!(bad(ok, -1e-3), Error::NonPositive("ts"));
    assert_eq!(bad(ok, f64::NAN), Error::NonFinite("ts"));
    assert_eq!(bad(ok, f64::INFINITY), Error::NonFinite("ts"));
    // Extreme but valid values still give a finite filter.
    let f = RegressorFilter::new(ok, 10.0).unwrap();
    assert!(f.state_matrix().iter().all(|v| v.is_finite()));
    assert!(Error::NonPositive("pole").to_string().contains("pole"));
}

#[test]
fn state_accessors() {
    let s = FilterState::<f64>::at_rest(4.0);
    assert_eq!(s.as_vector(), Vector3::new(4.0, 0.0, 0.0));
    assert_eq!((s.value(), s.d1(), s.d2()), (4.0, 0.0, 0.0));
    assert_eq!(FilterState::<f64>::default(), FilterState::new());
    let f = paper();
    let mut n = FilterState::new();
    f.step(&mut n, f64::NAN);
    assert!(!n.is_finite());
}

#[test]
fn f32_filter_tracks_f64_filter() {
    let f64f = paper();
    let f32f = RegressorFilter::<f32>::new(FilterConfig::paper(), 1e-3).unwrap();
    let (mut a, mut b) = (FilterState::<f64>::new(), FilterState::<f32>::new());
    let mut worst = [0.0f64; 3];
    for n in 0..5000 {
        let t = n as f64 * TS;
        let u = (2.0 * PI * 3.0 * t).sin() + 0.5 * (2.0 * PI * 11.0 * t).cos();
        f64f.step(&mut a, u);
        f32f.step(&mut b, u as f32);
        let d = a.as_vector() - b.as_vector().map(f64::from);
        for (w, (e, s)) in worst.iter_mut().zip(d.iter().zip([1.0, 100.0, 1e4])) {
            *w = w.max(e.abs() / s);
        }
    }
    println!("f32 vs f64 filter (value, d1/100, d2/1e4): {worst:?}");
    assert!(worst.iter().all(|w| *w < 1e-4), "{worst:?}");
}
