//! Closed loops on the simulated rig (docs/model.md §6 metrics over 2..20 s, on the
//! rig's true positions at the sampling instants). Run with `--nocapture`
//! to see the numbers.

mod common;
use common::*;
use diarc::trajectory::{MultiSine, Sine, SmoothSteps};
use diarc::{Controller, DiarcConfig, Reference, SyncController};
use nalgebra::Vector2;
use pneu_model::{Measurement, Rig, RigConfig};

#[test]
fn ideal_rig_tracks_sine_025_below_0_1_mm() {
    let mut rig = Rig::<f64, 2>::ideal();
    let mut c = Controller::new(DiarcConfig::<f64, 2>::paper()).unwrap();
    let m = run(&mut rig, &mut c, &Sine::spec_025(), 20.0, 2.0);
    println!("DIARC ideal sine-0.25 (2..20 s): {m}");
    assert!(m.finite);
    assert!(m.l2_e[0] < 1e-4 && m.l2_e[1] < 1e-4, "{m}");
}

#[test]
fn paper_like_rig_sine_025() {
    let mut rig = Rig::<f64, 2>::paper_like();
    let mut c = Controller::new(DiarcConfig::<f64, 2>::paper()).unwrap();
    let m = run(&mut rig, &mut c, &Sine::spec_025(), 20.0, 2.0);
    println!("DIARC paper_like sine-0.25 (2..20 s): {m}");
    println!(
        "   (independent implementation: L2[e] 0.15/0.16 mm, max|e| 0.68/0.70 mm, L2[sigma] 0.12 mm, max|sigma| 0.82 mm)"
    );
    let th = c.state().theta1();
    println!(
        "   final theta1 {:?} / {:?}",
        th[0].as_slice(),
        th[1].as_slice()
    );
    assert!(m.finite);
    assert!(m.l2_e[0] < 3e-4 && m.l2_e[1] < 3e-4, "{m}");
    assert!(m.max_e[0] < 2.5e-3 && m.max_e[1] < 2.5e-3, "{m}");
    assert!(m.l2_sigma < 3e-4, "{m}");
    let mut rig = Rig::<f64, 2>::paper_like();
    let mut c = Controller::new(DiarcConfig::<f64, 2>::paper().uncoupled()).unwrap();
    let m = run(&mut rig, &mut c, &Sine::spec_025(), 20.0, 2.0);
    println!("DIARC uncoupled (beta = 0, K_sigma = 0) paper_like sine-0.25: {m}");
}

#[test]
fn paper_like_rig_other_scenarios_do_not_diverge() {
    let cfg = DiarcConfig::<f64, 2>::paper();
    let mut rig = Rig::<f64, 2>::paper_like();
    let m = run(
        &mut rig,
        &mut Controller::new(cfg).unwrap(),
        &Sine::spec_05(),
        20.0,
        2.0,
    );
    println!("DIARC paper_like sine-0.5 (2..20 s): {m}");
    assert!(m.finite && m.l2_e[0] < 1e-3 && m.l2_e[1] < 1e-3, "{m}");
    let mut rig = Rig::<f64, 2>::paper_like();
    let m = run(
        &mut rig,
        &mut Controller::new(cfg).unwrap(),
        &SmoothSteps::spec(),
        20.0,
        2.0,
    );
    println!("DIARC paper_like smooth-step (2..20 s): {m}");
    assert!(m.finite && m.l2_e[0] < 2e-3 && m.l2_e[1] < 2e-3, "{m}");
    // For orientation only (docs/model.md §7: the paper's gains limit-cycle at 100 Hz).
    let mut rig = Rig::<f64, 2>::harsh();
    let m = run(
        &mut rig,
        &mut Controller::new(cfg).unwrap(),
        &Sine::spec_025(),
        20.0,
        2.0,
    );
    println!("DIARC harsh sine-0.25 (2..20 s): {m}");
    assert!(m.finite);
    let mut rig = Rig::<f64, 2>::paper_like();
    let m = run(
        &mut rig,
        &mut Controller::new(cfg).unwrap(),
        &MultiSine::spec(),
        24.0,
        2.0,
    );
    println!("DIARC paper_like multisine (2..24 s): {m}");
    assert!(m.finite && m.l2_e[0] < 1e-3 && m.l2_e[1] < 1e-3, "{m}");
}

/// The f32 controller driving the f64 rig (measurements rounded to f32,
/// commands widened back), so only the controller's precision differs.
struct F32Controller(Controller<f32, 2>);

impl SyncController<f64, 2> for F32Controller {
    fn step(&mut self, m: &Measurement<f64, 2>, r: &Reference<f64>) -> Vector2<f64> {
        let m32 = Measurement::<f32, 2> {
            x: m.x.cast(),
            xdot: m.xdot.cast(),
            pa: m.pa.cast(),
            pb: m.pb.cast(),
            p_supply: m.p_supply as f32,
        };
        let r32 = Reference {
            x: r.x as f32,
            xdot: r.xdot as f32,
            xddot: r.xddot as f32,
            xdddot: r.xdddot as f32,
        };
        self.0.step(&m32, &r32).cast()
    }
    fn reset(&mut self) {
        self.0.reset();
    }
}

#[test]
fn f32_matches_f64_on_the_ideal_rig() {
    let mut rig64 = Rig::<f64, 2>::ideal();
    let mut c64 = Controller::new(DiarcConfig::<f64, 2>::paper()).unwrap();
    let m64 = run(&mut rig64, &mut c64, &Sine::spec_025(), 20.0, 2.0);
    let mut rig = Rig::<f64, 2>::ideal();
    let mut c32 = F32Controller(Controller::new(DiarcConfig::<f32, 2>::paper()).unwrap());
    let m32 = run(&mut rig, &mut c32, &Sine::spec_025(), 20.0, 2.0);
    // Everything in f32, rig included.
    let mut rig32 = Rig::<f32, 2>::ideal();
    let mut c = Controller::new(DiarcConfig::<f32, 2>::paper()).unwrap();
    let all32 = run(&mut rig32, &mut c, &Sine::<f32>::spec_025(), 20.0, 2.0);
    println!("DIARC ideal sine-0.25, f64 controller: {m64}");
    println!("DIARC ideal sine-0.25, f32 controller: {m32}");
    println!("DIARC ideal sine-0.25, f32 rig + f32 controller: {all32}");
    assert!(m32.finite && all32.finite);
    for i in 0..2 {
        let (a, b) = (m64.l2_e[i], m32.l2_e[i]);
        assert!((a - b).abs() < 0.25 * a, "axis {i}: f64 {a:e} vs f32 {b:e}");
        assert!(all32.l2_e[i] < 1e-4, "{all32}");
    }
}

#[test]
fn faster_sample_period_works() {
    let ts = 5e-4;
    let mut cfg = RigConfig::<f64, 2>::ideal();
    cfg.ts = ts;
    let mut rig = Rig::new(cfg, 0).unwrap();
    let mut c = Controller::new(DiarcConfig::<f64, 2>::paper().with_ts(ts)).unwrap();
    let m = run(&mut rig, &mut c, &Sine::spec_025(), 20.0, 2.0);
    println!("DIARC ideal sine-0.25 at Ts = 0.5 ms: {m}");
    assert!(m.finite && m.l2_e[0] < 1e-4 && m.l2_e[1] < 1e-4, "{m}");
}
