//! The extended controller (`diarc::extended`) against the paper-faithful
//! DIARC law: the five scenarios on `Rig::paper_like()` for seeds 1..3; the
//! smooth step's figures counted over noise seeds 1..120 and the parts of
//! the extension switched off in turn (seeds 1..60); then a friction
//! sensitivity table (Coulomb friction 0.5x..2x the paper-like values,
//! static/Coulomb ratio 1.0..1.6).
//!
//! `cargo run --release --example extended_study`
use diarc::extended::{Extended, ExtendedConfig};
use diarc::trajectory::Trajectory;
use pneu::controllers::AnyController;
use pneu::metrics::Metrics;
use pneu::runner::{run_loop, ControllerKind, RunOptions};
use pneu::scenario::Scenario;
use pneu_model::{Rig, RigConfig};
use rayon::prelude::*;

/// The smooth step with an extended controller of configuration `cfg`
/// (the suite's loop and metrics, paper-like rig, seed `seed`).
fn smooth_step(cfg: ExtendedConfig<f64, 2>, seed: u64) -> Option<Metrics> {
    run_extended(
        cfg,
        &Scenario::preset("smooth-step")?,
        RigConfig::paper_like(),
        seed,
    )
}

/// A scenario with an extended controller of configuration `cfg` on `rig`
/// (the suite's loop and metrics).
fn run_extended(
    cfg: ExtendedConfig<f64, 2>,
    sc: &Scenario,
    rig: RigConfig<f64, 2>,
    seed: u64,
) -> Option<Metrics> {
    let rig = Rig::new(rig, seed).ok()?;
    let ctrl = AnyController::Extended(Box::new(Extended::new(cfg).ok()?), Box::new(None));
    let ts = 1e-3;
    let n = (sc.duration / ts).round() as usize;
    let mut reference =
        |_k: usize, t: f64| -> Result<_, std::convert::Infallible> { Ok(sc.reference.at(t)) };
    let Ok((_, _, m)) = run_loop::<_, 2, _>(
        &mut reference,
        sc,
        ctrl,
        rig,
        n,
        ts,
        pneu::metrics::SETTLE,
        false,
    );
    m
}

/// Seeds meeting max|sigma| <= 0.92 mm, every dwell < 0.05 mm, both; dwells
/// below 0.05 mm of all; the worst max|sigma| and dwell.
fn count(cfg: ExtendedConfig<f64, 2>, seeds: std::ops::RangeInclusive<u64>) -> String {
    let n = seeds.clone().count();
    let runs: Vec<Option<Metrics>> = seeds.into_par_iter().map(|s| smooth_step(cfg, s)).collect();
    let (mut peak, mut every, mut both, mut good, mut dwells) = (0, 0, 0, 0, 0);
    let (mut worst_peak, mut worst_dwell) = (0.0f64, 0.0f64);
    for m in runs.iter().flatten() {
        let d = m
            .end_of_dwell
            .as_ref()
            .map_or(&[][..], |d| &d.per_dwell_mm[..]);
        let p = m.max_sigma <= 0.92;
        let e = d.iter().all(|v| *v < 0.05);
        peak += usize::from(p);
        every += usize::from(e);
        both += usize::from(p && e);
        good += d.iter().filter(|v| **v < 0.05).count();
        dwells += d.len();
        worst_peak = worst_peak.max(m.max_sigma);
        worst_dwell = d.iter().fold(worst_dwell, |a, v| a.max(*v));
    }
    let diverged = n - runs.iter().flatten().count();
    format!(
        "{peak} / {every} / {both} of {n} | {good} of {dwells} | {worst_peak:.2} | {worst_dwell:.3} | {diverged}"
    )
}

#[derive(Copy, Clone, PartialEq)]
enum Kind {
    Paper,
    Extended,
    /// The extension with its preloads set for the rig: 2/3 (start) and 1/2
    /// (rest) of the smallest breakaway force.
    Commissioned,
}

impl Kind {
    fn label(self) -> &'static str {
        match self {
            Kind::Paper => "diarc",
            Kind::Extended => "diarc-extended",
            Kind::Commissioned => "diarc-extended, preloads set for the rig",
        }
    }

    /// One run through the suite's runner on a given rig.
    fn run(self, sc: &Scenario, rig: RigConfig<f64, 2>, seed: u64) -> Option<Metrics> {
        let kind = match self {
            Kind::Paper => ControllerKind::Diarc,
            Kind::Extended => ControllerKind::DiarcExtended,
            Kind::Commissioned => {
                let f_s = rig
                    .axes
                    .iter()
                    .map(|a| a.stiction)
                    .fold(f64::INFINITY, f64::min);
                let mut cfg = ExtendedConfig::<f64, 2>::paper_like();
                cfg.breakaway = cfg.breakaway.map(|b| diarc::extended::Breakaway {
                    start_preload: f_s * 2.0 / 3.0,
                    rest_preload: f_s / 2.0,
                    ..b
                });
                return run_extended(cfg, sc, rig, seed);
            }
        };
        let mut o = RunOptions::new(sc.clone(), kind);
        o.rig = pneu::runner::RigSpec::Two(Box::new(rig), "custom".into());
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

    // The smooth step's figures over noise seeds, and the parts of the
    // extension switched off in turn.
    let full = ExtendedConfig::<f64, 2>::paper_like();
    let no_preload = ExtendedConfig {
        breakaway: None,
        ..full
    };
    let shared = ExtendedConfig {
        move_state: false,
        ..full
    };
    let neither = ExtendedConfig {
        move_state: false,
        ..no_preload
    };
    println!();
    println!("smooth step, paper-like rig; seeds meeting max|sigma| <= 0.92 mm / every dwell < 0.05 mm / both");
    println!("| extension | seeds | dwells < 0.05 mm | worst max\\|sigma\\| mm | worst dwell mm | diverged |");
    println!("|---|---|---|---|---|---|");
    println!("| paper_like(), seeds 1-120 | {} |", count(full, 1..=120));
    for (label, cfg) in [
        (
            "sections 1-3 only (no preloads, one state), seeds 1-60",
            neither,
        ),
        ("with the preloads, one state, seeds 1-60", shared),
        (
            "with a state per regime, no preloads, seeds 1-60",
            no_preload,
        ),
        ("paper_like(), seeds 1-60", full),
    ] {
        println!("| {label} | {} |", count(cfg, 1..=60));
    }

    // Sensitivity: Coulomb friction scale x static/Coulomb ratio.
    let scales = [0.5, 1.0, 2.0];
    let ratios = [1.0, 1.3, 1.6];
    let mut grid = Vec::new();
    for s in scales {
        for q in ratios {
            for k in [Kind::Paper, Kind::Extended, Kind::Commissioned] {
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
                .and_then(|m| m.end_of_dwell.map(|d| (d.max_mm, m.max_sigma)))
                .map_or("div | div".into(), |(d, p)| format!("{d:.3} | {p:.2}"));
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
    println!("| F_c | F_s/F_c | controller | sine-0.25 L2[sigma] | smooth-step end-of-dwell max | smooth-step max\\|sigma\\| | disturbance load-phase L2[sigma] |");
    println!("|---|---|---|---|---|---|---|");
    for r in table {
        println!("{r}");
    }
}
