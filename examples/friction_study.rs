//! Study: how the rig's friction model changes the paper controller's
//! results (stick-slip against the specification's (docs/model.md) tanh-smoothed Stribeck curve).
//!
//! `cargo run --release --example friction_study`
use pneu::runner::{run, ControllerKind, RunOptions};
use pneu::scenario::Scenario;
use pneu_model::{FrictionModel, RigConfig};

fn main() {
    let variants: [(&str, FrictionModel, f64); 4] = [
        ("stick-slip, 0.2 ms", FrictionModel::Stribeck, 2e-4),
        ("stick-slip, 25 us", FrictionModel::Stribeck, 2.5e-5),
        (
            "tanh 1e-4, 5 us (converged)",
            FrictionModel::StribeckTanh,
            5e-6,
        ),
        (
            "tanh 1e-4, 0.1 ms (RK4 unstable)",
            FrictionModel::StribeckTanh,
            1e-4,
        ),
    ];
    for name in ["sine-0.25", "sine-0.5", "smooth-step", "disturbance"] {
        for (label, fm, sub) in variants {
            let mut cfg = RigConfig::<f64, 2>::paper_like();
            for a in cfg.axes.iter_mut() {
                a.friction = fm;
            }
            cfg.max_substep = sub;
            let mut o = RunOptions::new(Scenario::preset(name).unwrap(), ControllerKind::Diarc);
            o.rig = pneu::runner::RigSpec::Two(Box::new(cfg), "custom".into());
            let r = run(&o);
            match r.metrics {
                Some(m) => println!(
                    "{name:<12} {label:<34} L2e {:.2}/{:.2} max {:.2}/{:.2} L2s {:.2} maxs {:.2} limit {:.1}% {}",
                    m.l2_e[0], m.l2_e[1], m.max_e[0], m.max_e[1], m.l2_sigma, m.max_sigma,
                    m.valve.at_limit_fraction * 100.0,
                    m.end_of_dwell.map(|d| format!("eod {:.3}", d.max_mm)).or(m.load_phase.map(|l| format!("load L2s {:.2}", l.l2_sigma_mm))).unwrap_or_default()
                ),
                None => println!("{name:<12} {label:<34} {}", r.outcome.describe()),
            }
        }
    }
}
