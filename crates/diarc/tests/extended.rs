//! The extended controller: configuration checks, equivalence with the
//! paper-faithful law when every extension is off, robustness.
use diarc::extended::{Extended, ExtendedConfig};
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
    c.v_stick = -1e-3;
    assert_eq!(c.validate(), Err(Error::Negative("v_stick")));
    let mut c = ok;
    c.s_max = 1.0;
    assert_eq!(c.validate(), Err(Error::OutOfRange("s_max")));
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
