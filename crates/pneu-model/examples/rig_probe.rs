//! Probe: integration accuracy and cost of the rig at several sub-steps.
use nalgebra::Vector2;
use pneu_model::{Rig, RigConfig};
fn main() {
    let bang = std::env::args().any(|a| a == "bang");
    let cmd = |t: f64| {
        if bang {
            // bang-bang around a slow sine: duty cycle follows the sine (what the paper gains do)
            let k = (t * 1000.0).round() as u64;
            let h = (k.wrapping_mul(2654435761) % 1000) as f64 / 1000.0;
            let duty = 0.5 + 0.3 * (2.0 * std::f64::consts::PI * 0.5 * t).sin();
            let v = if h < duty { 10.0 } else { 0.0 };
            Vector2::new(v, 10.0 - v)
        } else {
            Vector2::new(
                5.0 + 1.2 * (2.0 * std::f64::consts::PI * 0.8 * t).sin(),
                5.0 - 1.0 * (2.0 * std::f64::consts::PI * 1.1 * t).sin(),
            )
        }
    };
    let mut reference = None;
    for sub in [2.5e-5, 5e-5, 1e-4, 2e-4, 2.5e-4] {
        let mut cfg = RigConfig::<f64, 2>::paper_like();
        cfg.max_substep = sub;
        let mut rig = Rig::new(cfg, 1).unwrap();
        let t0 = std::time::Instant::now();
        for k in 0..2000 {
            rig.step(&cmd(k as f64 * 1e-3));
        }
        let dt = t0.elapsed();
        let s = (rig.axis(0).unwrap(), rig.axis(1).unwrap());
        if reference.is_none() {
            reference = Some(s);
        }
        let r = reference.unwrap();
        println!(
            "substep {sub:e} x={:.4}/{:.4}: {:.1} us/period  dx {:.3e} {:.3e}  dpa {:.3e} {:.3e}",
            s.0.x,
            s.1.x,
            dt.as_secs_f64() / 2000.0 * 1e6,
            (s.0.x - r.0.x).abs(),
            (s.1.x - r.1.x).abs(),
            (s.0.pa - r.0.pa).abs(),
            (s.1.pb - r.1.pb).abs()
        );
    }
}
