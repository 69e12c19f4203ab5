//! The extended controller: configuration checks, equivalence with the
//! paper-faithful law when every extension is off, robustness.
use diarc::extended::{Extended, ExtendedConfig, Reversal, SlipRelease};
use diarc::trajectory::{Sine, SmoothSteps};
use diarc::{Controller, Error, Fault, SyncController, Trajectory};
use nalgebra::Vector2;
use pneu_model::{Measurement, Rig};
use proptest::prelude::*;

#[test]
fn validate_names_the_field() {
    let ok = ExtendedConfig::<f64, 2>::paper_like();
    assert!(ok.validate().is_ok());
    assert!(ExtendedConfig::<f64, 2>::paper().validate().is_ok());
    let mut c = ok;
    c.k_i[1] = -1.0;
    assert_eq!(c.validate(), Err(Error::Negative("k_i")));
    let mut c = ok;
    c.k_i_rest[0] = f64::NAN;
    assert_eq!(c.validate(), Err(Error::NonFinite("k_i_rest")));
    let mut c = ok;
    c.shift_max[0] = 0.0;
    assert_eq!(c.validate(), Err(Error::NonPositive("shift_max")));
    let mut c = ok;
    c.hold_band = -1e-6;
    assert_eq!(c.validate(), Err(Error::Negative("hold_band")));
    let mut c = ok;
    c.hold_release = f64::INFINITY;
    assert_eq!(c.validate(), Err(Error::NonFinite("hold_release")));
    let mut c = ok;
    c.inner.k_p[0] = 0.0;
    assert_eq!(c.validate(), Err(Error::NonPositive("k_p")));
    assert_eq!(Extended::new(c).err(), Some(Error::NonPositive("k_p")));
}

/// With every extension off the wrapper is the paper's controller, bit for
/// bit, on the paper-like rig (sine and smooth steps, 3 s each).
#[test]
fn paper_config_is_the_inner_controller_bit_for_bit() {
    let sine = Sine::new(0.125, 0.5);
    let steps = SmoothSteps::spec();
    let trajs: [&dyn Trajectory<f64>; 2] = [&sine, &steps];
    for traj in trajs {
        let mut rig_a = Rig::<f64, 2>::paper_like();
        let mut rig_b = Rig::<f64, 2>::paper_like();
        let mut a = Controller::new(diarc::DiarcConfig::paper()).unwrap();
        let mut b = Extended::new(ExtendedConfig::paper()).unwrap();
        for k in 0..3000 {
            let r = traj.at(k as f64 * 1e-3);
            let ua = a.step(&rig_a.measure(), &r);
            let ub = b.step(&rig_b.measure(), &r);
            assert_eq!(ua, ub, "period {k}");
            rig_a.step(&ua);
            rig_b.step(&ub);
        }
    }
}

/// A NaN chamber pressure for 50 ms: the inner controller's safe command,
/// the shift frozen; afterwards the loop recovers.
#[test]
fn nan_pressure_gives_the_safe_command() {
    let mut rig = Rig::<f64, 2>::paper_like();
    let mut ctrl = Extended::paper_like().unwrap();
    let safe = ctrl.config().inner.fault_policy.safe_command;
    let traj = Sine::new(0.05, 0.25);
    for k in 0..3000 {
        let r = traj.at(k as f64 * 1e-3);
        let mut m = rig.measure();
        let faulty = (1000..1050).contains(&k);
        if faulty {
            m.pb[0] = f64::NAN;
        }
        let before = *ctrl.shift();
        let out = ctrl.update(&m, &r);
        if faulty {
            assert_eq!(out.u, safe, "period {k}");
            assert_eq!(
                out.inner.diagnostics.fault,
                Some(Fault::NonFiniteMeasurement)
            );
            assert_eq!(*ctrl.shift(), before);
        } else {
            assert!(out.inner.diagnostics.fault.is_none(), "period {k}");
        }
        rig.step(&out.u);
    }
    let e = rig.truth().x.add_scalar(-traj.at(3.0).x);
    assert!(e.amax() < 2e-3, "{e}");
}

fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -1e6..1e6f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        2 => 1e5..8e5f64,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    /// Finite commands in [0, 10] V for arbitrary measurements (NaN, inf,
    /// absurd values), at rest and in motion, after a warm-up.
    #[test]
    fn commands_are_finite_and_in_range(
        vals in proptest::collection::vec(value(), 9),
        pos in -0.3..0.3f64,
        rest in any::<bool>(),
        warm in 0usize..50,
    ) {
        let mut ctrl = Extended::<f64, 2>::paper_like().unwrap();
        let mut rig = Rig::<f64, 2>::paper_like();
        let r = if rest { diarc::Reference::hold(0.0) } else { Sine::new(0.1, 0.5).at(0.3) };
        for _ in 0..warm {
            let u = ctrl.step(&rig.measure(), &r);
            rig.step(&u);
        }
        let m = Measurement {
            x: Vector2::new(vals[0] * 1e-6 + pos, vals[1] * 1e-6),
            xdot: Vector2::new(vals[2] * 1e-5, vals[3] * 1e-6),
            pa: Vector2::new(vals[4], vals[5]),
            pb: Vector2::new(vals[6], vals[7]),
            p_supply: vals[8].abs() + 1.0,
        };
        for _ in 0..3 {
            let u = ctrl.step(&m, &r);
            prop_assert!(u.iter().all(|v| v.is_finite() && (0.0..=10.0).contains(v)), "{u}");
        }
        prop_assert!(ctrl.shift().iter().all(|v| v.is_finite() && v.abs() <= 5e-3));
    }
}

/// Cylinder 2 blocked for 1 s during a 0.3 m/s move (the reliability
/// scenario of `tests/reliability.rs`, without a supervisor: the extension
/// runs [`diarc::Controller::update`]). The commands stay finite and in
/// range, the shift stays within its bound, no piston reaches an end stop,
/// and after the release the cylinders are back within 0.5 mm of each other
/// (for 0.2 s) within 1 s (measured 229 / 174 / 239 ms for seeds 1-3).
#[test]
fn blocked_cylinder_2_the_extension_stays_bounded_and_resynchronizes() {
    let traj = SmoothSteps::<f64>::spec();
    for seed in 1..=3 {
        let mut rig = Rig::<f64, 2>::paper_like().with_seed(seed);
        let mut ctrl = Extended::<f64, 2>::paper_like().unwrap();
        let (k_block, k_release) = (2900, 3900);
        let mut gap = Vec::with_capacity(8000);
        for k in 0..8000 {
            let r = traj.at(k as f64 * 1e-3);
            if k == k_block {
                assert!((r.xdot + 0.3).abs() < 1e-9, "reference velocity {}", r.xdot);
                rig.set_blocked(1, true);
            }
            if k == k_release {
                rig.set_blocked(1, false);
            }
            let u = ctrl.step(&rig.measure(), &r);
            assert!(
                u.iter().all(|v| v.is_finite() && (0.0..=10.0).contains(v)),
                "seed {seed}, period {k}: {u}"
            );
            assert!(ctrl.shift().iter().all(|z| z.abs() <= 5e-3));
            let x = rig.truth().x;
            assert!(x.amax() < 0.24, "seed {seed}, period {k}: {x}");
            gap.push((x[0] - x[1]).abs());
            rig.step(&u);
        }
        let sync = (k_release..k_release + 2000)
            .find(|&k| (k..k + 200).all(|j| gap[j] < 0.5e-3))
            .map(|k| k - k_release);
        println!("seed {seed}: back within 0.5 mm {sync:?} ms after the release");
        assert!(
            sync.is_some_and(|k| k <= 1000),
            "seed {seed}: resynchronized after {sync:?} ms"
        );
    }
}

/// The theta1 estimator holds below `estimation_min_speed` (a sticking
/// piston: pressures change, the piston does not move) and adapts at 0
/// (the paper). theta2 (the pressure dynamics) adapts in both.
#[test]
fn theta1_holds_while_the_piston_sticks() {
    let run = |min_speed: f64| {
        let opts = diarc::LawOptions {
            estimation_min_speed: min_speed,
            ..diarc::LawOptions::paper()
        };
        let mut ctrl = Controller::with_options(diarc::DiarcConfig::paper(), opts).unwrap();
        let r = diarc::Reference::hold(0.0);
        for k in 0..500 {
            let s = (k as f64 * 0.05).sin();
            let m = Measurement {
                x: Vector2::new(1e-4, -1e-4),
                xdot: Vector2::new(2e-3 * s, -1e-3 * s),
                pa: Vector2::new(5e5 + 1e5 * s, 4e5),
                pb: Vector2::new(4e5, 5e5 - 1e5 * s),
                p_supply: 7e5,
            };
            ctrl.step(&m, &r);
        }
        (ctrl.state().theta1(), ctrl.state().theta2())
    };
    let theta0 = diarc::DiarcConfig::<f64, 2>::paper().theta1.theta0;
    let (held, held2) = run(0.01);
    let (free, free2) = run(0.0);
    for i in 0..2 {
        assert_eq!(held[i], theta0, "axis {i}");
        assert!((free[i] - theta0).amax() > 1e-3, "axis {i}: {}", free[i]);
        assert!(
            held2[i].abs() > 1e-3 && free2[i].abs() > 1e-3,
            "{held2} {free2}"
        );
    }
    let mut cfg = ExtendedConfig::<f64, 2>::paper_like();
    cfg.law.estimation_min_speed = -1.0;
    assert_eq!(cfg.validate(), Err(Error::Negative("estimation_min_speed")));
    assert_eq!(
        Controller::with_options(diarc::DiarcConfig::<f64, 2>::paper(), cfg.law).err(),
        Some(Error::Negative("estimation_min_speed"))
    );
}

/// The extension is generic over the scalar: in f32 (firmware) the 0.5 Hz
/// sine on the paper-like rig tracks like f64 (rms errors within 0.05 mm).
#[test]
fn f32_closed_loop_tracks_like_f64() {
    fn rms_error<T: nalgebra::RealField + Copy + Into<f64>>() -> f64 {
        let traj = Sine::<T>::new(pneu_model::convert(0.125), pneu_model::convert(0.5));
        let mut rig = Rig::<T, 2>::paper_like();
        let mut ctrl = Extended::<T, 2>::paper_like().unwrap();
        let (mut sum, mut n) = (0.0, 0usize);
        for k in 0..6000 {
            let t: T = pneu_model::convert(k as f64 * 1e-3);
            let r = traj.at(t);
            let u = ctrl.step(&rig.measure(), &r);
            if k >= 2000 {
                let e: f64 = (rig.truth().x[0] - r.x).into();
                sum += e * e;
                n += 1;
            }
            rig.step(&u);
        }
        (sum / n as f64).sqrt()
    }
    let (a, b) = (rms_error::<f64>(), rms_error::<f32>());
    println!("rms e1: f64 {:.3} mm, f32 {:.3} mm", a * 1e3, b * 1e3);
    assert!(a < 0.3e-3 && b < 0.3e-3);
    assert!((a - b).abs() < 0.05e-3);
}

#[test]
fn breakaway_validate_names_the_field() {
    use diarc::extended::Breakaway;
    let ok = Breakaway::<f64>::paper_like();
    assert!(ok.validate().is_ok());
    let mut b = ok;
    b.start_preload = -1.0;
    assert_eq!(b.validate(), Err(Error::Negative("start_preload")));
    let mut b = ok;
    b.rest_preload = f64::NAN;
    assert_eq!(b.validate(), Err(Error::NonFinite("rest_preload")));
    let mut b = ok;
    b.moving_speed = 0.0;
    assert_eq!(b.validate(), Err(Error::NonPositive("moving_speed")));
    let mut b = ok;
    b.force_time = f64::INFINITY;
    assert_eq!(b.validate(), Err(Error::NonFinite("force_time")));
    let mut b = ok;
    b.stuck_periods = 0;
    assert_eq!(b.validate(), Err(Error::NonPositive("stuck_periods")));
    let mut c = ExtendedConfig::<f64, 2>::paper_like();
    c.breakaway = Some(Breakaway {
        stuck_speed: -1.0,
        ..ok
    });
    assert_eq!(
        Extended::new(c).err(),
        Some(Error::NonPositive("stuck_speed"))
    );
}

/// A resting measurement: both pistons at `x`, still, with net forces
/// `force` (N) from the chamber pressures.
fn resting(x: [f64; 2], force: [f64; 2]) -> Measurement<f64, 2> {
    let area = diarc::DiarcConfig::<f64, 2>::paper().model.cylinder.area;
    Measurement {
        x: Vector2::new(x[0], x[1]),
        xdot: Vector2::zeros(),
        pa: Vector2::new(4e5 + force[0] / area, 4e5 + force[1] / area),
        pb: Vector2::new(4e5, 4e5),
        p_supply: 7e5,
    }
}

/// The position stiffness K_r Lambda of the paper's law, N/m.
fn stiffness(i: usize) -> f64 {
    let c = diarc::DiarcConfig::<f64, 2>::paper();
    (c.k_p[i] + c.h1[i] * c.h1[i] / (4.0 * c.eta1[i])) * c.lambda[i]
}

/// At a move start both axes are preloaded from the force they rested with
/// (+30 N and -40 N) to the common start preload (60 N in the direction of
/// the move); the preload of an axis goes when it moves; the move runs on
/// the second instance.
#[test]
fn start_preload_equalizes_the_resting_forces() {
    let mut ctrl = Extended::<f64, 2>::paper_like().unwrap();
    let pre = ctrl.config().breakaway.unwrap().start_preload;
    let m = resting([0.0, 0.0], [30.0, -40.0]);
    for _ in 0..500 {
        let out = ctrl.update(&m, &diarc::Reference::hold(0.0));
        assert!(out.rest && !out.moving);
    }
    let moving = diarc::Reference {
        x: 1e-7,
        xdot: 1e-4,
        xddot: 0.1,
        xdddot: 1.0,
    };
    let out = ctrl.update(&m, &moving);
    assert!(out.moving && !out.rest);
    for (i, f_rest) in [30.0, -40.0].into_iter().enumerate() {
        let want = -(pre - f_rest) / stiffness(i);
        let got = ctrl.preload()[i];
        assert!(
            (got - want).abs() < 1e-3 * want.abs(),
            "axis {i}: {got} vs {want}"
        );
        assert_eq!(out.shift[i], got, "axis {i}");
    }
    assert_eq!(*ctrl.shift(), Vector2::zeros());
    // Axis 1 moves in the direction of the move: its preload goes, axis 2's
    // stays.
    let mut m2 = m;
    m2.xdot[0] = 6e-3;
    ctrl.update(&m2, &moving);
    assert_eq!(ctrl.preload()[0], 0.0);
    assert!(ctrl.preload()[1] < -1e-4);
    // Back at rest: no preload, the first instance again.
    let out = ctrl.update(&m, &diarc::Reference::hold(0.0));
    assert_eq!(*ctrl.preload(), Vector2::zeros());
    assert!(!out.moving);
}

/// At rest an axis stuck 0.2 mm beyond its target, resting with +10 N (away
/// from the target), is preloaded once to the rest preload towards the
/// target (a shift step of (45 + 10) N / (K_r Lambda)); it is not kicked
/// again while it stays stuck. An axis in position is left alone.
#[test]
fn rest_preload_kicks_a_stuck_axis_once() {
    let mut ctrl = Extended::<f64, 2>::paper_like().unwrap();
    let b = ctrl.config().breakaway.unwrap();
    let m = resting([2e-4, 5e-6], [10.0, 0.0]);
    let r = diarc::Reference::hold(0.0);
    let mut steps = Vec::new();
    let mut before = *ctrl.shift();
    for _ in 0..200 {
        ctrl.update(&m, &r);
        steps.push(ctrl.shift() - before);
        before = *ctrl.shift();
    }
    let kick = (b.rest_preload + 10.0) / stiffness(0);
    let big: Vec<usize> = (0..steps.len())
        .filter(|&k| steps[k][0] > 0.5 * kick)
        .collect();
    assert_eq!(big.len(), 1, "{big:?}");
    let k = big[0];
    assert_eq!(k + 1, b.stuck_periods as usize);
    let integral = ctrl.config().k_i_rest[0] * 2e-4 * 1e-3;
    assert!(
        (steps[k][0] - kick - integral).abs() < 0.05 * kick,
        "{}",
        steps[k][0]
    );
    assert!(
        steps.iter().all(|s| s[1].abs() < 1e-6),
        "axis 2 is in position"
    );
}

/// A reference that never rests (the sine) never leaves the first
/// instance: the move instance is never stepped.
#[test]
fn continuous_references_stay_on_the_first_instance() {
    let mut rig = Rig::<f64, 2>::paper_like();
    let mut ctrl = Extended::<f64, 2>::paper_like().unwrap();
    let traj = Sine::new(0.125, 0.5);
    for k in 0..3000 {
        let out = ctrl.update(&rig.measure(), &traj.at(k as f64 * 1e-3));
        assert!(!out.moving && !out.rest);
        rig.step(&out.u);
    }
    assert!(!ctrl.mover().state().started());
    assert!(ctrl.inner().state().started());
    assert_eq!(*ctrl.preload(), Vector2::zeros());
}

/// Under `Resume::Rearm` a fault latched during a move (on the move
/// instance) keeps the safe command after the reference comes to rest,
/// until `rearm`.
#[test]
fn a_fault_latched_in_a_move_holds_both_instances() {
    let mut cfg = ExtendedConfig::<f64, 2>::paper_like();
    cfg.inner.fault_policy.resume = diarc::Resume::Rearm;
    let safe = cfg.inner.fault_policy.safe_command;
    let mut ctrl = Extended::new(cfg).unwrap();
    let mut rig = Rig::<f64, 2>::paper_like();
    let traj = SmoothSteps::<f64>::spec();
    // 2.6 s: the second move (from rest at 2.533 s) is running.
    for k in 0..2600 {
        let out = ctrl.update(&rig.measure(), &traj.at(k as f64 * 1e-3));
        rig.step(&out.u);
    }
    let mut m = rig.measure();
    m.pa[1] = f64::NAN;
    let out = ctrl.update(&m, &traj.at(2.6));
    assert!(out.moving);
    assert_eq!(out.u, safe);
    assert!(ctrl.mover().state().awaiting_rearm());
    // At rest (from 3.4 s) with valid measurements: still the safe command.
    for k in 2601..3600 {
        let out = ctrl.update(&rig.measure(), &traj.at(k as f64 * 1e-3));
        assert_eq!(out.u, safe, "period {k}");
        assert_eq!(out.inner.diagnostics.fault, Some(Fault::AwaitingRearm));
        rig.step(&out.u);
    }
    ctrl.rearm();
    let out = ctrl.update(&rig.measure(), &traj.at(3.6));
    assert!(out.inner.diagnostics.fault.is_none());
}

#[test]
fn governor_validate_names_the_field() {
    use diarc::extended::ValveGovernor;
    let ok = ExtendedConfig::<f64, 2>::robust();
    assert!(ok.governor.is_some());
    assert!(ok.validate().is_ok());
    type Edit = fn(&mut ValveGovernor<f64>);
    let cases: [(Edit, Error); 8] = [
        (|g| g.window = 0.0, Error::NonPositive("window")),
        (|g| g.engage = 1.5, Error::OutOfRange("engage")),
        (|g| g.release = 0.2, Error::OutOfRange("release")),
        (|g| g.min_scale = 0.0, Error::OutOfRange("min_scale")),
        (|g| g.down_rate = -1.0, Error::Negative("down_rate")),
        (|g| g.up_rate = f64::NAN, Error::NonFinite("up_rate")),
        (|g| g.engage = f64::INFINITY, Error::NonFinite("engage")),
        (
            |g| g.min_reversal_rate = -3.0,
            Error::Negative("min_reversal_rate"),
        ),
    ];
    for (edit, err) in cases {
        let mut c = ok;
        if let Some(g) = c.governor.as_mut() {
            edit(g);
        }
        assert_eq!(c.validate(), Err(err));
        assert_eq!(Extended::new(c).err(), Some(err));
    }
}

/// While the valve stays off its limits the governor never acts: the
/// commands are those of the same configuration without it, bit for bit
/// (diarc-robust on the paper-like rig, 0.25 Hz sine, 5 s). The hold on
/// K_sigma, engaged from 5 % at a limit, is left out here: the sine's
/// turns reach that (`governor_lowers_k_sigma_from_its_own_threshold`).
#[test]
fn governor_is_inert_while_the_valve_is_off_its_limits() {
    let sine = Sine::new(0.125, 0.25);
    let mut with = ExtendedConfig::<f64, 2>::robust();
    if let Some(g) = with.governor.as_mut() {
        g.sync = None;
    }
    let without = ExtendedConfig {
        governor: None,
        ..with
    };
    let mut rig_a = Rig::<f64, 2>::paper_like();
    let mut rig_b = Rig::<f64, 2>::paper_like();
    let mut a = Extended::new(with).unwrap();
    let mut b = Extended::new(without).unwrap();
    for k in 0..5000 {
        let r = sine.at(k as f64 * 1e-3);
        let ua = a.step(&rig_a.measure(), &r);
        let ub = b.step(&rig_b.measure(), &r);
        assert_eq!(ua, ub, "period {k}");
        rig_a.step(&ua);
        rig_b.step(&ub);
    }
    assert_eq!(*a.gain_scale(), Vector2::new(1.0, 1.0));
    assert!(a.activity().iter().all(|v| *v < 0.1), "{:?}", a.activity());
}

/// A measurement at rest with axis 0 at 0 and axis 1 at `x1`.
fn axis_1_at(x1: f64) -> Measurement<f64, 2> {
    Measurement {
        x: Vector2::new(0.0, x1),
        xdot: Vector2::zeros(),
        pa: Vector2::new(4e5, 4e5),
        pb: Vector2::new(4e5, 4e5),
        p_supply: 7e5,
    }
}

/// A chattering axis: a measurement that throws axis 1 50 mm to one side
/// and then the other every 20 periods drives its command from one limit
/// to the other (25 reversals per second). The governor engages and the
/// gain scale falls at `down_rate` to `min_scale`; axis 0, held at its
/// reference, keeps scale 1. In closed loop on the rig the scale recovers
/// at `up_rate`.
#[test]
fn governor_lowers_the_gain_of_an_axis_at_its_limit_and_restores_it() {
    // Uncoupled, so that axis 1's error does not drive axis 0.
    let mut cfg = ExtendedConfig::<f64, 2>::robust();
    cfg.inner = cfg.inner.uncoupled();
    let g = cfg.governor.unwrap();
    let mut ctrl = Extended::new(cfg).unwrap();
    let r = diarc::Reference::hold(0.0);
    let mut engaged_at = None;
    let mut at_limit = 0;
    for k in 0..2000 {
        let side = if (k / 20) % 2 == 0 { 0.05 } else { -0.05 };
        let out = ctrl.update(&axis_1_at(side), &r);
        at_limit += usize::from(out.u[1] <= 0.0 || out.u[1] >= 10.0);
        if engaged_at.is_none() && ctrl.gain_scale()[1] < 1.0 {
            engaged_at = Some(k);
        }
    }
    assert!(at_limit > 1500, "{at_limit} of 2000 periods at a limit");
    let k0 = engaged_at.expect("the governor engages");
    assert!(k0 < 100, "engaged at period {k0}");
    assert_eq!(ctrl.gain_scale()[1], g.min_scale);
    assert_eq!(ctrl.gain_scale()[0], 1.0);
    // Recovery, in closed loop on the paper-like rig holding the
    // reference: once the valve has left its limit the average decays
    // below `release`, and the scale climbs back at `up_rate`, never
    // faster.
    let mut rig = Rig::<f64, 2>::paper_like();
    let mut fastest = 0.0_f64;
    for _ in 0..15_000 {
        let before = ctrl.gain_scale()[1];
        let u = ctrl.step(&rig.measure(), &r);
        rig.step(&u);
        fastest = fastest.max(ctrl.gain_scale()[1] - before);
    }
    assert!((fastest - g.up_rate * 1e-3).abs() < 1e-12, "{fastest}");
    assert_eq!(ctrl.gain_scale()[1], 1.0);
}

/// With `fast_rate` the governor's scale also multiplies the fast
/// compensation's rate: on the chattering axis of the test above, every
/// period's dc1_hat rate is `scale gamma_c1 r` exactly (or 0 where the
/// projection holds it), while the other axis and the same controller
/// without `fast_rate` adapt at gamma_c1. Until the scale first leaves 1
/// both controllers give the same bits.
#[test]
fn governor_with_fast_rate_scales_the_fast_compensation_rate() {
    let mut cfg = ExtendedConfig::<f64, 2>::robust();
    cfg.inner = cfg.inner.uncoupled();
    let g = cfg.governor.unwrap();
    assert!(g.fast_rate);
    let gamma = cfg.inner.gamma_c1;
    let mut pressure_only = cfg;
    if let Some(p) = pressure_only.governor.as_mut() {
        p.fast_rate = false;
    }
    let mut a = Extended::new(cfg).unwrap();
    let mut b = Extended::new(pressure_only).unwrap();
    let r = diarc::Reference::hold(0.0);
    let (mut checked, mut scaled) = (0, 0);
    let mut identical = true;
    for k in 0..2000 {
        let side = if (k / 20) % 2 == 0 { 0.05 } else { -0.05 };
        // The scale in force during this period is the one the last
        // period's command left.
        let scale = a.gain_scale()[1];
        let oa = a.update(&axis_1_at(side), &r);
        let ob = b.update(&axis_1_at(side), &r);
        if scale == 1.0 && identical {
            assert_eq!(oa.inner.u, ob.inner.u, "period {k}");
        } else {
            identical = false;
        }
        for (o, s) in [(&oa, scale), (&ob, 1.0)] {
            let d = &o.inner.diagnostics;
            if d.dc1_rate[1] != 0.0 {
                assert_eq!(d.dc1_rate[1], s * gamma[1] * d.r[1], "period {k}");
                checked += 1;
                scaled += usize::from(s < 1.0);
            }
            if d.dc1_rate[0] != 0.0 {
                assert_eq!(d.dc1_rate[0], gamma[0] * d.r[0], "period {k}");
            }
        }
    }
    assert_eq!(a.gain_scale()[1], g.min_scale);
    assert!(!identical, "the scale engaged");
    // (measured: 820 unprojected periods, 616 of them scaled)
    assert!(checked > 600 && scaled > 400, "{checked} / {scaled}");
}

/// The hold on K_sigma (`ValveGovernor::sync`) follows the same at-limit
/// average from its own, lower threshold: on the chattering axis its scale
/// falls at `down_rate` to its own `min_scale`, never faster. Until it
/// first leaves 1 the commands are those of the
/// same controller without it, bit for bit; after, the two differ in
/// p_Ld's synchronization term by exactly `(1 - scale) K_sigma (T^T
/// sigma) / A` (both see the same measurements, so nothing else differs).
#[test]
fn governor_lowers_k_sigma_from_its_own_threshold() {
    let cfg = ExtendedConfig::<f64, 2>::robust();
    let g = cfg.governor.unwrap();
    let sync = g.sync.expect("diarc-robust governs K_sigma");
    assert!(sync.engage < g.engage);
    let mut unsynced = cfg;
    if let Some(p) = unsynced.governor.as_mut() {
        p.sync = None;
    }
    let k_sigma = cfg.inner.k_sigma[1];
    let area = cfg.inner.model.cylinder.area;
    let mut a = Extended::new(cfg).unwrap();
    let mut b = Extended::new(unsynced).unwrap();
    let r = diarc::Reference::hold(0.0);
    let (mut identical, mut checked, mut fastest) = (true, 0, 0.0_f64);
    for k in 0..3000 {
        let side = if (k / 20) % 2 == 0 { 0.05 } else { -0.05 };
        let scale = a.sync_scale()[1];
        let oa = a.update(&axis_1_at(side), &r);
        let ob = b.update(&axis_1_at(side), &r);
        if scale == 1.0 && identical {
            assert_eq!(oa.inner.u, ob.inner.u, "period {k}");
        } else {
            identical = false;
            let (da, db) = (&oa.inner.diagnostics, &ob.inner.diagnostics);
            let back = da.sigma[1] - da.sigma[0];
            let want = (1.0 - scale) * k_sigma * back / area;
            let got = da.p_ld_terms.model[1] - db.p_ld_terms.model[1];
            assert!(
                (got - want).abs() <= 1e-9 * want.abs(),
                "period {k}: {got} {want}"
            );
            checked += 1;
        }
        fastest = fastest.max(scale - a.sync_scale()[1]);
        assert_eq!(*b.sync_scale(), Vector2::new(1.0, 1.0));
    }
    assert!(checked > 1000, "{checked}");
    assert!((fastest - g.down_rate * 1e-3).abs() < 1e-12, "{fastest}");
    assert_eq!(a.sync_scale()[1], sync.min_scale);
}

#[test]
fn sync_governor_validate_names_the_field() {
    use diarc::extended::SyncGovernor;
    for (s, err) in [
        (
            SyncGovernor {
                engage: 0.0,
                min_scale: 0.5,
            },
            Error::OutOfRange("sync.engage"),
        ),
        (
            SyncGovernor {
                engage: 0.05,
                min_scale: 1.5,
            },
            Error::OutOfRange("sync.min_scale"),
        ),
        (
            SyncGovernor {
                engage: f64::NAN,
                min_scale: 0.5,
            },
            Error::NonFinite("sync.engage"),
        ),
    ] {
        let mut c = ExtendedConfig::<f64, 2>::robust();
        if let Some(g) = c.governor.as_mut() {
            g.sync = Some(s);
        }
        assert_eq!(c.validate(), Err(err));
    }
}

/// A command held at one limit (a move that needs the full opening) is
/// not chatter: with `min_reversal_rate` > 0 (3 /s here; diarc-robust's
/// governor has 0) the governor does not engage without reversals.
#[test]
fn governor_leaves_a_valve_held_open_at_one_limit() {
    let mut cfg = ExtendedConfig::<f64, 2>::robust();
    cfg.inner = cfg.inner.uncoupled();
    if let Some(g) = cfg.governor.as_mut() {
        g.min_reversal_rate = 3.0;
    }
    let mut ctrl = Extended::new(cfg).unwrap();
    let r = diarc::Reference::hold(0.0);
    let far = Measurement {
        x: Vector2::new(0.0, 0.05),
        xdot: Vector2::zeros(),
        pa: Vector2::new(4e5, 4e5),
        pb: Vector2::new(4e5, 4e5),
        p_supply: 7e5,
    };
    let mut at_limit = 0;
    for _ in 0..2000 {
        let out = ctrl.update(&far, &r);
        at_limit += usize::from(out.u[1] <= 0.0 || out.u[1] >= 10.0);
    }
    assert!(at_limit > 1900, "{at_limit} of 2000 periods at a limit");
    assert_eq!(*ctrl.gain_scale(), Vector2::new(1.0, 1.0));
}

/// `diarc-robust` without its slip release (section 8), so that section
/// 7's own effect on dc1_hat is all there is.
fn robust_without_slip() -> ExtendedConfig<f64, 2> {
    ExtendedConfig {
        slip_release: None,
        ..ExtendedConfig::robust()
    }
}

#[test]
fn reversal_validate_names_the_field() {
    let ok = ExtendedConfig::<f64, 2> {
        reversal: Some(Reversal::full()),
        ..robust_without_slip()
    };
    assert!(ok.validate().is_ok());
    assert!(ExtendedConfig::<f64, 2>::robust().validate().is_ok());
    let cases = [
        (f64::NAN, 1.0, 0.02, 0.3, Error::NonFinite("reversal.gain")),
        (1.5, 1.0, 0.02, 0.3, Error::OutOfRange("reversal.gain")),
        (-0.1, 1.0, 0.02, 0.3, Error::OutOfRange("reversal.gain")),
        (
            1.0,
            0.0,
            0.02,
            0.3,
            Error::NonPositive("reversal.max_speed"),
        ),
        (
            1.0,
            f64::NAN,
            0.02,
            0.3,
            Error::NonPositive("reversal.max_speed"),
        ),
        (
            1.0,
            1.0,
            0.0,
            0.3,
            Error::NonPositive("reversal.release_speed"),
        ),
        (
            1.0,
            1.0,
            0.02,
            f64::INFINITY,
            Error::NonFinite("reversal.release_gain"),
        ),
        (
            1.0,
            1.0,
            0.02,
            1.2,
            Error::OutOfRange("reversal.release_gain"),
        ),
    ];
    for (gain, max_speed, release_speed, release_gain, err) in cases {
        let c = ExtendedConfig {
            reversal: Some(Reversal {
                gain,
                max_speed,
                skip_while_governed: true,
                release_speed,
                release_gain,
            }),
            ..ok
        };
        assert_eq!(c.validate(), Err(err));
        assert_eq!(Extended::new(c).err(), Some(err));
    }
}

/// Section 7 in closed loop (diarc-robust, paper-like rig, 0.25 Hz sine,
/// 4.5 s): dc1_hat is reversed exactly in the two periods where the
/// reference velocity changes sign (t = 1 s and 3 s), on both axes, and the
/// law of that period runs with `-gain` times the dc1_hat it had; in every
/// other period the law runs with the dc1_hat it had (no release: gain 1).
/// Without the layer the commands differ only from the first turn on.
#[test]
fn reversal_reverses_dc1_where_the_reference_turns() {
    let sine = Sine::new(0.125, 0.25);
    let gain = 0.5;
    let with = ExtendedConfig::<f64, 2> {
        reversal: Some(Reversal {
            gain,
            ..Reversal::full()
        }),
        ..robust_without_slip()
    };
    let mut rig_a = Rig::<f64, 2>::paper_like();
    let mut rig_b = Rig::<f64, 2>::paper_like();
    let without = ExtendedConfig {
        reversal: None,
        ..robust_without_slip()
    };
    let mut a = Extended::new(with).unwrap();
    let mut b = Extended::new(without).unwrap();
    let mut turns: Vec<usize> = Vec::new();
    let mut first_difference = None;
    let mut previous = sine.at(0.0).xdot;
    for k in 0..4500 {
        let r = sine.at(k as f64 * 1e-3);
        let before = *a.inner().state().dc1();
        let out = a.update(&rig_a.measure(), &r);
        let ub = b.step(&rig_b.measure(), &r);
        let turned = r.xdot != 0.0 && previous != 0.0 && r.xdot.signum() != previous.signum();
        if r.xdot != 0.0 {
            previous = r.xdot;
        }
        for i in 0..2 {
            assert_eq!(out.reversed[i], turned, "period {k} axis {i}");
            let used = out.inner.diagnostics.dc1[i];
            let expected = if turned { -gain * before[i] } else { before[i] };
            assert_eq!(used, expected, "period {k} axis {i}");
        }
        if turned {
            assert_ne!(before, nalgebra::Vector2::zeros(), "period {k}");
            turns.push(k);
        }
        if first_difference.is_none() && out.u != ub {
            first_difference = Some(k);
        }
        rig_a.step(&out.u);
        rig_b.step(&ub);
    }
    assert_eq!(turns.len(), 2, "{turns:?}");
    assert!(
        turns[0].abs_diff(1000) <= 1 && turns[1].abs_diff(3000) <= 1,
        "{turns:?}"
    );
    assert_eq!(first_difference, Some(turns[0]));
}

/// An axis whose gain the governor has lowered keeps its dc1_hat at a turn
/// (`skip_while_governed`); the other axis is reversed. A resting
/// reference between two moves is no turn.
#[test]
fn reversal_skips_a_governed_axis_and_ignores_rests() {
    let mut cfg = ExtendedConfig::<f64, 2> {
        reversal: Some(Reversal::full()),
        ..robust_without_slip()
    };
    cfg.inner = cfg.inner.uncoupled();
    let mut ctrl = Extended::new(cfg).unwrap();
    let at = |x1: f64| Measurement {
        x: Vector2::new(0.0, x1),
        xdot: Vector2::zeros(),
        pa: Vector2::new(4e5, 4e5),
        pb: Vector2::new(4e5, 4e5),
        p_supply: 7e5,
    };
    let moving = |v: f64| diarc::Reference {
        x: 0.0,
        xdot: v,
        xddot: 0.0,
        xdddot: 0.0,
    };
    // Chatter on axis 1 under a slow forward reference: the governor
    // lowers axis 1's gain.
    for k in 0..2000 {
        let side = if (k / 20) % 2 == 0 { 0.05 } else { -0.05 };
        let out = ctrl.update(&at(side), &moving(1e-6));
        assert_eq!(out.reversed, [false, false], "period {k}");
    }
    assert!(ctrl.gain_scale()[1] < 1.0 && ctrl.gain_scale()[0] == 1.0);
    // A rest, then a backward move: no turn.
    ctrl.update(&at(0.0), &diarc::Reference::hold(0.0));
    let out = ctrl.update(&at(0.0), &moving(-1e-6));
    assert_eq!(out.reversed, [false, false]);
    // A direct turn: axis 0 reversed, the governed axis 1 not.
    let out = ctrl.update(&at(0.0), &moving(1e-6));
    assert_eq!(out.reversed, [true, false]);
    // A non-finite reference velocity is no turn and leaves the heading:
    // the same direction after it is no turn either.
    for v in [f64::NAN, f64::INFINITY, 1e-6] {
        let out = ctrl.update(&at(0.0), &moving(v));
        assert_eq!(out.reversed, [false, false], "{v}");
        assert!(out.u.iter().all(|u| u.is_finite()));
    }
    let out = ctrl.update(&at(0.0), &moving(-1e-6));
    assert_eq!(out.reversed, [true, false]);
}

/// The layer with a release ([`Reversal::released`], with diarc-robust's
/// gains) in closed loop (paper-like rig, 0.25 Hz sine, 4.5 s): after each
/// turn, each axis's dc1_hat is
/// scaled by the release gain exactly once, in the first period its
/// measured velocity exceeds the release speed in the new direction, and
/// that happens within 0.25 s of the turn (the piston slides again).
#[test]
fn reversal_releases_dc1_once_when_the_piston_breaks_away() {
    let sine = Sine::new(0.125, 0.25);
    let v = Reversal::released();
    let cfg = ExtendedConfig::<f64, 2> {
        reversal: Some(v),
        ..robust_without_slip()
    };
    let mut rig = Rig::<f64, 2>::paper_like();
    let mut ctrl = Extended::new(cfg).unwrap();
    let mut turn_at: Option<usize> = None;
    let mut pending = [false; 2];
    let mut releases = [Vec::new(), Vec::new()];
    for k in 0..4500usize {
        let r = sine.at(k as f64 * 1e-3);
        let m = rig.measure();
        let before = *ctrl.inner().state().dc1();
        let out = ctrl.update(&m, &r);
        let used = out.inner.diagnostics.dc1;
        if out.reversed.iter().any(|x| *x) {
            turn_at = Some(k);
            pending = out.reversed;
            for i in 0..2 {
                assert_eq!(used[i], -before[i], "period {k} axis {i}");
            }
        } else {
            for i in 0..2 {
                let slides = r.xdot.signum() * m.xdot[i] > v.release_speed;
                if pending[i] && slides {
                    pending[i] = false;
                    assert_eq!(used[i], v.release_gain * before[i], "period {k} axis {i}");
                    releases[i].push(k - turn_at.unwrap());
                } else {
                    assert_eq!(used[i], before[i], "period {k} axis {i}");
                }
            }
        }
        rig.step(&out.u);
    }
    for (i, r) in releases.iter().enumerate() {
        assert_eq!(r.len(), 2, "axis {i}: {r:?}");
        assert!(r.iter().all(|d| *d <= 250), "axis {i}: {r:?}");
    }
}

#[test]
fn slip_release_validate_names_the_field() {
    let ok = ExtendedConfig::<f64, 2>::robust();
    assert_eq!(ok.slip_release, Some(SlipRelease::robust()));
    assert!(ok.validate().is_ok());
    let base = SlipRelease::<f64>::robust();
    let cases = [
        (
            SlipRelease {
                stuck_speed: 0.0,
                ..base
            },
            Error::NonPositive("slip_release.stuck_speed"),
        ),
        (
            SlipRelease {
                stuck_speed: f64::NAN,
                ..base
            },
            Error::NonFinite("slip_release.stuck_speed"),
        ),
        (
            SlipRelease {
                stuck_periods: 0,
                ..base
            },
            Error::NonPositive("slip_release.stuck_periods"),
        ),
        (
            SlipRelease {
                release_speed: 0.001,
                ..base
            },
            Error::OutOfRange("slip_release.release_speed"),
        ),
        (
            SlipRelease {
                release_speed: f64::INFINITY,
                ..base
            },
            Error::NonFinite("slip_release.release_speed"),
        ),
        (
            SlipRelease {
                release_gain: 1.5,
                ..base
            },
            Error::OutOfRange("slip_release.release_gain"),
        ),
        (
            SlipRelease {
                release_gain: f64::NAN,
                ..base
            },
            Error::NonFinite("slip_release.release_gain"),
        ),
    ];
    for (v, err) in cases {
        let c = ExtendedConfig {
            slip_release: Some(v),
            ..ok
        };
        assert_eq!(c.validate(), Err(err));
        assert_eq!(Extended::new(c).err(), Some(err));
    }
}

/// Section 8 on fed measurements (a resting reference, both pistons 0.5
/// mm past it, so dc1_hat grows): a breakaway after at least
/// `stuck_periods` stuck periods scales the pushing dc1_hat once, in the
/// period the speed first reaches `release_speed`; a dc1_hat that opposes
/// the motion, a speed between the two thresholds, a stick shorter than
/// `stuck_periods`, the periods after a release and a NaN speed leave it.
#[test]
fn slip_release_scales_the_pushing_dc1_once_at_breakaway() {
    let v = SlipRelease {
        stuck_speed: 0.002,
        stuck_periods: 5,
        release_speed: 0.05,
        release_gain: 0.25,
    };
    let cfg = ExtendedConfig::<f64, 2> {
        reversal: None,
        slip_release: Some(v),
        ..ExtendedConfig::robust()
    };
    let mut ctrl = Extended::new(cfg).unwrap();
    let r = diarc::Reference::hold(0.0);
    let at = |v0: f64, v1: f64| Measurement {
        x: Vector2::new(5e-4, 5e-4),
        xdot: Vector2::new(v0, v1),
        pa: Vector2::new(4e5, 4e5),
        pb: Vector2::new(4e5, 4e5),
        p_supply: 7e5,
    };
    // One period: the dc1_hat before it and the one its law used.
    let period = |ctrl: &mut Extended<f64, 2>, v0: f64, v1: f64| {
        let before = *ctrl.inner().state().dc1();
        let out = ctrl.update(&at(v0, v1), &r);
        assert!(out.u.iter().all(|u| u.is_finite()));
        (before, out.inner.diagnostics.dc1)
    };
    for _ in 0..50 {
        period(&mut ctrl, 0.0, 0.0);
    }
    let (before, used) = period(&mut ctrl, 0.0, 0.0);
    assert!(before[0] > 0.0 && before[1] > 0.0, "{before:?}");
    assert_eq!(used, before);
    // Breaking away (between the two speeds): kept.
    let (before, used) = period(&mut ctrl, -0.03, 0.03);
    assert_eq!(used, before);
    // Broken away: axis 0 slides the way -dc1_hat pushes (released), axis
    // 1 the other way (kept).
    let (before, used) = period(&mut ctrl, -0.06, 0.06);
    assert_eq!(used[0], 0.25 * before[0]);
    assert_eq!(used[1], before[1]);
    // Still sliding: no second release.
    let (before, used) = period(&mut ctrl, -0.06, 0.06);
    assert_eq!(used, before);
    // A stick of 3 periods (< 5) and a breakaway: kept.
    for _ in 0..3 {
        period(&mut ctrl, 0.0, 0.0);
    }
    let (before, used) = period(&mut ctrl, -0.06, 0.0);
    assert_eq!(used, before);
    // A stick of 5 periods, a NaN speed (nothing changes) and a breakaway:
    // released.
    for _ in 0..5 {
        period(&mut ctrl, 0.0, 0.0);
    }
    let (before, used) = period(&mut ctrl, f64::NAN, 0.0);
    assert_eq!(used[0], before[0]);
    let (before, used) = period(&mut ctrl, -0.06, 0.0);
    assert_eq!(used[0], 0.25 * before[0]);
}
