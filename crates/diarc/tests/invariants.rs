//! Property tests: random measurement sequences with NaN, infinities,
//! zeros, huge and negative values (1000 cases x 100 periods per scalar
//! type, f64 and f32, each run with the default safeguards, with
//! finiteness checks only and with an eager anti-windup; half of them
//! through the supervisor, `update_tracking`):
//!
//! * the controller never panics;
//! * every command is finite and inside the valve's range [0, 10] V;
//! * every estimate stays in its box, |dc1| <= dc1M, |dc2| <= dc2M,
//!   |Z| <= z_max;
//! * the internal state (Z, dc1, dc2, estimates, estimator rates,
//!   covariances, filter states, the supervised time) stays finite.
//!
//! 1000 x 100 = 100,000 random sequences' periods per scalar type, each
//! run in 3 configurations (600,000 controller periods in all). About 65 %
//! of the periods are valid under the default limits (the law runs), the
//! others are fault periods or the first periods after one.

use diarc::trajectory::{SmoothSteps, Trajectory};
use diarc::{Controller, DiarcConfig, Reference};
use nalgebra::{convert, RealField, Vector2};
use pneu_model::Measurement;
use proptest::prelude::*;

const STEPS: usize = 100;

/// A value that is not a sensor reading: NaN, infinities, zeros, huge,
/// tiny and negative numbers.
fn special() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
        Just(-0.0),
        Just(1e300),
        Just(-1e300),
        Just(1e30),
        Just(-1e30),
        Just(f64::MIN_POSITIVE),
        Just(-1e5),
        -1e12f64..1e12,
    ]
}

/// One period's plausible-looking data: positions slightly beyond the
/// stops, speeds up to 3 m/s, pressures around and beyond the valid range.
fn plausible() -> impl Strategy<Value = [f64; 9]> {
    (
        prop::array::uniform2(-0.27f64..0.27),
        prop::array::uniform2(-3.0f64..3.0),
        prop::array::uniform4(0.5e5f64..11e5),
        prop_oneof![8 => 6.5e5f64..7.5e5, 1 => 0.5e5f64..3e5],
    )
        .prop_map(|(x, v, p, s)| [x[0], x[1], v[0], v[1], p[0], p[1], p[2], p[3], s])
}

/// A sequence: STEPS plausible periods, then up to 40 corruptions (period,
/// field, value) on top; the reference is plausible except for a few
/// corruptions too.
#[derive(Clone, Debug)]
struct Case {
    data: Vec<[f64; 9]>,
    corrupt: Vec<(usize, usize, f64)>,
    ref_corrupt: Vec<(usize, f64)>,
    time_corrupt: Vec<(usize, f64)>,
    tracking: bool,
    t0: f64,
}

fn case() -> impl Strategy<Value = Case> {
    (
        prop::collection::vec(plausible(), STEPS),
        prop::collection::vec((0..STEPS, 0usize..9, special()), 0..40),
        prop::collection::vec((0..STEPS, special()), 0..4),
        prop::collection::vec((0..STEPS, special()), 0..3),
        any::<bool>(),
        0.0f64..20.0,
    )
        .prop_map(
            |(data, corrupt, ref_corrupt, time_corrupt, tracking, t0)| Case {
                data,
                corrupt,
                ref_corrupt,
                time_corrupt,
                tracking,
                t0,
            },
        )
}

fn to<T: RealField + Copy>(v: f64) -> T {
    convert(v)
}

fn measurement<T: RealField + Copy>(d: &[f64; 9]) -> Measurement<T, 2> {
    Measurement {
        x: Vector2::new(to(d[0]), to(d[1])),
        xdot: Vector2::new(to(d[2]), to(d[3])),
        pa: Vector2::new(to(d[4]), to(d[5])),
        pb: Vector2::new(to(d[6]), to(d[7])),
        p_supply: to(d[8]),
    }
}

fn run_case<T: RealField + Copy>(cfg: DiarcConfig<T, 2>, c: &Case) -> Result<(), TestCaseError> {
    let mut ctrl = Controller::new(cfg).unwrap();
    let traj = SmoothSteps::<T>::spec();
    let valve = cfg.model.valve;
    let (lo1, hi1) = (cfg.theta1.theta_min, cfg.theta1.theta_max);
    let (lo2, hi2) = (cfg.theta2.theta_min[0], cfg.theta2.theta_max[0]);
    for k in 0..STEPS {
        let mut d = c.data[k];
        for (j, f, v) in &c.corrupt {
            if *j == k {
                d[*f] = *v;
            }
        }
        let m = measurement::<T>(&d);
        let mut t = c.t0 + k as f64 * 1e-3;
        for (j, v) in &c.time_corrupt {
            if *j == k {
                t = *v;
            }
        }
        let u = if c.tracking {
            ctrl.update_tracking(&m, &traj, to(t)).u
        } else {
            let mut r: Reference<T> = traj.at(to(t));
            for (j, v) in &c.ref_corrupt {
                if *j == k {
                    r.xddot = to(*v);
                }
            }
            ctrl.update(&m, &r).u
        };
        for v in u.iter() {
            prop_assert!(
                v.is_finite() && *v >= valve.command_min && *v <= valve.command_max,
                "period {k}: command {u:?} for {d:?}"
            );
        }
        let s = ctrl.state();
        for i in 0..2 {
            let z = s.integral()[i];
            prop_assert!(z.is_finite(), "Z {z:?}");
            if cfg.anti_windup.enabled {
                prop_assert!(z.abs() <= cfg.anti_windup.z_max[i]);
            }
            prop_assert!(s.dc1()[i].is_finite() && s.dc1()[i].abs() <= cfg.dc1_max[i]);
            prop_assert!(s.dc2()[i].is_finite() && s.dc2()[i].abs() <= cfg.dc2_max[i]);
            let e = s.estimator(i).unwrap();
            let th = e.theta1();
            for j in 0..3 {
                prop_assert!(th[j] >= lo1[j] && th[j] <= hi1[j], "theta1 {th:?}");
            }
            prop_assert!(e.theta2() >= lo2 && e.theta2() <= hi2);
            prop_assert!(e.theta1_rate().iter().all(|v| v.is_finite()));
            prop_assert!(e.theta2_rate().is_finite());
            prop_assert!(e
                .theta1_estimator()
                .covariance()
                .iter()
                .all(|v| v.is_finite()));
            prop_assert!(e
                .theta2_estimator()
                .covariance()
                .iter()
                .all(|v| v.is_finite()));
            prop_assert!(e.filter_states().iter().all(|f| f.is_finite()));
            prop_assert!(s.last_command()[i].is_finite());
        }
        if t.is_finite() {
            prop_assert!(s.supervisor().status().time.is_finite());
        }
    }
    Ok(())
}

/// The defaults, finiteness checks only, and an anti-windup that counts
/// every axis as still and stalls after 2 periods (to exercise the freeze
/// logic on random data).
fn configs<T: RealField + Copy>() -> [DiarcConfig<T, 2>; 3] {
    let p = DiarcConfig::<T, 2>::paper();
    let mut eager = p;
    eager.anti_windup.stall_periods = 2;
    eager.anti_windup.stall_velocity = to(10.0);
    [p, p.without_safeguards(), eager]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn random_sequences_f64(c in case()) {
        for cfg in configs::<f64>() {
            run_case(cfg, &c)?;
        }
    }

    #[test]
    fn random_sequences_f32(c in case()) {
        for cfg in configs::<f32>() {
            run_case(cfg, &c)?;
        }
    }
}
