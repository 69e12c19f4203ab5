//! Seed spread of the sine-0.5 peaks for two friction models.
use pneu::runner::{run, ControllerKind, RunOptions};
use pneu::scenario::Scenario;
use pneu_model::{FrictionModel, RigConfig};
use rayon::prelude::*;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args
        .get(1)
        .map(|s| s.as_str())
        .unwrap_or("sine-0.5")
        .to_string();
    for (label, fm, sub) in [
        ("stick-slip 0.2ms", FrictionModel::Stribeck, 2e-4),
        ("stick-slip 50us", FrictionModel::Stribeck, 5e-5),
        ("tanh 5us", FrictionModel::StribeckTanh, 5e-6),
    ] {
        let out: Vec<String> = (1..=6u64)
            .into_par_iter()
            .map(|seed| {
                let mut cfg = RigConfig::<f64, 2>::paper_like();
                for a in cfg.axes.iter_mut() {
                    a.friction = fm;
                }
                cfg.max_substep = sub;
                let mut o =
                    RunOptions::new(Scenario::preset(&name).unwrap(), ControllerKind::Diarc);
                o.rig = pneu::runner::RigSpec::Two(Box::new(cfg), "custom".into());
                o.seed = seed;
                let m = run(&o).metrics.unwrap();
                format!(
                    "[{:.2}/{:.2} {:.2}/{:.2} s{:.2}/{:.2}]",
                    m.l2_e[0], m.l2_e[1], m.max_e[0], m.max_e[1], m.l2_sigma, m.max_sigma
                )
            })
            .collect();
        println!("{name} {label:<18} {}", out.join(" "));
    }
}
