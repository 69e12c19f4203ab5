//! The conventional baseline (docs/model.md §6 (b)) on the same rig and references,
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
