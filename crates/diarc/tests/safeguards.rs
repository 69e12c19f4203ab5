//! The safeguards (measurement validation, anti-windup, Z bound) do not
//! change normal periods at all: on the paper-like and the harsh rig the
//! five paper scenarios give bit-identical commands with
//! `DiarcConfig::paper()` and with `paper().without_safeguards()` (the
//! paper's controller: finiteness checks only, no anti-windup).

use diarc::trajectory::{MultiSine, Sine, SmoothSteps, Trajectory};
use diarc::{Controller, DiarcConfig, Reference};
use nalgebra::Vector2;
use pneu_model::Rig;

fn scenario(name: &str, t: f64) -> (Reference<f64>, f64) {
    match name {
        "sine-0.25" => (Sine::spec_025().at(t), 0.0),
        "sine-0.5" => (Sine::spec_05().at(t), 0.0),
        "smooth-step" => (SmoothSteps::spec().at(t), 0.0),
        "multisine" => (MultiSine::spec().at(t), 0.0),
        _ => (
            Sine::new(0.125, 0.5).at(t),
            if (7.5..12.5).contains(&t) { 100.0 } else { 0.0 },
        ),
    }
}

#[test]
fn safeguards_leave_normal_periods_unchanged() {
    let names = [
        "sine-0.25",
        "sine-0.5",
        "smooth-step",
        "multisine",
        "disturbance",
    ];
    for harsh in [false, true] {
        for name in names {
            let rig = || {
                if harsh {
                    Rig::<f64, 2>::harsh()
                } else {
                    Rig::<f64, 2>::paper_like()
                }
                .with_seed(1)
            };
            let (mut ra, mut rb) = (rig(), rig());
            let mut a = Controller::new(DiarcConfig::<f64, 2>::paper()).unwrap();
            let mut b =
                Controller::new(DiarcConfig::<f64, 2>::paper().without_safeguards()).unwrap();
            let steps = if name == "multisine" { 24_000 } else { 20_000 };
            let mut max_z = 0.0f64;
            for k in 0..steps {
                let (r, load) = scenario(name, k as f64 * 1e-3);
                ra.set_load_force(Vector2::new(load, 0.0));
                rb.set_load_force(Vector2::new(load, 0.0));
                let oa = a.update(&ra.measure(), &r);
                let ob = b.update(&rb.measure(), &r);
                assert_eq!(oa.diagnostics.fault, None, "{name} period {k}");
                assert!(!oa.diagnostics.anti_windup.any(), "{name} period {k}");
                assert_eq!(
                    [oa.u[0].to_bits(), oa.u[1].to_bits()],
                    [ob.u[0].to_bits(), ob.u[1].to_bits()],
                    "{name} (harsh: {harsh}) period {k}"
                );
                max_z = max_z.max(a.state().integral().amax());
                ra.step(&oa.u);
                rb.step(&ob.u);
            }
            println!(
                "{name:12} {}: {steps} periods bit-identical, max|Z| {max_z:.2e} m s (bound {:.0e})",
                if harsh { "harsh     " } else { "paper-like" },
                DiarcConfig::<f64, 2>::paper().anti_windup.z_max[0]
            );
        }
    }
}
