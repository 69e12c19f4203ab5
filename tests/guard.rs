//! The sensor-fault guard (`diarc::guard`) from the runner and the CLI:
//! `--guard on` keeps a 50 ms sensor glitch from throwing the pistons, and
//! never fires on a fault-free run. (The guard's own tests, every fault
//! kind, every controller, seeds 1-20: `crates/diarc/tests/guard.rs`.)

use pneu::controllers::{ControllerKind, GuardSetting};
use pneu::runner::{run_all, RunOptions};
use pneu::scenario::Scenario;
use std::path::PathBuf;

fn file(name: &str) -> Scenario {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/faults/{name}.json"));
    Scenario::load(&p).unwrap()
}

const KINDS: [ControllerKind; 3] = [
    ControllerKind::DiarcTuned,
    ControllerKind::Pid,
    ControllerKind::DiarcExtended,
];

#[test]
fn the_guard_holds_the_pistons_through_velocity_and_pressure_glitches() {
    let clean = Scenario::preset("sine-0.25").unwrap();
    for name in [
        "velocity-nan-bursts",
        "velocity-stuck",
        "pressure-dropout",
        "velocity-spike",
        "position-spike",
        "velocity-offset",
    ] {
        // A velocity offset costs the PID up to +0.74 mm of sigma (the
        // guard's residual needs 4 periods; crates/diarc/tests/guard.rs).
        let margin = if name == "velocity-offset" { 0.8 } else { 0.5 };
        let faulty = file(name);
        let mut jobs = Vec::new();
        for seed in 1..=3 {
            for k in KINDS {
                for (sc, guard) in [
                    (&clean, GuardSetting::Off),
                    (&faulty, GuardSetting::On),
                    (&faulty, GuardSetting::Off),
                ] {
                    jobs.push(RunOptions {
                        seed,
                        guard,
                        ..RunOptions::new(sc.clone(), k)
                    });
                }
            }
        }
        let r = run_all(&jobs, |_, _, _| {});
        for c in r.chunks(3) {
            let (ok, guarded, bare) = (&c[0], &c[1], &c[2]);
            let what = format!(
                "{name}, {} seed {}",
                ok.options.controller.label(),
                ok.options.seed
            );
            let (m0, m1) = (
                ok.metrics.as_ref().unwrap(),
                guarded.metrics.as_ref().unwrap(),
            );
            let g = m1.guard.as_ref().expect("guard summary");
            assert_eq!(g.detections, 4, "{what}: one detection per glitch");
            assert_eq!(g.final_mode, "normal", "{what}");
            for i in 0..2 {
                assert!(
                    m1.max_e[i] <= m0.max_e[i] + margin,
                    "{what}: max|e{}| {} vs {}",
                    i + 1,
                    m1.max_e[i],
                    m0.max_e[i]
                );
            }
            assert!(
                m1.max_sigma <= m0.max_sigma + margin,
                "{what}: max|sigma| {} vs {}",
                m1.max_sigma,
                m0.max_sigma
            );
            assert!(bare.metrics.as_ref().unwrap().guard.is_none());
        }
        // Without the guard the NaN bursts throw the DIARC laws (measured:
        // diarc-tuned max|sigma| ~10 mm on seed 1).
        if name == "velocity-nan-bursts" {
            let bare = r[2].metrics.as_ref().unwrap();
            assert!(bare.max_sigma > 3.0, "unguarded {}", bare.max_sigma);
        }
    }
}

#[test]
fn a_lost_position_ends_in_a_controlled_stop_that_holds() {
    let sc = file("position-lost");
    let jobs: Vec<RunOptions> = KINDS
        .iter()
        .map(|k| RunOptions {
            guard: GuardSetting::On,
            ..RunOptions::new(sc.clone(), *k)
        })
        .collect();
    for r in run_all(&jobs, |_, _, _| {}) {
        let what = r.options.controller.label();
        assert!(r.outcome.completed(), "{what}: {}", r.outcome.describe());
        let g = r.metrics.as_ref().unwrap().guard.clone().unwrap();
        assert_eq!(g.final_mode, "holding", "{what}");
        assert!(g.stop.unwrap().contains("cylinder 1"), "{what}");
        let rec = &r.record;
        let k7 = 7000;
        let k_end = rec.len() - 1;
        for i in 0..2 {
            // At rest within 20 mm of where it was, and it stays there.
            let travel = (rec.x[i][k_end] - rec.x[i][k7]).abs();
            assert!(travel < 0.020, "{what}: axis {i} travelled {travel} m");
            let drift = (rec.x[i][k_end] - rec.x[i][k_end - 4000]).abs();
            assert!(
                drift < 1e-3,
                "{what}: axis {i} drifted {drift} m in the last 4 s"
            );
        }
        let sigma = (k7..=k_end)
            .map(|k| (rec.x[0][k] - rec.x[1][k]).abs())
            .fold(0.0f64, f64::max);
        assert!(sigma < 2e-3, "{what}: |x1 - x2| {sigma} m during the stop");
    }
}

#[test]
fn the_guard_never_fires_on_the_fault_free_suite() {
    let mut jobs = Vec::new();
    for seed in 1..=3 {
        for sc in Scenario::all() {
            for k in ControllerKind::suite() {
                jobs.push(RunOptions {
                    seed,
                    guard: GuardSetting::On,
                    ..RunOptions::new(sc.clone(), *k)
                });
            }
        }
    }
    for r in run_all(&jobs, |_, _, _| {}) {
        let g = r.metrics.as_ref().unwrap().guard.clone().unwrap();
        assert_eq!(
            g.detections,
            0,
            "{} {} seed {}",
            r.options.scenario.name,
            r.options.controller.label(),
            r.options.seed
        );
        assert!(r.record.guard_mode.iter().all(|m| *m == 0));
    }
}

/// The limit-cycle metric on real runs: none on the nominal sines with the
/// tuned gains; the unguarded NaN bursts throw diarc-tuned into a ~15 Hz
/// oscillation that the metric measures, and the guard prevents it.
#[test]
fn the_limit_cycle_metric_flags_the_unguarded_bursts_and_not_the_nominal_runs() {
    let mk = |sc: Scenario, guard| RunOptions {
        guard,
        ..RunOptions::new(sc, ControllerKind::DiarcTuned)
    };
    let jobs = vec![
        mk(Scenario::preset("sine-0.25").unwrap(), GuardSetting::Off),
        mk(Scenario::preset("sine-0.5").unwrap(), GuardSetting::Off),
        mk(file("velocity-nan-bursts"), GuardSetting::Off),
        mk(file("velocity-nan-bursts"), GuardSetting::On),
    ];
    let r = run_all(&jobs, |_, _, _| {});
    let m: Vec<_> = r.iter().map(|r| r.metrics.clone().unwrap()).collect();
    assert_eq!(m[0].limit_cycle_s, 0.0);
    assert_eq!(m[1].limit_cycle_s, 0.0);
    assert!(m[2].limit_cycle_s > 1.0, "{}", m[2].limit_cycle_s);
    assert!(
        (10.0..25.0).contains(&m[2].limit_cycle_hz),
        "{}",
        m[2].limit_cycle_hz
    );
    assert_eq!(m[3].limit_cycle_s, 0.0);
}
