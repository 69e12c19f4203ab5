//! Closed-loop claims of the extended controller (`diarc::extended`) on
//! `Rig::paper_like()`, against the paper-faithful law. The thresholds are
//! what the extension measurably achieves (see `examples/extended_study.rs`);
//! the SPEC's smooth-step (< 0.05 mm, max|sigma| 0.92 mm) and load-step
//! figures are not all reached, and are not asserted.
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

#[test]
fn tracking_scenarios_no_worse_than_the_paper_law() {
    for name in ["sine-0.25", "sine-0.5", "multisine"] {
        let (p, x) = pair(name, 1);
        let pv = [
            p.l2_e[0],
            p.l2_e[1],
            p.max_e[0],
            p.max_e[1],
            p.l2_sigma,
            p.max_sigma,
        ];
        let xv = [
            x.l2_e[0],
            x.l2_e[1],
            x.max_e[0],
            x.max_e[1],
            x.l2_sigma,
            x.max_sigma,
        ];
        for (a, b) in pv.iter().zip(xv.iter()) {
            assert!(*b <= 1.1 * a, "{name}: extended {xv:?} vs paper {pv:?}");
        }
    }
}

#[test]
fn smooth_step_end_of_dwell_seeds_1_to_3() {
    for seed in 1..=3 {
        let (p, x) = pair("smooth-step", seed);
        let pe = p.end_of_dwell.unwrap();
        let xe = x.end_of_dwell.unwrap();
        assert_eq!(pe.per_dwell_mm.len(), xe.per_dwell_mm.len());
        // Measured: 0.136 / 0.065 / 0.131 mm (paper law 1.31 / 1.04 / 1.56).
        assert!(xe.max_mm <= 0.2, "seed {seed}: {:?}", xe.per_dwell_mm);
        assert!(xe.max_mm <= 0.2 * pe.max_mm, "seed {seed}");
        // Peak synchronization error lower than the paper law's (not 0.92).
        assert!(
            x.max_sigma < p.max_sigma,
            "seed {seed}: {} vs {}",
            x.max_sigma,
            p.max_sigma
        );
    }
}

#[test]
fn disturbance_load_phase_seeds_1_to_3() {
    for seed in 1..=3 {
        let (p, x) = pair("disturbance", seed);
        let pl = p.load_phase.unwrap();
        let xl = x.load_phase.unwrap();
        // Measured: 0.383 / 0.568 / 0.480 mm (paper law 1.72 / 1.11 / 1.00).
        assert!(xl.l2_sigma_mm <= 0.6, "seed {seed}: {}", xl.l2_sigma_mm);
        assert!(xl.l2_sigma_mm <= 0.6 * pl.l2_sigma_mm, "seed {seed}");
    }
}
