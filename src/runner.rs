//! Runs of the closed loop: a scenario, a controller, a rig, N axes, a seed.
//!
//! The loop itself is the engine's ([`pneu_sim::engine::run`]); this module
//! builds its pieces from data, records every signal ([`Record`]) and
//! computes the metrics with the engine's metrics core while the run goes.

pub use crate::controllers::ControllerKind;
use crate::controllers::{CommandsOnly, ControllerConfig, GuardSetting};
use crate::metrics::{self, Metrics};
use crate::record::Diagnosed;
use crate::record::Record;
use crate::scenario::Scenario;
use clap::ValueEnum;
use diarc::{Reference, Trajectory};
use pneu_model::{Rig, RigConfig};
use pneu_sim::metrics::{dwell_window_len, MetricsCore, MetricsSetup};
use pneu_sim::{engine, NoProbe, Plan};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::any::Any;

pub use pneu_sim::engine::STOP_MARGIN;

/// Which simulated rig.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RigPreset {
    /// The simulated rig with its non-idealities (`Rig::paper_like()`).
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

    /// The rig configuration for N axes at sample period `ts`.
    pub fn config_n<const N: usize>(&self, ts: f64) -> RigConfig<f64, N> {
        let mut c = match self {
            RigPreset::PaperLike => RigConfig::paper_like(),
            RigPreset::Ideal => RigConfig::ideal(),
            RigPreset::Harsh => RigConfig::harsh(),
        };
        c.ts = ts;
        c
    }

    /// The two-axis rig configuration at sample period `ts`.
    pub fn config(&self, ts: f64) -> RigConfig<f64, 2> {
        self.config_n(ts)
    }
}

/// The smallest and largest number of axes a run may have.
pub const AXES: std::ops::RangeInclusive<usize> = 2..=4;

/// A configuration for some number of axes, held for a run of that many.
fn downcast<T: Any + Clone, U: Any>(v: &U) -> Option<T> {
    (v as &dyn Any).downcast_ref::<T>().cloned()
}

/// The controller of a run: a name, or a full configuration (for 2, 3 or 4
/// axes).
#[derive(Clone, Debug, PartialEq)]
pub enum ControllerSpec {
    /// A named controller.
    Kind(ControllerKind),
    /// A configuration for two axes, with its label.
    Two(Box<ControllerConfig<2>>, String),
    /// A configuration for three axes.
    Three(Box<ControllerConfig<3>>, String),
    /// A configuration for four axes.
    Four(Box<ControllerConfig<4>>, String),
}

impl From<ControllerKind> for ControllerSpec {
    fn from(k: ControllerKind) -> Self {
        ControllerSpec::Kind(k)
    }
}

impl ControllerSpec {
    /// A two-axis DIARC configuration, labelled "diarc (custom)".
    pub fn diarc(cfg: diarc::DiarcConfig<f64, 2>) -> Self {
        ControllerSpec::Two(
            Box::new(ControllerConfig::Diarc(cfg)),
            "diarc (custom)".into(),
        )
    }

    /// The label in tables and JSON.
    pub fn label(&self) -> String {
        match self {
            ControllerSpec::Kind(k) => k.label().into(),
            ControllerSpec::Two(_, l)
            | ControllerSpec::Three(_, l)
            | ControllerSpec::Four(_, l) => l.clone(),
        }
    }

    /// The configuration for a run of N axes at period `ts`.
    pub fn config<const N: usize>(&self, ts: f64) -> Result<ControllerConfig<N>, String> {
        let (held, axes) = match self {
            ControllerSpec::Kind(k) => return Ok(k.config::<N>(ts)),
            ControllerSpec::Two(c, _) => (downcast::<ControllerConfig<N>, _>(c.as_ref()), 2),
            ControllerSpec::Three(c, _) => (downcast::<ControllerConfig<N>, _>(c.as_ref()), 3),
            ControllerSpec::Four(c, _) => (downcast::<ControllerConfig<N>, _>(c.as_ref()), 4),
        };
        held.map(|c| c.with_ts(ts)).ok_or_else(|| {
            format!("the controller configuration is for {axes} axes, the run has {N}")
        })
    }

    /// The number of axes a configuration is for (None for a name).
    pub fn axes(&self) -> Option<usize> {
        match self {
            ControllerSpec::Kind(_) => None,
            ControllerSpec::Two(..) => Some(2),
            ControllerSpec::Three(..) => Some(3),
            ControllerSpec::Four(..) => Some(4),
        }
    }
}

/// The rig of a run: a preset, or a full configuration (2, 3 or 4 axes).
#[derive(Clone, Debug, PartialEq)]
pub enum RigSpec {
    /// A preset.
    Preset(RigPreset),
    /// A two-axis rig, with its label.
    Two(Box<RigConfig<f64, 2>>, String),
    /// A three-axis rig.
    Three(Box<RigConfig<f64, 3>>, String),
    /// A four-axis rig.
    Four(Box<RigConfig<f64, 4>>, String),
}

impl From<RigPreset> for RigSpec {
    fn from(p: RigPreset) -> Self {
        RigSpec::Preset(p)
    }
}

impl RigSpec {
    /// The label in tables and JSON.
    pub fn label(&self) -> String {
        match self {
            RigSpec::Preset(p) => p.label().into(),
            RigSpec::Two(_, l) | RigSpec::Three(_, l) | RigSpec::Four(_, l) => l.clone(),
        }
    }

    /// The rig configuration for N axes at period `ts` (validated).
    pub fn config<const N: usize>(&self, ts: f64) -> Result<RigConfig<f64, N>, String> {
        let (held, axes) = match self {
            RigSpec::Preset(p) => (Some(p.config_n::<N>(ts)), N),
            RigSpec::Two(c, _) => (downcast::<RigConfig<f64, N>, _>(c.as_ref()), 2),
            RigSpec::Three(c, _) => (downcast::<RigConfig<f64, N>, _>(c.as_ref()), 3),
            RigSpec::Four(c, _) => (downcast::<RigConfig<f64, N>, _>(c.as_ref()), 4),
        };
        let mut cfg = held
            .ok_or_else(|| format!("the rig configuration is for {axes} axes, the run has {N}"))?;
        cfg.ts = ts;
        cfg.validate().map_err(|e| format!("invalid rig: {e}"))?;
        Ok(cfg)
    }

    /// The number of axes a configuration is for (None for a preset).
    pub fn axes(&self) -> Option<usize> {
        match self {
            RigSpec::Preset(_) => None,
            RigSpec::Two(..) => Some(2),
            RigSpec::Three(..) => Some(3),
            RigSpec::Four(..) => Some(4),
        }
    }
}

/// One run to make.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOptions {
    /// The experiment.
    pub scenario: Scenario,
    /// The controller.
    pub controller: ControllerSpec,
    /// The rig.
    pub rig: RigSpec,
    /// Number of axes (2..=4).
    pub axes: usize,
    /// Sample period, s.
    pub ts: f64,
    /// Sensor-noise seed (the scenario's `seed` overrides it).
    pub seed: u64,
    /// Settling window of the metrics, s.
    pub settle: f64,
    /// The sensor-fault guard around the controller.
    pub guard: GuardSetting,
    /// Keep every signal in [`RunResult::record`] (true), or only the
    /// metrics (false: the record stays empty; the tuner, the maps and the
    /// family studies, which read only metrics, run this way). The metrics
    /// are the same bits either way.
    pub record: bool,
}

impl RunOptions {
    /// The default run of a scenario: paper-like rig, two axes, 1 ms, seed
    /// 1, the scenario's settling window.
    pub fn new(scenario: Scenario, controller: impl Into<ControllerSpec>) -> Self {
        let settle = scenario.settle;
        Self {
            scenario,
            controller: controller.into(),
            rig: RigSpec::Preset(RigPreset::PaperLike),
            axes: 2,
            ts: 1e-3,
            seed: 1,
            settle,
            guard: GuardSetting::Off,
            record: true,
        }
    }

    /// The noise seed the run uses: the scenario's, else the run's.
    pub fn noise_seed(&self) -> u64 {
        self.scenario.seed.unwrap_or(self.seed)
    }
}

/// How a run ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "kebab-case")]
pub enum Outcome {
    /// Ran to the end.
    Completed,
    /// Stopped early: a non-finite signal, a piston at its end stop, or an
    /// invalid setup.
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

    fn of_engine(o: engine::Outcome) -> Self {
        match o {
            engine::Outcome::Completed { .. } => Outcome::Completed,
            engine::Outcome::Diverged { t, cause, .. } => Outcome::Diverged {
                t,
                reason: match cause {
                    engine::Divergence::NonFinite => "non-finite signal".into(),
                    engine::Divergence::EndStop(i) => {
                        format!("cylinder {} hit its end stop", i + 1)
                    }
                    engine::Divergence::InvalidTruthChange(e) => {
                        format!("scheduled truth change refused: {e}")
                    }
                },
            },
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

/// Run one closed loop (any supported number of axes).
pub fn run(opts: &RunOptions) -> RunResult {
    let r = match opts.axes {
        2 => run_n::<2>(opts),
        3 => run_n::<3>(opts),
        4 => run_n::<4>(opts),
        n => Err(format!("axes must be 2, 3 or 4, got {n}")),
    };
    r.unwrap_or_else(|reason| RunResult {
        options: opts.clone(),
        outcome: Outcome::Diverged { t: 0.0, reason },
        metrics: None,
        record: Record::default(),
    })
}

fn run_n<const N: usize>(opts: &RunOptions) -> Result<RunResult, String> {
    let ctrl = opts.controller.config::<N>(opts.ts)?.build()?;
    let rig_cfg = opts.rig.config::<N>(opts.ts)?;
    let rig = Rig::new(rig_cfg, opts.noise_seed()).map_err(|e| format!("invalid rig: {e}"))?;
    let sc = &opts.scenario;
    let n = (sc.duration / opts.ts).round() as usize;
    let traj = &sc.reference;
    let mut reference = |_k: usize, t: f64| Ok::<_, std::convert::Infallible>(traj.at(t));
    let Ok((outcome, record, metrics)) = if opts.record {
        guarded_loop(&mut reference, opts, ctrl, rig, n)?
    } else {
        // Nothing reads the diagnostics: the law computes the commands only.
        guarded_loop(&mut reference, opts, CommandsOnly(ctrl), rig, n)?
    };
    Ok(RunResult {
        options: opts.clone(),
        outcome,
        metrics,
        record,
    })
}

type LoopResult = (Outcome, Record, Option<Metrics>);

/// `run_loop` for the controller `ctrl`, behind the guard `opts.guard`
/// asks for.
fn guarded_loop<E, C, const N: usize>(
    reference: &mut dyn FnMut(usize, f64) -> Result<Reference<f64>, E>,
    opts: &RunOptions,
    ctrl: C,
    rig: Rig<f64, N>,
    n: usize,
) -> Result<Result<LoopResult, E>, String>
where
    C: diarc::SyncController<f64, N> + Diagnosed<N>,
    diarc::guard::Guarded<C, f64, N>: Diagnosed<N>,
{
    let sc = &opts.scenario;
    let (ts, settle, record) = (opts.ts, opts.settle, opts.record);
    Ok(match opts.guard.wrap(ctrl, ts)? {
        Ok(guarded) => run_loop(reference, sc, guarded, rig, n, ts, settle, record),
        Err(plain) => run_loop(reference, sc, plain, rig, n, ts, settle, record),
    })
}

/// The closed loop for any reference (the scenario's, samples, or a user's
/// function that may fail with `E`), controller and rig: `n` periods of
/// `ts` with the scenario's loads, truth changes, measurement delay and
/// sensor faults (its reference is not used: `reference` is). Records every
/// signal if `record` (else the returned record is empty) and computes the
/// metrics over t >= `settle` (None if the run diverged).
#[allow(clippy::too_many_arguments)]
pub fn run_loop<E, const N: usize, C>(
    reference: &mut dyn FnMut(usize, f64) -> Result<Reference<f64>, E>,
    scenario: &Scenario,
    mut ctrl: C,
    mut rig: Rig<f64, N>,
    n: usize,
    ts: f64,
    settle: f64,
    record: bool,
) -> Result<(Outcome, Record, Option<Metrics>), E>
where
    C: diarc::SyncController<f64, N> + Diagnosed<N>,
{
    let valve = rig.config().model.valve;
    let setup = MetricsSetup {
        ts,
        settle,
        load_window: scenario.load_window(),
        u_min: valve.command_min,
        u_max: valve.command_max,
    };
    let mut window = vec![0.0; dwell_window_len(ts)];
    let core = MetricsCore::<f64, N>::new(setup, &mut window);
    let plan = Plan {
        periods: n,
        ts,
        loads: &scenario.loads,
        truth: &scenario.truth,
        delay: scenario.delay,
        faults: &scenario.faults,
    };
    let mut observers = (record.then(|| Record::with_capacity(N, n)), core);
    let outcome = engine::run(
        &plan,
        reference,
        &mut ctrl,
        &mut rig,
        &mut observers,
        &mut NoProbe,
    )?;
    let (record, mut core) = observers;
    let record = record.unwrap_or_default();
    let outcome = Outcome::of_engine(outcome);
    let metrics = outcome.completed().then(|| {
        let mut m = metrics::from_summary(&core.summary(), settle);
        m.guard = ctrl.guard().map(|g| metrics::GuardSummary::of(&g, ts));
        m
    });
    Ok((outcome, record, metrics))
}

/// Run many closed loops in parallel on all cores; `progress` is called as
/// each finishes (done, total, result), in completion order. The results
/// are in the order of `jobs` and identical to serial runs.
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
