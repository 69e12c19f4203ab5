//! The paper's experiments as data (SPEC 6): reference, duration, load and
//! the figures the paper published for them.

use diarc::trajectory::{MultiSine, Reference, Sine, SmoothSteps, Trajectory};
use serde::Serialize;

/// What the paper published for a scenario (mm), where it did.
#[derive(Copy, Clone, Debug, Default, PartialEq, Serialize)]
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

/// The reference of a scenario.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum ScenarioReference {
    /// One sine.
    Sine(Sine<f64>),
    /// A sum of sines.
    MultiSine(MultiSine<f64>),
    /// The smooth point-to-point steps with dwells.
    SmoothSteps(SmoothSteps<f64>),
}

impl Trajectory<f64> for ScenarioReference {
    fn at(&self, t: f64) -> Reference<f64> {
        match self {
            ScenarioReference::Sine(s) => s.at(t),
            ScenarioReference::MultiSine(s) => s.at(t),
            ScenarioReference::SmoothSteps(s) => s.at(t),
        }
    }
}

/// An external load step on one cylinder.
#[derive(Copy, Clone, Debug, PartialEq, Serialize)]
pub struct LoadStep {
    /// Cylinder index (0-based).
    pub axis: usize,
    /// Force F_L, N (enters Eq. 1 as -F_L: pushes towards -x).
    pub force: f64,
    /// Start, s.
    pub start: f64,
    /// End (exclusive), s.
    pub end: f64,
}

impl LoadStep {
    /// The load force on each axis at time `t`.
    pub fn force_at(&self, t: f64) -> [f64; 2] {
        let mut f = [0.0; 2];
        if t >= self.start && t < self.end && self.axis < 2 {
            f[self.axis] = self.force;
        }
        f
    }
}

/// One experiment.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Preset name (`sine-0.25`, ...).
    pub name: &'static str,
    /// What the reference is, in words.
    pub description: &'static str,
    /// The reference trajectory.
    pub reference: ScenarioReference,
    /// Run length, s.
    pub duration: f64,
    /// Load step, if any.
    pub load: Option<LoadStep>,
    /// The paper's figures.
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
    /// A preset by name.
    pub fn preset(name: &str) -> Option<Scenario> {
        let s = match name {
            "sine-0.25" => Scenario {
                name: "sine-0.25",
                description: "0.125 sin(2 pi 0.25 t)",
                reference: ScenarioReference::Sine(Sine::spec_025()),
                duration: 20.0,
                load: None,
                paper: PaperFigures {
                    l2_e: Some([0.72, 0.68]),
                    max_e: Some([1.31, 1.40]),
                    l2_sigma: Some(0.48),
                    max_sigma: Some(1.05),
                    end_of_dwell_sigma: None,
                },
            },
            "sine-0.5" => Scenario {
                name: "sine-0.5",
                description: "0.125 sin(2 pi 0.5 t)",
                reference: ScenarioReference::Sine(Sine::spec_05()),
                duration: 20.0,
                load: None,
                paper: PaperFigures {
                    l2_e: Some([0.93, 0.95]),
                    max_e: Some([2.19, 2.25]),
                    l2_sigma: Some(0.49),
                    max_sigma: Some(1.45),
                    end_of_dwell_sigma: None,
                },
            },
            "smooth-step" => Scenario {
                name: "smooth-step",
                description: "0 -> +0.1 m, then +-0.1 m moves at 0.3 m/s with 2 s dwells",
                reference: ScenarioReference::SmoothSteps(SmoothSteps::spec()),
                duration: 20.0,
                load: None,
                paper: PaperFigures {
                    max_sigma: Some(0.92),
                    end_of_dwell_sigma: Some(0.05),
                    ..PaperFigures::default()
                },
            },
            "multisine" => Scenario {
                name: "multisine",
                description: "0.05 (sin 1.25 pi t + sin pi t + sin 0.5 pi t)",
                reference: ScenarioReference::MultiSine(MultiSine::spec()),
                duration: 24.0,
                load: None,
                paper: PaperFigures {
                    l2_e: Some([1.22, 1.24]),
                    max_e: Some([2.79, 2.68]),
                    l2_sigma: Some(0.52),
                    max_sigma: Some(1.44),
                    end_of_dwell_sigma: None,
                },
            },
            "disturbance" => Scenario {
                name: "disturbance",
                description: "0.125 sin(pi t), 100 N on cylinder 1 for 7.5 <= t < 12.5 s",
                reference: ScenarioReference::Sine(Sine::new(0.125, 0.5)),
                duration: 20.0,
                load: Some(LoadStep {
                    axis: 0,
                    force: 100.0,
                    start: 7.5,
                    end: 12.5,
                }),
                paper: PaperFigures::default(),
            },
            _ => return None,
        };
        Some(s)
    }

    /// Every preset, in suite order.
    pub fn all() -> Vec<Scenario> {
        NAMES.iter().filter_map(|n| Scenario::preset(n)).collect()
    }

    /// The load force on each axis at time `t`.
    pub fn load_at(&self, t: f64) -> [f64; 2] {
        self.load.map(|l| l.force_at(t)).unwrap_or([0.0; 2])
    }
}
