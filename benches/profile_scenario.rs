//! Not a criterion bench: a plain binary for profilers (`perf`, valgrind's
//! callgrind). It runs the 20 s sine-0.25 scenario on the paper-like rig
//! with DIARC once through `pneu::runner::run` and prints the wall time.
//!
//! ```text
//! cargo bench --no-run --bench profile_scenario
//! valgrind --tool=callgrind --callgrind-out-file=cg.out \
//!     target/release/deps/profile_scenario-<hash> [diarc|pid|metrics|bare]
//! callgrind_annotate --inclusive=yes cg.out
//! ```
//!
//! `metrics` is the DIARC run without the record (`RunOptions::record`
//! false: what the tuner and the maps run).
//!
//! Under `cargo bench` it runs once (about 0.1 s) unless a filter is given
//! that does not name it.
//!
//! Modes `ctrl64` / `ctrl32` profile the controller alone: the 2000
//! recorded periods of the `controller` bench replayed through
//! `Controller::update` (f64 / f32), from a fresh controller each time,
//! 10 times or as often as a numeric argument says; a word `strideK`
//! replays it with `LawOptions::estimation_stride` = K.

use std::time::Instant;

mod common;

use diarc::trajectory::Trajectory;
use diarc::Controller;
use pneu::runner::{run, ControllerKind, RunOptions};
use pneu::scenario::Scenario;
use pneu_model::Rig;

const NAME: &str = "profile_scenario";

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let words: Vec<&str> = args
        .iter()
        .map(String::as_str)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let modes = ["diarc", "pid", "metrics", "bare", "ctrl64", "ctrl32"];
    let mode = words
        .iter()
        .copied()
        .find(|w| modes.contains(w))
        .unwrap_or("diarc");
    let stride_of = |w: &str| w.strip_prefix("stride").and_then(|k| k.parse::<u32>().ok());
    let stride = words.iter().find_map(|w| stride_of(w)).unwrap_or(1);
    // `cargo bench -- FILTER`: FILTER reaches every bench binary.
    let filtered_out = words.iter().any(|w| {
        !modes.contains(w)
            && !NAME.contains(w)
            && w.parse::<usize>().is_err()
            && stride_of(w).is_none()
    });
    if filtered_out {
        return;
    }
    let repeats = words
        .iter()
        .find_map(|w| w.parse::<usize>().ok())
        .unwrap_or(10);
    let sc = Scenario::preset("sine-0.25").expect("sine-0.25 is a preset");
    let start = Instant::now();
    let summary = match mode {
        "ctrl64" => replay(&common::record_diarc::<f64, 2>(), repeats, stride),
        "ctrl32" => replay(
            &common::to_f32(&common::record_diarc::<f64, 2>()),
            repeats,
            stride,
        ),
        "bare" => {
            // The engine's closed loop without the record and the metrics.
            let opts = RunOptions::new(sc.clone(), ControllerKind::Diarc);
            let mut rig = Rig::<f64, 2>::paper_like().with_seed(opts.seed);
            let mut ctrl = Controller::<f64, 2>::paper().expect("paper configuration is valid");
            let n = (sc.duration / opts.ts).round() as usize;
            let _ = pneu_sim::run(
                &pneu_sim::Plan::plain(n, opts.ts),
                |_, t| Ok::<_, std::convert::Infallible>(sc.reference.at(t)),
                &mut ctrl,
                &mut rig,
                &mut (),
                &mut pneu_sim::NoProbe,
            );
            format!("x1(end) = {:.6} m", rig.truth().x[0])
        }
        _ => {
            let kind = if mode == "pid" {
                ControllerKind::Pid
            } else {
                ControllerKind::Diarc
            };
            let r = run(&RunOptions {
                record: mode != "metrics",
                ..RunOptions::new(sc, kind)
            });
            r.outcome.describe()
        }
    };
    let dt = start.elapsed();
    println!(
        "{NAME}: sine-0.25, paper-like, {mode}: {:.3} ms ({summary})",
        dt.as_secs_f64() * 1e3
    );
}

/// Replays `rec` `repeats` times through a fresh `Controller::update` (its
/// estimator updates spread over `stride` periods); the sum of the
/// commands keeps the work observable.
fn replay<T: nalgebra::RealField + Copy>(
    rec: &common::Recording<T, 2>,
    repeats: usize,
    stride: u32,
) -> String {
    let opts = diarc::LawOptions {
        estimation_stride: stride,
        ..diarc::LawOptions::paper()
    };
    let mut sum = T::zero();
    for _ in 0..repeats {
        let mut ctrl = Controller::<T, 2>::with_options(diarc::DiarcConfig::paper(), opts)
            .expect("paper configuration with a valid stride");
        for k in 0..rec.len() {
            let out = ctrl.update(
                std::hint::black_box(&rec.measurements[k]),
                &rec.references[k],
            );
            sum += out.u[0] + out.u[1];
        }
    }
    format!("{} periods, sum of commands {sum:?}", repeats * rec.len())
}
