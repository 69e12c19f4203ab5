//! The axes' estimator updates spread over the periods
//! (`LawOptions::estimation_stride` = 2 on two axes: one axis's RLS per
//! period, each at 2 Ts; and 8: each axis's every 8th period), judged in the closed loop against the same law
//! with every estimator updated every period, for the paper's law and
//! for `diarc-robust`, on rigs and seeds that nothing was chosen on: the
//! nominal rig (`Rig::paper_like()`) on noise seeds 61-66 and 10 draws of
//! `RigFamily::paper()` with family seed 717 under noise seed 12, each on
//! sine-0.25, sine-0.5 and multisine (docs/cost.md, "Estimator updates
//! spread over the axes").
//!
//! Release only (about 550 closed-loop runs): `scripts/test.sh` runs it
//! with `--release`.

use diarc::extended::ExtendedConfig;
use pneu::controllers::ControllerConfig;
use pneu::family::RigFamily;
use pneu::metrics::{median, Metrics};
use pneu::runner::{run_all, ControllerSpec, RigSpec, RunOptions};
use pneu::scenario::{Delay, Scenario};
use pneu_model::RigConfig;

const SINES: [&str; 3] = ["sine-0.25", "sine-0.5", "multisine"];

fn with_stride(mut cfg: ExtendedConfig<f64, 2>, stride: u32, label: &str) -> ControllerSpec {
    cfg.law.estimation_stride = stride;
    ControllerSpec::Two(
        Box::new(ControllerConfig::Extended(Box::new(cfg))),
        format!("{label} stride {stride}"),
    )
}

/// The jobs: every (rig, seed, sine) of the judgement, for `spec`.
fn jobs(spec: &ControllerSpec) -> Vec<RunOptions> {
    let mut out = Vec::new();
    for seed in 61..=66 {
        for n in SINES {
            let mut o = RunOptions::new(Scenario::preset(n).unwrap(), spec.clone());
            o.seed = seed;
            out.push(o);
        }
    }
    let nominal = RigConfig::<f64, 2>::paper_like();
    let fam = RigFamily::paper();
    for k in 0..10 {
        let d = fam.sample(&nominal, 717, k).unwrap();
        for n in SINES {
            let mut sc = Scenario::preset(n).unwrap();
            sc.delay = Delay::all(d.delay);
            let mut o = RunOptions::new(sc, spec.clone());
            o.rig = RigSpec::Two(Box::new(d.config), format!("draw {k}"));
            o.seed = 12;
            out.push(o);
        }
    }
    out
}

fn metrics(spec: &ControllerSpec) -> Vec<Metrics> {
    run_all(&jobs(spec), |_, _, _| {})
        .into_iter()
        .map(|r| r.metrics.expect("the run completes"))
        .collect()
}

/// Per run: (L2[sigma], L2[e] of the worse axis, max|sigma|, valve at a
/// limit, mean |du|, air).
fn figures(m: &Metrics) -> [f64; 6] {
    [
        m.l2_sigma,
        m.l2_e[0].max(m.l2_e[1]),
        m.max_sigma,
        m.valve.at_limit_fraction,
        m.valve.mean_abs_du,
        m.valve.air_g_per_s,
    ]
}

const NAMES: [&str; 6] = [
    "L2[sigma] mm",
    "L2[e] worse axis mm",
    "max|sigma| mm",
    "valve at a limit",
    "mean |du| V",
    "air g/s",
];

/// Medians of the figures over the runs, and the median over the runs of
/// each figure's ratio (strided / every period).
fn compare(label: &str, every: &[Metrics], strided: &[Metrics]) -> ([f64; 6], [f64; 6], [f64; 6]) {
    let a: Vec<[f64; 6]> = every.iter().map(figures).collect();
    let b: Vec<[f64; 6]> = strided.iter().map(figures).collect();
    let med = |v: &[[f64; 6]], k: usize| median(v.iter().map(|f| f[k]).collect());
    let ratio = |k: usize| {
        median(
            a.iter()
                .zip(&b)
                .filter(|(x, _)| x[k] > 0.0)
                .map(|(x, y)| y[k] / x[k])
                .collect(),
        )
    };
    let ma: [f64; 6] = core::array::from_fn(|k| med(&a, k));
    let mb: [f64; 6] = core::array::from_fn(|k| med(&b, k));
    let mr: [f64; 6] = core::array::from_fn(ratio);
    for k in 0..6 {
        let r: Vec<f64> = a
            .iter()
            .zip(&b)
            .filter(|(x, _)| x[k] > 0.0)
            .map(|(x, y)| y[k] / x[k])
            .collect();
        let lo = r.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = r.iter().copied().fold(0.0, f64::max);
        println!(
            "{label}: {:<20} median every period {:.4}, strided {:.4}, ratio per run: median {:.3}, range {lo:.3}-{hi:.3}",
            NAMES[k], ma[k], mb[k], mr[k]
        );
    }
    (ma, mb, mr)
}

/// The law with `stride` against the same law with every estimator
/// updated every period, on the judgement's rigs and seeds: over the runs,
/// the median of each run's ratio (strided / every period) of every figure
/// within 5 %, the strided law's median errors at most 5 % above the
/// other's, its median valve activity within 3 %.
fn judge(cfg: ExtendedConfig<f64, 2>, label: &str, stride: u32) {
    let every = metrics(&with_stride(cfg, 1, label));
    let strided = metrics(&with_stride(cfg, stride, label));
    let (ma, mb, mr) = compare(&format!("{label}, stride {stride}"), &every, &strided);
    for k in 0..6 {
        assert!(
            (0.95..=1.05).contains(&mr[k]),
            "{label}, stride {stride}: {}: median ratio {}",
            NAMES[k],
            mr[k]
        );
    }
    for k in 0..3 {
        assert!(
            mb[k] <= 1.05 * ma[k],
            "{label}, stride {stride}: {}: median {} against {}",
            NAMES[k],
            mb[k],
            ma[k]
        );
    }
    for k in 3..6 {
        assert!(
            (mb[k] - ma[k]).abs() <= 0.03 * ma[k],
            "{label}, stride {stride}: {}: median {} against {}",
            NAMES[k],
            mb[k],
            ma[k]
        );
    }
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release only: scripts/test.sh runs it with --release"
)]
fn paper_law_with_one_axis_adapting_per_period() {
    judge(ExtendedConfig::paper(), "paper", 2);
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release only: scripts/test.sh runs it with --release"
)]
fn robust_law_with_one_axis_adapting_per_period() {
    judge(ExtendedConfig::robust(), "diarc-robust", 2);
}

/// Stride 8: each axis's estimators at 125 Hz, three of four periods
/// without an RLS update.
#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release only: scripts/test.sh runs it with --release"
)]
fn paper_law_with_stride_8() {
    judge(ExtendedConfig::paper(), "paper", 8);
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release only: scripts/test.sh runs it with --release"
)]
fn robust_law_with_stride_8() {
    judge(ExtendedConfig::robust(), "diarc-robust", 8);
}
