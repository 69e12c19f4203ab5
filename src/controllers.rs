//! The controllers the runner can drive, behind one enum.

use crate::record::Record;
use crate::runner::{ControllerKind, RigPreset};
use diarc::{Controller, DiarcConfig, Reference, SyncController};
use nalgebra::Vector2;
use pneu_model::Measurement;

/// A controller of the suite, with what the runner records from it.
#[derive(Clone, Debug)]
pub enum AnyController {
    /// A DIARC controller (any configuration).
    Diarc(
        Box<Controller<f64, 2>>,
        Box<Option<diarc::Diagnostics<f64, 2>>>,
    ),
    /// The PID baseline.
    Pid(Box<diarc::pid::Pid<f64, 2>>),
    /// The extended DIARC controller (`diarc::extended`).
    Extended(
        Box<diarc::extended::Extended<f64, 2>>,
        Box<Option<diarc::Diagnostics<f64, 2>>>,
    ),
}

impl AnyController {
    /// One period.
    pub fn step(&mut self, m: &Measurement<f64, 2>, r: &Reference<f64>) -> Vector2<f64> {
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

    /// Append this period's estimates and fault code to the record.
    pub fn record(&self, rec: &mut Record) {
        match self {
            AnyController::Diarc(_, last) | AnyController::Extended(_, last) if last.is_some() => {
                let Some(d) = last.as_ref() else { return };
                for i in 0..2 {
                    for j in 0..3 {
                        rec.theta1[i][j].push(d.theta1[i][j]);
                    }
                    rec.theta2[i].push(d.theta2[i]);
                    rec.dc1[i].push(d.dc1[i]);
                    rec.dc2[i].push(d.dc2[i]);
                }
                rec.fault.push(d.fault_code());
            }
            _ => {
                for i in 0..2 {
                    for j in 0..3 {
                        rec.theta1[i][j].push(f64::NAN);
                    }
                    rec.theta2[i].push(f64::NAN);
                    rec.dc1[i].push(f64::NAN);
                    rec.dc2[i].push(f64::NAN);
                }
                rec.fault.push(0);
            }
        }
    }
}

/// The DIARC configuration a kind stands for, at sample period `ts`.
pub fn diarc_config(kind: ControllerKind, ts: f64) -> Option<DiarcConfig<f64, 2>> {
    match kind {
        ControllerKind::Diarc => Some(DiarcConfig::paper().with_ts(ts)),
        ControllerKind::DiarcUncoupled => Some(DiarcConfig::paper().uncoupled().with_ts(ts)),
        ControllerKind::Pid => None,
        ControllerKind::DiarcTuned => Some(DiarcConfig::tuned().with_ts(ts)),
        ControllerKind::DiarcExtended => Some(
            diarc::extended::ExtendedConfig::paper_like()
                .inner
                .with_ts(ts),
        ),
    }
}

/// The DIARC configuration a kind stands for on a rig preset: as
/// [`diarc_config`], except that `diarc-tuned` takes
/// `DiarcConfig::tuned_harsh()` on the harsh rig.
pub fn diarc_config_for(
    kind: ControllerKind,
    rig: RigPreset,
    ts: f64,
) -> Option<DiarcConfig<f64, 2>> {
    match (kind, rig) {
        (ControllerKind::DiarcTuned, RigPreset::Harsh) => {
            Some(DiarcConfig::tuned_harsh().with_ts(ts))
        }
        _ => diarc_config(kind, ts),
    }
}

/// Build a controller of the given kind at sample period `ts`; `custom`
/// replaces the kind's DIARC configuration.
pub fn build(
    kind: ControllerKind,
    custom: Option<DiarcConfig<f64, 2>>,
    ts: f64,
) -> Result<AnyController, String> {
    if kind == ControllerKind::DiarcExtended {
        // The extension around its own inner law (or a custom inner law).
        let inner = custom
            .unwrap_or_else(|| diarc::extended::ExtendedConfig::paper_like().inner)
            .with_ts(ts);
        let cfg = diarc::extended::ExtendedConfig {
            inner,
            ..diarc::extended::ExtendedConfig::paper_like()
        };
        return diarc::extended::Extended::new(cfg)
            .map(|c| AnyController::Extended(Box::new(c), Box::new(None)))
            .map_err(|e| format!("invalid controller configuration: {e}"));
    }
    let cfg = match (kind, custom) {
        (ControllerKind::Pid, _) => None,
        (_, Some(c)) => Some(c.with_ts(ts)),
        (k, None) => diarc_config(k, ts),
    };
    match cfg {
        Some(cfg) => Controller::new(cfg)
            .map(|c| AnyController::Diarc(Box::new(c), Box::new(None)))
            .map_err(|e| format!("invalid controller configuration: {e}")),
        None => diarc::pid::Pid::new(diarc::pid::PidConfig {
            ts,
            ..diarc::pid::PidConfig::tuned()
        })
        .map(|c| AnyController::Pid(Box::new(c)))
        .map_err(|e| format!("invalid PID configuration: {e}")),
    }
}
