//! Not a criterion bench: a plain binary for profilers (`perf`, valgrind's
//! callgrind). It runs the 20 s sine-0.25 scenario on the paper-like rig
//! with DIARC once through `pneu::runner::run` and prints the wall time.
//!
//! ```text
//! cargo bench --no-run --bench profile_scenario
//! valgrind --tool=callgrind --callgrind-out-file=cg.out \
//!     target/release/deps/profile_scenario-<hash> [diarc|pid|bare]
//! callgrind_annotate --inclusive=yes cg.out
//! ```
//!
//! Under `cargo bench` it runs once (about 0.1 s) unless a filter is given
//! that does not name it.

use std::time::Instant;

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
    let modes = ["diarc", "pid", "bare"];
    let mode = words
        .iter()
        .copied()
        .find(|w| modes.contains(w))
        .unwrap_or("diarc");
    // `cargo bench -- FILTER`: FILTER reaches every bench binary.
    let filtered_out = words
        .iter()
        .any(|w| !modes.contains(w) && !NAME.contains(w));
    if filtered_out {
        return;
    }
    let sc = Scenario::preset("sine-0.25").expect("sine-0.25 is a preset");
    let start = Instant::now();
    let summary = match mode {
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
            let r = run(&RunOptions::new(sc, kind));
            r.outcome.describe()
        }
    };
    let dt = start.elapsed();
    println!(
        "{NAME}: sine-0.25, paper-like, {mode}: {:.3} ms ({summary})",
        dt.as_secs_f64() * 1e3
    );
}
