//! The extended controller (`diarc::extended`) against the paper-faithful
//! DIARC law: the five scenarios on `Rig::paper_like()` for seeds 1..3, then
//! a friction sensitivity table (Coulomb friction 0.5x..2x the paper-like
//! values, static/Coulomb ratio 1.0..1.6).
//!
//! `cargo run --release --example extended_study`
use diarc::extended::{Extended, ExtendedConfig};
use diarc::trajectory::Trajectory;
use diarc::{Controller, DiarcConfig, SyncController};
use nalgebra::Vector2;
use pneu::metrics::{self, Metrics};
use pneu::record::Record;
use pneu::scenario::Scenario;
use pneu_model::{Rig, RigConfig};
use rayon::prelude::*;

/// The closed loop in the order of `pneu::runner::run_loop`: load,
/// reference, measurement, controller, record the truth, rig step.
fn run(
    ctrl: &mut dyn SyncController<f64, 2>,
    sc: &Scenario,
    rig_cfg: RigConfig<f64, 2>,
    seed: u64,
) -> Option<Metrics> {
    let mut rig = Rig::new(rig_cfg, seed).ok()?;
    let ts = rig.config().ts;
    let n = (sc.duration / ts).round() as usize;
    let half = rig.config().model.cylinder.half_stroke();
    let mut rec = Record::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * ts;
        let l = sc.load_at(t);
        rig.set_load_force(Vector2::new(l[0], l[1]));
        let r = sc.reference.at(t);
        let m = rig.measure();
        let u = ctrl.step(&m, &r);
        let truth = rig.truth();
        rec.t.push(t);
        rec.x_d.push(r.x);
        rec.xdot_d.push(r.xdot);
        for i in 0..2 {
            rec.x[i].push(truth.x[i]);
            rec.xdot[i].push(truth.xdot[i]);
            rec.pa[i].push(truth.pa[i]);
            rec.pb[i].push(truth.pb[i]);
            rec.u[i].push(u[i]);
            rec.e[i].push(truth.x[i] - r.x);
            rec.load[i].push(l[i]);
        }
        rec.sigma.push((truth.x[0] - r.x) - (truth.x[1] - r.x));
        rec.air.push(rig.air_consumed());
        let ok = truth
            .x
            .iter()
            .all(|v| v.is_finite() && v.abs() < half - 1e-4)
            && u.iter().all(|v| v.is_finite());
        if !ok {
            return None;
        }
        rig.step(&u);
    }
    Some(metrics::compute(
        &rec,
        metrics::SETTLE,
        sc.load.map(|l| (l.start, l.end)),
    ))
}

#[derive(Copy, Clone, PartialEq)]
enum Kind {
    Paper,
    Extended,
}

impl Kind {
    fn label(self) -> &'static str {
        match self {
            Kind::Paper => "diarc",
            Kind::Extended => "diarc-extended",
        }
    }

    fn run(self, sc: &Scenario, rig: RigConfig<f64, 2>, seed: u64) -> Option<Metrics> {
        match self {
            Kind::Paper => {
                let mut c = Controller::new(DiarcConfig::paper()).ok()?;
                run(&mut c, sc, rig, seed)
            }
            Kind::Extended => {
                let mut c = Extended::new(ExtendedConfig::paper_like()).ok()?;
                run(&mut c, sc, rig, seed)
            }
        }
    }
}

fn scenario_metric(m: &Metrics) -> String {
    let mut s = String::new();
    if let Some(d) = &m.end_of_dwell {
        let per: Vec<String> = d.per_dwell_mm.iter().map(|v| format!("{v:.3}")).collect();
        s += &format!("end-of-dwell max {:.3} ({})", d.max_mm, per.join(" "));
    }
    if let Some(l) = &m.load_phase {
        let rec = |r: Option<f64>| r.map_or("never".to_string(), |v| format!("{v:.2}s"));
        s += &format!(
            "load L2[sig] {:.3}, max {:.2}; stays <0.3 mm after on {} / off {}",
            l.l2_sigma_mm,
            l.max_sigma_mm,
            rec(l.recovery_s[0]),
            rec(l.recovery_s[1])
        );
    }
    s
}

fn main() {
    let names = [
        "sine-0.25",
        "sine-0.5",
        "multisine",
        "smooth-step",
        "disturbance",
    ];
    let kinds = [Kind::Paper, Kind::Extended];
    let mut jobs = Vec::new();
    for n in names {
        for seed in 1..=3u64 {
            for k in kinds {
                jobs.push((n, seed, k));
            }
        }
    }
    let rows: Vec<String> = jobs
        .par_iter()
        .map(|&(n, seed, k)| {
            let Some(sc) = Scenario::preset(n) else {
                return format!("{n}: unknown scenario");
            };
            match k.run(&sc, RigConfig::paper_like(), seed) {
                Some(m) => format!(
                    "{n:<12} {:<15} {seed:>4}  {:.2}/{:.2}   {:.2}/{:.2}    {:.3}    {:.2}  {}",
                    k.label(),
                    m.l2_e[0],
                    m.l2_e[1],
                    m.max_e[0],
                    m.max_e[1],
                    m.l2_sigma,
                    m.max_sigma,
                    scenario_metric(&m)
                ),
                None => format!("{n:<12} {:<15} {seed:>4}  DIVERGED", k.label()),
            }
        })
        .collect();
    println!("rig paper-like, Ts = 1 ms; errors in mm over t >= 2 s");
    println!("scenario     controller      seed  L2[e1/e2]   max|e1/e2|  L2[sig] max|sig|  scenario metric");
    for r in rows {
        println!("{r}");
    }

    // Sensitivity: Coulomb friction scale x static/Coulomb ratio.
    let scales = [0.5, 1.0, 2.0];
    let ratios = [1.0, 1.3, 1.6];
    let mut grid = Vec::new();
    for s in scales {
        for q in ratios {
            for k in kinds {
                grid.push((s, q, k));
            }
        }
    }
    let table: Vec<String> = grid
        .par_iter()
        .map(|&(s, q, k)| {
            let mut rig = RigConfig::<f64, 2>::paper_like();
            for a in rig.axes.iter_mut() {
                a.coulomb *= s;
                a.stiction = a.coulomb * q;
            }
            let get = |n: &str| Scenario::preset(n).and_then(|sc| k.run(&sc, rig, 1));
            let sine = get("sine-0.25").map_or("div".into(), |m| format!("{:.3}", m.l2_sigma));
            let step = get("smooth-step")
                .and_then(|m| m.end_of_dwell.map(|d| d.max_mm))
                .map_or("div".into(), |v| format!("{v:.3}"));
            let dist = get("disturbance")
                .and_then(|m| m.load_phase.map(|l| l.l2_sigma_mm))
                .map_or("div".into(), |v| format!("{v:.3}"));
            let fc = rig.axes[0].coulomb;
            let fc2 = rig.axes[1].coulomb;
            format!(
                "| {s:.1}x ({fc:.0}/{fc2:.0} N) | {q:.1} | {} | {sine} | {step} | {dist} |",
                k.label()
            )
        })
        .collect();
    println!();
    println!("seed 1; F_c scaled on both axes, F_s = ratio * F_c; mm");
    println!("| F_c | F_s/F_c | controller | sine-0.25 L2[sigma] | smooth-step end-of-dwell max | disturbance load-phase L2[sigma] |");
    println!("|---|---|---|---|---|---|");
    for r in table {
        println!("{r}");
    }
}
