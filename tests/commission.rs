//! `pneu commission` on a rig the shipped gains do not fit: the paper-like
//! rig with an 80 Hz valve (damping 0.7) and one period of measurement
//! delay. The commissioning sees it only through measure / apply
//! (`SimulatedRig`); the result is judged on the true rig with noise seeds
//! the tuning never saw. The last test commissions each of the 20 held-out
//! family draws the same way and judges them beside `diarc-robust` with
//! three noise seeds.
//!
//! Release only (an identification and a tuning over a family of rigs take
//! about a minute there, the 20 draws about 7 minutes on 2 cores, far
//! longer in a debug build): `scripts/test.sh` runs `cargo test --release
//! --test commission`.

use diarc::DiarcConfig;
use pneu::axis_io::SimulatedRig;
use pneu::commission::{commission, CommissionOptions};
use pneu::controllers::{ControllerConfig, ControllerKind};
use pneu::metrics::Metrics;
use pneu::runner::{run_all, ControllerSpec, RigSpec, RunOptions};
use pneu::scenario::{Delay, Scenario};
use pneu_model::RigConfig;

fn slow_valve() -> RigConfig<f64, 2> {
    let mut r = RigConfig::<f64, 2>::paper_like();
    for a in r.axes.iter_mut() {
        a.valve_frequency = 80.0;
        a.valve_damping = 0.7;
    }
    r
}

/// Median over noise seeds 11-15 of each scenario's (L2[sigma], at-limit
/// fraction, limit-cycle s) on the true rig with one period of delay.
fn judge(spec: ControllerSpec) -> Vec<(String, f64, f64, f64)> {
    let mut jobs = Vec::new();
    for n in ["sine-0.25", "sine-0.5", "multisine"] {
        for seed in 11..=15u64 {
            let mut sc = Scenario::preset(n).unwrap();
            sc.delay = Delay::all(1);
            let mut o = RunOptions::new(sc, spec.clone());
            o.rig = RigSpec::Two(Box::new(slow_valve()), "80 Hz + delay".into());
            o.seed = seed;
            jobs.push(o);
        }
    }
    let res = run_all(&jobs, |_, _, _| {});
    res.chunks(5)
        .map(|c| {
            let m: Vec<&Metrics> = c
                .iter()
                .map(|r| r.metrics.as_ref().expect("completed"))
                .collect();
            let med = |f: &dyn Fn(&Metrics) -> f64| {
                let mut v: Vec<f64> = m.iter().map(|x| f(x)).collect();
                v.sort_by(f64::total_cmp);
                v[2]
            };
            (
                c[0].options.scenario.name.clone(),
                med(&|x| x.l2_sigma),
                med(&|x| x.valve.at_limit_fraction),
                med(&|x| x.limit_cycle_s),
            )
        })
        .collect()
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release only: scripts/test.sh runs it with --release"
)]
fn commissioning_a_slow_valve_with_delay() {
    let truth = slow_valve();
    let mut io = SimulatedRig::new(truth, 3, 1).unwrap();
    let opts = CommissionOptions {
        draws: 2,
        iterations: 30,
        ..CommissionOptions::default()
    };
    let r = commission(&mut io, &truth, &opts).unwrap();
    println!("{}", r.render());
    // The tuning ran without the valve governor; the result carries
    // diarc-robust's, attached afterwards.
    assert!(r.tune.extension.is_some_and(|e| e.governor.is_none()));
    // diarc-robust is the better configuration on this rig for the test's
    // budget (30 iterations over 2 draws): the tuning runs without the
    // governor, where diarc-robust's gains limit-cycle (79-87 % at a
    // limit), and reaches gains that, with the governor attached, score
    // 60.0 on the tuning's rigs against diarc-robust's 14.4. So step 4
    // keeps diarc-robust's gains and step 5 does not run. (With the
    // diarc-robust before the estimator's gate and the governed K_sigma,
    // the tuned gains won both steps: 0.38 / 0.30 / 0.39 mm at 0.3-0.7 %
    // at a limit; docs/family.md.)
    match r.controller() {
        ControllerConfig::Extended(e) => {
            assert_eq!(
                e.governor,
                diarc::extended::ExtendedConfig::<f64, 2>::robust().governor
            );
            assert_eq!(
                e.inner,
                diarc::extended::ExtendedConfig::<f64, 2>::robust().inner
            );
        }
        _ => panic!("an extended controller"),
    }
    let g = r.governed.as_ref().expect("judged with the governor");
    assert!(g.start_kept && g.tuned_objective > g.start_objective);
    assert!(r.start_kept() && r.verification.is_none());
    // Identified: the dead time exactly, the valve within 15 %.
    assert_eq!(r.identified.dead_time(), 1);
    for a in &r.identified.axes {
        assert!((a.valve_frequency.value / 80.0 - 1.0).abs() < 0.15);
    }
    // The family is centred on the identified rig and tuned over.
    assert_eq!(r.rigs.len(), 3);
    assert_eq!(r.tune.per_rig.len(), 3);
    assert!(r.tune.objective < r.tune.start_objective);
    // Judged on the true rig, held-out seeds: better than the shipped
    // tuned() (which limit-cycles there) in L2[sigma] and valve activity.
    let commissioned = judge(ControllerSpec::Two(
        Box::new(r.controller()),
        "commissioned".into(),
    ));
    let shipped = judge(ControllerSpec::diarc(DiarcConfig::tuned()));
    let robust = judge(ControllerKind::DiarcRobust.into());
    for (name, s, lim, cyc) in &robust {
        println!(
            "{name}: diarc-robust L2[sigma] {s:.3} mm, at limit {:.1} %, limit cycle {cyc:.2} s",
            lim * 100.0
        );
    }
    // The commissioned configuration is diarc-robust's (tuned for a family
    // that reaches down to 80 Hz, but not on both axes with a delay): its
    // governor holds the valve near 6 % at a limit here with 0.0-0.35 s of
    // limit cycle a run and L2[sigma] within 1.1x the paper's figures 0.48
    // / 0.49 / 0.52 (measured 0.32-0.47 mm; the diarc-robust before it
    // 0.31-0.50 mm with 0.0-0.7 s; before the governor lowered the fast
    // compensation's rate, 22-24 % and 11-13 s).
    let figures = [0.48, 0.49, 0.52];
    for (((name, s_c, lim_c, cyc_c), (_, s_r, lim_r, cyc_r)), fig) in
        commissioned.iter().zip(&robust).zip(figures)
    {
        assert_eq!((s_c, lim_c, cyc_c), (s_r, lim_r, cyc_r), "{name}");
        assert!(*lim_c < 0.1, "{name}: at limit {lim_c}");
        assert!(*cyc_c < 0.5, "{name}: limit cycle {cyc_c} s");
        assert!(
            *s_c <= 1.1 * fig,
            "{name}: L2[sigma] {s_c} vs the paper's {fig}"
        );
    }
    for ((name, s_c, lim_c, cyc_c), (_, s_t, lim_t, cyc_t)) in commissioned.iter().zip(&shipped) {
        println!(
            "{name}: commissioned L2[sigma] {s_c:.3} mm, at limit {:.1} %, limit cycle {cyc_c:.2} s; tuned() {s_t:.3} mm, {:.1} %, {cyc_t:.2} s",
            lim_c * 100.0,
            lim_t * 100.0
        );
        assert!(s_c < s_t, "{name}: L2[sigma]");
        assert!(lim_c < lim_t, "{name}: at-limit fraction");
    }
    // The report names the family and carries the paper's figures.
    let text = r.render();
    assert!(text.contains("draws around the identified rig"));
    assert!(text.contains("paper's figures"));
    assert_eq!(r.json()["schema"], "pneu.commission/1");
}

/// Step 5 keeps the start's gains when the rig says they are better: a
/// commissioning whose written gains are replaced by the paper's (which
/// run the valve bang-bang on the nominal rig) before the verification.
#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release only: scripts/test.sh runs it with --release"
)]
fn the_verification_on_the_rig_falls_back_to_the_start() {
    use pneu::commission::{commission_identified, verify_commissioned};
    use pneu::identify::identify;
    use pneu::tune::Hooks;
    let truth = RigConfig::<f64, 2>::paper_like();
    let mut io = SimulatedRig::new(truth, 5, 0).unwrap();
    let opts = CommissionOptions {
        draws: 1,
        iterations: 1,
        ..CommissionOptions::default()
    };
    let id = identify(&mut io, &truth, &opts.identify).unwrap();
    let mut r = commission_identified(id, &truth, &opts, &Hooks::default()).unwrap();
    let g = r.governed.as_mut().expect("a governor");
    g.start_kept = false;
    g.config = DiarcConfig::paper();
    let start_runs = g.other_runs.len();
    verify_commissioned(
        &mut io,
        &truth,
        &mut r,
        opts.verify.as_ref().unwrap(),
        &opts.weights,
    )
    .unwrap();
    let v = r.verification.as_ref().unwrap();
    println!("{}", r.render());
    let at_limit = |c: usize| {
        v.candidates[c]
            .runs
            .iter()
            .map(|x| x.metrics.as_ref().unwrap().valve.at_limit_fraction)
            .fold(0.0, f64::max)
    };
    // The paper's gains at a limit most of the time (measured 73-74 % with
    // diarc-robust's layers), the start's not (1.5-2.1 %).
    assert!(at_limit(0) > 0.6 && at_limit(1) < 0.1);
    assert!(v.start_kept && r.start_kept());
    // What is written is the incumbent, diarc-robust itself (the tuning
    // started from `ExtendedConfig::commissioning_start()`).
    match r.controller() {
        ControllerConfig::Extended(e) => {
            assert_eq!(*e, diarc::extended::ExtendedConfig::robust());
            assert_eq!(e.governor, opts.governor);
            assert_ne!(e.inner, r.tune.options.start);
        }
        _ => panic!("an extended controller"),
    }
    // The predicted rows are the incumbent's runs on the tuning's rigs.
    assert_eq!(r.runs().len(), start_runs);
    assert!(r.json()["start_kept"].as_bool().unwrap());
    assert!(r.render().contains("the start's gains are written"));
}

/// Two held-out draws of the family the commissioning is judged on (seed 303,
/// noise seed 8; docs/family.md), commissioned through their interface
/// (identification noise seed 3): on draw 16 (valves 80 / 179 Hz, a period
/// of delay) the tuned gains score better on the identified family than
/// `diarc-robust`'s but worse on the rig, and the verification on the rig
/// keeps `diarc-robust`'s; on draw 17 (94 / 106 Hz, a period of delay) the
/// tuned gains are better on the rig and kept. Either way the result is at
/// least as good as `diarc-robust` in L2[sigma] and at-limit on every sine
/// (within 10 % + 0.01 mm and one point; the at-limit's own spread over
/// noise seeds reaches 2 points: see the last test).
#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release only: scripts/test.sh runs it with --release"
)]
fn commissioned_is_at_least_as_good_as_diarc_robust_on_held_out_draws() {
    use pneu::family::RigFamily;
    let nominal = RigConfig::<f64, 2>::paper_like();
    for (k, start_kept) in [(16u64, true), (17, false)] {
        let d = RigFamily::paper().sample(&nominal, 303, k).unwrap();
        let mut io = SimulatedRig::new(d.config, 3, d.delay).unwrap();
        let opts = CommissionOptions {
            draws: 2,
            iterations: 30,
            ..CommissionOptions::default()
        };
        let r = commission(&mut io, &d.config, &opts).unwrap();
        assert_eq!(r.start_kept(), start_kept, "draw {k}");
        let judge = |spec: ControllerSpec| -> Vec<(f64, f64)> {
            let jobs: Vec<RunOptions> = ["sine-0.25", "sine-0.5", "multisine"]
                .iter()
                .map(|n| {
                    let mut sc = Scenario::preset(n).unwrap();
                    sc.delay = Delay::all(d.delay);
                    let mut o = RunOptions::new(sc, spec.clone());
                    o.rig = RigSpec::Two(Box::new(d.config), format!("draw {k}"));
                    o.seed = 8;
                    o
                })
                .collect();
            run_all(&jobs, |_, _, _| {})
                .iter()
                .map(|x| {
                    let m = x.metrics.as_ref().expect("completed");
                    (m.l2_sigma, m.valve.at_limit_fraction)
                })
                .collect()
        };
        let c = judge(ControllerSpec::Two(
            Box::new(r.controller()),
            "commissioned".into(),
        ));
        let robust = judge(ControllerKind::DiarcRobust.into());
        for ((s_c, l_c), (s_r, l_r)) in c.iter().zip(&robust) {
            println!(
                "draw {k}: commissioned L2[sigma] {s_c:.3} mm, at limit {:.1} %; diarc-robust {s_r:.3} mm, {:.1} %",
                100.0 * l_c,
                100.0 * l_r
            );
            assert!(*s_c <= 1.1 * s_r + 0.01, "draw {k}: L2[sigma]");
            assert!(*l_c <= l_r + 0.01, "draw {k}: at limit");
        }
    }
}

/// Issue 16 over all 20 held-out draws (family seed 303), each
/// commissioned through its interface (identification noise seed 3, the
/// test budget: 30 iterations, 2 draws), then judged with three noise
/// seeds (8, the held-out seed of `tests/robust.rs`, and 9, 10) beside
/// `diarc-robust` (docs/family.md, "The same draws under other noise
/// seeds"). Per run: no limit cycle, the valve at a limit < 15 %. Per seed:
/// the paper's L2 figures met on all 20 draws (issue 16; measured 20, 20,
/// 20; with the `diarc-robust` before the estimator's gate and the
/// governed K_sigma as start and incumbent 20, 20, 19; tuned from the
/// current `diarc-robust`'s own gains, whose K_sigma relies on the governor
/// that the tuning leaves out, 18, 18, 18).
/// Per draw and sine, "at least as good within seed noise": the median
/// over the seeds of the commissioned L2[sigma] at most 1.1x
/// `diarc-robust`'s median + 0.01 mm, and of its at-limit at most
/// `diarc-robust`'s median + its spread over the seeds (max - min, at
/// least 1 point). Measured: the largest excesses are draw 13's sine-0.5
/// (L2[sigma] 0.172 against 0.157 mm, at a limit 2.1 against 5.8 %),
/// draw 0's sine-0.25 (0.155 against 0.146 mm, 0.4 against 4.1 %) and
/// draw 14's multisine (0.047 against 0.041 mm, with less time at a
/// limit); on 10 draws (1, 4, 8-12, 15, 16, 18) the commissioned
/// configuration is `diarc-robust`.
#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release only (20 commissionings): cargo test --release --test commission"
)]
fn commissioned_on_all_twenty_held_out_draws_over_three_noise_seeds() {
    use pneu::family::RigFamily;
    const SINES: [&str; 3] = ["sine-0.25", "sine-0.5", "multisine"];
    const SEEDS: [u64; 3] = [8, 9, 10];
    let nominal = RigConfig::<f64, 2>::paper_like();
    let fam = RigFamily::paper();
    let opts = CommissionOptions {
        draws: 2,
        iterations: 30,
        ..CommissionOptions::default()
    };
    let draws: Vec<_> = (0..20)
        .map(|k| fam.sample(&nominal, 303, k).unwrap())
        .collect();
    let commissioned: Vec<ControllerSpec> = draws
        .iter()
        .enumerate()
        .map(|(k, d)| {
            let mut io = SimulatedRig::new(d.config, 3, d.delay).unwrap();
            let r = commission(&mut io, &d.config, &opts).unwrap();
            ControllerSpec::Two(Box::new(r.controller()), format!("commissioned {k}"))
        })
        .collect();
    // (L2[sigma] mm, at-limit fraction) per draw, sine, seed, [commissioned, diarc-robust]
    let mut data = vec![[[[(0.0, 0.0); 2]; SEEDS.len()]; 3]; 20];
    for (si, &seed) in SEEDS.iter().enumerate() {
        let mut jobs = Vec::new();
        for (k, d) in draws.iter().enumerate() {
            for spec in [commissioned[k].clone(), ControllerKind::DiarcRobust.into()] {
                for n in SINES {
                    let mut sc = Scenario::preset(n).unwrap();
                    sc.delay = Delay::all(d.delay);
                    let mut o = RunOptions::new(sc, spec.clone());
                    o.rig = RigSpec::Two(Box::new(d.config), format!("draw {k}"));
                    o.seed = seed;
                    jobs.push(o);
                }
            }
        }
        let res = run_all(&jobs, |_, _, _| {});
        let mut meets = 0;
        for (k, c) in res.chunks(6).enumerate() {
            let mut ok = true;
            for (j, x) in c.iter().enumerate() {
                let m = x.metrics.as_ref().expect("run completed");
                let sc = &x.options.scenario;
                data[k][j % 3][si][j / 3] = (m.l2_sigma, m.valve.at_limit_fraction);
                assert_eq!(m.limit_cycle_s, 0.0, "seed {seed} draw {k} {}", sc.name);
                assert!(m.valve.at_limit_fraction < 0.15, "seed {seed} draw {k}");
                if j < 3 {
                    println!(
                        "seed {seed} draw {k:>2} {}: commissioned L2[e] {:.2}/{:.2} L2[sigma] {:.3} mm, limit {:.1} %",
                        sc.name,
                        m.l2_e[0],
                        m.l2_e[1],
                        m.l2_sigma,
                        100.0 * m.valve.at_limit_fraction
                    );
                    let l2 = sc.paper.l2_e.unwrap();
                    ok &= m.l2_e[0] <= l2[0]
                        && m.l2_e[1] <= l2[1]
                        && m.l2_sigma <= sc.paper.l2_sigma.unwrap();
                }
            }
            meets += usize::from(ok);
        }
        println!("seed {seed}: commissioned meets the paper's L2 figures on {meets}/20");
        assert_eq!(meets, 20, "seed {seed}: {meets}/20");
    }
    let median = |mut v: [f64; 3]| {
        v.sort_by(f64::total_cmp);
        v[1]
    };
    let mut worse = Vec::new();
    for (k, per_sine) in data.iter().enumerate() {
        for (n, per_seed) in SINES.iter().zip(per_sine) {
            let pick = |c: usize, f: fn((f64, f64)) -> f64| -> [f64; 3] {
                core::array::from_fn(|s| f(per_seed[s][c]))
            };
            let (sig_c, sig_r) = (pick(0, |p| p.0), pick(1, |p| p.0));
            let (lim_c, lim_r) = (pick(0, |p| p.1), pick(1, |p| p.1));
            let spread = lim_r.iter().copied().fold(f64::MIN, f64::max)
                - lim_r.iter().copied().fold(f64::MAX, f64::min);
            println!(
                "draw {k:>2} {n}: L2[sigma] median {:.3} vs {:.3} mm; at limit median {:.1} vs {:.1} % (diarc-robust's spread {:.1})",
                median(sig_c),
                median(sig_r),
                100.0 * median(lim_c),
                100.0 * median(lim_r),
                100.0 * spread
            );
            if median(sig_c) > 1.1 * median(sig_r) + 0.01
                || median(lim_c) > median(lim_r) + spread.max(0.01)
            {
                worse.push(format!("draw {k} {n}"));
            }
        }
    }
    assert!(worse.is_empty(), "worse than diarc-robust: {worse:?}");
}
