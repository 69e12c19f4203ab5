//! Robustness maps: DIARC configurations over a grid of valve natural
//! frequency x Coulomb-friction scale.
//!
//! Every cell is one closed-loop run on `paper_like()` (or
//! [`MapOptions::base_rig`]) with every axis' spool natural frequency set
//! to the cell's frequency and both the Coulomb friction F_c and the static
//! friction F_s of every axis multiplied by the cell's scale. The runs go
//! in parallel on all cores (rayon). [`robustness_map`] returns the data
//! ([`MapResult`]); [`MapResult::render`] prints tables of `L2[sigma]` and of
//! the valve's at-limit fraction, [`MapResult::json`] the same as JSON.

use crate::controllers::ControllerConfig;
use crate::metrics::Metrics;
use crate::runner::{self, ControllerSpec, Outcome, RigSpec, RunOptions};
use crate::scenario::Scenario;
use crate::tune::{Hooks, CANCELLED};
use clap::ValueEnum;
use diarc::DiarcConfig;
use pneu_model::RigConfig;
use rayon::prelude::*;
use serde::Serialize;
use std::fmt::Write;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A configuration of the map.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum MapConfig {
    /// The paper's gains, `DiarcConfig::paper()`.
    Faithful,
    /// `DiarcConfig::tuned()` (tuned on the 150 Hz paper-like rig).
    Tuned,
    /// `DiarcConfig::tuned_harsh()` (tuned on the 100 Hz harsh rig).
    TunedHarsh,
}

impl MapConfig {
    /// Every configuration.
    pub const ALL: [MapConfig; 3] = [MapConfig::Faithful, MapConfig::Tuned, MapConfig::TunedHarsh];

    /// Name.
    pub fn label(&self) -> &'static str {
        match self {
            MapConfig::Faithful => "faithful",
            MapConfig::Tuned => "tuned",
            MapConfig::TunedHarsh => "tuned-harsh",
        }
    }

    /// The controller configuration.
    pub fn config(&self) -> DiarcConfig<f64, 2> {
        match self {
            MapConfig::Faithful => DiarcConfig::paper(),
            MapConfig::Tuned => DiarcConfig::tuned(),
            MapConfig::TunedHarsh => DiarcConfig::tuned_harsh(),
        }
    }
}

/// What to map.
#[derive(Clone, Debug, PartialEq)]
pub struct MapOptions {
    /// The scenario of every cell.
    pub scenario: Scenario,
    /// Valve natural frequencies, Hz (columns).
    pub valve_hz: Vec<f64>,
    /// Friction scales of F_c and F_s (rows).
    pub friction_scales: Vec<f64>,
    /// The configurations.
    pub configs: Vec<MapConfig>,
    /// The rig the cells modify.
    pub base_rig: RigConfig<f64, 2>,
    /// Sensor-noise seed.
    pub seed: u64,
    /// Controller sample period, s.
    pub ts: f64,
    /// Settling window of the metrics, s.
    pub settle: f64,
    /// Print progress on stderr.
    pub progress: bool,
}

impl MapOptions {
    /// sine-0.25 on paper_like() at 60, 100, 150, 200, 250 Hz x friction
    /// 0.5, 1, 1.5, 2; every configuration; seed 1, Ts 1 ms.
    pub fn new() -> Self {
        Self {
            scenario: Scenario::preset("sine-0.25").unwrap_or_else(|| {
                Scenario::new(
                    "sine-0.25",
                    crate::reference::Traj::Sine(diarc::trajectory::Sine::spec_025()),
                    20.0,
                )
            }),
            valve_hz: vec![60.0, 100.0, 150.0, 200.0, 250.0],
            friction_scales: vec![0.5, 1.0, 1.5, 2.0],
            configs: MapConfig::ALL.to_vec(),
            base_rig: RigConfig::paper_like(),
            seed: 1,
            ts: 1e-3,
            settle: crate::metrics::SETTLE,
            progress: false,
        }
    }

    /// The rig of one cell.
    pub fn rig(&self, valve_hz: f64, friction_scale: f64) -> RigConfig<f64, 2> {
        let mut r = self.base_rig;
        r.ts = self.ts;
        for a in r.axes.iter_mut() {
            a.valve_frequency = valve_hz;
            a.coulomb *= friction_scale;
            a.stiction *= friction_scale;
        }
        r
    }
}

impl Default for MapOptions {
    fn default() -> Self {
        Self::new()
    }
}

/// One cell.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MapCell {
    /// The configuration.
    pub config: MapConfig,
    /// Valve natural frequency, Hz.
    pub valve_hz: f64,
    /// Friction scale.
    pub friction_scale: f64,
    /// How the run ended.
    pub outcome: Outcome,
    /// Its metrics (None: diverged).
    pub metrics: Option<Metrics>,
}

/// The maps.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MapResult {
    /// Scenario name.
    pub scenario: String,
    /// Valve frequencies, Hz (columns).
    pub valve_hz: Vec<f64>,
    /// Friction scales (rows).
    pub friction_scales: Vec<f64>,
    /// The configurations.
    pub configs: Vec<MapConfig>,
    /// Every cell, config-major, then friction, then frequency.
    pub cells: Vec<MapCell>,
}

impl MapResult {
    /// The cell of a configuration at (frequency index, friction index).
    pub fn cell(&self, config: MapConfig, f: usize, s: usize) -> Option<&MapCell> {
        self.cells.iter().find(|c| {
            c.config == config
                && Some(&c.valve_hz) == self.valve_hz.get(f)
                && Some(&c.friction_scale) == self.friction_scales.get(s)
        })
    }

    /// A metric as a grid `[friction][frequency]` (None: diverged).
    pub fn grid<F>(&self, config: MapConfig, metric: F) -> Vec<Vec<Option<f64>>>
    where
        F: Fn(&Metrics) -> f64,
    {
        (0..self.friction_scales.len())
            .map(|s| {
                (0..self.valve_hz.len())
                    .map(|f| {
                        self.cell(config, f, s)
                            .and_then(|c| c.metrics.as_ref())
                            .map(&metric)
                    })
                    .collect()
            })
            .collect()
    }

    /// Tables of `L2[sigma]` (mm) and of the at-limit fraction (%) per
    /// configuration: rows friction scale, columns valve frequency.
    pub fn render(&self) -> String {
        let mut out = String::new();
        type Metric = (&'static str, fn(&Metrics) -> f64);
        let metrics: [Metric; 2] = [
            ("L2[sigma], mm", |m| m.l2_sigma),
            ("valve at a limit, % of periods", |m| {
                m.valve.at_limit_fraction * 100.0
            }),
        ];
        for (title, metric) in metrics {
            let _ = writeln!(
                out,
                "{}: {title} (rows: F_c, F_s scale; columns: valve natural frequency)",
                self.scenario
            );
            for &config in &self.configs {
                let _ = write!(out, "{:<12} {:>6}", config.label(), "Hz:");
                for f in &self.valve_hz {
                    let _ = write!(out, " {:>8}", format!("{f}"));
                }
                let _ = writeln!(out);
                for (s, row) in self.grid(config, metric).iter().enumerate() {
                    let _ = write!(
                        out,
                        "{:<12} {:>6}",
                        "",
                        format!("x{}", self.friction_scales[s])
                    );
                    for v in row {
                        match v {
                            Some(v) => {
                                let _ = write!(out, " {:>8.2}", v);
                            }
                            None => {
                                let _ = write!(out, " {:>8}", "DIVERGED");
                            }
                        }
                    }
                    let _ = writeln!(out);
                }
            }
            let _ = writeln!(out);
        }
        out
    }

    /// The maps as JSON (schema `pneu.map/1`): the axes, and per
    /// configuration the grids `[friction][frequency]` of `L2[sigma]` (mm),
    /// the at-limit fraction, mean |du| (V), air (g/s), `L2[e]` and max|sigma|
    /// (mm); null for a diverged cell.
    pub fn json(&self) -> serde_json::Value {
        let maps: serde_json::Map<String, serde_json::Value> = self
            .configs
            .iter()
            .map(|&c| {
                (
                    c.label().to_string(),
                    serde_json::json!({
                        "l2_sigma_mm": self.grid(c, |m| m.l2_sigma),
                        "max_sigma_mm": self.grid(c, |m| m.max_sigma),
                        "l2_e_mm": self.grid(c, |m| 0.5 * (m.l2_e[0] + m.l2_e[1])),
                        "at_limit_fraction": self.grid(c, |m| m.valve.at_limit_fraction),
                        "mean_abs_du_v": self.grid(c, |m| m.valve.mean_abs_du),
                        "air_g_per_s": self.grid(c, |m| m.valve.air_g_per_s),
                    }),
                )
            })
            .collect();
        serde_json::json!({
            "schema": "pneu.map/1",
            "scenario": self.scenario,
            "valve_hz": self.valve_hz,
            "friction_scales": self.friction_scales,
            "configs": self.configs,
            "maps": maps,
        })
    }
}

/// Run the maps (in parallel on all cores). Errors name a bad option.
pub fn robustness_map(o: &MapOptions) -> Result<MapResult, String> {
    robustness_map_with(o, &Hooks::default())
}

/// [`robustness_map`] with [`Hooks`]: progress (cells done, cells) after
/// every run; `hooks.cancel` skips the runs not yet started and returns the
/// error [`CANCELLED`].
pub fn robustness_map_with(o: &MapOptions, hooks: &Hooks) -> Result<MapResult, String> {
    if o.valve_hz.is_empty() || o.friction_scales.is_empty() || o.configs.is_empty() {
        return Err("empty grid".into());
    }
    if let Some(f) = o.valve_hz.iter().find(|f| !(f.is_finite() && **f > 0.0)) {
        return Err(format!("valve frequency must be > 0 Hz, got {f}"));
    }
    if let Some(s) = o
        .friction_scales
        .iter()
        .find(|s| !(s.is_finite() && **s >= 0.0))
    {
        return Err(format!("friction scale must be >= 0, got {s}"));
    }
    let mut jobs = Vec::new();
    let mut keys = Vec::new();
    for &config in &o.configs {
        let cfg = config.config();
        for &s in &o.friction_scales {
            for &f in &o.valve_hz {
                let rig = o.rig(f, s);
                rig.validate()
                    .map_err(|e| format!("invalid rig at {f} Hz x{s}: {e}"))?;
                jobs.push(RunOptions {
                    scenario: o.scenario.clone(),
                    controller: ControllerSpec::Two(
                        Box::new(ControllerConfig::Diarc(cfg)),
                        config.label().into(),
                    ),
                    rig: RigSpec::Two(Box::new(rig), format!("valve {f} Hz, friction x{s}")),
                    axes: 2,
                    guard: Default::default(),
                    ts: o.ts,
                    seed: o.seed,
                    settle: o.settle,
                    record: false,
                });
                keys.push((config, f, s));
            }
        }
    }
    let progress = o.progress;
    let done = AtomicUsize::new(0);
    let total = jobs.len();
    hooks.report(0, total);
    // `runner::run_all`, with the runs not yet started skipped once cancelled.
    let results: Vec<Option<runner::RunResult>> = jobs
        .par_iter()
        .map(|j| {
            if hooks.cancelled() {
                return None;
            }
            let r = runner::run(j);
            let done = done.fetch_add(1, Ordering::SeqCst) + 1;
            if progress && (done % 10 == 0 || done == total) {
                eprintln!("map: [{done:>3}/{total}] {}", r.outcome.describe());
            }
            hooks.report(done, total);
            Some(r)
        })
        .collect();
    let Some(results) = results.into_iter().collect::<Option<Vec<_>>>() else {
        return Err(CANCELLED.into());
    };
    let cells = results
        .into_iter()
        .zip(keys)
        .map(|(r, (config, valve_hz, friction_scale))| MapCell {
            config,
            valve_hz,
            friction_scale,
            outcome: r.outcome,
            metrics: r.metrics,
        })
        .collect();
    Ok(MapResult {
        scenario: o.scenario.name.clone(),
        valve_hz: o.valve_hz.clone(),
        friction_scales: o.friction_scales.clone(),
        configs: o.configs.clone(),
        cells,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicBool;
    use std::sync::{Arc, Mutex};

    #[test]
    fn hooks_report_every_cell_and_cancel() {
        let mut o = MapOptions::new();
        o.valve_hz = vec![150.0];
        o.friction_scales = vec![1.0, 2.0];
        o.configs = vec![MapConfig::Tuned];
        let seen = Arc::new(Mutex::new(Vec::new()));
        let log = seen.clone();
        let hooks = Hooks {
            cancel: None,
            progress: Some(Arc::new(move |d, t| log.lock().unwrap().push((d, t)))),
            evaluate: None,
        };
        let r = robustness_map_with(&o, &hooks).unwrap();
        assert_eq!(r, robustness_map(&o).unwrap());
        let mut seen = seen.lock().unwrap().clone();
        seen.sort();
        assert_eq!(seen, vec![(0, 2), (1, 2), (2, 2)]);

        let cancelled = Hooks {
            cancel: Some(Arc::new(AtomicBool::new(true))),
            ..Hooks::default()
        };
        assert_eq!(
            robustness_map_with(&o, &cancelled),
            Err(CANCELLED.to_string())
        );
    }
}
