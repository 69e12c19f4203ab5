//! `diarc-robust` (`ExtendedConfig::robust()`: the law with desired
//! compensation, the theta1 estimator held below 2 mm/s, integral action,
//! the valve governor on the pressure loop's robust gain, the fast
//! compensation's rate and (from its own threshold) K_sigma, dc1_hat
//! reversed at the reference's turns and released at every breakaway,
//! gains tuned for a family of rigs around `paper_like()`), judged on what
//! its tuning and choices never saw: the nominal rig on noise seeds 1-10,
//! and 20 rigs drawn from the family with seeds 383 and 393 and noise
//! seeds 8-10 (the tuning used draws of seed 101 and noise seed 1; the
//! layers, the governor, the estimator's gate, beta and K_sigma were
//! chosen on the development draws of seeds 202-909 and 333-353 under
//! noise seeds 5-7 and on the nominal rig's noise seeds 11-60). Seeds 303,
//! 313, 323, 363 and 373, which judged earlier candidates, are run as
//! well. The plain law's family gains (`DiarcConfig::robust()`), the
//! `diarc-robust` before the layers (`docs/data/robust_previous.json`),
//! the one before the governed fast rate
//! (`docs/data/robust_slip_release.json`) and the one before the
//! estimator's gate and the governed K_sigma
//! (`docs/data/robust_governed_rate.json`) are counted beside it. Every
//! table row has the valve's activity beside the errors.
//!
//! Release only (about 1,000 closed-loop runs): `scripts/test.sh` runs
//! `cargo test --release --test robust`.

use diarc::DiarcConfig;
use pneu::controllers::ControllerKind;
use pneu::family::RigFamily;
use pneu::metrics::Metrics;
use pneu::runner::{run_all, ControllerSpec, RigSpec, RunOptions};
use pneu::scenario::{Delay, Scenario};
use pneu_model::RigConfig;
use std::path::Path;

/// The previous `diarc-robust` (the gains of the tuning without integral
/// action, the governor's floor at 0.3, no reversal or slip release).
fn previous() -> ControllerSpec {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/data/robust_previous.json");
    pneu::files::load_controller(&path).unwrap()
}

/// The `diarc-robust` before this one (integral action, reversal and slip
/// release; the governor on the pressure loop's robust gain only, engaged
/// with >= 3 reversals per second).
fn slip_release() -> ControllerSpec {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/data/robust_slip_release.json");
    pneu::files::load_controller(&path).unwrap()
}

/// The `diarc-robust` before this one (the governed fast rate; beta 0.26,
/// K_sigma 7 300 N/m, the theta1 estimator never held, K_sigma not
/// governed).
fn governed_rate() -> ControllerSpec {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/data/robust_governed_rate.json");
    pneu::files::load_controller(&path).unwrap()
}

const SINES: [&str; 3] = ["sine-0.25", "sine-0.5", "multisine"];

/// (draws meeting the paper's L2[e] and L2[sigma] figures on all three
/// sines without a limit cycle, draws with a limit cycle, draws with the
/// valve at a limit in >= 15 % of the periods on some sine, diverged runs)
/// on the 20 held-out draws of family seed 303, noise seed 8.
fn family_counts(spec: ControllerSpec, label: &str) -> (usize, usize, usize, usize) {
    let (meets, cycling, busy, diverged) = family_run(spec, label, 303, 8);
    (meets, cycling.len(), busy, diverged)
}

/// As [`family_counts`] on 20 draws of `family_seed` under `noise_seed`,
/// with the limit-cycling draws listed.
fn family_run(
    spec: ControllerSpec,
    label: &str,
    family_seed: u64,
    noise_seed: u64,
) -> (usize, Vec<usize>, usize, usize) {
    let nominal = RigConfig::<f64, 2>::paper_like();
    let fam = RigFamily::paper();
    let mut jobs = Vec::new();
    for k in 0..20 {
        let d = fam.sample(&nominal, family_seed, k).unwrap();
        for n in SINES {
            let mut sc = Scenario::preset(n).unwrap();
            sc.delay = Delay::all(d.delay);
            let mut o = RunOptions::new(sc, spec.clone());
            o.rig = RigSpec::Two(Box::new(d.config), format!("draw {k}"));
            o.seed = noise_seed;
            jobs.push(o);
        }
    }
    let res = run_all(&jobs, |_, _, _| {});
    let (mut meets, mut cycles, mut busy, mut diverged) = (0, Vec::new(), 0, 0);
    for (k, c) in res.chunks(3).enumerate() {
        let (mut ok, mut cyc, mut lim) = (true, false, false);
        let mut row = String::new();
        for r in c {
            let Some(m) = r.metrics.as_ref() else {
                diverged += 1;
                ok = false;
                continue;
            };
            let p = &r.options.scenario.paper;
            let l2 = p.l2_e.unwrap();
            ok &= m.l2_e[0] <= l2[0] && m.l2_e[1] <= l2[1] && m.l2_sigma <= p.l2_sigma.unwrap();
            cyc |= m.limit_cycle_s > 0.0;
            lim |= m.valve.at_limit_fraction >= 0.15;
            row += &format!(
                " | {} L2[e] {:.2}/{:.2} L2[sig] {:.2} limit {:.0} % air {:.1} g/s cycle {:.1} s",
                r.options.scenario.name,
                m.l2_e[0],
                m.l2_e[1],
                m.l2_sigma,
                100.0 * m.valve.at_limit_fraction,
                m.valve.air_g_per_s,
                m.limit_cycle_s
            );
        }
        let ok = ok && !cyc;
        println!(
            "{label} draw {k:>2}{}{row}",
            if ok { " meets" } else { "      " }
        );
        meets += usize::from(ok);
        if cyc {
            cycles.push(k);
        }
        busy += usize::from(lim);
    }
    println!("{label} (family seed {family_seed}, noise seed {noise_seed}): meets the paper's L2 figures on {meets}/20, limit cycles on {cycles:?}, valve at a limit >= 15 % on {busy}, diverged runs {diverged}");
    (meets, cycles, busy, diverged)
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release only: scripts/test.sh runs it with --release"
)]
fn robust_gains_over_held_out_family_draws() {
    let (meets, cycles, busy, diverged) =
        family_counts(ControllerKind::DiarcRobust.into(), "diarc-robust");
    let (plain_meets, plain_cycles, plain_busy, plain_diverged) = family_counts(
        ControllerSpec::diarc(DiarcConfig::robust()),
        "plain robust()",
    );
    let (tuned_meets, tuned_cycles, _, _) =
        family_counts(ControllerSpec::diarc(DiarcConfig::tuned()), "tuned");
    // Measured: diarc-robust meets the L2 figures on 18/20, with no limit
    // cycle and the valve at a limit < 15 % on every draw (the one before
    // the estimator's gate and the governed K_sigma: 17/20, worst run
    // 6.3 %; the one before the governed fast rate: 16/20, 13.0 %, draw
    // 17's sine-0.25): the bar (15/20, no limit cycle, < 15 %) is
    // met. The one before the layers: 16/20, worst run 7.7 %. The plain law's family gains (DiarcConfig::robust()): 10/20,
    // 1 limit cycle, 3 busy; tuned() 2/20 and 12 draws that limit-cycle.
    assert_eq!(diverged, 0);
    assert!(meets >= 15, "diarc-robust meets on {meets}/20");
    assert_eq!(cycles, 0, "diarc-robust limit-cycles on {cycles} draws");
    assert_eq!(busy, 0, "diarc-robust busy valve on {busy} draws");
    assert_eq!(plain_diverged, 0);
    assert!(plain_meets >= 10 && plain_cycles <= 1 && plain_busy <= 3);
    assert!(meets >= plain_meets + 5);
    assert!(tuned_meets <= 3 && tuned_cycles >= 10);
}

/// `diarc-robust` on 20 draws of `family_seed` under `noise`: no diverged
/// run, no limit cycle, no draw >= 15 % at a limit; the draws meeting the
/// L2 figures.
fn clean_family_meets(family_seed: u64, noise: u64) -> usize {
    let (meets, cycling, busy, diverged) = family_run(
        ControllerKind::DiarcRobust.into(),
        "diarc-robust",
        family_seed,
        noise,
    );
    assert_eq!(diverged, 0);
    assert_eq!(busy, 0, "noise seed {noise}");
    assert!(cycling.is_empty(), "noise seed {noise}: {cycling:?}");
    meets
}

/// A second held-out family seed, 313 (noise seeds 8, 9, 10), first run
/// to judge the previous `diarc-robust`: that one met the L2 figures on 15
/// of 20 draws under each seed, but draw 7 (118 / 154 Hz valves, a period
/// of delay) had a 22-28 Hz stick-slip limit cycle of 0.2-0.4 s on one
/// sine under each seed. `diarc-robust` meets on 18 draws under each seed
/// (the one of the governed fast rate 19) and nothing limit-cycles (its slip release is what removes draw 7's
/// cycle: docs/family.md, "The fast compensation released at every
/// breakaway"); worst run 6.1 % at a limit.
#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release only: scripts/test.sh runs it with --release"
)]
fn robust_gains_on_a_second_held_out_family_seed() {
    for noise in [8, 9, 10] {
        let meets = clean_family_meets(313, noise);
        assert!(meets >= 18, "noise seed {noise}: {meets}/20");
        let (old_meets, old_cycling, _, _) = family_run(previous(), "previous", 313, noise);
        assert_eq!(old_cycling, [7], "noise seed {noise}");
        assert!(meets >= old_meets + 3, "noise seed {noise}");
    }
}

/// A third held-out family seed, 323, which judged the `diarc-robust`
/// before this one (noise seeds 8, 9, 10): `diarc-robust` meets the L2
/// figures on 18 of 20 draws under each seed (as did that one; the one
/// before the layers 17, 17, 15), nothing limit-cycles and no draw keeps
/// the valve at a limit in >= 15 % of the periods (worst run 6.1 %;
/// that one 11.4 %).
#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release only: scripts/test.sh runs it with --release"
)]
fn robust_gains_on_a_third_held_out_family_seed() {
    for noise in [8, 9, 10] {
        let meets = clean_family_meets(323, noise);
        assert!(meets >= 17, "noise seed {noise}: {meets}/20");
        let (old_meets, _, _, _) = family_run(previous(), "previous", 323, noise);
        assert!(meets >= old_meets, "noise seed {noise}");
    }
}

/// Seeds 363 and 373, which judged the `diarc-robust` of the governed
/// fast rate (noise seeds 8, 9, 10): `diarc-robust` meets the L2 figures
/// on 19 of 20 draws of each under every noise seed (as did that one),
/// nothing limit-cycles and no draw keeps the valve at a limit in >= 15 %
/// of the periods (worst run 7.1 %). Seed 353 shows what the governed
/// fast rate removed: there the one before it limit-cycles on draw 14's
/// multisine for 0.4-0.5 s under every noise seed; `diarc-robust` does
/// not.
#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release only: scripts/test.sh runs it with --release"
)]
fn robust_gains_on_two_fresh_held_out_family_seeds() {
    for noise in [8, 9, 10] {
        for fs in [363, 373] {
            let meets = clean_family_meets(fs, noise);
            assert!(meets >= 18, "{fs}, noise seed {noise}: {meets}/20");
        }
        let meets = clean_family_meets(353, noise);
        assert!(meets >= 15, "353, noise seed {noise}: {meets}/20");
        let (_, old_cycling, _, _) = family_run(slip_release(), "slip release", 353, noise);
        assert_eq!(old_cycling, [14], "noise seed {noise}");
    }
}

/// Two fresh held-out family seeds, 383 and 393, that no tuning, choice or
/// earlier judgement saw (noise seeds 8, 9, 10): `diarc-robust` meets the
/// L2 figures on 17 and 19 of 20 draws under every noise seed, nothing
/// limit-cycles and no draw keeps the valve at a limit in >= 15 % of the
/// periods. The one before it (`robust_governed_rate.json`) meets on 16
/// and 17-18.
#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release only: scripts/test.sh runs it with --release"
)]
fn robust_gains_on_the_fresh_held_out_family_seeds_383_and_393() {
    for noise in [8, 9, 10] {
        let a = clean_family_meets(383, noise);
        let b = clean_family_meets(393, noise);
        assert!(a >= 17 && b >= 19, "noise seed {noise}: {a}/20, {b}/20");
        let (old_a, _, _, _) = family_run(governed_rate(), "governed rate", 383, noise);
        let (old_b, _, _, _) = family_run(governed_rate(), "governed rate", 393, noise);
        assert!(a >= old_a && b >= old_b, "noise seed {noise}");
    }
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release only: scripts/test.sh runs it with --release"
)]
fn robust_gains_on_the_nominal_rig() {
    let names = [
        "sine-0.25",
        "sine-0.5",
        "multisine",
        "smooth-step",
        "disturbance",
    ];
    let mut jobs = Vec::new();
    for n in names {
        for seed in 1..=10u64 {
            let mut o = RunOptions::new(
                Scenario::preset(n).unwrap(),
                ControllerSpec::from(ControllerKind::DiarcRobust),
            );
            o.seed = seed;
            jobs.push(o);
        }
    }
    let res = run_all(&jobs, |_, _, _| {});
    for c in res.chunks(10) {
        let name = c[0].options.scenario.name.clone();
        let p = c[0].options.scenario.paper;
        let m: Vec<&Metrics> = c
            .iter()
            .map(|r| r.metrics.as_ref().expect("completed"))
            .collect();
        let med = |f: &dyn Fn(&Metrics) -> f64| {
            let mut v: Vec<f64> = m.iter().map(|x| f(x)).collect();
            v.sort_by(f64::total_cmp);
            (0.5 * (v[4] + v[5]), v[9])
        };
        let l2e = [med(&|x| x.l2_e[0]), med(&|x| x.l2_e[1])];
        let l2s = med(&|x| x.l2_sigma);
        let maxs = med(&|x| x.max_sigma);
        let lim = med(&|x| x.valve.at_limit_fraction);
        let air = med(&|x| x.valve.air_g_per_s);
        println!(
            "{name:<12} median/worst: L2[e] {:.3}/{:.3} and {:.3}/{:.3}, L2[sigma] {:.3}/{:.3}, max|sigma| {:.2}/{:.2}, at limit {:.1}/{:.1} %, air {:.2}/{:.2} g/s (paper: {:?} {:?} {:?})",
            l2e[0].0, l2e[0].1, l2e[1].0, l2e[1].1, l2s.0, l2s.1, maxs.0, maxs.1,
            100.0 * lim.0, 100.0 * lim.1, air.0, air.1, p.l2_e, p.l2_sigma, p.max_sigma
        );
        // The smooth valve (issue 16): air <= 8 g/s and at a limit < 10 %
        // of the periods on every run of every scenario (measured 2.2-4.0
        // g/s and 0.6-2.6 %; the paper's gains: 24 g/s and 96 %).
        assert!(air.1 <= 8.0, "{name}: air {}", air.1);
        assert!(lim.1 < 0.10, "{name}: at limit {}", lim.1);
        // The paper's L2 figures on the sines: the median over the seeds
        // within the figure and the worst seed within 1.25x of it (issue
        // 16, SPEC E8).
        if let (Some(e), Some(s)) = (p.l2_e, p.l2_sigma) {
            for (axis, v) in l2e.iter().enumerate() {
                assert!(
                    v.0 <= e[axis] && v.1 <= 1.25 * e[axis],
                    "{name}: L2[e{}]",
                    axis + 1
                );
            }
            assert!(l2s.0 <= s && l2s.1 <= 1.25 * s, "{name}: L2[sigma]");
        }
        // The peak figures the same way on every sine. Measured on
        // sine-0.25: max|e| 1.09 / 1.20 mm (worst 1.20 / 1.24) against
        // 1.31 / 1.40, max|sigma| 0.74 (0.85) against 1.05 (before the
        // layers 2.11 / 2.16 and 1.20, from the piston sticking at the
        // turns; the reversal meets them).
        if let (Some(e), Some(s)) = (p.max_e, p.max_sigma) {
            let maxe = [med(&|x| x.max_e[0]), med(&|x| x.max_e[1])];
            for (axis, v) in maxe.iter().enumerate() {
                assert!(
                    v.0 <= e[axis] && v.1 <= 1.25 * e[axis],
                    "{name}: max|e{}| {v:?}",
                    axis + 1
                );
            }
            assert!(
                maxs.0 <= s && maxs.1 <= 1.25 * s,
                "{name}: max|sigma| {maxs:?}"
            );
        }
        // The smooth step and the load phase (issue 16): every dwell ends
        // with |sigma| < 0.05 mm on at least 9 of 10 seeds, max|sigma| at
        // most 0.92 mm (median), the load phase's L2[sigma] at most 0.3 mm
        // (median). Measured: 9 / 10, 0.53 mm (worst 0.62) and 0.27 mm.
        // The diarc-robust before the estimator's gate and the governed
        // K_sigma: 7 / 10, 1.41 mm and 0.38 mm (the theta1 estimator
        // drifted at its rate limit through every dwell, so that each move
        // started with A_f_hat 30-70 N off on the two axes in opposite
        // directions and the axes broke away 10 ms apart; docs/family.md).
        if name == "smooth-step" {
            let ok = m
                .iter()
                .filter(|x| x.end_of_dwell.as_ref().is_some_and(|d| d.max_mm < 0.05))
                .count();
            println!("{name:<12} end of dwell < 0.05 mm on {ok}/10");
            assert!(ok >= 9, "{name}: end of dwell on {ok}/10");
            assert!(maxs.0 <= 0.92, "{name}: max|sigma| {maxs:?}");
        }
        if name == "disturbance" {
            let lp = med(&|x| x.load_phase.as_ref().map_or(f64::NAN, |l| l.l2_sigma_mm));
            println!("{name:<12} load-phase L2[sigma] {lp:?}");
            assert!(lp.0 <= 0.3, "{name}: load phase {lp:?}");
        }
    }
}
