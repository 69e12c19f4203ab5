//! Commissioning (issue 16): identify the rig through its measurement /
//! command interface, build a family of rigs around what was identified
//! (its uncertainties widen it), tune the DIARC gains for that family and
//! hand back a configuration with a report.
//!
//! [`commission`] runs, in order:
//!
//! 1. [`crate::identify::identify`] (plumbing check first: a miswired rig is
//!    refused by name) on any [`AxisIo`];
//! 2. [`UncertainFamily::around`]: per axis and quantity a relative half
//!    width of `widen` standard errors plus a floor (`floor`, default 10 %:
//!    the identification's own model error, e.g. the valve table's shape,
//!    which it does not estimate), the dead time as identified and one
//!    period more (a real controller adds its computation time);
//! 3. [`crate::tune::tune`] on the identified rig plus `draws` rigs of that
//!    family, combined by [`CommissionOptions::aggregate`] (default CVaR
//!    0.3: the mean of the worst 30 % of the rigs), with the valve activity
//!    and the limit-cycle term in the objective. By default it tunes the
//!    gains of `diarc-robust` (`ExtendedConfig::robust()`: the law with
//!    desired compensation) from its gains, without its valve governor;
//!    [`CommissionOptions::extension`] None tunes the paper's plain law
//!    instead;
//! 4. with an extended law, [`CommissionOptions::governor`] attached: the
//!    tuned gains and the start's, both with it, judged on the same rigs;
//!    the tuned gains are written if their objective is no higher and, on
//!    every scenario, they synchronise no worse and keep the valve at a
//!    limit no longer (the means over the rigs and seeds, within the
//!    verification's tolerances), else the start's ([`Governed`]);
//! 5. when the tuned gains won step 4, [`CommissionOptions::verify`]: both
//!    run the machine's motions on the rig itself, through the same
//!    interface ([`crate::verify`]: the measured positions, a stroke window
//!    and an error bound), and the tuned gains are written only if they
//!    synchronise no worse and keep the valve at a limit no longer there on
//!    every motion (within a tolerance), and have the lower objective or
//!    are better in both means ([`crate::verify::prefer`]); otherwise the
//!    start's
//!    ([`Verification`]). The family is a model of the rig; this step
//!    asks the rig.
//!
//! The report has the identified values with their uncertainties, the
//! family, the tuned gains, which gains were written (and why) and the
//! predicted metrics of those on every rig of the family, beside the
//! paper's figures.

use crate::axis_io::AxisIo;
use crate::controllers::ControllerConfig;
use crate::identify::{identify, IdentifiedRig, IdentifyOptions};
use crate::tune::{
    evaluate, per_rig_means, tune_with, Aggregate, FamilyRig, Hooks, RunScore, TuneOptions,
    TuneReport, Weights,
};
use crate::verify::{prefer, verify, Verified, VerifyOptions};
use diarc::extended::{ExtendedConfig, ValveGovernor};
use diarc::DiarcConfig;
use pneu_model::RigConfig;
use rand_xoshiro::rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::fmt::Write;

/// Relative half widths of the family around an identified rig, per axis.
#[derive(Copy, Clone, Debug, PartialEq, serde::Serialize)]
pub struct AxisSpread {
    /// Valve natural frequency.
    pub valve_frequency: f64,
    /// Valve damping.
    pub valve_damping: f64,
    /// Valve gain.
    pub valve_gain: f64,
    /// Moving mass.
    pub mass: f64,
    /// Coulomb friction.
    pub coulomb: f64,
    /// Static friction.
    pub stiction: f64,
}

/// A family of rigs around an identified one: every quantity uniform in
/// `value (1 +- spread)`, the dead time uniform in `delay`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct UncertainFamily {
    /// The identified rig (the centre).
    pub centre: RigConfig<f64, 2>,
    /// Per axis.
    pub axes: [AxisSpread; 2],
    /// Supply pressure, relative half width.
    pub supply: f64,
    /// Measurement delay, periods (inclusive).
    pub delay: (usize, usize),
}

impl UncertainFamily {
    /// The family around `id` on the datasheet `datasheet`: half widths of
    /// `widen` standard errors, at least `floor` (relative).
    pub fn around(
        id: &IdentifiedRig,
        datasheet: &RigConfig<f64, 2>,
        widen: f64,
        floor: f64,
    ) -> Result<Self, String> {
        let centre = id.to_rig_config(datasheet)?;
        let rel = |e: crate::identify::Estimate| {
            let r = if e.value.abs() > 0.0 {
                widen * e.sigma / e.value.abs()
            } else {
                f64::INFINITY
            };
            r.max(floor).min(0.5)
        };
        let mut axes = [AxisSpread {
            valve_frequency: floor,
            valve_damping: floor,
            valve_gain: floor,
            mass: floor,
            coulomb: floor,
            stiction: floor,
        }; 2];
        for (s, a) in axes.iter_mut().zip(id.axes.iter()) {
            *s = AxisSpread {
                valve_frequency: rel(a.valve_frequency),
                valve_damping: rel(a.valve_damping),
                valve_gain: rel(a.valve_gain),
                mass: rel(a.mass),
                coulomb: rel(a.coulomb),
                stiction: rel(a.stiction),
            };
        }
        let d = id.dead_time();
        Ok(Self {
            centre,
            axes,
            supply: rel(id.supply_pressure).min(0.2),
            delay: (d, d + 1),
        })
    }

    /// Draw `k` of seed `seed` (reproducible, independent of the other
    /// draws). Errors name the drawn rig's invalid field.
    pub fn sample(&self, seed: u64, k: u64) -> Result<FamilyRig, String> {
        let mix = seed.wrapping_mul(0xD1B5_4A32_D192_ED03) ^ k.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(mix);
        let mut u = move || 2.0 * ((rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64) - 1.0;
        let mut c = self.centre;
        c.model.supply_pressure *= 1.0 + self.supply * u();
        for (t, s) in c.axes.iter_mut().zip(self.axes.iter()) {
            t.valve_frequency *= 1.0 + s.valve_frequency * u();
            t.valve_damping *= 1.0 + s.valve_damping * u();
            t.valve_gain *= 1.0 + s.valve_gain * u();
            t.mass *= 1.0 + s.mass * u();
            t.coulomb *= 1.0 + s.coulomb * u();
            t.stiction = (t.stiction * (1.0 + s.stiction * u())).max(t.coulomb);
        }
        let span = self.delay.1 - self.delay.0 + 1;
        let delay = self.delay.0 + ((0.5 * (u() + 1.0) * span as f64) as usize).min(span - 1);
        c.validate()
            .map_err(|e| format!("family draw {k} of seed {seed}: {e}"))?;
        Ok(FamilyRig { config: c, delay })
    }
}

/// Options of [`commission`].
#[derive(Clone, Debug, PartialEq)]
pub struct CommissionOptions {
    /// The identification run.
    pub identify: IdentifyOptions,
    /// Standard errors the family spans on each side.
    pub widen: f64,
    /// Smallest relative half width of the family.
    pub floor: f64,
    /// Rigs drawn from the family for the tuning (besides the identified one).
    pub draws: usize,
    /// Seed of the draws.
    pub family_seed: u64,
    /// How the per-rig objectives combine.
    pub aggregate: Aggregate,
    /// Nelder-Mead iterations.
    pub iterations: u64,
    /// Weights of the objective.
    pub weights: Weights,
    /// Where the search starts (None: [`crate::tune::start_for_valve`] at
    /// the identified rig's slowest valve).
    pub start: Option<DiarcConfig<f64, 2>>,
    /// The law tuned: this extended controller around the candidate gains
    /// (its `inner` is replaced by them; its own parameters stay), or None:
    /// the paper's plain DIARC law.
    pub extension: Option<ExtendedConfig<f64, 2>>,
    /// The valve governor (`diarc::extended` section 6) attached to the
    /// commissioned extended controller after the tuning, which runs
    /// without it (None: none attached). The tuned gains and the start's
    /// are then judged with it on the tuning's rigs and the better is
    /// written ([`CommissionReport::governed`]).
    pub governor: Option<ValveGovernor<f64>>,
    /// The configuration the tuned gains must beat in steps 4 and 5, and
    /// the one written when they do not (None: the start's gains in the
    /// tuned law with the governor).
    pub incumbent: Option<ExtendedConfig<f64, 2>>,
    /// Step 5: when the tuned gains won step 4, run them and the start's on
    /// the rig itself and write the one [`crate::verify::prefer`] picks
    /// ([`Verification`]); None: no run on the rig after the
    /// identification.
    pub verify: Option<VerifyOptions>,
    /// Seed of the tuner's initial simplex.
    pub seed: u64,
}

impl Default for CommissionOptions {
    /// Identification defaults; 3 standard errors, at least 10 %; 4 draws
    /// of seed 1; CVaR 0.3; 60 iterations; weights 1, 1, 5, 0.05 (air),
    /// 1, 0, 1 (limit cycle); the verification on the rig of
    /// [`VerifyOptions::default`]; the gains of `diarc-robust`'s law
    /// tuned from [`ExtendedConfig::commissioning_start`] (the previous
    /// `diarc-robust`: the estimator never held, beta 0.26, K_sigma
    /// 7.3e3 N/m), without the valve governor (the commissioning was
    /// measured without it; with it, the 30-iteration commissioning of
    /// `tests/commission.rs` limit-cycled on the 80 Hz + delay rig,
    /// measured with an earlier `diarc-robust`), then judged with
    /// `diarc-robust`'s governor against `diarc-robust` itself, the
    /// incumbent. Tuned from `diarc-robust`'s own gains and law, whose K_sigma
    /// relies on the governor that the tuning leaves out, the commissioned
    /// configurations of `tests/commission.rs` met the paper's figures on
    /// 18 of the 20 held-out draws instead of 20 (docs/family.md).
    fn default() -> Self {
        Self {
            identify: IdentifyOptions::default(),
            widen: 3.0,
            floor: 0.1,
            draws: 4,
            family_seed: 1,
            aggregate: Aggregate::Cvar(0.3),
            iterations: 60,
            weights: Weights {
                air: 0.05,
                ..Weights::default()
            },
            start: Some(ExtendedConfig::commissioning_start().inner),
            extension: Some(ExtendedConfig::commissioning_start()),
            governor: ExtendedConfig::<f64, 2>::robust().governor,
            incumbent: Some(ExtendedConfig::robust()),
            verify: Some(VerifyOptions::default()),
            seed: 1,
        }
    }
}

/// What [`commission`] found.
#[derive(Clone, Debug)]
pub struct CommissionReport {
    /// The identification.
    pub identified: IdentifiedRig,
    /// The family around it.
    pub family: UncertainFamily,
    /// The rigs tuned on (0: the identified rig, then the draws).
    pub rigs: Vec<FamilyRig>,
    /// The tuning (without a governor its runs are the predicted metrics
    /// on every rig; with one, [`Governed::runs`] are).
    pub tune: TuneReport,
    /// The valve governor attached after the tuning
    /// ([`CommissionOptions::governor`]).
    pub governor: Option<ValveGovernor<f64>>,
    /// The configuration the tuned gains had to beat
    /// ([`CommissionOptions::incumbent`]).
    pub incumbent: Option<ExtendedConfig<f64, 2>>,
    /// With a governor: the tuned gains with it and the incumbent (or the
    /// start's gains with it; `diarc-robust` by default), judged again on
    /// the tuning's rigs; the better one is written
    /// ([`CommissionReport::controller`]).
    pub governed: Option<Governed>,
    /// Step 5: the tuned gains and the start's on the rig itself (None:
    /// not run: no verification asked for, or step 4 kept the start's).
    pub verification: Option<Verification>,
}

/// Step 5 of [`commission`]: the configuration step 4 chose (the tuned
/// gains with the governor) and the start's gains with the governor, run
/// on the rig itself ([`crate::verify::verify`]).
#[derive(Clone, Debug)]
pub struct Verification {
    /// The tuned gains' runs (label "tuned"), then the start's ("start").
    pub candidates: Vec<Verified>,
    /// The tuned gains were not preferred on the rig
    /// ([`crate::verify::prefer`]): the start's are written.
    pub start_kept: bool,
}

/// The final choice of [`commission`] with a valve governor: the tuned
/// gains or the start's, each with the governor, on the tuning's rigs,
/// scenarios and noise seeds.
#[derive(Clone, Debug)]
pub struct Governed {
    /// The objective of the tuned gains with the governor.
    pub tuned_objective: f64,
    /// The objective of the start's gains with the governor.
    pub start_objective: f64,
    /// The start's gains won (a strictly lower objective, or the tuned
    /// gains synchronise worse or use the valve more on some scenario):
    /// they are written.
    pub start_kept: bool,
    /// The gains written.
    pub config: DiarcConfig<f64, 2>,
    /// The runs of the gains written (the predicted metrics).
    pub runs: Vec<RunScore>,
    /// Their mean score per rig.
    pub per_rig: Vec<f64>,
    /// The runs of the other gains (written instead if the verification
    /// on the rig keeps the start's).
    pub other_runs: Vec<RunScore>,
    /// Their mean score per rig.
    pub other_per_rig: Vec<f64>,
}

impl CommissionOptions {
    /// Check the options of the family (the identification's and the
    /// tuner's are checked where they are used). Errors name the field.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.widen.is_finite() && self.widen >= 0.0) {
            return Err(format!("widen: must be >= 0, got {}", self.widen));
        }
        if !(self.floor.is_finite() && (0.0..=0.5).contains(&self.floor)) {
            return Err(format!("floor: must be in [0, 0.5], got {}", self.floor));
        }
        Ok(())
    }
}

/// Commission a rig (see the module docs: steps 1 to 5) through `io`,
/// with `datasheet` for what the identification does not estimate
/// (geometry, gas, valve table shape, sensors).
pub fn commission<IO: AxisIo<2> + ?Sized>(
    io: &mut IO,
    datasheet: &RigConfig<f64, 2>,
    opts: &CommissionOptions,
) -> Result<CommissionReport, String> {
    opts.validate()?;
    let identified = identify(io, datasheet, &opts.identify).map_err(|e| e.to_string())?;
    let mut report = commission_identified(identified, datasheet, opts, &Hooks::default())?;
    if let Some(v) = &opts.verify {
        verify_commissioned(io, datasheet, &mut report, v, &opts.weights)?;
    }
    Ok(report)
}

/// Steps 2 to 4 of [`commission`] on a rig already identified (e.g. by a
/// caller that drives the rig itself): the family around `identified`,
/// the tuning, with [`Hooks`] (progress, cancellation, and where the
/// tuner's runs are evaluated) passed to [`crate::tune::tune_with`], and
/// the governor. Step 5 needs the rig: [`verify_commissioned`].
pub fn commission_identified(
    identified: IdentifiedRig,
    datasheet: &RigConfig<f64, 2>,
    opts: &CommissionOptions,
    hooks: &Hooks,
) -> Result<CommissionReport, String> {
    opts.validate()?;
    let family = UncertainFamily::around(&identified, datasheet, opts.widen, opts.floor)?;
    let mut rigs = vec![FamilyRig {
        config: family.centre,
        delay: identified.dead_time(),
    }];
    for k in 0..opts.draws as u64 {
        rigs.push(family.sample(opts.family_seed, k)?);
    }
    let mut t = TuneOptions::for_rig(family.centre, "identified");
    t.family = rigs[1..].to_vec();
    t.family_label = Some(format!(
        "{} draws around the identified rig ({} sigma, at least {:.0} %), seed {}",
        opts.draws,
        opts.widen,
        100.0 * opts.floor,
        opts.family_seed
    ));
    t.aggregate = opts.aggregate;
    t.weights = opts.weights;
    t.iterations = opts.iterations;
    if let Some(s) = opts.start {
        t.start = s;
    }
    t.extension = opts.extension;
    t.seed = opts.seed;
    // The identified rig's own delay: the scenarios carry it for rig 0.
    for s in t.scenarios.iter_mut() {
        s.delay = crate::scenario::Delay::all(identified.dead_time());
    }
    // The draws carry their own delay on top of the scenario's: remove
    // the identified one from theirs.
    for r in t.family.iter_mut() {
        r.delay = r.delay.saturating_sub(identified.dead_time());
    }
    let report = tune_with(&t, hooks)?;
    let governed = match (opts.governor, report.extension) {
        (Some(g), Some(e)) => {
            let mut tg = t.clone();
            tg.extension = Some(ExtendedConfig {
                governor: Some(g),
                ..e
            });
            let (tuned_objective, tuned_runs) = evaluate(&tg, &report.config)?;
            let (start_objective, start_runs) = match &opts.incumbent {
                Some(inc) => {
                    let mut ti = t.clone();
                    ti.extension = Some(*inc);
                    evaluate(&ti, &inc.inner)?
                }
                None => evaluate(&tg, &t.start)?,
            };
            let start_gains = opts.incumbent.map_or(t.start, |inc| inc.inner);
            let tolerances = opts.verify.clone().unwrap_or_default();
            let start_kept = !(tuned_objective <= start_objective
                && no_worse_per_scenario(&tuned_runs, &start_runs, &tolerances));
            let (config, runs, other_runs) = if start_kept {
                (start_gains, start_runs, tuned_runs)
            } else {
                (report.config, tuned_runs, start_runs)
            };
            let per_rig = per_rig_means(&runs, rigs.len());
            let other_per_rig = per_rig_means(&other_runs, rigs.len());
            Some(Governed {
                tuned_objective,
                start_objective,
                start_kept,
                config,
                runs,
                per_rig,
                other_runs,
                other_per_rig,
            })
        }
        _ => None,
    };
    Ok(CommissionReport {
        identified,
        family,
        rigs,
        tune: report,
        governor: opts.governor,
        incumbent: opts.incumbent,
        governed,
        verification: None,
    })
}

/// Whether `tuned` synchronises no worse and uses the valve no more than
/// `start` on every scenario of the family's runs, within the
/// verification's tolerances ([`crate::verify::prefer`]'s, applied per
/// scenario to the means over rigs and noise seeds): mean L2\[sigma\] at
/// most `1 + sync_tolerance` times the start's, mean at-limit fraction at
/// most `at_limit_tolerance` above it. A diverged tuned run fails it.
fn no_worse_per_scenario(tuned: &[RunScore], start: &[RunScore], tol: &VerifyOptions) -> bool {
    let means = |runs: &[RunScore], name: &str| -> Option<(f64, f64)> {
        let mut n = 0.0;
        let (mut s, mut l) = (0.0, 0.0);
        for r in runs.iter().filter(|r| r.scenario == name) {
            let m = r.metrics.as_ref()?;
            s += m.l2_sigma;
            l += m.valve.at_limit_fraction;
            n += 1.0;
        }
        (n > 0.0).then_some((s / n, l / n))
    };
    let mut names: Vec<&str> = tuned.iter().map(|r| r.scenario.as_str()).collect();
    names.sort_unstable();
    names.dedup();
    names
        .iter()
        .all(|name| match (means(tuned, name), means(start, name)) {
            (None, _) => false,
            (Some(_), None) => true,
            (Some((s_t, l_t)), Some((s_s, l_s))) => {
                s_t <= (1.0 + tol.sync_tolerance) * s_s && l_t <= l_s + tol.at_limit_tolerance
            }
        })
}

/// Step 5 of [`commission`] on `report` (for a caller that identified the
/// rig and tuned itself, e.g. through callbacks): when step 4 wrote the
/// tuned gains, run them and the start's (both with the governor) on the
/// rig through `io` with `opts` and `weights`
/// ([`crate::verify::verify`]), record the result in
/// [`CommissionReport::verification`] and write the start's gains unless
/// [`crate::verify::prefer`] prefers the tuned ones. Without step 4 (no governor, or the plain law) or
/// when it kept the start's gains, nothing runs.
pub fn verify_commissioned<IO: AxisIo<2> + ?Sized>(
    io: &mut IO,
    datasheet: &RigConfig<f64, 2>,
    report: &mut CommissionReport,
    opts: &VerifyOptions,
    weights: &Weights,
) -> Result<(), String> {
    let (Some(g), Some(e)) = (&report.governed, report.tune.extension) else {
        return Ok(());
    };
    if g.start_kept {
        return Ok(());
    }
    let with_gains = |inner: DiarcConfig<f64, 2>| {
        ControllerConfig::Extended(Box::new(ExtendedConfig {
            inner,
            governor: report.governor,
            ..e
        }))
    };
    let start = match report.incumbent {
        Some(inc) => ControllerConfig::Extended(Box::new(inc)),
        None => with_gains(report.tune.options.start),
    };
    let candidates = [
        ("tuned".to_string(), with_gains(g.config)),
        ("start".to_string(), start),
    ];
    let nulls: Vec<f64> = report
        .identified
        .axes
        .iter()
        .map(|a| a.valve_null.value)
        .collect();
    let centre = nalgebra::SVector::<f64, 2>::from_fn(|i, _| {
        nulls
            .get(i)
            .copied()
            .filter(|v| v.is_finite())
            .unwrap_or(datasheet.model.valve.centre)
    });
    let candidates = verify(io, datasheet, &centre, &candidates, weights, opts)?;
    let start_kept = match candidates.as_slice() {
        [tuned, start] => !prefer(tuned, start, opts),
        _ => false,
    };
    report.verification = Some(Verification {
        candidates,
        start_kept,
    });
    Ok(())
}

/// The predicted metrics of the tuned configuration on one rig of the
/// family: the means over that rig's runs (scenarios x noise seeds) that
/// completed.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PredictedRig {
    /// 0: the identified rig, k: draw k - 1.
    pub rig: usize,
    /// Its measurement delay, periods.
    pub delay: usize,
    /// Its objective (the mean score of its runs).
    pub objective: f64,
    /// Runs on it, and how many completed (the means are over those).
    pub runs: usize,
    /// Runs that completed.
    pub completed: usize,
    /// Mean of `L2[e1]`, `L2[e2]`, mm.
    pub l2_e: f64,
    /// `L2[sigma]`, mm.
    pub l2_sigma: f64,
    /// The largest max|sigma| of the runs, mm.
    pub max_sigma: f64,
    /// Fraction of periods with a valve command at a limit.
    pub at_limit_fraction: f64,
    /// Mean |u(k) - u(k-1)|, V.
    pub mean_abs_du: f64,
    /// Air use, g/s.
    pub air_g_per_s: f64,
    /// Time in a limit cycle, s.
    pub limit_cycle_s: f64,
}

impl CommissionReport {
    /// The commissioned configuration: the tuned gains in the tuned law;
    /// for an extended controller with a governor, the gains
    /// [`Governed`] chose with the governor attached, or the start's if
    /// the [`Verification`] on the rig kept them.
    pub fn controller(&self) -> ControllerConfig<2> {
        if let (Some(inc), true) = (self.incumbent, self.start_kept()) {
            return ControllerConfig::Extended(Box::new(inc));
        }
        match (self.tune.controller(), &self.governed) {
            (ControllerConfig::Extended(e), Some(g)) => {
                ControllerConfig::Extended(Box::new(ExtendedConfig {
                    inner: if self.verified_start() {
                        self.tune.options.start
                    } else {
                        g.config
                    },
                    governor: self.governor,
                    ..*e
                }))
            }
            (other, _) => other,
        }
    }

    /// The verification on the rig kept the start's gains.
    fn verified_start(&self) -> bool {
        self.verification.as_ref().is_some_and(|v| v.start_kept)
    }

    /// The start's gains (`diarc-robust`'s by default) are written: step 4
    /// or step 5 kept them.
    pub fn start_kept(&self) -> bool {
        self.governed.as_ref().is_some_and(|g| g.start_kept) || self.verified_start()
    }

    /// The runs of the configuration written (the predicted metrics):
    /// with a governor those of [`Governed`] for the gains written, else
    /// the tuner's runs of its best gains.
    pub fn runs(&self) -> &[RunScore] {
        match &self.governed {
            Some(g) if self.verified_start() => &g.other_runs,
            Some(g) => &g.runs,
            None => &self.tune.runs,
        }
    }

    /// The mean score per rig of [`CommissionReport::runs`].
    fn per_rig(&self) -> &[f64] {
        match &self.governed {
            Some(g) if self.verified_start() => &g.other_per_rig,
            Some(g) => &g.per_rig,
            None => &self.tune.per_rig,
        }
    }

    /// A text report: identified values, the family, the gains, the
    /// predicted metrics on every rig beside the paper's figures.
    pub fn render(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "== identified (value +- one standard error)");
        out.push_str(&crate::identify::report_table::<2>(&self.identified, None));
        let _ = writeln!(
            out,
            "== family: {} (dead time {}..={} periods, supply +-{:.1} %)",
            self.tune.family_description(),
            self.family.delay.0,
            self.family.delay.1,
            100.0 * self.family.supply
        );
        for (i, s) in self.family.axes.iter().enumerate() {
            let _ = writeln!(
                out,
                "  axis {}: +-{:.0} % valve frequency, {:.0} % damping, {:.0} % gain, {:.0} % mass, {:.0} % Coulomb, {:.0} % static friction",
                i + 1,
                100.0 * s.valve_frequency,
                100.0 * s.valve_damping,
                100.0 * s.valve_gain,
                100.0 * s.mass,
                100.0 * s.coulomb,
                100.0 * s.stiction
            );
        }
        let _ = writeln!(
            out,
            "== tuning (predicted metrics on every rig of the family)"
        );
        out.push_str(&self.tune.render());
        if let (Some(g), Some(_)) = (&self.governor, &self.tune.extension) {
            let _ = writeln!(
                out,
                "valve governor attached after the tuning (diarc::extended section 6): engage above {:.0} % at a limit with >= {} reversals/s, release below {:.0} %, floor {}, down {} /s, up {} /s, {}{}",
                100.0 * g.engage,
                g.min_reversal_rate,
                100.0 * g.release,
                g.min_scale,
                g.down_rate,
                g.up_rate,
                if g.fast_rate {
                    "on the pressure loop's robust gain and the fast compensation's rate"
                } else {
                    "on the pressure loop's robust gain"
                },
                g.sync.map_or(String::new(), |s| format!(
                    "; K_sigma from {:.0} % at a limit, floor {}",
                    100.0 * s.engage,
                    s.min_scale
                ))
            );
        }
        if self.incumbent.is_some() {
            let _ = writeln!(
                out,
                "the tuned gains are judged against the incumbent configuration (diarc-robust by default; \"start's\" below): it is written unless they win"
            );
        }
        if let Some(g) = &self.governed {
            let _ = writeln!(
                out,
                "with the governor, on the same rigs: objective {:.5} for the tuned gains, {:.5} for the start's: the {} gains are written{}",
                g.tuned_objective,
                g.start_objective,
                if g.start_kept { "start's" } else { "tuned" },
                if g.start_kept && g.tuned_objective <= g.start_objective {
                    " (the tuned gains synchronise worse or keep the valve at a limit longer on a scenario)"
                } else {
                    ""
                }
            );
        }
        if let Some(v) = &self.verification {
            let _ = writeln!(
                out,
                "== verification on the rig (measured positions, no air): the {} gains are written",
                if v.start_kept { "start's" } else { "tuned" }
            );
            for c in &v.candidates {
                let _ = write!(out, "  {:<6} objective {:.5}:", c.label, c.objective);
                for r in &c.runs {
                    match (&r.metrics, &r.stopped) {
                        (Some(m), _) => {
                            let _ = write!(
                                out,
                                " {} L2[e] {:.3}/{:.3} L2[sigma] {:.3} mm, at limit {:.1} %;",
                                r.scenario,
                                m.l2_e[0],
                                m.l2_e.get(1).copied().unwrap_or(f64::NAN),
                                m.l2_sigma,
                                100.0 * m.valve.at_limit_fraction
                            );
                        }
                        (None, why) => {
                            let _ = write!(
                                out,
                                " {} stopped ({});",
                                r.scenario,
                                why.as_deref().unwrap_or("?")
                            );
                        }
                    }
                }
                out.push('\n');
            }
        }
        let _ = writeln!(out, "paper's figures (mm):");
        for sc in &self.tune.options.scenarios {
            let p = &sc.paper;
            let _ = writeln!(
                out,
                "  {:<12} L2[e] {:?} max|e| {:?} L2[sigma] {:?} max|sigma| {:?}",
                sc.name, p.l2_e, p.max_e, p.l2_sigma, p.max_sigma
            );
        }
        out
    }

    /// The predicted metrics on every rig of the family (0: the identified
    /// rig, then the draws), from the tuner's runs of the chosen gains.
    pub fn predicted(&self) -> Vec<PredictedRig> {
        let runs = self.runs();
        let per_rig = self.per_rig();
        self.rigs
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let mine: Vec<_> = runs.iter().filter(|s| s.rig == i).collect();
                let done: Vec<_> = mine.iter().filter_map(|s| s.metrics.as_ref()).collect();
                let mean = |f: &dyn Fn(&crate::metrics::Metrics) -> f64| {
                    if done.is_empty() {
                        f64::NAN
                    } else {
                        done.iter().map(|m| f(m)).sum::<f64>() / done.len() as f64
                    }
                };
                PredictedRig {
                    rig: i,
                    delay: r.delay,
                    objective: per_rig.get(i).copied().unwrap_or(f64::NAN),
                    runs: mine.len(),
                    completed: done.len(),
                    l2_e: mean(&|m| m.l2_e.iter().sum::<f64>() / m.l2_e.len().max(1) as f64),
                    l2_sigma: mean(&|m| m.l2_sigma),
                    max_sigma: if done.is_empty() {
                        f64::NAN
                    } else {
                        done.iter().map(|m| m.max_sigma).fold(0.0, f64::max)
                    },
                    at_limit_fraction: mean(&|m| m.valve.at_limit_fraction),
                    mean_abs_du: mean(&|m| m.valve.mean_abs_du),
                    air_g_per_s: mean(&|m| m.valve.air_g_per_s),
                    limit_cycle_s: mean(&|m| m.limit_cycle_s),
                }
            })
            .collect()
    }

    /// The report as JSON (schema `pneu.commission/1`).
    pub fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "schema": "pneu.commission/1",
            "identified": self.identified,
            "family": {
                "description": self.tune.family_description(),
                "axes": self.family.axes,
                "supply": self.family.supply,
                "delay": [self.family.delay.0, self.family.delay.1],
            },
            "rig_delays": self.rigs.iter().map(|r| r.delay).collect::<Vec<_>>(),
            "predicted": self.predicted(),
            "tune": self.tune.json(),
            "governor": self.governor.filter(|_| self.tune.extension.is_some()),
            "governed": self.governed.as_ref().map(|g| serde_json::json!({
                "tuned_objective": g.tuned_objective,
                "start_objective": g.start_objective,
                "start_kept": g.start_kept,
                "runs": g.runs,
            })),
            "verification": self.verification.as_ref().map(|v| serde_json::json!({
                "start_kept": v.start_kept,
                "candidates": v.candidates,
            })),
            "start_kept": self.start_kept(),
        })
    }
}
