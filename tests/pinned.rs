//! The engine reproduces the default suite as it was before the closed loop
//! moved into one engine: `tests/data/pinned/suite_seed{1,2,3}.json` were
//! written by `pneu --format json --seed N` on the commit before the move.
//!
//! Every error metric (L2 and max of e and sigma, end of dwell, load phase)
//! must be bit-identical. The valve-activity metrics changed definition on
//! purpose (they now cover the metrics window t >= settle, like the error
//! metrics; before they covered the whole run): for those the test
//! recomputes the old whole-run definition from the run's record and
//! compares that, bit for bit, with the pinned value - the record is the
//! same, only the window changed.

use pneu::controllers::ControllerKind;
use pneu::runner::{run_all, RunOptions, RunResult};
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

/// The pre-engine whole-run valve metrics from a record.
fn whole_run_valve(r: &RunResult) -> (f64, f64, f64) {
    let rec = &r.record;
    let mut at_limit = 0usize;
    let mut du = 0.0;
    let mut du_n = 0usize;
    for u in rec.u.iter() {
        for k in 0..u.len() {
            if u[k] <= 1e-9 || u[k] >= 10.0 - 1e-9 {
                at_limit += 1;
            }
            if k > 0 {
                du += (u[k] - u[k - 1]).abs();
                du_n += 1;
            }
        }
    }
    let total = rec.u.iter().map(|u| u.len()).sum::<usize>().max(1);
    let duration = rec.t.last().copied().unwrap_or(0.0) + rec.t.get(1).copied().unwrap_or(0.0)
        - rec.t.first().copied().unwrap_or(0.0);
    let air = rec.air.last().copied().unwrap_or(0.0);
    (
        at_limit as f64 / total as f64,
        du / du_n as f64,
        air * 1e3 / duration,
    )
}

fn bits(v: &Value) -> Option<u64> {
    v.as_f64().map(f64::to_bits)
}

#[test]
fn the_engine_reproduces_the_pinned_default_suite_bit_for_bit() {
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
            let pm = &p["metrics"];
            for key in [
                "l2_e",
                "max_e",
                "l2_sigma",
                "max_sigma",
                "end_of_dwell",
                "load_phase",
                "settle_s",
            ] {
                assert_eq!(m[key], pm[key], "{what}: {key}");
            }
            // Bit-level check of the scalar error metrics (serde_json with
            // float_roundtrip parses the pinned text exactly).
            for key in ["l2_sigma", "max_sigma"] {
                assert_eq!(bits(&m[key]), bits(&pm[key]), "{what}: {key}");
            }
            for (i, (a, b)) in m["l2_e"]
                .as_array()
                .unwrap()
                .iter()
                .zip(pm["l2_e"].as_array().unwrap())
                .enumerate()
            {
                assert_eq!(bits(a), bits(b), "{what}: l2_e[{i}]");
            }
            let (lim, du, air) = whole_run_valve(r);
            let pv = &pm["valve"];
            assert_eq!(
                Some(lim.to_bits()),
                bits(&pv["at_limit_fraction"]),
                "{what}: at_limit"
            );
            assert_eq!(Some(du.to_bits()), bits(&pv["mean_abs_du"]), "{what}: du");
            assert_eq!(Some(air.to_bits()), bits(&pv["air_g_per_s"]), "{what}: air");
        }
    }
}
