//! The closed loop: rig, sensors and controller stepped at the controller's
//! period, every signal recorded.

use crate::controllers::AnyController;
use crate::metrics::{self, Metrics};
use crate::record::Record;
use crate::scenario::{LoadStep, Scenario};
use clap::ValueEnum;
use diarc::trajectory::Trajectory;
use nalgebra::Vector2;
use pneu_model::{Rig, RigConfig};
use rayon::prelude::*;
use serde::Serialize;

/// Which controller drives the rig.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// DIARC with cross-coupling, the paper's gains (`DiarcConfig::paper()`).
    Diarc,
    /// DIARC with gains tuned for the rig's valve by `pneu tune`:
    /// `DiarcConfig::tuned()`, or `DiarcConfig::tuned_harsh()` when the rig
    /// preset is `harsh` (also for a user-defined rig run under that preset).
    DiarcTuned,
    /// DIARC with the paper's gains without cross-coupling (beta = 0,
    /// K_sigma = 0).
    DiarcUncoupled,
    /// Per-axis PID with feed-forward plus a cross-coupled PI on sigma.
    Pid,
    /// The paper's DIARC gains with desired compensation, speed-gated
    /// estimation and integral action (`diarc::extended`).
    DiarcExtended,
}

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
            ControllerKind::DiarcUncoupled => "diarc-uncoupled",
            ControllerKind::Pid => "pid",
            ControllerKind::DiarcTuned => "diarc-tuned",
            ControllerKind::DiarcExtended => "diarc-extended",
        }
    }
}

/// Which simulated rig.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RigPreset {
    /// SPEC 2.7's non-idealities (`Rig::paper_like()`).
    PaperLike,
    /// The controller's own model as plant (`Rig::ideal()`).
    Ideal,
    /// `paper_like()` with a 100 Hz valve.
    Harsh,
}

impl RigPreset {
    /// Command-line name.
    pub fn label(&self) -> &'static str {
        match self {
            RigPreset::PaperLike => "paper-like",
            RigPreset::Ideal => "ideal",
            RigPreset::Harsh => "harsh",
        }
    }

    /// The rig configuration at sample period `ts`.
    pub fn config(&self, ts: f64) -> RigConfig<f64, 2> {
        let mut c = match self {
            RigPreset::PaperLike => RigConfig::paper_like(),
            RigPreset::Ideal => RigConfig::ideal(),
            RigPreset::Harsh => RigConfig::harsh(),
        };
        c.ts = ts;
        c
    }
}

/// One run to make.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct RunOptions {
    /// The experiment.
    pub scenario: Scenario,
    /// The controller.
    pub controller: ControllerKind,
    /// The rig preset.
    pub rig: RigPreset,
    /// A user-defined rig instead of the preset (its `ts` is replaced by the
    /// run's `ts`).
    pub rig_config: Option<RigConfig<f64, 2>>,
    /// A user-defined DIARC configuration instead of the kind's (its `ts` is
    /// replaced by the run's `ts`; ignored for the PID baseline).
    pub diarc_config: Option<diarc::DiarcConfig<f64, 2>>,
    /// Sample period, s.
    pub ts: f64,
    /// Sensor-noise seed.
    pub seed: u64,
    /// Settling window of the metrics, s.
    pub settle: f64,
}

impl RunOptions {
    /// The default run of a scenario: paper-like rig, 1 ms, seed 1.
    pub fn new(scenario: Scenario, controller: ControllerKind) -> Self {
        Self {
            scenario,
            controller,
            rig: RigPreset::PaperLike,
            rig_config: None,
            diarc_config: None,
            ts: 1e-3,
            seed: 1,
            settle: metrics::SETTLE,
        }
    }
}

/// How a run ended.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "kebab-case")]
pub enum Outcome {
    /// Ran to the end.
    Completed,
    /// Stopped early: a non-finite signal, or a piston at its end stop while
    /// tracking.
    Diverged {
        /// When, s.
        t: f64,
        /// What happened.
        reason: String,
    },
}

impl Outcome {
    /// Whether the run completed.
    pub fn completed(&self) -> bool {
        matches!(self, Outcome::Completed)
    }

    /// One-line description.
    pub fn describe(&self) -> String {
        match self {
            Outcome::Completed => "ok".into(),
            Outcome::Diverged { t, reason } => format!("DIVERGED at t = {t:.3} s: {reason}"),
        }
    }
}

/// The result of one run.
#[derive(Clone, Debug)]
pub struct RunResult {
    /// What was run.
    pub options: RunOptions,
    /// How it ended.
    pub outcome: Outcome,
    /// The metrics (None if the run diverged: a diverged run has no numbers).
    pub metrics: Option<Metrics>,
    /// Every signal.
    pub record: Record,
}

/// A piston within this distance of an end stop counts as having hit it.
pub const STOP_MARGIN: f64 = 1e-4;

/// Run one closed loop.
pub fn run(opts: &RunOptions) -> RunResult {
    let rig_cfg = match opts.rig_config {
        Some(mut c) => {
            c.ts = opts.ts;
            c
        }
        None => opts.rig.config(opts.ts),
    };
    let custom = opts
        .diarc_config
        .or_else(|| crate::controllers::diarc_config_for(opts.controller, opts.rig, opts.ts));
    let built = crate::controllers::build(opts.controller, custom, opts.ts).and_then(|c| {
        Rig::new(rig_cfg, opts.seed)
            .map(|r| (c, r))
            .map_err(|e| format!("invalid rig: {e}"))
    });
    let (ctrl, rig) = match built {
        Ok(pair) => pair,
        Err(reason) => {
            return RunResult {
                options: *opts,
                outcome: Outcome::Diverged { t: 0.0, reason },
                metrics: None,
                record: Record::default(),
            }
        }
    };
    let sc = &opts.scenario;
    let n = (sc.duration / opts.ts).round() as usize;
    let mut reference =
        |_k: usize, t: f64| -> Result<_, std::convert::Infallible> { Ok(sc.reference.at(t)) };
    let Ok((outcome, rec, metrics)) =
        run_loop(&mut reference, sc.load, ctrl, rig, n, opts.ts, opts.settle);
    RunResult {
        options: *opts,
        outcome,
        metrics,
        record: rec,
    }
}

/// The closed loop itself, for any reference (a preset's trajectory, samples,
/// or a user's function that may fail with `E`), controller and rig: `n`
/// periods of `ts`. Per period: the load is set, the reference taken, the
/// sensors read, the controller stepped, the true state recorded with the
/// command computed from it, then the rig advanced. A non-finite signal or a
/// piston at its end stop ends the run as diverged (no metrics).
pub fn run_loop<E>(
    reference: &mut dyn FnMut(usize, f64) -> Result<diarc::Reference<f64>, E>,
    load: Option<LoadStep>,
    mut ctrl: AnyController,
    mut rig: Rig<f64, 2>,
    n: usize,
    ts: f64,
    settle: f64,
) -> Result<(Outcome, Record, Option<Metrics>), E> {
    let half = rig.config().model.cylinder.half_stroke();
    let mut rec = Record::with_capacity(n);
    let mut outcome = Outcome::Completed;
    for k in 0..n {
        let t = k as f64 * ts;
        let l = load.map(|l| l.force_at(t)).unwrap_or([0.0; 2]);
        rig.set_load_force(Vector2::new(l[0], l[1]));
        let r = reference(k, t)?;
        let m = rig.measure();
        let u = ctrl.step(&m, &r);
        let truth = rig.truth();
        rec.t.push(t);
        rec.x_d.push(r.x);
        rec.xdot_d.push(r.xdot);
        for i in 0..2 {
            rec.x[i].push(truth.x[i]);
            rec.xdot[i].push(truth.xdot[i]);
            rec.pa[i].push(truth.pa[i]);
            rec.pb[i].push(truth.pb[i]);
            rec.u[i].push(u[i]);
            rec.e[i].push(truth.x[i] - r.x);
            rec.load[i].push(l[i]);
        }
        rec.sigma.push((truth.x[0] - r.x) - (truth.x[1] - r.x));
        ctrl.record(&mut rec);
        rec.air.push(rig.air_consumed());
        let finite = truth
            .x
            .iter()
            .chain(truth.pa.iter())
            .chain(truth.pb.iter())
            .all(|v| v.is_finite())
            && u.iter().all(|v| v.is_finite());
        if !finite {
            outcome = Outcome::Diverged {
                t,
                reason: "non-finite signal".into(),
            };
            break;
        }
        if let Some(i) = (0..2).find(|&i| truth.x[i].abs() >= half - STOP_MARGIN) {
            outcome = Outcome::Diverged {
                t,
                reason: format!("cylinder {} hit its end stop", i + 1),
            };
            break;
        }
        rig.step(&u);
    }
    let metrics = if outcome.completed() {
        Some(metrics::compute(
            &rec,
            settle,
            load.map(|l| (l.start, l.end)),
        ))
    } else {
        None
    };
    Ok((outcome, rec, metrics))
}

/// Run many closed loops in parallel on all cores; `progress` is called as
/// each finishes (done, total, result), in completion order.
pub fn run_all<F>(jobs: &[RunOptions], progress: F) -> Vec<RunResult>
where
    F: Fn(usize, usize, &RunResult) + Sync,
{
    let done = std::sync::atomic::AtomicUsize::new(0);
    let total = jobs.len();
    jobs.par_iter()
        .map(|j| {
            let r = run(j);
            let k = done.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
            progress(k, total, &r);
            r
        })
        .collect()
}
