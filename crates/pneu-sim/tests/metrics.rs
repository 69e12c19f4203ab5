//! The metrics core on synthetic streams.

use nalgebra::Vector2;
use pneu_sim::metrics::{MetricsCore, MetricsSetup};

fn setup() -> MetricsSetup<f64> {
    MetricsSetup {
        ts: 1e-3,
        settle: 2.0,
        load_window: None,
        u_min: 0.0,
        u_max: 10.0,
    }
}

/// Found while trying it: the valve-activity metrics counted the settling
/// window, the error metrics did not. A valve at its limit only while
/// settling now counts nothing; at its limit half of the window, one half.
#[test]
fn valve_activity_covers_the_metrics_window_only() {
    let mut core = MetricsCore::<f64, 2>::new(setup(), &mut []);
    for k in 0..4000 {
        let t = k as f64 * 1e-3;
        let u = if !(2.0..3.0).contains(&t) { 10.0 } else { 5.0 };
        core.push(
            k,
            0.1,
            &Vector2::new(1e-4, -1e-4),
            &Vector2::new(u, 10.0 - u),
            t * 1e-3,
        );
    }
    core.set_air_end(4e-3);
    let s = core.summary();
    assert_eq!(s.samples, 2000);
    assert_eq!(s.at_limit, 2000, "1000 periods x 2 axes");
    assert_eq!(s.at_limit_fraction, 0.5);
    // One jump of 5 V per axis at t = 3 s in 1999 consecutive pairs.
    assert!(
        (s.mean_abs_du - 5.0 / 1999.0).abs() < 1e-12,
        "{}",
        s.mean_abs_du
    );
    // Air: 1 g/s throughout (1e-3 kg per s), over the window.
    assert!((s.air_rate - 1e-3).abs() < 1e-9, "{}", s.air_rate);
    assert!((s.l2_e[0] - 1e-4).abs() < 1e-15);
    assert!((s.max_sigma[0] - 2e-4).abs() < 1e-18);
}

/// The end-of-dwell metric: the mean |sigma| over the last 0.1 s of each
/// dwell of at least 1 s that ends in the window.
#[test]
fn end_of_dwell_averages_the_last_tenth_of_a_second() {
    let mut window = vec![0.0; pneu_sim::metrics::dwell_window_len(1e-3)];
    let mut core = MetricsCore::<f64, 2>::new(setup(), &mut window);
    for k in 0..6000 {
        let t = k as f64 * 1e-3;
        // Rest from 2.5 to 4.0 s (1.5 s), sigma 1 mm, 3 mm in its last 0.1 s.
        let resting = (2.5..4.0).contains(&t);
        let s = if t >= 3.9 { 3e-3 } else { 1e-3 };
        let xdot = if resting { 0.0 } else { 0.1 };
        core.push(k, xdot, &Vector2::new(s, 0.0), &Vector2::new(5.0, 5.0), 0.0);
    }
    let d = core.summary().end_of_dwell.expect("one dwell");
    assert_eq!(d.count, 1);
    assert!((d.max - 3e-3).abs() < 1e-15, "{}", d.max);
}

fn cycle_metric(e: impl Fn(f64) -> f64) -> (f64, f64) {
    let mut core = MetricsCore::<f64, 2>::new(setup(), &mut []);
    for k in 0..20_000 {
        let t = k as f64 * 1e-3;
        core.push(
            k,
            0.1,
            &Vector2::new(e(t), 0.0),
            &Vector2::new(5.0, 5.0),
            0.0,
        );
    }
    let s = core.summary();
    (s.limit_cycle_s, s.limit_cycle_hz)
}

/// The limit-cycle metric: a 15 Hz, +-2 mm oscillation of one axis for 2 s
/// counts for about 2 s at 15 Hz; a slow 1 mm tracking error at 0.5 Hz,
/// a single fast spike and micron noise count nothing.
#[test]
fn the_limit_cycle_metric_sees_sustained_fast_oscillations_only() {
    use core::f64::consts::PI;
    let (s, hz) = cycle_metric(|t| {
        let slow = 1e-3 * (PI * t).sin();
        let burst = if (10.0..12.0).contains(&t) {
            2e-3 * (2.0 * PI * 15.0 * t).sin()
        } else {
            0.0
        };
        slow + burst
    });
    assert!((s - 2.0).abs() < 0.2, "{s} s");
    assert!((hz - 15.0).abs() < 1.0, "{hz} Hz");
    let (s, _) = cycle_metric(|t| 1e-3 * (PI * t).sin() + 2e-6 * (7919.0 * t).sin());
    assert_eq!(s, 0.0);
    // Four fast swings (two cycles) are a transient, not a limit cycle.
    let (s, _) = cycle_metric(|t| {
        if (5.0..5.14).contains(&t) {
            2e-3 * (2.0 * PI * 15.0 * t).sin()
        } else {
            0.0
        }
    });
    assert_eq!(s, 0.0);
}
