//! Batch runs: `run_all` on all cores gives exactly the serial runs, in the
//! order of the jobs, for any mix of scenarios, controllers, rigs, axes and
//! seeds.

use pneu::controllers::{ControllerKind, GuardSetting};
use pneu::runner::{run, run_all, RigPreset, RunOptions};
use pneu::scenario::Scenario;

#[test]
fn a_parallel_batch_equals_the_serial_runs_bit_for_bit() {
    let mut jobs = Vec::new();
    for (i, sc) in Scenario::all().into_iter().enumerate() {
        for (j, k) in ControllerKind::suite().iter().enumerate() {
            let mut sc = sc.clone();
            sc.duration = 3.0;
            sc.settle = 1.0;
            jobs.push(RunOptions {
                seed: (i * 7 + j) as u64,
                axes: 2 + (i + j) % 3,
                rig: if j % 2 == 0 {
                    RigPreset::PaperLike
                } else {
                    RigPreset::Harsh
                }
                .into(),
                guard: if i % 2 == 0 {
                    GuardSetting::Off
                } else {
                    GuardSetting::On
                },
                ..RunOptions::new(sc, *k)
            });
        }
    }
    let batch = run_all(&jobs, |_, _, _| {});
    assert_eq!(batch.len(), jobs.len());
    for (b, j) in batch.iter().zip(&jobs) {
        let s = run(j);
        assert_eq!(b.options, *j);
        assert_eq!(b.outcome, s.outcome);
        // Bit for bit, NaN columns (the PID has no estimates) included.
        let same = format!("{:?}", b.record) == format!("{:?}", s.record);
        assert!(
            same,
            "{} {}: records differ",
            j.scenario.name,
            j.controller.label()
        );
        assert_eq!(format!("{:?}", b.metrics), format!("{:?}", s.metrics));
    }
}

/// Without the record the runner's controller computes the commands only
/// (`CommandsOnly`: the law's `step`, no diagnostics): the same bits.
#[test]
fn a_run_without_its_record_has_the_same_outcome_and_metrics_bit_for_bit() {
    for (i, sc) in Scenario::all().into_iter().enumerate() {
        for k in ControllerKind::suite() {
            let mut sc = sc.clone();
            sc.duration = 3.0;
            sc.settle = 1.0;
            let full = RunOptions {
                seed: i as u64 + 3,
                guard: if i % 2 == 0 {
                    GuardSetting::Off
                } else {
                    GuardSetting::On
                },
                ..RunOptions::new(sc, *k)
            };
            let bare = RunOptions {
                record: false,
                ..full.clone()
            };
            let (a, b) = (run(&full), run(&bare));
            assert_eq!(a.record.len(), 3000, "{}", full.scenario.name);
            assert!(b.record.is_empty(), "{}", full.scenario.name);
            assert_eq!(a.outcome, b.outcome);
            assert!(a.metrics.is_some() || !a.outcome.completed());
            assert_eq!(
                format!("{:?}", a.metrics),
                format!("{:?}", b.metrics),
                "{} {}",
                full.scenario.name,
                full.controller.label()
            );
        }
    }
}
