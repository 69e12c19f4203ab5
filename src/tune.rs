//! The gain tuner: search the DIARC gains by simulation.
//!
//! [`tune`] runs the closed loop ([`crate::runner::run`] with
//! a candidate [`crate::runner::ControllerSpec::diarc`]) on a rig (a preset or a user-defined
//! [`RigConfig`]) for a set of scenarios and sensor-noise seeds, scores every
//! run with a weighted [`Weights`] objective and minimises the mean score
//! with argmin's Nelder-Mead simplex (no gradients) over a handful of gains
//! in log-space ([`Param`]). The runs of one evaluation go in parallel
//! (rayon), or to an [`Evaluator`] ([`Hooks::evaluate`], e.g. a cluster:
//! each [`TuneRun`] is self-contained and serializable, and
//! [`TuneRun::run`] is what the default path does); the result is
//! deterministic for given options (the simulation is bit-for-bit
//! reproducible and the scores are summed in a fixed order), wherever the
//! runs go.
//!
//! The objective of one run, in natural units:
//!
//! ```text
//! J = w_acc  * (L2[e1] + L2[e2]) / 2       mm
//!   + w_sync * L2[sigma]                   mm
//!   + w_valve * at_limit_fraction          (0..1)
//!   + w_air  * air_g_per_s                 g/s
//!   + w_peak * max(max|e1|, max|e2|, max|sigma|)   mm
//!   + w_du   * mean_abs_du                 V
//!   + w_cycle * limit_cycle_s              s in a sustained oscillation
//! ```
//!
//! (`limit_cycle_s`: [`crate::metrics::Metrics::limit_cycle_s`], 10 Hz and
//! faster, swings of 0.5 mm and more), averaged over every (scenario, noise
//! seed) run of a rig. With a family of rigs ([`TuneOptions::family`]) the
//! objective is taken over the rig and every rig of the family and combined
//! by [`Aggregate`]: the mean, the worst rig, or CVaR (the mean of the
//! worst fraction of the rigs). A diverged run scores
//! [`DIVERGED_PENALTY`] (finite, so the simplex moves away from it), and a
//! gain outside its [`Param::bounds`] adds a penalty growing with the
//! distance (the simulation uses the clamped gain).
//!
//! With [`TuneOptions::extension`] the tuner tunes the extended controller
//! (`diarc::extended`): every run is of that extension around the
//! candidate gains, and [`TuneOptions::extension_params`] ([`ExtParam`])
//! are searched with the gains.
//!
//! The initial simplex is drawn from [`TuneOptions::seed`]
//! (xoshiro256++): vertex 0 is the start configuration, vertex j a random
//! log-space step of about [`TuneOptions::spread`] along parameter j plus a
//! smaller random step along every parameter.

use crate::controllers::ControllerConfig;
use crate::metrics::Metrics;
use crate::runner::{self, ControllerSpec, Outcome, RigPreset, RigSpec, RunOptions};
use crate::scenario::Scenario;
use argmin::core::observers::{Observe, ObserverMode};
use argmin::core::{CostFunction, Executor, IterState, State, KV};
use argmin::solver::neldermead::NelderMead;
use diarc::extended::ExtendedConfig;
use diarc::DiarcConfig;
use nalgebra::SVector;
use pneu_model::RigConfig;
use rand_xoshiro::rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt::Write;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

/// The error of a call stopped through [`Hooks::cancel`].
pub const CANCELLED: &str = "cancelled";

/// Runs the closed-loop runs of one tuner evaluation somewhere else than
/// on this machine's threads (e.g. a cluster): gets the runs, returns one
/// [`TuneRunResult`] per run, in order ([`TuneRun::run`] of each gives the
/// numbers of the default path, bit for bit). An error stops the search.
pub type Evaluator = Arc<dyn Fn(&[TuneRun]) -> Result<Vec<TuneRunResult>, String> + Send + Sync>;

/// Hooks of a long call ([`tune_with`], [`crate::maps::robustness_map_with`]):
/// stop it from another thread and follow its progress.
#[derive(Clone, Default)]
pub struct Hooks {
    /// Set to true (from any thread) to stop the call: closed-loop runs not
    /// yet started are skipped, the ones running finish (one run is ~0.1 s),
    /// and the call returns the error [`CANCELLED`].
    pub cancel: Option<Arc<AtomicBool>>,
    /// Called with (done, total) as the work advances (tune: Nelder-Mead
    /// iterations; maps: cells), from whichever thread made the progress.
    #[allow(clippy::type_complexity)]
    pub progress: Option<Arc<dyn Fn(usize, usize) + Send + Sync>>,
    /// Where the tuner's runs go ([`tune_with`] only; None: in parallel on
    /// this machine, rayon).
    pub evaluate: Option<Evaluator>,
}

impl Hooks {
    /// Whether the call was asked to stop.
    pub fn cancelled(&self) -> bool {
        self.cancel
            .as_ref()
            .is_some_and(|c| c.load(Ordering::Relaxed))
    }

    /// Report progress (if a callback is set).
    pub fn report(&self, done: usize, total: usize) {
        if let Some(p) = &self.progress {
            p(done, total);
        }
    }
}

/// Score of a run that diverged (finite: the simplex needs numbers).
pub const DIVERGED_PENALTY: f64 = 1000.0;

/// Penalty per unit of log-distance outside a parameter's bounds.
const BOUND_PENALTY: f64 = 100.0;

/// A gain the tuner can move (every axis together; searched in log-space).
///
/// K_p and h1^2/(4 eta1) enter the law only as their sum K_r (Eqs. 19, 28
/// and pdot_Ldc), K_q and h2^2/(4 eta2) only as their sum (Eqs. 33, 37):
/// the tuner moves the sums, scaling both parts by the same factor.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Param {
    /// The position-loop gain K_r = K_p + h1^2/(4 eta1) of axis 1, N s/m
    /// (K_p and eta1 scaled; the other axes keep their ratio to axis 1).
    KR,
    /// The pressure-loop gain K_q + h2^2/(4 eta2), 1/s (K_q and eta2
    /// scaled; h2 fixed).
    KPressure,
    /// The ratio of axis 2's position-loop gain K_r to axis 1's (axes 3, 5,
    /// ... follow axis 1, 4, 6, ... axis 2).
    KRRatio,
    /// Lambda, 1/s.
    Lambda,
    /// K_sigma, N/m.
    KSigma,
    /// beta.
    Beta,
    /// gamma_c1: adaptation rate of the fast compensation dc1.
    GammaC1,
    /// dc1M, N: bound of the fast compensation dc1.
    Dc1Max,
    /// Upper bound of the Coulomb-friction estimate A_f (`theta1[1]`), N; the
    /// initial estimate is lowered to it if above. A_f S_f(xd) with the
    /// measured velocity acts as a relay at velocity reversals (a piston
    /// that slips the wrong way gets pushed further); capping it stops that
    /// limit cycle and leaves the friction to dc1 and the feedback.
    AfMax,
    /// Bound of the offset estimate `theta1[2]` = -F_L + f_n, N (symmetric,
    /// +-value). The estimator's plant model does not know dc1, so with the
    /// Coulomb estimate capped it reads the uncompensated friction as an
    /// offset and ramps it (rate-limited) after every reversal, dragging a
    /// tracking error along; a tight bound keeps it near 0.
    FlMax,
}

impl Param {
    /// Every parameter.
    pub const ALL: [Param; 10] = [
        Param::KR,
        Param::KRRatio,
        Param::KPressure,
        Param::Lambda,
        Param::KSigma,
        Param::Beta,
        Param::GammaC1,
        Param::Dc1Max,
        Param::AfMax,
        Param::FlMax,
    ];

    /// Command-line name.
    pub fn name(&self) -> &'static str {
        match self {
            Param::KR => "k_r",
            Param::KPressure => "k_pl",
            Param::KRRatio => "k_r_ratio",
            Param::Lambda => "lambda",
            Param::KSigma => "k_sigma",
            Param::Beta => "beta",
            Param::GammaC1 => "gamma_c1",
            Param::Dc1Max => "dc1_max",
            Param::AfMax => "af_max",
            Param::FlMax => "fl_max",
        }
    }

    /// Parse a command-line name.
    pub fn parse(s: &str) -> Option<Param> {
        Param::ALL.into_iter().find(|p| p.name() == s)
    }

    /// The range searched (values outside are clamped and penalised).
    pub fn bounds(&self) -> (f64, f64) {
        match self {
            Param::KR => (10.0, 20000.0),
            Param::KPressure => (5.0, 20000.0),
            Param::KRRatio => (0.1, 10.0),
            Param::Lambda => (5.0, 2000.0),
            Param::KSigma => (0.01, 1e5),
            Param::Beta => (1e-4, 30.0),
            Param::GammaC1 => (1.0, 1e6),
            Param::Dc1Max => (0.1, 500.0),
            Param::AfMax => (0.1, 250.0),
            Param::FlMax => (0.01, 100.0),
        }
    }

    /// The value in a configuration (axis 1).
    pub fn get(&self, c: &DiarcConfig<f64, 2>) -> f64 {
        match self {
            Param::KR => c.k_p[0] + c.h1[0] * c.h1[0] / (4.0 * c.eta1[0]),
            Param::KPressure => c.k_q[0] + c.h2[0] * c.h2[0] / (4.0 * c.eta2[0]),
            Param::KRRatio => {
                (c.k_p[1] + c.h1[1] * c.h1[1] / (4.0 * c.eta1[1]))
                    / (c.k_p[0] + c.h1[0] * c.h1[0] / (4.0 * c.eta1[0]))
            }
            Param::Lambda => c.lambda[0],
            Param::KSigma => c.k_sigma[0],
            Param::Beta => c.beta[0],
            Param::GammaC1 => c.gamma_c1[0],
            Param::Dc1Max => c.dc1_max[0],
            Param::AfMax => c.theta1.theta_max[1],
            Param::FlMax => c.theta1.theta_max[2],
        }
    }

    /// Set the value in a configuration (see the variants).
    pub fn set(&self, c: &mut DiarcConfig<f64, 2>, v: f64) {
        let all = SVector::<f64, 2>::repeat(v);
        match self {
            Param::KR => {
                let f = v / self.get(c);
                c.k_p *= f;
                c.eta1 /= f;
            }
            Param::KPressure => {
                let f = v / self.get(c);
                c.k_q *= f;
                c.eta2 /= f;
            }
            Param::KRRatio => {
                let f = v / self.get(c);
                c.k_p[1] *= f;
                c.eta1[1] /= f;
            }
            Param::Lambda => c.lambda = all,
            Param::KSigma => c.k_sigma = all,
            Param::Beta => c.beta = all,
            Param::GammaC1 => c.gamma_c1 = all,
            Param::Dc1Max => c.dc1_max = all,
            Param::AfMax => {
                c.theta1.theta_max[1] = v;
                c.theta1.theta0[1] = DiarcConfig::<f64, 2>::paper().theta1.theta0[1].min(v);
            }
            Param::FlMax => {
                c.theta1.theta_max[2] = v;
                c.theta1.theta_min[2] = -v;
                c.theta1.theta0[2] = c.theta1.theta0[2].clamp(-v, v);
            }
        }
    }

    /// The default search set: every parameter.
    pub fn default_set() -> Vec<Param> {
        Param::ALL.to_vec()
    }
}

/// A parameter of the extension layer (`diarc::extended`) the tuner can
/// move when it tunes the extended controller
/// ([`TuneOptions::extension`]); every axis together, log-space.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ExtParam {
    /// k_i: integral gain of the reference shift while the reference
    /// moves, 1/s.
    IntegralGain,
    /// k_i_rest: the integral gain while the reference rests, 1/s.
    IntegralGainRest,
    /// shift_max: bound of the reference shift, m.
    ShiftMax,
    /// hold_band: the in-position band while the reference rests, m.
    HoldBand,
    /// hold_release: rate at which an in-position axis' shift relaxes, 1/s.
    HoldRelease,
    /// The speed below which the theta1 estimator holds, m/s.
    EstimationMinSpeed,
}

impl ExtParam {
    /// Every parameter.
    pub const ALL: [ExtParam; 6] = [
        ExtParam::IntegralGain,
        ExtParam::IntegralGainRest,
        ExtParam::ShiftMax,
        ExtParam::HoldBand,
        ExtParam::HoldRelease,
        ExtParam::EstimationMinSpeed,
    ];

    /// Command-line name.
    pub fn name(&self) -> &'static str {
        match self {
            ExtParam::IntegralGain => "k_i",
            ExtParam::IntegralGainRest => "k_i_rest",
            ExtParam::ShiftMax => "shift_max",
            ExtParam::HoldBand => "hold_band",
            ExtParam::HoldRelease => "hold_release",
            ExtParam::EstimationMinSpeed => "estimation_min_speed",
        }
    }

    /// Parse a command-line name.
    pub fn parse(s: &str) -> Option<ExtParam> {
        ExtParam::ALL.into_iter().find(|p| p.name() == s)
    }

    /// The range searched (values outside are clamped and penalised).
    pub fn bounds(&self) -> (f64, f64) {
        match self {
            ExtParam::IntegralGain => (0.01, 500.0),
            ExtParam::IntegralGainRest => (0.01, 1000.0),
            ExtParam::ShiftMax => (1e-4, 0.05),
            ExtParam::HoldBand => (1e-6, 1e-3),
            ExtParam::HoldRelease => (0.1, 1000.0),
            ExtParam::EstimationMinSpeed => (1e-4, 0.1),
        }
    }

    /// The value in an extension (axis 1).
    pub fn get(&self, e: &ExtendedConfig<f64, 2>) -> f64 {
        match self {
            ExtParam::IntegralGain => e.k_i[0],
            ExtParam::IntegralGainRest => e.k_i_rest[0],
            ExtParam::ShiftMax => e.shift_max[0],
            ExtParam::HoldBand => e.hold_band,
            ExtParam::HoldRelease => e.hold_release,
            ExtParam::EstimationMinSpeed => e.law.estimation_min_speed,
        }
    }

    /// Set the value in an extension (every axis).
    pub fn set(&self, e: &mut ExtendedConfig<f64, 2>, v: f64) {
        let all = SVector::<f64, 2>::repeat(v);
        match self {
            ExtParam::IntegralGain => e.k_i = all,
            ExtParam::IntegralGainRest => e.k_i_rest = all,
            ExtParam::ShiftMax => e.shift_max = all,
            ExtParam::HoldBand => e.hold_band = v,
            ExtParam::HoldRelease => e.hold_release = v,
            ExtParam::EstimationMinSpeed => e.law.estimation_min_speed = v,
        }
    }
}

/// Split parameter names into the gains' ([`Param`]) and the extension's
/// ([`ExtParam`]); the error names an unknown one and lists the known.
pub fn parse_params<S: AsRef<str>>(names: &[S]) -> Result<(Vec<Param>, Vec<ExtParam>), String> {
    let (mut params, mut ext) = (Vec::new(), Vec::new());
    for n in names {
        let n = n.as_ref().trim();
        if let Some(p) = Param::parse(n) {
            params.push(p);
        } else if let Some(p) = ExtParam::parse(n) {
            ext.push(p);
        } else {
            return Err(format!(
                "unknown parameter `{n}` (known: {}; with the extended controller: {})",
                Param::ALL.map(|p| p.name()).join(", "),
                ExtParam::ALL.map(|p| p.name()).join(", ")
            ));
        }
    }
    Ok((params, ext))
}

/// Weights of the objective (see the module documentation for the units).
#[derive(Copy, Clone, Debug, PartialEq, Serialize)]
pub struct Weights {
    /// Accuracy: mean of `L2[e1]`, `L2[e2]`, per mm.
    pub accuracy: f64,
    /// Synchronization: `L2[sigma]`, per mm.
    pub sync: f64,
    /// Valve activity: fraction of periods at a command limit.
    pub valve: f64,
    /// Air use, per g/s.
    pub air: f64,
    /// Peak error: max(max|e1|, max|e2|, max|sigma|), per mm.
    pub peak: f64,
    /// Valve activity: mean |u(k) - u(k-1)|, per V.
    pub du: f64,
    /// Limit cycles: time in a sustained oscillation of a tracking error,
    /// per s ([`crate::metrics::Metrics::limit_cycle_s`]).
    pub limit_cycle: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Self {
            accuracy: 1.0,
            sync: 1.0,
            valve: 5.0,
            air: 0.01,
            peak: 1.0,
            du: 0.0,
            limit_cycle: 1.0,
        }
    }
}

impl Weights {
    /// Parse `acc,sync,valve,air[,peak[,du[,cycle]]]` (missing trailing
    /// weights keep their defaults).
    pub fn parse(s: &str) -> Result<Weights, String> {
        let v: Vec<f64> = s
            .split(',')
            .map(|x| x.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| format!("--weights: {e} in `{s}`"))?;
        if !(4..=7).contains(&v.len()) {
            return Err(format!(
                "--weights wants acc,sync,valve,air[,peak[,du[,cycle]]] (4 to 7 numbers), got `{s}`"
            ));
        }
        if v.iter().any(|w| !(w.is_finite() && *w >= 0.0)) {
            return Err(format!("--weights must be finite and >= 0, got `{s}`"));
        }
        let d = Weights::default();
        Ok(Weights {
            accuracy: v[0],
            sync: v[1],
            valve: v[2],
            air: v[3],
            peak: v.get(4).copied().unwrap_or(d.peak),
            du: v.get(5).copied().unwrap_or(d.du),
            limit_cycle: v.get(6).copied().unwrap_or(d.limit_cycle),
        })
    }

    /// The weights as `acc,sync,valve,air,peak,du,cycle`.
    pub fn to_arg(&self) -> String {
        format!(
            "{},{},{},{},{},{},{}",
            self.accuracy, self.sync, self.valve, self.air, self.peak, self.du, self.limit_cycle
        )
    }

    /// The score of one run's metrics (None: diverged).
    pub fn score(&self, m: Option<&Metrics>) -> f64 {
        let Some(m) = m else {
            return DIVERGED_PENALTY;
        };
        let peak = m.max_e[0].max(m.max_e[1]).max(m.max_sigma);
        let j = self.accuracy * 0.5 * (m.l2_e[0] + m.l2_e[1])
            + self.sync * m.l2_sigma
            + self.valve * m.valve.at_limit_fraction
            + self.air * m.valve.air_g_per_s
            + self.peak * peak
            + self.du * m.valve.mean_abs_du
            + self.limit_cycle * m.limit_cycle_s;
        if j.is_finite() {
            j.min(DIVERGED_PENALTY)
        } else {
            DIVERGED_PENALTY
        }
    }
}

/// One rig of a tuning family: the rig and a measurement delay (whole
/// periods on every signal, added to the scenario's own).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct FamilyRig {
    /// The rig.
    pub config: RigConfig<f64, 2>,
    /// Measurement delay, periods.
    pub delay: usize,
}

impl FamilyRig {
    /// A rig without delay.
    pub fn new(config: RigConfig<f64, 2>) -> Self {
        Self { config, delay: 0 }
    }
}

/// How the objective combines the rigs it is taken over.
#[derive(Copy, Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Aggregate {
    /// The mean over the rigs.
    Mean,
    /// The worst rig.
    Worst,
    /// CVaR at level `alpha` in (0, 1]: the mean of the worst
    /// `ceil(alpha K)` of the K rigs (alpha = 1: the mean; small alpha:
    /// the worst rig).
    Cvar(f64),
}

impl Aggregate {
    /// Parse `mean`, `worst` or `cvar:ALPHA` (e.g. `cvar:0.25`).
    pub fn parse(s: &str) -> Result<Aggregate, String> {
        match s.trim() {
            "mean" => Ok(Aggregate::Mean),
            "worst" => Ok(Aggregate::Worst),
            t => {
                let alpha = t
                    .strip_prefix("cvar:")
                    .and_then(|a| a.parse::<f64>().ok())
                    .ok_or_else(|| {
                        format!("aggregate: want mean, worst or cvar:ALPHA, got `{s}`")
                    })?;
                if !(alpha > 0.0 && alpha <= 1.0) {
                    return Err(format!(
                        "aggregate: cvar alpha must be in (0, 1], got {alpha}"
                    ));
                }
                Ok(Aggregate::Cvar(alpha))
            }
        }
    }

    /// The text [`Aggregate::parse`] reads.
    pub fn to_arg(&self) -> String {
        match self {
            Aggregate::Mean => "mean".into(),
            Aggregate::Worst => "worst".into(),
            Aggregate::Cvar(a) => format!("cvar:{a}"),
        }
    }

    /// Combine per-rig objectives (empty: [`DIVERGED_PENALTY`]). One rig:
    /// its objective, whatever the aggregate.
    pub fn combine(&self, per_rig: &[f64]) -> f64 {
        if per_rig.is_empty() {
            return DIVERGED_PENALTY;
        }
        if per_rig.len() == 1 {
            return per_rig[0];
        }
        let mut v = per_rig.to_vec();
        v.sort_by(|a, b| b.total_cmp(a));
        let k = match self {
            Aggregate::Mean => v.len(),
            Aggregate::Worst => 1,
            Aggregate::Cvar(a) => ((a * v.len() as f64).ceil() as usize).clamp(1, v.len()),
        };
        v[..k].iter().sum::<f64>() / k as f64
    }
}

/// What to tune, on what, how hard.
#[derive(Clone, Debug, PartialEq)]
pub struct TuneOptions {
    /// The rig preset (also its label in the report).
    pub rig: RigPreset,
    /// A user-defined rig instead of the preset.
    pub rig_config: Option<RigConfig<f64, 2>>,
    /// The name of that rig (its file), in the report and the command.
    pub rig_name: Option<String>,
    /// More rigs the objective is taken over, besides the rig (e.g. draws
    /// from a family around it); empty: the rig alone.
    pub family: Vec<FamilyRig>,
    /// Names of the family's rigs (files) for the report and the command;
    /// empty: the family is described by `family_label`.
    pub family_names: Vec<String>,
    /// What the family is (e.g. its distribution and seed), for the report.
    pub family_label: Option<String>,
    /// The family came from `RigFamily::paper()` around the rig: (draws,
    /// seed) (for the report's command).
    pub family_draws: Option<(usize, u64)>,
    /// How the per-rig objectives combine (default: the mean).
    pub aggregate: Aggregate,
    /// The scenarios of every evaluation.
    pub scenarios: Vec<Scenario>,
    /// The sensor-noise seeds of every evaluation (each scenario runs once
    /// per seed).
    pub noise_seeds: Vec<u64>,
    /// The objective.
    pub weights: Weights,
    /// Seed of the initial simplex.
    pub seed: u64,
    /// Nelder-Mead iterations (each costs 1-2 evaluations, a shrink n).
    pub iterations: u64,
    /// The gains searched.
    pub params: Vec<Param>,
    /// The configuration the search starts from; every gain not in
    /// `params` keeps its value.
    pub start: DiarcConfig<f64, 2>,
    /// Tune the extended controller (`diarc::extended`) instead of the
    /// plain law: this extension layer around the candidate gains (its
    /// `inner` is replaced by them); None: the DIARC law.
    pub extension: Option<ExtendedConfig<f64, 2>>,
    /// The extension's parameters searched (with `extension` only).
    pub extension_params: Vec<ExtParam>,
    /// Size of the initial simplex, log-space (natural log).
    pub spread: f64,
    /// Controller sample period, s.
    pub ts: f64,
    /// Settling window of the metrics, s.
    pub settle: f64,
    /// Print progress on stderr.
    pub progress: bool,
}

impl TuneOptions {
    /// Defaults for a rig preset: sine-0.25, sine-0.5 and multisine, noise
    /// seed 1, [`Weights::default`], seed 1, 80 iterations,
    /// [`Param::default_set`], starting from [`start_for_valve`] at the
    /// rig's slowest valve, spread 0.5, Ts 1 ms.
    pub fn new(rig: RigPreset) -> Self {
        let rig_cfg = rig.config(1e-3);
        Self {
            rig,
            rig_config: None,
            rig_name: None,
            family: Vec::new(),
            family_names: Vec::new(),
            family_label: None,
            family_draws: None,
            aggregate: Aggregate::Mean,
            scenarios: ["sine-0.25", "sine-0.5", "multisine"]
                .iter()
                .filter_map(|n| Scenario::preset(n))
                .collect(),
            noise_seeds: vec![1],
            weights: Weights::default(),
            seed: 1,
            iterations: 80,
            params: Param::default_set(),
            start: start_for_valve(slowest_valve_hz(&rig_cfg)),
            extension: None,
            extension_params: Vec::new(),
            spread: 0.5,
            ts: 1e-3,
            settle: crate::metrics::SETTLE,
            progress: false,
        }
    }

    /// Defaults for a user-defined two-axis rig named `name` (a rig file's
    /// path): those of [`TuneOptions::new`], starting from
    /// [`start_for_valve`] at this rig's slowest valve.
    pub fn for_rig(rig: RigConfig<f64, 2>, name: &str) -> Self {
        let mut o = Self::new(RigPreset::PaperLike);
        o.start = start_for_valve(slowest_valve_hz(&rig));
        o.rig_config = Some(rig);
        o.rig_name = Some(name.into());
        o
    }

    /// The rig's name: a user-defined rig's, else the preset's label.
    pub fn rig_label(&self) -> &str {
        match (&self.rig_config, &self.rig_name) {
            (Some(_), Some(n)) => n,
            _ => self.rig.label(),
        }
    }

    fn rig_config(&self) -> RigConfig<f64, 2> {
        self.rig_config.unwrap_or_else(|| self.rig.config(self.ts))
    }

    /// Every rig of the objective at `ts`, validated: the rig, then the
    /// family. Errors name the rig.
    fn rigs(&self) -> Result<Vec<FamilyRig>, String> {
        let mut rigs = vec![FamilyRig::new(self.rig_config())];
        rigs.extend(self.family.iter().copied());
        for (i, r) in rigs.iter_mut().enumerate() {
            r.config.ts = self.ts;
            if r.delay > crate::scenario::MAX_DELAY {
                return Err(format!(
                    "rig {i} of the objective: delay at most {} periods, got {}",
                    crate::scenario::MAX_DELAY,
                    r.delay
                ));
            }
            r.config.validate().map_err(|e| {
                if i == 0 {
                    format!("invalid rig: {e}")
                } else {
                    format!("invalid rig {} of the family: {e}", i - 1)
                }
            })?;
        }
        Ok(rigs)
    }
}

/// The slowest valve of a rig, Hz.
pub fn slowest_valve_hz(rig: &RigConfig<f64, 2>) -> f64 {
    rig.axes
        .iter()
        .map(|a| a.valve_frequency)
        .fold(f64::INFINITY, f64::min)
}

/// The default starting point for a valve of natural frequency
/// `valve_hz`, from `paper()` (found by hand on paper_like(); the reasons):
///
/// * the pressure-loop gain K_q + h2^2/(4 eta2) from 4400 1/s down to a
///   quarter of the valve's bandwidth 2 pi f (236 1/s at 150 Hz): the
///   paper's gain is far above what the valve can follow, so the law runs
///   bang-bang (docs/model.md §7); above about half the bandwidth the pressure loop
///   (spool lag + one period of delay) limit-cycles;
/// * the Coulomb-friction estimate A_f capped at 5 N ([`Param::AfMax`]):
///   the compensation A_f S_f(xd) of the noisy measured velocity drives a
///   limit cycle at every velocity reversal once the pressure loop is slow
///   enough to follow it;
/// * the friction goes to the fast compensation instead: dc1M 10 -> 120 N,
///   gamma_c1 150 -> 15000 (an integral of r that flips within ~0.1 s at a
///   reversal);
/// * the offset estimate `theta1[2]` bounded to +-1 N ([`Param::FlMax`]):
///   otherwise it takes the friction the capped A_f leaves as an offset;
/// * K_r 655 -> 715 N s/m (axis 2 x1.17), Lambda 100 -> 166 1/s.
pub fn start_for_valve(valve_hz: f64) -> DiarcConfig<f64, 2> {
    let mut c = DiarcConfig::<f64, 2>::paper();
    Param::KPressure.set(&mut c, 2.0 * std::f64::consts::PI * valve_hz / 4.0);
    Param::KR.set(&mut c, 715.0);
    Param::KRRatio.set(&mut c, 1.17);
    Param::Lambda.set(&mut c, 166.0);
    Param::AfMax.set(&mut c, 5.0);
    Param::FlMax.set(&mut c, 1.0);
    Param::Dc1Max.set(&mut c, 120.0);
    Param::GammaC1.set(&mut c, 15000.0);
    c
}

/// One closed-loop run of a tuner evaluation, self-contained and
/// serializable (what an [`Evaluator`] gets).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TuneRun {
    /// The rig's index in the objective (0: the options' rig, i: the
    /// family's rig i - 1).
    pub rig_index: usize,
    /// The rig's name in the run.
    pub rig_label: String,
    /// The rig.
    pub rig: RigConfig<f64, 2>,
    /// The scenario, the rig's measurement delay included.
    pub scenario: Scenario,
    /// The candidate configuration (the gains).
    pub controller: DiarcConfig<f64, 2>,
    /// The candidate's extension layer (its `inner` is `controller`);
    /// None: the DIARC law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extension: Option<ExtendedConfig<f64, 2>>,
    /// Controller sample period, s.
    pub ts: f64,
    /// Sensor-noise seed.
    pub seed: u64,
    /// Settling window of the metrics, s.
    pub settle: f64,
}

/// What one [`TuneRun`] gave.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TuneRunResult {
    /// How it ended.
    pub outcome: Outcome,
    /// The metrics (None: diverged).
    pub metrics: Option<Metrics>,
}

impl TuneRun {
    /// The run's options for [`runner::run`].
    pub fn options(&self) -> RunOptions {
        RunOptions {
            scenario: self.scenario.clone(),
            controller: match self.extension {
                Some(e) => ControllerSpec::Two(
                    Box::new(ControllerConfig::Extended(Box::new(ExtendedConfig {
                        inner: self.controller,
                        ..e
                    }))),
                    "extended (candidate)".into(),
                ),
                None => ControllerSpec::Two(
                    Box::new(ControllerConfig::Diarc(self.controller)),
                    "diarc (candidate)".into(),
                ),
            },
            rig: RigSpec::Two(Box::new(self.rig), self.rig_label.clone()),
            axes: 2,
            guard: Default::default(),
            ts: self.ts,
            seed: self.seed,
            settle: self.settle,
            record: false,
        }
    }

    /// Run it (the tuner's default path does exactly this).
    pub fn run(&self) -> TuneRunResult {
        let r = runner::run(&self.options());
        TuneRunResult {
            outcome: r.outcome,
            metrics: r.metrics,
        }
    }
}

/// One run of the best configuration.
#[derive(Clone, Debug, Serialize)]
pub struct RunScore {
    /// The rig: 0 the options' rig, i the family's rig i - 1.
    pub rig: usize,
    /// Scenario name.
    pub scenario: String,
    /// Sensor-noise seed.
    pub noise_seed: u64,
    /// How it ended.
    pub outcome: Outcome,
    /// The metrics (None: diverged).
    pub metrics: Option<Metrics>,
    /// Its score.
    pub score: f64,
}

/// What the tuner found.
#[derive(Clone, Debug)]
pub struct TuneReport {
    /// The best configuration (validated).
    pub config: DiarcConfig<f64, 2>,
    /// With [`TuneOptions::extension`]: the best extension (its `inner`
    /// is `config`; validated).
    pub extension: Option<ExtendedConfig<f64, 2>>,
    /// The tuned gains (axis 1 for K_p).
    pub gains: Vec<(Param, f64)>,
    /// The tuned extension parameters (axis 1).
    pub extension_gains: Vec<(ExtParam, f64)>,
    /// Its objective (the aggregate over the rigs of the mean score).
    pub objective: f64,
    /// The mean score on each rig (0: the options' rig, then the family).
    pub per_rig: Vec<f64>,
    /// The objective of the start configuration.
    pub start_objective: f64,
    /// The runs of the best configuration.
    pub runs: Vec<RunScore>,
    /// Closed-loop evaluations (each = every scenario x noise seed).
    pub evaluations: usize,
    /// Nelder-Mead iterations made.
    pub iterations: u64,
    /// Seed of the initial simplex.
    pub seed: u64,
    /// Best objective after each iteration.
    pub history: Vec<f64>,
    /// Why the search stopped.
    pub termination: String,
    /// Wall time, s.
    pub wall_s: f64,
    /// The options (for the report).
    pub options: TuneOptions,
}

/// A point of the search: the gains and, for the extended controller,
/// the extension (its `inner` is `gains`).
#[derive(Copy, Clone, Debug, PartialEq)]
struct Candidate {
    gains: DiarcConfig<f64, 2>,
    extension: Option<ExtendedConfig<f64, 2>>,
}

/// The search space: log-values of the parameters around a base
/// candidate (the gains' parameters, then the extension's).
struct Space {
    params: Vec<Param>,
    extension_params: Vec<ExtParam>,
    base: Candidate,
}

/// A log-space coordinate clamped into `bounds` and its penalty.
fn clamp_log(xi: f64, (lo, hi): (f64, f64)) -> (f64, f64) {
    let (llo, lhi) = (lo.ln(), hi.ln());
    let xi = if xi.is_finite() { xi } else { llo };
    let clamped = xi.clamp(llo, lhi);
    (clamped.exp(), BOUND_PENALTY * (xi - clamped).abs())
}

impl Candidate {
    /// The gains' and the extension's checks; the error names the field.
    fn validate(&self) -> Result<(), String> {
        self.gains.validate().map_err(|e| e.to_string())?;
        match &self.extension {
            Some(e) => e.validate().map_err(|e| format!("extension: {e}")),
            None => Ok(()),
        }
    }

    fn with_ts(&self, ts: f64) -> Candidate {
        let gains = self.gains.with_ts(ts);
        Candidate {
            gains,
            extension: self.extension.map(|e| ExtendedConfig { inner: gains, ..e }),
        }
    }
}

impl Space {
    fn x0(&self) -> Vec<f64> {
        let mut x: Vec<f64> = self
            .params
            .iter()
            .map(|p| p.get(&self.base.gains).ln())
            .collect();
        if let Some(e) = &self.base.extension {
            x.extend(self.extension_params.iter().map(|p| p.get(e).ln()));
        }
        x
    }

    /// The candidate of a point and the out-of-bounds penalty.
    fn config(&self, x: &[f64]) -> (Candidate, f64) {
        let mut c = self.base;
        let mut penalty = 0.0;
        for (p, &xi) in self.params.iter().zip(x) {
            let (v, pen) = clamp_log(xi, p.bounds());
            penalty += pen;
            p.set(&mut c.gains, v);
        }
        if let Some(e) = c.extension.as_mut() {
            for (p, &xi) in self
                .extension_params
                .iter()
                .zip(x.iter().skip(self.params.len()))
            {
                let (v, pen) = clamp_log(xi, p.bounds());
                penalty += pen;
                p.set(e, v);
            }
            e.inner = c.gains;
        }
        (c, penalty)
    }
}

struct Objective<'a> {
    opts: &'a TuneOptions,
    space: &'a Space,
    rigs: Vec<FamilyRig>,
    evals: Arc<AtomicUsize>,
    hooks: Hooks,
    /// The first error of [`Hooks::evaluate`] (the search stops on it).
    failure: Arc<Mutex<Option<String>>>,
}

impl Objective<'_> {
    /// The runs of one evaluation of `cfg`, rig by rig.
    fn jobs(&self, cfg: &Candidate) -> Vec<TuneRun> {
        let mut jobs = Vec::new();
        for (i, rig) in self.rigs.iter().enumerate() {
            let label = if i == 0 {
                self.opts.rig_label().to_string()
            } else {
                format!("family rig {}", i - 1)
            };
            for s in &self.opts.scenarios {
                let mut scenario = s.clone();
                let d = &mut scenario.delay;
                for v in [
                    &mut d.position,
                    &mut d.velocity,
                    &mut d.pressure,
                    &mut d.supply,
                ] {
                    *v = (*v + rig.delay).min(crate::scenario::MAX_DELAY);
                }
                for &seed in &self.opts.noise_seeds {
                    jobs.push(TuneRun {
                        rig_index: i,
                        rig_label: label.clone(),
                        rig: rig.config,
                        scenario: scenario.clone(),
                        controller: cfg.gains,
                        extension: cfg.extension,
                        ts: self.opts.ts,
                        seed,
                        settle: self.opts.settle,
                    });
                }
            }
        }
        jobs
    }

    /// Whether the search must stop: cancelled, or the evaluator failed.
    fn stopped(&self) -> bool {
        self.hooks.cancelled() || self.failure.lock().map_or(true, |f| f.is_some())
    }

    fn runs(&self, cfg: &Candidate) -> Vec<RunScore> {
        let jobs = self.jobs(cfg);
        let w = self.opts.weights;
        let score = |j: &TuneRun, r: TuneRunResult| RunScore {
            rig: j.rig_index,
            scenario: j.scenario.name.clone(),
            noise_seed: j.seed,
            score: w.score(r.metrics.as_ref()),
            outcome: r.outcome,
            metrics: r.metrics,
        };
        if self.stopped() {
            return Vec::new();
        }
        if let Some(evaluate) = &self.hooks.evaluate {
            let results = evaluate(&jobs).and_then(|r| {
                if r.len() == jobs.len() {
                    Ok(r)
                } else {
                    Err(format!(
                        "evaluate: {} results for {} runs",
                        r.len(),
                        jobs.len()
                    ))
                }
            });
            return match results {
                Ok(r) => jobs.iter().zip(r).map(|(j, r)| score(j, r)).collect(),
                Err(e) => {
                    if let Ok(mut f) = self.failure.lock() {
                        f.get_or_insert(e);
                    }
                    Vec::new()
                }
            };
        }
        // Once cancelled, the runs not yet started are skipped (the result
        // is then incomplete and thrown away).
        jobs.par_iter()
            .filter(|_| !self.hooks.cancelled())
            .map(|j| score(j, j.run()))
            .collect()
    }

    /// The evaluator's error, if it failed.
    fn failure(&self) -> Option<String> {
        self.failure.lock().ok().and_then(|f| f.clone())
    }

    /// The mean score of each rig's runs (runs come rig by rig).
    fn per_rig(&self, runs: &[RunScore]) -> Vec<f64> {
        per_rig_means(runs, self.rigs.len())
    }

    /// The objective of a set of runs: the aggregate of the per-rig means.
    fn combine(&self, runs: &[RunScore]) -> f64 {
        if runs.is_empty() {
            return DIVERGED_PENALTY;
        }
        self.opts.aggregate.combine(&self.per_rig(runs))
    }

    fn evaluate(&self, x: &[f64]) -> f64 {
        let (cfg, penalty) = self.space.config(x);
        self.evals.fetch_add(1, Ordering::SeqCst);
        if cfg.validate().is_err() {
            return DIVERGED_PENALTY + penalty;
        }
        self.combine(&self.runs(&cfg)) + penalty
    }
}

impl CostFunction for Objective<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, x: &Self::Param) -> Result<f64, argmin::core::Error> {
        // Once cancelled, evaluations skip their runs (and score
        // DIVERGED_PENALTY) until the observer ends the search after the
        // iteration (an error here would panic in the solver's init).
        Ok(self.evaluate(x))
    }
}

/// Progress on stderr and the best-objective history.
struct Progress {
    enabled: bool,
    total: u64,
    evals: Arc<AtomicUsize>,
    history: Arc<Mutex<Vec<f64>>>,
    started: std::time::Instant,
    hooks: Hooks,
    failure: Arc<Mutex<Option<String>>>,
}

type NmState = IterState<Vec<f64>, (), (), (), (), f64>;

impl Observe<NmState> for Progress {
    fn observe_iter(&mut self, state: &NmState, _kv: &KV) -> Result<(), argmin::core::Error> {
        let best = state.get_best_cost();
        let mut done = 0;
        if let Ok(mut h) = self.history.lock() {
            h.push(best);
            done = h.len();
        }
        if self.hooks.cancelled() {
            return Err(argmin::core::Error::msg(CANCELLED));
        }
        if let Some(e) = self.failure.lock().ok().and_then(|f| f.clone()) {
            return Err(argmin::core::Error::msg(e));
        }
        self.hooks.report(done, self.total as usize);
        if self.enabled {
            eprintln!(
                "tune: iteration {:>3}/{} best objective {:.5} ({} evaluations, {:.1} s)",
                state.get_iter(),
                self.total,
                best,
                self.evals.load(Ordering::SeqCst),
                self.started.elapsed().as_secs_f64()
            );
        }
        Ok(())
    }
}

/// The initial simplex: n + 1 points in log-space drawn from `seed`.
fn simplex(x0: &[f64], spread: f64, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut uniform = move || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    let n = x0.len();
    let mut pts = vec![x0.to_vec()];
    for j in 0..n {
        let mut p = x0.to_vec();
        for (i, v) in p.iter_mut().enumerate() {
            let u = 2.0 * uniform() - 1.0;
            if i == j {
                let sign = if u < 0.0 { -1.0 } else { 1.0 };
                *v += sign * spread * (0.5 + 0.5 * u.abs());
            } else {
                *v += 0.25 * spread * u;
            }
        }
        pts.push(p);
    }
    pts
}

/// The objective of one configuration under `opts` (its scenarios, noise
/// seeds, weights, rig, Ts, settling window; the search options are not
/// used): the mean score and every run. This is the number [`tune`]
/// minimises, e.g. to compare a shipped configuration with a rerun.
/// With [`TuneOptions::extension`] the gains run inside that extension.
pub fn evaluate(
    opts: &TuneOptions,
    cfg: &DiarcConfig<f64, 2>,
) -> Result<(f64, Vec<RunScore>), String> {
    let cfg = Candidate {
        gains: *cfg,
        extension: opts.extension,
    }
    .with_ts(opts.ts);
    cfg.validate()
        .map_err(|e| format!("invalid configuration: {e}"))?;
    let rigs = opts.rigs()?;
    let space = Space {
        params: Vec::new(),
        extension_params: Vec::new(),
        base: cfg,
    };
    let objective = Objective {
        opts,
        space: &space,
        rigs,
        evals: Arc::new(AtomicUsize::new(0)),
        hooks: Hooks::default(),
        failure: Arc::default(),
    };
    let runs = objective.runs(&cfg);
    Ok((objective.combine(&runs), runs))
}

/// The mean score on each of `rigs` rigs (0: the options' rig, then the
/// family; rigs without a run are left out).
pub fn per_rig_means(runs: &[RunScore], rigs: usize) -> Vec<f64> {
    (0..rigs)
        .filter_map(|i| {
            let mine: Vec<f64> = runs
                .iter()
                .filter(|r| r.rig == i)
                .map(|r| r.score)
                .collect();
            if mine.is_empty() {
                None
            } else {
                Some(mine.iter().sum::<f64>() / mine.len() as f64)
            }
        })
        .collect()
}

/// Tune the gains (see the module documentation). Errors name a bad option.
pub fn tune(opts: &TuneOptions) -> Result<TuneReport, String> {
    tune_with(opts, &Hooks::default())
}

/// [`tune`] with [`Hooks`]: progress (iterations done, `opts.iterations`)
/// after every Nelder-Mead iteration; `hooks.cancel` stops the search
/// between closed-loop runs with the error [`CANCELLED`].
pub fn tune_with(opts: &TuneOptions, hooks: &Hooks) -> Result<TuneReport, String> {
    if opts.scenarios.is_empty() {
        return Err("no scenarios to tune on".into());
    }
    if opts.noise_seeds.is_empty() {
        return Err("no noise seeds".into());
    }
    if opts.params.is_empty() && (opts.extension.is_none() || opts.extension_params.is_empty()) {
        return Err("no parameters to tune".into());
    }
    if !(opts.spread.is_finite() && opts.spread > 0.0) {
        return Err(format!("spread must be > 0, got {}", opts.spread));
    }
    if !(opts.ts > 0.0 && opts.ts <= 0.01) {
        return Err(format!("ts must be in (0, 0.01] s, got {}", opts.ts));
    }
    if opts.extension.is_none() && !opts.extension_params.is_empty() {
        return Err(format!(
            "extension parameters ({}) need the extended controller (an extension to tune)",
            opts.extension_params
                .iter()
                .map(|p| p.name())
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    let start = Candidate {
        gains: opts.start,
        extension: opts.extension,
    }
    .with_ts(opts.ts);
    start
        .validate()
        .map_err(|e| format!("invalid start configuration: {e}"))?;
    let rigs = opts.rigs()?;
    let started = std::time::Instant::now();
    let space = Space {
        params: opts.params.clone(),
        extension_params: if opts.extension.is_some() {
            opts.extension_params.clone()
        } else {
            Vec::new()
        },
        base: start,
    };
    let evals = Arc::new(AtomicUsize::new(0));
    let history = Arc::new(Mutex::new(Vec::new()));
    let failure: Arc<Mutex<Option<String>>> = Arc::default();
    let objective = Objective {
        opts,
        space: &space,
        rigs: rigs.clone(),
        evals: evals.clone(),
        hooks: hooks.clone(),
        failure: failure.clone(),
    };
    let start_runs = objective.runs(&start);
    if hooks.cancelled() {
        return Err(CANCELLED.into());
    }
    if let Some(e) = objective.failure() {
        return Err(e);
    }
    let start_objective = objective.combine(&start_runs);
    hooks.report(0, opts.iterations as usize);
    if opts.progress {
        eprintln!(
            "tune: rig {} (+{} family rigs, {}), {} scenario(s) x {} noise seed(s), {} parameters, seed {}; start objective {:.5}",
            opts.rig_label(),
            opts.family.len(),
            opts.aggregate.to_arg(),
            opts.scenarios.len(),
            opts.noise_seeds.len(),
            space.params.len() + space.extension_params.len(),
            opts.seed,
            start_objective
        );
    }
    let x0 = space.x0();
    let solver = NelderMead::<Vec<f64>, f64>::new(simplex(&x0, opts.spread, opts.seed))
        .with_sd_tolerance(1e-6)
        .map_err(|e| e.to_string())?;
    let progress = Progress {
        enabled: opts.progress,
        total: opts.iterations,
        evals: evals.clone(),
        history: history.clone(),
        started,
        hooks: hooks.clone(),
        failure: failure.clone(),
    };
    let result = Executor::new(objective, solver)
        .configure(|s| s.max_iters(opts.iterations))
        .add_observer(progress, ObserverMode::Always)
        .run()
        .map_err(|e| {
            if hooks.cancelled() {
                CANCELLED.to_string()
            } else if let Some(f) = failure.lock().ok().and_then(|f| f.clone()) {
                f
            } else {
                format!("optimizer failed: {e}")
            }
        })?;
    let state = result.state();
    let termination = state
        .get_termination_reason()
        .map(|r| r.to_string())
        .unwrap_or_else(|| "-".into());
    let iterations = state.get_iter();
    let best_x = state.get_best_param().cloned().unwrap_or(x0);
    let (mut config, _) = space.config(&best_x);
    // The start wins if the search found nothing better.
    let objective = Objective {
        opts,
        space: &space,
        rigs,
        evals: evals.clone(),
        hooks: hooks.clone(),
        failure: failure.clone(),
    };
    let mut runs = objective.runs(&config);
    if hooks.cancelled() {
        return Err(CANCELLED.into());
    }
    if let Some(e) = objective.failure() {
        return Err(e);
    }
    let per_rig = objective.per_rig(&runs);
    let mut best = objective.combine(&runs);
    let mut per_rig = per_rig;
    if start_objective <= best {
        config = start;
        per_rig = objective.per_rig(&start_runs);
        runs = start_runs;
        best = start_objective;
    }
    config
        .validate()
        .map_err(|e| format!("tuned configuration invalid: {e}"))?;
    let gains = opts
        .params
        .iter()
        .map(|p| (*p, p.get(&config.gains)))
        .collect();
    let extension_gains = match &config.extension {
        Some(e) => space
            .extension_params
            .iter()
            .map(|p| (*p, p.get(e)))
            .collect(),
        None => Vec::new(),
    };
    let history = history.lock().map(|h| h.clone()).unwrap_or_default();
    Ok(TuneReport {
        config: config.gains,
        extension: config.extension,
        gains,
        extension_gains,
        objective: best,
        start_objective,
        per_rig,
        runs,
        evaluations: evals.load(Ordering::SeqCst),
        iterations,
        seed: opts.seed,
        history,
        termination,
        wall_s: started.elapsed().as_secs_f64(),
        options: opts.clone(),
    })
}

impl TuneReport {
    /// The tuned controller: the DIARC gains, or the extended controller
    /// around them.
    pub fn controller(&self) -> ControllerConfig<2> {
        match self.extension {
            Some(e) => ControllerConfig::Extended(Box::new(ExtendedConfig {
                inner: self.config,
                ..e
            })),
            None => ControllerConfig::Diarc(self.config),
        }
    }

    /// The tuned configuration as Rust code: the body of a
    /// `DiarcConfig<T, N>` constructor built from `paper()` (every value
    /// printed to round-trip exactly in f64).
    pub fn rust_code(&self, fn_name: &str, doc: &str) -> String {
        let c = &self.config;
        let p = DiarcConfig::<f64, 2>::paper();
        let mut out = String::new();
        for line in doc.lines() {
            let _ = writeln!(out, "    /// {line}");
        }
        let _ = writeln!(out, "    pub fn {fn_name}() -> Self {{");
        let _ = writeln!(
            out,
            "        let v = |x: f64| SVector::<T, N>::repeat(c(x));"
        );
        let _ = writeln!(out, "        let mut cfg = Self::paper();");
        let field = |out: &mut String, name: &str, a: &SVector<f64, 2>, b: &SVector<f64, 2>| {
            if a == b {
                return;
            }
            if a[0] == a[1] {
                let _ = writeln!(out, "        cfg.{name} = v({:?});", a[0]);
            } else {
                let _ = writeln!(
                    out,
                    "        cfg.{name} = SVector::from_fn(|i, _| c(if i % 2 == 0 {{ {:?} }} else {{ {:?} }}));",
                    a[0], a[1]
                );
            }
        };
        field(&mut out, "beta", &c.beta, &p.beta);
        field(&mut out, "lambda", &c.lambda, &p.lambda);
        field(&mut out, "k_sigma", &c.k_sigma, &p.k_sigma);
        field(&mut out, "k_p", &c.k_p, &p.k_p);
        field(&mut out, "k_q", &c.k_q, &p.k_q);
        field(&mut out, "h1", &c.h1, &p.h1);
        field(&mut out, "eta1", &c.eta1, &p.eta1);
        field(&mut out, "h2", &c.h2, &p.h2);
        field(&mut out, "eta2", &c.eta2, &p.eta2);
        field(&mut out, "gamma_c1", &c.gamma_c1, &p.gamma_c1);
        field(&mut out, "dc1_max", &c.dc1_max, &p.dc1_max);
        field(&mut out, "gamma_c2", &c.gamma_c2, &p.gamma_c2);
        field(&mut out, "dc2_max", &c.dc2_max, &p.dc2_max);
        for (name, a, b) in [
            ("theta_min", &c.theta1.theta_min, &p.theta1.theta_min),
            ("theta_max", &c.theta1.theta_max, &p.theta1.theta_max),
            ("theta0", &c.theta1.theta0, &p.theta1.theta0),
        ] {
            for i in 0..3 {
                if a[i] != b[i] {
                    let _ = writeln!(out, "        cfg.theta1.{name}[{i}] = c({:?});", a[i]);
                }
            }
        }
        let _ = writeln!(out, "        cfg");
        let _ = writeln!(out, "    }}");
        out
    }

    /// The `pneu tune` command that reproduces this report (for preset rigs
    /// and the default start).
    pub fn command(&self) -> String {
        let o = &self.options;
        let mut s = match (&o.rig_config, &o.rig_name) {
            (Some(_), Some(n)) => format!("pneu tune --rig-file {n}"),
            _ => format!("pneu tune --rig {}", o.rig.label()),
        };
        for sc in &o.scenarios {
            let _ = write!(s, " --scenario {}", sc.name);
        }
        for n in &o.noise_seeds {
            let _ = write!(s, " --noise-seed {n}");
        }
        let _ = write!(
            s,
            " --seed {} --iterations {} --weights {} --params {} --spread {}",
            o.seed,
            o.iterations,
            o.weights.to_arg(),
            o.params
                .iter()
                .map(|p| p.name())
                .chain(o.extension_params.iter().map(|p| p.name()))
                .collect::<Vec<_>>()
                .join(","),
            o.spread
        );
        if o.extension.is_some() {
            s.push_str(" --extended");
        }
        if o.ts != 1e-3 {
            let _ = write!(s, " --ts {}", o.ts);
        }
        if o.settle != crate::metrics::SETTLE {
            let _ = write!(s, " --settle {}", o.settle);
        }
        for f in &o.family_names {
            let _ = write!(s, " --family-rig {f}");
        }
        if let Some((k, seed)) = o.family_draws {
            let _ = write!(s, " --family-draws {k} --family-seed {seed}");
        }
        if o.aggregate != Aggregate::Mean {
            let _ = write!(s, " --aggregate {}", o.aggregate.to_arg());
        }
        s
    }

    /// The family's description: its label, or its rig files, or `none`.
    pub fn family_description(&self) -> String {
        let o = &self.options;
        if let Some(l) = &o.family_label {
            return l.clone();
        }
        if !o.family_names.is_empty() {
            return o.family_names.join(", ");
        }
        if o.family.is_empty() {
            "none".into()
        } else {
            format!("{} rigs", o.family.len())
        }
    }

    /// A text report: the objective, the gains, the runs.
    pub fn render(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "best objective {:.6} (start {:.6}); {} evaluations, {} iterations ({}), seed {}, {:.1} s",
            self.objective,
            self.start_objective,
            self.evaluations,
            self.iterations,
            self.termination,
            self.seed,
            self.wall_s
        );
        if !self.options.family.is_empty() {
            let _ = writeln!(
                out,
                "rigs: {} and a family of {} ({}); objective = {} of the per-rig means",
                self.options.rig_label(),
                self.options.family.len(),
                self.family_description(),
                self.options.aggregate.to_arg()
            );
            for (i, v) in self.per_rig.iter().enumerate() {
                let name = if i == 0 {
                    self.options.rig_label().to_string()
                } else {
                    format!("family rig {}", i - 1)
                };
                let _ = writeln!(out, "  {name:<24} {v:.5}");
            }
        }
        let _ = writeln!(out, "gains:");
        for (p, v) in &self.gains {
            let _ = writeln!(out, "  {:<9} {:.6}", p.name(), v);
        }
        if self.extension.is_some() {
            let _ = writeln!(out, "extension (the extended controller, diarc::extended):");
            for (p, v) in &self.extension_gains {
                let _ = writeln!(out, "  {:<20} {:.6}", p.name(), v);
            }
        }
        let _ = writeln!(
            out,
            "{:>3} {:<12} {:>4} {:>11} {:>11} {:>8} {:>8} {:>7} {:>7} {:>7} {:>6} {:>8}",
            "rig",
            "scenario",
            "seed",
            "L2[e1/e2]",
            "max|e1/e2|",
            "L2[sig]",
            "max|sig|",
            "limit%",
            "|du|V",
            "air g/s",
            "cycle",
            "score"
        );
        for r in &self.runs {
            match &r.metrics {
                Some(m) => {
                    let _ = writeln!(
                        out,
                        "{:>3} {:<12} {:>4} {:>11} {:>11} {:>8.2} {:>8.2} {:>7.1} {:>7.3} {:>7.3} {:>6.2} {:>8.4}",
                        r.rig,
                        r.scenario,
                        r.noise_seed,
                        format!("{:.2}/{:.2}", m.l2_e[0], m.l2_e[1]),
                        format!("{:.2}/{:.2}", m.max_e[0], m.max_e[1]),
                        m.l2_sigma,
                        m.max_sigma,
                        m.valve.at_limit_fraction * 100.0,
                        m.valve.mean_abs_du,
                        m.valve.air_g_per_s,
                        m.limit_cycle_s,
                        r.score
                    );
                }
                None => {
                    let _ = writeln!(
                        out,
                        "{:>3} {:<12} {:>4} {}",
                        r.rig,
                        r.scenario,
                        r.noise_seed,
                        r.outcome.describe()
                    );
                }
            }
        }
        out
    }

    /// The report as JSON (schema `pneu.tune/1`).
    pub fn json(&self) -> serde_json::Value {
        let gains: serde_json::Map<String, serde_json::Value> = self
            .gains
            .iter()
            .map(|(p, v)| (p.name().to_string(), serde_json::json!(v)))
            .collect();
        let extension: Option<serde_json::Map<String, serde_json::Value>> =
            self.extension.map(|_| {
                self.extension_gains
                    .iter()
                    .map(|(p, v)| (p.name().to_string(), serde_json::json!(v)))
                    .collect()
            });
        serde_json::json!({
            "schema": "pneu.tune/1",
            "rig": self.options.rig_label(),
            "seed": self.seed,
            "iterations": self.iterations,
            "evaluations": self.evaluations,
            "objective": self.objective,
            "start_objective": self.start_objective,
            "termination": self.termination,
            "wall_s": self.wall_s,
            "weights": self.options.weights,
            "aggregate": self.options.aggregate.to_arg(),
            "family": self.family_description(),
            "family_size": self.options.family.len(),
            "per_rig_objective": self.per_rig,
            "gains": gains,
            "extension_gains": extension,
            "history": self.history,
            "runs": self.runs,
            "command": self.command(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aggregates_combine_per_rig_objectives() {
        let v = [1.0, 4.0, 2.0, 3.0];
        assert_eq!(Aggregate::Mean.combine(&v), 2.5);
        assert_eq!(Aggregate::Worst.combine(&v), 4.0);
        assert_eq!(Aggregate::Cvar(0.5).combine(&v), 3.5);
        assert_eq!(Aggregate::Cvar(0.1).combine(&v), 4.0);
        assert_eq!(Aggregate::Cvar(1.0).combine(&v), 2.5);
        assert_eq!(Aggregate::Worst.combine(&[7.0]), 7.0);
        assert_eq!(Aggregate::Mean.combine(&[]), DIVERGED_PENALTY);
        for a in [Aggregate::Mean, Aggregate::Worst, Aggregate::Cvar(0.25)] {
            assert_eq!(Aggregate::parse(&a.to_arg()), Ok(a));
        }
        assert!(Aggregate::parse("cvar:0").is_err());
        assert!(Aggregate::parse("cvar:1.5").is_err());
        assert!(Aggregate::parse("median").is_err());
    }

    #[test]
    fn a_cancelled_search_stops_with_cancelled() {
        let mut opts = TuneOptions::new(RigPreset::PaperLike);
        opts.iterations = 40;
        let hooks = Hooks {
            cancel: Some(Arc::new(AtomicBool::new(true))),
            ..Hooks::default()
        };
        let t = std::time::Instant::now();
        assert_eq!(tune_with(&opts, &hooks).err().as_deref(), Some(CANCELLED));
        assert!(t.elapsed().as_secs_f64() < 1.0);
    }

    /// A tiny search: 1.5 s of one scenario, one gain, one iteration, a
    /// family rig with a delay (cheap in a debug build too).
    fn tiny() -> TuneOptions {
        let mut opts = TuneOptions::new(RigPreset::PaperLike);
        opts.scenarios.truncate(1);
        opts.scenarios[0].duration = 1.5;
        opts.scenarios[0].settle = 0.5;
        opts.settle = 0.5;
        opts.params = vec![Param::KR];
        opts.iterations = 1;
        let mut rig = RigPreset::PaperLike.config(1e-3);
        rig.axes[0].valve_frequency = 120.0;
        opts.family = vec![FamilyRig {
            config: rig,
            delay: 1,
        }];
        opts
    }

    #[test]
    fn an_evaluator_gives_the_numbers_of_the_default_path() {
        let opts = tiny();
        let calls = Arc::new(AtomicUsize::new(0));
        let n = calls.clone();
        // Every run through JSON and back, as on a cluster.
        let evaluate: Evaluator = Arc::new(move |runs: &[TuneRun]| {
            n.fetch_add(1, Ordering::SeqCst);
            runs.iter()
                .map(|r| {
                    let v = serde_json::to_value(r).map_err(|e| e.to_string())?;
                    let back: TuneRun = serde_json::from_value(v).map_err(|e| e.to_string())?;
                    assert_eq!(&back, r);
                    let out = serde_json::to_value(back.run()).map_err(|e| e.to_string())?;
                    serde_json::from_value(out).map_err(|e| e.to_string())
                })
                .collect()
        });
        let hooks = Hooks {
            evaluate: Some(evaluate),
            ..Hooks::default()
        };
        let a = tune(&opts).unwrap();
        let b = tune_with(&opts, &hooks).unwrap();
        assert_eq!(calls.load(Ordering::SeqCst), b.evaluations + 2);
        assert_eq!(a.objective.to_bits(), b.objective.to_bits());
        assert_eq!(a.per_rig, b.per_rig);
        assert_eq!(a.history, b.history);
        assert_eq!(a.gains, b.gains);
        assert_eq!(a.config, b.config);
        assert_eq!(
            serde_json::to_value(&a.runs).unwrap(),
            serde_json::to_value(&b.runs).unwrap()
        );
    }

    #[test]
    fn an_evaluator_error_stops_the_search() {
        let hooks = Hooks {
            evaluate: Some(Arc::new(|_: &[TuneRun]| Err("cluster gone".to_string()))),
            ..Hooks::default()
        };
        assert_eq!(
            tune_with(&tiny(), &hooks).err().as_deref(),
            Some("cluster gone")
        );
    }
}
