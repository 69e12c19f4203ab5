//! Closed-loop claims of the extended controller (`diarc::extended`) on
//! `Rig::paper_like()`, against the paper-faithful law (see
//! `examples/extended_study.rs`): the issue's figures for the load step and
//! the smooth step, and no loss on the sine and multisine.
use pneu::metrics::Metrics;
use pneu::runner::{run, ControllerKind, RunOptions};
use pneu::scenario::Scenario;

/// One run through the suite's runner (`pneu::runner::run`): the same loop,
/// rig and metrics as the `pneu` command.
fn metrics(kind: ControllerKind, name: &str, seed: u64) -> Metrics {
    let mut o = RunOptions::new(Scenario::preset(name).unwrap(), kind);
    o.seed = seed;
    let r = run(&o);
    assert!(r
        .record
        .u
        .iter()
        .flatten()
        .all(|v| v.is_finite() && (0.0..=10.0).contains(v)));
    r.metrics.expect("completed")
}

fn pair(name: &str, seed: u64) -> (Metrics, Metrics) {
    (
        metrics(ControllerKind::Diarc, name, seed),
        metrics(ControllerKind::DiarcExtended, name, seed),
    )
}

fn vector(m: &Metrics) -> [f64; 6] {
    [
        m.l2_e[0],
        m.l2_e[1],
        m.l2_sigma,
        m.max_e[0],
        m.max_e[1],
        m.max_sigma,
    ]
}

/// Sine and multisine, noise seeds 1-5: every L2 metric (e1, e2, sigma)
/// within 10 % of the paper-faithful law's on every seed; the peaks (max
/// of e1, e2, sigma), chaotic under stick-slip (docs/model.md, erratum on
/// chaotic peaks), as the median over the seeds, within 10 % of the paper
/// law's median. (One seed's peak of one axis is a coin toss: sine-0.25
/// seed 3 has the paper law at 0.61 mm on axis 1, the extended law at
/// 0.70 mm; over seeds 1-5 their medians are 0.74 and 0.65 mm.)
#[test]
fn tracking_scenarios_no_worse_than_the_paper_law() {
    const SEEDS: usize = 5;
    for name in ["sine-0.25", "sine-0.5", "multisine"] {
        let runs: Vec<([f64; 6], [f64; 6])> = (1..=SEEDS as u64)
            .map(|seed| {
                let (p, x) = pair(name, seed);
                (vector(&p), vector(&x))
            })
            .collect();
        for (seed, (p, x)) in runs.iter().enumerate() {
            for k in 0..3 {
                assert!(
                    x[k] <= 1.1 * p[k],
                    "{name} seed {}: extended {x:?} vs paper {p:?}",
                    seed + 1
                );
            }
        }
        for k in 3..6 {
            let median = |f: fn(&([f64; 6], [f64; 6])) -> f64| {
                let mut v: Vec<f64> = runs.iter().map(f).collect();
                v.sort_by(f64::total_cmp);
                v[SEEDS / 2]
            };
            let (mp, mx) = match k {
                3 => (median(|r| r.0[3]), median(|r| r.1[3])),
                4 => (median(|r| r.0[4]), median(|r| r.1[4])),
                _ => (median(|r| r.0[5]), median(|r| r.1[5])),
            };
            println!("{name} peak {k}: median over seeds 1-{SEEDS}: extended {mx:.3} mm, paper law {mp:.3} mm");
            assert!(
                mx <= 1.1 * mp,
                "{name} peak {k}: extended median {mx} vs paper {mp}"
            );
        }
    }
}

/// Disturbance (100 N on cylinder 1, 7.5-12.5 s): the issue's load-phase
/// figure (L2[sigma] <= 0.3 mm), judged as the median over noise seeds 1-8
/// (the stick-slip loop is chaotic). Measured on the default rig (W-method,
/// 1/3 ms sub-steps): 0.231 / 0.289 / 0.300 / 0.292 / 0.321 / 0.227 / 0.223
/// / 0.307 mm, median 0.29 (paper law 0.93-2.28, median 1.33); back below
/// 0.3 mm (for 50 ms) within 0.2 s after each change. With RK4 at 0.2 ms
/// sub-steps (the rig before) seeds 1-3 gave 0.23-0.24 and seeds 4-8 up to
/// 0.35 mm: the figure holds in the median, not on every seed.
#[test]
fn disturbance_load_phase_over_seeds_1_to_8() {
    let (mut ext, mut paper) = (Vec::new(), Vec::new());
    for seed in 1..=8 {
        let (p, x) = pair("disturbance", seed);
        let pl = p.load_phase.unwrap();
        let xl = x.load_phase.unwrap();
        println!(
            "seed {seed}: load phase L2[sigma] {:.3} mm (paper law {:.3}), back in band {:?}",
            xl.l2_sigma_mm, pl.l2_sigma_mm, xl.back_in_band_s
        );
        assert!(xl.l2_sigma_mm <= 0.4, "seed {seed}: {}", xl.l2_sigma_mm);
        for (i, t) in xl.back_in_band_s.iter().enumerate() {
            let t = t.unwrap_or(f64::INFINITY);
            assert!(t < 0.5, "seed {seed}, change {i}: back in band after {t} s");
        }
        ext.push(xl.l2_sigma_mm);
        paper.push(pl.l2_sigma_mm);
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        (v[3] + v[4]) / 2.0
    };
    let (me, mp) = (median(ext), median(paper));
    println!("median load-phase L2[sigma]: extended {me:.3} mm, paper law {mp:.3} mm");
    assert!(me <= 0.3, "median {me}");
    assert!(me <= 0.3 * mp, "median {me} vs paper law {mp}");
}

/// Smooth step on the paper-like rig (default noise seed 1): the issue's
/// figures. Every dwell ends with |sigma| below 0.05 mm (measured worst
/// 0.027 mm; paper law 1.31 mm) and max|sigma| is at most 0.92 mm, the
/// paper's experiment (measured 0.77 mm; paper law 3.42 mm).
#[test]
fn smooth_step_meets_the_issue_figures() {
    let (p, x) = pair("smooth-step", 1);
    let pe = p.end_of_dwell.unwrap();
    let xe = x.end_of_dwell.unwrap();
    assert_eq!(xe.per_dwell_mm.len(), 7);
    assert!(
        xe.per_dwell_mm.iter().all(|v| *v < 0.05),
        "{:?}",
        xe.per_dwell_mm
    );
    assert!(x.max_sigma <= 0.92, "{}", x.max_sigma);
    assert!(xe.max_mm <= 0.05 * pe.max_mm);
    assert!(x.max_sigma <= 0.3 * p.max_sigma);
}

/// The same over noise seeds 1-20 (the closed loop with stick-slip is
/// chaotic: the seed decides which dwells a slip lands in). Measured on the
/// default rig (W-method, 1/3 ms sub-steps): max|sigma| 0.64-1.13 mm, at
/// most 0.92 mm on 19 of 20 seeds; every dwell below 0.05 mm on 17 seeds,
/// 137 of 140 dwells (the others 0.063-0.097 mm). Seeds 1-40: 35 / 35 / 32
/// seeds meet max|sigma| / every dwell / both; on the rig at 1/12 ms
/// sub-steps (closest to the exact solution) seeds 1-80 give 75 / 77 / 72;
/// with RK4 at 0.2 ms (the rig before) seeds 1-40 gave 36 / 39 / 35. The
/// figures hold on about 90 % of seeds, not on every seed.
#[test]
fn smooth_step_over_noise_seeds_1_to_20() {
    let (mut peak_ok, mut seeds_ok, mut dwells_ok, mut dwells) = (0, 0, 0, 0);
    for seed in 1..=20 {
        let x = metrics(ControllerKind::DiarcExtended, "smooth-step", seed);
        let d = x.end_of_dwell.unwrap().per_dwell_mm;
        assert!(d.iter().all(|v| *v < 0.15), "seed {seed}: {d:?}");
        assert!(x.max_sigma <= 1.25, "seed {seed}: {}", x.max_sigma);
        peak_ok += usize::from(x.max_sigma <= 0.92);
        seeds_ok += usize::from(d.iter().all(|v| *v < 0.05));
        dwells_ok += d.iter().filter(|v| **v < 0.05).count();
        dwells += d.len();
    }
    assert!(
        peak_ok >= 18,
        "max|sigma| <= 0.92 mm on {peak_ok} of 20 seeds"
    );
    assert!(
        seeds_ok >= 16,
        "every dwell < 0.05 mm on {seeds_ok} of 20 seeds"
    );
    assert!(dwells_ok + 4 >= dwells, "{dwells_ok} of {dwells} dwells");
}
