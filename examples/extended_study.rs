//! The extended controller (`diarc::extended`) against the paper-faithful
//! DIARC law: the five scenarios on `Rig::paper_like()` for seeds 1..3, then
//! a friction sensitivity table (Coulomb friction 0.5x..2x the paper-like
//! values, static/Coulomb ratio 1.0..1.6).
//!
//! `cargo run --release --example extended_study`
use pneu::metrics::Metrics;
use pneu::runner::{ControllerKind, RunOptions};
use pneu::scenario::Scenario;
use pneu_model::RigConfig;
use rayon::prelude::*;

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

    /// One run through the suite's runner on a given rig.
    fn run(self, sc: &Scenario, rig: RigConfig<f64, 2>, seed: u64) -> Option<Metrics> {
        let kind = match self {
            Kind::Paper => ControllerKind::Diarc,
            Kind::Extended => ControllerKind::DiarcExtended,
        };
        let mut o = RunOptions::new(*sc, kind);
        o.rig_config = Some(rig);
        o.seed = seed;
        pneu::runner::run(&o).metrics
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
            "load L2[sig] {:.3}, max {:.2}; <0.3 mm (50 ms) after on {} / off {}",
            l.l2_sigma_mm,
            l.max_sigma_mm,
            rec(l.back_in_band_s[0]),
            rec(l.back_in_band_s[1])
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
