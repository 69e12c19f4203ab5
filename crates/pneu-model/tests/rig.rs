//! Physics checks on the simulated rig (docs/model.md §2.7).

use nalgebra::{SVector, Vector2};
use pneu_model::{Rig, RigConfig};

fn open_loop_command(t: f64) -> Vector2<f64> {
    // A command that moves both pistons back and forth without hitting the stops.
    Vector2::new(
        5.0 + 1.2 * (2.0 * std::f64::consts::PI * 0.8 * t).sin(),
        5.0 - 1.0 * (2.0 * std::f64::consts::PI * 1.1 * t).sin(),
    )
}

fn run_open_loop(cfg: RigConfig<f64, 2>, seconds: f64) -> Rig<f64, 2> {
    let mut rig = Rig::new(cfg, 1).unwrap();
    let n = (seconds / cfg.ts).round() as usize;
    for k in 0..n {
        rig.step(&open_loop_command(k as f64 * cfg.ts));
    }
    rig
}

#[test]
fn sealed_chamber_follows_the_adiabat() {
    // No valve flow (zero gain, so no leakage either), no heat transfer, no
    // Coulomb friction: an external load pushes the piston and the two gas
    // springs must follow p V^gamma = const.
    let mut cfg = RigConfig::<f64, 1>::paper_like();
    cfg.model.heat_transfer = 0.0;
    cfg.axes[0].valve_gain = 0.0;
    cfg.axes[0].coulomb = 0.0;
    cfg.axes[0].stiction = 0.0;
    cfg.axes[0].viscous = 30.0;
    let mut rig = Rig::new(cfg, 0).unwrap();
    let gamma = 1.4;
    let inv = |rig: &Rig<f64, 1>| {
        let s = rig.axis(0).unwrap();
        let (va, vb) = cfg.model.cylinder.volumes(s.x);
        (s.pa * va.powf(gamma), s.pb * vb.powf(gamma), s.x)
    };
    let (a0, b0, _) = inv(&rig);
    rig.set_load_force(SVector::from_element(60.0));
    let mut moved: f64 = 0.0;
    let mut worst: f64 = 0.0;
    for _ in 0..2000 {
        rig.step(&SVector::from_element(5.0));
        let (a, b, x) = inv(&rig);
        moved = moved.max(x.abs());
        worst = worst.max(((a - a0) / a0).abs()).max(((b - b0) / b0).abs());
    }
    assert!(moved > 0.01, "the load must move the piston ({moved} m)");
    assert!(worst < 1e-3, "p V^gamma drifted by {worst}");
}

#[test]
fn air_mass_changes_exactly_by_the_integrated_valve_flows() {
    let rig0 = Rig::<f64, 2>::paper_like();
    let start: Vec<_> = (0..2).map(|i| rig0.axis(i).unwrap()).collect();
    let rig = run_open_loop(RigConfig::paper_like(), 2.0);
    for (i, s0) in start.iter().enumerate() {
        let s = rig.axis(i).unwrap();
        let stored = (s.ma + s.mb) - (s0.ma + s0.mb);
        let through_valve = s.air_in - s.air_out;
        assert!(s.air_in > 1e-4, "air was used");
        assert!(
            (stored - through_valve).abs() < 1e-12,
            "axis {i}: {stored} vs {through_valve}"
        );
    }
    assert!(
        (rig.air_consumed() - rig.axis(0).unwrap().air_in - rig.axis(1).unwrap().air_in).abs()
            < 1e-15
    );
}

#[test]
fn centred_valve_settles_to_the_leakage_equilibrium_and_holds_the_piston() {
    let mut rig = Rig::<f64, 2>::paper_like();
    let p_eq = rig.leakage_equilibrium_pressure();
    assert!(p_eq > 1e5 && p_eq < 7e5);
    // Unbalanced chambers with the piston held (an obstacle), valve centred.
    rig.set_axis_at_rest(0, 0.0, 6e5, 1.5e5);
    rig.set_axis_at_rest(1, 0.1, 2e5, 5.5e5);
    rig.set_blocked(0, true);
    rig.set_blocked(1, true);
    let centre = Vector2::new(5.0, 5.0);
    for _ in 0..20_000 {
        rig.step(&centre);
    }
    for i in 0..2 {
        let s = rig.axis(i).unwrap();
        assert!(
            (s.pa - p_eq).abs() < 0.005 * p_eq,
            "axis {i} pa {} vs {p_eq}",
            s.pa
        );
        assert!(
            (s.pb - p_eq).abs() < 0.005 * p_eq,
            "axis {i} pb {} vs {p_eq}",
            s.pb
        );
    }
    // From that equilibrium at mid-stroke the piston stays put.
    let mut rig = Rig::<f64, 2>::paper_like();
    for _ in 0..5000 {
        rig.step(&centre);
        for i in 0..2 {
            assert!(rig.axis(i).unwrap().x.abs() < 1e-4);
        }
    }
}

#[test]
fn full_open_valve_drives_into_the_end_stop_and_holds_it() {
    let mut rig = Rig::<f64, 2>::paper_like();
    let half = rig.config().model.cylinder.half_stroke();
    let mut arrived = None;
    for k in 0..4000 {
        rig.step(&Vector2::new(10.0, 0.0));
        let m = rig.truth();
        assert!(m
            .x
            .iter()
            .chain(m.xdot.iter())
            .chain(m.pa.iter())
            .chain(m.pb.iter())
            .all(|v| v.is_finite()));
        for i in 0..2 {
            let (va, vb) = rig.config().model.cylinder.volumes(m.x[i]);
            assert!(va > 0.0 && vb > 0.0);
            assert!(m.pa[i] > 0.0 && m.pb[i] > 0.0);
        }
        if arrived.is_none() && (m.x[0] - half).abs() < 1e-12 && (m.x[1] + half).abs() < 1e-12 {
            arrived = Some(k);
        }
        if let Some(k0) = arrived {
            if k > k0 {
                assert_eq!(m.x[0], half);
                assert_eq!(m.x[1], -half);
                assert_eq!(m.xdot[0], 0.0);
            }
        }
    }
    let k0 = arrived.expect("both pistons reach their stops");
    assert!(
        k0 < 2000,
        "reached the stops after {k0} ms, then held them for at least 2 s"
    );
    let s = rig.axis(0).unwrap();
    assert!(s.pa > 6.9e5 && s.pb < 1.1e5, "{} {}", s.pa, s.pb);
}

/// The default integrator (W-method, 3 sub-steps per period) at half its
/// sub-step: the end state of a 2 s open-loop run within 3 um and 100 Pa
/// (measured: 1.5 um; the whole trajectory and other commands:
/// tests/integrator.rs).
#[test]
fn halving_the_substep_changes_a_two_second_run_by_less_than_three_micrometres() {
    let coarse = RigConfig::<f64, 2>::paper_like();
    let mut fine = coarse;
    fine.max_substep = coarse.max_substep / 2.0;
    let a = run_open_loop(coarse, 2.0);
    let b = run_open_loop(fine, 2.0);
    for i in 0..2 {
        let (sa, sb) = (a.axis(i).unwrap(), b.axis(i).unwrap());
        assert!(
            (sa.x - sb.x).abs() < 3e-6,
            "axis {i}: x {} vs {}",
            sa.x,
            sb.x
        );
        assert!(
            (sa.pa - sb.pa).abs() < 100.0,
            "axis {i}: pa {} vs {}",
            sa.pa,
            sb.pa
        );
        assert!(
            (sa.pb - sb.pb).abs() < 100.0,
            "axis {i}: pb {} vs {}",
            sa.pb,
            sb.pb
        );
    }
    // The trajectory really moves.
    assert!(a.axis(0).unwrap().air_in > 0.0);
}

#[test]
fn f32_and_f64_open_loop_runs_agree_within_ten_micrometres() {
    let mut r64 = Rig::<f64, 2>::paper_like();
    let mut r32 = Rig::<f32, 2>::paper_like();
    let mut worst: f64 = 0.0;
    let mut span: f64 = 0.0;
    for k in 0..1000 {
        let u = open_loop_command(k as f64 * 1e-3);
        r64.step(&u);
        r32.step(&Vector2::new(u[0] as f32, u[1] as f32));
        for i in 0..2 {
            let x64 = r64.axis(i).unwrap().x;
            worst = worst.max((x64 - r32.axis(i).unwrap().x as f64).abs());
            span = span.max(x64.abs());
        }
    }
    assert!(span > 0.01, "the pistons move ({span} m)");
    assert!(worst < 1e-5, "f32 vs f64: {worst} m");
}

#[test]
fn same_seed_same_noise_other_seed_other_noise() {
    let mut a = Rig::<f64, 2>::paper_like().with_seed(3);
    let mut b = Rig::<f64, 2>::paper_like().with_seed(3);
    let mut c = Rig::<f64, 2>::paper_like().with_seed(4);
    let (ma, mb, mc) = (a.measure(), b.measure(), c.measure());
    assert_eq!(ma, mb);
    assert_ne!(ma, mc);
    // Noise levels as configured (position quantized to 1 um).
    let q = ma.x[0] / 1e-6;
    assert!((q - q.round()).abs() < 1e-6);
}

#[test]
fn invalid_configuration_names_the_field() {
    let mut cfg = RigConfig::<f64, 2>::paper_like();
    cfg.axes[1].mass = -1.0;
    assert_eq!(
        Rig::new(cfg, 0).err(),
        Some(pneu_model::Error::NonPositive("mass"))
    );
    let mut cfg = RigConfig::<f64, 2>::paper_like();
    cfg.ts = 0.0;
    assert_eq!(
        Rig::new(cfg, 0).err(),
        Some(pneu_model::Error::NonPositive("ts"))
    );
    let mut cfg = RigConfig::<f64, 2>::paper_like();
    cfg.axes[0].valve_frequency = f64::NAN;
    assert_eq!(
        Rig::new(cfg, 0).err(),
        Some(pneu_model::Error::NonFinite("valve_frequency"))
    );
}

/// Live truth changes keep the state, refuse invalid sets (naming the
/// field, changing nothing), and change the physics (the continued
/// open-loop run departs from the unchanged rig's).
#[test]
fn axis_truth_changes_live_and_keeps_the_state() {
    let mut rig = run_open_loop(RigConfig::paper_like(), 0.5);
    let before = rig.truth();
    let mut axes = rig.config().axes;
    axes[0].coulomb = 90.0;
    axes[0].stiction = 120.0;
    axes[1].mass = 4.0;
    rig.set_axis_truth(axes).unwrap();
    assert_eq!(rig.truth(), before);
    assert_eq!(rig.config().axes, axes);
    let mut bad = axes;
    bad[1].stiction = 1.0; // below Coulomb friction
    assert_eq!(
        rig.set_axis_truth(bad).err(),
        Some(pneu_model::Error::Inconsistent {
            field: "coulomb",
            bound: "stiction"
        })
    );
    assert_eq!(rig.config().axes, axes);
    // The same run continued with and without the change differs.
    let mut same = run_open_loop(RigConfig::paper_like(), 0.5);
    for k in 0..500 {
        let u = open_loop_command(0.5 + k as f64 * 1e-3);
        rig.step(&u);
        same.step(&u);
    }
    assert!((rig.truth().x - same.truth().x).amax() > 1e-4);
}

/// Coulomb friction above the static friction names both fields, whichever
/// was changed.
#[test]
fn coulomb_above_stiction_names_both_fields() {
    let want = Some(pneu_model::Error::Inconsistent {
        field: "coulomb",
        bound: "stiction",
    });
    let mut rig = Rig::<f64, 2>::paper_like();
    let mut axes = rig.config().axes;
    axes[0].coulomb = 200.0; // only Coulomb changed
    assert_eq!(rig.set_axis_truth(axes).err(), want);
    let mut cfg = RigConfig::<f64, 2>::paper_like();
    cfg.axes[1].stiction = 10.0; // only stiction changed
    assert_eq!(cfg.validate().err(), want);
    let msg = want.map(|e| e.to_string()).unwrap_or_default();
    assert_eq!(msg, "`coulomb` must not exceed `stiction`");
    // The smooth friction has no static friction: no constraint.
    cfg.axes[1].friction = pneu_model::FrictionModel::Smooth;
    assert_eq!(cfg.validate(), Ok(()));
}

/// The supply pressure changes live: the state is kept, the measured supply
/// follows, the physics change; invalid values are refused naming
/// `supply_pressure` and change nothing.
#[test]
fn supply_pressure_changes_live_and_keeps_the_state() {
    let mut rig = run_open_loop(RigConfig::paper_like(), 0.5);
    let before = rig.truth();
    let steps = rig.steps();
    rig.set_supply_pressure(5e5).unwrap();
    assert_eq!(rig.config().model.supply_pressure, 5e5);
    assert_eq!(rig.steps(), steps);
    let after = rig.truth();
    assert_eq!(
        (after.x, after.pa, after.pb),
        (before.x, before.pa, before.pb)
    );
    assert_eq!(after.p_supply, 5e5);
    for bad in [f64::NAN, -1.0, 0.0, 1e5, 0.5e5, f64::INFINITY] {
        let e = rig.set_supply_pressure(bad).err();
        let named = matches!(
            e,
            Some(
                pneu_model::Error::NonFinite("supply_pressure")
                    | pneu_model::Error::NonPositive("supply_pressure")
                    | pneu_model::Error::OutOfRange("supply_pressure")
            )
        );
        assert!(named, "{bad}: {e:?}");
        assert_eq!(rig.config().model.supply_pressure, 5e5);
    }
    // The same run continued at the nominal supply differs (less force at
    // 5 bar).
    let mut same = run_open_loop(RigConfig::paper_like(), 0.5);
    for k in 0..300 {
        let u = open_loop_command(0.5 + k as f64 * 1e-3);
        rig.step(&u);
        same.step(&u);
    }
    assert!((rig.truth().pa - same.truth().pa).amax() > 1e3);
    // Reset keeps the changed supply (it is part of the configuration).
    rig.reset();
    assert_eq!(rig.config().model.supply_pressure, 5e5);
}

fn assert_distinct_axes<const N: usize>() {
    let cfg = RigConfig::<f64, N>::paper_like();
    for i in 0..N {
        for j in 0..i {
            let (a, b) = (&cfg.axes[i], &cfg.axes[j]);
            let differ = [
                (a.mass, b.mass),
                (a.viscous, b.viscous),
                (a.coulomb, b.coulomb),
                (a.stiction, b.stiction),
                (a.valve_gain, b.valve_gain),
            ]
            .iter()
            .all(|(x, y)| x != y);
            assert!(differ, "N = {N}: axes {j} and {i} share a value");
        }
    }
    assert!(cfg.validate().is_ok());
    assert!(Rig::new(cfg, 1).is_ok());
}

/// Every axis of a 3- and a 4-axis paper-like rig is its own cylinder and
/// valve (mass, friction, valve gain all different), within the two paper
/// axes' spread; axes 1 and 2 are docs/model.md §2.7's whatever N is; beyond four
/// axes the table repeats.
#[test]
fn paper_like_axes_are_distinct_up_to_four() {
    assert_distinct_axes::<2>();
    assert_distinct_axes::<3>();
    assert_distinct_axes::<4>();
    let two = RigConfig::<f64, 2>::paper_like();
    let four = RigConfig::<f64, 4>::paper_like();
    assert_eq!(four.axes[..2], two.axes[..]);
    assert_eq!(two.axes[0].mass, 2.6 * 1.03);
    assert_eq!(two.axes[1].coulomb, 75.0);
    let (lo, hi) = (&two.axes[0], &two.axes[1]);
    let inside = |v: f64, a: f64, b: f64| v >= a.min(b) && v <= a.max(b);
    for a in &four.axes[2..] {
        assert!(inside(a.mass, lo.mass, hi.mass));
        assert!(inside(a.viscous, lo.viscous, hi.viscous));
        assert!(inside(a.coulomb, lo.coulomb, hi.coulomb));
        assert!(inside(a.stiction, lo.stiction, hi.stiction));
        assert!(inside(a.valve_gain, lo.valve_gain, hi.valve_gain));
        assert!(a.stiction >= a.coulomb);
    }
    let six = RigConfig::<f64, 6>::paper_like();
    assert_eq!(six.axes[4], six.axes[0]);
    assert_eq!(six.axes[5], six.axes[1]);
}

/// Found while trying it: the `ideal` preset's smooth friction
/// `A_f S_f(v)` has the slope `A_f (2/pi) 1000` N s/m at rest; with the
/// 0.2 ms sub-step that gave h*lambda ~ 3.9, beyond RK4's real-axis
/// stability bound 2.78, and the velocity chattered near zero. The
/// convergence check must cover that slope, not only the laminar flow
/// branch: the stiffness bound, and halving the sub-step on a run that
/// crosses zero velocity slowly (a centred valve, a piston creeping to rest).
///
/// Since issue 19 the default integrator is the W-method, which carries
/// that slope in its matrix (tests/integrator.rs); this test keeps the
/// RK4 option's bound at 0.1 ms.
#[test]
fn the_ideal_rigs_friction_slope_is_inside_rk4s_stability_and_converges_near_rest() {
    let mut cfg = RigConfig::<f64, 2>::ideal();
    cfg.integrator = pneu_model::rig::Integrator::Rk4;
    cfg.max_substep = 1e-4;
    for a in cfg.axes.iter() {
        let slope = a.coulomb * 2.0 / std::f64::consts::PI
            * pneu_model::friction::SMOOTH_SIGN_SLOPE
            + a.viscous;
        let h = cfg.ts / cfg.substeps() as f64;
        let h_lambda = h * slope / a.mass;
        assert!(h_lambda < 2.78 * 0.75, "h*lambda = {h_lambda}");
    }
    // Near rest: a small push, then the centred valve; the piston decelerates
    // through the friction slope's steep part.
    let run = |max_substep: f64| {
        let mut c = cfg;
        c.max_substep = max_substep;
        let mut rig = Rig::new(c, 1).unwrap();
        let mut vmax_late = 0.0f64;
        for k in 0..1500 {
            let u = if k < 100 { 5.6 } else { 5.0 };
            rig.step(&Vector2::new(u, 10.0 - u));
            if k > 1000 {
                vmax_late = vmax_late.max(rig.axis(0).unwrap().xdot.abs());
            }
        }
        (rig.axis(0).unwrap().x, vmax_late)
    };
    let (x1, v1) = run(cfg.max_substep);
    let (x2, v2) = run(cfg.max_substep / 2.0);
    assert!((x1 - x2).abs() < 1e-6, "x {x1} vs {x2}");
    assert!((v1 - v2).abs() < 1e-4, "late |v| {v1} vs {v2}: chatter");
}
