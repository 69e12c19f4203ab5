//! The shipped configurations side by side (issue 16, docs/family.md):
//! `paper()`, `tuned()`, the extended controller, the plain law's family
//! gains `DiarcConfig::robust()`, `diarc-robust` (`ExtendedConfig::robust()`)
//! and the gains
//! `pneu commission` finds, on
//!
//! * the nominal rig (`paper_like()`), noise seeds 1-10, the five scenarios;
//! * 20 rigs of `RigFamily::paper()`, family seed 303 and noise seed 8: the
//!   draws `tests/robust.rs` judges on, which no tuning and no choice saw.
//!
//! The commissioned gains are found per rig through its measure / apply
//! interface only (`SimulatedRig`, identification noise seed 3; the
//! verification of step 5 continues on it), with the budget given on the
//! command line, and judged on the true rig with the same noise seed as
//! the others.
//!
//! ```text
//! cargo run --release --example family_study -- [--iterations 30] [--draws 2] [--no-commission] [--config FILE ...]
//!     [--family-seed 303] [--noise-seed 8] [--only-configs] [--no-nominal] [--show-e]
//!     [--commission-draws 10,12]
//! ```
//!
//! `--family-seed` / `--noise-seed` run another set of draws (a development
//! set for choosing between candidates; the defaults are the held-out
//! draws), `--only-configs` leaves the shipped columns out and
//! `--no-nominal` the nominal table; `--show-e` adds the larger L2[e] of the
//! two axes to each per-draw cell (`e0.31 s0.22/4`, `c` = a limit cycle);
//! `--commission-draws` commissions only the listed draws (`diarc-robust`
//! stands in on the others) and not the nominal rig.
//!
//! Every `--config FILE` (a controller file, e.g. of `pneu tune --output`)
//! adds a column.
//!
//! Prints markdown tables (every one with the valve's activity).

use diarc::DiarcConfig;
use pneu::axis_io::SimulatedRig;
use pneu::commission::{commission, CommissionOptions};
use pneu::family::RigFamily;
use pneu::metrics::{median, Metrics};
use pneu::runner::{run_all, ControllerKind, ControllerSpec, RigSpec, RunOptions};
use pneu::scenario::{Delay, Scenario, NAMES};
use pneu_model::RigConfig;

const SINES: [&str; 3] = ["sine-0.25", "sine-0.5", "multisine"];
/// The held-out draws (`tests/robust.rs`); `--family-seed` and
/// `--noise-seed` choose a development set instead, so that a candidate is
/// chosen on draws other than the ones it is judged on.
const FAMILY_SEED: u64 = 303;
const NOISE_SEED: u64 = 8;
const DRAWS: u64 = 20;

/// The family draws to run: family seed and noise seed.
#[derive(Copy, Clone)]
struct Draws {
    family_seed: u64,
    noise_seed: u64,
}

fn worst(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

/// Commission `truth` (with `delay`) through its interface; the gains.
fn commissioned(
    truth: &RigConfig<f64, 2>,
    delay: usize,
    opts: &CommissionOptions,
) -> ControllerSpec {
    let run =
        SimulatedRig::new(*truth, 3, delay).and_then(|mut io| commission(&mut io, truth, opts));
    match run {
        Ok(r) => ControllerSpec::Two(Box::new(r.controller()), "commissioned".into()),
        Err(e) => {
            eprintln!("commissioning failed ({e}); diarc-robust stands in");
            ControllerKind::DiarcRobust.into()
        }
    }
}

struct Entry {
    label: String,
    spec: ControllerSpec,
}

fn shipped() -> Vec<Entry> {
    vec![
        Entry {
            label: "paper()".into(),
            spec: ControllerKind::Diarc.into(),
        },
        Entry {
            label: "tuned()".into(),
            spec: ControllerKind::DiarcTuned.into(),
        },
        Entry {
            label: "extended".into(),
            spec: ControllerKind::DiarcExtended.into(),
        },
        Entry {
            label: "robust() (plain law)".into(),
            spec: ControllerSpec::diarc(DiarcConfig::robust()),
        },
        Entry {
            label: "diarc-robust".into(),
            spec: ControllerKind::DiarcRobust.into(),
        },
    ]
}

fn nominal_table(entries: &[Entry]) {
    println!("\n### Nominal rig (`paper_like()`), noise seeds 1-10: median (worst seed)\n");
    println!("| scenario | controller | L2[e] mm | max\\|e\\| mm | L2[sigma] mm | max\\|sigma\\| mm | end of dwell mm | load-phase L2[sigma] mm | at limit % | air g/s | limit cycle s |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for name in NAMES {
        let Some(sc) = Scenario::preset(name) else {
            continue;
        };
        let p = sc.paper;
        let fig = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.2}"));
        println!(
            "| {name} | *paper's figures* | {} | {} | {} | {} | {} | | | | |",
            p.l2_e
                .map_or("-".into(), |v| format!("{:.2}/{:.2}", v[0], v[1])),
            p.max_e
                .map_or("-".into(), |v| format!("{:.2}/{:.2}", v[0], v[1])),
            fig(p.l2_sigma),
            fig(p.max_sigma),
            fig(p.end_of_dwell_sigma),
        );
        for e in entries {
            let jobs: Vec<RunOptions> = (1..=10u64)
                .map(|seed| {
                    let mut o = RunOptions::new(sc.clone(), e.spec.clone());
                    o.seed = seed;
                    o
                })
                .collect();
            let res = run_all(&jobs, |_, _, _| {});
            let m: Vec<&Metrics> = res.iter().filter_map(|r| r.metrics.as_ref()).collect();
            let col = |f: &dyn Fn(&Metrics) -> f64| {
                let v: Vec<f64> = m.iter().map(|x| f(x)).collect();
                format!("{:.2} ({:.2})", median(v.clone()), worst(&v))
            };
            let dwell: Vec<f64> = m
                .iter()
                .filter_map(|x| x.end_of_dwell.as_ref().map(|d| d.max_mm))
                .collect();
            let load: Vec<f64> = m
                .iter()
                .filter_map(|x| x.load_phase.as_ref().map(|l| l.l2_sigma_mm))
                .collect();
            let opt = |v: Vec<f64>| {
                if v.is_empty() {
                    "-".to_string()
                } else {
                    format!("{:.2} ({:.2})", median(v.clone()), worst(&v))
                }
            };
            println!(
                "| {name} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |{}",
                e.label,
                col(&|x| x.l2_e.iter().copied().fold(0.0, f64::max)),
                col(&|x| x.max_e.iter().copied().fold(0.0, f64::max)),
                col(&|x| x.l2_sigma),
                col(&|x| x.max_sigma),
                opt(dwell),
                opt(load),
                col(&|x| 100.0 * x.valve.at_limit_fraction),
                col(&|x| x.valve.air_g_per_s),
                col(&|x| x.limit_cycle_s),
                if m.len() < res.len() {
                    format!(" {} runs diverged", res.len() - m.len())
                } else {
                    String::new()
                }
            );
        }
    }
}

/// Per draw and sine: (L2[e] max over axes, L2[sigma], at-limit, limit cycle s, meets).
type DrawRow = Vec<Option<(f64, f64, f64, f64, bool)>>;

fn family_runs(draws: Draws, spec_for: &dyn Fn(u64) -> ControllerSpec) -> Vec<DrawRow> {
    let nominal = RigConfig::<f64, 2>::paper_like();
    let fam = RigFamily::paper();
    let mut jobs = Vec::new();
    for k in 0..DRAWS {
        let Ok(d) = fam.sample(&nominal, draws.family_seed, k) else {
            continue;
        };
        for n in SINES {
            let Some(mut sc) = Scenario::preset(n) else {
                continue;
            };
            sc.delay = Delay::all(d.delay);
            let mut o = RunOptions::new(sc, spec_for(k));
            o.rig = RigSpec::Two(Box::new(d.config), format!("draw {k}"));
            o.seed = draws.noise_seed;
            jobs.push(o);
        }
    }
    let res = run_all(&jobs, |_, _, _| {});
    res.chunks(SINES.len())
        .map(|c| {
            c.iter()
                .map(|r| {
                    let m = r.metrics.as_ref()?;
                    let p = &r.options.scenario.paper;
                    let l2 = p.l2_e.unwrap_or([f64::INFINITY; 2]);
                    let meets = m.l2_e[0] <= l2[0]
                        && m.l2_e[1] <= l2[1]
                        && m.l2_sigma <= p.l2_sigma.unwrap_or(f64::INFINITY)
                        && m.limit_cycle_s == 0.0;
                    Some((
                        m.l2_e.iter().copied().fold(0.0, f64::max),
                        m.l2_sigma,
                        m.valve.at_limit_fraction,
                        m.limit_cycle_s,
                        meets,
                    ))
                })
                .collect()
        })
        .collect()
}

fn family_summary(label: &str, rows: &[DrawRow]) {
    let meets = rows
        .iter()
        .filter(|r| r.iter().all(|c| c.is_some_and(|c| c.4)))
        .count();
    let cycles = rows
        .iter()
        .filter(|r| r.iter().any(|c| c.is_some_and(|c| c.3 > 0.0)))
        .count();
    let busy = rows
        .iter()
        .filter(|r| r.iter().any(|c| c.is_some_and(|c| c.2 >= 0.15)))
        .count();
    let diverged: usize = rows
        .iter()
        .map(|r| r.iter().filter(|c| c.is_none()).count())
        .sum();
    let all: Vec<(f64, f64, f64, f64, bool)> = rows.iter().flatten().flatten().copied().collect();
    let l2s: Vec<f64> = all.iter().map(|c| c.1).collect();
    let lim: Vec<f64> = all.iter().map(|c| 100.0 * c.2).collect();
    println!(
        "| {label} | {meets}/{} | {cycles} | {busy} | {diverged} | {:.2} ({:.2}) | {:.1} ({:.1}) |",
        rows.len(),
        median(l2s.clone()),
        worst(&l2s),
        median(lim.clone()),
        worst(&lim)
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |flag: &str, default: usize| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    };
    let flag = |f: &str| args.iter().any(|a| a == f);
    let show_e = flag("--show-e");
    // `--commission-draws 10,12`: commission only these draws
    // (diarc-robust stands in on the others, and for the nominal rig).
    let only: Option<Vec<u64>> = args
        .iter()
        .position(|a| a == "--commission-draws")
        .and_then(|i| args.get(i + 1))
        .map(|v| v.split(',').filter_map(|x| x.trim().parse().ok()).collect());
    let with_commission = !flag("--no-commission");
    let draws = Draws {
        family_seed: value("--family-seed", FAMILY_SEED as usize) as u64,
        noise_seed: value("--noise-seed", NOISE_SEED as usize) as u64,
    };
    let shipped_columns = || {
        if flag("--only-configs") {
            Vec::new()
        } else {
            shipped()
        }
    };
    let opts = CommissionOptions {
        iterations: value("--iterations", 30) as u64,
        draws: value("--draws", 2),
        ..CommissionOptions::default()
    };
    let mut extra = Vec::new();
    for (i, a) in args.iter().enumerate() {
        if a == "--config" {
            if let Some(path) = args.get(i + 1) {
                match pneu::files::load_controller(std::path::Path::new(path)) {
                    Ok(spec) => extra.push(Entry {
                        label: format!("`{path}`"),
                        spec,
                    }),
                    Err(e) => {
                        eprintln!("{e}");
                        std::process::exit(2);
                    }
                }
            }
        }
    }
    let mut entries = shipped_columns();
    entries.extend(extra.iter().map(|e| Entry {
        label: e.label.clone(),
        spec: e.spec.clone(),
    }));
    if with_commission && only.is_none() {
        eprintln!("commissioning the nominal rig ...");
        let nominal = RigConfig::<f64, 2>::paper_like();
        entries.push(Entry {
            label: "commissioned".into(),
            spec: commissioned(&nominal, 0, &opts),
        });
    }
    if !flag("--no-nominal") {
        nominal_table(&entries);
    }

    println!(
        "\n### {DRAWS} rigs of `RigFamily::paper()` (family seed {}, noise seed {}), sine-0.25, sine-0.5, multisine\n",
        draws.family_seed, draws.noise_seed
    );
    println!("Meets: the paper's L2[e] and L2[sigma] figures on all three sines without a limit cycle. Median (worst) over the 60 runs.\n");
    println!("| controller | meets | limit-cycling draws | draws >= 15 % at a limit | diverged runs | L2[sigma] mm | at limit % |");
    println!("|---|---|---|---|---|---|---|");
    let mut per: Vec<(String, Vec<DrawRow>)> = Vec::new();
    for e in shipped_columns().into_iter().chain(extra) {
        let spec = e.spec.clone();
        let rows = family_runs(draws, &|_| spec.clone());
        family_summary(&e.label, &rows);
        per.push((e.label, rows));
    }
    if with_commission {
        let nominal = RigConfig::<f64, 2>::paper_like();
        let fam = RigFamily::paper();
        let mut gains = Vec::new();
        for k in 0..DRAWS {
            if !only.as_ref().is_none_or(|l| l.contains(&k)) {
                gains.push(ControllerKind::DiarcRobust.into());
                continue;
            }
            eprintln!("commissioning draw {k} ...");
            let cfg = match fam.sample(&nominal, draws.family_seed, k) {
                Ok(d) => commissioned(&d.config, d.delay, &opts),
                Err(_) => ControllerKind::DiarcRobust.into(),
            };
            gains.push(cfg);
        }
        let rows = family_runs(draws, &|k| gains[k as usize].clone());
        family_summary(
            &format!(
                "commissioned ({} iterations, {} draws)",
                opts.iterations, opts.draws
            ),
            &rows,
        );
        per.push(("commissioned".into(), rows));
    }

    println!(
        "\n### Per draw: L2[sigma] mm / at limit % on sine-0.25, sine-0.5, multisine (* = meets)\n"
    );
    let mut head = "| draw | valve Hz (damping) | delay | mass kg | Coulomb N |".to_string();
    let mut rule = "|---|---|---|---|---|".to_string();
    for (label, _) in &per {
        head += &format!(" {label} |");
        rule += "---|";
    }
    println!("{head}\n{rule}");
    let nominal = RigConfig::<f64, 2>::paper_like();
    let fam = RigFamily::paper();
    for k in 0..DRAWS {
        let Ok(d) = fam.sample(&nominal, draws.family_seed, k) else {
            continue;
        };
        let ax = &d.config.axes;
        let mut line = format!(
            "| {k} | {:.0}/{:.0} ({:.2}/{:.2}) | {} | {:.1}/{:.1} | {:.0}/{:.0} |",
            ax[0].valve_frequency,
            ax[1].valve_frequency,
            ax[0].valve_damping,
            ax[1].valve_damping,
            d.delay,
            ax[0].mass,
            ax[1].mass,
            ax[0].coulomb,
            ax[1].coulomb
        );
        for (_, rows) in &per {
            let cells: Vec<String> = rows[k as usize]
                .iter()
                .map(|c| match c {
                    Some(c) if show_e => format!(
                        "e{:.2} s{:.2}/{:.0}{}{}",
                        c.0,
                        c.1,
                        100.0 * c.2,
                        if c.3 > 0.0 { "c" } else { "" },
                        if c.4 { "*" } else { "" }
                    ),
                    Some(c) => format!(
                        "{:.2}/{:.0}{}",
                        c.1,
                        100.0 * c.2,
                        if c.4 { "*" } else { "" }
                    ),
                    None => "diverged".into(),
                })
                .collect();
            line += &format!(" {} |", cells.join(", "));
        }
        println!("{line}");
    }
}
