//! Sweep of the fast-compensation bound and rate (issue: beyond the paper).
use diarc::DiarcConfig;
use nalgebra::Vector2;
use pneu::runner::{run, ControllerKind, RunOptions};
use pneu::scenario::Scenario;
use rayon::prelude::*;
fn main() {
    let mut grid = Vec::new();
    for dcm in [10.0, 60.0, 150.0] {
        for g in [150.0, 1500.0, 5000.0, 15000.0] {
            grid.push((dcm, g));
        }
    }
    let out: Vec<String> = grid
        .par_iter()
        .map(|&(dcm, g)| {
            let mut cfg = DiarcConfig::<f64, 2>::paper();
            cfg.dc1_max = Vector2::repeat(dcm);
            cfg.gamma_c1 = Vector2::repeat(g);
            let mut s = String::new();
            for name in [
                "sine-0.25",
                "sine-0.5",
                "multisine",
                "smooth-step",
                "disturbance",
            ] {
                let mut o = RunOptions::new(Scenario::preset(name).unwrap(), ControllerKind::Diarc);
                o.controller = pneu::runner::ControllerSpec::diarc(cfg);
                let r = run(&o);
                match r.metrics {
                    Some(m) => {
                        s += &format!(
                            " | {name} {:.2}/{:.2} {:.2}/{:.2} s{:.2}/{:.2}",
                            m.l2_e[0], m.l2_e[1], m.max_e[0], m.max_e[1], m.l2_sigma, m.max_sigma
                        );
                        if let Some(d) = m.end_of_dwell {
                            s += &format!(" eod {:.3}", d.max_mm);
                        }
                        if let Some(l) = m.load_phase {
                            s += &format!(" load {:.2} rec {:?}", l.l2_sigma_mm, l.recovery_s);
                        }
                    }
                    None => s += &format!(" | {name} {}", r.outcome.describe()),
                }
            }
            format!("dc1M {dcm:>5} gamma_c1 {g:>6}{s}")
        })
        .collect();
    for l in out {
        println!("{l}");
    }
}
