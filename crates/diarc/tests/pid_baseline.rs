//! The conventional baseline (SPEC 6 (b)) on the same rig and references,
//! behind the same trait. Run with `--nocapture` for the numbers; the tuning
//! is documented in `diarc::pid`.

mod common;
use common::*;
use diarc::trajectory::{MultiSine, Sine, SmoothSteps};
use diarc::{Controller, DiarcConfig, Pid, PidConfig, SyncController};
use pneu_model::Rig;

fn boxed(c: impl SyncController<f64, 2> + 'static) -> Box<dyn SyncController<f64, 2>> {
    Box::new(c)
}

#[test]
fn pid_baseline_on_paper_like() {
    let pid = PidConfig::<f64, 2>::tuned();
    let mut rig = Rig::<f64, 2>::paper_like();
    let mut c = Pid::new(pid).unwrap();
    let m = run(&mut rig, &mut c, &Sine::spec_025(), 20.0, 2.0);
    println!("PID paper_like sine-0.25 (2..20 s): {m}");
    assert!(m.finite);
    assert!(m.l2_e[0] < 5e-4 && m.l2_e[1] < 5e-4, "{m}");
    assert!(m.l2_sigma < 5e-4, "{m}");
    for (name, tr, dur) in [
        ("sine-0.5", 0, 20.0),
        ("smooth-step", 1, 20.0),
        ("multisine", 2, 24.0),
    ] {
        let mut rig = Rig::<f64, 2>::paper_like();
        let mut c = Pid::new(pid).unwrap();
        let m = match tr {
            0 => run(&mut rig, &mut c, &Sine::spec_05(), dur, 2.0),
            1 => run(&mut rig, &mut c, &SmoothSteps::spec(), dur, 2.0),
            _ => run(&mut rig, &mut c, &MultiSine::spec(), dur, 2.0),
        };
        println!("PID paper_like {name}: {m}");
        assert!(m.finite && m.l2_e[0] < 2e-3 && m.l2_e[1] < 2e-3, "{m}");
    }
    let mut rig = Rig::<f64, 2>::paper_like();
    let mut c = Pid::new(pid.uncoupled()).unwrap();
    let m = run(&mut rig, &mut c, &Sine::spec_025(), 20.0, 2.0);
    println!("PID without the cross-coupled PI, paper_like sine-0.25: {m}");
    let mut rig = Rig::<f64, 2>::harsh();
    let mut c = Pid::new(pid).unwrap();
    let m = run(&mut rig, &mut c, &Sine::spec_025(), 20.0, 2.0);
    println!("PID harsh sine-0.25: {m}");
    assert!(m.finite && m.l2_e[0] < 1e-3 && m.l2_e[1] < 1e-3, "{m}");
}

#[test]
fn both_controllers_behind_one_trait() {
    let ctrls = [
        boxed(Controller::new(DiarcConfig::<f64, 2>::paper()).unwrap()),
        boxed(Pid::new(PidConfig::<f64, 2>::tuned()).unwrap()),
    ];
    for mut c in ctrls {
        let mut rig = Rig::<f64, 2>::ideal();
        let a = run(&mut rig, &mut *c, &Sine::spec_025(), 6.0, 2.0);
        c.reset();
        let mut rig = Rig::<f64, 2>::ideal();
        let b = run(&mut rig, &mut *c, &Sine::spec_025(), 6.0, 2.0);
        assert_eq!(a.l2_e, b.l2_e, "reset must restore the initial state");
        assert!(a.l2_e[0] < 5e-4);
    }
}

/// The grid behind `PidConfig::tuned()` (step 2 of the tuning in
/// `diarc::pid`), for re-tuning: `cargo test -p diarc --test pid_baseline
/// -- --ignored --nocapture`.
#[test]
#[ignore]
fn pid_tuning_grid() {
    use nalgebra::Vector2;
    let mut res = vec![];
    for kp in [400.0, 800.0, 1500.0, 2000.0, 3000.0] {
        for kd in [16.0, 32.0, 40.0, 48.0, 64.0] {
            for ki in [40000.0, 120000.0, 320000.0] {
                for kpl in [0.0, 1e-5, 2e-5, 4e-5] {
                    let mut cfg = PidConfig::<f64, 2>::tuned().uncoupled();
                    cfg.kp = Vector2::repeat(kp);
                    cfg.kd = Vector2::repeat(kd);
                    cfg.ki = Vector2::repeat(ki);
                    cfg.kpl = Vector2::repeat(kpl);
                    let mut score = 0.0f64;
                    let mut text = String::new();
                    for mut rig in [Rig::<f64, 2>::paper_like(), Rig::<f64, 2>::harsh()] {
                        let mut c = Pid::new(cfg).unwrap();
                        let m = run(&mut rig, &mut c, &Sine::spec_025(), 10.0, 2.0);
                        score = score.max(m.l2_e[0]).max(m.l2_e[1]);
                        text += &format!(" | {m}");
                    }
                    res.push((score, kp, kd, ki, kpl, text));
                }
            }
        }
    }
    res.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
    for r in res.iter().take(20) {
        println!("kp {} kd {} ki {} kpl {:e}{}", r.1, r.2, r.3, r.4, r.5);
    }
}
