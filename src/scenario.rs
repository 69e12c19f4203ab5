//! Scenarios as data: what a run does to the rig, its sensors and the
//! reference, loaded from and saved to JSON or TOML files (the same
//! structure as `pneu.Scenario` in Python).
//!
//! The five paper experiments (docs/model.md §6) are such values, shipped in
//! `scenarios/` and built in ([`Scenario::preset`]). The file format, with
//! units, is documented in the README ("Scenario files") and in
//! `scenarios/README.md`.

use crate::reference::{StepsParams, Traj};
use diarc::trajectory::{MultiSine, Sine};
pub use pneu_sim::schedule::{LoadEvent, TruthChange, TruthField};
pub use pneu_sim::sensors::{Channel, Delay, FaultKind, SensorFault, MAX_DELAY};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// An external load step on one axis (`axis`, `force` N, `start` s, `end`
/// s exclusive).
pub type LoadStep = LoadEvent<f64>;

/// What the paper published for a scenario (mm), where it did.
#[derive(Copy, Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperFigures {
    /// `L2[e1]`, `L2[e2]`, mm.
    pub l2_e: Option<[f64; 2]>,
    /// max|e1|, max|e2|, mm.
    pub max_e: Option<[f64; 2]>,
    /// `L2[sigma]`, mm.
    pub l2_sigma: Option<f64>,
    /// max|sigma|, mm (approximate where the paper says "about").
    pub max_sigma: Option<f64>,
    /// Steady-state |sigma| bound at the end of each dwell, mm.
    pub end_of_dwell_sigma: Option<f64>,
}

fn default_settle() -> f64 {
    crate::metrics::SETTLE
}

fn is_default<T: Default + PartialEq>(v: &T) -> bool {
    *v == T::default()
}

/// One experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name (`sine-0.25`, ... for the presets).
    pub name: String,
    /// What it is, in words.
    #[serde(default)]
    pub description: String,
    /// The reference trajectory (common to every axis).
    pub reference: Traj,
    /// Run length, s.
    pub duration: f64,
    /// Settling window of the metrics, s (the metrics use t >= settle).
    #[serde(default = "default_settle")]
    pub settle: f64,
    /// External loads.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub loads: Vec<LoadStep>,
    /// The window of the load-phase metrics, [start, end) s (default: the
    /// span of the first load).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load_phase: Option<[f64; 2]>,
    /// Changes of the rig's true parameters during the run.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub truth: Vec<TruthChange<f64>>,
    /// Measurement delay per signal kind, periods.
    #[serde(default, skip_serializing_if = "is_default")]
    pub delay: Delay,
    /// Sensor faults.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub faults: Vec<SensorFault<f64>>,
    /// Sensor-noise seed (None: the run's seed, default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// The paper's figures, for the presets.
    #[serde(default, skip_serializing_if = "is_default")]
    pub paper: PaperFigures,
}

/// Names of the presets, in suite order.
pub const NAMES: [&str; 5] = [
    "sine-0.25",
    "sine-0.5",
    "smooth-step",
    "multisine",
    "disturbance",
];

impl Scenario {
    /// A scenario with this reference and duration and nothing else.
    pub fn new(name: &str, reference: Traj, duration: f64) -> Self {
        Self {
            name: name.into(),
            description: String::new(),
            reference,
            duration,
            settle: crate::metrics::SETTLE,
            loads: Vec::new(),
            load_phase: None,
            truth: Vec::new(),
            delay: Delay::default(),
            faults: Vec::new(),
            seed: None,
            paper: PaperFigures::default(),
        }
    }

    /// A preset by name.
    pub fn preset(name: &str) -> Option<Scenario> {
        let sine = |s: Sine<f64>| Traj::Sine(s);
        let s = match name {
            "sine-0.25" => Scenario {
                description: "0.125 sin(2 pi 0.25 t)".into(),
                paper: PaperFigures {
                    l2_e: Some([0.72, 0.68]),
                    max_e: Some([1.31, 1.40]),
                    l2_sigma: Some(0.48),
                    max_sigma: Some(1.05),
                    end_of_dwell_sigma: None,
                },
                ..Scenario::new(name, sine(Sine::spec_025()), 20.0)
            },
            "sine-0.5" => Scenario {
                description: "0.125 sin(2 pi 0.5 t)".into(),
                paper: PaperFigures {
                    l2_e: Some([0.93, 0.95]),
                    max_e: Some([2.19, 2.25]),
                    l2_sigma: Some(0.49),
                    max_sigma: Some(1.45),
                    end_of_dwell_sigma: None,
                },
                ..Scenario::new(name, sine(Sine::spec_05()), 20.0)
            },
            "smooth-step" => Scenario {
                description: "0 -> +0.1 m, then +-0.1 m moves at 0.3 m/s with 2 s dwells".into(),
                paper: PaperFigures {
                    max_sigma: Some(0.92),
                    end_of_dwell_sigma: Some(0.05),
                    ..PaperFigures::default()
                },
                ..Scenario::new(name, Traj::smooth_steps(StepsParams::paper()).ok()?, 20.0)
            },
            "multisine" => Scenario {
                description: "0.05 (sin 1.25 pi t + sin pi t + sin 0.5 pi t)".into(),
                paper: PaperFigures {
                    l2_e: Some([1.22, 1.24]),
                    max_e: Some([2.79, 2.68]),
                    l2_sigma: Some(0.52),
                    max_sigma: Some(1.44),
                    end_of_dwell_sigma: None,
                },
                ..Scenario::new(name, Traj::MultiSine(MultiSine::spec()), 24.0)
            },
            "disturbance" => Scenario {
                description: "0.125 sin(pi t), 100 N on cylinder 1 for 7.5 <= t < 12.5 s".into(),
                loads: vec![LoadStep {
                    axis: 0,
                    force: 100.0,
                    start: 7.5,
                    end: 12.5,
                }],
                ..Scenario::new(name, sine(Sine::new(0.125, 0.5)), 20.0)
            },
            _ => return None,
        };
        Some(s)
    }

    /// Every preset, in suite order.
    pub fn all() -> Vec<Scenario> {
        NAMES.iter().filter_map(|n| Scenario::preset(n)).collect()
    }

    /// The window of the load-phase metrics: `load_phase`, or the span of
    /// the first load.
    pub fn load_window(&self) -> Option<(f64, f64)> {
        match (self.load_phase, self.loads.first()) {
            (Some([a, b]), _) => Some((a, b)),
            (None, Some(l)) => Some((l.start, l.end)),
            (None, None) => None,
        }
    }

    /// The load force on each of `n` axes at time `t`, N.
    pub fn load_at(&self, t: f64, n: usize) -> Vec<f64> {
        let mut f = vec![0.0; n];
        for l in self.loads.iter().filter(|l| l.active(t) && l.axis < n) {
            f[l.axis] += l.force;
        }
        f
    }

    /// Check every field for a run of `axes` axes on a rig of half stroke
    /// `half_stroke` m; the error names the field.
    pub fn validate(&self, axes: usize, half_stroke: f64) -> Result<(), String> {
        let pos = |v: f64, name: &str| -> Result<(), String> {
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(format!(
                    "scenario `{}`: {name} must be positive and finite, got {v}",
                    self.name
                ))
            }
        };
        let nonneg = |v: f64, name: &str| -> Result<(), String> {
            if v >= 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(format!(
                    "scenario `{}`: {name} must be >= 0 and finite, got {v}",
                    self.name
                ))
            }
        };
        pos(self.duration, "duration")?;
        nonneg(self.settle, "settle")?;
        if self.settle >= self.duration {
            return Err(format!(
                "scenario `{}`: settle ({} s) must be shorter than the duration ({} s): the metrics would have no samples",
                self.name, self.settle, self.duration
            ));
        }
        for (i, l) in self.loads.iter().enumerate() {
            if l.axis >= axes {
                return Err(format!(
                    "scenario `{}`: loads[{i}].axis = {} but the run has {axes} axes",
                    self.name, l.axis
                ));
            }
            if !(l.force.is_finite() && l.start.is_finite() && l.end.is_finite() && l.end > l.start)
            {
                return Err(format!("scenario `{}`: loads[{i}]: force, start and end must be finite with end > start", self.name));
            }
        }
        if let Some([a, b]) = self.load_phase {
            if !(a.is_finite() && b.is_finite() && b > a) {
                return Err(format!(
                    "scenario `{}`: load_phase must be [start, end] with end > start",
                    self.name
                ));
            }
        }
        for (i, c) in self.truth.iter().enumerate() {
            nonneg(c.at, &format!("truth[{i}].at"))?;
            if let Some(a) = c.axis {
                if a >= axes {
                    return Err(format!(
                        "scenario `{}`: truth[{i}].axis = {a} but the run has {axes} axes",
                        self.name
                    ));
                }
            }
        }
        let d = self.delay;
        if d.max() > MAX_DELAY {
            return Err(format!(
                "scenario `{}`: delay: at most {MAX_DELAY} periods per signal, got {}",
                self.name,
                d.max()
            ));
        }
        for (i, f) in self.faults.iter().enumerate() {
            if f.channel != Channel::Supply && f.axis >= axes {
                return Err(format!(
                    "scenario `{}`: faults[{i}].axis = {} but the run has {axes} axes",
                    self.name, f.axis
                ));
            }
            nonneg(f.start, &format!("faults[{i}].start"))?;
            pos(f.duration, &format!("faults[{i}].duration"))?;
            if let FaultKind::Offset(v) | FaultKind::Spike(v) = f.kind {
                if !v.is_finite() {
                    return Err(format!(
                        "scenario `{}`: faults[{i}]: the offset must be finite",
                        self.name
                    ));
                }
            }
        }
        let dt = 1e-3_f64.min(self.duration / 100.0);
        let reach = self.reference.max_abs_position(self.duration, dt);
        if !(reach < half_stroke) {
            return Err(format!(
                "scenario `{}`: reference: |x_d| reaches {reach:.4} m, outside the stroke (+-{half_stroke} m from mid-stroke)",
                self.name
            ));
        }
        Ok(())
    }

    /// Read a scenario file: JSON (`.json`) or TOML (`.toml`).
    pub fn load(path: &Path) -> Result<Scenario, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let toml = path.extension().is_some_and(|e| e == "toml");
        Self::parse(&text, toml).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// Parse a scenario from JSON (or TOML with `toml = true`).
    pub fn parse(text: &str, toml: bool) -> Result<Scenario, String> {
        if toml {
            ::toml::from_str(text).map_err(|e| e.to_string())
        } else {
            serde_json::from_str(text).map_err(|e| e.to_string())
        }
    }

    /// The scenario as pretty JSON.
    pub fn to_json(&self) -> Result<String, String> {
        serde_json::to_string_pretty(self).map_err(|e| e.to_string())
    }

    /// The scenario as TOML.
    pub fn to_toml(&self) -> Result<String, String> {
        ::toml::to_string_pretty(self).map_err(|e| e.to_string())
    }

    /// Write a scenario file (TOML for `.toml`, else JSON).
    pub fn save(&self, path: &Path) -> Result<(), String> {
        let text = if path.extension().is_some_and(|e| e == "toml") {
            self.to_toml()?
        } else {
            self.to_json()?
        };
        std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
    }
}
