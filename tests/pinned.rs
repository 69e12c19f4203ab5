//! The default suite, pinned: `tests/data/pinned/suite_seed{1,2,3}.json`
//! were written by `pneu --format json --seed N` (runs reduced to scenario,
//! controller, outcome and metrics) and the runner must reproduce every
//! metric - errors, end of dwell, load phase, limit cycle, valve activity -
//! bit for bit.
//!
//! Re-pinned on purpose when the cost work changed the arithmetic (the rig's
//! W-method integrator at 1/3 ms sub-steps instead of RK4 at 0.2 ms; the
//! controller's temperatures by exp/ln, its PD guard by LDL; then the
//! temperatures from a table and a polynomial, a few ulp): the loop with
//! stick-slip is chaotic, so runs moved within their seed-to-seed spread;
//! the distributions over seeds before and after are in the README
//! ("Cost") and the tests that judge behaviour do so over seeds. The first
//! pin (the commit before the closed loop moved into one engine) was
//! reproduced bit for bit by the engine until then.

use pneu::controllers::ControllerKind;
use pneu::runner::{run_all, RunOptions};
use pneu::scenario::Scenario;
use serde_json::Value;

fn pinned(seed: u64) -> Value {
    let path = format!(
        "{}/tests/data/pinned/suite_seed{seed}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).expect("pinned file");
    serde_json::from_str(&text).expect("pinned JSON")
}

fn bits(v: &Value) -> Option<u64> {
    v.as_f64().map(f64::to_bits)
}

#[test]
fn the_runner_reproduces_the_pinned_default_suite_bit_for_bit() {
    for seed in 1..=3u64 {
        let pin = pinned(seed);
        let jobs: Vec<RunOptions> = Scenario::all()
            .into_iter()
            .flat_map(|s| {
                ControllerKind::suite().iter().map(move |k| RunOptions {
                    seed,
                    ..RunOptions::new(s.clone(), *k)
                })
            })
            .collect();
        let results = run_all(&jobs, |_, _, _| {});
        let runs = pin["runs"].as_array().expect("runs");
        assert_eq!(runs.len(), results.len());
        for (p, r) in runs.iter().zip(&results) {
            let what = format!(
                "seed {seed} {} {}",
                r.options.scenario.name,
                r.options.controller.label()
            );
            assert_eq!(
                p["scenario"],
                Value::from(r.options.scenario.name.clone()),
                "{what}"
            );
            assert_eq!(
                p["controller"],
                Value::from(r.options.controller.label()),
                "{what}"
            );
            assert_eq!(p["outcome"]["status"], "completed", "{what}");
            let m = serde_json::to_value(r.metrics.as_ref().expect("metrics")).expect("json");
            // serde_json with float_roundtrip parses the pinned text
            // exactly: equal values are equal bits.
            assert_eq!(m, p["metrics"], "{what}");
            for key in ["l2_sigma", "max_sigma"] {
                assert_eq!(bits(&m[key]), bits(&p["metrics"][key]), "{what}: {key}");
            }
        }
    }
}
