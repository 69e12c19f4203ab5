//! The suite's results as a text table and as JSON.

use crate::runner::{ControllerKind, RunResult};
use serde_json::{json, Value};
use std::fmt::Write;

fn f2(v: f64) -> String {
    format!("{v:.2}")
}

fn pair(a: Option<[f64; 2]>) -> String {
    match a {
        Some([x, y]) => format!("{}/{}", f2(x), f2(y)),
        None => "-".into(),
    }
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
        .unwrap_or("-");
    let ts = results.first().map(|r| r.options.ts).unwrap_or(1e-3);
    let seed = results.first().map(|r| r.options.seed).unwrap_or(0);
    let _ = writeln!(
        out,
        "rig {rig}, Ts = {} ms, seed {seed}; errors in mm over t >= {settle} s (settling window {settle} s)",
        ts * 1e3
    );
    let _ = writeln!(
        out,
        "{:<12} {:<16} {:>11} {:>11} {:>8} {:>8} {:>7} {:>7} {:>7}  scenario metric",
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
        if !seen.contains(&r.options.scenario.name) {
            seen.push(r.options.scenario.name);
        }
    }
    for name in seen {
        let rows: Vec<&RunResult> = results
            .iter()
            .filter(|r| r.options.scenario.name == name)
            .collect();
        let mut ordered: Vec<&RunResult> = Vec::new();
        for k in ControllerKind::value_variants_ordered() {
            ordered.extend(rows.iter().filter(|r| r.options.controller == k));
        }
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
                    let _ = writeln!(
                        out,
                        "{:<12} {:<16} {:>11} {:>11} {:>8} {:>8} {:>7.1} {:>7.3} {:>7.3}  {}",
                        name,
                        label,
                        pair(Some(m.l2_e)),
                        pair(Some(m.max_e)),
                        f2(m.l2_sigma),
                        f2(m.max_sigma),
                        m.valve.at_limit_fraction * 100.0,
                        m.valve.mean_abs_du,
                        m.valve.air_g_per_s,
                        extra
                    );
                }
                None => {
                    let _ = writeln!(out, "{:<12} {:<16} {}", name, label, r.outcome.describe());
                }
            }
            if !paper_printed {
                let p = r.options.scenario.paper;
                let extra = match (p.end_of_dwell_sigma, r.options.scenario.load) {
                    (Some(v), _) => format!("steady-state |sig| < {v}"),
                    (None, Some(_)) => "\"only transient spikes at the load changes\"".into(),
                    _ => String::new(),
                };
                let _ = writeln!(
                    out,
                    "{:<12} {:<16} {:>11} {:>11} {:>8} {:>8} {:>7} {:>7} {:>7}  {}",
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

impl ControllerKind {
    /// Every controller in table order.
    pub fn value_variants_ordered() -> Vec<ControllerKind> {
        use clap::ValueEnum;
        ControllerKind::value_variants().to_vec()
    }
}

/// The results as one JSON document (schema in the README).
pub fn json(results: &[RunResult]) -> Value {
    let runs: Vec<Value> = results
        .iter()
        .map(|r| {
            json!({
                "scenario": r.options.scenario.name,
                "controller": r.options.controller,
                "rig": r.options.rig,
                "ts": r.options.ts,
                "seed": r.options.seed,
                "duration_s": r.options.scenario.duration,
                "outcome": r.outcome,
                "metrics": r.metrics,
                "paper": r.options.scenario.paper,
            })
        })
        .collect();
    json!({ "schema": "pneu.suite/1", "units": {"errors": "mm", "du": "V", "air": "g/s", "time": "s"}, "runs": runs })
}
