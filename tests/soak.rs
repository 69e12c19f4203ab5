//! Soak: one simulated hour (3.6 million periods) of the paper multisine on
//! the paper-like rig with the paper's controller, in f64 and in f32
//! (controller and rig in the same precision), the two in parallel threads.
//!
//! A third thread runs the f64 controller through the synchronization
//! supervisor (`update_tracking`, absolute time) for the same hour.
//!
//! Asserted: no non-finite command, state or plant signal; no fault period;
//! estimates in their boxes, Z, dc1, dc2 within their bounds, covariances
//! and filter states finite; and the rms of e1, e2 and sigma over the last
//! ten minutes no worse than over the first ten (after 2 s of settling)
//! plus 10 % (supervised run: plus 25 %, its windows contain ~45 holds and
//! releases each, a noisier statistic).
//!
//! `cargo test --release --test soak` runs the full hour. In a build with
//! debug assertions (`cargo test --workspace`, the test profile) it runs a
//! shortened soak instead: 2 simulated minutes, first 30 s (after 2 s) vs
//! last 30 s, with a tolerance of plus 50 %: on this rig the rms over 30 s
//! windows of the stationary process varies by up to 1.7x between windows
//! (stick-slip spikes at the reversals), over 10 min windows by about 2 %.
//! The mode is printed.
//!
//! A second test runs the sensor-fault guard around the paper's controller
//! for the same hour and requires not one detection.
//!
//! The reference is evaluated at `t mod 8 s` (the multisine's period),
//! computed from the integer period counter: in f32 an absolute time of an
//! hour has a resolution of 0.24 ms, and `sin` of such an argument would
//! add ~50 um of reference jitter that is not the controller's doing. A
//! real f32 controller keeps its phase the same way.

use diarc::guard::{GuardConfig, GuardMode, Guarded};
use diarc::trajectory::{MultiSine, Trajectory};
use diarc::{Controller, DiarcConfig, SyncController};
use nalgebra::{convert, RealField};
use pneu_model::{Rig, RigConfig};
use std::time::Instant;

/// Sample period, s, and the multisine's period in periods.
const TS: f64 = 1e-3;
const PERIOD: u64 = 8000;

fn f<T: RealField + Copy>(v: T) -> f64 {
    nalgebra::try_convert::<T, f64>(v).unwrap_or(f64::NAN)
}

/// Sums of squares over a window.
#[derive(Clone, Copy, Debug, Default)]
struct Window {
    e1: f64,
    e2: f64,
    sigma: f64,
    n: u64,
}

impl Window {
    fn add(&mut self, e1: f64, e2: f64) {
        self.e1 += e1 * e1;
        self.e2 += e2 * e2;
        self.sigma += (e1 - e2) * (e1 - e2);
        self.n += 1;
    }

    /// rms e1, e2, sigma, mm.
    fn rms(&self) -> [f64; 3] {
        let n = self.n.max(1) as f64;
        [self.e1, self.e2, self.sigma].map(|s| (s / n).sqrt() * 1e3)
    }
}

struct Soak {
    first: Window,
    last: Window,
    max_abs_z: f64,
    max_abs_e: f64,
    theta1: [[f64; 3]; 2],
    theta2: [f64; 2],
    max_covariance: f64,
    air_kg: f64,
    wall_s: f64,
    holds: u32,
    lag: f64,
}

fn soak<T: RealField + Copy>(periods: u64, settle: u64, window: u64, supervised: bool) -> Soak {
    let start = Instant::now();
    let traj = MultiSine::<T>::spec();
    let mut rig = Rig::<T, 2>::new(RigConfig::paper_like(), 1).unwrap();
    let cfg = DiarcConfig::<T, 2>::paper();
    let mut ctrl = Controller::new(cfg).unwrap();
    let (lo1, hi1) = (cfg.theta1.theta_min, cfg.theta1.theta_max);
    let (lo2, hi2) = (cfg.theta2.theta_min[0], cfg.theta2.theta_max[0]);
    let mut s = Soak {
        first: Window::default(),
        last: Window::default(),
        max_abs_z: 0.0,
        max_abs_e: 0.0,
        theta1: [[0.0; 3]; 2],
        theta2: [0.0; 2],
        max_covariance: 0.0,
        air_kg: 0.0,
        wall_s: 0.0,
        holds: 0,
        lag: 0.0,
    };
    for k in 0..periods {
        let m = rig.measure();
        let (out, r) = if supervised {
            // Absolute time (f64 only): the supervisor keeps its own
            // supervised time; errors against the reference it fed.
            let o = ctrl.update_tracking(&m, &traj, convert(k as f64 * TS));
            let out = diarc::Output {
                u: o.u,
                diagnostics: o.diagnostics,
            };
            s.holds = o.supervisor.holds;
            s.lag = k as f64 * TS - f(o.supervisor.time);
            (out, o.reference)
        } else {
            let phase: T = convert((k % PERIOD) as f64 * TS);
            let r = traj.at(phase);
            (ctrl.update(&m, &r), r)
        };
        let u = out.u;
        assert!(
            out.diagnostics.fault.is_none(),
            "period {k}: fault {:?} ({:?})",
            out.diagnostics.fault,
            out.diagnostics.measurement_fault
        );
        assert!(u.iter().all(|v| v.is_finite()), "period {k}: command {u:?}");
        let truth = rig.truth();
        let (e1, e2) = (f(truth.x[0] - r.x), f(truth.x[1] - r.x));
        assert!(e1.is_finite() && e2.is_finite(), "period {k}");
        s.max_abs_e = s.max_abs_e.max(e1.abs()).max(e2.abs());
        if (settle..settle + window).contains(&k) {
            s.first.add(e1, e2);
        }
        if k >= periods - window {
            s.last.add(e1, e2);
        }
        if k % 1000 == 999 || k + 1 == periods {
            let st = ctrl.state();
            for i in 0..2 {
                let z = f(st.integral()[i]);
                assert!(z.is_finite() && z.abs() <= f(cfg.anti_windup.z_max[i]));
                s.max_abs_z = s.max_abs_z.max(z.abs());
                assert!(st.dc1()[i].abs() <= cfg.dc1_max[i]);
                assert!(st.dc2()[i].abs() <= cfg.dc2_max[i]);
                let e = st.estimator(i).unwrap();
                let th = e.theta1();
                for j in 0..3 {
                    assert!(th[j] >= lo1[j] && th[j] <= hi1[j], "theta1 {th:?}");
                    s.theta1[i][j] = f(th[j]);
                }
                assert!(e.theta2() >= lo2 && e.theta2() <= hi2);
                s.theta2[i] = f(e.theta2());
                let cov = e.theta1_estimator().covariance();
                assert!(cov.iter().all(|v| v.is_finite()));
                assert!(e
                    .theta2_estimator()
                    .covariance()
                    .iter()
                    .all(|v| v.is_finite()));
                s.max_covariance = s.max_covariance.max(f(cov.amax()));
                assert!(e.filter_states().iter().all(|x| x.is_finite()));
            }
            assert!(truth
                .pa
                .iter()
                .chain(truth.pb.iter())
                .all(|p| p.is_finite() && *p > T::zero()));
        }
        rig.step(&u);
    }
    s.air_kg = f(rig.air_consumed());
    s.wall_s = start.elapsed().as_secs_f64();
    s
}

#[test]
fn one_simulated_hour_of_multisine_f64_f32_and_supervised() {
    let full = !cfg!(debug_assertions);
    let (periods, window) = if full {
        (3_600_000u64, 600_000u64)
    } else {
        (120_000, 30_000)
    };
    let settle = 2000;
    println!(
        "soak mode: {} ({} simulated s per precision, windows of {} s: {}..{} s vs the last)",
        if full {
            "FULL (release build)"
        } else {
            "SHORT (debug assertions on; run `cargo test --release --test soak` for the hour)"
        },
        periods as f64 * TS,
        window as f64 * TS,
        settle as f64 * TS,
        (settle + window) as f64 * TS
    );
    let start = Instant::now();
    let (s64, s32, sup) = std::thread::scope(|sc| {
        let a = sc.spawn(|| soak::<f64>(periods, settle, window, false));
        let b = sc.spawn(|| soak::<f32>(periods, settle, window, false));
        let c = sc.spawn(|| soak::<f64>(periods, settle, window, true));
        (a.join().unwrap(), b.join().unwrap(), c.join().unwrap())
    });
    let wall = start.elapsed().as_secs_f64();
    println!(
        "f64 supervised: {} holds, supervised time {:.2} s behind",
        sup.holds, sup.lag
    );
    let tolerance = |supervised: bool| match (full, supervised) {
        (true, false) => 1.10,
        (true, true) => 1.25,
        (false, _) => 1.50,
    };
    for (name, s, tol) in [
        ("f64", &s64, tolerance(false)),
        ("f32", &s32, tolerance(false)),
        ("f64 supervised", &sup, tolerance(true)),
    ] {
        let (a, b) = (s.first.rms(), s.last.rms());
        println!(
            "{name}: rms first window e1 {:.4} e2 {:.4} sigma {:.4} mm | last window e1 {:.4} e2 {:.4} sigma {:.4} mm",
            a[0], a[1], a[2], b[0], b[1], b[2]
        );
        println!(
            "     max|e| {:.3} mm, max|Z| {:.2e} m s, theta1 {:.1?} / {:.1?}, theta2 {:.2?}, max|Gamma1| {:.1}, air {:.1} kg, {:.1} s wall",
            s.max_abs_e * 1e3,
            s.max_abs_z,
            s.theta1[0],
            s.theta1[1],
            s.theta2,
            s.max_covariance,
            s.air_kg,
            s.wall_s
        );
        for j in 0..3 {
            assert!(
                b[j] <= tol * a[j],
                "{name}: metric {j} got worse: {:.4} -> {:.4} mm",
                a[j],
                b[j]
            );
        }
    }
    println!("soak wall time (three runs in parallel threads): {wall:.1} s");
}

/// The sensor-fault guard (`diarc::guard`) around the paper's controller
/// for the same hour (f64): not one detection, the mode normal throughout,
/// every command finite and in range. (Two simulated minutes in a build
/// with debug assertions.)
#[test]
fn one_simulated_hour_with_the_guard_raises_no_alarm() {
    let periods: u64 = if cfg!(debug_assertions) {
        120_000
    } else {
        3_600_000
    };
    let traj = MultiSine::<f64>::spec();
    let mut rig = Rig::<f64, 2>::new(RigConfig::paper_like(), 1).unwrap();
    let inner = Controller::new(DiarcConfig::<f64, 2>::paper()).unwrap();
    let mut g = Guarded::new(inner, GuardConfig::paper()).unwrap();
    let start = Instant::now();
    for k in 0..periods {
        let m = rig.measure();
        let r = traj.at((k % PERIOD) as f64 * TS);
        let u = g.step(&m, &r);
        assert!(
            u.iter().all(|v| v.is_finite() && (0.0..=10.0).contains(v)),
            "period {k}: command {u:?}"
        );
        if k % 10_000 == 9_999 {
            let d = g.diagnostics();
            assert_eq!(d.detections, 0, "period {k}: {d:?}");
            assert_eq!(d.mode, GuardMode::Normal, "period {k}");
        }
        rig.step(&u);
    }
    let d = g.diagnostics();
    assert_eq!(d.detections, 0, "{d:?}");
    assert_eq!(d.mode, GuardMode::Normal);
    println!(
        "guard soak: {} simulated s, 0 detections, mode normal, {:.1} s wall",
        periods as f64 * TS,
        start.elapsed().as_secs_f64()
    );
}
