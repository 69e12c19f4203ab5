//! The controllers the runner can drive: their names, their configurations,
//! and one enum that runs any of them for N axes.
//!
//! A name means one thing everywhere (CLI, Python, JSON): `diarc-tuned` is
//! always `DiarcConfig::tuned()` (the 150 Hz valve's gains), whatever rig it
//! runs on; `diarc-tuned-harsh` is `DiarcConfig::tuned_harsh()` (100 Hz);
//! `diarc-robust` is `ExtendedConfig::robust()` (the law with desired
//! compensation, the estimator held at rest, integral action, the valve
//! governor and dc1_hat reversed at turns and released at breakaway; gains
//! for a family around paper-like).

use crate::record::Diagnosed;
use clap::ValueEnum;
use diarc::extended::{Extended, ExtendedConfig};
use diarc::pid::{Pid, PidConfig};
use diarc::{Controller, Diagnostics, DiarcConfig, Reference, SyncController};
use nalgebra::SVector;
use pneu_model::Measurement;
use serde::{Deserialize, Serialize};

/// A named controller.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// DIARC with cross-coupling, the paper's gains (`DiarcConfig::paper()`).
    Diarc,
    /// DIARC with the gains `pneu tune` found for the 150 Hz valve of the
    /// paper-like rig (`DiarcConfig::tuned()`).
    DiarcTuned,
    /// DIARC with the gains `pneu tune` found for the 100 Hz valve of the
    /// harsh rig (`DiarcConfig::tuned_harsh()`).
    DiarcTunedHarsh,
    /// DIARC with desired compensation, the gains tuned for a family of
    /// rigs around the paper-like rig, the estimator held at rest, integral
    /// action, a valve governor and the fast compensation reversed at turns
    /// and released at breakaway (`ExtendedConfig::robust()`): a smooth
    /// default for a rig that is not the nominal one.
    DiarcRobust,
    /// DIARC with the paper's gains without cross-coupling (beta = 0,
    /// K_sigma = 0).
    DiarcUncoupled,
    /// Per-axis PID with feed-forward plus a cross-coupled PI on sigma.
    Pid,
    /// The paper's DIARC gains with the extension layer
    /// (`ExtendedConfig::paper_like()`, `diarc::extended`).
    DiarcExtended,
}

/// Every kind, in the order the CLI lists them.
pub const KINDS: [ControllerKind; 7] = [
    ControllerKind::Diarc,
    ControllerKind::DiarcTuned,
    ControllerKind::DiarcTunedHarsh,
    ControllerKind::DiarcRobust,
    ControllerKind::DiarcUncoupled,
    ControllerKind::Pid,
    ControllerKind::DiarcExtended,
];

impl ControllerKind {
    /// The controllers of the default suite.
    pub fn suite() -> &'static [ControllerKind] {
        &[
            ControllerKind::Diarc,
            ControllerKind::DiarcUncoupled,
            ControllerKind::Pid,
            ControllerKind::DiarcTuned,
            ControllerKind::DiarcExtended,
        ]
    }

    /// Command-line name.
    pub fn label(&self) -> &'static str {
        match self {
            ControllerKind::Diarc => "diarc",
            ControllerKind::DiarcTuned => "diarc-tuned",
            ControllerKind::DiarcTunedHarsh => "diarc-tuned-harsh",
            ControllerKind::DiarcRobust => "diarc-robust",
            ControllerKind::DiarcUncoupled => "diarc-uncoupled",
            ControllerKind::Pid => "pid",
            ControllerKind::DiarcExtended => "diarc-extended",
        }
    }

    /// The kind of a command-line name.
    pub fn parse(name: &str) -> Option<Self> {
        KINDS.iter().copied().find(|k| k.label() == name)
    }

    /// The family of the controller (which law runs).
    pub fn family(&self) -> Family {
        match self {
            ControllerKind::Pid => Family::Pid,
            ControllerKind::DiarcExtended | ControllerKind::DiarcRobust => Family::Extended,
            _ => Family::Diarc,
        }
    }

    /// The configuration this name stands for, at sample period `ts`.
    pub fn config<const N: usize>(&self, ts: f64) -> ControllerConfig<N> {
        match self {
            ControllerKind::Diarc => ControllerConfig::Diarc(DiarcConfig::paper().with_ts(ts)),
            ControllerKind::DiarcTuned => ControllerConfig::Diarc(DiarcConfig::tuned().with_ts(ts)),
            ControllerKind::DiarcTunedHarsh => {
                ControllerConfig::Diarc(DiarcConfig::tuned_harsh().with_ts(ts))
            }
            ControllerKind::DiarcRobust => {
                let mut c = ExtendedConfig::robust();
                c.inner = c.inner.with_ts(ts);
                ControllerConfig::Extended(Box::new(c))
            }
            ControllerKind::DiarcUncoupled => {
                ControllerConfig::Diarc(DiarcConfig::paper().uncoupled().with_ts(ts))
            }
            ControllerKind::Pid => ControllerConfig::Pid(PidConfig {
                ts,
                ..PidConfig::tuned()
            }),
            ControllerKind::DiarcExtended => {
                let mut c = ExtendedConfig::paper_like();
                c.inner = c.inner.with_ts(ts);
                ControllerConfig::Extended(Box::new(c))
            }
        }
    }
}

/// Which law a controller runs.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Family {
    /// `diarc::Controller`.
    Diarc,
    /// `diarc::pid::Pid`.
    Pid,
    /// `diarc::extended::Extended`.
    Extended,
}

/// A controller's full configuration for N axes.
// Built once per run, never in a loop: the size difference costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum ControllerConfig<const N: usize> {
    /// The DIARC law.
    Diarc(DiarcConfig<f64, N>),
    /// The PID baseline.
    Pid(PidConfig<f64, N>),
    /// The extended controller.
    Extended(Box<ExtendedConfig<f64, N>>),
}

impl<const N: usize> ControllerConfig<N> {
    /// The same configuration at sample period `ts`.
    pub fn with_ts(self, ts: f64) -> Self {
        match self {
            ControllerConfig::Diarc(c) => ControllerConfig::Diarc(c.with_ts(ts)),
            ControllerConfig::Pid(c) => ControllerConfig::Pid(PidConfig { ts, ..c }),
            ControllerConfig::Extended(mut c) => {
                c.inner = c.inner.with_ts(ts);
                ControllerConfig::Extended(c)
            }
        }
    }

    /// Build the controller; the error names the field.
    pub fn build(&self) -> Result<AnyController<N>, String> {
        match self {
            ControllerConfig::Diarc(c) => Controller::new(*c)
                .map(|c| AnyController::Diarc(Box::new(c), Box::new(None)))
                .map_err(|e| format!("invalid controller configuration: {e}")),
            ControllerConfig::Pid(c) => Pid::new(*c)
                .map(|c| AnyController::Pid(Box::new(c)))
                .map_err(|e| format!("invalid PID configuration: {e}")),
            ControllerConfig::Extended(c) => Extended::new(**c)
                .map(|c| AnyController::Extended(Box::new(c), Box::new(None)))
                .map_err(|e| format!("invalid controller configuration: {e}")),
        }
    }
}

/// A controller of the suite, with the diagnostics of its last period.
#[derive(Clone, Debug)]
pub enum AnyController<const N: usize> {
    /// A DIARC controller (any configuration).
    Diarc(Box<Controller<f64, N>>, Box<Option<Diagnostics<f64, N>>>),
    /// The PID baseline.
    Pid(Box<Pid<f64, N>>),
    /// The extended DIARC controller (`diarc::extended`).
    Extended(Box<Extended<f64, N>>, Box<Option<Diagnostics<f64, N>>>),
}

impl<const N: usize> SyncController<f64, N> for AnyController<N> {
    fn step(&mut self, m: &Measurement<f64, N>, r: &Reference<f64>) -> SVector<f64, N> {
        match self {
            AnyController::Diarc(c, last) => {
                let out = c.update(m, r);
                **last = Some(out.diagnostics);
                out.u
            }
            AnyController::Pid(c) => c.step(m, r),
            AnyController::Extended(c, last) => {
                let out = c.update(m, r);
                **last = Some(out.inner.diagnostics);
                out.u
            }
        }
    }

    fn reset(&mut self) {
        match self {
            AnyController::Diarc(c, last) => {
                c.reset();
                **last = None;
            }
            AnyController::Pid(c) => c.reset(),
            AnyController::Extended(c, last) => {
                SyncController::reset(c.as_mut());
                **last = None;
            }
        }
    }
}

impl<const N: usize> Diagnosed<N> for AnyController<N> {
    fn last_diagnostics(&self) -> Option<&Diagnostics<f64, N>> {
        match self {
            AnyController::Diarc(_, d) | AnyController::Extended(_, d) => d.as_ref().as_ref(),
            AnyController::Pid(_) => None,
        }
    }
}

/// A controller of the suite that keeps no diagnostics: each period runs
/// the law's `SyncController::step`, which the compiler reduces to the
/// commands (the diagnostics are not built), the same bits as
/// [`AnyController`]'s period. The runs that only score (no record) use
/// it: the tuner, the maps, the family studies.
#[derive(Clone, Debug)]
pub struct CommandsOnly<const N: usize>(pub AnyController<N>);

impl<const N: usize> SyncController<f64, N> for CommandsOnly<N> {
    fn step(&mut self, m: &Measurement<f64, N>, r: &Reference<f64>) -> SVector<f64, N> {
        match &mut self.0 {
            AnyController::Diarc(c, _) => c.step(m, r),
            AnyController::Pid(c) => c.step(m, r),
            AnyController::Extended(c, _) => c.step(m, r),
        }
    }

    fn reset(&mut self) {
        self.0.reset();
    }
}

impl<const N: usize> Diagnosed<N> for CommandsOnly<N> {
    fn last_diagnostics(&self) -> Option<&Diagnostics<f64, N>> {
        None
    }
}

/// A controller behind the sensor-fault guard (`diarc::guard`).
pub type GuardedController<const N: usize> = diarc::guard::Guarded<AnyController<N>, f64, N>;

impl<const N: usize> Diagnosed<N> for diarc::guard::Guarded<CommandsOnly<N>, f64, N> {
    fn last_diagnostics(&self) -> Option<&Diagnostics<f64, N>> {
        None
    }
    fn guard(&self) -> Option<diarc::guard::GuardDiagnostics<N>> {
        Some(self.diagnostics())
    }
}

impl<const N: usize> Diagnosed<N> for GuardedController<N> {
    fn last_diagnostics(&self) -> Option<&Diagnostics<f64, N>> {
        self.inner().last_diagnostics()
    }
    fn guard(&self) -> Option<diarc::guard::GuardDiagnostics<N>> {
        Some(self.diagnostics())
    }
}

/// Whether and how a run guards its controller against sensor faults.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Hash, ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GuardSetting {
    /// No guard: the controller sees the measurement as it is (the paper).
    #[default]
    Off,
    /// `GuardConfig::paper()`: detection, estimated velocity and pressures
    /// for bad channels, a controlled stop for a lost position.
    On,
    /// As `on`, with no velocity sensor: the velocity is always estimated
    /// from the position.
    PositionOnly,
}

impl GuardSetting {
    /// Command-line name.
    pub fn label(&self) -> &'static str {
        match self {
            GuardSetting::Off => "off",
            GuardSetting::On => "on",
            GuardSetting::PositionOnly => "position-only",
        }
    }

    /// Wrap a controller (None for `Off`); the error names the field.
    #[allow(clippy::type_complexity)]
    pub fn wrap<C: SyncController<f64, N>, const N: usize>(
        &self,
        ctrl: C,
        ts: f64,
    ) -> Result<Result<diarc::guard::Guarded<C, f64, N>, C>, String> {
        let mut cfg = match self {
            GuardSetting::Off => return Ok(Err(ctrl)),
            GuardSetting::On => diarc::guard::GuardConfig::paper(),
            GuardSetting::PositionOnly => diarc::guard::GuardConfig::paper().position_only(),
        };
        cfg.ts = ts;
        diarc::guard::Guarded::new(ctrl, cfg)
            .map(Ok)
            .map_err(|e| format!("invalid guard configuration: {e}"))
    }
}
