//! The synchronization supervisor (hold, hysteresis, smooth release) and
//! the anti-windup of Z, dc1 and dc2, on synthetic data.

use diarc::trajectory::{MultiSine, SmoothSteps, Trajectory};
use diarc::{Controller, DiarcConfig, Reference, SupervisorConfig, SupervisorMode, SyncSupervisor};
use nalgebra::Vector2;
use pneu_model::Measurement;

const H: f64 = 1e-3;

fn sig(mm: f64) -> Vector2<f64> {
    Vector2::new(mm * 1e-3, -mm * 1e-3)
}

fn at_rest_at(r: &Reference<f64>, x: f64) -> bool {
    r.x == x && r.xdot == 0.0 && r.xddot == 0.0 && r.xdddot == 0.0
}

#[test]
fn running_passes_the_trajectory_through_bit_for_bit() {
    let traj = MultiSine::<f64>::spec();
    let mut s = SyncSupervisor::new(SupervisorConfig::paper()).unwrap();
    for k in 0..5000 {
        let t = k as f64 * H;
        let r = s.reference(&traj, t, &sig(1.9));
        assert_eq!(r, traj.at(t));
        assert_eq!(s.status().mode, SupervisorMode::Running);
        assert_eq!(s.status().time, t);
    }
    assert_eq!(s.status().holds, 0);
}

#[test]
fn holds_in_the_first_period_over_the_bound_with_hysteresis_and_releases_smoothly() {
    let traj = SmoothSteps::<f64>::spec();
    let cfg = SupervisorConfig::paper();
    let mut s = SyncSupervisor::new(cfg).unwrap();
    let t_at = |k: usize| k as f64 * H;
    // Running at full speed until k = 2900 (reference at 0.3 m/s).
    for k in 0..2900 {
        s.reference(&traj, t_at(k), &sig(2.0)); // exactly the bound: no hold
    }
    assert_eq!(s.mode(), SupervisorMode::Running);
    // First period over 2 mm: held at once, at rest at x_d(t).
    let r = s.reference(&traj, t_at(2900), &sig(2.001));
    let x_h = traj.at(t_at(2900)).x;
    assert!((traj.at(t_at(2900)).xdot + 0.3).abs() < 1e-12);
    assert_eq!(s.mode(), SupervisorMode::Held);
    assert!(at_rest_at(&r, x_h));
    assert_eq!(s.status().holds, 1);
    // Hysteresis: stays held while |sigma| >= 0.5 mm, whatever the time.
    for k in 2901..3400 {
        let mm = 0.5 + 1.5 * ((k as f64) * 0.01).sin().abs();
        let r = s.reference(&traj, t_at(k), &sig(mm));
        assert!(at_rest_at(&r, x_h), "period {k}");
        assert_eq!(s.status().time, t_at(2900));
    }
    // Below 0.5 mm: the release starts (position, velocity and
    // acceleration still those of the held point in that period; the jerk
    // steps, as at the start of any paper smooth move) and the time rate
    // ramps up over 0.2 s.
    let k_rel = 3400;
    let mut refs = Vec::new();
    for k in k_rel..k_rel + 400 {
        refs.push(s.reference(&traj, t_at(k), &sig(0.1)));
        if k == k_rel {
            assert_eq!(s.mode(), SupervisorMode::Releasing);
            let r0 = refs[0];
            assert!(r0.x == x_h && r0.xdot == 0.0 && r0.xddot == 0.0);
        }
    }
    // Continuity and consistent derivatives by central differences (the
    // jerk steps at both ends of the ramp, by up to w^2/2 v = 37 m/s^3, so
    // there the acceleration's difference is off by up to h * 37 / 4).
    for k in 1..refs.len() - 1 {
        let (a, b, c) = (refs[k - 1], refs[k], refs[k + 1]);
        let d = |p: f64, q: f64| (q - p) / (2.0 * H);
        assert!((d(a.x, c.x) - b.xdot).abs() < 1e-5, "v at {k}");
        assert!((d(a.xdot, c.xdot) - b.xddot).abs() < 0.01, "a at {k}");
        if (2..199).contains(&k) {
            assert!((d(a.xddot, c.xddot) - b.xdddot).abs() < 0.1, "j at {k}");
        }
    }
    // After the ramp: running with the accumulated offset (the hold time
    // plus half the ramp), the trajectory's own values.
    let k_end = k_rel + 399;
    assert_eq!(s.mode(), SupervisorMode::Running);
    let offset = (k_rel - 2900) as f64 * H + cfg.release_ramp / 2.0;
    let tau = s.status().time;
    assert!((tau - (t_at(k_end) - offset)).abs() < 1e-12);
    assert_eq!(refs[399], traj.at(tau));
}

#[test]
fn a_hold_during_the_release_holds_where_the_ramp_is() {
    let traj = SmoothSteps::<f64>::spec();
    let mut s = SyncSupervisor::new(SupervisorConfig::paper()).unwrap();
    for k in 0..2900 {
        s.reference(&traj, k as f64 * H, &sig(0.0));
    }
    s.reference(&traj, 2.9, &sig(3.0));
    s.reference(&traj, 2.901, &sig(0.1));
    let mut last = Reference::hold(0.0);
    for k in 2..100 {
        last = s.reference(&traj, 2.9 + k as f64 * H, &sig(0.1));
    }
    assert_eq!(s.mode(), SupervisorMode::Releasing);
    let tau = s.status().time;
    let r = s.reference(&traj, 3.0, &sig(2.5));
    assert_eq!(s.mode(), SupervisorMode::Held);
    assert!(at_rest_at(&r, traj.at(s.status().time).x));
    assert!(s.status().time >= tau);
    assert!((r.x - last.x).abs() < 1e-3);
    assert_eq!(s.status().holds, 2);
}

#[test]
fn no_ramp_resumes_at_full_rate_disabled_never_holds() {
    let traj = MultiSine::<f64>::spec();
    let cfg = SupervisorConfig {
        release_ramp: 0.0,
        ..SupervisorConfig::paper()
    };
    let mut s = SyncSupervisor::new(cfg).unwrap();
    s.reference(&traj, 1.0, &sig(5.0));
    s.reference(&traj, 1.2, &sig(1.0));
    let r = s.reference(&traj, 1.3, &sig(0.2));
    assert_eq!(s.mode(), SupervisorMode::Running);
    assert!((s.status().time - 1.0).abs() < 1e-12);
    assert_eq!(r, traj.at(s.status().time));
    // Unknown sigma (NaN) holds an enabled supervisor ...
    s.reference(&traj, 1.4, &Vector2::new(f64::NAN, 0.0));
    assert_eq!(s.mode(), SupervisorMode::Held);
    // ... never a disabled one.
    let mut off = SyncSupervisor::new(SupervisorConfig::disabled()).unwrap();
    for k in 0..100 {
        let t = k as f64 * 0.01;
        assert_eq!(off.reference(&traj, t, &sig(50.0)), traj.at(t));
        assert_eq!(off.hold_reference(&traj, t), traj.at(t));
    }
    assert!(SyncSupervisor::new(SupervisorConfig {
        hold_above: -1.0,
        ..SupervisorConfig::<f64>::paper()
    })
    .is_err());
}

fn still(x1: f64, x2: f64) -> Measurement<f64, 2> {
    Measurement {
        x: Vector2::new(x1, x2),
        xdot: Vector2::zeros(),
        pa: Vector2::new(4.0e5, 4.0e5),
        pb: Vector2::new(4.0e5, 4.0e5),
        p_supply: 7e5,
    }
}

#[test]
fn update_tracking_holds_on_measured_sigma_and_on_faults() {
    let traj = SmoothSteps::<f64>::spec();
    let mut c = Controller::<f64, 2>::paper().unwrap();
    // Axes 3 mm apart: held in the very first period.
    let o = c.update_tracking(&still(0.0, -3e-3), &traj, 0.5);
    assert_eq!(o.supervisor.mode, SupervisorMode::Held);
    assert!(at_rest_at(&o.reference, traj.at(0.5).x));
    assert!((o.diagnostics.sigma[0] - 3e-3).abs() < 1e-15);
    // Together again: released.
    let o = c.update_tracking(&still(0.0, 0.0), &traj, 0.501);
    assert_eq!(o.supervisor.mode, SupervisorMode::Releasing);
    // A fault period holds the supervised time too.
    let mut m = still(0.0, 0.0);
    m.pa[1] = f64::NAN;
    let o = c.update_tracking(&m, &traj, 0.6);
    assert_eq!(o.supervisor.mode, SupervisorMode::Held);
    assert_eq!(o.u, Vector2::repeat(5.0));
    // With the supervisor disabled, update_tracking is update(traj.at(t)).
    let mut cfg = DiarcConfig::<f64, 2>::paper();
    cfg.supervisor.enabled = false;
    let (mut a, mut b) = (Controller::new(cfg).unwrap(), Controller::new(cfg).unwrap());
    for k in 0..500 {
        let t = k as f64 * H;
        let m = still(1e-3 * (k % 7) as f64, -2e-3);
        assert_eq!(
            a.update_tracking(&m, &traj, t).u,
            b.update(&m, &traj.at(t)).u
        );
    }
}

#[test]
fn anti_windup_freezes_z_for_a_blocked_axis_and_lets_it_unwind() {
    // Axis 2 stands 4 mm behind a held reference and does not move (a
    // blocked piston); axis 1 is on the reference.
    let r = Reference::hold(0.0);
    let run = |cfg: DiarcConfig<f64, 2>, n: usize, x: [f64; 3], c: &mut Controller<f64, 2>| {
        let mut stalled = 0;
        for _ in 0..n {
            let mut m = still(x[0], x[1]);
            m.xdot[0] = x[2];
            // Cylinder 2 pushes towards +x with 4e5 Pa (196 N) and does
            // not move.
            m.pa[1] = 6e5;
            m.pb[1] = 2e5;
            let o = c.update(&m, &r);
            let s = c.state();
            assert!(s
                .dc1()
                .iter()
                .zip(cfg.dc1_max.iter())
                .all(|(d, m)| d.abs() <= *m));
            assert!(s
                .dc2()
                .iter()
                .zip(cfg.dc2_max.iter())
                .all(|(d, m)| d.abs() <= *m));
            stalled += o.diagnostics.anti_windup.any() as usize;
        }
        stalled
    };
    let cfg = DiarcConfig::<f64, 2>::paper();
    let mut on = Controller::new(cfg).unwrap();
    let stalled = run(cfg, 1000, [0.0, -4e-3, 0.0], &mut on);
    let z_on = on.state().integral()[0];
    let mut off_cfg = cfg;
    off_cfg.anti_windup.enabled = false;
    let mut off = Controller::new(off_cfg).unwrap();
    run(off_cfg, 1000, [0.0, -4e-3, 0.0], &mut off);
    let z_off = off.state().integral()[0];
    // Stalled from the 100th still period on; Z integrated sigma = 4 mm
    // only in the 99 periods before (4e-6 m s per period).
    assert_eq!(stalled, 901);
    assert!((z_on - 99.0 * 4e-6).abs() < 1e-9, "{z_on}");
    assert!((z_off - 1000.0 * 4e-6).abs() < 1e-9, "{z_off}");
    // The other direction still integrates: with axis 1 (moving) past the
    // blocked axis 2, sigma = -2 mm reduces |E_2| and Z unwinds.
    run(cfg, 50, [-6e-3, -4e-3, 0.01], &mut on);
    assert!((on.state().integral()[0] - (z_on - 50.0 * 2e-6)).abs() < 1e-9);
    // |Z| <= z_max whatever happens (stall detection effectively off).
    let mut clamp_cfg = cfg;
    clamp_cfg.anti_windup.stall_periods = u32::MAX;
    let mut cl = Controller::new(clamp_cfg).unwrap();
    run(clamp_cfg, 6000, [0.0, -4e-3, 0.0], &mut cl);
    assert_eq!(cl.state().integral()[0], clamp_cfg.anti_windup.z_max[0]);
}

#[test]
fn stall_criterion_spares_an_axis_held_by_static_friction() {
    let cfg = diarc::AntiWindup::<f64, 2>::paper();
    let mut mon = diarc::antiwindup::StallMonitor::<2>::new();
    let still = Vector2::new(1e-3, -2e-3);
    for _ in 0..99 {
        mon.observe(&still, cfg.stall_velocity);
    }
    // Both axes still for 99 periods, E = -4 mm / +3 mm (demanding +x / -x).
    let e = Vector2::new(-4e-3, 3e-3);
    let push = Vector2::new(196.0, -160.0);
    assert_eq!(mon.stalled(&cfg, &still, &e, &push), [0, 0]);
    mon.observe(&still, cfg.stall_velocity);
    assert_eq!(mon.stalled(&cfg, &still, &e, &push), [1, -1]);
    // Pushing less than the breakaway friction could hold (74 N), or the
    // other way, or with a small E: not stalled, the integral goes on.
    assert_eq!(
        mon.stalled(&cfg, &still, &e, &Vector2::new(74.0, -120.0)),
        [0, 0]
    );
    assert_eq!(
        mon.stalled(&cfg, &still, &e, &Vector2::new(-196.0, 160.0)),
        [0, 0]
    );
    assert_eq!(
        mon.stalled(&cfg, &still, &Vector2::new(-0.5e-3, 0.5e-3), &push),
        [0, 0]
    );
    // Moving: never stalled.
    assert_eq!(
        mon.stalled(&cfg, &Vector2::new(0.01, 0.0), &e, &push),
        [0, -1]
    );
    // A command at one limit for 100 periods stalls a still axis whatever
    // its force.
    let mut sat = diarc::antiwindup::StallMonitor::<2>::new();
    for _ in 0..100 {
        sat.record(&Vector2::new(10.0, 5.0), 0.0, 10.0);
    }
    assert_eq!(sat.stalled(&cfg, &still, &e, &Vector2::zeros()), [1, 0]);
    let off = diarc::AntiWindup::<f64, 2>::disabled();
    assert_eq!(sat.stalled(&off, &still, &e, &Vector2::zeros()), [0, 0]);
}

#[test]
fn a_resting_trajectory_is_not_held_by_sigma_only_by_faults() {
    let traj = SmoothSteps::<f64>::spec();
    let mut s = SyncSupervisor::new(SupervisorConfig::paper()).unwrap();
    // t = 1.0 .. 1.5 s: the first dwell at +0.1 m (the reference at rest).
    for k in 1000..1500 {
        let t = k as f64 * H;
        assert_eq!(s.reference(&traj, t, &sig(5.0)), traj.at(t));
        assert_eq!(s.mode(), SupervisorMode::Running);
    }
    // A fault period holds the time even there ...
    s.hold_reference(&traj, 1.5);
    assert_eq!(s.mode(), SupervisorMode::Held);
    s.hold_reference(&traj, 1.6);
    assert_eq!(s.status().time, 1.5);
    // ... and the hold ends as soon as sigma is known again, whatever it is.
    s.reference(&traj, 1.601, &sig(1.5));
    assert_eq!(s.mode(), SupervisorMode::Releasing);
    // A move that starts with a large sigma is held in its first period.
    let mut s = SyncSupervisor::new(SupervisorConfig::paper()).unwrap();
    let start = traj.dwell_end(0);
    let mut k = 2000;
    loop {
        let t = k as f64 * H;
        s.reference(&traj, t, &sig(3.0));
        if t > start {
            assert_eq!(s.mode(), SupervisorMode::Held);
            break;
        }
        assert_eq!(s.mode(), SupervisorMode::Running);
        k += 1;
    }
}
