//! The grid behind `PidConfig::tuned()` (step 2 of the tuning in
//! `diarc::pid`), for re-tuning: `cargo run --release -p diarc --example
//! pid_tuning_grid`.

#[path = "../tests/common/mod.rs"]
mod common;
use common::run;
use diarc::trajectory::Sine;
use diarc::{Pid, PidConfig};
use pneu_model::Rig;

fn main() {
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
