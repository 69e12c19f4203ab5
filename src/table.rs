//! The suite's results as a text table and as JSON.

use crate::controllers::KINDS;
use crate::runner::{ControllerSpec, RunResult};
use serde_json::{json, Value};
use std::fmt::Write;

fn f2(v: f64) -> String {
    format!("{v:.2}")
}

fn pair(a: Option<[f64; 2]>) -> String {
    match a {
        Some(v) => axes(&v),
        None => "-".into(),
    }
}

/// sigma_1 for two axes; for N >= 3 the worst ring pair.
fn worst(pairs: &[f64], first: f64) -> f64 {
    if pairs.len() > 1 {
        pairs.iter().fold(first, |m, v| m.max(*v))
    } else {
        first
    }
}

fn axes(v: &[f64]) -> String {
    v.iter().map(|x| f2(*x)).collect::<Vec<_>>().join("/")
}

fn one(a: Option<f64>) -> String {
    a.map(f2).unwrap_or_else(|| "-".into())
}

/// Render the table: per scenario, one row per controller and one for the
/// paper's figures. Metrics in mm over t >= settle.
pub fn render(results: &[RunResult]) -> String {
    let mut out = String::new();
    let settle = results
        .first()
        .map(|r| r.options.settle)
        .unwrap_or(crate::metrics::SETTLE);
    let rig = results
        .first()
        .map(|r| r.options.rig.label())
        .unwrap_or_else(|| "-".into());
    let n_axes = results.first().map(|r| r.options.axes).unwrap_or(2);
    let ts = results.first().map(|r| r.options.ts).unwrap_or(1e-3);
    let seed = results.first().map(|r| r.options.seed).unwrap_or(0);
    let _ = writeln!(
        out,
        "rig {rig}, {n_axes} axes, Ts = {} ms, seed {seed}; every metric over t >= {settle} s (settling window {settle} s), errors in mm{}",
        ts * 1e3,
        if n_axes > 2 {
            "; sig = the worst ring pair e_i - e_(i+1 mod N)"
        } else {
            ""
        }
    );
    let w = results
        .iter()
        .map(|r| r.options.scenario.name.len())
        .max()
        .unwrap_or(0)
        .max(12);
    let c = results
        .iter()
        .map(|r| r.options.controller.label().len())
        .max()
        .unwrap_or(0)
        .max(16);
    let _ = writeln!(
        out,
        "{:<w$} {:<c$} {:>11} {:>11} {:>8} {:>8} {:>7} {:>7} {:>7}  scenario metric",
        "scenario",
        "controller",
        "L2[e1/e2]",
        "max|e1/e2|",
        "L2[sig]",
        "max|sig|",
        "limit%",
        "|du|V",
        "air g/s",
    );
    let mut seen = Vec::new();
    for r in results {
        if !seen.contains(&r.options.scenario.name.as_str()) {
            seen.push(r.options.scenario.name.as_str());
        }
    }
    for name in seen {
        let rows: Vec<&RunResult> = results
            .iter()
            .filter(|r| r.options.scenario.name == name)
            .collect();
        // Named controllers in their CLI order, then configurations as given.
        let rank = |r: &&RunResult| match &r.options.controller {
            ControllerSpec::Kind(k) => KINDS.iter().position(|x| x == k).unwrap_or(KINDS.len()),
            _ => KINDS.len(),
        };
        let mut ordered: Vec<&RunResult> = rows.clone();
        ordered.sort_by_key(rank);
        let mut paper_printed = false;
        for r in ordered {
            let label = r.options.controller.label();
            match &r.metrics {
                Some(m) => {
                    let extra = if let Some(d) = &m.end_of_dwell {
                        format!(
                            "end-of-dwell |sig| max {:.3} (per dwell {})",
                            d.max_mm,
                            d.per_dwell_mm
                                .iter()
                                .map(|v| format!("{v:.3}"))
                                .collect::<Vec<_>>()
                                .join(" ")
                        )
                    } else if let Some(l) = &m.load_phase {
                        let rec = |v: Option<f64>| {
                            v.map(|s| format!("{s:.2}s"))
                                .unwrap_or_else(|| "never".into())
                        };
                        format!(
                            "load phase L2[sig] {:.2}, max {:.2}; |sig| <0.3 mm (50 ms) after on {} / off {}; for good after {} / {}",
                            l.l2_sigma_mm,
                            l.max_sigma_mm,
                            rec(l.back_in_band_s[0]),
                            rec(l.back_in_band_s[1]),
                            rec(l.recovery_s[0]),
                            rec(l.recovery_s[1])
                        )
                    } else {
                        String::new()
                    };
                    let extra = if m.limit_cycle_s > 0.0 {
                        format!(
                            "{extra}{}LIMIT CYCLE {:.2} s at {:.0} Hz",
                            if extra.is_empty() { "" } else { "; " },
                            m.limit_cycle_s,
                            m.limit_cycle_hz
                        )
                    } else {
                        extra
                    };
                    let extra = match &m.guard {
                        None => extra,
                        Some(g) => format!(
                            "{extra}{}guard: {} detections{}, {}{}",
                            if extra.is_empty() { "" } else { "; " },
                            g.detections,
                            g.first_detection_s
                                .map(|t| format!(" (first at {t:.3} s)"))
                                .unwrap_or_default(),
                            g.final_mode,
                            g.stop
                                .as_ref()
                                .map(|s| format!(", stop: {s}"))
                                .unwrap_or_default()
                        ),
                    };
                    let _ = writeln!(
                        out,
                        "{:<w$} {:<c$} {:>11} {:>11} {:>8} {:>8} {:>7.1} {:>7.3} {:>7.3}  {}",
                        name,
                        label,
                        axes(&m.l2_e),
                        axes(&m.max_e),
                        f2(worst(&m.l2_sigma_pairs, m.l2_sigma)),
                        f2(worst(&m.max_sigma_pairs, m.max_sigma)),
                        m.valve.at_limit_fraction * 100.0,
                        m.valve.mean_abs_du,
                        m.valve.air_g_per_s,
                        extra
                    );
                }
                None => {
                    let _ = writeln!(out, "{:<w$} {:<c$} {}", name, label, r.outcome.describe());
                }
            }
            if !paper_printed && crate::scenario::NAMES.contains(&name) {
                let p = r.options.scenario.paper;
                let extra = match (p.end_of_dwell_sigma, r.options.scenario.loads.first()) {
                    (Some(v), _) => format!("steady-state |sig| < {v}"),
                    (None, Some(_)) => "\"only transient spikes at the load changes\"".into(),
                    _ => String::new(),
                };
                let _ = writeln!(
                    out,
                    "{:<w$} {:<c$} {:>11} {:>11} {:>8} {:>8} {:>7} {:>7} {:>7}  {}",
                    name,
                    "paper (exp.)",
                    pair(p.l2_e),
                    pair(p.max_e),
                    one(p.l2_sigma),
                    one(p.max_sigma),
                    "-",
                    "-",
                    "-",
                    extra
                );
                paper_printed = true;
            }
        }
    }
    out
}

/// One run as an entry of the JSON document (`runs[i]`): what ran (the
/// scenario, the controller's and the rig's full configuration) and what
/// came out.
pub fn run_json(r: &RunResult) -> Value {
    json!({
        "scenario": r.options.scenario.name,
        "controller": r.options.controller.label(),
        "rig": r.options.rig.label(),
        "axes": r.options.axes,
        "ts": r.options.ts,
        "seed": r.options.seed,
        "noise_seed": r.options.noise_seed(),
        "settle_s": r.options.settle,
        "guard": r.options.guard,
        "duration_s": r.options.scenario.duration,
        "outcome": r.outcome,
        "metrics": r.metrics,
        "paper": r.options.scenario.paper,
        "scenario_spec": r.options.scenario,
        "controller_config": crate::files::spec_value(&r.options.controller, r.options.axes, r.options.ts),
        "rig_config": crate::files::rig_value(&r.options.rig, r.options.axes, r.options.ts),
    })
}

/// The results as one JSON document (schema in the README).
pub fn json(results: &[RunResult]) -> Value {
    let runs: Vec<Value> = results.iter().map(run_json).collect();
    json!({ "schema": "pneu.suite/2", "version": env!("CARGO_PKG_VERSION"), "units": {"errors": "mm", "du": "V", "air": "g/s", "time": "s"}, "runs": runs })
}
