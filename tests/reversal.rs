//! The reversal layer (`diarc::extended` section 7: dc1_hat := -dc1_hat
//! where the reference velocity changes sign, skipped on an axis whose gain
//! the valve governor has lowered) with the gains of docs/family.md's
//! integral run: `docs/data/reversal_study.json`, the layer as first
//! measured (no release at breakaway); and the candidate with a release,
//! the previous `diarc-robust`'s gains with `Reversal::released()`, judged
//! once. What
//! the study buys on the nominal rig (noise seeds 1-10, not
//! seen by the tuning, which used noise seed 1) and what the skip keeps on
//! the development draws (family seeds 202-909, noise seed 5) where the
//! reversal without it was bad. docs/family.md, "The fast compensation
//! reversed at the turns", has the tables.
//!
//! Release only (232 closed-loop runs): `scripts/test.sh` runs
//! `cargo test --release --test reversal`.

use std::path::Path;

use diarc::extended::{ExtendedConfig, Reversal};
use pneu::controllers::ControllerConfig;
use pneu::family::RigFamily;
use pneu::files::load_controller;
use pneu::metrics::Metrics;
use pneu::runner::{run_all, ControllerSpec, RigSpec, RunOptions, RunResult};
use pneu::scenario::{Delay, PaperFigures, Scenario};
use pneu_model::RigConfig;

const SINES: [&str; 3] = ["sine-0.25", "sine-0.5", "multisine"];

/// The study's configuration.
fn study() -> ExtendedConfig<f64, 2> {
    extended_file("docs/data/reversal_study.json")
}

/// The previous `diarc-robust` (before the slip release: the gains of the
/// tuning without integral action, no reversal), whose gains the candidate
/// with a release was judged with.
fn previous() -> ExtendedConfig<f64, 2> {
    extended_file("docs/data/robust_previous.json")
}

/// An extended two-axis configuration from a file of the repository.
fn extended_file(rel: &str) -> ExtendedConfig<f64, 2> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
    match load_controller(&path).unwrap() {
        ControllerSpec::Two(c, _) => match *c {
            ControllerConfig::Extended(e) => *e,
            other => panic!("not an extended configuration: {other:?}"),
        },
        other => panic!("not a two-axis configuration: {other:?}"),
    }
}

fn spec(cfg: ExtendedConfig<f64, 2>, label: &str) -> ControllerSpec {
    ControllerSpec::Two(
        Box::new(ControllerConfig::Extended(Box::new(cfg))),
        label.into(),
    )
}

/// (median, worst) over the runs.
fn med(m: &[&Metrics], f: &dyn Fn(&Metrics) -> f64) -> (f64, f64) {
    let mut v: Vec<f64> = m.iter().map(|x| f(x)).collect();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    (0.5 * (v[(n - 1) / 2] + v[n / 2]), v[n - 1])
}

fn metrics(c: &[RunResult]) -> Vec<&Metrics> {
    c.iter()
        .map(|r| r.metrics.as_ref().expect("completed"))
        .collect()
}

/// Every paper figure of a sine, L2 and peaks of e and sigma: the median
/// over the runs within the figure, the worst within 1.25x (issue 16,
/// SPEC E8). Scenarios without peak figures are skipped.
fn assert_sine_figures(label: &str, name: &str, m: &[&Metrics], p: &PaperFigures) {
    let (Some(e), Some(s), Some(me), Some(ms)) = (p.l2_e, p.l2_sigma, p.max_e, p.max_sigma) else {
        return;
    };
    for (what, (median, worst), figure) in [
        ("L2[e1]", med(m, &|x| x.l2_e[0]), e[0]),
        ("L2[e2]", med(m, &|x| x.l2_e[1]), e[1]),
        ("L2[sigma]", med(m, &|x| x.l2_sigma), s),
        ("max|e1|", med(m, &|x| x.max_e[0]), me[0]),
        ("max|e2|", med(m, &|x| x.max_e[1]), me[1]),
        ("max|sigma|", med(m, &|x| x.max_sigma), ms),
    ] {
        println!("{label} {name:<12} {what} {median:.3} / {worst:.3} (paper {figure})");
        assert!(
            median <= figure && worst <= 1.25 * figure,
            "{label} {name}: {what} {median} / {worst} against {figure}"
        );
    }
}

/// The three sines on family draws (family seed, draw), each with its
/// measurement delay, under `noise`; results in order, three per draw.
fn run_draws(cfg: &ControllerSpec, noise: u64, draws: &[(u64, u64)]) -> Vec<RunResult> {
    let nominal = RigConfig::<f64, 2>::paper_like();
    let fam = RigFamily::paper();
    let mut jobs = Vec::new();
    for &(seed, k) in draws {
        let d = fam.sample(&nominal, seed, k).unwrap();
        for n in SINES {
            let mut sc = Scenario::preset(n).unwrap();
            sc.delay = Delay::all(d.delay);
            let mut o = RunOptions::new(sc, cfg.clone());
            o.rig = RigSpec::Two(Box::new(d.config), format!("draw {seed}/{k}"));
            o.seed = noise;
            jobs.push(o);
        }
    }
    run_all(&jobs, |_, _, _| {})
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release only: scripts/test.sh runs it with --release"
)]
fn reversal_meets_the_sine_figures_on_the_nominal_rig() {
    let with = study();
    assert_eq!(with.reversal, Some(Reversal::full()));
    let without = ExtendedConfig {
        reversal: None,
        ..with
    };
    let names = [
        "sine-0.25",
        "sine-0.5",
        "multisine",
        "smooth-step",
        "disturbance",
    ];
    let mut jobs = Vec::new();
    for (cfg, label) in [(with, "reversal"), (without, "without")] {
        for n in names {
            for seed in 1..=10u64 {
                let mut o = RunOptions::new(Scenario::preset(n).unwrap(), spec(cfg, label));
                o.seed = seed;
                jobs.push(o);
            }
        }
    }
    let res = run_all(&jobs, |_, _, _| {});
    let (with_runs, without_runs) = res.split_at(50);
    for c in with_runs.chunks(10) {
        let name = c[0].options.scenario.name.clone();
        let p = c[0].options.scenario.paper;
        let m = metrics(c);
        let lim = med(&m, &|x| x.valve.at_limit_fraction);
        let air = med(&m, &|x| x.valve.air_g_per_s);
        println!(
            "{name:<12} at limit {:.1}/{:.1} %, air {:.2}/{:.2} g/s",
            100.0 * lim.0,
            100.0 * lim.1,
            air.0,
            air.1
        );
        // The valve stays smooth on every run (measured <= 1.8 %, <= 3.8 g/s).
        assert!(lim.1 < 0.10 && air.1 <= 8.0, "{name}: {lim:?} {air:?}");
        // Every paper figure on the sines. Measured on sine-0.25: max|e|
        // 0.91 / 1.08 mm (worst 1.01 / 1.15) against 1.31 / 1.40,
        // max|sigma| 1.02 (1.10) against 1.05.
        assert_sine_figures("study", &name, &m, &p);
        // The smooth step's dwells end in position on 9 of 10 seeds. Not
        // met, printed: its max|sigma| (1.67 mm against 0.92) and the load
        // phase (0.41 against 0.3): the layer acts at turns only.
        if let Some(true) = m.first().map(|x| x.end_of_dwell.is_some()) {
            let ok = m
                .iter()
                .filter(|x| x.end_of_dwell.as_ref().is_some_and(|d| d.max_mm < 0.05))
                .count();
            println!(
                "{name:<12} end of dwell < 0.05 mm on {ok}/10, max|sigma| {:?}",
                med(&m, &|x| x.max_sigma)
            );
            assert!(ok >= 9, "{name}: end of dwell on {ok}/10");
        }
    }
    // Without the layer the same gains miss sine-0.25's peaks (measured
    // max|e| 1.47 / 1.61 mm, max|sigma| 1.42): the layer is what meets them.
    let m = metrics(&without_runs[..10]);
    assert_eq!(without_runs[0].options.scenario.name, "sine-0.25");
    let e1 = med(&m, &|x| x.max_e[0]);
    let s = med(&m, &|x| x.max_sigma);
    println!("without the layer, sine-0.25: max|e1| {e1:?}, max|sigma| {s:?}");
    assert!(e1.0 > 1.31 && s.0 > 1.05, "{e1:?} {s:?}");
}

/// A draw is bad if some sine limit-cycles or keeps the valve at a limit
/// in >= 15 % of its periods.
fn bad_draws(cfg: ExtendedConfig<f64, 2>, label: &str, draws: &[(u64, u64)]) -> Vec<bool> {
    let res = run_draws(&spec(cfg, label), 5, draws);
    res.chunks(3)
        .zip(draws)
        .map(|(c, (seed, k))| {
            let m = metrics(c);
            let cycle = m.iter().map(|x| x.limit_cycle_s).fold(0.0, f64::max);
            let lim = m
                .iter()
                .map(|x| x.valve.at_limit_fraction)
                .fold(0.0, f64::max);
            println!(
                "{label:<10} draw {seed}/{k}: limit cycle {cycle:.2} s, at limit <= {:.1} %",
                100.0 * lim
            );
            cycle > 0.0 || lim >= 0.15
        })
        .collect()
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release only: scripts/test.sh runs it with --release"
)]
fn skipping_governed_axes_keeps_the_gains_robustness() {
    // The four development draws that the reversal made limit-cycle when
    // it also reversed governed axes (measured 0.34-0.41 s of limit cycle
    // on sine-0.25). Over the 140 development draws: 14 bad draws without
    // the skip, 9 with it, 7 without the layer (docs/family.md). The skip
    // cannot help on the three draws the layer still adds (606/13, 808/2,
    // 808/7: stick-slip cycles with the valve at a limit in 1-5 % of the
    // periods, where the governor never engages).
    let draws = [(202, 10), (404, 6), (404, 12), (707, 10)];
    let with = study();
    let unskipped = ExtendedConfig {
        reversal: Some(Reversal {
            skip_while_governed: false,
            ..Reversal::full()
        }),
        ..with
    };
    let without = ExtendedConfig {
        reversal: None,
        ..with
    };
    assert_eq!(bad_draws(without, "without", &draws), [false; 4]);
    assert_eq!(bad_draws(unskipped, "unskipped", &draws), [true; 4]);
    assert_eq!(bad_draws(with, "skipped", &draws), [false; 4]);
}

/// The candidate of docs/family.md's "The reversal layer with a release at
/// breakaway": the previous `diarc-robust` (`docs/data/robust_previous.json`)
/// with [`Reversal::released`] (its values chosen
/// on the development draws and the nominal rig's noise seeds 11-20),
/// judged once. On the nominal rig (noise seeds 1-10) it meets every paper
/// figure on the three sines, which `diarc-robust` does not; on the 20
/// held-out draws (family seed 303, noise seed 8) it meets the L2 figures
/// on 18 (`diarc-robust`: 16) without a limit cycle. But under noise seed 9
/// held-out draw 12 (157 / 210 Hz valves, a period of delay, Coulomb
/// friction 0.6x) limit-cycles on sine-0.25 after the turns, where
/// `diarc-robust` does not: that is why it is not shipped.
#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release only: scripts/test.sh runs it with --release"
)]
fn released_reversal_with_diarc_robust_gains_judged() {
    let robust = previous();
    assert_eq!(robust.reversal, None);
    let cand = ExtendedConfig {
        reversal: Some(Reversal::released()),
        ..robust
    };
    // The nominal rig.
    let mut jobs = Vec::new();
    for n in SINES {
        for seed in 1..=10u64 {
            let mut o = RunOptions::new(Scenario::preset(n).unwrap(), spec(cand, "candidate"));
            o.seed = seed;
            jobs.push(o);
        }
    }
    let res = run_all(&jobs, |_, _, _| {});
    for c in res.chunks(10) {
        let name = c[0].options.scenario.name.clone();
        let p = c[0].options.scenario.paper;
        let m = metrics(c);
        // Measured on sine-0.25: max|e| 1.15 / 1.03 mm (worst 1.30 / 1.09),
        // max|sigma| 0.94 (1.06); diarc-robust 2.11 / 2.16 and 1.20.
        assert!(p.max_e.is_some(), "{name} has peak figures");
        assert_sine_figures("candidate", &name, &m, &p);
        let lim = med(&m, &|x| x.valve.at_limit_fraction);
        let air = med(&m, &|x| x.valve.air_g_per_s);
        assert!(lim.1 < 0.10 && air.1 <= 8.0, "{name}: {lim:?} {air:?}");
    }
    // The held-out draws: noise seed 8, and draw 12 under noise seed 9.
    let all: Vec<(u64, u64)> = (0..20).map(|k| (303, k)).collect();
    let res = run_draws(&spec(cand, "candidate"), 8, &all);
    let mut meets = 0;
    for c in res.chunks(3) {
        let m = metrics(c);
        let ok = c.iter().zip(&m).all(|(r, x)| {
            let p = &r.options.scenario.paper;
            let e = p.l2_e.unwrap();
            x.l2_e[0] <= e[0] && x.l2_e[1] <= e[1] && x.l2_sigma <= p.l2_sigma.unwrap()
        });
        assert!(m
            .iter()
            .all(|x| x.limit_cycle_s == 0.0 && x.valve.at_limit_fraction < 0.15));
        meets += usize::from(ok);
    }
    println!("candidate, held-out draws (noise seed 8): meets on {meets}/20");
    assert!(meets >= 18, "{meets}/20");
    let cycle = |r: &[RunResult]| {
        metrics(r)
            .iter()
            .map(|x| x.limit_cycle_s)
            .fold(0.0, f64::max)
    };
    let cand_12 = cycle(&run_draws(&spec(cand, "candidate"), 9, &[(303, 12)]));
    let robust_12 = cycle(&run_draws(&spec(robust, "previous"), 9, &[(303, 12)]));
    println!("held-out draw 12, noise seed 9: limit cycle {cand_12:.2} s (diarc-robust {robust_12:.2} s)");
    assert!(cand_12 > 0.0 && robust_12 == 0.0, "{cand_12} {robust_12}");
}
