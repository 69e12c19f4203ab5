//! A whole 20 s scenario: sine-0.25 on the paper-like rig through
//! `pneu::runner::run` (20 000 periods of measure + controller + rig step,
//! every signal recorded, the metrics computed at the end), with DIARC and
//! with the PID baseline; the same run with the metrics only
//! (`RunOptions::record` false: what the tuner, the maps and the family
//! studies run); and the same closed loop bare (no recording, no metrics),
//! to separate the runner's overhead from the physics and the law.
//!
//! `cargo bench --bench scenario`

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, SamplingMode};
use diarc::trajectory::Trajectory;
use diarc::Controller;
use pneu::runner::{run, ControllerKind, RunOptions};
use pneu::scenario::Scenario;
use pneu_model::Rig;

fn options(controller: ControllerKind) -> RunOptions {
    let sc = Scenario::preset("sine-0.25").expect("sine-0.25 is a preset");
    RunOptions::new(sc, controller)
}

/// The engine's closed loop without the record and the metrics.
fn bare_loop(opts: &RunOptions) -> f64 {
    let mut rig = Rig::<f64, 2>::paper_like().with_seed(opts.seed);
    let mut ctrl = Controller::<f64, 2>::paper().expect("paper configuration is valid");
    let n = (opts.scenario.duration / opts.ts).round() as usize;
    let traj = &opts.scenario.reference;
    let _ = pneu_sim::run(
        &pneu_sim::Plan::plain(n, opts.ts),
        |_, t| Ok::<_, std::convert::Infallible>(traj.at(t)),
        &mut ctrl,
        &mut rig,
        &mut (),
        &mut pneu_sim::NoProbe,
    );
    rig.truth().x[0]
}

fn scenario(c: &mut Criterion) {
    for kind in [ControllerKind::Diarc, ControllerKind::Pid] {
        let r = run(&options(kind));
        assert!(
            r.outcome.completed(),
            "{}: {}",
            kind.label(),
            r.outcome.describe()
        );
    }
    let mut g = c.benchmark_group("scenario_20s");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(2))
        .measurement_time(Duration::from_secs(8))
        .sampling_mode(SamplingMode::Flat);
    for kind in [ControllerKind::Diarc, ControllerKind::Pid] {
        let opts = options(kind);
        g.bench_function(format!("sine-0.25/paper-like/{}/run", kind.label()), |b| {
            b.iter(|| run(black_box(&opts)))
        });
    }
    let opts = RunOptions {
        record: false,
        ..options(ControllerKind::Diarc)
    };
    g.bench_function("sine-0.25/paper-like/diarc/metrics-only", |b| {
        b.iter(|| run(black_box(&opts)))
    });
    let opts = options(ControllerKind::Diarc);
    g.bench_function("sine-0.25/paper-like/diarc/bare-loop", |b| {
        b.iter(|| bare_loop(black_box(&opts)))
    });
    g.finish();
}

criterion_group!(benches, scenario);
criterion_main!(benches);
